//! The Clarabel adapter: assembles an [`Sdp`] into Clarabel's conic form directly in
//! compressed-column storage (the conventions are in the [`crate::sdp`] module docs), solves,
//! and maps the result to an [`SdpSolution`] or an [`Error::Solver`] carrying the status.

use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
    SupportedConeT::{NonnegativeConeT, PSDTriangleConeT},
};

use super::problem::{Sdp, SdpSolution, Sense};
use super::status::SdpStatus;
use crate::error::{Error, Result};

/// Solver settings (a subset of Clarabel's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SdpSettings {
    /// Maximum number of interior-point iterations.
    pub max_iter: u32,
    /// Absolute duality-gap tolerance.
    pub tol_gap_abs: f64,
    /// Relative duality-gap tolerance.
    pub tol_gap_rel: f64,
    /// Feasibility tolerance.
    pub tol_feas: f64,
    /// Print Clarabel's iteration log.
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

/// Clarabel's final status as an [`SdpStatus`].
fn status_from_clarabel(s: SolverStatus) -> SdpStatus {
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

pub(super) fn solve_once(sdp: &Sdp, problem: &str, settings: &SdpSettings) -> Result<SdpSolution> {
    single_threaded_blas();
    let t0 = Instant::now();
    let n = sdp.nvars;
    let mut q = vec![0.0; n];
    for &(i, c) in &sdp.objective {
        q[i] += c;
    }
    let sqrt2 = std::f64::consts::SQRT_2;
    let mut b: Vec<f64> = Vec::new();
    let mut trip: Vec<(usize, usize, f64)> = Vec::new(); // (col, row, val)
    let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
    for c in &sdp.constraints {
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
    let status = status_from_clarabel(s.status);
    if !status.has_solution() {
        return Err(Error::Solver {
            problem: problem.to_string(),
            status,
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
