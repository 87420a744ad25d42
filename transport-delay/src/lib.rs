//! Transport delays of Real signals, physics-free: the delay line (a ring buffer read at
//! a fractional number of steps back, linearly interpolated, in an `exact` or a `causal`
//! mode) and the expressions of time `t` that give delays and signals (the paper's
//! `tau1`..`tau3` included), and the tables of points that signals are read from. One implementation, used by the co-simulation master's delay
//! lines (`cosim`) and by the delay FMU (`fmu-delay`), so the two give the same bits.

pub mod expr;
pub mod line;
pub mod names;
pub mod source;
pub mod table;

pub use expr::TimeExpr;
pub use line::{is_valid_delay, seconds_to_steps, DelayExceeded, DelayLine, DelayMode};
pub use source::SignalSource;
pub use table::{Interpolation, Table};
