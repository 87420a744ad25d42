//! What the plant shows: its states, its outputs (plant.md section 10) and the rates
//! with the intermediate quantities at one instant.

use super::{AIR_DIST, AIR_IN, AIR_OUT, I_EFF, M_A, TEMP, V_S, V_U, X, ZETA, Z_S, Z_U};
use serde::{Deserialize, Serialize};

/// The plant's states (or their time derivatives, in [`RateReport::rates`]).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct State {
    /// Body displacement from the design static position, m.
    pub z_s: f64,
    /// Body velocity, m/s.
    pub v_s: f64,
    /// Wheel displacement, m.
    pub z_u: f64,
    /// Wheel velocity, m/s.
    pub v_u: f64,
    /// Air mass in the spring, kg.
    pub m_a: f64,
    /// Air temperature in the spring, K.
    pub temperature: f64,
    /// Damper hysteresis state: seal friction `zeta_f` (-) or Bouc-Wen `zeta` (m); 0 for tanh.
    pub zeta: f64,
    /// Effective coil current, A.
    pub i_eff: f64,
    /// Air mass that entered through the inflation valve since the start, kg.
    pub air_inflated: f64,
    /// Air mass that left through the deflation valve since the start, kg.
    pub air_deflated: f64,
    /// Air mass added by the pressure disturbance since the start, kg.
    pub air_disturbance: f64,
}

impl State {
    pub(super) fn from_array(x: &X) -> State {
        State {
            z_s: x[Z_S],
            v_s: x[V_S],
            z_u: x[Z_U],
            v_u: x[V_U],
            m_a: x[M_A],
            temperature: x[TEMP],
            zeta: x[ZETA],
            i_eff: x[I_EFF],
            air_inflated: x[AIR_IN],
            air_deflated: x[AIR_OUT],
            air_disturbance: x[AIR_DIST],
        }
    }
}

/// Everything a user expects to see (plant.md section 10), at the plant's time.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PlantOutputs {
    pub time: f64,
    pub z_s: f64,
    pub v_s: f64,
    /// Body acceleration, m/s^2 (with the inputs of the last step).
    pub a_s: f64,
    pub z_u: f64,
    pub v_u: f64,
    /// Wheel acceleration, m/s^2.
    pub a_u: f64,
    /// Suspension deflection `z_s - z_u`, m.
    pub delta: f64,
    pub delta_dot: f64,
    /// Spring pressure (absolute), bar.
    pub p_bar: f64,
    pub temperature: f64,
    pub m_a: f64,
    /// Spring volume, m^3.
    pub volume: f64,
    /// Spring height `h0 + delta`, m.
    pub spring_height: f64,
    pub f_as: f64,
    pub f_d: f64,
    pub f_tire: f64,
    /// Road height under the wheel (profile + `z_r_ext`), m.
    pub z_r: f64,
    pub zr_dot: f64,
    pub mdot_in: f64,
    pub mdot_out: f64,
    /// Equivalent mass flow of the pressure disturbance, kg/s.
    pub mdot_dist: f64,
    /// Heat flow into the air, W.
    pub qdot: f64,
    /// The paper's tanh model at the current state and commanded current, N.
    pub f_d_tanh: f64,
    /// Total time with the wheel off the road, s.
    pub lift_off_time: f64,
    pub zeta: f64,
    pub i_eff: f64,
    pub air_inflated: f64,
    pub air_deflated: f64,
    /// Travelled distance since the start, m.
    pub distance: f64,
}

/// Time derivatives of the states and the intermediate quantities at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RateReport {
    pub rates: State,
    /// Spring pressure, Pa.
    pub p: f64,
    pub volume: f64,
    /// dV/dt, m^3/s.
    pub dvolume: f64,
    pub qdot: f64,
    pub flows: AirFlowsReport,
    pub f_as: f64,
    pub f_d: f64,
    pub f_tire: f64,
    pub lifted: bool,
    pub z_r: f64,
    pub zr_dot: f64,
}

/// The valve and disturbance flows, kg/s.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AirFlowsReport {
    pub mdot_in: f64,
    pub mdot_out: f64,
    pub mdot_dist: f64,
}
