//! Metrics the master does not compute, from a run's recorded series: the damper-model
//! error of Fig. 8, the unmodelled damper force at the end of each mass stage (and the
//! mass it is worth), the valves' first reaction to a heavier load, how long the shaped
//! reference takes to reach the setpoint, the valves' authority and the passive body
//! velocity. Everything is `null` where the run did not reach the times it needs.

use super::plan::{PlantOnly, RunSpec, Source};
use super::traces::Traces;
use crate::metrics::{rms, settle_time};
use serde_json::{json, Value};

/// Seconds before a stage end over which the unmodelled force is averaged.
pub const STAGE_END_AVERAGE_S: f64 = 0.5;
/// Window after a mass increase in which the valves' first reaction is read.
pub const MASS_RESPONSE_S: f64 = 1.0;

fn max_abs(x: &[f64]) -> Option<f64> {
    x.iter()
        .map(|v| v.abs())
        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))
}

/// Max and RMS of a force error, and where the largest one sits (time, deflection rate).
fn error_stats(e: &[f64], tr: &Traces) -> Value {
    let worst = (0..e.len()).reduce(|a, b| if e[b].abs() > e[a].abs() { b } else { a });
    json!({
        "max_abs_n": max_abs(e),
        "rms_n": rms(e),
        "at_time_s": worst.map(|k| tr.time[k]),
        "at_delta_dot_m_s": worst.and_then(|k| tr.get("plant.delta_dot").map(|v| v[k])),
    })
}

fn mean(x: &[f64]) -> Option<f64> {
    (!x.is_empty()).then(|| x.iter().sum::<f64>() / x.len() as f64)
}

/// The numbers at `key` in the entries of the array `list` (none if it is not an array).
fn numbers_at(list: &Value, key: &str) -> Vec<f64> {
    list.as_array()
        .map(|a| a.iter().filter_map(|e| e[key].as_f64()).collect())
        .unwrap_or_default()
}

pub fn compute(spec: &RunSpec, summary: &Value, tr: &Traces) -> Value {
    let mut out = json!({});
    let stop = summary["stop_time"].as_f64().unwrap_or(0.0);
    let complete = summary["complete"].as_bool() == Some(true);
    let (Some(fd), Some(fm), Some(fdh)) = (
        tr.get("plant.F_d"),
        tr.get("controller.F_damper_model"),
        tr.get("controller.F_delta_hat"),
    ) else {
        return plant_only(spec, tr, out);
    };
    let with_net: Vec<f64> = (0..fd.len()).map(|k| fd[k] - fm[k] - fdh[k]).collect();
    let model_only: Vec<f64> = (0..fd.len()).map(|k| fd[k] - fm[k]).collect();
    let paper: Option<Vec<f64>> = tr
        .get("plant.F_d_tanh")
        .map(|ft| (0..fd.len()).map(|k| fd[k] - ft[k]).collect());
    // Inside and outside the deflection range of the bench's training strokes (what the
    // network was fitted on).
    let (lo, hi) = suspension::training::StrokeSet::Training.deflection_range();
    let split = tr.get("plant.delta").map(|d| {
        let inside: Vec<f64> = (0..fd.len())
            .filter(|&k| d[k] >= lo && d[k] <= hi)
            .map(|k| with_net[k])
            .collect();
        let outside: Vec<f64> = (0..fd.len())
            .filter(|&k| !(d[k] >= lo && d[k] <= hi))
            .map(|k| with_net[k])
            .collect();
        json!({
            "bench_range_mm": [lo * 1e3, hi * 1e3],
            "inside_max_abs_n": max_abs(&inside),
            "outside_max_abs_n": max_abs(&outside),
            "outside_share_percent": 100.0 * outside.len() as f64 / fd.len().max(1) as f64,
        })
    });
    out["damper_model_error"] = json!({
        "by_bench_range": split,
        "tanh_plus_network": error_stats(&with_net, tr),
        "tanh_alone": error_stats(&model_only, tr),
        "paper_sign_tanh": paper.as_deref().map(|p| error_stats(p, tr)),
    });

    // The unmodelled force at rest looks like mass to the estimator:
    // S = F_as - F_model - F_delta_hat = m*g + (F_d - F_model - F_delta_hat).
    let stage_ends = numbers_at(&summary["metrics"]["mass"]["stages"], "to");
    let stages: Vec<Value> = stage_ends
        .iter()
        .map(|&te| {
            let last = tr.time.last().copied().unwrap_or(f64::NEG_INFINITY);
            let reached = last >= te.min(stop) - 1e-9 && te <= stop + 1e-9;
            let idx: Vec<usize> = tr
                .time
                .iter()
                .enumerate()
                .filter(|(_, t)| **t >= te - STAGE_END_AVERAGE_S - 1e-9 && **t < te - 1e-9)
                .map(|(k, _)| k)
                .collect();
            let f = if reached {
                mean(&idx.iter().map(|&k| with_net[k]).collect::<Vec<_>>())
            } else {
                None
            };
            json!({
                "to": te,
                "unmodelled_force_n": f,
                "equivalent_mass_kg": f.map(|f| f / suspension::gas::G),
            })
        })
        .collect();
    out["stage_end_force"] = Value::Array(stages);

    // The valves' reaction to each load increase.
    if let (Some(m), Some(dd), Some(di), Some(e1)) = (
        tr.get("plant.m_s"),
        tr.get("controller.duty_deflate"),
        tr.get("controller.duty_inflate"),
        tr.get("controller.e1"),
    ) {
        let mut events = Vec::new();
        for &te in stage_ends.iter().filter(|&&t| t < stop - 1e-9) {
            let (Some(a), Some(b)) = (tr.index_at(te), tr.index_at(te + MASS_RESPONSE_S)) else {
                continue;
            };
            let before = tr.index_at(te - 0.1).map(|k| m[k]);
            if before.is_none_or(|mb| m[b] <= mb) {
                continue;
            }
            let fold = |x: &[f64], f: fn(f64, f64) -> f64| x.iter().copied().reduce(f);
            events.push(json!({
                "time": te,
                "mass_from_kg": before,
                "mass_to_kg": m[b],
                "max_duty_deflate": fold(&dd[a..=b], f64::max),
                "max_duty_inflate": fold(&di[a..=b], f64::max),
                "min_e1_mm": fold(&e1[a..=b], f64::min).map(|x| x * 1e3),
                // How far the body sinks below where it was when the load started to grow.
                "dip_e1_mm": fold(&e1[a..=b], f64::min).map(|x| (x - e1[a]) * 1e3),
            }));
        }
        out["mass_increase_response"] = Value::Array(events);
    }

    // How long the shaped reference itself takes to come within the band of the setpoint.
    if let (Some(xd), Some(sp)) = (
        tr.get("controller.x_d"),
        tr.get("controller.height_setpoint"),
    ) {
        let band = summary["metrics"]["tracking"][0]["settle_band_mm"]
            .as_f64()
            .unwrap_or(1.0)
            * 1e-3;
        let events = numbers_at(&summary["metrics"]["tracking"][0]["raw"]["events"], "time");
        let list: Vec<Value> = events
            .iter()
            .map(|&te| {
                // To the next change of the setpoint (a mass event does not move it).
                let start = tr.index_at(te).unwrap_or(0);
                let end = (start + 1..sp.len())
                    .find(|&k| sp[k] != sp[k - 1])
                    .map_or(stop, |k| tr.time[k]);
                let idx: Vec<usize> = tr
                    .time
                    .iter()
                    .enumerate()
                    .filter(|(_, t)| {
                        **t >= te - 1e-9
                            && (**t < end - 1e-9 || (end >= stop - 1e-9 && **t <= end + 1e-9))
                    })
                    .map(|(k, _)| k)
                    .collect();
                let last = tr.time.last().copied().unwrap_or(f64::NEG_INFINITY);
                let settle = if complete || last >= end - 1e-9 {
                    let ts: Vec<f64> = idx.iter().map(|&k| tr.time[k]).collect();
                    let es: Vec<f64> = idx.iter().map(|&k| xd[k] - sp[k]).collect();
                    settle_time(&ts, &es, band).map(|t| t - te)
                } else {
                    None
                };
                // The shaped reference's fastest rise and fall until the setpoint changes.
                let rate = tr.get("controller.x_d_dot").map(|v| {
                    let seg: Vec<f64> = idx.iter().map(|&k| v[k]).collect();
                    (
                        seg.iter().copied().reduce(f64::max).map(|x| x * 1e3),
                        seg.iter().copied().reduce(f64::min).map(|x| -x * 1e3),
                    )
                });
                json!({
                    "time": te,
                    "reference_settle_s": settle,
                    "max_rise_mm_s": rate.and_then(|r| r.0),
                    "max_fall_mm_s": rate.and_then(|r| r.1),
                })
            })
            .collect();
        out["reference_settle"] = Value::Array(list);
    }
    out
}

fn plant_only(spec: &RunSpec, tr: &Traces, mut out: Value) -> Value {
    match spec.source {
        Source::PlantOnly(PlantOnly::Passive { .. }) => {
            out["passive"] = json!({
                "rms_delta_dot_mm_s": tr.get("plant.delta_dot").and_then(rms).map(|x| x * 1e3),
            });
        }
        Source::PlantOnly(PlantOnly::ValveAuthority) => {
            let d = tr.get("plant.delta");
            let at = |t: f64| d.and_then(|d| tr.index_at(t).map(|k| d[k]));
            let rate = |a: f64, b: f64| match (at(a), at(b)) {
                (Some(x), Some(y)) => Some((y - x) / (b - a) * 1e3),
                _ => None,
            };
            // Mean rate while each valve is fully open (1-2 s inflating, 3-6 s deflating).
            out["valves"] = json!({
                "inflate_mean_rate_mm_s": rate(1.0, 2.0),
                "deflate_mean_rate_mm_s": rate(3.0, 6.0).map(|r| -r),
            });
        }
        Source::PlantOnly(PlantOnly::MassStages) => {
            let (Some(d), Some(m)) = (tr.get("plant.delta"), tr.get("plant.m_s")) else {
                return out;
            };
            let mut list = Vec::new();
            for w in super::plan::MASS_STAGES.windows(2) {
                // A ramp starts where the table's mass changes.
                if w[0][1] == w[1][1] {
                    continue;
                }
                let te = w[0][0];
                let (Some(a), Some(b)) = (tr.index_at(te), tr.index_at(te + MASS_RESPONSE_S))
                else {
                    continue;
                };
                let seg = &d[a..=b];
                list.push(json!({
                    "time": te,
                    "mass_from_kg": m[a],
                    "mass_to_kg": m[b],
                    "min_delta_mm": seg.iter().copied().reduce(f64::min).map(|x| x * 1e3),
                    "max_delta_mm": seg.iter().copied().reduce(f64::max).map(|x| x * 1e3),
                    "dip_mm": seg.iter().copied().reduce(f64::min).map(|x| (x - d[a]) * 1e3),
                }));
            }
            out["mass_step_response"] = Value::Array(list);
        }
        Source::File { .. } => {}
    }
    out
}
