//! Parameters, model options and inputs of the plant (plant.md sections 8-9).
//!
//! `PlantParams::default()` is the one place where the plant's defaults live; the FMU's
//! start values are read from it. Error messages use the FMU variable names.

use super::error::PlantError;
use crate::damper_tanh::TanhDamper;
use crate::gas::{Gas, G};
use crate::orifice::Orifice;
use crate::ranges::{plant_range, OutOfRange, Range};
use serde::{Deserialize, Serialize};

/// MR damper model of the plant (plant.md section 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DamperModel {
    /// The paper's tanh model with the commanded current (no coil lag).
    Tanh,
    /// Saturation, soft pre-yield, accumulator, seal friction with memory, coil lag.
    #[default]
    SmoothHysteretic,
    /// Rate-independent Bouc-Wen hysteresis with the coil lag.
    BoucWen,
}

/// How the PWM duty drives a valve (plant.md section 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ValveMode {
    /// Flow = duty * flow of the open valve.
    #[default]
    Averaged,
    /// Fully open for `duty * T_pwm` at the start of every PWM period.
    Switching,
}

/// The integrator of a communication step (plant.md section 7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Solver {
    /// Classical RK4 in `ceil(h / h_int)` equal substeps.
    #[default]
    Rk4,
    /// Embedded Dormand-Prince 5(4) with error control (`rtol`, `atol`); PWM edges, road
    /// knots and communication points are step boundaries it lands on.
    Dopri5,
}

/// How the road table's knots are summed (plant.md section 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RoadSynthesis {
    /// Every knot sums its `N_road` cosines by libm (the table of every result so far).
    #[default]
    Exact,
    /// Each harmonic's `(cos, sin)` is rotated from one knot to the next by the fixed
    /// angle `2 pi n_i dx`, re-anchored by libm every [`crate::plant::ROTATION_ANCHOR_KNOTS`]
    /// knots: the same profile within round-off, other bits, many times cheaper.
    Rotation,
}

/// ISO 8608 road class, or a flat road.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum RoadClass {
    #[serde(rename = "flat")]
    Flat,
    A,
    #[default]
    B,
    C,
    D,
    E,
    F,
    G,
    H,
}

/// How the initial air mass is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitMode {
    /// Pressure from the force balance at the initial mass: the body starts at rest.
    #[default]
    StaticEquilibrium,
    /// Pressure `p0` (absolute): the body starts moving unless `p0` balances the load.
    GivenPressure,
}

macro_rules! named_enum {
    ($ty:ty, $fmu_name:literal, [$($variant:path => $text:literal),+ $(,)?]) => {
        impl $ty {
            /// The names the FMU and scenario files use.
            pub const NAMES: &'static [&'static str] = &[$($text),+];
            pub fn as_str(&self) -> &'static str {
                match self { $($variant => $text),+ }
            }
            /// Parses a name of `NAMES`; the error names the variable and the value.
            pub fn parse(s: &str) -> Result<Self, PlantError> {
                match s {
                    $($text => Ok($variant),)+
                    _ => Err(PlantError::BadParameter {
                        name: $fmu_name,
                        value: format!("{s:?}"),
                        reason: format!("unknown value; allowed: {}", Self::NAMES.join(", ")),
                    }),
                }
            }
        }
    };
}

named_enum!(DamperModel, "damper_model", [
    DamperModel::Tanh => "tanh",
    DamperModel::SmoothHysteretic => "smooth_hysteretic",
    DamperModel::BoucWen => "bouc_wen",
]);
named_enum!(ValveMode, "valve_mode", [
    ValveMode::Averaged => "averaged",
    ValveMode::Switching => "switching",
]);
named_enum!(RoadClass, "road_class", [
    RoadClass::Flat => "flat",
    RoadClass::A => "A",
    RoadClass::B => "B",
    RoadClass::C => "C",
    RoadClass::D => "D",
    RoadClass::E => "E",
    RoadClass::F => "F",
    RoadClass::G => "G",
    RoadClass::H => "H",
]);
named_enum!(Solver, "solver", [
    Solver::Rk4 => "rk4",
    Solver::Dopri5 => "dopri5",
]);
named_enum!(RoadSynthesis, "road_synthesis", [
    RoadSynthesis::Exact => "exact",
    RoadSynthesis::Rotation => "rotation",
]);
named_enum!(InitMode, "init_mode", [
    InitMode::StaticEquilibrium => "static_equilibrium",
    InitMode::GivenPressure => "given_pressure",
]);

impl RoadClass {
    /// ISO 8608 geometric-mean roughness `G_d(n0)` (m^3); 0 for a flat road.
    pub fn gd_n0(&self) -> f64 {
        let k = match self {
            RoadClass::Flat => return 0.0,
            RoadClass::A => 0,
            RoadClass::B => 1,
            RoadClass::C => 2,
            RoadClass::D => 3,
            RoadClass::E => 4,
            RoadClass::F => 5,
            RoadClass::G => 6,
            RoadClass::H => 7,
        };
        16e-6 * 4f64.powi(k)
    }
}

/// Every parameter of plant.md section 9 and the model options. Pressures are absolute
/// and in bar (as in the spec's table); everything else is SI.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PlantParams {
    // --- air spring ---
    /// Effective area of the air spring `A_as` (m^2).
    pub a_as: f64,
    /// Spring height at the design position `h0` (Table 2 "z0"), m.
    pub h0: f64,
    /// Minimum spring height (bump stop): below it a step fails with an error, m.
    pub h_min_spring: f64,
    /// Heat transfer coefficient (Table 2 "A_heat"), W/(m^2 K).
    pub h_heat: f64,
    /// Heat exchange surface (assumed = A_as), m^2.
    pub a_heat_surf: f64,
    pub gas: Gas,
    /// Gravity, m/s^2.
    pub g: f64,
    /// Atmospheric pressure, bar.
    pub p_atm_bar: f64,
    /// Initial spring pressure for `InitMode::GivenPressure`, bar absolute.
    pub p0_bar: f64,
    pub init_mode: InitMode,
    /// Ambient temperature (also the initial spring temperature), K.
    pub t_amb: f64,
    // --- valves ---
    /// Reservoir (supply) pressure `P_r`, bar absolute.
    pub p_reservoir_bar: f64,
    /// Supply air temperature `T_s`, K.
    pub t_supply: f64,
    /// Both valves' orifice (`C_q`, `S_x`, `r_lam`).
    pub valve: Orifice,
    pub valve_mode: ValveMode,
    /// PWM period of the switching valves, s.
    pub t_pwm: f64,
    // --- masses and tire ---
    /// Unsprung mass, kg.
    pub m_u: f64,
    /// Design sprung mass: the static tire load is `(m_s_design + m_u) g`, kg.
    pub m_s_design: f64,
    /// Tire radial stiffness, N/m.
    pub k_t: f64,
    /// Tire radial damping, N s/m.
    pub c_t: f64,
    // --- MR damper ---
    pub damper_model: DamperModel,
    /// Table 2 coefficients `f1..c2` (shared by all three models).
    pub damper_tanh: TanhDamper,
    /// Saturation current of the magnetic circuit, A.
    pub i_sat: f64,
    /// Velocity-gain ratio of the smooth model, -.
    pub r_alpha: f64,
    /// Width of the smooth displacement transition, m.
    pub x_w: f64,
    /// Gas accumulator stiffness, N/m.
    pub k_acc: f64,
    /// Seal friction force, N.
    pub f_friction: f64,
    /// Seal friction pre-sliding displacement, m.
    pub x_f: f64,
    /// Coil lag rate, 1/s.
    pub eta_c: f64,
    /// Bouc-Wen `A`, -.
    pub a_bw: f64,
    /// Bouc-Wen saturation displacement, m.
    pub z_max: f64,
    /// Bouc-Wen `beta`, 1/m^2.
    pub beta_bw: f64,
    /// Bouc-Wen `gamma`, 1/m^2.
    pub gamma_bw: f64,
    // --- road ---
    pub road_class: RoadClass,
    pub road_seed: u64,
    /// Number of spatial frequencies of the harmonic superposition.
    pub n_road: u32,
    /// Lowest and highest spatial frequency, cycles/m.
    pub n_min: f64,
    pub n_max: f64,
    /// Reference spatial frequency of ISO 8608, cycles/m.
    pub n0: f64,
    /// Knot spacing of the precomputed road table, m.
    pub road_knot_spacing: f64,
    /// How the table's knots are summed.
    pub road_synthesis: RoadSynthesis,
    /// Vehicle speed, km/h.
    pub speed_kmh: f64,
    // --- integration ---
    /// RK4 internal step, s (capped at 5e-5 s with `bouc_wen`).
    pub h_int: f64,
    pub solver: Solver,
    /// DOPRI5 tolerances: a step is accepted when the RMS over the states of its error
    /// estimate, each divided by `atol + rtol |x_i|`, is at most 1 (units of the states).
    pub rtol: f64,
    pub atol: f64,
}

/// The step cap of the Bouc-Wen model (its hysteresis is stiff, plant.md section 7).
pub const BOUC_WEN_H_INT_MAX: f64 = 5e-5;

impl Default for PlantParams {
    fn default() -> Self {
        PlantParams {
            a_as: 0.0072,
            h0: 0.2047,
            h_min_spring: 0.02,
            h_heat: 500.0,
            a_heat_surf: 0.0072,
            gas: Gas::default(),
            g: G,
            p_atm_bar: 1.0133,
            p0_bar: 5.4,
            init_mode: InitMode::StaticEquilibrium,
            t_amb: 293.15,
            p_reservoir_bar: 16.0,
            t_supply: 293.15,
            valve: Orifice::default(),
            valve_mode: ValveMode::Averaged,
            t_pwm: 0.02,
            m_u: 30.0,
            m_s_design: 300.0,
            k_t: 2.0e5,
            c_t: 100.0,
            damper_model: DamperModel::SmoothHysteretic,
            damper_tanh: TanhDamper::default(),
            i_sat: 2.5,
            r_alpha: 0.8,
            x_w: 2e-3,
            k_acc: 1000.0,
            f_friction: 5.0,
            x_f: 2e-4,
            eta_c: 190.0,
            a_bw: 100.0,
            z_max: 2.5e-3,
            beta_bw: 8e6,
            gamma_bw: 8e6,
            road_class: RoadClass::B,
            road_seed: 1,
            n_road: 200,
            n_min: 0.011,
            n_max: 2.83,
            n0: 0.1,
            road_knot_spacing: 0.005,
            road_synthesis: RoadSynthesis::Exact,
            speed_kmh: 40.0,
            h_int: 1e-4,
            solver: Solver::Rk4,
            rtol: 1e-6,
            atol: 1e-9,
        }
    }
}

fn bad(name: &'static str, value: f64, reason: &str) -> PlantError {
    PlantError::BadParameter {
        name,
        value: format!("{value}"),
        reason: reason.to_string(),
    }
}

impl PlantParams {
    /// Speed in m/s.
    pub fn speed_mps(&self) -> f64 {
        self.speed_kmh / 3.6
    }

    /// The RK4 step actually used, and a note when it was capped.
    pub fn effective_h_int(&self) -> (f64, Option<String>) {
        if self.damper_model == DamperModel::BoucWen && self.h_int > BOUC_WEN_H_INT_MAX {
            (
                BOUC_WEN_H_INT_MAX,
                Some(format!(
                    "damper_model = bouc_wen: h_int capped at {BOUC_WEN_H_INT_MAX} s (was {} s) \
                     because the hysteresis state is stiff",
                    self.h_int
                )),
            )
        } else {
            (self.h_int, None)
        }
    }

    /// Every Real parameter by its FMU name, in table order.
    pub fn real_fields(&self) -> [(&'static str, f64); 48] {
        let d = &self.damper_tanh;
        [
            ("A_as", self.a_as),
            ("h0", self.h0),
            ("h_min_spring", self.h_min_spring),
            ("h_heat", self.h_heat),
            ("A_heat_surf", self.a_heat_surf),
            ("gamma", self.gas.gamma),
            ("R", self.gas.r),
            ("g", self.g),
            ("p_atm", self.p_atm_bar),
            ("p0", self.p0_bar),
            ("T_amb", self.t_amb),
            ("P_r", self.p_reservoir_bar),
            ("T_s", self.t_supply),
            ("C_q", self.valve.c_q),
            ("S_x", self.valve.area),
            ("r_lam", self.valve.r_lam),
            ("T_pwm", self.t_pwm),
            ("m_u", self.m_u),
            ("m_s_design", self.m_s_design),
            ("k_t", self.k_t),
            ("c_t", self.c_t),
            ("f1", d.f1),
            ("f2", d.f2),
            ("a1", d.a1),
            ("a2", d.a2),
            ("b1", d.b1),
            ("b2", d.b2),
            ("c1", d.c1),
            ("c2", d.c2),
            ("I_sat", self.i_sat),
            ("r_alpha", self.r_alpha),
            ("x_w", self.x_w),
            ("k_acc", self.k_acc),
            ("F_f", self.f_friction),
            ("x_f", self.x_f),
            ("eta_c", self.eta_c),
            ("A_bw", self.a_bw),
            ("z_max", self.z_max),
            ("beta_bw", self.beta_bw),
            ("gamma_bw", self.gamma_bw),
            ("n_min", self.n_min),
            ("n_max", self.n_max),
            ("n0", self.n0),
            ("road_knot_spacing", self.road_knot_spacing),
            ("v", self.speed_kmh),
            ("h_int", self.h_int),
            ("rtol", self.rtol),
            ("atol", self.atol),
        ]
    }

    /// Checks every parameter; the error names the first bad one and its value.
    pub fn validate(&self) -> Result<(), PlantError> {
        for (name, v) in self.real_fields() {
            check_real_parameter(name, v)?;
        }
        if self.h_min_spring >= self.h0 {
            return Err(bad(
                "h_min_spring",
                self.h_min_spring,
                "must be below the design height h0",
            ));
        }
        let rc = self.gas.critical_ratio();
        if self.valve.r_lam <= rc || self.valve.r_lam >= 1.0 {
            return Err(bad(
                "r_lam",
                self.valve.r_lam,
                &format!("must lie in ({rc}, 1): the blend replaces the unchoked law near r = 1"),
            ));
        }
        check_integer_parameter("N_road", i64::from(self.n_road))?;
        if self.n_max <= self.n_min {
            return Err(bad("n_max", self.n_max, "must be above n_min"));
        }
        Ok(())
    }
}

/// FMU names of the inputs, in [`PlantInputs`] order.
pub const INPUT_NAMES: [&str; 6] = [
    "m_s",
    "duty_inflate",
    "duty_deflate",
    "damper_current",
    "d_n",
    "z_r_ext",
];

/// The inputs' ranges, looked up once: inputs are checked on every `fmi2SetReal` and every
/// step, and the search by name through every plant range was a tenth of the step time.
fn input_ranges() -> &'static Option<[&'static Range; 6]> {
    static RANGES: std::sync::OnceLock<Option<[&'static Range; 6]>> = std::sync::OnceLock::new();
    RANGES.get_or_init(|| {
        let mut out = [plant_range(INPUT_NAMES[0])?; 6];
        for (o, n) in out.iter_mut().zip(INPUT_NAMES) {
            *o = plant_range(n)?;
        }
        Some(out)
    })
}

/// The range of an input (the six inputs first, then every plant range by name).
fn input_range(name: &str) -> Option<&'static Range> {
    if let Some(rs) = input_ranges() {
        if let Some(r) = rs.iter().find(|r| r.name == name) {
            return Some(r);
        }
    }
    range_of(name)
}

/// The range of a plant variable that has one (every Real and Integer parameter and
/// every input of `crate::ranges::PLANT_RANGES`).
fn range_of(name: &str) -> Option<&'static Range> {
    plant_range(name)
}

/// Checks one Real parameter on its own (by FMU name): finite and within its range of
/// `crate::ranges::PLANT_RANGES`. The checks between parameters are in
/// `PlantParams::validate`.
pub fn check_real_parameter(name: &'static str, value: f64) -> Result<(), PlantError> {
    let Some(range) = range_of(name) else {
        return Err(bad(name, value, "is not a Real parameter of the plant"));
    };
    match range.violation(value) {
        Some(reason) => Err(bad(name, value, &reason)),
        None => Ok(()),
    }
}

/// Checks one Integer parameter (`N_road`, `road_seed`) on its own, as the FMU receives
/// it: within its range of `crate::ranges::PLANT_RANGES`.
pub fn check_integer_parameter(name: &'static str, value: i64) -> Result<(), PlantError> {
    let Some(range) = range_of(name) else {
        return Err(PlantError::BadParameter {
            name,
            value: value.to_string(),
            reason: "is not an Integer parameter of the plant".into(),
        });
    };
    // Exact: the bounds and any i64 of this size are integers below 2^53.
    if (value as f64) < range.min || (value as f64) > range.max {
        return Err(PlantError::BadParameter {
            name,
            value: value.to_string(),
            reason: format!("must lie in {} ({})", range.describe(), range.why),
        });
    }
    Ok(())
}

/// The plant's inputs, held constant over a communication step (zero-order hold).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlantInputs {
    /// Sprung mass, kg (> 0).
    pub m_s: f64,
    /// PWM duty of the inflation valve, [0, 1].
    pub duty_inflate: f64,
    /// PWM duty of the deflation valve, [0, 1].
    pub duty_deflate: f64,
    /// Commanded damper coil current, A (>= 0).
    pub damper_current: f64,
    /// Pressure disturbance `d_n`, bar/s.
    pub d_n: f64,
    /// Additive road height, m.
    pub z_r_ext: f64,
}

impl Default for PlantInputs {
    fn default() -> Self {
        PlantInputs {
            m_s: PlantParams::default().m_s_design,
            duty_inflate: 0.0,
            duty_deflate: 0.0,
            damper_current: 0.0,
            d_n: 0.0,
            z_r_ext: 0.0,
        }
    }
}

/// Checks one input by its FMU name against its range of `crate::ranges::PLANT_RANGES`.
/// `Ok((v, Some(msg)))`: accepted after clamping to `v` (a duty outside [0, 1], a
/// negative current); `Err`: refused (non-finite, or outside a range that is not clamped).
pub fn check_input(name: &'static str, value: f64) -> Result<(f64, Option<String>), PlantError> {
    let refused = |reason: String| PlantError::BadInput {
        name,
        value,
        reason,
    };
    let Some(range) = input_range(name) else {
        return Err(refused("is not an input of the plant".into()));
    };
    if !value.is_finite() {
        return Err(refused("must be finite".into()));
    }
    if range.contains(value) {
        return Ok((value, None));
    }
    let clamp = match range.out_of_range {
        OutOfRange::Clamp => true,
        OutOfRange::ClampBelow => value < range.min,
        OutOfRange::Refuse => false,
    };
    if !clamp {
        return Err(refused(format!(
            "must lie in {} ({})",
            range.describe(),
            range.why
        )));
    }
    let clamped = range.clamp(value);
    Ok((
        clamped,
        Some(format!(
            "input {name} = {value} is outside {}; clamped to {clamped}",
            range.describe()
        )),
    ))
}

impl PlantInputs {
    /// The inputs with duties and current clamped to their ranges, and a warning per
    /// clamped value; an error for a non-finite value or a mass <= 0.
    pub fn validated(&self) -> Result<(PlantInputs, Vec<String>), PlantError> {
        // Every step validates its inputs: the common case (all in range) compares
        // against ranges looked up once, not by name each time.
        let ranges = input_ranges();
        if let Some(r) = ranges {
            let v = [
                self.m_s,
                self.duty_inflate,
                self.duty_deflate,
                self.damper_current,
                self.d_n,
                self.z_r_ext,
            ];
            if r.iter().zip(v).all(|(r, v)| v.is_finite() && r.contains(v)) {
                return Ok((*self, Vec::new()));
            }
        }
        let mut out = *self;
        let mut warnings = Vec::new();
        let fields: [&mut f64; 6] = [
            &mut out.m_s,
            &mut out.duty_inflate,
            &mut out.duty_deflate,
            &mut out.damper_current,
            &mut out.d_n,
            &mut out.z_r_ext,
        ];
        for (name, v) in INPUT_NAMES.into_iter().zip(fields) {
            let (clamped, warning) = check_input(name, *v)?;
            *v = clamped;
            warnings.extend(warning);
        }
        Ok((out, warnings))
    }
}
