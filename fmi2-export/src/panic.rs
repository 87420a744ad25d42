//! Panics never reach the host's stderr. Every exported function already catches a panic
//! (`catch_unwind`) and turns it into fmi2Fatal with a log line; this hook keeps the
//! default hook from printing the message and a backtrace first.
//!
//! The hook is installed once per library (a cdylib carries its own copy of std, so it
//! sees only this FMU's panics), on the first `fmi2Instantiate`. It silences a panic only
//! while the panicking thread is inside a layer call (`Guard`); any other panic goes to
//! the hook that was installed before, so a Rust program that links the model as a
//! library keeps its own panic reports. The location is kept in a thread-local `Cell`
//! without a destructor, so the hook does not keep an unloaded library alive.

use std::cell::Cell;
use std::sync::Once;

/// Where a panic happened: the tail of the file name (no heap: a `Cell` of plain bytes
/// needs no thread-local destructor), line and column.
#[derive(Clone, Copy)]
struct Where {
    file: [u8; 80],
    len: u8,
    line: u32,
    column: u32,
}

thread_local! {
    static DEPTH: Cell<u32> = const { Cell::new(0) };
    static LOCATION: Cell<Option<Where>> = const { Cell::new(None) };
}

static INSTALL: Once = Once::new();

/// Installs the hook (once; later calls do nothing). Thread-safe.
pub fn install() {
    INSTALL.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if DEPTH.with(Cell::get) > 0 {
                let at = info.location().map(|l| {
                    let tail = l.file().as_bytes();
                    let tail = &tail[tail.len().saturating_sub(80)..];
                    let mut file = [0u8; 80];
                    file[..tail.len()].copy_from_slice(tail);
                    Where {
                        file,
                        len: tail.len() as u8,
                        line: l.line(),
                        column: l.column(),
                    }
                });
                LOCATION.with(|c| c.set(at));
            } else {
                previous(info);
            }
        }));
    });
}

/// Marks the current thread as inside a layer call for as long as it lives.
pub struct Guard(());

impl Guard {
    #[inline(always)]
    pub fn enter() -> Guard {
        DEPTH.with(|d| d.set(d.get() + 1));
        Guard(())
    }
}

impl Drop for Guard {
    #[inline(always)]
    fn drop(&mut self) {
        DEPTH.with(|d| d.set(d.get().saturating_sub(1)));
    }
}

/// The message of a caught panic: its payload and, when the hook saw it, where it was.
pub fn describe(payload: &(dyn std::any::Any + Send)) -> String {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    match LOCATION.with(|c| c.take()) {
        Some(w) => format!(
            "{what} (at {}:{}:{})",
            String::from_utf8_lossy(&w.file[..w.len as usize]),
            w.line,
            w.column
        ),
        None => what,
    }
}
