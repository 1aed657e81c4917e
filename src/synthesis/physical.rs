//! The SDP search for the physical loop's certificate (docs/simulation.md §7): one Lyapunov
//! matrix P for every vertex of [`crate::sim::physical::PhysicalLoop`] satisfying the
//! bounded-real LMI from elevon_cmd to alpha - alpha_desired. That P proves quadratic
//! stability (the LMI's leading block is `A_i'P + P A_i < 0`) and the L2-gain bound gamma, for
//! arbitrarily fast variation of T (and of the deltas) in the box. The vertex systems and the
//! f64 check live outside the SDP feature ([`crate::sim::physical`],
//! [`crate::certificate::StoredCertificate`]); this module only finds P and gamma.
//!
//! Why not a separate quadratic-stability SDP: `min t s.t. I <= P <= tI, A_i'P + P A_i <= -I`
//! on the default design's loop (24 states) stops with Clarabel NumericalError (gap 1.7e-3 at
//! t ~ 6e4, with and without equilibration), measured; the loop has two slow modes at
//! -6.19e-4 rad/s (plant and desired model, coupled through the controller) beside controller
//! poles of some hundred rad/s, and that normalisation is badly posed for it. The bounded-real
//! problem converges, and its P proves the stronger claim.

use std::time::Instant;

use nalgebra::DMatrix;

use super::report::SolveReport;
use crate::certificate::{Claim, StoredCertificate};
use crate::controller::ControllerFile;
use crate::error::{Error, Result};
use crate::lti::bounded_real::{bounded_real_matrix, bounded_real_terms};
use crate::lti::hinf::hinf_norm;
use crate::lti::rounding::{Definiteness, DefinitenessCheck};
use crate::lti::StateSpace;
use crate::sdp::SdpSettings;
use crate::sim::physical::{physical_loop_vertices, PhysicalBox, PhysicalLoop};

/// Options of the physical-loop certificate search.
#[derive(Debug, Clone, PartialEq)]
pub struct PhysicalOptions {
    /// Strictness margin of the SDP constraints (well above the rounding allowances, which are
    /// of order 1e-9 here).
    pub margin: f64,
    /// Largest total relative enlargement of gamma in the f64 check.
    pub max_enlargement: f64,
    /// Solver settings.
    pub sdp: SdpSettings,
    /// Solve on the binding vertices first, the full problem as the fallback
    /// ([`find_l2_gain`]). Default off: on the default design's 16-vertex loop the second
    /// round already binds 14 vertices, so the search costs more than the full problem
    /// (docs/synthesis.md §11).
    pub active_vertices: bool,
}

impl Default for PhysicalOptions {
    fn default() -> Self {
        PhysicalOptions {
            margin: 1e-7,
            max_enlargement: 1e-2,
            sdp: SdpSettings::default(),
            active_vertices: false,
        }
    }
}

/// A bounded-real certificate found for the physical loop, checked in f64.
#[derive(Debug, Clone)]
pub struct PhysicalCertificate {
    /// The loop's vertex systems (box, coordinates, removed states, multi-affinity defect).
    pub physical_loop: PhysicalLoop,
    /// The stored form (claim bounded_real with the certified gamma, P, margins).
    pub certificate: StoredCertificate,
    /// gamma at the SDP optimum, before the enlargement the f64 check needed.
    pub gamma_sdp: f64,
    /// Solver report.
    pub solve: SolveReport,
    /// Wall time of assembly, solve and check (s).
    pub elapsed_s: f64,
}

impl PhysicalCertificate {
    /// The certified gamma.
    pub fn gamma(&self) -> f64 {
        self.certificate.claim.gamma().expect("bounded-real claim")
    }

    /// The worst vertex margin (smallest slack).
    pub fn worst_vertex(&self) -> &crate::certificate::VertexMargin {
        self.certificate
            .vertices
            .iter()
            .min_by(|a, b| a.slack().total_cmp(&b.slack()))
            .expect("at least one vertex")
    }
}

/// The L2-gain search over the vertex systems: minimize gamma subject to `P >= margin I` and
/// the bounded-real matrix `<= -margin I` at every vertex, then issue the stored certificate
/// (its f64 check with the rounding allowances), enlarging gamma in relative steps (1e-9
/// doubling, up to `max_enlargement`) when the solver's point misses it, as the synthesis
/// certificate does (docs/synthesis.md §7). Returns `(gamma_sdp, certificate, report)`.
///
/// With `active_vertices` (default off) the SDP is first solved on a subset of the vertices and
/// grown by the vertices its P fails (docs/synthesis.md §11); the full problem is the
/// fallback. Either way the certificate is issued, and checked, on ALL `systems`.
pub fn find_l2_gain(
    loop_name: &str,
    systems: &[StateSpace],
    opts: &PhysicalOptions,
) -> Result<(f64, StoredCertificate, SolveReport)> {
    let first = systems
        .first()
        .ok_or_else(|| Error::invalid("physical certificate", "no vertex systems"))?;
    let (n, m, q) = (first.nx(), first.nu(), first.ny());
    for (i, s) in systems.iter().enumerate() {
        if (s.nx(), s.nu(), s.ny()) != (n, m, q) {
            return Err(Error::dimension(
                format!("physical-loop vertex {i}"),
                format!("{:?}", (n, m, q)),
                format!("{:?}", (s.nx(), s.nu(), s.ny())),
            ));
        }
    }
    let mut fell_back = None;
    if opts.active_vertices && systems.len() > 2 {
        match active_vertex_search(loop_name, systems, opts) {
            Ok(found) => return Ok(found),
            Err(why) => fell_back = Some(why),
        }
    }
    // the bounded-real SDP of the synthesis certificate, on all physical-loop vertices
    let (p, gamma_sdp, mut report) = super::certificate::solve_sdp(
        &format!("{loop_name} L2 gain"),
        systems,
        opts.margin,
        &opts.sdp,
    )?;
    if let Some(why) = fell_back {
        report.problem = format!(
            "{} (all {} vertices; the active-vertex search did not certify: {why})",
            report.problem,
            systems.len()
        );
    }
    let c = issue_enlarged(
        loop_name,
        systems,
        &p,
        gamma_sdp,
        opts.max_enlargement,
        &report,
    )?;
    Ok((gamma_sdp, c, report))
}

/// Issue the certificate of `(P, gamma)` on `systems` at the smallest `gamma_sdp (1 + step)`,
/// step doubling from 2e-9 up to `max_enlargement`, that passes the f64 check.
fn issue_enlarged(
    loop_name: &str,
    systems: &[StateSpace],
    p: &DMatrix<f64>,
    gamma_sdp: f64,
    max_enlargement: f64,
    report: &SolveReport,
) -> Result<StoredCertificate> {
    let mut gamma = gamma_sdp;
    let mut step = 1e-9;
    loop {
        match StoredCertificate::issue(loop_name, Claim::BoundedReal { gamma }, p, systems) {
            Ok(c) => return Ok(c),
            Err(e) => {
                step *= 2.0;
                if step > max_enlargement {
                    return Err(Error::numerical(
                        "physical-loop certificate",
                        format!(
                            "the solver's P misses the f64 check even with gamma enlarged by \
                             {max_enlargement:.1e} relative (solver {}): {e}",
                            report.status
                        ),
                    ));
                }
                gamma = gamma_sdp * (1.0 + step);
            }
        }
    }
}

/// Rounds of [`active_vertex_search`] before it gives up for the full problem.
const MAX_ACTIVE_ROUNDS: usize = 4;

/// A vertex outside the subset counts as satisfied when the subset's P passes its f64 check at
/// `gamma_S (1 + ACTIVE_GAMMA_TOL)`: the certified gamma then lies within about this relative
/// distance of the full problem's optimum (gamma_S is a lower bound of it).
const ACTIVE_GAMMA_TOL: f64 = 1e-6;

/// The active-vertex (constraint generation) route of [`find_l2_gain`]. Why: the solve time is
/// the factorization of Clarabel's KKT system, whose dense PSD blocks grow with the number of
/// vertex LMIs (docs/synthesis.md §11), while at the optimum only a few vertices bind. The
/// subset's optimum gamma_S is a lower bound of the full optimum; a P that passes the f64 check
/// on every vertex at gamma_S (1 + enlargement) therefore certifies a gamma within the
/// enlargement of the full optimum. Start: the vertex of largest frozen H-infinity norm;
/// each round adds every vertex the f64 check fails at `gamma_S (1 + ACTIVE_GAMMA_TOL)`. `Err`
/// says why it stopped (the caller solves the full problem).
fn active_vertex_search(
    loop_name: &str,
    systems: &[StateSpace],
    opts: &PhysicalOptions,
) -> std::result::Result<(f64, StoredCertificate, SolveReport), String> {
    let mut worst = (0, f64::NEG_INFINITY);
    for (i, s) in systems.iter().enumerate() {
        let h = hinf_norm(s, 1e-6).map_err(|e| format!("frozen norm of vertex {i}: {e}"))?;
        if h.value > worst.1 {
            worst = (i, h.value);
        }
    }
    let mut active = vec![worst.0];
    let (mut iterations, mut solve_s, mut setup_s) = (0, 0.0, 0.0);
    for round in 1..=MAX_ACTIVE_ROUNDS {
        let subset: Vec<StateSpace> = active.iter().map(|&i| systems[i].clone()).collect();
        let (p, gamma_sdp, mut report) = super::certificate::solve_sdp(
            &format!("{loop_name} L2 gain"),
            &subset,
            opts.margin,
            &opts.sdp,
        )
        .map_err(|e| format!("round {round}, vertices {active:?}: {e}"))?;
        iterations += report.iterations;
        solve_s += report.solve_time_s;
        setup_s += report.setup_time_s;
        let limit = gamma_sdp * (1.0 + ACTIVE_GAMMA_TOL);
        let failing: Vec<usize> = (0..systems.len())
            .filter(|i| !active.contains(i))
            .filter(|&i| {
                !DefinitenessCheck::of(
                    &bounded_real_matrix(&systems[i], &p, limit),
                    Definiteness::Negative,
                    bounded_real_terms(&systems[i], &p, limit),
                )
                .passes()
            })
            .collect();
        if failing.is_empty() {
            report.problem = format!(
                "{} (active vertices {active:?} of {}, {round} rounds)",
                report.problem,
                systems.len()
            );
            report.iterations = iterations;
            report.solve_time_s = solve_s;
            report.setup_time_s = setup_s;
            let c = issue_enlarged(
                loop_name,
                systems,
                &p,
                gamma_sdp,
                opts.max_enlargement,
                &report,
            )
            .map_err(|e| format!("round {round}, vertices {active:?}: {e}"))?;
            return Ok((gamma_sdp, c, report));
        }
        active.extend(failing);
        active.sort_unstable();
        if active.len() == systems.len() {
            return Err(format!("round {round}: every vertex binds"));
        }
    }
    Err(format!(
        "{MAX_ACTIVE_ROUNDS} rounds without a P for every vertex (vertices {active:?})"
    ))
}

/// The physical-loop certificate of `which` for a controller file.
pub fn certify_box(
    file: &ControllerFile,
    which: PhysicalBox,
    opts: &PhysicalOptions,
) -> Result<PhysicalCertificate> {
    let t0 = Instant::now();
    let physical_loop = physical_loop_vertices(file, which)?;
    let (gamma_sdp, certificate, solve) =
        find_l2_gain(which.loop_name(), &physical_loop.vertices, opts)?;
    Ok(PhysicalCertificate {
        physical_loop,
        certificate,
        gamma_sdp,
        solve,
        elapsed_s: t0.elapsed().as_secs_f64(),
    })
}

/// The outcome of [`certify_physical_loop`]: the certificate of the largest box that
/// certifies, and why the uncertain box did not if it did not.
#[derive(Debug, Clone)]
pub struct PhysicalOutcome {
    /// The certificate (uncertain box, else nominal); `None` when neither certifies.
    pub certificate: Option<PhysicalCertificate>,
    /// One line per box that failed, with the reason (solver status or failed check).
    pub failures: Vec<(PhysicalBox, String)>,
}

/// Certify the FMU's physical loop (docs/simulation.md §7): the uncertain box first (T x
/// deltas, 16 vertices); if that fails (no common P, or the f64 check), say why and certify the
/// nominal loop (2 vertices). Errors other than a failed search (a malformed file) propagate.
pub fn certify_physical_loop(
    file: &ControllerFile,
    opts: &PhysicalOptions,
    log: &mut dyn FnMut(&str),
) -> Result<PhysicalOutcome> {
    let mut failures = Vec::new();
    for which in [PhysicalBox::Uncertain, PhysicalBox::Nominal] {
        log(&format!(
            "physical-loop certificate: {} vertices, {}",
            match which {
                PhysicalBox::Nominal => 2,
                PhysicalBox::Uncertain => 16,
            },
            which.describe()
        ));
        match certify_box(file, which, opts) {
            Ok(c) => {
                let w = c.worst_vertex();
                log(&format!(
 "physical-loop certificate: quadratically stable, L2 gain elevon_cmd -> alpha - alpha_desired <= {:.6} (SDP {:.6}, {} in {} iterations, {:.1} s); min eig P {:.3e} (allowance {:.1e}); worst vertex {} max eig {:.3e} (allowance {:.1e}); balancing cond {:.1e}",
                    c.gamma(),
                    c.gamma_sdp,
                    c.solve.status,
                    c.solve.iterations,
                    c.elapsed_s,
                    c.certificate.p_min_eig,
                    c.certificate.p_allowance,
                    w.vertex,
                    w.extreme_eig,
                    w.allowance,
                    c.physical_loop.scaling_condition()
                ));
                return Ok(PhysicalOutcome {
                    certificate: Some(c),
                    failures,
                });
            }
            Err(e @ (Error::Solver { .. } | Error::Numerical { .. })) => {
                log(&format!(
                    "physical-loop certificate of {which:?} box failed: {e}"
                ));
                failures.push((which, e.to_string()));
            }
            Err(e) => return Err(e),
        }
    }
    Ok(PhysicalOutcome {
        certificate: None,
        failures,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::linalg::eig_range;
    use crate::sim::fixture;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn controller() -> ControllerFile {
        // HYPERLPV_CONTROLLER=path: a synthesized controller; default: the test fixture
        match std::env::var("HYPERLPV_CONTROLLER") {
            Ok(p) if !p.is_empty() => {
                ControllerFile::from_json(&std::fs::read_to_string(p).unwrap()).unwrap()
            }
            _ => fixture::fixture_controller(),
        }
    }

    /// The certificate of the controller's physical loop over `which`: the one stored in the
    /// file when it carries one for that box (a synthesized controller: re-checked, not
    /// searched again), else searched now (the fixture).
    fn certified(which: PhysicalBox) -> (ControllerFile, PhysicalCertificate) {
        crate::sdp::single_threaded_blas();
        let file = controller();
        if let Some(stored) = file
            .certificates
            .physical_loop
            .as_ref()
            .filter(|c| c.loop_name == which.loop_name())
        {
            let physical_loop = physical_loop_vertices(&file, which).unwrap();
            let c = PhysicalCertificate {
                physical_loop,
                certificate: stored.clone(),
                gamma_sdp: f64::NAN,
                solve: SolveReport {
                    problem: "stored".into(),
                    status: crate::sdp::SdpStatus::Solved,
                    iterations: 0,
                    primal_residual: f64::NAN,
                    dual_residual: f64::NAN,
                    solve_time_s: 0.0,
                    setup_time_s: 0.0,
                    n_vars: 0,
                    n_rows: 0,
                    first_attempt: None,
                },
                elapsed_s: 0.0,
            };
            return (file, c);
        }
        let c = certify_box(&file, which, &PhysicalOptions::default()).unwrap();
        (file, c)
    }

    /// Issue, re-check from the file, refuse a perturbed P naming the vertex, and the
    /// independent route: at random interior (T, delta) the FMU's own assembly (not the
    /// interpolation) satisfies A'P + PA < 0 with the same P, its frozen eigenvalues are
    /// stable, and its frozen H-infinity norm is below the certified gamma.
    #[test]
    fn uncertain_box_certificate_rechecks_and_holds_inside_the_box() {
        let (file, c) = certified(PhysicalBox::Uncertain);
        let w = c.worst_vertex();
        eprintln!(
            "gamma {:.6} (sdp {:.6}), min eig P {:e} (allow {:e}), worst vertex {} {:e} \
             (allow {:e}), cond scaling {:e}, defect {:e}, {} iterations, {:.2} s",
            c.gamma(),
            c.gamma_sdp,
            c.certificate.p_min_eig,
            c.certificate.p_allowance,
            w.vertex,
            w.extreme_eig,
            w.allowance,
            c.physical_loop.scaling_condition(),
            c.physical_loop.multi_affine_defect,
            c.solve.iterations,
            c.elapsed_s
        );
        assert_eq!(c.certificate.vertices.len(), 16);
        // the re-check rebuilds the systems from the file alone
        let rebuilt = physical_loop_vertices(&file, PhysicalBox::Uncertain).unwrap();
        c.certificate.recheck(&rebuilt.vertices).unwrap();
        // independent route
        let p = c.certificate.p_matrix().unwrap();
        let pbox = &rebuilt.parameters;
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut worst_lyap = f64::NEG_INFINITY;
        for _ in 0..40 {
            let theta: Vec<f64> = (0..pbox.len())
                .map(|k| {
                    pbox.lower()[k] + rng.random::<f64>() * (pbox.upper()[k] - pbox.lower()[k])
                })
                .collect();
            let s = rebuilt.system_at(&file, &theta).unwrap();
            let pa = &p * &s.a;
            let lyap = eig_range(&(&pa + pa.transpose())).1;
            worst_lyap = worst_lyap.max(lyap);
            assert!(lyap < 0.0, "A'P + PA not negative at {theta:?}: {lyap:e}");
            let sa =
                s.a.complex_eigenvalues()
                    .iter()
                    .map(|z| z.re)
                    .fold(f64::MIN, f64::max);
            assert!(sa < 0.0, "frozen loop unstable at {theta:?}: {sa:e}");
            let h = crate::lti::hinf::hinf_norm(&s, 1e-6).unwrap();
            assert!(
                h.value <= c.gamma(),
                "frozen norm {} > gamma {} at {theta:?}",
                h.value,
                c.gamma()
            );
        }
        eprintln!("worst interior lambda_max(A'P + PA) = {worst_lyap:e}");
        // a perturbed P (still positive definite: a large weight on one state) is refused,
        // naming the vertex
        let mut bad = c.certificate.clone();
        let big = 1e3 * p.norm();
        bad.p[0][0] += big;
        assert!(eig_range(&bad.p_matrix().unwrap()).0 > 0.0);
        let e = bad.recheck(&rebuilt.vertices).unwrap_err().to_string();
        assert!(e.contains("vertex") && e.contains("bounded-real"), "{e}");
        eprintln!("perturbed P: {e}");
    }

    /// Negative case: a destabilizing modification of the controller (its state matrix
    /// shifted by +100 I, which puts closed-loop poles in the right half-plane) is refused by
    /// the certificate's re-check (naming a vertex), and the search on the modified file finds
    /// no certificate. The certificate is the uncertain box's (stored in a synthesized file,
    /// so no SDP here): the nominal box's 2-vertex SDP ends NumericalError for the default
    /// design since the explicit vertex controllers (docs/synthesis.md §5.1), while the
    /// uncertain box, the one the FMU ships, certifies.
    #[test]
    fn destabilized_controller_is_refused() {
        let (file, c) = certified(PhysicalBox::Uncertain);
        let mut bad = file.clone();
        for v in &mut bad.vertices {
            for (i, row) in v.controller.A.iter_mut().enumerate() {
                row[i] += 100.0;
            }
        }
        let l = physical_loop_vertices(&bad, PhysicalBox::Uncertain).unwrap();
        let unstable = l
            .vertices
            .iter()
            .any(|s| s.a.complex_eigenvalues().iter().any(|z| z.re >= 0.0));
        assert!(unstable, "the modification should destabilize the loop");
        let e = c.certificate.recheck(&l.vertices).unwrap_err().to_string();
        assert!(e.contains("vertex"), "{e}");
        let found = certify_box(&bad, PhysicalBox::Nominal, &PhysicalOptions::default());
        assert!(
            found.is_err(),
            "a certificate for the modified loop (unstable: {unstable})"
        );
        eprintln!(
            "unstable vertex loop: {unstable}; search: {}",
            found.unwrap_err()
        );
    }
    /// The active-vertex route against the full SDP (the independent route) on random
    /// vertex systems: the same gamma within 1e-5 relative, and both certificates re-check on
    /// every vertex.
    #[test]
    fn active_vertex_search_matches_the_full_problem() {
        crate::sdp::single_threaded_blas();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let n = 4;
        let mut r = |s: f64| -> f64 { s * (2.0 * rng.random::<f64>() - 1.0) };
        let a0 = DMatrix::from_fn(n, n, |i, j| if i == j { -2.0 } else { r(1.0) });
        let b = DMatrix::from_fn(n, 1, |_, _| r(1.0));
        let c = DMatrix::from_fn(1, n, |_, _| r(1.0));
        let systems: Vec<StateSpace> = (0..8)
            .map(|_| {
                let a = &a0 + DMatrix::from_fn(n, n, |_, _| r(0.3));
                StateSpace::new(a, b.clone(), c.clone(), DMatrix::zeros(1, 1)).unwrap()
            })
            .collect();
        assert!(systems.iter().all(|s| s.is_stable(0.0)));
        let full_opts = PhysicalOptions {
            active_vertices: false,
            ..PhysicalOptions::default()
        };
        let (g_full, c_full, _) = find_l2_gain("test", &systems, &full_opts).unwrap();
        let active_opts = PhysicalOptions {
            active_vertices: true,
            ..PhysicalOptions::default()
        };
        let (g_act, c_act, rep) = find_l2_gain("test", &systems, &active_opts).unwrap();
        eprintln!("full {g_full:.9}, active {g_act:.9}: {}", rep.problem);
        assert!(rep.problem.contains("active vertices"), "{}", rep.problem);
        let (gf, ga) = (c_full.claim.gamma().unwrap(), c_act.claim.gamma().unwrap());
        assert!((ga - gf).abs() <= 1e-5 * gf, "active {ga} vs full {gf}");
        c_full.recheck(&systems).unwrap();
        c_act.recheck(&systems).unwrap();
    }

    /// Measurement run: `HYPERLPV_CONTROLLER=target/controller.json cargo test --release --lib
    /// synthesis::physical::tests::measure -- --ignored --nocapture` (PHYS_BOX=nominal|uncertain,
    /// PHYS_CHORDAL=0/1, PHYS_ACTIVE=0/1, PHYS_VERBOSE=1).
    #[test]
    #[ignore]
    fn measure() {
        crate::sdp::single_threaded_blas();
        let flag =
            |name: &str, default: bool| std::env::var(name).map(|v| v == "1").unwrap_or(default);
        let file = controller();
        let opts = PhysicalOptions {
            sdp: SdpSettings {
                chordal: flag("PHYS_CHORDAL", true),
                verbose: flag("PHYS_VERBOSE", false),
                ..SdpSettings::default()
            },
            active_vertices: flag("PHYS_ACTIVE", false),
            ..Default::default()
        };
        let boxes = match std::env::var("PHYS_BOX").as_deref() {
            Ok("nominal") => vec![PhysicalBox::Nominal],
            Ok("uncertain") => vec![PhysicalBox::Uncertain],
            _ => vec![PhysicalBox::Nominal, PhysicalBox::Uncertain],
        };
        for which in boxes {
            match certify_box(&file, which, &opts) {
                Ok(c) => {
                    let w = c.worst_vertex();
                    println!(
                        "{which:?}: n {}, gamma {:.6} (sdp {:.6}), {} {} it, {:.2} s (clarabel \
                         {:.2} s), min eig P {:e} allow {:e}, worst vertex {} {:e} allow {:e}, \
                         cond scaling {:e}, defect {:e}",
                        c.physical_loop.vertices[0].nx(),
                        c.gamma(),
                        c.gamma_sdp,
                        c.solve.status,
                        c.solve.iterations,
                        c.elapsed_s,
                        c.solve.solve_time_s,
                        c.certificate.p_min_eig,
                        c.certificate.p_allowance,
                        w.vertex,
                        w.extreme_eig,
                        w.allowance,
                        c.physical_loop.scaling_condition(),
                        c.physical_loop.multi_affine_defect
                    );
                }
                Err(e) => println!("{which:?}: failed: {e}"),
            }
        }
    }
}
