"""Every packaged FMU passes fmpy's validation and runs in fmpy's simulate_fmu; the
results are checked against what the physics says, not just for being there."""

import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from conftest import fmu

ALL = ["oscillator", "mrd_aas_plant", "mrd_aas_controller", "mrd_aas_delay", "mrd_aas_signal", "pyplant"]


@pytest.mark.parametrize("name", ALL)
def test_validate_fmu_reports_no_problem(name):
    assert validate_fmu(str(fmu(name))) == []


def test_oscillator_in_fmpy_follows_the_exact_solution():
    r = simulate_fmu(str(fmu("oscillator")), stop_time=3.0, output_interval=1e-3,
                     start_values={"c": 0.4, "x0": 1.0})
    k = (2 * math.pi) ** 2
    sigma = 0.2
    wd = math.sqrt(k - sigma ** 2)
    t = r["time"]
    exact = np.exp(-sigma * t) * (np.cos(wd * t) + sigma / wd * np.sin(wd * t))
    assert np.max(np.abs(r["x"] - exact)) < 1e-12
    assert r["steps"][-1] == 3000


def test_plant_rests_in_equilibrium_on_a_flat_road_in_fmpy():
    r = simulate_fmu(str(fmu("mrd_aas_plant")), stop_time=2.0, output_interval=1e-3,
                     start_values={"road_class": "flat", "m_s": 300.0})
    # Static equilibrium at 300 kg: p = p_atm + m_s g / A_as = 1.0133 + 300*9.807/0.0072/1e5 bar.
    p_static = 1.0133 + 300 * 9.807 / 0.0072 / 1e5
    assert np.max(np.abs(r["p"] - p_static)) < 1e-9
    assert np.max(np.abs(r["z_s"])) < 1e-9


def test_plant_on_class_b_road_moves_and_stays_physical():
    r = simulate_fmu(str(fmu("mrd_aas_plant")), stop_time=2.0, output_interval=1e-3)
    assert np.std(r["z_r"]) > 1e-4
    assert np.all(np.isfinite(r["z_s"]))
    assert np.all(r["p"] > 4.0) and np.all(r["p"] < 7.0)


@pytest.mark.parametrize("gains", ["paper", "tuned"])
def test_controller_at_rest_on_the_setpoint_commands_nothing(gains):
    # Body exactly at the setpoint, at rest, at the static pressure of 300 kg: the static
    # balance start estimates 300 kg and the law asks for almost no air. Almost: the
    # trained network's residual at rest (F_delta_hat = -0.27 N, not 0) is a force the
    # law corrects, with a deflation duty of about 0.3 % (paper preset); a wrong mass or
    # sign would open a valve by tens of percent. The tuned preset (the default) reads
    # a_s = 0 here, which is right at rest: no fallback. Its faster gains answer the same
    # residual with a start transient instead (1.0 % inflation in the first step, decaying
    # to 0 within 0.1 s), so the bound is on the valve-open time over the run (1 % of it,
    # what a held 1 % duty would give) and on the duties once the start is over.
    p_static = 1.0133 + 300 * 9.807 / 0.0072 / 1e5
    r = simulate_fmu(str(fmu("mrd_aas_controller")), stop_time=1.0, output_interval=1e-3,
                     start_values={"x3": p_static, "gains": gains})
    assert abs(r["m_s_hat"][-1] - 300.0) < 0.5
    assert abs(r["F_delta_hat"][-1]) < 1.0
    open_time = 1e-3 * (np.sum(r["duty_inflate"]) + np.sum(r["duty_deflate"]))
    assert open_time < 0.01, open_time
    settled = r["time"] >= 0.1
    assert np.max(r["duty_inflate"][settled]) < 0.005 and np.max(r["duty_deflate"][settled]) < 0.005
    assert np.all((r["duty_inflate"] == 0) | (r["duty_deflate"] == 0))


def test_signal_fmu_in_fmpy_gives_its_tables_and_expressions():
    """The signal FMU's outputs at the communication points are its signals there: a ramp
    table, a step table, an expression of t, the default 0."""
    r = simulate_fmu(str(fmu("mrd_aas_signal")), stop_time=2.0, step_size=1e-3, output_interval=1e-3,
                     start_values={"signal1": "linear: 0 0; 1 2", "signal2": "step: 0 0; 0.5 1",
                                   "signal3": "0.018*math::cos(0.01*t) + tau3"})
    t = r["time"]
    assert len(t) == 2001 and t[-1] == 2.0
    assert np.max(np.abs(r["y1"] - np.minimum(2 * t, 2.0))) < 1e-12
    assert np.array_equal(r["y2"], np.where(np.arange(2001) >= 500, 1.0, 0.0))
    tau3 = 0.030 + 0.005 * np.cos(np.pi * t) * np.sin(0.5 * np.pi * t)
    assert np.max(np.abs(r["y3"] - (0.018 * np.cos(0.01 * t) + tau3))) < 1e-15
    assert np.all(r["y4"] == 0.0)
