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

    def __init__(self, name: str, path: Path, echo_log: bool):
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
            self.slave.instantiate(visible=False, callbacks=self.callbacks, loggingOn=False)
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
        if self._echo:
            print(f"[{self.name}] {text}", file=sys.stderr)

    def free(self) -> None:
        try:
            self.slave.freeInstance()
        except Exception:
            pass
        shutil.rmtree(self.unzipdir, ignore_errors=True)
