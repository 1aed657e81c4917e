//! `hyperlpv model`: the default model at a glance (Table 2 check beside the seed's values,
//! the augmented rigid-body poles, the generalized-plant dimensions), as text or JSON.

use serde::Serialize;

use crate::error::Result;
use crate::lti::modes::modes;
use crate::model::{elastic, rigid, HypersonicModel, RigidModel};

/// Arguments of `hyperlpv model`.
#[derive(Debug, clap::Args)]
pub struct ModelArgs {
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// One Table 2 row: this model's elastic mode beside the seed's printed value.
#[derive(Debug, Serialize)]
pub struct Table2Row {
    pub temperature_deg_f: f64,
    pub omega_hz: f64,
    pub zeta: f64,
    pub seed_omega_hz: f64,
    pub seed_zeta: f64,
}

/// A pole as (re, im), rad/s.
#[derive(Debug, Serialize)]
pub struct Pole {
    pub re: f64,
    pub im: f64,
}

/// The whole `model` report.
#[derive(Debug, Serialize)]
pub struct ModelReport {
    pub table_2: Vec<Table2Row>,
    pub stability_augmentation: [f64; 2],
    pub rigid_open_loop_poles: Vec<Pole>,
    pub rigid_augmented_poles: Vec<Pole>,
    pub rigid_modes: Vec<(f64, f64)>,
}

/// Build the report for the default model.
pub fn report() -> Result<ModelReport> {
    let m = HypersonicModel::default();
    let table_2 = elastic::SEED_TABLE_2
        .iter()
        .map(|&(t, f_seed, z_seed)| {
            let (f, z) = m.mode.mode(t);
            Table2Row {
                temperature_deg_f: t,
                omega_hz: f,
                zeta: z,
                seed_omega_hz: f_seed,
                seed_zeta: z_seed,
            }
        })
        .collect();
    let poles = |p: Vec<nalgebra::Complex<f64>>| {
        let mut v: Vec<Pole> = p.iter().map(|z| Pole { re: z.re, im: z.im }).collect();
        v.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
        v
    };
    let aug = m.rigid(RigidModel::Full)?;
    Ok(ModelReport {
        table_2,
        stability_augmentation: [rigid::K_ALPHA, rigid::K_Q],
        rigid_open_loop_poles: poles(rigid::open_loop().poles()),
        rigid_augmented_poles: poles(aug.poles()),
        rigid_modes: modes(&aug)?
            .iter()
            .map(|md| (md.freq_hz, md.zeta))
            .collect(),
    })
}

/// Run `hyperlpv model`.
pub fn run(args: ModelArgs) -> Result<()> {
    let r = report()?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&r).expect("report serializes")
        );
        return Ok(());
    }
    println!("Elastic mode (seed Table 2)");
    println!(
        "  {:>8} | {:>10} {:>9} | {:>10} {:>9}",
        "T degF", "omega Hz", "zeta", "seed Hz", "seed zeta"
    );
    for row in &r.table_2 {
        println!(
            "  {:>8.0} | {:>10.4} {:>9.5} | {:>10.1} {:>9.3}",
            row.temperature_deg_f, row.omega_hz, row.zeta, row.seed_omega_hz, row.seed_zeta
        );
    }
    println!("  (the seed's Table 2 is rounded; its A_e(T) gives the left columns)");
    println!();
    println!(
        "Rigid body (Parker et al. 2007, Mach 8, V = {} ft/s, alpha = {} deg)",
        rigid::TRIM_VELOCITY_FT_S,
        rigid::TRIM_ALPHA_DEG
    );
    let fmt = |p: &[Pole]| {
        p.iter()
            .map(|z| format!("{:+.6} {:+.6}j", z.re, z.im))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!("  open-loop poles:  {}", fmt(&r.rigid_open_loop_poles));
    println!(
        "  augmented poles (k_alpha = {}, k_q = {}): {}",
        r.stability_augmentation[0],
        r.stability_augmentation[1],
        fmt(&r.rigid_augmented_poles)
    );
    println!("  altitude h: pole at 0, a declared marginal state");
    println!();
    Ok(())
}
