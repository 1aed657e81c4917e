//! The default design end to end: synthesis, certificate, verification, controller file,
//! reproducibility and the atomic write.
#![cfg(feature = "cli")]

use std::path::PathBuf;
use std::process::Command;

use hyperlpv::controller::ControllerFile;
use hyperlpv::design::{load_setup, run_design};

fn single_thread() {
    // SAFETY: every test sets the same value before the first BLAS call.
    unsafe { std::env::set_var("OPENBLAS_NUM_THREADS", "1") };
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hyperlpv-synth-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Minutes in a debug build (Clarabel's generic f64 code is monomorphized into this crate
/// without optimization); run it in release:
/// `cargo test --release --test synthesis_default -- --include-ignored`.
#[test]
#[cfg_attr(debug_assertions, ignore = "slow in debug builds; run with --release")]
fn default_design_meets_the_acceptance_criteria_and_runs_are_byte_identical() {
    single_thread();
    let setup = load_setup(None).unwrap();
    let o = run_design(&setup, &mut |s| eprintln!("{s}")).unwrap();
    let s = &o.design.synthesis;
    let gc = o.design.certificate.gamma;
    let eps = setup.options.backoff;
    eprintln!("{}", hyperlpv::design::summary(&o));
    assert!(s.gamma_opt <= gc * (1.0 + 1e-9), "{} > {gc}", s.gamma_opt);
    assert!(
        gc <= (1.0 + eps) * s.gamma_opt * (1.0 + 1e-3),
        "{gc} vs {}",
        s.gamma_opt
    );
    assert!(o.verification.grid.len() >= 51);
    for g in &o.verification.grid {
        assert!(g.hinf <= gc, "T = {}: {} > {gc}", g.theta[0], g.hinf);
        assert!(g.spectral_abscissa < 0.0);
    }
    assert!(o.verification.max_real_four_state < 0.0);
    assert!(o.verification.fastest_controller_pole <= 1e4);
    // The file round-trips through the validating reader.
    let back = ControllerFile::from_json(&o.file.to_json()).unwrap();
    assert_eq!(back, o.file);
    assert_eq!(back.vertices.len(), 2);
    assert_eq!(back.vertices[1].parameters, vec![5000.0]);
    // A second run, through the CLI, writes the same bytes.
    let dir = tmpdir("repro");
    let out = dir.join("controller.json");
    let st = Command::new(env!("CARGO_BIN_EXE_hyperlpv"))
        .args(["synth", "--quiet", "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    let mut text = o.file.to_json();
    text.push('\n');
    assert!(
        std::fs::read(&out).unwrap() == text.as_bytes(),
        "two runs differ"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_refused_design_keeps_the_existing_file() {
    let dir = tmpdir("keep");
    let exe = env!("CARGO_BIN_EXE_hyperlpv");
    let a = dir.join("a.json");
    std::fs::write(&a, "previous contents").unwrap();
    let cfg = dir.join("bad.toml");
    std::fs::write(&cfg, "[uncertainty]\ndamping = -0.2\n").unwrap();
    let out = Command::new(exe)
        .args(["synth", "--quiet", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&a)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("uncertainty.damping"), "{err}");
    assert_eq!(std::fs::read_to_string(&a).unwrap(), "previous contents");
    let _ = std::fs::remove_dir_all(&dir);
}
