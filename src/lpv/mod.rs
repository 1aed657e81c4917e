//! Linear parameter-varying (LPV) models whose state-space matrices are affine in a vector of
//! scheduling parameters theta in a box (seed eq. 2: `A(theta) = A_0 + sum_k theta_k A_k`).
//!
//! - [`ParameterBox`]: names and bounds of the scheduling parameters, its 2^n vertices and
//!   the multilinear (box) interpolation weights used to schedule vertex controllers;
//! - [`AffineSs`]: the affine parameter-dependent system, evaluation, vertices;
//! - [`VertexSystem`]: the polytopic (vertex) form, one system per box corner, with an
//!   optional [`Channels`] partition for generalized plants (`vertex`);
//! - [`lft`]: the LFT form `P(theta) = F_l(P_hat, Theta)` of the seed's Fig. 1;
//! - [`modal`]: the modal (r, i) route with fitting from a (T, omega, zeta) table;
//! - [`second_order`]: the M, C, K(theta) route with unsteady aerodynamics.

pub mod lft;
pub mod modal;
pub mod second_order;
pub mod vertex;

use nalgebra::DMatrix;

use crate::error::{check_finite, Error, Result};
use crate::lti::StateSpace;

pub use lft::LftForm;
pub use modal::{ModalLpv, ModalRow};
pub use second_order::SecondOrderLpv;
pub use vertex::{Channels, VertexSystem};

/// Names and bounds of the scheduling parameters: theta_k in [lower_k, upper_k].
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterBox {
    names: Vec<String>,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl ParameterBox {
    /// Build a box; refuses a mismatch of lengths, non-finite bounds and lower > upper,
    /// naming the parameter.
    pub fn new(names: Vec<String>, lower: Vec<f64>, upper: Vec<f64>) -> Result<Self> {
        if lower.len() != names.len() {
            return Err(Error::dimension(
                "parameter lower bounds",
                names.len(),
                lower.len(),
            ));
        }
        if upper.len() != names.len() {
            return Err(Error::dimension(
                "parameter upper bounds",
                names.len(),
                upper.len(),
            ));
        }
        for k in 0..names.len() {
            let (lo, hi) = (lower[k], upper[k]);
            if !lo.is_finite() || !hi.is_finite() {
                return Err(Error::NonFinite {
                    field: format!("bounds of parameter '{}'", names[k]),
                    detail: format!("[{lo}, {hi}]"),
                });
            }
            if lo > hi {
                return Err(Error::invalid(
                    format!("bounds of parameter '{}'", names[k]),
                    format!("empty box: lower {lo} > upper {hi}"),
                ));
            }
        }
        Ok(ParameterBox {
            names,
            lower,
            upper,
        })
    }

    /// From `[lower, upper]` pairs.
    pub fn from_bounds(names: Vec<String>, bounds: &[[f64; 2]]) -> Result<Self> {
        Self::new(
            names,
            bounds.iter().map(|b| b[0]).collect(),
            bounds.iter().map(|b| b[1]).collect(),
        )
    }

    /// Unnamed parameters `theta_1, theta_2, ...` from `[lower, upper]` pairs.
    pub fn unnamed(bounds: &[[f64; 2]]) -> Result<Self> {
        let names = (1..=bounds.len()).map(|k| format!("theta_{k}")).collect();
        Self::from_bounds(names, bounds)
    }

    /// The `[lower, upper]` pairs.
    pub fn bounds(&self) -> Vec<[f64; 2]> {
        self.lower
            .iter()
            .zip(&self.upper)
            .map(|(&l, &u)| [l, u])
            .collect()
    }

    /// Refuse a box without parameters or with a parameter of zero width (what a polytopic
    /// synthesis needs), naming the parameter.
    pub fn require_proper(&self) -> Result<()> {
        if self.is_empty() {
            return Err(Error::invalid("parameter box", "no parameters (empty box)"));
        }
        for k in 0..self.len() {
            if self.lower[k] >= self.upper[k] {
                return Err(Error::invalid(
                    format!("parameter box '{}'", self.names[k]),
                    format!(
                        "need lower < upper, got [{}, {}]",
                        self.lower[k], self.upper[k]
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Corner `j` (bit `k` of `j` selects the upper bound of parameter `k`).
    pub fn vertex(&self, j: usize) -> Vec<f64> {
        (0..self.len())
            .map(|k| {
                if j >> k & 1 == 1 {
                    self.upper[k]
                } else {
                    self.lower[k]
                }
            })
            .collect()
    }

    /// A one-parameter box.
    pub fn single(name: &str, lower: f64, upper: f64) -> Result<Self> {
        Self::new(vec![name.to_string()], vec![lower], vec![upper])
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        self.names.len()
    }
    /// Whether the box has no parameters (an LTI model).
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }
    /// Parameter names.
    pub fn names(&self) -> &[String] {
        &self.names
    }
    /// Lower bounds.
    pub fn lower(&self) -> &[f64] {
        &self.lower
    }
    /// Upper bounds.
    pub fn upper(&self) -> &[f64] {
        &self.upper
    }

    /// The 2^n corners. Vertex `j` takes the upper bound of parameter k when bit k of j is set,
    /// so for one parameter the vertices are [lower, upper].
    pub fn vertices(&self) -> Vec<Vec<f64>> {
        (0..1usize << self.len()).map(|j| self.vertex(j)).collect()
    }

    /// Refuse theta of the wrong length, non-finite or outside the box (naming the parameter).
    pub fn check(&self, theta: &[f64]) -> Result<()> {
        if theta.len() != self.len() {
            return Err(Error::dimension("theta", self.len(), theta.len()));
        }
        for (k, &t) in theta.iter().enumerate() {
            if !t.is_finite() || t < self.lower[k] || t > self.upper[k] {
                return Err(Error::invalid(
                    format!("parameter '{}'", self.names[k]),
                    format!("{t} outside [{}, {}]", self.lower[k], self.upper[k]),
                ));
            }
        }
        Ok(())
    }

    /// Multilinear (box) interpolation weights of the vertices at theta: weight of vertex j is
    /// prod_k (s_k if bit k set else 1 - s_k), s_k = (theta_k - lower_k)/(upper_k - lower_k).
    /// Non-negative, summing to 1; for one parameter, the affine interpolation.
    pub fn vertex_weights(&self, theta: &[f64]) -> Result<Vec<f64>> {
        self.check(theta)?;
        let s: Vec<f64> = (0..self.len())
            .map(|k| {
                let w = self.upper[k] - self.lower[k];
                if w > 0.0 {
                    (theta[k] - self.lower[k]) / w
                } else {
                    0.0
                }
            })
            .collect();
        Ok(multilinear_weights(&s))
    }
}

/// Multilinear weights of the `2^n` corners of the unit box at normalized coordinates `s`
/// (`s_k` in [0, 1]): corner `j` gets `prod_k (s_k if bit k of j is set else 1 - s_k)`.
/// The one implementation behind every vertex interpolation (model, synthesis, analysis).
pub fn multilinear_weights(s: &[f64]) -> Vec<f64> {
    (0..1usize << s.len())
        .map(|j| {
            s.iter()
                .enumerate()
                .map(|(k, &sk)| if j >> k & 1 == 1 { sk } else { 1.0 - sk })
                .product()
        })
        .collect()
}

/// Which matrix of an affine system, for dependence queries and messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Which {
    /// The state matrix A.
    A,
    /// The input matrix B.
    B,
    /// The output matrix C.
    C,
    /// The feedthrough matrix D.
    D,
}

/// `S(theta) = S_0 + sum_k theta_k S_k` for S in {A, B, C, D} (seed eq. 2 and 3).
#[derive(Debug, Clone, PartialEq)]
pub struct AffineSs {
    /// S_0: the matrices at theta = 0.
    pub nominal: StateSpace,
    /// S_k, k = 1..n: the coefficient of theta_k (same dimensions as `nominal`).
    pub terms: Vec<StateSpace>,
    /// The scheduling parameters.
    pub parameters: ParameterBox,
}

impl AffineSs {
    /// Build and validate: one term per parameter, every term the nominal's dimensions
    /// (the error names the term, e.g. "A_1").
    pub fn new(
        nominal: StateSpace,
        terms: Vec<StateSpace>,
        parameters: ParameterBox,
    ) -> Result<Self> {
        if terms.len() != parameters.len() {
            return Err(Error::dimension(
                "affine terms",
                parameters.len(),
                terms.len(),
            ));
        }
        for (k, t) in terms.iter().enumerate() {
            for (name, m, r) in [
                ("A", &t.a, &nominal.a),
                ("B", &t.b, &nominal.b),
                ("C", &t.c, &nominal.c),
                ("D", &t.d, &nominal.d),
            ] {
                if m.shape() != r.shape() {
                    return Err(Error::dimension(
                        format!("{name}_{}", k + 1),
                        format!("{}x{}", r.nrows(), r.ncols()),
                        format!("{}x{}", m.nrows(), m.ncols()),
                    ));
                }
            }
        }
        Ok(AffineSs {
            nominal,
            terms,
            parameters,
        })
    }

    /// Build from raw matrices, checking dimensions and finiteness of each, naming them.
    #[allow(clippy::too_many_arguments)]
    pub fn from_matrices(
        a: (DMatrix<f64>, Vec<DMatrix<f64>>),
        b: (DMatrix<f64>, Vec<DMatrix<f64>>),
        c: (DMatrix<f64>, Vec<DMatrix<f64>>),
        d: (DMatrix<f64>, Vec<DMatrix<f64>>),
        parameters: ParameterBox,
    ) -> Result<Self> {
        let n = parameters.len();
        for (name, list) in [("A", &a.1), ("B", &b.1), ("C", &c.1), ("D", &d.1)] {
            if list.len() != n {
                return Err(Error::dimension(format!("{name}_k terms"), n, list.len()));
            }
            for (k, m) in list.iter().enumerate() {
                check_finite(&format!("{name}_{}", k + 1), m)?;
            }
        }
        let nominal = StateSpace::new(a.0, b.0, c.0, d.0)?;
        for (name, list, r) in [
            ("A", &a.1, &nominal.a),
            ("B", &b.1, &nominal.b),
            ("C", &c.1, &nominal.c),
            ("D", &d.1, &nominal.d),
        ] {
            for (k, m) in list.iter().enumerate() {
                if m.shape() != r.shape() {
                    return Err(Error::dimension(
                        format!("{name}_{}", k + 1),
                        format!("{}x{}", r.nrows(), r.ncols()),
                        format!("{}x{}", m.nrows(), m.ncols()),
                    ));
                }
            }
        }
        let terms = (0..n)
            .map(|k| {
                StateSpace::new(
                    a.1[k].clone(),
                    b.1[k].clone(),
                    c.1[k].clone(),
                    d.1[k].clone(),
                )
            })
            .collect::<Result<Vec<_>>>()?;
        Self::new(nominal, terms, parameters)
    }

    /// An LTI system viewed as LPV with a parameter box and zero dependence.
    pub fn constant(sys: StateSpace, parameters: ParameterBox) -> Self {
        let zero = StateSpace {
            a: DMatrix::zeros(sys.nx(), sys.nx()),
            b: DMatrix::zeros(sys.nx(), sys.nu()),
            c: DMatrix::zeros(sys.ny(), sys.nx()),
            d: DMatrix::zeros(sys.ny(), sys.nu()),
        };
        let terms = vec![zero; parameters.len()];
        AffineSs {
            nominal: sys,
            terms,
            parameters,
        }
    }

    /// Number of states.
    pub fn nx(&self) -> usize {
        self.nominal.nx()
    }
    /// Number of inputs.
    pub fn nu(&self) -> usize {
        self.nominal.nu()
    }
    /// Number of outputs.
    pub fn ny(&self) -> usize {
        self.nominal.ny()
    }

    /// The frozen system at theta (refused outside the box).
    pub fn eval(&self, theta: &[f64]) -> Result<StateSpace> {
        self.parameters.check(theta)?;
        Ok(self.eval_unchecked(theta))
    }

    /// The frozen system at theta without the box check (for extrapolation studies and LFT
    /// tests); theta must have one entry per parameter.
    pub fn eval_unchecked(&self, theta: &[f64]) -> StateSpace {
        let mut s = self.nominal.clone();
        for (t, term) in theta.iter().zip(&self.terms) {
            s.a += &term.a * *t;
            s.b += &term.b * *t;
            s.c += &term.c * *t;
            s.d += &term.d * *t;
        }
        s
    }

    /// The frozen systems at the 2^n vertices, with their parameter values.
    pub fn vertices(&self) -> Vec<(Vec<f64>, StateSpace)> {
        self.parameters
            .vertices()
            .into_iter()
            .map(|th| {
                let s = self.eval_unchecked(&th);
                (th, s)
            })
            .collect()
    }

    /// Whether matrix `which` depends on any parameter (some coefficient entry above `tol`).
    pub fn depends_on_parameters(&self, which: Which, tol: f64) -> bool {
        self.terms.iter().any(|t| {
            let m = match which {
                Which::A => &t.a,
                Which::B => &t.b,
                Which::C => &t.c,
                Which::D => &t.d,
            };
            m.iter().any(|v| v.abs() > tol)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_vertices_and_weights() {
        let b = ParameterBox::new(
            vec!["T".into(), "qbar".into()],
            vec![0.0, 500.0],
            vec![5000.0, 1500.0],
        )
        .unwrap();
        let v = b.vertices();
        assert_eq!(
            v,
            vec![
                vec![0.0, 500.0],
                vec![5000.0, 500.0],
                vec![0.0, 1500.0],
                vec![5000.0, 1500.0]
            ]
        );
        let w = b.vertex_weights(&[1250.0, 1000.0]).unwrap();
        let expect = [0.75 * 0.5, 0.25 * 0.5, 0.75 * 0.5, 0.25 * 0.5];
        for (a, e) in w.iter().zip(expect) {
            assert!((a - e).abs() < 1e-15);
        }
        // the weights reproduce theta (multilinear interpolation is exact on affine maps)
        let th: Vec<f64> = (0..2)
            .map(|k| v.iter().zip(&w).map(|(vj, wj)| vj[k] * wj).sum())
            .collect();
        assert!((th[0] - 1250.0).abs() < 1e-9 && (th[1] - 1000.0).abs() < 1e-9);
    }

    #[test]
    fn refuses_empty_box_and_outside_theta() {
        let e = ParameterBox::single("temperature", 10.0, 0.0).unwrap_err();
        assert!(
            e.to_string().contains("temperature") && e.to_string().contains("empty"),
            "{e}"
        );
        let e = ParameterBox::single("T", f64::NAN, 1.0).unwrap_err();
        assert!(matches!(e, Error::NonFinite { .. }));
        let b = ParameterBox::single("T", 0.0, 5000.0).unwrap();
        assert!(b.check(&[5001.0]).unwrap_err().to_string().contains("'T'"));
        assert!(b.check(&[f64::NAN]).is_err());
        assert!(b.check(&[1.0, 2.0]).is_err());
    }

    #[test]
    fn affine_refuses_mismatched_terms_naming_them() {
        let b = ParameterBox::single("T", 0.0, 1.0).unwrap();
        let e = AffineSs::from_matrices(
            (DMatrix::zeros(2, 2), vec![DMatrix::zeros(3, 3)]),
            (DMatrix::zeros(2, 1), vec![DMatrix::zeros(2, 1)]),
            (DMatrix::zeros(1, 2), vec![DMatrix::zeros(1, 2)]),
            (DMatrix::zeros(1, 1), vec![DMatrix::zeros(1, 1)]),
            b.clone(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("A_1"), "{e}");
        let mut bad = DMatrix::zeros(2, 1);
        bad[(0, 0)] = f64::INFINITY;
        let e = AffineSs::from_matrices(
            (DMatrix::zeros(2, 2), vec![DMatrix::zeros(2, 2)]),
            (DMatrix::zeros(2, 1), vec![bad]),
            (DMatrix::zeros(1, 2), vec![DMatrix::zeros(1, 2)]),
            (DMatrix::zeros(1, 1), vec![DMatrix::zeros(1, 1)]),
            b,
        )
        .unwrap_err();
        assert!(e.to_string().contains("B_1"), "{e}");
    }
}
