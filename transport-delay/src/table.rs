//! Tables of `(t, v)` points read at a time: the master's table signals and the signal FMU's
//! table channels (one implementation, so the two give the same bits).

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

impl Interpolation {
    pub fn name(self) -> &'static str {
        match self {
            Interpolation::Linear => "linear",
            Interpolation::Step => "step",
        }
    }
}

/// Points `(t, v)` with non-decreasing `t`; the first value before the first point, the
/// last after the last.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub t: Vec<f64>,
    pub v: Vec<f64>,
    pub interpolation: Interpolation,
}

impl Table {
    /// A table, checked: at least one point, finite, times non-decreasing.
    pub fn new(points: &[[f64; 2]], interpolation: Interpolation) -> Result<Self, String> {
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
        Ok(Table {
            t: points.iter().map(|p| p[0]).collect(),
            v: points.iter().map(|p| p[1]).collect(),
            interpolation,
        })
    }

    pub fn eval(&self, time: f64) -> f64 {
        let (t, v) = (&self.t, &self.v);
        // Index of the first point later than `time` (right-continuous at jumps).
        let j = t.partition_point(|&ti| ti <= time + T_EPS);
        if j == 0 {
            return v[0];
        }
        if j == t.len() {
            return v[t.len() - 1];
        }
        let i = j - 1;
        match self.interpolation {
            Interpolation::Step => v[i],
            Interpolation::Linear => {
                let span = t[j] - t[i];
                let w = ((time - t[i]) / span).clamp(0.0, 1.0);
                v[i] + (v[j] - v[i]) * w
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn linear(points: &[[f64; 2]]) -> Table {
        Table::new(points, Interpolation::Linear).unwrap()
    }

    /// `s.eval(t)` is `v`, to the bit, for each `(t, v)`.
    fn assert_evals(s: &Table, cases: &[(f64, f64)]) {
        for &(t, v) in cases {
            assert_eq!(s.eval(t), v, "t = {t}");
        }
    }

    #[test]
    fn linear_table_ramps_and_holds() {
        let s = linear(&[[4.0, 300.0], [4.5, 330.0], [8.0, 330.0], [8.5, 360.0]]);
        let cases = [
            (0.0, 300.0),
            (4.0, 300.0),
            (4.25, 315.0),
            (4.5, 330.0),
            (6.0, 330.0),
            (100.0, 360.0),
        ];
        assert_evals(&s, &cases);
    }

    #[test]
    fn step_table_switches_at_the_point() {
        let s = Table::new(&[[0.0, 0.0], [5.0, 0.05], [13.0, 0.0]], Interpolation::Step).unwrap();
        let cases = [
            (4.999, 0.0),
            (5.0, 0.05),
            // 5000 steps of 1 ms computed as a product still switches at step 5000.
            (5000.0 * 0.001, 0.05),
            (12.999, 0.05),
            (13.0, 0.0),
        ];
        assert_evals(&s, &cases);
    }

    #[test]
    fn repeated_time_is_a_jump_in_a_linear_table() {
        let s = linear(&[[0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [2.0, 4.0]]);
        assert_evals(&s, &[(0.5, 0.0), (1.0, 2.0), (1.5, 3.0)]);
    }

    #[test]
    fn bad_tables_are_refused() {
        assert!(Table::new(&[], Interpolation::Linear).is_err());
        assert!(Table::new(&[[1.0, 0.0], [0.5, 1.0]], Interpolation::Linear).is_err());
        assert!(Table::new(&[[0.0, f64::NAN]], Interpolation::Step).is_err());
    }
}
