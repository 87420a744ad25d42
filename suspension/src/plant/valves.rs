//! Solenoid on/off valves driven by PWM (plant.md section 5): the open fraction of a
//! valve over time, and the switching instants the integrator must land on.
//!
//! PWM periods start at `t_start + k T_pwm`; a valve with duty `d` is open during
//! `[k T_pwm, (k + d) T_pwm)` of each period (counter-compare PWM with the duty held over
//! the communication step).

use super::params::ValveMode;
use crate::gas::Gas;
use crate::orifice::Orifice;
use serde::{Deserialize, Serialize};

/// `Orifice::mass_flow` with the two `powf` constants of its choked branch computed
/// once (they were a fifth of the step time with a valve open). The choked branch does
/// the same operations in the same order, so the result has the same bits; the other
/// branches call `Orifice::mass_flow` itself.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ValveOrifice {
    pub orifice: Orifice,
    pub gas: Gas,
    critical_ratio: f64,
    /// `sqrt(gamma / R)`-free constant `(2/(gamma+1))^((gamma+1)/(2(gamma-1)))`.
    choked_factor: f64,
}

impl ValveOrifice {
    pub fn new(orifice: Orifice, gas: Gas) -> ValveOrifice {
        let g = gas.gamma;
        ValveOrifice {
            orifice,
            gas,
            critical_ratio: gas.critical_ratio(),
            choked_factor: (2.0 / (g + 1.0)).powf((g + 1.0) / (2.0 * (g - 1.0))),
        }
    }

    /// Mass flow (kg/s, >= 0) from `(p_up, t_up)` to `p_down`, as `Orifice::mass_flow`.
    #[inline]
    pub fn mass_flow(&self, p_up: f64, t_up: f64, p_down: f64) -> f64 {
        if p_up <= p_down || p_up <= 0.0 {
            return 0.0;
        }
        let r = p_down / p_up;
        if r <= self.critical_ratio && r <= self.orifice.r_lam {
            let o = &self.orifice;
            let g = self.gas.gamma;
            return o.c_q * o.area * p_up * (g / (self.gas.r * t_up)).sqrt() * self.choked_factor;
        }
        self.orifice.mass_flow(&self.gas, p_up, t_up, p_down)
    }
}

/// Open fraction (0..1) of a valve with `duty` at time `t`.
#[inline]
pub fn open_fraction(mode: ValveMode, duty: f64, t: f64, t_start: f64, t_pwm: f64) -> f64 {
    match mode {
        ValveMode::Averaged => duty,
        ValveMode::Switching => {
            if duty >= 1.0 {
                1.0
            } else if duty <= 0.0 {
                0.0
            } else {
                let u = (t - t_start) / t_pwm;
                let phase = u - u.floor();
                if phase < duty {
                    1.0
                } else {
                    0.0
                }
            }
        }
    }
}

/// Switching instants strictly inside `(t, t + h)` of valves with these duties, sorted,
/// without duplicates; instants within `tol` of each other or of the ends are merged.
pub fn pwm_edges(t: f64, h: f64, t_start: f64, t_pwm: f64, duties: &[f64], tol: f64) -> Vec<f64> {
    let plan = EdgePlan::new(t, h, t_start, t_pwm, duties);
    let mut edges = vec![0.0; plan.candidates()];
    let n = plan.edges_into(t, h, t_start, t_pwm, tol, &mut edges);
    edges.truncate(n);
    edges
}

/// Most candidate instants `pwm_edges_inline` handles without allocating.
pub const INLINE_EDGES: usize = 24;

/// `pwm_edges` into a stack buffer: `Some((buffer, count))` with the edges in
/// `buffer[..count]`, or `None` when the step has more than [`INLINE_EDGES`] candidate
/// instants (then call `pwm_edges`). The same instants, by the same operations.
pub fn pwm_edges_inline(
    t: f64,
    h: f64,
    t_start: f64,
    t_pwm: f64,
    duties: &[f64],
    tol: f64,
) -> Option<([f64; INLINE_EDGES], usize)> {
    let plan = EdgePlan::new(t, h, t_start, t_pwm, duties);
    if plan.candidates() > INLINE_EDGES {
        return None;
    }
    let mut edges = [0.0; INLINE_EDGES];
    let n = plan.edges_into(t, h, t_start, t_pwm, tol, &mut edges);
    Some((edges, n))
}

/// The periods and switching duties a step's edges come from.
struct EdgePlan<'a> {
    duties: &'a [f64],
    /// How many of `duties` switch (strictly between 0 and 1).
    n_active: usize,
    k0: i64,
    k1: i64,
}

impl<'a> EdgePlan<'a> {
    fn new(t: f64, h: f64, t_start: f64, t_pwm: f64, duties: &'a [f64]) -> EdgePlan<'a> {
        let mut plan = EdgePlan {
            duties,
            n_active: 0,
            k0: 0,
            k1: -1,
        };
        plan.n_active = plan.active().count();
        if plan.n_active == 0 {
            return plan;
        }
        // Saturating: a period index beyond i64 (a time of 1e15 s at T_pwm = 1e-4 s) must
        // not overflow. The caller bounds h / T_pwm, so the periods are few.
        let k0 = (((t - t_start) / t_pwm).floor() as i64).saturating_sub(1);
        let k1 = (((t + h - t_start) / t_pwm).floor() as i64).saturating_add(1);
        EdgePlan { k0, k1, ..plan }
    }

    /// The duties of the valves that switch, in order.
    fn active(&self) -> impl Iterator<Item = f64> + '_ {
        self.duties.iter().copied().filter(|d| *d > 0.0 && *d < 1.0)
    }

    /// Candidate instants (an upper bound of the edges): each period's start and each
    /// switching valve's closing instant in it; none when no valve switches.
    fn candidates(&self) -> usize {
        if self.n_active == 0 {
            return 0;
        }
        let periods = (self.k1 as i128 - self.k0 as i128 + 1).max(0);
        usize::try_from(periods * (1 + self.n_active as i128)).unwrap_or(usize::MAX)
    }

    /// Writes the edges, sorted and merged, to `out[..n]` (`out` holds `candidates()`)
    /// and returns `n`.
    fn edges_into(
        &self,
        t: f64,
        h: f64,
        t_start: f64,
        t_pwm: f64,
        tol: f64,
        out: &mut [f64],
    ) -> usize {
        if self.n_active == 0 {
            return 0;
        }
        let mut n = 0;
        let mut keep = |e: f64| {
            if e > t + tol && e < t + h - tol {
                out[n] = e;
                n += 1;
            }
        };
        for k in self.k0..=self.k1 {
            let base = k as f64;
            keep(t_start + base * t_pwm);
            for d in self.active() {
                keep(t_start + (base + d) * t_pwm);
            }
        }
        let edges = &mut out[..n];
        edges.sort_unstable_by(f64::total_cmp);
        // `Vec::dedup_by`: an instant within `tol` of the last one kept is dropped.
        let mut kept = 0;
        for i in 0..edges.len() {
            let merged = kept > 0 && (edges[i] - edges[kept - 1]).abs() <= tol;
            if !merged {
                edges[kept] = edges[i];
                kept += 1;
            }
        }
        kept
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cached_orifice_has_the_bits_of_the_orifice_law() {
        let gas = Gas::default();
        let o = Orifice::default();
        let v = ValveOrifice::new(o, gas);
        let mut n = 0;
        for i in 0..=4000 {
            let r = i as f64 / 4000.0 * 1.1;
            for (p_up, t_up) in [(16e5, 293.15), (5.1e5, 310.0), (1.2e5, 250.0)] {
                let a = v.mass_flow(p_up, t_up, p_up * r);
                let b = o.mass_flow(&gas, p_up, t_up, p_up * r);
                assert_eq!(a.to_bits(), b.to_bits(), "r = {r}, p_up = {p_up}");
                n += (a > 0.0) as u32;
            }
        }
        assert!(n > 10_000);
    }

    /// The allocating implementation `pwm_edges` had before it went through `EdgePlan`.
    fn edges_before(
        t: f64,
        h: f64,
        t_start: f64,
        t_pwm: f64,
        duties: &[f64],
        tol: f64,
    ) -> Vec<f64> {
        let mut edges = Vec::new();
        let active: Vec<f64> = duties
            .iter()
            .copied()
            .filter(|d| *d > 0.0 && *d < 1.0)
            .collect();
        if active.is_empty() {
            return edges;
        }
        let k0 = (((t - t_start) / t_pwm).floor() as i64).saturating_sub(1);
        let k1 = (((t + h - t_start) / t_pwm).floor() as i64).saturating_add(1);
        for k in k0..=k1 {
            let base = k as f64;
            let mut candidates = vec![t_start + base * t_pwm];
            candidates.extend(active.iter().map(|d| t_start + (base + d) * t_pwm));
            for e in candidates {
                if e > t + tol && e < t + h - tol {
                    edges.push(e);
                }
            }
        }
        edges.sort_by(f64::total_cmp);
        edges.dedup_by(|a, b| (*a - *b).abs() <= tol);
        edges
    }

    #[test]
    fn inline_and_heap_edges_have_the_bits_of_the_allocating_version() {
        let mut rng = crate::plant::road::SplitMix64::new(0x0ed9e5);
        let mut unit = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let (mut inline_used, mut edges_seen) = (0, 0);
        for case in 0..20_000 {
            let t_pwm = [0.02, 1e-3, 1e-4, 0.0137][case % 4];
            let t_start = [0.0, 0.25, -3.0][case % 3];
            let t = t_start + unit() * 50.0;
            let h = [1e-3, 5e-3, 0.02, 0.1 * unit() + 1e-6][case % 4];
            // Duties on a coarse grid too, so that edges of both valves coincide.
            let duty = |u: f64| {
                if case % 5 == 0 {
                    (u * 4.0).round() / 4.0
                } else {
                    u * 1.2 - 0.1
                }
            };
            // One to three valves: any number of duties gives the old instants.
            let duties = [duty(unit()), duty(unit()), duty(unit())];
            let duties = &duties[..1 + case % 3];
            let tol = 1e-9 * h.max(t.abs() * 1e-3);
            let want = edges_before(t, h, t_start, t_pwm, duties, tol);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                bits(&pwm_edges(t, h, t_start, t_pwm, duties, tol)),
                bits(&want)
            );
            if let Some((buffer, n)) = pwm_edges_inline(t, h, t_start, t_pwm, duties, tol) {
                assert_eq!(bits(&buffer[..n]), bits(&want), "case {case}");
                inline_used += 1;
            }
            edges_seen += want.len();
        }
        // Both paths were exercised, on steps that do switch.
        assert!(inline_used > 5_000 && inline_used < 20_000, "{inline_used}");
        assert!(edges_seen > 20_000, "{edges_seen}");
    }

    #[test]
    fn edges_of_a_step_by_hand() {
        // T_pwm = 20 ms, duties 0.3 and 0.55: edges at 6 ms, 11 ms, 20 ms, 26 ms, 31 ms.
        let e = pwm_edges(0.0, 0.035, 0.0, 0.02, &[0.3, 0.55], 1e-12);
        let hand = [0.006, 0.011, 0.02, 0.026, 0.031];
        assert_eq!(e.len(), hand.len(), "{e:?}");
        for (a, b) in e.iter().zip(hand) {
            assert!((a - b).abs() < 1e-15, "{e:?}");
        }
        // An edge on the step boundary is not an inner edge.
        assert!(pwm_edges(0.0, 0.006, 0.0, 0.02, &[0.3], 1e-12).is_empty());
        // Duty 0 and 1 never switch.
        assert!(pwm_edges(0.0, 0.1, 0.0, 0.02, &[0.0, 1.0], 1e-12).is_empty());
    }

    #[test]
    fn open_fraction_follows_the_period() {
        let f = |t| open_fraction(ValveMode::Switching, 0.3, t, 0.0, 0.02);
        assert_eq!(f(0.001), 1.0);
        assert_eq!(f(0.0059), 1.0);
        assert_eq!(f(0.0061), 0.0);
        assert_eq!(f(0.0201), 1.0);
        assert_eq!(
            open_fraction(ValveMode::Averaged, 0.3, 0.01, 0.0, 0.02),
            0.3
        );
    }
}
