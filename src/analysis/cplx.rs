//! Small complex linear-algebra helpers for the mu bounds (dense, f64).

use nalgebra::{Complex, DMatrix, DVector};

use crate::lti::linalg::{eig_range, sym};
use crate::lti::CMatrix;

pub(crate) type C64 = Complex<f64>;
pub(crate) type CVector = DVector<C64>;

pub(crate) fn c(re: f64, im: f64) -> C64 {
    Complex::new(re, im)
}

/// Real embedding `[Re X, -Im X; Im X, Re X]` of a complex matrix. It is an algebra
/// homomorphism (`emb(XY) = emb(X) emb(Y)`, `emb(X*) = emb(X)'`), maps Hermitian matrices to
/// symmetric ones, and each eigenvalue of a Hermitian `X` appears twice in `emb(X)`.
pub(crate) fn embed(x: &CMatrix) -> DMatrix<f64> {
    let (r, k) = x.shape();
    let mut out = DMatrix::zeros(2 * r, 2 * k);
    for j in 0..k {
        for i in 0..r {
            let v = x[(i, j)];
            out[(i, j)] = v.re;
            out[(i + r, j + k)] = v.re;
            out[(i, j + k)] = -v.im;
            out[(i + r, j)] = v.im;
        }
    }
    out
}

/// Largest eigenvalue of a Hermitian matrix (through its real embedding).
pub(crate) fn herm_max_eig(h: &CMatrix) -> f64 {
    eig_range(&embed(h)).1
}

/// Smallest eigenvalue of a Hermitian matrix (through its real embedding).
pub(crate) fn herm_min_eig(h: &CMatrix) -> f64 {
    eig_range(&embed(h)).0
}

/// Largest generalized eigenvalue of the Hermitian pencil `(A, D)`, `D > 0`: the least
/// `lambda` with `A <= lambda D`. `None` when `D` is not numerically positive definite.
pub(crate) fn gen_eig_max(a: &CMatrix, d: &CMatrix) -> Option<f64> {
    let de = sym(&embed(d));
    let ch = de.cholesky()?;
    let l = ch.l();
    let ae = sym(&embed(a));
    // L^-1 A L^-T
    let x = l.solve_lower_triangular(&ae)?;
    let y = l.solve_lower_triangular(&x.transpose())?;
    let v = eig_range(&y).1;
    v.is_finite().then_some(v)
}

/// Singular values (descending is not guaranteed by nalgebra: callers fold).
pub(crate) fn sigma_max(m: &CMatrix) -> f64 {
    if m.is_empty() {
        return 0.0;
    }
    m.clone()
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .fold(0.0, f64::max)
}

pub(crate) fn sigma_min(m: &CMatrix) -> f64 {
    m.clone()
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
}

/// Eigenvalues of a general complex matrix (complex Schur form); `None` if the QR iteration
/// does not converge.
pub(crate) fn eigenvalues(m: &CMatrix) -> Option<Vec<C64>> {
    let n = m.nrows();
    if n == 0 {
        return Some(vec![]);
    }
    let s = nalgebra::linalg::Schur::try_new(m.clone(), f64::EPSILON, 10_000)?;
    let (_, t) = s.unpack();
    let v: Vec<C64> = (0..n).map(|i| t[(i, i)]).collect();
    v.iter()
        .all(|z| z.re.is_finite() && z.im.is_finite())
        .then_some(v)
}

/// Hermitian square root and inverse square root of a positive definite Hermitian matrix.
pub(crate) fn herm_sqrt(d: &CMatrix) -> Option<(CMatrix, CMatrix)> {
    let n = d.nrows();
    let h = (d + d.adjoint()) * c(0.5, 0.0);
    let eig = h.symmetric_eigen();
    let mut s = CMatrix::zeros(n, n);
    let mut si = CMatrix::zeros(n, n);
    for k in 0..n {
        let l = eig.eigenvalues[k];
        if !(l > 0.0 && l.is_finite()) {
            return None;
        }
        let v = eig.eigenvectors.column(k);
        let vv = v * v.adjoint();
        s += &vv * c(l.sqrt(), 0.0);
        si += &vv * c(1.0 / l.sqrt(), 0.0);
    }
    Some((s, si))
}

/// Euclidean norm of a complex vector slice.
pub(crate) fn vnorm(v: &[C64]) -> f64 {
    v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt()
}

/// Deterministic xorshift generator for restarts (no dependency on `rand` in the library).
#[derive(Debug, Clone)]
pub(crate) struct XorShift(u64);

impl XorShift {
    pub(crate) fn new(seed: u64) -> Self {
        XorShift(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub(crate) fn next_f64(&mut self) -> f64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        (x >> 11) as f64 / (1u64 << 53) as f64
    }
    /// A complex number with both parts uniform in [-1, 1).
    pub(crate) fn complex(&mut self) -> C64 {
        c(2.0 * self.next_f64() - 1.0, 2.0 * self.next_f64() - 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geneig_and_eigs() {
        let a =
            CMatrix::from_row_slice(2, 2, &[c(2.0, 0.0), c(0.0, 1.0), c(0.0, -1.0), c(2.0, 0.0)]);
        let d = CMatrix::identity(2, 2);
        assert!((gen_eig_max(&a, &d).unwrap() - 3.0).abs() < 1e-12);
        let e = eigenvalues(&a).unwrap();
        let mut r: Vec<f64> = e.iter().map(|z| z.re).collect();
        r.sort_by(|x, y| x.partial_cmp(y).unwrap());
        assert!((r[0] - 1.0).abs() < 1e-12 && (r[1] - 3.0).abs() < 1e-12);
        let (s, si) = herm_sqrt(&a).unwrap();
        assert!((&s * &s - &a).norm() < 1e-12);
        assert!((&s * &si - d).norm() < 1e-12);
    }
}
