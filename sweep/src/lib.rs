//! Parameter studies over co-simulation scenarios: a sweep file ([`spec`]) names a base
//! scenario, axes of values ([`plan`]) and where they go ([`target`]), and what to read
//! from each run's summary ([`study`]); [`engine`] runs the points in parallel, resumably,
//! and writes one results.csv; [`tune`] minimises an objective (particle swarm, or a compass
//! search from a start).
//! The engine knows no master: it talks to one through the [`Runner`] trait.

pub mod bench;
pub mod cli;
pub mod engine;
#[cfg(feature = "plot")]
pub mod figures;
#[cfg(feature = "plot")]
pub mod font;
pub mod plan;
pub mod rng;
pub mod runner;
pub mod spec;
pub mod study;
pub mod target;
pub mod tune;

pub use runner::{Catalog, FmuVars, Runner, VarInfo, VarType};
pub use spec::SweepError;
pub use study::Study;

/// Exit codes of `harness sweep` and `harness tune`.
pub const EXIT_OK: u8 = 0;
/// The results could not be written.
pub const EXIT_OUTPUT: u8 = 1;
/// Bad input, found before any run.
pub const EXIT_BAD_INPUT: u8 = 2;
/// The sweep finished but some points failed (their rows say why).
pub const EXIT_POINTS_FAILED: u8 = 3;
