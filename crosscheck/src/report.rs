//! The cross-check's report: the text on stdout, the one-line verdict, the timing line
//! and the per-output CSV.

use crate::compare::{Rules, Status};
use crate::drive::FmuTimes;
use crate::{Outcome, SideResult};
use std::fmt::Write as _;
use std::path::Path;

fn fmt_t(t: f64) -> String {
    if t.is_nan() {
        "-".into()
    } else {
        format!("{t:.3}")
    }
}

fn fmt_e(v: f64) -> String {
    if v.is_infinite() {
        "inf".into()
    } else {
        format!("{v:.2e}")
    }
}

fn describe_times(t: &FmuTimes) -> String {
    format!(
        "{:.3} s (load {:.3}, init {:.3}, steps {:.3})",
        t.total(),
        t.load,
        t.init,
        t.steps
    )
}

/// The human-readable report.
pub fn report(o: &Outcome, rules: &Rules) -> String {
    let mut s = String::new();
    let side = |x: &SideResult| format!("{} ({})", x.source.path().display(), x.model_name);
    let _ = writeln!(s, "candidate: {}", side(&o.candidate));
    let _ = writeln!(s, "reference: {}", side(&o.reference));
    if let Some(g) = o.grid {
        let _ = writeln!(
            s,
            "grid: {} .. {} s, step {} s ({} steps); inputs sampled at each communication point and held over the step",
            g.start,
            g.stop(),
            g.step,
            g.n
        );
    }
    let _ = writeln!(
        s,
        "compared over {} .. {} s; strict rule |a-b| <= {:e} + {:e}*|b|; band rule: FMI Cross-Check (FMPy validate_signal), pass with <= {} % outliers",
        o.comparison.t_from,
        o.comparison.t_to,
        rules.atol,
        rules.rtol,
        rules.band_max_outliers * 100.0
    );
    let w = o
        .comparison
        .variables
        .iter()
        .map(|v| v.name.len())
        .max()
        .unwrap_or(8)
        .max(8);
    let _ = writeln!(
        s,
        "{:<w$} {:<9} {:>9} {:>8} {:>9} {:>8} {:>9} {:>8} {:>6} {:>12}",
        "variable",
        "unit",
        "max|a-b|",
        "at t",
        "max rel",
        "at t",
        "strict",
        "at t",
        "strict",
        "band"
    );
    for v in o
        .comparison
        .variables
        .iter()
        .filter(|v| v.status == Status::Compared)
    {
        let unit = v.unit.clone().unwrap_or_default();
        let band = if v.band_pass {
            format!("ok {}/{}", v.band_outliers, v.band_samples)
        } else {
            format!("FAIL {}/{}", v.band_outliers, v.band_samples)
        };
        let _ = writeln!(
            s,
            "{:<w$} {:<9} {:>9} {:>8} {:>9} {:>8} {:>9} {:>8} {:>6} {:>12}",
            v.name,
            unit,
            fmt_e(v.max_abs),
            fmt_t(v.t_max_abs),
            fmt_e(v.max_rel),
            fmt_t(v.t_max_rel),
            fmt_e(v.strict_ratio),
            fmt_t(v.t_strict),
            if v.strict_pass { "ok" } else { "FAIL" },
            band
        );
    }
    let list = |st: fn(&Status) -> bool| -> Vec<String> {
        o.comparison
            .variables
            .iter()
            .filter(|v| st(&v.status))
            .map(|v| v.name.clone())
            .collect()
    };
    let only_c = list(|s| *s == Status::OnlyInCandidate);
    let only_r = list(|s| *s == Status::OnlyInReference);
    if !only_c.is_empty() {
        let _ = writeln!(
            s,
            "only in the candidate (not compared): {}",
            only_c.join(", ")
        );
    }
    if !only_r.is_empty() {
        let _ = writeln!(
            s,
            "only in the reference (not compared): {}",
            only_r.join(", ")
        );
    }
    for v in &o.comparison.variables {
        if let Status::UnitMismatch {
            candidate,
            reference,
        } = &v.status
        {
            let _ = writeln!(
                s,
                "UNIT MISMATCH {}: {candidate} in the candidate, {reference} in the reference (not compared)",
                v.name
            );
        }
        if v.equivalent_units {
            let _ = writeln!(
                s,
                "note: {}: unit names differ, definitions are equal",
                v.name
            );
        }
    }
    for i in &o.issues {
        let _ = writeln!(s, "MISMATCH {i}");
    }
    for side in [&o.candidate, &o.reference] {
        if let Some(f) = &side.failure {
            let _ = writeln!(s, "RUN FAILED {}: {f}", side.model_name);
        }
    }
    for n in &o.notes {
        let _ = writeln!(s, "note: {n}");
    }
    let _ = writeln!(s, "{}", times_line(o));
    let _ = writeln!(s, "{}", verdict_line(o));
    s
}

/// The time figures: own wall time, each FMU's own time, the harness's share.
pub fn times_line(o: &Outcome) -> String {
    let mut s = format!("times: wall {:.3} s", o.wall_seconds);
    if let Some(t) = &o.candidate.times {
        let _ = write!(s, "; candidate FMU {}", describe_times(t));
    }
    if let Some(t) = &o.reference.times {
        let _ = write!(s, "; reference FMU {}", describe_times(t));
    }
    let _ = write!(
        s,
        "; harness (wall minus FMUs) {:.3} s",
        (o.wall_seconds - o.fmu_seconds()).max(0.0)
    );
    s
}

pub fn verdict_line(o: &Outcome) -> String {
    let compared = o
        .comparison
        .variables
        .iter()
        .filter(|v| v.status == Status::Compared)
        .count();
    let failed: Vec<&str> = o
        .comparison
        .variables
        .iter()
        .filter(|v| v.fails())
        .map(|v| v.name.as_str())
        .collect();
    let worst = o
        .comparison
        .variables
        .iter()
        .filter(|v| v.status == Status::Compared)
        .max_by(|a, b| a.strict_ratio.total_cmp(&b.strict_ratio));
    let worst = worst.map_or(String::new(), |v| {
        if v.strict_ratio == 0.0 {
            return "; every compared sample identical".to_string();
        }
        format!(
            "; largest strict ratio {} ({}, max|a-b| {} at t = {})",
            fmt_e(v.strict_ratio),
            v.name,
            fmt_e(v.max_abs),
            fmt_t(v.t_max_abs)
        )
    });
    if o.passed() {
        format!("crosscheck: PASS ({compared} outputs compared{worst})")
    } else {
        let mut why = Vec::new();
        if !failed.is_empty() {
            why.push(format!("failed: {}", failed.join(", ")));
        }
        if !o.issues.is_empty() {
            why.push(format!("{} unit mismatch(es)", o.issues.len()));
        }
        if o.candidate.failure.is_some() || o.reference.failure.is_some() {
            why.push("a run stopped early".into());
        }
        if compared == 0 {
            why.push("no output compared".into());
        }
        format!(
            "crosscheck: FAIL ({compared} outputs compared; {}{worst})",
            why.join("; ")
        )
    }
}

/// The per-variable report as CSV.
pub fn write_report_csv(path: &Path, o: &Outcome) -> Result<(), String> {
    let mut s = String::from(
        "variable,unit,status,points,max_abs,t_max_abs,max_rel,t_max_rel,strict_ratio,t_strict,\
         strict_failures,strict_pass,band_outliers,band_samples,band_fraction,band_pass\n",
    );
    for v in &o.comparison.variables {
        let status = match &v.status {
            Status::Compared => "compared".to_string(),
            Status::UnitMismatch {
                candidate,
                reference,
            } => format!("unit mismatch {candidate} vs {reference}"),
            Status::OnlyInCandidate => "only in candidate".into(),
            Status::OnlyInReference => "only in reference".into(),
        };
        let _ = writeln!(
            s,
            "{},{},{},{},{:e},{},{:e},{},{:e},{},{},{},{},{},{:e},{}",
            v.name,
            v.unit.clone().unwrap_or_default(),
            status,
            v.points,
            v.max_abs,
            v.t_max_abs,
            v.max_rel,
            v.t_max_rel,
            v.strict_ratio,
            v.t_strict,
            v.strict_failures,
            v.strict_pass,
            v.band_outliers,
            v.band_samples,
            v.band_fraction(),
            v.band_pass
        );
    }
    std::fs::write(path, s).map_err(|e| format!("cannot write {}: {e}", path.display()))
}
