//! Gaussian RBF network for the damper modelling error (controller.md section 5).
//!
//! `F_delta_hat = W^T h(chi)`, `h_j(chi) = exp(-||chi - phi_j||^2 / (2 b_j^2))`, with the
//! inputs mapped by [`InputScaling`]:
//! `chi = [(x - 0.02)/0.045, asinh(v/v_s)/asinh(v_max/v_s), I/3]`.
//!
//! The same type serves the controller (evaluation, online weight adaptation) and the
//! offline training tool (centres, widths and weights are all reachable, and
//! [`RbfNetwork::neuron_gradients`] gives what the gradient steps of eq. 11-14 need).
//!
//! Speed: when the centres lie on a tensor grid and the widths are shared along grid lines
//! (the default grid; also any network whose centres were not moved), each Gaussian is a
//! product of per-axis factors, so a 6 x 9 x 4 grid costs 19 `exp` instead of 216. The
//! factorisation is detected when the network is built; the values agree with the direct
//! formula to a few ulp.

use serde::{Deserialize, Serialize};
use std::fmt;

mod file;
mod tensor;
use tensor::tensor_evaluation;

/// Identifies the JSON file format.
pub const FORMAT_TAG: &str = "mrd-aas-rbf-network";
/// Current version of the JSON file format.
pub const FORMAT_VERSION: u64 = 1;
/// Largest number of distinct per-axis factors the factorised evaluation keeps.
const MAX_AXIS_FACTORS: usize = 16;

/// Maps the measured displacement, velocity and damper current onto the network's inputs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InputScaling {
    /// Displacement at the centre of the covered range, m.
    pub x_centre: f64,
    /// Half the covered displacement range, m (-25 .. 65 mm maps onto [-1, 1]).
    pub x_half_range: f64,
    /// Velocity scale of the asinh warp, m/s (puts centres where the damper force turns).
    pub v_s: f64,
    /// Velocity that maps onto 1, m/s.
    pub v_max: f64,
    /// Current that maps onto 1, A.
    pub i_max: f64,
}

impl Default for InputScaling {
    fn default() -> Self {
        InputScaling {
            x_centre: 0.02,
            x_half_range: 0.045,
            v_s: 0.01,
            v_max: 0.6,
            i_max: 3.0,
        }
    }
}

impl InputScaling {
    /// `chi` for displacement `x` (m), velocity `v` (m/s) and current `i` (A).
    pub fn scale(&self, x: f64, v: f64, i: f64) -> [f64; 3] {
        [
            (x - self.x_centre) / self.x_half_range,
            (v / self.v_s).asinh() / (self.v_max / self.v_s).asinh(),
            i / self.i_max,
        ]
    }

    /// `chi'` from the rates `x' = v`, `v'` (m/s^2) and `i'` (A/s) at velocity `v`.
    pub fn scale_rate(&self, v: f64, v_dot: f64, i_dot: f64) -> [f64; 3] {
        let q = v / self.v_s;
        [
            v / self.x_half_range,
            v_dot / (self.v_s * (1.0 + q * q).sqrt() * (self.v_max / self.v_s).asinh()),
            i_dot / self.i_max,
        ]
    }

    fn validate(&self) -> Result<(), (String, String)> {
        let fields = [
            ("x_centre", self.x_centre, false),
            ("x_half_range", self.x_half_range, true),
            ("v_s", self.v_s, true),
            ("v_max", self.v_max, true),
            ("i_max", self.i_max, true),
        ];
        for (name, value, positive) in fields {
            if !value.is_finite() || (positive && value <= 0.0) {
                return Err((
                    format!("input_scaling.{name}"),
                    format!(
                        "must be a finite{} number, found {value}",
                        if positive { " positive" } else { "" }
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// The plain data of a network: what the JSON file and the FMU state hold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NetworkData {
    pub format: String,
    pub version: u64,
    /// Free text: where the network came from (training data, date, errors).
    #[serde(default)]
    pub description: String,
    pub input_scaling: InputScaling,
    pub centres: Vec<[f64; 3]>,
    pub widths: Vec<f64>,
    pub weights: Vec<f64>,
}

/// Error while building, reading or writing a network. Names the source (file), the field
/// and the problem.
#[derive(Debug, Clone, PartialEq)]
pub struct RbfError {
    pub source: String,
    pub field: Option<String>,
    pub problem: String,
}

impl fmt::Display for RbfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.field {
            Some(field) => write!(f, "{}: field `{}`: {}", self.source, field, self.problem),
            None => write!(f, "{}: {}", self.source, self.problem),
        }
    }
}

impl std::error::Error for RbfError {}

/// What [`RbfNetwork::evaluate`] returns besides the basis.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Evaluation {
    /// `W^T h`, N.
    pub output: f64,
    /// `sum_j h_j^2` (so `W'^T h = rate * sum h_j^2` when `W' = rate * h`).
    pub basis_sq_sum: f64,
    /// `dF/dchi = sum_j w_j dh_j/dchi`, N.
    pub gradient: [f64; 3],
}

/// Per-axis factor tables of a network whose Gaussians factorise.
#[derive(Debug, Clone, PartialEq, Default)]
struct Factorisation {
    /// For each axis, the distinct `(phi, 1/(2 b^2))` pairs.
    axis: [Vec<(f64, f64)>; 3],
    /// For each neuron, its factor index on each axis.
    index: Vec<[u8; 3]>,
    /// The neurons are the full tensor grid in axis-0-fastest order (neuron
    /// `j = a + n0 (b + n1 c)` has factors `(a, b, c)`): sums then separate by axis.
    tensor: bool,
}

impl Factorisation {
    /// Each axis's factors `exp(-(chi_i - phi)^2 / (2 b^2))` at `chi`.
    fn factors(&self, chi: &[f64; 3]) -> [[f64; MAX_AXIS_FACTORS]; 3] {
        let mut table = [[0.0f64; MAX_AXIS_FACTORS]; 3];
        for i in 0..3 {
            for (k, &(phi, inv)) in self.axis[i].iter().enumerate() {
                let d = chi[i] - phi;
                table[i][k] = (-(d * d) * inv).exp();
            }
        }
        table
    }
}

/// One axis's factors `t = exp(-(chi - phi)^2 / (2 b^2))`, their derivatives
/// `d = dt/dchi` and `sum t^2` at one input value.
#[derive(Debug, Clone, Copy)]
struct AxisFactors {
    /// Bits of the input the factors were computed at (`None`: not computed yet).
    at: Option<u64>,
    t: [f64; MAX_AXIS_FACTORS],
    d: [f64; MAX_AXIS_FACTORS],
    sq: f64,
}

impl Default for AxisFactors {
    fn default() -> Self {
        AxisFactors {
            at: None,
            t: [0.0; MAX_AXIS_FACTORS],
            d: [0.0; MAX_AXIS_FACTORS],
            sq: 0.0,
        }
    }
}

impl AxisFactors {
    /// The factors of `axis` at `x`, recomputed only when `x` changed (an input that
    /// holds, such as the damper current, costs no `exp`). Same operations as always.
    fn at(&mut self, axis: &[(f64, f64)], x: f64) -> &Self {
        if self.at != Some(x.to_bits()) {
            let mut sq = 0.0;
            for (k, &(phi, inv)) in axis.iter().enumerate() {
                let y = x - phi;
                let e = (-(y * y) * inv).exp();
                self.t[k] = e;
                self.d[k] = -2.0 * inv * y * e;
                sq += e * e;
            }
            self.sq = sq;
            self.at = Some(x.to_bits());
        }
        self
    }
}

/// The per-axis factors of the last [`RbfNetwork::evaluate_cached`]: derived from the
/// centres, widths and inputs only, so not part of the network's value (equal for any
/// two networks, not serialised, reset when the centres or widths change).
#[derive(Debug, Clone, Default)]
struct FactorCache([AxisFactors; 3]);

impl PartialEq for FactorCache {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// A Gaussian RBF network with three inputs and one output (N).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "NetworkData", into = "NetworkData")]
pub struct RbfNetwork {
    description: String,
    scaling: InputScaling,
    centres: Vec<[f64; 3]>,
    widths: Vec<f64>,
    weights: Vec<f64>,
    /// `1/b_j^2`, derived from the widths (divisions are slow; the rate term needs it).
    inv_b2: Vec<f64>,
    /// `1/asinh(v_max/v_s)`, derived from the scaling (asinh is slow).
    inv_asinh_vmax: f64,
    factorisation: Option<Factorisation>,
    cache: FactorCache,
}

impl TryFrom<NetworkData> for RbfNetwork {
    type Error = RbfError;
    fn try_from(d: NetworkData) -> Result<Self, RbfError> {
        RbfNetwork::from_data(d, "<network data>")
    }
}

impl From<RbfNetwork> for NetworkData {
    fn from(n: RbfNetwork) -> NetworkData {
        n.to_data()
    }
}

/// Grid points `lo, ..., hi` (`n >= 2`), or the midpoint for `n = 1`.
fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![0.5 * (lo + hi)];
    }
    (0..n)
        .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
        .collect()
}

impl RbfNetwork {
    /// The default grid of controller.md section 5: 6 x 9 x 4 centres over
    /// `chi1, chi2 in [-1, 1]`, `chi3 in [0, 1]`, zero weights. Every width is the mean of
    /// the three grid spacings (0.4, 0.25, 1/3), so neighbouring Gaussians overlap on
    /// every axis.
    pub fn default_grid() -> Self {
        Self::grid([6, 9, 4]).expect("the default grid is valid")
    }

    /// A grid of `shape[0] x shape[1] x shape[2]` centres over the default box, widths the
    /// mean grid spacing, zero weights. Neuron order: axis 0 fastest.
    pub fn grid(shape: [usize; 3]) -> Result<Self, RbfError> {
        let boxes = [(-1.0, 1.0), (-1.0, 1.0), (0.0, 1.0)];
        if shape.contains(&0) {
            return Err(RbfError {
                source: "<grid>".into(),
                field: Some("shape".into()),
                problem: format!("every axis needs at least one centre, got {shape:?}"),
            });
        }
        let axes: Vec<Vec<f64>> = (0..3)
            .map(|i| linspace(boxes[i].0, boxes[i].1, shape[i]))
            .collect();
        let spacings: Vec<f64> = (0..3)
            .map(|i| {
                let span = boxes[i].1 - boxes[i].0;
                if shape[i] > 1 {
                    span / (shape[i] - 1) as f64
                } else {
                    span
                }
            })
            .collect();
        let width = spacings.iter().sum::<f64>() / 3.0;
        let mut centres = Vec::with_capacity(shape.iter().product());
        for &c2 in &axes[2] {
            for &c1 in &axes[1] {
                for &c0 in &axes[0] {
                    centres.push([c0, c1, c2]);
                }
            }
        }
        let n = centres.len();
        Self::from_parts(
            InputScaling::default(),
            centres,
            vec![width; n],
            vec![0.0; n],
            format!(
                "untrained: default {}x{}x{} grid, widths = mean grid spacing, zero weights",
                shape[0], shape[1], shape[2]
            ),
        )
    }

    /// Builds a network from its parts, validating them.
    pub fn from_parts(
        scaling: InputScaling,
        centres: Vec<[f64; 3]>,
        widths: Vec<f64>,
        weights: Vec<f64>,
        description: String,
    ) -> Result<Self, RbfError> {
        Self::from_data(
            NetworkData {
                format: FORMAT_TAG.into(),
                version: FORMAT_VERSION,
                description,
                input_scaling: scaling,
                centres,
                widths,
                weights,
            },
            "<network data>",
        )
    }

    fn from_data(d: NetworkData, source: &str) -> Result<Self, RbfError> {
        let err = |field: String, problem: String| RbfError {
            source: source.to_string(),
            field: Some(field),
            problem,
        };
        if d.format != FORMAT_TAG {
            return Err(err(
                "format".into(),
                format!("expected \"{FORMAT_TAG}\", found \"{}\"", d.format),
            ));
        }
        if d.version != FORMAT_VERSION {
            return Err(err(
                "version".into(),
                format!("expected {FORMAT_VERSION}, found {}", d.version),
            ));
        }
        d.input_scaling.validate().map_err(|(f, p)| err(f, p))?;
        let n = d.centres.len();
        if n == 0 {
            return Err(err(
                "centres".into(),
                "no centres (need at least one)".into(),
            ));
        }
        for (j, c) in d.centres.iter().enumerate() {
            for (i, v) in c.iter().enumerate() {
                if !v.is_finite() {
                    return Err(err(
                        format!("centres[{j}][{i}]"),
                        format!("not finite: {v}"),
                    ));
                }
            }
        }
        let one_per_centre = |field: &str, len: usize| {
            if len == n {
                Ok(())
            } else {
                Err(err(
                    field.into(),
                    format!("expected {n} entries (one per centre), found {len}"),
                ))
            }
        };
        one_per_centre("widths", d.widths.len())?;
        for (j, b) in d.widths.iter().enumerate() {
            if !b.is_finite() || *b <= 0.0 {
                return Err(err(
                    format!("widths[{j}]"),
                    format!("must be finite and positive, found {b}"),
                ));
            }
        }
        one_per_centre("weights", d.weights.len())?;
        for (j, w) in d.weights.iter().enumerate() {
            if !w.is_finite() {
                return Err(err(format!("weights[{j}]"), format!("not finite: {w}")));
            }
        }
        let factorisation = Self::factorise(&d.centres, &d.widths);
        let inv_b2 = d.widths.iter().map(|b| 1.0 / (b * b)).collect();
        let inv_asinh_vmax = 1.0 / (d.input_scaling.v_max / d.input_scaling.v_s).asinh();
        Ok(RbfNetwork {
            inv_b2,
            inv_asinh_vmax,
            description: d.description,
            scaling: d.input_scaling,
            centres: d.centres,
            widths: d.widths,
            weights: d.weights,
            factorisation,
            cache: FactorCache::default(),
        })
    }

    /// Per-axis factor tables, when they are smaller than the direct evaluation.
    fn factorise(centres: &[[f64; 3]], widths: &[f64]) -> Option<Factorisation> {
        let mut f = Factorisation::default();
        for (c, &b) in centres.iter().zip(widths) {
            let inv = 1.0 / (2.0 * b * b);
            let mut idx = [0u8; 3];
            for i in 0..3 {
                let key = (c[i], inv);
                let pos = match f.axis[i].iter().position(|&(p, q)| {
                    p.to_bits() == key.0.to_bits() && q.to_bits() == key.1.to_bits()
                }) {
                    Some(p) => p,
                    None => {
                        if f.axis[i].len() == MAX_AXIS_FACTORS {
                            return None;
                        }
                        f.axis[i].push(key);
                        f.axis[i].len() - 1
                    }
                };
                idx[i] = pos as u8;
            }
            f.index.push(idx);
        }
        let factors: usize = f.axis.iter().map(Vec::len).sum();
        let (n0, n1, n2) = (f.axis[0].len(), f.axis[1].len(), f.axis[2].len());
        f.tensor = n0 * n1 * n2 == centres.len()
            && f.index.iter().enumerate().all(|(j, idx)| {
                [j % n0, (j / n0) % n1, j / (n0 * n1)]
                    == [idx[0] as usize, idx[1] as usize, idx[2] as usize]
            });
        (factors < centres.len()).then_some(f)
    }

    pub fn to_data(&self) -> NetworkData {
        NetworkData {
            format: FORMAT_TAG.into(),
            version: FORMAT_VERSION,
            description: self.description.clone(),
            input_scaling: self.scaling,
            centres: self.centres.clone(),
            widths: self.widths.clone(),
            weights: self.weights.clone(),
        }
    }

    pub fn len(&self) -> usize {
        self.centres.len()
    }
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }
    pub fn description(&self) -> &str {
        &self.description
    }
    pub fn set_description(&mut self, d: String) {
        self.description = d;
    }
    pub fn scaling(&self) -> &InputScaling {
        &self.scaling
    }
    pub fn centres(&self) -> &[[f64; 3]] {
        &self.centres
    }
    pub fn widths(&self) -> &[f64] {
        &self.widths
    }
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }
    /// Weights may change freely (online adaptation, least squares, gradient steps).
    pub fn weights_mut(&mut self) -> &mut [f64] {
        &mut self.weights
    }
    /// Whether the evaluation uses the per-axis factor tables.
    pub fn is_factorised(&self) -> bool {
        self.factorisation.is_some()
    }

    /// Replaces centres and widths (a training step); validates and rebuilds the factor
    /// tables. On error the network is unchanged.
    pub fn set_centres_and_widths(
        &mut self,
        centres: Vec<[f64; 3]>,
        widths: Vec<f64>,
    ) -> Result<(), RbfError> {
        let mut d = self.to_data();
        d.centres = centres;
        d.widths = widths;
        *self = Self::from_data(d, "<network data>")?;
        Ok(())
    }

    /// `chi` from displacement, velocity and current (as [`InputScaling::scale`]).
    pub fn scale(&self, x: f64, v: f64, i: f64) -> [f64; 3] {
        let s = &self.scaling;
        [
            (x - s.x_centre) / s.x_half_range,
            (v / s.v_s).asinh() * self.inv_asinh_vmax,
            i / s.i_max,
        ]
    }

    /// `chi'` (as [`InputScaling::scale_rate`]).
    pub fn scale_rate(&self, v: f64, v_dot: f64, i_dot: f64) -> [f64; 3] {
        let s = &self.scaling;
        let q = v / s.v_s;
        [
            v / s.x_half_range,
            v_dot * self.inv_asinh_vmax / (s.v_s * (1.0 + q * q).sqrt()),
            i_dot / s.i_max,
        ]
    }

    /// Fills `h` (length `len()`) with `h_j(chi)`.
    pub fn basis_into(&self, chi: &[f64; 3], h: &mut [f64]) {
        assert_eq!(h.len(), self.len(), "basis buffer length");
        match &self.factorisation {
            Some(f) => {
                let table = f.factors(chi);
                for (hj, idx) in h.iter_mut().zip(&f.index) {
                    *hj = table[0][idx[0] as usize]
                        * table[1][idx[1] as usize]
                        * table[2][idx[2] as usize];
                }
            }
            None => {
                for ((hj, c), &ib2) in h.iter_mut().zip(&self.centres).zip(&self.inv_b2) {
                    *hj = (-0.5 * sq_dist(chi, c) * ib2).exp();
                }
            }
        }
    }

    /// One pass over the neurons: fills `h` and returns the output, `sum h_j^2` and the
    /// output's gradient `dF/dchi = sum_j w_j dh_j/dchi`, what the controller's law needs
    /// (`F_delta_hat`, `W'^T h` and `W^T (dh/dchi) chi'`).
    pub fn evaluate(&self, chi: &[f64; 3], h: &mut [f64]) -> Evaluation {
        assert_eq!(h.len(), self.len(), "basis buffer length");
        let mut output = 0.0;
        let mut basis_sq_sum = 0.0;
        let mut g = [0.0f64; 3];
        let mut accumulate = |j: usize, hj: f64| {
            let w = self.weights[j];
            let c = &self.centres[j];
            output += w * hj;
            basis_sq_sum += hj * hj;
            let s = w * hj * self.inv_b2[j];
            g[0] -= s * (chi[0] - c[0]);
            g[1] -= s * (chi[1] - c[1]);
            g[2] -= s * (chi[2] - c[2]);
        };
        match &self.factorisation {
            Some(f) if f.tensor => return self.evaluate_tensor(f, chi, h),
            Some(f) => {
                let table = f.factors(chi);
                for (j, (hj, idx)) in h.iter_mut().zip(&f.index).enumerate() {
                    *hj = table[0][idx[0] as usize]
                        * table[1][idx[1] as usize]
                        * table[2][idx[2] as usize];
                    accumulate(j, *hj);
                }
            }
            None => {
                for (j, hj) in h.iter_mut().enumerate() {
                    *hj = (-0.5 * sq_dist(chi, &self.centres[j]) * self.inv_b2[j]).exp();
                    accumulate(j, *hj);
                }
            }
        }
        Evaluation {
            output,
            basis_sq_sum,
            gradient: g,
        }
    }

    /// [`Self::evaluate`] for a caller that evaluates the same network again and again
    /// (the controller): the per-axis factors are kept between calls and recomputed only
    /// for the inputs that changed, and on a full tensor grid `h` is filled only with
    /// `fill_basis` (the output, `sum h^2` and the gradient need no basis). Returns what
    /// [`Self::evaluate`] returns, bit for bit; on other networks it is that call.
    pub fn evaluate_cached(
        &mut self,
        chi: &[f64; 3],
        h: &mut [f64],
        fill_basis: bool,
    ) -> Evaluation {
        match &self.factorisation {
            Some(f) if f.tensor => {
                assert_eq!(h.len(), self.len(), "basis buffer length");
                let [c0, c1, c2] = &mut self.cache.0;
                let a = [
                    c0.at(&f.axis[0], chi[0]),
                    c1.at(&f.axis[1], chi[1]),
                    c2.at(&f.axis[2], chi[2]),
                ];
                tensor_evaluation(&self.weights, f, a, h, fill_basis)
            }
            _ => self.evaluate(chi, h),
        }
    }

    /// [`Self::evaluate`] on a full tensor grid.
    fn evaluate_tensor(&self, f: &Factorisation, chi: &[f64; 3], h: &mut [f64]) -> Evaluation {
        let mut a = [AxisFactors::default(); 3];
        for i in 0..3 {
            a[i].at(&f.axis[i], chi[i]);
        }
        tensor_evaluation(&self.weights, f, [&a[0], &a[1], &a[2]], h, true)
    }

    /// `W += scale * h` (a step of the online adaptation law).
    pub fn add_scaled_basis(&mut self, h: &[f64], scale: f64) {
        for (w, hj) in self.weights.iter_mut().zip(h) {
            *w += scale * hj;
        }
    }

    /// `h(chi)` as a new vector.
    pub fn basis(&self, chi: &[f64; 3]) -> Vec<f64> {
        let mut h = vec![0.0; self.len()];
        self.basis_into(chi, &mut h);
        h
    }

    /// `h_j(chi)` by the direct formula (no factor tables): a reference for tests.
    pub fn basis_direct(&self, j: usize, chi: &[f64; 3]) -> f64 {
        let b = self.widths[j];
        (-sq_dist(chi, &self.centres[j]) / (2.0 * b * b)).exp()
    }

    /// `W^T h` for a basis vector `h` from [`Self::basis_into`].
    pub fn output_from_basis(&self, h: &[f64]) -> f64 {
        self.weights.iter().zip(h).map(|(w, h)| w * h).sum()
    }

    /// `F_delta_hat(chi) = W^T h(chi)`, N.
    pub fn output(&self, chi: &[f64; 3]) -> f64 {
        self.output_from_basis(&self.basis(chi))
    }

    /// Directional derivative of the output, `W^T (dh/dchi) chi_dot`, from the basis `h`
    /// at `chi`: `dh_j/dchi = -h_j (chi - phi_j) / b_j^2`.
    pub fn output_rate_from_basis(&self, h: &[f64], chi: &[f64; 3], chi_dot: &[f64; 3]) -> f64 {
        let mut sum = 0.0;
        for (((w, hj), c), ib2) in self
            .weights
            .iter()
            .zip(h)
            .zip(&self.centres)
            .zip(&self.inv_b2)
        {
            let proj = (chi[0] - c[0]) * chi_dot[0]
                + (chi[1] - c[1]) * chi_dot[1]
                + (chi[2] - c[2]) * chi_dot[2];
            sum -= w * hj * proj * ib2;
        }
        sum
    }

    /// `dh_j/dchi` for every neuron, from the basis `h` at `chi`.
    pub fn basis_jacobian(&self, h: &[f64], chi: &[f64; 3]) -> Vec<[f64; 3]> {
        h.iter()
            .zip(&self.centres)
            .zip(&self.widths)
            .map(|((hj, c), b)| {
                let s = -hj / (b * b);
                [
                    s * (chi[0] - c[0]),
                    s * (chi[1] - c[1]),
                    s * (chi[2] - c[2]),
                ]
            })
            .collect()
    }

    /// Gradients of the output with respect to neuron `j`'s parameters at `chi` (for the
    /// training of eq. 11-14): `(dF/dw_j, dF/dphi_j, dF/db_j)` =
    /// `(h_j, w_j h_j (chi - phi_j)/b_j^2, w_j h_j ||chi - phi_j||^2 / b_j^3)`.
    pub fn neuron_gradients(&self, j: usize, chi: &[f64; 3]) -> (f64, [f64; 3], f64) {
        let c = &self.centres[j];
        let b = self.widths[j];
        let hj = self.basis_direct(j, chi);
        let wh = self.weights[j] * hj;
        let dphi = [
            wh * (chi[0] - c[0]) / (b * b),
            wh * (chi[1] - c[1]) / (b * b),
            wh * (chi[2] - c[2]) / (b * b),
        ];
        (hj, dphi, wh * sq_dist(chi, c) / (b * b * b))
    }
}

fn sq_dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let d0 = a[0] - b[0];
    let d1 = a[1] - b[1];
    let d2 = a[2] - b[2];
    d0 * d0 + d1 * d1 + d2 * d2
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factorised_basis_matches_direct_formula() {
        let net = RbfNetwork::default_grid();
        assert!(net.is_factorised());
        assert_eq!(net.len(), 216);
        for chi in [[0.1, -0.3, 0.0], [-1.2, 0.77, 0.5], [0.95, 0.02, 1.0]] {
            let h = net.basis(&chi);
            for (j, hj) in h.iter().enumerate() {
                let direct = net.basis_direct(j, &chi);
                // exp(-a) carries the rounding of a (relative ~ a * eps): scale with a.
                let a = -direct.ln();
                assert!(
                    (hj - direct).abs() <= 4e-16 * (1.0 + a) * direct,
                    "{j}: {hj} vs {direct}"
                );
            }
        }
    }

    #[test]
    fn moved_centre_falls_back_to_direct() {
        let mut net = RbfNetwork::default_grid();
        let mut c = net.centres().to_vec();
        for (j, cj) in c.iter_mut().enumerate() {
            cj[0] += 1e-3 * j as f64;
        }
        let w = net.widths().to_vec();
        net.set_centres_and_widths(c, w).unwrap();
        // Axis 0 now has 216 distinct values: 216 + 9 + 4 factors > 216 neurons.
        assert!(!net.is_factorised());
    }
}
