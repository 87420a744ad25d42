//! REPORT.md. Every number in a table cell comes through [`Numbers`] (looked up in the
//! runs' JSON, recorded with its source); the text around the tables holds only scenario
//! settings and the paper's claims. The tables are written strictly in order, so the
//! recorded numbers follow the order of the cells.

use super::exec::RunData;
use super::numbers::{bench, calc_of, der, paper, sum, Entry, Numbers, Op, Src};
use super::plan::{RunSpec, MEAS_FILTER_HZ};
use serde::Serialize;
use serde_json::Value;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The line that holds the timing: the only line that differs between two invocations.
pub const TIMING_PREFIX: &str = "Wall time:";
/// Placeholder replaced by the timing line once everything else is done.
pub const TIMING_MARK: &str = "@@TIMING@@";

/// The paper's settle band and claims (scenarios.md section 4).
const CONVERGE_S: f64 = 2.0;
const MASS_BOUND_KG: f64 = 0.5;
const FORCE_BOUND_N: f64 = 20.0;

/// Table 3 of the paper: (window, RMSE baseline, RMSE proposed, improvement %, RT
/// baseline, RT proposed, RT improvement %).
#[allow(clippy::type_complexity)]
pub const PAPER_TABLE3: [(&str, f64, f64, f64, Option<f64>, Option<f64>, Option<f64>); 5] = [
    (
        "0-5 s",
        0.6273,
        0.1521,
        75.75,
        Some(0.2549),
        Some(0.1459),
        Some(42.76),
    ),
    (
        "5-10 s",
        7.3058,
        2.7969,
        61.72,
        Some(7.6781),
        Some(5.7588),
        Some(25.00),
    ),
    ("10-13 s", 0.2974, 0.1858, 37.53, None, None, None),
    (
        "13-15 s",
        17.0576,
        6.8637,
        59.76,
        Some(16.1348),
        Some(14.3173),
        Some(11.26),
    ),
    ("15-20 s", 1.0783, 0.1626, 84.92, None, None, None),
];

pub struct Ctx<'a> {
    pub runs: &'a BTreeMap<String, RunData>,
    pub specs: &'a [RunSpec],
    pub bench: &'a Value,
    pub provenance: &'a Value,
    pub quick_stop: Option<f64>,
    pub figures: &'a [String],
    pub threads: usize,
}

/// A verdict of one claim on one connection.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Holds,
    HoldsOnlyWithoutRoad,
    /// Meets the bound on road B but not on the flat road (a comparison can do that).
    HoldsOnlyWithRoad,
    DoesNotHold,
    NotMeasured,
}

impl Verdict {
    pub fn text(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::HoldsOnlyWithoutRoad => "holds only without road",
            Verdict::HoldsOnlyWithRoad => "holds on road B, not without road",
            Verdict::DoesNotHold => "does not hold",
            Verdict::NotMeasured => "not measured",
        }
    }
    fn of(flat: Option<bool>, road: Option<bool>) -> Verdict {
        match (flat, road) {
            (Some(true), Some(true)) => Verdict::Holds,
            (Some(true), Some(false)) => Verdict::HoldsOnlyWithoutRoad,
            (Some(false), Some(true)) => Verdict::HoldsOnlyWithRoad,
            (Some(false), _) => Verdict::DoesNotHold,
            (Some(true), None) | (None, _) => Verdict::NotMeasured,
        }
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct VerdictRow {
    pub claim: String,
    pub connection: String,
    pub runs: String,
    pub measure: String,
    pub without_road: String,
    pub with_road: String,
    pub verdict: Verdict,
    pub reason: String,
}

pub struct Report {
    pub markdown: String,
    pub entries: Vec<Entry>,
    pub verdicts: Vec<VerdictRow>,
    pub console: String,
}

fn table(md: &mut String, header: &[&str], rows: &[Vec<String>]) {
    let _ = writeln!(md, "| {} |", header.join(" | "));
    let _ = writeln!(md, "|{}", "---|".repeat(header.len()));
    for r in rows {
        let _ = writeln!(md, "| {} |", r.join(" | "));
    }
    md.push('\n');
}

/// Pointers into a run's summary.json.
fn p_window(track: usize, view: &str, w: usize, field: &str) -> String {
    format!("/metrics/tracking/{track}/{view}/windows/{w}/{field}")
}
fn p_event(track: usize, view: &str, e: usize) -> String {
    format!("/metrics/tracking/{track}/{view}/events/{e}/convergence_time_s")
}
fn p_whole(track: usize, view: &str) -> String {
    format!("/metrics/tracking/{track}/{view}/rmse_mm")
}
fn p_mass(s: usize, field: &str) -> String {
    format!("/metrics/mass/stages/{s}/{field}")
}
const P_ACCEL: &str = "/metrics/body_acceleration/rms_m_s2";
const P_AIR_IN: &str = "/metrics/air/inflated_kg";
const P_AIR_OUT: &str = "/metrics/air/deflated_kg";

fn grams(run: &str, pointer: &str) -> Src {
    calc_of(Op::Scale { factor: 1e3 }, vec![sum(run, pointer)])
}
fn air_total_g(run: &str) -> Src {
    calc_of(
        Op::Scale { factor: 1e3 },
        vec![calc_of(
            Op::Sum,
            vec![sum(run, P_AIR_IN), sum(run, P_AIR_OUT)],
        )],
    )
}

struct W<'n, 'a, 'r> {
    n: &'n mut Numbers<'a>,
    runs: &'r BTreeMap<String, RunData>,
    md: String,
}

impl W<'_, '_, '_> {
    fn count(&self, run: &str, pointer: &str) -> usize {
        self.runs
            .get(run)
            .and_then(|r| r.summary.pointer(pointer))
            .and_then(Value::as_array)
            .map_or(0, Vec::len)
    }
    fn has(&self, run: &str) -> bool {
        self.runs.contains_key(run)
    }
    fn ok(&self, src: &Src, pred: impl Fn(f64) -> bool) -> Option<bool> {
        self.n.value(src).map(pred)
    }
}

/// Which tracking entry is the controlled height: the files list it first.
const CONTROLLED: usize = 0;

fn conn_suffix(literal: bool) -> &'static str {
    if literal {
        "_literal"
    } else {
        ""
    }
}

pub fn write(ctx: &Ctx, numbers: &mut Numbers) -> Report {
    let mut w = W {
        n: numbers,
        runs: ctx.runs,
        md: String::new(),
    };
    let mut verdicts = Vec::new();
    header(&mut w, ctx);
    // The verdict table first (what a reader wants), then the evidence.
    for literal in [false, true] {
        verdict_table(&mut w, literal, ctx.quick_stop.is_some(), &mut verdicts);
    }
    passive(&mut w);
    why(&mut w);
    table3(&mut w);
    additions(&mut w);
    fig6_runs(&mut w);
    bench_section(&mut w, ctx);
    figures(&mut w, ctx);
    runs_list(&mut w, ctx);

    // The console summary: verdict first, the claim last (not cut).
    let mut console = String::new();
    let _ = writeln!(
        console,
        "{:<34} {:<13} {:<24} {:>9} {:>9}  claim [measure]",
        "verdict", "connection", "runs", "no road", "road B"
    );
    for v in &verdicts {
        let _ = writeln!(
            console,
            "{:<34} {:<13} {:<24} {:>9} {:>9}  {} [{}]",
            v.verdict.text(),
            v.connection,
            v.runs,
            v.without_road,
            v.with_road,
            v.claim,
            truncate(&v.measure, 70)
        );
    }
    Report {
        markdown: w.md,
        entries: std::mem::take(&mut w.n.entries),
        verdicts,
        console,
    }
}

fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        let t: String = s.chars().take(n - 3).collect();
        format!("{t}...")
    }
}

fn header(w: &mut W, ctx: &Ctx) {
    let p = ctx.provenance;
    let md = &mut w.md;
    md.push_str("# Reproduction of the paper's co-simulation study (Sensors 2024, 24, 156)\n\n");
    md.push_str(
        "Written by `harness reproduce` (`scripts/reproduce`); do not edit by hand. Every number in a \
         table comes from the runs of the invocation that wrote this file: `summary.json` next to it \
         lists each one with its source (a run's summary or derived metrics in `runs/`, the bench \
         results in `bench.json`, or the paper's Table 3), and a test checks them. Numbers in the text \
         are scenario settings or the paper's claims.\n\n",
    );
    if let Some(t) = ctx.quick_stop {
        let _ = writeln!(
            md,
            "**QUICK MODE: every run stopped at {t} s and the bench used only the held-out strokes, sampled at 1 kHz. \
             This is a test of the report, not the reproduction; windows beyond the stop time show `-`.**\n"
        );
    }
    md.push_str("## How this was produced\n\n");
    let s = |v: &Value| v.as_str().unwrap_or("unknown").to_string();
    let git = &p["git"];
    let changed = git["changed_files"].as_array().cloned().unwrap_or_default();
    let _ = writeln!(
        md,
        "- Commit: `{}`; tracked files that differ from it (report/ and out/ not counted): {}.",
        s(&git["commit"]),
        if changed.is_empty() {
            "none".to_string()
        } else {
            changed
                .iter()
                .map(|c| format!("`{}`", c.as_str().unwrap_or("")))
                .collect::<Vec<_>>()
                .join(", ")
        }
    );
    let t = &p["tools"];
    let _ = writeln!(
        md,
        "- Tools: harness {}, {}, {}, on {}-{}.",
        s(&t["harness"]),
        s(&t["rustc"]),
        s(&t["cargo"]),
        s(&t["os"]),
        s(&t["arch"])
    );
    for f in p["fmus"].as_array().cloned().unwrap_or_default() {
        let _ = writeln!(
            md,
            "- FMU `target/fmu/{}`: {}, GUID `{}`, {} bytes, FNV-1a-64 `{}`.",
            s(&f["file"]),
            s(&f["model_name"]),
            s(&f["guid"]),
            f["bytes"],
            s(&f["fnv1a64"])
        );
    }
    let net = &p["network"];
    let _ = writeln!(md, "- Network in the controller FMU (`resources/rbf_network.json`): {} neurons, {}; its description: \"{}\".",
        net["neurons"],
        if net["all_weights_zero"].as_bool() == Some(true) { "**all weights zero (untrained)**: F_delta_hat starts at 0 and only the online adaptation moves it" } else { "trained weights" },
        s(&net["description"]));
    // The set-up as the runs' summaries state it (not as this text assumes it).
    let distinct = |f: &dyn Fn(&Value) -> Option<String>| -> String {
        let mut v: Vec<String> = ctx.runs.values().filter_map(|r| f(&r.summary)).collect();
        v.sort();
        v.dedup();
        if v.is_empty() {
            "-".to_string()
        } else {
            v.join(", ")
        }
    };
    let step = distinct(&|s| s["step"].as_f64().map(|x| format!("{} ms", x * 1e3)));
    let coupling = distinct(&|s| {
        Some(format!(
            "{} ({})",
            s["coupling"]["scheme"].as_str()?,
            s["coupling"]["order"]
                .as_array()?
                .iter()
                .filter_map(Value::as_str)
                .collect::<Vec<_>>()
                .join(" then ")
        ))
    });
    let plant_param = |name: &'static str| {
        move |s: &Value| -> Option<String> {
            let v = &s["fmus"][0]["parameters"][name];
            Some(v.as_str().map_or_else(|| v.to_string(), str::to_string))
        }
    };
    let seeds = distinct(&plant_param("road_seed"));
    let roads = distinct(&plant_param("road_class"));
    let init = distinct(&plant_param("init_mode"));
    let _ = writeln!(md,
        "- Scenarios: the 36 files of `scenarios/` (see `scenarios/README.md`) run unchanged, plus the \
         variants and plant-only runs listed at the end. As their summaries state: communication step {step}; \
         coupling {coupling}; road class {roads}, road seed {seeds}; plant initialization {init}. The \
         scenario files set the disturbance 0.018 cos(0.01 t) bar/s (the plant-only runs: none) and \
         leave the damper at 0 A. The runs record fewer variables than the files' default (`record` list \
         in each run's `scenario.json`); recording does not change results.");
    md.push_str(
        "- Metrics (scenarios.md section 3, computed by the master): e1 = controlled height - x_d, \
         with x_d the controller's shaped reference; settle band 1 mm; RT = first time after which \
         |e1| stays within the band to the window's end (absolute, as in Table 3); convergence time = \
         time from an event until |e1| stays within the band to the next event; on road runs also a \
         second view of e1 low-pass filtered at 0.5 Hz (zero-phase Butterworth).\n",
    );
    let _ = writeln!(md, "- Per-run results (CSV, summary, the effective scenario `scenario.json` that `harness run` repeats) are in the runs folder of the invocation (default `out/reproduce/<run>/`); their summaries and derived metrics are copied to `report/runs/`.");
    let _ = writeln!(md, "- {TIMING_MARK}\n");
    let _ = ctx.threads;
}

/// The claims of scenarios.md section 4 on one connection.
fn verdict_table(w: &mut W, literal: bool, quick: bool, out: &mut Vec<VerdictRow>) {
    let c = conn_suffix(literal);
    let conn = if literal {
        "paper-literal"
    } else {
        "ride-height"
    };
    let mut rows: Vec<Vec<String>> = Vec::new();
    let push = |rows: &mut Vec<Vec<String>>,
                out: &mut Vec<VerdictRow>,
                claim: &str,
                measure: &str,
                runs: &str,
                flat: String,
                road: String,
                lp: String,
                v: Option<Verdict>,
                reason: &str| {
        // On the paper-literal connection the road also moves x1 = z_s with the hills.
        let literal_note = if literal
            && matches!(
                v,
                Some(Verdict::HoldsOnlyWithoutRoad | Verdict::DoesNotHold)
            )
            && road != "n/a"
        {
            "; with z_s as x1 the controller also follows the road's long hills (R8)"
        } else {
            ""
        };
        let reason = format!("{reason}{literal_note}");
        let reason = reason.trim_start_matches("; ");
        rows.push(vec![
            claim.to_string(),
            measure.to_string(),
            runs.to_string(),
            flat.clone(),
            road.clone(),
            lp,
            v.map_or(String::new(), |v| {
                format!(
                    "**{}**",
                    if quick { Verdict::NotMeasured } else { v }.text()
                )
            }),
            reason.to_string(),
        ]);
        if let Some(v) = v {
            let claim = if claim.is_empty() {
                out.last()
                    .map_or(String::new(), |r: &VerdictRow| r.claim.clone())
            } else {
                claim.to_string()
            };
            let v = if quick { Verdict::NotMeasured } else { v };
            out.push(VerdictRow {
                claim,
                connection: conn.to_string(),
                runs: runs.to_string(),
                measure: measure.to_string(),
                without_road: flat,
                with_road: road,
                verdict: v,
                reason: reason.to_string(),
            });
        }
    };

    // C1: convergence within 2 s after the setpoint events.
    for fig in ["fig6a", "fig6b", "table3"] {
        let mk = |w: &W, flat: bool, view: &str| -> Vec<Src> {
            let mut v = Vec::new();
            let names: Vec<String> = if fig == "table3" {
                vec![format!(
                    "table3_adaptive{c}{}",
                    if flat { "_flat" } else { "" }
                )]
            } else {
                ["tau1", "tau2", "tau3"]
                    .iter()
                    .map(|t| format!("{fig}_{t}{c}{}", if flat { "_flat" } else { "" }))
                    .collect()
            };
            for n in names {
                if !w.has(&n) {
                    continue;
                }
                // The setpoint events: t = 0 for fig6, 5 and 13 s for Table 3.
                let events: Vec<usize> = if fig == "table3" { vec![1, 2] } else { vec![0] };
                for e in events {
                    v.push(sum(&n, p_event(CONTROLLED, view, e)));
                }
            }
            v
        };
        let (f, r, l) = (
            mk(w, true, "raw"),
            mk(w, false, "raw"),
            mk(w, false, "lowpass"),
        );
        if f.is_empty() {
            continue;
        }
        let total = f.len();
        let count = |v: &Vec<Src>| calc_of(Op::CountLe { limit: CONVERGE_S }, v.clone());
        let worst = |v: &Vec<Src>| calc_of(Op::Max, v.clone());
        let fo = w.ok(&count(&f), |x| x as usize == total);
        let ro = w.ok(&count(&r), |x| x as usize == total);
        let verdict = Verdict::of(fo, ro);
        let runs = if fig == "table3" {
            format!("table3_adaptive{c}")
        } else {
            format!("{fig}_tau1..3{c}")
        };
        let what = if fig == "table3" {
            "the setpoint steps at 5 and 13 s"
        } else {
            "the +50 mm setpoint at t = 0"
        };
        // Is the delay what costs the 2 s? The no-delay run answers it.
        let no_delay = w.n.value(&sum(
            "fig6a_tau3_flat__no_delay",
            p_event(CONTROLLED, "raw", 0),
        ));
        let delay_part = if fig == "table3" {
            "Table 3 has no delay"
        } else if no_delay.is_none_or(|t| t > CONVERGE_S) {
            "the same without any delay (R5)"
        } else {
            "without the delay it converges in time (R5)"
        };
        // Table 3's step down: can one open deflating valve follow the shaped reference?
        let t3 = format!("table3_adaptive{c}_flat");
        let down_too_fast = matches!(
            (w.n.value(&der(&t3, "/reference_settle/2/max_fall_mm_s")), w.n.value(&der("valve_authority", "/valves/deflate_mean_rate_mm_s"))),
            (Some(x), Some(v)) if x > v
        );
        let down_fails =
            w.n.value(&sum(&t3, p_event(CONTROLLED, "raw", 2)))
                .is_none_or(|t| t > CONVERGE_S);
        let reason = match verdict {
            Verdict::Holds => String::new(),
            Verdict::HoldsOnlyWithoutRoad => "road-induced body motion the valves cannot follow (R1, R2)".to_string(),
            _ if fig == "table3" && down_fails && down_too_fast => "after the step down at 13 s the shaped reference falls faster than one fully open deflating valve lowers the body (R2, R7)".to_string(),
            _ => format!("the body lags the shaped reference while it moves and |e1| leaves the 1 mm band (R7); {delay_part}"),
        };
        let reason = reason.as_str();
        let cells = (
            w.n.cell(count(&f), 0),
            w.n.cell(count(&r), 0),
            w.n.cell(count(&l), 0),
        );
        push(
            &mut rows,
            out,
            "Height converges to the desired value within 2 s",
            &format!("{what}: events with convergence within 2 s, of {total}"),
            &runs,
            cells.0,
            cells.1,
            cells.2,
            Some(verdict),
            reason,
        );
        let cells = (
            w.n.cell_or(worst(&f), 2, "never"),
            w.n.cell_or(worst(&r), 2, "never"),
            w.n.cell_or(worst(&l), 2, "never"),
        );
        push(
            &mut rows,
            out,
            "",
            "worst convergence time (s; 0: never outside the 1 mm band)",
            &runs,
            cells.0,
            cells.1,
            cells.2,
            None,
            "",
        );
    }

    // C2: mass estimate within 0.5 kg from 2 s into each stage.
    for fig in ["fig6a", "fig6b"] {
        let srcs = |w: &W, flat: bool| -> Vec<Src> {
            let mut v = Vec::new();
            for t in ["tau1", "tau2", "tau3"] {
                let n = format!("{fig}_{t}{c}{}", if flat { "_flat" } else { "" });
                for s in 0..w.count(&n, "/metrics/mass/stages") {
                    v.push(sum(&n, p_mass(s, "max_abs_error_after_kg")));
                }
            }
            v
        };
        let (f, r) = (
            calc_of(Op::Max, srcs(w, true)),
            calc_of(Op::Max, srcs(w, false)),
        );
        let verdict = Verdict::of(
            w.ok(&f, |x| x <= MASS_BOUND_KG),
            w.ok(&r, |x| x <= MASS_BOUND_KG),
        );
        // R3: does the unmodelled force at rest account for the flat-road error?
        let run3 = "fig6a_tau3_flat";
        let n3 = w.count(run3, "/metrics/mass/stages");
        let explained = (0..n3).all(|k| {
            match (
                w.n.value(&sum(run3, p_mass(k, "error_at_end_kg"))),
                w.n.value(&der(
                    run3,
                    format!("/stage_end_force/{k}/equivalent_mass_kg"),
                )),
            ) {
                (Some(e), Some(q)) => (e - q).abs() <= 0.3 * e.abs().max(MASS_BOUND_KG),
                _ => false,
            }
        });
        let road_more = matches!((w.n.value(&f), w.n.value(&r)), (Some(a), Some(b)) if b > a);
        // The error at the stage ends: is it the convergence speed or a lasting offset?
        let ends = |w: &W, flat: bool| -> Src {
            let mut v = Vec::new();
            for t in ["tau1", "tau2", "tau3"] {
                let n = format!("{fig}_{t}{c}{}", if flat { "_flat" } else { "" });
                for s in 0..w.count(&n, "/metrics/mass/stages") {
                    v.push(sum(&n, p_mass(s, "error_at_end_kg")));
                }
            }
            calc_of(Op::MaxAbs, v)
        };
        let (ef, er) = (ends(w, true), ends(w, false));
        let slow_only = w.n.value(&ef).is_some_and(|x| x <= MASS_BOUND_KG);
        let reason = match verdict {
            Verdict::Holds => String::new(),
            Verdict::HoldsOnlyWithoutRoad => "road-induced motion enters the estimator (R1)".to_string(),
            _ if slow_only => format!(
                "on the flat road the estimate is within the bound at every stage end but needs longer than 2 s after a load change{}",
                if road_more { "; on the road, road motion enters the estimator (R1)" } else { "" }
            ),
            _ => format!(
                "at rest the damper force the tanh model misses reads as mass: it {} the flat-road error (R3){}",
                if explained { "accounts for" } else { "accounts for part of" },
                if road_more { "; road motion adds to it (R1)" } else { "" }
            ),
        };
        let reason = reason.as_str();
        let cells = (w.n.cell(f, 2), w.n.cell(r, 2));
        push(
            &mut rows,
            out,
            "Mass-estimate error bounded by 0.5 kg (Fig. 7)",
            "largest abs(m_s_hat - m_s) from 2 s into each stage (kg)",
            &format!("{fig}_tau1..3{c}"),
            cells.0,
            cells.1,
            "n/a".into(),
            Some(verdict),
            reason,
        );
        let cells = (w.n.cell(ef, 2), w.n.cell(er, 2));
        push(
            &mut rows,
            out,
            "",
            "largest abs(m_s_hat - m_s) at the stage ends (kg)",
            &format!("{fig}_tau1..3{c}"),
            cells.0,
            cells.1,
            "n/a".into(),
            None,
            "",
        );
    }

    // C3: |e1| settles within 1 mm after each transient at t1..t4.
    for fig in ["fig6a", "fig6b"] {
        let srcs = |w: &W, flat: bool, view: &str| -> Vec<Src> {
            let mut v = Vec::new();
            for t in ["tau1", "tau2", "tau3"] {
                let n = format!("{fig}_{t}{c}{}", if flat { "_flat" } else { "" });
                for e in 1..w.count(&n, "/metrics/tracking/0/raw/events") {
                    v.push(sum(&n, p_event(CONTROLLED, view, e)));
                }
            }
            v
        };
        let (f, r, l) = (
            srcs(w, true, "raw"),
            srcs(w, false, "raw"),
            srcs(w, false, "lowpass"),
        );
        let total = f.len();
        let settled = |v: &Vec<Src>| calc_of(Op::CountPresent, v.clone());
        let verdict = Verdict::of(
            w.ok(&settled(&f), |x| x as usize == total),
            w.ok(&settled(&r), |x| x as usize == total),
        );
        // R6: the first load increase, with the controller and with the valves shut.
        let deflates = w
            .n
            .value(&der(
                "fig6a_tau3_flat",
                "/mass_increase_response/0/max_duty_deflate",
            ))
            .is_some_and(|d| d > 0.5)
            && matches!(
                (w.n.value(&der("fig6a_tau3_flat", "/mass_increase_response/0/dip_e1_mm")), w.n.value(&der("mass_stages_passive", "/mass_step_response/0/dip_mm"))),
                (Some(c), Some(p)) if c < p
            );
        let reason = match verdict {
            Verdict::Holds => "",
            Verdict::HoldsOnlyWithoutRoad => "road-induced body motion (R1, R2)",
            _ if deflates => "after a heavier load the controller first opens the deflating valve and the body sinks further than with the valves shut (R6); the recovery outlasts the stage",
            _ => "the recovery after a load change outlasts the stage (R6)",
        };
        let cells = (
            w.n.cell(settled(&f), 0),
            w.n.cell(settled(&r), 0),
            w.n.cell(settled(&l), 0),
        );
        push(
            &mut rows,
            out,
            "Tracking error ultimately bounded by 1 mm after each transient at t1..t4",
            &format!(
                "transients after which abs(e1) settles within 1 mm before the next, of {total}"
            ),
            &format!("{fig}_tau1..3{c}"),
            cells.0,
            cells.1,
            cells.2,
            Some(verdict),
            reason,
        );
        let worst = |w: &W, flat: bool, view: &str| -> Src {
            let mut v = Vec::new();
            for t in ["tau1", "tau2", "tau3"] {
                let n = format!("{fig}_{t}{c}{}", if flat { "_flat" } else { "" });
                for k in 1..w.count(&n, "/metrics/tracking/0/raw/windows") {
                    v.push(sum(&n, p_window(CONTROLLED, view, k, "rmse_mm")));
                }
            }
            calc_of(Op::MaxPresent, v)
        };
        let (a, b, l) = (
            worst(w, true, "raw"),
            worst(w, false, "raw"),
            worst(w, false, "lowpass"),
        );
        let cells = (w.n.cell(a, 2), w.n.cell(b, 2), w.n.cell(l, 2));
        push(
            &mut rows,
            out,
            "",
            "largest RMSE of e1 over a stage after t1 (mm)",
            &format!("{fig}_tau1..3{c}"),
            cells.0,
            cells.1,
            cells.2,
            None,
            "",
        );
    }

    // C4: the network within 20 N, on the bench (Fig. 3) and under tau3 (Fig. 8).
    if !literal {
        let b0 =
            |set: &str, stage: &str, field: &str| bench(format!("/sets/{set}/{stage}/0/{field}"));
        let rms_all = |w: &W, set: &str| -> Src {
            let n =
                w.n.sources
                    .bench
                    .pointer(&format!("/sets/{set}/tanh_plus_network"))
                    .and_then(Value::as_array)
                    .map_or(0, Vec::len);
            calc_of(
                Op::Max,
                (0..n)
                    .map(|k| bench(format!("/sets/{set}/tanh_plus_network/{k}/rms_n")))
                    .collect(),
            )
        };
        let held = b0("held_out", "tanh_plus_network", "max_abs_n");
        let train = b0("training", "tanh_plus_network", "max_abs_n");
        let rms_h = rms_all(w, "held_out");
        let ok = |w: &W, s: &Src| w.ok(s, |x| x <= FORCE_BOUND_N);
        let all = [ok(w, &held), ok(w, &train), ok(w, &rms_h)];
        let verdict = if all.iter().any(|x| x.is_none()) {
            if all.iter().flatten().any(|x| !x) {
                Verdict::DoesNotHold
            } else {
                Verdict::NotMeasured
            }
        } else if all.iter().all(|x| *x == Some(true)) {
            Verdict::Holds
        } else {
            Verdict::DoesNotHold
        };
        let reason = match verdict {
            Verdict::Holds => "",
            _ if w.n.sources.bench.pointer("/network_all_weights_zero").and_then(Value::as_bool) == Some(true) => "the network in the FMU is untrained (all weights zero): the error is the tanh model's",
            _ => "the largest residuals sit where the network cannot follow (see the Fig. 3 section: where and at which velocity)",
        };
        let cells = (w.n.cell(held, 1), "n/a".to_string());
        push(
            &mut rows,
            out,
            "Network compensates the damper modelling error within 20 N (Fig. 3)",
            "bench, held-out strokes: max abs(F_m - F_tanh - F_delta_hat) at 0 A (N)",
            "bench",
            cells.0,
            cells.1,
            "n/a".into(),
            Some(verdict),
            reason,
        );
        let cells = (w.n.cell(train, 1), "n/a".to_string());
        push(
            &mut rows,
            out,
            "",
            "bench, training strokes: the same (N)",
            "bench",
            cells.0,
            cells.1,
            "n/a".into(),
            None,
            "",
        );
        let cells = (w.n.cell(rms_h, 1), "n/a".to_string());
        push(
            &mut rows,
            out,
            "",
            "bench, held-out strokes: largest RMS over the currents 0-3 A (N)",
            "bench",
            cells.0,
            cells.1,
            "n/a".into(),
            None,
            "",
        );

        let f8 = |run: &str, which: &str, field: &str| {
            der(run, format!("/damper_model_error/{which}/{field}"))
        };
        let (fm, rm) = (
            f8("fig6a_tau3_flat", "tanh_plus_network", "max_abs_n"),
            f8("fig6a_tau3", "tanh_plus_network", "max_abs_n"),
        );
        let verdict = Verdict::of(
            w.ok(&fm, |x| x <= FORCE_BOUND_N),
            w.ok(&rm, |x| x <= FORCE_BOUND_N),
        );
        let reduces = matches!(
            (w.n.value(&f8("fig6a_tau3", "tanh_plus_network", "rms_n")), w.n.value(&f8("fig6a_tau3", "tanh_alone", "rms_n"))),
            (Some(a), Some(b)) if a < b
        );
        // Where do the peaks sit? Inside or outside the bench strokes' deflection range,
        // and at which deflection rate.
        let g = |w: &W, r: &str, f: &str| {
            w.n.value(&der(r, format!("/damper_model_error/by_bench_range/{f}")))
        };
        let range_cause = |w: &W, r: &str| matches!((g(w, r, "inside_max_abs_n"), g(w, r, "outside_max_abs_n")), (Some(i), Some(o)) if i <= FORCE_BOUND_N && o > FORCE_BOUND_N);
        let reversal = |w: &W, r: &str| {
            w.n.value(&f8(r, "tanh_plus_network", "at_delta_dot_m_s"))
                .is_some_and(|v| v.abs() < 0.02)
        };
        let mut parts: Vec<String> = Vec::new();
        if !reduces {
            parts.push("the network's F_delta_hat does not lower the error: on the road the RMS error is larger with it than without (R4)".into());
        } else {
            parts.push("the network lowers the error (RMS row, R4) but not its peaks".into());
        }
        for (r, label) in [
            ("fig6a_tau3_flat", "without road"),
            ("fig6a_tau3", "on the road"),
        ] {
            if range_cause(w, r) {
                parts.push(format!("{label} the error stays within 20 N while the deflection is inside the training strokes' range and peaks where it leaves it after the load changes: the network extrapolates (range rows)"));
            } else if reversal(w, r) {
                parts.push(format!("{label} the largest error sits at a deflection-rate reversal (rate row): the seal friction's memory, which no function of (x, v, I) can follow"));
            }
        }
        let reason_text = parts.join("; ");
        let reason = match verdict {
            Verdict::Holds => "",
            _ => reason_text.as_str(),
        };
        let cells = (w.n.cell(fm, 1), w.n.cell(rm, 1));
        push(
            &mut rows,
            out,
            "... and under delays up to 30 ms (Fig. 8)",
            "fig6a, tau3: max abs(F_d - F_tanh - F_delta_hat) over the run (N)",
            "fig6a_tau3",
            cells.0,
            cells.1,
            "n/a".into(),
            Some(verdict),
            reason,
        );
        let cells = (
            w.n.cell(f8("fig6a_tau3_flat", "tanh_plus_network", "rms_n"), 1),
            w.n.cell(f8("fig6a_tau3", "tanh_plus_network", "rms_n"), 1),
        );
        push(
            &mut rows,
            out,
            "",
            "the same, RMS (N)",
            "fig6a_tau3",
            cells.0,
            cells.1,
            "n/a".into(),
            None,
            "",
        );
        let cells = (
            w.n.cell(
                f8("fig6a_tau3_flat", "tanh_plus_network", "at_delta_dot_m_s"),
                4,
            ),
            w.n.cell(f8("fig6a_tau3", "tanh_plus_network", "at_delta_dot_m_s"), 4),
        );
        push(
            &mut rows,
            out,
            "",
            "deflection rate where the largest error occurs (m/s)",
            "fig6a_tau3",
            cells.0,
            cells.1,
            "n/a".into(),
            None,
            "",
        );
        let split =
            |run: &str, f: &str| der(run, format!("/damper_model_error/by_bench_range/{f}"));
        let range = w
            .runs
            .get("fig6a_tau3")
            .and_then(|r| {
                let a = r
                    .derived
                    .pointer("/damper_model_error/by_bench_range/bench_range_mm")?
                    .as_array()?
                    .clone();
                Some(format!("{:.0} to {:.0} mm", a[0].as_f64()?, a[1].as_f64()?))
            })
            .unwrap_or_else(|| "?".into());
        for (f, what, d) in [
            ("inside_max_abs_n", format!("the same where the deflection is inside the training strokes' range, {range} (N)"), 1),
            ("outside_max_abs_n", "... and where it is outside that range (N)".to_string(), 1),
            ("outside_share_percent", "share of the run outside that range (%)".to_string(), 1),
        ] {
            let cells = (w.n.cell(split("fig6a_tau3_flat", f), d), w.n.cell(split("fig6a_tau3", f), d));
            push(&mut rows, out, "", &what, "fig6a_tau3", cells.0, cells.1, "n/a".into(), None, "");
        }
        let cells = (
            w.n.cell(f8("fig6a_tau3_flat", "tanh_alone", "max_abs_n"), 1),
            w.n.cell(f8("fig6a_tau3", "tanh_alone", "max_abs_n"), 1),
        );
        push(
            &mut rows,
            out,
            "",
            "for scale: max abs(F_d - F_tanh), the tanh model alone (N)",
            "fig6a_tau3",
            cells.0,
            cells.1,
            "n/a".into(),
            None,
            "",
        );
    }

    // C5: Table 3, proposed vs baseline in every window.
    for base in ["hmpc", "pi"] {
        let pairs = |w: &W, flat: bool, view: &str, field: &str, idx: &[usize]| -> Src {
            let f = if flat { "_flat" } else { "" };
            let a = format!("table3_adaptive{c}{f}");
            let b = format!("table3_{base}{c}{f}");
            let mut v = Vec::new();
            for &k in idx {
                if k < w.count(&a, "/metrics/tracking/0/raw/windows") {
                    v.push(sum(&a, p_window(CONTROLLED, view, k, field)));
                    v.push(sum(&b, p_window(CONTROLLED, view, k, field)));
                }
            }
            calc_of(Op::CountLess, v)
        };
        let all = [0, 1, 2, 3, 4];
        let (f, r, l) = (
            pairs(w, true, "raw", "rmse_mm", &all),
            pairs(w, false, "raw", "rmse_mm", &all),
            pairs(w, false, "lowpass", "rmse_mm", &all),
        );
        let verdict = Verdict::of(
            w.ok(&f, |x| x as usize == all.len()),
            w.ok(&r, |x| x as usize == all.len()),
        );
        let reason = match verdict {
            Verdict::Holds => "",
            Verdict::HoldsOnlyWithoutRoad => "road-induced motion dominates both laws' errors (R1)",
            Verdict::HoldsOnlyWithRoad => {
                "on the flat road the other law is better in some window (Table 3 below)"
            }
            _ => "see the per-window Table 3 below",
        };
        let claim = if base == "hmpc" {
            "Table 3: the proposed law has a smaller RMSE than the baseline in every window"
        } else {
            "(not in the paper) the same against the pi law"
        };
        let cells = (w.n.cell(f, 0), w.n.cell(r, 0), w.n.cell(l, 0));
        push(
            &mut rows,
            out,
            claim,
            &format!("windows where adaptive has the smaller RMSE than {base}, of 5"),
            &format!("table3_*{c}"),
            cells.0,
            cells.1,
            cells.2,
            Some(verdict),
            reason,
        );
        let rt = [0, 1, 3];
        let (f, r, l) = (
            pairs(w, true, "raw", "rt_s", &rt),
            pairs(w, false, "raw", "rt_s", &rt),
            pairs(w, false, "lowpass", "rt_s", &rt),
        );
        let verdict = Verdict::of(
            w.ok(&f, |x| x as usize == rt.len()),
            w.ok(&r, |x| x as usize == rt.len()),
        );
        let reason = match verdict {
            Verdict::Holds => "",
            Verdict::HoldsOnlyWithoutRoad => "on the road neither law settles within 1 mm (R1)",
            Verdict::HoldsOnlyWithRoad => "on the flat road the other law settles earlier in some window (Table 3 below)",
            _ if w.n.value(&r) == Some(0.0) => "on the road the adaptive law does not settle within 1 mm in these windows (R1); flat: see Table 3 below",
            _ => "see the per-window Table 3 below",
        };
        let claim = if base == "hmpc" {
            "Table 3: ... and the shorter response time (0-5, 5-10, 13-15 s)"
        } else {
            "(not in the paper) the same against the pi law"
        };
        let cells = (w.n.cell(f, 0), w.n.cell(r, 0), w.n.cell(l, 0));
        push(
            &mut rows,
            out,
            claim,
            &format!("windows where adaptive settles earlier than {base} (never = later), of 3"),
            &format!("table3_*{c}"),
            cells.0,
            cells.1,
            cells.2,
            Some(verdict),
            reason,
        );
    }

    // For scale, beside the verdicts: the road alone, valves shut.
    if !literal {
        for (run, speed) in [("passive_road_40", "40"), ("passive_road_100", "100")] {
            if !w.has(run) {
                continue;
            }
            let cells = (
                w.n.cell(sum(run, p_whole(0, "raw")), 2),
                w.n.cell(sum(run, p_whole(0, "lowpass")), 2),
            );
            push(
                &mut rows,
                out,
                if speed == "40" {
                    "(for scale) the road alone, valves shut"
                } else {
                    ""
                },
                &format!("RMS deflection at {speed} km/h (mm)"),
                run,
                "n/a".into(),
                cells.0,
                cells.1,
                None,
                "",
            );
        }
    }

    let title = if literal {
        "## The same claims on the paper-literal connection (z_s -> x1, v_s -> x2)\n\n"
    } else {
        "## Verdicts: the paper's claims (scenarios.md section 4), ride-height connection (delta -> x1)\n\n"
    };
    w.md.push_str(title);
    if !literal {
        w.md.push_str(
            "Verdict rule: **holds** if the measure meets the paper's bound on the flat road and on \
             road class B (raw height), **holds only without road** if only on the flat road, **holds on \
             road B, not without road** for a comparison that goes the paper's way only on the road, \
             **does not hold** otherwise. The low-pass column is the second view of scenarios.md \
             section 3, shown but not used for the verdict. R1..R8 point at the measured reasons below. \
             For scale: on class B the passive suspension (valves shut) already deflects several \
             millimetres RMS, far above the paper's 1 mm band (the last rows of the table, and \"Road motion without control\").\n\n",
        );
    }
    table(
        &mut w.md,
        &[
            "claim",
            "measure",
            "runs",
            "without road",
            "road B",
            "road B, 0.5 Hz low-pass",
            "verdict",
            "reason",
        ],
        &rows,
    );
}

fn passive(w: &mut W) {
    w.md.push_str("## Road motion without control\n\n");
    w.md.push_str(
        "The plant alone, valves shut, 300 kg, damper at 0 A, no pressure disturbance, on road class B \
         (seed 1): what the road does to the suspension before any controller acts. The deflection is \
         what the ride-height sensor measures; the body height z_s also follows the road's long hills \
         (the paper-literal connection feeds it to the controller).\n\n",
    );
    let mut rows = Vec::new();
    for (run, speed) in [
        ("passive_road_40", "40 km/h"),
        ("passive_road_100", "100 km/h"),
    ] {
        if !w.has(run) {
            continue;
        }
        rows.push(vec![
            format!("`{run}`"),
            speed.to_string(),
            w.n.cell(sum(run, p_whole(0, "raw")), 2),
            w.n.cell(sum(run, p_whole(0, "lowpass")), 2),
            w.n.cell(sum(run, p_whole(1, "raw")), 2),
            w.n.cell(der(run, "/passive/rms_delta_dot_mm_s"), 1),
            w.n.cell(sum(run, P_ACCEL), 3),
        ]);
    }
    table(
        &mut w.md,
        &[
            "run",
            "speed",
            "RMS deflection (mm)",
            "RMS deflection, 0.5 Hz low-pass (mm)",
            "RMS body height z_s (mm)",
            "RMS deflection rate (mm/s)",
            "RMS body acceleration (m/s^2)",
        ],
        &rows,
    );
}

fn why(w: &mut W) {
    w.md.push_str("## Why the claims fail where they do (measured)\n\n");
    w.md.push_str(
        "Each row names the run that shows the reason. R1: road motion; R2: the valves' authority; \
         R3: the damper force the tanh model misses, read as mass; R4: the network on and off; \
         R5: the delay and its compensator; R6: the valves' first reaction to a heavier load; \
         R7: the shaped reference and the body's lag; R8: the paper-literal connection on the road.\n\n",
    );
    let mut rows: Vec<Vec<String>> = Vec::new();
    let row = |rows: &mut Vec<Vec<String>>,
               id: &str,
               what: &str,
               run_a: &str,
               a: String,
               run_b: &str,
               b: String| {
        rows.push(vec![
            id.to_string(),
            what.to_string(),
            run_a.to_string(),
            a,
            run_b.to_string(),
            b,
        ]);
    };
    // R1
    let a = w.n.cell(sum("fig6a_tau3_flat", p_whole(0, "raw")), 2);
    let b = w.n.cell(sum("fig6a_tau3", p_whole(0, "raw")), 2);
    row(
        &mut rows,
        "R1",
        "RMSE of e1 over the whole run (mm): flat road vs road B",
        "`fig6a_tau3_flat`",
        a,
        "`fig6a_tau3`",
        b,
    );
    let a = w.n.cell(sum("table3_adaptive_flat", p_whole(0, "raw")), 3);
    let b = w.n.cell(sum("table3_adaptive", p_whole(0, "raw")), 3);
    row(
        &mut rows,
        "R1",
        "the same for Table 3's adaptive run (mm)",
        "`table3_adaptive_flat`",
        a,
        "`table3_adaptive`",
        b,
    );
    let a = w.n.cell(sum("passive_road_40", p_whole(0, "raw")), 2);
    let b = w.n.cell(sum("passive_road_100", p_whole(0, "raw")), 2);
    row(
        &mut rows,
        "R1",
        "RMS deflection with the valves shut (mm), 40 vs 100 km/h",
        "`passive_road_40`",
        a,
        "`passive_road_100`",
        b,
    );
    // R2
    let a =
        w.n.cell(der("valve_authority", "/valves/inflate_mean_rate_mm_s"), 1);
    let b =
        w.n.cell(der("valve_authority", "/valves/deflate_mean_rate_mm_s"), 1);
    row(
        &mut rows,
        "R2",
        "body speed with one valve fully open (mm/s): inflating vs deflating",
        "`valve_authority`",
        a,
        "`valve_authority`",
        b,
    );
    let a =
        w.n.cell(der("passive_road_40", "/passive/rms_delta_dot_mm_s"), 1);
    let b =
        w.n.cell(der("passive_road_100", "/passive/rms_delta_dot_mm_s"), 1);
    row(
        &mut rows,
        "R2",
        "RMS deflection rate the road causes (mm/s), 40 vs 100 km/h",
        "`passive_road_40`",
        a,
        "`passive_road_100`",
        b,
    );
    // R3
    let stages = w.count("fig6a_tau3_flat", "/metrics/mass/stages");
    for s in 0..stages {
        let a =
            w.n.cell(sum("fig6a_tau3_flat", p_mass(s, "error_at_end_kg")), 2);
        let b = w.n.cell(
            der(
                "fig6a_tau3_flat",
                format!("/stage_end_force/{s}/equivalent_mass_kg"),
            ),
            2,
        );
        row(&mut rows, "R3", &format!("stage {}: m_s_hat - m_s at its end (kg) vs the mean of (F_d - F_tanh - F_delta_hat)/g over its last 0.5 s (kg)", s + 1), "`fig6a_tau3_flat`", a, "`fig6a_tau3_flat`", b);
    }
    // R4
    for (on, off, what) in [
        (
            "fig6a_tau3_flat",
            "fig6a_tau3_flat__no_network",
            "fig6a tau3 flat",
        ),
        ("fig6a_tau3", "fig6a_tau3__no_network", "fig6a tau3 road B"),
        (
            "table3_adaptive_flat",
            "table3_adaptive_flat__no_network",
            "Table 3 adaptive flat",
        ),
    ] {
        let a = w.n.cell(sum(on, p_whole(0, "raw")), 3);
        let b = w.n.cell(sum(off, p_whole(0, "raw")), 3);
        row(
            &mut rows,
            "R4",
            &format!("{what}: RMSE of e1 (mm), network on vs off"),
            &format!("`{on}`"),
            a,
            &format!("`{off}`"),
            b,
        );
        let mass = |w: &W, run: &str| {
            calc_of(
                Op::Max,
                (0..w.count(run, "/metrics/mass/stages"))
                    .map(|s| sum(run, p_mass(s, "max_abs_error_after_kg")))
                    .collect(),
            )
        };
        let (ma, mb) = (mass(w, on), mass(w, off));
        let a = w.n.cell(ma, 2);
        let b = w.n.cell(mb, 2);
        row(
            &mut rows,
            "R4",
            &format!("{what}: largest mass-estimate error (kg), network on vs off"),
            &format!("`{on}`"),
            a,
            &format!("`{off}`"),
            b,
        );
    }
    let a = w.n.cell(
        der("fig6a_tau3", "/damper_model_error/tanh_plus_network/rms_n"),
        1,
    );
    let b =
        w.n.cell(der("fig6a_tau3", "/damper_model_error/tanh_alone/rms_n"), 1);
    row(&mut rows, "R4", "fig6a tau3 road B: RMS damper-model error (N) with the network's F_delta_hat vs without it", "`fig6a_tau3`", a, "`fig6a_tau3`", b);
    // R5
    for (other, what) in [
        ("fig6a_tau3_flat__no_delay", "no delay"),
        (
            "fig6a_tau3_flat__no_compensator",
            "tau3 delay, compensator off (tau_k = 0)",
        ),
    ] {
        let a = w.n.cell(sum("fig6a_tau3_flat", p_whole(0, "raw")), 3);
        let b = w.n.cell(sum(other, p_whole(0, "raw")), 3);
        row(
            &mut rows,
            "R5",
            &format!("RMSE of e1 (mm): tau3 with its compensator vs {what}"),
            "`fig6a_tau3_flat`",
            a,
            &format!("`{other}`"),
            b,
        );
        let mass = |w: &W, run: &str| {
            calc_of(
                Op::Max,
                (0..w.count(run, "/metrics/mass/stages"))
                    .map(|s| sum(run, p_mass(s, "max_abs_error_after_kg")))
                    .collect(),
            )
        };
        let (ma, mb) = (mass(w, "fig6a_tau3_flat"), mass(w, other));
        let a = w.n.cell(ma, 2);
        let b = w.n.cell(mb, 2);
        row(
            &mut rows,
            "R5",
            &format!("largest mass-estimate error from 2 s into a stage (kg): tau3 vs {what}"),
            "`fig6a_tau3_flat`",
            a,
            &format!("`{other}`"),
            b,
        );
        let settled = |w: &W, run: &str| {
            calc_of(
                Op::CountPresent,
                (1..w.count(run, "/metrics/tracking/0/raw/events"))
                    .map(|e| sum(run, p_event(0, "raw", e)))
                    .collect(),
            )
        };
        let (sa, sb) = (settled(w, "fig6a_tau3_flat"), settled(w, other));
        let a = w.n.cell(sa, 0);
        let b = w.n.cell(sb, 0);
        row(&mut rows, "R5", &format!("transients at t1..t4 after which abs(e1) settles within 1 mm, of 4: tau3 vs {what}"), "`fig6a_tau3_flat`", a, &format!("`{other}`"), b);
    }
    // R6
    let n_ev = w
        .runs
        .get("fig6a_tau3_flat")
        .and_then(|r| r.derived["mass_increase_response"].as_array().map(Vec::len))
        .unwrap_or(0);
    for k in 0..n_ev {
        let t = w.runs["fig6a_tau3_flat"].derived["mass_increase_response"][k]["time"]
            .as_f64()
            .unwrap_or(0.0);
        let a = w.n.cell(
            der(
                "fig6a_tau3_flat",
                format!("/mass_increase_response/{k}/max_duty_deflate"),
            ),
            2,
        );
        let b = w.n.cell(
            der(
                "fig6a_tau3_flat",
                format!("/mass_increase_response/{k}/min_e1_mm"),
            ),
            2,
        );
        row(&mut rows, "R6", &format!("load increase at {t} s: largest deflating duty in the next second vs the lowest e1 then (mm; negative: body below x_d)"), "`fig6a_tau3_flat`", a, "`fig6a_tau3_flat`", b);
        // The same load change with the valves shut: how far the body sinks by itself.
        let passive = w.runs.get("mass_stages_passive").and_then(|r| {
            r.derived["mass_step_response"]
                .as_array()?
                .iter()
                .position(|e| e["time"].as_f64() == Some(t))
        });
        if let Some(j) = passive {
            let a = w.n.cell(
                der(
                    "fig6a_tau3_flat",
                    format!("/mass_increase_response/{k}/dip_e1_mm"),
                ),
                2,
            );
            let b = w.n.cell(
                der(
                    "mass_stages_passive",
                    format!("/mass_step_response/{j}/dip_mm"),
                ),
                2,
            );
            row(&mut rows, "R6", &format!("load increase at {t} s: how far the body sinks in the next second (mm), with the controller vs with the valves shut"), "`fig6a_tau3_flat`", a, "`mass_stages_passive`", b);
        }
    }
    // R7
    let a = w.n.cell(
        der("fig6a_tau3_flat", "/reference_settle/0/reference_settle_s"),
        2,
    );
    let b = w.n.cell(
        sum("fig6a_tau3_flat", p_window(0, "raw", 0, "max_abs_mm")),
        2,
    );
    row(&mut rows, "R7", "fig6a: time the shaped reference x_d needs to come within 1 mm of the 50 mm setpoint (s) vs the largest abs(e1) in 0-4 s (mm)", "`fig6a_tau3_flat`", a, "`fig6a_tau3_flat`", b);
    let a = w.n.cell(
        der(
            "table3_adaptive_flat",
            "/reference_settle/1/reference_settle_s",
        ),
        2,
    );
    let b = w.n.cell(
        sum("table3_adaptive_flat", p_window(0, "raw", 1, "max_abs_mm")),
        2,
    );
    row(
        &mut rows,
        "R7",
        "Table 3: the same after the step at 5 s (s) vs the largest abs(e1) in 5-10 s (mm)",
        "`table3_adaptive_flat`",
        a,
        "`table3_adaptive_flat`",
        b,
    );
    let a = w.n.cell(
        der("table3_adaptive_flat", "/reference_settle/1/max_rise_mm_s"),
        1,
    );
    let b =
        w.n.cell(der("valve_authority", "/valves/inflate_mean_rate_mm_s"), 1);
    row(&mut rows, "R7", "Table 3 step up at 5 s: fastest rise of x_d (mm/s) vs the body speed with the inflating valve fully open (mm/s)", "`table3_adaptive_flat`", a, "`valve_authority`", b);
    let a = w.n.cell(
        der("table3_adaptive_flat", "/reference_settle/2/max_fall_mm_s"),
        1,
    );
    let b =
        w.n.cell(der("valve_authority", "/valves/deflate_mean_rate_mm_s"), 1);
    row(&mut rows, "R7", "Table 3 step down at 13 s: fastest fall of x_d (mm/s) vs the body speed with the deflating valve fully open (mm/s)", "`table3_adaptive_flat`", a, "`valve_authority`", b);
    let a = w.n.cell(
        sum("table3_adaptive_flat", p_window(0, "raw", 3, "max_abs_mm")),
        2,
    );
    let b = w.n.cell_or(
        sum("table3_adaptive_flat", p_event(0, "raw", 2)),
        2,
        "never",
    );
    row(&mut rows, "R7", "Table 3 after the step down: largest abs(e1) in 13-15 s (mm) vs the convergence time after 13 s (s)", "`table3_adaptive_flat`", a, "`table3_adaptive_flat`", b);
    // R8
    let a = w.n.cell(sum("table3_adaptive", p_whole(0, "raw")), 2);
    let b =
        w.n.cell(sum("table3_adaptive_literal", p_whole(0, "raw")), 2);
    row(&mut rows, "R8", "Table 3 adaptive on road B: RMSE of the controlled height (mm), ride-height (delta) vs paper-literal (z_s)", "`table3_adaptive`", a, "`table3_adaptive_literal`", b);
    let a = w.n.cell(sum("passive_road_40", p_whole(0, "raw")), 2);
    let b = w.n.cell(sum("passive_road_40", p_whole(1, "raw")), 2);
    row(
        &mut rows,
        "R8",
        "valves shut, 40 km/h: RMS deflection vs RMS body height z_s (mm)",
        "`passive_road_40`",
        a,
        "`passive_road_40`",
        b,
    );
    table(
        &mut w.md,
        &["", "measure", "run", "value", "compared with", "value"],
        &rows,
    );
    let road_rate =
        w.n.value(&der("passive_road_40", "/passive/rms_delta_dot_mm_s"));
    let valve_rate =
        w.n.value(&der("valve_authority", "/valves/inflate_mean_rate_mm_s"));
    let faster = matches!((road_rate, valve_rate), (Some(r), Some(v)) if r > v);
    let _ = write!(w.md,
        "Reading the rows: R1-R2: the road's RMS deflection rate at 40 km/h is {} the body speed one \
         fully open valve gives, so the valves cannot follow the road-induced motion and no law on \
         them keeps the raw height within 1 mm on class B; the flat-road runs isolate everything \
         else. R3: at rest the estimator's force balance is S = F_as - F_tanh - F_delta_hat = \
         m_s g + (F_d - F_tanh - F_delta_hat), so whatever damper force the model misses at a \
         standstill (the accumulator's spring force at +50 mm, seal friction) shows up as mass. \
         R5: the delay's share is what changes when it is removed.\n\n",
        if faster { "larger than" } else { "not larger than" });
}

fn table3(w: &mut W) {
    w.md.push_str(
        "## Table 3: proposed (adaptive) vs baseline (hmpc), our runs beside the paper's\n\n",
    );
    w.md.push_str(
        "Same plant, same run set-up: 300 kg, no delay, setpoint 0 until 5 s, +50 mm at 5 s, 0 at 13 s; \
         the baseline is the hybrid-MPC surrogate of controller.md section 7. RMSE of e1 in mm, RT in s \
         (absolute time), improvement = (baseline - proposed) / baseline. The paper's plant is not \
         ours, so only the comparison within a row can agree, not the absolute values.\n\n",
    );
    for (suffix, title) in [
        ("", "Road class B at 40 km/h (the paper's run)"),
        ("_flat", "Flat road"),
        ("_literal", "Road class B, paper-literal connection"),
        ("_literal_flat", "Flat road, paper-literal connection"),
    ] {
        let a = format!("table3_adaptive{suffix}");
        let b = format!("table3_hmpc{suffix}");
        if !w.has(&a) || !w.has(&b) {
            continue;
        }
        let _ = writeln!(w.md, "### {title}\n");
        let views: &[&str] = if suffix.ends_with("flat") {
            &["raw"]
        } else {
            &["raw", "lowpass"]
        };
        for view in views {
            if *view == "lowpass" {
                w.md.push_str("Second view, e1 low-pass filtered at 0.5 Hz:\n\n");
            }
            let mut rows = Vec::new();
            for (k, p) in PAPER_TABLE3.iter().enumerate() {
                let rm = |run: &str| sum(run, p_window(CONTROLLED, view, k, "rmse_mm"));
                let rt = |run: &str| sum(run, p_window(CONTROLLED, view, k, "rt_s"));
                let mut r = vec![p.0.to_string()];
                r.push(w.n.cell(rm(&b), 3));
                r.push(w.n.cell(rm(&a), 3));
                r.push(w.n.cell(calc_of(Op::Improvement, vec![rm(&b), rm(&a)]), 1));
                r.push(w.n.cell(paper(format!("Table 3 {} RMSE baseline", p.0), p.1), 4));
                r.push(w.n.cell(paper(format!("Table 3 {} RMSE proposed", p.0), p.2), 4));
                r.push(w.n.cell(paper(format!("Table 3 {} RMSE improvement %", p.0), p.3), 2));
                r.push(w.n.cell_or(rt(&b), 3, "never"));
                r.push(w.n.cell_or(rt(&a), 3, "never"));
                r.push(w.n.cell(calc_of(Op::Improvement, vec![rt(&b), rt(&a)]), 1));
                for (v, what) in [
                    (p.4, "RT baseline"),
                    (p.5, "RT proposed"),
                    (p.6, "RT improvement %"),
                ] {
                    r.push(match v {
                        Some(v) => w.n.cell(
                            paper(format!("Table 3 {} {what}", p.0), v),
                            if what.ends_with('%') { 2 } else { 4 },
                        ),
                        None => "-".to_string(),
                    });
                }
                rows.push(r);
            }
            table(
                &mut w.md,
                &[
                    "window",
                    "RMSE hmpc",
                    "RMSE adaptive",
                    "improvement %",
                    "paper: RMSE baseline",
                    "paper: RMSE proposed",
                    "paper: improvement %",
                    "RT hmpc",
                    "RT adaptive",
                    "RT improvement %",
                    "paper: RT baseline",
                    "paper: RT proposed",
                    "paper: RT improvement %",
                ],
                &rows,
            );
        }
    }
    w.md.push_str("### All three laws: tracking, ride comfort and air use\n\n");
    w.md.push_str("RMSE of e1 per window (mm), RMS body acceleration a_s over the run (m/s^2), air mass inflated and deflated (g).\n\n");
    let mut rows = Vec::new();
    for suffix in ["", "_flat", "_literal", "_literal_flat"] {
        for law in ["adaptive", "hmpc", "pi"] {
            let run = format!("table3_{law}{suffix}");
            if !w.has(&run) {
                continue;
            }
            let mut r = vec![format!("`{run}`")];
            for k in 0..5 {
                r.push(w.n.cell(sum(&run, p_window(CONTROLLED, "raw", k, "rmse_mm")), 3));
            }
            if !suffix.ends_with("flat") {
                r.push(w.n.cell(sum(&run, p_whole(CONTROLLED, "lowpass")), 3));
            } else {
                r.push("n/a".into());
            }
            r.push(w.n.cell(sum(&run, P_ACCEL), 3));
            r.push(w.n.cell(grams(&run, P_AIR_IN), 2));
            r.push(w.n.cell(grams(&run, P_AIR_OUT), 2));
            rows.push(r);
        }
    }
    table(
        &mut w.md,
        &[
            "run",
            "0-5 s",
            "5-10 s",
            "10-13 s",
            "13-15 s",
            "15-20 s",
            "whole run, 0.5 Hz low-pass",
            "RMS a_s",
            "air in (g)",
            "air out (g)",
        ],
        &rows,
    );
}

fn additions(w: &mut W) {
    w.md.push_str("## The additions of controller.md, off and on\n\n");
    let _ = writeln!(w.md,
        "Each addition changed alone on the run where it matters; \"without\" is the paper's law (for the \
         measurement filter, the default: no filter), \"with\" the addition (for the filter a first-order \
         low-pass on x1 and x2 at {MEAS_FILTER_HZ} Hz, below the body mode). The last column applies the \
         claim's bound (verdict table) to both values: where it reads \"fails -> meets\" or \"meets -> \
         fails\", the addition changes that verdict's test.\n");
    let mut rows: Vec<Vec<String>> = Vec::new();
    // One row: the sources off and on, and optionally the claim's bound applied to both.
    let mut row = |w: &mut W,
                   add: &str,
                   measure: &str,
                   off_run: &str,
                   off: Src,
                   on_run: &str,
                   on: Src,
                   decimals: usize,
                   missing: &str,
                   bound: Option<(&str, &dyn Fn(f64) -> bool)>| {
        let test = bound.map_or(String::new(), |(what, pred)| {
            let t = |s: &Src| match w.n.value(s) {
                Some(v) if pred(v) => "meets",
                Some(_) => "fails",
                None if missing == "never" => "fails",
                None => "?",
            };
            let (a, b) = (t(&off), t(&on));
            if a == b {
                format!("{a} {what} either way")
            } else {
                format!("{a} -> {b} {what}")
            }
        });
        let a = w.n.cell_or(off, decimals, missing);
        let b = w.n.cell_or(on, decimals, missing);
        rows.push(vec![
            add.to_string(),
            measure.to_string(),
            format!("`{off_run}`"),
            a,
            format!("`{on_run}`"),
            b,
            test,
        ]);
    };
    let mass = |w: &W, run: &str| {
        calc_of(
            Op::Max,
            (0..w.count(run, "/metrics/mass/stages"))
                .map(|s| sum(run, p_mass(s, "max_abs_error_after_kg")))
                .collect(),
        )
    };
    let settled = |w: &W, run: &str| {
        calc_of(
            Op::CountPresent,
            (1..w.count(run, "/metrics/tracking/0/raw/events"))
                .map(|e| sum(run, p_event(0, "raw", e)))
                .collect(),
        )
    };
    let beats = |run: &str, base: &str| {
        let mut v = Vec::new();
        for k in 0..5 {
            v.push(sum(run, p_window(0, "raw", k, "rmse_mm")));
            v.push(sum(base, p_window(0, "raw", k, "rmse_mm")));
        }
        calc_of(Op::CountLess, v)
    };
    let conv = |x: f64| x <= CONVERGE_S;
    let mass_ok = |x: f64| x <= MASS_BOUND_KG;
    let all5 = |x: f64| x == 5.0;
    let all4 = |x: f64| x == 4.0;

    // sign_width
    for (base, off) in [
        ("table3_adaptive_flat", "table3_adaptive_flat__sign0"),
        ("table3_adaptive", "table3_adaptive__sign0"),
    ] {
        row(
            w,
            if base == "table3_adaptive_flat" {
                "sign_width 2 mm (paper: sign(x1))"
            } else {
                ""
            },
            &format!("{base}: RMSE of e1 0-5 s (mm)"),
            off,
            sum(off, p_window(0, "raw", 0, "rmse_mm")),
            base,
            sum(base, p_window(0, "raw", 0, "rmse_mm")),
            3,
            "-",
            None,
        );
    }
    row(
        w,
        "",
        "Table 3 flat: windows with a smaller RMSE than hmpc, of 5",
        "table3_adaptive_flat__sign0",
        beats("table3_adaptive_flat__sign0", "table3_hmpc_flat"),
        "table3_adaptive_flat",
        beats("table3_adaptive_flat", "table3_hmpc_flat"),
        0,
        "-",
        Some(("the every-window claim", &all5)),
    );
    // static-balance start
    let (off, on) = (
        "table3_adaptive_flat__no_static_start",
        "table3_adaptive_flat",
    );
    row(
        w,
        "static-balance start (paper: m_s_hat0 = 330 kg)",
        "Table 3 flat: RMSE of e1 0-5 s (mm)",
        off,
        sum(off, p_window(0, "raw", 0, "rmse_mm")),
        on,
        sum(on, p_window(0, "raw", 0, "rmse_mm")),
        3,
        "-",
        None,
    );
    row(
        w,
        "",
        "Table 3 flat: largest abs(e1) 0-5 s (mm)",
        off,
        sum(off, p_window(0, "raw", 0, "max_abs_mm")),
        on,
        sum(on, p_window(0, "raw", 0, "max_abs_mm")),
        2,
        "-",
        None,
    );
    row(
        w,
        "",
        "Table 3 flat: air inflated 0-5 s (g)",
        off,
        calc_of(
            Op::Scale { factor: 1e3 },
            vec![sum(off, "/metrics/air/windows_inflated_kg/0/value")],
        ),
        on,
        calc_of(
            Op::Scale { factor: 1e3 },
            vec![sum(on, "/metrics/air/windows_inflated_kg/0/value")],
        ),
        2,
        "-",
        None,
    );
    let (off, on) = ("fig6a_tau3_flat__no_static_start", "fig6a_tau3_flat");
    row(
        w,
        "",
        "fig6a tau3 flat: convergence after t = 0 (s)",
        off,
        sum(off, p_event(0, "raw", 0)),
        on,
        sum(on, p_event(0, "raw", 0)),
        2,
        "never",
        Some(("the 2 s bound", &conv)),
    );
    row(
        w,
        "",
        "fig6a tau3 flat: stage 1 mass-estimate error from 2 s (kg)",
        off,
        sum(off, p_mass(0, "max_abs_error_after_kg")),
        on,
        sum(on, p_mass(0, "max_abs_error_after_kg")),
        2,
        "-",
        Some(("the 0.5 kg bound", &mass_ok)),
    );
    // anti-windup
    let (off, on) = ("fig6a_tau3_flat__no_anti_windup", "fig6a_tau3_flat");
    row(
        w,
        "anti-windup (paper: none)",
        "fig6a tau3 flat: RMSE of e1 (mm)",
        off,
        sum(off, p_whole(0, "raw")),
        on,
        sum(on, p_whole(0, "raw")),
        3,
        "-",
        None,
    );
    let (ma, mb) = (mass(w, off), mass(w, on));
    row(
        w,
        "",
        "fig6a tau3 flat: largest mass-estimate error from 2 s into a stage (kg)",
        off,
        ma,
        on,
        mb,
        2,
        "-",
        Some(("the 0.5 kg bound", &mass_ok)),
    );
    let (sa, sb) = (settled(w, off), settled(w, on));
    row(
        w,
        "",
        "fig6a tau3 flat: transients at t1..t4 settled within 1 mm, of 4",
        off,
        sa,
        on,
        sb,
        0,
        "-",
        Some(("the 1 mm claim", &all4)),
    );
    let (off, on) = (
        "table3_adaptive_flat__no_anti_windup",
        "table3_adaptive_flat",
    );
    row(
        w,
        "",
        "Table 3 flat: RMSE of e1 (mm)",
        off,
        sum(off, p_whole(0, "raw")),
        on,
        sum(on, p_whole(0, "raw")),
        3,
        "-",
        None,
    );
    row(
        w,
        "",
        "Table 3 flat: windows with a smaller RMSE than hmpc, of 5",
        off,
        beats(off, "table3_hmpc_flat"),
        on,
        beats(on, "table3_hmpc_flat"),
        0,
        "-",
        Some(("the every-window claim", &all5)),
    );
    // measurement filter (the addition is the variant here)
    for base in ["table3_adaptive", "fig6a_tau3"] {
        let on = format!("{base}__meas_filter");
        let first = if base == "table3_adaptive" {
            "measurement filter (paper: none)"
        } else {
            ""
        };
        row(
            w,
            first,
            &format!("{base} road B: air inflated + deflated (g)"),
            base,
            air_total_g(base),
            &on,
            air_total_g(&on),
            2,
            "-",
            None,
        );
        row(
            w,
            "",
            &format!("{base} road B: RMSE of e1 (mm)"),
            base,
            sum(base, p_whole(0, "raw")),
            &on,
            sum(&on, p_whole(0, "raw")),
            2,
            "-",
            None,
        );
        row(
            w,
            "",
            &format!("{base} road B: RMSE of e1, 0.5 Hz low-pass (mm)"),
            base,
            sum(base, p_whole(0, "lowpass")),
            &on,
            sum(&on, p_whole(0, "lowpass")),
            2,
            "-",
            None,
        );
        row(
            w,
            "",
            &format!("{base} road B: RMS body acceleration (m/s^2)"),
            base,
            sum(base, P_ACCEL),
            &on,
            sum(&on, P_ACCEL),
            3,
            "-",
            None,
        );
    }
    let (ma, mb) = (mass(w, "fig6a_tau3"), mass(w, "fig6a_tau3__meas_filter"));
    row(
        w,
        "",
        "fig6a_tau3 road B: largest mass-estimate error from 2 s into a stage (kg)",
        "fig6a_tau3",
        ma,
        "fig6a_tau3__meas_filter",
        mb,
        2,
        "-",
        Some(("the 0.5 kg bound", &mass_ok)),
    );
    let (ta, tb) = (
        mass(w, "table3_adaptive"),
        mass(w, "table3_adaptive__meas_filter"),
    );
    row(
        w,
        "",
        "table3_adaptive road B: largest mass-estimate error from 2 s (kg)",
        "table3_adaptive",
        ta,
        "table3_adaptive__meas_filter",
        tb,
        2,
        "-",
        Some(("the 0.5 kg bound", &mass_ok)),
    );
    table(
        &mut w.md,
        &[
            "addition",
            "measure",
            "without",
            "value",
            "with",
            "value",
            "claim's bound, without -> with",
        ],
        &rows,
    );
}

fn fig6_runs(w: &mut W) {
    w.md.push_str("## Fig. 6 and Fig. 7 runs: per stage\n\n");
    w.md.push_str(
        "Stages 0-4, 4-8, 8-12, 12-16, 16-20 s (mass 300/330/360/330/300 kg). RMSE of e1 (mm) raw and \
         on the 0.5 Hz low-pass view (road runs), the largest mass-estimate error from 2 s into a stage \
         (kg), RMS body acceleration (m/s^2), air inflated and deflated (g).\n\n",
    );
    let mut rows = Vec::new();
    for fig in ["fig6a", "fig6b"] {
        for suffix in ["", "_flat", "_literal", "_literal_flat"] {
            for tau in ["tau1", "tau2", "tau3"] {
                let run = format!("{fig}_{tau}{suffix}");
                if !w.has(&run) {
                    continue;
                }
                let mut r = vec![format!("`{run}`")];
                for k in 0..5 {
                    r.push(w.n.cell(sum(&run, p_window(0, "raw", k, "rmse_mm")), 2));
                }
                for k in 0..5 {
                    r.push(if suffix.ends_with("flat") {
                        "n/a".into()
                    } else {
                        w.n.cell(sum(&run, p_window(0, "lowpass", k, "rmse_mm")), 2)
                    });
                }
                let m = calc_of(
                    Op::Max,
                    (0..w.count(&run, "/metrics/mass/stages"))
                        .map(|s| sum(&run, p_mass(s, "max_abs_error_after_kg")))
                        .collect(),
                );
                r.push(w.n.cell(m, 2));
                r.push(w.n.cell(sum(&run, P_ACCEL), 3));
                r.push(w.n.cell(grams(&run, P_AIR_IN), 2));
                r.push(w.n.cell(grams(&run, P_AIR_OUT), 2));
                rows.push(r);
            }
        }
    }
    table(
        &mut w.md,
        &[
            "run",
            "RMSE 0-4",
            "4-8",
            "8-12",
            "12-16",
            "16-20",
            "low-pass 0-4",
            "4-8",
            "8-12",
            "12-16",
            "16-20",
            "mass error (kg)",
            "RMS a_s",
            "air in (g)",
            "air out (g)",
        ],
        &rows,
    );
}

fn bench_section(w: &mut W, ctx: &Ctx) {
    w.md.push_str("## Fig. 3: the network on the damper bench\n\n");
    let b = ctx.bench;
    let _ = writeln!(w.md,
        "The network the controller FMU ships, evaluated on bench data of the plant's default damper \
         ({}, plant.md 4b) driven by the strokes of scenarios.md section 2 ({} Hz, 3 cycles, the first \
         dropped), against the controller's nominal tanh model (sign_width 2 mm). Error = F_m - F_tanh - \
         F_delta_hat; max and RMS per current (N). Targets of controller.md section 5: max <= 20 N at 0 A, \
         RMS <= 20 N at every current, max at least halved at every current.{}\n",
        b["damper_model"].as_str().unwrap_or("?"),
        b["sample_rate_hz"].as_f64().unwrap_or(f64::NAN),
        if b["training_strokes_skipped"].as_bool() == Some(true) { " (Quick mode: training strokes skipped.)" } else { "" });
    let mut rows = Vec::new();
    for set in ["training", "held_out"] {
        let n = b
            .pointer(&format!("/sets/{set}/tanh"))
            .and_then(Value::as_array)
            .map_or(0, Vec::len);
        for k in 0..n {
            let p = |stage: &str, f: &str| bench(format!("/sets/{set}/{stage}/{k}/{f}"));
            rows.push(vec![
                set.replace('_', "-"),
                w.n.cell(p("tanh", "current_a"), 1),
                w.n.cell(p("tanh", "samples"), 0),
                w.n.cell(p("tanh", "max_abs_n"), 1),
                w.n.cell(p("tanh", "rms_n"), 1),
                w.n.cell(p("tanh_plus_network", "max_abs_n"), 1),
                w.n.cell(p("tanh_plus_network", "rms_n"), 1),
                w.n.cell(p("tanh_plus_network", "worst_displacement_mm"), 1),
                w.n.cell(p("tanh_plus_network", "worst_velocity_m_s"), 4),
            ]);
        }
    }
    table(
        &mut w.md,
        &[
            "strokes",
            "current (A)",
            "samples",
            "tanh alone: max",
            "tanh alone: RMS",
            "tanh + network: max",
            "tanh + network: RMS",
            "largest residual at x (mm)",
            "at v (m/s)",
        ],
        &rows,
    );
    for set in ["training", "held_out"] {
        if let Some(f) = b
            .pointer(&format!("/sets/{set}/target_failures"))
            .and_then(Value::as_array)
        {
            let _ = writeln!(
                w.md,
                "- Targets on the {} strokes: {}",
                set.replace('_', "-"),
                if f.is_empty() {
                    "met.".to_string()
                } else {
                    format!("not met ({} failures, listed in `bench.json`).", f.len())
                }
            );
        }
    }
    w.md.push('\n');
    for f in b["figures"].as_array().cloned().unwrap_or_default() {
        let f = f.as_str().unwrap_or("");
        let _ = writeln!(w.md, "![{f}]({f})\n");
    }
}

fn figures(w: &mut W, ctx: &Ctx) {
    w.md.push_str("## Figures\n\n");
    let caption = |f: &str| {
        match f {
        "fig6a.png" => "Fig. 6a: deflection under tau1..tau3 at 40 km/h, road B and flat, with the shaped reference.",
        "fig6b.png" => "Fig. 6b: the same at 100 km/h.",
        "fig7.png" => "Fig. 7: mass estimate and its error (fig6a runs; the paper's bound dashed).",
        "fig8.png" => "Fig. 8: damper force under tau3: true, the paper's tanh model, the controller's tanh model, and tanh + network; the error below.",
        "table3.png" => "Table 3 runs: the three laws on road B and flat.",
        "additions.png" => "Additions: the start-up with sign(x1) and with a wrong mass start; the paper-literal connection on the road.",
        _ => "",
    }
    };
    for f in ctx.figures {
        let _ = writeln!(w.md, "{}\n\n![{f}]({f})\n", caption(f));
    }
}

fn runs_list(w: &mut W, ctx: &Ctx) {
    w.md.push_str("## Runs\n\n");
    let mut rows = Vec::new();
    for s in ctx.specs {
        let complete = ctx.runs.get(&s.name).map(|r| r.complete());
        rows.push(vec![
            format!("`{}`", s.name),
            format!("`{}`", s.file_label()),
            s.changes_label(),
            match complete {
                Some(true) => "yes".into(),
                Some(false) => "**no**".into(),
                None => "not run".into(),
            },
        ]);
    }
    table(
        &mut w.md,
        &["run", "scenario", "changes", "complete"],
        &rows,
    );
}
