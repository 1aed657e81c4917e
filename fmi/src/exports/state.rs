//! FMU state: get, set, free, serialize, deserialize. A saved state is the framework's part
//! (GUID, state machine, times) and the model's bytes ([`crate::snapshot::Snapshot`]).

use super::{with, SavedState, STATE_MAGIC};
use crate::fsm::Call;
use crate::instance::Instance;
use crate::snapshot::Snapshot;
use crate::types::fmi2Status::*;
use crate::types::*;

/// # Safety
/// `s` NULL or a pointer from fmi2GetFMUstate / fmi2DeSerializeFMUstate.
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
/// content against this instance (GUID, the model's dimensions and ranges:
/// [`Instance::validate`]), then creates a new state in `*FMUstate`.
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
