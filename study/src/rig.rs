//! `harness rig`: the damper test bench (the paper's Fig. 2). Drives each damper model of
//! the plant (`suspension::plant::damper`, coil lag included) along the training and
//! held-out strokes of `scenarios.md` section 2 and writes the bench data as CSV, one file
//! per model and stroke set: `<out>/<model>_<set>.csv`.
//!
//! File format: `#` comment lines (model, set, sampling, the number of data rows, one line
//! per stroke), then the header
//! `stroke,time_s,displacement_m,velocity_m_s,current_a,force_measured_n,force_tanh_n`
//! and one row per sample. Numbers are written in Rust's shortest round-trip form, so a
//! file read back gives the same bits as the bench run. [`read_bench_csv`] checks the
//! header, every field and the row count, and names the file, line and field it rejects.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;
use suspension::plant::DamperModel;
use suspension::training::{
    errors_by_current, run_bench, BenchConfig, BenchSample, Dataset, NominalModel, StrokeSet,
};

/// Column names of a bench file, in order.
pub const COLUMNS: [&str; 7] = [
    "stroke",
    "time_s",
    "displacement_m",
    "velocity_m_s",
    "current_a",
    "force_measured_n",
    "force_tanh_n",
];

/// Command-line arguments of `harness rig`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output folder [default: <workspace>/target/bench].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Damper models to drive (comma-separated): tanh, smooth_hysteretic, bouc_wen.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "tanh,smooth_hysteretic,bouc_wen"
    )]
    pub models: Vec<String>,
    /// RK4 substeps per 5 kHz sample for the damper's internal states.
    #[arg(long, default_value_t = BenchConfig::default().substeps)]
    pub substeps: u32,
    /// sign_width of the tanh-model column, m (default: the controller's).
    #[arg(long, default_value_t = BenchConfig::default().sign_width)]
    pub sign_width: f64,
}

/// Default bench folder.
pub fn default_bench_dir() -> PathBuf {
    crate::package::workspace_root()
        .join("target")
        .join("bench")
}

/// Path of the bench file of `model` and `set` inside `dir`.
pub fn bench_path(dir: &Path, model: DamperModel, set: StrokeSet) -> PathBuf {
    dir.join(format!("{}_{}.csv", model.as_str(), set.name()))
}

/// Entry point of `harness rig`; returns the process exit code.
pub fn main(args: Args) -> ExitCode {
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("harness rig: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(args: &Args) -> Result<(), String> {
    let t0 = Instant::now();
    let out = args.out.clone().unwrap_or_else(default_bench_dir);
    let models = args
        .models
        .iter()
        .map(|m| DamperModel::parse(m.trim()).map_err(|e| e.to_string()))
        .collect::<Result<Vec<_>, _>>()?;
    let cfg = BenchConfig {
        substeps: args.substeps,
        sign_width: args.sign_width,
        ..BenchConfig::default()
    };
    std::fs::create_dir_all(&out)
        .map_err(|e| format!("cannot create the output folder {}: {e}", out.display()))?;
    let nominal = NominalModel {
        sign_width: cfg.sign_width,
        ..NominalModel::controller_default()
    };
    println!(
        "damper bench: {} Hz, {} cycles per stroke (first {} dropped), {} RK4 substeps per sample; \
         coil switched on at each stroke's start (i_eff from {} A); tanh column with sign_width = {} m",
        cfg.sample_rate, cfg.cycles, cfg.dropped_cycles, cfg.substeps, cfg.coil_start, cfg.sign_width
    );
    println!("measured - tanh model (what the network has to learn), per current:");
    for &model in &models {
        for set in StrokeSet::ALL {
            let samples = run_bench(model, set, &cfg).map_err(|e| e.to_string())?;
            let path = bench_path(&out, model, set);
            write_bench_csv(&path, model, set, &cfg, &samples)?;
            let net = suspension::rbf::RbfNetwork::default_grid();
            let data = Dataset::new(&net, &samples, &nominal);
            let mut line = String::new();
            for e in errors_by_current(None, &samples, &data) {
                let _ = write!(
                    line,
                    "  {} A: max {:.1} / RMS {:.1} N;",
                    e.current, e.max_abs, e.rms
                );
            }
            println!(
                "  {:<18} {:<9} {:>8} rows -> {}\n   {}",
                model.as_str(),
                set.name(),
                samples.len(),
                path.display(),
                line.trim_end_matches(';')
            );
        }
    }
    println!("wall time {:.2} s", t0.elapsed().as_secs_f64());
    Ok(())
}

/// Writes bench samples as CSV (see the module documentation for the format).
pub fn write_bench_csv(
    path: &Path,
    model: DamperModel,
    set: StrokeSet,
    cfg: &BenchConfig,
    samples: &[BenchSample],
) -> Result<(), String> {
    let file = std::fs::File::create(path)
        .map_err(|e| format!("cannot create the bench file {}: {e}", path.display()))?;
    let mut w = std::io::BufWriter::new(file);
    let mut head = String::new();
    let _ = writeln!(head, "# mrd-aas damper bench data (harness rig)");
    let _ = writeln!(head, "# damper_model = {}", model.as_str());
    let _ = writeln!(head, "# stroke_set = {}", set.name());
    let _ = writeln!(head, "# sample_rate_hz = {}", cfg.sample_rate);
    let _ = writeln!(
        head,
        "# cycles = {}, dropped_cycles = {}, substeps = {}, coil_start_a = {}",
        cfg.cycles, cfg.dropped_cycles, cfg.substeps, cfg.coil_start
    );
    let _ = writeln!(
        head,
        "# sign_width_m = {} (force_tanh_n column)",
        cfg.sign_width
    );
    for (i, s) in set.motions().iter().enumerate() {
        let _ = writeln!(head, "# stroke {i}: {s}");
    }
    let _ = writeln!(head, "# rows = {}", samples.len());
    let _ = writeln!(head, "{}", COLUMNS.join(","));
    let io = |e: std::io::Error| format!("cannot write the bench file {}: {e}", path.display());
    w.write_all(head.as_bytes()).map_err(io)?;
    let mut line = String::with_capacity(160);
    for s in samples {
        line.clear();
        let _ = writeln!(
            line,
            "{},{},{},{},{},{},{}",
            s.stroke, s.time, s.displacement, s.velocity, s.current, s.force_measured, s.force_tanh
        );
        w.write_all(line.as_bytes()).map_err(io)?;
    }
    w.flush().map_err(io)?;
    Ok(())
}

/// A bench file read back.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchFile {
    pub damper_model: Option<String>,
    pub stroke_set: Option<String>,
    pub samples: Vec<BenchSample>,
}

/// Reads and checks a bench CSV file. Errors name the file, the line and the field.
pub fn read_bench_csv(path: &Path) -> Result<BenchFile, String> {
    let name = path.display();
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{name}: cannot read the bench file: {e}"))?;
    let mut rows_declared: Option<usize> = None;
    let mut damper_model = None;
    let mut stroke_set = None;
    let mut header_seen = false;
    let mut samples = Vec::new();
    for (k, raw) in text.lines().enumerate() {
        let line_no = k + 1;
        let line = raw.trim_end_matches('\r');
        if let Some(comment) = line.strip_prefix('#') {
            if let Some((key, value)) = comment.split_once('=') {
                let (key, value) = (key.trim(), value.trim());
                match key {
                    "rows" => {
                        rows_declared = Some(value.parse().map_err(|_| {
                            format!(
                                "{name}:{line_no}: field `rows`: expected a count, found {value:?}"
                            )
                        })?)
                    }
                    "damper_model" => damper_model = Some(value.to_string()),
                    "stroke_set" => stroke_set = Some(value.to_string()),
                    _ => {}
                }
            }
            continue;
        }
        if !header_seen {
            let cols: Vec<&str> = line.split(',').map(str::trim).collect();
            if cols != COLUMNS {
                return Err(format!(
                    "{name}:{line_no}: expected the header `{}`, found `{line}`",
                    COLUMNS.join(",")
                ));
            }
            header_seen = true;
            continue;
        }
        if line.is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != COLUMNS.len() {
            return Err(format!(
                "{name}:{line_no}: expected {} fields ({}), found {} (truncated or malformed row)",
                COLUMNS.len(),
                COLUMNS.join(","),
                fields.len()
            ));
        }
        let stroke: usize = fields[0].trim().parse().map_err(|_| {
            format!(
                "{name}:{line_no}: field `stroke`: expected a non-negative integer, found {:?}",
                fields[0]
            )
        })?;
        let mut v = [0.0f64; 6];
        for (i, slot) in v.iter_mut().enumerate() {
            let s = fields[i + 1].trim();
            *slot = match s.parse::<f64>() {
                Ok(x) if x.is_finite() => x,
                _ => {
                    return Err(format!(
                        "{name}:{line_no}: field `{}`: expected a finite number, found {s:?}",
                        COLUMNS[i + 1]
                    ))
                }
            };
        }
        if v[3] < 0.0 {
            return Err(format!(
                "{name}:{line_no}: field `current_a`: must be >= 0, found {}",
                v[3]
            ));
        }
        samples.push(BenchSample {
            stroke,
            time: v[0],
            displacement: v[1],
            velocity: v[2],
            current: v[3],
            force_measured: v[4],
            force_tanh: v[5],
        });
    }
    if !header_seen {
        return Err(format!(
            "{name}: no header line `{}` (empty or not a bench file)",
            COLUMNS.join(",")
        ));
    }
    let declared = rows_declared
        .ok_or_else(|| format!("{name}: field `rows`: missing comment line `# rows = N`"))?;
    if declared != samples.len() {
        return Err(format!(
            "{name}: field `rows`: the file declares {declared} data rows but holds {} (truncated?)",
            samples.len()
        ));
    }
    if samples.is_empty() {
        return Err(format!("{name}: no data rows"));
    }
    // A cut-off last line can still parse (a shortened number): the newline tells.
    if !text.ends_with('\n') {
        return Err(format!(
            "{name}:{}: the last row has no line end (truncated file?)",
            text.lines().count()
        ));
    }
    Ok(BenchFile {
        damper_model,
        stroke_set,
        samples,
    })
}
