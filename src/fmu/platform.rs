//! Everything of the packager that depends on the platform the FMU library is built for, in
//! one module (docs/fmu.md §8): the library's file name and the FMU's `binaries/` folder, and
//! the developer build of a boundary cdylib, which on Linux is
//!
//! 1. `cargo zigbuild --release -p <package> --target x86_64-unknown-linux-gnu.2.17` in its own
//!    target directory (`target/fmu-build`): zig links against glibc 2.17 stubs, so the
//!    library loads on every glibc >= 2.17 (RHEL 7 and later); cargo-zigbuild and the zig of the
//!    `ziglang` wheel are pinned in requirements.txt and installed into `.venv` by
//!    scripts/setup.sh (nothing is downloaded at build time);
//! 2. `objcopy`: the debug info goes to `<lib>.debug` and the shipped copy is stripped, with a
//!    `.gnu_debuglink` to that file; both, with the cbindgen header, land in
//!    `target/fmu-build/dist/`.
//!
//! There is deliberately no fallback to a plain `cargo build`: its library would need the
//! glibc of the build machine. A library built another way can still be packaged, explicitly,
//! with `hyperlpv fmu --library`.
//!
//! On other hosts the names below are those of that platform's FMI 2.0 binaries folder, and the
//! build says it is not available there (Windows and macOS binaries cannot be built on this
//! project's Linux machines: no Rust standard library for those targets is installed).

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Command;

use super::package::Library;
use crate::error::{Error, Result};

/// The FMI 2.0 `binaries/` subfolder of this platform (FMI 2.0 standard §2.3; its names are
/// those of 64-bit x86).
#[cfg(target_os = "windows")]
pub const FMI2_PLATFORM: &str = "win64";
/// The FMI 2.0 `binaries/` subfolder of this platform (FMI 2.0 standard §2.3; its names are
/// those of 64-bit x86).
#[cfg(target_os = "macos")]
pub const FMI2_PLATFORM: &str = "darwin64";
/// The FMI 2.0 `binaries/` subfolder of this platform (FMI 2.0 standard §2.3; its names are
/// those of 64-bit x86).
#[cfg(not(any(target_os = "windows", target_os = "macos")))]
pub const FMI2_PLATFORM: &str = "linux64";

/// The FMI 3.0 `binaries/` subfolder of this platform (FMI 3.0 standard §2.5.1.1:
/// `<architecture>-<operating system>`).
#[cfg(target_os = "windows")]
pub const FMI3_PLATFORM: &str = "x86_64-windows";
/// The FMI 3.0 `binaries/` subfolder of this platform (FMI 3.0 standard §2.5.1.1).
#[cfg(target_os = "macos")]
pub const FMI3_PLATFORM: &str = "x86_64-darwin";
/// The FMI 3.0 `binaries/` subfolder of this platform (FMI 3.0 standard §2.5.1.1).
#[cfg(not(any(target_os = "windows", target_os = "macos")))]
pub const FMI3_PLATFORM: &str = "x86_64-linux";

/// File name extension of a shared library here, without the dot.
#[cfg(target_os = "windows")]
pub const SHARED_LIBRARY_EXTENSION: &str = "dll";
/// File name extension of a shared library here, without the dot.
#[cfg(target_os = "macos")]
pub const SHARED_LIBRARY_EXTENSION: &str = "dylib";
/// File name extension of a shared library here, without the dot.
#[cfg(not(any(target_os = "windows", target_os = "macos")))]
pub const SHARED_LIBRARY_EXTENSION: &str = "so";

/// File name of the FMI 2.0 library as cargo builds it.
#[cfg(target_os = "windows")]
pub const LIBRARY_FILE: &str = "hyperlpv_fmi.dll";
/// File name of the FMI 2.0 library as cargo builds it.
#[cfg(target_os = "macos")]
pub const LIBRARY_FILE: &str = "libhyperlpv_fmi.dylib";
/// File name of the FMI 2.0 library as cargo builds it.
#[cfg(not(any(target_os = "windows", target_os = "macos")))]
pub const LIBRARY_FILE: &str = "libhyperlpv_fmi.so";

/// The oldest glibc the shipped Linux library loads with (the zig target's glibc version);
/// `tests/fmu_c_host.rs` reads `objdump -T` of the shipped library against it.
pub const GLIBC_BASELINE: (u32, u32) = (2, 17);

/// The target given to `cargo zigbuild`: x86-64 Linux, linked against [`GLIBC_BASELINE`].
pub const ZIG_TARGET: &str = "x86_64-unknown-linux-gnu.2.17";

/// The rustc target triple of [`ZIG_TARGET`] (cargo's output folder under the target dir).
pub const RUST_TARGET: &str = "x86_64-unknown-linux-gnu";

/// One boundary cdylib of the workspace: the FMI 2.0 one ([`FMI2_CDYLIB`]); an FMI 3.0 one is
/// described the same way and built by the same [`build_cdylib`].
#[derive(Debug, Clone, Copy)]
pub struct Cdylib {
    /// The workspace package (`cargo -p`).
    pub package: &'static str,
    /// The library's file name as cargo writes it ([`LIBRARY_FILE`] for FMI 2.0).
    pub file: &'static str,
    /// The cbindgen header its build script writes into its `OUT_DIR`.
    pub header: &'static str,
    /// Further headers the same build script writes beside it (copied along when present).
    pub other_headers: &'static [&'static str],
}

/// The FMI 2.0 boundary `fmi/` (`hyperlpv-fmi`).
pub const FMI2_CDYLIB: Cdylib = Cdylib {
    package: "hyperlpv-fmi",
    file: LIBRARY_FILE,
    header: "HypersonicLPV_fmi2.h",
    other_headers: &["HypersonicLPV_fmi3.h"],
};

fn io_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    }
}

/// The target directory of the developer build (its own: no feature unification with the
/// program's build, which links the SDP solver).
pub fn build_dir(root: &Path) -> PathBuf {
    root.join("target").join("fmu-build")
}

/// Where the shipped (stripped) libraries, their debug files and headers are put.
pub fn dist_dir(root: &Path) -> PathBuf {
    build_dir(root).join("dist")
}

/// The separate debug-info file kept for the shipped library `lib` (`<lib>.debug`).
pub fn debug_file(lib: &Path) -> PathBuf {
    let mut name = lib.file_name().unwrap_or_default().to_os_string();
    name.push(".debug");
    lib.with_file_name(name)
}

/// `cargo-zigbuild`: the project's `.venv/bin/` first (scripts/setup.sh installs the pinned
/// one there), then each folder of `path` (the `PATH` variable).
pub fn find_zigbuild(root: &Path, path: Option<&OsStr>) -> Option<PathBuf> {
    let venv = root.join(".venv").join("bin").join("cargo-zigbuild");
    std::iter::once(venv)
        .chain(
            path.map(|p| std::env::split_paths(p).collect::<Vec<_>>())
                .unwrap_or_default()
                .into_iter()
                .map(|d| d.join("cargo-zigbuild")),
        )
        .find(|p| p.is_file())
}

/// The error when cargo-zigbuild is missing: what to install, and the explicit alternative.
pub fn zigbuild_missing(root: &Path) -> Error {
    Error::invalid(
        "fmu build",
        format!(
            "cargo-zigbuild not found (looked in {} and PATH): it builds the FMU library against \
             glibc {}.{}; run scripts/setup.sh (it installs the pinned cargo-zigbuild and ziglang \
             of requirements.txt into .venv), or pass --library PATH to package a library built \
             elsewhere",
            root.join(".venv").join("bin").display(),
            GLIBC_BASELINE.0,
            GLIBC_BASELINE.1
        ),
    )
}

/// Developer route: build `lib` with zig against the glibc baseline, then ship it stripped
/// with its debug info kept apart; returns the shipped library (in [`dist_dir`]) and its
/// header.
#[cfg(target_os = "linux")]
pub fn build_cdylib(root: &Path, lib: &Cdylib) -> Result<Library> {
    let zigbuild = find_zigbuild(root, std::env::var_os("PATH").as_deref())
        .ok_or_else(|| zigbuild_missing(root))?;
    let target = build_dir(root);
    eprintln!(
        "hyperlpv fmu: building the FMU library ({} zigbuild --release -p {} --target {ZIG_TARGET} --target-dir {})",
        zigbuild.display(),
        lib.package,
        target.display()
    );
    let mut cmd = Command::new(&zigbuild);
    cmd.current_dir(root)
        .args([
            "zigbuild",
            "--release",
            "-p",
            lib.package,
            "--target",
            ZIG_TARGET,
        ])
        .arg("--target-dir")
        .arg(&target)
        .env_remove("CARGO_TARGET_DIR");
    // the zig of the ziglang wheel is run by that venv's python (`python -m ziglang`)
    let python = zigbuild.with_file_name("python");
    if python.is_file() && std::env::var_os("CARGO_ZIGBUILD_PYTHON_PATH").is_none() {
        cmd.env("CARGO_ZIGBUILD_PYTHON_PATH", &python);
    }
    let status = cmd.status().map_err(|e| io_err(&zigbuild, e))?;
    if !status.success() {
        return Err(Error::invalid(
            "fmu build",
            format!(
                "cargo zigbuild of {} failed: {status} (its output is above)",
                lib.package
            ),
        ));
    }
    let profile = target.join(RUST_TARGET).join("release");
    let built = profile.join(lib.file);
    if !built.is_file() {
        return Err(io_err(&built, "library not produced"));
    }
    let header = cargo_header(&profile, lib).ok_or_else(|| {
        io_err(
            &profile.join("build"),
            format!(
                "no cbindgen header {} found (build of {})",
                lib.header, lib.package
            ),
        )
    })?;
    let dist = dist_dir(root);
    std::fs::create_dir_all(&dist).map_err(|e| io_err(&dist, e))?;
    let shipped = dist.join(lib.file);
    strip_to(&built, &shipped)?;
    let hdr = dist.join(lib.header);
    copy_atomically(&header, &hdr)?;
    for other in lib.other_headers {
        let from = header.with_file_name(other);
        if from.is_file() {
            copy_atomically(&from, &dist.join(other))?;
        }
    }
    Ok(Library {
        path: shipped,
        header: Some(hdr),
    })
}

/// Copy `from` to `to` through a temporary file and a rename.
#[cfg(target_os = "linux")]
fn copy_atomically(from: &Path, to: &Path) -> Result<()> {
    let tmp = partial(to);
    std::fs::copy(from, &tmp).map_err(|e| io_err(&tmp, e))?;
    std::fs::rename(&tmp, to).map_err(|e| io_err(to, e))
}

/// Developer route: not available on this platform (the FMU library is built on Linux).
#[cfg(not(target_os = "linux"))]
pub fn build_cdylib(_root: &Path, lib: &Cdylib) -> Result<Library> {
    Err(Error::invalid(
        "fmu build",
        format!(
            "building {} is implemented for Linux only (docs/fmu.md §8): pass --library PATH",
            lib.package
        ),
    ))
}

/// A temporary name beside `path`, unique to this process and thread (renamed into place:
/// concurrent builds by several test processes, or by the parallel tests of one process, never
/// expose a half-written file nor write into each other's).
fn partial(path: &Path) -> PathBuf {
    let thread: String = format!("{:?}", std::thread::current().id())
        .chars()
        .filter(char::is_ascii_digit)
        .collect();
    let mut name = std::ffi::OsString::from(".");
    name.push(path.file_name().unwrap_or_default());
    name.push(format!(".{}-{thread}.partial", std::process::id()));
    path.with_file_name(name)
}

/// Run objcopy with `args`, naming objcopy in the error when it is missing or fails.
fn objcopy(args: &[&OsStr]) -> Result<()> {
    let o = Command::new("objcopy").args(args).output().map_err(|e| {
        io_err(
            Path::new("objcopy"),
            format!("{e} (objcopy is in binutils: scripts/setup.sh installs it)"),
        )
    })?;
    if !o.status.success() {
        return Err(io_err(
            Path::new("objcopy"),
            format!(
                "objcopy {:?} failed: {}",
                args,
                String::from_utf8_lossy(&o.stderr).trim()
            ),
        ));
    }
    Ok(())
}

/// Write `built` stripped to `shipped`, its debug info to [`debug_file`]`(shipped)`, and link
/// the two with `.gnu_debuglink` (GDB finds the debug file beside the library or in
/// `/usr/lib/debug`).
pub fn strip_to(built: &Path, shipped: &Path) -> Result<()> {
    let debug = debug_file(shipped);
    let tmp = partial(&debug);
    objcopy(&[
        "--only-keep-debug".as_ref(),
        built.as_os_str(),
        tmp.as_os_str(),
    ])?;
    std::fs::rename(&tmp, &debug).map_err(|e| io_err(&debug, e))?;
    let tmp = partial(shipped);
    let link = {
        let mut a = std::ffi::OsString::from("--add-gnu-debuglink=");
        a.push(&debug);
        a
    };
    objcopy(&[
        "--strip-unneeded".as_ref(),
        link.as_os_str(),
        built.as_os_str(),
        tmp.as_os_str(),
    ])?;
    std::fs::rename(&tmp, shipped).map_err(|e| io_err(shipped, e))?;
    Ok(())
}

/// The newest header `lib.header` under `<profile>/build/<package>-*/out/` (cargo's layout).
pub fn cargo_header(profile_dir: &Path, lib: &Cdylib) -> Option<PathBuf> {
    let prefix = format!("{}-", lib.package);
    let mut best: Option<(std::time::SystemTime, PathBuf)> = None;
    for e in std::fs::read_dir(profile_dir.join("build")).ok()?.flatten() {
        if !e.file_name().to_string_lossy().starts_with(&prefix) {
            continue;
        }
        let h = e.path().join("out").join(lib.header);
        if let Ok(m) = std::fs::metadata(&h).and_then(|m| m.modified()) {
            if best.as_ref().is_none_or(|(t, _)| m > *t) {
                best = Some((m, h));
            }
        }
    }
    best.map(|(_, p)| p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zigbuild_is_looked_up_in_the_venv_then_path_and_its_absence_explained() {
        let dir = std::env::temp_dir().join(format!("hyperlpv-zigbuild-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let (root, other) = (dir.join("root"), dir.join("bin"));
        std::fs::create_dir_all(root.join(".venv/bin")).unwrap();
        std::fs::create_dir_all(&other).unwrap();
        assert_eq!(find_zigbuild(&root, None), None);
        assert_eq!(find_zigbuild(&root, Some(other.as_os_str())), None);
        std::fs::write(other.join("cargo-zigbuild"), b"").unwrap();
        assert_eq!(
            find_zigbuild(&root, Some(other.as_os_str())),
            Some(other.join("cargo-zigbuild"))
        );
        std::fs::write(root.join(".venv/bin/cargo-zigbuild"), b"").unwrap();
        assert_eq!(
            find_zigbuild(&root, Some(other.as_os_str())),
            Some(root.join(".venv/bin/cargo-zigbuild"))
        );
        let e = zigbuild_missing(&root).to_string();
        assert!(
            e.contains("cargo-zigbuild not found")
                && e.contains("scripts/setup.sh")
                && e.contains("--library")
                && e.contains("2.17"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_zig_target_names_the_baseline() {
        let (maj, min) = GLIBC_BASELINE;
        assert_eq!(ZIG_TARGET, format!("{RUST_TARGET}.{maj}.{min}"));
        assert_eq!(
            debug_file(Path::new("a/libx.so")),
            PathBuf::from("a/libx.so.debug")
        );
        assert!(FMI2_CDYLIB.file.ends_with(SHARED_LIBRARY_EXTENSION));
    }
}
