//! The co-simulation master and the project's tools, as a library so tests can drive them.
//! `main.rs` is only the command line.

pub mod bench;
pub mod crosscheck;
pub mod package;
pub mod plot;
pub mod reproduce;
pub mod rig;
pub mod run;
pub mod sweep_runner;
pub mod train;
