//! `hyperlpv` command-line interface: one subcommand per job, each in `src/cli/`.

use clap::{Parser, Subcommand};

use hyperlpv::cli;

#[derive(Parser)]
#[command(name = "hyperlpv", version = concat!(env!("CARGO_PKG_VERSION"), " (", env!("HYPERLPV_GIT_REV"), ")"),
          about = "LPV modeling, gain-scheduled H-infinity synthesis and FMI 2.0 export")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the default model: Table 2 check, rigid-body poles, generalized-plant dimensions.
    Model(cli::model::ModelArgs),
    /// Synthesize and certify the gain-scheduled LPV H-infinity controller.
    Synth(cli::synth::SynthArgs),
    /// Build the FMUs (closed loop and controller only).
    Fmu(cli::fmu::FmuArgs),
    /// Robustness numbers of a controller: certified gamma, frozen norms, mu, modes.
    Analyze(cli::analyze::AnalyzeArgs),
    /// The paper-reproduction report: seed Figs. 4, 6-9 and the summary tables.
    Report(cli::report::ReportArgs),
}

fn main() {
    // Bit-reproducible synthesis: OpenBLAS must run single-threaded. Set before any BLAS call.
    // SAFETY: no other thread exists yet.
    unsafe { std::env::set_var("OPENBLAS_NUM_THREADS", "1") };
    let args = Cli::parse();
    let result = match args.command {
        Command::Model(a) => cli::model::run(a),
        Command::Synth(a) => cli::synth::run(a),
        Command::Fmu(a) => cli::fmu::run(a),
        Command::Analyze(a) => cli::analyze::run(a),
        Command::Report(a) => cli::report::run(a),
    };
    if let Err(e) = result {
        eprintln!("hyperlpv: error: {e}");
        std::process::exit(1);
    }
}
