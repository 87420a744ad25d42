//! Shared by the controller tests: the controller's own model as a plant ("matched
//! model"), written here from the equations of controller.md section 3, not from the
//! controller's code.
#![allow(dead_code)]

use suspension::control::{Controller, ControllerInputs, ControllerOutputs, ControllerParams};

/// How the plant's air spring receives the command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Actuator {
    /// The valve term of the plant's pressure equation is exactly the commanded `u`.
    IdealU,
    /// The duties through the controller's own valve model (orifice law at the plant's
    /// pressure, reservoir and nominal temperatures): equals `u` below saturation.
    Duties,
}

/// Body mass on the tanh damper (at `(x1, x2)`) and the adiabatic air spring. State
/// `[x1 (m), x2 (m/s), x3 (bar)]`.
#[derive(Debug, Clone)]
pub struct MatchedPlant {
    pub p: ControllerParams,
    pub mass: f64,
    pub x: [f64; 3],
    /// Extra force on the body the controller's model lacks, N, as a function of (x1, x2).
    pub extra_force: fn(f64, f64) -> f64,
    /// Extra force on the body as a function of time, N (a disturbance).
    pub force_of_time: fn(f64) -> f64,
    /// Plant time, s (advanced by [`Self::advance`]).
    pub t: f64,
}

fn no_force(_: f64, _: f64) -> f64 {
    0.0
}

fn no_force_t(_: f64) -> f64 {
    0.0
}

impl MatchedPlant {
    /// At rest at x1 = 0 with the pressure that carries `mass`.
    pub fn at_rest(p: &ControllerParams, mass: f64) -> Self {
        let abar = p.a_as * p.s_p;
        MatchedPlant {
            p: p.clone(),
            mass,
            x: [0.0, 0.0, p.p_atm + mass * p.g / abar],
            extra_force: no_force,
            force_of_time: no_force_t,
            t: 0.0,
        }
    }

    /// Body acceleration at the current state and time, m/s^2 (what an accelerometer on
    /// the body reads, gravity removed).
    pub fn acceleration(&self) -> f64 {
        self.rhs(self.t, &self.x, &|_: &[f64; 3]| 0.0)[1]
    }

    /// The controller's inputs sampled from the plant: `x1..x3`, the setpoint, and `a_s`
    /// from [`Self::acceleration`] with `accelerometer` (else 0.0: an unconnected input).
    pub fn sample(&self, height_setpoint: f64, accelerometer: bool) -> ControllerInputs {
        ControllerInputs {
            x1: self.x[0],
            x2: self.x[1],
            x3: self.x[2],
            height_setpoint,
            a_s: if accelerometer {
                self.acceleration()
            } else {
                0.0
            },
            ..ControllerInputs::default()
        }
    }

    fn rhs(&self, t: f64, x: &[f64; 3], valve_rate: &dyn Fn(&[f64; 3]) -> f64) -> [f64; 3] {
        let p = &self.p;
        let d = &p.damper;
        let i = p.damper_current;
        let (f, alpha, beta, c) = (
            d.f1 * i + d.f2,
            d.a1 * i + d.a2,
            d.b1 * i + d.b2,
            d.c1 * i + d.c2,
        );
        let s = if p.sign_width > 0.0 {
            (x[0] / p.sign_width).tanh()
        } else {
            x[0].signum() * (x[0] != 0.0) as i32 as f64
        };
        let f_d = f * (alpha * x[1] + beta * s).tanh() + c * x[1];
        let f_as = p.a_as * p.s_p * (x[2] - p.p_atm);
        let acc = (f_as - f_d - (self.extra_force)(x[0], x[1]) - (self.force_of_time)(t))
            / self.mass
            - p.g;
        let v = p.a_as * (p.h0 + x[0]);
        let x3_dot = -p.gas.gamma * p.a_as * x[1] * x[2] / v + valve_rate(x);
        [x[1], acc, x3_dot]
    }

    /// Advances by `h` in `n` RK4 substeps with the controller's outputs held.
    pub fn advance(&mut self, out: &ControllerOutputs, actuator: Actuator, h: f64, n: usize) {
        let p = self.p.clone();
        let u = out.u;
        let (di, dd) = (out.duty_inflate, out.duty_deflate);
        let rate = move |x: &[f64; 3]| -> f64 {
            match actuator {
                Actuator::IdealU => u,
                Actuator::Duties => {
                    // Orifice law via the shared primitive (plant.md section 5).
                    let gas = p.gas;
                    let m_in = di
                        * p.orifice.mass_flow(
                            &gas,
                            p.p_reservoir * p.s_p,
                            p.t_supply,
                            x[2] * p.s_p,
                        );
                    let m_out = dd
                        * p.orifice
                            .mass_flow(&gas, x[2] * p.s_p, p.t_nominal, p.p_atm * p.s_p);
                    let v = p.a_as * (p.h0 + x[0]);
                    gas.gamma * gas.r * (p.t_supply * m_in - p.t_nominal * m_out) / (p.s_p * v)
                }
            }
        };
        let dt = h / n as f64;
        for _ in 0..n {
            let x = self.x;
            let add = |a: &[f64; 3], k: &[f64; 3], s: f64| {
                [a[0] + s * k[0], a[1] + s * k[1], a[2] + s * k[2]]
            };
            let t = self.t;
            let k1 = self.rhs(t, &x, &rate);
            let k2 = self.rhs(t + dt / 2.0, &add(&x, &k1, dt / 2.0), &rate);
            let k3 = self.rhs(t + dt / 2.0, &add(&x, &k2, dt / 2.0), &rate);
            let k4 = self.rhs(t + dt, &add(&x, &k3, dt), &rate);
            for j in 0..3 {
                self.x[j] = x[j] + dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
            self.t += dt;
        }
    }
}

/// One logged sample: time at the start of the step, the plant's state there and the
/// controller's outputs for the step.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    pub t: f64,
    pub x: [f64; 3],
    pub out: ControllerOutputs,
}

/// Closed loop with the controller first (no extra lag): at t_k the controller samples the
/// plant, its duties drive the plant over [t_k, t_k + h].
pub fn run_closed_loop(
    ctrl: &mut Controller,
    plant: &mut MatchedPlant,
    actuator: Actuator,
    setpoint: impl Fn(f64) -> f64,
    h: f64,
    steps: usize,
) -> Vec<Sample> {
    let mut log = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = k as f64 * h;
        let inputs = ControllerInputs {
            x1: plant.x[0],
            x2: plant.x[1],
            x3: plant.x[2],
            height_setpoint: setpoint(t),
            ..ControllerInputs::default()
        };
        ctrl.step(&inputs, h).expect("controller step");
        let out = *ctrl.outputs();
        log.push(Sample { t, x: plant.x, out });
        plant.advance(&out, actuator, h, 4);
    }
    log
}

/// Largest |x1| (the height's excursion from the design position) before time `until`.
pub fn max_abs_x1_before(log: &[Sample], until: f64) -> f64 {
    log.iter()
        .filter(|s| s.t < until)
        .map(|s| s.x[0].abs())
        .fold(0.0, f64::max)
}

/// Largest |e1| (plant height minus the controller's x_d) from time `from` on.
pub fn max_abs_e1_from(log: &[Sample], from: f64) -> f64 {
    log.iter()
        .filter(|s| s.t >= from - 1e-9)
        .map(|s| (s.x[0] - s.out.x_d).abs())
        .fold(0.0, f64::max)
}
