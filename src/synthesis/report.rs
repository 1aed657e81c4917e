//! Solver reports of the synthesis SDPs and the progress lines they log.

use super::SynthesisOptions;
use crate::error::Result;
use crate::sdp::{Sdp, SdpSolution, SdpStatus};

/// Solver report of one SDP solve.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveReport {
    /// Name of the SDP problem.
    pub problem: String,
    /// Final solver status (Solved or AlmostSolved).
    pub status: SdpStatus,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Primal residual reported by Clarabel.
    pub primal_residual: f64,
    /// Dual residual reported by Clarabel.
    pub dual_residual: f64,
    /// Clarabel's own time (setup + iterations), seconds.
    pub solve_time_s: f64,
    /// Time to assemble the sparse problem data, seconds.
    pub setup_time_s: f64,
    /// Total number of scalar variables.
    pub n_vars: usize,
    /// Total number of cone rows.
    pub n_rows: usize,
    /// Set when the first attempt failed and the reported solve is the re-solve without
    /// equilibration ([`crate::sdp::Sdp::solve`]): that attempt's status and iterations.
    pub first_attempt: Option<(SdpStatus, u32)>,
}

impl SolveReport {
    pub(crate) fn from(problem: &str, s: &SdpSolution) -> Self {
        SolveReport {
            problem: problem.to_string(),
            status: s.status,
            iterations: s.iterations,
            primal_residual: s.primal_residual,
            dual_residual: s.dual_residual,
            solve_time_s: s.solve_time_s,
            setup_time_s: s.setup_time_s,
            n_vars: s.n_vars,
            n_rows: s.n_rows,
            first_attempt: s.first_attempt,
        }
    }
}

/// The log line of a solve that needed the re-solve without equilibration, if it did.
pub(super) fn retry_note(name: &str, s: &SdpSolution) -> Option<String> {
    s.first_attempt.map(|(st, it)| {
        format!(
            "{name}: first attempt {st} after {it} iterations with Clarabel's equilibration; \
             re-solved without equilibration"
        )
    })
}

/// Solve with progress lines. Almost-solved solutions are kept and reported; the certificate
/// decides.
pub(super) fn solve_reported(
    sdp: &Sdp,
    name: &str,
    opts: &SynthesisOptions,
    log: &mut dyn FnMut(&str),
) -> Result<SdpSolution> {
    log(&format!("{name}: {} variables, solving...", sdp.n_vars()));
    let s = sdp.solve(name, &opts.sdp)?;
    if let Some(note) = retry_note(name, &s) {
        log(&note);
    }
    log(&format!(
        "{name}: {} after {} iterations, {:.2} s (primal res {:.1e}, dual res {:.1e})",
        s.status, s.iterations, s.solve_time_s, s.primal_residual, s.dual_residual
    ));
    Ok(s)
}
