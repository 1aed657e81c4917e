//! `hyperlpv fmu`: package the FMI 2.0 co-simulation FMUs (one per model of
//! `hyperlpv::fmu::models::MODELS`: `HypersonicLPV.fmu`, the closed loop, at `--out`, default
//! `./target/fmu/HypersonicLPV.fmu`, and `HypersonicLPVController.fmu` beside it). The work
//! is in [`crate::fmu::package`]; this file parses the arguments and prints.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::{note, CliResult};
use crate::error::{Error, Result};
use crate::fmu::{cross_check, package};
use crate::sim::fixture;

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
    /// Output path of the closed-loop FMU (default ./target/fmu/HypersonicLPV.fmu); the
    /// controller-only FMU is written beside it.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// TESTS ONLY: package the hand-built test fixture controller (NOT synthesized, no
    /// certificate; the documentation says so).
    #[arg(long, conflicts_with = "controller")]
    pub fixture_controller: bool,
    /// The FMU shared library (libhyperlpv_fmi.so) to package. Default: an installed one
    /// beside this program or in ../lib/, else built with cargo in the source tree.
    #[arg(long)]
    pub library: Option<PathBuf>,
    /// Also write the fmi-cross-check files of each FMU under DIR
    /// (fmus/2.0/cs/linux64/hyperlpv/VERSION/MODEL/: MODEL.fmu, MODEL_in.csv, MODEL_ref.csv,
    /// MODEL_ref.opt, README.md).
    #[arg(long, value_name = "DIR")]
    pub cross_check: Option<PathBuf>,
}

/// Synthesize and certify the controller (as `hyperlpv synth` does), keep a copy as
/// `controller.json` beside the output FMU, and return its bytes.
fn synthesize(out: &Path, config: Option<&Path>) -> Result<Vec<u8>> {
    let setup = crate::design::load_setup(config)?;
    let outcome = crate::design::run_design(&setup, &mut super::progress_log(false))?;
    note(format_args!(
        "{}",
        crate::design::summary(&outcome).trim_end()
    ));
    let mut text = outcome.file.to_json();
    text.push('\n');
    let copy = out.with_file_name("controller.json");
    crate::files::write_atomically(&copy, &text)?;
    note(format_args!(
        "hyperlpv fmu: synthesized controller written to {}",
        copy.display()
    ));
    Ok(text.into_bytes())
}

/// Run `hyperlpv fmu`.
pub fn run(args: FmuArgs, out: &mut dyn Write) -> CliResult {
    let fmu_out = args.out.unwrap_or_else(package::default_out);
    let bytes = if args.fixture_controller {
        note(format_args!(
            "hyperlpv fmu: packaging the TEST FIXTURE controller (not synthesized)"
        ));
        fixture::fixture_controller().to_json().into_bytes()
    } else if let Some(p) = &args.controller {
        std::fs::read(p).map_err(|e| Error::Io {
            path: p.display().to_string(),
            reason: e.to_string(),
        })?
    } else {
        synthesize(&fmu_out, args.config.as_deref())?
    };
    // refuse early what fmi2Instantiate would refuse
    package::check_controller(&bytes)?;
    let library = package::locate_library(args.library.as_deref())?;
    if library.header.is_none() {
        note(format_args!(
            "hyperlpv fmu: note: no C header {} found beside {}: the FMUs are packaged without it",
            package::HEADER_FILE,
            library.path.display()
        ));
    }
    let written = package::package_all(&fmu_out, &bytes, &library, &package::generation_info())?;
    for p in &written {
        writeln!(out, "wrote {}", p.display())?;
    }
    if let Some(dir) = &args.cross_check {
        let fmus: Vec<_> = package::outputs(&fmu_out)
            .into_iter()
            .filter(|(_, p)| written.contains(p))
            .collect();
        let dirs = cross_check::write_tree(
            dir,
            &cross_check::Layout::FMI2,
            &fmus,
            &bytes,
            &cross_check::Experiment::default(),
        )?;
        for d in dirs {
            writeln!(out, "wrote cross-check files in {}", d.display())?;
        }
    }
    Ok(())
}
