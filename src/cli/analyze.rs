//! `hyperlpv analyze`: the robustness numbers of a controller file (certified gamma, frozen
//! norms, mu bounds and their frequencies per temperature, closed-loop modes), text or JSON.

use std::path::PathBuf;

use crate::controller::ControllerFile;
use crate::error::{Error, Result};
use crate::study::{analyze, Analysis, AnalyzeOptions, ScheduledLoop};

/// Default controller file written by `hyperlpv synth`.
pub const DEFAULT_CONTROLLER: &str = "target/controller.json";

/// Arguments of `hyperlpv analyze`.
#[derive(Debug, clap::Args)]
pub struct AnalyzeArgs {
    /// Controller file (from `hyperlpv synth`).
    #[arg(long, default_value = DEFAULT_CONTROLLER)]
    pub controller: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Coarse grids (3 temperatures, 60 frequencies): a quick look, used by CI.
    #[arg(long)]
    pub coarse: bool,
}

/// Read and open a controller file, with a hint when it is missing.
pub fn open_controller(path: &PathBuf) -> Result<ScheduledLoop> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.display().to_string(),
        reason: format!("{e} (run `hyperlpv synth` first, or pass --controller FILE)"),
    })?;
    ScheduledLoop::new(ControllerFile::from_json(&text)?)
}

/// The analysis options for `coarse` or the full SPEC 4 grids.
pub fn options(coarse: bool) -> Result<AnalyzeOptions> {
    let mut o = AnalyzeOptions::default();
    if coarse {
        o.temperatures = vec![0.0, 2500.0, 5000.0];
        o.grid = crate::analysis::log_grid(1e-2, 1e3, 60)?;
    }
    Ok(o)
}

/// Run the analysis with progress lines on stderr.
pub fn run_analysis(sl: &ScheduledLoop, opts: &AnalyzeOptions) -> Result<Analysis> {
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

/// Run `hyperlpv analyze`.
pub fn run(args: AnalyzeArgs) -> Result<()> {
    let sl = open_controller(&args.controller)?;
    let a = run_analysis(&sl, &options(args.coarse)?)?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&a).expect("analysis serializes")
        );
        return Ok(());
    }
    println!(
        "controller: {} (order {})",
        args.controller.display(),
        a.controller_order
    );
    println!(
        "gamma_certified = {:.6}   (synthesis LMI bound gamma_opt = {:.6})",
        a.gamma_certified, a.gamma_opt
    );
    println!();
    println!(
        "{:>8} | {:>9} {:>9} {:>11} | {:>11} | {:>17} | {:>17}",
        "T degF",
        "mu upper",
        "mu lower",
        "peak rad/s",
        "frozen Hinf",
        "closed loop Hz/z",
        "open loop Hz/z"
    );
    for i in 0..a.temperatures.len() {
        println!(
            "{:>8.0} | {:>9.4} {:>9.4} {:>11.3} | {:>11.4} | {:>8.3} {:>8.4} | {:>8.3} {:>8.4}",
            a.temperatures[i],
            a.mu_upper_peak[i],
            a.mu_lower_peak[i],
            a.mu_peak_frequency_rad_s[i],
            a.frozen_hinf[i],
            a.closed_loop_mode_hz[i],
            a.closed_loop_damping[i],
            a.open_loop_mode_hz[i],
            a.open_loop_damping[i]
        );
    }
    for n in &a.notes {
        println!("note: {n}");
    }
    Ok(())
}
