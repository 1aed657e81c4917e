//! `hyperlpv fmu`: build the FMI 2.0 co-simulation FMUs.
//!
//! One command writes `target/fmu/HypersonicLPV.fmu` (the closed loop) and, beside it,
//! `HypersonicLPVController.fmu` (the scheduled controller alone). It builds the FMU's shared
//! library with `cargo build --release -p hyperlpv-fmi` in its own target directory
//! (`target/fmu-build`), so the library is linked without the SDP solver or OpenBLAS (the
//! `hyperlpv-fmi` crate depends on `hyperlpv` with default features off), then zips:
//!
//! ```text
//! modelDescription.xml                 generated from the variable table (src/sim/interface.rs)
//! binaries/linux64/<id>.so             the cdylib (one library serves both FMUs)
//! resources/controller.json            the controller file (its hash is in the GUID)
//! documentation/index.html             variables, units, trim point, scope, scenario, FMPy how-to
//! documentation/HypersonicLPV_fmi2.h   the cbindgen-generated C header of the exported functions
//! ```

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::controller::ControllerFile;
use crate::error::{Error, Result};
use crate::sim::fixture;
use crate::sim::interface::{
    self, guid, model_description, sha256_hex, Causality, GenerationInfo, VarType, Variant, UNITS,
};

/// Arguments of `hyperlpv fmu`.
#[derive(Debug, clap::Args)]
pub struct FmuArgs {
    /// Controller file (JSON, as written by `hyperlpv synth`). Without it, the controller is
    /// synthesized and certified here with the default design (or `--config`).
    #[arg(long)]
    pub controller: Option<PathBuf>,
    /// Design file (TOML) for the synthesis run when no `--controller` is given.
    #[arg(long, conflicts_with = "controller")]
    pub config: Option<PathBuf>,
    /// Output path of the closed-loop FMU; the controller-only FMU is written beside it.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// TESTS ONLY: package the hand-built test fixture controller (NOT synthesized, no
    /// certificate; the documentation says so).
    #[arg(long, conflicts_with = "controller")]
    pub fixture_controller: bool,
    /// Use this already-built shared library instead of building it.
    #[arg(long)]
    pub library: Option<PathBuf>,
}

/// The workspace root (where Cargo.toml of the workspace lives).
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    }
}

/// Build the cdylib without the solver; returns the library and the generated header.
pub fn build_library(root: &Path) -> Result<(PathBuf, PathBuf)> {
    let target = root.join("target").join("fmu-build");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    eprintln!("hyperlpv fmu: building the FMU library (cargo build --release -p hyperlpv-fmi --target-dir {})", target.display());
    let status = Command::new(&cargo)
        .current_dir(root)
        .args(["build", "--release", "-p", "hyperlpv-fmi", "--target-dir"])
        .arg(&target)
        .env_remove("CARGO_TARGET_DIR")
        .status()
        .map_err(|e| io_err(Path::new(&cargo), e))?;
    if !status.success() {
        return Err(Error::invalid(
            "fmu build",
            format!("cargo build of hyperlpv-fmi failed: {status}"),
        ));
    }
    let lib = target.join("release").join("libhyperlpv_fmi.so");
    if !lib.exists() {
        return Err(io_err(&lib, "library not produced"));
    }
    let header = find_header(&target.join("release"))?;
    Ok((lib, header))
}

/// The newest cbindgen header under `<profile>/build/hyperlpv-fmi-*/out/`.
pub fn find_header(profile_dir: &Path) -> Result<PathBuf> {
    let build = profile_dir.join("build");
    let mut best: Option<(std::time::SystemTime, PathBuf)> = None;
    let entries = std::fs::read_dir(&build).map_err(|e| io_err(&build, e))?;
    for e in entries.flatten() {
        if !e.file_name().to_string_lossy().starts_with("hyperlpv-fmi-") {
            continue;
        }
        let h = e.path().join("out").join("HypersonicLPV_fmi2.h");
        if let Ok(m) = std::fs::metadata(&h).and_then(|m| m.modified()) {
            if best.as_ref().is_none_or(|(t, _)| m > *t) {
                best = Some((m, h));
            }
        }
    }
    best.map(|(_, p)| p).ok_or_else(|| {
        io_err(
            &build,
            "no cbindgen header HypersonicLPV_fmi2.h found (build of hyperlpv-fmi)",
        )
    })
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// documentation/index.html of `variant`.
pub fn documentation(
    variant: Variant,
    controller: &ControllerFile,
    controller_bytes: &[u8],
) -> String {
    use crate::model::rigid::{TRIM_ALPHA_DEG, TRIM_MACH, TRIM_VELOCITY_FT_S};
    let id = variant.model_identifier();
    let mut h = String::new();
    h.push_str(&format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{id}</title>\n\
         <style>body{{font-family:sans-serif;max-width:60em;margin:auto}}table{{border-collapse:collapse}}\
         td,th{{border:1px solid #999;padding:2px 6px}}code,pre{{background:#f4f4f4}}</style></head><body>\n\
         <h1>{id} (FMI 2.0 co-simulation)</h1>\n<p>{}</p>\n",
        esc(variant.description())
    ));
    if fixture::is_fixture(controller) {
        h.push_str(
            "<p style=\"color:#b00\"><b>TEST FIXTURE controller:</b> this FMU was packaged with the hand-built \
             test fixture controller of <code>hyperlpv::sim::fixture</code>. It is NOT a synthesized \
             H-infinity controller and carries no certificate.</p>\n",
        );
    } else {
        let order = controller.vertices[0].controller.A.len();
        h.push_str(&format!(
            "<p>Controller: order {order}, scheduled on {:?} over {:?}; synthesis bound gamma_opt = {:.6}, \
             certified LPV gamma = {:.6}.</p>\n",
            controller.parameter_names, controller.parameter_bounds, controller.gamma, controller.gamma_certified
        ));
    }
    h.push_str(&format!(
        "<p>GUID <code>{}</code>; controller <code>resources/controller.json</code>, SHA-256 <code>{}</code>; \
         interface version {}.</p>\n",
        guid(variant, controller_bytes),
        sha256_hex(controller_bytes),
        interface::INTERFACE_VERSION
    ));
    h.push_str(&format!(
        "<h2>Scope</h2>\n<p>The model is <b>linear and unsaturated</b>: every variable is a perturbation about the \
         trim point of the Mach {TRIM_MACH} linearization of the generic airbreathing hypersonic vehicle \
         (Parker et al. 2007): V = {TRIM_VELOCITY_FT_S} ft/s, alpha = theta = {TRIM_ALPHA_DEG} deg. The rigid body \
         includes a fixed stability augmentation (a model of the outer loop); the elastic mode is the seed's \
         A_e(T) for T in [0, 5000] degF. No actuator limits, no saturation: use small perturbations. Altitude is a \
         marginal state (an exact integrator) and drifts linearly after a step, as the linear model says.</p>\n"
    ));
    h.push_str("<h2>Variables</h2>\n<table><tr><th>name</th><th>value reference</th><th>type</th><th>causality</th>\
                <th>variability</th><th>unit</th><th>start</th><th>min</th><th>max</th><th>direct feedthrough from</th><th>description</th></tr>\n");
    let o = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
    for v in variant.variables() {
        let ty = match v.ty {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
        };
        let caus = match v.causality {
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Parameter => "parameter",
        };
        let start = if v.ty == VarType::Boolean {
            v.start.map_or(String::new(), |s| (s != 0.0).to_string())
        } else {
            o(v.start)
        };
        h.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{ty}</td><td>{caus}</td><td>{:?}</td><td>{}</td><td>{start}</td>\
             <td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            v.name,
            v.vr,
            v.variability,
            v.unit.unwrap_or("-"),
            o(v.min),
            o(v.max),
            v.depends_on.join(", "),
            esc(v.description)
        ));
    }
    h.push_str("</table>\n<h2>Units</h2>\n<table><tr><th>unit</th><th>SI base</th><th>factor</th><th>offset</th><th>display unit</th></tr>\n");
    for u in UNITS {
        let base: Vec<String> = u.base.iter().map(|(s, e)| format!("{s}^{e}")).collect();
        h.push_str(&format!(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            esc(u.name),
            base.join(" "),
            u.factor,
            u.offset,
            u.display
                .map_or(String::new(), |(d, f)| format!("{d} (x {f})"))
        ));
    }
    h.push_str(
        "</table>\n<h2>Semantics</h2>\n<ul>\n\
         <li>Inputs are held constant over a communication step (canInterpolateInputs = false); any positive step \
         size is accepted (canHandleVariableCommunicationStepSize = true). The step is the exact zero-order-hold \
         solution, evaluated from matrix exponentials tabulated in temperature and interpolated with a rigorous \
         local error bound of 1e-12 (relative, in a balanced norm); see <code>hyperlpv::sim::zoh</code>.</li>\n\
         <li>A call in a state where FMI 2.0 does not allow it, a NULL pointer or an unknown value reference: fmi2Error, \
         logged with the call, the state and the reason; nothing changes.</li>\n\
         <li>A value outside [min, max] or non-finite: fmi2Discard, logged with the variable and the value; the value \
         is not applied and the run goes on with the previous one.</li>\n\
         <li>fmi2DoStep accepts a currentCommunicationPoint within 1e-9 max(1, |t|) of the FMU time and adopts it.</li>\n\
         <li>FMU states can be saved, restored and serialized (magic, version, length, checksum, GUID checked).</li>\n\
         <li>Outputs are recomputed from the current state and inputs whenever they are read.</li>\n\
         <li>The GUID is a hash of the variable table and of <code>resources/controller.json</code>, recomputed at \
         fmi2Instantiate: a modified controller is refused.</li>\n</ul>\n",
    );
    match variant {
        Variant::ClosedLoop => h.push_str(
            "<h2>Reference scenario (seed Fig. 9)</h2>\n<p>A 0.1 rad elevon step at t = 0 with the temperature ramping \
             linearly from 0 to 5000 degF in 10 s; compare open loop (<code>controller_enabled = false</code>), the \
             desired model (<code>alpha_desired</code>) and the scheduled closed loop.</p>\n\
             <h2>Simulating with FMPy</h2>\n<pre>\nimport numpy as np\nfrom fmpy import simulate_fmu\n\n\
             t = np.array([0.0, 10.0])\ninputs = np.array(list(zip(t, [0.0, 5000.0], [0.1, 0.1])),\n\
             \x20                 dtype=[('time', float), ('temperature', float), ('elevon_cmd', float)])\n\
             closed = simulate_fmu('HypersonicLPV.fmu', stop_time=10.0, output_interval=1e-3, input=inputs,\n\
             \x20                     output=['alpha', 'alpha_desired', 'controller_cmd'])\n\
             open_ = simulate_fmu('HypersonicLPV.fmu', stop_time=10.0, output_interval=1e-3, input=inputs,\n\
             \x20                    start_values={'controller_enabled': False}, output=['alpha'])\n</pre>\n\
             <p>(FMPy interpolates a table input linearly and samples it at the communication points.)</p>\n",
        ),
        Variant::Controller => h.push_str(
            "<h2>Use</h2>\n<p>Close the loop around your own plant: feed <code>alpha_measured</code> (y1) and \
             <code>alpha_desired</code> (y2), read <code>controller_cmd</code> (u) and add it to the elevon command. \
             <code>controller_cmd</code> has direct feedthrough from all three inputs (D_K(T)).</p>\n",
        ),
    }
    h.push_str("<h2>C header</h2>\n<p><code>documentation/HypersonicLPV_fmi2.h</code> declares the exported functions \
                (generated by cbindgen from the Rust declarations); the official FMI 2.0 headers work as well.</p>\n</body></html>\n");
    h
}

/// Write one FMU zip.
pub fn write_fmu(
    variant: Variant,
    out: &Path,
    controller: &ControllerFile,
    controller_bytes: &[u8],
    library: &Path,
    header: &Path,
    info: &GenerationInfo,
) -> Result<()> {
    use zip::write::SimpleFileOptions;
    let lib = std::fs::read(library).map_err(|e| io_err(library, e))?;
    let hdr = std::fs::read(header).map_err(|e| io_err(header, e))?;
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
    }
    let tmp = out.with_extension("fmu.partial");
    let file = std::fs::File::create(&tmp).map_err(|e| io_err(&tmp, e))?;
    let mut z = zip::ZipWriter::new(file);
    let opts = SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644);
    let id = variant.model_identifier();
    let entries: Vec<(String, Vec<u8>)> = vec![
        (
            "modelDescription.xml".into(),
            model_description(variant, controller_bytes, info).into_bytes(),
        ),
        (format!("binaries/linux64/{id}.so"), lib),
        (
            "resources/controller.json".into(),
            controller_bytes.to_vec(),
        ),
        (
            "documentation/index.html".into(),
            documentation(variant, controller, controller_bytes).into_bytes(),
        ),
        ("documentation/HypersonicLPV_fmi2.h".into(), hdr),
    ];
    for (name, bytes) in entries {
        let o = if name.ends_with(".so") {
            opts.unix_permissions(0o755)
        } else {
            opts
        };
        z.start_file(name.as_str(), o)
            .map_err(|e| io_err(&tmp, e))?;
        z.write_all(&bytes).map_err(|e| io_err(&tmp, e))?;
    }
    z.finish().map_err(|e| io_err(&tmp, e))?;
    std::fs::rename(&tmp, out).map_err(|e| io_err(out, e))?;
    Ok(())
}

fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let (days, rem) = (secs.div_euclid(86400), secs.rem_euclid(86400));
    // civil-from-days (H. Hinnant's algorithm)
    let z = days + 719468;
    let era = z.div_euclid(146097);
    let doe = z - era * 146097;
    let yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = if m <= 2 { y + 1 } else { y };
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        (rem % 3600) / 60,
        rem % 60
    )
}

/// Synthesize and certify the controller (as `hyperlpv synth` does), keep a copy as
/// `controller.json` beside the output FMU, and return its bytes.
#[cfg(feature = "sdp")]
fn synthesize(out: &Path, config: Option<&Path>) -> Result<Vec<u8>> {
    use crate::design::{load_setup, run_design, summary};
    use crate::files::write_atomically;
    let setup = load_setup(config)?;
    let t0 = std::time::Instant::now();
    let mut log = |s: &str| eprintln!("[{:7.2} s] {s}", t0.elapsed().as_secs_f64());
    let outcome = run_design(&setup, &mut log)?;
    eprint!("{}", summary(&outcome));
    let mut text = outcome.file.to_json();
    text.push('\n');
    let copy = out.with_file_name("controller.json");
    write_atomically(&copy, &text)?;
    eprintln!(
        "hyperlpv fmu: synthesized controller written to {}",
        copy.display()
    );
    Ok(text.into_bytes())
}

#[cfg(not(feature = "sdp"))]
fn synthesize(_out: &Path, _config: Option<&Path>) -> Result<Vec<u8>> {
    Err(Error::invalid(
        "--controller",
        "no controller given, and synthesis needs the `sdp` feature: pass --controller FILE",
    ))
}

/// Run `hyperlpv fmu`.
pub fn run(args: FmuArgs) -> Result<()> {
    let root = workspace_root();
    let out = args
        .out
        .unwrap_or_else(|| root.join("target").join("fmu").join("HypersonicLPV.fmu"));
    let bytes = if args.fixture_controller {
        eprintln!("hyperlpv fmu: packaging the TEST FIXTURE controller (not synthesized)");
        fixture::fixture_controller().to_json().into_bytes()
    } else if let Some(p) = &args.controller {
        std::fs::read(p).map_err(|e| io_err(p, e))?
    } else {
        synthesize(&out, args.config.as_deref())?
    };
    let text =
        std::str::from_utf8(&bytes).map_err(|_| Error::invalid("controller file", "not UTF-8"))?;
    let controller = ControllerFile::from_json(text)?;
    // refuse early what fmi2Instantiate would refuse
    crate::sim::ScheduledController::from_file(&controller)?;
    crate::sim::plant::from_model_and_design(&controller.design)?;
    let (library, header) = match &args.library {
        Some(l) => {
            let profile = l.parent().unwrap_or(Path::new("."));
            (l.clone(), find_header(profile)?)
        }
        None => build_library(&root)?,
    };
    let info = GenerationInfo {
        tool: format!(
            "hyperlpv {} ({})",
            env!("CARGO_PKG_VERSION"),
            option_env!("HYPERLPV_GIT_REV").unwrap_or("unknown")
        ),
        date_time: utc_now(),
        version: env!("CARGO_PKG_VERSION").to_string(),
    };
    write_fmu(
        Variant::ClosedLoop,
        &out,
        &controller,
        &bytes,
        &library,
        &header,
        &info,
    )?;
    let ctrl_out = out.with_file_name("HypersonicLPVController.fmu");
    write_fmu(
        Variant::Controller,
        &ctrl_out,
        &controller,
        &bytes,
        &library,
        &header,
        &info,
    )?;
    println!("wrote {}", out.display());
    println!("wrote {}", ctrl_out.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_format() {
        let s = utc_now();
        assert_eq!(s.len(), 20);
        assert!(s.ends_with('Z') && s.as_bytes()[10] == b'T');
    }
}
