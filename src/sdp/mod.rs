//! A small LMI builder over the Clarabel interior-point solver.
//!
//! Problems have the form
//!
//! ```text
//! minimize    c' x
//! subject to  F_k(x) = F_k0 + sum_j x_j F_kj  >= m_k I   (or <= -m_k I)   for every k
//! ```
//!
//! with `x` the stacked scalar, symmetric-matrix and full-matrix variables. Each LMI becomes a
//! Clarabel PSD cone: Clarabel asks for `s = b - A x` in the cone, with `s` the upper triangle
//! of the symmetric slack stacked column by column and the off-diagonal entries scaled by
//! `sqrt(2)` (so that `<svec U, svec V> = trace(U V)`). For `F(x) >= m I` the slack is
//! `S = F(x) - m I`, so `b = svec(F_0 - m I)` and column `j` of `A` is `-svec(F_j)`; for
//! `F(x) <= -m I` the slack is `S = -F(x) - m I`. The constraint matrix is assembled directly
//! in compressed-column form from the sparse terms, never as a dense matrix. A 1 x 1 LMI
//! becomes a nonnegative-orthant row.
//!
//! Symmetric variables are indexed by `svec` position: entry `(i, j)`, `i <= j`, of an `n x n`
//! symmetric variable is scalar `offset + j (j + 1) / 2 + i`. Full `r x c` variables are
//! stored column-major: `(i, j)` is `offset + j r + i`.
//!
//! The solver status is surfaced: [`Sdp::solve`] returns the solution for `Solved` and
//! `AlmostSolved` (with [`SdpStatus`] telling which, the caller decides) and an
//! [`Error::Solver`](crate::Error::Solver) carrying the status, residuals and iteration count otherwise.
//!
//! Files: [`expr`] (variables, affine expressions, LMI matrices), [`problem`] (the builder and
//! [`Sdp::solve`]), [`clarabel`] (the solver adapter and its settings), [`status`].

pub mod status;
pub use status::SdpStatus;

#[cfg(feature = "sdp")]
pub mod clarabel;
#[cfg(feature = "sdp")]
pub mod expr;
#[cfg(feature = "sdp")]
pub mod problem;

#[cfg(feature = "sdp")]
pub use clarabel::{single_threaded_blas, SdpSettings};
#[cfg(feature = "sdp")]
pub use expr::{AffineMat, Lmi, MatVar};
#[cfg(feature = "sdp")]
pub use problem::{Sdp, SdpSolution, Sense};

#[cfg(all(test, feature = "sdp"))]
mod tests {
    use super::*;
    use crate::error::Error;
    use nalgebra::DMatrix;

    fn single_thread() {
        // SAFETY: tests set the same value; OpenBLAS reads it once at first use.
        unsafe { std::env::set_var("OPENBLAS_NUM_THREADS", "1") };
    }

    #[test]
    fn two_by_two_minimal_example() {
        single_thread();
        // minimize x s.t. [[x, 1], [1, 1]] >= 0: x = 1.
        let mut sdp = Sdp::new();
        let x = sdp.scalar();
        sdp.minimize_scalar(&x, 1.0);
        let mut f = Lmi::new(2);
        f.add(0, 0, &AffineMat::scaled_identity(&x, 1, 1.0))
            .unwrap();
        f.add(
            0,
            1,
            &AffineMat::constant(&DMatrix::from_element(1, 1, 1.0)),
        )
        .unwrap();
        f.add(
            1,
            1,
            &AffineMat::constant(&DMatrix::from_element(1, 1, 1.0)),
        )
        .unwrap();
        sdp.constrain("F", f, Sense::Psd, 0.0);
        let s = sdp.solve("test", &SdpSettings::default()).unwrap();
        assert_eq!(s.status, SdpStatus::Solved);
        assert!((s.scalar(&x) - 1.0).abs() < 1e-6, "{}", s.scalar(&x));
    }

    #[test]
    fn lambda_max_of_known_matrix() {
        single_thread();
        // A = Q diag(3, 1, -2) Q' with a rotation Q: min t s.t. t I - A >= 0 gives 3.
        let (c, s) = (0.6f64, 0.8f64);
        let q = DMatrix::from_row_slice(3, 3, &[c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0]);
        let a = &q
            * DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![3.0, 1.0, -2.0]))
            * q.transpose();
        let mut sdp = Sdp::new();
        let t = sdp.scalar();
        sdp.minimize_scalar(&t, 1.0);
        let mut f = Lmi::new(3);
        f.add(
            0,
            0,
            &AffineMat::scaled_identity(&t, 3, 1.0).add_const(&(-&a)),
        )
        .unwrap();
        sdp.constrain("tI - A", f, Sense::Psd, 0.0);
        let sol = sdp.solve("lambda_max", &SdpSettings::default()).unwrap();
        assert!((sol.scalar(&t) - 3.0).abs() < 1e-6);
        assert_eq!(sol.first_attempt, None);
        // Without equilibration (the fallback route of `solve`) the answer is the same.
        let plain = SdpSettings {
            equilibrate: false,
            ..SdpSettings::default()
        };
        let sol = sdp.solve("lambda_max", &plain).unwrap();
        assert!((sol.scalar(&t) - 3.0).abs() < 1e-6);
    }

    #[test]
    fn lyapunov_minimum_trace_is_the_lyapunov_solution() {
        single_thread();
        // min trace P s.t. A'P + PA + I <= 0: the minimizer is the solution of A'P + PA + I = 0.
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, 2.0, 0.0, -3.0]);
        let mut sdp = Sdp::new();
        let p = sdp.symmetric(2);
        sdp.minimize_trace(&p, 1.0);
        let mut f = Lmi::new(2);
        f.add(
            0,
            0,
            &p.expr()
                .lmul(&a.transpose())
                .he()
                .add_const(&DMatrix::identity(2, 2)),
        )
        .unwrap();
        sdp.constrain("lyap", f, Sense::Nsd, 0.0);
        let sol = sdp.solve("lyap", &SdpSettings::default()).unwrap();
        let pv = sol.value(&p);
        // Exact solution by Kronecker: (I kron A' + A' kron I) vec P = -vec I.
        let n = 2;
        let at = a.transpose();
        let mut k = DMatrix::zeros(n * n, n * n);
        for i in 0..n {
            for j in 0..n {
                for l in 0..n {
                    // (I kron A') and (A' kron I) in column-major vec
                    k[(i * n + l, i * n + j)] += at[(l, j)];
                    k[(l * n + i, j * n + i)] += at[(l, j)];
                }
            }
        }
        let rhs = -nalgebra::DVector::from_vec(vec![1.0, 0.0, 0.0, 1.0]);
        let v = k.lu().solve(&rhs).unwrap();
        for i in 0..n {
            for j in 0..n {
                assert!((pv[(i, j)] - v[j * n + i]).abs() < 1e-5, "{pv} vs {v}");
            }
        }
        // The constraint check reports max eigenvalue ~ 0 (active).
        let chk = sdp.check(&sol.x);
        assert!(chk[0].1 < 1e-6 && chk[0].1 > -1e-3, "{chk:?}");
    }

    #[test]
    fn infeasible_problem_is_an_error_with_status() {
        single_thread();
        // x >= 1 and x <= -1.
        let mut sdp = Sdp::new();
        let x = sdp.scalar();
        sdp.minimize_scalar(&x, 1.0);
        let mut f = Lmi::new(2);
        f.add(
            0,
            0,
            &AffineMat::scaled_identity(&x, 2, 1.0).add_const(&-DMatrix::identity(2, 2)),
        )
        .unwrap();
        sdp.constrain("x >= 1", f, Sense::Psd, 0.0);
        let mut g = Lmi::new(2);
        g.add(
            0,
            0,
            &AffineMat::scaled_identity(&x, 2, 1.0).add_const(&DMatrix::identity(2, 2)),
        )
        .unwrap();
        sdp.constrain("x <= -1", g, Sense::Nsd, 0.0);
        let e = sdp
            .solve("infeasible", &SdpSettings::default())
            .unwrap_err();
        match e {
            Error::Solver { status, .. } => assert!(
                matches!(
                    status,
                    SdpStatus::PrimalInfeasible | SdpStatus::AlmostPrimalInfeasible
                ),
                "{status}"
            ),
            other => panic!("unexpected {other}"),
        }
    }

    #[test]
    fn block_placement_rules() {
        let mut sdp = Sdp::new();
        let v = sdp.full(2, 1);
        let mut f = Lmi::new(3);
        // off-diagonal block at rows 0..2, col 2 and its mirror
        f.add(0, 2, &v.expr()).unwrap();
        let x = vec![1.0, 2.0];
        let m = f.eval(&x);
        assert_eq!(m[(0, 2)], 1.0);
        assert_eq!(m[(2, 1)], 2.0);
        // straddling the diagonal is refused
        assert!(f.add(0, 1, &v.expr()).is_err());
        // lower placement stores the transpose
        let mut g = Lmi::new(3);
        g.add(2, 0, &v.expr().transpose()).unwrap();
        assert_eq!(g.eval(&x), m);
    }
}
