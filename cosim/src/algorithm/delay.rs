//! Communication delays on connections.
//!
//! A delayed connection reads the sender's output at `t_s - tau(t_s)`, where `t_s` is the
//! sender's communication time when the receiver reads it (after the sender's step in
//! Gauss-Seidel order, before it otherwise), linearly interpolated between the recorded
//! communication points, and the sender's initial value (at `t0`) before `t0`. With
//! `tau = 0` it is exactly the undelayed connection, so the delay adds `tau` on top of the
//! coupling scheme's own lag.
//!
//! The history is a ring buffer (`DelayLine`, from `transport-delay`, which the delay FMU
//! shares) holding just enough samples for the largest delay the connection can ask for;
//! a delay beyond it is an error, never a silent clamp. In the `causal` mode the
//! delivered position never goes backwards (see `transport_delay::line`).

use crate::expr::TimeExpr;
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::Deserialize;
use std::fmt;
pub use transport_delay::{seconds_to_steps, DelayExceeded, DelayLine, DelayMode};

/// A connection's delay.
#[derive(Debug, Clone, PartialEq)]
pub enum Delay {
    /// A constant number of seconds (JSON: a number).
    Seconds(f64),
    /// Seconds from an expression of `t` (JSON: a string, or `{"expr": ...}`); the ring
    /// buffer is sized from the largest value it takes at the run's communication points.
    Expr(String),
    /// An expression with a declared bound in seconds, a mode, or both (JSON:
    /// `{"expr": ..., "max_delay": s, "mode": "exact" | "causal"}`, either key optional).
    Bounded {
        expr: String,
        max_delay: Option<f64>,
        mode: DelayMode,
    },
    /// A whole number of communication steps, exact (JSON: `{"steps": n}`).
    Steps(u64),
}

/// Parsed by serde from every JSON form above (so a bad delay gets serde's field path).
impl<'de> Deserialize<'de> for Delay {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct DelayVisitor;
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct DelayObject {
            steps: Option<u64>,
            expr: Option<String>,
            max_delay: Option<f64>,
            mode: Option<DelayMode>,
        }
        impl<'de> Visitor<'de> for DelayVisitor {
            type Value = Delay;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a delay: seconds (a number), an expression of t (a string), {\"steps\": n} or {\"expr\": ..., \"max_delay\": s, \"mode\": \"exact\" | \"causal\"}")
            }
            fn visit_f64<E: de::Error>(self, x: f64) -> Result<Delay, E> {
                Ok(Delay::Seconds(x))
            }
            fn visit_u64<E: de::Error>(self, x: u64) -> Result<Delay, E> {
                Ok(Delay::Seconds(x as f64))
            }
            fn visit_i64<E: de::Error>(self, x: i64) -> Result<Delay, E> {
                Ok(Delay::Seconds(x as f64))
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Delay, E> {
                Ok(Delay::Expr(s.to_string()))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Delay, A::Error> {
                let o = DelayObject::deserialize(de::value::MapAccessDeserializer::new(map))?;
                match (o.steps, o.expr, o.max_delay, o.mode) {
                    (Some(n), None, None, None) => Ok(Delay::Steps(n)),
                    (Some(_), None, Some(_), _) => Err(de::Error::custom(
                        "\"max_delay\" goes with \"expr\", not \"steps\"",
                    )),
                    // A constant number of steps never goes backwards: no mode to choose.
                    (Some(_), None, None, Some(_)) => Err(de::Error::custom(
                        "\"mode\" goes with \"expr\", not \"steps\" (a constant delay is causal in either mode)",
                    )),
                    (None, Some(expr), None, None) => Ok(Delay::Expr(expr)),
                    (None, Some(expr), max_delay, mode) => Ok(Delay::Bounded {
                        expr,
                        max_delay,
                        mode: mode.unwrap_or_default(),
                    }),
                    _ => Err(de::Error::custom(
                        "give exactly one of \"steps\" and \"expr\"",
                    )),
                }
            }
        }
        d.deserialize_any(DelayVisitor)
    }
}

impl Delay {
    /// Check the numbers and parse the expression.
    pub fn resolve(&self) -> Result<DelaySpec, String> {
        let bounded = |text: &str, max_delay: Option<f64>, mode: DelayMode| {
            Ok(DelaySpec::Expr {
                expr: TimeExpr::parse(text)?,
                max_delay,
                mode,
            })
        };
        match self {
            Delay::Seconds(x) => {
                if !x.is_finite() || *x < 0.0 {
                    return Err(format!("a delay must be >= 0 s, got {x}"));
                }
                bounded(&format!("{x:?}"), Some(*x), DelayMode::Exact)
            }
            Delay::Expr(e) => bounded(e, None, DelayMode::Exact),
            Delay::Bounded {
                expr,
                max_delay,
                mode,
            } => {
                if let Some(m) = max_delay {
                    if !m.is_finite() || *m < 0.0 {
                        return Err(format!(
                            "\"max_delay\" must be a number of seconds >= 0, got {m}"
                        ));
                    }
                }
                bounded(expr, *max_delay, *mode)
            }
            Delay::Steps(n) => Ok(DelaySpec::Steps(*n)),
        }
    }
}

/// How long a connection's delay is.
#[derive(Debug, Clone)]
pub enum DelaySpec {
    /// A whole number of communication steps (exact, no interpolation).
    Steps(u64),
    /// Seconds, from an expression of `t`; `max_delay` (s) bounds it if declared,
    /// otherwise the expression is sampled at every communication point of the run.
    Expr {
        expr: TimeExpr,
        max_delay: Option<f64>,
        mode: DelayMode,
    },
}

impl DelaySpec {
    /// The largest delay (s) over a run of `n` steps of `h` from `t0`: for an expression
    /// its declared `max_delay`, else its largest value at the communication points.
    pub fn max_seconds(&self, t0: f64, h: f64, n: u64) -> Result<f64, String> {
        match self {
            DelaySpec::Steps(k) => Ok(*k as f64 * h),
            DelaySpec::Expr {
                max_delay: Some(m), ..
            } => Ok(*m),
            DelaySpec::Expr { expr, .. } => expr.max_delay(t0, h, n),
        }
    }

    pub fn describe(&self) -> String {
        match self {
            DelaySpec::Steps(n) => format!("{n} steps"),
            DelaySpec::Expr {
                expr,
                mode: DelayMode::Exact,
                ..
            } => expr.text().to_string(),
            DelaySpec::Expr { expr, mode, .. } => format!("{} ({})", expr.text(), mode.name()),
        }
    }
}
