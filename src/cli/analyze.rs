//! `hyperlpv analyze`: the robustness numbers of a controller file (certified gamma, frozen
//! norms, mu bounds and their frequencies per temperature, closed-loop modes), text or JSON.

use std::path::PathBuf;

use super::{analyze_with_progress, DEFAULT_CONTROLLER};
use crate::error::Result;
use crate::study::{open_controller, AnalyzeOptions};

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

/// Run `hyperlpv analyze`.
pub fn run(args: AnalyzeArgs) -> Result<()> {
    let sl = open_controller(&args.controller)?;
    let a = analyze_with_progress(&sl, &AnalyzeOptions::with_grids(args.coarse)?)?;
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
    match (a.gamma_certified, &a.certified_loop) {
        (Some(g), Some(l)) => {
            println!(
                "gamma_certified = {g:.6}   (synthesis LMI bound gamma_opt = {:.6})",
                a.gamma_opt
            );
            println!("  certified (re-checked on load, for any T(t)) for: {l}");
            println!(
                "  smallest slack over the rounding allowance: {:.3e}",
                a.certificate_min_slack.unwrap_or(f64::NAN)
            );
            println!(
                "  everything below is checked at frozen temperatures only (frozen norms, mu, modes)"
            );
        }
        _ => println!(
            "gamma_certified: none (test fixture, no certificate; gamma_opt field = {:.6})",
            a.gamma_opt
        ),
    }
    match &a.physical_loop_certificate {
        Some(c) => {
            println!(
                "FMU physical loop certificate ({}, {} vertices, re-checked on load): {}",
                c.loop_name, c.vertices, c.proves
            );
            println!("  loop: {}", c.description);
            println!(
                "  smallest slack over the rounding allowance: {:.3e}",
                c.min_slack
            );
        }
        None => println!(
            "FMU physical loop: no certificate in the file (its stability is checked at frozen \
             temperatures only)"
        ),
    }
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
