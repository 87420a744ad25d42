//! Expressions of time `t` (evalexpr syntax), used for signals and delays.
//!
//! Names an expression may use: `t` (s), `pi` and `math::pi`, `e` and `math::e`, and the
//! paper's delay profiles in seconds (`scenarios.md` section 1):
//!
//! - `tau1 = 0.010 + 0.005*sin(pi*t)`
//! - `tau2 = 0.020 + 0.005*cos(0.5*pi*t)`
//! - `tau3 = 0.030 + 0.005*cos(pi*t)*sin(0.5*pi*t)`
//!
//! plus evalexpr's builtin functions (`math::sin`, `math::cos`, `math::exp`, `min`, `max`,
//! `if(cond, a, b)`, ...). evalexpr divides integers as integers (`1/2` is 0): write
//! `1.0/2`. The result may be an integer or a float; anything else is an error.

use evalexpr::{DefaultNumericTypes, EvalexprError, Node, Value};
use std::f64::consts::{E, PI};

pub fn tau1(t: f64) -> f64 {
    0.010 + 0.005 * (PI * t).sin()
}

pub fn tau2(t: f64) -> f64 {
    0.020 + 0.005 * (0.5 * PI * t).cos()
}

pub fn tau3(t: f64) -> f64 {
    0.030 + 0.005 * (PI * t).cos() * (0.5 * PI * t).sin()
}

/// The names an expression may read, for error messages.
pub const NAMES: [&str; 8] = [
    "t", "pi", "math::pi", "e", "math::e", "tau1", "tau2", "tau3",
];

/// The evaluation context: fixed names, looked up by a `match` (no hashing per step).
struct TimeContext {
    t: Value,
    tau: [Value; 3],
    pi: Value,
    e: Value,
}

impl TimeContext {
    fn at(t: f64) -> Self {
        TimeContext {
            t: Value::Float(t),
            tau: [
                Value::Float(tau1(t)),
                Value::Float(tau2(t)),
                Value::Float(tau3(t)),
            ],
            pi: Value::Float(PI),
            e: Value::Float(E),
        }
    }
}

impl evalexpr::Context for TimeContext {
    type NumericTypes = DefaultNumericTypes;

    fn get_value(&self, identifier: &str) -> Option<&Value> {
        match identifier {
            "t" => Some(&self.t),
            "pi" | "math::pi" => Some(&self.pi),
            "e" | "math::e" => Some(&self.e),
            "tau1" => Some(&self.tau[0]),
            "tau2" => Some(&self.tau[1]),
            "tau3" => Some(&self.tau[2]),
            _ => None,
        }
    }

    fn call_function(
        &self,
        identifier: &str,
        _argument: &Value,
    ) -> evalexpr::EvalexprResult<Value> {
        Err(EvalexprError::FunctionIdentifierNotFound(
            identifier.to_string(),
        ))
    }

    fn are_builtin_functions_disabled(&self) -> bool {
        false
    }

    fn set_builtin_functions_disabled(&mut self, _disabled: bool) -> evalexpr::EvalexprResult<()> {
        Err(EvalexprError::CustomMessage("fixed context".into()))
    }
}

/// A compiled expression of `t`.
#[derive(Debug, Clone)]
pub struct TimeExpr {
    text: String,
    node: Node,
    uses_tau: bool,
}

impl TimeExpr {
    /// Parse `text`; refuse names other than [`NAMES`] (with the nearest ones).
    pub fn parse(text: &str) -> Result<Self, String> {
        let node = evalexpr::build_operator_tree::<DefaultNumericTypes>(text)
            .map_err(|e| format!("cannot parse expression \"{text}\": {e}"))?;
        let allowed = NAMES;
        let mut uses_tau = false;
        for id in node.iter_variable_identifiers() {
            if !allowed.contains(&id) {
                let near = crate::names::nearest_names(id, allowed, 3);
                return Err(format!(
                    "expression \"{text}\" uses unknown name '{id}' (known: t, pi, e, tau1, tau2, tau3; nearest: {})",
                    near.join(", ")
                ));
            }
            uses_tau |= id.starts_with("tau");
        }
        // Results must not depend on anything but t.
        if node.iter_function_identifiers().any(|f| f == "random") {
            return Err(format!(
                "expression \"{text}\" calls random(); results must be deterministic (use a table or a seeded FMU input)"
            ));
        }
        // `a; b` evaluates `a` for nothing (the Python evaluator refuses it too).
        if node
            .iter()
            .any(|n| matches!(n.operator(), evalexpr::Operator::Chain))
        {
            return Err(format!(
                "expression \"{text}\" chains expressions with ';'; only a value of t is allowed"
            ));
        }
        if node.iter_write_variable_identifiers().next().is_some() {
            return Err(format!(
                "expression \"{text}\" assigns to a variable; only a value of t is allowed"
            ));
        }
        let e = TimeExpr {
            text: text.to_string(),
            node,
            uses_tau,
        };
        // Evaluate once so a type error (a string, a boolean) shows before the run.
        e.eval(0.0)?;
        Ok(e)
    }

    pub fn text(&self) -> &str {
        &self.text
    }

    /// Value at time `t`.
    pub fn eval(&self, t: f64) -> Result<f64, String> {
        let ctx = if self.uses_tau {
            TimeContext::at(t)
        } else {
            TimeContext {
                t: Value::Float(t),
                tau: [Value::Empty, Value::Empty, Value::Empty],
                pi: Value::Float(PI),
                e: Value::Float(E),
            }
        };
        match self.node.eval_with_context(&ctx) {
            Ok(Value::Float(x)) => Ok(x),
            Ok(Value::Int(i)) => Ok(i as f64),
            Ok(v) => Err(format!(
                "expression \"{}\" gives {v} at t = {t}, not a number",
                self.text
            )),
            Err(e) => Err(format!(
                "expression \"{}\" fails at t = {t}: {e}",
                self.text
            )),
        }
    }
}

/// Stored as its text (an FMU state, a scenario): parsing it back gives the same tree.
impl serde::Serialize for TimeExpr {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.text)
    }
}

impl<'de> serde::Deserialize<'de> for TimeExpr {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        TimeExpr::parse(&text).map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn named_profiles_match_the_paper() {
        let e = TimeExpr::parse("tau3").unwrap();
        for k in 0..100 {
            let t = k as f64 * 0.173;
            assert_eq!(e.eval(t).unwrap(), tau3(t));
        }
        // tau1 at t = 0.5: 10 ms + 5 ms*sin(pi/2) = 15 ms.
        assert!((tau1(0.5) - 0.015).abs() < 1e-15);
        assert!((tau2(0.0) - 0.025).abs() < 1e-15);
        assert!((tau3(0.0) - 0.030).abs() < 1e-15);
    }

    #[test]
    fn expression_of_t_with_math_pi() {
        let e = TimeExpr::parse("0.010 + 0.005*math::sin(math::pi*t)").unwrap();
        assert_eq!(e.eval(0.37).unwrap(), 0.010 + 0.005 * (PI * 0.37).sin());
        assert_eq!(TimeExpr::parse("2").unwrap().eval(1.0).unwrap(), 2.0);
    }

    #[test]
    fn unknown_name_is_refused_with_nearest() {
        let err = TimeExpr::parse("tua3 + 1").unwrap_err();
        assert!(err.contains("'tua3'"), "{err}");
        assert!(err.contains("tau3"), "{err}");
    }

    #[test]
    fn random_is_refused() {
        let err = TimeExpr::parse("0.01 + 0.001*random()").unwrap_err();
        assert!(err.contains("random"), "{err}");
    }

    #[test]
    fn serde_stores_the_text_and_parses_it_back() {
        let e = TimeExpr::parse("tau1 + 0.001*t").unwrap();
        let json = serde_json::to_string(&e).unwrap();
        assert_eq!(json, "\"tau1 + 0.001*t\"");
        let back: TimeExpr = serde_json::from_str(&json).unwrap();
        assert_eq!(back.eval(0.3).unwrap(), e.eval(0.3).unwrap());
        assert!(serde_json::from_str::<TimeExpr>("\"tua1\"").is_err());
    }

    #[test]
    fn non_numeric_result_is_refused() {
        assert!(TimeExpr::parse("t > 1").is_err());
        assert!(TimeExpr::parse("0.1 +").is_err());
    }
}
