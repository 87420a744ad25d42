"""studies/descent_bound.py, the lower bound on the lag after a step down (docs/control.md
section 9), on reference shapes whose bound is known in closed form."""

import math
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "studies"))
import descent_bound as db  # noqa: E402

DT = 1e-3


def ramp(rate, t_ramp, t_end, start=1.0):
    """x_d falling at `rate` from `start` s for `t_ramp` s, then held; 0 before."""
    t = [k * DT for k in range(round(t_end / DT) + 1)]
    x = [-rate * min(max(s - start, 0.0), t_ramp) for s in t]
    return t, x


def test_lag_grows_at_the_rate_excess_and_closes_at_the_limit():
    # x_d falls at 30 mm/s for 1 s, the body at most 20 mm/s: the lag grows by 10 mm/s to
    # 10 mm at t = 2 s, then closes at 20 mm/s by t = 2.5 s.
    t, x = ramp(0.030, 1.0, 4.0)
    b = db.lag_bound(t, x, lambda i: 0.020, 1.0)
    i2 = round(2.0 / DT)
    assert b[i2] == pytest.approx(0.010, abs=1e-9)
    assert max(b) == pytest.approx(0.010, abs=1e-9)
    assert b[round(2.25 / DT)] == pytest.approx(0.005, abs=1e-9)
    assert b[round(2.51 / DT)] == 0.0
    # Window 2-3 s: the lag falls linearly from 10 mm to 0 over 0.5 s, so its mean square
    # is (0.01^2 / 3) * 0.5 / 1 s.
    assert db.rmse(t, b, 2.0, 3.0) == pytest.approx(math.sqrt(0.01**2 / 3 * 0.5), rel=2e-3)


def test_no_lag_when_the_body_is_faster_than_the_reference():
    t, x = ramp(0.015, 1.0, 3.0)
    b = db.lag_bound(t, x, lambda i: 0.020, 1.0)
    assert max(b) == 0.0


def test_fall_rate_limit_reads_the_saturated_samples():
    t = [k * DT for k in range(6)]
    duty = [0.5, 1.0, 1.0, 1.0, 0.7, 0.2]
    delta_dot = [-0.010, -0.018, -0.021, -0.019, -0.015, -0.005]
    v = db.fall_rate_limit(t, duty, delta_dot, 0.0)
    # Before saturation: the largest saturated rate; during it: its own; after: the last.
    assert [v(i) for i in range(6)] == pytest.approx([0.021, 0.018, 0.021, 0.019, 0.019, 0.019])
    assert db.fall_rate_limit(t, [0.5] * 6, delta_dot, 0.0) is None
