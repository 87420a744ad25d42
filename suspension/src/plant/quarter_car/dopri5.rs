//! The optional embedded Dormand-Prince 5(4) integrator (`solver = "dopri5"`): local
//! extrapolation (the 5th-order solution is kept), first-same-as-last, and the error of
//! the embedded 4th-order solution controls the step. Road knots (the Hermite table is
//! only C1 there), PWM edges and communication points are step boundaries the solver lands
//! on exactly; its proposed step carries over from one communication step to the next
//! (and is part of the saved FMU state).

use super::{Drive, Plant, N, X};
use crate::plant::error::PlantError;
use crate::ranges::MAX_SUBSTEPS_PER_STEP;
use serde::{Deserialize, Serialize};

/// Step-size state of the error control.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Dopri5State {
    /// Step the controller proposes next, s (0 before the first step: start at `h_int`).
    pub h_next: f64,
    /// Accepted and rejected steps since the start.
    pub accepted: u64,
    pub rejected: u64,
    /// Right-hand sides evaluated since the start (the cost, independent of load).
    pub evaluations: u64,
}

// Butcher tableau (Dormand & Prince 1980).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// 5th- minus 4th-order weights: the local error estimate.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// Step-size factors: safety, and the bounds of one change.
const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 5.0;

#[inline(always)]
fn combine(x: &X, h: f64, terms: &[(f64, &X)]) -> X {
    let mut y = *x;
    for i in 0..N {
        let mut s = 0.0;
        for (w, k) in terms {
            s += w * k[i];
        }
        y[i] += h * s;
    }
    y
}

impl Plant {
    /// The next road knot strictly after `t` (beyond `tol`), as a time; infinity on a flat
    /// road or at standstill.
    fn next_knot_time(&self, t: f64, tol: f64) -> f64 {
        let speed = self.derived.speed;
        if self.road.is_flat() || speed <= 0.0 {
            return f64::INFINITY;
        }
        let dx = self.params.road_knot_spacing;
        let at = |k: f64| self.t_start + k * dx / speed;
        let mut k = (speed * (t - self.t_start) / dx).floor() + 1.0;
        while at(k) <= t + tol {
            k += 1.0;
        }
        at(k)
    }

    /// DOPRI5 over `[a, b]` with the valves fixed (their state at the segment's midpoint).
    /// `st` is updated only as far as the segment got; on an error the caller keeps the
    /// state of the step's start.
    pub(super) fn integrate_segment_dopri5(
        &self,
        (a, b): (f64, f64),
        t_step: f64,
        u: &crate::plant::PlantInputs,
        x: &mut X,
        st: &mut Dopri5State,
    ) -> Result<(), PlantError> {
        let mut drive: Drive = self.drive(u, 0.5 * (a + b));
        if x[super::I_EFF] == u.damper_current {
            drive.steady_coil = Some(self.derived.damper.coil_terms(x[super::I_EFF]));
        }
        let (rtol, atol) = (self.params.rtol, self.params.atol);
        let tol = super::TIME_RTOL * (b - a).max(b.abs() * 1e-3);
        let mut t = a;
        let mut h = if st.h_next > 0.0 {
            st.h_next
        } else {
            self.derived.h_int
        };
        let mut attempts: u64 = 0;
        let f = |t: f64, x: &X| self.rhs_on(x, &drive, self.road_at(t)).0;
        let mut k1 = f(t, x);
        st.evaluations += 1;
        while b - t > tol {
            let limit = self.next_knot_time(t, tol).min(b);
            let truncated = t + h >= limit - tol;
            let (hs, t1) = if truncated {
                (limit - t, limit)
            } else {
                (h, t + h)
            };
            attempts += 1;
            if attempts > MAX_SUBSTEPS_PER_STEP || t1 <= t {
                return Err(PlantError::ToleranceNotMet {
                    time: t,
                    h: hs,
                    attempts,
                    rtol,
                    atol,
                });
            }
            let k2 = f(t + C2 * hs, &combine(x, hs, &[(A21, &k1)]));
            let k3 = f(t + C3 * hs, &combine(x, hs, &[(A31, &k1), (A32, &k2)]));
            let k4 = f(
                t + C4 * hs,
                &combine(x, hs, &[(A41, &k1), (A42, &k2), (A43, &k3)]),
            );
            let k5 = f(
                t + C5 * hs,
                &combine(x, hs, &[(A51, &k1), (A52, &k2), (A53, &k3), (A54, &k4)]),
            );
            let k6 = f(
                t1,
                &combine(
                    x,
                    hs,
                    &[(A61, &k1), (A62, &k2), (A63, &k3), (A64, &k4), (A65, &k5)],
                ),
            );
            let x5 = combine(
                x,
                hs,
                &[(B1, &k1), (B3, &k3), (B4, &k4), (B5, &k5), (B6, &k6)],
            );
            let k7 = f(t1, &x5);
            st.evaluations += 6;
            let mut sum = 0.0;
            for i in 0..N {
                let e = hs
                    * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
                let scale = atol + rtol * x[i].abs().max(x5[i].abs());
                sum += (e / scale) * (e / scale);
            }
            let norm = (sum / N as f64).sqrt();
            // A NaN error (a state left the domain inside the step) is a rejection.
            if norm <= 1.0 {
                self.stays_in_domain(&x5, t1, t_step)?;
                *x = x5;
                t = t1;
                k1 = k7;
                st.accepted += 1;
                let fac = if norm > 0.0 {
                    (SAFETY * norm.powf(-0.2)).clamp(FAC_MIN, FAC_MAX)
                } else {
                    FAC_MAX
                };
                // A step cut short by a boundary says nothing against the longer one.
                h = if truncated {
                    (hs * fac).max(h)
                } else {
                    hs * fac
                };
            } else {
                st.rejected += 1;
                let fac = if norm.is_finite() {
                    (SAFETY * norm.powf(-0.2)).clamp(FAC_MIN, 1.0)
                } else {
                    FAC_MIN
                };
                h = hs * fac;
            }
        }
        st.h_next = h;
        Ok(())
    }
}
