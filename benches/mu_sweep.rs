//! Benchmark of the mixed-mu sweep (issue 5 acceptance): 200 log-spaced frequencies over
//! 1e-2 .. 1e3 rad/s (plus peak refinement) at two "temperatures" of a closed-loop-like
//! random stable system with the structure of docs/analysis.md §2 {delta1 I2 real, delta2 I2 real, 1x1
//! complex, 2x3 full complex performance block} (M is 7 x 8).
//!
//! The same measurements are then made on the real closed loop of the default design at
//! T = 0 and T = 5000 degF (structure of docs/analysis.md §2; M is 7 x 8 there too).
//!
//! Run: `OPENBLAS_NUM_THREADS=1 cargo bench --bench mu_sweep [-- loop|analyze]` (`loop`: the
//! real loop only; `analyze`: only the first measurement, the exact `hyperlpv analyze
//! --temperatures 0,5000 --frequencies 200` library path against the same call with the LMI
//! bound at every frequency). It prints the sweep times (the two temperatures one after the other, and in
//! two threads), and writes `target/mu_baseline_input.json` and
//! `target/mu_loop_baseline_input.json` (10 frequencies each: M and the upper bounds) for
//! `benches/mu_baseline.py PATH`, which recomputes the same bound with cvxpy.
//!
//! Issue 17 (item 2): each pair is also swept by the screened route (fast bound at every
//! frequency, LMI at the peaks, docs/analysis.md §7), timed against the LMI sweep of the same
//! run, with both peaks printed.

use std::time::Instant;

use hyperlpv::analysis::{
    default_grid, log_grid, mu_sweep_screened_ss, mu_sweep_ss, mu_upper, Block, BlockStructure,
    MuSweep, MuSweepOptions, MuUpperOptions, ScreenedSweep, ScreenedSweepOptions,
};
use hyperlpv::controller::ControllerFile;
use hyperlpv::design::{load_setup, run_design};
use hyperlpv::lti::StateSpace;
use hyperlpv::study::{analyze, AnalyzeOptions, ScheduledLoop};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A stable modal system: lightly damped modes between 0.3 and 80 rad/s and two real poles;
/// `shift` scales the mode frequencies and damping like a temperature change would.
fn system(shift: f64) -> StateSpace {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let nx = 12;
    let mut a = DMatrix::zeros(nx, nx);
    let modes = [
        (0.3, 0.3),
        (2.0, 0.1),
        (8.0, 0.05),
        (17.6, 0.027),
        (80.0, 0.2),
    ];
    for (k, &(w, z)) in modes.iter().enumerate() {
        let (w, z) = (w * shift, z * shift);
        let i = 2 * k;
        a[(i, i)] = -z * w;
        a[(i + 1, i + 1)] = -z * w;
        a[(i, i + 1)] = w;
        a[(i + 1, i)] = -w;
    }
    a[(10, 10)] = -0.05;
    a[(11, 11)] = -300.0;
    let mut r = |rows: usize, cols: usize, s: f64| {
        DMatrix::from_fn(rows, cols, |_, _| s * (2.0 * rng.random::<f64>() - 1.0))
    };
    let b = r(nx, 8, 1.0);
    let c = r(7, nx, 0.3);
    let d = r(7, 8, 0.1);
    StateSpace::new(a, b, c, d).expect("valid system")
}

fn structure() -> BlockStructure {
    BlockStructure::new(vec![
        Block::real(2),
        Block::real(2),
        Block::complex(1),
        Block::full(2, 3),
    ])
    .expect("valid structure")
}

fn report(name: &str, s: &MuSweep) {
    println!(
        "  {name}: {} points, upper peak {:.5} at {:.4} rad/s, lower peak {:.5} at {:.4} rad/s, \
         {} SDP solves, {} not converged, {} notes",
        s.points.len(),
        s.upper_peak.1,
        s.upper_peak.0,
        s.lower_peak.1,
        s.lower_peak.0,
        s.sdp_solves,
        s.points.iter().filter(|p| !p.converged).count(),
        s.notes.len()
    );
    let worst = s
        .points
        .iter()
        .filter(|p| p.lower > 0.0)
        .map(|p| p.upper / p.lower)
        .fold(1.0, f64::max);
    println!("  {name}: worst upper/lower ratio over points with a lower bound: {worst:.4}");
    for n in s.notes.iter().take(3) {
        println!("  {name}: note: {n}");
    }
}

/// The closed loop of the default design at T = 0 and T = 5000 degF, from the controller
/// file named by `HYPERLPV_CONTROLLER` (or `target/controller.json`), synthesized here when
/// neither exists.
fn real_loop() -> (ScheduledLoop, BlockStructure, [StateSpace; 2]) {
    let path = std::env::var("HYPERLPV_CONTROLLER").map_or_else(
        |_| std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/controller.json"),
        std::path::PathBuf::from,
    );
    let file = match std::fs::read_to_string(&path) {
        Ok(text) => ControllerFile::from_json(&text).expect("valid controller file"),
        Err(_) => {
            println!("no {}: synthesizing the default design", path.display());
            let setup = load_setup(None).expect("default design");
            run_design(&setup, &mut |_| {}).expect("synthesis").file
        }
    };
    let sl = ScheduledLoop::new(file).expect("controller file");
    let s = sl.rp_structure().expect("structure");
    let cold = sl.closed_loop_at(&[0.0]).expect("closed loop");
    let hot = sl.closed_loop_at(&[5000.0]).expect("closed loop");
    (sl, s, [cold, hot])
}

/// Time the sweeps of two systems (sequential, one thread each, upper bound only), compare the
/// sweep's upper bound with a tight cold-start solve at 10 frequencies, and write those 10
/// matrices for `benches/mu_baseline.py` to `target/<json_name>`.
fn bench_pair(title: &str, s: &BlockStructure, systems: &[StateSpace; 2], json_name: &str) {
    let grid = default_grid();
    let opts = MuSweepOptions::default();
    println!("{title}");
    let t0 = Instant::now();
    let seq: Vec<MuSweep> = systems
        .iter()
        .map(|g| mu_sweep_ss(s, g, &grid, &opts).expect("sweep"))
        .collect();
    let t_seq = t0.elapsed().as_secs_f64();
    println!(
        "sequential: 2 x {} frequencies (+ refinement): {t_seq:.3} s",
        grid.len()
    );
    report("T0", &seq[0]);
    report("T1", &seq[1]);

    // Issue 17 item 2: the fast bound at every frequency, the LMI bound at the peaks, against
    // the LMI sweep above (the baseline, same run, same grid and refinement).
    let sopts = ScreenedSweepOptions::default();
    let t0 = Instant::now();
    let scr: Vec<ScreenedSweep> = systems
        .iter()
        .map(|g| mu_sweep_screened_ss(s, g, &grid, &sopts).expect("screened sweep"))
        .collect();
    let t_scr = t0.elapsed().as_secs_f64();
    println!(
        "screened (fast bound at every frequency, LMI at the peaks), sequential: {t_scr:.3} s \
         ({:.1}x faster than the LMI sweep)",
        t_seq / t_scr
    );
    for (k, (sc, base)) in scr.iter().zip(&seq).enumerate() {
        println!(
            "  T{k}: screened peak {:.5} at {:.4} rad/s (LMI value: {}), fast peak {:.5}, {} LMI \
             points ({} SDP solves), {} points; LMI-sweep peak {:.5} at {:.4} rad/s \
             (difference {:+.2e} relative)",
            sc.sweep.upper_peak.1,
            sc.sweep.upper_peak.0,
            sc.peak_is_lmi,
            sc.fast_peak.1,
            sc.lmi_upper.iter().filter(|l| l.is_some()).count(),
            sc.sweep.sdp_solves,
            sc.sweep.points.len(),
            base.upper_peak.1,
            base.upper_peak.0,
            sc.sweep.upper_peak.1 / base.upper_peak.1 - 1.0
        );
        for n in sc.sweep.notes.iter().take(3) {
            println!("  T{k}: note: {n}");
        }
    }
    let t0 = Instant::now();
    std::thread::scope(|sc| {
        let hs: Vec<_> = systems
            .iter()
            .map(|g| {
                let grid = &grid;
                let sopts = &sopts;
                sc.spawn(move || mu_sweep_screened_ss(s, g, grid, sopts).expect("sweep"))
            })
            .collect();
        for h in hs {
            h.join().expect("thread");
        }
    });
    let t_scr_par = t0.elapsed().as_secs_f64();
    println!("screened, two threads (one per temperature): {t_scr_par:.3} s");

    let t0 = Instant::now();
    let par: Vec<MuSweep> = std::thread::scope(|sc| {
        let hs: Vec<_> = systems
            .iter()
            .map(|g| {
                let grid = &grid;
                sc.spawn(move || mu_sweep_ss(s, g, grid, &opts).expect("sweep"))
            })
            .collect();
        hs.into_iter().map(|h| h.join().expect("thread")).collect()
    });
    let t_par = t0.elapsed().as_secs_f64();
    println!("two threads (one per temperature): {t_par:.3} s");
    assert_eq!(par[0].upper_peak, seq[0].upper_peak);

    let uopts = MuSweepOptions {
        with_lower: false,
        ..opts
    };
    let t0 = Instant::now();
    for g in systems {
        mu_sweep_ss(s, g, &grid, &uopts).expect("sweep");
    }
    println!(
        "upper bound only, sequential: {:.3} s",
        t0.elapsed().as_secs_f64()
    );

    // Cold-start (no warm start) accuracy reference: a tight tolerance at 10 frequencies.
    let tight = MuUpperOptions {
        rel_tol: 1e-7,
        gap_tol: 1e-7,
        max_iter: 100,
        ..MuUpperOptions::default()
    };
    let (nz, nw) = (s.rows(), s.cols());
    let mut rows = Vec::new();
    let mut worst: f64 = 0.0;
    for k in (0..grid.len()).step_by(20) {
        let w = grid[k];
        let m = systems[0].freq_response(w).expect("response");
        let ub_sweep = seq[0]
            .points
            .iter()
            .find(|p| p.w == w)
            .expect("grid point")
            .upper;
        let ub_tight = mu_upper(s, &m, &tight).expect("upper").beta;
        worst = worst.max((ub_sweep - ub_tight) / ub_tight);
        println!("  w = {w:.4e}: sweep {ub_sweep:.6}, tight {ub_tight:.6}");
        rows.push(serde_json::json!({
            "w": w,
            "re": (0..nz).map(|i| (0..nw).map(|j| m[(i, j)].re).collect::<Vec<_>>()).collect::<Vec<_>>(),
            "im": (0..nz).map(|i| (0..nw).map(|j| m[(i, j)].im).collect::<Vec<_>>()).collect::<Vec<_>>(),
            "upper_sweep": ub_sweep,
            "upper_tight": ub_tight,
        }));
    }
    println!(
        "sweep upper bound vs tight (rel_tol 1e-7) solve at 10 frequencies: worst relative excess {worst:.2e}"
    );
    let blocks: Vec<_> = s
        .blocks()
        .iter()
        .map(|b| {
            let kind = if b.is_real() {
                "real"
            } else if b.is_scalar() {
                "complex"
            } else {
                "full"
            };
            serde_json::json!([kind, b.rows(), b.cols()])
        })
        .collect();
    let out = serde_json::json!({
        "blocks": blocks,
        "points": rows,
        "rust_sweep_seconds_sequential": t_seq,
        "rust_sweep_seconds_two_threads": t_par,
        "rust_screened_seconds_sequential": t_scr,
        "rust_screened_seconds_two_threads": t_scr_par,
    });
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target");
    std::fs::create_dir_all(&dir).expect("target dir");
    let path = dir.join(json_name);
    std::fs::write(&path, serde_json::to_string_pretty(&out).expect("json")).expect("write");
    println!("wrote {}", path.display());
}

/// The exact library path of `hyperlpv analyze --temperatures 0,5000 --frequencies 200`
/// (`study::analyze`: the sweeps in parallel, one thread per core, plus the frozen norms and
/// modes) on the default route (fast bound everywhere, LMI at the peaks) against the same
/// call with the LMI bound at every frequency (`screened: None`), in the same run.
fn bench_analyze(sl: &ScheduledLoop) {
    let base = AnalyzeOptions {
        temperatures: vec![0.0, 5000.0],
        grid: log_grid(1e-2, 1e3, 200).expect("grid"),
        ..AnalyzeOptions::default()
    };
    let lmi_everywhere = AnalyzeOptions {
        screened: None,
        ..base.clone()
    };
    println!("analyze path (study::analyze), T = 0, 5000 degF, 200 frequencies:");
    let time = |o: &AnalyzeOptions| {
        let t0 = Instant::now();
        let a = analyze(sl, o, |_, _, _| {}).expect("analyze");
        (t0.elapsed().as_secs_f64(), a)
    };
    let (t_scr, a_scr) = time(&base);
    let (t_lmi, a_lmi) = time(&lmi_everywhere);
    println!(
        "  default route (screened): {t_scr:.3} s, peaks {:?} (LMI values: {:?})",
        a_scr.mu_upper_peak, a_scr.mu_upper_peak_is_lmi
    );
    println!(
        "  LMI bound at every frequency: {t_lmi:.3} s, peaks {:?}",
        a_lmi.mu_upper_peak
    );
    println!("  ratio LMI-everywhere / default: {:.2}x", t_lmi / t_scr);
}

fn main() {
    // SAFETY: set before any solver call, single-threaded at this point.
    unsafe { std::env::set_var("OPENBLAS_NUM_THREADS", "1") };
    let only_loop = std::env::args().any(|a| a == "loop");
    let only_analyze = std::env::args().any(|a| a == "analyze");
    let (sl, s, loops) = real_loop();
    bench_analyze(&sl);
    if only_analyze {
        return;
    }
    if !only_loop {
        bench_pair(
            "mu sweep benchmark: random system, M 7x8, structure {real I2, real I2, complex 1x1, full 2x3}",
            &structure(),
            &[system(1.0), system(0.8)],
            "mu_baseline_input.json",
        );
    }
    bench_pair(
        "mu sweep benchmark: the default design's closed loop at T = 0 and T = 5000 degF",
        &s,
        &loops,
        "mu_loop_baseline_input.json",
    );
}
