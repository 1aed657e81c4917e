//! Mixed mu lower bound by power iteration, returned only with a checked perturbation.
//!
//! `mu(M) = max { rho_R(Q M) : Q in the structure, ||Q_j|| <= 1 }`, where `rho_R` is the
//! largest magnitude of a REAL eigenvalue (Young & Doyle, "A lower bound for the mixed mu
//! problem", IEEE TAC 42(1), 1997). Any structured `Q` and real eigenvalue `lambda != 0` of
//! `Q M` give the destabilizing perturbation `Delta = Q / lambda` (`det(I - Delta M) = 0`),
//! hence `mu(M) >= 1 / ||Delta|| = |lambda| / max_j ||Q_j||`.
//!
//! Candidates `Q` come from a power iteration on the first-order conditions of a local maximum
//! of the real eigenvalue (`Q M b = beta b` with left vector `w`; write `a = M b / beta`,
//! `z = Q* w`):
//!
//! ```text
//! beta a = M b,        beta w = M* z,        b = Q a,   z = Q* w,
//! full block:              Q_j = w_j a_j* / (|w_j| |a_j|)        (maximizes Re w_j* Q_j a_j)
//! repeated complex scalar: q_j = conj(w_j* a_j) / |w_j* a_j|
//! repeated real scalar:    q_j = sign Re(w_j* a_j)               (vertex choice)
//! ```
//!
//! (the complex part is the Packard-Fan-Doyle power iteration; the real-block rule is the
//! vertex case of the Young-Doyle mixed iteration). A second pass treats real blocks as complex
//! and rounds them afterwards. The eigenvalue of `Q M` nearest to `beta` is then made exactly
//! real by a secant search on one real degree of freedom: a common phase `e^(j phi)` on all
//! complex blocks, or the value of one real scalar in `[-1, 1]`. A candidate is accepted only
//! after the check: `Delta` is in the structure, and
//! `sigma_min(I - Delta M) <= check_tol * (1 + ||Delta|| ||M||)` in f64. If no candidate
//! passes, the bound returned is the trivial `0`.

use super::cplx::{c, eigenvalues, sigma_max, sigma_min, vnorm, CVector, XorShift, C64};
use super::structure::{Block, BlockStructure};
use crate::error::{Error, Result};
use crate::lti::CMatrix;

/// Options of the lower bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MuLowerOptions {
    /// Power iterations per start.
    pub max_iter: usize,
    /// Random starts besides the singular-vector start and the warm start.
    pub restarts: usize,
    /// Seed of the (deterministic) random starts.
    pub seed: u64,
    /// Relative tolerance of the check `sigma_min(I - Delta M) <= tol (1 + ||Delta|| ||M||)`.
    pub check_tol: f64,
    /// Run the real-parameter search (sign patterns and a grid over each real scalar) after
    /// the power iterations; off in the screening pass of [`super::mu_sweep_screened`].
    pub real_search: bool,
}

impl Default for MuLowerOptions {
    fn default() -> Self {
        MuLowerOptions {
            max_iter: 60,
            restarts: 2,
            seed: 1,
            check_tol: 1e-9,
            real_search: true,
        }
    }
}

/// A checked lower bound.
#[derive(Debug, Clone, PartialEq)]
pub struct MuLower {
    /// `mu(M) >= value` (0 if no candidate passed the check).
    pub value: f64,
    /// The destabilizing perturbation (`n_w x n_z`, in the structure, `||Delta|| = 1/value`);
    /// empty (0 x 0) when `value = 0`.
    pub delta: CMatrix,
    /// `sigma_min(I - Delta M) / (1 + ||Delta|| ||M||)` for the returned `Delta`.
    pub residual: f64,
    /// Candidates that passed the check.
    pub checked: usize,
    /// Power-iteration vectors `(b, w)` (padded coordinates) of the best candidate, for warm
    /// starts at a neighbouring frequency.
    pub vectors: Option<(CVector, CVector)>,
}

#[derive(Clone, Copy, PartialEq)]
enum RealMode {
    Vertex,
    AsComplex,
}

/// Structured `Q` from the vectors `a` (output side) and `w` (input side), padded coords.
fn block_q(s: &BlockStructure, a: &CVector, w: &CVector, mode: RealMode) -> CMatrix {
    let n = s.padded_size();
    let mut q = CMatrix::zeros(n, n);
    let tiny = 1e-300;
    for (j, b) in s.blocks().iter().enumerate() {
        let o = s.padded_offset(j);
        let m = b.padded();
        let aj = a.rows(o, m);
        let wj = w.rows(o, m);
        match b {
            Block::FullComplex { .. } => {
                let (na, nw) = (aj.norm(), wj.norm());
                if na > tiny && nw > tiny {
                    let blk = wj * aj.adjoint() * c(1.0 / (na * nw), 0.0);
                    q.view_mut((o, o), (m, m)).copy_from(&blk);
                }
            }
            _ => {
                let sv = wj.dotc(&aj); // w_j* a_j
                let qv = if b.is_real() && mode == RealMode::Vertex {
                    c(if sv.re >= 0.0 { 1.0 } else { -1.0 }, 0.0)
                } else if sv.norm() > tiny {
                    sv.conj() / sv.norm()
                } else {
                    c(1.0, 0.0)
                };
                for r in 0..m {
                    q[(o + r, o + r)] = qv;
                }
            }
        }
    }
    q
}

fn normalize(v: &mut CVector) -> f64 {
    let nv = v.norm();
    if nv > 0.0 {
        *v /= c(nv, 0.0);
    }
    nv
}

/// Power iteration from `(b, w)`; returns the last `Q`, `beta` and vectors.
fn power(
    s: &BlockStructure,
    mp: &CMatrix,
    b0: &CVector,
    w0: &CVector,
    mode: RealMode,
    iters: usize,
) -> Option<(CMatrix, f64, CVector, CVector)> {
    let mpa = mp.adjoint();
    let mut b = b0.clone();
    let mut w = w0.clone();
    if normalize(&mut b) == 0.0 || normalize(&mut w) == 0.0 {
        return None;
    }
    let mut a = mp * &b;
    let mut beta = normalize(&mut a);
    let mut prev = f64::NAN;
    for it in 0..iters {
        a = mp * &b;
        beta = normalize(&mut a);
        if beta == 0.0 {
            return None;
        }
        let q = block_q(s, &a, &w, mode);
        let z = q.adjoint() * &w;
        let mut wn = &mpa * z;
        if normalize(&mut wn) == 0.0 {
            break;
        }
        w = wn;
        let q = block_q(s, &a, &w, mode);
        let mut bn = q * &a;
        if normalize(&mut bn) == 0.0 {
            break;
        }
        b = bn;
        if it > 3 && (beta - prev).abs() <= 1e-10 * beta {
            break;
        }
        prev = beta;
    }
    Some((block_q(s, &a, &w, mode), beta, b, w))
}

/// Structured norm `max_j ||Q_j||` (padded coordinates).
fn q_norm(s: &BlockStructure, q: &CMatrix) -> f64 {
    let mut out: f64 = 0.0;
    for (j, b) in s.blocks().iter().enumerate() {
        let o = s.padded_offset(j);
        let m = b.padded();
        let v = if b.is_scalar() {
            q[(o, o)].norm()
        } else {
            sigma_max(&q.view((o, o), (m, m)).into_owned())
        };
        out = out.max(v);
    }
    out
}

/// Eigenvalue of `Q M` nearest to `target`.
fn nearest_eig(qm: &CMatrix, target: C64) -> Option<C64> {
    let e = eigenvalues(qm)?;
    e.into_iter()
        .min_by(|x, y| (x - target).norm().total_cmp(&(y - target).norm()))
}

/// Secant search on one real parameter `p` (with `q_of(p)` the structured matrix) for an
/// exactly real eigenvalue of `Q(p) M`, tracking the eigenvalue that starts at `lam0`.
fn secant_real<F: Fn(f64) -> CMatrix>(
    mp: &CMatrix,
    q_of: F,
    p0: f64,
    p1: f64,
    lam0: C64,
    bounds: (f64, f64),
) -> Option<(CMatrix, f64)> {
    let (mut pa, mut fa, mut la) = (p0, lam0.im, lam0);
    let mut pb = p1.clamp(bounds.0, bounds.1);
    let mut lb = nearest_eig(&(q_of(pb) * mp), la)?;
    let mut fb = lb.im;
    for _ in 0..40 {
        if fb.abs() <= 1e-13 * lb.norm() {
            return (lb.norm() > 0.0).then(|| (q_of(pb), lb.re));
        }
        if fb == fa {
            return None;
        }
        let pn = (pb - fb * (pb - pa) / (fb - fa)).clamp(bounds.0, bounds.1);
        if pn == pb {
            return None;
        }
        let ln = nearest_eig(&(q_of(pn) * mp), lb)?;
        // Refuse jumps to another eigenvalue branch.
        if (ln - lb).norm() > 0.5 * lb.norm().max(la.norm()) {
            return None;
        }
        (pa, fa, la) = (pb, fb, lb);
        (pb, fb, lb) = (pn, ln.im, ln);
    }
    let _ = la;
    None
}

/// Check a padded candidate `Delta_p`; returns `(value, Delta, residual)`.
fn check(
    s: &BlockStructure,
    m: &CMatrix,
    mnorm: f64,
    dp: &CMatrix,
    tol: f64,
) -> Option<(f64, CMatrix, f64)> {
    let d = s.unpad_delta(dp);
    let nd = s.structured_norm(&d, 1e-12).ok()?;
    if !(nd > 0.0 && nd.is_finite()) {
        return None;
    }
    let nw = s.cols();
    let res = sigma_min(&(CMatrix::identity(nw, nw) - &d * m)) / (1.0 + nd * mnorm);
    (res <= tol).then(|| (1.0 / nd, d, res))
}

/// Checked lower bound of `mu(M)` (module docs). `warm`: a previous result whose vectors
/// serve as an extra start.
pub fn mu_lower(
    s: &BlockStructure,
    m: &CMatrix,
    warm: Option<&MuLower>,
    opts: &MuLowerOptions,
) -> Result<MuLower> {
    s.check_matrix("M", m)?;
    if opts.check_tol.is_nan() || opts.check_tol <= 0.0 {
        return Err(Error::invalid("MuLowerOptions.check_tol", "must be > 0"));
    }
    let n = s.padded_size();
    let mp = s.pad(m);
    let mnorm = sigma_max(m);
    let mut best = MuLower {
        value: 0.0,
        delta: CMatrix::zeros(0, 0),
        residual: f64::NAN,
        checked: 0,
        vectors: None,
    };
    if mnorm == 0.0 {
        return Ok(best);
    }
    // Starts.
    let mut starts: Vec<(CVector, CVector)> = Vec::new();
    if let Some((b, w)) = warm.and_then(|w| w.vectors.clone()) {
        if b.len() == n && w.len() == n {
            starts.push((b, w));
        }
    }
    let svd = mp.clone().svd(false, true);
    if let Some(vt) = &svd.v_t {
        let k = (0..svd.singular_values.len())
            .max_by(|&i, &j| svd.singular_values[i].total_cmp(&svd.singular_values[j]))
            .unwrap_or(0);
        let v: CVector = vt.row(k).adjoint();
        starts.push((v.clone(), v));
    }
    let mut rng = XorShift::new(opts.seed);
    for _ in 0..opts.restarts {
        let b = CVector::from_fn(n, |_, _| rng.complex());
        let w = CVector::from_fn(n, |_, _| rng.complex());
        starts.push((b, w));
    }
    let has_real = s.has_real();
    let has_complex = s.has_complex();
    let modes: &[RealMode] = if has_real {
        &[RealMode::Vertex, RealMode::AsComplex]
    } else {
        &[RealMode::AsComplex]
    };
    let consider = |q: &CMatrix, beta_hint: f64, vecs: (CVector, CVector), best: &mut MuLower| {
        let qn = q_norm(s, q);
        if qn == 0.0 {
            return;
        }
        let qm = q * &mp;
        let Some(eigs) = eigenvalues(&qm) else {
            return;
        };
        // The two eigenvalues largest in magnitude, preferring the one nearest beta_hint.
        let mut idx: Vec<usize> = (0..eigs.len()).collect();
        idx.sort_by(|&i, &j| eigs[j].norm().total_cmp(&eigs[i].norm()));
        idx.truncate(2);
        if let Some(k) = (0..eigs.len()).min_by(|&i, &j| {
            (eigs[i].norm() - beta_hint)
                .abs()
                .total_cmp(&(eigs[j].norm() - beta_hint).abs())
        }) {
            if !idx.contains(&k) {
                idx.push(k);
            }
        }
        for &k in &idx {
            let lam = eigs[k];
            if lam.norm() / qn <= best.value || lam.norm() == 0.0 {
                continue;
            }
            let mut cands: Vec<(CMatrix, f64)> = Vec::new();
            if lam.im.abs() <= 1e-13 * lam.norm() {
                cands.push((q.clone(), lam.re));
            }
            if has_complex {
                // common phase on the complex blocks
                let q_of = |phi: f64| {
                    let mut qq = q.clone();
                    let r = c(phi.cos(), phi.sin());
                    for (j, b) in s.blocks().iter().enumerate() {
                        if !b.is_real() {
                            let o = s.padded_offset(j);
                            let mm = b.padded();
                            let mut v = qq.view_mut((o, o), (mm, mm));
                            v *= r;
                        }
                    }
                    qq
                };
                let th = if lam.re >= 0.0 {
                    lam.arg()
                } else {
                    (-lam).arg()
                };
                if let Some(cand) = secant_real(&mp, q_of, 0.0, -th, lam, (-7.0, 7.0)) {
                    cands.push(cand);
                }
            }
            if has_real {
                for (j, b) in s.blocks().iter().enumerate() {
                    if !b.is_real() {
                        continue;
                    }
                    let o = s.padded_offset(j);
                    let mm = b.padded();
                    let q0 = q[(o, o)].re;
                    let q_of = |p: f64| {
                        let mut qq = q.clone();
                        for r in 0..mm {
                            qq[(o + r, o + r)] = c(p, 0.0);
                        }
                        qq
                    };
                    let p1 = q0 - 0.05 * q0.signum();
                    if let Some(cand) = secant_real(&mp, q_of, q0, p1, lam, (-1.0, 1.0)) {
                        cands.push(cand);
                    }
                }
            }
            for (qq, lr) in cands {
                if lr == 0.0 {
                    continue;
                }
                let dp = &qq * c(1.0 / lr, 0.0);
                if let Some((v, d, res)) = check(s, m, mnorm, &dp, opts.check_tol) {
                    best.checked += 1;
                    if v > best.value {
                        best.value = v;
                        best.delta = d;
                        best.residual = res;
                        best.vectors = Some(vecs.clone());
                    }
                }
            }
        }
    };
    for (b0, w0) in &starts {
        for &mode in modes {
            let Some((q, beta, b, w)) = power(s, &mp, b0, w0, mode, opts.max_iter) else {
                continue;
            };
            consider(&q, beta, (b.clone(), w.clone()), &mut best);
            if mode == RealMode::AsComplex && has_real {
                // round the real blocks: sign of the real part, and the real part itself
                for round_sign in [true, false] {
                    let mut qr = q.clone();
                    for (j, blk) in s.blocks().iter().enumerate() {
                        if blk.is_real() {
                            let o = s.padded_offset(j);
                            let v = qr[(o, o)].re;
                            let v = if round_sign { v.signum() } else { v };
                            for r in 0..blk.padded() {
                                qr[(o + r, o + r)] = c(v, 0.0);
                            }
                        }
                    }
                    consider(&qr, beta, (b.clone(), w.clone()), &mut best);
                }
            }
        }
    }
    // Real-parameter search: sign patterns of the real blocks (up to 3 of them) on the best
    // power-iteration candidate's complex part, each polished as above (phase and one real
    // parameter), then a grid over each real scalar.
    let real_idx: Vec<usize> = (0..s.blocks().len())
        .filter(|&j| s.blocks()[j].is_real())
        .collect();
    if opts.real_search && !real_idx.is_empty() && real_idx.len() <= 3 && best.value > 0.0 {
        let dp = s.pad_delta(&best.delta);
        let base = &dp * c(1.0 / q_norm(s, &dp), 0.0);
        let vecs = best
            .vectors
            .clone()
            .unwrap_or_else(|| (CVector::zeros(n), CVector::zeros(n)));
        let set = |q: &mut CMatrix, j: usize, v: f64| {
            let o = s.padded_offset(j);
            for r in 0..s.blocks()[j].padded() {
                q[(o + r, o + r)] = c(v, 0.0);
            }
        };
        for pat in 0..(1usize << real_idx.len()) {
            let mut q = base.clone();
            for (bit, &j) in real_idx.iter().enumerate() {
                set(&mut q, j, if pat >> bit & 1 == 1 { -1.0 } else { 1.0 });
            }
            consider(&q, best.value, vecs.clone(), &mut best);
        }
        let dp = s.pad_delta(&best.delta);
        let base = &dp * c(1.0 / q_norm(s, &dp), 0.0);
        for &j in &real_idx {
            for k in 0..9 {
                let mut q = base.clone();
                set(&mut q, j, -1.0 + 0.25 * k as f64);
                consider(&q, best.value, vecs.clone(), &mut best);
            }
        }
    }
    let _ = vnorm;
    Ok(best)
}
