//! Reconstruction of the vertex controllers from `(X, Y)` and the change-of-variables
//! solution (module docs of [`crate::synthesis`], step 3).

use nalgebra::DMatrix;

use super::backoff::Backoff;
use super::LpvController;
use crate::error::{Error, Result};
use crate::interconnect::GeneralizedPlant;
use crate::lti::StateSpace;

/// `I - X Y = N M'` by SVD (`N = U S^1/2`, `M = V S^1/2`); returns `(M, N, cond M, cond N)`.
pub fn factor_coupling(
    x: &DMatrix<f64>,
    y: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, DMatrix<f64>, f64, f64)> {
    let n = x.nrows();
    let r = DMatrix::identity(n, n) - x * y;
    let svd = r.svd(true, true);
    let u = svd
        .u
        .ok_or_else(|| Error::numerical("reconstruction", "SVD failed"))?;
    let vt = svd
        .v_t
        .ok_or_else(|| Error::numerical("reconstruction", "SVD failed"))?;
    let s = &svd.singular_values;
    let smax = s.iter().copied().fold(0.0, f64::max);
    let smin = s.iter().copied().fold(f64::INFINITY, f64::min);
    if smin.is_nan() || smin <= 1e-14 * smax.max(1.0) {
        return Err(Error::numerical(
            "reconstruction",
            format!("I - X Y is singular (singular values {smin:e} .. {smax:e})"),
        ));
    }
    let sq = DMatrix::from_diagonal(&s.map(f64::sqrt));
    let nmat = &u * &sq;
    let m = vt.transpose() * &sq;
    let cond = (smax / smin).sqrt();
    Ok((m, nmat, cond, cond))
}

/// Step 3's result: the LPV controller and the conditioning of the factors of `I - X Y`.
#[derive(Debug, Clone)]
pub struct Reconstruction {
    /// The vertex controllers, interpolated multilinearly between the box corners.
    pub controller: LpvController,
    /// Condition number of M, `sqrt(s_max / s_min)` of `I - X Y` (docs/synthesis.md §6).
    pub cond_m: f64,
    /// Condition number of N (equal to `cond_m`).
    pub cond_n: f64,
}

/// The vertex controllers `(A_K, B_K, C_K, D_K)` from the back-off solution.
pub fn reconstruct(p: &GeneralizedPlant, b: &Backoff) -> Result<Reconstruction> {
    let (x, y) = (&b.x, &b.y);
    let (m, nmat, cond_m, cond_n) = factor_coupling(x, y)?;
    let mt_inv = m
        .transpose()
        .try_inverse()
        .ok_or_else(|| Error::numerical("reconstruction", "M is singular"))?;
    let n_inv = nmat
        .clone()
        .try_inverse()
        .ok_or_else(|| Error::numerical("reconstruction", "N is singular"))?;
    let mut ks = Vec::new();
    for (v, cv) in p.vertices.iter().zip(&b.vertices) {
        let (ah, bh, ch, dk) = (&cv.ah, &cv.bh, &cv.ch, &cv.dh);
        let ck = (ch - dk * &p.c2 * y) * &mt_inv;
        let bk = &n_inv * (bh - x * &p.b2 * dk);
        let ak = &n_inv
            * (ah - x * (&v.a - &p.b2 * dk * &p.c2) * y - bh * &p.c2 * y - x * &p.b2 * ch)
            * &mt_inv;
        ks.push(StateSpace::new(ak, bk, ck, dk.clone())?);
    }
    Ok(Reconstruction {
        controller: LpvController::new(p.parameters.clone(), ks)?,
        cond_m,
        cond_n,
    })
}
