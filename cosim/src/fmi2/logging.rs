//! FMU log messages. The `fmi` crate forwards every `fmi2CallbackLogger` call to the `log`
//! facade with the instance name as the record's target; this logger keeps the last few
//! messages per instance so an error can say what the FMU reported, and echoes the first
//! few messages at or above the chosen level to stderr unless quiet (then says how many
//! more there were: [`finish_echo`]).

use std::collections::{HashMap, VecDeque};
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::{Mutex, OnceLock};

const KEEP: usize = 8;
/// Messages echoed per instance before the rest are only counted.
pub const ECHO_FIRST: u64 = 5;

/// How much an FMU logs (`--fmu-log`): the categories enabled with `fmi2SetDebugLogging`
/// and the messages echoed on stderr.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default)]
pub enum LogLevel {
    /// `loggingOn = fmi2False`.
    Off,
    /// Errors only (`logStatusError`, `logStatusFatal`).
    Error,
    /// Warnings and errors (plus `logStatusWarning`, `logStatusDiscard`): the default.
    #[default]
    Warning,
    /// Every declared category but the per-call traces (`logCalls`, `logAll`).
    Info,
    /// Every declared category.
    All,
}

impl std::str::FromStr for LogLevel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Ok(match s {
            "off" => LogLevel::Off,
            "error" => LogLevel::Error,
            "warning" => LogLevel::Warning,
            "info" => LogLevel::Info,
            "all" => LogLevel::All,
            _ => {
                return Err(format!(
                    "unknown FMU log level \"{s}\" (off, error, warning, info, all)"
                ))
            }
        })
    }
}

impl LogLevel {
    /// The declared categories (names from modelDescription.xml) to enable at this level.
    /// The FMI 2.0 standard's recommended names decide; an FMU declaring none gets `[]`
    /// (all categories; the echo still filters by level).
    pub fn categories<'a>(self, declared: &[&'a str]) -> Vec<&'a str> {
        let wanted = |c: &str| match self {
            LogLevel::Off => false,
            LogLevel::Error => matches!(c, "logStatusError" | "logStatusFatal"),
            LogLevel::Warning => matches!(
                c,
                "logStatusError" | "logStatusFatal" | "logStatusWarning" | "logStatusDiscard"
            ),
            LogLevel::Info => !matches!(c, "logCalls" | "logAll"),
            LogLevel::All => true,
        };
        declared.iter().copied().filter(|c| wanted(c)).collect()
    }

    fn admits(self, level: log::Level) -> bool {
        match self {
            LogLevel::Off => false,
            LogLevel::Error => level <= log::Level::Error,
            // fmi-sys logs fmi2Discard messages at Trace.
            LogLevel::Warning => level <= log::Level::Warn || level == log::Level::Trace,
            LogLevel::Info | LogLevel::All => true,
        }
    }

    fn code(self) -> u8 {
        self as u8
    }

    fn from_code(c: u8) -> Self {
        [
            LogLevel::Off,
            LogLevel::Error,
            LogLevel::Warning,
            LogLevel::Info,
            LogLevel::All,
        ][usize::from(c).min(4)]
    }
}

struct FmuLogger {
    recent: Mutex<HashMap<String, VecDeque<String>>>,
    /// Messages seen per instance since the last [`finish_echo`] (for the "N more" line).
    seen: Mutex<HashMap<String, u64>>,
    /// Warning messages (status fmi2Warning) per instance name, echoed or not.
    warnings: Mutex<HashMap<String, u64>>,
    echo: AtomicBool,
    level: AtomicU8,
}

static LOGGER: OnceLock<FmuLogger> = OnceLock::new();

fn logger() -> &'static FmuLogger {
    LOGGER.get_or_init(|| FmuLogger {
        recent: Mutex::new(HashMap::new()),
        seen: Mutex::new(HashMap::new()),
        warnings: Mutex::new(HashMap::new()),
        echo: AtomicBool::new(false),
        level: AtomicU8::new(LogLevel::default().code()),
    })
}

impl log::Log for FmuLogger {
    fn enabled(&self, _metadata: &log::Metadata) -> bool {
        true
    }

    fn log(&self, record: &log::Record) {
        // Only the FMU callback uses module path "logger"; other crates' logs are not ours.
        if record.module_path() != Some("logger") {
            return;
        }
        let msg = format!("{}", record.args());
        if record.level() == log::Level::Warn {
            if let Ok(mut m) = self.warnings.lock() {
                *m.entry(record.target().to_string()).or_default() += 1;
            }
        }
        let level = LogLevel::from_code(self.level.load(Ordering::Relaxed));
        if level.admits(record.level()) && self.echo.load(Ordering::Relaxed) {
            let n = self.seen.lock().map_or(0, |mut m| {
                let n = m.entry(record.target().to_string()).or_default();
                *n += 1;
                *n
            });
            if n <= ECHO_FIRST {
                let what = if record.level() == log::Level::Trace {
                    "DISCARD".to_string()
                } else {
                    record.level().to_string()
                };
                eprintln!("[{}] {what}: {msg}", record.target());
            }
        }
        if record.level() > log::Level::Info && record.level() != log::Level::Trace {
            return;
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
    l.echo.store(echo, Ordering::Relaxed);
    if log::set_logger(l).is_ok() {
        log::set_max_level(log::LevelFilter::Trace);
    }
}

/// Set what FMUs instantiated from now on log, and what is echoed.
pub fn set_level(level: LogLevel) {
    logger().level.store(level.code(), Ordering::Relaxed);
}

/// The level FMUs are instantiated with.
pub fn level() -> LogLevel {
    LogLevel::from_code(logger().level.load(Ordering::Relaxed))
}

/// Install the logger if nobody did (echo off); keeps an earlier `install` as it was.
pub fn ensure_installed() {
    if LOGGER.get().is_none() {
        install(false);
    }
}

/// Say on stderr how many messages per instance were not echoed, and start counting
/// afresh (end of a run).
pub fn finish_echo() {
    let Some(l) = LOGGER.get() else { return };
    let Ok(mut seen) = l.seen.lock() else { return };
    let mut names: Vec<_> = seen.iter().filter(|(_, &n)| n > ECHO_FIRST).collect();
    names.sort();
    for (name, n) in names {
        eprintln!("[{name}] {} more FMU log messages", n - ECHO_FIRST);
    }
    seen.clear();
}

/// Instance names in use by live instances of this process (see [`claim_name`]).
static LIVE: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// The name to instantiate an FMU with so that its log messages are its own: the
/// scenario's `name` when no live instance of this process uses it (so `harness run`
/// and its messages show the plain name), else `name#k` with the smallest free k. The
/// `fmi` crate reports each message under the instantiated name, and parallel runs in
/// one process (a sweep, the reproduction) use the same scenario names: without this
/// their messages and warning counts would mix. Give it back with [`release_name`].
pub fn claim_name(name: &str) -> String {
    let mut live = LIVE.lock().unwrap_or_else(|p| p.into_inner());
    let key = (0..)
        .map(|k| {
            if k == 0 {
                name.to_string()
            } else {
                format!("{name}#{k}")
            }
        })
        .find(|c| !live.contains(c))
        .unwrap_or_else(|| name.to_string());
    live.push(key.clone());
    key
}

/// Free a name from [`claim_name`] (the instance is gone).
pub fn release_name(key: &str) {
    let mut live = LIVE.lock().unwrap_or_else(|p| p.into_inner());
    if let Some(i) = live.iter().position(|n| n == key) {
        live.swap_remove(i);
    }
}

/// Warning messages instance `name` (the name it was instantiated with, unique among
/// live instances: [`claim_name`]) logged since [`reset_warnings`].
pub fn logged_warnings(name: &str) -> u64 {
    LOGGER
        .get()
        .and_then(|l| {
            l.warnings
                .lock()
                .ok()
                .map(|m| m.get(name).copied().unwrap_or(0))
        })
        .unwrap_or(0)
}

/// Start counting instance `name`'s warning messages from 0.
pub fn reset_warnings(name: &str) {
    if let Some(Ok(mut m)) = LOGGER.get().map(|l| l.warnings.lock()) {
        m.remove(name);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn live_instances_get_distinct_log_names_and_a_freed_name_is_reused() {
        let a = claim_name("claim_test_plant");
        let b = claim_name("claim_test_plant");
        let c = claim_name("claim_test_plant");
        assert_eq!(
            [a.as_str(), b.as_str(), c.as_str()],
            [
                "claim_test_plant",
                "claim_test_plant#1",
                "claim_test_plant#2"
            ]
        );
        release_name(&a);
        assert_eq!(claim_name("claim_test_plant"), "claim_test_plant");
        release_name(&b);
        assert_eq!(claim_name("claim_test_plant"), "claim_test_plant#1");
    }

    #[test]
    fn levels_enable_the_declared_status_categories() {
        let declared = [
            "logEvents",
            "logStatusWarning",
            "logStatusDiscard",
            "logStatusError",
            "logCalls",
        ];
        assert!(LogLevel::Off.categories(&declared).is_empty());
        assert_eq!(
            LogLevel::Error.categories(&declared),
            vec!["logStatusError"]
        );
        assert_eq!(
            LogLevel::Warning.categories(&declared),
            vec!["logStatusWarning", "logStatusDiscard", "logStatusError"]
        );
        assert_eq!(LogLevel::Info.categories(&declared).len(), 4);
        assert_eq!(LogLevel::All.categories(&declared).len(), 5);
        assert_eq!("warning".parse::<LogLevel>(), Ok(LogLevel::Warning));
        assert!("loud".parse::<LogLevel>().unwrap_err().contains("loud"));
    }
}
