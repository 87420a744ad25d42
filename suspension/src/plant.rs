//! The quarter-vehicle plant of plant.md (air spring, valves, MR damper, tire, road).
//!
//! [`Plant`] is the whole model: build it with [`Plant::new`] from [`PlantParams`] (whose
//! `Default` holds every default of the spec) and the inputs at the start, advance it with
//! [`Plant::step`], read [`Plant::outputs`]. It is `Clone` and serde-serializable, and a
//! restored plant continues bit-identically.

pub mod air_spring;
pub mod damper;
pub mod error;
pub mod params;
pub mod quarter_car;
pub mod road;
pub mod tire;
pub mod valves;

pub use error::PlantError;
pub use params::{
    check_input, check_integer_parameter, check_real_parameter, DamperModel, InitMode, PlantInputs,
    PlantParams, RoadClass, RoadSynthesis, Solver, ValveMode,
};
pub use quarter_car::{Plant, PlantOutputs, RateReport, State};
pub use road::{Road, SplitMix64, ROTATION_ANCHOR_KNOTS};
