//! Open-system air spring with `(m_a, T)` states (plant.md section 3): ideal gas,
//! uniform state, first-law energy balance, heat exchange with the ambient.

use crate::gas::Gas;

/// Mass flows into the spring (kg/s): through the inflation valve at the supply
/// temperature, out through the deflation valve, and the disturbance's equivalent flow.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AirFlows {
    pub mdot_in: f64,
    pub mdot_out: f64,
    pub mdot_dist: f64,
}

/// `dm_a/dt` and `dT/dt` of the spring.
///
/// `c_v`, `c_p` are the specific heats (J/(kg K)), `p` the spring pressure (Pa), `dvolume`
/// = dV/dt (m^3/s), `qdot` the heat flow into the air (W), `t_supply` the temperature of
/// the inflowing air (K).
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn rates(
    c_v: f64,
    c_p: f64,
    m_a: f64,
    temperature: f64,
    p: f64,
    dvolume: f64,
    qdot: f64,
    t_supply: f64,
    flows: &AirFlows,
) -> (f64, f64) {
    let dm = flows.mdot_in - flows.mdot_out + flows.mdot_dist;
    let enthalpy_in = c_p
        * (t_supply * flows.mdot_in - temperature * flows.mdot_out + temperature * flows.mdot_dist);
    let dtemp = (enthalpy_in - p * dvolume + qdot - c_v * temperature * dm) / (m_a * c_v);
    (dm, dtemp)
}

/// The disturbance `d_n` (Pa/s) as the mass flow at temperature `T` that adds exactly
/// `d_n` to dp/dt.
#[inline]
pub fn disturbance_flow(gas: &Gas, d_n_pa: f64, volume: f64, temperature: f64) -> f64 {
    d_n_pa * volume / (gas.gamma * gas.r * temperature)
}
