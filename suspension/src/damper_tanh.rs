//! The paper's hyperbolic-tangent MR damper model (eq. 3-4, plant.md 4a). It is the
//! controller's nominal model and the reference the neural network corrects.

use serde::{Deserialize, Serialize};

/// Coefficients of the tanh model; each of `f, alpha, beta, c` is affine in the current.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TanhDamper {
    pub f1: f64,
    pub f2: f64,
    pub a1: f64,
    pub a2: f64,
    pub b1: f64,
    pub b2: f64,
    pub c1: f64,
    pub c2: f64,
}

impl Default for TanhDamper {
    /// Table 2 of the paper.
    fn default() -> Self {
        TanhDamper {
            f1: 160.88,
            f2: 32.8981,
            a1: 1.8506,
            a2: 100.48,
            b1: 0.0819,
            b2: 0.5245,
            c1: 651.23,
            c2: 438.3,
        }
    }
}

/// The four current-dependent coefficients at one current.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TanhCoefficients {
    /// Yield force scale `f`, N.
    pub f: f64,
    /// Velocity gain inside the tanh, s/m.
    pub alpha: f64,
    /// Displacement-sign gain inside the tanh, -.
    pub beta: f64,
    /// Viscous coefficient, N s/m.
    pub c: f64,
}

impl TanhDamper {
    pub fn coefficients(&self, current: f64) -> TanhCoefficients {
        TanhCoefficients {
            f: self.f1 * current + self.f2,
            alpha: self.a1 * current + self.a2,
            beta: self.b1 * current + self.b2,
            c: self.c1 * current + self.c2,
        }
    }

    /// Damper force (N, positive resists extension) at displacement `x` (m), velocity
    /// `v` (m/s) and current `current` (A). `sign_width` = 0 gives the paper's `sign(x)`
    /// (with `sign(0) = 0`); a positive width replaces it by `tanh(x / sign_width)`.
    pub fn force(&self, x: f64, v: f64, current: f64, sign_width: f64) -> f64 {
        let k = self.coefficients(current);
        k.f * (k.alpha * v + k.beta * smoothed_sign(x, sign_width)).tanh() + k.c * v
    }
}

/// `sign(x)` with `sign(0) = 0` when `width == 0`, else `tanh(x / width)`.
pub fn smoothed_sign(x: f64, width: f64) -> f64 {
    if width > 0.0 {
        (x / width).tanh()
    } else if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_at_zero_current_matches_hand_value() {
        // f = 32.8981, alpha = 100.48, beta = 0.5245, c = 438.3 at 0 A.
        // x = 0.01 > 0, v = 0.1: 32.8981*tanh(10.048 + 0.5245) + 43.83.
        let hand = 32.8981 * (10.048f64 + 0.5245).tanh() + 43.83;
        let got = TanhDamper::default().force(0.01, 0.1, 0.0, 0.0);
        assert!((got - hand).abs() < 1e-12, "{got} vs {hand}");
    }

    #[test]
    fn sign_of_zero_is_zero() {
        assert_eq!(smoothed_sign(0.0, 0.0), 0.0);
        assert_eq!(TanhDamper::default().force(0.0, 0.0, 1.0, 0.0), 0.0);
    }

    #[test]
    fn jump_at_zero_is_about_32_newton_at_zero_current() {
        let d = TanhDamper::default();
        let jump = d.force(1e-12, 0.0, 0.0, 0.0) - d.force(-1e-12, 0.0, 0.0, 0.0);
        let expect = 2.0 * 32.8981 * 0.5245f64.tanh();
        assert!((jump - expect).abs() < 1e-9);
        assert!(jump > 30.0 && jump < 34.0, "{jump}");
    }
}
