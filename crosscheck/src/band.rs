//! The two pass/fail rules of `harness crosscheck`.
//!
//! - [`band_outliers`]: the FMI Cross-Check epsilon band as FMPy computes it
//!   (`fmpy.util.validate_signal`, FMPy 0.3.32): the reference is resampled on 1000 equally
//!   spaced times between its first and last sample (linear interpolation, duplicate times
//!   nudged by 1e-13 s), widened by a running min/max over 20 band samples (window
//!   `[i-10, i+9]`, truncated at the ends as scipy's `reflect` mode does for min/max) and
//!   by `w` = 10 % of the resampled range (10 % of |value| for a constant, 0.5 for a constant
//!   0); a result sample strictly inside the band's time span and outside
//!   `[y_min, y_max]` (linearly interpolated at its time) is an outlier.
//!   `fmpy.util.validate_result` reports the largest fraction of outliers over the
//!   variables; `fmpy.cross_check.validate_result`, the Cross-Check repository's
//!   validator, calls more than 10 % a problem (the default of `harness crosscheck`), and
//!   FMPy's HTML report colours 0 green, up to 10 % yellow.
//!   With 1000 band samples, content faster than a band step (wheel hop and lift-off
//!   spikes over 20 s) leaves a few samples of even an identical signal outside.
//! - [`strict`]: `|a - b| <= atol + rtol * |b|` at every compared point (`b` the reference).
//!
//! `tests/python/test_crosscheck_band.py` checks the band against FMPy on the same data.

/// FMPy's band parameters (`validate_signal(num=1000, dx=20, dy=0.1)`).
pub const BAND_SAMPLES: usize = 1000;
pub const BAND_WINDOW: usize = 20;
pub const BAND_DY: f64 = 0.1;

/// The band and the outliers of one signal.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    pub t_band: Vec<f64>,
    pub y_min: Vec<f64>,
    pub y_max: Vec<f64>,
    /// Indices of the result samples outside the band.
    pub outliers: Vec<usize>,
    /// Number of result samples (the denominator of FMPy's outlier fraction).
    pub samples: usize,
}

impl Band {
    /// FMPy's `rel_out`: outliers / samples.
    pub fn outlier_fraction(&self) -> f64 {
        if self.samples == 0 {
            0.0
        } else {
            self.outliers.len() as f64 / self.samples as f64
        }
    }
}

/// `numpy.linspace(start, stop, num)`: `i * step + start`, the last exactly `stop`.
pub fn linspace(start: f64, stop: f64, num: usize) -> Vec<f64> {
    match num {
        0 => Vec::new(),
        1 => vec![start],
        _ => {
            let div = (num - 1) as f64;
            let delta = stop - start;
            let step = delta / div;
            let mut y: Vec<f64> = if step == 0.0 {
                (0..num).map(|i| i as f64 / div * delta + start).collect()
            } else {
                (0..num).map(|i| i as f64 * step + start).collect()
            };
            y[num - 1] = stop;
            y
        }
    }
}

/// `numpy.interp(x, xp, fp)` for increasing `xp`: constant beyond the ends, exact at the
/// knots, `slope * (x - xp[j]) + fp[j]` inside (NumPy's order of operations).
pub fn interp(x: &[f64], xp: &[f64], fp: &[f64]) -> Vec<f64> {
    assert_eq!(xp.len(), fp.len());
    let n = xp.len();
    let mut out = Vec::with_capacity(x.len());
    if n == 0 {
        return vec![f64::NAN; x.len()];
    }
    for &xv in x {
        if xv.is_nan() {
            out.push(xv);
            continue;
        }
        if xv < xp[0] {
            out.push(fp[0]);
            continue;
        }
        if xv > xp[n - 1] {
            out.push(fp[n - 1]);
            continue;
        }
        // Largest j with xp[j] <= xv.
        let j = xp.partition_point(|&v| v <= xv) - 1;
        if j == n - 1 || xp[j] == xv {
            out.push(fp[j]);
            continue;
        }
        let slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j]);
        let mut r = slope * (xv - xp[j]) + fp[j];
        if r.is_nan() {
            r = slope * (xv - xp[j + 1]) + fp[j + 1];
            if r.is_nan() && fp[j] == fp[j + 1] {
                r = fp[j];
            }
        }
        out.push(r);
    }
    out
}

/// FMPy's band check of result `(t, y)` against reference `(t_ref, y_ref)`.
pub fn band_outliers(t: &[f64], y: &[f64], t_ref: &[f64], y_ref: &[f64]) -> Band {
    assert_eq!(t.len(), y.len());
    assert_eq!(t_ref.len(), y_ref.len());
    if t_ref.is_empty() {
        return Band {
            t_band: Vec::new(),
            y_min: Vec::new(),
            y_max: Vec::new(),
            outliers: Vec::new(),
            samples: t.len(),
        };
    }
    let t_band = linspace(t_ref[0], t_ref[t_ref.len() - 1], BAND_SAMPLES);
    // FMPy makes the reference times strictly increasing by nudging duplicates.
    let mut t_mono = t_ref.to_vec();
    for i in 1..t_mono.len() {
        while t_mono[i - 1] >= t_mono[i] {
            let nudged = t_mono[i] + 1e-13;
            // Where 1e-13 is below half an ulp FMPy would loop forever; step one ulp.
            t_mono[i] = if nudged > t_mono[i] {
                nudged
            } else {
                f64::from_bits(t_mono[i].to_bits() + 1)
            };
        }
    }
    let y_band = interp(&t_band, &t_mono, y_ref);
    let lo = y_band.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = y_band.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let w = if lo == hi {
        if lo == 0.0 {
            0.5
        } else {
            lo.abs() * BAND_DY
        }
    } else {
        (hi - lo) * BAND_DY
    };
    let n = y_band.len();
    let before = BAND_WINDOW / 2;
    let after = BAND_WINDOW - before - 1;
    let mut y_min = Vec::with_capacity(n);
    let mut y_max = Vec::with_capacity(n);
    for i in 0..n {
        let a = i.saturating_sub(before);
        let b = (i + after).min(n - 1);
        let win = &y_band[a..=b];
        y_min.push(win.iter().copied().fold(f64::INFINITY, f64::min) - w);
        y_max.push(win.iter().copied().fold(f64::NEG_INFINITY, f64::max) + w);
    }
    let y_min_i = interp(t, &t_band, &y_min);
    let y_max_i = interp(t, &t_band, &y_max);
    let (t0, t1) = (t_band[0], t_band[n - 1]);
    let outliers = (0..t.len())
        .filter(|&k| (y[k] < y_min_i[k] || y[k] > y_max_i[k]) && t[k] > t0 && t[k] < t1)
        .collect();
    Band {
        t_band,
        y_min,
        y_max,
        outliers,
        samples: t.len(),
    }
}

/// The strict rule at one point: `|a - b| <= atol + rtol * |b|` (NaN never passes).
#[inline]
pub fn strict(a: f64, b: f64, rtol: f64, atol: f64) -> bool {
    (a - b).abs() <= atol + rtol * b.abs()
}

/// How close a point is to failing the strict rule: `|a - b| / (atol + rtol |b|)`
/// (<= 1 passes; infinite for NaN or a zero allowance with a difference).
#[inline]
pub fn strict_ratio(a: f64, b: f64, rtol: f64, atol: f64) -> f64 {
    let d = (a - b).abs();
    if d.is_nan() {
        return f64::INFINITY;
    }
    if d == 0.0 {
        return 0.0;
    }
    d / (atol + rtol * b.abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linspace_and_interp_follow_numpy() {
        assert_eq!(linspace(0.0, 1.0, 5), [0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(linspace(2.0, 2.0, 3), [2.0, 2.0, 2.0]);
        let xp = [0.0, 1.0, 3.0];
        let fp = [0.0, 10.0, 30.0];
        assert_eq!(
            interp(&[-1.0, 0.0, 0.5, 1.0, 2.0, 3.0, 4.0], &xp, &fp),
            [0.0, 0.0, 5.0, 10.0, 20.0, 30.0, 30.0]
        );
    }

    #[test]
    fn identical_signal_has_no_outlier_and_a_shifted_one_does() {
        let t: Vec<f64> = (0..=2000).map(|i| i as f64 * 1e-3).collect();
        let y: Vec<f64> = t.iter().map(|t| (6.0 * t).sin()).collect();
        let band = band_outliers(&t, &y, &t, &y);
        assert!(band.outliers.is_empty());
        // w = 10 % of the range (2) = 0.2, and the running max over 20 band samples (0.04 s)
        // exceeds y by at most 6 * 0.02 = 0.12: an offset of 0.35 is outside everywhere.
        let shifted: Vec<f64> = y.iter().map(|v| v + 0.35).collect();
        let band = band_outliers(&t, &shifted, &t, &y);
        // Only samples strictly inside the band's time span count: not the first and last.
        assert_eq!(band.outliers, (1..2000).collect::<Vec<_>>());
        assert!((band.outlier_fraction() - 1999.0 / 2001.0).abs() < 1e-15);
        // An offset of 0.15 stays within w = 0.2.
        let inside: Vec<f64> = y.iter().map(|v| v + 0.15).collect();
        assert!(band_outliers(&t, &inside, &t, &y).outliers.is_empty());
    }

    #[test]
    fn constant_reference_band_width() {
        let t: Vec<f64> = (0..=100).map(|i| i as f64 * 0.01).collect();
        let zero = vec![0.0; t.len()];
        // Constant 0: w = 0.5.
        let a: Vec<f64> = t.iter().map(|_| 0.49).collect();
        let b: Vec<f64> = t.iter().map(|_| 0.51).collect();
        assert!(band_outliers(&t, &a, &t, &zero).outliers.is_empty());
        assert_eq!(band_outliers(&t, &b, &t, &zero).outliers.len(), 99);
        // Constant 4: w = 0.4.
        let four = vec![4.0; t.len()];
        let c: Vec<f64> = t.iter().map(|_| 4.39).collect();
        let d: Vec<f64> = t.iter().map(|_| 3.59).collect();
        assert!(band_outliers(&t, &c, &t, &four).outliers.is_empty());
        assert_eq!(band_outliers(&t, &d, &t, &four).outliers.len(), 99);
    }

    #[test]
    fn running_window_spans_ten_before_and_nine_after() {
        // A spike in the reference at one band sample widens the band over [i-9, i+10]
        // of the band grid, i.e. samples whose window [j-10, j+9] contains it.
        let t_ref = linspace(0.0, 999.0, 1000);
        let mut y_ref = vec![0.0; 1000];
        y_ref[500] = 10.0;
        let band = band_outliers(&t_ref, &y_ref, &t_ref, &y_ref);
        let wide: Vec<usize> = (0..1000).filter(|&i| band.y_max[i] > 5.0).collect();
        assert_eq!(wide.first(), Some(&491));
        assert_eq!(wide.last(), Some(&510));
    }

    #[test]
    fn strict_rule_and_ratio() {
        assert!(strict(1.0 + 0.9e-6, 1.0, 1e-6, 1e-9));
        assert!(!strict(1.0 + 1.1e-6, 1.0, 1e-6, 1e-9));
        assert!(strict(5e-10, 0.0, 1e-6, 1e-9));
        assert!(!strict(f64::NAN, 0.0, 1e-6, 1e-9));
        assert!((strict_ratio(1.0 + 0.5e-6, 1.0, 1e-6, 0.0) - 0.5).abs() < 1e-9);
        assert_eq!(strict_ratio(2.0, 2.0, 0.0, 0.0), 0.0);
        assert_eq!(strict_ratio(f64::NAN, 2.0, 1e-6, 1e-9), f64::INFINITY);
    }
}
