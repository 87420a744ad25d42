//! `harness sweep-bench`: the speed figures of issue 12 on this machine. Prints, with the
//! load average beside them (the machine may be shared): wall time with `--jobs 1` and
//! `--jobs 2`, the speed-up, and the engine's overhead per point beyond the run itself
//! (wall time of a one-job sweep minus the time spent inside `Runner::run`, per point).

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
}

/// The 1-, 5- and 15-minute load averages.
pub fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

pub fn main(args: BenchArgs, runner: &dyn Runner) -> ExitCode {
    let study = match Study::load(&args.file, runner) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("harness sweep-bench: error: {e}");
            return ExitCode::from(crate::EXIT_BAD_INPUT);
        }
    };
    let n = study.points.len();
    let cpus = std::thread::available_parallelism().map_or(1, |c| c.get());
    println!(
        "sweep-bench: {} ({n} points), {cpus} CPUs",
        args.file.display()
    );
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
        let csv = std::fs::read(&o.results).unwrap_or_default();
        let _ = std::fs::remove_dir_all(&out);
        // With one job the runs are back to back: what is not inside `run` is the engine.
        let overhead_ms = (wall * jobs as f64 - inside) / n as f64 * 1e3;
        let mut line = format!(
            "jobs {jobs}: {wall:.2} s wall, {:.1} ms per point, {:.1} ms in each run, overhead {overhead_ms:.2} ms/point{}",
            wall / n as f64 * 1e3,
            inside / n as f64 * 1e3,
            if jobs == 1 { "" } else { " (jobs x wall - runs: includes waiting for a core)" },
        );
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
    println!("targets (issue 12): speed-up >= 1.8 with 2 jobs on 2 cores; overhead <= 5 ms per point. Figures under load are not the machine's best.");
    ExitCode::SUCCESS
}
