//! `harness run <scenario.json>`: one co-simulation from a scenario file, with the study's
//! metrics (the format and the output: `cosim::run`).

use cosim::run::{default_out_dir, Options};
use std::path::PathBuf;
use std::process::ExitCode;

/// Command-line arguments of `harness run`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scenario JSON file, or an SSP package (.ssp, as `harness ssp export` writes).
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
    /// .ssp only: step with this coupling instead of the package's (jacobi: what libcosim
    /// and ecos do; gauss-seidel needs the package's order).
    #[arg(long, value_name = "SCHEME")]
    pub coupling: Option<String>,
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
    let is_ssp = args.scenario.extension().is_some_and(|e| e == "ssp");
    let result = if is_ssp {
        run_ssp(&args, &opts)
    } else if args.coupling.is_some() {
        Err(cosim::RunError::Load(
            "--coupling is for .ssp packages; a scenario file sets its own `coupling`".into(),
        ))
    } else {
        study::run::run_scenario(&args.scenario, &opts)
    };
    match result {
        Ok(o) => ExitCode::from(o.exit_code()),
        Err(e) => {
            eprintln!("harness run: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

/// Unpack, check and run an SSP package with the study's observers.
fn run_ssp(args: &Args, opts: &Options) -> Result<cosim::run::RunOutcome, cosim::RunError> {
    let pkg = ssp::SspPackage::open(&args.scenario)?;
    let mut sc = pkg.scenario()?;
    match args.coupling.as_deref() {
        None => {}
        Some("jacobi") => sc.scenario.coupling.scheme = cosim::Scheme::Jacobi,
        Some("gauss-seidel") if sc.scenario.coupling.order.is_some() => {
            sc.scenario.coupling.scheme = cosim::Scheme::GaussSeidel
        }
        Some(o) => {
            return Err(cosim::RunError::Load(format!(
                "--coupling {o}: use jacobi, or gauss-seidel for a package with an order"
            )))
        }
    }
    let sc = cosim::run::apply_stop_time(sc, opts.stop_time)?;
    cosim::out_dir::check_replaceable(&opts.out_dir)?;
    let slaves = cosim::run::load_fmus(&sc)?;
    // `pkg` (the unpacked FMUs) lives until the run is over.
    let r = study::run::run_loaded(&sc, slaves, opts);
    drop(pkg);
    r
}
