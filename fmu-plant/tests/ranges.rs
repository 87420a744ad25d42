//! Issue 16: the valid ranges of `suspension::ranges` are the one source of the model
//! descriptions' `min`/`max` and of docs/ranges.md. Both FMUs are checked here (the plant
//! crate already depends on the table; the XML files are read as checked in).

use quick_xml::events::Event;
use std::collections::BTreeMap;
use std::path::PathBuf;
use suspension::ranges::{
    OutOfRange, Range, CONTROLLER_RANGES, MAX_CONTROLLER_STEP, MAX_ROAD_KNOTS,
    MAX_ROAD_SUM_TERMS_PER_STEP, MAX_ROAD_TABLE_TERMS, MAX_SUBSTEPS_PER_STEP, PLANT_RANGES,
};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// One ScalarVariable of a checked-in model description.
#[derive(Debug)]
struct Declared {
    causality: String,
    base_type: String,
    min: Option<String>,
    max: Option<String>,
    start: Option<String>,
}

fn declared(file: &str) -> BTreeMap<String, Declared> {
    let text = std::fs::read_to_string(root().join("modelDescription").join(file)).unwrap();
    let mut reader = quick_xml::Reader::from_str(&text);
    let mut out = BTreeMap::new();
    let mut current: Option<(String, String)> = None;
    loop {
        match reader.read_event().unwrap() {
            Event::Eof => break,
            Event::Start(e) | Event::Empty(e) => {
                let attr = |key: &str| {
                    e.try_get_attribute(key)
                        .unwrap()
                        .map(|a| a.unescape_value().unwrap().into_owned())
                };
                let tag = String::from_utf8(e.name().as_ref().to_vec()).unwrap();
                if tag == "ScalarVariable" {
                    current = Some((attr("name").unwrap(), attr("causality").unwrap()));
                } else if let Some((name, causality)) = current.take() {
                    let d = Declared {
                        causality,
                        base_type: tag,
                        min: attr("min"),
                        max: attr("max"),
                        start: attr("start"),
                    };
                    out.insert(name, d);
                }
            }
            _ => {}
        }
    }
    out
}

fn number(name: &str, what: &str, text: &Option<String>) -> f64 {
    let t = text
        .as_ref()
        .unwrap_or_else(|| panic!("{name}: no {what} in the model description"));
    t.parse()
        .unwrap_or_else(|e| panic!("{name}: {what} = {t:?}: {e}"))
}

fn check_fmu(file: &str, table: &[Range]) {
    let vars = declared(file);
    assert!(
        vars.len() > 20,
        "{file}: only {} variables read",
        vars.len()
    );
    // Every settable Real/Integer has a range, and exactly the table's.
    let mut ranged = 0;
    for (name, d) in &vars {
        let settable = d.causality == "parameter" || d.causality == "input";
        if !settable || !(d.base_type == "Real" || d.base_type == "Integer") {
            assert!(
                d.min.is_none() && d.max.is_none(),
                "{file}: {name} ({} {}) has min/max but no range in the table",
                d.causality,
                d.base_type
            );
            continue;
        }
        let r = table.iter().find(|r| r.name == name).unwrap_or_else(|| {
            panic!(
                "{file}: {} {name} has no range in suspension::ranges",
                d.causality
            )
        });
        let (min, max) = (number(name, "min", &d.min), number(name, "max", &d.max));
        assert_eq!((min, max), (r.min, r.max), "{file}: {name}");
        let start = number(name, "start", &d.start);
        assert!(
            (min..=max).contains(&start),
            "{file}: {name} start {start} outside [{min}, {max}]"
        );
        ranged += 1;
    }
    // Every range of the table belongs to a settable variable of the FMU.
    for r in table {
        let d = vars
            .get(r.name)
            .unwrap_or_else(|| panic!("{file}: the table's {} is not a variable", r.name));
        assert!(
            d.causality == "parameter" || d.causality == "input",
            "{file}: the table's {} is a {} variable",
            r.name,
            d.causality
        );
    }
    assert_eq!(ranged, table.len(), "{file}");
}

#[test]
fn plant_model_description_carries_exactly_the_table_ranges() {
    check_fmu("mrd_aas_plant.xml", PLANT_RANGES);
}

#[test]
fn controller_model_description_carries_exactly_the_table_ranges() {
    check_fmu("mrd_aas_controller.xml", CONTROLLER_RANGES);
}

/// docs/ranges.md as generated from the table.
fn ranges_markdown() -> String {
    let mut s = String::from(
        "# Valid ranges of the FMUs' parameters and inputs\n\n\
         Generated from `suspension/src/ranges.rs` (the one table the FMUs check against and\n\
         write into modelDescription.xml as `min`/`max`) by\n\
         `UPDATE_RANGES_DOC=1 cargo test --release -p fmu-plant --test ranges`; a test fails\n\
         when this file is stale. Bounds are inclusive. A value outside is refused when set\n\
         (`fmi2Error`, with a log line naming the variable, the value and the range), except\n\
         where the last column says otherwise. Relations between parameters (`h_min_spring <\n\
         h0`, `n_min < n_max`, `m_min < m_max`, ...) are checked at `fmi2ExitInitializationMode`.\n",
    );
    for (title, table) in [
        ("Plant (`mrd_aas_plant`)", PLANT_RANGES),
        ("Controller (`mrd_aas_controller`)", CONTROLLER_RANGES),
    ] {
        s += &format!(
            "\n## {title}\n\n| name | min | max | unit | reason | outside the range |\n|---|---|---|---|---|---|\n"
        );
        for r in table {
            let outside = match r.out_of_range {
                OutOfRange::Refuse => "refused",
                OutOfRange::Clamp => "clamped to the nearest bound, with a warning",
                OutOfRange::ClampBelow => {
                    "below min: clamped to min, with a warning; above max: refused"
                }
            };
            s += &format!(
                "| `{}` | {} | {} | {} | {} | {} |\n",
                r.name,
                r.min,
                r.max,
                r.unit,
                r.why.replace('|', "\\|"),
                outside
            );
        }
    }
    s += &format!(
        "\n## The work of one call\n\n\
         In range, a value can still ask for unbounded work; each such request is refused\n\
         before any work (`fmi2Error` naming it and what to change), so one call is bounded\n\
         whatever the host sends:\n\n\
         | bound | value | what it limits |\n|---|---|---|\n\
         | `MAX_SUBSTEPS_PER_STEP` | {} | RK4 substeps of one plant `fmi2DoStep` (`ceil(h/h_int)`, plus the PWM segments in switching mode) |\n\
         | `MAX_ROAD_SUM_TERMS_PER_STEP` | {} | substeps beyond the road table's reach x `N_road` in one plant step (there every road lookup sums the harmonics) |\n\
         | `MAX_ROAD_TABLE_TERMS` | {} | cosine terms (knots x `N_road`) of the road table; a larger need shortens the table |\n\
         | `MAX_ROAD_KNOTS` | {} | knots of the road table (16 bytes each) |\n\
         | `MAX_CONTROLLER_STEP` | {} s | one controller `fmi2DoStep` |\n",
        MAX_SUBSTEPS_PER_STEP,
        MAX_ROAD_SUM_TERMS_PER_STEP,
        MAX_ROAD_TABLE_TERMS,
        MAX_ROAD_KNOTS,
        MAX_CONTROLLER_STEP,
    );
    s
}

#[test]
fn docs_ranges_md_is_generated_from_the_table() {
    let path = root().join("docs").join("ranges.md");
    let want = ranges_markdown();
    if std::env::var_os("UPDATE_RANGES_DOC").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, &want).unwrap();
    }
    let have = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        have == want,
        "{} is stale: regenerate it with UPDATE_RANGES_DOC=1 cargo test --release -p fmu-plant --test ranges",
        path.display()
    );
    // Every row of both tables is in the document.
    for r in PLANT_RANGES.iter().chain(CONTROLLER_RANGES) {
        assert!(have.contains(&format!("| `{}` |", r.name)), "{}", r.name);
    }
}
