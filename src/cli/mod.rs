//! Subcommand implementations of the `hyperlpv` binary (thin: parse, call the library, print).

pub mod analyze;
pub mod fmu;
pub mod model;
pub mod report;
pub mod synth;
