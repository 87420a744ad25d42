//! What a model provides to the export layer: its identity, its variable table and its
//! physics callbacks. Nothing here knows about C; the `api` module does the FFI.

use serde::{de::DeserializeOwned, Serialize};
use std::path::Path;

/// FMI 2.0 causality of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

/// FMI 2.0 variability of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// FMI 2.0 `initial` attribute.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// Why a model refused something: a value, a combination of parameters, a resource, a
/// restored state. The message names the thing and the value; the layer adds the FMI
/// function and the variable name when it logs it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct ModelError(pub String);

impl ModelError {
    pub fn new(reason: impl std::fmt::Display) -> Self {
        ModelError(reason.to_string())
    }
}

impl From<String> for ModelError {
    fn from(s: String) -> Self {
        ModelError(s)
    }
}

impl From<&str> for ModelError {
    fn from(s: &str) -> Self {
        ModelError(s.to_string())
    }
}

/// What a setter did with a value. `Accepted` is the hot path and allocates nothing.
#[derive(Debug, Clone, PartialEq, Eq)]
#[must_use]
pub enum SetOutcome {
    /// Stored as given.
    Accepted,
    /// Stored, but changed or doubtful (for example clamped): returned as fmi2Warning.
    Warning(String),
    /// Not stored: returned as fmi2Error, the variable keeps its value.
    Refused(ModelError),
}

impl SetOutcome {
    pub fn refused(reason: impl std::fmt::Display) -> Self {
        SetOutcome::Refused(ModelError::new(reason))
    }
    pub fn is_refused(&self) -> bool {
        matches!(self, SetOutcome::Refused(_))
    }
    /// `Accepted` -> `Ok(None)`, `Warning(w)` -> `Ok(Some(w))`, `Refused(e)` -> `Err(e)`.
    pub fn into_result(self) -> Result<Option<String>, ModelError> {
        match self {
            SetOutcome::Accepted => Ok(None),
            SetOutcome::Warning(w) => Ok(Some(w)),
            SetOutcome::Refused(e) => Err(e),
        }
    }
}

impl<E: std::fmt::Display> From<Result<(), E>> for SetOutcome {
    fn from(r: Result<(), E>) -> Self {
        match r {
            Ok(()) => SetOutcome::Accepted,
            Err(e) => SetOutcome::refused(e),
        }
    }
}

impl<E: std::fmt::Display> From<Result<Option<String>, E>> for SetOutcome {
    fn from(r: Result<Option<String>, E>) -> Self {
        match r {
            Ok(None) => SetOutcome::Accepted,
            Ok(Some(w)) => SetOutcome::Warning(w),
            Err(e) => SetOutcome::refused(e),
        }
    }
}

/// How the layer reads and writes one variable of a model `M`.
pub enum Access<M> {
    Real {
        get: fn(&M) -> f64,
        set: Option<fn(&mut M, f64) -> SetOutcome>,
    },
    Integer {
        get: fn(&M) -> i32,
        set: Option<fn(&mut M, i32) -> SetOutcome>,
    },
    Boolean {
        get: fn(&M) -> bool,
        set: Option<fn(&mut M, bool) -> SetOutcome>,
    },
    String {
        get: fn(&M) -> String,
        set: Option<fn(&mut M, &str) -> SetOutcome>,
    },
}

/// FMI 2.0 base type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BaseType {
    Real,
    Integer,
    Boolean,
    String,
}

impl<M> Access<M> {
    pub fn base_type(&self) -> BaseType {
        match self {
            Access::Real { .. } => BaseType::Real,
            Access::Integer { .. } => BaseType::Integer,
            Access::Boolean { .. } => BaseType::Boolean,
            Access::String { .. } => BaseType::String,
        }
    }
    pub fn is_settable(&self) -> bool {
        match self {
            Access::Real { set, .. } => set.is_some(),
            Access::Integer { set, .. } => set.is_some(),
            Access::Boolean { set, .. } => set.is_some(),
            Access::String { set, .. } => set.is_some(),
        }
    }
}

/// One row of the variable table. The table is the single source of truth: the
/// modelDescription.xml, the value references and the start values all come from it.
/// Start values are read with the getter from `Model::new_default()`, so a parameter's
/// default lives in one place: the model's own `Default`.
pub struct Variable<M> {
    pub name: &'static str,
    pub description: &'static str,
    pub causality: Causality,
    pub variability: Variability,
    /// `None` lets the XML generator use the standard's default for the combination.
    pub initial: Option<Initial>,
    /// Unit name for Real variables (declared in `<UnitDefinitions>`).
    pub unit: Option<&'static str>,
    /// Valid range of a Real variable: written as `min`/`max` into the model description
    /// and enforced by the layer before the setter runs.
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub access: Access<M>,
    /// Names of the inputs this output depends on directly within one step
    /// (direct feedthrough). Empty: depends on none.
    pub depends_on: &'static [&'static str],
}

/// `Variable::integer` and the like: a variable of that base type, otherwise as
/// [`Variable::real`] makes it.
macro_rules! typed_constructors {
    ($($new:ident($value:ty) => $kind:ident;)*) => {$(
        #[doc = concat!("A ", stringify!($kind), " variable; chain the builder methods to fill in the rest.")]
        pub fn $new(
            name: &'static str,
            causality: Causality,
            variability: Variability,
            get: fn(&M) -> $value,
        ) -> Self {
            Variable {
                access: Access::$kind { get, set: None },
                ..Self::real(name, causality, variability, |_| 0.0)
            }
        }
    )*};
}

/// `Variable::set_real` and the like: make a variable of that base type settable (on a
/// variable of another type they do nothing).
macro_rules! setters {
    ($($setter:ident($value:ty) => $kind:ident;)*) => {$(
        #[doc = concat!("Makes a ", stringify!($kind), " variable settable.")]
        pub fn $setter(mut self, f: fn(&mut M, $value) -> SetOutcome) -> Self {
            if let Access::$kind { set, .. } = &mut self.access {
                *set = Some(f);
            }
            self
        }
    )*};
}

impl<M> Variable<M> {
    /// A Real variable; chain the builder methods to fill in the rest.
    pub fn real(
        name: &'static str,
        causality: Causality,
        variability: Variability,
        get: fn(&M) -> f64,
    ) -> Self {
        Variable {
            name,
            description: "",
            causality,
            variability,
            initial: None,
            unit: None,
            min: None,
            max: None,
            access: Access::Real { get, set: None },
            depends_on: &[],
        }
    }
    typed_constructors! {
        integer(i32) => Integer;
        boolean(bool) => Boolean;
        string(String) => String;
    }
    pub fn describe(mut self, description: &'static str) -> Self {
        self.description = description;
        self
    }
    pub fn unit(mut self, unit: &'static str) -> Self {
        self.unit = Some(unit);
        self
    }
    /// The valid range of a Real variable (either end optional).
    pub fn range(mut self, min: Option<f64>, max: Option<f64>) -> Self {
        self.min = min;
        self.max = max;
        self
    }
    pub fn initial(mut self, initial: Initial) -> Self {
        self.initial = Some(initial);
        self
    }
    pub fn depends_on(mut self, inputs: &'static [&'static str]) -> Self {
        self.depends_on = inputs;
        self
    }
    setters! {
        set_real(f64) => Real;
        set_integer(i32) => Integer;
        set_boolean(bool) => Boolean;
        set_string(&str) => String;
    }
}

/// Identity and capabilities of a model, written into modelDescription.xml.
pub struct ModelInfo {
    pub model_name: &'static str,
    /// C identifier; equals the shared library's file stem.
    pub model_identifier: &'static str,
    /// `{...}` GUID; `fmi2Instantiate` refuses any other.
    pub guid: &'static str,
    pub description: &'static str,
    pub author: &'static str,
    pub version: &'static str,
    /// `<DefaultExperiment>`: start, stop, tolerance (None: omitted), step size.
    pub default_start: f64,
    pub default_stop: f64,
    pub default_step: f64,
    /// Model-specific log categories beyond the layer's own (name, description).
    pub extra_log_categories: &'static [(&'static str, &'static str)],
}

impl ModelInfo {
    /// A model whose name is its identifier, with no author or version and the default
    /// experiment 0..1 s at 1 ms; the builders below fill in the rest at compile time.
    pub const fn new(
        model_identifier: &'static str,
        guid: &'static str,
        description: &'static str,
    ) -> Self {
        ModelInfo {
            model_name: model_identifier,
            model_identifier,
            guid,
            description,
            author: "",
            version: "",
            default_start: 0.0,
            default_stop: 1.0,
            default_step: 1e-3,
            extra_log_categories: &[],
        }
    }

    /// A model name other than the identifier.
    pub const fn named(self, model_name: &'static str) -> Self {
        ModelInfo { model_name, ..self }
    }

    pub const fn author(self, author: &'static str) -> Self {
        ModelInfo { author, ..self }
    }

    /// Usually `env!("CARGO_PKG_VERSION")` of the model's crate.
    pub const fn version(self, version: &'static str) -> Self {
        ModelInfo { version, ..self }
    }

    /// `<DefaultExperiment>` start, stop and step size (s).
    pub const fn experiment(self, start: f64, stop: f64, step: f64) -> Self {
        ModelInfo {
            default_start: start,
            default_stop: stop,
            default_step: step,
            ..self
        }
    }

    pub const fn log_categories(self, extra: &'static [(&'static str, &'static str)]) -> Self {
        ModelInfo {
            extra_log_categories: extra,
            ..self
        }
    }
}

/// Outcome of one `fmi2DoStep`.
#[derive(Debug, Clone, PartialEq)]
#[must_use]
pub enum StepOutcome {
    Ok,
    /// Step done; the message is logged with `fmi2Warning`.
    Warning(String),
    /// The step could not be completed; the model's state is the last good one at
    /// `last_successful_time` (a time within the step, or its start).
    Discard {
        message: String,
        last_successful_time: f64,
    },
    /// The model cannot go on. Its last good state stays readable.
    Error(ModelError),
}

/// Messages a model sends to the host during a callback (routed through the host's
/// logger by the layer, filtered by the enabled categories).
pub trait Log {
    /// Informational message, category `logEvents`.
    fn info(&mut self, message: &str);
    /// Warning that does not by itself change the return status, category `logStatusWarning`.
    fn warning(&mut self, message: &str);
    /// A message in one of the model's `extra_log_categories`.
    fn category(&mut self, category: &str, message: &str);
}

/// A [`Log`] that keeps every message as `info: ..`, `warning: ..` or `<category>: ..`:
/// for tests of a model's callbacks without a host.
#[derive(Debug, Default, Clone)]
pub struct MemoryLog(pub Vec<String>);

impl Log for MemoryLog {
    fn info(&mut self, message: &str) {
        self.0.push(format!("info: {message}"));
    }
    fn warning(&mut self, message: &str) {
        self.0.push(format!("warning: {message}"));
    }
    fn category(&mut self, category: &str, message: &str) {
        self.0.push(format!("{category}: {message}"));
    }
}

/// A model the layer can export as an FMI 2.0 Co-Simulation FMU.
///
/// `Clone` gives `fmi2GetFMUstate`; serde gives `fmi2SerializeFMUstate` (the layer owns
/// the byte format). Both must capture every internal buffer so that a restored instance
/// continues bit-identically.
pub trait Model: Sized + Clone + Send + Serialize + DeserializeOwned + 'static {
    /// Identity and capabilities, written into modelDescription.xml.
    const INFO: ModelInfo;

    /// `canHandleVariableCommunicationStepSize`: whether `fmi2DoStep` accepts a step size
    /// other than the first one's (a model whose history is indexed by steps does not).
    const VARIABLE_STEP: bool = true;

    /// The variable table (build it with [`variables!`](crate::variables)). Value
    /// references are assigned per base type in table order.
    fn variables() -> Vec<Variable<Self>>;

    /// A fresh model with every parameter and input at its default. No I/O.
    fn new_default() -> Self;

    /// Called in `fmi2Instantiate` and again in `fmi2Reset` with the decoded
    /// `fmuResourceLocation` directory. An error makes `fmi2Instantiate` return NULL.
    fn load_resources(
        &mut self,
        _resources: Option<&Path>,
        _log: &mut dyn Log,
    ) -> Result<(), ModelError> {
        Ok(())
    }

    /// `fmi2SetupExperiment`.
    fn setup_experiment(
        &mut self,
        _start_time: f64,
        _stop_time: Option<f64>,
        _tolerance: Option<f64>,
    ) -> Result<(), ModelError> {
        Ok(())
    }

    /// `fmi2ExitInitializationMode`: parameters and start values are final; compute the
    /// initial state and the initial outputs.
    fn exit_initialization(&mut self, start_time: f64, log: &mut dyn Log)
        -> Result<(), ModelError>;

    /// Advance from `t` to `t + h` (both from the layer's integer step counter).
    fn do_step(&mut self, t: f64, h: f64, log: &mut dyn Log) -> StepOutcome;

    /// Checks a model state decoded by `fmi2DeSerializeFMUstate` before it is accepted
    /// (the layer has already checked its own fields). Default: every decoded value is
    /// acceptable.
    fn check_restored(&self) -> Result<(), ModelError> {
        Ok(())
    }
}
