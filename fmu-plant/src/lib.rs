//! The plant FMU (`mrd_aas_plant`): the variable table of the quarter-vehicle MRD-AAS plant
//! and a thin adapter from `fmi2_export::Model` to `suspension::plant::Plant`.
//!
//! Every default is `PlantParams::default()` / `PlantInputs::default()` (the start values
//! of modelDescription.xml are read from them). Parameters are set before
//! `fmi2ExitInitializationMode`, where the plant is built; inputs are held over each step.
//! Outputs are the plant's values at the FMU's time, computed at the end of each step with
//! that step's inputs, so no output depends directly on an input (`depends_on` is empty).

use fmi2_export::*;
use serde::{Deserialize, Serialize};
use suspension::plant::{
    check_input, check_integer_parameter, check_real_parameter, DamperModel, InitMode, Plant,
    PlantInputs, PlantOutputs, PlantParams, RoadClass, RoadSynthesis, Solver, ValveMode,
};

/// Frees the road tables the plants of this copy of the library share when the host
/// unloads it (`dlclose` runs `.fini_array`): Rust drops no static, and hosts that load a
/// fresh copy per simulation (fmpy's `simulate_fmu`) would keep every copy's tables.
#[cfg(all(target_os = "linux", feature = "export"))]
#[used]
#[link_section = ".fini_array"]
static RELEASE_ROAD_TABLES_ON_UNLOAD: extern "C" fn() = {
    extern "C" fn release() {
        suspension::plant::road::table_cache::release_all();
    }
    release
};

/// The model instance: parameters and inputs as set by the master, and the plant once
/// initialization is done.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PlantFmu {
    pub params: PlantParams,
    pub inputs: PlantInputs,
    pub plant: Option<Plant>,
    pub start_time: f64,
    pub stop_time: Option<f64>,
}

impl Default for PlantFmu {
    fn default() -> Self {
        PlantFmu {
            params: PlantParams::default(),
            inputs: PlantInputs::default(),
            plant: None,
            start_time: 0.0,
            stop_time: None,
        }
    }
}

impl PlantFmu {
    /// Outputs at the FMU's time. Before the plant exists (initialization mode) they are
    /// the initial outputs for the current parameters and inputs (NaN if those are bad).
    pub fn outputs(&self) -> PlantOutputs {
        match &self.plant {
            Some(p) => *p.outputs(),
            None => Plant::initial_outputs(self.params.clone(), &self.inputs, self.start_time)
                .unwrap_or_else(|_| nan_outputs()),
        }
    }

    fn h_int_effective(&self) -> f64 {
        self.params.effective_h_int().0
    }
}

fn nan_outputs() -> PlantOutputs {
    let n = f64::NAN;
    PlantOutputs {
        time: n,
        z_s: n,
        v_s: n,
        a_s: n,
        z_u: n,
        v_u: n,
        a_u: n,
        delta: n,
        delta_dot: n,
        p_bar: n,
        temperature: n,
        m_a: n,
        volume: n,
        spring_height: n,
        f_as: n,
        f_d: n,
        f_tire: n,
        z_r: n,
        zr_dot: n,
        mdot_in: n,
        mdot_out: n,
        mdot_dist: n,
        qdot: n,
        f_d_tanh: n,
        lift_off_time: n,
        zeta: n,
        i_eff: n,
        air_inflated: n,
        air_deflated: n,
        distance: n,
    }
}

/// Validation hook of every Real parameter: the plant's own per-parameter check (its
/// range, from the same table as the model description's `min`/`max`).
fn parameter(name: &'static str, v: &mut f64) -> SetOutcome {
    check_real_parameter(name, *v).into()
}

/// Validation hook of every Real input: non-finite and out-of-domain values are refused,
/// duties and the current are clamped with a warning.
fn input(name: &'static str, v: &mut f64) -> SetOutcome {
    match check_input(name, *v) {
        Ok((value, warning)) => {
            *v = value;
            match warning {
                None => SetOutcome::Accepted,
                Some(w) => SetOutcome::Warning(w),
            }
        }
        Err(e) => SetOutcome::refused(e),
    }
}

/// Validation hook of every Integer parameter: the plant's own per-parameter check.
fn integer_parameter(name: &'static str, v: &mut i32) -> SetOutcome {
    check_integer_parameter(name, i64::from(*v)).into()
}

impl Model for PlantFmu {
    const INFO: ModelInfo = ModelInfo::new(
        "mrd_aas_plant",
        "{064b36ef-db5c-43fb-a781-67ff48809b68}",
        "Quarter vehicle with an active air spring (PWM inflation/deflation valves) and an MR damper \
                          on an ISO 8608 road (plant.md of the MRD-AAS reproduction)",
    )
    .author("mrd-aas project")
    .version(env!("CARGO_PKG_VERSION"))
    .experiment(0.0, 20.0, 1e-3);

    fn variables() -> Vec<Variable<Self>> {
        // min/max of every Real and Integer row: `suspension::ranges::PLANT_RANGES`.
        variables![PlantFmu, ranges = suspension::ranges::PLANT_RANGES;
            // --- air spring ---
            [parameter Real "A_as" in "m2", "Effective area of the air spring (Table 2)", params.a_as, check = parameter],
            [parameter Real "h0" in "m", "Spring height at the design position (Table 2 z0, meaning assumed): V = A_as (h0 + delta)", params.h0, check = parameter],
            [parameter Real "h_min_spring" in "m", "Minimum spring height (bump stop): a step that takes h0 + delta below it fails with fmi2Error", params.h_min_spring, check = parameter],
            [parameter Real "h_heat" in "W/(m2.K)", "Heat transfer coefficient to the ambient (Table 2 A_heat)", params.h_heat, check = parameter],
            [parameter Real "A_heat_surf" in "m2", "Heat exchange surface (assumed equal to A_as)", params.a_heat_surf, check = parameter],
            [parameter Real "gamma" in "1", "Ratio of specific heats of air", params.gas.gamma, check = parameter],
            [parameter Real "R" in "J/(kg.K)", "Specific gas constant of air", params.gas.r, check = parameter],
            [parameter Real "g" in "m/s2", "Gravity", params.g, check = parameter],
            [parameter Real "p_atm" in "bar", "Atmospheric pressure (absolute)", params.p_atm_bar, check = parameter],
            [parameter Real "p0" in "bar", "Initial spring pressure (absolute), used when init_mode = given_pressure", params.p0_bar, check = parameter],
            [parameter String "init_mode", "Initial air mass: static_equilibrium (pressure from the force balance at the initial m_s, body at rest) \
                 or given_pressure (p0)", params.init_mode, show = InitMode::as_str, parse = InitMode::parse],
            [parameter Real "T_amb" in "K", "Ambient temperature, also the initial air temperature", params.t_amb, check = parameter],
            // --- valves ---
            [parameter Real "P_r" in "bar", "Reservoir (supply) pressure, absolute (assumed)", params.p_reservoir_bar, check = parameter],
            [parameter Real "T_s" in "K", "Supply air temperature (assumed)", params.t_supply, check = parameter],
            [parameter Real "C_q" in "1", "Discharge coefficient of both valves (Table 2)", params.valve.c_q, check = parameter],
            [parameter Real "S_x" in "m2", "Orifice area of both valves (Table 2)", params.valve.area, check = parameter],
            [parameter Real "r_lam" in "1", "Pressure ratio above which the unchoked flow law is replaced by a linear blend to 0 at r = 1", params.valve.r_lam, check = parameter],
            [parameter String "valve_mode", "Valve model: averaged (flow = duty x open flow) or switching (open for duty x T_pwm at the start of each \
                 PWM period; the solver lands on the edges)", params.valve_mode, show = ValveMode::as_str, parse = ValveMode::parse],
            [parameter Real "T_pwm" in "s", "PWM period of the switching valves (assumed)", params.t_pwm, check = parameter],
            // --- masses and tire ---
            [parameter Real "m_u" in "kg", "Unsprung mass (Table 2)", params.m_u, check = parameter],
            [parameter Real "m_s_design" in "kg", "Design sprung mass: the static tire load is (m_s_design + m_u) g and z_s = 0 at it (assumed)", params.m_s_design, check = parameter],
            [parameter Real "k_t" in "N/m", "Tire radial stiffness (assumed)", params.k_t, check = parameter],
            [parameter Real "c_t" in "N.s/m", "Tire radial damping (assumed)", params.c_t, check = parameter],
            // --- MR damper ---
            [parameter String "damper_model", "MR damper model: tanh (the paper's eq. 3-4 with the commanded current), smooth_hysteretic (default \
                 true damper: saturation, accumulator, seal friction, coil lag) or bouc_wen (h_int capped at 5e-5 s)", params.damper_model, show = DamperModel::as_str, parse = DamperModel::parse],
            [parameter Real "f1" in "N/A", "Damper yield force per ampere (Table 2)", params.damper_tanh.f1, check = parameter],
            [parameter Real "f2" in "N", "Damper yield force at 0 A (Table 2)", params.damper_tanh.f2, check = parameter],
            [parameter Real "a1" in "s/(m.A)", "tanh velocity gain per ampere (Table 2)", params.damper_tanh.a1, check = parameter],
            [parameter Real "a2" in "s/m", "tanh velocity gain at 0 A (Table 2)", params.damper_tanh.a2, check = parameter],
            [parameter Real "b1" in "1/A", "tanh displacement gain per ampere (Table 2)", params.damper_tanh.b1, check = parameter],
            [parameter Real "b2" in "1", "tanh displacement gain at 0 A (Table 2)", params.damper_tanh.b2, check = parameter],
            [parameter Real "c1" in "N.s/(m.A)", "Viscous coefficient per ampere (Table 2)", params.damper_tanh.c1, check = parameter],
            [parameter Real "c2" in "N.s/m", "Viscous coefficient at 0 A (Table 2)", params.damper_tanh.c2, check = parameter],
            [parameter Real "I_sat" in "A", "Saturation current of the magnetic circuit (smooth_hysteretic)", params.i_sat, check = parameter],
            [parameter Real "r_alpha" in "1", "Velocity-gain ratio of the smooth model", params.r_alpha, check = parameter],
            [parameter Real "x_w" in "m", "Width of the smooth displacement transition (replaces sign(delta))", params.x_w, check = parameter],
            [parameter Real "k_acc" in "N/m", "Gas accumulator stiffness of the damper", params.k_acc, check = parameter],
            [parameter Real "F_f" in "N", "Seal friction force", params.f_friction, check = parameter],
            [parameter Real "x_f" in "m", "Seal friction pre-sliding displacement", params.x_f, check = parameter],
            [parameter Real "eta_c" in "1/s", "Coil lag rate of the effective current", params.eta_c, check = parameter],
            [parameter Real "A_bw" in "1", "Bouc-Wen A", params.a_bw, check = parameter],
            [parameter Real "z_max" in "m", "Bouc-Wen saturation displacement", params.z_max, check = parameter],
            [parameter Real "beta_bw" in "1/m2", "Bouc-Wen beta", params.beta_bw, check = parameter],
            [parameter Real "gamma_bw" in "1/m2", "Bouc-Wen gamma", params.gamma_bw, check = parameter],
            // --- road ---
            [parameter String "road_class", "ISO 8608 road class: flat, A, B, C, D, E, F, G or H (harmonic superposition, profile 0 at the start)", params.road_class, show = RoadClass::as_str, parse = RoadClass::parse],
            [parameter Integer "road_seed", "Seed of the SplitMix64 phase generator of the road",
                params.road_seed, check = integer_parameter],
            [parameter Integer "N_road",
                "Number of spatial frequencies of the road (both ends of [n_min, n_max] included)",
                params.n_road, check = integer_parameter],
            [parameter Real "n_min" in "1/m", "Lowest spatial frequency of the road (cycles/m)", params.n_min, check = parameter],
            [parameter Real "n_max" in "1/m", "Highest spatial frequency of the road (cycles/m)", params.n_max, check = parameter],
            [parameter Real "n0" in "1/m", "Reference spatial frequency of ISO 8608 (cycles/m)", params.n0, check = parameter],
            [parameter Real "road_knot_spacing" in "m", "Knot spacing of the precomputed road table (cubic Hermite between knots)", params.road_knot_spacing, check = parameter],
            [parameter Real "v" in "km/h", "Vehicle speed: travelled distance x = v (t - t_start)", params.speed_kmh, check = parameter],
            // --- integration ---
            [parameter Real "h_int" in "s", "RK4 internal step; each fmi2DoStep takes ceil(h/h_int) equal substeps (capped at 5e-5 s for bouc_wen)", params.h_int, check = parameter],
            [calculated Real "h_int_effective" in "s", "RK4 internal step actually used (h_int, capped for bouc_wen)",
                |s| s.h_int_effective()],
            // --- inputs ---
            [input Real "m_s" in "kg", "Sprung mass, e.g. the payload stages", inputs.m_s, check = input],
            [input Real "duty_inflate" in "1", "PWM duty of the inflation valve; a value outside [min, max] is clamped to it with a warning", inputs.duty_inflate, check = input],
            [input Real "duty_deflate" in "1", "PWM duty of the deflation valve; a value outside [min, max] is clamped to it with a warning", inputs.duty_deflate, check = input],
            [input Real "damper_current" in "A", "Commanded MR damper coil current; below min (negative) it is clamped to min with a warning, above max refused", inputs.damper_current, check = input],
            [input Real "d_n" in "bar/s", "Pressure disturbance added to dp/dt of the spring", inputs.d_n, check = input],
            [input Real "z_r_ext" in "m", "Additive road height (bumps, a recorded profile), held over each step", inputs.z_r_ext, check = input],
            // --- outputs ---
            [output Real "z_s" in "m", "Body displacement from the design static position (up positive)", |s| s.outputs().z_s],
            [output Real "v_s" in "m/s", "Body velocity", |s| s.outputs().v_s],
            [output Real "a_s" in "m/s2", "Body acceleration (ride comfort), with the inputs of the last step", |s| s.outputs().a_s],
            [output Real "z_u" in "m", "Wheel displacement", |s| s.outputs().z_u],
            [output Real "v_u" in "m/s", "Wheel velocity", |s| s.outputs().v_u],
            [output Real "a_u" in "m/s2", "Wheel acceleration", |s| s.outputs().a_u],
            [output Real "delta" in "m", "Suspension deflection z_s - z_u (extension positive): the ride-height sensor", |s| s.outputs().delta],
            [output Real "delta_dot" in "m/s", "Suspension deflection rate", |s| s.outputs().delta_dot],
            [output Real "p" in "bar", "Air spring pressure (absolute)", |s| s.outputs().p_bar],
            [output Real "T" in "K", "Air temperature in the spring", |s| s.outputs().temperature],
            [output Real "m_a" in "kg", "Air mass in the spring", |s| s.outputs().m_a],
            [output Real "V" in "m3", "Air spring volume", |s| s.outputs().volume],
            [output Real "spring_height" in "m", "Air spring height h0 + delta", |s| s.outputs().spring_height],
            [output Real "F_as" in "N", "Air spring force A_as (p - p_atm)", |s| s.outputs().f_as],
            [output Real "F_d" in "N", "MR damper force of the plant's damper model (positive resists extension)", |s| s.outputs().f_d],
            [output Real "F_tire" in "N", "Tire force (>= 0: the tire cannot pull)", |s| s.outputs().f_tire],
            [output Real "z_r" in "m", "Road height under the wheel (profile + z_r_ext)", |s| s.outputs().z_r],
            [output Real "zr_dot" in "m/s", "Road height rate under the wheel", |s| s.outputs().zr_dot],
            [output Real "mdot_in" in "kg/s", "Mass flow through the inflation valve", |s| s.outputs().mdot_in],
            [output Real "mdot_out" in "kg/s", "Mass flow through the deflation valve", |s| s.outputs().mdot_out],
            [output Real "mdot_dist" in "kg/s", "Equivalent mass flow of the pressure disturbance d_n", |s| s.outputs().mdot_dist],
            [output Real "Qdot" in "W", "Heat flow from the ambient into the air", |s| s.outputs().qdot],
            [output Real "F_d_tanh" in "N", "The paper's tanh damper model at the current state and commanded current (the controller's nominal model)", |s| s.outputs().f_d_tanh],
            [output Real "F_d_error" in "N", "Damper modelling error F_d - F_d_tanh (what the controller's network learns)",
                |s| { let o = s.outputs(); o.f_d - o.f_d_tanh }],
            [output Real "lift_off_time" in "s", "Total time with the wheel off the road", |s| s.outputs().lift_off_time],
            [output Real "zeta" in "1", "Damper hysteresis state (seal friction zeta_f, or Bouc-Wen zeta in m)", |s| s.outputs().zeta],
            [output Real "i_eff" in "A", "Effective damper coil current (first-order lag of damper_current)", |s| s.outputs().i_eff],
            [output Real "air_inflated" in "kg", "Total air mass inflated since the start (air use)", |s| s.outputs().air_inflated],
            [output Real "air_deflated" in "kg", "Total air mass deflated since the start (air use)", |s| s.outputs().air_deflated],
            [output Real "distance" in "m", "Travelled distance since the start", |s| s.outputs().distance],
            // --- integrator choice (last, so that the older variables keep their value
            // references and indices) ---
            [parameter String "solver", "Integrator of each fmi2DoStep: rk4 (ceil(h/h_int) equal substeps, the default) or dopri5 (embedded \
                 Dormand-Prince 5(4) with error control by rtol and atol; PWM edges, road knots and communication points are step boundaries)",
                params.solver, show = Solver::as_str, parse = Solver::parse],
            [parameter Real "rtol" in "1", "dopri5 relative tolerance (unused by rk4)", params.rtol, check = parameter],
            [parameter Real "atol" in "1", "dopri5 absolute tolerance, in each state's unit (unused by rk4)", params.atol, check = parameter],
            // --- road synthesis (last, for the same reason) ---
            [parameter String "road_synthesis", "How the road table's knots are summed: exact (every cosine by libm, the default) or rotation \
                 (each harmonic rotated from knot to knot by a fixed angle, re-anchored by libm every 256 knots: the same profile within \
                 round-off, about 1e-15 m on class B, but other bits; about 20 times cheaper to build)",
                params.road_synthesis, show = RoadSynthesis::as_str, parse = RoadSynthesis::parse],
        ]
    }

    fn new_default() -> Self {
        Self::default()
    }

    fn setup_experiment(
        &mut self,
        start_time: f64,
        stop_time: Option<f64>,
        _tolerance: Option<f64>,
    ) -> Result<(), ModelError> {
        if !start_time.is_finite() {
            return Err(ModelError::new(format!(
                "startTime = {start_time} must be finite"
            )));
        }
        self.start_time = start_time;
        self.stop_time = stop_time;
        Ok(())
    }

    fn exit_initialization(
        &mut self,
        start_time: f64,
        log: &mut dyn Log,
    ) -> Result<(), ModelError> {
        self.start_time = start_time;
        let plant = Plant::new(
            self.params.clone(),
            &self.inputs,
            start_time,
            self.stop_time,
        )
        .map_err(ModelError::new)?;
        for note in plant.notices() {
            log.info(note);
        }
        let o = plant.outputs();
        log.info(&format!(
            "initialized ({}) at t = {start_time} s: m_s = {} kg, p = {} bar, road {} at {} km/h, h_int = {} s",
            self.params.init_mode.as_str(),
            plant.last_inputs().m_s,
            o.p_bar,
            self.params.road_class.as_str(),
            self.params.speed_kmh,
            plant.h_int_effective()
        ));
        self.plant = Some(plant);
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, _log: &mut dyn Log) -> StepOutcome {
        let Some(plant) = self.plant.as_mut() else {
            return StepOutcome::Error("fmi2DoStep before the plant was initialized".into());
        };
        match plant.step(t, h, &self.inputs) {
            Ok(warnings) if warnings.is_empty() => StepOutcome::Ok,
            Ok(warnings) => StepOutcome::Warning(warnings.join("; ")),
            // The plant keeps its state of t: readable, but the run cannot go on.
            Err(e) => StepOutcome::Error(ModelError::new(e)),
        }
    }
}

#[cfg(feature = "export")]
fmi2_export::export_fmi2!(PlantFmu);
