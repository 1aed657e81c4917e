//! The FMI 2.0 co-simulation state machine (standard, section 4.2.4) as data: which call is
//! allowed in which state. Pure and safe; the boundary asks [`allowed`] before doing anything.

use hyperlpv::fmu::Phase;

/// States of a co-simulation slave.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
    Fatal,
}

impl State {
    /// Name as used in log messages.
    pub fn name(self) -> &'static str {
        match self {
            State::Instantiated => "Instantiated",
            State::InitializationMode => "InitializationMode",
            State::StepComplete => "StepComplete",
            State::StepFailed => "StepFailed",
            State::Terminated => "Terminated",
            State::Error => "Error",
            State::Fatal => "Fatal",
        }
    }
    /// Code used in serialized states.
    pub fn code(self) -> u8 {
        match self {
            State::Instantiated => 0,
            State::InitializationMode => 1,
            State::StepComplete => 2,
            State::StepFailed => 3,
            State::Terminated => 4,
            State::Error => 5,
            State::Fatal => 6,
        }
    }
    /// Inverse of [`State::code`].
    pub fn from_code(c: u8) -> Option<State> {
        Some(match c {
            0 => State::Instantiated,
            1 => State::InitializationMode,
            2 => State::StepComplete,
            3 => State::StepFailed,
            4 => State::Terminated,
            5 => State::Error,
            6 => State::Fatal,
            _ => return None,
        })
    }
}

/// The calls whose admissibility depends on the state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Call {
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    Get,
    Set,
    FmuState,
    DirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
}

/// Whether `call` is allowed in `state` (FMI 2.0 CS state table; StepInProgress and
/// StepCanceled never occur: this FMU is synchronous).
pub fn allowed(call: Call, state: State) -> bool {
    use State::*;
    match call {
        Call::SetDebugLogging => state != Fatal,
        // Freeing is also accepted in Fatal, so that a host can release the memory.
        Call::FreeInstance => true,
        Call::SetupExperiment | Call::EnterInitializationMode => state == Instantiated,
        Call::ExitInitializationMode => state == InitializationMode,
        Call::Terminate => matches!(state, StepComplete | StepFailed),
        Call::Reset => state != Fatal,
        Call::Get | Call::DirectionalDerivative => {
            matches!(
                state,
                InitializationMode | StepComplete | StepFailed | Terminated | Error
            )
        }
        Call::Set | Call::SetRealInputDerivatives => {
            matches!(state, Instantiated | InitializationMode | StepComplete)
        }
        Call::FmuState => state != Fatal,
        Call::GetRealOutputDerivatives => {
            matches!(state, StepComplete | StepFailed | Terminated | Error)
        }
        Call::DoStep => state == StepComplete,
        Call::CancelStep => false,
        Call::GetStatus => matches!(state, StepComplete | StepFailed | Terminated),
    }
}

/// The model's [`Phase`] in `state`, for set calls: parameters (fixed) may change only
/// before the end of initialization (Instantiated, InitializationMode), inputs whenever a
/// set is allowed.
pub fn phase(state: State) -> Phase {
    match state {
        State::Instantiated | State::InitializationMode => Phase::Configuration,
        _ => Phase::Simulation,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_spot_checks() {
        assert!(allowed(Call::DoStep, State::StepComplete));
        assert!(!allowed(Call::DoStep, State::InitializationMode));
        assert!(!allowed(Call::DoStep, State::Terminated));
        assert!(!allowed(Call::Get, State::Instantiated));
        assert!(allowed(Call::Get, State::Terminated));
        assert!(allowed(Call::Set, State::Instantiated));
        assert!(!allowed(Call::Set, State::Terminated));
        assert!(!allowed(Call::ExitInitializationMode, State::Instantiated));
        assert!(allowed(Call::Reset, State::Error));
        assert!(!allowed(Call::Reset, State::Fatal));
        assert_eq!(phase(State::StepComplete), Phase::Simulation);
        assert_eq!(phase(State::InitializationMode), Phase::Configuration);
        for c in 0..7 {
            let s = State::from_code(c).unwrap();
            assert_eq!(s.code(), c);
        }
        assert!(State::from_code(7).is_none());
    }
}
