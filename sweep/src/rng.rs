//! Counter-based random numbers: every draw is a pure function of the sweep seed, a stream
//! (the axis' name) and the sample number, so a plan does not depend on the order in which
//! it is generated or run, nor on `--jobs`.

/// SplitMix64's output function (Steele, Lea, Flood 2014) applied to `x`.
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A stable 64-bit id of a name (FNV-1a), so streams survive reordering the axes.
pub fn stream_id(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The `j`-th 64-bit draw of sample `k` of `stream` under `seed`.
pub fn draw(seed: u64, stream: u64, k: u64, j: u64) -> u64 {
    splitmix64(splitmix64(splitmix64(seed ^ stream).wrapping_add(k)).wrapping_add(j))
}

/// A draw as a float in [0, 1) (53 bits).
pub fn unit(x: u64) -> f64 {
    (x >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
}

/// A draw as a float in (0, 1), safe for `ln` (52 bits: with 53, the largest value
/// would round to 1).
pub fn open_unit(x: u64) -> f64 {
    ((x >> 12) as f64 + 0.5) * (1.0 / 4_503_599_627_370_496.0)
}

/// A standard normal variate for sample `k` (Box-Muller on draws 0 and 1).
pub fn std_normal(seed: u64, stream: u64, k: u64) -> f64 {
    let u1 = open_unit(draw(seed, stream, k, 0));
    let u2 = unit(draw(seed, stream, k, 1));
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_matches_the_reference_sequence() {
        // The reference generator with state 1234567: state += golden; output = mix(state).
        // Its first outputs (from the published C code) are:
        let mut state: u64 = 1_234_567;
        let expected = [
            6_457_827_717_110_365_317_u64,
            3_203_168_211_198_807_973,
            9_817_491_932_198_370_423,
        ];
        for e in expected {
            assert_eq!(splitmix64(state), e);
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        }
    }

    #[test]
    fn unit_draws_stay_in_their_intervals() {
        assert_eq!(unit(0), 0.0);
        assert!(unit(u64::MAX) < 1.0);
        assert!(open_unit(0) > 0.0);
        assert!(open_unit(u64::MAX) < 1.0);
    }

    #[test]
    fn normal_draws_have_mean_zero_and_unit_variance() {
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|k| std_normal(7, 11, k)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        // Standard errors: 1/sqrt(n) = 0.007 for the mean, sqrt(2/n) = 0.01 for the variance.
        assert!(mean.abs() < 0.03, "{mean}");
        assert!((var - 1.0).abs() < 0.04, "{var}");
    }

    #[test]
    fn streams_and_samples_are_independent_of_each_other() {
        assert_ne!(draw(1, stream_id("a"), 0, 0), draw(1, stream_id("b"), 0, 0));
        assert_ne!(draw(1, 5, 0, 0), draw(1, 5, 1, 0));
        assert_ne!(draw(1, 5, 0, 0), draw(2, 5, 0, 0));
        assert_eq!(stream_id("road"), stream_id("road"));
    }
}
