//! A progress bar on stderr (only drawn when stderr is a terminal).

use super::{Observer, RunInfo};
use crate::algorithm::Value;
use std::io::IsTerminal;

pub struct ProgressObserver {
    prefix: String,
    bar: Option<indicatif::ProgressBar>,
    rows: u64,
    tick: u64,
}

impl ProgressObserver {
    /// A bar labelled `prefix` (e.g. the scenario's file stem).
    pub fn new(prefix: impl Into<String>) -> Self {
        ProgressObserver {
            prefix: prefix.into(),
            bar: None,
            rows: 0,
            tick: 1,
        }
    }
}

impl Observer for ProgressObserver {
    fn simulation_started(&mut self, run: &RunInfo) -> Result<(), String> {
        let n = run.steps_planned;
        self.tick = (n / 200).max(1);
        self.bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(n);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{prefix} [{bar:40}] {pos}/{len} steps, {elapsed} (eta {eta})",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            b.set_prefix(self.prefix.clone());
            b
        });
        Ok(())
    }

    fn step_complete(&mut self, _t: f64, _row: &[Value]) {
        if let Some(b) = &self.bar {
            if self.rows.is_multiple_of(self.tick) {
                b.set_position(self.rows);
            }
        }
        self.rows += 1;
    }

    fn simulation_finished(
        &mut self,
        _run: &RunInfo,
    ) -> Result<Vec<(String, serde_json::Value)>, String> {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
        Ok(Vec::new())
    }
}
