//! `hyperlpv synth [--config design.toml] [--out PATH]`: synthesize, certify, verify and write
//! the controller file. The pipeline is [`crate::design`]; this file parses and prints.

use std::io::Write;
use std::path::PathBuf;

use super::CliResult;

/// Arguments of `hyperlpv synth`.
#[derive(Debug, clap::Args)]
pub struct SynthArgs {
    /// Design file (TOML, see examples/design.toml); defaults to the default design.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output controller file.
    #[arg(long, default_value = "target/controller.json")]
    pub out: PathBuf,
    /// Print no progress lines.
    #[arg(long)]
    pub quiet: bool,
}

/// Run `hyperlpv synth`.
pub fn run(args: SynthArgs, out: &mut dyn Write) -> CliResult {
    let setup = crate::design::load_setup(args.config.as_deref())?;
    let outcome = crate::design::run_design(&setup, &mut super::progress_log(args.quiet))?;
    let mut text = outcome.file.to_json();
    text.push('\n');
    crate::files::write_atomically(&args.out, &text)?;
    writeln!(
        out,
        "hyperlpv synth: certified design ({} rigid model)",
        setup.plant.rigid.name()
    )?;
    write!(out, "{}", crate::design::summary(&outcome))?;
    writeln!(out, "  controller file: {}", args.out.display())?;
    Ok(())
}
