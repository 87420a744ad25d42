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

/// `rates` with every flow zero (`AirFlows::default()`): `dm_a/dt = 0` and `dT/dt` without
/// the flow terms, with the same bits when `c_p > 0` and the temperatures are finite. Then
/// the enthalpy term is `c_p * (+0) = +0`, so the numerator starts as `rates`' does,
/// `+0 - p dV/dt`, which is never `-0`, nor is the sum with `qdot` after it; subtracting
/// `c_v T dm = +-0` from a value that is not `-0` leaves it unchanged.
#[inline]
pub fn rates_without_flow(c_v: f64, m_a: f64, p: f64, dvolume: f64, qdot: f64) -> (f64, f64) {
    (0.0, (0.0 - p * dvolume + qdot) / (m_a * c_v))
}

/// The disturbance `d_n` (Pa/s) as the mass flow at temperature `T` that adds exactly
/// `d_n` to dp/dt.
#[inline]
pub fn disturbance_flow(gas: &Gas, d_n_pa: f64, volume: f64, temperature: f64) -> f64 {
    d_n_pa * volume / (gas.gamma * gas.r * temperature)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::road::SplitMix64;

    #[test]
    fn rates_without_flow_have_the_bits_of_rates_with_zero_flows() {
        let mut rng = SplitMix64::new(0xa1f);
        let mut unit = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let (c_v, c_p) = (717.75, 1004.85);
        let mut signed_zeros = 0;
        for case in 0..200_000 {
            // Signs of both kinds, exact zeros (+0 and -0) of dV/dt and qdot, and a negative
            // temperature (an RK stage may go anywhere before the domain test).
            let pick = |u: f64, zero: u32| match (case as u32 + zero) % 7 {
                0 => 0.0,
                1 => -0.0,
                _ => (u - 0.5) * 10f64.powi((u * 12.0) as i32 - 6),
            };
            let m_a = 1e-3 + unit();
            let temperature = if case % 5 == 0 {
                -300.0 * unit()
            } else {
                250.0 + 100.0 * unit()
            };
            let p = if case % 11 == 0 {
                0.0
            } else {
                1e5 + 1e6 * unit()
            };
            let dvolume = pick(unit(), 0);
            let qdot = pick(unit(), 3);
            let t_supply = 293.15;
            let want = rates(
                c_v,
                c_p,
                m_a,
                temperature,
                p,
                dvolume,
                qdot,
                t_supply,
                &AirFlows::default(),
            );
            let got = rates_without_flow(c_v, m_a, p, dvolume, qdot);
            assert_eq!(
                (got.0.to_bits(), got.1.to_bits()),
                (want.0.to_bits(), want.1.to_bits()),
                "m_a {m_a}, T {temperature}, p {p}, dV {dvolume}, qdot {qdot}"
            );
            signed_zeros += (want.1 == 0.0) as u32;
        }
        // The signed-zero cases were reached.
        assert!(signed_zeros > 1000, "{signed_zeros}");
    }
}
