//! H-infinity norm `||G||_inf = sup_w sigma_max(G(j w))` of a stable system by the
//! Bruinsma-Steinbuch algorithm (Bruinsma & Steinbuch 1990; Boyd, Balakrishnan & Kabamba
//! 1989): for `gamma > sigma_max(D)`, `gamma` is a singular value of `G(j w)` iff `j w` is
//! an eigenvalue of the Hamiltonian
//! `H(gamma) = [A + B R^-1 D^T C,  B R^-1 B^T;  -C^T (I + D R^-1 D^T) C,  -(A + B R^-1 D^T C)^T]`,
//! `R = gamma^2 I - D^T D`. A lower bound attained at a known frequency is raised to the
//! peak of sigma_max between consecutive crossings until `H((1 + 2 rtol) lb)` has no
//! imaginary eigenvalue, giving `lb <= ||G||_inf <= (1 + 2 rtol) lb`. When the iteration ends
//! otherwise (no trial frequency improves, or 100 iterations), the result says so
//! ([`HinfStatus`]) and carries the bracket it can prove (docs/analysis.md §1). A sweep is for
//! plots only.

use nalgebra::{Complex, DMatrix};

use super::balance::state_scaling;
use super::linalg::{sigma_max_complex, singular_values};
use super::ss::StateSpace;
use crate::error::{Error, Result};

/// Default relative tolerance of [`hinf_norm`] (docs/analysis.md §1).
pub const HINF_RTOL: f64 = 1e-6;

/// How the iteration of [`hinf_norm`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HinfStatus {
    /// `H((1 + 2 rtol) lb)` has no imaginary eigenvalue: `upper = (1 + 2 rtol) value`.
    Converged,
    /// Near-axis eigenvalues remained at which no trial frequency raised the lower bound
    /// (spurious, or a crossing the test cannot resolve): `upper` is the smallest of the
    /// enlarged levels `lb (1 + 2 rtol 10^k)`, k = 1..6, whose Hamiltonian has no imaginary
    /// eigenvalue, or infinite if none.
    NoImprovement,
    /// 100 iterations without convergence; `upper` found as for `NoImprovement`.
    IterationLimit,
}

/// Result of [`hinf_norm`]: a bracket `value <= ||G||_inf <= upper`, typed by how it ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HinfNorm {
    /// The lower bound `sigma_max(G(j w_peak))` (attained, so never above the true norm).
    pub value: f64,
    /// The upper bound (docs on [`HinfStatus`]); `(1 + 2 rtol) value` when converged.
    pub upper: f64,
    /// Frequency (rad/s) where `value` is attained; `f64::INFINITY` when the supremum is
    /// `sigma_max(D)` approached as `w -> inf`; 0 for a static gain.
    pub peak_frequency_rad_s: f64,
    /// How the iteration ended.
    pub status: HinfStatus,
}

impl HinfNorm {
    /// Whether the bracket closed to the requested tolerance.
    pub fn converged(&self) -> bool {
        self.status == HinfStatus::Converged
    }

    fn exact(value: f64, peak_frequency_rad_s: f64) -> Self {
        HinfNorm {
            value,
            upper: value,
            peak_frequency_rad_s,
            status: HinfStatus::Converged,
        }
    }
}

/// Largest singular value of `G(j w)`; `w = inf` gives `sigma_max(D)`.
pub fn sigma_max_at(sys: &StateSpace, w_rad_s: f64) -> Result<f64> {
    if w_rad_s.is_nan() {
        return Err(Error::invalid("w", "NaN frequency"));
    }
    sys.validate()?;
    if w_rad_s.is_infinite() {
        return Ok(singular_values(&sys.d, "sigma_max_at")?
            .first()
            .copied()
            .unwrap_or(0.0));
    }
    sigma_max_complex(&sys.freq_response(w_rad_s)?, "sigma_max_at")
}

/// `sigma_max(G(j w))` over a frequency list (for plots; not a norm computation).
pub fn sigma_sweep(sys: &StateSpace, freqs_rad_s: &[f64]) -> Result<Vec<f64>> {
    freqs_rad_s.iter().map(|&w| sigma_max_at(sys, w)).collect()
}

/// Margin under which A counts as not Hurwitz: `spectral abscissa >= -1e-12 max(1, |A|_F)`.
fn instability_margin(a: &DMatrix<f64>) -> f64 {
    1e-12 * a.norm().max(1.0)
}

/// H-infinity norm with relative tolerance `rtol` (use [`HINF_RTOL`]). Refuses
/// (`Error::Numerical`) an A that is not Hurwitz: the norm is then infinite, never reported
/// as a finite number.
pub fn hinf_norm(sys: &StateSpace, rtol: f64) -> Result<HinfNorm> {
    if !(rtol.is_finite() && rtol > 0.0 && rtol < 0.1) {
        return Err(Error::invalid(
            "rtol",
            format!("{rtol} (need 0 < rtol < 0.1)"),
        ));
    }
    sys.validate()?;
    let n = sys.nx();
    let sd = sigma_max_at(sys, f64::INFINITY)?;
    if n == 0 {
        return Ok(HinfNorm::exact(sd, 0.0));
    }
    let sa = sys.spectral_abscissa();
    if sa.is_nan() || sa >= -instability_margin(&sys.a) {
        return Err(Error::numerical(
            "hinf_norm",
            format!("unstable: H-infinity norm is infinite (spectral abscissa {sa:.3e})"),
        ));
    }
    // A power-of-2 diagonal state scaling (exact, TF unchanged) conditions the Hamiltonian.
    let (scaled, _) = state_scaling(sys);
    let sys = &scaled;
    // Initial lower bound: w = inf, w = 0, and each pole's |p| and Im(p).
    let (mut lb, mut wpk) = (sd, f64::INFINITY);
    let mut cands = vec![0.0];
    for p in sys.poles() {
        if p.im >= 0.0 {
            cands.push(p.norm());
            if p.im > 0.0 {
                cands.push(p.im);
            }
        }
    }
    for w in cands {
        let s = sigma_max_at(sys, w)?;
        if s > lb {
            (lb, wpk) = (s, w);
        }
    }
    if lb == 0.0 {
        // Degenerate: try a coarse sweep over the pole range before declaring G = 0.
        let wmax = sys.poles().iter().map(|p| p.norm()).fold(1.0, f64::max) * 1e3;
        for k in 0..200 {
            let w = wmax * 10f64.powf(-12.0 * k as f64 / 199.0);
            let s = sigma_max_at(sys, w)?;
            if s > lb {
                (lb, wpk) = (s, w);
            }
        }
        if lb == 0.0 {
            return Ok(HinfNorm::exact(0.0, 0.0));
        }
    }
    let mut status = HinfStatus::IterationLimit;
    for _iter in 0..100 {
        let gamma = (1.0 + 2.0 * rtol) * lb;
        let mut ws = imaginary_eigenfrequencies(sys, gamma)?;
        if ws.is_empty() {
            return Ok(HinfNorm {
                value: lb,
                upper: gamma,
                peak_frequency_rad_s: wpk,
                status: HinfStatus::Converged,
            });
        }
        ws.sort_by(f64::total_cmp);
        let mut trial: Vec<f64> = ws.windows(2).map(|p| 0.5 * (p[0] + p[1])).collect();
        trial.extend_from_slice(&ws);
        let mut improved = false;
        for w in trial {
            let s = sigma_max_at(sys, w)?;
            if s > lb {
                (lb, wpk) = (s, w);
                improved = true;
            }
        }
        if !improved {
            // Only near-axis eigenvalues that no evaluation confirms remain: not a proof that
            // gamma bounds the norm, so look for a level that does.
            status = HinfStatus::NoImprovement;
            break;
        }
    }
    let mut upper = f64::INFINITY;
    for k in 1..=6 {
        let gamma = lb * (1.0 + 2.0 * rtol * 10f64.powi(k));
        if imaginary_eigenfrequencies(sys, gamma)?.is_empty() {
            upper = gamma;
            break;
        }
    }
    Ok(HinfNorm {
        value: lb,
        upper,
        peak_frequency_rad_s: wpk,
        status,
    })
}

/// Frequencies `w >= 0` with `j w` (numerically) an eigenvalue of `H(gamma)`.
/// Deliberately loose test (`|Re| <= 1e-5 |lambda| + 1e-11 |H|`): a spurious hit only costs
/// an evaluation, a missed crossing would stop the iteration early.
fn imaginary_eigenfrequencies(sys: &StateSpace, gamma: f64) -> Result<Vec<f64>> {
    let (n, m, p) = (sys.nx(), sys.nu(), sys.ny());
    let (a, b, c, d) = (&sys.a, &sys.b, &sys.c, &sys.d);
    let r = DMatrix::identity(m, m) * (gamma * gamma) - d.transpose() * d;
    let r_lu = r.lu();
    let solve = |x: &DMatrix<f64>| {
        r_lu.solve(x)
            .ok_or_else(|| Error::numerical("hinf_norm", "gamma^2 I - D^T D singular"))
    };
    let rinv_dt_c = solve(&(d.transpose() * c))?;
    let rinv_bt = solve(&b.transpose())?;
    let rinv_dt = solve(&d.transpose())?;
    let a1 = a + b * &rinv_dt_c;
    let h12 = b * rinv_bt;
    let h21 = -(c.transpose() * (DMatrix::identity(p, p) + d * rinv_dt) * c);
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(&a1);
    h.view_mut((0, n), (n, n)).copy_from(&h12);
    h.view_mut((n, 0), (n, n)).copy_from(&h21);
    h.view_mut((n, n), (n, n)).copy_from(&(-a1.transpose()));
    let hn = h.norm();
    let schur = nalgebra::linalg::Schur::try_new(h, f64::EPSILON, 1000 * (2 * n + 10))
        .ok_or_else(|| Error::numerical("hinf_norm", "Hamiltonian eigenvalues did not converge"))?;
    let eig: Vec<Complex<f64>> = schur.complex_eigenvalues().iter().copied().collect();
    Ok(eig
        .iter()
        .filter(|l| l.im >= 0.0 && l.re.abs() <= 1e-5 * l.norm() + 1e-11 * hn)
        .map(|l| l.im)
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::ops::append;
    use crate::lti::tf::TransferFunction;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    fn second_order(k: f64, w: f64, z: f64) -> StateSpace {
        TransferFunction::new(vec![k * w * w], vec![1.0, 2.0 * z * w, w * w])
            .unwrap()
            .to_ss()
            .unwrap()
    }

    #[test]
    fn second_order_resonance_peak() {
        for &(k, w, z) in &[
            (1.0, 1.0, 0.05),
            (2.5, 17.6, 0.0268),
            (0.3, 300.0, 0.3),
            (1.0, 2.0, 0.6),
        ] {
            let h = hinf_norm(&second_order(k, w, z), HINF_RTOL).unwrap();
            let exact = k / (2.0 * z * (1.0 - z * z).sqrt());
            let wpk = w * (1.0 - 2.0 * z * z).sqrt();
            eprintln!("2nd order zeta {z}: rel err {:.2e}", rel(h.value, exact));
            assert!(
                rel(h.value, exact) <= 2e-6,
                "zeta {z}: {} vs {exact}",
                h.value
            );
            assert!(h.value <= exact * (1.0 + 1e-12));
            assert!(
                rel(h.peak_frequency_rad_s, wpk) < 1e-2,
                "{} vs {wpk}",
                h.peak_frequency_rad_s
            );
        }
    }

    #[test]
    fn first_order_peak_at_zero_and_infinity() {
        // 3/(s + 2): peak 1.5 at w = 0.
        let g = TransferFunction::new(vec![3.0], vec![1.0, 2.0])
            .unwrap()
            .to_ss()
            .unwrap();
        let h = hinf_norm(&g, HINF_RTOL).unwrap();
        assert!(rel(h.value, 1.5) < 1e-12 && h.peak_frequency_rad_s == 0.0);
        // (2s + 1)/(s + 1): |G| rises to 2 as w -> inf (D != 0).
        let g = TransferFunction::new(vec![2.0, 1.0], vec![1.0, 1.0])
            .unwrap()
            .to_ss()
            .unwrap();
        let h = hinf_norm(&g, HINF_RTOL).unwrap();
        assert!(rel(h.value, 2.0) < 1e-12 && h.peak_frequency_rad_s.is_infinite());
        // (s + 1)/(s + 2) + resonance: D != 0 and an interior peak.
        let lead = TransferFunction::new(vec![0.5, 1.0], vec![1.0, 2.0])
            .unwrap()
            .to_ss()
            .unwrap();
        let res = second_order(1.0, 5.0, 0.1);
        let both = crate::lti::ops::parallel(&lead, &res).unwrap();
        let h = hinf_norm(&both, HINF_RTOL).unwrap();
        let sweep = dense_peak(&both);
        assert!(h.value >= sweep * (1.0 - 2e-6) && rel(h.value, sweep) <= 1e-4);
    }

    #[test]
    fn pure_gain_and_mimo_diagonal() {
        let d = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 3.0, 4.0]);
        let g = StateSpace::gain(d.clone()).unwrap();
        let h = hinf_norm(&g, HINF_RTOL).unwrap();
        let smax = d.svd(false, false).singular_values.max();
        assert!(rel(h.value, smax) < 1e-14);
        // diag(peak 10.0125 at zeta 0.05, first-order 1.5, peak 1.0 static): max of channels.
        let g1 = second_order(1.0, 1.0, 0.05);
        let g2 = TransferFunction::new(vec![3.0], vec![1.0, 2.0])
            .unwrap()
            .to_ss()
            .unwrap();
        let g3 = second_order(0.2, 40.0, 0.01);
        let diag = append(&append(&g1, &g2), &g3);
        let h = hinf_norm(&diag, HINF_RTOL).unwrap();
        let e = [0.05f64, 0.01]
            .iter()
            .zip([1.0, 0.2])
            .map(|(z, k)| k / (2.0 * z * (1.0 - z * z).sqrt()))
            .fold(1.5, f64::max);
        assert!(rel(h.value, e) <= 2e-6, "{} vs {e}", h.value);
    }

    #[test]
    fn refuses_unstable_and_marginal() {
        for den in [vec![1.0, -1.0], vec![1.0, 0.0], vec![1.0, 0.0, 4.0]] {
            let g = TransferFunction::new(vec![1.0], den)
                .unwrap()
                .to_ss()
                .unwrap();
            let e = hinf_norm(&g, HINF_RTOL).unwrap_err();
            assert!(
                matches!(e, Error::Numerical { .. }) && e.to_string().contains("unstable"),
                "{e}"
            );
        }
        let g = second_order(1.0, 1.0, 0.5);
        assert!(hinf_norm(&g, 0.0).is_err() && hinf_norm(&g, f64::NAN).is_err());
    }

    /// Dense 20000-point log sweep of `f(log10 w)` over 1e-4..1e4 rad/s, refined by
    /// golden-section search (in log w) around the best grid point; also w = 0 and inf.
    fn dense_peak_of(f: &dyn Fn(f64) -> f64, at_zero: f64, at_inf: f64) -> f64 {
        let n = 20000;
        let lw: Vec<f64> = (0..n)
            .map(|k| -4.0 + 8.0 * k as f64 / (n - 1) as f64)
            .collect();
        let vals: Vec<f64> = lw.iter().map(|&l| f(l)).collect();
        let (kmax, &vmax) = vals
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .unwrap();
        let (mut lo, mut hi) = (lw[kmax.saturating_sub(1)], lw[(kmax + 1).min(n - 1)]);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
        let (mut f1, mut f2) = (f(x1), f(x2));
        for _ in 0..80 {
            if f1 > f2 {
                hi = x2;
                (x2, f2) = (x1, f1);
                x1 = hi - g * (hi - lo);
                f1 = f(x1);
            } else {
                lo = x1;
                (x1, f1) = (x2, f2);
                x2 = lo + g * (hi - lo);
                f2 = f(x2);
            }
        }
        vmax.max(f1).max(f2).max(at_zero).max(at_inf)
    }

    fn dense_peak(sys: &StateSpace) -> f64 {
        let f = |l: f64| sigma_max_at(sys, 10f64.powf(l)).unwrap();
        dense_peak_of(
            &f,
            sigma_max_at(sys, 0.0).unwrap(),
            sigma_max_at(sys, f64::INFINITY).unwrap(),
        )
    }

    #[test]
    fn random_40_state_mimo_against_dense_sweep() {
        // Dense 40-state 3x2 system A = T L T^-1 with L = diag of 20 modal blocks
        // [s -wd; wd s] (random frequencies 0.1..100 rad/s, damping 0.01..0.3) and a random
        // well-conditioned T. The sweep evaluates G(jw) = (C T) (jw I - L)^-1 (T^-1 B) + D
        // blockwise in closed form and sigma_max from the 2x2 Gram matrix: a route
        // independent of the Hamiltonian, the LU solve and the SVD.
        let mut rng = ChaCha8Rng::seed_from_u64(2024);
        let (n, m, p) = (40, 2, 3);
        let mut l = DMatrix::zeros(n, n);
        let mut blocks = Vec::new();
        for k in 0..n / 2 {
            let w: f64 = 10f64.powf(rng.random_range(-1.0..2.0));
            let z: f64 = 10f64.powf(rng.random_range(-2.0..-0.5));
            let (sg, wd) = (-z * w, w * (1.0 - z * z).sqrt());
            l[(2 * k, 2 * k)] = sg;
            l[(2 * k + 1, 2 * k + 1)] = sg;
            l[(2 * k, 2 * k + 1)] = -wd;
            l[(2 * k + 1, 2 * k)] = wd;
            blocks.push((sg, wd));
        }
        let t =
            DMatrix::identity(n, n) + DMatrix::from_fn(n, n, |_, _| rng.random_range(-0.1..0.1));
        let ti = t.clone().try_inverse().unwrap();
        let b = DMatrix::from_fn(n, m, |_, _| rng.random_range(-1.0..1.0));
        let c = DMatrix::from_fn(p, n, |_, _| rng.random_range(-1.0..1.0));
        let d = DMatrix::from_fn(p, m, |_, _| rng.random_range(-0.5..0.5));
        let sys = StateSpace::new(&t * &l * &ti, b.clone(), c.clone(), d.clone()).unwrap();
        let (ct, bt) = (&c * &t, &ti * &b);
        let eval = |w: f64| -> f64 {
            let s = Complex::new(0.0, w);
            let mut g: Vec<Complex<f64>> = (0..p * m)
                .map(|k| Complex::new(d[(k / m, k % m)], 0.0))
                .collect();
            for (k, &(sg, wd)) in blocks.iter().enumerate() {
                let (i0, i1) = (2 * k, 2 * k + 1);
                let e = s - sg;
                let det = e * e + wd * wd;
                let r = [[e / det, -wd / det], [wd / det, e / det]];
                for i in 0..p {
                    for j in 0..m {
                        let x = [bt[(i0, j)], bt[(i1, j)]];
                        let y = r[0][0] * x[0] + r[0][1] * x[1];
                        let yy = r[1][0] * x[0] + r[1][1] * x[1];
                        g[i * m + j] += y * ct[(i, i0)] + yy * ct[(i, i1)];
                    }
                }
            }
            // sigma_max^2 = largest eigenvalue of the 2x2 Hermitian G^* G.
            let (mut a11, mut a22, mut a12) = (0.0, 0.0, Complex::new(0.0, 0.0));
            for i in 0..p {
                let (g0, g1) = (g[i * m], g[i * m + 1]);
                a11 += g0.norm_sqr();
                a22 += g1.norm_sqr();
                a12 += g0.conj() * g1;
            }
            (0.5 * (a11 + a22) + (0.25 * (a11 - a22).powi(2) + a12.norm_sqr()).sqrt()).sqrt()
        };
        let h = hinf_norm(&sys, HINF_RTOL).unwrap();
        let f = |lw: f64| eval(10f64.powf(lw));
        let dmax = d.clone().svd(false, false).singular_values.max();
        let sweep = dense_peak_of(&f, eval(0.0), dmax);
        eprintln!(
            "hinf {} at {} rad/s; sweep {sweep}; rel {:.2e}",
            h.value,
            h.peak_frequency_rad_s,
            rel(h.value, sweep)
        );
        assert!(
            h.value >= sweep * (1.0 - 2e-6),
            "{} < sweep {sweep}",
            h.value
        );
        assert!((h.value - sweep).abs() <= 1e-4 * sweep);
        let at_peak = sigma_max_at(&sys, h.peak_frequency_rad_s).unwrap();
        assert!(rel(at_peak, h.value) < 1e-12);
        assert!(rel(eval(h.peak_frequency_rad_s), h.value) < 1e-9);
    }

    #[test]
    fn seed_weights_against_tf_sweep() {
        // docs/model.md §8 weights through their balanced realizations, against a dense sweep of the
        // rational function itself (Horner): W_k tends to 100 as w -> inf, W_p peaks near 1 rad/s.
        let wk = TransferFunction::from_zpk(&[-25.0, -1.0], &[-1000.0, -0.03], 100.0).unwrap();
        let wp = TransferFunction::from_zpk(&[-100.0, -0.01], &[-1.0, -1.0], 1.0).unwrap();
        for tf in [wk, wp] {
            let ss = tf.to_balanced_ss().unwrap();
            let h = hinf_norm(&ss, HINF_RTOL).unwrap();
            let f = |lw: f64| tf.eval(Complex::new(0.0, 10f64.powf(lw))).norm();
            let at_inf =
                (tf.num.len() == tf.den.len()) as u8 as f64 * (tf.num[0] / tf.den[0]).abs();
            let sweep = dense_peak_of(&f, tf.eval(Complex::new(0.0, 0.0)).norm(), at_inf);
            eprintln!(
                "weight hinf {} at {} rad/s, sweep {sweep}",
                h.value, h.peak_frequency_rad_s
            );
            assert!(h.value >= sweep * (1.0 - 2e-6) && rel(h.value, sweep) <= 1e-4);
        }
    }

    #[test]
    fn near_axis_mode_ends_early_and_reports_the_bracket() {
        // 1/(s + 1) (norm 1 at w = 0) beside a mode of damping 1e-7 with tiny gain (peak
        // 1e-9 / 2e-7 = 0.005): at gamma ~ 1 the Hamiltonian keeps eigenvalues next to that
        // pole, at |Re| = 1e-7 |lambda|, inside the imaginary-axis test, and sigma there is
        // far below 1, so no trial frequency improves and the loop exits early. The result
        // must say so and give a bracket that holds the true norm 1.
        let lag = TransferFunction::new(vec![1.0], vec![1.0, 1.0])
            .unwrap()
            .to_ss()
            .unwrap();
        let mode = second_order(1e-9, 3.0, 1e-7);
        let g = append(&lag, &mode);
        let h = hinf_norm(&g, HINF_RTOL).unwrap();
        eprintln!("near-axis case: {h:?}");
        assert_eq!(h.status, HinfStatus::NoImprovement, "{h:?}");
        assert!(!h.converged());
        assert!(rel(h.value, 1.0) < 1e-12 && h.value <= 1.0 + 1e-15, "{h:?}");
        assert!(h.upper >= 1.0, "{h:?}");
        // the same lag alone converges, with the bracket (1 + 2 rtol)
        let h = hinf_norm(&lag, HINF_RTOL).unwrap();
        assert!(
            h.converged() && h.upper == (1.0 + 2.0 * HINF_RTOL) * h.value,
            "{h:?}"
        );
    }

    #[test]
    fn sweep_helper() {
        let g = second_order(1.0, 1.0, 0.05);
        let s = sigma_sweep(&g, &[0.0, 1.0, f64::INFINITY]).unwrap();
        assert!((s[0] - 1.0).abs() < 1e-12 && (s[1] - 10.0).abs() < 1e-10 && s[2] == 0.0);
        assert!(sigma_max_at(&g, f64::NAN).is_err());
    }
}
