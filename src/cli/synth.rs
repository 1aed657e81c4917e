//! `hyperlpv synth` (placeholder: being written).
use crate::error::{Error, Result};

/// Arguments of `hyperlpv synth`.
#[derive(Debug, clap::Args)]
pub struct SynthArgs {}

/// Run `hyperlpv synth`.
pub fn run(_args: SynthArgs) -> Result<()> {
    Err(Error::invalid("command", "synth is not implemented yet"))
}
