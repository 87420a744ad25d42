//! Air as an ideal gas, and the pressure units the paper's controller works in.
//! Values: Table 2 of the paper (plant.md section 9).

use serde::{Deserialize, Serialize};

/// Standard gravity used throughout (Table 2).
pub const G: f64 = 9.807;
/// Pa per bar: the paper's `s_p`, which maps pressure to the controller's `x3`.
pub const PA_PER_BAR: f64 = 1e5;

/// Thermodynamic constants of air.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Gas {
    /// Ratio of specific heats (-).
    pub gamma: f64,
    /// Specific gas constant, J/(kg K).
    pub r: f64,
}

impl Default for Gas {
    fn default() -> Self {
        Gas {
            gamma: 1.4,
            r: 287.1,
        }
    }
}

impl Gas {
    /// Specific heat at constant volume, J/(kg K).
    pub fn c_v(&self) -> f64 {
        self.r / (self.gamma - 1.0)
    }
    /// Specific heat at constant pressure, J/(kg K).
    pub fn c_p(&self) -> f64 {
        self.gamma * self.c_v()
    }
    /// Critical pressure ratio below which an orifice is choked (0.5283 for air).
    pub fn critical_ratio(&self) -> f64 {
        (2.0 / (self.gamma + 1.0)).powf(self.gamma / (self.gamma - 1.0))
    }
}

/// Atmospheric pressure of Table 2, Pa.
pub const P_ATM_PA: f64 = 1.0133 * PA_PER_BAR;
