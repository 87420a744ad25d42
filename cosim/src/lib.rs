//! `cosim`: a co-simulation master for FMI 2.0 Co-Simulation FMUs, as a library.
//!
//! Couple two FMUs, delay one connection by 30 ms, write the results:
//!
//! ```
//! use cosim::{Delay, Execution, Fmi2Slave, observer::CsvObserver, Scheme};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let fmus = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/fmu");
//! let out = std::env::temp_dir().join("cosim-doctest");
//! let mut ex = Execution::new(0.0, 0.001);
//! ex.add_slave(Fmi2Slave::load(&fmus.join("mrd_aas_plant.fmu"), "plant")?);
//! ex.add_slave(Fmi2Slave::load(&fmus.join("mrd_aas_controller.fmu"), "controller")?);
//! ex.set_coupling(Scheme::GaussSeidel, Some(vec!["controller".into(), "plant".into()]));
//! ex.connect("plant.delta", "controller.x1", None);
//! ex.connect("plant.delta_dot", "controller.x2", None);
//! ex.connect("plant.p", "controller.x3", None);
//! ex.connect("controller.duty_inflate", "plant.duty_inflate", Delay::Seconds(0.03));
//! ex.add_observer(CsvObserver::new(&out));
//! let run = ex.simulate_until(0.5)?;
//! assert!(run.complete() && run.steps_done == 500);
//! assert!(out.join("plant.csv").is_file());
//! # Ok(()) }
//! ```
//!
//! The pieces (after libcosim's design):
//! - [`Slave`] ([`slave`]): the interface a co-simulation unit offers, with
//!   [`slave::VariableInfo`]; [`Fmi2Slave`] ([`fmi2`]) is an FMU through the `fmi` crate,
//!   [`testing::MockSlave`] (feature `testing`) a pure-Rust one for tests.
//! - [`Execution`]: a system built in code; [`system::SystemStructure`] is the same as
//!   data, checked and resolved against the slaves before any FMU call.
//! - [`algorithm`]: the fixed-step Jacobi / Gauss-Seidel algorithm ([`Simulation`]) with
//!   typed exchange lists and delay lines.
//! - [`observer`]: callbacks per row; CSV files and a progress bar.
//! - [`scenario`]: a scenario JSON file turned into `Execution` calls; [`run`] runs one
//!   and writes `summary.json`.
//! - [`signal`], [`expr`]: inputs the master feeds (constants, tables, expressions of `t`).

pub mod algorithm;
pub mod error;
pub mod execution;
pub mod expr;
pub mod fmi2;
pub mod observer;
pub mod out_dir;
pub mod run;
pub mod scenario;
pub mod signal;
pub mod slave;
pub mod system;
#[cfg(any(test, feature = "testing"))]
pub mod testing;

pub use algorithm::{Cell, Column, Delay, DelayMode, Simulation, Value};
pub use error::{RunError, SimError};
pub use execution::{Execution, ExecutionOutcome};
pub use fmi2::Fmi2Slave;
pub use scenario::{LoadedScenario, Scheme};
pub use slave::Slave;
