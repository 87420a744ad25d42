//! The network's targets on bench data (`F_m - F_d` at the network's inputs) and the
//! error figures: RMS, max and RMS per current, the split around velocity reversals and
//! the targets of controller.md section 5.

use super::BenchSample;
use crate::control::ControllerParams;
use crate::damper_tanh::TanhDamper;
use crate::rbf::RbfNetwork;

/// The controller's nominal damper model `F_d` (the tanh model with `sign_width`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NominalModel {
    pub damper: TanhDamper,
    pub sign_width: f64,
}

impl NominalModel {
    /// The model the adaptive law uses with its default parameters.
    pub fn controller_default() -> Self {
        let p = ControllerParams::default();
        NominalModel {
            damper: p.damper,
            sign_width: p.sign_width,
        }
    }
    pub fn force(&self, x: f64, v: f64, current: f64) -> f64 {
        self.damper.force(x, v, current, self.sign_width)
    }
}

/// Network inputs and targets of a set of bench samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// `chi` by the network's own scaling.
    pub chi: Vec<[f64; 3]>,
    /// `F_m - F_d`, N: what the network must output.
    pub target: Vec<f64>,
    /// Commanded current of each sample, A (for the per-current tables).
    pub current: Vec<f64>,
}

impl Dataset {
    pub fn new(net: &RbfNetwork, samples: &[BenchSample], nominal: &NominalModel) -> Dataset {
        let mut d = Dataset {
            chi: Vec::with_capacity(samples.len()),
            target: Vec::with_capacity(samples.len()),
            current: Vec::with_capacity(samples.len()),
        };
        for s in samples {
            d.chi.push(net.scale(s.displacement, s.velocity, s.current));
            d.target
                .push(s.force_measured - nominal.force(s.displacement, s.velocity, s.current));
            d.current.push(s.current);
        }
        d
    }
    pub fn len(&self) -> usize {
        self.target.len()
    }
    pub fn is_empty(&self) -> bool {
        self.target.is_empty()
    }
}

/// Network output at every sample of `data`, as the controller computes it
/// ([`RbfNetwork::evaluate`]); zeros without a network.
pub fn predictions(net: Option<&RbfNetwork>, data: &Dataset) -> Vec<f64> {
    match net {
        None => vec![0.0; data.len()],
        Some(net) => {
            let mut h = vec![0.0; net.len()];
            data.chi
                .iter()
                .map(|c| net.evaluate(c, &mut h).output)
                .collect()
        }
    }
}

/// Root-mean-square of `target - prediction` over the whole data set, N.
pub fn rms_error(net: Option<&RbfNetwork>, data: &Dataset) -> f64 {
    let p = predictions(net, data);
    let sum: f64 = data
        .target
        .iter()
        .zip(&p)
        .map(|(y, f)| (y - f) * (y - f))
        .sum();
    (sum / data.len().max(1) as f64).sqrt()
}

/// Where the largest error of a group sits.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WorstSample {
    pub stroke: usize,
    pub time: f64,
    pub displacement: f64,
    pub velocity: f64,
    /// `F_m - F_d - F_delta_hat`, N.
    pub error: f64,
}

/// Max and RMS model error of the samples at one current.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurrentErrors {
    pub current: f64,
    pub samples: usize,
    pub max_abs: f64,
    pub rms: f64,
    pub worst: WorstSample,
}

/// Error `F_m - (F_d + F_delta_hat)` per current (ascending), with `F_delta_hat = 0`
/// without a network.
pub fn errors_by_current(
    net: Option<&RbfNetwork>,
    samples: &[BenchSample],
    data: &Dataset,
) -> Vec<CurrentErrors> {
    let p = predictions(net, data);
    let mut currents: Vec<f64> = Vec::new();
    for &i in &data.current {
        if !currents.iter().any(|c| c.to_bits() == i.to_bits()) {
            currents.push(i);
        }
    }
    currents.sort_by(f64::total_cmp);
    currents
        .iter()
        .map(|&ic| {
            let mut e = CurrentErrors {
                current: ic,
                samples: 0,
                max_abs: 0.0,
                rms: 0.0,
                worst: WorstSample::default(),
            };
            let mut sum = 0.0;
            for (k, s) in samples.iter().enumerate() {
                if data.current[k].to_bits() != ic.to_bits() {
                    continue;
                }
                let err = data.target[k] - p[k];
                e.samples += 1;
                sum += err * err;
                if err.abs() > e.max_abs {
                    e.max_abs = err.abs();
                    e.worst = WorstSample {
                        stroke: s.stroke,
                        time: s.time,
                        displacement: s.displacement,
                        velocity: s.velocity,
                        error: err,
                    };
                }
            }
            e.rms = (sum / e.samples.max(1) as f64).sqrt();
            e
        })
        .collect()
}

/// The targets of controller.md section 5: max <= 20 N at 0 A, RMS <= 20 N at every
/// current, max at least halved at every current. Returns the failures (empty: met).
pub fn target_failures(before: &[CurrentErrors], after: &[CurrentErrors]) -> Vec<String> {
    let mut fails = Vec::new();
    for a in after {
        if a.current == 0.0 && a.max_abs > 20.0 {
            fails.push(format!("max error {:.2} N > 20 N at 0 A", a.max_abs));
        }
        if a.rms > 20.0 {
            fails.push(format!(
                "RMS error {:.2} N > 20 N at {} A",
                a.rms, a.current
            ));
        }
        match before
            .iter()
            .find(|b| b.current.to_bits() == a.current.to_bits())
        {
            Some(b) if a.max_abs > 0.5 * b.max_abs => fails.push(format!(
                "max error {:.2} N at {} A is not at most half of {:.2} N before",
                a.max_abs, a.current, b.max_abs
            )),
            Some(_) => {}
            None => fails.push(format!("no 'before' figure for {} A", a.current)),
        }
    }
    fails
}

/// RMS of the residual inside and outside a velocity band around the reversals
/// (`|v| < v_band`), and the share of the squared residual that sits inside it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResidualSplit {
    pub v_band: f64,
    pub fraction_of_samples: f64,
    pub rms_inside: f64,
    pub rms_outside: f64,
    pub share_of_squared_error: f64,
}

pub fn residual_split(
    net: Option<&RbfNetwork>,
    samples: &[BenchSample],
    data: &Dataset,
    v_band: f64,
) -> ResidualSplit {
    let p = predictions(net, data);
    let (mut n_in, mut s_in, mut n_out, mut s_out) = (0usize, 0.0, 0usize, 0.0);
    for (k, s) in samples.iter().enumerate() {
        let e = data.target[k] - p[k];
        if s.velocity.abs() < v_band {
            n_in += 1;
            s_in += e * e;
        } else {
            n_out += 1;
            s_out += e * e;
        }
    }
    ResidualSplit {
        v_band,
        fraction_of_samples: n_in as f64 / samples.len().max(1) as f64,
        rms_inside: (s_in / n_in.max(1) as f64).sqrt(),
        rms_outside: (s_out / n_out.max(1) as f64).sqrt(),
        share_of_squared_error: s_in / (s_in + s_out).max(f64::MIN_POSITIVE),
    }
}
