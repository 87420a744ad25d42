//! `harness ssp export` and `harness run FILE.ssp`: the exported package of
//! `fig6a_tau3_flat` runs to the same bytes as the scenario; bad packages (a missing
//! component, an unknown connector, a parameter of the wrong type, a broken zip) are exit
//! code 2 with the file and the element named.

mod common;
use common::{harness, packaged_fmu, root, scratch};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

const SUITE: &str = "harness-ssp";

fn export(dir: &Path) -> PathBuf {
    for id in [
        "mrd_aas_plant",
        "mrd_aas_controller",
        "mrd_aas_delay",
        "mrd_aas_signal",
    ] {
        packaged_fmu(id);
    }
    let out = dir.join("fig6a_tau3_flat.ssp");
    let scenario = root().join("scenarios/fig6a_tau3_flat.json");
    let (code, text) = harness(
        "ssp",
        &["export", scenario.to_str().unwrap(), out.to_str().unwrap()],
    );
    assert_eq!(code, 0, "{text}");
    out
}

/// A copy of package `src` at `dst` with each entry passed through `f` (None drops it).
fn rewrite(src: &Path, dst: &Path, f: impl Fn(&str, Vec<u8>) -> Option<Vec<u8>>) {
    let mut zin = zip::ZipArchive::new(std::fs::File::open(src).unwrap()).unwrap();
    let mut zout = zip::ZipWriter::new(std::fs::File::create(dst).unwrap());
    for i in 0..zin.len() {
        let mut e = zin.by_index(i).unwrap();
        let name = e.name().to_string();
        let mut bytes = Vec::new();
        e.read_to_end(&mut bytes).unwrap();
        if let Some(b) = f(&name, bytes) {
            zout.start_file(name, zip::write::SimpleFileOptions::default())
                .unwrap();
            zout.write_all(&b).unwrap();
        }
    }
    zout.finish().unwrap();
}

/// `name`'s text with `from` replaced by `to` (which must occur).
fn edit(
    name: &'static str,
    from: &'static str,
    to: &'static str,
) -> impl Fn(&str, Vec<u8>) -> Option<Vec<u8>> {
    move |n, b| {
        if n != name {
            return Some(b);
        }
        let s = String::from_utf8(b).unwrap();
        assert!(s.contains(from), "{name} has no {from:?}");
        Some(s.replacen(from, to, 1).into_bytes())
    }
}

/// Run `pkg`: exit code 2, the package named, every `expect` in the message, no results.
fn refused(pkg: &Path, expect: &[&str]) {
    let out = pkg.with_extension("out");
    let (code, text) = harness(
        "run",
        &[pkg.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q"],
    );
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains(pkg.to_str().unwrap()),
        "the file is not named: {text}"
    );
    for e in expect {
        assert!(text.contains(e), "{e:?} not in: {text}");
    }
    assert!(!out.exists(), "a refused package wrote results");
}

#[test]
fn the_exported_package_runs_to_the_scenarios_bytes() {
    let d = scratch(SUITE, "same");
    let pkg = export(&d);
    let scenario = root().join("scenarios/fig6a_tau3_flat.json");
    let (a, b) = (d.join("scenario"), d.join("package"));
    let (code, text) = harness(
        "run",
        &[
            scenario.to_str().unwrap(),
            "--out",
            a.to_str().unwrap(),
            "-q",
        ],
    );
    assert_eq!(code, 0, "{text}");
    let (code, text) = harness(
        "run",
        &[pkg.to_str().unwrap(), "--out", b.to_str().unwrap(), "-q"],
    );
    assert_eq!(code, 0, "{text}");
    for f in ["plant.csv", "controller.csv"] {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(x.len() > 1_000_000, "{f} is a 20 s run");
        assert!(x == y, "{f} differs between the scenario and its package");
    }
    // Only the scenario's FMUs are recorded; the delay and signal FMUs are not.
    let names: Vec<String> = std::fs::read_dir(&b)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".csv"))
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
    let summary = |d: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap()
    };
    let (sa, sb) = (summary(&a), summary(&b));
    assert!(sa["metrics"].is_object(), "{sa}");
    assert_eq!(sa["metrics"], sb["metrics"]);
}

#[test]
fn export_is_deterministic() {
    let d = scratch(SUITE, "determinism");
    let a = std::fs::read(export(&d)).unwrap();
    let b = std::fs::read(export(&d)).unwrap();
    assert!(a == b, "two exports of the same scenario differ");
}

#[test]
fn a_missing_component_is_named() {
    let d = scratch(SUITE, "missing");
    let pkg = export(&d);
    let bad = d.join("no_plant_fmu.ssp");
    rewrite(&pkg, &bad, |n, b| {
        (n != "resources/mrd_aas_plant.fmu").then_some(b)
    });
    refused(
        &bad,
        &[
            "SystemStructure.ssd:",
            "<ssd:Component name=\"plant\"",
            "\"resources/mrd_aas_plant.fmu\" is not a file in the package",
        ],
    );
    let bad = d.join("no_such_component.ssp");
    rewrite(
        &pkg,
        &bad,
        edit(
            "SystemStructure.ssd",
            "startElement=\"plant\" startConnector=\"delta\"",
            "startElement=\"plnat\" startConnector=\"delta\"",
        ),
    );
    refused(
        &bad,
        &[
            "<ssd:Connection startElement=\"plnat\"",
            "startElement \"plnat\" is not a component",
            "nearest: plant",
        ],
    );
}

#[test]
fn an_unknown_connector_is_named() {
    let d = scratch(SUITE, "connector");
    let pkg = export(&d);
    let bad = d.join("connection.ssp");
    rewrite(
        &pkg,
        &bad,
        edit(
            "SystemStructure.ssd",
            "startConnector=\"delta\" endElement=\"controller\"",
            "startConnector=\"dleta\" endElement=\"controller\"",
        ),
    );
    refused(
        &bad,
        &[
            "startConnector=\"dleta\"",
            "startConnector \"dleta\" is not a connector of component 'plant'",
            "nearest: delta",
        ],
    );
    let bad = d.join("declared.ssp");
    rewrite(
        &pkg,
        &bad,
        edit(
            "SystemStructure.ssd",
            "<ssd:Connector name=\"h0\"",
            "<ssd:Connector name=\"h00\"",
        ),
    );
    refused(
        &bad,
        &[
            "<ssd:Connector name=\"h00\" kind=\"parameter\">",
            "component 'plant'",
            "mrd_aas_plant has no variable 'h00'",
        ],
    );
}

#[test]
fn a_parameter_of_the_wrong_type_is_named() {
    let d = scratch(SUITE, "type");
    let pkg = export(&d);
    let bad = d.join("type.ssp");
    rewrite(
        &pkg,
        &bad,
        edit(
            "resources/plant.ssv",
            "<ssv:Real value=\"40.0\"/>",
            "<ssv:String value=\"40.0\"/>",
        ),
    );
    refused(
        &bad,
        &[
            "resources/plant.ssv:",
            "<ssv:String value=\"40.0\">",
            "parameter 'v' of component 'plant'",
            "the value is ssv:String; the variable needs ssv:Real",
        ],
    );
    let bad = d.join("value.ssp");
    rewrite(
        &pkg,
        &bad,
        edit(
            "resources/plant.ssv",
            "<ssv:Integer value=\"1\"/>",
            "<ssv:Integer value=\"1.5\"/>",
        ),
    );
    refused(
        &bad,
        &[
            "<ssv:Integer value=\"1.5\">",
            "parameter 'road_seed'",
            "\"1.5\" is not a 32-bit integer",
        ],
    );
    let bad = d.join("unknown.ssp");
    rewrite(
        &pkg,
        &bad,
        edit(
            "resources/delay.ssv",
            "name=\"tau_expr\"",
            "name=\"tau_exp\"",
        ),
    );
    refused(
        &bad,
        &[
            "resources/delay.ssv:",
            "<ssv:Parameter name=\"tau_exp\">",
            "no variable 'tau_exp'",
            "nearest: tau_expr",
        ],
    );
}

#[test]
fn a_broken_zip_is_named() {
    let d = scratch(SUITE, "zip");
    let pkg = export(&d);
    let bytes = std::fs::read(&pkg).unwrap();
    let bad = d.join("truncated.ssp");
    std::fs::write(&bad, &bytes[..bytes.len() / 2]).unwrap();
    refused(&bad, &["not an SSP package (a zip archive)"]);
    let bad = d.join("text.ssp");
    std::fs::write(&bad, "<ssd:SystemStructureDescription/>").unwrap();
    refused(&bad, &["not an SSP package (a zip archive)"]);
    let bad = d.join("no_ssd.ssp");
    rewrite(&pkg, &bad, |n, b| (n != "SystemStructure.ssd").then_some(b));
    refused(&bad, &["no SystemStructure.ssd at the root of the package"]);
}
