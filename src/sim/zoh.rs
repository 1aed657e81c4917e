//! Exact zero-order-hold stepping of an affine-in-T system with T and the inputs w held over
//! the step, at a cost of a few matrix-vector products per step.
//!
//! # The step map
//!
//! With T and w constant over a step of length h, the state at the end of the step is
//! `[x+; w] = E(T) [x; w]` with `E(T) = exp(Z(T) h)`, `Z(T) = [[A(T), B(T)], [0, 0]] = Z0 + T Z1`
//! (Van Loan's augmentation). Only the first n rows of E are stored: `[Phi(T) Gamma(T)]`.
//!
//! # The scheme: tabulated exponentials, Lagrange interpolation in T, a rigorous bound
//!
//! A fresh exponential per step costs tens of microseconds; the host changes T every step.
//! For each step size h the propagator keeps a table of `E(T_j)` on a uniform grid
//! `T_j = T_lo + j dT` (extended by p/2 nodes beyond each end of the range, so that every
//! stencil is centred), computed lazily the first time a cell is visited, and evaluates
//! `E(T) [x; w] = sum_i l_i(T) E(T_i) [x; w]` with the degree-p Lagrange weights of the p + 1
//! nodes around T (p + 1 matrix-vector products, no matrix function per step).
//!
//! Error bound. `E` is an entire function of T. By the Dyson expansion of
//! `exp((Z + s Z1) h)` in s, its k-th derivative is k! times a k-fold time-ordered integral of
//! `e^{Z(h - s_1)} Z1 h ... Z1 h e^{Z s_k}` over a simplex of volume 1/k!, so
//! `||d^k E / dT^k||_2 <= (h ||Z1||_2)^k exp(h mu+)`, with mu+ = max(0, max_T mu_2(Z(T))) and
//! mu_2 the logarithmic 2-norm (largest eigenvalue of the symmetric part), which is convex in T
//! and so maximal at an end of the extended range. The Lagrange remainder then gives, for every
//! T in the range,
//!
//! `||E_interp(T) - E(T)||_2 <= C_p / (p + 1)! * (dT h ||Z1||_2)^(p+1) * exp(h mu+)`,
//!
//! `C_p = max over theta in [0, 1] of prod_i |theta - i|` over the centred stencil
//! (0.5625 for p = 3, 3.5156 for p = 5). All of this is done in the D-weighted norm
//! `||v||_D = ||D^-1 v||_2`, where D (diagonal, powers of two) is the Osborne balancing of
//! Z at mid-range: replacing Z by D^-1 Z D is exact and makes mu much smaller for a stiff,
//! non-normal closed loop (the exponentials are computed in the balanced coordinates too).
//! dT is chosen so that this bound is at most the requested local tolerance, i.e.
//! `||D^-1 (x+_interp - x+)||_2 <= tol ||D^-1 [x; w]||_2` for every step. When that needs more than
//! `max_nodes` nodes, the propagator computes the exact exponential at each step instead
//! (correct, slow) and says so through [`ZohPropagator::scheme`].
//!
//! Determinism: each node is a pure function of (system, h, j) and the weights of (T, dT), so
//! a step's result depends only on (x, T, w, h) and never on the cache history; this is what
//! makes FMU state save/restore continue bit for bit.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};
use crate::sim::affine::AffineLinear;

/// Accuracy and cost settings of the propagator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZohTolerance {
    /// Bound on the local relative error of the step map (2-norm, relative to ||[x; w]||).
    pub local: f64,
    /// Highest Lagrange degree p (odd: 1, 3, 5, 7, 9); the lowest sufficient one is used.
    pub degree: usize,
    /// Largest number of table nodes per step size before falling back to exact steps.
    pub max_nodes: usize,
    /// Number of step sizes whose tables are kept.
    pub max_tables: usize,
}

impl Default for ZohTolerance {
    fn default() -> Self {
        ZohTolerance {
            local: 1e-12,
            degree: 5,
            max_nodes: 4096,
            max_tables: 4,
        }
    }
}

/// Tables with at most this many nodes are cheap enough to build: the lowest degree that
/// fits is used (fewer products per step).
pub const SMALL_TABLE: usize = 64;

/// How a step size is propagated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scheme {
    /// Interpolated table of Lagrange degree `degree` with node spacing `dt` and `nodes`
    /// nodes over the extended range; `bound` is the a priori local error bound.
    Table {
        /// Node spacing in T (degF).
        dt: f64,
        /// Number of table nodes.
        nodes: usize,
        /// A priori local error bound of the interpolation (docs/simulation.md §5).
        bound: f64,
        /// Lagrange interpolation degree.
        degree: usize,
    },
    /// T does not enter the system (or the range is a point): one exponential per step size.
    Constant,
    /// A fresh exponential per step (the table would need more than `max_nodes` nodes).
    Exact {
        /// Number of nodes the table would need.
        nodes_needed: f64,
    },
}

struct StepTable {
    h_bits: u64,
    scheme: Scheme,
    /// Grid origin (the node j = 0 sits at `t_origin`).
    t_origin: f64,
    dt: f64,
    nodes: Vec<Option<DMatrix<f64>>>,
}

/// The propagator of one affine system over a T range (see the module docs).
pub struct ZohPropagator {
    /// The balanced generator D^-1 Z D (D diagonal, powers of two): bounds and exponentials
    /// are computed in these coordinates.
    zs0: DMatrix<f64>,
    zs1: DMatrix<f64>,
    scale: Vec<f64>,
    n: usize,
    m: usize,
    t_lo: f64,
    t_hi: f64,
    tol: ZohTolerance,
    z1_norm: f64,
    tables: Vec<StepTable>,
    v: DVector<f64>,
    out: DVector<f64>,
    /// The interpolated step's result, `n` rounded up to a multiple of 4 (the table nodes
    /// carry zero rows to that size, so [`combine`] has no scalar rest).
    out_padded: Vec<f64>,
    /// Exponentials computed so far (for reporting).
    exponentials: u64,
}

/// max over theta in [0, 1] of prod_{i = -(p-1)/2}^{(p+1)/2} |theta - i| (attained at 1/2).
fn stencil_constant(p: usize) -> f64 {
    let lo = -((p as i64 - 1) / 2);
    (0..=p as i64)
        .map(|k| (0.5 - (lo + k) as f64).abs())
        .product()
}

fn factorial(k: usize) -> f64 {
    (1..=k).map(|i| i as f64).product()
}

/// Osborne balancing: a diagonal D (powers of two, so scaling is exact) that equalizes the
/// row and column norms of `m`; returns the diagonal of D.
fn osborne(m: &DMatrix<f64>) -> Vec<f64> {
    let n = m.nrows();
    let mut d = vec![1.0f64; n];
    for _sweep in 0..50 {
        let mut changed = false;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for j in 0..n {
                if j != i {
                    // entry of D^-1 M D at (j, i) and (i, j)
                    c += (m[(j, i)] * d[i] / d[j]).abs();
                    r += (m[(i, j)] * d[j] / d[i]).abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let mut f = 1.0;
            let (mut cc, mut rr) = (c, r);
            while cc < rr / 2.0 {
                cc *= 2.0;
                rr /= 2.0;
                f *= 2.0;
            }
            while cc > rr * 2.0 {
                cc /= 2.0;
                rr *= 2.0;
                f /= 2.0;
            }
            if (cc + rr) < 0.95 * (c + r) {
                d[i] *= f;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    d
}

/// D^-1 M D for a diagonal D.
fn similarity(m: &DMatrix<f64>, d: &[f64]) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)] * d[j] / d[i])
}

/// Logarithmic 2-norm: the largest eigenvalue of (Z + Z') / 2.
fn log_norm(z: &DMatrix<f64>) -> f64 {
    crate::lti::linalg::eig_range(z).1
}

/// `out = sum_i l[i] E_i v`, the interpolated step map applied to `v = [x; w]`
/// (docs/simulation.md §5.1), in one pass over the columns with the K = p + 1 stencil
/// matrices read side by side and the rows in register blocks (each sum is written once), the
/// fixed K letting the compiler unroll the sum and vectorize over the rows. On an x86-64 CPU with AVX2 and FMA (detected at run time, so the FMU still loads on
/// the SSE2 baseline) the same loop runs 4 lanes wide with fused multiply-adds
/// ([`combine_portable`] otherwise). Equal to K `gemv`s up to the rounding of the additions
/// (tested against that route); the result is still a pure function of (v, l, nodes) on a
/// given CPU, so steps stay history independent.
pub fn combine<const K: usize>(
    nodes: [&DMatrix<f64>; K],
    l: &[f64; K],
    v: &[f64],
    out: &mut [f64],
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU has the features `combine_fma` is compiled for (checked above).
        unsafe { combine_fma(nodes, l, v, out) };
        return;
    }
    combine_portable(nodes, l, v, out)
}

/// [`combine`] on the target's baseline instruction set (SSE2 on x86-64): separate multiply
/// and add, 2 lanes.
pub fn combine_portable<const K: usize>(
    nodes: [&DMatrix<f64>; K],
    l: &[f64; K],
    v: &[f64],
    out: &mut [f64],
) {
    combine_body::<K, false>(nodes, l, v, out)
}

/// [`combine`] compiled for AVX2 + FMA.
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn combine_fma<const K: usize>(
    nodes: [&DMatrix<f64>; K],
    l: &[f64; K],
    v: &[f64],
    out: &mut [f64],
) {
    combine_body::<K, true>(nodes, l, v, out)
}

/// The loop of [`combine`]; `FUSED` uses `mul_add` (one rounding per term; only worth it
/// where the CPU has FMA, else it would call the library `fma`). The rows go in blocks of 32,
/// then one block of the rest's multiple of 4, then 2 and 1, each block's sums kept in
/// registers over all columns and written once; within a row the terms are summed in the
/// order j = 0, 1, ..., then i = 0, ..., K - 1, the order of the column-by-column loop this
/// replaced.
#[inline(always)]
fn combine_body<const K: usize, const FUSED: bool>(
    nodes: [&DMatrix<f64>; K],
    l: &[f64; K],
    v: &[f64],
    out: &mut [f64],
) {
    let n = out.len();
    let cols: [&[f64]; K] = nodes.map(|e| e.as_slice());
    assert!(
        cols.iter().all(|c| c.len() == n * v.len()),
        "stencil shapes"
    );
    let mut r0 = 0;
    while n - r0 >= 32 {
        row_block::<K, 32, FUSED>(&cols, l, v, n, r0, &mut out[r0..r0 + 32]);
        r0 += 32;
    }
    // The rest as one block of a multiple of 4 rows (the propagator pads its tables to a
    // multiple of 4, so its rest ends here), then 2 and 1.
    let q = (n - r0) / 4;
    if q > 0 {
        let o = &mut out[r0..r0 + 4 * q];
        match q {
            1 => row_block::<K, 4, FUSED>(&cols, l, v, n, r0, o),
            2 => row_block::<K, 8, FUSED>(&cols, l, v, n, r0, o),
            3 => row_block::<K, 12, FUSED>(&cols, l, v, n, r0, o),
            4 => row_block::<K, 16, FUSED>(&cols, l, v, n, r0, o),
            5 => row_block::<K, 20, FUSED>(&cols, l, v, n, r0, o),
            6 => row_block::<K, 24, FUSED>(&cols, l, v, n, r0, o),
            _ => row_block::<K, 28, FUSED>(&cols, l, v, n, r0, o),
        }
        r0 += 4 * q;
    }
    for b in [2, 1] {
        if n - r0 >= b {
            let o = &mut out[r0..r0 + b];
            match b {
                2 => row_block::<K, 2, FUSED>(&cols, l, v, n, r0, o),
                _ => row_block::<K, 1, FUSED>(&cols, l, v, n, r0, o),
            }
            r0 += b;
        }
    }
}

/// Rows `r0 .. r0 + B` of [`combine`] (n rows in all), summed in `B` accumulators.
#[inline(always)]
fn row_block<const K: usize, const B: usize, const FUSED: bool>(
    cols: &[&[f64]; K],
    l: &[f64; K],
    v: &[f64],
    n: usize,
    r0: usize,
    out: &mut [f64],
) {
    assert!(
        r0 + B <= n && cols.iter().all(|c| c.len() == n * v.len()) && out.len() == B,
        "row block shapes"
    );
    let base: [*const f64; K] = std::array::from_fn(|i| cols[i].as_ptr());
    let mut acc = [0.0f64; B];
    for (j, vj) in v.iter().enumerate() {
        for i in 0..K {
            let c = l[i] * vj;
            // SAFETY: column j of node i holds rows j n .. (j + 1) n of a slice of length
            // n v.len() (asserted above), and r0 + B <= n, so the B values read are in it.
            // (A checked slice here costs more than the multiply-adds it feeds.)
            let col: &[f64; B] = unsafe { &*(base[i].add(j * n + r0) as *const [f64; B]) };
            for r in 0..B {
                acc[r] = if FUSED {
                    c.mul_add(col[r], acc[r])
                } else {
                    acc[r] + c * col[r]
                };
            }
        }
    }
    out.copy_from_slice(&acc);
}

/// The degree-`p` Lagrange weights `l_i(theta) = prod_{j != i} (theta - j) / (i - j)` of the
/// nodes 0, 1, ..., p at `theta` (p <= 9) in O(p): the numerators from prefix and suffix
/// products, the denominators `(-1)^(p - i) i! (p - i)!` exact in f64 (p + 1 divisions
/// instead of p (p + 1)).
fn lagrange_weights(theta: f64, p: usize) -> [f64; 10] {
    assert!(p < 10, "Lagrange degree {p} > 9");
    let mut l = [0.0; 10];
    // prefix products: l[i] = prod_{j < i} (theta - j)
    let mut acc = 1.0;
    for (i, li) in l.iter_mut().enumerate().take(p + 1) {
        *li = acc;
        acc *= theta - i as f64;
    }
    // suffix products and the denominators
    let mut acc = 1.0;
    for i in (0..=p).rev() {
        let sign = if (p - i) % 2 == 0 { 1.0 } else { -1.0 };
        l[i] *= acc * sign / (FACTORIAL[i] * FACTORIAL[p - i]);
        acc *= theta - i as f64;
    }
    l
}

/// 0!, 1!, ..., 9! (exact in f64).
const FACTORIAL: [f64; 10] = [
    1.0, 1.0, 2.0, 6.0, 24.0, 120.0, 720.0, 5040.0, 40320.0, 362880.0,
];

impl ZohPropagator {
    /// A propagator for `sys` with T in `[t_lo, t_hi]`.
    pub fn new(sys: &AffineLinear, t_lo: f64, t_hi: f64, tol: ZohTolerance) -> Result<Self> {
        if !(t_lo.is_finite() && t_hi.is_finite() && t_lo <= t_hi) {
            return Err(Error::invalid("T range", format!("[{t_lo}, {t_hi}]")));
        }
        if tol.degree % 2 == 0 || tol.degree > 9 {
            return Err(Error::invalid(
                "degree",
                format!("must be odd and <= 9, got {}", tol.degree),
            ));
        }
        if !(tol.local > 0.0 && tol.local.is_finite()) || tol.max_nodes < tol.degree + 2 {
            return Err(Error::invalid("tolerance", format!("{tol:?}")));
        }
        let (z0, z1) = sys.augmented();
        let mid = 0.5 * (t_lo + t_hi);
        let scale = osborne(&(&z0 + &z1 * mid));
        let zs0 = similarity(&z0, &scale);
        let zs1 = similarity(&z1, &scale);
        let z1_norm = if z1.iter().all(|v| *v == 0.0) {
            0.0
        } else {
            zs1.singular_values().max()
        };
        let (n, m) = (sys.nx(), sys.nw());
        Ok(ZohPropagator {
            zs0,
            zs1,
            scale,
            n,
            m,
            t_lo,
            t_hi,
            tol,
            z1_norm,
            tables: Vec::new(),
            v: DVector::zeros(n + m),
            out: DVector::zeros(n),
            out_padded: vec![0.0; n.next_multiple_of(4)],
            exponentials: 0,
        })
    }

    /// Number of matrix exponentials computed so far.
    pub fn exponentials(&self) -> u64 {
        self.exponentials
    }

    /// The scheme used for step size `h` (computing its table header if needed).
    pub fn scheme(&mut self, h: f64) -> Result<Scheme> {
        let k = self.table_index(h)?;
        Ok(self.tables[k].scheme)
    }

    /// Node spacing, node count and bound for degree p (None if not finite).
    fn plan_degree(&self, h: f64, p: usize, growth: f64, ext: f64) -> Option<(f64, f64, f64)> {
        let range = self.t_hi - self.t_lo;
        let half = p.div_ceil(2) as f64;
        let cp = stencil_constant(p);
        let s = (self.tol.local * factorial(p + 1) / (cp * growth)).powf(1.0 / (p + 1) as f64);
        let mut dt = s / (h * self.z1_norm);
        if dt * half > ext {
            dt = ext / half;
        }
        let cells = (range / dt).ceil().max(1.0);
        let dt = range / cells;
        let nodes = cells + 2.0 * half + 1.0;
        let bound = cp / factorial(p + 1) * (dt * h * self.z1_norm).powi(p as i32 + 1) * growth;
        (dt.is_finite() && nodes.is_finite()).then_some((dt, nodes, bound))
    }

    /// The scheme for step size h: the lowest odd degree p <= `tol.degree` whose table needs
    /// at most [`SMALL_TABLE`] nodes (fewest matrix-vector products per step), else the degree
    /// needing the fewest nodes, else exact steps.
    fn plan(&self, h: f64) -> (Scheme, f64, f64, usize) {
        let range = self.t_hi - self.t_lo;
        if self.z1_norm == 0.0 || range == 0.0 {
            return (Scheme::Constant, self.t_lo, 1.0, 0);
        }
        // mu_2(Z(T)) is convex in T: its maximum over the extended range is at an end. The
        // extension depends on dT, so bound it with a generous extension of the whole range.
        let ext = range;
        let mu = log_norm(&(&self.zs0 + &self.zs1 * (self.t_lo - ext)))
            .max(log_norm(&(&self.zs0 + &self.zs1 * (self.t_hi + ext))))
            .max(0.0);
        let growth = (h * mu).exp();
        let mut best: Option<(usize, f64, f64, f64)> = None;
        for p in (1..=self.tol.degree).step_by(2) {
            if let Some((dt, nodes, bound)) = self.plan_degree(h, p, growth, ext) {
                if nodes <= SMALL_TABLE as f64 {
                    best = Some((p, dt, nodes, bound));
                    break;
                }
                if best.is_none_or(|b| nodes < b.2) {
                    best = Some((p, dt, nodes, bound));
                }
            }
        }
        match best {
            Some((p, dt, nodes, bound)) if nodes <= self.tol.max_nodes as f64 => (
                Scheme::Table {
                    dt,
                    nodes: nodes as usize,
                    bound,
                    degree: p,
                },
                self.t_lo - p.div_ceil(2) as f64 * dt,
                dt,
                p,
            ),
            other => (
                Scheme::Exact {
                    nodes_needed: other.map_or(f64::INFINITY, |b| b.2),
                },
                self.t_lo,
                1.0,
                0,
            ),
        }
    }

    fn table_index(&mut self, h: f64) -> Result<usize> {
        if !(h.is_finite() && h > 0.0) {
            return Err(Error::invalid(
                "step size",
                format!("must be finite and > 0, got {h}"),
            ));
        }
        let bits = h.to_bits();
        if let Some(k) = self.tables.iter().position(|t| t.h_bits == bits) {
            return Ok(k);
        }
        let (scheme, t_origin, dt, _) = self.plan(h);
        let count = match scheme {
            Scheme::Table { nodes, .. } => nodes,
            Scheme::Constant => 1,
            Scheme::Exact { .. } => 0,
        };
        if self.tables.len() >= self.tol.max_tables {
            self.tables.remove(0);
        }
        self.tables.push(StepTable {
            h_bits: bits,
            scheme,
            t_origin,
            dt,
            nodes: vec![None; count],
        });
        Ok(self.tables.len() - 1)
    }

    /// Top n rows of exp(Z(T) h).
    fn exponential(&mut self, t: f64, h: f64) -> Result<DMatrix<f64>> {
        self.exponentials += 1;
        let z = (&self.zs0 + &self.zs1 * t) * h;
        let es = z.exp();
        let d = &self.scale;
        let top = DMatrix::from_fn(self.n, es.ncols(), |i, j| es[(i, j)] * d[i] / d[j]);
        if top.iter().any(|v| !v.is_finite()) {
            return Err(Error::numerical(
                "matrix exponential",
                format!("non-finite step map at T = {t}, h = {h}"),
            ));
        }
        Ok(top)
    }

    /// One step: `x <- Phi(T) x + Gamma(T) w` over a step of length `h`.
    pub fn step(&mut self, x: &mut DVector<f64>, t: f64, w: &[f64], h: f64) -> Result<()> {
        if x.len() != self.n || w.len() != self.m {
            return Err(Error::dimension(
                "state/input",
                format!("{} states, {} inputs", self.n, self.m),
                format!("{} states, {} inputs", x.len(), w.len()),
            ));
        }
        if !t.is_finite() {
            return Err(Error::invalid("T", format!("non-finite {t}")));
        }
        let v = self.v.as_mut_slice();
        v[..self.n].copy_from_slice(x.as_slice());
        v[self.n..].copy_from_slice(w);
        let k = self.table_index(h)?;
        let scheme = self.tables[k].scheme;
        match scheme {
            Scheme::Exact { .. } => {
                let e = self.exponential(t, h)?;
                self.out.gemv(1.0, &e, &self.v, 0.0);
            }
            Scheme::Constant => {
                if self.tables[k].nodes[0].is_none() {
                    let e = self.exponential(self.t_lo, h)?;
                    self.tables[k].nodes[0] = Some(e);
                }
                let e = self.tables[k].nodes[0].as_ref().expect("node just built");
                self.out.gemv(1.0, e, &self.v, 0.0);
            }
            Scheme::Table { degree: p, .. } => {
                let (origin, dt, len) = {
                    let tb = &self.tables[k];
                    (tb.t_origin, tb.dt, tb.nodes.len())
                };
                // T is clamped to the range by the callers; clamp the stencil regardless.
                let u = (t - origin) / dt;
                let half = p.div_ceil(2);
                let cell = (u.floor() as i64).clamp(half as i64 - 1, (len - half - 1) as i64);
                let first = (cell - (half as i64 - 1)) as usize;
                for j in first..=first + p {
                    if self.tables[k].nodes[j].is_none() {
                        let tj = origin + j as f64 * dt;
                        let e = self.exponential(tj, h)?;
                        let mut padded = DMatrix::zeros(self.out_padded.len(), e.ncols());
                        padded.rows_mut(0, self.n).copy_from(&e);
                        self.tables[k].nodes[j] = Some(padded);
                    }
                }
                let l = lagrange_weights(u - first as f64, p);
                let tb = &self.tables[k];
                let node = |i: usize| tb.nodes[first + i].as_ref().expect("node built above");
                let (v, out) = (self.v.as_slice(), self.out_padded.as_mut_slice());
                match p {
                    1 => combine([node(0), node(1)], &[l[0], l[1]], v, out),
                    3 => combine(
                        std::array::from_fn::<_, 4, _>(node),
                        &l[..4].try_into().expect("4"),
                        v,
                        out,
                    ),
                    5 => combine(
                        std::array::from_fn::<_, 6, _>(node),
                        &l[..6].try_into().expect("6"),
                        v,
                        out,
                    ),
                    7 => combine(
                        std::array::from_fn::<_, 8, _>(node),
                        &l[..8].try_into().expect("8"),
                        v,
                        out,
                    ),
                    _ => combine(std::array::from_fn::<_, 10, _>(node), &l, v, out),
                }
                x.as_mut_slice().copy_from_slice(&self.out_padded[..self.n]);
                return Ok(());
            }
        }
        x.copy_from(&self.out);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn toy() -> AffineLinear {
        // a stiff, strongly scheduled 3-state system with one input
        let a0 =
            DMatrix::from_row_slice(3, 3, &[-1.0, 2.0, 0.0, -2.0, -1.0, 1.0, 0.0, 0.0, -300.0]);
        let a1 = DMatrix::from_row_slice(3, 3, &[1e-4, 0.0, 0.0, 0.0, 1e-4, 0.0, 0.0, 0.0, -0.1]);
        let b0 = DMatrix::from_row_slice(3, 1, &[0.0, 1.0, 1.0]);
        let b1 = DMatrix::from_row_slice(3, 1, &[0.0, 1e-4, 0.0]);
        let c0 = DMatrix::from_row_slice(1, 3, &[1.0, 0.0, 0.0]);
        let c1 = DMatrix::zeros(1, 3);
        AffineLinear::new(
            a0,
            a1,
            b0,
            b1,
            c0,
            c1,
            DMatrix::zeros(1, 1),
            DMatrix::zeros(1, 1),
        )
        .unwrap()
    }

    /// The one-pass kernel (as dispatched on this CPU, and the portable one) against the K
    /// separate `gemv`s it replaces (the route before it), on random 7 x 9 matrices: equal to
    /// 1e-15 relative (only the rounding of the additions differs).
    #[test]
    fn combine_equals_separate_products() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut rnd = move || rng.random_range(-0.5..0.5);
        let mats: Vec<DMatrix<f64>> = (0..4)
            .map(|_| DMatrix::from_fn(7, 9, |_, _| rnd()))
            .collect();
        let l = [rnd(), rnd(), rnd(), rnd()];
        let v = DVector::from_fn(9, |_, _| rnd());
        let mut reference = DVector::zeros(7);
        for (m, li) in mats.iter().zip(l) {
            reference.gemv(li, m, &v, 1.0);
        }
        let nodes = [&mats[0], &mats[1], &mats[2], &mats[3]];
        let mut out = vec![f64::NAN; 7];
        let mut portable = vec![f64::NAN; 7];
        combine(nodes, &l, v.as_slice(), &mut out);
        combine_portable(nodes, &l, v.as_slice(), &mut portable);
        for ((a, p), b) in out.iter().zip(&portable).zip(reference.iter()) {
            assert!((a - b).abs() <= 1e-15 * reference.amax(), "{a} vs {b}");
            assert!((p - b).abs() <= 1e-15 * reference.amax(), "{p} vs {b}");
        }
    }

    /// The weights against the textbook product formula (1e-13 relative), and their defining
    /// property: they reproduce every polynomial of degree <= p (so they sum to 1), to 1e-14
    /// of the sum of the terms' magnitudes (the rounding of the sum).
    #[test]
    fn lagrange_weights_against_the_product_formula() {
        for p in [1, 3, 5, 7, 9] {
            for &theta in &[0.0, 0.37, 1.0, 1.5, 2.9, (p as f64) / 2.0 + 0.123] {
                let l = lagrange_weights(theta, p);
                for (i, li) in l.iter().enumerate().take(p + 1) {
                    let mut direct = 1.0;
                    for j in 0..=p {
                        if j != i {
                            direct *= (theta - j as f64) / (i as f64 - j as f64);
                        }
                    }
                    assert!(
                        (li - direct).abs() <= 1e-13 * direct.abs().max(1.0),
                        "p {p}"
                    );
                }
                assert!(l[p + 1..].iter().all(|v| *v == 0.0));
                for k in 0..=p as i32 {
                    let terms = (0..=p).map(|i| l[i] * (i as f64).powi(k));
                    let interp: f64 = terms.clone().sum();
                    // rounding of the sum: relative to the sum of the terms' magnitudes
                    let scale: f64 = terms.map(f64::abs).sum();
                    let exact = theta.powi(k);
                    assert!(
                        (interp - exact).abs() <= 1e-14 * scale.max(1.0),
                        "p {p}, theta {theta}, degree {k}: {interp} vs {exact}"
                    );
                }
            }
        }
    }

    #[test]
    fn stencil_constants() {
        assert!((stencil_constant(3) - 0.5625).abs() < 1e-15);
        assert!((stencil_constant(5) - 3.515625).abs() < 1e-12);
        assert!((stencil_constant(1) - 0.25).abs() < 1e-15);
    }

    #[test]
    fn table_matches_fresh_exponential_within_the_bound() {
        let sys = toy();
        let mut prop = ZohPropagator::new(&sys, 0.0, 5000.0, ZohTolerance::default()).unwrap();
        let h = 1e-3;
        let bound = match prop.scheme(h).unwrap() {
            Scheme::Table { bound, .. } => bound,
            s => panic!("expected a table, got {s:?}"),
        };
        for &t in &[0.0, 0.3, 1234.567, 2500.0, 4999.99, 5000.0] {
            let x0 = DVector::from_column_slice(&[0.3, -0.2, 0.7]);
            let mut x = x0.clone();
            prop.step(&mut x, t, &[0.5], h).unwrap();
            let (z0, z1) = sys.augmented();
            let z = (&z0 + &z1 * t) * h;
            let e = z.exp();
            let v = DVector::from_column_slice(&[0.3, -0.2, 0.7, 0.5]);
            let exact = e.rows(0, 3) * &v;
            let d = &prop.scale;
            let dinv = |u: &DVector<f64>| DVector::from_fn(u.len(), |i, _| u[i] / d[i]);
            let err = dinv(&(&x - &exact)).norm() / dinv(&v).norm();
            assert!(
                err <= bound.max(1e-15) * 1.01 + 1e-15,
                "T {t}: err {err:e} > bound {bound:e}"
            );
        }
    }

    #[test]
    fn steps_are_history_independent() {
        let sys = toy();
        let mut a = ZohPropagator::new(&sys, 0.0, 5000.0, ZohTolerance::default()).unwrap();
        let mut b = ZohPropagator::new(&sys, 0.0, 5000.0, ZohTolerance::default()).unwrap();
        let mut xa = DVector::from_column_slice(&[1.0, 0.0, 0.0]);
        // b visits other cells first
        let mut scratch = xa.clone();
        for t in [4000.0, 100.0, 3000.0] {
            b.step(&mut scratch, t, &[1.0], 1e-3).unwrap();
        }
        let mut xb = xa.clone();
        a.step(&mut xa, 1777.0, &[0.2], 1e-3).unwrap();
        b.step(&mut xb, 1777.0, &[0.2], 1e-3).unwrap();
        assert_eq!(xa.as_slice(), xb.as_slice());
    }

    #[test]
    fn refuses_bad_step_size() {
        let mut p = ZohPropagator::new(&toy(), 0.0, 1.0, ZohTolerance::default()).unwrap();
        let mut x = DVector::zeros(3);
        assert!(p.step(&mut x, 0.0, &[0.0], 0.0).is_err());
        assert!(p.step(&mut x, 0.0, &[0.0], f64::NAN).is_err());
    }
}
