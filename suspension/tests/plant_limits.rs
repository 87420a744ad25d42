//! Issue 16, the plant's side: values that made it allocate tens of GB (D1), loop for
//! ever (D2) or panic (D3) are refused with an error naming the variable, the value and
//! the allowed range, before any work; and no number a step is given makes it panic.

mod limits_common;
use limits_common::{assert_ranges_hold, awkward, awkward_step, spoil_one};
use suspension::plant::{
    check_input, check_integer_parameter, check_real_parameter, Plant, PlantError, PlantInputs,
    PlantParams, Road, RoadClass, ValveMode,
};
use suspension::ranges::{
    plant_range, MAX_ROAD_GROWTH_TERMS, MAX_ROAD_KNOTS, MAX_ROAD_TABLE_TERMS,
    MAX_SUBSTEPS_PER_STEP, PLANT_RANGES,
};

fn started(params: PlantParams, stop: Option<f64>) -> Plant {
    let mut p = Plant::new(params, &PlantInputs::default(), 0.0, stop).unwrap();
    for k in 0..5u64 {
        p.step(k as f64 * 1e-3, 1e-3, &PlantInputs::default())
            .unwrap();
    }
    p
}

fn flat() -> PlantParams {
    PlantParams {
        road_class: RoadClass::Flat,
        ..PlantParams::default()
    }
}

/// The message names the variable, the value and the range `[min, max]`.
fn assert_names(msg: &str, name: &str, value: &str, range: &str) {
    assert!(
        msg.contains(name) && msg.contains(value) && msg.contains(range),
        "expected {name}, {value} and {range} in: {msg}"
    );
}

/// The error of building a 20 s plant with `params`, which must be refused.
fn refused_at_build(params: PlantParams) -> String {
    Plant::new(params, &PlantInputs::default(), 0.0, Some(20.0))
        .unwrap_err()
        .to_string()
}

#[test]
fn d1_huge_n_road_and_speed_are_refused_before_any_allocation() {
    for n in [2_147_483_647i64, 100_000_000, 10_001] {
        let msg = check_integer_parameter("N_road", n)
            .unwrap_err()
            .to_string();
        assert_names(&msg, "N_road", &n.to_string(), "[2, 10000]");
        let params = PlantParams {
            n_road: n as u32,
            ..PlantParams::default()
        };
        let msg = refused_at_build(params);
        assert_names(&msg, "N_road", &n.to_string(), "[2, 10000]");
    }
    check_integer_parameter("N_road", 10_000).unwrap();
    for v in [1e6, 300.0001, -1.0] {
        let msg = check_real_parameter("v", v).unwrap_err().to_string();
        assert_names(&msg, "parameter v", &v.to_string(), "[0, 300] km/h");
        let params = PlantParams {
            speed_kmh: v,
            ..PlantParams::default()
        };
        let msg = refused_at_build(params);
        assert_names(&msg, "parameter v", &v.to_string(), "[0, 300] km/h");
    }
    check_real_parameter("v", 300.0).unwrap();
}

#[test]
fn d1_a_step_of_1e6_s_on_road_b_is_refused_without_growing_the_road_table() {
    // Without the bound this step extends the table to 11,111 km: 2.2e9 knots, 35 GB.
    let mut p = started(PlantParams::default(), None);
    let knots = p.road().knot_count();
    let state = p.state();
    let err = p.step(p.time(), 1e6, &PlantInputs::default()).unwrap_err();
    assert!(matches!(err, PlantError::StepTooLong { .. }), "{err}");
    let msg = err.to_string();
    assert_names(
        &msg,
        "step size h",
        "1000000",
        &MAX_SUBSTEPS_PER_STEP.to_string(),
    );
    assert!(msg.contains("h_int = 0.0001"), "{msg}");
    assert_eq!(
        p.road().knot_count(),
        knots,
        "the table grew for a refused step"
    );
    assert_eq!(p.state(), state);
    // The plant goes on.
    p.step(p.time(), 1e-3, &PlantInputs::default()).unwrap();
}

#[test]
fn d2_a_tiny_internal_step_is_refused_when_set() {
    for h_int in [1e-300, 9.9e-8, 0.011, f64::MIN_POSITIVE] {
        let msg = check_real_parameter("h_int", h_int)
            .unwrap_err()
            .to_string();
        assert_names(&msg, "h_int", &h_int.to_string(), "[0.0000001, 0.01] s");
        let mut p = started(flat(), None);
        let msg = p.set_h_int(h_int).unwrap_err().to_string();
        assert_names(&msg, "h_int", &h_int.to_string(), "[0.0000001, 0.01] s");
        assert_eq!(p.h_int_effective(), 1e-4, "a refused h_int was kept");
    }
    check_real_parameter("h_int", 1e-7).unwrap();
    check_real_parameter("h_int", 1e-2).unwrap();
}

#[test]
fn d2_the_substeps_of_one_step_are_bounded() {
    let mut p = started(flat(), None);
    let t = p.time();
    for h in [1e300, f64::MAX, 1e6, 100.0001] {
        let err = p.step(t, h, &PlantInputs::default()).unwrap_err();
        assert!(
            matches!(err, PlantError::StepTooLong { .. }),
            "h = {h}: {err}"
        );
        assert!(err.to_string().contains(&format!("h = {h} s")), "{err}");
    }
    // Just inside the bound is a step like any other: 1000 s at h_int = 1e-2 is
    // 100,000 substeps (a tenth of the bound, so this test stays fast).
    let mut q = started(flat(), None);
    q.set_h_int(1e-2).unwrap();
    q.step(q.time(), 1000.0, &PlantInputs::default()).unwrap();
    assert!((q.time() - 1000.005).abs() < 1e-9, "{}", q.time());
    // The exact count at the bound: 1e6 substeps pass the check, one more does not.
    let mut r = started(flat(), None);
    r.set_h_int(1e-2).unwrap();
    let at_bound = MAX_SUBSTEPS_PER_STEP as f64 * 1e-2;
    let err = r
        .step(r.time(), at_bound * (1.0 + 1e-6), &PlantInputs::default())
        .unwrap_err();
    assert!(matches!(err, PlantError::StepTooLong { .. }), "{err}");
    assert_eq!(
        r.substep_times(r.time(), at_bound, &PlantInputs::default())
            .unwrap()
            .len() as u64,
        MAX_SUBSTEPS_PER_STEP + 1
    );
}

#[test]
fn d2_a_long_step_beyond_the_road_tables_reach_is_refused_before_any_work() {
    // N_road at its maximum: the table's budget holds 13,421 knots (1.34 m at 0.1 mm);
    // beyond, every lookup sums 10,000 harmonics. A 100 s step is 1e6 substeps (within
    // MAX_SUBSTEPS_PER_STEP) and took about 2,000 s of CPU.
    let params = PlantParams {
        road_class: RoadClass::A,
        n_road: 10_000,
        speed_kmh: 300.0,
        road_knot_spacing: 1e-4,
        ..PlantParams::default()
    };
    let mut p = Plant::new(params, &PlantInputs::default(), 0.0, None).unwrap();
    let reach = p.road().reach();
    assert_eq!(p.road().knot_capacity(), MAX_ROAD_TABLE_TERMS / 10_000);
    assert!((reach - 13420.0 * 1e-4).abs() < 1e-12, "{reach}");
    let u = PlantInputs::default();
    let start = std::time::Instant::now();
    let err = p.step(0.0, 100.0, &u).unwrap_err();
    assert!(start.elapsed().as_secs_f64() < 1.0, "{:?}", start.elapsed());
    let PlantError::RoadSumTooLong { beyond, terms, .. } = err else {
        panic!("{err}");
    };
    // 1e6 substeps, all but the first 1.34 m of 8,333 m beyond the reach.
    let expected = 1e6 * (8333.333333333334 - reach) / 8333.333333333334 * 1e4;
    assert!(
        (terms - expected).abs() < 1e-6 * expected,
        "{terms} vs {expected}"
    );
    assert!(
        (beyond - (8333.333333333334 - reach)).abs() < 1e-6,
        "{beyond}"
    );
    let msg = err.to_string();
    for needle in ["h = 100 s", "N_road = 10000", "road_knot_spacing"] {
        assert!(msg.contains(needle), "{needle} in {msg}");
    }
    assert_eq!(
        p.road().knot_count(),
        0,
        "refused before the table was built"
    );
    assert_eq!(p.time(), 0.0);
    // Short steps go on past the reach with the exact road: 10 ms is 100 substeps x
    // 10,000 terms, a thirtieth of the budget.
    for k in 0..3 {
        p.step(k as f64 * 1e-2, 1e-2, &u).unwrap();
    }
    assert!(83.3 * p.time() > reach, "{}", p.time());
    // From beyond the reach, the budget exactly: 3,355 substeps (2^25 / 10,000 =
    // 3,355.4) pass the check, 3,356 do not.
    let t = p.time();
    let within = p.clone().step(t, 3355e-4, &u);
    assert!(
        !matches!(within, Err(PlantError::RoadSumTooLong { .. })),
        "{within:?}"
    );
    let over = p.clone().step(t, 3356e-4, &u).unwrap_err();
    assert!(matches!(over, PlantError::RoadSumTooLong { .. }), "{over}");
    // The flat road and a road within its table never count.
    let mut q = started(flat(), None);
    q.set_h_int(1e-2).unwrap();
    q.step(q.time(), 1000.0, &u).unwrap();
}

#[test]
fn d2_pwm_edges_of_a_long_switching_step_are_bounded_before_they_are_listed() {
    let params = PlantParams {
        valve_mode: ValveMode::Switching,
        t_pwm: 1e-4,
        ..flat()
    };
    let mut p = started(params, None);
    let inputs = PlantInputs {
        duty_inflate: 0.5,
        ..PlantInputs::default()
    };
    // 60 s at h_int = 1e-2 would be 6000 substeps, but 6e5 PWM periods of 3 edges each.
    p.set_h_int(1e-2).unwrap();
    let err = p.step(p.time(), 60.0, &inputs).unwrap_err();
    assert!(matches!(err, PlantError::StepTooLong { .. }), "{err}");
    assert!(p.substep_times(p.time(), 60.0, &inputs).is_err());
    // Without an active duty there are no edges and the same step is fine.
    p.step(p.time(), 60.0, &PlantInputs::default()).unwrap();
}

#[test]
fn d3_huge_steps_on_road_b_and_a_tiny_knot_spacing_are_checked_errors() {
    let mut p = started(PlantParams::default(), Some(1.0));
    for h in [1e300, f64::MAX] {
        let err = p.step(p.time(), h, &PlantInputs::default()).unwrap_err();
        assert!(matches!(err, PlantError::StepTooLong { .. }), "{err}");
    }
    for dx in [1e-300, 9e-5, 0.2] {
        let msg = check_real_parameter("road_knot_spacing", dx)
            .unwrap_err()
            .to_string();
        assert_names(
            &msg,
            "road_knot_spacing",
            &dx.to_string(),
            "[0.0001, 0.1] m",
        );
        let params = PlantParams {
            road_knot_spacing: dx,
            ..PlantParams::default()
        };
        assert!(Plant::new(params, &PlantInputs::default(), 0.0, Some(20.0)).is_err());
    }
}

#[test]
fn d3_the_road_table_never_indexes_past_its_end() {
    let mut road = Road::new(&PlantParams::default());
    road.ensure_covered(1.0);
    let n = road.knot_count();
    for x in [
        1e300,
        f64::MAX,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        -1.0,
        road.covered(),
        road.covered() * (1.0 + 1e-15),
        (n as f64 - 1.0) * 0.005,
    ] {
        let (z, dz) = road.eval(x);
        // Beyond the table: the exact sum (NaN for a non-finite distance).
        if x.is_finite() && x >= road.covered() {
            let (ze, dze) = road.exact(x);
            assert_eq!(
                (z.to_bits(), dz.to_bits()),
                (ze.to_bits(), dze.to_bits()),
                "x = {x}"
            );
        }
    }
    // A NaN distance builds nothing; an absurd one stops at the capacity (no 35 GB
    // table). Two harmonics keep building the full table cheap.
    let mut r = road.clone();
    r.ensure_covered(f64::NAN);
    assert_eq!(r.knot_count(), n);
    let mut r = Road::new(&PlantParams {
        n_road: 2,
        ..PlantParams::default()
    });
    for x in [1e300, f64::INFINITY, f64::MAX] {
        r.ensure_covered(x);
        assert_eq!(r.knot_count(), MAX_ROAD_KNOTS, "x = {x}");
    }
    assert_eq!(road.knot_capacity(), MAX_ROAD_TABLE_TERMS / 200);
    assert!(road.knot_capacity() <= MAX_ROAD_KNOTS);
    assert_eq!(r.knot_capacity(), MAX_ROAD_KNOTS);
}

#[test]
fn a_run_longer_than_the_table_goes_on_with_the_exact_road_and_says_so() {
    // Two harmonics keep the full table cheap to build: 2^22 knots at 0.1 mm cover
    // 419 m, less than the 833 m of 10 s at 300 km/h.
    let params = PlantParams {
        speed_kmh: 300.0,
        n_road: 2,
        road_knot_spacing: 1e-4,
        ..PlantParams::default()
    };
    let p = Plant::new(params, &PlantInputs::default(), 0.0, Some(10.0)).unwrap();
    assert!(
        p.notices().iter().any(|n| n.contains("road table covers")),
        "{:?}",
        p.notices()
    );
    // Planned in full, built as the steps reach it (here: by hand, to the end).
    assert_eq!(p.road().planned_count(), MAX_ROAD_KNOTS);
    assert_eq!(p.road().knot_count(), 0);
    let mut road = p.road().clone();
    road.ensure_covered(833.4);
    assert_eq!(road.knot_count(), MAX_ROAD_KNOTS);
    let x = road.covered() + 1.0;
    assert_eq!(road.eval(x), road.exact(x));
    // Inside the table: the interpolated profile, within 1e-9 m of the exact one.
    let x = 0.5 * road.covered() + 3e-5;
    let (z, _) = road.eval(x);
    assert_ne!(z, road.exact(x).0);
    assert!((z - road.exact(x).0).abs() < 1e-9);
}

#[test]
fn one_extension_of_the_road_table_builds_a_bounded_stretch_ahead() {
    // Geometric growth alone would build half the table again in one call (30,000 knots,
    // 6e6 cosines here); the lookahead caps what one call builds beyond its need.
    let mut road = Road::new(&PlantParams::default());
    road.plan(3000.0);
    road.ensure_covered(300.0);
    let before = road.knot_count();
    assert!(before >= 60_000, "{before}");
    let x = road.covered() + 0.01;
    road.ensure_covered(x);
    let needed = (x / 0.005).ceil() as usize + 2;
    let lookahead = MAX_ROAD_GROWTH_TERMS / road.harmonics();
    assert!(road.knot_count() >= needed);
    assert!(
        road.knot_count() <= needed.max(before + lookahead),
        "{before} -> {} (need {needed}, lookahead {lookahead})",
        road.knot_count()
    );
    assert!(road.knot_count() < before * 3 / 2);
    // The table extended in bounded pieces holds the knots of one built at once.
    let mut once = Road::new(&PlantParams::default());
    once.build_knots(road.knot_count());
    for x in [0.0, 150.0012, 299.9993, road.covered() - 0.0021] {
        assert_eq!(road.eval(x), once.eval(x), "x = {x}");
    }
}

#[test]
fn a_step_below_the_time_resolution_is_refused() {
    let mut p = Plant::new(flat(), &PlantInputs::default(), 1e20, None).unwrap();
    let err = p.step(1e20, 1e-3, &PlantInputs::default()).unwrap_err();
    assert!(
        matches!(err, PlantError::StepBelowResolution { .. }),
        "{err}"
    );
    assert!(err.to_string().contains("0.001"), "{err}");
}

#[test]
fn inputs_out_of_range_are_refused_or_clamped_as_the_table_says() {
    for (name, value, range) in [
        ("m_s", 1e6, "[1, 5000] kg"),
        ("m_s", 0.5, "[1, 5000] kg"),
        ("d_n", -1e300, "[-1000, 1000] bar/s"),
        ("z_r_ext", 11.0, "[-10, 10] m"),
        ("damper_current", 1e9, "[0, 20] A"),
    ] {
        let msg = check_input(name, value).unwrap_err().to_string();
        assert_names(&msg, name, &value.to_string(), range);
    }
    let (v, warning) = check_input("damper_current", -3.0).unwrap();
    assert_eq!(v, 0.0);
    assert!(warning.unwrap().contains("-3"));
    let (v, warning) = check_input("duty_deflate", 1e300).unwrap();
    assert_eq!(v, 1.0);
    assert!(warning.unwrap().contains("clamped to 1"));
}

#[test]
fn every_plant_parameter_and_input_has_a_range_holding_its_default() {
    let d = PlantParams::default();
    assert_ranges_hold(d.real_fields(), plant_range);
    assert_ranges_hold(
        [
            ("N_road", d.n_road as f64),
            ("road_seed", d.road_seed as f64),
        ],
        plant_range,
    );
    let i = PlantInputs::default();
    assert_ranges_hold(
        [
            ("m_s", i.m_s),
            ("duty_inflate", i.duty_inflate),
            ("duty_deflate", i.duty_deflate),
            ("damper_current", i.damper_current),
            ("d_n", i.d_n),
            ("z_r_ext", i.z_r_ext),
        ],
        plant_range,
    );
    // 48 Real parameters, 2 Integer ones, 6 inputs: nothing else in the table.
    assert_eq!(PLANT_RANGES.len(), 48 + 2 + 6);
}

#[test]
fn a_saved_state_with_an_absurd_road_table_is_refused_without_building_it() {
    let p = started(PlantParams::default(), Some(1.0));
    let mut v = serde_json::to_value(&p).unwrap();
    v["road_knots"] = serde_json::json!(1u64 << 40);
    let err = serde_json::from_value::<Plant>(v).unwrap_err().to_string();
    assert!(
        err.contains("road table") && err.contains("1099511627776"),
        "{err}"
    );
    let mut v = serde_json::to_value(&p).unwrap();
    v["time"] = serde_json::json!(-1.0);
    let err = serde_json::from_value::<Plant>(v).unwrap_err().to_string();
    assert!(err.contains("time -1"), "{err}");
    let mut v = serde_json::to_value(&p).unwrap();
    v["derived"]["h_int"] = serde_json::json!(1e-300);
    let err = serde_json::from_value::<Plant>(v).unwrap_err().to_string();
    assert!(err.contains("derived"), "{err}");
    // The unmodified state comes back.
    let back: Plant = serde_json::from_value(serde_json::to_value(&p).unwrap()).unwrap();
    assert_eq!(back.state(), p.state());
}

#[test]
fn no_number_a_step_is_given_makes_the_plant_panic() {
    let bases = [
        PlantParams::default(),
        flat(),
        PlantParams {
            valve_mode: ValveMode::Switching,
            ..PlantParams::default()
        },
    ];
    let mut k = 0u64;
    for base in bases {
        let mut p = started(base, Some(1.0));
        for _ in 0..400 {
            k += 1;
            let mut i = PlantInputs::default();
            spoil_one(
                [
                    &mut i.m_s,
                    &mut i.duty_inflate,
                    &mut i.duty_deflate,
                    &mut i.damper_current,
                    &mut i.d_n,
                    &mut i.z_r_ext,
                ],
                k,
            );
            let h = awkward_step(k);
            let t = if k.is_multiple_of(11) {
                awkward(k + 2)
            } else {
                p.time()
            };
            let before = p.state();
            if p.step(t, h, &i).is_err() {
                assert_eq!(p.state(), before, "a failed step changed the state");
            }
        }
    }
}
