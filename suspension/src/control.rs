//! The ride-height control laws of controller.md: the paper's adaptive RBFNN backstepping
//! law (`adaptive`), the hybrid-MPC surrogate (`hmpc`) and a PI baseline (`pi`), behind
//! one [`Controller`] that the controller FMU wraps.
//!
//! Timing (one controller step per communication step): [`Controller::step`] samples the
//! inputs at the start of the step, computes the outputs (the command held over the step)
//! and then advances every integral, filter and estimator once by `h`.

pub mod adaptive;
pub mod duty;
pub mod hmpc;
pub mod pi;
pub mod projection;
pub mod reference;

use crate::damper_tanh::TanhDamper;
use crate::gas::{Gas, G, PA_PER_BAR, P_ATM_PA};
use crate::orifice::Orifice;
use crate::ranges::{controller_range, Range, MAX_CONTROLLER_STEP};
use crate::rbf::RbfNetwork;
use adaptive::{AdaptiveState, Measured};
use duty::ValveModel;
use hmpc::{HmpcModel, HmpcProblem};
use pi::{PiGains, PiState};
use reference::{Reference, ReferenceFilter};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Which law drives the valves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Law {
    Adaptive,
    Hmpc,
    Pi,
}

impl Law {
    pub const NAMES: &'static str = "adaptive, hmpc, pi";
    pub fn name(&self) -> &'static str {
        match self {
            Law::Adaptive => "adaptive",
            Law::Hmpc => "hmpc",
            Law::Pi => "pi",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "adaptive" => Some(Law::Adaptive),
            "hmpc" => Some(Law::Hmpc),
            "pi" => Some(Law::Pi),
            _ => None,
        }
    }
}

/// Where `x_d` and its derivatives come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ReferenceMode {
    /// The setpoint through the fourth-order filter (section 2).
    Filter,
    /// `x_d .. x_d'''` fed as inputs.
    Direct,
}

impl ReferenceMode {
    pub fn name(&self) -> &'static str {
        match self {
            ReferenceMode::Filter => "filter",
            ReferenceMode::Direct => "direct",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "filter" => Some(ReferenceMode::Filter),
            "direct" => Some(ReferenceMode::Direct),
            _ => None,
        }
    }
}

/// Where the prediction-error term of the mass estimator takes the body acceleration from
/// (docs/control.md section 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum AccelSource {
    /// The `a_s` input: a body accelerometer (kinematic acceleration, up positive, 0 at
    /// rest; a sensor that reads specific force must have `g` removed).
    Input,
    /// The filtered derivative of the measured rate `x2` (no extra sensor; in the
    /// ride-height connection `x2` is the deflection rate, so this sees `a_s - a_u`).
    RateDerivative,
}

impl AccelSource {
    pub const NAMES: &'static str = "a_s_input, rate_derivative";
    pub fn name(&self) -> &'static str {
        match self {
            AccelSource::Input => "a_s_input",
            AccelSource::RateDerivative => "rate_derivative",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "a_s_input" => Some(AccelSource::Input),
            "rate_derivative" => Some(AccelSource::RateDerivative),
            _ => None,
        }
    }
}

/// Which signals the measurement low-pass (`meas_filter_hz`) feeds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FilterScope {
    /// Filtered `x1, x2` replace the measurements everywhere (feedback and estimators).
    All,
    /// Filtered `x1, x2` and `S` feed the feedback law only; the mass estimator and the
    /// network adaptation run on the raw signals.
    Feedback,
}

impl FilterScope {
    pub const NAMES: &'static str = "all, feedback";
    pub fn name(&self) -> &'static str {
        match self {
            FilterScope::All => "all",
            FilterScope::Feedback => "feedback",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "all" => Some(FilterScope::All),
            "feedback" => Some(FilterScope::Feedback),
            _ => None,
        }
    }
}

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
    /// Start the filter at the first measured height (bumpless), not at the setpoint.
    pub ref_start_at_measured: bool,

    /// First-order low-pass on `x1, x2`, cut-off in Hz (0: off).
    pub meas_filter_hz: f64,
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
            ref_start_at_measured: true,
            meas_filter_hz: 0.0,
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
            sigma_mass: 0.0,
            sigma_nn: 0.0,
            leak_e_mod: false,
            e2_dead_zone: 0.0,
            nn_weight_bound: 0.0,
            mass_windup_limit: false,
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
    pub fn real_fields(&self) -> [(&'static str, f64); 55] {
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
            ("meas_filter_hz", self.meas_filter_hz),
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
            ("sigma_mass", self.sigma_mass),
            ("sigma_nn", self.sigma_nn),
            ("e2_dead_zone", self.e2_dead_zone),
            ("nn_weight_bound", self.nn_weight_bound),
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

/// Checks one Real parameter of the controller on its own (by FMU name): finite and
/// within its range of `crate::ranges::CONTROLLER_RANGES`.
pub fn check_real_parameter(name: &str, value: f64) -> Result<(), String> {
    let range = controller_range(name)
        .ok_or_else(|| format!("parameter {name} = {value}: not a controller parameter"))?;
    if !value.is_finite() {
        return Err(format!("parameter {name} = {value} is not finite"));
    }
    if !range.contains(value) {
        return Err(range_violation("parameter", name, value.to_string(), range));
    }
    Ok(())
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

/// Checks one input of the controller (by FMU name): finite and within its range of
/// `crate::ranges::CONTROLLER_RANGES`.
pub fn check_input(name: &str, value: f64) -> Result<(), String> {
    let range = controller_range(name)
        .ok_or_else(|| format!("input {name} = {value}: not a controller input"))?;
    if !value.is_finite() {
        return Err(format!("input {name} = {value} is not finite"));
    }
    if !range.contains(value) {
        return Err(range_violation("input", name, value.to_string(), range));
    }
    Ok(())
}

/// Inputs held over one controller step.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ControllerInputs {
    /// Body height from the design position, m.
    pub x1: f64,
    /// Body vertical velocity, m/s.
    pub x2: f64,
    /// Air-spring pressure, bar absolute.
    pub x3: f64,
    /// Height setpoint, m.
    pub height_setpoint: f64,
    /// Direct-feed reference (used with [`ReferenceMode::Direct`]).
    pub x_d: f64,
    pub x_d_dot: f64,
    pub x_d_ddot: f64,
    pub x_d_dddot: f64,
    /// Spring air temperature, K (used with `use_air_temperature`).
    pub air_temperature: f64,
    /// Body acceleration, m/s^2, up positive, 0 at rest (used with `pe_rate > 0` and
    /// `pe_accel = a_s_input`).
    pub a_s: f64,
}

/// What the controller outputs after a step (the command for that step) and the signals
/// it exposes for inspection.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ControllerOutputs {
    pub duty_inflate: f64,
    pub duty_deflate: f64,
    /// A (the parameter, passed through).
    pub damper_current: f64,
    /// Pressure-rate command, bar/s (hmpc, pi: the rate their duties give by the valve
    /// model).
    pub u: f64,
    pub x_d: f64,
    pub x_d_dot: f64,
    pub x_d_ddot: f64,
    pub x_d_dddot: f64,
    pub e1: f64,
    pub e2: f64,
    pub e3: f64,
    /// Sprung-mass estimate `1/p(w_hat)`, kg (hmpc, pi: the nominal mass).
    pub m_s_hat: f64,
    pub f_delta_hat: f64,
    pub z_a: f64,
    pub e_n: f64,
    /// A duty was clipped at 1 this step.
    pub duty_saturated: bool,
    /// hmpc mode in force (-1, 0, +1); for the other laws the sign of the duty.
    pub mode: i32,
    /// Model tanh damper force at the measured state, N.
    pub f_damper_model: f64,
    /// Demanded air-mass rate, kg/s.
    pub mdot_des: f64,
}

/// Why a step failed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ControlError {
    /// A non-finite or impossible input; the message names it and its value.
    Input(String),
    /// A parameter or network problem.
    Config(String),
    /// The law produced a non-finite value.
    NonFinite(String),
}

impl fmt::Display for ControlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ControlError::Input(m) | ControlError::Config(m) | ControlError::NonFinite(m) => {
                f.write_str(m)
            }
        }
    }
}

impl std::error::Error for ControlError {}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct HmpcState {
    mode: i8,
    /// Time since the last solve, s.
    since_solve: f64,
    /// Nominal mass of the prediction, kg.
    mass: f64,
}

/// State of the measurement low-pass.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct MeasurementFilter {
    x1: f64,
    x2: f64,
}

/// The controller: parameters, network and every internal state. `Clone` and serde give
/// bit-identical save and restore (the network's weights adapt online and are part of it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Controller {
    /// Checked when a saved controller is read back: a crafted state cannot bring in a
    /// parameter `new` would refuse (an hmpc horizon past the solver's arrays, ...).
    #[serde(deserialize_with = "checked_params")]
    params: ControllerParams,
    network: Option<RbfNetwork>,
    steps: u64,
    reference: ReferenceFilter,
    meas: Option<MeasurementFilter>,
    adaptive: AdaptiveState,
    hmpc: HmpcState,
    pi: PiState,
    outputs: ControllerOutputs,
    warnings: Vec<String>,
    /// Scratch for the network basis (recomputed every step).
    #[serde(skip)]
    basis: Vec<f64>,
}

fn checked_params<'de, D: serde::Deserializer<'de>>(d: D) -> Result<ControllerParams, D::Error> {
    let params = ControllerParams::deserialize(d)?;
    params.validate().map_err(serde::de::Error::custom)?;
    Ok(params)
}

impl Controller {
    /// A controller at rest; nothing is sampled until the first [`Self::step`].
    pub fn new(
        params: ControllerParams,
        network: Option<RbfNetwork>,
    ) -> Result<Self, ControlError> {
        params.validate().map_err(ControlError::Config)?;
        let m0 = params.m_s_hat0;
        let outputs = ControllerOutputs {
            damper_current: params.damper_current,
            m_s_hat: m0,
            ..ControllerOutputs::default()
        };
        Ok(Controller {
            reference: ReferenceFilter::at_rest(params.omega_ref, params.ref_rate_limit, 0.0),
            adaptive: AdaptiveState::new(m0),
            hmpc: HmpcState {
                mode: 0,
                since_solve: 0.0,
                mass: m0,
            },
            pi: PiState::default(),
            meas: None,
            steps: 0,
            outputs,
            warnings: Vec::new(),
            basis: Vec::new(),
            params,
            network,
        })
    }

    pub fn params(&self) -> &ControllerParams {
        &self.params
    }
    pub fn network(&self) -> Option<&RbfNetwork> {
        self.network.as_ref()
    }
    /// Outputs of the last step (before the first step: valves shut).
    pub fn outputs(&self) -> &ControllerOutputs {
        &self.outputs
    }
    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// Messages worth logging since the last call (e.g. a clamped start estimate).
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }
    /// Number of `u` records the delay compensator holds (bounded by `tau_k/h + 1`).
    pub fn delay_line_len(&self) -> usize {
        self.adaptive.delay.len()
    }

    fn check_inputs(&self, i: &ControllerInputs) -> Result<(), ControlError> {
        let direct = self.params.reference_mode == ReferenceMode::Direct;
        let checked = [
            ("x1", i.x1, true),
            ("x2", i.x2, true),
            ("x3", i.x3, true),
            ("height_setpoint", i.height_setpoint, true),
            ("x_d_in", i.x_d, direct),
            ("x_d_dot_in", i.x_d_dot, direct),
            ("x_d_ddot_in", i.x_d_ddot, direct),
            ("x_d_dddot_in", i.x_d_dddot, direct),
            (
                "air_temperature",
                i.air_temperature,
                self.params.use_air_temperature,
            ),
            (
                "a_s",
                i.a_s,
                self.params.law == Law::Adaptive
                    && self.params.pe_rate > 0.0
                    && self.params.pe_accel == AccelSource::Input,
            ),
        ];
        for (name, v, used) in checked {
            if used {
                check_input(name, v).map_err(ControlError::Input)?;
            }
        }
        Ok(())
    }

    /// First sample: the car is at rest. Sets the start mass and the reference level.
    fn first_sample(&mut self, i: &ControllerInputs, x1: f64) {
        let p = &self.params;
        let mut m0 = p.m_s_hat0;
        // Which bound the start warning named (the pinned-estimate warning then stays
        // silent for it: one warning per bound).
        let mut warned = 0u8;
        if p.static_balance_start {
            let m = p.static_balance_mass(i.x3);
            m0 = m.clamp(p.m_min, p.m_max);
            if m0 != m {
                warned = if m > p.m_max { 2 } else { 1 };
                self.warnings.push(format!(
                    "static-balance start mass {m:.1} kg (x3 = {} bar) is outside [m_min, m_max] = [{}, {}] kg; clamped to {m0:.1} kg",
                    i.x3, p.m_min, p.m_max
                ));
            }
        }
        self.adaptive = AdaptiveState::new(m0);
        self.adaptive.robust.warned = warned;
        self.hmpc.mass = m0;
        let level = if p.ref_start_at_measured {
            x1
        } else {
            i.height_setpoint
        };
        self.reference = ReferenceFilter::at_rest(p.omega_ref, p.ref_rate_limit, level);
    }

    /// Shows the start estimates before the first step: with the measurements known at
    /// initialization, `m_s_hat` and the reference level are what the first step will
    /// start from (the first step samples again, so inputs changed after this win).
    pub fn prime(&mut self, inputs: &ControllerInputs) -> Result<(), ControlError> {
        if self.steps > 0 {
            return Ok(());
        }
        self.check_inputs(inputs)?;
        // The first step samples again and warns then: no warning twice.
        let n = self.warnings.len();
        self.first_sample(inputs, inputs.x1);
        self.warnings.truncate(n);
        // first_sample set every law's start mass (adaptive and hmpc alike).
        self.outputs.m_s_hat = self.hmpc.mass;
        let r = self.reference.output();
        self.outputs.x_d = r.x_d;
        self.outputs.e1 = inputs.x1 - r.x_d;
        Ok(())
    }

    /// One controller step of length `h` (s) with the inputs held over it. On error the
    /// controller's state is that of the last good step (its outputs stay readable).
    pub fn step(&mut self, inputs: &ControllerInputs, h: f64) -> Result<(), ControlError> {
        if !(h > 0.0 && h <= MAX_CONTROLLER_STEP) {
            return Err(ControlError::Input(format!(
                "step size h = {h} s must lie in (0, {MAX_CONTROLLER_STEP}] s: the \
                 controller advances its integrals once per step"
            )));
        }
        self.check_inputs(inputs)?;
        self.step_inner(inputs, h)
    }

    fn step_inner(&mut self, i: &ControllerInputs, h: f64) -> Result<(), ControlError> {
        // Measurement low-pass (exact discretisation of a first-order lag). State changes
        // are committed only after the law succeeded, so a failed step changes nothing.
        let mut filter_coef = None;
        let meas = if self.params.meas_filter_hz > 0.0 {
            let a = 1.0 - (-2.0 * std::f64::consts::PI * self.params.meas_filter_hz * h).exp();
            filter_coef = Some(a);
            let mut f = self
                .meas
                .unwrap_or(MeasurementFilter { x1: i.x1, x2: i.x2 });
            f.x1 += a * (i.x1 - f.x1);
            f.x2 += a * (i.x2 - f.x2);
            Some(f)
        } else {
            None
        };
        let (x1, x2) = meas.map_or((i.x1, i.x2), |f| (f.x1, f.x2));
        if self.steps == 0 {
            self.first_sample(i, x1);
        }
        let p = &self.params;
        let r = match p.reference_mode {
            ReferenceMode::Filter => self.reference.output(),
            ReferenceMode::Direct => Reference {
                x_d: i.x_d,
                x_d_dot: i.x_d_dot,
                x_d_ddot: i.x_d_ddot,
                x_d_dddot: i.x_d_dddot,
            },
        };
        let (t_air, q_dot_hat) = if p.use_air_temperature {
            (
                i.air_temperature,
                p.h_heat * p.heat_area * (p.t_ambient - i.air_temperature),
            )
        } else {
            (p.t_nominal, 0.0)
        };
        // With the filter on the feedback only, the estimators see the raw signals.
        let feedback_only = meas.is_some() && p.meas_filter_scope == FilterScope::Feedback;
        let (x1_est, x2_est) = if feedback_only {
            (i.x1, i.x2)
        } else {
            (x1, x2)
        };
        let m = Measured {
            x1,
            x2,
            x3: i.x3,
            t_air,
            q_dot_hat,
            x1_est,
            x2_est,
            feedback_filter: if feedback_only { filter_coef } else { None },
            a_s: i.a_s,
        };
        let valves = p.valve_model();
        let mut out = ControllerOutputs {
            damper_current: p.damper_current,
            x_d: r.x_d,
            x_d_dot: r.x_d_dot,
            x_d_ddot: r.x_d_ddot,
            x_d_dddot: r.x_d_dddot,
            e1: x1 - r.x_d,
            ..ControllerOutputs::default()
        };
        match p.law {
            Law::Adaptive => {
                let s = self.adaptive.step(
                    p,
                    &valves,
                    self.network.as_mut(),
                    &mut self.basis,
                    &m,
                    &r,
                    h,
                    &mut self.warnings,
                )?;
                out.duty_inflate = s.duties.inflate;
                out.duty_deflate = s.duties.deflate;
                out.duty_saturated = s.duties.saturated;
                out.mdot_des = s.duties.mdot_des;
                out.u = s.u;
                out.e1 = s.e1;
                out.e2 = s.e2;
                out.e3 = s.e3;
                out.z_a = s.z_a;
                out.f_delta_hat = s.f_delta_hat;
                out.m_s_hat = s.m_s_hat;
                out.f_damper_model = s.f_damper_model;
                out.e_n = self.adaptive.e_n;
            }
            Law::Hmpc => {
                // Solve at every T_mpc (first step included), hold the mode in between.
                let tol = 1e-9 * p.t_mpc;
                if self.steps == 0 || self.hmpc.since_solve >= p.t_mpc - tol {
                    let n = p.hmpc_horizon;
                    let mut x_d = [0.0; hmpc::MAX_HORIZON];
                    match p.reference_mode {
                        ReferenceMode::Filter => {
                            self.reference
                                .predict_x_d(i.height_setpoint, p.t_mpc, &mut x_d[..n]);
                        }
                        ReferenceMode::Direct => {
                            for (kk, slot) in x_d[..n].iter_mut().enumerate() {
                                *slot = r.extrapolate((kk + 1) as f64 * p.t_mpc);
                            }
                        }
                    }
                    let problem = self.hmpc_problem(i.x3, t_air);
                    let sol = problem.solve(x1, x2, i.x3, self.hmpc.mode, &x_d[..n]);
                    self.hmpc.mode = sol.first_mode;
                    self.hmpc.since_solve = 0.0;
                }
                self.hmpc.since_solve += h;
                let mode = self.hmpc.mode;
                out.mode = mode as i32;
                out.duty_inflate = if mode > 0 { 1.0 } else { 0.0 };
                out.duty_deflate = if mode < 0 { 1.0 } else { 0.0 };
                out.m_s_hat = self.hmpc.mass;
            }
            Law::Pi => {
                let gains = PiGains {
                    kp: p.pi_kp,
                    ki: p.pi_ki,
                    dead_band: p.pi_dead_band,
                    anti_windup: p.anti_windup,
                };
                let c = self.pi.step(&gains, out.e1, h);
                out.duty_inflate = c.inflate;
                out.duty_deflate = c.deflate;
                out.duty_saturated = c.saturated;
                out.e_n = self.pi.integral;
                out.m_s_hat = self.hmpc.mass;
            }
        }
        if p.law != Law::Adaptive {
            out.u = valves.pressure_rate(out.duty_inflate, out.duty_deflate, x1, i.x3, t_air);
            out.f_damper_model = p.damper.force(x1, x2, p.damper_current, p.sign_width);
            let v = valves.volume(x1);
            let rt = p.gas.gamma * p.gas.r;
            out.mdot_des = if out.u > 0.0 {
                p.s_p * v * out.u / (rt * p.t_supply)
            } else {
                p.s_p * v * out.u / (rt * t_air)
            };
        }
        if p.law != Law::Hmpc {
            out.mode = if out.duty_inflate > 0.0 {
                1
            } else if out.duty_deflate > 0.0 {
                -1
            } else {
                0
            };
        }
        if p.reference_mode == ReferenceMode::Filter {
            self.reference.advance(i.height_setpoint, h);
        }
        self.meas = meas;
        self.outputs = out;
        self.steps += 1;
        Ok(())
    }

    fn hmpc_problem(&self, x3: f64, t_air: f64) -> HmpcProblem {
        let p = &self.params;
        let valves = p.valve_model();
        let mdot_in = valves.inflow_open(x3);
        let mdot_out = valves.outflow_open(x3, t_air);
        let g_r = p.gas.gamma * p.gas.r;
        HmpcProblem {
            model: p.hmpc_model,
            horizon: p.hmpc_horizon,
            t_mpc: p.t_mpc,
            substeps: p.hmpc_substeps,
            q: p.hmpc_q,
            r: p.hmpc_r,
            s: p.hmpc_s,
            mass: self.hmpc.mass,
            abar: p.a_as * p.s_p,
            a_as: p.a_as,
            h0: p.h0,
            p_atm: p.p_atm,
            g: p.g,
            gamma: p.gas.gamma,
            c_damper: p.damper.coefficients(p.damper_current).c,
            rate_in: g_r * p.t_supply * mdot_in / (p.s_p * p.a_as),
            rate_out: g_r * t_air * mdot_out / (p.s_p * p.a_as),
            mdot_in,
            mdot_out,
            rt_over_sp: p.gas.r * p.t_nominal / p.s_p,
        }
    }

    /// The hmpc problem the controller would solve at pressure `x3` (for tests and tools).
    pub fn hmpc_problem_at(&self, x3: f64) -> HmpcProblem {
        self.hmpc_problem(x3, self.params.t_nominal)
    }
}
