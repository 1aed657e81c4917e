//! A small LMI builder over the Clarabel interior-point solver.
//!
//! Problems have the form
//!
//! ```text
//! minimize    c' x
//! subject to  F_k(x) = F_k0 + sum_j x_j F_kj  >= m_k I   (or <= -m_k I)   for every k
//! ```
//!
//! with `x` the stacked scalar, symmetric-matrix and full-matrix variables. Each LMI becomes a
//! Clarabel PSD cone: Clarabel asks for `s = b - A x` in the cone, with `s` the upper triangle
//! of the symmetric slack stacked column by column and the off-diagonal entries scaled by
//! `sqrt(2)` (so that `<svec U, svec V> = trace(U V)`). For `F(x) >= m I` the slack is
//! `S = F(x) - m I`, so `b = svec(F_0 - m I)` and column `j` of `A` is `-svec(F_j)`; for
//! `F(x) <= -m I` the slack is `S = -F(x) - m I`. The constraint matrix is assembled directly
//! in compressed-column form from the sparse terms, never as a dense matrix. A 1 x 1 LMI
//! becomes a nonnegative-orthant row.
//!
//! Symmetric variables are indexed by `svec` position: entry `(i, j)`, `i <= j`, of an `n x n`
//! symmetric variable is scalar `offset + j (j + 1) / 2 + i`. Full `r x c` variables are
//! stored column-major: `(i, j)` is `offset + j r + i`.
//!
//! The solver status is surfaced: [`Sdp::solve`] returns the solution for `Solved` and
//! `AlmostSolved` (with [`SdpStatus`] telling which, the caller decides) and an
//! [`Error::Solver`] carrying the status, residuals and iteration count otherwise.

use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
    SupportedConeT::{NonnegativeConeT, PSDTriangleConeT},
};
use nalgebra::DMatrix;

use crate::error::{Error, Result};

/// A block of decision variables: a scalar, a symmetric `n x n` or a full `rows x cols` matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MatVar {
    /// Index of the first scalar of the block in the stacked decision vector.
    pub offset: usize,
    pub rows: usize,
    pub cols: usize,
    /// Symmetric (svec-indexed) or full (column-major).
    pub symmetric: bool,
}

impl MatVar {
    /// Number of scalars in the block.
    pub fn len(&self) -> usize {
        if self.symmetric {
            self.rows * (self.rows + 1) / 2
        } else {
            self.rows * self.cols
        }
    }
    /// Whether the block is empty (a 0 x 0 or 0-column variable).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Scalar index of entry `(i, j)`.
    pub fn index(&self, i: usize, j: usize) -> usize {
        if self.symmetric {
            let (a, b) = if i <= j { (i, j) } else { (j, i) };
            self.offset + b * (b + 1) / 2 + a
        } else {
            self.offset + j * self.rows + i
        }
    }
    /// The variable as an affine matrix expression.
    pub fn expr(&self) -> AffineMat {
        let mut terms = Vec::with_capacity(self.rows * self.cols);
        for j in 0..self.cols {
            for i in 0..self.rows {
                terms.push(Term {
                    var: self.index(i, j),
                    r: i,
                    c: j,
                    coef: 1.0,
                });
            }
        }
        AffineMat {
            rows: self.rows,
            cols: self.cols,
            constant: DMatrix::zeros(self.rows, self.cols),
            terms,
        }
    }
    /// Read the block's value from a solution vector.
    pub fn value(&self, x: &[f64]) -> DMatrix<f64> {
        DMatrix::from_fn(self.rows, self.cols, |i, j| x[self.index(i, j)])
    }
}

/// One sparse coefficient: `coef * x[var]` at entry `(r, c)`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Term {
    var: usize,
    r: usize,
    c: usize,
    coef: f64,
}

/// An affine matrix expression `F_0 + sum_j x_j F_j`, the `F_j` kept as sparse terms.
#[derive(Debug, Clone, PartialEq)]
pub struct AffineMat {
    pub rows: usize,
    pub cols: usize,
    constant: DMatrix<f64>,
    terms: Vec<Term>,
}

impl AffineMat {
    /// The zero expression of a given shape.
    pub fn zeros(rows: usize, cols: usize) -> Self {
        AffineMat {
            rows,
            cols,
            constant: DMatrix::zeros(rows, cols),
            terms: Vec::new(),
        }
    }
    /// A constant matrix.
    pub fn constant(m: &DMatrix<f64>) -> Self {
        AffineMat {
            rows: m.nrows(),
            cols: m.ncols(),
            constant: m.clone(),
            terms: Vec::new(),
        }
    }
    /// `coef * s * I_n` for a scalar variable `s`.
    pub fn scaled_identity(s: &MatVar, n: usize, coef: f64) -> Self {
        let var = s.index(0, 0);
        AffineMat {
            rows: n,
            cols: n,
            constant: DMatrix::zeros(n, n),
            terms: (0..n)
                .map(|i| Term {
                    var,
                    r: i,
                    c: i,
                    coef,
                })
                .collect(),
        }
    }
    /// `L * self`.
    pub fn lmul(&self, l: &DMatrix<f64>) -> Self {
        assert_eq!(l.ncols(), self.rows, "AffineMat::lmul shape");
        let mut terms = Vec::with_capacity(self.terms.len() * l.nrows());
        for t in &self.terms {
            for i in 0..l.nrows() {
                let v = l[(i, t.r)];
                if v != 0.0 {
                    terms.push(Term {
                        var: t.var,
                        r: i,
                        c: t.c,
                        coef: v * t.coef,
                    });
                }
            }
        }
        let mut out = AffineMat {
            rows: l.nrows(),
            cols: self.cols,
            constant: l * &self.constant,
            terms,
        };
        out.compress();
        out
    }
    /// `self * R`.
    pub fn rmul(&self, r: &DMatrix<f64>) -> Self {
        assert_eq!(r.nrows(), self.cols, "AffineMat::rmul shape");
        let mut terms = Vec::with_capacity(self.terms.len() * r.ncols());
        for t in &self.terms {
            for j in 0..r.ncols() {
                let v = r[(t.c, j)];
                if v != 0.0 {
                    terms.push(Term {
                        var: t.var,
                        r: t.r,
                        c: j,
                        coef: t.coef * v,
                    });
                }
            }
        }
        let mut out = AffineMat {
            rows: self.rows,
            cols: r.ncols(),
            constant: &self.constant * r,
            terms,
        };
        out.compress();
        out
    }
    /// `L * self * R`.
    pub fn sandwich(&self, l: &DMatrix<f64>, r: &DMatrix<f64>) -> Self {
        self.lmul(l).rmul(r)
    }
    /// The transpose.
    pub fn transpose(&self) -> Self {
        AffineMat {
            rows: self.cols,
            cols: self.rows,
            constant: self.constant.transpose(),
            terms: self
                .terms
                .iter()
                .map(|t| Term {
                    var: t.var,
                    r: t.c,
                    c: t.r,
                    coef: t.coef,
                })
                .collect(),
        }
    }
    /// `self + other`.
    pub fn add(&self, other: &AffineMat) -> Self {
        assert_eq!(
            (self.rows, self.cols),
            (other.rows, other.cols),
            "AffineMat::add shape"
        );
        let mut terms = self.terms.clone();
        terms.extend_from_slice(&other.terms);
        let mut out = AffineMat {
            rows: self.rows,
            cols: self.cols,
            constant: &self.constant + &other.constant,
            terms,
        };
        out.compress();
        out
    }
    /// `self + M` for a constant `M`.
    pub fn add_const(&self, m: &DMatrix<f64>) -> Self {
        let mut out = self.clone();
        out.constant += m;
        out
    }
    /// `f * self`.
    pub fn scale(&self, f: f64) -> Self {
        AffineMat {
            rows: self.rows,
            cols: self.cols,
            constant: &self.constant * f,
            terms: self
                .terms
                .iter()
                .map(|t| Term {
                    coef: t.coef * f,
                    ..*t
                })
                .collect(),
        }
    }
    /// `self` placed at rows `r0..`, columns `c0..` of a `rows x cols` zero expression.
    pub fn embed(&self, rows: usize, cols: usize, r0: usize, c0: usize) -> Self {
        assert!(
            r0 + self.rows <= rows && c0 + self.cols <= cols,
            "AffineMat::embed shape"
        );
        let mut constant = DMatrix::zeros(rows, cols);
        constant
            .view_mut((r0, c0), (self.rows, self.cols))
            .copy_from(&self.constant);
        AffineMat {
            rows,
            cols,
            constant,
            terms: self
                .terms
                .iter()
                .map(|t| Term {
                    r: t.r + r0,
                    c: t.c + c0,
                    ..*t
                })
                .collect(),
        }
    }
    /// `He(self) = self + self'` (square expressions).
    pub fn he(&self) -> Self {
        self.add(&self.transpose())
    }
    /// Evaluate at a decision vector.
    pub fn eval(&self, x: &[f64]) -> DMatrix<f64> {
        let mut m = self.constant.clone();
        for t in &self.terms {
            m[(t.r, t.c)] += t.coef * x[t.var];
        }
        m
    }
    /// Merge duplicate (var, r, c) terms and drop zeros; deterministic order.
    fn compress(&mut self) {
        self.terms.sort_by_key(|t| (t.var, t.c, t.r));
        let mut out: Vec<Term> = Vec::with_capacity(self.terms.len());
        for t in self.terms.drain(..) {
            match out.last_mut() {
                Some(l) if l.var == t.var && l.r == t.r && l.c == t.c => l.coef += t.coef,
                _ => out.push(t),
            }
        }
        out.retain(|t| t.coef != 0.0);
        self.terms = out;
    }
}

/// A symmetric affine matrix `F(x)` assembled from blocks; only its upper triangle is stored.
#[derive(Debug, Clone, PartialEq)]
pub struct Lmi {
    n: usize,
    constant: DMatrix<f64>,
    /// Upper-triangle terms (r <= c).
    terms: Vec<Term>,
}

impl Lmi {
    /// An `n x n` zero matrix.
    pub fn new(n: usize) -> Self {
        Lmi {
            n,
            constant: DMatrix::zeros(n, n),
            terms: Vec::new(),
        }
    }
    /// Size of the matrix.
    pub fn size(&self) -> usize {
        self.n
    }
    /// Place `m` at rows `r0..`, columns `c0..`. A diagonal placement (`r0 == c0`, square `m`)
    /// adds the symmetric part `(m + m')/2`; an off-diagonal placement (row and column ranges
    /// disjoint) adds `m` there and `m'` at the mirrored position.
    ///
    /// Returns an error when the block does not fit or straddles the diagonal.
    pub fn add(&mut self, r0: usize, c0: usize, m: &AffineMat) -> Result<()> {
        if r0 + m.rows > self.n || c0 + m.cols > self.n {
            return Err(Error::dimension(
                "Lmi block",
                format!("inside {0}x{0}", self.n),
                format!("{}x{} at ({r0}, {c0})", m.rows, m.cols),
            ));
        }
        let diag = r0 == c0 && m.rows == m.cols;
        let disjoint = r0 + m.rows <= c0 || c0 + m.cols <= r0;
        if !diag && !disjoint {
            return Err(Error::invalid(
                "Lmi block",
                format!("block at ({r0}, {c0}) straddles the diagonal"),
            ));
        }
        let mut put = |r: usize, c: usize, v: f64, var: Option<usize>| {
            let (rr, cc, w) = if diag {
                match r.cmp(&c) {
                    std::cmp::Ordering::Equal => (r, c, v),
                    std::cmp::Ordering::Less => (r, c, 0.5 * v),
                    std::cmp::Ordering::Greater => (c, r, 0.5 * v),
                }
            } else if r < c {
                (r, c, v)
            } else {
                (c, r, v)
            };
            match var {
                None => self.constant[(rr, cc)] += w,
                Some(var) => self.terms.push(Term {
                    var,
                    r: rr,
                    c: cc,
                    coef: w,
                }),
            }
        };
        for j in 0..m.cols {
            for i in 0..m.rows {
                let v = m.constant[(i, j)];
                if v != 0.0 {
                    put(r0 + i, c0 + j, v, None);
                }
            }
        }
        for t in &m.terms {
            put(r0 + t.r, c0 + t.c, t.coef, Some(t.var));
        }
        Ok(())
    }
    /// The full symmetric matrix at a decision vector.
    pub fn eval(&self, x: &[f64]) -> DMatrix<f64> {
        let mut u = DMatrix::zeros(self.n, self.n);
        for c in 0..self.n {
            for r in 0..=c {
                u[(r, c)] = self.constant[(r, c)];
            }
        }
        for t in &self.terms {
            u[(t.r, t.c)] += t.coef * x[t.var];
        }
        for c in 0..self.n {
            for r in 0..c {
                u[(c, r)] = u[(r, c)];
            }
        }
        u
    }
}

/// Direction of an LMI constraint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sense {
    /// `F(x) >= margin I`.
    Psd,
    /// `F(x) <= -margin I`.
    Nsd,
}

#[derive(Debug, Clone)]
struct Constraint {
    name: String,
    lmi: Lmi,
    sense: Sense,
    margin: f64,
}

/// Solver settings (a subset of Clarabel's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SdpSettings {
    pub max_iter: u32,
    pub tol_gap_abs: f64,
    pub tol_gap_rel: f64,
    pub tol_feas: f64,
    pub verbose: bool,
    /// Clarabel chordal decomposition of the PSD cones.
    pub chordal: bool,
    /// Clarabel's Ruiz equilibration of the problem data (first attempt; see [`Sdp::solve`]).
    pub equilibrate: bool,
}

impl Default for SdpSettings {
    fn default() -> Self {
        SdpSettings {
            max_iter: 200,
            tol_gap_abs: 1e-8,
            tol_gap_rel: 1e-8,
            tol_feas: 1e-8,
            verbose: false,
            chordal: true,
            equilibrate: true,
        }
    }
}

/// Final solver status (Clarabel's, without the unsolved/callback cases).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SdpStatus {
    Solved,
    AlmostSolved,
    PrimalInfeasible,
    DualInfeasible,
    AlmostPrimalInfeasible,
    AlmostDualInfeasible,
    MaxIterations,
    MaxTime,
    NumericalError,
    InsufficientProgress,
    Other,
}

impl SdpStatus {
    fn from_clarabel(s: SolverStatus) -> Self {
        match s {
            SolverStatus::Solved => SdpStatus::Solved,
            SolverStatus::AlmostSolved => SdpStatus::AlmostSolved,
            SolverStatus::PrimalInfeasible => SdpStatus::PrimalInfeasible,
            SolverStatus::DualInfeasible => SdpStatus::DualInfeasible,
            SolverStatus::AlmostPrimalInfeasible => SdpStatus::AlmostPrimalInfeasible,
            SolverStatus::AlmostDualInfeasible => SdpStatus::AlmostDualInfeasible,
            SolverStatus::MaxIterations => SdpStatus::MaxIterations,
            SolverStatus::MaxTime => SdpStatus::MaxTime,
            SolverStatus::NumericalError => SdpStatus::NumericalError,
            SolverStatus::InsufficientProgress => SdpStatus::InsufficientProgress,
            _ => SdpStatus::Other,
        }
    }
    /// Whether a solution vector is returned (Solved or AlmostSolved).
    pub fn has_solution(&self) -> bool {
        matches!(self, SdpStatus::Solved | SdpStatus::AlmostSolved)
    }
}

impl std::fmt::Display for SdpStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{self:?}")
    }
}

/// A solved SDP: the decision vector and the solver's report.
#[derive(Debug, Clone)]
pub struct SdpSolution {
    pub x: Vec<f64>,
    pub status: SdpStatus,
    pub objective: f64,
    pub objective_dual: f64,
    pub primal_residual: f64,
    pub dual_residual: f64,
    pub iterations: u32,
    /// Clarabel's own time (setup + iterations), seconds.
    pub solve_time_s: f64,
    /// Time to assemble the sparse problem data, seconds.
    pub setup_time_s: f64,
    /// Total number of scalar variables and cone rows.
    pub n_vars: usize,
    pub n_rows: usize,
    /// Set when this solution comes from the re-solve without equilibration: the first
    /// attempt's status and iteration count (see [`Sdp::solve`]).
    pub first_attempt: Option<(SdpStatus, u32)>,
}

impl SdpSolution {
    /// Value of a variable block.
    pub fn value(&self, v: &MatVar) -> DMatrix<f64> {
        v.value(&self.x)
    }
    /// Value of a scalar variable.
    pub fn scalar(&self, v: &MatVar) -> f64 {
        self.x[v.index(0, 0)]
    }
}

/// An SDP under construction.
#[derive(Debug, Clone, Default)]
pub struct Sdp {
    nvars: usize,
    objective: Vec<(usize, f64)>,
    constraints: Vec<Constraint>,
}

impl Sdp {
    /// An empty problem.
    pub fn new() -> Self {
        Self::default()
    }
    /// Number of scalar variables so far.
    pub fn n_vars(&self) -> usize {
        self.nvars
    }
    /// A new scalar variable.
    pub fn scalar(&mut self) -> MatVar {
        self.full(1, 1)
    }
    /// A new symmetric `n x n` variable.
    pub fn symmetric(&mut self, n: usize) -> MatVar {
        let v = MatVar {
            offset: self.nvars,
            rows: n,
            cols: n,
            symmetric: true,
        };
        self.nvars += v.len();
        v
    }
    /// A new full `rows x cols` variable.
    pub fn full(&mut self, rows: usize, cols: usize) -> MatVar {
        let v = MatVar {
            offset: self.nvars,
            rows,
            cols,
            symmetric: false,
        };
        self.nvars += v.len();
        v
    }
    /// Add `coef * s` to the (minimized) objective.
    pub fn minimize_scalar(&mut self, s: &MatVar, coef: f64) {
        self.objective.push((s.index(0, 0), coef));
    }
    /// Add `coef * trace(V)` for a symmetric variable `V`.
    pub fn minimize_trace(&mut self, v: &MatVar, coef: f64) {
        for i in 0..v.rows {
            self.objective.push((v.index(i, i), coef));
        }
    }
    /// Constrain `F(x) >= margin I` (`Sense::Psd`) or `F(x) <= -margin I` (`Sense::Nsd`).
    pub fn constrain(&mut self, name: &str, lmi: Lmi, sense: Sense, margin: f64) {
        self.constraints.push(Constraint {
            name: name.to_string(),
            lmi,
            sense,
            margin,
        });
    }
    /// Evaluate every constraint at `x` and return, per constraint, its name and the extreme
    /// eigenvalue in the constraint's direction (min eigenvalue of `F` for `Psd`, max
    /// eigenvalue for `Nsd`).
    pub fn check(&self, x: &[f64]) -> Vec<(String, f64)> {
        self.constraints
            .iter()
            .map(|c| {
                let m = c.lmi.eval(x);
                let e = m.symmetric_eigenvalues();
                let v = match c.sense {
                    Sense::Psd => e.iter().copied().fold(f64::INFINITY, f64::min),
                    Sense::Nsd => e.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                };
                (c.name.clone(), v)
            })
            .collect()
    }

    /// Assemble and solve. `problem` names the SDP in errors.
    ///
    /// If the first attempt ends in `NumericalError` with Clarabel's Ruiz equilibration on,
    /// the problem is solved once more without it, and the solution records the first
    /// attempt ([`SdpSolution::first_attempt`]). Why: the gamma minimization of the
    /// `four_state` synthesis plant stops with NumericalError at iteration 1 under Clarabel
    /// 0.11.1's equilibration, and converges without it (how the equilibration goes wrong
    /// there was not traced further). If both attempts fail, the error names both.
    ///
    /// OpenBLAS is switched to one thread first (`openblas_set_num_threads(1)`): it reads
    /// `OPENBLAS_NUM_THREADS` when the library is loaded, before `main` can set it, and a
    /// multi-threaded BLAS changes the rounding from run to run.
    pub fn solve(&self, problem: &str, settings: &SdpSettings) -> Result<SdpSolution> {
        match self.solve_once(problem, settings) {
            Err(Error::Solver {
                status,
                iterations,
                primal_residual,
                dual_residual,
                ..
            }) if settings.equilibrate && status == SdpStatus::NumericalError.to_string() => {
                let plain = SdpSettings {
                    equilibrate: false,
                    ..*settings
                };
                match self.solve_once(problem, &plain) {
                    Ok(mut s) => {
                        s.first_attempt = Some((SdpStatus::NumericalError, iterations));
                        Ok(s)
                    }
                    Err(Error::Solver {
                        status: st2,
                        primal_residual: p2,
                        dual_residual: d2,
                        iterations: i2,
                        ..
                    }) => Err(Error::Solver {
                        problem: format!(
                            "{problem} (first with equilibration: {status} after {iterations} \
                             iterations, primal residual {primal_residual:.3e}, dual residual \
                             {dual_residual:.3e}; then without equilibration)"
                        ),
                        status: st2,
                        primal_residual: p2,
                        dual_residual: d2,
                        iterations: i2,
                    }),
                    Err(e) => Err(e),
                }
            }
            other => other,
        }
    }

    fn solve_once(&self, problem: &str, settings: &SdpSettings) -> Result<SdpSolution> {
        single_threaded_blas();
        let t0 = Instant::now();
        let n = self.nvars;
        let mut q = vec![0.0; n];
        for &(i, c) in &self.objective {
            q[i] += c;
        }
        let sqrt2 = std::f64::consts::SQRT_2;
        let mut b: Vec<f64> = Vec::new();
        let mut trip: Vec<(usize, usize, f64)> = Vec::new(); // (col, row, val)
        let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
        for c in &self.constraints {
            let m = c.lmi.n;
            if m == 0 {
                continue;
            }
            let row0 = b.len();
            let sgn = match c.sense {
                Sense::Psd => 1.0,
                Sense::Nsd => -1.0,
            };
            let svec = |r: usize, cc: usize| cc * (cc + 1) / 2 + r;
            let scale = |r: usize, cc: usize| if r == cc { 1.0 } else { sqrt2 };
            if m == 1 {
                b.push(sgn * c.lmi.constant[(0, 0)] - c.margin);
                cones.push(NonnegativeConeT(1));
            } else {
                for cc in 0..m {
                    for r in 0..=cc {
                        let mut v = sgn * c.lmi.constant[(r, cc)];
                        if r == cc {
                            v -= c.margin;
                        }
                        b.push(v * scale(r, cc));
                    }
                }
                cones.push(PSDTriangleConeT(m));
            }
            for t in &c.lmi.terms {
                if t.var >= n {
                    return Err(Error::invalid(
                        problem,
                        format!("constraint {} uses an undeclared variable", c.name),
                    ));
                }
                let row = row0 + if m == 1 { 0 } else { svec(t.r, t.c) };
                trip.push((t.var, row, -sgn * t.coef * scale(t.r, t.c)));
            }
        }
        for (i, v) in b.iter().enumerate() {
            if !v.is_finite() {
                return Err(Error::NonFinite {
                    field: format!("{problem} constant"),
                    detail: format!("row {i} = {v}"),
                });
            }
        }
        trip.sort_by_key(|t| (t.0, t.1));
        let mut colptr = vec![0usize; n + 1];
        let mut rowval = Vec::with_capacity(trip.len());
        let mut nzval: Vec<f64> = Vec::with_capacity(trip.len());
        let mut last: Option<(usize, usize)> = None;
        for &(col, row, v) in &trip {
            if !v.is_finite() {
                return Err(Error::NonFinite {
                    field: format!("{problem} coefficient"),
                    detail: format!("variable {col}, row {row} = {v}"),
                });
            }
            if last == Some((col, row)) {
                *nzval.last_mut().expect("nonempty") += v;
            } else {
                rowval.push(row);
                nzval.push(v);
                colptr[col + 1] += 1;
                last = Some((col, row));
            }
        }
        for j in 0..n {
            colptr[j + 1] += colptr[j];
        }
        let m_rows = b.len();
        let a = CscMatrix::new(m_rows, n, colptr, rowval, nzval);
        let p = CscMatrix::zeros((n, n));
        let cl = DefaultSettings::<f64> {
            max_iter: settings.max_iter,
            tol_gap_abs: settings.tol_gap_abs,
            tol_gap_rel: settings.tol_gap_rel,
            tol_feas: settings.tol_feas,
            verbose: settings.verbose,
            chordal_decomposition_enable: settings.chordal,
            equilibrate_enable: settings.equilibrate,
            max_threads: 1,
            ..DefaultSettings::default()
        };
        let setup_time_s = t0.elapsed().as_secs_f64();
        // Clarabel's "auto" KKT solver: the supernodal faer factorization when clarabel is
        // built with its `faer-sparse` feature (much faster on the dense blocks PSD cones
        // create), otherwise the built-in QDLDL.
        let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, cl).map_err(|e| {
            Error::invalid(problem, format!("Clarabel refused the problem data: {e:?}"))
        })?;
        solver.solve();
        let s = &solver.solution;
        let status = SdpStatus::from_clarabel(s.status);
        if !status.has_solution() {
            return Err(Error::Solver {
                problem: problem.to_string(),
                status: status.to_string(),
                primal_residual: s.r_prim,
                dual_residual: s.r_dual,
                iterations: s.iterations,
            });
        }
        Ok(SdpSolution {
            x: s.x.clone(),
            status,
            objective: s.obj_val,
            objective_dual: s.obj_val_dual,
            primal_residual: s.r_prim,
            dual_residual: s.r_dual,
            iterations: s.iterations,
            solve_time_s: s.solve_time,
            setup_time_s,
            n_vars: n,
            n_rows: m_rows,
            first_attempt: None,
        })
    }
}

extern "C" {
    /// OpenBLAS's thread-count setter (the system OpenBLAS linked through `openblas-src`).
    fn openblas_set_num_threads(num_threads: std::os::raw::c_int);
}

/// Force single-threaded OpenBLAS once per process (bit-reproducible solves).
pub fn single_threaded_blas() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    // SAFETY: a plain setter of the linked OpenBLAS, called once, before any solve.
    ONCE.call_once(|| unsafe { openblas_set_num_threads(1) });
}

/// Symmetric part `(M + M')/2`.
pub fn sym(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

/// Smallest and largest eigenvalue of the symmetric part of `m`.
pub fn eig_range(m: &DMatrix<f64>) -> (f64, f64) {
    let e = sym(m).symmetric_eigenvalues();
    let lo = e.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = e.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn single_thread() {
        // SAFETY: tests set the same value; OpenBLAS reads it once at first use.
        unsafe { std::env::set_var("OPENBLAS_NUM_THREADS", "1") };
    }

    #[test]
    fn two_by_two_minimal_example() {
        single_thread();
        // minimize x s.t. [[x, 1], [1, 1]] >= 0: x = 1.
        let mut sdp = Sdp::new();
        let x = sdp.scalar();
        sdp.minimize_scalar(&x, 1.0);
        let mut f = Lmi::new(2);
        f.add(0, 0, &AffineMat::scaled_identity(&x, 1, 1.0))
            .unwrap();
        f.add(
            0,
            1,
            &AffineMat::constant(&DMatrix::from_element(1, 1, 1.0)),
        )
        .unwrap();
        f.add(
            1,
            1,
            &AffineMat::constant(&DMatrix::from_element(1, 1, 1.0)),
        )
        .unwrap();
        sdp.constrain("F", f, Sense::Psd, 0.0);
        let s = sdp.solve("test", &SdpSettings::default()).unwrap();
        assert_eq!(s.status, SdpStatus::Solved);
        assert!((s.scalar(&x) - 1.0).abs() < 1e-6, "{}", s.scalar(&x));
    }

    #[test]
    fn lambda_max_of_known_matrix() {
        single_thread();
        // A = Q diag(3, 1, -2) Q' with a rotation Q: min t s.t. t I - A >= 0 gives 3.
        let (c, s) = (0.6f64, 0.8f64);
        let q = DMatrix::from_row_slice(3, 3, &[c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0]);
        let a = &q
            * DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![3.0, 1.0, -2.0]))
            * q.transpose();
        let mut sdp = Sdp::new();
        let t = sdp.scalar();
        sdp.minimize_scalar(&t, 1.0);
        let mut f = Lmi::new(3);
        f.add(
            0,
            0,
            &AffineMat::scaled_identity(&t, 3, 1.0).add_const(&(-&a)),
        )
        .unwrap();
        sdp.constrain("tI - A", f, Sense::Psd, 0.0);
        let sol = sdp.solve("lambda_max", &SdpSettings::default()).unwrap();
        assert!((sol.scalar(&t) - 3.0).abs() < 1e-6);
        assert_eq!(sol.first_attempt, None);
        // Without equilibration (the fallback route of `solve`) the answer is the same.
        let plain = SdpSettings {
            equilibrate: false,
            ..SdpSettings::default()
        };
        let sol = sdp.solve("lambda_max", &plain).unwrap();
        assert!((sol.scalar(&t) - 3.0).abs() < 1e-6);
    }

    #[test]
    fn lyapunov_minimum_trace_is_the_lyapunov_solution() {
        single_thread();
        // min trace P s.t. A'P + PA + I <= 0: the minimizer is the solution of A'P + PA + I = 0.
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, 2.0, 0.0, -3.0]);
        let mut sdp = Sdp::new();
        let p = sdp.symmetric(2);
        sdp.minimize_trace(&p, 1.0);
        let mut f = Lmi::new(2);
        f.add(
            0,
            0,
            &p.expr()
                .lmul(&a.transpose())
                .he()
                .add_const(&DMatrix::identity(2, 2)),
        )
        .unwrap();
        sdp.constrain("lyap", f, Sense::Nsd, 0.0);
        let sol = sdp.solve("lyap", &SdpSettings::default()).unwrap();
        let pv = sol.value(&p);
        // Exact solution by Kronecker: (I kron A' + A' kron I) vec P = -vec I.
        let n = 2;
        let at = a.transpose();
        let mut k = DMatrix::zeros(n * n, n * n);
        for i in 0..n {
            for j in 0..n {
                for l in 0..n {
                    // (I kron A') and (A' kron I) in column-major vec
                    k[(i * n + l, i * n + j)] += at[(l, j)];
                    k[(l * n + i, j * n + i)] += at[(l, j)];
                }
            }
        }
        let rhs = -nalgebra::DVector::from_vec(vec![1.0, 0.0, 0.0, 1.0]);
        let v = k.lu().solve(&rhs).unwrap();
        for i in 0..n {
            for j in 0..n {
                assert!((pv[(i, j)] - v[j * n + i]).abs() < 1e-5, "{pv} vs {v}");
            }
        }
        // The constraint check reports max eigenvalue ~ 0 (active).
        let chk = sdp.check(&sol.x);
        assert!(chk[0].1 < 1e-6 && chk[0].1 > -1e-3, "{chk:?}");
    }

    #[test]
    fn infeasible_problem_is_an_error_with_status() {
        single_thread();
        // x >= 1 and x <= -1.
        let mut sdp = Sdp::new();
        let x = sdp.scalar();
        sdp.minimize_scalar(&x, 1.0);
        let mut f = Lmi::new(2);
        f.add(
            0,
            0,
            &AffineMat::scaled_identity(&x, 2, 1.0).add_const(&-DMatrix::identity(2, 2)),
        )
        .unwrap();
        sdp.constrain("x >= 1", f, Sense::Psd, 0.0);
        let mut g = Lmi::new(2);
        g.add(
            0,
            0,
            &AffineMat::scaled_identity(&x, 2, 1.0).add_const(&DMatrix::identity(2, 2)),
        )
        .unwrap();
        sdp.constrain("x <= -1", g, Sense::Nsd, 0.0);
        let e = sdp
            .solve("infeasible", &SdpSettings::default())
            .unwrap_err();
        match e {
            Error::Solver { status, .. } => assert!(status.contains("Infeasible"), "{status}"),
            other => panic!("unexpected {other}"),
        }
    }

    #[test]
    fn block_placement_rules() {
        let mut sdp = Sdp::new();
        let v = sdp.full(2, 1);
        let mut f = Lmi::new(3);
        // off-diagonal block at rows 0..2, col 2 and its mirror
        f.add(0, 2, &v.expr()).unwrap();
        let x = vec![1.0, 2.0];
        let m = f.eval(&x);
        assert_eq!(m[(0, 2)], 1.0);
        assert_eq!(m[(2, 1)], 2.0);
        // straddling the diagonal is refused
        assert!(f.add(0, 1, &v.expr()).is_err());
        // lower placement stores the transpose
        let mut g = Lmi::new(3);
        g.add(2, 0, &v.expr().transpose()).unwrap();
        assert_eq!(g.eval(&x), m);
    }
}
