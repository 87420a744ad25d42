//! The resolved system and its stepping algorithm.
//!
//! Time is `t_k = t0 + k*h` from the integer step counter `k`. One macro step `k`:
//!
//! - **Jacobi**: every FMU's inputs are computed from the values all senders had at
//!   `t_k`, then every FMU is set, stepped from `t_k` to `t_{k+1}`, and read.
//! - **Gauss-Seidel** (an order): FMU by FMU in the order, inputs computed, set, stepped,
//!   read; an FMU later in the order sees the outputs earlier ones produced at `t_{k+1}`.
//!
//! An FMU's outputs after a step to `t_{k+1}` can only reflect inputs held over
//! `[t_k, t_{k+1})` (FMI 2.0 CS has no getter after a setter without a step). So the lag
//! from a connection's sender to its receiver, measured by `cosim/tests/run_lag.rs` with
//! direct-feedthrough mock slaves, is:
//!
//! | coupling | extra lag on a connection |
//! |---|---|
//! | Jacobi | 1 step (a chain of `n` feedthrough FMUs fed by a signal lags `n` steps) |
//! | Gauss-Seidel, sender before receiver | 0 steps (the chain lags 1 step whatever `n`) |
//! | Gauss-Seidel, sender after receiver | 1 step |
//!
//! A connection's delay `tau` comes on top of that lag (see `delay.rs`).
//!
//! Master rules (fmi2-conformance.md, Master): per FMU and step the order is setters,
//! `fmi2DoStep`, getters, so no getter follows a setter without a step between; values of
//! driven inputs are recorded from the master's copy, never read back. Parameters and
//! exact/approx start values are set before `fmi2SetupExperiment`; inputs (start values,
//! signals, connected values) in initialization mode.

mod delay;
mod exchange;

pub use delay::{seconds_to_steps, Delay, DelayExceeded, DelayLine, DelayMode, DelaySpec};
pub(crate) use exchange::{Exchange, RealSource, SlaveIo};

use crate::error::{RunError, SimError};
use crate::expr::TimeExpr;
use crate::scenario::Scheme;
use crate::signal::Signal;
use crate::slave::{FailStatus, Slave, SlaveError, VarType};

/// A value of any FMI type.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl Value {
    pub fn var_type(&self) -> VarType {
        match self {
            Value::Real(_) => VarType::Real,
            Value::Integer(_) => VarType::Integer,
            Value::Boolean(_) => VarType::Boolean,
            Value::String(_) => VarType::String,
        }
    }
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Real(x) => write!(f, "{x}"),
            Value::Integer(x) => write!(f, "{x}"),
            Value::Boolean(x) => write!(f, "{x}"),
            Value::String(x) => write!(f, "\"{x}\""),
        }
    }
}

/// One recorded value in a result row.
pub type Cell = Value;

#[derive(Debug, Clone, Copy)]
pub(crate) enum LineKind {
    Steps(u64),
    Profile(usize),
}

#[derive(Debug)]
pub(crate) struct Line {
    pub(crate) delay: DelayLine,
    pub(crate) kind: LineKind,
    pub(crate) sender: usize,
    pub(crate) slot: usize,
    /// `Exchange::rout` index of the sender's output.
    pub(crate) source: usize,
    /// `"plant.x -> controller.y"`, for messages.
    pub(crate) label: String,
}

#[derive(Debug)]
pub(crate) struct Profile {
    pub(crate) expr: TimeExpr,
    pub(crate) field: String,
    /// Last evaluation, keyed by the sender's step index (lines share profiles).
    pub(crate) cache_k: u64,
    pub(crate) cache_steps: f64,
}

/// Where a recorded column's value comes from.
#[derive(Debug, Clone, Copy)]
pub(crate) enum ProbeSource {
    RealIn(usize),
    RealOut(usize),
    IntIn(usize),
    IntOut(usize),
    BoolIn(usize),
    BoolOut(usize),
    StrOut(usize),
}

/// A recorded column.
#[derive(Debug, Clone)]
pub struct Column {
    /// Index of the FMU in the scenario.
    pub slave: usize,
    pub fmu: String,
    /// The variable's name exactly as in modelDescription.xml.
    pub name: String,
    pub var_type: VarType,
    /// Written to the CSV (false: only kept for metrics).
    pub csv: bool,
}

impl Column {
    pub fn reference(&self) -> String {
        format!("{}.{}", self.fmu, self.name)
    }
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct Probe {
    pub(crate) slave: usize,
    pub(crate) source: ProbeSource,
}

impl Probe {
    fn is_input(&self) -> bool {
        matches!(
            self.source,
            ProbeSource::RealIn(_) | ProbeSource::IntIn(_) | ProbeSource::BoolIn(_)
        )
    }
}

/// The probes each snapshot of a step fills: pass 0 every output, pass `1 + i` the inputs
/// of slave `i` (a step takes `1 + n` snapshots; each visits only its own probes).
pub(crate) fn probe_passes(probes: &[Probe], n_slaves: usize) -> Vec<Vec<usize>> {
    let mut passes = vec![Vec::new(); 1 + n_slaves];
    for (c, p) in probes.iter().enumerate() {
        let pass = if p.is_input() { 1 + p.slave } else { 0 };
        passes[pass].push(c);
    }
    passes
}

/// A value to apply at initialization, with where it came from.
pub(crate) struct StartValue {
    pub(crate) slave: usize,
    pub(crate) vr: u32,
    pub(crate) name: String,
    pub(crate) value: Value,
    pub(crate) field: String,
}

/// How a connection is coupled, for the summary.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ConnectionInfo {
    pub from: String,
    pub to: String,
    pub delay: Option<String>,
    /// The coupling scheme's own lag on this connection (steps), on top of the delay.
    pub extra_lag_steps: u32,
    /// Largest delay the ring buffer serves (steps), if delayed.
    pub delay_capacity_steps: Option<u64>,
}

/// A system ready to initialize and step.
pub struct Simulation {
    pub(crate) slaves: Vec<Box<dyn Slave>>,
    pub(crate) x: Exchange,
    pub(crate) lines: Vec<Line>,
    pub(crate) profiles: Vec<Profile>,
    pub(crate) signals: Vec<Signal>,
    pub(crate) signal_fields: Vec<String>,
    pub(crate) order: Vec<usize>,
    pub(crate) scheme: Scheme,
    pub(crate) t0: f64,
    pub(crate) h: f64,
    pub(crate) n_steps: u64,
    pub(crate) k: u64,
    pub(crate) before_init: Vec<StartValue>,
    pub(crate) init_inputs: Vec<StartValue>,
    /// Connected inputs to fill in initialization mode: `(receiver, type, input slot)`.
    pub(crate) columns: Vec<Column>,
    pub(crate) probes: Vec<Probe>,
    /// [`probe_passes`] of `probes`: which probes each snapshot fills.
    pub(crate) probe_passes: Vec<Vec<usize>>,
    pub(crate) row: Vec<Cell>,
    pub(crate) recording: bool,
    pub(crate) connections: Vec<ConnectionInfo>,
    pub(crate) stop_time: f64,
    /// FMUs that returned fmi2Error/fmi2Fatal: only fmi2FreeInstance is legal for them.
    pub(crate) broken: Vec<bool>,
    /// FMUs past fmi2ExitInitializationMode: only these may be sent fmi2Terminate (in
    /// the instantiated and initialization states only fmi2FreeInstance is legal).
    pub(crate) initialized: Vec<bool>,
}

/// The slave owning global index `g` of an exchange array with starts `at`.
pub(crate) fn owner(at: &[usize], g: usize) -> usize {
    at.partition_point(|&a| a <= g) - 1
}

#[cold]
pub(crate) fn sim_err(slaves: &[Box<dyn Slave>], i: usize, time: f64, e: SlaveError) -> SimError {
    SimError::Fmu {
        fmu: slaves[i].instance_name().to_string(),
        model: slaves[i].model_name().to_string(),
        call: e.call,
        status: e.status,
        time,
        detail: e.detail,
        refused_input: false,
    }
}

pub(crate) fn set_value(s: &mut dyn Slave, vr: u32, v: &Value) -> Result<(), SlaveError> {
    match v {
        Value::Real(x) => s.set_real(&[vr], &[*x]),
        Value::Integer(x) => s.set_integer(&[vr], &[*x]),
        Value::Boolean(x) => s.set_boolean(&[vr], &[*x]),
        Value::String(x) => s.set_string(&[vr], std::slice::from_ref(x)),
    }
}

/// Sets each start value on its slave. A refusal is a load error naming the value, where
/// it came from and the FMU's reason; fmi2Error or fmi2Fatal also marks the slave broken.
fn apply_start_values(
    slaves: &mut [Box<dyn Slave>],
    broken: &mut [bool],
    values: &[StartValue],
    what: &str,
) -> Result<(), RunError> {
    for sv in values {
        set_value(slaves[sv.slave].as_mut(), sv.vr, &sv.value).map_err(|e| {
            if matches!(e.status, FailStatus::Error | FailStatus::Fatal) {
                broken[sv.slave] = true;
            }
            RunError::Load(format!(
                "FMU '{}' refused {what}{} = {} ({}; from {}){}",
                slaves[sv.slave].instance_name(),
                sv.name,
                sv.value,
                e.call,
                sv.field,
                if e.detail.is_empty() {
                    String::new()
                } else {
                    format!(": {}", e.detail)
                }
            ))
        })?;
    }
    Ok(())
}

impl Simulation {
    /// Switch recording off (benchmarks): `row()` is then not filled.
    pub fn set_recording(&mut self, on: bool) {
        self.recording = on;
    }

    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    pub fn connections(&self) -> &[ConnectionInfo] {
        &self.connections
    }

    pub fn slaves(&self) -> &[Box<dyn Slave>] {
        &self.slaves
    }

    pub fn n_steps(&self) -> u64 {
        self.n_steps
    }

    pub fn steps_done(&self) -> u64 {
        self.k
    }

    pub fn step_size(&self) -> f64 {
        self.h
    }

    pub fn start_time(&self) -> f64 {
        self.t0
    }

    pub fn stop_time(&self) -> f64 {
        self.stop_time
    }

    /// `t_k = t0 + k*h`.
    #[inline]
    pub fn time(&self, k: u64) -> f64 {
        self.t0 + k as f64 * self.h
    }

    /// The current row (after `step`: the row of the step just taken; after
    /// `final_row`: the row at the stop time).
    pub fn row(&self) -> &[Cell] {
        &self.row
    }

    /// Set parameters and start values, initialize every FMU and read the values at `t0`.
    /// A value an FMU refuses is bad input (`RunError::Load`); a failing mode change is a
    /// failed simulation.
    pub fn initialize(&mut self) -> Result<(), RunError> {
        let r = self.initialize_inner();
        if let Err(RunError::Sim(e)) = &r {
            self.mark_broken(e);
        }
        r
    }

    fn mark_broken(&mut self, e: &SimError) {
        if let SimError::Fmu { fmu, status, .. } = e {
            if matches!(status, FailStatus::Error | FailStatus::Fatal) {
                if let Some(i) = self.slaves.iter().position(|s| s.instance_name() == fmu) {
                    self.broken[i] = true;
                }
            }
        }
    }

    fn initialize_inner(&mut self) -> Result<(), RunError> {
        let t0 = self.t0;
        apply_start_values(&mut self.slaves, &mut self.broken, &self.before_init, "")?;
        let stop = Some(self.stop_time);
        for i in 0..self.slaves.len() {
            self.slaves[i]
                .setup_experiment(t0, stop)
                .map_err(|e| sim_err(&self.slaves, i, t0, e))?;
        }
        for i in 0..self.slaves.len() {
            self.slaves[i]
                .enter_initialization_mode()
                .map_err(|e| sim_err(&self.slaves, i, t0, e))?;
        }
        apply_start_values(
            &mut self.slaves,
            &mut self.broken,
            &self.init_inputs,
            "start value ",
        )?;
        // Driven inputs in coupling order, from the senders' values in initialization
        // mode; delayed connections start from the same value (the history before t0).
        for oi in 0..self.order.len() {
            let i = self.order[oi];
            for n in self.x.rin_at[i]..self.x.rin_at[i + 1] {
                let v = match self.x.rsrc[n] {
                    RealSource::Signal(g) => self.eval_signal_initial(g, t0)?,
                    RealSource::Global(g) => self.init_get_real(g)?,
                    RealSource::Line(l) => self.init_get_real(self.lines[l].source)?,
                    RealSource::Output { .. } => unreachable!("flattened in build"),
                };
                self.x.rin[n] = v;
            }
            for n in self.x.iin_at[i]..self.x.iin_at[i + 1] {
                let g = self.x.isrc[n];
                let slave = owner(&self.x.iout_at, g);
                let mut v = [0];
                self.slaves[slave]
                    .get_integer(&[self.x.iout_vrs[g]], &mut v)
                    .map_err(|e| sim_err(&self.slaves, slave, t0, e))?;
                self.x.iin[n] = v[0];
            }
            for n in self.x.bin_at[i]..self.x.bin_at[i + 1] {
                let g = self.x.bsrc[n];
                let slave = owner(&self.x.bout_at, g);
                let mut v = [false];
                self.slaves[slave]
                    .get_boolean(&[self.x.bout_vrs[g]], &mut v)
                    .map_err(|e| sim_err(&self.slaves, slave, t0, e))?;
                self.x.bin[n] = v[0];
            }
            self.set_inputs(i, t0)?;
        }
        for i in 0..self.slaves.len() {
            self.slaves[i]
                .exit_initialization_mode()
                .map_err(|e| sim_err(&self.slaves, i, t0, e))?;
            self.initialized[i] = true;
        }
        for i in 0..self.slaves.len() {
            self.read_outputs(i, t0)?;
        }
        for line in &mut self.lines {
            line.delay.reset(self.x.rout[line.source]);
        }
        for p in &mut self.profiles {
            p.cache_k = u64::MAX;
        }
        self.k = 0;
        Ok(())
    }

    /// Get Real output `g` (an `Exchange::rout` index) now, in initialization mode.
    fn init_get_real(&mut self, g: usize) -> Result<f64, SimError> {
        let slave = owner(&self.x.rout_at, g);
        let mut v = [0.0];
        self.slaves[slave]
            .get_real(&[self.x.rout_vrs[g]], &mut v)
            .map_err(|e| sim_err(&self.slaves, slave, self.t0, e))?;
        Ok(v[0])
    }

    fn eval_signal_initial(&self, g: usize, t: f64) -> Result<f64, SimError> {
        self.signals[g]
            .eval_initial(t)
            .map_err(|message| SimError::Signal {
                field: self.signal_fields[g].clone(),
                time: t,
                message,
            })
    }

    fn eval_signal(&self, g: usize, t: f64) -> Result<f64, SimError> {
        self.signals[g].eval(t).map_err(|message| SimError::Signal {
            field: self.signal_fields[g].clone(),
            time: t,
            message,
        })
    }

    /// Value of delay line `l` now (the sender's newest sample is its current time).
    fn read_line(&mut self, l: usize) -> Result<f64, SimError> {
        let line = &mut self.lines[l];
        let k = line.delay.newest();
        let r = match line.kind {
            LineKind::Steps(n) => line.delay.read_steps(n),
            LineKind::Profile(p) => {
                let prof = &mut self.profiles[p];
                if prof.cache_k != k {
                    let ts = self.t0 + k as f64 * self.h;
                    let tau = prof.expr.eval(ts).map_err(|message| SimError::Delay {
                        connection: prof.field.clone(),
                        time: ts,
                        message,
                    })?;
                    if !transport_delay::is_valid_delay(tau) {
                        return Err(SimError::Delay {
                            connection: line.label.clone(),
                            time: ts,
                            message: format!(
                                "\"{}\" gives {tau} s; a delay must be finite and >= 0",
                                prof.expr.text()
                            ),
                        });
                    }
                    prof.cache_k = k;
                    prof.cache_steps = seconds_to_steps(tau, self.h);
                }
                line.delay.read(prof.cache_steps)
            }
        };
        r.map_err(|e| SimError::Delay {
            connection: line.label.clone(),
            time: self.t0 + k as f64 * self.h,
            message: format!(
                "needs {} steps ({} s) of history; the bound allows {} steps (declare a larger max_delay)",
                e.steps,
                e.steps * self.h,
                e.capacity_steps
            ),
        })
    }

    /// Compute slave `i`'s driven inputs for the step starting at `t`.
    #[inline]
    fn compute_inputs(&mut self, i: usize, t: f64) -> Result<(), SimError> {
        let x = &mut self.x;
        for &(d, g) in &x.direct[x.direct_at[i]..x.direct_at[i + 1]] {
            x.rin[d] = x.rout[g];
        }
        for n in x.iin_at[i]..x.iin_at[i + 1] {
            x.iin[n] = x.iout[x.isrc[n]];
        }
        for n in x.bin_at[i]..x.bin_at[i + 1] {
            x.bin[n] = x.bout[x.bsrc[n]];
        }
        if x.lined_at[i] < x.lined_at[i + 1] || x.signaled_at[i] < x.signaled_at[i + 1] {
            self.compute_computed_inputs(i, t)?;
        }
        Ok(())
    }

    /// Inputs that need work: delayed connections and signals.
    #[inline(never)]
    fn compute_computed_inputs(&mut self, i: usize, t: f64) -> Result<(), SimError> {
        for k in self.x.lined_at[i]..self.x.lined_at[i + 1] {
            let (d, l) = self.x.lined[k];
            self.x.rin[d] = self.read_line(l)?;
        }
        for k in self.x.signaled_at[i]..self.x.signaled_at[i + 1] {
            let (d, g) = self.x.signaled[k];
            self.x.rin[d] = self.eval_signal(g, t)?;
        }
        Ok(())
    }

    #[inline]
    fn set_inputs(&mut self, i: usize, t: f64) -> Result<(), SimError> {
        let x = &self.x;
        let s = self.slaves[i].as_mut();
        // Skip empty calls: each is a virtual call and an FFI call for nothing.
        let mut r = Ok(());
        let (a, b) = (x.rin_at[i], x.rin_at[i + 1]);
        if a < b {
            if let Err(e) = s.set_real(&x.rin_vrs[a..b], &x.rin[a..b]) {
                // A refused scenario signal is bad input (exit 2), whenever it comes; a
                // refused value from another FMU is a failed simulation (exit 3).
                let from_scenario = x.rsrc[a..b]
                    .iter()
                    .any(|src| matches!(src, RealSource::Signal(_)));
                let mut err = sim_err(&self.slaves, i, t, e);
                if let SimError::Fmu { refused_input, .. } = &mut err {
                    *refused_input = from_scenario;
                }
                return Err(err);
            }
        }
        let (a, b) = (x.iin_at[i], x.iin_at[i + 1]);
        if a < b {
            r = s.set_integer(&x.iin_vrs[a..b], &x.iin[a..b]);
        }
        let (a, b) = (x.bin_at[i], x.bin_at[i + 1]);
        if r.is_ok() && a < b {
            r = s.set_boolean(&x.bin_vrs[a..b], &x.bin[a..b]);
        }
        r.map_err(|e| sim_err(&self.slaves, i, t, e))
    }

    #[inline]
    fn read_outputs(&mut self, i: usize, t: f64) -> Result<(), SimError> {
        let x = &mut self.x;
        let s = self.slaves[i].as_mut();
        let mut r = Ok(());
        let (a, b) = (x.rout_at[i], x.rout_at[i + 1]);
        if a < b {
            r = s.get_real(&x.rout_vrs[a..b], &mut x.rout[a..b]);
        }
        let (a, b) = (x.iout_at[i], x.iout_at[i + 1]);
        if r.is_ok() && a < b {
            r = s.get_integer(&x.iout_vrs[a..b], &mut x.iout[a..b]);
        }
        let (a, b) = (x.bout_at[i], x.bout_at[i + 1]);
        if r.is_ok() && a < b {
            r = s.get_boolean(&x.bout_vrs[a..b], &mut x.bout[a..b]);
        }
        if r.is_ok() && !x.sout_vrs[i].is_empty() {
            match s.get_string(&x.sout_vrs[i]) {
                Ok(v) => x.sout[i] = v,
                Err(e) => r = Err(e),
            }
        }
        r.map_err(|e| sim_err(&self.slaves, i, t, e))
    }

    /// Set, step and read slave `i` for the step starting at `t`.
    #[inline]
    fn advance(&mut self, i: usize, t: f64) -> Result<(), SimError> {
        self.set_inputs(i, t)?;
        if let Err(e) = self.slaves[i].do_step(t, self.h) {
            return Err(sim_err(&self.slaves, i, t, e));
        }
        self.read_outputs(i, t)?;
        for &(g, l) in &self.x.feeds[self.x.feeds_at[i]..self.x.feeds_at[i + 1]] {
            self.lines[l].delay.push(self.x.rout[g]);
        }
        Ok(())
    }

    fn snapshot(&mut self, inputs_of: Option<usize>) {
        let x = &self.x;
        let pass = inputs_of.map_or(0, |i| 1 + i);
        for &c in &self.probe_passes[pass] {
            let p = &self.probes[c];
            let cell = &mut self.row[c];
            match p.source {
                ProbeSource::RealIn(g) => *cell = Value::Real(x.rin[g]),
                ProbeSource::RealOut(g) => *cell = Value::Real(x.rout[g]),
                ProbeSource::IntIn(g) => *cell = Value::Integer(x.iin[g]),
                ProbeSource::IntOut(g) => *cell = Value::Integer(x.iout[g]),
                ProbeSource::BoolIn(g) => *cell = Value::Boolean(x.bin[g]),
                ProbeSource::BoolOut(g) => *cell = Value::Boolean(x.bout[g]),
                ProbeSource::StrOut(k) => match cell {
                    Value::String(v) => v.clone_from(&x.sout[p.slave][k]),
                    _ => *cell = Value::String(x.sout[p.slave][k].clone()),
                },
            }
        }
    }

    /// One macro step from `t_k` to `t_{k+1}`. On success `row()` holds the row at `t_k`
    /// (values read at `t_k`, inputs applied over the step).
    pub fn step(&mut self) -> Result<(), SimError> {
        let r = self.step_inner();
        if let Err(e) = &r {
            self.mark_broken(e);
        }
        r
    }

    fn step_inner(&mut self) -> Result<(), SimError> {
        let t = self.time(self.k);
        let rec = self.recording && !self.probes.is_empty();
        if rec {
            self.snapshot(None);
        }
        match self.scheme {
            Scheme::GaussSeidel => {
                for oi in 0..self.order.len() {
                    let i = self.order[oi];
                    self.compute_inputs(i, t)?;
                    if rec {
                        self.snapshot(Some(i));
                    }
                    self.advance(i, t)?;
                }
            }
            Scheme::Jacobi => {
                for oi in 0..self.order.len() {
                    let i = self.order[oi];
                    self.compute_inputs(i, t)?;
                    if rec {
                        self.snapshot(Some(i));
                    }
                }
                for oi in 0..self.order.len() {
                    let i = self.order[oi];
                    self.advance(i, t)?;
                }
            }
        }
        self.k += 1;
        Ok(())
    }

    /// Fill `row()` for the current time without stepping: values read now, inputs as
    /// they would be applied next (used for the row at the stop time).
    pub fn final_row(&mut self) -> Result<(), SimError> {
        let t = self.time(self.k);
        self.snapshot(None);
        for oi in 0..self.order.len() {
            let i = self.order[oi];
            self.compute_inputs(i, t)?;
            self.snapshot(Some(i));
        }
        Ok(())
    }

    /// `fmi2Terminate` on every FMU (after a complete or a failed run) that reached step
    /// mode, except those that returned fmi2Error/fmi2Fatal (for them, as for instances
    /// still instantiated or in initialization mode, the standard allows only freeing);
    /// errors are returned as sentences.
    pub fn terminate(&mut self) -> Vec<String> {
        let mut errs = Vec::new();
        for ((s, broken), initialized) in self
            .slaves
            .iter_mut()
            .zip(&self.broken)
            .zip(&self.initialized)
        {
            if *broken || !*initialized {
                continue;
            }
            if let Err(e) = s.terminate() {
                errs.push(format!("FMU '{}': {e}", s.instance_name()));
            }
        }
        errs
    }
}
