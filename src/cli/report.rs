//! `hyperlpv report`: the paper-reproduction report (figures and summaries) of a controller.

use std::io::Write;
use std::path::PathBuf;

use super::{analyze_with_progress, CliResult, DEFAULT_CONTROLLER};
use crate::study::{open_controller, AnalyzeOptions};

/// Arguments of `hyperlpv report`.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// Controller file (from `hyperlpv synth`).
    #[arg(long, default_value = DEFAULT_CONTROLLER)]
    pub controller: PathBuf,
    /// Output directory.
    #[arg(long, default_value = "target/report")]
    pub out: PathBuf,
    /// Coarse grids (3 temperatures, 60 frequencies), used by CI.
    #[arg(long)]
    pub coarse: bool,
}

/// Run `hyperlpv report`.
pub fn run(args: ReportArgs, out: &mut dyn Write) -> CliResult {
    let sl = open_controller(&args.controller)?;
    let a = analyze_with_progress(&sl, &AnalyzeOptions::with_grids(args.coarse)?)?;
    let s = crate::report::generate(&args.out, &sl, &a)?;
    writeln!(out, "| item | seed value | this project |")?;
    writeln!(out, "|---|---|---|")?;
    for r in &s.rows {
        writeln!(out, "| {} | {} | {} |", r.item, r.seed, r.this_project)?;
    }
    writeln!(out, "report written to {}", args.out.display())?;
    Ok(())
}
