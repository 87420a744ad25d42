"""pythonfmu adapter: the plant of plant.md as an FMI 2.0 co-simulation slave `pyplant`.

pythonfmu turns any Python exception into fmi2Fatal and destroys the Python instance, so
nothing here may raise.  Consequences (pythonfmu gives no other way):
- a setter that gets a bad value logs it with status fmi2Error, keeps the last good value,
  and the next fmi2DoStep returns fmi2Discard until a good value is set; the setter itself
  returns fmi2OK.  A clamped duty is logged with status fmi2Warning.
- a failing step returns fmi2Discard (fmi2LastSuccessfulTime = the step's start), with the
  plant's state rolled back to the start of the step.

The module name is unique (`pyplant_fmu`) because every pythonfmu FMU loaded into one process
shares one interpreter and hence one sys.modules.
"""

import math
import traceback

from pythonfmu import Fmi2Slave
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Causality, Fmi2Initial, Fmi2Status, Fmi2Variability
from pythonfmu.variables import Integer, Real, String

from pyplant.interface import (
    CALCULATED,
    DEFAULT_INPUTS,
    DEFAULT_PARAMETERS,
    INPUT,
    OUTPUT_NAMES,
    PARAMETER,
    VARIABLES,
)
from pyplant.plant import (
    Plant,
    PlantError,
    STEP_REL_TOL,
    check_input,
    check_parameter,
    effective_h_int,
)

MODEL_IDENTIFIER = "pyplant"

_TYPES = {"Real": Real, "Integer": Integer, "String": String}


class PyPlant(Fmi2Slave):
    author = "MRD-AAS project"
    description = (
        "Quarter vehicle with active air spring and MR damper (plant.md), an independent "
        "Python implementation for cross-checking the Rust plant"
    )
    version = "0.1.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.modelName = MODEL_IDENTIFIER
        self.default_experiment = DefaultExperiment(start_time=0.0, stop_time=20.0, step_size=1e-3)
        self._inputs = dict(DEFAULT_INPUTS)
        self._params = dict(DEFAULT_PARAMETERS)
        self._outputs = {name: 0.0 for name in OUTPUT_NAMES}
        self._rejected = {}  # variable name -> why its last value was refused
        self._plant = None
        self._failed = None  # why initialization failed, if it did
        self._mode = "instantiated"
        self._t_start = 0.0
        self._init_outputs_stale = True
        for var in VARIABLES:
            self.register_variable(self._scalar_variable(var), nested=False)

    # ------------------------------------------------------------------ variables
    def _scalar_variable(self, var):
        cls = _TYPES[var.type]
        name = var.name
        if var.causality == INPUT:
            kw = dict(causality=Fmi2Causality.input, variability=Fmi2Variability.continuous)
            getter = lambda: self._inputs[name]  # noqa: E731
            setter = lambda value: self._set_input(name, value)  # noqa: E731
        elif var.causality == PARAMETER:
            kw = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                      initial=Fmi2Initial.exact)
            getter = lambda: self._params[name]  # noqa: E731
            setter = lambda value: self._set_parameter(name, value)  # noqa: E731
        elif var.causality == CALCULATED:
            kw = dict(causality=Fmi2Causality.calculatedParameter,
                      variability=Fmi2Variability.fixed, initial=Fmi2Initial.calculated)
            getter = lambda: self._calculated(name)  # noqa: E731
            setter = lambda value: self.log(  # noqa: E731
                f"calculated parameter {name} cannot be set (ignoring {value!r})",
                Fmi2Status.error)
        else:
            kw = dict(causality=Fmi2Causality.output, variability=Fmi2Variability.continuous)
            getter = lambda: self._get_output(name)  # noqa: E731
            setter = lambda value: self.log(  # noqa: E731
                f"output {name} cannot be set (ignoring {value!r})", Fmi2Status.error)
        return cls(name, description=var.description, getter=getter, setter=setter, **kw)

    # pythonfmu's own get_*/set_* raise on an unknown value reference or a wrong type, and
    # any exception is fatal there: these wrappers log instead.
    def _safe_set(self, kind, setter, vrs, values):
        for vr, value in zip(vrs, values):
            try:
                setter([vr], [value])
            except Exception as e:
                self.log(f"fmi2Set{kind}: value reference {vr}: {e}", Fmi2Status.error)

    def _safe_get(self, kind, getter, vrs, fallback):
        out = []
        for vr in vrs:
            try:
                out.extend(getter([vr]))
            except Exception as e:
                self.log(f"fmi2Get{kind}: value reference {vr}: {e}", Fmi2Status.error)
                out.append(fallback)
        return out

    def set_real(self, vrs, values):
        self._safe_set("Real", super().set_real, vrs, values)

    def set_integer(self, vrs, values):
        self._safe_set("Integer", super().set_integer, vrs, values)

    def set_boolean(self, vrs, values):
        self._safe_set("Boolean", super().set_boolean, vrs, values)

    def set_string(self, vrs, values):
        self._safe_set("String", super().set_string, vrs, values)

    def get_real(self, vrs):
        return self._safe_get("Real", super().get_real, vrs, float("nan"))

    def get_integer(self, vrs):
        return self._safe_get("Integer", super().get_integer, vrs, 0)

    def get_boolean(self, vrs):
        return self._safe_get("Boolean", super().get_boolean, vrs, False)

    def get_string(self, vrs):
        return self._safe_get("String", super().get_string, vrs, "")

    def _reject(self, name, message):
        self._rejected[name] = message
        self.log(message, Fmi2Status.error)

    def _set_input(self, name, value):
        try:
            value, warning = check_input(name, value)
        except Exception as e:
            self._reject(name, f"{e}; keeping {name} = {self._inputs[name]!r}")
            return
        if warning:
            self.log(warning, Fmi2Status.warning)
        self._inputs[name] = value
        self._rejected.pop(name, None)
        self._init_outputs_stale = True

    def _set_parameter(self, name, value):
        if self._mode == "stepping":
            self.log(f"parameter {name} is fixed: ignoring {name} = {value!r} after "
                     "initialization", Fmi2Status.error)
            return
        try:
            self._params[name] = check_parameter(name, value)
        except Exception as e:
            self._reject(name, f"{e}; keeping {name} = {self._params[name]!r}")
            return
        self._rejected.pop(name, None)
        self._init_outputs_stale = True

    def _calculated(self, name):
        if name == "h_int_effective":
            return effective_h_int(self._params["damper_model"], self._params["h_int"])
        raise KeyError(name)

    def _get_output(self, name):
        # In initialization mode the outputs are the initial state of the current settings.
        if self._mode == "initialization" and self._init_outputs_stale:
            self._init_outputs_stale = False
            try:
                plant, _ = self._make_plant()
                if plant is not None:
                    self._outputs = plant.outputs()
            except Exception as e:
                self.log(f"initial outputs: {e}", Fmi2Status.error)
        return self._outputs[name]

    # ------------------------------------------------------------------ life cycle
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        # pythonfmu 0.7 passes only the start time.
        self._t_start = float(start_time)

    def enter_initialization_mode(self):
        self._mode = "initialization"
        self._init_outputs_stale = True

    def _make_plant(self):
        if self._rejected:
            return None, "refused value(s): " + "; ".join(self._rejected.values())
        try:
            plant = Plant(self._params, t_start=self._t_start)
            plant.initialize(self._inputs)
        except PlantError as e:
            return None, str(e)
        except Exception as e:
            return None, f"internal error: {e!r}"
        return plant, None

    def exit_initialization_mode(self):
        try:
            plant, failed = self._make_plant()
            if plant is None:
                self._failed = f"initialization failed: {failed}"
                self.log(self._failed, Fmi2Status.error)
            else:
                self._plant = plant
                self._failed = None
                self._outputs = plant.outputs()
                for note in plant.notes:
                    self.log(note, Fmi2Status.ok)
        except Exception:  # never let an exception reach pythonfmu (it would be fatal)
            self._failed = "initialization failed: " + traceback.format_exc()
            self.log(self._failed, Fmi2Status.error)
        self._mode = "stepping"

    def do_step(self, current_time, step_size):
        try:
            return self._do_step(current_time, step_size)
        except Exception:
            self.log("internal error in do_step: " + traceback.format_exc(), Fmi2Status.error)
            return False

    def _do_step(self, current_time, step_size):
        if self._mode != "stepping":
            self.log("fmi2DoStep called before fmi2ExitInitializationMode", Fmi2Status.error)
            return False
        if self._failed:
            self.log(self._failed, Fmi2Status.error)
            return False
        if self._rejected:
            self.log("step refused at t = %r s: %s" % (current_time, "; ".join(self._rejected.values())),
                     Fmi2Status.error)
            return False
        plant = self._plant
        t_fmu = plant.time
        tol = STEP_REL_TOL * max(abs(t_fmu), abs(current_time), abs(step_size))
        if not math.isfinite(current_time) or abs(current_time - t_fmu) > tol:
            self.log(f"communication point {current_time!r} s does not match the FMU time "
                     f"{t_fmu!r} s", Fmi2Status.error)
            return False
        try:
            plant.do_step(step_size, self._inputs)
        except PlantError as e:
            self.log(f"step from t = {t_fmu!r} s, h = {step_size!r} s failed: {e}",
                     Fmi2Status.error)
            return False
        self._outputs = plant.outputs()
        return True

    def terminate(self):
        pass
