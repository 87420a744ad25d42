//! FMU log messages. The `fmi` crate forwards every `fmi2CallbackLogger` call to the `log`
//! facade with the instance name as the record's target; this logger keeps the last few
//! messages per instance so an error can say what the FMU reported, and echoes warnings and
//! errors to stderr unless quiet.

use std::collections::{HashMap, VecDeque};
use std::sync::{Mutex, OnceLock};

const KEEP: usize = 8;

struct FmuLogger {
    recent: Mutex<HashMap<String, VecDeque<String>>>,
    echo: std::sync::atomic::AtomicBool,
}

static LOGGER: OnceLock<FmuLogger> = OnceLock::new();

fn logger() -> &'static FmuLogger {
    LOGGER.get_or_init(|| FmuLogger {
        recent: Mutex::new(HashMap::new()),
        echo: std::sync::atomic::AtomicBool::new(false),
    })
}

impl log::Log for FmuLogger {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        metadata.level() <= log::Level::Info
    }

    fn log(&self, record: &log::Record) {
        // Only the FMU callback uses module path "logger"; other crates' logs are not ours.
        if record.module_path() != Some("logger") || !self.enabled(record.metadata()) {
            return;
        }
        let msg = format!("{}", record.args());
        if record.level() <= log::Level::Warn
            && self.echo.load(std::sync::atomic::Ordering::Relaxed)
        {
            eprintln!("[{}] {}: {}", record.target(), record.level(), msg);
        }
        if let Ok(mut map) = self.recent.lock() {
            let q = map.entry(record.target().to_string()).or_default();
            if q.len() == KEEP {
                q.pop_front();
            }
            q.push_back(msg);
        }
    }

    fn flush(&self) {}
}

/// Install the logger (once per process; later calls only change `echo`).
pub fn install(echo: bool) {
    let l = logger();
    l.echo.store(echo, std::sync::atomic::Ordering::Relaxed);
    if log::set_logger(l).is_ok() {
        log::set_max_level(log::LevelFilter::Info);
    }
}

/// Install the logger if nobody did (echo off); keeps an earlier `install` as it was.
pub fn ensure_installed() {
    if LOGGER.get().is_none() {
        install(false);
    }
}

/// Take (and forget) the messages instance `name` logged since the last call.
pub fn take_recent(name: &str) -> Vec<String> {
    match LOGGER.get() {
        Some(l) => l
            .recent
            .lock()
            .map(|mut m| m.remove(name).map(Vec::from).unwrap_or_default())
            .unwrap_or_default(),
        None => Vec::new(),
    }
}
