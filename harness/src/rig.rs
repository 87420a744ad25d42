//! `harness rig`.

/// Command-line arguments of `harness rig`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Entry point of `harness rig`; returns the process exit code.
pub fn main(_args: Args) -> std::process::ExitCode {
    eprintln!("harness rig: not implemented yet");
    std::process::ExitCode::from(2)
}
