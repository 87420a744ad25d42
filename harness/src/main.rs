//! `harness`: the command line of the co-simulation master and the project's tools. Each
//! subcommand is one call into a library: `cosim` (run), `ssp` (ssp export, run FILE.ssp), `study` (package, rig, train,
//! reproduce, bench), `crosscheck`, `sweep` (sweep, tune, sweep-bench; run by `study`'s
//! runner so every point gets the study's metrics).

use clap::{Parser, Subcommand};
mod run;
mod ssp;

use std::process::ExitCode;
use study::{bench, package, reproduce, rig, train};

#[derive(Parser)]
#[command(
    name = "harness",
    version,
    about = "FMI 2.0 co-simulation master for the MRD-AAS study"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Build the FMUs (release cdylibs, glibc 2.17) and write target/fmu/<modelIdentifier>.fmu.
    Package(package::Args),
    /// Run a co-simulation described by a scenario JSON file or an SSP package (.ssp).
    Run(run::Args),
    /// SSP 1.0 packages: `ssp export SCENARIO.json OUT.ssp`.
    Ssp(ssp::Args),
    /// Drive the damper models on the bench strokes and write the bench data (CSV).
    Rig(rig::Args),
    /// Train the RBF network on bench data and write the controller's network JSON.
    Train(train::Args),
    /// Reproduce the paper's study: all runs, figures and report/REPORT.md.
    Reproduce(reproduce::Args),
    /// Compare a candidate plant FMU against a reference FMU or result CSV.
    Crosscheck(crosscheck::Args),
    /// Print performance figures.
    Bench(bench::Args),
    /// Run a parameter study or Monte Carlo described by a sweep file (studies/README.md).
    Sweep(sweep::cli::SweepArgs),
    /// Minimise an objective over bounded parameters (a sweep file with `tune`).
    Tune(sweep::cli::TuneArgs),
    /// Speed figures of sweeps: --jobs 2 vs 1, the engine's overhead per point.
    SweepBench(sweep::bench::BenchArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Package(a) => package::main(a),
        Command::Run(a) => run::main(a),
        Command::Ssp(a) => ssp::main(a),
        Command::Rig(a) => rig::main(a),
        Command::Train(a) => train::main(a),
        Command::Reproduce(a) => reproduce::main(a),
        Command::Crosscheck(a) => crosscheck::main(a),
        Command::Bench(a) => bench::main(a),
        Command::Sweep(a) => {
            sweep::cli::sweep_main(a, &study::sweep_runner::StudyRunner::default())
        }
        Command::Tune(a) => sweep::cli::tune_main(a, &study::sweep_runner::StudyRunner::default()),
        Command::SweepBench(a) => {
            sweep::bench::main(a, &study::sweep_runner::StudyRunner::default())
        }
    }
}
