//! The plant's MR damper models (plant.md section 4). Positive force resists extension.
//! The tanh model itself is `crate::damper_tanh`; here are the two "true" dampers and the
//! coil lag they share.

use super::params::{DamperModel, PlantParams};
use crate::damper_tanh::{TanhCoefficients, TanhDamper};
use serde::{Deserialize, Serialize};

/// The sign bit of an `f64`.
const SIGN_BIT: u64 = 1 << 63;

/// Force of the damper and the rates of its two internal states.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DamperRates {
    /// Damper force, N.
    pub force: f64,
    /// Rate of the hysteresis state (`zeta_f` 1/s, or Bouc-Wen `zeta` m/s).
    pub dzeta: f64,
    /// Rate of the effective coil current, A/s.
    pub di_eff: f64,
}

/// `tanh` through `exp` (`expm1` near 0, where `1 - e^-2|x|` would cancel): within a few
/// ulps of libm's `tanh` and several times faster; libm's `tanh` dominated the step time.
#[inline]
pub fn fast_tanh(x: f64) -> f64 {
    let a = x.abs();
    if a > 20.0 {
        return x.signum();
    }
    if a < 0.55 {
        let e = (2.0 * x).exp_m1();
        return e / (e + 2.0);
    }
    let e = (-2.0 * a).exp();
    ((1.0 - e) / (1.0 + e)).copysign(x)
}

/// Current-dependent coefficients of the smooth model at one effective current.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoilTerms {
    pub i_eff: f64,
    pub k: TanhCoefficients,
    pub f_s: f64,
}

/// The damper of a plant: the model choice and its constants (reciprocals precomputed:
/// divisions were a visible part of the step time).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Damper {
    pub model: DamperModel,
    pub tanh: TanhDamper,
    i_sat: f64,
    inv_i_sat: f64,
    r_alpha: f64,
    inv_x_w: f64,
    k_acc: f64,
    f_friction: f64,
    inv_x_f: f64,
    eta_c: f64,
    a_bw: f64,
    inv_z_max: f64,
    beta_bw: f64,
    gamma_bw: f64,
}

impl Damper {
    pub fn new(p: &PlantParams) -> Damper {
        Damper {
            model: p.damper_model,
            tanh: p.damper_tanh,
            i_sat: p.i_sat,
            inv_i_sat: 1.0 / p.i_sat,
            r_alpha: p.r_alpha,
            inv_x_w: 1.0 / p.x_w,
            k_acc: p.k_acc,
            f_friction: p.f_friction,
            inv_x_f: 1.0 / p.x_f,
            eta_c: p.eta_c,
            a_bw: p.a_bw,
            inv_z_max: 1.0 / p.z_max,
            beta_bw: p.beta_bw,
            gamma_bw: p.gamma_bw,
        }
    }

    /// Coil lag `di_eff/dt = -eta_c (i_eff - I)`.
    #[inline]
    pub fn coil_lag_rate(&self, i_eff: f64, i_cmd: f64) -> f64 {
        -self.eta_c * (i_eff - i_cmd)
    }

    /// Saturated yield force `f_s(i) = f2 + f1 I_sat tanh(i / I_sat)`, N.
    #[inline]
    pub fn saturated_yield_force(&self, i_eff: f64) -> f64 {
        self.tanh.f2 + self.tanh.f1 * self.i_sat * fast_tanh(i_eff * self.inv_i_sat)
    }

    /// The current-dependent part of the smooth model at one current.
    #[inline]
    pub fn coil_terms(&self, i_eff: f64) -> CoilTerms {
        CoilTerms {
            i_eff,
            k: self.tanh.coefficients(i_eff),
            f_s: self.saturated_yield_force(i_eff),
        }
    }

    /// Smooth hysteretic model (b): force and seal-friction rate `dzeta_f/dt`.
    #[inline]
    pub fn smooth_hysteretic(
        &self,
        delta: f64,
        delta_dot: f64,
        zeta_f: f64,
        i_eff: f64,
    ) -> (f64, f64) {
        self.smooth_hysteretic_with(delta, delta_dot, zeta_f, &self.coil_terms(i_eff))
    }

    /// As `smooth_hysteretic`, with the current-dependent terms given.
    #[inline(always)]
    pub fn smooth_hysteretic_with(
        &self,
        delta: f64,
        delta_dot: f64,
        zeta_f: f64,
        coil: &CoilTerms,
    ) -> (f64, f64) {
        let position = self.position_term(delta);
        self.smooth_hysteretic_at(delta, delta_dot, zeta_f, coil, position)
    }

    /// The smooth model's soft pre-yield term `tanh(delta / x_w)`: it depends on the
    /// deflection only, so an integrator can compute it ahead (the deflection of an RK
    /// stage is known one stage before its velocity).
    #[inline(always)]
    pub fn position_term(&self, delta: f64) -> f64 {
        fast_tanh(delta * self.inv_x_w)
    }

    /// As `smooth_hysteretic_with`, with `position = position_term(delta)` given.
    #[inline(always)]
    pub fn smooth_hysteretic_at(
        &self,
        delta: f64,
        delta_dot: f64,
        zeta_f: f64,
        coil: &CoilTerms,
        position: f64,
    ) -> (f64, f64) {
        let (k, f_s) = (&coil.k, coil.f_s);
        let force = f_s * fast_tanh(self.r_alpha * k.alpha * delta_dot + k.beta * position)
            + k.c * delta_dot
            + self.k_acc * delta
            + self.f_friction * zeta_f;
        // sign(delta_dot) * zeta|zeta|; at delta_dot = 0 the rate is 0 whatever the sign.
        // `delta_dot.signum() * zeta_f` is zeta_f with its sign flipped when delta_dot's
        // sign bit is set (signum is +-1, also at +-0, and a product with -1 is an exact
        // negation), formed here without signum's NaN select; a NaN delta_dot makes the
        // rate NaN through its first factor either way.
        let signed_zeta = f64::from_bits(zeta_f.to_bits() ^ (delta_dot.to_bits() & SIGN_BIT));
        let dzeta = (delta_dot * self.inv_x_f) * (1.0 - signed_zeta * zeta_f.abs());
        (force, dzeta)
    }

    /// Bouc-Wen model (c): force and `dzeta/dt` (m/s).
    #[inline]
    pub fn bouc_wen(&self, delta_dot: f64, zeta: f64, i_eff: f64) -> (f64, f64) {
        let k = self.tanh.coefficients(i_eff);
        let force = k.c * delta_dot + k.f * self.inv_z_max * zeta;
        let dzeta = self.a_bw * delta_dot
            - self.beta_bw * delta_dot * zeta * zeta
            - self.gamma_bw * delta_dot.abs() * zeta * zeta.abs();
        (force, dzeta)
    }

    /// Force and state rates for the chosen model. The tanh model uses the commanded
    /// current directly (it is the paper's model, without coil dynamics).
    #[inline]
    pub fn rates(
        &self,
        delta: f64,
        delta_dot: f64,
        zeta: f64,
        i_eff: f64,
        i_cmd: f64,
    ) -> DamperRates {
        self.rates_cached(delta, delta_dot, zeta, i_eff, i_cmd, None)
    }

    /// As `rates`; `steady` holds the coil terms at `i_eff` when the caller knows that
    /// `i_eff` equals that value exactly (a settled coil), which saves a `tanh`.
    #[inline(always)]
    pub fn rates_cached(
        &self,
        delta: f64,
        delta_dot: f64,
        zeta: f64,
        i_eff: f64,
        i_cmd: f64,
        steady: Option<&CoilTerms>,
    ) -> DamperRates {
        let position = self.position_term_of_model(delta);
        self.rates_at(delta, delta_dot, zeta, i_eff, i_cmd, steady, position)
    }

    /// `rates_at` of the smooth hysteretic model (for a caller that knows the model).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn smooth_rates_at(
        &self,
        delta: f64,
        delta_dot: f64,
        zeta: f64,
        i_eff: f64,
        i_cmd: f64,
        steady: Option<&CoilTerms>,
        position: f64,
    ) -> DamperRates {
        let di_eff = self.coil_lag_rate(i_eff, i_cmd);
        let computed;
        let coil = match steady {
            Some(c) if c.i_eff == i_eff => c,
            _ => {
                computed = self.coil_terms(i_eff);
                &computed
            }
        };
        let (force, dzeta) = self.smooth_hysteretic_at(delta, delta_dot, zeta, coil, position);
        DamperRates {
            force,
            dzeta,
            di_eff,
        }
    }

    /// `position_term(delta)` for the smooth model, 0 (unused) for the others.
    #[inline(always)]
    pub fn position_term_of_model(&self, delta: f64) -> f64 {
        match self.model {
            DamperModel::SmoothHysteretic => self.position_term(delta),
            DamperModel::Tanh | DamperModel::BoucWen => 0.0,
        }
    }

    /// As `rates_cached`, with `position = position_term_of_model(delta)` given.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn rates_at(
        &self,
        delta: f64,
        delta_dot: f64,
        zeta: f64,
        i_eff: f64,
        i_cmd: f64,
        steady: Option<&CoilTerms>,
        position: f64,
    ) -> DamperRates {
        let di_eff = self.coil_lag_rate(i_eff, i_cmd);
        let (force, dzeta) = match self.model {
            DamperModel::Tanh => (self.tanh.force(delta, delta_dot, i_cmd, 0.0), 0.0),
            DamperModel::SmoothHysteretic => {
                return self.smooth_rates_at(delta, delta_dot, zeta, i_eff, i_cmd, steady, position)
            }
            DamperModel::BoucWen => self.bouc_wen(delta_dot, zeta, i_eff),
        };
        DamperRates {
            force,
            dzeta,
            di_eff,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_hysteretic_against_hand_value() {
        let p = PlantParams::default();
        // i = 1 A, delta = 1 mm, delta_dot = 0.1 m/s, zeta_f = 0.5.
        // alpha = 1.8506 + 100.48 = 102.3306, beta = 0.0819 + 0.5245 = 0.6064,
        // c = 651.23 + 438.3 = 1089.53, f_s = 32.8981 + 160.88*2.5*tanh(0.4).
        let f_s = 32.8981 + 160.88 * 2.5 * 0.379_948_962_255_224_9_f64;
        let arg = 0.8 * 102.3306 * 0.1 + 0.6064 * 0.462_117_157_260_009_8_f64; // tanh(0.5)
        let hand = f_s * arg.tanh() + 1089.53 * 0.1 + 1000.0 * 1e-3 + 5.0 * 0.5;
        let (f, dz) = Damper::new(&p).smooth_hysteretic(1e-3, 0.1, 0.5, 1.0);
        assert!((f - hand).abs() < 1e-9, "{f} vs {hand}");
        // dzeta = (0.1/2e-4) * (1 - 0.25) = 375.
        assert!((dz - 375.0).abs() < 1e-9, "{dz}");
        // At rest at the design position with no friction memory: no force.
        assert_eq!(
            Damper::new(&p).smooth_hysteretic(0.0, 0.0, 0.0, 0.0),
            (0.0, 0.0)
        );
    }

    #[test]
    fn bouc_wen_against_hand_value_and_saturates_at_z_max() {
        let p = Damper::new(&PlantParams::default());
        // i = 2 A: c = 651.23*2 + 438.3 = 1740.76, f = 160.88*2 + 32.8981 = 354.6581.
        let (f, dz) = p.bouc_wen(0.05, 1e-3, 2.0);
        let hand_f = 1740.76 * 0.05 + 354.6581 / 2.5e-3 * 1e-3;
        let hand_dz = 100.0 * 0.05 - 8e6 * 0.05 * 1e-6 - 8e6 * 0.05 * 1e-6;
        assert!((f - hand_f).abs() < 1e-9, "{f} vs {hand_f}");
        assert!((dz - hand_dz).abs() < 1e-12, "{dz} vs {hand_dz}");
        // z_max is the fixed point under steady motion of either sign.
        for v in [0.3, -0.3] {
            let zm = 2.5e-3 * f64::signum(v);
            assert!(p.bouc_wen(v, zm, 0.0).1.abs() < 1e-12);
        }
        // Integrate from zeta = 0 at 0.1 m/s (fine RK4): zeta -> z_max, never beyond.
        let v = 0.1;
        let rate = |z: f64| p.bouc_wen(v, z, 0.0).1;
        let (mut z, h) = (0.0f64, 1e-6);
        let mut peak = 0.0f64;
        for _ in 0..5000 {
            let k1 = rate(z);
            let k2 = rate(z + 0.5 * h * k1);
            let k3 = rate(z + 0.5 * h * k2);
            let k4 = rate(z + h * k3);
            z += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            peak = peak.max(z);
        }
        assert!(
            (z - 2.5e-3).abs() < 1e-9,
            "zeta after 0.5 mm of travel: {z}"
        );
        assert!(peak <= 2.5e-3 * (1.0 + 1e-12), "{peak}");
        // The saturated force is the yield force f(i): 32.8981 N at 0 A.
        let (f_sat, _) = p.bouc_wen(0.0, z, 0.0);
        assert!((f_sat - 32.8981).abs() < 1e-4, "{f_sat}");
    }

    #[test]
    fn fast_tanh_matches_libm() {
        let mut worst = 0.0f64;
        for i in -4000..=4000 {
            let x = i as f64 * 0.01;
            let (a, b) = (fast_tanh(x), x.tanh());
            worst = worst.max((a - b).abs() / b.abs().max(1e-300));
        }
        for x in [1e-300, 1e-12, 1e-6, -3e-9] {
            assert!((fast_tanh(x) - x.tanh()).abs() <= 4.0 * f64::EPSILON * x.abs());
        }
        assert_eq!(fast_tanh(0.0), 0.0);
        assert!(worst < 4.0 * f64::EPSILON, "{worst:e}");
    }

    #[test]
    fn coil_lag_and_tanh_dispatch() {
        let mut p = PlantParams::default();
        assert!((Damper::new(&p).coil_lag_rate(0.5, 2.0) - 190.0 * 1.5).abs() < 1e-12);
        p.damper_model = DamperModel::Tanh;
        // Tanh uses the commanded current: 1 A, delta > 0, delta_dot = 0.2.
        let hand = 193.7781 * (102.3306f64 * 0.2 + 0.6064).tanh() + 1089.53 * 0.2;
        let r = Damper::new(&p).rates(0.01, 0.2, 0.7, 0.0, 1.0);
        assert!((r.force - hand).abs() < 1e-9, "{} vs {hand}", r.force);
        assert_eq!(r.dzeta, 0.0);
    }
}
