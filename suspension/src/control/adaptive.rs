//! The paper's adaptive RBFNN backstepping law with delay compensation (controller.md
//! section 3, paper eq. 16-37), its mass estimator (eq. 28, through the projection of
//! eq. 23), the online adaptation of the network weights (eq. 29) and the delay
//! compensator `z_a` (eq. 25).

use super::duty::{Duties, ValveModel};
use super::projection::Projection;
use super::reference::Reference;
use super::{ControlError, ControllerParams};
use crate::damper_tanh::smoothed_sign;
use crate::rbf::{Evaluation, RbfNetwork};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Polycarpou's constant: `0 <= |x| - x tanh(x/eps) <= 0.2785 eps`. It bounds the robust
/// term's residual in the Lyapunov derivative (`V3' <= ... + 0.2785 eps_r`); the law itself
/// uses `tanh(. / eps_r)` (the paper prints 0.2875, 0.2758 and 0.2785).
pub const POLYCARPOU_KAPPA: f64 = 0.2785;

/// Most entries the delay line may hold (bounded memory): `tau_k / h` above this is refused.
pub const MAX_DELAY_ENTRIES: usize = 1 << 16;

/// The recorded `u` of the recent steps: `(duration, u)` pairs, newest at the back,
/// covering at least the last `tau_k` once that much time has passed.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DelayLine {
    entries: VecDeque<(f64, f64)>,
}

impl DelayLine {
    /// `integral of u over [t - tau, t]`, with `u = 0` before the first step. Summed newest
    /// first over at most `tau/h + 1` entries, so no running sum drifts.
    pub fn integral(&self, tau: f64) -> f64 {
        let mut remaining = tau;
        let mut sum = 0.0;
        for &(dur, u) in self.entries.iter().rev() {
            if remaining <= 0.0 {
                break;
            }
            let take = dur.min(remaining);
            sum += u * take;
            remaining -= dur;
        }
        sum
    }

    /// Records `u` held for `dur` and forgets what lies wholly before `t - tau`.
    pub fn push(&mut self, dur: f64, u: f64, tau: f64) {
        self.entries.push_back((dur, u));
        // Drop the oldest entry while the newer ones still cover tau.
        let mut newer: f64 = self.entries.iter().skip(1).map(|e| e.0).sum();
        while self.entries.len() > 1 && newer >= tau {
            self.entries.pop_front();
            newer -= self.entries[0].0;
        }
    }

    /// Refuses a step size that would need more than [`MAX_DELAY_ENTRIES`] records.
    pub fn check_capacity(&self, dur: f64, tau: f64) -> Result<(), ControlError> {
        if tau / dur > (MAX_DELAY_ENTRIES - 1) as f64 {
            return Err(ControlError::Config(format!(
                "tau_k = {tau} s with steps of {dur} s needs more than {MAX_DELAY_ENTRIES} recorded values of u (bounded memory); use a larger step or a smaller tau_k"
            )));
        }
        Ok(())
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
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
    pub x1: f64,
    pub x2: f64,
    pub x3: f64,
    /// Spring air temperature used by the model (measured or nominal), K.
    pub t_air: f64,
    /// Heat flow estimate into the spring, W (0 without a temperature input).
    pub q_dot_hat: f64,
}

impl AdaptiveState {
    pub fn new(m_s_hat0: f64) -> Self {
        AdaptiveState {
            e_n: 0.0,
            w_hat: 1.0 / m_s_hat0,
            delay: DelayLine::default(),
        }
    }

    /// One controller step: computes `u` and the duties from the sample, then advances
    /// `e_n`, `w_hat`, `W_hat` and the delay line once by `h` (explicit Euler: the
    /// derivatives are those at the sample).
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        p: &ControllerParams,
        valves: &ValveModel,
        network: Option<&mut RbfNetwork>,
        basis: &mut Vec<f64>,
        m: &Measured,
        r: &Reference,
        h: f64,
    ) -> Result<AdaptiveSample, ControlError> {
        let proj = Projection::from_masses(p.m_min, p.m_max, p.rho);
        let gas = &p.gas;
        let abar = p.a_as * p.s_p; // N/bar
        let (x1, x2, x3) = (m.x1, m.x2, m.x3);

        // Nominal damper force, the paper's tanh model at (x1, x2).
        let k = p.damper.coefficients(p.damper_current);
        let s1 = smoothed_sign(x1, p.sign_width);
        let th = (k.alpha * x2 + k.beta * s1).tanh();
        let f_d = k.f * th + k.c * x2;
        let f_as = abar * (x3 - p.p_atm);

        // Network term.
        let mut eval = Evaluation::default();
        if let Some(net) = network.as_deref() {
            basis.resize(net.len(), 0.0);
            let chi = net.scale(x1, x2, p.damper_current);
            eval = net.evaluate(&chi, basis);
        }
        let f_delta_hat = eval.output;
        let s = f_as - f_d - f_delta_hat;

        // Backstepping errors (eq. 16-31).
        let ac = p.alpha_c;
        let e1 = x1 - r.x_d;
        let e1_dot = x2 - r.x_d_dot;
        let xi = self.e_n + ac * e1;
        let xi_dot = e1 + ac * e1_dot;
        let eta = ac * xi + e1;
        let eta_dot = ac * xi_dot + e1_dot;
        let e2 = e1_dot + p.k1 * eta + xi;
        let pw = proj.p(self.w_hat);
        let a_hat = pw * s - p.g;
        let e1_ddot = a_hat - r.x_d_ddot;
        let xi_ddot = e1_dot + ac * e1_ddot;
        let eta_ddot = ac * xi_ddot + e1_ddot;
        let e2_dot = e1_ddot + p.k1 * eta_dot + xi_dot;
        let z_a = self.delay.integral(p.tau_k);
        let e3 = p.k2 * e2 + eta + e2_dot + z_a;

        // Estimation laws (eq. 28, 29).
        let w_hat_dot = p.lambda * e2 * s;
        let p_dot = proj.dp(self.w_hat) * w_hat_dot;
        let adapt = p.adaptation && network.is_some();
        let w_rate = if adapt {
            -p.gamma_w * e2 / p.m_min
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
        }

        // Rate of the model damper force along the estimated motion.
        let sech2 = 1.0 - th * th;
        let mut f_d_dot = k.f * k.alpha * a_hat * sech2 + k.c * a_hat;
        if p.damper_rate_position_term && p.sign_width > 0.0 {
            // s1 = tanh(x1/x_w), so s1' = (1 - s1^2)/x_w * x2.
            f_d_dot += k.f * sech2 * k.beta * (1.0 - s1 * s1) / p.sign_width * x2;
        }

        // Control (eq. 37), bar/s.
        let v_as = valves.volume(x1);
        let bracket = -p.k3 * e3 - e2 - p_dot * s + r.x_d_dddot
            - p.k1 * eta_ddot
            - xi_ddot
            - p.k2 * e2_dot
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
        let duties = valves.duties(u, x1, x3, m.t_air);
        let e_n_frozen = p.anti_windup && duties.saturated;

        // Advance the integrals once by h.
        if !e_n_frozen {
            self.e_n += h * e1;
        }
        self.w_hat += h * w_hat_dot;
        if adapt {
            if let Some(net) = network {
                net.add_scaled_basis(basis, h * w_rate);
            }
        }
        self.delay.push(h, u, p.tau_k);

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
