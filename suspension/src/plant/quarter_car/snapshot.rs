//! The plant's saved state (FMU get/set state, serde): everything but the road table,
//! which is rebuilt from the parameters (same bits), checked before it becomes a plant.

use super::PlantOutputs;
use super::{Derived, Dopri5State, Plant, X};
use crate::plant::error::PlantError;
use crate::plant::params::{PlantInputs, PlantParams};
use crate::plant::road::Road;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

#[derive(Serialize, Deserialize)]
pub(super) struct PlantSnapshot {
    params: PlantParams,
    derived: Derived,
    road_knots: usize,
    x: X,
    time: f64,
    t_start: f64,
    lift_off_time: f64,
    inputs: PlantInputs,
    outputs: PlantOutputs,
    notices: Vec<String>,
    dopri5: Dopri5State,
}

impl From<Plant> for PlantSnapshot {
    fn from(p: Plant) -> Self {
        PlantSnapshot {
            road_knots: p.road.planned_count(),
            params: p.params,
            derived: p.derived,
            x: p.x,
            time: p.time,
            t_start: p.t_start,
            lift_off_time: p.lift_off_time,
            inputs: p.inputs,
            outputs: p.outputs,
            notices: p.notices,
            dopri5: p.dopri5,
        }
    }
}

impl TryFrom<PlantSnapshot> for Plant {
    type Error = PlantError;
    fn try_from(s: PlantSnapshot) -> Result<Self, PlantError> {
        s.params.validate()?;
        let bad = |what: String| Err(PlantError::BadState { what });
        // Everything else follows from the parameters: a state that disagrees was not
        // saved by this plant (and would bypass the checks made when it was built).
        if s.derived != Derived::new(&s.params) {
            return bad("its derived constants do not match its parameters".into());
        }
        if !(s.t_start.is_finite() && s.time.is_finite() && s.time >= s.t_start) {
            return bad(format!("time {} s with start time {} s", s.time, s.t_start));
        }
        if !(s.lift_off_time.is_finite() && s.lift_off_time >= 0.0) {
            return bad(format!("lift_off_time = {}", s.lift_off_time));
        }
        if s.inputs.validated().is_err() {
            return bad("its inputs are out of range".into());
        }
        let mut road = Road::new(&s.params);
        if s.road_knots > road.knot_capacity() {
            return bad(format!(
                "a road table of {} knots (at most {})",
                s.road_knots,
                road.knot_capacity()
            ));
        }
        // Rebuilt as the steps reach it (the same bits: knots depend only on their index).
        road.plan_knots(s.road_knots);
        let plant = Plant {
            params: s.params,
            derived: s.derived,
            road: Arc::new(road),
            x: s.x,
            time: s.time,
            t_start: s.t_start,
            lift_off_time: s.lift_off_time,
            inputs: s.inputs,
            outputs: s.outputs,
            notices: s.notices,
            dopri5: s.dopri5,
        };
        if !(plant.dopri5.h_next.is_finite() && plant.dopri5.h_next >= 0.0) {
            return bad(format!("dopri5 step size {} s", plant.dopri5.h_next));
        }
        if let Err(what) = plant.check_domain(&plant.x) {
            return bad(what);
        }
        Ok(plant)
    }
}
