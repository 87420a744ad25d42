"""A third-party master: plant + controller in libcosim (libcosimpy, OSP) without delay,
compared with `harness run` in the equivalent coupling.

What libcosim 0.11.2 (bundled in libcosimpy 0.0.6) does in its fixed-step algorithm
(src/cosim/algorithm/fixed_step_algorithm.cpp, slave_simulator.cpp), and the harness
scenario that matches it:

- Initialization: each slave's initial values that are not inputs are set before
  fmi2SetupExperiment (start time, no tolerance, *no* stop time) and
  fmi2EnterInitializationMode; then N = 2 iterations of (set the pending values: all
  initial values again, parameters included, then the transferred outputs; get every
  exposed variable; transfer outputs to inputs); fmi2ExitInitializationMode; get;
  transfer. The harness sets the
  parameters before initialization and the inputs in initialization mode; both end with
  the senders' values after fmi2ExitInitializationMode on the connected inputs.
- Step: every slave (in a thread pool) sets its pending inputs, steps from t_k and reads
  its outputs; then every connection is transferred. So each FMU steps with the others'
  outputs at t_k: the harness's `jacobi` (one step of lag on every connection).
- Time is an integer count of nanoseconds (1 ms = 1 000 000 ns exactly); the FMUs keep
  their own step counter, so the doubles libcosim passes as communication points
  (k*1e6/1e9) change nothing.
- Signals: libcosim has no time-table inputs; constant inputs are initial values, and the
  setpoint step at 0.5 s is an override manipulator set after step 500 (applied from the
  step starting at t = 0.5 s), which is the harness's step table [[0, 0], [0.5, 0.05]].
- Observation: a time-series observer records every Real and Integer output after
  initialization (step 0, t0) and after each step k (t_k): the rows of the harness's CSV;
  the one Boolean output (the controller's duty_saturated) is read from a last-value
  observer after every step (rows 1..n: libcosimc has no call that initializes without
  stepping).
"""

import csv
import ctypes
import json
import math
import subprocess
import time
from pathlib import Path

from conftest import harness_binary
from test_fmpy_master import REPO, need_fmus

from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType  # noqa: E402
from libcosimpy.CosimExecution import CosimExecution  # noqa: E402
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level  # noqa: E402
from libcosimpy.CosimManipulator import CosimManipulator  # noqa: E402
from libcosimpy.CosimObserver import CosimObserver  # noqa: E402
from libcosimpy.CosimSlave import CosimLocalSlave  # noqa: E402
from libcosimpy._internal import libcosimc  # noqa: E402

STEP_NS = 1_000_000
H = 0.001
TOL = 1e-9

PLANT_PARAMS = {"road_class": "B", "road_seed": 1, "v": 40.0, "init_mode": "static_equilibrium"}
CONTROLLER_PARAMS = {"law": "adaptive", "tau_k": 0.0}
CONSTANT_INPUTS = {("plant", "m_s"): 300.0, ("plant", "d_n"): 0.018}
SETPOINT = (0.5, 0.05)  # the controller's height_setpoint jumps from 0 to 0.05 m at 0.5 s
CONNECTIONS = [("plant", "delta", "controller", "x1"), ("plant", "delta_dot", "controller", "x2"),
               ("plant", "p", "controller", "x3"),
               ("controller", "duty_inflate", "plant", "duty_inflate"),
               ("controller", "duty_deflate", "plant", "duty_deflate"),
               ("controller", "damper_current", "plant", "damper_current")]


def harness_scenario(tmp: Path, stop: float, coupling=None) -> Path:
    fmu = REPO / "target" / "fmu"
    s = {
        "description": "plant + controller, no delay, Jacobi: the coupling libcosim's fixed-step algorithm uses",
        "fmus": [
            {"name": "plant", "path": str(fmu / "mrd_aas_plant.fmu"), "parameters": PLANT_PARAMS},
            {"name": "controller", "path": str(fmu / "mrd_aas_controller.fmu"), "parameters": CONTROLLER_PARAMS},
        ],
        "start_time": 0.0, "stop_time": stop, "step": H,
        "coupling": coupling or {"scheme": "jacobi", "order": ["plant", "controller"]},
        "connections": [{"from": f"{a}.{x}", "to": f"{b}.{y}"} for a, x, b, y in CONNECTIONS],
        "signals": [{"to": f"{f}.{v}", "value": x} for (f, v), x in CONSTANT_INPUTS.items()]
                   + [{"to": "controller.height_setpoint", "table": [[0, 0.0], list(SETPOINT)],
                       "interpolation": "step"}],
    }
    p = tmp / f"libcosim_{s['coupling']['scheme']}.json"
    p.write_text(json.dumps(s, indent=1))
    return p


class _Samples:
    """cosim_observer_slave_get_{real,integer}_samples, called directly (libcosimpy 0.0.6's
    wrapper drops one sample when step 0 is among them: it counts step numbers equal to 0
    as empty)."""

    def __init__(self):
        self.f = {}
        for kind, ctype in (("real", ctypes.c_double), ("integer", ctypes.c_int)):
            f = getattr(libcosimc(), f"cosim_observer_slave_get_{kind}_samples")
            f.restype = ctypes.c_int64
            f.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_uint32, ctypes.c_int64, ctypes.c_size_t,
                          ctypes.POINTER(ctype), ctypes.POINTER(ctypes.c_int64), ctypes.POINTER(ctypes.c_int64)]
            self.f[kind] = (f, ctype)

    def __call__(self, kind, observer, slave, vr, n):
        f, ctype = self.f[kind]
        values = (ctype * n)()
        steps = (ctypes.c_int64 * n)()
        times = (ctypes.c_int64 * n)()
        got = f(ctypes.cast(observer.ptr(), ctypes.c_void_p), slave, vr, 0, n, values, steps, times)
        assert got == n, f"libcosim returned {got} samples of {n}"
        return list(values), list(steps), list(times)


def observe_outputs(ex, index: dict, names, n: int):
    """A time-series observer recording every Real and Integer output of the slaves
    `names` (`index`: name -> slave index) for `n` steps and a last-value observer (for
    the Booleans): (time series, last value, {name: [(variable, reference, kind)]})."""
    observer = CosimObserver.create_time_series(buffer_size=n + 10)
    last = CosimObserver.create_last_value()
    assert ex.add_observer(observer) and ex.add_observer(last)
    kinds = {CosimVariableType.REAL.value: "real", CosimVariableType.INTEGER.value: "integer",
             CosimVariableType.BOOLEAN.value: "boolean"}
    outputs = {}
    for name in names:
        i = index[name]
        outputs[name] = [(v.name.decode(), v.reference, kinds[v.type]) for v in ex.slave_variables(i)
                         if v.causality == CosimVariableCausality.OUTPUT.value and v.type in kinds]
        for _, r, kind in outputs[name]:
            if kind != "boolean":
                assert observer.start_time_series(i, r, CosimVariableType[kind.upper()])
    return observer, last, outputs


def run_libcosim(stop: float):
    log_output_level(CosimLogLevel.ERROR)
    n = round(stop / H)
    ex = CosimExecution.from_step_size(step_size=STEP_NS)
    fmu = REPO / "target" / "fmu"
    slaves = {"plant": CosimLocalSlave(fmu_path=str(fmu / "mrd_aas_plant.fmu"), instance_name="plant"),
              "controller": CosimLocalSlave(fmu_path=str(fmu / "mrd_aas_controller.fmu"), instance_name="controller")}
    index = {name: ex.add_local_slave(s) for name, s in slaves.items()}
    variables = {}
    for name, i in index.items():
        variables[name] = {v.name.decode(): v for v in ex.slave_variables(i)}

    def vr(f, v):
        return variables[f][v].reference

    def initial(f, v, x):
        i, r = index[f], vr(f, v)
        t = variables[f][v].type
        ok = {CosimVariableType.REAL.value: lambda: ex.real_initial_value(i, r, float(x)),
              CosimVariableType.INTEGER.value: lambda: ex.integer_initial_value(i, r, int(x)),
              CosimVariableType.STRING.value: lambda: ex.string_initial_value(i, r, x),
              CosimVariableType.BOOLEAN.value: lambda: ex.boolean_initial_value(i, r, bool(x))}[t]()
        assert ok, f"libcosim refused the initial value {f}.{v} = {x}"

    for k, x in PLANT_PARAMS.items():
        initial("plant", k, x)
    for k, x in CONTROLLER_PARAMS.items():
        initial("controller", k, x)
    for (f, v), x in CONSTANT_INPUTS.items():
        initial(f, v, x)
    initial("controller", "height_setpoint", 0.0)
    for a, x, b, y in CONNECTIONS:
        assert ex.connect_real_variables(index[a], vr(a, x), index[b], vr(b, y)) == 0
    # Real and Integer outputs: a time-series observer (it has step 0, after
    # initialization); Boolean outputs: a last-value observer read after every step.
    observer, last, outputs = observe_outputs(ex, index, index, n)
    booleans = {(name, v): [None] for name in index for v, _, kind in outputs[name] if kind == "boolean"}
    manipulator = CosimManipulator.create_override()
    assert ex.add_manipulator(manipulator)
    k_set = round(SETPOINT[0] / H)
    t = time.perf_counter()
    for k in range(n):
        if k == k_set:
            # After step k_set (t = 0.5 s): applied from the step that starts at 0.5 s.
            assert manipulator.slave_real_values(index["controller"], [vr("controller", "height_setpoint")],
                                                 [SETPOINT[1]])
        assert ex.step(1)
        for name, i in index.items():
            bs = [(v, r) for v, r, kind in outputs[name] if kind == "boolean"]
            if bs:
                for (v, _), b in zip(bs, last.last_boolean_values(i, [r for _, r in bs])):
                    booleans[(name, v)].append(bool(b))
    wall = time.perf_counter() - t
    assert ex.status().current_time == n * STEP_NS
    read = _Samples()
    series = dict(booleans)
    for name, i in index.items():
        for v, r, kind in outputs[name]:
            if kind == "boolean":
                continue
            values, steps, times = read(kind, observer, i, r, n + 1)
            assert steps == list(range(n + 1))
            assert times == [k * STEP_NS for k in range(n + 1)]
            series[(name, v)] = values
    return series, wall


def run_harness(tmp: Path, stop: float, coupling=None):
    out = tmp / ("harness_" + (coupling or {"scheme": "jacobi"})["scheme"])
    t = time.perf_counter()
    r = subprocess.run([str(harness_binary()), "run", str(harness_scenario(tmp, stop, coupling)),
                        "--out", str(out), "-q"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return out, time.perf_counter() - t


def max_differences(out: Path, series: dict, n: int) -> dict:
    """{"fmu.var": max |harness - libcosim|} over every recorded output and row."""
    worst = {}
    for fmu in ("plant", "controller"):
        with open(out / f"{fmu}.csv", newline="") as f:
            rows = list(csv.reader(f))
        header, rows = rows[0], rows[1:]
        assert len(rows) == n + 1
        for k, row in enumerate(rows):
            assert abs(float(row[0]) - k * H) < 1e-12
        for c, name in enumerate(header[1:], start=1):
            ref = series.get((fmu, name))
            assert ref is not None, f"{fmu}.{name} is recorded by the harness but not observed in libcosim"
            diffs = [abs(float(row[c]) - float(x)) for row, x in zip(rows, ref)
                     if x is not None and not (row[c] == "NaN" and math.isnan(x))]
            assert len(diffs) >= n
            worst[f"{fmu}.{name}"] = max(diffs)
    return worst


def test_libcosim_agrees_with_the_harness_in_jacobi_coupling(tmp_path):
    need_fmus()
    stop = 3.0
    n = round(stop / H)
    out, th = run_harness(tmp_path, stop)
    series, wall = run_libcosim(stop)
    worst = max_differences(out, series, n)
    name, d = max(worst.items(), key=lambda kv: kv[1])
    moving = max(abs(x) for x in series[("plant", "delta")])
    print(f"libcosim vs harness (jacobi), {stop} s, {len(worst)} outputs x {n + 1} rows: "
          f"max |diff| = {d:g}" + (f" ({name})" if d > 0 else "")
          + f"; harness {th:.2f} s, libcosim {wall:.2f} s; max |delta| = {moving:.4f} m")
    assert moving > 0.01, "the comparison should cover a transient (the setpoint step)"
    assert d <= TOL, f"{name} differs by {d}"
    # The agreement is the coupling's, not a comparison that cannot fail: Gauss-Seidel
    # (controller first, no lag on the controller's inputs) gives other numbers.
    gs_out, _ = run_harness(tmp_path, stop, {"scheme": "gauss-seidel", "order": ["controller", "plant"]})
    gs_name, gs_d = max(max_differences(gs_out, series, n).items(), key=lambda kv: kv[1])
    print(f"libcosim vs harness (gauss-seidel, controller first): max |diff| = {gs_d:g} ({gs_name})")
    assert gs_d > 1e-6
