//! A signal as one line of text: an expression of `t`, or a table of points. The signal
//! FMU's String parameters hold this text, and the SSP export writes a scenario's signals
//! in it, so a signal fed by the master and one fed by the FMU are the same values.
//!
//! Syntax: `linear: t v; t v; ...` or `step: t v; t v; ...` is a table (`;` between
//! points, white space between a point's time and value; the rules of
//! [`Table`](crate::Table)); anything else is an expression of `t` ([`TimeExpr`]), a
//! constant included (`0.05`).

use crate::table::{Interpolation, Table};
use crate::TimeExpr;

/// What a signal channel computes.
#[derive(Debug, Clone)]
pub enum SignalSource {
    Expr(TimeExpr),
    Table(Table),
}

impl SignalSource {
    pub fn parse(text: &str) -> Result<Self, String> {
        let trimmed = text.trim();
        for interpolation in [Interpolation::Linear, Interpolation::Step] {
            let Some(rest) = trimmed
                .strip_prefix(interpolation.name())
                .and_then(|r| r.trim_start().strip_prefix(':'))
            else {
                continue;
            };
            let mut points = Vec::new();
            for (i, p) in rest.split(';').map(str::trim).enumerate() {
                if p.is_empty() && i > 0 {
                    continue; // a trailing ';'
                }
                let nums: Vec<&str> = p.split_whitespace().collect();
                let parse = |s: &str| {
                    s.parse::<f64>()
                        .map_err(|_| format!("table point {i} \"{p}\": \"{s}\" is not a number"))
                };
                if nums.len() != 2 {
                    return Err(format!(
                        "table point {i} \"{p}\": write a time and a value (\"t v\")"
                    ));
                }
                points.push([parse(nums[0])?, parse(nums[1])?]);
            }
            return Table::new(&points, interpolation).map(SignalSource::Table);
        }
        TimeExpr::parse(trimmed).map(SignalSource::Expr)
    }

    /// The text this source parses from (for a table: every number as Rust's shortest
    /// round-trip decimal, so the points come back bit for bit).
    pub fn text(&self) -> String {
        match self {
            SignalSource::Expr(e) => e.text().to_string(),
            SignalSource::Table(t) => table_text(t),
        }
    }

    pub fn eval(&self, t: f64) -> Result<f64, String> {
        match self {
            SignalSource::Expr(e) => e.eval(t),
            SignalSource::Table(table) => Ok(table.eval(t)),
        }
    }
}

/// A table in the [`SignalSource`] syntax.
pub fn table_text(table: &Table) -> String {
    let points: Vec<String> = table
        .t
        .iter()
        .zip(&table.v)
        .map(|(t, v)| format!("{t:?} {v:?}"))
        .collect();
    format!("{}: {}", table.interpolation.name(), points.join("; "))
}

/// A constant in the [`SignalSource`] syntax (an expression that evaluates to `x` exactly).
pub fn constant_text(x: f64) -> String {
    format!("{x:?}")
}

impl serde::Serialize for SignalSource {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.text())
    }
}

impl<'de> serde::Deserialize<'de> for SignalSource {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        SignalSource::parse(&text).map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_and_expressions_round_trip_bit_for_bit() {
        let points = [[0.0, 300.0], [4.0, 300.0], [4.5, 330.1]];
        let t = Table::new(&points, Interpolation::Linear).unwrap();
        let text = table_text(&t);
        assert_eq!(text, "linear: 0.0 300.0; 4.0 300.0; 4.5 330.1");
        match SignalSource::parse(&text).unwrap() {
            SignalSource::Table(back) => assert_eq!(back, t),
            other => panic!("{other:?}"),
        }
        let odd = 0.1 + 0.2;
        let c = SignalSource::parse(&constant_text(odd)).unwrap();
        assert_eq!(c.eval(3.0).unwrap().to_bits(), odd.to_bits());
        let e = SignalSource::parse("0.018*math::cos(0.01*t)").unwrap();
        assert_eq!(e.eval(2.0).unwrap(), 0.018 * (0.01f64 * 2.0).cos());
    }

    #[test]
    fn step_tables_switch_and_bad_text_is_named() {
        let s = SignalSource::parse("step: 0 0; 5 0.05;").unwrap();
        assert_eq!(s.eval(4.9).unwrap(), 0.0);
        assert_eq!(s.eval(5.0).unwrap(), 0.05);
        let e = SignalSource::parse("linear: 0 1; 2").unwrap_err();
        assert!(e.contains("point 1 \"2\""), "{e}");
        let e = SignalSource::parse("step: 0 x").unwrap_err();
        assert!(e.contains("\"x\" is not a number"), "{e}");
        let e = SignalSource::parse("linear: 1 0; 0 1").unwrap_err();
        assert!(e.contains("must not decrease"), "{e}");
        assert!(SignalSource::parse("tau4").unwrap_err().contains("tau4"));
    }
}
