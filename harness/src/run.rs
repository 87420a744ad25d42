//! `harness run`.

/// Command-line arguments of `harness run`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Entry point of `harness run`; returns the process exit code.
pub fn main(_args: Args) -> std::process::ExitCode {
    eprintln!("harness run: not implemented yet");
    std::process::ExitCode::from(2)
}
