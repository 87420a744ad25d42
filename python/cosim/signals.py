"""Delay lines and master-fed signals, as in cosim/src/algorithm/delay.rs and cosim/src/signal.rs."""

from __future__ import annotations

import bisect
import math

from .expr import TimeExpr

# A table breakpoint counts as reached within this time of it, so t_k = t0 + k*h that
# lands a rounding error short of a table time still switches at that step.
T_EPS = 1e-9


def rust_round(x: float) -> float:
    """f64::round: half away from zero."""
    a = abs(x)
    f = math.floor(a)
    r = f + 1.0 if a - f >= 0.5 else float(f)
    return math.copysign(r, x)


def seconds_to_steps(tau: float, h: float) -> float:
    """A delay in steps; within 1e-9 step of a whole number it is that number, so 0.010 s
    at 1 ms reads exact samples."""
    d = tau / h
    r = rust_round(d)
    return r if abs(d - r) < 1e-9 else d


class DelayExceeded(Exception):
    def __init__(self, steps: float, capacity_steps: int):
        super().__init__(f"needs {steps} steps of history; the bound allows {capacity_steps}")
        self.steps = steps
        self.capacity_steps = capacity_steps


class DelayLine:
    """A ring buffer of a sender's outputs at communication points 0..=newest, sized for
    `max_steps` steps of delay (bounded memory); the initial value before the start."""

    MODES = ("exact", "causal")

    def __init__(self, max_steps: float, mode: str = "exact"):
        self.buf = [0.0] * (int(math.ceil(max(max_steps, 0.0))) + 2)
        self.newest = 0
        self.initial = 0.0
        # "causal": the delivered position never goes back (transport-delay's line.rs).
        self.causal = mode == "causal"
        self.position = 0.0

    @property
    def capacity_steps(self) -> int:
        return len(self.buf) - 2

    def reset(self, initial: float) -> None:
        self.newest = 0
        self.initial = initial
        self.buf[0] = initial
        self.position = 0.0

    def push(self, value: float) -> None:
        self.newest += 1
        self.buf[self.newest % len(self.buf)] = value

    def read(self, steps: float) -> float:
        """The value `steps` (fractional) steps before the newest sample, linearly
        interpolated between samples (in causal mode never older than the last read)."""
        if math.isnan(steps) or steps < 0.0 or steps > self.capacity_steps + 1e-9:
            raise DelayExceeded(steps, self.capacity_steps)
        q = float(self.newest) - steps
        if self.causal and q < self.position:
            q = self.position
        self.position = q
        if q <= 0.0:
            return self.initial
        i = math.floor(q)
        frac = q - i
        n = len(self.buf)
        a = self.buf[i % n]
        if frac == 0.0:
            return a
        b = self.buf[(i + 1) % n]
        return a + (b - a) * frac

    def read_steps(self, steps: int) -> float:
        if steps > self.capacity_steps:
            raise DelayExceeded(float(steps), self.capacity_steps)
        if steps >= self.newest:
            return self.initial
        return self.buf[(self.newest - steps) % len(self.buf)]


class Signal:
    """A Real input fed by the master: a constant, an expression of t, or a table."""

    def __init__(self, value=None, expr: TimeExpr | None = None, table=None, interpolation="linear"):
        self.value = value
        self.expr = expr
        if table is not None:
            if not table:
                raise ValueError("a table needs at least one point")
            ts, vs = [], []
            for i, p in enumerate(table):
                if not (isinstance(p, list) and len(p) == 2 and all(_is_number(x) for x in p)):
                    raise ValueError(f"point {i} {p!r} is not [t, v] with two numbers")
                t, v = float(p[0]), float(p[1])
                if not (math.isfinite(t) and math.isfinite(v)):
                    raise ValueError(f"point {i} [{t}, {v}] is not finite")
                if i > 0 and t < ts[-1]:
                    raise ValueError(f"times must not decrease: point {i} has t = {t} after t = {ts[-1]}")
                ts.append(t)
                vs.append(v)
            self.t, self.v = ts, vs
        else:
            self.t = self.v = None
        if interpolation not in ("linear", "step"):
            raise ValueError(f'"{interpolation}" is not "linear" or "step"')
        self.interpolation = interpolation

    @property
    def constant(self) -> bool:
        return self.value is not None

    def eval(self, time: float) -> float:
        if self.value is not None:
            return self.value
        if self.expr is not None:
            return self.expr.eval(time)
        t, v = self.t, self.v
        # Index of the first point later than `time` (right-continuous at jumps).
        j = bisect.bisect_right(t, time + T_EPS)
        if j == 0:
            return v[0]
        if j == len(t):
            return v[-1]
        i = j - 1
        if self.interpolation == "step":
            return v[i]
        w = min(max((time - t[i]) / (t[j] - t[i]), 0.0), 1.0)
        return v[i] + (v[j] - v[i]) * w


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)
