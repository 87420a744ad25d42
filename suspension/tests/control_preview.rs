//! The preview of the reference (`ref_lead`, `pi_ref_lead`, `hmpc_ref_lead`,
//! docs/control.md section 4d) on the matched model of tests/control_common: the reported
//! reference stays the reference, the law tracks it `L` s ahead, and each law reads only
//! its own lead.
mod control_common;
use control_common::*;
use suspension::control::{Controller, ControllerParams, Law};

const H: f64 = 1e-3;

/// (x_d, the body height) every step of a 6 s run with a +30 mm setpoint step at 0.5 s.
fn run(p: ControllerParams) -> Vec<(f64, f64)> {
    let mut c = Controller::new(p.clone(), None).unwrap();
    let mut plant = MatchedPlant::at_rest(&p, 300.0);
    let mut out = Vec::new();
    for k in 0..6000 {
        let setpoint = if k as f64 * H >= 0.5 { 0.03 } else { 0.0 };
        c.step(&plant.sample(setpoint, false), H)
            .expect("controller step");
        let o = *c.outputs();
        out.push((o.x_d, plant.x[0]));
        plant.advance(&o, Actuator::Duties, H, 4);
    }
    out
}

fn params(law: Law, lead: [f64; 3]) -> ControllerParams {
    ControllerParams {
        law,
        ref_lead: lead[0],
        pi_ref_lead: lead[1],
        hmpc_ref_lead: lead[2],
        ..ControllerParams::default()
    }
}

#[test]
fn the_reported_reference_is_the_same_and_the_body_runs_ahead_of_it() {
    for (law, slot) in [(Law::Adaptive, 0), (Law::Pi, 1), (Law::Hmpc, 2)] {
        let mut lead = [0.0; 3];
        let off = run(params(law, lead));
        lead[slot] = 0.05;
        let on = run(params(law, lead));
        // The first step's reference is the filter at rest: the same bits with or without.
        assert_eq!(on[0].0, off[0].0, "{law:?}");
        // While the reference rises (0.5-2.5 s) it is the same signal, and the body is
        // higher with the preview (it follows a reference 50 ms later in the rise).
        let rise = 500..2500;
        let x_d_gap = rise
            .clone()
            .map(|k| (on[k].0 - off[k].0).abs())
            .fold(0.0, f64::max);
        let mean = |v: &[(f64, f64)]| rise.clone().map(|k| v[k].1).sum::<f64>() / 2000.0;
        println!(
            "{law:?}: largest x_d difference {x_d_gap:e} m; mean height in the rise {:.3} mm off, {:.3} mm with 50 ms",
            mean(&off) * 1e3,
            mean(&on) * 1e3
        );
        assert!(
            x_d_gap < 1e-12,
            "{law:?}: the reported x_d moved by {x_d_gap}"
        );
        assert!(mean(&on) > mean(&off), "{law:?}: the preview did not lead");
    }
}

#[test]
fn each_law_reads_only_its_own_lead() {
    // The adaptive law's lead does not reach pi or hmpc (no fallback, unlike the band),
    // and a baseline's lead does not reach the adaptive law.
    for (law, foreign) in [
        (Law::Pi, [0.05, 0.0, 0.05]),
        (Law::Hmpc, [0.05, 0.05, 0.0]),
        (Law::Adaptive, [0.0, 0.05, 0.05]),
    ] {
        let off = run(params(law, [0.0; 3]));
        let other = run(params(law, foreign));
        assert_eq!(off, other, "{law:?} read another law's lead");
    }
}

#[test]
fn a_bad_lead_is_refused_by_name() {
    for name in ["ref_lead", "pi_ref_lead", "hmpc_ref_lead"] {
        let mut p = ControllerParams::default();
        let v = -0.01;
        match name {
            "ref_lead" => p.ref_lead = v,
            "pi_ref_lead" => p.pi_ref_lead = v,
            _ => p.hmpc_ref_lead = v,
        }
        let e = Controller::new(p, None).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains("-0.01"), "{e}");
    }
}
