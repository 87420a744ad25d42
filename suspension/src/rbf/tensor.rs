//! The network's evaluation on a full tensor grid of Gaussians (the shipped grids): the
//! sums separate by axis, so each neuron costs two multiply-adds.

use super::{AxisFactors, Evaluation, Factorisation};

/// The evaluation on a full tensor grid from the per-axis factors `t_i` and their
/// derivatives `d_i = dt_i/dchi_i`: `F = sum W t0 t1 t2`, `dF/dchi0 = sum W d0 t1 t2`, ...
/// and `sum h^2` is a product of per-axis sums, so each neuron costs two multiply-adds.
pub(super) fn tensor_evaluation(
    weights: &[f64],
    f: &Factorisation,
    a: [&AxisFactors; 3],
    h: &mut [f64],
    fill_basis: bool,
) -> Evaluation {
    let n = [f.axis[0].len(), f.axis[1].len(), f.axis[2].len()];
    // A fixed axis-0 length unrolls the inner sums (the shipped grids have 6 and 7; same
    // operations in the same order, so the same bits).
    let (out, g) = match (n[0], fill_basis) {
        (6, true) => tensor_sweep::<6, true>(weights, n, a, h),
        (6, false) => tensor_sweep::<6, false>(weights, n, a, h),
        (7, true) => tensor_sweep::<7, true>(weights, n, a, h),
        (7, false) => tensor_sweep::<7, false>(weights, n, a, h),
        (_, true) => tensor_sweep::<0, true>(weights, n, a, h),
        (_, false) => tensor_sweep::<0, false>(weights, n, a, h),
    };
    Evaluation {
        output: out,
        basis_sq_sum: a[0].sq * a[1].sq * a[2].sq,
        gradient: g,
    }
}

/// The neuron loop of [`tensor_evaluation`]: returns the output and its gradient, and
/// fills `h` with `FILL`. `N` is the axis-0 length when known at compile time (0: `n[0]`).
#[inline(always)]
fn tensor_sweep<const N: usize, const FILL: bool>(
    weights: &[f64],
    n: [usize; 3],
    a: [&AxisFactors; 3],
    h: &mut [f64],
) -> (f64, [f64; 3]) {
    let n0 = if N > 0 { N } else { n[0] };
    let (n1, n2) = (n[1], n[2]);
    // Local copies: the compiler then keeps axis 0 in registers across the rows (through
    // the references it reloads them after every store to `h`).
    let (t0, d0) = (a[0].t, a[0].d);
    let (t0, d0) = (&t0[..n0], &d0[..n0]);
    let (t1, d1) = (&a[1].t[..n1], &a[1].d[..n1]);
    let (t2, d2) = (&a[2].t[..n2], &a[2].d[..n2]);
    let mut out = 0.0;
    let mut g = [0.0f64; 3];
    let mut w_rows = weights[..n0 * n1 * n2].chunks_exact(n0);
    let mut h_rows = h[..n0 * n1 * n2].chunks_exact_mut(n0);
    for (&t2c, &d2c) in t2.iter().zip(d2) {
        for (&t1b, &d1b) in t1.iter().zip(d1) {
            let (Some(w), Some(hr)) = (w_rows.next(), h_rows.next()) else {
                unreachable!("n0 n1 n2 rows");
            };
            let t12 = t1b * t2c;
            let (mut s, mut sd) = (0.0, 0.0);
            for k in 0..n0 {
                s += w[k] * t0[k];
                sd += w[k] * d0[k];
            }
            if FILL {
                // Its own loop: the products vectorise, the sums above stay in order.
                for (hk, &t0k) in hr.iter_mut().zip(t0) {
                    *hk = t0k * t12;
                }
            }
            out += t12 * s;
            g[0] += t12 * sd;
            g[1] += d1b * t2c * s;
            g[2] += t1b * d2c * s;
        }
    }
    (out, g)
}
