//! Surrogate of the hybrid MPC baseline of Sun et al. (controller.md section 7).
//!
//! Modes `mu` in {-1 deflate, 0 hold, +1 inflate}, valves fully open when active. Every one
//! of the `3^N` mode sequences is scored with
//! `sum_k q (h_k - x_d,k)^2 + r |mu_k| + s |mu_k - mu_{k-1}|`, the first mode of the best
//! one is applied. The sequences share prefixes, so the prediction runs along the prefix
//! tree (`3 + 9 + ... + 3^N` sample nodes), each node integrated once, level by level.

use serde::{Deserialize, Serialize};

/// Prediction model of the surrogate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum HmpcModel {
    /// Body mode: nominal mass, adiabatic air spring with the mode's valve flow, the linear
    /// part `c x2` of the damper model (the default).
    BodyMode,
    /// Height from the air mass at the pressure that carries the nominal load; no body
    /// dynamics.
    QuasiStatic,
}

impl HmpcModel {
    pub fn name(&self) -> &'static str {
        match self {
            HmpcModel::BodyMode => "body_mode",
            HmpcModel::QuasiStatic => "quasi_static",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "body_mode" => Some(HmpcModel::BodyMode),
            "quasi_static" => Some(HmpcModel::QuasiStatic),
            _ => None,
        }
    }
}

/// Damper force in the body-mode prediction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum HmpcDamping {
    /// `c x2`, the linear part of the damper model (controller.md section 7).
    Linear,
    /// The whole tanh model `f tanh(alpha x2 + beta s(x1)) + c x2` (issue 13: the
    /// baseline with the damper model the adaptive law has).
    Tanh,
}

impl HmpcDamping {
    pub const NAMES: &'static str = "linear, tanh";
    pub fn name(&self) -> &'static str {
        match self {
            HmpcDamping::Linear => "linear",
            HmpcDamping::Tanh => "tanh",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "linear" => Some(HmpcDamping::Linear),
            "tanh" => Some(HmpcDamping::Tanh),
            _ => None,
        }
    }
}

/// Largest horizon accepted (3^10 = 59049 sequences).
pub const MAX_HORIZON: usize = 10;

/// Constants of one solve (all in the controller's units: m, m/s, bar).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HmpcProblem {
    pub model: HmpcModel,
    /// Horizon `N` (samples).
    pub horizon: usize,
    /// Sample time `T_mpc`, s.
    pub t_mpc: f64,
    /// Integration substeps per sample (body mode).
    pub substeps: usize,
    pub q: f64,
    pub r: f64,
    pub s: f64,
    /// Nominal sprung mass, kg.
    pub mass: f64,
    /// `A_as s_p`, N/bar.
    pub abar: f64,
    pub a_as: f64,
    pub h0: f64,
    pub p_atm: f64,
    pub g: f64,
    pub gamma: f64,
    /// Linear damper coefficient `c`, N s/m.
    pub c_damper: f64,
    pub damping: HmpcDamping,
    /// Tanh model `f` (N), `alpha` (s/m), `beta` and the sign width `x_w` (m), for
    /// `damping = tanh`.
    pub tanh_f: f64,
    pub tanh_alpha: f64,
    pub tanh_beta: f64,
    pub sign_width: f64,
    /// Valve term of the pressure equation, bar/s times spring height (m), for the open
    /// inflating and deflating valve: `x3' += rate / (h0 + x1)`.
    pub rate_in: f64,
    pub rate_out: f64,
    /// Air-mass rates of the open valves (kg/s) and `R T_nom / s_p` (bar m^3/kg), for the
    /// quasi-static model.
    pub mdot_in: f64,
    pub mdot_out: f64,
    pub rt_over_sp: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Node {
    x1: f64,
    x2: f64,
    x3: f64,
    /// Air mass (quasi-static model), kg.
    m_a: f64,
}

/// One level of the prefix tree, as parallel arrays.
#[derive(Debug, Default)]
struct Level {
    x1: Vec<f64>,
    x2: Vec<f64>,
    x3: Vec<f64>,
    m_a: Vec<f64>,
    cost: Vec<f64>,
    mode: Vec<i8>,
    /// Valve term of the node's mode (body mode), bar/s times m.
    rate: Vec<f64>,
}

impl Level {
    fn with_capacity(n: usize) -> Self {
        Level {
            x1: Vec::with_capacity(n),
            x2: Vec::with_capacity(n),
            x3: Vec::with_capacity(n),
            m_a: Vec::with_capacity(n),
            cost: Vec::with_capacity(n),
            mode: Vec::with_capacity(n),
            rate: Vec::with_capacity(n),
        }
    }
    fn len(&self) -> usize {
        self.x1.len()
    }
    fn push(&mut self, n: Node, cost: f64, mode: i8) {
        self.x1.push(n.x1);
        self.x2.push(n.x2);
        self.x3.push(n.x3);
        self.m_a.push(n.m_a);
        self.cost.push(cost);
        self.mode.push(mode);
        self.rate.push(0.0);
    }
    fn resize(&mut self, n: usize) {
        self.x1.resize(n, 0.0);
        self.x2.resize(n, 0.0);
        self.x3.resize(n, 0.0);
        self.m_a.resize(n, 0.0);
        self.cost.resize(n, 0.0);
        self.mode.resize(n, 0);
        self.rate.resize(n, 0.0);
    }
}

/// Result of one solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HmpcSolution {
    pub first_mode: i8,
    pub cost: f64,
    /// Sample nodes predicted (363 at N = 5).
    pub nodes: usize,
}

const MODES: [i8; 3] = [0, 1, -1];

impl HmpcProblem {
    /// Load-carrying pressure of the nominal mass, bar.
    fn load_pressure(&self) -> f64 {
        self.p_atm + self.mass * self.g / self.abar
    }

    fn quasi_static_height(&self, m_a: f64) -> f64 {
        m_a * self.rt_over_sp / (self.load_pressure() * self.a_as) - self.h0
    }

    fn stage_cost(&self, x1: f64, x_d: f64, mu: i8, mu_prev: i8) -> f64 {
        let e = x1 - x_d;
        self.q * e * e + self.r * (mu.abs() as f64) + self.s * ((mu - mu_prev).abs() as f64)
    }

    /// Best first mode from the measured state, given the previous mode and the shaped
    /// reference at the `horizon` samples ahead (`x_d[k-1]` at `t + k T_mpc`).
    ///
    /// The prefix tree is expanded level by level: level `k` holds the `3^k` prefixes of
    /// length `k` (child `i` has parent `i / 3` and mode `MODES[i % 3]`), each predicted
    /// once from its parent and carrying the cost of its prefix. One loop per level over
    /// independent nodes lets the CPU overlap (and vectorise) the predictions. The best
    /// leaf is the first minimum in leaf order, so ties keep the earlier first mode in the
    /// order hold, inflate, deflate.
    pub fn solve(&self, x1: f64, x2: f64, x3: f64, mu_prev: i8, x_d: &[f64]) -> HmpcSolution {
        assert!(x_d.len() >= self.horizon && self.horizon >= 1 && self.horizon <= MAX_HORIZON);
        let m_a =
            x3 * self.a_as * (self.h0 + x1).max(super::duty::MIN_SPRING_HEIGHT) / self.rt_over_sp;
        let leaves = 3usize.pow(self.horizon as u32);
        let mut parent = Level::with_capacity(leaves);
        let mut child = Level::with_capacity(leaves);
        parent.push(Node { x1, x2, x3, m_a }, 0.0, mu_prev);
        let mut nodes = 0;
        for &x_d_k in &x_d[..self.horizon] {
            self.expand(&parent, &mut child, x_d_k);
            nodes += child.len();
            std::mem::swap(&mut parent, &mut child);
        }
        let (mut best, mut best_i) = (f64::INFINITY, 0);
        for (i, &c) in parent.cost.iter().enumerate() {
            if c < best {
                best = c;
                best_i = i;
            }
        }
        HmpcSolution {
            first_mode: MODES[best_i / (leaves / 3)],
            cost: best,
            nodes,
        }
    }

    /// All children of a level, with their prefix costs.
    fn expand(&self, parent: &Level, child: &mut Level, x_d: f64) {
        let n = parent.len() * 3;
        child.resize(n);
        for i in 0..n {
            let p = i / 3;
            child.x1[i] = parent.x1[p];
            child.x2[i] = parent.x2[p];
            child.x3[i] = parent.x3[p];
            child.m_a[i] = parent.m_a[p];
            child.mode[i] = MODES[i % 3];
        }
        match self.model {
            HmpcModel::BodyMode => {
                let rates = [0.0, self.rate_in, -self.rate_out];
                for (i, r) in child.rate[..n].iter_mut().enumerate() {
                    *r = rates[i % 3];
                }
                let dt = self.t_mpc / self.substeps as f64;
                let inv_m = 1.0 / self.mass;
                let (x1, x2, x3) = (&mut child.x1[..n], &mut child.x2[..n], &mut child.x3[..n]);
                let rate = &child.rate[..n];
                for _ in 0..self.substeps {
                    for i in 0..n {
                        // Semi-implicit Euler: velocity first, then height and pressure
                        // with the new velocity (stable for the lightly damped body mode).
                        let f_d = match self.damping {
                            HmpcDamping::Linear => self.c_damper * x2[i],
                            HmpcDamping::Tanh => {
                                let s1 = crate::damper_tanh::smoothed_sign(x1[i], self.sign_width);
                                self.tanh_f * (self.tanh_alpha * x2[i] + self.tanh_beta * s1).tanh()
                                    + self.c_damper * x2[i]
                            }
                        };
                        let a = (self.abar * (x3[i] - self.p_atm) - f_d) * inv_m - self.g;
                        x2[i] += dt * a;
                        x1[i] += dt * x2[i];
                        let height = (self.h0 + x1[i]).max(super::duty::MIN_SPRING_HEIGHT);
                        x3[i] += dt * (rate[i] - self.gamma * x2[i] * x3[i]) / height;
                    }
                }
            }
            HmpcModel::QuasiStatic => {
                let mdot = [0.0, self.mdot_in, -self.mdot_out];
                for i in 0..n {
                    child.m_a[i] += self.t_mpc * mdot[i % 3];
                    child.x1[i] = self.quasi_static_height(child.m_a[i]);
                    child.x2[i] = 0.0;
                }
            }
        }
        for i in 0..n {
            let p = i / 3;
            child.cost[i] =
                parent.cost[p] + self.stage_cost(child.x1[i], x_d, child.mode[i], parent.mode[p]);
        }
    }

    /// The node after one sample under mode `mu` (for tests and plots).
    fn advance(&self, n: Node, mu: i8) -> Node {
        let mut parent = Level::with_capacity(1);
        let mut child = Level::with_capacity(3);
        parent.push(n, 0.0, 0);
        self.expand(&parent, &mut child, 0.0);
        let k = MODES
            .iter()
            .position(|&m| m == mu)
            .expect("mode in {-1, 0, 1}");
        Node {
            x1: child.x1[k],
            x2: child.x2[k],
            x3: child.x3[k],
            m_a: child.m_a[k],
        }
    }

    /// Predicted heights along one given mode sequence (for tests and plots).
    pub fn predict_sequence(&self, x1: f64, x2: f64, x3: f64, modes: &[i8]) -> Vec<f64> {
        let m_a =
            x3 * self.a_as * (self.h0 + x1).max(super::duty::MIN_SPRING_HEIGHT) / self.rt_over_sp;
        let mut n = Node { x1, x2, x3, m_a };
        modes
            .iter()
            .map(|&mu| {
                n = self.advance(n, mu);
                n.x1
            })
            .collect()
    }
}
