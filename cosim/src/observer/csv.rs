//! Result files: one CSV per FMU in the FMI Cross-Check layout (comma separated, a header
//! of quoted names exactly as in modelDescription.xml, first column `"time"`, one row per
//! communication point, no units or comments), numbers in the shortest form that reads
//! back to the same bits.
//!
//! Recording is columnar: the step loop only copies each recorded value's bits into a
//! preallocated chunk of rows (no allocation, no formatting); full chunks go to a writer
//! thread that formats them straight into each file's byte buffer and hands the chunk
//! back for reuse. Memory stays bounded (a few chunks in flight) however long the run.

use super::{Observer, RunInfo};
use crate::algorithm::{Cell, Column};
use crate::slave::VarType;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};

/// Room for the text of any one real or integer, plus the slack a fixed-size copy of
/// [`Text::bytes`] writes past it.
const SLOT: usize = 32;

/// The text of one number, in a fixed-size array (copied whole, used up to `len`).
#[derive(Clone, Copy)]
struct Text {
    bytes: [u8; SLOT],
    len: usize,
}

impl Text {
    const EMPTY: Text = Text {
        bytes: [0; SLOT],
        len: 0,
    };

    #[cfg(test)]
    fn as_bytes(&self) -> &[u8] {
        &self.bytes[..self.len]
    }
}

/// Where zmij's exponent of a magnitude >= 1e16 has its '+' ("e+dd" or "e+ddd"; ryu
/// writes no '+').
#[inline(always)]
fn plus_at(s: &[u8]) -> Option<usize> {
    let n = s.len();
    if n >= 4 && s[n - 3] == b'+' {
        Some(n - 3)
    } else if n >= 5 && s[n - 4] == b'+' {
        Some(n - 4)
    } else {
        None
    }
}

/// Shortest decimal text that parses back to exactly `x`, as ryu writes it (zmij, with
/// its `e+` exponents written `e`; exponent form for very small or large magnitudes).
/// Non-finite values as `NaN`, `inf`, `-inf`.
#[inline(always)]
fn real_text(x: f64, buf: &mut zmij::Buffer) -> Text {
    let mut t = Text::EMPTY;
    if x.is_finite() {
        let s = buf.format_finite(x).as_bytes();
        copy_small(&mut t.bytes, s);
        t.len = s.len();
        if let Some(p) = plus_at(s) {
            t.bytes.copy_within(p + 1..s.len(), p);
            t.len -= 1;
        }
    } else {
        let s = non_finite(x).as_bytes();
        t.bytes[..s.len()].copy_from_slice(s);
        t.len = s.len();
    }
    t
}

#[cold]
fn non_finite(x: f64) -> &'static str {
    if x.is_nan() {
        "NaN"
    } else if x > 0.0 {
        "inf"
    } else {
        "-inf"
    }
}

/// `src` (at most [`SLOT`] bytes) to the start of `dst` with fixed-size moves (no call
/// to `memcpy` for a few bytes).
#[inline(always)]
fn copy_small(dst: &mut [u8; SLOT], src: &[u8]) {
    let n = src.len();
    if n >= 16 {
        dst[..16].copy_from_slice(&src[..16]);
        dst[n - 16..n].copy_from_slice(&src[n - 16..]);
    } else if n >= 8 {
        dst[..8].copy_from_slice(&src[..8]);
        dst[n - 8..n].copy_from_slice(&src[n - 8..]);
    } else if n >= 4 {
        dst[..4].copy_from_slice(&src[..4]);
        dst[n - 4..n].copy_from_slice(&src[n - 4..]);
    } else if n > 0 {
        dst[0] = src[0];
        dst[n / 2] = src[n / 2];
        dst[n - 1] = src[n - 1];
    }
}

/// Shortest decimal text that parses back to exactly `x` (as ryu writes it; exponent form
/// for very small or large magnitudes). Non-finite values as `NaN`, `inf`, `-inf`.
#[inline]
pub fn format_real(x: f64, out: &mut String) {
    if x.is_finite() {
        let mut buf = zmij::Buffer::new();
        let s = buf.format_finite(x);
        match plus_at(s.as_bytes()) {
            None => out.push_str(s),
            Some(p) => {
                out.push_str(&s[..p]);
                out.push_str(&s[p + 1..]);
            }
        }
    } else {
        out.push_str(non_finite(x));
    }
}

/// Formats every value of `xs` as the CSV writer does (for `harness bench`'s figure of
/// the formatting alone); returns the bytes written.
#[doc(hidden)]
pub fn format_like_the_writer(xs: &[f64]) -> usize {
    let mut buf = zmij::Buffer::new();
    xs.iter()
        .map(|&x| std::hint::black_box(real_text(x, &mut buf)).len)
        .sum()
}

fn quote(name: &str) -> String {
    format!("\"{}\"", name.replace('"', "\"\""))
}

/// Rows of every CSV column, row-major: `width` slots per row, slot 0 the time (a real's
/// bits, an integer as `u32`, a boolean as 0 or 1, a string as its index in `text`; the
/// column's type tells which). Sized once; a row is written in place (no growth checks
/// in the step loop).
struct Chunk {
    rows: usize,
    bits: Vec<u64>,
    /// Quoted strings of the text slots, reused between chunks (capacity kept).
    text: Vec<String>,
    text_used: usize,
}

impl Chunk {
    fn new(width: usize, rows: usize) -> Chunk {
        Chunk {
            rows: 0,
            bits: vec![0; width * rows],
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

/// "00" to "99".
const PAIRS: [[u8; 2]; 100] = {
    let mut t = [[0u8; 2]; 100];
    let mut i = 0;
    while i < 100 {
        t[i] = [b'0' + (i / 10) as u8, b'0' + (i % 10) as u8];
        i += 1;
    }
    t
};

/// `v` in decimal, as `Display` writes it (without the formatting machinery): two digits
/// at a time from the last, then one small copy.
#[inline]
fn int_text(v: i32) -> Text {
    let mut digits = [0u8; 16];
    let mut n = v.unsigned_abs();
    let mut i = digits.len();
    while n >= 100 {
        i -= 2;
        digits[i..i + 2].copy_from_slice(&PAIRS[(n % 100) as usize]);
        n /= 100;
    }
    if n >= 10 {
        i -= 2;
        digits[i..i + 2].copy_from_slice(&PAIRS[n as usize]);
    } else {
        i -= 1;
        digits[i] = b'0' + n as u8;
    }
    if v < 0 {
        i -= 1;
        digits[i] = b'-';
    }
    let mut t = Text::EMPTY;
    copy_small(&mut t.bytes, &digits[i..]);
    t.len = digits.len() - i;
    t
}

/// Bytes a file's buffer holds before they are written (one `write` per this much).
const FILE_BUFFER: usize = 1 << 18;

/// One CSV's output: a fixed buffer written in place at `pos` (fixed-size copies may
/// write up to [`SLOT`] bytes past `pos`, which the room check keeps inside `buf`).
struct Out {
    file: File,
    buf: Vec<u8>,
    pos: usize,
}

impl Out {
    /// At least `n` bytes (plus the copies' slack) free at `pos`: writes the buffer out
    /// when it is short, and grows it for a row longer than the buffer.
    #[inline]
    fn room(&mut self, n: usize) -> std::io::Result<()> {
        if self.pos + n + SLOT > self.buf.len() {
            self.flush()?;
            if n + SLOT > self.buf.len() {
                self.buf.resize(n + SLOT, 0);
            }
        }
        Ok(())
    }

    #[inline(always)]
    fn put_text(&mut self, t: &Text) {
        self.buf[self.pos..self.pos + SLOT].copy_from_slice(&t.bytes);
        self.pos += t.len;
    }

    #[inline(always)]
    fn put_byte(&mut self, b: u8) {
        self.buf[self.pos] = b;
        self.pos += 1;
    }

    fn put_slice(&mut self, s: &[u8]) {
        self.buf[self.pos..self.pos + s.len()].copy_from_slice(s);
        self.pos += s.len();
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.write_all(&self.buf[..self.pos])?;
        self.pos = 0;
        Ok(())
    }
}

/// The CSV of one FMU: its columns' chunk slots and types, and the last text of each real
/// column (a value with the same bits as in the row before is not formatted again).
struct CsvFile {
    path: PathBuf,
    out: Out,
    /// Chunk slot of each CSV column (after the time).
    slots: Vec<usize>,
    kinds: Vec<VarType>,
    last: Vec<(u64, Text)>,
    /// Bytes of a row without its strings, at most.
    row_max: usize,
    has_text: bool,
}

impl CsvFile {
    /// Create `dir/<fmu>.csv` with the header; `cols` are `(chunk slot, column)`.
    fn create(dir: &Path, fmu: &str, cols: &[(usize, &Column)]) -> std::io::Result<Self> {
        let path = dir.join(format!("{fmu}.csv"));
        let file = File::create(&path)?;
        let mut header = vec![quote("time")];
        header.extend(cols.iter().map(|(_, c)| quote(&c.name)));
        let mut out = Out {
            file,
            buf: vec![0; FILE_BUFFER],
            pos: 0,
        };
        let header = header.join(",") + "\n";
        out.room(header.len())?;
        out.put_slice(header.as_bytes());
        let kinds: Vec<VarType> = cols.iter().map(|(_, c)| c.var_type).collect();
        Ok(CsvFile {
            path,
            out,
            slots: cols.iter().map(|(s, _)| *s).collect(),
            // Any start works: the text is that of the bits.
            last: vec![(u64::MAX, real_text(f64::NAN, &mut zmij::Buffer::new())); cols.len()],
            row_max: SLOT * (cols.len() + 2),
            has_text: kinds.contains(&VarType::String),
            kinds,
        })
    }

    /// The row of the chunk starting at slot `row`, after the time's text.
    #[inline]
    fn write_row(
        &mut self,
        chunk: &Chunk,
        row: usize,
        time: &Text,
        zb: &mut zmij::Buffer,
    ) -> std::io::Result<()> {
        let mut need = self.row_max;
        if self.has_text {
            for (&s, &k) in self.slots.iter().zip(&self.kinds) {
                if k == VarType::String {
                    need += chunk.text[chunk.bits[row + s] as usize].len();
                }
            }
        }
        self.out.room(need)?;
        let out = &mut self.out;
        out.put_text(time);
        for ((&s, &k), last) in self.slots.iter().zip(&self.kinds).zip(&mut self.last) {
            out.put_byte(b',');
            let bits = chunk.bits[row + s];
            match k {
                VarType::Real => {
                    if last.0 != bits {
                        *last = (bits, real_text(f64::from_bits(bits), zb));
                    }
                    out.put_text(&last.1);
                }
                VarType::Integer => out.put_text(&int_text(bits as u32 as i32)),
                VarType::Boolean => out.put_byte(if bits != 0 { b'1' } else { b'0' }),
                VarType::String => out.put_slice(chunk.text[bits as usize].as_bytes()),
            }
        }
        out.put_byte(b'\n');
        Ok(())
    }

    fn finish(mut self) -> std::io::Result<PathBuf> {
        self.out.flush()?;
        Ok(self.path)
    }
}

/// Every file's rows of a chunk; the time is formatted once per row for all files.
fn write_chunk(
    files: &mut [CsvFile],
    chunk: &Chunk,
    width: usize,
    zb: &mut zmij::Buffer,
) -> Result<(), String> {
    for r in 0..chunk.rows {
        let row = r * width;
        let time = real_text(f64::from_bits(chunk.bits[row]), zb);
        for f in files.iter_mut() {
            f.write_row(chunk, row, &time, zb)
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
            let mut zb = zmij::Buffer::new();
            for mut chunk in rx {
                write_chunk(&mut files, &chunk, width, &mut zb)?;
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
        bits[0] = t.to_bits();
        for (b, &i) in bits[1..].iter_mut().zip(&self.cells) {
            *b = match &row[i] {
                Cell::Real(x) => x.to_bits(),
                Cell::Integer(x) => *x as u32 as u64,
                Cell::Boolean(v) => *v as u64,
                Cell::String(s) => push_text(&mut c.text, &mut c.text_used, s),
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

    /// The text is ryu's (what the CSVs held before zmij) on every kind of value: the
    /// fixed and exponent forms, both exponent signs, subnormals, random bit patterns.
    #[test]
    fn reals_as_ryu_writes_them() {
        let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut zb = zmij::Buffer::new();
        let mut rb = ryu::Buffer::new();
        let mut checked = 0;
        for k in 0..2_000_000u64 {
            let r = next();
            let x = match k % 5 {
                0 => f64::from_bits(r),
                1 => (r >> 11) as f64 / (1u64 << 53) as f64 * 80.0 - 40.0,
                2 => (r % 100_000) as f64 * 10f64.powi((r >> 32) as i32 % 60 - 30),
                3 => f64::from_bits(r & 0x800F_FFFF_FFFF_FFFF), // subnormal or zero
                _ => (r as i64 >> (r % 63)) as f64,
            };
            let t = real_text(x, &mut zb);
            let want = if x.is_finite() {
                rb.format_finite(x)
            } else if x.is_nan() {
                "NaN"
            } else if x > 0.0 {
                "inf"
            } else {
                "-inf"
            };
            assert_eq!(t.as_bytes(), want.as_bytes(), "{x:e}");
            checked += 1;
        }
        assert_eq!(checked, 2_000_000);
        for x in [
            1e16,
            1e22,
            1.5e300,
            f64::MAX,
            -1e100,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            let mut s = String::new();
            format_real(x, &mut s);
            assert!(!s.contains('+'), "{s}");
        }
    }

    #[test]
    fn small_copies_copy_every_length() {
        let src: Vec<u8> = (1..=SLOT as u8).collect();
        for n in 0..=SLOT {
            let mut dst = [0u8; SLOT];
            copy_small(&mut dst, &src[..n]);
            assert_eq!(&dst[..n], &src[..n], "length {n}");
            assert!(dst[n..].iter().all(|&b| b == 0), "length {n}");
        }
    }

    #[test]
    fn integers_as_display_writes_them() {
        let edges = [
            999_999,
            123_456_789,
            999_999_999,
            1_000_000_000,
            i32::MAX,
            i32::MIN,
        ];
        for v in (-100_000..=100_000).chain(edges) {
            assert_eq!(int_text(v).as_bytes(), v.to_string().as_bytes());
        }
    }

    #[test]
    fn header_names_are_quoted_and_escaped() {
        assert_eq!(quote("z_s"), "\"z_s\"");
        assert_eq!(quote("a\"b"), "\"a\"\"b\"");
    }
}
