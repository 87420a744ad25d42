//! The valid ranges are wide enough for what the project ships: every numeric parameter
//! a scenario in `scenarios/` sets lies inside the range of its model's table.

use suspension::plant::{Plant, PlantInputs, PlantParams, RoadClass};
use suspension::ranges::{controller_range, plant_range};

/// Every scenario in `scenarios/`, with its path.
fn shipped_scenarios() -> Vec<(std::path::PathBuf, serde_json::Value)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let mut out = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) == Some("json") {
            let text = std::fs::read_to_string(&path).unwrap();
            out.push((path, serde_json::from_str(&text).unwrap()));
        }
    }
    out
}

#[test]
fn every_shipped_scenario_parameter_lies_inside_its_range() {
    let mut checked = 0;
    for (path, scenario) in shipped_scenarios() {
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

#[test]
fn every_shipped_scenario_stays_within_the_road_table() {
    // Beyond the table every lookup sums the N_road harmonics (about ten times the
    // table's cost per metre), and the profile is no longer the table plant.md and the
    // Python plant interpolate. The plant says so in a notice when the run is planned.
    let mut rough = 0;
    for (path, scenario) in shipped_scenarios() {
        let span = scenario["stop_time"].as_f64().unwrap()
            - scenario["start_time"].as_f64().unwrap_or(0.0);
        for fmu in scenario["fmus"].as_array().unwrap() {
            if !fmu["path"].as_str().unwrap().contains("plant") {
                continue;
            }
            let given = &fmu["parameters"];
            let defaults = PlantParams::default();
            let params = PlantParams {
                road_class: given["road_class"]
                    .as_str()
                    .map_or(defaults.road_class, |c| RoadClass::parse(c).unwrap()),
                speed_kmh: given["v"].as_f64().unwrap_or(defaults.speed_kmh),
                n_road: given["N_road"]
                    .as_u64()
                    .map_or(defaults.n_road, |n| n as u32),
                road_knot_spacing: given["road_knot_spacing"]
                    .as_f64()
                    .unwrap_or(defaults.road_knot_spacing),
                ..defaults
            };
            let flat = params.road_class == RoadClass::Flat;
            let plant = Plant::new(params, &PlantInputs::default(), 0.0, Some(span)).unwrap();
            assert!(
                !plant
                    .notices()
                    .iter()
                    .any(|n| n.contains("road table covers")),
                "{}: {:?}",
                path.display(),
                plant.notices()
            );
            rough += usize::from(!flat);
        }
    }
    // drift200_tau3 (200 s at 40 km/h, 2,222 m) among them.
    assert!(rough >= 20, "only {rough} scenarios on a road");
}
