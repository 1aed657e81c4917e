//! FMU state: get, set, free, serialize, deserialize, as `fmi2*` wrappers over the shared
//! bodies of [`crate::boundary::saved`].

use super::with;
use crate::boundary::saved;
use crate::types::*;

/// fmi2GetFMUstate: allocates a new state when `*FMUstate` is NULL, else overwrites it.
///
/// # Safety
/// FMI 2.0 contract: `FMUstate` points to NULL or to a state of this FMU.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(
    c: fmi2Component,
    FMUstate: *mut fmi2FMUstate,
) -> fmi2Status {
    let call = "fmi2GetFMUstate";
    with(c, call, |inst| saved::get(inst, call, FMUstate))
}

/// fmi2SetFMUstate.
///
/// # Safety
/// FMI 2.0 contract: `FMUstate` from fmi2GetFMUstate / fmi2DeSerializeFMUstate.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status {
    let call = "fmi2SetFMUstate";
    with(c, call, |inst| saved::set(inst, call, FMUstate))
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
    let call = "fmi2FreeFMUstate";
    with(c, call, |inst| saved::free(inst, call, FMUstate))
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
    let call = "fmi2SerializedFMUstateSize";
    with(c, call, |inst| saved::size(inst, call, FMUstate, size))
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
    let call = "fmi2SerializeFMUstate";
    with(c, call, |inst| {
        saved::serialize(inst, call, FMUstate, serializedState as *mut u8, size)
    })
}

/// fmi2DeSerializeFMUstate: validates magic, version, length, checksum, layout, then the
/// content against this instance (GUID, the model's dimensions and ranges), then creates a
/// new state in `*FMUstate`.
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
    let call = "fmi2DeSerializeFMUstate";
    with(c, call, |inst| {
        saved::deserialize(inst, call, serializedState as *const u8, size, FMUstate)
    })
}
