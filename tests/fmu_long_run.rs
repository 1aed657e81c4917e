//! Long runs (issue 6, item 5): the closed-loop FMU (its shared library dlopened, driven through
//! the fmi2 C ABI as a host does) stepped 1e7 times at h = 1 ms (1e4 s of flight; ~8 s on a
//! table node, ~14 s mid-cell, run in two threads) with a frozen temperature and a constant 0.1 rad elevon command from t0,
//! compared at checkpoints on every output with the exact solution of the same linear loop:
//!
//! `x(t0 + tau) = int_0^tau e^{A s} ds B d` (x(t0) = 0), read off the augmented exponential
//! `exp([[A, B], [0, 0]] tau)` computed by `hyperlpv::lti::expm` (Higham's scaling and
//! squaring; the FMU uses tabulated nalgebra exponentials interpolated in T, a different
//! code path) directly at each checkpoint time, never by stepping.
//!
//! Two temperatures: one exactly ON a node of the FMU's internal exponential table (where the
//! interpolation is the identity) and one in the MIDDLE of a table cell (where the Lagrange
//! interpolation error is largest). Also checked: every step returns fmi2OK and every output
//! is finite after every step; the host passes `t0 + k h` (computed from k, never
//! accumulated) and fmi2LastSuccessfulTime equals it (time does not drift); the altitude
//! drifts linearly at the rate of the linear model.
//!
//! `HYPERLPV_LONG_RUN_STEPS=N` changes the number of steps (at least 10; e.g. 1000000 for a
//! quick run): `cargo test --release --test fmu_long_run -- --nocapture` prints the errors
//! (with `HYPERLPV_CONTROLLER=target/controller.json` for the synthesized controller).

mod fmu_dl;

use nalgebra::{DMatrix, DVector};

use fmu_dl::{unzipped, Instance, Lib, Unzipped, FMI2_OK, OUTPUTS, OUTPUT_NAMES};
use hyperlpv::fmu::models::closed_loop::variables::{vr, T_RANGE};
use hyperlpv::lti::expm::expm;
use hyperlpv::sim::closed_loop::{closed_loop, out, LoopSettings, ScheduledController};
use hyperlpv::sim::plant::from_model_and_design;
use hyperlpv::sim::zoh::{Scheme, ZohPropagator, ZohTolerance};
use hyperlpv::sim::AffineLinear;

const H: f64 = 1e-3;
const T0: f64 = 100.0;
const ELEVON: f64 = 0.1;

/// Output rows of the library's closed loop for the FMU outputs in [`OUTPUTS`] order (None:
/// mode_frequency / mode_damping, which are functions of T alone).
const ROWS: [Option<usize>; 11] = [
    Some(out::ALPHA),
    Some(out::ALPHA_DESIRED),
    Some(out::ALPHA_MEASURED),
    Some(out::ELEVON),
    Some(out::CONTROLLER_CMD),
    None,
    None,
    Some(out::PITCH_RATE),
    Some(out::PITCH_ANGLE),
    Some(out::VELOCITY),
    Some(out::ALTITUDE),
];

fn steps() -> usize {
    std::env::var("HYPERLPV_LONG_RUN_STEPS")
        .ok()
        .map(|s| s.parse().expect("HYPERLPV_LONG_RUN_STEPS: an integer"))
        .unwrap_or(10_000_000)
}

/// The exact outputs at `t0 + tau` (state zero at t0, inputs constant).
fn exact(sys: &AffineLinear, temp: f64, tau: f64) -> Vec<f64> {
    let (n, a, b) = (sys.nx(), sys.a(temp), sys.b(temp));
    let mut z = DMatrix::zeros(n + 1, n + 1);
    z.view_mut((0, 0), (n, n)).copy_from(&a);
    z.view_mut((0, n), (n, 1)).copy_from(&b);
    let e = expm(&(z * tau)).expect("expm");
    let x: DVector<f64> = e.column(n).rows(0, n) * ELEVON;
    let mut y = vec![0.0; sys.ny()];
    sys.output_into(temp, &x, &[ELEVON], &mut y);
    y
}

/// The asymptotic altitude rate r_inf and the slowest closed-loop eigenvalue besides the two
/// altitude integrators at temperature `temp` for the constant command.
fn asymptotic_altitude_rate(sys: &AffineLinear, temp: f64) -> (f64, nalgebra::Complex<f64>) {
    use hyperlpv::sim::closed_loop::states::{DESIRED_RIGID, RIGID};
    use hyperlpv::sim::plant::H as ALT;
    let (a, b) = (sys.a(temp), sys.b(temp));
    let n = sys.nx();
    let drop = [RIGID + ALT, DESIRED_RIGID + ALT];
    let keep: Vec<usize> = (0..n).filter(|i| !drop.contains(i)).collect();
    // the integrators feed nothing
    for &d in &drop {
        assert!(
            a.column(d).iter().all(|v| *v == 0.0),
            "altitude state {d} feeds back"
        );
    }
    let a_s = DMatrix::from_fn(keep.len(), keep.len(), |i, j| a[(keep[i], keep[j])]);
    let b_s = DVector::from_fn(keep.len(), |i, _| b[(keep[i], 0)]);
    let x_ss = a_s
        .clone()
        .lu()
        .solve(&(-b_s * ELEVON))
        .expect("A_s nonsingular");
    let r_inf = (0..keep.len())
        .map(|j| a[(RIGID + ALT, keep[j])] * x_ss[j])
        .sum::<f64>()
        + b[(RIGID + ALT, 0)] * ELEVON;
    let slow = a_s
        .complex_eigenvalues()
        .iter()
        .copied()
        .max_by(|p, q| p.re.total_cmp(&q.re))
        .expect("eigenvalues");
    (r_inf, slow)
}

struct RunResult {
    /// max over checkpoints of |fmu - exact| per output
    abs_err: [f64; 11],
    /// max over checkpoints of |exact| per output
    scale: [f64; 11],
    wall: std::time::Duration,
}

fn long_run(
    lib: Lib,
    fmu: &Unzipped,
    sys: &AffineLinear,
    temp: f64,
    n: usize,
    eps_loc: f64,
) -> RunResult {
    let plant = from_model_and_design(&fmu.controller.design).unwrap();
    let (mode_f, mode_z) = plant.mode_frequency_damping(temp, 0.0, 0.0);
    let mut inst = Instance::new(lib, fmu, "long", T0);
    assert_eq!(
        inst.set_real(&[vr::TEMPERATURE, vr::ELEVON_CMD], &[temp, ELEVON]),
        FMI2_OK
    );
    // checkpoints: a few early ones through the transient, then every n/10 steps
    let mut checks: Vec<usize> = [1, 10, 100, 1_000, 10_000, 100_000]
        .into_iter()
        .filter(|&k| k < n / 10)
        .collect();
    checks.extend((1..=10).map(|j| j * n / 10));
    let mut next = 0;
    let mut y = [0.0; 11];
    let mut abs_err = [0.0f64; 11];
    let mut scale = [0.0f64; 11];
    let mut alt = Vec::new(); // (k, fmu altitude, exact altitude) at the decade checkpoints
    let start = std::time::Instant::now();
    for k in 0..n {
        let t = T0 + k as f64 * H;
        let st = inst.do_step(t, H);
        assert_eq!(st, FMI2_OK, "T {temp}: step {k} at t = {t} refused");
        assert_eq!(inst.get_real(&OUTPUTS, &mut y), FMI2_OK);
        if !y.iter().all(|v| v.is_finite()) {
            panic!("T {temp}: non-finite output after step {k}: {y:?}");
        }
        let kk = k + 1;
        if next < checks.len() && kk == checks[next] {
            next += 1;
            // time: fmi2LastSuccessfulTime is the host's t0 + k h to within the rounding of
            // that one sum (no accumulation over the k steps)
            let t_end = T0 + kk as f64 * H;
            let last = inst.last_successful_time();
            assert!(
                (last - t_end).abs() <= 2.0 * f64::EPSILON * t_end,
                "T {temp}: time drift at step {kk}: FMU {last}, host {t_end}"
            );
            let ex = exact(sys, temp, kk as f64 * H);
            for (i, row) in ROWS.iter().enumerate() {
                let want = match row {
                    Some(r) => ex[*r],
                    None if i == 5 => mode_f,
                    None => mode_z,
                };
                scale[i] = scale[i].max(want.abs());
                let err = (y[i] - want).abs();
                abs_err[i] = abs_err[i].max(err);
                // Tolerance (see the module docs and `main_test`): the FMU's step map has a
                // local relative error <= eps_loc (the propagator's a priori interpolation
                // bound plus rounding); in the worst case (the altitude integrator keeps
                // every step's error) these add up without decay over the k steps, so the
                // error is at most k eps_loc times the size of the solution. The scale is the
                // largest |exact| of this output so far, plus the largest over all outputs
                // scaled by 1e-3 for outputs that pass near zero.
                let tol = kk as f64 * eps_loc * (scale[i] + 1e-3 * scale[10].max(1.0));
                assert!(
                    err <= tol,
                    "T {temp}: step {kk}: {} = {} vs exact {want}: error {err:e} > tol {tol:e}",
                    OUTPUT_NAMES[i],
                    y[i]
                );
            }
            if kk >= n / 10 {
                alt.push((kk, y[10], ex[out::ALTITUDE]));
            }
        }
    }
    let wall = start.elapsed();
    // The altitude drifts linearly, as the linear model says: all other states settle to
    // x_ss = -A_s^-1 B_s d (A_s: A without the two altitude integrators, of the plant and
    // of the desired model), so h' tends to r_inf = A[h, s] x_ss. The FMU's altitude
    // increments over the checkpoint intervals equal the exact solution's (which contain the
    // decaying transient of the slow modes), and their deviation from r_inf dt is the exact
    // one's: it shrinks at the slowest closed-loop rate (long runs: to ~0).
    let (r_inf, slow) = asymptotic_altitude_rate(sys, temp);
    let dt_chk = (n / 10) as f64 * H;
    let mut last_dev = f64::NAN;
    for w in alt.windows(2) {
        let (f, e) = (w[1].1 - w[0].1, w[1].2 - w[0].2);
        let tol = w[1].0 as f64 * eps_loc * 2.0 * w[1].2.abs().max(1.0);
        assert!(
            (f - e).abs() <= tol,
            "T {temp}: altitude increment to step {}: FMU {f}, exact {e}, tol {tol:e}",
            w[1].0
        );
        let dev = (f / dt_chk - r_inf).abs();
        let dev_exact = (e / dt_chk - r_inf).abs();
        assert!(
            dev <= dev_exact + tol / dt_chk,
            "T {temp}: altitude rate deviation {dev} vs the linear model's {dev_exact}"
        );
        last_dev = dev;
    }
    let last = alt.last().unwrap();
    println!(
        "T {temp}: altitude {:.9e} ft after {n} steps (exact {:.9e}); rate over the last \
         {dt_chk} s {:.9e} ft/s, asymptotic rate r_inf {r_inf:.9e} ft/s (relative deviation \
         {:.2e}; slowest closed-loop mode {slow:.3e} 1/s)",
        last.1,
        last.2,
        (last.1 - alt[alt.len() - 2].1) / dt_chk,
        last_dev / r_inf.abs()
    );
    assert!(r_inf.abs() > 0.0 && last.1.signum() == r_inf.signum());
    RunResult {
        abs_err,
        scale,
        wall,
    }
}

#[test]
fn main_test() {
    let n = steps();
    let fmu = unzipped("longrun");
    let lib = Lib::open(&fmu.so);
    let plant = from_model_and_design(&fmu.controller.design).unwrap();
    let k = ScheduledController::from_file(&fmu.controller).unwrap();
    let sys = closed_loop(&plant, &k, &LoopSettings::default()).unwrap();
    // the FMU's own table for h (same system, range and tolerance as the FMU builds)
    let mut prop = ZohPropagator::new(&sys, T_RANGE.0, T_RANGE.1, ZohTolerance::default()).unwrap();
    let scheme = prop.scheme(H).unwrap();
    println!("FMU scheme for h = {H}: {scheme:?}");
    let (on, off, bound) = match scheme {
        Scheme::Table {
            dt, degree, bound, ..
        } => {
            let half = degree.div_ceil(2);
            let origin = T_RANGE.0 - half as f64 * dt;
            // node and cell middle near 60 % of the range (hot: the mode has softened)
            let j = half + (0.6 * (T_RANGE.1 - T_RANGE.0) / dt).round() as usize;
            (
                origin + j as f64 * dt,
                origin + (j as f64 + 0.5) * dt,
                bound,
            )
        }
        other => panic!("expected a tabulated scheme for h = {H}, got {other:?}"),
    };
    // local relative error per step: the a priori interpolation bound plus rounding of the
    // (p + 1) matrix-vector products of length n + 1 (a generous 8 (n + 1) eps)
    let eps_loc = bound + 8.0 * (sys.nx() + 1) as f64 * f64::EPSILON;
    println!(
        "{} states, controller {}, eps_loc = {eps_loc:e}; {n} steps per temperature",
        sys.nx(),
        if fmu.fixture {
            "TEST FIXTURE"
        } else {
            "synthesized"
        }
    );
    // the two temperatures in two threads (one instance each)
    let cases = [("on a table node", on), ("mid-cell", off)];
    let (fmu, sys) = (&fmu, &sys);
    let results: Vec<RunResult> = std::thread::scope(|s| {
        let hs: Vec<_> = cases
            .iter()
            .map(|&(_, temp)| s.spawn(move || long_run(lib, fmu, sys, temp, n, eps_loc)))
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for ((label, temp), r) in cases.into_iter().zip(results) {
        println!(
            "T = {temp} degF ({label}): {n} steps in {:.2?} ({:.0} ns/step incl. GetReal of all outputs)",
            r.wall,
            r.wall.as_nanos() as f64 / n as f64
        );
        for (i, name) in OUTPUT_NAMES.iter().enumerate() {
            let rel = if r.scale[i] > 0.0 {
                r.abs_err[i] / r.scale[i]
            } else {
                0.0
            };
            println!(
                "  {name:15} max |err| {:.3e}   max |exact| {:.6e}   relative {rel:.3e}",
                r.abs_err[i], r.scale[i]
            );
        }
    }
}
