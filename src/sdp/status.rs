//! The final status of an SDP solve, as reported by the solver adapter and carried by
//! [`crate::Error::Solver`].

/// Final solver status (Clarabel's, without the unsolved/callback cases).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SdpStatus {
    /// Solved to the requested tolerances.
    Solved,
    /// Solved to Clarabel's reduced tolerances only; a solution is returned (docs/synthesis.md §9).
    AlmostSolved,
    /// Certificate of primal infeasibility found.
    PrimalInfeasible,
    /// Certificate of dual infeasibility found.
    DualInfeasible,
    /// Primal infeasible to reduced tolerances.
    AlmostPrimalInfeasible,
    /// Dual infeasible to reduced tolerances.
    AlmostDualInfeasible,
    /// Iteration limit reached (`SdpSettings::max_iter`).
    MaxIterations,
    /// Time limit reached.
    MaxTime,
    /// Numerical failure in the solver (triggers the re-solve without equilibration,
    /// docs/synthesis.md §9).
    NumericalError,
    /// The solver stopped for lack of progress.
    InsufficientProgress,
    /// Any other Clarabel status.
    Other,
}

impl SdpStatus {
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
