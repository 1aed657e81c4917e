//! Version and platform, debug logging, creation and destruction, setup, initialization,
//! termination and reset.

use std::ffi::c_void;
use std::os::raw::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};

use super::with;
use crate::boundary::{free_handle, into_handle, string};
use crate::fsm::Version;
use crate::instance::Instance;
use crate::log::{Category, Logger};
use crate::status::Status;
use crate::status::Status::*;
use crate::types::*;
use crate::uri;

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
            return inst.refuse(Error, "fmi2SetDebugLogging", "categories is NULL");
        }
        let mut names = Vec::with_capacity(nCategories);
        for k in 0..nCategories {
            match string(*categories.add(k)) {
                Some(s) => names.push(s),
                None => {
                    return inst.refuse(
                        Error,
                        "fmi2SetDebugLogging",
                        &format!("categories[{k}] is NULL"),
                    )
                }
            }
        }
        inst.set_debug_logging(loggingOn != fmi2False, &names)
    })
}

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
                Status::Error,
                Category::Error.name(),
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
        match Instance::new(Version::Fmi2, &guid, &dir, logger, loggingOn != fmi2False) {
            Ok(inst) => {
                inst.log(
                    Status::OK,
                    &format!("fmi2Instantiate: {} ready", inst.info().model_identifier),
                );
                into_handle(inst) as fmi2Component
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
    free_handle(c)
}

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
