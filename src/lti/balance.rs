//! Conditioning of state-space realizations.
//!
//! - [`state_scaling`]: diagonal similarity `x = T z` (powers of 2, so it is exact in
//!   floating point) that equalizes row and column norms of the system matrix
//!   `[[A, B], [C, 0]]` over the state rows/columns (Osborne 1960; Parlett & Reinsch 1969).
//!   Inputs and outputs are not scaled, so the transfer matrix is unchanged.
//! - [`balanced_realization`]: square-root balanced truncation-free realization
//!   (Laub et al. 1987): `Wc = Lc Lc^T`, `Wo = Lo Lo^T`, `Lo^T Lc = U S V^T`,
//!   `T = Lc V S^-1/2`, giving Gramians `T^-1 Wc T^-T = T^T Wo T = S` (Hankel singular values).

use nalgebra::{DMatrix, DVector};

use super::linalg::svd_full;
use super::lyap::{controllability_gramian, observability_gramian};
use super::ss::StateSpace;
use crate::error::{Error, Result};

/// Diagonal state scaling by powers of 2 balancing `[[A, B], [C, 0]]` (Osborne iteration on
/// 2-norms of the off-diagonal parts). Returns the scaled system and `diag(T)` with
/// `x = T z`: `A_z = T^-1 A T`, `B_z = T^-1 B`, `C_z = C T`, `D_z = D`.
/// A system failing [`StateSpace::validate`] is returned unscaled (`T = I`).
pub fn state_scaling(sys: &StateSpace) -> (StateSpace, DVector<f64>) {
    let n = sys.nx();
    if sys.validate().is_err() {
        return (sys.clone(), DVector::from_element(n, 1.0));
    }
    let (mut a, mut b, mut c) = (sys.a.clone(), sys.b.clone(), sys.c.clone());
    let mut t = DVector::from_element(n, 1.0);
    for _sweep in 0..200 {
        let mut changed = false;
        for i in 0..n {
            let mut col = 0.0;
            let mut row = 0.0;
            for k in 0..n {
                if k != i {
                    col += a[(k, i)] * a[(k, i)];
                    row += a[(i, k)] * a[(i, k)];
                }
            }
            col += c.column(i).norm_squared();
            row += b.row(i).norm_squared();
            let (col, row) = (col.sqrt(), row.sqrt());
            if col == 0.0 || row == 0.0 || !col.is_finite() || !row.is_finite() {
                continue;
            }
            // Column scaled by f, row by 1/f: choose f = 2^e with f ~ sqrt(row/col).
            let e = (0.5 * (row / col).log2()).round();
            if e == 0.0 || !e.is_finite() {
                continue;
            }
            let f = 2f64.powi(e as i32);
            if col * f + row / f >= 0.95 * (col + row) {
                continue;
            }
            changed = true;
            t[i] *= f;
            for k in 0..n {
                a[(k, i)] *= f;
            }
            for k in 0..c.nrows() {
                c[(k, i)] *= f;
            }
            for k in 0..n {
                a[(i, k)] /= f;
            }
            for k in 0..b.ncols() {
                b[(i, k)] /= f;
            }
        }
        if !changed {
            break;
        }
    }
    (
        StateSpace {
            a,
            b,
            c,
            d: sys.d.clone(),
        },
        t,
    )
}

/// The state similarity `x = T z` applied to `sys`: `(T^-1 A T, T^-1 B, C T, D)`. With `T`
/// diagonal powers of two (as [`state_scaling`] returns) every entry is scaled exactly.
pub fn scale_states(sys: &StateSpace, t: &[f64]) -> StateSpace {
    let (n, m, q) = (sys.nx(), sys.nu(), sys.ny());
    StateSpace {
        a: DMatrix::from_fn(n, n, |r, c| sys.a[(r, c)] / t[r] * t[c]),
        b: DMatrix::from_fn(n, m, |r, c| sys.b[(r, c)] / t[r]),
        c: DMatrix::from_fn(q, n, |r, c| sys.c[(r, c)] * t[c]),
        d: sys.d.clone(),
    }
}

/// The Lyapunov matrix of the same similarity: `T P T` (exact for powers of two), so that
/// `x' P x = z' (T P T) z`.
pub fn congruence_diag(p: &DMatrix<f64>, t: &[f64]) -> DMatrix<f64> {
    DMatrix::from_fn(p.nrows(), p.ncols(), |r, c| t[r] * p[(r, c)] * t[c])
}

/// One power-of-two state scaling for several realizations on the same state space (the loops
/// of a parameter grid, which share one Lyapunov matrix function): [`state_scaling`] of the
/// system whose entries are the root mean squares of the systems' entries, so the Osborne
/// row and column norms are those summed over the systems. Empty input: an empty scaling.
pub fn common_state_scaling(systems: &[StateSpace]) -> Vec<f64> {
    let Some(s0) = systems.first() else {
        return Vec::new();
    };
    let rms = |f: fn(&StateSpace) -> &DMatrix<f64>| {
        let m0 = f(s0);
        DMatrix::from_fn(m0.nrows(), m0.ncols(), |r, c| {
            (systems.iter().map(|s| f(s)[(r, c)].powi(2)).sum::<f64>() / systems.len() as f64)
                .sqrt()
        })
    };
    let combined = StateSpace {
        a: rms(|s| &s.a),
        b: rms(|s| &s.b),
        c: rms(|s| &s.c),
        d: s0.d.clone(),
    };
    state_scaling(&combined).1.iter().copied().collect()
}

/// Balanced realization of a stable system: both Gramians equal `diag(hsv)` (Hankel
/// singular values, descending). Refuses unstable A and non-minimal realizations
/// (smallest HSV below 1e-12 of the largest), since balancing them is ill-conditioned.
/// Two passes (the second on the already nearly balanced result) for accuracy.
pub fn balanced_realization(sys: &StateSpace) -> Result<(StateSpace, DVector<f64>)> {
    sys.validate()?;
    if sys.nx() == 0 {
        return Ok((sys.clone(), DVector::zeros(0)));
    }
    let (scaled, _) = state_scaling(sys);
    let (first, _) = balance_once(&scaled)?;
    balance_once(&first)
}

fn balance_once(sys: &StateSpace) -> Result<(StateSpace, DVector<f64>)> {
    let n = sys.nx();
    let wc = controllability_gramian(sys)?;
    let wo = observability_gramian(sys)?;
    let lc = psd_factor(&wc)?;
    let lo = psd_factor(&wo)?;
    let (u, s, v) = svd_full(&(lo.transpose() * &lc), "balanced_realization")?;
    let smax = s[0];
    let smin = s[n - 1];
    if smax.is_nan() || smax <= 0.0 || smin <= 1e-12 * smax {
        return Err(Error::numerical(
            "balanced_realization",
            format!(
                "realization is not minimal (Hankel singular values {smax:.3e} .. {smin:.3e}); reduce it first"
            ),
        ));
    }
    let sinv_half = DVector::from_iterator(n, s.iter().map(|x| 1.0 / x.sqrt()));
    let mut t = lc * v;
    let mut tinv = u.transpose() * lo.transpose();
    for j in 0..n {
        t.column_mut(j).scale_mut(sinv_half[j]);
        tinv.row_mut(j).scale_mut(sinv_half[j]);
    }
    let out = StateSpace {
        a: &tinv * &sys.a * &t,
        b: &tinv * &sys.b,
        c: &sys.c * &t,
        d: sys.d.clone(),
    };
    Ok((out, DVector::from_vec(s)))
}

/// `L` with `W = L L^T` for a symmetric PSD `W`: Cholesky, or a clamped eigen-factor when
/// Cholesky fails on a numerically semidefinite W.
fn psd_factor(w: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let sym = super::linalg::sym(w);
    if let Some(ch) = sym.clone().cholesky() {
        return Ok(ch.l());
    }
    let n = sym.nrows();
    let eig = nalgebra::linalg::SymmetricEigen::try_new(sym, f64::EPSILON, 1000 * (n + 10))
        .ok_or_else(|| {
            Error::numerical(
                "balanced_realization",
                "eigen-decomposition of a Gramian did not converge",
            )
        })?;
    let mut l = eig.eigenvectors;
    for j in 0..n {
        l.column_mut(j)
            .scale_mut(eig.eigenvalues[j].max(0.0).sqrt());
    }
    Ok(l)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::linalg::rel_diff_c;
    use nalgebra::Complex;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_stable_sys(n: usize, m: usize, p: usize, seed: u64) -> StateSpace {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let a0 = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
        let shift = a0
            .complex_eigenvalues()
            .iter()
            .map(|z| z.re)
            .fold(f64::MIN, f64::max);
        let a = a0 - DMatrix::identity(n, n) * (shift + 0.3);
        let b = DMatrix::from_fn(n, m, |_, _| rng.random_range(-1.0..1.0));
        let c = DMatrix::from_fn(p, n, |_, _| rng.random_range(-1.0..1.0));
        let d = DMatrix::from_fn(p, m, |_, _| rng.random_range(-1.0..1.0));
        StateSpace::new(a, b, c, d).unwrap()
    }

    fn sysmat_norm(s: &StateSpace) -> f64 {
        (s.a.norm_squared() + s.b.norm_squared() + s.c.norm_squared()).sqrt()
    }

    /// The common scaling of two badly scaled copies equals the scaling of one (the RMS of
    /// equal systems is the system), and `scale_states` with it is exact: scaling back gives
    /// the same bits.
    #[test]
    fn common_state_scaling_is_exact_and_shared() {
        let g = random_stable_sys(5, 2, 2, 11);
        let t0: Vec<f64> = (0..5).map(|k| 10f64.powi(2 * k - 4)).collect();
        let bad = StateSpace {
            a: DMatrix::from_fn(5, 5, |r, c| g.a[(r, c)] * t0[r] / t0[c]),
            b: DMatrix::from_fn(5, 2, |r, c| g.b[(r, c)] * t0[r]),
            c: DMatrix::from_fn(2, 5, |r, c| g.c[(r, c)] / t0[c]),
            d: g.d.clone(),
        };
        let t = common_state_scaling(&[bad.clone(), bad.clone()]);
        assert_eq!(t, state_scaling(&bad).1.iter().copied().collect::<Vec<_>>());
        assert!(t.iter().all(|x| *x == 2f64.powi(x.log2().round() as i32)));
        let z = scale_states(&bad, &t);
        assert!(sysmat_norm(&z) < 1e-2 * sysmat_norm(&bad));
        let inv: Vec<f64> = t.iter().map(|x| 1.0 / x).collect();
        assert_eq!(scale_states(&z, &inv), bad);
        assert!(common_state_scaling(&[]).is_empty());
    }

    #[test]
    fn state_scaling_keeps_tf_and_shrinks_spread() {
        let g = random_stable_sys(6, 2, 2, 3);
        // Badly scale it: x = T0 z with T0 = diag(10^k).
        let t0: Vec<f64> = (0..6).map(|k| 10f64.powi(3 * k - 7)).collect();
        let t0m = DMatrix::from_diagonal(&DVector::from_vec(t0.clone()));
        let t0i = DMatrix::from_diagonal(&DVector::from_iterator(6, t0.iter().map(|x| 1.0 / x)));
        let bad =
            StateSpace::new(&t0i * &g.a * &t0m, &t0i * &g.b, &g.c * &t0m, g.d.clone()).unwrap();
        let (fixed, t) = state_scaling(&bad);
        for k in 0..10 {
            let s = Complex::new(0.1 * k as f64, 10f64.powf(-2.0 + 0.5 * k as f64));
            let r = rel_diff_c(&bad.eval(s).unwrap(), &fixed.eval(s).unwrap());
            assert!(r < 1e-12, "tf changed: {r:.2e}");
        }
        assert!(sysmat_norm(&fixed) < 1e-6 * sysmat_norm(&bad));
        // Reconstruct: A_z = T^-1 A T exactly (powers of two).
        for i in 0..6 {
            for j in 0..6 {
                let v = bad.a[(i, j)] * t[j] / t[i];
                assert!((v - fixed.a[(i, j)]).abs() <= 1e-15 * v.abs());
            }
        }
    }

    #[test]
    fn balanced_gramians_equal_diagonal() {
        let g = random_stable_sys(8, 2, 3, 5);
        let (bal, hsv) = balanced_realization(&g).unwrap();
        let wc = controllability_gramian(&bal).unwrap();
        let wo = observability_gramian(&bal).unwrap();
        let sd = DMatrix::from_diagonal(&hsv);
        eprintln!(
            "balanced 8-state: |Wc-S| {:.2e} |Wo-S| {:.2e}",
            (&wc - &sd).norm() / sd.norm(),
            (&wo - &sd).norm() / sd.norm()
        );
        assert!((&wc - &sd).norm() / sd.norm() < 1e-10);
        assert!((&wo - &sd).norm() / sd.norm() < 1e-10);
        for k in 0..10 {
            let s = Complex::new(0.0, 10f64.powf(-2.0 + 0.5 * k as f64));
            assert!(rel_diff_c(&g.eval(s).unwrap(), &bal.eval(s).unwrap()) < 1e-10);
        }
        assert!(hsv.as_slice().windows(2).all(|w| w[0] >= w[1]));
    }

    #[test]
    fn balanced_refuses_unstable_and_nonminimal() {
        let un = StateSpace::new(
            DMatrix::from_element(1, 1, 0.5),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::zeros(1, 1),
        )
        .unwrap();
        assert!(balanced_realization(&un).is_err());
        // Second state uncontrollable.
        let nm = StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -2.0]),
            DMatrix::from_row_slice(2, 1, &[1.0, 0.0]),
            DMatrix::from_row_slice(1, 2, &[1.0, 1.0]),
            DMatrix::zeros(1, 1),
        )
        .unwrap();
        assert!(balanced_realization(&nm).is_err());
    }
}
