"""The co-simulation master of `harness run`, again, from fmpy alone.

The same algorithm as cosim/src/algorithm/mod.rs, call for call, so both masters give the
same numbers (the test compares them to 1e-9; in practice they agree bit for bit):

- Time is `t_k = t0 + k*h` from the integer step counter `k`.
- Initialization: parameters (sorted by name, as the harness's BTreeMap) and start values
  of non-inputs with initial exact/approx are set FMU by FMU; then `fmi2SetupExperiment`
  (no tolerance, the run's stop time) and `fmi2EnterInitializationMode` on every FMU;
  the inputs' start values; then, FMU by FMU in coupling order, every driven input is
  computed (a signal at t0, a connected output read from its sender now, a delayed one
  the same) and set; `fmi2ExitInitializationMode` on every FMU; every FMU's outputs are
  read; each delay line starts with its sender's output at t0.
- Step k: the row's outputs are the values read at t_k. Gauss-Seidel: FMU by FMU in
  the order, its inputs are computed, set, the FMU stepped from t_k by h and read (a later
  FMU sees what earlier ones produced at t_{k+1}). Jacobi: every FMU's inputs are
  computed from the values at t_k first, then every FMU is set, stepped and read.
- A delayed input reads its line: the sender's output at `t_s - tau(t_s)`, where t_s is
  the sender's newest communication point, linearly interpolated between communication
  points, the initial value before t0; `tau` in steps snaps to a whole number within
  1e-9 step; the ring holds `max_delay` (or the largest value the expression takes at
  the run's communication points).
- Rows: row k holds the outputs read at t_k and the inputs applied over [t_k, t_{k+1});
  the last row (t_n) repeats the inputs as they would be applied next.

Parts: `errors` (the failures and exit codes), `units` (one FMU through fmpy), `scenario`
(the file resolved into the exchange: `ScenarioBuild`), this module (initialization,
steps, rows and `run`).
"""

from __future__ import annotations

import json
import math
import shutil
import time as _time
from dataclasses import dataclass
from pathlib import Path

from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Boolean, fmi2Integer, fmi2Real, fmi2String, fmi2ValueReference

from . import outdir
from .csvout import CsvFile
from .errors import (EXIT_INPUT, EXIT_OK, EXIT_OUTPUT, EXIT_SIMULATION, EXIT_STRICT, ScenarioError,
                     SimulationError)
from .expr import ExprError
from .scenario import ScenarioBuild, step_count
from .signals import DelayExceeded, seconds_to_steps
from .units import LOG_LEVELS, Unit, Var

__all__ = ["EXIT_INPUT", "EXIT_OK", "EXIT_OUTPUT", "EXIT_SIMULATION", "EXIT_STRICT", "LOG_LEVELS", "Outcome", "ScenarioError",
           "Simulation", "SimulationError", "run"]


class Simulation(ScenarioBuild):
    """A scenario resolved against its FMUs, ready to initialize and step."""

    def __init__(self, scenario_path: Path, stop_time: float | None = None, echo_log: bool = False,
                 log_level: str = "warning"):
        if log_level not in LOG_LEVELS:
            raise ScenarioError(f"unknown FMU log level \"{log_level}\" ({', '.join(LOG_LEVELS)})")
        self.file = Path(scenario_path)
        try:
            text = self.file.read_text(encoding="utf-8")
        except OSError as e:
            raise ScenarioError(f"{self.file}: cannot read: {e}") from None
        try:
            s = json.loads(text)
        except json.JSONDecodeError as e:
            raise ScenarioError(f"{self.file}:{e.lineno}:{e.colno}: {e.msg}") from None
        self.s = s
        self._check_keys()
        self.t0 = float(self._num("start_time", s.get("start_time", 0.0)))
        self.h = float(self._num("step", s["step"]))
        self.stop_time = float(self._num("stop_time", s["stop_time"]))
        if not math.isfinite(self.h) or self.h <= 0:
            raise self.field_error("step", f"must be a positive number of seconds, got {self.h}")
        if not self.stop_time > self.t0:
            raise self.field_error("stop_time", f"must be after start_time ({self.t0}), got {self.stop_time}")
        try:
            step_count(self.t0, self.stop_time, self.h)
        except ValueError as e:
            raise self.field_error("stop_time", str(e)) from None
        if stop_time is not None:
            if not (self.t0 < stop_time <= self.stop_time):
                raise self.field_error("--stop-time", f"{stop_time} is not within the scenario's ({self.t0}, {self.stop_time}]")
            try:
                step_count(self.t0, stop_time, self.h)
            except ValueError as e:
                raise self.field_error("--stop-time", str(e)) from None
            self.stop_time = float(stop_time)
        self.n_steps = step_count(self.t0, self.stop_time, self.h)
        self.units: list[Unit] = []
        try:
            self._load_units(echo_log, log_level)
            self._build()
        except BaseException:
            self.free()
            raise

    # --- running -------------------------------------------------------------------------
    def time(self, k: int) -> float:
        return self.t0 + k * self.h

    def _fail(self, i: int, call: str, t: float, e: Exception) -> SimulationError:
        u = self.units[i]
        status = getattr(e, "status", None)
        if status in (3, 4):
            u.broken = True
        label = {2: "fmi2Discard", 3: "fmi2Error", 4: "fmi2Fatal", 5: "fmi2Pending"}.get(status, str(e))
        logged = "; ".join(u.log[-3:])
        return SimulationError(f"FMU '{u.name}' ({u.model_name}): {call} returned {label} at t = {t}"
                               + (f": {logged}" if logged else ""))

    def _call(self, i: int, name: str, t: float, *args):
        u = self.units[i]
        try:
            status = getattr(u.slave, name)(u.slave.component, *args)
        except FMICallException as e:
            raise self._fail(i, name, t, e) from None
        if status == 1:
            u.warnings += 1
        return status

    def _set_value(self, i, v: Var, value, t):
        a = (fmi2ValueReference * 1)(v.vr)
        if v.kind == "Real":
            self._call(i, "fmi2SetReal", t, a, 1, (fmi2Real * 1)(value))
        elif v.kind == "Integer":
            self._call(i, "fmi2SetInteger", t, a, 1, (fmi2Integer * 1)(value))
        elif v.kind == "Boolean":
            self._call(i, "fmi2SetBoolean", t, a, 1, (fmi2Boolean * 1)(int(value)))
        else:
            self._call(i, "fmi2SetString", t, a, 1, (fmi2String * 1)(value.encode("utf-8")))

    def _get_one(self, i, kind, vr, t):
        a = (fmi2ValueReference * 1)(vr)
        out = ((fmi2Real if kind == "Real" else fmi2Integer if kind == "Integer" else fmi2Boolean) * 1)()
        self._call(i, {"Real": "fmi2GetReal", "Integer": "fmi2GetInteger", "Boolean": "fmi2GetBoolean"}[kind], t, a, 1, out)
        return out[0] if kind != "Boolean" else bool(out[0])

    def initialize(self) -> None:
        t0 = self.t0
        for i, v, value, fld in self.before_init:
            try:
                self._set_value(i, v, value, t0)
            except SimulationError as e:
                raise ScenarioError(f"FMU '{self.units[i].name}' refused {v.name} = {value} (from {fld}): {e}") from None
        for i, u in enumerate(self.units):
            self._call(i, "fmi2SetupExperiment", t0, 0, 0.0, t0, 1, self.stop_time)
        for i in range(len(self.units)):
            self._call(i, "fmi2EnterInitializationMode", t0)
        for i, v, value, fld in self.init_inputs:
            try:
                self._set_value(i, v, value, t0)
            except SimulationError as e:
                raise ScenarioError(f"FMU '{self.units[i].name}' refused start value {v.name} = {value} (from {fld}): {e}") from None
        # Driven inputs in coupling order, from the senders' values in initialization mode;
        # delayed connections start from the same value (the history before t0).
        for i in self.order:
            o = self.io[i]
            for n, src in enumerate(o.real_src):
                if src[0] == "signal":
                    o.real_in[n] = self._eval_signal(src[1], t0)
                else:
                    sender, slot = (src[1], src[2]) if src[0] == "out" else (self.lines[src[1]].sender, self.lines[src[1]].slot)
                    o.real_in[n] = self._get_one(sender, "Real", self.io[sender].real_out_vrs[slot], t0)
            for n, (sender, slot) in enumerate(o.int_src):
                o.int_in[n] = self._get_one(sender, "Integer", self.io[sender].int_out_vrs[slot], t0)
            for n, (sender, slot) in enumerate(o.bool_src):
                o.bool_in[n] = self._get_one(sender, "Boolean", self.io[sender].bool_out_vrs[slot], t0)
            self._set_inputs(i, t0)
        for i in range(len(self.units)):
            self._call(i, "fmi2ExitInitializationMode", t0)
        for i in range(len(self.units)):
            self._read_outputs(i, t0)
        for line in self.lines:
            line.delay.reset(self.io[line.sender].real_out[line.slot])
        self.profile_cache = {}
        self.k = 0

    def _eval_signal(self, g, t):
        try:
            return self.signals[g].eval(t)
        except ExprError as e:
            raise SimulationError(f"signals[{g}] at t = {t}: {e}", EXIT_INPUT) from None

    def _read_line(self, l: int) -> float:
        line = self.lines[l]
        k = line.delay.newest
        ts = self.t0 + k * self.h
        try:
            if line.steps is not None:
                return line.delay.read_steps(line.steps)
            # Lines with the same expression share one evaluation per sender step.
            cached = self.profile_cache.get(line.expr.text)
            if cached is not None and cached[0] == k:
                steps = cached[1]
            else:
                try:
                    tau = line.expr.eval(ts)
                except ExprError as e:
                    raise SimulationError(f"{line.label} at t = {ts}: {e}", EXIT_INPUT) from None
                if not math.isfinite(tau) or tau < 0.0:
                    raise SimulationError(f"{line.label} at t = {ts}: \"{line.expr.text}\" gives {tau} s; a delay must be finite and >= 0", EXIT_INPUT)
                steps = seconds_to_steps(tau, self.h)
                self.profile_cache[line.expr.text] = (k, steps)
            return line.delay.read(steps)
        except DelayExceeded as e:
            raise SimulationError(f"{line.label} at t = {ts}: needs {e.steps} steps ({e.steps * self.h} s) of history; "
                                  f"the bound allows {e.capacity_steps} steps (declare a larger max_delay)", EXIT_INPUT) from None

    def _compute_inputs(self, i: int, t: float) -> None:
        o = self.io[i]
        rin = o.real_in
        io = self.io
        for d, sender, slot in self.direct[i]:
            rin[d] = io[sender].real_out[slot]
        for n, (sender, slot) in enumerate(o.int_src):
            o.int_in[n] = io[sender].int_out[slot]
        for n, (sender, slot) in enumerate(o.bool_src):
            o.bool_in[n] = io[sender].bool_out[slot]
        for d, l in self.lined[i]:
            rin[d] = self._read_line(l)
        for d, g in self.signaled[i]:
            rin[d] = self._eval_signal(g, t)

    def _set_inputs(self, i: int, t: float) -> None:
        a, o = self.arr[i], self.io[i]
        if a["rin"].n:
            a["rin"].values[:a["rin"].n] = o.real_in
            try:
                self._call(i, "fmi2SetReal", t, a["rin"].vrs, a["rin"].n, a["rin"].values)
            except SimulationError as e:
                # As harness run (cosim/src/error.rs): a value the scenario supplies (a
                # signal) that the FMU refuses is bad input, exit 2.
                if self.signaled[i]:
                    e.exit_code = EXIT_INPUT
                raise
        if a["iin"].n:
            a["iin"].values[:a["iin"].n] = o.int_in
            self._call(i, "fmi2SetInteger", t, a["iin"].vrs, a["iin"].n, a["iin"].values)
        if a["bin"].n:
            a["bin"].values[:a["bin"].n] = [int(b) for b in o.bool_in]
            self._call(i, "fmi2SetBoolean", t, a["bin"].vrs, a["bin"].n, a["bin"].values)

    def _read_outputs(self, i: int, t: float) -> None:
        a, o = self.arr[i], self.io[i]
        if a["rout"].n:
            self._call(i, "fmi2GetReal", t, a["rout"].vrs, a["rout"].n, a["rout"].values)
            o.real_out = a["rout"].values[:a["rout"].n]
        if a["iout"].n:
            self._call(i, "fmi2GetInteger", t, a["iout"].vrs, a["iout"].n, a["iout"].values)
            o.int_out = a["iout"].values[:a["iout"].n]
        if a["bout"].n:
            self._call(i, "fmi2GetBoolean", t, a["bout"].vrs, a["bout"].n, a["bout"].values)
            o.bool_out = [bool(b) for b in a["bout"].values[:a["bout"].n]]
        if a["sout"].n:
            self._call(i, "fmi2GetString", t, a["sout"].vrs, a["sout"].n, a["sout"].values)
            # Copied before the next call (the FMU owns the buffers).
            o.str_out = [(b or b"").decode("utf-8", "replace") for b in a["sout"].values[:a["sout"].n]]

    def _advance(self, i: int, t: float) -> None:
        self._set_inputs(i, t)
        self._call(i, "fmi2DoStep", t, t, self.h, 1)
        self._read_outputs(i, t)
        o = self.io[i]
        for slot, l in o.feeds:
            self.lines[l].delay.push(o.real_out[slot])

    def _snapshot(self, row: list, inputs_of: int | None) -> None:
        """Outputs of every FMU (inputs_of None) or the driven inputs of one FMU."""
        io = self.io
        if inputs_of is None:
            for c, i, attr, idx in self.out_cols:
                row[c] = getattr(io[i], attr)[idx]
        else:
            o = io[inputs_of]
            for c, attr, idx in self.in_cols[inputs_of]:
                row[c] = getattr(o, attr)[idx]

    def step(self, row: list) -> None:
        """One macro step from t_k to t_{k+1}; `row` gets the row at t_k."""
        t = self.time(self.k)
        self._snapshot(row, None)
        if self.scheme == "gauss-seidel":
            for i in self.order:
                self._compute_inputs(i, t)
                self._snapshot(row, i)
                self._advance(i, t)
        else:
            for i in self.order:
                self._compute_inputs(i, t)
                self._snapshot(row, i)
            for i in self.order:
                self._advance(i, t)
        self.k += 1

    def final_row(self, row: list) -> None:
        t = self.time(self.k)
        self._snapshot(row, None)
        for i in self.order:
            self._compute_inputs(i, t)
            self._snapshot(row, i)

    def terminate(self) -> list[str]:
        errs = []
        for i, u in enumerate(self.units):
            if u.broken:
                continue
            try:
                if u.slave.fmi2Terminate(u.slave.component) == 1:
                    u.warnings += 1
            except FMICallException as e:
                errs.append(f"FMU '{u.name}': fmi2Terminate failed: {e}")
        return errs

    def free(self) -> None:
        for u in self.units:
            u.free()
        self.units = []


@dataclass
class Outcome:
    complete: bool
    error: str | None
    exit_code: int
    steps_done: int
    n_steps: int
    last_time: float | None
    csv_files: list[Path]
    init_seconds: float
    wall_seconds: float
    warnings: int = 0
    # (name, fmi2Warning returns, warning messages) per FMU
    per_fmu: list = None


def run(scenario: Path, out_dir: Path, stop_time: float | None = None, quiet: bool = True,
        fmu_log: str = "warning", strict: bool = False) -> Outcome:
    """Run `scenario` with fmpy and write `out_dir/<fmu>.csv` and `summary.json`.
    Bad input raises ScenarioError; a failed FMU call ends the run with the rows so far
    written and `complete` false. `strict`: a completed run with any FMU warning
    (fmi2Warning returned or a warning message logged) is exit 4."""
    final_dir = Path(out_dir)
    # A folder the run may not replace is refused before any FMU is loaded.
    outdir.check_replaceable(final_dir)
    sim = Simulation(scenario, stop_time=stop_time, echo_log=not quiet, log_level=fmu_log)
    # Written beside --out, moved in place as a whole once there is a row (as harness run).
    out_dir = outdir.staging_dir(final_dir, "partial")
    shutil.rmtree(out_dir, ignore_errors=True)
    try:
        out_dir.mkdir(parents=True)
        files = []
        for i, u in enumerate(sim.units):
            cols = [(name, kind) for (j, name, kind, _) in sim.columns if j == i]
            if cols:
                files.append((i, [c for c, col in enumerate(sim.columns) if col[0] == i], CsvFile(out_dir, u.name, cols)))
        row = [0.0 if kind == "Real" else 0 if kind == "Integer" else False if kind == "Boolean" else ""
               for (_, _, kind, _) in sim.columns]

        def emit(t):
            for _, idx, f in files:
                f.write_row(t, [row[c] for c in idx])

        error = None
        last_time = None
        started = _time.perf_counter()
        try:
            sim.initialize()
        except (SimulationError, ScenarioError) as e:
            error = e
        init_seconds = _time.perf_counter() - started
        started = _time.perf_counter()
        if error is None:
            try:
                for k in range(sim.n_steps):
                    sim.step(row)
                    last_time = sim.time(k)
                    emit(last_time)
                sim.final_row(row)
                last_time = sim.time(sim.n_steps)
                emit(last_time)
            except SimulationError as e:
                error = e
        wall = _time.perf_counter() - started
        terminate_errors = sim.terminate()
        for u in sim.units:
            u.finish_echo()
        for _, _, f in files:
            f.close()
        warnings = sum(u.warnings + u.logged_warnings for u in sim.units)
        if error is not None:
            exit_code = error.exit_code
        else:
            exit_code = EXIT_STRICT if strict and warnings > 0 else EXIT_OK
        summary = {
            "scenario": str(scenario),
            "master": "python/cosim (fmpy)",
            "description": sim.s.get("description", ""),
            "complete": error is None,
            "error": None if error is None else str(error),
            "exit_code": exit_code,
            "warnings": warnings,
            "strict": strict,
            "start_time": sim.t0,
            "stop_time": sim.stop_time,
            "step": sim.h,
            "steps_planned": sim.n_steps,
            "steps_done": sim.k,
            "last_time": last_time,
            "coupling": {"scheme": sim.scheme, "order": [sim.units[i].name for i in sim.order]},
            "connections": sim.connections_info,
            "fmus": [{"name": u.name, "model_name": u.model_name, "warnings": u.warnings,
                      "logged_warnings": u.logged_warnings} for u in sim.units],
            "files": {f.path.stem: f.path.name for _, _, f in files},
            "terminate_errors": terminate_errors,
        }
        (out_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
        outdir.write_marker(out_dir)
        if last_time is not None:
            outdir.replace_dir(out_dir, final_dir)
        return Outcome(error is None, None if error is None else str(error),
                       exit_code, sim.k, sim.n_steps, last_time,
                       [final_dir / f.path.name for _, _, f in files], init_seconds, wall,
                       warnings, [(u.name, u.warnings, u.logged_warnings) for u in sim.units])
    finally:
        sim.free()
        shutil.rmtree(out_dir, ignore_errors=True)
