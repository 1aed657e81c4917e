//! The controller file's synthesis certificate is re-checked by every command that reads the
//! file (docs/controller-file.md §5): tampered copies of a synthesized controller are refused
//! by `analyze`, `report` and `fmu`, each exiting non-zero with an error that names the
//! certificate, the failed check and the vertex.
//!
//! Uses the controller in `$HYPERLPV_CONTROLLER`, or synthesizes one into a temporary
//! directory.

use std::path::{Path, PathBuf};
use std::process::Command;

use hyperlpv::controller::ControllerFile;
use serde_json::Value;

fn exe() -> &'static str {
    env!("CARGO_BIN_EXE_hyperlpv")
}

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("hyperlpv-cert-test-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn controller() -> PathBuf {
    if let Ok(p) = std::env::var("HYPERLPV_CONTROLLER") {
        return PathBuf::from(p);
    }
    let out = dir().join("controller.json");
    if !out.exists() {
        let st = Command::new(exe())
            .args(["synth", "--out"])
            .arg(&out)
            .status()
            .unwrap();
        assert!(st.success(), "synthesis failed");
    }
    out
}

fn original() -> Value {
    let text = std::fs::read_to_string(controller()).unwrap();
    // the untampered file passes, so every refusal below is caused by the tampering
    ControllerFile::from_json(&text).expect("the synthesized controller file is valid");
    serde_json::from_str(&text).unwrap()
}

fn write(name: &str, v: &Value) -> PathBuf {
    let p = dir().join(name);
    std::fs::write(&p, serde_json::to_string_pretty(v).unwrap()).unwrap();
    p
}

/// Every reading command refuses `file`, naming each of `needles`.
fn refused_by_every_command(file: &Path, needles: &[&str]) {
    let d = dir();
    let runs: Vec<(&str, Vec<std::ffi::OsString>)> = vec![
        (
            "analyze",
            vec![
                "analyze".into(),
                "--coarse".into(),
                "--controller".into(),
                file.into(),
            ],
        ),
        (
            "report",
            vec![
                "report".into(),
                "--coarse".into(),
                "--controller".into(),
                file.into(),
                "--out".into(),
                d.join("report").into(),
            ],
        ),
        (
            "fmu",
            vec![
                "fmu".into(),
                "--controller".into(),
                file.into(),
                "--out".into(),
                d.join("fmu").join("X.fmu").into(),
            ],
        ),
    ];
    for (cmd, args) in runs {
        let out = Command::new(exe()).args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success(),
            "{cmd} accepted {}: {err}",
            file.display()
        );
        assert!(
            err.contains("certificates.synthesis"),
            "{cmd}: error does not name the certificate: {err}"
        );
        for n in needles {
            assert!(err.contains(n), "{cmd}: error does not name `{n}`: {err}");
        }
    }
}

#[test]
fn a_tampered_gamma_is_refused() {
    let mut v = original();
    v["certificates"]["synthesis"]["claim"]["gamma"] = 0.5.into();
    let f = write("tampered_gamma.json", &v);
    refused_by_every_command(&f, &["vertex 0", "bounded-real", "gamma = 0.5"]);
}

#[test]
fn a_perturbed_p_is_refused() {
    let mut v = original();
    let p = &mut v["certificates"]["synthesis"]["p"];
    // scale the first diagonal entry by 1.001: still symmetric, but no longer the certificate
    let x = p[0][0].as_f64().unwrap();
    p[0][0] = (x * 1.001).into();
    let f = write("tampered_p.json", &v);
    refused_by_every_command(&f, &["vertex"]);
}

#[test]
fn a_truncated_p_is_refused() {
    let mut v = original();
    let p = v["certificates"]["synthesis"]["p"].as_array_mut().unwrap();
    p.pop();
    for r in p.iter_mut() {
        r.as_array_mut().unwrap().pop();
    }
    let f = write("truncated_p.json", &v);
    refused_by_every_command(&f, &["vertex 0 states", "the size of P"]);
}

#[test]
fn tampered_controller_matrices_are_refused() {
    let mut v = original();
    let d = &mut v["vertices"][1]["controller"]["D"][0][0];
    let x = d.as_f64().unwrap();
    *d = (x * 1.5 + 0.1).into();
    let f = write("tampered_controller.json", &v);
    refused_by_every_command(&f, &["vertex"]);
}

#[test]
fn a_removed_certificate_is_refused() {
    let mut v = original();
    v["certificates"]["synthesis"] = Value::Null;
    let f = write("no_certificate.json", &v);
    refused_by_every_command(&f, &["missing"]);
}
