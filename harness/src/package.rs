//! `harness package`.

/// Command-line arguments of `harness package`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Entry point of `harness package`; returns the process exit code.
pub fn main(_args: Args) -> std::process::ExitCode {
    eprintln!("harness package: not implemented yet");
    std::process::ExitCode::from(2)
}
