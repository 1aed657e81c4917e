//! Packaging without the source tree (docs/fmu.md §8): only the installed program (a copy of
//! `target/release/hyperlpv` in `<prefix>/bin/`) and a prebuilt library, run from a directory
//! outside the source tree, with no cargo reachable. Both routes of an installation are run:
//! the library in `<prefix>/lib/` with its header in `<prefix>/include/` (found without
//! options), and a plain `.so` given with `--library` (no header beside it). The FMUs must
//! land in `./target/fmu/` of the working directory, unzip, hold the library and a
//! modelDescription, and load and step through their C ABI.
//!
//! The FMUs are packaged with the TEST FIXTURE controller (not synthesized).

mod fmu_dl;

use std::path::{Path, PathBuf};
use std::process::Command;

use fmu_dl::{Instance, Lib, Unzipped, FMI2_OK};
use hyperlpv::fmu::models::closed_loop::variables::vr;
use hyperlpv::fmu::package::{build_library, workspace_root, HEADER_FILE, LIBRARY_FILE};
use hyperlpv::sim::fixture::fixture_controller;

/// The GUID attribute of a modelDescription.xml.
fn guid_of(description: &str) -> String {
    let k = description.find("guid=\"").expect("guid attribute") + "guid=\"".len();
    let n = description[k..].find('"').unwrap();
    description[k..k + n].to_string()
}

/// Run the installed program in `work` with `args`; its stderr.
fn run_installed(exe: &Path, work: &Path, args: &[&str]) -> String {
    let o = Command::new(exe)
        .current_dir(work)
        .args(args)
        // nothing of the developer set-up is reachable: no cargo, no venv
        .env("PATH", "/usr/bin:/bin")
        .env("CARGO", "/nonexistent/cargo")
        .env_remove("CARGO_TARGET_DIR")
        .output()
        .expect("run the installed hyperlpv");
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(
        o.status.success(),
        "installed hyperlpv {args:?} failed ({}):\n{}\n{stderr}",
        o.status,
        String::from_utf8_lossy(&o.stdout)
    );
    assert!(!stderr.contains("building"), "{stderr}");
    stderr
}

/// Unzip `fmu` into `dir`, check its entries, and load and step it through the C ABI.
fn check_fmu(fmu: &Path, dir: &Path, id: &str, library: &[u8], with_header: bool) {
    let mut z = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let names: Vec<String> = z.file_names().map(String::from).collect();
    z.extract(dir).unwrap();
    let so = dir.join(format!("binaries/linux64/{id}.so"));
    for entry in [
        "modelDescription.xml",
        "resources/controller.json",
        "documentation/index.html",
    ] {
        assert!(names.iter().any(|n| n == entry), "{entry} not in {names:?}");
    }
    assert_eq!(std::fs::read(&so).unwrap(), library, "{id}: the library");
    let header = format!("documentation/{HEADER_FILE}");
    assert_eq!(names.contains(&header), with_header, "{names:?}");
    let description = std::fs::read_to_string(dir.join("modelDescription.xml")).unwrap();
    assert!(description.contains(&format!("modelIdentifier=\"{id}\"")));
    let fmu = Unzipped {
        resource_uri: std::ffi::CString::new(format!("file://{}", dir.join("resources").display()))
            .unwrap(),
        guid: std::ffi::CString::new(guid_of(&description)).unwrap(),
        so,
        controller: fixture_controller(),
        fixture: true,
    };
    let lib = Lib::open(&fmu.so);
    let mut inst = Instance::new(lib, &fmu, id, 0.0);
    if id == "HypersonicLPV" {
        // an elevon step moves alpha
        assert_eq!(inst.set_real(&[vr::ELEVON_CMD], &[0.02]), FMI2_OK);
    }
    for k in 0..100 {
        assert_eq!(
            inst.do_step(k as f64 * 1e-3, 1e-3),
            FMI2_OK,
            "{id} step {k}"
        );
    }
    assert!((inst.last_successful_time() - 0.1).abs() < 1e-12);
    if id == "HypersonicLPV" {
        let mut alpha = [f64::NAN];
        assert_eq!(inst.get_real(&[vr::ALPHA], &mut alpha), FMI2_OK);
        assert!(
            alpha[0].is_finite() && alpha[0] != 0.0,
            "alpha(0.1) = {}",
            alpha[0]
        );
    }
}

#[test]
fn the_installed_program_packages_a_prebuilt_library_outside_the_source_tree() {
    let built = build_library(&workspace_root()).expect("build the FMU library");
    let library = std::fs::read(&built.path).unwrap();
    let prefix: PathBuf =
        std::env::temp_dir().join(format!("hyperlpv-installed-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&prefix);
    assert!(!prefix.starts_with(workspace_root()));
    for d in ["bin", "lib", "include", "plain/opt", "work", "unzipped"] {
        std::fs::create_dir_all(prefix.join(d)).unwrap();
    }
    let exe = prefix.join("bin/hyperlpv");
    std::fs::copy(env!("CARGO_BIN_EXE_hyperlpv"), &exe).unwrap();
    std::fs::copy(&built.path, prefix.join("lib").join(LIBRARY_FILE)).unwrap();
    std::fs::copy(
        built.header.as_ref().expect("the build's header"),
        prefix.join("include").join(HEADER_FILE),
    )
    .unwrap();
    // (not in <prefix>/opt/: its ../include/ would hold the header)
    let plain = prefix.join("plain/opt").join(LIBRARY_FILE);
    std::fs::copy(&built.path, &plain).unwrap();
    let work = prefix.join("work");
    let models = ["HypersonicLPV", "HypersonicLPVController"];

    // (a) installed layout: <prefix>/lib/ and <prefix>/include/, found without options
    let stderr = run_installed(&exe, &work, &["fmu", "--fixture-controller"]);
    assert!(
        stderr.contains("using the installed FMU library")
            && stderr.contains(&prefix.join("bin/../lib").display().to_string()),
        "{stderr}"
    );
    for id in models {
        let fmu = work.join(format!("target/fmu/{id}.fmu"));
        check_fmu(
            &fmu,
            &prefix.join("unzipped/a").join(id),
            id,
            &library,
            true,
        );
    }

    // (b) a plain .so with --library, no header beside it: packaged without the header
    for id in models {
        std::fs::remove_file(work.join(format!("target/fmu/{id}.fmu"))).unwrap();
    }
    let stderr = run_installed(
        &exe,
        &work,
        &[
            "fmu",
            "--fixture-controller",
            "--library",
            plain.to_str().unwrap(),
        ],
    );
    assert!(stderr.contains("without it"), "{stderr}");
    for id in models {
        let fmu = work.join(format!("target/fmu/{id}.fmu"));
        check_fmu(
            &fmu,
            &prefix.join("unzipped/b").join(id),
            id,
            &library,
            false,
        );
    }
    std::fs::remove_dir_all(&prefix).unwrap();
}
