//! The binary's output path (docs/README.md "Command-line conventions"): a reader that closes
//! the pipe ends the program quietly with status 0; any other write error (a full disk) is an
//! error with status 1 and a message, never a panic.

use std::process::{Command, Stdio};

fn hyperlpv() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hyperlpv"))
}

/// Run with standard output a pipe whose read end is closed right after the start (long
/// before the program has computed anything to print), so its writes get EPIPE. Should the
/// program ever write first, the write lands in the pipe buffer and the assertions still hold.
fn run_into_closed_pipe(args: &[&str]) -> std::process::Output {
    let mut child = hyperlpv()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs hyperlpv");
    drop(child.stdout.take());
    child.wait_with_output().expect("hyperlpv ends")
}

fn run_into_dev_full(args: &[&str]) -> std::process::Output {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .expect("/dev/full exists");
    hyperlpv()
        .args(args)
        .stdout(full)
        .stderr(Stdio::piped())
        .output()
        .expect("runs hyperlpv")
}

#[test]
fn a_closed_pipe_ends_quietly_with_status_0() {
    for args in [&["model", "--json"][..], &["model"][..]] {
        let o = run_into_closed_pipe(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?}: nothing on stderr, got {err}");
    }
}

#[test]
fn a_full_disk_is_an_error_with_status_1_and_no_panic() {
    for args in [&["model", "--json"][..], &["model"][..]] {
        let o = run_into_dev_full(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("hyperlpv: error: cannot write to standard output")
                && err.contains("No space left"),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn every_subcommand_reports_through_the_same_writer() {
    // fmu with the fixture controller writes its "wrote ..." lines through the writer too:
    // into /dev/full it fails cleanly after packaging (status 1, the write error named).
    let dir = std::env::temp_dir().join(format!("hyperlpv-cli-output-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fmu = dir.join("HypersonicLPV.fmu");
    let o = run_into_dev_full(&[
        "fmu",
        "--fixture-controller",
        "--out",
        fmu.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("cannot write to standard output"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        fmu.is_file(),
        "the FMU itself was written before the report"
    );
    let o = run_into_closed_pipe(&[
        "fmu",
        "--fixture-controller",
        "--out",
        fmu.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
