//! The exported `fmi2*` functions (FMI 2.0 co-simulation), by group: [`lifecycle`]
//! (version, logging, instantiate, free, setup, initialization, terminate, reset),
//! [`variables`] (get/set), [`state`] (FMU state: get, set, free, serialize), [`cosim`]
//! (step, cancel, status, and the unsupported derivative functions). Thin wrappers over
//! [`crate::boundary`] and [`crate::instance`]; this module holds the guarded call [`with`]
//! that converts the framework's status into `fmi2Status`.

pub mod cosim;
pub mod lifecycle;
pub mod state;
pub mod variables;

use crate::boundary::with_instance;
use crate::instance::Instance;
use crate::status::Status;
use crate::types::{fmi2Component, fmi2Status};

/// Run `f` on the instance behind `c` ([`with_instance`]) and return an `fmi2Status`.
///
/// # Safety
/// `c` must be NULL or a pointer returned by fmi2Instantiate and not yet freed.
pub(crate) unsafe fn with(
    c: fmi2Component,
    call: &str,
    f: impl FnOnce(&mut Instance) -> Status,
) -> fmi2Status {
    with_instance(c, call, f).into()
}
