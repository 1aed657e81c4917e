//! The closed-loop analysis SDP of a rate-bounded gridded controller (docs/synthesis.md §13.7):
//! with the controllers fixed, find `P(T) = sum_k t^(p_k) P_k` with `P(T_j) > 0` and the
//! rate-bounded bounded-real LMI `< 0` at every grid point and rate extreme (the claim of
//! [`crate::rate_certificate`]). Used when the synthesis' own `X(t), Y` miss the f64 rounding
//! allowance (the synthesis LMIs are strict only by their margin).
//!
//! Both forms solve in the power-of-two state coordinates of
//! [`crate::lti::common_state_scaling`] (one scaling for all grid loops, exact) and store it
//! in the certificate as its check coordinates, so the f64 checks run where the SDP solved:
//! on the hypersonic rate design the unscaled loops (`||A||_F` 2.5e6) end the SDP in
//! NumericalError after one iteration, the scaled ones (4.3e3) do not.
//!
//! - [`certify_rate_at`] (the design's route): gamma fixed, maximize the depth `d` with
//!   `P(T_j) >= d I`, LMI `<= -d I` and `P(T_j) <= kappa I` (a bounded, strictly feasible
//!   problem whenever gamma is above the loops' optimum, so its point clears the allowance by
//!   as much as the loops allow);
//! - [`certify_rate`]: minimize gamma (the analysis optimum), then, if its point misses the
//!   allowance, one re-solve with the strict slack `10 max(largest allowance, largest miss)`,
//!   like the quadratic certificate (docs/synthesis.md §7).

use nalgebra::DMatrix;

use crate::error::{Error, Result};
use crate::lti::linalg::sym;
use crate::lti::{common_state_scaling, congruence_diag, scale_states, StateSpace};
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

impl AnalysisProblem<'_> {
    /// The check coordinates of this problem's loops (module docs).
    pub fn check_scaling(&self) -> Vec<f64> {
        common_state_scaling(self.loops)
    }

    /// The certificate of `pk` at `gamma` on this problem's grid, basis and rate box, checked in
    /// the coordinates `check_scaling`, before any check.
    fn unissued(
        &self,
        loop_name: &str,
        variant: &str,
        gamma: f64,
        pk: &[DMatrix<f64>],
        check_scaling: &[f64],
    ) -> RateBoundedCertificate {
        RateBoundedCertificate::unissued(
            loop_name,
            gamma,
            self.rate_bound,
            self.normalization,
            self.basis_powers.to_vec(),
            pk,
            variant,
        )
        .with_check_scaling(check_scaling.to_vec())
    }
}

/// What one analysis SDP optimizes.
#[derive(Debug, Clone, Copy)]
enum Objective {
    /// Minimize gamma with every LMI strict by `slack`.
    MinGamma { slack: f64 },
    /// gamma fixed; maximize the common depth with `P <= kappa I`.
    MaxDepth { gamma: f64, kappa: f64 },
}

/// One solve in the check coordinates `t`: `(P_k in the file's coordinates, gamma or depth,
/// report)`.
fn solve(
    pr: &AnalysisProblem,
    t: &[f64],
    objective: Objective,
    settings: &SdpSettings,
) -> Result<(Vec<DMatrix<f64>>, f64, SolveReport)> {
    let loops: Vec<StateSpace> = pr.loops.iter().map(|s| scale_states(s, t)).collect();
    let s0 = &loops[0];
    let (n, m, q) = (s0.nx(), s0.nu(), s0.ny());
    let mut sdp = Sdp::new();
    let pk: Vec<_> = pr.basis_powers.iter().map(|_| sdp.symmetric(n)).collect();
    let v = sdp.scalar();
    // v is gamma (minimized) or the depth d (maximized, as `+ d I` on an NSD matrix and
    // `- d I` on a PSD one)
    let (depth, slack) = match objective {
        Objective::MinGamma { slack } => {
            sdp.minimize_scalar(&v, 1.0);
            (None, slack)
        }
        Objective::MaxDepth { .. } => {
            sdp.minimize_scalar(&v, -1.0);
            (Some(&v), 0.0)
        }
    };
    let neg_gamma = |k: usize| match objective {
        Objective::MinGamma { .. } => AffineMat::scaled_identity(&v, k, -1.0),
        Objective::MaxDepth { gamma, .. } => {
            AffineMat::constant(&(DMatrix::identity(k, k) * -gamma))
        }
    };
    let [mid, half] = pr.normalization;
    let combine = |c: &[f64]| {
        pk.iter()
            .zip(c)
            .fold(AffineMat::zeros(n, n), |acc, (v, &ck)| {
                acc.add(&v.expr().scale(ck))
            })
    };
    for (j, (s, &theta)) in loops.iter().zip(pr.points).enumerate() {
        let tn = (theta - mid) / half;
        let (f, _) = basis_values(pr.basis_powers, tn, 0.0);
        let p = combine(&f);
        let mut pl = Lmi::new(n);
        pl.add(0, 0, &p)?;
        if let Some(d) = depth {
            pl.add(0, 0, &AffineMat::scaled_identity(d, n, -1.0))?;
        }
        sdp.constrain(&format!("P > 0 point {j}"), pl, Sense::Psd, slack);
        if let Objective::MaxDepth { kappa, .. } = objective {
            let mut pu = Lmi::new(n);
            pu.add(0, 0, &p.add_const(&(DMatrix::identity(n, n) * -kappa)))?;
            sdp.constrain(&format!("P <= kappa I point {j}"), pu, Sense::Nsd, 0.0);
        }
        for (e, rate) in [-pr.rate_bound, pr.rate_bound].into_iter().enumerate() {
            let (_, df) = basis_values(pr.basis_powers, tn, rate / half);
            let pd = combine(&df);
            let mut l = Lmi::new(n + m + q);
            l.add(0, 0, &p.rmul(&s.a).he().add(&pd))?;
            l.add(n, 0, &p.rmul(&s.b).transpose())?;
            l.add(n, n, &neg_gamma(m))?;
            l.add(n + m, 0, &AffineMat::constant(&s.c))?;
            l.add(n + m, n, &AffineMat::constant(&s.d))?;
            l.add(n + m, n + m, &neg_gamma(q))?;
            if let Some(d) = depth {
                l.add(0, 0, &AffineMat::scaled_identity(d, n + m + q, 1.0))?;
            }
            sdp.constrain(
                &format!("rate-bounded analysis point {j} rate extreme {e}"),
                l,
                Sense::Nsd,
                slack,
            );
        }
    }
    let name = match objective {
        Objective::MinGamma { .. } => "rate-bounded closed-loop analysis (certificate)",
        Objective::MaxDepth { .. } => {
            "rate-bounded closed-loop analysis at fixed gamma (certificate)"
        }
    };
    let sol = sdp.solve(name, settings)?;
    let report = SolveReport::from(name, &sol);
    // back to the file's coordinates: P = T^-1 P_z T^-1 (exact, powers of two)
    let inv: Vec<f64> = t.iter().map(|x| 1.0 / x).collect();
    Ok((
        pk.iter()
            .map(|v| congruence_diag(&sym(&sol.value(v)), &inv))
            .collect(),
        sol.scalar(&v),
        report,
    ))
}

/// The certificate at gamma with the P_k found by [`Objective::MaxDepth`] (module docs):
/// returns the certificate and the solve; `Err` when the depth is not positive or the point
/// misses an f64 check (the refusal names it).
pub fn certify_rate_at(
    loop_name: &str,
    variant: &str,
    pr: &AnalysisProblem,
    gamma: f64,
    kappa: f64,
    settings: &SdpSettings,
    log: &mut dyn FnMut(&str),
) -> Result<(RateBoundedCertificate, SolveReport)> {
    let t = pr.check_scaling();
    let (pk, depth, r) = solve(pr, &t, Objective::MaxDepth { gamma, kappa }, settings)?;
    log(&format!(
        "rate-bounded analysis SDP at gamma {gamma:.6}: depth {depth:.3e} in the check \
         coordinates, P <= {kappa:e} I ({}, {} iterations, {:.1} s)",
        r.status, r.iterations, r.solve_time_s
    ));
    if depth.is_nan() || depth <= 0.0 {
        return Err(Error::numerical(
            "rate-bounded certificate",
            format!("no strictly feasible P(T) at gamma {gamma}: the largest depth is {depth:e}"),
        ));
    }
    let c = pr
        .unissued(loop_name, variant, gamma, &pk, &t)
        .issue(pr.points, pr.loops)?;
    Ok((c, r))
}

/// The certificate of the smallest gamma in `gamma0 (1 + step)`, step doubling from 1e-9 to
/// 1e-3, that passes every f64 check in the check coordinates `check_scaling`; `Err` the last
/// refusal.
pub fn issue_enlarged(
    loop_name: &str,
    variant: &str,
    pr: &AnalysisProblem,
    pk: &[DMatrix<f64>],
    gamma0: f64,
    check_scaling: &[f64],
) -> std::result::Result<RateBoundedCertificate, Error> {
    let mut step = 0.0;
    loop {
        let r = pr
            .unissued(loop_name, variant, gamma0 * (1.0 + step), pk, check_scaling)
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
    let t = pr.check_scaling();
    let (pk, g1, r1) = solve(pr, &t, Objective::MinGamma { slack: 1e-9 }, settings)?;
    log(&format!(
        "rate-bounded analysis SDP: gamma = {g1:.6} ({}, {} iterations, {:.1} s)",
        r1.status, r1.iterations, r1.solve_time_s
    ));
    let first = match issue_enlarged(loop_name, variant, pr, &pk, g1, &t) {
        Ok(c) => return Ok((c, vec![r1])),
        Err(e) => e,
    };
    // the strict slack: 10 x the larger of the largest allowance and the largest miss of the
    // first point, as the quadratic certificate (docs/synthesis.md §7.1)
    let m = pr
        .unissued(loop_name, variant, g1, &pk, &t)
        .margins_unchecked(pr.points, pr.loops)?;
    let largest = m.iter().map(|c| c.allowance).fold(0.0, f64::max);
    let miss = m.iter().map(|c| -c.slack()).fold(0.0, f64::max);
    let s = 10.0 * largest.max(miss);
    log(&format!(
        "rate-bounded analysis SDP: first point refused ({first}); re-solve with strict slack {s:.3e}"
    ));
    let (pk2, g2, r2) = solve(pr, &t, Objective::MinGamma { slack: s }, settings)?;
    log(&format!(
        "rate-bounded analysis SDP (strict slack): gamma = {g2:.6} ({}, {} iterations, {:.1} s)",
        r2.status, r2.iterations, r2.solve_time_s
    ));
    let c = issue_enlarged(loop_name, variant, pr, &pk2, g2, &t).map_err(|e| {
        Error::numerical(
            "rate-bounded certificate",
            format!("first solve: {first}; strict-slack re-solve: {e}"),
        )
    })?;
    Ok((c, vec![r1, r2]))
}
