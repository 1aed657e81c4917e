//! `hyperlpv model` (placeholder: being written).
use crate::error::{Error, Result};

/// Arguments of `hyperlpv model`.
#[derive(Debug, clap::Args)]
pub struct ModelArgs {}

/// Run `hyperlpv model`.
pub fn run(_args: ModelArgs) -> Result<()> {
    Err(Error::invalid("command", "model is not implemented yet"))
}
