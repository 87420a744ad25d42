//! The metrics of one run from its recorded series.

use super::signal::{integral, lowpass_zero_phase, rms, settle_time, window_range};
use super::summary::*;
use super::MetricsSpec;

/// What the per-event sink and wrong-way times read besides the view's error.
struct EventInputs<'a> {
    /// Per event in time order: the actual mass rises over the event's interval.
    rises: Vec<bool>,
    /// Air into / out of the spring (kg/s), both needed for the wrong-way time.
    flows: Option<(&'a [f64], &'a [f64])>,
    wrong_band: f64,
    /// Communication step (s): each row's valve flow holds over one step.
    step: f64,
    settle_within: f64,
}

/// Events in time order with the end of each one's interval (the next event or the stop).
fn event_intervals(spec: &MetricsSpec, stop: f64) -> Vec<(f64, f64)> {
    let mut ev: Vec<f64> = spec.events.clone();
    ev.sort_by(f64::total_cmp);
    ev.iter()
        .enumerate()
        .map(|(i, &te)| (te, ev.get(i + 1).copied().unwrap_or(stop)))
        .collect()
}

/// `e` is the view's height error, `y` its height (both raw, or both low-passed).
fn tracking_view(
    t: &[f64],
    e: &[f64],
    y: &[f64],
    spec: &MetricsSpec,
    band: f64,
    stop: f64,
    inputs: &EventInputs,
) -> TrackingView {
    let t_last = t.last().copied().unwrap_or(f64::NEG_INFINITY);
    let windows = spec
        .windows
        .iter()
        .map(|w| {
            let (a, b) = window_range(t, w[0], w[1], stop);
            let (ts, es) = (&t[a..b], &e[a..b]);
            let complete = t_last >= w[1].min(stop) - 1e-9;
            WindowTracking {
                from: w[0],
                to: w[1],
                samples: es.len(),
                complete,
                rmse_mm: rms(es).map(|x| x * 1e3),
                max_abs_mm: es
                    .iter()
                    .map(|x| x.abs())
                    .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
                    .map(|x| x * 1e3),
                rt_s: if complete {
                    settle_time(ts, es, band)
                } else {
                    None
                },
            }
        })
        .collect();
    let events = event_intervals(spec, stop)
        .into_iter()
        .enumerate()
        .map(|(i, (te, end))| {
            let (a, b) = window_range(t, te, end, stop);
            let complete = t_last >= end.min(stop) - 1e-9;
            let whole = complete && b > a;
            let sink_mm = (whole && inputs.rises.get(i).copied().unwrap_or(false)).then(|| {
                let y0 = y[a];
                1e3 * y[a..b].iter().fold(0.0f64, |m, &v| m.max(y0 - v))
            });
            let wrong_way_s = inputs.flows.filter(|_| whole).map(|(fin, fout)| {
                let n = (a..b)
                    .filter(|&k| {
                        (fout[k] > 0.0 && e[k] < -inputs.wrong_band)
                            || (fin[k] > 0.0 && e[k] > inputs.wrong_band)
                    })
                    .count();
                n as f64 * inputs.step
            });
            let (a2, _) = window_range(t, te + inputs.settle_within, end, stop);
            EventConvergence {
                time: te,
                convergence_time_s: if whole {
                    settle_time(&t[a..b], &e[a..b], band).map(|x| x - te)
                } else {
                    None
                },
                max_abs_after_settle_mm: (whole && b > a2)
                    .then(|| 1e3 * e[a2..b].iter().fold(0.0f64, |m, x| m.max(x.abs()))),
                sink_mm,
                wrong_way_s,
            }
        })
        .collect();
    TrackingView {
        windows,
        events,
        rmse_mm: rms(e).map(|x| x * 1e3),
    }
}

fn window_values(
    t: &[f64],
    spec: &MetricsSpec,
    stop: f64,
    f: impl Fn(&[f64], usize, usize) -> Option<f64>,
) -> Vec<WindowValue> {
    let t_last = t.last().copied().unwrap_or(f64::NEG_INFINITY);
    spec.windows
        .iter()
        .map(|w| {
            let (a, b) = window_range(t, w[0], w[1], stop);
            let complete = t_last >= w[1].min(stop) - 1e-9;
            WindowValue {
                from: w[0],
                to: w[1],
                value: if complete && b > a { f(t, a, b) } else { None },
            }
        })
        .collect()
}

/// Distance of the estimate to its projection bounds over the run.
fn mass_bounds(
    est: &[f64],
    lower: &str,
    upper: &str,
    series: &dyn Fn(&str) -> Vec<f64>,
    pinned_band: Option<f64>,
    h: f64,
) -> MassBounds {
    let band = pinned_band.unwrap_or(1.0);
    let (lo, hi) = (series(lower), series(upper));
    let dist: Vec<f64> = est
        .iter()
        .zip(lo.iter().zip(&hi))
        .map(|(m, (l, u))| (m - l).min(u - m))
        .collect();
    let (mut pinned, mut longest, mut run) = (0usize, 0usize, 0usize);
    for &d in &dist {
        if d <= band {
            pinned += 1;
            run += 1;
            longest = longest.max(run);
        } else {
            run = 0;
        }
    }
    let any = !dist.is_empty();
    MassBounds {
        lower: lower.to_string(),
        upper: upper.to_string(),
        lower_kg: lo.first().copied(),
        upper_kg: hi.first().copied(),
        min_distance_kg: dist.iter().copied().reduce(f64::min),
        pinned_band_kg: band,
        pinned_s: any.then_some(pinned as f64 * h),
        longest_pinned_s: any.then_some(longest as f64 * h),
    }
}

/// Compute every metric. `series(name)` gives the recorded values of `"fmu.var"` at the
/// times `t` (the rows written so far); `h` is the communication step.
pub fn compute(
    spec: &MetricsSpec,
    t: &[f64],
    series: &dyn Fn(&str) -> Vec<f64>,
    h: f64,
    stop: f64,
) -> Metrics {
    let band = spec.settle_band.unwrap_or(1e-3);
    let cutoff = spec.lowpass_hz.unwrap_or(0.5);
    // Load increases: the actual mass is higher at the end of the event's interval.
    let rises = spec
        .mass
        .as_ref()
        .map(|ms| {
            let act = series(&ms.actual);
            event_intervals(spec, stop)
                .into_iter()
                .map(|(te, end)| {
                    let (a, b) = window_range(t, te, end, stop);
                    b > a && b <= act.len() && act[b - 1] > act[a]
                })
                .collect()
        })
        .unwrap_or_default();
    let (fin, fout) = match (&spec.air_in, &spec.air_out) {
        (Some(i), Some(o)) => (series(i), series(o)),
        _ => (Vec::new(), Vec::new()),
    };
    let inputs = EventInputs {
        rises,
        flows: (spec.air_in.is_some() && spec.air_out.is_some())
            .then_some((fin.as_slice(), fout.as_slice())),
        wrong_band: spec.wrong_way_band.unwrap_or(2e-3),
        step: h,
        settle_within: spec.settle_within.unwrap_or(2.0),
    };
    let tracking = spec
        .tracking
        .iter()
        .map(|tr| {
            let y = series(&tr.height);
            let r = series(&tr.reference);
            let e: Vec<f64> = y.iter().zip(&r).map(|(a, b)| a - b).collect();
            let lowpass = (cutoff > 0.0).then(|| LowpassView {
                cutoff_hz: cutoff,
                view: tracking_view(
                    t,
                    &lowpass_zero_phase(&e, cutoff, h),
                    &lowpass_zero_phase(&y, cutoff, h),
                    spec,
                    band,
                    stop,
                    &inputs,
                ),
            });
            TrackingMetrics {
                name: tr.name.clone(),
                height: tr.height.clone(),
                reference: tr.reference.clone(),
                settle_band_mm: band * 1e3,
                raw: tracking_view(t, &e, &y, spec, band, stop, &inputs),
                lowpass,
            }
        })
        .collect();
    let t_last = t.last().copied().unwrap_or(f64::NEG_INFINITY);
    let mass = spec.mass.as_ref().map(|ms| {
        let act = series(&ms.actual);
        let est = series(&ms.estimate);
        let err: Vec<f64> = est.iter().zip(&act).map(|(a, b)| a - b).collect();
        let after = ms.bound_after.unwrap_or(2.0);
        let start = t.first().copied().unwrap_or(0.0);
        let stages = ms
            .stage_ends
            .iter()
            .enumerate()
            .map(|(i, &end)| {
                let from = if i == 0 { start } else { ms.stage_ends[i - 1] };
                let complete = t_last >= end.min(stop) - 1e-9;
                // The stage's last sample is the one just before `end` (the next stage
                // starts changing the mass at `end`), or `end` itself at the stop time.
                let (a, b) = window_range(t, from, end, stop);
                let (a2, _) = window_range(t, from + after, end, stop);
                MassStage {
                    from,
                    to: end,
                    complete,
                    error_at_end_kg: if complete && b > a {
                        Some(err[b - 1])
                    } else {
                        None
                    },
                    max_abs_error_after_kg: if complete && b > a2 {
                        Some(err[a2..b].iter().fold(0.0f64, |m, x| m.max(x.abs())))
                    } else {
                        None
                    },
                }
            })
            .collect();
        // Drift per window: as for the stages, the first `bound_after` seconds of every
        // stage (the estimate's transient after a load change) do not count.
        let n_stages = ms.stage_ends.len();
        let stage_starts: Vec<f64> = std::iter::once(start)
            .chain(
                ms.stage_ends
                    .iter()
                    .take(n_stages.saturating_sub(1))
                    .copied(),
            )
            .collect();
        let settled: Vec<bool> = t
            .iter()
            .map(|&x| {
                !stage_starts
                    .iter()
                    .any(|&s0| x >= s0 - 1e-9 && x < s0 + after - 1e-9)
            })
            .collect();
        let windows = window_values(t, spec, stop, |_, i, j| {
            (i..j)
                .filter(|&k| settled[k])
                .map(|k| err[k].abs())
                .reduce(f64::max)
        })
        .into_iter()
        .map(|w| MassWindow {
            from: w.from,
            to: w.to,
            max_abs_error_kg: w.value,
        })
        .collect();
        let bounds = ms
            .bounds
            .as_ref()
            .map(|[lo, hi]| mass_bounds(&est, lo, hi, series, ms.pinned_band, h));
        MassMetrics {
            actual: ms.actual.clone(),
            estimate: ms.estimate.clone(),
            bound_after_s: after,
            stages,
            windows,
            bounds,
        }
    });
    let body_acceleration = spec.body_acceleration.as_ref().map(|v| {
        let a = series(v);
        AccelerationMetrics {
            variable: v.clone(),
            rms_m_s2: rms(&a),
            windows: window_values(t, spec, stop, |_, i, j| rms(&a[i..j])),
        }
    });
    let air = if spec.air_in.is_some() || spec.air_out.is_some() {
        let fin = spec.air_in.as_ref().map(|v| series(v));
        let fout = spec.air_out.as_ref().map(|v| series(v));
        Some(AirMetrics {
            inflated_kg: fin.as_ref().and_then(|x| integral(t, x)),
            deflated_kg: fout.as_ref().and_then(|x| integral(t, x)),
            windows_inflated_kg: fin
                .as_ref()
                .map(|x| window_values(t, spec, stop, |t, i, j| integral(&t[i..j], &x[i..j])))
                .unwrap_or_default(),
            windows_deflated_kg: fout
                .as_ref()
                .map(|x| window_values(t, spec, stop, |t, i, j| integral(&t[i..j], &x[i..j])))
                .unwrap_or_default(),
        })
    } else {
        None
    };
    Metrics {
        tracking,
        mass,
        body_acceleration,
        air,
    }
}
