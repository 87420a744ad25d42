//! Smooth projection (controller.md section 4): p and p' continuous at both bounds, and
//! m_s_hat stays inside its band however hostile the input.
use suspension::control::projection::Projection;
use suspension::control::{Controller, ControllerInputs, ControllerParams};

#[test]
fn p_and_dp_are_continuous_at_both_bounds() {
    let pr = Projection::from_masses(280.0, 380.0, 1e-5);
    for bound in [pr.w_min, pr.w_max] {
        for eps in [1e-9, 1e-12, 1e-14] {
            let d = eps * bound;
            let (lo, hi) = (bound - d, bound + d);
            // Slope is 1 on one side and ~1 on the other: p jumps by no more than ~2 d.
            assert!(
                (pr.p(hi) - pr.p(lo)).abs() <= 2.0 * d * (1.0 + 1e-6) + 1e-18,
                "p at {bound}"
            );
            assert!(
                (pr.dp(hi) - pr.dp(lo)).abs() <= 2.0 * d / pr.rho + 1e-12,
                "p' at {bound}"
            );
        }
        assert_eq!(pr.p(bound), bound);
        assert_eq!(pr.dp(bound), 1.0);
    }
    // Outside the band p saturates within rho and p' decays.
    assert!((pr.p(pr.w_max + 1.0) - (pr.w_max + pr.rho)).abs() < 1e-15);
    assert!((pr.p(pr.w_min - 1.0) - (pr.w_min - pr.rho)).abs() < 1e-15);
    assert!(pr.dp(pr.w_max + 10.0 * pr.rho) < 1e-4);
    // p' is the derivative of p (central differences on both sides of each bound).
    for w in [
        pr.w_max + 3e-6,
        pr.w_max - 3e-6,
        pr.w_min + 3e-6,
        pr.w_min - 3e-6,
    ] {
        let dw = 1e-10;
        let fd = (pr.p(w + dw) - pr.p(w - dw)) / (2.0 * dw);
        assert!(
            (fd - pr.dp(w)).abs() < 1e-4,
            "p'({w}) = {} vs {fd}",
            pr.dp(w)
        );
    }
    assert!(pr.p(pr.w_min - 1.0) > 0.0, "p never zero");
}

#[test]
fn mass_estimate_stays_in_band_for_hostile_input() {
    let p = ControllerParams {
        lambda: 1e-2, // huge gain so the raw estimate leaves the band quickly
        ..ControllerParams::default()
    };
    let (m_min, m_max, rho) = (p.m_min, p.m_max, p.rho);
    // p in [w_min - rho, w_max + rho] gives this band for 1/p.
    let lo = 1.0 / (1.0 / m_min + rho);
    let hi = 1.0 / (1.0 / m_max - rho);
    let mut c = Controller::new(p, None).unwrap();
    let (mut seen_lo, mut seen_hi) = (f64::INFINITY, 0.0f64);
    for k in 0..20000 {
        let t = k as f64 * 1e-3;
        // Wild, alternating measurements: pressure bursts, large heights and velocities.
        let burst = if (k / 1500) % 2 == 0 { 12.0 } else { 1.1 };
        let i = ControllerInputs {
            x1: 0.15 * (3.1 * t).sin(),
            x2: 2.0 * (17.0 * t).cos(),
            x3: burst + 0.5 * (5.0 * t).sin(),
            height_setpoint: if (k / 700) % 2 == 0 { 0.08 } else { -0.05 },
            ..ControllerInputs::default()
        };
        c.step(&i, 1e-3).unwrap();
        let m = c.outputs().m_s_hat;
        seen_lo = seen_lo.min(m);
        seen_hi = seen_hi.max(m);
        assert!(
            m >= lo && m <= hi,
            "m_s_hat = {m} outside [{lo}, {hi}] at step {k}"
        );
    }
    // The projection was exercised at both ends (else the test would prove nothing).
    assert!(
        seen_lo < m_min + 0.5 && seen_hi > m_max - 0.5,
        "{seen_lo} .. {seen_hi}"
    );
}
