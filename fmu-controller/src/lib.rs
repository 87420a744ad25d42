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
    Causality, Log, Model, ModelInfo, SetResult, StepOutcome, Variability, Variable,
};
use serde::{Deserialize, Serialize};
use std::path::Path;
use suspension::control::hmpc::{HmpcModel, MAX_HORIZON};
use suspension::control::{
    Controller, ControllerInputs, ControllerOutputs, ControllerParams, Law, ReferenceMode,
};
// Robust estimation (issue 13).
use suspension::control::{AccelSource, FilterScope};
use suspension::rbf::RbfNetwork;

/// File the network is read from, inside the FMU's resources directory.
pub const NETWORK_FILE: &str = "rbf_network.json";

/// The controller FMU: parameters and inputs as set by the master, the network read at
/// instantiation, and the controller built at the end of initialization.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ControllerFmu {
    params: ControllerParams,
    /// Use the network term (F_delta_hat); off gives the law without it.
    network_enabled: bool,
    inputs: ControllerInputs,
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

    fn refresh_initial_outputs(&mut self) {
        self.initial_outputs = ControllerOutputs {
            damper_current: self.params.damper_current,
            m_s_hat: self.params.m_s_hat0,
            ..ControllerOutputs::default()
        };
    }
}

fn finite(name: &str, v: f64) -> Result<f64, String> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{name} = {v} is not finite"))
    }
}

type V = Variable<ControllerFmu>;

/// A Real parameter bound to a field of `ControllerParams`.
macro_rules! param {
    ($name:literal, $unit:expr, $desc:literal, $($f:ident).+) => {
        with_unit(
            V::real($name, Causality::Parameter, Variability::Fixed, |m: &ControllerFmu| m.params.$($f).+)
                .describe($desc)
                .set_real(|m: &mut ControllerFmu, v: f64| -> SetResult {
                    m.params.$($f).+ = finite($name, v)?;
                    m.refresh_initial_outputs();
                    Ok(None)
                }),
            $unit,
        )
    };
}

/// A Boolean parameter bound to a field of `ControllerParams`.
macro_rules! flag {
    ($name:literal, $desc:literal, $($f:ident).+) => {
        V::boolean($name, Causality::Parameter, Variability::Fixed, |m: &ControllerFmu| m.params.$($f).+)
            .describe($desc)
            .set_boolean(|m: &mut ControllerFmu, v: bool| -> SetResult {
                m.params.$($f).+ = v;
                Ok(None)
            })
    };
}

/// A Real input bound to a field of `ControllerInputs`.
macro_rules! input {
    ($name:literal, $unit:literal, $desc:literal, $f:ident) => {
        V::real(
            $name,
            Causality::Input,
            Variability::Continuous,
            |m: &ControllerFmu| m.inputs.$f,
        )
        .describe($desc)
        .unit($unit)
        .set_real(|m: &mut ControllerFmu, v: f64| -> SetResult {
            m.inputs.$f = finite(concat!("input ", $name), v)?;
            Ok(None)
        })
    };
}

/// A Real output read from the controller's outputs.
macro_rules! output {
    ($name:literal, $unit:expr, $desc:literal, $f:ident) => {
        with_unit(
            V::real(
                $name,
                Causality::Output,
                Variability::Continuous,
                |m: &ControllerFmu| m.outputs().$f,
            )
            .describe($desc),
            $unit,
        )
    };
}

fn with_unit(v: V, unit: &'static str) -> V {
    if unit.is_empty() {
        v
    } else {
        v.unit(unit)
    }
}

fn set_usize(name: &str, v: i32, lo: usize, hi: usize) -> Result<usize, String> {
    if v >= lo as i32 && v <= hi as i32 {
        Ok(v as usize)
    } else {
        Err(format!("{name} = {v} is outside {lo}..={hi}"))
    }
}

impl Model for ControllerFmu {
    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "MRD-AAS ride-height controller",
            model_identifier: "mrd_aas_controller",
            guid: "{a6b5c93c-0c58-419b-8d66-18ead862b617}",
            description: "Ride-height controller for a quarter car with an active air spring and an MR damper: \
the adaptive RBF-NN backstepping law with mass estimation and input-delay compensation of \
Sensors 2024, 24, 156 (law = adaptive), a hybrid-MPC surrogate (hmpc) and a PI baseline (pi). \
Inputs: measured height x1, velocity x2, spring pressure x3 and the height setpoint; outputs: \
the two valve duty cycles and the damper current. The RBF network in resources/rbf_network.json \
(6x9x4 Gaussian grid) is trained by `harness train` on the damper test-bench data of the plant's \
default damper; online, only its weights adapt (gamma_w; switch off with adaptation = false).",
            author: "mrd-aas project",
            version: "0.1.0",
            default_start: 0.0,
            default_stop: 20.0,
            default_step: 1e-3,
            extra_log_categories: &[],
        }
    }

    fn variables() -> Vec<V> {
        vec![
            // Inputs.
            input!("x1", "m", "Measured body height from the design position (up positive; the ride-height sensor's deflection in the default connection)", x1),
            input!("x2", "m/s", "Measured vertical velocity matching x1", x2),
            input!("x3", "bar", "Measured air-spring pressure, absolute (must be > 0)", x3),
            input!("height_setpoint", "m", "Requested height; it may jump, the controller shapes it with the fourth-order filter (omega_ref)", height_setpoint),
            input!("x_d_in", "m", "Desired height, used only with reference_mode = direct", x_d),
            input!("x_d_dot_in", "m/s", "First derivative of x_d_in (reference_mode = direct)", x_d_dot),
            input!("x_d_ddot_in", "m/s2", "Second derivative of x_d_in (reference_mode = direct)", x_d_ddot),
            input!("x_d_dddot_in", "m/s3", "Third derivative of x_d_in (reference_mode = direct)", x_d_dddot),
            input!("air_temperature", "K", "Measured spring air temperature, used only with use_air_temperature = true", air_temperature),
            // Law selection and options.
            V::string("law", Causality::Parameter, Variability::Fixed, |m: &ControllerFmu| m.params.law.name().to_string())
                .describe("Control law: adaptive (the paper's RBF-NN backstepping), hmpc (hybrid-MPC surrogate of the paper's baseline), pi (PI with dead band)")
                .set_string(|m: &mut ControllerFmu, s: &str| -> SetResult {
                    m.params.law = Law::parse(s).ok_or_else(|| format!("unknown law \"{s}\"; allowed: {}", Law::NAMES))?;
                    Ok(None)
                }),
            V::string("reference_mode", Causality::Parameter, Variability::Fixed, |m: &ControllerFmu| m.params.reference_mode.name().to_string())
                .describe("Reference source: filter (height_setpoint through 1/(s/omega_ref+1)^4) or direct (inputs x_d_in .. x_d_dddot_in)")
                .set_string(|m: &mut ControllerFmu, s: &str| -> SetResult {
                    m.params.reference_mode = ReferenceMode::parse(s).ok_or_else(|| format!("unknown reference_mode \"{s}\"; allowed: filter, direct"))?;
                    Ok(None)
                }),
            V::boolean("network_enabled", Causality::Parameter, Variability::Fixed, |m: &ControllerFmu| m.network_enabled)
                .describe("Use the RBF network term F_delta_hat (network from resources/rbf_network.json); false: the law without it")
                .set_boolean(|m: &mut ControllerFmu, v: bool| -> SetResult {
                    m.network_enabled = v;
                    Ok(None)
                }),
            // Controller's model of the suspension.
            param!("A_as", "m2", "Air-spring effective area", a_as),
            param!("h0", "m", "Air-spring design height (model volume A_as*(h0 + x1))", h0),
            param!("p_atm", "bar", "Atmospheric pressure", p_atm),
            param!("s_p", "Pa/bar", "Pascal per bar", s_p),
            param!("g", "m/s2", "Gravity", g),
            param!("gamma", "", "Ratio of specific heats of air", gas.gamma),
            param!("R", "J/(kg.K)", "Specific gas constant of air", gas.r),
            param!("f1", "N/A", "Tanh damper model: yield force slope f = f1*I + f2", damper.f1),
            param!("f2", "N", "Tanh damper model: yield force at 0 A", damper.f2),
            param!("a1", "s/(m.A)", "Tanh damper model: alpha = a1*I + a2", damper.a1),
            param!("a2", "s/m", "Tanh damper model: alpha at 0 A", damper.a2),
            param!("b1", "1/A", "Tanh damper model: beta = b1*I + b2", damper.b1),
            param!("b2", "", "Tanh damper model: beta at 0 A", damper.b2),
            param!("c1", "N.s/(m.A)", "Tanh damper model: c = c1*I + c2", damper.c1),
            param!("c2", "N.s/m", "Tanh damper model: viscous coefficient at 0 A", damper.c2),
            param!("I_damper", "A", "Damper coil current I: passed to the damper_current output and used by the damper model and the network input (0 A in the paper's runs)", damper_current),
            param!("sign_width", "m", "x_w of s(x1) = tanh(x1/x_w) in the damper model; 0 gives the paper's sign(x1)", sign_width),
            flag!("damper_rate_position_term", "Include beta*s'(x1)*x2 in the damper force rate (exact derivative of the smoothed model); false: velocity part only, as printed in the spec", damper_rate_position_term),
            // Valve model.
            param!("P_r", "bar", "Reservoir pressure, absolute (controller's valve model)", p_reservoir),
            param!("T_s", "K", "Reservoir air temperature", t_supply),
            param!("T_nom", "K", "Nominal spring air temperature (deflation conversion, quasi-static hmpc)", t_nominal),
            param!("C_q", "", "Valve discharge coefficient", orifice.c_q),
            param!("S_x", "m2", "Valve orifice area", orifice.area),
            param!("r_lam", "", "Pressure ratio above which the orifice law blends linearly to zero flow", orifice.r_lam),
            // Reference and measurement filter.
            param!("omega_ref", "rad/s", "Corner frequency of the fourth-order setpoint filter", omega_ref),
            param!("ref_rate_limit", "m/s", "Rate limit on the setpoint before the filter (0: off)", ref_rate_limit),
            flag!("ref_start_at_measured", "Start the setpoint filter at the first measured height (bumpless start); false: at the setpoint", ref_start_at_measured),
            param!("meas_filter_hz", "Hz", "Cut-off of the first-order low-pass on x1 and x2 (0: off)", meas_filter_hz),
            // Adaptive law.
            param!("k1", "", "Backstepping gain k1 (Table 2)", k1),
            param!("k2", "", "Backstepping gain k2 (Table 2)", k2),
            param!("k3", "", "Backstepping gain k3 (Table 2)", k3),
            param!("alpha_c", "", "Integral-error weight alpha in xi = e_n + alpha*e1 (Table 2)", alpha_c),
            param!("eps_r", "", "Robust term's epsilon_r (residual bound 0.2785*eps_r)", eps_r),
            param!("d_max", "bar/s", "Bound of the pressure disturbance used by the robust term", d_max),
            param!("tau_k", "s", "Delay compensator horizon: z_a = integral of u over the last tau_k (0: off)", tau_k),
            param!("lambda", "", "Mass estimator gain (SI), w_hat' = lambda*e2*S", lambda),
            param!("rho", "1/kg", "Smoothing of the projection of w_hat = 1/m_s_hat", rho),
            param!("m_min", "kg", "Lower bound of the sprung-mass estimate", m_min),
            param!("m_max", "kg", "Upper bound of the sprung-mass estimate", m_max),
            flag!("static_balance_start", "Start m_s_hat from the static balance A_as*s_p*(x3 - p_atm)/g at the first step (car at rest); false: from m_s_hat0", static_balance_start),
            param!("m_s_hat0", "kg", "Start value of m_s_hat when static_balance_start is false; also the nominal mass of hmpc then", m_s_hat0),
            flag!("adaptation", "Online adaptation of the network weights, W_hat' = -gamma_w*e2*h/m_min", adaptation),
            param!("gamma_w", "", "Network weight adaptation gain gamma_w", gamma_w),
            flag!("anti_windup", "Hold the integral e_n (adaptive) or the PI integral while a duty is clipped at 1", anti_windup),
            flag!("use_air_temperature", "Use the air_temperature input for the heat-flow estimate and the deflation conversion; false: Qdot_hat = 0 and T = T_nom", use_air_temperature),
            param!("h_heat", "W/(m2.K)", "Heat transfer coefficient for Qdot_hat (use_air_temperature)", h_heat),
            param!("A_heat", "m2", "Heat exchange surface for Qdot_hat (use_air_temperature)", heat_area),
            param!("T_amb", "K", "Ambient temperature for Qdot_hat (use_air_temperature)", t_ambient),
            // hmpc.
            V::integer("hmpc_N", Causality::Parameter, Variability::Fixed, |m: &ControllerFmu| m.params.hmpc_horizon as i32)
                .describe("hmpc horizon N in samples (3^N mode sequences, at most 10)")
                .set_integer(|m: &mut ControllerFmu, v: i32| -> SetResult {
                    m.params.hmpc_horizon = set_usize("hmpc_N", v, 1, MAX_HORIZON)?;
                    Ok(None)
                }),
            param!("T_mpc", "s", "hmpc sample time", t_mpc),
            param!("hmpc_q", "1/m2", "hmpc weight of the squared height error", hmpc_q),
            param!("hmpc_r", "", "hmpc weight of an open valve per sample", hmpc_r),
            param!("hmpc_s", "", "hmpc weight of a mode change", hmpc_s),
            V::string("hmpc_model", Causality::Parameter, Variability::Fixed, |m: &ControllerFmu| m.params.hmpc_model.name().to_string())
                .describe("hmpc prediction model: body_mode (nominal mass, adiabatic spring, linear damper) or quasi_static (height from the air mass at the load pressure; no body dynamics)")
                .set_string(|m: &mut ControllerFmu, s: &str| -> SetResult {
                    m.params.hmpc_model = HmpcModel::parse(s).ok_or_else(|| format!("unknown hmpc_model \"{s}\"; allowed: body_mode, quasi_static"))?;
                    Ok(None)
                }),
            V::integer("hmpc_substeps", Causality::Parameter, Variability::Fixed, |m: &ControllerFmu| m.params.hmpc_substeps as i32)
                .describe("hmpc integration substeps per sample of the body-mode prediction")
                .set_integer(|m: &mut ControllerFmu, v: i32| -> SetResult {
                    m.params.hmpc_substeps = set_usize("hmpc_substeps", v, 1, 1000)?;
                    Ok(None)
                }),
            // pi.
            param!("pi_kp", "1/m", "pi: duty per metre of height error", pi_kp),
            param!("pi_ki", "1/(m.s)", "pi: duty per metre-second of integrated error", pi_ki),
            param!("pi_dead_band", "m", "pi: dead band on |e1| (valves shut, integral held)", pi_dead_band),
            // Outputs.
            output!("duty_inflate", "", "Duty cycle of the inflating valve (reservoir to spring), 0..1", duty_inflate),
            output!("duty_deflate", "", "Duty cycle of the deflating valve (spring to atmosphere), 0..1; never both non-zero", duty_deflate),
            output!("damper_current", "A", "Damper current command (the damper_current parameter)", damper_current),
            output!("u", "bar/s", "Pressure-rate command (hmpc, pi: the rate their duties give by the valve model)", u),
            output!("x_d", "m", "Shaped desired height", x_d),
            output!("x_d_dot", "m/s", "First derivative of x_d", x_d_dot),
            output!("x_d_ddot", "m/s2", "Second derivative of x_d", x_d_ddot),
            output!("x_d_dddot", "m/s3", "Third derivative of x_d", x_d_dddot),
            output!("e1", "m", "Height error x1 - x_d", e1),
            output!("e2", "", "Second backstepping error e2 = e1' + k1*eta + xi (adaptive)", e2),
            output!("e3", "", "Third backstepping error (adaptive)", e3),
            output!("m_s_hat", "kg", "Sprung-mass estimate 1/p(w_hat) (hmpc, pi: the nominal mass)", m_s_hat),
            output!("F_delta_hat", "N", "Network estimate of the damper force the tanh model misses", f_delta_hat),
            output!("z_a", "bar", "Delay compensator: integral of u over the last tau_k", z_a),
            output!("e_n", "m.s", "Integral of e1 (adaptive) or the PI integral", e_n),
            output!("F_damper_model", "N", "Tanh model damper force at the measured state", f_damper_model),
            output!("mdot_des", "kg/s", "Demanded air-mass rate (positive into the spring)", mdot_des),
            V::boolean("duty_saturated", Causality::Output, Variability::Discrete, |m: &ControllerFmu| m.outputs().duty_saturated)
                .describe("A duty was clipped at 1 in the last step"),
            V::integer("mode", Causality::Output, Variability::Discrete, |m: &ControllerFmu| m.outputs().mode)
                .describe("Valve mode of the last step: +1 inflate, 0 hold, -1 deflate"),
            // ---- BEGIN robust estimation (issue 13, docs/control.md): every entry off by
            // default; appended last so earlier value references do not move. ----
            input!("a_s", "m/s2", "Body acceleration (accelerometer; kinematic, up positive, 0 at rest), used only with pe_rate > 0 and pe_accel = a_s_input", a_s),
            V::string("meas_filter_scope", Causality::Parameter, Variability::Fixed, |m: &ControllerFmu| m.params.meas_filter_scope.name().to_string())
                .describe("What the measurement low-pass (meas_filter_hz) feeds: all (x1, x2 filtered everywhere) or feedback (x1, x2 and S filtered for the feedback law; the estimators on the raw signals)")
                .set_string(|m: &mut ControllerFmu, s: &str| -> SetResult {
                    m.params.meas_filter_scope = FilterScope::parse(s).ok_or_else(|| format!("unknown meas_filter_scope \"{s}\"; allowed: {}", FilterScope::NAMES))?;
                    Ok(None)
                }),
            param!("pe_rate", "1/s", "Rate of the prediction-error (composite) term of the mass estimator, w_hat' += pe_rate*phi*eps/(phi^2 + 1 N^2) (0: off)", pe_rate),
            V::string("pe_accel", Causality::Parameter, Variability::Fixed, |m: &ControllerFmu| m.params.pe_accel.name().to_string())
                .describe("Acceleration of the prediction error: a_s_input (the a_s input) or rate_derivative (filtered derivative of x2)")
                .set_string(|m: &mut ControllerFmu, s: &str| -> SetResult {
                    m.params.pe_accel = AccelSource::parse(s).ok_or_else(|| format!("unknown pe_accel \"{s}\"; allowed: {}", AccelSource::NAMES))?;
                    Ok(None)
                }),
            param!("pe_filter_hz", "Hz", "Corner of the second-order low-pass on both sides of the prediction error", pe_filter_hz),
            param!("sigma_mass", "1/s", "Leakage (sigma-modification) of w_hat toward its start value (0: off)", sigma_mass),
            param!("sigma_nn", "1/s", "Leakage of the network weights toward their trained values (0: off)", sigma_nn),
            flag!("leak_e_mod", "e-modification: scale sigma_mass and sigma_nn by |e2|", leak_e_mod),
            param!("e2_dead_zone", "", "Dead zone on e2 for the tracking-driven adaptation of m_s_hat and the network weights (0: off)", e2_dead_zone),
            param!("nn_weight_bound", "N", "Largest change of a network weight from its trained value (0: no bound)", nn_weight_bound),
            flag!("mass_windup_limit", "Hold w_hat within 5*rho of the projection band (no windup beyond a mass bound)", mass_windup_limit),
            // ---- END robust estimation ----
        ]
    }

    fn new_default() -> Self {
        let mut m = ControllerFmu {
            params: ControllerParams::default(),
            network_enabled: true,
            inputs: ControllerInputs {
                x3: 5.4, // Table 2's initial spring pressure: a valid absolute pressure
                air_temperature: 293.15,
                ..ControllerInputs::default()
            },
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
    ) -> Result<(), String> {
        let dir = resources.ok_or_else(|| {
            format!("no fmuResourceLocation given: the controller reads its network from <resources>/{NETWORK_FILE}")
        })?;
        let path = dir.join(NETWORK_FILE);
        let net = RbfNetwork::load(&path).map_err(|e| e.to_string())?;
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
        Ok(())
    }

    fn exit_initialization(&mut self, _start_time: f64, log: &mut dyn Log) -> Result<(), String> {
        let network = if self.network_enabled {
            Some(self.network.clone().ok_or_else(|| {
                format!("network_enabled is true but no network was loaded from <resources>/{NETWORK_FILE}")
            })?)
        } else {
            None
        };
        let mut c = Controller::new(self.params.clone(), network).map_err(|e| e.to_string())?;
        // Initial outputs show the start estimate from the inputs set in initialization.
        // Inputs that are not valid yet are not an error here: the first step checks
        // (and samples) the inputs the master has set by then.
        let _ = c.prime(&self.inputs);
        log.info(&format!(
            "controller ready: law {}, reference {}, network {}",
            self.params.law.name(),
            self.params.reference_mode.name(),
            if self.network_enabled { "on" } else { "off" }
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
            Err(e) => StepOutcome::Error(format!("t = {t} s: {e}")),
        }
    }

    fn serialize_state(&self) -> Vec<u8> {
        bincode::serialize(self).expect("controller state serialises")
    }

    fn deserialize_state(bytes: &[u8]) -> Result<Self, String> {
        bincode::deserialize(bytes).map_err(|e| format!("controller state: {e}"))
    }
}

fmi2_export::export_fmi2!(ControllerFmu);
