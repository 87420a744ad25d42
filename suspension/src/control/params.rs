//! [`ControllerParams`]: every gain, constant and option of the controller, their
//! defaults (controller.md section 8), their FMU names and the range checks on parameters
//! and inputs.

use super::duty::ValveModel;
use super::hmpc::{HmpcDamping, HmpcModel};
use super::{AccelSource, FilterScope, Law, ReferenceMode};
use crate::damper_tanh::TanhDamper;
use crate::gas::{Gas, G, PA_PER_BAR, P_ATM_PA};
use crate::orifice::Orifice;
use crate::ranges::{controller_range, Range};
use serde::{Deserialize, Serialize};

/// Every gain, constant and option of the controller. `Default` holds the defaults of
/// controller.md section 8 (the one place they live). Units: SI, pressures in bar
/// absolute, pressure rates in bar/s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerParams {
    pub law: Law,

    // The controller's model of the suspension (plant.md section 9).
    /// Air spring effective area `A_as`, m^2.
    pub a_as: f64,
    /// Spring design height `h0`, m.
    pub h0: f64,
    /// Atmospheric pressure, bar.
    pub p_atm: f64,
    /// Pa per bar `s_p`.
    pub s_p: f64,
    /// Gravity, m/s^2.
    pub g: f64,
    pub gas: Gas,
    /// Tanh damper model coefficients (Table 2).
    pub damper: TanhDamper,
    /// Damper current, A: passed through to the `damper_current` output and used by the
    /// model.
    pub damper_current: f64,
    /// `x_w` of `s(x1) = tanh(x1/x_w)`, m; 0 gives the paper's `sign(x1)`.
    pub sign_width: f64,
    /// Include `beta s'(x1) x2` in the model damper force rate (the exact derivative of the
    /// smoothed model; spec formula has only the velocity part). No effect when
    /// `sign_width = 0`.
    pub damper_rate_position_term: bool,

    // Valve model (section 6).
    /// Reservoir pressure `P_r`, bar absolute.
    pub p_reservoir: f64,
    /// Reservoir air temperature `T_s`, K.
    pub t_supply: f64,
    /// Nominal spring air temperature `T_nom`, K (outflow conversion, quasi-static hmpc).
    pub t_nominal: f64,
    /// Valve orifice (`C_q`, `S_x`, `r_lam`).
    pub orifice: Orifice,

    // Reference (section 2).
    pub reference_mode: ReferenceMode,
    /// Corner of the fourth-order setpoint filter, rad/s.
    pub omega_ref: f64,
    /// Rate limit in front of the filter, m/s (0: off).
    pub ref_rate_limit: f64,
    /// Preview: the adaptive law tracks the reference this far ahead, s (0: off;
    /// docs/control.md section 4d). The `x_d` outputs stay the reference itself.
    #[serde(default)]
    pub ref_lead: f64,
    /// The baselines' previews, s (0: off). Unlike the filter corner and the band, no
    /// fallback to `ref_lead`: a preview is part of each law's own design.
    #[serde(default)]
    pub pi_ref_lead: f64,
    #[serde(default)]
    pub hmpc_ref_lead: f64,
    /// Start the filter at the first measured height (bumpless), not at the setpoint.
    pub ref_start_at_measured: bool,

    /// First-order low-pass on `x1, x2`, cut-off in Hz (0: off).
    pub meas_filter_hz: f64,
    /// The baselines' own cut-offs of that low-pass, Hz (0: `meas_filter_hz`): each law
    /// runs at the corner it was tuned with (studies/refine5_<law>.json).
    #[serde(default)]
    pub pi_filter_hz: f64,
    #[serde(default)]
    pub hmpc_filter_hz: f64,
    /// Wrong-way interlock, m (0: off): the deflating valve stays shut while the
    /// feedback's height is more than this below `x_d`, the inflating one while more than
    /// this above (every law; on a rough road the feedback's height is the filtered one).
    #[serde(default)]
    pub wrong_way_band: f64,
    /// The baselines' own bands, m (0: `wrong_way_band`), as their filter corners.
    #[serde(default)]
    pub pi_wrong_way_band: f64,
    #[serde(default)]
    pub hmpc_wrong_way_band: f64,
    /// What the low-pass feeds (`All`: today's filter).
    pub meas_filter_scope: FilterScope,

    // Adaptive law (sections 3-5, Table 2).
    pub k1: f64,
    pub k2: f64,
    pub k3: f64,
    pub alpha_c: f64,
    /// Robust term's `eps_r`.
    pub eps_r: f64,
    /// Bound of the pressure disturbance, bar/s.
    pub d_max: f64,
    /// Delay compensator horizon `tau_k`, s.
    pub tau_k: f64,
    /// Mass-estimator gain `lambda` (SI).
    pub lambda: f64,
    /// Projection smoothing `rho`, 1/kg.
    pub rho: f64,
    pub m_min: f64,
    pub m_max: f64,
    /// Start `m_s_hat` from the static balance at the first sample.
    pub static_balance_start: bool,
    /// Start value of `m_s_hat` without the static balance start, kg.
    pub m_s_hat0: f64,
    /// Online adaptation of the network weights (eq. 29).
    pub adaptation: bool,
    /// Weight adaptation gain `gamma_w`.
    pub gamma_w: f64,

    // Robust estimation (docs/control.md). Every one is off by default (the paper's law,
    // bit for bit).
    /// Rate of the prediction-error (composite) term of the mass estimator, 1/s (0: off).
    pub pe_rate: f64,
    /// Acceleration the prediction error compares with.
    pub pe_accel: AccelSource,
    /// Corner of the second-order low-pass applied to both sides of the prediction error,
    /// Hz.
    pub pe_filter_hz: f64,
    /// With `pe_accel = auto`: that corner once the law fell back to the rate derivative
    /// (the wheel's acceleration in `x2'` needs a lower one than an accelerometer), Hz.
    #[serde(default = "default_pe_fallback_hz")]
    pub pe_fallback_hz: f64,
    /// While the acceleration is the rate derivative: the filters' corner on a smooth road,
    /// blended toward the rough-road one (`pe_fallback_hz`, or `pe_filter_hz` with
    /// `pe_accel = rate_derivative`) by the roughness schedule, Hz (0: off, one corner).
    /// On a smooth road `x2'` is nearly the body's acceleration, so it can be fast.
    #[serde(default)]
    pub pe_smooth_hz: f64,
    /// Leakage of `w_hat` toward its start value (sigma-modification), 1/s (0: off).
    pub sigma_mass: f64,
    /// Leakage of the network weights toward their trained values, 1/s (0: off).
    pub sigma_nn: f64,
    /// e-modification: both leakages scaled by `|e2|` (sigma then per unit of `e2`).
    pub leak_e_mod: bool,
    /// Dead zone on `e2` for the tracking-error-driven adaptation of both laws (0: off).
    pub e2_dead_zone: f64,
    /// Largest change of any network weight from its trained value, N (0: no bound).
    pub nn_weight_bound: f64,
    /// Hold `w_hat` within `MASS_WINDUP_RHOS * rho` of the projection band, so it cannot
    /// wind up beyond a bound (recovery after the bound is then immediate).
    pub mass_windup_limit: bool,
    /// Roughness scheduling (docs/control.md): the blend runs from 0 at a roughness
    /// (RMS of `x2` above the measurement filter's corner) of `sched_r_lo` to 1 at
    /// `sched_r_hi`, m/s (`sched_r_hi = 0`: off).
    pub sched_r_lo: f64,
    pub sched_r_hi: f64,
    /// Corner of the low-pass on the squared rate (the roughness estimate's memory), Hz.
    pub sched_hz: f64,
    /// Backstepping gains on a rough road (blend 1); `k1..k3` are the smooth-road ones.
    pub k1_rough: f64,
    pub k2_rough: f64,
    pub k3_rough: f64,
    /// Hold `e_n` while a duty is clipped at 1.
    pub anti_windup: bool,
    /// Use the `air_temperature` input for the heat-flow estimate and the outflow
    /// conversion (else `Qdot_hat = 0`, `T = T_nom`).
    pub use_air_temperature: bool,
    /// Heat transfer coefficient, W/(m^2 K).
    pub h_heat: f64,
    /// Heat exchange surface, m^2.
    pub heat_area: f64,
    /// Ambient temperature, K.
    pub t_ambient: f64,

    // hmpc baseline (section 7).
    pub hmpc_horizon: usize,
    /// Sample time `T_mpc`, s.
    pub t_mpc: f64,
    /// Height error weight `q`, 1/m^2.
    pub hmpc_q: f64,
    /// Valve activity weight `r`.
    pub hmpc_r: f64,
    /// Mode switch weight `s`.
    pub hmpc_s: f64,
    pub hmpc_model: HmpcModel,
    /// Damper force of the body-mode prediction.
    pub hmpc_damping: HmpcDamping,
    /// Integration substeps per sample of the body-mode prediction.
    pub hmpc_substeps: usize,

    // pi baseline.
    /// Duty per metre of height error, 1/m.
    pub pi_kp: f64,
    /// Duty per metre-second, 1/(m s).
    pub pi_ki: f64,
    /// Dead band on `|e1|`, m.
    pub pi_dead_band: f64,
}

impl Default for ControllerParams {
    fn default() -> Self {
        let gas = Gas::default();
        ControllerParams {
            law: Law::Adaptive,
            a_as: 0.0072,
            h0: 0.2047,
            p_atm: P_ATM_PA / PA_PER_BAR,
            s_p: PA_PER_BAR,
            g: G,
            gas,
            damper: TanhDamper::default(),
            damper_current: 0.0,
            sign_width: 2e-3,
            damper_rate_position_term: true,
            p_reservoir: 16.0,
            t_supply: 293.15,
            t_nominal: 293.15,
            orifice: Orifice::default(),
            reference_mode: ReferenceMode::Filter,
            omega_ref: 2.0,
            ref_rate_limit: 0.0,
            ref_lead: 0.0,
            pi_ref_lead: 0.0,
            hmpc_ref_lead: 0.0,
            ref_start_at_measured: true,
            meas_filter_hz: 0.0,
            pi_filter_hz: 0.0,
            hmpc_filter_hz: 0.0,
            wrong_way_band: 0.0,
            pi_wrong_way_band: 0.0,
            hmpc_wrong_way_band: 0.0,
            meas_filter_scope: FilterScope::All,
            k1: 1.0,
            k2: 5.0,
            k3: 10.0,
            alpha_c: 1.0,
            eps_r: 1e-2,
            d_max: 0.02,
            tau_k: 0.02,
            lambda: 1e-6,
            rho: 1e-5,
            m_min: 280.0,
            m_max: 380.0,
            static_balance_start: true,
            m_s_hat0: 330.0,
            adaptation: true,
            gamma_w: DEFAULT_GAMMA_W,
            pe_rate: 0.0,
            pe_accel: AccelSource::Input,
            pe_filter_hz: 2.0,
            pe_fallback_hz: default_pe_fallback_hz(),
            pe_smooth_hz: 0.0,
            sigma_mass: 0.0,
            sigma_nn: 0.0,
            leak_e_mod: false,
            e2_dead_zone: 0.0,
            nn_weight_bound: 0.0,
            mass_windup_limit: false,
            sched_r_lo: 0.0,
            sched_r_hi: 0.0,
            sched_hz: 0.2,
            k1_rough: 1.0,
            k2_rough: 5.0,
            k3_rough: 10.0,
            anti_windup: true,
            use_air_temperature: false,
            h_heat: 500.0,
            heat_area: 0.0072,
            t_ambient: 293.15,
            hmpc_horizon: 5,
            t_mpc: 0.05,
            hmpc_q: 1e6,
            hmpc_r: 0.05,
            hmpc_s: 0.05,
            hmpc_model: HmpcModel::BodyMode,
            hmpc_damping: HmpcDamping::Linear,
            hmpc_substeps: 5,
            pi_kp: 40.0,
            pi_ki: 20.0,
            pi_dead_band: 1e-3,
        }
    }
}

/// Default weight adaptation gain. Chosen for robustness, not for the best flat-road
/// figure: on the plant of plant.md with a class B road, gamma_w >= 1e5 makes the weights
/// drift (the law has no leakage) until m_s_hat sits at m_min, while 1e4 stays within
/// about 20 % of the no-network error; on a flat road 1e6 cuts the error about 4x.
pub const DEFAULT_GAMMA_W: f64 = 1e4;

impl ControllerParams {
    /// Every Real parameter by its FMU name.
    pub fn real_fields(&self) -> [(&'static str, f64); 71] {
        [
            ("A_as", self.a_as),
            ("h0", self.h0),
            ("p_atm", self.p_atm),
            ("s_p", self.s_p),
            ("g", self.g),
            ("gamma", self.gas.gamma),
            ("R", self.gas.r),
            ("f1", self.damper.f1),
            ("f2", self.damper.f2),
            ("a1", self.damper.a1),
            ("a2", self.damper.a2),
            ("b1", self.damper.b1),
            ("b2", self.damper.b2),
            ("c1", self.damper.c1),
            ("c2", self.damper.c2),
            ("I_damper", self.damper_current),
            ("sign_width", self.sign_width),
            ("P_r", self.p_reservoir),
            ("T_s", self.t_supply),
            ("T_nom", self.t_nominal),
            ("C_q", self.orifice.c_q),
            ("S_x", self.orifice.area),
            ("r_lam", self.orifice.r_lam),
            ("omega_ref", self.omega_ref),
            ("ref_rate_limit", self.ref_rate_limit),
            ("ref_lead", self.ref_lead),
            ("pi_ref_lead", self.pi_ref_lead),
            ("hmpc_ref_lead", self.hmpc_ref_lead),
            ("meas_filter_hz", self.meas_filter_hz),
            ("pi_filter_hz", self.pi_filter_hz),
            ("hmpc_filter_hz", self.hmpc_filter_hz),
            ("wrong_way_band", self.wrong_way_band),
            ("pi_wrong_way_band", self.pi_wrong_way_band),
            ("hmpc_wrong_way_band", self.hmpc_wrong_way_band),
            ("k1", self.k1),
            ("k2", self.k2),
            ("k3", self.k3),
            ("alpha_c", self.alpha_c),
            ("eps_r", self.eps_r),
            ("d_max", self.d_max),
            ("tau_k", self.tau_k),
            ("lambda", self.lambda),
            ("rho", self.rho),
            ("m_min", self.m_min),
            ("m_max", self.m_max),
            ("m_s_hat0", self.m_s_hat0),
            ("gamma_w", self.gamma_w),
            ("pe_rate", self.pe_rate),
            ("pe_filter_hz", self.pe_filter_hz),
            ("pe_fallback_hz", self.pe_fallback_hz),
            ("pe_smooth_hz", self.pe_smooth_hz),
            ("sigma_mass", self.sigma_mass),
            ("sigma_nn", self.sigma_nn),
            ("e2_dead_zone", self.e2_dead_zone),
            ("nn_weight_bound", self.nn_weight_bound),
            ("sched_r_lo", self.sched_r_lo),
            ("sched_r_hi", self.sched_r_hi),
            ("sched_hz", self.sched_hz),
            ("k1_rough", self.k1_rough),
            ("k2_rough", self.k2_rough),
            ("k3_rough", self.k3_rough),
            ("h_heat", self.h_heat),
            ("A_heat", self.heat_area),
            ("T_amb", self.t_ambient),
            ("T_mpc", self.t_mpc),
            ("hmpc_q", self.hmpc_q),
            ("hmpc_r", self.hmpc_r),
            ("hmpc_s", self.hmpc_s),
            ("pi_kp", self.pi_kp),
            ("pi_ki", self.pi_ki),
            ("pi_dead_band", self.pi_dead_band),
        ]
    }

    /// The measurement low-pass's cut-off for the selected law, Hz (0: off).
    pub fn filter_hz(&self) -> f64 {
        self.law_own(self.pi_filter_hz, self.hmpc_filter_hz, self.meas_filter_hz)
    }

    /// The wrong-way interlock's band for the selected law, m (0: off).
    pub fn wrong_way_band(&self) -> f64 {
        self.law_own(
            self.pi_wrong_way_band,
            self.hmpc_wrong_way_band,
            self.wrong_way_band,
        )
    }

    /// The selected law's preview of the reference, s (0: off).
    pub fn ref_lead(&self) -> f64 {
        match self.law {
            Law::Adaptive => self.ref_lead,
            Law::Pi => self.pi_ref_lead,
            Law::Hmpc => self.hmpc_ref_lead,
        }
    }

    /// A baseline's own value of a per-law field where it is set (> 0), else the shared
    /// one (the adaptive law always reads the shared one).
    fn law_own(&self, pi: f64, hmpc: f64, shared: f64) -> f64 {
        let own = match self.law {
            Law::Adaptive => 0.0,
            Law::Pi => pi,
            Law::Hmpc => hmpc,
        };
        if own > 0.0 {
            own
        } else {
            shared
        }
    }

    /// Checks every parameter against `crate::ranges::CONTROLLER_RANGES` and against each
    /// other; the message names the parameter (by FMU name) and its value.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in self.real_fields() {
            check_real_parameter(name, v)?;
        }
        // usize to i64 saturates: a huge value stays out of range.
        let int = |v: usize| i64::try_from(v).unwrap_or(i64::MAX);
        check_integer_parameter("hmpc_N", int(self.hmpc_horizon))?;
        check_integer_parameter("hmpc_substeps", int(self.hmpc_substeps))?;
        if self.gas.gamma <= 1.0 {
            return Err(format!("parameter gamma = {} must be > 1", self.gas.gamma));
        }
        if !(self.orifice.r_lam > 0.0 && self.orifice.r_lam < 1.0) {
            return Err(format!(
                "parameter r_lam = {} must be in (0, 1)",
                self.orifice.r_lam
            ));
        }
        if self.m_max <= self.m_min {
            return Err(format!(
                "parameter m_max = {} must exceed m_min = {}",
                self.m_max, self.m_min
            ));
        }
        if self.sched_r_hi > 0.0 {
            if self.filter_hz() <= 0.0 {
                return Err(format!(
                    "parameter sched_r_hi = {} switches roughness scheduling on, which needs the measurement filter (meas_filter_hz > 0, or the law's own pi_filter_hz / hmpc_filter_hz; got {})",
                    self.sched_r_hi, self.meas_filter_hz
                ));
            }
            if self.sched_r_hi <= self.sched_r_lo {
                return Err(format!(
                    "parameter sched_r_hi = {} must exceed sched_r_lo = {}",
                    self.sched_r_hi, self.sched_r_lo
                ));
            }
        }
        if self.pe_smooth_hz > 0.0 && self.sched_r_hi <= 0.0 {
            return Err(format!(
                "parameter pe_smooth_hz = {} blends the prediction-error corner by the road roughness, which needs roughness scheduling (sched_r_hi > 0, got {})",
                self.pe_smooth_hz, self.sched_r_hi
            ));
        }
        if self.rho >= 1.0 / self.m_max {
            return Err(format!(
                "parameter rho = {} must be much smaller than 1/m_max = {}",
                self.rho,
                1.0 / self.m_max
            ));
        }
        Ok(())
    }

    /// The controller's valve and spring-volume model.
    pub fn valve_model(&self) -> ValveModel {
        ValveModel {
            gas: self.gas,
            orifice: self.orifice,
            p_reservoir: self.p_reservoir,
            t_supply: self.t_supply,
            p_atm: self.p_atm,
            s_p: self.s_p,
            a_as: self.a_as,
            h0: self.h0,
        }
    }

    /// Static-balance mass at rest at pressure `x3` (bar): `A_as s_p (x3 - p_atm) / g`.
    pub fn static_balance_mass(&self, x3: f64) -> f64 {
        self.a_as * self.s_p * (x3 - self.p_atm) / self.g
    }
}

fn range_violation(kind: &str, name: &str, value: String, range: &Range) -> String {
    format!(
        "{kind} {name} = {value} must lie in {} ({})",
        range.describe(),
        range.why
    )
}

/// Checks one Real `kind` ("parameter" or "input") of the controller by FMU name: finite
/// and within its range of `crate::ranges::CONTROLLER_RANGES`.
fn check_real(kind: &str, name: &str, value: f64) -> Result<(), String> {
    let range = controller_range(name)
        .ok_or_else(|| format!("{kind} {name} = {value}: not a controller {kind}"))?;
    if !value.is_finite() {
        return Err(format!("{kind} {name} = {value} is not finite"));
    }
    if !range.contains(value) {
        return Err(range_violation(kind, name, value.to_string(), range));
    }
    Ok(())
}

/// Checks one Real parameter of the controller on its own (by FMU name).
pub fn check_real_parameter(name: &str, value: f64) -> Result<(), String> {
    check_real("parameter", name, value)
}

/// Checks one Integer parameter of the controller (`hmpc_N`, `hmpc_substeps`).
pub fn check_integer_parameter(name: &str, value: i64) -> Result<(), String> {
    let range = controller_range(name)
        .ok_or_else(|| format!("parameter {name} = {value}: not a controller parameter"))?;
    // Exact: the bounds are small integers.
    if (value as f64) < range.min || (value as f64) > range.max {
        return Err(range_violation("parameter", name, value.to_string(), range));
    }
    Ok(())
}

/// Checks one input of the controller (by FMU name).
pub fn check_input(name: &str, value: f64) -> Result<(), String> {
    check_real("input", name, value)
}

/// Named default sets of the gains and the robust-estimation switches (the `gains`
/// parameter, docs/control.md section 8). A preset gives the defaults; a parameter set
/// explicitly to another value than the preset's keeps its value when the preset changes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum GainPreset {
    /// Table 2 as printed, every robust-estimation switch off: the paper's law.
    Paper,
    /// Found by `harness tune` (studies/tune_adaptive.json and the baselines' files).
    Tuned,
}

impl GainPreset {
    pub const NAMES: &'static str = "paper, tuned";
    pub fn name(&self) -> &'static str {
        match self {
            GainPreset::Paper => "paper",
            GainPreset::Tuned => "tuned",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "paper" => Some(GainPreset::Paper),
            "tuned" => Some(GainPreset::Tuned),
            _ => None,
        }
    }
}

/// `pe_fallback_hz` by default: measured on the tuning cases without an accelerometer
/// (docs/control.md section 2), 0.5 Hz kept the road-B mass estimate near the connected
/// one where 2-5 Hz drove it to a bound.
fn default_pe_fallback_hz() -> f64 {
    0.5
}

/// FMU names of the parameters a preset sets.
pub const PRESET_FIELDS: &[&str] = &[
    "k1",
    "k2",
    "k3",
    "alpha_c",
    "eps_r",
    "d_max",
    "lambda",
    "gamma_w",
    "omega_ref",
    "ref_lead",
    "pi_ref_lead",
    "hmpc_ref_lead",
    "pe_rate",
    "pe_accel",
    "pe_filter_hz",
    "pe_fallback_hz",
    "pe_smooth_hz",
    "sigma_mass",
    "sigma_nn",
    "leak_e_mod",
    "e2_dead_zone",
    "nn_weight_bound",
    "mass_windup_limit",
    "meas_filter_hz",
    "pi_filter_hz",
    "hmpc_filter_hz",
    "wrong_way_band",
    "pi_wrong_way_band",
    "hmpc_wrong_way_band",
    "meas_filter_scope",
    "sched_r_lo",
    "sched_r_hi",
    "sched_hz",
    "k1_rough",
    "k2_rough",
    "k3_rough",
    "T_mpc",
    "hmpc_N",
    "hmpc_q",
    "hmpc_r",
    "hmpc_s",
    "hmpc_damping",
    "pi_kp",
    "pi_ki",
    "pi_dead_band",
];

/// The value of a preset field (Real, Integer, Boolean or a String option's name).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FieldValue {
    Real(f64),
    Integer(usize),
    Boolean(bool),
    Text(&'static str),
}

impl ControllerParams {
    /// The parameters of a preset (every other parameter at its default).
    pub fn preset(g: GainPreset) -> Self {
        let mut p = ControllerParams::default();
        if g == GainPreset::Tuned {
            // Issue 13, found by `harness tune` (studies/README.md: the objective, the
            // cases, the budget; every evaluation in studies/tune_results/): compass
            // searches from the previous preset (studies/refine_adaptive.json, refine2_,
            // refine5_, refine6_: 256 evaluations each; refine7_, refine8_ and refine9_: 512
            // offered, stage 8 converged after 243), cost 1.614 -> 1.049 -> 0.929 -> 0.890 ->
            // 0.494 -> 0.44287 -> 0.44286 -> 0.231 (the preview, stage 9) on the 3-seed
            // objective (docs/control.md section 9); fixed by `set`: the switches below.
            p.k1 = 4.6952537402198615;
            p.k2 = 10.510136831077276;
            p.k3 = 12.044410430641438;
            p.k2_rough = 5.834131789773686;
            p.k3_rough = 7.879904225539432;
            p.lambda = 4.999999999999999e-06;
            p.eps_r = 0.000632698050810404;
            p.pe_rate = 154.25748166313554;
            p.e2_dead_zone = 0.5814279493407113;
            p.wrong_way_band = 0.0031716663502744883;
            p.meas_filter_hz = 1.1892071150027212;
            p.ref_lead = 0.008953615539990984;
            // The accelerometer while it is connected, the rate derivative at
            // pe_fallback_hz if it is not (docs/control.md section 2: measured without it).
            p.pe_accel = AccelSource::Auto;
            p.pe_filter_hz = 5.0;
            p.pe_fallback_hz = 0.5;
            // Without the accelerometer, on a smooth road: the highest corner of 1.5 / 2 /
            // 2.5 / 3 / 4 Hz that keeps every mass error of the flat tuning cases with a_s
            // unconnected within 1 kg (docs/control.md section 9).
            p.pe_smooth_hz = 2.0;
            p.meas_filter_scope = FilterScope::Feedback;
            p.nn_weight_bound = 50.0;
            p.mass_windup_limit = true;
            p.sched_r_lo = 0.03;
            p.sched_r_hi = 0.08;
            p.k1_rough = 1.0;
            // hmpc: compass searches from the previous preset (studies/refine_hmpc_tanh
            // .json, ..., refine9_; tanh, which beat linear in the first tune), cost 237.9 ->
            // 220.2 -> 219.7 (its own filter corner, stage 5) -> 165.4 (its own wrong-way
            // band, stage 6) -> 165.3 (stage 7; stage 8 found nothing lower) -> 163.4 (its
            // own preview, stage 9): docs/control.md section 9.
            p.hmpc_damping = HmpcDamping::Tanh;
            p.hmpc_filter_hz = 0.283543231882947;
            p.hmpc_ref_lead = 0.005061059348895241;
            p.hmpc_wrong_way_band = 0.0015319907006968315;
            p.t_mpc = 0.02533562207822866;
            p.hmpc_q = 421696503.42858344;
            p.hmpc_r = 0.0010000000000000002;
            p.hmpc_s = 0.011730417893739449;
            // pi: the same stages (studies/refine_pi.json, ..., refine9_), cost 188.8 ->
            // 181.1 -> 181.0 -> 179.9 (stages 7 and 8 found nothing better; stage 9's best
            // with a preview, 179.90, is above it, so pi keeps the preview off): docs/control.md
            // section 9.
            p.pi_kp = 79.55824423897742;
            p.pi_ki = 79.78881062212236;
            p.pi_dead_band = 0.000836109724039066;
            p.pi_filter_hz = 0.4730032085410999;
            p.pi_wrong_way_band = 0.0020290280107085785;
        }
        p
    }

    /// A preset field's value by FMU name (`None`: not a preset field).
    pub fn field(&self, name: &str) -> Option<FieldValue> {
        use FieldValue::*;
        Some(match name {
            "pe_accel" => Text(self.pe_accel.name()),
            "meas_filter_scope" => Text(self.meas_filter_scope.name()),
            "hmpc_damping" => Text(self.hmpc_damping.name()),
            "leak_e_mod" => Boolean(self.leak_e_mod),
            "mass_windup_limit" => Boolean(self.mass_windup_limit),
            "hmpc_N" => Integer(self.hmpc_horizon),
            n if PRESET_FIELDS.contains(&n) => Real(
                self.real_fields()
                    .iter()
                    .find(|(k, _)| *k == n)
                    .map(|(_, v)| *v)?,
            ),
            _ => return None,
        })
    }

    /// Sets a preset field by FMU name; false if the name or the value's type is not one.
    pub fn set_field(&mut self, name: &str, v: FieldValue) -> bool {
        use FieldValue::*;
        match (name, v) {
            ("pe_accel", Text(s)) => AccelSource::parse(s).map(|x| self.pe_accel = x).is_some(),
            ("meas_filter_scope", Text(s)) => FilterScope::parse(s)
                .map(|x| self.meas_filter_scope = x)
                .is_some(),
            ("hmpc_damping", Text(s)) => HmpcDamping::parse(s)
                .map(|x| self.hmpc_damping = x)
                .is_some(),
            ("leak_e_mod", Boolean(b)) => {
                self.leak_e_mod = b;
                true
            }
            ("mass_windup_limit", Boolean(b)) => {
                self.mass_windup_limit = b;
                true
            }
            ("hmpc_N", Integer(n)) => {
                self.hmpc_horizon = n;
                true
            }
            (n, Real(x)) => {
                let slot = match n {
                    "k1" => &mut self.k1,
                    "k2" => &mut self.k2,
                    "k3" => &mut self.k3,
                    "alpha_c" => &mut self.alpha_c,
                    "eps_r" => &mut self.eps_r,
                    "d_max" => &mut self.d_max,
                    "lambda" => &mut self.lambda,
                    "gamma_w" => &mut self.gamma_w,
                    "omega_ref" => &mut self.omega_ref,
                    "ref_lead" => &mut self.ref_lead,
                    "pi_ref_lead" => &mut self.pi_ref_lead,
                    "hmpc_ref_lead" => &mut self.hmpc_ref_lead,
                    "pe_rate" => &mut self.pe_rate,
                    "pe_filter_hz" => &mut self.pe_filter_hz,
                    "pe_fallback_hz" => &mut self.pe_fallback_hz,
                    "pe_smooth_hz" => &mut self.pe_smooth_hz,
                    "sigma_mass" => &mut self.sigma_mass,
                    "sigma_nn" => &mut self.sigma_nn,
                    "e2_dead_zone" => &mut self.e2_dead_zone,
                    "nn_weight_bound" => &mut self.nn_weight_bound,
                    "meas_filter_hz" => &mut self.meas_filter_hz,
                    "pi_filter_hz" => &mut self.pi_filter_hz,
                    "hmpc_filter_hz" => &mut self.hmpc_filter_hz,
                    "wrong_way_band" => &mut self.wrong_way_band,
                    "pi_wrong_way_band" => &mut self.pi_wrong_way_band,
                    "hmpc_wrong_way_band" => &mut self.hmpc_wrong_way_band,
                    "sched_r_lo" => &mut self.sched_r_lo,
                    "sched_r_hi" => &mut self.sched_r_hi,
                    "sched_hz" => &mut self.sched_hz,
                    "k1_rough" => &mut self.k1_rough,
                    "k2_rough" => &mut self.k2_rough,
                    "k3_rough" => &mut self.k3_rough,
                    "T_mpc" => &mut self.t_mpc,
                    "hmpc_q" => &mut self.hmpc_q,
                    "hmpc_r" => &mut self.hmpc_r,
                    "hmpc_s" => &mut self.hmpc_s,
                    "pi_kp" => &mut self.pi_kp,
                    "pi_ki" => &mut self.pi_ki,
                    "pi_dead_band" => &mut self.pi_dead_band,
                    _ => return false,
                };
                *slot = x;
                true
            }
            _ => false,
        }
    }
}

#[cfg(test)]
mod preset_tests {
    use super::*;

    #[test]
    fn paper_preset_is_the_default_and_every_field_reads_and_writes() {
        assert_eq!(
            ControllerParams::preset(GainPreset::Paper),
            ControllerParams::default()
        );
        let tuned = ControllerParams::preset(GainPreset::Tuned);
        let mut p = ControllerParams::default();
        for name in PRESET_FIELDS {
            let v = tuned.field(name).unwrap_or_else(|| panic!("{name}"));
            assert!(p.set_field(name, v), "{name}");
        }
        // Writing every preset field of `tuned` gives `tuned`: the list covers every
        // parameter the preset changes.
        assert_eq!(p, tuned);
        tuned.validate().unwrap();
    }
}
