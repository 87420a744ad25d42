//! Observers: callbacks the execution calls as the run goes (after libcosim's
//! `observer.hpp`). Result files ([`CsvObserver`]), a progress bar ([`ProgressObserver`])
//! and the study's metrics are observers; the master computes nothing for them.

mod csv;
mod progress;

pub use self::csv::{format_like_the_writer, format_real, CsvObserver};
pub use progress::ProgressObserver;

use crate::algorithm::{Column, Value};

/// What an observer is told about the run.
#[derive(Debug, Clone, Copy)]
pub struct RunInfo<'a> {
    /// Every observed column; a row holds one value per column, in this order.
    pub columns: &'a [Column],
    /// Instance names, by slave index.
    pub slaves: &'a [String],
    pub start_time: f64,
    pub stop_time: f64,
    /// Communication step (s).
    pub step: f64,
    pub steps_planned: u64,
    /// Steps done (at `simulation_finished`: where the run stopped).
    pub steps_done: u64,
}

/// Callbacks of one run. A row at `t_k` holds the outputs read at `t_k` and the inputs
/// applied over the step from `t_k` (the last row, at the stop time, the inputs that would
/// be applied next).
pub trait Observer {
    /// Real variables this observer reads beyond the recorded ones: `(field, "slave.var")`;
    /// the field names the source of the reference in errors.
    fn observed(&self) -> Vec<(String, String)> {
        Vec::new()
    }

    /// Once, after the system is resolved and before initialization.
    fn simulation_started(&mut self, _run: &RunInfo) -> Result<(), String> {
        Ok(())
    }

    /// One row, in time order.
    fn step_complete(&mut self, t: f64, row: &[Value]);

    /// Once, after the last row (complete run or not) and `fmi2Terminate`. Returns named
    /// sections for the run's summary (e.g. `("files", ...)`).
    fn simulation_finished(
        &mut self,
        _run: &RunInfo,
    ) -> Result<Vec<(String, serde_json::Value)>, String> {
        Ok(Vec::new())
    }
}
