//! The sweep file (JSON): what to vary, how to combine it, what to collect. Parsed with
//! serde (unknown keys are errors) through `serde_path_to_error`, so every error names its
//! field path. The format is documented in `studies/README.md`.

use serde::Deserialize;
use serde_json::Value;
use std::fmt;
use std::path::{Path, PathBuf};

/// Bad input in a sweep file (exit code 2): the file, the field path and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepError {
    pub file: PathBuf,
    /// Field path such as `axes[1].range.count`; empty for the file as a whole.
    pub field: String,
    pub message: String,
}

impl SweepError {
    pub fn new(file: &Path, field: impl Into<String>, message: impl Into<String>) -> Self {
        SweepError {
            file: file.to_path_buf(),
            field: field.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for SweepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}: {}", self.file.display(), self.message)
        } else {
            write!(
                f,
                "{}: field `{}`: {}",
                self.file.display(),
                self.field,
                self.message
            )
        }
    }
}

impl std::error::Error for SweepError {}

/// `exactly_one!(spec; a, b, c)`: of the `Option` fields `a`, `b`, `c` of `spec`, which
/// exclude each other, exactly one is given; the message names the keys in this order.
macro_rules! exactly_one {
    ($spec:expr; $($field:ident),+ $(,)?) => {
        $crate::spec::exactly_one_of(&[$((stringify!($field), $spec.$field.is_some())),+])
    };
}
pub(crate) use exactly_one;

/// Exactly one of the keys is given: `(key, given)` for each.
pub(crate) fn exactly_one_of(keys: &[(&str, bool)]) -> Result<(), String> {
    if keys.iter().filter(|(_, given)| *given).count() == 1 {
        return Ok(());
    }
    let names: Vec<String> = keys.iter().map(|(k, _)| format!("`{k}`")).collect();
    Err(format!("needs exactly one of {}", names.join(", ")))
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    #[serde(default)]
    pub description: String,
    /// The base scenario: a path relative to the sweep file, or the scenario inline.
    pub base: Value,
    /// Seed of every random draw and derived road seed.
    #[serde(default)]
    pub seed: u64,
    /// Changes applied to the base for every point.
    #[serde(default)]
    pub set: Vec<SetSpec>,
    #[serde(default)]
    pub axes: Vec<AxisSpec>,
    /// How the axes combine; absent: the product of all axes in file order.
    pub combine: Option<Combine>,
    /// Metrics read from each run's summary by JSON pointer.
    #[serde(default)]
    pub collect: Vec<CollectSpec>,
    /// Derived values: expressions of the collected metrics and earlier objectives.
    #[serde(default)]
    pub objectives: Vec<ObjectiveSpec>,
    /// For `harness tune`.
    pub tune: Option<TuneSpec>,
    /// Several scenarios per point: each point (or tune candidate) runs every case with
    /// the same values, and each `collect` entry names the case it reads. The targets
    /// resolve in `base` and must resolve in every case (same FMU names).
    #[serde(default)]
    pub cases: Vec<CaseSpec>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseSpec {
    /// A name (letters, digits, '_'); `collect[].case` refers to it.
    pub name: String,
    /// A scenario file relative to the sweep file, or a scenario inline.
    pub base: Value,
}

/// Where a value goes in the scenario: exactly one of the kinds, plus how to write it.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// `"fmu.variable"` with causality parameter: `fmus[].parameters`.
    pub parameter: Option<String>,
    /// `"fmu.variable"`: `fmus[].start`.
    pub start: Option<String>,
    /// `"fmu.input"` of a signal of the base scenario.
    pub signal: Option<String>,
    /// The delay of the connection(s) into `"fmu.input"` (one name or a list).
    pub delay: Option<OneOrMany>,
    /// The scenario's stop time (s).
    pub stop_time: Option<bool>,
    /// Any place in the scenario, by JSON pointer (RFC 6901).
    pub pointer: Option<String>,
    /// For signals: `set` (default; the signal becomes this constant, or with `rows` those
    /// table rows get this value), `scale` (every value times x) or `offset` (plus x).
    pub op: Option<SignalOp>,
    /// For `signal` with `op` `set`: the table rows (0-based) whose value is set.
    pub rows: Option<Vec<usize>>,
    /// The written number as an expression of the axis value `x` (e.g. `"x - 300"`).
    pub expr: Option<String>,
    /// The written value as a string with `{x}` replaced by the axis value (delay or signal
    /// expressions, e.g. `"0.03 + {x}*0.005*math::cos(pi*t)*math::sin(0.5*pi*t)"`).
    pub format: Option<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum OneOrMany {
    One(String),
    Many(Vec<String>),
}

impl OneOrMany {
    pub fn names(&self) -> Vec<String> {
        match self {
            OneOrMany::One(s) => vec![s.clone()],
            OneOrMany::Many(v) => v.clone(),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SignalOp {
    Set,
    Scale,
    Offset,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SetSpec {
    pub target: TargetSpec,
    pub value: Value,
}

/// One axis: a name, a target, and exactly one kind of values.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisSpec {
    /// Column name in results.csv, and the name `combine` uses.
    pub name: String,
    /// Absent only for `latin_hypercube` (its dimensions have targets).
    pub target: Option<TargetSpec>,
    pub values: Option<Vec<Value>>,
    pub range: Option<RangeSpec>,
    pub uniform: Option<UniformSpec>,
    pub normal: Option<NormalSpec>,
    pub lognormal: Option<LogNormalSpec>,
    pub seeds: Option<CountSpec>,
    pub latin_hypercube: Option<LhsSpec>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scale {
    #[default]
    Linear,
    Log,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeSpec {
    pub from: f64,
    pub to: f64,
    /// Number of values, both ends included (1: only `from`).
    pub count: usize,
    #[serde(default)]
    pub scale: Scale,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UniformSpec {
    pub low: f64,
    pub high: f64,
    pub count: usize,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NormalSpec {
    pub mean: f64,
    pub sd: f64,
    pub count: usize,
}

/// `x = median * exp(sigma * z)`, z standard normal.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogNormalSpec {
    pub median: f64,
    pub sigma: f64,
    pub count: usize,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CountSpec {
    pub count: usize,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LhsSpec {
    pub count: usize,
    pub dims: Vec<LhsDim>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LhsDim {
    pub name: String,
    pub target: TargetSpec,
    pub low: f64,
    pub high: f64,
    #[serde(default)]
    pub scale: Scale,
}

/// An axis name, `{"product": [...]}` or `{"zip": [...]}`.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum Combine {
    Axis(String),
    Node(CombineNode),
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CombineNode {
    pub product: Option<Vec<Combine>>,
    pub zip: Option<Vec<Combine>>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CollectSpec {
    /// Column name; an identifier, so objectives can use it.
    pub name: String,
    /// JSON pointer into the run's summary.json, e.g. `/metrics/tracking/0/windows/1/rmse_mm`.
    pub pointer: String,
    /// With `cases`: the case whose summary this reads (required then).
    pub case: Option<String>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectiveSpec {
    pub name: String,
    /// evalexpr syntax over collected metrics and earlier objectives (`math::sqrt`, `max`...).
    pub expr: String,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuneSpec {
    /// A collected metric or an objective, minimised.
    pub objective: String,
    pub parameters: Vec<TuneParam>,
    /// `particle_swarm` (default: a global search of the box) or `pattern` (a local
    /// compass search from the parameters' `start`, for refining a known design).
    #[serde(default)]
    pub method: TuneMethod,
    /// particle_swarm: candidates per generation (particles); default 8.
    pub population: Option<usize>,
    /// particle_swarm: generations after the initial one; default 10.
    pub generations: Option<usize>,
    /// pattern: evaluations in all, the start included; default 100.
    pub evaluations: Option<usize>,
    /// pattern: the first poll step, a fraction of each parameter's searched range
    /// (log space for `scale: "log"`); default 0.25.
    pub step: Option<f64>,
    /// pattern: stop once every step is below this fraction of its range; default 0.001.
    pub min_step: Option<f64>,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TuneMethod {
    #[default]
    ParticleSwarm,
    Pattern,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuneParam {
    pub name: String,
    pub target: TargetSpec,
    pub low: f64,
    pub high: f64,
    /// `log`: searched in log space (gains spanning decades).
    #[serde(default)]
    pub scale: Scale,
    /// pattern: where the search starts (default: the middle of the searched range).
    pub start: Option<f64>,
}

/// Parse a sweep file's text; errors name the field path.
pub fn parse(text: &str, file: &Path) -> Result<SweepSpec, SweepError> {
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let msg = inner.to_string();
        let msg = msg.split(" at line ").next().unwrap_or_default().to_string();
        let field = if path == "." { String::new() } else { path };
        let msg = if inner.is_syntax() || inner.is_eof() {
            format!("{msg} (line {}, column {})", inner.line(), inner.column())
        } else if msg.starts_with("data did not match any variant") {
            format!("{msg}: expected an axis name, {{\"product\": [...]}} or {{\"zip\": [...]}} (or, for `delay`, a name or a list of names)")
        } else {
            msg
        };
        SweepError::new(file, field, msg)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_key_names_its_field_path() {
        let text = r#"{"base": "b.json", "axes": [{"name": "v", "target": {"parameter": "p.v"}, "range": {"from": 1, "to": 2, "cont": 3}}]}"#;
        let e = parse(text, Path::new("s.json")).unwrap_err();
        assert_eq!(e.field, "axes[0].range.cont", "{e}");
        assert!(e.message.contains("unknown field `cont`"), "{e}");
    }

    #[test]
    fn wrong_type_names_its_field_path() {
        let text = r#"{"base": "b.json", "seed": "one"}"#;
        let e = parse(text, Path::new("s.json")).unwrap_err();
        assert_eq!(e.field, "seed");
        assert!(e.to_string().starts_with("s.json: field `seed`: "), "{e}");
    }

    #[test]
    fn syntax_error_gives_line_and_column() {
        let e = parse("{\n\"base\": ,}", Path::new("s.json")).unwrap_err();
        assert!(e.message.contains("line 2"), "{e}");
    }
}
