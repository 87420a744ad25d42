//! `harness ssp export SCENARIO.json OUT.ssp`: a scenario as an SSP 1.0 package (the
//! format: the `ssp` crate and docs/ssp.md); `harness run FILE.ssp` runs one (`run.rs`).

use cosim::LoadedScenario;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub command: SspCommand,
}

#[derive(Debug, clap::Subcommand)]
pub enum SspCommand {
    /// Write the scenario as an SSP package: the FMUs, SSV parameter sets, the delay FMU on
    /// every delayed connection, the signal FMU for the master-fed signals.
    Export(ExportArgs),
}

#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// The scenario JSON file.
    pub scenario: PathBuf,
    /// The package to write (.ssp).
    pub out: PathBuf,
    /// The delay FMU [default: mrd_aas_delay.fmu beside the scenario's first FMU].
    #[arg(long)]
    pub delay_fmu: Option<PathBuf>,
    /// The signal FMU [default: mrd_aas_signal.fmu beside the scenario's first FMU].
    #[arg(long)]
    pub signal_fmu: Option<PathBuf>,
}

pub fn main(args: Args) -> ExitCode {
    match args.command {
        SspCommand::Export(a) => export(a),
    }
}

fn export(a: ExportArgs) -> ExitCode {
    let sc = match LoadedScenario::read(&a.scenario) {
        Ok(sc) => sc,
        Err(e) => {
            eprintln!("harness ssp export: error: {e}");
            return ExitCode::from(cosim::error::EXIT_BAD_INPUT);
        }
    };
    let mut opts = ssp::ExportOptions::beside_first_fmu(&sc);
    if let Some(p) = a.delay_fmu {
        opts.delay_fmu = p;
    }
    if let Some(p) = a.signal_fmu {
        opts.signal_fmu = p;
    }
    match ssp::export(&sc, &opts, &a.out) {
        Ok(r) => {
            for w in &r.warnings {
                eprintln!("harness ssp export: warning: {w}");
            }
            eprintln!(
                "harness ssp export: wrote {} ({} components: {}; {} connections)",
                a.out.display(),
                r.components.len(),
                r.components.join(", "),
                r.connections
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("harness ssp export: error: {e}");
            ExitCode::from(cosim::error::EXIT_BAD_INPUT)
        }
    }
}
