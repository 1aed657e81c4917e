//! `hyperlpv synth [--config design.toml] [--out PATH]`: synthesize, certify, verify and write
//! the controller file (SPEC 3, issue 3).
//!
//! The TOML config (every key optional, unknown keys refused, defaults = SPEC):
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
//! w_n = 0.01
//! w_p = { zeros = [-100.0, -0.01], poles = [-1.0, -1.0], gain = 1.0 }
//! w_k = { zeros = [-25.0, -1.0], poles = [-1000.0, -0.03], gain = 100.0 }
//! [desired]
//! frequency_hz = 2.6
//! damping = 0.23
//! ```

use std::path::PathBuf;

use crate::error::{Error, Result};

/// Arguments of `hyperlpv synth`.
#[derive(Debug, clap::Args)]
pub struct SynthArgs {
    /// Design file (TOML); defaults to the SPEC design.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output controller file.
    #[arg(long, default_value = "target/controller.json")]
    pub out: PathBuf,
    /// Print no progress lines.
    #[arg(long)]
    pub quiet: bool,
}

#[cfg(not(feature = "sdp"))]
/// Run `hyperlpv synth` (needs the `sdp` feature).
pub fn run(_args: SynthArgs) -> Result<()> {
    Err(Error::invalid(
        "command",
        "synth needs the `sdp` feature (the Clarabel solver)",
    ))
}

#[cfg(feature = "sdp")]
pub use imp::*;

#[cfg(feature = "sdp")]
mod imp {
    use super::*;
    use serde::Deserialize;
    use std::time::Instant;

    use crate::controller::{
        to_rows, ControllerFile, ControllerMatrices, Design, GeneralizedPlantMatrices, Vertex,
        FORMAT_VERSION,
    };
    use crate::interconnect::{
        plant_at_unscaled, PlantDesign, SynthesisPlant, U_NAMES, W_NAMES, Y_NAMES, Z_NAMES,
    };
    use crate::model::{DesiredMode, HypersonicModel, RigidModel, UncertaintyLevels, Weights, Zpk};
    use crate::synthesis::{
        closed_loop, frozen_grid, synthesize_and_certify, CertifiedDesign, FrozenPoint,
        SynthesisOptions,
    };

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
        w_p: Option<Zpk>,
        w_k: Option<Zpk>,
    }

    #[derive(Debug, Clone, Default, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct DesiredCfg {
        frequency_hz: Option<f64>,
        damping: Option<f64>,
    }

    /// The design file (every key optional; defaults = SPEC).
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
    }

    /// A validated design: the plant description and the synthesis options.
    #[derive(Debug, Clone)]
    pub struct DesignSetup {
        pub plant: PlantDesign,
        pub options: SynthesisOptions,
        pub temperature_range: [f64; 2],
        pub grid_points: usize,
    }

    fn nonneg(key: &str, v: Option<f64>, default: f64) -> Result<f64> {
        let v = v.unwrap_or(default);
        if !v.is_finite() || v < 0.0 {
            return Err(Error::invalid(
                key,
                format!("must be finite and >= 0, got {v}"),
            ));
        }
        Ok(v)
    }

    fn positive(key: &str, v: Option<f64>, default: f64) -> Result<f64> {
        let v = v.unwrap_or(default);
        if !v.is_finite() || v <= 0.0 {
            return Err(Error::invalid(
                key,
                format!("must be finite and > 0, got {v}"),
            ));
        }
        Ok(v)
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
        if let Some(p) = z.poles.iter().find(|p| **p >= 0.0) {
            return Err(Error::invalid(
                format!("{key}.poles"),
                format!("weights must be stable, got a pole at {p}"),
            ));
        }
        z.tf(key)?;
        Ok(z)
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
            if grid_points < 2 {
                return Err(Error::invalid(
                    "grid_points",
                    format!("need >= 2, got {grid_points}"),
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
            let weights = Weights {
                w_p: zpk("weights.w_p", self.weights.w_p.clone(), dw.w_p)?,
                w_k: zpk("weights.w_k", self.weights.w_k.clone(), dw.w_k)?,
                w_n: positive("weights.w_n", self.weights.w_n, dw.w_n)?,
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
            Ok(DesignSetup {
                plant: PlantDesign {
                    model,
                    rigid,
                    bounds: tr,
                },
                options,
                temperature_range: tr,
                grid_points,
            })
        }
    }

    /// Verification results (SPEC 3).
    #[derive(Debug, Clone)]
    pub struct Verification {
        pub grid: Vec<FrozenPoint>,
        pub max_frozen_hinf: f64,
        /// Largest closed-loop real part over the grid, synthesis model.
        pub max_real_synthesis: f64,
        /// Largest closed-loop real part over the grid with the 4-state rigid body.
        pub max_real_four_state: f64,
        pub fastest_controller_pole: f64,
    }

    /// Outcome of a certified run.
    #[derive(Debug, Clone)]
    pub struct RunOutcome {
        pub file: ControllerFile,
        pub design: CertifiedDesign,
        pub verification: Verification,
        pub elapsed_s: f64,
    }

    fn gp_rows(p: &crate::interconnect::PlantMatrices) -> GeneralizedPlantMatrices {
        GeneralizedPlantMatrices {
            A: to_rows(&p.a),
            B1: to_rows(&p.b1),
            B2: to_rows(&p.b2),
            C1: to_rows(&p.c1),
            C2: to_rows(&p.c2),
            D11: to_rows(&p.d11),
            D12: to_rows(&p.d12),
            D21: to_rows(&p.d21),
            D22: to_rows(&p.d22),
        }
    }

    /// Synthesize, certify and verify a design; returns the controller file contents only if
    /// everything checks.
    pub fn run_design(setup: &DesignSetup, log: &mut dyn FnMut(&str)) -> Result<RunOutcome> {
        let t0 = Instant::now();
        log(&format!(
            "assembling the generalized plant ({} rigid model)",
            setup.plant.rigid.name()
        ));
        let sp = SynthesisPlant::new(&setup.plant)?;
        let p = &sp.plant;
        log(&format!(
            "plant: {} states, {} w, {} z, {} y, {} u, {} vertices",
            p.nx(),
            p.nw(),
            p.nz(),
            p.ny(),
            p.nu(),
            p.vertices.len()
        ));
        let rigid_name = setup.plant.rigid.name();
        let design = synthesize_and_certify(p, &setup.options, log).map_err(|e| match e {
            Error::Solver {
                problem,
                status,
                primal_residual,
                dual_residual,
                iterations,
            } => Error::Solver {
                problem: format!(
                    "{problem} ({rigid_name} synthesis model, {} states)",
                    p.nx()
                ),
                status,
                primal_residual,
                dual_residual,
                iterations,
            },
            Error::Numerical { routine, reason } => Error::Numerical {
                routine: format!("{routine} ({rigid_name} synthesis model)"),
                reason,
            },
            other => other,
        })?;
        let syn = &design.synthesis;
        let gc = design.certificate.gamma;
        // Frozen-T grid, synthesis model.
        let [lo, hi] = setup.temperature_range;
        let n = setup.grid_points;
        let temps: Vec<Vec<f64>> = (0..n)
            .map(|k| vec![lo + (hi - lo) * k as f64 / (n - 1) as f64])
            .collect();
        log(&format!(
            "verification: frozen-T closed loops on {n} temperatures"
        ));
        let grid = frozen_grid(&syn.controller, &temps, |t| sp.plant_at(t[0]))?;
        let max_frozen_hinf = grid.iter().map(|g| g.hinf).fold(0.0, f64::max);
        let max_real_synthesis = grid
            .iter()
            .map(|g| g.spectral_abscissa)
            .fold(f64::NEG_INFINITY, f64::max);
        for g in &grid {
            if g.spectral_abscissa.is_nan() || g.spectral_abscissa >= 0.0 {
                return Err(Error::numerical(
                    "verification",
                    format!(
                        "closed loop (synthesis model) unstable at T = {} (max Re = {:e})",
                        g.theta[0], g.spectral_abscissa
                    ),
                ));
            }
            if g.hinf > gc * (1.0 + 1e-6) {
                return Err(Error::numerical(
                    "verification",
                    format!(
                        "frozen H-infinity norm {} at T = {} exceeds gamma_certified {gc}",
                        g.hinf, g.theta[0]
                    ),
                ));
            }
        }
        // Closed loop with the 4-state rigid body (V, alpha, theta, q).
        let four = PlantDesign {
            rigid: RigidModel::FourState,
            ..setup.plant.clone()
        };
        let mut max_real_four_state = f64::NEG_INFINITY;
        for th in &temps {
            let pl = plant_at_unscaled(&four, th[0])?;
            let cl = closed_loop(&pl, &syn.controller.at(th)?)?;
            let sa = cl.spectral_abscissa();
            max_real_four_state = max_real_four_state.max(sa);
            if sa.is_nan() || sa >= 0.0 {
                return Err(Error::numerical(
                    "verification",
                    format!(
                        "closed loop with the 4-state rigid body unstable at T = {} (max Re = {sa:e})",
                        th[0]
                    ),
                ));
            }
        }
        let fastest = syn.controller.fastest_pole();
        let verification = Verification {
            grid,
            max_frozen_hinf,
            max_real_synthesis,
            max_real_four_state,
            fastest_controller_pole: fastest,
        };
        let m = &setup.plant.model;
        let wp = m.weights.w_p.tf("w_p")?;
        let wk = m.weights.w_k.tf("w_k")?;
        let vertices = (0..p.vertices.len())
            .map(|i| {
                let k = &syn.controller.vertices[i];
                Vertex {
                    parameters: p.vertices[i].parameters.clone(),
                    controller: ControllerMatrices {
                        A: to_rows(&k.a),
                        B: to_rows(&k.b),
                        C: to_rows(&k.c),
                        D: to_rows(&k.d),
                    },
                    generalized_plant: gp_rows(&p.vertex_matrices(i)),
                }
            })
            .collect();
        let file = ControllerFile {
            format_version: FORMAT_VERSION,
            gamma: syn.gamma_opt,
            gamma_certified: gc,
            parameter_names: vec![crate::model::elastic::TEMPERATURE.to_string()],
            parameter_bounds: vec![setup.temperature_range],
            vertices,
            w_names: W_NAMES.iter().map(|s| s.to_string()).collect(),
            z_names: Z_NAMES.iter().map(|s| s.to_string()).collect(),
            y_names: Y_NAMES.iter().map(|s| s.to_string()).collect(),
            u_names: U_NAMES.iter().map(|s| s.to_string()).collect(),
            design: Design {
                w_p: (wp.num.clone(), wp.den.clone()),
                w_k: (wk.num.clone(), wk.den.clone()),
                damping_uncertainty: m.uncertainty.damping,
                frequency_uncertainty: m.uncertainty.frequency,
                w_c: m.uncertainty.mode_shape,
                w_n: m.weights.w_n,
                desired_frequency_hz: m.desired.frequency_hz,
                desired_damping: m.desired.damping,
                rigid_synthesis_model: setup.plant.rigid.name().to_string(),
                disk_radius_rad_s: setup.options.disk_radius,
                backoff: setup.options.backoff,
            },
        };
        file.validate()?;
        Ok(RunOutcome {
            file,
            design,
            verification,
            elapsed_s: t0.elapsed().as_secs_f64(),
        })
    }

    /// The summary table printed by `hyperlpv synth`.
    pub fn summary(o: &RunOutcome) -> String {
        let s = &o.design.synthesis;
        let c = &o.design.certificate;
        let v = &o.verification;
        let mut t = String::new();
        let mut row = |k: &str, val: String| t.push_str(&format!("  {k:<44} {val}\n"));
        row(
            "gamma_opt (synthesis LMI bound)",
            format!("{:.6}", s.gamma_opt),
        );
        row(
            "gamma after back-off (synthesis bound)",
            format!("{:.6}  (t = {:.3e})", s.gamma_backoff, s.t_backoff),
        );
        row(
            "gamma_certified (closed-loop LMI, checked)",
            format!("{:.6}", c.gamma),
        );
        row(
            "max frozen-T H-inf norm on the grid",
            format!("{:.6}  ({} temperatures)", v.max_frozen_hinf, v.grid.len()),
        );
        row(
            "closed-loop max Re, synthesis model",
            format!("{:.4e}", v.max_real_synthesis),
        );
        row(
            "closed-loop max Re, 4-state rigid body",
            format!("{:.4e}", v.max_real_four_state),
        );
        row("controller order", format!("{}", s.controller.order()));
        row(
            "fastest controller pole (rad/s)",
            format!("{:.4e}", v.fastest_controller_pole),
        );
        row(
            "cond(M), cond(N)",
            format!("{:.3e}, {:.3e}", s.cond_m, s.cond_n),
        );
        for r in s.solves.iter().chain(std::iter::once(&c.solve)) {
            row(
                &format!("solver: {}", r.problem),
                format!(
                    "{} in {} iterations, {:.2} s (setup {:.3} s), res {:.1e}/{:.1e}{}",
                    r.status,
                    r.iterations,
                    r.solve_time_s,
                    r.setup_time_s,
                    r.primal_residual,
                    r.dual_residual,
                    r.first_attempt.map_or(String::new(), |(st, it)| format!(
                        " (without equilibration; first attempt {st} after {it} it.)"
                    ))
                ),
            );
        }
        row("total time (s)", format!("{:.2}", o.elapsed_s));
        t
    }

    /// Read and validate the design file (or the defaults).
    pub fn load_setup(config: Option<&std::path::Path>) -> Result<DesignSetup> {
        let cfg = match config {
            None => DesignConfig::default(),
            Some(p) => {
                let text = std::fs::read_to_string(p).map_err(|e| Error::Io {
                    path: p.display().to_string(),
                    reason: e.to_string(),
                })?;
                DesignConfig::from_toml(&text)?
            }
        };
        cfg.setup()
    }

    /// Write `text` to `out` through a temporary file in the same directory, then rename.
    pub fn write_atomically(out: &std::path::Path, text: &str) -> Result<()> {
        let io = |e: std::io::Error| Error::Io {
            path: out.display().to_string(),
            reason: e.to_string(),
        };
        if let Some(dir) = out.parent() {
            if !dir.as_os_str().is_empty() {
                std::fs::create_dir_all(dir).map_err(io)?;
            }
        }
        let mut tmp = out.as_os_str().to_owned();
        tmp.push(format!(".tmp{}", std::process::id()));
        let tmp = std::path::PathBuf::from(tmp);
        std::fs::write(&tmp, text).map_err(io)?;
        std::fs::rename(&tmp, out).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            io(e)
        })
    }

    /// Run `hyperlpv synth`.
    pub fn run(args: SynthArgs) -> Result<()> {
        let setup = load_setup(args.config.as_deref())?;
        let quiet = args.quiet;
        let t0 = Instant::now();
        let mut log = |s: &str| {
            if !quiet {
                eprintln!("[{:7.2} s] {s}", t0.elapsed().as_secs_f64());
            }
        };
        let outcome = run_design(&setup, &mut log)?;
        let mut text = outcome.file.to_json();
        text.push('\n');
        write_atomically(&args.out, &text)?;
        println!(
            "hyperlpv synth: certified design ({} rigid model)",
            setup.plant.rigid.name()
        );
        print!("{}", summary(&outcome));
        println!("  controller file: {}", args.out.display());
        Ok(())
    }
}
