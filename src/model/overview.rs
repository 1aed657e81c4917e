//! An overview of the default model (what `hyperlpv model` prints): the elastic mode at the
//! seed's Table 2 temperatures beside the seed's rounded values, the stability augmentation,
//! and the rigid-body poles (docs/model.md).

use serde::Serialize;

use crate::error::Result;
use crate::lti::modes::modes;
use crate::model::{elastic, rigid, HypersonicModel, RigidModel};

/// One Table 2 row: this model's elastic mode beside the seed's printed value.
#[derive(Debug, Serialize)]
pub struct Table2Row {
    /// Temperature (degF).
    pub temperature_deg_f: f64,
    /// This model's elastic-mode frequency (Hz).
    pub omega_hz: f64,
    /// This model's elastic-mode damping ratio.
    pub zeta: f64,
    /// The seed's printed (rounded) frequency (Hz).
    pub seed_omega_hz: f64,
    /// The seed's printed (rounded) damping ratio.
    pub seed_zeta: f64,
}

/// A pole as (re, im), rad/s.
#[derive(Debug, Serialize)]
pub struct Pole {
    /// Real part (1/s).
    pub re: f64,
    /// Imaginary part (rad/s).
    pub im: f64,
}

/// What `hyperlpv model` shows: Table 2 beside the seed, the stability augmentation and the
/// rigid-body poles and modes.
#[derive(Debug, Serialize)]
pub struct ModelOverview {
    /// The seed's Table 2 temperatures.
    pub table_2: Vec<Table2Row>,
    /// [k_alpha, k_q] of the stability augmentation.
    pub stability_augmentation: [f64; 2],
    /// Poles of the unaugmented rigid body.
    pub rigid_open_loop_poles: Vec<Pole>,
    /// Poles of the augmented rigid body.
    pub rigid_augmented_poles: Vec<Pole>,
    /// (frequency Hz, damping) of the augmented rigid body's modes.
    pub rigid_modes: Vec<(f64, f64)>,
}

/// The overview of the default model.
pub fn overview() -> Result<ModelOverview> {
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
    Ok(ModelOverview {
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
