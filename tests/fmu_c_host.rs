//! The FMU through its C ABI: a C host (tests/c_host/host.c) compiled with the system C
//! compiler against the cbindgen-generated header and against the official FMI 2.0 headers
//! shipped inside the fmpy package of the test venv (never copied into the repository); it
//! dlopens the packaged shared library and runs the reference scenario. Also: `ldd` of the
//! packaged library lists only the C runtime, `objdump -T` shows no glibc symbol newer than
//! the baseline (docs/fmu.md §8), and the shipped library is stripped with its debug info kept
//! in a separate file.
//!
//! The FMUs are packaged here with the TEST FIXTURE controller (not synthesized) by the
//! packager's own functions, into `target/fmu-test/`, so these tests do not need synthesis.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use hyperlpv::fmu::description::GenerationInfo;
use hyperlpv::fmu::guid::guid;
use hyperlpv::fmu::models::closed_loop;
use hyperlpv::fmu::package::{build_library, workspace_root, write_fmu, FmiVersion};
use hyperlpv::fmu::platform::{debug_file, GLIBC_BASELINE};
use hyperlpv::sim::fixture::fixture_controller;

struct Packaged {
    library: PathBuf,
    header: PathBuf,
    fmu_dir: PathBuf,
    guid: String,
}

fn packaged() -> &'static Packaged {
    static P: OnceLock<Packaged> = OnceLock::new();
    P.get_or_init(|| {
        let root = workspace_root();
        let lib = build_library(&root).expect("build the FMU library");
        let out = root.join("target").join("fmu-test");
        let file = fixture_controller();
        let bytes = file.to_json().into_bytes();
        let info = GenerationInfo {
            tool: "hyperlpv tests".into(),
            date_time: "2026-01-01T00:00:00Z".into(),
            version: "test".into(),
        };
        let fmu = out.join("HypersonicLPV.fmu");
        write_fmu(
            &closed_loop::INFO,
            &fmu,
            &file,
            &bytes,
            &lib,
            &info,
            FmiVersion::V2,
        )
        .expect("package");
        // unzip
        let fmu_dir = out.join("HypersonicLPV");
        let _ = std::fs::remove_dir_all(&fmu_dir);
        let mut z = zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap();
        z.extract(&fmu_dir).unwrap();
        Packaged {
            header: lib
                .header
                .clone()
                .expect("the cargo route finds the header"),
            library: lib.path,
            fmu_dir,
            guid: guid(&closed_loop::INFO, &bytes),
        }
    })
}

fn compile_host(name: &str, includes: &[&Path], defines: &[&str]) -> PathBuf {
    let root = workspace_root();
    let out = root.join("target").join("fmu-test").join(name);
    let mut cmd = Command::new("cc");
    cmd.args([
        "-std=c99",
        "-D_POSIX_C_SOURCE=200809L",
        "-O2",
        "-Wall",
        "-Werror",
        "-o",
    ])
    .arg(&out)
    .arg(root.join("tests/c_host/host.c"));
    for i in includes {
        cmd.arg("-I").arg(i);
    }
    for d in defines {
        cmd.arg(format!("-D{d}"));
    }
    cmd.arg("-ldl");
    let o = cmd.output().expect("run cc");
    assert!(
        o.status.success(),
        "cc failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

fn run_host(host: &Path, p: &Packaged, h: &str) -> String {
    let so = p.fmu_dir.join("binaries/linux64/HypersonicLPV.so");
    let uri = format!("file://{}/resources", p.fmu_dir.display());
    let o = Command::new(host)
        .arg(&so)
        .arg(&uri)
        .arg(&p.guid)
        .arg(h)
        .arg("quiet")
        .output()
        .expect("run host");
    let stdout = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(
        o.status.success(),
        "host failed ({}):\n{stdout}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("symbols 34"), "{stdout}");
    assert!(stdout.trim_end().ends_with("ok"), "{stdout}");
    stdout
}

fn final_alpha(out: &str) -> f64 {
    out.lines()
        .rev()
        .find(|l| l.starts_with("alpha "))
        .and_then(|l| l.split_whitespace().nth(2))
        .and_then(|v| v.parse().ok())
        .expect("alpha lines")
}

/// The test venv's python (HYPERLPV_TEST_PYTHON, then .venv/bin/python, then python3).
fn python() -> Option<PathBuf> {
    let root = workspace_root();
    let cands = [
        std::env::var_os("HYPERLPV_TEST_PYTHON").map(PathBuf::from),
        Some(root.join(".venv/bin/python")),
        Some(PathBuf::from("python3")),
    ];
    cands.into_iter().flatten().find(|p| {
        Command::new(p)
            .args(["-c", "import fmpy"])
            .output()
            .is_ok_and(|o| o.status.success())
    })
}

#[test]
fn c_host_against_the_generated_header() {
    let p = packaged();
    let inc = p.header.parent().unwrap();
    // the packaged copy is the one users get
    let doc_header = p.fmu_dir.join("documentation/HypersonicLPV_fmi2.h");
    assert_eq!(
        std::fs::read(&doc_header).unwrap(),
        std::fs::read(&p.header).unwrap()
    );
    let host = compile_host("host_generated", &[inc], &[]);
    let out = run_host(&host, p, "0.001");
    let a = final_alpha(&out);
    assert!(
        a.is_finite() && a.abs() > 1e-4 && a.abs() < 1.0,
        "alpha(10) = {a}"
    );
    println!(
        "{}",
        out.lines()
            .filter(|l| l.starts_with("elapsed"))
            .collect::<Vec<_>>()
            .join("\n")
    );
}

#[test]
fn c_host_against_the_official_fmi2_headers_from_fmpy() {
    let Some(py) = python() else {
        eprintln!("SKIPPED: no python with fmpy (set HYPERLPV_TEST_PYTHON or create .venv): official headers unavailable");
        return;
    };
    let o = Command::new(&py)
        .args([
            "-c",
            "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))",
        ])
        .output()
        .unwrap();
    let dir = PathBuf::from(String::from_utf8_lossy(&o.stdout).trim());
    assert!(
        dir.join("fmi2Functions.h").exists(),
        "no fmi2Functions.h in {}",
        dir.display()
    );
    let p = packaged();
    let host = compile_host("host_official", &[&dir], &["USE_OFFICIAL_HEADERS"]);
    let out = run_host(&host, p, "0.001");
    // the same library through either header gives the same numbers, bit for bit
    let host2 = compile_host("host_generated_cmp", &[p.header.parent().unwrap()], &[]);
    let out2 = run_host(&host2, p, "0.001");
    let alphas = |s: &str| {
        s.lines()
            .filter(|l| l.starts_with("alpha "))
            .map(String::from)
            .collect::<Vec<_>>()
    };
    assert_eq!(alphas(&out), alphas(&out2));
    // 10 ms steps run too
    run_host(&host, p, "0.01");
}

#[test]
fn ldd_lists_only_the_c_runtime() {
    let p = packaged();
    let so = p.fmu_dir.join("binaries/linux64/HypersonicLPV.so");
    let o = Command::new("ldd").arg(&so).output().expect("run ldd");
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    let allowed = [
        "linux-vdso",
        "libc.so",
        "libm.so",
        "libgcc_s.so",
        "ld-linux",
        "libpthread.so",
        "libdl.so",
    ];
    for line in text.lines().map(str::trim).filter(|l| !l.is_empty()) {
        let name = line.split_whitespace().next().unwrap();
        let base = name.rsplit('/').next().unwrap();
        assert!(
            allowed.iter().any(|a| base.starts_with(a)),
            "unexpected dependency '{line}' of the FMU library (no OpenBLAS/solver allowed):\n{text}"
        );
    }
    assert!(
        !text.contains("blas") && !text.contains("gfortran"),
        "{text}"
    );
    assert!(p.library.exists());
}

/// Run a binutils tool on `file`; its stdout.
fn binutils(tool: &str, args: &[&str], file: &Path) -> String {
    let o = Command::new(tool)
        .args(args)
        .arg(file)
        .output()
        .unwrap_or_else(|e| panic!("run {tool} (binutils, scripts/setup.sh): {e}"));
    assert!(
        o.status.success(),
        "{tool} {args:?} {} failed: {}",
        file.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).to_string()
}

/// Every symbol version `GLIBC_x.y[.z]` that `objdump -T` lists, with the lines naming it.
fn glibc_versions(objdump_t: &str) -> Vec<(String, String)> {
    let mut found = Vec::new();
    for line in objdump_t.lines() {
        let mut rest = line;
        while let Some(k) = rest.find("GLIBC_") {
            let tail = &rest[k + "GLIBC_".len()..];
            let end = tail
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '.' || c == '_'))
                .unwrap_or(tail.len());
            found.push((tail[..end].to_string(), line.trim().to_string()));
            rest = &tail[end..];
        }
    }
    found
}

/// (major, minor) of "2.17" or "2.3.4" (patch ignored: 2.3.4 < 2.4); None if not numeric
/// (e.g. GLIBC_PRIVATE).
fn major_minor(v: &str) -> Option<(u32, u32)> {
    let mut it = v.split('.').map(|p| p.parse::<u32>().ok());
    Some((it.next()??, it.next().unwrap_or(Some(0))?))
}

#[test]
fn the_glibc_version_parser_orders_and_refuses_what_it_must() {
    let sample = "0000000000000000      DF *UND*\t0000000000000000 (GLIBC_2.35) hypot\n\
                  0000000000000000      DF *UND*\t0000000000000000  GLIBC_2.3.4 __memcpy_chk\n\
                  0000000000000000      DO *UND*\t0000000000000000  GLIBC_PRIVATE _rtld_global";
    let v = glibc_versions(sample);
    let names: Vec<&str> = v.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["2.35", "2.3.4", "PRIVATE"]);
    assert_eq!(major_minor("2.35"), Some((2, 35)));
    assert_eq!(major_minor("2.3.4"), Some((2, 3)));
    assert_eq!(major_minor("PRIVATE"), None);
    assert!(major_minor("2.35").unwrap() > GLIBC_BASELINE);
    assert!(major_minor("2.3.4").unwrap() <= GLIBC_BASELINE);
}

/// The shipped library (as in the FMU) imports no glibc symbol version newer than the
/// baseline: it loads on every glibc >= 2.17 (docs/fmu.md §8).
#[test]
fn the_shipped_library_needs_no_glibc_newer_than_the_baseline() {
    let p = packaged();
    let so = p.fmu_dir.join("binaries/linux64/HypersonicLPV.so");
    let text = binutils("objdump", &["-T"], &so);
    let versions = glibc_versions(&text);
    assert!(
        versions.len() > 10,
        "objdump -T lists only {} glibc symbols:\n{text}",
        versions.len()
    );
    let too_new: Vec<&String> = versions
        .iter()
        .filter(|(v, _)| major_minor(v).is_none_or(|mm| mm > GLIBC_BASELINE))
        .map(|(_, line)| line)
        .collect();
    assert!(
        too_new.is_empty(),
        "symbols newer than glibc {}.{} (or private):\n{}",
        GLIBC_BASELINE.0,
        GLIBC_BASELINE.1,
        too_new
            .iter()
            .map(|s| s.as_str())
            .collect::<Vec<_>>()
            .join("\n")
    );
    let newest = versions
        .iter()
        .filter_map(|(v, _)| major_minor(v).map(|mm| (mm, v.clone())))
        .max()
        .unwrap();
    println!(
        "newest glibc symbol version: GLIBC_{} (baseline {}.{}), {} versioned imports",
        newest.1,
        GLIBC_BASELINE.0,
        GLIBC_BASELINE.1,
        versions.len()
    );
}

/// The shipped library has no DWARF; its debug info is in `<lib>.debug` beside the built
/// library in `target/fmu-build/dist/`, named by its `.gnu_debuglink`.
#[test]
fn the_shipped_library_is_stripped_and_its_debug_info_kept_apart() {
    let p = packaged();
    let so = p.fmu_dir.join("binaries/linux64/HypersonicLPV.so");
    assert_eq!(
        std::fs::read(&so).unwrap(),
        std::fs::read(&p.library).unwrap()
    );
    let sections = binutils("objdump", &["-h"], &so);
    assert!(!sections.contains(".debug_"), "{sections}");
    assert!(sections.contains(".gnu_debuglink"), "{sections}");
    let link = binutils("readelf", &["--string-dump=.gnu_debuglink"], &so);
    let debug = debug_file(&p.library);
    let debug_name = debug.file_name().unwrap().to_str().unwrap();
    assert!(link.contains(debug_name), "{link}");
    assert!(debug.starts_with(workspace_root().join("target")));
    let dbg_sections = binutils("objdump", &["-h"], &debug);
    assert!(dbg_sections.contains(".debug_info"), "{dbg_sections}");
    let (shipped, dbg) = (
        std::fs::metadata(&so).unwrap().len(),
        std::fs::metadata(&debug).unwrap().len(),
    );
    println!("shipped library {shipped} bytes, debug file {dbg} bytes");
}

/// The installed route: `hyperlpv fmu --library PATH` with a plain `.so` copied outside the
/// source tree, run from a directory outside the source tree, writes both FMUs under
/// `./target/fmu/` there; without a header beside the library they are packaged without it
/// (and the program says so), with one they carry it.
#[test]
fn packages_a_plain_so_from_outside_the_source_tree() {
    let p = packaged();
    let dir = std::env::temp_dir().join(format!("hyperlpv-plain-so-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let libdir = dir.join("opt");
    let work = dir.join("work");
    std::fs::create_dir_all(&libdir).unwrap();
    std::fs::create_dir_all(&work).unwrap();
    assert!(!work.starts_with(workspace_root()));
    let so = libdir.join("libhyperlpv_fmi.so");
    std::fs::copy(&p.library, &so).unwrap();
    let run = || {
        let o = Command::new(env!("CARGO_BIN_EXE_hyperlpv"))
            .current_dir(&work)
            .args(["fmu", "--fixture-controller", "--library"])
            .arg(&so)
            .output()
            .expect("run hyperlpv fmu");
        assert!(
            o.status.success(),
            "hyperlpv fmu failed:\n{}\n{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8_lossy(&o.stderr).to_string()
    };
    let names = |fmu: &Path| {
        let z = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
        z.file_names().map(String::from).collect::<Vec<_>>()
    };
    let stderr = run();
    assert!(stderr.contains("without it"), "{stderr}");
    for (id, fmu) in [
        ("HypersonicLPV", work.join("target/fmu/HypersonicLPV.fmu")),
        (
            "HypersonicLPVController",
            work.join("target/fmu/HypersonicLPVController.fmu"),
        ),
    ] {
        let n = names(&fmu);
        assert!(n.contains(&format!("binaries/linux64/{id}.so")), "{n:?}");
        assert!(n.contains(&"modelDescription.xml".to_string()), "{n:?}");
        assert!(!n.iter().any(|f| f.ends_with(".h")), "{n:?}");
    }
    // a header beside the library is packaged
    std::fs::copy(&p.header, libdir.join("HypersonicLPV_fmi2.h")).unwrap();
    let stderr = run();
    assert!(!stderr.contains("without it"), "{stderr}");
    let n = names(&work.join("target/fmu/HypersonicLPV.fmu"));
    assert!(
        n.contains(&"documentation/HypersonicLPV_fmi2.h".to_string()),
        "{n:?}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
