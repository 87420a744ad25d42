//! The co-simulation master and the project's tools, as a library so tests can drive them.
//! `main.rs` is only the command line.

pub mod package;
pub mod run;
pub mod rig;
pub mod train;
pub mod reproduce;
pub mod crosscheck;
pub mod bench;
