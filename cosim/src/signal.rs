//! Signals the master feeds into Real inputs: a constant, an expression of `t`, or a table.

use crate::expr::TimeExpr;

pub use transport_delay::table::{Interpolation, Table};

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
    /// Points `(t, v)` with non-decreasing `t` (`transport_delay::Table`, which the signal
    /// FMU reads too).
    Table(Table),
}

impl Signal {
    /// A table, checked: at least one point, finite, times non-decreasing.
    pub fn table(points: &[[f64; 2]], interpolation: Interpolation) -> Result<Self, String> {
        Table::new(points, interpolation).map(Signal::Table)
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
            Signal::Table(table) => Ok(table.eval(time)),
        }
    }

    /// The times at which the signal changes abruptly or starts a ramp (for metrics).
    pub fn breakpoints(&self) -> Vec<f64> {
        match self {
            Signal::Table(table) => table.t.clone(),
            _ => Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_signal_reads_the_shared_table() {
        let s = Signal::table(&[[0.0, 0.0], [1.0, 2.0]], Interpolation::Linear).unwrap();
        assert_eq!(s.eval(0.5).unwrap(), 1.0);
        assert_eq!(s.breakpoints(), vec![0.0, 1.0]);
        assert!(Signal::table(&[], Interpolation::Step).is_err());
    }
}
