//! The closed-loop analysis SDP of a rate-bounded gridded controller (docs/synthesis.md §13.7):
//! with the controllers fixed, find `P(T) = sum_k t^(p_k) P_k` and the smallest gamma with
//! `P(T_j) >= slack I` and the rate-bounded bounded-real LMI `<= -slack I` at every grid point
//! and rate extreme (the claim of [`crate::rate_certificate`]). Used when the synthesis' own
//! `X(t), Y` miss the f64 rounding allowance (the synthesis LMIs are strict only by their
//! margin): like the quadratic certificate (docs/synthesis.md §7), a first solve at a tiny
//! margin, then, if its point misses the allowance, one re-solve with the strict slack
//! `10 max(largest allowance, largest miss)`.

use nalgebra::DMatrix;

use crate::error::{Error, Result};
use crate::lti::linalg::sym;
use crate::lti::StateSpace;
use crate::rate_certificate::{basis_values, RateBoundedCertificate};
use crate::sdp::{AffineMat, Lmi, Sdp, SdpSettings, Sense};
use crate::synthesis::report::SolveReport;

/// The problem: the loops at the grid points, the basis and the rate box.
pub struct AnalysisProblem<'a> {
    /// The closed loop w -> z at each grid point.
    pub loops: &'a [StateSpace],
    /// The grid points (parameter units).
    pub points: &'a [f64],
    /// `[center, half_width]` of the normalized parameter.
    pub normalization: [f64; 2],
    /// Basis powers of the normalized parameter.
    pub basis_powers: &'a [u32],
    /// `|d theta/dt| <= rate_bound`.
    pub rate_bound: f64,
}

/// One solve: `(P_k, gamma, report)`.
fn solve(
    pr: &AnalysisProblem,
    slack: f64,
    settings: &SdpSettings,
) -> Result<(Vec<DMatrix<f64>>, f64, SolveReport)> {
    let s0 = &pr.loops[0];
    let (n, m, q) = (s0.nx(), s0.nu(), s0.ny());
    let mut sdp = Sdp::new();
    let pk: Vec<_> = pr.basis_powers.iter().map(|_| sdp.symmetric(n)).collect();
    let g = sdp.scalar();
    sdp.minimize_scalar(&g, 1.0);
    let [mid, half] = pr.normalization;
    let combine = |c: &[f64]| {
        pk.iter()
            .zip(c)
            .fold(AffineMat::zeros(n, n), |acc, (v, &ck)| {
                acc.add(&v.expr().scale(ck))
            })
    };
    for (j, (s, &theta)) in pr.loops.iter().zip(pr.points).enumerate() {
        let t = (theta - mid) / half;
        let (f, _) = basis_values(pr.basis_powers, t, 0.0);
        let p = combine(&f);
        let mut pl = Lmi::new(n);
        pl.add(0, 0, &p)?;
        sdp.constrain(&format!("P > 0 point {j}"), pl, Sense::Psd, slack);
        for (e, rate) in [-pr.rate_bound, pr.rate_bound].into_iter().enumerate() {
            let (_, df) = basis_values(pr.basis_powers, t, rate / half);
            let pd = combine(&df);
            let mut l = Lmi::new(n + m + q);
            l.add(0, 0, &p.rmul(&s.a).he().add(&pd))?;
            l.add(n, 0, &p.rmul(&s.b).transpose())?;
            l.add(n, n, &AffineMat::scaled_identity(&g, m, -1.0))?;
            l.add(n + m, 0, &AffineMat::constant(&s.c))?;
            l.add(n + m, n, &AffineMat::constant(&s.d))?;
            l.add(n + m, n + m, &AffineMat::scaled_identity(&g, q, -1.0))?;
            sdp.constrain(
                &format!("rate-bounded analysis point {j} rate extreme {e}"),
                l,
                Sense::Nsd,
                slack,
            );
        }
    }
    let name = "rate-bounded closed-loop analysis (certificate)";
    let sol = sdp.solve(name, settings)?;
    let report = SolveReport::from(name, &sol);
    Ok((
        pk.iter().map(|v| sym(&sol.value(v))).collect(),
        sol.scalar(&g),
        report,
    ))
}

/// The certificate of the smallest gamma in `gamma_sdp (1 + step)`, step doubling from 1e-9 to
/// 1e-3, that passes every f64 check; `Err` the last refusal.
pub fn issue_enlarged(
    loop_name: &str,
    variant: &str,
    pr: &AnalysisProblem,
    pk: &[DMatrix<f64>],
    gamma0: f64,
) -> std::result::Result<RateBoundedCertificate, Error> {
    let mut step = 0.0;
    loop {
        let r = RateBoundedCertificate::unissued(
            loop_name,
            gamma0 * (1.0 + step),
            pr.rate_bound,
            pr.normalization,
            pr.basis_powers.to_vec(),
            pk,
            variant,
        )
        .issue(pr.points, pr.loops);
        match r {
            Ok(c) => return Ok(c),
            Err(e) => {
                step = if step == 0.0 { 1e-9 } else { 2.0 * step };
                if step > 1e-3 {
                    return Err(e);
                }
            }
        }
    }
}

/// Minimize gamma over `P(T)` on the basis for the fixed loops, then issue the certificate
/// (first solve, else one strict-slack re-solve). Returns the certificate and the solves.
pub fn certify_rate(
    loop_name: &str,
    variant: &str,
    pr: &AnalysisProblem,
    settings: &SdpSettings,
    log: &mut dyn FnMut(&str),
) -> Result<(RateBoundedCertificate, Vec<SolveReport>)> {
    let (pk, g1, r1) = solve(pr, 1e-9, settings)?;
    log(&format!(
        "rate-bounded analysis SDP: gamma = {g1:.6} ({}, {} iterations, {:.1} s)",
        r1.status, r1.iterations, r1.solve_time_s
    ));
    let first = match issue_enlarged(loop_name, variant, pr, &pk, g1) {
        Ok(c) => return Ok((c, vec![r1])),
        Err(e) => e,
    };
    // the strict slack: 10 x the larger of the largest allowance and the largest miss of the
    // first point, as the quadratic certificate (docs/synthesis.md §7.1)
    let probe = RateBoundedCertificate::unissued(
        loop_name,
        g1,
        pr.rate_bound,
        pr.normalization,
        pr.basis_powers.to_vec(),
        &pk,
        variant,
    );
    let m = probe.margins_unchecked(pr.points, pr.loops)?;
    let largest = m.iter().map(|c| c.allowance).fold(0.0, f64::max);
    let miss = m.iter().map(|c| -c.slack()).fold(0.0, f64::max);
    let s = 10.0 * largest.max(miss);
    log(&format!(
        "rate-bounded analysis SDP: first point refused ({first}); re-solve with strict slack {s:.3e}"
    ));
    let (pk2, g2, r2) = solve(pr, s, settings)?;
    log(&format!(
        "rate-bounded analysis SDP (strict slack): gamma = {g2:.6} ({}, {} iterations, {:.1} s)",
        r2.status, r2.iterations, r2.solve_time_s
    ));
    let c = issue_enlarged(loop_name, variant, pr, &pk2, g2).map_err(|e| {
        Error::numerical(
            "rate-bounded certificate",
            format!("first solve: {first}; strict-slack re-solve: {e}"),
        )
    })?;
    Ok((c, vec![r1, r2]))
}
