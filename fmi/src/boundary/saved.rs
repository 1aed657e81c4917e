//! The saved-state functions of both versions (FMI 2: `fmi2GetFMUstate` ...; FMI 3:
//! `fmi3GetFMUState` ...; the same semantics, only the names and byte types differ): a saved
//! state is the framework's part (GUID, state machine, times) and the model's bytes
//! ([`crate::snapshot::Snapshot`]). `call` is the C name, for messages.

use std::ffi::c_void;

use super::{SavedState, STATE_MAGIC};
use crate::fsm::Call;
use crate::instance::Instance;
use crate::snapshot::Snapshot;
use crate::status::Status::{self, *};

/// # Safety
/// `s` NULL or a pointer from [`get`] / [`deserialize`].
unsafe fn saved<'a>(
    inst: &Instance,
    call: &str,
    s: *mut c_void,
) -> Result<&'a mut SavedState, Status> {
    if s.is_null() {
        return Err(inst.refuse(Error, call, "FMUstate is NULL"));
    }
    let st = &mut *(s as *mut SavedState);
    if st.magic != STATE_MAGIC {
        return Err(inst.refuse(
            Error,
            call,
            "FMUstate was not created by this FMU (or was freed)",
        ));
    }
    Ok(st)
}

fn boxed(snap: Snapshot) -> *mut c_void {
    Box::into_raw(Box::new(SavedState {
        magic: STATE_MAGIC,
        snap,
    })) as *mut c_void
}

/// Get: allocates a new state when `*state` is NULL, else overwrites it.
///
/// # Safety
/// `state` NULL or pointing to NULL or to a state of this FMU.
pub unsafe fn get(inst: &mut Instance, call: &str, state: *mut *mut c_void) -> Status {
    if let Err(s) = inst.check(Call::GetFmuState, call) {
        return s;
    }
    if state.is_null() {
        return inst.refuse(Error, call, "FMUstate is NULL");
    }
    let snap = inst.snapshot();
    if (*state).is_null() {
        *state = boxed(snap);
    } else {
        match saved(inst, call, *state) {
            Ok(st) => st.snap = snap,
            Err(s) => return s,
        }
    }
    OK
}

/// Set (restore).
///
/// # Safety
/// `state` from [`get`] / [`deserialize`] (or anything: it is checked).
pub unsafe fn set(inst: &mut Instance, call: &str, state: *mut c_void) -> Status {
    if let Err(s) = inst.check(Call::FmuState, call) {
        return s;
    }
    let st = match saved(inst, call, state) {
        Ok(st) => st,
        Err(s) => return s,
    };
    match inst.restore(&st.snap) {
        Ok(()) => OK,
        Err(e) => inst.refuse(Error, call, &e),
    }
}

/// Free `*state` and set it to NULL (a NULL `*state` is accepted).
///
/// # Safety
/// `state` NULL or valid.
pub unsafe fn free(inst: &mut Instance, call: &str, state: *mut *mut c_void) -> Status {
    if let Err(s) = inst.check(Call::FmuState, call) {
        return s;
    }
    if state.is_null() {
        return inst.refuse(Error, call, "FMUstate is NULL");
    }
    if (*state).is_null() {
        return OK;
    }
    if let Err(s) = saved(inst, call, *state) {
        return s;
    }
    let p = *state as *mut SavedState;
    (*p).magic = 0;
    drop(Box::from_raw(p));
    *state = std::ptr::null_mut();
    OK
}

/// The serialized size of a saved state.
///
/// # Safety
/// `size` NULL or valid.
pub unsafe fn size(
    inst: &mut Instance,
    call: &str,
    state: *mut c_void,
    size: *mut usize,
) -> Status {
    if let Err(s) = inst.check(Call::FmuState, call) {
        return s;
    }
    if size.is_null() {
        return inst.refuse(Error, call, "size is NULL");
    }
    match saved(inst, call, state) {
        Ok(st) => {
            *size = st.snap.to_bytes().len();
            OK
        }
        Err(s) => s,
    }
}

/// Serialize into `buffer`, which must be exactly the size [`size`] reported.
///
/// # Safety
/// `buffer` NULL or holding `len` bytes.
pub unsafe fn serialize(
    inst: &mut Instance,
    call: &str,
    state: *mut c_void,
    buffer: *mut u8,
    len: usize,
) -> Status {
    if let Err(s) = inst.check(Call::FmuState, call) {
        return s;
    }
    if buffer.is_null() {
        return inst.refuse(Error, call, "serializedState is NULL");
    }
    let st = match saved(inst, call, state) {
        Ok(st) => st,
        Err(s) => return s,
    };
    let bytes = st.snap.to_bytes();
    if bytes.len() != len {
        return inst.refuse(
            Error,
            call,
            &format!("buffer of {len} bytes, the state needs {}", bytes.len()),
        );
    }
    std::ptr::copy_nonoverlapping(bytes.as_ptr(), buffer, len);
    OK
}

/// Deserialize: validates magic, version, length, checksum, layout, then the content against
/// this instance (GUID, the model's dimensions and ranges: [`Instance::validate`]), then
/// creates a new state in `*state`.
///
/// # Safety
/// `buffer` NULL or holding `len` bytes; `state` NULL or valid.
pub unsafe fn deserialize(
    inst: &mut Instance,
    call: &str,
    buffer: *const u8,
    len: usize,
    state: *mut *mut c_void,
) -> Status {
    if let Err(s) = inst.check(Call::FmuState, call) {
        return s;
    }
    if buffer.is_null() || state.is_null() {
        return inst.refuse(Error, call, "serializedState or FMUstate is NULL");
    }
    let bytes = std::slice::from_raw_parts(buffer, len);
    let snap = match Snapshot::from_bytes(bytes) {
        Ok(s) => s,
        Err(e) => return inst.refuse(Error, call, &e),
    };
    if let Err(e) = inst.validate(&snap) {
        return inst.refuse(Error, call, &e);
    }
    *state = boxed(snap);
    OK
}
