//! Co-simulation: fmi2DoStep, fmi2CancelStep, the status inquiries, and the capabilities
//! this FMU does not have (directional derivatives, input derivatives, output derivatives),
//! which are exported and return Error with a logged reason.

use super::with;
use crate::fsm::Call;
use crate::instance::Instance;
use crate::status::Status::{self, *};
use crate::types::*;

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
            Error,
            "fmi2GetDirectionalDerivative",
            "not supported (providesDirectionalDerivative = false)",
        )
    })
}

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
            Error,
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
            Error,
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
            Error,
            "fmi2CancelStep",
            "no asynchronous step in progress (canRunAsynchronuously = false)",
        )
    })
}

unsafe fn status_common(inst: &Instance, call: &str, value_null: bool) -> Result<(), Status> {
    inst.check(Call::GetStatus, call)?;
    if value_null {
        return Err(inst.refuse(Error, call, "value is NULL"));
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
            Discard,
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
            OK
        } else {
            inst.refuse(
                Discard,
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
            Discard,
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
            OK
        } else {
            inst.refuse(
                Discard,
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
            Discard,
            "fmi2GetStringStatus",
            &format!("status kind {s} not available"),
        )
    })
}
