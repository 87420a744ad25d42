//! Every number in a table of REPORT.md comes through [`Numbers`]: it is looked up at its
//! source (a run's `summary.json` or derived metrics, the bench results, the paper's
//! table, or a calculation on such sources), formatted with a fixed number of decimals,
//! and recorded in order with its source. `report/summary.json` lists the records, and a
//! test checks each table cell against them and each record against its source.

use serde::Serialize;
use serde_json::Value;
use std::collections::BTreeMap;

/// Where a number comes from.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Src {
    /// `report/runs/<run>.<file>.json` at a JSON pointer (`file`: summary or derived).
    Run {
        run: String,
        file: &'static str,
        pointer: String,
    },
    /// `report/bench.json` at a JSON pointer.
    Bench { pointer: String },
    /// `report/robustness.json` (the robustness study's statistics) at a JSON pointer.
    Robustness { pointer: String },
    /// A number printed in the paper (scenarios.md section 4).
    Paper { what: String, value: f64 },
    /// A calculation on other sources.
    Calc { op: Op, inputs: Vec<Src> },
}

/// Calculations a cell may show (the test re-does them).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "op", rename_all = "snake_case")]
pub enum Op {
    /// `100 * (a - b) / a` of inputs `[a, b]` (Table 3's improvement of b over a).
    Improvement,
    /// Largest input; null if any input is null (e.g. a convergence that never happens).
    Max,
    /// Largest input, nulls ignored; null if all are.
    MaxPresent,
    /// Largest magnitude; null if any input is null.
    MaxAbs,
    /// Number of inputs that are present and `<= limit`.
    CountLe { limit: f64 },
    /// Number of inputs that are present.
    CountPresent,
    /// `a + b`.
    Sum,
    /// `a * factor` (unit conversion, e.g. kg to g).
    Scale { factor: f64 },
    /// Inputs are pairs `[a1, b1, a2, b2, ...]`: how many `a_i < b_i`, a missing value
    /// counting as infinitely large (a response time that never comes).
    CountLess,
}

/// One number as printed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Entry {
    pub text: String,
    pub value: f64,
    pub decimals: usize,
    pub source: Src,
}

/// The JSON documents numbers are read from.
pub struct Sources<'a> {
    /// Per run: ("summary" | "derived") documents.
    pub runs: BTreeMap<String, (&'a Value, &'a Value)>,
    pub bench: &'a Value,
    /// The robustness document (`Value::Null` where there is none).
    pub robustness: &'a Value,
}

impl Sources<'_> {
    pub fn value(&self, src: &Src) -> Option<f64> {
        match src {
            Src::Run { run, file, pointer } => {
                let (s, d) = self.runs.get(run)?;
                let doc = if *file == "summary" { s } else { d };
                doc.pointer(pointer)?.as_f64()
            }
            Src::Bench { pointer } => self.bench.pointer(pointer)?.as_f64(),
            Src::Robustness { pointer } => self.robustness.pointer(pointer)?.as_f64(),
            Src::Paper { value, .. } => Some(*value),
            Src::Calc { op, inputs } => {
                let v: Vec<Option<f64>> = inputs.iter().map(|s| self.value(s)).collect();
                calc(*op, &v)
            }
        }
    }
}

/// The calculation of `op` on input values.
pub fn calc(op: Op, v: &[Option<f64>]) -> Option<f64> {
    match op {
        Op::Improvement => match v {
            [Some(a), Some(b)] if *a != 0.0 => Some(100.0 * (a - b) / a),
            _ => None,
        },
        Op::Max => {
            let all: Option<Vec<f64>> = v.iter().copied().collect();
            all?.into_iter().reduce(f64::max)
        }
        Op::MaxPresent => v.iter().flatten().copied().reduce(f64::max),
        Op::MaxAbs => {
            let all: Option<Vec<f64>> = v.iter().copied().collect();
            all?.into_iter().map(f64::abs).reduce(f64::max)
        }
        Op::CountLe { limit } => Some(v.iter().flatten().filter(|x| **x <= limit).count() as f64),
        Op::CountPresent => Some(v.iter().flatten().count() as f64),
        Op::Sum => match v {
            [Some(a), Some(b)] => Some(a + b),
            _ => None,
        },
        Op::Scale { factor } => match v {
            [Some(a)] => Some(a * factor),
            _ => None,
        },
        Op::CountLess => Some(
            v.chunks(2)
                .filter(|p| match p {
                    [Some(a), Some(b)] => a < b,
                    [Some(_), None] => true,
                    _ => false,
                })
                .count() as f64,
        ),
    }
}

/// Fixed-decimal text; `-0.00` prints as `0.00`.
pub fn format(value: f64, decimals: usize) -> String {
    let s = format!("{value:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

pub struct Numbers<'a> {
    pub sources: Sources<'a>,
    pub entries: Vec<Entry>,
}

impl<'a> Numbers<'a> {
    pub fn new(sources: Sources<'a>) -> Self {
        Numbers {
            sources,
            entries: Vec::new(),
        }
    }

    pub fn value(&self, src: &Src) -> Option<f64> {
        self.sources.value(src)
    }

    /// The cell text of `src`: the number (recorded), or `missing` when it has no value.
    pub fn cell_or(&mut self, src: Src, decimals: usize, missing: &str) -> String {
        match self.sources.value(&src) {
            Some(v) if v.is_finite() => {
                let text = format(v, decimals);
                self.entries.push(Entry {
                    text: text.clone(),
                    value: v,
                    decimals,
                    source: src,
                });
                text
            }
            _ => missing.to_string(),
        }
    }

    pub fn cell(&mut self, src: Src, decimals: usize) -> String {
        self.cell_or(src, decimals, "-")
    }
}

/// Source helpers.
pub fn sum(run: &str, pointer: impl Into<String>) -> Src {
    Src::Run {
        run: run.to_string(),
        file: "summary",
        pointer: pointer.into(),
    }
}
pub fn der(run: &str, pointer: impl Into<String>) -> Src {
    Src::Run {
        run: run.to_string(),
        file: "derived",
        pointer: pointer.into(),
    }
}
pub fn bench(pointer: impl Into<String>) -> Src {
    Src::Bench {
        pointer: pointer.into(),
    }
}
pub fn paper(what: impl Into<String>, value: f64) -> Src {
    Src::Paper {
        what: what.into(),
        value,
    }
}
pub fn calc_of(op: Op, inputs: Vec<Src>) -> Src {
    Src::Calc { op, inputs }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn improvement_matches_the_papers_table() {
        // Table 3, 0-5 s: (0.6273 - 0.1521) / 0.6273 = 75.75 %.
        let v = calc(Op::Improvement, &[Some(0.6273), Some(0.1521)]).unwrap();
        assert_eq!(format(v, 2), "75.75");
        assert_eq!(calc(Op::Improvement, &[None, Some(1.0)]), None);
    }

    #[test]
    fn max_and_counts_treat_missing_values_as_told() {
        let v = [Some(1.0), None, Some(3.0)];
        assert_eq!(calc(Op::Max, &v), None);
        assert_eq!(calc(Op::MaxPresent, &v), Some(3.0));
        assert_eq!(calc(Op::MaxAbs, &[Some(-4.0), Some(3.0)]), Some(4.0));
        assert_eq!(calc(Op::MaxAbs, &v), None);
        assert_eq!(calc(Op::CountLe { limit: 2.0 }, &v), Some(1.0));
        assert_eq!(calc(Op::CountPresent, &v), Some(2.0));
        let pairs = [
            Some(1.0),
            Some(2.0),
            Some(3.0),
            Some(2.0),
            Some(1.0),
            None,
            None,
            Some(1.0),
        ];
        assert_eq!(calc(Op::CountLess, &pairs), Some(2.0));
    }

    #[test]
    fn negative_zero_prints_without_sign() {
        assert_eq!(format(-0.0001, 2), "0.00");
        assert_eq!(format(-0.01, 2), "-0.01");
    }
}
