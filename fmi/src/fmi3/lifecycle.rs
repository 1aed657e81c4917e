//! Version, debug logging, creation and destruction, initialization, termination and reset
//! (FMI 3.0 section 2.3 and 4.2).

use std::ffi::c_void;
use std::os::raw::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

use super::types::*;
use super::with;
use crate::boundary::{free_handle, into_handle, string};
use crate::fsm::Version;
use crate::instance::Instance;
use crate::log::{Category, Logger};
use crate::status::Status;
use crate::uri;

/// fmi3GetVersion: "3.0".
#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// fmi3SetDebugLogging.
///
/// # Safety
/// FMI 3.0 contract: `instance` from fmi3InstantiateCoSimulation; `categories` holds
/// `nCategories` strings.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: fmi3Instance,
    loggingOn: fmi3Boolean,
    nCategories: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    let call = "fmi3SetDebugLogging";
    with(instance, call, |inst| {
        if nCategories > 0 && categories.is_null() {
            return inst.refuse(Status::Error, call, "categories is NULL");
        }
        let mut names = Vec::with_capacity(nCategories);
        for k in 0..nCategories {
            match string(*categories.add(k)) {
                Some(s) => names.push(s),
                None => {
                    return inst.refuse(Status::Error, call, &format!("categories[{k}] is NULL"))
                }
            }
        }
        inst.set_debug_logging(loggingOn, &names)
    })
}

/// The resource folder from FMI 3's `resourcePath` (an absolute native path, normally with a
/// trailing separator; a `file:` URI, as FMI 2 passes it, is accepted too).
fn resource_dir(path: &str) -> Result<PathBuf, String> {
    if path.starts_with("file:") {
        return uri::file_uri_to_path(path);
    }
    let p = PathBuf::from(path);
    if !p.is_absolute() {
        return Err(format!("'{path}' is not an absolute path"));
    }
    Ok(p)
}

/// fmi3InstantiateCoSimulation: NULL on any refusal (logged through `logMessage` when
/// given). Refused: `eventModeUsed` (these FMUs have no event mode) and required
/// intermediate variables (none is declared). `earlyReturnAllowed` is accepted and unused
/// (a step never returns early); `intermediateUpdate` is never called.
///
/// # Safety
/// FMI 3.0 contract: strings NUL-terminated or NULL; `requiredIntermediateVariables` holds
/// `nRequiredIntermediateVariables` elements.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    resourcePath: fmi3String,
    visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    eventModeUsed: fmi3Boolean,
    earlyReturnAllowed: fmi3Boolean,
    requiredIntermediateVariables: *const fmi3ValueReference,
    nRequiredIntermediateVariables: usize,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    intermediateUpdate: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    let _ = (
        visible,
        earlyReturnAllowed,
        requiredIntermediateVariables,
        intermediateUpdate,
    );
    let result = catch_unwind(AssertUnwindSafe(|| {
        let name = string(instanceName).unwrap_or_default();
        let logger = Logger::fmi3(
            logMessage,
            instanceEnvironment,
            if name.is_empty() { "?" } else { &name },
        );
        let refuse = |logger: &Logger, why: &str| {
            logger.log(
                Status::Error,
                Category::Error.name(),
                &format!("fmi3InstantiateCoSimulation: {why}; no instance created"),
            );
            std::ptr::null_mut::<c_void>()
        };
        if name.is_empty() {
            return refuse(&logger, "instanceName is NULL or empty");
        }
        if eventModeUsed {
            return refuse(
                &logger,
                "eventModeUsed = true, but this FMU has no event mode (hasEventMode = false)",
            );
        }
        if nRequiredIntermediateVariables > 0 {
            return refuse(
                &logger,
                &format!(
                    "{nRequiredIntermediateVariables} required intermediate variables, but \
                     this FMU declares none (no intermediate update mode)"
                ),
            );
        }
        let Some(token) = string(instantiationToken) else {
            return refuse(&logger, "instantiationToken is NULL");
        };
        let Some(path) = string(resourcePath) else {
            return refuse(
                &logger,
                "resourcePath is NULL (the controller is read from resources/)",
            );
        };
        let dir = match resource_dir(&path) {
            Ok(d) => d,
            Err(e) => return refuse(&logger, &format!("resourcePath: {e}")),
        };
        match Instance::new(Version::Fmi3, &token, &dir, logger, loggingOn) {
            Ok(inst) => {
                inst.log(
                    Status::OK,
                    &format!(
                        "fmi3InstantiateCoSimulation: {} ready",
                        inst.info().model_identifier
                    ),
                );
                into_handle(inst)
            }
            Err((logger, why)) => refuse(&logger, &why),
        }
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// Log why an interface type is refused and return NULL.
unsafe fn refuse_interface(
    call: &str,
    instanceName: fmi3String,
    env: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    what: &str,
) -> fmi3Instance {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let name = string(instanceName).unwrap_or_else(|| "?".into());
        Logger::fmi3(logMessage, env, &name).log(
            Status::Error,
            Category::Error.name(),
            &format!("{call}: {what} is not supported, this FMU is co-simulation only; no instance created"),
        );
    }));
    std::ptr::null_mut()
}

/// fmi3InstantiateModelExchange: refused (co-simulation only), returns NULL.
///
/// # Safety
/// FMI 3.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    resourcePath: fmi3String,
    visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
) -> fmi3Instance {
    let _ = (instantiationToken, resourcePath, visible, loggingOn);
    refuse_interface(
        "fmi3InstantiateModelExchange",
        instanceName,
        instanceEnvironment,
        logMessage,
        "model exchange",
    )
}

/// fmi3InstantiateScheduledExecution: refused (co-simulation only), returns NULL.
///
/// # Safety
/// FMI 3.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    instanceName: fmi3String,
    instantiationToken: fmi3String,
    resourcePath: fmi3String,
    visible: fmi3Boolean,
    loggingOn: fmi3Boolean,
    instanceEnvironment: fmi3InstanceEnvironment,
    logMessage: fmi3LogMessageCallback,
    clockUpdate: fmi3ClockUpdateCallback,
    lockPreemption: fmi3LockPreemptionCallback,
    unlockPreemption: fmi3UnlockPreemptionCallback,
) -> fmi3Instance {
    let _ = (
        instantiationToken,
        resourcePath,
        visible,
        loggingOn,
        clockUpdate,
        lockPreemption,
        unlockPreemption,
    );
    refuse_interface(
        "fmi3InstantiateScheduledExecution",
        instanceName,
        instanceEnvironment,
        logMessage,
        "scheduled execution",
    )
}

/// fmi3FreeInstance (NULL is ignored).
///
/// # Safety
/// `instance` NULL or from fmi3InstantiateCoSimulation, not yet freed.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(instance: fmi3Instance) {
    free_handle(instance)
}

/// fmi3EnterInitializationMode: the experiment's start and stop time (the tolerance is not
/// used: steps are exact to the interpolation bound).
///
/// # Safety
/// `instance` from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    instance: fmi3Instance,
    toleranceDefined: fmi3Boolean,
    tolerance: fmi3Float64,
    startTime: fmi3Float64,
    stopTimeDefined: fmi3Boolean,
    stopTime: fmi3Float64,
) -> fmi3Status {
    let _ = (toleranceDefined, tolerance);
    with(instance, "fmi3EnterInitializationMode", |inst| {
        inst.enter_initialization_mode_at(startTime, stopTimeDefined.then_some(stopTime))
    })
}

/// fmi3ExitInitializationMode: the instance enters Step Mode (no event mode).
///
/// # Safety
/// `instance` from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: fmi3Instance) -> fmi3Status {
    with(instance, "fmi3ExitInitializationMode", |inst| {
        inst.exit_initialization_mode()
    })
}

/// fmi3Terminate.
///
/// # Safety
/// `instance` from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(instance: fmi3Instance) -> fmi3Status {
    with(instance, "fmi3Terminate", |inst| inst.terminate())
}

/// fmi3Reset.
///
/// # Safety
/// `instance` from fmi3InstantiateCoSimulation.
#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(instance: fmi3Instance) -> fmi3Status {
    with(instance, "fmi3Reset", |inst| inst.reset())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resource_paths() {
        assert_eq!(resource_dir("/a/b/").unwrap(), PathBuf::from("/a/b/"));
        assert_eq!(
            resource_dir("file:///a/b%20c/").unwrap(),
            PathBuf::from("/a/b c/")
        );
        assert!(resource_dir("a/b").unwrap_err().contains("absolute"));
    }
}
