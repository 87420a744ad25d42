//! What can go wrong in `harness run`, and the exit code of each.
//!
//! | code | meaning |
//! |---|---|
//! | 0 | the run completed |
//! | 1 | the results could not be written |
//! | 2 | bad input: the scenario, an FMU that cannot be loaded, a value from the scenario an FMU refuses when it is set (a parameter, a start value, or a signal at any time, `t = 0` or later), a delay beyond its declared bound |
//! | 3 | the simulation failed: an FMU returned `fmi2Discard`, `fmi2Error` or `fmi2Fatal` from a mode change, `fmi2DoStep` or a getter, or refused a value another FMU sent it over a connection |
//! | 4 | `--strict` only: the run completed but an FMU returned `fmi2Warning` or logged a warning (results written) |
//!
//! The rule between 2 and 3: who supplied what the FMU refused. A value the user wrote
//! (refused by the `fmi2Set*` call that carries it) is bad input; a failure of the FMU's
//! own computation, or of a value the system produced, is a failed simulation.

use crate::scenario::ScenarioError;
use crate::slave::FailStatus;
use std::fmt;

pub const EXIT_OK: u8 = 0;
pub const EXIT_OUTPUT: u8 = 1;
pub const EXIT_BAD_INPUT: u8 = 2;
pub const EXIT_SIMULATION_FAILED: u8 = 3;
/// `--strict`: the run completed, but an FMU returned fmi2Warning or logged a warning.
pub const EXIT_STRICT_WARNINGS: u8 = 4;

/// A failure while initializing or stepping.
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    /// An FMU call failed.
    Fmu {
        fmu: String,
        model: String,
        call: &'static str,
        status: FailStatus,
        /// Communication point of the step (or the start time during initialization).
        time: f64,
        detail: String,
        /// The call was a setter carrying a value the scenario supplied (a signal): the
        /// FMU refused the user's input, so it is bad input, not a failed simulation.
        refused_input: bool,
    },
    /// A delay asked for more history than its bound allows, or became negative.
    Delay {
        connection: String,
        time: f64,
        message: String,
    },
    /// A signal expression failed.
    Signal {
        field: String,
        time: f64,
        message: String,
    },
}

impl SimError {
    pub fn exit_code(&self) -> u8 {
        match self {
            SimError::Fmu {
                refused_input: true,
                ..
            } => EXIT_BAD_INPUT,
            SimError::Fmu { .. } => EXIT_SIMULATION_FAILED,
            SimError::Delay { .. } | SimError::Signal { .. } => EXIT_BAD_INPUT,
        }
    }

    pub fn time(&self) -> f64 {
        match self {
            SimError::Fmu { time, .. }
            | SimError::Delay { time, .. }
            | SimError::Signal { time, .. } => *time,
        }
    }
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Fmu {
                fmu,
                model,
                call,
                status,
                time,
                detail,
                refused_input,
            } => {
                write!(
                    f,
                    "FMU '{fmu}' ({model}) returned {status} from {call} at t = {time} s"
                )?;
                if *refused_input {
                    f.write_str(" (it refused a value the scenario's signals give)")?;
                }
                if !detail.is_empty() {
                    write!(f, ": {detail}")?;
                }
                Ok(())
            }
            SimError::Delay {
                connection,
                time,
                message,
            } => write!(f, "delay on {connection} at t = {time} s: {message}"),
            SimError::Signal {
                field,
                time,
                message,
            } => write!(f, "signal `{field}` at t = {time} s: {message}"),
        }
    }
}

/// Everything `harness run` can fail with.
#[derive(Debug)]
pub enum RunError {
    Scenario(ScenarioError),
    /// An FMU could not be loaded or instantiated, or refused a start value.
    Load(String),
    Sim(SimError),
    Output(String),
    /// `--out` names something a run may not replace (a user's folder, a file).
    OutDir(String),
}

impl RunError {
    pub fn exit_code(&self) -> u8 {
        match self {
            RunError::Scenario(_) | RunError::Load(_) | RunError::OutDir(_) => EXIT_BAD_INPUT,
            RunError::Sim(e) => e.exit_code(),
            RunError::Output(_) => EXIT_OUTPUT,
        }
    }
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunError::Scenario(e) => write!(f, "{e}"),
            RunError::Load(m) | RunError::Output(m) | RunError::OutDir(m) => f.write_str(m),
            RunError::Sim(e) => write!(f, "{e}"),
        }
    }
}

impl From<ScenarioError> for RunError {
    fn from(e: ScenarioError) -> Self {
        RunError::Scenario(e)
    }
}

impl From<SimError> for RunError {
    fn from(e: SimError) -> Self {
        RunError::Sim(e)
    }
}

impl std::error::Error for SimError {}

impl std::error::Error for RunError {}
