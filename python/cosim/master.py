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
"""

from __future__ import annotations

import ctypes
import json
import math
import shutil
import sys
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2Boolean,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Integer,
    fmi2Real,
    fmi2String,
    fmi2ValueReference,
)

from . import outdir
from .csvout import CsvFile
from .expr import ExprError, TimeExpr
from .signals import DelayExceeded, DelayLine, Signal, seconds_to_steps

EXIT_OK, EXIT_OUTPUT, EXIT_INPUT, EXIT_SIMULATION, EXIT_STRICT = 0, 1, 2, 3, 4

# `--fmu-log` levels (cosim/src/fmi2/logging.rs): what the FMUs log (the declared
# categories enabled with fmi2SetDebugLogging) and what is echoed on stderr.
LOG_LEVELS = ("off", "error", "warning", "info", "all")
ECHO_FIRST = 5  # messages echoed per FMU, then a count
_STATUS_NAME = {0: "INFO", 1: "WARN", 2: "DISCARD", 3: "ERROR", 4: "ERROR", 5: "INFO"}


def log_categories(level: str, declared: list[str]) -> list[str]:
    """The declared categories enabled at `level` (the FMI 2.0 recommended names decide)."""
    def wanted(c):
        if level == "off":
            return False
        if level == "error":
            return c in ("logStatusError", "logStatusFatal")
        if level == "warning":
            return c in ("logStatusError", "logStatusFatal", "logStatusWarning", "logStatusDiscard")
        if level == "info":
            return c not in ("logCalls", "logAll")
        return True
    return [c for c in declared if wanted(c)]


def _admits(level: str, status: int) -> bool:
    """Whether a message of this fmi2Status is echoed at `level`."""
    if level == "off":
        return False
    if level == "error":
        return status >= 3
    if level == "warning":
        return status in (1, 2, 3, 4)
    return True

_TOP_KEYS = {"description", "fmus", "start_time", "stop_time", "step", "coupling",
             "connections", "signals", "record", "metrics"}
_FMU_KEYS = {"name", "path", "parameters", "start"}


class ScenarioError(Exception):
    """Bad input (exit code 2): names the file and the field."""

    exit_code = EXIT_INPUT


class SimulationError(Exception):
    """The run stopped: a failed FMU call (exit code 3; names the FMU, the call and the
    time) or a delay or signal that cannot be evaluated (exit code 2, as the harness)."""

    def __init__(self, message: str, exit_code: int = EXIT_SIMULATION):
        super().__init__(message)
        self.exit_code = exit_code


def step_count(start: float, stop: float, h: float) -> int:
    """Number of steps from start to stop; refuses a stop time off the step grid."""
    d = (stop - start) / h
    n = math.floor(abs(d) + 0.5) * (1 if d >= 0 else -1)
    if not 1 <= n <= 1e12:
        raise ValueError(f"{stop - start} s at {h} s per step is not a usable number of steps")
    end = start + n * h
    if abs(end - stop) > 1e-9 * max(abs(stop - start), h):
        raise ValueError(
            f"stop_time {stop} is not a whole number of steps of {h} s from {start} (nearest: {end})")
    return int(n)


@dataclass
class Var:
    name: str
    vr: int
    kind: str  # Real, Integer, Boolean, String
    causality: str
    variability: str
    initial: str | None

    def settable_before_init(self) -> bool:
        return (self.variability != "constant" and self.initial in ("exact", "approx")
                and self.causality != "input")


def _default_initial(causality: str, variability: str):
    if causality in ("input", "independent"):
        return None
    if variability == "constant" or causality == "parameter":
        return "exact"
    return "calculated"


_LOGGER_WITH_ARG = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                                    ctypes.c_char_p, ctypes.c_void_p)


class _Arrays:
    """ctypes arrays of one value type for one FMU: set or get in one call."""

    def __init__(self, vrs: list[int], ctype):
        self.n = len(vrs)
        self.vrs = (fmi2ValueReference * max(self.n, 1))(*vrs)
        self.values = (ctype * max(self.n, 1))()


class Unit:
    """One FMU instance through fmpy: unpacked, instantiated, with its variable table."""

    def __init__(self, name: str, path: Path, echo_log: bool, log_level: str = "warning"):
        self.name = name
        self.path = path
        self.md = read_model_description(str(path))
        if not self.md.fmiVersion.startswith("2."):
            raise ScenarioError(f"FMU {path} declares fmiVersion=\"{self.md.fmiVersion}\"; only FMI 2.0 is supported")
        if self.md.coSimulation is None:
            raise ScenarioError(f"FMU {path} has no <CoSimulation> element")
        self.model_name = self.md.modelName
        self.vars: dict[str, Var] = {}
        self.order: list[Var] = []
        for v in self.md.modelVariables:
            kind = "Integer" if v.type == "Enumeration" else v.type
            causality = v.causality or "local"
            variability = v.variability or ("continuous" if kind == "Real" else "discrete")
            initial = v.initial or _default_initial(causality, variability)
            var = Var(v.name, v.valueReference, kind, causality, variability, initial)
            self.vars[v.name] = var
            self.order.append(var)
        self.log: list[str] = []
        self._echo = echo_log
        self._level = log_level
        # fmi2Warning returns and warning messages (as summary.json of `harness run`).
        self.warnings = 0
        self.logged_warnings = 0
        self.seen = 0
        self.unzipdir = extract(str(path))
        # fmpy's addLoggerProxy formats printf messages but keeps ONE logger for the whole
        # process (a later FMU's log would call a freed callback), so this logger reads
        # the common "%s" argument itself: on linux64 (x86-64 and AArch64 SysV) the first
        # variadic pointer arrives where a sixth parameter would.
        self._log_cb = _LOGGER_WITH_ARG(self._logger)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(ctypes.cast(self._log_cb, ctypes.c_void_p).value)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:
            self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipdir,
                                   modelIdentifier=self.md.coSimulation.modelIdentifier,
                                   instanceName=name)
            logging_on = log_level != "off"
            self.slave.instantiate(visible=False, callbacks=self.callbacks, loggingOn=logging_on)
            if logging_on:
                cats = log_categories(log_level, [c.name for c in self.md.logCategories])
                self.slave.setDebugLogging(True, cats)
        except Exception as e:
            shutil.rmtree(self.unzipdir, ignore_errors=True)
            logged = "; ".join(self.log[-3:])
            raise RuntimeError(f"fmi2Instantiate (instance '{name}') failed: {e}"
                               + (f" (FMU log: {logged})" if logged else "")) from None
        self.broken = False

    def _logger(self, component, instance, status, category, message, first_arg):
        raw = message or b""
        if raw == b"%s" and first_arg:
            raw = ctypes.string_at(first_arg)
        text = raw.decode("utf-8", "replace")
        self.log.append(text)
        del self.log[:-8]
        if status == 1:
            self.logged_warnings += 1
        if self._echo and _admits(self._level, status):
            self.seen += 1
            if self.seen <= ECHO_FIRST:
                print(f"[{self.name}] {_STATUS_NAME.get(status, status)}: {text}", file=sys.stderr)

    def finish_echo(self) -> None:
        if self._echo and self.seen > ECHO_FIRST:
            print(f"[{self.name}] {self.seen - ECHO_FIRST} more FMU log messages", file=sys.stderr)

    def free(self) -> None:
        try:
            self.slave.freeInstance()
        except Exception:
            pass
        shutil.rmtree(self.unzipdir, ignore_errors=True)


@dataclass
class Line:
    delay: DelayLine
    steps: int | None  # whole steps, or None for an expression
    expr: TimeExpr | None
    sender: int
    slot: int
    label: str


@dataclass
class Io:
    """What the master exchanges with one FMU (the harness's SlaveIo)."""

    real_in_vrs: list = field(default_factory=list)
    real_in: list = field(default_factory=list)
    # ("out", sender, slot) | ("line", l) | ("signal", g)
    real_src: list = field(default_factory=list)
    int_in_vrs: list = field(default_factory=list)
    int_in: list = field(default_factory=list)
    int_src: list = field(default_factory=list)
    bool_in_vrs: list = field(default_factory=list)
    bool_in: list = field(default_factory=list)
    bool_src: list = field(default_factory=list)
    real_out_vrs: list = field(default_factory=list)
    real_out: list = field(default_factory=list)
    int_out_vrs: list = field(default_factory=list)
    int_out: list = field(default_factory=list)
    bool_out_vrs: list = field(default_factory=list)
    bool_out: list = field(default_factory=list)
    str_out_vrs: list = field(default_factory=list)
    str_out: list = field(default_factory=list)
    feeds: list = field(default_factory=list)  # (real_out slot, line)


def _split_ref(r) -> tuple[str, str] | None:
    if not isinstance(r, str) or "." not in r:
        return None
    a, b = r.split(".", 1)
    return (a, b) if a and b else None


def _nearest(name, candidates, n=3):
    import difflib

    return difflib.get_close_matches(name, list(candidates), n=n, cutoff=0.0)


def _json_value(v: Var, j):
    bad = f"{v.causality} '{v.name}' is {v.kind}; {json.dumps(j)} is not"
    if v.kind == "Real":
        if isinstance(j, bool) or not isinstance(j, (int, float)):
            raise ValueError(f"{bad} a number")
        return float(j)
    if v.kind == "Integer":
        if isinstance(j, bool) or not isinstance(j, int) or not -2**31 <= j < 2**31:
            raise ValueError(f"{bad} a whole number within 32 bits")
        return j
    if v.kind == "Boolean":
        if not isinstance(j, bool):
            raise ValueError(f"{bad} true or false")
        return j
    if not isinstance(j, str):
        raise ValueError(f"{bad} a string")
    return j


class Simulation:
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

    # --- scenario checks -------------------------------------------------------------
    def field_error(self, fieldname: str, msg: str) -> ScenarioError:
        return ScenarioError(f"{self.file}: field `{fieldname}`: {msg}")

    def _num(self, fieldname, v):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.field_error(fieldname, f"must be a finite number, got {json.dumps(v)}")
        return v

    def _check_keys(self):
        s = self.s
        if not isinstance(s, dict):
            raise ScenarioError(f"{self.file}: the scenario must be a JSON object")
        for k in s:
            if k not in _TOP_KEYS:
                raise self.field_error(k, f"unknown key \"{k}\" (expected one of {', '.join(sorted(_TOP_KEYS))})")
        for k in ("fmus", "stop_time", "step", "coupling"):
            if k not in s:
                raise self.field_error(k, "missing")
        if not isinstance(s["fmus"], list) or not s["fmus"]:
            raise self.field_error("fmus", "at least one FMU is needed")
        names = []
        for i, f in enumerate(s["fmus"]):
            if not isinstance(f, dict):
                raise self.field_error(f"fmus[{i}]", "must be an object")
            for k in f:
                if k not in _FMU_KEYS:
                    raise self.field_error(f"fmus[{i}].{k}", f"unknown key \"{k}\"")
            n = f.get("name")
            ok = (isinstance(n, str) and n and all(c.isascii() and (c.isalnum() or c == "_") for c in n)
                  and not n[0].isdigit())
            if not ok:
                raise self.field_error(f"fmus[{i}].name", f"{json.dumps(n)} is not a valid instance name (letters, digits, '_')")
            if n in names:
                raise self.field_error(f"fmus[{i}].name", f"\"{n}\" is used twice")
            names.append(n)
            if not isinstance(f.get("path"), str):
                raise self.field_error(f"fmus[{i}].path", "must be a string")
        c = s["coupling"]
        if not isinstance(c, dict) or set(c) - {"scheme", "order"}:
            raise self.field_error("coupling", "must be {\"scheme\": ..., \"order\": [...]}")
        if c.get("scheme") not in ("jacobi", "gauss-seidel"):
            raise self.field_error("coupling.scheme", f"{json.dumps(c.get('scheme'))} is not \"jacobi\" or \"gauss-seidel\"")
        order = c.get("order")
        if order is not None:
            for i, n in enumerate(order):
                if n not in names:
                    raise self.field_error(f"coupling.order[{i}]", f"\"{n}\" is not an FMU of this scenario (nearest: {', '.join(_nearest(str(n), names))})")
                if n in order[:i]:
                    raise self.field_error(f"coupling.order[{i}]", f"\"{n}\" is listed twice")
            missing = [n for n in names if n not in order]
            if missing:
                raise self.field_error("coupling.order", f"must list every FMU once; \"{missing[0]}\" is missing")
        elif c["scheme"] == "gauss-seidel" and len(names) > 1:
            raise self.field_error("coupling.order", "gauss-seidel needs an order (the FMU names, first stepped first)")
        self.scheme = c["scheme"]
        self.order = [names.index(n) for n in order] if order is not None else list(range(len(names)))

    def _load_units(self, echo_log, log_level):
        for i, f in enumerate(self.s["fmus"]):
            p = Path(f["path"])
            path = p if p.is_absolute() else self.file.parent / p
            if not path.is_file():
                raise self.field_error(f"fmus[{i}].path", f"\"{f['path']}\": FMU file {path} does not exist "
                                       "(the project's FMUs are built by `cargo run -p harness -- package`)")
            try:
                self.units.append(Unit(f["name"], path, echo_log, log_level))
            except ScenarioError:
                raise
            except Exception as e:
                raise self.field_error(f"fmus[{i}].path", f"\"{f['path']}\": cannot load: {e}") from None

    def _unit(self, fieldname, name, whole) -> int:
        for i, u in enumerate(self.units):
            if u.name == name:
                return i
        raise self.field_error(fieldname, f"\"{whole}\": no FMU named '{name}' in this scenario (nearest: {', '.join(_nearest(name, [u.name for u in self.units]))})")

    def _var_in(self, fieldname, i, name, whole) -> Var:
        u = self.units[i]
        v = u.vars.get(name)
        if v is None:
            raise self.field_error(fieldname, f"\"{whole}\": FMU '{u.name}' ({u.model_name}) has no variable '{name}'; nearest: {', '.join(_nearest(name, u.vars, 5))}")
        return v

    def _var(self, fieldname, r) -> tuple[int, Var]:
        ab = _split_ref(r)
        if ab is None:
            raise self.field_error(fieldname, f"{json.dumps(r)} is not of the form \"fmu.variable\"")
        i = self._unit(fieldname, ab[0], r)
        return i, self._var_in(fieldname, i, ab[1], r)

    # --- resolution (system.rs Simulation::build) --------------------------------------
    def _read_slot(self, i: int, v: Var) -> int:
        o = self.io[i]
        vrs, vals, zero = {
            "Real": (o.real_out_vrs, o.real_out, 0.0),
            "Integer": (o.int_out_vrs, o.int_out, 0),
            "Boolean": (o.bool_out_vrs, o.bool_out, False),
            "String": (o.str_out_vrs, o.str_out, ""),
        }[v.kind]
        if v.vr in vrs:
            return vrs.index(v.vr)
        vrs.append(v.vr)
        vals.append(zero)
        return len(vrs) - 1

    def _parse_delay(self, fieldname, d, n_steps):
        """-> (steps | None, expr | None, max_steps, description)"""
        def expr_of(text):
            try:
                return TimeExpr(text)
            except ExprError as e:
                raise self.field_error(fieldname, str(e)) from None

        def sample_max(e: TimeExpr) -> float:
            m = 0.0
            for k in range(n_steps + 1):
                t = self.t0 + k * self.h
                try:
                    tau = e.eval(t)
                except ExprError as err:
                    raise self.field_error(fieldname, str(err)) from None
                if not math.isfinite(tau) or tau < 0.0:
                    raise self.field_error(fieldname, f"\"{e.text}\" gives {tau} s at t = {t}; a delay must be finite and >= 0")
                m = max(m, tau)
            return m

        if isinstance(d, bool):
            raise self.field_error(fieldname, f"{json.dumps(d)} is not a delay")
        if isinstance(d, (int, float)):
            x = float(d)
            if not math.isfinite(x) or x < 0.0:
                raise self.field_error(fieldname, f"a delay must be >= 0 s, got {d}")
            e = expr_of(repr(x))
            return None, e, seconds_to_steps(x, self.h), e.text
        if isinstance(d, str):
            e = expr_of(d)
            return None, e, seconds_to_steps(sample_max(e), self.h), e.text
        if isinstance(d, dict):
            for k in d:
                if k not in ("steps", "expr", "max_delay"):
                    raise self.field_error(fieldname, f"unknown key \"{k}\" (expected \"steps\", or \"expr\" with optional \"max_delay\")")
            if "steps" in d and "expr" not in d:
                if "max_delay" in d:
                    raise self.field_error(fieldname, "\"max_delay\" goes with \"expr\", not \"steps\"")
                n = d["steps"]
                if isinstance(n, bool) or not isinstance(n, int) or n < 0:
                    raise self.field_error(fieldname, f"\"steps\" must be a whole number >= 0, got {json.dumps(n)}")
                return n, None, float(n), f"{n} steps"
            if "expr" in d and "steps" not in d:
                if not isinstance(d["expr"], str):
                    raise self.field_error(fieldname, f"\"expr\" must be a string, got {json.dumps(d['expr'])}")
                e = expr_of(d["expr"])
                if "max_delay" in d:
                    m = d["max_delay"]
                    if isinstance(m, bool) or not isinstance(m, (int, float)) or not (math.isfinite(m) and m >= 0):
                        raise self.field_error(fieldname, f"\"max_delay\" must be a number of seconds >= 0, got {json.dumps(m)}")
                    max_s = float(m)
                else:
                    max_s = sample_max(e)
                return None, e, seconds_to_steps(max_s, self.h), e.text
            raise self.field_error(fieldname, "give exactly one of \"steps\" and \"expr\"")
        raise self.field_error(fieldname, f"{json.dumps(d)} is not a delay: give seconds (a number), an expression of t (a string), {{\"steps\": n}} or {{\"expr\": ..., \"max_delay\": s}}")

    def _build(self):
        s = self.s
        n = len(self.units)
        rank = {i: self.order.index(i) for i in range(n)}
        self.io = [Io() for _ in range(n)]
        self.lines: list[Line] = []
        self.signals: list[Signal] = []
        self.connections_info = []
        driven: dict[tuple[int, int, str], tuple[str, int, str]] = {}

        for ci, c in enumerate(s.get("connections", [])):
            ff, ft = f"connections[{ci}].from", f"connections[{ci}].to"
            if not isinstance(c, dict) or set(c) - {"from", "to", "delay"}:
                raise self.field_error(f"connections[{ci}]", "must be {\"from\", \"to\", optional \"delay\"}")
            si, sv = self._var(ff, c.get("from"))
            di, dv = self._var(ft, c.get("to"))
            if sv.causality != "output":
                raise self.field_error(ff, f"\"{c['from']}\" has causality {sv.causality}; only outputs can be connected from")
            if dv.causality != "input":
                raise self.field_error(ft, f"\"{c['to']}\" has causality {dv.causality}; only inputs can be connected to")
            if si == di:
                raise self.field_error(ft, f"\"{c['to']}\" connects an FMU to itself")
            if sv.kind != dv.kind:
                raise self.field_error(ft, f"type mismatch: \"{c['from']}\" is {sv.kind}, \"{c['to']}\" is {dv.kind}")
            if sv.kind == "String":
                raise self.field_error(ft, "String connections are not supported")
            key = (di, dv.vr, dv.kind)
            if key in driven:
                raise self.field_error(ft, f"\"{c['to']}\" is already driven by {driven[key][2]}")
            slot = self._read_slot(si, sv)
            extra_lag = 1 if self.scheme == "jacobi" else int(rank[si] > rank[di])
            info = {"from": c["from"], "to": c["to"], "delay": None, "extra_lag_steps": extra_lag,
                    "delay_capacity_steps": None}
            d = c.get("delay")
            o = self.io[di]
            if sv.kind == "Real":
                if d is None:
                    src = ("out", si, slot)
                else:
                    steps, e, max_steps, desc = self._parse_delay(f"connections[{ci}].delay", d, self.n_steps)
                    line = Line(DelayLine(max_steps), steps, e, si, slot,
                                f"connections[{ci}] ({c['from']} -> {c['to']})")
                    self.lines.append(line)
                    info["delay"] = desc
                    info["delay_capacity_steps"] = line.delay.capacity_steps
                    self.io[si].feeds.append((slot, len(self.lines) - 1))
                    src = ("line", len(self.lines) - 1)
                o.real_in_vrs.append(dv.vr)
                o.real_in.append(0.0)
                o.real_src.append(src)
                driven[key] = ("Real", len(o.real_in) - 1, f"connections[{ci}]")
            else:
                if d is not None:
                    raise self.field_error(f"connections[{ci}].delay", f"a delay needs Real variables; \"{c['from']}\" is {sv.kind}")
                if sv.kind == "Integer":
                    o.int_in_vrs.append(dv.vr)
                    o.int_in.append(0)
                    o.int_src.append((si, slot))
                    driven[key] = ("Integer", len(o.int_in) - 1, f"connections[{ci}]")
                else:
                    o.bool_in_vrs.append(dv.vr)
                    o.bool_in.append(False)
                    o.bool_src.append((si, slot))
                    driven[key] = ("Boolean", len(o.bool_in) - 1, f"connections[{ci}]")
            self.connections_info.append(info)

        for gi, g in enumerate(s.get("signals", [])):
            fg = f"signals[{gi}]"
            if not isinstance(g, dict) or set(g) - {"to", "value", "expr", "table", "interpolation"}:
                raise self.field_error(fg, "must be {\"to\", one of \"value\"/\"expr\"/\"table\", optional \"interpolation\"}")
            di, dv = self._var(f"{fg}.to", g.get("to"))
            if dv.causality != "input" or dv.kind != "Real":
                raise self.field_error(f"{fg}.to", f"\"{g['to']}\" is {dv.kind} with causality {dv.causality}; signals drive Real inputs")
            key = (di, dv.vr, dv.kind)
            if key in driven:
                raise self.field_error(f"{fg}.to", f"\"{g['to']}\" is already driven by {driven[key][2]}")
            if sum(k in g for k in ("value", "expr", "table")) != 1:
                raise self.field_error(fg, "give exactly one of \"value\", \"expr\", \"table\"")
            if "interpolation" in g and "table" not in g:
                raise self.field_error(f"{fg}.interpolation", "only a table has an interpolation")
            try:
                if "value" in g:
                    sig = Signal(value=float(self._num(f"{fg}.value", g["value"])))
                elif "expr" in g:
                    try:
                        sig = Signal(expr=TimeExpr(g["expr"]))
                    except ExprError as e:
                        raise self.field_error(f"{fg}.expr", str(e)) from None
                else:
                    sig = Signal(table=g["table"], interpolation=g.get("interpolation", "linear"))
            except ValueError as e:
                if isinstance(e, ExprError):
                    raise
                raise self.field_error(f"{fg}.table" if "table" in g else fg, str(e)) from None
            self.signals.append(sig)
            o = self.io[di]
            o.real_in_vrs.append(dv.vr)
            o.real_in.append(0.0)
            o.real_src.append(("signal", len(self.signals) - 1))
            driven[key] = ("Real", len(o.real_in) - 1, fg)

        # Parameters and start values, in the harness's order (BTreeMap: sorted names).
        self.before_init = []
        self.init_inputs = []
        for i, f in enumerate(s["fmus"]):
            params = f.get("parameters", {})
            starts = f.get("start", {})
            for what, m in (("parameters", params), ("start", starts)):
                if not isinstance(m, dict):
                    raise self.field_error(f"fmus[{i}].{what}", "must be an object of name: value")
            for name in sorted(params):
                fld = f"fmus[{i}].parameters.{name}"
                v = self._var_in(fld, i, name, f"{f['name']}.{name}")
                if v.causality != "parameter":
                    raise self.field_error(fld, f"'{name}' of FMU '{f['name']}' has causality {v.causality}, it is not a parameter (use \"start\")")
                if not v.settable_before_init():
                    raise self.field_error(fld, f"parameter '{name}' of FMU '{f['name']}' cannot be set (constant or initial={v.initial})")
                try:
                    self.before_init.append((i, v, _json_value(v, params[name]), fld))
                except ValueError as e:
                    raise self.field_error(fld, str(e)) from None
            for name in sorted(starts):
                fld = f"fmus[{i}].start.{name}"
                v = self._var_in(fld, i, name, f"{f['name']}.{name}")
                try:
                    value = _json_value(v, starts[name])
                except ValueError as e:
                    raise self.field_error(fld, str(e)) from None
                if v.causality == "input":
                    if (i, v.vr, v.kind) in driven:
                        raise self.field_error(fld, f"input '{name}' is driven by {driven[(i, v.vr, v.kind)][2]}; its start value would be overwritten")
                    self.init_inputs.append((i, v, value, fld))
                elif v.causality == "parameter":
                    raise self.field_error(fld, f"'{name}' is a parameter; put it in \"parameters\"")
                elif v.settable_before_init():
                    self.before_init.append((i, v, value, fld))
                else:
                    raise self.field_error(fld, f"'{name}' of FMU '{f['name']}' ({v.causality}, initial={v.initial or '-'}) cannot be given a start value")

        # Recorded columns: the list, or every output of every FMU (metrics columns are
        # only for the harness's summary and do not change any value).
        wanted: list[tuple[int, Var]] = []
        seen = set()

        def want(i, v):
            if (i, v.vr, v.kind) not in seen:
                seen.add((i, v.vr, v.kind))
                wanted.append((i, v))

        record = s.get("record")
        if record is None:
            for i, u in enumerate(self.units):
                for v in u.order:
                    if v.causality == "output":
                        want(i, v)
        else:
            if not isinstance(record, list):
                raise self.field_error("record", "must be a list of \"fmu.var\" or \"fmu.*\"")
            for ri, item in enumerate(record):
                fld = f"record[{ri}]"
                if isinstance(item, str) and item.endswith(".*"):
                    i = self._unit(fld, item[:-2], item)
                    for v in self.units[i].order:
                        if v.causality == "output":
                            want(i, v)
                else:
                    want(*self._var(fld, item))
        self.columns = []  # (slave, name, kind, source) source: ("in", kind, idx) | ("out", kind, slot)
        for i, v in wanted:
            d = driven.get((i, v.vr, v.kind))
            if d is not None:
                src = ("in", d[0], d[1])
            else:
                src = ("out", v.kind, self._read_slot(i, v))
            self.columns.append((i, v.name, v.kind, src))
        attr = {("in", "Real"): "real_in", ("in", "Integer"): "int_in", ("in", "Boolean"): "bool_in",
                ("out", "Real"): "real_out", ("out", "Integer"): "int_out", ("out", "Boolean"): "bool_out",
                ("out", "String"): "str_out"}
        self.out_cols = [(c, i, attr[src[0], src[1]], src[2])
                         for c, (i, _, _, src) in enumerate(self.columns) if src[0] == "out"]
        self.in_cols = [[(c, attr[src[0], src[1]], src[2])
                         for c, (j, _, _, src) in enumerate(self.columns) if src[0] == "in" and j == i]
                        for i in range(n)]

        # Runtime form: per FMU the copy lists and the ctypes arrays.
        self.direct, self.lined, self.signaled = [], [], []
        for i, o in enumerate(self.io):
            self.direct.append([(d, src[1], src[2]) for d, src in enumerate(o.real_src) if src[0] == "out"])
            self.lined.append([(d, src[1]) for d, src in enumerate(o.real_src) if src[0] == "line"])
            # A constant signal is set in initialization mode and then stays.
            self.signaled.append([(d, src[1]) for d, src in enumerate(o.real_src)
                                  if src[0] == "signal" and not self.signals[src[1]].constant])
        self.arr = []
        for o in self.io:
            self.arr.append({
                "rin": _Arrays(o.real_in_vrs, fmi2Real), "iin": _Arrays(o.int_in_vrs, fmi2Integer),
                "bin": _Arrays(o.bool_in_vrs, fmi2Boolean), "rout": _Arrays(o.real_out_vrs, fmi2Real),
                "iout": _Arrays(o.int_out_vrs, fmi2Integer), "bout": _Arrays(o.bool_out_vrs, fmi2Boolean),
                "sout": _Arrays(o.str_out_vrs, fmi2String),
            })
        self.k = 0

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
