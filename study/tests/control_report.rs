//! The report's issue 13 parts: the targets of `claims.toml` get their verdicts from the
//! registry (a verdict flips when its number crosses the issue's threshold, per preset),
//! the tuned figures and the tuning trade-off figure are produced with titles that fit,
//! and missing or broken tune results give a message naming the file. Rendered from the
//! checked-in report's runs (`report/runs/`), no FMU needed.

use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::PathBuf;
use study::reproduce::exec::RunData;
use study::reproduce::report::{self, TargetVerdict, TargetVerdictRow};
use study::reproduce::{figures, numbers, plan, traces::Traces, tune_results};

mod written;

use written::Written;

fn root() -> PathBuf {
    study::package::workspace_root()
}

/// The checked-in report folder, without its robustness document (the sections under
/// test here do not read it).
fn checked_in() -> Written {
    let mut w = written::read_written(&root().join("report"));
    w.robustness = None;
    w
}

fn render(w: &Written, quick_stop: Option<f64>) -> report::Report {
    let figures: Vec<String> = vec!["fig6a_tuned.png".into(), "pareto.png".into()];
    written::render_written(w, quick_stop, &figures, report::TEMPLATE, report::CLAIMS)
        .unwrap_or_else(|e| panic!("{e}"))
}

fn target<'a>(rep: &'a report::Report, id: &str, measure: &str) -> &'a TargetVerdictRow {
    rep.targets
        .iter()
        .find(|t| t.id == id && t.measure.contains(measure))
        .unwrap_or_else(|| panic!("no target {id} with a measure containing {measure:?}"))
}

fn set(w: &mut Written, run: &str, file: &str, pointer: &str, v: Value) {
    let r = w
        .runs
        .get_mut(run)
        .unwrap_or_else(|| panic!("no run {run}"));
    let doc = if file == "summary" {
        &mut r.summary
    } else {
        &mut r.derived
    };
    *doc.pointer_mut(pointer)
        .unwrap_or_else(|| panic!("{run}.{file}: no {pointer}")) = v;
}

/// The tuned verdict of target `(id, measure)` (see [`target`]) when the checked-in
/// summary of `run` holds `v` at `pointer`.
fn tuned_verdict_with(
    (run, pointer): (&str, &str),
    v: Value,
    (id, measure): (&str, &str),
) -> Option<TargetVerdict> {
    let mut w = checked_in();
    set(&mut w, run, "summary", pointer, v);
    target(&render(&w, None), id, measure).verdict_tuned
}

#[test]
fn every_target_of_the_issue_has_a_computed_verdict_per_preset() {
    let w = checked_in();
    let rep = render(&w, None);
    let ids: Vec<&str> = rep.targets.iter().map(|t| t.id.as_str()).collect();
    for id in [
        "flat_convergence",
        "flat_mass",
        "flat_sink",
        "flat_wrong_way",
        "flat_table3",
        "road_mass",
        "road_bound",
        "road_lowpass",
        "road_raw_vs_paper",
        "road_vs_hmpc",
        "seed_mass",
        "seed_lowpass",
        "drift",
        "road_c",
        "mass400",
    ] {
        assert!(ids.contains(&id), "target {id} missing: {ids:?}");
    }
    // Each tuned-preset verdict agrees with its printed value and the issue's threshold.
    let sink = target(&rep, "flat_sink", "sink");
    let v: f64 = sink.tuned.parse().unwrap();
    assert_eq!(
        sink.verdict_tuned,
        Some(if v <= 6.0 {
            TargetVerdict::Met
        } else {
            TargetVerdict::NotMet
        })
    );
    // The comparison with the paper preset has no paper-preset verdict.
    let raw = target(&rep, "road_raw_vs_paper", "paper preset has the smaller");
    assert_eq!(raw.paper, "n/a");
    assert_eq!(raw.verdict_paper, None);
    assert!(raw.verdict_tuned.is_some());
    // Held-out cases are marked and in their own table, after the tuning cases.
    assert!(target(&rep, "drift", "200").held_out);
    assert!(!target(&rep, "flat_mass", "stage").held_out);
    let md = &rep.markdown;
    let a = md.find("### Issue 13's targets").unwrap();
    assert!(md[a..].contains("Held-out cases (never run by a tune):"));
    // The table shows the verdicts the summary lists.
    let row = md
        .lines()
        .find(|l| l.contains(&sink.measure))
        .expect("the sink row");
    assert!(
        row.contains(&format!("**{}**", sink.verdict_tuned.unwrap().text())),
        "{row}"
    );
    // Quick mode claims nothing.
    let quick = render(&w, Some(2.0));
    assert!(quick.targets.iter().all(|t| t
        .verdict_tuned
        .is_none_or(|v| v == TargetVerdict::NotMeasured)));
}

#[test]
fn a_target_verdict_flips_when_its_number_crosses_the_threshold() {
    let ev = "/metrics/tracking/0/raw/events";
    // Sink <= 6 mm: every event's sink set, the worst decides; per preset.
    let sink = |paper: f64, tuned: f64| {
        let mut w = checked_in();
        for (run, v) in [
            ("fig6a_tau3_flat", paper),
            ("fig6a_tau3_flat__tuned", tuned),
        ] {
            for k in 0..5 {
                set(
                    &mut w,
                    run,
                    "summary",
                    &format!("{ev}/{k}/sink_mm"),
                    json!(v),
                );
            }
        }
        let rep = render(&w, None);
        let t = target(&rep, "flat_sink", "sink").clone();
        assert_eq!(t.tuned, format!("{tuned:.1}"));
        (t.verdict_paper, t.verdict_tuned)
    };
    use TargetVerdict::{Met, NotMet};
    assert_eq!(sink(6.0, 5.9), (Some(Met), Some(Met)));
    assert_eq!(sink(6.1, 6.0), (Some(NotMet), Some(Met)));
    assert_eq!(sink(5.0, 6.1), (Some(Met), Some(NotMet)));

    // Wrong-way <= 50 ms, shown in ms from the summary's seconds.
    let ww = |s: f64| {
        let mut w = checked_in();
        for k in 0..5 {
            set(
                &mut w,
                "fig6a_tau3_flat__tuned",
                "summary",
                &format!("{ev}/{k}/wrong_way_s"),
                json!(if k == 2 { s } else { 0.0 }),
            );
        }
        let rep = render(&w, None);
        let t = target(&rep, "flat_wrong_way", "wrong way").clone();
        (t.tuned, t.verdict_tuned)
    };
    assert_eq!(ww(0.050), ("50".into(), Some(Met)));
    assert_eq!(ww(0.051), ("51".into(), Some(NotMet)));

    // Road B bound distance: more than 1 kg.
    let bound = |d: f64| {
        tuned_verdict_with(
            (
                "table3_adaptive__tuned",
                "/metrics/mass/bounds/min_distance_kg",
            ),
            json!(d),
            ("road_bound", "table3_adaptive"),
        )
    };
    assert_eq!(bound(1.01), Some(Met));
    assert_eq!(bound(1.0), Some(NotMet));

    // The 0.5 Hz windows: 15-20 s against 3.0 mm, 0-5 s against 1.0 mm.
    let lp = |k: usize, v: f64| {
        let window = ["0-5 s", "5-10 s", "10-13 s", "13-15 s", "15-20 s"][k];
        tuned_verdict_with(
            (
                "table3_adaptive__tuned",
                &format!("/metrics/tracking/0/lowpass/windows/{k}/rmse_mm"),
            ),
            json!(v),
            ("road_lowpass", window),
        )
    };
    assert_eq!(lp(4, 3.0), Some(Met));
    assert_eq!(lp(4, 3.01), Some(NotMet));
    assert_eq!(lp(0, 1.0), Some(Met));
    assert_eq!(lp(0, 1.01), Some(NotMet));

    // Flat Table 3 against the paper's proposed values (0.1626 mm in 15-20 s) and the tuned
    // hmpc: every window below both.
    let t3 = |v4: f64, hmpc4: f64| {
        let mut w = checked_in();
        let win = |k: usize| format!("/metrics/tracking/0/raw/windows/{k}/rmse_mm");
        for k in 0..5 {
            set(
                &mut w,
                "table3_adaptive_flat__tuned",
                "summary",
                &win(k),
                json!(0.001),
            );
            set(
                &mut w,
                "table3_hmpc_flat__tuned",
                "summary",
                &win(k),
                json!(5.0),
            );
        }
        set(
            &mut w,
            "table3_adaptive_flat__tuned",
            "summary",
            &win(4),
            json!(v4),
        );
        set(
            &mut w,
            "table3_hmpc_flat__tuned",
            "summary",
            &win(4),
            json!(hmpc4),
        );
        let rep = render(&w, None);
        (
            target(&rep, "flat_table3", "paper's proposed").clone(),
            target(&rep, "flat_table3", "tuned hmpc").verdict_tuned,
        )
    };
    let (paper, hmpc) = t3(0.1625, 5.0);
    assert_eq!(
        (paper.tuned.as_str(), paper.verdict_tuned, hmpc),
        ("5", Some(Met), Some(Met))
    );
    let (paper, hmpc) = t3(0.1626, 5.0);
    assert_eq!(
        (paper.tuned.as_str(), paper.verdict_tuned, hmpc),
        ("4", Some(NotMet), Some(Met))
    );
    assert!(paper.note.contains("15-20 s"), "{}", paper.note);
    let (_, hmpc) = t3(0.1, 0.1);
    assert_eq!(hmpc, Some(NotMet));

    // Road C: pinned at most 1 s, and the run must complete.
    let road_c = |pinned: f64, complete: bool| {
        let mut w = checked_in();
        let run = "fig6b_tau3_roadC__tuned";
        set(
            &mut w,
            run,
            "summary",
            "/metrics/mass/bounds/longest_pinned_s",
            json!(pinned),
        );
        set(&mut w, run, "summary", "/complete", json!(complete));
        let rep = render(&w, None);
        target(&rep, "road_c", "longest").verdict_tuned
    };
    assert_eq!(road_c(1.0, true), Some(Met));
    assert_eq!(road_c(1.001, true), Some(NotMet));
    assert_eq!(road_c(0.5, false), Some(NotMet));

    // 400 kg: exactly one warning.
    let warn = |n: u64| {
        tuned_verdict_with(
            ("mass400_tau3_flat__tuned", "/fmus/1/logged_warnings"),
            json!(n),
            ("mass400", "warnings"),
        )
    };
    assert_eq!(warn(1), Some(Met));
    assert_eq!(warn(0), Some(NotMet));
    assert_eq!(warn(2), Some(NotMet));
}

#[test]
fn every_target_number_is_a_recorded_cell_with_its_source() {
    let w = checked_in();
    let rep = render(&w, None);
    // The tuned column's text of each target is a recorded entry whose value formats to it.
    for t in &rep.targets {
        if t.tuned == "-" || t.tuned == "n/a" || t.tuned == "never" {
            continue;
        }
        assert!(
            rep.entries.iter().any(|e| e.text == t.tuned),
            "{}: {} is not a recorded number",
            t.id,
            t.tuned
        );
    }
    // The paper's Table 3 comes from claims.toml and is printed as before.
    let md = &rep.markdown;
    assert!(
        md.contains("| paper's Table 3, proposed | 0.1521 | 2.7969 | 0.1858 | 6.8637 | 0.1626 |")
    );
    assert!(md.contains("| 0-5 s |") && md.contains("| 0.6273 | 0.1521 | 75.75 |"));
}

/// A run with traces for the figures: a body at 50 mm, the paper preset 1 mm lower.
fn traced(name: &str, offset: f64) -> RunData {
    let n = 2000;
    let time: Vec<f64> = (0..n).map(|k| k as f64 * 1e-2).collect();
    let mut series = BTreeMap::new();
    let wave =
        |a: f64, f: f64| -> Vec<f64> { time.iter().map(|t| a * (f * t).sin()).collect::<Vec<_>>() };
    let add = |v: Vec<f64>, c: f64| v.into_iter().map(|x| x + c).collect::<Vec<_>>();
    series.insert(
        "plant.delta".to_string(),
        add(wave(0.002, 3.0), 0.05 - offset),
    );
    series.insert("controller.x_d".to_string(), vec![0.05; n]);
    series.insert("plant.m_s".to_string(), vec![300.0; n]);
    series.insert(
        "controller.m_s_hat".to_string(),
        add(wave(2.0, 0.5), 300.0 + offset),
    );
    series.insert("plant.F_d".to_string(), wave(300.0, 9.0));
    series.insert("controller.F_damper_model".to_string(), wave(280.0, 9.0));
    series.insert(
        "controller.F_delta_hat".to_string(),
        wave(10.0 + offset, 9.0),
    );
    let spec = plan::runs()
        .into_iter()
        .find(|s| s.name == name)
        .unwrap_or_else(|| panic!("{name} is not in the plan"));
    RunData {
        spec,
        summary: json!({"complete": true}),
        derived: json!({}),
        traces: Traces::from_series(time, series),
        dir: PathBuf::new(),
        seconds: 0.0,
    }
}

#[test]
fn the_tuned_figures_are_produced_with_titles_that_fit() {
    let mut runs = BTreeMap::new();
    for base in [
        "fig6a_tau3",
        "fig6a_tau3_flat",
        "fig6b_tau3",
        "fig6b_tau3_flat",
    ] {
        runs.insert(base.to_string(), traced(base, 0.001));
        let t = format!("{base}__tuned");
        runs.insert(t.clone(), traced(&t, 0.0));
    }
    let dir = std::env::temp_dir().join(format!("control-report-figures-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let queue = figures::build_all(&runs, &dir).unwrap();
    let names: Vec<&str> = queue.iter().map(|(_, n)| n.as_str()).collect();
    for f in [
        "fig6a_tuned.png",
        "fig6b_tuned.png",
        "fig7_tuned.png",
        "fig8_tuned.png",
    ] {
        assert!(names.contains(&f), "{f} not built: {names:?}");
    }
    for (fig, name) in queue.iter().filter(|(_, n)| n.ends_with("_tuned.png")) {
        let (w, _) = fig.pixel_size();
        let l = fig.title_layout(w).unwrap();
        assert!(l.lines.len() <= 2, "{name}: {:?}", l.lines);
        assert!(
            l.line_sizes.iter().all(|(lw, _)| *lw <= l.available),
            "{name}: {:?} wider than {}",
            l.line_sizes,
            l.available
        );
        // Each panel of a tuned figure draws the paper preset before (behind) the tuned one.
        for p in &fig.panels {
            let pos = |s: &str| p.series.iter().position(|x| x.label.contains(s));
            if let (Some(a), Some(b)) = (pos("paper"), pos("tuned")) {
                assert!(
                    a < b,
                    "{name}: the paper preset is drawn over the tuned one"
                );
                assert_ne!(p.series[a].color, p.series[b].color, "{name}");
            }
        }
    }
    let written = figures::draw(queue, &dir).unwrap();
    for f in ["fig6a_tuned.png", "fig7_tuned.png", "fig8_tuned.png"] {
        assert!(written.iter().any(|w| w == f));
        let bytes = std::fs::read(dir.join(f)).unwrap();
        assert!(
            bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.len() > 10_000,
            "{f}"
        );
    }
    // Without the tuned runs there are no tuned figures (and no error).
    let paper_only: BTreeMap<String, RunData> = runs
        .into_iter()
        .filter(|(k, _)| !k.ends_with("__tuned"))
        .collect();
    let queue = figures::build_all(&paper_only, &dir).unwrap();
    assert!(queue.iter().all(|(_, n)| !n.ends_with("_tuned.png")));
    let _ = std::fs::remove_dir_all(&dir);
}

const HEADER: &str = "index,generation,k1,J_flat,J_t3flat,J_road,J_shape,cost,status,reason";

fn tune_dir(tag: &str, files: &[(&str, &str)]) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("control-report-tune-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text) in files {
        std::fs::write(dir.join(name), text).unwrap();
    }
    dir
}

#[test]
fn the_trade_off_figure_reads_the_tune_results() {
    let csv = format!(
        "{HEADER}\n0,0,1,0.5,0.1,3.0,1,3.6,ok,\n1,0,2,2.0,0,1.0,1,3.0,ok,\n2,0,3,3.0,0,2.0,1,5.0,ok,\n3,1,4,,,,,,failed,diverged\n4,1,5,0,0.3,0.6,1,0.9,ok,\n"
    );
    let pi = format!("{HEADER}\n0,0,1,200,10,40,1,250,ok,\n1,0,1,150,5,60,1,215,ok,\n");
    let dir = tune_dir("ok", &[("adaptive.csv", &csv), ("pi.csv", &pi)]);
    let t = tune_results::read(&dir).unwrap();
    assert_eq!(t.len(), 2);
    assert_eq!(
        (t[0].law, t[0].evaluations.len(), t[0].failed),
        ("adaptive", 4, 1)
    );
    // The choice is the least cost.
    assert_eq!(t[0].chosen().unwrap().index, 4);
    assert_eq!(t[1].chosen().unwrap().index, 1);
    assert_eq!(t[0].budget(), "5 (particle swarm)");
    // Front: (0.3, 0.6) [4], then (2.0, 1.0)? no: 1.0 > 0.6, so only index 4 and those
    // with a smaller road cost at a larger flat cost.
    let front: Vec<u64> = tune_results::pareto_front(&t[0].evaluations)
        .iter()
        .map(|e| e.index)
        .collect();
    assert_eq!(front, [4]);
    assert_eq!(tune_results::missed_terms(&t), ["J_t3flat", "J_road"]);
    let fig = tune_results::figure(&t);
    let (w, _) = fig.pixel_size();
    let l = fig.title_layout(w).unwrap();
    assert!(l.lines.len() <= 2 && l.line_sizes.iter().all(|(lw, _)| *lw <= l.available));
    let chosen = &fig.panels[0]
        .series
        .iter()
        .find(|s| s.label.contains("chosen"))
        .unwrap()
        .points;
    assert_eq!(chosen, &vec![(0.3f64.log10(), 0.6f64.log10())]);
    let png = dir.join("pareto.png");
    fig.save_png(&png).unwrap();
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));

    // A second front point: a larger flat cost with a smaller road cost.
    let more = format!("{csv}5,1,6,4.0,0,0.2,1,4.2,ok,\n");
    let dir2 = tune_dir("front", &[("adaptive.csv", &more)]);
    let t = tune_results::read(&dir2).unwrap();
    let front: Vec<u64> = tune_results::pareto_front(&t[0].evaluations)
        .iter()
        .map(|e| e.index)
        .collect();
    assert_eq!(front, [4, 5]);

    // Later stages (their own indices from 0) join the law; the least cost of the last
    // stage is the choice (here also the least overall), and the budget counts the rows
    // of each stage.
    let refine = format!("{HEADER}\n0,0,5,0,0.3,0.6,1,0.9,ok,\n1,1,5,0,0.1,0.5,1,0.6,ok,\n");
    let refine2 = format!("{HEADER}\n0,0,5,0,0.1,0.5,1,0.6,ok,\n1,1,6,,,,,,failed,x\n");
    let dir3 = tune_dir(
        "stages",
        &[
            ("adaptive.csv", &csv),
            ("refine_adaptive.csv", &refine),
            ("refine2_adaptive.csv", &refine2),
        ],
    );
    let t = tune_results::read(&dir3).unwrap();
    let c = t[0].chosen().unwrap();
    assert_eq!((c.stage, c.index, c.cost), (2, 0, 0.6));
    // A last stage that found less than an earlier one still holds the choice: it ran
    // under the preset as shipped.
    let worse = format!("{HEADER}\n0,0,5,0,0.3,0.8,1,1.1,ok,\n");
    let dir4 = tune_dir(
        "last",
        &[("adaptive.csv", &csv), ("refine_adaptive.csv", &worse)],
    );
    let t4 = tune_results::read(&dir4).unwrap();
    assert_eq!(t4[0].chosen().map(|c| (c.stage, c.cost)), Some((1, 1.1)));
    // After a stage that turned a new switch on (the preview, refine9_), the stage before
    // it competes: a law the switch does not help keeps its best with the switch off, and
    // one it helps takes the new stage's best.
    let before = format!("{HEADER}\n0,0,5,0,0.3,0.6,1,0.9,ok,\n");
    let not_helped = format!("{HEADER}\n0,0,5,0,0.3,0.7,1,1.0,ok,\n1,1,5,0,0.3,0.65,1,0.95,ok,\n");
    let helped = format!("{HEADER}\n0,0,5,0,0.3,0.7,1,1.0,ok,\n1,1,5,0,0.1,0.3,1,0.4,ok,\n");
    let dir5 = tune_dir(
        "switch",
        &[
            ("adaptive.csv", &csv),
            ("refine8_adaptive.csv", &before),
            ("refine9_adaptive.csv", &helped),
            ("pi.csv", &pi),
            ("refine8_pi.csv", &before),
            ("refine9_pi.csv", &not_helped),
        ],
    );
    let t5 = tune_results::read(&dir5).unwrap();
    let stage = |prefix: &str| {
        tune_results::STAGES
            .iter()
            .position(|(p, _)| *p == prefix)
            .unwrap()
    };
    assert_eq!(
        t5[0].chosen().map(|c| (c.stage, c.index, c.cost)),
        Some((stage("refine9_"), 1, 0.4))
    );
    assert_eq!(
        t5[1].chosen().map(|c| (c.stage, c.index, c.cost)),
        Some((stage("refine8_"), 0, 0.9))
    );
    assert_eq!((t[0].evaluations.len(), t[0].failed), (7, 2));
    assert_eq!(
        t[0].budget(),
        "5 (particle swarm) + 2 (compass search from the previous preset) + 2 (compass search from stage 1's best)"
    );
    let fig = tune_results::figure(&t);
    assert!(fig.panels[0]
        .series
        .iter()
        .any(|s| s.label.contains("evaluation 0 of stage 2")));
    for d in [dir, dir2, dir3, dir4, dir5] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn missing_or_broken_tune_results_give_a_message_naming_the_file() {
    let empty = tune_dir("missing", &[]);
    let e = tune_results::read(&empty).unwrap_err();
    assert!(
        e.contains("adaptive.csv") && e.contains("missing") && e.contains("harness tune"),
        "{e}"
    );
    assert!(tune_results::figure_of(&empty).is_err());

    let no_col = tune_dir("column", &[("adaptive.csv", "index,status,cost\n0,ok,1\n")]);
    let e = tune_results::read(&no_col).unwrap_err();
    assert!(e.contains("adaptive.csv") && e.contains("J_flat"), "{e}");

    let bad = tune_dir(
        "number",
        &[("adaptive.csv", &format!("{HEADER}\n0,0,1,x,0,1,1,1,ok,\n"))],
    );
    let e = tune_results::read(&bad).unwrap_err();
    assert!(
        e.contains("row 1") && e.contains("J_flat") && e.contains("\"x\""),
        "{e}"
    );

    // A broken later stage is named, not skipped.
    let best = tune_dir(
        "stage",
        &[
            ("adaptive.csv", &format!("{HEADER}\n0,0,1,1,0,1,1,2,ok,\n")),
            ("refine2_adaptive.csv", "index,status\n0,ok\n"),
        ],
    );
    let e = tune_results::read(&best).unwrap_err();
    assert!(
        e.contains("refine2_adaptive.csv") && e.contains("cost"),
        "{e}"
    );

    // The report says why there is no figure instead of failing.
    let w = checked_in();
    let sources = numbers::Sources {
        runs: BTreeMap::new(),
        bench: &w.bench,
        robustness: &Value::Null,
    };
    let mut nums = numbers::Numbers::new(sources);
    let figures: Vec<String> = Vec::new();
    let ctx = report::Ctx {
        runs: &w.runs,
        specs: &w.specs,
        bench: &w.bench,
        provenance: &w.summary["provenance"],
        quick_stop: None,
        figures: &figures,
        threads: 2,
        robustness: None,
    };
    let rep = report::render(&ctx, &mut nums, report::TEMPLATE, report::CLAIMS).unwrap();
    assert!(rep.markdown.contains("**No tuning trade-off figure**"));
    for d in [empty, no_col, bad, best] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// Development aid: draws the trade-off figure of the checked-in tune results into
/// `TUNE_FIGURE_OUT` (a file path), to look at it.
#[test]
#[ignore]
fn draw_the_checked_in_trade_off() {
    let out = PathBuf::from(std::env::var("TUNE_FIGURE_OUT").unwrap());
    let fig = tune_results::figure_of(&root().join(tune_results::DIR)).unwrap();
    fig.save_png(&out).unwrap();
}
