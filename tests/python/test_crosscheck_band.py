"""`harness crosscheck`'s FMI Cross-Check band rule against FMPy's own implementation.

The same result/reference pairs go through `fmpy.util.validate_signal` (FMPy 0.3.32; it
needs scipy) and through `harness crosscheck result.csv reference.csv --out report.csv`;
the number of samples outside the band must be the same for every signal, and so must
FMPy's `validate_result` (the largest outlier fraction).

The harness binary is $HARNESS, else target/release/harness (scripts/package builds it).
"""

import csv
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from fmpy.util import validate_result, validate_signal
from conftest import harness_binary  # noqa: E402

REPO = Path(__file__).resolve().parents[2]




def write_csv(path, t, columns):
    with open(path, "w", newline="") as f:
        f.write(",".join(['"time"'] + [f'"{n}"' for n in columns]) + "\n")
        for k in range(len(t)):
            f.write(",".join(repr(float(v)) for v in [t[k]] + [columns[n][k] for n in columns]))
            f.write("\n")


def harness_band(tmp_path, t_res, res, t_ref, ref):
    write_csv(tmp_path / "result.csv", t_res, res)
    write_csv(tmp_path / "reference.csv", t_ref, ref)
    report = tmp_path / "report.csv"
    proc = subprocess.run(
        [str(harness_binary()), "crosscheck", str(tmp_path / "result.csv"),
         str(tmp_path / "reference.csv"), "--out", str(report), "--quiet"],
        capture_output=True, text=True, timeout=60,
    )
    assert proc.returncode in (0, 1), proc.stdout + proc.stderr
    rows = {r["variable"]: r for r in csv.DictReader(open(report))}
    return {n: int(rows[n]["band_outliers"]) for n in res}, rows


def fmpy_band(t_res, res, t_ref, ref):
    out = {}
    for n in res:
        # validate_signal nudges duplicate reference times in place: give it copies.
        _, _, _, i_out = validate_signal(t=t_res.copy(), y=np.asarray(res[n], float),
                                         t_ref=t_ref.copy(), y_ref=np.asarray(ref[n], float))
        out[n] = int(np.sum(i_out))
    return out


def structured(t, cols):
    dtype = [("time", float)] + [(n, float) for n in cols]
    return np.array(list(zip(t, *[cols[n] for n in cols])), dtype=dtype)


def cases():
    rng = np.random.default_rng(20240508)
    t = np.linspace(0.0, 20.0, 20001)
    base = np.sin(2 * np.pi * 0.7 * t) + 0.3 * np.sin(2 * np.pi * 13 * t)
    walk = np.cumsum(rng.normal(size=t.size)) * 1e-3
    step = np.where(t < 7.3, 0.0, 2.0)
    yield "same grid", t, {
        "identical": base,
        "offset_in": base + 0.05,
        "offset_out": base + 3.0,
        "offset_some": base + 0.6,
        "noisy": base + rng.normal(scale=0.12, size=t.size),
        "walk": walk + rng.normal(scale=2e-3, size=t.size),
        "step_late": np.where(t < 7.5, 0.0, 2.0),
        "constant_zero_vs_small": np.full(t.size, 0.3),
        "constant_vs_scaled": np.full(t.size, 4.5),
        "spiky": base + (np.arange(t.size) % 997 == 0) * 3.0,
    }, t, {
        "identical": base,
        "offset_in": base,
        "offset_out": base,
        "offset_some": base,
        "noisy": base,
        "walk": walk,
        "step_late": step,
        "constant_zero_vs_small": np.zeros(t.size),
        "constant_vs_scaled": np.full(t.size, 4.0),
        "spiky": base,
    }
    # A coarse reference (every 20 ms) with a jump given as a repeated time, against a
    # fine result: the band interpolates the reference, the result is sampled at 1 ms.
    t_ref = np.concatenate([np.linspace(0, 10, 501), [10.0], np.linspace(10.02, 20, 500)])
    y_ref = np.where(np.arange(t_ref.size) <= 501 - 1, np.cos(t_ref), np.cos(t_ref) + 1.0)
    t_res = np.linspace(0.0, 20.0, 20001)
    y_res = np.where(t_res < 10.0, np.cos(t_res), np.cos(t_res) + 1.0)
    yield "coarse reference with a jump", t_res, {
        "jump": y_res, "jump_shifted": y_res + 0.25, "wheel_hop": np.sin(2 * np.pi * 13 * t_res),
    }, t_ref, {
        "jump": y_ref, "jump_shifted": y_ref, "wheel_hop": np.sin(2 * np.pi * 13 * t_ref),
    }


@pytest.mark.parametrize("case", list(cases()), ids=lambda c: c[0])
def test_band_outliers_match_fmpy(tmp_path, case):
    _, t_res, res, t_ref, ref = case
    ours, rows = harness_band(tmp_path, t_res, res, t_ref, ref)
    theirs = fmpy_band(t_res, res, t_ref, ref)
    assert ours == theirs
    # The largest outlier fraction is FMPy's validate_result.
    worst = max(float(r["band_fraction"]) for r in rows.values())
    assert worst == pytest.approx(validate_result(structured(t_res, res), structured(t_ref, ref)),
                                  abs=1e-12)


def test_the_cases_exercise_both_outcomes(tmp_path):
    """Guard against a vacuous comparison: some signals pass, some fail, by FMPy itself."""
    _, t_res, res, t_ref, ref = next(cases())
    counts = fmpy_band(t_res, res, t_ref, ref)
    assert counts["identical"] == 0 and counts["offset_in"] == 0
    # |base| <= 1.3 and w = 10 % of its 2.6 range: +3 is above the band at every sample
    # strictly inside the time span (the first and last are never counted).
    assert counts["offset_out"] == t_res.size - 2
    assert 0 < counts["offset_some"] < t_res.size - 2
    assert 0 < counts["spiky"] < 100
    assert counts["step_late"] > 0
