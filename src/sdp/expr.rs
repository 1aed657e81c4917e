//! The expressions of the LMI builder: decision-variable blocks ([`MatVar`]), affine matrix
//! expressions kept as sparse terms ([`AffineMat`]) and symmetric LMI matrices assembled from
//! blocks ([`Lmi`]). Indexing conventions are in the [`crate::sdp`] module docs.

use nalgebra::DMatrix;

use crate::error::{Error, Result};

/// A block of decision variables: a scalar, a symmetric `n x n` or a full `rows x cols` matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MatVar {
    /// Index of the first scalar of the block in the stacked decision vector.
    pub offset: usize,
    /// Number of rows (for a symmetric block also the number of columns).
    pub rows: usize,
    /// Number of columns.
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
pub(super) struct Term {
    pub(super) var: usize,
    pub(super) r: usize,
    pub(super) c: usize,
    pub(super) coef: f64,
}

/// An affine matrix expression `F_0 + sum_j x_j F_j`, the `F_j` kept as sparse terms.
#[derive(Debug, Clone, PartialEq)]
pub struct AffineMat {
    /// Number of rows of the expression.
    pub rows: usize,
    /// Number of columns of the expression.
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
    pub(super) n: usize,
    pub(super) constant: DMatrix<f64>,
    /// Upper-triangle terms (r <= c).
    pub(super) terms: Vec<Term>,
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
