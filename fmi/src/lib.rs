//! FMI co-simulation boundaries of hyperlpv, FMI 2.0 ([`fmi2`]: the 25 common and 9
//! co-simulation `fmi2*` functions) and FMI 3.0 ([`fmi3`]: every `fmi3*` function of the
//! standard, co-simulation implemented, the rest refused with a reason), with the exact C
//! types of each standard, generic over the model trait [`hyperlpv::fmu::FmuModel`]. One
//! shared library serves every model of the registry [`hyperlpv::fmu::models::MODELS`] in
//! both versions (as Reference-FMUs builds its FMI 2 and 3 FMUs from one model source):
//! the instantiate function recognizes the model by the GUID / instantiation token, which it
//! recomputes from the variable tables and the controller file it loads from `resources/`.
//! Nothing here names a model or a variable (docs/fmu.md §4).
//!
//! The version-specific layers are thin: C types ([`types`], [`fmi3::types`]), the exported
//! functions, and the state tables ([`fsm`]). Everything else is shared: the instance and
//! its state machine ([`instance`]), the pointer wrappers and guarded call with
//! `catch_unwind` (no panic crosses the C boundary; a caught panic returns Fatal and marks the
//! instance Fatal) and the bodies of the get/set and saved-state functions ([`boundary`]),
//! saved states ([`snapshot`]), the status codes ([`status`]), logging ([`log`]) and
//! resource locations ([`uri`]). There is no global mutable state: instances are independent
//! and may live in different threads.

#![allow(non_snake_case)]

pub mod boundary;
pub mod fmi2;
pub mod fmi3;
pub mod fsm;
pub mod instance;
pub mod log;
pub mod snapshot;
pub mod status;
pub mod types;
pub mod uri;

pub use crate::fmi2::cosim::*;
pub use crate::fmi2::lifecycle::*;
pub use crate::fmi2::state::*;
pub use crate::fmi2::variables::*;
pub use crate::types::*;
