//! Signal helpers of the metrics: windows, RMS, settle time, integral, zero-phase low-pass.

/// Indices `[a, b)` of samples with `from <= t < to`, and `t == to` too when `to` is the
/// last sample of the run (the last window includes the stop time).
pub(super) fn window_range(t: &[f64], from: f64, to: f64, stop: f64) -> (usize, usize) {
    let eps = 1e-9;
    let a = t.partition_point(|&x| x < from - eps);
    let b = if to >= stop - eps {
        t.partition_point(|&x| x <= to + eps)
    } else {
        t.partition_point(|&x| x < to - eps)
    };
    (a, b.max(a))
}

pub fn rms(x: &[f64]) -> Option<f64> {
    if x.is_empty() {
        None
    } else {
        Some((x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt())
    }
}

/// First time from which `|e| <= band` holds through the end of the slice; `None` if the
/// last sample is outside.
pub fn settle_time(t: &[f64], e: &[f64], band: f64) -> Option<f64> {
    match e.iter().rposition(|x| x.is_nan() || x.abs() > band) {
        None => t.first().copied(),
        Some(i) if i + 1 < e.len() => Some(t[i + 1]),
        Some(_) => None,
    }
}

/// Trapezoidal integral.
pub fn integral(t: &[f64], x: &[f64]) -> Option<f64> {
    if t.is_empty() {
        return None;
    }
    Some(
        t.windows(2)
            .zip(x.windows(2))
            .map(|(tt, xx)| 0.5 * (xx[0] + xx[1]) * (tt[1] - tt[0]))
            .sum(),
    )
}

/// Zero-phase second-order Butterworth low-pass (bilinear with prewarping, run forward
/// then backward, each pass started in steady state on its first sample).
pub fn lowpass_zero_phase(x: &[f64], cutoff_hz: f64, h: f64) -> Vec<f64> {
    if x.is_empty() {
        return Vec::new();
    }
    let k = (std::f64::consts::PI * cutoff_hz * h).tan();
    let s2 = std::f64::consts::SQRT_2;
    let norm = 1.0 / (1.0 + s2 * k + k * k);
    let b0 = k * k * norm;
    let b1 = 2.0 * b0;
    let b2 = b0;
    let a1 = 2.0 * (k * k - 1.0) * norm;
    let a2 = (1.0 - s2 * k + k * k) * norm;
    let pass = |input: &mut dyn Iterator<Item = f64>, out: &mut Vec<f64>| {
        let mut first = true;
        let (mut x1, mut x2, mut y1, mut y2) = (0.0, 0.0, 0.0, 0.0);
        for xn in input {
            if first {
                (x1, x2, y1, y2) = (xn, xn, xn, xn);
                first = false;
            }
            let yn = b0 * xn + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
            x2 = x1;
            x1 = xn;
            y2 = y1;
            y1 = yn;
            out.push(yn);
        }
    };
    let mut fwd = Vec::with_capacity(x.len());
    pass(&mut x.iter().copied(), &mut fwd);
    let mut back = Vec::with_capacity(x.len());
    pass(&mut fwd.iter().rev().copied(), &mut back);
    back.reverse();
    back
}
