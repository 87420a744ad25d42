//! The gradient law with momentum (the paper's eq. 11-14).

use super::grid::TensorGrid;
use super::{fit_least_squares, rms_error, Dataset, LeastSquaresConfig, TrainingError};
use crate::plant::SplitMix64;
use crate::rbf::RbfNetwork;

/// Which parameters the gradient law moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RefineMode {
    /// Weights only, sample by sample (eq. 11 and 14): centres and widths stay on the grid.
    Weights,
    /// The grid's per-axis centre coordinates and its one shared width by the batch form
    /// of eq. 12-14 (the per-sample increments summed over an epoch and over the neurons
    /// that share a coordinate: the gradient of the same loss with tied parameters), the
    /// weights re-solved by ridge least squares after every step (their exact minimiser
    /// for the new grid). The centres stay a tensor grid, so the controller keeps its
    /// factorised evaluation.
    WeightsAndGrid,
}

impl RefineMode {
    pub fn name(&self) -> &'static str {
        match self {
            RefineMode::Weights => "weights",
            RefineMode::WeightsAndGrid => "weights_and_grid",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "weights" => Some(RefineMode::Weights),
            "weights_and_grid" => Some(RefineMode::WeightsAndGrid),
            _ => None,
        }
    }
}

/// Settings of the gradient refinement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GradientConfig {
    pub mode: RefineMode,
    /// Passes over the training data (`weights`) or grid steps (`weights_and_grid`).
    pub epochs: u32,
    /// Learning rate of the weights `eta_nn` (eq. 11), N per N of error.
    pub eta_weights: f64,
    /// `weights_and_grid`: the largest move of a grid coordinate or of the width in the
    /// first step, in units of `chi` (the gradient is scaled by its largest entry); grown
    /// by 1.25 after an accepted step, halved after a rejected one.
    pub grid_step: f64,
    /// Momentum `mu` in [0, 1) (eq. 14).
    pub momentum: f64,
    /// Seed of the per-epoch sample order (`weights`; SplitMix64, Fisher-Yates).
    pub seed: u64,
    /// Use every `stride`-th sample: of the shuffled order per epoch (`weights`), of the
    /// time-ordered data for the grid steps and their least-squares fits
    /// (`weights_and_grid`; the final fit uses every sample). The 5 kHz bench data is
    /// strongly oversampled for a network of this size.
    pub stride: usize,
}

impl Default for GradientConfig {
    fn default() -> Self {
        GradientConfig {
            mode: RefineMode::WeightsAndGrid,
            epochs: 12,
            eta_weights: 0.02,
            grid_step: 0.02,
            momentum: 0.5,
            seed: 5,
            stride: 8,
        }
    }
}

/// What one epoch (or grid step) did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpochReport {
    pub epoch: u32,
    /// Learning-rate factor (`weights`) or grid step (`weights_and_grid`) of this epoch.
    pub rate: f64,
    /// Training RMS error after the epoch, N (`weights_and_grid`: on the strided data).
    pub rms: f64,
    /// False when the epoch raised the training RMS and was undone.
    pub accepted: bool,
}

/// Refines `net` on `data` with the paper's gradient law and momentum (eq. 11-14):
///
/// ```text
/// e_m = F_m - F_d - W^T h(chi)
/// dw_j = eta e_m h_j,   dphi_ji = eta e_m w_j h_j (chi_i - phi_ji)/b_j^2,
/// db_j = eta e_m w_j h_j ||chi - phi_j||^2 / b_j^3,
/// theta(k) = theta(k-1) + dtheta + mu (theta(k-1) - theta(k-2))
/// ```
///
/// `weights`: sample by sample in a seeded shuffled order (the bench data is
/// time-ordered, and the law would otherwise chase the last stroke). `weights_and_grid`:
/// see [`RefineMode::WeightsAndGrid`]; `ls` is the least-squares setting of its weight fits.
/// A step that raises the training RMS is undone and the rate halved: the refinement
/// never returns a worse fit than it was given.
pub fn refine_gradient(
    net: &mut RbfNetwork,
    data: &Dataset,
    cfg: &GradientConfig,
    ls: &LeastSquaresConfig,
) -> Result<Vec<EpochReport>, TrainingError> {
    if !(0.0..1.0).contains(&cfg.momentum) {
        return Err(TrainingError::Config {
            field: "momentum".into(),
            problem: format!("must be in [0, 1), found {}", cfg.momentum),
        });
    }
    for (field, v) in [
        ("eta_weights", cfg.eta_weights),
        ("grid_step", cfg.grid_step),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(TrainingError::Config {
                field: field.into(),
                problem: format!("must be finite and >= 0, found {v}"),
            });
        }
    }
    if cfg.stride == 0 {
        return Err(TrainingError::Config {
            field: "stride".into(),
            problem: "must be at least 1".into(),
        });
    }
    match cfg.mode {
        RefineMode::Weights => refine_weights(net, data, cfg),
        RefineMode::WeightsAndGrid => refine_grid(net, data, cfg, ls),
    }
}

fn refine_weights(
    net: &mut RbfNetwork,
    data: &Dataset,
    cfg: &GradientConfig,
) -> Result<Vec<EpochReport>, TrainingError> {
    let mut order: Vec<usize> = (0..data.len()).collect();
    let mut rng = SplitMix64::new(cfg.seed);
    let mut best_rms = rms_error(Some(net), data);
    let mut rate = 1.0;
    let mut reports = Vec::new();
    let n = net.len();
    let mut h = vec![0.0; n];
    for epoch in 1..=cfg.epochs {
        // Fisher-Yates with a multiply-shift index (deterministic).
        for i in (1..order.len()).rev() {
            let j = (((rng.next_u64() >> 11) as u128 * (i as u128 + 1)) >> 53) as usize;
            order.swap(i, j);
        }
        let saved = net.weights().to_vec();
        let eta = cfg.eta_weights * rate;
        let mu = cfg.momentum;
        let mut prev = saved.clone();
        for &k in order.iter().step_by(cfg.stride) {
            let f = net.evaluate(&data.chi[k], &mut h).output;
            let e = data.target[k] - f;
            let w = net.weights_mut();
            for j in 0..n {
                let now = w[j];
                w[j] = now + eta * e * h[j] + mu * (now - prev[j]);
                prev[j] = now;
            }
        }
        let rms = rms_error(Some(net), data);
        let accepted = rms.is_finite() && rms < best_rms;
        reports.push(EpochReport {
            epoch,
            rate,
            rms,
            accepted,
        });
        if accepted {
            best_rms = rms;
        } else {
            net.weights_mut().copy_from_slice(&saved);
            rate *= 0.5;
        }
    }
    Ok(reports)
}

fn refine_grid(
    net: &mut RbfNetwork,
    data: &Dataset,
    cfg: &GradientConfig,
    ls: &LeastSquaresConfig,
) -> Result<Vec<EpochReport>, TrainingError> {
    let grid0 = TensorGrid::from_network(net).ok_or_else(|| TrainingError::Config {
        field: "mode".into(),
        problem: "weights_and_grid needs a network whose centres are a full tensor grid (axis 0 fastest, at most 16 per axis) with one shared width".into(),
    })?;
    let sub = Dataset {
        chi: data.chi.iter().step_by(cfg.stride).copied().collect(),
        target: data.target.iter().step_by(cfg.stride).copied().collect(),
        current: data.current.iter().step_by(cfg.stride).copied().collect(),
    };
    let mut trial = net.clone();
    let mut best = fit_least_squares(&mut trial, &sub, ls)?.rms;
    let mut w = trial.weights().to_vec();
    let mut theta = grid0.params();
    let mut theta_prev = theta.clone();
    let mut step = cfg.grid_step;
    let mut reports = Vec::new();
    for epoch in 1..=cfg.epochs {
        let grid = grid0.with_params(&theta);
        let g = grid.loss_gradient(&w, &sub);
        let g_max = g.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        if !(g_max.is_finite() && g_max > 0.0) {
            break;
        }
        let cand: Vec<f64> = theta
            .iter()
            .zip(&theta_prev)
            .zip(&g)
            .map(|((t, tp), gi)| t + step * gi / g_max + cfg.momentum * (t - tp))
            .collect();
        let width = *cand.last().expect("width");
        let mut rms = f64::INFINITY;
        if width.is_finite() && width > 0.0 {
            grid0.with_params(&cand).apply(&mut trial)?;
            if let Ok(r) = fit_least_squares(&mut trial, &sub, ls) {
                rms = r.rms;
            }
        }
        let accepted = rms.is_finite() && rms < best;
        reports.push(EpochReport {
            epoch,
            rate: step,
            rms,
            accepted,
        });
        if accepted {
            best = rms;
            w = trial.weights().to_vec();
            theta_prev = std::mem::replace(&mut theta, cand);
            step *= 1.25;
        } else {
            theta_prev = theta.clone();
            step *= 0.5;
        }
    }
    // Final weights on every sample for the refined grid; keep the given network when
    // that is not better.
    let rms_given = rms_error(Some(net), data);
    grid0.with_params(&theta).apply(&mut trial)?;
    let r = fit_least_squares(&mut trial, data, ls)?;
    if r.rms < rms_given {
        *net = trial;
    }
    Ok(reports)
}
