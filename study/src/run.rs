//! A scenario run with the study's observers: cosim's runner plus the metrics of
//! scenarios.md section 3 (the scenario's `metrics` block) in `summary.json`.

use crate::metrics::{MetricsObserver, MetricsSpec};
use cosim::observer::Observer;
use cosim::run::{Options, RunOutcome};
use cosim::{LoadedScenario, RunError, Slave};
use std::path::Path;

/// The observers the study adds to every run.
pub fn observers(sc: &LoadedScenario) -> Result<Vec<Box<dyn Observer>>, RunError> {
    Ok(vec![Box::new(MetricsObserver::new(MetricsSpec::of(sc)?))])
}

/// Read, load and run the scenario at `path` (what `harness run` does).
pub fn run_scenario(path: &Path, opts: &Options) -> Result<RunOutcome, RunError> {
    cosim::run::run_scenario_with(path, opts, observers)
}

/// Run a loaded scenario on `slaves` (tests pass mocks).
pub fn run_loaded(
    sc: &LoadedScenario,
    slaves: Vec<Box<dyn Slave>>,
    opts: &Options,
) -> Result<RunOutcome, RunError> {
    cosim::run::run_loaded_with(sc, slaves, opts, observers(sc)?)
}
