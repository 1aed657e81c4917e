//! The fast mixed-mu upper bound: the D-G bound of [`super::mu`] without an SDP, for
//! screening whole frequency sweeps (docs/analysis.md §7).
//!
//! It minimizes the same quantity as the LMI route, `lambda_max(A(D, G), D)` with
//! `A(D, G) = M* D M + j (G M - M* G)` (Young, Newlin & Doyle, "Computing bounds for the mixed
//! mu problem", Int. J. Robust Nonlinear Control 5, 1995: the D-G bound as a generalized
//! eigenvalue), in the order of their algorithm: a balanced `D` first, then `G` and a
//! refinement of both from the generalized eigenvalue problem, with no SDP:
//!
//! 1. start from the better of the Osborne-balanced `D` with `G = 0` (the complex-only
//!    bound, [`super::mu`]) and, in sweeps, the previous frequency's `(D, G)` and its `D` with
//!    `G = 0`;
//! 2. in coordinates rescaled by the current point (`S = D^(1/2)` block by block,
//!    `M^ = S M S^-1 / beta`, so the current `D~ = I` and `lambda ~ 1`), minimize the smoothed
//!    largest generalized eigenvalue `f_t = t ln sum_i exp(lambda_i / t)` of the pencil
//!    `(A^(D~, G~), D~)` over the structured `D~` (one diagonal entry fixed: the bound is
//!    invariant under `D, G -> c D, c G`) and `G~` by BFGS with a backtracking line search.
//!    The gradient is exact: with `D~ = L L*`, `L^-1 A^ L^-* = U Lambda U*` and
//!    `v_i = L^-* u_i`, `d lambda_i = v_i* (dA^ - lambda_i dD~) v_i`. The smoothing
//!    `t = tau lambda_max` is lowered over three stages (`tau` = 1e-2, 1e-3, 1e-4; each stage
//!    recenters the coordinates), because `lambda_max` is not differentiable where
//!    eigenvalues coalesce, which is where its minimum usually is. Each stage stays in a
//!    trust region (`TRUST`: the blocks of `D~` well conditioned, `G~` near its start), so
//!    rounding in a near-singular `D~` cannot fake a descent (docs/analysis.md §7);
//! 3. verify the final `(D, G)` exactly like the LMI route (`D > 0`,
//!    `A(D, G) - beta^2 D < 0` against the rounding allowances of docs/synthesis.md §7.1).
//!
//! Every returned `beta` is therefore a verified upper bound of mu in its own right (a feasible
//! point of the same D-G problem, so it is never below the D-G optimum); it is called a
//! screening value only because nothing proves it is close to that optimum. The sweep of
//! [`super::sweep::mu_sweep_screened`] runs the LMI route at the peaks.

use nalgebra::DVector;

use super::cplx::{c, sigma_max, C64};
use super::mu::{
    a_of, block_sqrt, osborne_start, params, upper_from_best, verified_beta, MuUpper, Param,
};
use super::structure::BlockStructure;
use crate::error::{Error, Result};
use crate::lti::CMatrix;

/// Options of the fast upper bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FastMuOptions {
    /// BFGS iterations per smoothing stage.
    pub max_iter: usize,
    /// A stage ends when an iteration lowers `f_t` by less than this relative amount.
    pub rel_tol: f64,
    /// At most this many stages (each recenters the coordinates).
    pub max_stages: usize,
    /// Once the smoothing is at its floor, stop when a stage lowers `lambda_max` by less than
    /// this relative amount.
    pub stage_tol: f64,
    /// Stop when the verified `beta` is within this relative distance of a checked lower
    /// bound (as in [`super::MuUpperOptions::gap_tol`]).
    pub gap_tol: f64,
    /// Evaluations of `lambda` in the golden-section search of each balanced-form G start
    /// (module docs; 0: no such start). Fewer in the screening pass of a sweep, where they
    /// took 40 % of the time.
    pub skew_evals: usize,
}

impl Default for FastMuOptions {
    fn default() -> Self {
        FastMuOptions {
            max_iter: 100,
            rel_tol: 1e-9,
            max_stages: 20,
            stage_tol: 1e-5,
            gap_tol: 1e-4,
            skew_evals: 20,
        }
    }
}

/// The smoothing `tau` (relative to `lambda_max`) of the first stage, its reduction per
/// stage, and its floor (module docs, step 2).
const TAU_FIRST: f64 = 1e-2;
const TAU_FACTOR: f64 = 0.3;
const TAU_FLOOR: f64 = 1e-4;

/// The trust region of one stage ([`Hat::trust`]): without it the descent followed a
/// direction where `D~` becomes singular far enough for rounding to fake a lower
/// `lambda_max` (random system 3 of tests/mu_fast.rs: `|x| = 2e5`, the point then rejected
/// in the original coordinates, every stage repeating it).
const TRUST: f64 = 1e2;

/// The problem in rescaled coordinates around one point.
struct Hat<'a> {
    s: &'a BlockStructure,
    prm: &'a [Param],
    /// Indices into `prm` of the free parameters (one diagonal D parameter dropped).
    free: Vec<usize>,
    mh: CMatrix,
    g0: CMatrix,
    /// Trust region of one stage: every block of `D~` has its eigenvalues in
    /// `[1 / trust, trust]` and every block of `G~ - G~_0` its eigenvalues in
    /// `[-trust, trust]` (module docs, step 2).
    trust: f64,
}

impl Hat<'_> {
    fn point(&self, x: &DVector<f64>) -> (CMatrix, CMatrix) {
        let n = self.s.padded_size();
        let mut d = CMatrix::identity(n, n);
        let mut g = self.g0.clone();
        for (k, &v) in self.free.iter().enumerate() {
            let p = &self.prm[v];
            let o = self.s.padded_offset(p.block);
            let m = p.local.nrows();
            let mut target = if p.is_g {
                g.view_mut((o, o), (m, m))
            } else {
                d.view_mut((o, o), (m, m))
            };
            target += &p.local * c(x[k], 0.0);
        }
        (d, g)
    }

    /// Whether `(D~, G~)` lies in the stage's trust region (block by block; the blocks are
    /// small, so their eigenvalues are cheap).
    fn in_trust(&self, d: &CMatrix, g: &CMatrix) -> bool {
        let r = self.trust;
        self.s.blocks().iter().enumerate().all(|(j, b)| {
            let o = self.s.padded_offset(j);
            let m = b.padded();
            let dj = d.view((o, o), (m, m)).into_owned();
            let ed = dj.symmetric_eigen().eigenvalues;
            let d_ok = ed.iter().all(|&e| e >= 1.0 / r && e <= r);
            d_ok && (!b.is_real() || {
                let gj = (g.view((o, o), (m, m)) - self.g0.view((o, o), (m, m))).into_owned();
                gj.symmetric_eigen()
                    .eigenvalues
                    .iter()
                    .all(|e| e.abs() <= r)
            })
        })
    }

    /// `(f_t, grad f_t, lambda_max)` at `x`; `None` where `D~` is not positive definite or
    /// `(D~, G~)` is outside the trust region.
    fn eval(&self, x: &DVector<f64>, tau: f64) -> Option<(f64, DVector<f64>, f64)> {
        let (d, g) = self.point(x);
        if !self.in_trust(&d, &g) {
            return None;
        }
        let a = a_of(&self.mh, &d, &g);
        let a = (&a + a.adjoint()) * c(0.5, 0.0);
        let ch = nalgebra::Cholesky::new(d)?;
        let l = ch.l();
        let xl = l.solve_lower_triangular(&a)?;
        let cm = l.solve_lower_triangular(&xl.adjoint())?;
        let cm = (&cm + cm.adjoint()) * c(0.5, 0.0);
        let eig = cm.symmetric_eigen();
        let lam: Vec<f64> = eig.eigenvalues.iter().copied().collect();
        let lmax = lam.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if !lmax.is_finite() {
            return None;
        }
        let t = tau * lmax.abs().max(1e-12);
        let ws: Vec<f64> = lam.iter().map(|&li| ((li - lmax) / t).exp()).collect();
        let sum: f64 = ws.iter().sum();
        let f = lmax + t * sum.ln();
        let mut grad = DVector::zeros(self.free.len());
        for (i, &wi) in ws.iter().enumerate() {
            let wi = wi / sum;
            if wi < 1e-12 {
                continue;
            }
            let u = eig.eigenvectors.column(i).into_owned();
            let v = l.ad_solve_lower_triangular(&u)?;
            let mv = &self.mh * &v;
            for (k, &pv) in self.free.iter().enumerate() {
                let p = &self.prm[pv];
                let o = self.s.padded_offset(p.block);
                let m = p.local.nrows();
                let vb = &v.as_slice()[o..o + m];
                let mb = &mv.as_slice()[o..o + m];
                grad[k] += wi
                    * if p.is_g {
                        -2.0 * quad(&p.local, vb, mb).im
                    } else {
                        quad(&p.local, mb, mb).re - lam[i] * quad(&p.local, vb, vb).re
                    };
            }
        }
        Some((f, grad, lmax))
    }
}

/// `a* E b` for a block-local `E`.
fn quad(e: &CMatrix, a: &[C64], b: &[C64]) -> C64 {
    let mut acc = c(0.0, 0.0);
    for (col, bk) in b.iter().enumerate() {
        for (row, ar) in a.iter().enumerate() {
            let x = e[(row, col)];
            if x.re != 0.0 || x.im != 0.0 {
                acc += ar.conj() * x * bk;
            }
        }
    }
    acc
}

/// BFGS on `f_t` from `x = 0`; returns the best `x` and its `lambda_max`, and whether the
/// stage met its tolerance.
fn bfgs(h: &Hat, tau: f64, opts: &FastMuOptions, evals: &mut usize) -> (DVector<f64>, f64, bool) {
    let p = h.free.len();
    let mut x = DVector::zeros(p);
    *evals += 1;
    let Some((mut f, mut gr, mut lmax)) = h.eval(&x, tau) else {
        return (x, f64::INFINITY, false);
    };
    let mut hinv = nalgebra::DMatrix::<f64>::identity(p, p);
    let mut first = true;
    for _ in 0..opts.max_iter {
        let mut dir = -(&hinv * &gr);
        let mut slope = gr.dot(&dir);
        if slope >= 0.0 {
            hinv = nalgebra::DMatrix::identity(p, p);
            dir = -gr.clone();
            slope = -gr.norm_squared();
        }
        if first {
            // First step: at most 0.3 in the rescaled coordinates (D~ = I there).
            let nd = dir.norm();
            if nd > 0.3 {
                dir *= 0.3 / nd;
                slope *= 0.3 / nd;
            }
        }
        if slope.abs() <= 1e-300 {
            return (x, lmax, true);
        }
        let mut alpha = 1.0;
        let mut next = None;
        for _ in 0..30 {
            let xn = &x + &dir * alpha;
            *evals += 1;
            if let Some((fnew, gnew, lnew)) = h.eval(&xn, tau) {
                if fnew <= f + 1e-4 * alpha * slope {
                    next = Some((xn, fnew, gnew, lnew));
                    break;
                }
            }
            alpha *= 0.5;
        }
        let Some((xn, fnew, gnew, lnew)) = next else {
            return (x, lmax, true);
        };
        let sv = &xn - &x;
        let yv = &gnew - &gr;
        let sy = sv.dot(&yv);
        let decrease = (f - fnew) / f.abs().max(1e-300);
        (x, f, gr, lmax) = (xn, fnew, gnew, lnew);
        if sy > 1e-300 {
            if first {
                hinv *= sy / yv.norm_squared();
            }
            let rho = 1.0 / sy;
            let hy = &hinv * &yv;
            let yhy = yv.dot(&hy);
            // H+ = H - rho (s (Hy)' + Hy s') + (rho^2 y'Hy + rho) s s'
            hinv -= (&sv * hy.transpose() + &hy * sv.transpose()) * rho;
            hinv += &sv * sv.transpose() * (rho * rho * yhy + rho);
        }
        first = false;
        if decrease < opts.rel_tol {
            return (x, lmax, true);
        }
    }
    (x, lmax, false)
}

/// The balanced-form G start (module docs, step 1): in the coordinates of the balanced `D`
/// (`S = D^(1/2)`, `M^ = S M S^-1`), take on each real block the Hermitian
/// `H_j = (M^_jj - M^_jj*) / 2j` (G that cancels the skew-Hermitian part of the block's
/// diagonal block), `H_j = U diag(h) U*`, and for a trial `beta` with `g = h / beta` the
/// scalings `D_j = U diag((1 + g^2)^(-1/2)) U*`, `G_j = beta U diag(g (1 + g^2)^(-1/2)) U*`
/// (the balanced form `(I + G^2)^(-1/4) (M^/beta - jG) (I + G^2)^(-1/4)` of Young, Newlin &
/// Doyle 1995 in the LMI form of [`super::mu`]). Returns `(D, G)` in the original coordinates.
fn skew_start(
    s: &BlockStructure,
    mp: &CMatrix,
    sq: &CMatrix,
    sqi: &CMatrix,
    beta: f64,
) -> Option<(CMatrix, CMatrix)> {
    let n = s.padded_size();
    let mh = sq * mp * sqi;
    let mut d = CMatrix::identity(n, n);
    let mut g = CMatrix::zeros(n, n);
    for (j, b) in s.blocks().iter().enumerate() {
        if !b.is_real() {
            continue;
        }
        let o = s.padded_offset(j);
        let m = b.padded();
        let blk = mh.view((o, o), (m, m)).into_owned();
        let h = (&blk - blk.adjoint()) * c(0.0, -0.5);
        let h = (&h + h.adjoint()) * c(0.5, 0.0);
        let e = h.symmetric_eigen();
        let u = &e.eigenvectors;
        let mut dd = CMatrix::zeros(m, m);
        let mut gg = CMatrix::zeros(m, m);
        for k in 0..m {
            let gk = e.eigenvalues[k] / beta;
            let r = 1.0 / (1.0 + gk * gk).sqrt();
            dd[(k, k)] = c(r, 0.0);
            gg[(k, k)] = c(beta * gk * r, 0.0);
        }
        d.view_mut((o, o), (m, m))
            .copy_from(&(u * dd * u.adjoint()));
        g.view_mut((o, o), (m, m))
            .copy_from(&(u * gg * u.adjoint()));
    }
    let dn = sq * d * sq;
    let gn = sq * g * sq;
    let dn = (&dn + dn.adjoint()) * c(0.5, 0.0);
    let gn = (&gn + gn.adjoint()) * c(0.5, 0.0);
    gn.iter()
        .chain(dn.iter())
        .all(|z| z.re.is_finite() && z.im.is_finite())
        .then_some((dn, gn))
}

/// The best balanced-form G start over `beta` (golden section on `log beta` in
/// `[beta_hi / 100, beta_hi]`, `evals` evaluations of `lambda`; none if `evals < 2`).
fn best_skew_start(
    s: &BlockStructure,
    mp: &CMatrix,
    d_bal: &CMatrix,
    beta_hi: f64,
    evals: usize,
) -> Option<(f64, CMatrix, CMatrix)> {
    if evals < 2 || !s.has_real() || beta_hi.is_nan() || beta_hi <= 0.0 {
        return None;
    }
    let (sq, sqi) = block_sqrt(s, d_bal)?;
    let eval = |lb: f64| -> f64 {
        skew_start(s, mp, &sq, &sqi, lb.exp())
            .and_then(|(d, g)| lambda(mp, &d, &g))
            .unwrap_or(f64::INFINITY)
    };
    let gr = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = ((beta_hi / 100.0).ln(), beta_hi.ln());
    let mut x1 = b - gr * (b - a);
    let mut x2 = a + gr * (b - a);
    let (mut f1, mut f2) = (eval(x1), eval(x2));
    for _ in 2..evals {
        if f1 <= f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - gr * (b - a);
            f1 = eval(x1);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + gr * (b - a);
            f2 = eval(x2);
        }
    }
    let x = if f1 <= f2 { x1 } else { x2 };
    let (d, g) = skew_start(s, mp, &sq, &sqi, x.exp())?;
    let l = lambda(mp, &d, &g)?;
    Some((l, d, g))
}

/// Unverified `lambda_max(A(D, G), D)` (`None` if `D` is not positive definite).
fn lambda(mp: &CMatrix, d: &CMatrix, g: &CMatrix) -> Option<f64> {
    super::cplx::gen_eig_max(&a_of(mp, d, g), d)
}

/// The fast mixed-mu upper bound of `M` (`n_z x n_w`) for the structure `s` (module docs).
/// `warm`: a result at a neighbouring frequency (its `D` and `G` are starting points);
/// `lower`: a checked lower bound that ends the iteration at `opts.gap_tol`. The result is a
/// verified bound with `sdp_solves = 0`.
pub fn mu_upper_fast(
    s: &BlockStructure,
    m: &CMatrix,
    warm: Option<&MuUpper>,
    lower: Option<f64>,
    opts: &FastMuOptions,
) -> Result<MuUpper> {
    s.check_matrix("M", m)?;
    if !(opts.rel_tol > 0.0 && opts.gap_tol >= 0.0 && opts.max_iter > 0) {
        return Err(Error::invalid(
            "FastMuOptions",
            "need rel_tol > 0, gap_tol >= 0, max_iter > 0",
        ));
    }
    let lower = lower.filter(|l| l.is_finite() && *l > 0.0);
    let n = s.padded_size();
    let mp = s.pad(m);
    let zero = CMatrix::zeros(n, n);
    let mnorm = sigma_max(&mp);
    let os = osborne_start(s, &mp, "fast mu upper bound")?;
    let (os_beta, d_os) = (os.0, os.1.clone());
    let mut notes = Vec::new();
    let done = |beta: f64| {
        beta <= 1e-14 * mnorm || lower.is_some_and(|l| beta <= l * (1.0 + opts.gap_tol))
    };
    // Starting point: the least lambda among the candidates.
    let mut cands: Vec<(CMatrix, CMatrix)> = vec![(d_os.clone(), zero.clone())];
    if let Some(w) = warm {
        if w.d.shape() == (n, n) && w.g.shape() == (n, n) {
            cands.push((w.d.clone(), w.g.clone()));
            cands.push((w.d.clone(), zero.clone()));
        }
    }
    let mut cur: Option<(f64, CMatrix, CMatrix)> = None;
    for (d, g) in cands {
        if let Some(l) = lambda(&mp, &d, &g) {
            if cur.as_ref().is_none_or(|c| l < c.0) {
                cur = Some((l, d, g));
            }
        }
    }
    let (mut lam, mut d, mut g) =
        cur.unwrap_or_else(|| (os_beta * os_beta, d_os.clone(), zero.clone()));
    // The balanced-form G start: from the Osborne D and from the best start so far.
    let skew_os = best_skew_start(s, &mp, &d_os, lam.max(0.0).sqrt(), opts.skew_evals);
    for sk in [
        skew_os.clone(),
        best_skew_start(s, &mp, &d, lam.max(0.0).sqrt(), opts.skew_evals),
    ]
    .into_iter()
    .flatten()
    {
        if sk.0 < lam {
            (lam, d, g) = sk;
        }
    }
    let prm = params(s);
    let v0 = prm
        .iter()
        .position(|p| !p.is_g && p.local.trace().re != 0.0)
        .unwrap_or(0);
    let free: Vec<usize> = (0..prm.len()).filter(|&v| v != v0).collect();
    let mut evals = 0usize;
    // Descent from the best start and, when it is another point, from the balanced-form G
    // start of the Osborne D (a start with a lower lambda can still stall where the optimum
    // needs a large G: seen on the default loop at 5000 degF near 0.35 rad/s).
    let mut starts = vec![(lam, d.clone(), g.clone())];
    if let Some(sk) = skew_os {
        if sk.0 != lam {
            starts.push(sk);
        }
    }
    let mut finals = Vec::new();
    for (l0, d0, g0s) in starts {
        let (mut lam, mut d, mut g) = (l0, d0, g0s);
        let mut converged = true;
        if !done(lam.max(0.0).sqrt()) && !free.is_empty() {
            let mut tau = TAU_FIRST / TAU_FACTOR;
            let mut trust = TRUST;
            for _ in 0..opts.max_stages {
                tau = (tau * TAU_FACTOR).max(TAU_FLOOR);
                if lam <= 0.0 {
                    break;
                }
                let beta = lam.sqrt();
                let Some((sq, sqi)) = block_sqrt(s, &d) else {
                    notes.push("D lost positive definiteness".into());
                    break;
                };
                let mh = &sq * &mp * &sqi * c(1.0 / beta, 0.0);
                let g0 = &sqi * &g * &sqi * c(1.0 / beta, 0.0);
                let g0 = (&g0 + g0.adjoint()) * c(0.5, 0.0);
                let hat = Hat {
                    s,
                    prm: &prm,
                    free: free.clone(),
                    mh,
                    g0,
                    trust,
                };
                let (x, lam_hat, ok) = bfgs(&hat, tau, opts, &mut evals);
                if !lam_hat.is_finite() {
                    notes.push(format!(
                        "stage tau = {tau:e}: no descent from the start point"
                    ));
                    break;
                }
                let (dt, gt) = hat.point(&x);
                let dn = &sq * &dt * &sq;
                let gn = &sq * &gt * &sq * c(beta, 0.0);
                // Fix the scale (the bound is invariant under D, G -> c D, c G).
                let k = n as f64 / dn.trace().re;
                let dn = (&dn + dn.adjoint()) * c(0.5 * k, 0.0);
                let gn = (&gn + gn.adjoint()) * c(0.5 * k, 0.0);
                let before = lam;
                match lambda(&mp, &dn, &gn) {
                    Some(l) if l <= lam => {
                        (lam, d, g) = (l, dn, gn);
                    }
                    _ => {
                        // The stage's point is worse in the original coordinates (rounding
                        // in a badly conditioned D~): retry with a smaller trust region.
                        trust = trust.sqrt();
                        if trust < 1.5 {
                            break;
                        }
                    }
                }
                converged = false;
                if done(lam.max(0.0).sqrt()) {
                    converged = true;
                    break;
                }
                if tau <= TAU_FLOOR && before - lam <= opts.stage_tol * before.abs() {
                    // Settled; "converged" also asks that the last BFGS stage met its tolerance.
                    converged = ok;
                    break;
                }
            }
        }
        finals.push((lam, d, g, converged));
    }
    let (_, d, g, conv) = finals
        .into_iter()
        .min_by(|x, y| x.0.total_cmp(&y.0))
        .expect("at least one start");
    let converged = conv;
    let mut best = os;
    match verified_beta(&mp, &d, &g) {
        Some((b, e, dm)) if b < best.0 => best = (b, d, g, e, dm),
        Some(_) => {}
        None => notes.push("the optimized scalings failed verification; Osborne bound kept".into()),
    }
    let _ = evals;
    Ok(upper_from_best(
        best,
        os_beta,
        0,
        converged,
        Vec::new(),
        notes,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::cplx::XorShift;
    use crate::analysis::structure::Block;
    use crate::analysis::{mu_upper, verify_upper, MuUpperOptions};

    fn rand_c(rng: &mut XorShift, r: usize, k: usize) -> CMatrix {
        CMatrix::from_fn(r, k, |_, _| rng.complex())
    }

    /// A tight LMI solve: the reference D-G optimum (its own convergence: rel_tol 1e-7).
    fn tight() -> MuUpperOptions {
        MuUpperOptions {
            rel_tol: 1e-7,
            gap_tol: 0.0,
            max_iter: 100,
            ..MuUpperOptions::default()
        }
    }

    #[test]
    fn full_complex_block_is_sigma_max() {
        let mut rng = XorShift::new(3);
        let s = BlockStructure::new(vec![Block::full(3, 4)]).unwrap();
        for _ in 0..5 {
            let m = rand_c(&mut rng, 3, 4);
            let u = mu_upper_fast(&s, &m, None, None, &FastMuOptions::default()).unwrap();
            let sv = sigma_max(&m);
            // mu = sigma_max exactly; the bound carries the rounding margin only (1e-9).
            assert!(
                u.beta >= sv && u.beta <= sv * (1.0 + 1e-9),
                "{} vs {sv}",
                u.beta
            );
            assert!(verify_upper(&s, &m, u.beta, &u.d, &u.g).unwrap().passes());
        }
    }

    #[test]
    fn scalar_real_block() {
        let s = BlockStructure::new(vec![Block::real(1)]).unwrap();
        let o = FastMuOptions::default();
        // real m: mu = |m|
        let m = CMatrix::from_element(1, 1, c(-0.7, 0.0));
        let u = mu_upper_fast(&s, &m, None, None, &o).unwrap();
        assert!((u.beta - 0.7).abs() < 1e-9, "{}", u.beta);
        // non-real m: no real delta makes 1 - delta m = 0, mu = 0, and the D-G bound tends to
        // 0 (G -> infinity); the verified bound is far below the complex-only bound |m|.
        let m = CMatrix::from_element(1, 1, c(0.5, 0.5));
        let u = mu_upper_fast(&s, &m, None, None, &o).unwrap();
        assert!(u.beta < 1e-3 * m[(0, 0)].norm(), "{}", u.beta);
        assert!(verify_upper(&s, &m, u.beta, &u.d, &u.g).unwrap().passes());
    }

    /// Random matrices with the robust-performance structure of docs/analysis.md §2: the fast
    /// bound is verified, not above the Osborne bound, and not below the tight LMI bound by
    /// more than 2 % (the LMI iteration can stall above the optimum; tests/mu_fast.rs); its
    /// excess over the LMI bound is printed (its tightness is measured in tests/mu_fast.rs).
    #[test]
    fn random_matrices_against_the_lmi_bound() {
        let s = BlockStructure::new(vec![
            Block::real(2),
            Block::real(2),
            Block::complex(1),
            Block::full(2, 3),
        ])
        .unwrap();
        let mut rng = XorShift::new(17);
        let mut worst: f64 = 0.0;
        for k in 0..12 {
            let m = rand_c(&mut rng, 7, 8);
            let fast = mu_upper_fast(&s, &m, None, None, &FastMuOptions::default()).unwrap();
            let lmi = mu_upper(&s, &m, &tight()).unwrap();
            assert!(fast.sdp_solves == 0 && fast.slack() > 0.0);
            assert!(
                fast.beta >= lmi.beta * (1.0 - 2e-2),
                "case {k}: fast {} below the LMI bound {}",
                fast.beta,
                lmi.beta
            );
            let r = fast.beta / lmi.beta - 1.0;
            worst = worst.max(r);
            assert!(
                r <= 0.02,
                "case {k}: fast {} vs LMI {}",
                fast.beta,
                lmi.beta
            );
            assert!(fast.beta <= fast.osborne_beta);
        }
        eprintln!("worst relative excess of the fast bound over the LMI bound: {worst:.2e}");
    }

    #[test]
    fn bad_options_are_refused() {
        let s = BlockStructure::new(vec![Block::full(1, 1)]).unwrap();
        let m = CMatrix::from_element(1, 1, c(1.0, 0.0));
        let o = FastMuOptions {
            max_iter: 0,
            ..FastMuOptions::default()
        };
        let e = mu_upper_fast(&s, &m, None, None, &o).unwrap_err();
        assert!(e.to_string().contains("FastMuOptions"), "{e}");
    }
}
