//! Definiteness checks in f64 with a stated rounding allowance (docs/synthesis.md §7.1).
//!
//! A certificate is a symmetric matrix `M` (a bounded-real matrix, a Lyapunov inequality, a
//! mu-bound matrix, or P itself) that must be negative or positive definite. It is formed in
//! f64 and diagonalized in f64, and both steps err:
//!
//! - forming: a product `X Y` with inner dimension k errs entrywise by at most
//!   `gamma_k |X| |Y|`, `gamma_k = k u / (1 - k u)`, u = eps/2 (Higham, *Accuracy and Stability
//!   of Numerical Algorithms*, 2nd ed., Thm 3.5), so in the 2-norm by at most
//!   `gamma_k ||X||_F ||Y||_F`; sums of such terms add their bounds;
//! - diagonalizing: the symmetric QR algorithm is backward stable, so the computed eigenvalues
//!   are exact for `M + E` with `||E||_2 <= p(n) u ||M||_2` (Golub and Van Loan, *Matrix
//!   Computations*, 4th ed., §8.3), and by Weyl's theorem each moves by at most `||E||_2`.
//!
//! With `terms` the sum of the Frobenius norms of the terms that build `M` (which bounds
//! `||M||_2` as well), both errors are below
//!
//! `allowance = ROUNDING_FACTOR * n * eps * terms`,
//!
//! n the dimension of `M` (at least every inner dimension). `ROUNDING_FACTOR` = 10 covers the
//! `1/(1 - k u)` factors and a p(n) of order n. A check passes only when the extreme eigenvalue
//! clears zero by more than the allowance: `lambda_max(M) < -allowance` (negative definite) or
//! `lambda_min(M) > allowance` (positive definite). The allowance scales with the terms that
//! build `M`, not with the size of the result, so a tiny `M` assembled from large cancelling
//! terms is not trusted.

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::linalg::{eig_range, sym};

/// The constant c of the allowance `c * n * eps * terms` (module docs).
pub const ROUNDING_FACTOR: f64 = 10.0;

/// The rounding allowance of a definiteness check of an n x n matrix built from terms whose
/// Frobenius norms sum to `terms` (module docs).
pub fn rounding_allowance(n: usize, terms: f64) -> f64 {
    ROUNDING_FACTOR * n.max(1) as f64 * f64::EPSILON * terms
}

/// Frobenius norm (an upper bound of the 2-norm, cheap and exact enough for allowances).
pub fn frobenius(m: &DMatrix<f64>) -> f64 {
    m.norm()
}

/// The terms of the Lyapunov matrix `A'P + PA`: `2 ||P|| ||A||`.
pub fn lyapunov_terms(a: &DMatrix<f64>, p: &DMatrix<f64>) -> f64 {
    2.0 * frobenius(p) * frobenius(a)
}

/// Which definiteness a check asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Definiteness {
    /// `M < 0`: the largest eigenvalue must lie below `-allowance`.
    Negative,
    /// `M > 0`: the smallest eigenvalue must lie above `allowance`.
    Positive,
}

/// The outcome of one definiteness check: the extreme eigenvalue against the allowance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DefinitenessCheck {
    /// What was asked.
    pub sense: Definiteness,
    /// The largest eigenvalue (negative sense) or the smallest (positive sense), computed in f64.
    pub extreme_eig: f64,
    /// The rounding allowance the eigenvalue has to clear (module docs).
    pub allowance: f64,
}

impl DefinitenessCheck {
    /// Check the symmetric part of `m`, built from terms whose Frobenius norms sum to `terms`.
    pub fn of(m: &DMatrix<f64>, sense: Definiteness, terms: f64) -> Self {
        let (lo, hi) = eig_range(&sym(m));
        let extreme_eig = match sense {
            Definiteness::Negative => hi,
            Definiteness::Positive => lo,
        };
        DefinitenessCheck {
            sense,
            extreme_eig,
            allowance: rounding_allowance(m.nrows(), terms),
        }
    }

    /// A check from an eigenvalue computed elsewhere (a Hermitian matrix, say) and its allowance.
    pub fn from_extreme(sense: Definiteness, extreme_eig: f64, allowance: f64) -> Self {
        DefinitenessCheck {
            sense,
            extreme_eig,
            allowance,
        }
    }

    /// By how much the extreme eigenvalue clears the allowance (`> 0` passes; NaN fails).
    pub fn slack(&self) -> f64 {
        match self.sense {
            Definiteness::Negative => -self.extreme_eig - self.allowance,
            Definiteness::Positive => self.extreme_eig - self.allowance,
        }
    }

    /// True when the eigenvalue clears the allowance. NaN eigenvalues or allowances fail.
    pub fn passes(&self) -> bool {
        self.slack() > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::StateSpace;

    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random(rng: &mut ChaCha8Rng, r: usize, c: usize, scale: f64) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| scale * (rng.random::<f64>() * 2.0 - 1.0))
    }

    #[test]
    fn known_spectra_and_nan() {
        let m = DMatrix::from_diagonal(&nalgebra::dvector![-3.0, -1.0]);
        let c = DefinitenessCheck::of(&m, Definiteness::Negative, 4.0);
        assert_eq!(c.extreme_eig, -1.0);
        assert!(c.passes());
        assert!((c.slack() - (1.0 - rounding_allowance(2, 4.0))).abs() < 1e-15);
        assert!(!DefinitenessCheck::of(&m, Definiteness::Positive, 4.0).passes());
        let nan = DefinitenessCheck::from_extreme(Definiteness::Negative, f64::NAN, 1e-12);
        assert!(!nan.passes());
        let nan_allow = DefinitenessCheck::from_extreme(Definiteness::Negative, -1.0, f64::NAN);
        assert!(!nan_allow.passes());
    }

    #[test]
    fn allowance_refuses_an_eigenvalue_inside_the_rounding_noise() {
        // lambda_max = -1e-13 is negative, but the matrix is assembled from terms of size 1e3:
        // its sign is not known in f64.
        let m = DMatrix::from_diagonal(&nalgebra::dvector![-2.0, -1e-13]);
        let c = DefinitenessCheck::of(&m, Definiteness::Negative, 1e3);
        assert!(c.extreme_eig < 0.0 && !c.passes(), "{c:?}");
        assert!(DefinitenessCheck::of(&m, Definiteness::Negative, 1.0).passes());
    }

    /// Second route: the same bounded-real matrix of a permuted state basis (the products sum
    /// in another order and the eigen solver sees another matrix) has, in exact arithmetic,
    /// the same spectrum; the two f64 answers differ by rounding only, which the allowances of
    /// both must cover.
    #[test]
    fn allowance_covers_the_observed_rounding() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut worst_ratio = 0.0f64;
        for trial in 0..40 {
            let n = 3 + trial % 8;
            let scale = 10f64.powi(trial as i32 % 7 - 3);
            let sys = StateSpace::new(
                random(&mut rng, n, n, scale),
                random(&mut rng, n, 2, 1.0),
                random(&mut rng, 3, n, 1.0),
                random(&mut rng, 3, 2, 1.0),
            )
            .unwrap();
            let l = random(&mut rng, n, n, 1.0 / scale);
            let p = &l * l.transpose() + DMatrix::identity(n, n);
            let gamma = 5.0;
            let m = crate::lti::bounded_real::bounded_real_matrix(&sys, &p, gamma);
            let terms = crate::lti::bounded_real::bounded_real_terms(&sys, &p, gamma);
            let c1 = DefinitenessCheck::of(&m, Definiteness::Negative, terms);
            // permute the states by a reversal
            let perm = DMatrix::from_fn(n, n, |i, j| if i + j == n - 1 { 1.0 } else { 0.0 });
            let sys2 = StateSpace::new(
                &perm * &sys.a * &perm,
                &perm * &sys.b,
                &sys.c * &perm,
                sys.d.clone(),
            )
            .unwrap();
            let p2 = &perm * &p * &perm;
            let m2 = crate::lti::bounded_real::bounded_real_matrix(&sys2, &p2, gamma);
            let c2 = DefinitenessCheck::of(&m2, Definiteness::Negative, terms);
            let diff = (c1.extreme_eig - c2.extreme_eig).abs();
            assert!(
                diff <= c1.allowance + c2.allowance,
                "trial {trial}: rounding {diff:e} exceeds the allowances {:e}",
                c1.allowance
            );
            worst_ratio = worst_ratio.max(diff / c1.allowance);
        }
        eprintln!("worst observed rounding / allowance = {worst_ratio:e}");
        // the bound is not vacuous either: it is within a few orders of what is observed
        assert!(
            worst_ratio > 1e-6,
            "allowance far above rounding: {worst_ratio:e}"
        );
    }
}
