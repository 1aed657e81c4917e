//! `hyperlpv fmu` (placeholder: being written).
use crate::error::{Error, Result};

/// Arguments of `hyperlpv fmu`.
#[derive(Debug, clap::Args)]
pub struct FmuArgs {}

/// Run `hyperlpv fmu`.
pub fn run(_args: FmuArgs) -> Result<()> {
    Err(Error::invalid("command", "fmu is not implemented yet"))
}
