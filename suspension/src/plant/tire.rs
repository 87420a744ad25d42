//! Unilateral point-contact tire (plant.md section 2): a radial spring-damper that
//! cannot pull, so the wheel lifts off when the compressive force would go negative.

/// Tire force (N, >= 0) and whether the wheel is off the road.
#[inline]
pub fn force(
    f_t0: f64,
    k_t: f64,
    c_t: f64,
    z_u: f64,
    v_u: f64,
    z_r: f64,
    zr_dot: f64,
) -> (f64, bool) {
    let f = f_t0 - k_t * (z_u - z_r) - c_t * (v_u - zr_dot);
    if f > 0.0 {
        (f, false)
    } else {
        (0.0, true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn static_load_compression_and_lift_off() {
        let f_t0 = 330.0 * 9.807;
        assert_eq!(force(f_t0, 2e5, 100.0, 0.0, 0.0, 0.0, 0.0), (f_t0, false));
        // 1 mm of compression and 0.1 m/s towards the road: +200 N + 10 N.
        let (f, lifted) = force(f_t0, 2e5, 100.0, -1e-3, -0.1, 0.0, 0.0);
        assert!((f - (f_t0 + 210.0)).abs() < 1e-9 && !lifted);
        // Wheel 2 cm above its static position: it cannot pull.
        assert_eq!(force(f_t0, 2e5, 100.0, 0.02, 0.0, 0.0, 0.0), (0.0, true));
    }
}
