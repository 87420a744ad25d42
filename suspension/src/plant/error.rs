//! Errors of the plant: every message names the variable (by its FMU name) and the value.

use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub enum PlantError {
    /// A parameter is out of its domain (checked when the plant is built).
    BadParameter {
        name: &'static str,
        value: String,
        reason: String,
    },
    /// An input is not usable (non-finite, non-positive mass, ...).
    BadInput {
        name: &'static str,
        value: f64,
        reason: String,
    },
    /// A state left the physical domain during a step; the plant keeps the state it had
    /// at `last_good_time` (the start of the step).
    LeftDomain {
        time: f64,
        last_good_time: f64,
        what: String,
    },
    /// `step` was called from a time that is not the plant's own time.
    TimeMismatch { requested: f64, plant_time: f64 },
    /// The step size is not a positive finite number.
    BadStepSize { h: f64 },
    /// The step needs more RK4 substeps than one call may take
    /// (`crate::ranges::MAX_SUBSTEPS_PER_STEP`); refused before any work.
    StepTooLong {
        h: f64,
        /// Substeps the step would need (an upper bound in switching mode).
        substeps: f64,
        h_int: f64,
        max: u64,
    },
    /// The step drives so far beyond the road table's reach, where the road is the sum
    /// of its harmonics, that it would cost more than
    /// `crate::ranges::MAX_ROAD_SUM_TERMS_PER_STEP`; refused before any work.
    RoadSumTooLong {
        h: f64,
        /// Distance of the step beyond the table's reach, m, and the reach.
        beyond: f64,
        reach: f64,
        n_road: usize,
        /// Substeps beyond the reach x harmonics.
        terms: f64,
        max: f64,
    },
    /// `t + h` rounds to `t`: the step is below the time resolution at `t`.
    StepBelowResolution { t: f64, h: f64 },
    /// A saved plant state that no plant can have produced.
    BadState { what: String },
    /// DOPRI5's error control could not meet the tolerances: it needed a step below the
    /// time resolution at `time`, or more attempts than one call may take.
    ToleranceNotMet {
        time: f64,
        h: f64,
        attempts: u64,
        rtol: f64,
        atol: f64,
    },
}

impl fmt::Display for PlantError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlantError::BadParameter {
                name,
                value,
                reason,
            } => write!(f, "parameter {name} = {value}: {reason}"),
            PlantError::BadInput {
                name,
                value,
                reason,
            } => write!(f, "input {name} = {value}: {reason}"),
            PlantError::LeftDomain {
                time,
                last_good_time,
                what,
            } => write!(
                f,
                "at t = {time} s the state left the physical domain: {what}; \
                 the state of t = {last_good_time} s is kept"
            ),
            PlantError::TimeMismatch {
                requested,
                plant_time,
            } => write!(
                f,
                "step requested from t = {requested} s but the plant is at t = {plant_time} s"
            ),
            PlantError::BadStepSize { h } => {
                write!(f, "step size h = {h}: must be a positive finite number")
            }
            PlantError::StepTooLong {
                h,
                substeps,
                h_int,
                max,
            } => write!(
                f,
                "step size h = {h} s needs {substeps:e} RK4 substeps of h_int = {h_int} s; \
                 one step may take at most {max} (plant.md section 7): use a shorter \
                 communication step or a larger h_int"
            ),
            PlantError::RoadSumTooLong {
                h,
                beyond,
                reach,
                n_road,
                terms,
                max,
            } => write!(
                f,
                "step size h = {h} s drives {beyond} m beyond the road table's reach \
                 ({reach} m), where every lookup sums the N_road = {n_road} harmonics: \
                 {terms:e} substep-harmonic terms, one step may take at most {max:e}: use a \
                 shorter communication step, a smaller N_road or a coarser road_knot_spacing"
            ),
            PlantError::StepBelowResolution { t, h } => write!(
                f,
                "step size h = {h} s is below the time resolution at t = {t} s (t + h == t)"
            ),
            PlantError::BadState { what } => write!(f, "not a state of this plant: {what}"),
            PlantError::ToleranceNotMet {
                time,
                h,
                attempts,
                rtol,
                atol,
            } => write!(
                f,
                "dopri5 could not meet rtol = {rtol}, atol = {atol} at t = {time} s: step \
                 size {h:e} s after {attempts} attempts in this step; loosen the tolerances \
                 or use solver = rk4"
            ),
        }
    }
}

impl std::error::Error for PlantError {}
