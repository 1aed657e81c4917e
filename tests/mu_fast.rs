//! The fast mixed-mu upper bound against the LMI D-G bound (issue 17, item 2;
//! docs/analysis.md §7), on the default design's closed loop and on seeded random systems.
//!
//! At every frequency, each fast value is re-verified at its own scalings (`verify_upper`).
//! Both bounds are verified feasible points of the same D-G problem, so neither may be
//! below the D-G optimum; where the fast bound is below the tight LMI bound (rel_tol 1e-7),
//! the LMI iteration stalled above the optimum (measured: up to 3.6 % on random system 3 at
//! 8.5 rad/s, where the checked lower bound is 3.1 % below the fast value); those points are
//! counted and printed. At the global peak the fast bound is within 2 % of the LMI bound
//! (asserted); at the secondary peaks (local maxima of the LMI bound) the excess is printed.
//! The screened sweep's peak is an LMI value and lies above every point's bound.
//!
//! Uses `$HYPERLPV_CONTROLLER` (CI sets it to the synthesized controller), else
//! `target/controller.json`.

use hyperlpv::analysis::{
    log_grid, mu_sweep_screened_ss, mu_upper, verify_upper, Block, BlockStructure, MuUpperOptions,
    ScreenedSweep, ScreenedSweepOptions,
};
use hyperlpv::controller::ControllerFile;
use hyperlpv::lti::StateSpace;
use hyperlpv::study::ScheduledLoop;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn setup() {
    // SAFETY: every test sets the same value before any solver call.
    unsafe { std::env::set_var("OPENBLAS_NUM_THREADS", "1") };
}

fn tight() -> MuUpperOptions {
    MuUpperOptions {
        rel_tol: 1e-7,
        gap_tol: 0.0,
        max_iter: 100,
        ..MuUpperOptions::default()
    }
}

/// Compare a screened sweep with tight LMI solves at every point; returns the worst
/// relative excess of the fast bound over the LMI bound at the peaks.
fn check(
    name: &str,
    s: &BlockStructure,
    sys: &StateSpace,
    sw: &ScreenedSweep,
    strict: bool,
) -> f64 {
    let pts = &sw.sweep.points;
    let mut lmi = Vec::with_capacity(pts.len());
    let mut stalled = 0;
    let mut below: f64 = 0.0;
    for (i, p) in pts.iter().enumerate() {
        let m = sys.freq_response(p.w).unwrap();
        let l = mu_upper(s, &m, &tight()).unwrap().beta;
        let f = sw.fast_upper[i];
        // Every fast value is re-checked at its own scalings. Both bounds are verified
        // feasible points of the same D-G problem; where the fast one is more than 2 % below
        // the LMI one, the LMI iteration stalled above the optimum (counted, printed).
        let (d, g) = &sw.fast_scalings[i];
        assert!(
            verify_upper(s, &m, f, d, g).unwrap().passes(),
            "{name}, w = {}: the fast bound {f} fails verification at its scalings",
            p.w
        );
        // ... and no upper bound may be below a checked lower bound of the same matrix (the
        // power iteration is an independent route: a destabilizing Delta of that size exists).
        assert!(
            f >= p.lower * (1.0 - 1e-9) && l >= p.lower * (1.0 - 1e-9),
            "{name}, w = {}: fast {f} / LMI {l} below the checked lower bound {}",
            p.w,
            p.lower
        );
        if f < l * (1.0 - 2e-2) {
            stalled += 1;
        }
        below = below.min(f / l - 1.0);
        lmi.push(l);
    }
    // Local maxima of the LMI bound over the evaluated points (the peaks).
    let mut worst: f64 = 0.0;
    let mut peaks = 0;
    for i in 0..pts.len() {
        let left = i == 0 || lmi[i] >= lmi[i - 1];
        let right = i + 1 == pts.len() || lmi[i] >= lmi[i + 1];
        if left && right {
            peaks += 1;
            let r = sw.fast_upper[i] / lmi[i] - 1.0;
            worst = worst.max(r);
        }
    }
    assert!(peaks >= 1);
    let kg = (0..pts.len())
        .max_by(|&a, &b| lmi[a].total_cmp(&lmi[b]))
        .unwrap();
    let rg = sw.fast_upper[kg] / lmi[kg] - 1.0;
    assert!(
        !strict || rg <= 0.02,
        "{name}, global peak at w = {}: fast {} vs LMI {}",
        pts[kg].w,
        sw.fast_upper[kg],
        lmi[kg]
    );
    // The peak is an LMI value, and no point's fast bound is above it.
    assert!(sw.peak_is_lmi, "{name}: {:?}", sw.sweep.notes);
    let k = pts
        .iter()
        .position(|p| p.w == sw.sweep.upper_peak.0)
        .unwrap();
    assert_eq!(sw.lmi_upper[k], Some(sw.sweep.upper_peak.1));
    for (i, p) in pts.iter().enumerate() {
        let b = sw.lmi_upper[i].unwrap_or(sw.fast_upper[i]);
        assert_eq!(p.upper, b);
        assert!(b <= sw.sweep.upper_peak.1);
    }
    // The global LMI peak over the points agrees with the screened peak.
    let lmax = lmi.iter().copied().fold(0.0, f64::max);
    assert!(
        (sw.sweep.upper_peak.1 - lmax).abs() <= 2e-3 * lmax,
        "{name}: screened peak {} vs tight LMI peak {lmax}",
        sw.sweep.upper_peak.1
    );
    eprintln!(
        "{name}: {} points, {} LMI points, peak {:.5} (fast {:.5}), fast/LMI excess at the \
         global peak {rg:.2e}, worst at the {peaks} local peaks {worst:.2e}, {stalled} points \
         with the LMI more than 2 % above the fast bound (fast/LMI - 1 down to {below:.2e})",
        pts.len(),
        sw.lmi_upper.iter().filter(|l| l.is_some()).count(),
        sw.sweep.upper_peak.1,
        sw.fast_peak.1
    );
    worst
}

#[test]
fn real_loop_fast_bound_against_the_lmi_bound() {
    setup();
    let path = std::env::var("HYPERLPV_CONTROLLER")
        .unwrap_or_else(|_| "target/controller.json".to_string());
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!("no synthesized controller at {path} ({e}); run hyperlpv synth")
    });
    let sl = ScheduledLoop::new(ControllerFile::from_json(&text).unwrap()).unwrap();
    let s = sl.rp_structure().unwrap();
    let grid = log_grid(1e-2, 1e3, 40).unwrap();
    for t in [0.0, 5000.0] {
        let sys = sl.closed_loop_at(&[t]).unwrap();
        let sw = mu_sweep_screened_ss(&s, &sys, &grid, &ScreenedSweepOptions::default()).unwrap();
        check(&format!("T = {t} degF"), &s, &sys, &sw, true);
    }
}

/// A stable random system with lightly damped modes (seeded).
fn random_system(seed: u64) -> StateSpace {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let nx = 8;
    let mut a = DMatrix::zeros(nx, nx);
    for k in 0..4 {
        let w = 10f64.powf(rng.random_range(-1.0..2.0));
        let z = rng.random_range(0.02..0.3);
        let i = 2 * k;
        a[(i, i)] = -z * w;
        a[(i + 1, i + 1)] = -z * w;
        a[(i, i + 1)] = w;
        a[(i + 1, i)] = -w;
    }
    let mut r = |rows: usize, cols: usize, sc: f64| {
        DMatrix::from_fn(rows, cols, |_, _| sc * rng.random_range(-1.0..1.0))
    };
    let (b, c, d) = (r(nx, 8, 1.0), r(7, nx, 0.3), r(7, 8, 0.1));
    StateSpace::new(a, b, c, d).unwrap()
}

/// Random systems: the screened sweep's soundness (peak = LMI value above every point's
/// bound, equal to the tight LMI peak), every fast value re-verified, and the fast bound
/// within 2 % of the tight LMI bound at the global peak (issue 17 item 2; it failed before
/// the trust region of `src/analysis/fast.rs`: random system 3, fast 22.9 vs LMI 15.96 at
/// 0.94 rad/s).
#[test]
fn random_systems_fast_bound_within_2_percent_at_the_peak() {
    random_systems(true);
}

fn random_systems(strict: bool) {
    setup();
    let s = BlockStructure::new(vec![
        Block::real(2),
        Block::real(2),
        Block::complex(1),
        Block::full(2, 3),
    ])
    .unwrap();
    let grid = log_grid(1e-2, 1e3, 30).unwrap();
    for seed in [1, 2, 3] {
        let sys = random_system(seed);
        let sw = mu_sweep_screened_ss(&s, &sys, &grid, &ScreenedSweepOptions::default()).unwrap();
        check(&format!("random system {seed}"), &s, &sys, &sw, strict);
    }
}
