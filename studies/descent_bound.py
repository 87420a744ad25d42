#!/usr/bin/env python3
"""How small the error after a setpoint step down can be for a law that does not run ahead
of its reference (issue 13, docs/control.md section 9: the flat Table 3 15-20 s window).

The deflating valve lowers the body at most at v_max (the body's own fall rate while the
valve is at full duty, read from the run). Where the shaped reference x_d falls faster than
that, every law lags; the lag can close only at v_max - |x_d'|. A law that is on or above x_d
when the valve saturates (it does not lower the body ahead of x_d in advance) has, by
comparison, e1(t) >= b(t) with

    b' = max(|x_d'| - v_max, -b / dt_close),  b >= 0,  b = 0 before the descent,

where the second term lets b close as fast as the rate allows (the body falls at v_max
until it meets x_d). So the RMSE of b over a window is a lower bound for every such law on
this trajectory. The caveat is that v_max is taken from the run's own trajectory. Away
from the run's heights the valve's limit differs a little.

    python3 studies/descent_bound.py --run DIR [--start 13] [--windows 13,15 15,20]

DIR is a `harness run --out` directory of a Table 3 case (controller.csv with x_d,
x_d_dot, duty_deflate; plant.csv with delta, delta_dot). To make one at the tuned preset:
`python3 studies/held_out.py --out D --only tuning --match table3_adaptive_flat` writes
D/table3_adaptive_flat__tuned/.
"""
import argparse
import csv
import math
import os
import sys


def read(run):
    with open(os.path.join(run, "controller.csv")) as f:
        c = list(csv.DictReader(f))
    with open(os.path.join(run, "plant.csv")) as f:
        p = list(csv.DictReader(f))
    if len(c) != len(p):
        raise ValueError(f"{run}: controller.csv has {len(c)} rows, plant.csv {len(p)}")
    col = lambda rows, k: [float(r[k]) for r in rows]
    return dict(
        t=col(c, "time"),
        x_d=col(c, "x_d"),
        x_d_dot=col(c, "x_d_dot"),
        duty=col(c, "duty_deflate"),
        delta=col(p, "delta"),
        delta_dot=col(p, "delta_dot"),
    )


def fall_rate_limit(t, duty, delta_dot, start, full=0.999):
    """v_max(i) in m/s: the body's fall rate where the deflating valve is at full duty after
    `start`; before the first such sample the largest of them, after the last the last one.
    None if the valve never saturates (then nothing limits the law)."""
    idx = [i for i in range(len(t)) if t[i] >= start and duty[i] >= full]
    if not idx:
        return None
    first, last = idx[0], idx[-1]
    peak = max(-delta_dot[i] for i in idx)
    end = -delta_dot[last]

    def v(i):
        if i < first:
            return peak
        if i <= last:
            return max(-delta_dot[i], 0.0)
        return end

    return v


def lag_bound(t, x_d, v_max, start):
    """b(t) of the module's doc (m), 0 before `start`: the least height error above x_d that
    a body falling at most at v_max(i) and starting on x_d can have."""
    n = len(t)
    b = [0.0] * n
    i0 = next(i for i in range(n) if t[i] >= start)
    z = x_d[i0]
    for i in range(i0 + 1, n):
        dt = t[i] - t[i - 1]
        # The body follows x_d where it can, falls at v_max where x_d is faster.
        z = max(x_d[i], z - v_max(i) * dt)
        b[i] = z - x_d[i]
    return b


def rmse(t, e, a, b):
    s = [e[i] ** 2 for i in range(len(t)) if a <= t[i] < b]
    return math.sqrt(sum(s) / len(s))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", required=True, help="a harness run --out directory")
    ap.add_argument("--start", type=float, default=13.0, help="time of the step down (s)")
    ap.add_argument("--windows", nargs="+", default=["13,15", "15,20"], help="A,B windows (s)")
    a = ap.parse_args()
    r = read(a.run)
    t = r["t"]
    v = fall_rate_limit(t, r["duty"], r["delta_dot"], a.start)
    if v is None:
        print(f"{a.run}: the deflating valve never reaches full duty after {a.start} s: no bound")
        return 1
    b = lag_bound(t, r["x_d"], v, a.start)
    e = [r["delta"][i] - r["x_d"][i] for i in range(len(t))]
    sat = [i for i in range(len(t)) if t[i] >= a.start and r["duty"][i] >= 0.999]
    rates = [-r["delta_dot"][i] for i in sat]
    print(f"full deflating duty {t[sat[0]]:.3f}-{t[sat[-1]]:.3f} s, body fall rate there "
          f"{min(rates) * 1e3:.2f}-{max(rates) * 1e3:.2f} mm/s, reference fastest "
          f"{-min(r['x_d_dot']) * 1e3:.2f} mm/s")
    print(f"bound: largest lag {max(b) * 1e3:.3f} mm at {t[b.index(max(b))]:.3f} s")
    for w in a.windows:
        lo, hi = (float(x) for x in w.split(","))
        print(f"window {lo:g}-{hi:g} s: RMSE bound {rmse(t, b, lo, hi) * 1e3:.4f} mm, "
              f"this run {rmse(t, e, lo, hi) * 1e3:.4f} mm")
    return 0


if __name__ == "__main__":
    sys.exit(main())
