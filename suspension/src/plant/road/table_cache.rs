//! Process-wide memo of road knot tables. A knot's value depends only on the road's
//! harmonics, the spacing and the knot's index, so a prefix built by one plant is, bit for
//! bit, the prefix any other plant on the same road would build. Sweeps, Monte Carlo
//! studies and `harness reproduce` run many plants on one road in one process (the FMU's
//! library is loaded once): each used to rebuild the same table, 200 cosines per knot,
//! which cost more than all of its steps.

use std::sync::{Arc, Mutex};

/// Most knots held by all entries together (16 bytes each: 64 MiB); the oldest entries go
/// first when a new table would exceed it.
const MAX_CACHED_KNOTS: usize = 1 << 22;

/// What a knot's value depends on: the synthesis, the exact bits of the spacing, the
/// offset and every harmonic (compared in full, so two roads share an entry only if they are the same).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct RoadKey {
    pub synthesis: super::RoadSynthesis,
    pub dx: u64,
    pub offset: u64,
    pub harmonics: Vec<[u64; 3]>,
}

struct Entry {
    key: RoadKey,
    knots: Arc<Vec<[f64; 2]>>,
}

static TABLES: Mutex<Vec<Entry>> = Mutex::new(Vec::new());

fn tables() -> std::sync::MutexGuard<'static, Vec<Entry>> {
    // A panic elsewhere while holding the lock leaves the entries consistent (each is
    // replaced whole), so a poisoned lock is still usable.
    TABLES.lock().unwrap_or_else(|p| p.into_inner())
}

/// The longest table known for this road (it may be shorter or longer than needed).
pub(super) fn lookup(key: &RoadKey) -> Option<Arc<Vec<[f64; 2]>>> {
    tables()
        .iter()
        .find(|e| e.key == *key)
        .map(|e| Arc::clone(&e.knots))
}

/// Offers a table for this road; kept if it is longer than the one known.
pub(super) fn offer(key: &RoadKey, knots: &[[f64; 2]]) {
    if knots.len() > MAX_CACHED_KNOTS {
        return;
    }
    let mut t = tables();
    if let Some(i) = t.iter().position(|e| e.key == *key) {
        if t[i].knots.len() >= knots.len() {
            return;
        }
        t.remove(i);
    }
    while t.iter().map(|e| e.knots.len()).sum::<usize>() + knots.len() > MAX_CACHED_KNOTS {
        t.remove(0);
    }
    t.push(Entry {
        key: key.clone(),
        knots: Arc::new(knots.to_vec()),
    });
}

/// Drops every shared table. For the FMU's unload hook: Rust never drops a static, and a
/// host that loads a fresh copy of the library per simulation (fmpy's `simulate_fmu`) would
/// otherwise keep each copy's tables after `dlclose`. Skips the clearing (and blocks no
/// one) if another thread holds the store at that moment.
pub fn release_all() {
    let mut t = match TABLES.try_lock() {
        Ok(t) => t,
        Err(std::sync::TryLockError::Poisoned(p)) => p.into_inner(),
        Err(std::sync::TryLockError::WouldBlock) => return,
    };
    // Replace, not clear: `clear` keeps the capacity.
    *t = Vec::new();
}

/// Knots held by all entries together (for tests of the unload hook).
pub fn cached_knots() -> usize {
    tables().iter().map(|e| e.knots.len()).sum()
}
