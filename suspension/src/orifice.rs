//! Compressible flow through a valve orifice (plant.md section 5). The plant's valves and
//! the controller's valve model (controller.md section 6) both use this one law.

use crate::gas::Gas;
use serde::{Deserialize, Serialize};

/// A sharp-edged orifice with a check valve (no reverse flow).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Orifice {
    /// Discharge coefficient `C_q` (-).
    pub c_q: f64,
    /// Flow area `S_x` (m^2).
    pub area: f64,
    /// Pressure ratio above which the unchoked law is replaced by a linear blend to zero
    /// flow at `r = 1` (its slope is infinite there, which makes explicit integration stiff).
    pub r_lam: f64,
}

impl Default for Orifice {
    fn default() -> Self {
        Orifice {
            c_q: 0.08,
            area: 1e-5,
            r_lam: 0.999,
        }
    }
}

impl Orifice {
    /// Mass flow (kg/s, >= 0) from upstream `(p_up, t_up)` to downstream `p_down` (Pa, K).
    pub fn mass_flow(&self, gas: &Gas, p_up: f64, t_up: f64, p_down: f64) -> f64 {
        if p_up <= p_down || p_up <= 0.0 {
            return 0.0;
        }
        let r = p_down / p_up;
        if r > self.r_lam {
            // Linear from the unchoked value at r_lam down to zero at r = 1.
            let at_lam = self.unchoked_or_choked(gas, p_up, t_up, self.r_lam);
            return at_lam * (1.0 - r) / (1.0 - self.r_lam);
        }
        self.unchoked_or_choked(gas, p_up, t_up, r)
    }

    fn unchoked_or_choked(&self, gas: &Gas, p_up: f64, t_up: f64, r: f64) -> f64 {
        let g = gas.gamma;
        let scale = self.c_q * self.area * p_up;
        if r <= gas.critical_ratio() {
            scale
                * (g / (gas.r * t_up)).sqrt()
                * (2.0 / (g + 1.0)).powf((g + 1.0) / (2.0 * (g - 1.0)))
        } else {
            scale
                * (2.0 * g / ((g - 1.0) * gas.r * t_up)).sqrt()
                * (r.powf(2.0 / g) - r.powf((g + 1.0) / g)).sqrt()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn choked_and_unchoked_meet_at_the_critical_ratio() {
        let gas = Gas::default();
        let o = Orifice::default();
        let rc = gas.critical_ratio();
        let p_up = 16e5;
        let below = o.mass_flow(&gas, p_up, 293.15, p_up * rc * (1.0 - 1e-12));
        let above = o.mass_flow(&gas, p_up, 293.15, p_up * rc * (1.0 + 1e-12));
        assert!((below - above).abs() / below < 1e-9, "{below} vs {above}");
    }

    #[test]
    fn choked_flow_against_hand_value() {
        // 0.08 * 1e-5 * 16e5 * sqrt(1.4/(287.1*293.15)) * (2/2.4)^(2.4/0.8)
        let hand = 0.08 * 1e-5 * 16e5 * (1.4f64 / (287.1 * 293.15)).sqrt() * (1.0f64 / 1.2).powi(3);
        let got = Orifice::default().mass_flow(&Gas::default(), 16e5, 293.15, 5e5);
        assert!((got - hand).abs() < 1e-15, "{got} vs {hand}");
        assert!((got - 3.0e-3).abs() < 0.1e-3, "about 3 g/s: {got}");
    }

    #[test]
    fn no_reverse_flow_and_continuous_blend() {
        let gas = Gas::default();
        let o = Orifice::default();
        assert_eq!(o.mass_flow(&gas, 5e5, 293.15, 6e5), 0.0);
        assert_eq!(o.mass_flow(&gas, 5e5, 293.15, 5e5), 0.0);
        let p = 5e5;
        let at = |r: f64| o.mass_flow(&gas, p, 293.15, p * r);
        // The slope there is about 750 * mdot per unit ratio, so a window of 2e-13
        // moves the flow by ~1.5e-10 of itself; a jump would show far above that.
        let eps = 1e-13;
        assert!((at(o.r_lam - eps) - at(o.r_lam + eps)).abs() < 1e-9 * at(o.r_lam));
    }
}
