"""Print the wall time of a 20 s plant run (1 ms communication step, default h_int).

    python python/pyplant/bench.py [--fmu target/fmu/pyplant.fmu] [--damper MODEL] [--valves MODE]

Inputs: the scenario-style mass stages (300/330/360/330/300 kg, 0.5 s ramps at 4, 8, 12,
16 s), inflation 0.3 from 5 to 8 s, deflation 0.2 from 13 to 16 s, d_n = 0.018*cos(0.01 t),
class B road at 40 km/h.  Without --fmu the Plant class is stepped directly; with it the
FMU runs under fmpy.simulate_fmu.
"""

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from pyplant.plant import Plant  # noqa: E402

STOP, H = 20.0, 1e-3
_T = [0, 4, 4.5, 8, 8.5, 12, 12.5, 16, 16.5, 20]
_M = [300, 300, 330, 330, 360, 360, 330, 330, 300, 300]


def inputs_at(t):
    return {
        "m_s": float(np.interp(t, _T, _M)),
        "duty_inflate": 0.3 if 5.0 <= t < 8.0 else 0.0,
        "duty_deflate": 0.2 if 13.0 <= t < 16.0 else 0.0,
        "d_n": 0.018 * math.cos(0.01 * t),
    }


def run_plant(params):
    plant = Plant(params)
    plant.initialize(inputs_at(0.0))
    start = time.perf_counter()
    for k in range(int(round(STOP / H))):
        plant.do_step(H, inputs_at(k * H))
    return time.perf_counter() - start, plant.outputs()


def run_fmu(path, params):
    import fmpy

    t = np.arange(int(round(STOP / H)) + 1) * H
    names = ["m_s", "duty_inflate", "duty_deflate", "d_n"]
    table = np.zeros(len(t), dtype=[("time", float)] + [(n, float) for n in names])
    table["time"] = t
    for i, ti in enumerate(t):
        u = inputs_at(ti)
        for n in names:
            table[n][i] = u[n]
    start = time.perf_counter()
    res = fmpy.simulate_fmu(path, stop_time=STOP, step_size=H, output_interval=H,
                            start_values=params, input=table, output=["z_s", "p"])
    return time.perf_counter() - start, {"z_s": res["z_s"][-1], "p": res["p"][-1]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu", help="run this FMU under fmpy instead of the Plant class")
    ap.add_argument("--damper", default="smooth_hysteretic")
    ap.add_argument("--valves", default="averaged")
    args = ap.parse_args()
    params = {"damper_model": args.damper, "valve_mode": args.valves, "road_class": "B"}
    if args.fmu:
        wall, out = run_fmu(args.fmu, params)
        what = f"FMU {args.fmu} under fmpy"
    else:
        wall, out = run_plant(params)
        what = "Plant class"
    print(f"{what}: {args.damper}, {args.valves}: 20 s at 1 ms took {wall:.2f} s wall "
          f"(z_s(20) = {out['z_s']:.9g} m, p(20) = {out['p']:.9g} bar)")


if __name__ == "__main__":
    main()
