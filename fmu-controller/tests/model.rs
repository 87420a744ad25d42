//! The controller FMU at the Model-trait level: the network file, input checks, the
//! variable table and bit-identical state save/restore.
use fmi2_export::testing::{get_real, get_string, initialize, set_real, set_string};
use fmi2_export::{Causality, Model, StepOutcome};
use mrd_aas_controller::{ControllerFmu, NETWORK_FILE};
use std::path::{Path, PathBuf};
use suspension::rbf::RbfNetwork;

use fmi2_export::MemoryLog as Collect;

fn shipped_resources() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("resources")
}

fn tmp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fmu_controller_{}_{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ready() -> ControllerFmu {
    let mut m = ControllerFmu::new_default();
    m.load_resources(Some(&shipped_resources()), &mut Collect::default())
        .unwrap();
    m
}

#[test]
fn shipped_network_loads_into_the_fmu_and_changes_the_law() {
    // The trained file's accuracy targets are checked in suspension/tests/training_network.rs;
    // here: the FMU reads that file, and its weights are not the untrained zeros.
    let shipped = RbfNetwork::load(&shipped_resources().join(NETWORK_FILE)).unwrap();
    assert_eq!(shipped.len(), 216);
    assert!(shipped.weights().iter().any(|&w| w != 0.0));
    let m = ready();
    assert_eq!(m.network().map(|n| n.weights()), Some(shipped.weights()));
}

#[test]
fn missing_network_file_is_an_error_naming_the_file() {
    let dir = tmp_dir("empty");
    let mut m = ControllerFmu::new_default();
    let e = m
        .load_resources(Some(&dir), &mut Collect::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&dir.join(NETWORK_FILE).display().to_string()) && e.contains("cannot read"),
        "{e}"
    );
    let e = m
        .load_resources(None, &mut Collect::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains(NETWORK_FILE), "{e}");
}

#[test]
fn malformed_network_file_is_an_error_naming_the_file_and_field() {
    let dir = tmp_dir("malformed");
    let path = dir.join(NETWORK_FILE);
    let good = std::fs::read_to_string(shipped_resources().join(NETWORK_FILE)).unwrap();
    let mut m = ControllerFmu::new_default();
    // Truncated in the middle of the weights.
    std::fs::write(&path, &good[..good.len() - 40]).unwrap();
    let e = m
        .load_resources(Some(&dir), &mut Collect::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&path.display().to_string()) && e.contains("truncated") && e.contains("weights"),
        "{e}"
    );
    // A width that is not a number.
    let mut v: serde_json::Value = serde_json::from_str(&good).unwrap();
    v["widths"][5] = serde_json::json!("wide");
    std::fs::write(&path, v.to_string()).unwrap();
    let e = m
        .load_resources(Some(&dir), &mut Collect::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&path.display().to_string()) && e.contains("widths[5]"),
        "{e}"
    );
}

#[test]
fn non_finite_input_is_refused_naming_the_input() {
    let mut m = ready();
    for name in ["x1", "x2", "x3", "height_setpoint"] {
        let e = set_real(&mut m, name, f64::NAN).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains("NaN"), "{e}");
    }
    // A pressure that is finite but impossible is refused when set, naming the input,
    // the value and the range; the step runs on the last valid one.
    initialize(&mut m).unwrap();
    let e = set_real(&mut m, "x3", -2.0).unwrap_err().to_string();
    assert!(
        e.contains("x3")
            && e.contains("-2")
            && e.contains(
                &suspension::ranges::controller_range("x3")
                    .unwrap()
                    .describe()
            ),
        "{e}"
    );
    assert!(matches!(
        m.do_step(0.0, 1e-3, &mut Collect::default()),
        StepOutcome::Ok
    ));
}

#[test]
fn unknown_law_and_bad_parameters_are_named() {
    let mut m = ready();
    let e = set_string(&mut m, "law", "lqr").unwrap_err().to_string();
    assert!(e.contains("lqr") && e.contains("adaptive, hmpc, pi"), "{e}");
    set_string(&mut m, "law", "hmpc").unwrap();
    set_real(&mut m, "m_min", 400.0).unwrap();
    let e = initialize(&mut m).unwrap_err();
    assert!(e.contains("m_max") && e.contains("m_min"), "{e}");
}

#[test]
fn variable_table_is_valid_and_outputs_have_no_direct_feedthrough() {
    let vars = ControllerFmu::variables();
    fmi2_export::xml::check_table(&vars).unwrap();
    for v in &vars {
        assert!(!v.description.is_empty(), "{} has no description", v.name);
        if v.causality == Causality::Output {
            assert!(
                v.depends_on.is_empty(),
                "{}: outputs change only in do_step",
                v.name
            );
        }
    }
    let xml = fmi2_export::model_description::<ControllerFmu>();
    assert!(xml.contains(ControllerFmu::INFO.guid) && xml.contains("mrd_aas_controller"));
}

fn drive(m: &mut ControllerFmu, from: usize, to: usize) -> Vec<u64> {
    let outs = [
        "duty_inflate",
        "duty_deflate",
        "u",
        "e3",
        "m_s_hat",
        "F_delta_hat",
        "z_a",
        "x_d",
    ];
    let mut bits = Vec::new();
    for k in from..to {
        let t = k as f64 * 1e-3;
        set_real(m, "x1", 0.01 + 0.004 * (5.0 * t).sin()).unwrap();
        set_real(m, "x2", 0.02 * (5.0 * t).cos()).unwrap();
        set_real(m, "x3", 5.4 + 0.05 * (5.0 * t).sin()).unwrap();
        set_real(m, "height_setpoint", if k > 100 { 0.05 } else { 0.0 }).unwrap();
        assert_eq!(m.do_step(t, 1e-3, &mut Collect::default()), StepOutcome::Ok);
        bits.extend(outs.iter().map(|o| get_real(m, o).to_bits()));
    }
    bits
}

#[test]
fn state_save_and_restore_continue_bit_identically() {
    for law in ["adaptive", "hmpc", "pi"] {
        let mut m = ready();
        set_string(&mut m, "law", law).unwrap();
        initialize(&mut m).unwrap();
        drive(&mut m, 0, 400);
        let copy = m.clone();
        let bytes = fmi2_export::state::encode_model(&m).unwrap();
        let reference = drive(&mut m, 400, 800);
        let mut from_copy = copy;
        let mut from_bytes = fmi2_export::state::decode_model::<ControllerFmu>(&bytes).unwrap();
        assert!(drive(&mut from_copy, 400, 800) == reference, "{law}: clone");
        assert!(
            drive(&mut from_bytes, 400, 800) == reference,
            "{law}: serialized"
        );
    }
    assert!(fmi2_export::state::decode_model::<ControllerFmu>(&[1, 2, 3]).is_err());
}

#[test]
fn gains_preset_sets_defaults_and_an_explicit_value_wins_in_either_order() {
    use suspension::control::{ControllerParams, GainPreset};
    let paper = ControllerParams::preset(GainPreset::Paper);
    let tuned = ControllerParams::preset(GainPreset::Tuned);
    // The presets differ where the test looks (else it could not fail).
    assert_ne!(paper.meas_filter_hz, tuned.meas_filter_hz);
    assert_ne!(paper.pe_rate, tuned.pe_rate);
    for order in ["gains first", "gains last"] {
        let mut m = ControllerFmu::new_default();
        let set_gains = |m: &mut ControllerFmu| set_string(m, "gains", "tuned").unwrap();
        if order == "gains first" {
            set_gains(&mut m);
        }
        set_real(&mut m, "k2", 33.0).unwrap();
        if order == "gains last" {
            set_gains(&mut m);
        }
        assert_eq!(get_string(&m, "gains"), "tuned");
        // Explicit k2 kept; every other preset field from the preset.
        assert_eq!(get_real(&m, "k2"), 33.0, "{order}");
        assert_eq!(get_real(&m, "pe_rate"), tuned.pe_rate, "{order}");
        assert_eq!(
            get_real(&m, "meas_filter_hz"),
            tuned.meas_filter_hz,
            "{order}"
        );
        assert_eq!(get_real(&m, "k1"), tuned.k1, "{order}");
        // Back to paper: k2 stays pinned, the rest returns to Table 2 / switches off.
        set_string(&mut m, "gains", "paper").unwrap();
        assert_eq!(get_real(&m, "k2"), 33.0, "{order}");
        assert_eq!(get_real(&m, "pe_rate"), 0.0, "{order}");
        assert_eq!(
            get_real(&m, "meas_filter_hz"),
            paper.meas_filter_hz,
            "{order}"
        );
    }
    // The default preset is `tuned` (docs/control.md section 9): its values are the start
    // values.
    let mut m = ControllerFmu::new_default();
    assert_eq!(get_string(&m, "gains"), "tuned");
    assert_eq!(get_real(&m, "pe_rate"), tuned.pe_rate);
    assert_eq!(get_string(&m, "pe_accel"), "auto");
    // A tool that writes every start value back (equal to the preset's) pins nothing: the
    // other preset still takes over.
    let start = get_real(&m, "pe_rate");
    set_real(&mut m, "pe_rate", start).unwrap();
    set_string(&mut m, "gains", "paper").unwrap();
    assert_eq!(get_real(&m, "pe_rate"), paper.pe_rate);
    set_string(&mut m, "gains", "tuned").unwrap();
    assert_eq!(get_real(&m, "pe_rate"), tuned.pe_rate);
    let e = set_string(&mut m, "gains", "fast").unwrap_err();
    assert!(e.contains("gains") && e.contains("paper, tuned"), "{e}");
}

/// Every bit of a network: its data (the rest is derived from it by the parse) and the
/// derived factor tables (`PartialEq`).
fn same_network(a: &RbfNetwork, b: &RbfNetwork) -> bool {
    let bits = |n: &RbfNetwork| {
        let mut v: Vec<u64> = n.weights().iter().map(|w| w.to_bits()).collect();
        v.extend(n.widths().iter().map(|w| w.to_bits()));
        v.extend(n.centres().iter().flatten().map(|c| c.to_bits()));
        v
    };
    bits(a) == bits(b) && a.to_json_string() == b.to_json_string() && a == b
}

fn resources_with(name: &str, network_text: &str) -> PathBuf {
    let dir = tmp_dir(name);
    std::fs::write(dir.join(NETWORK_FILE), network_text).unwrap();
    dir
}

fn loaded(dir: &Path) -> ControllerFmu {
    let mut m = ControllerFmu::new_default();
    m.load_resources(Some(dir), &mut Collect::default())
        .unwrap();
    m
}

#[test]
fn instances_with_different_network_files_get_their_own_networks() {
    let paper = std::fs::read_to_string(shipped_resources().join(NETWORK_FILE)).unwrap();
    let wide = std::fs::read_to_string(shipped_resources().join("network_wide.json")).unwrap();
    let (dir_a, dir_b) = (
        resources_with("own_a", &paper),
        resources_with("own_b", &wide),
    );
    let fresh_a = RbfNetwork::load(&dir_a.join(NETWORK_FILE)).unwrap();
    let fresh_b = RbfNetwork::load(&dir_b.join(NETWORK_FILE)).unwrap();
    assert!(!same_network(&fresh_a, &fresh_b));
    // Interleaved: a, b, a again (the second a is served from the library's cache).
    let a = loaded(&dir_a);
    let b = loaded(&dir_b);
    let a2 = loaded(&dir_a);
    assert!(same_network(a.network().unwrap(), &fresh_a));
    assert!(same_network(b.network().unwrap(), &fresh_b));
    assert!(same_network(a2.network().unwrap(), &fresh_a));
    // Through the network_file parameter: only that instance changes.
    let mut c = loaded(&dir_a);
    // (dir_a holds only rbf_network.json: a relative name of another file is refused.)
    assert!(set_string(&mut c, "network_file", "network_wide.json").is_err());
    assert!(same_network(c.network().unwrap(), &fresh_a));
    let abs_b = dir_b.join(NETWORK_FILE).display().to_string();
    set_string(&mut c, "network_file", &abs_b).unwrap();
    assert!(same_network(c.network().unwrap(), &fresh_b));
    assert!(same_network(a.network().unwrap(), &fresh_a));
}

#[test]
fn a_network_from_the_cache_has_the_bits_of_a_fresh_parse() {
    for file in [NETWORK_FILE, "network_wide.json"] {
        let path = shipped_resources().join(file);
        let text = std::fs::read_to_string(&path).unwrap();
        let mut first = ready();
        set_string(&mut first, "network_file", file).unwrap();
        assert!(
            mrd_aas_controller::network_cache::NETWORKS.contains(&text),
            "{file} is kept after a load"
        );
        let mut second = ready();
        set_string(&mut second, "network_file", file).unwrap();
        let fresh = RbfNetwork::load(&path).unwrap();
        assert!(same_network(first.network().unwrap(), &fresh), "{file}");
        assert!(same_network(second.network().unwrap(), &fresh), "{file}");
        // And the law the two instances run gives the same bits.
        initialize(&mut first).unwrap();
        initialize(&mut second).unwrap();
        assert!(
            drive(&mut first, 0, 300) == drive(&mut second, 0, 300),
            "{file}"
        );
    }
}

#[test]
fn an_edited_network_file_is_read_again() {
    let shipped = RbfNetwork::load(&shipped_resources().join(NETWORK_FILE)).unwrap();
    let dir = resources_with("edited", &shipped.to_json_string());
    let before = loaded(&dir);
    assert!(same_network(before.network().unwrap(), &shipped));
    // Two weights swapped: a file of the same length, written right after the first
    // (a key of length and modification time could miss it).
    let mut edited = shipped.clone();
    edited.weights_mut().swap(0, 1);
    assert_ne!(
        edited.weights()[0].to_bits(),
        shipped.weights()[0].to_bits()
    );
    let text = edited.to_json_string();
    assert_eq!(text.len(), shipped.to_json_string().len());
    std::fs::write(dir.join(NETWORK_FILE), &text).unwrap();
    let after = loaded(&dir);
    assert!(same_network(after.network().unwrap(), &edited));
    // The instance made before keeps the network it read.
    assert!(same_network(before.network().unwrap(), &shipped));
    // Back to the first text: that network again.
    std::fs::write(dir.join(NETWORK_FILE), shipped.to_json_string()).unwrap();
    assert!(same_network(loaded(&dir).network().unwrap(), &shipped));
}
