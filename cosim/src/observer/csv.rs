//! Result files: one CSV per FMU in the FMI Cross-Check layout (comma separated, a header
//! of quoted names exactly as in modelDescription.xml, first column `"time"`, one row per
//! communication point, no units or comments), numbers in the shortest form that reads
//! back to the same bits.
//!
//! Recording is columnar: the step loop only copies each recorded value's bits into a
//! preallocated chunk of rows (no allocation, no formatting); full chunks go to a writer
//! thread that formats them and hands the chunk back for reuse. Memory stays bounded (a
//! few chunks in flight) however long the run.

use super::{Observer, RunInfo};
use crate::algorithm::{Cell, Column};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};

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

/// What a chunk slot holds (the bits are the value's; text slots index `Chunk::text`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Tag {
    Real,
    Integer,
    Boolean,
    /// A string, already quoted for the CSV.
    Text,
}

/// Rows of every CSV column, row-major: `width` slots per row, slot 0 the time. Sized
/// once; a row is written in place (no growth checks in the step loop).
struct Chunk {
    rows: usize,
    bits: Vec<u64>,
    tags: Vec<Tag>,
    /// Quoted strings of the text slots, reused between chunks (capacity kept).
    text: Vec<String>,
    text_used: usize,
}

impl Chunk {
    fn new(width: usize, rows: usize) -> Chunk {
        Chunk {
            rows: 0,
            bits: vec![0; width * rows],
            tags: vec![Tag::Real; width * rows],
            text: Vec::new(),
            text_used: 0,
        }
    }

    fn clear(&mut self) {
        self.rows = 0;
        self.text_used = 0;
    }
}

/// Stores a string cell, quoted as the CSV writes it, in the chunk's reused strings;
/// returns its index.
#[cold]
fn push_text(text: &mut Vec<String>, used: &mut usize, s: &str) -> u64 {
    if *used == text.len() {
        text.push(String::new());
    }
    let slot = &mut text[*used];
    slot.clear();
    slot.push('"');
    for c in s.chars() {
        if c == '"' {
            slot.push('"');
        }
        slot.push(c);
    }
    slot.push('"');
    *used += 1;
    (*used - 1) as u64
}

/// `v` in decimal, as `Display` writes it (without the formatting machinery).
fn push_int(out: &mut String, v: i32) {
    let mut digits = [0u8; 10];
    let mut n = v.unsigned_abs();
    let mut i = digits.len();
    loop {
        i -= 1;
        digits[i] = b'0' + (n % 10) as u8;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    if v < 0 {
        out.push('-');
    }
    for &d in &digits[i..] {
        out.push(d as char);
    }
}

/// The CSV of one FMU: its columns' chunk slots, and the last text of each real column
/// (a value with the same bits as in the row before is not formatted again).
struct CsvFile {
    path: PathBuf,
    writer: BufWriter<File>,
    /// Chunk slot of each CSV column (after the time).
    slots: Vec<usize>,
    last: Vec<Option<(u64, String)>>,
    line: String,
}

impl CsvFile {
    /// Create `dir/<fmu>.csv` with the header; `cols` are `(chunk slot, column)`.
    fn create(dir: &Path, fmu: &str, cols: &[(usize, &Column)]) -> std::io::Result<Self> {
        let path = dir.join(format!("{fmu}.csv"));
        let mut writer = BufWriter::with_capacity(1 << 16, File::create(&path)?);
        let mut header = vec![quote("time")];
        header.extend(cols.iter().map(|(_, c)| quote(&c.name)));
        writeln!(writer, "{}", header.join(","))?;
        Ok(CsvFile {
            path,
            writer,
            slots: cols.iter().map(|(s, _)| *s).collect(),
            last: vec![None; cols.len()],
            line: String::with_capacity(1024),
        })
    }

    /// The row of the chunk starting at slot `row`, after the time's text.
    fn write_row(&mut self, chunk: &Chunk, row: usize, time: &str) -> std::io::Result<()> {
        let line = &mut self.line;
        line.clear();
        line.push_str(time);
        for (c, &s) in self.slots.iter().enumerate() {
            line.push(',');
            let bits = chunk.bits[row + s];
            match chunk.tags[row + s] {
                Tag::Real => match &mut self.last[c] {
                    Some((b, text)) if *b == bits => line.push_str(text),
                    last => {
                        let at = line.len();
                        format_real(f64::from_bits(bits), line);
                        let text = &line[at..];
                        match last {
                            Some((b, t)) => {
                                *b = bits;
                                t.clear();
                                t.push_str(text);
                            }
                            None => *last = Some((bits, text.to_string())),
                        }
                    }
                },
                Tag::Integer => push_int(line, bits as u32 as i32),
                Tag::Boolean => line.push(if bits != 0 { '1' } else { '0' }),
                Tag::Text => line.push_str(&chunk.text[bits as usize]),
            }
        }
        line.push('\n');
        self.writer.write_all(line.as_bytes())
    }

    fn finish(mut self) -> std::io::Result<PathBuf> {
        self.writer.flush()?;
        Ok(self.path)
    }
}

/// Every file's rows of a chunk; the time is formatted once per row for all files.
fn write_chunk(
    files: &mut [CsvFile],
    chunk: &Chunk,
    width: usize,
    time: &mut String,
) -> Result<(), String> {
    for r in 0..chunk.rows {
        let row = r * width;
        time.clear();
        format_real(f64::from_bits(chunk.bits[row]), time);
        for f in files.iter_mut() {
            f.write_row(chunk, row, time)
                .map_err(|e| format!("cannot write {}: {e}", f.path.display()))?;
        }
    }
    Ok(())
}

/// Chunks queued to the writer at most (memory bound: a few chunks in flight).
const QUEUED: usize = 4;
/// Slots per chunk (rows = this / width, at least 64).
const CHUNK_SLOTS: usize = 1 << 16;

/// The columnar recorder: fills chunks in the step loop, a writer thread formats them.
struct Recorder {
    /// Row index of every chunk slot after the time.
    cells: Vec<usize>,
    width: usize,
    rows_per_chunk: usize,
    chunk: Chunk,
    tx: Option<SyncSender<Chunk>>,
    /// Chunks the writer is done with, for reuse.
    free: Receiver<Chunk>,
    handle: Option<std::thread::JoinHandle<Result<Vec<PathBuf>, String>>>,
}

impl Recorder {
    fn start(cells: Vec<usize>, mut files: Vec<CsvFile>) -> Recorder {
        let width = cells.len() + 1;
        let rows_per_chunk = (CHUNK_SLOTS / width).max(64);
        let (tx, rx) = sync_channel::<Chunk>(QUEUED);
        let (back, free) = sync_channel::<Chunk>(QUEUED + 2);
        let handle = std::thread::spawn(move || {
            let mut time = String::with_capacity(32);
            for mut chunk in rx {
                write_chunk(&mut files, &chunk, width, &mut time)?;
                chunk.clear();
                // Not taken back (the recorder finished, or enough spare): dropped.
                let _ = back.try_send(chunk);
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
        Recorder {
            cells,
            width,
            rows_per_chunk,
            chunk: Chunk::new(width, rows_per_chunk),
            tx: Some(tx),
            free,
            handle: Some(handle),
        }
    }

    #[inline]
    fn push(&mut self, t: f64, row: &[Cell]) {
        if self.tx.is_none() {
            return;
        }
        let c = &mut self.chunk;
        let at = c.rows * self.width;
        let bits = &mut c.bits[at..at + self.width];
        let tags = &mut c.tags[at..at + self.width];
        bits[0] = t.to_bits();
        tags[0] = Tag::Real;
        for ((b, tag), &i) in bits[1..].iter_mut().zip(&mut tags[1..]).zip(&self.cells) {
            (*tag, *b) = match &row[i] {
                Cell::Real(x) => (Tag::Real, x.to_bits()),
                Cell::Integer(x) => (Tag::Integer, *x as u32 as u64),
                Cell::Boolean(v) => (Tag::Boolean, *v as u64),
                Cell::String(s) => (Tag::Text, push_text(&mut c.text, &mut c.text_used, s)),
            };
        }
        c.rows += 1;
        if c.rows == self.rows_per_chunk {
            self.send();
        }
    }

    fn send(&mut self) {
        let next = self
            .free
            .try_recv()
            .unwrap_or_else(|_| Chunk::new(self.width, self.rows_per_chunk));
        let full = std::mem::replace(&mut self.chunk, next);
        // A send fails only when the writer stopped on an error; finish() reports it.
        if let Some(tx) = &self.tx {
            if tx.send(full).is_err() {
                self.tx = None;
            }
        }
    }

    /// Write what is left, close the files, return their paths.
    fn finish(mut self) -> Result<Vec<PathBuf>, String> {
        if self.chunk.rows > 0 {
            self.send();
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

/// Writes `dir/<slave>.csv` for every slave with recorded (CSV) columns, formatted on a
/// background thread; contributes `"files"` (file stem -> file name) to the summary.
pub struct CsvObserver {
    dir: PathBuf,
    recorder: Option<Recorder>,
    files: Vec<PathBuf>,
}

impl CsvObserver {
    /// Result files go to `dir` (created if missing).
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        CsvObserver {
            dir: dir.into(),
            recorder: None,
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
        // Chunk slots: the time, then every CSV column in row order.
        let cells: Vec<usize> = (0..run.columns.len())
            .filter(|&i| run.columns[i].csv)
            .collect();
        let mut csvs = Vec::new();
        for (i, n) in run.slaves.iter().enumerate() {
            let cols: Vec<(usize, &Column)> = cells
                .iter()
                .enumerate()
                .filter(|(_, &c)| run.columns[c].slave == i)
                .map(|(s, &c)| (s + 1, &run.columns[c]))
                .collect();
            if !cols.is_empty() {
                csvs.push(CsvFile::create(&self.dir, n, &cols).map_err(err)?);
            }
        }
        if !csvs.is_empty() {
            self.recorder = Some(Recorder::start(cells, csvs));
        }
        Ok(())
    }

    fn step_complete(&mut self, t: f64, row: &[Cell]) {
        if let Some(r) = &mut self.recorder {
            r.push(t, row);
        }
    }

    fn simulation_finished(
        &mut self,
        _run: &RunInfo,
    ) -> Result<Vec<(String, serde_json::Value)>, String> {
        self.files = match self.recorder.take() {
            Some(r) => r.finish()?,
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

    /// Rows across several chunks (64 rows each at this width) come out in order, each
    /// value as the row had it: a repeated real reuses its text, a changed one does not.
    #[test]
    fn columnar_chunks_write_every_row_in_order() {
        use crate::slave::VarType;
        let dir = std::env::temp_dir().join(format!("cosim-csv-chunks-{}", std::process::id()));
        let col = |slave: usize, name: &str, var_type, csv| Column {
            slave,
            fmu: ["a", "b"][slave].into(),
            name: name.into(),
            var_type,
            csv,
        };
        let columns = vec![
            col(0, "x", VarType::Real, true),
            col(1, "hidden", VarType::Real, false),
            col(1, "n", VarType::Integer, true),
            col(0, "on", VarType::Boolean, true),
            col(1, "s\"q", VarType::String, true),
        ];
        let slaves = vec!["a".to_string(), "b".to_string()];
        let run = RunInfo {
            columns: &columns,
            slaves: &slaves,
            start_time: 0.0,
            stop_time: 1.0,
            step: 0.5,
            steps_planned: 200,
            steps_done: 200,
        };
        let mut obs = CsvObserver::new(&dir);
        obs.simulation_started(&run).unwrap();
        let (mut a, mut b) = (String::from("\"time\",\"x\",\"on\"\n"), String::new());
        b.push_str("\"time\",\"n\",\"s\"\"q\"\n");
        for k in 0..200 {
            // x changes every third row; the hidden column never reaches a file.
            let x = 0.5 + (k / 3) as f64;
            let t = 0.5 * k as f64;
            let row = vec![
                Cell::Real(x),
                Cell::Real(-1.25),
                Cell::Integer(-k),
                Cell::Boolean(k % 2 == 0),
                Cell::String(format!("r\"{k}")),
            ];
            obs.step_complete(t, &row);
            let t_text = if k % 2 == 0 {
                format!("{}.0", k / 2)
            } else {
                format!("{t}")
            };
            a.push_str(&format!(
                "{t_text},{x},{}\n",
                if k % 2 == 0 { 1 } else { 0 }
            ));
            b.push_str(&format!("{t_text},{},\"r\"\"{k}\"\n", -k));
        }
        obs.simulation_finished(&run).unwrap();
        assert_eq!(std::fs::read_to_string(dir.join("a.csv")).unwrap(), a);
        assert_eq!(std::fs::read_to_string(dir.join("b.csv")).unwrap(), b);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn integers_as_display_writes_them() {
        for v in [0, 7, -7, 10, -100, 123456789, i32::MAX, i32::MIN] {
            let mut s = String::new();
            push_int(&mut s, v);
            assert_eq!(s, v.to_string());
        }
    }

    #[test]
    fn header_names_are_quoted_and_escaped() {
        assert_eq!(quote("z_s"), "\"z_s\"");
        assert_eq!(quote("a\"b"), "\"a\"\"b\"");
    }
}
