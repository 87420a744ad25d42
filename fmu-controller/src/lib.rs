//! FMI 2.0 Co-Simulation adapter of the ride-height controller (controller.md): the
//! variable table and a thin wrapper over `suspension::control::Controller`. The FMI
//! plumbing is `fmi2-export`; the control law lives in `suspension`.
//!
//! Timing and direct feedthrough. A sampled controller in co-simulation: `fmi2DoStep(t, h)`
//! samples the inputs the master set before the call (the plant's outputs at `t`),
//! computes the command and advances the controller's integrals to `t + h`. The outputs
//! read after the step are that command: they change only inside `fmi2DoStep`, never when
//! an input is set, so no output depends directly on an input at the same communication
//! point and every `<Outputs>` entry declares `dependencies=""`. With a Gauss-Seidel
//! master that steps the controller first, the plant then receives at `t` the command
//! computed from its own state at `t` (no extra lag); a Jacobi master adds one step.

use fmi2_export::{
    variables, Causality, Log, Model, ModelError, ModelInfo, SetOutcome, StepOutcome, Variability,
    Variable,
};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use suspension::control::hmpc::{HmpcDamping, HmpcModel};
use suspension::control::{
    check_input, check_integer_parameter, check_real_parameter, AccelSource, Controller,
    ControllerInputs, ControllerOutputs, ControllerParams, FilterScope, GainPreset, Law,
    ReferenceMode, PRESET_FIELDS,
};
use suspension::rbf::RbfNetwork;

pub mod network_cache;

/// Frees the parsed networks the instances of this copy of the library share when the
/// host unloads it (`dlclose` runs `.fini_array`), as the plant's road tables.
#[cfg(all(target_os = "linux", feature = "export"))]
#[used]
#[link_section = ".fini_array"]
static RELEASE_NETWORKS_ON_UNLOAD: extern "C" fn() = {
    extern "C" fn release() {
        network_cache::release_all();
    }
    release
};

/// The preset an instance starts with (docs/control.md section 8).
pub const DEFAULT_GAINS: GainPreset = GainPreset::Tuned;

/// File the network is read from, inside the FMU's resources directory (the default of
/// the `network_file` parameter).
pub const NETWORK_FILE: &str = "rbf_network.json";

/// The controller FMU: parameters and inputs as set by the master, the network read at
/// instantiation, and the controller built at the end of initialization.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ControllerFmu {
    params: ControllerParams,
    /// The gain preset: the defaults of the parameters in `PRESET_FIELDS`.
    gains: GainPreset,
    /// Preset fields set explicitly to another value than their start value: they keep
    /// their value whatever `gains` is.
    pinned: Vec<String>,
    /// Use the network term (F_delta_hat); off gives the law without it.
    network_enabled: bool,
    inputs: ControllerInputs,
    /// The `network_file` parameter: relative to `resources/`, or absolute.
    network_file: String,
    /// The decoded `fmuResourceLocation` (relative `network_file` values resolve here).
    resources: Option<PathBuf>,
    network: Option<RbfNetwork>,
    controller: Option<Controller>,
    /// Outputs before the first step: valves shut.
    initial_outputs: ControllerOutputs,
}

impl ControllerFmu {
    /// The network read from `resources/` at instantiation.
    pub fn network(&self) -> Option<&RbfNetwork> {
        self.network.as_ref()
    }

    fn outputs(&self) -> &ControllerOutputs {
        match &self.controller {
            Some(c) => c.outputs(),
            None => &self.initial_outputs,
        }
    }

    /// Setter of `network_file`: reads and validates the file now, so a missing or
    /// malformed network is refused by `fmi2SetString` itself, naming the file and the
    /// problem; the network in use changes only when the new one is valid.
    fn set_network_file(&mut self, value: &str) -> SetOutcome {
        if value.trim().is_empty() {
            return SetOutcome::refused(format!(
                "empty; give a file relative to resources/ (default {NETWORK_FILE}) or an absolute path"
            ));
        }
        let given = Path::new(value);
        let path = if given.is_absolute() {
            given.to_path_buf()
        } else {
            match &self.resources {
                Some(dir) => dir.join(given),
                None => return SetOutcome::refused(
                    "a relative file but the FMU has no resources directory; give an absolute path",
                ),
            }
        };
        match network_cache::load(&path) {
            Ok(net) => {
                self.network = Some(net);
                self.network_file = value.to_string();
                SetOutcome::Accepted
            }
            // The layer's log line names the variable and the value; `e` the file and
            // the problem.
            Err(e) => SetOutcome::refused(e),
        }
    }

    /// After a preset field was set: pinned iff it now differs from its start value (the
    /// default preset's). A fixed reference keeps the outcome independent of the order in
    /// which a master sets `gains` and the gains; a tool that writes every start value
    /// back pins nothing.
    fn touched(&mut self, name: &str) {
        let start = ControllerParams::preset(DEFAULT_GAINS).field(name);
        let differs = start != self.params.field(name);
        self.pinned.retain(|n| n != name);
        if differs {
            self.pinned.push(name.to_string());
        }
        self.refresh_initial_outputs();
    }

    /// After `gains` was set: every preset field that is not pinned takes the preset's value.
    fn apply_preset(&mut self) {
        let preset = ControllerParams::preset(self.gains);
        for name in PRESET_FIELDS {
            if !self.pinned.iter().any(|n| n == name) {
                if let Some(v) = preset.field(name) {
                    self.params.set_field(name, v);
                }
            }
        }
        self.refresh_initial_outputs();
    }

    fn refresh_initial_outputs(&mut self) {
        self.initial_outputs = ControllerOutputs {
            damper_current: self.params.damper_current,
            m_s_hat: self.params.m_s_hat0,
            ..ControllerOutputs::default()
        };
    }
}

/// Validation hook of every Real parameter: the controller's own per-parameter check (its
/// range, from the same table as the model description's `min`/`max`).
fn parameter(name: &'static str, v: &mut f64) -> SetOutcome {
    check_real_parameter(name, *v).into()
}

/// Validation hook of every Integer parameter.
fn integer_parameter(name: &'static str, v: &mut i32) -> SetOutcome {
    check_integer_parameter(name, i64::from(*v)).into()
}

/// Validation hook of every input: a measurement outside its range is refused when set.
fn input(name: &'static str, v: &mut f64) -> SetOutcome {
    check_input(name, *v).into()
}

/// A String option's parser with the allowed names in its refusal.
fn option<T>(
    parse: fn(&str) -> Option<T>,
    allowed: &'static str,
) -> impl Fn(&str) -> Result<T, String> {
    move |s| parse(s).ok_or_else(|| format!("unknown value \"{s}\"; allowed: {allowed}"))
}

impl Model for ControllerFmu {
    const INFO: ModelInfo = ModelInfo::new(
        "mrd_aas_controller",
        "{a6b5c93c-0c58-419b-8d66-18ead862b617}",
        "Ride-height controller for a quarter car with an active air spring and an MR damper: \
the adaptive RBF-NN backstepping law with mass estimation and input-delay compensation of \
Sensors 2024, 24, 156 (law = adaptive), a hybrid-MPC surrogate (hmpc) and a PI baseline (pi). \
Inputs: measured height x1, velocity x2, spring pressure x3 and the height setpoint; outputs: \
the two valve duty cycles and the damper current. The RBF network in resources/rbf_network.json \
(6x9x4 Gaussian grid; another file with the network_file parameter) is trained by `harness train` on the damper test-bench data of the plant's \
default damper; online, only its weights adapt (gamma_w; switch off with adaptation = false).",
    )
    .named("MRD-AAS ride-height controller")
    .author("mrd-aas project")
    .version(env!("CARGO_PKG_VERSION"))
    .experiment(0.0, 20.0, 1e-3);

    fn variables() -> Vec<Variable<Self>> {
        // min/max of every Real and Integer row: `suspension::ranges::CONTROLLER_RANGES`.
        let mut table = variables![ControllerFmu, ranges = suspension::ranges::CONTROLLER_RANGES;
            // Inputs.
            [input Real "x1" in "m", "Measured body height from the design position (up positive; the ride-height sensor's deflection in the default connection)", inputs.x1, check = input],
            [input Real "x2" in "m/s", "Measured vertical velocity matching x1", inputs.x2, check = input],
            [input Real "x3" in "bar", "Measured air-spring pressure, absolute", inputs.x3, check = input],
            [input Real "height_setpoint" in "m", "Requested height; it may jump, the controller shapes it with the fourth-order filter (omega_ref)", inputs.height_setpoint, check = input],
            [input Real "x_d_in" in "m", "Desired height, used only with reference_mode = direct", inputs.x_d, check = input],
            [input Real "x_d_dot_in" in "m/s", "First derivative of x_d_in (reference_mode = direct)", inputs.x_d_dot, check = input],
            [input Real "x_d_ddot_in" in "m/s2", "Second derivative of x_d_in (reference_mode = direct)", inputs.x_d_ddot, check = input],
            [input Real "x_d_dddot_in" in "m/s3", "Third derivative of x_d_in (reference_mode = direct)", inputs.x_d_dddot, check = input],
            [input Real "air_temperature" in "K", "Measured spring air temperature, used only with use_air_temperature = true", inputs.air_temperature, check = input],
            // Law selection and options.
            [parameter String "law", "Control law: adaptive (the paper's RBF-NN backstepping), hmpc (hybrid-MPC surrogate of the paper's baseline), pi (PI with dead band)",
                params.law, show = Law::name, parse = option(Law::parse, Law::NAMES)],
            [parameter String "reference_mode", "Reference source: filter (height_setpoint through 1/(s/omega_ref+1)^4) or direct (inputs x_d_in .. x_d_dddot_in)",
                params.reference_mode, show = ReferenceMode::name, parse = option(ReferenceMode::parse, "filter, direct")],
            [parameter Boolean "network_enabled", "Use the RBF network term F_delta_hat (the network of network_file, default resources/rbf_network.json); false: the law without it",
                network_enabled],
            // Controller's model of the suspension.
            [parameter Real "A_as" in "m2", "Air-spring effective area", params.a_as, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "h0" in "m", "Air-spring design height (model volume A_as*(h0 + x1))", params.h0, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "p_atm" in "bar", "Atmospheric pressure", params.p_atm, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "s_p" in "Pa/bar", "Pascal per bar", params.s_p, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "g" in "m/s2", "Gravity", params.g, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "gamma", "Ratio of specific heats of air", params.gas.gamma, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "R" in "J/(kg.K)", "Specific gas constant of air", params.gas.r, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "f1" in "N/A", "Tanh damper model: yield force slope f = f1*I + f2", params.damper.f1, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "f2" in "N", "Tanh damper model: yield force at 0 A", params.damper.f2, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "a1" in "s/(m.A)", "Tanh damper model: alpha = a1*I + a2", params.damper.a1, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "a2" in "s/m", "Tanh damper model: alpha at 0 A", params.damper.a2, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "b1" in "1/A", "Tanh damper model: beta = b1*I + b2", params.damper.b1, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "b2", "Tanh damper model: beta at 0 A", params.damper.b2, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "c1" in "N.s/(m.A)", "Tanh damper model: c = c1*I + c2", params.damper.c1, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "c2" in "N.s/m", "Tanh damper model: viscous coefficient at 0 A", params.damper.c2, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "I_damper" in "A", "Damper coil current I: passed to the damper_current output and used by the damper model and the network input (0 A in the paper's runs)", params.damper_current, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "sign_width" in "m", "x_w of s(x1) = tanh(x1/x_w) in the damper model; 0 gives the paper's sign(x1)", params.sign_width, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Boolean "damper_rate_position_term", "Include beta*s'(x1)*x2 in the damper force rate (exact derivative of the smoothed model); false: velocity part only, as printed in the spec", params.damper_rate_position_term],
            // Valve model.
            [parameter Real "P_r" in "bar", "Reservoir pressure, absolute (controller's valve model)", params.p_reservoir, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "T_s" in "K", "Reservoir air temperature", params.t_supply, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "T_nom" in "K", "Nominal spring air temperature (deflation conversion, quasi-static hmpc)", params.t_nominal, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "C_q", "Valve discharge coefficient", params.orifice.c_q, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "S_x" in "m2", "Valve orifice area", params.orifice.area, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "r_lam", "Pressure ratio above which the orifice law blends linearly to zero flow", params.orifice.r_lam, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            // Reference and measurement filter.
            [parameter Real "omega_ref" in "rad/s", "Corner frequency of the fourth-order setpoint filter", params.omega_ref, check = parameter, then = |m: &mut ControllerFmu| m.touched("omega_ref")],
            [parameter Real "ref_rate_limit" in "m/s", "Rate limit on the setpoint before the filter (0: off)", params.ref_rate_limit, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Boolean "ref_start_at_measured", "Start the setpoint filter at the first measured height (bumpless start); false: at the setpoint", params.ref_start_at_measured],
            [parameter Real "meas_filter_hz" in "Hz", "Cut-off of the first-order low-pass on x1 and x2 (0: off)", params.meas_filter_hz, check = parameter, then = |m: &mut ControllerFmu| m.touched("meas_filter_hz")],
            // Adaptive law.
            [parameter Real "k1", "Backstepping gain k1 (Table 2)", params.k1, check = parameter, then = |m: &mut ControllerFmu| m.touched("k1")],
            [parameter Real "k2", "Backstepping gain k2 (Table 2)", params.k2, check = parameter, then = |m: &mut ControllerFmu| m.touched("k2")],
            [parameter Real "k3", "Backstepping gain k3 (Table 2)", params.k3, check = parameter, then = |m: &mut ControllerFmu| m.touched("k3")],
            [parameter Real "alpha_c", "Integral-error weight alpha in xi = e_n + alpha*e1 (Table 2)", params.alpha_c, check = parameter, then = |m: &mut ControllerFmu| m.touched("alpha_c")],
            [parameter Real "eps_r", "Robust term's epsilon_r (residual bound 0.2785*eps_r)", params.eps_r, check = parameter, then = |m: &mut ControllerFmu| m.touched("eps_r")],
            [parameter Real "d_max" in "bar/s", "Bound of the pressure disturbance used by the robust term", params.d_max, check = parameter, then = |m: &mut ControllerFmu| m.touched("d_max")],
            [parameter Real "tau_k" in "s", "Delay compensator horizon: z_a = integral of u over the last tau_k (0: off)", params.tau_k, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "lambda", "Mass estimator gain (SI), w_hat' = lambda*e2*S", params.lambda, check = parameter, then = |m: &mut ControllerFmu| m.touched("lambda")],
            [parameter Real "rho" in "1/kg", "Smoothing of the projection of w_hat = 1/m_s_hat", params.rho, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "m_min" in "kg", "Lower bound of the sprung-mass estimate", params.m_min, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "m_max" in "kg", "Upper bound of the sprung-mass estimate", params.m_max, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Boolean "static_balance_start", "Start m_s_hat from the static balance A_as*s_p*(x3 - p_atm)/g at the first step (car at rest); false: from m_s_hat0", params.static_balance_start],
            [parameter Real "m_s_hat0" in "kg", "Start value of m_s_hat when static_balance_start is false; also the nominal mass of hmpc then", params.m_s_hat0, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Boolean "adaptation", "Online adaptation of the network weights, W_hat' = -gamma_w*e2*h/m_min", params.adaptation],
            [parameter Real "gamma_w", "Network weight adaptation gain gamma_w", params.gamma_w, check = parameter, then = |m: &mut ControllerFmu| m.touched("gamma_w")],
            [parameter Boolean "anti_windup", "Hold the integral e_n (adaptive) or the PI integral while a duty is clipped at 1", params.anti_windup],
            [parameter Boolean "use_air_temperature", "Use the air_temperature input for the heat-flow estimate and the deflation conversion; false: Qdot_hat = 0 and T = T_nom", params.use_air_temperature],
            [parameter Real "h_heat" in "W/(m2.K)", "Heat transfer coefficient for Qdot_hat (use_air_temperature)", params.h_heat, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "A_heat" in "m2", "Heat exchange surface for Qdot_hat (use_air_temperature)", params.heat_area, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            [parameter Real "T_amb" in "K", "Ambient temperature for Qdot_hat (use_air_temperature)", params.t_ambient, check = parameter, then = ControllerFmu::refresh_initial_outputs],
            // hmpc.
            [parameter Integer "hmpc_N", "hmpc horizon N in samples (3^N mode sequences are searched)",
                params.hmpc_horizon, check = integer_parameter, then = |m: &mut ControllerFmu| m.touched("hmpc_N")],
            [parameter Real "T_mpc" in "s", "hmpc sample time", params.t_mpc, check = parameter, then = |m: &mut ControllerFmu| m.touched("T_mpc")],
            [parameter Real "hmpc_q" in "1/m2", "hmpc weight of the squared height error", params.hmpc_q, check = parameter, then = |m: &mut ControllerFmu| m.touched("hmpc_q")],
            [parameter Real "hmpc_r", "hmpc weight of an open valve per sample", params.hmpc_r, check = parameter, then = |m: &mut ControllerFmu| m.touched("hmpc_r")],
            [parameter Real "hmpc_s", "hmpc weight of a mode change", params.hmpc_s, check = parameter, then = |m: &mut ControllerFmu| m.touched("hmpc_s")],
            [parameter String "hmpc_model", "hmpc prediction model: body_mode (nominal mass, adiabatic spring, linear damper) or quasi_static (height from the air mass at the load pressure; no body dynamics)",
                params.hmpc_model, show = HmpcModel::name, parse = option(HmpcModel::parse, "body_mode, quasi_static")],
            [parameter Integer "hmpc_substeps", "hmpc integration substeps per sample of the body-mode prediction",
                params.hmpc_substeps, check = integer_parameter],
            // pi.
            [parameter Real "pi_kp" in "1/m", "pi: duty per metre of height error", params.pi_kp, check = parameter, then = |m: &mut ControllerFmu| m.touched("pi_kp")],
            [parameter Real "pi_ki" in "1/(m.s)", "pi: duty per metre-second of integrated error", params.pi_ki, check = parameter, then = |m: &mut ControllerFmu| m.touched("pi_ki")],
            [parameter Real "pi_dead_band" in "m", "pi: dead band on |e1| (valves shut, integral held)", params.pi_dead_band, check = parameter, then = |m: &mut ControllerFmu| m.touched("pi_dead_band")],
            // Outputs.
            [output Real "duty_inflate", "Duty cycle of the inflating valve (reservoir to spring), 0..1", |m| m.outputs().duty_inflate],
            [output Real "duty_deflate", "Duty cycle of the deflating valve (spring to atmosphere), 0..1; never both non-zero", |m| m.outputs().duty_deflate],
            [output Real "damper_current" in "A", "Damper current command (the damper_current parameter)", |m| m.outputs().damper_current],
            [output Real "u" in "bar/s", "Pressure-rate command (hmpc, pi: the rate their duties give by the valve model)", |m| m.outputs().u],
            [output Real "x_d" in "m", "Shaped desired height", |m| m.outputs().x_d],
            [output Real "x_d_dot" in "m/s", "First derivative of x_d", |m| m.outputs().x_d_dot],
            [output Real "x_d_ddot" in "m/s2", "Second derivative of x_d", |m| m.outputs().x_d_ddot],
            [output Real "x_d_dddot" in "m/s3", "Third derivative of x_d", |m| m.outputs().x_d_dddot],
            [output Real "e1" in "m", "Height error x1 - x_d", |m| m.outputs().e1],
            [output Real "e2", "Second backstepping error e2 = e1' + k1*eta + xi (adaptive)", |m| m.outputs().e2],
            [output Real "e3", "Third backstepping error (adaptive)", |m| m.outputs().e3],
            [output Real "m_s_hat" in "kg", "Sprung-mass estimate 1/p(w_hat) (hmpc, pi: the nominal mass)", |m| m.outputs().m_s_hat],
            [output Real "F_delta_hat" in "N", "Network estimate of the damper force the tanh model misses", |m| m.outputs().f_delta_hat],
            [output Real "z_a" in "bar", "Delay compensator: integral of u over the last tau_k", |m| m.outputs().z_a],
            [output Real "e_n" in "m.s", "Integral of e1 (adaptive) or the PI integral", |m| m.outputs().e_n],
            [output Real "F_damper_model" in "N", "Tanh model damper force at the measured state", |m| m.outputs().f_damper_model],
            [output Real "mdot_des" in "kg/s", "Demanded air-mass rate (positive into the spring)", |m| m.outputs().mdot_des],
            [output Boolean "duty_saturated", "A duty was clipped at 1 in the last step", |m| m.outputs().duty_saturated],
            [output Integer "mode", "Valve mode of the last step: +1 inflate, 0 hold, -1 deflate", |m| m.outputs().mode],
            // Robust estimation (docs/control.md): every entry off by default (the paper's
            // law bit for bit); appended last so earlier value references do not move.
            [input Real "a_s" in "m/s2", "Body acceleration (accelerometer; kinematic, up positive, 0 at rest), used only with pe_rate > 0 and pe_accel = a_s_input or auto", inputs.a_s, check = input],
            [parameter String "meas_filter_scope", "What the measurement low-pass (meas_filter_hz) feeds: all (x1, x2 filtered everywhere) or feedback (x1, x2 and S filtered for the feedback law; the estimators on the raw signals)",
                params.meas_filter_scope, show = FilterScope::name, parse = option(FilterScope::parse, FilterScope::NAMES), then = |m: &mut ControllerFmu| m.touched("meas_filter_scope")],
            [parameter Real "pe_rate" in "1/s", "Rate of the prediction-error (composite) term of the mass estimator, w_hat' += pe_rate*phi*eps/(phi^2 + 1 N^2) (0: off)", params.pe_rate, check = parameter, then = |m: &mut ControllerFmu| m.touched("pe_rate")],
            [parameter String "pe_accel", "Acceleration of the prediction error: a_s_input (the a_s input), rate_derivative (filtered derivative of x2) or auto (a_s; if a_s reads exactly 0 since initialization while x2 moves by more than 0.01 m/s for 0.2 s, the rate derivative at pe_fallback_hz, with one warning)",
                params.pe_accel, show = AccelSource::name, parse = option(AccelSource::parse, AccelSource::NAMES), then = |m: &mut ControllerFmu| m.touched("pe_accel")],
            [parameter Real "pe_filter_hz" in "Hz", "Corner of the second-order low-pass on both sides of the prediction error", params.pe_filter_hz, check = parameter, then = |m: &mut ControllerFmu| m.touched("pe_filter_hz")],
            [parameter Real "sigma_mass" in "1/s", "Leakage (sigma-modification) of w_hat toward its start value (0: off)", params.sigma_mass, check = parameter, then = |m: &mut ControllerFmu| m.touched("sigma_mass")],
            [parameter Real "sigma_nn" in "1/s", "Leakage of the network weights toward their trained values (0: off)", params.sigma_nn, check = parameter, then = |m: &mut ControllerFmu| m.touched("sigma_nn")],
            [parameter Boolean "leak_e_mod", "e-modification: scale sigma_mass and sigma_nn by |e2|", params.leak_e_mod, then = |m: &mut ControllerFmu| m.touched("leak_e_mod")],
            [parameter Real "e2_dead_zone", "Dead zone on e2 for the tracking-driven adaptation of m_s_hat and the network weights (0: off)", params.e2_dead_zone, check = parameter, then = |m: &mut ControllerFmu| m.touched("e2_dead_zone")],
            [parameter Real "nn_weight_bound" in "N", "Largest change of a network weight from its trained value (0: no bound)", params.nn_weight_bound, check = parameter, then = |m: &mut ControllerFmu| m.touched("nn_weight_bound")],
            [parameter Boolean "mass_windup_limit", "Hold w_hat within 5*rho of the projection band (no windup beyond a mass bound)", params.mass_windup_limit, then = |m: &mut ControllerFmu| m.touched("mass_windup_limit")],
            // Issue 13 (appended: earlier value references do not move).
            [parameter String "gains", "Gain preset: paper (Table 2 as printed, every robust-estimation switch off) or tuned (found by harness tune, docs/control.md section 8). It sets the defaults of the gains and switches; a parameter set to another value than its start value keeps it, in any order of the set calls",
                gains, show = GainPreset::name, parse = option(GainPreset::parse, GainPreset::NAMES), then = ControllerFmu::apply_preset],
            [parameter Real "sched_r_lo" in "m/s", "Roughness scheduling: roughness (RMS of x2 above the measurement filter's corner) where the blend to the rough-road setting starts", params.sched_r_lo, check = parameter, then = |m: &mut ControllerFmu| m.touched("sched_r_lo")],
            [parameter Real "sched_r_hi" in "m/s", "Roughness scheduling: roughness where the blend reaches the rough-road setting (filtered feedback, k*_rough); 0: off", params.sched_r_hi, check = parameter, then = |m: &mut ControllerFmu| m.touched("sched_r_hi")],
            [parameter Real "sched_hz" in "Hz", "Roughness scheduling: corner of the low-pass on the squared rate", params.sched_hz, check = parameter, then = |m: &mut ControllerFmu| m.touched("sched_hz")],
            [parameter Real "k1_rough", "Roughness scheduling: k1 on a rough road", params.k1_rough, check = parameter, then = |m: &mut ControllerFmu| m.touched("k1_rough")],
            [parameter Real "k2_rough", "Roughness scheduling: k2 on a rough road", params.k2_rough, check = parameter, then = |m: &mut ControllerFmu| m.touched("k2_rough")],
            [parameter Real "k3_rough", "Roughness scheduling: k3 on a rough road", params.k3_rough, check = parameter, then = |m: &mut ControllerFmu| m.touched("k3_rough")],
            [parameter Real "pe_fallback_hz" in "Hz", "With pe_accel = auto: the prediction error's filter corner once it fell back to the rate derivative", params.pe_fallback_hz, check = parameter, then = |m: &mut ControllerFmu| m.touched("pe_fallback_hz")],
            [parameter Real "pe_smooth_hz" in "Hz", "While the prediction error's acceleration is the rate derivative: its filter corner on a smooth road, blended by the roughness schedule toward the rough-road corner (pe_fallback_hz, or pe_filter_hz with pe_accel = rate_derivative); needs sched_r_hi > 0 (0: off)", params.pe_smooth_hz, check = parameter, then = |m: &mut ControllerFmu| m.touched("pe_smooth_hz")],
            [parameter Real "pi_filter_hz" in "Hz", "The pi law's cut-off of the measurement low-pass (0: meas_filter_hz)", params.pi_filter_hz, check = parameter, then = |m: &mut ControllerFmu| m.touched("pi_filter_hz")],
            [parameter Real "hmpc_filter_hz" in "Hz", "The hmpc law's cut-off of the measurement low-pass (0: meas_filter_hz)", params.hmpc_filter_hz, check = parameter, then = |m: &mut ControllerFmu| m.touched("hmpc_filter_hz")],
            [parameter Real "wrong_way_band" in "m", "Wrong-way interlock (every law): the deflating valve stays shut while the feedback's height is more than this below x_d, the inflating one while more than this above (0: off)", params.wrong_way_band, check = parameter, then = |m: &mut ControllerFmu| m.touched("wrong_way_band")],
            [parameter Real "pi_wrong_way_band" in "m", "The pi law's wrong-way interlock band (0: wrong_way_band)", params.pi_wrong_way_band, check = parameter, then = |m: &mut ControllerFmu| m.touched("pi_wrong_way_band")],
            [parameter Real "hmpc_wrong_way_band" in "m", "The hmpc law's wrong-way interlock band (0: wrong_way_band)", params.hmpc_wrong_way_band, check = parameter, then = |m: &mut ControllerFmu| m.touched("hmpc_wrong_way_band")],
            [parameter Real "ref_lead" in "s", "Preview: the adaptive law tracks the reference this far ahead (0: off); the x_d outputs stay the reference", params.ref_lead, check = parameter, then = |m: &mut ControllerFmu| m.touched("ref_lead")],
            [parameter Real "pi_ref_lead" in "s", "The pi law's preview of the reference (0: off; no fallback to ref_lead)", params.pi_ref_lead, check = parameter, then = |m: &mut ControllerFmu| m.touched("pi_ref_lead")],
            [parameter Real "hmpc_ref_lead" in "s", "The hmpc law's preview of the reference (0: off; no fallback to ref_lead)", params.hmpc_ref_lead, check = parameter, then = |m: &mut ControllerFmu| m.touched("hmpc_ref_lead")],
            [parameter String "hmpc_damping", "hmpc body-mode prediction's damper force: linear (c*x2, controller.md 7) or tanh (the whole tanh model)",
                params.hmpc_damping, show = HmpcDamping::name, parse = option(HmpcDamping::parse, HmpcDamping::NAMES), then = |m: &mut ControllerFmu| m.touched("hmpc_damping")],
        ];
        // Appended last so earlier value references do not move; its setter reads the
        // file (the table's free-text rows cannot refuse a value).
        table.push(
            Variable::string(
                "network_file",
                Causality::Parameter,
                Variability::Fixed,
                |m: &ControllerFmu| m.network_file.clone(),
            )
            .describe("RBF network file, relative to the FMU's resources/ or absolute; read when set (a missing or malformed file is refused). Shipped: rbf_network.json (the paper's bench strokes, default) and network_wide.json (strokes over -30 .. +80 mm)")
            .set_string(ControllerFmu::set_network_file),
        );
        table
    }

    fn new_default() -> Self {
        let gains = DEFAULT_GAINS;
        let mut m = ControllerFmu {
            params: ControllerParams::preset(gains),
            gains,
            pinned: Vec::new(),
            network_enabled: true,
            inputs: ControllerInputs {
                x3: 5.4, // Table 2's initial spring pressure: a valid absolute pressure
                air_temperature: 293.15,
                ..ControllerInputs::default()
            },
            network_file: NETWORK_FILE.to_string(),
            resources: None,
            network: None,
            controller: None,
            initial_outputs: ControllerOutputs::default(),
        };
        m.refresh_initial_outputs();
        m
    }

    fn load_resources(
        &mut self,
        resources: Option<&Path>,
        log: &mut dyn Log,
    ) -> Result<(), ModelError> {
        let dir = resources.ok_or_else(|| {
            ModelError::new(format!("no fmuResourceLocation given: the controller reads its network from <resources>/{NETWORK_FILE}"))
        })?;
        let path = dir.join(NETWORK_FILE);
        let net = network_cache::load(&path).map_err(ModelError::new)?;
        let untrained = net.weights().iter().all(|&w| w == 0.0);
        log.info(&format!(
            "network {}: {} neurons{}; {}",
            path.display(),
            net.len(),
            if untrained {
                ", all weights zero (untrained)"
            } else {
                ""
            },
            net.description()
        ));
        self.network = Some(net);
        self.resources = Some(dir.to_path_buf());
        Ok(())
    }

    fn exit_initialization(
        &mut self,
        _start_time: f64,
        log: &mut dyn Log,
    ) -> Result<(), ModelError> {
        let network = if self.network_enabled {
            Some(self.network.clone().ok_or_else(|| {
                ModelError::new(format!(
                    "network_enabled is true but no network was loaded (network_file \"{}\")",
                    self.network_file
                ))
            })?)
        } else {
            None
        };
        let mut c = Controller::new(self.params.clone(), network).map_err(ModelError::new)?;
        // Initial outputs show the start estimate from the inputs set in initialization.
        // Inputs that are not valid yet are not an error here: the first step checks
        // (and samples) the inputs the master has set by then.
        let _ = c.prime(&self.inputs);
        log.info(&format!(
            "controller ready: law {}, gains {}{}, reference {}, network {}",
            self.params.law.name(),
            self.gains.name(),
            if self.pinned.is_empty() {
                String::new()
            } else {
                format!(" (set explicitly: {})", self.pinned.join(", "))
            },
            self.params.reference_mode.name(),
            if self.network_enabled {
                format!("on ({})", self.network_file)
            } else {
                "off".to_string()
            }
        ));
        self.controller = Some(c);
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, log: &mut dyn Log) -> StepOutcome {
        let Some(c) = self.controller.as_mut() else {
            return StepOutcome::Error("do_step before the controller was initialised".into());
        };
        match c.step(&self.inputs, h) {
            Ok(()) => {
                for w in c.take_warnings() {
                    log.warning(&format!("t = {t} s: {w}"));
                }
                StepOutcome::Ok
            }
            Err(e) => StepOutcome::Error(ModelError::new(format!("t = {t} s: {e}"))),
        }
    }
}

#[cfg(feature = "export")]
fmi2_export::export_fmi2!(ControllerFmu);
