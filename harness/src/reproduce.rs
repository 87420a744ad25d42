//! `harness reproduce`.

/// Command-line arguments of `harness reproduce`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Entry point of `harness reproduce`; returns the process exit code.
pub fn main(_args: Args) -> std::process::ExitCode {
    eprintln!("harness reproduce: not implemented yet");
    std::process::ExitCode::from(2)
}
