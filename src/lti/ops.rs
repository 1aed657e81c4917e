//! Interconnections of state-space systems. Every operation is one static interconnection
//! ([`static_interconnect`]) of a block-diagonal system, so the algebra (and the
//! well-posedness check) lives in one place. State order: the operands' states
//! concatenated in argument order, unless documented otherwise.

use nalgebra::DMatrix;

use super::linalg::rcond_svd;
use super::ss::{shape, StateSpace};
use crate::error::{check_finite, Error, Result};

/// Below this reciprocal condition number `I - D F` is treated as singular (ill-posed loop).
const ILL_POSED_RCOND: f64 = 1e-12;

/// Close static wiring around `sys` (inputs v, outputs y): `v = E r + F y`, output `H y`.
/// With `M = I - D F` (must be invertible: well-posedness),
/// `A_cl = A + B F M^-1 C`, `B_cl = B (E + F M^-1 D E)`, `C_cl = H M^-1 C`, `D_cl = H M^-1 D E`.
pub fn static_interconnect(
    sys: &StateSpace,
    e: &DMatrix<f64>,
    f: &DMatrix<f64>,
    h: &DMatrix<f64>,
) -> Result<StateSpace> {
    sys.validate()?;
    let (m, p) = (sys.nu(), sys.ny());
    if e.nrows() != m {
        return Err(Error::dimension("E", format!("{m} rows"), shape(e)));
    }
    if f.shape() != (m, p) {
        return Err(Error::dimension("F", format!("{m}x{p}"), shape(f)));
    }
    if h.ncols() != p {
        return Err(Error::dimension("H", format!("{p} columns"), shape(h)));
    }
    for (name, x) in [("E", e), ("F", f), ("H", h)] {
        check_finite(name, x)?;
    }
    let mmat = DMatrix::identity(p, p) - &sys.d * f;
    if p > 0 {
        let rc = rcond_svd(&mmat, "static_interconnect")?;
        if rc < ILL_POSED_RCOND {
            return Err(Error::numerical(
                "interconnection",
                format!("ill-posed loop: I - D F is singular (rcond {rc:.2e}); e.g. I + D_g D_k singular in feedback"),
            ));
        }
    }
    let lu = mmat.lu();
    let solve = |x: &DMatrix<f64>| -> Result<DMatrix<f64>> {
        if p == 0 {
            return Ok(DMatrix::zeros(0, x.ncols()));
        }
        lu.solve(x)
            .ok_or_else(|| Error::numerical("interconnection", "ill-posed loop: I - D F singular"))
    };
    let yx = solve(&sys.c)?; // y = yx x + yr r
    let yr = solve(&(&sys.d * e))?;
    let a = &sys.a + &sys.b * f * &yx;
    let b = &sys.b * (e + f * &yr);
    let c = h * &yx;
    let d = h * &yr;
    StateSpace::new(a, b, c, d)
}

/// Block-diagonal `diag(G1, G2)`: inputs `[u1; u2]`, outputs `[y1; y2]`.
pub fn append(g1: &StateSpace, g2: &StateSpace) -> StateSpace {
    StateSpace {
        a: block_diag(&g1.a, &g2.a),
        b: block_diag(&g1.b, &g2.b),
        c: block_diag(&g1.c, &g2.c),
        d: block_diag(&g1.d, &g2.d),
    }
}

fn block_diag(x: &DMatrix<f64>, y: &DMatrix<f64>) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(x.nrows() + y.nrows(), x.ncols() + y.ncols());
    m.view_mut((0, 0), x.shape()).copy_from(x);
    m.view_mut(x.shape(), y.shape()).copy_from(y);
    m
}

/// Identity block placed at (r0, c0) of an `rows x cols` zero matrix.
fn eye_at(rows: usize, cols: usize, r0: usize, c0: usize, k: usize, sign: f64) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(rows, cols);
    for i in 0..k {
        m[(r0 + i, c0 + i)] = sign;
    }
    m
}

/// Series connection `y = G2 (G1 u)`: transfer `G2(s) G1(s)`. Needs `ny(G1) = nu(G2)`.
pub fn series(g1: &StateSpace, g2: &StateSpace) -> Result<StateSpace> {
    g1.validate()?;
    g2.validate()?;
    if g1.ny() != g2.nu() {
        return Err(Error::dimension("series: inputs of G2", g1.ny(), g2.nu()));
    }
    let (m1, p1, m2, p2) = (g1.nu(), g1.ny(), g2.nu(), g2.ny());
    let s = append(g1, g2);
    let e = eye_at(m1 + m2, m1, 0, 0, m1, 1.0);
    let f = eye_at(m1 + m2, p1 + p2, m1, 0, p1, 1.0);
    let h = eye_at(p2, p1 + p2, 0, p1, p2, 1.0);
    static_interconnect(&s, &e, &f, &h)
}

/// Parallel connection `y = G1 u + G2 u`: transfer `G1(s) + G2(s)` (same sizes).
pub fn parallel(g1: &StateSpace, g2: &StateSpace) -> Result<StateSpace> {
    g1.validate()?;
    g2.validate()?;
    if g1.nu() != g2.nu() || g1.ny() != g2.ny() {
        return Err(Error::dimension(
            "parallel: G2",
            format!("{}x{}", g1.ny(), g1.nu()),
            format!("{}x{}", g2.ny(), g2.nu()),
        ));
    }
    let (m, p) = (g1.nu(), g1.ny());
    let s = append(g1, g2);
    let e = eye_at(2 * m, m, 0, 0, m, 1.0) + eye_at(2 * m, m, m, 0, m, 1.0);
    let h = eye_at(p, 2 * p, 0, 0, p, 1.0) + eye_at(p, 2 * p, 0, p, p, 1.0);
    static_interconnect(&s, &e, &DMatrix::zeros(2 * m, 2 * p), &h)
}

/// Horizontal concatenation `[G1 G2]`: inputs `[u1; u2]`, `y = G1 u1 + G2 u2` (same ny).
pub fn hstack(g1: &StateSpace, g2: &StateSpace) -> Result<StateSpace> {
    g1.validate()?;
    g2.validate()?;
    if g1.ny() != g2.ny() {
        return Err(Error::dimension("hstack: outputs of G2", g1.ny(), g2.ny()));
    }
    let (m, p) = (g1.nu() + g2.nu(), g1.ny());
    let s = append(g1, g2);
    let h = eye_at(p, 2 * p, 0, 0, p, 1.0) + eye_at(p, 2 * p, 0, p, p, 1.0);
    static_interconnect(&s, &DMatrix::identity(m, m), &DMatrix::zeros(m, 2 * p), &h)
}

/// Vertical concatenation `[G1; G2]`: shared input u, stacked outputs `[G1 u; G2 u]` (same nu).
pub fn vstack(g1: &StateSpace, g2: &StateSpace) -> Result<StateSpace> {
    g1.validate()?;
    g2.validate()?;
    if g1.nu() != g2.nu() {
        return Err(Error::dimension("vstack: inputs of G2", g1.nu(), g2.nu()));
    }
    let (m, p) = (g1.nu(), g1.ny() + g2.ny());
    let s = append(g1, g2);
    let e = eye_at(2 * m, m, 0, 0, m, 1.0) + eye_at(2 * m, m, m, 0, m, 1.0);
    static_interconnect(&s, &e, &DMatrix::zeros(2 * m, p), &DMatrix::identity(p, p))
}

/// Negative feedback `u = r - K y`, `y = G u`: transfer `(I + G K)^-1 G` from r to y.
/// Needs `nu(K) = ny(G)`, `ny(K) = nu(G)`; refuses an ill-posed loop (`I + D_G D_K` singular).
pub fn feedback(g: &StateSpace, k: &StateSpace) -> Result<StateSpace> {
    g.validate()?;
    k.validate()?;
    if k.nu() != g.ny() || k.ny() != g.nu() {
        return Err(Error::dimension(
            "feedback: K",
            format!("{}x{}", g.nu(), g.ny()),
            format!("{}x{}", k.ny(), k.nu()),
        ));
    }
    let (mg, pg, mk, pk) = (g.nu(), g.ny(), k.nu(), k.ny());
    let s = append(g, k);
    let e = eye_at(mg + mk, mg, 0, 0, mg, 1.0);
    let f = eye_at(mg + mk, pg + pk, 0, pg, pk, -1.0) + eye_at(mg + mk, pg + pk, mg, 0, pg, 1.0);
    let h = eye_at(pg, pg + pk, 0, 0, pg, 1.0);
    static_interconnect(&s, &e, &f, &h)
}

/// Redheffer star product. P's last `ny` outputs feed K's first `ny` inputs and K's first
/// `nu` outputs feed P's last `nu` inputs. With `P = [P11 P12; P21 P22]`,
/// `K = [K11 K12; K21 K22]` partitioned accordingly, the result maps `[w_P; w_K]` to
/// `[z_P; z_K]` by
/// `[P11 + P12 K11 (I - P22 K11)^-1 P21,  P12 (I - K11 P22)^-1 K12;
///   K21 (I - P22 K11)^-1 P21,            K22 + K21 P22 (I - K11 P22)^-1 K12]`.
/// States `[x_P; x_K]`.
pub fn star(p: &StateSpace, k: &StateSpace, nu: usize, ny: usize) -> Result<StateSpace> {
    p.validate()?;
    k.validate()?;
    if nu > p.nu() || ny > p.ny() || ny > k.nu() || nu > k.ny() {
        return Err(Error::invalid(
            "star",
            format!(
                "partition nu={nu}, ny={ny} does not fit P ({}x{}) and K ({}x{})",
                p.ny(),
                p.nu(),
                k.ny(),
                k.nu()
            ),
        ));
    }
    let (mp, pp, mk, pk) = (p.nu(), p.ny(), k.nu(), k.ny());
    let (m1, p1) = (mp - nu, pp - ny); // exposed P channels
    let (mk2, pk2) = (mk - ny, pk - nu); // exposed K channels
    let s = append(p, k);
    let (mt, pt) = (mp + mk, pp + pk);
    // Exposed inputs r = [w_P (m1); w_K (mk2)] -> v rows [0..m1) and [mp+ny..mt).
    let e = eye_at(mt, m1 + mk2, 0, 0, m1, 1.0) + eye_at(mt, m1 + mk2, mp + ny, m1, mk2, 1.0);
    // P's last nu inputs <- K's first nu outputs; K's first ny inputs <- P's last ny outputs.
    let f = eye_at(mt, pt, m1, pp, nu, 1.0) + eye_at(mt, pt, mp, p1, ny, 1.0);
    // Exposed outputs [z_P (p1); z_K (pk2)].
    let h = eye_at(p1 + pk2, pt, 0, 0, p1, 1.0) + eye_at(p1 + pk2, pt, p1, pp + nu, pk2, 1.0);
    static_interconnect(&s, &e, &f, &h)
}

/// Lower LFT `F_l(P, K) = P11 + P12 K (I - P22 K)^-1 P21`; K's sizes fix the partition
/// (P's last `nu(K)` outputs are y, P's last `ny(K)` inputs are u). States `[x_P; x_K]`.
///
/// The crate's one closed-loop builder (synthesis certificate, frozen grids, the study's
/// frozen loops, the simulation core's affine form). With `D22 = 0` (every generalized plant
/// of the polytopic synthesis) the loop needs no inverse and the closed loop is, exactly,
///
/// ```text
/// A_cl = [A + B2 D_K C2, B2 C_K; B_K C2, A_K]    B_cl = [B1 + B2 D_K D21; B_K D21]
/// C_cl = [C1 + D12 D_K C2, D12 C_K]              D_cl = D11 + D12 D_K D21
/// ```
///
/// (this product order is kept: the certified numbers depend on it); otherwise the star
/// product with the well-posedness check of [`static_interconnect`].
pub fn lft_lower(p: &StateSpace, k: &StateSpace) -> Result<StateSpace> {
    p.validate()?;
    k.validate()?;
    if k.ny() > p.nu() || k.nu() > p.ny() {
        return Err(Error::dimension(
            "lft_lower: K",
            format!("at most {}x{}", p.nu(), p.ny()),
            format!("{}x{}", k.ny(), k.nu()),
        ));
    }
    let (nu, ny) = (k.ny(), k.nu());
    let (nw, nz) = (p.nu() - nu, p.ny() - ny);
    if p.d.view((nz, nw), (ny, nu)).iter().any(|v| *v != 0.0) {
        return star(p, k, nu, ny);
    }
    let n = p.nx();
    let b1 = p.b.columns(0, nw).into_owned();
    let b2 = p.b.columns(nw, nu).into_owned();
    let c1 = p.c.rows(0, nz).into_owned();
    let c2 = p.c.rows(nz, ny).into_owned();
    let d11 = p.d.view((0, 0), (nz, nw)).into_owned();
    let d12 = p.d.view((0, nw), (nz, nu)).into_owned();
    let d21 = p.d.view((nz, 0), (ny, nw)).into_owned();
    let nk = k.nx();
    let mut a = DMatrix::zeros(n + nk, n + nk);
    a.view_mut((0, 0), (n, n))
        .copy_from(&(&p.a + &b2 * &k.d * &c2));
    a.view_mut((0, n), (n, nk)).copy_from(&(&b2 * &k.c));
    a.view_mut((n, 0), (nk, n)).copy_from(&(&k.b * &c2));
    a.view_mut((n, n), (nk, nk)).copy_from(&k.a);
    let mut b = DMatrix::zeros(n + nk, nw);
    b.view_mut((0, 0), (n, nw))
        .copy_from(&(&b1 + &b2 * &k.d * &d21));
    b.view_mut((n, 0), (nk, nw)).copy_from(&(&k.b * &d21));
    let mut c = DMatrix::zeros(nz, n + nk);
    c.view_mut((0, 0), (nz, n))
        .copy_from(&(&c1 + &d12 * &k.d * &c2));
    c.view_mut((0, n), (nz, nk)).copy_from(&(&d12 * &k.c));
    let d = &d11 + &d12 * &k.d * &d21;
    StateSpace::new(a, b, c, d)
}

/// Upper LFT `F_u(P, Delta) = P22 + P21 Delta (I - P11 Delta)^-1 P12`; Delta's sizes fix the
/// partition (P's first `nu(Delta)` outputs feed Delta, Delta drives P's first `ny(Delta)`
/// inputs). States `[x_P; x_Delta]`.
pub fn lft_upper(p: &StateSpace, delta: &StateSpace) -> Result<StateSpace> {
    p.validate()?;
    delta.validate()?;
    if delta.ny() > p.nu() || delta.nu() > p.ny() {
        return Err(Error::dimension(
            "lft_upper: Delta",
            format!("at most {}x{}", p.nu(), p.ny()),
            format!("{}x{}", delta.ny(), delta.nu()),
        ));
    }
    let s = star(delta, p, delta.nu(), delta.ny())?; // states [x_Delta; x_P]
    let (nd, np) = (delta.nx(), p.nx());
    // Reorder states to [x_P; x_Delta]: x_old = Pm z with z = [x_P; x_Delta].
    let mut pm = DMatrix::zeros(nd + np, nd + np);
    for i in 0..np {
        pm[(nd + i, i)] = 1.0;
    }
    for i in 0..nd {
        pm[(i, np + i)] = 1.0;
    }
    Ok(StateSpace {
        a: pm.transpose() * &s.a * &pm,
        b: pm.transpose() * &s.b,
        c: &s.c * &pm,
        d: s.d,
    })
}

/// Sub-system with the given output and input indices (in that order; repeats allowed).
pub fn select(sys: &StateSpace, outputs: &[usize], inputs: &[usize]) -> Result<StateSpace> {
    sys.validate()?;
    if let Some(&i) = outputs.iter().find(|&&i| i >= sys.ny()) {
        return Err(Error::invalid(
            "outputs",
            format!("index {i} >= ny = {}", sys.ny()),
        ));
    }
    if let Some(&i) = inputs.iter().find(|&&i| i >= sys.nu()) {
        return Err(Error::invalid(
            "inputs",
            format!("index {i} >= nu = {}", sys.nu()),
        ));
    }
    let n = sys.nx();
    let b = DMatrix::from_fn(n, inputs.len(), |r, j| sys.b[(r, inputs[j])]);
    let c = DMatrix::from_fn(outputs.len(), n, |i, r| sys.c[(outputs[i], r)]);
    let d = DMatrix::from_fn(outputs.len(), inputs.len(), |i, j| {
        sys.d[(outputs[i], inputs[j])]
    });
    StateSpace::new(sys.a.clone(), b, c, d)
}

/// Similarity transform with `x = T z`: `(T^-1 A T, T^-1 B, C T, D)`. Refuses a singular
/// (rcond < 1e-14) or mis-sized T.
pub fn transform(sys: &StateSpace, t: &DMatrix<f64>) -> Result<StateSpace> {
    sys.validate()?;
    let n = sys.nx();
    if t.shape() != (n, n) {
        return Err(Error::dimension("T", format!("{n}x{n}"), shape(t)));
    }
    check_finite("T", t)?;
    if n == 0 {
        return Ok(sys.clone());
    }
    if rcond_svd(t, "transform")? < 1e-14 {
        return Err(Error::numerical("transform", "T is singular"));
    }
    let lu = t.clone().lu();
    let solve = |x: &DMatrix<f64>| {
        lu.solve(x)
            .ok_or_else(|| Error::numerical("transform", "T is singular"))
    };
    StateSpace::new(
        solve(&(&sys.a * t))?,
        solve(&sys.b)?,
        &sys.c * t,
        sys.d.clone(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::linalg::rel_diff_c;
    use crate::lti::ss::CMatrix;
    use nalgebra::Complex;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    const TOL: f64 = 1e-10;

    fn rsys(n: usize, m: usize, p: usize, rng: &mut ChaCha8Rng) -> StateSpace {
        let mut r =
            |rr: usize, cc: usize| DMatrix::from_fn(rr, cc, |_, _| rng.random_range(-1.0..1.0));
        let a = r(n, n) - DMatrix::identity(n, n) * 2.0;
        StateSpace::new(a, r(n, m), r(p, n), r(p, m) * 0.3).unwrap()
    }

    fn points(rng: &mut ChaCha8Rng) -> Vec<Complex<f64>> {
        (0..8)
            .map(|_| Complex::new(rng.random_range(-0.5..0.5), rng.random_range(-10.0..10.0)))
            .collect()
    }

    fn eye(n: usize) -> CMatrix {
        CMatrix::identity(n, n)
    }

    fn inv(m: &CMatrix) -> CMatrix {
        m.clone().try_inverse().unwrap()
    }

    fn check(sys: &StateSpace, s: Complex<f64>, expect: &CMatrix) {
        let got = sys.eval(s).unwrap();
        let r = rel_diff_c(&got, expect);
        eprintln!("ops rel err {r:.2e}");
        assert!(r < TOL, "rel err {r:.2e} at {s}");
    }

    #[test]
    fn series_parallel_stack_append() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let g1 = rsys(3, 2, 3, &mut rng);
        let g2 = rsys(4, 3, 2, &mut rng);
        let g3 = rsys(2, 2, 3, &mut rng);
        let g4 = rsys(2, 3, 3, &mut rng);
        let se = series(&g1, &g2).unwrap();
        let pa = parallel(&g1, &g3).unwrap();
        let hs = hstack(&g1, &g4).unwrap();
        let vs = vstack(&g1, &g3).unwrap();
        let ap = append(&g1, &g2);
        for s in points(&mut rng) {
            let (h1, h2, h3, h4) = (
                g1.eval(s).unwrap(),
                g2.eval(s).unwrap(),
                g3.eval(s).unwrap(),
                g4.eval(s).unwrap(),
            );
            check(&se, s, &(&h2 * &h1));
            check(&pa, s, &(&h1 + &h3));
            let mut e = CMatrix::zeros(3, 5);
            e.view_mut((0, 0), (3, 2)).copy_from(&h1);
            e.view_mut((0, 2), (3, 3)).copy_from(&h4);
            check(&hs, s, &e);
            let mut e = CMatrix::zeros(6, 2);
            e.view_mut((0, 0), (3, 2)).copy_from(&h1);
            e.view_mut((3, 0), (3, 2)).copy_from(&h3);
            check(&vs, s, &e);
            let mut e = CMatrix::zeros(5, 5);
            e.view_mut((0, 0), (3, 2)).copy_from(&h1);
            e.view_mut((3, 2), (2, 3)).copy_from(&h2);
            check(&ap, s, &e);
        }
        assert!(series(&g2, &g2).is_err());
        assert!(parallel(&g1, &g2).is_err());
    }

    #[test]
    fn feedback_matches_formula_and_refuses_ill_posed() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let g = rsys(3, 2, 3, &mut rng);
        let k = rsys(2, 3, 2, &mut rng);
        let cl = feedback(&g, &k).unwrap();
        for s in points(&mut rng) {
            let (hg, hk) = (g.eval(s).unwrap(), k.eval(s).unwrap());
            check(&cl, s, &(inv(&(eye(3) + &hg * &hk)) * &hg));
        }
        // Static g = 1, k = -1: I + D_g D_k = 0.
        let one = StateSpace::gain(DMatrix::from_element(1, 1, 1.0)).unwrap();
        let m1 = StateSpace::gain(DMatrix::from_element(1, 1, -1.0)).unwrap();
        let err = feedback(&one, &m1).unwrap_err();
        assert!(err.to_string().contains("ill-posed"), "{err}");
    }

    #[test]
    fn lfts_and_star() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        // P: inputs [w(2); u(1)], outputs [z(2); y(2)]; K: 1x2.
        let p = rsys(4, 3, 4, &mut rng);
        let k = rsys(2, 2, 1, &mut rng);
        let fl = lft_lower(&p, &k).unwrap();
        // Delta: 2 outputs -> P's first 2 inputs; from P's first 1 output... Delta is 2x1.
        let dl = rsys(1, 1, 2, &mut rng);
        let fu = lft_upper(&p, &dl).unwrap();
        // Star with extra K channels: K2 inputs [y(2); wk(1)], outputs [u(1); zk(2)].
        let k2 = rsys(3, 3, 3, &mut rng);
        let st = star(&p, &k2, 1, 2).unwrap();
        for s in points(&mut rng) {
            let hp = p.eval(s).unwrap();
            let hk = k.eval(s).unwrap();
            let blk = |m: &CMatrix, r0, c0, r, c| m.view((r0, c0), (r, c)).into_owned();
            let (p11, p12, p21, p22) = (
                blk(&hp, 0, 0, 2, 2),
                blk(&hp, 0, 2, 2, 1),
                blk(&hp, 2, 0, 2, 2),
                blk(&hp, 2, 2, 2, 1),
            );
            check(
                &fl,
                s,
                &(&p11 + &p12 * &hk * inv(&(eye(2) - &p22 * &hk)) * &p21),
            );
            // Upper: P11 is 1x2 (first output, first 2 inputs).
            let hd = dl.eval(s).unwrap();
            let (q11, q12, q21, q22) = (
                blk(&hp, 0, 0, 1, 2),
                blk(&hp, 0, 2, 1, 1),
                blk(&hp, 1, 0, 3, 2),
                blk(&hp, 1, 2, 3, 1),
            );
            check(
                &fu,
                s,
                &(&q22 + &q21 * &hd * inv(&(eye(1) - &q11 * &hd)) * &q12),
            );
            let h2 = k2.eval(s).unwrap();
            let (k11, k12, k21, k22) = (
                blk(&h2, 0, 0, 1, 2),
                blk(&h2, 0, 2, 1, 1),
                blk(&h2, 1, 0, 2, 2),
                blk(&h2, 1, 2, 2, 1),
            );
            let a = inv(&(eye(2) - &p22 * &k11));
            let b = inv(&(eye(1) - &k11 * &p22));
            let mut e = CMatrix::zeros(4, 3);
            e.view_mut((0, 0), (2, 2))
                .copy_from(&(&p11 + &p12 * &k11 * &a * &p21));
            e.view_mut((0, 2), (2, 1)).copy_from(&(&p12 * &b * &k12));
            e.view_mut((2, 0), (2, 2)).copy_from(&(&k21 * &a * &p21));
            e.view_mut((2, 2), (2, 1))
                .copy_from(&(&k22 + &k21 * &p22 * &b * &k12));
            check(&st, s, &e);
        }
        // State order [x_P; x_Delta]: with D_Delta = 0 the top-left block of A is A_P.
        let mut dl0 = dl.clone();
        dl0.d.fill(0.0);
        let fu0 = lft_upper(&p, &dl0).unwrap();
        assert_eq!(fu0.a.view((0, 0), (4, 4)).into_owned(), p.a);
        assert!(lft_lower(&p, &rsys(1, 5, 1, &mut rng)).is_err());
    }

    #[test]
    fn lft_lower_without_d22_equals_the_star_product() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        // P: inputs [w(3); u(1)], outputs [z(2); y(2)], D22 = 0; K: 1x2.
        let mut p = rsys(4, 4, 4, &mut rng);
        p.d.view_mut((2, 3), (2, 1)).fill(0.0);
        let k = rsys(3, 2, 1, &mut rng);
        let fl = lft_lower(&p, &k).unwrap();
        let st = star(&p, &k, 1, 2).unwrap();
        for s in points(&mut rng) {
            check(&fl, s, &st.eval(s).unwrap());
        }
    }

    #[test]
    fn select_and_transform() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let g = rsys(4, 3, 3, &mut rng);
        let sub = select(&g, &[2, 0], &[1]).unwrap();
        let t = DMatrix::from_fn(4, 4, |_, _| rng.random_range(-1.0..1.0))
            + DMatrix::identity(4, 4) * 2.0;
        let gt = transform(&g, &t).unwrap();
        for s in points(&mut rng) {
            let h = g.eval(s).unwrap();
            let e = CMatrix::from_fn(2, 1, |i, _| h[([2, 0][i], 1)]);
            check(&sub, s, &e);
            check(&gt, s, &h);
        }
        assert!(select(&g, &[3], &[0]).is_err());
        assert!(transform(&g, &DMatrix::zeros(4, 4)).is_err());
    }

    #[test]
    fn hand_built_invalid_systems_are_refused_not_panicked() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let good = rsys(2, 1, 1, &mut rng);
        let mut bad = good.clone();
        bad.b = DMatrix::zeros(3, 1); // wrong rows
        let mut nan = good.clone();
        nan.a[(0, 1)] = f64::NAN;
        for x in [&bad, &nan] {
            assert!(x.validate().is_err());
            assert!(series(x, &good).is_err() && series(&good, x).is_err());
            assert!(parallel(x, &good).is_err() && feedback(x, &good).is_err());
            assert!(lft_lower(x, &good).is_err() && lft_upper(x, &good).is_err());
            assert!(hstack(x, &good).is_err() && vstack(x, &good).is_err());
            assert!(
                select(x, &[0], &[0]).is_err() && transform(x, &DMatrix::identity(2, 2)).is_err()
            );
            assert!(x.eval(Complex::new(0.0, 1.0)).is_err());
            assert!(crate::lti::hinf::hinf_norm(x, 1e-6).is_err());
            assert!(crate::lti::hinf::sigma_max_at(x, f64::INFINITY).is_err());
            assert!(crate::lti::lyap::controllability_gramian(x).is_err());
            assert!(crate::lti::balance::balanced_realization(x).is_err());
            assert!(crate::lti::expm::zoh(x, 0.1).is_err());
            assert!(crate::lti::modes::modes(x).is_err());
            assert!(crate::lti::balance::state_scaling(x)
                .1
                .iter()
                .all(|&t| t == 1.0));
        }
        assert!(nan.spectral_abscissa().is_nan() && !nan.is_stable(0.0));
    }
}
