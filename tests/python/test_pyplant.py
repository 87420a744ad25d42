"""Tests of the independent Python plant (python/pyplant) and its pythonfmu FMU.

Expected values come from plant.md (test vector, static pressures, valve rates, error
bounds) or from a second formula for the same quantity, never from the code under test.
"""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "python"))

from pyplant import road as road_mod  # noqa: E402
from pyplant.interface import OUTPUT_NAMES  # noqa: E402
from pyplant.plant import (  # noqa: E402
    BOUC_WEN_H_INT_MAX,
    MA,
    Plant,
    PlantError,
    S_P,
    TT,
    check_input,
    n_substeps,
    orifice_flow,
)

GAMMA, R_AIR = 1.4, 287.1
C_Q, S_X, R_LAM = 0.08, 1e-5, 0.999
P_CR = (2.0 / (GAMMA + 1.0)) ** (GAMMA / (GAMMA - 1.0))


def flat_plant(**params):
    p = {"road_class": "flat"}
    p.update(params)
    return Plant(p)


def run(plant, seconds, h=1e-3, **inputs):
    for _ in range(int(round(seconds / h))):
        plant.do_step(h, inputs)
    return plant.outputs()


# ----------------------------------------------------------------------------- road

def test_splitmix64_test_vector():
    rng = road_mod.SplitMix64(1)
    assert [rng.next_u64() for _ in range(3)] == [
        10451216379200822465, 13757245211066428519, 17911839290282890590]
    assert road_mod.road_phases(1, 3) == [3.559811364734998, 4.685884979595577, 6.100990234567479]


def test_road_starts_at_zero_and_hermite_error_below_1e_9_on_class_b():
    profile = road_mod.RoadProfile(64e-6, seed=7)
    profile.ensure(230.0)
    assert profile.eval(0.0)[0] == 0.0
    x = np.random.default_rng(3).uniform(0.0, 222.0, 5000)
    z_exact, dz_exact = profile.exact(x)
    interp = np.array([profile.eval(xi) for xi in x])
    assert np.abs(interp[:, 0] - z_exact).max() < 1e-9
    # spec: about 6e-7 m/s in zr_dot at 40 km/h on class B
    assert (40 / 3.6) * np.abs(interp[:, 1] - dz_exact).max() < 2e-6
    assert 0.003 < z_exact.std() < 0.05  # class B is centimetres, not metres or microns


def test_plant_road_is_the_interpolated_profile():
    plant = Plant({"road_class": "D", "road_seed": 11, "v": 100.0})
    plant.initialize({})
    run(plant, 0.137)
    out = plant.outputs()
    x = (100.0 / 3.6) * plant.time
    z_exact, dz_exact = plant.road.exact(np.array([x]))
    assert out["z_r"] == pytest.approx(plant.road.eval(x)[0], rel=1e-14)
    assert out["zr_dot"] == pytest.approx((100.0 / 3.6) * plant.road.eval(x)[1], rel=1e-14)
    assert out["z_r"] == pytest.approx(z_exact[0], abs=16 * 1e-9)  # class D: 16x class B


def test_road_class_names():
    assert road_mod.normalize_road_class("b") == "B"
    assert road_mod.normalize_road_class("Flat") == "flat"
    with pytest.raises(ValueError, match="road_class = 'Q'"):
        road_mod.normalize_road_class("Q")


# ----------------------------------------------------------------------------- valves

def _flow(r, P_u=5e5, T_u=293.15):
    return orifice_flow(P_u, T_u, r * P_u, C_Q, S_X, GAMMA, R_AIR, R_LAM)


def test_orifice_choked_unchoked_continuity_and_check_valve():
    below, above = _flow(P_CR * (1 - 1e-12)), _flow(P_CR * (1 + 1e-12))
    assert abs(above - below) <= 1e-9 * below
    choked = C_Q * S_X * 5e5 * math.sqrt(GAMMA / (R_AIR * 293.15)) * (
        (2 / (GAMMA + 1)) ** ((GAMMA + 1) / (2 * (GAMMA - 1))))
    assert _flow(0.2) == pytest.approx(choked, rel=1e-14)  # choked flow ignores P_d
    # linear blend above r_lam: continuous at r_lam, zero at r = 1, linear in between
    at_lam = _flow(R_LAM)
    assert abs(_flow(R_LAM * (1 + 1e-13)) - at_lam) <= 1e-9 * at_lam
    assert _flow(0.9995) == pytest.approx(at_lam * 0.5, rel=1e-9)
    assert _flow(1.0) == 0.0
    assert orifice_flow(4e5, 293.15, 5e5, C_Q, S_X, GAMMA, R_AIR, R_LAM) == 0.0  # no reverse


def test_valve_rates_match_spec_figures():
    # plant.md: the valves raise the body at most about 65 mm/s and lower it about 22 mm/s.
    up = flat_plant()
    up.initialize({"m_s": 300.0})
    z1 = run(up, 1.0, duty_inflate=1.0)["z_s"]
    rate_up = (run(up, 1.0, duty_inflate=1.0)["z_s"] - z1) / 1.0
    down = flat_plant()
    down.initialize({"m_s": 300.0})
    z1 = run(down, 1.0, duty_deflate=1.0)["z_s"]
    rate_down = (run(down, 1.0, duty_deflate=1.0)["z_s"] - z1) / 1.0
    assert 0.055 < rate_up < 0.075
    assert -0.026 < rate_down < -0.018


def test_switching_valve_substeps_land_on_switching_instants():
    plant = flat_plant(valve_mode="switching")
    plant.initialize({"duty_inflate": 0.3})
    segs = plant._segments(0.0, 0.02, {"duty_inflate": 0.3, "duty_deflate": 0.0})
    assert [(s[0], s[1], s[2]) for s in segs] == [(0.0, 0.3 * 0.02, 1.0), (0.3 * 0.02, 0.02, 0.0)]
    # Over whole PWM periods the switched valve lets in about duty x the open flow.
    open_plant = flat_plant()
    open_plant.initialize({})
    averaged = flat_plant()
    averaged.initialize({})
    run(plant, 0.2, duty_inflate=0.3)
    run(averaged, 0.2, duty_inflate=0.3)
    m_sw, m_av = plant.outputs()["air_inflated"], averaged.outputs()["air_inflated"]
    assert m_sw == pytest.approx(m_av, rel=2e-3)
    assert m_sw > 0.0


def test_switching_period_phase_with_step_not_dividing_period():
    # 7 ms steps do not divide 20 ms; the closing instant at 6 ms must still be a boundary.
    plant = flat_plant(valve_mode="switching")
    plant.initialize({})
    segs = plant._segments(0.0, 0.007, {"duty_inflate": 0.3, "duty_deflate": 0.0})
    assert [s[1] for s in segs] == [0.3 * 0.02, 0.007]
    assert [s[2] for s in segs] == [1.0, 0.0]


# ----------------------------------------------------------------------------- air spring

def test_air_mass_conserved_with_valves_closed():
    plant = Plant({"road_class": "C", "damper_model": "smooth_hysteretic"})
    plant.initialize({"m_s": 330.0})
    m0 = plant.y[MA]
    for k in range(1000):
        plant.do_step(1e-3, {"damper_current": 1.0 if k > 500 else 0.0})
        assert plant.y[MA] == m0
    assert plant.y[TT] != plant.params["T_amb"]  # the gas did work: the test is not vacuous


def test_energy_form_matches_pressure_form():
    plant = Plant({"road_class": "B"})
    plant.initialize({"m_s": 300.0})
    run(plant, 0.3, duty_inflate=0.6, d_n=0.018)
    out = plant.outputs()
    d = plant.derivatives()
    p, T, V, m_a = out["p"] * S_P, out["T"], out["V"], out["m_a"]
    dV = 0.0072 * out["delta_dot"]
    dp_from_states = R_AIR / V * (T * d[MA] + m_a * d[TT]) - p * dV / V
    mdot_dist = S_P * 0.018 * V / (GAMMA * R_AIR * T)
    Qdot = 500.0 * 0.0072 * (293.15 - T)
    dp_spec = (GAMMA * R_AIR / V * (293.15 * out["mdot_in"] - T * out["mdot_out"] + T * mdot_dist)
               - GAMMA * p * dV / V + (GAMMA - 1.0) * Qdot / V)
    assert dp_from_states == pytest.approx(dp_spec, rel=1e-9, abs=1e-6)


def test_disturbance_adds_s_p_d_n_to_dp_dt():
    plant = flat_plant()
    plant.initialize({"m_s": 300.0, "d_n": 0.5})
    out, d = plant.outputs(), plant.derivatives()
    dp = R_AIR / out["V"] * (out["T"] * d[MA] + out["m_a"] * d[TT])
    assert dp == pytest.approx(S_P * 0.5, rel=1e-12)


@pytest.mark.parametrize("mass, bar", [(300.0, 5.10), (330.0, 5.51), (360.0, 5.92)])
def test_static_equilibrium_pressure_matches_spec(mass, bar):
    plant = flat_plant()
    plant.initialize({"m_s": mass})
    assert plant.outputs()["p"] == pytest.approx(bar, abs=0.006)


@pytest.mark.parametrize("model", ["smooth_hysteretic", "tanh", "bouc_wen"])
@pytest.mark.parametrize("mass", [300.0, 345.0])
def test_equilibrium_drift_on_flat_road(model, mass):
    plant = flat_plant(damper_model=model)
    plant.initialize({"m_s": mass})
    start = plant.outputs()
    assert abs(start["a_s"]) < 1e-12
    assert start["F_tire"] == pytest.approx((mass + 30.0) * 9.807, rel=1e-12)
    end = run(plant, 1.0)
    assert abs(end["z_s"] - start["z_s"]) < 1e-12
    assert abs(end["z_u"] - start["z_u"]) < 1e-12
    assert abs(end["p"] - start["p"]) < 1e-12


def test_p0_mode_lifts_the_body():
    plant = flat_plant(init_mode="given_pressure")
    plant.initialize({"m_s": 300.0})
    assert plant.outputs()["p"] == 5.4
    # the surplus pressure over the body weight accelerates the body: (p0 - p_eq)*A/m_s
    p_eq = 1.0133e5 + 300.0 * 9.807 / 0.0072
    assert plant.outputs()["a_s"] == pytest.approx((5.4e5 - p_eq) * 0.0072 / 300.0, rel=1e-9)
    assert run(plant, 0.2)["z_s"] > 0.005


# ----------------------------------------------------------------------------- integration

def test_substep_count_rounds_with_relative_tolerance():
    assert n_substeps(0.0010000000000012, 1e-4) == 10
    assert n_substeps(0.001, 1e-4) == 10
    assert n_substeps(0.00105, 1e-4) == 11
    assert n_substeps(1e-6, 1e-4) == 1


def test_bouc_wen_caps_h_int():
    plant = Plant({"damper_model": "bouc_wen"})
    assert plant.h_int == BOUC_WEN_H_INT_MAX
    assert any("capped" in note for note in plant.notes)
    assert Plant({"damper_model": "bouc_wen", "h_int": 2e-5}).h_int == 2e-5


def test_rk4_fourth_order_on_smooth_problem():
    # tanh damper with its sign(delta) jump switched off (b2 = 0 at I = 0), flat road,
    # constant duty, no lift-off: a smooth right-hand side.
    def z_end(h_int):
        plant = flat_plant(damper_model="tanh", b2=0.0, init_mode="given_pressure", h_int=h_int)
        plant.initialize({"m_s": 300.0})
        return run(plant, 0.2, h=2e-3, duty_inflate=0.5)["z_s"]

    ref = z_end(2.5e-5)
    e1, e2 = abs(z_end(4e-4) - ref), abs(z_end(2e-4) - ref)
    assert e1 > 1e-13  # the coarse error is measurable, far above round-off
    assert 10.0 < e1 / e2 < 22.0


def test_liftoff_counted_and_tire_never_pulls():
    plant = flat_plant()
    plant.initialize({"m_s": 300.0})
    run(plant, 0.01)
    forces = []
    for _ in range(200):  # the road drops 8 cm at once: the wheel leaves it
        plant.do_step(1e-3, {"z_r_ext": -0.08})
        forces.append(plant.outputs()["F_tire"])
    out = plant.outputs()
    assert min(forces) == 0.0
    assert all(f >= 0.0 for f in forces)
    # free fall of 8 cm takes at least 0.1 s (wheel pushed down by the spring: at most 0.2 s)
    assert 0.02 < out["lift_off_time"] < 0.2


def test_spring_below_minimum_height_fails_and_keeps_last_state():
    plant = flat_plant()
    plant.initialize({"m_s": 300.0})
    run(plant, 0.01)
    y, t = list(plant.y), plant.time
    with pytest.raises(PlantError, match="h_min_spring"):
        for _ in range(500):  # a 25 cm kerb pushes the wheel through the spring
            y, t = list(plant.y), plant.time
            plant.do_step(1e-3, {"z_r_ext": 0.25})
    assert plant.y == y and plant.time == t


def test_bad_inputs_name_variable_and_value():
    with pytest.raises(PlantError, match=r"m_s = -1\.0"):
        check_input("m_s", -1.0)
    with pytest.raises(PlantError, match="d_n = nan"):
        check_input("d_n", float("nan"))
    assert check_input("duty_inflate", 1.5)[0] == 1.0
    assert "duty_inflate = 1.5" in check_input("duty_inflate", 1.5)[1]
    with pytest.raises(PlantError, match="v = -5.0"):
        Plant({"v": -5.0})
    with pytest.raises(PlantError, match="damper_model = 'magic'"):
        Plant({"damper_model": "magic"})
    with pytest.raises(PlantError, match="road_class = 'Z'"):
        Plant({"road_class": "Z"})


def test_integer_time_counting_does_not_drift():
    plant = flat_plant()
    plant.initialize({})
    for _ in range(1000):
        plant.do_step(1e-3, {})
    assert plant.time == 1000 * 1e-3  # t_start + k*h, not a running sum of 1e-3


# ----------------------------------------------------------------------------- FMU

fmpy = pytest.importorskip("fmpy")
pytest.importorskip("pythonfmu")


@pytest.fixture(scope="module")
def fmu_path(tmp_path_factory):
    from pyplant import build_fmu

    return str(build_fmu.build(tmp_path_factory.mktemp("fmu") / "pyplant.fmu"))


def test_fmu_validates(fmu_path):
    from fmpy.validation import validate_fmu

    assert validate_fmu(fmu_path) == []
    md = fmpy.read_model_description(fmu_path)
    assert md.coSimulation.modelIdentifier == "pyplant"
    units = {v.name: v.unit for v in md.modelVariables}
    assert units["p"] == "bar" and units["d_n"] == "bar/s" and units["z_s"] == "m"
    # InitialUnknowns: the outputs and the calculated parameters (all initial="calculated").
    calculated = {v.name for v in md.modelVariables if v.causality == "calculatedParameter"}
    assert calculated == {"h_int_effective"}
    assert ({u.variable.name for u in md.outputs} | calculated
            == {u.variable.name for u in md.initialUnknowns})
    assert [v.name for v in md.modelVariables if v.causality == "output"] == OUTPUT_NAMES


def test_fmu_simulation_matches_plant(fmu_path):
    start = {"road_class": "B", "road_seed": 3, "damper_model": "smooth_hysteretic"}
    # a repeated time is a step in fmpy's input (otherwise it interpolates linearly)
    inputs = np.array([(0.0, 0.4, 0.0, 1.0), (0.15, 0.4, 0.0, 1.0), (0.15, 0.0, 0.2, 0.5),
                       (0.3, 0.0, 0.2, 0.5)],
                      dtype=[("time", float), ("duty_inflate", float), ("duty_deflate", float),
                             ("damper_current", float)])
    res = fmpy.simulate_fmu(fmu_path, stop_time=0.3, step_size=1e-3, output_interval=1e-3,
                            start_values=start, input=inputs, output=OUTPUT_NAMES)
    for name in OUTPUT_NAMES:
        assert np.isfinite(res[name]).all(), name
    plant = Plant(start)
    plant.initialize({"duty_inflate": 0.4, "damper_current": 1.0})
    # fmpy holds each input row from its time on (the row at 0.15 s applies from 0.15 s).
    for k in range(300):
        u = (0.4, 0.0, 1.0) if k < 150 else (0.0, 0.2, 0.5)
        plant.do_step(1e-3, dict(zip(("duty_inflate", "duty_deflate", "damper_current"), u)))
    out = plant.outputs()
    assert res["time"][-1] == pytest.approx(0.3)
    for name in OUTPUT_NAMES:
        # fmpy's linear input interpolation returns a held duty to within one ulp, so the
        # flows may differ in the last bit; the states agree exactly.
        assert res[name][-1] == pytest.approx(out[name], rel=1e-14, abs=0.0), name
    for name in ("z_s", "z_u", "v_s", "m_a", "T", "zeta", "i_eff"):
        assert res[name][-1] == out[name], name


def test_fmu_bad_input_refuses_next_step(fmu_path, capsys):
    from fmpy import extract
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    md = fmpy.read_model_description(fmu_path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipdir = extract(fmu_path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier="pyplant",
                    instanceName="bad")
    fmu.instantiate(loggingOn=True, callbacks=None)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.doStep(0.0, 1e-3)
    z_good = fmu.getReal([vr["z_s"]])[0]
    fmu.setReal([vr["m_s"]], [-5.0])
    assert "[ERROR] input m_s = -5.0" in capsys.readouterr().out  # logged, naming the value
    with pytest.raises(FMICallException) as err:
        fmu.doStep(1e-3, 1e-3)
    assert "discard" in str(err.value)
    assert fmu.getReal([vr["z_s"]])[0] == z_good  # last good state stays readable
    assert fmu.getReal([vr["m_s"]])[0] == 300.0  # the bad value was not taken
    fmu.setReal([vr["m_s"]], [310.0])
    fmu.doStep(1e-3, 1e-3)  # a good value lets it step again
    # misuse that pythonfmu would turn into fmi2Fatal is logged, and the instance lives on
    fmu.setReal([vr["z_s"]], [1.0])
    assert fmu.getReal([9999])[0] != fmu.getReal([9999])[0]  # NaN for an unknown reference
    assert "output z_s cannot be set" in capsys.readouterr().out
    fmu.doStep(2e-3, 1e-3)
    fmu.terminate()
    fmu.freeInstance()


def test_fmu_bad_parameter_fails_initialization(fmu_path, capsys):
    from fmpy import extract
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    md = fmpy.read_model_description(fmu_path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu_path), modelIdentifier="pyplant",
                    instanceName="badparam")
    fmu.instantiate(loggingOn=True)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setString([vr["road_class"]], ["Q"])
    fmu.exitInitializationMode()
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, 1e-3)
    assert "road_class = 'Q'" in capsys.readouterr().out
    fmu.terminate()
    fmu.freeInstance()
