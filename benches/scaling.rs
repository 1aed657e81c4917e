//! Scaling of the LPV synthesis with model size (issue 17, item 4): synthesis + certificate
//! time, gamma and peak memory against 1-8 elastic modes and 1-3 scheduling parameters
//! (2^p vertices), on generated plants built by the M, C, K(theta) route
//! (`src/lpv/second_order.rs`).
//!
//! Run (never in CI; minutes to hours): `OPENBLAS_NUM_THREADS=1 cargo bench --bench scaling
//! [-- --modes 1,2,4 --params 1,2]`. Each size runs in a child process (this binary with
//! `--one MODES PARAMS`) so its peak RSS (VmHWM) is its own; a size is stopped when it passes
//! 10 minutes or 16 GiB, and the larger sizes of that parameter count are then skipped. The
//! table and the fitted growth exponents are printed and written to `target/scaling.json`
//! (plot: `.venv/bin/python benches/scaling_plot.py target/scaling.json`).
//!
//! The generated plant (`plant`): n_m elastic modes of a free-free Euler-Bernoulli beam, unit
//! modal masses (M = I), modal damping 2 zeta w_i with zeta = 0.02, stiffness
//! K(theta) = K_0 + sum_k theta_k K_k with K_0 = diag(w_i^2), w_i = w_1 (beta_i / beta_1)^2, the
//! free-free beam roots beta_i L = 4.730, 7.853, 10.996, 14.137, 17.279, 20.420, 23.562, 26.704
//! (Blevins, "Formulas for natural frequency and mode shape", 1979, Table 8-1), w_1 = 17.6
//! rad/s (the project's elastic mode at 0 degF, docs/model.md), and K_k = -0.3 diag(s_ik w_i^2)
//! with s_ik = ((i + k) mod p + 1) / (p (p + 1) / 2) (each theta_k in [0, 1] lowers a
//! different mix of the modes' stiffness; sum_k s_ik = 1, so K stays >= 0.7 K_0: a
//! temperature-like softening, an assumption of this benchmark, not published data). One force
//! actuator and one displacement sensor at the beam tip: the free-free mode shapes at the tip
//! are +-2 (the sign alternates with the mode number), taken as F = S' = 2 (-1)^i. The
//! generalized plant: w = [d, n] (force disturbance at the actuator, sensor noise), u the
//! force, z = [S q, 0.1 u], y = S q + 0.01 n (D12, D21 of full rank). States: 2 n_m.
//!
//! The states are [q; q'] by default. With `HYPERLPV_SCALING_SCALED_STATES=1` the same plant
//! runs in the coordinates [w_i q_i; q'] (a diagonal similarity, the same input-output map):
//! in [q; q'] the synthesis's first SDP ends NumericalError from 6 modes on (stiffness up to
//! w_6^2 = 1.1e5; the synthesis does not balance the plant's states itself yet), in the
//! scaled coordinates it runs (issue 17, item 4; README, Benchmarks).

use std::io::BufRead;
use std::time::{Duration, Instant};

use hyperlpv::interconnect::{FrozenPlant, GeneralizedPlant};
use hyperlpv::lpv::second_order::SecondOrderLpv;
use hyperlpv::lpv::ParameterBox;
use hyperlpv::synthesis::{synthesize_and_certify, SynthesisOptions};
use nalgebra::DMatrix;

const BETA_L: [f64; 8] = [4.730, 7.853, 10.996, 14.137, 17.279, 20.420, 23.562, 26.704];
const W1_RAD_S: f64 = 17.6;
const ZETA: f64 = 0.02;
const TIME_LIMIT: Duration = Duration::from_secs(600);
const RSS_LIMIT_KIB: u64 = 16 * 1024 * 1024;
/// Set (to anything) to run the plants in frequency-scaled modal coordinates (module docs).
const SCALED_STATES_ENV: &str = "HYPERLPV_SCALING_SCALED_STATES";

/// The generated plant of the module docs: `modes` elastic modes, `params` parameters.
fn plant(modes: usize, params: usize) -> GeneralizedPlant {
    let w: Vec<f64> = (0..modes)
        .map(|i| W1_RAD_S * (BETA_L[i] / BETA_L[0]).powi(2))
        .collect();
    let tri = (params * (params + 1) / 2) as f64;
    let s = |i: usize, k: usize| ((i + k) % params + 1) as f64 / tri;
    let names = (0..params).map(|k| format!("theta{k}")).collect();
    let pbox = ParameterBox::new(names, vec![0.0; params], vec![1.0; params]).expect("box");
    let shape = DMatrix::from_fn(modes, 1, |i, _| if i % 2 == 0 { 2.0 } else { -2.0 });
    let corners = (0..1usize << params)
        .map(|j| {
            let th = pbox.vertex(j);
            let k_diag = DMatrix::from_fn(modes, modes, |i, l| {
                if i != l {
                    return 0.0;
                }
                let soft: f64 = (0..params).map(|k| th[k] * s(i, k)).sum();
                w[i] * w[i] * (1.0 - 0.3 * soft)
            });
            let so = SecondOrderLpv {
                mass: DMatrix::identity(modes, modes),
                damping: DMatrix::from_fn(modes, modes, |i, l| {
                    if i == l {
                        2.0 * ZETA * w[i]
                    } else {
                        0.0
                    }
                }),
                stiffness_0: k_diag,
                stiffness_theta: DMatrix::zeros(modes, modes),
                aero: None,
                qbar: 0.0,
            };
            let (a, _) = so.state_matrices().expect("valid second-order model");
            let n = 2 * modes;
            // B = [0; M^-1 F] with M = I; C = [S 0].
            let mut bu = DMatrix::zeros(n, 1);
            bu.view_mut((modes, 0), (modes, 1)).copy_from(&shape);
            let mut cy = DMatrix::zeros(1, n);
            cy.view_mut((0, 0), (1, modes))
                .copy_from(&shape.transpose());
            let mut b1 = DMatrix::zeros(n, 2);
            b1.view_mut((0, 0), (n, 1)).copy_from(&bu);
            let mut c1 = DMatrix::zeros(2, n);
            c1.view_mut((0, 0), (1, n)).copy_from(&cy);
            // With SCALED_STATES_ENV set: the same plant in the coordinates x~ = [w q; q']
            // (x = T x~, T = diag(1/w_i, 1)), so displacement and velocity states have the same
            // size (module docs).
            let (a, b1, bu, c1, cy) = if std::env::var_os(SCALED_STATES_ENV).is_some() {
                let t: Vec<f64> = (0..n)
                    .map(|i| if i < modes { 1.0 / w[i] } else { 1.0 })
                    .collect();
                let rows =
                    |m: &DMatrix<f64>| DMatrix::from_fn(n, m.ncols(), |i, j| m[(i, j)] / t[i]);
                let cols =
                    |m: &DMatrix<f64>| DMatrix::from_fn(m.nrows(), n, |i, j| m[(i, j)] * t[j]);
                let a = DMatrix::from_fn(n, n, |i, j| a[(i, j)] * t[j] / t[i]);
                (a, rows(&b1), rows(&bu), cols(&c1), cols(&cy))
            } else {
                (a, b1, bu, c1, cy)
            };
            FrozenPlant {
                a,
                b1,
                b2: bu,
                c1,
                c2: cy,
                d11: DMatrix::zeros(2, 2),
                d12: DMatrix::from_row_slice(2, 1, &[0.0, 0.1]),
                d21: DMatrix::from_row_slice(1, 2, &[0.0, 0.01]),
                d22: DMatrix::zeros(1, 1),
            }
        })
        .collect();
    GeneralizedPlant::new(pbox, corners).expect("generated plant")
}

fn vm_kib(pid: &str, key: &str) -> Option<u64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    s.lines()
        .find(|l| l.starts_with(key))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

/// Child: one size; prints one JSON line.
fn one(modes: usize, params: usize) {
    let p = plant(modes, params);
    let t0 = Instant::now();
    let r = synthesize_and_certify(&p, &SynthesisOptions::default(), &mut |_| {});
    let total = t0.elapsed().as_secs_f64();
    let hwm = vm_kib("self", "VmHWM:").unwrap_or(0);
    let out = match r {
        Ok(d) => {
            let solves: Vec<_> = d
                .synthesis
                .solves
                .iter()
                .chain(d.certificate.solve.as_ref())
                .map(|s| {
                    serde_json::json!({
                        "problem": s.problem, "solve_s": s.solve_time_s,
                        "setup_s": s.setup_time_s, "vars": s.n_vars, "rows": s.n_rows,
                    })
                })
                .collect();
            serde_json::json!({
                "modes": modes, "params": params, "states": 2 * modes,
                "vertices": 1usize << params, "ok": true, "seconds": total,
                "gamma_opt": d.synthesis.gamma_opt, "gamma_certified": d.certificate.gamma,
                "peak_rss_kib": hwm, "solves": solves,
            })
        }
        Err(e) => serde_json::json!({
            "modes": modes, "params": params, "states": 2 * modes,
            "vertices": 1usize << params, "ok": false, "seconds": total,
            "error": e.to_string(), "peak_rss_kib": hwm,
        }),
    };
    println!("{out}");
}

/// Least-squares slope of log y against log x.
fn slope(pts: &[(f64, f64)]) -> Option<f64> {
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = pts.iter().map(|&(x, y)| (x.ln(), y.ln())).unzip();
    let mx = lx.iter().sum::<f64>() / n;
    let my = ly.iter().sum::<f64>() / n;
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx).powi(2)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

fn list(args: &[String], flag: &str, default: &[usize]) -> Vec<usize> {
    args.iter()
        .position(|a| a == flag)
        .and_then(|i| args.get(i + 1))
        .map(|v| {
            v.split(',')
                .map(|x| x.parse().expect("integer list"))
                .collect()
        })
        .unwrap_or_else(|| default.to_vec())
}

fn main() {
    // SAFETY: set before the first BLAS call.
    unsafe { std::env::set_var("OPENBLAS_NUM_THREADS", "1") };
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--one") {
        one(args[i + 1].parse().unwrap(), args[i + 2].parse().unwrap());
        return;
    }
    let modes = list(&args, "--modes", &[1, 2, 3, 4, 5, 6, 7, 8]);
    let params = list(&args, "--params", &[1, 2, 3]);
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("load average before the run: {}", load.trim());
    let exe = std::env::current_exe().expect("own path");
    let mut rows: Vec<serde_json::Value> = Vec::new();
    for &p in &params {
        for &m in &modes {
            assert!(
                (1..=8).contains(&m) && (1..=3).contains(&p),
                "1-8 modes, 1-3 params"
            );
            let mut child = std::process::Command::new(&exe)
                .args(["--one", &m.to_string(), &p.to_string()])
                .stdout(std::process::Stdio::piped())
                .spawn()
                .expect("child");
            let pid = child.id().to_string();
            let t0 = Instant::now();
            let mut peak = 0u64;
            let stopped = loop {
                if child.try_wait().expect("wait").is_some() {
                    break None;
                }
                peak = peak.max(vm_kib(&pid, "VmRSS:").unwrap_or(0));
                if t0.elapsed() > TIME_LIMIT {
                    break Some("time limit (10 min)");
                }
                if peak > RSS_LIMIT_KIB {
                    break Some("memory limit (16 GiB)");
                }
                std::thread::sleep(Duration::from_millis(200));
            };
            let row = if let Some(why) = stopped {
                child.kill().ok();
                child.wait().ok();
                serde_json::json!({
                    "modes": m, "params": p, "states": 2 * m, "vertices": 1usize << p,
                    "ok": false, "stopped": why, "seconds": t0.elapsed().as_secs_f64(),
                    "peak_rss_kib": peak,
                })
            } else {
                let out = child.stdout.take().expect("stdout");
                let line = std::io::BufReader::new(out)
                    .lines()
                    .map_while(|l| l.ok())
                    .find(|l| l.starts_with('{'))
                    .unwrap_or_else(|| "{}".into());
                serde_json::from_str(&line).expect("child JSON")
            };
            println!(
                "modes {m} params {p} (states {}, vertices {}): {}",
                2 * m,
                1 << p,
                if row["ok"].as_bool() == Some(true) {
                    format!(
                        "{:.2} s, gamma_opt {:.6}, gamma_certified {:.6}, peak RSS {:.0} MiB",
                        row["seconds"].as_f64().unwrap_or(f64::NAN),
                        row["gamma_opt"].as_f64().unwrap_or(f64::NAN),
                        row["gamma_certified"].as_f64().unwrap_or(f64::NAN),
                        row["peak_rss_kib"].as_f64().unwrap_or(0.0) / 1024.0
                    )
                } else {
                    format!(
                        "FAILED/STOPPED after {:.1} s: {} {}",
                        row["seconds"].as_f64().unwrap_or(f64::NAN),
                        row["stopped"].as_str().unwrap_or(""),
                        row["error"].as_str().unwrap_or("")
                    )
                }
            );
            let failed = row["ok"].as_bool() != Some(true);
            rows.push(row);
            if failed && stopped.is_some() {
                println!("  larger sizes with {p} parameters skipped");
                break;
            }
        }
    }
    // Growth exponents: time ~ states^a at fixed vertices, time ~ vertices^b at fixed modes.
    let ok: Vec<&serde_json::Value> = rows.iter().filter(|r| r["ok"] == true).collect();
    let mut fits = Vec::new();
    for &p in &params {
        let pts: Vec<(f64, f64)> = ok
            .iter()
            .filter(|r| r["params"] == p)
            .map(|r| {
                (
                    r["states"].as_f64().unwrap(),
                    r["seconds"].as_f64().unwrap(),
                )
            })
            .collect();
        if let Some(a) = slope(&pts) {
            println!(
                "{} vertices: time ~ states^{a:.2} ({} sizes)",
                1 << p,
                pts.len()
            );
            fits.push(serde_json::json!({"vertices": 1usize << p, "exponent_states": a}));
        }
    }
    for &m in &modes {
        let pts: Vec<(f64, f64)> = ok
            .iter()
            .filter(|r| r["modes"] == m)
            .map(|r| {
                (
                    r["vertices"].as_f64().unwrap(),
                    r["seconds"].as_f64().unwrap(),
                )
            })
            .collect();
        if let Some(b) = slope(&pts) {
            println!("{m} modes: time ~ vertices^{b:.2} ({} sizes)", pts.len());
            fits.push(serde_json::json!({"modes": m, "exponent_vertices": b}));
        }
    }
    let load_after = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("load average after the run: {}", load_after.trim());
    let out = serde_json::json!({
        "rows": rows, "fits": fits,
        "load_before": load.trim(), "load_after": load_after.trim(),
    });
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target");
    std::fs::create_dir_all(&dir).expect("target dir");
    let path = dir.join("scaling.json");
    std::fs::write(&path, serde_json::to_string_pretty(&out).expect("json")).expect("write");
    println!("wrote {}", path.display());
}
