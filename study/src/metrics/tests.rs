use super::signal::window_range;
use super::*;

#[test]
fn settle_time_is_first_sample_after_last_violation() {
    let t = [0.0, 1.0, 2.0, 3.0, 4.0];
    assert_eq!(settle_time(&t, &[5.0, 2.0, 0.5, 0.1, 0.0], 1.0), Some(2.0));
    assert_eq!(settle_time(&t, &[0.0, 0.0, 0.0, 0.0, 0.0], 1.0), Some(0.0));
    assert_eq!(settle_time(&t, &[0.0, 0.0, 0.0, 0.0, 3.0], 1.0), None);
    assert_eq!(settle_time(&t, &[0.0, 3.0, 0.0, -1.5, 0.5], 1.0), Some(4.0));
}

#[test]
fn rms_and_integral_of_known_signals() {
    assert_eq!(rms(&[3.0, -3.0, 3.0, -3.0]), Some(3.0));
    assert_eq!(rms(&[]), None);
    // Integral of 2 over [0, 1.5] sampled at 0.5 s: 3.
    assert_eq!(integral(&[0.0, 0.5, 1.0, 1.5], &[2.0; 4]), Some(3.0));
    // Trapezoid of t over [0, 1]: exact 0.5.
    let t: Vec<f64> = (0..=10).map(|k| k as f64 * 0.1).collect();
    assert!((integral(&t, &t).unwrap() - 0.5).abs() < 1e-15);
}

#[test]
fn lowpass_passes_dc_and_removes_a_fast_sine() {
    let h = 0.001;
    let n = 20000;
    let x: Vec<f64> = (0..n)
        .map(|k| 0.05 + 0.01 * (2.0 * std::f64::consts::PI * 5.0 * k as f64 * h).sin())
        .collect();
    let y = lowpass_zero_phase(&x, 0.5, h);
    // Away from the ends: DC kept, the 5 Hz sine (10x the cut-off) down by the
    // squared Butterworth magnitude 1/(1+10^4), i.e. below 1e-4 of its amplitude
    // (plus slack for the edge transients that decay by the middle).
    for &v in &y[5000..15000] {
        assert!((v - 0.05).abs() < 2e-6, "{v}");
    }
}

#[test]
fn lowpass_adds_no_lag_to_a_slow_ramp() {
    // A zero-phase filter leaves a ramp's middle where it was (a causal one would lag).
    let h = 0.001;
    let x: Vec<f64> = (0..20000).map(|k| k as f64 * h).collect();
    let y = lowpass_zero_phase(&x, 0.5, h);
    assert!(
        (y[10000] - x[10000]).abs() < 1e-9,
        "{}",
        y[10000] - x[10000]
    );
}

#[test]
fn window_range_includes_stop_time_in_last_window() {
    let t: Vec<f64> = (0..=20).map(|k| k as f64 * 0.5).collect();
    assert_eq!(window_range(&t, 0.0, 5.0, 10.0), (0, 10));
    assert_eq!(window_range(&t, 5.0, 10.0, 10.0), (10, 21));
}
#[test]
fn sink_wrong_way_drift_and_bound_distance_of_known_series() {
    // 1 s steps: events at 0 and 5 s, the mass rises from 300 to 330 kg after 5 s.
    let t: Vec<f64> = (0..=10).map(|k| k as f64).collect();
    let y = [
        0.0, 0.0, 0.0, -0.005, 0.0, 0.010, 0.004, 0.002, 0.008, 0.010, 0.010,
    ];
    let act = [
        300.0, 300.0, 300.0, 300.0, 300.0, 300.0, 310.0, 330.0, 330.0, 330.0, 330.0,
    ];
    let est = [
        300.0, 300.0, 279.5, 300.0, 300.0, 300.0, 300.0, 379.2, 330.0, 330.0, 330.0,
    ];
    // Air out at 3 s (below by 5 mm: wrong way) and 6 s (above: right way); air in
    // at 1 s (e = 0: inside the band), 7 s (e = 2 mm: on the band, not beyond), 8 and
    // 9 s (above by 8 and 10 mm: wrong way).
    let fout = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0];
    let fin = [0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0];
    let spec: MetricsSpec = serde_json::from_value(serde_json::json!({
        "tracking": [{"name": "h", "height": "y", "reference": "r"}],
        "windows": [[0, 5], [5, 10]],
        "events": [0, 5],
        "mass": {"actual": "act", "estimate": "est", "stage_ends": [5, 10],
                 "bound_after": 2.0, "bounds": ["lo", "hi"]},
        "air_in": "fin", "air_out": "fout", "lowpass_hz": 0
    }))
    .unwrap();
    let series = |name: &str| -> Vec<f64> {
        match name {
            "y" => y.to_vec(),
            "r" => vec![0.0; 11],
            "act" => act.to_vec(),
            "est" => est.to_vec(),
            "fin" => fin.to_vec(),
            "fout" => fout.to_vec(),
            "lo" => vec![280.0; 11],
            "hi" => vec![380.0; 11],
            _ => panic!("{name}"),
        }
    };
    let m = compute(&spec, &t, &series, 1.0, 10.0);
    let ev = &m.tracking[0].raw.events;
    // No load increase in the first interval; in the second the height drops from
    // 10 mm at the event to 2 mm.
    assert_eq!(ev[0].sink_mm, None);
    assert!((ev[1].sink_mm.unwrap() - 8.0).abs() < 1e-12);
    assert_eq!(ev[0].wrong_way_s, Some(1.0));
    assert_eq!(ev[1].wrong_way_s, Some(2.0));
    // max |e1| from 2 s after each event: 5 mm at 3 s; 10 mm at 9 and 10 s.
    assert!((ev[0].max_abs_after_settle_mm.unwrap() - 5.0).abs() < 1e-12);
    assert!((ev[1].max_abs_after_settle_mm.unwrap() - 10.0).abs() < 1e-12);
    let mass = m.mass.unwrap();
    // Drift from 2 s into each stage: |-20.5| at 2 s, 49.2 at 7 s (the -10 at 6 s is
    // inside the second stage's first 2 s).
    let w: Vec<f64> = mass
        .windows
        .iter()
        .map(|w| w.max_abs_error_kg.unwrap())
        .collect();
    assert!(
        (w[0] - 20.5).abs() < 1e-9 && (w[1] - 49.2).abs() < 1e-9,
        "{w:?}"
    );
    let b = mass.bounds.unwrap();
    assert_eq!((b.lower_kg, b.upper_kg), (Some(280.0), Some(380.0)));
    assert!((b.min_distance_kg.unwrap() + 0.5).abs() < 1e-9);
    // Within 1 kg of a bound at 2 s (0.5 kg beyond m_min) and 7 s (0.8 kg below m_max).
    assert_eq!(b.pinned_s, Some(2.0));
    assert_eq!(b.longest_pinned_s, Some(1.0));
}
