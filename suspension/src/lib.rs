//! Physics and control of the quarter-vehicle active air suspension with an MR damper
//! (MRD-AAS). Pure Rust: no FFI, no `unsafe`. The FMUs in `fmu-plant/` and
//! `fmu-controller/` are thin adapters over this crate.
//!
//! The contracts are `shared/spec/plant.md` and `shared/spec/controller.md`.
#![forbid(unsafe_code)]

pub mod control;
pub mod damper_tanh;
pub mod gas;
pub mod orifice;
pub mod plant;
pub mod ranges;
pub mod rbf;
pub mod training;
