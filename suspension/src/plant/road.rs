//! ISO 8608 road by harmonic superposition in space (plant.md section 6), with the
//! precomputed knot table and cubic Hermite interpolation the plant evaluates.

use super::params::{PlantParams, RoadSynthesis};
use crate::ranges::{MAX_ROAD_GROWTH_TERMS, MAX_ROAD_KNOTS, MAX_ROAD_TABLE_TERMS};
use std::f64::consts::PI;

pub mod table_cache;

/// Knots between two libm anchors of the rotation synthesis: each harmonic is rotated
/// at most 255 times, so its round-off stays within a few hundred ulps (plant.md asks
/// the table for 1e-9 m; the rotation adds about 1e-15 m on class B).
pub const ROTATION_ANCHOR_KNOTS: usize = 256;

/// SplitMix64, the phase generator of the spec (an independent implementation must
/// reproduce the road bit for bit).
#[derive(Debug, Clone)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        SplitMix64 { state: seed }
    }
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Phase in [0, 2 pi): `2 pi * (next_u64() >> 11) * 2^-53`.
    pub fn next_phase(&mut self) -> f64 {
        2.0 * PI * ((self.next_u64() >> 11) as f64) * (1.0 / (1u64 << 53) as f64)
    }
}

/// One road: the harmonics and the knot table over `[0, covered]` of travelled distance.
/// Knot values depend only on the knot index, so a table rebuilt or extended later holds
/// the same bits: the table is built as the steps reach it (never at initialization, so
/// instantiating, initializing and restoring a state stay cheap), and a run known to
/// need `planned` knots builds exactly those, as a table built up front would.
#[derive(Debug, Clone, Default)]
pub struct Road {
    /// `sqrt(2 G_d(n_i) dn)`, m.
    amplitude: Vec<f64>,
    /// `2 pi n_i`, rad/m.
    wavenumber: Vec<f64>,
    /// `amplitude * wavenumber`, the slope's factor (the product `exact` used to form at
    /// every term, `a * k * s` being `(a * k) * s`: the same bits).
    slope_amplitude: Vec<f64>,
    phase: Vec<f64>,
    /// Sum at x = 0, subtracted so that `z_r(0) = 0`.
    offset: f64,
    /// How the knots are summed.
    synthesis: RoadSynthesis,
    /// Rotation synthesis: `sin` and `cos` of each harmonic's angle per knot, `k_i dx`.
    turn_sin: Vec<f64>,
    turn_cos: Vec<f64>,
    /// Rotation synthesis: the sum at x = 0 in the order its knots are summed (four
    /// lanes), so that its first knot is exactly 0 as well.
    lane_offset: f64,
    dx: f64,
    inv_dx: f64,
    /// `[z_r, dz_r/dx]` at `x_k = k dx`.
    knots: Vec<[f64; 2]>,
    /// `knots.len() - 1` as a float (0 without knots): `eval` interpolates for
    /// `x / dx` in `[0, last_knot)`. Kept with `knots` by `set_knot_span`.
    last_knot: f64,
    /// Knots the run is known to need (from its stop time), at most the capacity: growth
    /// stops there first instead of overshooting geometrically.
    planned: usize,
}

impl Road {
    /// The road of `params` (no table yet). A flat road has no harmonics.
    pub fn new(params: &PlantParams) -> Road {
        let gd0 = params.road_class.gd_n0();
        let mut road = Road {
            dx: params.road_knot_spacing,
            inv_dx: 1.0 / params.road_knot_spacing,
            ..Road::default()
        };
        if gd0 == 0.0 {
            return road;
        }
        let n = params.n_road as usize;
        // `validate` keeps N_road >= 2; the guard only keeps a bad call from dividing by 0.
        let dn = (params.n_max - params.n_min) / n.saturating_sub(1).max(1) as f64;
        let mut rng = SplitMix64::new(params.road_seed);
        for i in 0..n {
            let ni = params.n_min + i as f64 * dn;
            let gd = gd0 * (ni / params.n0).powi(-2);
            road.amplitude.push((2.0 * gd * dn).sqrt());
            road.wavenumber.push(2.0 * PI * ni);
            road.phase.push(rng.next_phase());
        }
        road.slope_amplitude = road
            .amplitude
            .iter()
            .zip(&road.wavenumber)
            .map(|(a, k)| a * k)
            .collect();
        // Same operations as `exact(0)`, so that the profile starts at exactly 0.
        road.offset = road
            .amplitude
            .iter()
            .zip(&road.phase)
            .map(|(a, p)| a * p.sin_cos().1)
            .sum();
        road.synthesis = params.road_synthesis;
        if road.synthesis == RoadSynthesis::Rotation {
            (road.turn_sin, road.turn_cos) = road
                .wavenumber
                .iter()
                .map(|k| (k * road.dx).sin_cos())
                .unzip();
            let (s, c): (Vec<f64>, Vec<f64>) = road.phase.iter().map(|p| p.sin_cos()).unzip();
            road.lane_offset = road.lane_sums(&c, &s).0;
        }
        road
    }

    /// `(sum a_i c_i, -sum a_i k_i s_i)` in four lanes added pairwise (the rotation
    /// synthesis' order: independent lanes instead of one chain of 200 additions).
    fn lane_sums(&self, c: &[f64], s: &[f64]) -> (f64, f64) {
        let mut z = [0.0; 4];
        let mut dz = [0.0; 4];
        let n = c.len();
        let (a, ak) = (&self.amplitude[..n], &self.slope_amplitude[..n]);
        let quads = a.chunks_exact(4).zip(ak.chunks_exact(4));
        for ((a4, ak4), (c4, s4)) in quads.zip(c.chunks_exact(4).zip(s.chunks_exact(4))) {
            for l in 0..4 {
                z[l] += a4[l] * c4[l];
                dz[l] -= ak4[l] * s4[l];
            }
        }
        for i in n - n % 4..n {
            z[i % 4] += a[i] * c[i];
            dz[i % 4] -= ak[i] * s[i];
        }
        (
            (z[0] + z[1]) + (z[2] + z[3]),
            (dz[0] + dz[1]) + (dz[2] + dz[3]),
        )
    }

    /// Appends knots up to `count` by the rotation synthesis. Knot `j` is computed from
    /// the libm anchor at `j - j % ROTATION_ANCHOR_KNOTS` by `j % ROTATION_ANCHOR_KNOTS`
    /// rotations, so its bits depend on its index only (as the exact synthesis'): a
    /// table grown in any pieces is the table built at once.
    fn rotate_knots(&mut self, count: usize) {
        let n = self.harmonics();
        let (mut c, mut s) = (vec![0.0; n], vec![0.0; n]);
        let mut k = self.knots.len();
        while k < count {
            let anchor = k - k % ROTATION_ANCHOR_KNOTS;
            // The exact synthesis' argument at the anchor, `k_i x + phi_i`.
            let x = anchor as f64 * self.dx;
            for i in 0..n {
                (s[i], c[i]) = (self.wavenumber[i] * x + self.phase[i]).sin_cos();
            }
            let end = (anchor + ROTATION_ANCHOR_KNOTS).min(count);
            for j in anchor..end {
                if j >= k {
                    let (z, dz) = self.lane_sums(&c, &s);
                    self.knots.push([z - self.lane_offset, dz]);
                }
                let turn = self.turn_sin[..n].iter().zip(&self.turn_cos[..n]);
                for ((ci, si), (ts, tc)) in c.iter_mut().zip(s.iter_mut()).zip(turn) {
                    let (c0, s0) = (*ci, *si);
                    *ci = c0 * tc - s0 * ts;
                    *si = s0 * tc + c0 * ts;
                }
            }
            k = end;
        }
    }

    pub fn is_flat(&self) -> bool {
        self.amplitude.is_empty()
    }

    /// The phases, in draw order.
    pub fn phases(&self) -> &[f64] {
        &self.phase
    }

    /// Exact profile (sum of the cosines) and its slope at distance `x`, offset so that
    /// `z_r(0) = 0`.
    pub fn exact(&self, x: f64) -> (f64, f64) {
        let mut z = 0.0;
        let mut dz = 0.0;
        let terms = self.amplitude.iter().zip(&self.slope_amplitude);
        for ((a, ak), (k, p)) in terms.zip(self.wavenumber.iter().zip(&self.phase)) {
            let (s, c) = (k * x + p).sin_cos();
            z += a * c;
            dz -= ak * s;
        }
        (z - self.offset, dz)
    }

    /// Distance up to which the table is built, m.
    pub fn covered(&self) -> f64 {
        if self.knots.len() < 2 {
            0.0
        } else {
            (self.knots.len() - 1) as f64 * self.dx
        }
    }

    /// Number of knots in the table.
    pub fn knot_count(&self) -> usize {
        self.knots.len()
    }

    /// Most knots this road's table may hold: [`MAX_ROAD_KNOTS`], fewer when `N_road`
    /// makes each knot costly (at most [`MAX_ROAD_TABLE_TERMS`] cosines to build).
    pub fn knot_capacity(&self) -> usize {
        MAX_ROAD_KNOTS.min(MAX_ROAD_TABLE_TERMS / self.amplitude.len().max(1))
    }

    /// Farthest distance the table can ever cover (its capacity), m: beyond it `eval`
    /// sums the `N_road` harmonics at every evaluation (0 for a flat road).
    pub fn reach(&self) -> f64 {
        if self.is_flat() {
            0.0
        } else {
            self.knot_capacity().saturating_sub(1) as f64 * self.dx
        }
    }

    /// Number of harmonics summed by `exact`.
    pub fn harmonics(&self) -> usize {
        self.amplitude.len()
    }

    /// Builds the table up to `count` knots, at most [`Self::knot_capacity`] (no-op for
    /// a flat road).
    pub fn build_knots(&mut self, count: usize) {
        if self.is_flat() {
            return;
        }
        let count = count.min(self.knot_capacity());
        if count <= self.knots.len() {
            return;
        }
        self.knots.reserve(count - self.knots.len());
        // Another plant of this process may have built these knots already (same bits).
        let key = self.table_key();
        if let Some(known) = table_cache::lookup(&key) {
            let have = known.len().min(count);
            if have > self.knots.len() {
                self.knots.extend_from_slice(&known[self.knots.len()..have]);
            }
        }
        if count > self.knots.len() {
            match self.synthesis {
                RoadSynthesis::Exact => {
                    for k in self.knots.len()..count {
                        let (z, dz) = self.exact(k as f64 * self.dx);
                        self.knots.push([z, dz]);
                    }
                }
                RoadSynthesis::Rotation => self.rotate_knots(count),
            }
            table_cache::offer(&key, &self.knots);
        }
        self.set_knot_span();
    }

    /// Updates `last_knot` after the table changed.
    fn set_knot_span(&mut self) {
        self.last_knot = self.knots.len().saturating_sub(1) as f64;
    }

    /// Everything a knot's value depends on besides its index.
    fn table_key(&self) -> table_cache::RoadKey {
        table_cache::RoadKey {
            synthesis: self.synthesis,
            dx: self.dx.to_bits(),
            offset: self.offset.to_bits(),
            harmonics: self
                .amplitude
                .iter()
                .zip(&self.wavenumber)
                .zip(&self.phase)
                .map(|((a, k), p)| [a.to_bits(), k.to_bits(), p.to_bits()])
                .collect(),
        }
    }

    /// Knots that cover `[0, x_max]` plus one of margin (saturating; capped by callers).
    fn knots_for(&self, x_max: f64) -> usize {
        // Saturating float-to-int cast (NaN gives 0).
        ((x_max / self.dx).ceil() as usize).saturating_add(2)
    }

    /// Plans the table for a run over `[0, x_max]` without building it (see the type).
    pub fn plan(&mut self, x_max: f64) {
        if !self.is_flat() {
            self.planned = self.knots_for(x_max).min(self.knot_capacity());
        }
    }

    /// Plans `count` knots (a restored state's table), at most the capacity.
    pub fn plan_knots(&mut self, count: usize) {
        if !self.is_flat() {
            self.planned = count.min(self.knot_capacity());
        }
    }

    /// Knots planned or built, whichever is more (what a saved state records).
    pub fn planned_count(&self) -> usize {
        self.planned.max(self.knots.len())
    }

    /// Distance the planned table will cover, m (0 for a flat road).
    pub fn planned_covered(&self) -> f64 {
        self.planned_count().saturating_sub(1) as f64 * self.dx
    }

    /// Extends the table so that it covers `[0, x_max]` (plus a knot of margin), as far
    /// as its capacity allows; beyond that `eval` sums the harmonics.
    pub fn ensure_covered(&mut self, x_max: f64) {
        if self.is_flat()
            || x_max.is_nan()
            || x_max < self.covered()
            || self.knots.len() >= self.knot_capacity()
        {
            return;
        }
        let needed = self.knots_for(x_max);
        // Grow geometrically (few extensions, each copied into the process cache) but by
        // at most MAX_ROAD_GROWTH_TERMS beyond the need (no call builds far ahead), and
        // not past the plan while the need is within it. The growth never changes a
        // result: every lookup of the step is within `needed`, and knots are the same
        // bits however the table grew.
        let lookahead = MAX_ROAD_GROWTH_TERMS / self.harmonics().max(1);
        let geometric = (self.knots.len() * 3 / 2).min(self.knots.len().saturating_add(lookahead));
        let mut count = needed.max(geometric).max(16);
        if needed <= self.planned {
            count = count.min(self.planned);
        }
        // Clamped to the capacity by `build_knots`.
        self.build_knots(count);
    }

    /// Table height and slope at `x` (cubic Hermite between knots). Beyond the table
    /// (not extended yet, or past its capacity) it falls back to the exact sum.
    #[inline(always)]
    pub fn eval(&self, x: f64) -> (f64, f64) {
        if self.is_flat() {
            return (0.0, 0.0);
        }
        let u = x * self.inv_dx;
        // Compared as floats before the cast, so no distance (huge, NaN) can index past
        // the table: u in [0, len - 1) gives i + 1 < len.
        if !(u >= 0.0 && u < self.last_knot) {
            return self.beyond_table(x);
        }
        // Truncation is floor for u >= 0 (and cheaper than a libm call); u < 2^22 here,
        // so the signed cast is exact and cheaper than the unsigned one.
        let k = u as i64;
        let s = u - k as f64;
        let i = k as usize;
        let [[z0, d0], [z1, d1]] = match self.knots.get(i..i + 2) {
            Some(&[a, b]) => [a, b],
            _ => return self.beyond_table(x),
        };
        let dx = self.dx;
        let s2 = s * s;
        let s3 = s2 * s;
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        let z = h00 * z0 + h10 * dx * d0 + h01 * z1 + h11 * dx * d1;
        let g00 = 6.0 * s2 - 6.0 * s;
        let g10 = 3.0 * s2 - 4.0 * s + 1.0;
        let g11 = 3.0 * s2 - 2.0 * s;
        let slope = g00 * (z0 - z1) * self.inv_dx + g10 * d0 + g11 * d1;
        (z, slope)
    }

    /// `eval` outside the table: the exact sum (out of line, so that the table lookup
    /// inlined into the integrator stays small).
    #[cold]
    #[inline(never)]
    fn beyond_table(&self, x: f64) -> (f64, f64) {
        self.exact(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_test_vector_of_the_spec() {
        let mut r = SplitMix64::new(1);
        assert_eq!(r.next_u64(), 10451216379200822465);
        assert_eq!(r.next_u64(), 13757245211066428519);
        assert_eq!(r.next_u64(), 17911839290282890590);
        let road = Road::new(&PlantParams::default());
        let expect = [3.559811364734998, 4.685884979595577, 6.100990234567479];
        for (got, want) in road.phases().iter().zip(expect) {
            assert_eq!(*got, want);
        }
    }

    #[test]
    fn knots_from_the_process_cache_have_the_bits_of_a_fresh_build() {
        // Road 1 builds 700 knots; road 2 (same road) takes them and builds on to 1200;
        // road 3 (another seed) must not see them. Every knot is checked against the sum.
        let p = PlantParams {
            road_seed: 0x5eed_cace,
            ..PlantParams::default()
        };
        let mut first = Road::new(&p);
        first.build_knots(700);
        let mut second = Road::new(&p);
        second.build_knots(1200);
        let mut other = Road::new(&PlantParams {
            road_seed: 0x5eed_cacf,
            ..p.clone()
        });
        other.build_knots(900);
        for road in [&first, &second, &other] {
            for (k, knot) in road.knots.iter().enumerate() {
                let (z, dz) = road.exact(k as f64 * road.dx);
                assert_eq!(
                    [knot[0].to_bits(), knot[1].to_bits()],
                    [z.to_bits(), dz.to_bits()]
                );
            }
        }
        assert_eq!((first.knots.len(), second.knots.len()), (700, 1200));
        assert_eq!(&second.knots[..700], &first.knots[..]);
        assert_ne!(other.knots[5], second.knots[5]);
        // A shorter request after a longer table exists takes exactly what it asks for.
        let mut third = Road::new(&p);
        third.build_knots(300);
        assert_eq!(&third.knots[..], &second.knots[..300]);
    }

    #[test]
    fn profile_starts_at_zero_and_hermite_matches_knots() {
        let mut road = Road::new(&PlantParams::default());
        road.ensure_covered(10.0);
        assert!(road.exact(0.0).0.abs() < 1e-17);
        let (z, _) = road.eval(0.0);
        assert!(z.abs() < 1e-17);
        for k in [3usize, 17, 1000] {
            let x = k as f64 * 0.005;
            let (z, d) = road.eval(x);
            let (ze, de) = road.exact(x);
            assert!((z - ze).abs() < 1e-15 && (d - de).abs() < 1e-12, "{k}");
        }
    }
}
