//! The files of the FMI Cross-Check layout: result CSVs (`<model>_ref.csv`), input CSVs
//! (`<model>_in.csv`), the options file (`<model>_ref.opt`), and this project's start
//! values file (`<model>_start.txt`, which the layout has no place for).
//!
//! CSV rules (FMI Cross-Check, appendix B): comma separator, a header of double-quoted
//! variable names with `"time"` first, unquoted C float literals, monotonic time, repeated
//! time = a discontinuity, no units or comments.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Time series of named signals on one time grid.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    pub names: Vec<String>,
    pub time: Vec<f64>,
    /// `columns[j][k]`: signal `names[j]` at `time[k]`.
    pub columns: Vec<Vec<f64>>,
}

impl Table {
    pub fn new(names: Vec<String>) -> Table {
        let columns = vec![Vec::new(); names.len()];
        Table {
            names,
            time: Vec::new(),
            columns,
        }
    }

    pub fn push_row(&mut self, t: f64, values: &[f64]) {
        debug_assert_eq!(values.len(), self.columns.len());
        self.time.push(t);
        for (c, v) in self.columns.iter_mut().zip(values) {
            c.push(*v);
        }
    }

    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|j| self.columns[j].as_slice())
    }

    pub fn len(&self) -> usize {
        self.time.len()
    }

    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// The rows whose time lies in `[t0, t1]` (relative tolerance 1e-9).
    pub fn window(&self, t0: f64, t1: f64) -> Table {
        let keep: Vec<usize> = (0..self.len())
            .filter(|&k| {
                let t = self.time[k];
                t >= t0 - time_tol(t0) && t <= t1 + time_tol(t1)
            })
            .collect();
        self.rows(&keep)
    }

    /// The rows `keep` (indices, in order).
    fn rows(&self, keep: &[usize]) -> Table {
        Table {
            names: self.names.clone(),
            time: keep.iter().map(|&k| self.time[k]).collect(),
            columns: self
                .columns
                .iter()
                .map(|c| keep.iter().map(|&k| c[k]).collect())
                .collect(),
        }
    }

    /// Every `every`-th row from the first, and always the last.
    pub fn thinned(&self, every: usize) -> Table {
        let every = every.max(1);
        let n = self.len();
        let keep: Vec<usize> = (0..n).filter(|&k| k % every == 0 || k + 1 == n).collect();
        self.rows(&keep)
    }
}

/// Tolerance for comparing two times: 1e-9 relative, 1e-12 s absolute near 0.
pub fn time_tol(t: f64) -> f64 {
    1e-9 * t.abs().max(1e-3)
}

/// `math.isclose(a, b)` as FMPy uses it (relative tolerance 1e-9).
pub fn is_close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// A C float literal that reads back to the same bits (shortest round trip).
pub fn fmt_f64(v: f64) -> String {
    if v == 0.0 {
        // Keep the sign of -0.0 out of the files: it compares equal anyway.
        return "0".into();
    }
    if v.is_nan() {
        return "nan".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf".into() } else { "-inf".into() };
    }
    // Plain decimals where they are short, exponents elsewhere; both read back exactly.
    if (1e-4..1e15).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Writes `table` as a Cross-Check CSV.
pub fn write_csv(path: &Path, table: &Table) -> Result<(), String> {
    let mut s = String::with_capacity(64 * table.len() * (table.names.len() + 1));
    s.push_str("\"time\"");
    for n in &table.names {
        let _ = write!(s, ",\"{}\"", n.replace('"', "\"\""));
    }
    s.push('\n');
    for k in 0..table.len() {
        s.push_str(&fmt_f64(table.time[k]));
        for c in &table.columns {
            s.push(',');
            s.push_str(&fmt_f64(c[k]));
        }
        s.push('\n');
    }
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir)
                .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        }
    }
    std::fs::write(path, s).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

fn parse_number(cell: &str) -> Option<f64> {
    let c = cell.trim();
    match c.to_ascii_lowercase().as_str() {
        "nan" => Some(f64::NAN),
        "inf" | "+inf" | "infinity" => Some(f64::INFINITY),
        "-inf" | "-infinity" => Some(f64::NEG_INFINITY),
        _ => c.parse().ok(),
    }
}

/// Reads a Cross-Check CSV. The first column must be the time (its header is not checked
/// beyond being present), every cell a number, the time non-decreasing.
pub fn read_csv(path: &Path) -> Result<Table, String> {
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let headers = rdr
        .headers()
        .map_err(|e| format!("{}: bad header: {e}", path.display()))?
        .clone();
    if headers.len() < 2 {
        return Err(format!(
            "{}: the header has {} column(s); a time column and at least one signal are needed",
            path.display(),
            headers.len()
        ));
    }
    let names: Vec<String> = headers.iter().skip(1).map(str::to_string).collect();
    for (i, n) in names.iter().enumerate() {
        if n.is_empty() {
            return Err(format!("{}: column {} has no name", path.display(), i + 2));
        }
        if names[..i].contains(n) {
            return Err(format!("{}: column \"{n}\" appears twice", path.display()));
        }
    }
    let mut table = Table::new(names);
    let mut row = Vec::with_capacity(table.names.len());
    for (r, rec) in rdr.records().enumerate() {
        let line = r + 2;
        let rec = rec.map_err(|e| format!("{}: line {line}: {e}", path.display()))?;
        if rec.len() != headers.len() {
            return Err(format!(
                "{}: line {line} has {} cells, the header {}",
                path.display(),
                rec.len(),
                headers.len()
            ));
        }
        row.clear();
        let mut time = 0.0;
        for (j, cell) in rec.iter().enumerate() {
            let v = parse_number(cell).ok_or_else(|| {
                format!(
                    "{}: line {line}, column {}: \"{cell}\" is not a number",
                    path.display(),
                    j + 1
                )
            })?;
            if j == 0 {
                time = v;
            } else {
                row.push(v);
            }
        }
        if !time.is_finite() {
            return Err(format!(
                "{}: line {line}: time {time} is not finite",
                path.display()
            ));
        }
        if let Some(&prev) = table.time.last() {
            if time < prev {
                return Err(format!(
                    "{}: line {line}: time {time} is before the previous row's {prev}",
                    path.display()
                ));
            }
        }
        table.push_row(time, &row);
    }
    if table.is_empty() {
        return Err(format!("{}: no data rows", path.display()));
    }
    Ok(table)
}

/// How input samples are taken from an input table at a communication point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Interpolation {
    /// Linear between rows (the Cross-Check rule for continuous signals).
    Linear,
    /// The last row at or before the time (sample and hold of the table itself).
    Previous,
}

/// An input table and the sampling FMPy's `Input` uses for FMI 2.0 co-simulation.
#[derive(Debug, Clone)]
pub struct InputTable {
    pub table: Table,
    pub interpolation: Interpolation,
}

impl InputTable {
    /// The inputs at `time`: the first row before the table, the last after it; at a
    /// repeated time (a jump) the first of its rows, or with `after_event` the last; in
    /// between linear `w0 v0 + w1 v1` (FMPy's formula) or the earlier row.
    ///
    /// FMPy applies the inputs with `after_event = false` before
    /// `fmi2ExitInitializationMode` and with `after_event = true` before every
    /// `fmi2DoStep`; the FMU holds them over the step.
    pub fn sample(&self, time: f64, after_event: bool, out: &mut Vec<f64>) {
        out.clear();
        out.extend((0..self.table.columns.len()).map(|j| self.sample_column(time, after_event, j)));
    }

    /// Column `j` of [`InputTable::sample`].
    pub fn sample_column(&self, time: f64, after_event: bool, j: usize) -> f64 {
        let t = &self.table.time;
        let c = &self.table.columns[j];
        let n = t.len();
        if n < 2 {
            return c[0];
        }
        // numpy.searchsorted(t, time): first index with t[i] >= time.
        let mut i0 = t.partition_point(|&v| v < time);
        if i0 == 0 {
            return c[0];
        }
        if i0 == n {
            return c[n - 1];
        }
        if is_close(time, t[i0]) && i0 < n - 1 && is_close(t[i0], t[i0 + 1]) {
            if after_event {
                while i0 < n - 1 && is_close(t[i0], t[i0 + 1]) {
                    i0 += 1;
                }
            }
            return c[i0];
        }
        let (a, b) = (i0 - 1, i0);
        match self.interpolation {
            Interpolation::Linear => {
                let w0 = (t[b] - time) / (t[b] - t[a]);
                let w1 = 1.0 - w0;
                w0 * c[a] + w1 * c[b]
            }
            Interpolation::Previous => {
                // At a row's own time that row applies.
                let k = if is_close(time, t[b]) { b } else { a };
                c[k]
            }
        }
    }
}

/// The options of a `<model>_ref.opt` file.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RefOptions {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub step_size: Option<f64>,
    pub rel_tol: Option<f64>,
    pub abs_tol: Option<f64>,
    pub output_interval: Option<f64>,
}

/// A `.opt` key and the field it sets: one table for reading and writing.
type OptField = fn(&mut RefOptions) -> &mut Option<f64>;
const OPT_KEYS: [(&str, OptField); 6] = [
    ("StartTime", |o| &mut o.start_time),
    ("StopTime", |o| &mut o.stop_time),
    ("StepSize", |o| &mut o.step_size),
    ("RelTol", |o| &mut o.rel_tol),
    ("AbsTol", |o| &mut o.abs_tol),
    ("OutputIntervalLength", |o| &mut o.output_interval),
];

/// The text of `path`, with the path in the error.
fn read_text(path: &Path) -> Result<String, String> {
    std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))
}

/// The lines of `text` that say something once `comment` and what follows it are cut
/// off, trimmed, with their 1-based line numbers.
fn content_lines<'a>(text: &'a str, comment: &'a str) -> impl Iterator<Item = (usize, &'a str)> {
    text.lines()
        .enumerate()
        .map(move |(i, line)| (i + 1, line.split(comment).next().unwrap_or("").trim()))
        .filter(|(_, line)| !line.is_empty())
}

/// Reads `Key, value` lines (`//` comments allowed); unknown keys are ignored.
pub fn read_opt(path: &Path) -> Result<RefOptions, String> {
    let text = read_text(path)?;
    let mut o = RefOptions::default();
    for (n, line) in content_lines(&text, "//") {
        let Some((key, value)) = line.split_once(',') else {
            return Err(format!(
                "{}: line {n}: expected `Key, value`, got \"{line}\"",
                path.display()
            ));
        };
        let (key, value) = (key.trim(), value.trim());
        if let Some((_, field)) = OPT_KEYS.iter().find(|(k, _)| *k == key) {
            *field(&mut o) = Some(value.parse().map_err(|_| {
                format!(
                    "{}: line {n}: {key} = \"{value}\" is not a number",
                    path.display()
                )
            })?);
        }
    }
    Ok(o)
}

pub fn write_opt(path: &Path, o: &RefOptions) -> Result<(), String> {
    let mut o = *o;
    let mut s = String::new();
    for (key, field) in OPT_KEYS {
        if let Some(v) = *field(&mut o) {
            let _ = writeln!(s, "{key}, {v}");
        }
    }
    std::fs::write(path, s).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// Parses `name=value` (the value may itself contain `=`).
pub fn parse_assignment(s: &str) -> Result<(String, String), String> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| format!("start value \"{s}\" is not of the form NAME=VALUE"))?;
    let k = k.trim();
    if k.is_empty() {
        return Err(format!("start value \"{s}\" has no variable name"));
    }
    Ok((k.to_string(), v.trim().to_string()))
}

/// Reads a start values file: one `name=value` per line, `#` comments.
pub fn read_start_file(path: &Path) -> Result<Vec<(String, String)>, String> {
    let text = read_text(path)?;
    content_lines(&text, "#")
        .map(|(n, line)| {
            parse_assignment(line).map_err(|e| format!("{}: line {n}: {e}", path.display()))
        })
        .collect()
}

/// The files of one case in a Cross-Check directory.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseFiles {
    pub model: String,
    pub reference: PathBuf,
    pub inputs: Option<PathBuf>,
    pub options: Option<PathBuf>,
    pub start_values: Option<PathBuf>,
}

/// Finds `<model>_ref.csv` (exactly one) and its companions in `dir`.
pub fn case_files(dir: &Path) -> Result<CaseFiles, String> {
    let entries = std::fs::read_dir(dir)
        .map_err(|e| format!("cannot read directory {}: {e}", dir.display()))?;
    let mut refs: Vec<String> = entries
        .filter_map(|e| e.ok())
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| n.ends_with("_ref.csv"))
        .collect();
    refs.sort();
    let model = match refs.as_slice() {
        [one] => one.trim_end_matches("_ref.csv").to_string(),
        [] => return Err(format!("{} holds no <model>_ref.csv", dir.display())),
        many => {
            return Err(format!(
                "{} holds several reference files ({}); name one",
                dir.display(),
                many.join(", ")
            ))
        }
    };
    let some = |suffix: &str| {
        let p = dir.join(format!("{model}{suffix}"));
        p.is_file().then_some(p)
    };
    Ok(CaseFiles {
        reference: dir.join(format!("{model}_ref.csv")),
        inputs: some("_in.csv"),
        options: some("_ref.opt"),
        start_values: some("_start.txt"),
        model,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("xcheck-files-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d.join(name)
    }

    #[test]
    fn csv_round_trip_keeps_every_bit() {
        let mut t = Table::new(vec!["a".into(), "b c".into()]);
        t.push_row(0.0, &[0.1 + 0.2, -1e-300]);
        t.push_row(1e-3, &[std::f64::consts::PI, 123456789.0]);
        t.push_row(1e-3, &[-0.0, 5e-324]);
        let p = tmp("round.csv");
        write_csv(&p, &t).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.starts_with("\"time\",\"a\",\"b c\"\n"), "{text}");
        let back = read_csv(&p).unwrap();
        assert_eq!(back.names, t.names);
        for (x, y) in back
            .columns
            .iter()
            .flatten()
            .zip(t.columns.iter().flatten())
        {
            // -0.0 is written as 0; every other value keeps its bits.
            assert!(
                x.to_bits() == y.to_bits() || (*x == 0.0 && *y == 0.0),
                "{x} vs {y}"
            );
        }
        assert_eq!(back.time, t.time);
    }

    #[test]
    fn bad_csv_is_refused_with_the_line() {
        let p = tmp("bad.csv");
        std::fs::write(&p, "\"time\",\"x\"\n0,1\n1,abc\n").unwrap();
        let e = read_csv(&p).unwrap_err();
        assert!(e.contains("line 3") && e.contains("abc"), "{e}");
        std::fs::write(&p, "\"time\",\"x\"\n1,1\n0,2\n").unwrap();
        assert!(read_csv(&p).unwrap_err().contains("before the previous"));
    }

    #[test]
    fn input_sampling_follows_fmpy() {
        let mut t = Table::new(vec!["u".into()]);
        for (time, v) in [(0.0, 0.0), (1.0, 1.0), (1.0, 5.0), (3.0, 7.0)] {
            t.push_row(time, &[v]);
        }
        let inp = InputTable {
            table: t.clone(),
            interpolation: Interpolation::Linear,
        };
        let at = |time: f64, after: bool| {
            let mut v = Vec::new();
            inp.sample(time, after, &mut v);
            v[0]
        };
        assert_eq!(at(-1.0, true), 0.0);
        assert_eq!(at(0.5, true), 0.5);
        // The jump at 1 s: before the event the first row, after it the last.
        assert_eq!(at(1.0, false), 1.0);
        assert_eq!(at(1.0, true), 5.0);
        assert_eq!(at(1.0 - 1e-12, true), 5.0);
        assert_eq!(at(2.0, true), 6.0);
        assert_eq!(at(9.0, true), 7.0);
        let held = InputTable {
            table: t,
            interpolation: Interpolation::Previous,
        };
        let mut v = Vec::new();
        held.sample(2.0, true, &mut v);
        assert_eq!(v, [5.0]);
        held.sample(3.0, true, &mut v);
        assert_eq!(v, [7.0]);
    }

    #[test]
    fn opt_and_start_files() {
        let p = tmp("x_ref.opt");
        std::fs::write(
            &p,
            "StartTime, 0.0   // s\nStopTime, 20\nStepSize, 0.001\nRelTol, 1e-6\nSolverType, FixedStep\n",
        )
        .unwrap();
        let o = read_opt(&p).unwrap();
        assert_eq!(o.start_time, Some(0.0));
        assert_eq!(o.stop_time, Some(20.0));
        assert_eq!(o.step_size, Some(0.001));
        assert_eq!(o.rel_tol, Some(1e-6));
        let s = tmp("x_start.txt");
        std::fs::write(&s, "# comment\ndamper_model = tanh\nk_t=2e5 # N/m\n").unwrap();
        assert_eq!(
            read_start_file(&s).unwrap(),
            [
                ("damper_model".to_string(), "tanh".to_string()),
                ("k_t".to_string(), "2e5".to_string())
            ]
        );
        assert!(parse_assignment("novalue").is_err());
        std::fs::write(tmp("x_ref.csv"), "\"time\",\"y\"\n0,1\n").unwrap();
        let case = case_files(p.parent().unwrap()).unwrap();
        assert_eq!(case.model, "x");
        assert_eq!(case.options.as_deref(), Some(p.as_path()));
        assert_eq!(case.start_values.as_deref(), Some(s.as_path()));
    }
}
