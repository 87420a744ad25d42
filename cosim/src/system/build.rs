//! Resolving a [`SystemStructure`] against the loaded slaves: names to value references,
//! exchange slots, delay lines, probes.

use super::{step_count, SignalSpec, SystemStructure};
use crate::algorithm::{
    seconds_to_steps, Column, ConnectionInfo, DelayLine, DelayMode, DelaySpec, Exchange, Line,
    LineKind, Probe, ProbeSource, Profile, RealSource, Simulation, SlaveIo, StartValue, Value,
};
use crate::error::RunError;
use crate::expr::TimeExpr;
use crate::scenario::{split_ref, Scheme};
use crate::signal::{Interpolation, Signal};
use crate::slave::{nearest_names, Causality, Slave, VarType, VariableInfo};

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

/// Resolves `"fmu.var"` references against the loaded slaves.
struct Resolver<'a> {
    sc: &'a SystemStructure,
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
    /// Resolve `sc` against `slaves` (one per `sc.slaves`, same order). Every name is
    /// checked here, before any FMU call.
    pub fn build(sc: &SystemStructure, slaves: Vec<Box<dyn Slave>>) -> Result<Self, RunError> {
        let s = sc;
        assert_eq!(slaves.len(), s.slaves.len(), "one slave per FMU entry");
        sc.check()?;
        let n_steps = step_count(s.start_time, s.stop_time, s.step)
            .map_err(|m| sc.field_error("stop_time", m))?;
        let h = s.step;
        let t0 = s.start_time;
        let order: Vec<usize> = match &s.coupling.order {
            Some(o) => o
                .iter()
                .map(|n| {
                    s.slaves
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
            for (field, name, v, wanted, rule) in [
                (
                    &ff,
                    &c.from,
                    &sv,
                    Causality::Output,
                    "only outputs can be connected from",
                ),
                (
                    &ft,
                    &c.to,
                    &dv,
                    Causality::Input,
                    "only inputs can be connected to",
                ),
            ] {
                if v.causality != wanted {
                    return Err(sc
                        .field_error(
                            field,
                            format!("\"{name}\" has causality {}; {rule}", v.causality),
                        )
                        .into());
                }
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
                None => None,
                Some(d) => Some(d.resolve().map_err(|m| {
                    RunError::from(sc.field_error(format!("connections[{ci}].delay"), m))
                })?),
            };
            let d = match sv.var_type {
                VarType::Real => {
                    let src = match delay {
                        None => RealSource::Output { slave: si, slot },
                        Some(spec) => {
                            let field = format!("connections[{ci}].delay");
                            let (kind, max_steps, mode) = match &spec {
                                DelaySpec::Steps(n) => {
                                    (LineKind::Steps(*n), *n as f64, DelayMode::Exact)
                                }
                                DelaySpec::Expr { expr, mode, .. } => {
                                    let max_s = spec
                                        .max_seconds(t0, h, n_steps)
                                        .map_err(|m| sc.field_error(&field, m))?;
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
                                    (LineKind::Profile(p), seconds_to_steps(max_s, h), *mode)
                                }
                            };
                            let delay = DelayLine::new(max_steps, mode);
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
        for (i, f) in s.slaves.iter().enumerate() {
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
        {
            for (field, item) in &s.observed {
                let (i, v) = r.var(field, item)?;
                if v.var_type != VarType::Real {
                    return Err(sc
                        .field_error(
                            field,
                            format!(
                                "\"{item}\" is {}; observers read Real variables only",
                                v.var_type
                            ),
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
        let probe_passes = crate::algorithm::probe_passes(&probes, s.slaves.len());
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
            probe_passes,
            row,
            recording: true,
            connections,
            stop_time: s.stop_time,
            broken: vec![false; s.slaves.len()],
            initialized: vec![false; s.slaves.len()],
        })
    }
}

/// Largest value of a delay expression at the communication points of the run (the
/// points where it is evaluated), refusing negative or non-finite values.
fn parse_signal(sc: &SystemStructure, gi: usize, g: &SignalSpec) -> Result<Signal, RunError> {
    let field = format!("signals[{gi}]");
    let n = usize::from(g.value.is_some())
        + usize::from(g.expr.is_some())
        + usize::from(g.table.is_some())
        + usize::from(g.custom.is_some());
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
    if let Some(c) = &g.custom {
        return Ok(Signal::Custom(c.clone()));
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
