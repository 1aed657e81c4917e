//! `hyperlpv report --coarse` end to end: every figure is written as a non-empty PNG and SVG,
//! and `summary.json` carries the seed-vs-project table and the per-temperature analysis.
//!
//! Uses the controller in `$HYPERLPV_CONTROLLER` (the README's test command synthesizes it
//! once), or synthesizes one into a temporary directory.

use std::path::PathBuf;
use std::process::Command;

fn controller() -> PathBuf {
    if let Ok(p) = std::env::var("HYPERLPV_CONTROLLER") {
        return PathBuf::from(p);
    }
    let dir = std::env::temp_dir().join(format!("hyperlpv-report-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("controller.json");
    let st = Command::new(env!("CARGO_BIN_EXE_hyperlpv"))
        .args(["synth", "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success(), "synthesis failed");
    out
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "synthesis and mu sweeps are slow in debug builds; run with --release"
)]
fn coarse_report_writes_figures_and_summary() {
    let ctrl = controller();
    let dir = std::env::temp_dir().join(format!("hyperlpv-report-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_hyperlpv"))
        .args(["report", "--coarse", "--controller"])
        .arg(&ctrl)
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in ["fig4", "fig6", "fig7", "fig8", "fig9"] {
        let png = std::fs::read(dir.join(format!("{f}.png"))).unwrap();
        assert!(png.len() > 10_000 && png.starts_with(b"\x89PNG"), "{f}.png");
        let svg = std::fs::read_to_string(dir.join(format!("{f}.svg"))).unwrap();
        assert!(
            svg.contains("<svg") && (svg.contains("<polyline") || svg.contains("<path")),
            "{f}.svg"
        );
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let rows = s["rows"].as_array().unwrap();
    let items: Vec<&str> = rows.iter().map(|r| r["item"].as_str().unwrap()).collect();
    for want in [
        "controller order",
        "LPV gamma (robust performance)",
        "mu upper bound, cold",
        "mu upper bound, hot",
    ] {
        assert!(items.contains(&want), "{want} missing from {items:?}");
    }
    assert!(rows
        .iter()
        .all(|r| r["seed"].is_string() && r["this_project"].is_string()));
    let a = &s["analysis"];
    let temps = a["temperatures"].as_array().unwrap();
    assert_eq!(temps.len(), 3);
    for key in [
        "mu_upper_peak",
        "mu_lower_peak",
        "mu_peak_frequency_rad_s",
        "frozen_hinf",
    ] {
        assert_eq!(a[key].as_array().unwrap().len(), temps.len(), "{key}");
    }
    let g = a["gamma_certified"].as_f64().unwrap();
    for i in 0..temps.len() {
        let up = a["mu_upper_peak"][i].as_f64().unwrap();
        let lo = a["mu_lower_peak"][i].as_f64().unwrap();
        let hinf = a["frozen_hinf"][i].as_f64().unwrap();
        // mu <= sigma_max pointwise, and every frozen norm is below the LPV certificate
        assert!(
            lo <= up * (1.0 + 1e-6) && up <= hinf * (1.0 + 1e-3) && hinf <= g * (1.0 + 1e-6),
            "{lo} {up} {hinf} {g}"
        );
    }
    // Fig. 9: the scheduled loop damps the residual oscillation of the open loop
    let open = s["fig9_open_loop_oscillation_rad"].as_f64().unwrap();
    let closed = s["fig9_closed_loop_oscillation_rad"].as_f64().unwrap();
    assert!(closed < 0.5 * open, "closed {closed} vs open {open}");
    let md = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    assert!(md.contains("| item | seed value | this project | note |"));
}
