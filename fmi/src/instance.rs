//! One FMU instance, in safe Rust: variables, state machine, simulation, saved states.
//!
//! Semantics fixed by SPEC 5 where the standard leaves room:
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

use nalgebra::DVector;

use hyperlpv::controller::ControllerFile;
use hyperlpv::sim::closed_loop::{closed_loop, out};
use hyperlpv::sim::interface::{self, guid, Causality, VarDef, VarType, Variant, LOG_CATEGORIES};
use hyperlpv::sim::{AffineLinear, LoopSettings, PlantData, ScheduledController, Scheduling};
use hyperlpv::sim::{ZohPropagator, ZohTolerance};

use crate::fsm::{allowed, settable, Call, State};
use crate::log::Logger;
use crate::snapshot::Snapshot;
use crate::types::fmi2Status::{self, *};

/// Name of the controller file inside `resources/`.
pub const CONTROLLER_FILE: &str = "controller.json";

/// Index of `logCalls` in [`LOG_CATEGORIES`].
const LOG_CALLS: usize = 4;

/// Relative tolerance on the communication point.
pub const TIME_TOLERANCE: f64 = 1e-9;

/// The simulation model derived from the parameters (rebuilt when they change).
struct Model {
    sys: AffineLinear,
    prop: ZohPropagator,
}

/// An FMU instance.
pub struct Instance {
    variant: Variant,
    vars: Vec<VarDef>,
    guid: String,
    logger: Logger,
    logging_on: bool,
    categories: Vec<bool>,
    instantiation_logging: bool,
    plant: Option<PlantData>,
    controller: ScheduledController,
    nx: usize,
    /// Everything a saved state holds.
    s: Snapshot,
    model: Option<Model>,
    /// The parameters changed since the model was built.
    model_dirty: bool,
    y: Vec<f64>,
    /// Positions in the variable table of the model's inputs: [temperature, w...].
    input_idx: Vec<usize>,
    w: Vec<f64>,
    x: DVector<f64>,
}

fn category_of(status: fmi2Status) -> &'static str {
    match status {
        fmi2OK | fmi2Pending => "logCalls",
        fmi2Warning => "logStatusWarning",
        fmi2Discard => "logStatusDiscard",
        fmi2Error => "logStatusError",
        fmi2Fatal => "logStatusFatal",
    }
}

impl Instance {
    /// fmi2Instantiate in safe Rust: load the controller from `resource_dir`, recompute the
    /// GUID and refuse a mismatch. Errors are returned as text for the boundary to log.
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
        let variant = match Variant::all().into_iter().find(|v| guid(*v, &bytes) == fmu_guid) {
            Some(v) => v,
            None => {
                return Err((
                    logger,
                    format!(
                        "GUID mismatch: the host passed {fmu_guid}, but {} hashes to {} (HypersonicLPV) / {} \
                         (HypersonicLPVController): wrong modelDescription.xml or a modified controller file",
                        path.display(),
                        guid(Variant::ClosedLoop, &bytes),
                        guid(Variant::Controller, &bytes)
                    ),
                ))
            }
        };
        let text = match std::str::from_utf8(&bytes) {
            Ok(t) => t,
            Err(_) => return Err((logger, format!("{} is not UTF-8", path.display()))),
        };
        let file = match ControllerFile::from_json(text) {
            Ok(f) => f,
            Err(e) => {
                return Err((
                    logger,
                    format!("invalid controller file {}: {e}", path.display()),
                ))
            }
        };
        let controller = match ScheduledController::from_file(&file) {
            Ok(k) => k,
            Err(e) => return Err((logger, format!("unusable controller: {e}"))),
        };
        if (controller.t_lo, controller.t_hi) != interface::T_RANGE {
            return Err((
                logger,
                format!(
                    "the controller is scheduled on [{}, {}] but the FMU's temperature input covers [{}, {}] degF",
                    controller.t_lo,
                    controller.t_hi,
                    interface::T_RANGE.0,
                    interface::T_RANGE.1
                ),
            ));
        }
        let plant = match variant {
            Variant::ClosedLoop => {
                match hyperlpv::sim::plant::from_model_and_design(&file.design) {
                    Ok(p) => Some(p),
                    Err(e) => {
                        return Err((logger, format!("plant from the controller's design: {e}")))
                    }
                }
            }
            Variant::Controller => None,
        };
        let nx = match variant {
            Variant::ClosedLoop => {
                hyperlpv::sim::closed_loop::states::CONTROLLER + controller.order()
            }
            Variant::Controller => controller.order(),
        };
        let vars = variant.variables();
        let ny = match variant {
            Variant::ClosedLoop => out::COUNT,
            Variant::Controller => 1,
        };
        let mut inst = Instance {
            variant,
            guid: fmu_guid.to_string(),
            logger,
            logging_on,
            categories: vec![true; LOG_CATEGORIES.len()],
            instantiation_logging: logging_on,
            plant,
            controller,
            nx,
            s: Snapshot {
                guid: fmu_guid.to_string(),
                state: State::Instantiated,
                time: 0.0,
                start_time: 0.0,
                stop_time: None,
                values: Vec::new(),
                x: Vec::new(),
            },
            model: None,
            model_dirty: true,
            y: vec![0.0; ny],
            input_idx: Vec::new(),
            w: Vec::new(),
            x: DVector::zeros(nx),
            vars,
        };
        let names: &[&str] = match variant {
            Variant::ClosedLoop => &["temperature", "elevon_cmd"],
            Variant::Controller => &["temperature", "alpha_measured", "alpha_desired"],
        };
        inst.input_idx = names
            .iter()
            .map(|n| {
                inst.vars
                    .iter()
                    .position(|v| v.name == *n)
                    .expect("input of the table")
            })
            .collect();
        inst.w = vec![0.0; names.len() - 1];
        inst.s = inst.initial_snapshot();
        Ok(inst)
    }

    fn initial_snapshot(&self) -> Snapshot {
        Snapshot {
            guid: self.guid.clone(),
            state: State::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            values: self
                .vars
                .iter()
                .map(|v| {
                    if v.causality == Causality::Output {
                        0.0
                    } else {
                        v.start.unwrap_or(0.0)
                    }
                })
                .collect(),
            x: vec![0.0; self.nx],
        }
    }

    /// The variant (which FMU this instance is).
    pub fn variant(&self) -> Variant {
        self.variant
    }

    /// Current state of the state machine.
    pub fn state(&self) -> State {
        self.s.state
    }

    /// Log at `status` (status messages always go to the host's logger; `logCalls` only
    /// with debug logging on).
    pub fn log(&self, status: fmi2Status, message: &str) {
        let cat = category_of(status);
        let k = LOG_CATEGORIES
            .iter()
            .position(|(n, _)| *n == cat)
            .unwrap_or(0);
        let is_call = cat == "logCalls";
        if is_call && !(self.logging_on && self.categories[k]) {
            return;
        }
        self.logger.log(status, cat, message);
    }

    /// Log a refusal and return `status`.
    pub fn refuse(&self, status: fmi2Status, call: &str, reason: &str) -> fmi2Status {
        self.log(
            status,
            &format!("{call}: {reason} (state {})", self.s.state.name()),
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
        self.s.state = State::Error;
        status
    }

    /// Check that `call` is allowed now; log and return fmi2Error if not.
    pub fn check(&self, call: Call, name: &str) -> Result<(), fmi2Status> {
        if self.logging_on && self.categories[LOG_CALLS] {
            self.log(fmi2OK, &format!("{name} (state {})", self.s.state.name()));
        }
        if allowed(call, self.s.state) {
            Ok(())
        } else {
            Err(self.refuse(fmi2Error, name, "not allowed in this state"))
        }
    }

    /// Mark the instance as irrecoverably broken (a caught panic).
    pub fn set_fatal(&mut self, call: &str, what: &str) {
        self.s.state = State::Fatal;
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
        self.s.start_time = start;
        self.s.time = start;
        self.s.stop_time = stop;
        fmi2OK
    }

    /// fmi2EnterInitializationMode.
    pub fn enter_initialization_mode(&mut self) -> fmi2Status {
        if let Err(s) = self.check(Call::EnterInitializationMode, "fmi2EnterInitializationMode") {
            return s;
        }
        self.s.state = State::InitializationMode;
        fmi2OK
    }

    /// fmi2ExitInitializationMode: builds the model for the parameters.
    pub fn exit_initialization_mode(&mut self) -> fmi2Status {
        if let Err(s) = self.check(Call::ExitInitializationMode, "fmi2ExitInitializationMode") {
            return s;
        }
        if let Err(e) = self.ensure_model() {
            return self.fail("fmi2ExitInitializationMode", &e);
        }
        self.s.state = State::StepComplete;
        fmi2OK
    }

    /// fmi2Terminate.
    pub fn terminate(&mut self) -> fmi2Status {
        if let Err(s) = self.check(Call::Terminate, "fmi2Terminate") {
            return s;
        }
        self.s.state = State::Terminated;
        fmi2OK
    }

    /// fmi2Reset: back to the state right after instantiation.
    pub fn reset(&mut self) -> fmi2Status {
        if let Err(s) = self.check(Call::Reset, "fmi2Reset") {
            return s;
        }
        self.s = self.initial_snapshot();
        self.model_dirty = true;
        self.logging_on = self.instantiation_logging;
        self.categories.iter_mut().for_each(|c| *c = true);
        fmi2OK
    }

    fn value_index(&self, ty: VarType, vr: u32) -> Option<usize> {
        self.vars.iter().position(|v| v.ty == ty && v.vr == vr)
    }

    fn value(&self, name: &str) -> f64 {
        let k = self
            .vars
            .iter()
            .position(|v| v.name == name)
            .expect("variable of the table");
        self.s.values[k]
    }

    fn settings(&self) -> LoopSettings {
        match self.variant {
            Variant::ClosedLoop => LoopSettings {
                controller_enabled: self.value("controller_enabled") != 0.0,
                scheduling: Scheduling::from_code(self.value("scheduling") as i32)
                    .unwrap_or(Scheduling::Lpv),
                delta_damping: self.value("delta_damping"),
                delta_frequency: self.value("delta_frequency"),
                delta_mode_shape: self.value("delta_mode_shape"),
            },
            Variant::Controller => LoopSettings {
                scheduling: Scheduling::from_code(self.value("scheduling") as i32)
                    .unwrap_or(Scheduling::Lpv),
                ..LoopSettings::default()
            },
        }
    }

    fn ensure_model(&mut self) -> Result<(), String> {
        if self.model.is_some() && !self.model_dirty {
            return Ok(());
        }
        let settings = self.settings();
        let sys = match self.variant {
            Variant::ClosedLoop => closed_loop(
                self.plant
                    .as_ref()
                    .expect("closed-loop instance has a plant"),
                &self.controller,
                &settings,
            ),
            Variant::Controller => self.controller.system(settings.scheduling),
        }
        .map_err(|e| format!("building the model: {e}"))?;
        let prop = ZohPropagator::new(
            &sys,
            interface::T_RANGE.0,
            interface::T_RANGE.1,
            ZohTolerance::default(),
        )
        .map_err(|e| format!("building the propagator: {e}"))?;
        self.model = Some(Model { sys, prop });
        self.model_dirty = false;
        Ok(())
    }

    /// Load the inputs w and the state x into the scratch buffers; returns the temperature.
    fn load_inputs(&mut self) -> f64 {
        for (k, idx) in self.input_idx[1..].iter().enumerate() {
            self.w[k] = self.s.values[*idx];
        }
        self.x.as_mut_slice().copy_from_slice(&self.s.x);
        self.s.values[self.input_idx[0]]
    }

    /// Recompute the outputs from the current state and inputs.
    fn compute_outputs(&mut self) -> Result<(), String> {
        self.ensure_model()?;
        let t = self.load_inputs();
        let m = self.model.as_ref().expect("model built");
        m.sys.output_into(t, &self.x, &self.w, &mut self.y);
        Ok(())
    }

    fn output_value(&self, var: &VarDef) -> f64 {
        match self.variant {
            Variant::Controller => self.y[0],
            Variant::ClosedLoop => {
                let row = match var.name {
                    "alpha" => out::ALPHA,
                    "alpha_desired" => out::ALPHA_DESIRED,
                    "alpha_measured" => out::ALPHA_MEASURED,
                    "elevon" => out::ELEVON,
                    "controller_cmd" => out::CONTROLLER_CMD,
                    "pitch_rate" => out::PITCH_RATE,
                    "pitch_angle" => out::PITCH_ANGLE,
                    "velocity" => out::VELOCITY,
                    "altitude" => out::ALTITUDE,
                    "mode_frequency" | "mode_damping" => {
                        let p = self.plant.as_ref().expect("closed-loop plant");
                        let (f, z) = p.mode_frequency_damping(
                            self.value("temperature"),
                            self.value("delta_damping"),
                            self.value("delta_frequency"),
                        );
                        return if var.name == "mode_frequency" { f } else { z };
                    }
                    other => unreachable!("output {other} has no row"),
                };
                self.y[row]
            }
        }
    }

    /// fmi2GetReal / fmi2GetInteger / fmi2GetBoolean (values as f64).
    pub fn get(&mut self, call: &str, ty: VarType, vrs: &[u32], out: &mut [f64]) -> fmi2Status {
        if let Err(s) = self.check(Call::Get, call) {
            return s;
        }
        let mut idx = Vec::with_capacity(vrs.len());
        for vr in vrs {
            match self.value_index(ty, *vr) {
                Some(k) => idx.push(k),
                None => {
                    return self.refuse(
                        fmi2Error,
                        call,
                        &format!("unknown {ty:?} value reference {vr}"),
                    )
                }
            }
        }
        if idx
            .iter()
            .any(|k| self.vars[*k].causality == Causality::Output)
        {
            if let Err(e) = self.compute_outputs() {
                return self.fail(call, &e);
            }
        }
        for (o, k) in out.iter_mut().zip(&idx) {
            let var = self.vars[*k];
            *o = if var.causality == Causality::Output {
                self.output_value(&var)
            } else {
                self.s.values[*k]
            };
        }
        fmi2OK
    }

    /// fmi2SetReal / fmi2SetInteger / fmi2SetBoolean (values as f64; Booleans as 0/1).
    pub fn set(&mut self, call: &str, ty: VarType, vrs: &[u32], values: &[f64]) -> fmi2Status {
        if let Err(s) = self.check(Call::Set, call) {
            return s;
        }
        // validate the whole call first: an error changes nothing
        let mut idx = Vec::with_capacity(vrs.len());
        for vr in vrs {
            let k = match self.value_index(ty, *vr) {
                Some(k) => k,
                None => {
                    return self.refuse(
                        fmi2Error,
                        call,
                        &format!("unknown {ty:?} value reference {vr}"),
                    )
                }
            };
            let var = &self.vars[k];
            match var.causality {
                Causality::Output => {
                    return self.refuse(
                        fmi2Error,
                        call,
                        &format!("'{}' is an output and cannot be set", var.name),
                    )
                }
                c => {
                    if !settable(c == Causality::Input, self.s.state) {
                        return self.refuse(
                            fmi2Error,
                            call,
                            &format!("'{}' is a fixed parameter and can only be set before fmi2ExitInitializationMode", var.name),
                        );
                    }
                }
            }
            idx.push(k);
        }
        let mut status = fmi2OK;
        for (k, v) in idx.iter().zip(values) {
            let var = self.vars[*k];
            let bad = !v.is_finite()
                || var.min.is_some_and(|m| *v < m)
                || var.max.is_some_and(|m| *v > m);
            if bad {
                status = fmi2Discard;
                self.log(
                    fmi2Discard,
                    &format!(
                        "{call}: value {v} for '{}' refused (outside [{}, {}] or non-finite); keeping {}",
                        var.name,
                        var.min.map_or("-inf".into(), |m| m.to_string()),
                        var.max.map_or("+inf".into(), |m| m.to_string()),
                        self.s.values[*k]
                    ),
                );
            } else {
                if var.causality == Causality::Parameter && self.s.values[*k] != *v {
                    self.model_dirty = true;
                }
                self.s.values[*k] = *v;
            }
        }
        status
    }

    /// fmi2DoStep.
    pub fn do_step(&mut self, t: f64, h: f64) -> fmi2Status {
        let call = "fmi2DoStep";
        if let Err(s) = self.check(Call::DoStep, call) {
            return s;
        }
        let tol = TIME_TOLERANCE * self.s.time.abs().max(1.0);
        if !t.is_finite() || (t - self.s.time).abs() > tol {
            return self.refuse(
                fmi2Error,
                call,
                &format!("currentCommunicationPoint {t} differs from the FMU time {} by more than {tol:e}", self.s.time),
            );
        }
        if !(h.is_finite() && h > 0.0) {
            return self.refuse(
                fmi2Error,
                call,
                &format!("communicationStepSize must be > 0, got {h}"),
            );
        }
        if let Some(stop) = self.s.stop_time {
            if t + h > stop + TIME_TOLERANCE * stop.abs().max(1.0) {
                return self.refuse(
                    fmi2Error,
                    call,
                    &format!("step to {} goes beyond stopTime {stop}", t + h),
                );
            }
        }
        if let Err(e) = self.ensure_model() {
            return self.fail(call, &e);
        }
        let temp = self.load_inputs();
        let m = self.model.as_mut().expect("model built");
        if let Err(e) = m.prop.step(&mut self.x, temp, &self.w, h) {
            return self.fail(call, &format!("step failed (not applied): {e}"));
        }
        if self.x.iter().any(|v| !v.is_finite()) {
            return self.fail(call, "the state became non-finite; step not applied");
        }
        self.s.x.copy_from_slice(self.x.as_slice());
        self.s.time = t + h;
        fmi2OK
    }

    /// fmi2GetRealStatus(fmi2LastSuccessfulTime) and friends: `kind` as in the standard.
    pub fn time(&self) -> f64 {
        self.s.time
    }

    /// A copy of the current state.
    pub fn snapshot(&self) -> Snapshot {
        self.s.clone()
    }

    /// Whether `snap` can be restored into this instance: same GUID, dimensions, inputs and
    /// parameters in range (Integers integral, Booleans 0 or 1), a finite stop time, not
    /// saved in Fatal. fmi2DeSerializeFMUstate checks this too, so that a forged blob with
    /// a valid checksum is refused when it is read, not later.
    pub fn validate(&self, snap: &Snapshot) -> Result<(), String> {
        if snap.guid != self.guid {
            return Err(format!(
                "the state belongs to an FMU with GUID {}, this one is {}",
                snap.guid, self.guid
            ));
        }
        if snap.x.len() != self.nx || snap.values.len() != self.vars.len() {
            return Err(format!(
                "state dimensions {} / {} do not match {} / {}",
                snap.x.len(),
                snap.values.len(),
                self.nx,
                self.vars.len()
            ));
        }
        for (v, x) in self.vars.iter().zip(&snap.values) {
            if v.causality != Causality::Output
                && (v.min.is_some_and(|m| *x < m) || v.max.is_some_and(|m| *x > m))
            {
                return Err(format!("value {x} of '{}' is out of range", v.name));
            }
            let integral = x.fract() == 0.0;
            if (v.ty == VarType::Integer && !integral)
                || (v.ty == VarType::Boolean && *x != 0.0 && *x != 1.0)
            {
                return Err(format!("value {x} of '{}' is not a {:?}", v.name, v.ty));
            }
        }
        if snap.stop_time.is_some_and(|t| !t.is_finite()) {
            return Err("non-finite stop time".into());
        }
        if snap.state == State::Fatal {
            return Err("a state saved in Fatal cannot be restored".into());
        }
        Ok(())
    }

    /// Restore a saved state (validated against this instance).
    pub fn restore(&mut self, snap: &Snapshot) -> Result<(), String> {
        self.validate(snap)?;
        let params_changed = self
            .vars
            .iter()
            .zip(self.s.values.iter().zip(&snap.values))
            .any(|(v, (a, b))| v.causality == Causality::Parameter && a.to_bits() != b.to_bits());
        self.s = snap.clone();
        self.model_dirty |= params_changed;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hyperlpv::sim::fixture::fixture_controller;

    fn fixture(tag: &str) -> (Instance, std::path::PathBuf) {
        let dir =
            std::env::temp_dir().join(format!("hyperlpv-fmi-unit-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bytes = fixture_controller().to_json().into_bytes();
        std::fs::write(dir.join(CONTROLLER_FILE), &bytes).unwrap();
        let g = guid(Variant::ClosedLoop, &bytes);
        let inst = Instance::new(&g, &dir, Logger::none("t"), false)
            .map_err(|(_, e)| e)
            .unwrap();
        (inst, dir)
    }

    #[test]
    fn a_failed_step_enters_error_a_refused_one_does_not() {
        let (mut i, dir) = fixture("fail");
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
        let (i, dir) = fixture("validate");
        let good = i.snapshot();
        assert_eq!(i.validate(&good), Ok(()));
        let why = |f: &dyn Fn(&mut Snapshot)| {
            let mut s = good.clone();
            f(&mut s);
            i.validate(&s).unwrap_err()
        };
        assert!(why(&|s| s.state = State::Fatal).contains("Fatal"));
        assert!(why(&|s| {
            s.x.pop();
        })
        .contains("dimensions"));
        assert!(why(&|s| s.values[0] = 6000.0).contains("out of range"));
        assert!(why(&|s| s.stop_time = Some(f64::NAN)).contains("stop time"));
        assert!(why(&|s| s.guid.push('x')).contains("GUID"));
        let k = i
            .vars
            .iter()
            .position(|v| v.ty == VarType::Integer)
            .unwrap();
        assert!(why(&|s| s.values[k] = 0.5).contains("Integer"));
        let k = i
            .vars
            .iter()
            .position(|v| v.ty == VarType::Boolean)
            .unwrap();
        assert!(why(&|s| s.values[k] = 2.0).contains("Boolean"));
        std::fs::remove_dir_all(dir).unwrap();
    }
}
