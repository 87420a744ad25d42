//! The network the controller FMU ships (`fmu-controller/resources/rbf_network.json`,
//! written by `harness train`) must meet controller.md section 5's targets against the
//! default damper on the bench: max error <= 20 N at 0 A, RMS <= 20 N at every current,
//! max error at least halved at every current. The held-out strokes run in every build;
//! the training strokes (0.9 M samples) only in release builds (`harness train
//! --evaluate` checks them too).
use std::path::PathBuf;
use suspension::plant::DamperModel;
use suspension::rbf::{InputScaling, RbfNetwork};
use suspension::training::{
    errors_by_current, run_bench, target_failures, BenchConfig, Dataset, NominalModel, StrokeSet,
};

fn shipped() -> RbfNetwork {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../fmu-controller/resources/rbf_network.json");
    RbfNetwork::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn check(set: StrokeSet) {
    let net = shipped();
    let samples = run_bench(DamperModel::SmoothHysteretic, set, &BenchConfig::default()).unwrap();
    let data = Dataset::new(&net, &samples, &NominalModel::controller_default());
    let before = errors_by_current(None, &samples, &data);
    let after = errors_by_current(Some(&net), &samples, &data);
    for (b, a) in before.iter().zip(&after) {
        println!(
            "{} strokes, {} A: max {:.1} -> {:.1} N, RMS {:.1} -> {:.1} N",
            set.name(),
            a.current,
            b.max_abs,
            a.max_abs,
            b.rms,
            a.rms
        );
    }
    let fails = target_failures(&before, &after);
    assert!(fails.is_empty(), "{} strokes: {fails:?}", set.name());
}

#[test]
fn shipped_network_meets_the_targets_on_the_held_out_strokes() {
    check(StrokeSet::HeldOut);
}

#[test]
#[cfg_attr(debug_assertions, ignore = "0.9 M bench samples: run with --release")]
fn shipped_network_meets_the_targets_on_the_training_strokes() {
    check(StrokeSet::Training);
}

#[test]
fn shipped_network_is_trained_with_the_controllers_scaling_on_a_tensor_grid() {
    let net = shipped();
    assert_eq!(*net.scaling(), InputScaling::default());
    assert_eq!(net.len(), 6 * 9 * 4);
    assert!(net.weights().iter().any(|&w| w != 0.0), "untrained weights");
    // The controller's fast path (per-axis factors) applies.
    assert!(net.is_factorised());
}

fn shipped_wide() -> RbfNetwork {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../fmu-controller/resources/network_wide.json");
    RbfNetwork::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn shipped_wide_network_spans_the_closed_loop_range_on_a_7x9x4_tensor_grid() {
    let net = shipped_wide();
    let s = net.scaling();
    assert_eq!((s.x_centre, s.x_half_range), (0.025, 0.055));
    assert_eq!(
        (s.v_s, s.v_max, s.i_max),
        (
            InputScaling::default().v_s,
            InputScaling::default().v_max,
            InputScaling::default().i_max
        )
    );
    assert_eq!(net.len(), 7 * 9 * 4);
    assert!(net.is_factorised());
}

#[test]
fn shipped_wide_network_meets_the_targets_on_the_held_out_and_random_strokes() {
    let net = shipped_wide();
    for set in [StrokeSet::HeldOut, StrokeSet::RandomHeldOut] {
        let samples =
            run_bench(DamperModel::SmoothHysteretic, set, &BenchConfig::default()).unwrap();
        let data = Dataset::new(&net, &samples, &NominalModel::controller_default());
        let before = errors_by_current(None, &samples, &data);
        let after = errors_by_current(Some(&net), &samples, &data);
        let fails = target_failures(&before, &after);
        assert!(fails.is_empty(), "{}: {fails:?}", set.name());
    }
}
