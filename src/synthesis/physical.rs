//! The SDP search for the physical loop's certificates (docs/simulation.md §7): one Lyapunov
//! matrix P for every vertex of [`crate::sim::physical::PhysicalLoop`], for quadratic stability
//! (`A_i'P + P A_i < 0`) and for an L2-gain bound from elevon_cmd to alpha - alpha_desired (the
//! bounded-real LMI). The vertex systems and the f64 re-check live outside the SDP feature
//! ([`crate::sim::physical`], [`crate::lti::rounding`]); this module only finds P.

use std::time::Instant;

use nalgebra::DMatrix;

use super::report::SolveReport;
use crate::error::{Error, Result};
use crate::lti::bounded_real::{bounded_real_matrix, bounded_real_terms};
use crate::lti::linalg::sym;
use crate::lti::rounding::{frobenius, lyapunov_terms, Definiteness, DefinitenessCheck};
use crate::lti::StateSpace;
use crate::sdp::{AffineMat, Lmi, Sdp, SdpSettings, Sense};

/// Options of the physical-loop certificate searches.
#[derive(Debug, Clone, PartialEq)]
pub struct PhysicalOptions {
    /// Strictness margin of the SDP constraints of the L2-gain search.
    pub margin: f64,
    /// Largest total relative enlargement of gamma in the f64 check of the L2-gain search.
    pub max_enlargement: f64,
    /// Solver settings.
    pub sdp: SdpSettings,
}

impl Default for PhysicalOptions {
    fn default() -> Self {
        PhysicalOptions {
            margin: 1e-7,
            max_enlargement: 1e-2,
            sdp: SdpSettings::default(),
        }
    }
}

/// A P found by one of the searches, with its f64 checks (docs/synthesis.md §7.1).
#[derive(Debug, Clone)]
pub struct FoundCertificate {
    /// The Lyapunov matrix (coordinates of the vertex systems given).
    pub p: DMatrix<f64>,
    /// `None` for quadratic stability, the certified gamma for the L2 gain.
    pub gamma: Option<f64>,
    /// gamma at the SDP optimum (L2 gain only), before the enlargement the f64 check needed.
    pub gamma_sdp: Option<f64>,
    /// P > 0 check.
    pub p_check: DefinitenessCheck,
    /// Per vertex: the Lyapunov (QS) or bounded-real (L2) check.
    pub vertex_checks: Vec<DefinitenessCheck>,
    /// Solver report.
    pub solve: SolveReport,
    /// Wall time of assembly + solve + check (s).
    pub elapsed_s: f64,
}

impl FoundCertificate {
    /// The worst vertex: (index, check).
    pub fn worst_vertex(&self) -> (usize, DefinitenessCheck) {
        self.vertex_checks
            .iter()
            .copied()
            .enumerate()
            .min_by(|a, b| a.1.slack().total_cmp(&b.1.slack()))
            .expect("at least one vertex")
    }
}

fn check_dims(systems: &[StateSpace]) -> Result<usize> {
    let first = systems
        .first()
        .ok_or_else(|| Error::invalid("physical certificate", "no vertex systems"))?;
    let dims = (first.nx(), first.nu(), first.ny());
    for (i, s) in systems.iter().enumerate() {
        if (s.nx(), s.nu(), s.ny()) != dims {
            return Err(Error::dimension(
                format!("physical-loop vertex {i}"),
                format!("{dims:?}"),
                format!("{:?}", (s.nx(), s.nu(), s.ny())),
            ));
        }
    }
    Ok(first.nx())
}

/// The f64 check of `A_i'P + P A_i < 0` at every vertex and of P > 0.
pub fn check_quadratic_stability(
    systems: &[StateSpace],
    p: &DMatrix<f64>,
) -> (DefinitenessCheck, Vec<DefinitenessCheck>) {
    let p_check = DefinitenessCheck::of(p, Definiteness::Positive, frobenius(p));
    let v = systems
        .iter()
        .map(|s| {
            let pa = p * &s.a;
            DefinitenessCheck::of(
                &(&pa + pa.transpose()),
                Definiteness::Negative,
                lyapunov_terms(&s.a, p),
            )
        })
        .collect();
    (p_check, v)
}

/// The f64 check of the bounded-real matrix at every vertex and of P > 0.
pub fn check_bounded_real(
    systems: &[StateSpace],
    p: &DMatrix<f64>,
    gamma: f64,
) -> (DefinitenessCheck, Vec<DefinitenessCheck>) {
    let p_check = DefinitenessCheck::of(p, Definiteness::Positive, frobenius(p));
    let v = systems
        .iter()
        .map(|s| {
            DefinitenessCheck::of(
                &bounded_real_matrix(s, p, gamma),
                Definiteness::Negative,
                bounded_real_terms(s, p, gamma),
            )
        })
        .collect();
    (p_check, v)
}

/// Quadratic stability over the vertices: minimize t subject to `I <= P <= t I` and
/// `A_i'P + P A_i <= -I` at every vertex (the normalisation makes the slack of every LMI
/// one, far above the rounding allowance unless P is very ill-conditioned; t bounds cond P).
/// The returned P passes the f64 checks with their rounding allowances, else the error names
/// the failed vertex. An infeasible SDP (no common P: the box is not quadratically stable, or
/// some vertex is unstable) is an [`Error::Solver`] with the status.
pub fn find_quadratic_stability(
    systems: &[StateSpace],
    sdp_settings: &SdpSettings,
) -> Result<FoundCertificate> {
    let t0 = Instant::now();
    let n = check_dims(systems)?;
    let eye = DMatrix::<f64>::identity(n, n);
    let mut sdp = Sdp::new();
    let pv = sdp.symmetric(n);
    let t = sdp.scalar();
    sdp.minimize_scalar(&t, 1.0);
    let pe = pv.expr();
    for (i, s) in systems.iter().enumerate() {
        let mut f = Lmi::new(n);
        f.add(0, 0, &pe.rmul(&s.a).he().add_const(&eye))?;
        sdp.constrain(
            &format!("physical-loop Lyapunov vertex {i}"),
            f,
            Sense::Nsd,
            0.0,
        );
    }
    let mut lo = Lmi::new(n);
    lo.add(0, 0, &pe.add_const(&-&eye))?;
    sdp.constrain("P >= I", lo, Sense::Psd, 0.0);
    let mut hi = Lmi::new(n);
    hi.add(
        0,
        0,
        &AffineMat::scaled_identity(&t, n, 1.0).add(&pe.scale(-1.0)),
    )?;
    sdp.constrain("P <= t I", hi, Sense::Psd, 0.0);
    let sol = sdp.solve("physical-loop quadratic stability", sdp_settings)?;
    let solve = SolveReport::from("physical-loop quadratic stability", &sol);
    let p = sym(&sol.value(&pv));
    let (p_check, vertex_checks) = check_quadratic_stability(systems, &p);
    let found = FoundCertificate {
        p,
        gamma: None,
        gamma_sdp: None,
        p_check,
        vertex_checks,
        solve,
        elapsed_s: t0.elapsed().as_secs_f64(),
    };
    refuse_failed(&found, "physical-loop quadratic stability")?;
    Ok(found)
}

fn refuse_failed(found: &FoundCertificate, what: &str) -> Result<()> {
    if !found.p_check.passes() {
        return Err(Error::numerical(
            what,
            format!(
                "P > 0 fails the f64 check: min eigenvalue {:e}, allowance {:e} (solver {})",
                found.p_check.extreme_eig, found.p_check.allowance, found.solve.status
            ),
        ));
    }
    let (i, c) = found.worst_vertex();
    if !c.passes() {
        return Err(Error::numerical(
            what,
            format!(
                "vertex {i} fails the f64 check: max eigenvalue {:e}, allowance {:e} (solver {})",
                c.extreme_eig, c.allowance, found.solve.status
            ),
        ));
    }
    Ok(())
}

/// L2-gain bound over the vertices: minimize gamma subject to `P >= margin I` and the
/// bounded-real matrix `<= -margin I` at every vertex; the f64 check (with its rounding
/// allowance) is then passed by enlarging gamma in relative steps (1e-9 doubling, up to
/// `max_enlargement`), as the synthesis certificate does (docs/synthesis.md §7).
pub fn find_l2_gain(systems: &[StateSpace], opts: &PhysicalOptions) -> Result<FoundCertificate> {
    let t0 = Instant::now();
    let n = check_dims(systems)?;
    let (m, q) = (systems[0].nu(), systems[0].ny());
    let mut sdp = Sdp::new();
    let pv = sdp.symmetric(n);
    let g = sdp.scalar();
    sdp.minimize_scalar(&g, 1.0);
    let pe = pv.expr();
    for (i, s) in systems.iter().enumerate() {
        let mut f = Lmi::new(n + m + q);
        f.add(0, 0, &pe.rmul(&s.a).he())?;
        f.add(n, 0, &pe.rmul(&s.b).transpose())?;
        f.add(n, n, &AffineMat::scaled_identity(&g, m, -1.0))?;
        f.add(n + m, 0, &AffineMat::constant(&s.c))?;
        f.add(n + m, n, &AffineMat::constant(&s.d))?;
        f.add(n + m, n + m, &AffineMat::scaled_identity(&g, q, -1.0))?;
        sdp.constrain(
            &format!("physical-loop bounded-real vertex {i}"),
            f,
            Sense::Nsd,
            opts.margin,
        );
    }
    let mut pl = Lmi::new(n);
    pl.add(0, 0, &pe)?;
    sdp.constrain("P > 0", pl, Sense::Psd, opts.margin);
    let sol = sdp.solve("physical-loop L2 gain", &opts.sdp)?;
    let solve = SolveReport::from("physical-loop L2 gain", &sol);
    let p = sym(&sol.value(&pv));
    let gamma_sdp = sol.scalar(&g);
    let mut gamma = gamma_sdp;
    let mut step = 1e-9;
    loop {
        let (p_check, vertex_checks) = check_bounded_real(systems, &p, gamma);
        let found = FoundCertificate {
            p: p.clone(),
            gamma: Some(gamma),
            gamma_sdp: Some(gamma_sdp),
            p_check,
            vertex_checks,
            solve: solve.clone(),
            elapsed_s: t0.elapsed().as_secs_f64(),
        };
        if found.p_check.passes() && found.worst_vertex().1.passes() {
            return Ok(found);
        }
        step *= 2.0;
        if step > opts.max_enlargement {
            refuse_failed(&found, "physical-loop L2 gain")?;
        }
        gamma = gamma_sdp * (1.0 + step);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::ControllerFile;
    use crate::sim::physical::{physical_loop_vertices, PhysicalBox};

    fn controller() -> Option<ControllerFile> {
        let path = std::env::var("HYPERLPV_CONTROLLER").ok()?;
        Some(ControllerFile::from_json(&std::fs::read_to_string(path).ok()?).unwrap())
    }

    fn env_flag(name: &str, default: bool) -> bool {
        std::env::var(name).map(|v| v == "1").unwrap_or(default)
    }

    /// `HYPERLPV_CONTROLLER=target/controller.json cargo test --release --lib
    /// synthesis::physical::tests::explore -- --ignored --nocapture` (knobs: PHYS_BOX=nominal|
    /// uncertain, PHYS_CHORDAL, PHYS_EQUIL, PHYS_QS, PHYS_L2 = 0/1)
    #[test]
    #[ignore]
    fn explore() {
        crate::sdp::single_threaded_blas();
        let file = controller().expect("HYPERLPV_CONTROLLER");
        let settings = SdpSettings {
            chordal: env_flag("PHYS_CHORDAL", true),
            equilibrate: env_flag("PHYS_EQUIL", true),
            verbose: env_flag("PHYS_VERBOSE", false),
            ..SdpSettings::default()
        };
        let boxes = match std::env::var("PHYS_BOX").as_deref() {
            Ok("nominal") => vec![PhysicalBox::Nominal],
            Ok("uncertain") => vec![PhysicalBox::Uncertain],
            _ => vec![PhysicalBox::Nominal, PhysicalBox::Uncertain],
        };
        for which in boxes {
            let l = physical_loop_vertices(&file, which).unwrap();
            println!(
                "{which:?}: n = {}, removed {:?}, cond scaling {:e}, defect {:e}",
                l.vertices[0].nx(),
                l.output_only_states,
                l.scaling_condition(),
                l.multi_affine_defect
            );
            println!("  scaling {:?}", l.scaling.as_slice());
            if env_flag("PHYS_QS", true) {
                match find_quadratic_stability(&l.vertices, &settings) {
                    Ok(c) => {
                        let (i, w) = c.worst_vertex();
                        println!(
                            "  QS: {:?} {} it, {:.3}s, min eig P {:e}, |P| {:e}, worst vertex {i} {:e} allow {:e}",
                            c.solve.status, c.solve.iterations, c.elapsed_s, c.p_check.extreme_eig,
                            frobenius(&c.p), w.extreme_eig, w.allowance
                        );
                    }
                    Err(e) => println!("  QS failed: {e}"),
                }
            }
            if env_flag("PHYS_L2", true) {
                let opts = PhysicalOptions {
                    sdp: settings,
                    ..Default::default()
                };
                match find_l2_gain(&l.vertices, &opts) {
                    Ok(c) => {
                        let (i, w) = c.worst_vertex();
                        let (_, lyap) = check_quadratic_stability(&l.vertices, &c.p);
                        let wl = lyap.iter().map(|c| c.slack()).fold(f64::MAX, f64::min);
                        println!(
                            "  L2: gamma {:?} (sdp {:?}) {:?} {} it, {:.3}s (clarabel {:.3}s), min eig P {:e}, |P| {:e}, worst vertex {i} {:e} allow {:e}; Lyapunov slack of that P {wl:e}",
                            c.gamma, c.gamma_sdp, c.solve.status, c.solve.iterations, c.elapsed_s,
                            c.solve.solve_time_s, c.p_check.extreme_eig, frobenius(&c.p), w.extreme_eig, w.allowance
                        );
                    }
                    Err(e) => println!("  L2 failed: {e}"),
                }
            }
        }
    }
}
