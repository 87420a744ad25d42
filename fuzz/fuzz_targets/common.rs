//! Shared by the call-sequence targets: run the decoded sequence, give libFuzzer the
//! state transitions it reached as extra coverage, and turn a finding into a crash.

use mrd_aas::fmi_seq::{decode, Runner};
use std::sync::atomic::{AtomicU8, Ordering};

const COUNTERS: usize = 1 << 14;

/// libFuzzer's extra counters (Linux): a byte per hashed pair of consecutive
/// (function, state, status) codes, so a new transition counts as new coverage.
#[used]
#[link_section = "__libfuzzer_extra_counters"]
static EXTRA: [AtomicU8; COUNTERS] = [const { AtomicU8::new(0) }; COUNTERS];

/// Calls per input at most (a few ms per input keeps >1e6 executions feasible).
pub const MAX_OPS: usize = 64;

pub fn run(runner: &Runner, data: &[u8]) {
    let ops = decode(data, MAX_OPS);
    let mut trace = Vec::with_capacity(2 * MAX_OPS);
    let findings = runner.run_traced(&ops, &mut trace);
    for w in trace.windows(2) {
        let i = (w[0].rotate_left(7) ^ w[1]) as usize % COUNTERS;
        let c = &EXTRA[i];
        c.store(
            c.load(Ordering::Relaxed).saturating_add(1),
            Ordering::Relaxed,
        );
    }
    if !findings.is_empty() {
        panic!("{}: {findings:#?}\nsequence: {ops:#?}", runner.fmu.id);
    }
}
