//! `harness run <scenario.json>`: the co-simulation master.
//!
//! Design after libcosim: a [`Slave`] interface (FMI 2.0 through the `fmi` crate in
//! [`Fmi2Slave`], pure Rust in [`MockSlave`]), a fixed-step algorithm with Jacobi or
//! Gauss-Seidel coupling and delay lines on connections ([`Simulation`], whose doc gives
//! the lag each coupling adds), and observers (CSV per FMU, a JSON summary with the
//! metrics of `scenarios.md` section 3, a progress bar on a terminal).
//!
//! # Scenario file (JSON)
//!
//! ```json
//! {
//!   "description": "free text",
//!   "fmus": [
//!     { "name": "plant", "path": "../target/fmu/mrd_aas_plant.fmu",
//!       "parameters": { "road_seed": 1 },
//!       "start": { "z_r_ext": 0.0 } },
//!     { "name": "controller", "path": "../target/fmu/mrd_aas_controller.fmu",
//!       "parameters": { "tau_k": 0.03 } }
//!   ],
//!   "start_time": 0.0,
//!   "stop_time": 20.0,
//!   "step": 0.001,
//!   "coupling": { "scheme": "gauss-seidel", "order": ["controller", "plant"] },
//!   "connections": [
//!     { "from": "plant.delta", "to": "controller.x1" },
//!     { "from": "controller.duty_inflate", "to": "plant.duty_inflate", "delay": "tau3" }
//!   ],
//!   "signals": [
//!     { "to": "plant.m_s", "table": [[0, 300], [4, 300], [4.5, 330]] },
//!     { "to": "controller.height_setpoint", "table": [[0, 0], [5, 0.05]], "interpolation": "step" },
//!     { "to": "plant.d_n", "expr": "0.018*math::cos(0.01*t)" }
//!   ],
//!   "record": ["plant.*", "controller.x_d"],
//!   "metrics": { "tracking": [{ "name": "delta", "height": "plant.delta", "reference": "controller.x_d" }],
//!                "windows": [[0, 5], [5, 10]], "events": [0, 5] }
//! }
//! ```
//!
//! - `fmus`: instance `name` (letters, digits, `_`; unique), `path` relative to the
//!   scenario file. `parameters`: variables with causality `parameter`, set before
//!   initialization. `start`: inputs (set in initialization mode) and other variables
//!   with `initial` exact/approx (set before initialization). Every name is checked
//!   against modelDescription.xml when the FMU is loaded; values must have the variable's
//!   type (Real: number, Integer: whole number, Boolean: true/false, String: string).
//! - `start_time` (default 0), `stop_time`, `step`: the stop time must be a whole number of
//!   steps from the start; time is `t_k = start_time + k*step`.
//! - `coupling`: `scheme` `"jacobi"` or `"gauss-seidel"`; `order` lists every FMU once
//!   (required for Gauss-Seidel).
//! - `connections`: `from` an output, `to` an input of another FMU, same type (Real,
//!   Integer, Boolean). Optional `delay` (Real only): seconds as a number, an expression of
//!   `t` as a string (see [`expr`]: `t`, `pi`, `tau1`..`tau3`, `math::sin`...), `{"steps": n}`,
//!   or `{"expr": "...", "max_delay": s}`. The delayed value is the sender's output at
//!   `t - tau(t)`, linearly interpolated between communication points, the initial value
//!   before the start; the ring buffer holds `max_delay` (or, for an expression without it,
//!   the largest value the expression takes at the run's communication points).
//! - `signals`: a Real input fed by the master with exactly one of `value`, `expr` (of `t`),
//!   or `table` (`[[t, v], ...]`, `interpolation` `"linear"` (default; a repeated time is a
//!   jump) or `"step"`).
//! - `record`: `"fmu.var"` or `"fmu.*"` (all outputs of that FMU); default: all outputs.
//! - `metrics` (optional): `tracking` (list of `{name, height, reference}`: `e1 = height -
//!   reference`), `settle_band` (m, default 0.001), `windows` (`[[from, to], ...]`),
//!   `events` (times of transients), `mass` (`{actual, estimate, stage_ends, bound_after}`),
//!   `body_acceleration`, `air_in`, `air_out` (mass flows, kg/s), `lowpass_hz` (default 0.5;
//!   0 = off). See [`metrics`].
//!
//! Unknown keys are errors (with line and column); a bad value names its field path.
//!
//! # Output (`--out DIR`, default `out/<scenario file stem>`)
//!
//! `DIR/<fmu>.csv` for each FMU with recorded variables and `DIR/summary.json` (run
//! status, coupling and delays, metrics). Exit codes: see [`error`].

pub mod delay;
pub mod error;
pub mod expr;
pub mod fmi2_slave;
pub mod fmu_log;
pub mod metrics;
pub mod mock;
pub mod observer;
pub mod scenario;
pub mod signal;
pub mod slave;
pub mod system;

pub use error::{RunError, SimError};
pub use fmi2_slave::Fmi2Slave;
pub use mock::{MockModel, MockSlave};
pub use scenario::LoadedScenario;
pub use slave::Slave;
pub use system::Simulation;

use serde_json::json;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Command-line arguments of `harness run`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scenario JSON file.
    pub scenario: PathBuf,
    /// Output directory [default: out/<scenario file stem>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Stop at this time instead of the scenario's stop_time (s), for a quick look.
    #[arg(long)]
    pub stop_time: Option<f64>,
    /// No progress bar, no FMU log echo, no messages except errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// How to run.
#[derive(Debug, Clone)]
pub struct Options {
    pub out_dir: PathBuf,
    /// Show a progress bar (only drawn when stderr is a terminal).
    pub progress: bool,
    /// Print the closing line on stderr.
    pub verbose: bool,
    pub stop_time: Option<f64>,
}

impl Options {
    pub fn quiet(out_dir: impl Into<PathBuf>) -> Self {
        Options {
            out_dir: out_dir.into(),
            progress: false,
            verbose: false,
            stop_time: None,
        }
    }
}

/// What a run produced.
#[derive(Debug)]
pub struct RunOutcome {
    pub complete: bool,
    /// Why the run stopped early (results are still written).
    pub failure: Option<RunError>,
    pub steps_done: u64,
    pub n_steps: u64,
    /// Time of the last row written (None if none).
    pub last_time: Option<f64>,
    pub csv_files: Vec<PathBuf>,
    pub summary_path: PathBuf,
    pub summary: serde_json::Value,
    /// Seconds in initialization (FMUs' own set-up, e.g. the plant's road table).
    pub init_seconds: f64,
    /// Seconds from initialization to the last row (stepping and recording).
    pub wall_seconds: f64,
}

impl RunOutcome {
    pub fn exit_code(&self) -> u8 {
        self.failure
            .as_ref()
            .map_or(error::EXIT_OK, RunError::exit_code)
    }
}

/// Load every FMU of the scenario (unpack, parse, instantiate).
pub fn load_fmus(sc: &LoadedScenario) -> Result<Vec<Box<dyn Slave>>, RunError> {
    // So an FMU's own messages reach the errors even when `main` is not the caller.
    fmu_log::ensure_installed();
    let mut out: Vec<Box<dyn Slave>> = Vec::new();
    for (i, f) in sc.scenario.fmus.iter().enumerate() {
        let path = sc.fmu_path(i);
        let slave = Fmi2Slave::load(&path, &f.name).map_err(|m| {
            let hint = if path.exists() {
                String::new()
            } else {
                " (the project's FMUs are built by `cargo run -p harness -- package`)".to_string()
            };
            RunError::Load(format!(
                "{}: field `fmus[{i}].path` = \"{}\": {m}{hint}",
                sc.file.display(),
                f.path
            ))
        })?;
        out.push(Box::new(slave));
    }
    Ok(out)
}

/// Read, load and run the scenario at `path`.
pub fn run_scenario(path: &Path, opts: &Options) -> Result<RunOutcome, RunError> {
    let sc = LoadedScenario::read(path)?;
    let sc = apply_stop_time(sc, opts.stop_time)?;
    let slaves = load_fmus(&sc)?;
    run_loaded(&sc, slaves, opts)
}

fn apply_stop_time(mut sc: LoadedScenario, stop: Option<f64>) -> Result<LoadedScenario, RunError> {
    if let Some(t) = stop {
        let s = &sc.scenario;
        if t.is_nan() || t <= s.start_time || t > s.stop_time {
            return Err(sc
                .field_error(
                    "--stop-time",
                    format!(
                        "{t} is not within the scenario's ({}, {}]",
                        s.start_time, s.stop_time
                    ),
                )
                .into());
        }
        scenario::step_count(s.start_time, t, s.step)
            .map_err(|m| sc.field_error("--stop-time", m))?;
        sc.scenario.stop_time = t;
    }
    Ok(sc)
}

fn stem(p: &Path) -> String {
    p.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into())
}

/// Default output directory for a scenario: `out/<file stem>`.
pub fn default_out_dir(scenario: &Path) -> PathBuf {
    PathBuf::from("out").join(stem(scenario))
}

/// Run an already loaded scenario on the given slaves (one per `fmus` entry; tests pass
/// mocks). Problems found before the first FMU call are `Err`; a failure once results
/// exist is reported in `RunOutcome::failure`, with the results so far written.
pub fn run_loaded(
    sc: &LoadedScenario,
    slaves: Vec<Box<dyn Slave>>,
    opts: &Options,
) -> Result<RunOutcome, RunError> {
    let mut sim = Simulation::build(sc, slaves)?;
    let out_err = |e: std::io::Error, what: &Path| {
        RunError::Output(format!("cannot write {}: {e}", what.display()))
    };
    std::fs::create_dir_all(&opts.out_dir).map_err(|e| out_err(e, &opts.out_dir))?;
    let names: Vec<String> = sim
        .slaves()
        .iter()
        .map(|s| s.instance_name().to_string())
        .collect();
    let mut csvs = Vec::new();
    for (i, n) in names.iter().enumerate() {
        if sim.columns().iter().any(|c| c.slave == i && c.csv) {
            csvs.push(
                observer::CsvFile::create(&opts.out_dir, n, i, sim.columns())
                    .map_err(|e| out_err(e, &opts.out_dir))?,
            );
        }
    }
    // Metric series: the Real columns the metrics read.
    let metric_refs: Vec<String> = sc
        .scenario
        .metrics
        .as_ref()
        .map(|m| metrics::referenced(m).into_iter().map(|(_, r)| r).collect())
        .unwrap_or_default();
    let metric_cols: Vec<(String, usize)> = metric_refs
        .iter()
        .filter_map(|r| {
            sim.columns()
                .iter()
                .position(|c| &c.reference() == r)
                .map(|i| (r.clone(), i))
        })
        .collect();
    let mut series: Vec<Vec<f64>> = vec![Vec::new(); metric_cols.len()];
    let mut times: Vec<f64> = Vec::new();

    let n = sim.n_steps();
    let bar = (opts.progress && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(n);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{prefix} [{bar:40}] {pos}/{len} steps, {elapsed} (eta {eta})",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b.set_prefix(stem(&sc.file));
        b
    });
    let tick = (n / 200).max(1);

    let started = Instant::now();
    let mut failure: Option<RunError> = None;
    let mut last_time = None;
    let mut sink = observer::CsvSink::start(csvs);
    let mut emit = |t: f64, row: &[system::Cell], sink: &mut observer::CsvSink| {
        sink.push(t, row);
        times.push(t);
        for (s, (_, ci)) in series.iter_mut().zip(&metric_cols) {
            if let system::Cell::Real(x) = row[*ci] {
                s.push(x);
            }
        }
    };

    let init = sim.initialize();
    let init_seconds = started.elapsed().as_secs_f64();
    let started = Instant::now();
    match init {
        Err(e) => failure = Some(e),
        Ok(()) => {
            for k in 0..n {
                if let Err(e) = sim.step() {
                    failure = Some(e.into());
                    break;
                }
                let t = sim.time(k);
                emit(t, sim.row(), &mut sink);
                last_time = Some(t);
                if let Some(b) = &bar {
                    if k % tick == 0 {
                        b.set_position(k);
                    }
                }
            }
            if failure.is_none() {
                match sim.final_row() {
                    Ok(()) => {
                        let t = sim.time(n);
                        emit(t, sim.row(), &mut sink);
                        last_time = Some(t);
                    }
                    Err(e) => failure = Some(e.into()),
                }
            }
        }
    }
    let wall_seconds = started.elapsed().as_secs_f64();
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let terminate_errors = sim.terminate();
    let csv_files = sink.finish().map_err(RunError::Output)?;

    let complete = failure.is_none();
    let metrics = sc.scenario.metrics.as_ref().map(|m| {
        let lookup = |r: &str| -> Vec<f64> {
            metric_cols
                .iter()
                .position(|(name, _)| name == r)
                .map(|i| series[i].clone())
                .unwrap_or_default()
        };
        metrics::compute(m, &times, &lookup, sim.step_size(), sim.stop_time())
    });
    let error_json = failure.as_ref().map(|e| match e {
        RunError::Sim(SimError::Fmu {
            fmu,
            model,
            call,
            status,
            time,
            detail,
        }) => json!({
            "kind": "fmu", "message": e.to_string(), "fmu": fmu, "model": model, "call": call,
            "status": status.to_string(), "time": time, "detail": detail,
        }),
        RunError::Sim(s) => json!({ "kind": "input", "message": s.to_string(), "time": s.time() }),
        other => json!({ "kind": "input", "message": other.to_string() }),
    });
    let fmus: Vec<serde_json::Value> = sc
        .scenario
        .fmus
        .iter()
        .zip(sim.slaves())
        .map(|(f, s)| {
            json!({
                "name": f.name, "path": f.path, "model_name": s.model_name(),
                "parameters": f.parameters, "start": f.start,
            })
        })
        .collect();
    let files: serde_json::Map<String, serde_json::Value> = csv_files
        .iter()
        .map(|p| {
            let name = p
                .file_name()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            (stem(p), json!(name))
        })
        .collect();
    let order: Vec<&str> = match &sc.scenario.coupling.order {
        Some(o) => o.iter().map(String::as_str).collect(),
        None => names.iter().map(String::as_str).collect(),
    };
    let summary = json!({
        "scenario": sc.file.display().to_string(),
        "description": sc.scenario.description,
        "complete": complete,
        "error": error_json,
        "exit_code": failure.as_ref().map_or(error::EXIT_OK, RunError::exit_code),
        "start_time": sim.start_time(),
        "stop_time": sim.stop_time(),
        "step": sim.step_size(),
        "steps_planned": n,
        "steps_done": sim.steps_done(),
        "last_time": last_time,
        "coupling": {
            "scheme": match sc.scenario.coupling.scheme { scenario::Scheme::Jacobi => "jacobi", scenario::Scheme::GaussSeidel => "gauss-seidel" },
            "order": order,
        },
        "connections": sim.connections(),
        "fmus": fmus,
        "files": files,
        "terminate_errors": terminate_errors,
        "metrics": metrics,
    });
    let summary_path = opts.out_dir.join("summary.json");
    let text = serde_json::to_string_pretty(&summary).expect("summary serializes");
    std::fs::write(&summary_path, text + "\n").map_err(|e| out_err(e, &summary_path))?;

    if let Some(e) = &failure {
        eprintln!(
            "harness run: INCOMPLETE: {e}. Results up to t = {} written to {} (marked incomplete in summary.json).",
            last_time.map_or("- (no rows)".to_string(), |t| format!("{t} s")),
            opts.out_dir.display()
        );
    } else if opts.verbose {
        let simulated = sim.stop_time() - sim.start_time();
        eprintln!(
            "harness run: {}: {n} steps to t = {} s in {wall_seconds:.3} s, {:.0}x real time \
             (initialization {init_seconds:.3} s more); results in {}",
            sc.file.display(),
            sim.stop_time(),
            simulated / wall_seconds.max(1e-12),
            opts.out_dir.display()
        );
    }
    Ok(RunOutcome {
        complete,
        failure,
        steps_done: sim.steps_done(),
        n_steps: n,
        last_time,
        csv_files,
        summary_path,
        summary,
        init_seconds,
        wall_seconds,
    })
}

/// Entry point of `harness run`; returns the process exit code.
pub fn main(args: Args) -> std::process::ExitCode {
    fmu_log::install(!args.quiet);
    let opts = Options {
        out_dir: args
            .out
            .clone()
            .unwrap_or_else(|| default_out_dir(&args.scenario)),
        progress: !args.quiet,
        verbose: !args.quiet,
        stop_time: args.stop_time,
    };
    match run_scenario(&args.scenario, &opts) {
        Ok(o) => std::process::ExitCode::from(o.exit_code()),
        Err(e) => {
            eprintln!("harness run: error: {e}");
            std::process::ExitCode::from(e.exit_code())
        }
    }
}
