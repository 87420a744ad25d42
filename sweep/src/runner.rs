//! What the sweep engine needs from a co-simulation master, and nothing more.

use serde_json::Value;
use std::path::Path;

/// The base type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
}

impl std::fmt::Display for VarType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
        })
    }
}

/// One variable of one FMU.
#[derive(Debug, Clone, PartialEq)]
pub struct VarInfo {
    pub name: String,
    /// FMI causality: `parameter`, `calculatedParameter`, `input`, `output`, `local`, ...
    pub causality: String,
    pub var_type: VarType,
}

#[derive(Debug, Clone, PartialEq)]
pub struct FmuVars {
    /// Instance name in the scenario.
    pub name: String,
    pub variables: Vec<VarInfo>,
}

/// What a master tells about a scenario before any run: its FMUs' variables (for name
/// checks and nearest-name hints) and the shape of a run's summary (for metric pointers).
#[derive(Debug, Clone, PartialEq)]
pub struct Catalog {
    pub fmus: Vec<FmuVars>,
    /// A summary.json of this scenario with every key a full run has (values may be
    /// placeholders), e.g. from a one-step run.
    pub summary_shape: Value,
}

impl Catalog {
    pub fn fmu(&self, name: &str) -> Option<&FmuVars> {
        self.fmus.iter().find(|f| f.name == name)
    }
}

/// A co-simulation master as the sweep engine sees it. `Sync`: points run in parallel.
pub trait Runner: Sync {
    /// Describe the base scenario (`file`: where it came from; relative paths in it
    /// resolve against its directory). An `Err` is bad input.
    fn describe(&self, base: &Value, file: &Path) -> Result<Catalog, String>;

    /// Check a point's scenario without running it (cheap: parse and field checks), so a
    /// bad point is refused before any run. An `Err` is bad input naming the field.
    fn check(&self, _scenario: &Value, _file: &Path) -> Result<(), String> {
        Ok(())
    }

    /// Run one scenario to completion and return its summary.json. `keep`: the folder for
    /// the run's own files (CSV, summary); `None`: keep nothing. An `Err` (the run failed,
    /// or stopped early) is the reason recorded in the point's row.
    fn run(&self, scenario: &Value, file: &Path, keep: Option<&Path>) -> Result<Value, String>;

    /// Seconds spent so far inside [`Runner::run`] setting up runs (parsing the scenario,
    /// loading and instantiating the FMUs) rather than simulating: the master's share of
    /// the per-point overhead, for `harness sweep-bench`. Default: not measured (0).
    fn setup_seconds(&self) -> f64 {
        0.0
    }
}
