"""Worked example: the paper's delayed co-simulation (controller, plant, the delay FMU,
the signal FMU) in libcosim (libcosimpy), from an SSP package exported by the harness:

    target/release/harness ssp export scenarios/fig6a_tau3_flat.json fig6a.ssp
    .venv/bin/python docs/examples/controller_libcosim.py fig6a.ssp --stop 20

libcosim takes the step (1 ms) from the package's OSP annotation, applies each
component's parameter set, and steps Jacobi (every FMU from the others' outputs at the
start of the step): the results equal `harness run fig6a.ssp --coupling jacobi`
(tests/python/test_controller_fmu_example.py checks it).
"""

import argparse
import csv

from libcosimpy.CosimEnums import CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver

# What to record: (component, output), all Real.
RECORD = [("plant", "delta"), ("plant", "p"), ("controller", "duty_inflate"),
          ("controller", "x_d"), ("controller", "m_s_hat"), ("controller", "damper_current")]
STEP_NS = 1_000_000  # the package's 1 ms, in libcosim's nanoseconds


def run(ssp: str, stop: float) -> dict:
    """{"comp.var": [value after each step]} for RECORD, `stop` seconds."""
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(ssp)
    index = {s.name.decode(): s.index for s in ex.slave_infos()}
    refs = {(c, v.name.decode()): v.reference for c, i in index.items() for v in ex.slave_variables(i)}
    last = CosimObserver.create_last_value()
    ex.add_observer(last)
    out = {f"{c}.{v}": [] for c, v in RECORD}
    for _ in range(round(stop * 1e9 / STEP_NS)):
        assert ex.step(1), "libcosim failed a step (see its log)"
        for c, v in RECORD:
            out[f"{c}.{v}"].append(last.last_real_values(index[c], [refs[(c, v)]])[0])
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("ssp")
    ap.add_argument("--stop", type=float, default=20.0)
    ap.add_argument("--csv", default="libcosim_fig6a.csv")
    a = ap.parse_args()
    r = run(a.ssp, a.stop)
    with open(a.csv, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time", *r])
        for k, row in enumerate(zip(*r.values()), start=1):
            w.writerow([k * STEP_NS / 1e9, *(repr(x) for x in row)])
    print(f"{a.stop} s in libcosim: delta = {r['plant.delta'][-1]:.6f} m (setpoint "
          f"{r['controller.x_d'][-1]:.3f} m), m_s_hat = {r['controller.m_s_hat'][-1]:.1f} kg; wrote {a.csv}")


if __name__ == "__main__":
    main()
