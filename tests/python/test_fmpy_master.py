"""The fmpy master (python/cosim, python/run_scenario.py) runs the shipped scenarios with
the same algorithm as `harness run`: both write the same CSV columns and rows, and every
recorded value agrees to 1e-9 (same calls in the same order: they agree to round-off,
in practice bit for bit). Also: the evalexpr subset reads the same bits as the harness's
evalexpr, and unsafe or unknown expressions are refused.

Needs the release harness binary ($CARGO_TARGET_DIR/release/harness or target/release/
harness; `cargo build --release -p harness`) and the packaged FMUs in target/fmu/
(`scripts/package`); scripts/test makes both."""

import csv
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "python"))

from cosim import expr as cexpr  # noqa: E402
from cosim.csvout import format_real  # noqa: E402
from cosim.master import run as run_fmpy  # noqa: E402
from conftest import harness_binary  # noqa: E402

SCENARIOS = REPO / "scenarios"
TOL = 1e-9




def need_fmus():
    for name in ("mrd_aas_plant", "mrd_aas_controller"):
        p = REPO / "target" / "fmu" / f"{name}.fmu"
        if not p.is_file():
            pytest.fail(f"{p} is missing: run scripts/package first (scripts/test does)")


def run_harness(scenario: Path, out: Path, stop_time: float) -> float:
    t = time.perf_counter()
    r = subprocess.run([str(harness_binary()), "run", str(scenario), "--out", str(out),
                        "--stop-time", repr(stop_time), "-q"], capture_output=True, text=True)
    assert r.returncode == 0, f"harness run {scenario.name} failed ({r.returncode}): {r.stderr}"
    return time.perf_counter() - t


def read_csv(path: Path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def compare_dirs(a: Path, b: Path) -> dict:
    """Max abs difference per column of every CSV; asserts equal layouts. Returns
    {file: (max diff, worst column, bytes identical)}."""
    files_a = sorted(p.name for p in a.glob("*.csv"))
    files_b = sorted(p.name for p in b.glob("*.csv"))
    assert files_a == files_b and files_a, f"CSV files differ: {files_a} vs {files_b}"
    out = {}
    for name in files_a:
        ha, ra = read_csv(a / name)
        hb, rb = read_csv(b / name)
        assert ha == hb, f"{name}: headers differ:\n{ha}\n{hb}"
        assert ha[0] == "time"
        assert len(ra) == len(rb), f"{name}: {len(ra)} rows vs {len(rb)}"
        worst, worst_col = 0.0, None
        for c, col in enumerate(ha):
            for x, y in zip(ra, rb):
                u, v = float(x[c]), float(y[c])
                if math.isnan(u) and math.isnan(v):
                    continue
                d = abs(u - v)
                if not d <= worst:  # also catches NaN against a number
                    worst, worst_col = d, col
        out[name] = (worst, worst_col, (a / name).read_bytes() == (b / name).read_bytes())
    return out


def check_agreement(scenario: Path, stop_time: float, tmp_path: Path):
    need_fmus()
    h_out, p_out = tmp_path / "harness", tmp_path / "fmpy"
    th = run_harness(scenario, h_out, stop_time)
    t = time.perf_counter()
    o = run_fmpy(scenario, p_out, stop_time=stop_time)
    tp = time.perf_counter() - t
    assert o.complete, o.error
    n = round(stop_time / 0.001)
    res = compare_dirs(h_out, p_out)
    for name, (d, col, same) in res.items():
        print(f"{scenario.name} to {stop_time} s: {name}: max |harness - fmpy| = {d:g}"
              + (f" ({col})" if d > 0 else "") + f", files identical: {same}; harness {th:.2f} s, fmpy {tp:.2f} s "
              f"({tp / n * 1e6:.0f} us/step)")
        assert d <= TOL, f"{scenario.name}: {name}: column {col} differs by {d}"
    summary = json.loads((h_out / "summary.json").read_text())
    assert summary["complete"] and summary["steps_done"] == n
    return res


# Shipped scenarios, shortened so the whole file stays well under a minute:
# fig6a_tau3_flat to 9 s covers the mass ramps at 4 and 8 s with tau3 on the delayed
# connections; table3_adaptive to 6 s the setpoint step at 5 s with the class B road and
# no delay; fig6a_tau1 (road B, tau1 between 5 and 15 ms: fractional delays); the
# paper-literal variant with tau2.
@pytest.mark.parametrize("name,stop", [
    ("fig6a_tau3_flat", 9.0),
    ("table3_adaptive", 6.0),
    ("fig6a_tau1", 3.0),
    ("fig6b_tau2_literal", 2.0),
])
def test_fmpy_master_agrees_with_the_harness(name, stop, tmp_path):
    check_agreement(SCENARIOS / f"{name}.json", stop, tmp_path)


def _variant(tmp_path: Path, base: str, edit) -> Path:
    s = json.loads((SCENARIOS / f"{base}.json").read_text())
    for f in s["fmus"]:
        f["path"] = str((SCENARIOS / f["path"]).resolve())
    edit(s)
    p = tmp_path / f"{base}_variant.json"
    p.write_text(json.dumps(s, indent=1))
    return p


# Every delay form, Jacobi coupling, and an expression signal that uses the whole evalexpr
# subset; the inputs are recorded (the master's copies), so the expression's bits and the
# delay lines' interpolation are compared directly.
EXPR = ("1e-4*(0.018*math::cos(0.01*t) + 1.0/2 + 7%3.0 + 7.0/2 - 2^3^0.5 + -t^2"
        " + if(t > 0.5 && !(t >= 1.5), math::exp(-t), math::ln(1 + t)) + min(t, 0.3, 1)"
        " + max(2, t) + math::abs(-3) + floor(t*10)/10 + round(2.5) + ceil(t) + math::sqrt(t)"
        " + math::atan2(t, 1) + math::log(8, 2) + math::tanh(t) + math::pow(t, 1.5)"
        " + tau1 + tau2 + tau3 + math::pi - e + 1.5e-3*math::sin(2*pi*t))")


def _delays_and_jacobi(s):
    s["coupling"] = {"scheme": "jacobi", "order": ["controller", "plant"]}
    delays = [{"steps": 7}, 0.0125, {"expr": "0.02 + 0.01*math::sin(3*pi*t)^2", "max_delay": 0.031}]
    k = 0
    for c in s["connections"]:
        if c["from"].startswith("controller."):
            c["delay"] = delays[k]
            k += 1
    s["connections"][0]["delay"] = "0.004 + 0.0015*math::cos(5*t)"  # plant.delta -> x1
    for g in s["signals"]:
        if g["to"] == "plant.d_n":
            g["expr"] = EXPR
    s["record"] = ["plant.*", "controller.*", "plant.d_n", "plant.m_s", "plant.duty_inflate",
                   "plant.duty_deflate", "plant.damper_current", "controller.x1", "controller.x2"]


def test_every_delay_form_and_jacobi_agree_with_the_harness(tmp_path):
    p = _variant(tmp_path, "fig6a_tau3_flat", _delays_and_jacobi)
    res = check_agreement(p, 2.0, tmp_path)
    # The inputs are the masters' own computations (expression, delay lines): the same bits.
    assert res["plant.csv"][2], "plant.csv (with the recorded expression and delayed inputs) differs"


def test_gauss_seidel_plant_first_agrees_with_the_harness(tmp_path):
    def edit(s):
        s["coupling"]["order"] = ["plant", "controller"]
        s["record"] = ["plant.*", "controller.*", "plant.duty_inflate", "controller.x1"]
    check_agreement(_variant(tmp_path, "table3_pi_flat", edit), 1.0, tmp_path)


@pytest.mark.parametrize("mode", ["exact", "causal"])
def test_both_delay_modes_agree_with_the_harness_on_a_delay_that_jumps(mode, tmp_path):
    # 10 -> 40 ms at 0.5 s: exact replays 30 ms of duties, causal holds the newest one.
    jump = {"expr": "if(t < 0.5005, 0.010, 0.040)", "mode": mode}

    def edit(s):
        for c in s["connections"]:
            if "delay" in c:
                c["delay"] = jump
        s["record"] = ["plant.*", "controller.*", "plant.duty_inflate", "plant.duty_deflate"]
    res = check_agreement(_variant(tmp_path, "fig6a_tau3_flat", edit), 1.0, tmp_path)
    assert res["plant.csv"][2], "plant.csv (with the delayed inputs) differs"
    summary = json.loads((tmp_path / "fmpy" / "summary.json").read_text())
    delays = {c["delay"] for c in summary["connections"] if c["delay"]}
    assert delays == {jump["expr"] + ("" if mode == "exact" else " (causal)")}, delays


def test_the_delay_fmu_in_fmpy_equals_the_harness_delay_lines(tmp_path):
    # The delay FMU inserted in the delayed connections (controller, delay, plant) and run
    # by the fmpy master: the plant's results are the bytes of the harness run with the
    # delay on the connections.
    fmu = REPO / "target" / "fmu" / "mrd_aas_delay.fmu"
    if not fmu.is_file():
        pytest.fail(f"{fmu} is missing: run scripts/package first (scripts/test does)")
    record = ["plant.*", "controller.*", "plant.duty_inflate", "plant.duty_deflate",
              "plant.damper_current"]

    def lines(s):
        s["record"] = record

    def inserted(s):
        s["fmus"].append({"name": "delay", "path": str(fmu),
                          "parameters": {"tau_expr": "tau3", "max_delay": 0.05}})
        s["coupling"]["order"] = ["controller", "delay", "plant"]
        conns, k = [], 0
        for c in s["connections"]:
            if "delay" in c:
                k += 1
                conns += [{"from": c["from"], "to": f"delay.u{k}"},
                          {"from": f"delay.y{k}", "to": c["to"]}]
            else:
                conns.append(c)
        assert k == 3
        s["connections"] = conns
        s["record"] = record
    need_fmus()
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    run_harness(_variant(tmp_path / "a", "fig6a_tau3_flat", lines), tmp_path / "line", 3.0)
    o = run_fmpy(_variant(tmp_path / "b", "fig6a_tau3_flat", inserted), tmp_path / "fmu", stop_time=3.0)
    assert o.complete, o.error
    for name in ("plant.csv", "controller.csv"):
        assert (tmp_path / "line" / name).read_bytes() == (tmp_path / "fmu" / name).read_bytes(), name


def _inflate_link(s):
    """Index of the controller.duty_inflate -> plant link (scenarios also carry a_s now)."""
    return next(i for i, c in enumerate(s["connections"]) if c["from"] == "controller.duty_inflate")


def test_a_delay_beyond_its_bound_stops_both_masters_at_the_same_row(tmp_path):
    need_fmus()

    def edit(s):
        s["connections"][_inflate_link(s)]["delay"] = {"expr": "0.01 + t", "max_delay": 0.05}
    p = _variant(tmp_path, "fig6a_tau3_flat", edit)
    h_out, p_out = tmp_path / "h", tmp_path / "p"
    r = subprocess.run([str(harness_binary()), "run", str(p), "--out", str(h_out), "-q"],
                       capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    r2 = subprocess.run([sys.executable, str(REPO / "python" / "run_scenario.py"), str(p), "--out", str(p_out), "-q"],
                        capture_output=True, text=True)
    assert r2.returncode == 2, r2.stderr
    assert "connections[4]" in r2.stderr and "max_delay" in r2.stderr, r2.stderr
    res = compare_dirs(h_out, p_out)
    assert all(d == 0.0 and same for d, _, same in res.values()), res
    _, rows = read_csv(p_out / "plant.csv")
    # 0.01 + t exceeds 50 steps once t > 0.04 (the plant reads the line after the
    # controller's step, at the controller's time t_{k+1}): rows up to t = 0.039.
    assert float(rows[-1][0]) == pytest.approx(0.039, abs=1e-12)
    for out in (h_out, p_out):
        s = json.loads((out / "summary.json").read_text())
        assert s["complete"] is False and s["exit_code"] == 2


def test_a_refused_signal_value_is_exit_2_in_both_masters(tmp_path):
    need_fmus()

    def edit(s):
        s["signals"] = [g for g in s["signals"] if g["to"] != "plant.m_s"]
        s["signals"].append({"to": "plant.m_s", "value": -300.0})
    p = _variant(tmp_path, "fig6a_tau3_flat", edit)
    r = subprocess.run([str(harness_binary()), "run", str(p), "--out", str(tmp_path / "h"), "-q"],
                       capture_output=True, text=True)
    r2 = subprocess.run([sys.executable, str(REPO / "python" / "run_scenario.py"), str(p),
                         "--out", str(tmp_path / "p"), "-q"], capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    assert r2.returncode == 2, r2.stderr
    assert "m_s" in r2.stderr and "-300" in r2.stderr, r2.stderr


def test_the_readme_command_line_runs(tmp_path):
    need_fmus()
    out = tmp_path / "py"
    r = subprocess.run([sys.executable, str(REPO / "python" / "run_scenario.py"),
                        str(SCENARIOS / "fig6a_tau3.json"), "--out", str(out), "--stop-time", "0.2", "-q"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    header, rows = read_csv(out / "plant.csv")
    assert header[0] == "time" and len(rows) == 201
    assert float(rows[-1][0]) == pytest.approx(0.2, abs=1e-12)
    s = json.loads((out / "summary.json").read_text())
    assert s["complete"] and s["steps_done"] == 200
    # four measurement links (x1, x2, x3, a_s) undelayed, the three actuator links on tau3
    assert [c["delay"] for c in s["connections"]] == [None] * 4 + ["tau3"] * 3


def test_bad_input_is_refused_with_exit_2_naming_the_field(tmp_path):
    need_fmus()

    def edit(s):
        s["connections"][_inflate_link(s)]["delay"] = "tau3 + __import__('os').getpid()"
    r = subprocess.run([sys.executable, str(REPO / "python" / "run_scenario.py"),
                        str(_variant(tmp_path, "fig6a_tau3_flat", edit)), "--out", str(tmp_path / "o")],
                       capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    assert "connections[4].delay" in r.stderr and "__import__" in r.stderr, r.stderr

    def edit2(s):
        s["connections"][0]["to"] = "controller.x9"
    r = subprocess.run([sys.executable, str(REPO / "python" / "run_scenario.py"),
                        str(_variant(tmp_path, "fig6a_tau3_flat", edit2)), "--out", str(tmp_path / "o")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "connections[0].to" in r.stderr and "x1" in r.stderr, r.stderr


# --- the expression subset, without FMUs -------------------------------------------------

def ev(text, t=0.7):
    return cexpr.TimeExpr(text).eval(t)


def test_paper_profiles_are_the_formulas_of_scenarios_md():
    for k in range(50):
        t = k * 0.137
        assert ev("tau1", t) == 0.010 + 0.005 * math.sin(math.pi * t)
        assert ev("tau2", t) == 0.020 + 0.005 * math.cos(0.5 * math.pi * t)
        assert ev("tau3", t) == 0.030 + 0.005 * math.cos(math.pi * t) * math.sin(0.5 * math.pi * t)
    assert abs(ev("tau1", 0.5) - 0.015) < 1e-15
    assert ev("0.018*math::cos(0.01*t)", 3.0) == 0.018 * math.cos(0.03)


def test_floating_point_arithmetic_in_evalexpr_syntax():
    assert ev("1.0/2") == 0.5 and ev("-7.0/2") == -3.5 and ev("-7.0%3") == -1.0 and ev("1/2.0") == 0.5
    assert ev("2^3^2") == 64.0  # left to right
    assert ev("-2^2") == -4.0  # power binds tighter than the sign
    assert ev("2*3+4*5") == 26.0 and ev("2*(3+4)*5") == 70.0
    assert ev("if(2 == 2, 1, 2)") == 1.0 and ev("if(t != 0.7, 1, 2)", 0.7) == 2.0
    assert ev("if(t < 1 && t > 0.5, 10, 20)", 0.7) == 10.0
    assert ev("round(2.5) + round(-2.5)") == 0.0 and ev("round(0.49999999999999994)") == 0.0
    assert ev("min(3, 2.5, t)", 0.7) == 0.7 and ev("max(3, 2.5)") == 3.0
    assert ev("math::ln(0)") == -math.inf and math.isnan(ev("math::sqrt(-1)"))
    assert ev("1.0/0") == math.inf and ev("1e-3") == 0.001 and ev(".5") == 0.5


@pytest.mark.parametrize("text,word", [
    ("__import__('os')", "cannot read"),
    ("t; 1", "cannot read"),
    ("x = 1", "cannot read"),
    ('"a"', "cannot read"),
    ("tua3 + 1", "tau3"),
    ("random()", "unknown function"),
    ("os.system(1)", "cannot read"),
    ("math::sin t", "parentheses"),
    ("2^-1", "a^(-b)"),
    ("t > 1", "not a number"),
    ("1/0", "two integers"),
    ("1/2", "1.0/2"),
    ("(3+4)/2", "two integers"),
    ("-7%3", "two integers"),
    ("if(1 == 1.0, 1, 2)", "compares the type"),
    ("true", "unknown name"),
    ("9223372036854775807 + 1", "2^53"),
    ("", "empty"),
    ("(t", 'expected ")"'),
])
def test_unsafe_or_unknown_expressions_are_refused(text, word):
    with pytest.raises(cexpr.ExprError) as e:
        cexpr.TimeExpr(text)
    assert word in str(e.value), str(e.value)


def test_csv_numbers_use_the_harness_layout():
    cases = {1.0: "1.0", 0.001: "0.001", 1e-7: "1e-7", 1.5e21: "1.5e21", -0.0: "-0.0",
             1e-5: "0.00001", 1e16: "1e16", 123456.789: "123456.789", 1e-300: "1e-300",
             -3.5e-6: "-3.5e-6", math.nan: "NaN", -math.inf: "-inf"}
    for x, s in cases.items():
        assert format_real(x) == s


# --- --strict, --fmu-log and exit 4, as in `harness run` ---------------------------------

def _no_deflate_connection(s):
    s["connections"] = [c for c in s["connections"] if c["from"] != "controller.duty_deflate"]


def _deflate_1e6(s):
    # Clamped by the plant: fmi2Warning at every step.
    _no_deflate_connection(s)
    s["signals"].append({"to": "plant.duty_deflate", "value": 1e6})


def _mass_400(s):
    # The controller clamps the 400 kg start to 380 kg: a warning message with fmi2OK.
    for g in s["signals"]:
        if g["to"] == "plant.m_s":
            g["value"] = 400.0


def _both(p: Path, out: Path, *opts):
    h = subprocess.run([str(harness_binary()), "run", str(p), "--out", str(out / "h"),
                        "--stop-time", "0.05", *opts], capture_output=True, text=True)
    f = subprocess.run([sys.executable, str(REPO / "python" / "run_scenario.py"), str(p),
                        "--out", str(out / "p"), "--stop-time", "0.05", *opts],
                       capture_output=True, text=True)
    return h, f


def _counts(out: Path):
    s = json.loads((out / "summary.json").read_text())
    return s["exit_code"], s["warnings"], s["strict"], [(x["name"], x["warnings"], x["logged_warnings"]) for x in s["fmus"]]


@pytest.mark.parametrize("edit,opts,code", [
    (None, ["--strict", "-q"], 0),
    (_deflate_1e6, ["-q"], 0),
    (_deflate_1e6, ["--strict", "-q"], 4),
    (_deflate_1e6, ["--strict", "-q", "--fmu-log", "off"], 4),  # fmi2Warning returns still count
    (_deflate_1e6, ["--strict", "-q", "--fmu-log", "error"], 4),
    (_mass_400, ["--strict", "-q"], 4),
    (_mass_400, ["--strict", "-q", "--fmu-log", "off"], 0),  # no message logged, status OK
    (_mass_400, ["--strict", "--fmu-log", "loud"], 2),
])
def test_strict_and_fmu_log_give_the_same_exit_codes_and_counts_in_both_masters(edit, opts, code, tmp_path):
    need_fmus()
    p = _variant(tmp_path, "table3_adaptive_flat", edit or (lambda s: None))
    h, f = _both(p, tmp_path, *opts)
    assert (h.returncode, f.returncode) == (code, code), f"harness {h.returncode}: {h.stderr}\nfmpy {f.returncode}: {f.stderr}"
    if code in (0, 4):
        ch, cf = _counts(tmp_path / "h"), _counts(tmp_path / "p")
        assert ch == cf, (ch, cf)
        assert ch[0] == code
        if code == 4:
            assert "--strict: FMU warnings" in h.stderr and "--strict: FMU warnings" in f.stderr, f.stderr
    else:
        assert ("loud" in h.stderr) == ("loud" in f.stderr), f.stderr


def test_the_fmu_log_echo_is_the_same_in_both_masters(tmp_path):
    need_fmus()
    p = _variant(tmp_path, "table3_adaptive_flat", _deflate_1e6)
    h, f = _both(p, tmp_path)
    for r in (h, f):
        assert r.returncode == 0, r.stderr
        assert r.stderr.count("[plant] WARN") == 5, r.stderr
        assert "clamped to 1" in r.stderr, r.stderr
    more = [l for l in h.stderr.splitlines() if "more FMU log messages" in l]
    assert more and more == [l for l in f.stderr.splitlines() if "more FMU log messages" in l], f.stderr
    h, f = _both(p, tmp_path, "--fmu-log", "off")
    assert "WARN" not in h.stderr and "WARN" not in f.stderr, f.stderr


def test_a_folder_of_the_users_files_is_refused_by_both_masters_and_kept(tmp_path):
    need_fmus()
    p = _variant(tmp_path, "table3_adaptive_flat", lambda s: None)
    for master in ("h", "p"):
        d = tmp_path / master
        d.mkdir()
        (d / "notes.txt").write_text("mine\n")
        (d / "summary.json").write_text('{"mine": true}\n')
    h, f = _both(p, tmp_path, "-q")
    assert (h.returncode, f.returncode) == (2, 2), f"{h.stderr}\n{f.stderr}"
    for r, d in ((h, tmp_path / "h"), (f, tmp_path / "p")):
        assert str(d) in r.stderr and "notes.txt" in r.stderr, r.stderr
        assert sorted(x.name for x in d.iterdir()) == ["notes.txt", "summary.json"]
        assert (d / "summary.json").read_text() == '{"mine": true}\n'
    # Without the user's files the folders are used, and carry the marker.
    for d in (tmp_path / "h", tmp_path / "p"):
        for x in d.iterdir():
            x.unlink()
    h, f = _both(p, tmp_path, "-q")
    assert (h.returncode, f.returncode) == (0, 0), f"{h.stderr}\n{f.stderr}"
    for d in (tmp_path / "h", tmp_path / "p"):
        assert (d / ".mrd-aas-run").is_file() and (d / "plant.csv").is_file()
