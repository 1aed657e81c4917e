//! Linear systems affine in one scheduling parameter T:
//! `x' = (A0 + T A1) x + (B0 + T B1) w`, `y = (C0 + T C1) x + (D0 + T D1) w`.
//!
//! The closed loop of docs/simulation.md §2 has exactly this form: the elastic mode is affine in T, the
//! scheduled controller K(T) interpolates its vertex controllers affinely in T, and the only
//! products of T-dependent blocks with each other would come from D_K(T) times a T-dependent
//! plant output map, which does not occur (C_e, C_r and the measurement gain do not depend on T).

use nalgebra::{DMatrix, DVector};

use crate::error::{check_finite, Error, Result};

/// An affine-in-T linear system (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct AffineLinear {
    /// A0: state matrix at T = 0.
    pub a0: DMatrix<f64>,
    /// A1: T-coefficient of the state matrix (per degF).
    pub a1: DMatrix<f64>,
    /// B0: input matrix at T = 0.
    pub b0: DMatrix<f64>,
    /// B1: T-coefficient of the input matrix (per degF).
    pub b1: DMatrix<f64>,
    /// C0: output matrix at T = 0.
    pub c0: DMatrix<f64>,
    /// C1: T-coefficient of the output matrix (per degF).
    pub c1: DMatrix<f64>,
    /// D0: feedthrough at T = 0.
    pub d0: DMatrix<f64>,
    /// D1: T-coefficient of the feedthrough (per degF).
    pub d1: DMatrix<f64>,
}

impl AffineLinear {
    /// Build, checking that the shapes agree and the entries are finite (naming the matrix).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        a0: DMatrix<f64>,
        a1: DMatrix<f64>,
        b0: DMatrix<f64>,
        b1: DMatrix<f64>,
        c0: DMatrix<f64>,
        c1: DMatrix<f64>,
        d0: DMatrix<f64>,
        d1: DMatrix<f64>,
    ) -> Result<Self> {
        let n = a0.nrows();
        let m = b0.ncols();
        let p = c0.nrows();
        let want = [
            ("A0", &a0, n, n),
            ("A1", &a1, n, n),
            ("B0", &b0, n, m),
            ("B1", &b1, n, m),
            ("C0", &c0, p, n),
            ("C1", &c1, p, n),
            ("D0", &d0, p, m),
            ("D1", &d1, p, m),
        ];
        for (name, mat, r, c) in want {
            if mat.shape() != (r, c) {
                return Err(Error::dimension(
                    name,
                    format!("{r}x{c}"),
                    format!("{}x{}", mat.nrows(), mat.ncols()),
                ));
            }
            check_finite(name, mat)?;
        }
        Ok(AffineLinear {
            a0,
            a1,
            b0,
            b1,
            c0,
            c1,
            d0,
            d1,
        })
    }

    /// Number of states.
    pub fn nx(&self) -> usize {
        self.a0.nrows()
    }
    /// Number of inputs w.
    pub fn nw(&self) -> usize {
        self.b0.ncols()
    }
    /// Number of outputs y.
    pub fn ny(&self) -> usize {
        self.c0.nrows()
    }

    /// A(T).
    pub fn a(&self, t: f64) -> DMatrix<f64> {
        &self.a0 + &self.a1 * t
    }
    /// B(T).
    pub fn b(&self, t: f64) -> DMatrix<f64> {
        &self.b0 + &self.b1 * t
    }

    /// The augmented generator Z(T) = [[A(T), B(T)], [0, 0]] of size n + m, whose exponential
    /// e^{Z h} = [[Phi, Gamma], [0, I]] is the zero-order-hold step map. Returns (Z0, Z1).
    pub fn augmented(&self) -> (DMatrix<f64>, DMatrix<f64>) {
        let (n, m) = (self.nx(), self.nw());
        let mut z0 = DMatrix::zeros(n + m, n + m);
        let mut z1 = DMatrix::zeros(n + m, n + m);
        z0.view_mut((0, 0), (n, n)).copy_from(&self.a0);
        z0.view_mut((0, n), (n, m)).copy_from(&self.b0);
        z1.view_mut((0, 0), (n, n)).copy_from(&self.a1);
        z1.view_mut((0, n), (n, m)).copy_from(&self.b1);
        (z0, z1)
    }

    /// The outputs y = C(T) x + D(T) w, written into `y` (no allocation).
    pub fn output_into(&self, t: f64, x: &DVector<f64>, w: &[f64], y: &mut [f64]) {
        // Column by column over the column-major C0, C1, D0, D1 slices (vectorizable, no
        // index checks per entry); each y[i] still sums its terms in the order j = 0, 1, ...
        // then k = 0, 1, ..., so the result is the row-by-row sum bit for bit.
        let p = y.len();
        assert!(
            p == self.ny() && x.len() == self.nx() && w.len() == self.nw(),
            "output_into: shapes"
        );
        y.fill(0.0);
        let columns = |m0: &DMatrix<f64>, m1: &DMatrix<f64>, u: &[f64], y: &mut [f64]| {
            let (m0, m1) = (m0.as_slice(), m1.as_slice());
            for (j, uj) in u.iter().enumerate() {
                let (c0, c1) = (&m0[j * p..(j + 1) * p], &m1[j * p..(j + 1) * p]);
                for ((yi, a), b) in y.iter_mut().zip(c0).zip(c1) {
                    *yi += (a + t * b) * uj;
                }
            }
        };
        columns(&self.c0, &self.c1, x.as_slice(), y);
        columns(&self.d0, &self.d1, w, y);
    }

    /// Output `i` alone, `y_i = C_i(T) x + D_i(T) w`: what a host reading one output pays
    /// for (docs/simulation.md §5.1). Its terms are summed in the order of [`Self::output_into`]
    /// (j = 0, 1, ... then k = 0, 1, ...), so it equals that routine's `y[i]` bit for bit.
    pub fn output_row(&self, t: f64, x: &[f64], w: &[f64], i: usize) -> f64 {
        assert!(
            i < self.ny() && x.len() == self.nx() && w.len() == self.nw(),
            "output_row: shapes"
        );
        // Row i of the column-major matrices: entry (i, j) at i + j ny.
        let ny = self.ny();
        let (c0, c1, d0, d1) = (
            self.c0.as_slice(),
            self.c1.as_slice(),
            self.d0.as_slice(),
            self.d1.as_slice(),
        );
        let mut s = 0.0;
        for (j, xj) in x.iter().enumerate() {
            let e = i + j * ny;
            s += (c0[e] + t * c1[e]) * xj;
        }
        for (k, wk) in w.iter().enumerate() {
            let e = i + k * ny;
            s += (d0[e] + t * d1[e]) * wk;
        }
        s
    }

    /// The derivative x' = A(T) x + B(T) w (used by reference integrators in tests).
    pub fn derivative(&self, t: f64, x: &DVector<f64>, w: &[f64]) -> DVector<f64> {
        let wv = DVector::from_column_slice(w);
        self.a(t) * x + self.b(t) * wv
    }
}
