//! SISO rational transfer functions `G(s) = num(s) / den(s)` (coefficients highest power
//! first) and their realizations. Weights are specified this way; [`TransferFunction::to_balanced_ss`]
//! gives the well-conditioned realization the SDP needs (companion forms of weights with
//! widely spread poles, such as `W_k`, make interior-point solvers fail).

use nalgebra::{Complex, DMatrix};

use super::balance::{balanced_realization, state_scaling};
use super::ss::StateSpace;
use crate::error::{Error, Result};

/// A proper SISO transfer function; `den[0] != 0`, `deg num <= deg den`.
#[derive(Debug, Clone, PartialEq)]
pub struct TransferFunction {
    /// Numerator coefficients, highest power of s first.
    pub num: Vec<f64>,
    /// Denominator coefficients, highest power of s first (`den[0] != 0`).
    pub den: Vec<f64>,
}

impl TransferFunction {
    /// Build `num(s)/den(s)`. Leading zeros of `num` are dropped; refuses empty
    /// polynomials, a zero leading denominator coefficient, NaN/Inf and improper ratios.
    pub fn new(num: Vec<f64>, den: Vec<f64>) -> Result<Self> {
        if num.is_empty() {
            return Err(Error::invalid("num", "empty numerator"));
        }
        if den.is_empty() {
            return Err(Error::invalid("den", "empty denominator"));
        }
        for (name, p) in [("num", &num), ("den", &den)] {
            if let Some(v) = p.iter().find(|v| !v.is_finite()) {
                return Err(Error::NonFinite {
                    field: name.to_string(),
                    detail: format!("coefficient {v}"),
                });
            }
        }
        if den[0] == 0.0 {
            return Err(Error::invalid(
                "den",
                "leading coefficient is zero (strip it, or the degree is wrong)",
            ));
        }
        let first = num.iter().position(|&v| v != 0.0).unwrap_or(num.len() - 1);
        let num = num[first..].to_vec();
        if num.len() > den.len() {
            return Err(Error::invalid(
                "num",
                format!(
                    "improper transfer function: numerator degree {} > denominator degree {}",
                    num.len() - 1,
                    den.len() - 1
                ),
            ));
        }
        Ok(TransferFunction { num, den })
    }

    /// `gain * prod(s - z_i) / prod(s - p_j)` for real zeros and poles.
    pub fn from_zpk(zeros: &[f64], poles: &[f64], gain: f64) -> Result<Self> {
        let mut num = poly_from_roots(zeros);
        for v in num.iter_mut() {
            *v *= gain;
        }
        Self::new(num, poly_from_roots(poles))
    }

    /// Degree of the denominator (the McMillan degree when num and den are coprime).
    pub fn order(&self) -> usize {
        self.den.len() - 1
    }

    /// `G(s)` by Horner's rule (infinite / NaN at a pole).
    pub fn eval(&self, s: Complex<f64>) -> Complex<f64> {
        horner(&self.num, s) / horner(&self.den, s)
    }

    /// Controllable canonical realization: with `den` made monic, `a(s) = s^n + a_1 s^(n-1)
    /// + ... + a_n` and `num = d a(s) + b_1 s^(n-1) + ... + b_n`,
    /// `A = [-a_1 .. -a_n; I 0]`, `B = e_1`, `C = [b_1 .. b_n]`, `D = d`.
    /// Minimal when num and den are coprime. Poorly conditioned for spread poles: prefer
    /// [`Self::to_balanced_ss`] for numerical work.
    pub fn to_ss(&self) -> Result<StateSpace> {
        let n = self.order();
        let lead = self.den[0];
        let a: Vec<f64> = self.den.iter().map(|v| v / lead).collect();
        let mut b = vec![0.0; n + 1 - self.num.len()];
        b.extend(self.num.iter().map(|v| v / lead));
        let d = b[0];
        if n == 0 {
            return StateSpace::gain(DMatrix::from_element(1, 1, d));
        }
        let mut am = DMatrix::zeros(n, n);
        for j in 0..n {
            am[(0, j)] = -a[j + 1];
        }
        for i in 1..n {
            am[(i, i - 1)] = 1.0;
        }
        let mut bm = DMatrix::zeros(n, 1);
        bm[(0, 0)] = 1.0;
        let cm = DMatrix::from_fn(1, n, |_, j| b[j + 1] - d * a[j + 1]);
        StateSpace::new(am, bm, cm, DMatrix::from_element(1, 1, d))
    }

    /// Well-conditioned realization. Stable `G`: balanced (both Gramians equal and diagonal,
    /// see [`balanced_realization`]). Unstable or marginal `G` (Gramians do not exist), or a
    /// non-minimal `num/den`: the companion form with a diagonal power-of-2 state scaling
    /// ([`state_scaling`]) instead.
    pub fn to_balanced_ss(&self) -> Result<StateSpace> {
        let ss = self.to_ss()?;
        if ss.nx() == 0 {
            return Ok(ss);
        }
        if ss.is_stable(0.0) {
            if let Ok((bal, _)) = balanced_realization(&ss) {
                return Ok(bal);
            }
        }
        Ok(state_scaling(&ss).0)
    }
}

/// Coefficients (highest first) of `prod(s - r_i)`.
fn poly_from_roots(roots: &[f64]) -> Vec<f64> {
    let mut p = vec![1.0];
    for &r in roots {
        let mut q = vec![0.0; p.len() + 1];
        for (i, &c) in p.iter().enumerate() {
            q[i] += c;
            q[i + 1] -= r * c;
        }
        p = q;
    }
    p
}

fn horner(p: &[f64], s: Complex<f64>) -> Complex<f64> {
    p.iter().fold(Complex::new(0.0, 0.0), |acc, &c| acc * s + c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::lyap::{controllability_gramian, observability_gramian};

    fn w_k() -> TransferFunction {
        // docs/model.md §8: W_k = 100 (s + 25)(s + 1) / ((s + 1000)(s + 0.03)).
        TransferFunction::from_zpk(&[-25.0, -1.0], &[-1000.0, -0.03], 100.0).unwrap()
    }

    fn logspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
        (0..n)
            .map(|k| 10f64.powf(lo + (hi - lo) * k as f64 / (n - 1) as f64))
            .collect()
    }

    #[test]
    fn new_refuses_bad_input() {
        assert!(TransferFunction::new(vec![], vec![1.0]).is_err());
        assert!(TransferFunction::new(vec![1.0], vec![]).is_err());
        assert!(TransferFunction::new(vec![1.0], vec![0.0, 1.0]).is_err());
        assert!(TransferFunction::new(vec![f64::NAN], vec![1.0, 1.0]).is_err());
        assert!(TransferFunction::new(vec![1.0, 0.0, 0.0], vec![1.0, 1.0]).is_err());
        let g = TransferFunction::new(vec![0.0, 0.0, 2.0], vec![1.0, 1.0]).unwrap();
        assert_eq!(g.num, vec![2.0]);
    }

    #[test]
    fn from_zpk_and_eval() {
        let g = w_k();
        assert_eq!(g.den.len(), 3);
        let s = Complex::new(0.3, 2.0);
        let exact = Complex::new(100.0, 0.0) * (s + 25.0) * (s + 1.0) / ((s + 1000.0) * (s + 0.03));
        assert!((g.eval(s) - exact).norm() <= 1e-14 * exact.norm());
    }

    #[test]
    fn to_ss_matches_tf() {
        for g in [
            w_k(),
            TransferFunction::new(vec![3.0], vec![2.0, 1.0, 5.0]).unwrap(),
            TransferFunction::new(vec![4.0], vec![2.0]).unwrap(),
            TransferFunction::new(vec![1.0, -2.0], vec![1.0, 0.5]).unwrap(),
        ] {
            let ss = g.to_ss().unwrap();
            assert_eq!(ss.nx(), g.order());
            for w in logspace(-3.0, 5.0, 20) {
                let s = Complex::new(0.0, w);
                let h = ss.eval(s).unwrap()[(0, 0)];
                let e = g.eval(s);
                assert!((h - e).norm() <= 1e-10 * e.norm(), "{g:?} w={w}");
            }
        }
    }

    #[test]
    fn balanced_w_k_gramians_and_response() {
        let g = w_k();
        let ss = g.to_balanced_ss().unwrap();
        let wc = controllability_gramian(&ss).unwrap();
        let wo = observability_gramian(&ss).unwrap();
        let scale = wc.norm();
        assert!((&wc - &wo).norm() <= 1e-8 * scale, "Wc != Wo: {wc} {wo}");
        for (i, j) in [(0, 1), (1, 0)] {
            assert!(wc[(i, j)].abs() <= 1e-8 * scale && wo[(i, j)].abs() <= 1e-8 * scale);
        }
        let mut worst: f64 = 0.0;
        for w in logspace(-3.0, 5.0, 20) {
            let s = Complex::new(0.0, w);
            let h = ss.eval(s).unwrap()[(0, 0)];
            let e = g.eval(s);
            worst = worst.max((h - e).norm() / e.norm());
            assert!((h - e).norm() <= 1e-10 * e.norm(), "w={w}: {h} vs {e}");
        }
        eprintln!(
            "W_k balanced: |Wc-Wo|/|Wc| = {:.2e}, offdiag {:.2e}, tf rel err {worst:.2e}",
            (&wc - &wo).norm() / scale,
            wc[(0, 1)].abs().max(wo[(0, 1)].abs()) / scale
        );
    }

    #[test]
    fn balanced_falls_back_for_unstable() {
        let g = TransferFunction::from_zpk(&[-2.0], &[1.0, -1000.0], 5.0).unwrap();
        let ss = g.to_balanced_ss().unwrap();
        for w in logspace(-2.0, 4.0, 10) {
            let s = Complex::new(0.0, w);
            let e = g.eval(s);
            assert!((ss.eval(s).unwrap()[(0, 0)] - e).norm() <= 1e-10 * e.norm());
        }
        // Marginal (integrator) also realizable.
        let gi = TransferFunction::new(vec![1.0], vec![1.0, 0.0]).unwrap();
        assert_eq!(gi.to_balanced_ss().unwrap().nx(), 1);
    }
}
