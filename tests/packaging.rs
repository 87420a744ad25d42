//! The Packaging and modelDescription.xml lines of shared/spec/fmi2-conformance.md, for
//! every FMU the project ships (and the test FMU).

use mrd_aas::*;
use std::io::Read;
use std::process::Command;

const FMUS: [&str; 5] = [
    "oscillator",
    "mrd_aas_plant",
    "mrd_aas_controller",
    "mrd_aas_delay",
    "mrd_aas_signal",
];

fn entries(id: &str) -> Vec<(String, zip::CompressionMethod)> {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu_path(id)).unwrap()).unwrap();
    (0..zip.len())
        .map(|i| {
            let e = zip.by_index(i).unwrap();
            (e.name().to_string(), e.compression())
        })
        .collect()
}

fn archive_xml(id: &str) -> String {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu_path(id)).unwrap()).unwrap();
    let mut s = String::new();
    zip.by_name("modelDescription.xml")
        .unwrap()
        .read_to_string(&mut s)
        .unwrap();
    s
}

#[test]
fn archives_have_the_standard_layout() {
    for id in FMUS {
        let e = entries(id);
        let names: Vec<&str> = e.iter().map(|(n, _)| n.as_str()).collect();
        assert!(names.contains(&"modelDescription.xml"), "{id}: {names:?}");
        assert!(
            names.contains(&format!("binaries/linux64/{id}.so").as_str()),
            "{id}: {names:?}"
        );
        for (n, method) in &e {
            assert!(!n.contains('\\'), "{id}: backslash in {n}");
            assert!(
                !n.starts_with('/') && !n.starts_with('.'),
                "{id}: bad entry {n}"
            );
            assert!(
                matches!(
                    method,
                    zip::CompressionMethod::Deflated | zip::CompressionMethod::Stored
                ),
                "{id}: {n} uses {method:?}"
            );
        }
    }
}

#[test]
fn model_identifier_is_a_c_identifier_equal_to_the_library_stem() {
    for id in FMUS {
        let xml = archive_xml(id);
        let mi = attr(&xml, "modelIdentifier").unwrap();
        assert_eq!(mi, id);
        assert!(mi.chars().next().unwrap().is_ascii_alphabetic() || mi.starts_with('_'));
        assert!(
            mi.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'),
            "{mi}"
        );
        assert_eq!(attr(&xml, "fmiVersion").unwrap(), "2.0");
    }
}

#[test]
fn checked_in_model_descriptions_match_the_code() {
    for id in FMUS {
        let checked_in = workspace_root()
            .join("modelDescription")
            .join(format!("{id}.xml"));
        let file = std::fs::read_to_string(&checked_in)
            .unwrap_or_else(|e| panic!("{}: {e}", checked_in.display()));
        assert!(
            file == archive_xml(id),
            "{} differs from the variable table in the code: run `cargo run -p harness -- package --update-model-descriptions` and commit",
            checked_in.display()
        );
    }
}

#[test]
fn libraries_export_exactly_the_fmi2_functions_and_need_only_the_c_runtime() {
    for id in FMUS {
        let dir = unpack(&fmu_path(id));
        let so = dir.join("binaries/linux64").join(format!("{id}.so"));
        let nm = Command::new("nm")
            .args(["-D", "--defined-only"])
            .arg(&so)
            .output()
            .expect("nm (binutils)");
        let text = String::from_utf8_lossy(&nm.stdout);
        let exported: Vec<&str> = text
            .lines()
            .filter_map(|l| {
                let mut parts = l.split_whitespace();
                let (_, kind, name) = (parts.next()?, parts.next()?, parts.next()?);
                matches!(kind, "T" | "D" | "B" | "R" | "W" | "V").then_some(name)
            })
            .collect();
        let mut fmi: Vec<&str> = exported
            .iter()
            .copied()
            .filter(|n| n.starts_with("fmi2"))
            .collect();
        fmi.sort_unstable();
        let mut expected: Vec<&str> = FUNCTION_NAMES.to_vec();
        expected.sort_unstable();
        assert_eq!(fmi, expected, "{id}");
        let others: Vec<&&str> = exported.iter().filter(|n| !n.starts_with("fmi2")).collect();
        assert!(
            others.is_empty(),
            "{id} exports more than FMI functions: {others:?}"
        );

        let ldd = Command::new("ldd").arg(&so).output().expect("ldd");
        let allowed = [
            "linux-vdso",
            "libc.so",
            "libm.so",
            "libgcc_s.so",
            "ld-linux",
            "libpthread.so",
            "libdl.so",
            "librt.so",
        ];
        for line in String::from_utf8_lossy(&ldd.stdout).lines() {
            let lib = line.split_whitespace().next().unwrap_or("");
            assert!(
                allowed.iter().any(|a| lib.contains(a))
                    || lib.starts_with('/') && lib.contains("ld-linux"),
                "{id} needs {lib}, which a host may lack"
            );
        }
        let _ = std::fs::remove_dir_all(dir);
    }
}

/// The newest glibc a packaged library may need (`harness package` links against it).
const MAX_GLIBC: (u32, u32) = (2, 17);

/// `(symbol, version)` of every versioned dynamic symbol that `objdump -T` lists for a
/// glibc version, e.g. `("hypot", (2, 35))` for `hypot@GLIBC_2.35` (`u32::MAX` for an
/// unnumbered one such as `GLIBC_PRIVATE`).
fn glibc_symbols(so: &std::path::Path) -> Vec<(String, (u32, u32))> {
    let out = Command::new("objdump")
        .arg("-T")
        .arg(so)
        .output()
        .expect("objdump (binutils)");
    assert!(
        out.status.success(),
        "objdump -T {}: {:?}",
        so.display(),
        out
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| {
            let at = l.find("GLIBC_")?;
            let rest = &l[at + "GLIBC_".len()..];
            let version: String = rest
                .chars()
                .take_while(|c| c.is_ascii_digit() || *c == '.')
                .collect();
            let mut parts = version.split('.').map(|p| p.parse::<u32>().ok());
            // GLIBC_PRIVATE and the like: no stable version, so never portable.
            let v = match (parts.next().flatten(), parts.next().flatten()) {
                (Some(major), minor) => (major, minor.unwrap_or(0)),
                (None, _) => (u32::MAX, u32::MAX),
            };
            let symbol = l.split_whitespace().last()?.to_string();
            Some((symbol, v))
        })
        .collect()
}

#[test]
fn libraries_need_no_glibc_newer_than_2_17() {
    for id in FMUS {
        let dir = unpack(&fmu_path(id));
        let so = dir.join("binaries/linux64").join(format!("{id}.so"));
        let symbols = glibc_symbols(&so);
        // Every library calls into libc and libm: an empty list means objdump's output
        // was not understood, not that the library is portable.
        assert!(
            symbols.iter().any(|(s, _)| s == "malloc") && symbols.iter().any(|(s, _)| s == "exp"),
            "{id}: no versioned malloc/exp in objdump -T: {symbols:?}"
        );
        let too_new: Vec<String> = symbols
            .iter()
            .filter(|(_, v)| *v > MAX_GLIBC)
            .map(|(s, (a, b))| format!("{s}@GLIBC_{a}.{b}"))
            .collect();
        assert!(
            too_new.is_empty(),
            "{id} needs glibc newer than {}.{}: {} (package with `harness package`, not --host-glibc)",
            MAX_GLIBC.0,
            MAX_GLIBC.1,
            too_new.join(", ")
        );
        let _ = std::fs::remove_dir_all(dir);
    }
}

/// `(index, name, causality, initial)` of every ScalarVariable, in document order.
fn variables(xml: &str) -> Vec<(usize, String, String, Option<String>, String)> {
    xml.split("<ScalarVariable ")
        .skip(1)
        .enumerate()
        .map(|(i, s)| {
            let head = &s[..s.find('>').unwrap()];
            let body = &s[..s.find("</ScalarVariable>").unwrap()];
            (
                i + 1,
                attr(&format!(" {head}"), "name").unwrap(),
                attr(&format!(" {head}"), "causality").unwrap_or_else(|| "local".into()),
                attr(&format!(" {head}"), "initial"),
                body.to_string(),
            )
        })
        .collect()
}

fn indices(xml: &str, section: &str) -> Vec<usize> {
    let Some(start) = xml.find(&format!("<{section}>")) else {
        return vec![];
    };
    let end = xml[start..].find(&format!("</{section}>")).unwrap() + start;
    xml[start..end]
        .split("<Unknown ")
        .skip(1)
        .map(|u| attr(&format!(" {u}"), "index").unwrap().parse().unwrap())
        .collect()
}

#[test]
fn model_structure_lists_exactly_the_outputs_and_initial_unknowns() {
    for id in FMUS {
        let xml = archive_xml(id);
        let vars = variables(&xml);
        let mut names: Vec<&str> = vars.iter().map(|v| v.1.as_str()).collect();
        let n = names.len();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), n, "{id}: duplicate names");
        let outputs: Vec<usize> = vars
            .iter()
            .filter(|v| v.2 == "output")
            .map(|v| v.0)
            .collect();
        assert_eq!(indices(&xml, "Outputs"), outputs, "{id}");
        let initial_unknowns: Vec<usize> = vars
            .iter()
            .filter(|v| {
                (v.2 == "output" && !matches!(v.3.as_deref(), Some("exact")))
                    || v.2 == "calculatedParameter"
            })
            .map(|v| v.0)
            .collect();
        assert_eq!(indices(&xml, "InitialUnknowns"), initial_unknowns, "{id}");
        // Every unit used is declared.
        for v in &vars {
            if let Some(u) = attr(&v.4, "unit") {
                assert!(
                    xml.contains(&format!("<Unit name=\"{u}\"")),
                    "{id}: unit {u} of {} undeclared",
                    v.1
                );
            }
        }
        // Parameters and inputs carry a start value; calculated outputs do not.
        for v in &vars {
            let has_start = v.4.contains(" start=");
            match v.2.as_str() {
                "parameter" | "input" => assert!(has_start, "{id}: {} lacks a start value", v.1),
                "output" if v.3.is_none() => {
                    assert!(!has_start, "{id}: calculated {} has a start", v.1)
                }
                _ => {}
            }
        }
    }
}
