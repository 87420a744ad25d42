//! Signals the master feeds into Real inputs: a constant, an expression of `t`, or a table.

use crate::expr::TimeExpr;

/// A breakpoint counts as reached within this time of it (so `t_k = t0 + k*h` that lands a
/// rounding error short of a table time still switches at that step).
const T_EPS: f64 = 1e-9;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Straight lines between points; a repeated time is a jump.
    Linear,
    /// Hold each value until the next point's time.
    Step,
}

/// A signal computed by code: `value(t, initialization)`, where `initialization` is true
/// for the value set in initialization mode (a tool's rule at a jump at the start time
/// may differ from the one during stepping).
#[derive(Clone)]
pub struct CustomSignal(pub std::sync::Arc<dyn Fn(f64, bool) -> f64 + Send + Sync>);

impl std::fmt::Debug for CustomSignal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("CustomSignal(..)")
    }
}

#[derive(Debug, Clone)]
pub enum Signal {
    Constant(f64),
    Custom(CustomSignal),
    Expr(TimeExpr),
    /// Points `(t, v)` with non-decreasing `t`; the first value before the first point,
    /// the last after the last.
    Table {
        t: Vec<f64>,
        v: Vec<f64>,
        interpolation: Interpolation,
    },
}

impl Signal {
    /// A table, checked: at least one point, finite, times non-decreasing.
    pub fn table(points: &[[f64; 2]], interpolation: Interpolation) -> Result<Self, String> {
        if points.is_empty() {
            return Err("a table needs at least one point".into());
        }
        for (i, p) in points.iter().enumerate() {
            if !p[0].is_finite() || !p[1].is_finite() {
                return Err(format!("point {i} [{}, {}] is not finite", p[0], p[1]));
            }
            if i > 0 && p[0] < points[i - 1][0] {
                return Err(format!(
                    "times must not decrease: point {i} has t = {} after t = {}",
                    p[0],
                    points[i - 1][0]
                ));
            }
        }
        Ok(Signal::Table {
            t: points.iter().map(|p| p[0]).collect(),
            v: points.iter().map(|p| p[1]).collect(),
            interpolation,
        })
    }

    /// The value set in initialization mode at the start time.
    pub fn eval_initial(&self, time: f64) -> Result<f64, String> {
        match self {
            Signal::Custom(f) => Ok((f.0)(time, true)),
            other => other.eval(time),
        }
    }

    pub fn eval(&self, time: f64) -> Result<f64, String> {
        match self {
            Signal::Constant(c) => Ok(*c),
            Signal::Custom(f) => Ok((f.0)(time, false)),
            Signal::Expr(e) => e.eval(time),
            Signal::Table {
                t,
                v,
                interpolation,
            } => {
                // Index of the first point later than `time` (right-continuous at jumps).
                let j = t.partition_point(|&ti| ti <= time + T_EPS);
                if j == 0 {
                    return Ok(v[0]);
                }
                if j == t.len() {
                    return Ok(v[t.len() - 1]);
                }
                let i = j - 1;
                match interpolation {
                    Interpolation::Step => Ok(v[i]),
                    Interpolation::Linear => {
                        let span = t[j] - t[i];
                        let w = ((time - t[i]) / span).clamp(0.0, 1.0);
                        Ok(v[i] + (v[j] - v[i]) * w)
                    }
                }
            }
        }
    }

    /// The times at which the signal changes abruptly or starts a ramp (for metrics).
    pub fn breakpoints(&self) -> Vec<f64> {
        match self {
            Signal::Table { t, .. } => t.clone(),
            _ => Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_table_ramps_and_holds() {
        let s = Signal::table(
            &[[4.0, 300.0], [4.5, 330.0], [8.0, 330.0], [8.5, 360.0]],
            Interpolation::Linear,
        )
        .unwrap();
        assert_eq!(s.eval(0.0).unwrap(), 300.0);
        assert_eq!(s.eval(4.0).unwrap(), 300.0);
        assert_eq!(s.eval(4.25).unwrap(), 315.0);
        assert_eq!(s.eval(4.5).unwrap(), 330.0);
        assert_eq!(s.eval(6.0).unwrap(), 330.0);
        assert_eq!(s.eval(100.0).unwrap(), 360.0);
    }

    #[test]
    fn step_table_switches_at_the_point() {
        let s =
            Signal::table(&[[0.0, 0.0], [5.0, 0.05], [13.0, 0.0]], Interpolation::Step).unwrap();
        assert_eq!(s.eval(4.999).unwrap(), 0.0);
        assert_eq!(s.eval(5.0).unwrap(), 0.05);
        // 5000 steps of 1 ms computed as a product still switches at step 5000.
        assert_eq!(s.eval(5000.0 * 0.001).unwrap(), 0.05);
        assert_eq!(s.eval(12.999).unwrap(), 0.05);
        assert_eq!(s.eval(13.0).unwrap(), 0.0);
    }

    #[test]
    fn repeated_time_is_a_jump_in_a_linear_table() {
        let s = Signal::table(
            &[[0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [2.0, 4.0]],
            Interpolation::Linear,
        )
        .unwrap();
        assert_eq!(s.eval(0.5).unwrap(), 0.0);
        assert_eq!(s.eval(1.0).unwrap(), 2.0);
        assert_eq!(s.eval(1.5).unwrap(), 3.0);
    }

    #[test]
    fn bad_tables_are_refused() {
        assert!(Signal::table(&[], Interpolation::Linear).is_err());
        assert!(Signal::table(&[[1.0, 0.0], [0.5, 1.0]], Interpolation::Linear).is_err());
        assert!(Signal::table(&[[0.0, f64::NAN]], Interpolation::Step).is_err());
    }
}
