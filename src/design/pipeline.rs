//! The synthesis pipeline of a design: generalized plant -> synthesis and certificate
//! (docs/synthesis.md) -> frozen-temperature verification -> controller file. A controller file
//! comes out only when every stage checks.

use std::time::Instant;

use crate::controller::ControllerFile;
use crate::error::{Error, Result};
use crate::interconnect::{plant_at_unscaled, InterconnectionDesign, ScaledPlant};
use crate::model::RigidModel;
use crate::robust::{RobustIteration, RobustSection, Scalings};
use crate::synthesis::dk::{dk_iterate, DkOptions, DkRun};
use crate::synthesis::physical::{certify_physical_loop, PhysicalOptions, PhysicalOutcome};
use crate::synthesis::{
    certify, closed_loop, frozen_grid, synthesize_and_certify, CertifiedDesign, CertifyOptions,
    FrozenPoint,
};

use super::config::DesignSetup;
use super::export::controller_file;

/// The frozen-temperature verification of a certified design (docs/synthesis.md).
#[derive(Debug, Clone)]
pub struct Verification {
    /// Frozen closed loops of the synthesis model on the verification grid.
    pub grid: Vec<FrozenPoint>,
    /// Largest frozen-temperature H-infinity norm on the grid.
    pub max_frozen_hinf: f64,
    /// Largest closed-loop real part over the grid, synthesis model.
    pub max_real_synthesis: f64,
    /// Largest closed-loop real part over the grid with the 4-state rigid body.
    pub max_real_four_state: f64,
    /// Largest |pole| of the vertex controllers (rad/s).
    pub fastest_controller_pole: f64,
}

/// Outcome of a certified run.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The controller file (validated).
    pub file: ControllerFile,
    /// Synthesis and certificate.
    pub design: CertifiedDesign,
    /// Frozen-temperature checks.
    pub verification: Verification,
    /// The certificate of the FMU's physical loop (docs/simulation.md §7), stored in `file`.
    pub physical: PhysicalOutcome,
    /// The D-K run, when the design asked for it (`[robust]`, docs/synthesis.md §12).
    pub robust: Option<DkRun>,
    /// Wall time of the whole run (s).
    pub elapsed_s: f64,
}

/// Synthesize, certify and verify a design; returns the controller file contents only if
/// everything checks.
pub fn run_design(setup: &DesignSetup, log: &mut dyn FnMut(&str)) -> Result<RunOutcome> {
    let t0 = Instant::now();
    log(&format!(
        "assembling the generalized plant ({} rigid model)",
        setup.plant.rigid.name()
    ));
    let sp = ScaledPlant::new(&setup.plant)?;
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
    let (design, robust) = match &setup.robust {
        None => (
            synthesize_and_certify(p, &setup.options, log)
                .map_err(|e| with_model_context(e, setup.plant.rigid, p.nx()))?,
            None,
        ),
        Some(opts) => {
            let (d, r) = robust_design(p, opts, log)
                .map_err(|e| with_model_context(e, setup.plant.rigid, p.nx()))?;
            (d, Some(r))
        }
    };
    let verification = verify(setup, &sp, &design, log)?;
    let mut file = controller_file(setup, p, &design)?;
    if let Some(r) = &robust {
        file.robust = Some(robust_section(r));
        file.validate()?;
    }
    // the FMU's loop, built from the file exactly as every reader rebuilds it
    let physical = certify_physical_loop(&file, &PhysicalOptions::default(), log)?;
    let file = with_physical_certificate(file, &physical)?;
    Ok(RunOutcome {
        file,
        design,
        verification,
        physical,
        robust,
        elapsed_s: t0.elapsed().as_secs_f64(),
    })
}

/// D-K iteration (docs/synthesis.md §12), then the unscaled certificate of the best
/// controller (its gamma_certified, docs/synthesis.md §7).
fn robust_design(
    p: &crate::interconnect::GeneralizedPlant,
    opts: &DkOptions,
    log: &mut dyn FnMut(&str),
) -> Result<(CertifiedDesign, DkRun)> {
    let t0 = Instant::now();
    let run = dk_iterate(p, &Scalings::hypersonic_identity(), opts, log)?;
    log("certificate: solving the closed-loop bounded-real LMI of the D-K controller...");
    let certificate = match certify(
        &run.closed_loops,
        &CertifyOptions {
            sdp: opts.synthesis.sdp,
            ..CertifyOptions::default()
        },
    ) {
        Ok(c) => c,
        Err(e) => {
            log(&format!(
                "certificate: the unscaled SDP failed ({e}); deriving gamma_certified from the \
                 scaled certificate instead (docs/synthesis.md §12.7)"
            ));
            unscaled_from_scaled(&run)?
        }
    };
    log(&format!(
        "certificate: gamma_certified = {:.6} (unscaled), gamma_robust = {:.6} (scaled)",
        certificate.gamma, run.d_step.gamma
    ));
    let design = CertifiedDesign {
        synthesis: run.synthesis.clone(),
        certificate,
        closed_loops: run.closed_loops.clone(),
        elapsed_s: t0.elapsed().as_secs_f64(),
    };
    Ok((design, run))
}

/// The unscaled bounded-real certificate implied by the scaled one (docs/synthesis.md §12.7):
/// with `c = lambda_min(Dz)`, `c_w = lambda_max(Dw)`, the scaled inequality at gamma with P
/// gives the unscaled one at `g = gamma sqrt(c_w / c)` with `P' = (gamma / g) P / c`. Checked in
/// f64 like every certificate (g enlarged in relative steps up to 1e-3 if needed).
fn unscaled_from_scaled(run: &DkRun) -> Result<crate::synthesis::Certificate> {
    use crate::lti::bounded_real::{bounded_real_matrix, bounded_real_terms};
    use crate::lti::linalg::eig_range;
    use crate::lti::rounding::{frobenius, Definiteness, DefinitenessCheck};
    let d = &run.d_step;
    let p = d.certificate.p_matrix()?;
    let (c, _) = eig_range(&d.scalings.dz("robust.scalings")?);
    let (_, cw) = eig_range(&d.scalings.dw("robust.scalings")?);
    let gamma_sdp = d.gamma * (cw / c).sqrt();
    let p1 = &p * (d.gamma / gamma_sdp / c);
    let p_check = DefinitenessCheck::of(&p1, Definiteness::Positive, frobenius(&p1));
    let mut step = 0.0;
    loop {
        let g = gamma_sdp * (1.0 + step);
        let checks: Vec<DefinitenessCheck> = run
            .closed_loops
            .iter()
            .map(|s| {
                DefinitenessCheck::of(
                    &bounded_real_matrix(s, &p1, g),
                    Definiteness::Negative,
                    bounded_real_terms(s, &p1, g),
                )
            })
            .collect();
        if p_check.passes() && checks.iter().all(DefinitenessCheck::passes) {
            return Ok(crate::synthesis::Certificate {
                gamma: g,
                gamma_sdp: None,
                p: p1,
                p_check,
                vertex_checks: checks,
                strict_slack: None,
                solve: None,
                source: format!(
                    "derived from the scaled certificate (no SDP; bound {gamma_sdp:.6} before the \
                     rounding enlargement)"
                ),
            });
        }
        step = if step == 0.0 { 1e-9 } else { 2.0 * step };
        if step > 1e-3 {
            return Err(Error::numerical(
                "certificate",
                "the unscaled bound derived from the scaled certificate misses the rounding \
                 allowance",
            ));
        }
    }
}

/// The controller file's `robust` section of a D-K run (docs/controller-file.md §7).
pub fn robust_section(r: &DkRun) -> RobustSection {
    RobustSection {
        method: "dk".to_string(),
        gamma_robust_certified: r.d_step.gamma,
        scalings: r.d_step.scalings.clone(),
        iterations: r
            .iterations
            .iter()
            .map(|it| RobustIteration {
                iteration: it.iteration,
                gamma_k_step: it.gamma_k_step,
                gamma_d_step: it.gamma_d_step,
                gamma_best: it.gamma_best,
                increase: it.increase.clone(),
            })
            .collect(),
        stop_reason: r.stop_reason.clone(),
        certificate: r.d_step.certificate.clone(),
    }
}

/// Store the physical-loop certificate (if one was found) in the file and re-validate, which
/// re-checks it on the systems rebuilt from the file alone.
fn with_physical_certificate(
    mut file: ControllerFile,
    physical: &PhysicalOutcome,
) -> Result<ControllerFile> {
    file.certificates.physical_loop = physical.certificate.as_ref().map(|c| c.certificate.clone());
    file.validate()?;
    Ok(file)
}

/// Name the synthesis model in a solver or numerical failure.
fn with_model_context(e: Error, rigid: RigidModel, nx: usize) -> Error {
    let rigid_name = rigid.name();
    match e {
        Error::Solver {
            problem,
            status,
            primal_residual,
            dual_residual,
            iterations,
        } => Error::Solver {
            problem: format!("{problem} ({rigid_name} synthesis model, {nx} states)"),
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
    }
}

/// The verification temperatures: `grid_points` equally spaced over the box.
fn verification_temperatures(setup: &DesignSetup) -> Vec<Vec<f64>> {
    let [lo, hi] = setup.temperature_range;
    let n = setup.grid_points;
    (0..n)
        .map(|k| vec![lo + (hi - lo) * k as f64 / (n - 1) as f64])
        .collect()
}

/// Frozen-temperature checks of the certified controller: every frozen closed loop of the
/// synthesis model is stable with a norm <= gamma_certified, and so is every closed loop with
/// the 4-state rigid body (V, alpha, theta, q), which the synthesis model leaves out
/// (docs/synthesis.md).
fn verify(
    setup: &DesignSetup,
    sp: &ScaledPlant,
    design: &CertifiedDesign,
    log: &mut dyn FnMut(&str),
) -> Result<Verification> {
    let controller = &design.synthesis.controller;
    let gc = design.certificate.gamma;
    let temps = verification_temperatures(setup);
    log(&format!(
        "verification: frozen-T closed loops on {} temperatures",
        temps.len()
    ));
    let grid = frozen_grid(controller, &temps, |t| sp.plant_at(t[0]))?;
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
        // the whole bracket must sit below the bound (docs/synthesis.md §8): a norm that did
        // not converge is reported with its bracket, never passed on its lower end
        if g.hinf_upper > gc * (1.0 + 1e-6) {
            return Err(Error::numerical(
                "verification",
                format!(
                    "frozen H-infinity norm in [{}, {}] at T = {} is not proven below \
                     gamma_certified {gc}",
                    g.hinf, g.hinf_upper, g.theta[0]
                ),
            ));
        }
    }
    let four = InterconnectionDesign {
        rigid: RigidModel::FourState,
        ..setup.plant.clone()
    };
    let mut max_real_four_state = f64::NEG_INFINITY;
    for th in &temps {
        let pl = plant_at_unscaled(&four, th[0])?;
        let cl = closed_loop(&pl, &controller.at(th)?)?;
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
    Ok(Verification {
        grid,
        max_frozen_hinf,
        max_real_synthesis,
        max_real_four_state,
        fastest_controller_pole: controller.fastest_pole(),
    })
}
