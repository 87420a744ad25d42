//! `harness bench`.

/// Command-line arguments of `harness bench`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Entry point of `harness bench`; returns the process exit code.
pub fn main(_args: Args) -> std::process::ExitCode {
    eprintln!("harness bench: not implemented yet");
    std::process::ExitCode::from(2)
}
