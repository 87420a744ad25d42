//! The controller FMU through its C ABI: the network file it reads at instantiation and
//! the refusal of non-finite measurements.

use mrd_aas::*;

#[test]
fn a_missing_or_malformed_network_makes_instantiate_return_null_naming_the_file() {
    let f = Fmu::open("mrd_aas_controller");
    let network = f.dir.join("resources/rbf_network.json");
    let good = std::fs::read_to_string(&network).unwrap();
    for (what, content, expect) in [
        ("missing", None, "rbf_network.json"),
        ("malformed", Some("{\"centres\": [1, 2"), "rbf_network.json"),
        (
            "wrong shape",
            Some("{\"weights\": \"none\"}"),
            "rbf_network.json",
        ),
    ] {
        match content {
            None => std::fs::remove_file(&network).unwrap(),
            Some(text) => std::fs::write(&network, text).unwrap(),
        }
        let sink = LogSink::default();
        let c = f.instantiate("net", &sink);
        assert!(c.is_null(), "{what}: instance returned");
        let lines = sink.take();
        assert!(
            lines
                .iter()
                .any(|l| l.status == ERROR && l.message.contains(expect)),
            "{what}: {lines:?}"
        );
        std::fs::write(&network, &good).unwrap();
    }
    let sink = LogSink::default();
    let c = f.instantiate("net", &sink);
    assert!(!c.is_null(), "{:?}", sink.take());
    f.free(c);
}

#[test]
fn non_finite_measurements_are_refused_naming_the_input() {
    let f = Fmu::open("mrd_aas_controller");
    for name in ["x1", "x2", "x3", "height_setpoint"] {
        let sink = LogSink::default();
        let c = f.ready("nf", &sink, None);
        assert_eq!(f.set_real(c, &[f.vr(name)], &[f64::NAN]), ERROR);
        assert!(
            sink.contains(&format!("'{name}' = NaN")),
            "{name}: {:?}",
            sink.take()
        );
        f.free(c);
    }
}

#[test]
fn an_unknown_law_is_refused_naming_the_allowed_ones() {
    let f = Fmu::open("mrd_aas_controller");
    let sink = LogSink::default();
    let c = f.instantiate("law", &sink);
    assert_eq!(f.set_string(c, "law", "lqr"), ERROR);
    let lines = sink.take();
    assert!(
        lines
            .iter()
            .any(|l| l.message.contains("lqr") && l.message.contains("adaptive")),
        "{lines:?}"
    );
    // After fmi2Reset the valid names are accepted.
    assert_eq!(unsafe { (f.fmi.fmi2Reset)(c) }, OK);
    for law in ["adaptive", "hmpc", "pi"] {
        assert_eq!(f.set_string(c, "law", law), OK, "{law}");
    }
    f.free(c);
}
