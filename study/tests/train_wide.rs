//! The wide-stroke network the controller FMU ships (`resources/network_wide.json`, issue
//! 13 item 4) is what its documented `harness train` command writes, bit for bit.
use clap::Parser;
use std::path::PathBuf;
use study::train::{main, WIDE_NETWORK_ARGS, WIDE_NETWORK_FILE};

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: study::train::Args,
}

fn resources() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../fmu-controller/resources")
}

#[test]
fn the_documented_command_is_the_one_the_doc_gives() {
    let doc = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../docs/controller-fmu.md"),
    )
    .unwrap();
    assert!(
        doc.contains(&format!("harness train {WIDE_NETWORK_ARGS}")),
        "docs/controller-fmu.md does not give `harness train {WIDE_NETWORK_ARGS}`"
    );
}

#[test]
#[cfg_attr(debug_assertions, ignore = "2.8 M bench samples: run with --release")]
fn the_shipped_wide_network_is_reproduced_bit_for_bit() {
    let dir = std::env::temp_dir().join(format!("mrd_aas_train_wide_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join(WIDE_NETWORK_FILE);
    let report = dir.join("report");
    let argv = ["train"]
        .into_iter()
        .map(String::from)
        .chain(WIDE_NETWORK_ARGS.split_whitespace().map(String::from))
        .chain([
            "--out".into(),
            out.display().to_string(),
            "--report-dir".into(),
            report.display().to_string(),
            "--no-plots".into(),
        ]);
    let cli = Cli::try_parse_from(argv).unwrap_or_else(|e| panic!("{e}"));
    let _ = main(cli.args);
    let made = std::fs::read(&out).expect("the command wrote no network");
    let shipped = std::fs::read(resources().join(WIDE_NETWORK_FILE)).unwrap();
    assert!(
        made == shipped,
        "{} differs from the shipped {}",
        out.display(),
        WIDE_NETWORK_FILE
    );
    // Every set met controller.md's targets.
    let table = std::fs::read_to_string(report.join("train_errors.md")).unwrap();
    for set in ["wide_training", "held_out", "training", "random_held_out"] {
        assert!(
            table.contains(&format!(
                "targets on the {set} strokes (max <= 20 N at 0 A, RMS <= 20 N, max halved): met"
            )),
            "{set}: {table}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
