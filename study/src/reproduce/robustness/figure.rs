//! The robustness studies' figures: an empirical CDF per law of each metric.

use super::{by_law, number, Study, Table, METRICS, PAPER, PROPOSED, STUDIES, TUNED_KEY};
use crate::plot::{Figure, Layout, LegendPosition, Panel, Series, PALETTE};
use serde_json::{json, Value};
use std::path::Path;

/// Draws every study's figure into `report_dir` and records its name in the study's part
/// of `doc` (`figure`: the file, or null without results).
pub fn figures(root: &Path, report_dir: &Path, doc: &mut Value) -> Result<(), String> {
    for study in STUDIES {
        let drawn = figure(root, &report_dir.join(study.figure), &study)
            .map_err(|e| format!("robustness figure {}: {e}", study.figure))?;
        let part = if study == PAPER {
            &mut *doc
        } else {
            &mut doc[TUNED_KEY]
        };
        part["figure"] = if drawn {
            json!(study.figure)
        } else {
            Value::Null
        };
    }
    Ok(())
}

/// Sorted values of `metric` (in its unit) of the `ok` rows of `rows`.
fn cdf_values(
    t: &Table,
    rows: &[&Vec<String>],
    metric: &str,
    factor: f64,
) -> Result<Vec<f64>, String> {
    let (status, c) = (t.col("status")?, t.col(metric)?);
    let mut v: Vec<f64> = rows
        .iter()
        .filter(|r| r[status] == "ok")
        .filter_map(|r| number(&r[c]))
        .map(|x| x * factor)
        .collect();
    v.sort_by(f64::total_cmp);
    Ok(v)
}

/// A step line: up by 1/n at each value.
fn cdf_points(v: &[f64]) -> Vec<(f64, f64)> {
    let n = v.len() as f64;
    let mut pts = Vec::with_capacity(2 * v.len());
    for (k, x) in v.iter().enumerate() {
        pts.push((*x, k as f64 / n));
        pts.push((*x, (k + 1) as f64 / n));
    }
    pts
}

/// Empirical CDF per law of each metric of `study`, one panel per metric; with
/// [`Study::behind`], that study's [`PROPOSED`] law dashed in the same colour as this
/// one's (where its results are there). `Ok(false)`: no results, nothing drawn.
pub fn figure(root: &Path, path: &Path, study: &Study) -> Result<bool, String> {
    let results = root.join(study.results);
    if !results.is_file() {
        return Ok(false);
    }
    let t = Table::read(&results)?;
    let laws = by_law(&t)?;
    let behind = match study.behind {
        Some(b) if root.join(b.results).is_file() => Some((b, Table::read(&root.join(b.results))?)),
        _ => None,
    };
    let n = laws.first().map_or(0, |(_, r)| r.len());
    let title = if *study == PAPER {
        format!("Robustness: {n} conditions per law, empirical CDFs")
    } else {
        let mut s = format!(
            "Robustness, gains = \"{}\": {n} conditions per law, empirical CDFs",
            study.name
        );
        if let Some((b, _)) = &behind {
            s += &format!("; dashed: {PROPOSED} with gains = \"{}\"", b.name);
        }
        s
    };
    let mut fig = Figure::new(title).layout(Layout::Rows).size(1000, 1800);
    for (name, label, unit, factor) in METRICS {
        let mut panel = Panel::new(format!("{label} ({unit})"), "fraction of conditions")
            .y_range(0.0, 1.0)
            .legend(LegendPosition::LowerRight);
        let mut proposed_colour = None;
        for (k, (law, rows)) in laws.iter().enumerate() {
            if law == PROPOSED {
                proposed_colour = Some(PALETTE[k % PALETTE.len()]);
            }
            let v = cdf_values(&t, rows, name, factor)?;
            panel = panel.series(Series::line(law, cdf_points(&v)));
        }
        if let Some((b, bt)) = &behind {
            if let Some((_, rows)) = by_law(bt)?.into_iter().find(|(l, _)| l == PROPOSED) {
                let v = cdf_values(bt, &rows, name, factor)?;
                panel = panel.series(
                    Series::line(
                        format!("{PROPOSED}, gains = \"{}\"", b.name),
                        cdf_points(&v),
                    )
                    .color(proposed_colour.unwrap_or(PALETTE[0]))
                    .dashed(),
                );
            }
        }
        fig = fig.panel(panel);
    }
    fig.save_png(path).map_err(|e| e.to_string())?;
    Ok(true)
}
