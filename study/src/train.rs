//! `harness train`: fits the controller's RBF network to the damper bench data
//! (controller.md section 5, the paper's eq. 11-14 and Fig. 3).
//!
//! 1. Bench data of the default damper (`smooth_hysteretic`) on the training strokes: read
//!    from `--bench <dir>` (files of `harness rig`) or, by default, generated in process by
//!    the same bench code (bit-identical to the files).
//! 2. Default 6 x 9 x 4 grid, target `F_m - F_d` with the controller's nominal tanh model,
//!    inputs by the network's own scaling. Ridge least-squares start, then the gradient
//!    law with momentum (weights only by default; `--refine weights_and_grid` also moves
//!    the grid's per-axis coordinates and shared width, which keeps a tensor grid).
//! 3. Writes the network JSON atomically (temporary file + rename: a failed training
//!    never touches the previous file), the error table (CSV + markdown) and the Fig. 3
//!    plots, and prints the wall time.
//!
//! `--closed-loop` adds the check without FMUs: plant and controller from `suspension`,
//! flat road, no delay, 300 kg, the Table 3 setpoint, network off and on.

use crate::closed_loop::{closed_loop_comparison, closed_loop_markdown};
mod report;
pub use report::{error_table, fig3, ErrorTable};

use crate::rig::{bench_path, read_bench_csv};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;
use suspension::plant::DamperModel;
use suspension::rbf::{InputScaling, RbfNetwork};
use suspension::training::{
    fit_least_squares, refine_gradient, residual_split, run_bench, target_failures, BenchConfig,
    BenchSample, Dataset, GradientConfig, LeastSquaresConfig, NominalModel, RefineMode, StrokeSet,
};

/// Command-line arguments of `harness train`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Folder with the bench files of `harness rig` (<model>_training.csv,
    /// <model>_held_out.csv); without it the bench data is generated in process.
    #[arg(long)]
    pub bench: Option<PathBuf>,
    /// Damper model the network is trained on.
    #[arg(long, default_value = "smooth_hysteretic")]
    pub model: String,
    /// Network JSON to write [default: <workspace>/fmu-controller/resources/rbf_network.json].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Folder for the error table and the figures [default: <workspace>/target/train].
    #[arg(long)]
    pub report_dir: Option<PathBuf>,
    /// Evaluate this network file instead of training (nothing is written but the report).
    #[arg(long)]
    pub evaluate: Option<PathBuf>,
    /// Ridge of the least-squares start, relative to the mean Gram diagonal.
    #[arg(long, default_value_t = LeastSquaresConfig::default().ridge)]
    pub ridge: f64,
    /// What the gradient law moves: weights, or weights_and_grid.
    #[arg(long, default_value = "weights_and_grid")]
    pub refine: String,
    /// Gradient epochs (0: least squares only).
    #[arg(long, default_value_t = GradientConfig::default().epochs)]
    pub epochs: u32,
    /// Learning rate of the weights (eq. 11).
    #[arg(long, default_value_t = GradientConfig::default().eta_weights)]
    pub eta: f64,
    /// First grid step of weights_and_grid: largest move of a coordinate or the width, in chi.
    #[arg(long, default_value_t = GradientConfig::default().grid_step)]
    pub grid_step: f64,
    /// Momentum mu in [0, 1) (eq. 14).
    #[arg(long, default_value_t = GradientConfig::default().momentum)]
    pub momentum: f64,
    /// Seed of the sample order of the gradient epochs.
    #[arg(long, default_value_t = GradientConfig::default().seed)]
    pub seed: u64,
    /// Visit every stride-th sample per gradient epoch.
    #[arg(long, default_value_t = GradientConfig::default().stride)]
    pub stride: usize,
    /// sign_width of the nominal tanh model, m (default: the controller's).
    #[arg(long)]
    pub sign_width: Option<f64>,
    /// Coefficients of the nominal tanh model where they differ from the controller's
    /// defaults (Table 2), as NAME=VALUE with NAME in f1, f2, a1, a2, b1, b2, c1, c2: the
    /// values the controller FMU is given, so the network learns what that model misses.
    #[arg(long, value_delimiter = ',')]
    pub tanh: Vec<String>,
    /// Stroke set the network is fitted on: training (scenarios.md, -20 .. +60 mm) or
    /// wide_training (-30 .. +80 mm, the closed loop's range). Every set is evaluated.
    #[arg(long, default_value = "training")]
    pub strokes: String,
    /// Displacement range the network's first input maps onto [-1, 1], m, as LO,HI
    /// [default: -0.025,0.065, the controller's scaling].
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub x_range: Option<Vec<f64>>,
    /// Centres per axis (displacement x velocity x current), as AxBxC.
    #[arg(long, default_value = "6x9x4")]
    pub grid: String,
    /// Also run the closed-loop check (plant + controller, Table 3 setpoint, network off/on).
    #[arg(long)]
    pub closed_loop: bool,
    /// Skip the figures.
    #[arg(long)]
    pub no_plots: bool,
}

/// Default network file: the one the controller FMU ships.
pub fn default_network_path() -> PathBuf {
    crate::package::workspace_root()
        .join("fmu-controller")
        .join("resources")
        .join("rbf_network.json")
}

/// File name of the wide-stroke network the controller FMU also ships (select it with
/// the FMU's `network_file` parameter).
pub const WIDE_NETWORK_FILE: &str = "network_wide.json";

/// The `harness train` arguments that produce [`WIDE_NETWORK_FILE`] (bit for bit; a test
/// runs them). Written to `fmu-controller/resources/` by default.
pub const WIDE_NETWORK_ARGS: &str = "--strokes wide_training --x-range -0.03,0.08 --grid 7x9x4";

/// Default report folder.
pub fn default_report_dir() -> PathBuf {
    crate::package::workspace_root()
        .join("target")
        .join("train")
}

/// Entry point of `harness train`; returns the process exit code.
pub fn main(args: Args) -> ExitCode {
    match run(&args) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("harness train: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Bench data: the set the network is fitted on, the held-out strokes and any further
/// evaluation sets.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchData {
    /// Samples of `training_set`.
    pub training: Vec<BenchSample>,
    pub held_out: Vec<BenchSample>,
    pub training_set: StrokeSet,
    /// The other sets, evaluated only.
    pub more: Vec<(StrokeSet, Vec<BenchSample>)>,
}

impl BenchData {
    /// Every set in table order: the training set, held_out, then the others.
    pub fn sets(&self) -> Vec<(StrokeSet, &[BenchSample])> {
        let mut v = vec![
            (self.training_set, self.training.as_slice()),
            (StrokeSet::HeldOut, self.held_out.as_slice()),
        ];
        v.extend(self.more.iter().map(|(s, d)| (*s, d.as_slice())));
        v
    }
}

/// Bench data for fitting on `training_set`: read from the files of `model` in `dir`
/// (the training set and held_out required, the other sets used where their file
/// exists), or generated in process for every set when `dir` is None.
pub fn load_bench(
    dir: Option<&Path>,
    model: DamperModel,
    training_set: StrokeSet,
) -> Result<BenchData, String> {
    if !training_set.is_training() {
        return Err(format!(
            "--strokes: {} is an evaluation set; fit on training or wide_training",
            training_set.name()
        ));
    }
    let get = |set: StrokeSet| -> Result<Vec<BenchSample>, String> {
        match dir {
            Some(d) => {
                let path = bench_path(d, model, set);
                let f = read_bench_csv(&path)?;
                for (field, found, want) in [
                    ("damper_model", &f.damper_model, model.as_str()),
                    ("stroke_set", &f.stroke_set, set.name()),
                ] {
                    if let Some(found) = found {
                        if found != want {
                            return Err(format!(
                                "{}: field `{field}`: expected {want}, found {found}",
                                path.display()
                            ));
                        }
                    }
                }
                Ok(f.samples)
            }
            None => run_bench(model, set, &BenchConfig::default()).map_err(|e| e.to_string()),
        }
    };
    let mut more = Vec::new();
    for set in StrokeSet::ALL {
        if set == training_set || set == StrokeSet::HeldOut {
            continue;
        }
        if let Some(d) = dir {
            if !bench_path(d, model, set).exists() {
                continue;
            }
        }
        more.push((set, get(set)?));
    }
    Ok(BenchData {
        training: get(training_set)?,
        held_out: get(StrokeSet::HeldOut)?,
        training_set,
        more,
    })
}

/// The nominal model of `--sign-width` and `--tanh NAME=VALUE,...` over the controller's.
pub fn nominal_model(sign_width: Option<f64>, tanh: &[String]) -> Result<NominalModel, String> {
    let mut nominal = NominalModel::controller_default();
    if let Some(w) = sign_width {
        nominal.sign_width = w;
    }
    for item in tanh {
        let (name, value) = item
            .split_once('=')
            .ok_or_else(|| format!("--tanh: expected NAME=VALUE, found {item:?}"))?;
        let v: f64 = value
            .trim()
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .ok_or_else(|| format!("--tanh {name}: expected a finite number, found {value:?}"))?;
        let d = &mut nominal.damper;
        let slot = match name.trim() {
            "f1" => &mut d.f1,
            "f2" => &mut d.f2,
            "a1" => &mut d.a1,
            "a2" => &mut d.a2,
            "b1" => &mut d.b1,
            "b2" => &mut d.b2,
            "c1" => &mut d.c1,
            "c2" => &mut d.c2,
            other => {
                return Err(format!(
                    "--tanh: unknown coefficient {other:?}; allowed: f1, f2, a1, a2, b1, b2, c1, c2"
                ))
            }
        };
        *slot = v;
    }
    Ok(nominal)
}

/// The untrained network of `--grid AxBxC` and `--x-range LO,HI` (None: the controller's
/// scaling).
pub fn untrained_network(grid: &str, x_range: Option<&[f64]>) -> Result<RbfNetwork, String> {
    let shape: Vec<usize> = grid
        .split('x')
        .map(|n| n.trim().parse::<usize>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("--grid: expected AxBxC (three counts), found {grid:?}"))?;
    let shape: [usize; 3] = shape
        .try_into()
        .map_err(|_| format!("--grid: expected AxBxC (three counts), found {grid:?}"))?;
    let net = RbfNetwork::grid(shape).map_err(|e| format!("--grid: {e}"))?;
    let Some(r) = x_range else {
        return Ok(net);
    };
    if !(r.len() == 2 && r[0].is_finite() && r[1].is_finite() && r[1] > r[0]) {
        return Err(format!(
            "--x-range: expected LO,HI with LO < HI in m, found {r:?}"
        ));
    }
    let scaling = InputScaling {
        x_centre: 0.5 * (r[0] + r[1]),
        x_half_range: 0.5 * (r[1] - r[0]),
        ..InputScaling::default()
    };
    RbfNetwork::from_parts(
        scaling,
        net.centres().to_vec(),
        net.widths().to_vec(),
        net.weights().to_vec(),
        net.description().to_string(),
    )
    .map_err(|e| format!("--x-range: {e}"))
}

/// Everything a training run produces.
#[derive(Debug, Clone)]
pub struct TrainingOutcome {
    pub least_squares: RbfNetwork,
    pub refined: RbfNetwork,
    pub ls_seconds: f64,
    pub gradient_seconds: f64,
    pub epochs: Vec<suspension::training::EpochReport>,
    pub lambda: f64,
    /// Training RMS after the least-squares start, N.
    pub ls_rms: f64,
}

/// Settings of [`train_network`].
#[derive(Debug, Clone, PartialEq)]
pub struct TrainSettings {
    /// Grid and input scaling to start from (weights ignored).
    pub start: RbfNetwork,
    pub nominal: NominalModel,
    pub least_squares: LeastSquaresConfig,
    pub gradient: GradientConfig,
}

impl Default for TrainSettings {
    fn default() -> Self {
        TrainSettings {
            start: RbfNetwork::default_grid(),
            nominal: NominalModel::controller_default(),
            least_squares: LeastSquaresConfig::default(),
            gradient: GradientConfig::default(),
        }
    }
}

/// Least-squares start and gradient refinement on the training samples.
pub fn train_network(
    training: &[BenchSample],
    s: &TrainSettings,
) -> Result<TrainingOutcome, String> {
    let mut net = s.start.clone();
    let data = Dataset::new(&net, training, &s.nominal);
    let t = Instant::now();
    let ls = fit_least_squares(&mut net, &data, &s.least_squares).map_err(|e| e.to_string())?;
    let ls_seconds = t.elapsed().as_secs_f64();
    let least_squares = net.clone();
    let t = Instant::now();
    let epochs = if s.gradient.epochs > 0 {
        refine_gradient(&mut net, &data, &s.gradient, &s.least_squares)
            .map_err(|e| e.to_string())?
    } else {
        Vec::new()
    };
    Ok(TrainingOutcome {
        least_squares,
        refined: net,
        ls_seconds,
        gradient_seconds: t.elapsed().as_secs_f64(),
        epochs,
        lambda: ls.lambda,
        ls_rms: ls.rms,
    })
}

/// Writes `text` to `path` through a temporary file in the same folder and a rename, so
/// `path` holds either the old or the complete new content.
pub fn write_atomically(path: &Path, text: &str) -> Result<(), String> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let file_name = path
        .file_name()
        .ok_or_else(|| format!("{}: not a file path", path.display()))?
        .to_string_lossy();
    let tmp = dir.join(format!(".{file_name}.tmp-{}", std::process::id()));
    let result = std::fs::write(&tmp, text)
        .map_err(|e| format!("cannot write {}: {e}", tmp.display()))
        .and_then(|_| {
            std::fs::rename(&tmp, path)
                .map_err(|e| format!("cannot rename {} to {}: {e}", tmp.display(), path.display()))
        });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

fn run(args: &Args) -> Result<ExitCode, String> {
    let wall = Instant::now();
    let model = DamperModel::parse(&args.model).map_err(|e| e.to_string())?;
    let mode = RefineMode::parse(&args.refine).ok_or_else(|| {
        format!(
            "--refine: unknown mode {:?}; allowed: weights, weights_and_grid",
            args.refine
        )
    })?;
    let nominal = nominal_model(args.sign_width, &args.tanh)?;
    let training_set = StrokeSet::parse(&args.strokes)
        .filter(StrokeSet::is_training)
        .ok_or_else(|| {
            format!(
                "--strokes: unknown training set {:?}; allowed: training, wide_training",
                args.strokes
            )
        })?;
    let settings = TrainSettings {
        start: untrained_network(&args.grid, args.x_range.as_deref())?,
        nominal,
        least_squares: LeastSquaresConfig { ridge: args.ridge },
        gradient: GradientConfig {
            mode,
            epochs: args.epochs,
            eta_weights: args.eta,
            grid_step: args.grid_step,
            momentum: args.momentum,
            seed: args.seed,
            stride: args.stride,
        },
    };
    let out = args.out.clone().unwrap_or_else(|| match training_set {
        StrokeSet::WideTraining => default_network_path().with_file_name(WIDE_NETWORK_FILE),
        _ => default_network_path(),
    });
    let report_dir = args.report_dir.clone().unwrap_or_else(default_report_dir);
    // Load the network to evaluate first: a bad file fails before any work.
    let evaluated = match &args.evaluate {
        Some(p) => Some(RbfNetwork::load(p).map_err(|e| e.to_string())?),
        None => None,
    };

    let t = Instant::now();
    let bench = load_bench(args.bench.as_deref(), model, training_set)?;
    let bench_seconds = t.elapsed().as_secs_f64();
    println!(
        "bench data ({}, {}) in {bench_seconds:.2} s: {}",
        model.as_str(),
        match &args.bench {
            Some(d) => format!("read from {}", d.display()),
            None => "generated".to_string(),
        },
        bench
            .sets()
            .iter()
            .map(|(set, d)| format!("{} {} samples", set.name(), d.len()))
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!(
        "nominal model: tanh with sign_width = {} m; inputs chi by the network's scaling",
        nominal.sign_width
    );

    let (table, final_net, stage_names, outcome) = match evaluated {
        Some(net) => {
            let table = error_table(&bench, &nominal, &[("tanh", None), ("network", Some(&net))]);
            (table, net, vec!["tanh", "network"], None)
        }
        None => {
            let o = train_network(&bench.training, &settings)?;
            println!(
                "least squares: ridge {} (lambda {:.3e}), training RMS {:.4} N, in {:.2} s",
                args.ridge, o.lambda, o.ls_rms, o.ls_seconds
            );
            for e in &o.epochs {
                println!(
                    "gradient epoch {:>2}: rate {:<9} training RMS {:.4} N{}",
                    e.epoch,
                    e.rate,
                    e.rms,
                    if e.accepted {
                        ""
                    } else {
                        "  (worse: undone, rates halved)"
                    }
                );
            }
            println!(
                "gradient refinement ({}, mu = {}): {:.2} s",
                mode.name(),
                args.momentum,
                o.gradient_seconds
            );
            let table = error_table(
                &bench,
                &nominal,
                &[
                    ("tanh", None),
                    ("least_squares", Some(&o.least_squares)),
                    ("gradient", Some(&o.refined)),
                ],
            );
            let net = o.refined.clone();
            (
                table,
                net,
                vec!["tanh", "least_squares", "gradient"],
                Some(o),
            )
        }
    };

    let md = table.to_markdown(&stage_names);
    println!("\nmodel error F_m - F_d - F_delta_hat per current (max / RMS, N):\n{md}");
    let last = *stage_names.last().expect("stages");
    let mut verdict = String::new();
    for set in table.set_names() {
        let set = set.as_str();
        let fails = target_failures(
            table.get("tanh", set).expect("tanh row"),
            table.get(last, set).expect("last row"),
        );
        let _ = writeln!(
            verdict,
            "targets on the {set} strokes (max <= 20 N at 0 A, RMS <= 20 N, max halved): {}",
            if fails.is_empty() {
                "met".to_string()
            } else {
                format!("NOT met: {}", fails.join("; "))
            }
        );
    }
    print!("{verdict}");

    // Where the residual sits.
    let mut residuals = String::new();
    for (set, samples) in bench.sets() {
        let set = set.name();
        let data = Dataset::new(&final_net, samples, &nominal);
        let split = residual_split(Some(&final_net), samples, &data, 0.02);
        let _ = writeln!(
            residuals,
            "{set}: |v| < {} m/s (velocity reversals) holds {:.1} % of the samples and {:.1} % of the squared residual (RMS {:.2} N inside, {:.2} N outside)",
            split.v_band,
            100.0 * split.fraction_of_samples,
            100.0 * split.share_of_squared_error,
            split.rms_inside,
            split.rms_outside
        );
        for e in table.get(last, set).expect("row") {
            let _ = writeln!(
                residuals,
                "  {} A: largest residual {:+.1} N at x = {:.2} mm, v = {:+.4} m/s (stroke {}, t = {:.4} s)",
                e.current,
                e.worst.error,
                e.worst.displacement * 1e3,
                e.worst.velocity,
                e.worst.stroke,
                e.worst.time
            );
        }
    }
    print!("{residuals}");

    std::fs::create_dir_all(&report_dir)
        .map_err(|e| format!("cannot create {}: {e}", report_dir.display()))?;
    if let Some(o) = &outcome {
        let held = table.get("gradient", "held_out").expect("row");
        let law = match mode {
            RefineMode::Weights => format!(
                "weights sample by sample (eq. 11, 14), {} epochs, eta {}, mu {}, seed {}, stride {}",
                args.epochs, args.eta, args.momentum, args.seed, args.stride
            ),
            RefineMode::WeightsAndGrid => format!(
                "tied per-axis centres and shared width by the batch gradient of eq. 12-14, weights re-solved by least squares; {} steps, first step {}, mu {}, stride {}",
                args.epochs, args.grid_step, args.momentum, args.stride
            ),
        };
        let strokes = match training_set {
            StrokeSet::Training => "training strokes of scenarios.md".to_string(),
            s => {
                let sc = o.refined.scaling();
                format!(
                    "{} strokes (-30 .. +80 mm), inputs x over {} .. {} m, grid {}",
                    s.name(),
                    sc.x_centre - sc.x_half_range,
                    sc.x_centre + sc.x_half_range,
                    args.grid
                )
            }
        };
        let mut desc = format!(
            "trained by `harness train`: {} damper bench (plant.md 4b), {strokes} ({} samples at 5 kHz); \
             target F_m - F_d with the tanh model at sign_width = {} m; ridge least squares (ridge {}), then the gradient law: {law}. \
             Held-out max/RMS:",
            model.as_str(),
            bench.training.len(),
            nominal.sign_width,
            args.ridge,
        );
        for e in held {
            let _ = write!(desc, " {} A {:.1}/{:.1} N;", e.current, e.max_abs, e.rms);
        }
        let mut net = o.refined.clone();
        net.set_description(desc.trim_end_matches(';').to_string());
        // Validate what is about to be written by parsing it back.
        let text = net.to_json_string() + "\n";
        let back = RbfNetwork::from_json_str(&text, &out.display().to_string())
            .map_err(|e| format!("the trained network does not read back: {e}"))?;
        if back != net {
            return Err("the trained network does not round-trip through JSON".into());
        }
        write_atomically(&out, &text)?;
        println!("network written to {}", out.display());
    }
    let csv_path = report_dir.join("train_errors.csv");
    std::fs::write(&csv_path, table.to_csv())
        .map_err(|e| format!("cannot write {}: {e}", csv_path.display()))?;
    let md_path = report_dir.join("train_errors.md");
    std::fs::write(
        &md_path,
        format!("# Damper-model error per current\n\n{md}\n{verdict}\n## Largest residuals\n\n{residuals}"),
    )
    .map_err(|e| format!("cannot write {}: {e}", md_path.display()))?;
    println!(
        "table written to {} and {}",
        csv_path.display(),
        md_path.display()
    );

    let mut code = ExitCode::SUCCESS;
    if !args.no_plots {
        for current in [0.0, 1.5, 3.0] {
            let path = report_dir.join(format!("fig3_held_out_{current}A.png"));
            match fig3(&bench.held_out, &nominal, &final_net, current, &path) {
                Ok(()) => println!("figure written to {}", path.display()),
                Err(e) => {
                    eprintln!("harness train: {e}");
                    code = ExitCode::FAILURE;
                }
            }
        }
    }

    if args.closed_loop {
        let rows = closed_loop_comparison(&final_net)?;
        let text = closed_loop_markdown(&rows);
        println!("\n{text}");
        let path = report_dir.join("closed_loop.md");
        std::fs::write(&path, &text)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    println!("wall time {:.2} s", wall.elapsed().as_secs_f64());
    Ok(code)
}
