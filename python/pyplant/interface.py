"""The plant FMU's variable table: the single place for names, defaults, units, descriptions.

Renaming a variable means editing its row here; plant.py and pyplant_fmu.py read everything
from this table.  Parameter defaults live only here (plant.md section 9 and sections 4-7).
"""

from collections import namedtuple

Var = namedtuple("Var", "name causality type start unit description")

INPUT, PARAMETER, CALCULATED, OUTPUT = "input", "parameter", "calculatedParameter", "output"

_I = lambda name, start, unit, desc: Var(name, INPUT, "Real", start, unit, desc)  # noqa: E731
_P = lambda name, start, unit, desc: Var(name, PARAMETER, "Real", start, unit, desc)  # noqa: E731
_O = lambda name, unit, desc: Var(name, OUTPUT, "Real", None, unit, desc)  # noqa: E731

VARIABLES = [
    # ---- inputs (held constant over a communication step) ----
    _I("m_s", 300.0, "kg", "Sprung (body) mass; must be > 0"),
    _I("duty_inflate", 0.0, "1", "PWM duty cycle of the inflation valve, in [0, 1]"),
    _I("duty_deflate", 0.0, "1", "PWM duty cycle of the deflation valve, in [0, 1]"),
    _I("damper_current", 0.0, "A", "Commanded MR damper coil current I"),
    _I("d_n", 0.0, "bar/s", "Pressure disturbance rate, added to dp/dt"),
    _I("z_r_ext", 0.0, "m", "Additive road height (bumps, recorded profile)"),
    # ---- structural choices ----
    Var("damper_model", PARAMETER, "String", "smooth_hysteretic", None,
        "MR damper model: tanh, smooth_hysteretic or bouc_wen"),
    Var("valve_mode", PARAMETER, "String", "averaged", None,
        "Valve model: averaged (flow = duty * open flow) or switching (PWM on/off)"),
    Var("road_class", PARAMETER, "String", "B", None,
        "ISO 8608 road class A..H, or flat"),
    Var("init_mode", PARAMETER, "String", "static_equilibrium", None,
        "Initialization: static_equilibrium (static balance at the initial mass) or given_pressure (p0)"),
    Var("road_seed", PARAMETER, "Integer", 1, None,
        "SplitMix64 seed of the road phases"),
    Var("N_road", PARAMETER, "Integer", 200, None,
        "Number of spatial frequencies of the road"),
    # ---- vehicle and road ----
    _P("v", 40.0, "km/h", "Vehicle speed (>= 0): travelled distance x = v (t - t_start)"),
    _P("m_u", 30.0, "kg", "Unsprung (wheel) mass"),
    _P("m_s_design", 300.0, "kg", "Design sprung mass (sets the static tire load F_t0)"),
    _P("k_t", 2.0e5, "N/m", "Tire radial stiffness"),
    _P("c_t", 100.0, "N.s/m", "Tire radial damping"),
    _P("g", 9.807, "m/s2", "Gravitational acceleration"),
    _P("n0", 0.1, "1/m", "Reference spatial frequency of ISO 8608"),
    _P("n_min", 0.011, "1/m", "Lowest spatial frequency of the road"),
    _P("n_max", 2.83, "1/m", "Highest spatial frequency of the road"),
    _P("road_knot_spacing", 0.005, "m", "Knot spacing of the road table"),
    # ---- air spring ----
    _P("A_as", 0.0072, "m2", "Effective area of the air spring"),
    _P("h0", 0.2047, "m", "Design height of the air spring (Table 2 z0)"),
    _P("h_min_spring", 0.02, "m", "Minimum spring height; below it the step fails"),
    _P("p0", 5.4, "bar", "Initial absolute spring pressure (init_mode = given_pressure)"),
    _P("gamma", 1.4, "1", "Ratio of specific heats of air"),
    _P("R", 287.1, "J/(kg.K)", "Gas constant of air"),
    _P("p_atm", 1.0133, "bar", "Atmospheric pressure (absolute)"),
    _P("T_amb", 293.15, "K", "Ambient temperature (also the initial air temperature)"),
    _P("h_heat", 500.0, "W/(m2.K)", "Heat transfer coefficient (Table 2 A_heat)"),
    _P("A_heat_surf", 0.0072, "m2", "Heat exchange surface of the spring"),
    # ---- valves ----
    _P("P_r", 16.0, "bar", "Reservoir pressure (absolute)"),
    _P("T_s", 293.15, "K", "Reservoir (supply) air temperature"),
    _P("S_x", 1e-5, "m2", "Orifice area of each valve"),
    _P("C_q", 0.08, "1", "Discharge coefficient of each valve"),
    _P("r_lam", 0.999, "1", "Pressure ratio above which the flow is blended linearly to 0"),
    _P("T_pwm", 0.02, "s", "PWM period of the switching valves"),
    # ---- MR damper ----
    _P("f1", 160.88, "N/A", "Damper yield force per ampere"),
    _P("f2", 32.8981, "N", "Damper yield force at 0 A"),
    _P("a1", 1.8506, "s/(m.A)", "tanh slope per ampere"),
    _P("a2", 100.48, "s/m", "tanh slope at 0 A"),
    _P("b1", 0.0819, "1/A", "Displacement offset per ampere"),
    _P("b2", 0.5245, "1", "Displacement offset at 0 A"),
    _P("c1", 651.23, "N.s/(m.A)", "Viscous coefficient per ampere"),
    _P("c2", 438.3, "N.s/m", "Viscous coefficient at 0 A"),
    _P("I_sat", 2.5, "A", "Saturation current of the magnetic circuit"),
    _P("r_alpha", 0.8, "1", "Pre-yield slope ratio of the smooth hysteretic model"),
    _P("x_w", 2e-3, "m", "Displacement width of the smooth hysteretic offset"),
    _P("k_acc", 1000.0, "N/m", "Gas accumulator stiffness"),
    _P("F_f", 5.0, "N", "Seal friction force"),
    _P("x_f", 2e-4, "m", "Seal friction pre-sliding displacement"),
    _P("eta_c", 190.0, "1/s", "Coil lag rate"),
    _P("A_bw", 100.0, "1", "Bouc-Wen A"),
    _P("z_max", 2.5e-3, "m", "Bouc-Wen saturation displacement"),
    _P("beta_bw", 8e6, "1/m2", "Bouc-Wen beta"),
    _P("gamma_bw", 8e6, "1/m2", "Bouc-Wen gamma"),
    # ---- numerics ----
    _P("h_int", 1e-4, "s", "Internal RK4 step (capped at 5e-5 s for bouc_wen)"),
    Var("h_int_effective", CALCULATED, "Real", None, "s",
        "Internal RK4 step actually used (h_int, capped for bouc_wen)"),
    # ---- outputs ----
    _O("z_s", "m", "Body displacement from the design static position, up positive"),
    _O("v_s", "m/s", "Body velocity"),
    _O("a_s", "m/s2", "Body acceleration"),
    _O("z_u", "m", "Wheel displacement from the design static position, up positive"),
    _O("v_u", "m/s", "Wheel velocity"),
    _O("a_u", "m/s2", "Wheel acceleration"),
    _O("delta", "m", "Suspension deflection z_s - z_u (extension positive)"),
    _O("delta_dot", "m/s", "Suspension deflection rate"),
    _O("p", "bar", "Absolute air spring pressure"),
    _O("T", "K", "Air temperature in the spring"),
    _O("m_a", "kg", "Air mass in the spring"),
    _O("V", "m3", "Air spring volume"),
    _O("spring_height", "m", "Air spring height h0 + delta"),
    _O("F_as", "N", "Air spring force A_as*(p - p_atm)"),
    _O("F_d", "N", "MR damper force (positive resists extension)"),
    _O("F_tire", "N", "Tire contact force (>= 0)"),
    _O("z_r", "m", "Road height under the tire (profile + z_r_ext)"),
    _O("zr_dot", "m/s", "Road height rate of the profile"),
    _O("mdot_in", "kg/s", "Inflation mass flow"),
    _O("mdot_out", "kg/s", "Deflation mass flow"),
    _O("mdot_dist", "kg/s", "Equivalent mass flow of the pressure disturbance d_n"),
    _O("Qdot", "W", "Heat flow from the ambient into the air"),
    _O("F_d_tanh", "N", "Force of the tanh damper model at the current state and current"),
    _O("F_d_error", "N", "Damper modelling error F_d - F_d_tanh"),
    _O("lift_off_time", "s", "Accumulated time with the wheel off the ground"),
    _O("zeta", "1", "Damper hysteresis state: seal friction zeta_f (-), Bouc-Wen zeta (m), 0 for tanh"),
    _O("i_eff", "A", "Effective damper coil current"),
    _O("air_inflated", "kg", "Total air mass inflated through the valve"),
    _O("air_deflated", "kg", "Total air mass deflated through the valve"),
    _O("distance", "m", "Travelled distance since the start"),
]

BY_NAME = {v.name: v for v in VARIABLES}
INPUTS = [v for v in VARIABLES if v.causality == INPUT]
PARAMETERS = [v for v in VARIABLES if v.causality == PARAMETER]
OUTPUTS = [v for v in VARIABLES if v.causality == OUTPUT]

DEFAULT_INPUTS = {v.name: v.start for v in INPUTS}
DEFAULT_PARAMETERS = {v.name: v.start for v in PARAMETERS}
OUTPUT_NAMES = [v.name for v in OUTPUTS]

DAMPER_MODELS = ("tanh", "smooth_hysteretic", "bouc_wen")
VALVE_MODES = ("averaged", "switching")
INIT_MODES = ("static_equilibrium", "given_pressure")

# Base-unit exponents (and factor to SI) of every unit used above, for <UnitDefinitions>.
UNITS = {
    "1": {},
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "m2": {"m": 2},
    "m3": {"m": 3},
    "1/m": {"m": -1},
    "1/m2": {"m": -2},
    "kg": {"kg": 1},
    "kg/s": {"kg": 1, "s": -1},
    "W": {"kg": 1, "m": 2, "s": -3},
    "K": {"K": 1},
    "s": {"s": 1},
    "1/s": {"s": -1},
    "A": {"A": 1},
    "1/A": {"A": -1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "N/A": {"kg": 1, "m": 1, "s": -2, "A": -1},
    "N.s/(m.A)": {"kg": 1, "s": -1, "A": -1},
    "s/m": {"m": -1, "s": 1},
    "s/(m.A)": {"m": -1, "s": 1, "A": -1},
    "bar": {"kg": 1, "m": -1, "s": -2, "factor": 1e5},
    "bar/s": {"kg": 1, "m": -1, "s": -3, "factor": 1e5},
    "km/h": {"m": 1, "s": -1, "factor": 1.0 / 3.6},
    "J/(kg.K)": {"m": 2, "s": -2, "K": -1},
    "W/(m2.K)": {"kg": 1, "s": -3, "K": -1},
}
