//! Result files: one CSV per FMU in the FMI Cross-Check layout (comma separated, a header
//! of quoted names exactly as in modelDescription.xml, first column `"time"`, one row per
//! communication point, no units or comments), numbers in the shortest form that reads
//! back to the same bits.

use super::{Observer, RunInfo};
use crate::algorithm::{Cell, Column};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Shortest decimal text that parses back to exactly `x` (ryu; exponent form for very
/// small or large magnitudes). Non-finite values as `NaN`, `inf`, `-inf`.
#[inline]
pub fn format_real(x: f64, out: &mut String) {
    if x.is_finite() {
        out.push_str(ryu::Buffer::new().format_finite(x));
    } else if x.is_nan() {
        out.push_str("NaN");
    } else if x > 0.0 {
        out.push_str("inf");
    } else {
        out.push_str("-inf");
    }
}

fn quote(name: &str) -> String {
    format!("\"{}\"", name.replace('"', "\"\""))
}

/// The CSV of one FMU.
pub struct CsvFile {
    pub path: PathBuf,
    writer: BufWriter<File>,
    cols: Vec<usize>,
    line: String,
}

impl CsvFile {
    /// Create `dir/<fmu>.csv` for the CSV columns of FMU `slave`.
    pub fn create(
        dir: &Path,
        fmu: &str,
        slave: usize,
        columns: &[Column],
    ) -> std::io::Result<Self> {
        let path = dir.join(format!("{fmu}.csv"));
        let mut writer = BufWriter::with_capacity(1 << 16, File::create(&path)?);
        let cols: Vec<usize> = columns
            .iter()
            .enumerate()
            .filter(|(_, c)| c.slave == slave && c.csv)
            .map(|(i, _)| i)
            .collect();
        let mut header = vec![quote("time")];
        header.extend(cols.iter().map(|&i| quote(&columns[i].name)));
        writeln!(writer, "{}", header.join(","))?;
        Ok(CsvFile {
            path,
            writer,
            cols,
            line: String::with_capacity(1024),
        })
    }

    pub fn write_row(&mut self, t: f64, row: &[Cell]) -> std::io::Result<()> {
        self.line.clear();
        format_real(t, &mut self.line);
        for &i in &self.cols {
            self.line.push(',');
            match &row[i] {
                Cell::Real(x) => format_real(*x, &mut self.line),
                Cell::Integer(x) => {
                    use std::fmt::Write as _;
                    let _ = write!(self.line, "{x}");
                }
                Cell::Boolean(b) => self.line.push(if *b { '1' } else { '0' }),
                Cell::String(s) => self.line.push_str(&quote(s)),
            }
        }
        self.line.push('\n');
        self.writer.write_all(self.line.as_bytes())
    }

    pub fn finish(mut self) -> std::io::Result<PathBuf> {
        self.writer.flush()?;
        Ok(self.path)
    }
}

/// Rows per batch handed to the writer thread.
const BATCH: usize = 256;

/// A batch of rows: `(time, row)`.
type Batch = Vec<(f64, Vec<Cell>)>;

/// Writes the CSV files on a background thread, so formatting numbers (the costly part
/// of recording) overlaps with stepping. Rows go in order through a bounded channel: the
/// files are the same as written inline, and memory stays bounded.
pub struct CsvSink {
    tx: Option<std::sync::mpsc::SyncSender<Batch>>,
    batch: Batch,
    handle: Option<std::thread::JoinHandle<Result<Vec<PathBuf>, String>>>,
}

impl CsvSink {
    pub fn start(mut files: Vec<CsvFile>) -> Self {
        if files.is_empty() {
            return CsvSink {
                tx: None,
                batch: Vec::new(),
                handle: None,
            };
        }
        let (tx, rx) = std::sync::mpsc::sync_channel::<Batch>(8);
        let handle = std::thread::spawn(move || {
            for batch in rx {
                for (t, row) in &batch {
                    for f in files.iter_mut() {
                        f.write_row(*t, row)
                            .map_err(|e| format!("cannot write {}: {e}", f.path.display()))?;
                    }
                }
            }
            files
                .into_iter()
                .map(|f| {
                    let p = f.path.clone();
                    f.finish()
                        .map_err(|e| format!("cannot write {}: {e}", p.display()))
                })
                .collect()
        });
        CsvSink {
            tx: Some(tx),
            batch: Vec::with_capacity(BATCH),
            handle: Some(handle),
        }
    }

    pub fn push(&mut self, t: f64, row: &[Cell]) {
        if self.tx.is_none() {
            return;
        }
        self.batch.push((t, row.to_vec()));
        if self.batch.len() == BATCH {
            self.flush();
        }
    }

    fn flush(&mut self) {
        let b = std::mem::replace(&mut self.batch, Vec::with_capacity(BATCH));
        // A send fails only when the writer stopped on an error; finish() reports it.
        if let Some(tx) = &self.tx {
            if tx.send(b).is_err() {
                self.tx = None;
            }
        }
    }

    /// Write what is left, close the files, return their paths.
    pub fn finish(mut self) -> Result<Vec<PathBuf>, String> {
        if !self.batch.is_empty() {
            self.flush();
        }
        self.tx = None;
        match self.handle.take() {
            None => Ok(Vec::new()),
            Some(h) => h
                .join()
                .map_err(|_| "the CSV writer thread panicked".to_string())?,
        }
    }
}

/// Writes `dir/<slave>.csv` for every slave with recorded (CSV) columns, on a background
/// thread; contributes `"files"` (file stem -> file name) to the summary.
pub struct CsvObserver {
    dir: PathBuf,
    sink: Option<CsvSink>,
    files: Vec<PathBuf>,
}

impl CsvObserver {
    /// Result files go to `dir` (created if missing).
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        CsvObserver {
            dir: dir.into(),
            sink: None,
            files: Vec::new(),
        }
    }

    /// The files written (after the run).
    pub fn files(&self) -> &[PathBuf] {
        &self.files
    }
}

impl Observer for CsvObserver {
    fn simulation_started(&mut self, run: &RunInfo) -> Result<(), String> {
        let err = |e: std::io::Error| format!("cannot write {}: {e}", self.dir.display());
        std::fs::create_dir_all(&self.dir).map_err(err)?;
        let mut csvs = Vec::new();
        for (i, n) in run.slaves.iter().enumerate() {
            if run.columns.iter().any(|c| c.slave == i && c.csv) {
                csvs.push(CsvFile::create(&self.dir, n, i, run.columns).map_err(err)?);
            }
        }
        self.sink = Some(CsvSink::start(csvs));
        Ok(())
    }

    fn step_complete(&mut self, t: f64, row: &[Cell]) {
        if let Some(s) = &mut self.sink {
            s.push(t, row);
        }
    }

    fn simulation_finished(
        &mut self,
        _run: &RunInfo,
    ) -> Result<Vec<(String, serde_json::Value)>, String> {
        self.files = match self.sink.take() {
            Some(s) => s.finish()?,
            None => Vec::new(),
        };
        let files: serde_json::Map<String, serde_json::Value> = self
            .files
            .iter()
            .map(|p| {
                let name = |s: Option<&std::ffi::OsStr>| {
                    s.map(|s| s.to_string_lossy().into_owned())
                        .unwrap_or_default()
                };
                (name(p.file_stem()), serde_json::json!(name(p.file_name())))
            })
            .collect();
        Ok(vec![("files".into(), files.into())])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reals_round_trip_bit_for_bit() {
        let xs = [
            0.1,
            1.0 / 3.0,
            -2.5e-7,
            6.02214076e23,
            1e-300,
            f64::MIN_POSITIVE,
            123456.789,
            -0.0,
            0.0010000000000000009,
            f64::MAX,
        ];
        for x in xs {
            let mut s = String::new();
            format_real(x, &mut s);
            let back: f64 = s.parse().unwrap();
            assert_eq!(back.to_bits(), x.to_bits(), "{x} -> {s}");
        }
        let mut s = String::new();
        format_real(1e-300, &mut s);
        assert_eq!(s, "1e-300");
    }

    #[test]
    fn header_names_are_quoted_and_escaped() {
        assert_eq!(quote("z_s"), "\"z_s\"");
        assert_eq!(quote("a\"b"), "\"a\"\"b\"");
    }
}
