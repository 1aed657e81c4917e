//! fmi3DoStep (FMI 3.0 section 4.2.1): synchronous, never returns early, never asks for
//! event handling or termination.

use super::types::*;
use super::with;
use crate::status::Status;

/// fmi3DoStep: the output flags are written (false) and `*lastSuccessfulTime` is the FMU's
/// time after the call (the step's end on success, unchanged otherwise). NULL output
/// pointers are refused.
///
/// # Safety
/// FMI 3.0 contract: the output pointers valid or NULL.
#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    instance: fmi3Instance,
    currentCommunicationPoint: fmi3Float64,
    communicationStepSize: fmi3Float64,
    noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
    eventHandlingNeeded: *mut fmi3Boolean,
    terminateSimulation: *mut fmi3Boolean,
    earlyReturn: *mut fmi3Boolean,
    lastSuccessfulTime: *mut fmi3Float64,
) -> fmi3Status {
    let _ = noSetFMUStatePriorToCurrentPoint;
    let call = "fmi3DoStep";
    with(instance, call, |inst| {
        if eventHandlingNeeded.is_null()
            || terminateSimulation.is_null()
            || earlyReturn.is_null()
            || lastSuccessfulTime.is_null()
        {
            return inst.refuse(
                Status::Error,
                call,
                "an output argument (eventHandlingNeeded, terminateSimulation, earlyReturn, \
                 lastSuccessfulTime) is NULL",
            );
        }
        let s = inst.do_step(currentCommunicationPoint, communicationStepSize);
        *eventHandlingNeeded = false;
        *terminateSimulation = false;
        *earlyReturn = false;
        *lastSuccessfulTime = inst.time();
        s
    })
}
