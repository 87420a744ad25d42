//! The bench strokes of `scenarios.md` section 2: sinusoids at a constant coil current.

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
