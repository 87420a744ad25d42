//! The variable-table dialect every FMU of the project writes its table in:
//! [`variables!`](crate::variables). One row per variable; the row says what the
//! variable is (kind, type, name, unit, description), where it lives in the model, and how
//! a value is checked before it is stored. The layer derives the value references, the
//! start values (read back from `Model::new_default()`) and the XML from the same rows.
//!
//! ```text
//! variables![Model;
//!     // settable Real: kind is parameter (fixed), tunable or input
//!     [parameter Real "A_as" in "m2", "Effective area", params.a_as,
//!         min = 0.01, max = 1.0,              // optional: into the XML, enforced when set
//!         check = my_check,                   // optional: fn(&str, &mut f64) -> SetOutcome
//!         then = Model::refresh],             // optional: fn(&mut Model) after storing
//!     [input Real "m_s" in "kg", "Sprung mass", inputs.m_s, check = input_check],
//!     // read-only: kind is output or calculated (calculatedParameter)
//!     [output Real "z_s" in "m", "Body displacement", |s| s.outputs().z_s],
//!     [output Real "a" in "m/s2", "Acceleration", |s| s.acceleration(), depends ["F"]],
//!     // Integer fields of any integer type, checked as i32
//!     [parameter Integer "N_road", "Frequencies", params.n_road, check = at_least_2],
//!     [output Integer "mode", "Valve mode", |s| s.mode],
//!     [parameter Boolean "adaptation", "Adapt the weights", params.adaptation],
//!     [output Boolean "saturated", "Duty clipped", |s| s.saturated],
//!     // String: an option (an enum shown and parsed by name) or free text
//!     [parameter String "law", "Control law", params.law, show = Law::name, parse = parse_law],
//!     [parameter String "label", "Free text", label],
//! ]
//! ```
//!
//! A model that keeps the valid ranges of its variables in one table of its own (a slice
//! of rows with fields `name: &str`, `min: f64`, `max: f64`) names it once:
//! `variables![Model, ranges = RANGES; ...]`. Every Real and Integer row then takes its
//! `min`/`max` from the table row of the same name (looked up at compile time; a row's own
//! `min =`/`max =` wins), writes them into the XML and enforces them after the row's
//! `check`: a check that clamps (a PWM duty) brings the value inside, one that refuses
//! explains why, and a value outside that no check caught is refused by the layer.

use crate::model::SetOutcome;

/// A Real that is not finite is never stored.
#[inline(always)]
pub fn finite(name: &str, v: f64) -> Option<SetOutcome> {
    if v.is_finite() {
        None
    } else {
        Some(not_finite(name, v))
    }
}

#[cold]
#[inline(never)]
fn not_finite(name: &str, v: f64) -> SetOutcome {
    SetOutcome::refused(format!("{name} = {v} is not finite"))
}

/// Whether two names are equal, usable in constants (the compile-time range look-up).
pub const fn same_name(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// The declared range of a Real or Integer, checked after the model's own check (which
/// may clamp the value into it).
#[inline(always)]
pub fn in_range(name: &str, v: f64, min: Option<f64>, max: Option<f64>) -> Option<SetOutcome> {
    let below = min.is_some_and(|lo| v < lo);
    let above = max.is_some_and(|hi| v > hi);
    if below || above {
        Some(out_of_range(name, v, min, max))
    } else {
        None
    }
}

#[cold]
#[inline(never)]
fn out_of_range(name: &str, v: f64, min: Option<f64>, max: Option<f64>) -> SetOutcome {
    let lo = min.map_or("-inf".to_string(), |x| x.to_string());
    let hi = max.map_or("inf".to_string(), |x| x.to_string());
    SetOutcome::refused(format!(
        "{name} = {v} is outside the valid range [{lo}, {hi}]"
    ))
}

/// An Integer that does not fit the model's field type.
#[cold]
#[inline(never)]
pub fn does_not_fit(name: &str, v: i32) -> SetOutcome {
    SetOutcome::refused(format!("{name} = {v} is out of range for this variable"))
}

/// An option's name that the model's parser refused.
#[cold]
#[inline(never)]
pub fn bad_option(name: &str, reason: impl std::fmt::Display) -> SetOutcome {
    SetOutcome::refused(format!("{name}: {reason}"))
}

/// Builds a model's variable table from rows; see the [module docs](crate::table).
#[macro_export]
macro_rules! variables {
    ($M:ty, ranges = $ranges:expr; $([$($row:tt)*]),* $(,)?) => {
        vec![$($crate::variable!($M [$ranges]; $($row)*)),*]
    };
    ($M:ty; $([$($row:tt)*]),* $(,)?) => {
        vec![$($crate::variable!($M []; $($row)*)),*]
    };
}

/// One row of [`variables!`]; not meant to be called on its own.
#[doc(hidden)]
#[macro_export]
macro_rules! variable {
    // ------------------------------------------------------------------ Real, settable
    ($M:ty [$($ranges:expr)?]; $kind:ident Real $name:literal $(in $unit:literal)?, $desc:literal, $($field:ident).+
        $(, min = $min:expr)? $(, max = $max:expr)? $(, check = $check:expr)? $(, then = $then:expr)?) => {{
        let (causality, variability) = $crate::variable!(@kind $kind);
        #[allow(dead_code)] // a row with its own min and max does not read the table
        const TABLE: (Option<f64>, Option<f64>) = $crate::variable!(@bounds $name $(, $ranges)?);
        const MIN: Option<f64> = $crate::variable!(@or [$($min)?] TABLE.0);
        const MAX: Option<f64> = $crate::variable!(@or [$($max)?] TABLE.1);
        $crate::Variable::real($name, causality, variability, |m: &$M| m.$($field).+)
            .describe($desc)
            $(.unit($unit))?
            .range(MIN, MAX)
            .set_real(|m: &mut $M, v: f64| {
                if let Some(refused) = $crate::table::finite($name, v) {
                    return refused;
                }
                #[allow(unused_mut)]
                let mut v = v;
                let outcome = $crate::variable!(@check $name, v $(, $check)?);
                if outcome.is_refused() {
                    return outcome;
                }
                if let Some(refused) = $crate::table::in_range($name, v, MIN, MAX) {
                    return refused;
                }
                m.$($field).+ = v;
                $(($then)(m);)?
                outcome
            })
    }};
    // ------------------------------------------------------------------ Integer, settable
    ($M:ty [$($ranges:expr)?]; $kind:ident Integer $name:literal, $desc:literal, $($field:ident).+
        $(, check = $check:expr)? $(, then = $then:expr)?) => {{
        let (causality, variability) = $crate::variable!(@kind $kind);
        const TABLE: (Option<f64>, Option<f64>) = $crate::variable!(@bounds $name $(, $ranges)?);
        $crate::Variable::integer($name, causality, variability, |m: &$M| m.$($field).+ as i32)
            .describe($desc)
            .range(TABLE.0, TABLE.1)
            .set_integer(|m: &mut $M, v: i32| {
                #[allow(unused_mut)]
                let mut v = v;
                let outcome = $crate::variable!(@check $name, v $(, $check)?);
                if outcome.is_refused() {
                    return outcome;
                }
                if let Some(refused) = $crate::table::in_range($name, f64::from(v), TABLE.0, TABLE.1) {
                    return refused;
                }
                match ::core::convert::TryFrom::try_from(v) {
                    Ok(x) => m.$($field).+ = x,
                    Err(_) => return $crate::table::does_not_fit($name, v),
                }
                $(($then)(m);)?
                outcome
            })
    }};
    // ------------------------------------------------------------------ Boolean, settable
    ($M:ty [$($ranges:expr)?]; $kind:ident Boolean $name:literal, $desc:literal, $($field:ident).+ $(, then = $then:expr)?) => {{
        let (causality, variability) = $crate::variable!(@kind $kind);
        $crate::Variable::boolean($name, causality, variability, |m: &$M| m.$($field).+)
            .describe($desc)
            .set_boolean(|m: &mut $M, v: bool| {
                m.$($field).+ = v;
                $(($then)(m);)?
                $crate::SetOutcome::Accepted
            })
    }};
    // ------------------------------------------------------------------ String option
    ($M:ty [$($ranges:expr)?]; $kind:ident String $name:literal, $desc:literal, $($field:ident).+,
        show = $show:expr, parse = $parse:expr $(, then = $then:expr)?) => {{
        let (causality, variability) = $crate::variable!(@kind $kind);
        $crate::Variable::string($name, causality, variability, |m: &$M| ($show)(&m.$($field).+).to_string())
            .describe($desc)
            .set_string(|m: &mut $M, v: &str| {
                match ($parse)(v) {
                    Ok(x) => m.$($field).+ = x,
                    Err(e) => return $crate::table::bad_option($name, e),
                }
                $(($then)(m);)?
                $crate::SetOutcome::Accepted
            })
    }};
    // ------------------------------------------------------------------ String, free text
    ($M:ty [$($ranges:expr)?]; $kind:ident String $name:literal, $desc:literal, $($field:ident).+ $(, then = $then:expr)?) => {{
        let (causality, variability) = $crate::variable!(@kind $kind);
        $crate::Variable::string($name, causality, variability, |m: &$M| m.$($field).+.clone())
            .describe($desc)
            .set_string(|m: &mut $M, v: &str| {
                m.$($field).+ = v.to_string();
                $(($then)(m);)?
                $crate::SetOutcome::Accepted
            })
    }};
    // ------------------------------------------------------------------ read-only
    ($M:ty [$($ranges:expr)?]; $kind:ident Real $name:literal $(in $unit:literal)?, $desc:literal, |$s:ident| $get:expr
        $(, depends [$($input:literal),* $(,)?])?) => {{
        let (causality, variability) = $crate::variable!(@kind $kind);
        $crate::Variable::real($name, causality, variability, |$s: &$M| $get)
            .describe($desc)
            $(.unit($unit))?
            $(.depends_on(&[$($input),*]))?
    }};
    // Integer and Boolean: discrete, without a unit.
    ($M:ty [$($ranges:expr)?]; $kind:ident $ty:ident $name:literal, $desc:literal, |$s:ident| $get:expr
        $(, depends [$($input:literal),* $(,)?])?) => {{
        let (causality, _) = $crate::variable!(@kind $kind);
        let discrete = $crate::variable!(@discrete $ty);
        discrete($name, causality, $crate::Variability::Discrete, |$s: &$M| $get)
            .describe($desc)
            $(.depends_on(&[$($input),*]))?
    }};
    // ------------------------------------------------------------------ helpers
    (@discrete Integer) => {
        $crate::Variable::integer
    };
    (@discrete Boolean) => {
        $crate::Variable::boolean
    };
    (@kind parameter) => {
        ($crate::Causality::Parameter, $crate::Variability::Fixed)
    };
    (@kind tunable) => {
        ($crate::Causality::Parameter, $crate::Variability::Tunable)
    };
    (@kind input) => {
        ($crate::Causality::Input, $crate::Variability::Continuous)
    };
    (@kind output) => {
        ($crate::Causality::Output, $crate::Variability::Continuous)
    };
    (@kind calculated) => {
        ($crate::Causality::CalculatedParameter, $crate::Variability::Fixed)
    };
    (@or [] $table:expr) => {
        $table
    };
    (@or [$x:expr] $table:expr) => {
        Some($x)
    };
    (@bounds $name:literal) => {
        (None, None)
    };
    (@bounds $name:literal, $ranges:expr) => {{
        let ranges = $ranges;
        let mut found = (None, None);
        let mut i = 0;
        while i < ranges.len() {
            if $crate::table::same_name(ranges[i].name, $name) {
                found = (Some(ranges[i].min), Some(ranges[i].max));
            }
            i += 1;
        }
        found
    }};
    (@check $name:literal, $v:ident) => {
        $crate::SetOutcome::Accepted
    };
    (@check $name:literal, $v:ident, $check:expr) => {
        ($check)($name, &mut $v)
    };
}

#[cfg(test)]
mod tests {
    use crate::model::{Access, SetOutcome, Variable};

    /// A model's own range table: only the fields the macro reads.
    struct Row {
        name: &'static str,
        min: f64,
        max: f64,
    }

    const RANGES: &[Row] = &[
        Row {
            name: "a",
            min: 0.5,
            max: 2.0,
        },
        Row {
            name: "duty",
            min: 0.0,
            max: 1.0,
        },
        Row {
            name: "n",
            min: 2.0,
            max: 9.0,
        },
    ];

    #[derive(Default)]
    struct M {
        a: f64,
        duty: f64,
        n: u8,
        free: f64,
    }

    fn clamp_duty(name: &str, v: &mut f64) -> SetOutcome {
        let asked = *v;
        *v = v.clamp(0.0, 1.0);
        if *v == asked {
            SetOutcome::Accepted
        } else {
            SetOutcome::Warning(format!("{name} = {asked} clamped"))
        }
    }

    fn table() -> Vec<Variable<M>> {
        crate::variables![M, ranges = RANGES;
            [parameter Real "a" in "m", "A", a],
            [input Real "duty" in "1", "Duty", duty, check = clamp_duty],
            [parameter Integer "n", "Count", n],
            [parameter Real "free" in "1", "Not in the table", free, max = 3.0],
        ]
    }

    fn set_real(v: &Variable<M>, m: &mut M, x: f64) -> SetOutcome {
        match &v.access {
            Access::Real { set: Some(set), .. } => set(m, x),
            _ => unreachable!(),
        }
    }

    #[test]
    fn a_ranges_table_gives_every_row_its_bounds_and_enforces_them() {
        let vars = table();
        let bounds: Vec<_> = vars.iter().map(|v| (v.name, v.min, v.max)).collect();
        assert_eq!(
            bounds,
            [
                ("a", Some(0.5), Some(2.0)),
                ("duty", Some(0.0), Some(1.0)),
                ("n", Some(2.0), Some(9.0)),
                ("free", None, Some(3.0)),
            ]
        );
        let mut m = M::default();
        assert!(!set_real(&vars[0], &mut m, 2.0).is_refused());
        assert_eq!(m.a, 2.0);
        let refused = set_real(&vars[0], &mut m, 2.5);
        assert!(refused.is_refused());
        assert_eq!(m.a, 2.0, "a refused value is not stored");
        // The check clamps before the range is enforced: a warning, the bound stored.
        assert!(matches!(
            set_real(&vars[1], &mut m, 7.0),
            SetOutcome::Warning(_)
        ));
        assert_eq!(m.duty, 1.0);
        let Access::Integer {
            set: Some(set_n), ..
        } = &vars[2].access
        else {
            unreachable!()
        };
        assert!(set_n(&mut m, 1).is_refused());
        assert!(set_n(&mut m, 10).is_refused());
        assert!(!set_n(&mut m, 9).is_refused());
        assert_eq!(m.n, 9);
        assert!(set_real(&vars[3], &mut m, 3.5).is_refused());
    }
}
