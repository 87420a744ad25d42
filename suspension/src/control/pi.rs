//! The simplest industrial baseline: PI on `e1` with a dead band, its output a signed duty
//! (positive inflates, negative deflates). Inside the dead band both valves stay shut and
//! the integral is held, so the valves do not buzz around the setpoint.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PiGains {
    /// Duty per metre of height error, 1/m.
    pub kp: f64,
    /// Duty per metre-second of integrated error, 1/(m s).
    pub ki: f64,
    /// Half-width of the dead band on `|e1|`, m.
    pub dead_band: f64,
    /// Hold the integral while the duty is clipped at 1.
    pub anti_windup: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PiState {
    /// Integral of `e1` outside the dead band, m s.
    pub integral: f64,
}

/// Duties of one PI step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PiCommand {
    pub inflate: f64,
    pub deflate: f64,
    pub saturated: bool,
    pub in_dead_band: bool,
}

impl PiState {
    /// Duties from the error `e1 = x1 - x_d` at the sample, then the integral advanced by `h`.
    pub fn step(&mut self, g: &PiGains, e1: f64, h: f64) -> PiCommand {
        if e1.abs() <= g.dead_band {
            return PiCommand {
                in_dead_band: true,
                ..PiCommand::default()
            };
        }
        // Height too low (e1 < 0) asks for air.
        let demand = -(g.kp * e1 + g.ki * self.integral);
        let saturated = demand.abs() > 1.0;
        let duty = demand.abs().min(1.0);
        if !(g.anti_windup && saturated) {
            self.integral += h * e1;
        }
        PiCommand {
            inflate: if demand > 0.0 { duty } else { 0.0 },
            deflate: if demand < 0.0 { duty } else { 0.0 },
            saturated,
            in_dead_band: false,
        }
    }
}
