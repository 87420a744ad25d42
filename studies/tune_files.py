#!/usr/bin/env python3
"""Writes the tune files of issue 13 (studies/tune_*.json) from one definition: the cases,
the collected metrics and the objective are the same for every law; only the searched
parameters and the fixed switches differ. Run it after changing anything here:

    python3 studies/tune_files.py            # rewrites studies/tune_*.json

Tuning seeds: road seed 1 (the shipped scenarios') plus 6 and 7. Held out, never run by a
tune: road seeds 2-5, drift200_tau3, fig6b_tau3_roadC, mass400_tau3_flat (and fig6b).
"""
import json
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
SEED = 13
# Road seeds the tune runs (the shipped scenarios use 1); 2-5 are held out.
TUNE_SEEDS = [1, 6, 7]
HELD_OUT_SEEDS = [2, 3, 4, 5]
assert not set(TUNE_SEEDS) & set(HELD_OUT_SEEDS)
# The paper preset's raw Table 3 road-B RMSE per window (mm) on each tuning seed: the
# "no worse than the paper preset" normalisers (harness run of table3_adaptive with
# plant.road_seed = k, gains = "paper").
PAPER_RAW = {
    1: [4.570, 4.559, 4.426, 5.089, 8.612],
    6: [5.388, 4.127, 4.853, 5.298, 7.521],
    7: [5.260, 5.241, 3.661, 5.609, 7.479],
}
# Paper's proposed Table 3 flat-road RMSE (mm): the flat targets.
PAPER_T3FLAT = [0.15, 2.80, 0.19, 6.86, 0.16]


def road_tag(seed):
    """Case-name suffix: seed 1 keeps the old names (f6road, t3road)."""
    return "" if seed == 1 else str(seed)


def cases():
    out = [
        {"name": "f6flat", "base": "../scenarios/fig6a_tau3_flat.json"},
        {"name": "t3flat", "base": "../scenarios/table3_adaptive_flat.json"},
    ]
    for s in TUNE_SEEDS:
        for stem, name in [("fig6a_tau3", "f6road"), ("table3_adaptive", "t3road")]:
            case = {"name": name + road_tag(s), "base": f"../scenarios/{stem}.json"}
            if s != 1:
                case["base"] = inline_seed(stem, s)
            out.append(case)
    return out


def inline_seed(stem, seed):
    """The shipped scenario with another road seed, inline (FMU paths relative to here)."""
    with open(os.path.join(HERE, "..", "scenarios", f"{stem}.json")) as f:
        scn = json.load(f)
    for fmu in scn["fmus"]:
        fmu["path"] = os.path.normpath(os.path.join("..", "scenarios", fmu["path"]))
        if fmu["name"] == "plant":
            fmu["parameters"]["road_seed"] = seed
    scn["description"] = f"{stem} with road seed {seed} (a tuning seed): " + scn["description"]
    return scn


def collect():
    c = []

    def add(name, case, ptr):
        c.append({"name": name, "case": case, "pointer": ptr})

    def fig6a(case):
        for e in range(5):
            add(f"{case}_settle{e}", case, f"/metrics/tracking/0/raw/events/{e}/max_abs_after_settle_mm")
            add(f"{case}_ww{e}", case, f"/metrics/tracking/0/raw/events/{e}/wrong_way_s")
        for e in (1, 2):
            add(f"{case}_sink{e}", case, f"/metrics/tracking/0/raw/events/{e}/sink_mm")
        for s in range(5):
            add(f"{case}_merr{s}", case, f"/metrics/mass/stages/{s}/max_abs_error_after_kg")
        add(f"{case}_bound", case, "/metrics/mass/bounds/min_distance_kg")

    def table3(case):
        for w in range(5):
            add(f"{case}_raw{w}", case, f"/metrics/tracking/0/raw/windows/{w}/rmse_mm")
            add(f"{case}_lp{w}", case, f"/metrics/tracking/0/lowpass/windows/{w}/rmse_mm")
        add(f"{case}_merr", case, "/metrics/mass/windows/0/max_abs_error_kg")
        add(f"{case}_bound", case, "/metrics/mass/bounds/min_distance_kg")

    fig6a("f6flat")
    for s in TUNE_SEEDS:
        fig6a("f6road" + road_tag(s))
    table3("t3flat")
    for s in TUNE_SEEDS:
        table3("t3road" + road_tag(s))
    return c


def pos(x):
    return f"max(0.0, {x})"


def objectives():
    j_flat = " + ".join(
        [pos(f"f6flat_settle{e} - 1.0") for e in range(5)]
        + [pos(f"f6flat_merr{s} - 1.0") for s in range(5)]
        + [pos(f"f6flat_sink{e} - 6.0") + "/6.0" for e in (1, 2)]
        + [pos(f"f6flat_ww{e} - 0.05") + "/0.05" for e in range(5)]
    )
    j_t3flat = " + ".join(pos(f"t3flat_raw{w}/{v} - 1.0") for w, v in enumerate(PAPER_T3FLAT))
    objs = [{"name": "J_flat", "expr": j_flat}, {"name": "J_t3flat", "expr": j_t3flat}]
    per_seed = []
    for s in TUNE_SEEDS:
        f6, t3 = "f6road" + road_tag(s), "t3road" + road_tag(s)
        terms = (
            [pos(f"{f6}_merr{k} - 5.0") + "/5.0" for k in range(5)]
            + [pos(f"2.0 - {f6}_bound"), pos(f"2.0 - {t3}_bound"), pos(f"{t3}_merr - 5.0") + "/5.0"]
            + [pos(f"{t3}_lp0 - 1.0") + "/1.0", pos(f"{t3}_lp2 - 1.0") + "/1.0", pos(f"{t3}_lp4 - 3.0") + "/3.0"]
            + [pos(f"{t3}_raw{w}/{v} - 1.0") for w, v in enumerate(PAPER_RAW[s])]
        )
        name = f"J_road_s{s}"
        objs.append({"name": name, "expr": " + ".join(terms)})
        per_seed.append(name)
    # J_road: the mean over the tuning seeds (with one seed it was that seed's term).
    objs.append({"name": "J_road", "expr": f"({' + '.join(per_seed)})/{float(len(per_seed))}"})
    shape = (
        [f"f6flat_settle{e}" for e in range(5)]
        + [f"f6flat_merr{s}" for s in range(5)]
        + [f"t3flat_raw{w}/{v}" for w, v in enumerate(PAPER_T3FLAT)]
    )
    n = float(len(TUNE_SEEDS))
    for s in TUNE_SEEDS:
        f6, t3 = "f6road" + road_tag(s), "t3road" + road_tag(s)
        shape += [f"{t3}_lp{w}/{n}" for w in range(5)] + [f"{f6}_merr{k}/{5.0 * n}" for k in range(5)]
    objs.append({"name": "J_shape", "expr": " + ".join(shape)})
    objs.append({"name": "cost", "expr": "J_flat + J_t3flat + J_road + 0.01 * J_shape"})
    return objs


def param(name, low, high, scale="log"):
    return {"name": name, "target": {"parameter": f"controller.{name}"}, "low": low, "high": high, "scale": scale}


def fixed(name, value):
    return {"target": {"parameter": f"controller.{name}"}, "value": value}


# Budget: evaluations = population * (generations + 1), each running every case. The same
# evaluations x cases for every law (hmpc: split between its two damping models).
ADAPTIVE_BUDGET = (8, 3)  # 32 evaluations
HMPC_BUDGET = (8, 1)  # 16 + 16

COMMON = (
    "Each candidate runs the {n} tuning cases (fig6a_tau3 and table3_adaptive on the flat road and on road B "
    "seeds {seeds}, tau3) with the same controller parameters; the objective adds, per target of issue 13, "
    "how far the case misses it (0 when met; the road terms J_road_sK per seed, J_road their mean), plus 1 % of "
    "a shaping sum so the search keeps improving once targets are met. Held out (never run here): road seeds "
    "2-5, drift200_tau3, fig6b_tau3_roadC, mass400_tau3_flat, fig6b. Generated by studies/tune_files.py."
)


def tune_file(description, fixed_set, parameters, budget):
    pop, gens = budget
    return {
        "description": description + " " + COMMON.format(n=len(cases()), seeds=", ".join(map(str, TUNE_SEEDS))),
        "base": "../scenarios/fig6a_tau3_flat.json",
        "seed": SEED,
        "cases": cases(),
        "set": fixed_set,
        "collect": collect(),
        "objectives": objectives(),
        "tune": {"objective": "cost", "population": pop, "generations": gens, "parameters": parameters},
    }


# The refinement (issue 13, fourth stop): a compass search (`"method": "pattern"`) from each
# law's shipped tuned preset (ControllerParams::preset(Tuned), copied here exactly), the
# same budget for every law, over the same box as the swarm tunes above.
REFINE_EVALUATIONS = 256
REFINE_STEP = 0.125
PRESET = {
    "k1": 3.0,
    "k2": 29.67224466107989,
    "k3": 6.559598799561771,
    "k2_rough": 15.0,
    "k3_rough": 4.999999999999999,
    "lambda": 2.464260633566711e-06,
    "eps_r": 0.0010000000000000002,
    "pe_rate": 80.0,
    "e2_dead_zone": 0.10278291143755135,
    "meas_filter_hz": 0.5,
    "T_mpc": 0.06,
    "hmpc_N": 5,
    "hmpc_q": 100000000.00000018,
    "hmpc_r": 0.0010000000000000002,
    "hmpc_s": 0.0037094838449811683,
    "pi_kp": 74.70358434721909,
    "pi_ki": 86.0,
    "pi_dead_band": 0.0015407328331803573,
}


def refine_file(doc, law):
    """A swarm tune file turned into the pattern refinement from the preset."""
    doc = json.loads(json.dumps(doc))
    doc["description"] = (
        f"Issue 13: refinement of the {law} preset by a compass search from the shipped tuned values "
        f"({REFINE_EVALUATIONS} evaluations, first step {REFINE_STEP} of each log range; the same budget for "
        "every law) over the box of the swarm tune. " + doc["description"].split(". ", 1)[1]
    )
    # The scenarios pin gains = "paper", and a value equal to the FMU's start value (the
    # tuned preset's) pins nothing: without gains = "tuned" every parameter a poll leaves
    # at its start would run at the paper's value (docs/control.md section 9, precedence).
    doc["set"].append(fixed("gains", "tuned"))
    t = doc["tune"]
    del t["population"], t["generations"]
    t["method"] = "pattern"
    t["evaluations"] = REFINE_EVALUATIONS
    t["step"] = REFINE_STEP
    for prm in t["parameters"]:
        prm["start"] = PRESET[prm["name"]]
        assert prm["low"] <= prm["start"] <= prm["high"], prm
    return doc


def stage_best(stage_prefix, law_file):
    """The values of a stage's best evaluation (studies/tune_results/<stage><law>_best.json)."""
    with open(os.path.join(HERE, "tune_results", f"{stage_prefix}{law_file}_best.json")) as f:
        return json.load(f)["values"]


def stage1_best(law_file):
    return stage_best("refine_", law_file)


def move_bounds_out(prm, x):
    """Stage 2's rule: a bound within one first step of `x` (in the searched space) moves out
    by a factor of 2 (log) or half the range (linear); hmpc_N's integer box stays."""
    lo, hi = prm["low"], prm["high"]
    log = prm.get("scale") == "log"
    span = (math.log(hi) - math.log(lo)) if log else (hi - lo)
    near = lambda a, b: ((math.log(a) - math.log(b)) if log else (a - b)) < REFINE_STEP * span
    if near(x, lo) and prm["name"] != "hmpc_N":
        prm["low"] = lo / 2 if log else lo - (hi - lo) / 2
    if near(hi, x) and prm["name"] != "hmpc_N":
        prm["high"] = hi * 2 if log else hi + (hi - lo) / 2


def restart_from(doc, best):
    """`doc`'s search restarted at `best` (its values by parameter name), stage 2's bound
    rule applied to each parameter first."""
    for prm in doc["tune"]["parameters"]:
        x = best[prm["name"]]
        move_bounds_out(prm, x)
        prm["start"] = x
        assert prm["low"] <= x <= prm["high"], prm
    return doc


def refine2_file(stage1, law_file):
    """Stage 2: the same compass search from stage 1's best; a bound within one first step
    of that best (in the searched space) is moved out by a factor of 2, the same rule for
    every law."""
    doc = json.loads(json.dumps(stage1))
    best = stage1_best(law_file)
    doc["description"] = doc["description"].replace(
        "refinement of", "refinement, stage 2 (from stage 1's best, bounds moved out where it came within a step of one), of", 1
    )
    return restart_from(doc, best)


# Stage 3, baselines only: their compass searches converged (every step below min_step)
# after 128 evaluations in two stages where the adaptive law's used its 2 x 256, so the
# rest of the same budget (512 - 128 = 384) goes to a particle swarm over stage 2's box: a
# global search, the chance to leave the local optimum the compass search found.
BASELINE_SWARM = (16, 23)  # 16 x 24 = 384 evaluations


def swarm_rest_file(stage2):
    doc = json.loads(json.dumps(stage2))
    pop, gens = BASELINE_SWARM
    doc["description"] = doc["description"].replace(
        "refinement, stage 2", f"the rest of the budget, stage 3 ({pop * (gens + 1)}-evaluation particle swarm over stage 2's box)", 1
    )
    t = doc["tune"]
    for k in ("method", "evaluations", "step"):
        t.pop(k, None)
    t["population"], t["generations"] = pop, gens
    for prm in t["parameters"]:
        prm.pop("start", None)
    return doc


# Stage 4, baselines only: every law reads the measurement filter and roughness schedule
# of the tuned preset (meas_filter_hz, sched_*: shared fields), and the adaptive law's
# stage 2 moved meas_filter_hz from 0.5 to 0.707 Hz, after the baselines' stages 1-3 ran.
# So the baselines' compass search runs again from their adopted values (stage 1's best,
# which stages 2 and 3 did not beat), under the preset as shipped; its best is their
# preset. (Their stages 1-3 ran under the 0.5 Hz filter.)
def baseline_again_file(stage1, law_file):
    doc = json.loads(json.dumps(stage1))
    best = stage1_best(law_file)
    doc["description"] = doc["description"].replace(
        "refinement of", "refinement, stage 4 (again from the adopted values, under the shipped preset's 0.707 Hz measurement filter), of", 1
    )
    for prm in doc["tune"]["parameters"]:
        prm["start"] = best[prm["name"]]
    return doc


# Stage 5, every law, the same budget (REFINE_EVALUATIONS more each): the last fairness
# gap of stages 1-4 was that only the adaptive law searched the measurement filter's corner
# (meas_filter_hz), while the baselines ran under the adaptive law's choice. Here each
# baseline searches its own (pi_filter_hz, hmpc_filter_hz), from its adopted values (stage
# 4's start) and the adaptive law's box for the corner; the adaptive law goes on from stage 2's best
# (both its stages were still improving), its bounds moved out by stage 2's rule.
STAGE5_FILTER_BOX = (0.2, 1.6)
BASELINE_CORNER = {"pi": "pi_filter_hz", "hmpc_tanh": "hmpc_filter_hz"}



def stage_description(stage, law_file, what, source, evaluations=REFINE_EVALUATIONS):
    """A late stage's description: what it does, then the text of stage 1's after its first
    sentence (the fixed switches, the cases, the objective), taken from `source`, a stage
    file that still carries it (stages 1-4)."""
    label = "hmpc (tanh)" if law_file == "hmpc_tanh" else law_file
    rest = source["description"].split(" over the box of the swarm tune. ", 1)[1]
    return (
        f"Issue 13: stage {stage} of the {label} preset, a compass search of {evaluations} more "
        f"evaluations (the same for every law) {what}. " + rest
    )


def stage5_file(previous, law_file):
    """Stage 5 from `previous` (the adaptive law's stage 2 file, a baseline's stage 4 file)."""
    doc = json.loads(json.dumps(previous))
    if law_file == "adaptive":
        best, what = stage_best("refine2_", law_file), "from stage 2's best, bounds moved out by stage 2's rule"
    else:
        # The law's own corner field (pi_filter_hz, hmpc_filter_hz: docs/control.md section
        # 4), started at the corner it ran at before: the adaptive law's stage-2 choice.
        corner = BASELINE_CORNER[law_file]
        best = dict(stage_best("refine4_", law_file))
        best[corner] = stage_best("refine2_", "adaptive")["meas_filter_hz"]
        what = (
            f"from the adopted values, the law's own measurement-filter corner {corner} searched too "
            f"(box {STAGE5_FILTER_BOX[0]}-{STAGE5_FILTER_BOX[1]} Hz, the adaptive law's box for meas_filter_hz; "
            "start: the corner it ran at, the adaptive law's)"
        )
        doc["tune"]["parameters"].append(param(corner, *STAGE5_FILTER_BOX))
    doc["description"] = stage_description(5, law_file, what, previous)
    return restart_from(doc, best)


# Stage 6, every law, the same budget again: the wrong-way interlock (`wrong_way_band`,
# docs/control.md section 4c) is a new switch every law can use, so each law's compass
# search runs once more from its stage-5 best with the band searched too, from the same
# start (2 mm) over the same box. A law keeps the interlock only through its stage-6 best
# (its preset is the least cost of its last stage, as before).
STAGE6_BAND_BOX = (0.0005, 0.02)
STAGE6_BAND_START = 0.002
BASELINE_BAND = {"pi": "pi_wrong_way_band", "hmpc_tanh": "hmpc_wrong_way_band"}


def new_switch_file(stage, previous, law_file, source, field, box, start, what, unit, evaluations):
    """Stage `stage` from the previous stage's file `previous`, with a new switch searched
    too: the law's own `field` (its name per law), over `box` from `start` for every law;
    the rest starts at the previous stage's best. `source` gives the description's common
    text (stage 1's file)."""
    doc = json.loads(json.dumps(previous))
    best = dict(stage_best(f"refine{stage - 1}_", law_file))
    doc["description"] = stage_description(
        stage,
        law_file,
        f"from stage {stage - 1}'s best, {what} searched too (box "
        f"{box[0]}-{box[1]} {unit}, start {start} {unit} for every law)",
        source,
        evaluations,
    )
    best[field] = start
    doc["tune"]["parameters"].append(param(field, *box))
    for prm in doc["tune"]["parameters"]:
        prm["start"] = best[prm["name"]]
        assert prm["low"] <= prm["start"] <= prm["high"], prm
    return doc


def stage6_file(stage5, law_file, source):
    """Stage 6 from `stage5`; the law's own band field (the adaptive law's is the shared one),
    as for the filter corner."""
    band = BASELINE_BAND.get(law_file, "wrong_way_band")
    return new_switch_file(
        6, stage5, law_file, source, band, STAGE6_BAND_BOX, STAGE6_BAND_START,
        "the law's wrong-way interlock band", "m", REFINE_EVALUATIONS,
    )


# Stages 7 and 8, every law, twice stage 6's budget each (AGAIN_EVALUATIONS): the adaptive
# law's previous stage was still improving at its last evaluations, and the baselines'
# searches had converged (every step below min_step), so each law's compass search starts
# again from its previous stage's best with the first step reset, bounds moved out by stage
# 2's rule; no new parameter, the same box rule and budget for every law.
AGAIN_EVALUATIONS = 512


def again_file(stage, previous, law_file, source):
    """Stage `stage` (7 or 8) from the previous stage's file `previous`; `source` gives the
    description's common text (stage 1's file)."""
    doc = json.loads(json.dumps(previous))
    best = stage_best(f"refine{stage - 1}_", law_file)
    doc["description"] = stage_description(
        stage,
        law_file,
        f"from stage {stage - 1}'s best with the first step reset, bounds moved out by stage 2's rule",
        source,
        AGAIN_EVALUATIONS,
    )
    doc["tune"]["evaluations"] = AGAIN_EVALUATIONS
    return restart_from(doc, best)


# Stage 9, every law, the same budget as stages 7 and 8: the preview of the reference
# (`ref_lead`, docs/control.md section 4d) is a new switch every law can use, so each law's
# compass search runs once more from its stage-8 best with its own lead searched too, from
# the same start over the same box (log scale: a lead below the box's floor, 0.2 ms, moves
# the body by less than 0.005 mm at the reference's fastest 22 mm/s, so the floor is "off").
STAGE9_LEAD_BOX = (0.0002, 0.1)
STAGE9_LEAD_START = 0.005
BASELINE_LEAD = {"pi": "pi_ref_lead", "hmpc_tanh": "hmpc_ref_lead"}


def stage9_file(stage8, law_file, source):
    """Stage 9 from `stage8`, the law's own lead field."""
    lead = BASELINE_LEAD.get(law_file, "ref_lead")
    return new_switch_file(
        9, stage8, law_file, source, lead, STAGE9_LEAD_BOX, STAGE9_LEAD_START,
        "the law's preview of the reference", "s", AGAIN_EVALUATIONS,
    )


def files():
    pop, gens = ADAPTIVE_BUDGET
    n_eval = pop * (gens + 1)
    hp, hg = HMPC_BUDGET
    n_hmpc = hp * (hg + 1)
    adaptive = tune_file(
        f"Issue 13: the tuned preset of the adaptive law, {n_eval} evaluations ({pop} x {gens + 1}). "
        "Fixed (set): prediction-error term from the a_s input (5 Hz), filter on the feedback only, network "
        "weight bound 50 N, mass windup limit, roughness scheduling between 0.03 and 0.08 m/s (measured: flat "
        "road <= 0.027 m/s, road B 0.10-0.16 m/s), the default network (resources/rbf_network.json: measured "
        "against network_wide.json at the previous tuned set, docs/control.md section 9). Bounds widened where "
        "the 40-evaluation tune's best ended at one (k1, eps_r, pe_rate, meas_filter_hz, k2_rough, k3_rough), on that side.",
        [
            fixed("pe_accel", "a_s_input"),
            fixed("pe_filter_hz", 5.0),
            fixed("meas_filter_scope", "feedback"),
            fixed("nn_weight_bound", 50.0),
            fixed("mass_windup_limit", True),
            fixed("sched_r_lo", 0.03),
            fixed("sched_r_hi", 0.08),
            fixed("k1_rough", 1.0),
        ],
        # The previous tune's bounds, moved out on the side its best reached (k1, k2_rough,
        # pe_rate high; eps_r, k3_rough, meas_filter_hz low); k1_rough stays fixed at 1.
        [
            param("k1", 1.0, 6.0),
            param("k2", 15.0, 50.0),
            param("k3", 3.0, 20.0),
            param("k2_rough", 8.0, 50.0),
            param("k3_rough", 1.5, 12.0),
            param("lambda", 1e-6, 5e-6),
            param("eps_r", 1e-4, 3e-3),
            param("pe_rate", 20.0, 200.0),
            param("e2_dead_zone", 0.05, 0.4),
            param("meas_filter_hz", 0.2, 0.8),
        ],
        ADAPTIVE_BUDGET,
    )
    pi = tune_file(
        f"Issue 13: the pi baseline with the adaptive law's budget ({n_eval} evaluations x the same cases) and "
        "objective; the mass terms are constant for a law without a mass estimate.",
        [fixed("law", "pi")],
        [param("pi_kp", 5.0, 500.0), param("pi_ki", 0.5, 300.0), param("pi_dead_band", 0.0001, 0.005)],
        ADAPTIVE_BUDGET,
    )
    hmpc = {}
    for damping in ("linear", "tanh"):
        hmpc[damping] = tune_file(
            f"Issue 13: the hmpc baseline, damping model {damping}; the adaptive law's budget ({n_eval} "
            f"evaluations x the same cases) split between the two damping models: {n_hmpc} + {n_hmpc}. "
            "hmpc_N is an Integer (searched as a Real, rounded); the mass terms are constant for a law without a "
            "mass estimate.",
            [fixed("law", "hmpc"), fixed("hmpc_damping", damping)],
            [
                param("T_mpc", 0.01, 0.15),
                param("hmpc_N", 2, 7, "linear"),
                param("hmpc_q", 1e4, 1e9),
                param("hmpc_r", 1e-4, 1.0),
                param("hmpc_s", 1e-4, 1.0),
            ],
            HMPC_BUDGET,
        )
    out = {
        "tune_adaptive.json": adaptive,
        "tune_pi.json": pi,
        "tune_hmpc_linear.json": hmpc["linear"],
        "tune_hmpc_tanh.json": hmpc["tanh"],
        "refine_adaptive.json": refine_file(adaptive, "adaptive"),
        "refine_pi.json": refine_file(pi, "pi"),
        # hmpc: the preset's damping model (tanh) gets the whole budget.
        "refine_hmpc_tanh.json": refine_file(hmpc["tanh"], "hmpc (tanh)"),
    }
    for law in ("adaptive", "pi", "hmpc_tanh"):
        if os.path.exists(os.path.join(HERE, "tune_results", f"refine_{law}_best.json")):
            out[f"refine2_{law}.json"] = refine2_file(out[f"refine_{law}.json"], law)
            if law != "adaptive":
                out[f"refine3_{law}.json"] = swarm_rest_file(out[f"refine2_{law}.json"])
                out[f"refine4_{law}.json"] = baseline_again_file(out[f"refine_{law}.json"], law)
    for law, previous in (("adaptive", "refine2"), ("pi", "refine4"), ("hmpc_tanh", "refine4")):
        if os.path.exists(os.path.join(HERE, "tune_results", f"{previous}_{law}_best.json")):
            out[f"refine5_{law}.json"] = stage5_file(out[f"{previous}_{law}.json"], law)
        if os.path.exists(os.path.join(HERE, "tune_results", f"refine5_{law}_best.json")):
            out[f"refine6_{law}.json"] = stage6_file(out[f"refine5_{law}.json"], law, out[f"refine_{law}.json"])
        for stage in (7, 8):
            if os.path.exists(os.path.join(HERE, "tune_results", f"refine{stage - 1}_{law}_best.json")):
                out[f"refine{stage}_{law}.json"] = again_file(
                    stage, out[f"refine{stage - 1}_{law}.json"], law, out[f"refine_{law}.json"]
                )
        if os.path.exists(os.path.join(HERE, "tune_results", f"refine8_{law}_best.json")):
            out[f"refine9_{law}.json"] = stage9_file(out[f"refine8_{law}.json"], law, out[f"refine_{law}.json"])
    return out


if __name__ == "__main__":
    for name, doc in files().items():
        with open(os.path.join(HERE, name), "w") as f:
            json.dump(doc, f, indent=1)
            f.write("\n")
        print("wrote", os.path.join("studies", name))
