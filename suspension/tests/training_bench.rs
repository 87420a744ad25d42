//! The damper test bench (scenarios.md section 2, plant.md section 4): stroke sets,
//! sampling, the plant's damper code on the rig, coil lag, and the modelling error the
//! network has to learn against the figures the spec quotes.
use suspension::damper_tanh::TanhDamper;
use suspension::plant::DamperModel;
use suspension::rbf::RbfNetwork;
use suspension::training::{
    bench_damper, errors_by_current, run_bench, run_stroke, BenchConfig, BenchSample, Dataset,
    NominalModel, Stroke, StrokeSet,
};

/// The held-out strokes on the rig with `model` and the default bench settings.
fn held_out(model: DamperModel) -> Vec<BenchSample> {
    run_bench(model, StrokeSet::HeldOut, &BenchConfig::default()).unwrap()
}

#[test]
fn stroke_sets_are_those_of_the_scenarios() {
    let tr = StrokeSet::Training.strokes();
    assert_eq!(tr.len(), 3 * 4 * 2 * 4);
    let ho = StrokeSet::HeldOut.strokes();
    assert_eq!(ho.len(), 2 * 2 * 3);
    for s in &tr {
        assert!([0.005, 0.01, 0.02].contains(&s.amplitude));
        assert!([0.5, 1.0, 2.0, 4.0].contains(&s.frequency));
        assert!([0.0, 0.04].contains(&s.mid));
        assert!([0.0, 1.0, 2.0, 3.0].contains(&s.current));
    }
    for s in &ho {
        assert!([0.0075, 0.015].contains(&s.amplitude));
        assert!([0.75, 3.0].contains(&s.frequency));
        assert_eq!(s.mid, 0.02);
        assert!([0.0, 1.5, 3.0].contains(&s.current));
    }
}

#[test]
fn three_cycles_first_dropped_at_5_khz() {
    let d = bench_damper(DamperModel::SmoothHysteretic);
    let cfg = BenchConfig::default();
    for (f, expect_first) in [(4.0, 1250u64), (0.75, 6667)] {
        let s = Stroke {
            amplitude: 0.01,
            frequency: f,
            mid: 0.0,
            current: 0.0,
        };
        let out = run_stroke(&d, &s, 0, &cfg).unwrap();
        // Samples k = ceil(5000/f) ..= round(3*5000/f).
        let last = (3.0 * 5000.0 / f).round() as u64;
        assert_eq!(out.len() as u64, last - expect_first + 1, "f = {f}");
        assert_eq!(out[0].time, expect_first as f64 / 5000.0);
        assert_eq!(out.last().unwrap().time, last as f64 / 5000.0);
        for w in out.windows(2) {
            assert!((w[1].time - w[0].time - 2e-4).abs() < 1e-12);
        }
        // The imposed motion.
        for smp in out.iter().step_by(97) {
            let w = 2.0 * std::f64::consts::PI * f;
            assert!((smp.displacement - 0.01 * (w * smp.time).sin()).abs() < 1e-15);
            assert!((smp.velocity - 0.01 * w * (w * smp.time).cos()).abs() < 1e-14);
        }
    }
}

#[test]
fn tanh_damper_on_the_rig_is_the_paper_model_with_sign() {
    // The plant's tanh model uses sign(delta) and the commanded current, no states.
    let samples = held_out(DamperModel::Tanh);
    let t = TanhDamper::default();
    for s in samples.iter().step_by(13) {
        let hand = t.force(s.displacement, s.velocity, s.current, 0.0);
        assert!((s.force_measured - hand).abs() < 1e-9, "{s:?}");
        // The tanh column is the controller's nominal model (sign_width 2 mm).
        let nominal = t.force(s.displacement, s.velocity, s.current, 2e-3);
        assert!((s.force_tanh - nominal).abs() < 1e-9);
    }
}

#[test]
fn smooth_damper_mid_stroke_matches_the_hand_formula_with_saturated_friction() {
    // At the mid-stroke crossings (|v| at its peak, far from a reversal) the seal friction
    // state sits at +-1, so F = f_s tanh(r_a alpha v + beta tanh(x/x_w)) + c v + k_acc x
    // +- F_f with the constants of plant.md 4b.
    let s = Stroke {
        amplitude: 0.01,
        frequency: 2.0,
        mid: 0.02,
        current: 2.0,
    };
    let d = bench_damper(DamperModel::SmoothHysteretic);
    let out = run_stroke(&d, &s, 0, &BenchConfig::default()).unwrap();
    let i: f64 = 2.0;
    let f_s = 32.8981 + 160.88 * 2.5 * (i / 2.5).tanh();
    let (alpha, beta, c) = (1.8506 * i + 100.48, 0.0819 * i + 0.5245, 651.23 * i + 438.3);
    let mut checked = 0;
    for smp in &out {
        let phase = (smp.time * 2.0).fract();
        if phase.abs() < 1e-9 || (phase - 0.5).abs() < 1e-9 {
            let (x, v) = (smp.displacement, smp.velocity);
            let friction = 5.0 * v.signum();
            let hand = f_s * (0.8 * alpha * v + beta * (x / 2e-3).tanh()).tanh()
                + c * v
                + 1000.0 * x
                + friction;
            assert!(
                (smp.force_measured - hand).abs() < 1e-6,
                "t = {}: {} vs {hand}",
                smp.time,
                smp.force_measured
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 5, "crossings at t = 0.5, 0.75, ..., 1.5 s");
}

#[test]
fn bouc_wen_on_the_rig_saturates_to_the_yield_force() {
    // Mid-stroke the Bouc-Wen state has saturated at z_max: F = c v + f sign(v).
    let s = Stroke {
        amplitude: 0.015,
        frequency: 0.75,
        mid: 0.02,
        current: 1.5,
    };
    let d = bench_damper(DamperModel::BoucWen);
    let out = run_stroke(&d, &s, 0, &BenchConfig::default()).unwrap();
    let k = TanhDamper::default().coefficients(1.5);
    let peak = out
        .iter()
        .max_by(|a, b| a.velocity.total_cmp(&b.velocity))
        .unwrap();
    let hand = k.c * peak.velocity + k.f;
    assert!(
        (peak.force_measured - hand).abs() < 1e-6 * hand,
        "{} vs {hand}",
        peak.force_measured
    );
}

#[test]
fn coil_lag_acts_at_the_start_and_has_decayed_when_recording_starts() {
    let d = bench_damper(DamperModel::SmoothHysteretic);
    let s = Stroke {
        amplitude: 0.01,
        frequency: 1.0,
        mid: 0.0,
        current: 3.0,
    };
    let all_cycles = |coil_start: f64| {
        let cfg = BenchConfig {
            dropped_cycles: 0,
            coil_start,
            ..BenchConfig::default()
        };
        run_stroke(&d, &s, 0, &cfg).unwrap()
    };
    let (lagged, settled) = (all_cycles(0.0), all_cycles(3.0));
    // At 1 ms the coil carries 3 (1 - e^-0.19) = 0.52 A instead of 3 A: far less force.
    let k1 = 5; // t = 1 ms
    let gap = settled[k1].force_measured - lagged[k1].force_measured;
    assert!(gap > 100.0, "coil lag at 1 ms: {gap} N");
    // After 0.1 s the lag (time constant 1/190 s) has decayed to ~1e-8 A.
    let k2 = 500;
    let gap2 = (settled[k2].force_measured - lagged[k2].force_measured).abs();
    assert!(gap2 < 1e-4, "at 0.1 s: {gap2} N");
}

#[test]
fn bench_runs_are_bit_identical_and_ordered_by_stroke() {
    let cfg = BenchConfig::default();
    let a = held_out(DamperModel::SmoothHysteretic);
    let b = held_out(DamperModel::SmoothHysteretic);
    assert_eq!(a, b);
    // Threads or not: the same as running the strokes one after another.
    let d = bench_damper(DamperModel::SmoothHysteretic);
    let mut seq = Vec::new();
    for (i, s) in StrokeSet::HeldOut.strokes().iter().enumerate() {
        seq.extend(run_stroke(&d, s, i, &cfg).unwrap());
    }
    assert_eq!(a, seq);
}

#[test]
fn held_out_modelling_error_matches_the_figures_of_the_spec() {
    // controller.md section 5: before training, on the held-out strokes, the tanh model
    // (default sign_width) misses 45 / 23, 104 / 37, 223 / 144 N (max / RMS) at
    // 0 / 1.5 / 3 A.
    let samples = held_out(DamperModel::SmoothHysteretic);
    let net = RbfNetwork::default_grid();
    let data = Dataset::new(&net, &samples, &NominalModel::controller_default());
    let e = errors_by_current(None, &samples, &data);
    let expect = [(0.0, 45.0, 23.0), (1.5, 104.0, 37.0), (3.0, 223.0, 144.0)];
    assert_eq!(e.len(), 3);
    for (got, (i, max, rms)) in e.iter().zip(expect) {
        assert_eq!(got.current, i);
        assert!((got.max_abs - max).abs() < 1.0, "{i} A max {}", got.max_abs);
        assert!((got.rms - rms).abs() < 1.0, "{i} A RMS {}", got.rms);
    }
}

#[test]
fn bad_bench_settings_are_refused_by_name() {
    let d = bench_damper(DamperModel::SmoothHysteretic);
    let s = StrokeSet::HeldOut.strokes()[0];
    for (cfg, field) in [
        (
            BenchConfig {
                substeps: 0,
                ..BenchConfig::default()
            },
            "substeps",
        ),
        (
            BenchConfig {
                dropped_cycles: 3,
                ..BenchConfig::default()
            },
            "cycles",
        ),
        (
            BenchConfig {
                sample_rate: f64::NAN,
                ..BenchConfig::default()
            },
            "sample_rate",
        ),
    ] {
        let e = run_stroke(&d, &s, 0, &cfg).unwrap_err().to_string();
        assert!(e.contains(field), "{e}");
    }
    let bad = Stroke {
        frequency: 0.0,
        ..s
    };
    let e = run_stroke(&d, &bad, 7, &BenchConfig::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("stroke 7"), "{e}");
}

/// Issue 13 item 4: training strokes over the closed loop's range and random held-out
/// strokes.
mod wide_and_random {
    use super::*;
    use std::f64::consts::PI;
    use suspension::training::{run_random_stroke, BenchStroke, RandomStroke};

    #[test]
    fn wide_training_strokes_span_minus_30_to_plus_80_mm() {
        let s = StrokeSet::WideTraining.strokes();
        assert_eq!(s.len(), 4 * 3 * 3 * 4);
        let (lo, hi) = StrokeSet::WideTraining.deflection_range();
        assert!(
            (lo + 0.03).abs() < 1e-12 && (hi - 0.08).abs() < 1e-12,
            "{lo} .. {hi}"
        );
        // The paper's sets are unchanged (the shipped network and the report use them).
        assert_eq!(StrokeSet::Training.strokes().len(), 96);
        let (lo, hi) = StrokeSet::Training.deflection_range();
        assert!(
            (lo + 0.02).abs() < 1e-12 && (hi - 0.06).abs() < 1e-12,
            "{lo} .. {hi}"
        );
        assert_eq!(
            StrokeSet::RandomHeldOut.deflection_range(),
            (f64::INFINITY, f64::NEG_INFINITY)
        );
        assert!(StrokeSet::RandomHeldOut.strokes().is_empty());
        assert_eq!(
            StrokeSet::parse("random_held_out"),
            Some(StrokeSet::RandomHeldOut)
        );
        assert!(!StrokeSet::RandomHeldOut.is_training());
    }

    #[test]
    fn random_strokes_are_band_limited_within_their_bounds_and_reach_one() {
        let motions = StrokeSet::RandomHeldOut.motions();
        assert_eq!(motions.len(), 12);
        let mut per_current = [0usize; 3];
        let cfg = BenchConfig {
            sample_rate: 1000.0,
            ..BenchConfig::default()
        };
        let d = bench_damper(DamperModel::SmoothHysteretic);
        let (mut x_lo, mut x_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (i, m) in motions.iter().enumerate() {
            let BenchStroke::Random(r) = m else {
                panic!("stroke {i} is not random")
            };
            per_current[[0.0, 1.5, 3.0]
                .iter()
                .position(|&c| c == r.current)
                .unwrap()] += 1;
            for &(a, w, _) in &r.multisine().components {
                let f = w / (2.0 * PI);
                assert!((0.3..=6.0).contains(&f) && a > 0.0, "stroke {i}: {f} Hz");
            }
            let out = run_random_stroke(&d, r, i, &cfg).unwrap();
            assert_eq!(out.len(), 7001, "8 s at 1 kHz, the first second dropped");
            assert!(out[0].time >= 1.0 && out[0].time < 1.0 + 1e-9);
            let v_max = out.iter().fold(0.0f64, |a, s| a.max(s.velocity.abs()));
            let x_max = out
                .iter()
                .fold(0.0f64, |a, s| a.max((s.displacement - r.mid).abs()));
            assert!(v_max <= 0.3 * (1.0 + 1e-3), "stroke {i}: |v| {v_max}");
            assert!(
                x_max <= 0.055 * (1.0 + 1e-3),
                "stroke {i}: |x - mid| {x_max}"
            );
            assert!(
                v_max > 0.29 || x_max > 0.054,
                "stroke {i}: neither bound reached ({v_max} m/s, {x_max} m)"
            );
            for s in &out {
                x_lo = x_lo.min(s.displacement);
                x_hi = x_hi.max(s.displacement);
            }
        }
        assert_eq!(per_current, [4, 4, 4]);
        assert!(x_lo < -0.02 && x_hi > 0.07, "{x_lo} .. {x_hi}");
    }

    #[test]
    fn random_strokes_are_deterministic_and_bad_ones_refused_by_name() {
        let BenchStroke::Random(r) = StrokeSet::RandomHeldOut.motions()[5] else {
            panic!()
        };
        assert_eq!(r.multisine(), r.multisine());
        let other = RandomStroke {
            seed: r.seed + 1,
            ..r
        };
        assert_ne!(r.multisine(), other.multisine());
        let d = bench_damper(DamperModel::SmoothHysteretic);
        let bad = RandomStroke {
            dropped: r.duration,
            ..r
        };
        let e = run_random_stroke(&d, &bad, 9, &BenchConfig::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("stroke 9") && e.contains("random"), "{e}");
    }
}
