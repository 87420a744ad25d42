//! The closed-loop check of `harness train --closed-loop`: `suspension`'s plant and
//! controller as in-process slaves of a `cosim` execution (no FMUs), the Table 3 setpoint,
//! network off and on.

use crate::inprocess::{InProcessModel, InProcessSlave};
use cosim::observer::{Observer, RunInfo};
use cosim::system::SignalSpec;
use cosim::{Execution, Scheme, Value};
use std::cell::RefCell;
use std::fmt::Write as _;
use std::rc::Rc;
use suspension::control::{Controller, ControllerInputs, ControllerParams};
use suspension::plant::{DamperModel, Plant, PlantInputs, PlantParams, RoadClass};
use suspension::rbf::RbfNetwork;

/// Settings of the closed-loop check.
#[derive(Debug, Clone)]
pub struct ClosedLoopConfig {
    pub network: Option<RbfNetwork>,
    /// Online weight adaptation (eq. 29) when a network is given.
    pub adaptation: bool,
    pub mass: f64,
    /// Communication step, s.
    pub step: f64,
    pub steps: u64,
    /// Pressure disturbance d_n of scenarios.md (0.018 cos(0.01 t) bar/s) on or off.
    pub disturbance: bool,
}

impl Default for ClosedLoopConfig {
    fn default() -> Self {
        ClosedLoopConfig {
            network: None,
            adaptation: true,
            mass: 300.0,
            step: 1e-3,
            steps: 20_000,
            disturbance: false,
        }
    }
}

/// Figures of one Table 3 window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedLoopWindow {
    pub from: f64,
    pub to: f64,
    /// RMSE of `z_s - x_d` (shaped reference), mm.
    pub rmse_mm: f64,
    /// `m_s_hat - m_s` at the window's last sample, kg.
    pub mass_error_end: f64,
    /// Largest `|m_s_hat - m_s|` in the window, kg.
    pub mass_error_max: f64,
}

/// The Table 3 windows.
pub const TABLE3_WINDOWS: [(f64, f64); 5] = [
    (0.0, 5.0),
    (5.0, 10.0),
    (10.0, 13.0),
    (13.0, 15.0),
    (15.0, 20.0),
];

/// The plant: built at initialization from the inputs it was given.
struct PlantModel {
    params: PlantParams,
    initial: PlantInputs,
    plant: Option<Plant>,
}

impl InProcessModel for PlantModel {
    const MODEL_NAME: &'static str = "suspension::Plant";
    const INPUTS: &'static [&'static str] = &[
        "m_s",
        "duty_inflate",
        "duty_deflate",
        "damper_current",
        "d_n",
    ];
    const OUTPUTS: &'static [&'static str] = &["delta", "delta_dot", "p", "z_s"];

    fn start(&mut self, start_time: f64, stop_time: Option<f64>) -> Result<(), String> {
        let p = Plant::new(self.params.clone(), &self.initial, start_time, stop_time);
        self.plant = Some(p.map_err(|e| e.to_string())?);
        Ok(())
    }

    fn step(&mut self, t: f64, h: f64, u: &[f64]) -> Result<(), String> {
        let inputs = PlantInputs {
            m_s: u[0],
            duty_inflate: u[1],
            duty_deflate: u[2],
            damper_current: u[3],
            d_n: u[4],
            ..self.initial
        };
        let plant = self.plant.as_mut().ok_or("stepped before initialization")?;
        // Warnings (clamped inputs) are the FMU's business; the check ignores them as before.
        plant
            .step(t, h, &inputs)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }

    fn outputs(&self, out: &mut [f64]) {
        if let Some(p) = &self.plant {
            let y = p.outputs();
            out.copy_from_slice(&[y.delta, y.delta_dot, y.p_bar, y.z_s]);
        }
    }
}

struct ControllerModel(Controller);

impl InProcessModel for ControllerModel {
    const MODEL_NAME: &'static str = "suspension::Controller";
    const INPUTS: &'static [&'static str] = &["x1", "x2", "x3", "height_setpoint"];
    const OUTPUTS: &'static [&'static str] = &[
        "duty_inflate",
        "duty_deflate",
        "damper_current",
        "x_d",
        "m_s_hat",
    ];

    fn step(&mut self, _t: f64, h: f64, u: &[f64]) -> Result<(), String> {
        let inputs = ControllerInputs {
            x1: u[0],
            x2: u[1],
            x3: u[2],
            height_setpoint: u[3],
            ..ControllerInputs::default()
        };
        self.0.step(&inputs, h).map_err(|e| e.to_string())
    }

    fn outputs(&self, out: &mut [f64]) {
        let c = self.0.outputs();
        out.copy_from_slice(&[
            c.duty_inflate,
            c.duty_deflate,
            c.damper_current,
            c.x_d,
            c.m_s_hat,
        ]);
    }
}

/// Per sample `(t_k, z_s(t_k) - x_d, m_s_hat - m_s)` with the controller's outputs of the
/// step from `t_k` (in the next row: Gauss-Seidel steps the controller first).
struct TrackingLog {
    mass: f64,
    columns: [usize; 3],
    previous: Option<(f64, f64)>,
    log: Rc<RefCell<Vec<(f64, f64, f64)>>>,
}

impl Observer for TrackingLog {
    fn simulation_started(&mut self, run: &RunInfo) -> Result<(), String> {
        for (slot, r) in ["plant.z_s", "controller.x_d", "controller.m_s_hat"]
            .iter()
            .enumerate()
        {
            self.columns[slot] = run
                .columns
                .iter()
                .position(|c| &c.reference() == r)
                .ok_or(format!("{r} is not recorded"))?;
        }
        Ok(())
    }

    fn step_complete(&mut self, t: f64, row: &[Value]) {
        let real = |i: usize| match row[i] {
            Value::Real(x) => x,
            _ => f64::NAN,
        };
        let [z_s, x_d, m_hat] = self.columns.map(real);
        if let Some((t_prev, z_prev)) = self.previous {
            self.log
                .borrow_mut()
                .push((t_prev, z_prev - x_d, m_hat - self.mass));
        }
        self.previous = Some((t, z_s));
    }
}

/// Plant and controller from `suspension` as in-process slaves, ride-height connection
/// (plant `delta -> x1`, `delta_dot -> x2`, `p -> x3`), Gauss-Seidel with the controller
/// stepped first, flat road, no delay (`tau_k = 0`), the Table 3 setpoint (0, +50 mm
/// from 5 s, 0 from 13 s).
pub fn closed_loop(cfg: &ClosedLoopConfig) -> Result<Vec<ClosedLoopWindow>, String> {
    let params = PlantParams {
        road_class: RoadClass::Flat,
        damper_model: DamperModel::SmoothHysteretic,
        ..PlantParams::default()
    };
    let initial = PlantInputs {
        m_s: cfg.mass,
        ..PlantInputs::default()
    };
    let cp = ControllerParams {
        tau_k: 0.0,
        adaptation: cfg.adaptation,
        ..ControllerParams::default()
    };
    let ctrl = Controller::new(cp, cfg.network.clone()).map_err(|e| e.to_string())?;
    let plant_inputs = [
        initial.m_s,
        initial.duty_inflate,
        initial.duty_deflate,
        initial.damper_current,
        initial.d_n,
    ];
    let mut ex = Execution::new(0.0, cfg.step);
    ex.add_slave(InProcessSlave::new(
        "plant",
        PlantModel {
            params,
            initial,
            plant: None,
        },
        &plant_inputs,
    ));
    ex.add_slave(InProcessSlave::new(
        "controller",
        ControllerModel(ctrl),
        &[0.0; 4],
    ));
    ex.set_coupling(
        Scheme::GaussSeidel,
        Some(vec!["controller".into(), "plant".into()]),
    );
    for (from, to) in [
        ("plant.delta", "controller.x1"),
        ("plant.delta_dot", "controller.x2"),
        ("plant.p", "controller.x3"),
        ("controller.duty_inflate", "plant.duty_inflate"),
        ("controller.duty_deflate", "plant.duty_deflate"),
        ("controller.damper_current", "plant.damper_current"),
    ] {
        ex.connect(from, to, None);
    }
    let signal = |to: &str| SignalSpec {
        to: to.into(),
        ..SignalSpec::default()
    };
    ex.add_signal(SignalSpec {
        table: Some(vec![[0.0, 0.0], [5.0, 0.05], [13.0, 0.0]]),
        interpolation: Some("step".into()),
        ..signal("controller.height_setpoint")
    });
    ex.add_signal(SignalSpec {
        value: Some(cfg.mass),
        ..signal("plant.m_s")
    });
    if cfg.disturbance {
        ex.add_signal(SignalSpec {
            expr: Some("0.018*math::cos(0.01*t)".into()),
            ..signal("plant.d_n")
        });
    }
    ex.record(vec![
        "plant.z_s".into(),
        "controller.x_d".into(),
        "controller.m_s_hat".into(),
    ]);
    let log = Rc::new(RefCell::new(Vec::with_capacity(cfg.steps as usize + 1)));
    ex.add_observer(TrackingLog {
        mass: cfg.mass,
        columns: [0; 3],
        previous: None,
        log: Rc::clone(&log),
    });
    let done = ex
        .simulate_until(cfg.steps as f64 * cfg.step)
        .map_err(|e| e.to_string())?;
    if let Some(e) = done.failure {
        return Err(e.to_string());
    }
    let log = log.borrow();
    Ok(TABLE3_WINDOWS
        .iter()
        .map(|&(from, to)| {
            let w: Vec<&(f64, f64, f64)> = log
                .iter()
                .filter(|s| s.0 >= from - 1e-9 && s.0 < to - 1e-9)
                .collect();
            let n = w.len().max(1) as f64;
            ClosedLoopWindow {
                from,
                to,
                rmse_mm: 1e3 * (w.iter().map(|s| s.1 * s.1).sum::<f64>() / n).sqrt(),
                mass_error_end: w.last().map_or(f64::NAN, |s| s.2),
                mass_error_max: w.iter().fold(0.0f64, |a, s| a.max(s.2.abs())),
            }
        })
        .collect())
}

/// Network off, trained network with and without online adaptation.
pub fn closed_loop_comparison(
    net: &RbfNetwork,
) -> Result<Vec<(String, Vec<ClosedLoopWindow>)>, String> {
    let variants = [
        ("network off", None, true),
        (
            "trained network, adaptation on (gamma_w default)",
            Some(net.clone()),
            true,
        ),
        ("trained network, adaptation off", Some(net.clone()), false),
    ];
    variants
        .into_iter()
        .map(|(name, network, adaptation)| {
            closed_loop(&ClosedLoopConfig {
                network,
                adaptation,
                ..ClosedLoopConfig::default()
            })
            .map(|w| (name.to_string(), w))
        })
        .collect()
}

pub fn closed_loop_markdown(rows: &[(String, Vec<ClosedLoopWindow>)]) -> String {
    let mut s = String::from(
        "Closed loop without FMUs: smooth_hysteretic plant, flat road, no delay (tau_k = 0), 300 kg, \
         Table 3 setpoint (0 / +50 mm at 5 s / 0 at 13 s), ride-height connection, 1 ms, controller first.\n\n\
         | variant | window (s) | RMSE z_s - x_d (mm) | mass error at end (kg) | max abs mass error (kg) |\n|---|---|---|---|---|\n",
    );
    for (name, windows) in rows {
        for w in windows {
            let _ = writeln!(
                s,
                "| {name} | {}-{} | {:.4} | {:+.3} | {:.3} |",
                w.from, w.to, w.rmse_mm, w.mass_error_end, w.mass_error_max
            );
        }
    }
    s
}
