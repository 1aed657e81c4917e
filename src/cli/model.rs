//! `hyperlpv model`: the default model at a glance (Table 2 check beside the seed's values,
//! the augmented rigid-body poles, the generalized-plant dimensions), as text or JSON.

use std::io::Write;

use super::CliResult;
use crate::model::overview::{overview, Pole};
use crate::model::rigid;

/// Arguments of `hyperlpv model`.
#[derive(Debug, clap::Args)]
pub struct ModelArgs {
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Run `hyperlpv model`.
pub fn run(args: ModelArgs, out: &mut dyn Write) -> CliResult {
    let r = overview()?;
    if args.json {
        writeln!(
            out,
            "{}",
            serde_json::to_string_pretty(&r).expect("report serializes")
        )?;
        return Ok(());
    }
    writeln!(out, "Elastic mode (seed Table 2)")?;
    writeln!(
        out,
        "  {:>8} | {:>10} {:>9} | {:>10} {:>9}",
        "T degF", "omega Hz", "zeta", "seed Hz", "seed zeta"
    )?;
    for row in &r.table_2 {
        writeln!(
            out,
            "  {:>8.0} | {:>10.4} {:>9.5} | {:>10.1} {:>9.3}",
            row.temperature_deg_f, row.omega_hz, row.zeta, row.seed_omega_hz, row.seed_zeta
        )?;
    }
    writeln!(
        out,
        "  (the seed's Table 2 is rounded; its A_e(T) gives the left columns)"
    )?;
    writeln!(out)?;
    writeln!(
        out,
        "Rigid body (Parker et al. 2007, Mach 8, V = {} ft/s, alpha = {} deg)",
        rigid::TRIM_VELOCITY_FT_S,
        rigid::TRIM_ALPHA_DEG
    )?;
    let fmt = |p: &[Pole]| {
        p.iter()
            .map(|z| format!("{:+.6} {:+.6}j", z.re, z.im))
            .collect::<Vec<_>>()
            .join(", ")
    };
    writeln!(out, "  open-loop poles:  {}", fmt(&r.rigid_open_loop_poles))?;
    writeln!(
        out,
        "  augmented poles (k_alpha = {}, k_q = {}): {}",
        r.stability_augmentation[0],
        r.stability_augmentation[1],
        fmt(&r.rigid_augmented_poles)
    )?;
    writeln!(out, "  altitude h: pole at 0, a declared marginal state")?;
    writeln!(out)?;
    Ok(())
}
