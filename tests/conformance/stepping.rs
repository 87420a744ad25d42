//! Stepping: accuracy, communication points, step sizes, stop time, discard, terminate,
//! caught panics.

use super::{osc, stepped_into_a_panic, trajectory};
use mrd_aas::*;

#[test]
fn steps_track_the_exact_solution() {
    let f = osc();
    let sink = LogSink::default();
    let c = f.ready("exact", &sink, None);
    let traj = trajectory(&f, c, 5000);
    // Exact: x'' + 0.4 x' + (2 pi)^2 x = 0.3, x(0) = 1, v(0) = 0, written out here.
    let k = (2.0 * std::f64::consts::PI).powi(2);
    let (sigma, w0) = (0.2f64, k.sqrt());
    let wd = (w0 * w0 - sigma * sigma).sqrt();
    let xe = 0.3 / k;
    let mut worst = 0.0f64;
    for (n, p) in traj.iter().enumerate() {
        let t = (n + 1) as f64 * 1e-3;
        let y0 = 1.0 - xe;
        let x = xe + (-sigma * t).exp() * (y0 * (wd * t).cos() + sigma * y0 / wd * (wd * t).sin());
        worst = worst.max((p[0] - x).abs());
    }
    assert!(worst < 1e-12, "max |x - exact| = {worst}");
    f.free(c);
}

#[test]
fn communication_points_from_rounding_masters_are_accepted() {
    let f = osc();
    let sink = LogSink::default();
    let c = f.ready("round", &sink, None);
    let reference_sink = LogSink::default();
    let r = f.ready("ref", &reference_sink, None);
    // Masters send 1 ms as these; the FMU must compare with a tolerance.
    assert_eq!(
        f.do_step(c, 0.0, 0.0010000000000012),
        OK,
        "{:?}",
        sink.take()
    );
    assert_eq!(f.do_step(c, 0.0009999999985, 1e-3), OK, "{:?}", sink.take());
    assert_eq!(
        f.do_step(c, 0.0020000000000012, 0.0009999999985),
        OK,
        "{:?}",
        sink.take()
    );
    for k in 0..3 {
        assert_eq!(f.do_step(r, k as f64 * 1e-3, 1e-3), OK);
    }
    let a = f.get_real(c, &[f.vr("x")]).1[0];
    let b = f.get_real(r, &[f.vr("x")]).1[0];
    assert!((a - b).abs() < 1e-11, "{a} vs {b}");
    // A point that is really off is refused.
    assert_eq!(f.do_step(c, 0.0035, 1e-3), ERROR);
    assert!(sink.contains("does not match"));
    f.free(c);
    f.free(r);
}

#[test]
fn bad_step_sizes_and_steps_past_the_stop_time_are_errors() {
    let f = osc();
    for h in [0.0, -1e-3, f64::NAN] {
        let sink = LogSink::default();
        let c = f.ready("h", &sink, None);
        assert_eq!(f.do_step(c, 0.0, h), ERROR, "h = {h}");
        assert!(sink.contains("communicationStepSize"));
        f.free(c);
    }
    let sink = LogSink::default();
    let c = f.ready("stop", &sink, Some(0.01));
    for k in 0..10 {
        assert_eq!(f.do_step(c, k as f64 * 1e-3, 1e-3), OK, "step {k}");
    }
    assert_eq!(f.do_step(c, 0.01, 1e-3), ERROR);
    assert!(sink.contains("stop time"), "{:?}", sink.take());
    f.free(c);
}

#[test]
fn discard_reports_last_successful_time_and_terminated() {
    let f = osc();
    let sink = LogSink::default();
    let c = f.instantiate("disc", &sink);
    // x starts at 0.5 and swings towards 2*F/k - 0.5 = 1.02 around the equilibrium 0.76.
    assert_eq!(f.set_real(c, &[f.vr("x_limit")], &[0.9]), OK);
    assert_eq!(f.set_real(c, &[f.vr("x0")], &[0.5]), OK);
    assert_eq!(f.set_real(c, &[f.vr("F")], &[30.0]), OK);
    assert_eq!(f.initialize(c, None), OK);
    let mut k = 0;
    let mut last_good = f.get_real(c, &[f.vr("x")]).1[0];
    while f.do_step(c, k as f64 * 1e-3, 1e-3) == OK {
        k += 1;
        last_good = f.get_real(c, &[f.vr("x")]).1[0];
        assert!(k < 2000, "no discard within 2 s");
    }
    assert!(k > 10, "the limit is reached after some steps, not at once");
    let mut t = f64::NAN;
    let mut terminated = 0;
    unsafe {
        assert_eq!(
            (f.fmi.fmi2GetRealStatus)(c, LAST_SUCCESSFUL_TIME, &mut t),
            OK
        );
        assert_eq!(
            (f.fmi.fmi2GetBooleanStatus)(c, TERMINATED, &mut terminated),
            OK
        );
    }
    assert_eq!(t, k as f64 * 1e-3);
    assert_eq!(terminated, 1);
    // Values of the last good state stay readable.
    let (s, x) = f.get_real(c, &[f.vr("x")]);
    assert_eq!(s, OK);
    assert_eq!(x[0], last_good);
    f.free(c);
}

#[test]
fn getters_work_after_terminate() {
    let f = osc();
    let sink = LogSink::default();
    let c = f.ready("term", &sink, None);
    let traj = trajectory(&f, c, 100);
    assert_eq!(unsafe { (f.fmi.fmi2Terminate)(c) }, OK);
    let (s, v) = f.get_real(c, &[f.vr("x"), f.vr("v"), f.vr("a")]);
    assert_eq!(s, OK);
    assert_eq!(v.as_slice(), traj.last().unwrap().as_slice());
    f.free(c);
}

#[test]
fn panics_inside_the_model_are_caught() {
    let f = osc();
    let sink = LogSink::default();
    let c = stepped_into_a_panic(&f, &sink);
    assert!(sink.contains("panic"), "{:?}", sink.take());
    // After fmi2Fatal nothing but fmi2FreeInstance: every call is refused, none crashes.
    assert_ne!(f.do_step(c, 0.0, 1e-3), OK);
    assert_ne!(f.get_real(c, &[f.vr("x")]).0, OK);
    f.free(c);
}
