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

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};
pub use crate::interconnect::{
    box_corner, box_weights, max_abs, GeneralizedPlant, PlantMatrices, PlantVertex,
};
use crate::lti::StateSpace;
use crate::sdp::{AffineMat, Lmi, MatVar, Sdp, SdpSettings, SdpSolution, SdpStatus, Sense};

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
    /// The frozen controller `K(theta)`; theta outside the box is refused.
    pub fn at(&self, theta: &[f64]) -> Result<StateSpace> {
        let w = box_weights(&self.bounds, theta)?;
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
    /// How the SDPs are organized (default [`SynthesisMethod::Decoupled`]).
    pub method: SynthesisMethod,
    /// With `Decoupled` and a disk: minimize gamma in the joint change-of-variables problem
    /// with the disk (exact gamma_opt with the pole region) instead of the projection form
    /// (which cannot carry the disk and gives the gamma_opt without it).
    pub joint_gamma: bool,
    pub sdp: SdpSettings,
}

impl Default for SynthesisOptions {
    fn default() -> Self {
        SynthesisOptions {
            backoff: 0.05,
            disk_radius: Some(1e4),
            kappa: 1e4,
            margin: 1e-8,
            method: SynthesisMethod::Decoupled,
            joint_gamma: false,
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
    /// Set when the first attempt failed and the reported solve is the re-solve without
    /// equilibration ([`crate::sdp::Sdp::solve`]): that attempt's status and iterations.
    pub first_attempt: Option<(SdpStatus, u32)>,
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
            first_attempt: s.first_attempt,
        }
    }
}

/// The log line of a solve that needed the re-solve without equilibration, if it did.
fn retry_note(name: &str, s: &SdpSolution) -> Option<String> {
    s.first_attempt.map(|(st, it)| {
        format!(
            "{name}: first attempt {st} after {it} iterations with Clarabel's equilibration; \
             re-solved without equilibration"
        )
    })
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

/// Per-vertex controller variables `(A^, B^, C^, D^)`.
#[derive(Debug, Clone, Copy)]
struct VertexVars {
    ah: MatVar,
    bh: MatVar,
    ch: MatVar,
    dh: MatVar,
}

fn vertex_vars(p: &GeneralizedPlant, sdp: &mut Sdp) -> VertexVars {
    let n = p.nx();
    VertexVars {
        ah: sdp.full(n, n),
        bh: sdp.full(n, p.ny()),
        ch: sdp.full(p.nu(), n),
        dh: sdp.full(p.nu(), p.ny()),
    }
}

/// Add the change-of-variables bounded-real LMI (and the disk LMI when configured) of the
/// vertices `verts` (with their variables `kv`) to `sdp`. `xe`, `ye` are X and Y (variables
/// or constants); `gamma`: `Err(var)` a decision variable, `Ok(value)` fixed.
#[allow(clippy::too_many_arguments)]
fn cov_problem(
    p: &GeneralizedPlant,
    verts: &[usize],
    kv: &[VertexVars],
    xe: &AffineMat,
    ye: &AffineMat,
    gamma: std::result::Result<f64, &MatVar>,
    opts: &SynthesisOptions,
    sdp: &mut Sdp,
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
    for (&i, vv) in verts.iter().zip(kv) {
        let v = &p.vertices[i];
        let ah = vv.ah.expr();
        let bh = vv.bh.expr();
        let ch = vv.ch.expr();
        let dh = vv.dh.expr();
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

/// `[X - t I, I; I, Y - t I] >= margin` (t variable) or `[X, I; I, Y] >= margin`.
fn coupling(n: usize, x: &MatVar, y: &MatVar, t: Option<&MatVar>) -> Result<Lmi> {
    let mut c = Lmi::new(2 * n);
    let mut xe = x.expr();
    let mut ye = y.expr();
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
    if let Some(note) = retry_note(name, &s) {
        log(&note);
    }
    log(&format!(
        "{name}: {} after {} iterations, {:.2} s (primal res {:.1e}, dual res {:.1e})",
        s.status, s.iterations, s.solve_time_s, s.primal_residual, s.dual_residual
    ));
    Ok(s)
}

/// Orthonormal basis of the null space of `m` (columns), from the eigenvectors of `m' m`.
pub fn null_space(m: &DMatrix<f64>) -> DMatrix<f64> {
    let k = m.ncols();
    let g = crate::sdp::sym(&(m.transpose() * m));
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

fn place(big: &mut AffineMat, r0: usize, c0: usize, m: &AffineMat) {
    *big = big.add(&m.embed(big.rows, big.cols, r0, c0));
}

/// Projection (Gahinet-Apkarian) LMIs with `R = Y`, `S = X`, per vertex:
///
/// ```text
/// N_R' [A R + R A', R C1', B1; C1 R, -g I, D11; B1', D11', -g I] N_R < 0,
///      N_R = diag(null([B2' D12']), I_nw)
/// N_S' [A' S + S A, S B1, C1'; B1' S, -g I, D11'; C1, D11, -g I] N_S < 0,
///      N_S = diag(null([C2 D21]), I_nz)
/// ```
fn projection_problem(
    p: &GeneralizedPlant,
    x: &MatVar,
    y: &MatVar,
    gamma: std::result::Result<f64, &MatVar>,
    margin: f64,
    sdp: &mut Sdp,
) -> Result<()> {
    let n = p.nx();
    let (nw, nz, nu, ny) = (p.nw(), p.nz(), p.nu(), p.ny());
    let eye = |k: usize| DMatrix::<f64>::identity(k, k);
    let gamma_i = |k: usize| -> AffineMat {
        match gamma {
            Ok(g) => AffineMat::constant(&(eye(k) * -g)),
            Err(v) => AffineMat::scaled_identity(v, k, -1.0),
        }
    };
    // null([B2' D12']) : (n + nz) x kr
    let mut bd = DMatrix::zeros(nu, n + nz);
    bd.view_mut((0, 0), (nu, n)).copy_from(&p.b2.transpose());
    bd.view_mut((0, n), (nu, nz)).copy_from(&p.d12.transpose());
    let wr = null_space(&bd);
    let mut cd = DMatrix::zeros(ny, n + nw);
    cd.view_mut((0, 0), (ny, n)).copy_from(&p.c2);
    cd.view_mut((0, n), (ny, nw)).copy_from(&p.d21);
    let ws = null_space(&cd);
    let (kr, ks) = (wr.ncols(), ws.ncols());
    let mut nr = DMatrix::zeros(n + nz + nw, kr + nw);
    nr.view_mut((0, 0), (n + nz, kr)).copy_from(&wr);
    nr.view_mut((n + nz, kr), (nw, nw)).copy_from(&eye(nw));
    let mut ns = DMatrix::zeros(n + nw + nz, ks + nz);
    ns.view_mut((0, 0), (n + nw, ks)).copy_from(&ws);
    ns.view_mut((n + nw, ks), (nz, nz)).copy_from(&eye(nz));
    let re = y.expr();
    let se = x.expr();
    for (i, v) in p.vertices.iter().enumerate() {
        let dim = n + nz + nw;
        let mut big = AffineMat::zeros(dim, dim);
        place(&mut big, 0, 0, &re.lmul(&v.a).he());
        let rc1 = re.rmul(&v.c1.transpose());
        place(&mut big, 0, n, &rc1);
        place(&mut big, n, 0, &rc1.transpose());
        place(&mut big, 0, n + nz, &AffineMat::constant(&v.b1));
        place(&mut big, n + nz, 0, &AffineMat::constant(&v.b1.transpose()));
        place(&mut big, n, n, &gamma_i(nz));
        place(&mut big, n, n + nz, &AffineMat::constant(&v.d11));
        place(
            &mut big,
            n + nz,
            n,
            &AffineMat::constant(&v.d11.transpose()),
        );
        place(&mut big, n + nz, n + nz, &gamma_i(nw));
        let mut f = Lmi::new(kr + nw);
        f.add(0, 0, &big.sandwich(&nr.transpose(), &nr))?;
        sdp.constrain(&format!("projection R vertex {i}"), f, Sense::Nsd, margin);

        let dim = n + nw + nz;
        let mut big = AffineMat::zeros(dim, dim);
        place(&mut big, 0, 0, &se.rmul(&v.a).he());
        let sb1 = se.rmul(&v.b1);
        place(&mut big, 0, n, &sb1);
        place(&mut big, n, 0, &sb1.transpose());
        place(&mut big, 0, n + nw, &AffineMat::constant(&v.c1.transpose()));
        place(&mut big, n + nw, 0, &AffineMat::constant(&v.c1));
        place(&mut big, n, n, &gamma_i(nw));
        place(
            &mut big,
            n,
            n + nw,
            &AffineMat::constant(&v.d11.transpose()),
        );
        place(&mut big, n + nw, n, &AffineMat::constant(&v.d11));
        place(&mut big, n + nw, n + nw, &gamma_i(nz));
        let mut f = Lmi::new(ks + nz);
        f.add(0, 0, &big.sandwich(&ns.transpose(), &ns))?;
        sdp.constrain(&format!("projection S vertex {i}"), f, Sense::Nsd, margin);
    }
    Ok(())
}

/// How the synthesis SDPs are organized.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SynthesisMethod {
    /// gamma minimization and back-off in the change of variables, all vertices jointly.
    Joint,
    /// gamma minimization and back-off in the (small) projection form for (X, Y), then the
    /// per-vertex controller variables with (X, Y) fixed (the vertex problems decouple),
    /// minimizing gamma_i with the disk; the joint back-off problem is the fallback where a
    /// vertex problem fails or exceeds the back-off gamma.
    Decoupled,
}

fn backoff_constraints(
    sdp: &mut Sdp,
    n: usize,
    x: &MatVar,
    y: &MatVar,
    t: &MatVar,
    kappa: f64,
) -> Result<()> {
    sdp.constrain(
        "coupling [X I; I Y] >= t I",
        coupling(n, x, y, Some(t))?,
        Sense::Psd,
        0.0,
    );
    let kappa_i = DMatrix::identity(n, n) * kappa;
    for (name, v) in [("X <= kappa I", x), ("Y <= kappa I", y)] {
        let mut l = Lmi::new(n);
        l.add(0, 0, &v.expr().add_const(&-&kappa_i))?;
        sdp.constrain(name, l, Sense::Nsd, 0.0);
    }
    Ok(())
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
    let nv = p.vertices.len();
    let all: Vec<usize> = (0..nv).collect();
    let mut solves = Vec::new();
    let joint_gamma_min =
        opts.method == SynthesisMethod::Joint || opts.disk_radius.is_some() && opts.joint_gamma;
    // (1) gamma minimization.
    let gamma_opt = if joint_gamma_min {
        let mut sdp = Sdp::new();
        let x = sdp.symmetric(n);
        let y = sdp.symmetric(n);
        let kv: Vec<VertexVars> = all.iter().map(|_| vertex_vars(p, &mut sdp)).collect();
        let g = sdp.scalar();
        sdp.minimize_scalar(&g, 1.0);
        cov_problem(p, &all, &kv, &x.expr(), &y.expr(), Err(&g), opts, &mut sdp)?;
        sdp.constrain(
            "coupling [X I; I Y]",
            coupling(n, &x, &y, None)?,
            Sense::Psd,
            opts.margin,
        );
        let s1 = solve_reported(&sdp, "gamma minimization (change of variables)", opts, log)?;
        solves.push(SolveReport::from(
            "gamma minimization (change of variables)",
            &s1,
        ));
        s1.scalar(&g)
    } else {
        let mut sdp = Sdp::new();
        let x = sdp.symmetric(n);
        let y = sdp.symmetric(n);
        let g = sdp.scalar();
        sdp.minimize_scalar(&g, 1.0);
        projection_problem(p, &x, &y, Err(&g), opts.margin, &mut sdp)?;
        sdp.constrain(
            "coupling [X I; I Y]",
            coupling(n, &x, &y, None)?,
            Sense::Psd,
            opts.margin,
        );
        let s1 = solve_reported(&sdp, "gamma minimization (projection)", opts, log)?;
        solves.push(SolveReport::from("gamma minimization (projection)", &s1));
        s1.scalar(&g)
    };
    if !(gamma_opt.is_finite() && gamma_opt > 0.0) {
        return Err(Error::numerical(
            "synthesize",
            format!("gamma minimization returned gamma = {gamma_opt}"),
        ));
    }
    let gamma_backoff = (1.0 + opts.backoff) * gamma_opt;
    type Backoff = (f64, DMatrix<f64>, DMatrix<f64>, Vec<[DMatrix<f64>; 4]>);
    let mut result: Option<Backoff> = None;
    if opts.method == SynthesisMethod::Decoupled {
        // (2a) back-off in the projection form: X, Y only.
        let mut sdp = Sdp::new();
        let x = sdp.symmetric(n);
        let y = sdp.symmetric(n);
        let t = sdp.scalar();
        sdp.minimize_scalar(&t, -1.0);
        projection_problem(p, &x, &y, Ok(gamma_backoff), opts.margin, &mut sdp)?;
        backoff_constraints(&mut sdp, n, &x, &y, &t, opts.kappa)?;
        let s2 = solve_reported(&sdp, "back-off (projection)", opts, log)?;
        solves.push(SolveReport::from("back-off (projection)", &s2));
        let xv = crate::sdp::sym(&s2.value(&x));
        let yv = crate::sdp::sym(&s2.value(&y));
        // (2b) per-vertex controller variables with X, Y fixed: independent problems,
        // solved on parallel threads (each solve is single-threaded and deterministic).
        let mut problems = Vec::new();
        for i in 0..nv {
            let mut sdp = Sdp::new();
            let kv = [vertex_vars(p, &mut sdp)];
            let g = sdp.scalar();
            sdp.minimize_scalar(&g, 1.0);
            cov_problem(
                p,
                &[i],
                &kv,
                &AffineMat::constant(&xv),
                &AffineMat::constant(&yv),
                Err(&g),
                opts,
                &mut sdp,
            )?;
            problems.push((sdp, kv[0], g));
        }
        log(&format!(
            "{nv} vertex problems (controller variables, X and Y fixed): {} variables each, solving...",
            problems.first().map_or(0, |pr| pr.0.n_vars())
        ));
        let settings = opts.sdp;
        let solved: Vec<Result<SdpSolution>> = std::thread::scope(|sc| {
            let handles: Vec<_> = problems
                .iter()
                .enumerate()
                .map(|(i, (sdp, _, _))| {
                    sc.spawn(move || {
                        sdp.solve(&format!("vertex {i} controller variables"), &settings)
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join().unwrap_or_else(|_| {
                        Err(Error::numerical(
                            "synthesize",
                            "vertex solve thread panicked",
                        ))
                    })
                })
                .collect()
        });
        let mut ctrl = Vec::new();
        let mut ok = true;
        for (i, (res, (_, k, g))) in solved.into_iter().zip(&problems).enumerate() {
            let name = format!("vertex {i} controller variables (X, Y fixed)");
            match res {
                Ok(s) => {
                    if let Some(note) = retry_note(&name, &s) {
                        log(&note);
                    }
                    log(&format!(
                        "{name}: {} after {} iterations, {:.2} s, gamma_{i} = {:.6}",
                        s.status,
                        s.iterations,
                        s.solve_time_s,
                        s.scalar(g)
                    ));
                    solves.push(SolveReport::from(&name, &s));
                    // The back-off maximizes t, which makes the projection LMIs nearly active at
                    // gamma_backoff, so gamma_i lands at gamma_backoff up to solver accuracy.
                    if s.scalar(g) <= gamma_backoff * (1.0 + 1e-4) {
                        ctrl.push([
                            s.value(&k.ah),
                            s.value(&k.bh),
                            s.value(&k.ch),
                            s.value(&k.dh),
                        ]);
                    } else {
                        log(&format!(
                            "{name}: gamma_{i} above the back-off gamma {gamma_backoff}; falling back to the joint problem"
                        ));
                        ok = false;
                    }
                }
                Err(e) => {
                    log(&format!("{name}: {e}; falling back to the joint problem"));
                    ok = false;
                }
            }
        }
        if ok {
            result = Some((s2.scalar(&t), xv, yv, ctrl));
        }
    }
    let (t_backoff, x, y, ctrl) = match result {
        Some(r) => r,
        None => {
            // (2) joint back-off re-solve in the change of variables.
            let mut sdp = Sdp::new();
            let x = sdp.symmetric(n);
            let y = sdp.symmetric(n);
            let kv: Vec<VertexVars> = all.iter().map(|_| vertex_vars(p, &mut sdp)).collect();
            let t = sdp.scalar();
            sdp.minimize_scalar(&t, -1.0);
            cov_problem(
                p,
                &all,
                &kv,
                &x.expr(),
                &y.expr(),
                Ok(gamma_backoff),
                opts,
                &mut sdp,
            )?;
            backoff_constraints(&mut sdp, n, &x, &y, &t, opts.kappa)?;
            let s2 = solve_reported(&sdp, "back-off (change of variables)", opts, log)?;
            solves.push(SolveReport::from("back-off (change of variables)", &s2));
            let ctrl = kv
                .iter()
                .map(|k| {
                    [
                        s2.value(&k.ah),
                        s2.value(&k.bh),
                        s2.value(&k.ch),
                        s2.value(&k.dh),
                    ]
                })
                .collect();
            (
                s2.scalar(&t),
                crate::sdp::sym(&s2.value(&x)),
                crate::sdp::sym(&s2.value(&y)),
                ctrl,
            )
        }
    };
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
    for (v, [ah, bh, ch, dk]) in p.vertices.iter().zip(&ctrl) {
        let ck = (ch - dk * &p.c2 * &y) * &mt_inv;
        let bk = &n_inv * (bh - &x * &p.b2 * dk);
        let ak = &n_inv
            * (ah - &x * (&v.a - &p.b2 * dk * &p.c2) * &y - bh * &p.c2 * &y - &x * &p.b2 * ch)
            * &mt_inv;
        ks.push(StateSpace::new(ak, bk, ck, dk.clone())?);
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
    if min_eig_p.is_nan() || min_eig_p <= 0.0 {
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
                let r = crate::lti::hinf::hinf_norm(&cl, 1e-6)?;
                (r.value, r.peak_frequency_rad_s)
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
        let w = box_weights(&b, &[2.5, 2.0]).unwrap();
        assert_eq!(box_corner(&b, 3), vec![10.0, 3.0]);
        assert!(box_weights(&b, &[10.5, 2.0]).is_err());
        assert!(box_weights(&b, &[f64::NAN, 2.0]).is_err());
        assert!(box_weights(&b, &[1.0]).is_err());
        let expect = [0.75 * 0.5, 0.25 * 0.5, 0.75 * 0.5, 0.25 * 0.5];
        for (a, e) in w.iter().zip(expect) {
            assert!((a - e).abs() < 1e-15);
        }
    }
}
