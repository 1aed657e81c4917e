//! FMI 2.0 co-simulation boundary of hyperlpv: the 25 common and 9 co-simulation `fmi2*`
//! functions with the exact C types of the standard, generic over the model trait
//! [`hyperlpv::fmu::FmuModel`]. One shared library serves every model of the registry
//! [`hyperlpv::fmu::models::MODELS`]: `fmi2Instantiate` recognizes which one it is by the
//! GUID, which it recomputes from the variable tables and the controller file it loads from
//! `resources/`. Nothing here names a model or a variable.
//!
//! [`exports`] is the THIN boundary (pointer and state checks, `catch_unwind`: no panic
//! crosses the C boundary, a caught panic returns fmi2Fatal and marks the instance Fatal),
//! grouped as lifecycle, variables, FMU state and co-simulation; then safe Rust
//! ([`instance`], [`fsm`], [`snapshot`], [`log`], [`uri`]). There is no global mutable
//! state: instances are independent and may live in different threads.
//!
//! Unsupported capabilities (directional derivatives, input interpolation, output
//! derivatives, asynchronous steps) are exported and return fmi2Error with a logged reason.

#![allow(non_snake_case)]

pub mod exports;
pub mod fsm;
pub mod instance;
pub mod log;
pub mod snapshot;
pub mod types;
pub mod uri;

pub use crate::exports::cosim::*;
pub use crate::exports::lifecycle::*;
pub use crate::exports::state::*;
pub use crate::exports::variables::*;
pub use crate::types::*;
