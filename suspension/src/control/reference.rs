//! Reference shaping (controller.md section 2): the setpoint through a critically damped
//! fourth-order filter `X_d(s)/R(s) = 1/(s/omega + 1)^4`, which gives `x_d` and its first
//! three derivatives continuous; or the four signals fed directly.
//!
//! The filter is a chain of four first-order lags `y1' = w (r - y1)`, ..., `y4' = w (y3 - y4)`
//! with `x_d = y4`. With the setpoint held over a step (zero-order hold) the chain has an
//! exact discrete solution, used here: no integration error, any step size.

use serde::{Deserialize, Serialize};

/// `x_d` and its first three time derivatives (m, m/s, m/s^2, m/s^3).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Reference {
    pub x_d: f64,
    pub x_d_dot: f64,
    pub x_d_ddot: f64,
    pub x_d_dddot: f64,
}

impl Reference {
    /// Taylor extrapolation by `dt` (used for direct feed, where no filter state exists).
    pub fn extrapolate(&self, dt: f64) -> f64 {
        self.x_d + dt * (self.x_d_dot + dt * (0.5 * self.x_d_ddot + dt * self.x_d_dddot / 6.0))
    }

    /// All four signals `dt` ahead by the same Taylor series (direct feed with `ref_lead`).
    pub fn ahead(&self, dt: f64) -> Reference {
        Reference {
            x_d: self.extrapolate(dt),
            x_d_dot: self.x_d_dot + dt * (self.x_d_ddot + 0.5 * dt * self.x_d_dddot),
            x_d_ddot: self.x_d_ddot + dt * self.x_d_dddot,
            x_d_dddot: self.x_d_dddot,
        }
    }
}

/// State of the fourth-order setpoint filter, with an optional rate limit in front.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceFilter {
    /// Corner frequency, rad/s.
    pub omega: f64,
    /// Largest rate of the filter's input, m/s (0: no limit).
    pub rate_limit: f64,
    /// Chain states `y1..y4`, m.
    pub y: [f64; 4],
    /// Rate-limited setpoint that drives the chain, m.
    pub r: f64,
    /// `(omega dt, exp(-omega dt))` of the last step (the step rarely changes).
    pub cached_decay: (f64, f64),
    /// The same for the last preview ([`Self::ahead`]).
    #[serde(default)]
    pub lead_decay: (f64, f64),
}

impl ReferenceFilter {
    /// A filter at rest at `level` (all states equal: every derivative zero).
    pub fn at_rest(omega: f64, rate_limit: f64, level: f64) -> Self {
        ReferenceFilter {
            omega,
            rate_limit,
            y: [level; 4],
            r: level,
            cached_decay: (0.0, 1.0),
            lead_decay: (0.0, 1.0),
        }
    }

    /// `x_d .. x_d'''` of the current state.
    pub fn output(&self) -> Reference {
        let w = self.omega;
        let [y1, y2, y3, y4] = self.y;
        Reference {
            x_d: y4,
            x_d_dot: w * (y3 - y4),
            x_d_ddot: w * w * (y2 - 2.0 * y3 + y4),
            x_d_dddot: w * w * w * (y1 - 3.0 * y2 + 3.0 * y3 - y4),
        }
    }

    /// Chain states after `dt` with the input held at `r` (exact solution).
    fn propagate(&self, y: [f64; 4], r: f64, dt: f64) -> [f64; 4] {
        let a = self.omega * dt;
        let decay = if self.cached_decay.0 == a {
            self.cached_decay.1
        } else {
            (-a).exp()
        };
        // exp(A dt) for A = w (-I + N), N the lower shift: e^{-a} sum_k a^k N^k / k!.
        let c = [1.0, a, a * a / 2.0, a * a * a / 6.0];
        let d = [y[0] - r, y[1] - r, y[2] - r, y[3] - r];
        let mut out = [0.0; 4];
        for i in 0..4 {
            let mut s = 0.0;
            for j in 0..=i {
                s += c[i - j] * d[j];
            }
            out[i] = r + decay * s;
        }
        out
    }

    /// Advances the filter by `dt` with the setpoint held at `setpoint`.
    pub fn advance(&mut self, setpoint: f64, dt: f64) {
        if self.rate_limit > 0.0 {
            let max = self.rate_limit * dt;
            self.r += (setpoint - self.r).clamp(-max, max);
        } else {
            self.r = setpoint;
        }
        self.y = self.propagate(self.y, self.r, dt);
        let a = self.omega * dt;
        if self.cached_decay.0 != a {
            self.cached_decay = (a, (-a).exp());
        }
    }

    /// The filter `lead` s ahead with the setpoint held at `setpoint` (exact: the same
    /// solution as [`Self::advance`]); the preview the laws track with `ref_lead`.
    pub fn ahead(&mut self, setpoint: f64, lead: f64) -> ReferenceFilter {
        let a = self.omega * lead;
        if self.lead_decay.0 != a {
            self.lead_decay = (a, (-a).exp());
        }
        let mut f = self.clone();
        f.cached_decay = self.lead_decay;
        f.advance(setpoint, lead);
        f
    }

    /// `x_d` at `k*dt` ahead (`k = 1..=out.len()`) with the setpoint held at its
    /// current rate-limited value (the prediction the hmpc baseline samples).
    pub fn predict_x_d(&self, setpoint: f64, dt: f64, out: &mut [f64]) {
        let mut f = self.clone();
        for slot in out.iter_mut() {
            f.advance(setpoint, dt);
            *slot = f.y[3];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_response_matches_closed_form() {
        // Unit step of 1/(s/w+1)^4 from rest: 1 - e^{-wt} (1 + wt + (wt)^2/2 + (wt)^3/6).
        let w = 2.0;
        let mut f = ReferenceFilter::at_rest(w, 0.0, 0.0);
        let dt = 1e-3;
        for k in 1..=3000 {
            f.advance(1.0, dt);
            let a = w * k as f64 * dt;
            let exact = 1.0 - (-a).exp() * (1.0 + a + a * a / 2.0 + a * a * a / 6.0);
            assert!((f.output().x_d - exact).abs() < 1e-12, "k {k}");
        }
    }

    #[test]
    fn derivatives_are_consistent_with_finite_differences() {
        let mut f = ReferenceFilter::at_rest(2.0, 0.0, 0.0);
        let dt = 1e-4;
        for _ in 0..5000 {
            f.advance(0.05, dt);
        }
        let a = f.output();
        f.advance(0.05, dt);
        let b = f.output();
        assert!(((b.x_d - a.x_d) / dt - 0.5 * (a.x_d_dot + b.x_d_dot)).abs() < 1e-9);
        assert!(((b.x_d_dot - a.x_d_dot) / dt - 0.5 * (a.x_d_ddot + b.x_d_ddot)).abs() < 1e-8);
        assert!(((b.x_d_ddot - a.x_d_ddot) / dt - 0.5 * (a.x_d_dddot + b.x_d_dddot)).abs() < 1e-7);
    }

    #[test]
    fn the_preview_is_the_filter_later_and_leaves_it_as_it_was() {
        // 1.2 s into a unit step, 10 ms ahead: the closed form at 1.21 s, and all four
        // signals equal to those of the filter advanced to then.
        let (w, dt, lead) = (2.0, 1e-3, 0.01);
        let mut f = ReferenceFilter::at_rest(w, 0.0, 0.0);
        for _ in 0..1200 {
            f.advance(1.0, dt);
        }
        let before = f.output();
        let ahead = f.ahead(1.0, lead).output();
        assert_eq!(f.output(), before, "the preview moved the filter");
        let a = w * 1.21;
        let exact = 1.0 - (-a).exp() * (1.0 + a + a * a / 2.0 + a * a * a / 6.0);
        assert!(
            (ahead.x_d - exact).abs() < 1e-12,
            "{} vs {exact}",
            ahead.x_d
        );
        let mut later = f.clone();
        for _ in 0..10 {
            later.advance(1.0, dt);
        }
        let l = later.output();
        for (x, y) in [
            (ahead.x_d, l.x_d),
            (ahead.x_d_dot, l.x_d_dot),
            (ahead.x_d_ddot, l.x_d_ddot),
            (ahead.x_d_dddot, l.x_d_dddot),
        ] {
            assert!((x - y).abs() < 1e-12 * (1.0 + y.abs()), "{x} vs {y}");
        }
        assert!(ahead.x_d > before.x_d && ahead.x_d_dot != before.x_d_dot);
    }

    #[test]
    fn the_direct_feed_preview_is_exact_on_a_cubic() {
        // x_d = 1 + 2t + 3t^2 + 4t^3 at t = 0.5, 0.1 s ahead.
        let at = |t: f64| Reference {
            x_d: 1.0 + 2.0 * t + 3.0 * t * t + 4.0 * t * t * t,
            x_d_dot: 2.0 + 6.0 * t + 12.0 * t * t,
            x_d_ddot: 6.0 + 24.0 * t,
            x_d_dddot: 24.0,
        };
        let (got, want) = (at(0.5).ahead(0.1), at(0.6));
        for (x, y) in [
            (got.x_d, want.x_d),
            (got.x_d_dot, want.x_d_dot),
            (got.x_d_ddot, want.x_d_ddot),
            (got.x_d_dddot, want.x_d_dddot),
        ] {
            assert!((x - y).abs() < 1e-12, "{x} vs {y}");
        }
    }
}
