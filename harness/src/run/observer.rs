//! Result files: one CSV per FMU in the FMI Cross-Check layout (comma separated, a header
//! of quoted names exactly as in modelDescription.xml, first column `"time"`, one row per
//! communication point, no units or comments), numbers in the shortest form that reads
//! back to the same bits.

use super::system::{Cell, Column};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Shortest decimal text that parses back to exactly `x` (Rust's float formatting is
/// round-trip exact); exponent form for very small or large magnitudes.
pub fn format_real(x: f64, out: &mut String) {
    use std::fmt::Write as _;
    let a = x.abs();
    if x == 0.0 || (1e-5..1e16).contains(&a) || !x.is_finite() {
        let _ = write!(out, "{x}");
    } else {
        let _ = write!(out, "{x:e}");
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
