//! `harness crosscheck`: compare a candidate plant FMU with a reference FMU or a reference
//! result, output by output, under the FMI Cross-Check band rule and a strict rule.
//!
//! ```text
//! harness crosscheck <candidate.fmu | result.csv> <reference.fmu | reference.csv | case-dir>
//!     [--inputs in.csv] [--start-values NAME=VALUE ...] [--candidate-start ...]
//!     [--reference-start ...] [--start T0] [--stop T] [--step H] [--rtol 1e-6]
//!     [--atol 1e-9] [--band-max-outliers 0] [--interpolation linear|previous]
//!     [--out report.csv] [--results DIR] [--quiet]
//! harness crosscheck <plant.fmu> --write-reference DIR [--scenario NAME ...]
//! ```
//!
//! # What it does
//!
//! - Both FMUs run on the same grid `t_k = start + k*step` (integer counter). Before each
//!   `fmi2DoStep(t_k, step)` the inputs are set to the input file's values **at `t_k`**,
//!   and the FMU holds them over the step (FMI 2.0 CS without input derivatives is a
//!   zero-order hold). Between the file's rows the value at `t_k` is interpolated
//!   **linearly** (the Cross-Check rule for continuous signals; `--interpolation previous`
//!   takes the last row instead); a repeated time is a jump, and at a jump time the value
//!   after it is used (before it only for the initial values set in initialization mode),
//!   exactly as FMPy's `simulate_fmu` does for FMI 2.0 CS. A scenario's recorded
//!   controller outputs (`harness run`'s `controller.csv`) can serve as the input file:
//!   columns that are inputs of neither FMU are listed and ignored; a column that is an
//!   input of only one FMU is an error (the two would not be driven alike).
//! - Start values: `--start-values` go to both FMUs, `--candidate-start` /
//!   `--reference-start` to one (a parameter perturbation). Parameters before
//!   `fmi2SetupExperiment`, inputs in initialization mode.
//! - Every output both have is compared at the reference's time points (the candidate's
//!   sample at the same time; interpolated, and counted, only if there is none) over the
//!   span both cover. Outputs in one only are listed (not a failure). Units are compared
//!   from both modelDescription.xml files: equal names, or different names with the same
//!   `<BaseUnit>` definition, compare; anything else is reported as a mismatch, not
//!   compared and not converted, and fails the check. The units of the input columns and
//!   of the start values are checked the same way.
//! - Rules (see [`band`]): strict `|a - b| <= atol + rtol*|b|` at every point (`b` the
//!   reference), and the FMI Cross-Check band of FMPy's `validate_signal`, which passes
//!   with at most `--band-max-outliers` of the samples outside it (default 0.1, the
//!   threshold of `fmpy.cross_check.validate_result`, which validates the Cross-Check
//!   repository). The band is built on 1000 samples of the reference, so content faster
//!   than `(stop - start)/1000` (wheel hop, lift-off spikes, PWM flows over 20 s) puts a
//!   few samples of even an identical signal outside it; the report shows the count.
//! - The reference may be a directory in the Cross-Check layout (`<model>_ref.csv`, and
//!   optionally `<model>_in.csv`, `<model>_ref.opt`, `<model>_start.txt`); its options give
//!   the grid unless `--start/--stop/--step` say otherwise.
//! - A Python FMU (pythonfmu) is run in-process after loading libpython (see [`python`];
//!   `MRD_PYTHON` names the interpreter, by default `$VIRTUAL_ENV`, a `.venv` above the
//!   current directory or the FMU, then `python3`).
//!
//! Exit code: 0 when every compared output passes both rules and no unit mismatches; 1 on
//! a mismatch (or a run that stopped early); 2 for bad input (files, names, values, an
//! FMU that cannot be loaded or initialized).
//!
//! Times printed: the command's own wall time, each FMU's time inside its own calls
//! (load, initialization, steps), and the harness's share (wall minus the FMUs').

pub mod band;
pub mod compare;
pub mod drive;
pub mod files;
pub use cosim::fmi2::model_description as model_xml;
pub mod python;
pub mod reference;
mod report;

pub use report::{report, times_line, verdict_line, write_report_csv};

use compare::{Comparison, Rules};
use cosim::fmi2::model_description::{compare_units, ModelXml, UnitMatch};
use drive::{FmuTimes, Grid};
use files::{InputTable, Interpolation, Table};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use cosim::slave::{Causality, Slave, VarType};

/// Command-line arguments of `harness crosscheck`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// The candidate: an FMU, or a result CSV.
    pub candidate: PathBuf,
    /// The reference: an FMU, a result CSV, or a directory in the FMI Cross-Check layout.
    pub reference: Option<PathBuf>,
    /// Input CSV (columns named like the FMUs' inputs; linear between rows).
    #[arg(long)]
    pub inputs: Option<PathBuf>,
    /// Start values for both FMUs (NAME=VALUE).
    #[arg(long, num_args = 1.., value_name = "NAME=VALUE")]
    pub start_values: Vec<String>,
    /// Start values for the candidate only.
    #[arg(long, num_args = 1.., value_name = "NAME=VALUE")]
    pub candidate_start: Vec<String>,
    /// Start values for the reference FMU only.
    #[arg(long, num_args = 1.., value_name = "NAME=VALUE")]
    pub reference_start: Vec<String>,
    /// Start time (s) [default: the options file, the FMU's default experiment, 0].
    #[arg(long)]
    pub start: Option<f64>,
    /// Stop time (s) [default: the options file, the reference's end, the FMU's default].
    #[arg(long)]
    pub stop: Option<f64>,
    /// Communication step (s) [default: the options file, the FMU's default, 1e-3].
    #[arg(long)]
    pub step: Option<f64>,
    /// Relative tolerance of the strict rule.
    #[arg(long, default_value_t = 1e-6)]
    pub rtol: f64,
    /// Absolute tolerance of the strict rule.
    #[arg(long, default_value_t = 1e-9)]
    pub atol: f64,
    /// Largest fraction of samples outside the Cross-Check band that still passes (the
    /// Cross-Check repository's validator: 10 %; FMPy's report colours only 0 green).
    #[arg(long, default_value_t = 0.1)]
    pub band_max_outliers: f64,
    /// How the input file is sampled between its rows.
    #[arg(long, value_enum, default_value = "linear")]
    pub interpolation: Interpolation,
    /// Write the per-variable report as CSV.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write both results (Cross-Check CSV) into this directory.
    #[arg(long)]
    pub results: Option<PathBuf>,
    /// Run the candidate FMU on the built-in reference scenarios and write them, in the
    /// Cross-Check layout, under this directory.
    #[arg(long)]
    pub write_reference: Option<PathBuf>,
    /// With --write-reference: only these scenarios.
    #[arg(long)]
    pub scenario: Vec<String>,
    /// Print only the verdict line and errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// One side of the comparison.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    Fmu(PathBuf),
    Csv(PathBuf),
}

impl Source {
    fn from_path(p: &Path) -> Source {
        if p.extension()
            .and_then(|e| e.to_str())
            .map(|e| e.eq_ignore_ascii_case("fmu"))
            == Some(true)
        {
            Source::Fmu(p.to_path_buf())
        } else {
            Source::Csv(p.to_path_buf())
        }
    }

    fn path(&self) -> &Path {
        match self {
            Source::Fmu(p) | Source::Csv(p) => p,
        }
    }
}

/// Everything a cross-check needs, resolved.
#[derive(Debug, Clone)]
pub struct Options {
    pub candidate: Source,
    pub reference: Source,
    pub inputs: Option<PathBuf>,
    pub interpolation: Interpolation,
    pub start_values: Vec<(String, String)>,
    pub candidate_start: Vec<(String, String)>,
    pub reference_start: Vec<(String, String)>,
    pub start: Option<f64>,
    pub stop: Option<f64>,
    pub step: Option<f64>,
    pub rules: Rules,
}

impl Options {
    /// Candidate FMU against reference FMU with the default rules.
    pub fn fmus(candidate: impl Into<PathBuf>, reference: impl Into<PathBuf>) -> Options {
        Options {
            candidate: Source::Fmu(candidate.into()),
            reference: Source::Fmu(reference.into()),
            inputs: None,
            interpolation: Interpolation::Linear,
            start_values: Vec::new(),
            candidate_start: Vec::new(),
            reference_start: Vec::new(),
            start: None,
            stop: None,
            step: None,
            rules: Rules::default(),
        }
    }

    /// Resolves a reference directory in the Cross-Check layout into its files; the
    /// case's start values go to the candidate (the reference is a CSV).
    pub fn with_case_dir(mut self, dir: &Path) -> Result<Options, String> {
        let case = files::case_files(dir)?;
        self.reference = Source::Csv(case.reference.clone());
        if self.inputs.is_none() {
            self.inputs = case.inputs.clone();
        }
        if let Some(p) = &case.start_values {
            let mut sv = files::read_start_file(p)?;
            sv.append(&mut self.start_values);
            self.start_values = sv;
        }
        if let Some(p) = &case.options {
            let o = files::read_opt(p)?;
            self.start = self.start.or(o.start_time);
            self.stop = self.stop.or(o.stop_time);
            self.step = self.step.or(o.step_size.filter(|h| *h > 0.0));
        }
        Ok(self)
    }
}

/// What one side ran or read.
#[derive(Debug)]
pub struct SideResult {
    pub source: Source,
    pub model_name: String,
    pub model: Option<ModelXml>,
    pub table: Table,
    pub times: Option<FmuTimes>,
    pub failure: Option<String>,
}

/// The outcome of a cross-check.
#[derive(Debug)]
pub struct Outcome {
    pub candidate: SideResult,
    pub reference: SideResult,
    pub comparison: Comparison,
    pub grid: Option<Grid>,
    /// Mismatches outside the outputs (input or start value units): they fail the check.
    pub issues: Vec<String>,
    /// Things worth knowing that do not fail the check.
    pub notes: Vec<String>,
    pub wall_seconds: f64,
}

impl Outcome {
    pub fn passed(&self) -> bool {
        self.comparison.passed()
            && self.issues.is_empty()
            && self.candidate.failure.is_none()
            && self.reference.failure.is_none()
    }

    /// Seconds spent inside the FMUs' own functions (both sides).
    pub fn fmu_seconds(&self) -> f64 {
        [&self.candidate, &self.reference]
            .iter()
            .filter_map(|s| s.times.map(|t| t.total()))
            .sum()
    }
}

/// The modelDescription.xml of an unpacked FMU.
fn read_model(unpacked: &Path) -> Result<ModelXml, String> {
    let p = unpacked.join("modelDescription.xml");
    let text =
        std::fs::read_to_string(&p).map_err(|e| format!("cannot read {}: {e}", p.display()))?;
    model_xml::parse(&text).map_err(|e| format!("{}: {e}", p.display()))
}

fn parse_assignments(list: &[String]) -> Result<Vec<(String, String)>, String> {
    list.iter().map(|s| files::parse_assignment(s)).collect()
}

/// Runs the cross-check. `Err` is bad input (exit code 2).
pub fn crosscheck(opts: &Options) -> Result<Outcome, String> {
    let wall = Instant::now();
    cosim::fmi2::logging::install(false);
    let any_fmu =
        matches!(opts.candidate, Source::Fmu(_)) || matches!(opts.reference, Source::Fmu(_));
    if !any_fmu
        && (opts.inputs.is_some()
            || !opts.start_values.is_empty()
            || !opts.candidate_start.is_empty()
            || !opts.reference_start.is_empty())
    {
        return Err("inputs or start values given, but both sides are result files".into());
    }
    let mut notes = Vec::new();
    let mut issues = Vec::new();
    let inputs = match &opts.inputs {
        Some(p) => Some(InputTable {
            table: files::read_csv(p)?,
            interpolation: opts.interpolation,
        }),
        None => None,
    };
    let ref_csv = match &opts.reference {
        Source::Csv(p) => Some(files::read_csv(p)?),
        Source::Fmu(_) => None,
    };

    // Load the FMUs first: their default experiments and variables are needed to
    // resolve the grid and check the inputs.
    let mut loaded: Vec<(drive::LoadedFmu, ModelXml, f64)> = Vec::new();
    for (src, name) in [
        (&opts.candidate, "candidate"),
        (&opts.reference, "reference"),
    ] {
        if let Source::Fmu(p) = src {
            let (s, load) = drive::load(p, name)?;
            let md = read_model(s.unpacked_dir())?;
            loaded.push((s, md, load));
        }
    }
    let cand_is_fmu = matches!(opts.candidate, Source::Fmu(_));
    let ref_is_fmu = matches!(opts.reference, Source::Fmu(_));
    let first_md = loaded.first().map(|l| &l.1);

    // The grid.
    let grid = if loaded.is_empty() {
        None
    } else {
        let start = opts
            .start
            .or(first_md.and_then(|m| m.default_start))
            .unwrap_or(0.0);
        let stop = opts
            .stop
            .or(ref_csv.as_ref().map(|t| t.time[t.len() - 1]))
            .or(first_md.and_then(|m| m.default_stop))
            .ok_or("no stop time: give --stop (the FMU has no default experiment stop time)")?;
        let step = opts
            .step
            .or(first_md.and_then(|m| m.default_step))
            .unwrap_or(1e-3);
        Some(Grid::new(start, stop, step)?)
    };

    // Inputs: every column must be an input of both FMUs, or of neither (ignored).
    let mut used_inputs = inputs.clone();
    if let Some(inp) = &inputs {
        let mut keep = Vec::new();
        for (j, col) in inp.table.names.iter().enumerate() {
            let is_input: Vec<bool> = loaded
                .iter()
                .map(|(s, _, _)| {
                    s.variable(col).is_some_and(|v| {
                        v.causality == Causality::Input && v.var_type == VarType::Real
                    })
                })
                .collect();
            if is_input.iter().all(|b| *b) && !is_input.is_empty() {
                keep.push(j);
            } else if is_input.iter().any(|b| *b) {
                let who: Vec<&str> = loaded
                    .iter()
                    .zip(&is_input)
                    .filter(|(_, b)| !**b)
                    .map(|((s, _, _), _)| s.model_name())
                    .collect();
                return Err(format!(
                    "input column \"{col}\" is not a Real input of {}: the two would not be driven alike",
                    who.join(", ")
                ));
            } else if !loaded.is_empty() {
                notes.push(format!(
                    "input column \"{col}\" is an input of no FMU: ignored"
                ));
            }
        }
        let t = &inp.table;
        used_inputs = Some(InputTable {
            table: Table {
                names: keep.iter().map(|&j| t.names[j].clone()).collect(),
                time: t.time.clone(),
                columns: keep.iter().map(|&j| t.columns[j].clone()).collect(),
            },
            interpolation: inp.interpolation,
        });
    }
    // Units of the driven inputs and of the start values, between the two FMUs.
    if let [(a, ma, _), (b, mb, _)] = loaded.as_slice() {
        let mut check = |name: &str, what: &str| {
            let ua = ma.variable(name).and_then(|v| v.unit.clone());
            let ub = mb.variable(name).and_then(|v| v.unit.clone());
            if ma.variable(name).is_none() || mb.variable(name).is_none() {
                return;
            }
            match compare_units(ma, ua.as_deref(), mb, ub.as_deref()) {
                UnitMatch::Same => {}
                UnitMatch::Equivalent => notes.push(format!(
                    "{what} {name}: units {} and {} have the same definition",
                    ua.unwrap_or_default(),
                    ub.unwrap_or_default()
                )),
                UnitMatch::Different => issues.push(format!(
                    "{what} {name}: unit {} in the candidate, {} in the reference (not converted)",
                    ua.unwrap_or_else(|| "(none)".into()),
                    ub.unwrap_or_else(|| "(none)".into())
                )),
            }
        };
        if let Some(inp) = &used_inputs {
            for n in &inp.table.names {
                check(n, "input");
            }
        }
        for (n, _) in opts.start_values.iter() {
            check(n, "start value");
        }
        // Inputs that one FMU has and the other lacks, and inputs not driven by the file.
        let inputs_of = |s: &drive::LoadedFmu| -> Vec<String> {
            s.variables()
                .iter()
                .filter(|v| v.causality == Causality::Input)
                .map(|v| v.name.clone())
                .collect()
        };
        let (ia, ib) = (inputs_of(a), inputs_of(b));
        for n in ia.iter().filter(|n| !ib.contains(n)) {
            notes.push(format!("input {n} exists only in the candidate"));
        }
        for n in ib.iter().filter(|n| !ia.contains(n)) {
            notes.push(format!("input {n} exists only in the reference"));
        }
    }
    if let Some(inp) = &used_inputs {
        if let Some((s, _, _)) = loaded.first() {
            let undriven: Vec<String> = s
                .variables()
                .iter()
                .filter(|v| v.causality == Causality::Input && !inp.table.names.contains(&v.name))
                .map(|v| v.name.clone())
                .collect();
            if !undriven.is_empty() {
                notes.push(format!(
                    "inputs not in the input file keep their start values: {}",
                    undriven.join(", ")
                ));
            }
        }
    }

    // Run (or read) both sides.
    let mut sides: Vec<SideResult> = Vec::new();
    let mut loaded = loaded.into_iter();
    for (i, (src, own)) in [
        (&opts.candidate, &opts.candidate_start),
        (&opts.reference, &opts.reference_start),
    ]
    .into_iter()
    .enumerate()
    {
        let side = match src {
            Source::Fmu(_) => {
                let (mut s, md, load) = loaded.next().expect("loaded above");
                let mut sv = opts.start_values.clone();
                sv.extend(own.iter().cloned());
                let grid = grid.expect("an FMU side has a grid");
                let model_name = s.model_name().to_string();
                let r = drive::run(&mut s, &sv, used_inputs.as_ref(), grid)?;
                let mut times = r.times;
                times.load = load;
                SideResult {
                    source: src.clone(),
                    model_name,
                    model: Some(md),
                    table: r.table,
                    times: Some(times),
                    failure: r.failure,
                }
            }
            Source::Csv(p) => {
                if !own.is_empty() {
                    return Err(format!(
                        "start values for {} but it is a result file, not an FMU",
                        p.display()
                    ));
                }
                let table = if i == 1 {
                    ref_csv.clone().expect("read above")
                } else {
                    files::read_csv(p)?
                };
                SideResult {
                    source: src.clone(),
                    model_name: p
                        .file_stem()
                        .map(|s| s.to_string_lossy().into_owned())
                        .unwrap_or_default(),
                    model: None,
                    table,
                    times: None,
                    failure: None,
                }
            }
        };
        sides.push(side);
    }
    let reference = sides.pop().expect("two sides");
    let candidate = sides.pop().expect("two sides");
    if !(cand_is_fmu && ref_is_fmu) {
        notes.push("units are not checked against a result file (a CSV has none)".into());
    }
    let comparison = compare::compare(
        &candidate.table,
        candidate.model.as_ref(),
        &reference.table,
        reference.model.as_ref(),
        opts.rules,
    );
    if comparison.interpolated_points > 0 {
        notes.push(format!(
            "{} reference point(s) had no candidate sample at the same time: interpolated linearly \
             (the strict rule is meant for a common grid)",
            comparison.interpolated_points
        ));
    }
    if let Some(g) = grid {
        if ref_csv.is_some() && comparison.t_to < g.stop() - files::time_tol(g.stop()) {
            notes.push(format!(
                "the reference file ends at {} s, before the stop time {} s",
                comparison.t_to,
                g.stop()
            ));
        }
    }
    Ok(Outcome {
        candidate,
        reference,
        comparison,
        grid,
        issues,
        notes,
        wall_seconds: wall.elapsed().as_secs_f64(),
    })
}

/// Runs `fmu` on the reference scenarios and writes them under `dir` (Cross-Check layout).
/// Returns the directories written.
pub fn write_references(fmu: &Path, dir: &Path, only: &[String]) -> Result<Vec<PathBuf>, String> {
    let all = reference::scenarios();
    for n in only {
        if !all.iter().any(|s| s.name == n) {
            let names: Vec<&str> = all.iter().map(|s| s.name).collect();
            return Err(format!(
                "no reference scenario '{n}' (there are: {})",
                names.join(", ")
            ));
        }
    }
    cosim::fmi2::logging::install(false);
    let mut written = Vec::new();
    for sc in all
        .iter()
        .filter(|s| only.is_empty() || only.iter().any(|n| n == s.name))
    {
        let (mut slave, _) = drive::load(fmu, sc.name)?;
        let md = read_model(slave.unpacked_dir())?;
        let model = md
            .cs_model_identifier
            .clone()
            .unwrap_or_else(|| md.model_name.clone());
        let case = dir.join(sc.name);
        std::fs::create_dir_all(&case)
            .map_err(|e| format!("cannot create {}: {e}", case.display()))?;
        let inputs = InputTable {
            table: sc.input_table(),
            interpolation: Interpolation::Linear,
        };
        let grid = Grid::new(0.0, sc.stop, sc.step)?;
        let r = drive::run(&mut slave, &sc.start_values(), Some(&inputs), grid)?;
        if let Some(f) = r.failure {
            return Err(format!("scenario {}: {f}", sc.name));
        }
        let every = (sc.output_interval / sc.step).round() as usize;
        let table = r.table.thinned(every);
        files::write_csv(&case.join(format!("{model}_in.csv")), &inputs.table)?;
        files::write_csv(&case.join(format!("{model}_ref.csv")), &table)?;
        files::write_opt(&case.join(format!("{model}_ref.opt")), &sc.options())?;
        let mut start = format!(
            "# {}: {}\n# Parameters of the scenario (the others are the FMU's defaults).\n",
            sc.name, sc.description
        );
        for (k, v) in &sc.start_values {
            let _ = writeln!(start, "{k}={v}");
        }
        let start_path = case.join(format!("{model}_start.txt"));
        std::fs::write(&start_path, start)
            .map_err(|e| format!("cannot write {}: {e}", start_path.display()))?;
        written.push(case);
    }
    Ok(written)
}

/// Entry point of `harness crosscheck`; returns the process exit code.
pub fn main(args: Args) -> ExitCode {
    match cli(&args) {
        Ok(code) => code,
        Err(msg) => {
            eprintln!("harness crosscheck: {msg}");
            ExitCode::from(2)
        }
    }
}

fn cli(args: &Args) -> Result<ExitCode, String> {
    if let Some(dir) = &args.write_reference {
        if args.reference.is_some() {
            return Err("--write-reference takes the plant FMU only (no reference)".into());
        }
        let wall = Instant::now();
        let written = write_references(&args.candidate, dir, &args.scenario)?;
        for d in &written {
            if !args.quiet {
                println!("wrote {}", d.display());
            }
        }
        println!(
            "crosscheck: wrote {} reference case(s) in {:.2} s",
            written.len(),
            wall.elapsed().as_secs_f64()
        );
        return Ok(ExitCode::SUCCESS);
    }
    if !args.scenario.is_empty() {
        return Err("--scenario only goes with --write-reference".into());
    }
    let reference = args
        .reference
        .as_ref()
        .ok_or("give a reference: an FMU, a result CSV or a Cross-Check case directory")?;
    if !(args.rtol >= 0.0 && args.atol >= 0.0 && (0.0..=1.0).contains(&args.band_max_outliers)) {
        return Err("--rtol and --atol must be >= 0, --band-max-outliers in [0, 1]".into());
    }
    let mut opts = Options {
        candidate: Source::from_path(&args.candidate),
        reference: Source::from_path(reference),
        inputs: args.inputs.clone(),
        interpolation: args.interpolation,
        start_values: parse_assignments(&args.start_values)?,
        candidate_start: parse_assignments(&args.candidate_start)?,
        reference_start: parse_assignments(&args.reference_start)?,
        start: args.start,
        stop: args.stop,
        step: args.step,
        rules: Rules {
            rtol: args.rtol,
            atol: args.atol,
            band_max_outliers: args.band_max_outliers,
        },
    };
    if reference.is_dir() {
        opts = opts.with_case_dir(reference)?;
    }
    let outcome = crosscheck(&opts)?;
    if let Some(dir) = &args.results {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        files::write_csv(&dir.join("candidate.csv"), &outcome.candidate.table)?;
        files::write_csv(&dir.join("reference.csv"), &outcome.reference.table)?;
    }
    if let Some(p) = &args.out {
        write_report_csv(p, &outcome)?;
    }
    if args.quiet {
        println!("{}", verdict_line(&outcome));
    } else {
        print!("{}", report(&outcome, &opts.rules));
    }
    Ok(if outcome.passed() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
