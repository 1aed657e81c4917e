//! The text summary of a certified run (what `hyperlpv synth` prints): bounds, certificate,
//! verification and every solver status, so nothing the solver said is swallowed.

use super::pipeline::RunOutcome;

/// The summary table of a certified run, one row per number.
pub fn summary(o: &RunOutcome) -> String {
    let s = &o.design.synthesis;
    let c = &o.design.certificate;
    let v = &o.verification;
    let mut t = String::new();
    let mut row = |k: &str, val: String| t.push_str(&format!("  {k:<44} {val}\n"));
    row(
        if s.gamma_opt_with_disk {
            "gamma_opt (synthesis LMI bound, with the disk)"
        } else {
            "gamma_opt (synthesis LMI bound, WITHOUT the disk)"
        },
        format!("{:.6}", s.gamma_opt),
    );
    row(
        "gamma after back-off (synthesis bound)",
        format!("{:.6}  (t = {:.3e})", s.gamma_backoff, s.t_backoff),
    );
    row(
        "gamma_certified (closed-loop LMI, checked)",
        match c.gamma_sdp {
            Some(g) => format!("{:.6}  (SDP gamma {g:.6})", c.gamma),
            None => format!("{:.6}", c.gamma),
        },
    );
    row("  P from", c.source.clone());
    row(
        "  certified for",
        "synthesis model w -> z, any T(t) in the box".into(),
    );
    row(
        "  P > 0: min eig / rounding allowance",
        format!(
            "{:.3e} / {:.3e}",
            c.p_check.extreme_eig, c.p_check.allowance
        ),
    );
    for (i, vc) in c.vertex_checks.iter().enumerate() {
        row(
            &format!("  vertex {i}: max eig / allowance (slack)"),
            format!(
                "{:.3e} / {:.3e}  ({:.3e})",
                vc.extreme_eig,
                vc.allowance,
                vc.slack()
            ),
        );
    }
    row(
        "  strict-slack re-solve",
        c.strict_slack
            .map_or("not needed".into(), |s| format!("slack s = {s:.3e}")),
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
    match &o.physical.certificate {
        Some(pc) => {
            let w = pc.worst_vertex();
            row(
                "FMU physical loop: certified box",
                format!(
                    "{} ({} vertices)",
                    pc.certificate.loop_name,
                    pc.certificate.vertices.len()
                ),
            );
            row(
                "  quadratic stability, L2 gain d -> alpha-alpha_des",
                format!(
                    "proven, gamma <= {:.6} (SDP {:.6})",
                    pc.gamma(),
                    pc.gamma_sdp
                ),
            );
            row(
                "  min eig P / allowance",
                format!(
                    "{:.3e} / {:.1e}",
                    pc.certificate.p_min_eig, pc.certificate.p_allowance
                ),
            );
            row(
                "  worst vertex: max eig / allowance",
                format!(
                    "vertex {}: {:.3e} / {:.1e}",
                    w.vertex, w.extreme_eig, w.allowance
                ),
            );
            row(
                "  balancing cond, multi-affinity defect",
                format!(
                    "{:.1e}, {:.1e}",
                    pc.physical_loop.scaling_condition(),
                    pc.physical_loop.multi_affine_defect
                ),
            );
        }
        None => row(
            "FMU physical loop",
            "NOT certified (only frozen-T checks)".to_string(),
        ),
    }
    for (which, why) in &o.physical.failures {
        row(
            &format!("FMU physical loop, {which:?} box"),
            format!("not certified: {why}"),
        );
    }
    row("controller order", format!("{}", s.controller.order()));
    row(
        "fastest controller pole (rad/s)",
        format!("{:.4e}", v.fastest_controller_pole),
    );
    row(
        "cond(M), cond(N)",
        format!("{:.3e}, {:.3e}", s.cond_m, s.cond_n),
    );
    let physical_solve = o.physical.certificate.as_ref().map(|p| &p.solve);
    for r in s
        .solves
        .iter()
        .chain(c.solve.as_ref())
        .chain(physical_solve)
    {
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
    if let Some(r) = &o.robust {
        robust_rows(r, &mut row);
    }
    row("total time (s)", format!("{:.2}", o.elapsed_s));
    t
}

/// The D-K rows: every iteration (K-step bound, D-step certified bound, best so far, any
/// increase), gamma_robust with what it proves, and the final scalings (docs/synthesis.md §12).
fn robust_rows(r: &crate::synthesis::dk::DkRun, row: &mut dyn FnMut(&str, String)) {
    for it in &r.iterations {
        row(
            &format!("D-K iteration {}", it.iteration),
            format!(
                "K-step gamma_opt {:.6}, D-step gamma {:.6}, best {:.6}  ({:.1} s + {:.1} s, {} SDPs){}",
                it.gamma_k_step,
                it.gamma_d_step,
                it.gamma_best,
                it.k_step_s,
                it.d_step_s,
                it.d_step_solves,
                if it.increase.is_some() { "  WENT UP" } else { "" }
            ),
        );
        if let Some(why) = &it.increase {
            row("  why", why.clone());
        }
    }
    row("D-K stop", r.stop_reason.clone());
    let d = &r.d_step;
    row(
        "gamma_robust (scaled LMI, checked)",
        format!(
            "{:.6}  (best iterate {}, not certified below {:.6})",
            d.gamma, r.best, d.gamma_lower
        ),
    );
    row(
        "  certified for",
        "performance w -> z, any T(t) in the box, structured time-varying uncertainty of \
         norm <= 1/gamma_robust"
            .into(),
    );
    row(
        "  P > 0: min eig / rounding allowance",
        format!(
            "{:.3e} / {:.3e}",
            d.certificate.p_min_eig, d.certificate.p_allowance
        ),
    );
    for v in &d.certificate.vertices {
        row(
            &format!("  vertex {}: max eig / allowance", v.vertex),
            format!("{:.3e} / {:.3e}", v.extreme_eig, v.allowance),
        );
    }
    row("final scalings", d.scalings.describe());
    row("D-K time (s)", format!("{:.2}", r.elapsed_s));
}
