//! The bounded-real lemma matrix and its rounding terms (docs/synthesis.md §7): a system has
//! H-infinity norm below gamma and is stable when some P > 0 makes this matrix negative
//! definite. Used by the synthesis certificate and by every re-check of a stored certificate
//! (controller-file readers, the FMU), so it lives here, outside the SDP feature.

use nalgebra::DMatrix;

use super::rounding::frobenius;
use super::StateSpace;

/// The bounded-real matrix of `sys` at `(P, gamma)`:
/// `[A'P + PA, PB, C'; B'P, -gamma I, D'; C, D, -gamma I]`.
pub fn bounded_real_matrix(sys: &StateSpace, p: &DMatrix<f64>, gamma: f64) -> DMatrix<f64> {
    let (n, m, q) = (sys.nx(), sys.nu(), sys.ny());
    let mut f = DMatrix::zeros(n + m + q, n + m + q);
    let pa = p * &sys.a;
    f.view_mut((0, 0), (n, n))
        .copy_from(&(&pa + pa.transpose()));
    let pb = p * &sys.b;
    f.view_mut((0, n), (n, m)).copy_from(&pb);
    f.view_mut((n, 0), (m, n)).copy_from(&pb.transpose());
    f.view_mut((0, n + m), (n, q)).copy_from(&sys.c.transpose());
    f.view_mut((n + m, 0), (q, n)).copy_from(&sys.c);
    f.view_mut((n, n + m), (m, q)).copy_from(&sys.d.transpose());
    f.view_mut((n + m, n), (q, m)).copy_from(&sys.d);
    for i in 0..m {
        f[(n + i, n + i)] = -gamma;
    }
    for i in 0..q {
        f[(n + m + i, n + m + i)] = -gamma;
    }
    f
}

/// The terms of the bounded-real matrix `[A'P + PA, PB, C'; B'P, -gamma I, D'; C, D, -gamma I]`
/// (docs/synthesis.md §7): `2 ||P|| ||A|| + 2 ||P|| ||B|| + ||C|| + ||D|| + gamma (sqrt(m) +
/// sqrt(q))`, Frobenius norms, C and D counted once for each of their two blocks.
pub fn bounded_real_terms(sys: &StateSpace, p: &DMatrix<f64>, gamma: f64) -> f64 {
    let np = frobenius(p);
    2.0 * np * frobenius(&sys.a)
        + 2.0 * np * frobenius(&sys.b)
        + 2.0 * frobenius(&sys.c)
        + 2.0 * frobenius(&sys.d)
        + gamma.abs() * ((sys.nu() as f64).sqrt() + (sys.ny() as f64).sqrt())
}
