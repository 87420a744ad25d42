#!/usr/bin/env python3
"""Issue 13's held-out cases (never run by a tune) and the missing-accelerometer check,
run with the shipped `harness run` on copies of the shipped scenarios with only the named
parameters changed. Prints one JSON line per run (the figures of docs/control.md section 9)
and writes them to OUT/held_out.jsonl.

    python3 studies/held_out.py --out /tmp/held_out            # every case
    python3 studies/held_out.py --out /tmp/held_out --only noas  # one group
    python3 studies/held_out.py --out /tmp/x --only noas --set pe_smooth_hz=0  # one change

Groups: `heldout` (road seeds 2-5, drift200_tau3, fig6b_tau3_roadC, mass400_tau3_flat,
fig6b_tau3; paper and tuned; the tuned hmpc on seeds 2-5), `baselines` (the tuned hmpc and
pi on Table 3, flat and road B seed 1), `noas` (the tuned preset on the tuning cases with the a_s
connection removed: an unconnected accelerometer), `tuning` (the tuned preset on the tuning
cases, for reference). `--set NAME=VALUE` (repeatable) sets a controller parameter on every
selected run on top of its own (a JSON value, else a string), for the scans of
docs/control.md section 9. Needs target/release/harness and target/fmu (scripts/package).
"""
import argparse
import concurrent.futures as cf
import json
import os
import subprocess
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
HELD_OUT_SEEDS = [2, 3, 4, 5]


def runs():
    out = []

    def add(group, name, stem, ctrl=None, plant=None, drop_as=False):
        out.append(dict(group=group, name=name, stem=stem, ctrl=ctrl or {}, plant=plant or {}, drop_as=drop_as))

    for gains in ("paper", "tuned"):
        g = {"gains": gains}
        for k in HELD_OUT_SEEDS:
            add("heldout", f"fig6a_tau3__seed{k}__{gains}", "fig6a_tau3", g, {"road_seed": k})
            add("heldout", f"table3_adaptive__seed{k}__{gains}", "table3_adaptive", g, {"road_seed": k})
        for stem in ("drift200_tau3", "fig6b_tau3_roadC", "mass400_tau3_flat", "fig6b_tau3"):
            add("heldout", f"{stem}__{gains}", stem, g)
    for k in HELD_OUT_SEEDS:
        add("heldout", f"table3_hmpc__seed{k}__tuned", "table3_hmpc", {"gains": "tuned"}, {"road_seed": k})
    # The tuned baselines on the tuning cases' Table 3 (the adaptive law's comparison).
    for stem in ("table3_hmpc", "table3_hmpc_flat", "table3_pi", "table3_pi_flat"):
        add("baselines", f"{stem}__tuned", stem, {"gains": "tuned"})
    cases = [("fig6a_tau3_flat", {}), ("table3_adaptive_flat", {})]
    cases += [(s, {"road_seed": k}) for k in (1, 6, 7) for s in ("fig6a_tau3", "table3_adaptive")]
    for stem, plant in cases:
        tag = f"__seed{plant['road_seed']}" if plant else ""
        add("tuning", f"{stem}{tag}__tuned", stem, {"gains": "tuned"}, plant)
        add("noas", f"{stem}{tag}__tuned__no_a_s", stem, {"gains": "tuned"}, plant, drop_as=True)
    return out


def scenario(r):
    path = os.path.join(ROOT, "scenarios", r["stem"] + ".json")
    with open(path) as f:
        scn = json.load(f)
    for fmu in scn["fmus"]:
        fmu["path"] = os.path.normpath(os.path.join(ROOT, "scenarios", fmu["path"]))
        extra = r["ctrl"] if fmu["name"] == "controller" else r["plant"] if fmu["name"] == "plant" else {}
        fmu.setdefault("parameters", {}).update(extra)
    if r["drop_as"]:
        scn["connections"] = [c for c in scn["connections"] if c["to"] != "controller.a_s"]
    return scn


def figures(summary):
    m = summary["metrics"]
    f = {}
    mass = m.get("mass")
    if mass:
        f["mass_stage_max_err_kg"] = [round(s["max_abs_error_after_kg"], 2) for s in mass.get("stages", [])]
        f["mass_window_max_err_kg"] = [round(w["max_abs_error_kg"], 2) for w in mass.get("windows", [])]
        b = mass.get("bounds", {})
        f["bound_min_distance_kg"] = round(b["min_distance_kg"], 2) if b.get("min_distance_kg") is not None else None
        f["longest_pinned_s"] = b.get("longest_pinned_s")
    t = m["tracking"][0]
    for view in ("raw", "lowpass"):
        f[f"{view}_windows_mm"] = [round(w["rmse_mm"], 3) for w in t[view]["windows"]]
        ev = t[view].get("events", [])
        if ev and view == "raw":
            f["settle_max_mm"] = [round(e["max_abs_after_settle_mm"], 2) for e in ev]
            f["sink_mm"] = [None if e["sink_mm"] is None else round(e["sink_mm"], 2) for e in ev]
            f["wrong_way_ms"] = [round(1000 * e["wrong_way_s"]) for e in ev]
    return f


def run_one(r, out):
    d = os.path.join(out, r["name"])
    os.makedirs(out, exist_ok=True)
    sp = d + ".json"
    with open(sp, "w") as f:
        json.dump(scenario(r), f, indent=1)
    p = subprocess.run([os.path.join(ROOT, "target/release/harness"), "run", sp, "--out", d],
                       capture_output=True, text=True)
    log = p.stdout + p.stderr
    warnings = [line for line in log.splitlines() if "WARN" in line]
    rec = {"name": r["name"], "group": r["group"], "exit": p.returncode,
           "command": f"harness run {os.path.basename(sp)} (scenarios/{r['stem']}.json with controller {r['ctrl']}, plant {r['plant']}{', a_s unconnected' if r['drop_as'] else ''})",
           "warnings": warnings}
    if p.returncode == 0:
        with open(os.path.join(d, "summary.json")) as f:
            rec.update(figures(json.load(f)))
    else:
        rec["error"] = log[-500:]
    return rec


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("--only", default=None, help="heldout, baselines, noas or tuning")
    ap.add_argument("--match", default="", help="only runs whose name contains this")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="a controller parameter for every selected run")
    a = ap.parse_args()
    extra = {}
    for kv in a.set:
        name, sep, text = kv.partition("=")
        if not sep or not name:
            ap.error(f"--set takes NAME=VALUE, got {kv!r}")
        try:
            extra[name] = json.loads(text)
        except ValueError:
            extra[name] = text
    todo = [r for r in runs() if a.only in (None, r["group"]) and a.match in r["name"]]
    for r in todo:
        r["ctrl"] = dict(r["ctrl"], **extra)
    os.makedirs(a.out, exist_ok=True)
    with cf.ThreadPoolExecutor(a.jobs) as ex, open(os.path.join(a.out, "held_out.jsonl"), "w") as f:
        for rec in ex.map(lambda r: run_one(r, a.out), todo):
            line = json.dumps(rec)
            print(line, flush=True)
            f.write(line + "\n")


if __name__ == "__main__":
    sys.exit(main())
