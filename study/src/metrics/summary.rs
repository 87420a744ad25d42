//! The summary's `metrics` section: what [`compute`](super::compute) returns, serialized as is.

use serde::Serialize;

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
