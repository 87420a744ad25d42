//! Comparing a candidate's result with a reference result, variable by variable.

use super::band::{band_outliers, strict, strict_ratio};
use super::files::{time_tol, Table};
use cosim::fmi2::model_description::{compare_units, ModelXml, UnitMatch};

/// The pass/fail rules.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rules {
    pub rtol: f64,
    pub atol: f64,
    /// Largest fraction of band outliers that still passes: 0.1 as
    /// `fmpy.cross_check.validate_result` ("more than 10 % of the samples outside epsilon
    /// band" is a problem); FMPy's HTML report shows 0 green and up to 10 % yellow.
    pub band_max_outliers: f64,
}

impl Default for Rules {
    fn default() -> Self {
        Rules {
            rtol: 1e-6,
            atol: 1e-9,
            band_max_outliers: 0.1,
        }
    }
}

/// Why a variable was or was not compared.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    Compared,
    /// Present in both, units differ: reported, not compared, counts as a failure.
    UnitMismatch {
        candidate: String,
        reference: String,
    },
    OnlyInCandidate,
    OnlyInReference,
}

/// One row of the report.
#[derive(Debug, Clone, PartialEq)]
pub struct VariableReport {
    pub name: String,
    pub unit: Option<String>,
    pub status: Status,
    /// Units differ in name but have the same definition.
    pub equivalent_units: bool,
    pub points: usize,
    pub max_abs: f64,
    pub t_max_abs: f64,
    /// max |a - b| / |b| over the points with b != 0 (a == b counts 0).
    pub max_rel: f64,
    pub t_max_rel: f64,
    /// max |a - b| / (atol + rtol |b|): the strict rule passes when <= 1.
    pub strict_ratio: f64,
    pub t_strict: f64,
    pub strict_failures: usize,
    pub band_outliers: usize,
    pub band_samples: usize,
    pub t_first_outlier: Option<f64>,
    pub strict_pass: bool,
    pub band_pass: bool,
}

impl VariableReport {
    fn new(name: &str, unit: Option<String>, status: Status) -> Self {
        VariableReport {
            name: name.to_string(),
            unit,
            status,
            equivalent_units: false,
            points: 0,
            max_abs: 0.0,
            t_max_abs: f64::NAN,
            max_rel: 0.0,
            t_max_rel: f64::NAN,
            strict_ratio: 0.0,
            t_strict: f64::NAN,
            strict_failures: 0,
            band_outliers: 0,
            band_samples: 0,
            t_first_outlier: None,
            strict_pass: false,
            band_pass: false,
        }
    }

    /// Counts against the verdict (a unit mismatch does; a name in one side only does not).
    pub fn fails(&self) -> bool {
        match self.status {
            Status::Compared => !(self.strict_pass && self.band_pass),
            Status::UnitMismatch { .. } => true,
            Status::OnlyInCandidate | Status::OnlyInReference => false,
        }
    }

    /// FMPy's outlier fraction of the band rule.
    pub fn band_fraction(&self) -> f64 {
        if self.band_samples == 0 {
            0.0
        } else {
            self.band_outliers as f64 / self.band_samples as f64
        }
    }
}

/// The whole comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    pub variables: Vec<VariableReport>,
    /// The compared time span.
    pub t_from: f64,
    pub t_to: f64,
    /// Reference points where the candidate had no sample at the same time and was
    /// interpolated linearly (the strict rule is meant for a common grid).
    pub interpolated_points: usize,
}

impl Comparison {
    pub fn passed(&self) -> bool {
        self.variables.iter().all(|v| !v.fails())
            && self.variables.iter().any(|v| v.status == Status::Compared)
    }
}

/// Candidate values at the reference times: the sample at the same time if there is one
/// (the k-th of repeated times for the k-th repetition), else linear interpolation.
fn align(cand_t: &[f64], ref_t: &[f64]) -> (Vec<Alignment>, usize) {
    let mut out = Vec::with_capacity(ref_t.len());
    let mut interpolated = 0;
    let mut prev_t = f64::NAN;
    let mut repeat = 0usize;
    for &t in ref_t {
        if t == prev_t {
            repeat += 1;
        } else {
            repeat = 0;
            prev_t = t;
        }
        let tol = time_tol(t);
        let first = cand_t.partition_point(|&c| c < t - tol);
        let last = cand_t.partition_point(|&c| c <= t + tol);
        if first < last {
            out.push(Alignment::At((first + repeat).min(last - 1)));
            continue;
        }
        interpolated += 1;
        if first == 0 || first >= cand_t.len() {
            out.push(Alignment::Outside);
        } else {
            let (a, b) = (first - 1, first);
            let w = (t - cand_t[a]) / (cand_t[b] - cand_t[a]);
            out.push(Alignment::Between(a, b, w));
        }
    }
    (out, interpolated)
}

#[derive(Debug, Clone, Copy)]
enum Alignment {
    At(usize),
    Between(usize, usize, f64),
    Outside,
}

fn value_at(col: &[f64], a: Alignment) -> Option<f64> {
    match a {
        Alignment::At(k) => Some(col[k]),
        Alignment::Between(i, j, w) => Some(col[i] + w * (col[j] - col[i])),
        Alignment::Outside => None,
    }
}

/// Compares every output the two results share over the time span both cover. Models
/// (when known) supply the units; variables only in one side are listed.
pub fn compare(
    cand: &Table,
    cand_model: Option<&ModelXml>,
    reference: &Table,
    ref_model: Option<&ModelXml>,
    rules: Rules,
) -> Comparison {
    let t_from = cand.time[0].max(reference.time[0]);
    let t_to = cand.time[cand.len() - 1].min(reference.time[reference.len() - 1]);
    let c = cand.window(t_from, t_to);
    let r = reference.window(t_from, t_to);
    let (alignment, interpolated_points) = align(&c.time, &r.time);
    let unit_of =
        |m: Option<&ModelXml>, n: &str| m.and_then(|m| m.variable(n)).and_then(|v| v.unit.clone());
    let mut variables = Vec::new();
    for (j, name) in r.names.iter().enumerate() {
        let ref_unit = unit_of(ref_model, name);
        let Some(cj) = c.names.iter().position(|n| n == name) else {
            variables.push(VariableReport::new(name, ref_unit, Status::OnlyInReference));
            continue;
        };
        let cand_unit = unit_of(cand_model, name);
        let mut rep = VariableReport::new(
            name,
            ref_unit.clone().or(cand_unit.clone()),
            Status::Compared,
        );
        if let (Some(cm), Some(rm)) = (cand_model, ref_model) {
            match compare_units(cm, cand_unit.as_deref(), rm, ref_unit.as_deref()) {
                UnitMatch::Same => {}
                UnitMatch::Equivalent => rep.equivalent_units = true,
                UnitMatch::Different => {
                    rep.status = Status::UnitMismatch {
                        candidate: cand_unit.unwrap_or_else(|| "(none)".into()),
                        reference: ref_unit.unwrap_or_else(|| "(none)".into()),
                    };
                    variables.push(rep);
                    continue;
                }
            }
        }
        let (ccol, rcol) = (&c.columns[cj], &r.columns[j]);
        for (k, &al) in alignment.iter().enumerate() {
            let Some(a) = value_at(ccol, al) else {
                continue;
            };
            let b = rcol[k];
            let t = r.time[k];
            rep.points += 1;
            let d = (a - b).abs();
            let d_cmp = if d.is_nan() { f64::INFINITY } else { d };
            if d_cmp > rep.max_abs {
                rep.max_abs = d_cmp;
                rep.t_max_abs = t;
            }
            let rel = if d == 0.0 {
                0.0
            } else if b != 0.0 && d.is_finite() {
                d / b.abs()
            } else {
                f64::INFINITY
            };
            if rel > rep.max_rel {
                rep.max_rel = rel;
                rep.t_max_rel = t;
            }
            let ratio = strict_ratio(a, b, rules.rtol, rules.atol);
            if ratio > rep.strict_ratio {
                rep.strict_ratio = ratio;
                rep.t_strict = t;
            }
            if !strict(a, b, rules.rtol, rules.atol) {
                rep.strict_failures += 1;
            }
        }
        let band = band_outliers(&c.time, ccol, &r.time, rcol);
        rep.band_outliers = band.outliers.len();
        rep.band_samples = band.samples;
        rep.t_first_outlier = band.outliers.first().map(|&k| c.time[k]);
        rep.strict_pass = rep.points > 0 && rep.strict_failures == 0;
        rep.band_pass = rep.band_samples > 0 && band.outlier_fraction() <= rules.band_max_outliers;
        variables.push(rep);
    }
    for name in &c.names {
        if !r.names.contains(name) {
            variables.push(VariableReport::new(
                name,
                unit_of(cand_model, name),
                Status::OnlyInCandidate,
            ));
        }
    }
    Comparison {
        variables,
        t_from,
        t_to,
        interpolated_points,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(names: &[&str], t: &[f64], f: impl Fn(usize, f64) -> f64) -> Table {
        let mut tab = Table::new(names.iter().map(|s| s.to_string()).collect());
        for &tt in t {
            let row: Vec<f64> = (0..names.len()).map(|j| f(j, tt)).collect();
            tab.push_row(tt, &row);
        }
        tab
    }

    #[test]
    fn identical_results_pass_and_a_small_offset_fails_strict_only() {
        let t: Vec<f64> = (0..=1000).map(|k| k as f64 * 1e-3).collect();
        let a = table(&["x", "y"], &t, |j, t| {
            (j as f64 + 1.0) * (3.0 * t).sin() + 2.0
        });
        let cmp = compare(&a, None, &a, None, Rules::default());
        assert!(cmp.passed());
        assert_eq!(cmp.variables[0].points, 1001);
        assert_eq!(cmp.variables[0].max_abs, 0.0);
        // 1e-5 relative on y: strict fails, the 10 % band does not notice.
        let b = table(&["x", "y"], &t, |j, t| {
            let v = (j as f64 + 1.0) * (3.0 * t).sin() + 2.0;
            if j == 1 {
                v * (1.0 + 1e-5)
            } else {
                v
            }
        });
        let cmp = compare(&b, None, &a, None, Rules::default());
        assert!(!cmp.passed());
        let y = &cmp.variables[1];
        assert!(!y.strict_pass && y.band_pass, "{y:?}");
        assert!((y.max_rel - 1e-5).abs() < 1e-9, "{}", y.max_rel);
        assert!(
            y.strict_ratio > 9.0 && y.strict_ratio < 10.0,
            "{}",
            y.strict_ratio
        );
        assert!(cmp.variables[0].strict_pass);
    }

    #[test]
    fn names_in_one_side_are_listed_and_do_not_fail() {
        let t = [0.0, 0.5, 1.0];
        let a = table(&["x", "extra"], &t, |_, t| t);
        let b = table(&["x", "gone"], &t, |_, t| t);
        let cmp = compare(&a, None, &b, None, Rules::default());
        let status: Vec<(&str, &Status)> = cmp
            .variables
            .iter()
            .map(|v| (v.name.as_str(), &v.status))
            .collect();
        assert_eq!(
            status,
            [
                ("x", &Status::Compared),
                ("gone", &Status::OnlyInReference),
                ("extra", &Status::OnlyInCandidate)
            ]
        );
        assert!(cmp.passed());
    }

    #[test]
    fn reference_on_a_coarser_grid_uses_the_candidates_samples_at_its_times() {
        let fine: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
        let coarse: Vec<f64> = (0..=10).map(|k| k as f64 * 0.1).collect();
        let a = table(&["x"], &fine, |_, t| t * t);
        let b = table(&["x"], &coarse, |_, t| t * t);
        let cmp = compare(&a, None, &b, None, Rules::default());
        assert_eq!(cmp.interpolated_points, 0);
        assert_eq!(cmp.variables[0].points, 11);
        assert!(cmp.variables[0].max_abs < 1e-15);
        // A shorter candidate is compared over the span both cover.
        let short = a.window(0.0, 0.5);
        let cmp = compare(&short, None, &b, None, Rules::default());
        assert_eq!((cmp.t_from, cmp.t_to), (0.0, 0.5));
        assert_eq!(cmp.variables[0].points, 6);
    }
}
