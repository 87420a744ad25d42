"""Worked example: the paper's delayed co-simulation (controller, plant, the delay FMU,
the signal FMU) in ecos (ecospy), from an SSP package exported by the harness:

    target/release/harness ssp export scenarios/fig6a_tau3_flat.json fig6a.ssp
    .venv/bin/python docs/examples/controller_ecos.py fig6a.ssp --stop 20

ecos applies a parameter set only by name: the harness names every set "scenario".
It steps Jacobi: the results equal `harness run fig6a.ssp --coupling jacobi`
(tests/python/test_controller_fmu_example.py checks it). ecospy's libecosc.so needs
Intel TBB (Debian: libtbb12, installed by scripts/setup).
"""

import argparse
import csv

from ecospy import EcosLib, EcosSimulation

# What to record: (component, output), all Real.
RECORD = [("plant", "delta"), ("plant", "p"), ("controller", "duty_inflate"),
          ("controller", "x_d"), ("controller", "m_s_hat"), ("controller", "damper_current")]
STEP = 0.001  # the package's communication step (s)


def run(ssp: str, stop: float) -> dict:
    """{"comp.var": [value after each step]} for RECORD, `stop` seconds."""
    EcosLib.set_log_level("warn")
    sim = EcosSimulation(step_size=STEP, ssp_path=ssp)
    sim.init(parameter_set="scenario")
    out = {f"{c}.{v}": [] for c, v in RECORD}
    try:
        for _ in range(round(stop / STEP)):
            sim.step(1)
            for c, v in RECORD:
                out[f"{c}.{v}"].append(sim.get_real(f"{c}::{v}"))
    finally:
        sim.terminate()
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("ssp")
    ap.add_argument("--stop", type=float, default=20.0)
    ap.add_argument("--csv", default="ecos_fig6a.csv")
    a = ap.parse_args()
    r = run(a.ssp, a.stop)
    with open(a.csv, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time", *r])
        for k, row in enumerate(zip(*r.values()), start=1):
            w.writerow([round(k * STEP, 9), *(repr(x) for x in row)])
    print(f"{a.stop} s in ecos: delta = {r['plant.delta'][-1]:.6f} m (setpoint "
          f"{r['controller.x_d'][-1]:.3f} m), m_s_hat = {r['controller.m_s_hat'][-1]:.1f} kg; wrote {a.csv}")


if __name__ == "__main__":
    main()
