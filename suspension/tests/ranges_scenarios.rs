//! The valid ranges are wide enough for what the project ships: every numeric parameter
//! a scenario in `scenarios/` sets lies inside the range of its model's table.

use suspension::ranges::{controller_range, plant_range};

#[test]
fn every_shipped_scenario_parameter_lies_inside_its_range() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let scenario: serde_json::Value = serde_json::from_str(&text).unwrap();
        for fmu in scenario["fmus"].as_array().unwrap() {
            let path_text = fmu["path"].as_str().unwrap();
            let lookup = if path_text.contains("plant") {
                plant_range
            } else {
                controller_range
            };
            let Some(params) = fmu["parameters"].as_object() else {
                continue;
            };
            for (name, value) in params {
                let Some(v) = value.as_f64() else { continue };
                let range = lookup(name)
                    .unwrap_or_else(|| panic!("{}: {name} has no range", path.display()));
                assert!(
                    range.contains(v),
                    "{}: {name} = {v} outside {}",
                    path.display(),
                    range.describe()
                );
                checked += 1;
            }
        }
    }
    // road_seed, v and tau_k of the 36 scenarios at least.
    assert!(checked >= 36 * 2, "only {checked} values checked");
}
