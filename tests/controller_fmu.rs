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

/// Issue 16 through the C ABI: out-of-range values and steps answered with fmi2Error
/// within 1 s, with a log line naming the variable and the value.
mod issue16 {
    use super::*;

    #[test]
    fn an_out_of_range_parameter_is_refused_when_set() {
        let f = Fmu::open("mrd_aas_controller");
        for (name, value, text) in [("tau_k", 1e6, "1000000"), ("T_mpc", 1e-300, "0.000")] {
            let sink = LogSink::default();
            let c = f.instantiate("range", &sink);
            assert_call_refused(name, &sink, &[name, text, "must lie in"], || {
                f.set_real(c, &[f.vr(name)], &[value])
            });
            f.free(c);
        }
    }

    #[test]
    fn an_out_of_range_measurement_is_refused_when_set() {
        let f = Fmu::open("mrd_aas_controller");
        let sink = LogSink::default();
        let c = f.ready("x3", &sink, None);
        sink.take();
        assert_call_refused("x3", &sink, &["x3", "1000000000", "must lie in"], || {
            f.set_real(c, &[f.vr("x3")], &[1e9])
        });
        f.free(c);
    }

    #[test]
    fn values_just_outside_a_declared_range_are_refused_when_set_and_its_ends_accepted() {
        let f = Fmu::open("mrd_aas_controller");
        for name in [
            "A_as",
            "s_p",
            "k1",
            "eps_r",
            "tau_k",
            "rho",
            "m_max",
            "m_s_hat0",
            "gamma_w",
            "T_mpc",
            "I_damper",
            "sign_width", // parameters
            "x1",
            "x2",
            "x3",
            "height_setpoint",
            "air_temperature", // inputs
            "hmpc_N",
            "hmpc_substeps", // Integer parameters
        ] {
            assert_refused_just_outside_declared_range(&f, name);
        }
    }

    #[test]
    fn a_step_of_1e300_s_is_refused_and_the_last_outputs_stay_readable() {
        let f = Fmu::open("mrd_aas_controller");
        let sink = LogSink::default();
        let c = f.ready("big_h", &sink, None);
        assert_eq!(f.set_real(c, &[f.vr("x3")], &[5.1]), OK);
        assert_eq!(f.do_step(c, 0.0, 1e-3), OK, "{:?}", sink.take());
        sink.take();
        assert_call_refused("h = 1e300", &sink, &["step size h = 1", "(0, 1] s"], || {
            f.do_step(c, 1e-3, 1e300)
        });
        // After fmi2Error the outputs of the last good step stay readable, and fmi2Reset
        // brings the instance back.
        let (st, m) = f.get_real(c, &[f.vr("m_s_hat")]);
        assert_eq!(st, OK);
        assert!(m[0].is_finite(), "{m:?}");
        // SAFETY: `c` is a live instance of `f`.
        assert_eq!(unsafe { (f.fmi.fmi2Reset)(c) }, OK, "{:?}", sink.take());
        f.free(c);
    }
}

/// Issue 14 item 5: the `network_file` parameter through the C ABI.
mod network_file {
    use super::*;
    use std::path::Path;

    /// The shipped network with every weight multiplied by `factor`, as JSON.
    fn scaled_network(f: &Fmu, factor: f64) -> String {
        let text = std::fs::read_to_string(f.dir.join("resources/rbf_network.json")).unwrap();
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        for w in v["weights"].as_array_mut().unwrap() {
            *w = serde_json::json!(w.as_f64().unwrap() * factor);
        }
        serde_json::to_string_pretty(&v).unwrap()
    }

    /// `F_delta_hat` after one step at a state where the network term is non-zero (+50 mm,
    /// moving down), adaptation off, with `network_file` set to `file` (None: untouched).
    fn f_delta_hat(f: &Fmu, file: Option<&str>) -> f64 {
        let sink = LogSink::default();
        let c = f.instantiate("nf", &sink);
        assert!(!c.is_null(), "{:?}", sink.take());
        if let Some(file) = file {
            assert_eq!(
                f.set_string(c, "network_file", file),
                OK,
                "{:?}",
                sink.take()
            );
        }
        let adaptation = f.vr("adaptation");
        assert_eq!(
            unsafe { (f.fmi.fmi2SetBoolean)(c, &adaptation, 1, [0].as_ptr()) },
            OK
        );
        assert_eq!(f.initialize(c, None), OK, "{:?}", sink.take());
        let vrs = [f.vr("x1"), f.vr("x2"), f.vr("x3")];
        assert_eq!(f.set_real(c, &vrs, &[0.05, -0.05, 5.4]), OK);
        assert_eq!(f.do_step(c, 0.0, 1e-3), OK, "{:?}", sink.take());
        let (s, v) = f.get_real(c, &[f.vr("F_delta_hat")]);
        assert_eq!(s, OK);
        f.free(c);
        v[0]
    }

    #[test]
    fn the_default_is_the_shipped_network_and_both_shipped_files_load() {
        let f = Fmu::open("mrd_aas_controller");
        assert!(f
            .element("network_file")
            .contains("start=\"rbf_network.json\""));
        let default = f_delta_hat(&f, None);
        assert!(default.abs() > 1e-3, "network term {default} N");
        assert_eq!(
            f_delta_hat(&f, Some("rbf_network.json")).to_bits(),
            default.to_bits()
        );
        let wide = f_delta_hat(&f, Some("network_wide.json"));
        assert!(wide.is_finite() && wide != default, "{wide} vs {default}");
    }

    #[test]
    fn a_relative_file_is_read_from_resources_and_an_absolute_one_as_given() {
        let f = Fmu::open("mrd_aas_controller");
        let default = f_delta_hat(&f, None);
        // Weights doubled: the output doubles exactly (F = W^T h).
        std::fs::create_dir_all(f.dir.join("resources/mine")).unwrap();
        std::fs::write(
            f.dir.join("resources/mine/double.json"),
            scaled_network(&f, 2.0),
        )
        .unwrap();
        let relative = f_delta_hat(&f, Some("mine/double.json"));
        assert_eq!(relative.to_bits(), (2.0 * default).to_bits());
        // Zero weights elsewhere on disk, by absolute path.
        let outside = f.dir.join("elsewhere");
        std::fs::create_dir_all(&outside).unwrap();
        let zero = outside.join("zero.json");
        std::fs::write(&zero, scaled_network(&f, 0.0)).unwrap();
        assert!(Path::new(&zero).is_absolute());
        assert_eq!(f_delta_hat(&f, Some(zero.to_str().unwrap())), 0.0);
        // The same absolute file is not found relative to resources/.
        let sink = LogSink::default();
        let c = f.instantiate("rel", &sink);
        assert_eq!(f.set_string(c, "network_file", "zero.json"), ERROR);
        f.free(c);
    }

    #[test]
    fn a_missing_or_malformed_file_is_fmi2_error_naming_the_file_and_the_problem() {
        let f = Fmu::open("mrd_aas_controller");
        std::fs::write(f.dir.join("resources/cut.json"), "{\"centres\": [1, 2").unwrap();
        // A valid network but for the weights.
        let good = std::fs::read_to_string(f.dir.join("resources/rbf_network.json")).unwrap();
        let mut v: serde_json::Value = serde_json::from_str(&good).unwrap();
        v["weights"] = serde_json::json!("none");
        std::fs::write(f.dir.join("resources/shape.json"), v.to_string()).unwrap();
        let absent = f.dir.join("nowhere/net.json");
        for (value, expect) in [
            ("missing.json", vec!["missing.json", "cannot read"]),
            ("cut.json", vec!["cut.json", "truncated"]),
            ("shape.json", vec!["shape.json", "weights"]),
            (
                absent.to_str().unwrap(),
                vec!["nowhere/net.json", "cannot read"],
            ),
            ("", vec!["empty"]),
        ] {
            let sink = LogSink::default();
            let c = f.instantiate("bad", &sink);
            assert!(!c.is_null());
            assert_eq!(f.set_string(c, "network_file", value), ERROR, "{value:?}");
            let lines = sink.take();
            assert!(
                lines.iter().any(|l| l.status == ERROR
                    && l.message.contains("network_file")
                    && expect.iter().all(|e| l.message.contains(e))),
                "{value:?}: {lines:?}"
            );
            // The instance is in the error state; after fmi2Reset the default loads again.
            assert_eq!(unsafe { (f.fmi.fmi2Reset)(c) }, OK);
            assert_eq!(f.initialize(c, None), OK, "{:?}", sink.take());
            f.free(c);
        }
    }

    #[test]
    fn network_file_is_fixed_after_initialization() {
        let f = Fmu::open("mrd_aas_controller");
        let sink = LogSink::default();
        let c = f.ready("fixed", &sink, None);
        assert_eq!(f.set_string(c, "network_file", "network_wide.json"), ERROR);
        f.free(c);
    }
}
