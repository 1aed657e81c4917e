//! Subcommand implementations of the `hyperlpv` binary (thin: parse, call the library, print).

pub mod analyze;
pub mod fmu;
pub mod model;
pub mod report;
pub mod synth;

use crate::error::Result;
use crate::study::{analyze, Analysis, AnalyzeOptions, ScheduledLoop};

/// Default controller file written by `hyperlpv synth`.
pub const DEFAULT_CONTROLLER: &str = "target/controller.json";

/// A progress logger for long runs: timestamped lines on stderr (nothing when `quiet`).
pub fn progress_log(quiet: bool) -> impl FnMut(&str) {
    let t0 = std::time::Instant::now();
    move |s: &str| {
        if !quiet {
            eprintln!("[{:7.2} s] {s}", t0.elapsed().as_secs_f64());
        }
    }
}

/// Run the analysis of `sl` with one progress line per temperature on stderr.
pub fn analyze_with_progress(sl: &ScheduledLoop, opts: &AnalyzeOptions) -> Result<Analysis> {
    let start = std::time::Instant::now();
    eprintln!(
        "mu sweeps at {} temperatures ({} frequencies each, plus refinement) ...",
        opts.temperatures.len(),
        opts.grid.len()
    );
    analyze(sl, opts, |done, total, t| {
        eprintln!(
            "[{done}/{total}] mu sweep at T = {t} degF done ({:.1} s)",
            start.elapsed().as_secs_f64()
        );
    })
}
