"""The scenario file resolved against its FMUs: field checks, the variables and
connections, delay lines and signals, the exchange lists (`ScenarioBuild`, the first half
of `master.Simulation`)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from fmpy.fmi2 import fmi2Boolean, fmi2Integer, fmi2Real, fmi2String

from .errors import ScenarioError
from .expr import ExprError, TimeExpr
from .signals import DelayLine, Signal, seconds_to_steps
from .units import Unit, Var, _Arrays

_TOP_KEYS = {"description", "fmus", "start_time", "stop_time", "step", "coupling",
             "connections", "signals", "record", "metrics"}
_FMU_KEYS = {"name", "path", "parameters", "start"}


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


class ScenarioBuild:
    """Reads and checks the scenario and builds the exchange; `Simulation` runs it."""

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
        """-> (steps | None, expr | None, max_steps, description, mode)"""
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
            return None, e, seconds_to_steps(x, self.h), e.text, "exact"
        if isinstance(d, str):
            e = expr_of(d)
            return None, e, seconds_to_steps(sample_max(e), self.h), e.text, "exact"
        if isinstance(d, dict):
            for k in d:
                if k not in ("steps", "expr", "max_delay", "mode"):
                    raise self.field_error(fieldname, f"unknown key \"{k}\" (expected \"steps\", or \"expr\" with optional \"max_delay\" and \"mode\")")
            if "steps" in d and "expr" not in d:
                if "max_delay" in d:
                    raise self.field_error(fieldname, "\"max_delay\" goes with \"expr\", not \"steps\"")
                if "mode" in d:
                    raise self.field_error(fieldname, "\"mode\" goes with \"expr\", not \"steps\" (a constant delay is causal in either mode)")
                n = d["steps"]
                if isinstance(n, bool) or not isinstance(n, int) or n < 0:
                    raise self.field_error(fieldname, f"\"steps\" must be a whole number >= 0, got {json.dumps(n)}")
                return n, None, float(n), f"{n} steps", "exact"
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
                mode = d.get("mode", "exact")
                if mode not in DelayLine.MODES:
                    raise self.field_error(f"{fieldname}.mode", f"unknown variant {json.dumps(mode)}, expected `exact` or `causal`")
                desc = e.text if mode == "exact" else f"{e.text} ({mode})"
                return None, e, seconds_to_steps(max_s, self.h), desc, mode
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
                    steps, e, max_steps, desc, mode = self._parse_delay(f"connections[{ci}].delay", d, self.n_steps)
                    line = Line(DelayLine(max_steps, mode), steps, e, si, slot,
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
