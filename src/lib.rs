//! hyperlpv: LPV modeling, gain-scheduled H-infinity synthesis, robustness analysis and
//! FMI 2.0 export for structural dynamics with aerothermoelastic effects
//! (Lind, "Linear Parameter-Varying Modeling and Control of Structural Dynamics with
//! Aerothermoelastic Effects"). The methods are described in `docs/` (index `docs/README.md`).
//!
//! Module map (one idea each; features in brackets):
//! - [`error`]: the one error type; refusals name the field at fault;
//! - [`lti`]: linear time-invariant toolkit: state space, dense helpers (`linalg`), transfer
//!   functions, interconnections with the one closed-loop builder `ops::lft_lower`, Lyapunov
//!   equations, balancing, modes, H-infinity norm, matrix exponential;
//! - [`lpv`]: the parameter box and the one parameter-varying system type `VertexSystem`
//!   (plus the affine form and the LFT, modal and second-order modeling routes);
//! - [`model`]: the hypersonic vehicle example, every number once with its provenance;
//! - [`interconnect`]: the generalized plant of the hypersonic design (docs/interconnection.md);
//! - [`sdp`]: the LMI layer over Clarabel and its typed solver status [`sdp` for the solver];
//! - [`synthesis`]: polytopic LPV H-infinity synthesis by stage, and the independent
//!   certificate [`sdp`];
//! - [`design`]: the application layer of a synthesis run: design file, pipeline with
//!   verification, controller-file export, summary [`sdp`];
//! - [`certificate`]: a stored certificate (P, claim, margins) and its re-check on load;
//! - [`controller`]: the controller file, the interface between synthesis, analysis and FMUs;
//! - [`analysis`]: mixed real/complex mu bounds and sweeps [`sdp`];
//! - [`sim`]: the closed-loop simulation core of the FMUs and the report;
//! - [`study`]: the robustness study of a controller file [`sdp`]; [`report`]: its figures
//!   and summaries [`sdp`, `report`];
//! - [`fmu`]: the FMU model trait, the models in their own rooms, the GUID, and (binary only)
//!   modelDescription, documentation and packaging; the C boundary is the `fmi/` crate;
//! - [`files`]: atomic file output;
//! - `cli`: the `hyperlpv` program's subcommands, thin [`cli`].

#![warn(missing_docs)]

pub mod error;
pub mod lpv;
pub mod lti;
pub mod model;
pub mod robust;

pub use error::{Error, Result};
#[cfg(feature = "sdp")]
pub mod analysis;
pub mod certificate;
#[cfg(feature = "cli")]
pub mod cli;
pub mod controller;
#[cfg(feature = "sdp")]
pub mod design;
pub mod files;
pub mod fmu;
pub mod interconnect;
#[cfg(feature = "sdp")]
pub mod plant_file;
pub mod rate_certificate;
#[cfg(all(feature = "sdp", feature = "report"))]
pub mod report;
pub mod sdp;
pub mod sim;
#[cfg(feature = "sdp")]
pub mod study;
#[cfg(feature = "sdp")]
pub mod synthesis;
pub mod system;
