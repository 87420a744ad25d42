"""The shared expression cases (cosim/tests/expr_cases.json, also checked by the Rust
evaluator in cosim/tests/expr_cases.rs): every value and every refusal, from the Python
evaluator, which refuses the `integer_only` cases (evalexpr's integer rules)."""

import json
import math
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "python"))
from cosim import expr as cexpr  # noqa: E402

CASES = json.loads((REPO / "cosim" / "tests" / "expr_cases.json").read_text())["cases"]


def _expected(v):
    return {"inf": math.inf, "-inf": -math.inf, "nan": math.nan}[v] if isinstance(v, str) else float(v)


@pytest.mark.parametrize("case", CASES, ids=[f"{c['expr']}@{c.get('t', '-')}" for c in CASES])
def test_shared_case_holds_in_python(case):
    if case.get("integer_only"):
        # evalexpr's integer rules: the floating-point evaluator refuses rather than differ.
        with pytest.raises(cexpr.ExprError) as e:
            cexpr.TimeExpr(case["expr"])
        assert "integer" in str(e.value), str(e.value)
        return
    if case.get("error"):
        with pytest.raises(cexpr.ExprError) as e:
            cexpr.TimeExpr(case["expr"])
        if "message" in case:
            assert case["message"] in str(e.value), str(e.value)
        return
    got = cexpr.TimeExpr(case["expr"]).eval(float(case["t"]))
    assert isinstance(got, float), got
    want = _expected(case["value"])
    if math.isnan(want):
        assert math.isnan(got)
    elif math.isinf(want):
        assert got == want
    else:
        assert abs(got - want) <= case.get("tol", 0.0), (got, want)
