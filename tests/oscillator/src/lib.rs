//! Test FMU for the export layer: a mass-spring-damper `m x'' + c x' + k x = F` with a
//! known exact solution (the step is the exact transition of the linear system under a
//! zero-order-hold input), so the layer is tested without any of the project's physics.
//!
//! Two test hooks are parameters: `x_limit` makes a step return fmi2Discard, and
//! `panic_in_step` makes the model panic inside fmi2DoStep (the layer must catch it).

use fmi2_export::*;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Oscillator {
    pub mass: f64,
    pub stiffness: f64,
    pub damping: f64,
    pub x0: f64,
    pub v0: f64,
    pub x_limit: f64,
    pub panic_in_step: bool,
    pub label: String,
    pub force: f64,
    pub x: f64,
    pub v: f64,
    pub steps: i32,
    /// Transition of (x - F/k, v) over the last step size, cached by its bits.
    transition: Option<(u64, [f64; 4])>,
}

impl Default for Oscillator {
    fn default() -> Self {
        let k = (2.0 * std::f64::consts::PI).powi(2);
        Oscillator {
            mass: 1.0,
            stiffness: k,
            damping: 0.4,
            x0: 1.0,
            v0: 0.0,
            x_limit: 1e3,
            panic_in_step: false,
            label: "oscillator".into(),
            force: 0.0,
            x: 1.0,
            v: 0.0,
            steps: 0,
            transition: None,
        }
    }
}

impl Oscillator {
    /// Exact solution from (x0, v0) at time t with a constant force: the reference
    /// a test compares the stepped trajectory with.
    pub fn exact(&self, t: f64) -> (f64, f64) {
        let phi = self.transition_matrix(t);
        let xe = self.force / self.stiffness;
        let y = self.x0 - xe;
        (
            xe + phi[0] * y + phi[1] * self.v0,
            phi[2] * y + phi[3] * self.v0,
        )
    }

    fn transition_matrix(&self, h: f64) -> [f64; 4] {
        let w0 = (self.stiffness / self.mass).sqrt();
        let sigma = self.damping / (2.0 * self.mass);
        let wd = (w0 * w0 - sigma * sigma).sqrt();
        let (s, c) = (wd * h).sin_cos();
        let e = (-sigma * h).exp();
        [
            e * (c + sigma / wd * s),
            e * s / wd,
            -e * w0 * w0 / wd * s,
            e * (c - sigma / wd * s),
        ]
    }

    pub fn acceleration(&self) -> f64 {
        (self.force - self.damping * self.v - self.stiffness * self.x) / self.mass
    }
}

fn positive(name: &str, x: &mut f64) -> SetOutcome {
    if *x > 0.0 {
        SetOutcome::Accepted
    } else {
        SetOutcome::refused(format!("{name} must be positive"))
    }
}

fn not_negative(name: &str, x: &mut f64) -> SetOutcome {
    if *x >= 0.0 {
        SetOutcome::Accepted
    } else {
        SetOutcome::refused(format!("{name} must not be negative"))
    }
}

impl Model for Oscillator {
    const INFO: ModelInfo = ModelInfo::new(
        "oscillator",
        "{8c4e810f-3df3-4a00-8276-176fa3c9f000}",
        "Damped oscillator m x'' + c x' + k x = F with an exact step; tests the FMI export layer",
    )
    .author("mrd-aas project")
    .version(env!("CARGO_PKG_VERSION"))
    .experiment(0.0, 10.0, 1e-3);

    fn variables() -> Vec<Variable<Self>> {
        variables![Oscillator;
            [parameter Real "m" in "kg", "Mass", mass, check = positive],
            [parameter Real "k" in "N/m", "Spring stiffness", stiffness, check = positive],
            [parameter Real "c" in "N.s/m", "Damping coefficient (underdamped only: c^2 < 4 k m)",
                damping, check = not_negative],
            [parameter Real "x0" in "m", "Initial position", x0],
            [parameter Real "v0" in "m/s", "Initial velocity", v0],
            [tunable Real "x_limit" in "m",
                "Test hook: a step that would end with |x| > x_limit returns fmi2Discard",
                x_limit, check = positive],
            [tunable Boolean "panic_in_step",
                "Test hook: panic inside fmi2DoStep (the layer must catch it)", panic_in_step],
            [parameter String "label", "Free text, to test string variables", label],
            [input Real "F" in "N", "External force, held over each step", force],
            [output Real "x" in "m", "Position", |s| s.x],
            [output Real "v" in "m/s", "Velocity", |s| s.v],
            [output Real "a" in "m/s2",
                "Acceleration at the current state and input (direct feedthrough of F)",
                |s| s.acceleration(), depends ["F"]],
            [output Integer "steps", "Number of completed steps", |s| s.steps],
        ]
    }

    fn new_default() -> Self {
        Self::default()
    }

    fn exit_initialization(&mut self, _start: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        if self.damping * self.damping >= 4.0 * self.stiffness * self.mass {
            return Err(ModelError::new(format!(
                "c = {} is not underdamped for k = {} and m = {} (c^2 must be < 4 k m)",
                self.damping, self.stiffness, self.mass
            )));
        }
        self.x = self.x0;
        self.v = self.v0;
        self.steps = 0;
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, _log: &mut dyn Log) -> StepOutcome {
        if self.panic_in_step {
            panic!("panic_in_step is set (test hook) at t = {t}");
        }
        let phi = match self.transition {
            Some((bits, phi)) if bits == h.to_bits() => phi,
            _ => {
                let phi = self.transition_matrix(h);
                self.transition = Some((h.to_bits(), phi));
                phi
            }
        };
        let xe = self.force / self.stiffness;
        let y = self.x - xe;
        let x = xe + phi[0] * y + phi[1] * self.v;
        let v = phi[2] * y + phi[3] * self.v;
        if x.abs() > self.x_limit {
            return StepOutcome::Discard {
                message: format!("|x| = {} would exceed x_limit = {}", x.abs(), self.x_limit),
                last_successful_time: t,
            };
        }
        self.x = x;
        self.v = v;
        self.steps += 1;
        StepOutcome::Ok
    }
}

#[cfg(feature = "export")]
export_fmi2!(Oscillator);
