//! The corners of issue 13's fifth tuning stage on the matched model of tests/control_common:
//! each baseline's own measurement-filter corner (`pi_filter_hz`, `hmpc_filter_hz`: 0 reads
//! `meas_filter_hz`), and the prediction error's smooth-road corner with the rate derivative
//! (`pe_smooth_hz`, blended by the roughness schedule toward the rough-road corner).
mod control_common;
use control_common::*;
use suspension::control::{AccelSource, Controller, ControllerOutputs, ControllerParams, Law};

const H: f64 = 1e-3;

/// Closed loop through the duties (the baselines have no `u`), with `a_s` fed when
/// `accelerometer`; the plant's mass steps 300 -> 330 kg at 1 s and `force` shakes it.
fn run(
    p: ControllerParams,
    force: fn(f64) -> f64,
    seconds: f64,
    accelerometer: bool,
) -> Vec<ControllerOutputs> {
    let mut c = Controller::new(p.clone(), None).unwrap();
    let mut plant = MatchedPlant::at_rest(&p, 300.0);
    plant.force_of_time = force;
    let steps = (seconds / H).round() as usize;
    let mut log = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = k as f64 * H;
        plant.mass = if t >= 1.0 { 330.0 } else { 300.0 };
        let i = plant.sample(0.01, accelerometer);
        c.step(&i, H).expect("controller step");
        let o = *c.outputs();
        log.push(o);
        plant.advance(&o, Actuator::Duties, H, 4);
    }
    log
}

fn still(_: f64) -> f64 {
    0.0
}

/// A 12 Hz force on the body (rate amplitude about 0.18 m/s, far above the measurement
/// filter's corner): the roughness estimate reads a rough road, above sched_r_hi.
fn rough(t: f64) -> f64 {
    4000.0 * (2.0 * std::f64::consts::PI * 12.0 * t).sin()
}

fn bits(log: &[ControllerOutputs]) -> Vec<[u64; 4]> {
    log.iter()
        .map(|o| {
            [
                o.duty_inflate.to_bits(),
                o.duty_deflate.to_bits(),
                o.m_s_hat.to_bits(),
                o.e1.to_bits(),
            ]
        })
        .collect()
}

fn scheduled(law: Law) -> ControllerParams {
    ControllerParams {
        law,
        tau_k: 0.0,
        meas_filter_hz: 0.7,
        sched_r_lo: 0.03,
        sched_r_hi: 0.08,
        ..ControllerParams::default()
    }
}

#[test]
fn each_baseline_runs_at_its_own_filter_corner_and_zero_reads_the_shared_one() {
    for law in [Law::Pi, Law::Hmpc] {
        let own = |hz: f64| {
            let mut p = scheduled(law);
            match law {
                Law::Pi => p.pi_filter_hz = hz,
                _ => p.hmpc_filter_hz = hz,
            }
            p
        };
        // Its own corner 0.3 Hz under a shared 0.7 Hz is the shared corner set to 0.3 Hz.
        let shared_03 = ControllerParams {
            meas_filter_hz: 0.3,
            ..scheduled(law)
        };
        let a = bits(&run(own(0.3), rough, 3.0, false));
        assert_eq!(a, bits(&run(shared_03, rough, 3.0, false)), "{law:?}");
        // 0 reads the shared corner; and the corner matters (else the test proves nothing).
        let shared_07 = bits(&run(scheduled(law), rough, 3.0, false));
        assert_eq!(
            bits(&run(own(0.0), rough, 3.0, false)),
            shared_07,
            "{law:?}"
        );
        assert_ne!(a, shared_07, "{law:?}: the corner changed nothing");
    }
    // The adaptive law reads meas_filter_hz whatever the baselines' corners are.
    let mut p = scheduled(Law::Adaptive);
    p.pi_filter_hz = 0.3;
    p.hmpc_filter_hz = 0.2;
    assert_eq!(
        bits(&run(p, rough, 3.0, false)),
        bits(&run(scheduled(Law::Adaptive), rough, 3.0, false))
    );
}

fn rate_derivative(pe_filter_hz: f64, pe_smooth_hz: f64) -> ControllerParams {
    ControllerParams {
        pe_rate: 20.0,
        pe_accel: AccelSource::RateDerivative,
        pe_filter_hz,
        pe_smooth_hz,
        ..scheduled(Law::Adaptive)
    }
}

fn max_gap(a: &[ControllerOutputs], b: &[ControllerOutputs]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x.m_s_hat - y.m_s_hat).abs())
        .fold(0.0, f64::max)
}

#[test]
fn the_smooth_road_corner_acts_on_a_smooth_road_and_gives_way_on_a_rough_one() {
    // Smooth road (schedule 0 throughout): the blend is the smooth-road corner alone, bit
    // for bit, and it differs from the rough-road corner alone.
    let blended = run(rate_derivative(0.5, 3.0), still, 4.0, false);
    let fast = run(rate_derivative(3.0, 0.0), still, 4.0, false);
    let slow = run(rate_derivative(0.5, 0.0), still, 4.0, false);
    assert_eq!(bits(&blended), bits(&fast));
    assert!(max_gap(&fast, &slow) > 0.5, "{}", max_gap(&fast, &slow));
    // Rough road: the schedule reaches 1 once the roughness estimate has built up, and the
    // blend follows the rough-road corner: far nearer it than the smooth one.
    let blended = run(rate_derivative(0.5, 3.0), rough, 12.0, false);
    let fast = run(rate_derivative(3.0, 0.0), rough, 12.0, false);
    let slow = run(rate_derivative(0.5, 0.0), rough, 12.0, false);
    let (to_slow, to_fast) = (
        max_gap(&blended[8000..], &slow[8000..]),
        max_gap(&blended[8000..], &fast[8000..]),
    );
    println!("rough road, 8-12 s: blend vs slow {to_slow:.4} kg, vs fast {to_fast:.4} kg");
    assert!(to_fast > 0.5, "{to_fast}");
    assert!(to_slow < 0.1 * to_fast, "{to_slow} vs {to_fast}");
}

#[test]
fn the_smooth_road_corner_leaves_an_accelerometer_alone_and_needs_the_schedule() {
    let p = |smooth| ControllerParams {
        pe_accel: AccelSource::Input,
        ..rate_derivative(5.0, smooth)
    };
    assert_eq!(
        bits(&run(p(3.0), still, 3.0, true)),
        bits(&run(p(0.0), still, 3.0, true))
    );
    let unscheduled = ControllerParams {
        sched_r_hi: 0.0,
        ..rate_derivative(0.5, 3.0)
    };
    let e = Controller::new(unscheduled, None).unwrap_err().to_string();
    assert!(
        e.contains("pe_smooth_hz = 3") && e.contains("sched_r_hi"),
        "{e}"
    );
}
