//! `harness sweep-bench`: the speed figures of issue 12 on this machine. Prints, with the
//! load average beside them (the machine may be shared): wall time with `--jobs 1` and
//! `--jobs 2`, the speed-up, and the overhead per point beyond the simulation itself:
//! the engine's (wall time of a one-job sweep minus the time spent inside `Runner::run`)
//! and the master's set-up inside `run` (scenario parse, FMU load and instantiation:
//! `Runner::setup_seconds`). With `--one-run K` it first times K points alone, one after
//! the other, and checks the sweep against `points x one run / 1.8 + 10 s` (the 1000-point
//! target: `harness sweep-bench studies/bench_1000.json --jobs 2 --one-run 5`).

use crate::engine::{self, Options};
use crate::study::Study;
use crate::{Catalog, Runner};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::Instant;

#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// The sweep file [default: studies/bench.json: 64 points of a 5 s scenario].
    #[arg(default_value = "studies/bench.json")]
    pub file: PathBuf,
    /// Job counts to compare (the first is the reference).
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub jobs: Vec<usize>,
    /// Time this many points alone first (the median is "one run") and check each sweep
    /// with 2 or more jobs against `points x one run / 1.8 + 10 s`.
    #[arg(long, value_name = "K")]
    pub one_run: Option<usize>,
}

/// Time spent inside the wrapped runner's `run`.
struct Timed<'a> {
    inner: &'a dyn Runner,
    seconds: Mutex<f64>,
}

impl Runner for Timed<'_> {
    fn describe(&self, base: &Value, file: &Path) -> Result<Catalog, String> {
        self.inner.describe(base, file)
    }
    fn check(&self, s: &Value, file: &Path) -> Result<(), String> {
        self.inner.check(s, file)
    }
    fn run(&self, s: &Value, file: &Path, keep: Option<&Path>) -> Result<Value, String> {
        let t = Instant::now();
        let r = self.inner.run(s, file, keep);
        *self.seconds.lock().expect("timer") += t.elapsed().as_secs_f64();
        r
    }
    fn setup_seconds(&self) -> f64 {
        self.inner.setup_seconds()
    }
}

/// The median wall time of points `0..k` run alone, one after the other.
fn one_run(study: &Study, runner: &dyn Runner, k: usize) -> Result<f64, String> {
    let mut t = Vec::new();
    for i in 0..k.min(study.points.len()) {
        let s = study.scenario(&study.points[i]).map_err(|(_, m)| m)?;
        let start = Instant::now();
        runner.run(&s, &study.base_file, None)?;
        t.push(start.elapsed().as_secs_f64());
    }
    t.sort_by(f64::total_cmp);
    t.get(t.len() / 2)
        .copied()
        .ok_or_else(|| "no point to time".to_string())
}

/// The 1-, 5- and 15-minute load averages.
pub fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

pub fn main(args: BenchArgs, runner: &dyn Runner) -> ExitCode {
    let study = match crate::cli::load_study(&args.file, runner, "sweep-bench") {
        Ok(s) => s,
        Err(code) => return code,
    };
    let n = study.points.len();
    let cpus = std::thread::available_parallelism().map_or(1, |c| c.get());
    println!(
        "sweep-bench: {} ({n} points), {cpus} CPUs",
        args.file.display()
    );
    let single = match args.one_run {
        None => None,
        Some(k) => match one_run(&study, runner, k) {
            Ok(t) => {
                println!(
                    "one run (median of {k} points alone): {:.1} ms; load average {}",
                    t * 1e3,
                    load_average()
                );
                Some(t)
            }
            Err(e) => {
                eprintln!("harness sweep-bench: error: a timing run failed: {e}");
                return ExitCode::from(crate::EXIT_POINTS_FAILED);
            }
        },
    };
    let mut reference: Option<(f64, Vec<u8>)> = None;
    for &jobs in &args.jobs {
        let out = std::env::temp_dir().join(format!("sweep-bench-{}-{jobs}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let timed = Timed {
            inner: runner,
            seconds: Mutex::new(0.0),
        };
        let opts = Options {
            jobs,
            out: out.clone(),
            keep_runs: false,
            progress: false,
        };
        let load_before = load_average();
        let setup_before = runner.setup_seconds();
        let t = Instant::now();
        let o = match engine::run_sweep(&study, &timed, &opts, None) {
            Ok(o) => o,
            Err(e) => {
                eprintln!("harness sweep-bench: error: {e}");
                return ExitCode::from(e.exit_code());
            }
        };
        let wall = t.elapsed().as_secs_f64();
        let inside = *timed.seconds.lock().expect("timer");
        let setup = runner.setup_seconds() - setup_before;
        let csv = std::fs::read(&o.results).unwrap_or_default();
        let _ = std::fs::remove_dir_all(&out);
        // With one job the runs are back to back: what is not inside `run` is the engine.
        let overhead_ms = (wall * jobs as f64 - inside) / n as f64 * 1e3;
        let mut line = format!(
            "jobs {jobs}: {wall:.2} s wall, {:.1} ms per point, {:.1} ms in each run of which set-up (scenario, FMU load, instantiate) {:.2} ms; engine overhead {overhead_ms:.2} ms/point{}; overhead beyond the simulation {:.2} ms/point",
            wall / n as f64 * 1e3,
            inside / n as f64 * 1e3,
            setup / n as f64 * 1e3,
            if jobs == 1 { "" } else { " (jobs x wall - runs: includes waiting for a core)" },
            overhead_ms + setup / n as f64 * 1e3,
        );
        if let (Some(one), true) = (single, jobs >= 2) {
            let bound = n as f64 * one / 1.8 + 10.0;
            line.push_str(&format!(
                ", bound {n} x {:.1} ms / 1.8 + 10 s = {bound:.1} s: {}",
                one * 1e3,
                if wall <= bound { "met" } else { "NOT met" }
            ));
        }
        match &reference {
            None => reference = Some((wall, csv)),
            Some((w1, c1)) => {
                line.push_str(&format!(
                    ", speed-up {:.2} vs jobs {}; results.csv {}",
                    w1 / wall,
                    args.jobs[0],
                    if *c1 == csv { "identical" } else { "DIFFERENT" }
                ));
            }
        }
        println!(
            "{line}; {} failed; load average {load_before} -> {}",
            o.failed,
            load_average()
        );
    }
    println!("targets (issue 12): speed-up >= 1.8 with 2 jobs on 2 cores; overhead <= 5 ms per point; 1000 points of 20 s within 1000 x one run / 1.8 + 10 s. Figures under load are not the machine's best.");
    ExitCode::SUCCESS
}
