//! The scenario file: JSON, parsed with serde (unknown keys are errors, with line and
//! column), then checked field by field (errors name the field and the value). The format
//! is documented in `run.rs` and `scenarios/README.md`.

use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

/// Where in the scenario file a problem is.
#[derive(Debug, Clone, PartialEq)]
pub enum Location {
    /// 1-based line and column, from serde_json.
    LineColumn(usize, usize),
    /// A field path such as `connections[2].to`.
    Field(String),
    /// The file as a whole (it cannot be read).
    File,
}

/// A problem with the scenario (bad input: exit code 2).
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    pub file: PathBuf,
    pub location: Location,
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.location {
            Location::LineColumn(l, c) => {
                write!(f, "{}:{l}:{c}: {}", self.file.display(), self.message)
            }
            Location::Field(p) => {
                write!(f, "{}: field `{p}`: {}", self.file.display(), self.message)
            }
            Location::File => write!(f, "{}: {}", self.file.display(), self.message),
        }
    }
}

impl std::error::Error for ScenarioError {}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Free text, copied into the summary.
    #[serde(default)]
    pub description: String,
    /// The co-simulation units, in this order (Jacobi stepping order, CSV files).
    pub fmus: Vec<FmuSpec>,
    #[serde(default)]
    pub start_time: f64,
    pub stop_time: f64,
    /// Communication step (s).
    pub step: f64,
    pub coupling: CouplingSpec,
    #[serde(default)]
    pub connections: Vec<ConnectionSpec>,
    #[serde(default)]
    pub signals: Vec<SignalSpec>,
    /// Variables to write (`"fmu.var"`, or `"fmu.*"` for all outputs of one FMU);
    /// absent: every output of every FMU.
    #[serde(default)]
    pub record: Option<Vec<String>>,
    #[serde(default)]
    pub metrics: Option<MetricsSpec>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FmuSpec {
    /// Instance name: a C-like identifier, unique in the scenario.
    pub name: String,
    /// The `.fmu` file, relative to the scenario file.
    pub path: String,
    /// Values for variables with causality `parameter`, set before initialization.
    #[serde(default)]
    pub parameters: BTreeMap<String, serde_json::Value>,
    /// Start values for other variables: inputs (set in initialization mode) and
    /// variables with initial `exact`/`approx` (set before initialization).
    #[serde(default)]
    pub start: BTreeMap<String, serde_json::Value>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    Jacobi,
    GaussSeidel,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingSpec {
    pub scheme: Scheme,
    /// Stepping order: every FMU once. Required for Gauss-Seidel; for Jacobi it only
    /// orders the calls (results do not depend on it).
    #[serde(default)]
    pub order: Option<Vec<String>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConnectionSpec {
    /// `"fmu.output"`.
    pub from: String,
    /// `"fmu.input"`.
    pub to: String,
    /// Optional: a number (s), an expression of `t` (s), `{"steps": n}`, or
    /// `{"expr": "...", "max_delay": s}`.
    #[serde(default)]
    pub delay: Option<serde_json::Value>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SignalSpec {
    /// `"fmu.input"` (Real).
    pub to: String,
    /// Exactly one of `value`, `expr`, `table`.
    #[serde(default)]
    pub value: Option<f64>,
    #[serde(default)]
    pub expr: Option<String>,
    /// `[[t, v], ...]`, times non-decreasing.
    #[serde(default)]
    pub table: Option<Vec<[f64; 2]>>,
    /// `"linear"` (default) or `"step"`, for tables.
    #[serde(default)]
    pub interpolation: Option<String>,
}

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
}

/// A scenario and the file it came from.
#[derive(Debug, Clone)]
pub struct LoadedScenario {
    pub file: PathBuf,
    pub scenario: Scenario,
}

impl LoadedScenario {
    pub fn read(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
            file: path.to_path_buf(),
            location: Location::File,
            message: format!("cannot read the scenario file: {e}"),
        })?;
        Self::parse(&text, path)
    }

    /// Parse `text` as if read from `file` (FMU paths are relative to its directory).
    pub fn parse(text: &str, file: &Path) -> Result<Self, ScenarioError> {
        let scenario: Scenario = serde_json::from_str(text).map_err(|e| ScenarioError {
            file: file.to_path_buf(),
            location: Location::LineColumn(e.line(), e.column()),
            message: e
                .to_string()
                .split(" at line ")
                .next()
                .unwrap_or_default()
                .to_string(),
        })?;
        let s = LoadedScenario {
            file: file.to_path_buf(),
            scenario,
        };
        s.check_basics()?;
        Ok(s)
    }

    pub fn field_error(
        &self,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> ScenarioError {
        ScenarioError {
            file: self.file.clone(),
            location: Location::Field(field.into()),
            message: message.into(),
        }
    }

    /// The FMU file of `fmus[i]`, resolved against the scenario's directory.
    pub fn fmu_path(&self, i: usize) -> PathBuf {
        let p = Path::new(&self.scenario.fmus[i].path);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.file.parent().unwrap_or(Path::new(".")).join(p)
        }
    }

    /// Checks that need no FMU: times, names, the coupling order.
    fn check_basics(&self) -> Result<(), ScenarioError> {
        let s = &self.scenario;
        if !s.step.is_finite() || s.step <= 0.0 {
            return Err(self.field_error(
                "step",
                format!("must be a positive number of seconds, got {}", s.step),
            ));
        }
        if !s.start_time.is_finite() {
            return Err(self.field_error(
                "start_time",
                format!("must be finite, got {}", s.start_time),
            ));
        }
        if !s.stop_time.is_finite() || s.stop_time <= s.start_time {
            return Err(self.field_error(
                "stop_time",
                format!(
                    "must be after start_time ({}), got {}",
                    s.start_time, s.stop_time
                ),
            ));
        }
        step_count(s.start_time, s.stop_time, s.step)
            .map_err(|m| self.field_error("stop_time", m))?;
        if s.fmus.is_empty() {
            return Err(self.field_error("fmus", "at least one FMU is needed"));
        }
        for (i, f) in s.fmus.iter().enumerate() {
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
            if s.fmus[..i].iter().any(|g| g.name == f.name) {
                return Err(self.field_error(
                    format!("fmus[{i}].name"),
                    format!("\"{}\" is used twice", f.name),
                ));
            }
        }
        if let Some(order) = &s.coupling.order {
            for (i, n) in order.iter().enumerate() {
                if !s.fmus.iter().any(|f| &f.name == n) {
                    let near =
                        super::slave::nearest_names(n, s.fmus.iter().map(|f| f.name.as_str()), 3);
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
            if let Some(missing) = s.fmus.iter().find(|f| !order.contains(&f.name)) {
                return Err(self.field_error(
                    "coupling.order",
                    format!("must list every FMU once; \"{}\" is missing", missing.name),
                ));
            }
        } else if s.coupling.scheme == Scheme::GaussSeidel && s.fmus.len() > 1 {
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

/// Split `"fmu.variable"` at the first dot.
pub fn split_ref(r: &str) -> Option<(&str, &str)> {
    let (a, b) = r.split_once('.')?;
    if a.is_empty() || b.is_empty() {
        None
    } else {
        Some((a, b))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MIN: &str = r#"{
  "fmus": [{"name": "a", "path": "a.fmu"}],
  "stop_time": 1.0,
  "step": 0.001,
  "coupling": {"scheme": "jacobi"}
}"#;

    #[test]
    fn minimal_scenario_parses() {
        let s = LoadedScenario::parse(MIN, Path::new("/x/s.json")).unwrap();
        assert_eq!(s.scenario.fmus[0].name, "a");
        assert_eq!(s.fmu_path(0), PathBuf::from("/x/a.fmu"));
        assert_eq!(step_count(0.0, 1.0, 0.001).unwrap(), 1000);
    }

    #[test]
    fn unknown_key_gives_line_and_column() {
        let text = MIN.replace("\"step\": 0.001", "\"stepp\": 0.001");
        let e = LoadedScenario::parse(&text, Path::new("s.json")).unwrap_err();
        assert!(matches!(e.location, Location::LineColumn(4, _)), "{e}");
        let msg = e.to_string();
        assert!(msg.starts_with("s.json:4:"), "{msg}");
        assert!(msg.contains("stepp"), "{msg}");
    }

    #[test]
    fn wrong_type_gives_line_and_column() {
        let text = MIN.replace("\"stop_time\": 1.0", "\"stop_time\": \"20\"");
        let e = LoadedScenario::parse(&text, Path::new("s.json")).unwrap_err();
        assert!(matches!(e.location, Location::LineColumn(3, _)), "{e}");
    }

    #[test]
    fn stop_time_off_the_grid_names_field_and_value() {
        let text = MIN
            .replace("\"stop_time\": 1.0", "\"stop_time\": 1.0005")
            .replace("0.001", "0.002");
        let e = LoadedScenario::parse(&text, Path::new("s.json")).unwrap_err();
        assert_eq!(e.location, Location::Field("stop_time".into()));
        assert!(e.message.contains("1.0005"), "{e}");
    }

    #[test]
    fn gauss_seidel_order_must_name_every_fmu() {
        let text = MIN
            .replace(
                r#"[{"name": "a", "path": "a.fmu"}]"#,
                r#"[{"name": "a", "path": "a.fmu"}, {"name": "b", "path": "b.fmu"}]"#,
            )
            .replace(
                r#"{"scheme": "jacobi"}"#,
                r#"{"scheme": "gauss-seidel", "order": ["a", "c"]}"#,
            );
        let e = LoadedScenario::parse(&text, Path::new("s.json")).unwrap_err();
        assert_eq!(e.location, Location::Field("coupling.order[1]".into()));
        assert!(e.message.contains("\"c\""), "{e}");
    }

    #[test]
    fn split_ref_at_first_dot() {
        assert_eq!(split_ref("plant.z_s"), Some(("plant", "z_s")));
        assert_eq!(split_ref("plant.a.b"), Some(("plant", "a.b")));
        assert_eq!(split_ref("plant"), None);
        assert_eq!(split_ref(".x"), None);
    }
}
