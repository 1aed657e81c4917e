//! Build script: records the commit the binary was built from (printed by `hyperlpv --version`
//! and written into the controller files and FMU documentation for traceability).
use std::process::Command;

fn main() {
    let rev = Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".to_string());
    println!("cargo:rustc-env=HYPERLPV_GIT_REV={rev}");
    // HEAD where git keeps it (in a `git worktree`, `.git` is a file and HEAD lives in the main
    // repository; a missing path would make cargo rebuild this crate every time)
    let head = Command::new("git")
        .args(["rev-parse", "--path-format=absolute", "--git-path", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .filter(|p| std::path::Path::new(p).is_file());
    if let Some(head) = head {
        println!("cargo:rerun-if-changed={head}");
    }
    println!("cargo:rerun-if-changed=build.rs");
}
