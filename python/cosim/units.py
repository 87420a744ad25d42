"""One FMU instance through fmpy (`Unit`) and its variable table (`Var`)."""

from __future__ import annotations

import ctypes
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2ValueReference,
)

from .errors import ScenarioError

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
