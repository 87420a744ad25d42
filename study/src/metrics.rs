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
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricsSpec {
    /// Height signals and their references: `e1 = height - reference`.
    #[serde(default)]
    pub tracking: Vec<TrackingSpec>,
    /// Settle band for RT and convergence times (m); default 1 mm.
    #[serde(default)]
    pub settle_band: Option<f64>,
    /// `[from, to]` windows (s).
    #[serde(default)]
    pub windows: Vec<[f64; 2]>,
    /// Times of transients (setpoint steps, mass changes) for convergence times.
    #[serde(default)]
    pub events: Vec<f64>,
    #[serde(default)]
    pub mass: Option<MassSpec>,
    /// Body acceleration (m/s^2), for its RMS.
    #[serde(default)]
    pub body_acceleration: Option<String>,
    /// Air mass flow into / out of the spring (kg/s), integrated.
    #[serde(default)]
    pub air_in: Option<String>,
    #[serde(default)]
    pub air_out: Option<String>,
    /// Cut-off of the second view of the tracking metrics (Hz); default 0.5, 0 = off.
    #[serde(default)]
    pub lowpass_hz: Option<f64>,
    /// Height error beyond which a valve moving air the other way counts as wrong-way (m);
    /// default 2 mm.
    #[serde(default)]
    pub wrong_way_band: Option<f64>,
    /// Convergence target after an event (s): the summary gives max |e1| from this long
    /// after each event to the next one (within the band: settled in time and stayed);
    /// default 2.
    #[serde(default)]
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
    #[serde(default)]
    pub bound_after: Option<f64>,
    /// `[lower, upper]`: the variables holding the estimate's projection bounds (e.g.
    /// `controller.m_min`, `controller.m_max`), for the bound distance.
    #[serde(default)]
    pub bounds: Option<[String; 2]>,
    /// Within this distance of a bound (kg) the estimate counts as pinned; default 1.
    #[serde(default)]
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

/// Tracking metrics of one window. Heights in mm (Table 3's unit), times in s.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct WindowTracking {
    pub from: f64,
    pub to: f64,
    /// Samples in the window (0: the run ended before it).
    pub samples: usize,
    /// False when the run ended before the window's end.
    pub complete: bool,
    pub rmse_mm: Option<f64>,
    pub max_abs_mm: Option<f64>,
    /// Absolute time (s) after which |e1| stays within the band to the window's end.
    pub rt_s: Option<f64>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct EventConvergence {
    pub time: f64,
    /// Seconds from the event until |e1| stays within the band (to the next event).
    pub convergence_time_s: Option<f64>,
    /// max |e1| from `settle_within` after the event to the next event (mm): at most the
    /// band iff the error settled within `settle_within` and stayed (defined when
    /// `convergence_time_s` is not, so a search can rank unsettled runs).
    pub max_abs_after_settle_mm: Option<f64>,
    /// Load increase only (the actual mass ends the event's interval higher than it
    /// starts it): the largest drop of the height below its value at the event (mm).
    pub sink_mm: Option<f64>,
    /// Time a valve moves air against the error beyond the wrong-way band (s): air out
    /// while `e1 < -band`, air in while `e1 > band` (needs `air_in` and `air_out`).
    pub wrong_way_s: Option<f64>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct TrackingView {
    pub windows: Vec<WindowTracking>,
    pub events: Vec<EventConvergence>,
    /// Over the whole recorded run.
    pub rmse_mm: Option<f64>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct TrackingMetrics {
    pub name: String,
    pub height: String,
    pub reference: String,
    pub settle_band_mm: f64,
    pub raw: TrackingView,
    /// The low-pass view, if enabled.
    pub lowpass: Option<LowpassView>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct LowpassView {
    pub cutoff_hz: f64,
    #[serde(flatten)]
    pub view: TrackingView,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct MassStage {
    pub from: f64,
    pub to: f64,
    pub complete: bool,
    /// `estimate - actual` at the last sample of the stage (kg).
    pub error_at_end_kg: Option<f64>,
    /// max |estimate - actual| from `from + bound_after` to `to` (kg).
    pub max_abs_error_after_kg: Option<f64>,
}

/// The estimate's largest error over one of the scenario's windows (its drift there),
/// leaving out the first `bound_after` seconds of every stage.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct MassWindow {
    pub from: f64,
    pub to: f64,
    pub max_abs_error_kg: Option<f64>,
}

/// Where the estimate ran relative to its projection bounds.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct MassBounds {
    pub lower: String,
    pub upper: String,
    /// The bounds' values (first sample; they are parameters).
    pub lower_kg: Option<f64>,
    pub upper_kg: Option<f64>,
    /// min over the run of min(estimate - lower, upper - estimate) (kg; negative: outside).
    pub min_distance_kg: Option<f64>,
    pub pinned_band_kg: f64,
    /// Total time within `pinned_band_kg` of a bound (s).
    pub pinned_s: Option<f64>,
    /// Longest unbroken stretch within `pinned_band_kg` of a bound (s).
    pub longest_pinned_s: Option<f64>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct WindowValue {
    pub from: f64,
    pub to: f64,
    pub value: Option<f64>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Metrics {
    pub tracking: Vec<TrackingMetrics>,
    pub mass: Option<MassMetrics>,
    pub body_acceleration: Option<AccelerationMetrics>,
    pub air: Option<AirMetrics>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct MassMetrics {
    pub actual: String,
    pub estimate: String,
    pub bound_after_s: f64,
    pub stages: Vec<MassStage>,
    /// max |estimate - actual| per window of the scenario.
    pub windows: Vec<MassWindow>,
    pub bounds: Option<MassBounds>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct AccelerationMetrics {
    pub variable: String,
    pub rms_m_s2: Option<f64>,
    pub windows: Vec<WindowValue>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct AirMetrics {
    pub inflated_kg: Option<f64>,
    pub deflated_kg: Option<f64>,
    pub windows_inflated_kg: Vec<WindowValue>,
    pub windows_deflated_kg: Vec<WindowValue>,
}

/// Indices `[a, b)` of samples with `from <= t < to`, and `t == to` too when `to` is the
/// last sample of the run (the last window includes the stop time).
fn window_range(t: &[f64], from: f64, to: f64, stop: f64) -> (usize, usize) {
    let eps = 1e-9;
    let a = t.partition_point(|&x| x < from - eps);
    let b = if to >= stop - eps {
        t.partition_point(|&x| x <= to + eps)
    } else {
        t.partition_point(|&x| x < to - eps)
    };
    (a, b.max(a))
}

pub fn rms(x: &[f64]) -> Option<f64> {
    if x.is_empty() {
        None
    } else {
        Some((x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt())
    }
}

/// First time from which `|e| <= band` holds through the end of the slice; `None` if the
/// last sample is outside.
pub fn settle_time(t: &[f64], e: &[f64], band: f64) -> Option<f64> {
    match e.iter().rposition(|x| x.is_nan() || x.abs() > band) {
        None => t.first().copied(),
        Some(i) if i + 1 < e.len() => Some(t[i + 1]),
        Some(_) => None,
    }
}

/// Trapezoidal integral.
pub fn integral(t: &[f64], x: &[f64]) -> Option<f64> {
    if t.is_empty() {
        return None;
    }
    Some(
        t.windows(2)
            .zip(x.windows(2))
            .map(|(tt, xx)| 0.5 * (xx[0] + xx[1]) * (tt[1] - tt[0]))
            .sum(),
    )
}

/// Zero-phase second-order Butterworth low-pass (bilinear with prewarping, run forward
/// then backward, each pass started in steady state on its first sample).
pub fn lowpass_zero_phase(x: &[f64], cutoff_hz: f64, h: f64) -> Vec<f64> {
    if x.is_empty() {
        return Vec::new();
    }
    let k = (std::f64::consts::PI * cutoff_hz * h).tan();
    let s2 = std::f64::consts::SQRT_2;
    let norm = 1.0 / (1.0 + s2 * k + k * k);
    let b0 = k * k * norm;
    let b1 = 2.0 * b0;
    let b2 = b0;
    let a1 = 2.0 * (k * k - 1.0) * norm;
    let a2 = (1.0 - s2 * k + k * k) * norm;
    let pass = |input: &mut dyn Iterator<Item = f64>, out: &mut Vec<f64>| {
        let mut first = true;
        let (mut x1, mut x2, mut y1, mut y2) = (0.0, 0.0, 0.0, 0.0);
        for xn in input {
            if first {
                (x1, x2, y1, y2) = (xn, xn, xn, xn);
                first = false;
            }
            let yn = b0 * xn + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
            x2 = x1;
            x1 = xn;
            y2 = y1;
            y1 = yn;
            out.push(yn);
        }
    };
    let mut fwd = Vec::with_capacity(x.len());
    pass(&mut x.iter().copied(), &mut fwd);
    let mut back = Vec::with_capacity(x.len());
    pass(&mut fwd.iter().rev().copied(), &mut back);
    back.reverse();
    back
}

/// What the per-event sink and wrong-way times read besides the view's error.
struct EventInputs<'a> {
    /// Per event in time order: the actual mass rises over the event's interval.
    rises: Vec<bool>,
    /// Air into / out of the spring (kg/s), both needed for the wrong-way time.
    flows: Option<(&'a [f64], &'a [f64])>,
    wrong_band: f64,
    /// Communication step (s): each row's valve flow holds over one step.
    step: f64,
    settle_within: f64,
}

/// Events in time order with the end of each one's interval (the next event or the stop).
fn event_intervals(spec: &MetricsSpec, stop: f64) -> Vec<(f64, f64)> {
    let mut ev: Vec<f64> = spec.events.clone();
    ev.sort_by(f64::total_cmp);
    ev.iter()
        .enumerate()
        .map(|(i, &te)| (te, ev.get(i + 1).copied().unwrap_or(stop)))
        .collect()
}

/// `e` is the view's height error, `y` its height (both raw, or both low-passed).
fn tracking_view(
    t: &[f64],
    e: &[f64],
    y: &[f64],
    spec: &MetricsSpec,
    band: f64,
    stop: f64,
    inputs: &EventInputs,
) -> TrackingView {
    let t_last = t.last().copied().unwrap_or(f64::NEG_INFINITY);
    let windows = spec
        .windows
        .iter()
        .map(|w| {
            let (a, b) = window_range(t, w[0], w[1], stop);
            let (ts, es) = (&t[a..b], &e[a..b]);
            let complete = t_last >= w[1].min(stop) - 1e-9;
            WindowTracking {
                from: w[0],
                to: w[1],
                samples: es.len(),
                complete,
                rmse_mm: rms(es).map(|x| x * 1e3),
                max_abs_mm: es
                    .iter()
                    .map(|x| x.abs())
                    .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
                    .map(|x| x * 1e3),
                rt_s: if complete {
                    settle_time(ts, es, band)
                } else {
                    None
                },
            }
        })
        .collect();
    let events = event_intervals(spec, stop)
        .into_iter()
        .enumerate()
        .map(|(i, (te, end))| {
            let (a, b) = window_range(t, te, end, stop);
            let complete = t_last >= end.min(stop) - 1e-9;
            let whole = complete && b > a;
            let sink_mm = (whole && inputs.rises.get(i).copied().unwrap_or(false)).then(|| {
                let y0 = y[a];
                1e3 * y[a..b].iter().fold(0.0f64, |m, &v| m.max(y0 - v))
            });
            let wrong_way_s = inputs.flows.filter(|_| whole).map(|(fin, fout)| {
                let n = (a..b)
                    .filter(|&k| {
                        (fout[k] > 0.0 && e[k] < -inputs.wrong_band)
                            || (fin[k] > 0.0 && e[k] > inputs.wrong_band)
                    })
                    .count();
                n as f64 * inputs.step
            });
            let (a2, _) = window_range(t, te + inputs.settle_within, end, stop);
            EventConvergence {
                time: te,
                convergence_time_s: if whole {
                    settle_time(&t[a..b], &e[a..b], band).map(|x| x - te)
                } else {
                    None
                },
                max_abs_after_settle_mm: (whole && b > a2)
                    .then(|| 1e3 * e[a2..b].iter().fold(0.0f64, |m, x| m.max(x.abs()))),
                sink_mm,
                wrong_way_s,
            }
        })
        .collect();
    TrackingView {
        windows,
        events,
        rmse_mm: rms(e).map(|x| x * 1e3),
    }
}

fn window_values(
    t: &[f64],
    spec: &MetricsSpec,
    stop: f64,
    f: impl Fn(&[f64], usize, usize) -> Option<f64>,
) -> Vec<WindowValue> {
    let t_last = t.last().copied().unwrap_or(f64::NEG_INFINITY);
    spec.windows
        .iter()
        .map(|w| {
            let (a, b) = window_range(t, w[0], w[1], stop);
            let complete = t_last >= w[1].min(stop) - 1e-9;
            WindowValue {
                from: w[0],
                to: w[1],
                value: if complete && b > a { f(t, a, b) } else { None },
            }
        })
        .collect()
}

/// Distance of the estimate to its projection bounds over the run.
fn mass_bounds(
    est: &[f64],
    lower: &str,
    upper: &str,
    series: &dyn Fn(&str) -> Vec<f64>,
    pinned_band: Option<f64>,
    h: f64,
) -> MassBounds {
    let band = pinned_band.unwrap_or(1.0);
    let (lo, hi) = (series(lower), series(upper));
    let dist: Vec<f64> = est
        .iter()
        .zip(lo.iter().zip(&hi))
        .map(|(m, (l, u))| (m - l).min(u - m))
        .collect();
    let (mut pinned, mut longest, mut run) = (0usize, 0usize, 0usize);
    for &d in &dist {
        if d <= band {
            pinned += 1;
            run += 1;
            longest = longest.max(run);
        } else {
            run = 0;
        }
    }
    let any = !dist.is_empty();
    MassBounds {
        lower: lower.to_string(),
        upper: upper.to_string(),
        lower_kg: lo.first().copied(),
        upper_kg: hi.first().copied(),
        min_distance_kg: dist.iter().copied().reduce(f64::min),
        pinned_band_kg: band,
        pinned_s: any.then_some(pinned as f64 * h),
        longest_pinned_s: any.then_some(longest as f64 * h),
    }
}

/// Compute every metric. `series(name)` gives the recorded values of `"fmu.var"` at the
/// times `t` (the rows written so far); `h` is the communication step.
pub fn compute(
    spec: &MetricsSpec,
    t: &[f64],
    series: &dyn Fn(&str) -> Vec<f64>,
    h: f64,
    stop: f64,
) -> Metrics {
    let band = spec.settle_band.unwrap_or(1e-3);
    let cutoff = spec.lowpass_hz.unwrap_or(0.5);
    // Load increases: the actual mass is higher at the end of the event's interval.
    let rises = spec
        .mass
        .as_ref()
        .map(|ms| {
            let act = series(&ms.actual);
            event_intervals(spec, stop)
                .into_iter()
                .map(|(te, end)| {
                    let (a, b) = window_range(t, te, end, stop);
                    b > a && b <= act.len() && act[b - 1] > act[a]
                })
                .collect()
        })
        .unwrap_or_default();
    let (fin, fout) = match (&spec.air_in, &spec.air_out) {
        (Some(i), Some(o)) => (series(i), series(o)),
        _ => (Vec::new(), Vec::new()),
    };
    let inputs = EventInputs {
        rises,
        flows: (spec.air_in.is_some() && spec.air_out.is_some())
            .then_some((fin.as_slice(), fout.as_slice())),
        wrong_band: spec.wrong_way_band.unwrap_or(2e-3),
        step: h,
        settle_within: spec.settle_within.unwrap_or(2.0),
    };
    let tracking = spec
        .tracking
        .iter()
        .map(|tr| {
            let y = series(&tr.height);
            let r = series(&tr.reference);
            let e: Vec<f64> = y.iter().zip(&r).map(|(a, b)| a - b).collect();
            let lowpass = (cutoff > 0.0).then(|| LowpassView {
                cutoff_hz: cutoff,
                view: tracking_view(
                    t,
                    &lowpass_zero_phase(&e, cutoff, h),
                    &lowpass_zero_phase(&y, cutoff, h),
                    spec,
                    band,
                    stop,
                    &inputs,
                ),
            });
            TrackingMetrics {
                name: tr.name.clone(),
                height: tr.height.clone(),
                reference: tr.reference.clone(),
                settle_band_mm: band * 1e3,
                raw: tracking_view(t, &e, &y, spec, band, stop, &inputs),
                lowpass,
            }
        })
        .collect();
    let t_last = t.last().copied().unwrap_or(f64::NEG_INFINITY);
    let mass = spec.mass.as_ref().map(|ms| {
        let act = series(&ms.actual);
        let est = series(&ms.estimate);
        let err: Vec<f64> = est.iter().zip(&act).map(|(a, b)| a - b).collect();
        let after = ms.bound_after.unwrap_or(2.0);
        let start = t.first().copied().unwrap_or(0.0);
        let stages = ms
            .stage_ends
            .iter()
            .enumerate()
            .map(|(i, &end)| {
                let from = if i == 0 { start } else { ms.stage_ends[i - 1] };
                let complete = t_last >= end.min(stop) - 1e-9;
                // The stage's last sample is the one just before `end` (the next stage
                // starts changing the mass at `end`), or `end` itself at the stop time.
                let (a, b) = window_range(t, from, end, stop);
                let (a2, _) = window_range(t, from + after, end, stop);
                MassStage {
                    from,
                    to: end,
                    complete,
                    error_at_end_kg: if complete && b > a {
                        Some(err[b - 1])
                    } else {
                        None
                    },
                    max_abs_error_after_kg: if complete && b > a2 {
                        Some(err[a2..b].iter().fold(0.0f64, |m, x| m.max(x.abs())))
                    } else {
                        None
                    },
                }
            })
            .collect();
        // Drift per window: as for the stages, the first `bound_after` seconds of every
        // stage (the estimate's transient after a load change) do not count.
        let n_stages = ms.stage_ends.len();
        let stage_starts: Vec<f64> = std::iter::once(start)
            .chain(
                ms.stage_ends
                    .iter()
                    .take(n_stages.saturating_sub(1))
                    .copied(),
            )
            .collect();
        let settled: Vec<bool> = t
            .iter()
            .map(|&x| {
                !stage_starts
                    .iter()
                    .any(|&s0| x >= s0 - 1e-9 && x < s0 + after - 1e-9)
            })
            .collect();
        let windows = window_values(t, spec, stop, |_, i, j| {
            (i..j)
                .filter(|&k| settled[k])
                .map(|k| err[k].abs())
                .reduce(f64::max)
        })
        .into_iter()
        .map(|w| MassWindow {
            from: w.from,
            to: w.to,
            max_abs_error_kg: w.value,
        })
        .collect();
        let bounds = ms
            .bounds
            .as_ref()
            .map(|[lo, hi]| mass_bounds(&est, lo, hi, series, ms.pinned_band, h));
        MassMetrics {
            actual: ms.actual.clone(),
            estimate: ms.estimate.clone(),
            bound_after_s: after,
            stages,
            windows,
            bounds,
        }
    });
    let body_acceleration = spec.body_acceleration.as_ref().map(|v| {
        let a = series(v);
        AccelerationMetrics {
            variable: v.clone(),
            rms_m_s2: rms(&a),
            windows: window_values(t, spec, stop, |_, i, j| rms(&a[i..j])),
        }
    });
    let air = if spec.air_in.is_some() || spec.air_out.is_some() {
        let fin = spec.air_in.as_ref().map(|v| series(v));
        let fout = spec.air_out.as_ref().map(|v| series(v));
        Some(AirMetrics {
            inflated_kg: fin.as_ref().and_then(|x| integral(t, x)),
            deflated_kg: fout.as_ref().and_then(|x| integral(t, x)),
            windows_inflated_kg: fin
                .as_ref()
                .map(|x| window_values(t, spec, stop, |t, i, j| integral(&t[i..j], &x[i..j])))
                .unwrap_or_default(),
            windows_deflated_kg: fout
                .as_ref()
                .map(|x| window_values(t, spec, stop, |t, i, j| integral(&t[i..j], &x[i..j])))
                .unwrap_or_default(),
        })
    } else {
        None
    };
    Metrics {
        tracking,
        mass,
        body_acceleration,
        air,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settle_time_is_first_sample_after_last_violation() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        assert_eq!(settle_time(&t, &[5.0, 2.0, 0.5, 0.1, 0.0], 1.0), Some(2.0));
        assert_eq!(settle_time(&t, &[0.0, 0.0, 0.0, 0.0, 0.0], 1.0), Some(0.0));
        assert_eq!(settle_time(&t, &[0.0, 0.0, 0.0, 0.0, 3.0], 1.0), None);
        assert_eq!(settle_time(&t, &[0.0, 3.0, 0.0, -1.5, 0.5], 1.0), Some(4.0));
    }

    #[test]
    fn rms_and_integral_of_known_signals() {
        assert_eq!(rms(&[3.0, -3.0, 3.0, -3.0]), Some(3.0));
        assert_eq!(rms(&[]), None);
        // Integral of 2 over [0, 1.5] sampled at 0.5 s: 3.
        assert_eq!(integral(&[0.0, 0.5, 1.0, 1.5], &[2.0; 4]), Some(3.0));
        // Trapezoid of t over [0, 1]: exact 0.5.
        let t: Vec<f64> = (0..=10).map(|k| k as f64 * 0.1).collect();
        assert!((integral(&t, &t).unwrap() - 0.5).abs() < 1e-15);
    }

    #[test]
    fn lowpass_passes_dc_and_removes_a_fast_sine() {
        let h = 0.001;
        let n = 20000;
        let x: Vec<f64> = (0..n)
            .map(|k| 0.05 + 0.01 * (2.0 * std::f64::consts::PI * 5.0 * k as f64 * h).sin())
            .collect();
        let y = lowpass_zero_phase(&x, 0.5, h);
        // Away from the ends: DC kept, the 5 Hz sine (10x the cut-off) down by the
        // squared Butterworth magnitude 1/(1+10^4), i.e. below 1e-4 of its amplitude
        // (plus slack for the edge transients that decay by the middle).
        for &v in &y[5000..15000] {
            assert!((v - 0.05).abs() < 2e-6, "{v}");
        }
    }

    #[test]
    fn lowpass_adds_no_lag_to_a_slow_ramp() {
        // A zero-phase filter leaves a ramp's middle where it was (a causal one would lag).
        let h = 0.001;
        let x: Vec<f64> = (0..20000).map(|k| k as f64 * h).collect();
        let y = lowpass_zero_phase(&x, 0.5, h);
        assert!(
            (y[10000] - x[10000]).abs() < 1e-9,
            "{}",
            y[10000] - x[10000]
        );
    }

    #[test]
    fn window_range_includes_stop_time_in_last_window() {
        let t: Vec<f64> = (0..=20).map(|k| k as f64 * 0.5).collect();
        assert_eq!(window_range(&t, 0.0, 5.0, 10.0), (0, 10));
        assert_eq!(window_range(&t, 5.0, 10.0, 10.0), (10, 21));
    }
    #[test]
    fn sink_wrong_way_drift_and_bound_distance_of_known_series() {
        // 1 s steps: events at 0 and 5 s, the mass rises from 300 to 330 kg after 5 s.
        let t: Vec<f64> = (0..=10).map(|k| k as f64).collect();
        let y = [
            0.0, 0.0, 0.0, -0.005, 0.0, 0.010, 0.004, 0.002, 0.008, 0.010, 0.010,
        ];
        let act = [
            300.0, 300.0, 300.0, 300.0, 300.0, 300.0, 310.0, 330.0, 330.0, 330.0, 330.0,
        ];
        let est = [
            300.0, 300.0, 279.5, 300.0, 300.0, 300.0, 300.0, 379.2, 330.0, 330.0, 330.0,
        ];
        // Air out at 3 s (below by 5 mm: wrong way) and 6 s (above: right way); air in
        // at 1 s (e = 0: inside the band), 7 s (e = 2 mm: on the band, not beyond), 8 and
        // 9 s (above by 8 and 10 mm: wrong way).
        let fout = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
        let fin = [0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0];
        let spec: MetricsSpec = serde_json::from_value(serde_json::json!({
            "tracking": [{"name": "h", "height": "y", "reference": "r"}],
            "windows": [[0, 5], [5, 10]],
            "events": [0, 5],
            "mass": {"actual": "act", "estimate": "est", "stage_ends": [5, 10],
                     "bound_after": 2.0, "bounds": ["lo", "hi"]},
            "air_in": "fin", "air_out": "fout", "lowpass_hz": 0
        }))
        .unwrap();
        let series = |name: &str| -> Vec<f64> {
            match name {
                "y" => y.to_vec(),
                "r" => vec![0.0; 11],
                "act" => act.to_vec(),
                "est" => est.to_vec(),
                "fin" => fin.to_vec(),
                "fout" => fout.to_vec(),
                "lo" => vec![280.0; 11],
                "hi" => vec![380.0; 11],
                _ => panic!("{name}"),
            }
        };
        let m = compute(&spec, &t, &series, 1.0, 10.0);
        let ev = &m.tracking[0].raw.events;
        // No load increase in the first interval; in the second the height drops from
        // 10 mm at the event to 2 mm.
        assert_eq!(ev[0].sink_mm, None);
        assert!((ev[1].sink_mm.unwrap() - 8.0).abs() < 1e-12);
        assert_eq!(ev[0].wrong_way_s, Some(1.0));
        assert_eq!(ev[1].wrong_way_s, Some(2.0));
        // max |e1| from 2 s after each event: 5 mm at 3 s; 10 mm at 9 and 10 s.
        assert!((ev[0].max_abs_after_settle_mm.unwrap() - 5.0).abs() < 1e-12);
        assert!((ev[1].max_abs_after_settle_mm.unwrap() - 10.0).abs() < 1e-12);
        let mass = m.mass.unwrap();
        // Drift from 2 s into each stage: |-20.5| at 2 s, 49.2 at 7 s (the -10 at 6 s is
        // inside the second stage's first 2 s).
        let w: Vec<f64> = mass
            .windows
            .iter()
            .map(|w| w.max_abs_error_kg.unwrap())
            .collect();
        assert!(
            (w[0] - 20.5).abs() < 1e-9 && (w[1] - 49.2).abs() < 1e-9,
            "{w:?}"
        );
        let b = mass.bounds.unwrap();
        assert_eq!((b.lower_kg, b.upper_kg), (Some(280.0), Some(380.0)));
        assert!((b.min_distance_kg.unwrap() + 0.5).abs() < 1e-9);
        // Within 1 kg of a bound at 2 s (0.5 kg beyond m_min) and 7 s (0.8 kg below m_max).
        assert_eq!(b.pinned_s, Some(2.0));
        assert_eq!(b.longest_pinned_s, Some(1.0));
    }
}
