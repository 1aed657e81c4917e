//! FMU state (FMI 3.0 section 2.3.7): get, set, free, serialize, deserialize, as `fmi3*`
//! wrappers over the shared bodies of [`crate::boundary::saved`]. In the Error state
//! fmi3GetFMUState is refused (FMI 3.0 section 2.2.3: it "must not be called").

use super::types::*;
use super::with;
use crate::boundary::saved;

/// fmi3GetFMUState: allocates a new state when `*FMUState` is NULL, else overwrites it.
///
/// # Safety
/// FMI 3.0 contract: `FMUState` points to NULL or to a state of this FMU.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(
    instance: fmi3Instance,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    let call = "fmi3GetFMUState";
    with(instance, call, |inst| saved::get(inst, call, FMUState))
}

/// fmi3SetFMUState.
///
/// # Safety
/// FMI 3.0 contract: `FMUState` from fmi3GetFMUState / fmi3DeserializeFMUState.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
) -> fmi3Status {
    let call = "fmi3SetFMUState";
    with(instance, call, |inst| saved::set(inst, call, FMUState))
}

/// fmi3FreeFMUState: frees `*FMUState` and sets it to NULL (NULL is accepted).
///
/// # Safety
/// FMI 3.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(
    instance: fmi3Instance,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    let call = "fmi3FreeFMUState";
    with(instance, call, |inst| saved::free(inst, call, FMUState))
}

/// fmi3SerializedFMUStateSize.
///
/// # Safety
/// FMI 3.0 contract.
#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    let call = "fmi3SerializedFMUStateSize";
    with(instance, call, |inst| {
        saved::size(inst, call, FMUState, size)
    })
}

/// fmi3SerializeFMUState: `size` must be the value of fmi3SerializedFMUStateSize.
///
/// # Safety
/// FMI 3.0 contract: `serializedState` holds `size` bytes.
#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    instance: fmi3Instance,
    FMUState: fmi3FMUState,
    serializedState: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    let call = "fmi3SerializeFMUState";
    with(instance, call, |inst| {
        saved::serialize(inst, call, FMUState, serializedState, size)
    })
}

/// fmi3DeserializeFMUState: validates the blob (layout, checksum) and its content against
/// this instance, then creates a new state in `*FMUState`. The layout is the FMI 2 FMU's
/// (one framework): a state serialized by one version's FMU of a model restores in the
/// other's, unless it was saved in a state FMI 3 does not have (StepFailed).
///
/// # Safety
/// FMI 3.0 contract: `serializedState` holds `size` bytes.
#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    instance: fmi3Instance,
    serializedState: *const fmi3Byte,
    size: usize,
    FMUState: *mut fmi3FMUState,
) -> fmi3Status {
    let call = "fmi3DeserializeFMUState";
    with(instance, call, |inst| {
        saved::deserialize(inst, call, serializedState, size, FMUState)
    })
}
