//! Tensor-grid view of a network: per-axis centre coordinates and one shared width, what
//! the grid refinement moves and what the tensor form of the normal equations uses.

use super::{Dataset, TrainingError};
use crate::rbf::RbfNetwork;

/// Tensor-grid view of a network: per-axis coordinates and one width; the neurons are
/// the full grid in axis-0-fastest order.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct TensorGrid {
    pub(super) axes: [Vec<f64>; 3],
    pub(super) width: f64,
}

impl TensorGrid {
    pub(super) fn from_network(net: &RbfNetwork) -> Option<TensorGrid> {
        let c = net.centres();
        let b = net.widths()[0];
        if net.widths().iter().any(|w| w.to_bits() != b.to_bits()) {
            return None;
        }
        let mut axes: [Vec<f64>; 3] = Default::default();
        for (i, axis) in axes.iter_mut().enumerate() {
            for cj in c {
                if !axis.iter().any(|v: &f64| v.to_bits() == cj[i].to_bits()) {
                    axis.push(cj[i]);
                }
            }
        }
        if axes.iter().any(|a| a.len() > MAX_AXIS) {
            return None;
        }
        let g = TensorGrid { axes, width: b };
        (g.centres() == c).then_some(g)
    }

    pub(super) fn centres(&self) -> Vec<[f64; 3]> {
        let mut out = Vec::new();
        for &c2 in &self.axes[2] {
            for &c1 in &self.axes[1] {
                for &c0 in &self.axes[0] {
                    out.push([c0, c1, c2]);
                }
            }
        }
        out
    }

    pub(super) fn params(&self) -> Vec<f64> {
        let mut p: Vec<f64> = self.axes.iter().flatten().copied().collect();
        p.push(self.width);
        p
    }

    pub(super) fn with_params(&self, p: &[f64]) -> TensorGrid {
        let mut g = self.clone();
        let mut k = 0;
        for axis in g.axes.iter_mut() {
            for v in axis.iter_mut() {
                *v = p[k];
                k += 1;
            }
        }
        g.width = p[k];
        g
    }

    pub(super) fn apply(&self, net: &mut RbfNetwork) -> Result<(), TrainingError> {
        let n = net.len();
        net.set_centres_and_widths(self.centres(), vec![self.width; n])
            .map_err(TrainingError::Network)
    }

    /// `sum_k e_k dF/dtheta` over `data` (e = target - output) for the tied parameters
    /// (axis coordinates, then the width), at the weights `w`.
    pub(super) fn loss_gradient(&self, w: &[f64], data: &Dataset) -> Vec<f64> {
        let (n0, n1, n2) = (self.axes[0].len(), self.axes[1].len(), self.axes[2].len());
        let b = self.width;
        let inv2b2 = 1.0 / (2.0 * b * b);
        let inv_b2 = 1.0 / (b * b);
        let mut g = vec![0.0; n0 + n1 + n2 + 1];
        let mut t = [[0.0f64; MAX_AXIS]; 3];
        let mut d = [[0.0f64; MAX_AXIS]; 3];
        for (chi, y) in data.chi.iter().zip(&data.target) {
            for i in 0..3 {
                for (q, &phi) in self.axes[i].iter().enumerate() {
                    let x = chi[i] - phi;
                    d[i][q] = x;
                    t[i][q] = (-(x * x) * inv2b2).exp();
                }
            }
            let mut f = 0.0;
            let mut acc = [[0.0f64; MAX_AXIS]; 3];
            let mut acc_b = 0.0;
            for c in 0..n2 {
                for bb in 0..n1 {
                    let t12 = t[1][bb] * t[2][c];
                    let r12 = d[1][bb] * d[1][bb] + d[2][c] * d[2][c];
                    let row = n0 * (bb + n1 * c);
                    let mut s_row = 0.0;
                    for a in 0..n0 {
                        let wh = w[row + a] * t[0][a] * t12;
                        s_row += wh;
                        acc[0][a] += wh;
                        acc_b += wh * (d[0][a] * d[0][a] + r12);
                    }
                    f += s_row;
                    acc[1][bb] += s_row;
                    acc[2][c] += s_row;
                }
            }
            let e = y - f;
            // dF/dphi = sum over the tied neurons of w h (chi - phi)/b^2 (eq. 12);
            // dF/db = sum_j w_j h_j ||chi - phi_j||^2 / b^3 (eq. 13).
            let mut q = 0;
            for i in 0..3 {
                for a in 0..self.axes[i].len() {
                    g[q] += e * acc[i][a] * d[i][a] * inv_b2;
                    q += 1;
                }
            }
            g[q] += e * acc_b * inv_b2 / b;
        }
        g
    }
}

/// Largest number of centres per axis the grid refinement handles.
pub(super) const MAX_AXIS: usize = 16;
