"""Standing tests with third-party masters: libcosim (libcosimpy) and ecos (ecospy) run
the paper's delayed co-simulation (fig6a_tau3_flat: plant, controller, the delay FMU on
the three controller -> plant connections, the signal FMU for the mass profile, the
setpoint and d_n) for 20 s, from the exported SSP package and from the FMUs coupled
through each tool's own API, and must give the results of `harness run` in Jacobi
coupling to 1e-12 (the test prints whether they are bit-identical).

What each tool does with the package (found with a minimal .ssp first; docs/ssp.md):
- libcosim 0.11 (libcosimpy 0.0.6): `CosimExecution.from_ssp_file` reads the .ssp, takes
  the step from the `com.opensimulationplatform` FixedStepAlgorithm annotation and applies
  each component's first parameter set as initial values (before fmi2SetupExperiment).
  Its fixed-step algorithm is Jacobi; it has no Gauss-Seidel, so the harness side runs
  the package with `--coupling jacobi` (the package's own order is Gauss-Seidel).
- ecos 0.7.2 (ecospy): `EcosSimulation(step_size, ssp_path)` reads the .ssp but applies
  a parameter set only when `init(parameter_set=NAME)` names it (the export names every
  set "scenario"), and sets it in initialization mode, after fmi2SetupExperiment (the
  signal FMU re-evaluates its start values when a signal is set, so this works). It steps
  every FMU and then transfers every connection: Jacobi, with no other algorithm. Time
  is a sum of doubles (0.001 added 20000 times); the FMUs count their own steps, so the
  results do not depend on it.
- Neither tool has master-fed signals or delayed connections: both come from the FMUs.
"""

import csv
import json
import math
import subprocess
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import pytest

from conftest import FMU_DIR, REPO, fmu, harness_binary

H = 0.001
STOP = 20.0
N = round(STOP / H)
TOL = 1e-12
SCENARIO = REPO / "scenarios" / "fig6a_tau3_flat.json"

# The system of the exported package written out by hand (not read from the package):
# the "without SSP" runs build exactly this through each tool's API.
PARAMETERS = {
    "plant": {"road_class": "flat", "road_seed": 1, "v": 40.0, "init_mode": "static_equilibrium"},
    "controller": {"law": "adaptive", "tau_k": 0.03, "gains": "paper"},
    "delay": {"tau_expr": "tau3", "max_delay": 0.035, "mode": "exact"},
    "signals": {
        "signal1": "linear: 0 300; 4 300; 4.5 330; 8 330; 8.5 360; 12 360; 12.5 330; 16 330; 16.5 300",
        "signal2": "0.05",
        "signal3": "0.018*math::cos(0.01*t)",
    },
}
MODELS = {"plant": "mrd_aas_plant", "controller": "mrd_aas_controller",
          "delay": "mrd_aas_delay", "signals": "mrd_aas_signal"}
CONNECTIONS = [
    ("plant", "delta", "controller", "x1"), ("plant", "delta_dot", "controller", "x2"),
    ("plant", "p", "controller", "x3"), ("plant", "a_s", "controller", "a_s"),
    ("controller", "duty_inflate", "delay", "u1"), ("delay", "y1", "plant", "duty_inflate"),
    ("controller", "duty_deflate", "delay", "u2"), ("delay", "y2", "plant", "duty_deflate"),
    ("controller", "damper_current", "delay", "u3"), ("delay", "y3", "plant", "damper_current"),
    ("signals", "y1", "plant", "m_s"), ("signals", "y2", "controller", "height_setpoint"),
    ("signals", "y3", "plant", "d_n"),
]
COMPARED = ("plant", "controller")


def model_types(name: str) -> dict:
    """{variable: (causality, type)} from the FMU's modelDescription.xml."""
    with zipfile.ZipFile(fmu(name)) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    out = {}
    for v in root.iter("ScalarVariable"):
        t = next(c.tag for c in v if c.tag in ("Real", "Integer", "Boolean", "String", "Enumeration"))
        out[v.get("name")] = (v.get("causality", "local"), t)
    return out


def run(args):
    r = subprocess.run([str(harness_binary()), *map(str, args)], capture_output=True, text=True)
    assert r.returncode == 0, f"harness {' '.join(map(str, args))}: exit {r.returncode}\n{r.stderr}"
    return r


def read_csv(path: Path) -> dict:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], rows[1:]
    assert len(rows) == N + 1, f"{path}: {len(rows)} rows"
    return {name: [float(r[c]) for r in rows] for c, name in enumerate(header)}


@pytest.fixture(scope="module")
def package(tmp_path_factory):
    for name in MODELS.values():
        fmu(name)
    d = tmp_path_factory.mktemp("ssp")
    ssp = d / "fig6a_tau3_flat.ssp"
    run(["ssp", "export", SCENARIO, ssp])
    return ssp


def harness_run(package, out, *extra):
    """{fmu: {column: values}} of `harness run PACKAGE`."""
    run(["run", package, *extra, "--out", out, "-q"])
    return {f: read_csv(out / f"{f}.csv") for f in COMPARED}


@pytest.fixture(scope="module")
def harness_jacobi(package, tmp_path_factory):
    return harness_run(package, tmp_path_factory.mktemp("harness") / "jacobi", "--coupling", "jacobi")


def compare(harness: dict, series: dict, tool: str, tol: float = TOL) -> float:
    worst, name, identical, total = 0.0, "", 0, 0
    for f in COMPARED:
        for var, ref in harness[f].items():
            if var == "time":
                continue
            got = series[(f, var)]
            assert len(got) == N + 1, f"{tool}: {f}.{var} has {len(got)} samples"
            d = max(0.0 if (math.isnan(a) and math.isnan(b)) else abs(a - b) for a, b in zip(ref, got))
            total += 1
            identical += all(a == b or (math.isnan(a) and math.isnan(b)) for a, b in zip(ref, got))
            if d > worst or not name:
                worst, name = d, f"{f}.{var}"
    moving = max(abs(x) for x in harness["plant"]["delta"])
    print(f"{tool}, {STOP} s, {total} outputs x {N + 1} rows: max |diff| = {worst:g}"
          + (f" ({name})" if worst > 0 else "") + f"; {identical} of {total} outputs bit-identical;"
          f" max |delta| = {moving:.4f} m")
    assert moving > 0.04, "the run should track the +50 mm setpoint"
    assert worst <= tol, f"{tool}: {name} differs by {worst}"
    return worst


# ---------------------------------------------------------------------------- libcosim

def libcosim_series(ex, index: dict) -> dict:
    """Every output of plant and controller after initialization and after each step."""
    from test_libcosim import _Samples, observe_outputs

    observer, last, outputs = observe_outputs(ex, index, COMPARED, N)
    # Booleans: libcosimc has no call that initializes without stepping, so row 0 is taken
    # from the harness's own CSV (both start from the FMU's start value) and rows 1..N are
    # read after each step.
    booleans = {(f, v): [] for f in COMPARED for v, _, kind in outputs[f] if kind == "boolean"}
    for _ in range(N):
        assert ex.step(1)
        for f in COMPARED:
            bs = [(v, r) for v, r, kind in outputs[f] if kind == "boolean"]
            if bs:
                for (v, _), b in zip(bs, last.last_boolean_values(index[f], [r for _, r in bs])):
                    booleans[(f, v)].append(float(bool(b)))
    assert ex.status().current_time == N * 1_000_000
    read = _Samples()
    series = {}
    for f in COMPARED:
        for v, r, kind in outputs[f]:
            if kind == "boolean":
                continue
            values, steps, _ = read(kind, observer, index[f], r, N + 1)
            assert steps == list(range(N + 1))
            series[(f, v)] = [float(x) for x in values]
    return series, booleans


def with_boolean_row0(series, booleans, harness):
    for (f, v), rows in booleans.items():
        series[(f, v)] = [harness[f][v][0]] + rows
    return series


def test_libcosim_runs_the_exported_package_like_the_harness(package, harness_jacobi, tmp_path):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(str(package))
    index = {s.name.decode(): s.index for s in ex.slave_infos()}
    assert sorted(index) == sorted(MODELS), index
    series, booleans = libcosim_series(ex, index)
    compare(harness_jacobi, with_boolean_row0(series, booleans, harness_jacobi), "libcosim (SSP) vs harness jacobi")
    # The agreement is the coupling's, not a comparison that cannot fail: the package's own
    # Gauss-Seidel order (controller, delay, plant, signals) gives other numbers.
    gs = harness_run(package, tmp_path / "gs")
    with pytest.raises(AssertionError, match="differs by"):
        compare(gs, with_boolean_row0(series, booleans, gs), "libcosim (SSP) vs harness gauss-seidel", tol=1e-6)


def test_libcosim_runs_the_coupled_fmus_like_the_harness(harness_jacobi):
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_step_size(step_size=1_000_000)
    index = {n: ex.add_local_slave(CosimLocalSlave(fmu_path=str(fmu(m)), instance_name=n))
             for n, m in MODELS.items()}
    refs = {n: {v.name.decode(): (v.reference, v.type) for v in ex.slave_variables(i)}
            for n, i in index.items()}
    for n, params in PARAMETERS.items():
        for k, x in params.items():
            r, t = refs[n][k]
            ok = {CosimVariableType.REAL.value: lambda: ex.real_initial_value(index[n], r, float(x)),
                  CosimVariableType.INTEGER.value: lambda: ex.integer_initial_value(index[n], r, int(x)),
                  CosimVariableType.STRING.value: lambda: ex.string_initial_value(index[n], r, x)}[t]()
            assert ok, f"libcosim refused {n}.{k} = {x}"
    for a, x, b, y in CONNECTIONS:
        assert ex.connect_real_variables(index[a], refs[a][x][0], index[b], refs[b][y][0]) == 0
    series, booleans = libcosim_series(ex, index)
    compare(harness_jacobi, with_boolean_row0(series, booleans, harness_jacobi), "libcosim (API) vs harness jacobi")


# -------------------------------------------------------------------------------- ecos

def ecos_series(sim, parameter_set: str) -> dict:
    """Initialize `sim` with the named parameter set, run it, read every output of plant and
    controller after initialization and after each step."""
    sim.init(parameter_set=parameter_set)
    try:
        return _ecos_samples(sim)
    finally:
        sim.terminate()


def _ecos_samples(sim) -> dict:
    getters = {"Real": sim.get_real, "Integer": sim.get_integer, "Boolean": sim.get_bool}
    outs = [(f, v, getters[t]) for f in COMPARED
            for v, (c, t) in model_types(MODELS[f]).items() if c == "output" and t in getters]
    series = {(f, v): [] for f, v, _ in outs}

    def sample():
        for f, v, get in outs:
            series[(f, v)].append(float(get(f"{f}::{v}")))

    sample()
    for _ in range(N):
        sim.step(1)
        sample()
    assert abs(sim.get_time() - STOP) < 1e-9
    return series


def test_ecos_runs_the_exported_package_like_the_harness(package, harness_jacobi):
    from ecospy import EcosLib, EcosSimulation

    EcosLib.set_log_level("warn")
    sim = EcosSimulation(step_size=H, ssp_path=str(package))
    series = ecos_series(sim, "scenario")
    compare(harness_jacobi, series, "ecos (SSP) vs harness jacobi")


def test_ecos_runs_the_coupled_fmus_like_the_harness(harness_jacobi):
    from ecospy import EcosLib, EcosSimulation, EcosSimulationStructure

    EcosLib.set_log_level("warn")
    with EcosSimulationStructure() as ss:
        for n, m in MODELS.items():
            ss.add_model(n, str(fmu(m)))
        ss.add_parameter_set("initial", {f"{n}::{k}": x for n, p in PARAMETERS.items() for k, x in p.items()})
        for a, x, b, y in CONNECTIONS:
            ss.make_real_connection(f"{a}::{x}", f"{b}::{y}")
        sim = EcosSimulation(step_size=H, structure=ss)
    series = ecos_series(sim, "initial")
    compare(harness_jacobi, series, "ecos (API) vs harness jacobi")


def test_the_package_holds_the_system_written_here(package):
    """The hand-written system above is the exported one: the same components, connections
    and values (so the API runs test the same system as the package runs)."""
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
    with zipfile.ZipFile(package) as z:
        ssd = ET.fromstring(z.read("SystemStructure.ssd"))
        ssv = {n: ET.fromstring(z.read(f"resources/{n}.ssv")) for n in PARAMETERS}
    comps = {c.get("name"): c.get("source") for c in ssd.iterfind(".//ssd:Component", ns)}
    assert comps == {n: f"resources/{m}.fmu" for n, m in MODELS.items()}
    conns = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
             for c in ssd.iterfind(".//ssd:Connection", ns)}
    assert conns == set(CONNECTIONS)

    def numbers(text):
        return [float(w) for w in text.split(":")[1].replace(";", " ").split()]

    for n, params in PARAMETERS.items():
        got = {p.get("name"): list(p)[0].get("value") for p in ssv[n].iterfind(".//ssv:Parameter", ns)}
        assert sorted(got) == sorted(params), n
        for k, x in params.items():
            if k == "max_delay":
                # The largest tau3 takes at the run's communication points (the master's rule).
                assert 0.0349 < float(got[k]) <= x, got[k]
            elif k == "signal1":
                assert got[k].startswith("linear:") and numbers(got[k]) == numbers(x), got[k]
            elif isinstance(x, float):
                assert float(got[k]) == x, (k, got[k])
            else:
                assert got[k] == str(x), (k, got[k])
