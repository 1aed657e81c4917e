//! The framework's status codes, independent of the FMI version: the instance, the saved
//! states and the logger speak these; each boundary converts them into its own C enum
//! (`fmi2Status`, `fmi3Status`) only where a value crosses the C ABI (docs/fmu.md §4).

/// Outcome of a call (the five codes FMI 2 and FMI 3 share; fmi2Pending never occurs:
/// steps are synchronous).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    /// The call succeeded.
    OK,
    /// Succeeded, with something worth a warning.
    Warning,
    /// A value was refused and not applied (out of range or non-finite).
    Discard,
    /// Refused request or failed computation.
    Error,
    /// The instance is unusable (a caught panic).
    Fatal,
}

impl From<Status> for crate::types::fmi2Status {
    fn from(s: Status) -> Self {
        use crate::types::fmi2Status::*;
        match s {
            Status::OK => fmi2OK,
            Status::Warning => fmi2Warning,
            Status::Discard => fmi2Discard,
            Status::Error => fmi2Error,
            Status::Fatal => fmi2Fatal,
        }
    }
}

impl From<Status> for crate::fmi3::types::fmi3Status {
    fn from(s: Status) -> Self {
        use crate::fmi3::types::fmi3Status::*;
        match s {
            Status::OK => fmi3OK,
            Status::Warning => fmi3Warning,
            Status::Discard => fmi3Discard,
            Status::Error => fmi3Error,
            Status::Fatal => fmi3Fatal,
        }
    }
}
