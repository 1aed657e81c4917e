//! The variable table of `HypersonicLPVController` (the scheduled controller alone), in
//! modelDescription order, and its value-reference constants.

use crate::fmu::variables::{output, var, Causality::*, VarDef, VarType::*, Variability::*};

pub use crate::fmu::models::T_RANGE;

/// Value references of the controller-only FMU.
pub mod vr {
    /// Value reference of `temperature`.
    pub const TEMPERATURE: u32 = 0;
    /// Value reference of `alpha_measured`.
    pub const ALPHA_MEASURED: u32 = 1;
    /// Value reference of `alpha_desired`.
    pub const ALPHA_DESIRED: u32 = 2;
    /// Value reference of `controller_cmd`.
    pub const CONTROLLER_CMD: u32 = 10;
    /// Value reference of `scheduling`.
    pub const SCHEDULING: u32 = 100;
}

/// The controller-only FMU's variables.
#[rustfmt::skip]
pub static VARIABLES: &[VarDef] = &[
    var("temperature", vr::TEMPERATURE, Real, Input, Continuous, Some("Temperature"), Some("degF"),
        Some(0.0), Some(T_RANGE.0), Some(T_RANGE.1),
        "Structural temperature, the scheduling parameter", &[]),
    var("alpha_measured", vr::ALPHA_MEASURED, Real, Input, Continuous, Some("Angle"), Some("rad"),
        Some(0.0), None, None, "measured angle of attack (perturbation), y1", &[]),
    var("alpha_desired", vr::ALPHA_DESIRED, Real, Input, Continuous, Some("Angle"), Some("rad"),
        Some(0.0), None, None, "desired-model angle of attack, y2", &[]),
    var("scheduling", vr::SCHEDULING, Integer, Parameter, Fixed, Some("Scheduling"), None,
        Some(0.0), Some(0.0), Some(2.0),
        "which controller drives the loop: LPV = 0 (scheduled on temperature), FrozenLow = 1 (frozen at T = 0), FrozenHigh = 2 (frozen at T = 5000)", &[]),
    output("controller_cmd", vr::CONTROLLER_CMD, Some("Angle"), Some("rad"),
        "u, the controller output (adds to the elevon command)",
        &["temperature", "alpha_measured", "alpha_desired"]),
];
