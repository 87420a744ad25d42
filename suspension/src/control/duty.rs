//! From the virtual control `u` (bar/s) to valve duty cycles (controller.md section 6,
//! paper eq. 49-50), with the controller's own valve model: the orifice law of plant.md
//! section 5 ([`crate::orifice::Orifice`]) at the measured pressure.

use crate::gas::Gas;
use crate::orifice::Orifice;
use serde::{Deserialize, Serialize};

/// Smallest spring height (m) used for the model volume, so a wild height reading cannot
/// make the volume zero or negative.
pub const MIN_SPRING_HEIGHT: f64 = 0.01;

/// The controller's model of the air spring volume and of the two valves.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ValveModel {
    pub gas: Gas,
    /// Orifice of each valve (`C_q`, `S_x`, `r_lam`).
    pub orifice: Orifice,
    /// Reservoir pressure `P_r`, bar absolute.
    pub p_reservoir: f64,
    /// Reservoir (supply) air temperature `T_s`, K.
    pub t_supply: f64,
    /// Atmospheric pressure, bar.
    pub p_atm: f64,
    /// Pa per bar.
    pub s_p: f64,
    /// Effective area `A_as`, m^2.
    pub a_as: f64,
    /// Spring design height `h0`, m.
    pub h0: f64,
}

/// Duty cycles for one step.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Duties {
    pub inflate: f64,
    pub deflate: f64,
    /// The demanded flow exceeded the open valve's flow (duty clipped at 1).
    pub saturated: bool,
    /// Demanded air-mass rate, kg/s (positive in).
    pub mdot_des: f64,
}

/// The orifice law's constants at one valve model, computed once: the choked branch of
/// [`Orifice::mass_flow`] with them does the same operations in the same order, so it
/// gives the same bits (the controller evaluates a valve every step, and `powf`, `sqrt`
/// and the division were a twentieth of its step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OpenFlowConstants {
    critical_ratio: f64,
    /// `(2/(gamma+1))^((gamma+1)/(2(gamma-1)))`.
    choked_factor: f64,
    /// `sqrt(gamma / (R T_s))`: the inflow's temperature factor.
    supply_root: f64,
    /// `(T, sqrt(gamma / (R T)))` of the last outflow temperature.
    spring_root: (f64, f64),
}

impl ValveModel {
    /// Model volume `A_as (h0 + x1)`, m^3.
    pub fn volume(&self, x1: f64) -> f64 {
        self.a_as * (self.h0 + x1).max(MIN_SPRING_HEIGHT)
    }

    /// Mass flow of the fully open inflating valve (reservoir to spring) at spring
    /// pressure `x3` (bar), kg/s.
    pub fn inflow_open(&self, x3: f64) -> f64 {
        self.orifice.mass_flow(
            &self.gas,
            self.p_reservoir * self.s_p,
            self.t_supply,
            x3 * self.s_p,
        )
    }

    /// Mass flow of the fully open deflating valve (spring to atmosphere) at spring
    /// pressure `x3` (bar) and spring air temperature `t_air` (K), kg/s.
    pub fn outflow_open(&self, x3: f64, t_air: f64) -> f64 {
        self.orifice
            .mass_flow(&self.gas, x3 * self.s_p, t_air, self.p_atm * self.s_p)
    }

    /// The constants of [`Self::duties_with`] for this model.
    pub fn open_flow_constants(&self) -> OpenFlowConstants {
        let g = self.gas.gamma;
        OpenFlowConstants {
            critical_ratio: self.gas.critical_ratio(),
            choked_factor: (2.0 / (g + 1.0)).powf((g + 1.0) / (2.0 * (g - 1.0))),
            supply_root: (g / (self.gas.r * self.t_supply)).sqrt(),
            spring_root: (f64::NAN, f64::NAN),
        }
    }

    /// [`Orifice::mass_flow`] (with `root = sqrt(gamma / (R t_up))`), the choked branch
    /// from the constants.
    fn mass_flow(
        &self,
        k: &OpenFlowConstants,
        p_up: f64,
        t_up: f64,
        root: f64,
        p_down: f64,
    ) -> f64 {
        if p_up <= p_down || p_up <= 0.0 {
            return 0.0;
        }
        let r = p_down / p_up;
        if r <= k.critical_ratio && r <= self.orifice.r_lam {
            let o = &self.orifice;
            return o.c_q * o.area * p_up * root * k.choked_factor;
        }
        self.orifice.mass_flow(&self.gas, p_up, t_up, p_down)
    }

    /// Duties that realise `u` (bar/s) at height `x1` (m), pressure `x3` (bar) and spring
    /// air temperature `t_air` (K, the controller's nominal value unless measured).
    pub fn duties(&self, u: f64, x1: f64, x3: f64, t_air: f64) -> Duties {
        self.duties_with(&mut self.open_flow_constants(), u, x1, x3, t_air)
    }

    /// [`Self::duties`] with the constants of [`Self::open_flow_constants`] (kept by the
    /// caller between steps; they remember the last outflow temperature).
    pub fn duties_with(
        &self,
        k: &mut OpenFlowConstants,
        u: f64,
        x1: f64,
        x3: f64,
        t_air: f64,
    ) -> Duties {
        let v = self.volume(x1);
        let rt = self.gas.gamma * self.gas.r;
        if u > 0.0 {
            // Air enters at the reservoir temperature.
            let mdot_des = self.s_p * v * u / (rt * self.t_supply);
            let open = self.mass_flow(
                k,
                self.p_reservoir * self.s_p,
                self.t_supply,
                k.supply_root,
                x3 * self.s_p,
            );
            let (duty, saturated) = clip(mdot_des, open);
            Duties {
                inflate: duty,
                deflate: 0.0,
                saturated,
                mdot_des,
            }
        } else if u < 0.0 {
            let mdot_des = self.s_p * v * u / (rt * t_air);
            if k.spring_root.0.to_bits() != t_air.to_bits() {
                k.spring_root = (t_air, (self.gas.gamma / (self.gas.r * t_air)).sqrt());
            }
            let root = k.spring_root.1;
            let open = self.mass_flow(k, x3 * self.s_p, t_air, root, self.p_atm * self.s_p);
            let (duty, saturated) = clip(-mdot_des, open);
            Duties {
                inflate: 0.0,
                deflate: duty,
                saturated,
                mdot_des,
            }
        } else {
            Duties::default()
        }
    }

    /// The pressure rate (bar/s) that the duties give by the valve term of the adiabatic
    /// pressure equation: the inverse of [`Self::duties`] below saturation.
    pub fn pressure_rate(&self, inflate: f64, deflate: f64, x1: f64, x3: f64, t_air: f64) -> f64 {
        let v = self.volume(x1);
        let rt = self.gas.gamma * self.gas.r;
        let m_in = inflate * self.inflow_open(x3);
        let m_out = deflate * self.outflow_open(x3, t_air);
        rt * (self.t_supply * m_in - t_air * m_out) / (self.s_p * v)
    }
}

/// `min(demand / open, 1)` and whether it clipped; a closed path (no flow possible)
/// counts as saturated at full duty.
fn clip(demand: f64, open: f64) -> (f64, bool) {
    if open <= 0.0 {
        return (1.0, true);
    }
    let d = demand / open;
    if d >= 1.0 {
        (1.0, d > 1.0)
    } else {
        (d, false)
    }
}
