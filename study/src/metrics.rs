//! The metrics of `scenarios.md` section 3, computed from the recorded series after the
//! run (or the part of it that completed).
//!
//! - `e1 = height - reference` per tracking entry; per window: RMSE, max |e1|, and the
//!   response time RT = the first time after which |e1| stays within the settle band to
//!   the end of the window (absolute time, as Table 3 gives it; `null` if |e1| is outside
//!   the band at the window's last sample).
//! - Convergence time after each event: time from the event until |e1| stays within the
//!   band up to the next event (or the end); `null` if it never does.
//! - The same on a low-pass view (default 0.5 Hz): a second-order Butterworth filter run
//!   forward and backward (zero phase, so it adds no lag), applied to `e1`, i.e. to the
//!   height and the reference alike, so the filter's own lag is not a tracking error.
//! - Mass-estimate error `estimate - actual` at the end of each stage, and its largest
//!   magnitude from `bound_after` seconds after the stage start to the stage end.
//! - RMS body acceleration, total and per window.
//! - Air mass inflated and deflated: trapezoidal integrals of the mass flows (kg).
//! - Per event (issue 13), on each view: the sink after a load increase (an event whose
//!   interval ends with more mass than it starts with: the largest drop of the height below
//!   its value at the event, to the next event) and the wrong-way valve time (air leaving
//!   while `e1 < -band`, or entering while `e1 > band`; default band 2 mm).
//! - Mass estimate per window: max |estimate - actual| (drift); and, with `bounds`, the
//!   distance of the estimate to the projection bounds (min over the run) and the time it
//!   spends within `pinned_band` (default 1 kg) of one (total and longest stretch).

use cosim::observer::{Observer, RunInfo};
use cosim::scenario::{LoadedScenario, ScenarioError};
use cosim::Value;
use serde::Deserialize;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricsSpec {
    /// Height signals and their references: `e1 = height - reference`.
    #[serde(default)]
    pub tracking: Vec<TrackingSpec>,
    /// Settle band for RT and convergence times (m); default 1 mm.
    pub settle_band: Option<f64>,
    /// `[from, to]` windows (s).
    #[serde(default)]
    pub windows: Vec<[f64; 2]>,
    /// Times of transients (setpoint steps, mass changes) for convergence times.
    #[serde(default)]
    pub events: Vec<f64>,
    pub mass: Option<MassSpec>,
    /// Body acceleration (m/s^2), for its RMS.
    pub body_acceleration: Option<String>,
    /// Air mass flow into / out of the spring (kg/s), integrated.
    pub air_in: Option<String>,
    pub air_out: Option<String>,
    /// Cut-off of the second view of the tracking metrics (Hz); default 0.5, 0 = off.
    pub lowpass_hz: Option<f64>,
    /// Height error beyond which a valve moving air the other way counts as wrong-way (m);
    /// default 2 mm.
    pub wrong_way_band: Option<f64>,
    /// Convergence target after an event (s): the summary gives max |e1| from this long
    /// after each event to the next one (within the band: settled in time and stayed);
    /// default 2.
    pub settle_within: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackingSpec {
    pub name: String,
    pub height: String,
    pub reference: String,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassSpec {
    /// The true mass (usually the plant's input `m_s`).
    pub actual: String,
    /// The estimate (the controller's `m_s_hat`).
    pub estimate: String,
    /// End time of each mass stage (s); stages run from the previous end (or the start).
    pub stage_ends: Vec<f64>,
    /// The error bound is taken from this long after each stage start (s); default 2.
    pub bound_after: Option<f64>,
    /// `[lower, upper]`: the variables holding the estimate's projection bounds (e.g.
    /// `controller.m_min`, `controller.m_max`), for the bound distance.
    pub bounds: Option<[String; 2]>,
    /// Within this distance of a bound (kg) the estimate counts as pinned; default 1.
    pub pinned_band: Option<f64>,
}

impl MetricsSpec {
    /// The scenario's `metrics` block, if any; a bad one names its field path.
    pub fn of(sc: &LoadedScenario) -> Result<Option<MetricsSpec>, ScenarioError> {
        let Some(block) = &sc.scenario.metrics else {
            return Ok(None);
        };
        serde_path_to_error::deserialize(block)
            .map(Some)
            .map_err(|e| {
                let path = e.path().to_string();
                let field = if path == "." {
                    "metrics".into()
                } else {
                    format!("metrics.{path}")
                };
                ScenarioError::at_field(&sc.file, field, e.into_inner().to_string())
            })
    }
}

/// The metrics as an observer: keeps the series the metrics read and, when the run ends,
/// gives the summary's `metrics` section (`null` without a `metrics` block).
pub struct MetricsObserver {
    spec: Option<MetricsSpec>,
    /// `(reference, column index)`, from `simulation_started`.
    columns: Vec<(String, usize)>,
    times: Vec<f64>,
    series: Vec<Vec<f64>>,
}

impl MetricsObserver {
    pub fn new(spec: Option<MetricsSpec>) -> Self {
        MetricsObserver {
            spec,
            columns: Vec::new(),
            times: Vec::new(),
            series: Vec::new(),
        }
    }
}

impl Observer for MetricsObserver {
    fn observed(&self) -> Vec<(String, String)> {
        self.spec.as_ref().map(referenced).unwrap_or_default()
    }

    fn simulation_started(&mut self, run: &RunInfo) -> Result<(), String> {
        let wanted: Vec<String> = self.observed().into_iter().map(|(_, r)| r).collect();
        self.columns = wanted
            .iter()
            .filter_map(|r| {
                run.columns
                    .iter()
                    .position(|c| &c.reference() == r)
                    .map(|i| (r.clone(), i))
            })
            .collect();
        self.series = vec![Vec::new(); self.columns.len()];
        Ok(())
    }

    fn step_complete(&mut self, t: f64, row: &[Value]) {
        self.times.push(t);
        for (s, (_, ci)) in self.series.iter_mut().zip(&self.columns) {
            if let Value::Real(x) = row[*ci] {
                s.push(x);
            }
        }
    }

    fn simulation_finished(
        &mut self,
        run: &RunInfo,
    ) -> Result<Vec<(String, serde_json::Value)>, String> {
        let metrics = self.spec.as_ref().map(|m| {
            let lookup = |r: &str| -> Vec<f64> {
                self.columns
                    .iter()
                    .position(|(name, _)| name == r)
                    .map(|i| self.series[i].clone())
                    .unwrap_or_default()
            };
            compute(m, &self.times, &lookup, run.step, run.stop_time)
        });
        let value = serde_json::to_value(metrics).map_err(|e| e.to_string())?;
        Ok(vec![("metrics".into(), value)])
    }
}

/// Every `"fmu.var"` the metrics read, with its field path.
pub fn referenced(m: &MetricsSpec) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for (i, t) in m.tracking.iter().enumerate() {
        out.push((format!("metrics.tracking[{i}].height"), t.height.clone()));
        out.push((
            format!("metrics.tracking[{i}].reference"),
            t.reference.clone(),
        ));
    }
    if let Some(ms) = &m.mass {
        out.push(("metrics.mass.actual".into(), ms.actual.clone()));
        out.push(("metrics.mass.estimate".into(), ms.estimate.clone()));
        if let Some([lo, hi]) = &ms.bounds {
            out.push(("metrics.mass.bounds[0]".into(), lo.clone()));
            out.push(("metrics.mass.bounds[1]".into(), hi.clone()));
        }
    }
    for (f, v) in [
        ("metrics.body_acceleration", &m.body_acceleration),
        ("metrics.air_in", &m.air_in),
        ("metrics.air_out", &m.air_out),
    ] {
        if let Some(v) = v {
            out.push((f.into(), v.clone()));
        }
    }
    out
}
mod compute;
mod signal;
mod summary;
#[cfg(test)]
mod tests;

pub use compute::compute;
pub use signal::{integral, lowpass_zero_phase, rms, settle_time};
pub use summary::*;
