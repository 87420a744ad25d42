//! The paper's adaptive RBFNN backstepping law with delay compensation (controller.md
//! section 3, paper eq. 16-37), its mass estimator (eq. 28, through the projection of
//! eq. 23), the online adaptation of the network weights (eq. 29) and the delay
//! compensator `z_a` (eq. 25).

pub use super::delay_line::{DelayLine, MAX_DELAY_ENTRIES};
use super::duty::{Duties, OpenFlowConstants, ValveModel};
use super::projection::Projection;
use super::reference::Reference;
use super::{AccelSource, ControlError, ControllerParams};
use crate::damper_tanh::smoothed_sign;
use crate::rbf::{Evaluation, RbfNetwork};
use serde::{Deserialize, Serialize};

/// Polycarpou's constant: `0 <= |x| - x tanh(x/eps) <= 0.2785 eps`. It bounds the robust
/// term's residual in the Lyapunov derivative (`V3' <= ... + 0.2785 eps_r`); the law itself
/// uses `tanh(. / eps_r)` (the paper prints 0.2875, 0.2758 and 0.2785).
pub const POLYCARPOU_KAPPA: f64 = 0.2785;

/// `w_hat` may lie at most this many `rho` beyond the projection band with
/// `mass_windup_limit` (there `p' = exp(-5)`: the estimate is at its bound).
pub const MASS_WINDUP_RHOS: f64 = 5.0;

/// The estimate counts as pinned at a bound after this long outside the band, s.
pub const BOUND_WARNING_AFTER: f64 = 1.0;

/// Floor of the prediction-error normalisation `phi^2 + PHI_FLOOR^2`, N (the regressor is
/// the body weight, about 3 kN, so this only guards the division).
pub const PHI_FLOOR: f64 = 1.0;

/// `pe_accel = auto`: the measured rate has "moved" once it left its first sample's value
/// by this much, m/s (a body accelerometer then reads non-zero: the rate changed).
pub const AUTO_X2_MOVED: f64 = 0.01;

/// `pe_accel = auto`: `a_s` reading exactly 0.0 this long after the rate moved means it
/// is not connected, s (longer than any sensor or connection delay it could sit behind).
pub const AUTO_ACCEL_WAIT: f64 = 0.2;

/// Per-controller scratch of [`AdaptiveState::step`]: nothing in it is state (a restored
/// controller starts with an empty one and computes the same), so any two compare equal.
#[derive(Debug, Clone, Default)]
pub struct AdaptiveScratch {
    /// The network basis of the step (filled when the weight update needs it).
    basis: Vec<f64>,
    /// No network weight is `-0.0` (checked once; see [`AdaptiveState::step`]).
    pub(super) no_negative_zero_weight: Option<bool>,
    /// The valve model's orifice constants.
    open_flow: Option<OpenFlowConstants>,
}

impl PartialEq for AdaptiveScratch {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// Integrator and estimator states of the adaptive law.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AdaptiveState {
    /// `e_n = integral of e1 dt`, m s.
    pub e_n: f64,
    /// Estimate of `w = 1/m_s`, 1/kg (before projection).
    pub w_hat: f64,
    pub delay: DelayLine,
    /// States of the robust-estimation additions (docs/control.md).
    pub robust: RobustState,
}

/// States of the robust-estimation additions. Filters start at the first sample's values.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RobustState {
    /// Filters initialised (first sample seen).
    pub started: bool,
    /// Two-stage low-pass of the regressor `S`, N.
    pub phi: [f64; 2],
    /// Two-stage low-pass of the acceleration source: `a_s` (m/s^2) or `x2` (m/s).
    pub acc: [f64; 2],
    /// Feedback low-pass of `S` (filter scope `feedback`), N.
    pub s_fb: f64,
    /// Leakage target of `w_hat`: its start value, 1/kg.
    pub w0: f64,
    /// Network weights as trained (leakage target and centre of the weight bound).
    pub w_trained: Vec<f64>,
    /// Consecutive steps with `w_hat` outside the projection band.
    pub outside_steps: u64,
    /// Time spent outside the band in those steps, s.
    pub outside_time: f64,
    /// A pinned-estimate warning was given: bit 0 for m_min, bit 1 for m_max.
    pub warned: u8,
    /// `(corner * h, coefficient)` of the prediction-error filter (the step rarely
    /// changes; `exp` is slow).
    pub pe_coef: (f64, f64),
    /// `pe_accel = auto`: `a_s` has read something other than 0.0 (it is connected).
    #[serde(default)]
    pub a_s_seen: bool,
    /// `pe_accel = auto`: fell back to the rate derivative (`a_s` unconnected).
    #[serde(default)]
    pub accel_fallback: bool,
    /// `pe_accel = auto`: the estimators' `x2` at the first sample, m/s.
    #[serde(default)]
    pub x2_first: f64,
    /// `pe_accel = auto`: steps since `x2` first left `x2_first` by [`AUTO_X2_MOVED`].
    #[serde(default)]
    pub moved_steps: u64,
    /// `pe_smooth_hz`: the smooth-road filters of `S` and of the rate, and their
    /// coefficient, beside `phi`, `acc` and `pe_coef` (the rough-road ones).
    #[serde(default)]
    pub phi_smooth: [f64; 2],
    #[serde(default)]
    pub acc_smooth: [f64; 2],
    #[serde(default)]
    pub pe_coef_smooth: (f64, f64),
}

/// Everything the law computes at one sample.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct AdaptiveSample {
    pub u: f64,
    pub e1: f64,
    pub e2: f64,
    pub e3: f64,
    pub z_a: f64,
    pub f_delta_hat: f64,
    pub m_s_hat: f64,
    /// Estimated body acceleration `p(w_hat) S - g`, m/s^2.
    pub a_hat: f64,
    /// Model's tanh damper force at the measured state, N.
    pub f_damper_model: f64,
    pub duties: Duties,
    /// Whether `e_n` was held this step (anti-windup).
    pub e_n_frozen: bool,
}

/// Measured (possibly filtered) signals the law uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measured {
    /// Height and rate the feedback uses (filtered when the measurement filter is on).
    pub x1: f64,
    pub x2: f64,
    pub x3: f64,
    /// Spring air temperature used by the model (measured or nominal), K.
    pub t_air: f64,
    /// Heat flow estimate into the spring, W (0 without a temperature input).
    pub q_dot_hat: f64,
    /// Height and rate the estimators use (equal to `x1, x2` unless the filter feeds the
    /// feedback only).
    pub x1_est: f64,
    pub x2_est: f64,
    /// Filter scope `feedback`: the per-step coefficient of the low-pass on `S`.
    pub feedback_filter: Option<f64>,
    /// Body acceleration input, m/s^2.
    pub a_s: f64,
    /// Roughness scheduling (docs/control.md): `Some(sigma)`, 0 smooth .. 1 rough, the
    /// share of the filtered `S` in the feedback's `S`; `None`: off.
    pub schedule: Option<f64>,
    /// Backstepping gains of this step (`k1, k2, k3`, blended by the schedule).
    pub k: [f64; 3],
}

impl AdaptiveState {
    pub fn new(m_s_hat0: f64) -> Self {
        AdaptiveState {
            e_n: 0.0,
            w_hat: 1.0 / m_s_hat0,
            delay: DelayLine::default(),
            robust: RobustState {
                w0: 1.0 / m_s_hat0,
                ..RobustState::default()
            },
        }
    }

    /// One controller step: computes `u` and the duties from the sample, then advances
    /// `e_n`, `w_hat`, `W_hat` and the delay line once by `h` (explicit Euler: the
    /// derivatives are those at the sample). With every robust-estimation switch off the
    /// arithmetic is the paper's law's, operation for operation.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        p: &ControllerParams,
        valves: &ValveModel,
        mut network: Option<&mut RbfNetwork>,
        scratch: &mut AdaptiveScratch,
        m: &Measured,
        r: &Reference,
        h: f64,
        warnings: &mut Vec<String>,
    ) -> Result<AdaptiveSample, ControlError> {
        let proj = Projection::from_masses(p.m_min, p.m_max, p.rho);
        let gas = &p.gas;
        let abar = p.a_as * p.s_p; // N/bar
        let (x1, x2, x3) = (m.x1, m.x2, m.x3);
        let (x1e, x2e) = (m.x1_est, m.x2_est);

        // Nominal damper force, the paper's tanh model, at the estimators' (x1, x2).
        let k = p.damper.coefficients(p.damper_current);
        let s1 = smoothed_sign(x1e, p.sign_width);
        let th = (k.alpha * x2e + k.beta * s1).tanh();
        let f_d = k.f * th + k.c * x2e;
        let f_as = abar * (x3 - p.p_atm);

        // Backstepping errors (eq. 16-31) that do not depend on the network.
        let [k1, k2, k3] = m.k;
        let ac = p.alpha_c;
        let e1 = x1 - r.x_d;
        let e1_dot = x2 - r.x_d_dot;
        let xi = self.e_n + ac * e1;
        let xi_dot = e1 + ac * e1_dot;
        let eta = ac * xi + e1;
        let eta_dot = ac * xi_dot + e1_dot;
        let e2 = e1_dot + k1 * eta + xi;

        // The estimators' e2: from the raw signals when the filter feeds the feedback only.
        let e2_est = if m.feedback_filter.is_some() {
            let e1r = x1e - r.x_d;
            let xir = self.e_n + ac * e1r;
            (x2e - r.x_d_dot) + k1 * (ac * xir + e1r) + xir
        } else {
            e2
        };
        // Dead zone: no tracking-driven adaptation while |e2| is inside it (continuous).
        let e2_adapt = if p.e2_dead_zone > 0.0 {
            let excess = e2_est.abs() - p.e2_dead_zone;
            if excess > 0.0 {
                excess.copysign(e2_est)
            } else {
                0.0
            }
        } else {
            e2_est
        };
        // Leakage factor (sigma-, or with e-modification sigma*|e2|).
        let leak_scale = if p.leak_e_mod { e2_est.abs() } else { 1.0 };
        let adapt = p.adaptation && network.is_some();
        let w_rate = if adapt {
            -p.gamma_w * e2_adapt / p.m_min
        } else {
            0.0
        };
        // The weight update of this step leaves every weight as it is when its rate is
        // zero (the dead zone) without leakage: `w + 0 h` is `w` and the bound holds it
        // where it is, except that `-0.0 + 0.0` is `+0.0`, and a weight can only become
        // `-0.0` from `-0.0`. Then neither the basis nor the update is computed.
        let weights_hold = adapt && p.sigma_nn <= 0.0 && h * w_rate == 0.0 && {
            let net = network.as_deref();
            *scratch.no_negative_zero_weight.get_or_insert_with(|| {
                net.is_some_and(|n| {
                    n.weights()
                        .iter()
                        .all(|w| w.to_bits() != (-0.0f64).to_bits())
                })
            })
        };

        // Network term.
        let mut eval = Evaluation::default();
        let basis = &mut scratch.basis;
        if let Some(net) = network.as_deref_mut() {
            basis.resize(net.len(), 0.0);
            let chi = net.scale(x1e, x2e, p.damper_current);
            eval = net.evaluate_cached(&chi, basis, !weights_hold);
        }
        let f_delta_hat = eval.output;
        // `S` as measured (the estimators' regressor).
        let s_est = f_as - f_d - f_delta_hat;

        // First sample: filters start at rest at the sampled values.
        let rb = &mut self.robust;
        if !rb.started {
            rb.started = true;
            rb.phi = [s_est; 2];
            rb.acc = match p.pe_accel {
                AccelSource::Input | AccelSource::Auto => [m.a_s; 2],
                AccelSource::RateDerivative => [x2e; 2],
            };
            rb.phi_smooth = rb.phi;
            rb.acc_smooth = rb.acc;
            rb.x2_first = x2e;
            rb.s_fb = s_est;
            if let Some(net) = network.as_deref() {
                if p.sigma_nn > 0.0 || p.nn_weight_bound > 0.0 {
                    rb.w_trained = net.weights().to_vec();
                }
            }
        }
        // The feedback's `S`: low-passed with the filter scope `feedback`.
        let s_fb_next = m.feedback_filter.map(|a| rb.s_fb + a * (s_est - rb.s_fb));
        let s = match (s_fb_next, m.schedule) {
            (Some(f), Some(sigma)) => s_est + sigma * (f - s_est),
            (f, _) => f.unwrap_or(s_est),
        };

        // Backstepping errors (eq. 16-31) with the network term.
        let pw = proj.p(self.w_hat);
        let a_hat = pw * s - p.g;
        let e1_ddot = a_hat - r.x_d_ddot;
        let xi_ddot = e1_dot + ac * e1_ddot;
        let eta_ddot = ac * xi_ddot + e1_ddot;
        let e2_dot = e1_ddot + k1 * eta_dot + xi_dot;
        let z_a = self.delay.integral(p.tau_k);
        let e3 = k2 * e2 + eta + e2_dot + z_a;

        // Estimation laws (eq. 28, 29), with the additions.
        let mut w_hat_dot = p.lambda * e2_adapt * s_est;
        // Prediction error: filtered measured acceleration against the model's, both
        // through the same low-pass F: F[a] + g = w F[S] for a constant mass.
        let mut acc_next = rb.acc;
        let mut phi_next = rb.phi;
        let mut acc_smooth_next = rb.acc_smooth;
        let mut phi_smooth_next = rb.phi_smooth;
        // `auto`: decide (and commit with the other states) whether a_s is connected.
        let mut auto_next = (rb.a_s_seen, rb.accel_fallback, rb.moved_steps);
        let mut acc_prev = rb.acc[1];
        let mut acc_prev_smooth = rb.acc_smooth[1];
        if p.pe_rate > 0.0 && p.pe_accel == AccelSource::Auto && !rb.a_s_seen && !rb.accel_fallback
        {
            if m.a_s != 0.0 {
                auto_next.0 = true;
            } else if rb.moved_steps > 0 || (x2e - rb.x2_first).abs() > AUTO_X2_MOVED {
                auto_next.2 += 1;
                if auto_next.2 as f64 * h >= AUTO_ACCEL_WAIT * (1.0 - 1e-9) {
                    // From here the rate derivative. Its filter starts at rest at this
                    // sample (filtered acceleration 0), so the regressor's filter starts at
                    // the weight the current estimate balances, g/p(w_hat): eps = 0 at the
                    // switch, not the road's instantaneous force (a kick to the estimate).
                    auto_next.1 = true;
                    acc_next = [x2e; 2];
                    acc_prev = x2e;
                    phi_next = [p.g / pw; 2];
                    acc_smooth_next = acc_next;
                    acc_prev_smooth = x2e;
                    phi_smooth_next = phi_next;
                    warnings.push(format!(
                        "pe_accel = auto: input a_s has read exactly 0.0 at every sample since initialization while the measured rate x2 moved by more than {AUTO_X2_MOVED} m/s for {:.3} s ({} steps): a_s is probably not connected. The mass estimator's prediction error now takes the acceleration from the rate derivative (filter corner pe_fallback_hz = {} Hz{}; it sees the wheel's acceleration too, so the estimate is slower and less accurate on a rough road). Connect a body accelerometer to a_s, or set pe_accel = rate_derivative to silence this",
                        auto_next.2 as f64 * h,
                        auto_next.2,
                        p.pe_fallback_hz,
                        if p.pe_smooth_hz > 0.0 {
                            format!(" on a rough road, pe_smooth_hz = {} Hz on a smooth one", p.pe_smooth_hz)
                        } else {
                            String::new()
                        }
                    ));
                }
            }
        }
        let rate_derivative = match p.pe_accel {
            AccelSource::Input => false,
            AccelSource::RateDerivative => true,
            AccelSource::Auto => auto_next.1,
        };
        // `auto` while the rate moves and a_s still reads 0.0: a zero acceleration is then
        // known to be wrong, so the term waits (the filters run on) until a_s shows a
        // signal or the fallback starts. At rest (the rate has not moved) 0 is right.
        let pe_waits =
            p.pe_accel == AccelSource::Auto && !auto_next.0 && !auto_next.1 && auto_next.2 > 0;
        if p.pe_rate > 0.0 {
            let corner = if p.pe_accel == AccelSource::Auto && auto_next.1 {
                p.pe_fallback_hz
            } else {
                p.pe_filter_hz
            };
            let b = pe_coefficient(&mut rb.pe_coef, corner, h);
            let mut rate = pe_update(
                p,
                pw,
                h,
                b,
                s_est,
                if rate_derivative { x2e } else { m.a_s },
                rate_derivative,
                acc_prev,
                &mut phi_next,
                &mut acc_next,
            );
            // With the rate derivative, a second pair of filters at the smooth-road corner;
            // the update is the schedule's blend of the two (each pair alone is the term).
            if let (true, true, Some(sg)) = (rate_derivative, p.pe_smooth_hz > 0.0, m.schedule) {
                let b = pe_coefficient(&mut rb.pe_coef_smooth, p.pe_smooth_hz, h);
                let smooth = pe_update(
                    p,
                    pw,
                    h,
                    b,
                    s_est,
                    x2e,
                    true,
                    acc_prev_smooth,
                    &mut phi_smooth_next,
                    &mut acc_smooth_next,
                );
                // Exact at both ends: sg = 0 gives the smooth pair's term, sg = 1 the other's.
                rate = (1.0 - sg) * smooth + sg * rate;
            }
            if !pe_waits {
                w_hat_dot += rate;
            }
        }
        if p.sigma_mass > 0.0 {
            w_hat_dot -= p.sigma_mass * leak_scale * (self.w_hat - rb.w0);
        }
        let p_dot = proj.dp(self.w_hat) * w_hat_dot;
        let sigma_nn = if adapt && p.sigma_nn > 0.0 && !rb.w_trained.is_empty() {
            p.sigma_nn * leak_scale
        } else {
            0.0
        };

        // F_delta_hat' = W'^T h + W^T (dh/dchi) chi'; chi' from x1' = x2 and x2' ~ a_hat
        // (the model's acceleration, as in the damper term), current constant.
        let mut f_delta_hat_dot = 0.0;
        if let Some(net) = network.as_deref() {
            let chi_dot = net.scale_rate(x2, a_hat, 0.0);
            let g = eval.gradient;
            f_delta_hat_dot = w_rate * eval.basis_sq_sum
                + g[0] * chi_dot[0]
                + g[1] * chi_dot[1]
                + g[2] * chi_dot[2];
            if sigma_nn > 0.0 {
                // (W - W_trained)'h = F_delta_hat - W_trained'h: one pass.
                let trained: f64 = rb
                    .w_trained
                    .iter()
                    .zip(scratch.basis.iter())
                    .map(|(a, b)| a * b)
                    .sum();
                f_delta_hat_dot -= sigma_nn * (f_delta_hat - trained);
            }
        }

        // Rate of the model damper force along the estimated motion (at the feedback's
        // state: with the filter on the feedback only, the filtered one).
        let (s1, th) = if m.feedback_filter.is_some() {
            let s1f = smoothed_sign(x1, p.sign_width);
            (s1f, (k.alpha * x2 + k.beta * s1f).tanh())
        } else {
            (s1, th)
        };
        let sech2 = 1.0 - th * th;
        let mut f_d_dot = k.f * k.alpha * a_hat * sech2 + k.c * a_hat;
        if p.damper_rate_position_term && p.sign_width > 0.0 {
            // s1 = tanh(x1/x_w), so s1' = (1 - s1^2)/x_w * x2.
            f_d_dot += k.f * sech2 * k.beta * (1.0 - s1 * s1) / p.sign_width * x2;
        }

        // Control (eq. 37), bar/s.
        let v_as = valves.volume(x1);
        let bracket = -k3 * e3 - e2 - p_dot * s + r.x_d_dddot
            - k1 * eta_ddot
            - xi_ddot
            - k2 * e2_dot
            - eta_dot;
        let robust = p.d_max * (e3 * abar * p.d_max * pw / p.eps_r).tanh();
        let u = (bracket / pw + f_d_dot + f_delta_hat_dot) / abar - robust
            + gas.gamma * p.a_as * x2 * x3 / v_as
            - (gas.gamma - 1.0) * m.q_dot_hat / (p.s_p * v_as);
        if !u.is_finite() {
            return Err(ControlError::NonFinite(format!(
                "the adaptive law produced u = {u} (e1 = {e1}, e2 = {e2}, e3 = {e3}, w_hat = {})",
                self.w_hat
            )));
        }

        self.delay.check_capacity(h, p.tau_k)?;
        let open_flow = scratch
            .open_flow
            .get_or_insert_with(|| valves.open_flow_constants());
        let duties = valves.duties_with(open_flow, u, x1, x3, m.t_air);
        let e_n_frozen = p.anti_windup && duties.saturated;

        // Advance the integrals once by h.
        let rb = &mut self.robust;
        rb.acc = acc_next;
        rb.phi = phi_next;
        rb.acc_smooth = acc_smooth_next;
        rb.phi_smooth = phi_smooth_next;
        (rb.a_s_seen, rb.accel_fallback, rb.moved_steps) = auto_next;
        if let Some(v) = s_fb_next {
            rb.s_fb = v;
        }
        if !e_n_frozen {
            self.e_n += h * e1;
        }
        self.w_hat += h * w_hat_dot;
        if p.mass_windup_limit {
            let margin = MASS_WINDUP_RHOS * p.rho;
            self.w_hat = self.w_hat.clamp(proj.w_min - margin, proj.w_max + margin);
        }
        if adapt && !weights_hold {
            if let Some(net) = network {
                let bound = if p.nn_weight_bound > 0.0 && !rb.w_trained.is_empty() {
                    p.nn_weight_bound
                } else {
                    f64::INFINITY
                };
                if sigma_nn > 0.0 || bound.is_finite() {
                    // Leakage and the bound in one pass over the weights.
                    let (rate, sig) = (h * w_rate, h * sigma_nn);
                    for ((w, w0), hj) in net
                        .weights_mut()
                        .iter_mut()
                        .zip(&rb.w_trained)
                        .zip(scratch.basis.iter())
                    {
                        let next = *w + rate * hj - sig * (*w - w0);
                        *w = bounded(next, w0 - bound, w0 + bound);
                    }
                } else {
                    net.add_scaled_basis(&scratch.basis, h * w_rate);
                }
            }
        }
        self.delay.push(h, u, p.tau_k);
        Self::watch_bounds(rb, &proj, p, self.w_hat, h, warnings);

        Ok(AdaptiveSample {
            u,
            e1,
            e2,
            e3,
            z_a,
            f_delta_hat,
            m_s_hat: 1.0 / pw,
            a_hat,
            f_damper_model: f_d,
            duties,
            e_n_frozen,
        })
    }
}

impl AdaptiveState {
    /// Counts the time `w_hat` spends outside the projection band and, once it has been
    /// there [`BOUND_WARNING_AFTER`] without a break, warns once per bound: the true mass
    /// is probably outside `[m_min, m_max]` (or the estimator drifts), and the law is
    /// running on the bound's mass.
    fn watch_bounds(
        rb: &mut RobustState,
        proj: &Projection,
        p: &ControllerParams,
        w_hat: f64,
        h: f64,
        warnings: &mut Vec<String>,
    ) {
        // Above the band in w is below m_min.
        let side = if w_hat > proj.w_max {
            Some((0u8, "lower", "m_min", p.m_min, "below"))
        } else if w_hat < proj.w_min {
            Some((1u8, "upper", "m_max", p.m_max, "above"))
        } else {
            None
        };
        let Some((bit, which, name, value, rel)) = side else {
            rb.outside_steps = 0;
            rb.outside_time = 0.0;
            return;
        };
        rb.outside_steps += 1;
        rb.outside_time += h;
        let mask = 1u8 << bit;
        if rb.warned & mask == 0 && rb.outside_time >= BOUND_WARNING_AFTER * (1.0 - 1e-9) {
            rb.warned |= mask;
            warnings.push(format!(
                "m_s_hat has been held at its {which} bound {name} = {value} kg for {:.3} s ({} steps): the sprung mass is probably {rel} {name} (or the estimator drifts), and the law runs on about {value} kg. Widen [m_min, m_max] = [{}, {}] kg if the load can be {rel} it",
                rb.outside_time, rb.outside_steps, p.m_min, p.m_max
            ));
        }
    }
}

/// `next.clamp(lo, hi)` for `lo <= hi` without `clamp`'s per-call `lo <= hi` assert, which
/// kept the weight loop scalar, in the two comparisons of `minpd` and `maxpd`: above `hi`
/// gives `hi`, below `lo` gives `lo`, ties and NaN give `next` (what `if next < lo { lo }
/// else if next > hi { hi } else { next }` gives, with one instruction fewer per pair).
#[inline(always)]
fn bounded(next: f64, lo: f64, hi: f64) -> f64 {
    let below_hi = if hi < next { hi } else { next };
    if lo > below_hi {
        lo
    } else {
        below_hi
    }
}

/// The coefficient of the prediction-error low-pass at `corner` for a step `h`, cached by
/// `corner * h` (the step rarely changes; `exp` is slow).
fn pe_coefficient(cache: &mut (f64, f64), corner: f64, h: f64) -> f64 {
    let key = corner * h;
    if cache.0 != key {
        *cache = (key, 1.0 - (-2.0 * std::f64::consts::PI * corner * h).exp());
    }
    cache.1
}

/// One step of the prediction-error term's filters (coefficient `b`) on the regressor `S`
/// and the acceleration `source` (`a_s`, or `x2` whose filtered derivative is taken), and
/// the term's contribution to `w_hat'`: F[a] + g = w F[S] for a constant mass.
#[allow(clippy::too_many_arguments)]
fn pe_update(
    p: &ControllerParams,
    pw: f64,
    h: f64,
    b: f64,
    s_est: f64,
    source: f64,
    rate_derivative: bool,
    acc_prev: f64,
    phi_f: &mut [f64; 2],
    acc_f: &mut [f64; 2],
) -> f64 {
    phi_f[0] += b * (s_est - phi_f[0]);
    phi_f[1] += b * (phi_f[0] - phi_f[1]);
    acc_f[0] += b * (source - acc_f[0]);
    acc_f[1] += b * (acc_f[0] - acc_f[1]);
    let acc = if rate_derivative {
        // F[x2'] = (F[x2])' : the step's difference of the filtered rate.
        (acc_f[1] - acc_prev) / h
    } else {
        acc_f[1]
    };
    let phi = phi_f[1];
    let eps = acc + p.g - pw * phi;
    p.pe_rate * phi * eps / (phi * phi + PHI_FLOOR * PHI_FLOOR)
}

#[cfg(test)]
mod tests {
    use super::bounded;

    #[test]
    fn bounded_is_the_written_out_clamp_bit_for_bit() {
        let specials = [
            f64::NEG_INFINITY,
            -50.0,
            -1.5,
            -f64::MIN_POSITIVE,
            -0.0,
            0.0,
            5e-324,
            1.5,
            50.0,
            f64::INFINITY,
            f64::NAN,
        ];
        let mut checked = 0;
        for &lo in &specials[..10] {
            for &hi in &specials[..10] {
                if lo > hi {
                    continue;
                }
                for &next in &specials {
                    let want = if next < lo {
                        lo
                    } else if next > hi {
                        hi
                    } else {
                        next
                    };
                    let got = bounded(next, lo, hi);
                    assert_eq!(got.to_bits(), want.to_bits(), "{next} in [{lo}, {hi}]");
                    checked += 1;
                }
            }
        }
        assert!(checked > 500);
    }
}
