//! Running one FMU for the cross-check: start values, the input table sampled at every
//! communication point and held over the step, every output recorded at every point, and
//! the time spent inside the FMU's own calls. The stepping is `cosim`'s.

use super::files::{InputTable, Table};
use cosim::observer::Observer;
use cosim::signal::CustomSignal;
use cosim::slave::{Causality, Slave, VarType, VariableInfo};
use cosim::system::SignalSpec;
use cosim::{Execution, Fmi2Slave, Value as CosimValue};
use std::cell::RefCell;
use std::path::Path;
use std::rc::Rc;
use std::sync::Arc;
use std::time::Instant;

/// The time grid: `t_k = start + k * step`, `k = 0..=n`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    pub start: f64,
    pub step: f64,
    pub n: u64,
}

impl Grid {
    /// The grid from `start` to `stop`; `stop - start` must be a whole number of steps
    /// (relative tolerance 1e-9).
    pub fn new(start: f64, stop: f64, step: f64) -> Result<Grid, String> {
        if !(start.is_finite() && stop.is_finite() && step.is_finite()) {
            return Err(format!(
                "start {start}, stop {stop} and step {step} must be finite"
            ));
        }
        if step <= 0.0 {
            return Err(format!("step {step} must be > 0"));
        }
        if stop <= start {
            return Err(format!(
                "stop time {stop} must be after the start time {start}"
            ));
        }
        let r = (stop - start) / step;
        let n = r.round();
        if (r - n).abs() > 1e-9 * n.max(1.0) {
            return Err(format!(
                "stop - start = {} s is not a whole number of steps of {step} s",
                stop - start
            ));
        }
        Ok(Grid {
            start,
            step,
            n: n as u64,
        })
    }

    pub fn time(&self, k: u64) -> f64 {
        self.start + k as f64 * self.step
    }

    pub fn stop(&self) -> f64 {
        self.time(self.n)
    }
}

/// Seconds spent in the FMU's own functions.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FmuTimes {
    /// Unpack, load, instantiate.
    pub load: f64,
    /// Start values, setup, initialization mode.
    pub init: f64,
    /// `fmi2DoStep` and the getters/setters of the steps.
    pub steps: f64,
}

impl FmuTimes {
    pub fn total(&self) -> f64 {
        self.load + self.init + self.steps
    }
}

/// What a run produced.
#[derive(Debug)]
pub struct RunResult {
    pub table: Table,
    pub times: FmuTimes,
    /// Why the run stopped before the stop time (the table holds what was reached).
    pub failure: Option<String>,
}

/// A start value's text as the JSON value of its variable's type.
fn parse_value(v: &VariableInfo, text: &str) -> Result<serde_json::Value, String> {
    let bad = |what: &str| format!("start value {}={text}: not {what}", v.name);
    Ok(match v.var_type {
        VarType::Real => {
            let x: f64 = text.parse().map_err(|_| bad("a number"))?;
            serde_json::Number::from_f64(x)
                .ok_or_else(|| bad("a finite number"))?
                .into()
        }
        VarType::Integer => text.parse::<i32>().map_err(|_| bad("an integer"))?.into(),
        VarType::Boolean => match text {
            "true" | "1" => true,
            "false" | "0" => false,
            _ => return Err(bad("true/false")),
        }
        .into(),
        VarType::String => text.into(),
    })
}

/// The recorded outputs of a slave: every output of type Real, Integer or Boolean.
pub fn recorded_outputs(s: &dyn Slave) -> Vec<VariableInfo> {
    s.variables()
        .iter()
        .filter(|v| v.causality == Causality::Output && v.var_type != VarType::String)
        .cloned()
        .collect()
}

/// A loaded FMU; for a pythonfmu FMU also the guard that must be dropped after it.
pub struct LoadedFmu {
    // Field order is drop order: the instance goes first. `run` hands it to the master.
    slave: Option<Fmi2Slave>,
    _python: Option<super::python::PythonFmuGuard>,
}

impl std::ops::Deref for LoadedFmu {
    type Target = Fmi2Slave;
    fn deref(&self) -> &Fmi2Slave {
        self.slave.as_ref().expect("the FMU has not been run yet")
    }
}

/// Loads the FMU at `path` (preparing Python first for a pythonfmu FMU). Returns it and
/// the seconds spent unpacking and instantiating.
pub fn load(path: &Path, instance: &str) -> Result<(LoadedFmu, f64), String> {
    let (info, python) = super::python::prepare(path)?;
    let t0 = Instant::now();
    let slave = Fmi2Slave::load(path, instance)?;
    let seconds = t0.elapsed().as_secs_f64();
    let guard = python.map(|_| {
        super::python::PythonFmuGuard::for_loaded(&slave.unpacked_dir().join(&info.library))
    });
    Ok((
        LoadedFmu {
            slave: Some(slave),
            _python: guard,
        },
        seconds,
    ))
}

/// Collects every row into a [`Table`] (Integer and Boolean outputs as numbers).
struct TableObserver {
    table: Rc<RefCell<Table>>,
}

impl Observer for TableObserver {
    fn step_complete(&mut self, t: f64, row: &[CosimValue]) {
        let values: Vec<f64> = row
            .iter()
            .map(|v| match v {
                CosimValue::Real(x) => *x,
                CosimValue::Integer(i) => *i as f64,
                CosimValue::Boolean(b) => f64::from(u8::from(*b)),
                CosimValue::String(_) => f64::NAN,
            })
            .collect();
        self.table.borrow_mut().push_row(t, &values);
    }
}

/// Runs `fmu` (once: the master takes it) on `grid` through `cosim`: parameters and
/// exact/approx start values before `fmi2SetupExperiment`, input start values and the
/// inputs at the start time in initialization mode, then per step the inputs at `t_k`
/// (after a jump at `t_k`), a step, every output. Errors before the first step are
/// `Err`; a failing step ends the run with `failure` set.
pub fn run(
    fmu: &mut LoadedFmu,
    start_values: &[(String, String)],
    inputs: Option<&InputTable>,
    grid: Grid,
) -> Result<RunResult, String> {
    let slave = fmu.slave.take().ok_or("the FMU has been run already")?;
    let name = slave.instance_name().to_string();
    let who = format!("'{name}' ({})", slave.model_name());
    let mut ex = Execution::new(grid.start, grid.step);
    let mut parameters = Vec::new();
    let mut starts = Vec::new();
    for (var, text) in start_values {
        let v = slave.variable(var).cloned().ok_or_else(|| {
            let near = cosim::slave::nearest_names(
                var,
                slave.variables().iter().map(|v| v.name.as_str()),
                3,
            );
            format!(
                "{who} has no variable '{var}' (nearest: {})",
                near.join(", ")
            )
        })?;
        let value = parse_value(&v, text)?;
        if v.causality == Causality::Parameter && v.settable_before_init() {
            parameters.push((v.name, value));
        } else if v.causality == Causality::Input || v.settable_before_init() {
            starts.push((v.name, value));
        } else {
            return Err(format!(
                "{who}: '{var}' ({}, initial {}) cannot be given a start value",
                v.causality,
                v.initial.map_or("none".to_string(), |i| i.to_string())
            ));
        }
    }
    let mut columns = Vec::new();
    if let Some(inp) = inputs {
        for (j, n) in inp.table.names.iter().enumerate() {
            slave
                .variable(n)
                .filter(|v| v.causality == Causality::Input && v.var_type == VarType::Real)
                .ok_or_else(|| {
                    format!("{who} has no Real input '{n}' (a column of the input file)")
                })?;
            columns.push((j, n.clone()));
        }
    }
    let outputs = recorded_outputs(&slave);
    let table = Rc::new(RefCell::new(Table::new(
        outputs.iter().map(|v| v.name.clone()).collect(),
    )));
    let i = ex.add_slave(slave);
    for (var, value) in parameters {
        ex.set_parameter(i, &var, value);
    }
    for (var, value) in starts {
        ex.set_start(i, &var, value);
    }
    if let Some(inp) = inputs {
        let shared = Arc::new(inp.clone());
        for (j, n) in columns {
            let table = Arc::clone(&shared);
            // FMPy's rule: the value before a jump in initialization, after it when stepping.
            let sample =
                move |t: f64, initialization: bool| table.sample_column(t, !initialization, j);
            ex.add_signal(SignalSpec {
                to: format!("{name}.{n}"),
                custom: Some(CustomSignal(Arc::new(sample))),
                ..SignalSpec::default()
            });
        }
    }
    ex.record(
        outputs
            .iter()
            .map(|v| format!("{name}.{}", v.name))
            .collect(),
    );
    ex.add_observer(TableObserver {
        table: Rc::clone(&table),
    });
    let done = ex
        .simulate_until(grid.stop())
        .map_err(|e| format!("{who}: {e}"))?;
    let times = FmuTimes {
        load: 0.0,
        init: done.init_seconds,
        steps: done.wall_seconds,
    };
    let failure = match done.failure {
        None => None,
        Some(e) if !done.initialized => return Err(format!("{who}: {e}")),
        Some(e) => Some(format!(
            "step from t = {} s: {e}",
            grid.time(done.steps_done)
        )),
    };
    let table = Rc::try_unwrap(table)
        .map(RefCell::into_inner)
        .unwrap_or_else(|rc| rc.borrow().clone());
    Ok(RunResult {
        table,
        times,
        failure,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_counts_whole_steps_only() {
        let g = Grid::new(0.0, 20.0, 1e-3).unwrap();
        assert_eq!(g.n, 20000);
        assert_eq!(g.time(0), 0.0);
        assert_eq!(g.stop(), 20.0);
        assert!(Grid::new(0.0, 1.0005, 1e-3).is_err());
        assert!(Grid::new(1.0, 1.0, 1e-3).is_err());
        assert!(Grid::new(0.0, 1.0, -1e-3).is_err());
    }
}
