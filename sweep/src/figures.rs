//! PNG figures of a finished sweep, one per collected metric and objective, in
//! `DIR/figures/<name>.png`: with one design axis (lists, ranges) the metric against it,
//! the mean over repetitions (seeds, random axes) with the min-max band and every
//! repetition as a dot; with two, a heat map of the mean; otherwise a histogram.

use crate::engine;
use crate::font::ensure_font;
use crate::plan::ColumnKind;
use crate::study::Study;
use crate::target::cell;
use plotters::prelude::*;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// An x position: numbers as they are, other values as categories in plan order.
struct Positions {
    labels: Vec<String>,
    numeric: bool,
}

impl Positions {
    fn new(values: &[&Value]) -> Self {
        let numeric = values.iter().all(|v| v.is_number());
        let mut labels: Vec<String> = Vec::new();
        for v in values {
            let c = cell(v);
            if !labels.contains(&c) {
                labels.push(c);
            }
        }
        Positions { labels, numeric }
    }
    fn at(&self, v: &Value) -> f64 {
        if self.numeric {
            v.as_f64().unwrap_or(f64::NAN)
        } else {
            self.labels
                .iter()
                .position(|l| *l == cell(v))
                .map_or(f64::NAN, |i| i as f64)
        }
    }
}

/// The smallest and largest finite value (`None`: there is none): the data extent of a
/// plot axis (here and in the study's figures).
pub fn finite_extent(xs: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in xs.filter(|x| x.is_finite()) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    lo.is_finite().then_some((lo, hi))
}

fn range(xs: impl Iterator<Item = f64>) -> (f64, f64) {
    let Some((lo, hi)) = finite_extent(xs) else {
        return (0.0, 1.0);
    };
    let pad = if hi > lo {
        0.06 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1.0)
    };
    (lo - pad, hi + pad)
}

/// Viridis-like colour ramp, u in [0, 1].
fn ramp(u: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 5] = [
        (68, 1, 84),
        (59, 82, 139),
        (33, 145, 140),
        (94, 201, 98),
        (253, 231, 37),
    ];
    let u = u.clamp(0.0, 1.0) * 4.0;
    let i = (u.floor() as usize).min(3);
    let f = u - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

type Err = String;
fn e(x: impl std::fmt::Display) -> Err {
    x.to_string()
}

/// Draw every figure; returns the files written.
pub fn draw(study: &Study, out: &Path) -> Result<Vec<PathBuf>, String> {
    ensure_font()?;
    let records = engine::existing_records(study, out).map_err(e)?;
    let dir = out.join("figures");
    std::fs::create_dir_all(&dir).map_err(|x| format!("cannot create {}: {x}", dir.display()))?;
    let design: Vec<usize> = (0..study.columns.len())
        .filter(|&c| study.columns[c].kind == ColumnKind::Design)
        .collect();
    let first_out = 1 + usize::from(study.is_tune()) + study.columns.len();
    let names: Vec<String> = study
        .metrics
        .iter()
        .map(|m| m.name.clone())
        .chain(study.objectives.iter().map(|o| o.name.clone()))
        .collect();
    let mut files = Vec::new();
    for (k, name) in names.iter().enumerate() {
        // (point values, metric) of the points that gave a number.
        let data: Vec<(&[Value], f64)> = records
            .values()
            .filter(|r| r.ok)
            .filter_map(|r| {
                let y: f64 = r.row.get(first_out + k)?.parse().ok()?;
                let vals = study.points.get(r.index)?;
                y.is_finite().then_some((vals.as_slice(), y))
            })
            .collect();
        let path = dir.join(format!("{name}.png"));
        let root = BitMapBackend::new(&path, (960, 640)).into_drawing_area();
        root.fill(&WHITE).map_err(e)?;
        let caption = format!("{name}: {} of {} points", data.len(), study.points.len());
        match design.as_slice() {
            [c] => line_figure(&root, study, *c, name, &caption, &data)?,
            [a, b] => heat_map(&root, study, *a, *b, name, &caption, &data)?,
            _ => histogram(&root, name, &caption, &data)?,
        }
        root.present().map_err(e)?;
        files.push(path.clone());
    }
    Ok(files)
}

fn line_figure(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    study: &Study,
    c: usize,
    name: &str,
    caption: &str,
    data: &[(&[Value], f64)],
) -> Result<(), Err> {
    let col = &study.columns[c];
    let pos = Positions::new(&study.points.iter().map(|p| &p[c]).collect::<Vec<_>>());
    let mut groups: BTreeMap<u64, (f64, Vec<f64>)> = BTreeMap::new();
    for (v, y) in data {
        let x = pos.at(&v[c]);
        groups
            .entry(x.to_bits() ^ (1 << 63))
            .or_insert((x, Vec::new()))
            .1
            .push(*y);
    }
    let mut stats: Vec<(f64, f64, f64, f64)> = groups
        .values()
        .map(|(x, ys)| {
            let mean = ys.iter().sum::<f64>() / ys.len() as f64;
            let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (*x, mean, lo, hi)
        })
        .collect();
    stats.sort_by(|a, b| a.0.total_cmp(&b.0));
    let xr = if pos.numeric {
        range(stats.iter().map(|s| s.0))
    } else {
        (-0.5, pos.labels.len() as f64 - 0.5)
    };
    let yr = range(data.iter().map(|d| d.1));
    let reps = data.len() as f64 / stats.len().max(1) as f64;
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("{caption}, mean and min-max over {reps:.0} repetitions"),
            ("sans-serif", 20),
        )
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(e)?;
    let labels = pos.labels.clone();
    let numeric = pos.numeric;
    let fmt = move |x: &f64| {
        if numeric {
            format!("{x}")
        } else {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 {
                labels.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        }
    };
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(col.name.as_str())
        .y_desc(name)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .x_label_formatter(&fmt);
    if !numeric {
        mesh.x_labels(pos.labels.len().max(2));
    }
    mesh.draw().map_err(e)?;
    let blue = RGBColor(0, 114, 178);
    if stats.len() > 1 && numeric {
        let band: Vec<(f64, f64)> = stats
            .iter()
            .map(|s| (s.0, s.3))
            .chain(stats.iter().rev().map(|s| (s.0, s.2)))
            .collect();
        chart
            .draw_series(std::iter::once(Polygon::new(band, blue.mix(0.18))))
            .map_err(e)?
            .label("min-max")
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 20, y + 5)], blue.mix(0.18).filled())
            });
    } else {
        chart
            .draw_series(
                stats
                    .iter()
                    .map(|s| PathElement::new(vec![(s.0, s.2), (s.0, s.3)], blue.stroke_width(3))),
            )
            .map_err(e)?;
    }
    chart
        .draw_series(
            data.iter()
                .map(|(v, y)| Circle::new((pos.at(&v[c]), *y), 3, RGBColor(90, 90, 90).filled())),
        )
        .map_err(e)?
        .label("each repetition")
        .legend(|(x, y)| Circle::new((x + 10, y), 3, RGBColor(90, 90, 90).filled()));
    // Categories are not on a line: their means are short bars.
    let mean_series: Vec<PathElement<(f64, f64)>> = if numeric {
        vec![PathElement::new(
            stats.iter().map(|s| (s.0, s.1)).collect::<Vec<_>>(),
            blue.stroke_width(2),
        )]
    } else {
        stats
            .iter()
            .map(|s| {
                PathElement::new(
                    vec![(s.0 - 0.2, s.1), (s.0 + 0.2, s.1)],
                    blue.stroke_width(2),
                )
            })
            .collect()
    };
    chart
        .draw_series(mean_series)
        .map_err(e)?
        .label("mean")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], blue.stroke_width(2)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(e)?;
    Ok(())
}

fn heat_map(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    study: &Study,
    a: usize,
    b: usize,
    name: &str,
    caption: &str,
    data: &[(&[Value], f64)],
) -> Result<(), Err> {
    // Cells by category (plan order), so a log range or a string axis is a regular grid.
    let px = Positions {
        numeric: false,
        ..Positions::new(&study.points.iter().map(|p| &p[a]).collect::<Vec<_>>())
    };
    let py = Positions {
        numeric: false,
        ..Positions::new(&study.points.iter().map(|p| &p[b]).collect::<Vec<_>>())
    };
    let mut cells: BTreeMap<(usize, usize), Vec<f64>> = BTreeMap::new();
    for (v, y) in data {
        cells
            .entry((px.at(&v[a]) as usize, py.at(&v[b]) as usize))
            .or_default()
            .push(*y);
    }
    let means: Vec<((usize, usize), f64)> = cells
        .iter()
        .map(|(k, ys)| (*k, ys.iter().sum::<f64>() / ys.len() as f64))
        .collect();
    let (lo, hi) = means
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), (_, m)| {
            (l.min(*m), h.max(*m))
        });
    let (nx, ny) = (px.labels.len(), py.labels.len());
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("{caption}, mean per cell ({lo:.4} dark .. {hi:.4} bright)"),
            ("sans-serif", 20),
        )
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(90)
        .build_cartesian_2d(-0.5..nx as f64 - 0.5, -0.5..ny as f64 - 0.5)
        .map_err(e)?;
    let (lx, ly) = (px.labels.clone(), py.labels.clone());
    let fx = move |x: &f64| {
        lx.get(x.round().max(0.0) as usize)
            .filter(|_| (x - x.round()).abs() < 1e-6)
            .cloned()
            .unwrap_or_default()
    };
    let fy = move |y: &f64| {
        ly.get(y.round().max(0.0) as usize)
            .filter(|_| (y - y.round()).abs() < 1e-6)
            .cloned()
            .unwrap_or_default()
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(study.columns[a].name.as_str())
        .y_desc(study.columns[b].name.as_str())
        .x_labels(nx.max(2))
        .y_labels(ny.max(2))
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()
        .map_err(e)?;
    let span = if hi > lo { hi - lo } else { 1.0 };
    chart
        .draw_series(means.iter().map(|((i, j), m)| {
            let (x, y) = (*i as f64, *j as f64);
            Rectangle::new(
                [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)],
                ramp((m - lo) / span).filled(),
            )
        }))
        .map_err(e)?;
    if nx * ny <= 400 {
        chart
            .draw_series(means.iter().map(|((i, j), m)| {
                let u = (m - lo) / span;
                let color = if u > 0.6 { BLACK } else { WHITE };
                Text::new(
                    format!("{m:.3}"),
                    (*i as f64 - 0.2, *j as f64),
                    ("sans-serif", 14).into_font().color(&color),
                )
            }))
            .map_err(e)?;
    }
    let _ = name;
    Ok(())
}

fn histogram(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    name: &str,
    caption: &str,
    data: &[(&[Value], f64)],
) -> Result<(), Err> {
    let ys: Vec<f64> = data.iter().map(|d| d.1).collect();
    let (lo, hi) = range(ys.iter().copied());
    let bins = ((ys.len() as f64).sqrt().ceil() as usize).clamp(5, 40);
    let w = (hi - lo) / bins as f64;
    let mut counts = vec![0usize; bins];
    for y in &ys {
        counts[(((y - lo) / w) as usize).min(bins - 1)] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.1;
    let mut chart = ChartBuilder::on(root)
        .caption(format!("{caption}, histogram"), ("sans-serif", 20))
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(lo..hi, 0.0..top)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(name)
        .y_desc("points")
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()
        .map_err(e)?;
    chart
        .draw_series(counts.iter().enumerate().map(|(i, n)| {
            let x0 = lo + i as f64 * w;
            Rectangle::new(
                [(x0, 0.0), (x0 + w, *n as f64)],
                RGBColor(0, 114, 178).mix(0.7).filled(),
            )
        }))
        .map_err(e)?;
    Ok(())
}
