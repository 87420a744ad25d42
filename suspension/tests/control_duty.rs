//! u -> duty conversion (controller.md section 6) and anti-windup.
use suspension::control::{Controller, ControllerInputs, ControllerParams};
use suspension::gas::Gas;

#[test]
fn zero_u_closes_both_valves() {
    let v = ControllerParams::default().valve_model();
    for x3 in [1.5, 5.1, 9.0] {
        let d = v.duties(0.0, 0.02, x3, 293.15);
        assert_eq!((d.inflate, d.deflate, d.saturated), (0.0, 0.0, false));
    }
}

#[test]
fn duties_match_the_hand_formula_below_saturation() {
    let p = ControllerParams::default();
    let v = p.valve_model();
    let gas = Gas::default();
    let (x1, x3) = (0.03, 5.4);
    let vol = 0.0072 * (0.2047 + x1);
    // Choked flow (16 bar -> 5.4 bar and 5.4 -> 1.0133 bar), by hand.
    let choked = |p_up: f64, t_up: f64| {
        0.08 * 1e-5 * p_up * (1.4 / (287.1 * t_up)).sqrt() * (2.0f64 / 2.4).powf(2.4 / 0.8)
    };
    let u = 0.5;
    let d = v.duties(u, x1, x3, 293.15);
    let mdot_des = 1e5 * vol * u / (gas.gamma * gas.r * 293.15);
    assert!((d.inflate - mdot_des / choked(16e5, 293.15)).abs() < 1e-12);
    assert_eq!(d.deflate, 0.0);
    let u = -0.3;
    let d = v.duties(u, x1, x3, 293.15);
    let mdot_des = 1e5 * vol * u / (gas.gamma * gas.r * 293.15);
    assert!((d.deflate - (-mdot_des) / choked(5.4e5, 293.15)).abs() < 1e-12);
    assert_eq!(d.inflate, 0.0);
    // The inverse: the duties give back u.
    assert!((v.pressure_rate(d.inflate, d.deflate, x1, x3, 293.15) - u).abs() < 1e-12);
}

#[test]
fn duties_in_range_and_never_both_open_over_a_wild_run() {
    let mut c = Controller::new(ControllerParams::default(), None).unwrap();
    let (mut saw_in, mut saw_out, mut saw_sat) = (false, false, false);
    for k in 0..6000 {
        let t = k as f64 * 1e-3;
        let i = ControllerInputs {
            x1: 0.04 * (1.3 * t).sin(),
            x2: 0.3 * (11.0 * t).cos(),
            x3: 5.2 + 0.4 * (2.0 * t).sin(),
            height_setpoint: if (k / 1000) % 2 == 0 { 0.06 } else { -0.02 },
            ..ControllerInputs::default()
        };
        c.step(&i, 1e-3).unwrap();
        let o = c.outputs();
        assert!((0.0..=1.0).contains(&o.duty_inflate) && (0.0..=1.0).contains(&o.duty_deflate));
        assert!(
            o.duty_inflate == 0.0 || o.duty_deflate == 0.0,
            "both open at step {k}"
        );
        if o.u == 0.0 {
            assert_eq!((o.duty_inflate, o.duty_deflate), (0.0, 0.0));
        }
        saw_in |= o.duty_inflate > 0.0;
        saw_out |= o.duty_deflate > 0.0;
        saw_sat |= o.duty_saturated;
    }
    assert!(
        saw_in && saw_out && saw_sat,
        "run exercised both valves and saturation"
    );
}

/// A body stuck 40 mm below the setpoint: the law saturates the inflating valve.
fn saturated_run(anti_windup: bool) -> Vec<(bool, f64)> {
    let p = ControllerParams {
        anti_windup,
        reference_mode: suspension::control::ReferenceMode::Direct,
        ..ControllerParams::default()
    };
    let mut c = Controller::new(p, None).unwrap();
    (0..300)
        .map(|_| {
            let i = ControllerInputs {
                x1: 0.0,
                x2: 0.0,
                x3: 5.4,
                x_d: 0.04,
                ..ControllerInputs::default()
            };
            c.step(&i, 1e-3).unwrap();
            (c.outputs().duty_saturated, c.outputs().e_n)
        })
        .collect()
}

#[test]
fn anti_windup_freezes_e_n_while_saturated() {
    let on = saturated_run(true);
    assert!(on.iter().all(|s| s.0), "saturated throughout");
    assert!(
        on.iter().all(|s| s.1 == 0.0),
        "e_n frozen at its start value"
    );
    let off = saturated_run(false);
    // Without anti-windup e_n integrates e1 = -0.04 m: -0.04 * 1e-3 per step.
    let last = off.last().unwrap().1;
    assert!(
        (last - (-0.04 * 1e-3 * 300.0)).abs() < 1e-12,
        "e_n = {last}"
    );
}

/// `duties` written out from `Orifice::mass_flow` (the law itself, every branch), as the
/// controller computed it before the orifice constants were kept.
fn duties_by_the_orifice_law(
    v: &suspension::control::duty::ValveModel,
    u: f64,
    x1: f64,
    x3: f64,
    t_air: f64,
) -> (f64, f64, bool, f64) {
    let vol = v.volume(x1);
    let rt = v.gas.gamma * v.gas.r;
    let clip = |demand: f64, open: f64| {
        if open <= 0.0 {
            (1.0, true)
        } else if demand / open >= 1.0 {
            (1.0, demand / open > 1.0)
        } else {
            (demand / open, false)
        }
    };
    if u > 0.0 {
        let mdot = v.s_p * vol * u / (rt * v.t_supply);
        let open = v
            .orifice
            .mass_flow(&v.gas, v.p_reservoir * v.s_p, v.t_supply, x3 * v.s_p);
        let (d, s) = clip(mdot, open);
        (d, 0.0, s, mdot)
    } else if u < 0.0 {
        let mdot = v.s_p * vol * u / (rt * t_air);
        let open = v
            .orifice
            .mass_flow(&v.gas, x3 * v.s_p, t_air, v.p_atm * v.s_p);
        let (d, s) = clip(-mdot, open);
        (0.0, d, s, mdot)
    } else {
        (0.0, 0.0, false, 0.0)
    }
}

#[test]
fn kept_orifice_constants_give_the_orifice_law_bit_for_bit() {
    let v = ControllerParams::default().valve_model();
    // One set of constants over the whole run, as the controller keeps it: pressures
    // through the choked, unchoked and near-equal (linear blend) ranges of both valves
    // (the reservoir is at 16 bar, the atmosphere at 1.0133), the spring temperature
    // changing now and then.
    let mut k = v.open_flow_constants();
    let mut branches = [0usize; 3];
    for i in 0..4000 {
        let x3 = match i % 4 {
            0 => 1.0 + 17.0 * (i as f64 / 4000.0),
            1 => 16.0 * (1.0 - 1e-4 * (i % 13) as f64),
            2 => 1.0133 * (1.0 + 1e-4 * (i % 13) as f64),
            _ => 0.5 + 40.0 * (i as f64 / 4000.0),
        };
        let t_air = [293.15, 250.0, 340.5][(i / 100) % 3];
        let u = [0.7, -0.4, 1e-3, -25.0, 0.0][i % 5];
        let x1 = 0.05 * ((i % 7) as f64 - 3.0) / 3.0;
        let got = v.duties_with(&mut k, u, x1, x3, t_air);
        let want = duties_by_the_orifice_law(&v, u, x1, x3, t_air);
        assert_eq!(
            (
                got.inflate.to_bits(),
                got.deflate.to_bits(),
                got.saturated,
                got.mdot_des.to_bits()
            ),
            (want.0.to_bits(), want.1.to_bits(), want.2, want.3.to_bits()),
            "u {u}, x1 {x1}, x3 {x3}, t_air {t_air}"
        );
        let plain = v.duties(u, x1, x3, t_air);
        assert_eq!(plain, got);
        // Which branch of the law the upstream/downstream ratio took.
        let r = if u > 0.0 { x3 / 16.0 } else { 1.0133 / x3 };
        if u != 0.0 && r < 1.0 {
            branches[if r <= v.gas.critical_ratio() {
                0
            } else if r <= v.orifice.r_lam {
                1
            } else {
                2
            }] += 1;
        }
    }
    assert!(branches.iter().all(|&n| n > 20), "{branches:?}");
}
