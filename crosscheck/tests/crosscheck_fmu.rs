//! `harness crosscheck` on the Rust plant FMU: against itself it passes with identical
//! bits; with one parameter perturbed (tire stiffness +1 %) it fails on the outputs that
//! parameter moves; renamed outputs and changed units are reported, not guessed; the exit
//! codes are 0 / 1 / 2.

mod support;

use crosscheck::compare::Status;
use crosscheck::{crosscheck, Options};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use support::plant_fmu;

fn case(name: &str) -> PathBuf {
    support::cases_dir().join(name)
}

fn inputs(name: &str) -> PathBuf {
    case(name).join("mrd_aas_plant_in.csv")
}

fn class_b(stop: f64) -> Options {
    let fmu = plant_fmu();
    let mut o = Options::fmus(&fmu, &fmu);
    o.inputs = Some(inputs("classB_smooth_hysteretic"));
    o.start_values = vec![("road_class".into(), "B".into())];
    o.stop = Some(stop);
    o
}

#[test]
fn plant_against_itself_passes_bit_identical() {
    let out = crosscheck(&class_b(5.0)).unwrap();
    assert!(out.passed(), "{}", crosscheck::verdict_line(&out));
    assert_eq!(out.comparison.variables.len(), 30);
    for v in &out.comparison.variables {
        assert_eq!(v.status, Status::Compared);
        assert_eq!(v.max_abs, 0.0, "{} is not reproducible", v.name);
        assert_eq!(v.points, 5001);
    }
    assert!(out.issues.is_empty());
}

#[test]
fn tire_stiffness_one_percent_higher_fails_the_strict_rule() {
    let mut o = class_b(5.0);
    o.candidate_start = vec![("k_t".into(), "202000".into())];
    let out = crosscheck(&o).unwrap();
    assert!(!out.passed());
    let v = |n: &str| {
        out.comparison
            .variables
            .iter()
            .find(|v| v.name == n)
            .unwrap()
    };
    // At the design mass the static wheel position does not depend on k_t, but on the
    // class B road the wheel's travel is millimetres and its response to the road changes
    // with the tire rate: far above 1e-9 m + 1e-6 |z_u|.
    for name in ["z_u", "F_tire", "a_u", "delta"] {
        assert!(!v(name).strict_pass, "{name} should differ: {:?}", v(name));
    }
    assert!(v("z_u").max_abs > 1e-7, "{:e}", v("z_u").max_abs);
    // The travelled distance does not depend on the tire at all.
    assert!(v("distance").strict_pass && v("distance").max_abs == 0.0);
}

fn rewrite_model_description(src: &Path, dst: &Path, edit: impl Fn(String) -> String) {
    let mut zin = zip::ZipArchive::new(std::fs::File::open(src).unwrap()).unwrap();
    let mut zout = zip::ZipWriter::new(std::fs::File::create(dst).unwrap());
    for i in 0..zin.len() {
        let mut f = zin.by_index(i).unwrap();
        let name = f.name().to_string();
        let mut data = Vec::new();
        f.read_to_end(&mut data).unwrap();
        if name == "modelDescription.xml" {
            data = edit(String::from_utf8(data).unwrap()).into_bytes();
        }
        zout.start_file(name, zip::write::SimpleFileOptions::default())
            .unwrap();
        zout.write_all(&data).unwrap();
    }
    zout.finish().unwrap();
}

#[test]
fn renamed_outputs_and_changed_units_are_reported_not_guessed() {
    let fmu = plant_fmu();
    let dir = std::env::temp_dir().join(format!("xcheck-md-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let edited = dir.join("edited_plant.fmu");
    // Same binary, so the same numbers: only the description differs.
    rewrite_model_description(&fmu, &edited, |xml| {
        let xml = xml.replacen("name=\"z_s\"", "name=\"z_body\"", 1);
        let p_at = xml.find("name=\"p\"").expect("output p");
        let unit_at = p_at + xml[p_at..].find("unit=\"bar\"").expect("p in bar");
        format!(
            "{}unit=\"Pa\"{}",
            &xml[..unit_at],
            &xml[unit_at + "unit=\"bar\"".len()..]
        )
    });
    let mut o = Options::fmus(&edited, &fmu);
    o.stop = Some(0.2);
    let out = crosscheck(&o).unwrap();
    let status = |n: &str| {
        out.comparison
            .variables
            .iter()
            .find(|v| v.name == n)
            .map(|v| v.status.clone())
    };
    assert_eq!(status("z_body"), Some(Status::OnlyInCandidate));
    assert_eq!(status("z_s"), Some(Status::OnlyInReference));
    assert_eq!(
        status("p"),
        Some(Status::UnitMismatch {
            candidate: "Pa".into(),
            reference: "bar".into()
        })
    );
    // Identical numbers, yet the check fails: a unit it cannot vouch for.
    let p = out
        .comparison
        .variables
        .iter()
        .find(|v| v.name == "p")
        .unwrap();
    assert_eq!(p.points, 0, "a mismatched unit must not be compared");
    assert!(!out.passed());
    let report = crosscheck::report(&out, &o.rules);
    assert!(
        report.contains("UNIT MISMATCH p: Pa in the candidate, bar in the reference"),
        "{report}"
    );
    assert!(
        report.contains("only in the candidate (not compared): z_body"),
        "{report}"
    );
}
