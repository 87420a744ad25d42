//! `claims.toml`: the claims and issue-13 targets as data, and their rows and verdicts
//! evaluated through the template environment.

use super::registry::*;
use super::*;

/// `claims.toml`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct Claims {
    /// Appended to a failing verdict's reason on the paper-literal connection.
    pub(super) literal_note: String,
    /// The paper's Table 3, per window (the template's `paper_t3`).
    pub(super) paper_table3: Vec<PaperWindow>,
    pub(super) claim: Vec<Claim>,
    /// Issue 13's targets for the gain presets.
    #[serde(default)]
    pub(super) target: Vec<Target>,
}

/// One window of the paper's Table 3: RMSE (mm) and RT (s) of the baseline, the proposed
/// law and the improvement (%); no RT where the paper prints "-".
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PaperWindow {
    pub(super) window: String,
    pub(super) rmse: [f64; 3],
    pub(super) rt: Option<[f64; 3]>,
}

/// `paper_table3` as the template indexes it: `(window, rmse x3, rt x3 or none)`.
pub(super) fn paper_rows(windows: &[PaperWindow]) -> J {
    let rows: Vec<Vec<J>> = windows
        .iter()
        .map(|w| {
            let rt =
                w.rt.map_or([J::from(()), J::from(()), J::from(())], |r| r.map(J::from));
            std::iter::once(J::from(w.window.as_str()))
                .chain(w.rmse.map(J::from))
                .chain(rt)
                .collect()
        })
        .collect();
    J::from(rows)
}

/// The `each` / `let` / `skip` part of a claim or a target.
pub(super) struct Scope<'a> {
    pub(super) id: &'a str,
    pub(super) each: &'a toml::Table,
    pub(super) lets: &'a toml::Table,
    pub(super) skip: Option<&'a str>,
}

impl Scope<'_> {
    /// The evaluation contexts: `base` with one value of `each` (if any) and the `let`
    /// names, in order; those where `skip` holds left out.
    pub(super) fn contexts(
        &self,
        env: &Environment,
        base: &BTreeMap<String, J>,
    ) -> Result<Vec<BTreeMap<String, J>>, Error> {
        let bindings: Vec<Option<(String, J)>> = match self.each.iter().next() {
            Some((k, toml::Value::Array(vs))) => vs
                .iter()
                .map(|v| Some((k.clone(), J::from_serialize(v))))
                .collect(),
            _ => vec![None],
        };
        let mut out = Vec::new();
        for b in bindings {
            let mut ctx = base.clone();
            ctx.extend(b);
            for (name, expr) in self.lets {
                let expr = expr
                    .as_str()
                    .ok_or_else(|| fail(format!("{}: let {name} is not text", self.id)))?;
                let v = eval(env, expr, &ctx)?;
                ctx.insert(name.clone(), v);
            }
            if let Some(s) = self.skip {
                if eval(env, s, &ctx)?.is_true() {
                    continue;
                }
            }
            out.push(ctx);
        }
        Ok(out)
    }
}

/// One of issue 13's targets (`[[target]]` in claims.toml): rows with the paper preset's
/// and the tuned preset's value, each tested by the row's `rule`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct Target {
    pub(super) id: String,
    pub(super) statement: String,
    /// Not run by any tune (other road seeds, fig6b, road C, 400 kg, the 200 s run).
    #[serde(default)]
    pub(super) held_out: bool,
    #[serde(default)]
    pub(super) each: toml::Table,
    #[serde(default, rename = "let")]
    pub(super) lets: toml::Table,
    pub(super) skip: Option<String>,
    pub(super) row: Vec<TargetRow>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TargetRow {
    /// Template; default: the statement on a row with a rule, empty on a detail row.
    pub(super) target: Option<String>,
    pub(super) measure: String,
    pub(super) runs: String,
    /// Expressions: the paper preset's value, the tuned preset's (a key, or a text).
    pub(super) cells: [String; 2],
    pub(super) decimals: usize,
    #[serde(default = "dash")]
    pub(super) missing: String,
    /// Expression of `x` (a cell's value; `preset` names the column): the target. A row
    /// with a rule gets a verdict per preset.
    pub(super) rule: Option<String>,
    /// `[condition, text]`: the first whose condition holds gives the note (`paper` and
    /// `tuned` are the verdicts' names).
    #[serde(default)]
    pub(super) reasons: Vec<[String; 2]>,
}

/// A target's verdict for one preset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TargetVerdict {
    Met,
    NotMet,
    NotMeasured,
}

impl TargetVerdict {
    pub fn text(self) -> &'static str {
        match self {
            TargetVerdict::Met => "met",
            TargetVerdict::NotMet => "not met",
            TargetVerdict::NotMeasured => "not measured",
        }
    }
    pub(super) fn name(self) -> &'static str {
        match self {
            TargetVerdict::Met => "met",
            TargetVerdict::NotMet => "not_met",
            TargetVerdict::NotMeasured => "not_measured",
        }
    }
}

/// A target row with a rule, as summary.json lists it.
#[derive(Debug, Clone, Serialize)]
pub struct TargetVerdictRow {
    pub id: String,
    pub target: String,
    pub held_out: bool,
    pub runs: String,
    pub measure: String,
    pub paper: String,
    pub tuned: String,
    /// `None` where the cell is a text (the comparison does not apply to that preset).
    pub verdict_paper: Option<TargetVerdict>,
    pub verdict_tuned: Option<TargetVerdict>,
    pub note: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct Claim {
    pub(super) id: String,
    pub(super) statement: String,
    #[serde(default)]
    pub(super) ride_height_only: bool,
    /// One variable and its values: the claim's rows once per value.
    #[serde(default)]
    pub(super) each: toml::Table,
    /// Named expressions, evaluated in order (registry keys, flags for the reasons).
    #[serde(default, rename = "let")]
    pub(super) lets: toml::Table,
    /// Expression: leave this value out (e.g. its runs are not in the plan).
    pub(super) skip: Option<String>,
    pub(super) row: Vec<Row>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct Row {
    /// Template; default: the statement on a verdict row, empty on a detail row.
    pub(super) claim: Option<String>,
    pub(super) measure: String,
    pub(super) runs: String,
    /// Expressions: without road, road B, road B low-pass (a key, or a text such as "n/a").
    pub(super) cells: [String; 3],
    pub(super) decimals: usize,
    #[serde(default = "dash")]
    pub(super) missing: String,
    /// Expression of `x`, the cell's value: the paper's bound. A row with a rule or a
    /// verdict gets a verdict (from the first two cells).
    pub(super) rule: Option<String>,
    /// Expression giving the verdict's name, where the two-road rule does not fit.
    pub(super) verdict: Option<String>,
    /// `[condition, text]`: the first whose condition holds gives the reason (`verdict`
    /// is the verdict's name).
    #[serde(default)]
    pub(super) reasons: Vec<[String; 2]>,
}

pub(super) fn eval(env: &Environment, expr: &str, ctx: &BTreeMap<String, J>) -> Result<J, Error> {
    env.compile_expression(expr)?
        .eval(ctx)
        .map_err(|e| fail(format!("report: `{expr}`: {e:#}")))
}

/// A row's cells evaluated (keys or texts) and as printed (not recorded: the template
/// prints and records them).
pub(super) fn row_cells(
    env: &Environment,
    reg: &Reg,
    ctx: &BTreeMap<String, J>,
    exprs: &[String],
    decimals: usize,
    missing: &str,
) -> Result<(Vec<J>, Vec<String>), Error> {
    let cells = exprs
        .iter()
        .map(|e| eval(env, e, ctx))
        .collect::<Result<Vec<_>, _>>()?;
    let texts = cells
        .iter()
        .map(|x| reg.text(x, decimals, missing, false))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((cells, texts))
}

/// The text of the first `[condition, text]` whose condition holds ("" if none).
pub(super) fn first_reason(
    env: &Environment,
    reasons: &[[String; 2]],
    ctx: &BTreeMap<String, J>,
) -> Result<String, Error> {
    for [when, text] in reasons {
        if eval(env, when, ctx)?.is_true() {
            return env.render_str(text, ctx);
        }
    }
    Ok(String::new())
}

/// The targets tables' rows from `claims.toml` (tuning cases, then held-out cases).
pub(super) fn target_rows(
    env: &Environment,
    reg: &Reg,
    quick: bool,
    claims: &Claims,
    paper_t3: &J,
) -> Result<(Vec<J>, Vec<TargetVerdictRow>), Error> {
    let mut tables = Vec::new();
    let mut verdicts = Vec::new();
    for held_out in [false, true] {
        let mut rows = Vec::new();
        // The statement shown on the first of its rows only.
        let mut last = String::new();
        for target in claims.target.iter().filter(|t| t.held_out == held_out) {
            let base = BTreeMap::from([
                ("target_id".to_string(), J::from(target.id.as_str())),
                ("paper_t3".to_string(), paper_t3.clone()),
            ]);
            let scope = Scope {
                id: &target.id,
                each: &target.each,
                lets: &target.lets,
                skip: target.skip.as_deref(),
            };
            for ctx in scope.contexts(env, &base)? {
                for row in &target.row {
                    let (cells, texts) =
                        row_cells(env, reg, &ctx, &row.cells, row.decimals, &row.missing)?;
                    // A key's value tested by the rule; a text cell has no verdict.
                    let test = |x: &J, preset: &str| -> Result<Option<TargetVerdict>, Error> {
                        let (Some(rule), Ok(k)) = (&row.rule, key(x)) else {
                            return Ok(None);
                        };
                        let Some(v) = reg.value(&k)?.filter(|v| v.is_finite()) else {
                            return Ok(Some(TargetVerdict::NotMeasured));
                        };
                        let mut c = ctx.clone();
                        c.insert("x".into(), J::from(v));
                        c.insert("preset".into(), J::from(preset));
                        Ok(Some(if eval(env, rule, &c)?.is_true() {
                            TargetVerdict::Met
                        } else {
                            TargetVerdict::NotMet
                        }))
                    };
                    let shown = |v: Option<TargetVerdict>| {
                        v.map(|v| if quick { TargetVerdict::NotMeasured } else { v })
                    };
                    let (vp, vt) = (
                        shown(test(&cells[0], "paper")?),
                        shown(test(&cells[1], "tuned")?),
                    );
                    let mut c = ctx.clone();
                    let name = |v: Option<TargetVerdict>| v.map_or("", TargetVerdict::name);
                    c.insert("paper".into(), J::from(name(vp)));
                    c.insert("tuned".into(), J::from(name(vt)));
                    let note = first_reason(env, &row.reasons, &c)?;
                    let default_text = if row.rule.is_some() {
                        target.statement.as_str()
                    } else {
                        ""
                    };
                    let text = env.render_str(row.target.as_deref().unwrap_or(default_text), &c)?;
                    let (measure, runs) = (
                        env.render_str(&row.measure, &c)?,
                        env.render_str(&row.runs, &c)?,
                    );
                    let text = if text.is_empty() { last.clone() } else { text };
                    let shown_text = if text == last {
                        String::new()
                    } else {
                        text.clone()
                    };
                    last.clone_from(&text);
                    if row.rule.is_some() {
                        verdicts.push(TargetVerdictRow {
                            id: target.id.clone(),
                            target: text.clone(),
                            held_out,
                            runs: runs.clone(),
                            measure: measure.clone(),
                            paper: texts[0].clone(),
                            tuned: texts[1].clone(),
                            verdict_paper: vp,
                            verdict_tuned: vt,
                            note: note.clone(),
                        });
                    }
                    let bold = |v: Option<TargetVerdict>| {
                        v.map_or(String::new(), |v| format!("**{}**", v.text()))
                    };
                    rows.push(minijinja::context! {
                        target => shown_text, measure, runs, cells, decimals => row.decimals,
                        missing => row.missing, verdict_paper => bold(vp),
                        verdict_tuned => bold(vt), note,
                    });
                }
            }
        }
        tables.push(minijinja::context! { held_out, rows });
    }
    Ok((tables, verdicts))
}

/// The verdict tables' rows from `claims.toml`, per connection.
pub(super) fn claim_rows(
    env: &Environment,
    reg: &Reg,
    quick: bool,
    claims: &Claims,
    paper_t3: &J,
) -> Result<(Vec<J>, Vec<VerdictRow>), Error> {
    let mut tables = Vec::new();
    let mut verdicts: Vec<VerdictRow> = Vec::new();
    for (conn, c) in [("ride-height", ""), ("paper-literal", "_literal")] {
        let literal = !c.is_empty();
        let mut rows = Vec::new();
        for claim in claims
            .claim
            .iter()
            .filter(|k| !(literal && k.ride_height_only))
        {
            let base = BTreeMap::from([
                ("c".to_string(), J::from(c)),
                ("literal".to_string(), J::from(literal)),
                ("claim_id".to_string(), J::from(claim.id.as_str())),
                ("paper_t3".to_string(), paper_t3.clone()),
            ]);
            let scope = Scope {
                id: &claim.id,
                each: &claim.each,
                lets: &claim.lets,
                skip: claim.skip.as_deref(),
            };
            for ctx in scope.contexts(env, &base)? {
                for row in &claim.row {
                    let (cells, texts) =
                        row_cells(env, reg, &ctx, &row.cells, row.decimals, &row.missing)?;
                    let test = |x: &J| -> Result<Option<bool>, Error> {
                        let (Some(rule), Ok(k)) = (&row.rule, key(x)) else {
                            return Ok(None);
                        };
                        let Some(v) = reg.value(&k)? else {
                            return Ok(None);
                        };
                        let mut c = ctx.clone();
                        c.insert("x".into(), J::from(v));
                        Ok(Some(eval(env, rule, &c)?.is_true()))
                    };
                    let verdict = match (&row.verdict, &row.rule) {
                        (Some(e), _) => Some(
                            Verdict::deserialize(serde_json::Value::String(
                                eval(env, e, &ctx)?.to_string(),
                            ))
                            .map_err(|e| fail(format!("{}: verdict: {e}", claim.id)))?,
                        ),
                        (None, Some(_)) => Some(Verdict::of(test(&cells[0])?, test(&cells[1])?)),
                        (None, None) => None,
                    };
                    let mut c = ctx.clone();
                    c.insert(
                        "verdict".into(),
                        J::from(verdict.map_or(String::new(), Verdict::name)),
                    );
                    let mut reason = first_reason(env, &row.reasons, &c)?;
                    if literal
                        && matches!(
                            verdict,
                            Some(Verdict::HoldsOnlyWithoutRoad | Verdict::DoesNotHold)
                        )
                        && texts[1] != "n/a"
                    {
                        reason.push_str(&claims.literal_note);
                    }
                    let reason = reason.trim_start_matches("; ").to_string();
                    let default_claim = if verdict.is_some() {
                        claim.statement.as_str()
                    } else {
                        ""
                    };
                    let text = env.render_str(row.claim.as_deref().unwrap_or(default_claim), &c)?;
                    let (measure, runs) = (
                        env.render_str(&row.measure, &c)?,
                        env.render_str(&row.runs, &c)?,
                    );
                    let shown = verdict.map(|v| if quick { Verdict::NotMeasured } else { v });
                    if let Some(v) = shown {
                        verdicts.push(VerdictRow {
                            claim: if text.is_empty() {
                                verdicts.last().map_or(String::new(), |r| r.claim.clone())
                            } else {
                                text.clone()
                            },
                            connection: conn.to_string(),
                            runs: runs.clone(),
                            measure: measure.clone(),
                            without_road: texts[0].clone(),
                            with_road: texts[1].clone(),
                            verdict: v,
                            reason: reason.clone(),
                        });
                    }
                    rows.push(minijinja::context! {
                        claim => text, measure, runs, cells, decimals => row.decimals, missing => row.missing,
                        verdict => shown.map_or(String::new(), |v| format!("**{}**", v.text())), reason,
                    });
                }
            }
        }
        tables.push(minijinja::context! { literal, rows });
    }
    Ok((tables, verdicts))
}

/// Distinct values of `f` over the runs' summaries, joined (the set-up as the runs state it).
pub(super) fn distinct(ctx: &Ctx, f: impl Fn(&Value) -> Option<String>) -> String {
    let mut v: Vec<String> = ctx.runs.values().filter_map(|r| f(&r.summary)).collect();
    v.sort();
    v.dedup();
    if v.is_empty() {
        "-".to_string()
    } else {
        v.join(", ")
    }
}
