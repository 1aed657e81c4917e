//! Continuous Lyapunov equations and Gramians.
//!
//! `lyap` solves `A X + X A^T + Q = 0` by Bartels-Stewart on the complex Schur form
//! `A = U T U^*` (Bartels & Stewart 1972): `T Y + Y T^* + U^* Q U = 0` is solved column by
//! column with triangular back-substitution, then `X = U Y U^*`, followed by one step of
//! iterative refinement on the residual.

use nalgebra::{Complex, DMatrix};

use super::linalg::{complex_schur, to_complex};
use super::ss::{shape, CMatrix, StateSpace};
use crate::error::{check_finite, Error, Result};

/// Solve `A X + X A^T + Q = 0` for X (symmetric when Q is). Needs
/// `lambda_i(A) + conj(lambda_j(A)) != 0` for all i, j (e.g. A Hurwitz).
pub fn lyap(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = a.nrows();
    if a.ncols() != n {
        return Err(Error::dimension("A", format!("{n}x{n}"), shape(a)));
    }
    if q.shape() != (n, n) {
        return Err(Error::dimension("Q", format!("{n}x{n}"), shape(q)));
    }
    check_finite("A", a)?;
    check_finite("Q", q)?;
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    let (u, t) = complex_schur(a, "lyap")?;
    let scale = a.norm().max(f64::MIN_POSITIVE);
    let solve = |rhs: &DMatrix<f64>| -> Result<DMatrix<f64>> {
        let uh = u.adjoint();
        let c: CMatrix = &uh * to_complex(rhs) * &u;
        let y = solve_triangular_sylvester(&t, &c, scale)?;
        let x = (&u * y * &uh).map(|z| z.re);
        Ok(super::linalg::sym(&x))
    };
    let symmetric = (q - q.transpose()).norm() <= 1e-14 * q.norm();
    let mut x = if symmetric {
        solve(q)?
    } else {
        // Non-symmetric Q: solve without symmetrizing.
        let uh = u.adjoint();
        let c: CMatrix = &uh * to_complex(q) * &u;
        let y = solve_triangular_sylvester(&t, &c, scale)?;
        (&u * y * &uh).map(|z| z.re)
    };
    if symmetric {
        // One refinement step: A dX + dX A^T + R = 0 with R the current residual.
        let r = a * &x + &x * a.transpose() + q;
        let dx = solve(&r)?;
        x += dx;
    }
    Ok(x)
}

/// Solve `T Y + Y T^* + C = 0`, T upper triangular, column by column from the last.
fn solve_triangular_sylvester(t: &CMatrix, c: &CMatrix, scale: f64) -> Result<CMatrix> {
    let n = t.nrows();
    let mut y = CMatrix::zeros(n, n);
    for j in (0..n).rev() {
        let mu = t[(j, j)].conj();
        let mut r: Vec<Complex<f64>> = (0..n).map(|i| -c[(i, j)]).collect();
        for k in (j + 1)..n {
            let f = t[(j, k)].conj();
            if f != Complex::new(0.0, 0.0) {
                for (i, ri) in r.iter_mut().enumerate() {
                    *ri -= f * y[(i, k)];
                }
            }
        }
        // Back substitution with (T + mu I).
        for i in (0..n).rev() {
            let mut s = r[i];
            for k in (i + 1)..n {
                s -= t[(i, k)] * y[(k, j)];
            }
            let den = t[(i, i)] + mu;
            if den.norm() <= 1e-14 * scale {
                return Err(Error::numerical(
                    "lyap",
                    format!(
                        "singular Lyapunov operator: eigenvalues {} and {} of A sum to ~0 (A not Hurwitz?)",
                        t[(i, i)],
                        t[(j, j)]
                    ),
                ));
            }
            y[(i, j)] = s / den;
        }
    }
    Ok(y)
}

/// Controllability Gramian `Wc`: `A Wc + Wc A^T + B B^T = 0` (A must be Hurwitz).
pub fn controllability_gramian(sys: &StateSpace) -> Result<DMatrix<f64>> {
    require_stable(sys, "controllability_gramian")?;
    lyap(&sys.a, &(&sys.b * sys.b.transpose()))
}

/// Observability Gramian `Wo`: `A^T Wo + Wo A + C^T C = 0` (A must be Hurwitz).
pub fn observability_gramian(sys: &StateSpace) -> Result<DMatrix<f64>> {
    require_stable(sys, "observability_gramian")?;
    lyap(&sys.a.transpose(), &(sys.c.transpose() * &sys.c))
}

fn require_stable(sys: &StateSpace, routine: &str) -> Result<()> {
    sys.validate()?;
    if sys.nx() > 0 && !sys.is_stable(0.0) {
        return Err(Error::numerical(
            routine,
            format!(
                "A is not Hurwitz (spectral abscissa {:.3e}): the infinite-horizon Gramian does not exist",
                sys.spectral_abscissa()
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_stable(n: usize, rng: &mut ChaCha8Rng) -> DMatrix<f64> {
        let m = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
        let shift = m
            .complex_eigenvalues()
            .iter()
            .map(|z| z.re)
            .fold(f64::MIN, f64::max);
        m - DMatrix::identity(n, n) * (shift + 0.5)
    }

    #[test]
    fn residual_random_stable() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for &n in &[1usize, 2, 5, 17, 40] {
            let a = random_stable(n, &mut rng);
            let g = DMatrix::from_fn(n, 2, |_, _| rng.random_range(-1.0..1.0));
            let q = &g * g.transpose();
            let x = lyap(&a, &q).unwrap();
            let res = (&a * &x + &x * a.transpose() + &q).norm();
            let rel = res / (a.norm() * x.norm() + q.norm());
            eprintln!("lyap n={n} rel residual {rel:.2e}");
            assert!(rel < 1e-13, "n={n} rel residual {rel:.2e}");
        }
    }

    #[test]
    fn nonsymmetric_q_and_kronecker_route() {
        // Independent route: (I kron A + A kron I) vec(X) = -vec(Q).
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let n = 4;
        let a = random_stable(n, &mut rng);
        let q = DMatrix::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
        let x = lyap(&a, &q).unwrap();
        let eye = DMatrix::<f64>::identity(n, n);
        let k = eye.kronecker(&a) + a.kronecker(&eye);
        let vq = DMatrix::from_column_slice(n * n, 1, q.as_slice());
        let vx = k.lu().solve(&(-vq)).unwrap();
        let xk = DMatrix::from_column_slice(n, n, vx.as_slice());
        assert!((&x - &xk).norm() / xk.norm() < 1e-12);
    }

    #[test]
    fn refuses_singular_operator_and_bad_dims() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        assert!(lyap(&a, &DMatrix::identity(2, 2)).is_err());
        assert!(lyap(&DMatrix::identity(2, 2), &DMatrix::identity(3, 3)).is_err());
        let sys = StateSpace::new(
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::zeros(1, 1),
        )
        .unwrap();
        assert!(controllability_gramian(&sys).is_err());
    }

    #[test]
    fn first_order_gramians_closed_form() {
        // x' = -a x + b u, y = c x: Wc = b^2/(2a), Wo = c^2/(2a).
        let sys = StateSpace::new(
            DMatrix::from_element(1, 1, -3.0),
            DMatrix::from_element(1, 1, 2.0),
            DMatrix::from_element(1, 1, 5.0),
            DMatrix::zeros(1, 1),
        )
        .unwrap();
        let wc = controllability_gramian(&sys).unwrap()[(0, 0)];
        let wo = observability_gramian(&sys).unwrap()[(0, 0)];
        assert!((wc - 4.0 / 6.0).abs() < 1e-15);
        assert!((wo - 25.0 / 6.0).abs() < 1e-14);
    }
}
