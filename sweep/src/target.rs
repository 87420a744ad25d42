//! Targets: where an axis value goes in the scenario. Each target is resolved once
//! against the base scenario and the master's catalog into leaf JSON pointers (so two
//! axes writing the same place are found by comparing pointers) and a value type.

use crate::runner::{Catalog, VarType};
use crate::spec::{self, SignalOp, TargetSpec};
use serde_json::Value;

/// A resolved target.
#[derive(Debug, Clone)]
pub struct Write {
    /// Human name, e.g. `parameter plant.v`.
    pub what: String,
    pub leaves: Vec<Leaf>,
    /// Type the written value must have (after `expr`/`format`).
    pub var_type: VarType,
    pub expr: Option<evalexpr::Node>,
    pub format: Option<String>,
}

#[derive(Debug, Clone)]
pub struct Leaf {
    /// RFC 6901 pointer into the scenario.
    pub pointer: String,
    pub op: LeafOp,
}

#[derive(Debug, Clone, PartialEq)]
pub enum LeafOp {
    /// Set the value at the pointer (creating the last key of an object).
    Set,
    /// Replace the signal object at the pointer by a constant (`value`) or, with a string,
    /// an expression (`expr`).
    SignalConst,
    /// Multiply / add to the number at the pointer.
    Scale,
    Offset,
    /// Wrap the expression string at the pointer: `(e)*(x)` or `(e)+(x)`.
    ScaleExpr,
    OffsetExpr,
}

fn esc(s: &str) -> String {
    s.replace('~', "~0").replace('/', "~1")
}

/// Is `a` the same place as `b`, or inside it, or around it?
pub fn overlaps(a: &str, b: &str) -> bool {
    let sa: Vec<&str> = a.split('/').collect();
    let sb: Vec<&str> = b.split('/').collect();
    sa.iter().zip(&sb).all(|(x, y)| x == y)
}

fn nearest(name: &str, candidates: &[String]) -> String {
    let mut scored: Vec<(usize, &String)> = candidates
        .iter()
        .map(|c| {
            (
                strsim::levenshtein(&name.to_lowercase(), &c.to_lowercase()),
                c,
            )
        })
        .collect();
    scored.sort();
    let near: Vec<&str> = scored.iter().take(3).map(|(_, c)| c.as_str()).collect();
    if near.is_empty() {
        "none".into()
    } else {
        near.join(", ")
    }
}

/// Nearest names from a list, for error messages.
pub fn nearest_names(name: &str, candidates: &[String]) -> String {
    nearest(name, candidates)
}

fn split_ref(r: &str) -> Result<(&str, &str), String> {
    match r.split_once('.') {
        Some((a, b)) if !a.is_empty() && !b.is_empty() => Ok((a, b)),
        _ => Err(format!("\"{r}\" is not of the form \"fmu.variable\"")),
    }
}

fn fmu_index(base: &Value, cat: &Catalog, fmu: &str) -> Result<usize, String> {
    let names: Vec<String> = cat.fmus.iter().map(|f| f.name.clone()).collect();
    let fmus = base.get("fmus").and_then(Value::as_array);
    fmus.and_then(|a| {
        a.iter()
            .position(|f| f.get("name").and_then(Value::as_str) == Some(fmu))
    })
    .ok_or_else(|| {
        format!(
            "\"{fmu}\" is not an FMU of the base scenario (nearest: {})",
            nearest(fmu, &names)
        )
    })
}

/// The entries of the base scenario's list `key` (`signals`, `connections`).
fn entries(base: &Value, key: &str) -> Vec<Value> {
    base.get(key)
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default()
}

/// The index of the entry (a `kind`) into input `to`.
fn position_into(entries: &[Value], to: &str, kind: &str) -> Result<usize, String> {
    let to_of = |e: &Value| e.get("to").and_then(Value::as_str).map(String::from);
    entries
        .iter()
        .position(|e| to_of(e).as_deref() == Some(to))
        .ok_or_else(|| {
            let tos: Vec<String> = entries.iter().filter_map(to_of).collect();
            format!(
                "the base scenario has no {kind} into \"{to}\" ({kind}s into: {})",
                nearest(to, &tos)
            )
        })
}

/// Resolve `t` against the base scenario. Errors are messages for the target's field.
pub fn resolve(t: &TargetSpec, base: &Value, cat: &Catalog) -> Result<Write, String> {
    spec::exactly_one!(t; parameter, start, signal, delay, stop_time, pointer)?;
    if t.expr.is_some() && t.format.is_some() {
        return Err("give `expr` or `format`, not both".into());
    }
    if t.signal.is_none() && (t.op.is_some() || t.rows.is_some()) {
        return Err("`op` and `rows` apply to `signal` targets only".into());
    }
    let expr = match &t.expr {
        Some(e) => {
            let node = evalexpr::build_operator_tree::<evalexpr::DefaultNumericTypes>(e)
                .map_err(|err| format!("`expr` \"{e}\": {err}"))?;
            if let Some(v) = node.iter_variable_identifiers().find(|v| *v != "x") {
                return Err(format!(
                    "`expr` \"{e}\" reads \"{v}\"; it may only read the axis value `x`"
                ));
            }
            Some(node)
        }
        None => None,
    };
    if let Some(f) = &t.format {
        if !f.contains("{x}") {
            return Err(format!("`format` \"{f}\" does not contain `{{x}}`"));
        }
    }
    let text_out = t.format.is_some();
    let (what, leaves, var_type) = if let Some(r) = t.parameter.as_ref().or(t.start.as_ref()) {
        let is_param = t.parameter.is_some();
        let (fmu, var) = split_ref(r)?;
        let i = fmu_index(base, cat, fmu)?;
        let f = cat
            .fmu(fmu)
            .ok_or_else(|| format!("no catalog for FMU \"{fmu}\""))?;
        let wanted = |c: &str| {
            if is_param {
                c == "parameter"
            } else {
                c != "parameter" && c != "calculatedParameter" && c != "independent"
            }
        };
        let candidates: Vec<String> = f
            .variables
            .iter()
            .filter(|v| wanted(&v.causality))
            .map(|v| v.name.clone())
            .collect();
        let v = f.variables.iter().find(|v| v.name == var).ok_or_else(|| {
            format!(
                "FMU \"{fmu}\" has no variable \"{var}\" (nearest {}: {})",
                if is_param { "parameters" } else { "variables" },
                nearest(var, &candidates)
            )
        })?;
        if !wanted(&v.causality) {
            return Err(format!(
                "\"{r}\" has causality {}; {} (nearest: {})",
                v.causality,
                if is_param {
                    "`parameter` targets need a parameter, use `start` for other variables"
                } else {
                    "use `parameter` for parameters"
                },
                nearest(var, &candidates)
            ));
        }
        let section = if is_param { "parameters" } else { "start" };
        (
            format!("{section} {r}"),
            vec![Leaf {
                pointer: format!("/fmus/{i}/{section}/{}", esc(var)),
                op: LeafOp::Set,
            }],
            v.var_type,
        )
    } else if let Some(r) = &t.signal {
        let signals = entries(base, "signals");
        let j = position_into(&signals, r, "signal")?;
        let s = &signals[j];
        let op = t.op.unwrap_or(SignalOp::Set);
        let base_ptr = format!("/signals/{j}");
        let leaves = match (op, &t.rows) {
            (SignalOp::Set, None) => vec![Leaf {
                pointer: base_ptr,
                op: LeafOp::SignalConst,
            }],
            (SignalOp::Set, Some(rows)) => {
                let table = s.get("table").and_then(Value::as_array).ok_or_else(|| {
                    format!(
                        "`rows` needs a signal with a `table`; the signal into \"{r}\" has none"
                    )
                })?;
                if rows.is_empty() {
                    return Err("`rows` is empty".into());
                }
                let mut out = Vec::new();
                for &row in rows {
                    if row >= table.len() {
                        return Err(format!(
                            "row {row} is beyond the table of the signal into \"{r}\" ({} rows)",
                            table.len()
                        ));
                    }
                    out.push(Leaf {
                        pointer: format!("{base_ptr}/table/{row}/1"),
                        op: LeafOp::Set,
                    });
                }
                out
            }
            (_, Some(_)) => return Err("`rows` goes with `op` \"set\" only".into()),
            (op, None) => {
                let (num, text) = if op == SignalOp::Scale {
                    (LeafOp::Scale, LeafOp::ScaleExpr)
                } else {
                    (LeafOp::Offset, LeafOp::OffsetExpr)
                };
                if let Some(table) = s.get("table").and_then(Value::as_array) {
                    (0..table.len())
                        .map(|row| Leaf {
                            pointer: format!("{base_ptr}/table/{row}/1"),
                            op: num.clone(),
                        })
                        .collect()
                } else if s.get("value").is_some() {
                    vec![Leaf {
                        pointer: format!("{base_ptr}/value"),
                        op: num,
                    }]
                } else {
                    vec![Leaf {
                        pointer: format!("{base_ptr}/expr"),
                        op: text,
                    }]
                }
            }
        };
        if text_out && leaves.iter().any(|l| l.op != LeafOp::SignalConst) {
            return Err("`format` on a signal needs `op` \"set\" without `rows`".into());
        }
        (
            format!("signal {r}"),
            leaves,
            if text_out {
                VarType::String
            } else {
                VarType::Real
            },
        )
    } else if let Some(d) = &t.delay {
        let names = d.names();
        if names.is_empty() {
            return Err("`delay` lists no connection".into());
        }
        let conns = entries(base, "connections");
        let mut leaves = Vec::new();
        for n in &names {
            let c = position_into(&conns, n, "connection")?;
            leaves.push(Leaf {
                pointer: format!("/connections/{c}/delay"),
                op: LeafOp::Set,
            });
        }
        (
            format!("delay into {}", names.join(", ")),
            leaves,
            if text_out {
                VarType::String
            } else {
                VarType::Real
            },
        )
    } else if let Some(on) = t.stop_time {
        if !on {
            return Err("`stop_time` must be true".into());
        }
        (
            "stop_time".into(),
            vec![Leaf {
                pointer: "/stop_time".into(),
                op: LeafOp::Set,
            }],
            VarType::Real,
        )
    } else {
        let p = t.pointer.clone().unwrap_or_default();
        if !p.starts_with('/') {
            return Err(format!("pointer \"{p}\" must start with '/'"));
        }
        let (parent, _) = p.rsplit_once('/').unwrap_or(("", ""));
        if base.pointer(&p).is_none() && !base.pointer(parent).is_some_and(Value::is_object) {
            return Err(format!(
                "pointer \"{p}\" matches nothing in the base scenario (nor does its parent \"{parent}\" name an object)"
            ));
        }
        let ty = match base.pointer(&p) {
            Some(Value::String(_)) => VarType::String,
            Some(Value::Bool(_)) => VarType::Boolean,
            _ if text_out => VarType::String,
            _ => VarType::Real,
        };
        (
            format!("pointer {p}"),
            vec![Leaf {
                pointer: p,
                op: LeafOp::Set,
            }],
            ty,
        )
    };
    if text_out && var_type != VarType::String {
        return Err(format!(
            "`format` writes a string, but {what} is {var_type}"
        ));
    }
    Ok(Write {
        what,
        leaves,
        var_type,
        expr,
        format: t.format.clone(),
    })
}

/// Shortest text of a JSON number or value, as results.csv shows it.
pub fn cell(v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::String(s) => s.clone(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.to_string()
            } else if let Some(u) = n.as_u64() {
                u.to_string()
            } else {
                fmt_f64(n.as_f64().unwrap_or(f64::NAN))
            }
        }
        other => other.to_string(),
    }
}

/// Shortest round-trip text of a float (`40` for 40.0).
pub fn fmt_f64(x: f64) -> String {
    format!("{x}")
}

impl Write {
    /// The value to write for axis value `x`, typed. Errors say why `x` does not fit.
    pub fn value_for(&self, x: &Value) -> Result<Value, String> {
        let v = if let Some(node) = &self.expr {
            let xf = x
                .as_f64()
                .ok_or_else(|| format!("`expr` needs a number, got {x}"))?;
            let mut ctx = evalexpr::HashMapContext::<evalexpr::DefaultNumericTypes>::new();
            evalexpr::ContextWithMutableVariables::set_value(
                &mut ctx,
                "x".into(),
                evalexpr::Value::Float(xf),
            )
            .map_err(|e| e.to_string())?;
            let r = node
                .eval_with_context(&ctx)
                .map_err(|e| format!("`expr` at x = {xf}: {e}"))?;
            let f = match r {
                evalexpr::Value::Float(f) => f,
                evalexpr::Value::Int(i) => i as f64,
                other => return Err(format!("`expr` at x = {xf} gave {other}, not a number")),
            };
            json_f64(f)?
        } else if let Some(f) = &self.format {
            Value::String(f.replace("{x}", &cell(x)))
        } else {
            x.clone()
        };
        match (self.var_type, &v) {
            (VarType::Real, Value::Number(n)) => {
                if n.as_f64().is_some_and(f64::is_finite) {
                    Ok(v)
                } else {
                    Err(format!("{v} is not a finite number"))
                }
            }
            (VarType::Integer, Value::Number(n)) => {
                if n.is_i64() || n.is_u64() {
                    Ok(v)
                } else {
                    let f = n.as_f64().unwrap_or(f64::NAN);
                    if f.fract() == 0.0 && f.abs() <= i32::MAX as f64 {
                        Ok(Value::from(f as i64))
                    } else {
                        Err(format!(
                            "{v} is not a whole number; {} is Integer",
                            self.what
                        ))
                    }
                }
            }
            (VarType::Boolean, Value::Bool(_)) | (VarType::String, Value::String(_)) => Ok(v),
            (t, _) => Err(format!("{v} does not fit {}, which is {t}", self.what)),
        }
    }

    /// Write axis value `x` into `scn`.
    pub fn apply(&self, scn: &mut Value, x: &Value) -> Result<(), String> {
        let v = self.value_for(x)?;
        for leaf in &self.leaves {
            apply_leaf(scn, leaf, &v)?;
        }
        Ok(())
    }

    /// Pointers this target writes.
    pub fn pointers(&self) -> impl Iterator<Item = &str> {
        self.leaves.iter().map(|l| l.pointer.as_str())
    }
}

fn json_f64(f: f64) -> Result<Value, String> {
    serde_json::Number::from_f64(f)
        .map(Value::Number)
        .ok_or_else(|| format!("{f} is not a finite number"))
}

fn apply_leaf(scn: &mut Value, leaf: &Leaf, v: &Value) -> Result<(), String> {
    let p = &leaf.pointer;
    match leaf.op {
        LeafOp::Set => {
            // Missing object keys on the way are created (an FMU without `parameters`).
            let mut cur = scn;
            let segs: Vec<String> = p
                .split('/')
                .skip(1)
                .map(|k| k.replace("~1", "/").replace("~0", "~"))
                .collect();
            for (i, key) in segs.iter().enumerate() {
                let last = i + 1 == segs.len();
                cur = match cur {
                    Value::Object(m) => m.entry(key.clone()).or_insert_with(|| {
                        if last {
                            Value::Null
                        } else {
                            Value::Object(Default::default())
                        }
                    }),
                    Value::Array(a) => key
                        .parse::<usize>()
                        .ok()
                        .and_then(|k| a.get_mut(k))
                        .ok_or_else(|| format!("{p} is not in the scenario"))?,
                    _ => return Err(format!("{p} is not in the scenario")),
                };
            }
            *cur = v.clone();
            Ok(())
        }
        LeafOp::SignalConst => {
            let s = scn
                .pointer_mut(p)
                .and_then(Value::as_object_mut)
                .ok_or_else(|| format!("{p} is not a signal"))?;
            for k in ["value", "expr", "table", "interpolation"] {
                s.remove(k);
            }
            let key = if v.is_string() { "expr" } else { "value" };
            s.insert(key.into(), v.clone());
            Ok(())
        }
        LeafOp::Scale | LeafOp::Offset | LeafOp::ScaleExpr | LeafOp::OffsetExpr => {
            let slot = scn
                .pointer_mut(p)
                .ok_or_else(|| format!("{p} is not in the scenario"))?;
            let by = |v: &Value| v.as_f64().ok_or_else(|| format!("{v} is not a number"));
            let scale = matches!(leaf.op, LeafOp::Scale | LeafOp::ScaleExpr);
            if let LeafOp::Scale | LeafOp::Offset = leaf.op {
                let a = slot
                    .as_f64()
                    .ok_or_else(|| format!("{p} is {slot}, not a number"))?;
                let b = by(v)?;
                *slot = json_f64(if scale { a * b } else { a + b })?;
            } else {
                let e = slot
                    .as_str()
                    .ok_or_else(|| format!("{p} is {slot}, not an expression"))?;
                let b = by(v)?;
                let sym = if scale { '*' } else { '+' };
                // A float literal, so evalexpr never divides or multiplies as integers.
                let lit = if b.fract() == 0.0 && b.abs() < 1e15 {
                    format!("{b:.1}")
                } else {
                    fmt_f64(b)
                };
                *slot = Value::String(format!("({e}){sym}({lit})"));
            }
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::runner::{FmuVars, VarInfo};
    use serde_json::json;

    fn cat() -> Catalog {
        let var = |n: &str, c: &str, t| VarInfo {
            name: n.into(),
            causality: c.into(),
            var_type: t,
        };
        Catalog {
            fmus: vec![FmuVars {
                name: "plant".into(),
                variables: vec![
                    var("v", "parameter", VarType::Real),
                    var("road_seed", "parameter", VarType::Integer),
                    var("m_s", "input", VarType::Real),
                    var("delta", "output", VarType::Real),
                ],
            }],
            summary_shape: json!({}),
        }
    }

    fn base() -> Value {
        json!({
            "fmus": [{"name": "plant", "path": "p.fmu", "parameters": {"v": 40.0}}],
            "stop_time": 20.0,
            "connections": [{"from": "c.u", "to": "plant.u", "delay": "tau3"}],
            "signals": [{"to": "plant.m_s", "table": [[0, 300], [4, 300], [4.5, 330]]},
                        {"to": "plant.d_n", "expr": "0.018*math::cos(0.01*t)"}]
        })
    }

    fn target(j: Value) -> TargetSpec {
        serde_json::from_value(j).unwrap()
    }

    /// The target `j` resolved against `base()`.
    fn resolved(j: Value) -> Result<Write, String> {
        resolve(&target(j), &base(), &cat())
    }

    #[test]
    fn parameter_target_writes_the_fmu_parameter() {
        let w = resolved(json!({"parameter": "plant.v"})).unwrap();
        let mut s = base();
        w.apply(&mut s, &json!(90)).unwrap();
        assert_eq!(s["fmus"][0]["parameters"]["v"], json!(90));
        // An FMU without a `parameters` object gets one.
        let w = resolved(json!({"start": "plant.m_s"})).unwrap();
        w.apply(&mut s, &json!(300)).unwrap();
        assert_eq!(s["fmus"][0]["start"], json!({"m_s": 300}));
    }

    #[test]
    fn unknown_parameter_offers_the_nearest_names() {
        let e = resolved(json!({"parameter": "plant.road_sed"})).unwrap_err();
        assert!(
            e.contains("\"road_sed\"") && e.contains("nearest parameters: road_seed"),
            "{e}"
        );
        let e = resolved(json!({"parameter": "plnt.v"})).unwrap_err();
        assert!(e.contains("nearest: plant"), "{e}");
        let e = resolved(json!({"parameter": "plant.m_s"})).unwrap_err();
        assert!(e.contains("causality input"), "{e}");
    }

    #[test]
    fn integer_target_refuses_a_fraction() {
        let w = resolved(json!({"parameter": "plant.road_seed"})).unwrap();
        assert_eq!(w.value_for(&json!(3.0)).unwrap(), json!(3));
        assert!(w
            .value_for(&json!(3.5))
            .unwrap_err()
            .contains("whole number"));
    }

    /// The base scenario with the target `t` resolved and given the value `x`.
    fn applied(t: Value, x: Value) -> Value {
        let mut s = base();
        let w = resolve(&target(t), &s, &cat()).unwrap();
        w.apply(&mut s, &x).unwrap();
        s
    }

    #[test]
    fn signal_ops_set_rows_scale_and_offset() {
        let s = applied(json!({"signal": "plant.m_s", "rows": [2]}), json!(360.0));
        assert_eq!(
            s["signals"][0]["table"],
            json!([[0, 300], [4, 300], [4.5, 360.0]])
        );

        let s = applied(
            json!({"signal": "plant.m_s", "op": "offset", "expr": "x - 300"}),
            json!(280),
        );
        assert_eq!(
            s["signals"][0]["table"],
            json!([[0, 280.0], [4, 280.0], [4.5, 310.0]])
        );

        let s = applied(json!({"signal": "plant.d_n", "op": "scale"}), json!(2));
        assert_eq!(
            s["signals"][1]["expr"],
            json!("(0.018*math::cos(0.01*t))*(2.0)")
        );

        let s = applied(json!({"signal": "plant.m_s"}), json!(310));
        assert_eq!(s["signals"][0], json!({"to": "plant.m_s", "value": 310}));
    }

    #[test]
    fn delay_target_with_format_writes_an_expression() {
        let s = applied(
            json!({"delay": "plant.u", "format": "0.03 + {x}*0.005*math::cos(pi*t)"}),
            json!(1.5),
        );
        assert_eq!(
            s["connections"][0]["delay"],
            json!("0.03 + 1.5*0.005*math::cos(pi*t)")
        );
        let e = resolved(json!({"delay": "plant.w"})).unwrap_err();
        assert!(e.contains("plant.u"), "{e}");
    }

    #[test]
    fn overlapping_pointers_are_found() {
        assert!(overlaps("/signals/0", "/signals/0/table/2/1"));
        assert!(overlaps("/fmus/0/parameters/v", "/fmus/0/parameters/v"));
        assert!(!overlaps("/fmus/0/parameters/v", "/fmus/0/parameters/vv"));
        assert!(!overlaps("/signals/0/table/1/1", "/signals/0/table/2/1"));
    }

    #[test]
    fn exactly_one_kind_is_required() {
        let e = resolved(json!({"parameter": "plant.v", "stop_time": true})).unwrap_err();
        assert!(e.contains("exactly one"), "{e}");
    }
}
