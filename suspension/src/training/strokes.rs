//! The bench strokes: the sinusoids of `scenarios.md` section 2 and the wide and random
//! sets that cover the closed loop's deflections, each at a constant coil current.

use crate::plant::SplitMix64;
use std::f64::consts::PI;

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

/// A band-limited random stroke: `x(t) = mid + sum_k a_k sin(2 pi f_k t + phi_k)` with
/// `components` frequencies drawn log-uniformly from `[f_low, f_high]`, uniform phases and
/// `a_k` proportional to `1/f_k` (a flat velocity spectrum), all from `seed` (SplitMix64).
/// The sum is scaled so that its peak `|v|` is `v_peak`, or less where that would take
/// `|x - mid|` beyond `half_range` (peaks read on a 1 kHz grid over the recorded part).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RandomStroke {
    pub seed: u64,
    /// Centre of the motion, m.
    pub mid: f64,
    /// Largest `|x - mid|`, m.
    pub half_range: f64,
    /// Largest `|v|`, m/s.
    pub v_peak: f64,
    /// Band, Hz.
    pub f_low: f64,
    pub f_high: f64,
    pub components: usize,
    /// Length of the stroke, s (the dropped lead included).
    pub duration: f64,
    /// Leading time not recorded (start-up of the hysteresis states and the coil), s.
    pub dropped: f64,
    /// Commanded coil current, A.
    pub current: f64,
}

/// The sum of sinusoids a [`RandomStroke`] stands for, ready to evaluate.
#[derive(Debug, Clone, PartialEq)]
pub struct Multisine {
    pub mid: f64,
    /// `(amplitude m, angular frequency rad/s, phase rad)` per component.
    pub components: Vec<(f64, f64, f64)>,
}

impl Multisine {
    pub fn displacement(&self, t: f64) -> f64 {
        self.mid
            + self
                .components
                .iter()
                .map(|&(a, w, p)| a * (w * t + p).sin())
                .sum::<f64>()
    }
    pub fn velocity(&self, t: f64) -> f64 {
        self.components
            .iter()
            .map(|&(a, w, p)| a * w * (w * t + p).cos())
            .sum()
    }
}

impl RandomStroke {
    /// Grid on which the scaling reads the peaks, Hz.
    pub const PEAK_GRID_HZ: f64 = 1000.0;

    /// The stroke's sum of sinusoids, scaled to its bounds.
    pub fn multisine(&self) -> Multisine {
        let mut rng = SplitMix64::new(self.seed);
        let mut uniform = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let mut components: Vec<(f64, f64, f64)> = (0..self.components)
            .map(|_| {
                let f = self.f_low * (self.f_high / self.f_low).powf(uniform());
                let phase = 2.0 * PI * uniform();
                (1.0 / f, 2.0 * PI * f, phase)
            })
            .collect();
        let raw = Multisine {
            mid: 0.0,
            components: components.clone(),
        };
        // Peaks over the recorded part (after the dropped lead).
        let k0 = (self.dropped * Self::PEAK_GRID_HZ).ceil() as u64;
        let n = (self.duration * Self::PEAK_GRID_HZ).round() as u64;
        let (mut x_max, mut v_max) = (0.0f64, 0.0f64);
        for k in k0..=n {
            let t = k as f64 / Self::PEAK_GRID_HZ;
            x_max = x_max.max(raw.displacement(t).abs());
            v_max = v_max.max(raw.velocity(t).abs());
        }
        let scale = (self.v_peak / v_max).min(self.half_range / x_max);
        for c in &mut components {
            c.0 *= scale;
        }
        Multisine {
            mid: self.mid,
            components,
        }
    }

    /// False for a stroke the bench cannot drive (non-finite or non-positive bounds).
    pub fn is_physical(&self) -> bool {
        let positive = [self.half_range, self.v_peak, self.f_low, self.duration];
        positive.iter().all(|v| v.is_finite() && *v > 0.0)
            && self.f_high.is_finite()
            && self.f_high >= self.f_low
            && self.components > 0
            && self.mid.is_finite()
            && self.dropped.is_finite()
            && (0.0..self.duration).contains(&self.dropped)
            && self.current.is_finite()
            && self.current >= 0.0
    }
}

/// A motion of a stroke set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BenchStroke {
    Sine(Stroke),
    Random(RandomStroke),
}

impl BenchStroke {
    pub fn current(&self) -> f64 {
        match self {
            BenchStroke::Sine(s) => s.current,
            BenchStroke::Random(r) => r.current,
        }
    }
}

impl std::fmt::Display for BenchStroke {
    /// The `# stroke` line of a bench file.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BenchStroke::Sine(s) => write!(
                f,
                "amplitude_m = {}, frequency_hz = {}, mid_m = {}, current_a = {}",
                s.amplitude, s.frequency, s.mid, s.current
            ),
            BenchStroke::Random(r) => write!(
                f,
                "random: seed = {}, mid_m = {}, half_range_m = {}, v_peak_m_s = {}, band_hz = {}..{}, components = {}, duration_s = {}, dropped_s = {}, current_a = {}",
                r.seed, r.mid, r.half_range, r.v_peak, r.f_low, r.f_high, r.components, r.duration, r.dropped, r.current
            ),
        }
    }
}

/// The stroke sets: the two of `scenarios.md` section 2 and two that cover the deflections
/// the closed loop reaches (issue 13: runs under tau3 reach -30 .. +80 mm).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StrokeSet {
    /// Amplitudes 5, 10, 20 mm at 0.5, 1, 2, 4 Hz around 0 and +40 mm, at 0, 1, 2, 3 A
    /// (-20 .. +60 mm).
    Training,
    /// 7.5 and 15 mm at 0.75 and 3 Hz around +20 mm, at 0, 1.5, 3 A.
    HeldOut,
    /// The training amplitudes and frequencies around -10, +25 and +60 mm, at 0, 1, 2, 3 A
    /// (-30 .. +80 mm).
    WideTraining,
    /// Band-limited random strokes (0.3-6 Hz, peak |v| 0.3 m/s, within -30 .. +80 mm),
    /// four seeds at each of 0, 1.5, 3 A, 8 s each with the first second dropped.
    RandomHeldOut,
}

impl StrokeSet {
    pub const ALL: [StrokeSet; 4] = [
        StrokeSet::Training,
        StrokeSet::HeldOut,
        StrokeSet::WideTraining,
        StrokeSet::RandomHeldOut,
    ];

    /// The name used in file names and tables.
    pub fn name(&self) -> &'static str {
        match self {
            StrokeSet::Training => "training",
            StrokeSet::HeldOut => "held_out",
            StrokeSet::WideTraining => "wide_training",
            StrokeSet::RandomHeldOut => "random_held_out",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|set| set.name() == s)
    }

    /// The sets a network is fitted on (sinusoidal strokes).
    pub fn is_training(&self) -> bool {
        matches!(self, StrokeSet::Training | StrokeSet::WideTraining)
    }

    /// The sinusoidal strokes of the set, ordered by current, then mid-position, amplitude,
    /// frequency; `random_held_out` has none (see [`StrokeSet::motions`]).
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
            StrokeSet::WideTraining => (
                &[0.0, 1.0, 2.0, 3.0],
                &[-0.01, 0.025, 0.06],
                &[0.005, 0.01, 0.02],
                &[0.5, 1.0, 2.0, 4.0],
            ),
            StrokeSet::RandomHeldOut => return Vec::new(),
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

    /// The lowest and the highest deflection the set's sinusoidal strokes reach, m
    /// (`mid -+ amplitude`; `(inf, -inf)` for `random_held_out`, which has none).
    pub fn deflection_range(&self) -> (f64, f64) {
        let strokes = self.strokes();
        let lo = strokes
            .iter()
            .map(|s| s.mid - s.amplitude)
            .fold(f64::INFINITY, f64::min);
        let hi = strokes
            .iter()
            .map(|s| s.mid + s.amplitude)
            .fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    }

    /// Every stroke of the set in order (the stroke index of a bench sample).
    pub fn motions(&self) -> Vec<BenchStroke> {
        if *self != StrokeSet::RandomHeldOut {
            return self.strokes().into_iter().map(BenchStroke::Sine).collect();
        }
        let mut out = Vec::new();
        for (c, &current) in [0.0, 1.5, 3.0].iter().enumerate() {
            for k in 0..4u64 {
                out.push(BenchStroke::Random(RandomStroke {
                    seed: 1000 + 10 * c as u64 + k,
                    mid: 0.025,
                    half_range: 0.055,
                    v_peak: 0.3,
                    f_low: 0.3,
                    f_high: 6.0,
                    components: 16,
                    duration: 8.0,
                    dropped: 1.0,
                    current,
                }));
            }
        }
        out
    }
}
