//! Benchmark of the rate-bounded design (issue 13, docs/synthesis.md §13.7) against the
//! quadratic design in the same run: `run_design` on the default design (the baseline), then
//! the rate-bounded synthesis of `examples/design_rate.toml` (11 grid temperatures, basis
//! {1, T}, 500 degF/s, rate-free) with the time of every SDP solve (where the time goes).
//! The target of issue 13 is <= 60 s for the rate-bounded design.
//!
//! Run: `OPENBLAS_NUM_THREADS=1 nice -n 10 cargo bench --bench rate` (about 11 min today).

use std::time::Instant;

use hyperlpv::design::rate::rate_setup;
use hyperlpv::design::{load_setup, run_design};
use hyperlpv::synthesis::rate::synthesize_rate;

fn main() {
    // SAFETY: set before the first BLAS call (Sdp::solve also forces one BLAS thread).
    unsafe { std::env::set_var("OPENBLAS_NUM_THREADS", "1") };
    let t0 = Instant::now();
    let q = run_design(&load_setup(None).expect("default design"), &mut |_| {})
        .expect("the quadratic design synthesizes");
    let tq = t0.elapsed().as_secs_f64();
    println!(
        "quadratic (default design): {tq:.2} s wall; gamma_opt {:.6}, gamma_certified {:.6}",
        q.design.synthesis.gamma_opt, q.design.certificate.gamma
    );
    let setup = load_setup(Some(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/design_rate.toml"
    ))))
    .expect("examples/design_rate.toml");
    let rd = setup.rate.clone().expect("a [rate_bounded] table");
    let t1 = Instant::now();
    let rs = rate_setup(&setup, &rd).expect("rate problem");
    let assembly = t1.elapsed().as_secs_f64();
    let syn = synthesize_rate(&rs.problem, &rs.options, &mut |_| {})
        .expect("the rate-bounded synthesis solves");
    let tr = t1.elapsed().as_secs_f64();
    println!(
        "rate-bounded (11 points, basis {{1, T}}, 500 degF/s): {tr:.2} s wall (plant assembly {assembly:.2} s); gamma_opt {:.6}, back-off {:.6}, certified by the synthesis' check: {:?}",
        syn.gamma_opt, syn.gamma_backoff, syn.gamma_certified
    );
    for s in &syn.solves {
        println!(
            "  {}: {} in {} iterations, solver {:.2} s, setup {:.2} s, {} variables, {} rows",
            s.problem, s.status, s.iterations, s.solve_time_s, s.setup_time_s, s.n_vars, s.n_rows
        );
    }
    println!(
        "ratio rate-bounded / quadratic: {:.1} (target: rate-bounded <= 60 s: {})",
        tr / tq,
        if tr <= 60.0 { "met" } else { "NOT met" }
    );
}
