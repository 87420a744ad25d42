//! The damper test bench: a displacement actuator drives one of the plant's damper models
//! along a stroke at a constant coil current, and the load cell reads the force.

use super::{BenchStroke, RandomStroke, Stroke, StrokeSet, TrainingError};
use crate::control::ControllerParams;
use crate::plant::damper::Damper;
use crate::plant::{DamperModel, PlantParams};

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

/// `cfg` valid and stroke `index` (a `kind`) physical, or the error that says which not.
fn check_stroke(
    cfg: &BenchConfig,
    physical: bool,
    index: usize,
    kind: &str,
    stroke: &impl std::fmt::Debug,
) -> Result<(), TrainingError> {
    cfg.validate()?;
    if physical {
        Ok(())
    } else {
        Err(TrainingError::Config {
            field: format!("stroke {index}"),
            problem: format!("non-physical {kind} {stroke:?}"),
        })
    }
}

/// The recorded sample numbers of a run `total` samples long whose first `dropped` are
/// left out (fractions: the first whole sample after them, the nearest to the end).
fn kept_samples(dropped: f64, total: f64) -> std::ops::RangeInclusive<u64> {
    dropped.ceil() as u64..=total.round() as u64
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
    let physical = stroke.frequency.is_finite()
        && stroke.frequency > 0.0
        && stroke.amplitude.is_finite()
        && stroke.mid.is_finite()
        && stroke.current.is_finite()
        && stroke.current >= 0.0;
    check_stroke(cfg, physical, index, "stroke", stroke)?;
    let per_cycle = cfg.sample_rate / stroke.frequency;
    let dropped = cfg.dropped_cycles as f64 * per_cycle;
    let kept = kept_samples(dropped, cfg.cycles as f64 * per_cycle);
    let motion = |t: f64| (stroke.displacement(t), stroke.velocity(t));
    drive(damper, motion, stroke.current, kept, index, cfg)
}

/// Drives `damper` along a band-limited random stroke (see [`RandomStroke`]); the first
/// `dropped` seconds are not recorded.
pub fn run_random_stroke(
    damper: &Damper,
    stroke: &RandomStroke,
    index: usize,
    cfg: &BenchConfig,
) -> Result<Vec<BenchSample>, TrainingError> {
    check_stroke(cfg, stroke.is_physical(), index, "random stroke", stroke)?;
    let fs = cfg.sample_rate;
    let kept = kept_samples(stroke.dropped * fs, stroke.duration * fs);
    let m = stroke.multisine();
    let motion = |t: f64| (m.displacement(t), m.velocity(t));
    drive(damper, motion, stroke.current, kept, index, cfg)
}

/// Drives `damper` along one stroke of either kind.
pub fn run_bench_stroke(
    damper: &Damper,
    stroke: &BenchStroke,
    index: usize,
    cfg: &BenchConfig,
) -> Result<Vec<BenchSample>, TrainingError> {
    match stroke {
        BenchStroke::Sine(s) => run_stroke(damper, s, index, cfg),
        BenchStroke::Random(r) => run_random_stroke(damper, r, index, cfg),
    }
}

/// The sample loop of the bench: `motion(t) = (x, v)` imposed, samples `k / sample_rate`
/// for `k` in `samples` recorded (counting from 0 at the start of the stroke).
fn drive(
    damper: &Damper,
    motion: impl Fn(f64) -> (f64, f64),
    i_cmd: f64,
    samples: std::ops::RangeInclusive<u64>,
    index: usize,
    cfg: &BenchConfig,
) -> Result<Vec<BenchSample>, TrainingError> {
    let (first_kept, total) = (*samples.start(), *samples.end());
    let fs = cfg.sample_rate;
    let n = cfg.substeps as u64;
    let fine_rate = fs * n as f64;
    let h = 1.0 / fine_rate;
    let tanh = damper.tanh;

    let rate = |t: f64, s: [f64; 2]| {
        let (x, v) = motion(t);
        let r = damper.rates(x, v, s[0], s[1], i_cmd);
        [r.dzeta, r.di_eff]
    };
    let mut state = [0.0, cfg.coil_start];
    let mut out = Vec::with_capacity((total - first_kept.min(total)) as usize + 1);
    for k in 0..=total {
        let t = k as f64 / fs;
        if k >= first_kept {
            let (x, v) = motion(t);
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
    let strokes = set.motions();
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
                        .map(|i| (i, run_bench_stroke(damper, &strokes[i], i, cfg)))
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
