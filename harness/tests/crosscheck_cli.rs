//! The `harness crosscheck` command line: exit codes 0 (pass), 1 (mismatch), 2 (bad
//! input), and a Cross-Check case directory as the reference.

mod common;
use common::{harness, packaged_fmu, root};
use std::path::PathBuf;

fn plant_fmu() -> PathBuf {
    packaged_fmu("mrd_aas_plant")
}

fn case(name: &str) -> PathBuf {
    root().join("crosscheck/cases").join(name)
}

fn inputs(name: &str) -> PathBuf {
    case(name).join("mrd_aas_plant_in.csv")
}

fn harness_cli(args: &[&str]) -> (i32, String) {
    harness("crosscheck", args)
}

#[test]
fn exit_codes_pass_mismatch_bad_input() {
    let fmu = plant_fmu();
    let fmu = fmu.to_str().unwrap();
    let inp = inputs("flat_tanh");
    let inp = inp.to_str().unwrap();
    let base = [fmu, fmu, "--inputs", inp, "--stop", "1", "--quiet"];
    let (code, text) = harness_cli(&base);
    assert_eq!(code, 0, "{text}");
    assert!(
        text.contains("crosscheck: PASS (30 outputs compared"),
        "{text}"
    );
    let mut perturbed = base.to_vec();
    perturbed.extend(["--candidate-start", "k_t=202000"]);
    let (code, text) = harness_cli(&perturbed);
    assert_eq!(code, 1, "{text}");
    assert!(text.contains("crosscheck: FAIL"), "{text}");
    let mut unknown = base.to_vec();
    unknown.extend(["--start-values", "k_tire=1"]);
    let (code, text) = harness_cli(&unknown);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("no variable 'k_tire'"), "{text}");
    let (code, text) = harness_cli(&[fmu, "/nonexistent/ref.csv"]);
    assert_eq!(code, 2, "{text}");
    // A Cross-Check case directory: its inputs, start values and options are used.
    let dir = case("classB_tanh");
    let (code, text) = harness_cli(&[fmu, dir.to_str().unwrap(), "--stop", "2"]);
    assert_eq!(code, 0, "{text}");
    assert!(
        text.contains("grid: 0 .. 2 s, step 0.001 s (2000 steps)"),
        "{text}"
    );
}
