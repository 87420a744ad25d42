//! The plant FMU through its C ABI: the bad-value rules of plant.md section 8 and FMU
//! state on the real physics (road table, hysteresis, coil lag), as a host sees them.

use mrd_aas::*;
use std::ffi::c_void;
use std::ptr::null_mut;

fn plant() -> Fmu {
    Fmu::open("mrd_aas_plant")
}

#[test]
fn bad_inputs_are_refused_or_clamped_and_the_last_state_stays_readable() {
    let f = plant();
    let outs = [f.vr("z_s"), f.vr("p")];
    // (input, value, expected status, text the log must contain)
    let cases: [(&str, f64, Status, &str); 6] = [
        ("duty_inflate", 1.5, WARNING, "'duty_inflate' = 1.5"),
        ("duty_deflate", -0.2, WARNING, "'duty_deflate' = -0.2"),
        ("m_s", -1.0, ERROR, "'m_s' = -1"),
        ("m_s", 0.0, ERROR, "'m_s' = 0"),
        ("m_s", f64::NAN, ERROR, "'m_s' = NaN"),
        ("d_n", f64::INFINITY, ERROR, "'d_n' = inf"),
    ];
    for (name, value, expected, text) in cases {
        let sink = LogSink::default();
        let c = f.ready("bad", &sink, Some(1.0));
        for k in 0..10 {
            assert_eq!(f.do_step(c, k as f64 * 1e-3, 1e-3), OK);
        }
        let (_, before) = f.get_real(c, &outs);
        assert_eq!(
            f.set_real(c, &[f.vr(name)], &[value]),
            expected,
            "{name} = {value}"
        );
        let lines = sink.take();
        assert!(
            lines.iter().any(|l| l.message.contains(text)),
            "{name} = {value}: {lines:?}"
        );
        let (s, after) = f.get_real(c, &outs);
        assert_eq!(s, OK);
        assert_eq!(after, before, "state changed by a refused value");
        if expected == WARNING {
            // Clamped to the nearest end of [0, 1] (read back from the input itself),
            // and the run goes on.
            let (_, held) = f.get_real(c, &[f.vr(name)]);
            assert_eq!(
                held[0],
                value.clamp(0.0, 1.0),
                "{name} = {value} held as {}",
                held[0]
            );
            assert_eq!(f.do_step(c, 0.01, 1e-3), OK);
        }
        f.free(c);
    }
}

#[test]
fn bad_parameters_are_refused_with_name_and_value() {
    let f = plant();
    for (name, value, text) in [
        ("road_class", "Z", "'road_class' = 'Z'"),
        ("damper_model", "linear", "'damper_model' = 'linear'"),
        ("valve_mode", "", "'valve_mode' = ''"),
        ("road_synthesis", "fast", "'road_synthesis' = 'fast'"),
    ] {
        let sink = LogSink::default();
        let c = f.instantiate("p", &sink);
        assert_eq!(f.set_string(c, name, value), ERROR, "{name}");
        assert!(sink.contains(text), "{name}: {:?}", sink.take());
        f.free(c);
    }
    let sink = LogSink::default();
    let c = f.instantiate("speed", &sink);
    assert_eq!(f.set_real(c, &[f.vr("v")], &[-40.0]), ERROR);
    assert!(sink.contains("'v' = -40"), "{:?}", sink.take());
    f.free(c);
}

#[test]
fn bouc_wen_caps_the_internal_step_and_says_so() {
    let f = plant();
    let sink = LogSink::default();
    let c = f.instantiate("bw", &sink);
    assert_eq!(f.set_string(c, "damper_model", "bouc_wen"), OK);
    assert_eq!(f.initialize(c, Some(1.0)), OK);
    let (_, h) = f.get_real(c, &[f.vr("h_int_effective")]);
    assert_eq!(h[0], 5e-5);
    assert!(
        sink.contains("5e-5") || sink.contains("0.00005"),
        "{:?}",
        sink.take()
    );
    f.free(c);
}

#[test]
fn fmu_state_on_the_real_plant_is_bit_identical() {
    let f = plant();
    let sink = LogSink::default();
    let c = f.ready("state", &sink, Some(4.0));
    let duty = f.vr("duty_inflate");
    let outs: Vec<Vr> = ["z_s", "z_u", "p", "T", "F_d", "zeta", "i_eff", "z_r"]
        .iter()
        .map(|n| f.vr(n))
        .collect();
    let current = f.vr("damper_current");
    for k in 0..1000 {
        assert_eq!(f.set_real(c, &[duty, current], &[0.3, 1.0]), OK);
        assert_eq!(f.do_step(c, k as f64 * 1e-3, 1e-3), OK);
    }
    let mut st: *mut c_void = null_mut();
    assert_eq!(unsafe { (f.fmi.fmi2GetFMUstate)(c, &mut st) }, OK);
    let run = |c: Component| {
        let mut out = Vec::new();
        for k in 1000..2000 {
            assert_eq!(f.set_real(c, &[duty, current], &[0.0, 2.0]), OK);
            assert_eq!(f.do_step(c, k as f64 * 1e-3, 1e-3), OK);
            out.push(f.get_real(c, &outs).1);
        }
        out
    };
    let first = run(c);
    assert_eq!(unsafe { (f.fmi.fmi2SetFMUstate)(c, st) }, OK);
    assert_eq!(run(c), first);
    let bytes = f.serialize_state(c, st);
    unsafe { (f.fmi.fmi2FreeFMUstate)(c, &mut st) };
    f.free(c);
    let sink2 = LogSink::default();
    let fresh = f.instantiate("fresh", &sink2);
    assert_eq!(f.restore_serialized(fresh, &bytes), OK);
    assert_eq!(run(fresh), first);
    f.free(fresh);
}

/// Issue 16 D1-D3 through the C ABI: each attack answered with fmi2Error (never fatal,
/// never a panic or an abort) within 1 s, with a log line naming the variable and the
/// value, and the instance still usable (or, for an initialization refused, freeable).
mod issue16 {
    use super::*;

    #[test]
    fn huge_n_road_is_refused_when_set() {
        let f = plant();
        for n in [2_147_483_647, 100_000_000] {
            let sink = LogSink::default();
            let c = f.instantiate("n_road", &sink);
            let value = n.to_string();
            assert_call_refused("N_road", &sink, &["N_road", &value, "[2, 10000]"], || {
                f.set_integer(c, "N_road", n)
            });
            f.free(c);
        }
    }

    #[test]
    fn values_just_outside_a_declared_range_are_refused_when_set_and_its_ends_accepted() {
        let f = plant();
        for name in [
            "A_as",
            "h0",
            "m_u",
            "k_t",
            "c_t",
            "v",
            "h_int",
            "T_pwm",
            "road_knot_spacing",
            "n_max",
            "x_f",
            "eta_c", // parameters
            "m_s",
            "d_n",
            "z_r_ext", // inputs
            "N_road",
            "road_seed", // Integer parameters
        ] {
            assert_refused_just_outside_declared_range(&f, name);
        }
    }

    #[test]
    fn duties_outside_their_declared_range_are_clamped_with_a_warning() {
        let f = plant();
        for name in ["duty_inflate", "duty_deflate"] {
            let (min, max) = f.declared_range(name);
            for (v, clamped) in [(just_outside(min, -1.0), min), (1e6, max)] {
                let sink = LogSink::default();
                let c = f.ready("duty", &sink, Some(1.0));
                sink.take();
                assert_eq!(f.set_real(c, &[f.vr(name)], &[v]), WARNING, "{name} = {v}");
                let lines = sink.take();
                assert!(
                    lines
                        .iter()
                        .any(|l| l.message.contains(name) && l.message.contains("clamped")),
                    "{lines:?}"
                );
                assert_eq!(f.get_real(c, &[f.vr(name)]), (OK, vec![clamped]), "{name}");
                f.free(c);
            }
        }
        // A negative current is clamped to min; one just above max is refused.
        let (min, max) = f.declared_range("damper_current");
        let sink = LogSink::default();
        let c = f.ready("current", &sink, Some(1.0));
        sink.take();
        let cur = f.vr("damper_current");
        assert_eq!(f.set_real(c, &[cur], &[-1.0]), WARNING);
        assert_eq!(f.get_real(c, &[cur]), (OK, vec![min]));
        let above = just_outside(max, 1.0);
        assert_call_refused(
            "damper_current",
            &sink,
            &["damper_current", &above.to_string()],
            || f.set_real(c, &[cur], &[above]),
        );
        f.free(c);
    }

    #[test]
    fn out_of_range_reals_are_refused_when_set() {
        let f = plant();
        for (name, value, text) in [
            ("v", 1e6, "'v' = 1000000"),
            ("h_int", 1e-300, "'h_int' = 0.000"),
            ("road_knot_spacing", 1e-300, "'road_knot_spacing' = 0.000"),
        ] {
            let sink = LogSink::default();
            let c = f.instantiate("range", &sink);
            assert_call_refused(name, &sink, &[text, "must lie in"], || {
                f.set_real(c, &[f.vr(name)], &[value])
            });
            f.free(c);
        }
    }

    #[test]
    fn a_step_of_1e6_s_on_road_b_is_refused_without_allocating_the_35_gb_table() {
        let f = plant();
        let sink = LogSink::default();
        // No stop time: the master may step anywhere, and the table grows with the run.
        let c = f.ready("big_h", &sink, None);
        assert_eq!(f.do_step(c, 0.0, 1e-3), OK);
        sink.take();
        let rss = rss_kb();
        assert_call_refused("h = 1e6", &sink, &["h = 1000000 s", "1000000"], || {
            f.do_step(c, 1e-3, 1e6)
        });
        // The 35 GB table would show; 100 MB leaves room for the allocator.
        let grown = rss_kb().saturating_sub(rss);
        assert!(grown < 100_000, "resident memory grew by {grown} kB");
        // The last good state stays readable, and fmi2Reset brings the instance back.
        let (st, z) = f.get_real(c, &[f.vr("z_s")]);
        assert_eq!(st, OK);
        assert!(z[0].is_finite(), "{z:?}");
        // SAFETY: `c` is a live instance of `f`.
        assert_eq!(unsafe { (f.fmi.fmi2Reset)(c) }, OK, "{:?}", sink.take());
        f.free(c);
    }

    #[test]
    fn steps_of_1e300_s_are_refused_on_a_flat_road_without_stop_time_and_on_road_b() {
        let f = plant();
        for road in ["flat", "B"] {
            let sink = LogSink::default();
            let c = f.instantiate("inf_h", &sink);
            assert_eq!(f.set_string(c, "road_class", road), OK);
            assert_eq!(f.initialize(c, None), OK, "{:?}", sink.take());
            sink.take();
            assert_call_refused(road, &sink, &["step size h = 1", "RK4 substeps"], || {
                f.do_step(c, 0.0, 1e300)
            });
            let (st, _) = f.get_real(c, &[f.vr("z_s")]);
            assert_eq!(st, OK, "{road}");
            f.free(c);
        }
    }
}

/// Issue 16's target for the attack class of D1-D3: every sequence that made the plant
/// allocate tens of GB, panic (crash) or loop (hang) is answered with fmi2Error within
/// 1 s, with a log line naming what was refused, and the instance comes back with
/// fmi2Reset. Each value is tried where a host can send it: a fixed parameter both
/// before and in initialization mode, a step size on the road it attacks.
mod attack_class {
    use super::*;
    use std::time::Instant;

    #[derive(Clone, Copy)]
    enum At {
        /// The last value set right after fmi2Instantiate is refused.
        Instantiated,
        /// ... or in initialization mode.
        Init,
        /// fmi2DoStep(h) after one 1 ms step (no stop time unless given) is refused.
        Step { h: f64, stop: Option<f64> },
    }

    type Strings = &'static [(&'static str, &'static str)];
    type Integers = &'static [(&'static str, i32)];
    type Reals = &'static [(&'static str, f64)];

    struct Attack {
        class: &'static str,
        strings: Strings,
        integers: Integers,
        reals: Reals,
        at: At,
        /// Text the log line must hold besides the refused variable and value (or the
        /// step size `h = ... s`).
        needles: &'static [&'static str],
    }

    const fn set(
        class: &'static str,
        integers: Integers,
        reals: Reals,
        at: At,
        needles: &'static [&'static str],
    ) -> Attack {
        Attack {
            class,
            strings: &[],
            integers,
            reals,
            at,
            needles,
        }
    }

    const fn step(
        class: &'static str,
        strings: Strings,
        integers: Integers,
        reals: Reals,
        h: f64,
        needles: &'static [&'static str],
    ) -> Attack {
        Attack {
            strings,
            at: At::Step { h, stop: None },
            ..set(class, integers, reals, At::Init, needles)
        }
    }

    use At::{Init, Instantiated};
    const FLAT: Strings = &[("road_class", "flat")];
    const ROAD_B: Strings = &[("road_class", "B")];
    const ROAD_A: Strings = &[("road_class", "A")];
    const N_ROAD_10K: Integers = &[("N_road", 10_000)];
    /// 300 km/h over road knots 0.1 mm apart: the table ends after a short distance.
    const FINE_H_INT: Reals = &[("h_int", 1e-7)];
    /// The plant's refusal of a step that needs too many internal RK4 steps.
    const RK4: &[&str] = &["RK4 substeps"];
    const FAST_FINE: Reals = &[("v", 300.0), ("road_knot_spacing", 1e-4)];
    const ATTACKS: &[Attack] = &[
        // Crash: tens of GB allocated (an OOM kill) or a panic in the road table.
        set(
            "crash",
            &[("N_road", i32::MAX)],
            &[],
            Instantiated,
            &["[2, 10000]"],
        ),
        set("crash", &[("N_road", i32::MAX)], &[], Init, &["[2, 10000]"]),
        set("crash", &[("N_road", 100_000_000)], &[], Instantiated, &[]),
        set("crash", &[("N_road", 100_000_000)], &[], Init, &[]),
        set("crash", &[], &[("v", 1e6)], Instantiated, &["[0, 300]"]),
        set("crash", &[], &[("v", 1e6)], Init, &["[0, 300]"]),
        set(
            "crash",
            &[],
            &[("road_knot_spacing", 1e-300)],
            Instantiated,
            &[],
        ),
        set("crash", &[], &[("road_knot_spacing", 1e-300)], Init, &[]),
        set(
            "crash",
            &[],
            &[("road_knot_spacing", 5e-324)],
            Instantiated,
            &[],
        ),
        step("crash", ROAD_B, &[], &[], 1e6, &[]),
        step("crash", ROAD_B, &[], &[], 1e300, &[]),
        step("crash", ROAD_B, &[], &[], f64::MAX, &[]),
        step(
            "crash",
            &[("road_class", "H")],
            &[("N_road", 10_000)],
            &[("v", 300.0)],
            1e6,
            &[],
        ),
        // Hang: a tiny internal step, a huge step size, or a long step beyond the road
        // table where every lookup sums 10,000 harmonics.
        set(
            "hang",
            &[],
            &[("h_int", 1e-300)],
            Instantiated,
            &["[0.0000001, 0.01]"],
        ),
        set("hang", &[], &[("h_int", 1e-300)], Init, &[]),
        set("hang", &[], &[("h_int", 5e-324)], Instantiated, &[]),
        set("hang", &[], &[("h_int", 1e-12)], Init, &[]),
        step("hang", FLAT, &[], &[], 1e300, RK4),
        step("hang", FLAT, &[], &[], f64::MAX, RK4),
        step("hang", FLAT, &[], &[], 1e6, RK4),
        step("hang", FLAT, &[], &[], 1e20, RK4),
        step("hang", FLAT, &[], &[], 100.0001, RK4),
        step("hang", FLAT, &[], FINE_H_INT, 1.0, RK4),
        step("hang", ROAD_B, &[], FINE_H_INT, 1.0, RK4),
        step(
            "hang",
            &[("road_class", "flat"), ("valve_mode", "switching")],
            &[],
            &[("T_pwm", 1e-4), ("h_int", 1e-2), ("duty_inflate", 0.5)],
            1000.0,
            RK4,
        ),
        step(
            "hang",
            ROAD_A,
            N_ROAD_10K,
            FAST_FINE,
            100.0,
            &["N_road = 10000"],
        ),
        step(
            "hang",
            ROAD_A,
            N_ROAD_10K,
            FAST_FINE,
            10.0,
            &["N_road = 10000"],
        ),
        step(
            "hang",
            ROAD_A,
            &[("N_road", 5_000)],
            FAST_FINE,
            1.0,
            &["N_road = 5000"],
        ),
    ];

    #[test]
    fn every_attack_is_answered_with_fmi2error_within_a_second() {
        let f = plant();
        let crashes = ATTACKS.iter().filter(|a| a.class == "crash").count();
        let hangs = ATTACKS.len() - crashes;
        // The 13 crashing and 15 hanging sequences of the attack, each cause covered.
        assert!(
            crashes >= 13 && hangs >= 15,
            "{crashes} crash, {hangs} hang"
        );
        for (i, a) in ATTACKS.iter().enumerate() {
            let what = format!("attack {i} ({})", a.class);
            let sink = LogSink::default();
            let c = f.instantiate("attack", &sink);
            assert!(!c.is_null());
            // SAFETY (all calls): `c` is a live instance of `f`; pointers reference
            // locals that outlive each call.
            if matches!(a.at, Init) {
                assert_eq!(
                    unsafe { (f.fmi.fmi2SetupExperiment)(c, 0, 0.0, 0.0, 0, 0.0) },
                    OK
                );
                assert_eq!(unsafe { (f.fmi.fmi2EnterInitializationMode)(c) }, OK);
            }
            for (name, value) in a.strings {
                assert_eq!(
                    f.set_string(c, name, value),
                    OK,
                    "{what}: {:?}",
                    sink.take()
                );
            }
            let n_sets = a.integers.len() + a.reals.len();
            let mut k = 0;
            let mut last = (OK, std::time::Duration::ZERO);
            for (name, value) in a.integers {
                let start = Instant::now();
                let s = f.set_integer(c, name, *value);
                last = (s, start.elapsed());
                k += 1;
                if k < n_sets || matches!(a.at, At::Step { .. }) {
                    assert_eq!(s, OK, "{what}: {name}: {:?}", sink.take());
                }
            }
            for (name, value) in a.reals {
                let start = Instant::now();
                let s = f.set_real(c, &[f.vr(name)], &[*value]);
                last = (s, start.elapsed());
                k += 1;
                if k < n_sets || matches!(a.at, At::Step { .. }) {
                    assert_eq!(s, OK, "{what}: {name}: {:?}", sink.take());
                }
            }
            if let At::Step { h, stop } = a.at {
                assert_eq!(f.initialize(c, stop), OK, "{what}: {:?}", sink.take());
                assert_eq!(f.do_step(c, 0.0, 1e-3), OK, "{what}: {:?}", sink.take());
                sink.take();
                let start = Instant::now();
                let s = f.do_step(c, 1e-3, h);
                last = (s, start.elapsed());
            }
            let mut needles: Vec<String> = a.needles.iter().map(|n| n.to_string()).collect();
            match a.at {
                At::Step { h, .. } => needles.push(format!("h = {h} s")),
                _ => {
                    let (name, value) = match a.reals.last() {
                        Some((name, v)) => (name, v.to_string()),
                        None => {
                            let (name, v) = a.integers.last().unwrap();
                            (name, v.to_string())
                        }
                    };
                    needles.push(name.to_string());
                    needles.push(value);
                }
            }
            let needles: Vec<&str> = needles.iter().map(String::as_str).collect();
            assert_refused(&what, last.0, last.1, &sink, &needles);
            // SAFETY: as above.
            assert_eq!(
                unsafe { (f.fmi.fmi2Reset)(c) },
                OK,
                "{what}: {:?}",
                sink.take()
            );
            f.free(c);
        }
        println!("{crashes} crashing and {hangs} hanging sequences: fmi2Error within 1 s");
    }
}
