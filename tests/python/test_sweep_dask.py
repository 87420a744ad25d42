"""python/sweep_dask.py against `harness sweep` on studies/smoke.json: the same bytes."""

import json
import subprocess
import sys
from pathlib import Path

from conftest import REPO, fmu, harness_binary

SMOKE = REPO / "studies" / "smoke.json"


def test_dask_sweep_gives_the_rust_results_byte_for_byte(tmp_path):
    fmu("mrd_aas_plant")
    fmu("mrd_aas_controller")
    harness = harness_binary()
    rust = tmp_path / "rust"
    r = subprocess.run([str(harness), "sweep", str(SMOKE), "--out", str(rust), "--jobs", "2", "--quiet"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    plan = json.loads(subprocess.run([str(harness), "sweep", str(SMOKE), "--plan"],
                                     capture_output=True, text=True, check=True).stdout)
    assert 2 <= plan["count"] <= 16

    # Half of the points from a Rust worker run first: the Dask run resumes them.
    dask = tmp_path / "dask"
    r = subprocess.run([str(harness), "sweep", str(SMOKE), "--out", str(dask), "--points", "0-4", "--quiet"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    before = {p.name: p.read_bytes() for p in (dask / "points").glob("*.json")}
    assert len(before) == 5

    r = subprocess.run([sys.executable, str(REPO / "python" / "sweep_dask.py"), str(SMOKE), "--out", str(dask),
                        "--workers", "2", "--ship", "--harness", str(harness)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert f"{plan['count']} points (5 resumed, {plan['count'] - 5} run)" in r.stderr, r.stderr
    for name, data in before.items():
        assert (dask / "points" / name).read_bytes() == data, f"record {name} was run again"
    rust_csv = (rust / "results.csv").read_bytes()
    assert (dask / "results.csv").read_bytes() == rust_csv
    rows = rust_csv.decode().splitlines()
    assert len(rows) == plan["count"] + 1
    assert all(row.endswith(",ok,") for row in rows[1:]), rows
