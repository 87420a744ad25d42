//! The ISO 8608 road of plant.md section 6: spectrum, RMS, determinism, table accuracy.

use suspension::plant::{
    Plant, PlantInputs, PlantParams, Road, RoadClass, RoadSynthesis, SplitMix64,
};

/// In-place iterative radix-2 FFT of (re, im); `re.len()` must be a power of two.
fn fft(re: &mut [f64], im: &mut [f64]) {
    let n = re.len();
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let ang = -2.0 * std::f64::consts::PI / len as f64;
        for start in (0..n).step_by(len) {
            for k in 0..len / 2 {
                let (s, c) = (ang * k as f64).sin_cos();
                let (a, b) = (start + k, start + k + len / 2);
                let tr = re[b] * c - im[b] * s;
                let ti = re[b] * s + im[b] * c;
                re[b] = re[a] - tr;
                im[b] = im[a] - ti;
                re[a] += tr;
                im[a] += ti;
            }
        }
        len <<= 1;
    }
}

struct Spectrum {
    df: f64,
    /// One-sided PSD (m^3) at k * df.
    g: Vec<f64>,
    rms: f64,
}

/// Hann-windowed periodogram of the exact profile sampled every `dx` over `n` samples.
fn spectrum(road: &Road, dx: f64, n: usize) -> Spectrum {
    let z: Vec<f64> = (0..n).map(|i| road.exact(i as f64 * dx).0).collect();
    let mean = z.iter().sum::<f64>() / n as f64;
    let rms = (z.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
    let w: Vec<f64> = (0..n)
        .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos())
        .collect();
    let u = w.iter().map(|v| v * v).sum::<f64>() / n as f64;
    let mut re: Vec<f64> = z.iter().zip(&w).map(|(a, b)| (a - mean) * b).collect();
    let mut im = vec![0.0; n];
    fft(&mut re, &mut im);
    let g = (0..n / 2)
        .map(|k| 2.0 * dx / (n as f64 * u) * (re[k] * re[k] + im[k] * im[k]))
        .collect();
    Spectrum {
        df: 1.0 / (n as f64 * dx),
        g,
        rms,
    }
}

#[test]
fn rms_and_psd_follow_iso_8608_for_classes_a_b_c() {
    for (class, seed) in [
        (RoadClass::A, 11u64),
        (RoadClass::B, 12),
        (RoadClass::C, 13),
    ] {
        let params = PlantParams {
            road_class: class,
            road_seed: seed,
            ..PlantParams::default()
        };
        let road = Road::new(&params);
        // 3.3 km sampled every 10 cm (Nyquist 5 cycles/m, above n_max = 2.83).
        let s = spectrum(&road, 0.1, 1 << 15);
        let gd0 = class.gd_n0();
        let n0 = params.n0;
        let dn = (params.n_max - params.n_min) / (params.n_road - 1) as f64;
        // Band edges snapped to midpoints between the road's spatial frequencies.
        let snap = |n: f64| params.n_min + (((n - params.n_min) / dn).round() - 0.5) * dn;
        let edges = [0.05, 0.1, 0.2, 0.4, 0.8, 1.6].map(snap);
        let top = params.n_max + 0.5 * dn;
        let iso_band = |lo: f64, hi: f64| gd0 * n0 * n0 * (1.0 / lo - 1.0 / hi);
        let measured_band = |lo: f64, hi: f64| {
            s.g.iter()
                .enumerate()
                .filter(|(k, _)| (lo..hi).contains(&(*k as f64 * s.df)))
                .map(|(_, g)| g * s.df)
                .sum::<f64>()
        };
        let mut points = Vec::new();
        let mut worst = 0.0f64;
        for (i, lo) in edges.iter().enumerate() {
            let hi = edges.get(i + 1).copied().unwrap_or(top);
            let (m, iso) = (measured_band(*lo, hi), iso_band(*lo, hi));
            let err = m / iso - 1.0;
            worst = worst.max(err.abs());
            points.push((((lo * hi).sqrt()).ln(), (m / (hi - lo)).ln()));
            assert!(
                err.abs() < 0.10,
                "{class:?} band {lo:.3}-{hi:.3}: PSD {m:e} vs ISO {iso:e} ({err:+.3})"
            );
        }
        // Least-squares slope of log band-averaged PSD against log frequency.
        let np = points.len() as f64;
        let (mx, my) = (
            points.iter().map(|p| p.0).sum::<f64>() / np,
            points.iter().map(|p| p.1).sum::<f64>() / np,
        );
        let slope = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
            / points.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
        // RMS above 0.05 cycles/m (wavelengths below 20 m) against ISO.
        let band_rms = measured_band(edges[0], top).sqrt();
        let iso_rms = iso_band(edges[0], top).sqrt();
        // Full-band RMS against the generator's own variance sum_i G_d(n_i) dn, and the
        // continuous ISO integral over [n_min, n_max] for information.
        let discrete: f64 = (0..params.n_road)
            .map(|i| gd0 * ((params.n_min + i as f64 * dn) / n0).powi(-2) * dn)
            .sum();
        let iso_full = (gd0 * n0 * n0 * (1.0 / params.n_min - 1.0 / params.n_max)).sqrt();
        println!(
            "{class:?}: worst octave-band PSD error {:.2} %, fitted slope {slope:.4}; RMS(n>0.05) {band_rms:e} vs ISO {iso_rms:e} ({:+.2} %); \
             full RMS {:e} vs generator {:e} ({:+.2} %) vs continuous ISO {iso_full:e} ({:+.1} %)",
            worst * 100.0,
            (band_rms / iso_rms - 1.0) * 100.0,
            s.rms,
            discrete.sqrt(),
            (s.rms / discrete.sqrt() - 1.0) * 100.0,
            (s.rms / iso_full - 1.0) * 100.0
        );
        assert!((slope + 2.0).abs() < 0.1, "{class:?}: slope {slope}");
        assert!(
            (band_rms / iso_rms - 1.0).abs() < 0.10,
            "{class:?}: {band_rms} vs {iso_rms}"
        );
        assert!(
            (s.rms / discrete.sqrt() - 1.0).abs() < 0.05,
            "{class:?}: {} vs {}",
            s.rms,
            discrete.sqrt()
        );
    }
}

#[test]
fn the_same_seed_gives_the_same_bits_and_another_seed_another_road() {
    let params = PlantParams {
        road_seed: 42,
        ..PlantParams::default()
    };
    let a = Road::new(&params);
    let b = Road::new(&params);
    let c = Road::new(&PlantParams {
        road_seed: 43,
        ..params.clone()
    });
    assert_eq!(a.phases(), b.phases());
    assert_ne!(a.phases(), c.phases());
    // Two plants on the same road: identical bits over 1 s of driving.
    let inputs = PlantInputs::default();
    let mut p1 = Plant::new(params.clone(), &inputs, 0.0, Some(1.0)).unwrap();
    let mut p2 = Plant::new(params.clone(), &inputs, 0.0, None).unwrap();
    for k in 0..1000u64 {
        let t = k as f64 * 1e-3;
        p1.step(t, 1e-3, &inputs).unwrap();
        p2.step(t, 1e-3, &inputs).unwrap();
        assert_eq!(p1.outputs().z_r.to_bits(), p2.outputs().z_r.to_bits());
        assert_eq!(p1.outputs().z_s.to_bits(), p2.outputs().z_s.to_bits());
    }
    assert!(
        p1.outputs().z_r.abs() > 1e-5,
        "the road is not flat: {}",
        p1.outputs().z_r
    );
}

#[test]
fn profile_starts_at_zero_under_the_wheel() {
    let inputs = PlantInputs::default();
    let plant = Plant::new(PlantParams::default(), &inputs, 3.0, Some(4.0)).unwrap();
    assert_eq!(plant.outputs().z_r, 0.0);
    assert_eq!(plant.outputs().z_s, 0.0);
}

#[test]
fn hermite_table_matches_the_exact_sum_on_class_b() {
    let params = PlantParams::default();
    assert_eq!(params.road_class, RoadClass::B);
    let mut road = Road::new(&params);
    road.ensure_covered(100.0);
    let mut rng = SplitMix64::new(5);
    let (mut ez, mut es) = (0.0f64, 0.0f64);
    for _ in 0..30_000 {
        let x = 100.0 * ((rng.next_u64() >> 11) as f64 * 2f64.powi(-53));
        let (z, slope) = road.eval(x);
        let (ze, se) = road.exact(x);
        ez = ez.max((z - ze).abs());
        es = es.max((slope - se).abs());
    }
    let v = params.speed_mps();
    println!("Hermite table vs exact sum on class B over 100 m: max |dz_r| = {ez:e} m, max |dzr_dot| = {:e} m/s at {} km/h", es * v, params.speed_kmh);
    assert!(ez < 1e-9, "{ez:e}");
    assert!(es * v < 5e-6, "{:e}", es * v);
}

/// The road table is planned at initialization and built as the steps reach it: nothing
/// is built before the first step, a run to its stop time builds exactly the table a build
/// up front would (ceil(distance / dx) + 2 knots), holding the same bits at every knot.
#[test]
fn the_table_is_built_as_the_steps_reach_it_to_the_plan() {
    let params = PlantParams::default();
    let inputs = PlantInputs::default();
    let stop = 0.5;
    let mut lazy = Plant::new(params.clone(), &inputs, 0.0, Some(stop)).unwrap();
    let distance = params.speed_mps() * stop;
    let planned = (distance / params.road_knot_spacing).ceil() as usize + 2;
    assert_eq!(lazy.road().knot_count(), 0);
    assert_eq!(lazy.road().planned_count(), planned);
    let mut full = Road::new(&params);
    full.build_knots(planned);
    for k in 0..500u64 {
        lazy.step(k as f64 * 1e-3, 1e-3, &inputs).unwrap();
        assert!(lazy.road().knot_count() <= planned);
    }
    assert_eq!(
        lazy.road().knot_count(),
        planned,
        "built to the plan, no more"
    );
    let dx = params.road_knot_spacing;
    for k in [0, 1, planned / 2, planned - 2] {
        for s in [0.0, 0.25, 0.5] {
            let x = (k as f64 + s) * dx;
            assert_eq!(lazy.road().eval(x), full.eval(x), "x = {x}");
        }
    }
}

fn rotation(p: &PlantParams) -> PlantParams {
    PlantParams {
        road_synthesis: RoadSynthesis::Rotation,
        ..p.clone()
    }
}

#[test]
fn the_rotation_synthesis_is_the_exact_profile_within_round_off() {
    // 500 m (100,000 knots). The bound is a thousandth of what plant.md allows the table
    // itself on class B (1e-9 m in z_r, 6e-7 m/s in zr_dot at 40 km/h, so 5.4e-8 in the
    // slope), scaled with the amplitude (64 times on class H).
    for (class, scale) in [(RoadClass::B, 1.0), (RoadClass::H, 64.0)] {
        let p = PlantParams {
            road_class: class,
            ..PlantParams::default()
        };
        let mut exact = Road::new(&p);
        let mut rotated = Road::new(&rotation(&p));
        exact.ensure_covered(500.0);
        rotated.ensure_covered(500.0);
        let (mut dz, mut dslope, mut moved) = (0.0f64, 0.0f64, 0);
        for k in 0..100_000 {
            let x = k as f64 * 0.005 + 0.0013;
            let ((z, slope), (zr, slope_r)) = (exact.eval(x), rotated.eval(x));
            dz = dz.max((z - zr).abs());
            dslope = dslope.max((slope - slope_r).abs());
            moved += usize::from(z != zr);
        }
        println!("{class:?}, 500 m: largest difference {dz:e} m in z_r, {dslope:e} in the slope");
        assert!(dz < 1e-12 * scale, "{class:?}: {dz:e} m");
        assert!(dslope < 5.4e-11 * scale, "{class:?}: {dslope:e}");
        // Other bits (it is another sum), and a profile of its own size, not zero.
        assert!(moved > 50_000, "{class:?}: {moved}");
        assert!(rotated.eval(123.4567).0.abs() > 1e-4 * scale);
        // The profile starts at exactly 0 under the wheel, as the exact one does.
        assert_eq!(rotated.eval(0.0).0, 0.0);
    }
}

#[test]
fn a_rotation_table_grown_in_pieces_has_the_bits_of_one_built_at_once() {
    // Pieces that end inside anchor blocks (256 knots) and a second road of the same
    // parameters that takes the first's knots from the process-wide cache.
    let p = rotation(&PlantParams {
        road_seed: 0x0071_7a7e,
        ..PlantParams::default()
    });
    let mut pieces = Road::new(&p);
    for x in [1.3, 7.77, 40.001, 120.0] {
        pieces.ensure_covered(x);
    }
    let mut once = Road::new(&p);
    once.build_knots(pieces.knot_count());
    let mut cached = Road::new(&p);
    cached.ensure_covered(60.0);
    // The exact synthesis of the same road must not be served the rotated knots.
    let mut exact = Road::new(&PlantParams {
        road_synthesis: RoadSynthesis::Exact,
        ..p.clone()
    });
    exact.ensure_covered(120.0);
    let mut differs = 0;
    for k in 0..20_000 {
        let x = k as f64 * 0.006 + 0.0007;
        let bits = |r: &Road| {
            let (z, s) = r.eval(x);
            (z.to_bits(), s.to_bits())
        };
        assert_eq!(bits(&pieces), bits(&once), "x = {x}");
        if x < 60.0 {
            assert_eq!(bits(&cached), bits(&once), "x = {x}");
        }
        differs += usize::from(bits(&exact) != bits(&once));
    }
    assert!(differs > 10_000, "{differs}");
    let err = RoadSynthesis::parse("fast").unwrap_err().to_string();
    assert!(
        err.contains("road_synthesis") && err.contains("rotation"),
        "{err}"
    );
}

#[test]
fn a_plant_on_the_rotated_road_follows_the_plant_on_the_exact_road() {
    // 2 s on class B at 40 km/h: the states differ by round-off carried through the
    // dynamics, far below the accuracy contract of plant.md (1e-6 m in z_s).
    let p = PlantParams::default();
    let u = PlantInputs::default();
    let mut a = Plant::new(p.clone(), &u, 0.0, Some(2.0)).unwrap();
    let mut b = Plant::new(rotation(&p), &u, 0.0, Some(2.0)).unwrap();
    let (mut worst, mut travel) = (0.0f64, 0.0f64);
    for k in 0..2000 {
        let t = k as f64 * 1e-3;
        a.step(t, 1e-3, &u).unwrap();
        b.step(t, 1e-3, &u).unwrap();
        worst = worst.max((a.outputs().z_s - b.outputs().z_s).abs());
        travel = travel.max(a.outputs().z_s.abs());
    }
    assert!(worst < 1e-12, "{worst:e} m");
    assert!(travel > 1e-4, "the road moved the body: {travel} m");
}
