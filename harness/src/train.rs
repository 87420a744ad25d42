//! `harness train`.

/// Command-line arguments of `harness train`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Entry point of `harness train`; returns the process exit code.
pub fn main(_args: Args) -> std::process::ExitCode {
    eprintln!("harness train: not implemented yet");
    std::process::ExitCode::from(2)
}
