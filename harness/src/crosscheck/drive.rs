//! Running one FMU for the cross-check: start values, the input table sampled at every
//! communication point and held over the step, every output recorded at every point, and
//! the time spent inside the FMU's own calls.

use super::files::{InputTable, Table};
use crate::run::slave::{Causality, Slave, VarType, VariableInfo};
use crate::run::Fmi2Slave;
use std::path::Path;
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

/// A start value parsed for its variable.
#[derive(Debug, Clone, PartialEq)]
enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

fn parse_value(v: &VariableInfo, text: &str) -> Result<Value, String> {
    let bad = |what: &str| format!("start value {}={text}: not {what}", v.name);
    Ok(match v.var_type {
        VarType::Real => Value::Real(text.parse().map_err(|_| bad("a number"))?),
        VarType::Integer => Value::Integer(text.parse().map_err(|_| bad("an integer"))?),
        VarType::Boolean => Value::Boolean(match text {
            "true" | "1" => true,
            "false" | "0" => false,
            _ => return Err(bad("true/false")),
        }),
        VarType::String => Value::String(text.to_string()),
    })
}

fn set(s: &mut dyn Slave, vr: u32, v: &Value) -> Result<(), String> {
    let r = match v {
        Value::Real(x) => s.set_real(&[vr], &[*x]),
        Value::Integer(x) => s.set_integer(&[vr], &[*x]),
        Value::Boolean(x) => s.set_boolean(&[vr], &[*x]),
        Value::String(x) => s.set_string(&[vr], std::slice::from_ref(x)),
    };
    r.map_err(|e| e.to_string())
}

/// The recorded outputs of a slave: every output of type Real, Integer or Boolean.
pub fn recorded_outputs(s: &dyn Slave) -> Vec<VariableInfo> {
    s.variables()
        .iter()
        .filter(|v| v.causality == Causality::Output && v.var_type != VarType::String)
        .cloned()
        .collect()
}

struct Reader {
    real: (Vec<u32>, Vec<usize>, Vec<f64>),
    int: (Vec<u32>, Vec<usize>, Vec<i32>),
    boolean: (Vec<u32>, Vec<usize>, Vec<bool>),
    row: Vec<f64>,
}

impl Reader {
    fn new(outputs: &[VariableInfo]) -> Reader {
        let mut r = Reader {
            real: Default::default(),
            int: Default::default(),
            boolean: Default::default(),
            row: vec![0.0; outputs.len()],
        };
        for (j, v) in outputs.iter().enumerate() {
            match v.var_type {
                VarType::Real => {
                    r.real.0.push(v.value_reference);
                    r.real.1.push(j);
                }
                VarType::Integer => {
                    r.int.0.push(v.value_reference);
                    r.int.1.push(j);
                }
                VarType::Boolean => {
                    r.boolean.0.push(v.value_reference);
                    r.boolean.1.push(j);
                }
                VarType::String => {}
            }
        }
        r.real.2 = vec![0.0; r.real.0.len()];
        r.int.2 = vec![0; r.int.0.len()];
        r.boolean.2 = vec![false; r.boolean.0.len()];
        r
    }

    fn read(&mut self, s: &mut dyn Slave) -> Result<&[f64], String> {
        s.get_real(&self.real.0, &mut self.real.2)
            .map_err(|e| e.to_string())?;
        s.get_integer(&self.int.0, &mut self.int.2)
            .map_err(|e| e.to_string())?;
        s.get_boolean(&self.boolean.0, &mut self.boolean.2)
            .map_err(|e| e.to_string())?;
        for (&j, &v) in self.real.1.iter().zip(&self.real.2) {
            self.row[j] = v;
        }
        for (&j, &v) in self.int.1.iter().zip(&self.int.2) {
            self.row[j] = v as f64;
        }
        for (&j, &v) in self.boolean.1.iter().zip(&self.boolean.2) {
            self.row[j] = if v { 1.0 } else { 0.0 };
        }
        Ok(&self.row)
    }
}

/// A loaded FMU; for a pythonfmu FMU also the guard that must be dropped after it.
pub struct LoadedFmu {
    // Field order is drop order: the instance goes first.
    pub slave: Fmi2Slave,
    _python: Option<super::python::PythonFmuGuard>,
}

impl std::ops::Deref for LoadedFmu {
    type Target = Fmi2Slave;
    fn deref(&self) -> &Fmi2Slave {
        &self.slave
    }
}

impl std::ops::DerefMut for LoadedFmu {
    fn deref_mut(&mut self) -> &mut Fmi2Slave {
        &mut self.slave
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
            slave,
            _python: guard,
        },
        seconds,
    ))
}

/// Runs `slave` on `grid`: parameters and exact/approx start values before
/// `fmi2SetupExperiment`, input start values and the inputs at the start time in
/// initialization mode, then per step the inputs at `t_k` (after a jump at `t_k`), a
/// step, every output. Errors before the first step are `Err`; a failing step ends the
/// run with `failure` set.
pub fn run(
    slave: &mut dyn Slave,
    start_values: &[(String, String)],
    inputs: Option<&InputTable>,
    grid: Grid,
) -> Result<RunResult, String> {
    let who = format!("'{}' ({})", slave.instance_name(), slave.model_name());
    let mut before = Vec::new();
    let mut in_init = Vec::new();
    for (name, text) in start_values {
        let v = slave.variable(name).cloned().ok_or_else(|| {
            let near = crate::run::slave::nearest_names(
                name,
                slave.variables().iter().map(|v| v.name.as_str()),
                3,
            );
            format!(
                "{who} has no variable '{name}' (nearest: {})",
                near.join(", ")
            )
        })?;
        let value = parse_value(&v, text)?;
        if v.causality == Causality::Input {
            in_init.push((v.value_reference, value));
        } else if v.settable_before_init() {
            before.push((v.value_reference, value));
        } else {
            return Err(format!(
                "{who}: '{name}' ({}, initial {}) cannot be given a start value",
                v.causality,
                v.initial.map_or("none".to_string(), |i| i.to_string())
            ));
        }
    }
    let mut input_vrs = Vec::new();
    if let Some(inp) = inputs {
        for n in &inp.table.names {
            let v = slave
                .variable(n)
                .filter(|v| v.causality == Causality::Input && v.var_type == VarType::Real)
                .ok_or_else(|| {
                    format!("{who} has no Real input '{n}' (a column of the input file)")
                })?;
            input_vrs.push(v.value_reference);
        }
    }
    let outputs = recorded_outputs(slave);
    let mut reader = Reader::new(&outputs);
    let mut table = Table::new(outputs.iter().map(|v| v.name.clone()).collect());
    let mut times = FmuTimes::default();
    let mut u = Vec::with_capacity(input_vrs.len());

    let t0 = Instant::now();
    let err = |e: crate::run::slave::SlaveError| format!("{who}: {e}");
    for (vr, v) in &before {
        set(slave, *vr, v).map_err(|e| format!("{who}: {e}"))?;
    }
    slave
        .setup_experiment(grid.start, Some(grid.stop()))
        .map_err(err)?;
    slave.enter_initialization_mode().map_err(err)?;
    for (vr, v) in &in_init {
        set(slave, *vr, v).map_err(|e| format!("{who}: {e}"))?;
    }
    if let Some(inp) = inputs {
        inp.sample(grid.start, false, &mut u);
        slave.set_real(&input_vrs, &u).map_err(err)?;
    }
    slave.exit_initialization_mode().map_err(err)?;
    let row = reader.read(slave)?;
    table.push_row(grid.start, row);
    times.init = t0.elapsed().as_secs_f64();

    let mut failure = None;
    let mut fmu_seconds = 0.0;
    for k in 0..grid.n {
        let t = grid.time(k);
        if let Some(inp) = inputs {
            // Sampling the table is the harness's work, not the FMU's.
            inp.sample(t, true, &mut u);
        }
        let c0 = Instant::now();
        let r = (|| -> Result<(), String> {
            if inputs.is_some() {
                slave.set_real(&input_vrs, &u).map_err(err)?;
            }
            slave.do_step(t, grid.step).map_err(err)?;
            let row = reader.read(slave)?;
            table.push_row(grid.time(k + 1), row);
            Ok(())
        })();
        fmu_seconds += c0.elapsed().as_secs_f64();
        if let Err(e) = r {
            failure = Some(format!("step from t = {t} s: {e}"));
            break;
        }
    }
    times.steps = fmu_seconds;
    if failure.is_none() {
        let _ = slave.terminate();
    }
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
