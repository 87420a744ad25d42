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
    check_input, check_real_parameter, DamperModel, InitMode, Plant, PlantInputs, PlantOutputs,
    PlantParams, RoadClass, ValveMode,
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

/// A Real parameter stored at `params.<field path>`, checked on its own when set.
macro_rules! real_parameter {
    ($name:literal, $unit:literal, $desc:literal, $($field:tt)+) => {
        Variable::real($name, Causality::Parameter, Variability::Fixed, |s: &PlantFmu| s.params.$($field)+)
            .describe($desc)
            .unit($unit)
            .set_real(|s, v| {
                check_real_parameter($name, v).map_err(|e| e.to_string())?;
                s.params.$($field)+ = v;
                Ok(None)
            })
    };
}

/// A String parameter holding one of a named enum's values.
macro_rules! option_parameter {
    ($name:literal, $ty:ty, $desc:literal, $field:ident) => {
        Variable::string(
            $name,
            Causality::Parameter,
            Variability::Fixed,
            |s: &PlantFmu| s.params.$field.as_str().to_string(),
        )
        .describe($desc)
        .set_string(|s, v| {
            s.params.$field = <$ty>::parse(v).map_err(|e| e.to_string())?;
            Ok(None)
        })
    };
}

/// A Real input: non-finite and out-of-domain values are refused, duties and the current
/// are clamped with a warning.
macro_rules! input {
    ($name:literal, $unit:literal, $desc:literal, $field:ident) => {
        Variable::real(
            $name,
            Causality::Input,
            Variability::Continuous,
            |s: &PlantFmu| s.inputs.$field,
        )
        .describe($desc)
        .unit($unit)
        .set_real(|s, v| {
            let (value, warning) = check_input($name, v).map_err(|e| e.to_string())?;
            s.inputs.$field = value;
            Ok(warning)
        })
    };
}

/// A Real output read from the plant's outputs.
macro_rules! output {
    ($name:literal, $unit:literal, $desc:literal, $field:ident) => {
        Variable::real(
            $name,
            Causality::Output,
            Variability::Continuous,
            |s: &PlantFmu| s.outputs().$field,
        )
        .describe($desc)
        .unit($unit)
    };
}

fn int_parameter_error(name: &str, value: i32, reason: &str) -> String {
    format!("parameter {name} = {value}: {reason}")
}

impl Model for PlantFmu {
    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "mrd_aas_plant",
            model_identifier: "mrd_aas_plant",
            guid: "{064b36ef-db5c-43fb-a781-67ff48809b68}",
            description: "Quarter vehicle with an active air spring (PWM inflation/deflation valves) and an MR damper \
                          on an ISO 8608 road (plant.md of the MRD-AAS reproduction)",
            author: "mrd-aas project",
            version: env!("CARGO_PKG_VERSION"),
            default_start: 0.0,
            default_stop: 20.0,
            default_step: 1e-3,
            extra_log_categories: &[],
        }
    }

    fn variables() -> Vec<Variable<Self>> {
        use Causality::*;
        use Variability::*;
        vec![
            // --- air spring ---
            real_parameter!("A_as", "m2", "Effective area of the air spring (Table 2)", a_as),
            real_parameter!("h0", "m", "Spring height at the design position (Table 2 z0, meaning assumed): V = A_as (h0 + delta)", h0),
            real_parameter!(
                "h_min_spring",
                "m",
                "Minimum spring height (bump stop): a step that takes h0 + delta below it fails with fmi2Error",
                h_min_spring
            ),
            real_parameter!("h_heat", "W/(m2.K)", "Heat transfer coefficient to the ambient (Table 2 A_heat)", h_heat),
            real_parameter!("A_heat_surf", "m2", "Heat exchange surface (assumed equal to A_as)", a_heat_surf),
            real_parameter!("gamma", "1", "Ratio of specific heats of air", gas.gamma),
            real_parameter!("R", "J/(kg.K)", "Specific gas constant of air", gas.r),
            real_parameter!("g", "m/s2", "Gravity", g),
            real_parameter!("p_atm", "bar", "Atmospheric pressure (absolute)", p_atm_bar),
            real_parameter!("p0", "bar", "Initial spring pressure (absolute), used when init_mode = given_pressure", p0_bar),
            option_parameter!(
                "init_mode",
                InitMode,
                "Initial air mass: static_equilibrium (pressure from the force balance at the initial m_s, body at rest) \
                 or given_pressure (p0)",
                init_mode
            ),
            real_parameter!("T_amb", "K", "Ambient temperature, also the initial air temperature", t_amb),
            // --- valves ---
            real_parameter!("P_r", "bar", "Reservoir (supply) pressure, absolute (assumed)", p_reservoir_bar),
            real_parameter!("T_s", "K", "Supply air temperature (assumed)", t_supply),
            real_parameter!("C_q", "1", "Discharge coefficient of both valves (Table 2)", valve.c_q),
            real_parameter!("S_x", "m2", "Orifice area of both valves (Table 2)", valve.area),
            real_parameter!(
                "r_lam",
                "1",
                "Pressure ratio above which the unchoked flow law is replaced by a linear blend to 0 at r = 1",
                valve.r_lam
            ),
            option_parameter!(
                "valve_mode",
                ValveMode,
                "Valve model: averaged (flow = duty x open flow) or switching (open for duty x T_pwm at the start of each \
                 PWM period; the solver lands on the edges)",
                valve_mode
            ),
            real_parameter!("T_pwm", "s", "PWM period of the switching valves (assumed)", t_pwm),
            // --- masses and tire ---
            real_parameter!("m_u", "kg", "Unsprung mass (Table 2)", m_u),
            real_parameter!(
                "m_s_design",
                "kg",
                "Design sprung mass: the static tire load is (m_s_design + m_u) g and z_s = 0 at it (assumed)",
                m_s_design
            ),
            real_parameter!("k_t", "N/m", "Tire radial stiffness (assumed)", k_t),
            real_parameter!("c_t", "N.s/m", "Tire radial damping (assumed)", c_t),
            // --- MR damper ---
            option_parameter!(
                "damper_model",
                DamperModel,
                "MR damper model: tanh (the paper's eq. 3-4 with the commanded current), smooth_hysteretic (default \
                 true damper: saturation, accumulator, seal friction, coil lag) or bouc_wen (h_int capped at 5e-5 s)",
                damper_model
            ),
            real_parameter!("f1", "N/A", "Damper yield force per ampere (Table 2)", damper_tanh.f1),
            real_parameter!("f2", "N", "Damper yield force at 0 A (Table 2)", damper_tanh.f2),
            real_parameter!("a1", "s/(m.A)", "tanh velocity gain per ampere (Table 2)", damper_tanh.a1),
            real_parameter!("a2", "s/m", "tanh velocity gain at 0 A (Table 2)", damper_tanh.a2),
            real_parameter!("b1", "1/A", "tanh displacement gain per ampere (Table 2)", damper_tanh.b1),
            real_parameter!("b2", "1", "tanh displacement gain at 0 A (Table 2)", damper_tanh.b2),
            real_parameter!("c1", "N.s/(m.A)", "Viscous coefficient per ampere (Table 2)", damper_tanh.c1),
            real_parameter!("c2", "N.s/m", "Viscous coefficient at 0 A (Table 2)", damper_tanh.c2),
            real_parameter!("I_sat", "A", "Saturation current of the magnetic circuit (smooth_hysteretic)", i_sat),
            real_parameter!("r_alpha", "1", "Velocity-gain ratio of the smooth model", r_alpha),
            real_parameter!("x_w", "m", "Width of the smooth displacement transition (replaces sign(delta))", x_w),
            real_parameter!("k_acc", "N/m", "Gas accumulator stiffness of the damper", k_acc),
            real_parameter!("F_f", "N", "Seal friction force", f_friction),
            real_parameter!("x_f", "m", "Seal friction pre-sliding displacement", x_f),
            real_parameter!("eta_c", "1/s", "Coil lag rate of the effective current", eta_c),
            real_parameter!("A_bw", "1", "Bouc-Wen A", a_bw),
            real_parameter!("z_max", "m", "Bouc-Wen saturation displacement", z_max),
            real_parameter!("beta_bw", "1/m2", "Bouc-Wen beta", beta_bw),
            real_parameter!("gamma_bw", "1/m2", "Bouc-Wen gamma", gamma_bw),
            // --- road ---
            option_parameter!(
                "road_class",
                RoadClass,
                "ISO 8608 road class: flat, A, B, C, D, E, F, G or H (harmonic superposition, profile 0 at the start)",
                road_class
            ),
            Variable::integer("road_seed", Parameter, Fixed, |s: &PlantFmu| s.params.road_seed as i32)
                .describe("Seed of the SplitMix64 phase generator of the road (>= 0)")
                .set_integer(|s, v| {
                    if v < 0 {
                        return Err(int_parameter_error("road_seed", v, "must be >= 0"));
                    }
                    s.params.road_seed = v as u64;
                    Ok(None)
                }),
            Variable::integer("N_road", Parameter, Fixed, |s: &PlantFmu| s.params.n_road as i32)
                .describe("Number of spatial frequencies of the road (>= 2, both ends of [n_min, n_max] included)")
                .set_integer(|s, v| {
                    if v < 2 {
                        return Err(int_parameter_error("N_road", v, "must be >= 2"));
                    }
                    s.params.n_road = v as u32;
                    Ok(None)
                }),
            real_parameter!("n_min", "1/m", "Lowest spatial frequency of the road (cycles/m)", n_min),
            real_parameter!("n_max", "1/m", "Highest spatial frequency of the road (cycles/m)", n_max),
            real_parameter!("n0", "1/m", "Reference spatial frequency of ISO 8608 (cycles/m)", n0),
            real_parameter!(
                "road_knot_spacing",
                "m",
                "Knot spacing of the precomputed road table (cubic Hermite between knots)",
                road_knot_spacing
            ),
            real_parameter!("v", "km/h", "Vehicle speed (>= 0): travelled distance x = v (t - t_start)", speed_kmh),
            // --- integration ---
            real_parameter!(
                "h_int",
                "s",
                "RK4 internal step; each fmi2DoStep takes ceil(h/h_int) equal substeps (capped at 5e-5 s for bouc_wen)",
                h_int
            ),
            Variable::real("h_int_effective", CalculatedParameter, Fixed, |s: &PlantFmu| s.h_int_effective())
                .describe("RK4 internal step actually used (h_int, capped for bouc_wen)")
                .unit("s"),
            // --- inputs ---
            input!("m_s", "kg", "Sprung mass (> 0), e.g. the payload stages", m_s),
            input!(
                "duty_inflate",
                "1",
                "PWM duty of the inflation valve in [0, 1] (clamped with a warning)",
                duty_inflate
            ),
            input!(
                "duty_deflate",
                "1",
                "PWM duty of the deflation valve in [0, 1] (clamped with a warning)",
                duty_deflate
            ),
            input!("damper_current", "A", "Commanded MR damper coil current (>= 0; negative is clamped to 0)", damper_current),
            input!("d_n", "bar/s", "Pressure disturbance added to dp/dt of the spring", d_n),
            input!("z_r_ext", "m", "Additive road height (bumps, a recorded profile), held over each step", z_r_ext),
            // --- outputs ---
            output!("z_s", "m", "Body displacement from the design static position (up positive)", z_s),
            output!("v_s", "m/s", "Body velocity", v_s),
            output!("a_s", "m/s2", "Body acceleration (ride comfort), with the inputs of the last step", a_s),
            output!("z_u", "m", "Wheel displacement", z_u),
            output!("v_u", "m/s", "Wheel velocity", v_u),
            output!("a_u", "m/s2", "Wheel acceleration", a_u),
            output!("delta", "m", "Suspension deflection z_s - z_u (extension positive): the ride-height sensor", delta),
            output!("delta_dot", "m/s", "Suspension deflection rate", delta_dot),
            output!("p", "bar", "Air spring pressure (absolute)", p_bar),
            output!("T", "K", "Air temperature in the spring", temperature),
            output!("m_a", "kg", "Air mass in the spring", m_a),
            output!("V", "m3", "Air spring volume", volume),
            output!("spring_height", "m", "Air spring height h0 + delta", spring_height),
            output!("F_as", "N", "Air spring force A_as (p - p_atm)", f_as),
            output!("F_d", "N", "MR damper force of the plant's damper model (positive resists extension)", f_d),
            output!("F_tire", "N", "Tire force (>= 0: the tire cannot pull)", f_tire),
            output!("z_r", "m", "Road height under the wheel (profile + z_r_ext)", z_r),
            output!("zr_dot", "m/s", "Road height rate under the wheel", zr_dot),
            output!("mdot_in", "kg/s", "Mass flow through the inflation valve", mdot_in),
            output!("mdot_out", "kg/s", "Mass flow through the deflation valve", mdot_out),
            output!("mdot_dist", "kg/s", "Equivalent mass flow of the pressure disturbance d_n", mdot_dist),
            output!("Qdot", "W", "Heat flow from the ambient into the air", qdot),
            output!(
                "F_d_tanh",
                "N",
                "The paper's tanh damper model at the current state and commanded current (the controller's nominal model)",
                f_d_tanh
            ),
            Variable::real("F_d_error", Output, Continuous, |s: &PlantFmu| {
                let o = s.outputs();
                o.f_d - o.f_d_tanh
            })
            .describe("Damper modelling error F_d - F_d_tanh (what the controller's network learns)")
            .unit("N"),
            output!("lift_off_time", "s", "Total time with the wheel off the road", lift_off_time),
            output!("zeta", "1", "Damper hysteresis state (seal friction zeta_f, or Bouc-Wen zeta in m)", zeta),
            output!("i_eff", "A", "Effective damper coil current (first-order lag of damper_current)", i_eff),
            output!("air_inflated", "kg", "Total air mass inflated since the start (air use)", air_inflated),
            output!("air_deflated", "kg", "Total air mass deflated since the start (air use)", air_deflated),
            output!("distance", "m", "Travelled distance since the start", distance),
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
    ) -> Result<(), String> {
        if !start_time.is_finite() {
            return Err(format!("startTime = {start_time} must be finite"));
        }
        self.start_time = start_time;
        self.stop_time = stop_time;
        Ok(())
    }

    fn exit_initialization(&mut self, start_time: f64, log: &mut dyn Log) -> Result<(), String> {
        self.start_time = start_time;
        let plant = Plant::new(
            self.params.clone(),
            &self.inputs,
            start_time,
            self.stop_time,
        )
        .map_err(|e| e.to_string())?;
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
            Err(e) => StepOutcome::Error(e.to_string()),
        }
    }

    fn serialize_state(&self) -> Vec<u8> {
        // Serializing plain data into a Vec cannot fail.
        bincode::serialize(self).expect("bincode serialization of the plant FMU state")
    }

    fn deserialize_state(bytes: &[u8]) -> Result<Self, String> {
        bincode::deserialize(bytes)
            .map_err(|e| format!("not a serialized mrd_aas_plant state: {e}"))
    }
}

fmi2_export::export_fmi2!(PlantFmu);
