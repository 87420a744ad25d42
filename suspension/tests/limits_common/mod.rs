//! Shared by the range tests of the plant and the controller (`plant_limits.rs`,
//! `control_limits.rs`; `control_state.rs` too): the awkward numbers thrown at a step, the
//! check that every default lies in its range, and one measured input set by name.
#![allow(dead_code)]

use suspension::control::ControllerInputs;
use suspension::ranges::Range;

/// `i` with the measured input `name` (`x1`, `x2`, `x3` or `height_setpoint`) at `value`.
pub fn with_measurement(mut i: ControllerInputs, name: &str, value: f64) -> ControllerInputs {
    match name {
        "x1" => i.x1 = value,
        "x2" => i.x2 = value,
        "x3" => i.x3 = value,
        "height_setpoint" => i.height_setpoint = value,
        _ => panic!("{name} is not a measured input"),
    }
    i
}

/// The numbers no step may panic on: non-finite, extreme, subnormal-adjacent, signed
/// zeros, and a few ordinary ones.
pub const AWKWARD: [f64; 17] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MAX,
    -f64::MAX,
    f64::MIN_POSITIVE,
    -f64::MIN_POSITIVE,
    0.0,
    -0.0,
    1e300,
    -1e300,
    1e-300,
    1.0,
    -1.0,
    0.5,
    0.05,
    1e-3,
];

/// The `k`-th awkward number of a small deterministic generator (SplitMix64).
pub fn awkward(k: u64) -> f64 {
    let mut r = suspension::plant::SplitMix64::new(k);
    AWKWARD[(r.next_u64() % AWKWARD.len() as u64) as usize]
}

/// Step `k` of a sweep that spoils one input at a time: the `k % (N + 1)`-th of `fields`
/// becomes `awkward(k)` (none of them on the last residue).
pub fn spoil_one<const N: usize>(fields: [&mut f64; N], k: u64) {
    if let Some(f) = fields.into_iter().nth((k % (N as u64 + 1)) as usize) {
        *f = awkward(k);
    }
}

/// The step size of step `k` of such a sweep: awkward every third step, else 1 ms.
pub fn awkward_step(k: u64) -> f64 {
    if k.is_multiple_of(3) {
        awkward(k + 1)
    } else {
        1e-3
    }
}

/// Every `(name, default)` has a range (by `range`) that holds the default.
pub fn assert_ranges_hold<'a>(
    defaults: impl IntoIterator<Item = (&'a str, f64)>,
    range: impl Fn(&str) -> Option<&'static Range>,
) {
    for (name, v) in defaults {
        let r = range(name).unwrap_or_else(|| panic!("{name} has no range"));
        assert!(
            r.contains(v),
            "default {name} = {v} outside {}",
            r.describe()
        );
    }
}
