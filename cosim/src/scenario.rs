//! The scenario file: JSON, parsed with serde (unknown keys are errors, with line and
//! column), then checked field by field (errors name the field and the value). The format
//! is documented in `run.rs` and `scenarios/README.md`.

use crate::execution::Execution;
use crate::slave::Slave;
use crate::system::{Connection, Coupling, SignalSpec, SlaveSetup, SystemStructure};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

pub use crate::system::step_count;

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

impl ScenarioError {
    /// A problem with field `field` (a path such as `connections[2].to`) of `file`.
    pub fn at_field(file: &Path, field: impl Into<String>, message: impl Into<String>) -> Self {
        ScenarioError {
            file: file.to_path_buf(),
            location: Location::Field(field.into()),
            message: message.into(),
        }
    }
}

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
    pub coupling: Coupling,
    #[serde(default)]
    pub connections: Vec<Connection>,
    #[serde(default)]
    pub signals: Vec<SignalSpec>,
    /// Variables to write (`"fmu.var"`, or `"fmu.*"` for all outputs of one FMU);
    /// absent: every output of every FMU.
    pub record: Option<Vec<String>>,
    /// Read by the caller's observers (the study's metrics); the master passes it on
    /// unread, so a scenario can carry what its observers need.
    pub metrics: Option<serde_json::Value>,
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
        let de = &mut serde_json::Deserializer::from_str(text);
        let scenario: Scenario = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            let mut message = inner
                .to_string()
                .split(" at line ")
                .next()
                .unwrap_or_default()
                .to_string();
            if let Some(word) = non_json_number(text, inner.line(), inner.column()) {
                message = format!(
                    "{message}: found `{word}`, which JSON has no number for; \
                     write a finite number (NaN and infinities are not values)"
                );
            }
            ScenarioError {
                file: file.to_path_buf(),
                location: Location::LineColumn(inner.line(), inner.column()),
                message: if path == "." {
                    message
                } else {
                    format!("field `{path}`: {message}")
                },
            }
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
        ScenarioError::at_field(&self.file, field, message)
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

    /// The system structure this scenario describes (FMU paths aside).
    pub fn structure(&self) -> SystemStructure {
        let s = &self.scenario;
        SystemStructure {
            origin: self.file.clone(),
            start_time: s.start_time,
            stop_time: s.stop_time,
            step: s.step,
            coupling: s.coupling.clone(),
            slaves: s
                .fmus
                .iter()
                .map(|f| SlaveSetup {
                    name: f.name.clone(),
                    parameters: f.parameters.clone(),
                    start: f.start.clone(),
                })
                .collect(),
            connections: s.connections.clone(),
            signals: s.signals.clone(),
            record: s.record.clone(),
            observed: Vec::new(),
        }
    }

    /// The execution this scenario describes, on `slaves` (one per `fmus` entry, same
    /// order): the file's only job is to become these calls.
    pub fn execution(&self, slaves: Vec<Box<dyn Slave>>) -> Execution {
        assert_eq!(
            slaves.len(),
            self.scenario.fmus.len(),
            "one slave per FMU entry"
        );
        let s = &self.scenario;
        let mut ex = Execution::new(s.start_time, s.step).with_origin(&self.file);
        ex.set_coupling(s.coupling.scheme, s.coupling.order.clone());
        for (f, slave) in s.fmus.iter().zip(slaves) {
            let i = ex.add_boxed_slave(slave);
            for (name, v) in &f.parameters {
                ex.set_parameter(i, name, v.clone());
            }
            for (name, v) in &f.start {
                ex.set_start(i, name, v.clone());
            }
        }
        for c in &s.connections {
            ex.connect(&c.from, &c.to, c.delay.clone());
        }
        for g in &s.signals {
            ex.add_signal(g.clone());
        }
        if let Some(r) = &s.record {
            ex.record(r.clone());
        }
        ex
    }

    /// The resolved [`Simulation`](crate::Simulation) of this scenario on `slaves`, not run
    /// (for benchmarks and tests that step by hand).
    pub fn simulation(
        &self,
        slaves: Vec<Box<dyn Slave>>,
    ) -> Result<crate::Simulation, crate::RunError> {
        self.execution(slaves)
            .into_simulation(self.scenario.stop_time)
    }

    /// Checks that need no FMU: times, names, the coupling order.
    fn check_basics(&self) -> Result<(), ScenarioError> {
        self.structure().check()
    }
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

/// The word at 1-based `line`:`column` (where serde_json stopped) if it is one of the
/// non-JSON spellings of a float (`NaN`, `Infinity`, `inf`...), which serde_json reports
/// only as "expected value".
fn non_json_number(text: &str, line: usize, column: usize) -> Option<String> {
    let l = text.lines().nth(line.checked_sub(1)?)?;
    let start = l
        .char_indices()
        .nth(column.saturating_sub(1))
        .map_or(l.len(), |(i, _)| i);
    // serde_json points at the token's first or last character: look at the whole word.
    let is_word = |c: char| c.is_ascii_alphabetic() || c == '-' || c == '+';
    let begin = l[..start]
        .char_indices()
        .rev()
        .take_while(|&(_, c)| is_word(c))
        .last()
        .map_or(start, |(i, _)| i);
    let word: String = l[begin..].chars().take_while(|&c| is_word(c)).collect();
    let bare = word.trim_start_matches(['-', '+']).to_ascii_lowercase();
    matches!(bare.as_str(), "nan" | "inf" | "infinity").then_some(word)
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
    fn nan_or_infinity_in_a_table_is_named() {
        for word in ["NaN", "-Infinity", "Infinity"] {
            let text = MIN.replace("\"stop_time\": 1.0", &format!("\"stop_time\": {word}"));
            let e = LoadedScenario::parse(&text, Path::new("s.json")).unwrap_err();
            let msg = e.to_string();
            assert!(msg.starts_with("s.json:3:"), "{msg}");
            assert!(msg.contains(&format!("`{word}`")), "{msg}");
            assert!(msg.contains("stop_time"), "{msg}");
        }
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
