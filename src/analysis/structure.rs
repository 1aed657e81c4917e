//! Block structures for the structured singular value.
//!
//! A structure describes the set
//!
//! ```text
//! Delta = { diag(delta_1 I_k1, ..., delta_r I_kr (real), phi_1 I_l1, ... (complex), Delta_1, ... (full)) }
//! ```
//!
//! in the order the blocks are given (any order and any mix is allowed). The matrix `M` under
//! analysis is `n_z x n_w` (outputs `z` by inputs `w`); the loop closes as `w = Delta z`, so
//! `Delta` is `n_w x n_z` and the test is `det(I - Delta M) = 0`. Each block owns a contiguous
//! range of rows of `M` (its `z` channels) and a contiguous range of columns (its `w`
//! channels):
//!
//! | block | rows of `M` | columns of `M` | its part of `Delta` |
//! |---|---|---|---|
//! | [`Block::RepeatedReal`] `{ size: k }` | k | k | `delta I_k`, `delta` real |
//! | [`Block::RepeatedComplex`] `{ size: k }` | k | k | `delta I_k`, `delta` complex |
//! | [`Block::FullComplex`] `{ rows: p, cols: q }` | p | q | a full complex `q x p` matrix |
//!
//! so a full block is given by the shape of ITS PART OF `M` (`p` outputs, `q` inputs). The
//! robust-performance block of docs/analysis.md §2 (`w_perf = [d, n1, n2]` of size 3, `z_perf = [e_p, e_k]`
//! of size 2) is `Block::FullComplex { rows: 2, cols: 3 }`.
//!
//! ## Zero padding
//!
//! The D-G upper bound is written for a square `M`. [`BlockStructure::pad`] embeds `M` into an
//! `n x n` matrix, `n = sum_j m_j` with `m_j = max(p_j, q_j)` for a full block and `k` for a
//! scalar block, by adding zero rows/columns inside each non-square full block. This changes
//! neither mu (the padded rows of `M` are zero, so only the original `q x p` corner of a padded
//! `m x m` full block enters `det(I - Delta M)`, and every `q x p` block of norm <= 1 is such a
//! corner) nor the D-G upper bound (a full block's scaling is `d_j I` on both its `z` and `w`
//! sides, which is exactly `d_j I_m` on the padded block). It is the same as using separate
//! scalings `D_z = diag(.., d_j I_p, ..)`, `D_w = diag(.., d_j I_q, ..)` in
//! `M* D_z M + j(G M - M* G) - beta^2 D_w <= 0`.

use crate::error::{Error, Result};
use crate::lti::CMatrix;
use nalgebra::Complex;

/// One uncertainty block. Sizes are the block's share of the rows/columns of `M`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Block {
    /// `delta I_size` with `delta` real (e.g. a parameter appearing `size` times).
    RepeatedReal {
        /// Number of repetitions of delta.
        size: usize,
    },
    /// `delta I_size` with `delta` complex. `size = 1` is a scalar complex block.
    RepeatedComplex {
        /// Number of repetitions of delta.
        size: usize,
    },
    /// A full complex block: `rows` outputs `z` and `cols` inputs `w` of `M` (so the block of
    /// `Delta` is `cols x rows`). Need not be square.
    FullComplex {
        /// Outputs z of M the block sees.
        rows: usize,
        /// Inputs w of M the block drives.
        cols: usize,
    },
}

impl Block {
    /// A repeated real scalar `delta I_k`.
    pub fn real(k: usize) -> Self {
        Block::RepeatedReal { size: k }
    }
    /// A repeated complex scalar `delta I_k`.
    pub fn complex(k: usize) -> Self {
        Block::RepeatedComplex { size: k }
    }
    /// A full complex block over `rows` outputs and `cols` inputs of `M`.
    pub fn full(rows: usize, cols: usize) -> Self {
        Block::FullComplex { rows, cols }
    }
    /// Rows of `M` (outputs `z`) owned by the block.
    pub fn rows(&self) -> usize {
        match *self {
            Block::RepeatedReal { size } | Block::RepeatedComplex { size } => size,
            Block::FullComplex { rows, .. } => rows,
        }
    }
    /// Columns of `M` (inputs `w`) owned by the block.
    pub fn cols(&self) -> usize {
        match *self {
            Block::RepeatedReal { size } | Block::RepeatedComplex { size } => size,
            Block::FullComplex { cols, .. } => cols,
        }
    }
    /// Size of the block in the zero-padded square problem.
    pub fn padded(&self) -> usize {
        self.rows().max(self.cols())
    }
    /// Whether the block is a real scalar.
    pub fn is_real(&self) -> bool {
        matches!(self, Block::RepeatedReal { .. })
    }
    /// Whether the block is a repeated scalar (real or complex): its D scaling is a full
    /// Hermitian block.
    pub fn is_scalar(&self) -> bool {
        !matches!(self, Block::FullComplex { .. })
    }
    fn describe(&self) -> String {
        match *self {
            Block::RepeatedReal { size } => format!("real scalar x I_{size}"),
            Block::RepeatedComplex { size } => format!("complex scalar x I_{size}"),
            Block::FullComplex { rows, cols } => format!("full complex {rows}x{cols}"),
        }
    }
}

/// A validated block structure with its row, column and padded offsets.
#[derive(Debug, Clone, PartialEq)]
pub struct BlockStructure {
    blocks: Vec<Block>,
    row_off: Vec<usize>,
    col_off: Vec<usize>,
    pad_off: Vec<usize>,
    n_rows: usize,
    n_cols: usize,
    n_pad: usize,
}

impl BlockStructure {
    /// Validate a list of blocks: at least one block, every size >= 1.
    pub fn new(blocks: Vec<Block>) -> Result<Self> {
        if blocks.is_empty() {
            return Err(Error::invalid(
                "block structure",
                "no blocks given (at least one is needed)",
            ));
        }
        let (mut r, mut c, mut p) = (0, 0, 0);
        let (mut row_off, mut col_off, mut pad_off) = (vec![], vec![], vec![]);
        for (j, b) in blocks.iter().enumerate() {
            let bad = match *b {
                Block::RepeatedReal { size } | Block::RepeatedComplex { size } => size == 0,
                Block::FullComplex { rows, cols } => rows == 0 || cols == 0,
            };
            if bad {
                return Err(Error::invalid(
                    format!("block {j} ({})", b.describe()),
                    "sizes must be at least 1",
                ));
            }
            row_off.push(r);
            col_off.push(c);
            pad_off.push(p);
            r += b.rows();
            c += b.cols();
            p += b.padded();
        }
        Ok(BlockStructure {
            blocks,
            row_off,
            col_off,
            pad_off,
            n_rows: r,
            n_cols: c,
            n_pad: p,
        })
    }
    /// The blocks, in order.
    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }
    /// Rows of `M` the structure expects (`n_z`).
    pub fn rows(&self) -> usize {
        self.n_rows
    }
    /// Columns of `M` the structure expects (`n_w`).
    pub fn cols(&self) -> usize {
        self.n_cols
    }
    /// Size of the zero-padded square problem.
    pub fn padded_size(&self) -> usize {
        self.n_pad
    }
    /// Whether any block is real.
    pub fn has_real(&self) -> bool {
        self.blocks.iter().any(|b| b.is_real())
    }
    /// Whether any block is complex (repeated or full).
    pub fn has_complex(&self) -> bool {
        self.blocks.iter().any(|b| !b.is_real())
    }
    /// First row of block `j` in `M`.
    pub fn row_offset(&self, j: usize) -> usize {
        self.row_off[j]
    }
    /// First column of block `j` in `M`.
    pub fn col_offset(&self, j: usize) -> usize {
        self.col_off[j]
    }
    /// First row/column of block `j` in the padded square problem.
    pub fn padded_offset(&self, j: usize) -> usize {
        self.pad_off[j]
    }

    /// Refuse a matrix whose shape does not match or that has NaN/Inf entries; `field` names
    /// it in the error.
    pub fn check_matrix(&self, field: &str, m: &CMatrix) -> Result<()> {
        if m.nrows() != self.n_rows || m.ncols() != self.n_cols {
            return Err(Error::dimension(
                field,
                format!(
                    "{}x{} (rows = sum of block rows, cols = sum of block cols)",
                    self.n_rows, self.n_cols
                ),
                format!("{}x{}", m.nrows(), m.ncols()),
            ));
        }
        for j in 0..m.ncols() {
            for i in 0..m.nrows() {
                let v = m[(i, j)];
                if !(v.re.is_finite() && v.im.is_finite()) {
                    return Err(Error::NonFinite {
                        field: field.to_string(),
                        detail: format!("entry ({i}, {j}) = {v}"),
                    });
                }
            }
        }
        Ok(())
    }

    /// Zero-pad `M` (`n_z x n_w`) to the square `n x n` problem (module docs). The caller has
    /// checked the shape.
    pub fn pad(&self, m: &CMatrix) -> CMatrix {
        let n = self.n_pad;
        let mut out = CMatrix::zeros(n, n);
        for (i, bi) in self.blocks.iter().enumerate() {
            for (j, bj) in self.blocks.iter().enumerate() {
                for r in 0..bi.rows() {
                    for c in 0..bj.cols() {
                        out[(self.pad_off[i] + r, self.pad_off[j] + c)] =
                            m[(self.row_off[i] + r, self.col_off[j] + c)];
                    }
                }
            }
        }
        out
    }

    /// Map a padded `n x n` perturbation (block diagonal in the padded coordinates) back to
    /// the `n_w x n_z` perturbation of the original `M` (the `q x p` corner of each block).
    pub fn unpad_delta(&self, dp: &CMatrix) -> CMatrix {
        let mut out = CMatrix::zeros(self.n_cols, self.n_rows);
        for (j, b) in self.blocks.iter().enumerate() {
            for r in 0..b.cols() {
                for c in 0..b.rows() {
                    out[(self.col_off[j] + r, self.row_off[j] + c)] =
                        dp[(self.pad_off[j] + r, self.pad_off[j] + c)];
                }
            }
        }
        out
    }

    /// Inverse of [`BlockStructure::unpad_delta`]: embed an `n_w x n_z` perturbation into the
    /// padded `n x n` coordinates (zeros in the padding).
    pub fn pad_delta(&self, d: &CMatrix) -> CMatrix {
        let n = self.n_pad;
        let mut out = CMatrix::zeros(n, n);
        for (j, b) in self.blocks.iter().enumerate() {
            for r in 0..b.cols() {
                for c in 0..b.rows() {
                    out[(self.pad_off[j] + r, self.pad_off[j] + c)] =
                        d[(self.col_off[j] + r, self.row_off[j] + c)];
                }
            }
        }
        out
    }

    /// Check that an `n_w x n_z` matrix lies in the structure (zero off the blocks, real
    /// scalar / complex scalar multiples of the identity on scalar blocks) to a relative
    /// tolerance, and return its norm `max_j ||Delta_j||`.
    pub fn structured_norm(&self, delta: &CMatrix, tol: f64) -> Result<f64> {
        if delta.nrows() != self.n_cols || delta.ncols() != self.n_rows {
            return Err(Error::dimension(
                "Delta",
                format!("{}x{}", self.n_cols, self.n_rows),
                format!("{}x{}", delta.nrows(), delta.ncols()),
            ));
        }
        let scale = delta
            .iter()
            .map(|v| v.norm())
            .fold(0.0, f64::max)
            .max(1e-300);
        let mut norm: f64 = 0.0;
        for i in 0..self.n_cols {
            for k in 0..self.n_rows {
                let inside = self.blocks.iter().enumerate().any(|(j, b)| {
                    i >= self.col_off[j]
                        && i < self.col_off[j] + b.cols()
                        && k >= self.row_off[j]
                        && k < self.row_off[j] + b.rows()
                });
                if !inside && delta[(i, k)].norm() > tol * scale {
                    return Err(Error::invalid(
                        "Delta",
                        format!("entry ({i}, {k}) is off the block diagonal"),
                    ));
                }
            }
        }
        for (j, b) in self.blocks.iter().enumerate() {
            let blk = delta
                .view((self.col_off[j], self.row_off[j]), (b.cols(), b.rows()))
                .into_owned();
            if b.is_scalar() {
                let d0 = blk[(0, 0)];
                for r in 0..b.rows() {
                    for c in 0..b.rows() {
                        let want = if r == c { d0 } else { Complex::new(0.0, 0.0) };
                        if (blk[(r, c)] - want).norm() > tol * scale {
                            return Err(Error::invalid(
                                format!("Delta block {j} ({})", b.describe()),
                                "not a multiple of the identity",
                            ));
                        }
                    }
                }
                if b.is_real() && d0.im.abs() > tol * scale {
                    return Err(Error::invalid(
                        format!("Delta block {j} ({})", b.describe()),
                        "real block with a complex value",
                    ));
                }
                norm = norm.max(d0.norm());
            } else {
                let s = blk.svd(false, false).singular_values;
                norm = norm.max(s.iter().copied().fold(0.0, f64::max));
            }
        }
        Ok(norm)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_and_padding() {
        let s = BlockStructure::new(vec![Block::real(2), Block::complex(1), Block::full(2, 3)])
            .unwrap();
        assert_eq!((s.rows(), s.cols(), s.padded_size()), (5, 6, 6));
        let m = CMatrix::from_fn(5, 6, |i, j| Complex::new((10 * i + j) as f64, 0.0));
        let p = s.pad(&m);
        assert_eq!(p[(3, 3)].re, 33.0);
        assert_eq!(p[(5, 5)].re, 0.0); // padded row
        assert_eq!(p[(4, 5)].re, 45.0);
        assert_eq!(p[(0, 5)].re, 5.0);
    }

    #[test]
    fn refuses_bad_sizes() {
        assert!(BlockStructure::new(vec![]).is_err());
        let e = BlockStructure::new(vec![Block::real(1), Block::full(0, 2)]).unwrap_err();
        assert!(e.to_string().contains("block 1"), "{e}");
        let s = BlockStructure::new(vec![Block::complex(2)]).unwrap();
        assert!(s.check_matrix("M", &CMatrix::zeros(2, 3)).is_err());
    }
}
