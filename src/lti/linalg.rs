//! Small dense linear-algebra helpers, the one copy for the crate: fallible wrappers around
//! nalgebra decompositions (which panic or loop on bad input) and conversions (crate-internal),
//! and the public dense helpers used by synthesis, analysis and the simulation core (symmetric
//! part, symmetric eigenvalues and their range, null space, largest entry, concatenation).

use nalgebra::{Complex, DMatrix};

use super::ss::CMatrix;
use crate::error::{Error, Result};

/// Iteration cap handed to nalgebra's iterative decompositions (0 would mean "forever").
fn max_iter(n: usize) -> usize {
    1000 * (n + 10)
}

/// Real matrix as a complex one.
pub(crate) fn to_complex(m: &DMatrix<f64>) -> CMatrix {
    m.map(|v| Complex::new(v, 0.0))
}

/// Complex Schur form `M = U T U^*` (T upper triangular), for any square real matrix.
pub(crate) fn complex_schur(m: &DMatrix<f64>, routine: &str) -> Result<(CMatrix, CMatrix)> {
    let n = m.nrows();
    if n == 0 {
        return Ok((CMatrix::zeros(0, 0), CMatrix::zeros(0, 0)));
    }
    let s = nalgebra::linalg::Schur::try_new(to_complex(m), f64::EPSILON, max_iter(n))
        .ok_or_else(|| Error::numerical(routine, "Schur decomposition did not converge"))?;
    Ok(s.unpack())
}

/// Singular values (descending) of a real matrix; empty for an empty matrix.
pub(crate) fn singular_values(m: &DMatrix<f64>, routine: &str) -> Result<Vec<f64>> {
    if m.is_empty() {
        return Ok(Vec::new());
    }
    let svd = nalgebra::linalg::SVD::try_new(
        m.clone(),
        false,
        false,
        f64::EPSILON,
        max_iter(m.nrows().max(m.ncols())),
    )
    .ok_or_else(|| Error::numerical(routine, "SVD did not converge"))?;
    Ok(svd.singular_values.iter().copied().collect())
}

/// Full SVD `M = U diag(s) V^T` of a real matrix (descending s).
pub(crate) fn svd_full(
    m: &DMatrix<f64>,
    routine: &str,
) -> Result<(DMatrix<f64>, Vec<f64>, DMatrix<f64>)> {
    if m.is_empty() {
        return Err(Error::invalid(routine, "SVD of an empty matrix"));
    }
    let svd = nalgebra::linalg::SVD::try_new(
        m.clone(),
        true,
        true,
        f64::EPSILON,
        max_iter(m.nrows().max(m.ncols())),
    )
    .ok_or_else(|| Error::numerical(routine, "SVD did not converge"))?;
    let s = svd.singular_values.iter().copied().collect();
    match (svd.u, svd.v_t) {
        (Some(u), Some(vt)) => Ok((u, s, vt.transpose())),
        _ => Err(Error::numerical(routine, "SVD vectors missing")),
    }
}

/// Largest singular value of a complex matrix (0 for an empty one).
pub(crate) fn sigma_max_complex(m: &CMatrix, routine: &str) -> Result<f64> {
    if m.is_empty() {
        return Ok(0.0);
    }
    let svd = nalgebra::linalg::SVD::try_new(
        m.clone(),
        false,
        false,
        f64::EPSILON,
        max_iter(m.nrows().max(m.ncols())),
    )
    .ok_or_else(|| Error::numerical(routine, "SVD did not converge"))?;
    Ok(svd.singular_values.iter().copied().fold(0.0, f64::max))
}

/// Ratio sigma_min / sigma_max of a square matrix (0 if singular or empty-safe 1).
pub(crate) fn rcond_svd(m: &DMatrix<f64>, routine: &str) -> Result<f64> {
    let s = singular_values(m, routine)?;
    if s.is_empty() {
        return Ok(1.0);
    }
    let smax = s.iter().copied().fold(0.0, f64::max);
    let smin = s.iter().copied().fold(f64::INFINITY, f64::min);
    Ok(if smax == 0.0 { 0.0 } else { smin / smax })
}

/// Relative Frobenius distance `|a - b| / max(|a|, |b|, tiny)`.
#[cfg(test)]
pub(crate) fn rel_diff_c(a: &CMatrix, b: &CMatrix) -> f64 {
    let den = a.norm().max(b.norm()).max(1e-300);
    (a - b).norm() / den
}

/// Symmetric part `(M + M')/2`.
pub fn sym(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

/// Eigenvalues of the symmetric part of `m` (nalgebra's order).
pub fn eigenvalues_sym(m: &DMatrix<f64>) -> nalgebra::DVector<f64> {
    sym(m).symmetric_eigenvalues()
}

/// Smallest and largest eigenvalue of the symmetric part of `m`.
pub fn eig_range(m: &DMatrix<f64>) -> (f64, f64) {
    let e = eigenvalues_sym(m);
    let lo = e.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = e.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (lo, hi)
}

/// Orthonormal basis of the null space of `m` (columns), from the eigenvectors of `m' m`
/// (eigenvalues at most `1e-12` times the largest), each column signed so that its largest
/// entry is positive (deterministic).
pub fn null_space(m: &DMatrix<f64>) -> DMatrix<f64> {
    let k = m.ncols();
    let g = sym(&(m.transpose() * m));
    let e = g.symmetric_eigen();
    let top = e
        .eigenvalues
        .iter()
        .copied()
        .fold(0.0, f64::max)
        .max(1e-300);
    let mut idx: Vec<usize> = (0..k)
        .filter(|&i| e.eigenvalues[i] <= 1e-12 * top)
        .collect();
    idx.sort_unstable();
    let mut out = DMatrix::zeros(k, idx.len());
    for (c, &i) in idx.iter().enumerate() {
        let mut v = e.eigenvectors.column(i).clone_owned();
        // deterministic sign: largest entry positive
        let (mut best, mut bv) = (0usize, 0.0f64);
        for (r, x) in v.iter().enumerate() {
            if x.abs() > bv.abs() + 1e-14 {
                best = r;
                bv = *x;
            }
        }
        if v[best] < 0.0 {
            v = -v;
        }
        out.set_column(c, &v);
    }
    out
}

/// Largest absolute entry (0 for an empty matrix).
pub fn max_abs(m: &DMatrix<f64>) -> f64 {
    m.iter().fold(0.0f64, |a, v| a.max(v.abs()))
}

/// `[a, b]` (same number of rows).
pub fn hcat(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(a.nrows(), a.ncols() + b.ncols());
    m.view_mut((0, 0), a.shape()).copy_from(a);
    m.view_mut((0, a.ncols()), b.shape()).copy_from(b);
    m
}

/// `[a; b]` (same number of columns).
pub fn vcat(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(a.nrows() + b.nrows(), a.ncols());
    m.view_mut((0, 0), a.shape()).copy_from(a);
    m.view_mut((a.nrows(), 0), b.shape()).copy_from(b);
    m
}
