//! What `harness train` reports: the error table (max and RMS per current, per stage and
//! stroke set) and the Fig. 3 plot of one held-out stroke.

use super::BenchData;
use crate::plot::{Figure, LegendPosition, Panel, Series};
use std::fmt::Write as _;
use std::path::Path;
use suspension::rbf::RbfNetwork;
use suspension::training::{
    errors_by_current, BenchSample, CurrentErrors, Dataset, NominalModel, StrokeSet,
};

/// The error table: rows (stage, set, current) with max and RMS.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorTable {
    /// (stage name, set name, per-current errors).
    pub rows: Vec<(String, String, Vec<CurrentErrors>)>,
}

impl ErrorTable {
    pub fn get(&self, stage: &str, set: &str) -> Option<&[CurrentErrors]> {
        self.rows
            .iter()
            .find(|r| r.0 == stage && r.1 == set)
            .map(|r| r.2.as_slice())
    }

    /// Set names in table order.
    pub fn set_names(&self) -> Vec<String> {
        let mut names: Vec<String> = Vec::new();
        for r in &self.rows {
            if !names.contains(&r.1) {
                names.push(r.1.clone());
            }
        }
        names
    }

    pub fn to_csv(&self) -> String {
        let mut s = String::from(
            "stage,set,current_a,samples,max_abs_n,rms_n,worst_stroke,worst_time_s,worst_displacement_m,worst_velocity_m_s\n",
        );
        for (stage, set, errs) in &self.rows {
            for e in errs {
                let _ = writeln!(
                    s,
                    "{stage},{set},{},{},{},{},{},{},{},{}",
                    e.current,
                    e.samples,
                    e.max_abs,
                    e.rms,
                    e.worst.stroke,
                    e.worst.time,
                    e.worst.displacement,
                    e.worst.velocity
                );
            }
        }
        s
    }

    /// Markdown: one row per (set, current), columns max / RMS per stage.
    pub fn to_markdown(&self, stages: &[&str]) -> String {
        let mut s = String::from("| strokes | current (A) |");
        for st in stages {
            let _ = write!(s, " {st}: max / RMS (N) |");
        }
        s.push_str("\n|---|---|");
        for _ in stages {
            s.push_str("---|");
        }
        s.push('\n');
        for set in self.set_names() {
            let set = set.as_str();
            let Some(first) = self.get(stages[0], set) else {
                continue;
            };
            for (k, e0) in first.iter().enumerate() {
                let _ = write!(s, "| {set} | {} |", e0.current);
                for st in stages {
                    match self.get(st, set).and_then(|v| v.get(k)) {
                        Some(e) => {
                            let _ = write!(s, " {:.1} / {:.1} |", e.max_abs, e.rms);
                        }
                        None => s.push_str(" - |"),
                    }
                }
                s.push('\n');
            }
        }
        s
    }
}

/// Builds the error table for `stages` = (name, network or None for the tanh model alone).
pub fn error_table(
    bench: &BenchData,
    nominal: &NominalModel,
    stages: &[(&str, Option<&RbfNetwork>)],
) -> ErrorTable {
    let mut rows = Vec::new();
    for (set, samples) in bench.sets() {
        let set = set.name();
        for (stage, net) in stages {
            let scale_net = net.cloned().unwrap_or_else(RbfNetwork::default_grid);
            let data = Dataset::new(&scale_net, samples, nominal);
            rows.push((
                stage.to_string(),
                set.to_string(),
                errors_by_current(*net, samples, &data),
            ));
        }
    }
    ErrorTable { rows }
}

/// Fig. 3: one held-out stroke (15 mm at 0.75 Hz around +20 mm) at `current`: force vs
/// time and force vs velocity, measured, tanh model, tanh model + network.
pub fn fig3(
    held_out: &[BenchSample],
    nominal: &NominalModel,
    net: &RbfNetwork,
    current: f64,
    path: &Path,
) -> Result<(), String> {
    let strokes = StrokeSet::HeldOut.strokes();
    let id = strokes
        .iter()
        .position(|s| s.current == current && s.amplitude == 0.015 && s.frequency == 0.75)
        .ok_or_else(|| format!("no held-out stroke 15 mm / 0.75 Hz at {current} A"))?;
    let samples: Vec<&BenchSample> = held_out.iter().filter(|s| s.stroke == id).collect();
    if samples.is_empty() {
        return Err(format!("held-out stroke {id} has no samples"));
    }
    let mut h = vec![0.0; net.len()];
    let mut measured = (Vec::new(), Vec::new());
    let mut tanh = (Vec::new(), Vec::new());
    let mut corrected = (Vec::new(), Vec::new());
    for s in &samples {
        let fd = nominal.force(s.displacement, s.velocity, s.current);
        let chi = net.scale(s.displacement, s.velocity, s.current);
        let fc = fd + net.evaluate(&chi, &mut h).output;
        measured.0.push((s.time, s.force_measured));
        measured.1.push((s.velocity, s.force_measured));
        tanh.0.push((s.time, fd));
        tanh.1.push((s.velocity, fd));
        corrected.0.push((s.time, fc));
        corrected.1.push((s.velocity, fc));
    }
    // The same three curves against time and against velocity.
    let panel = |x_label: &str, title: &str, [m, t, c]: [Vec<(f64, f64)>; 3], at| {
        Panel::new(x_label, "damper force [N]")
            .title(title)
            .series(
                Series::line("measured (bench)", m)
                    .color((0, 0, 0))
                    .width(3),
            )
            .series(Series::line("tanh model", t).color((213, 94, 0)).dashed())
            .series(Series::line("tanh model + network", c).color((0, 114, 178)))
            .legend(at)
    };
    let fig = Figure::new(format!(
        "Fig. 3: damper force, held-out stroke 15 mm at 0.75 Hz around +20 mm, {current} A (smooth_hysteretic bench)"
    ))
    .panel(panel(
        "time [s]",
        "force vs time",
        [measured.0, tanh.0, corrected.0],
        LegendPosition::UpperRight,
    ))
    .panel(panel(
        "velocity [m/s]",
        "force vs velocity",
        [measured.1, tanh.1, corrected.1],
        LegendPosition::UpperLeft,
    ));
    fig.save_png(path).map_err(|e| e.to_string())
}
