//! The rate-bounded synthesis LMIs (docs/synthesis.md §13.3; Wu et al. 1996, Apkarian and
//! Adams 1998), per grid point `theta_j` and per combination `nu` of rate extremes:
//!
//! ```text
//! [ He(A Y + B2 C^) - Yd      (.)'                    (.)'      (.)'
//!   A^ + (A + B2 D^ C2)'      He(X A + B^ C2) + Xd    (.)'      (.)'
//!   (B1 + B2 D^ D21)'         (X B1 + B^ D21)'        -gamma I  (.)'
//!   C1 Y + D12 C^             C1 + D12 D^ C2          D11 + D12 D^ D21   -gamma I ] < 0
//! [ X  I ; I  Y ] > 0
//! ```
//!
//! with `X = X(theta_j)`, `Xd = sum_i nu_i dX/dtheta_i(theta_j)` (same for Y) and one
//! `(A^, B^, C^, D^)` per grid point, the same for every `nu`: the LMI is affine in `nu`, so
//! the rate extremes cover the whole rate box. Optional frozen pole disk `|s| <= r` per point
//! (Chilali-Gahinet with `X(theta_j), Y(theta_j)`, module docs of [`crate::synthesis`]).

use nalgebra::DMatrix;

use super::basis::Basis;
use super::grid::ParameterGrid;
use super::RateVariant;
use crate::error::Result;
use crate::interconnect::FrozenPlant;
use crate::sdp::{AffineMat, Lmi, MatVar, Sdp, Sense};

/// The decision variables of one rate-bounded SDP.
pub(super) struct RateVars {
    /// `X_k`, one per basis term.
    pub(super) x: Vec<MatVar>,
    /// `Y_k` per basis term (full), or the one constant `Y` (rate-free).
    pub(super) y: Vec<MatVar>,
    /// `(A^, B^, C^, D^)` per grid point.
    pub(super) points: Vec<[MatVar; 4]>,
}

/// Declare the variables.
pub(super) fn declare(
    sdp: &mut Sdp,
    n: usize,
    nu: usize,
    ny: usize,
    basis: &Basis,
    variant: RateVariant,
    n_points: usize,
) -> RateVars {
    let x = (0..basis.len()).map(|_| sdp.symmetric(n)).collect();
    let ny_terms = match variant {
        RateVariant::Full => basis.len(),
        RateVariant::RateFree => 1,
    };
    let y = (0..ny_terms).map(|_| sdp.symmetric(n)).collect();
    let points = (0..n_points)
        .map(|_| {
            [
                sdp.full(n, n),
                sdp.full(n, ny),
                sdp.full(nu, n),
                sdp.full(nu, ny),
            ]
        })
        .collect();
    RateVars { x, y, points }
}

fn combo(vars: &[MatVar], coef: &[f64], n: usize) -> AffineMat {
    let mut out = AffineMat::zeros(n, n);
    for (v, c) in vars.iter().zip(coef) {
        if *c != 0.0 {
            out = out.add(&v.expr().scale(*c));
        }
    }
    out
}

impl RateVars {
    /// `X(theta)` as an expression.
    pub(super) fn x_at(&self, basis: &Basis, theta: &[f64], n: usize) -> AffineMat {
        combo(&self.x, &basis.values(theta), n)
    }
    /// `Y(theta)`.
    pub(super) fn y_at(&self, basis: &Basis, theta: &[f64], n: usize) -> AffineMat {
        if self.y.len() == 1 {
            return self.y[0].expr();
        }
        combo(&self.y, &basis.values(theta), n)
    }
    fn dot(vars: &[MatVar], basis: &Basis, theta: &[f64], rate: &[f64], n: usize) -> AffineMat {
        let mut out = AffineMat::zeros(n, n);
        for (j, r) in rate.iter().enumerate() {
            if *r != 0.0 {
                out = out.add(&combo(vars, &basis.derivatives(theta, j), n).scale(*r));
            }
        }
        out
    }
    /// `dX/dt` at `rate`.
    pub(super) fn x_dot(&self, basis: &Basis, theta: &[f64], rate: &[f64], n: usize) -> AffineMat {
        Self::dot(&self.x, basis, theta, rate, n)
    }
    /// `dY/dt` at `rate` (zero in the rate-free variant).
    pub(super) fn y_dot(&self, basis: &Basis, theta: &[f64], rate: &[f64], n: usize) -> AffineMat {
        if self.y.len() == 1 {
            return AffineMat::zeros(n, n);
        }
        Self::dot(&self.y, basis, theta, rate, n)
    }
}

fn neg_gamma(gamma: std::result::Result<f64, &MatVar>, k: usize) -> AffineMat {
    match gamma {
        Ok(g) => AffineMat::constant(&(DMatrix::identity(k, k) * -g)),
        Err(v) => AffineMat::scaled_identity(v, k, -1.0),
    }
}

/// Add the bounded-real LMIs with rate terms at every grid point and rate extreme, the
/// coupling `[X I; I Y] >= margin I` (or `>= t I` when `t` is given) at every point and the
/// optional frozen disk.
#[allow(clippy::too_many_arguments)]
pub(super) fn constrain(
    sdp: &mut Sdp,
    v: &RateVars,
    grid: &ParameterGrid,
    plants: &[FrozenPlant],
    basis: &Basis,
    gamma: std::result::Result<f64, &MatVar>,
    t: Option<&MatVar>,
    disk_radius: Option<f64>,
    margin: f64,
) -> Result<()> {
    let extremes = grid.rate_extremes();
    for (j, p) in plants.iter().enumerate() {
        let th = grid.point(j);
        let n = p.a.nrows();
        let x = v.x_at(basis, &th, n);
        let y = v.y_at(basis, &th, n);
        let dots: Vec<(AffineMat, AffineMat)> = extremes
            .iter()
            .map(|nu| (v.x_dot(basis, &th, nu, n), v.y_dot(basis, &th, nu, n)))
            .collect();
        let lyap = PointLyapunov {
            x: &x,
            y: &y,
            dots: &dots,
        };
        point_lmis(sdp, j, p, &lyap, &v.points[j], gamma, disk_radius, margin)?;
        coupling(sdp, j, &x, &y, t, margin)?;
    }
    Ok(())
}

/// `X(theta_j)`, `Y(theta_j)` and, per rate extreme, `(dX/dt, dY/dt)` at one grid point, as
/// expressions (variables, or constants when X and Y are fixed).
pub(super) struct PointLyapunov<'a> {
    pub(super) x: &'a AffineMat,
    pub(super) y: &'a AffineMat,
    pub(super) dots: &'a [(AffineMat, AffineMat)],
}

/// The bounded-real LMI of grid point `j` at every rate extreme of `lyap.dots` with the
/// point's controller variables `ctrl = (A^, B^, C^, D^)`, and the optional frozen disk.
#[allow(clippy::too_many_arguments)]
pub(super) fn point_lmis(
    sdp: &mut Sdp,
    j: usize,
    p: &FrozenPlant,
    lyap: &PointLyapunov,
    ctrl: &[MatVar; 4],
    gamma: std::result::Result<f64, &MatVar>,
    disk_radius: Option<f64>,
    margin: f64,
) -> Result<()> {
    let (n, nw, nz) = (p.a.nrows(), p.b1.ncols(), p.c1.nrows());
    let (x, y) = (lyap.x, lyap.y);
    let [ah, bh, ch, dh] = ctrl.map(|m| m.expr());
    let ay_b2c = y.lmul(&p.a).add(&ch.lmul(&p.b2));
    let xa_bc2 = x.rmul(&p.a).add(&bh.rmul(&p.c2));
    let acl = dh.lmul(&p.b2).rmul(&p.c2).add_const(&p.a);
    let b21 = ah.add(&acl.transpose());
    let b30 = dh.lmul(&p.b2).rmul(&p.d21).add_const(&p.b1).transpose();
    let b31 = x.rmul(&p.b1).add(&bh.rmul(&p.d21)).transpose();
    let b40 = y.lmul(&p.c1).add(&ch.lmul(&p.d12));
    let b41 = dh.lmul(&p.d12).rmul(&p.c2).add_const(&p.c1);
    let b42 = dh.lmul(&p.d12).rmul(&p.d21).add_const(&p.d11);
    for (e, (xd, yd)) in lyap.dots.iter().enumerate() {
        let mut f = Lmi::new(2 * n + nw + nz);
        f.add(0, 0, &ay_b2c.he().add(&yd.scale(-1.0)))?;
        f.add(n, 0, &b21)?;
        f.add(n, n, &xa_bc2.he().add(xd))?;
        f.add(2 * n, 0, &b30)?;
        f.add(2 * n, n, &b31)?;
        f.add(2 * n, 2 * n, &neg_gamma(gamma, nw))?;
        f.add(2 * n + nw, 0, &b40)?;
        f.add(2 * n + nw, n, &b41)?;
        f.add(2 * n + nw, 2 * n, &b42)?;
        f.add(2 * n + nw, 2 * n + nw, &neg_gamma(gamma, nz))?;
        sdp.constrain(
            &format!("rate-bounded bounded-real point {j} rate extreme {e}"),
            f,
            Sense::Nsd,
            margin,
        );
    }
    if let Some(r) = disk_radius {
        let mut d = Lmi::new(4 * n);
        let neg_i = AffineMat::constant(&-DMatrix::identity(n, n));
        d.add(0, 0, &y.scale(-1.0))?;
        d.add(n, 0, &neg_i)?;
        d.add(n, n, &x.scale(-1.0))?;
        d.add(2 * n, 2 * n, &y.scale(-1.0))?;
        d.add(3 * n, 2 * n, &neg_i)?;
        d.add(3 * n, 3 * n, &x.scale(-1.0))?;
        // upper-right block [[AY + B2 C^, A + B2 D^ C2]; [A^, XA + B^ C2]] / r
        d.add(0, 2 * n, &ay_b2c.scale(1.0 / r))?;
        d.add(0, 3 * n, &acl.scale(1.0 / r))?;
        d.add(n, 2 * n, &ah.scale(1.0 / r))?;
        d.add(n, 3 * n, &xa_bc2.scale(1.0 / r))?;
        sdp.constrain(&format!("pole disk point {j}"), d, Sense::Nsd, margin);
    }
    Ok(())
}

/// The coupling `[X I; I Y] >= margin I` of grid point `j` (`[X - t I, I; I, Y - t I]` when
/// `t` is given, the back-off).
pub(super) fn coupling(
    sdp: &mut Sdp,
    j: usize,
    x: &AffineMat,
    y: &AffineMat,
    t: Option<&MatVar>,
    margin: f64,
) -> Result<()> {
    let n = x.rows;
    let (xt, yt) = match t {
        Some(t) => (
            x.add(&AffineMat::scaled_identity(t, n, -1.0)),
            y.add(&AffineMat::scaled_identity(t, n, -1.0)),
        ),
        None => (x.clone(), y.clone()),
    };
    let mut c2 = Lmi::new(2 * n);
    c2.add(0, 0, &xt)?;
    c2.add(n, 0, &AffineMat::constant(&DMatrix::identity(n, n)))?;
    c2.add(n, n, &yt)?;
    sdp.constrain(
        &format!("coupling [X I; I Y] point {j}"),
        c2,
        Sense::Psd,
        margin,
    );
    Ok(())
}

/// The back-off bounds `X(theta_j) <= kappa I`, `Y(theta_j) <= kappa I` at every point.
pub(super) fn kappa_bounds(
    sdp: &mut Sdp,
    v: &RateVars,
    grid: &ParameterGrid,
    basis: &Basis,
    n: usize,
    kappa: f64,
) -> Result<()> {
    let k = DMatrix::identity(n, n) * kappa;
    for j in 0..grid.len() {
        let th = grid.point(j);
        for (name, e) in [("X", v.x_at(basis, &th, n)), ("Y", v.y_at(basis, &th, n))] {
            let mut l = Lmi::new(n);
            l.add(0, 0, &e.add_const(&-&k))?;
            sdp.constrain(&format!("{name} <= kappa I point {j}"), l, Sense::Nsd, 0.0);
        }
    }
    Ok(())
}
