//! The synthesis LMIs (module docs of [`crate::synthesis`]): the change-of-variables
//! bounded-real and disk LMIs per vertex, the projection (Gahinet-Apkarian) LMIs, the
//! coupling `[X I; I Y]` and the back-off constraints.

use nalgebra::DMatrix;

use super::SynthesisOptions;
use crate::error::Result;
use crate::interconnect::GeneralizedPlant;
use crate::lti::linalg::null_space;
use crate::sdp::{AffineMat, Lmi, MatVar, Sdp, Sense};

/// Per-vertex controller variables `(A^, B^, C^, D^)`.
#[derive(Debug, Clone, Copy)]
pub(super) struct VertexVars {
    pub(super) ah: MatVar,
    pub(super) bh: MatVar,
    pub(super) ch: MatVar,
    pub(super) dh: MatVar,
}

pub(super) fn vertex_vars(p: &GeneralizedPlant, sdp: &mut Sdp) -> VertexVars {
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
pub(super) fn cov_problem(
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
pub(super) fn coupling(n: usize, x: &MatVar, y: &MatVar, t: Option<&MatVar>) -> Result<Lmi> {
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
pub(super) fn projection_problem(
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

pub(super) fn backoff_constraints(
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

/// Which form of the synthesis LMIs an SDP uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LmiForm {
    /// The change of variables: `X, Y` and the per-vertex `(A^, B^, C^, D^)`, with the disk
    /// when configured.
    ChangeOfVariables,
    /// The projection form: `X, Y` only (cannot carry the disk).
    Projection,
}

impl LmiForm {
    /// The name used in problem names and logs.
    pub fn name(self) -> &'static str {
        match self {
            LmiForm::ChangeOfVariables => "change of variables",
            LmiForm::Projection => "projection",
        }
    }
}

/// The decision variables of one synthesis SDP: `X, Y`, and the vertex variables in the
/// change-of-variables form (declared in this order).
pub(super) struct FormVars {
    pub(super) x: MatVar,
    pub(super) y: MatVar,
    pub(super) vertices: Vec<VertexVars>,
}

/// Declare the variables of `form` in `sdp`.
pub(super) fn form_vars(p: &GeneralizedPlant, form: LmiForm, sdp: &mut Sdp) -> FormVars {
    let n = p.nx();
    let x = sdp.symmetric(n);
    let y = sdp.symmetric(n);
    let vertices = match form {
        LmiForm::ChangeOfVariables => (0..p.vertices.len()).map(|_| vertex_vars(p, sdp)).collect(),
        LmiForm::Projection => Vec::new(),
    };
    FormVars { x, y, vertices }
}

/// Add the synthesis LMIs of `form` at every vertex; `gamma` as in [`cov_problem`].
pub(super) fn form_lmis(
    p: &GeneralizedPlant,
    form: LmiForm,
    v: &FormVars,
    gamma: std::result::Result<f64, &MatVar>,
    opts: &SynthesisOptions,
    sdp: &mut Sdp,
) -> Result<()> {
    match form {
        LmiForm::ChangeOfVariables => {
            let all: Vec<usize> = (0..p.vertices.len()).collect();
            cov_problem(
                p,
                &all,
                &v.vertices,
                &v.x.expr(),
                &v.y.expr(),
                gamma,
                opts,
                sdp,
            )
        }
        LmiForm::Projection => projection_problem(p, &v.x, &v.y, gamma, opts.margin, sdp),
    }
}
