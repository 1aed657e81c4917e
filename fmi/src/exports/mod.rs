//! The exported `fmi2*` functions, by group: [`lifecycle`] (version, logging, instantiate,
//! free, setup, initialization, terminate, reset), [`variables`] (get/set), [`state`] (FMU
//! state: get, set, free, serialize), [`cosim`] (step, cancel, status, and the unsupported
//! derivative functions). This module holds what they share: the instance and saved-state
//! wrappers with their tags, and the guarded call [`with`].

pub mod cosim;
pub mod lifecycle;
pub mod state;
pub mod variables;

use std::ffi::CStr;
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::instance::Instance;
use crate::snapshot::Snapshot;
use crate::types::fmi2Status::{self, *};
use crate::types::{fmi2Component, fmi2String};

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
pub(crate) unsafe fn with(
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
pub(crate) unsafe fn string(s: fmi2String) -> Option<String> {
    if s.is_null() {
        None
    } else {
        Some(CStr::from_ptr(s).to_string_lossy().into_owned())
    }
}
