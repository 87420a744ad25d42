"""Quarter-vehicle plant with active air spring and MR damper, written from plant.md alone.

States (section 1): z_s, v_s, z_u, v_u, m_a, T, the damper's hysteresis state (zeta_f or
the Bouc-Wen zeta, one slot), i_eff, and three running totals (air mass in, air mass out,
lift-off time) that are integrated with the same RK4 as the physics.

Choices where plant.md leaves room (each also marked "CHOICE" where it is made):
- Spring height below h_min_spring: the step fails (PlantError), no bump-stop force.
- Lift-off time: RK4 quadrature of the indicator "raw tire force <= 0", like the air totals.
- Air totals: integrals of the valve flows only (mdot_in, mdot_out); d_n's flow not counted.
- Static equilibrium: velocities 0, deflection 0 (spring at h0, so every damper model gives
  F_d = 0 with zeta = 0), pressure from the body balance, wheel from the tire balance
  F_tire = (m_s + m_u)*g with the road's rate ignored.  init_mode = given_pressure uses the same
  positions and only replaces the pressure.  T = T_amb, i_eff = the initial current.
- tanh damper: no coil lag (uses the commanded current); the F_d_tanh output also uses the
  commanded current, as the controller's nominal model does.
- Road distance x = v*(t - t_start); zr_dot is the profile's rate only (z_r_ext is a
  zero-order-hold input, so it has no rate inside a step).
- Switching valves: PWM periods start at t_start + j*T_pwm; a valve is open while the
  phase in its period is < duty*T_pwm (duty as held over the current communication step).
- Outputs after a step are the left limit at the step end: state at t + h with the inputs
  and valve positions of the step's last segment.
"""

import math

from .interface import (
    DAMPER_MODELS,
    DEFAULT_INPUTS,
    DEFAULT_PARAMETERS,
    INIT_MODES,
    VALVE_MODES,
)
from .road import FLAT, ROAD_CLASS_GD0, RoadProfile, normalize_road_class

S_P = 1e5  # Pa per bar
BOUC_WEN_H_INT_MAX = 5e-5  # s; the Bouc-Wen state is stiffer than RK4 follows at 1e-4 s
STEP_REL_TOL = 1e-9  # relative tolerance for h/h_int rounding and time comparisons

# State slots.
ZS, VS, ZU, VU, MA, TT, ZE, IE, MIN, MOUT, TLIFT = range(11)
N_STATES = 11

TANH, SMOOTH, BOUC_WEN = 0, 1, 2
_MODEL_ID = {"tanh": TANH, "smooth_hysteretic": SMOOTH, "bouc_wen": BOUC_WEN}


class PlantError(Exception):
    """A bad value or a state outside the physical domain; the message names what happened."""


# ----------------------------------------------------------------------------- checks

_POSITIVE = {
    "m_u", "m_s_design", "k_t", "A_as", "h0", "gamma", "R", "p_atm", "T_amb", "T_s",
    "P_r", "T_pwm", "h_int", "I_sat", "x_w", "x_f", "z_max", "road_knot_spacing", "n0", "n_min",
    "n_max", "p0", "g",
}
_NON_NEGATIVE = {"c_t", "h_heat", "A_heat_surf", "S_x", "C_q", "eta_c", "v", "h_min_spring"}
_STRINGS = {
    "damper_model": DAMPER_MODELS,
    "valve_mode": VALVE_MODES,
    "init_mode": INIT_MODES,
}


def _is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def check_parameter(name, value):
    """Validate one parameter value; returns the normalized value or raises PlantError."""
    if name not in DEFAULT_PARAMETERS:
        raise PlantError(f"unknown parameter {name!r}")
    default = DEFAULT_PARAMETERS[name]
    if isinstance(default, str):
        if name == "road_class":
            try:
                return normalize_road_class(value)
            except ValueError as e:
                raise PlantError(str(e)) from None
        if value not in _STRINGS[name]:
            raise PlantError(
                f"{name} = {value!r} is not one of {', '.join(_STRINGS[name])}"
            )
        return value
    if isinstance(default, int):
        if not _is_number(value) or int(value) != value:
            raise PlantError(f"{name} = {value!r} is not an integer")
        value = int(value)
        if name == "N_road" and value < 2:
            raise PlantError(f"N_road = {value} must be at least 2")
        return value
    if not _is_number(value) or not math.isfinite(value):
        raise PlantError(f"{name} = {value!r} is not a finite number")
    value = float(value)
    if name in _POSITIVE and not value > 0.0:
        raise PlantError(f"{name} = {value!r} must be > 0")
    if name in _NON_NEGATIVE and not value >= 0.0:
        what = "a negative speed" if name == "v" else "negative"
        raise PlantError(f"{name} = {value!r} is {what}; it must be >= 0")
    if name == "gamma" and not value > 1.0:
        raise PlantError(f"gamma = {value!r} must be > 1")
    return value


def check_parameters(params):
    """Validate a full parameter set, including the relations between parameters."""
    p = {name: check_parameter(name, value) for name, value in params.items()}
    if not p["h_min_spring"] < p["h0"]:
        raise PlantError(
            f"h_min_spring = {p['h_min_spring']!r} must be below h0 = {p['h0']!r}")
    if not p["n_max"] > p["n_min"]:
        raise PlantError(f"n_max = {p['n_max']!r} must exceed n_min = {p['n_min']!r}")
    g = p["gamma"]
    p_cr = (2.0 / (g + 1.0)) ** (g / (g - 1.0))
    if not p_cr < p["r_lam"] < 1.0:
        raise PlantError(
            f"r_lam = {p['r_lam']!r} must lie between the critical ratio {p_cr:.4f} and 1"
        )
    return p


def check_input(name, value):
    """Validate one input; returns (value, warning or None) or raises PlantError.

    Duties outside [0, 1] and a negative damper current are clamped with a warning (section 8);
    everything else is an error.
    """
    if name not in DEFAULT_INPUTS:
        raise PlantError(f"unknown input {name!r}")
    if not _is_number(value) or not math.isfinite(value):
        raise PlantError(f"input {name} = {value!r} is not finite")
    value = float(value)
    if name == "m_s" and not value > 0.0:
        raise PlantError(f"input m_s = {value!r}: the sprung mass must be > 0")
    if name in ("duty_inflate", "duty_deflate") and not 0.0 <= value <= 1.0:
        clamped = min(1.0, max(0.0, value))
        return clamped, f"input {name} = {value!r} is outside [0, 1]; clamped to {clamped}"
    if name == "damper_current" and value < 0.0:
        # Interface choice shared with the Rust plant: a coil current is a magnitude.
        return 0.0, f"input damper_current = {value!r} A is negative; clamped to 0"
    return value, None


# ----------------------------------------------------------------------------- valves

def orifice_flow(P_u, T_u, P_d, C_q, S_x, gamma, R, r_lam):
    """Mass flow through an orifice from (P_u, T_u) to P_d (section 5), kg/s.

    Check valve: no flow unless P_u > P_d.  Above r_lam the unchoked law (infinite slope at
    r = 1) is replaced by the straight line from its value at r_lam to 0 at r = 1.
    """
    if P_u <= P_d:
        return 0.0
    r = P_d / P_u
    p_cr = (2.0 / (gamma + 1.0)) ** (gamma / (gamma - 1.0))
    if r <= p_cr:
        return C_q * S_x * P_u * math.sqrt(gamma / (R * T_u)) * (
            (2.0 / (gamma + 1.0)) ** ((gamma + 1.0) / (2.0 * (gamma - 1.0)))
        )
    k = C_q * S_x * P_u * math.sqrt(2.0 * gamma / ((gamma - 1.0) * R * T_u))
    if r > r_lam:
        at_lam = k * math.sqrt(r_lam ** (2.0 / gamma) - r_lam ** ((gamma + 1.0) / gamma))
        return at_lam * (1.0 - r) / (1.0 - r_lam)
    return k * math.sqrt(r ** (2.0 / gamma) - r ** ((gamma + 1.0) / gamma))


def effective_h_int(damper_model, h_int):
    """The RK4 step the plant uses: h_int, capped at BOUC_WEN_H_INT_MAX for bouc_wen."""
    if damper_model == "bouc_wen" and h_int > BOUC_WEN_H_INT_MAX:
        return BOUC_WEN_H_INT_MAX
    return h_int


def n_substeps(length, h_int):
    """n = ceil(length/h_int), after rounding the ratio to an integer within STEP_REL_TOL."""
    ratio = length / h_int
    nearest = round(ratio)
    if nearest >= 1 and abs(ratio - nearest) <= STEP_REL_TOL * nearest:
        return int(nearest)
    return max(1, math.ceil(ratio))


# ----------------------------------------------------------------------------- plant

class Plant:
    """The plant of plant.md; SI inside, pressures in bar only at the interface."""

    def __init__(self, params=None, t_start=0.0):
        merged = dict(DEFAULT_PARAMETERS)
        if params:
            unknown = set(params) - set(merged)
            if unknown:
                raise PlantError(f"unknown parameter(s): {', '.join(sorted(unknown))}")
            merged.update(params)
        self.params = check_parameters(merged)
        if not math.isfinite(t_start):
            raise PlantError(f"start time {t_start!r} is not finite")
        self.t_start = float(t_start)
        self.model = _MODEL_ID[self.params["damper_model"]]
        self.switching = self.params["valve_mode"] == "switching"
        self.h_int = self.params["h_int"]
        self.notes = []  # informational log lines for the FMU layer
        if self.model == BOUC_WEN and self.h_int > BOUC_WEN_H_INT_MAX:
            self.notes.append(
                f"bouc_wen damper: h_int capped from {self.h_int:g} s to {BOUC_WEN_H_INT_MAX:g} s"
            )
            self.h_int = BOUC_WEN_H_INT_MAX
        self.speed = self.params["v"] / 3.6  # m/s
        self.road = None
        self.y = None
        self.time = self.t_start
        self.inputs = None
        self.valves = (0.0, 0.0)  # open fractions used for the latest outputs
        # Integer time counting: time = t_base + k*h_base while h stays the same.
        self._t_base = self.t_start
        self._h_base = None
        self._k = 0

    # ---------------------------------------------------------------- initialization
    def initialize(self, inputs=None):
        u = dict(DEFAULT_INPUTS)
        if inputs:
            u.update(inputs)
        for name in list(u):
            u[name], _ = check_input(name, u[name])
        P = self.params
        road_class = P["road_class"]
        if road_class != FLAT:
            self.road = RoadProfile(
                ROAD_CLASS_GD0[road_class], P["road_seed"], P["N_road"], P["n_min"],
                P["n_max"], P["n0"], P["road_knot_spacing"],
            )
            self.road.ensure(self.speed * 10.0)
        g, m_u, A = P["g"], P["m_u"], P["A_as"]
        m_s = u["m_s"]
        z_r0 = u["z_r_ext"]  # the profile is offset to 0 at the start
        if P["init_mode"] == "static_equilibrium":
            p = P["p_atm"] * S_P + m_s * g / A  # body balance with F_d = 0 at delta = 0
        else:
            p = P["p0"] * S_P
        F_t0 = (P["m_s_design"] + m_u) * g
        z_u = z_r0 + (F_t0 - (m_s + m_u) * g) / P["k_t"]  # tire carries both masses
        T = P["T_amb"]
        m_a = p * (A * P["h0"]) / (P["R"] * T)
        y = [0.0] * N_STATES
        y[ZS], y[ZU], y[MA], y[TT], y[IE] = z_u, z_u, m_a, T, u["damper_current"]
        self.y = y
        self.inputs = u
        self.time = self.t_start
        self.valves = self._valve_state(self.t_start, u) if self.switching else (
            u["duty_inflate"], u["duty_deflate"])
        self._t_base, self._h_base, self._k = self.t_start, None, 0

    # ---------------------------------------------------------------- right-hand side
    def _rhs_factory(self, inputs, u_in, u_out, full=False):
        """Right-hand side f(t, y) for fixed inputs and valve open fractions."""
        P = self.params
        model = self.model
        m_s = inputs["m_s"]
        I_cmd = inputs["damper_current"]
        d_n = inputs["d_n"]
        z_ext = inputs["z_r_ext"]
        g, m_u = P["g"], P["m_u"]
        A, h0, h_min = P["A_as"], P["h0"], P["h_min_spring"]
        gam, R = P["gamma"], P["R"]
        c_v = R / (gam - 1.0)
        c_p = gam * c_v
        p_atm = P["p_atm"] * S_P
        P_r = P["P_r"] * S_P
        T_s, T_amb = P["T_s"], P["T_amb"]
        hA = P["h_heat"] * P["A_heat_surf"]
        C_q, S_x, r_lam = P["C_q"], P["S_x"], P["r_lam"]
        k_t, c_t = P["k_t"], P["c_t"]
        F_t0 = (P["m_s_design"] + m_u) * g
        f1, f2, a1, a2 = P["f1"], P["f2"], P["a1"], P["a2"]
        b1, b2, c1, c2 = P["b1"], P["b2"], P["c1"], P["c2"]
        I_sat, r_alpha, x_w = P["I_sat"], P["r_alpha"], P["x_w"]
        k_acc, F_f, x_f, eta_c = P["k_acc"], P["F_f"], P["x_f"], P["eta_c"]
        A_bw, z_max, beta_bw, gamma_bw = P["A_bw"], P["z_max"], P["beta_bw"], P["gamma_bw"]
        dist_gain = S_P * d_n / (gam * R)  # mdot_dist = dist_gain * V / T
        speed, t0 = self.speed, self.t_start
        road = self.road
        tanh, fabs = math.tanh, math.fabs
        flow = orifice_flow
        if road is not None:
            Z, D, inv_dx, dx = road.z, road.dzdx, road.inv_dx, road.dx

        def f(t, y):
            z_s, v_s, z_u, v_u, m_a, T, ze, ie = y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7]
            delta = z_s - z_u
            dd = v_s - v_u
            # ---- air spring (section 3)
            height = h0 + delta
            if not height >= h_min:
                # CHOICE: no bump-stop force; the step fails.
                raise PlantError(
                    f"spring height {height:.6g} m fell below h_min_spring = {h_min:g} m "
                    f"(delta = {delta:.6g} m) at t = {t:.9g} s"
                )
            if not m_a > 0.0:
                raise PlantError(f"air mass m_a = {m_a!r} kg is not positive at t = {t:.9g} s")
            if not T >= 1.0:
                raise PlantError(f"air temperature T = {T!r} K is below 1 K at t = {t:.9g} s")
            V = A * height
            p = m_a * R * T / V
            dV = A * dd
            mdot_in = u_in * flow(P_r, T_s, p, C_q, S_x, gam, R, r_lam) if u_in else 0.0
            mdot_out = u_out * flow(p, T, p_atm, C_q, S_x, gam, R, r_lam) if u_out else 0.0
            mdot_dist = dist_gain * V / T
            dm_a = mdot_in - mdot_out + mdot_dist
            Qdot = hA * (T_amb - T)
            dT = (c_p * T_s * mdot_in - c_p * T * mdot_out + c_p * T * mdot_dist - p * dV
                  + Qdot - c_v * T * dm_a) / (m_a * c_v)
            F_as = A * (p - p_atm)
            # ---- MR damper (section 4)
            if model == SMOOTH:
                f_s = f2 + f1 * I_sat * tanh(ie / I_sat)
                F_d = (f_s * tanh(r_alpha * (a1 * ie + a2) * dd + (b1 * ie + b2) * tanh(delta / x_w))
                       + (c1 * ie + c2) * dd + k_acc * delta + F_f * ze)
                s_dd = (dd > 0.0) - (dd < 0.0)
                dze = (dd / x_f) * (1.0 - s_dd * ze * fabs(ze))
            elif model == BOUC_WEN:
                F_d = (c1 * ie + c2) * dd + (f1 * ie + f2) / z_max * ze
                dze = A_bw * dd - beta_bw * dd * ze * ze - gamma_bw * fabs(dd) * ze * fabs(ze)
            else:
                s_d = (delta > 0.0) - (delta < 0.0)
                F_d = (f1 * I_cmd + f2) * tanh((a1 * I_cmd + a2) * dd + (b1 * I_cmd + b2) * s_d) \
                    + (c1 * I_cmd + c2) * dd
                dze = 0.0
            die = -eta_c * (ie - I_cmd)
            # ---- road (section 6), cubic Hermite on the 5 mm knot table
            if road is not None:
                u = speed * (t - t0) * inv_dx
                k = int(u)
                s = u - k
                z0 = Z[k]
                z1 = Z[k + 1]
                m0 = D[k] * dx
                m1 = D[k + 1] * dx
                s2 = s * s
                s3 = s2 * s
                z_r = ((2.0 * s3 - 3.0 * s2 + 1.0) * z0 + (s3 - 2.0 * s2 + s) * m0
                       + (3.0 * s2 - 2.0 * s3) * z1 + (s3 - s2) * m1) + z_ext
                zr_dot = speed * ((6.0 * s2 - 6.0 * s) * (z0 - z1) + (3.0 * s2 - 4.0 * s + 1.0) * m0
                                  + (3.0 * s2 - 2.0 * s) * m1) * inv_dx
            else:
                z_r = z_ext
                zr_dot = 0.0
            # ---- tire and mechanics (section 2)
            F_raw = F_t0 - k_t * (z_u - z_r) - c_t * (v_u - zr_dot)
            if F_raw > 0.0:
                F_tire = F_raw
                lifted = 0.0
            else:
                F_tire = 0.0
                lifted = 1.0  # CHOICE: lift-off time integrates this indicator
            dv_s = (F_as - F_d - m_s * g) / m_s
            dv_u = (-F_as + F_d + F_tire - m_u * g) / m_u
            if full:
                return {
                    "z_s": z_s, "v_s": v_s, "a_s": dv_s, "z_u": z_u, "v_u": v_u,
                    "a_u": dv_u, "delta": delta, "delta_dot": dd, "p": p / S_P, "T": T,
                    "m_a": m_a, "V": V, "spring_height": height, "F_as": F_as, "F_d": F_d,
                    "F_tire": F_tire, "z_r": z_r, "zr_dot": zr_dot, "mdot_in": mdot_in,
                    "mdot_out": mdot_out, "mdot_dist": mdot_dist, "Qdot": Qdot,
                }
            return (v_s, dv_s, v_u, dv_u, dm_a, dT, dze, die, mdot_in, mdot_out, lifted)

        return f

    def tanh_force(self, delta, delta_dot, current):
        """The tanh model (section 4a) at a state: the controller's nominal damper."""
        P = self.params
        s_d = (delta > 0.0) - (delta < 0.0)
        return (P["f1"] * current + P["f2"]) * math.tanh(
            (P["a1"] * current + P["a2"]) * delta_dot + (P["b1"] * current + P["b2"]) * s_d
        ) + (P["c1"] * current + P["c2"]) * delta_dot

    # ---------------------------------------------------------------- valves in time
    def _valve_state(self, t, inputs):
        """Open fractions (0 or 1) of the switching valves at time t."""
        T_pwm = self.params["T_pwm"]
        rel = t - self.t_start
        phase = rel - T_pwm * math.floor(rel / T_pwm)
        u_in = 1.0 if phase < inputs["duty_inflate"] * T_pwm else 0.0
        u_out = 1.0 if phase < inputs["duty_deflate"] * T_pwm else 0.0
        return u_in, u_out

    def _segments(self, t_a, t_b, inputs):
        """Split [t_a, t_b] at the PWM switching instants; each piece has fixed valves."""
        if not self.switching:
            return [(t_a, t_b, inputs["duty_inflate"], inputs["duty_deflate"])]
        T_pwm = self.params["T_pwm"]
        duties = [d for d in (inputs["duty_inflate"], inputs["duty_deflate"]) if 0.0 < d < 1.0]
        eps = STEP_REL_TOL * self.h_int  # pieces shorter than this are merged
        points = [t_a]
        if duties:
            j0 = math.floor((t_a - self.t_start) / T_pwm)
            j1 = math.floor((t_b - self.t_start) / T_pwm)
            events = set()
            for j in range(j0, j1 + 1):
                start = self.t_start + j * T_pwm
                events.add(start)  # valves with 0 < duty < 1 open here
                for d in duties:
                    events.add(start + d * T_pwm)  # and close here
            for e in sorted(events):
                if points[-1] + eps < e < t_b - eps:
                    points.append(e)
        points.append(t_b)
        segments = []
        for s0, s1 in zip(points[:-1], points[1:]):
            u_in, u_out = self._valve_state(0.5 * (s0 + s1), inputs)
            segments.append((s0, s1, u_in, u_out))
        return segments

    # ---------------------------------------------------------------- stepping
    def _end_time(self, h):
        """End of the step from integer counting: t_base + (k+1)*h_base while h repeats."""
        if self._h_base is not None and abs(h - self._h_base) <= STEP_REL_TOL * self._h_base:
            return self._t_base + (self._k + 1) * self._h_base, False
        return self.time + h, True

    def do_step(self, h, inputs):
        """Integrate from self.time to self.time + h with the inputs held (zero-order hold).

        Raises PlantError on a bad value or a state leaving the physical domain; the plant's
        state and time are then unchanged (the last good state stays readable).
        """
        if self.y is None:
            raise PlantError("do_step before initialize")
        if not (isinstance(h, (int, float)) and math.isfinite(h) and h > 0.0):
            raise PlantError(f"communication step size h = {h!r} must be a finite number > 0")
        u = dict(self.inputs)
        u.update(inputs)
        for name in list(u):
            u[name], _ = check_input(name, u[name])
        t_a = self.time
        t_b, rebase = self._end_time(h)
        if self.road is not None:
            self.road.ensure(self.speed * (t_b - self.t_start) + 2.0 * self.road.dx)
        y = list(self.y)
        seg = None
        for seg in self._segments(t_a, t_b, u):
            s0, s1, u_in, u_out = seg
            n = n_substeps(s1 - s0, self.h_int)
            y = self._rk4(self._rhs_factory(u, u_in, u_out), y, s0, s1, n)
        for i, value in enumerate(y):
            if not math.isfinite(value):
                raise PlantError(f"state {i} became {value!r} during the step ending at t = {t_b!r} s")
        # Commit only after the whole step succeeded.
        if rebase:
            self._t_base, self._h_base, self._k = t_a, h, 1
        else:
            self._k += 1
        self.y = y
        self.time = t_b
        self.inputs = u
        self.valves = (seg[2], seg[3])

    @staticmethod
    def _rk4(f, y, t0, t1, n):
        """Classical RK4, n equal substeps from t0 to t1."""
        hs = (t1 - t0) / n
        hh = 0.5 * hs
        h6 = hs / 6.0
        for j in range(n):
            t = t0 + j * hs
            k1 = f(t, y)
            k2 = f(t + hh, [a + hh * b for a, b in zip(y, k1)])
            k3 = f(t + hh, [a + hh * b for a, b in zip(y, k2)])
            k4 = f(t + hs, [a + hs * b for a, b in zip(y, k3)])
            y = [a + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
                 for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4)]
        return y

    # ---------------------------------------------------------------- outputs
    def derivatives(self, t=None, y=None):
        """The state derivative at (t, y) with the current inputs and valves (for tests)."""
        u_in, u_out = self.valves
        f = self._rhs_factory(self.inputs, u_in, u_out)
        return f(self.time if t is None else t, self.y if y is None else y)

    def outputs(self):
        """All section 10 outputs at the current time (left limit after a step)."""
        u_in, u_out = self.valves
        y = self.y
        out = self._rhs_factory(self.inputs, u_in, u_out, full=True)(self.time, y)
        out["F_d_tanh"] = self.tanh_force(out["delta"], out["delta_dot"],
                                          self.inputs["damper_current"])
        out["F_d_error"] = out["F_d"] - out["F_d_tanh"]
        out["lift_off_time"] = y[TLIFT]
        out["zeta"] = y[ZE]  # zeta_f (-) or the Bouc-Wen zeta (m); stays 0 for tanh
        out["i_eff"] = y[IE]
        out["air_inflated"] = y[MIN]
        out["air_deflated"] = y[MOUT]
        out["distance"] = self.speed * (self.time - self.t_start)
        return out
