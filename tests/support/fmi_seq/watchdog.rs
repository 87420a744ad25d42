//! A hung fmi2DoStep cannot be caught in process: a watchdog thread prints the sequence
//! and the call, then aborts, so a test run reports the hang instead of never ending.
//! (libFuzzer's `-timeout` does the same for the fuzz targets.)

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, Once};
use std::time::{Duration, Instant};

/// Seconds a single call may take before the process is aborted.
pub const LIMIT_S: u64 = 20;
static SEQUENCE: Mutex<String> = Mutex::new(String::new());
static OPS: Mutex<Option<(String, Vec<super::Op>)>> = Mutex::new(None);
static CALL: Mutex<String> = Mutex::new(String::new());
/// Milliseconds since `EPOCH` when the running call started, 0 when none runs.
static STARTED_MS: AtomicU64 = AtomicU64::new(0);
static EPOCH: Mutex<Option<Instant>> = Mutex::new(None);
static SPAWN: Once = Once::new();

fn now_ms() -> u64 {
    let mut e = EPOCH.lock().unwrap();
    e.get_or_insert_with(Instant::now).elapsed().as_millis() as u64 + 1
}

/// Names the sequence that runs now (formatted only if it hangs).
pub fn arm_sequence(id: &str, ops: &[super::Op]) {
    if std::env::var_os("FMI_SEQ_NO_WATCHDOG").is_some() {
        return;
    }
    *OPS.lock().unwrap() = Some((id.to_string(), ops.to_vec()));
    arm(String::new());
}

/// Starts the watchdog (once) and names what runs now.
pub fn arm(what: String) {
    if std::env::var_os("FMI_SEQ_NO_WATCHDOG").is_some() {
        return;
    }
    if !what.is_empty() {
        *OPS.lock().unwrap() = None;
    }
    *SEQUENCE.lock().unwrap() = what;
    SPAWN.call_once(|| {
        std::thread::spawn(|| loop {
            std::thread::sleep(Duration::from_millis(200));
            let t0 = STARTED_MS.load(Ordering::SeqCst);
            if t0 != 0 && now_ms().saturating_sub(t0) > LIMIT_S * 1000 {
                let mut what = SEQUENCE.lock().unwrap().clone();
                if let Some((id, ops)) = OPS.lock().unwrap().as_ref() {
                    what = format!("{id}: {ops:?}");
                }
                eprintln!(
                    "HANG: {} did not return within {LIMIT_S} s\nin: {what}",
                    CALL.lock().unwrap()
                );
                std::process::abort();
            }
        });
    });
}

/// Marks a call as running until dropped.
pub struct Call;
impl Call {
    pub fn start(at: usize, t: f64, h: f64) -> Call {
        Call::named(format!("call {at}: fmi2DoStep(t = {t:e}, h = {h:e})"))
    }
    /// Any call; `what` is printed if it hangs.
    pub fn named(what: String) -> Call {
        *CALL.lock().unwrap() = what;
        STARTED_MS.store(now_ms(), Ordering::SeqCst);
        Call
    }
}
impl Drop for Call {
    fn drop(&mut self) {
        STARTED_MS.store(0, Ordering::SeqCst);
    }
}
