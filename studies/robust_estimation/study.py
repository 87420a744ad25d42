#!/usr/bin/env python3
"""Issue 13 measurements: runs shipped scenarios with controller parameters through
`target/release/harness run` and tabulates the metrics the issue asks for.

Every run is appended to `budget.jsonl` next to this file (configuration, scenario, the
metrics): the tuning budget the baselines must later get too.

    .venv/bin/python studies/robust_estimation/study.py CONFIG [CONFIG ...]
    .venv/bin/python studies/robust_estimation/study.py --table CONFIG [CONFIG ...]

CONFIG names an entry of CONFIGS below. Metrics (scenarios.md section 3, issue 13):
- sink_mm: after each mass increase (+30 kg ramps at 4 and 8 s), the largest drop of
  delta below its value at the start of the ramp (mm), until the next event;
- conv_s: convergence time to 1 mm (raw deflection) per event, from summary.json;
- mass_err_kg: max |m_s_hat - m_s| from 2 s into each stage, from summary.json;
- bound_dist_kg: smallest distance of m_s_hat from m_min or m_max over the run;
- rmse raw / lp: window RMSE of delta - x_d, raw and 0.5 Hz low-pass, from summary.json;
- wrong_ms: per event window, the time a valve acts the wrong way: air leaving
  (plant mdot_out > 0) while delta < x_d - 2 mm, or entering while delta > x_d + 2 mm;
- air_g: air inflated + deflated (g).
"""
import csv
import json
import math
import os
import subprocess
import sys
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
OUT = os.environ.get("STUDY_OUT", "/tmp/ctl/study")
BUDGET = os.path.join(os.path.dirname(__file__), "budget.jsonl")
HARNESS = os.path.join(ROOT, "target", "release", "harness")

TABLE2 = {}
# Hand-picked gain sets (not tuned by a sweep; issue 12's machinery does not exist yet).
# "fast": the flat-road study region (k2 25-40, lambda 3-4e-6, eps_r 1.5e-3).
FAST = {"k2": 30.0, "lambda": 3e-6, "eps_r": 1.5e-3}
# "soft": Table 2 with a slower reference and a smaller robust gain.
SOFT = {"k2": 10.0, "k3": 10.0, "eps_r": 5e-3}

PE = {"pe_rate": 2.0, "pe_accel": "a_s_input", "pe_filter_hz": 2.0}
PE10 = {"pe_rate": 10.0, "pe_accel": "a_s_input", "pe_filter_hz": 4.0}
PE20 = {"pe_rate": 20.0, "pe_accel": "a_s_input", "pe_filter_hz": 5.0}
PE_DER = {"pe_rate": 2.0, "pe_accel": "rate_derivative", "pe_filter_hz": 2.0}
PE20_DER = {"pe_rate": 20.0, "pe_accel": "rate_derivative", "pe_filter_hz": 5.0}
FB = {"meas_filter_hz": 0.7, "meas_filter_scope": "feedback"}
FB_ALL = {"meas_filter_hz": 0.7, "meas_filter_scope": "all"}
SIGMA = {"sigma_mass": 0.05, "sigma_nn": 0.05}
EMOD = {"sigma_mass": 0.5, "sigma_nn": 0.5, "leak_e_mod": True}
DZ = {"e2_dead_zone": 0.01}
DZ05 = {"e2_dead_zone": 0.05}
DZ2 = {"e2_dead_zone": 0.2}
BOUND = {"nn_weight_bound": 50.0, "mass_windup_limit": True}
BOUND20 = {"nn_weight_bound": 20.0, "mass_windup_limit": True}
NOADAPT = {"adaptation": False}
PE5_DER1 = {"pe_rate": 5.0, "pe_accel": "rate_derivative", "pe_filter_hz": 1.0}
SIGMA_NN = {"sigma_nn": 0.2}


def cfg(*parts):
    d = {}
    for p in parts:
        d.update(p)
    return d


CONFIGS = {
    "paper": cfg(TABLE2),
    "passive": {"law": "pi", "pi_dead_band": 10.0},
    "paper+pe": cfg(PE),
    "paper+pe_der": cfg(PE_DER),
    "paper+pe10": cfg(PE10),
    "paper+pe20": cfg(PE20),
    "paper+pe+dz": cfg(PE, DZ),
    "paper+pe+sigma": cfg(PE, SIGMA),
    "paper+pe+emod": cfg(PE, EMOD),
    "paper+pe+dz+fb": cfg(PE, DZ, FB),
    "paper+pe+sigma+fb": cfg(PE, SIGMA, FB),
    "paper+pe+dz+fball": cfg(PE, DZ, FB_ALL),
    "paper+all": cfg(PE, DZ, FB, BOUND),
    "paper+all_der": cfg(PE_DER, DZ, FB, BOUND),
    "paper+pe20_der": cfg(PE20_DER),
    "paper+pe20+dz05": cfg(PE20, DZ05),
    "paper+pe20+dz2": cfg(PE20, DZ2),
    "paper+pe20+sigma": cfg(PE20, SIGMA),
    "paper+pe20+emod": cfg(PE20, EMOD),
    "paper+pe20+fb": cfg(PE20, FB),
    "paper+pe20+fball": cfg(PE20, FB_ALL),
    "paper+pe20+dz2+fb": cfg(PE20, DZ2, FB),
    "paper+pe20+sigma+fb": cfg(PE20, SIGMA, FB),
    "paper+pe20+dz2+fb+bound": cfg(PE20, DZ2, FB, BOUND),
    "paper+pe20_der+dz2+fb+bound": cfg(PE20_DER, DZ2, FB, BOUND),
    "paper+pe20+bound20": cfg(PE20, BOUND20),
    "paper+pe20+noadapt": cfg(PE20, NOADAPT),
    "paper+pe20+signn": cfg(PE20, SIGMA_NN),
    "paper+pe5_der1+noadapt": cfg(PE5_DER1, NOADAPT),
    "paper+pe20+noadapt+fb": cfg(PE20, NOADAPT, FB),
    "paper+pe20+bound20+fb": cfg(PE20, BOUND20, FB),
    "fast+pe20+noadapt": cfg(FAST, PE20, NOADAPT),
    "fast+pe20": cfg(FAST, PE20),
    "fast+pe20+dz2+fb+bound": cfg(FAST, PE20, DZ2, FB, BOUND),
    "soft+pe20+dz2+fb+bound": cfg(SOFT, PE20, DZ2, FB, BOUND),
    "fast+pe20+noadapt+fb": cfg(FAST, PE20, NOADAPT, FB),
    "fast": cfg(FAST),
    "fast+pe": cfg(FAST, PE),
    "fast+pe+dz": cfg(FAST, PE, DZ),
    "fast+all": cfg(FAST, PE, DZ, FB, BOUND),
    "soft+all": cfg(SOFT, PE, DZ, FB, BOUND),
}

SCENARIOS = ["fig6a_tau3_flat", "table3_adaptive_flat", "fig6a_tau3", "table3_adaptive",
             "long200_roadB"]


def load_scenario(name):
    """The shipped scenario, or a variant built from one (never a held-out case)."""
    base = {"long200_roadB": "fig6a_tau3", "mass400_flat": "fig6a_tau3_flat",
            "fig6b_tau3_roadC": "fig6b_tau3"}.get(name, name)
    with open(os.path.join(ROOT, "scenarios", base + ".json")) as f:
        s = json.load(f)
    for fmu in s["fmus"]:
        fmu["path"] = os.path.join(ROOT, "target", "fmu", os.path.basename(fmu["path"]))
    if name == "long200_roadB":
        # 200 s on road B at constant mass and setpoint.
        s["stop_time"] = 200.0
        for sig in s["signals"]:
            if sig["to"] == "plant.m_s":
                sig.pop("table", None)
                sig["value"] = 300.0
        s["metrics"]["windows"] = [[0, 50], [50, 100], [100, 150], [150, 200]]
        s["metrics"]["events"] = [0]
        s["metrics"]["mass"]["stage_ends"] = [200]
    if name == "mass400_flat":
        s["stop_time"] = 10.0
        for sig in s["signals"]:
            if sig["to"] == "plant.m_s":
                sig.pop("table", None)
                sig["value"] = 400.0
        s["metrics"]["windows"] = [[0, 10]]
        s["metrics"]["events"] = [0]
        s["metrics"]["mass"]["stage_ends"] = [10]
    if name == "fig6b_tau3_roadC":
        for fmu in s["fmus"]:
            if fmu["name"] == "plant":
                fmu["parameters"]["road_class"] = "C"
    return s


def run(config, scen):
    params = CONFIGS[config]
    s = load_scenario(scen)
    ctrl = next(f for f in s["fmus"] if f["name"] == "controller")
    ctrl["parameters"].update(params)
    if params.get("pe_rate", 0) > 0 and params.get("pe_accel") == "a_s_input":
        s["connections"].append({"from": "plant.a_s", "to": "controller.a_s"})
    d = os.path.join(OUT, config, scen)
    os.makedirs(d, exist_ok=True)
    path = os.path.join(d, "scenario.json")
    with open(path, "w") as f:
        json.dump(s, f, indent=1)
    t0 = time.time()
    r = subprocess.run([HARNESS, "run", "-q", path, "--out", d], capture_output=True, text=True)
    m = metrics(d, s)
    m["wall_s"] = round(time.time() - t0, 2)
    m["exit"] = r.returncode
    m["stderr"] = r.stderr.strip()[-400:]
    with open(BUDGET, "a") as f:
        f.write(json.dumps({"config": config, "scenario": scen, "parameters": params,
                            "metrics": m}) + "\n")
    return m


def read_csv(path):
    with open(path) as f:
        rd = csv.reader(f)
        head = next(rd)
        cols = {h: [] for h in head}
        for row in rd:
            for h, v in zip(head, row):
                cols[h].append(float(v))
    return cols


def metrics(d, s):
    out = {}
    try:
        with open(os.path.join(d, "summary.json")) as f:
            summ = json.load(f)
    except FileNotFoundError:
        return {"error": "no summary"}
    met = summ.get("metrics", {})
    tr = next((t for t in met.get("tracking", []) if t["name"] == "delta"), None)
    if tr:
        out["rmse_raw"] = [w["rmse_mm"] for w in tr["raw"]["windows"]]
        out["rmse_lp"] = [w["rmse_mm"] for w in tr["lowpass"]["windows"]]
        out["conv_s"] = [e["convergence_time_s"] for e in tr["raw"]["events"]]
        out["rmse_all_raw"] = tr["raw"]["rmse_mm"]
    ms = met.get("mass")
    if ms:
        out["mass_err_kg"] = [st["max_abs_error_after_kg"] for st in ms["stages"]]
    air = met.get("air")
    if air:
        out["air_g"] = 1e3 * (air["inflated_kg"] + air["deflated_kg"])
    out["complete"] = summ.get("complete")
    out["error"] = summ.get("error")
    p = read_csv(os.path.join(d, "plant.csv"))
    c = read_csv(os.path.join(d, "controller.csv"))
    n = min(len(p["time"]), len(c["time"]))
    t = p["time"][:n]
    e1 = [p["delta"][k] - c["x_d"][k] for k in range(n)]
    events = s["metrics"]["events"] + [s["stop_time"]]
    ms_act = p.get("m_s") if "m_s" in p else None
    # Sink after each mass increase: events where the scenario's mass rises.
    table = next((g.get("table") for g in s["signals"] if g["to"] == "plant.m_s"), None)
    sinks = []
    if table:
        for (ta, ma), (tb, mb) in zip(table, table[1:]):
            if mb > ma:
                nxt = min([e for e in events if e > ta + 1e-9] + [s["stop_time"]])
                idx = [k for k in range(n) if ta <= t[k] < nxt]
                if idx:
                    h0 = p["delta"][idx[0]]
                    sinks.append(1e3 * max(h0 - p["delta"][k] for k in idx))
                else:
                    sinks.append(None)
    out["sink_mm"] = sinks
    # The same on the 0.5 Hz view (causal first-order low-pass of delta): on a road the
    # raw sample at the event carries road motion.
    if table:
        a = 1.0 - math.exp(-2.0 * math.pi * 0.5 * s["step"])
        lp = []
        y = p["delta"][0]
        for v in p["delta"][:n]:
            y += a * (v - y)
            lp.append(y)
        sl = []
        for (ta, ma), (tb, mb) in zip(table, table[1:]):
            if mb > ma:
                nxt = min([e for e in events if e > ta + 1e-9] + [s["stop_time"]])
                idx = [k for k in range(n) if ta <= t[k] < nxt]
                sl.append(1e3 * max(lp[idx[0]] - lp[k] for k in idx) if idx else None)
        out["sink_lp_mm"] = sl
    wrong = []
    for a, b in zip(events, events[1:]):
        w = 0
        for k in range(n):
            if a <= t[k] < b:
                if (p["mdot_out"][k] > 0 and e1[k] < -2e-3) or (p["mdot_in"][k] > 0 and e1[k] > 2e-3):
                    w += 1
        wrong.append(w * s["step"] * 1e3)
    out["wrong_ms"] = wrong
    # The same on the 0.5 Hz view of e1 (causal first-order): on a road the raw height
    # leaves the +-2 mm band by road motion alone.
    a = 1.0 - math.exp(-2.0 * math.pi * 0.5 * s["step"])
    y = e1[0]
    e1_lp = []
    for v in e1:
        y += a * (v - y)
        e1_lp.append(y)
    wrong_lp = []
    for lo_t, hi_t in zip(events, events[1:]):
        w = 0
        for k in range(n):
            if lo_t <= t[k] < hi_t:
                if (p["mdot_out"][k] > 0 and e1_lp[k] < -2e-3) or (p["mdot_in"][k] > 0 and e1_lp[k] > 2e-3):
                    w += 1
        wrong_lp.append(w * s["step"] * 1e3)
    out["wrong_lp_ms"] = wrong_lp
    mhat = c["m_s_hat"][1:n]
    lo_b, hi_b = 280.0, 380.0
    ctrl = next(f for f in s["fmus"] if f["name"] == "controller")
    lo_b = ctrl["parameters"].get("m_min", lo_b)
    hi_b = ctrl["parameters"].get("m_max", hi_b)
    if mhat and ctrl["parameters"].get("law", "adaptive") == "adaptive":
        out["bound_dist_kg"] = min(min(m - lo_b, hi_b - m) for m in mhat)
    return out


def fmt(v, nd=2):
    if v is None:
        return "-"
    if isinstance(v, list):
        return "/".join(fmt(x, nd) for x in v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        return f"{v:.{nd}f}"
    return str(v)


def table(configs, scens=None):
    # Metrics recomputed from the runs on disk (the budget file is the log of runs).
    rows = {}
    for c in configs:
        for sc in scens or SCENARIOS:
            d = os.path.join(OUT, c, sc)
            if os.path.exists(os.path.join(d, "scenario.json")):
                with open(os.path.join(d, "scenario.json")) as f:
                    rows[(c, sc)] = metrics(d, json.load(f))
    for scen in scens or SCENARIOS:
        print(f"\n### {scen}\n")
        print("| config | sink mm (0.5 Hz view) | conv s (raw, per event) | mass err kg (from 2 s) | bound dist kg | RMSE raw mm | RMSE 0.5 Hz mm | wrong-way ms (0.5 Hz view) | air g |")
        print("|---|---|---|---|---|---|---|---|---|")
        for c in configs:
            m = rows.get((c, scen))
            if not m:
                continue
            if m.get("error"):
                print(f"| {c} | failed: {m['error'][:80]} |")
                continue
            print("| " + " | ".join([c, fmt(m.get("sink_mm"), 1) + " (" + fmt(m.get("sink_lp_mm"), 1) + ")", fmt(m.get("conv_s"), 2),
                                     fmt(m.get("mass_err_kg"), 1), fmt(m.get("bound_dist_kg"), 1),
                                     fmt(m.get("rmse_raw"), 2), fmt(m.get("rmse_lp"), 2),
                                     fmt(m.get("wrong_ms"), 0) + " (" + fmt(m.get("wrong_lp_ms"), 0) + ")",
                                     fmt(m.get("air_g"), 1)]) + " |")


if __name__ == "__main__":
    args = sys.argv[1:]
    if args and args[0] == "--recompute":
        # Metrics of runs already on disk (no new run: not a budget entry).
        for c in args[1:]:
            for sc in (os.environ.get("SCENS") or ",".join(SCENARIOS)).split(","):
                d = os.path.join(OUT, c, sc)
                with open(os.path.join(d, "scenario.json")) as f:
                    s = json.load(f)
                print(c, sc, json.dumps(metrics(d, s).get("sink_mm")))
        sys.exit(0)
    if args and args[0] == "--table":
        scens = os.environ.get("SCENS")
        table(args[1:], scens.split(",") if scens else None)
        sys.exit(0)
    scens = os.environ.get("SCENS")
    scens = scens.split(",") if scens else SCENARIOS
    for c in args:
        for sc in scens:
            m = run(c, sc)
            print(c, sc, json.dumps({k: m.get(k) for k in ("sink_mm", "conv_s", "mass_err_kg", "bound_dist_kg", "rmse_lp", "wrong_ms", "error")}), flush=True)
