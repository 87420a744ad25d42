//! Delay compensator (controller.md section 3, eq. 25): z_a equals the integral of the
//! recorded u over the last tau_k, computed here independently from the logged outputs.
use suspension::control::{Controller, ControllerInputs, ControllerParams};

/// Integral of the piecewise-constant u over [t_now - tau, t_now], from absolute times:
/// u[j] holds over [t[j], t[j] + h[j]); nothing before the first step.
fn integral_over_window(t: &[f64], h: &[f64], u: &[f64], t_now: f64, tau: f64) -> f64 {
    let lo = t_now - tau;
    let mut sum = 0.0;
    for j in 0..u.len() {
        let (a, b) = (t[j].max(lo), (t[j] + h[j]).min(t_now));
        if b > a {
            sum += u[j] * (b - a);
        }
    }
    sum
}

fn check(tau_k: f64, step_of: impl Fn(usize) -> f64, steps: usize) {
    let p = ControllerParams {
        tau_k,
        ..ControllerParams::default()
    };
    let mut c = Controller::new(p, None).unwrap();
    let (mut ts, mut hs, mut us) = (Vec::new(), Vec::new(), Vec::new());
    let mut t = 0.0f64;
    let mut nonzero = 0;
    for k in 0..steps {
        let h = step_of(k);
        let i = ControllerInputs {
            x1: 0.01 * (t * 9.0).sin(),
            x2: 0.09 * (t * 9.0).cos(),
            x3: 5.3 + 0.1 * (t * 4.0).sin(),
            height_setpoint: 0.03,
            ..ControllerInputs::default()
        };
        c.step(&i, h).unwrap();
        let o = *c.outputs();
        let expect = integral_over_window(&ts, &hs, &us, t, tau_k);
        let scale = us.iter().fold(1e-12f64, |a, u| a.max(u.abs())) * tau_k;
        assert!(
            (o.z_a - expect).abs() <= 1e-12 * scale + 1e-15,
            "step {k}: z_a = {} vs {expect}",
            o.z_a
        );
        if expect.abs() > 1e-6 {
            nonzero += 1;
        }
        ts.push(t);
        hs.push(h);
        us.push(o.u);
        t += h;
        // Bounded memory: no more records than the window needs.
        let h_min = hs.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(
            c.delay_line_len() as f64 <= tau_k / h_min + 2.0,
            "delay line {}",
            c.delay_line_len()
        );
    }
    assert!(
        nonzero > steps / 2,
        "z_a was mostly zero: the test would prove nothing"
    );
}

#[test]
fn z_a_is_the_integral_of_recorded_u_with_a_fixed_step() {
    // tau_k not a multiple of h: a partial step at the window's start.
    check(0.0125, |_| 1e-3, 400);
    check(0.03, |_| 1e-3, 400);
}

#[test]
fn z_a_is_the_integral_of_recorded_u_with_varying_steps() {
    check(0.02, |k| [1e-3, 2.5e-3, 0.4e-3, 7e-3][k % 4], 400);
}
