//! The recorded series of a run, keyed `"fmu.variable"`: read back from the master's CSV
//! files (one per FMU, `"time"` first, then the variables), or kept in memory as the run
//! goes by a [`Recorder`] observer (the same values: the CSV writes every real in the
//! shortest text that reads back to its bits).

use cosim::observer::{Observer, RunInfo};
use cosim::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

#[derive(Debug, Clone, Default)]
pub struct Traces {
    pub time: Vec<f64>,
    columns: BTreeMap<String, Vec<f64>>,
}

impl Traces {
    /// Reads `files` (paths of `<fmu>.csv` in `dir`).
    pub fn read(dir: &Path, files: &[PathBuf]) -> Result<Traces, String> {
        let mut t = Traces::default();
        for f in files {
            let fmu = f
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .ok_or_else(|| format!("{}: not a CSV file name", f.display()))?;
            let path = if f.is_absolute() {
                f.clone()
            } else {
                dir.join(f)
            };
            let mut r = csv::Reader::from_path(&path)
                .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
            let header: Vec<String> = r
                .headers()
                .map_err(|e| format!("{}: {e}", path.display()))?
                .iter()
                .map(str::to_string)
                .collect();
            let mut cols: Vec<Vec<f64>> = vec![Vec::new(); header.len()];
            for (line, rec) in r.records().enumerate() {
                let rec = rec.map_err(|e| format!("{}: {e}", path.display()))?;
                for (k, field) in rec.iter().enumerate().take(header.len()) {
                    // Booleans and integers read as numbers too; a string column is NaN.
                    let v = match field {
                        "true" => 1.0,
                        "false" => 0.0,
                        s => s.parse::<f64>().unwrap_or(f64::NAN),
                    };
                    cols[k].push(v);
                }
                if rec.len() < header.len() {
                    return Err(format!("{}: row {} is short", path.display(), line + 2));
                }
            }
            let mut it = header.into_iter().zip(cols);
            if let Some((name, time)) = it.next() {
                if name != "time" {
                    return Err(format!(
                        "{}: first column is {name:?}, not \"time\"",
                        path.display()
                    ));
                }
                if t.time.is_empty() {
                    t.time = time;
                } else if t.time.len() != time.len() {
                    return Err(format!(
                        "{}: row count differs from the other files",
                        path.display()
                    ));
                }
            }
            for (name, v) in it {
                t.columns.insert(format!("{fmu}.{name}"), v);
            }
        }
        Ok(t)
    }

    /// Traces from series in memory (`"fmu.variable"` -> values, one per `time`).
    pub fn from_series(time: Vec<f64>, columns: BTreeMap<String, Vec<f64>>) -> Traces {
        Traces { time, columns }
    }

    pub fn get(&self, name: &str) -> Option<&[f64]> {
        self.columns.get(name).map(Vec::as_slice)
    }

    /// Index of the sample at time `t` (the nearest; `None` beyond the recorded run).
    pub fn index_at(&self, t: f64) -> Option<usize> {
        let (first, last) = (*self.time.first()?, *self.time.last()?);
        if t < first - 1e-9 || t > last + 1e-9 {
            return None;
        }
        let k = self.time.partition_point(|&x| x < t - 1e-9);
        Some(k.min(self.time.len() - 1))
    }

    /// `(t, value)` pairs of one series, every `stride`-th sample within `[from, to]`.
    pub fn points(
        &self,
        name: &str,
        from: f64,
        to: f64,
        stride: usize,
        scale: f64,
    ) -> Vec<(f64, f64)> {
        let Some(v) = self.get(name) else {
            return Vec::new();
        };
        self.time
            .iter()
            .zip(v)
            .enumerate()
            .filter(|(k, (t, _))| k % stride.max(1) == 0 && **t >= from - 1e-9 && **t <= to + 1e-9)
            .map(|(_, (t, x))| (*t, x * scale))
            .collect()
    }

    /// Every series, `"fmu.variable"` -> values.
    pub fn columns(&self) -> &BTreeMap<String, Vec<f64>> {
        &self.columns
    }

    /// Drops every series but `keep` (memory: only the figure runs keep their traces).
    pub fn retain(&mut self, keep: &[&str]) {
        self.columns.retain(|k, _| keep.contains(&k.as_str()));
    }
}

/// An observer that keeps the CSV columns of a run in memory, as [`Traces::read`] would
/// read them from the files the master writes: the time, then `"<fmu>.<variable>"` for
/// every column of every FMU's CSV file (booleans as 1 or 0, integers as their value,
/// strings as NaN). The series are handed over through [`Recorder::handle`] when the run
/// finishes (complete or not).
#[derive(Default)]
pub struct Recorder {
    /// Row index and key of each CSV column, in file (FMU) order then row order.
    cells: Vec<(usize, String)>,
    time: Vec<f64>,
    values: Vec<Vec<f64>>,
    done: Arc<Mutex<Option<Traces>>>,
}

impl Recorder {
    /// Where the traces appear once the run has finished.
    pub fn handle(&self) -> Arc<Mutex<Option<Traces>>> {
        Arc::clone(&self.done)
    }
}

impl Observer for Recorder {
    fn simulation_started(&mut self, run: &RunInfo) -> Result<(), String> {
        // The CSV observer's files: one per FMU (in FMU order) with its CSV columns.
        self.cells.clear();
        for (i, fmu) in run.slaves.iter().enumerate() {
            for (k, c) in run.columns.iter().enumerate() {
                if c.csv && c.slave == i {
                    self.cells.push((k, format!("{fmu}.{}", c.name)));
                }
            }
        }
        let rows = usize::try_from(run.steps_planned)
            .unwrap_or(0)
            .saturating_add(1)
            .min(1 << 24);
        self.time = Vec::with_capacity(rows);
        self.values = vec![Vec::with_capacity(rows); self.cells.len()];
        Ok(())
    }

    fn step_complete(&mut self, t: f64, row: &[Value]) {
        self.time.push(t);
        for ((k, _), out) in self.cells.iter().zip(&mut self.values) {
            out.push(match &row[*k] {
                Value::Real(x) => *x,
                Value::Integer(x) => f64::from(*x),
                Value::Boolean(b) => f64::from(u8::from(*b)),
                Value::String(_) => f64::NAN,
            });
        }
    }

    fn simulation_finished(
        &mut self,
        _run: &RunInfo,
    ) -> Result<Vec<(String, serde_json::Value)>, String> {
        let mut columns = BTreeMap::new();
        for ((_, key), v) in self.cells.drain(..).zip(self.values.drain(..)) {
            columns.insert(key, v);
        }
        let time = std::mem::take(&mut self.time);
        *self.done.lock().unwrap_or_else(|p| p.into_inner()) = Some(Traces { time, columns });
        Ok(Vec::new())
    }
}
