//! What the FMI 2 and FMI 3 boundaries share (docs/fmu.md §4): the instance and saved-state
//! wrappers behind the C pointers with their tags, the guarded call [`with_instance`] (NULL
//! or foreign pointer -> Error, panic -> Fatal, `logCalls` trace of a call that succeeded),
//! and the version-independent bodies of the saved-state and get/set functions
//! ([`saved`], [`values`]). The `fmi2*` and `fmi3*` exports are thin wrappers over these.

pub mod saved;
pub mod values;

use std::ffi::{c_char, c_void, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::instance::Instance;
use crate::snapshot::Snapshot;
use crate::status::Status;

/// Tag at the start of every instance, checked on each call (catches stale pointers early).
pub(crate) const INSTANCE_MAGIC: u64 = 0x484c_5056_494e_5354; // "HLPVINST"
/// Tag of saved states.
pub(crate) const STATE_MAGIC: u64 = 0x484c_5056_5354_4154; // "HLPVSTAT"

#[repr(C)]
pub(crate) struct Component {
    pub(crate) magic: u64,
    pub(crate) inst: Instance,
}

#[repr(C)]
pub(crate) struct SavedState {
    pub(crate) magic: u64,
    pub(crate) snap: Snapshot,
}

/// The instance as the C pointer the host holds.
pub(crate) fn into_handle(inst: Instance) -> *mut c_void {
    Box::into_raw(Box::new(Component {
        magic: INSTANCE_MAGIC,
        inst,
    })) as *mut c_void
}

/// Free an instance (NULL and foreign pointers are ignored).
///
/// # Safety
/// `c` NULL or from [`into_handle`], not yet freed.
pub(crate) unsafe fn free_handle(c: *mut c_void) {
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

fn panic_text(e: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = e.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = e.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic".to_string()
    }
}

/// Run `f` on the instance behind `c`: NULL / foreign pointer -> Error, panic -> Fatal (the
/// instance is marked Fatal). A call that returns OK is traced under `logCalls` AFTER it
/// ran, with the state it was called in and the one it left; a refused call logs only its
/// error (issue 14: no `[OK]` line before an `[ERROR]`).
///
/// # Safety
/// `c` must be NULL or a pointer returned by an instantiate function and not yet freed.
pub(crate) unsafe fn with_instance(
    c: *mut c_void,
    call: &str,
    f: impl FnOnce(&mut Instance) -> Status,
) -> Status {
    if c.is_null() {
        return Status::Error;
    }
    let comp = &mut *(c as *mut Component);
    if comp.magic != INSTANCE_MAGIC {
        return Status::Error;
    }
    let before = comp.inst.state();
    match catch_unwind(AssertUnwindSafe(|| f(&mut comp.inst))) {
        Ok(s) => {
            if s == Status::OK {
                comp.inst.trace(call, before);
            }
            s
        }
        Err(e) => {
            let text = panic_text(&*e);
            let _ = catch_unwind(AssertUnwindSafe(|| comp.inst.set_fatal(call, &text)));
            Status::Fatal
        }
    }
}

/// # Safety
/// `s` must be NULL or NUL-terminated.
pub(crate) unsafe fn string(s: *const c_char) -> Option<String> {
    if s.is_null() {
        None
    } else {
        Some(CStr::from_ptr(s).to_string_lossy().into_owned())
    }
}
