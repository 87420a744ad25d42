//! Offline identification of the damper modelling error (controller.md section 5, the
//! paper's eq. 9-14 and Fig. 2-3): the damper test bench, the regularised least-squares
//! start and the gradient law with momentum.
//!
//! The bench is a twin of a damper rig: a displacement actuator drives one of the plant's
//! damper models (`plant::damper`, the plant's own code) along the sinusoidal strokes of
//! `scenarios.md` section 2 at a constant coil current, and the load cell reads the force.
//! The network learns `F_m - F_d`, the part of the measured force the controller's nominal
//! tanh model (with the controller's `sign_width`) misses, at the inputs the controller
//! computes with the network's own [`RbfNetwork::scale`].
//!
//! Everything here is sequential with a fixed order of operations, so the same inputs give
//! the same bits.

use crate::control::ControllerParams;
use crate::damper_tanh::TanhDamper;
use crate::plant::damper::Damper;
use crate::plant::{DamperModel, PlantParams, SplitMix64};
use crate::rbf::{RbfError, RbfNetwork};
use std::f64::consts::PI;
use std::fmt;

// ---------------------------------------------------------------------------------------
// Bench strokes
// ---------------------------------------------------------------------------------------

/// One bench stroke: `x(t) = mid + amplitude * sin(2 pi f t)` at a constant coil current.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stroke {
    /// Stroke amplitude, m.
    pub amplitude: f64,
    /// Frequency, Hz.
    pub frequency: f64,
    /// Mid-position (deflection from the design position), m.
    pub mid: f64,
    /// Commanded coil current, A.
    pub current: f64,
}

impl Stroke {
    /// Displacement at time `t` (s) from the stroke's start, m.
    pub fn displacement(&self, t: f64) -> f64 {
        self.mid + self.amplitude * (2.0 * PI * self.frequency * t).sin()
    }
    /// Velocity at time `t`, m/s.
    pub fn velocity(&self, t: f64) -> f64 {
        let w = 2.0 * PI * self.frequency;
        self.amplitude * w * (w * t).cos()
    }
}

/// The two stroke sets of `scenarios.md` section 2.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StrokeSet {
    /// Amplitudes 5, 10, 20 mm at 0.5, 1, 2, 4 Hz around 0 and +40 mm, at 0, 1, 2, 3 A.
    Training,
    /// 7.5 and 15 mm at 0.75 and 3 Hz around +20 mm, at 0, 1.5, 3 A.
    HeldOut,
}

impl StrokeSet {
    pub const ALL: [StrokeSet; 2] = [StrokeSet::Training, StrokeSet::HeldOut];

    /// The name used in file names and tables.
    pub fn name(&self) -> &'static str {
        match self {
            StrokeSet::Training => "training",
            StrokeSet::HeldOut => "held_out",
        }
    }

    /// The strokes, ordered by current, then mid-position, amplitude, frequency.
    pub fn strokes(&self) -> Vec<Stroke> {
        let (currents, mids, amplitudes, frequencies): (&[f64], &[f64], &[f64], &[f64]) = match self
        {
            StrokeSet::Training => (
                &[0.0, 1.0, 2.0, 3.0],
                &[0.0, 0.04],
                &[0.005, 0.01, 0.02],
                &[0.5, 1.0, 2.0, 4.0],
            ),
            StrokeSet::HeldOut => (&[0.0, 1.5, 3.0], &[0.02], &[0.0075, 0.015], &[0.75, 3.0]),
        };
        let mut out = Vec::new();
        for &current in currents {
            for &mid in mids {
                for &amplitude in amplitudes {
                    for &frequency in frequencies {
                        out.push(Stroke {
                            amplitude,
                            frequency,
                            mid,
                            current,
                        });
                    }
                }
            }
        }
        out
    }
}

/// How the bench runs a stroke.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchConfig {
    /// Sampling rate of the recorded data, Hz.
    pub sample_rate: f64,
    /// Cycles driven per stroke.
    pub cycles: u32,
    /// Leading cycles not recorded (start-up of the hysteresis states and the coil).
    pub dropped_cycles: u32,
    /// RK4 substeps per sample for the damper's internal states. 10 (20 us at 5 kHz) keeps
    /// the seal friction (rate up to 5e3 1/s at 0.5 m/s) and Bouc-Wen (about 2e4 1/s)
    /// well inside RK4's stability limit and accurate to far below a newton.
    pub substeps: u32,
    /// `sign_width` of the tanh-model force written beside the measured force, m (the
    /// controller's default, so the column is the controller's nominal model).
    pub sign_width: f64,
    /// Effective coil current at the start of every stroke, A. The coil is switched on
    /// when the stroke starts, so its lag acts during the dropped first cycle.
    pub coil_start: f64,
}

impl Default for BenchConfig {
    fn default() -> Self {
        BenchConfig {
            sample_rate: 5000.0,
            cycles: 3,
            dropped_cycles: 1,
            substeps: 10,
            sign_width: ControllerParams::default().sign_width,
            coil_start: 0.0,
        }
    }
}

impl BenchConfig {
    fn validate(&self) -> Result<(), TrainingError> {
        let bad = |field: &str, problem: String| {
            Err(TrainingError::Config {
                field: field.to_string(),
                problem,
            })
        };
        if !(self.sample_rate.is_finite() && self.sample_rate > 0.0) {
            return bad(
                "sample_rate",
                format!("must be > 0, found {}", self.sample_rate),
            );
        }
        if self.cycles == 0 || self.dropped_cycles >= self.cycles {
            return bad(
                "cycles",
                format!(
                    "need more cycles ({}) than dropped cycles ({})",
                    self.cycles, self.dropped_cycles
                ),
            );
        }
        if self.substeps == 0 {
            return bad("substeps", "must be at least 1".into());
        }
        if !(self.sign_width.is_finite() && self.sign_width >= 0.0) {
            return bad(
                "sign_width",
                format!("must be >= 0, found {}", self.sign_width),
            );
        }
        if !(self.coil_start.is_finite() && self.coil_start >= 0.0) {
            return bad(
                "coil_start",
                format!("must be >= 0, found {}", self.coil_start),
            );
        }
        Ok(())
    }
}

/// One recorded bench sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchSample {
    /// Index of the stroke in its set.
    pub stroke: usize,
    /// Time from the stroke's start, s (the dropped cycle included).
    pub time: f64,
    /// Damper deflection, m.
    pub displacement: f64,
    /// Deflection rate, m/s.
    pub velocity: f64,
    /// Commanded coil current, A.
    pub current: f64,
    /// Load-cell force of the damper model on the bench, N.
    pub force_measured: f64,
    /// The tanh model at the same (displacement, velocity, current), N.
    pub force_tanh: f64,
}

/// The plant's damper for `model` with the plant's default constants.
pub fn bench_damper(model: DamperModel) -> Damper {
    Damper::new(&PlantParams {
        damper_model: model,
        ..PlantParams::default()
    })
}

/// Drives `damper` along one stroke and returns the recorded samples.
///
/// The motion is imposed (a displacement-controlled rig), so only the damper's internal
/// states (hysteresis `zeta`, coil `i_eff`) are integrated, with RK4 and the analytic
/// motion at every stage. Time comes from integer sample and substep counters.
pub fn run_stroke(
    damper: &Damper,
    stroke: &Stroke,
    index: usize,
    cfg: &BenchConfig,
) -> Result<Vec<BenchSample>, TrainingError> {
    cfg.validate()?;
    let physical = stroke.frequency.is_finite()
        && stroke.frequency > 0.0
        && stroke.amplitude.is_finite()
        && stroke.mid.is_finite()
        && stroke.current.is_finite()
        && stroke.current >= 0.0;
    if !physical {
        return Err(TrainingError::Config {
            field: format!("stroke {index}"),
            problem: format!("non-physical stroke {stroke:?}"),
        });
    }
    let fs = cfg.sample_rate;
    let per_cycle = fs / stroke.frequency;
    let total = (cfg.cycles as f64 * per_cycle).round() as u64;
    let first_kept = (cfg.dropped_cycles as f64 * per_cycle).ceil() as u64;
    let n = cfg.substeps as u64;
    let fine_rate = fs * n as f64;
    let h = 1.0 / fine_rate;
    let i_cmd = stroke.current;
    let tanh = damper.tanh;

    let rate = |t: f64, s: [f64; 2]| {
        let r = damper.rates(
            stroke.displacement(t),
            stroke.velocity(t),
            s[0],
            s[1],
            i_cmd,
        );
        [r.dzeta, r.di_eff]
    };
    let mut state = [0.0, cfg.coil_start];
    let mut out = Vec::with_capacity((total - first_kept.min(total)) as usize + 1);
    for k in 0..=total {
        let t = k as f64 / fs;
        if k >= first_kept {
            let (x, v) = (stroke.displacement(t), stroke.velocity(t));
            let force = damper.rates(x, v, state[0], state[1], i_cmd).force;
            if !force.is_finite() {
                return Err(TrainingError::NonFinite(format!(
                    "bench force of stroke {index} at t = {t} s is {force}"
                )));
            }
            out.push(BenchSample {
                stroke: index,
                time: t,
                displacement: x,
                velocity: v,
                current: i_cmd,
                force_measured: force,
                force_tanh: tanh.force(x, v, i_cmd, cfg.sign_width),
            });
        }
        if k == total {
            break;
        }
        for j in 0..n {
            let t0 = (k * n + j) as f64 / fine_rate;
            let tm = (2 * (k * n + j) + 1) as f64 / (2.0 * fine_rate);
            let t1 = (k * n + j + 1) as f64 / fine_rate;
            let k1 = rate(t0, state);
            let k2 = rate(tm, [state[0] + 0.5 * h * k1[0], state[1] + 0.5 * h * k1[1]]);
            let k3 = rate(tm, [state[0] + 0.5 * h * k2[0], state[1] + 0.5 * h * k2[1]]);
            let k4 = rate(t1, [state[0] + h * k3[0], state[1] + h * k3[1]]);
            for i in 0..2 {
                state[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
    }
    Ok(out)
}

/// All strokes of `set` on the damper `model`, in stroke order. The strokes are
/// independent, so they run on up to two threads; each stroke's samples are computed
/// the same way whatever thread runs it, so the result does not depend on the threads.
pub fn run_bench(
    model: DamperModel,
    set: StrokeSet,
    cfg: &BenchConfig,
) -> Result<Vec<BenchSample>, TrainingError> {
    let damper = bench_damper(model);
    let strokes = set.strokes();
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, 2);
    let mut parts: Vec<Result<Vec<BenchSample>, TrainingError>> =
        vec![Ok(Vec::new()); strokes.len()];
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let (strokes, damper) = (&strokes, &damper);
                scope.spawn(move || {
                    (t..strokes.len())
                        .step_by(threads)
                        .map(|i| (i, run_stroke(damper, &strokes[i], i, cfg)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            for (i, r) in h.join().expect("bench thread panicked") {
                parts[i] = r;
            }
        }
    });
    let mut all = Vec::new();
    for p in parts {
        all.extend(p?);
    }
    Ok(all)
}

// ---------------------------------------------------------------------------------------
// Nominal model and data set
// ---------------------------------------------------------------------------------------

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

// ---------------------------------------------------------------------------------------
// Errors per current
// ---------------------------------------------------------------------------------------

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

// ---------------------------------------------------------------------------------------
// Regularised least squares
// ---------------------------------------------------------------------------------------

/// Ridge least squares for the weights (the network is linear in `W`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeastSquaresConfig {
    /// Ridge `lambda` relative to the mean diagonal of the Gram matrix `H^T H`:
    /// minimises `||H W - y||^2 + ridge * mean(diag(H^T H)) * ||W||^2`.
    pub ridge: f64,
}

impl Default for LeastSquaresConfig {
    fn default() -> Self {
        LeastSquaresConfig { ridge: 1e-6 }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeastSquaresReport {
    /// Absolute ridge added to the Gram diagonal.
    pub lambda: f64,
    /// Training RMS error after the fit, N.
    pub rms: f64,
    /// Largest |weight|, N.
    pub max_weight: f64,
}

/// Fits the weights of `net` (centres and widths fixed) to `data` by ridge least squares.
pub fn fit_least_squares(
    net: &mut RbfNetwork,
    data: &Dataset,
    cfg: &LeastSquaresConfig,
) -> Result<LeastSquaresReport, TrainingError> {
    if data.is_empty() {
        return Err(TrainingError::Config {
            field: "training data".into(),
            problem: "no samples".into(),
        });
    }
    if !(cfg.ridge.is_finite() && cfg.ridge > 0.0) {
        return Err(TrainingError::Config {
            field: "ridge".into(),
            problem: format!("must be > 0, found {}", cfg.ridge),
        });
    }
    let n = net.len();
    let (mut gram, rhs) =
        match TensorGrid::from_network(net).and_then(|g| normal_equations_tensor(&g, data)) {
            Some(r) => r,
            None => normal_equations_dense(net, data),
        };
    let mean_diag = (0..n).map(|j| gram[j * n + j]).sum::<f64>() / n as f64;
    let lambda = cfg.ridge * mean_diag;
    for j in 0..n {
        gram[j * n + j] += lambda;
    }
    let w = cholesky_solve(&gram, &rhs, n)?;
    net.weights_mut().copy_from_slice(&w);
    Ok(LeastSquaresReport {
        lambda,
        rms: rms_error(Some(net), data),
        max_weight: w.iter().fold(0.0f64, |a, x| a.max(x.abs())),
    })
}

/// Upper triangle of `H^T H` (row-major) and `H^T y` by the network's basis.
fn normal_equations_dense(net: &RbfNetwork, data: &Dataset) -> (Vec<f64>, Vec<f64>) {
    // BLOCK samples per sweep over the matrix (read once per block; the inner loop runs
    // along a row, so it vectorises). Every entry is a sum in a fixed order.
    const BLOCK: usize = 8;
    let n = net.len();
    let mut gram = vec![0.0f64; n * n];
    let mut rhs = vec![0.0f64; n];
    let mut hb = vec![vec![0.0f64; n]; BLOCK];
    let mut yb = [0.0f64; BLOCK];
    let samples = data.len();
    let mut start = 0;
    while start < samples {
        let m = BLOCK.min(samples - start);
        for r in 0..BLOCK {
            if r < m {
                net.basis_into(&data.chi[start + r], &mut hb[r]);
                yb[r] = data.target[start + r];
            } else {
                hb[r].iter_mut().for_each(|x| *x = 0.0);
                yb[r] = 0.0;
            }
        }
        for j in 0..n {
            let a: [f64; BLOCK] = std::array::from_fn(|r| hb[r][j]);
            let mut ry = 0.0;
            for r in 0..BLOCK {
                ry += a[r] * yb[r];
            }
            rhs[j] += ry;
            let row = &mut gram[j * n + j..(j + 1) * n];
            let len = row.len();
            let c: [&[f64]; BLOCK] = std::array::from_fn(|r| &hb[r][j..j + len]);
            for k in 0..len {
                row[k] += a[0] * c[0][k]
                    + a[1] * c[1][k]
                    + a[2] * c[2][k]
                    + a[3] * c[3][k]
                    + a[4] * c[4][k]
                    + a[5] * c[5][k]
                    + a[6] * c[6][k]
                    + a[7] * c[7][k];
            }
        }
        start += m;
    }
    (gram, rhs)
}

/// Most distinct values of `chi3` for which [`normal_equations_tensor`] pays off.
const MAX_CURRENT_GROUPS: usize = 64;

/// The normal equations of a tensor grid when the data holds few distinct currents (bench
/// data: one current per stroke). With `h = t2 (x) t1 (x) t0` and `t2` the same for every
/// sample of a current, `sum h h^T = sum_groups (t2 t2^T) (x) sum_samples (u u^T)` with
/// `u = t1 (x) t0`: 54 x 54 products per sample instead of 216 x 216. Same sums up to
/// rounding (products taken in another order).
fn normal_equations_tensor(g: &TensorGrid, data: &Dataset) -> Option<(Vec<f64>, Vec<f64>)> {
    let mut keys: Vec<u64> = Vec::new();
    let mut members: Vec<Vec<usize>> = Vec::new();
    for (k, chi) in data.chi.iter().enumerate() {
        let key = chi[2].to_bits();
        match keys.iter().position(|&x| x == key) {
            Some(i) => members[i].push(k),
            None => {
                if keys.len() == MAX_CURRENT_GROUPS {
                    return None;
                }
                keys.push(key);
                members.push(vec![k]);
            }
        }
    }
    let (n0, n1, n2) = (g.axes[0].len(), g.axes[1].len(), g.axes[2].len());
    let m = n0 * n1;
    let n = m * n2;
    let inv = 1.0 / (2.0 * g.width * g.width);
    let factor = |x: f64, phi: f64| {
        let d = x - phi;
        (-(d * d) * inv).exp()
    };
    let mut gram = vec![0.0f64; n * n];
    let mut rhs = vec![0.0f64; n];
    let mut u = vec![0.0f64; m];
    for (key, idx) in keys.iter().zip(&members) {
        let chi3 = f64::from_bits(*key);
        let mut inner = vec![0.0f64; m * m];
        let mut inner_rhs = vec![0.0f64; m];
        for &k in idx {
            let chi = &data.chi[k];
            let mut t0 = [0.0f64; MAX_AXIS];
            for (t, &p) in t0.iter_mut().zip(&g.axes[0]) {
                *t = factor(chi[0], p);
            }
            for (b, &p1) in g.axes[1].iter().enumerate() {
                let t1 = factor(chi[1], p1);
                for a in 0..n0 {
                    u[a + n0 * b] = t0[a] * t1;
                }
            }
            let y = data.target[k];
            for p in 0..m {
                let up = u[p];
                inner_rhs[p] += up * y;
                let row = &mut inner[p * m + p..(p + 1) * m];
                for (r, &uq) in row.iter_mut().zip(&u[p..]) {
                    *r += up * uq;
                }
            }
        }
        let t2: Vec<f64> = g.axes[2].iter().map(|&p| factor(chi3, p)).collect();
        for c in 0..n2 {
            for p in 0..m {
                rhs[p + m * c] += t2[c] * inner_rhs[p];
            }
            for c2 in c..n2 {
                let s = t2[c] * t2[c2];
                for p in 0..m {
                    let j = p + m * c;
                    let q0 = if c2 == c { p } else { 0 };
                    for q in q0..m {
                        // inner holds the upper triangle: (p, q) or (q, p).
                        let v = if q >= p {
                            inner[p * m + q]
                        } else {
                            inner[q * m + p]
                        };
                        gram[j * n + q + m * c2] += s * v;
                    }
                }
            }
        }
    }
    Some((gram, rhs))
}

/// Solves `A x = b` for symmetric positive definite `A` given by its upper triangle
/// (row-major), by nalgebra's Cholesky factorization.
fn cholesky_solve(a: &[f64], b: &[f64], n: usize) -> Result<Vec<f64>, TrainingError> {
    let upper = |i: usize, j: usize| a[i.min(j) * n + i.max(j)];
    let m = nalgebra::DMatrix::from_fn(n, n, upper);
    let not_pd = || {
        TrainingError::NonFinite(
            "least squares: the regularised Gram matrix is not positive definite; raise the ridge"
                .into(),
        )
    };
    let chol = nalgebra::linalg::Cholesky::new(m).ok_or_else(not_pd)?;
    let x = chol.solve(&nalgebra::DVector::from_column_slice(b));
    if x.iter().all(|v| v.is_finite()) {
        Ok(x.iter().copied().collect())
    } else {
        Err(not_pd())
    }
}

// ---------------------------------------------------------------------------------------
// Gradient law with momentum (eq. 11-14)
// ---------------------------------------------------------------------------------------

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

/// Tensor-grid view of a network: per-axis coordinates and one width; the neurons are
/// the full grid in axis-0-fastest order.
#[derive(Debug, Clone, PartialEq)]
struct TensorGrid {
    axes: [Vec<f64>; 3],
    width: f64,
}

impl TensorGrid {
    fn from_network(net: &RbfNetwork) -> Option<TensorGrid> {
        let c = net.centres();
        let b = net.widths()[0];
        if net.widths().iter().any(|w| w.to_bits() != b.to_bits()) {
            return None;
        }
        let mut axes: [Vec<f64>; 3] = Default::default();
        for (i, axis) in axes.iter_mut().enumerate() {
            for cj in c {
                if !axis.iter().any(|v: &f64| v.to_bits() == cj[i].to_bits()) {
                    axis.push(cj[i]);
                }
            }
        }
        if axes.iter().any(|a| a.len() > MAX_AXIS) {
            return None;
        }
        let g = TensorGrid { axes, width: b };
        (g.centres() == c).then_some(g)
    }

    fn centres(&self) -> Vec<[f64; 3]> {
        let mut out = Vec::new();
        for &c2 in &self.axes[2] {
            for &c1 in &self.axes[1] {
                for &c0 in &self.axes[0] {
                    out.push([c0, c1, c2]);
                }
            }
        }
        out
    }

    fn params(&self) -> Vec<f64> {
        let mut p: Vec<f64> = self.axes.iter().flatten().copied().collect();
        p.push(self.width);
        p
    }

    fn with_params(&self, p: &[f64]) -> TensorGrid {
        let mut g = self.clone();
        let mut k = 0;
        for axis in g.axes.iter_mut() {
            for v in axis.iter_mut() {
                *v = p[k];
                k += 1;
            }
        }
        g.width = p[k];
        g
    }

    fn apply(&self, net: &mut RbfNetwork) -> Result<(), TrainingError> {
        let n = net.len();
        net.set_centres_and_widths(self.centres(), vec![self.width; n])
            .map_err(TrainingError::Network)
    }

    /// `sum_k e_k dF/dtheta` over `data` (e = target - output) for the tied parameters
    /// (axis coordinates, then the width), at the weights `w`.
    fn loss_gradient(&self, w: &[f64], data: &Dataset) -> Vec<f64> {
        let (n0, n1, n2) = (self.axes[0].len(), self.axes[1].len(), self.axes[2].len());
        let b = self.width;
        let inv2b2 = 1.0 / (2.0 * b * b);
        let inv_b2 = 1.0 / (b * b);
        let mut g = vec![0.0; n0 + n1 + n2 + 1];
        let mut t = [[0.0f64; MAX_AXIS]; 3];
        let mut d = [[0.0f64; MAX_AXIS]; 3];
        for (chi, y) in data.chi.iter().zip(&data.target) {
            for i in 0..3 {
                for (q, &phi) in self.axes[i].iter().enumerate() {
                    let x = chi[i] - phi;
                    d[i][q] = x;
                    t[i][q] = (-(x * x) * inv2b2).exp();
                }
            }
            let mut f = 0.0;
            let mut acc = [[0.0f64; MAX_AXIS]; 3];
            let mut acc_b = 0.0;
            for c in 0..n2 {
                for bb in 0..n1 {
                    let t12 = t[1][bb] * t[2][c];
                    let r12 = d[1][bb] * d[1][bb] + d[2][c] * d[2][c];
                    let row = n0 * (bb + n1 * c);
                    let mut s_row = 0.0;
                    for a in 0..n0 {
                        let wh = w[row + a] * t[0][a] * t12;
                        s_row += wh;
                        acc[0][a] += wh;
                        acc_b += wh * (d[0][a] * d[0][a] + r12);
                    }
                    f += s_row;
                    acc[1][bb] += s_row;
                    acc[2][c] += s_row;
                }
            }
            let e = y - f;
            // dF/dphi = sum over the tied neurons of w h (chi - phi)/b^2 (eq. 12);
            // dF/db = sum_j w_j h_j ||chi - phi_j||^2 / b^3 (eq. 13).
            let mut q = 0;
            for i in 0..3 {
                for a in 0..self.axes[i].len() {
                    g[q] += e * acc[i][a] * d[i][a] * inv_b2;
                    q += 1;
                }
            }
            g[q] += e * acc_b * inv_b2 / b;
        }
        g
    }
}

/// Largest number of centres per axis the grid refinement handles.
const MAX_AXIS: usize = 16;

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

// ---------------------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------------------

/// Why a bench run or a training step failed.
#[derive(Debug, Clone, PartialEq)]
pub enum TrainingError {
    /// A bad setting: names it and says why.
    Config { field: String, problem: String },
    /// A computation produced a non-finite or impossible value.
    NonFinite(String),
    /// The network refused parameters.
    Network(RbfError),
}

impl fmt::Display for TrainingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TrainingError::Config { field, problem } => write!(f, "`{field}`: {problem}"),
            TrainingError::NonFinite(m) => f.write_str(m),
            TrainingError::Network(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for TrainingError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_a_small_system() {
        // [[4, 2], [2, 3]] x = [2, 1] -> x = [0.5, 0].
        let a = vec![4.0, 2.0, 0.0, 3.0];
        let x = cholesky_solve(&a, &[2.0, 1.0], 2).unwrap();
        assert!((x[0] - 0.5).abs() < 1e-15 && x[1].abs() < 1e-15, "{x:?}");
        let bad = vec![1.0, 2.0, 0.0, 1.0];
        assert!(cholesky_solve(&bad, &[1.0, 1.0], 2).is_err());
    }

    #[test]
    fn tensor_normal_equations_match_the_dense_ones() {
        let net = RbfNetwork::default_grid();
        let mut data = Dataset {
            chi: Vec::new(),
            target: Vec::new(),
            current: Vec::new(),
        };
        let mut rng = SplitMix64::new(3);
        let mut uniform = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        for k in 0..300 {
            let i = [0.0, 1.5, 3.0][k % 3];
            let chi = net.scale(0.09 * uniform() - 0.025, 1.2 * uniform() - 0.6, i);
            data.chi.push(chi);
            data.target.push(100.0 * uniform() - 50.0);
            data.current.push(i);
        }
        let g = TensorGrid::from_network(&net).unwrap();
        let (gt, rt) = normal_equations_tensor(&g, &data).unwrap();
        let (gd, rd) = normal_equations_dense(&net, &data);
        let n = net.len();
        for j in 0..n {
            assert!(
                (rt[j] - rd[j]).abs() <= 1e-12 * (1.0 + rd[j].abs()),
                "rhs {j}"
            );
            for k in j..n {
                let (a, b) = (gt[j * n + k], gd[j * n + k]);
                assert!(
                    (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                    "gram {j},{k}: {a} vs {b}"
                );
            }
        }
    }

    #[test]
    fn tensor_grid_round_trips_the_default_grid() {
        let net = RbfNetwork::default_grid();
        let g = TensorGrid::from_network(&net).unwrap();
        assert_eq!(
            [g.axes[0].len(), g.axes[1].len(), g.axes[2].len()],
            [6, 9, 4]
        );
        assert_eq!(g.centres(), net.centres());
    }
}
