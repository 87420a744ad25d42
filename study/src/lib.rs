//! `study`: the MRD-AAS paper's study on top of `cosim`: the metrics of scenarios.md
//! section 3 (an observer), the damper test bench (`rig`), the RBF network's training and
//! its closed-loop check (`train`), plots, the whole reproduction with its report
//! (`reproduce`), performance figures (`bench`) and packaging the FMUs (`package`).

pub mod bench;
pub mod closed_loop;
pub mod inprocess;
pub mod metrics;
pub mod package;
pub mod plot;
pub mod reproduce;
pub mod rig;
pub mod run;
pub mod sweep_runner;
pub mod train;
