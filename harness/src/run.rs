//! `harness run <scenario.json>`: one co-simulation from a scenario file, with the study's
//! metrics (the format and the output: `cosim::run`).

use cosim::run::{default_out_dir, Options};
use std::path::PathBuf;
use std::process::ExitCode;

/// Command-line arguments of `harness run`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scenario JSON file.
    pub scenario: PathBuf,
    /// Output directory [default: out/<scenario file stem>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Stop at this time instead of the scenario's stop_time (s), for a quick look.
    // Negative numbers reach the range check, which names the value.
    #[arg(long, allow_negative_numbers = true)]
    pub stop_time: Option<f64>,
    /// No progress bar, no FMU log echo, no messages except errors.
    #[arg(long, short)]
    pub quiet: bool,
    /// What the FMUs log (the categories enabled with fmi2SetDebugLogging) and what is
    /// echoed on stderr (the first 5 messages per FMU, then a count): off, error,
    /// warning, info, all.
    #[arg(long, value_name = "LEVEL", default_value = "warning")]
    pub fmu_log: cosim::fmi2::logging::LogLevel,
    /// Fail the run with exit code 4 if any FMU returns fmi2Warning (the results are
    /// still written).
    #[arg(long)]
    pub strict: bool,
}

/// Entry point of `harness run`; the exit codes are `cosim::error`'s.
pub fn main(args: Args) -> ExitCode {
    cosim::fmi2::logging::install(!args.quiet);
    cosim::fmi2::logging::set_level(args.fmu_log);
    let opts = Options {
        out_dir: args
            .out
            .clone()
            .unwrap_or_else(|| default_out_dir(&args.scenario)),
        progress: !args.quiet,
        verbose: !args.quiet,
        stop_time: args.stop_time,
        strict: args.strict,
        extra_files: Vec::new(),
    };
    match study::run::run_scenario(&args.scenario, &opts) {
        Ok(o) => ExitCode::from(o.exit_code()),
        Err(e) => {
            eprintln!("harness run: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
