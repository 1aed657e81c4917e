//! The design file: a TOML description of a synthesis run, validated into a [`DesignSetup`].
//!
//! Every key is optional (the default is the project's default design, `examples/design.toml`
//! lists them all) and unknown keys are refused. Every refusal names the key:
//!
//! ```toml
//! rigid_synthesis_model = "short_period"   # or "four_state" (V, alpha, theta, q)
//! temperature_range = [0.0, 5000.0]        # degF, the parameter box
//! pole_region = true                       # false switches the disk constraint off
//! disk_radius_rad_s = 1.0e4
//! backoff = 0.05                           # eps of the re-solve at (1 + eps) gamma_opt
//! kappa = 1.0e4                            # X, Y <= kappa I in the back-off problem
//! grid_points = 51                         # frozen-T verification grid
//! method = "decoupled"                     # or "joint" (change of variables throughout)
//! [uncertainty]
//! damping = 0.20                           # on r(T)
//! frequency = 0.05                         # on i(T)
//! mode_shape = 0.05                        # W_c
//! [weights]
//! w_n = 0.01                               # noise on the measured alpha
//! w_n_desired = 0.01                       # noise on alpha_desired (default: w_n; > 0)
//! w_p = { zeros = [-100.0, -0.01], poles = [-1.0, -1.0], gain = 1.0 }
//! w_k = { zeros = [-25.0, -1.0], poles = [-1000.0, -0.03], gain = 100.0 }
//! [desired]
//! frequency_hz = 2.6
//! damping = 0.23
//! ```

use std::path::Path;

use serde::Deserialize;

use crate::error::{Error, Result};
use crate::interconnect::InterconnectionDesign;
use crate::model::{
    checks, DesiredMode, HypersonicModel, RigidModel, UncertaintyLevels, Weights, Zpk,
};
use crate::synthesis::SynthesisOptions;

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct UncertaintyCfg {
    damping: Option<f64>,
    frequency: Option<f64>,
    mode_shape: Option<f64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct WeightsCfg {
    w_n: Option<f64>,
    w_n_desired: Option<f64>,
    w_p: Option<Zpk>,
    w_k: Option<Zpk>,
}

/// The `[robust]` table: scaled D-K synthesis (docs/synthesis.md §12.6). `method` here
/// selects the robust method; the top-level `method` keeps its meaning (how the synthesis
/// LMIs are organized in every K-step).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobustCfg {
    method: Option<String>,
    max_iterations: Option<usize>,
    tolerance: Option<f64>,
}

/// The `[rate_bounded]` table: the rate-bounded grid design (issue 13, docs/synthesis.md
/// §13.7).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct RateCfg {
    temperature_rate_bound_degF_s: Option<f64>,
    variant: Option<String>,
    grid_points: Option<usize>,
    basis: Option<Vec<String>>,
}

/// The validated `[rate_bounded]` table.
#[derive(Debug, Clone, PartialEq)]
#[allow(non_snake_case)]
pub struct RateDesign {
    /// `|dT/dt| <= temperature_rate_bound_degF_s` (degF/s), the rate box of the design.
    pub temperature_rate_bound_degF_s: f64,
    /// Synthesis grid: this many equally spaced temperatures over the box (>= 2).
    pub grid_points: usize,
    /// The basis of X(t) as powers of the normalized temperature `t = (T - T_mid) / T_half`
    /// (`"1"` = 0, `"T"` = 1, `"T^2"` = 2); spans the same functions as the powers of T.
    pub basis_powers: Vec<u32>,
}

/// Default synthesis grid of the rate-bounded design (issue 13: 11 points).
pub const RATE_GRID_POINTS: usize = 11;

fn rate_design(r: &RateCfg) -> Result<RateDesign> {
    let b = r.temperature_rate_bound_degF_s.ok_or_else(|| {
        Error::invalid(
            "rate_bounded.temperature_rate_bound_degF_s",
            "missing: the rate-bounded design needs the rate bound (degF/s)",
        )
    })?;
    let b = positive("rate_bounded.temperature_rate_bound_degF_s", Some(b), 0.0)?;
    match r.variant.as_deref().unwrap_or("rate_free") {
        "rate_free" => {}
        "full" => {
            return Err(Error::invalid(
                "rate_bounded.variant",
                "\"full\" makes the controller depend on dT/dt, which the FMU does not measure; \
                 the design TOML offers \"rate_free\" (use `synth --plant` with a plant file \
                 for the full variant)",
            ))
        }
        other => {
            return Err(Error::invalid(
                "rate_bounded.variant",
                format!("expected \"rate_free\", got {other:?}"),
            ))
        }
    }
    let grid_points = r.grid_points.unwrap_or(RATE_GRID_POINTS);
    if !(2..=201).contains(&grid_points) {
        return Err(Error::invalid(
            "rate_bounded.grid_points",
            format!("need 2 to 201, got {grid_points}"),
        ));
    }
    let names = r
        .basis
        .clone()
        .unwrap_or_else(|| vec!["1".to_string(), "T".to_string()]);
    let mut basis_powers = Vec::new();
    for n in &names {
        let t: String = n.chars().filter(|c| !c.is_whitespace()).collect();
        let p = match t.as_str() {
            "1" => 0,
            "T" | "temperature" => 1,
            "T^2" | "temperature^2" => 2,
            _ => {
                return Err(Error::invalid(
                    "rate_bounded.basis",
                    format!("unknown term {n:?}: expected \"1\", \"T\" or \"T^2\""),
                ))
            }
        };
        if basis_powers.contains(&p) {
            return Err(Error::invalid(
                "rate_bounded.basis",
                format!("term {n:?} given twice"),
            ));
        }
        basis_powers.push(p);
    }
    if !basis_powers.contains(&0) {
        return Err(Error::invalid(
            "rate_bounded.basis",
            "must contain \"1\" (the rate-free variant holds Y constant)",
        ));
    }
    Ok(RateDesign {
        temperature_rate_bound_degF_s: b,
        grid_points,
        basis_powers,
    })
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct DesiredCfg {
    frequency_hz: Option<f64>,
    damping: Option<f64>,
}

/// The design file as parsed (every key optional; the defaults are the default design).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignConfig {
    rigid_synthesis_model: Option<String>,
    temperature_range: Option<[f64; 2]>,
    pole_region: Option<bool>,
    disk_radius_rad_s: Option<f64>,
    backoff: Option<f64>,
    kappa: Option<f64>,
    grid_points: Option<usize>,
    method: Option<String>,
    #[serde(default)]
    uncertainty: UncertaintyCfg,
    #[serde(default)]
    weights: WeightsCfg,
    #[serde(default)]
    desired: DesiredCfg,
    robust: Option<RobustCfg>,
    rate_bounded: Option<RateCfg>,
}

/// A validated design: the plant description and the synthesis options.
#[derive(Debug, Clone)]
pub struct DesignSetup {
    /// The vehicle model, rigid synthesis model and parameter box of the generalized plant.
    pub plant: InterconnectionDesign,
    /// Method, back-off, disk radius and solver bounds of the synthesis.
    pub options: SynthesisOptions,
    /// The temperature box (degF).
    pub temperature_range: [f64; 2],
    /// Number of frozen temperatures of the verification grid (>= 3: ends and interior).
    pub grid_points: usize,
    /// Scaled D-K iteration (the `[robust]` table with `method = "dk"`); `None`: the
    /// unscaled synthesis.
    pub robust: Option<crate::synthesis::dk::DkOptions>,
    /// The rate-bounded grid design (the `[rate_bounded]` table); `None`: the quadratic design.
    pub rate: Option<RateDesign>,
}

fn nonneg(key: &str, v: Option<f64>, default: f64) -> Result<f64> {
    checks::nonneg(key, v.unwrap_or(default))
}

fn positive(key: &str, v: Option<f64>, default: f64) -> Result<f64> {
    checks::positive(key, v.unwrap_or(default))
}

/// `weights.w_n_desired` (default: `w_n`); 0 is refused: the alpha_desired row of D21 would
/// be zero, D21 would lose row rank and the synthesis problem would be singular.
fn w_n_desired(v: Option<f64>, w_n: f64) -> Result<f64> {
    match v {
        None => Ok(w_n),
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        Some(x) => Err(Error::invalid(
            "weights.w_n_desired",
            format!(
                "must be finite and > 0, got {x}: with 0 the alpha_desired row of D21 is zero, \
                 D21 loses row rank and the H-infinity problem is singular"
            ),
        )),
    }
}

fn zpk(key: &str, z: Option<Zpk>, default: Zpk) -> Result<Zpk> {
    let z = z.unwrap_or(default);
    for (part, vals) in [("zeros", &z.zeros), ("poles", &z.poles)] {
        if let Some(v) = vals.iter().find(|v| !v.is_finite()) {
            return Err(Error::invalid(
                format!("{key}.{part}"),
                format!("non-finite value {v}"),
            ));
        }
    }
    if !z.gain.is_finite() {
        return Err(Error::invalid(
            format!("{key}.gain"),
            format!("non-finite value {}", z.gain),
        ));
    }
    checks::stable_weight(&format!("{key}.poles"), &z.tf(key)?)?;
    Ok(z)
}

/// The D-K options of a `[robust]` table, naming the key in every refusal.
fn robust_options(
    r: &RobustCfg,
    synthesis: &SynthesisOptions,
) -> Result<crate::synthesis::dk::DkOptions> {
    let d = crate::synthesis::dk::DkOptions::default();
    match r.method.as_deref() {
        Some("dk") => {}
        other => {
            return Err(Error::invalid(
                "robust.method",
                format!("expected \"dk\" (scaled D-K iteration), got {other:?}"),
            ))
        }
    }
    let max_iterations = r.max_iterations.unwrap_or(d.max_iterations);
    if !(1..=50).contains(&max_iterations) {
        return Err(Error::invalid(
            "robust.max_iterations",
            format!("need 1..=50, got {max_iterations}"),
        ));
    }
    let tolerance = nonneg("robust.tolerance", r.tolerance, d.tolerance)?;
    Ok(crate::synthesis::dk::DkOptions {
        max_iterations,
        tolerance,
        synthesis: SynthesisOptions {
            explicit_vertices: d.synthesis.explicit_vertices,
            ..synthesis.clone()
        },
        ..d
    })
}

impl DesignConfig {
    /// Parse TOML text (unknown keys refused).
    pub fn from_toml(text: &str) -> Result<Self> {
        toml::from_str(text).map_err(|e| Error::invalid("design config", e.to_string()))
    }

    /// Validate every value, naming the key, and build the setup.
    pub fn setup(&self) -> Result<DesignSetup> {
        let rigid = match self
            .rigid_synthesis_model
            .as_deref()
            .unwrap_or("short_period")
        {
            "short_period" => RigidModel::ShortPeriod,
            "four_state" => RigidModel::FourState,
            other => {
                return Err(Error::invalid(
                    "rigid_synthesis_model",
                    format!("expected \"short_period\" or \"four_state\", got {other:?}"),
                ))
            }
        };
        let tr = self.temperature_range.unwrap_or([
            crate::model::elastic::T_MIN_DEG_F,
            crate::model::elastic::T_MAX_DEG_F,
        ]);
        if !(tr[0].is_finite() && tr[1].is_finite() && tr[0] < tr[1]) {
            return Err(Error::invalid(
                "temperature_range",
                format!("empty or non-finite parameter box [{}, {}]", tr[0], tr[1]),
            ));
        }
        let d = SynthesisOptions::default();
        let disk = if self.pole_region.unwrap_or(true) {
            Some(positive(
                "disk_radius_rad_s",
                self.disk_radius_rad_s,
                d.disk_radius.unwrap_or(1e4),
            )?)
        } else {
            None
        };
        let method = match self.method.as_deref().unwrap_or("decoupled") {
            "decoupled" => crate::synthesis::SynthesisMethod::Decoupled,
            "joint" => crate::synthesis::SynthesisMethod::Joint,
            other => {
                return Err(Error::invalid(
                    "method",
                    format!("expected \"decoupled\" or \"joint\", got {other:?}"),
                ))
            }
        };
        let options = SynthesisOptions {
            method,
            backoff: nonneg("backoff", self.backoff, d.backoff)?,
            disk_radius: disk,
            kappa: positive("kappa", self.kappa, d.kappa)?,
            ..d
        };
        let grid_points = self.grid_points.unwrap_or(51);
        // 2 points are the box ends only, where the certificate already holds; the frozen
        // check must see the interior (docs/synthesis.md §8): at least the midpoint.
        if grid_points < 3 {
            return Err(Error::invalid(
                "grid_points",
                format!("need >= 3 (the box ends and at least one interior temperature), got {grid_points}"),
            ));
        }
        let du = UncertaintyLevels::default();
        let uncertainty = UncertaintyLevels {
            damping: nonneg("uncertainty.damping", self.uncertainty.damping, du.damping)?,
            frequency: nonneg(
                "uncertainty.frequency",
                self.uncertainty.frequency,
                du.frequency,
            )?,
            mode_shape: nonneg(
                "uncertainty.mode_shape",
                self.uncertainty.mode_shape,
                du.mode_shape,
            )?,
        };
        let dw = Weights::default();
        let w_n = positive("weights.w_n", self.weights.w_n, dw.w_n)?;
        let weights = Weights {
            w_p: zpk("weights.w_p", self.weights.w_p.clone(), dw.w_p)?,
            w_k: zpk("weights.w_k", self.weights.w_k.clone(), dw.w_k)?,
            w_n,
            w_n_desired: w_n_desired(self.weights.w_n_desired, w_n)?,
        };
        let dd = DesiredMode::default();
        let desired = DesiredMode {
            frequency_hz: positive(
                "desired.frequency_hz",
                self.desired.frequency_hz,
                dd.frequency_hz,
            )?,
            damping: positive("desired.damping", self.desired.damping, dd.damping)?,
        };
        desired
            .validate()
            .map_err(|e| Error::invalid("desired", e.to_string()))?;
        let model = HypersonicModel {
            uncertainty,
            weights,
            desired,
            ..HypersonicModel::default()
        };
        let robust = match &self.robust {
            None => None,
            Some(r) => Some(robust_options(r, &options)?),
        };
        let rate = self.rate_bounded.as_ref().map(rate_design).transpose()?;
        if rate.is_some() && robust.is_some() {
            return Err(Error::invalid(
                "rate_bounded",
                "cannot be combined with [robust] (D-K runs on the quadratic design)",
            ));
        }
        Ok(DesignSetup {
            plant: InterconnectionDesign {
                model,
                rigid,
                bounds: tr,
            },
            options,
            temperature_range: tr,
            grid_points,
            robust,
            rate,
        })
    }
}

/// Read and validate the design file (or the defaults when `config` is `None`).
pub fn load_setup(config: Option<&Path>) -> Result<DesignSetup> {
    let cfg = match config {
        None => DesignConfig::default(),
        Some(p) => DesignConfig::from_toml(&crate::files::read_to_string(p, "")?)?,
    };
    cfg.setup()
}
