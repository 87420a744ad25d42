//! The regularised least-squares fit of the weights (the network is linear in `W`).

use super::grid::{TensorGrid, MAX_AXIS};
use super::{rms_error, Dataset, TrainingError};
use crate::rbf::RbfNetwork;

/// Ridge least squares for the weights (the network is linear in `W`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeastSquaresConfig {
    /// Ridge `lambda` relative to the mean diagonal of the Gram matrix `H^T H`:
    /// minimises `||H W - y||^2 + ridge * mean(diag(H^T H)) * ||W||^2`.
    pub ridge: f64,
}

impl Default for LeastSquaresConfig {
    fn default() -> Self {
        LeastSquaresConfig { ridge: 1e-6 }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeastSquaresReport {
    /// Absolute ridge added to the Gram diagonal.
    pub lambda: f64,
    /// Training RMS error after the fit, N.
    pub rms: f64,
    /// Largest |weight|, N.
    pub max_weight: f64,
}

/// Fits the weights of `net` (centres and widths fixed) to `data` by ridge least squares.
pub fn fit_least_squares(
    net: &mut RbfNetwork,
    data: &Dataset,
    cfg: &LeastSquaresConfig,
) -> Result<LeastSquaresReport, TrainingError> {
    if data.is_empty() {
        return Err(TrainingError::Config {
            field: "training data".into(),
            problem: "no samples".into(),
        });
    }
    if !(cfg.ridge.is_finite() && cfg.ridge > 0.0) {
        return Err(TrainingError::Config {
            field: "ridge".into(),
            problem: format!("must be > 0, found {}", cfg.ridge),
        });
    }
    let n = net.len();
    let (mut gram, rhs) =
        match TensorGrid::from_network(net).and_then(|g| normal_equations_tensor(&g, data)) {
            Some(r) => r,
            None => normal_equations_dense(net, data),
        };
    let mean_diag = (0..n).map(|j| gram[j * n + j]).sum::<f64>() / n as f64;
    let lambda = cfg.ridge * mean_diag;
    for j in 0..n {
        gram[j * n + j] += lambda;
    }
    let w = cholesky_solve(&gram, &rhs, n)?;
    net.weights_mut().copy_from_slice(&w);
    Ok(LeastSquaresReport {
        lambda,
        rms: rms_error(Some(net), data),
        max_weight: w.iter().fold(0.0f64, |a, x| a.max(x.abs())),
    })
}

/// Upper triangle of `H^T H` (row-major) and `H^T y` by the network's basis.
fn normal_equations_dense(net: &RbfNetwork, data: &Dataset) -> (Vec<f64>, Vec<f64>) {
    // BLOCK samples per sweep over the matrix (read once per block; the inner loop runs
    // along a row, so it vectorises). Every entry is a sum in a fixed order.
    const BLOCK: usize = 8;
    let n = net.len();
    let mut gram = vec![0.0f64; n * n];
    let mut rhs = vec![0.0f64; n];
    let mut hb = vec![vec![0.0f64; n]; BLOCK];
    let mut yb = [0.0f64; BLOCK];
    let samples = data.len();
    let mut start = 0;
    while start < samples {
        let m = BLOCK.min(samples - start);
        for r in 0..BLOCK {
            if r < m {
                net.basis_into(&data.chi[start + r], &mut hb[r]);
                yb[r] = data.target[start + r];
            } else {
                hb[r].iter_mut().for_each(|x| *x = 0.0);
                yb[r] = 0.0;
            }
        }
        for j in 0..n {
            let a: [f64; BLOCK] = std::array::from_fn(|r| hb[r][j]);
            let mut ry = 0.0;
            for r in 0..BLOCK {
                ry += a[r] * yb[r];
            }
            rhs[j] += ry;
            let row = &mut gram[j * n + j..(j + 1) * n];
            let len = row.len();
            let c: [&[f64]; BLOCK] = std::array::from_fn(|r| &hb[r][j..j + len]);
            for k in 0..len {
                row[k] += a[0] * c[0][k]
                    + a[1] * c[1][k]
                    + a[2] * c[2][k]
                    + a[3] * c[3][k]
                    + a[4] * c[4][k]
                    + a[5] * c[5][k]
                    + a[6] * c[6][k]
                    + a[7] * c[7][k];
            }
        }
        start += m;
    }
    (gram, rhs)
}

/// Most distinct values of `chi3` for which [`normal_equations_tensor`] pays off.
const MAX_CURRENT_GROUPS: usize = 64;

/// The normal equations of a tensor grid when the data holds few distinct currents (bench
/// data: one current per stroke). With `h = t2 (x) t1 (x) t0` and `t2` the same for every
/// sample of a current, `sum h h^T = sum_groups (t2 t2^T) (x) sum_samples (u u^T)` with
/// `u = t1 (x) t0`: 54 x 54 products per sample instead of 216 x 216. Same sums up to
/// rounding (products taken in another order).
fn normal_equations_tensor(g: &TensorGrid, data: &Dataset) -> Option<(Vec<f64>, Vec<f64>)> {
    let mut keys: Vec<u64> = Vec::new();
    let mut members: Vec<Vec<usize>> = Vec::new();
    for (k, chi) in data.chi.iter().enumerate() {
        let key = chi[2].to_bits();
        match keys.iter().position(|&x| x == key) {
            Some(i) => members[i].push(k),
            None => {
                if keys.len() == MAX_CURRENT_GROUPS {
                    return None;
                }
                keys.push(key);
                members.push(vec![k]);
            }
        }
    }
    let (n0, n1, n2) = (g.axes[0].len(), g.axes[1].len(), g.axes[2].len());
    let m = n0 * n1;
    let n = m * n2;
    let inv = 1.0 / (2.0 * g.width * g.width);
    let factor = |x: f64, phi: f64| {
        let d = x - phi;
        (-(d * d) * inv).exp()
    };
    let mut gram = vec![0.0f64; n * n];
    let mut rhs = vec![0.0f64; n];
    let mut u = vec![0.0f64; m];
    for (key, idx) in keys.iter().zip(&members) {
        let chi3 = f64::from_bits(*key);
        let mut inner = vec![0.0f64; m * m];
        let mut inner_rhs = vec![0.0f64; m];
        for &k in idx {
            let chi = &data.chi[k];
            let mut t0 = [0.0f64; MAX_AXIS];
            for (t, &p) in t0.iter_mut().zip(&g.axes[0]) {
                *t = factor(chi[0], p);
            }
            for (b, &p1) in g.axes[1].iter().enumerate() {
                let t1 = factor(chi[1], p1);
                for a in 0..n0 {
                    u[a + n0 * b] = t0[a] * t1;
                }
            }
            let y = data.target[k];
            for p in 0..m {
                let up = u[p];
                inner_rhs[p] += up * y;
                let row = &mut inner[p * m + p..(p + 1) * m];
                for (r, &uq) in row.iter_mut().zip(&u[p..]) {
                    *r += up * uq;
                }
            }
        }
        let t2: Vec<f64> = g.axes[2].iter().map(|&p| factor(chi3, p)).collect();
        for c in 0..n2 {
            for p in 0..m {
                rhs[p + m * c] += t2[c] * inner_rhs[p];
            }
            for c2 in c..n2 {
                let s = t2[c] * t2[c2];
                for p in 0..m {
                    let j = p + m * c;
                    let q0 = if c2 == c { p } else { 0 };
                    for q in q0..m {
                        // inner holds the upper triangle: (p, q) or (q, p).
                        let v = if q >= p {
                            inner[p * m + q]
                        } else {
                            inner[q * m + p]
                        };
                        gram[j * n + q + m * c2] += s * v;
                    }
                }
            }
        }
    }
    Some((gram, rhs))
}

/// Solves `A x = b` for symmetric positive definite `A` given by its upper triangle
/// (row-major), by nalgebra's Cholesky factorization.
fn cholesky_solve(a: &[f64], b: &[f64], n: usize) -> Result<Vec<f64>, TrainingError> {
    let upper = |i: usize, j: usize| a[i.min(j) * n + i.max(j)];
    let m = nalgebra::DMatrix::from_fn(n, n, upper);
    let not_pd = || {
        TrainingError::NonFinite(
            "least squares: the regularised Gram matrix is not positive definite; raise the ridge"
                .into(),
        )
    };
    let chol = nalgebra::linalg::Cholesky::new(m).ok_or_else(not_pd)?;
    let x = chol.solve(&nalgebra::DVector::from_column_slice(b));
    if x.iter().all(|v| v.is_finite()) {
        Ok(x.iter().copied().collect())
    } else {
        Err(not_pd())
    }
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::SplitMix64;

    #[test]
    fn cholesky_solves_a_small_system() {
        // [[4, 2], [2, 3]] x = [2, 1] -> x = [0.5, 0].
        let a = vec![4.0, 2.0, 0.0, 3.0];
        let x = cholesky_solve(&a, &[2.0, 1.0], 2).unwrap();
        assert!((x[0] - 0.5).abs() < 1e-15 && x[1].abs() < 1e-15, "{x:?}");
        let bad = vec![1.0, 2.0, 0.0, 1.0];
        assert!(cholesky_solve(&bad, &[1.0, 1.0], 2).is_err());
    }

    #[test]
    fn tensor_normal_equations_match_the_dense_ones() {
        let net = RbfNetwork::default_grid();
        let mut data = Dataset {
            chi: Vec::new(),
            target: Vec::new(),
            current: Vec::new(),
        };
        let mut rng = SplitMix64::new(3);
        let mut uniform = || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        for k in 0..300 {
            let i = [0.0, 1.5, 3.0][k % 3];
            let chi = net.scale(0.09 * uniform() - 0.025, 1.2 * uniform() - 0.6, i);
            data.chi.push(chi);
            data.target.push(100.0 * uniform() - 50.0);
            data.current.push(i);
        }
        let g = TensorGrid::from_network(&net).unwrap();
        let (gt, rt) = normal_equations_tensor(&g, &data).unwrap();
        let (gd, rd) = normal_equations_dense(&net, &data);
        let n = net.len();
        for j in 0..n {
            assert!(
                (rt[j] - rd[j]).abs() <= 1e-12 * (1.0 + rd[j].abs()),
                "rhs {j}"
            );
            for k in j..n {
                let (a, b) = (gt[j * n + k], gd[j * n + k]);
                assert!(
                    (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                    "gram {j},{k}: {a} vs {b}"
                );
            }
        }
    }

    #[test]
    fn tensor_grid_round_trips_the_default_grid() {
        let net = RbfNetwork::default_grid();
        let g = TensorGrid::from_network(&net).unwrap();
        assert_eq!(
            [g.axes[0].len(), g.axes[1].len(), g.axes[2].len()],
            [6, 9, 4]
        );
        assert_eq!(g.centres(), net.centres());
    }
}
