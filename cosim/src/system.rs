//! The system structure: slaves by name, their parameters and start values, connections
//! (with delays), signals and recorded variables, as plain data that [`crate::Execution`]
//! fills from code and [`crate::scenario`] fills from JSON; and its resolution against the
//! loaded slaves into a [`Simulation`]. Every name is checked here, before any FMU call,
//! and every error names its field (`connections[2].to`) and the value.

use crate::scenario::{ScenarioError, Scheme};
use crate::slave::nearest_names;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::PathBuf;

pub use crate::algorithm::Delay;

mod build;

/// How the slaves are stepped.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Coupling {
    pub scheme: Scheme,
    /// Stepping order: every slave once. Required for Gauss-Seidel; for Jacobi it only
    /// orders the calls (results do not depend on it).
    pub order: Option<Vec<String>>,
}

/// One connection: `from` an output, `to` an input of another slave (`"slave.variable"`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Connection {
    pub from: String,
    pub to: String,
    pub delay: Option<Delay>,
}

/// A Real input fed by the master: exactly one of `value`, `expr` (of `t`), `table`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SignalSpec {
    /// `"slave.input"` (Real).
    pub to: String,
    pub value: Option<f64>,
    pub expr: Option<String>,
    /// `[[t, v], ...]`, times non-decreasing.
    pub table: Option<Vec<[f64; 2]>>,
    /// `"linear"` (default) or `"step"`, for tables.
    pub interpolation: Option<String>,
    /// Computed by code (an `Execution` built in code; never in a scenario file).
    #[serde(skip)]
    pub custom: Option<crate::signal::CustomSignal>,
}

/// What the master sets on one slave before it runs.
#[derive(Debug, Clone, Default)]
pub struct SlaveSetup {
    /// Instance name: a C-like identifier, unique in the system.
    pub name: String,
    /// Values for variables with causality `parameter`, set before initialization.
    pub parameters: BTreeMap<String, serde_json::Value>,
    /// Start values for inputs (set in initialization mode) and variables with initial
    /// `exact`/`approx` (set before initialization).
    pub start: BTreeMap<String, serde_json::Value>,
}

/// A whole co-simulation as data. Field paths in errors (`connections[2].to`) index these
/// lists, which keep the order of the scenario file or of the `Execution` calls.
#[derive(Debug, Clone)]
pub struct SystemStructure {
    /// What error messages name as the source: the scenario file, or `execution`.
    pub origin: PathBuf,
    pub start_time: f64,
    pub stop_time: f64,
    /// Communication step (s).
    pub step: f64,
    pub coupling: Coupling,
    /// One entry per slave, in slave index order.
    pub slaves: Vec<SlaveSetup>,
    pub connections: Vec<Connection>,
    pub signals: Vec<SignalSpec>,
    /// Variables to record (`"slave.var"`, or `"slave.*"` for all its outputs); `None`:
    /// every output of every slave.
    pub record: Option<Vec<String>>,
    /// Real variables observers read beyond the recorded ones: `(field, "slave.var")`.
    pub observed: Vec<(String, String)>,
}

impl SystemStructure {
    pub fn field_error(
        &self,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> ScenarioError {
        ScenarioError::at_field(&self.origin, field, message)
    }

    /// Checks that need no slave: times, names, the coupling order.
    pub fn check(&self) -> Result<(), ScenarioError> {
        if !self.step.is_finite() || self.step <= 0.0 {
            return Err(self.field_error(
                "step",
                format!("must be a positive number of seconds, got {}", self.step),
            ));
        }
        if !self.start_time.is_finite() {
            return Err(self.field_error(
                "start_time",
                format!("must be finite, got {}", self.start_time),
            ));
        }
        if !self.stop_time.is_finite() || self.stop_time <= self.start_time {
            return Err(self.field_error(
                "stop_time",
                format!(
                    "must be after start_time ({}), got {}",
                    self.start_time, self.stop_time
                ),
            ));
        }
        step_count(self.start_time, self.stop_time, self.step)
            .map_err(|m| self.field_error("stop_time", m))?;
        if self.slaves.is_empty() {
            return Err(self.field_error("fmus", "at least one FMU is needed"));
        }
        for (i, f) in self.slaves.iter().enumerate() {
            let ok = !f.name.is_empty()
                && f.name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_')
                && !f.name.starts_with(|c: char| c.is_ascii_digit());
            if !ok {
                return Err(self.field_error(
                    format!("fmus[{i}].name"),
                    format!(
                        "\"{}\" is not a valid instance name (letters, digits, '_')",
                        f.name
                    ),
                ));
            }
            if self.slaves[..i].iter().any(|g| g.name == f.name) {
                return Err(self.field_error(
                    format!("fmus[{i}].name"),
                    format!("\"{}\" is used twice", f.name),
                ));
            }
        }
        let names = || self.slaves.iter().map(|f| f.name.as_str());
        if let Some(order) = &self.coupling.order {
            for (i, n) in order.iter().enumerate() {
                if !names().any(|f| f == n) {
                    let near = nearest_names(n, names(), 3);
                    return Err(self.field_error(
                        format!("coupling.order[{i}]"),
                        format!(
                            "\"{n}\" is not an FMU of this scenario (nearest: {})",
                            near.join(", ")
                        ),
                    ));
                }
                if order[..i].contains(n) {
                    return Err(self.field_error(
                        format!("coupling.order[{i}]"),
                        format!("\"{n}\" is listed twice"),
                    ));
                }
            }
            if let Some(missing) = self.slaves.iter().find(|f| !order.contains(&f.name)) {
                return Err(self.field_error(
                    "coupling.order",
                    format!("must list every FMU once; \"{}\" is missing", missing.name),
                ));
            }
        } else if self.coupling.scheme == Scheme::GaussSeidel && self.slaves.len() > 1 {
            return Err(self.field_error(
                "coupling.order",
                "gauss-seidel needs an order (the FMU names, first stepped first)",
            ));
        }
        Ok(())
    }
}

/// Number of steps from `start` to `stop`; refuses a stop time off the step grid.
pub fn step_count(start: f64, stop: f64, h: f64) -> Result<u64, String> {
    let n = ((stop - start) / h).round();
    if !(1.0..=1e12).contains(&n) {
        return Err(format!(
            "{} s at {h} s per step is not a usable number of steps",
            stop - start
        ));
    }
    let end = start + n * h;
    if (end - stop).abs() > 1e-9 * (stop - start).abs().max(h) {
        return Err(format!(
            "stop_time {stop} is not a whole number of steps of {h} s from {start} (nearest: {end})"
        ));
    }
    Ok(n as u64)
}
