//! Polytopic LPV H-infinity synthesis (change of variables, Scherer-Gahinet-Chilali 1997)
//! and the independent closed-loop bounded-real certificate (SPEC 3).
//!
//! # Generalized plant
//!
//! At vertex `i` of the parameter box (corners in binary order: bit `k` of the vertex index
//! is 0 for the lower and 1 for the upper bound of parameter `k`)
//!
//! ```text
//! x' = A_i x + B1_i w + B2 u
//! z  = C1_i x + D11_i w + D12 u
//! y  = C2 x + D21 w                (D22 = 0)
//! ```
//!
//! `B2, C2, D12, D21` must not depend on the parameters and `D22` must vanish; a plant that
//! breaks this is refused by [`GeneralizedPlant::new`], naming the matrix.
//!
//! # Synthesis LMIs
//!
//! Common `X, Y` (n x n, symmetric), per vertex `(A^_i, B^_i, C^_i, D^_i)`:
//!
//! ```text
//! [ He(A_i Y + B2 C^_i)            (.)'                      (.)'       (.)'
//!   A^_i + (A_i + B2 D^_i C2)'     He(X A_i + B^_i C2)       (.)'       (.)'
//!   (B1_i + B2 D^_i D21)'          (X B1_i + B^_i D21)'      -gamma I   (.)'
//!   C1_i Y + D12 C^_i              C1_i + D12 D^_i C2        D11_i + D12 D^_i D21   -gamma I ] < 0
//! [ X  I ; I  Y ] > 0
//! ```
//!
//! This is the bounded-real LMI of the closed loop after the congruence with
//! `Pi_1 = [Y I; M' 0]` (`X_cl Pi_1 = Pi_2 = [I X; 0 N']`), with
//! `Pi_1' X_cl A_cl Pi_1 = [A Y + B2 C^, A + B2 D^ C2; A^, X A + B^ C2]`.
//!
//! Closed-loop pole region, the Chilali-Gahinet disk `|s| <= r`: `A_cl` has its eigenvalues in
//! the disk iff some `X_cl > 0` satisfies `[-r X_cl, X_cl A_cl; A_cl' X_cl, -r X_cl] < 0`.
//! The congruence with `diag(Pi_1, Pi_1)` turns it into, per vertex (divided by `r`),
//!
//! ```text
//! [ -Y        -I       (A_i Y + B2 C^_i)/r   (A_i + B2 D^_i C2)/r
//!   -I        -X       A^_i/r                (X A_i + B^_i C2)/r
//!   (.)'      (.)'     -Y                    -I
//!   (.)'      (.)'     -I                    -X                   ] < 0.
//! ```
//!
//! Steps: (1) minimize gamma: `gamma_opt`; (2) back-off: fix `gamma = (1 + eps) gamma_opt` and
//! maximize `t` with `[X I; I Y] >= t I`, `X <= kappa I`, `Y <= kappa I` (this keeps
//! `I - X Y` away from singularity; minimizing trace X + trace Y would do the opposite);
//! (3) reconstruction, per vertex, from `I - X Y = N M'` (SVD, `N = U S^1/2`, `M = V S^1/2`):
//!
//! ```text
//! D_K = D^
//! C_K = (C^ - D_K C2 Y) M^-T
//! B_K = N^-1 (B^ - X B2 D_K)
//! A_K = N^-1 (A^ - X (A - B2 D_K C2) Y - B^ C2 Y - X B2 C^) M^-T
//! ```
//!
//! Since `X, Y` are common and the map is affine in `(A_i, A^_i, ...)`, the controller of an
//! interior parameter is the multilinear (box) interpolation of the vertex controllers, and the
//! closed loop is then in the convex hull of the vertex closed loops.
//!
//! # Certificate
//!
//! [`certify`] minimizes gamma in the closed-loop bounded-real LMI with ONE `P`
//!
//! ```text
//! P > 0,   [ A_i' P + P A_i   P B_i     C_i'
//!            B_i' P           -gamma I  D_i'
//!            C_i              D_i       -gamma I ] < 0    at every vertex i,
//! ```
//!
//! independently of the synthesis variables, then checks the returned `P` in f64 by
//! eigenvalues, enlarging gamma in small relative steps if the check fails.

use std::time::Instant;

use nalgebra::{Complex, DMatrix, DVector};

use crate::error::{check_finite, Error, Result};
use crate::lti::StateSpace;
use crate::sdp::{AffineMat, Lmi, MatVar, Sdp, SdpSettings, SdpSolution, SdpStatus, Sense};

/// The nine matrices of a generalized plant at one parameter value.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantMatrices {
    pub a: DMatrix<f64>,
    pub b1: DMatrix<f64>,
    pub b2: DMatrix<f64>,
    pub c1: DMatrix<f64>,
    pub c2: DMatrix<f64>,
    pub d11: DMatrix<f64>,
    pub d12: DMatrix<f64>,
    pub d21: DMatrix<f64>,
    pub d22: DMatrix<f64>,
}

impl PlantMatrices {
    /// Check shapes and finiteness, naming the matrix.
    pub fn validate(&self) -> Result<()> {
        let n = self.a.nrows();
        let nw = self.b1.ncols();
        let nu = self.b2.ncols();
        let nz = self.c1.nrows();
        let ny = self.c2.nrows();
        let shapes = [
            ("A", &self.a, n, n),
            ("B1", &self.b1, n, nw),
            ("B2", &self.b2, n, nu),
            ("C1", &self.c1, nz, n),
            ("C2", &self.c2, ny, n),
            ("D11", &self.d11, nz, nw),
            ("D12", &self.d12, nz, nu),
            ("D21", &self.d21, ny, nw),
            ("D22", &self.d22, ny, nu),
        ];
        for (name, m, r, c) in shapes {
            if m.nrows() != r || m.ncols() != c {
                return Err(Error::dimension(
                    name,
                    format!("{r}x{c}"),
                    format!("{}x{}", m.nrows(), m.ncols()),
                ));
            }
            check_finite(name, m)?;
        }
        Ok(())
    }
}

/// Vertex data of a polytopic generalized plant: the parameter-dependent part.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantVertex {
    pub parameters: Vec<f64>,
    pub a: DMatrix<f64>,
    pub b1: DMatrix<f64>,
    pub c1: DMatrix<f64>,
    pub d11: DMatrix<f64>,
}

/// A polytopic generalized plant over a parameter box, with constant `B2, C2, D12, D21` and
/// `D22 = 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct GeneralizedPlant {
    pub bounds: Vec<[f64; 2]>,
    pub vertices: Vec<PlantVertex>,
    pub b2: DMatrix<f64>,
    pub c2: DMatrix<f64>,
    pub d12: DMatrix<f64>,
    pub d21: DMatrix<f64>,
}

/// Corner `index` of a box: bit k selects the lower (0) or upper (1) bound of parameter k.
pub fn box_corner(bounds: &[[f64; 2]], index: usize) -> Vec<f64> {
    bounds
        .iter()
        .enumerate()
        .map(|(k, b)| if (index >> k) & 1 == 1 { b[1] } else { b[0] })
        .collect()
}

/// Multilinear (box) interpolation weights of the 2^n corners at `theta` (clamped to the box).
pub fn box_weights(bounds: &[[f64; 2]], theta: &[f64]) -> Vec<f64> {
    let nv = 1usize << bounds.len();
    (0..nv)
        .map(|v| {
            bounds
                .iter()
                .enumerate()
                .map(|(k, b)| {
                    let s = ((theta[k] - b[0]) / (b[1] - b[0])).clamp(0.0, 1.0);
                    if (v >> k) & 1 == 1 {
                        s
                    } else {
                        1.0 - s
                    }
                })
                .product()
        })
        .collect()
}

fn check_box(bounds: &[[f64; 2]]) -> Result<()> {
    if bounds.is_empty() {
        return Err(Error::invalid("parameter box", "no parameters (empty box)"));
    }
    for (k, b) in bounds.iter().enumerate() {
        if !(b[0].is_finite() && b[1].is_finite() && b[0] < b[1]) {
            return Err(Error::invalid(
                format!("parameter box [{k}]"),
                format!("need finite lower < upper, got [{}, {}]", b[0], b[1]),
            ));
        }
    }
    Ok(())
}

fn max_abs(m: &DMatrix<f64>) -> f64 {
    m.iter().fold(0.0f64, |a, v| a.max(v.abs()))
}

impl GeneralizedPlant {
    /// Build from the full plant matrices at the box corners (`corners[i]` at
    /// [`box_corner`]`(bounds, i)`). Refuses parameter-dependent `B2, C2, D12, D21` and a
    /// nonzero `D22`, naming the matrix.
    pub fn new(bounds: Vec<[f64; 2]>, corners: Vec<PlantMatrices>) -> Result<Self> {
        check_box(&bounds)?;
        let nv = 1usize << bounds.len();
        if corners.len() != nv {
            return Err(Error::dimension("plant vertices", nv, corners.len()));
        }
        for (i, c) in corners.iter().enumerate() {
            c.validate().map_err(|e| match e {
                Error::Dimension {
                    field,
                    expected,
                    got,
                } => Error::Dimension {
                    field: format!("{field} at vertex {i}"),
                    expected,
                    got,
                },
                other => other,
            })?;
        }
        let first = &corners[0];
        let dims = |c: &PlantMatrices| {
            (
                c.a.nrows(),
                c.b1.ncols(),
                c.b2.ncols(),
                c.c1.nrows(),
                c.c2.nrows(),
            )
        };
        for (i, c) in corners.iter().enumerate() {
            if dims(c) != dims(first) {
                return Err(Error::dimension(
                    format!("plant at vertex {i}"),
                    format!("{:?}", dims(first)),
                    format!("{:?}", dims(c)),
                ));
            }
            if max_abs(&c.d22) != 0.0 {
                return Err(Error::invalid(
                    "D22",
                    format!(
                        "must be zero for the polytopic synthesis (vertex {i}: max |D22| = {:e})",
                        max_abs(&c.d22)
                    ),
                ));
            }
            for (name, m, m0) in [
                ("B2", &c.b2, &first.b2),
                ("C2", &c.c2, &first.c2),
                ("D12", &c.d12, &first.d12),
                ("D21", &c.d21, &first.d21),
            ] {
                let diff = max_abs(&(m - m0));
                if diff > 1e-12 * (1.0 + max_abs(m0)) {
                    return Err(Error::invalid(
                        name,
                        format!(
                            "depends on the parameters (vertex {i} {:?} differs from vertex 0 by {diff:e}); \
                             the polytopic method needs it constant",
                            box_corner(&bounds, i)
                        ),
                    ));
                }
            }
        }
        let vertices = corners
            .iter()
            .enumerate()
            .map(|(i, c)| PlantVertex {
                parameters: box_corner(&bounds, i),
                a: c.a.clone(),
                b1: c.b1.clone(),
                c1: c.c1.clone(),
                d11: c.d11.clone(),
            })
            .collect();
        Ok(GeneralizedPlant {
            bounds,
            vertices,
            b2: first.b2.clone(),
            c2: first.c2.clone(),
            d12: first.d12.clone(),
            d21: first.d21.clone(),
        })
    }
    /// Build by evaluating `plant_at(theta)` at every box corner.
    pub fn from_box<F>(bounds: Vec<[f64; 2]>, mut plant_at: F) -> Result<Self>
    where
        F: FnMut(&[f64]) -> Result<PlantMatrices>,
    {
        check_box(&bounds)?;
        let nv = 1usize << bounds.len();
        let corners = (0..nv)
            .map(|i| plant_at(&box_corner(&bounds, i)))
            .collect::<Result<Vec<_>>>()?;
        Self::new(bounds, corners)
    }
    pub fn nx(&self) -> usize {
        self.b2.nrows()
    }
    pub fn nu(&self) -> usize {
        self.b2.ncols()
    }
    pub fn ny(&self) -> usize {
        self.c2.nrows()
    }
    pub fn nw(&self) -> usize {
        self.d21.ncols()
    }
    pub fn nz(&self) -> usize {
        self.d12.nrows()
    }
    /// The full matrices at vertex `i`.
    pub fn vertex_matrices(&self, i: usize) -> PlantMatrices {
        let v = &self.vertices[i];
        PlantMatrices {
            a: v.a.clone(),
            b1: v.b1.clone(),
            b2: self.b2.clone(),
            c1: v.c1.clone(),
            c2: self.c2.clone(),
            d11: v.d11.clone(),
            d12: self.d12.clone(),
            d21: self.d21.clone(),
            d22: DMatrix::zeros(self.ny(), self.nu()),
        }
    }
}

/// A gain-scheduled controller: vertex controllers (inputs y, output u) interpolated
/// multilinearly over the box.
#[derive(Debug, Clone, PartialEq)]
pub struct LpvController {
    pub bounds: Vec<[f64; 2]>,
    pub vertices: Vec<StateSpace>,
}

impl LpvController {
    /// Controller order.
    pub fn order(&self) -> usize {
        self.vertices[0].nx()
    }
    /// The frozen controller `K(theta)` (theta clamped to the box).
    pub fn at(&self, theta: &[f64]) -> Result<StateSpace> {
        if theta.len() != self.bounds.len() {
            return Err(Error::dimension("theta", self.bounds.len(), theta.len()));
        }
        let w = box_weights(&self.bounds, theta);
        let k0 = &self.vertices[0];
        let mut a = DMatrix::zeros(k0.nx(), k0.nx());
        let mut b = DMatrix::zeros(k0.nx(), k0.nu());
        let mut c = DMatrix::zeros(k0.ny(), k0.nx());
        let mut d = DMatrix::zeros(k0.ny(), k0.nu());
        for (wi, k) in w.iter().zip(&self.vertices) {
            a += &k.a * *wi;
            b += &k.b * *wi;
            c += &k.c * *wi;
            d += &k.d * *wi;
        }
        StateSpace::new(a, b, c, d)
    }
    /// Fastest controller pole magnitude (rad/s) over the vertices.
    pub fn fastest_pole(&self) -> f64 {
        self.vertices
            .iter()
            .flat_map(|k| k.poles())
            .map(|p| p.norm())
            .fold(0.0, f64::max)
    }
}

/// Closed loop of a plant (with `D22 = 0`) and a controller `u = K y`, from `w` to `z`:
///
/// ```text
/// A_cl = [A + B2 D_K C2, B2 C_K; B_K C2, A_K]    B_cl = [B1 + B2 D_K D21; B_K D21]
/// C_cl = [C1 + D12 D_K C2, D12 C_K]              D_cl = D11 + D12 D_K D21
/// ```
pub fn closed_loop(p: &PlantMatrices, k: &StateSpace) -> Result<StateSpace> {
    if max_abs(&p.d22) != 0.0 {
        return Err(Error::invalid("D22", "closed_loop needs D22 = 0"));
    }
    if k.nu() != p.c2.nrows() || k.ny() != p.b2.ncols() {
        return Err(Error::dimension(
            "controller",
            format!("{} inputs, {} outputs", p.c2.nrows(), p.b2.ncols()),
            format!("{} inputs, {} outputs", k.nu(), k.ny()),
        ));
    }
    let n = p.a.nrows();
    let nk = k.nx();
    let mut a = DMatrix::zeros(n + nk, n + nk);
    a.view_mut((0, 0), (n, n))
        .copy_from(&(&p.a + &p.b2 * &k.d * &p.c2));
    a.view_mut((0, n), (n, nk)).copy_from(&(&p.b2 * &k.c));
    a.view_mut((n, 0), (nk, n)).copy_from(&(&k.b * &p.c2));
    a.view_mut((n, n), (nk, nk)).copy_from(&k.a);
    let nw = p.b1.ncols();
    let mut b = DMatrix::zeros(n + nk, nw);
    b.view_mut((0, 0), (n, nw))
        .copy_from(&(&p.b1 + &p.b2 * &k.d * &p.d21));
    b.view_mut((n, 0), (nk, nw)).copy_from(&(&k.b * &p.d21));
    let nz = p.c1.nrows();
    let mut c = DMatrix::zeros(nz, n + nk);
    c.view_mut((0, 0), (nz, n))
        .copy_from(&(&p.c1 + &p.d12 * &k.d * &p.c2));
    c.view_mut((0, n), (nz, nk)).copy_from(&(&p.d12 * &k.c));
    let d = &p.d11 + &p.d12 * &k.d * &p.d21;
    StateSpace::new(a, b, c, d)
}

/// Options of [`synthesize`].
#[derive(Debug, Clone, PartialEq)]
pub struct SynthesisOptions {
    /// Back-off eps: the conditioning re-solve runs at `(1 + eps) gamma_opt` (default 0.05).
    pub backoff: f64,
    /// Closed-loop pole disk radius `r_max` in rad/s; `None` switches the region off.
    pub disk_radius: Option<f64>,
    /// Bound `X, Y <= kappa I` of the back-off problem.
    pub kappa: f64,
    /// Strictness margin of the synthesis LMIs.
    pub margin: f64,
    pub sdp: SdpSettings,
}

impl Default for SynthesisOptions {
    fn default() -> Self {
        SynthesisOptions {
            backoff: 0.05,
            disk_radius: Some(1e4),
            kappa: 1e4,
            margin: 1e-8,
            sdp: SdpSettings::default(),
        }
    }
}

/// Solver report of one SDP solve.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveReport {
    pub problem: String,
    pub status: SdpStatus,
    pub iterations: u32,
    pub primal_residual: f64,
    pub dual_residual: f64,
    pub solve_time_s: f64,
    pub setup_time_s: f64,
    pub n_vars: usize,
    pub n_rows: usize,
}

impl SolveReport {
    fn from(problem: &str, s: &SdpSolution) -> Self {
        SolveReport {
            problem: problem.to_string(),
            status: s.status,
            iterations: s.iterations,
            primal_residual: s.primal_residual,
            dual_residual: s.dual_residual,
            solve_time_s: s.solve_time_s,
            setup_time_s: s.setup_time_s,
            n_vars: s.n_vars,
            n_rows: s.n_rows,
        }
    }
}

/// Result of [`synthesize`] (before certification).
#[derive(Debug, Clone)]
pub struct Synthesis {
    /// The synthesis LMI bound (minimum gamma); NOT a certified number.
    pub gamma_opt: f64,
    /// The gamma the back-off solve was run at, `(1 + eps) gamma_opt` (synthesis bound).
    pub gamma_backoff: f64,
    /// The achieved `t` of the back-off problem.
    pub t_backoff: f64,
    pub x: DMatrix<f64>,
    pub y: DMatrix<f64>,
    pub cond_m: f64,
    pub cond_n: f64,
    pub controller: LpvController,
    pub solves: Vec<SolveReport>,
}

/// Decision variables of the change-of-variables problem.
struct CovVars {
    x: MatVar,
    y: MatVar,
    ah: Vec<MatVar>,
    bh: Vec<MatVar>,
    ch: Vec<MatVar>,
    dh: Vec<MatVar>,
}

/// Build the change-of-variables problem. `gamma`: `Err(var)` a decision variable, `Ok(value)`
/// fixed.
fn cov_problem(
    p: &GeneralizedPlant,
    gamma: std::result::Result<f64, &MatVar>,
    opts: &SynthesisOptions,
    sdp: &mut Sdp,
    vars: &CovVars,
) -> Result<()> {
    let n = p.nx();
    let (nw, nz) = (p.nw(), p.nz());
    let eye = |k: usize| DMatrix::<f64>::identity(k, k);
    let gamma_i = |k: usize| -> AffineMat {
        match gamma {
            Ok(g) => AffineMat::constant(&(eye(k) * -g)),
            Err(v) => AffineMat::scaled_identity(v, k, -1.0),
        }
    };
    let xe = vars.x.expr();
    let ye = vars.y.expr();
    for (i, v) in p.vertices.iter().enumerate() {
        let ah = vars.ah[i].expr();
        let bh = vars.bh[i].expr();
        let ch = vars.ch[i].expr();
        let dh = vars.dh[i].expr();
        // blocks
        let ay_b2ch = ye.lmul(&v.a).add(&ch.lmul(&p.b2)); // A Y + B2 C^
        let a_b2dc2 = dh.sandwich(&p.b2, &p.c2).add_const(&v.a); // A + B2 D^ C2
        let xa_bhc2 = xe.rmul(&v.a).add(&bh.rmul(&p.c2)); // X A + B^ C2
        let mut f = Lmi::new(2 * n + nw + nz);
        f.add(0, 0, &ay_b2ch.he())?;
        f.add(n, 0, &ah.add(&a_b2dc2.transpose()))?;
        f.add(n, n, &xa_bhc2.he())?;
        f.add(
            2 * n,
            0,
            &dh.sandwich(&p.b2, &p.d21).add_const(&v.b1).transpose(),
        )?;
        f.add(2 * n, n, &xe.rmul(&v.b1).add(&bh.rmul(&p.d21)).transpose())?;
        f.add(2 * n, 2 * n, &gamma_i(nw))?;
        f.add(2 * n + nw, 0, &ye.lmul(&v.c1).add(&ch.lmul(&p.d12)))?;
        f.add(2 * n + nw, n, &dh.sandwich(&p.d12, &p.c2).add_const(&v.c1))?;
        f.add(
            2 * n + nw,
            2 * n,
            &dh.sandwich(&p.d12, &p.d21).add_const(&v.d11),
        )?;
        f.add(2 * n + nw, 2 * n + nw, &gamma_i(nz))?;
        sdp.constrain(
            &format!("bounded-real vertex {i}"),
            f,
            Sense::Nsd,
            opts.margin,
        );
        if let Some(r) = opts.disk_radius {
            let s = 1.0 / r;
            let mut g = Lmi::new(4 * n);
            let minus_i = AffineMat::constant(&-eye(n));
            g.add(0, 0, &ye.scale(-1.0))?;
            g.add(n, 0, &minus_i)?;
            g.add(n, n, &xe.scale(-1.0))?;
            g.add(0, 2 * n, &ay_b2ch.scale(s))?;
            g.add(0, 3 * n, &a_b2dc2.scale(s))?;
            g.add(n, 2 * n, &ah.scale(s))?;
            g.add(n, 3 * n, &xa_bhc2.scale(s))?;
            g.add(2 * n, 2 * n, &ye.scale(-1.0))?;
            g.add(3 * n, 2 * n, &minus_i)?;
            g.add(3 * n, 3 * n, &xe.scale(-1.0))?;
            sdp.constrain(&format!("disk vertex {i}"), g, Sense::Nsd, opts.margin);
        }
    }
    Ok(())
}

fn cov_vars(p: &GeneralizedPlant, sdp: &mut Sdp) -> CovVars {
    let n = p.nx();
    let x = sdp.symmetric(n);
    let y = sdp.symmetric(n);
    let nv = p.vertices.len();
    let mut ah = Vec::new();
    let mut bh = Vec::new();
    let mut ch = Vec::new();
    let mut dh = Vec::new();
    for _ in 0..nv {
        ah.push(sdp.full(n, n));
        bh.push(sdp.full(n, p.ny()));
        ch.push(sdp.full(p.nu(), n));
        dh.push(sdp.full(p.nu(), p.ny()));
    }
    CovVars {
        x,
        y,
        ah,
        bh,
        ch,
        dh,
    }
}

/// `[X - t I, I; I, Y - t I] >= margin` (t variable) or `[X, I; I, Y] >= margin`.
fn coupling(n: usize, vars: &CovVars, t: Option<&MatVar>) -> Result<Lmi> {
    let mut c = Lmi::new(2 * n);
    let mut xe = vars.x.expr();
    let mut ye = vars.y.expr();
    if let Some(t) = t {
        xe = xe.add(&AffineMat::scaled_identity(t, n, -1.0));
        ye = ye.add(&AffineMat::scaled_identity(t, n, -1.0));
    }
    c.add(0, 0, &xe)?;
    c.add(n, 0, &AffineMat::constant(&DMatrix::identity(n, n)))?;
    c.add(n, n, &ye)?;
    Ok(c)
}

fn check_options(opts: &SynthesisOptions) -> Result<()> {
    if !(opts.backoff.is_finite() && opts.backoff >= 0.0) {
        return Err(Error::invalid(
            "backoff",
            format!("must be >= 0, got {}", opts.backoff),
        ));
    }
    if let Some(r) = opts.disk_radius {
        if !(r.is_finite() && r > 0.0) {
            return Err(Error::invalid(
                "disk_radius",
                format!("must be > 0, got {r}"),
            ));
        }
    }
    if !(opts.kappa.is_finite() && opts.kappa > 0.0) {
        return Err(Error::invalid(
            "kappa",
            format!("must be > 0, got {}", opts.kappa),
        ));
    }
    Ok(())
}

/// Refuse an "almost solved" status where a solution is required to be exact enough for
/// what follows? No: almost-solved solutions are kept and reported; the certificate decides.
fn solve_reported(
    sdp: &Sdp,
    name: &str,
    opts: &SynthesisOptions,
    log: &mut dyn FnMut(&str),
) -> Result<SdpSolution> {
    log(&format!("{name}: {} variables, solving...", sdp.n_vars()));
    let s = sdp.solve(name, &opts.sdp)?;
    log(&format!(
        "{name}: {} after {} iterations, {:.2} s (primal res {:.1e}, dual res {:.1e})",
        s.status, s.iterations, s.solve_time_s, s.primal_residual, s.dual_residual
    ));
    Ok(s)
}

/// Polytopic LPV H-infinity synthesis (module docs for the LMIs). `log` receives progress
/// lines.
pub fn synthesize(
    p: &GeneralizedPlant,
    opts: &SynthesisOptions,
    log: &mut dyn FnMut(&str),
) -> Result<Synthesis> {
    check_options(opts)?;
    let n = p.nx();
    let mut solves = Vec::new();
    // (1) gamma minimization.
    let mut sdp = Sdp::new();
    let vars = cov_vars(p, &mut sdp);
    let g = sdp.scalar();
    sdp.minimize_scalar(&g, 1.0);
    cov_problem(p, Err(&g), opts, &mut sdp, &vars)?;
    sdp.constrain(
        "coupling [X I; I Y]",
        coupling(n, &vars, None)?,
        Sense::Psd,
        opts.margin,
    );
    let s1 = solve_reported(&sdp, "gamma minimization", opts, log)?;
    solves.push(SolveReport::from("gamma minimization", &s1));
    let gamma_opt = s1.scalar(&g);
    if !(gamma_opt.is_finite() && gamma_opt > 0.0) {
        return Err(Error::numerical(
            "synthesize",
            format!("gamma minimization returned gamma = {gamma_opt}"),
        ));
    }
    // (2) back-off re-solve.
    let gamma_backoff = (1.0 + opts.backoff) * gamma_opt;
    let mut sdp = Sdp::new();
    let vars = cov_vars(p, &mut sdp);
    let t = sdp.scalar();
    sdp.minimize_scalar(&t, -1.0);
    cov_problem(p, Ok(gamma_backoff), opts, &mut sdp, &vars)?;
    sdp.constrain(
        "coupling [X I; I Y] >= t I",
        coupling(n, &vars, Some(&t))?,
        Sense::Psd,
        0.0,
    );
    let kappa_i = DMatrix::identity(n, n) * opts.kappa;
    for (name, v) in [("X <= kappa I", &vars.x), ("Y <= kappa I", &vars.y)] {
        let mut l = Lmi::new(n);
        l.add(0, 0, &v.expr().add_const(&-&kappa_i))?;
        sdp.constrain(name, l, Sense::Nsd, 0.0);
    }
    let s2 = solve_reported(&sdp, "back-off", opts, log)?;
    solves.push(SolveReport::from("back-off", &s2));
    let t_backoff = s2.scalar(&t);
    let x = crate::sdp::sym(&s2.value(&vars.x));
    let y = crate::sdp::sym(&s2.value(&vars.y));
    // (3) reconstruction.
    let (m, nmat, cond_m, cond_n) = factor_coupling(&x, &y)?;
    let mt_inv = m
        .transpose()
        .try_inverse()
        .ok_or_else(|| Error::numerical("reconstruction", "M is singular"))?;
    let n_inv = nmat
        .clone()
        .try_inverse()
        .ok_or_else(|| Error::numerical("reconstruction", "N is singular"))?;
    let mut ks = Vec::new();
    for (i, v) in p.vertices.iter().enumerate() {
        let ah = s2.value(&vars.ah[i]);
        let bh = s2.value(&vars.bh[i]);
        let ch = s2.value(&vars.ch[i]);
        let dk = s2.value(&vars.dh[i]);
        let ck = (&ch - &dk * &p.c2 * &y) * &mt_inv;
        let bk = &n_inv * (&bh - &x * &p.b2 * &dk);
        let ak = &n_inv
            * (&ah - &x * (&v.a - &p.b2 * &dk * &p.c2) * &y - &bh * &p.c2 * &y - &x * &p.b2 * &ch)
            * &mt_inv;
        ks.push(StateSpace::new(ak, bk, ck, dk)?);
    }
    Ok(Synthesis {
        gamma_opt,
        gamma_backoff,
        t_backoff,
        x,
        y,
        cond_m,
        cond_n,
        controller: LpvController {
            bounds: p.bounds.clone(),
            vertices: ks,
        },
        solves,
    })
}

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
    if !(smin > 1e-14 * smax.max(1.0)) {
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

/// Options of [`certify`].
#[derive(Debug, Clone, PartialEq)]
pub struct CertifyOptions {
    /// Strictness margin of the SDP constraints.
    pub margin: f64,
    /// Largest total relative enlargement of gamma in the a-posteriori check.
    pub max_enlargement: f64,
    pub sdp: SdpSettings,
}

impl Default for CertifyOptions {
    fn default() -> Self {
        CertifyOptions {
            margin: 1e-9,
            max_enlargement: 1e-3,
            sdp: SdpSettings::default(),
        }
    }
}

/// A checked bounded-real certificate: one `P` for every vertex closed loop.
#[derive(Debug, Clone)]
pub struct Certificate {
    /// The certified gamma (checked in f64 by eigenvalues).
    pub gamma: f64,
    /// gamma returned by the SDP, before the a-posteriori enlargement.
    pub gamma_sdp: f64,
    pub p: DMatrix<f64>,
    /// Smallest eigenvalue of P.
    pub min_eig_p: f64,
    /// Largest eigenvalue of the bounded-real matrix, per vertex, at `gamma`.
    pub max_eig_lmi: Vec<f64>,
    pub solve: SolveReport,
}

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

/// Minimum gamma of the bounded-real LMI with one `P` for all `systems`, checked a posteriori
/// (see the module docs). An SDP failure is an [`Error::Solver`]; a `P` that does not pass
/// the eigenvalue check within `max_enlargement` is an [`Error::Numerical`].
pub fn certify(systems: &[StateSpace], opts: &CertifyOptions) -> Result<Certificate> {
    let first = systems
        .first()
        .ok_or_else(|| Error::invalid("certify", "no closed-loop systems"))?;
    let (n, m, q) = (first.nx(), first.nu(), first.ny());
    for (i, s) in systems.iter().enumerate() {
        if (s.nx(), s.nu(), s.ny()) != (n, m, q) {
            return Err(Error::dimension(
                format!("closed loop {i}"),
                format!("{n} states, {m} inputs, {q} outputs"),
                format!("{} states, {} inputs, {} outputs", s.nx(), s.nu(), s.ny()),
            ));
        }
    }
    let mut sdp = Sdp::new();
    let pv = sdp.symmetric(n);
    let g = sdp.scalar();
    sdp.minimize_scalar(&g, 1.0);
    let pe = pv.expr();
    for (i, s) in systems.iter().enumerate() {
        let mut f = Lmi::new(n + m + q);
        f.add(0, 0, &pe.rmul(&s.a).he())?;
        f.add(n, 0, &pe.rmul(&s.b).transpose())?;
        f.add(n, n, &AffineMat::scaled_identity(&g, m, -1.0))?;
        f.add(n + m, 0, &AffineMat::constant(&s.c))?;
        f.add(n + m, n, &AffineMat::constant(&s.d))?;
        f.add(n + m, n + m, &AffineMat::scaled_identity(&g, q, -1.0))?;
        sdp.constrain(
            &format!("closed-loop bounded-real vertex {i}"),
            f,
            Sense::Nsd,
            opts.margin,
        );
    }
    let mut pl = Lmi::new(n);
    pl.add(0, 0, &pe)?;
    sdp.constrain("P > 0", pl, Sense::Psd, opts.margin);
    let sol = sdp.solve("certificate", &opts.sdp)?;
    let report = SolveReport::from("certificate", &sol);
    let p = crate::sdp::sym(&sol.value(&pv));
    let gamma_sdp = sol.scalar(&g);
    let min_eig_p = crate::sdp::eig_range(&p).0;
    if !(min_eig_p > 0.0) {
        return Err(Error::numerical(
            "certify",
            format!(
                "returned P is not positive definite (min eigenvalue {min_eig_p:e}; solver {})",
                sol.status
            ),
        ));
    }
    let mut gamma = gamma_sdp;
    let mut step = 1e-9;
    loop {
        let eigs: Vec<f64> = systems
            .iter()
            .map(|s| crate::sdp::eig_range(&bounded_real_matrix(s, &p, gamma)).1)
            .collect();
        if eigs.iter().all(|e| *e < 0.0) {
            return Ok(Certificate {
                gamma,
                gamma_sdp,
                p,
                min_eig_p,
                max_eig_lmi: eigs,
                solve: report,
            });
        }
        step *= 2.0;
        if step > opts.max_enlargement {
            return Err(Error::numerical(
                "certify",
                format!(
                    "the bounded-real matrix at the returned P is not negative definite even with \
                     gamma enlarged by {:.1e} relative (max eigenvalues {eigs:?}; solver {})",
                    opts.max_enlargement, sol.status
                ),
            ));
        }
        gamma = gamma_sdp * (1.0 + step);
    }
}

/// Largest singular value of a complex matrix.
fn sigma_max(m: &DMatrix<Complex<f64>>) -> f64 {
    if m.is_empty() {
        return 0.0;
    }
    m.singular_values().iter().copied().fold(0.0, f64::max)
}

/// H-infinity norm of a stable system by the Bruinsma-Steinbuch iteration on the
/// Hamiltonian
///
/// ```text
/// H(g) = [ A + B R^-1 D' C         B R^-1 B'
///          -C' (I + D R^-1 D') C   -(A + B R^-1 D' C)' ],   R = g^2 I - D'D,
/// ```
///
/// whose imaginary-axis eigenvalues `j w` are the frequencies where `sigma_max(G(jw)) = g`.
/// Returns `(norm, peak frequency)`; the norm is a lower bound attained at the returned
/// frequency and exceeds the true value by at most the relative tolerance `rtol`.
pub fn hinf_norm(sys: &StateSpace, rtol: f64) -> Result<(f64, f64)> {
    let n = sys.nx();
    if !sys.is_stable(0.0) {
        return Err(Error::numerical("hinf_norm", "system is not stable"));
    }
    let dval = sigma_max(&sys.d.map(|v| Complex::new(v, 0.0)));
    let mut lb = dval;
    let mut wpk = f64::INFINITY;
    if n == 0 {
        return Ok((lb, 0.0));
    }
    // initial lower bound: the poles' frequencies and a coarse log grid
    let mut cands: Vec<f64> = vec![0.0];
    for pz in sys.poles() {
        cands.push(pz.norm());
        cands.push(pz.im.abs());
    }
    for k in 0..=60 {
        cands.push(10f64.powf(-4.0 + 9.0 * k as f64 / 60.0));
    }
    for &w in &cands {
        if let Ok(g) = sys.freq_response(w) {
            let s = sigma_max(&g);
            if s > lb {
                lb = s;
                wpk = w;
            }
        }
    }
    let m = sys.nu();
    let eye_m = DMatrix::<f64>::identity(m, m);
    let eye_p = DMatrix::<f64>::identity(sys.ny(), sys.ny());
    for _ in 0..100 {
        let g = lb * (1.0 + 2.0 * rtol);
        let r = &eye_m * (g * g) - sys.d.transpose() * &sys.d;
        let ri = r
            .try_inverse()
            .ok_or_else(|| Error::numerical("hinf_norm", "R singular"))?;
        let a1 = &sys.a + &sys.b * &ri * sys.d.transpose() * &sys.c;
        let mut h = DMatrix::zeros(2 * n, 2 * n);
        h.view_mut((0, 0), (n, n)).copy_from(&a1);
        h.view_mut((0, n), (n, n))
            .copy_from(&(&sys.b * &ri * sys.b.transpose()));
        h.view_mut((n, 0), (n, n)).copy_from(
            &(-sys.c.transpose() * (&eye_p + &sys.d * &ri * sys.d.transpose()) * &sys.c),
        );
        h.view_mut((n, n), (n, n)).copy_from(&(-a1.transpose()));
        let hn = h.norm();
        let mut ws: Vec<f64> = h
            .complex_eigenvalues()
            .iter()
            .filter(|e| e.re.abs() <= 1e-9 * hn.max(1.0) && e.im > 0.0)
            .map(|e| e.im)
            .collect();
        if ws.is_empty() {
            return Ok((lb, if wpk.is_finite() { wpk } else { 0.0 }));
        }
        ws.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
        let mut mids = Vec::new();
        if ws.len() == 1 {
            mids.push(ws[0]);
        }
        for k in 0..ws.len().saturating_sub(1) {
            mids.push((ws[k] * ws[k + 1]).sqrt());
        }
        let old = lb;
        for w in mids {
            let s = sigma_max(&sys.freq_response(w)?);
            if s > lb {
                lb = s;
                wpk = w;
            }
        }
        if lb <= old {
            return Ok((lb, wpk));
        }
    }
    Ok((lb, wpk))
}

/// One point of the frozen-parameter verification grid.
#[derive(Debug, Clone, PartialEq)]
pub struct FrozenPoint {
    pub theta: Vec<f64>,
    /// Closed-loop H-infinity norm (w to z) at the frozen parameter.
    pub hinf: f64,
    pub peak_frequency_rad_s: f64,
    /// Largest real part of the closed-loop poles.
    pub spectral_abscissa: f64,
}

/// Frozen-parameter check on a grid: `plant_at(theta)` gives the plant (synthesis model), and
/// the closed loop with `K(theta)` is evaluated for its H-infinity norm and poles.
pub fn frozen_grid<F>(
    controller: &LpvController,
    thetas: &[Vec<f64>],
    mut plant_at: F,
) -> Result<Vec<FrozenPoint>>
where
    F: FnMut(&[f64]) -> Result<PlantMatrices>,
{
    thetas
        .iter()
        .map(|th| {
            let p = plant_at(th)?;
            let cl = closed_loop(&p, &controller.at(th)?)?;
            let sa = cl.spectral_abscissa();
            let (h, w) = if sa < 0.0 {
                hinf_norm(&cl, 1e-6)?
            } else {
                (f64::INFINITY, f64::NAN)
            };
            Ok(FrozenPoint {
                theta: th.clone(),
                hinf: h,
                peak_frequency_rad_s: w,
                spectral_abscissa: sa,
            })
        })
        .collect()
}

/// Everything a certified synthesis run produced.
#[derive(Debug, Clone)]
pub struct CertifiedDesign {
    pub synthesis: Synthesis,
    pub certificate: Certificate,
    pub closed_loops: Vec<StateSpace>,
    pub elapsed_s: f64,
}

/// Synthesize, then certify the reconstructed vertex closed loops.
pub fn synthesize_and_certify(
    p: &GeneralizedPlant,
    opts: &SynthesisOptions,
    log: &mut dyn FnMut(&str),
) -> Result<CertifiedDesign> {
    let t0 = Instant::now();
    let syn = synthesize(p, opts, log)?;
    let cls = (0..p.vertices.len())
        .map(|i| closed_loop(&p.vertex_matrices(i), &syn.controller.vertices[i]))
        .collect::<Result<Vec<_>>>()?;
    for (i, c) in cls.iter().enumerate() {
        let sa = c.spectral_abscissa();
        if sa >= 0.0 {
            return Err(Error::numerical(
                "synthesis",
                format!("reconstructed closed loop at vertex {i} is not stable (max Re = {sa:e})"),
            ));
        }
    }
    log("certificate: solving the closed-loop bounded-real LMI...");
    let cert = certify(
        &cls,
        &CertifyOptions {
            sdp: opts.sdp,
            ..CertifyOptions::default()
        },
    )?;
    log(&format!(
        "certificate: gamma_certified = {:.6} ({} after {} iterations, {:.2} s)",
        cert.gamma, cert.solve.status, cert.solve.iterations, cert.solve.solve_time_s
    ));
    Ok(CertifiedDesign {
        synthesis: syn,
        certificate: cert,
        closed_loops: cls,
        elapsed_s: t0.elapsed().as_secs_f64(),
    })
}

/// Symmetric eigenvalues helper for tests and reports.
pub fn eigenvalues_sym(m: &DMatrix<f64>) -> DVector<f64> {
    crate::sdp::sym(m).symmetric_eigenvalues()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn single_thread() {
        // SAFETY: tests set the same value; OpenBLAS reads it once at first use.
        unsafe { std::env::set_var("OPENBLAS_NUM_THREADS", "1") };
    }

    fn first_order(a: f64, b: f64, c: f64) -> StateSpace {
        StateSpace::new(
            DMatrix::from_element(1, 1, a),
            DMatrix::from_element(1, 1, b),
            DMatrix::from_element(1, 1, c),
            DMatrix::zeros(1, 1),
        )
        .unwrap()
    }

    #[test]
    fn certificate_of_first_order_system_is_its_dc_gain() {
        single_thread();
        // G = 2/(s + 3): ||G||_inf = 2/3.
        let c = certify(&[first_order(-3.0, 1.0, 2.0)], &CertifyOptions::default()).unwrap();
        assert!(
            c.gamma >= 2.0 / 3.0 - 1e-9 && c.gamma < 2.0 / 3.0 * (1.0 + 1e-5),
            "{}",
            c.gamma
        );
        assert!(c.min_eig_p > 0.0);
        assert!(c.max_eig_lmi[0] < 0.0);
    }

    #[test]
    fn hinf_norm_of_resonant_system() {
        // G = w^2 / (s^2 + 2 z w s + w^2), peak 1/(2 z sqrt(1 - z^2)) at w sqrt(1 - 2 z^2).
        let (w, z) = (3.0f64, 0.05f64);
        let sys = StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, -2.0 * z * w]),
            DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
            DMatrix::from_row_slice(1, 2, &[w * w, 0.0]),
            DMatrix::zeros(1, 1),
        )
        .unwrap();
        let (h, wp) = hinf_norm(&sys, 1e-8).unwrap();
        let exact = 1.0 / (2.0 * z * (1.0 - z * z).sqrt());
        assert!((h - exact).abs() < 1e-6 * exact, "{h} vs {exact}");
        assert!((wp - w * (1.0 - 2.0 * z * z).sqrt()).abs() < 1e-3);
    }

    #[test]
    fn refuses_parameter_dependent_b2_and_nonzero_d22() {
        let base = PlantMatrices {
            a: DMatrix::from_element(1, 1, -1.0),
            b1: DMatrix::from_element(1, 1, 1.0),
            b2: DMatrix::from_element(1, 1, 1.0),
            c1: DMatrix::from_element(1, 1, 1.0),
            c2: DMatrix::from_element(1, 1, 1.0),
            d11: DMatrix::zeros(1, 1),
            d12: DMatrix::from_element(1, 1, 1.0),
            d21: DMatrix::from_element(1, 1, 1.0),
            d22: DMatrix::zeros(1, 1),
        };
        let mut other = base.clone();
        other.b2[(0, 0)] = 2.0;
        let e = GeneralizedPlant::new(vec![[0.0, 1.0]], vec![base.clone(), other]).unwrap_err();
        assert!(
            e.to_string().contains("B2") && e.to_string().contains("depends"),
            "{e}"
        );
        let mut other = base.clone();
        other.d21[(0, 0)] = 3.0;
        let e = GeneralizedPlant::new(vec![[0.0, 1.0]], vec![base.clone(), other]).unwrap_err();
        assert!(e.to_string().contains("D21"), "{e}");
        let mut other = base.clone();
        other.d22[(0, 0)] = 0.1;
        let e = GeneralizedPlant::new(vec![[0.0, 1.0]], vec![base.clone(), other]).unwrap_err();
        assert!(e.to_string().contains("D22"), "{e}");
        let e = GeneralizedPlant::new(vec![], vec![base.clone()]).unwrap_err();
        assert!(e.to_string().contains("empty"), "{e}");
        let e = GeneralizedPlant::new(vec![[1.0, 1.0]], vec![base.clone(), base]).unwrap_err();
        assert!(e.to_string().contains("parameter box"), "{e}");
    }

    #[test]
    fn box_weights_are_multilinear() {
        let b = [[0.0, 10.0], [1.0, 3.0]];
        let w = box_weights(&b, &[2.5, 2.0]);
        assert_eq!(box_corner(&b, 3), vec![10.0, 3.0]);
        let expect = [0.75 * 0.5, 0.25 * 0.5, 0.75 * 0.5, 0.25 * 0.5];
        for (a, e) in w.iter().zip(expect) {
            assert!((a - e).abs() < 1e-15);
        }
    }
}
