//! Bench CSV files and network files of `harness rig` / `harness train`: exact round trip,
//! and bad input (missing, truncated, wrong shape, non-finite) refused with the file and
//! the field named; a failed training leaves the previous network file untouched.
use std::path::{Path, PathBuf};
use study::rig::{bench_path, read_bench_csv, write_bench_csv};
use study::train::{load_bench, write_atomically, Args};
use suspension::plant::DamperModel;
use suspension::training::{bench_damper, run_stroke, BenchConfig, BenchSample, StrokeSet};

fn tmp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("harness-train-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The two 3 Hz held-out strokes at 0 A of the default damper (about 6 700 samples).
fn some_samples() -> Vec<BenchSample> {
    let damper = bench_damper(DamperModel::SmoothHysteretic);
    let strokes = StrokeSet::HeldOut.strokes();
    let mut out = Vec::new();
    for i in [1, 3] {
        out.extend(run_stroke(&damper, &strokes[i], i, &BenchConfig::default()).unwrap());
    }
    out
}

fn write(dir: &Path, samples: &[BenchSample]) -> PathBuf {
    let path = bench_path(dir, DamperModel::SmoothHysteretic, StrokeSet::HeldOut);
    write_bench_csv(
        &path,
        DamperModel::SmoothHysteretic,
        StrokeSet::HeldOut,
        &BenchConfig::default(),
        samples,
    )
    .unwrap();
    path
}

#[test]
fn bench_csv_round_trips_bit_for_bit() {
    let dir = tmp_dir("roundtrip");
    let samples = some_samples();
    let path = write(&dir, &samples);
    let back = read_bench_csv(&path).unwrap();
    assert_eq!(back.samples, samples);
    assert_eq!(back.damper_model.as_deref(), Some("smooth_hysteretic"));
    assert_eq!(back.stroke_set.as_deref(), Some("held_out"));
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains(
        "stroke,time_s,displacement_m,velocity_m_s,current_a,force_measured_n,force_tanh_n\n"
    ));
}

/// Writes a good file, damages it with `damage`, and returns the reader's error.
fn error_after(name: &str, damage: impl Fn(String) -> String) -> (String, String) {
    let dir = tmp_dir(name);
    let path = write(&dir, &some_samples()[..500]);
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, damage(text)).unwrap();
    let e = read_bench_csv(&path).unwrap_err();
    (e, path.display().to_string())
}

#[test]
fn missing_bench_file_is_named() {
    let dir = tmp_dir("missing");
    let e = load_bench(
        Some(&dir),
        DamperModel::SmoothHysteretic,
        StrokeSet::Training,
    )
    .unwrap_err();
    let expect = bench_path(&dir, DamperModel::SmoothHysteretic, StrokeSet::Training);
    assert!(
        e.contains(&expect.display().to_string()) && e.contains("cannot read"),
        "{e}"
    );
}

#[test]
fn truncated_bench_file_is_refused() {
    // Cut in the middle of a row: a short row.
    let (e, file) = error_after("cut", |t| {
        let cut = t.rfind(',').unwrap();
        t[..cut].to_string()
    });
    assert!(e.contains(&file) && e.contains("expected 7 fields"), "{e}");
    // Cut inside the last number: the row still parses, the missing line end tells.
    let (e, file) = error_after("cut_number", |t| t[..t.len() - 3].to_string());
    assert!(e.contains(&file) && e.contains("truncated"), "{e}");
    // Whole rows missing.
    let (e, file) = error_after("rows", |t| {
        let mut lines: Vec<&str> = t.lines().collect();
        lines.truncate(lines.len() - 10);
        lines.join("\n") + "\n"
    });
    assert!(
        e.contains(&file) && e.contains("`rows`") && e.contains("490"),
        "{e}"
    );
    // Empty file.
    let (e, file) = error_after("empty", |_| String::new());
    assert!(e.contains(&file) && e.contains("no header"), "{e}");
}

/// `text` with field `col` of the CSV line `from_end` lines before the end set to `value`.
fn with_field(text: &str, from_end: usize, col: usize, value: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let k = lines.len() - from_end;
    let mut f: Vec<&str> = lines[k].split(',').collect();
    f[col] = value;
    lines[k] = f.join(",");
    lines.join("\n") + "\n"
}

#[test]
fn wrong_shape_and_non_finite_fields_are_named() {
    let (e, file) = error_after("header", |t| t.replace("force_tanh_n", "force_model_n"));
    assert!(e.contains(&file) && e.contains("header"), "{e}");
    let (e, file) = error_after("nan", |t| with_field(&t, 5, 5, "NaN"));
    assert!(
        e.contains(&file) && e.contains("`force_measured_n`") && e.contains("finite"),
        "{e}"
    );
    let (e, _) = error_after("inf", |t| with_field(&t, 1, 2, "inf"));
    assert!(e.contains("`displacement_m`"), "{e}");
    let (e, _) = error_after("extra", |t| {
        let mut lines: Vec<String> = t.lines().map(String::from).collect();
        let k = lines.len() - 2;
        lines[k].push_str(",1.0");
        lines.join("\n") + "\n"
    });
    assert!(e.contains("expected 7 fields"), "{e}");
    let (e, _) = error_after("no_rows_line", |t| {
        t.lines()
            .filter(|l| !l.starts_with("# rows"))
            .collect::<Vec<_>>()
            .join("\n")
            + "\n"
    });
    assert!(e.contains("`rows`") && e.contains("missing"), "{e}");
}

#[test]
fn wrong_model_in_a_bench_file_is_named() {
    let dir = tmp_dir("model");
    let samples = some_samples();
    for set in StrokeSet::ALL {
        // Files for smooth_hysteretic that say bouc_wen inside.
        write_bench_csv(
            &bench_path(&dir, DamperModel::SmoothHysteretic, set),
            DamperModel::BoucWen,
            set,
            &BenchConfig::default(),
            &samples,
        )
        .unwrap();
    }
    let e = load_bench(
        Some(&dir),
        DamperModel::SmoothHysteretic,
        StrokeSet::Training,
    )
    .unwrap_err();
    assert!(
        e.contains("`damper_model`") && e.contains("bouc_wen"),
        "{e}"
    );
}

fn args(dir: &Path, out: &Path) -> Args {
    Args {
        bench: Some(dir.to_path_buf()),
        model: "smooth_hysteretic".into(),
        out: Some(out.to_path_buf()),
        report_dir: Some(dir.join("report")),
        evaluate: None,
        ridge: 1e-6,
        refine: "weights_and_grid".into(),
        epochs: 1,
        eta: 0.02,
        grid_step: 0.02,
        momentum: 0.5,
        seed: 5,
        stride: 8,
        sign_width: None,
        tanh: Vec::new(),
        strokes: "training".into(),
        x_range: None,
        grid: "6x9x4".into(),
        closed_loop: false,
        no_plots: true,
    }
}

#[test]
fn failed_training_leaves_the_previous_network_file_untouched() {
    let dir = tmp_dir("failed");
    let out = dir.join("rbf_network.json");
    std::fs::write(&out, "previous network\n").unwrap();
    // A corrupt training file.
    let good = some_samples();
    let path = bench_path(&dir, DamperModel::SmoothHysteretic, StrokeSet::Training);
    write_bench_csv(
        &path,
        DamperModel::SmoothHysteretic,
        StrokeSet::Training,
        &BenchConfig::default(),
        &good[..100],
    )
    .unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, &text[..text.len() - 40]).unwrap();
    // A good held-out file beside it: only the truncation can stop the training.
    write(&dir, &good[..100]);
    let code = study::train::main(args(&dir, &out));
    assert_eq!(code, std::process::ExitCode::FAILURE);
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "previous network\n");
    // A bad network to evaluate is refused before any work, naming file and field.
    let bad_net = dir.join("bad.json");
    std::fs::write(
        &bad_net,
        "{\"format\": \"mrd-aas-rbf-network\", \"version\": 1, \"centres\": [[0, 0",
    )
    .unwrap();
    let mut a = args(&dir, &out);
    a.evaluate = Some(bad_net.clone());
    assert_eq!(study::train::main(a), std::process::ExitCode::FAILURE);
    let e = suspension::rbf::RbfNetwork::load(&bad_net)
        .unwrap_err()
        .to_string();
    assert!(e.contains("bad.json") && e.contains("centres"), "{e}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "previous network\n");
}

#[test]
fn atomic_write_replaces_the_file_and_leaves_no_temporary() {
    let dir = tmp_dir("atomic");
    let out = dir.join("net.json");
    std::fs::write(&out, "old").unwrap();
    write_atomically(&out, "new content").unwrap();
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "new content");
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("net.json")]);
    // A target in a folder that does not exist: error, nothing created.
    let e = write_atomically(&dir.join("no/such/net.json"), "x").unwrap_err();
    assert!(e.contains("no/such"), "{e}");
}
