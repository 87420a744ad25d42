//! Smooth projection of the estimate of `w = 1/m_s` (controller.md section 4, paper eq. 23).
//! `p` is the identity inside `[w_min, w_max]` and approaches `w_max + rho` (or
//! `w_min - rho`) exponentially outside, so `p` is C^1 and never zero when `rho < w_min`.

use serde::{Deserialize, Serialize};

/// The band `[w_min, w_max] = [1/m_max, 1/m_min]` and the smoothing scale `rho` (1/kg).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Projection {
    pub w_min: f64,
    pub w_max: f64,
    pub rho: f64,
}

impl Projection {
    /// From the mass band (kg) and `rho` (1/kg).
    pub fn from_masses(m_min: f64, m_max: f64, rho: f64) -> Self {
        Projection {
            w_min: 1.0 / m_max,
            w_max: 1.0 / m_min,
            rho,
        }
    }

    /// `p(w)`.
    pub fn p(&self, w: f64) -> f64 {
        if w >= self.w_max {
            self.w_max + self.rho * (1.0 - ((self.w_max - w) / self.rho).exp())
        } else if w <= self.w_min {
            self.w_min - self.rho * (1.0 - ((w - self.w_min) / self.rho).exp())
        } else {
            w
        }
    }

    /// `p'(w)`: 1 inside the band, `exp(-|w - bound| / rho)` outside.
    pub fn dp(&self, w: f64) -> f64 {
        if w >= self.w_max {
            ((self.w_max - w) / self.rho).exp()
        } else if w <= self.w_min {
            ((w - self.w_min) / self.rho).exp()
        } else {
            1.0
        }
    }
}
