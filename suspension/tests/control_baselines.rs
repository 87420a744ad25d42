//! Baselines (controller.md section 7): the hmpc surrogate's chosen first mode against a
//! brute-force enumeration written here, and the pi law's dead band.
use suspension::control::hmpc::HmpcModel;
use suspension::control::{Controller, ControllerInputs, ControllerParams, Law, ReferenceMode};

/// Body-mode prediction of one full sequence from the start, written from the spec:
/// semi-implicit Euler substeps, valve flows at the measured pressure, damper `c x2`.
fn brute_force_first_mode(p: &ControllerParams, x: [f64; 3], x_d: f64, mass: f64) -> (i8, f64) {
    let n = p.hmpc_horizon;
    let gas = p.gas;
    let m_in = p
        .orifice
        .mass_flow(&gas, p.p_reservoir * p.s_p, p.t_supply, x[2] * p.s_p);
    let m_out = p
        .orifice
        .mass_flow(&gas, x[2] * p.s_p, p.t_nominal, p.p_atm * p.s_p);
    let c = p.damper.c2 + p.damper.c1 * p.damper_current;
    let abar = p.a_as * p.s_p;
    let dt = p.t_mpc / p.hmpc_substeps as f64;
    let mut best = (0i8, f64::INFINITY);
    for code in 0..3usize.pow(n as u32) {
        let modes: Vec<i8> = (0..n)
            .map(|k| [0i8, 1, -1][(code / 3usize.pow(k as u32)) % 3])
            .collect();
        let (mut x1, mut x2, mut x3) = (x[0], x[1], x[2]);
        let mut cost = 0.0;
        let mut prev = 0i8; // the controller's mode before its first solve
        for &mu in &modes {
            let mdot = match mu {
                1 => m_in,
                -1 => -m_out,
                _ => 0.0,
            };
            let temp = if mu >= 0 { p.t_supply } else { p.t_nominal };
            for _ in 0..p.hmpc_substeps {
                let a = (abar * (x3 - p.p_atm) - c * x2) / mass - p.g;
                x2 += dt * a;
                x1 += dt * x2;
                let v = p.a_as * (p.h0 + x1);
                x3 += dt
                    * (-gas.gamma * p.a_as * x2 * x3 / v
                        + gas.gamma * gas.r * temp * mdot / (p.s_p * v));
            }
            let e = x1 - x_d;
            cost +=
                p.hmpc_q * e * e + p.hmpc_r * mu.abs() as f64 + p.hmpc_s * (mu - prev).abs() as f64;
            prev = mu;
        }
        if cost < best.1 {
            best = (modes[0], cost);
        }
    }
    best
}

#[test]
fn hmpc_first_mode_equals_brute_force() {
    let mut seen = [false; 3];
    let cases = [
        // (x1, x2, x3, x_d): below, above, near and moving, different pressures.
        (0.0, 0.0, 5.4, 0.01),
        (0.02, 0.0, 5.4, 0.0),
        (0.0, 0.0, 5.4, 0.0003),
        (0.0, 0.02, 5.4, 0.004),
        (-0.003, 0.06, 5.5, 0.0),
        (0.01, -0.05, 5.3, 0.012),
        (0.0, 0.0, 5.4, 0.0),
        (0.03, 0.0, 5.9, 0.05),
    ];
    for &(x1, x2, x3, x_d) in &cases {
        let p = ControllerParams {
            law: Law::Hmpc,
            reference_mode: ReferenceMode::Direct,
            static_balance_start: false,
            m_s_hat0: 318.0,
            hmpc_model: HmpcModel::BodyMode,
            ..ControllerParams::default()
        };
        let (expect, _) = brute_force_first_mode(&p, [x1, x2, x3], x_d, 318.0);
        let mut c = Controller::new(p, None).unwrap();
        let i = ControllerInputs {
            x1,
            x2,
            x3,
            x_d,
            ..ControllerInputs::default()
        };
        c.step(&i, 1e-3).unwrap();
        let got = c.outputs().mode as i8;
        assert_eq!(got, expect, "case ({x1}, {x2}, {x3}, x_d {x_d})");
        seen[(got + 1) as usize] = true;
        // Duties follow the mode, valves fully open.
        let o = c.outputs();
        assert_eq!(
            (o.duty_inflate, o.duty_deflate),
            match got {
                1 => (1.0, 0.0),
                -1 => (0.0, 1.0),
                _ => (0.0, 0.0),
            }
        );
    }
    assert!(
        seen.iter().all(|&s| s),
        "cases cover all three modes: {seen:?}"
    );
}

#[test]
fn hmpc_holds_its_mode_between_samples() {
    let p = ControllerParams {
        law: Law::Hmpc,
        reference_mode: ReferenceMode::Direct,
        ..ControllerParams::default()
    };
    let mut c = Controller::new(p, None).unwrap();
    let below = ControllerInputs {
        x1: 0.0,
        x2: 0.0,
        x3: 5.4,
        x_d: 0.02,
        ..ControllerInputs::default()
    };
    let above = ControllerInputs {
        x_d: -0.02,
        ..below
    };
    c.step(&below, 1e-3).unwrap();
    assert_eq!(c.outputs().mode, 1);
    // 49 more steps (to t = 0.05 s) keep the mode although the request changed.
    for _ in 0..49 {
        c.step(&above, 1e-3).unwrap();
        assert_eq!(c.outputs().mode, 1);
    }
    c.step(&above, 1e-3).unwrap();
    assert_eq!(c.outputs().mode, -1, "new solve at T_mpc");
}

#[test]
fn pi_dead_band_holds() {
    let p = ControllerParams {
        law: Law::Pi,
        reference_mode: ReferenceMode::Direct,
        ..ControllerParams::default()
    };
    let band = p.pi_dead_band;
    let mut c = Controller::new(p, None).unwrap();
    let at = |e1: f64| ControllerInputs {
        x1: e1,
        x2: 0.0,
        x3: 5.4,
        x_d: 0.0,
        ..ControllerInputs::default()
    };
    // Outside the band the valves act (and the integral builds up) ...
    c.step(&at(-1.5 * band), 1e-3).unwrap();
    assert!(c.outputs().duty_inflate > 0.0);
    let integral = c.outputs().e_n;
    assert!(integral != 0.0);
    // ... inside it they stay shut and the integral is held, on both sides.
    for e1 in [-0.999 * band, 0.5 * band, 0.0, band, -band] {
        c.step(&at(e1), 1e-3).unwrap();
        assert_eq!(
            (c.outputs().duty_inflate, c.outputs().duty_deflate),
            (0.0, 0.0),
            "e1 = {e1}"
        );
        assert_eq!(c.outputs().e_n, integral);
    }
    c.step(&at(1.5 * band), 1e-3).unwrap();
    assert!(c.outputs().duty_deflate > 0.0);
}
