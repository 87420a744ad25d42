//! The tune results of issue 13 (`studies/tune_results/<stage><law>.csv`: every evaluation
//! of each `harness tune` stage with its objective terms) as the report's trade-off figure:
//! the flat-road cost (`J_flat + J_t3flat`) against the road cost (`J_road`) of every
//! adaptive evaluation, its Pareto front, the chosen one, and the tuned baselines'
//! evaluations and choices. The chosen evaluation of a law is the least cost of its last
//! stage (each preset is that: docs/control.md section 9). Read at each
//! reproduction, so a new tune with the same columns shows without a code change; missing
//! or unreadable results are a message that names the file, never a panic.

use super::robustness::Table;
use crate::plot::{Figure, Layout, LegendPosition, Panel, Series};
use std::path::Path;

/// The folder, relative to the workspace root.
pub const DIR: &str = "studies/tune_results";
/// The figure in the report folder.
pub const FIGURE: &str = "pareto.png";
/// How the results are made.
pub const REFRESH: &str =
    "harness tune studies/tune_<law>.json (studies/README.md, \"Tuning the presets\")";
/// The laws' result files (stems) and labels; `adaptive` is required, the others are drawn
/// where present.
pub const LAWS: [(&str, &str); 4] = [
    ("adaptive", "adaptive"),
    ("hmpc_tanh", "hmpc, tanh damping"),
    ("hmpc_linear", "hmpc, linear damping"),
    ("pi", "pi"),
];
/// The stages of a law's tune in the order they ran: the file-name prefix and what it was
/// (studies/README.md, "Tuning the presets").
pub const STAGES: [(&str, &str); 10] = [
    ("", "particle swarm"),
    ("refine_", "compass search from the previous preset"),
    ("refine2_", "compass search from stage 1's best"),
    ("refine3_", "particle swarm, the rest of the budget"),
    ("refine4_", "compass search again under the shipped filter"),
    (
        "refine5_",
        "compass search, the same 256 more for every law (the baselines' filter corner searched too)",
    ),
    (
        "refine6_",
        "compass search, the same 256 more for every law (its wrong-way band searched too)",
    ),
    (
        "refine7_",
        "compass search, the same 512 more for every law (the first step reset)",
    ),
    (
        "refine8_",
        "compass search, the same 512 more for every law again (converged)",
    ),
    (
        "refine9_",
        "compass search, the same 512 more for every law (its preview of the reference searched too)",
    ),
];
/// Stages that turned a new switch on for every law from the same start (the wrong-way
/// band, the preview): there a law's best of the stage before, with the switch off,
/// competes for its choice too, so a law the switch does not help keeps it off.
pub const NEW_SWITCH_STAGES: [&str; 2] = ["refine6_", "refine9_"];
/// The objective terms (tune_*.json): flat-road ones, then the road one.
pub const FLAT_TERMS: [&str; 2] = ["J_flat", "J_t3flat"];
pub const ROAD_TERM: &str = "J_road";

/// One evaluation: its stage (into [`STAGES`]), index within the stage and objective terms.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    pub stage: usize,
    pub index: u64,
    pub j_flat: f64,
    pub j_t3flat: f64,
    pub j_road: f64,
    pub cost: f64,
}

impl Evaluation {
    pub fn flat(&self) -> f64 {
        self.j_flat + self.j_t3flat
    }
}

/// One law's tune.
#[derive(Debug, Clone, PartialEq)]
pub struct LawTune {
    pub law: &'static str,
    pub label: &'static str,
    /// Evaluations with status `ok`, stage by stage.
    pub evaluations: Vec<Evaluation>,
    /// Evaluations that failed (status not `ok`).
    pub failed: usize,
    /// Rows (evaluations run, failed ones included) per stage of [`STAGES`]; 0: absent.
    pub per_stage: [usize; STAGES.len()],
}

impl LawTune {
    /// The least-cost evaluation of the last stage that ran (ties: the first): each
    /// stage starts from the best before it, and the last one ran under the preset as it
    /// ships (stage 9 for every law). After a stage of [`NEW_SWITCH_STAGES`] the stage
    /// before it competes too (its best is the law with the new switch off).
    pub fn chosen(&self) -> Option<&Evaluation> {
        let last = self.evaluations.iter().map(|e| e.stage).max()?;
        let before = (NEW_SWITCH_STAGES.contains(&STAGES[last].0))
            .then(|| {
                self.evaluations
                    .iter()
                    .map(|e| e.stage)
                    .filter(|s| *s < last)
                    .max()
            })
            .flatten();
        self.evaluations
            .iter()
            .filter(|e| e.stage == last || Some(e.stage) == before)
            .min_by(|a, b| a.cost.total_cmp(&b.cost))
    }

    /// "32 (particle swarm) + 256 (compass search ...)": the evaluations of each stage run.
    pub fn budget(&self) -> String {
        STAGES
            .iter()
            .zip(self.per_stage)
            .filter(|(_, n)| *n > 0)
            .map(|((_, what), n)| format!("{n} ({what})"))
            .collect::<Vec<_>>()
            .join(" + ")
    }
}

fn parse(path: &Path, row: usize, column: &str, text: &str) -> Result<f64, String> {
    text.trim().parse::<f64>().map_err(|_| {
        format!(
            "{}: row {row}: column `{column}` is not a number: {text:?}",
            path.display()
        )
    })
}

/// One law's results from `dir` (every stage's CSV present); `Ok(None)` where there is none.
pub fn read_law(
    dir: &Path,
    law: &'static str,
    label: &'static str,
) -> Result<Option<LawTune>, String> {
    let mut evaluations = Vec::new();
    let mut failed = 0;
    let mut per_stage = [0; STAGES.len()];
    for (stage, (prefix, _)) in STAGES.iter().enumerate() {
        let path = dir.join(format!("{prefix}{law}.csv"));
        if !path.is_file() {
            continue;
        }
        let t = Table::read(&path)?;
        let col = |name: &str| {
            t.header.iter().position(|h| h == name).ok_or_else(|| {
                format!(
                    "{} has no column `{name}` (the columns of `harness tune`'s results.csv)",
                    path.display()
                )
            })
        };
        let (index, status, cost) = (col("index")?, col("status")?, col("cost")?);
        let (jf, jt, jr) = (col(FLAT_TERMS[0])?, col(FLAT_TERMS[1])?, col(ROAD_TERM)?);
        per_stage[stage] = t.rows.len();
        for (k, r) in t.rows.iter().enumerate() {
            if r.get(status).map(String::as_str) != Some("ok") {
                failed += 1;
                continue;
            }
            let num = |c: usize, name: &str| parse(&path, k + 1, name, r.get(c).map_or("", |s| s));
            evaluations.push(Evaluation {
                stage,
                index: num(index, "index")? as u64,
                j_flat: num(jf, FLAT_TERMS[0])?,
                j_t3flat: num(jt, FLAT_TERMS[1])?,
                j_road: num(jr, ROAD_TERM)?,
                cost: num(cost, "cost")?,
            });
        }
    }
    if per_stage.iter().all(|n| *n == 0) {
        return Ok(None);
    }
    Ok(Some(LawTune {
        law,
        label,
        evaluations,
        failed,
        per_stage,
    }))
}

/// Every law's results in `dir` (workspace-relative [`DIR`] in a reproduction); an error
/// names the file and what is wrong, or that the adaptive law's results are missing.
pub fn read(dir: &Path) -> Result<Vec<LawTune>, String> {
    let mut out = Vec::new();
    for (law, label) in LAWS {
        if let Some(t) = read_law(dir, law, label)? {
            out.push(t);
        }
    }
    match out.first() {
        Some(t) if t.law == "adaptive" && !t.evaluations.is_empty() => Ok(out),
        Some(t) if t.law == "adaptive" => Err(format!(
            "{}: no evaluation with status ok",
            dir.join("adaptive.csv").display()
        )),
        _ => Err(format!(
            "{} is missing: make it with `{REFRESH}` and copy its results.csv there",
            dir.join("adaptive.csv").display()
        )),
    }
}

/// The evaluations no other one beats in both costs, by rising flat-road cost.
pub fn pareto_front(e: &[Evaluation]) -> Vec<&Evaluation> {
    let mut v: Vec<&Evaluation> = e.iter().collect();
    v.sort_by(|a, b| {
        a.flat()
            .total_cmp(&b.flat())
            .then(a.j_road.total_cmp(&b.j_road))
    });
    let mut front: Vec<&Evaluation> = Vec::new();
    for x in v {
        if front.last().is_none_or(|l| x.j_road < l.j_road) {
            front.push(x);
        }
    }
    front
}

/// The objective terms of the adaptive law's chosen evaluation that are not zero (the
/// targets it misses), in the objective's order.
pub fn missed_terms(tunes: &[LawTune]) -> Vec<&'static str> {
    let Some(c) = tunes.first().and_then(LawTune::chosen) else {
        return Vec::new();
    };
    [
        (FLAT_TERMS[0], c.j_flat),
        (FLAT_TERMS[1], c.j_t3flat),
        (ROAD_TERM, c.j_road),
    ]
    .into_iter()
    .filter(|(_, v)| *v > 0.0)
    .map(|(n, _)| n)
    .collect()
}

const ADAPTIVE: (u8, u8, u8) = (0, 114, 178);
const CHOSEN: (u8, u8, u8) = (213, 94, 0);
const BASELINES: [(u8, u8, u8); 3] = [(0, 158, 115), (204, 121, 167), (230, 159, 0)];
/// log10 axes: costs of 0 (every target met) drawn at this floor.
const LOG_FLOOR: f64 = 1e-2;

fn log10(v: f64) -> f64 {
    v.max(LOG_FLOOR).log10()
}

/// Axis range of `v` with 5 % margins, and `top` of the span added above (room for a
/// legend where no point is).
fn range(v: impl Iterator<Item = f64> + Clone, top: f64) -> (f64, f64) {
    let lo = v.clone().fold(f64::INFINITY, f64::min);
    let hi = v.fold(f64::NEG_INFINITY, f64::max);
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let span = (hi - lo).max(0.1);
    (lo - 0.05 * span, hi + (0.05 + top) * span)
}

/// The trade-off figure, both costs on log10 axes (they span three decades): left the
/// adaptive evaluations with their Pareto front and the choice; right every law with its
/// choice (the baselines' costs include the mass terms of a law without a mass estimate,
/// so only the ranking within a law means something).
pub fn figure(tunes: &[LawTune]) -> Figure {
    let at = |e: &Evaluation| (log10(e.flat()), log10(e.j_road));
    let pts = |t: &LawTune| -> Vec<(f64, f64)> { t.evaluations.iter().map(at).collect() };
    let x_label = "log10 of the flat-road cost J_flat + J_t3flat";
    let y_label = "log10 of the road-B cost J_road";
    let floor = LOG_FLOOR.log10();
    let mut lin = Panel::new(x_label, y_label).legend(LegendPosition::UpperRight);
    if let Some(a) = tunes.first() {
        let all = pts(a);
        let (x, y) = (
            range(all.iter().map(|p| p.0), 0.0),
            range(all.iter().map(|p| p.1), 0.45),
        );
        lin = lin
            .title(format!(
                "adaptive law: {} evaluations{} (a cost of 0, every target met, at {floor})",
                a.evaluations.len(),
                if a.failed > 0 {
                    format!(", {} failed (not drawn)", a.failed)
                } else {
                    String::new()
                }
            ))
            .x_range(x.0, x.1)
            .y_range(y.0, y.1);
        lin = lin.series(Series::markers("an evaluation", all, 4).color(ADAPTIVE));
        let front: Vec<(f64, f64)> = pareto_front(&a.evaluations).into_iter().map(at).collect();
        lin = lin.series(
            Series::line("Pareto front (no evaluation better in both)", front)
                .color((0, 0, 0))
                .width(1),
        );
        if let Some(c) = a.chosen() {
            lin = lin.series(
                Series::markers(
                    format!(
                        "chosen: evaluation {} of stage {} (the tuned preset)",
                        c.index, c.stage
                    ),
                    vec![at(c)],
                    8,
                )
                .color(CHOSEN),
            );
        }
    }
    let every: Vec<(f64, f64)> = tunes.iter().flat_map(pts).collect();
    let (x, y) = (
        range(every.iter().map(|p| p.0), 0.0),
        range(every.iter().map(|p| p.1), 0.6),
    );
    let mut log = Panel::new(x_label, y_label)
        .title("every law's evaluations and choice")
        .legend(LegendPosition::UpperLeft)
        .x_range(x.0, x.1)
        .y_range(y.0, y.1);
    for (k, t) in tunes.iter().enumerate() {
        let colour = if k == 0 {
            ADAPTIVE
        } else {
            BASELINES[(k - 1) % BASELINES.len()]
        };
        log = log.series(Series::markers(t.label, pts(t), 3).color(colour));
        if let Some(c) = t.chosen() {
            log =
                log.series(
                    Series::markers(format!("{}: chosen", t.label), vec![at(c)], 8)
                        .color(if k == 0 { CHOSEN } else { colour }),
                );
        }
    }
    Figure::new(
        "Tuning trade-off (harness tune, every evaluation): flat-road cost against road-B cost",
    )
    .layout(Layout::Columns)
    .panel(lin)
    .panel(log)
}

/// The figure of the results in `dir`, or why there is none (a message naming the file).
pub fn figure_of(dir: &Path) -> Result<Figure, String> {
    read(dir).map(|t| figure(&t))
}
