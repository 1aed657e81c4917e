//! The SDP problem builder: variables, objective, named LMI constraints, the a-posteriori
//! constraint check, and [`Sdp::solve`] (with its one documented retry).

use nalgebra::DMatrix;

use super::clarabel::{solve_once, SdpSettings};
use super::expr::{Lmi, MatVar};
use super::status::SdpStatus;
use crate::error::{Error, Result};

/// Direction of an LMI constraint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sense {
    /// `F(x) >= margin I`.
    Psd,
    /// `F(x) <= -margin I`.
    Nsd,
}

#[derive(Debug, Clone)]
pub(super) struct Constraint {
    pub(super) name: String,
    pub(super) lmi: Lmi,
    pub(super) sense: Sense,
    pub(super) margin: f64,
}

/// A solved SDP: the decision vector and the solver's report.
#[derive(Debug, Clone)]
pub struct SdpSolution {
    /// The stacked decision vector.
    pub x: Vec<f64>,
    /// Final solver status (Solved or AlmostSolved).
    pub status: SdpStatus,
    /// Primal objective value c'x (minimized).
    pub objective: f64,
    /// Dual objective value.
    pub objective_dual: f64,
    /// Primal residual reported by Clarabel.
    pub primal_residual: f64,
    /// Dual residual reported by Clarabel.
    pub dual_residual: f64,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Clarabel's own time (setup + iterations), seconds.
    pub solve_time_s: f64,
    /// Time to assemble the sparse problem data, seconds.
    pub setup_time_s: f64,
    /// Total number of scalar variables and cone rows.
    pub n_vars: usize,
    /// Total number of cone rows.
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
    pub(super) nvars: usize,
    pub(super) objective: Vec<(usize, f64)>,
    pub(super) constraints: Vec<Constraint>,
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
        match solve_once(self, problem, settings) {
            Err(Error::Solver {
                status,
                iterations,
                primal_residual,
                dual_residual,
                ..
            }) if settings.equilibrate && status == SdpStatus::NumericalError => {
                let plain = SdpSettings {
                    equilibrate: false,
                    ..*settings
                };
                match solve_once(self, problem, &plain) {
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
}
