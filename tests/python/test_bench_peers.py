"""python/bench_peers.py (the peers of `harness bench`): its JSON, and a missing peer."""

import json
import os
import subprocess
import sys

from conftest import REPO, fmu

SCRIPT = REPO / "python" / "bench_peers.py"


def run(args, env=None):
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, env=env)


def test_fmpy_figure_has_its_shape_and_counts_fmu_steps():
    r = run([str(fmu("oscillator")), "--chain", "3", "--steps", "200", "--repeat", "1", "--peers", "fmpy"])
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert (out["chain"], out["steps"], out["step_size"]) == (3, 200, 0.001)
    assert list(out["peers"]) == ["fmpy"]
    p = out["peers"]["fmpy"]
    assert p["status"] == "ok", p
    assert p["version"]
    assert p["seconds"] > 0
    assert abs(p["ns_per_fmu_step"] - p["seconds"] / (3 * 200) * 1e9) <= 1e-9 * p["ns_per_fmu_step"]


def test_a_peer_that_cannot_be_imported_is_reported_not_installed(tmp_path):
    # A package of that name that fails to import, ahead of the venv's on the path.
    fake = tmp_path / "ecospy"
    fake.mkdir()
    (fake / "__init__.py").write_text("raise ImportError('no ecos here')\n")
    env = dict(os.environ, PYTHONPATH=str(tmp_path))
    r = run([str(fmu("oscillator")), "--chain", "2", "--steps", "10", "--repeat", "1"], env=env)
    assert r.returncode == 0, r.stderr
    peers = json.loads(r.stdout)["peers"]
    assert peers["ecos"] == {"status": "not installed"}
    assert peers["fmpy"]["status"] == "ok"


def test_an_unknown_peer_is_refused_by_name():
    r = run([str(fmu("oscillator")), "--peers", "fmpy,cosimx"])
    assert r.returncode == 2
    assert "cosimx" in r.stderr
    assert r.stdout == ""
