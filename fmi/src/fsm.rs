//! The co-simulation state machines of FMI 2.0 (standard, section 4.2.4) and FMI 3.0
//! (standard, section 4.2, without event mode, clocks or configuration mode) as data: which
//! call is allowed in which state. Pure and safe; the boundary asks [`allowed`] before doing
//! anything. The states are shared: FMI 3's Step Mode is FMI 2's StepComplete (one code in
//! saved states), StepFailed exists only in FMI 2 (docs/fmu.md §4).

use hyperlpv::fmu::Phase;

/// Which FMI version an instance speaks (chosen by the instantiate function that made it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Version {
    /// FMI 2.0 (`fmi2*` functions).
    Fmi2,
    /// FMI 3.0 (`fmi3*` functions).
    Fmi3,
}

impl Version {
    /// Prefix of the C functions, e.g. `fmi2`.
    pub fn prefix(self) -> &'static str {
        match self {
            Version::Fmi2 => "fmi2",
            Version::Fmi3 => "fmi3",
        }
    }
    /// The C name of an operation, e.g. `DoStep` -> `fmi3DoStep`.
    pub fn call_name(self, op: &str) -> String {
        format!("{}{op}", self.prefix())
    }
    /// Whether `state` exists in this version's state machine.
    pub fn has_state(self, state: State) -> bool {
        !(self == Version::Fmi3 && state == State::StepFailed)
    }
}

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
    /// Name as used in log messages, in the words of `version`'s standard.
    pub fn name(self, version: Version) -> &'static str {
        match self {
            State::StepComplete if version == Version::Fmi3 => "StepMode",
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
    /// fmi3GetFMUState (FMI 2: the same as [`Call::FmuState`]).
    GetFmuState,
    /// The other saved-state functions.
    FmuState,
    DirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
}

/// Whether `call` is allowed in `state` of `version`'s state machine.
pub fn allowed(version: Version, call: Call, state: State) -> bool {
    match version {
        Version::Fmi2 => allowed_fmi2(call, state),
        Version::Fmi3 => allowed_fmi3(call, state),
    }
}

/// FMI 3.0 co-simulation without event mode (eventModeUsed is refused at instantiation),
/// clocks or structural parameters: Instantiated, InitializationMode, StepMode, Terminated;
/// after a failed computation the Error state of FMI 3.0 section 2.2.3, where only
/// fmi3SetFMUState (and the other saved-state functions except fmi3GetFMUState, which "must
/// not be called"), fmi3Reset, fmi3FreeInstance and fmi3SetDebugLogging are accepted.
fn allowed_fmi3(call: Call, state: State) -> bool {
    use State::*;
    match call {
        Call::SetDebugLogging => state != Fatal,
        Call::FreeInstance => true,
        Call::EnterInitializationMode => state == Instantiated,
        Call::ExitInitializationMode => state == InitializationMode,
        Call::Terminate => state == StepComplete,
        Call::Reset => state != Fatal,
        Call::Get => matches!(state, InitializationMode | StepComplete | Terminated),
        Call::Set => matches!(state, Instantiated | InitializationMode | StepComplete),
        Call::GetFmuState => !matches!(state, Error | Fatal),
        Call::FmuState => state != Fatal,
        Call::DoStep => state == StepComplete,
        // not part of FMI 3.0 (or not supported: those exports refuse with a reason)
        Call::SetupExperiment
        | Call::DirectionalDerivative
        | Call::SetRealInputDerivatives
        | Call::GetRealOutputDerivatives
        | Call::CancelStep
        | Call::GetStatus => false,
    }
}

/// FMI 2.0 CS state table; StepInProgress and StepCanceled never occur: this FMU is
/// synchronous.
fn allowed_fmi2(call: Call, state: State) -> bool {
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
        Call::FmuState | Call::GetFmuState => state != Fatal,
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
        for v in [Version::Fmi2, Version::Fmi3] {
            let allowed = |c, s| allowed(v, c, s);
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
            assert!(allowed(Call::FmuState, State::Error));
        }
        // the differences
        assert!(allowed(Version::Fmi2, Call::Get, State::Error));
        assert!(!allowed(Version::Fmi3, Call::Get, State::Error));
        assert!(allowed(Version::Fmi2, Call::GetFmuState, State::Error));
        assert!(!allowed(Version::Fmi3, Call::GetFmuState, State::Error));
        assert!(!allowed(
            Version::Fmi3,
            Call::SetupExperiment,
            State::Instantiated
        ));
        assert_eq!(State::StepComplete.name(Version::Fmi3), "StepMode");
        assert_eq!(State::StepComplete.name(Version::Fmi2), "StepComplete");
        assert!(!Version::Fmi3.has_state(State::StepFailed));
        assert_eq!(phase(State::StepComplete), Phase::Simulation);
        assert_eq!(phase(State::InitializationMode), Phase::Configuration);
        for c in 0..7 {
            let s = State::from_code(c).unwrap();
            assert_eq!(s.code(), c);
        }
        assert!(State::from_code(7).is_none());
    }
}
