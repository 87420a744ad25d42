//! The shipped reference results (`crosscheck/cases/<scenario>/`, FMI Cross-Check layout): the
//! Rust plant FMU run on each case's inputs and start values must match its `_ref.csv`
//! under the strict rule (1e-6 relative, 1e-9 absolute) on every output, and the shipped
//! cases must be the ones `harness crosscheck --write-reference` defines.
//!
//! After an intended change of the plant's behaviour, regenerate them with
//! `cargo run --release -p harness -- crosscheck target/fmu/mrd_aas_plant.fmu
//! --write-reference crosscheck` and review the diff.

mod support;

use crosscheck::compare::Status;
use crosscheck::{crosscheck, files, reference, Options, Source};
use support::{cases_dir, plant_fmu};

#[test]
fn shipped_cases_are_the_defined_scenarios_with_their_inputs() {
    let dir = cases_dir();
    let mut shipped: Vec<String> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    shipped.sort();
    let mut defined: Vec<String> = reference::scenarios()
        .iter()
        .map(|s| s.name.to_string())
        .collect();
    defined.sort();
    assert_eq!(
        shipped, defined,
        "regenerate crosscheck/cases/ with --write-reference"
    );
    for sc in reference::scenarios() {
        let case = files::case_files(&dir.join(sc.name)).unwrap();
        assert_eq!(case.model, "mrd_aas_plant");
        let inputs = files::read_csv(case.inputs.as_ref().expect("an _in.csv")).unwrap();
        assert_eq!(
            inputs,
            sc.input_table(),
            "{}: _in.csv differs from its definition",
            sc.name
        );
        let start =
            files::read_start_file(case.start_values.as_ref().expect("a _start.txt")).unwrap();
        assert_eq!(start, sc.start_values(), "{}", sc.name);
        let opt = files::read_opt(case.options.as_ref().expect("a _ref.opt")).unwrap();
        assert_eq!(opt, sc.options(), "{}", sc.name);
        // The Cross-Check rules cap a result file at 1 MB.
        let size = std::fs::metadata(&case.reference).unwrap().len();
        assert!(
            size < 1_000_000,
            "{}: {size} bytes",
            case.reference.display()
        );
    }
}

#[test]
fn plant_reproduces_every_shipped_reference_under_the_strict_rule() {
    let fmu = plant_fmu();
    let mut failures = Vec::new();
    for sc in reference::scenarios() {
        let case = cases_dir().join(sc.name);
        let opts = Options::fmus(&fmu, &fmu).with_case_dir(&case).unwrap();
        assert!(matches!(opts.reference, Source::Csv(_)));
        let out = crosscheck(&opts).unwrap();
        assert!(
            out.candidate.failure.is_none(),
            "{}: {:?}",
            sc.name,
            out.candidate.failure
        );
        // Every output of the plant is in the reference and compared.
        assert_eq!(out.comparison.variables.len(), 30, "{}", sc.name);
        let before = failures.len();
        for v in &out.comparison.variables {
            assert_eq!(
                v.status,
                Status::Compared,
                "{}: {} is {:?}",
                sc.name,
                v.name,
                v.status
            );
            if !v.strict_pass {
                failures.push(format!(
                    "{}: {} differs by {:e} at t = {} (strict ratio {:e})",
                    sc.name, v.name, v.max_abs, v.t_max_abs, v.strict_ratio
                ));
            }
        }
        // The whole 20 s: 1001 reference rows, each matched by a candidate sample.
        assert_eq!(out.comparison.interpolated_points, 0);
        assert_eq!(out.comparison.variables[0].points, 1001, "{}", sc.name);
        if failures.len() == before {
            // Strict agreement implies the band rule too.
            assert!(
                out.passed(),
                "{}: {}",
                sc.name,
                crosscheck::verdict_line(&out)
            );
        }
    }
    assert!(
        failures.is_empty(),
        "the plant drifted from crosscheck/cases/ (regenerate only if the change is intended):\n{}",
        failures.join("\n")
    );
}
