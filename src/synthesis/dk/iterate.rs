//! The D-K iteration (docs/synthesis.md §12.5): K-step = [`synthesize`] on the plant scaled by
//! the current scalings; D-step = [`d_step`] on the new controller's (unscaled) vertex closed
//! loops. Starts from `D = I` (the unscaled design). The best iterate is kept, so the
//! best-so-far gamma never increases; an iterate that went up is logged with the numbers that
//! explain it.

use std::time::Instant;

use crate::error::{Error, Result};
use crate::interconnect::GeneralizedPlant;
use crate::lti::StateSpace;
use crate::robust::Scalings;
use crate::synthesis::{closed_loop, synthesize, Synthesis, SynthesisOptions};

use super::dstep::{d_step, performance_lower_bound, DStep, DStepOptions};
use super::scaled_plant::scaled_plant;

/// The loop name of the robust certificate (docs/controller-file.md §7).
pub const ROBUST_LOOP_NAME: &str =
    "synthesis loop w -> z (generalized plant + K), scaled by the constant D scalings";

/// Options of [`dk_iterate`] (design keys `[robust]`, docs/synthesis.md §12.6).
#[derive(Debug, Clone, PartialEq)]
pub struct DkOptions {
    /// Largest number of K-steps (each followed by a D-step).
    pub max_iterations: usize,
    /// Stop when the best-so-far gamma improves by less than this fraction (0.001 = 0.1 %).
    pub tolerance: f64,
    /// Options of every K-step synthesis. The default solves the vertex SDPs (no explicit
    /// vertex formula): with the formula the measured D-K path ends at a controller whose
    /// unscaled and physical-loop certificate SDPs fail (docs/synthesis.md §12.3).
    pub synthesis: SynthesisOptions,
    /// Options of every D-step.
    pub d_step: DStepOptions,
}

impl Default for DkOptions {
    fn default() -> Self {
        DkOptions {
            max_iterations: 8,
            tolerance: 1e-3,
            synthesis: SynthesisOptions {
                explicit_vertices: false,
                ..SynthesisOptions::default()
            },
            d_step: DStepOptions::default(),
        }
    }
}

/// One K-step and its D-step.
#[derive(Debug, Clone, PartialEq)]
pub struct DkIteration {
    /// 0 for the first K-step (D = I).
    pub iteration: usize,
    /// gamma_opt of the K-step on the scaled plant (synthesis bound, not certified).
    pub gamma_k_step: f64,
    /// The certified scaled bound of this iterate's controller after its D-step.
    pub gamma_d_step: f64,
    /// The best certified bound so far (never increases).
    pub gamma_best: f64,
    /// Why this iterate is above the best so far, when it is.
    pub increase: Option<String>,
    /// Wall times of the K-step and the D-step (s), and the D-step's SDP count.
    pub k_step_s: f64,
    /// Wall time of the D-step (s).
    pub d_step_s: f64,
    /// Feasibility SDPs of the D-step.
    pub d_step_solves: usize,
}

/// The outcome of [`dk_iterate`].
#[derive(Debug, Clone)]
pub struct DkRun {
    /// Every iteration, in order.
    pub iterations: Vec<DkIteration>,
    /// Index of the best iterate.
    pub best: usize,
    /// The best iterate's K-step (its controller is the D-K controller).
    pub synthesis: Synthesis,
    /// The best iterate's D-step: gamma_robust, the scalings and the certificate.
    pub d_step: DStep,
    /// The best controller's vertex closed loops w -> z (unscaled).
    pub closed_loops: Vec<StateSpace>,
    /// Why the iteration stopped.
    pub stop_reason: String,
    /// Wall time (s).
    pub elapsed_s: f64,
}

fn check(opts: &DkOptions) -> Result<()> {
    if opts.max_iterations == 0 {
        return Err(Error::invalid("robust.max_iterations", "must be >= 1"));
    }
    if !(opts.tolerance.is_finite() && opts.tolerance >= 0.0) {
        return Err(Error::invalid(
            "robust.tolerance",
            format!("must be finite and >= 0, got {}", opts.tolerance),
        ));
    }
    Ok(())
}

/// The vertex closed loops w -> z of `p` with the vertex controllers of `syn`, each required
/// stable.
fn vertex_loops(p: &GeneralizedPlant, syn: &Synthesis) -> Result<Vec<StateSpace>> {
    let cls = (0..p.vertices.len())
        .map(|i| closed_loop(&p.vertex_matrices(i), &syn.controller.vertices[i]))
        .collect::<Result<Vec<_>>>()?;
    for (i, c) in cls.iter().enumerate() {
        if !c.is_stable(0.0) {
            return Err(Error::numerical(
                "D-K K-step",
                format!(
                    "closed loop at vertex {i} is not stable (max Re = {:e})",
                    c.spectral_abscissa()
                ),
            ));
        }
    }
    Ok(cls)
}

/// D-K iteration on `p` with the uncertainty structure of `structure` (module docs).
pub fn dk_iterate(
    p: &GeneralizedPlant,
    structure: &Scalings,
    opts: &DkOptions,
    log: &mut dyn FnMut(&str),
) -> Result<DkRun> {
    check(opts)?;
    let t0 = Instant::now();
    let mut scalings = structure.clone();
    let mut iterations: Vec<DkIteration> = Vec::new();
    let mut best: Option<(usize, Synthesis, DStep, Vec<StateSpace>)> = None;
    let mut stop_reason = format!("reached max_iterations = {}", opts.max_iterations);
    // the scaled bound the previous D-step certified (the K-step's starting point)
    let mut previous_d: Option<f64> = None;
    for k in 0..opts.max_iterations {
        let tk = Instant::now();
        let ps = scaled_plant(p, &scalings)?;
        // every K-step solve is logged with its iteration (where the time goes, issue 12)
        let syn = synthesize(&ps, &opts.synthesis, &mut |s: &str| {
            log(&format!("  K-step {k}: {s}"))
        })?;
        let cls = vertex_loops(p, &syn)?;
        let k_step_s = tk.elapsed().as_secs_f64();
        let floor = performance_lower_bound(&cls, structure)?;
        let upper = (syn.gamma_backoff * 1.01).max(floor * 1.02);
        // after the first D-step the new controller's scaled bound lies near its K-step
        // back-off bound (the scalings change little; measured within 0.2 %): start the bracket
        // search there; the first starts at the geometric midpoint of floor and upper
        let guess = if k == 0 {
            (floor * upper).sqrt()
        } else {
            syn.gamma_backoff.clamp(floor, upper)
        };
        let d = d_step(
            &cls,
            structure,
            floor,
            guess,
            upper,
            &opts.d_step,
            ROBUST_LOOP_NAME,
            log,
        )?;
        let prev_best = best.as_ref().map(|b| b.2.gamma);
        let increase = match prev_best {
            Some(b) if d.gamma >= b => Some(format!(
                "the K-step on the plant scaled by the previous D-step's scalings found gamma_opt = {:.6} \
                 (synthesis bound{}; the previous controller's scaled bound was {:.6}), and \
                 its controller, reconstructed after the back-off to (1 + {}) gamma_opt with \
                 the pole disk, reaches {:.6} after its D-step, not below the best {b:.6}",
                syn.gamma_opt,
                if syn.gamma_opt_with_disk {
                    " with the pole disk"
                } else {
                    " without the pole disk"
                },
                previous_d.unwrap_or(f64::NAN),
                opts.synthesis.backoff,
                d.gamma
            )),
            _ => None,
        };
        let gamma_d = d.gamma;
        let d_step_s = d.elapsed_s;
        let d_solves = d.solves;
        let next_scalings = d.scalings.clone();
        if increase.is_none() {
            best = Some((k, syn.clone(), d, cls));
        }
        let gamma_best = best.as_ref().map(|b| b.2.gamma).unwrap_or(gamma_d);
        let it = DkIteration {
            iteration: k,
            gamma_k_step: syn.gamma_opt,
            gamma_d_step: gamma_d,
            gamma_best,
            increase: increase.clone(),
            k_step_s,
            d_step_s,
            d_step_solves: d_solves,
        };
        log(&format!(
            "D-K iteration {k}: K-step gamma_opt = {:.6} ({:.1} s), D-step gamma = {gamma_d:.6} \
             ({d_solves} SDPs, {d_step_s:.1} s), best so far {gamma_best:.6}",
            syn.gamma_opt, k_step_s
        ));
        if let Some(why) = &increase {
            log(&format!("D-K iteration {k} went up: {why}"));
        }
        iterations.push(it);
        previous_d = Some(gamma_d);
        if let Some(b) = prev_best {
            let improvement = (b - gamma_best) / b;
            if improvement < opts.tolerance {
                stop_reason = format!(
                    "best-so-far improved by {:.3} % < tolerance {:.3} %",
                    100.0 * improvement,
                    100.0 * opts.tolerance
                );
                break;
            }
        }
        scalings = next_scalings;
    }
    let (best, synthesis, d_step, closed_loops) = best.expect("iteration 0 always sets best");
    log(&format!("D-K stopped: {stop_reason}"));
    Ok(DkRun {
        iterations,
        best,
        synthesis,
        d_step,
        closed_loops,
        stop_reason,
        elapsed_s: t0.elapsed().as_secs_f64(),
    })
}
