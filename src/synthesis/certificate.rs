//! The independent certificate (module docs of [`crate::synthesis`]): the closed-loop
//! bounded-real LMI with one `P` for every vertex closed loop, checked a posteriori in f64
//! against the rounding allowance of docs/synthesis.md §7.1.

use nalgebra::DMatrix;

use super::report::SolveReport;
use crate::certificate::{Claim, StoredCertificate};
use crate::error::{Error, Result};
use crate::lti::bounded_real::{bounded_real_matrix, bounded_real_terms};
use crate::lti::linalg::sym;
use crate::lti::rounding::{frobenius, Definiteness, DefinitenessCheck};
use crate::lti::StateSpace;
use crate::sdp::{AffineMat, Lmi, Sdp, SdpSettings, Sense};

/// Options of [`certify`].
#[derive(Debug, Clone, PartialEq)]
pub struct CertifyOptions {
    /// Strictness margin of the first SDP solve's constraints.
    pub margin: f64,
    /// Largest total relative enlargement of gamma in the a-posteriori check.
    pub max_enlargement: f64,
    /// The strict slack of the re-solve, as a multiple of the larger of the largest rounding
    /// allowance and the largest miss of the first point (docs/synthesis.md §7.1): the re-solve
    /// asks for `LMI <= -s I`, `P >= s I`.
    pub strict_slack_factor: f64,
    /// Settings of the certificate SDP solve.
    pub sdp: SdpSettings,
}

impl Default for CertifyOptions {
    fn default() -> Self {
        CertifyOptions {
            margin: 1e-9,
            max_enlargement: 1e-3,
            strict_slack_factor: 10.0,
            sdp: SdpSettings::default(),
        }
    }
}

/// A checked bounded-real certificate: one `P` for every vertex closed loop.
#[derive(Debug, Clone)]
pub struct Certificate {
    /// The certified gamma (checked in f64 by eigenvalues against the rounding allowance).
    pub gamma: f64,
    /// gamma returned by the accepted SDP solve, before the a-posteriori enlargement (`None`
    /// when no SDP ran).
    pub gamma_sdp: Option<f64>,
    /// The common Lyapunov matrix P > 0 (closed-loop state coordinates: plant states, then
    /// controller states).
    pub p: DMatrix<f64>,
    /// The check of P > 0 (smallest eigenvalue and its rounding allowance).
    pub p_check: DefinitenessCheck,
    /// The bounded-real check per vertex at `gamma` (largest eigenvalue and allowance).
    pub vertex_checks: Vec<DefinitenessCheck>,
    /// The strict slack `s` of the re-solve, when the first point missed the allowance.
    pub strict_slack: Option<f64>,
    /// Solver report of the accepted certificate SDP solve; `None` when `P` came from elsewhere
    /// and only the f64 checks ran (a `P` derived from the D-K scaled certificate,
    /// docs/synthesis.md §12.7).
    pub solve: Option<SolveReport>,
    /// Where `P` came from (printed with the number).
    pub source: String,
}

impl Certificate {
    /// The smallest slack over P > 0 and every vertex check (> 0: accepted).
    pub fn min_slack(&self) -> f64 {
        self.vertex_checks
            .iter()
            .map(DefinitenessCheck::slack)
            .fold(self.p_check.slack(), f64::min)
    }

    /// The certificate as the controller file stores it, re-issued (checked again) by
    /// [`StoredCertificate::issue`] on `systems`.
    pub fn stored(&self, loop_name: &str, systems: &[StateSpace]) -> Result<StoredCertificate> {
        StoredCertificate::issue(
            loop_name,
            Claim::BoundedReal { gamma: self.gamma },
            &self.p,
            systems,
        )
    }
}

fn shapes(systems: &[StateSpace]) -> Result<(usize, usize, usize)> {
    let first = systems
        .first()
        .ok_or_else(|| Error::invalid("certify", "no closed-loop systems"))?;
    let (n, m, q) = (first.nx(), first.nu(), first.ny());
    for (i, s) in systems.iter().enumerate() {
        if (s.nx(), s.nu(), s.ny()) != (n, m, q) {
            return Err(Error::dimension(
                format!("closed loop {i}"),
                format!("{n} states, {m} inputs, {q} outputs"),
                format!("{} states, {} inputs, {} outputs", s.nx(), s.nu(), s.ny()),
            ));
        }
    }
    Ok((n, m, q))
}

/// The certificate SDP: minimize gamma s.t. the bounded-real LMI `<= -slack I` at every vertex
/// and `P >= slack I`.
pub(crate) fn solve_sdp(
    problem: &str,
    systems: &[StateSpace],
    slack: f64,
    settings: &SdpSettings,
) -> Result<(DMatrix<f64>, f64, SolveReport)> {
    let (n, m, q) = shapes(systems)?;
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
            &format!("closed-loop bounded-real vertex {i}"),
            f,
            Sense::Nsd,
            slack,
        );
    }
    let mut pl = Lmi::new(n);
    pl.add(0, 0, &pe)?;
    sdp.constrain("P > 0", pl, Sense::Psd, slack);
    let sol = sdp.solve(problem, settings)?;
    let report = SolveReport::from(problem, &sol);
    Ok((sym(&sol.value(&pv)), sol.scalar(&g), report))
}

/// The f64 checks of (P, gamma) with their allowances (docs/synthesis.md §7.1).
fn checks(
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

/// The accepted point of one solve: P > 0 with its allowance and the smallest gamma in
/// `gamma_sdp (1 + step)`, step doubling from 1e-9 up to `max_enlargement`, at which every
/// vertex passes (raising gamma deepens the -gamma I blocks). `Err` carries the worst checks.
fn accept(
    systems: &[StateSpace],
    p: &DMatrix<f64>,
    gamma_sdp: f64,
    max_enlargement: f64,
) -> std::result::Result<(f64, DefinitenessCheck, Vec<DefinitenessCheck>), String> {
    let (p_check, mut v) = checks(systems, p, gamma_sdp);
    if !p_check.passes() {
        return Err(format!(
            "P > 0 fails: smallest eigenvalue {:e}, rounding allowance {:e}",
            p_check.extreme_eig, p_check.allowance
        ));
    }
    let mut gamma = gamma_sdp;
    let mut step = 1e-9;
    loop {
        if v.iter().all(DefinitenessCheck::passes) {
            return Ok((gamma, p_check, v));
        }
        step *= 2.0;
        if step > max_enlargement {
            let worst = v
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.slack().total_cmp(&b.1.slack()))
                .map(|(i, c)| {
                    format!(
                        "vertex {i}: largest eigenvalue {:e}, allowance {:e}",
                        c.extreme_eig, c.allowance
                    )
                })
                .unwrap_or_default();
            return Err(format!(
                "the bounded-real matrix misses the rounding allowance even with gamma enlarged \
                 by {max_enlargement:.1e} relative ({worst})"
            ));
        }
        gamma = gamma_sdp * (1.0 + step);
        v = checks(systems, p, gamma).1;
    }
}

/// Minimum gamma of the bounded-real LMI with one `P` for all `systems`, checked a posteriori
/// in f64 against the rounding allowance of docs/synthesis.md §7.1. If the solver's point
/// misses the allowance (P > 0, or a vertex even after enlarging gamma by `max_enlargement`),
/// the SDP is re-solved once with the strict slack `s = strict_slack_factor * max(largest
/// allowance, largest miss of the first point)`. An SDP failure is an [`Error::Solver`]; a point that still
/// misses the allowance is an [`Error::Numerical`].
pub fn certify(systems: &[StateSpace], opts: &CertifyOptions) -> Result<Certificate> {
    let (p, gamma_sdp, report) = solve_sdp("certificate", systems, opts.margin, &opts.sdp)?;
    let first = match accept(systems, &p, gamma_sdp, opts.max_enlargement) {
        Ok((gamma, p_check, vertex_checks)) => {
            return Ok(Certificate {
                gamma,
                gamma_sdp: Some(gamma_sdp),
                p,
                p_check,
                vertex_checks,
                strict_slack: None,
                solve: Some(report),
                source: "certificate SDP".into(),
            })
        }
        Err(why) => why,
    };
    let (pc, vc) = checks(systems, &p, gamma_sdp);
    // s must clear both the rounding allowance and by how much the first point missed it (the
    // solver's own feasibility error, about its tolerance times the data): a slack of a few
    // allowances alone lies below what an interior-point solver resolves.
    let largest = vc.iter().map(|c| c.allowance).fold(pc.allowance, f64::max);
    let miss = vc.iter().map(|c| -c.slack()).fold(-pc.slack(), f64::max);
    let s = opts.strict_slack_factor * largest.max(miss);
    if !(s.is_finite() && s > opts.margin) {
        return Err(Error::numerical(
            "certify",
            format!(
                "{first} (solver {}); no usable strict slack ({s:e})",
                report.status
            ),
        ));
    }
    let (p2, gamma2, report2) = solve_sdp("certificate", systems, s, &opts.sdp)?;
    match accept(systems, &p2, gamma2, opts.max_enlargement) {
        Ok((gamma, p_check, vertex_checks)) => Ok(Certificate {
            gamma,
            gamma_sdp: Some(gamma2),
            p: p2,
            p_check,
            vertex_checks,
            strict_slack: Some(s),
            solve: Some(report2),
            source: "certificate SDP (strict-slack re-solve)".into(),
        }),
        Err(why) => Err(Error::numerical(
            "certify",
            format!(
                "first solve: {first} (solver {}); re-solve with strict slack {s:e}: {why} \
                 (solver {})",
                report.status, report2.status
            ),
        )),
    }
}
