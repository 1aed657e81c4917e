//! FMI 2.0 co-simulation boundary of hyperlpv: the 25 common and 9 co-simulation `fmi2*`
//! functions with the exact C types of the standard, for the two FMUs `HypersonicLPV` (the
//! closed loop) and `HypersonicLPVController` (the controller alone). One shared library
//! serves both: `fmi2Instantiate` recognizes which one it is by the GUID, which it recomputes
//! from the variable tables and the controller file it loads from `resources/`.
//!
//! This file is the THIN boundary: pointer and state checks, `catch_unwind` (no panic crosses
//! the C boundary: a caught panic returns fmi2Fatal and marks the instance Fatal), then safe
//! Rust ([`instance`], [`fsm`], [`snapshot`]). There is no global mutable state: instances are
//! independent and may live in different threads.
//!
//! Unsupported capabilities (directional derivatives, input interpolation, output
//! derivatives, asynchronous steps) are exported and return fmi2Error with a logged reason.

#![allow(non_snake_case)]

pub mod fsm;
pub mod instance;
pub mod log;
pub mod snapshot;
pub mod types;
pub mod uri;

use std::ffi::CStr;
use std::os::raw::{c_char, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};

use hyperlpv::sim::interface::VarType;

use crate::fsm::Call;
use crate::instance::Instance;
use crate::log::Logger;
use crate::snapshot::Snapshot;
pub use crate::types::*;

use crate::types::fmi2Status::*;

/// Tag at the start of every instance, checked on each call (catches stale pointers early).
const INSTANCE_MAGIC: u64 = 0x484c_5056_494e_5354; // "HLPVINST"
/// Tag of saved states.
const STATE_MAGIC: u64 = 0x484c_5056_5354_4154; // "HLPVSTAT"

#[repr(C)]
struct Component {
    magic: u64,
    inst: Instance,
}

#[repr(C)]
struct SavedState {
    magic: u64,
    snap: Snapshot,
}

fn panic_text(e: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = e.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = e.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic".to_string()
    }
}

/// Run `f` on the instance behind `c`: NULL / foreign pointer -> fmi2Error, panic -> fmi2Fatal.
///
/// # Safety
/// `c` must be NULL or a pointer returned by fmi2Instantiate and not yet freed.
unsafe fn with(
    c: fmi2Component,
    call: &str,
    f: impl FnOnce(&mut Instance) -> fmi2Status,
) -> fmi2Status {
    if c.is_null() {
        return fmi2Error;
    }
    let comp = &mut *(c as *mut Component);
    if comp.magic != INSTANCE_MAGIC {
        return fmi2Error;
    }
    match catch_unwind(AssertUnwindSafe(|| f(&mut comp.inst))) {
        Ok(s) => s,
        Err(e) => {
            let text = panic_text(&*e);
            let _ = catch_unwind(AssertUnwindSafe(|| comp.inst.set_fatal(call, &text)));
            fmi2Fatal
        }
    }
}

/// # Safety
/// `s` must be NULL or NUL-terminated.
unsafe fn string(s: fmi2String) -> Option<String> {
    if s.is_null() {
        None
    } else {
        Some(CStr::from_ptr(s).to_string_lossy().into_owned())
    }
}

// ---------------------------------------------------------------------------------------------
// Inquire version numbers and platform

/// fmi2GetTypesPlatform: "default".
#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// fmi2GetVersion: "2.0".
#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// fmi2SetDebugLogging.
///
/// # Safety
/// FMI 2.0 contract: `c` from fmi2Instantiate; `categories` holds `nCategories` strings.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: fmi2Component,
    loggingOn: fmi2Boolean,
    nCategories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    with(c, "fmi2SetDebugLogging", |inst| {
        if nCategories > 0 && categories.is_null() {
            return inst.refuse(fmi2Error, "fmi2SetDebugLogging", "categories is NULL");
        }
        let mut names = Vec::with_capacity(nCategories);
        for k in 0..nCategories {
            match string(*categories.add(k)) {
                Some(s) => names.push(s),
                None => {
                    return inst.refuse(
                        fmi2Error,
                        "fmi2SetDebugLogging",
                        &format!("categories[{k}] is NULL"),
                    )
                }
            }
        }
        inst.set_debug_logging(loggingOn != fmi2False, &names)
    })
}

// ---------------------------------------------------------------------------------------------
// Creation and destruction

/// fmi2Instantiate: NULL on any refusal (logged through `functions->logger` when given).
///
/// # Safety
/// FMI 2.0 contract: strings NUL-terminated or NULL; `functions` NULL or valid.
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instanceName: fmi2String,
    fmuType: fmi2Type,
    fmuGUID: fmi2String,
    fmuResourceLocation: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    loggingOn: fmi2Boolean,
) -> fmi2Component {
    let _ = visible;
    let result = catch_unwind(AssertUnwindSafe(|| {
        let (cb, env) = if functions.is_null() {
            (None, std::ptr::null_mut())
        } else {
            ((*functions).logger, (*functions).componentEnvironment)
        };
        let name = string(instanceName).unwrap_or_default();
        let logger = Logger::new(cb, env, if name.is_empty() { "?" } else { &name });
        let refuse = |logger: &Logger, why: &str| {
            logger.log(
                fmi2Error,
                "logStatusError",
                &format!("fmi2Instantiate: {why}; no instance created"),
            );
            std::ptr::null_mut::<c_void>()
        };
        if name.is_empty() {
            return refuse(&logger, "instanceName is NULL or empty");
        }
        if fmuType != fmi2CoSimulation {
            return refuse(
                &logger,
                &format!(
                    "fmuType {fmuType} requested, this FMU supports only fmi2CoSimulation (1)"
                ),
            );
        }
        let Some(guid) = string(fmuGUID) else {
            return refuse(&logger, "fmuGUID is NULL");
        };
        let Some(loc) = string(fmuResourceLocation) else {
            return refuse(&logger, "fmuResourceLocation is NULL");
        };
        let dir = match uri::file_uri_to_path(&loc) {
            Ok(d) => d,
            Err(e) => return refuse(&logger, &format!("fmuResourceLocation: {e}")),
        };
        match Instance::new(&guid, &dir, logger, loggingOn != fmi2False) {
            Ok(inst) => {
                inst.log(
                    fmi2OK,
                    &format!(
                        "fmi2Instantiate: {} ready",
                        inst.variant().model_identifier()
                    ),
                );
                Box::into_raw(Box::new(Component {
                    magic: INSTANCE_MAGIC,
                    inst,
                })) as fmi2Component
            }
            Err((logger, why)) => refuse(&logger, &why),
        }
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// fmi2FreeInstance (NULL is ignored).
///
/// # Safety
/// `c` NULL or from fmi2Instantiate, not yet freed.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    let comp = c as *mut Component;
    if (*comp).magic != INSTANCE_MAGIC {
        return;
    }
    (*comp).magic = 0;
    let _ = catch_unwind(AssertUnwindSafe(|| drop(Box::from_raw(comp))));
}

// ---------------------------------------------------------------------------------------------
// Initialization, termination, reset

/// fmi2SetupExperiment (the tolerance is not used: steps are exact to the interpolation bound).
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: fmi2Component,
    toleranceDefined: fmi2Boolean,
    tolerance: fmi2Real,
    startTime: fmi2Real,
    stopTimeDefined: fmi2Boolean,
    stopTime: fmi2Real,
) -> fmi2Status {
    let _ = (toleranceDefined, tolerance);
    with(c, "fmi2SetupExperiment", |inst| {
        inst.setup_experiment(
            startTime,
            (stopTimeDefined != fmi2False).then_some(stopTime),
        )
    })
}

/// fmi2EnterInitializationMode.
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2EnterInitializationMode", |inst| {
        inst.enter_initialization_mode()
    })
}

/// fmi2ExitInitializationMode.
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2ExitInitializationMode", |inst| {
        inst.exit_initialization_mode()
    })
}

/// fmi2Terminate.
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2Terminate", |inst| inst.terminate())
}

/// fmi2Reset.
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2Reset", |inst| inst.reset())
}

// ---------------------------------------------------------------------------------------------
// Getting and setting variable values

/// Common pointer checks of the get/set functions: returns the value references.
unsafe fn vr_slice<'a>(
    inst: &Instance,
    call: &str,
    vr: *const fmi2ValueReference,
    nvr: usize,
    values_null: bool,
) -> Result<&'a [u32], fmi2Status> {
    if nvr == 0 {
        return Ok(&[]);
    }
    if vr.is_null() {
        return Err(inst.refuse(fmi2Error, call, "vr is NULL"));
    }
    if values_null {
        return Err(inst.refuse(fmi2Error, call, "value array is NULL"));
    }
    Ok(std::slice::from_raw_parts(vr, nvr))
}

/// The numeric getters: check pointers, read the values as f64 (the instance's one
/// representation), and convert them into the caller's array only when the call succeeded.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
unsafe fn get_values<T>(
    c: fmi2Component,
    call: &str,
    ty: VarType,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut T,
    convert: impl Fn(f64) -> T,
) -> fmi2Status {
    with(c, call, |inst| {
        let vrs = match vr_slice(inst, call, vr, nvr, value.is_null()) {
            Ok(v) => v,
            Err(s) => return s,
        };
        let mut tmp = vec![0.0; nvr];
        let s = inst.get(call, ty, vrs, &mut tmp);
        if s == fmi2OK && nvr > 0 {
            let out = std::slice::from_raw_parts_mut(value, nvr);
            for (o, v) in out.iter_mut().zip(&tmp) {
                *o = convert(*v);
            }
        }
        s
    })
}

/// The numeric setters: check pointers, convert the caller's values to f64 and set them.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
unsafe fn set_values<T>(
    c: fmi2Component,
    call: &str,
    ty: VarType,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const T,
    convert: impl Fn(&T) -> f64,
) -> fmi2Status {
    with(c, call, |inst| {
        let vrs = match vr_slice(inst, call, vr, nvr, value.is_null()) {
            Ok(v) => v,
            Err(s) => return s,
        };
        let vals: Vec<f64> = if nvr == 0 {
            Vec::new()
        } else {
            std::slice::from_raw_parts(value, nvr)
                .iter()
                .map(convert)
                .collect()
        };
        inst.set(call, ty, vrs, &vals)
    })
}

/// fmi2GetReal.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    get_values(c, "fmi2GetReal", VarType::Real, vr, nvr, value, |v| v)
}

/// fmi2GetInteger.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    get_values(c, "fmi2GetInteger", VarType::Integer, vr, nvr, value, |v| {
        v as fmi2Integer
    })
}

/// fmi2GetBoolean.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    get_values(c, "fmi2GetBoolean", VarType::Boolean, vr, nvr, value, |v| {
        if v != 0.0 {
            fmi2True
        } else {
            fmi2False
        }
    })
}

/// fmi2GetString: this FMU has no String variables.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    with(c, "fmi2GetString", |inst| {
        if let Err(s) = inst.check(Call::Get, "fmi2GetString") {
            return s;
        }
        match vr_slice(inst, "fmi2GetString", vr, nvr, value.is_null()) {
            Ok([]) => fmi2OK,
            Ok(v) => inst.refuse(
                fmi2Error,
                "fmi2GetString",
                &format!("unknown String value reference {}", v[0]),
            ),
            Err(s) => s,
        }
    })
}

/// fmi2SetReal.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    set_values(c, "fmi2SetReal", VarType::Real, vr, nvr, value, |v| *v)
}

/// fmi2SetInteger.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    set_values(c, "fmi2SetInteger", VarType::Integer, vr, nvr, value, |v| {
        *v as f64
    })
}

/// fmi2SetBoolean (any nonzero value is true).
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    set_values(c, "fmi2SetBoolean", VarType::Boolean, vr, nvr, value, |v| {
        if *v != fmi2False {
            1.0
        } else {
            0.0
        }
    })
}

/// fmi2SetString: this FMU has no String variables.
///
/// # Safety
/// FMI 2.0 contract: `vr` and `value` hold `nvr` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    with(c, "fmi2SetString", |inst| {
        if let Err(s) = inst.check(Call::Set, "fmi2SetString") {
            return s;
        }
        match vr_slice(inst, "fmi2SetString", vr, nvr, value.is_null()) {
            Ok([]) => fmi2OK,
            Ok(v) => inst.refuse(
                fmi2Error,
                "fmi2SetString",
                &format!("unknown String value reference {}", v[0]),
            ),
            Err(s) => s,
        }
    })
}

// ---------------------------------------------------------------------------------------------
// FMU state: get, set, free, serialize

unsafe fn saved<'a>(
    inst: &Instance,
    call: &str,
    s: fmi2FMUstate,
) -> Result<&'a mut SavedState, fmi2Status> {
    if s.is_null() {
        return Err(inst.refuse(fmi2Error, call, "FMUstate is NULL"));
    }
    let st = &mut *(s as *mut SavedState);
    if st.magic != STATE_MAGIC {
        return Err(inst.refuse(
            fmi2Error,
            call,
            "FMUstate was not created by this FMU (or was freed)",
        ));
    }
    Ok(st)
}

/// fmi2GetFMUstate: allocates a new state when `*FMUstate` is NULL, else overwrites it.
///
/// # Safety
/// FMI 2.0 contract: `FMUstate` points to NULL or to a state of this FMU.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    with(c, "fmi2GetFMUstate", |inst| {
        if let Err(s) = inst.check(Call::FmuState, "fmi2GetFMUstate") {
            return s;
        }
        if FMUstate.is_null() {
            return inst.refuse(fmi2Error, "fmi2GetFMUstate", "FMUstate is NULL");
        }
        let snap = inst.snapshot();
        if (*FMUstate).is_null() {
            *FMUstate = Box::into_raw(Box::new(SavedState {
                magic: STATE_MAGIC,
                snap,
            })) as fmi2FMUstate;
        } else {
            match saved(inst, "fmi2GetFMUstate", *FMUstate) {
                Ok(st) => st.snap = snap,
                Err(s) => return s,
            }
        }
        fmi2OK
    })
}

/// fmi2SetFMUstate.
///
/// # Safety
/// FMI 2.0 contract: `FMUstate` from fmi2GetFMUstate / fmi2DeSerializeFMUstate.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    with(c, "fmi2SetFMUstate", |inst| {
        if let Err(s) = inst.check(Call::FmuState, "fmi2SetFMUstate") {
            return s;
        }
        let st = match saved(inst, "fmi2SetFMUstate", FMUstate) {
            Ok(st) => st,
            Err(s) => return s,
        };
        match inst.restore(&st.snap) {
            Ok(()) => fmi2OK,
            Err(e) => inst.refuse(fmi2Error, "fmi2SetFMUstate", &e),
        }
    })
}

/// fmi2FreeFMUstate: frees `*FMUstate` and sets it to NULL (NULL is accepted).
///
/// # Safety
/// FMI 2.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    with(c, "fmi2FreeFMUstate", |inst| {
        if let Err(s) = inst.check(Call::FmuState, "fmi2FreeFMUstate") {
            return s;
        }
        if FMUstate.is_null() {
            return inst.refuse(fmi2Error, "fmi2FreeFMUstate", "FMUstate is NULL");
        }
        if (*FMUstate).is_null() {
            return fmi2OK;
        }
        if let Err(s) = saved(inst, "fmi2FreeFMUstate", *FMUstate) {
            return s;
        }
        let p = *FMUstate as *mut SavedState;
        (*p).magic = 0;
        drop(Box::from_raw(p));
        *FMUstate = std::ptr::null_mut();
        fmi2OK
    })
}

/// fmi2SerializedFMUstateSize.
///
/// # Safety
/// FMI 2.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    with(c, "fmi2SerializedFMUstateSize", |inst| {
        if let Err(s) = inst.check(Call::FmuState, "fmi2SerializedFMUstateSize") {
            return s;
        }
        if size.is_null() {
            return inst.refuse(fmi2Error, "fmi2SerializedFMUstateSize", "size is NULL");
        }
        match saved(inst, "fmi2SerializedFMUstateSize", FMUstate) {
            Ok(st) => {
                *size = st.snap.to_bytes().len();
                fmi2OK
            }
            Err(s) => s,
        }
    })
}

/// fmi2SerializeFMUstate: `size` must be the value of fmi2SerializedFMUstateSize.
///
/// # Safety
/// FMI 2.0 contract: `serializedState` holds `size` bytes.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: fmi2Component,
    FMUstate: fmi2FMUstate,
    serializedState: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    with(c, "fmi2SerializeFMUstate", |inst| {
        if let Err(s) = inst.check(Call::FmuState, "fmi2SerializeFMUstate") {
            return s;
        }
        if serializedState.is_null() {
            return inst.refuse(
                fmi2Error,
                "fmi2SerializeFMUstate",
                "serializedState is NULL",
            );
        }
        let st = match saved(inst, "fmi2SerializeFMUstate", FMUstate) {
            Ok(st) => st,
            Err(s) => return s,
        };
        let bytes = st.snap.to_bytes();
        if bytes.len() != size {
            return inst.refuse(
                fmi2Error,
                "fmi2SerializeFMUstate",
                &format!("buffer of {size} bytes, the state needs {}", bytes.len()),
            );
        }
        std::ptr::copy_nonoverlapping(bytes.as_ptr() as *const fmi2Byte, serializedState, size);
        fmi2OK
    })
}

/// fmi2DeSerializeFMUstate: validates magic, version, length, checksum, layout, then the
/// content against this instance (GUID, dimensions, ranges: [`Instance::validate`]), then
/// creates a new state in `*FMUstate`.
///
/// # Safety
/// FMI 2.0 contract: `serializedState` holds `size` bytes.
#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: fmi2Component,
    serializedState: *const fmi2Byte,
    size: usize,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    with(c, "fmi2DeSerializeFMUstate", |inst| {
        if let Err(s) = inst.check(Call::FmuState, "fmi2DeSerializeFMUstate") {
            return s;
        }
        if serializedState.is_null() || FMUstate.is_null() {
            return inst.refuse(
                fmi2Error,
                "fmi2DeSerializeFMUstate",
                "serializedState or FMUstate is NULL",
            );
        }
        let bytes = std::slice::from_raw_parts(serializedState as *const u8, size);
        let snap = match Snapshot::from_bytes(bytes) {
            Ok(s) => s,
            Err(e) => return inst.refuse(fmi2Error, "fmi2DeSerializeFMUstate", &e),
        };
        if let Err(e) = inst.validate(&snap) {
            return inst.refuse(fmi2Error, "fmi2DeSerializeFMUstate", &e);
        }
        *FMUstate = Box::into_raw(Box::new(SavedState {
            magic: STATE_MAGIC,
            snap,
        })) as fmi2FMUstate;
        fmi2OK
    })
}

/// fmi2GetDirectionalDerivative: not provided (providesDirectionalDerivative = false).
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: fmi2Component,
    vUnknown_ref: *const fmi2ValueReference,
    nUnknown: usize,
    vKnown_ref: *const fmi2ValueReference,
    nKnown: usize,
    dvKnown: *const fmi2Real,
    dvUnknown: *mut fmi2Real,
) -> fmi2Status {
    let _ = (
        vUnknown_ref,
        nUnknown,
        vKnown_ref,
        nKnown,
        dvKnown,
        dvUnknown,
    );
    with(c, "fmi2GetDirectionalDerivative", |inst| {
        inst.refuse(
            fmi2Error,
            "fmi2GetDirectionalDerivative",
            "not supported (providesDirectionalDerivative = false)",
        )
    })
}

// ---------------------------------------------------------------------------------------------
// Co-simulation

/// fmi2SetRealInputDerivatives: not supported (canInterpolateInputs = false).
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    let _ = (vr, nvr, order, value);
    with(c, "fmi2SetRealInputDerivatives", |inst| {
        inst.refuse(
            fmi2Error,
            "fmi2SetRealInputDerivatives",
            "not supported (canInterpolateInputs = false: inputs are held over a step)",
        )
    })
}

/// fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder = 0).
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    let _ = (vr, nvr, order, value);
    with(c, "fmi2GetRealOutputDerivatives", |inst| {
        inst.refuse(
            fmi2Error,
            "fmi2GetRealOutputDerivatives",
            "not supported (maxOutputDerivativeOrder = 0)",
        )
    })
}

/// fmi2DoStep: synchronous; never returns fmi2Pending.
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: fmi2Component,
    currentCommunicationPoint: fmi2Real,
    communicationStepSize: fmi2Real,
    noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
) -> fmi2Status {
    let _ = noSetFMUStatePriorToCurrentPoint;
    with(c, "fmi2DoStep", |inst| {
        inst.do_step(currentCommunicationPoint, communicationStepSize)
    })
}

/// fmi2CancelStep: there is never a step in progress (canRunAsynchronuously = false).
///
/// # Safety
/// `c` from fmi2Instantiate.
#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
    with(c, "fmi2CancelStep", |inst| {
        inst.refuse(
            fmi2Error,
            "fmi2CancelStep",
            "no asynchronous step in progress (canRunAsynchronuously = false)",
        )
    })
}

unsafe fn status_common(inst: &Instance, call: &str, value_null: bool) -> Result<(), fmi2Status> {
    inst.check(Call::GetStatus, call)?;
    if value_null {
        return Err(inst.refuse(fmi2Error, call, "value is NULL"));
    }
    Ok(())
}

/// fmi2GetStatus: fmi2DoStepStatus exists only after fmi2Pending, which never happens.
///
/// # Safety
/// `c` from fmi2Instantiate, `value` valid.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    with(c, "fmi2GetStatus", |inst| {
        if let Err(st) = status_common(inst, "fmi2GetStatus", value.is_null()) {
            return st;
        }
        inst.refuse(
            fmi2Discard,
            "fmi2GetStatus",
            &format!("status kind {s} not available (steps are synchronous)"),
        )
    })
}

/// fmi2GetRealStatus: fmi2LastSuccessfulTime.
///
/// # Safety
/// `c` from fmi2Instantiate, `value` valid.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    with(c, "fmi2GetRealStatus", |inst| {
        if let Err(st) = status_common(inst, "fmi2GetRealStatus", value.is_null()) {
            return st;
        }
        if s == fmi2LastSuccessfulTime {
            *value = inst.time();
            fmi2OK
        } else {
            inst.refuse(
                fmi2Discard,
                "fmi2GetRealStatus",
                &format!("status kind {s} not available"),
            )
        }
    })
}

/// fmi2GetIntegerStatus: no integer status exists.
///
/// # Safety
/// `c` from fmi2Instantiate, `value` valid.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    with(c, "fmi2GetIntegerStatus", |inst| {
        if let Err(st) = status_common(inst, "fmi2GetIntegerStatus", value.is_null()) {
            return st;
        }
        inst.refuse(
            fmi2Discard,
            "fmi2GetIntegerStatus",
            &format!("status kind {s} not available"),
        )
    })
}

/// fmi2GetBooleanStatus: fmi2Terminated (always false: the FMU never asks to stop).
///
/// # Safety
/// `c` from fmi2Instantiate, `value` valid.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    with(c, "fmi2GetBooleanStatus", |inst| {
        if let Err(st) = status_common(inst, "fmi2GetBooleanStatus", value.is_null()) {
            return st;
        }
        if s == fmi2Terminated {
            *value = fmi2False;
            fmi2OK
        } else {
            inst.refuse(
                fmi2Discard,
                "fmi2GetBooleanStatus",
                &format!("status kind {s} not available"),
            )
        }
    })
}

/// fmi2GetStringStatus: fmi2PendingStatus exists only after fmi2Pending, which never happens.
///
/// # Safety
/// `c` from fmi2Instantiate, `value` valid.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    with(c, "fmi2GetStringStatus", |inst| {
        if let Err(st) = status_common(inst, "fmi2GetStringStatus", value.is_null()) {
            return st;
        }
        inst.refuse(
            fmi2Discard,
            "fmi2GetStringStatus",
            &format!("status kind {s} not available"),
        )
    })
}
