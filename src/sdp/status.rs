//! The final status of an SDP solve, as reported by the solver adapter and carried by
//! [`crate::Error::Solver`].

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
