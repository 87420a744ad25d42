//! Offline identification of the damper modelling error (controller.md section 5, the
//! paper's eq. 9-14 and Fig. 2-3): the damper test bench, the regularised least-squares
//! start and the gradient law with momentum.
//!
//! The bench is a twin of a damper rig: a displacement actuator drives one of the plant's
//! damper models (`plant::damper`, the plant's own code) along the sinusoidal strokes of
//! `scenarios.md` section 2 at a constant coil current, and the load cell reads the force.
//! The network learns `F_m - F_d`, the part of the measured force the controller's nominal
//! tanh model (with the controller's `sign_width`) misses, at the inputs the controller
//! computes with the network's own [`RbfNetwork::scale`].
//!
//! Everything here is sequential with a fixed order of operations, so the same inputs give
//! the same bits.

mod bench;
mod evaluation;
mod gradient;
mod grid;
mod least_squares;
mod strokes;

pub use bench::*;
pub use evaluation::*;
pub use gradient::*;
pub use least_squares::*;
pub use strokes::*;

use crate::rbf::RbfError;
use std::fmt;

/// Why a bench run or a training step failed.
#[derive(Debug, Clone, PartialEq)]
pub enum TrainingError {
    /// A bad setting: names it and says why.
    Config { field: String, problem: String },
    /// A computation produced a non-finite or impossible value.
    NonFinite(String),
    /// The network refused parameters.
    Network(RbfError),
}

impl fmt::Display for TrainingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TrainingError::Config { field, problem } => write!(f, "`{field}`: {problem}"),
            TrainingError::NonFinite(m) => f.write_str(m),
            TrainingError::Network(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for TrainingError {}
