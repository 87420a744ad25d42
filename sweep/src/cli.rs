//! The command lines `harness sweep` and `harness tune` (the master supplies the
//! [`Runner`]). Exit codes: 0 every point ok, 1 results could not be written, 2 bad input
//! (before any run), 3 some points failed (see their rows).

use crate::engine::{self, EngineError, Options};
use crate::study::Study;
use crate::target::cell;
use crate::{Runner, EXIT_BAD_INPUT, EXIT_OK, EXIT_POINTS_FAILED};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// What `harness sweep` and `harness tune` share: the file, parallelism, output folder.
#[derive(Debug, clap::Args)]
pub struct StudyArgs {
    /// The sweep or tune file (JSON; see studies/README.md).
    pub file: PathBuf,
    /// Points (tune: candidates) run at the same time [default: the number of CPUs].
    #[arg(long, short)]
    pub jobs: Option<usize>,
    /// Output folder [default: out/<file stem>]. A folder with records of the same plan
    /// is resumed: finished points are not run again.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Keep each run's own files (CSV, summary.json) in OUT/runs/<index>/.
    #[arg(long)]
    pub keep_runs: bool,
    /// No progress bar and no closing line.
    #[arg(long, short)]
    pub quiet: bool,
}

impl StudyArgs {
    fn options(&self) -> Options {
        Options {
            jobs: jobs(self.jobs),
            out: self.out.clone().unwrap_or_else(|| default_out(&self.file)),
            keep_runs: self.keep_runs,
            progress: !self.quiet,
        }
    }
}

/// Arguments of `harness sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    #[command(flatten)]
    pub study: StudyArgs,
    /// Print the plan (JSON: fingerprint, header, every point's values) and run nothing.
    #[arg(long, conflicts_with_all = ["points", "assemble"])]
    pub plan: bool,
    /// Run only these points (e.g. `3,7,10-12`) and write their records; no results.csv
    /// (a worker of a distributed sweep).
    #[arg(long, value_name = "LIST")]
    pub points: Option<String>,
    /// Run nothing: assemble OUT/results.csv from OUT/points (every point must be there).
    #[arg(long)]
    pub assemble: bool,
    /// Draw a PNG per collected metric into OUT/figures after the sweep.
    #[arg(long)]
    pub plot: bool,
}

/// Arguments of `harness tune` (the file: a sweep file with a `tune` section).
#[derive(Debug, clap::Args)]
pub struct TuneArgs {
    #[command(flatten)]
    pub study: StudyArgs,
}

fn default_out(file: &Path) -> PathBuf {
    PathBuf::from("out").join(
        file.file_stem()
            .map_or_else(|| "sweep".into(), |s| s.to_string_lossy().into_owned()),
    )
}

fn jobs(j: Option<usize>) -> usize {
    j.filter(|j| *j > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// `3,7,10-12` -> [3, 7, 10, 11, 12].
pub fn parse_points(s: &str) -> Result<Vec<usize>, String> {
    let mut out = Vec::new();
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let bad = || format!("--points: \"{part}\" is not an index or a range a-b");
        match part.split_once('-') {
            Some((a, b)) => {
                let (a, b): (usize, usize) = (
                    a.trim().parse().map_err(|_| bad())?,
                    b.trim().parse().map_err(|_| bad())?,
                );
                if b < a {
                    return Err(bad());
                }
                out.extend(a..=b);
            }
            None => out.push(part.parse().map_err(|_| bad())?),
        }
    }
    if out.is_empty() {
        return Err("--points: no index given".into());
    }
    out.sort_unstable();
    out.dedup();
    Ok(out)
}

fn fail(cmd: &str, e: &EngineError) -> ExitCode {
    eprintln!("harness {cmd}: error: {e}");
    ExitCode::from(e.exit_code())
}

/// The plan as JSON (for distributed runners: they run points by index and never
/// re-implement the draws or the formatting).
pub fn plan_json(study: &Study) -> serde_json::Value {
    json!({
        "fingerprint": study.fingerprint(),
        "header": study.header(),
        "columns": study.columns.iter().map(|c| json!({"name": c.name, "target": c.write.what})).collect::<Vec<_>>(),
        "count": study.points.len(),
        "files": plan_files(study),
        "points": study.points.iter().enumerate().map(|(i, p)| json!({
            "index": i,
            "values": p.iter().map(cell).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    })
}

/// The files a run of this study reads (sweep file, base scenario, FMUs), absolute, so a
/// distributed runner can ship them to workers.
pub fn plan_files(study: &Study) -> Vec<String> {
    let abs = |p: &Path| {
        std::fs::canonicalize(p)
            .unwrap_or_else(|_| p.to_path_buf())
            .display()
            .to_string()
    };
    let mut files = vec![abs(&study.file)];
    if study.base_file != study.file {
        files.push(abs(&study.base_file));
    }
    let dir = study.base_file.parent().unwrap_or(Path::new("."));
    for f in study
        .base
        .get("fmus")
        .and_then(|v| v.as_array())
        .into_iter()
        .flatten()
    {
        if let Some(p) = f.get("path").and_then(|v| v.as_str()) {
            files.push(abs(&dir.join(p)));
        }
    }
    files
}

/// The study in `file`, or its error printed as `harness <command>: error: ...` and the
/// exit code of bad input.
pub(crate) fn load_study(
    file: &Path,
    runner: &dyn Runner,
    command: &str,
) -> Result<Study, ExitCode> {
    Study::load(file, runner).map_err(|e| {
        eprintln!("harness {command}: error: {e}");
        ExitCode::from(EXIT_BAD_INPUT)
    })
}

/// Entry point of `harness sweep`.
pub fn sweep_main(args: SweepArgs, runner: &dyn Runner) -> ExitCode {
    let study = match load_study(&args.study.file, runner, "sweep") {
        Ok(s) => s,
        Err(code) => return code,
    };
    if study.is_tune() {
        eprintln!("harness sweep: error: {}: this is a tune file (it has `tune`); run it with `harness tune`", args.study.file.display());
        return ExitCode::from(EXIT_BAD_INPUT);
    }
    if args.plan {
        println!(
            "{}",
            serde_json::to_string_pretty(&plan_json(&study)).expect("json")
        );
        return ExitCode::from(EXIT_OK);
    }
    let opts = args.study.options();
    let out = opts.out.clone();
    let (failed, total) = if args.assemble {
        let records = match engine::prepare_out(&out)
            .map_err(EngineError::from)
            .and_then(|_| engine::existing_records(&study, &out))
        {
            Ok(r) => r,
            Err(e) => return fail("sweep", &e),
        };
        let missing: Vec<usize> = (0..study.points.len())
            .filter(|i| !records.contains_key(i))
            .collect();
        if !missing.is_empty() {
            eprintln!("harness sweep: error: --assemble: {} of {} points have no record in {} (first: {:?})", missing.len(), study.points.len(), out.join("points").display(), &missing[..missing.len().min(10)]);
            return ExitCode::from(EXIT_BAD_INPUT);
        }
        if let Err(e) = engine::assemble(&study, &out, &records) {
            return fail("sweep", &e);
        }
        (records.values().filter(|r| !r.ok).count(), records.len())
    } else {
        let only = match args.points.as_deref().map(parse_points).transpose() {
            Ok(o) => o,
            Err(m) => {
                eprintln!("harness sweep: error: {m}");
                return ExitCode::from(EXIT_BAD_INPUT);
            }
        };
        match engine::run_sweep(&study, runner, &opts, only.as_deref()) {
            Ok(o) => {
                if !args.study.quiet {
                    eprintln!(
                        "harness sweep: {} points ({} resumed, {} run, {} failed) in {:.1} s with {} jobs; {}",
                        o.total, o.resumed, o.ran, o.failed, o.seconds, opts.jobs,
                        if only.is_some() { format!("records in {}", o.results.display()) } else { format!("results in {}", o.results.display()) }
                    );
                }
                (o.failed, o.total)
            }
            Err(e) => return fail("sweep", &e),
        }
    };
    if args.plot {
        #[cfg(feature = "plot")]
        match crate::figures::draw(&study, &out) {
            Ok(files) => {
                if !args.study.quiet {
                    eprintln!(
                        "harness sweep: {} figures in {}",
                        files.len(),
                        out.join("figures").display()
                    );
                }
            }
            Err(m) => {
                eprintln!("harness sweep: error: figures: {m}");
                return ExitCode::from(crate::EXIT_OUTPUT);
            }
        }
        #[cfg(not(feature = "plot"))]
        {
            eprintln!("harness sweep: error: --plot: this build has no figures (feature `plot`)");
            return ExitCode::from(crate::EXIT_OUTPUT);
        }
    }
    if failed > 0 {
        eprintln!("harness sweep: {failed} of {total} points failed (status \"failed\" and the reason in their rows)");
        ExitCode::from(EXIT_POINTS_FAILED)
    } else {
        ExitCode::from(EXIT_OK)
    }
}

/// Entry point of `harness tune`.
pub fn tune_main(args: TuneArgs, runner: &dyn Runner) -> ExitCode {
    let study = match load_study(&args.study.file, runner, "tune") {
        Ok(s) => s,
        Err(code) => return code,
    };
    let opts = args.study.options();
    match crate::tune::run_tune(&study, runner, &opts) {
        Ok(o) => {
            if !args.study.quiet {
                eprintln!(
                    "harness tune: {} evaluations ({} resumed, {} failed) in {:.1} s, stopped because {}; results in {}",
                    o.evaluations, o.resumed, o.failed, o.seconds, o.stopped, o.results.display()
                );
                match (&o.best, &o.fragment) {
                    (Some(b), Some(f)) => {
                        eprintln!(
                        "harness tune: best {} = {} at evaluation {} ({}); scenario fragment in {}",
                        study.spec.tune.as_ref().map_or("", |t| t.objective.as_str()),
                        b.objective.map_or(String::new(), crate::target::fmt_f64),
                        b.index,
                        crate::tune::describe(&study, b),
                        f.display()
                    )
                    }
                    _ => eprintln!("harness tune: no evaluation gave a finite objective"),
                }
            }
            if o.best.is_none() || o.failed > 0 {
                ExitCode::from(EXIT_POINTS_FAILED)
            } else {
                ExitCode::from(EXIT_OK)
            }
        }
        Err(e) => fail("tune", &e),
    }
}
