//! Panics never reach the host's stderr. Every exported function already catches a panic
//! (`catch_unwind`) and turns it into fmi2Fatal with a log line; this hook keeps the
//! default hook from printing the message and a backtrace first.
//!
//! The hook is installed once per library, on the first `fmi2Instantiate`, and chains
//! to the hook it replaces. While an instance of this library is alive or being created
//! ([`Alive`]) it records where a panic happened, for the layer's log line. It keeps the
//! report off stderr only when the library is a shared object (the FMU as shipped, found
//! through `/proc/self/maps` at install): a cdylib carries its own copy of std, whose hook
//! sees only this FMU's code, and every panic there happens inside a call on an instance.
//! Linked into a Rust program as a library, the previous hook still reports every panic
//! (a test's failed assertion must stay visible). Deciding per call, with a thread-local
//! "inside a call" flag, would cost a `__tls_get_addr` call on every FMI call of a shared
//! library: a third of the export layer's budget.
//!
//! The location is kept in a thread-local `Cell` of plain bytes, with no destructor, so
//! the hook does not keep an unloaded library alive.

use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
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

/// Whether this library is a shared object of its own (then its panics stay off stderr).
static SILENCE: AtomicBool = AtomicBool::new(false);

/// Instances of this library alive or being created.
static ALIVE: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static LOCATION: Cell<Option<Where>> = const { Cell::new(None) };
}

static INSTALL: Once = Once::new();

type Hook = Box<dyn Fn(&std::panic::PanicHookInfo<'_>) + Sync + Send + 'static>;

/// The hook replaced at install. Kept in a static, not captured by the new hook: the new
/// hook is then a zero-sized closure whose `Box` allocates nothing, so unloading the
/// library leaks nothing (a captured hook is a 16-byte box per load that std's hook slot,
/// never dropped in an unloaded library, keeps: LeakSanitizer saw it per load cycle).
static PREVIOUS: std::sync::OnceLock<Hook> = std::sync::OnceLock::new();

fn previous(info: &std::panic::PanicHookInfo<'_>) {
    if let Some(h) = PREVIOUS.get() {
        h(info);
    }
}

/// Installs the hook (once; later calls do nothing). Thread-safe.
pub fn install() {
    INSTALL.call_once(|| {
        SILENCE.store(!linked_into_the_executable(), Ordering::Relaxed);
        let _ = PREVIOUS.set(std::panic::take_hook());
        std::panic::set_hook(Box::new(|info| {
            if ALIVE.load(Ordering::Relaxed) > 0 {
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
                if !SILENCE.load(Ordering::Relaxed) {
                    previous(info);
                }
            } else {
                previous(info);
            }
        }));
    });
}

/// Whether this code lives in the program's executable rather than in a shared object.
/// Unknown (no `/proc`): treated as a shared object, the FMU as shipped.
fn linked_into_the_executable() -> bool {
    let here = install as fn() as usize;
    let (Ok(maps), Ok(exe)) = (
        std::fs::read_to_string("/proc/self/maps"),
        std::env::current_exe(),
    ) else {
        return false;
    };
    for line in maps.lines() {
        // start-end perms offset dev inode path
        let mut fields = line.split_whitespace();
        let Some((lo, hi)) = fields.next().and_then(|r| r.split_once('-')) else {
            continue;
        };
        let (Ok(lo), Ok(hi)) = (usize::from_str_radix(lo, 16), usize::from_str_radix(hi, 16))
        else {
            continue;
        };
        if (lo..hi).contains(&here) {
            return fields
                .nth(4)
                .is_some_and(|path| std::path::Path::new(path) == exe);
        }
    }
    false
}

/// One instance alive (or being created): while any exists, panics are silenced.
pub struct Alive(());

impl Alive {
    pub fn new() -> Alive {
        ALIVE.fetch_add(1, Ordering::Relaxed);
        Alive(())
    }
}

impl Default for Alive {
    fn default() -> Self {
        Alive::new()
    }
}

impl Drop for Alive {
    fn drop(&mut self) {
        ALIVE.fetch_sub(1, Ordering::Relaxed);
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
