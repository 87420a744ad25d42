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
//! from a connection's sender to its receiver, measured by `harness/tests/run_lag.rs` with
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

use super::delay::{seconds_to_steps, DelayLine, DelaySpec};
use super::error::{RunError, SimError};
use super::expr::TimeExpr;
use super::scenario::{split_ref, LoadedScenario, Scheme};
use super::signal::{Interpolation, Signal};
use super::slave::{
    nearest_names, Causality, FailStatus, Slave, SlaveError, VarType, VariableInfo,
};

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
enum RealSource {
    /// While building: slot `slot` of `slave`'s Real read list.
    Output {
        slave: usize,
        slot: usize,
    },
    /// At run time: index into `Exchange::rout`.
    Global(usize),
    Line(usize),
    Signal(usize),
}

#[derive(Debug, Default)]
struct SlaveIo {
    real_in_vrs: Vec<u32>,
    real_in: Vec<f64>,
    real_src: Vec<RealSource>,
    int_in_vrs: Vec<u32>,
    int_in: Vec<i32>,
    int_src: Vec<(usize, usize)>,
    bool_in_vrs: Vec<u32>,
    bool_in: Vec<bool>,
    bool_src: Vec<(usize, usize)>,
    real_out_vrs: Vec<u32>,
    real_out: Vec<f64>,
    int_out_vrs: Vec<u32>,
    int_out: Vec<i32>,
    bool_out_vrs: Vec<u32>,
    bool_out: Vec<bool>,
    str_out_vrs: Vec<u32>,
    str_out: Vec<String>,
    /// `(real_out slot, line)`: push these outputs into delay lines after each step.
    feeds: Vec<(usize, usize)>,
}

/// The runtime form of every slave's exchange lists, flattened into contiguous arrays
/// (slave `i` owns `at[i]..at[i + 1]` of each), so a macro step chases few pointers.
/// Sources and probes hold global indices into these arrays.
#[derive(Debug, Default)]
struct Exchange {
    rin_at: Vec<usize>,
    rin_vrs: Vec<u32>,
    rin: Vec<f64>,
    rsrc: Vec<RealSource>,
    /// The same sources split by kind, so the common case is a plain copy loop:
    /// `(rin index, rout index)`, `(rin index, line)`, `(rin index, signal)`.
    direct_at: Vec<usize>,
    direct: Vec<(usize, usize)>,
    lined_at: Vec<usize>,
    lined: Vec<(usize, usize)>,
    signaled_at: Vec<usize>,
    signaled: Vec<(usize, usize)>,
    iin_at: Vec<usize>,
    iin_vrs: Vec<u32>,
    iin: Vec<i32>,
    isrc: Vec<usize>,
    bin_at: Vec<usize>,
    bin_vrs: Vec<u32>,
    bin: Vec<bool>,
    bsrc: Vec<usize>,
    rout_at: Vec<usize>,
    rout_vrs: Vec<u32>,
    rout: Vec<f64>,
    iout_at: Vec<usize>,
    iout_vrs: Vec<u32>,
    iout: Vec<i32>,
    bout_at: Vec<usize>,
    bout_vrs: Vec<u32>,
    bout: Vec<bool>,
    /// Strings stay per slave (rare, and they allocate anyway).
    sout_vrs: Vec<Vec<u32>>,
    sout: Vec<Vec<String>>,
    feeds_at: Vec<usize>,
    /// `(global rout index, line)`.
    feeds: Vec<(usize, usize)>,
}

impl Exchange {
    fn flatten(io: Vec<SlaveIo>) -> Self {
        let mut x = Exchange::default();
        let starts = |len: &dyn Fn(&SlaveIo) -> usize| {
            let mut at = vec![0];
            for o in &io {
                at.push(at.last().unwrap() + len(o));
            }
            at
        };
        x.rin_at = starts(&|o| o.real_in.len());
        x.iin_at = starts(&|o| o.int_in.len());
        x.bin_at = starts(&|o| o.bool_in.len());
        x.rout_at = starts(&|o| o.real_out.len());
        x.iout_at = starts(&|o| o.int_out.len());
        x.bout_at = starts(&|o| o.bool_out.len());
        x.feeds_at = starts(&|o| o.feeds.len());
        for (i, o) in io.iter().enumerate() {
            x.rin_vrs.extend(&o.real_in_vrs);
            x.rin.extend(&o.real_in);
            x.rsrc.extend(o.real_src.iter().map(|s| match *s {
                RealSource::Output { slave, slot } => RealSource::Global(x.rout_at[slave] + slot),
                other => other,
            }));
            x.iin_vrs.extend(&o.int_in_vrs);
            x.iin.extend(&o.int_in);
            x.isrc
                .extend(o.int_src.iter().map(|&(sl, k)| x.iout_at[sl] + k));
            x.bin_vrs.extend(&o.bool_in_vrs);
            x.bin.extend(&o.bool_in);
            x.bsrc
                .extend(o.bool_src.iter().map(|&(sl, k)| x.bout_at[sl] + k));
            x.rout_vrs.extend(&o.real_out_vrs);
            x.rout.extend(&o.real_out);
            x.iout_vrs.extend(&o.int_out_vrs);
            x.iout.extend(&o.int_out);
            x.bout_vrs.extend(&o.bool_out_vrs);
            x.bout.extend(&o.bool_out);
            x.sout_vrs.push(o.str_out_vrs.clone());
            x.sout.push(o.str_out.clone());
            x.feeds
                .extend(o.feeds.iter().map(|&(slot, l)| (x.rout_at[i] + slot, l)));
        }
        x.direct_at.push(0);
        x.lined_at.push(0);
        x.signaled_at.push(0);
        for i in 0..io.len() {
            for n in x.rin_at[i]..x.rin_at[i + 1] {
                match x.rsrc[n] {
                    RealSource::Global(g) => x.direct.push((n, g)),
                    RealSource::Line(l) => x.lined.push((n, l)),
                    RealSource::Signal(g) => x.signaled.push((n, g)),
                    RealSource::Output { .. } => unreachable!("converted above"),
                }
            }
            x.direct_at.push(x.direct.len());
            x.lined_at.push(x.lined.len());
            x.signaled_at.push(x.signaled.len());
        }
        x
    }
}

#[derive(Debug, Clone, Copy)]
enum LineKind {
    Steps(u64),
    Profile(usize),
}

#[derive(Debug)]
struct Line {
    delay: DelayLine,
    kind: LineKind,
    sender: usize,
    slot: usize,
    /// `Exchange::rout` index of the sender's output.
    source: usize,
    /// `"plant.x -> controller.y"`, for messages.
    label: String,
}

#[derive(Debug)]
struct Profile {
    expr: TimeExpr,
    field: String,
    /// Last evaluation, keyed by the sender's step index (lines share profiles).
    cache_k: u64,
    cache_steps: f64,
}

/// Where a recorded column's value comes from.
#[derive(Debug, Clone, Copy)]
enum ProbeSource {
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
struct Probe {
    slave: usize,
    source: ProbeSource,
}

/// A value to apply at initialization, with where it came from.
struct StartValue {
    slave: usize,
    vr: u32,
    name: String,
    value: Value,
    field: String,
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
    slaves: Vec<Box<dyn Slave>>,
    x: Exchange,
    lines: Vec<Line>,
    profiles: Vec<Profile>,
    signals: Vec<Signal>,
    signal_fields: Vec<String>,
    order: Vec<usize>,
    scheme: Scheme,
    t0: f64,
    h: f64,
    n_steps: u64,
    k: u64,
    before_init: Vec<StartValue>,
    init_inputs: Vec<StartValue>,
    /// Connected inputs to fill in initialization mode: `(receiver, type, input slot)`.
    columns: Vec<Column>,
    probes: Vec<Probe>,
    row: Vec<Cell>,
    recording: bool,
    connections: Vec<ConnectionInfo>,
    stop_time: f64,
    /// FMUs that returned fmi2Error/fmi2Fatal: only fmi2FreeInstance is legal for them.
    broken: Vec<bool>,
}

/// The slave owning global index `g` of an exchange array with starts `at`.
fn owner(at: &[usize], g: usize) -> usize {
    at.partition_point(|&a| a <= g) - 1
}

#[cold]
fn sim_err(slaves: &[Box<dyn Slave>], i: usize, time: f64, e: SlaveError) -> SimError {
    SimError::Fmu {
        fmu: slaves[i].instance_name().to_string(),
        model: slaves[i].model_name().to_string(),
        call: e.call,
        status: e.status,
        time,
        detail: e.detail,
    }
}

/// Convert a scenario value for variable `v`; the error names the value.
fn json_to_value(v: &VariableInfo, j: &serde_json::Value) -> Result<Value, String> {
    let bad = |what: &str| {
        format!(
            "{} '{}' is {}; {j} is not {what}",
            v.causality, v.name, v.var_type
        )
    };
    match v.var_type {
        VarType::Real => j.as_f64().map(Value::Real).ok_or_else(|| bad("a number")),
        VarType::Integer => j
            .as_i64()
            .and_then(|i| i32::try_from(i).ok())
            .map(Value::Integer)
            .ok_or_else(|| bad("a whole number within 32 bits")),
        VarType::Boolean => j
            .as_bool()
            .map(Value::Boolean)
            .ok_or_else(|| bad("true or false")),
        VarType::String => j
            .as_str()
            .map(|s| Value::String(s.to_string()))
            .ok_or_else(|| bad("a string")),
    }
}

fn set_value(s: &mut dyn Slave, vr: u32, v: &Value) -> Result<(), SlaveError> {
    match v {
        Value::Real(x) => s.set_real(&[vr], &[*x]),
        Value::Integer(x) => s.set_integer(&[vr], &[*x]),
        Value::Boolean(x) => s.set_boolean(&[vr], &[*x]),
        Value::String(x) => s.set_string(&[vr], std::slice::from_ref(x)),
    }
}

/// Resolves `"fmu.var"` references against the loaded slaves.
struct Resolver<'a> {
    sc: &'a LoadedScenario,
    slaves: &'a [Box<dyn Slave>],
}

impl Resolver<'_> {
    fn slave(&self, field: &str, name: &str, whole: &str) -> Result<usize, RunError> {
        self.slaves
            .iter()
            .position(|s| s.instance_name() == name)
            .ok_or_else(|| {
                let near = nearest_names(name, self.slaves.iter().map(|s| s.instance_name()), 3);
                self.sc
                    .field_error(
                        field,
                        format!(
                            "\"{whole}\": no FMU named '{name}' in this scenario (nearest: {})",
                            near.join(", ")
                        ),
                    )
                    .into()
            })
    }

    fn var_in(
        &self,
        field: &str,
        i: usize,
        name: &str,
        whole: &str,
    ) -> Result<VariableInfo, RunError> {
        let s = &self.slaves[i];
        s.variable(name).cloned().ok_or_else(|| {
            let near = nearest_names(name, s.variables().iter().map(|v| v.name.as_str()), 5);
            self.sc
                .field_error(
                    field,
                    format!(
                        "\"{whole}\": FMU '{}' ({}) has no variable '{name}'; nearest: {}",
                        s.instance_name(),
                        s.model_name(),
                        near.join(", ")
                    ),
                )
                .into()
        })
    }

    fn var(&self, field: &str, r: &str) -> Result<(usize, VariableInfo), RunError> {
        let (a, b) = split_ref(r).ok_or_else(|| {
            RunError::from(self.sc.field_error(
                field,
                format!("\"{r}\" is not of the form \"fmu.variable\""),
            ))
        })?;
        let i = self.slave(field, a, r)?;
        Ok((i, self.var_in(field, i, b, r)?))
    }
}

/// A variable driven by the master: which input slot of which type.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Driven {
    Real(usize),
    Int(usize),
    Bool(usize),
}

impl Simulation {
    /// Resolve `sc` against `slaves` (one per `sc.scenario.fmus`, same order). Every name is
    /// checked here, before any FMU call.
    pub fn build(sc: &LoadedScenario, slaves: Vec<Box<dyn Slave>>) -> Result<Self, RunError> {
        let s = &sc.scenario;
        assert_eq!(slaves.len(), s.fmus.len(), "one slave per FMU entry");
        let n_steps = super::scenario::step_count(s.start_time, s.stop_time, s.step)
            .map_err(|m| sc.field_error("stop_time", m))?;
        let h = s.step;
        let t0 = s.start_time;
        let order: Vec<usize> = match &s.coupling.order {
            Some(o) => o
                .iter()
                .map(|n| {
                    s.fmus
                        .iter()
                        .position(|f| &f.name == n)
                        .expect("checked when parsed")
                })
                .collect(),
            None => (0..slaves.len()).collect(),
        };
        let rank = |i: usize| order.iter().position(|&j| j == i).unwrap();
        let r = Resolver {
            sc,
            slaves: &slaves,
        };
        let mut io: Vec<SlaveIo> = (0..slaves.len()).map(|_| SlaveIo::default()).collect();
        // (slave, vr) -> what drives it, and from which field.
        let mut driven: Vec<(usize, u32, Driven, String)> = Vec::new();
        let mut lines = Vec::new();
        let mut profiles: Vec<Profile> = Vec::new();
        let mut connections = Vec::new();

        let read_slot = |io: &mut [SlaveIo], i: usize, v: &VariableInfo| -> usize {
            let o = &mut io[i];
            let (vrs, len) = match v.var_type {
                VarType::Real => (&mut o.real_out_vrs, o.real_out.len()),
                VarType::Integer => (&mut o.int_out_vrs, o.int_out.len()),
                VarType::Boolean => (&mut o.bool_out_vrs, o.bool_out.len()),
                VarType::String => (&mut o.str_out_vrs, o.str_out.len()),
            };
            if let Some(p) = vrs.iter().position(|&x| x == v.value_reference) {
                return p;
            }
            vrs.push(v.value_reference);
            match v.var_type {
                VarType::Real => o.real_out.push(0.0),
                VarType::Integer => o.int_out.push(0),
                VarType::Boolean => o.bool_out.push(false),
                VarType::String => o.str_out.push(String::new()),
            }
            len
        };

        // Value references are unique per type only, so (slave, vr, type) names a variable.
        let same_type = |d: &Driven, t: VarType| {
            matches!(
                (d, t),
                (Driven::Real(_), VarType::Real)
                    | (Driven::Int(_), VarType::Integer)
                    | (Driven::Bool(_), VarType::Boolean)
            )
        };
        let already_driven =
            |driven: &[(usize, u32, Driven, String)], i: usize, v: &VariableInfo| {
                driven
                    .iter()
                    .find(|(j, vr, d, _)| {
                        *j == i && *vr == v.value_reference && same_type(d, v.var_type)
                    })
                    .map(|(_, _, _, f)| f.clone())
            };

        for (ci, c) in s.connections.iter().enumerate() {
            let ff = format!("connections[{ci}].from");
            let ft = format!("connections[{ci}].to");
            let (si, sv) = r.var(&ff, &c.from)?;
            let (di, dv) = r.var(&ft, &c.to)?;
            if sv.causality != Causality::Output {
                return Err(sc
                    .field_error(
                        &ff,
                        format!(
                            "\"{}\" has causality {}; only outputs can be connected from",
                            c.from, sv.causality
                        ),
                    )
                    .into());
            }
            if dv.causality != Causality::Input {
                return Err(sc
                    .field_error(
                        &ft,
                        format!(
                            "\"{}\" has causality {}; only inputs can be connected to",
                            c.to, dv.causality
                        ),
                    )
                    .into());
            }
            if si == di {
                return Err(sc
                    .field_error(&ft, format!("\"{}\" connects an FMU to itself", c.to))
                    .into());
            }
            if sv.var_type != dv.var_type {
                return Err(sc
                    .field_error(
                        &ft,
                        format!(
                            "type mismatch: \"{}\" is {}, \"{}\" is {}",
                            c.from, sv.var_type, c.to, dv.var_type
                        ),
                    )
                    .into());
            }
            if sv.var_type == VarType::String {
                return Err(sc
                    .field_error(&ft, "String connections are not supported")
                    .into());
            }
            if let Some(f) = already_driven(&driven, di, &dv) {
                return Err(sc
                    .field_error(&ft, format!("\"{}\" is already driven by {f}", c.to))
                    .into());
            }
            let slot = read_slot(&mut io, si, &sv);
            let extra_lag = match s.coupling.scheme {
                Scheme::Jacobi => 1,
                Scheme::GaussSeidel => u32::from(rank(si) > rank(di)),
            };
            let label = format!("connections[{ci}] ({} -> {})", c.from, c.to);
            let mut info = ConnectionInfo {
                from: c.from.clone(),
                to: c.to.clone(),
                delay: None,
                extra_lag_steps: extra_lag,
                delay_capacity_steps: None,
            };
            let delay = match &c.delay {
                None | Some(serde_json::Value::Null) => None,
                Some(d) => Some(parse_delay(sc, &format!("connections[{ci}].delay"), d)?),
            };
            let d = match sv.var_type {
                VarType::Real => {
                    let src = match delay {
                        None => RealSource::Output { slave: si, slot },
                        Some(spec) => {
                            let field = format!("connections[{ci}].delay");
                            let (kind, max_steps) = match &spec {
                                DelaySpec::Steps(n) => (LineKind::Steps(*n), *n as f64),
                                DelaySpec::Expr { expr, max_delay } => {
                                    let max_s = match max_delay {
                                        Some(m) => *m,
                                        None => sample_max(sc, &field, expr, t0, h, n_steps)?,
                                    };
                                    let p = match profiles
                                        .iter()
                                        .position(|p| p.expr.text() == expr.text())
                                    {
                                        Some(p) => p,
                                        None => {
                                            profiles.push(Profile {
                                                expr: expr.clone(),
                                                field: field.clone(),
                                                cache_k: u64::MAX,
                                                cache_steps: 0.0,
                                            });
                                            profiles.len() - 1
                                        }
                                    };
                                    (LineKind::Profile(p), seconds_to_steps(max_s, h))
                                }
                            };
                            let delay = DelayLine::new(max_steps);
                            info.delay = Some(spec.describe());
                            info.delay_capacity_steps = Some(delay.capacity_steps());
                            lines.push(Line {
                                delay,
                                kind,
                                sender: si,
                                slot,
                                source: 0,
                                label: label.clone(),
                            });
                            io[si].feeds.push((slot, lines.len() - 1));
                            RealSource::Line(lines.len() - 1)
                        }
                    };
                    let o = &mut io[di];
                    o.real_in_vrs.push(dv.value_reference);
                    o.real_in.push(0.0);
                    o.real_src.push(src);
                    Driven::Real(o.real_in.len() - 1)
                }
                t => {
                    if delay.is_some() {
                        return Err(sc
                            .field_error(
                                format!("connections[{ci}].delay"),
                                format!("a delay needs Real variables; \"{}\" is {t}", c.from),
                            )
                            .into());
                    }
                    let o = &mut io[di];
                    if t == VarType::Integer {
                        o.int_in_vrs.push(dv.value_reference);
                        o.int_in.push(0);
                        o.int_src.push((si, slot));
                        Driven::Int(o.int_in.len() - 1)
                    } else {
                        o.bool_in_vrs.push(dv.value_reference);
                        o.bool_in.push(false);
                        o.bool_src.push((si, slot));
                        Driven::Bool(o.bool_in.len() - 1)
                    }
                }
            };
            driven.push((di, dv.value_reference, d, format!("connections[{ci}]")));
            connections.push(info);
        }

        let mut signals = Vec::new();
        let mut signal_fields = Vec::new();
        for (gi, g) in s.signals.iter().enumerate() {
            let ft = format!("signals[{gi}].to");
            let (di, dv) = r.var(&ft, &g.to)?;
            if dv.causality != Causality::Input || dv.var_type != VarType::Real {
                return Err(sc
                    .field_error(
                        &ft,
                        format!(
                            "\"{}\" is {} with causality {}; signals drive Real inputs",
                            g.to, dv.var_type, dv.causality
                        ),
                    )
                    .into());
            }
            if let Some(f) = already_driven(&driven, di, &dv) {
                return Err(sc
                    .field_error(&ft, format!("\"{}\" is already driven by {f}", g.to))
                    .into());
            }
            let sig = parse_signal(sc, gi, g)?;
            signals.push(sig);
            signal_fields.push(format!("signals[{gi}]"));
            let o = &mut io[di];
            o.real_in_vrs.push(dv.value_reference);
            o.real_in.push(0.0);
            o.real_src.push(RealSource::Signal(signals.len() - 1));
            driven.push((
                di,
                dv.value_reference,
                Driven::Real(o.real_in.len() - 1),
                format!("signals[{gi}]"),
            ));
        }

        // Parameters and start values.
        let mut before_init = Vec::new();
        let mut init_inputs = Vec::new();
        for (i, f) in s.fmus.iter().enumerate() {
            for (name, j) in &f.parameters {
                let field = format!("fmus[{i}].parameters.{name}");
                let v = r.var_in(&field, i, name, &format!("{}.{name}", f.name))?;
                if v.causality != Causality::Parameter {
                    return Err(sc
                        .field_error(
                            &field,
                            format!("'{name}' of FMU '{}' has causality {}, it is not a parameter (use \"start\")", f.name, v.causality),
                        )
                        .into());
                }
                if !v.settable_before_init() {
                    return Err(sc
                        .field_error(&field, format!("parameter '{name}' of FMU '{}' cannot be set (constant or initial={})", f.name, v.initial.map(|x| x.to_string()).unwrap_or_default()))
                        .into());
                }
                let value = json_to_value(&v, j).map_err(|m| sc.field_error(&field, m))?;
                before_init.push(StartValue {
                    slave: i,
                    vr: v.value_reference,
                    name: name.clone(),
                    value,
                    field,
                });
            }
            for (name, j) in &f.start {
                let field = format!("fmus[{i}].start.{name}");
                let v = r.var_in(&field, i, name, &format!("{}.{name}", f.name))?;
                let value = json_to_value(&v, j).map_err(|m| sc.field_error(&field, m))?;
                let sv = StartValue {
                    slave: i,
                    vr: v.value_reference,
                    name: name.clone(),
                    value,
                    field: field.clone(),
                };
                if v.causality == Causality::Input {
                    if let Some(d) = already_driven(&driven, i, &v) {
                        return Err(sc
                            .field_error(&field, format!("input '{name}' is driven by {d}; its start value would be overwritten"))
                            .into());
                    }
                    init_inputs.push(sv);
                } else if v.causality == Causality::Parameter {
                    return Err(sc
                        .field_error(
                            &field,
                            format!("'{name}' is a parameter; put it in \"parameters\""),
                        )
                        .into());
                } else if v.settable_before_init() {
                    before_init.push(sv);
                } else {
                    return Err(sc
                        .field_error(
                            &field,
                            format!(
                                "'{name}' of FMU '{}' ({}, initial={}) cannot be given a start value",
                                f.name,
                                v.causality,
                                v.initial.map(|x| x.to_string()).unwrap_or_else(|| "-".into())
                            ),
                        )
                        .into());
                }
            }
        }

        // Recorded columns: explicit list, or every output of every FMU.
        let mut wanted: Vec<(usize, VariableInfo, bool)> = Vec::new();
        let push =
            |w: &mut Vec<(usize, VariableInfo, bool)>, i: usize, v: VariableInfo, csv: bool| {
                if let Some(e) = w.iter_mut().find(|(j, x, _)| {
                    *j == i && x.value_reference == v.value_reference && x.var_type == v.var_type
                }) {
                    e.2 |= csv;
                } else {
                    w.push((i, v, csv));
                }
            };
        match &s.record {
            None => {
                for (i, sl) in slaves.iter().enumerate() {
                    for v in sl
                        .variables()
                        .iter()
                        .filter(|v| v.causality == Causality::Output)
                    {
                        push(&mut wanted, i, v.clone(), true);
                    }
                }
            }
            Some(list) => {
                for (ri, item) in list.iter().enumerate() {
                    let field = format!("record[{ri}]");
                    if let Some(name) = item.strip_suffix(".*") {
                        let i = r.slave(&field, name, item)?;
                        for v in slaves[i]
                            .variables()
                            .iter()
                            .filter(|v| v.causality == Causality::Output)
                        {
                            push(&mut wanted, i, v.clone(), true);
                        }
                    } else {
                        let (i, v) = r.var(&field, item)?;
                        push(&mut wanted, i, v, true);
                    }
                }
            }
        }
        if let Some(m) = &s.metrics {
            for (field, item) in super::metrics::referenced(m) {
                let (i, v) = r.var(&field, &item)?;
                if v.var_type != VarType::Real {
                    return Err(sc
                        .field_error(
                            &field,
                            format!("\"{item}\" is {}; metrics need Real variables", v.var_type),
                        )
                        .into());
                }
                push(&mut wanted, i, v, false);
            }
        }
        let mut columns = Vec::new();
        let mut probes = Vec::new();
        for (i, v, csv) in wanted {
            let d = driven
                .iter()
                .find(|(j, vr, d, _)| {
                    *j == i && *vr == v.value_reference && same_type(d, v.var_type)
                })
                .map(|x| x.2);
            let source = match d {
                Some(Driven::Real(p)) => ProbeSource::RealIn(p),
                Some(Driven::Int(p)) => ProbeSource::IntIn(p),
                Some(Driven::Bool(p)) => ProbeSource::BoolIn(p),
                None => {
                    let p = read_slot(&mut io, i, &v);
                    match v.var_type {
                        VarType::Real => ProbeSource::RealOut(p),
                        VarType::Integer => ProbeSource::IntOut(p),
                        VarType::Boolean => ProbeSource::BoolOut(p),
                        VarType::String => ProbeSource::StrOut(p),
                    }
                }
            };
            probes.push(Probe { slave: i, source });
            columns.push(Column {
                slave: i,
                fmu: slaves[i].instance_name().to_string(),
                name: v.name.clone(),
                var_type: v.var_type,
                csv,
            });
        }
        let row = columns
            .iter()
            .map(|c| match c.var_type {
                VarType::Real => Value::Real(0.0),
                VarType::Integer => Value::Integer(0),
                VarType::Boolean => Value::Boolean(false),
                VarType::String => Value::String(String::new()),
            })
            .collect();

        let mut x = Exchange::flatten(io);
        // A constant signal is set in initialization mode and then stays in `rin`.
        let mut at = vec![0];
        let mut kept = Vec::new();
        for i in 0..x.signaled_at.len() - 1 {
            for &(d, g) in &x.signaled[x.signaled_at[i]..x.signaled_at[i + 1]] {
                if !matches!(signals[g], Signal::Constant(_)) {
                    kept.push((d, g));
                }
            }
            at.push(kept.len());
        }
        x.signaled = kept;
        x.signaled_at = at;
        for line in &mut lines {
            line.source = x.rout_at[line.sender] + line.slot;
        }
        for p in &mut probes {
            let i = p.slave;
            p.source = match p.source {
                ProbeSource::RealIn(k) => ProbeSource::RealIn(x.rin_at[i] + k),
                ProbeSource::RealOut(k) => ProbeSource::RealOut(x.rout_at[i] + k),
                ProbeSource::IntIn(k) => ProbeSource::IntIn(x.iin_at[i] + k),
                ProbeSource::IntOut(k) => ProbeSource::IntOut(x.iout_at[i] + k),
                ProbeSource::BoolIn(k) => ProbeSource::BoolIn(x.bin_at[i] + k),
                ProbeSource::BoolOut(k) => ProbeSource::BoolOut(x.bout_at[i] + k),
                ProbeSource::StrOut(k) => ProbeSource::StrOut(k),
            };
        }
        Ok(Simulation {
            slaves,
            x,
            lines,
            profiles,
            signals,
            signal_fields,
            order,
            scheme: s.coupling.scheme,
            t0,
            h,
            n_steps,
            k: 0,
            before_init,
            init_inputs,
            columns,
            probes,
            row,
            recording: true,
            connections,
            stop_time: s.stop_time,
            broken: vec![false; s.fmus.len()],
        })
    }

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
        for sv in &self.before_init {
            set_value(self.slaves[sv.slave].as_mut(), sv.vr, &sv.value).map_err(|e| {
                if matches!(e.status, FailStatus::Error | FailStatus::Fatal) {
                    self.broken[sv.slave] = true;
                }
                RunError::Load(format!(
                    "FMU '{}' refused {} = {} ({}; from {}){}",
                    self.slaves[sv.slave].instance_name(),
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
        for sv in &self.init_inputs {
            set_value(self.slaves[sv.slave].as_mut(), sv.vr, &sv.value).map_err(|e| {
                if matches!(e.status, FailStatus::Error | FailStatus::Fatal) {
                    self.broken[sv.slave] = true;
                }
                RunError::Load(format!(
                    "FMU '{}' refused start value {} = {} ({}; from {})",
                    self.slaves[sv.slave].instance_name(),
                    sv.name,
                    sv.value,
                    e.call,
                    sv.field
                ))
            })?;
        }
        // Driven inputs in coupling order, from the senders' values in initialization
        // mode; delayed connections start from the same value (the history before t0).
        for oi in 0..self.order.len() {
            let i = self.order[oi];
            for n in self.x.rin_at[i]..self.x.rin_at[i + 1] {
                let v = match self.x.rsrc[n] {
                    RealSource::Signal(g) => self.eval_signal(g, t0)?,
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

    fn eval_signal(&self, g: usize, t: f64) -> Result<f64, SimError> {
        self.signals[g].eval(t).map_err(|message| SimError::Signal {
            field: self.signal_fields[g].clone(),
            time: t,
            message,
        })
    }

    /// Value of delay line `l` now (the sender's newest sample is its current time).
    fn read_line(&mut self, l: usize) -> Result<f64, SimError> {
        let line = &self.lines[l];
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
                    if !tau.is_finite() || tau < 0.0 {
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
            r = s.set_real(&x.rin_vrs[a..b], &x.rin[a..b]);
        }
        let (a, b) = (x.iin_at[i], x.iin_at[i + 1]);
        if r.is_ok() && a < b {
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
        for (c, p) in self.probes.iter().enumerate() {
            let is_input = matches!(
                p.source,
                ProbeSource::RealIn(_) | ProbeSource::IntIn(_) | ProbeSource::BoolIn(_)
            );
            match inputs_of {
                Some(i) if !(is_input && p.slave == i) => continue,
                None if is_input => continue,
                _ => {}
            }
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

    /// `fmi2Terminate` on every FMU (after a complete or a failed run) except those that
    /// returned fmi2Error/fmi2Fatal (the standard allows only freeing them); errors are
    /// returned as sentences.
    pub fn terminate(&mut self) -> Vec<String> {
        let mut errs = Vec::new();
        for (s, broken) in self.slaves.iter_mut().zip(&self.broken) {
            if *broken {
                continue;
            }
            if let Err(e) = s.terminate() {
                errs.push(format!("FMU '{}': {e}", s.instance_name()));
            }
        }
        errs
    }
}

fn parse_delay(
    sc: &LoadedScenario,
    field: &str,
    d: &serde_json::Value,
) -> Result<DelaySpec, RunError> {
    let err = |m: String| RunError::from(sc.field_error(field, m));
    let check_expr = |text: &str| TimeExpr::parse(text).map_err(&err);
    match d {
        serde_json::Value::Number(n) => {
            let x = n.as_f64().unwrap_or(f64::NAN);
            if !x.is_finite() || x < 0.0 {
                return Err(err(format!("a delay must be >= 0 s, got {d}")));
            }
            Ok(DelaySpec::Expr {
                expr: check_expr(&format!("{x:?}"))?,
                max_delay: Some(x),
            })
        }
        serde_json::Value::String(s) => Ok(DelaySpec::Expr {
            expr: check_expr(s)?,
            max_delay: None,
        }),
        serde_json::Value::Object(o) => {
            for k in o.keys() {
                if !["steps", "expr", "max_delay"].contains(&k.as_str()) {
                    return Err(err(format!("unknown key \"{k}\" (expected \"steps\", or \"expr\" with optional \"max_delay\")")));
                }
            }
            match (o.get("steps"), o.get("expr")) {
                (Some(n), None) => {
                    if o.contains_key("max_delay") {
                        return Err(err("\"max_delay\" goes with \"expr\", not \"steps\"".into()));
                    }
                    n.as_u64()
                        .map(DelaySpec::Steps)
                        .ok_or_else(|| err(format!("\"steps\" must be a whole number >= 0, got {n}")))
                }
                (None, Some(serde_json::Value::String(s))) => {
                    let max_delay = match o.get("max_delay") {
                        None => None,
                        Some(m) => match m.as_f64() {
                            Some(x) if x >= 0.0 && x.is_finite() => Some(x),
                            _ => return Err(err(format!("\"max_delay\" must be a number of seconds >= 0, got {m}"))),
                        },
                    };
                    Ok(DelaySpec::Expr {
                        expr: check_expr(s)?,
                        max_delay,
                    })
                }
                (None, Some(e)) => Err(err(format!("\"expr\" must be a string, got {e}"))),
                _ => Err(err("give exactly one of \"steps\" and \"expr\"".into())),
            }
        }
        _ => Err(err(format!(
            "{d} is not a delay: give seconds (a number), an expression of t (a string), {{\"steps\": n}} or {{\"expr\": ..., \"max_delay\": s}}"
        ))),
    }
}

/// Largest value of a delay expression at the communication points of the run (the
/// points where it is evaluated), refusing negative or non-finite values.
fn sample_max(
    sc: &LoadedScenario,
    field: &str,
    e: &TimeExpr,
    t0: f64,
    h: f64,
    n: u64,
) -> Result<f64, RunError> {
    let mut max = 0.0f64;
    for k in 0..=n {
        let t = t0 + k as f64 * h;
        let tau = e.eval(t).map_err(|m| sc.field_error(field, m))?;
        if !tau.is_finite() || tau < 0.0 {
            return Err(sc
                .field_error(
                    field,
                    format!(
                        "\"{}\" gives {tau} s at t = {t}; a delay must be finite and >= 0",
                        e.text()
                    ),
                )
                .into());
        }
        max = max.max(tau);
    }
    Ok(max)
}

fn parse_signal(
    sc: &LoadedScenario,
    gi: usize,
    g: &super::scenario::SignalSpec,
) -> Result<Signal, RunError> {
    let field = format!("signals[{gi}]");
    let n = usize::from(g.value.is_some())
        + usize::from(g.expr.is_some())
        + usize::from(g.table.is_some());
    if n != 1 {
        return Err(sc
            .field_error(&field, "give exactly one of \"value\", \"expr\", \"table\"")
            .into());
    }
    if g.interpolation.is_some() && g.table.is_none() {
        return Err(sc
            .field_error(
                format!("{field}.interpolation"),
                "only a table has an interpolation",
            )
            .into());
    }
    if let Some(v) = g.value {
        return Ok(Signal::Constant(v));
    }
    if let Some(e) = &g.expr {
        return TimeExpr::parse(e)
            .map(Signal::Expr)
            .map_err(|m| sc.field_error(format!("{field}.expr"), m).into());
    }
    let interp = match g.interpolation.as_deref() {
        None | Some("linear") => Interpolation::Linear,
        Some("step") => Interpolation::Step,
        Some(other) => {
            return Err(sc
                .field_error(
                    format!("{field}.interpolation"),
                    format!("\"{other}\" is not \"linear\" or \"step\""),
                )
                .into())
        }
    };
    Signal::table(g.table.as_ref().unwrap(), interp)
        .map_err(|m| sc.field_error(format!("{field}.table"), m).into())
}
