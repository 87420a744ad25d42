//! The delay line: a ring buffer of a sender's values at communication points, read at a
//! delay of a (fractional) number of steps with linear interpolation.
//!
//! Samples are indexed by communication point: sample 0 is the value at `t0` (also the
//! value before the start), sample `n` the value at `t0 + n*h`. A read `steps` back from the
//! newest sample `n` gives the value at position `q = n - steps`, linearly interpolated
//! between samples `floor(q)` and `floor(q) + 1` (exact when `q` is whole), and the initial
//! value for `q <= 0`.
//!
//! Two modes ([`DelayMode`]):
//! - `exact` (the default): position `q` as asked. When the delay grows faster than time,
//!   `q` goes backwards and older values are delivered again (a jump from 10 to 40 ms
//!   replays 30 ms of history).
//! - `causal`: the delivered position never goes backwards (a link does not deliver older
//!   data after newer): a read behind the newest delivered position holds the value there
//!   until `q` catches up. While `q` does not decrease both modes give the same bits.
//!
//! The ring holds just enough samples for the largest delay it was sized for; a read
//! beyond it is an error, never a silent clamp.

use serde::{Deserialize, Serialize};

/// How a delay line treats a delay that grows faster than time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DelayMode {
    /// The value at `t - tau(t)`, whatever way that moves.
    #[default]
    Exact,
    /// The value at `t - tau(t)`, but never older than one already delivered.
    Causal,
}

impl DelayMode {
    /// The names [`DelayMode::parse`] accepts, for messages.
    pub const NAMES: &'static str = "exact, causal";

    pub fn name(&self) -> &'static str {
        match self {
            DelayMode::Exact => "exact",
            DelayMode::Causal => "causal",
        }
    }

    pub fn parse(s: &str) -> Option<DelayMode> {
        match s {
            "exact" => Some(DelayMode::Exact),
            "causal" => Some(DelayMode::Causal),
            _ => None,
        }
    }
}

/// A ring buffer of a sender's values at communication points `0..=newest`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DelayLine {
    buf: Vec<f64>,
    newest: u64,
    initial: f64,
    mode: DelayMode,
    /// Position (steps) of the last read; in causal mode the newest delivered one.
    position: f64,
}

/// A read that needs a sample the ring no longer holds (or a delay that is no delay).
#[derive(Debug, Clone, PartialEq)]
pub struct DelayExceeded {
    /// The delay asked for, in steps.
    pub steps: f64,
    /// The most the ring can give, in steps.
    pub capacity_steps: u64,
}

/// Whether `tau` (s) is a delay: finite and not negative.
#[inline]
pub fn is_valid_delay(tau: f64) -> bool {
    tau.is_finite() && tau >= 0.0
}

/// Convert a delay in seconds to steps; a value within 1e-9 step of a whole number is
/// taken as that number, so `0.010 s` at `1 ms` reads exact samples.
#[inline]
pub fn seconds_to_steps(tau: f64, h: f64) -> f64 {
    let d = tau / h;
    let r = d.round();
    if (d - r).abs() < 1e-9 {
        r
    } else {
        d
    }
}

impl DelayLine {
    /// A line that can delay by up to `max_steps` steps (fractional allowed).
    pub fn new(max_steps: f64, mode: DelayMode) -> Self {
        DelayLine {
            buf: vec![0.0; Self::slots_for(max_steps)],
            newest: 0,
            initial: 0.0,
            mode,
            position: 0.0,
        }
    }

    /// Ring slots a line of `max_steps` steps needs (the newest sample and one to
    /// interpolate with beyond the whole steps).
    pub fn slots_for(max_steps: f64) -> usize {
        max_steps.max(0.0).ceil() as usize + 2
    }

    /// Start over with the value at `t0`.
    pub fn reset(&mut self, initial: f64) {
        self.newest = 0;
        self.initial = initial;
        self.buf[0] = initial;
        self.position = 0.0;
    }

    /// Record the value at the next communication point.
    #[inline]
    pub fn push(&mut self, value: f64) {
        self.newest += 1;
        let n = self.buf.len() as u64;
        self.buf[(self.newest % n) as usize] = value;
    }

    /// Index of the newest sample (the sender's step count).
    #[inline]
    pub fn newest(&self) -> u64 {
        self.newest
    }

    pub fn mode(&self) -> DelayMode {
        self.mode
    }

    /// Position (steps since `t0`, negative before the start) of the last read's value.
    pub fn position(&self) -> f64 {
        self.position
    }

    /// Largest delay (steps) this ring can serve.
    pub fn capacity_steps(&self) -> u64 {
        self.buf.len() as u64 - 2
    }

    /// Whether a line decoded from a stored state can be read without a panic: a ring of
    /// at least two slots, finite values, a position no newer than the newest sample.
    pub fn is_consistent(&self) -> bool {
        self.buf.len() >= 2
            && self.buf.iter().all(|x| x.is_finite())
            && self.initial.is_finite()
            && self.position.is_finite()
            && self.position <= self.newest as f64
            && (self.mode == DelayMode::Exact || self.position >= 0.0)
    }

    #[inline]
    fn at(&self, k: u64) -> f64 {
        self.buf[(k % self.buf.len() as u64) as usize]
    }

    /// The value `steps` communication steps before the newest sample (in causal mode,
    /// never older than the last one read).
    #[inline]
    pub fn read(&mut self, steps: f64) -> Result<f64, DelayExceeded> {
        if steps.is_nan() || steps < 0.0 || steps > self.capacity_steps() as f64 + 1e-9 {
            return Err(DelayExceeded {
                steps,
                capacity_steps: self.capacity_steps(),
            });
        }
        let mut q = self.newest as f64 - steps;
        if self.mode == DelayMode::Causal && q < self.position {
            q = self.position;
        }
        self.position = q;
        if q <= 0.0 {
            return Ok(self.initial);
        }
        let i = q.floor();
        let frac = q - i;
        let i = i as u64;
        let a = self.at(i);
        if frac == 0.0 {
            Ok(a)
        } else {
            let b = self.at(i + 1);
            Ok(a + (b - a) * frac)
        }
    }

    /// The value exactly `steps` whole steps back (a constant delay: both modes agree).
    #[inline]
    pub fn read_steps(&self, steps: u64) -> Result<f64, DelayExceeded> {
        if steps > self.capacity_steps() {
            return Err(DelayExceeded {
                steps: steps as f64,
                capacity_steps: self.capacity_steps(),
            });
        }
        if steps >= self.newest {
            Ok(self.initial)
        } else {
            Ok(self.at(self.newest - steps))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp_line(max_steps: f64, n: u64, mode: DelayMode) -> DelayLine {
        let mut l = DelayLine::new(max_steps, mode);
        l.reset(0.0);
        for k in 1..=n {
            l.push(k as f64);
        }
        l
    }

    /// `l.read(steps)` is `v`, to the bit, for each `(steps, v)`, in this order.
    fn assert_reads(l: &mut DelayLine, cases: &[(f64, f64)]) {
        for &(steps, v) in cases {
            assert_eq!(l.read(steps).unwrap(), v, "{steps} steps back");
        }
    }

    #[test]
    fn whole_and_fractional_reads_of_a_ramp() {
        let mut l = ramp_line(10.0, 100, DelayMode::Exact);
        assert_reads(&mut l, &[(0.0, 100.0), (3.0, 97.0), (2.25, 97.75)]);
        assert_eq!(l.read_steps(10).unwrap(), 90.0);
        assert_reads(&mut l, &[(10.0, 90.0)]);
    }

    #[test]
    fn before_start_gives_initial_value() {
        let mut l = DelayLine::new(20.0, DelayMode::Exact);
        l.reset(5.0);
        l.push(6.0);
        l.push(7.0);
        assert_reads(&mut l, &[(2.0, 5.0), (7.5, 5.0)]);
        assert_eq!(l.read_steps(15).unwrap(), 5.0);
        assert_reads(&mut l, &[(1.5, 5.5)]);
    }

    #[test]
    fn delay_beyond_the_ring_is_refused() {
        let mut l = ramp_line(4.5, 50, DelayMode::Exact);
        assert_eq!(l.capacity_steps(), 5);
        assert!(l.read(5.0).is_ok());
        let e = l.read(5.5).unwrap_err();
        assert_eq!(e.capacity_steps, 5);
        assert!(l.read_steps(6).is_err());
        assert!(l.read(-0.1).is_err());
        assert!(l.read(f64::NAN).is_err());
    }

    #[test]
    fn the_ring_wraps_without_losing_needed_samples() {
        // Capacity 5 steps: 7 slots, 1000 pushes: every read up to 5 back is exact.
        let mut l = ramp_line(5.0, 1000, DelayMode::Exact);
        for d in 0..=5 {
            assert_eq!(l.read_steps(d).unwrap(), (1000 - d) as f64);
        }
        assert_eq!(l.read(4.5).unwrap(), 995.5);
    }

    #[test]
    fn seconds_snap_to_whole_steps() {
        assert_eq!(seconds_to_steps(0.010, 0.001), 10.0);
        assert_eq!(seconds_to_steps(0.03, 0.001), 30.0);
        assert_eq!(seconds_to_steps(0.0125, 0.001), 12.5);
    }

    /// A ramp pushed one sample per step and read after each push, the delay jumping from
    /// 10 to 40 steps at push 100: the read values, checked against the hand values (the
    /// value 10 steps back, 0 before the start, until the jump; `after(n)` at push `n` from
    /// there on).
    fn jump(mode: DelayMode, after: fn(f64) -> f64) -> Vec<f64> {
        let mut l = DelayLine::new(40.0, mode);
        l.reset(0.0);
        let got: Vec<f64> = (1..=160u64)
            .map(|n| {
                l.push(n as f64);
                l.read(if n < 100 { 10.0 } else { 40.0 }).unwrap()
            })
            .collect();
        for (i, &v) in got.iter().enumerate() {
            let n = i as f64 + 1.0;
            let expected = if n < 100.0 {
                (n - 10.0).max(0.0)
            } else {
                after(n)
            };
            assert_eq!(v, expected, "push {n}");
        }
        got
    }

    #[test]
    fn a_delay_jump_replays_history_in_exact_mode() {
        // After the jump the value 40 steps back: at push 100 the line goes back from 89
        // to 60.
        let got = jump(DelayMode::Exact, |n| n - 40.0);
        assert_eq!(got[98..101], [89.0, 60.0, 61.0]);
    }

    #[test]
    fn a_delay_jump_holds_the_newest_delivered_value_in_causal_mode() {
        // Until the jump as in exact mode; then 89 (delivered at push 99) is held until
        // n - 40 passes it at push 129; from there on the value 40 steps back.
        let got = jump(DelayMode::Causal, |n| (n - 40.0).max(89.0));
        assert_eq!(got[98..101], [89.0, 89.0, 89.0]);
        assert_eq!(got[127..131], [89.0, 89.0, 90.0, 91.0]);
    }

    #[test]
    fn causal_hold_of_a_fractional_position_keeps_the_interpolated_value() {
        let mut l = DelayLine::new(10.0, DelayMode::Causal);
        l.reset(0.0);
        for k in 1..=20 {
            l.push(2.0 * k as f64);
        }
        assert_eq!(l.read(2.5).unwrap(), 35.0); // position 17.5
        l.push(42.0);
        assert_eq!(l.read(4.0).unwrap(), 35.0); // position 17 < 17.5: held
        assert_eq!(l.position(), 17.5);
        l.push(44.0);
        assert_eq!(l.read(4.0).unwrap(), 36.0); // position 18
    }

    #[test]
    fn modes_agree_while_the_position_does_not_go_back() {
        let mut a = DelayLine::new(30.0, DelayMode::Exact);
        let mut b = DelayLine::new(30.0, DelayMode::Causal);
        a.reset(0.25);
        b.reset(0.25);
        for n in 1..2000u64 {
            let v = (n as f64 * 0.37).sin();
            a.push(v);
            b.push(v);
            // A delay growing slower than time (half a step per step) that drops back to
            // 10 steps every 40: the position only moves forward.
            let steps = 10.0 + 0.5 * (n % 40) as f64;
            let (x, y) = (a.read(steps).unwrap(), b.read(steps).unwrap());
            assert_eq!(x.to_bits(), y.to_bits(), "push {n}");
        }
    }

    #[test]
    fn consistency_check_catches_a_broken_stored_line() {
        let good = ramp_line(5.0, 10, DelayMode::Causal);
        assert!(good.is_consistent());
        let mut bad = good.clone();
        bad.buf.clear();
        assert!(!bad.is_consistent());
        let mut bad = good.clone();
        bad.position = 11.0;
        assert!(!bad.is_consistent());
        let mut bad = good;
        bad.buf[3] = f64::NAN;
        assert!(!bad.is_consistent());
    }

    #[test]
    fn mode_names_round_trip() {
        for m in [DelayMode::Exact, DelayMode::Causal] {
            assert_eq!(DelayMode::parse(m.name()), Some(m));
        }
        assert_eq!(DelayMode::parse("replay"), None);
        assert_eq!(DelayMode::default(), DelayMode::Exact);
    }
}
