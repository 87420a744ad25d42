//! Communication delays on connections.
//!
//! A delayed connection reads the sender's output at `t_s - tau(t_s)`, where `t_s` is the
//! sender's communication time when the receiver reads it (after the sender's step in
//! Gauss-Seidel order, before it otherwise), linearly interpolated between the recorded
//! communication points, and the sender's initial value (at `t0`) before `t0`. With
//! `tau = 0` it is exactly the undelayed connection, so the delay adds `tau` on top of the
//! coupling scheme's own lag.
//!
//! The history is a ring buffer (`DelayLine`) holding just enough samples for the largest
//! delay the connection can ask for; a delay beyond it is an error, never a silent clamp.

use crate::expr::TimeExpr;
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::Deserialize;
use std::fmt;

/// A connection's delay.
#[derive(Debug, Clone, PartialEq)]
pub enum Delay {
    /// A constant number of seconds (JSON: a number).
    Seconds(f64),
    /// Seconds from an expression of `t` (JSON: a string, or `{"expr": ...}`); the ring
    /// buffer is sized from the largest value it takes at the run's communication points.
    Expr(String),
    /// An expression with a declared bound in seconds (JSON: `{"expr": ..., "max_delay": s}`).
    Bounded { expr: String, max_delay: f64 },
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
        }
        impl<'de> Visitor<'de> for DelayVisitor {
            type Value = Delay;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a delay: seconds (a number), an expression of t (a string), {\"steps\": n} or {\"expr\": ..., \"max_delay\": s}")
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
                match (o.steps, o.expr, o.max_delay) {
                    (Some(n), None, None) => Ok(Delay::Steps(n)),
                    (Some(_), None, Some(_)) => Err(de::Error::custom(
                        "\"max_delay\" goes with \"expr\", not \"steps\"",
                    )),
                    (None, Some(expr), None) => Ok(Delay::Expr(expr)),
                    (None, Some(expr), Some(max_delay)) => Ok(Delay::Bounded { expr, max_delay }),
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
    pub(crate) fn resolve(&self) -> Result<DelaySpec, String> {
        let bounded = |text: &str, max_delay: Option<f64>| {
            Ok(DelaySpec::Expr {
                expr: TimeExpr::parse(text)?,
                max_delay,
            })
        };
        match self {
            Delay::Seconds(x) => {
                if !x.is_finite() || *x < 0.0 {
                    return Err(format!("a delay must be >= 0 s, got {x}"));
                }
                bounded(&format!("{x:?}"), Some(*x))
            }
            Delay::Expr(e) => bounded(e, None),
            Delay::Bounded { expr, max_delay } => {
                if !max_delay.is_finite() || *max_delay < 0.0 {
                    return Err(format!(
                        "\"max_delay\" must be a number of seconds >= 0, got {max_delay}"
                    ));
                }
                bounded(expr, Some(*max_delay))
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
    },
}

impl DelaySpec {
    pub fn describe(&self) -> String {
        match self {
            DelaySpec::Steps(n) => format!("{n} steps"),
            DelaySpec::Expr { expr, .. } => expr.text().to_string(),
        }
    }
}

/// A ring buffer of a sender's outputs at communication points `0..=newest`.
#[derive(Debug, Clone)]
pub struct DelayLine {
    buf: Vec<f64>,
    newest: u64,
    initial: f64,
}

/// A read that needs a sample the ring no longer holds.
#[derive(Debug, Clone, PartialEq)]
pub struct DelayExceeded {
    /// The delay asked for, in steps.
    pub steps: f64,
    /// The most the ring can give, in steps.
    pub capacity_steps: u64,
}

impl DelayLine {
    /// A line that can delay by up to `max_steps` steps (fractional allowed).
    pub fn new(max_steps: f64) -> Self {
        let cap = max_steps.max(0.0).ceil() as usize + 2;
        DelayLine {
            buf: vec![0.0; cap],
            newest: 0,
            initial: 0.0,
        }
    }

    /// Start over with the value at `t0`.
    pub fn reset(&mut self, initial: f64) {
        self.newest = 0;
        self.initial = initial;
        self.buf[0] = initial;
    }

    /// Record the value at the next communication point.
    #[inline]
    pub fn push(&mut self, value: f64) {
        self.newest += 1;
        let n = self.buf.len() as u64;
        self.buf[(self.newest % n) as usize] = value;
    }

    /// Index of the newest sample (the sender's step count).
    #[inline]
    pub fn newest(&self) -> u64 {
        self.newest
    }

    /// Largest delay (steps) this ring can serve.
    pub fn capacity_steps(&self) -> u64 {
        self.buf.len() as u64 - 2
    }

    #[inline]
    fn at(&self, k: u64) -> f64 {
        self.buf[(k % self.buf.len() as u64) as usize]
    }

    /// The value `steps` communication steps before the newest sample.
    #[inline]
    pub fn read(&self, steps: f64) -> Result<f64, DelayExceeded> {
        if steps.is_nan() || steps < 0.0 || steps > self.capacity_steps() as f64 + 1e-9 {
            return Err(DelayExceeded {
                steps,
                capacity_steps: self.capacity_steps(),
            });
        }
        let q = self.newest as f64 - steps;
        if q <= 0.0 {
            return Ok(self.initial);
        }
        let i = q.floor();
        let frac = q - i;
        let i = i as u64;
        let a = self.at(i);
        if frac == 0.0 {
            Ok(a)
        } else {
            let b = self.at(i + 1);
            Ok(a + (b - a) * frac)
        }
    }

    /// The value exactly `steps` whole steps back.
    #[inline]
    pub fn read_steps(&self, steps: u64) -> Result<f64, DelayExceeded> {
        if steps > self.capacity_steps() {
            return Err(DelayExceeded {
                steps: steps as f64,
                capacity_steps: self.capacity_steps(),
            });
        }
        if steps >= self.newest {
            Ok(self.initial)
        } else {
            Ok(self.at(self.newest - steps))
        }
    }
}

/// Convert a delay in seconds to steps; a value within 1e-9 step of a whole number is
/// taken as that number, so `0.010 s` at `1 ms` reads exact samples.
#[inline]
pub fn seconds_to_steps(tau: f64, h: f64) -> f64 {
    let d = tau / h;
    let r = d.round();
    if (d - r).abs() < 1e-9 {
        r
    } else {
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp_line(max_steps: f64, n: u64) -> DelayLine {
        let mut l = DelayLine::new(max_steps);
        l.reset(0.0);
        for k in 1..=n {
            l.push(k as f64);
        }
        l
    }

    #[test]
    fn whole_and_fractional_reads_of_a_ramp() {
        let l = ramp_line(10.0, 100);
        assert_eq!(l.read(0.0).unwrap(), 100.0);
        assert_eq!(l.read(3.0).unwrap(), 97.0);
        assert_eq!(l.read(2.25).unwrap(), 97.75);
        assert_eq!(l.read_steps(10).unwrap(), 90.0);
        assert_eq!(l.read(10.0).unwrap(), 90.0);
    }

    #[test]
    fn before_start_gives_initial_value() {
        let mut l = DelayLine::new(20.0);
        l.reset(5.0);
        l.push(6.0);
        l.push(7.0);
        assert_eq!(l.read(2.0).unwrap(), 5.0);
        assert_eq!(l.read(7.5).unwrap(), 5.0);
        assert_eq!(l.read_steps(15).unwrap(), 5.0);
        assert_eq!(l.read(1.5).unwrap(), 5.5);
    }

    #[test]
    fn delay_beyond_the_ring_is_refused() {
        let l = ramp_line(4.5, 50);
        assert_eq!(l.capacity_steps(), 5);
        assert!(l.read(5.0).is_ok());
        let e = l.read(5.5).unwrap_err();
        assert_eq!(e.capacity_steps, 5);
        assert!(l.read_steps(6).is_err());
        assert!(l.read(-0.1).is_err());
        assert!(l.read(f64::NAN).is_err());
    }

    #[test]
    fn the_ring_wraps_without_losing_needed_samples() {
        // Capacity 5 steps: 7 slots, 1000 pushes: every read up to 5 back is exact.
        let l = ramp_line(5.0, 1000);
        for d in 0..=5 {
            assert_eq!(l.read_steps(d).unwrap(), (1000 - d) as f64);
        }
        assert_eq!(l.read(4.5).unwrap(), 995.5);
    }

    #[test]
    fn seconds_snap_to_whole_steps() {
        assert_eq!(seconds_to_steps(0.010, 0.001), 10.0);
        assert_eq!(seconds_to_steps(0.03, 0.001), 30.0);
        assert_eq!(seconds_to_steps(0.0125, 0.001), 12.5);
    }
}
