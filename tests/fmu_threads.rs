//! Concurrency (issue 6, item 4): 64 instances of the FMU's shared library (dlopened as a
//! host does), each stepped in its own thread with its own inputs on a Fig. 9-style scenario,
//! give results bit for bit equal to the same 64 runs done one after the other in one thread.
//! And a C host (tests/c_host/dlopen_loop.c) dlopens, uses and dlcloses the library 100 times
//! in one process (scripts/memcheck.sh runs the same host under valgrind for leaks).

mod fmu_dl;

use std::process::Command;
use std::sync::{Arc, Barrier};

use fmu_dl::{unzipped, Instance, Lib, FMI2_OK, OUTPUTS};
use hyperlpv::fmu::models::closed_loop::variables::vr;
use hyperlpv::fmu::package::{build_library, workspace_root};

const N: usize = 64;
const H: f64 = 1e-3;
const STEPS: usize = 4000; // 4 s of the 10 s scenario per instance

/// Inputs of instance i at step k: elevon step of its own size and sign at t = 0, temperature
/// ramp with its own start and slope (inside [0, 5000] degF).
fn inputs(i: usize, k: usize) -> [f64; 2] {
    let t = k as f64 * H;
    let t0 = 37.0 * i as f64;
    let rate = 500.0 - 4.0 * i as f64; // degF/s
    let temp = (t0 + rate * t).min(5000.0);
    let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
    [temp, sign * (0.02 + 0.004 * i as f64)]
}

/// Run instance i; returns every output at every step, as bits.
fn run(inst: &mut Instance, i: usize) -> Vec<u64> {
    let mut out = Vec::with_capacity(STEPS * OUTPUTS.len());
    let mut y = [0.0; OUTPUTS.len()];
    for k in 0..STEPS {
        assert_eq!(
            inst.set_real(&[vr::TEMPERATURE, vr::ELEVON_CMD], &inputs(i, k)),
            FMI2_OK
        );
        assert_eq!(
            inst.do_step(k as f64 * H, H),
            FMI2_OK,
            "instance {i} step {k}"
        );
        assert_eq!(inst.get_real(&OUTPUTS, &mut y), FMI2_OK);
        out.extend(y.iter().map(|v| v.to_bits()));
    }
    out
}

#[test]
fn sixty_four_instances_in_parallel_threads_equal_serial_runs_bit_for_bit() {
    let fmu = Arc::new(unzipped("threads"));
    let lib = Lib::open(&fmu.so);

    // serial: one thread, one instance after the other
    let t0 = std::time::Instant::now();
    let serial: Vec<Vec<u64>> = (0..N)
        .map(|i| {
            let mut inst = Instance::new(lib, &fmu, &format!("serial{i}"), 0.0);
            run(&mut inst, i)
        })
        .collect();
    let t_serial = t0.elapsed();

    // parallel: 64 threads, instantiated and stepped concurrently (a barrier lines them up
    // after instantiation so that the steps overlap)
    let t0 = std::time::Instant::now();
    let barrier = Arc::new(Barrier::new(N));
    let handles: Vec<_> = (0..N)
        .map(|i| {
            let (fmu, barrier) = (fmu.clone(), barrier.clone());
            std::thread::spawn(move || {
                let mut inst = Instance::new(lib, &fmu, &format!("thread{i}"), 0.0);
                barrier.wait();
                run(&mut inst, i)
            })
        })
        .collect();
    let parallel: Vec<Vec<u64>> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    let t_parallel = t0.elapsed();

    for i in 0..N {
        assert_eq!(serial[i].len(), STEPS * OUTPUTS.len());
        if let Some(j) = (0..serial[i].len()).find(|&j| serial[i][j] != parallel[i][j]) {
            panic!(
                "instance {i}: step {}, output {}: serial {} != parallel {}",
                j / OUTPUTS.len(),
                j % OUTPUTS.len(),
                f64::from_bits(serial[i][j]),
                f64::from_bits(parallel[i][j])
            );
        }
        assert!(serial[i].iter().all(|b| f64::from_bits(*b).is_finite()));
    }
    // the instances really differ (different inputs reach different outputs)
    for i in 1..N {
        assert_ne!(serial[i], serial[0], "instance {i} equals instance 0");
    }
    println!(
        "{N} instances x {STEPS} steps x {} outputs: parallel == serial bit for bit \
         (serial {t_serial:?}, parallel {t_parallel:?})",
        OUTPUTS.len()
    );
}

#[test]
fn c_host_dlopen_dlclose_100_times() {
    let fmu = unzipped("dlopen");
    let root = workspace_root();
    let header = build_library(&root)
        .expect("build the FMU library")
        .header
        .expect("the cargo route finds the header");
    let exe = root.join("target/fmu-test-dl/dlopen_loop");
    let o = Command::new("cc")
        .args([
            "-std=c99",
            "-D_POSIX_C_SOURCE=200809L",
            "-O2",
            "-g",
            "-Wall",
            "-Werror",
            "-o",
        ])
        .arg(&exe)
        .arg(root.join("tests/c_host/dlopen_loop.c"))
        .arg("-I")
        .arg(header.parent().unwrap())
        .arg("-ldl")
        .output()
        .expect("run cc");
    assert!(
        o.status.success(),
        "cc failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = Command::new(&exe)
        .arg(&fmu.so)
        .arg(fmu.resource_uri.to_str().unwrap())
        .arg(fmu.guid.to_str().unwrap())
        .arg("100")
        .output()
        .expect("run dlopen_loop");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "dlopen_loop failed ({}):\n{stdout}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("cycles 100 ok"), "{stdout}");
    println!("{stdout}");
}
