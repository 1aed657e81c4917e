//! Scaling of the LPV synthesis with model size (issue 17, item 4): synthesis + certificate
//! time, gamma and peak memory against 1-8 elastic modes and 1-3 scheduling parameters
//! (2^p vertices), on generated plants built by the M, C, K(theta) route
//! (`src/lpv/second_order.rs`).
//!
//! Run (never in CI; minutes to hours): `OPENBLAS_NUM_THREADS=1 cargo bench --bench scaling
//! [-- --modes 1,2,4 --params 1,2] [--cvxpy .venv-with-cvxpy/bin/python [--cvxpy-at 2x1,4x2]]
//! [--out FILE]`. Each
//! size runs in a child process (this binary with `--one MODES PARAMS`) so its peak RSS
//! (VmHWM) is its own; a size is stopped when it passes 10 minutes or 16 GiB, and the larger
//! sizes of that parameter count are then skipped. The table and the fitted growth exponents
//! are printed and written to `target/scaling.json` (or `--out`; plot: `.venv/bin/python
//! benches/scaling_plot.py target/scaling.json`).
//!
//! With `--cvxpy PYTHON` the child also writes its plant, in the coordinates synthesis sees, as
//! a plant file (docs/plant-file.md, vertex form, the default back-off, kappa and disk;
//! `target/scaling_plant_MxP.json`), and right after the Rust size the like-for-like cvxpy +
//! Clarabel decoupled route of `benches/synth_baseline.py --plant` runs on that file under the
//! same limits: both synthesis times (Rust without the certificate, cut where the certificate
//! starts, as `synth_baseline.py` cuts `hyperlpv synth`), both gamma_opt (must agree within
//! 0.5 %) and the ratio are printed and stored in the row's `cvxpy`.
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
//!
//! With `HYPERLPV_SCALING_BALANCE=state` (or `full`) the vertex plants (in whichever of the two
//! coordinates) are balanced before synthesis by the diagonal power-of-two similarity of
//! `synthesis::rate::Scaling::balance` (Osborne's iteration on `[A B; C 0]` over all vertices;
//! `full` also scales u and y): the same w -> z problem, so the same gamma, in better-conditioned
//! coordinates (docs/scaling.md §3). Diagnosis of the 8 x 3 certificate (docs/scaling.md §3):
//! `HYPERLPV_SCALING_CERT_BALANCE=1` certifies the closed loops after a common Osborne balancing
//! (`certify_balanced`, in place of `synthesize_and_certify`), with
//! `HYPERLPV_SCALING_CERT_CHORDAL=0` (chordal decomposition off), `HYPERLPV_SCALING_CERT_VERBOSE`
//! (Clarabel's log; run the child `--one M P` directly) and `HYPERLPV_SCALING_LOOPS_OUT=FILE`
//! (the closed loops for `benches/scaling_cert_probe.py`).

use std::io::BufRead;
use std::time::{Duration, Instant};

use hyperlpv::interconnect::{FrozenPlant, GeneralizedPlant};
use hyperlpv::lpv::second_order::SecondOrderLpv;
use hyperlpv::lpv::ParameterBox;
use hyperlpv::lti::StateSpace;
use hyperlpv::plant_file::output::plant_point;
use hyperlpv::plant_file::schema::{
    ChannelSpec, Form, MethodSpec, ParameterSpec, PlantFile, PoleRegionSpec, SynthesisSpec,
    PLANT_FORMAT, PLANT_FORMAT_VERSION,
};
use hyperlpv::synthesis::max_abs;
use hyperlpv::synthesis::rate::Scaling;
use hyperlpv::synthesis::{
    certify, closed_loop, synthesize, synthesize_and_certify, Certificate, CertifyOptions,
    Synthesis, SynthesisOptions,
};
use nalgebra::DMatrix;

const BETA_L: [f64; 8] = [4.730, 7.853, 10.996, 14.137, 17.279, 20.420, 23.562, 26.704];
const W1_RAD_S: f64 = 17.6;
const ZETA: f64 = 0.02;
const TIME_LIMIT: Duration = Duration::from_secs(600);
const RSS_LIMIT_KIB: u64 = 16 * 1024 * 1024;
/// Set (to anything) to run the plants in frequency-scaled modal coordinates (module docs).
const SCALED_STATES_ENV: &str = "HYPERLPV_SCALING_SCALED_STATES";
/// Set (to anything): certify the closed loops after a common Osborne balancing of their
/// states (`certify_balanced`) instead of through `synthesize_and_certify` (docs/scaling.md §3).
const CERT_BALANCE_ENV: &str = "HYPERLPV_SCALING_CERT_BALANCE";
/// With `CERT_BALANCE_ENV`: `0` switches Clarabel's chordal decomposition off in the certificate.
const CERT_CHORDAL_ENV: &str = "HYPERLPV_SCALING_CERT_CHORDAL";
/// With `CERT_BALANCE_ENV`: print Clarabel's log of the certificate solve.
const CERT_VERBOSE_ENV: &str = "HYPERLPV_SCALING_CERT_VERBOSE";
/// With `CERT_BALANCE_ENV`: write the vertex closed loops (w -> z, before balancing) to this
/// JSON file, for a certificate outside Rust (docs/scaling.md §3).
const LOOPS_OUT_ENV: &str = "HYPERLPV_SCALING_LOOPS_OUT";
/// `state` or `full`: balance the plant's states (and with `full` its u and y) before
/// synthesis (`Balance`; issue 17, item 4).
const BALANCE_ENV: &str = "HYPERLPV_SCALING_BALANCE";

/// The generated plant of the module docs: `modes` elastic modes, `params` parameters; the box
/// and the vertex plants in the coordinates chosen by the environment (module docs).
fn plant(modes: usize, params: usize) -> (ParameterBox, Vec<FrozenPlant>) {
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
    (pbox, corners)
}

/// How the generated plant's states are balanced before synthesis (`BALANCE_ENV`).
#[derive(Clone, Copy, PartialEq, Debug)]
enum Balance {
    /// The plant as generated.
    None,
    /// `x = T x~`, T diagonal (powers of two) from Osborne's iteration on `[A B; C 0]` over all
    /// vertices (the T of `Scaling::balance`, docs/synthesis.md §13.6), u and y unscaled.
    State,
    /// T together with the u and y scalings of `Scaling::balance` (D12 columns and D21 rows
    /// normalized); w and z are untouched, so the w -> z problem and gamma are the same.
    Full,
}

fn balance_mode() -> Balance {
    match std::env::var(BALANCE_ENV).as_deref() {
        Err(_) | Ok("") | Ok("none") => Balance::None,
        Ok("state") => Balance::State,
        Ok("full") => Balance::Full,
        Ok(v) => panic!("{BALANCE_ENV} must be none, state or full, got {v:?}"),
    }
}

/// The vertex plants balanced as `mode` says, and log2 of the smallest and largest entry of T.
fn balanced(corners: Vec<FrozenPlant>, mode: Balance) -> (Vec<FrozenPlant>, [f64; 2]) {
    if mode == Balance::None {
        return (corners, [0.0, 0.0]);
    }
    let (s, range) = osborne(&corners, mode == Balance::State);
    (corners.iter().map(|p| s.plant(p)).collect(), range)
}

/// `Scaling::balance` of `plants` (with the u and y scalings reset to 1 when `state_only`) and
/// log2 of the smallest and largest entry of its state scaling T.
fn osborne(plants: &[FrozenPlant], state_only: bool) -> (Scaling, [f64; 2]) {
    let mut s = Scaling::balance(plants);
    if state_only {
        s.input
            .iter_mut()
            .chain(s.output.iter_mut())
            .for_each(|v| *v = 1.0);
    }
    let lg: Vec<f64> = s.state.iter().map(|t| t.log2()).collect();
    let range = [
        lg.iter().copied().fold(f64::INFINITY, f64::min),
        lg.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    ];
    (s, range)
}

/// The vertex plants as a plant file (docs/plant-file.md, vertex form, quadratic method) with
/// the back-off, kappa and disk of `opts`: the input of the cvxpy route
/// (`benches/synth_baseline.py --plant`), and of `hyperlpv synth --plant`.
fn plant_file(pbox: &ParameterBox, corners: &[FrozenPlant], opts: &SynthesisOptions) -> PlantFile {
    let p0 = &corners[0];
    PlantFile {
        format: PLANT_FORMAT.to_string(),
        format_version: PLANT_FORMAT_VERSION,
        description: Some("benches/scaling.rs generated free-free beam plant".into()),
        parameters: pbox
            .names()
            .iter()
            .map(|name| ParameterSpec {
                name: name.clone(),
                bounds: [0.0, 1.0],
                rate_bounds: None,
                grid: None,
            })
            .collect(),
        channels: ChannelSpec {
            nw: p0.b1.ncols(),
            nu: p0.b2.ncols(),
            nz: p0.c1.nrows(),
            ny: p0.c2.nrows(),
            w_names: None,
            u_names: None,
            z_names: None,
            y_names: None,
        },
        form: Form::Vertex,
        points: corners
            .iter()
            .enumerate()
            .map(|(j, p)| plant_point(pbox.vertex(j), p))
            .collect(),
        synthesis: Some(SynthesisSpec {
            method: MethodSpec::Quadratic,
            variant: None,
            basis: None,
            backoff_factor: Some(1.0 + opts.backoff),
            kappa: Some(opts.kappa),
            pole_region: opts.disk_radius.map(|r| PoleRegionSpec {
                disk_radius_rad_s: r,
            }),
        }),
    }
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

/// The vertex closed loops (w -> z) balanced by one diagonal power-of-two similarity common to
/// all of them (Osborne's iteration of `Scaling::balance` on `[A B; C 0]` over the vertices), so
/// that one P still certifies them all: `P = T^-T P~ T^-1` holds exactly in f64, and so do the
/// vertex matrices of the check (every product scales by powers of two). Returns log2 of the
/// smallest and largest entry of T too.
fn balanced_loops(cls: &[StateSpace]) -> (Vec<StateSpace>, [f64; 2]) {
    let as_plant = |c: &StateSpace| FrozenPlant {
        a: c.a.clone(),
        b1: c.b.clone(),
        b2: DMatrix::zeros(c.nx(), 1),
        c1: c.c.clone(),
        c2: DMatrix::zeros(1, c.nx()),
        d11: c.d.clone(),
        d12: DMatrix::zeros(c.ny(), 1),
        d21: DMatrix::zeros(1, c.nu()),
        d22: DMatrix::zeros(1, 1),
    };
    let plants: Vec<FrozenPlant> = cls.iter().map(as_plant).collect();
    let (s, range) = osborne(&plants, true);
    let out = plants
        .iter()
        .map(|p| {
            let q = s.plant(p);
            StateSpace::new(q.a, q.b1, q.c1, q.d11).expect("balanced closed loop")
        })
        .collect();
    (out, range)
}

/// `synthesize`, then the certificate of `certify` on the balanced vertex closed loops
/// (`balanced_loops`); the bench's stand-in for `synthesize_and_certify` under
/// `CERT_BALANCE_ENV` (the product route is not changed here, docs/scaling.md §5).
fn certify_balanced(
    p: &GeneralizedPlant,
    opts: &SynthesisOptions,
    log: &mut dyn FnMut(&str),
) -> hyperlpv::Result<(Synthesis, Certificate, [f64; 2])> {
    let syn = synthesize(p, opts, log)?;
    let cls = (0..p.vertices.len())
        .map(|i| closed_loop(&p.vertex_matrices(i), &syn.controller.vertices[i]))
        .collect::<hyperlpv::Result<Vec<_>>>()?;
    if let Some(i) = cls.iter().position(|c| !c.is_stable(0.0)) {
        return Err(hyperlpv::Error::numerical(
            "scaling bench",
            format!("reconstructed closed loop at vertex {i} is not stable"),
        ));
    }
    log("certificate: solving (balanced closed loops)");
    let (bal, range) = balanced_loops(&cls);
    if let Some(path) = std::env::var_os(LOOPS_OUT_ENV) {
        let rows = |m: &DMatrix<f64>| {
            (0..m.nrows())
                .map(|i| m.row(i).iter().copied().collect::<Vec<f64>>())
                .collect::<Vec<_>>()
        };
        let loops: Vec<_> = cls
            .iter()
            .map(|c| serde_json::json!({"A": rows(&c.a), "B": rows(&c.b), "C": rows(&c.c), "D": rows(&c.d)}))
            .collect();
        std::fs::write(path, serde_json::json!({ "loops": loops }).to_string())
            .expect("write the closed loops");
    }
    let big = |l: &[StateSpace]| l.iter().map(|c| max_abs(&c.a)).fold(0.0, f64::max);
    eprintln!(
        "  closed loops: max |A_cl| {:.3e} (balanced: {:.3e}, log2 T in {range:?}), cond(M) {:.3e}",
        big(&cls),
        big(&bal),
        syn.cond_m
    );
    let mut sdp = opts.sdp;
    // Diagnosis of the 8 x 3 certificate (docs/scaling.md §3): chordal decomposition off, and
    // Clarabel's log on (run the child `--one M P` directly to see it).
    sdp.chordal = std::env::var(CERT_CHORDAL_ENV).as_deref() != Ok("0");
    sdp.verbose = std::env::var_os(CERT_VERBOSE_ENV).is_some();
    let cert = certify(
        &bal,
        &CertifyOptions {
            sdp,
            ..CertifyOptions::default()
        },
    )?;
    Ok((syn, cert, range))
}

/// The coordinates the plants run in, for the table (module docs).
fn coordinates() -> String {
    let base = if std::env::var_os(SCALED_STATES_ENV).is_some() {
        "[w q; q']"
    } else {
        "[q; q']"
    };
    let base = match balance_mode() {
        Balance::None => base.to_string(),
        Balance::State => format!("{base}, Osborne state balancing"),
        Balance::Full => format!("{base}, Osborne state + u/y balancing"),
    };
    if std::env::var_os(CERT_BALANCE_ENV).is_some() {
        let chordal = if std::env::var(CERT_CHORDAL_ENV).as_deref() == Ok("0") {
            ", chordal decomposition off"
        } else {
            ""
        };
        format!("{base}, certificate on balanced closed loops{chordal}")
    } else {
        base
    }
}

/// Child: one size; prints one JSON line. With `plant_out`, first writes the plant (in the
/// coordinates synthesis sees) there as a plant file, checked by the plant file's own checks.
fn one(modes: usize, params: usize, plant_out: Option<&str>) {
    let opts = SynthesisOptions::default();
    let (pbox, corners) = plant(modes, params);
    let (corners, t_log2) = balanced(corners, balance_mode());
    if let Some(path) = plant_out {
        let f = plant_file(&pbox, &corners, &opts);
        f.check()
            .expect("the generated plant file passes the plant file checks");
        std::fs::write(path, f.to_json()).expect("write the plant file");
    }
    let p = GeneralizedPlant::new(pbox, corners).expect("generated plant");
    let t0 = Instant::now();
    // The synthesis time, without the certificate: the time of the log line that starts it
    // (the same cut as benches/synth_baseline.py makes for `hyperlpv synth`).
    let mut synthesis_s = None;
    let mut log = |l: &str| {
        if l.starts_with("certificate: solving") {
            synthesis_s = Some(t0.elapsed().as_secs_f64());
        }
    };
    let cert_balance = std::env::var_os(CERT_BALANCE_ENV).is_some();
    let r = if cert_balance {
        certify_balanced(&p, &opts, &mut log).map(|(s, c, t)| (s, c, Some(t)))
    } else {
        synthesize_and_certify(&p, &opts, &mut log).map(|d| (d.synthesis, d.certificate, None))
    };
    let total = t0.elapsed().as_secs_f64();
    let hwm = vm_kib("self", "VmHWM:").unwrap_or(0);
    let head = serde_json::json!({
        "modes": modes, "params": params, "states": 2 * modes,
        "vertices": 1usize << params, "seconds": total, "synthesis_s": synthesis_s,
        "coordinates": coordinates(), "balance_t_log2": t_log2, "peak_rss_kib": hwm,
        "certificate_on_balanced_loops": cert_balance,
    });
    let mut out = head.as_object().expect("object").clone();
    match r {
        Ok((syn, cert, loop_t_log2)) => {
            let solves: Vec<_> = syn
                .solves
                .iter()
                .chain(cert.solve.as_ref())
                .map(|s| {
                    serde_json::json!({
                        "problem": s.problem, "status": s.status.to_string(),
                        "iterations": s.iterations, "solve_s": s.solve_time_s,
                        "setup_s": s.setup_time_s, "vars": s.n_vars, "rows": s.n_rows,
                        "first_attempt": s.first_attempt.map(|(st, it)| format!("{st} after {it}")),
                    })
                })
                .collect();
            out.insert("ok".into(), true.into());
            out.insert("gamma_opt".into(), syn.gamma_opt.into());
            out.insert("gamma_certified".into(), cert.gamma.into());
            out.insert("cond_m".into(), syn.cond_m.into());
            out.insert("certificate_min_slack".into(), cert.min_slack().into());
            out.insert("certificate_strict_slack".into(), cert.strict_slack.into());
            out.insert("closed_loop_t_log2".into(), loop_t_log2.into());
            out.insert("solves".into(), solves.into());
        }
        Err(e) => {
            out.insert("ok".into(), false.into());
            out.insert("error".into(), e.to_string().into());
        }
    }
    println!("{}", serde_json::Value::Object(out));
}

/// The time of one route in a bench row (None where it did not finish).
type RowTime = fn(&serde_json::Value) -> Option<f64>;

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

/// Run `cmd` with its stdout piped, stopping it past the time or memory limit. Returns why it
/// was stopped (if it was), its first stdout line that starts with `{`, the wall time and the
/// peak RSS seen (KiB).
fn run_limited(mut cmd: std::process::Command) -> (Option<&'static str>, Option<String>, f64, u64) {
    let mut child = cmd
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
    let secs = t0.elapsed().as_secs_f64();
    if stopped.is_some() {
        child.kill().ok();
        child.wait().ok();
        return (stopped, None, secs, peak);
    }
    let out = child.stdout.take().expect("stdout");
    let line = std::io::BufReader::new(out)
        .lines()
        .map_while(|l| l.ok())
        .find(|l| l.starts_with('{'));
    (None, line, secs, peak)
}

fn arg<'a>(args: &'a [String], flag: &str) -> Option<&'a str> {
    args.iter()
        .position(|a| a == flag)
        .and_then(|i| args.get(i + 1))
        .map(String::as_str)
}

/// The cvxpy route (`benches/synth_baseline.py --plant`) on the plant file the Rust child
/// wrote, right after it; its row beside the Rust row, with both gammas and the time ratio.
fn cvxpy_row(python: &str, plant: &std::path::Path, rust: &serde_json::Value) -> serde_json::Value {
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/synth_baseline.py");
    let mut cmd = std::process::Command::new(python);
    cmd.arg(&script)
        .arg("--plant")
        .arg(plant)
        .env("OPENBLAS_NUM_THREADS", "1");
    let (stopped, line, secs, peak) = run_limited(cmd);
    let mut row: serde_json::Value = match (stopped, line) {
        (Some(why), _) => serde_json::json!({"ok": false, "stopped": why}),
        (None, Some(l)) => serde_json::from_str(&l).expect("cvxpy JSON line"),
        (None, None) => {
            serde_json::json!({"ok": false, "error": "no JSON line from the cvxpy route"})
        }
    };
    row["wall_s"] = secs.into();
    row["peak_rss_kib"] = peak.into();
    if let (Some(g_py), Some(g_rs)) = (row["gamma_opt"].as_f64(), rust["gamma_opt"].as_f64()) {
        let rel = (g_py - g_rs).abs() / g_rs;
        row["gamma_rel_diff"] = rel.into();
        row["gammas_agree"] = (rel <= 5e-3).into();
    }
    if let (Some(t_py), Some(t_rs)) = (row["seconds"].as_f64(), rust["synthesis_s"].as_f64()) {
        row["ratio_python_over_rust"] = (t_py / t_rs).into();
    }
    row
}

fn main() {
    // SAFETY: set before the first BLAS call.
    unsafe { std::env::set_var("OPENBLAS_NUM_THREADS", "1") };
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--one") {
        one(
            args[i + 1].parse().unwrap(),
            args[i + 2].parse().unwrap(),
            arg(&args, "--plant-out"),
        );
        return;
    }
    let modes = list(&args, "--modes", &[1, 2, 3, 4, 5, 6, 7, 8]);
    let params = list(&args, "--params", &[1, 2, 3]);
    let python = arg(&args, "--cvxpy");
    // `--cvxpy-at 2x1,4x2,6x2`: the sizes (MODESxPARAMS) the cvxpy route runs at (default all).
    let cvxpy_at: Option<Vec<(usize, usize)>> = arg(&args, "--cvxpy-at").map(|v| {
        v.split(',')
            .map(|s| {
                let (m, p) = s
                    .split_once('x')
                    .expect("--cvxpy-at takes MODESxPARAMS,...");
                (m.parse().expect("modes"), p.parse().expect("params"))
            })
            .collect()
    });
    let target = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target");
    std::fs::create_dir_all(&target).expect("target dir");
    let path = arg(&args, "--out").map_or_else(|| target.join("scaling.json"), Into::into);
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("load average before the run: {}", load.trim());
    println!("coordinates: {}", coordinates());
    let exe = std::env::current_exe().expect("own path");
    let mut rows: Vec<serde_json::Value> = Vec::new();
    for &p in &params {
        for &m in &modes {
            assert!(
                (1..=8).contains(&m) && (1..=3).contains(&p),
                "1-8 modes, 1-3 params"
            );
            let plant_path = target.join(format!("scaling_plant_{m}x{p}.json"));
            let mut cmd = std::process::Command::new(&exe);
            cmd.args(["--one", &m.to_string(), &p.to_string()]);
            let python = python.filter(|_| cvxpy_at.as_ref().is_none_or(|v| v.contains(&(m, p))));
            if python.is_some() {
                cmd.arg("--plant-out").arg(&plant_path);
            }
            let (stopped, line, secs, peak) = run_limited(cmd);
            let mut row = if let Some(why) = stopped {
                serde_json::json!({
                    "modes": m, "params": p, "states": 2 * m, "vertices": 1usize << p,
                    "ok": false, "stopped": why, "seconds": secs, "peak_rss_kib": peak,
                })
            } else {
                serde_json::from_str(&line.unwrap_or_else(|| "{}".into())).expect("child JSON")
            };
            println!(
                "modes {m} params {p} (states {}, vertices {}): {}",
                2 * m,
                1 << p,
                if row["ok"].as_bool() == Some(true) {
                    format!(
                        "{:.2} s ({:.2} s synthesis), gamma_opt {:.6}, gamma_certified {:.6}, \
                         peak RSS {:.0} MiB",
                        row["seconds"].as_f64().unwrap_or(f64::NAN),
                        row["synthesis_s"].as_f64().unwrap_or(f64::NAN),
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
            if let (Some(py), true) = (python, plant_path.exists() && stopped.is_none()) {
                let c = cvxpy_row(py, &plant_path, &row);
                println!(
                    "  cvxpy route (same plant file, right after): {}",
                    if c["ok"].as_bool() == Some(true) {
                        format!(
                            "{:.2} s (Clarabel {:.2} s), gamma_opt {:.6}, peak RSS {:.0} MiB; \
                             gamma relative difference {:.2e} ({}); ratio python/rust \
                             (synthesis) {:.2}",
                            c["seconds"].as_f64().unwrap_or(f64::NAN),
                            c["clarabel_s"].as_f64().unwrap_or(f64::NAN),
                            c["gamma_opt"].as_f64().unwrap_or(f64::NAN),
                            c["peak_rss_kib"].as_f64().unwrap_or(0.0) / 1024.0,
                            c["gamma_rel_diff"].as_f64().unwrap_or(f64::NAN),
                            match c["gammas_agree"].as_bool() {
                                Some(true) => "within 0.5 %",
                                Some(false) => "DISAGREE by more than 0.5 %",
                                None => "no Rust gamma",
                            },
                            c["ratio_python_over_rust"].as_f64().unwrap_or(f64::NAN)
                        )
                    } else {
                        format!(
                            "FAILED/STOPPED after {:.1} s: {} {}",
                            c["wall_s"].as_f64().unwrap_or(f64::NAN),
                            c["stopped"].as_str().unwrap_or(""),
                            c["error"].as_str().unwrap_or("")
                        )
                    }
                );
                row["cvxpy"] = c;
            }
            let failed = row["ok"].as_bool() != Some(true);
            rows.push(row);
            if failed && stopped.is_some() {
                println!("  larger sizes with {p} parameters skipped");
                break;
            }
        }
    }
    // Growth exponents: time ~ states^a at fixed vertices, time ~ vertices^b at fixed modes;
    // for the cvxpy route too where it ran at two or more sizes.
    let mut fits = Vec::new();
    let routes: [(&str, RowTime); 2] = [
        ("rust", |r| {
            (r["ok"] == true).then(|| r["seconds"].as_f64()).flatten()
        }),
        ("cvxpy", |r| {
            (r["cvxpy"]["ok"] == true)
                .then(|| r["cvxpy"]["seconds"].as_f64())
                .flatten()
        }),
    ];
    for (route, time) in routes {
        for &p in &params {
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r["params"] == p)
                .filter_map(|r| Some((r["states"].as_f64()?, time(r)?)))
                .collect();
            if let Some(a) = slope(&pts) {
                println!(
                    "{route}, {} vertices: time ~ states^{a:.2} ({} sizes)",
                    1 << p,
                    pts.len()
                );
                fits.push(serde_json::json!({
                    "route": route, "vertices": 1usize << p, "exponent_states": a,
                }));
            }
        }
        for &m in &modes {
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r["modes"] == m)
                .filter_map(|r| Some((r["vertices"].as_f64()?, time(r)?)))
                .collect();
            if let Some(b) = slope(&pts) {
                println!(
                    "{route}, {m} modes: time ~ vertices^{b:.2} ({} sizes)",
                    pts.len()
                );
                fits.push(serde_json::json!({
                    "route": route, "modes": m, "exponent_vertices": b,
                }));
            }
        }
    }
    let load_after = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("load average after the run: {}", load_after.trim());
    let out = serde_json::json!({
        "rows": rows, "fits": fits, "coordinates": coordinates(),
        "load_before": load.trim(), "load_after": load_after.trim(),
    });
    std::fs::write(&path, serde_json::to_string_pretty(&out).expect("json")).expect("write");
    println!("wrote {}", path.display());
    // Both routes solve the same problem: a gamma_opt disagreement fails the run.
    let disagree: Vec<String> = rows
        .iter()
        .filter(|r| r["cvxpy"]["gammas_agree"] == false)
        .map(|r| format!("{} x {}", r["modes"], r["params"]))
        .collect();
    if !disagree.is_empty() {
        eprintln!(
            "FAIL: Rust and cvxpy gamma_opt differ by more than 0.5 % at {}",
            disagree.join(", ")
        );
        std::process::exit(1);
    }
}
