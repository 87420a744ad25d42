//! Least squares and the gradient law with momentum (controller.md section 5, eq. 11-14)
//! on targets whose answer is known.
use suspension::plant::SplitMix64;
use suspension::rbf::RbfNetwork;
use suspension::training::{
    fit_least_squares, refine_gradient, rms_error, target_failures, CurrentErrors, Dataset,
    GradientConfig, LeastSquaresConfig, RefineMode, WorstSample,
};

fn uniform(rng: &mut SplitMix64) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// Inputs spread over the bench range at the bench currents, targets from `truth`.
fn data_from(truth: &RbfNetwork, n: usize, seed: u64) -> Dataset {
    let mut rng = SplitMix64::new(seed);
    let mut d = Dataset {
        chi: Vec::new(),
        target: Vec::new(),
        current: Vec::new(),
    };
    for k in 0..n {
        let i = [0.0, 1.0, 2.0, 3.0][k % 4];
        let x = -0.02 + 0.08 * uniform(&mut rng);
        let v = 0.5 * (2.0 * uniform(&mut rng) - 1.0).powi(3);
        let chi = truth.scale(x, v, i);
        d.target.push(truth.output(&chi));
        d.chi.push(chi);
        d.current.push(i);
    }
    d
}

fn random_weights(net: &mut RbfNetwork, seed: u64) {
    let mut rng = SplitMix64::new(seed);
    for w in net.weights_mut() {
        *w = 40.0 * (2.0 * uniform(&mut rng) - 1.0);
    }
}

#[test]
fn least_squares_recovers_a_network_it_can_represent() {
    let mut truth = RbfNetwork::default_grid();
    random_weights(&mut truth, 11);
    let data = data_from(&truth, 6000, 2);
    let rms_target = (data.target.iter().map(|y| y * y).sum::<f64>() / data.len() as f64).sqrt();
    assert!(rms_target > 10.0, "a target worth fitting: {rms_target}");
    let mut net = RbfNetwork::default_grid();
    let r = fit_least_squares(&mut net, &data, &LeastSquaresConfig { ridge: 1e-12 }).unwrap();
    assert!(r.rms < 1e-3, "training RMS {} N", r.rms);
    // And between the samples.
    let fresh = data_from(&truth, 2000, 99);
    assert!(rms_error(Some(&net), &fresh) < 1e-2);
}

#[test]
fn ridge_shrinks_the_weights() {
    let mut truth = RbfNetwork::default_grid();
    random_weights(&mut truth, 5);
    let data = data_from(&truth, 3000, 3);
    let mut loose = RbfNetwork::default_grid();
    let mut tight = RbfNetwork::default_grid();
    let a = fit_least_squares(&mut loose, &data, &LeastSquaresConfig { ridge: 1e-9 }).unwrap();
    let b = fit_least_squares(&mut tight, &data, &LeastSquaresConfig { ridge: 1e-1 }).unwrap();
    let norm = |n: &RbfNetwork| n.weights().iter().map(|w| w * w).sum::<f64>();
    assert!(norm(&tight) < norm(&loose));
    assert!(b.rms > a.rms);
    assert!(
        fit_least_squares(&mut tight, &data, &LeastSquaresConfig { ridge: 0.0 })
            .unwrap_err()
            .to_string()
            .contains("ridge")
    );
}

#[test]
fn weight_gradient_law_lowers_the_error_from_zero_weights() {
    let mut truth = RbfNetwork::default_grid();
    random_weights(&mut truth, 8);
    let data = data_from(&truth, 4000, 4);
    let mut net = RbfNetwork::default_grid();
    let start = rms_error(Some(&net), &data);
    let cfg = GradientConfig {
        mode: RefineMode::Weights,
        epochs: 5,
        eta_weights: 0.05,
        momentum: 0.5,
        stride: 1,
        ..GradientConfig::default()
    };
    let reports = refine_gradient(&mut net, &data, &cfg, &LeastSquaresConfig::default()).unwrap();
    let end = rms_error(Some(&net), &data);
    assert!(end < 0.5 * start, "{start} -> {end}");
    // Accepted epochs lower the error monotonically; the result is the best accepted.
    let mut best = start;
    for r in &reports {
        if r.accepted {
            assert!(r.rms < best);
            best = r.rms;
        }
    }
    assert_eq!(best, end);
    // Same inputs, same bits.
    let mut again = RbfNetwork::default_grid();
    refine_gradient(&mut again, &data, &cfg, &LeastSquaresConfig::default()).unwrap();
    assert_eq!(again, net);
}

#[test]
fn gradient_law_never_returns_a_worse_fit() {
    let mut truth = RbfNetwork::default_grid();
    random_weights(&mut truth, 21);
    let data = data_from(&truth, 3000, 6);
    let mut net = RbfNetwork::default_grid();
    fit_least_squares(&mut net, &data, &LeastSquaresConfig::default()).unwrap();
    let before = rms_error(Some(&net), &data);
    // A rate far too large for the stability of the law: every epoch diverges.
    let cfg = GradientConfig {
        mode: RefineMode::Weights,
        epochs: 3,
        eta_weights: 50.0,
        stride: 1,
        ..GradientConfig::default()
    };
    let reports = refine_gradient(&mut net, &data, &cfg, &LeastSquaresConfig::default()).unwrap();
    assert!(reports.iter().all(|r| !r.accepted), "{reports:?}");
    assert_eq!(rms_error(Some(&net), &data), before);
}

#[test]
fn grid_refinement_moves_a_wrong_width_towards_the_true_one_and_keeps_a_tensor_grid() {
    // Truth: the default grid with narrower Gaussians (0.22 instead of 0.311).
    let mut truth = RbfNetwork::default_grid();
    let n = truth.len();
    let c = truth.centres().to_vec();
    truth.set_centres_and_widths(c, vec![0.22; n]).unwrap();
    random_weights(&mut truth, 9);
    let data = data_from(&truth, 8000, 7);
    let mut net = RbfNetwork::default_grid();
    fit_least_squares(&mut net, &data, &LeastSquaresConfig::default()).unwrap();
    let ls = rms_error(Some(&net), &data);
    let cfg = GradientConfig {
        mode: RefineMode::WeightsAndGrid,
        epochs: 15,
        stride: 1,
        ..GradientConfig::default()
    };
    refine_gradient(&mut net, &data, &cfg, &LeastSquaresConfig::default()).unwrap();
    let refined = rms_error(Some(&net), &data);
    assert!(
        refined < 0.5 * ls,
        "least squares {ls} N -> refined {refined} N"
    );
    let b = net.widths()[0];
    assert!(net.widths().iter().all(|&w| w == b));
    assert!((b - 0.22).abs() < (0.311 - 0.22) * 0.5, "width {b}");
    // Still one factor per grid line: the controller's fast evaluation applies.
    assert!(net.is_factorised());
}

#[test]
fn bad_gradient_settings_are_refused_by_name() {
    let truth = RbfNetwork::default_grid();
    let data = data_from(&truth, 10, 1);
    let mut net = RbfNetwork::default_grid();
    let ls = LeastSquaresConfig::default();
    for (cfg, field) in [
        (
            GradientConfig {
                momentum: 1.0,
                ..GradientConfig::default()
            },
            "momentum",
        ),
        (
            GradientConfig {
                eta_weights: f64::NAN,
                ..GradientConfig::default()
            },
            "eta_weights",
        ),
        (
            GradientConfig {
                stride: 0,
                ..GradientConfig::default()
            },
            "stride",
        ),
    ] {
        let e = refine_gradient(&mut net, &data, &cfg, &ls)
            .unwrap_err()
            .to_string();
        assert!(e.contains(field), "{e}");
    }
    // Grid refinement needs a tensor grid.
    let mut moved = RbfNetwork::default_grid();
    let mut c = moved.centres().to_vec();
    c[0][0] += 0.01;
    let w = moved.widths().to_vec();
    moved.set_centres_and_widths(c, w).unwrap();
    let cfg = GradientConfig {
        mode: RefineMode::WeightsAndGrid,
        ..GradientConfig::default()
    };
    let e = refine_gradient(&mut moved, &data, &cfg, &ls)
        .unwrap_err()
        .to_string();
    assert!(e.contains("tensor grid"), "{e}");
}

fn errs(current: f64, max_abs: f64, rms: f64) -> CurrentErrors {
    CurrentErrors {
        current,
        samples: 1,
        max_abs,
        rms,
        worst: WorstSample::default(),
    }
}

#[test]
fn target_check_names_each_missed_target() {
    let before = [errs(0.0, 45.0, 23.0), errs(3.0, 223.0, 144.0)];
    assert!(target_failures(&before, &[errs(0.0, 19.9, 3.0), errs(3.0, 111.0, 19.9)]).is_empty());
    let f = target_failures(&before, &[errs(0.0, 20.5, 3.0), errs(3.0, 112.0, 20.5)]);
    assert_eq!(f.len(), 3, "{f:?}");
    assert!(f[0].contains("20 N at 0 A"));
    assert!(f[1].contains("RMS") && f[1].contains("3 A"));
    assert!(f[2].contains("half"));
}
