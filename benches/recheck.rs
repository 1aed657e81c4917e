//! Cost of the certificate re-check on load (docs/controller-file.md §5): parsing and
//! validating a controller file with and without the certificate re-check.
//!
//! Run: `OPENBLAS_NUM_THREADS=1 cargo bench --bench recheck [-- FILE]` (default
//! `target/controller.json`, from `hyperlpv synth`). Prints the median over 50 runs of
//! `ControllerFile::from_json` (parse + validate + re-check), of the re-check alone
//! (`recheck_certificates`), and of parsing only (serde).

use std::time::Instant;

use hyperlpv::controller::ControllerFile;

fn median_ms(mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..50)
        .map(|_| {
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

fn main() {
    let path = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with("--"))
        .unwrap_or_else(|| "target/controller.json".into());
    let text = std::fs::read_to_string(&path).expect("controller file (run hyperlpv synth)");
    let file = ControllerFile::from_json(&text).expect("valid controller file");
    let full = median_ms(|| {
        ControllerFile::from_json(&text).unwrap();
    });
    let recheck = median_ms(|| file.recheck_certificates().unwrap());
    let parse = median_ms(|| {
        let _: serde_json::Value = serde_json::from_str(&text).unwrap();
    });
    let p = file
        .certificates
        .synthesis
        .as_ref()
        .map_or(0, |c| c.p.len());
    println!(
        "{path}: P {p}x{p}, {} vertices: from_json {full:.3} ms (median of 50), re-check alone \
         {recheck:.3} ms, JSON parse alone {parse:.3} ms",
        file.vertices.len()
    );
}
