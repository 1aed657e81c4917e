//! Step 2: the back-off. gamma is fixed at `(1 + eps) gamma_opt` and `t` maximized with
//! `[X I; I Y] >= t I`, `X, Y <= kappa I`. [`SynthesisMethod::Decoupled`] solves it in the
//! projection form for `(X, Y)` and then one controller-variable problem per vertex with
//! `(X, Y)` fixed (on parallel threads); [`SynthesisMethod::Joint`], and the decoupled route
//! when a vertex problem fails or exceeds the back-off gamma, solve it in the change of
//! variables, all vertices jointly.

use nalgebra::DMatrix;

use super::explicit;
use super::lmis::{backoff_constraints, cov_problem, form_lmis, form_vars, vertex_vars, LmiForm};
use super::report::{retry_note, solve_reported, SolveReport};
use super::{SynthesisMethod, SynthesisOptions};
use crate::error::{Error, Result};
use crate::interconnect::GeneralizedPlant;
use crate::lti::linalg::sym;
use crate::sdp::{AffineMat, MatVar, Sdp, SdpSolution};

/// A vertex problem's gamma_i is accepted up to `gamma_backoff (1 + VERTEX_ACCEPT)`; the
/// explicit formula is tried at that gamma first (docs/synthesis.md §5.1).
const VERTEX_ACCEPT: f64 = 1e-4;

/// The relative gammas above `gamma_backoff` at which the explicit vertex formula is tried, in
/// order (docs/synthesis.md §5.1).
const EXPLICIT_GAMMAS: [f64; 2] = [VERTEX_ACCEPT, 1e-3];

/// The change-of-variables values `(A^, B^, C^, D^)` at one vertex.
#[derive(Debug, Clone)]
pub struct VertexValues {
    /// A^ (n x n), the change-of-variables counterpart of A_K (docs/synthesis.md §2).
    pub ah: DMatrix<f64>,
    /// B^ (n x ny), the counterpart of B_K.
    pub bh: DMatrix<f64>,
    /// C^ (nu x n), the counterpart of C_K.
    pub ch: DMatrix<f64>,
    /// D^ (nu x ny), equal to D_K (docs/synthesis.md §6).
    pub dh: DMatrix<f64>,
}

impl VertexValues {
    /// The values of the controller variables `[A^, B^, C^, D^]` in a solution.
    pub(super) fn read(s: &SdpSolution, [ah, bh, ch, dh]: [&MatVar; 4]) -> Self {
        VertexValues {
            ah: s.value(ah),
            bh: s.value(bh),
            ch: s.value(ch),
            dh: s.value(dh),
        }
    }
}

/// Step 2's result.
#[derive(Debug, Clone)]
pub struct Backoff {
    /// The gamma the back-off was solved at, `(1 + eps) gamma_opt` (synthesis bound).
    pub gamma: f64,
    /// The achieved `t`.
    pub t: f64,
    /// Lyapunov variable X, common to all vertices.
    pub x: DMatrix<f64>,
    /// Lyapunov variable Y, common to all vertices.
    pub y: DMatrix<f64>,
    /// Per vertex, in box-corner order.
    pub vertices: Vec<VertexValues>,
    /// The solves, in order.
    pub solves: Vec<SolveReport>,
}

/// The back-off at `gamma` (module docs).
pub fn backoff(
    p: &GeneralizedPlant,
    gamma: f64,
    opts: &SynthesisOptions,
    log: &mut dyn FnMut(&str),
) -> Result<Backoff> {
    let mut solves = Vec::new();
    if opts.method == SynthesisMethod::Decoupled {
        let proj = backoff_sdp(p, LmiForm::Projection, gamma, opts, log)?;
        solves.extend(proj.solves);
        if let Some(vertices) = vertex_problems(p, &proj.x, &proj.y, gamma, opts, log, &mut solves)?
        {
            return Ok(Backoff {
                vertices,
                solves,
                ..proj
            });
        }
    }
    let mut joint = backoff_sdp(p, LmiForm::ChangeOfVariables, gamma, opts, log)?;
    solves.append(&mut joint.solves);
    Ok(Backoff { solves, ..joint })
}

/// The back-off SDP in `form` (vertex values only in the change-of-variables form).
fn backoff_sdp(
    p: &GeneralizedPlant,
    form: LmiForm,
    gamma: f64,
    opts: &SynthesisOptions,
    log: &mut dyn FnMut(&str),
) -> Result<Backoff> {
    let mut sdp = Sdp::new();
    let v = form_vars(p, form, &mut sdp);
    let t = sdp.scalar();
    sdp.minimize_scalar(&t, -1.0);
    form_lmis(p, form, &v, Ok(gamma), opts, &mut sdp)?;
    backoff_constraints(&mut sdp, p.nx(), &v.x, &v.y, &t, opts.kappa)?;
    let name = format!("back-off ({})", form.name());
    let s = solve_reported(&sdp, &name, opts, log)?;
    let vertices = v
        .vertices
        .iter()
        .map(|k| VertexValues::read(&s, [&k.ah, &k.bh, &k.ch, &k.dh]))
        .collect();
    Ok(Backoff {
        gamma,
        t: s.scalar(&t),
        x: sym(&s.value(&v.x)),
        y: sym(&s.value(&v.y)),
        vertices,
        solves: vec![SolveReport::from(&name, &s)],
    })
}

/// The per-vertex controller-variable problems with `(X, Y)` fixed, minimizing gamma_i with
/// the disk: independent problems, solved on parallel threads (each solve is single-threaded
/// and deterministic). `None` when one fails or ends above `gamma` (the caller falls back to
/// the joint problem).
#[allow(clippy::too_many_arguments)]
fn vertex_problems(
    p: &GeneralizedPlant,
    xv: &DMatrix<f64>,
    yv: &DMatrix<f64>,
    gamma_backoff: f64,
    opts: &SynthesisOptions,
    log: &mut dyn FnMut(&str),
    solves: &mut Vec<SolveReport>,
) -> Result<Option<Vec<VertexValues>>> {
    let nv = p.vertices.len();
    let mut ctrl: Vec<Option<VertexValues>> = vec![None; nv];
    if opts.explicit_vertices {
        for (i, slot) in ctrl.iter_mut().enumerate() {
            // docs/synthesis.md §5.1: the acceptance gamma of the SDP route first, then the
            // wider one (the back-off leaves the projection LMIs nearly active, and the
            // formula's f64 evaluation needs a little room)
            let mut found = None;
            for rel in EXPLICIT_GAMMAS {
                let gamma_e = gamma_backoff * (1.0 + rel);
                if let Some((vals, depth)) =
                    explicit::vertex_values(p, i, xv, yv, gamma_e, opts.disk_radius)?
                {
                    found = Some((vals, depth, gamma_e));
                    break;
                }
            }
            match found {
                Some((vals, depth, gamma_e)) => {
                    log(&format!(
                        "vertex {i} controller variables: explicit formula at gamma {gamma_e:.6}; \
                         bounded-real{} LMI negative in f64 (relative depth {depth:.3e})",
                        if opts.disk_radius.is_some() {
                            " and disk"
                        } else {
                            ""
                        }
                    ));
                    *slot = Some(vals);
                }
                None => log(&format!(
                    "vertex {i} controller variables: the explicit formula fails the f64 checks; \
                     solving the vertex SDP"
                )),
            }
        }
    }
    let todo: Vec<usize> = (0..nv).filter(|&i| ctrl[i].is_none()).collect();
    if todo.is_empty() {
        return Ok(Some(ctrl.into_iter().flatten().collect()));
    }
    let mut problems = Vec::new();
    for &i in &todo {
        let mut sdp = Sdp::new();
        let kv = [vertex_vars(p, &mut sdp)];
        let g = sdp.scalar();
        sdp.minimize_scalar(&g, 1.0);
        cov_problem(
            p,
            &[i],
            &kv,
            &AffineMat::constant(xv),
            &AffineMat::constant(yv),
            Err(&g),
            opts,
            &mut sdp,
        )?;
        problems.push((i, sdp, kv[0], g));
    }
    log(&format!(
        "{} vertex problems (controller variables, X and Y fixed): {} variables each, solving...",
        problems.len(),
        problems.first().map_or(0, |pr| pr.1.n_vars())
    ));
    let settings = opts.sdp;
    let solved: Vec<Result<SdpSolution>> = std::thread::scope(|sc| {
        let handles: Vec<_> = problems
            .iter()
            .map(|(i, sdp, _, _)| {
                sc.spawn(move || sdp.solve(&format!("vertex {i} controller variables"), &settings))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join().unwrap_or_else(|_| {
                    Err(Error::numerical(
                        "synthesize",
                        "vertex solve thread panicked",
                    ))
                })
            })
            .collect()
    });
    let mut ok = true;
    for (res, (i, _, k, g)) in solved.into_iter().zip(&problems) {
        let i = *i;
        let name = format!("vertex {i} controller variables (X, Y fixed)");
        match res {
            Ok(s) => {
                if let Some(note) = retry_note(&name, &s) {
                    log(&note);
                }
                log(&format!(
                    "{name}: {} after {} iterations, {:.2} s, gamma_{i} = {:.6}",
                    s.status,
                    s.iterations,
                    s.solve_time_s,
                    s.scalar(g)
                ));
                solves.push(SolveReport::from(&name, &s));
                // The back-off maximizes t, which makes the projection LMIs nearly active at
                // gamma_backoff, so gamma_i lands at gamma_backoff up to solver accuracy.
                if s.scalar(g) <= gamma_backoff * (1.0 + VERTEX_ACCEPT) {
                    ctrl[i] = Some(VertexValues::read(&s, [&k.ah, &k.bh, &k.ch, &k.dh]));
                } else {
                    log(&format!(
                        "{name}: gamma_{i} above the back-off gamma {gamma_backoff}; falling back to the joint problem"
                    ));
                    ok = false;
                }
            }
            Err(e) => {
                log(&format!("{name}: {e}; falling back to the joint problem"));
                ok = false;
            }
        }
    }
    Ok(ok.then(|| ctrl.into_iter().flatten().collect()))
}
