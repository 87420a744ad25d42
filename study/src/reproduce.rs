//! `harness reproduce`: the paper's co-simulation study in one command.
//!
//! 1. The runs of [`plan`]: the 36 scenario files, the additions off and on, the delay
//!    removed, and plant-only runs for the reasons; in parallel on a rayon pool (long runs
//!    first), each through the master (`run::run_loaded` on the packaged FMUs), with the
//!    damper bench of Fig. 3 ([`bench`]) alongside.
//! 2. Derived metrics from the recorded series ([`derived`]), the figures ([`figures`]).
//! 3. `report/REPORT.md` ([`report`]): provenance, verdicts, reasons, Table 3 beside the
//!    paper's, the additions, the figures; `report/summary.json`: every number of the
//!    report with its source, the claims' verdicts and issue 13's targets' verdicts per
//!    preset; `report/runs/*.json`: the runs' summaries and derived
//!    metrics; `report/bench.json`. All deterministic except the one timing line
//!    ([`report::TIMING_PREFIX`]).
//!
//! Per-run outputs (CSV, summary, the effective scenario) go to `out/reproduce/<run>/`.

pub mod bench;
pub mod derived;
pub mod exec;
pub mod figures;
pub mod numbers;
pub mod plan;
pub mod provenance;
pub mod report;
pub mod robustness;
pub mod traces;
pub mod tune_results;

use crate::package::{fmu_dir, workspace_root};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;
use suspension::rbf::RbfNetwork;

/// Command-line arguments of `harness reproduce`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Folder for REPORT.md, its figures and JSON [default: <workspace>/report].
    #[arg(long)]
    pub report_dir: Option<PathBuf>,
    /// Folder for the per-run outputs [default: <workspace>/out/reproduce].
    #[arg(long)]
    pub runs_dir: Option<PathBuf>,
    /// Short runs (stopped at --quick-stop) and the held-out bench strokes only: a test of
    /// the report, marked as such in it.
    #[arg(long)]
    pub quick: bool,
    /// Stop time of every run in quick mode (s).
    #[arg(long, default_value_t = 2.0)]
    pub quick_stop: f64,
    /// Worker threads [default: the available cores].
    #[arg(long)]
    pub jobs: Option<usize>,
    /// First adopt a finished `harness sweep studies/robustness.json --out DIR` as the
    /// checked-in robustness results of the paper preset (studies/results/), with the
    /// commit and FMU hashes (`scripts/robustness` does both).
    #[arg(long, value_name = "DIR")]
    pub adopt_robustness: Option<PathBuf>,
    /// The same for the tuned preset's study: a finished `harness sweep
    /// studies/robustness_tuned.json --out DIR` (with or without --adopt-robustness).
    #[arg(long, value_name = "DIR")]
    pub adopt_robustness_tuned: Option<PathBuf>,
}

/// What an invocation produced.
#[derive(Debug)]
pub struct Outcome {
    pub report: PathBuf,
    pub wall_seconds: f64,
    pub console: String,
    /// Runs that stopped early (their results are in the report, marked).
    pub incomplete: Vec<String>,
}

/// Entry point of `harness reproduce`; returns the process exit code.
pub fn main(args: Args) -> ExitCode {
    cosim::fmi2::logging::install(false);
    match reproduce(&args) {
        Ok(o) => {
            println!("{}", o.console);
            println!("report: {}", o.report.display());
            println!("wall time: {:.1} s", o.wall_seconds);
            if o.incomplete.is_empty() {
                ExitCode::SUCCESS
            } else {
                eprintln!(
                    "harness reproduce: {} run(s) did not complete: {}",
                    o.incomplete.len(),
                    o.incomplete.join(", ")
                );
                ExitCode::from(3)
            }
        }
        Err(e) => {
            eprintln!("harness reproduce: {e}");
            ExitCode::from(2)
        }
    }
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

fn pretty(v: &impl serde::Serialize) -> String {
    serde_json::to_string_pretty(v).expect("serializes") + "\n"
}

/// Removes what an earlier invocation wrote (so a dropped figure or run leaves no file).
fn clean_report_dir(dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let entries =
        std::fs::read_dir(dir).map_err(|e| format!("cannot read {}: {e}", dir.display()))?;
    for e in entries.flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if p.is_file()
            && (name.ends_with(".png")
                || name == "REPORT.md"
                || name == "summary.json"
                || name == "bench.json"
                || name == "robustness.json")
        {
            std::fs::remove_file(&p).map_err(|e| format!("cannot remove {}: {e}", p.display()))?;
        }
    }
    // Only the files an invocation writes there: `--report-dir` may be a user's folder.
    let runs = dir.join("runs");
    if let Ok(entries) = std::fs::read_dir(&runs) {
        for e in entries.flatten() {
            let p = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            if p.is_file() && (name.ends_with(".summary.json") || name.ends_with(".derived.json")) {
                std::fs::remove_file(&p)
                    .map_err(|e| format!("cannot remove {}: {e}", p.display()))?;
            }
        }
    }
    std::fs::create_dir_all(&runs).map_err(|e| format!("cannot create {}: {e}", runs.display()))
}

pub fn reproduce(args: &Args) -> Result<Outcome, String> {
    let started = Instant::now();
    let load_before = provenance::load_average();
    let root = workspace_root();
    let report_dir = args
        .report_dir
        .clone()
        .unwrap_or_else(|| root.join("report"));
    let runs_dir = args
        .runs_dir
        .clone()
        .unwrap_or_else(|| root.join("out").join("reproduce"));
    let quick_stop = args.quick.then_some(args.quick_stop);
    if let Some(t) = quick_stop {
        if !(t.is_finite() && t > 0.0) {
            return Err(format!("--quick-stop must be a positive time, got {t}"));
        }
    }
    let fmus: Vec<PathBuf> = ["mrd_aas_plant.fmu", "mrd_aas_controller.fmu"]
        .iter()
        .map(|f| fmu_dir().join(f))
        .collect();
    for f in &fmus {
        if !f.is_file() {
            return Err(format!(
                "{} is missing: build the FMUs first (`scripts/package` or `cargo run --release -p harness -- package`)",
                f.display()
            ));
        }
    }
    let net_text = provenance::fmu_network(&fmus[1])?;
    let net = RbfNetwork::from_json_str(
        &net_text,
        &format!("{}:resources/rbf_network.json", fmus[1].display()),
    )
    .map_err(|e| e.to_string())?;
    let all_zero = net.weights().iter().all(|w| *w == 0.0);
    let fmu_info: Vec<Value> = fmus
        .iter()
        .map(|f| provenance::fmu(f))
        .collect::<Result<_, _>>()?;
    let prov = json!({
        "git": provenance::git(&root),
        "tools": provenance::tools(&root),
        "fmus": fmu_info,
        "network": {
            "neurons": net.len(),
            "all_weights_zero": all_zero,
            "description": net.description(),
            "fnv1a64": format!("{:016x}", provenance::fnv1a64(net_text.as_bytes())),
        },
    });

    for (dir, study) in [
        (&args.adopt_robustness, robustness::PAPER),
        (&args.adopt_robustness_tuned, robustness::TUNED),
    ] {
        if let Some(dir) = dir {
            eprintln!("{}", robustness::adopt(&root, dir, &fmu_info, &study)?);
        }
    }

    clean_report_dir(&report_dir)?;
    std::fs::create_dir_all(&runs_dir)
        .map_err(|e| format!("cannot create {}: {e}", runs_dir.display()))?;
    let threads = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| format!("cannot start {threads} worker threads: {e}"))?;
    let specs = plan::runs();
    eprintln!(
        "reproduce: {} runs and the damper bench on {threads} threads{}",
        specs.len(),
        if args.quick {
            format!(" (quick: stop at {} s)", args.quick_stop)
        } else {
            String::new()
        }
    );
    let quick = args.quick;
    let (mut runs, mut bench_json) =
        exec::run_all(&specs, &root, &runs_dir, quick_stop, &pool, || {
            let t = Instant::now();
            let r = bench::run(&net, quick, &report_dir);
            eprintln!(
                "reproduce: damper bench and Fig. 3 done in {:.2} s",
                t.elapsed().as_secs_f64()
            );
            r
        })?;
    bench_json["network_all_weights_zero"] = json!(all_zero);
    eprintln!(
        "reproduce: runs done at {:.1} s; drawing the figures",
        started.elapsed().as_secs_f64()
    );

    let t = Instant::now();
    let mut robust_doc = robustness::documents(&root, &fmu_info);
    for (study, part) in robustness::parts(&robust_doc) {
        let Some(part) = part.filter(|p| p["status"] != "fresh") else {
            continue;
        };
        eprintln!(
            "harness reproduce: warning: the robustness results ({}) are {}{}; remake them with `{}`",
            study.results,
            part["status"].as_str().unwrap_or("?"),
            part["stale_reasons"]
                .as_array()
                .map(|r| format!(": {}", r.iter().filter_map(Value::as_str).collect::<Vec<_>>().join("; ")))
                .unwrap_or_default(),
            robustness::REFRESH
        );
    }
    robustness::figures(&root, &report_dir, &mut robust_doc)?;
    eprintln!(
        "reproduce: robustness results ({}) read and drawn in {:.2} s",
        robustness::parts(&robust_doc)
            .iter()
            .map(|(s, p)| format!(
                "{} {}",
                s.name,
                p.and_then(|p| p["status"].as_str()).unwrap_or("?")
            ))
            .collect::<Vec<_>>()
            .join(", "),
        t.elapsed().as_secs_f64()
    );

    let used = figures::runs_used();
    for (name, r) in runs.iter_mut() {
        if used.contains(name) {
            r.traces.retain(figures::USED);
        } else {
            r.traces = traces::Traces::default();
        }
    }
    // The tuning trade-off from studies/tune_results/ (issue 13), drawn with the others.
    let mut queue = figures::build_all(&runs, &report_dir)?;
    match tune_results::figure_of(&root.join(tune_results::DIR)) {
        Ok(f) => queue.push((f, tune_results::FIGURE.to_string())),
        Err(e) => eprintln!("harness reproduce: warning: no tuning trade-off figure: {e}"),
    }
    let all_figures = pool.install(|| figures::draw(queue, &report_dir))?;
    eprintln!(
        "reproduce: figures done at {:.1} s; writing the report",
        started.elapsed().as_secs_f64()
    );

    let runs_out = report_dir.join("runs");
    for (name, r) in &runs {
        write(
            &runs_out.join(format!("{name}.summary.json")),
            &pretty(&r.summary),
        )?;
        write(
            &runs_out.join(format!("{name}.derived.json")),
            &pretty(&r.derived),
        )?;
    }
    write(&report_dir.join("bench.json"), &pretty(&bench_json))?;
    write(&report_dir.join("robustness.json"), &pretty(&robust_doc))?;

    let sources = numbers::Sources {
        runs: runs
            .iter()
            .map(|(k, r)| (k.clone(), (&r.summary, &r.derived)))
            .collect::<BTreeMap<_, _>>(),
        bench: &bench_json,
        robustness: &robust_doc,
    };
    let mut nums = numbers::Numbers::new(sources);
    let ctx = report::Ctx {
        runs: &runs,
        specs: &specs,
        bench: &bench_json,
        provenance: &prov,
        quick_stop,
        figures: &all_figures,
        threads,
        robustness: Some(&robust_doc),
    };
    let rep = report::write(&ctx, &mut nums);
    let incomplete: Vec<String> = runs
        .values()
        .filter(|r| !r.complete())
        .map(|r| r.spec.name.clone())
        .collect();
    // Per study: status, why stale, figure (the tuned study's under its key).
    let brief = |d: &Value| json!({ "status": d["status"], "stale_reasons": d["stale_reasons"], "figure": d["figure"] });
    let mut robust_summary = brief(&robust_doc);
    robust_summary[robustness::TUNED_KEY] = brief(&robust_doc[robustness::TUNED_KEY]);
    let summary = json!({
        "generated_by": "harness reproduce",
        "quick_stop_s": quick_stop,
        "provenance": prov,
        "runs": specs.iter().map(|s| json!({
            "name": s.name, "scenario": s.file_label(), "changes": s.changes().iter().map(|c| c.describe()).collect::<Vec<_>>(),
            "complete": runs.get(&s.name).map(|r| r.complete()),
        })).collect::<Vec<_>>(),
        "figures": all_figures,
        "bench_figures": bench_json["figures"],
        "robustness": robust_summary,
        "verdicts": rep.verdicts,
        "targets": rep.targets,
        "numbers": rep.entries,
    });
    write(&report_dir.join("summary.json"), &pretty(&summary))?;

    let wall = started.elapsed().as_secs_f64();
    let load_after = provenance::load_average();
    let fmt_load = |l: Option<f64>| l.map_or("unknown".to_string(), |l| format!("{l:.2}"));
    let cpu = provenance::cpu_seconds();
    let timing = format!(
        "{} {wall:.1} s for the whole reproduction ({} runs, the damper bench, the figures) on {threads} worker threads \
         ({} cores available), {} CPU seconds; 1-minute load average {} before and {} after (the machine may be shared).",
        report::TIMING_PREFIX,
        specs.len(),
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        cpu.map_or("unknown".to_string(), |c| format!("{c:.1}")),
        fmt_load(load_before),
        fmt_load(load_after),
    );
    let md = rep.markdown.replace(report::TIMING_MARK, &timing);
    let report_path = report_dir.join("REPORT.md");
    write(&report_path, &md)?;
    Ok(Outcome {
        report: report_path,
        wall_seconds: wall,
        console: rep.console,
        incomplete,
    })
}
