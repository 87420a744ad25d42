#!/usr/bin/env python3
"""Worked example: the ride-height controller FMU driving the plant FMU in fmpy.

    .venv/bin/python docs/examples/controller_fmpy.py
    .venv/bin/python docs/examples/controller_fmpy.py --network-file network_wide.json
    .venv/bin/python docs/examples/controller_fmpy.py --wiring paper_literal --stop-time 10

Both FMUs are FMI 2.0 Co-Simulation. The loop is what `harness run` does for a scenario
with Gauss-Seidel coupling and the controller stepped first, 1 ms communication step, no
delay: at each t_k the controller samples the plant's outputs at t_k, computes its
command, and the plant applies that command from t_k to t_k+1. With your own plant, keep
the wiring and the units of `WIRING` (docs/controller-fmu.md says what each signal means).
"""

import argparse
import shutil
import sys
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

REPO = Path(__file__).resolve().parents[2]

# Controller input <- plant output. Ride-height: the suspension deflection, what a
# ride-height sensor measures (the default). Paper-literal: the body displacement and
# velocity, as the paper's x1, x2.
WIRING = {
    # a_s: the body accelerometer the default preset's mass estimator reads
    # (docs/controller-fmu.md, "Gain presets"); the plant FMU outputs it.
    "ride_height": {"x1": "delta", "x2": "delta_dot", "x3": "p", "a_s": "a_s"},
    "paper_literal": {"x1": "z_s", "x2": "v_s", "x3": "p", "a_s": "a_s"},
}
# Plant input <- controller output.
COMMANDS = {"duty_inflate": "duty_inflate", "duty_deflate": "duty_deflate",
            "damper_current": "damper_current"}
RECORD = {"plant": ["z_s", "delta", "p", "F_d"],
          "controller": ["x_d", "duty_inflate", "duty_deflate", "m_s_hat", "F_delta_hat"]}


class Unit:
    """One FMU instance with its variables by name."""

    def __init__(self, path: Path, name: str):
        self.md = read_model_description(str(path))
        self.dir = extract(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate()

    def vr(self, name):
        return self.vars[name].valueReference

    def set(self, name, value):
        kind = self.vars[name].type
        if kind == "Real":
            self.fmu.setReal([self.vr(name)], [float(value)])
        elif kind == "Integer":
            self.fmu.setInteger([self.vr(name)], [int(value)])
        elif kind == "Boolean":
            self.fmu.setBoolean([self.vr(name)], [bool(value)])
        else:
            self.fmu.setString([self.vr(name)], [str(value)])

    def get(self, names):
        return self.fmu.getReal([self.vr(n) for n in names])

    def close(self):
        try:
            self.fmu.terminate()
        except Exception:
            pass  # an instance in the error state only allows fmi2FreeInstance
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def run(controller_fmu=REPO / "target/fmu/mrd_aas_controller.fmu",
        plant_fmu=REPO / "target/fmu/mrd_aas_plant.fmu",
        stop_time=8.0, step=1e-3, setpoint=0.05, mass=300.0, wiring="ride_height",
        network_file=None, controller_parameters=None, plant_parameters=None):
    """Runs the loop and returns {"time": ..., "plant.z_s": ..., ...} as numpy arrays
    (one row per communication point t_k; controller outputs of the step from t_k)."""
    inputs_of = WIRING[wiring]
    ctrl = Unit(Path(controller_fmu), "controller")
    plant = Unit(Path(plant_fmu), "plant")
    try:
        # Parameters before initialization. network_file is read when set: a missing or
        # malformed file raises here (fmi2Error, the FMU's log names the file).
        params = {"law": "adaptive", "tau_k": 0.0, **(controller_parameters or {})}
        if network_file is not None:
            params["network_file"] = network_file
        for k, v in params.items():
            try:
                ctrl.set(k, v)
            except Exception as e:  # fmpy raises on fmi2Error; the FMU's log line says why
                raise RuntimeError(f"the controller refused {k} = {v!r} ({e}); see its log above") from None
        for k, v in {"road_class": "flat", "init_mode": "static_equilibrium",
                     **(plant_parameters or {})}.items():
            plant.set(k, v)
        for u in (ctrl, plant):
            u.fmu.setupExperiment(startTime=0.0, stopTime=stop_time)
            u.fmu.enterInitializationMode()
        # Initial inputs in coupling order (controller first, from the plant in
        # initialization mode), then the plant's load and initial command.
        ctrl.set("height_setpoint", setpoint)
        for x, y in inputs_of.items():
            ctrl.set(x, plant.get([y])[0])
        plant.set("m_s", mass)
        for u_in, y in COMMANDS.items():
            plant.set(u_in, ctrl.get([y])[0])
        for u in (ctrl, plant):
            u.fmu.exitInitializationMode()

        n = int(round(stop_time / step))
        out = {"time": np.arange(n) * step}
        out.update({f"{u}.{v}": np.empty(n) for u, vs in RECORD.items() for v in vs})
        plant_vrs = [plant.vr(v) for v in inputs_of.values()]
        ctrl_in = [ctrl.vr(v) for v in inputs_of]
        ctrl_cmd = [ctrl.vr(v) for v in COMMANDS.values()]
        plant_cmd = [plant.vr(v) for v in COMMANDS]
        for k in range(n):
            t = k * step  # integer step counter: no drift of the communication points
            ctrl.fmu.setReal(ctrl_in, plant.fmu.getReal(plant_vrs))
            ctrl.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
            plant.fmu.setReal(plant_cmd, ctrl.fmu.getReal(ctrl_cmd))
            for v, x in zip(RECORD["plant"], plant.get(RECORD["plant"])):
                out[f"plant.{v}"][k] = x
            for v, x in zip(RECORD["controller"], ctrl.get(RECORD["controller"])):
                out[f"controller.{v}"][k] = x
            plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
        return out
    finally:
        ctrl.close()
        plant.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--network-file", help="controller network_file (relative to resources/ or absolute)")
    ap.add_argument("--wiring", choices=sorted(WIRING), default="ride_height")
    ap.add_argument("--stop-time", type=float, default=8.0)
    ap.add_argument("--setpoint", type=float, default=0.05, help="height setpoint, m")
    ap.add_argument("--mass", type=float, default=300.0, help="sprung mass, kg")
    a = ap.parse_args(argv)
    r = run(stop_time=a.stop_time, setpoint=a.setpoint, mass=a.mass, wiring=a.wiring,
            network_file=a.network_file)
    x1 = r["plant.delta"] if a.wiring == "ride_height" else r["plant.z_s"]
    e = x1 - r["controller.x_d"]
    print(f"t = {r['time'][-1] + 1e-3:.3f} s: height {1e3 * x1[-1]:.2f} mm (setpoint {1e3 * a.setpoint:.1f} mm), "
          f"tracking RMSE {1e3 * np.sqrt(np.mean(e ** 2)):.3f} mm, m_s_hat {r['controller.m_s_hat'][-1]:.1f} kg "
          f"(true {a.mass} kg), max |F_delta_hat| {np.max(np.abs(r['controller.F_delta_hat'])):.1f} N")
    return 0


if __name__ == "__main__":
    sys.exit(main())
