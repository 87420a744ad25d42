//! The delay compensator's record of `u` (eq. 25): the recent steps' `(duration, u)`
//! pairs, and their integral over the last `tau_k`.

use super::ControlError;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Most entries the delay line may hold (bounded memory): `tau_k / h` above this is refused.
pub const MAX_DELAY_ENTRIES: usize = 1 << 16;

/// The recorded `u` of the recent steps: `(duration, u)` pairs, newest at the back,
/// covering at least the last `tau_k` once that much time has passed.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DelayLine {
    entries: VecDeque<(f64, f64)>,
    #[serde(skip)]
    run: UniformRun,
}

/// How many of the newest entries share one duration, and the sums `d, d + d, ...` of
/// that duration as [`DelayLine::push`] adds them: with a constant step its sum over the
/// entries is a lookup, the same bits. Derived, not state (a restored line rebuilds it as
/// it goes): any two compare equal.
#[derive(Debug, Clone, Default)]
struct UniformRun {
    /// Bits of the shared duration.
    dur: u64,
    /// The newest `len` entries have that duration (a lower bound).
    len: usize,
    /// `sums[m - 1]`: `m` copies of the duration summed one by one.
    sums: Vec<f64>,
}

impl PartialEq for UniformRun {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl DelayLine {
    /// `integral of u over [t - tau, t]`, with `u = 0` before the first step. Summed newest
    /// first over at most `tau/h + 1` entries, so no running sum drifts.
    pub fn integral(&self, tau: f64) -> f64 {
        let mut remaining = tau;
        let mut sum = 0.0;
        for &(dur, u) in self.entries.iter().rev() {
            if remaining <= 0.0 {
                break;
            }
            let take = dur.min(remaining);
            sum += u * take;
            remaining -= dur;
        }
        sum
    }

    /// Records `u` held for `dur` and forgets what lies wholly before `t - tau`.
    pub fn push(&mut self, dur: f64, u: f64, tau: f64) {
        self.entries.push_back((dur, u));
        let run = &mut self.run;
        if run.dur == dur.to_bits() && run.len > 0 {
            run.len += 1;
        } else {
            *run = UniformRun {
                dur: dur.to_bits(),
                len: 1,
                sums: Vec::new(),
            };
        }
        // Drop the oldest entry while the newer ones still cover tau.
        let newer_count = self.entries.len() - 1;
        let mut newer: f64 = if newer_count > 0 && run.len >= newer_count {
            // All the newer entries have this duration: their sum (the same additions in
            // the same order as the sum below; its first, to the empty sum's zero, is exact).
            while run.sums.len() < newer_count {
                let next = run.sums.last().map_or(dur, |s| s + dur);
                run.sums.push(next);
            }
            run.sums[newer_count - 1]
        } else {
            self.entries.iter().skip(1).map(|e| e.0).sum()
        };
        while self.entries.len() > 1 && newer >= tau {
            self.entries.pop_front();
            newer -= self.entries[0].0;
        }
        self.run.len = self.run.len.min(self.entries.len());
    }

    /// Refuses a step size that would need more than [`MAX_DELAY_ENTRIES`] records.
    pub fn check_capacity(&self, dur: f64, tau: f64) -> Result<(), ControlError> {
        if tau / dur > (MAX_DELAY_ENTRIES - 1) as f64 {
            return Err(ControlError::Config(format!(
                "tau_k = {tau} s with steps of {dur} s needs more than {MAX_DELAY_ENTRIES} recorded values of u (bounded memory); use a larger step or a smaller tau_k"
            )));
        }
        Ok(())
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::DelayLine;
    use std::collections::VecDeque;

    #[test]
    fn delay_line_keeps_the_entries_of_the_plain_sum() {
        // The line as it was: the newer entries summed at every push.
        let mut plain: VecDeque<(f64, f64)> = VecDeque::new();
        let mut line = DelayLine::default();
        let tau = 0.02;
        let mut fast = 0;
        for k in 0..3000usize {
            // Runs of one step size, changes, a step size that does not divide tau, and a
            // line restored from its serialised entries (no run known).
            let dur = match k / 400 {
                0 | 2 | 5 => 1e-3,
                1 => 7e-4,
                3 => [1e-3, 5e-4, 2e-3][k % 3],
                _ => 3.3e-4,
            };
            let u = (k as f64 * 0.37).sin();
            if k == 1900 {
                let text = serde_json::to_string(&line).unwrap();
                line = serde_json::from_str(&text).unwrap();
            }
            plain.push_back((dur, u));
            let mut newer: f64 = plain.iter().skip(1).map(|e| e.0).sum();
            while plain.len() > 1 && newer >= tau {
                plain.pop_front();
                newer -= plain[0].0;
            }
            let before = line.run.len;
            line.push(dur, u, tau);
            if before + 1 >= line.len() {
                fast += 1;
            }
            let got: Vec<_> = line
                .entries
                .iter()
                .map(|e| (e.0.to_bits(), e.1.to_bits()))
                .collect();
            let want: Vec<_> = plain
                .iter()
                .map(|e| (e.0.to_bits(), e.1.to_bits()))
                .collect();
            assert_eq!(got, want, "push {k}");
            assert_eq!(line.integral(tau).to_bits(), {
                let mut remaining = tau;
                let mut sum = 0.0;
                for &(d, u) in plain.iter().rev() {
                    if remaining <= 0.0 {
                        break;
                    }
                    sum += u * d.min(remaining);
                    remaining -= d;
                }
                sum.to_bits()
            });
        }
        assert!(fast > 1500, "{fast}");
    }
}
