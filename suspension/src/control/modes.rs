//! The controller's named options: the law, the reference source, the prediction error's
//! acceleration source and the measurement filter's scope (FMU String parameters).

use serde::{Deserialize, Serialize};

/// Which law drives the valves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Law {
    Adaptive,
    Hmpc,
    Pi,
}

impl Law {
    pub const NAMES: &'static str = "adaptive, hmpc, pi";
    pub fn name(&self) -> &'static str {
        match self {
            Law::Adaptive => "adaptive",
            Law::Hmpc => "hmpc",
            Law::Pi => "pi",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "adaptive" => Some(Law::Adaptive),
            "hmpc" => Some(Law::Hmpc),
            "pi" => Some(Law::Pi),
            _ => None,
        }
    }
}

/// Where `x_d` and its derivatives come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ReferenceMode {
    /// The setpoint through the fourth-order filter (section 2).
    Filter,
    /// `x_d .. x_d'''` fed as inputs.
    Direct,
}

impl ReferenceMode {
    pub fn name(&self) -> &'static str {
        match self {
            ReferenceMode::Filter => "filter",
            ReferenceMode::Direct => "direct",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "filter" => Some(ReferenceMode::Filter),
            "direct" => Some(ReferenceMode::Direct),
            _ => None,
        }
    }
}

/// Where the prediction-error term of the mass estimator takes the body acceleration from
/// (docs/control.md section 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum AccelSource {
    /// The `a_s` input: a body accelerometer (kinematic acceleration, up positive, 0 at
    /// rest; a sensor that reads specific force must have `g` removed).
    Input,
    /// The filtered derivative of the measured rate `x2` (no extra sensor; in the
    /// ride-height connection `x2` is the deflection rate, so this sees `a_s - a_u`).
    RateDerivative,
    /// `a_s` while it carries a signal; if it has read exactly 0.0 at every sample since
    /// initialization while `x2` moved (an unconnected input), the rate derivative at
    /// `pe_fallback_hz` from then on, with one warning (docs/control.md section 2).
    Auto,
}

impl AccelSource {
    pub const NAMES: &'static str = "a_s_input, rate_derivative, auto";
    pub fn name(&self) -> &'static str {
        match self {
            AccelSource::Input => "a_s_input",
            AccelSource::RateDerivative => "rate_derivative",
            AccelSource::Auto => "auto",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "a_s_input" => Some(AccelSource::Input),
            "rate_derivative" => Some(AccelSource::RateDerivative),
            "auto" => Some(AccelSource::Auto),
            _ => None,
        }
    }
}

/// Which signals the measurement low-pass (`meas_filter_hz`) feeds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FilterScope {
    /// Filtered `x1, x2` replace the measurements everywhere (feedback and estimators).
    All,
    /// Filtered `x1, x2` and `S` feed the feedback law only; the mass estimator and the
    /// network adaptation run on the raw signals.
    Feedback,
}

impl FilterScope {
    pub const NAMES: &'static str = "all, feedback";
    pub fn name(&self) -> &'static str {
        match self {
            FilterScope::All => "all",
            FilterScope::Feedback => "feedback",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "all" => Some(FilterScope::All),
            "feedback" => Some(FilterScope::Feedback),
            _ => None,
        }
    }
}
