//! Times building the road table (plant.md section 6: the knots every 5 mm over the
//! distance a run covers) with both syntheses: `exact` (the default: 200 libm cosines
//! per knot) and `rotation` (each harmonic rotated from knot to knot, re-anchored by libm
//! every 256 knots). Prints figures; asserts nothing about time.
//!
//!     cargo bench -p suspension --bench road_table
//!
//! Each build uses a new road seed: the process shares built tables between plants of
//! the same road, and a repeated seed would time that cache instead of the synthesis.

use std::hint::black_box;
use std::time::Instant;
use suspension::plant::{PlantParams, Road, RoadSynthesis};

/// Knots of a 20 s run at 40 km/h (222 m at 5 mm), the table of `fig6a_tau3`.
const KNOTS: usize = 44_446;

fn best_ms(synthesis: RoadSynthesis, first_seed: u64, repeats: u64) -> f64 {
    let mut best = f64::INFINITY;
    for r in 0..repeats {
        let mut road = Road::new(&PlantParams {
            road_synthesis: synthesis,
            road_seed: first_seed + r,
            ..PlantParams::default()
        });
        let start = Instant::now();
        road.build_knots(KNOTS);
        best = best.min(start.elapsed().as_secs_f64() * 1e3);
        black_box(road.eval(100.0));
    }
    best
}

fn main() {
    let repeats = 5;
    let exact = best_ms(RoadSynthesis::Exact, 1_000, repeats);
    let rotation = best_ms(RoadSynthesis::Rotation, 2_000, repeats);
    let per_knot = |ms: f64| ms * 1e6 / KNOTS as f64;
    println!(
        "road table, class B, {KNOTS} knots (20 s at 40 km/h), best of {repeats}: \
         exact {exact:.1} ms ({:.0} ns per knot), rotation {rotation:.1} ms ({:.0} ns per knot): \
         {:.1}x cheaper",
        per_knot(exact),
        per_knot(rotation),
        exact / rotation
    );
}
