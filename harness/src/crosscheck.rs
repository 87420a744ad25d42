//! `harness crosscheck`.

/// Command-line arguments of `harness crosscheck`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Entry point of `harness crosscheck`; returns the process exit code.
pub fn main(_args: Args) -> std::process::ExitCode {
    eprintln!("harness crosscheck: not implemented yet");
    std::process::ExitCode::from(2)
}
