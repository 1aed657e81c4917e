//! One FMU instance, in safe Rust, generic over the model: the state machine, time, logging
//! and saved states are here; variables, simulation and the model's part of a saved state
//! belong to the model ([`hyperlpv::fmu::FmuModel`]), chosen at instantiation by the GUID
//! from the registry [`hyperlpv::fmu::models::MODELS`].
//!
//! The same instance serves both FMI versions ([`Version`]): the version decides only the
//! state table, the names in messages and (in the boundary) the C types.
//!
//! Semantics fixed by docs/fmu.md §4 where the standard leaves room (FMI 2 names below;
//! FMI 3 the same with its names, see [`crate::fsm`] for its Error state):
//! - a call in a state where the standard does not allow it, a NULL pointer or an unknown
//!   value reference returns Error, logs the call, the state and the reason, and changes
//!   nothing (the instance stays in its state): the request is refused before anything is done;
//! - a FAILURE of the computation itself (the model cannot be built, a step map or the state
//!   becomes non-finite, e.g. for a step size of 1e300) returns Error, is logged, and puts
//!   the instance into the standard's Error state (section 4.2.4), where only fmi2Get*, the
//!   FMU-state functions, fmi2SetDebugLogging, fmi2Reset and fmi2FreeInstance are accepted;
//!   fmi2Reset or fmi2SetFMUstate of a state saved earlier recovers;
//! - a value outside [min, max] or non-finite returns Discard, is logged with the variable
//!   and the value, and is not applied (the other values of the same call are);
//! - fmi2DoStep accepts a currentCommunicationPoint within 1e-9 max(1, |t|) of the FMU's time
//!   and adopts the host's value; anything else is Error.

use std::path::Path;

use hyperlpv::fmu::guid::guid;
use hyperlpv::fmu::model::SetReport;
use hyperlpv::fmu::models::{by_guid, MODELS};
use hyperlpv::fmu::{FmuModel, ModelError, ModelInfo, Phase, Resources, CONTROLLER_FILE};

use crate::fsm::{allowed, phase, Call, State, Version};
use crate::log::{Category, Logger, LOG_CATEGORIES};
use crate::snapshot::Snapshot;
use crate::status::Status::{self, *};

/// Relative tolerance on the communication point.
pub const TIME_TOLERANCE: f64 = 1e-9;

/// An FMU instance.
pub struct Instance {
    version: Version,
    model: Box<dyn FmuModel>,
    guid: String,
    logger: Logger,
    logging_on: bool,
    categories: Vec<bool>,
    instantiation_logging: bool,
    state: State,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    /// The strings last returned by fmi2GetString (valid until the next one).
    strings: Vec<std::ffi::CString>,
}

impl Instance {
    /// fmi2Instantiate in safe Rust: load the controller from `resource_dir`, find the model
    /// whose GUID matches and instantiate it. Errors are returned as text for the boundary to
    /// log.
    pub fn new(
        version: Version,
        fmu_guid: &str,
        resource_dir: &Path,
        logger: Logger,
        logging_on: bool,
    ) -> Result<Instance, (Logger, String)> {
        let path = resource_dir.join(CONTROLLER_FILE);
        // a model without a controller file has none in resources/ (its GUID hashes only
        // its variable table, so any bytes match it)
        let (bytes, read_error) = match std::fs::read(&path) {
            Ok(b) => (b, None),
            Err(e) => (Vec::new(), Some(e)),
        };
        let found = by_guid(fmu_guid, &bytes);
        if let (None, Some(e)) = (found, &read_error) {
            return Err((
                logger,
                format!("cannot read the controller {}: {e}", path.display()),
            ));
        }
        let Some(info) = found else {
            let known: Vec<String> = MODELS
                .iter()
                .map(|m| format!("{} ({})", guid(m, &bytes), m.model_identifier))
                .collect();
            return Err((
                logger,
                format!(
                    "GUID mismatch: the host passed {fmu_guid}, but {} hashes to {}: wrong \
                     modelDescription.xml or a modified controller file",
                    path.display(),
                    known.join(" / ")
                ),
            ));
        };
        let res = Resources {
            controller_path: &path,
            controller_bytes: &bytes,
        };
        let model = match (info.instantiate)(&res) {
            Ok(m) => m,
            Err(e) => return Err((logger, e.message().to_string())),
        };
        Ok(Instance {
            version,
            model,
            guid: fmu_guid.to_string(),
            logger,
            logging_on,
            categories: vec![true; LOG_CATEGORIES.len()],
            instantiation_logging: logging_on,
            state: State::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            strings: Vec::new(),
        })
    }

    /// Keep `strings` alive until the next call and return pointers to them.
    pub fn hold_strings(&mut self, strings: Vec<String>) -> Vec<*const std::os::raw::c_char> {
        self.strings = strings
            .into_iter()
            .map(|s| std::ffi::CString::new(s.replace('\0', " ")).expect("NUL bytes replaced"))
            .collect();
        self.strings.iter().map(|s| s.as_ptr()).collect()
    }

    /// Which model this instance is.
    pub fn info(&self) -> &'static ModelInfo {
        self.model.info()
    }

    /// The FMI version this instance speaks.
    pub fn version(&self) -> Version {
        self.version
    }

    /// The C name of an operation in this instance's version (`DoStep` -> `fmi2DoStep`).
    pub fn call_name(&self, op: &str) -> String {
        self.version.call_name(op)
    }

    /// Name of the current state, in the words of this instance's standard.
    pub fn state_name(&self) -> &'static str {
        self.state.name(self.version)
    }

    /// Current state of the state machine.
    pub fn state(&self) -> State {
        self.state
    }

    /// Log at `status` (status messages always go to the host's logger; `logCalls` only
    /// with debug logging on).
    pub fn log(&self, status: Status, message: &str) {
        let cat = Category::of(status);
        if cat == Category::Calls && !(self.logging_on && self.categories[cat.index()]) {
            return;
        }
        self.logger.log(status, cat.name(), message);
    }

    /// Log a refusal and return `status`.
    pub fn refuse(&self, status: Status, call: &str, reason: &str) -> Status {
        self.log(
            status,
            &format!("{call}: {reason} (state {})", self.state_name()),
        );
        status
    }

    /// A failure of the computation (not a refused request): log it and enter the Error state.
    fn fail(&mut self, call: &str, reason: &str) -> Status {
        let status = self.refuse(
            Error,
            call,
            &format!(
                "{reason}; the instance enters the Error state ({} or {} recovers)",
                self.call_name("Reset"),
                self.call_name(match self.version {
                    Version::Fmi2 => "SetFMUstate",
                    Version::Fmi3 => "SetFMUState",
                })
            ),
        );
        self.state = State::Error;
        status
    }

    /// A model error: a refusal changes nothing, a failure enters the Error state.
    fn model_error(&mut self, call: &str, e: ModelError) -> Status {
        match e {
            ModelError::Refused(m) => self.refuse(Error, call, &m),
            ModelError::Failed(m) => self.fail(call, &m),
        }
    }

    /// Check that `call` is allowed now; log and return Error if not. (The call trace of
    /// `logCalls` is written by the boundary once the call has succeeded, see
    /// [`Instance::trace`]: a refused call logs only its error.)
    pub fn check(&self, call: Call, name: &str) -> Result<(), Status> {
        if allowed(self.version, call, self.state) {
            Ok(())
        } else {
            Err(self.refuse(Error, name, "not allowed in this state"))
        }
    }

    /// The `logCalls` trace of a call that returned OK, with the state it was called in
    /// and the state it left (nothing unless debug logging and `logCalls` are on).
    pub fn trace(&self, name: &str, before: State) {
        if self.logging_on && self.categories[Category::Calls.index()] {
            let (b, a) = (before.name(self.version), self.state_name());
            let text = if before == self.state {
                format!("{name} (state {b})")
            } else {
                format!("{name} (state {b} -> {a})")
            };
            self.log(OK, &text);
        }
    }

    /// Mark the instance as irrecoverably broken (a caught panic).
    pub fn set_fatal(&mut self, call: &str, what: &str) {
        self.state = State::Fatal;
        self.log(
            Fatal,
            &format!("{call}: internal failure: {what}; the instance is unusable"),
        );
    }

    /// fmi2SetDebugLogging.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Status {
        let call = self.call_name("SetDebugLogging");
        if let Err(s) = self.check(Call::SetDebugLogging, &call) {
            return s;
        }
        let mut idx = Vec::new();
        for c in categories {
            match LOG_CATEGORIES.iter().position(|(n, _)| n == c) {
                Some(k) => idx.push(k),
                None => return self.refuse(Error, &call, &format!("unknown log category '{c}'")),
            }
        }
        self.logging_on = on;
        if idx.is_empty() {
            self.categories.iter_mut().for_each(|c| *c = on);
        } else {
            for k in idx {
                self.categories[k] = on;
            }
        }
        OK
    }

    /// Refuse non-finite times or a stop time before the start time.
    fn set_times(&mut self, call: &str, start: f64, stop: Option<f64>) -> Result<(), Status> {
        if !start.is_finite() || stop.is_some_and(|t| !t.is_finite() || t < start) {
            return Err(self.refuse(
                Error,
                call,
                &format!("invalid times: startTime {start}, stopTime {stop:?}"),
            ));
        }
        self.start_time = start;
        self.time = start;
        self.stop_time = stop;
        Ok(())
    }

    /// fmi2SetupExperiment.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Status {
        let call = self.call_name("SetupExperiment");
        if let Err(s) = self.check(Call::SetupExperiment, &call) {
            return s;
        }
        match self.set_times(&call, start, stop) {
            Ok(()) => OK,
            Err(s) => s,
        }
    }

    /// fmi2EnterInitializationMode (the times came with fmi2SetupExperiment).
    pub fn enter_initialization_mode(&mut self) -> Status {
        let call = self.call_name("EnterInitializationMode");
        if let Err(s) = self.check(Call::EnterInitializationMode, &call) {
            return s;
        }
        self.enter_initialization(&call)
    }

    /// fmi3EnterInitializationMode: FMI 3 passes the experiment's times here.
    pub fn enter_initialization_mode_at(&mut self, start: f64, stop: Option<f64>) -> Status {
        let call = self.call_name("EnterInitializationMode");
        if let Err(s) = self.check(Call::EnterInitializationMode, &call) {
            return s;
        }
        if let Err(s) = self.set_times(&call, start, stop) {
            return s;
        }
        self.enter_initialization(&call)
    }

    fn enter_initialization(&mut self, call: &str) -> Status {
        if let Err(e) = self.model.enter_initialization() {
            return self.model_error(call, e);
        }
        self.state = State::InitializationMode;
        OK
    }

    /// fmi2ExitInitializationMode: the model builds what its parameters define.
    pub fn exit_initialization_mode(&mut self) -> Status {
        let call = self.call_name("ExitInitializationMode");
        if let Err(s) = self.check(Call::ExitInitializationMode, &call) {
            return s;
        }
        if let Err(e) = self.model.exit_initialization() {
            return self.fail(&call, e.message());
        }
        self.state = State::StepComplete;
        OK
    }

    /// fmi2Terminate.
    pub fn terminate(&mut self) -> Status {
        if let Err(s) = self.check(Call::Terminate, &self.call_name("Terminate")) {
            return s;
        }
        self.state = State::Terminated;
        OK
    }

    /// fmi2Reset: back to the state right after instantiation.
    pub fn reset(&mut self) -> Status {
        if let Err(s) = self.check(Call::Reset, &self.call_name("Reset")) {
            return s;
        }
        self.model.reset();
        self.state = State::Instantiated;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.logging_on = self.instantiation_logging;
        self.categories.iter_mut().for_each(|c| *c = true);
        OK
    }

    /// fmi2Get*: check the state, then [`Instance::read`].
    pub fn get(
        &mut self,
        call: &str,
        get: impl FnOnce(&mut dyn FmuModel) -> Result<(), ModelError>,
    ) -> Status {
        if let Err(s) = self.check(Call::Get, call) {
            return s;
        }
        self.read(call, get)
    }

    /// Read from the model (the state was checked by the caller): a refusal changes
    /// nothing, a failure of the computation of the outputs enters the Error state.
    pub fn read(
        &mut self,
        call: &str,
        get: impl FnOnce(&mut dyn FmuModel) -> Result<(), ModelError>,
    ) -> Status {
        match get(self.model.as_mut()) {
            Ok(()) => OK,
            Err(e) => self.model_error(call, e),
        }
    }

    /// fmi2Set*: check the state, then [`Instance::write`].
    pub fn set(
        &mut self,
        call: &str,
        set: impl FnOnce(&mut dyn FmuModel, Phase) -> Result<SetReport, ModelError>,
    ) -> Status {
        if let Err(s) = self.check(Call::Set, call) {
            return s;
        }
        self.write(call, set)
    }

    /// Write into the model (the state was checked by the caller), telling it the
    /// [`Phase`]; discarded values are logged and make the status Discard.
    pub fn write(
        &mut self,
        call: &str,
        set: impl FnOnce(&mut dyn FmuModel, Phase) -> Result<SetReport, ModelError>,
    ) -> Status {
        match set(self.model.as_mut(), phase(self.state)) {
            Ok(report) => {
                for m in &report.discarded {
                    self.log(Discard, &format!("{call}: {m}"));
                }
                if report.discarded.is_empty() {
                    OK
                } else {
                    Discard
                }
            }
            Err(e) => self.model_error(call, e),
        }
    }

    /// fmi2DoStep.
    pub fn do_step(&mut self, t: f64, h: f64) -> Status {
        // A static name: this is called every step, and nothing on the path allocates.
        let call = match self.version {
            Version::Fmi2 => "fmi2DoStep",
            Version::Fmi3 => "fmi3DoStep",
        };
        if let Err(s) = self.check(Call::DoStep, call) {
            return s;
        }
        let tol = TIME_TOLERANCE * self.time.abs().max(1.0);
        if !t.is_finite() || (t - self.time).abs() > tol {
            return self.refuse(
                Error,
                call,
                &format!(
                    "currentCommunicationPoint {t} differs from the FMU time {} by more than {tol:e}",
                    self.time
                ),
            );
        }
        if !(h.is_finite() && h > 0.0) {
            return self.refuse(
                Error,
                call,
                &format!("communicationStepSize must be > 0, got {h}"),
            );
        }
        if let Some(stop) = self.stop_time {
            if t + h > stop + TIME_TOLERANCE * stop.abs().max(1.0) {
                return self.refuse(
                    Error,
                    call,
                    &format!("step to {} goes beyond stopTime {stop}", t + h),
                );
            }
        }
        if let Err(e) = self.model.do_step(t, h) {
            return self.fail(call, e.message());
        }
        self.time = t + h;
        match self.model.take_warning() {
            Some(w) => {
                self.log(Warning, &format!("{call}: {w}"));
                Warning
            }
            None => OK,
        }
    }

    /// The FMU's time (fmi2LastSuccessfulTime).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// A copy of the current state.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            guid: self.guid.clone(),
            state: self.state,
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
            model: self.model.state_to_bytes(),
        }
    }

    /// Whether `snap` can be restored into this instance: same GUID, a finite stop time, not
    /// saved in Fatal, and model bytes the model accepts (dimensions, ranges).
    /// fmi2DeSerializeFMUstate checks this too, so that a forged blob with a valid checksum
    /// is refused when it is read, not later.
    pub fn validate(&self, snap: &Snapshot) -> Result<(), String> {
        if snap.guid != self.guid {
            return Err(format!(
                "the state belongs to an FMU with GUID {}, this one is {}",
                snap.guid, self.guid
            ));
        }
        self.model
            .validate_state(&snap.model)
            .map_err(|e| e.message().to_string())?;
        if snap.stop_time.is_some_and(|t| !t.is_finite()) {
            return Err("non-finite stop time".into());
        }
        if snap.state == State::Fatal {
            return Err("a state saved in Fatal cannot be restored".into());
        }
        if !self.version.has_state(snap.state) {
            return Err(format!(
                "the state was saved in {}, which FMI 3.0 does not have",
                snap.state.name(Version::Fmi2)
            ));
        }
        Ok(())
    }

    /// Restore a saved state (validated against this instance; on error nothing changes).
    pub fn restore(&mut self, snap: &Snapshot) -> Result<(), String> {
        self.validate(snap)?;
        self.model
            .restore_state(&snap.model)
            .map_err(|e| e.message().to_string())?;
        self.state = snap.state;
        self.time = snap.time;
        self.start_time = snap.start_time;
        self.stop_time = snap.stop_time;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hyperlpv::sim::fixture::fixture_controller;

    fn fixture(tag: &str, model: usize) -> (Instance, std::path::PathBuf) {
        let dir =
            std::env::temp_dir().join(format!("hyperlpv-fmi-unit-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bytes = fixture_controller().to_json().into_bytes();
        std::fs::write(dir.join(CONTROLLER_FILE), &bytes).unwrap();
        let g = guid(MODELS[model], &bytes);
        let inst = Instance::new(Version::Fmi2, &g, &dir, Logger::none("t"), false)
            .map_err(|(_, e)| e)
            .unwrap();
        (inst, dir)
    }

    #[test]
    fn a_failed_step_enters_error_a_refused_one_does_not() {
        let (mut i, dir) = fixture("fail", 0);
        assert_eq!(i.setup_experiment(0.0, None), OK);
        assert_eq!(i.enter_initialization_mode(), OK);
        assert_eq!(i.exit_initialization_mode(), OK);
        assert_eq!(i.do_step(0.0, -1.0), Error); // refused: nothing changes
        assert_eq!(i.state(), State::StepComplete);
        let before = i.snapshot();
        assert_eq!(i.do_step(0.0, 1e300), Error); // the step map overflows: a failure
        assert_eq!(i.state(), State::Error);
        assert_eq!(i.time(), 0.0, "the failed step was not applied");
        assert_eq!(i.do_step(0.0, 1e-3), Error);
        assert_eq!(i.restore(&before), Ok(()));
        assert_eq!(i.do_step(0.0, 1e-3), OK);
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn validate_refuses_forged_content() {
        for model in 0..MODELS.len() {
            let (i, dir) = fixture(&format!("validate{model}"), model);
            let good = i.snapshot();
            assert_eq!(i.validate(&good), Ok(()));
            let why = |f: &dyn Fn(&mut Snapshot)| {
                let mut s = good.clone();
                f(&mut s);
                i.validate(&s).unwrap_err()
            };
            assert!(why(&|s| s.state = State::Fatal).contains("Fatal"));
            assert!(why(&|s| {
                s.model.truncate(s.model.len() - 8);
            })
            .contains("truncated"));
            assert!(why(&|s| s.stop_time = Some(f64::NAN)).contains("stop time"));
            assert!(why(&|s| s.guid.push('x')).contains("GUID"));
            // the first variable of both tables has the range [0, 5000]; its value is at offset 4
            assert!(
                why(&|s| s.model[4..12].copy_from_slice(&6000.0f64.to_le_bytes()))
                    .contains("out of range")
            );
            std::fs::remove_dir_all(dir).unwrap();
        }
    }
}
