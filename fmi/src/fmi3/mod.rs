//! The exported `fmi3*` functions (FMI 3.0): co-simulation implemented on the shared
//! framework, everything else refused with a logged reason. By group: [`lifecycle`]
//! (version, logging, instantiate, free, initialization, terminate, reset), [`variables`]
//! (get/set), [`state`] (FMU state), [`cosim`] (fmi3DoStep), [`refused`] (the functions of
//! capabilities these FMUs do not declare: model exchange, scheduled execution, event mode,
//! clocks, configuration mode, derivatives, dependencies). C types in [`types`].
//!
//! Where FMI 3 differs from FMI 2 here (docs/fmu.md §4): the experiment's times come with
//! fmi3EnterInitializationMode; `resourcePath` is a native path (a `file:` URI is accepted
//! too); the instance enters Step Mode at fmi3ExitInitializationMode (no event mode); getters
//! and setters carry `nValues`, which must equal the number of value references (every
//! variable is a scalar); the Enumeration `scheduling` is read and written as Int64.

pub mod cosim;
pub mod lifecycle;
pub mod refused;
pub mod state;
pub mod types;
pub mod variables;

use crate::boundary::with_instance;
use crate::instance::Instance;
use crate::status::Status;
use types::{fmi3Instance, fmi3Status};

/// Run `f` on the instance behind `instance` ([`with_instance`]) and return an `fmi3Status`.
///
/// # Safety
/// `instance` must be NULL or a pointer returned by fmi3InstantiateCoSimulation and not yet
/// freed.
pub(crate) unsafe fn with(
    instance: fmi3Instance,
    call: &str,
    f: impl FnOnce(&mut Instance) -> Status,
) -> fmi3Status {
    with_instance(instance, call, f).into()
}

/// Refuse `call` with `reason` (an unsupported capability), logged through the instance.
///
/// # Safety
/// As [`with`].
pub(crate) unsafe fn refuse(instance: fmi3Instance, call: &str, reason: &str) -> fmi3Status {
    with(instance, call, |inst| {
        inst.refuse(Status::Error, call, &format!("not supported: {reason}"))
    })
}
