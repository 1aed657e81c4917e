//! The FMUs of this library, apart from the C boundary (`fmi/`): the model trait
//! ([`model`]), the models themselves and their registry ([`models`]), the generic variable
//! vocabulary ([`variables`]), the GUID ([`guid`]), and, for the `hyperlpv` program only
//! (feature `cli`), the typed modelDescription.xml ([`description`]), the documentation
//! ([`documentation`]), the packaging into `.fmu` archives ([`package`]), the fmi-cross-check
//! packages ([`cross_check`]) and, in one module, all that depends on the platform: file names
//! and the build of the boundary library ([`platform`]).
//!
//! Nothing here depends on the SDP solver: the FMU's cdylib compiles this module with the
//! library's default features off.

#[cfg(feature = "cli")]
pub mod cross_check;
#[cfg(feature = "cli")]
pub mod description;
#[cfg(feature = "cli")]
pub mod documentation;
pub mod guid;
#[cfg(feature = "cli")]
pub mod icon;
pub mod model;
pub mod models;
#[cfg(feature = "cli")]
pub mod package;
#[cfg(feature = "cli")]
pub mod platform;
pub mod variables;

pub use model::{FmuModel, ModelError, ModelInfo, Phase, Resources};

/// Name of the controller file inside the FMU's `resources/` (its hash is in the GUID).
pub const CONTROLLER_FILE: &str = "controller.json";

/// Log categories of the FMUs: (name, description).
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logStatusWarning", "Warnings"),
    (
        "logStatusDiscard",
        "Refused input values (out of range or non-finite): Discard",
    ),
    (
        "logStatusError",
        "Errors: wrong state, NULL pointers, unknown value references, bad resources",
    ),
    (
        "logStatusFatal",
        "Fatal errors (internal failures caught at the boundary)",
    ),
    (
        "logCalls",
        "Every call that succeeded, with its state (debug)",
    ),
];

/// DefaultExperiment (start, stop, step), docs/fmu.md §1.
pub const DEFAULT_EXPERIMENT: (f64, f64, f64) = (0.0, 10.0, 1e-3);
