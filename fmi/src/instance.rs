//! One FMU instance, in safe Rust, generic over the model: the state machine, time, logging
//! and saved states are here; variables, simulation and the model's part of a saved state
//! belong to the model ([`hyperlpv::fmu::FmuModel`]), chosen at instantiation by the GUID
//! from the registry [`hyperlpv::fmu::models::MODELS`].
//!
//! Semantics fixed by docs/fmu.md §4 where the standard leaves room:
//! - a call in a state where the standard does not allow it, a NULL pointer or an unknown
//!   value reference returns fmi2Error, logs the call, the state and the reason, and changes
//!   nothing (the instance stays in its state): the request is refused before anything is done;
//! - a FAILURE of the computation itself (the model cannot be built, a step map or the state
//!   becomes non-finite, e.g. for a step size of 1e300) returns fmi2Error, is logged, and puts
//!   the instance into the standard's Error state (section 4.2.4), where only fmi2Get*, the
//!   FMU-state functions, fmi2SetDebugLogging, fmi2Reset and fmi2FreeInstance are accepted;
//!   fmi2Reset or fmi2SetFMUstate of a state saved earlier recovers;
//! - a value outside [min, max] or non-finite returns fmi2Discard, is logged with the variable
//!   and the value, and is not applied (the other values of the same call are);
//! - fmi2DoStep accepts a currentCommunicationPoint within 1e-9 max(1, |t|) of the FMU's time
//!   and adopts the host's value; anything else is fmi2Error.

use std::path::Path;

use hyperlpv::fmu::guid::guid;
use hyperlpv::fmu::model::SetReport;
use hyperlpv::fmu::models::{by_guid, MODELS};
use hyperlpv::fmu::{FmuModel, ModelError, ModelInfo, Phase, Resources, CONTROLLER_FILE};

use crate::fsm::{allowed, phase, Call, State};
use crate::log::{Category, Logger, LOG_CATEGORIES};
use crate::snapshot::Snapshot;
use crate::types::fmi2Status::{self, *};

/// Relative tolerance on the communication point.
pub const TIME_TOLERANCE: f64 = 1e-9;

/// An FMU instance.
pub struct Instance {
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
        fmu_guid: &str,
        resource_dir: &Path,
        logger: Logger,
        logging_on: bool,
    ) -> Result<Instance, (Logger, String)> {
        let path = resource_dir.join(CONTROLLER_FILE);
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) => {
                return Err((
                    logger,
                    format!("cannot read the controller {}: {e}", path.display()),
                ))
            }
        };
        let Some(info) = by_guid(fmu_guid, &bytes) else {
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

    /// Current state of the state machine.
    pub fn state(&self) -> State {
        self.state
    }

    /// Log at `status` (status messages always go to the host's logger; `logCalls` only
    /// with debug logging on).
    pub fn log(&self, status: fmi2Status, message: &str) {
        let cat = Category::of(status);
        if cat == Category::Calls && !(self.logging_on && self.categories[cat.index()]) {
            return;
        }
        self.logger.log(status, cat.name(), message);
    }

    /// Log a refusal and return `status`.
    pub fn refuse(&self, status: fmi2Status, call: &str, reason: &str) -> fmi2Status {
        self.log(
            status,
            &format!("{call}: {reason} (state {})", self.state.name()),
        );
        status
    }

    /// A failure of the computation (not a refused request): log it and enter the Error state.
    fn fail(&mut self, call: &str, reason: &str) -> fmi2Status {
        let status = self.refuse(
            fmi2Error,
            call,
            &format!("{reason}; the instance enters the Error state (fmi2Reset or fmi2SetFMUstate recovers)"),
        );
        self.state = State::Error;
        status
    }

    /// A model error: a refusal changes nothing, a failure enters the Error state.
    fn model_error(&mut self, call: &str, e: ModelError) -> fmi2Status {
        match e {
            ModelError::Refused(m) => self.refuse(fmi2Error, call, &m),
            ModelError::Failed(m) => self.fail(call, &m),
        }
    }

    /// Check that `call` is allowed now; log and return fmi2Error if not.
    pub fn check(&self, call: Call, name: &str) -> Result<(), fmi2Status> {
        if self.logging_on && self.categories[Category::Calls.index()] {
            self.log(fmi2OK, &format!("{name} (state {})", self.state.name()));
        }
        if allowed(call, self.state) {
            Ok(())
        } else {
            Err(self.refuse(fmi2Error, name, "not allowed in this state"))
        }
    }

    /// Mark the instance as irrecoverably broken (a caught panic).
    pub fn set_fatal(&mut self, call: &str, what: &str) {
        self.state = State::Fatal;
        self.log(
            fmi2Fatal,
            &format!("{call}: internal failure: {what}; the instance is unusable"),
        );
    }

    /// fmi2SetDebugLogging.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> fmi2Status {
        if let Err(s) = self.check(Call::SetDebugLogging, "fmi2SetDebugLogging") {
            return s;
        }
        let mut idx = Vec::new();
        for c in categories {
            match LOG_CATEGORIES.iter().position(|(n, _)| n == c) {
                Some(k) => idx.push(k),
                None => {
                    return self.refuse(
                        fmi2Error,
                        "fmi2SetDebugLogging",
                        &format!("unknown log category '{c}'"),
                    )
                }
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
        fmi2OK
    }

    /// fmi2SetupExperiment.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> fmi2Status {
        if let Err(s) = self.check(Call::SetupExperiment, "fmi2SetupExperiment") {
            return s;
        }
        if !start.is_finite() || stop.is_some_and(|t| !t.is_finite() || t < start) {
            return self.refuse(
                fmi2Error,
                "fmi2SetupExperiment",
                &format!("invalid times: startTime {start}, stopTime {stop:?}"),
            );
        }
        self.start_time = start;
        self.time = start;
        self.stop_time = stop;
        fmi2OK
    }

    /// fmi2EnterInitializationMode.
    pub fn enter_initialization_mode(&mut self) -> fmi2Status {
        let call = "fmi2EnterInitializationMode";
        if let Err(s) = self.check(Call::EnterInitializationMode, call) {
            return s;
        }
        if let Err(e) = self.model.enter_initialization() {
            return self.model_error(call, e);
        }
        self.state = State::InitializationMode;
        fmi2OK
    }

    /// fmi2ExitInitializationMode: the model builds what its parameters define.
    pub fn exit_initialization_mode(&mut self) -> fmi2Status {
        let call = "fmi2ExitInitializationMode";
        if let Err(s) = self.check(Call::ExitInitializationMode, call) {
            return s;
        }
        if let Err(e) = self.model.exit_initialization() {
            return self.fail(call, e.message());
        }
        self.state = State::StepComplete;
        fmi2OK
    }

    /// fmi2Terminate.
    pub fn terminate(&mut self) -> fmi2Status {
        if let Err(s) = self.check(Call::Terminate, "fmi2Terminate") {
            return s;
        }
        self.state = State::Terminated;
        fmi2OK
    }

    /// fmi2Reset: back to the state right after instantiation.
    pub fn reset(&mut self) -> fmi2Status {
        if let Err(s) = self.check(Call::Reset, "fmi2Reset") {
            return s;
        }
        self.model.reset();
        self.state = State::Instantiated;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.logging_on = self.instantiation_logging;
        self.categories.iter_mut().for_each(|c| *c = true);
        fmi2OK
    }

    /// fmi2Get*: check the state, then [`Instance::read`].
    pub fn get(
        &mut self,
        call: &str,
        get: impl FnOnce(&mut dyn FmuModel) -> Result<(), ModelError>,
    ) -> fmi2Status {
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
    ) -> fmi2Status {
        match get(self.model.as_mut()) {
            Ok(()) => fmi2OK,
            Err(e) => self.model_error(call, e),
        }
    }

    /// fmi2Set*: check the state, then [`Instance::write`].
    pub fn set(
        &mut self,
        call: &str,
        set: impl FnOnce(&mut dyn FmuModel, Phase) -> Result<SetReport, ModelError>,
    ) -> fmi2Status {
        if let Err(s) = self.check(Call::Set, call) {
            return s;
        }
        self.write(call, set)
    }

    /// Write into the model (the state was checked by the caller), telling it the
    /// [`Phase`]; discarded values are logged and make the status fmi2Discard.
    pub fn write(
        &mut self,
        call: &str,
        set: impl FnOnce(&mut dyn FmuModel, Phase) -> Result<SetReport, ModelError>,
    ) -> fmi2Status {
        match set(self.model.as_mut(), phase(self.state)) {
            Ok(report) => {
                for m in &report.discarded {
                    self.log(fmi2Discard, &format!("{call}: {m}"));
                }
                if report.discarded.is_empty() {
                    fmi2OK
                } else {
                    fmi2Discard
                }
            }
            Err(e) => self.model_error(call, e),
        }
    }

    /// fmi2DoStep.
    pub fn do_step(&mut self, t: f64, h: f64) -> fmi2Status {
        let call = "fmi2DoStep";
        if let Err(s) = self.check(Call::DoStep, call) {
            return s;
        }
        let tol = TIME_TOLERANCE * self.time.abs().max(1.0);
        if !t.is_finite() || (t - self.time).abs() > tol {
            return self.refuse(
                fmi2Error,
                call,
                &format!(
                    "currentCommunicationPoint {t} differs from the FMU time {} by more than {tol:e}",
                    self.time
                ),
            );
        }
        if !(h.is_finite() && h > 0.0) {
            return self.refuse(
                fmi2Error,
                call,
                &format!("communicationStepSize must be > 0, got {h}"),
            );
        }
        if let Some(stop) = self.stop_time {
            if t + h > stop + TIME_TOLERANCE * stop.abs().max(1.0) {
                return self.refuse(
                    fmi2Error,
                    call,
                    &format!("step to {} goes beyond stopTime {stop}", t + h),
                );
            }
        }
        if let Err(e) = self.model.do_step(t, h) {
            return self.fail(call, e.message());
        }
        self.time = t + h;
        fmi2OK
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
        let inst = Instance::new(&g, &dir, Logger::none("t"), false)
            .map_err(|(_, e)| e)
            .unwrap();
        (inst, dir)
    }

    #[test]
    fn a_failed_step_enters_error_a_refused_one_does_not() {
        let (mut i, dir) = fixture("fail", 0);
        assert_eq!(i.setup_experiment(0.0, None), fmi2OK);
        assert_eq!(i.enter_initialization_mode(), fmi2OK);
        assert_eq!(i.exit_initialization_mode(), fmi2OK);
        assert_eq!(i.do_step(0.0, -1.0), fmi2Error); // refused: nothing changes
        assert_eq!(i.state(), State::StepComplete);
        let before = i.snapshot();
        assert_eq!(i.do_step(0.0, 1e300), fmi2Error); // the step map overflows: a failure
        assert_eq!(i.state(), State::Error);
        assert_eq!(i.time(), 0.0, "the failed step was not applied");
        assert_eq!(i.do_step(0.0, 1e-3), fmi2Error);
        assert_eq!(i.restore(&before), Ok(()));
        assert_eq!(i.do_step(0.0, 1e-3), fmi2OK);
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
