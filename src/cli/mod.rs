//! Subcommand implementations of the `hyperlpv` binary (thin: parse, call the library, print).

pub mod fmu;
pub mod model;
pub mod synth;
