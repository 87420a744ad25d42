//! The report's PNG figures, drawn with the shared helper `crate::plot` from the runs'
//! recorded series (every 10th sample of a 1 ms run; zooms at full resolution).

use super::exec::RunData;
use crate::plot::{Figure, Layout, LegendPosition, Panel, Series};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

/// The series every figure reads (the other runs drop their traces).
pub const USED: &[&str] = &[
    "plant.delta",
    "plant.z_s",
    "plant.m_s",
    "plant.F_d",
    "plant.F_d_tanh",
    "controller.x_d",
    "controller.x_d_dot",
    "controller.e1",
    "controller.m_s_hat",
    "controller.F_delta_hat",
    "controller.F_damper_model",
];

/// Runs whose traces the figures use.
pub fn runs_used() -> Vec<String> {
    let mut v = Vec::new();
    for fig in ["fig6a", "fig6b"] {
        for tau in ["tau1", "tau2", "tau3"] {
            v.push(format!("{fig}_{tau}"));
            v.push(format!("{fig}_{tau}_flat"));
        }
    }
    for law in ["adaptive", "hmpc", "pi"] {
        v.push(format!("table3_{law}"));
        v.push(format!("table3_{law}_flat"));
    }
    v.push("table3_adaptive_flat__sign0".into());
    v.push("table3_adaptive_flat__no_static_start".into());
    v.push("fig6a_tau3__meas_filter".into());
    v.push("table3_adaptive_literal".into());
    // The tuned preset's figures (issue 13), over the paper preset's tau3 runs above.
    for run in TUNED_RUNS {
        v.push(format!("{run}__tuned"));
    }
    v
}

/// Paper-preset runs that have a `__tuned` twin drawn in the tuned figures.
const TUNED_RUNS: [&str; 4] = [
    "fig6a_tau3",
    "fig6a_tau3_flat",
    "fig6b_tau3",
    "fig6b_tau3_flat",
];

const STRIDE: usize = 10;
const TAU_COLOURS: [(u8, u8, u8); 3] = [(0, 114, 178), (0, 158, 115), (213, 94, 0)];
const BLACK: (u8, u8, u8) = (0, 0, 0);
const GREY: (u8, u8, u8) = (120, 120, 120);

fn span(r: &RunData) -> (f64, f64) {
    (
        r.traces.time.first().copied().unwrap_or(0.0),
        r.traces.time.last().copied().unwrap_or(1.0),
    )
}

/// Line width of measured traces: plotters draws wide polylines with spikes at the sharp
/// reversals of noisy (road) traces, so these stay one pixel wide.
const TRACE: u32 = 1;

fn pts(r: &RunData, var: &str, scale: f64) -> Vec<(f64, f64)> {
    let (a, b) = span(r);
    r.traces.points(var, a, b, STRIDE, scale)
}

/// Difference of two series (or a series and the sum of two), every STRIDE-th sample.
fn diff(r: &RunData, a: &str, b: &[&str], from: f64, to: f64, stride: usize) -> Vec<(f64, f64)> {
    let t = &r.traces;
    let Some(x) = t.get(a) else { return Vec::new() };
    let ys: Vec<&[f64]> = b.iter().filter_map(|n| t.get(n)).collect();
    if ys.len() != b.len() {
        return Vec::new();
    }
    t.time
        .iter()
        .enumerate()
        .filter(|(k, tt)| k % stride == 0 && **tt >= from - 1e-9 && **tt <= to + 1e-9)
        .map(|(k, tt)| (*tt, x[k] - ys.iter().map(|y| y[k]).sum::<f64>()))
        .collect()
}

/// Fig. 7's two panels, empty: the mass estimate, and its error titled `error_title`.
fn mass_panels(error_title: &str) -> (Panel, Panel) {
    let est = Panel::new("time [s]", "sprung mass [kg]")
        .title("estimate m_s_hat and true m_s")
        .legend(LegendPosition::UpperRight);
    let err = Panel::new("time [s]", "m_s_hat - m_s [kg]")
        .title(error_title)
        .legend(LegendPosition::UpperRight);
    (est, err)
}

/// Queues a figure; [`draw_all`] draws the queue in parallel.
fn save(
    mut fig: Figure,
    _dir: &Path,
    name: &str,
    out: &mut Vec<(Figure, String)>,
) -> Result<(), String> {
    for p in &mut fig.panels {
        for s in &mut p.series {
            // Traces, not the two-point bound lines.
            if s.points.len() > 2 {
                s.width = TRACE;
            }
        }
    }
    out.push((fig, name.to_string()));
    Ok(())
}

/// Draws every figure into `dir`; returns the file names written.
pub fn draw_all(runs: &BTreeMap<String, RunData>, dir: &Path) -> Result<Vec<String>, String> {
    draw(build_all(runs, dir)?, dir)
}

/// Draws queued figures into `dir` in parallel (PNG encoding is the costly part; each file
/// is independent); returns the file names written, in queue order.
pub fn draw(queue: Vec<(Figure, String)>, dir: &Path) -> Result<Vec<String>, String> {
    queue
        .par_iter()
        .map(|(fig, name)| {
            fig.save_png(&dir.join(name))
                .map(|_| name.clone())
                .map_err(|e| e.to_string())
        })
        .collect()
}

/// Every figure of the runs, with its file name (not drawn yet).
pub fn build_all(
    runs: &BTreeMap<String, RunData>,
    dir: &Path,
) -> Result<Vec<(Figure, String)>, String> {
    let mut out: Vec<(Figure, String)> = Vec::new();
    let get = |n: &str| runs.get(n);
    for (fig, speed) in [("fig6a", 40), ("fig6b", 100)] {
        let mut panels = Vec::new();
        for (suffix, what) in [
            ("", format!("road class B at {speed} km/h")),
            ("_flat", "flat road".to_string()),
        ] {
            let mut p = Panel::new("time [s]", "deflection delta [mm]")
                .title(format!("{fig}: height under delays tau1..tau3, {what}"))
                .legend(LegendPosition::LowerRight);
            for (k, tau) in ["tau1", "tau2", "tau3"].iter().enumerate() {
                if let Some(r) = get(&format!("{fig}_{tau}{suffix}")) {
                    p = p.series(
                        Series::line(format!("delta, {tau}"), pts(r, "plant.delta", 1e3))
                            .color(TAU_COLOURS[k]),
                    );
                }
            }
            if let Some(r) = get(&format!("{fig}_tau3{suffix}")) {
                p = p.series(
                    Series::line("x_d (shaped reference)", pts(r, "controller.x_d", 1e3))
                        .color(BLACK)
                        .dashed(),
                );
            }
            panels.push(p);
        }
        let mut f = Figure::new(format!(
            "Fig. 6{}: ride-height tracking, +50 mm, mass stages 300/330/360/330/300 kg",
            &fig[4..]
        ))
        .layout(Layout::Rows);
        for p in panels {
            f = f.panel(p);
        }
        save(f, dir, &format!("{fig}.png"), &mut out)?;
    }

    // Fig. 7: mass estimate and its error (fig6a runs).
    {
        let (mut est, mut err) = mass_panels("estimation error");
        for (k, tau) in ["tau1", "tau2", "tau3"].iter().enumerate() {
            if let Some(r) = get(&format!("fig6a_{tau}")) {
                est = est.series(
                    Series::line(
                        format!("m_s_hat, {tau}, road B"),
                        pts(r, "controller.m_s_hat", 1.0),
                    )
                    .color(TAU_COLOURS[k]),
                );
                let (a, b) = span(r);
                err = err.series(
                    Series::line(
                        format!("{tau}, road B"),
                        diff(r, "controller.m_s_hat", &["plant.m_s"], a, b, STRIDE),
                    )
                    .color(TAU_COLOURS[k]),
                );
            }
        }
        if let Some(r) = get("fig6a_tau3_flat") {
            est = est.series(
                Series::line(
                    "m_s_hat, tau3, flat road",
                    pts(r, "controller.m_s_hat", 1.0),
                )
                .color(GREY)
                .dashed(),
            );
            let (a, b) = span(r);
            err = err.series(
                Series::line(
                    "tau3, flat road",
                    diff(r, "controller.m_s_hat", &["plant.m_s"], a, b, STRIDE),
                )
                .color(GREY)
                .dashed(),
            );
        }
        if let Some(r) = get("fig6a_tau3") {
            est = est.series(
                Series::line("m_s (true)", pts(r, "plant.m_s", 1.0))
                    .color(BLACK)
                    .width(3),
            );
            let (a, b) = span(r);
            err = err.series(
                Series::line("+0.5 kg (paper's bound)", vec![(a, 0.5), (b, 0.5)])
                    .color(BLACK)
                    .dashed()
                    .width(1),
            );
            err = err.series(
                Series::line("-0.5 kg", vec![(a, -0.5), (b, -0.5)])
                    .color(BLACK)
                    .dashed()
                    .width(1),
            );
        }
        let f = Figure::new("Fig. 7: sprung-mass estimate (fig6a runs, 40 km/h)")
            .layout(Layout::Rows)
            .panel(est)
            .panel(err);
        save(f, dir, "fig7.png", &mut out)?;
    }

    // Fig. 8: damper force under tau3.
    if let Some(r) = get("fig6a_tau3") {
        let (a, b) = span(r);
        let (za, zb) = (a.max(10.0).min(b), (a.max(10.0) + 1.0).min(b));
        let model_plus_net = |from, to, stride| {
            let t = &r.traces;
            match (
                t.get("controller.F_damper_model"),
                t.get("controller.F_delta_hat"),
            ) {
                (Some(m), Some(n)) => t
                    .time
                    .iter()
                    .enumerate()
                    .filter(|(k, tt)| k % stride == 0 && **tt >= from - 1e-9 && **tt <= to + 1e-9)
                    .map(|(k, tt)| (*tt, m[k] + n[k]))
                    .collect(),
                _ => Vec::new(),
            }
        };
        let forces = |from: f64, to: f64, stride: usize, title: String| {
            Panel::new("time [s]", "damper force [N]")
                .title(title)
                .series(
                    Series::line(
                        "F_d true (plant, smooth hysteretic)",
                        r.traces.points("plant.F_d", from, to, stride, 1.0),
                    )
                    .color(BLACK)
                    .width(3),
                )
                .series(
                    Series::line(
                        "tanh model, paper's sign(delta) (plant F_d_tanh)",
                        r.traces.points("plant.F_d_tanh", from, to, stride, 1.0),
                    )
                    .color(GREY)
                    .dashed(),
                )
                .series(
                    Series::line(
                        "tanh model of the controller, sign_width 2 mm",
                        r.traces
                            .points("controller.F_damper_model", from, to, stride, 1.0),
                    )
                    .color((213, 94, 0)),
                )
                .series(
                    Series::line(
                        "controller: tanh + network F_delta_hat",
                        model_plus_net(from, to, stride),
                    )
                    .color((0, 114, 178)),
                )
                .legend(LegendPosition::UpperRight)
        };
        let err = Panel::new("time [s]", "error [N]")
            .title("damper-model error seen by the controller")
            .series(
                Series::line(
                    "F_d - tanh model",
                    diff(r, "plant.F_d", &["controller.F_damper_model"], a, b, STRIDE),
                )
                .color((213, 94, 0)),
            )
            .series(
                Series::line(
                    "F_d - (tanh model + F_delta_hat)",
                    diff(
                        r,
                        "plant.F_d",
                        &["controller.F_damper_model", "controller.F_delta_hat"],
                        a,
                        b,
                        STRIDE,
                    ),
                )
                .color((0, 114, 178)),
            )
            .series(
                Series::line("+20 N (paper's bound)", vec![(a, 20.0), (b, 20.0)])
                    .color(BLACK)
                    .dashed()
                    .width(1),
            )
            .series(
                Series::line("-20 N", vec![(a, -20.0), (b, -20.0)])
                    .color(BLACK)
                    .dashed()
                    .width(1),
            )
            .legend(LegendPosition::UpperRight);
        let f =
            Figure::new("Fig. 8: damper force under tau3 (fig6a_tau3, road class B at 40 km/h)")
                .layout(Layout::Rows)
                .panel(forces(a, b, STRIDE, "whole run".into()))
                .panel(forces(za, zb, 1, format!("zoom {za:.0}-{zb:.0} s")))
                .panel(err);
        save(f, dir, "fig8.png", &mut out)?;
    }

    // Table 3's runs.
    {
        let colours = [(0, 114, 178), (213, 94, 0), (0, 158, 115)];
        let mut f = Figure::new("Table 3 runs: adaptive vs hmpc vs pi, 300 kg, no delay, setpoint 0 / +50 mm at 5 s / 0 at 13 s").layout(Layout::Rows);
        for (suffix, what) in [("", "road class B at 40 km/h"), ("_flat", "flat road")] {
            let mut p = Panel::new("time [s]", "deflection delta [mm]")
                .title(what)
                .legend(LegendPosition::UpperLeft);
            for (k, law) in ["adaptive", "hmpc", "pi"].iter().enumerate() {
                if let Some(r) = get(&format!("table3_{law}{suffix}")) {
                    p = p.series(
                        Series::line(law.to_string(), pts(r, "plant.delta", 1e3)).color(colours[k]),
                    );
                }
            }
            if let Some(r) = get(&format!("table3_adaptive{suffix}")) {
                p = p.series(
                    Series::line("x_d (shaped reference)", pts(r, "controller.x_d", 1e3))
                        .color(BLACK)
                        .dashed(),
                );
            }
            f = f.panel(p);
        }
        save(f, dir, "table3.png", &mut out)?;
    }

    // Additions and the paper-literal connection.
    {
        let mut start = Panel::new("time [s]", "e1 = delta - x_d [mm]")
            .title("table3_adaptive_flat, 0-5 s: the additions sign_width and static-balance start")
            .legend(LegendPosition::UpperRight);
        for (name, label, colour) in [
            (
                "table3_adaptive_flat",
                "defaults (sign_width 2 mm, static-balance start)",
                (0, 114, 178),
            ),
            (
                "table3_adaptive_flat__sign0",
                "sign_width 0 (the paper's sign(x1))",
                (213, 94, 0),
            ),
            (
                "table3_adaptive_flat__no_static_start",
                "start from m_s_hat0 = 330 kg",
                (0, 158, 115),
            ),
        ] {
            if let Some(r) = get(name) {
                let (a, b) = span(r);
                start = start.series(
                    Series::line(
                        label,
                        r.traces.points("controller.e1", a, b.min(5.0), 2, 1e3),
                    )
                    .color(colour),
                );
            }
        }
        let mut literal = Panel::new("time [s]", "height [mm]")
            .title("table3_adaptive on road B: ride-height vs paper-literal connection")
            .legend(LegendPosition::UpperLeft);
        if let Some(r) = get("table3_adaptive") {
            literal = literal.series(
                Series::line("ride-height: deflection delta", pts(r, "plant.delta", 1e3))
                    .color((0, 114, 178)),
            );
            literal = literal.series(
                Series::line("x_d", pts(r, "controller.x_d", 1e3))
                    .color(BLACK)
                    .dashed(),
            );
        }
        if let Some(r) = get("table3_adaptive_literal") {
            literal = literal.series(
                Series::line("paper-literal: body z_s", pts(r, "plant.z_s", 1e3))
                    .color((213, 94, 0)),
            );
            literal = literal.series(
                Series::line(
                    "paper-literal: its deflection delta",
                    pts(r, "plant.delta", 1e3),
                )
                .color((230, 159, 0)),
            );
        }
        let f = Figure::new("Additions and connections")
            .layout(Layout::Rows)
            .panel(start)
            .panel(literal);
        save(f, dir, "additions.png", &mut out)?;
    }
    tuned(runs, dir, &mut out)?;
    Ok(out)
}

/// A colour mixed 75 % with white: the paper preset behind the tuned one.
fn faint((r, g, b): (u8, u8, u8)) -> (u8, u8, u8) {
    let mix = |c: u8| (c as f64 + 0.75 * (255.0 - c as f64)).round() as u8;
    (mix(r), mix(g), mix(b))
}

const TUNED: (u8, u8, u8) = (0, 114, 178);
const TUNED_FLAT: (u8, u8, u8) = (213, 94, 0);

/// Fig. 6, 7 and 8 for `gains = "tuned"` (tau3), the paper preset's same run faint behind
/// each trace; the limits drawn are issue 13's targets.
fn tuned(
    runs: &BTreeMap<String, RunData>,
    dir: &Path,
    out: &mut Vec<(Figure, String)>,
) -> Result<(), String> {
    let pair = |run: &str| (runs.get(run), runs.get(&format!("{run}__tuned")));
    for (fig, speed) in [("fig6a", 40), ("fig6b", 100)] {
        let mut f = Figure::new(format!(
            "Fig. 6{}, tuned preset: ride height under tau3, +50 mm, mass stages 300/330/360/330/300 kg (paper preset faint)",
            &fig[4..]
        ))
        .layout(Layout::Rows);
        let mut any = false;
        for (suffix, what) in [
            ("", format!("road class B at {speed} km/h")),
            ("_flat", "flat road".to_string()),
        ] {
            let (paper, tuned) = pair(&format!("{fig}_tau3{suffix}"));
            let Some(t) = tuned else { continue };
            any = true;
            let mut p = Panel::new("time [s]", "deflection delta [mm]")
                .title(what)
                .legend(LegendPosition::LowerRight);
            if let Some(r) = paper {
                p = p.series(
                    Series::line("delta, paper preset", pts(r, "plant.delta", 1e3))
                        .color(faint(TUNED)),
                );
            }
            p = p
                .series(
                    Series::line("delta, tuned preset", pts(t, "plant.delta", 1e3)).color(TUNED),
                )
                .series(
                    Series::line("x_d (shaped reference)", pts(t, "controller.x_d", 1e3))
                        .color(BLACK)
                        .dashed(),
                );
            f = f.panel(p);
        }
        if any {
            save(f, dir, &format!("{fig}_tuned.png"), out)?;
        }
    }

    // Fig. 7: the mass estimate, road B and flat, with the bounds (5 kg road, 1 kg flat).
    let (road, flat) = (pair("fig6a_tau3"), pair("fig6a_tau3_flat"));
    if road.1.is_some() || flat.1.is_some() {
        let (mut est, mut err) =
            mass_panels("estimation error; targets: 1 kg flat, 5 kg road B, from 2 s into a stage");
        for ((paper, tuned), what, colour) in [(road, "road B", TUNED), (flat, "flat", TUNED_FLAT)]
        {
            for (r, preset, c) in [(paper, "paper", faint(colour)), (tuned, "tuned", colour)] {
                let Some(r) = r else { continue };
                let (a, b) = span(r);
                est = est.series(
                    Series::line(
                        format!("m_s_hat, {preset}, {what}"),
                        pts(r, "controller.m_s_hat", 1.0),
                    )
                    .color(c),
                );
                err = err.series(
                    Series::line(
                        format!("{preset}, {what}"),
                        diff(r, "controller.m_s_hat", &["plant.m_s"], a, b, STRIDE),
                    )
                    .color(c),
                );
            }
        }
        if let Some(r) = road.1.or(flat.1) {
            est = est.series(
                Series::line("m_s (true)", pts(r, "plant.m_s", 1.0))
                    .color(BLACK)
                    .width(3),
            );
            let (a, b) = span(r);
            for (v, label) in [
                (5.0, "+-5 kg (road B target)"),
                (1.0, "+-1 kg (flat target)"),
            ] {
                for (sign, l) in [(1.0, label), (-1.0, "")] {
                    err = err.series(
                        Series::line(l, vec![(a, sign * v), (b, sign * v)])
                            .color(if v > 1.0 { GREY } else { BLACK })
                            .dashed()
                            .width(1),
                    );
                }
            }
        }
        let f = Figure::new(
            "Fig. 7, tuned preset: sprung-mass estimate (fig6a_tau3, 40 km/h; paper preset faint)",
        )
        .layout(Layout::Rows)
        .panel(est)
        .panel(err);
        save(f, dir, "fig7_tuned.png", out)?;
    }

    // Fig. 8: the damper-model error the controller sees, road B.
    if let (paper, Some(t)) = road {
        let (a, b) = span(t);
        let (za, zb) = (a.max(10.0).min(b), (a.max(10.0) + 1.0).min(b));
        let residual = |r: &RunData, from: f64, to: f64, stride: usize| {
            diff(
                r,
                "plant.F_d",
                &["controller.F_damper_model", "controller.F_delta_hat"],
                from,
                to,
                stride,
            )
        };
        let panel = |from: f64, to: f64, stride: usize, title: String| {
            let mut p = Panel::new("time [s]", "F_d - (tanh model + F_delta_hat) [N]")
                .title(title)
                .legend(LegendPosition::UpperRight);
            if let Some(r) = paper {
                p = p.series(
                    Series::line("paper preset", residual(r, from, to, stride)).color(faint(TUNED)),
                );
            }
            p = p.series(Series::line("tuned preset", residual(t, from, to, stride)).color(TUNED));
            for (v, l) in [(20.0, "+-20 N (paper's bound)"), (-20.0, "")] {
                p = p.series(
                    Series::line(l, vec![(from, v), (to, v)])
                        .color(BLACK)
                        .dashed()
                        .width(1),
                );
            }
            p
        };
        let forces = Panel::new("time [s]", "damper force [N]")
            .title(format!("tuned preset, zoom {za:.0}-{zb:.0} s"))
            .legend(LegendPosition::UpperRight)
            .series(
                Series::line(
                    "F_d true (plant)",
                    t.traces.points("plant.F_d", za, zb, 1, 1.0),
                )
                .color(BLACK)
                .width(3),
            )
            .series(
                Series::line(
                    "tanh model of the controller",
                    t.traces.points("controller.F_damper_model", za, zb, 1, 1.0),
                )
                .color(TUNED_FLAT),
            )
            .series(
                Series::line(
                    "tanh + network F_delta_hat",
                    t.traces
                        .points("controller.F_damper_model", za, zb, 1, 1.0)
                        .into_iter()
                        .zip(t.traces.points("controller.F_delta_hat", za, zb, 1, 1.0))
                        .map(|((x, m), (_, n))| (x, m + n))
                        .collect(),
                )
                .color(TUNED),
            );
        let f = Figure::new("Fig. 8, tuned preset: damper-model error under tau3 (fig6a_tau3, road class B at 40 km/h; paper preset faint)")
            .layout(Layout::Rows)
            .panel(panel(a, b, STRIDE, "whole run".into()))
            .panel(forces)
            .panel(panel(za, zb, 1, format!("zoom {za:.0}-{zb:.0} s")));
        save(f, dir, "fig8_tuned.png", out)?;
    }
    Ok(())
}
