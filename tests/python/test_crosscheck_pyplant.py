"""The Rust plant FMU against the independent Python plant FMU (python/pyplant), through
`harness crosscheck`: on every shipped reference scenario (crosscheck/cases/<case>/: its inputs
and parameters) every output must agree under the strict rule, |a-b| <= 1e-9 + 1e-6 |b|.

The Python FMU runs inside the Rust harness (libpython loaded by the harness: MRD_PYTHON
is this interpreter). Runs are shortened to STOP seconds per case (the Python FMU needs
about 0.8 s per simulated second) but cover each case's first events: valve pulses at
0.5-1.5 s and 2-3.5 s, current steps at 1 and 2.5-3 s, the bump at 1.2-1.5 s, the first
mass ramp at 4-4.5 s.

KNOWN_RUST_DIFFERENCES lists outputs where the two plants are known to differ (none at
present); the test insists the failures are exactly those, so it fails on any new
difference.
"""

import csv
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import harness_binary, fmu

REPO = Path(__file__).resolve().parents[2]
CASES = REPO / "crosscheck" / "cases"
STOP = {"classB_mass_ramp": 5.0, "flat_bump_lift_off": 2.0}
DEFAULT_STOP = 4.0

KNOWN_RUST_DIFFERENCES = {
    # Empty: the valve flows at PWM edges and the lift-off time now agree (both plants
    # report the last segment's valves and integrate the lift-off indicator with RK4).
}




def start_values(case_dir: Path):
    lines = (case_dir / "mrd_aas_plant_start.txt").read_text().splitlines()
    return [ln.split("#")[0].strip() for ln in lines if ln.split("#")[0].strip()]


def crosscheck(case: str, tmp_path: Path, env_extra: dict):
    case_dir = CASES / case
    report = tmp_path / f"{case}.csv"
    env = {k: v for k, v in os.environ.items() if k not in ("MRD_PYTHON", "VIRTUAL_ENV")}
    env.update(env_extra)
    cmd = [str(harness_binary()), "crosscheck", str(fmu("mrd_aas_plant")), str(fmu("pyplant")),
           "--inputs", str(case_dir / "mrd_aas_plant_in.csv"),
           "--stop", str(STOP.get(case, DEFAULT_STOP)), "--out", str(report),
           "--start-values", *start_values(case_dir)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env, cwd=REPO)
    assert proc.returncode in (0, 1), proc.stdout + proc.stderr
    rows = list(csv.DictReader(open(report)))
    return proc, rows


@pytest.mark.parametrize("case", sorted(p.name for p in CASES.iterdir() if p.is_dir()))
def test_rust_plant_matches_python_plant(case, tmp_path):
    proc, rows = crosscheck(case, tmp_path, {"MRD_PYTHON": sys.executable})
    print(proc.stdout)
    # Same interface: every output of each is an output of the other, same unit.
    assert {r["status"] for r in rows} == {"compared"}, proc.stdout
    assert len(rows) == 30
    failing = {r["variable"] for r in rows if r["strict_pass"] != "true"}
    known = KNOWN_RUST_DIFFERENCES.get(case, set())
    assert failing == known, (
        f"strict-rule failures {sorted(failing)}, expected {sorted(known)}"
        + (" (the Rust fix landed? empty KNOWN_RUST_DIFFERENCES and regenerate crosscheck/cases/)"
           if failing < known else "") + "\n" + proc.stdout)
    for r in rows:
        if r["variable"] not in known:
            assert float(r["strict_ratio"]) <= 1.0, r
    if not known:
        assert proc.returncode == 0, proc.stdout
        assert "crosscheck: PASS (30 outputs compared" in proc.stdout


def test_python_found_through_virtual_env_without_mrd_python(tmp_path):
    """The harness finds the interpreter by itself from $VIRTUAL_ENV."""
    if sys.prefix == sys.base_prefix:
        pytest.fail("run the tests from the project's virtual environment (.venv)")
    proc, rows = crosscheck("flat_tanh", tmp_path, {"VIRTUAL_ENV": sys.prefix})
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert all(r["strict_pass"] == "true" for r in rows)
    # Its own time and the FMUs' time are reported apart.
    assert "times: wall" in proc.stdout and "reference FMU" in proc.stdout
