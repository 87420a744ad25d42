//! Robust-estimation switches off (issue 13): the law is the paper's, bit for bit. The
//! fingerprints below were recorded by running this same file against the controller
//! before the switches existed (commit a4ca4a9, `suspension/src/control/adaptive.rs` as
//! shipped then), so they come from the unmodified code path, not from the code under
//! test. Every output bit of every step enters the fingerprint.
mod control_common;
use control_common::*;
use suspension::control::{
    AccelSource, Controller, ControllerInputs, ControllerParams, FilterScope,
};
use suspension::rbf::RbfNetwork;

const H: f64 = 1e-3;

/// FNV-1a over the bits of a sequence of f64.
struct Fnv(u64);
impl Fnv {
    fn add(&mut self, v: f64) {
        for b in v.to_bits().to_le_bytes() {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x100_0000_01b3);
        }
    }
}

/// A force the tanh model lacks (so the network and the estimators have work to do).
fn unmodelled(x1: f64, x2: f64) -> f64 {
    40.0 * (x2 / 0.02).tanh() + 900.0 * x1
}

/// Runs 4 s of a 50 mm setpoint step at 0.5 s on the matched plant, mass 330 kg, estimate
/// started at 300 kg, delay compensator on, a network with non-zero weights adapting.
fn fingerprint(p: ControllerParams, with_network: bool) -> (u64, f64, f64) {
    let mut plant = MatchedPlant::at_rest(&p, 330.0);
    plant.extra_force = unmodelled;
    let network = with_network.then(|| {
        let mut n = RbfNetwork::default_grid();
        for (j, w) in n.weights_mut().iter_mut().enumerate() {
            *w = 20.0 * (j as f64 * 0.7).sin();
        }
        n
    });
    let mut c = Controller::new(p, network).unwrap();
    let mut f = Fnv(0xcbf2_9ce4_8422_2325);
    for k in 0..4000 {
        let t = k as f64 * H;
        let i = ControllerInputs {
            x1: plant.x[0],
            x2: plant.x[1],
            x3: plant.x[2],
            height_setpoint: if t >= 0.5 { 0.05 } else { 0.0 },
            ..ControllerInputs::default()
        };
        c.step(&i, H).unwrap();
        let o = *c.outputs();
        for v in [
            o.duty_inflate,
            o.duty_deflate,
            o.u,
            o.x_d,
            o.x_d_dddot,
            o.e1,
            o.e2,
            o.e3,
            o.m_s_hat,
            o.f_delta_hat,
            o.z_a,
            o.e_n,
            o.f_damper_model,
            o.mdot_des,
        ] {
            f.add(v);
        }
        plant.advance(&o, Actuator::Duties, H, 4);
    }
    let o = *c.outputs();
    println!(
        "fingerprint {:#018x}, final m_s_hat {:?} kg, final x1 {:?} m",
        f.0, o.m_s_hat, plant.x[0]
    );
    (f.0, o.m_s_hat, plant.x[0])
}

fn base() -> ControllerParams {
    ControllerParams {
        tau_k: 0.03,
        static_balance_start: false,
        m_s_hat0: 300.0,
        ..ControllerParams::default()
    }
}

#[test]
fn defaults_with_network_reproduce_the_paper_law() {
    let got = fingerprint(base(), true);
    assert_eq!(got, RECORDED_NETWORK);
}

#[test]
fn defaults_without_network_reproduce_the_paper_law() {
    let got = fingerprint(base(), false);
    assert_eq!(got, RECORDED_PLAIN);
}

#[test]
fn todays_measurement_filter_reproduces_the_old_one() {
    let p = ControllerParams {
        meas_filter_hz: 1.0,
        ..base()
    };
    let got = fingerprint(p, true);
    assert_eq!(got, RECORDED_FILTERED);
}

#[test]
fn options_of_switched_off_additions_change_nothing() {
    // Settings that only matter once their switch is on: the filter scope without a
    // filter, the prediction error's source and filter without pe_rate, e-modification
    // without a leakage rate.
    let p = ControllerParams {
        meas_filter_scope: FilterScope::Feedback,
        pe_accel: AccelSource::RateDerivative,
        pe_filter_hz: 7.0,
        leak_e_mod: true,
        ..base()
    };
    assert_eq!(fingerprint(p, true), RECORDED_NETWORK);
}

// Recorded from the unmodified controller (see the file's header).
const RECORDED_NETWORK: (u64, f64, f64) =
    (0xa233e2335f2fb1f0, 336.2705728194297, 0.05379442477001884);
const RECORDED_PLAIN: (u64, f64, f64) = (0x2de9f0573db500d1, 336.115180099891, 0.05330411961053535);
const RECORDED_FILTERED: (u64, f64, f64) =
    (0xcb4c6f71447f0469, 331.3278603145896, 0.046596166843728484);

#[test]
fn roughness_schedule_pinned_smooth_is_the_paper_law_bit_for_bit() {
    // Roughness far below sched_r_lo: the blend is 0, so the feedback reads the raw
    // signals with k1..k3 although the filter runs (scope feedback): the paper's law.
    let p = ControllerParams {
        meas_filter_hz: 1.0,
        meas_filter_scope: FilterScope::Feedback,
        sched_r_lo: 9.0,
        sched_r_hi: 10.0,
        k1_rough: 3.0,
        k2_rough: 20.0,
        k3_rough: 30.0,
        ..base()
    };
    assert_eq!(fingerprint(p, true), RECORDED_NETWORK);
}

#[test]
fn roughness_schedule_pinned_rough_is_the_filtered_law_with_the_rough_gains() {
    let filtered = ControllerParams {
        meas_filter_hz: 1.0,
        meas_filter_scope: FilterScope::Feedback,
        k1: 1.5,
        k2: 8.0,
        k3: 12.0,
        ..base()
    };
    // Any roughness above 1e-12 m/s: blend 1 from the second step on (the estimate starts
    // at 0), with the smooth-road gains far from the rough ones.
    let scheduled = ControllerParams {
        sched_r_lo: 0.0,
        sched_r_hi: 1e-12,
        k1: 0.5,
        k2: 40.0,
        k3: 3.0,
        k1_rough: 1.5,
        k2_rough: 8.0,
        k3_rough: 12.0,
        ..filtered.clone()
    };
    let (_, m_a, x_a) = fingerprint(filtered, true);
    let (_, m_b, x_b) = fingerprint(scheduled, true);
    // Not bit for bit (x + 1*(x_f - x) rounds, and the first step runs the smooth
    // setting), but the same law: 4 s later within 1 um and 1 g.
    assert!((x_a - x_b).abs() < 1e-6, "{x_a} vs {x_b}");
    assert!((m_a - m_b).abs() < 1e-3, "{m_a} vs {m_b}");
}
