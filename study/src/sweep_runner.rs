//! The sweep engine's [`sweep::Runner`] on the master (`cosim`) with the study's metrics
//! observer (`crate::run`): the only place that knows both.

use cosim::fmi2::logging as fmu_log;
use cosim::fmi2::ImportCache;
use cosim::run::Options;
use cosim::slave::VarType;
use cosim::{LoadedScenario, Slave};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::Instant;

/// The runner of `harness sweep`/`tune`/`sweep-bench`. It unpacks each FMU once for all
/// the points it runs ([`ImportCache`]; the unpacked folders go when it is dropped).
#[derive(Default)]
pub struct StudyRunner {
    fmus: ImportCache,
    /// Nanoseconds spent parsing scenarios and loading FMUs inside `run`.
    setup_ns: AtomicU64,
}

fn parse(scenario: &Value, file: &Path) -> Result<LoadedScenario, String> {
    LoadedScenario::parse(&scenario.to_string(), file).map_err(|e| e.to_string())
}

/// A fresh folder for a run whose files are not kept (removed by the caller).
fn scratch() -> PathBuf {
    static SEQ: AtomicUsize = AtomicUsize::new(0);
    std::env::temp_dir().join(format!(
        "harness-sweep-{}-{}",
        std::process::id(),
        SEQ.fetch_add(1, Ordering::Relaxed)
    ))
}

/// The scenario's FMUs, unpacked through `cache`.
fn load_fmus(sc: &LoadedScenario, cache: &ImportCache) -> Result<Vec<Box<dyn Slave>>, String> {
    cosim::run::load_fmus_with(sc, Some(cache)).map_err(|e| e.to_string())
}

fn run_in(sc: &LoadedScenario, slaves: Vec<Box<dyn Slave>>, dir: &Path) -> Result<Value, String> {
    let o = crate::run::run_loaded(sc, slaves, &Options::quiet(dir)).map_err(|e| e.to_string())?;
    match o.failure {
        None => Ok(o.summary),
        Some(e) => Err(format!(
            "run stopped at t = {}: {e}",
            o.last_time.map_or("-".into(), |t| format!("{t} s"))
        )),
    }
}

impl sweep::Runner for StudyRunner {
    fn describe(&self, base: &Value, file: &Path) -> Result<sweep::Catalog, String> {
        fmu_log::install(false);
        let mut sc = parse(base, file)?;
        let slaves = load_fmus(&sc, &self.fmus)?;
        let fmus = slaves
            .iter()
            .map(|s| sweep::FmuVars {
                name: s.instance_name().to_string(),
                variables: s
                    .variables()
                    .iter()
                    .map(|v| sweep::VarInfo {
                        name: v.name.clone(),
                        causality: v.causality.to_string(),
                        var_type: match v.var_type {
                            VarType::Real => sweep::VarType::Real,
                            VarType::Integer => sweep::VarType::Integer,
                            VarType::Boolean => sweep::VarType::Boolean,
                            VarType::String => sweep::VarType::String,
                        },
                    })
                    .collect(),
            })
            .collect();
        drop(slaves);
        // The summary's shape from a one-step run: a full run has the same keys (windows
        // and stages the run has not reached are there, with null values).
        let s = &mut sc.scenario;
        s.stop_time = s.start_time + s.step;
        s.record = Some(Vec::new());
        let dir = scratch();
        let shape = load_fmus(&sc, &self.fmus).and_then(|slaves| run_in(&sc, slaves, &dir));
        let _ = std::fs::remove_dir_all(&dir);
        Ok(sweep::Catalog {
            fmus,
            summary_shape: shape
                .map_err(|m| format!("a one-step run of the base scenario failed: {m}"))?,
        })
    }

    fn check(&self, scenario: &Value, file: &Path) -> Result<(), String> {
        parse(scenario, file).map(|_| ())
    }

    fn run(&self, scenario: &Value, file: &Path, keep: Option<&Path>) -> Result<Value, String> {
        let t = Instant::now();
        let mut sc = parse(scenario, file)?;
        let slaves = load_fmus(&sc, &self.fmus);
        self.setup_ns
            .fetch_add(t.elapsed().as_nanos() as u64, Ordering::Relaxed);
        let slaves = slaves?;
        match keep {
            Some(dir) => run_in(&sc, slaves, dir),
            None => {
                // Nothing kept: record no CSV columns (the metrics still get their series).
                sc.scenario.record = Some(Vec::new());
                let dir = scratch();
                let r = run_in(&sc, slaves, &dir);
                let _ = std::fs::remove_dir_all(&dir);
                r
            }
        }
    }

    fn setup_seconds(&self) -> f64 {
        self.setup_ns.load(Ordering::Relaxed) as f64 * 1e-9
    }
}
