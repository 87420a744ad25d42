//! Running a scenario file: what `harness run <scenario.json>` does.
//!
//! Design after libcosim: a [`Slave`] interface (FMI 2.0 through the `fmi` crate in
//! [`Fmi2Slave`], pure Rust in [`MockSlave`]), a fixed-step algorithm with Jacobi or
//! Gauss-Seidel coupling and delay lines on connections ([`Simulation`], whose doc gives
//! the lag each coupling adds), and observers (CSV per FMU, a JSON summary with the
//! metrics of `scenarios.md` section 3 from the study's observer, a progress bar on a
//! terminal).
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
//!   or `{"expr": "...", "max_delay": s, "mode": "exact" | "causal"}` (both keys optional).
//!   The delayed value is the sender's output at `t - tau(t)`, linearly interpolated
//!   between communication points, the initial value before the start; `"causal"` never
//!   delivers older data after newer (the delay lines of [`crate::algorithm`]); the ring buffer
//!   holds `max_delay` (or, for an expression without it, the largest value the expression
//!   takes at the run's communication points).
//! - `signals`: a Real input fed by the master with exactly one of `value`, `expr` (of `t`),
//!   or `table` (`[[t, v], ...]`, `interpolation` `"linear"` (default; a repeated time is a
//!   jump) or `"step"`).
//! - `record`: `"fmu.var"` or `"fmu.*"` (all outputs of that FMU); default: all outputs.
//! - `metrics` (optional): `tracking` (list of `{name, height, reference}`: `e1 = height -
//!   reference`), `settle_band` (m, default 0.001), `windows` (`[[from, to], ...]`),
//!   `events` (times of transients), `mass` (`{actual, estimate, stage_ends, bound_after}`),
//!   `body_acceleration`, `air_in`, `air_out` (mass flows, kg/s), `lowpass_hz` (default 0.5;
//!   0 = off). Read by the study's metrics observer (`study::metrics`); the master passes
//!   the block on unread.
//!
//! Unknown keys are errors (with line and column); a bad value names its field path.
//!
//! # Output (`--out DIR`, default `out/<scenario file stem>`)
//!
//! `DIR/<fmu>.csv` for each FMU with recorded variables, `DIR/summary.json` (run
//! status, coupling and delays, metrics) and the marker `DIR/.mrd-aas-run` that lets the
//! next run replace `DIR` (an existing folder without it is refused: [`out_dir`]).
//! Exit codes: see [`error`].

use crate::error::{self, RunError, SimError};
use crate::execution::ExecutionOutcome;
use crate::fmi2::{self, Fmi2Slave};
use crate::observer::{CsvObserver, Observer, ProgressObserver};
use crate::out_dir;
use crate::scenario::{self, LoadedScenario};
use crate::slave::Slave;
use serde_json::json;
use std::path::{Path, PathBuf};

/// How to run.
#[derive(Debug, Clone)]
pub struct Options {
    pub out_dir: PathBuf,
    /// Show a progress bar (only drawn when stderr is a terminal).
    pub progress: bool,
    /// Print the closing line on stderr.
    pub verbose: bool,
    pub stop_time: Option<f64>,
    /// Fail a completed run (exit 4) if any FMU returned fmi2Warning or logged a warning.
    pub strict: bool,
    /// More files of the result set (name, contents), written beside the CSVs and kept
    /// or dropped with them (the study's runnable `scenario.json`).
    pub extra_files: Vec<(String, String)>,
}

impl Options {
    pub fn quiet(out_dir: impl Into<PathBuf>) -> Self {
        Options {
            out_dir: out_dir.into(),
            progress: false,
            verbose: false,
            stop_time: None,
            strict: false,
            extra_files: Vec::new(),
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
    /// fmi2Warning returns and warning messages, all FMUs together.
    pub warnings: u64,
    /// The run was `--strict` (any warning fails it).
    pub strict: bool,
}

impl RunOutcome {
    pub fn exit_code(&self) -> u8 {
        exit_code(self.failure.as_ref(), self.strict, self.warnings)
    }
}

fn exit_code(failure: Option<&RunError>, strict: bool, warnings: u64) -> u8 {
    match failure {
        Some(e) => e.exit_code(),
        None if strict && warnings > 0 => error::EXIT_STRICT_WARNINGS,
        None => error::EXIT_OK,
    }
}

/// Load every FMU of the scenario (unpack, parse, instantiate).
pub fn load_fmus(sc: &LoadedScenario) -> Result<Vec<Box<dyn Slave>>, RunError> {
    load_fmus_with(sc, None)
}

/// [`load_fmus`], unpacking each FMU file once for all the runs of `cache`: their slaves
/// share one loaded library (and what it keeps per process, e.g. the plant's road tables).
pub fn load_fmus_with(
    sc: &LoadedScenario,
    cache: Option<&fmi2::ImportCache>,
) -> Result<Vec<Box<dyn Slave>>, RunError> {
    // So an FMU's own messages reach the errors even when `main` is not the caller.
    fmi2::logging::ensure_installed();
    let mut out: Vec<Box<dyn Slave>> = Vec::new();
    for (i, f) in sc.scenario.fmus.iter().enumerate() {
        let path = sc.fmu_path(i);
        let slave = Fmi2Slave::load_with(&path, &f.name, cache).map_err(|m| {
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
    run_scenario_with(path, opts, |_| Ok(Vec::new()))
}

/// [`run_scenario`] with more observers, made from the scenario once it is read (the
/// study's metrics read its `metrics` block).
pub fn run_scenario_with(
    path: &Path,
    opts: &Options,
    observers: impl FnOnce(&LoadedScenario) -> Result<Vec<Box<dyn Observer>>, RunError>,
) -> Result<RunOutcome, RunError> {
    let sc = LoadedScenario::read(path)?;
    let sc = apply_stop_time(sc, opts.stop_time)?;
    // Before the FMUs are loaded: a folder the run may not replace is refused at once.
    out_dir::check_replaceable(&opts.out_dir)?;
    let extra = observers(&sc)?;
    let slaves = load_fmus(&sc)?;
    run_loaded_with(&sc, slaves, opts, extra)
}

pub fn apply_stop_time(
    mut sc: LoadedScenario,
    stop: Option<f64>,
) -> Result<LoadedScenario, RunError> {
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
    run_loaded_with(sc, slaves, opts, Vec::new())
}

/// [`run_loaded`] with more observers; their summary sections join `summary.json`.
///
/// The results are written into a temporary folder beside `out_dir` and moved into place
/// as a whole once the run has at least one row: an earlier result set is never replaced
/// by nothing (a value refused before the first row), and never mixed with the new one
/// (a stale `controller.csv` next to plant-only results). An existing `out_dir` that is
/// not a result folder of the harness is refused before any FMU call (see [`out_dir`]).
pub fn run_loaded_with(
    sc: &LoadedScenario,
    slaves: Vec<Box<dyn Slave>>,
    opts: &Options,
    extra: Vec<Box<dyn Observer>>,
) -> Result<RunOutcome, RunError> {
    out_dir::check_replaceable(&opts.out_dir)?;
    let staging = out_dir::staging_dir(&opts.out_dir, "partial");
    let _ = std::fs::remove_dir_all(&staging);
    let r = run_into(sc, slaves, opts, extra, &staging);
    let kept = match &r {
        Ok((done, _)) if done.last_time.is_some() => out_dir::replace_dir(&staging, &opts.out_dir),
        _ => Ok(()),
    };
    let _ = std::fs::remove_dir_all(&staging);
    crate::fmi2::logging::finish_echo();
    let (done, summary) = r?;
    kept?;
    let warnings = total_warnings(&done);
    if warnings > 0 && (opts.verbose || opts.strict) {
        let per: Vec<String> = done
            .slaves
            .iter()
            .filter(|s| s.warnings + s.logged_warnings > 0)
            .map(|s| {
                format!(
                    "'{}' {} fmi2Warning returns, {} warning messages",
                    s.name, s.warnings, s.logged_warnings
                )
            })
            .collect();
        eprintln!(
            "harness run: {}FMU warnings: {} (per FMU in summary.json)",
            if opts.strict { "--strict: " } else { "" },
            per.join(", ")
        );
    }
    let kept = done.last_time.is_some();
    let n = done.steps_planned;
    let (init_seconds, wall_seconds) = (done.init_seconds, done.wall_seconds);
    if let Some(e) = &done.failure {
        if kept {
            eprintln!(
                "harness run: INCOMPLETE: {e}. Results up to t = {} written to {} (marked incomplete in summary.json).",
                done.last_time.map_or("-".to_string(), |t| format!("{t} s")),
                opts.out_dir.display()
            );
        } else {
            eprintln!(
                "harness run: FAILED before the first row: {e}. Nothing written; {} left as it was.",
                opts.out_dir.display()
            );
        }
    } else if opts.verbose {
        let simulated = done.stop_time - done.start_time;
        eprintln!(
            "harness run: {}: {n} steps to t = {} s in {wall_seconds:.3} s, {:.0}x real time \
             (initialization {init_seconds:.3} s more); results in {}",
            sc.file.display(),
            done.stop_time,
            simulated / wall_seconds.max(1e-12),
            opts.out_dir.display()
        );
    }
    // In slave order (the summary's map is sorted by name).
    let csv_files = if kept {
        done.slaves
            .iter()
            .filter_map(|s| summary["files"][s.name.as_str()].as_str())
            .map(|f| opts.out_dir.join(f))
            .collect()
    } else {
        Vec::new()
    };
    Ok(RunOutcome {
        complete: done.complete(),
        steps_done: done.steps_done,
        n_steps: n,
        last_time: done.last_time,
        csv_files,
        summary_path: opts.out_dir.join("summary.json"),
        summary,
        init_seconds,
        wall_seconds,
        failure: done.failure,
        warnings,
        strict: opts.strict,
    })
}

/// Run and write every result file into `dir`.
fn run_into(
    sc: &LoadedScenario,
    slaves: Vec<Box<dyn Slave>>,
    opts: &Options,
    extra: Vec<Box<dyn Observer>>,
    dir: &Path,
) -> Result<(ExecutionOutcome, serde_json::Value), RunError> {
    let mut ex = sc.execution(slaves);
    ex.add_observer(CsvObserver::new(dir));
    if opts.progress {
        ex.add_observer(ProgressObserver::new(stem(&sc.file)));
    }
    for o in extra {
        ex.add_boxed_observer(o);
    }
    let done = ex.simulate_until(sc.scenario.stop_time)?;
    let summary = summary(sc, &done, opts.strict);
    let text = serde_json::to_string_pretty(&summary).expect("summary serializes") + "\n";
    let extra = opts.extra_files.iter().map(|(n, t)| (n.as_str(), t));
    for (name, text) in std::iter::once(("summary.json", &text)).chain(extra) {
        let path = dir.join(name);
        std::fs::write(&path, text)
            .map_err(|e| RunError::Output(format!("cannot write {}: {e}", path.display())))?;
    }
    out_dir::write_marker(dir).map_err(RunError::Output)?;
    Ok((done, summary))
}

/// fmi2Warning returns and warning messages of every slave (what `--strict` fails on).
fn total_warnings(done: &ExecutionOutcome) -> u64 {
    done.slaves
        .iter()
        .map(|s| s.warnings + s.logged_warnings)
        .sum()
}

/// `summary.json`: run status, coupling and delays, and the observers' sections.
fn summary(sc: &LoadedScenario, done: &ExecutionOutcome, strict: bool) -> serde_json::Value {
    let failure = done.failure.as_ref();
    let error_json = failure.map(|e| match e {
        RunError::Sim(SimError::Fmu {
            fmu,
            model,
            call,
            status,
            time,
            detail,
            ..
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
        .zip(&done.slaves)
        .map(|(f, s)| {
            json!({
                "name": f.name, "path": f.path, "model_name": s.model_name,
                "parameters": f.parameters, "start": f.start, "warnings": s.warnings,
                "logged_warnings": s.logged_warnings,
            })
        })
        .collect();
    let warnings = total_warnings(done);
    let order: Vec<&str> = match &sc.scenario.coupling.order {
        Some(o) => o.iter().map(String::as_str).collect(),
        None => done.slaves.iter().map(|s| s.name.as_str()).collect(),
    };
    let mut summary = json!({
        "scenario": sc.file.display().to_string(),
        "description": sc.scenario.description,
        "complete": failure.is_none(),
        "error": error_json,
        "exit_code": exit_code(failure, strict, warnings),
        "warnings": warnings,
        "strict": strict,
        "start_time": done.start_time,
        "stop_time": done.stop_time,
        "step": done.step,
        "steps_planned": done.steps_planned,
        "steps_done": done.steps_done,
        "last_time": done.last_time,
        "coupling": {
            "scheme": match sc.scenario.coupling.scheme { scenario::Scheme::Jacobi => "jacobi", scenario::Scheme::GaussSeidel => "gauss-seidel" },
            "order": order,
        },
        "connections": done.connections,
        "fmus": fmus,
        "terminate_errors": done.terminate_errors,
    });
    for (key, value) in &done.sections {
        summary[key.as_str()] = value.clone();
    }
    summary
}
