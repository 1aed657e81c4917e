//! Benchmark of the default synthesis (issue 3): `run_design` on the default design, the same
//! path as `hyperlpv synth` (gamma minimization, back-off, vertex controller solves,
//! certificate, frozen-T verification), repeated and timed, with Clarabel's own time and the
//! problem assembly time of every solve.
//!
//! Run: `OPENBLAS_NUM_THREADS=1 cargo bench --bench synth [-- RUNS]` (default 3 runs).
//! The cvxpy + Clarabel baseline of the same LMIs, timed in the same run as the Rust CLI, is
//! `benches/synth_baseline.py`.

use std::time::Instant;

use hyperlpv::design::{load_setup, run_design};

fn main() {
    // SAFETY: set before the first BLAS call (Sdp::solve also forces one BLAS thread).
    unsafe { std::env::set_var("OPENBLAS_NUM_THREADS", "1") };
    let runs: usize = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with('-'))
        .and_then(|a| a.parse().ok())
        .unwrap_or(3);
    let setup = load_setup(None).expect("default design");
    let mut totals = Vec::new();
    for run in 0..runs {
        let t0 = Instant::now();
        let o = run_design(&setup, &mut |_| {}).expect("default design synthesizes");
        let total = t0.elapsed().as_secs_f64();
        totals.push(total);
        let s = &o.design.synthesis;
        let solves: Vec<_> = s
            .solves
            .iter()
            .chain(o.design.certificate.solve.as_ref())
            .collect();
        let solver: f64 = solves.iter().map(|r| r.solve_time_s).sum();
        let setup_s: f64 = solves.iter().map(|r| r.setup_time_s).sum();
        println!(
            "run {run}: {total:.2} s wall; gamma_opt {:.6}, gamma_certified {:.6}",
            s.gamma_opt, o.design.certificate.gamma
        );
        for r in &solves {
            println!(
                "  {:<48} {:>6.2} s Clarabel, {:>6.3} s assembly, {} iterations, {} vars, {} rows",
                r.problem, r.solve_time_s, r.setup_time_s, r.iterations, r.n_vars, r.n_rows
            );
        }
        println!(
            "  sum over solves: Clarabel {solver:.2} s (the vertex solves run on parallel \
             threads), assembly {setup_s:.3} s"
        );
    }
    totals.sort_by(|a, b| a.total_cmp(b));
    println!(
        "default synthesis end to end: min {:.2} s, median {:.2} s over {runs} runs",
        totals[0],
        totals[totals.len() / 2]
    );
}
