//! Expressions of time `t` for signals and delays: the shared implementation in
//! `transport-delay` (the delay FMU evaluates the same expressions), re-exported here.

pub use transport_delay::expr::*;
