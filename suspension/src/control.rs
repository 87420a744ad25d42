//! The ride-height control laws of controller.md: the paper's adaptive RBFNN backstepping
//! law (`adaptive`), the hybrid-MPC surrogate (`hmpc`) and a PI baseline (`pi`), behind
//! one [`Controller`] that the controller FMU wraps.
//!
//! Timing (one controller step per communication step): [`Controller::step`] samples the
//! inputs at the start of the step, computes the outputs (the command held over the step)
//! and then advances every integral, filter and estimator once by `h`.

pub mod adaptive;
mod delay_line;
pub mod duty;
pub mod hmpc;
mod modes;
mod params;
pub mod pi;
pub mod projection;
pub mod reference;

pub use modes::{AccelSource, FilterScope, Law, ReferenceMode};
pub use params::{
    check_input, check_integer_parameter, check_real_parameter, ControllerParams, FieldValue,
    GainPreset, DEFAULT_GAMMA_W, PRESET_FIELDS,
};

use crate::ranges::{controller_range, Range, MAX_CONTROLLER_STEP};
use crate::rbf::RbfNetwork;
use adaptive::{AdaptiveScratch, AdaptiveState, Measured};
use hmpc::HmpcProblem;
use pi::{PiGains, PiState};
use reference::{Reference, ReferenceFilter};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::sync::OnceLock;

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
    /// `pe_accel = a_s_input` or `auto`).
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
    /// Roughness scheduling: low-passed `(x2 - x2_filtered)^2`, (m/s)^2.
    #[serde(default)]
    rough: f64,
}

/// The per-step coefficients `1 - exp(-2 pi f h)` of the measurement low-pass and of the
/// roughness filter, kept for the step size they were computed at (the step rarely
/// changes; `exp` is slow). Derived, not state: any two compare equal.
#[derive(Debug, Clone, Default)]
struct FilterCoefficients {
    /// Bits of `(corner, sched_hz, h)` of `coef`.
    at: Option<[u64; 3]>,
    coef: (f64, f64),
}

impl PartialEq for FilterCoefficients {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl FilterCoefficients {
    fn at(&mut self, corner: f64, sched_hz: f64, h: f64) -> (f64, f64) {
        let key = [corner.to_bits(), sched_hz.to_bits(), h.to_bits()];
        if self.at != Some(key) {
            self.coef = (
                1.0 - (-2.0 * std::f64::consts::PI * corner * h).exp(),
                1.0 - (-2.0 * std::f64::consts::PI * sched_hz * h).exp(),
            );
            self.at = Some(key);
        }
        self.coef
    }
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
    /// Scratch of the adaptive law (the network basis; recomputed every step).
    #[serde(skip)]
    scratch: AdaptiveScratch,
    #[serde(skip)]
    filter_coefficients: FilterCoefficients,
}

/// FMU names of the checked inputs, in the order of [`Controller::check_inputs`].
pub const INPUT_NAMES: [&str; 10] = [
    "x1",
    "x2",
    "x3",
    "height_setpoint",
    "x_d_in",
    "x_d_dot_in",
    "x_d_ddot_in",
    "x_d_dddot_in",
    "air_temperature",
    "a_s",
];

/// The ranges of [`INPUT_NAMES`], looked up once (the step checks its inputs every step).
fn input_ranges() -> &'static [&'static Range; 10] {
    static RANGES: OnceLock<[&'static Range; 10]> = OnceLock::new();
    RANGES.get_or_init(|| {
        INPUT_NAMES.map(|n| controller_range(n).expect("every controller input has a range"))
    })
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
            scratch: AdaptiveScratch::default(),
            filter_coefficients: FilterCoefficients::default(),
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
        let used = [
            true,
            true,
            true,
            true,
            direct,
            direct,
            direct,
            direct,
            self.params.use_air_temperature,
            self.params.law == Law::Adaptive
                && self.params.pe_rate > 0.0
                && self.params.pe_accel != AccelSource::RateDerivative,
        ];
        let values = [
            i.x1,
            i.x2,
            i.x3,
            i.height_setpoint,
            i.x_d,
            i.x_d_dot,
            i.x_d_ddot,
            i.x_d_dddot,
            i.air_temperature,
            i.a_s,
        ];
        let ranges = input_ranges();
        for k in 0..INPUT_NAMES.len() {
            // The bounds are finite, so `contains` also refuses NaN and infinities; the
            // named check (by FMU name, in the table) gives the message.
            if used[k] && !ranges[k].contains(values[k]) {
                check_input(INPUT_NAMES[k], values[k]).map_err(ControlError::Input)?;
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
        let corner = self.params.filter_hz();
        let meas = if corner > 0.0 {
            let (a, b) = self.filter_coefficients.at(corner, self.params.sched_hz, h);
            filter_coef = Some(a);
            let mut f = self.meas.unwrap_or(MeasurementFilter {
                x1: i.x1,
                x2: i.x2,
                rough: 0.0,
            });
            f.x1 += a * (i.x1 - f.x1);
            f.x2 += a * (i.x2 - f.x2);
            if self.params.sched_r_hi > 0.0 {
                // Road roughness: power of the rate above the filter's corner.
                let d = i.x2 - f.x2;
                f.rough += b * (d * d - f.rough);
            }
            Some(f)
        } else {
            None
        };
        // Roughness schedule: 0 on a smooth road (raw feedback, smooth-road gains) .. 1 on
        // a rough one (filtered feedback, rough-road gains).
        let p = &self.params;
        let schedule = meas.filter(|_| p.sched_r_hi > 0.0).map(|f| {
            ((f.rough.sqrt() - p.sched_r_lo) / (p.sched_r_hi - p.sched_r_lo)).clamp(0.0, 1.0)
        });
        let k = match schedule {
            Some(sg) => [
                p.k1 + sg * (p.k1_rough - p.k1),
                p.k2 + sg * (p.k2_rough - p.k2),
                p.k3 + sg * (p.k3_rough - p.k3),
            ],
            None => [p.k1, p.k2, p.k3],
        };
        let (x1, x2) = match (meas, schedule) {
            (Some(f), Some(sg)) => (i.x1 + sg * (f.x1 - i.x1), i.x2 + sg * (f.x2 - i.x2)),
            (Some(f), None) => (f.x1, f.x2),
            (None, _) => (i.x1, i.x2),
        };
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
            schedule,
            k,
        };
        // The reference the laws track: `ref_lead` s ahead of the one reported (a preview
        // that lets a law lower the body before the valve saturates, section 4d).
        let lead = p.ref_lead();
        let ahead = (lead > 0.0 && p.reference_mode == ReferenceMode::Filter)
            .then(|| self.reference.ahead(i.height_setpoint, lead));
        let r_law = match &ahead {
            Some(f) => f.output(),
            None if lead > 0.0 => r.ahead(lead),
            None => r,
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
                    &mut self.scratch,
                    &m,
                    &r_law,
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
                        ReferenceMode::Filter => ahead
                            .as_ref()
                            .unwrap_or(&self.reference)
                            .predict_x_d(i.height_setpoint, p.t_mpc, &mut x_d[..n]),
                        ReferenceMode::Direct => {
                            for (kk, slot) in x_d[..n].iter_mut().enumerate() {
                                *slot = r_law.extrapolate((kk + 1) as f64 * p.t_mpc);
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
                let c = self.pi.step(&gains, x1 - r_law.x_d, h);
                out.duty_inflate = c.inflate;
                out.duty_deflate = c.deflate;
                out.duty_saturated = c.saturated;
                out.e_n = self.pi.integral;
                out.m_s_hat = self.hmpc.mass;
            }
        }
        // Wrong-way interlock: no deflating while the body is below the band, no inflating
        // while above (the law's own u and mdot_des are left as it computed them).
        let band = p.wrong_way_band();
        if band > 0.0 {
            let e = x1 - r.x_d;
            if e < -band {
                out.duty_deflate = 0.0;
            }
            if e > band {
                out.duty_inflate = 0.0;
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
            damping: p.hmpc_damping,
            tanh_f: p.damper.coefficients(p.damper_current).f,
            tanh_alpha: p.damper.coefficients(p.damper_current).alpha,
            tanh_beta: p.damper.coefficients(p.damper_current).beta,
            sign_width: p.sign_width,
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

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped() -> RbfNetwork {
        let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../fmu-controller/resources/rbf_network.json");
        RbfNetwork::load(&path).unwrap_or_else(|e| panic!("{e}"))
    }

    fn output_bits(o: &ControllerOutputs) -> String {
        // Debug prints the shortest round-trip form: equal text is equal bits (and the
        // sign of a zero shows).
        format!("{o:?}")
    }

    /// Steps the tuned preset with the shipped network twice, once as it runs and once
    /// with the weight update forced on every step (as if some weight were -0.0), over a
    /// body motion that takes `e2` in and out of the dead zone; outputs and weights must
    /// agree bit for bit. Returns the number of steps inside and outside the zone.
    fn held_weights_match_the_full_update(network: RbfNetwork) -> (usize, usize) {
        let params = ControllerParams::preset(GainPreset::Tuned);
        let dead_zone = params.e2_dead_zone;
        let mut fast = Controller::new(params.clone(), Some(network.clone())).unwrap();
        let mut full = Controller::new(params, Some(network)).unwrap();
        let (mut inside, mut outside) = (0, 0);
        for k in 0..6000 {
            let t = k as f64 * 1e-3;
            // Quiet, then a large slow swing, then quiet again.
            let amp = if (1500..4500).contains(&k) {
                0.09
            } else {
                0.002
            };
            let i = ControllerInputs {
                x1: 0.05 + amp * (3.0 * t).sin(),
                x2: 3.0 * amp * (3.0 * t).cos(),
                x3: 5.5 + 0.05 * (7.0 * t).sin(),
                height_setpoint: 0.05,
                a_s: -9.0 * amp * (3.0 * t).sin(),
                ..ControllerInputs::default()
            };
            full.scratch.no_negative_zero_weight = Some(false);
            fast.step(&i, 1e-3).unwrap();
            full.step(&i, 1e-3).unwrap();
            assert_eq!(
                output_bits(fast.outputs()),
                output_bits(full.outputs()),
                "step {k}"
            );
            let (wf, wu) = (fast.network().unwrap(), full.network().unwrap());
            assert!(
                wf.weights()
                    .iter()
                    .zip(wu.weights())
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "step {k}: weights"
            );
            if fast.outputs().e2.abs() > dead_zone {
                outside += 1;
            } else {
                inside += 1;
            }
        }
        (inside, outside)
    }

    #[test]
    fn weights_held_in_the_dead_zone_are_the_full_update_bit_for_bit() {
        let (inside, outside) = held_weights_match_the_full_update(shipped());
        assert!(inside > 1000 && outside > 500, "{inside} in, {outside} out");
    }

    /// The tuned preset's controller on `net` after one step at rest at +50 mm.
    fn tuned_after_one_step(net: RbfNetwork) -> Controller {
        let mut c =
            Controller::new(ControllerParams::preset(GainPreset::Tuned), Some(net)).unwrap();
        c.step(
            &ControllerInputs {
                x1: 0.05,
                x3: 5.5,
                height_setpoint: 0.05,
                ..ControllerInputs::default()
            },
            1e-3,
        )
        .unwrap();
        c
    }

    #[test]
    fn a_negative_zero_weight_takes_the_full_update() {
        // -0.0 + 0.0 is +0.0: with such a weight a zero-rate update need not be a no-op,
        // so it runs (and the comparison above holds with it too).
        let mut net = shipped();
        net.weights_mut()[7] = -0.0;
        net.weights_mut()[100] = -0.0;
        let c = tuned_after_one_step(net.clone());
        assert_eq!(c.scratch.no_negative_zero_weight, Some(false));
        held_weights_match_the_full_update(net);
        // Without one the weights hold (the check passes and is kept).
        let c = tuned_after_one_step(shipped());
        assert_eq!(c.scratch.no_negative_zero_weight, Some(true));
    }
}
