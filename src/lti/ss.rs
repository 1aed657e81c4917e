//! Continuous-time state-space systems `x' = A x + B u, y = C x + D u`.

use nalgebra::{Complex, DMatrix};

use crate::error::{check_finite, Error, Result};

/// Complex matrix alias used for frequency responses.
pub type CMatrix = DMatrix<Complex<f64>>;

/// A continuous-time LTI system in state-space form. Invariants (checked by
/// [`StateSpace::new`]): A is n x n, B is n x m, C is p x n, D is p x m, all finite.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// State matrix A (n x n).
    pub a: DMatrix<f64>,
    /// Input matrix B (n x m).
    pub b: DMatrix<f64>,
    /// Output matrix C (p x n).
    pub c: DMatrix<f64>,
    /// Feedthrough matrix D (p x m).
    pub d: DMatrix<f64>,
}

impl StateSpace {
    /// Build a system, refusing mismatched dimensions and NaN/Inf entries (naming the matrix).
    pub fn new(a: DMatrix<f64>, b: DMatrix<f64>, c: DMatrix<f64>, d: DMatrix<f64>) -> Result<Self> {
        let sys = StateSpace { a, b, c, d };
        sys.validate()?;
        Ok(sys)
    }

    /// Re-check the invariants of [`StateSpace::new`] (the fields are public, so a value
    /// may have been assembled by hand). Every public routine of `lti` calls this first.
    pub fn validate(&self) -> Result<()> {
        let (a, b, c, d) = (&self.a, &self.b, &self.c, &self.d);
        let n = a.nrows();
        if a.ncols() != n {
            return Err(Error::dimension("A", format!("{n}x{n}"), shape(a)));
        }
        if b.nrows() != n {
            return Err(Error::dimension("B", format!("{n} rows"), shape(b)));
        }
        if c.ncols() != n {
            return Err(Error::dimension("C", format!("{n} columns"), shape(c)));
        }
        if d.nrows() != c.nrows() || d.ncols() != b.ncols() {
            return Err(Error::dimension(
                "D",
                format!("{}x{}", c.nrows(), b.ncols()),
                shape(d),
            ));
        }
        for (name, m) in [("A", a), ("B", b), ("C", c), ("D", d)] {
            check_finite(name, m)?;
        }
        Ok(())
    }

    /// A static gain `y = D u` (no states).
    pub fn gain(d: DMatrix<f64>) -> Result<Self> {
        let (p, m) = d.shape();
        Self::new(
            DMatrix::zeros(0, 0),
            DMatrix::zeros(0, m),
            DMatrix::zeros(p, 0),
            d,
        )
    }

    /// Number of states.
    pub fn nx(&self) -> usize {
        self.a.nrows()
    }
    /// Number of inputs.
    pub fn nu(&self) -> usize {
        self.b.ncols()
    }
    /// Number of outputs.
    pub fn ny(&self) -> usize {
        self.c.nrows()
    }

    /// Eigenvalues of A (the poles when the realization is minimal).
    /// NaN entries flag a failure (non-square or non-finite A, no convergence), so that
    /// [`Self::spectral_abscissa`] is NaN and [`Self::is_stable`] false.
    pub fn poles(&self) -> Vec<Complex<f64>> {
        let n = self.nx();
        if n == 0 {
            return Vec::new();
        }
        let nan = vec![Complex::new(f64::NAN, f64::NAN); n];
        if self.a.ncols() != n || self.a.iter().any(|v| !v.is_finite()) {
            return nan;
        }
        match nalgebra::linalg::Schur::try_new(self.a.clone(), f64::EPSILON, 1000 * (n + 10)) {
            Some(schur) => schur.complex_eigenvalues().iter().copied().collect(),
            None => nan,
        }
    }

    /// Largest real part of the poles (`-inf` for a static gain, NaN if the eigenvalues
    /// could not be computed).
    pub fn spectral_abscissa(&self) -> f64 {
        let poles = self.poles();
        if poles.iter().any(|p| p.re.is_nan()) {
            return f64::NAN;
        }
        poles.iter().map(|p| p.re).fold(f64::NEG_INFINITY, f64::max)
    }

    /// Whether every pole has a real part below `-margin`.
    pub fn is_stable(&self, margin: f64) -> bool {
        self.spectral_abscissa() < -margin
    }

    /// Transfer matrix `G(s) = C (sI - A)^-1 B + D` at a complex point `s`.
    /// Fails when `s` is (numerically) an eigenvalue of A.
    pub fn eval(&self, s: Complex<f64>) -> Result<CMatrix> {
        self.validate()?;
        if !(s.re.is_finite() && s.im.is_finite()) {
            return Err(Error::invalid(
                "s",
                format!("non-finite evaluation point {s}"),
            ));
        }
        let n = self.nx();
        let d = self.d.map(|v| Complex::new(v, 0.0));
        if n == 0 {
            return Ok(d);
        }
        let mut m: CMatrix = self.a.map(|v| Complex::new(-v, 0.0));
        for i in 0..n {
            m[(i, i)] += s;
        }
        let b = self.b.map(|v| Complex::new(v, 0.0));
        let x = m.lu().solve(&b).ok_or_else(|| {
            Error::numerical("StateSpace::eval", format!("sI - A singular at s = {s}"))
        })?;
        Ok(self.c.map(|v| Complex::new(v, 0.0)) * x + d)
    }

    /// Frequency response `G(j w)` at `w` rad/s.
    pub fn freq_response(&self, w_rad_s: f64) -> Result<CMatrix> {
        self.eval(Complex::new(0.0, w_rad_s))
    }
}

/// "rows x cols" of a matrix, for error messages.
pub fn shape<T: nalgebra::Scalar>(m: &DMatrix<T>) -> String {
    format!("{}x{}", m.nrows(), m.ncols())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_bad_dimensions_and_nan() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, -0.1]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let c = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
        let d = DMatrix::zeros(1, 1);
        assert!(StateSpace::new(a.clone(), b.clone(), c.clone(), d.clone()).is_ok());
        let e = StateSpace::new(a.clone(), DMatrix::zeros(3, 1), c.clone(), d.clone()).unwrap_err();
        assert!(e.to_string().contains('B'), "{e}");
        let mut an = a.clone();
        an[(1, 0)] = f64::NAN;
        let e = StateSpace::new(an, b, c, d).unwrap_err();
        assert!(e.to_string().contains("in A"), "{e}");
    }

    #[test]
    fn first_order_response_matches_formula() {
        // G(s) = 2 / (s + 3)
        let g = StateSpace::new(
            DMatrix::from_element(1, 1, -3.0),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 2.0),
            DMatrix::zeros(1, 1),
        )
        .unwrap();
        let w = 4.0;
        let h = g.freq_response(w).unwrap()[(0, 0)];
        let exact = Complex::new(2.0, 0.0) / Complex::new(3.0, w);
        assert!((h - exact).norm() < 1e-14);
        assert_eq!(g.poles().len(), 1);
        assert!((g.poles()[0].re + 3.0).abs() < 1e-14);
    }
}
