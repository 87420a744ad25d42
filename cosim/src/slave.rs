//! The `Slave` interface the master steps (after libcosim's `slave`): one co-simulation
//! unit with variables addressed by value reference. `Fmi2Slave` implements it through the
//! `fmi` crate, `MockSlave` in pure Rust for tests.

use std::fmt;

/// The base type of a variable. FMI enumerations are exchanged as integers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
}

impl fmt::Display for VarType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

impl fmt::Display for Causality {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        })
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

impl fmt::Display for Initial {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        })
    }
}

/// What the master knows of one variable (from modelDescription.xml for an FMU).
#[derive(Debug, Clone, PartialEq)]
pub struct VariableInfo {
    pub name: String,
    pub value_reference: u32,
    pub var_type: VarType,
    pub causality: Causality,
    pub variability: Variability,
    /// The effective `initial`: the declared one, or the FMI 2.0 default for the
    /// causality/variability pair (table in section 2.2.7 of the standard). `None` for
    /// inputs and the independent variable, which have no `initial`.
    pub initial: Option<Initial>,
}

impl VariableInfo {
    /// The FMI 2.0 default of `initial` when the attribute is absent.
    pub fn default_initial(causality: Causality, variability: Variability) -> Option<Initial> {
        use Causality as C;
        use Variability as V;
        match (causality, variability) {
            (C::Input, _) | (C::Independent, _) => None,
            (_, V::Constant) => Some(Initial::Exact),
            (C::Parameter, _) => Some(Initial::Exact),
            (C::CalculatedParameter, _) => Some(Initial::Calculated),
            (C::Output, _) | (C::Local, _) => Some(Initial::Calculated),
        }
    }

    /// May the master give this variable a value before initialization (instantiated
    /// state)? FMI 2.0: variability != constant and initial exact or approx.
    pub fn settable_before_init(&self) -> bool {
        self.variability != Variability::Constant
            && matches!(self.initial, Some(Initial::Exact) | Some(Initial::Approx))
            && self.causality != Causality::Input
    }
}

/// A non-OK status from an FMU call.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailStatus {
    Discard,
    Error,
    Fatal,
    /// `fmi2Pending`: the master does not support asynchronous steps.
    Pending,
}

impl fmt::Display for FailStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            FailStatus::Discard => "fmi2Discard",
            FailStatus::Error => "fmi2Error",
            FailStatus::Fatal => "fmi2Fatal",
            FailStatus::Pending => "fmi2Pending",
        })
    }
}

/// A failed call: which FMI function, what it returned, and what the FMU logged about it.
#[derive(Debug, Clone, PartialEq)]
pub struct SlaveError {
    pub call: &'static str,
    pub status: FailStatus,
    /// The FMU's own log messages around the failure, if it logged any.
    pub detail: String,
}

impl SlaveError {
    pub fn new(call: &'static str, status: FailStatus) -> Self {
        SlaveError {
            call,
            status,
            detail: String::new(),
        }
    }
}

impl fmt::Display for SlaveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} returned {}", self.call, self.status)?;
        if !self.detail.is_empty() {
            write!(f, " ({})", self.detail)?;
        }
        Ok(())
    }
}

pub type SlaveResult<T = ()> = Result<T, SlaveError>;

/// One co-simulation unit. Calls follow the FMI 2.0 CS sequence: setters for parameters
/// and exact/approx start values, `setup_experiment`, `enter_initialization_mode`, input
/// setters, `exit_initialization_mode`, then per step setters, `do_step`, getters.
pub trait Slave {
    /// The instance name the scenario gave it (unique in a system).
    fn instance_name(&self) -> &str;
    /// The model's name (modelName in modelDescription.xml, or the mock's kind).
    fn model_name(&self) -> &str;
    /// Every variable, in modelDescription.xml order.
    fn variables(&self) -> &[VariableInfo];
    /// Calls so far that returned fmi2Warning (the value was changed or is doubtful).
    fn warnings(&self) -> u64 {
        0
    }
    /// Warning messages it logged so far (an FMU may warn and still return fmi2OK).
    fn logged_warnings(&self) -> u64 {
        0
    }

    fn setup_experiment(&mut self, start_time: f64, stop_time: Option<f64>) -> SlaveResult;
    fn enter_initialization_mode(&mut self) -> SlaveResult;
    fn exit_initialization_mode(&mut self) -> SlaveResult;
    /// Advance from the communication point `t` by `h`.
    fn do_step(&mut self, t: f64, h: f64) -> SlaveResult;
    fn terminate(&mut self) -> SlaveResult;

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> SlaveResult;
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> SlaveResult;
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> SlaveResult;
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> SlaveResult;
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> SlaveResult;
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> SlaveResult;
    /// Strings are copied out before the next call (FMI only lends the pointers).
    fn get_string(&mut self, vrs: &[u32]) -> SlaveResult<Vec<String>>;
    fn set_string(&mut self, vrs: &[u32], values: &[String]) -> SlaveResult;

    /// The variable called `name`, if there is one.
    fn variable(&self, name: &str) -> Option<&VariableInfo> {
        self.variables().iter().find(|v| v.name == name)
    }
}

/// "Did you mean" lists (shared with the delay expressions, which suggest names too).
pub use transport_delay::names::{edit_distance, nearest_names};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_initial_follows_the_fmi2_table() {
        use Causality as C;
        use Variability as V;
        for (c, v, initial) in [
            (C::Parameter, V::Fixed, Some(Initial::Exact)),
            (C::Output, V::Continuous, Some(Initial::Calculated)),
            (C::Input, V::Continuous, None),
            (C::CalculatedParameter, V::Fixed, Some(Initial::Calculated)),
            (C::Output, V::Constant, Some(Initial::Exact)),
        ] {
            assert_eq!(VariableInfo::default_initial(c, v), initial, "{c:?} {v:?}");
        }
    }
}
