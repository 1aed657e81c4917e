//! hyperlpv: LPV modeling, gain-scheduled H-infinity synthesis, robustness analysis and
//! FMI 2.0 export for structural dynamics with aerothermoelastic effects
//! (Lind, "Linear Parameter-Varying Modeling and Control of Structural Dynamics with
//! Aerothermoelastic Effects").
//!
//! Module map (one idea each):
//! - [`lti`]: linear time-invariant toolkit (state space, transfer functions,
//!   interconnections, H-infinity norm, matrix exponential, balancing);
//! - [`lpv`]: affine parameter-dependent state space, parameter boxes, LFT form, and the
//!   modal and second-order modeling routes of the seed;
//! - [`model`]: the hypersonic vehicle example, every number once with provenance.

pub mod error;
pub mod lpv;
pub mod lti;
pub mod model;

pub use error::{Error, Result};
#[cfg(feature = "sdp")]
pub mod analysis;
#[cfg(feature = "cli")]
pub mod cli;
pub mod controller;
#[cfg(feature = "sdp")]
pub mod design;
pub mod files;
pub mod fmu;
pub mod interconnect;
#[cfg(all(feature = "sdp", feature = "report"))]
pub mod report;
pub mod sdp;
pub mod sim;
#[cfg(feature = "sdp")]
pub mod study;
#[cfg(feature = "sdp")]
pub mod synthesis;
