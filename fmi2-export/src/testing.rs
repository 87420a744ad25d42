//! A model driven through its variable table by name, without a host (and without the
//! layer's checks): for tests of a model's own callbacks, as [`crate::MemoryLog`].

use crate::model::{Access, Model, Variable};

/// A setter's outcome as a result: the warning, if any, or the refusal's message.
pub type SetResult = Result<Option<String>, String>;

/// The variable `name` of `M`'s table.
///
/// # Panics
/// If `M` has no variable `name`.
pub fn variable<M: Model>(name: &str) -> Variable<M> {
    M::variables()
        .into_iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
}

/// The value of the Real variable `name`.
///
/// # Panics
/// If `name` is not a Real variable of `M`.
pub fn get_real<M: Model>(m: &M, name: &str) -> f64 {
    match variable::<M>(name).access {
        Access::Real { get, .. } => get(m),
        _ => panic!("{name} is not a Real"),
    }
}

/// The value of the String variable `name`.
///
/// # Panics
/// If `name` is not a String variable of `M`.
pub fn get_string<M: Model>(m: &M, name: &str) -> String {
    match variable::<M>(name).access {
        Access::String { get, .. } => get(m),
        _ => panic!("{name} is not a String"),
    }
}

/// Sets the Real variable `name` to `v` through its setter.
///
/// # Panics
/// If `name` is not a settable Real variable of `M`.
pub fn set_real<M: Model>(m: &mut M, name: &str, v: f64) -> SetResult {
    match variable::<M>(name).access {
        Access::Real { set: Some(s), .. } => s(m, v).into_result().map_err(|e| e.to_string()),
        _ => panic!("{name} is not a settable Real"),
    }
}

/// Sets the Integer variable `name` to `v` through its setter.
///
/// # Panics
/// If `name` is not a settable Integer variable of `M`.
pub fn set_integer<M: Model>(m: &mut M, name: &str, v: i32) -> SetResult {
    match variable::<M>(name).access {
        Access::Integer { set: Some(s), .. } => s(m, v).into_result().map_err(|e| e.to_string()),
        _ => panic!("{name} is not a settable Integer"),
    }
}

/// Sets the String variable `name` to `v` through its setter.
///
/// # Panics
/// If `name` is not a settable String variable of `M`.
pub fn set_string<M: Model>(m: &mut M, name: &str, v: &str) -> SetResult {
    match variable::<M>(name).access {
        Access::String { set: Some(s), .. } => s(m, v).into_result().map_err(|e| e.to_string()),
        _ => panic!("{name} is not a settable String"),
    }
}

/// `exit_initialization` at t = 0 with a log of its own: the refusal's message, if any.
pub fn initialize<M: Model>(m: &mut M) -> Result<(), String> {
    m.exit_initialization(0.0, &mut crate::MemoryLog::default())
        .map_err(|e| e.to_string())
}
