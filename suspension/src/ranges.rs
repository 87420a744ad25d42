//! The valid range of every parameter and input of the plant and of the controller: the
//! one table each model's checks read (`plant::check_real_parameter`, `plant::check_input`,
//! `control::check_real_parameter`, `control::check_input`, ...), and the one a model
//! description's `min`/`max` are to be written from.
//!
//! Bounds are inclusive (as FMI's `min`/`max`) and physically motivated: wide enough that
//! every default of plant.md / controller.md and every shipped scenario lies well inside,
//! narrow enough that no value inside can make a model allocate without bound, loop for
//! ever or leave `f64` (a mass of 1e-300 kg, a speed of 1e6 km/h, `h_int` = 1e-300 s).
//! Relations between parameters (`h_min_spring < h0`, `n_min < n_max`, `m_min < m_max`,
//! the valve's `r_lam` above the critical ratio) are checked where the models are built.

/// What a model does with a value outside its range.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutOfRange {
    /// Refused with an error naming the variable, the value and the range.
    Refuse,
    /// Clamped to the nearest bound, with a warning (a PWM duty).
    Clamp,
    /// Clamped to `min` with a warning below it, refused above `max` (a coil current:
    /// negative means "off", a huge one is an error upstream).
    ClampBelow,
}

/// The valid range of one variable, by its FMU name.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    pub name: &'static str,
    pub min: f64,
    pub max: f64,
    /// Unit as in modelDescription.xml ("1" for dimensionless).
    pub unit: &'static str,
    /// Why the bounds are where they are.
    pub why: &'static str,
    pub out_of_range: OutOfRange,
}

impl Range {
    /// Whether `v` lies in `[min, max]` (false for NaN).
    pub fn contains(&self, v: f64) -> bool {
        v >= self.min && v <= self.max
    }

    /// `v` clamped into `[min, max]`.
    pub fn clamp(&self, v: f64) -> f64 {
        v.clamp(self.min, self.max)
    }

    /// `"[min, max] unit"`, for error messages.
    pub fn describe(&self) -> String {
        if self.unit == "1" || self.unit.is_empty() {
            format!("[{}, {}]", self.min, self.max)
        } else {
            format!("[{}, {}] {}", self.min, self.max, self.unit)
        }
    }

    /// `None` if `v` is finite and in range, else the reason ("must be finite", "must lie
    /// in [..] (why)").
    pub fn violation(&self, v: f64) -> Option<String> {
        if !v.is_finite() {
            Some("must be finite".to_string())
        } else if !self.contains(v) {
            Some(format!("must lie in {} ({})", self.describe(), self.why))
        } else {
            None
        }
    }
}

const fn refuse(
    name: &'static str,
    min: f64,
    max: f64,
    unit: &'static str,
    why: &'static str,
) -> Range {
    Range {
        name,
        min,
        max,
        unit,
        why,
        out_of_range: OutOfRange::Refuse,
    }
}

const fn renamed(r: Range, name: &'static str) -> Range {
    Range { name, ..r }
}

// Facts both models hold (the controller's model of the suspension is the plant's).
const A_AS: Range = refuse(
    "A_as",
    1e-4,
    1.0,
    "m2",
    "air springs of cars to heavy trucks",
);
const H0: Range = refuse("h0", 0.01, 2.0, "m", "spring design heights");
const P_ATM: Range = refuse(
    "p_atm",
    0.1,
    2.0,
    "bar",
    "atmospheric pressure on Earth, wide",
);
const G_ACC: Range = refuse("g", 0.1, 100.0, "m/s2", "gravity, test rigs included");
const GAMMA: Range = refuse(
    "gamma",
    1.05,
    1.67,
    "1",
    "ratio of specific heats of real gases (monatomic 5/3)",
);
const R_GAS: Range = refuse(
    "R",
    50.0,
    5000.0,
    "J/(kg.K)",
    "specific gas constants from heavy gases to helium",
);
const P_R: Range = refuse(
    "P_r",
    0.1,
    100.0,
    "bar",
    "absolute reservoir pressure of an air supply",
);
const T_GAS: Range = refuse(
    "T_s",
    100.0,
    600.0,
    "K",
    "air temperatures a vehicle sees, wide",
);
const C_Q: Range = refuse(
    "C_q",
    0.0,
    1.0,
    "1",
    "a discharge coefficient is a fraction",
);
const S_X: Range = refuse(
    "S_x",
    0.0,
    1e-2,
    "m2",
    "valve orifice areas up to a 11 cm bore",
);
const R_LAM: Range = refuse(
    "r_lam",
    0.5,
    0.9999,
    "1",
    "blend of the unchoked law near r = 1; also above the critical ratio",
);
const H_HEAT: Range = refuse(
    "h_heat",
    0.0,
    1e5,
    "W/(m2.K)",
    "heat transfer coefficients, forced convection included",
);
const HEAT_AREA: Range = refuse("A_heat_surf", 0.0, 10.0, "m2", "heat exchange surfaces");
const T_AMB: Range = renamed(T_GAS, "T_amb");
const DAMPER_YIELD_PER_A: Range =
    refuse("f1", 0.0, 1e5, "N/A", "MR damper yield forces up to 100 kN");
const DAMPER_YIELD: Range = refuse("f2", 0.0, 1e5, "N", "MR damper yield forces up to 100 kN");
const DAMPER_ALPHA_PER_A: Range = refuse("a1", 0.0, 1e5, "s/(m.A)", "tanh velocity gains");
const DAMPER_ALPHA: Range = refuse("a2", 0.0, 1e5, "s/m", "tanh velocity gains");
const DAMPER_BETA_PER_A: Range = refuse("b1", 0.0, 1e3, "1/A", "tanh displacement gains");
const DAMPER_BETA: Range = refuse("b2", 0.0, 1e3, "1", "tanh displacement gains");
const DAMPER_C_PER_A: Range = refuse(
    "c1",
    0.0,
    1e6,
    "N.s/(m.A)",
    "viscous coefficients of vehicle dampers",
);
const DAMPER_C: Range = refuse(
    "c2",
    0.0,
    1e6,
    "N.s/m",
    "viscous coefficients of vehicle dampers",
);
const DAMPER_CURRENT: Range = Range {
    out_of_range: OutOfRange::ClampBelow,
    ..refuse(
        "damper_current",
        0.0,
        20.0,
        "A",
        "MR damper coils take a few A (the tanh model is fitted on 0..3 A)",
    )
};
const MASS_WHY: &str = "a quarter of anything from a light car to a heavy truck";

/// Most RK4 substeps one `fmi2DoStep` may take (plant.md section 7: `ceil(h/h_int)`
/// substeps, plus one per PWM segment in switching mode): 100 s of simulated time at the
/// default `h_int`, about 1.5 s of CPU on the road table (measured: 0.3 s for the 2e5
/// substeps of a 20 s class B run). A longer step is refused before any work, so one
/// call is bounded whatever `h` the host sends.
pub const MAX_SUBSTEPS_PER_STEP: u64 = 1_000_000;

/// Most substep-harmonic products (RK4 substeps beyond the road table's reach x the
/// harmonics `N_road`) one `fmi2DoStep` may cost: past the table every road lookup sums
/// the harmonics, so [`MAX_SUBSTEPS_PER_STEP`] alone does not bound a call (1e6 substeps
/// of `N_road` = 10,000 were about 2,000 s of CPU). 2^25: about 1-2 s of CPU at the two
/// lookups per substep. A longer step there is refused before any work.
pub const MAX_ROAD_SUM_TERMS_PER_STEP: f64 = (1u64 << 25) as f64;

/// Longest controller step, s: the laws are sampled (every integral, filter and
/// estimator advances once per `fmi2DoStep` by explicit Euler or an exact decay), so a
/// longer step is no control, and one of 1e300 s would blow every state up to inf/NaN.
pub const MAX_CONTROLLER_STEP: f64 = 1.0;

/// Most knots of the plant's road table (16 bytes each: 64 MiB). Beyond the table the
/// road is the exact sum of its harmonics (slower: `N_road` cosines per evaluation; the
/// same profile within the table's interpolation error, below 1e-9 m on class B).
pub const MAX_ROAD_KNOTS: usize = 1 << 22;

/// Most cosine terms (knots x `N_road`) the road table may cost to build, so that building
/// it is bounded (about 2.3 s of CPU at 17 ns per term, `cargo bench -p suspension --bench
/// road_table`) and a large `N_road` shortens the table instead of stalling a call: 671,088
/// knots at the default `N_road` = 200, 3,355 m at 5 mm (the longest shipped scenario,
/// 200 s at 40 km/h, needs 2,222 m). A table is cheaper than the exact sums it replaces
/// at any speed below 360 km/h (200 knots per metre against two lookups per substep).
pub const MAX_ROAD_TABLE_TERMS: usize = 1 << 27;

/// Most cosine terms one extension of the road table builds beyond what the step needs
/// (about 70 ms of CPU), so that the table's geometric growth never stalls one call.
pub const MAX_ROAD_GROWTH_TERMS: usize = 1 << 22;

/// Parameters and inputs of the plant (plant.md sections 8-9), by FMU name.
pub const PLANT_RANGES: &[Range] = &[
    // --- air spring ---
    A_AS,
    H0,
    refuse(
        "h_min_spring",
        1e-3,
        1.0,
        "m",
        "bump-stop height; also below h0",
    ),
    H_HEAT,
    HEAT_AREA,
    GAMMA,
    R_GAS,
    G_ACC,
    P_ATM,
    refuse("p0", 0.1, 100.0, "bar", "absolute air-spring pressures"),
    T_AMB,
    // --- valves ---
    P_R,
    T_GAS,
    C_Q,
    S_X,
    R_LAM,
    refuse(
        "T_pwm",
        1e-4,
        10.0,
        "s",
        "solenoid valve PWM periods (10 kHz to 0.1 Hz); bounds the PWM edges of a step",
    ),
    // --- masses and tire ---
    refuse("m_u", 1.0, 1000.0, "kg", MASS_WHY),
    refuse("m_s_design", 1.0, 5000.0, "kg", MASS_WHY),
    refuse(
        "k_t",
        1e3,
        1e8,
        "N/m",
        "tire radial stiffnesses, soft to solid rubber",
    ),
    refuse("c_t", 0.0, 1e5, "N.s/m", "tire radial damping"),
    // --- MR damper ---
    DAMPER_YIELD_PER_A,
    DAMPER_YIELD,
    DAMPER_ALPHA_PER_A,
    DAMPER_ALPHA,
    DAMPER_BETA_PER_A,
    DAMPER_BETA,
    DAMPER_C_PER_A,
    DAMPER_C,
    refuse(
        "I_sat",
        0.01,
        100.0,
        "A",
        "saturation current of an MR coil",
    ),
    refuse("r_alpha", 1e-3, 1e3, "1", "velocity-gain ratio of the smooth model"),
    refuse(
        "x_w",
        1e-6,
        0.1,
        "m",
        "width of the smooth displacement transition",
    ),
    refuse("k_acc", 0.0, 1e6, "N/m", "gas accumulator stiffness of a damper"),
    refuse("F_f", 0.0, 1e4, "N", "seal friction of a damper"),
    refuse(
        "x_f",
        1e-7,
        0.1,
        "m",
        "seal pre-sliding displacement (its rate 2|delta_dot|/x_f sets the RK4 stability)",
    ),
    refuse("eta_c", 0.1, 1e5, "1/s", "coil lag rates (time constants 10 us to 10 s)"),
    refuse("A_bw", 1e-3, 1e6, "1", "Bouc-Wen A"),
    refuse("z_max", 1e-6, 0.1, "m", "Bouc-Wen saturation displacement"),
    refuse("beta_bw", 1e-3, 1e12, "1/m2", "Bouc-Wen beta"),
    refuse("gamma_bw", 1e-3, 1e12, "1/m2", "Bouc-Wen gamma"),
    // --- road ---
    refuse(
        "road_seed",
        0.0,
        i32::MAX as f64,
        "1",
        "seeds an fmi2Integer can hold",
    ),
    refuse(
        "N_road",
        2.0,
        10_000.0,
        "1",
        "both band ends included; 10000 lines resolve the ISO 8608 band far beyond need and bound the cost of every road evaluation",
    ),
    refuse(
        "n_min",
        1e-3,
        100.0,
        "1/m",
        "spatial frequencies of road profiles (ISO 8608: 0.011 to 2.83 cycles/m)",
    ),
    refuse(
        "n_max",
        1e-3,
        100.0,
        "1/m",
        "spatial frequencies of road profiles (ISO 8608: 0.011 to 2.83 cycles/m)",
    ),
    refuse("n0", 1e-3, 100.0, "1/m", "reference spatial frequency (ISO 8608: 0.1)"),
    refuse(
        "road_knot_spacing",
        1e-4,
        0.1,
        "m",
        "road table spacing: finer adds no accuracy, coarser than 0.1 m misses the band's shortest waves",
    ),
    refuse(
        "v",
        0.0,
        300.0,
        "km/h",
        "road vehicle speeds, standstill to 300 km/h",
    ),
    refuse(
        "h_int",
        1e-7,
        1e-2,
        "s",
        "RK4 step: the accuracy contract needs 1e-4 s (6.25e-6 s as its reference); above 1e-2 s RK4 is unstable on the 13 Hz wheel mode",
    ),
    refuse(
        "rtol",
        1e-10,
        1e-2,
        "1",
        "DOPRI5 relative tolerance: below 1e-10 the error estimate is round-off; above 1e-2 the error control no longer keeps the step stable on the damper's friction state",
    ),
    refuse(
        "atol",
        1e-14,
        1e-3,
        "1",
        "DOPRI5 absolute tolerance, in the units of each state (m, m/s, kg, K, A): below 1e-14 it is under the round-off of the smallest states; above 1e-3 it exceeds the body travel it should resolve",
    ),
    // --- inputs ---
    refuse("m_s", 1.0, 5000.0, "kg", MASS_WHY),
    Range {
        out_of_range: OutOfRange::Clamp,
        ..refuse("duty_inflate", 0.0, 1.0, "1", "a PWM duty")
    },
    Range {
        out_of_range: OutOfRange::Clamp,
        ..refuse("duty_deflate", 0.0, 1.0, "1", "a PWM duty")
    },
    DAMPER_CURRENT,
    refuse(
        "d_n",
        -1e3,
        1e3,
        "bar/s",
        "pressure disturbances, far beyond the valves' authority",
    ),
    refuse(
        "z_r_ext",
        -10.0,
        10.0,
        "m",
        "additive road heights (bumps, potholes, a recorded profile without its grade)",
    ),
];

/// Parameters and inputs of the controller (controller.md sections 1-8), by FMU name.
pub const CONTROLLER_RANGES: &[Range] = &[
    // --- inputs ---
    refuse(
        "x1",
        -1.0,
        1.0,
        "m",
        "body height from the design position: a suspension travels centimetres",
    ),
    refuse("x2", -50.0, 50.0, "m/s", "body vertical velocities"),
    refuse(
        "x3",
        1e-3,
        1000.0,
        "bar",
        "absolute spring pressures (above vacuum)",
    ),
    refuse("height_setpoint", -1.0, 1.0, "m", "ride-height requests"),
    refuse("x_d_in", -1.0, 1.0, "m", "ride-height requests"),
    refuse("x_d_dot_in", -100.0, 100.0, "m/s", "reference velocities"),
    refuse("x_d_ddot_in", -1e4, 1e4, "m/s2", "reference accelerations"),
    refuse("x_d_dddot_in", -1e6, 1e6, "m/s3", "reference jerks"),
    refuse(
        "air_temperature",
        1.0,
        2000.0,
        "K",
        "measured air temperatures (above 1 K, as the plant's domain)",
    ),
    refuse(
        "a_s",
        -1e3,
        1e3,
        "m/s2",
        "body accelerations (about 100 g either way)",
    ),
    // --- the controller's model of the suspension ---
    A_AS,
    H0,
    P_ATM,
    refuse(
        "s_p",
        1e4,
        1e6,
        "Pa/bar",
        "Pa per pressure unit of x3 (1e5 for bar)",
    ),
    G_ACC,
    GAMMA,
    R_GAS,
    DAMPER_YIELD_PER_A,
    DAMPER_YIELD,
    DAMPER_ALPHA_PER_A,
    DAMPER_ALPHA,
    DAMPER_BETA_PER_A,
    DAMPER_BETA,
    DAMPER_C_PER_A,
    DAMPER_C,
    Range {
        out_of_range: OutOfRange::Refuse,
        ..renamed(DAMPER_CURRENT, "I_damper")
    },
    refuse(
        "sign_width",
        0.0,
        0.1,
        "m",
        "width of the smoothed sign (0: the paper's sign)",
    ),
    // --- valve model ---
    P_R,
    T_GAS,
    renamed(T_GAS, "T_nom"),
    C_Q,
    S_X,
    R_LAM,
    // --- reference and measurement filter ---
    refuse(
        "omega_ref",
        1e-3,
        1e3,
        "rad/s",
        "corner of the setpoint filter",
    ),
    refuse(
        "ref_rate_limit",
        0.0,
        10.0,
        "m/s",
        "setpoint rate limit (0: off)",
    ),
    refuse(
        "ref_lead",
        0.0,
        1.0,
        "s",
        "the adaptive law's preview of the reference (0: off)",
    ),
    refuse(
        "pi_ref_lead",
        0.0,
        1.0,
        "s",
        "the pi law's preview of the reference (0: off)",
    ),
    refuse(
        "hmpc_ref_lead",
        0.0,
        1.0,
        "s",
        "the hmpc law's preview of the reference (0: off)",
    ),
    refuse(
        "meas_filter_hz",
        0.0,
        1e5,
        "Hz",
        "measurement low-pass cut-off (0: off)",
    ),
    refuse(
        "pi_filter_hz",
        0.0,
        1e5,
        "Hz",
        "the pi law's measurement low-pass cut-off (0: meas_filter_hz)",
    ),
    refuse(
        "hmpc_filter_hz",
        0.0,
        1e5,
        "Hz",
        "the hmpc law's measurement low-pass cut-off (0: meas_filter_hz)",
    ),
    refuse(
        "wrong_way_band",
        0.0,
        0.1,
        "m",
        "wrong-way interlock band on the height error (0: off)",
    ),
    refuse(
        "pi_wrong_way_band",
        0.0,
        0.1,
        "m",
        "the pi law's wrong-way interlock band (0: wrong_way_band)",
    ),
    refuse(
        "hmpc_wrong_way_band",
        0.0,
        0.1,
        "m",
        "the hmpc law's wrong-way interlock band (0: wrong_way_band)",
    ),
    // --- adaptive law ---
    refuse("k1", 0.0, 1e6, "1", "backstepping gain"),
    refuse("k2", 0.0, 1e6, "1", "backstepping gain"),
    refuse("k3", 0.0, 1e6, "1", "backstepping gain"),
    refuse("alpha_c", 0.0, 1e3, "1", "integral-error weight"),
    refuse("eps_r", 1e-9, 1e3, "1", "robust term's epsilon (divides)"),
    refuse(
        "d_max",
        0.0,
        100.0,
        "bar/s",
        "bound of the pressure disturbance",
    ),
    refuse(
        "tau_k",
        0.0,
        1.0,
        "s",
        "input delays of a valve chain (the delay line holds tau_k/h values)",
    ),
    refuse("lambda", 0.0, 1e3, "1", "mass estimator gain (SI)"),
    refuse(
        "rho",
        1e-12,
        1e-2,
        "1/kg",
        "projection smoothing; also below 1/m_max",
    ),
    refuse("m_min", 1.0, 5000.0, "kg", MASS_WHY),
    refuse("m_max", 1.0, 5000.0, "kg", MASS_WHY),
    refuse("m_s_hat0", 1.0, 5000.0, "kg", MASS_WHY),
    refuse("gamma_w", 0.0, 1e9, "1", "network weight adaptation gain"),
    // --- robust estimation (docs/control.md; 0 switches each off) ---
    refuse(
        "pe_rate",
        0.0,
        1e3,
        "1/s",
        "prediction-error rate of the mass estimator (times a 1 ms step stays below 1)",
    ),
    refuse(
        "pe_filter_hz",
        1e-3,
        100.0,
        "Hz",
        "prediction-error filter corner (below a 1 ms step's Nyquist frequency)",
    ),
    refuse(
        "pe_fallback_hz",
        1e-3,
        100.0,
        "Hz",
        "prediction-error filter corner after pe_accel = auto fell back to the rate derivative",
    ),
    refuse(
        "pe_smooth_hz",
        0.0,
        100.0,
        "Hz",
        "smooth-road prediction-error filter corner with the rate derivative (0: off)",
    ),
    refuse(
        "sigma_mass",
        0.0,
        1e3,
        "1/s",
        "leakage of the mass estimate",
    ),
    refuse(
        "sigma_nn",
        0.0,
        1e3,
        "1/s",
        "leakage of the network weights",
    ),
    refuse(
        "e2_dead_zone",
        0.0,
        100.0,
        "1",
        "dead zone on e2 (its unit is m/s)",
    ),
    refuse(
        "nn_weight_bound",
        0.0,
        1e5,
        "N",
        "largest change of a network weight from its trained value",
    ),
    refuse(
        "sched_r_lo",
        0.0,
        10.0,
        "m/s",
        "roughness (RMS rate above the filter corner) at which the schedule starts",
    ),
    refuse(
        "sched_r_hi",
        0.0,
        10.0,
        "m/s",
        "roughness at which the schedule is fully rough (0: scheduling off)",
    ),
    refuse(
        "sched_hz",
        1e-3,
        50.0,
        "Hz",
        "corner of the roughness estimate's low-pass (below the 500 Hz Nyquist limit of a 1 ms step)",
    ),
    refuse("k1_rough", 0.0, 1e6, "1", "backstepping gain on a rough road"),
    refuse("k2_rough", 0.0, 1e6, "1", "backstepping gain on a rough road"),
    refuse("k3_rough", 0.0, 1e6, "1", "backstepping gain on a rough road"),
    H_HEAT,
    renamed(HEAT_AREA, "A_heat"),
    T_AMB,
    // --- hmpc ---
    refuse(
        "hmpc_N",
        1.0,
        crate::control::hmpc::MAX_HORIZON as f64,
        "1",
        "3^N mode sequences are searched",
    ),
    refuse("T_mpc", 1e-4, 10.0, "s", "hmpc sample time"),
    refuse("hmpc_q", 0.0, 1e12, "1/m2", "hmpc weight"),
    refuse("hmpc_r", 0.0, 1e12, "1", "hmpc weight"),
    refuse("hmpc_s", 0.0, 1e12, "1", "hmpc weight"),
    refuse(
        "hmpc_substeps",
        1.0,
        1000.0,
        "1",
        "integration substeps per hmpc sample (bounds a solve)",
    ),
    // --- pi ---
    refuse("pi_kp", 0.0, 1e6, "1/m", "PI gain"),
    refuse("pi_ki", 0.0, 1e6, "1/(m.s)", "PI gain"),
    refuse("pi_dead_band", 0.0, 1.0, "m", "PI dead band"),
];

fn find(table: &'static [Range], name: &str) -> Option<&'static Range> {
    table.iter().find(|r| r.name == name)
}

/// The range of a plant parameter or input by FMU name.
pub fn plant_range(name: &str) -> Option<&'static Range> {
    find(PLANT_RANGES, name)
}

/// The range of a controller parameter or input by FMU name.
pub fn controller_range(name: &str) -> Option<&'static Range> {
    find(CONTROLLER_RANGES, name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_are_well_formed() {
        for table in [PLANT_RANGES, CONTROLLER_RANGES] {
            for (i, r) in table.iter().enumerate() {
                assert!(
                    r.min.is_finite() && r.max.is_finite() && r.min <= r.max,
                    "{r:?}"
                );
                assert!(!r.why.is_empty() && !r.unit.is_empty(), "{r:?}");
                assert!(
                    table[..i].iter().all(|q| q.name != r.name),
                    "{} listed twice",
                    r.name
                );
            }
        }
    }

    #[test]
    fn violation_names_the_range() {
        let v = plant_range("v").unwrap();
        assert_eq!(v.violation(40.0), None);
        assert_eq!(v.violation(f64::NAN).unwrap(), "must be finite");
        let msg = v.violation(1e6).unwrap();
        assert!(msg.contains("[0, 300] km/h"), "{msg}");
    }
}
