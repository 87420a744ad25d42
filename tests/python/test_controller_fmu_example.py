"""The worked fmpy example of docs/controller-fmu.md (docs/examples/controller_fmpy.py):
it equals `harness run` on the same setup, the height reaches the setpoint, the
network_file parameter selects the shipped networks, and a bad one is refused naming the
file."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import REPO, fmu, harness_binary

sys.path.insert(0, str(REPO / "docs" / "examples"))
import controller_fmpy as example  # noqa: E402

STOP = 2.0


def read_csv(path: Path) -> dict:
    with open(path) as f:
        rows = [line for line in f if not line.startswith("#")]
    r = csv.reader(rows)
    head = next(r)
    data = np.array([[float(x) for x in row] for row in r])
    return {h: data[:, i] for i, h in enumerate(head)}


def harness_run(tmp_path: Path, network_file=None) -> tuple[dict, dict]:
    params = {"law": "adaptive", "tau_k": 0.0}
    if network_file:
        params["network_file"] = network_file
    scenario = {
        "description": "docs/examples/controller_fmpy.py as a scenario",
        "fmus": [
            {"name": "plant", "path": str(fmu("mrd_aas_plant")),
             "parameters": {"road_class": "flat", "init_mode": "static_equilibrium"}},
            {"name": "controller", "path": str(fmu("mrd_aas_controller")), "parameters": params},
        ],
        "start_time": 0.0, "stop_time": STOP, "step": 0.001,
        "coupling": {"scheme": "gauss-seidel", "order": ["controller", "plant"]},
        "connections": [{"from": f"plant.{y}", "to": f"controller.{x}"}
                        for x, y in example.WIRING["ride_height"].items()]
        + [{"from": f"controller.{y}", "to": f"plant.{x}"} for x, y in example.COMMANDS.items()],
        "signals": [{"to": "plant.m_s", "value": 300.0},
                    {"to": "controller.height_setpoint", "value": 0.05}],
    }
    path = tmp_path / "example.json"
    path.write_text(json.dumps(scenario))
    out = tmp_path / "run"
    p = subprocess.run([str(harness_binary()), "run", str(path), "--out", str(out)],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return read_csv(out / "plant.csv"), read_csv(out / "controller.csv")


@pytest.mark.parametrize("network_file", [None, "network_wide.json"])
def test_the_example_equals_harness_run(tmp_path, network_file):
    r = example.run(controller_fmu=fmu("mrd_aas_controller"), plant_fmu=fmu("mrd_aas_plant"),
                    stop_time=STOP, network_file=network_file)
    plant, ctrl = harness_run(tmp_path, network_file)
    n = len(r["time"])
    # Plant outputs at t_k: the same rows. The example records the controller's outputs
    # after its step from t_k; the harness's row t_k holds them before it (row k + 1).
    for v in example.RECORD["plant"]:
        assert np.array_equal(r[f"plant.{v}"], plant[v][:n]), v
    for v in example.RECORD["controller"]:
        assert np.array_equal(r[f"controller.{v}"], ctrl[v][1:n + 1]), v


def test_the_example_reaches_the_setpoint_and_the_networks_differ():
    runs = {nf: example.run(controller_fmu=fmu("mrd_aas_controller"), plant_fmu=fmu("mrd_aas_plant"),
                            stop_time=8.0, network_file=nf)
            for nf in [None, "rbf_network.json", "network_wide.json"]}
    for nf, r in runs.items():
        assert abs(r["plant.delta"][-1] - 0.05) < 1e-3, nf
        assert abs(r["plant.delta"][-1] - r["controller.x_d"][-1]) < 1e-3, nf
        assert abs(r["controller.m_s_hat"][-1] - 300.0) < 5.0, nf
        assert np.all((r["controller.duty_inflate"] == 0) | (r["controller.duty_deflate"] == 0))
    # The explicit default is the default; the wide network is another network.
    assert np.array_equal(runs[None]["controller.F_delta_hat"], runs["rbf_network.json"]["controller.F_delta_hat"])
    assert not np.array_equal(runs[None]["controller.F_delta_hat"], runs["network_wide.json"]["controller.F_delta_hat"])


def test_a_missing_network_file_raises_naming_it(capsys):
    with pytest.raises(RuntimeError, match="network_file = 'no_such_network.json'"):
        example.run(controller_fmu=fmu("mrd_aas_controller"), plant_fmu=fmu("mrd_aas_plant"),
                    stop_time=0.01, network_file="no_such_network.json")
    # fmpy's logger printed the FMU's fmi2Error line: the file and the problem.
    log = capsys.readouterr().out
    assert "resources/no_such_network.json" in log and "cannot read the network file" in log


def test_the_example_runs_as_a_script():
    p = subprocess.run([sys.executable, str(REPO / "docs/examples/controller_fmpy.py"),
                        "--stop-time", "1", "--network-file", "network_wide.json"],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "height" in p.stdout and "m_s_hat" in p.stdout


# ------------------------------------------- the libcosim and ecos examples (SSP package)

sys.path.insert(0, str(REPO / "docs" / "examples"))
import controller_ecos  # noqa: E402
import controller_libcosim  # noqa: E402

SSP_STOP = 5.0


@pytest.fixture(scope="module")
def fig6a_package(tmp_path_factory):
    """fig6a_tau3_flat exported, and `harness run` of it in Jacobi coupling."""
    for name in ("mrd_aas_plant", "mrd_aas_controller", "mrd_aas_delay", "mrd_aas_signal"):
        fmu(name)
    d = tmp_path_factory.mktemp("example_ssp")
    ssp = d / "fig6a.ssp"
    for args in (["ssp", "export", REPO / "scenarios" / "fig6a_tau3_flat.json", ssp],
                 ["run", ssp, "--coupling", "jacobi", "--stop-time", str(SSP_STOP), "--out", d / "run", "-q"]):
        p = subprocess.run([str(harness_binary()), *map(str, args)], capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
    return ssp, read_csv(d / "run" / "plant.csv"), read_csv(d / "run" / "controller.csv")


@pytest.mark.parametrize("example", [controller_libcosim, controller_ecos], ids=["libcosim", "ecos"])
def test_ssp_example_equals_the_harness_in_jacobi(fig6a_package, example):
    ssp, plant, controller = fig6a_package
    r = example.run(str(ssp), SSP_STOP)
    n = round(SSP_STOP / 0.001)
    for key, values in r.items():
        comp, var = key.split(".")
        ref = (plant if comp == "plant" else controller)[var][1:]
        assert len(values) == n == len(ref)
        assert np.array_equal(np.array(values), ref), f"{example.__name__}: {key} differs"
    # The example shows the controller at work: it raises the car towards +50 mm.
    assert max(r["plant.delta"]) > 0.02
    assert max(r["controller.duty_inflate"]) > 0
