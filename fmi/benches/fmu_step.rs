//! The FMU step (issue 17, item 3): the seed's 10 s scenario at h = 1 ms (temperature ramp
//! 0 -> 5000 degF, elevon command 0.1 rad; per step: set the two inputs, fmi2DoStep, get alpha)
//! through the exported fmi2 functions of this crate, as a host calls them (here linked, not
//! dlopened; `tests/c_host/host.c` is the outside-host version and prints its own time).
//!
//! Baseline in the same run: the per-step kernel, `sim::zoh::combine` (the interpolated step
//! map in one pass over the columns, AVX2 + FMA where the CPU has them), against its portable
//! (SSE2) form and the first route, p + 1 separate `gemv`s with nalgebra, on matrices of the
//! FMU's own table shape (n x (n + m), p + 1 = 4).
//!
//! `cargo bench -p hyperlpv-fmi --bench fmu_step [-- RUNS]` with
//! `HYPERLPV_CONTROLLER=target/controller.json` (else the test fixture controller, which is
//! smaller and says so). The first run builds the exponential tables (cold); the median of the
//! others is the steady state a long co-simulation sees.

use std::ffi::CString;
use std::ptr::null;
use std::time::Instant;

use hyperlpv::controller::ControllerFile;
use hyperlpv::fmu::guid::guid;
use hyperlpv::fmu::models::closed_loop::{self, variables::vr};
use hyperlpv::sim::fixture::fixture_controller;
use hyperlpv::sim::zoh::{combine, combine_portable};
use hyperlpv_fmi::fmi2Status::fmi2OK;
use hyperlpv_fmi::*;
use nalgebra::{DMatrix, DVector};

const H: f64 = 1e-3;
const STEPS: usize = 10_000;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// On a fresh instance, the scenario twice in a row (t = 0..10 s, then 10..20 s with the same
/// ramp): the first pass builds the exponential tables as T sweeps its range (cold), the
/// second runs on built tables (warm, what a long co-simulation sees). Returns the two loop
/// times in seconds and the final alpha.
fn scenario(guid: &CString, uri: &CString) -> (f64, f64, f64) {
    let name = CString::new("bench").unwrap();
    unsafe {
        let c = fmi2Instantiate(
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            uri.as_ptr(),
            null(),
            fmi2False,
            fmi2False,
        );
        assert!(!c.is_null(), "fmi2Instantiate refused the controller");
        assert_eq!(
            fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
            fmi2OK
        );
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        let inputs = [vr::TEMPERATURE, vr::ELEVON_CMD];
        let alpha_vr = vr::ALPHA;
        let mut alpha = 0.0;
        let mut secs = [0.0; 2];
        for (pass, s) in secs.iter_mut().enumerate() {
            let t0 = Instant::now();
            for k in 0..STEPS {
                let t = (pass * STEPS + k) as f64 * H;
                let v = [5000.0 * (k as f64 * H) / 10.0, 0.1];
                assert_eq!(fmi2SetReal(c, inputs.as_ptr(), 2, v.as_ptr()), fmi2OK);
                assert_eq!(fmi2DoStep(c, t, H, fmi2True), fmi2OK);
                assert_eq!(fmi2GetReal(c, &alpha_vr, 1, &mut alpha), fmi2OK);
            }
            *s = t0.elapsed().as_secs_f64();
        }
        fmi2FreeInstance(c);
        (secs[0], secs[1], alpha)
    }
}

fn main() {
    let runs: usize = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with('-'))
        .map(|a| a.parse().expect("RUNS: an integer"))
        .unwrap_or(21)
        .max(3);
    let (bytes, which) = match std::env::var("HYPERLPV_CONTROLLER") {
        Ok(p) => (std::fs::read(&p).expect("HYPERLPV_CONTROLLER: readable"), p),
        Err(_) => (
            fixture_controller().to_json().into_bytes(),
            "the test fixture controller (set HYPERLPV_CONTROLLER for the synthesized one)".into(),
        ),
    };
    let file = ControllerFile::from_json(std::str::from_utf8(&bytes).unwrap()).unwrap();
    let dir = std::env::temp_dir().join(format!("hyperlpv-bench-fmu-step-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("controller.json"), &bytes).unwrap();
    let uri = CString::new(format!("file://{}", dir.display())).unwrap();
    let guid = CString::new(guid(&closed_loop::INFO, &bytes)).unwrap();

    let results: Vec<(f64, f64, f64)> = (0..runs).map(|_| scenario(&guid, &uri)).collect();
    let _ = std::fs::remove_dir_all(&dir);
    // every run is the same computation: the same final alpha to the bit
    assert!(results
        .windows(2)
        .all(|w| w[0].2.to_bits() == w[1].2.to_bits()));
    let cold = median(results.iter().map(|r| r.0).collect());
    let warm = median(results.iter().map(|r| r.1).collect());
    println!(
        "controller: {which} (order {})",
        file.vertices[0].controller.A.len()
    );
    println!(
        "10 s scenario at 1 ms through fmi2SetReal/fmi2DoStep/fmi2GetReal, median of {runs} runs: \
         cold (first pass, tables built) {:.3} ms, warm (second pass) {:.3} ms = {:.3} us per \
         step (target <= 1 us)",
        cold * 1e3,
        warm * 1e3,
        warm / STEPS as f64 * 1e6
    );

    // The kernel against the route before it, on the FMU loop's shape.
    let (n, m) = loop_shape(&file);
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut rnd = move || rng.random_range(-0.5..0.5);
    let mats: Vec<DMatrix<f64>> = (0..4)
        .map(|_| DMatrix::from_fn(n, n + m, |_, _| rnd()))
        .collect();
    let l = [rnd(), rnd(), rnd(), rnd()];
    let v = DVector::from_fn(n + m, |_, _| rnd());
    let reps = 200_000;
    let time = |f: &mut dyn FnMut()| {
        let mut best = f64::INFINITY;
        for _ in 0..5 {
            let t0 = Instant::now();
            for _ in 0..reps {
                f();
            }
            best = best.min(t0.elapsed().as_secs_f64() / reps as f64);
        }
        best
    };
    let mut out = vec![0.0; n];
    let nodes = [&mats[0], &mats[1], &mats[2], &mats[3]];
    let t_new = time(&mut || {
        combine(nodes, &l, std::hint::black_box(v.as_slice()), &mut out);
        std::hint::black_box(&out);
    });
    let t_portable = time(&mut || {
        combine_portable(nodes, &l, std::hint::black_box(v.as_slice()), &mut out);
        std::hint::black_box(&out);
    });
    let mut y = DVector::zeros(n);
    let t_old = time(&mut || {
        y.fill(0.0);
        for (mk, lk) in mats.iter().zip(l) {
            y.gemv(lk, mk, std::hint::black_box(&v), 1.0);
        }
        std::hint::black_box(&y);
    });
    #[cfg(target_arch = "x86_64")]
    let fma =
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma");
    #[cfg(not(target_arch = "x86_64"))]
    let fma = false;
    println!(
        "kernel, {n} x {} stencil of 4: combine as dispatched ({}) {:.1} ns, portable one-pass \
         combine {:.1} ns, 4 x nalgebra gemv (the first route) {:.1} ns; ratios {:.2}x over the \
         portable one, {:.2}x over the gemvs",
        n + m,
        if fma {
            "AVX2 + FMA"
        } else {
            "portable: no AVX2/FMA on this CPU"
        },
        t_new * 1e9,
        t_portable * 1e9,
        t_old * 1e9,
        t_portable / t_new,
        t_old / t_new
    );
}

/// States and inputs of the FMU's closed loop (plant + controller, with the thrust column),
/// built as the FMU builds it (docs/simulation.md §3).
fn loop_shape(file: &ControllerFile) -> (usize, usize) {
    use hyperlpv::sim::closed_loop::{closed_loop, LoopSettings, ScheduledController};
    use hyperlpv::sim::plant::from_model_and_design;
    use hyperlpv::sim::thrust::with_thrust_input;
    let plant = from_model_and_design(&file.design).unwrap();
    let k = ScheduledController::from_file(file).unwrap();
    let sys =
        with_thrust_input(closed_loop(&plant, &k, &LoopSettings::default()).unwrap()).unwrap();
    (sys.nx(), sys.nw())
}
