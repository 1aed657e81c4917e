//! `hyperlpv model --json` end to end: the binary prints the Table 2 check and rigid poles.

use std::process::Command;

#[test]
fn model_json_reports_table_2_and_rigid_poles() {
    let out = Command::new(env!("CARGO_BIN_EXE_hyperlpv"))
        .args(["model", "--json"])
        .output()
        .expect("runs hyperlpv");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("valid JSON");
    let t2 = v["table_2"].as_array().unwrap();
    assert_eq!(t2.len(), 2);
    let f0 = t2[0]["omega_hz"].as_f64().unwrap();
    let z1 = t2[1]["zeta"].as_f64().unwrap();
    assert!((f0 - 2.8093).abs() < 1e-4, "{f0}");
    assert!((z1 - 0.02098).abs() < 1e-4, "{z1}");
    assert_eq!(t2[0]["seed_omega_hz"].as_f64().unwrap(), 2.8);
    let poles = v["rigid_augmented_poles"].as_array().unwrap();
    assert_eq!(poles.len(), 5);
    // every augmented pole but the altitude integrator is in the open left half plane
    let marginal = poles
        .iter()
        .filter(|p| p["re"].as_f64().unwrap().abs() < 1e-9)
        .count();
    assert_eq!(marginal, 1);
    assert!(poles.iter().all(|p| p["re"].as_f64().unwrap() < 1e-9));
}

#[test]
fn model_text_names_the_seed_columns() {
    let out = Command::new(env!("CARGO_BIN_EXE_hyperlpv"))
        .arg("model")
        .output()
        .unwrap();
    assert!(out.status.success());
    let s = String::from_utf8_lossy(&out.stdout);
    assert!(
        s.contains("seed Hz") && s.contains("augmented poles"),
        "{s}"
    );
}
