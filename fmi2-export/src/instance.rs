//! One FMU instance: the model, the FMI state machine, time counting and logging.
//! Everything here is safe Rust; the `api` module turns C pointers into calls on this.

use crate::ffi::*;
use crate::model::*;
use std::ffi::{CStr, CString};
use std::path::PathBuf;

/// States of the FMI 2.0 co-simulation state machine, as bits so a function can declare
/// the set of states it is legal in (as the Reference FMUs do with masks).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u16)]
pub enum State {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepComplete = 1 << 2,
    StepInProgress = 1 << 3,
    StepFailed = 1 << 4,
    StepCanceled = 1 << 5,
    Terminated = 1 << 6,
    Error = 1 << 7,
    Fatal = 1 << 8,
}

impl State {
    pub const ALL: [State; 9] = [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::StepInProgress,
        State::StepFailed,
        State::StepCanceled,
        State::Terminated,
        State::Error,
        State::Fatal,
    ];
    pub fn name(self) -> &'static str {
        match self {
            State::Instantiated => "instantiated",
            State::InitializationMode => "initializationMode",
            State::StepComplete => "stepComplete",
            State::StepInProgress => "stepInProgress",
            State::StepFailed => "stepFailed",
            State::StepCanceled => "stepCanceled",
            State::Terminated => "terminated",
            State::Error => "error",
            State::Fatal => "fatal",
        }
    }
}

/// Legal states of each function (FMI 2.0 standard, section 4.2.4, co-simulation table).
pub mod mask {
    use super::State::*;
    const fn bits(states: &[super::State]) -> u16 {
        let mut m = 0;
        let mut i = 0;
        while i < states.len() {
            m |= states[i] as u16;
            i += 1;
        }
        m
    }
    pub const ANY_BUT_FATAL: u16 = bits(&[
        Instantiated,
        InitializationMode,
        StepComplete,
        StepInProgress,
        StepFailed,
        StepCanceled,
        Terminated,
        Error,
    ]);
    pub const SET_DEBUG_LOGGING: u16 = ANY_BUT_FATAL;
    pub const SETUP_EXPERIMENT: u16 = bits(&[Instantiated]);
    pub const ENTER_INITIALIZATION_MODE: u16 = bits(&[Instantiated]);
    pub const EXIT_INITIALIZATION_MODE: u16 = bits(&[InitializationMode]);
    pub const TERMINATE: u16 = bits(&[StepComplete, StepFailed, StepCanceled]);
    pub const RESET: u16 = ANY_BUT_FATAL;
    pub const GET: u16 = bits(&[
        InitializationMode,
        StepComplete,
        StepFailed,
        StepCanceled,
        Terminated,
        Error,
    ]);
    pub const SET: u16 = bits(&[Instantiated, InitializationMode, StepComplete]);
    pub const FMU_STATE: u16 = bits(&[
        Instantiated,
        InitializationMode,
        StepComplete,
        StepFailed,
        StepCanceled,
        Terminated,
        Error,
    ]);
    pub const DIRECTIONAL_DERIVATIVE: u16 = GET;
    pub const SET_REAL_INPUT_DERIVATIVES: u16 = SET;
    pub const GET_REAL_OUTPUT_DERIVATIVES: u16 =
        bits(&[StepComplete, StepFailed, StepCanceled, Terminated, Error]);
    pub const DO_STEP: u16 = bits(&[StepComplete]);
    pub const CANCEL_STEP: u16 = bits(&[StepInProgress]);
    pub const GET_STATUS: u16 = bits(&[
        StepComplete,
        StepInProgress,
        StepFailed,
        StepCanceled,
        Terminated,
    ]);
}

/// Log categories the layer declares in `<LogCategories>` and routes messages to.
pub const LOG_EVENTS: &str = "logEvents";
pub const LOG_STATUS_WARNING: &str = "logStatusWarning";
pub const LOG_STATUS_DISCARD: &str = "logStatusDiscard";
pub const LOG_STATUS_ERROR: &str = "logStatusError";
pub const LOG_CALLS: &str = "logCalls";

pub const LAYER_LOG_CATEGORIES: [(&str, &str); 5] = [
    (LOG_EVENTS, "Model events and information"),
    (LOG_STATUS_WARNING, "Messages behind fmi2Warning"),
    (LOG_STATUS_DISCARD, "Messages behind fmi2Discard"),
    (LOG_STATUS_ERROR, "Messages behind fmi2Error and fmi2Fatal"),
    (LOG_CALLS, "Every FMI function call (verbose)"),
];

/// `fmi2SetDebugLogging` named a category the FMU does not declare.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown log category '{name}' (declared: {declared})")]
pub struct UnknownCategory {
    pub name: String,
    pub declared: String,
}

/// The host's logger and the enabled categories. Copied at instantiation: the caller's
/// callback struct may be gone after `fmi2Instantiate` returns.
pub struct HostLogger {
    logger: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
    instance_name: CString,
    categories: Vec<(String, bool)>,
    /// Cached `logCalls` switch: checked on every call, so no string compares there.
    pub calls: bool,
}

// SAFETY: the environment pointer is only handed back to the host's own logger; the FMI
// standard lets a host use an instance from any thread (one call at a time).
unsafe impl Send for HostLogger {}

impl HostLogger {
    pub fn new(
        logger: fmi2CallbackLogger,
        env: fmi2ComponentEnvironment,
        instance_name: CString,
        extra: &[(&str, &str)],
        logging_on: bool,
    ) -> Self {
        let categories = LAYER_LOG_CATEGORIES
            .iter()
            .chain(extra.iter())
            .map(|(name, _)| {
                // Errors are always reported: they explain an error status the host sees.
                let on = if *name == LOG_CALLS {
                    false
                } else {
                    logging_on || *name == LOG_STATUS_ERROR
                };
                (name.to_string(), on)
            })
            .collect();
        HostLogger {
            logger,
            env,
            instance_name,
            categories,
            calls: false,
        }
    }

    pub fn is_enabled(&self, category: &str) -> bool {
        self.categories
            .iter()
            .any(|(name, on)| *on && name == category)
    }

    /// `fmi2SetDebugLogging`: with no categories, switch all; else the named ones.
    pub fn set_debug_logging(&mut self, on: bool, names: &[String]) -> Result<(), UnknownCategory> {
        if names.is_empty() {
            for (_, enabled) in &mut self.categories {
                *enabled = on;
            }
            self.calls = on;
            return Ok(());
        }
        for n in names {
            match self.categories.iter_mut().find(|(name, _)| name == n) {
                Some((_, enabled)) => {
                    *enabled = on;
                    if n == LOG_CALLS {
                        self.calls = on;
                    }
                }
                None => {
                    let known: Vec<&str> =
                        self.categories.iter().map(|(n, _)| n.as_str()).collect();
                    return Err(UnknownCategory {
                        name: n.clone(),
                        declared: known.join(", "),
                    });
                }
            }
        }
        Ok(())
    }

    pub fn log(&self, status: fmi2Status, category: &str, message: &str) {
        if !self.is_enabled(category) {
            return;
        }
        let Some(logger) = self.logger else { return };
        let cat = CString::new(category).unwrap_or_default();
        let msg = CString::new(message.replace('\0', " ")).unwrap_or_default();
        // SAFETY: `logger` is the host's callback with the FMI 2.0 signature; every
        // string is a valid NUL-terminated C string that outlives the call, and the
        // message goes through "%s" so a '%' in it is never read as a format directive.
        unsafe {
            logger(
                self.env,
                self.instance_name.as_ptr(),
                status,
                cat.as_ptr(),
                c"%s".as_ptr(),
                msg.as_ptr(),
            );
        }
    }
}

/// The `Log` a model sees during a callback.
pub struct ModelLog<'a> {
    pub host: &'a HostLogger,
}

impl Log for ModelLog<'_> {
    fn info(&mut self, message: &str) {
        self.host.log(FMI2_OK, LOG_EVENTS, message);
    }
    fn warning(&mut self, message: &str) {
        self.host.log(FMI2_WARNING, LOG_STATUS_WARNING, message);
    }
    fn category(&mut self, category: &str, message: &str) {
        self.host.log(FMI2_OK, category, message);
    }
}

/// Integer communication-step counting: `time = base + k*step`, rebased whenever the
/// master changes the step size, so time never accumulates rounding by summation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clock {
    pub base: f64,
    pub step: f64,
    pub k: u64,
}

impl Clock {
    pub fn new(start: f64) -> Self {
        Clock {
            base: start,
            step: 0.0,
            k: 0,
        }
    }
    /// Largest step count whose time is exact (`k` as f64 is exact below 2^53).
    pub const MAX_STEPS: u64 = 1 << 53;

    #[inline(always)]
    pub fn now(&self) -> f64 {
        // `k < 2^53`, so through i64 (one instruction) is the same value as `k as f64`.
        self.base + (self.k as i64) as f64 * self.step
    }
    /// Relative tolerance for "same step size" and "same communication point".
    pub const REL_TOL: f64 = 1e-6;

    /// Whether a master's communication point `t` is this clock's time within tolerance
    /// (masters send 0.0010000000000012 or 0.0009999999985 for 1 ms).
    pub fn matches(&self, t: f64, h: f64) -> bool {
        self.matches_at(self.now(), t, h)
    }
    /// [`Clock::matches`] with `now` already computed.
    #[inline(always)]
    pub fn matches_at(&self, now: f64, t: f64, h: f64) -> bool {
        (t - now).abs()
            <= Self::REL_TOL * h.abs().max(self.step.abs()) + 4.0 * f64::EPSILON * now.abs()
    }
    /// The end time of a step of size `h` from now, and the clock after it.
    pub fn advanced(&self, h: f64) -> Clock {
        self.advanced_from(self.now(), h)
    }
    /// [`Clock::advanced`] with `now` already computed.
    #[inline(always)]
    pub fn advanced_from(&self, now: f64, h: f64) -> Clock {
        // Once a step is taken `step > 0`, so `h == step` passes the tolerance too.
        if self.k > 0 && (h == self.step || (h - self.step).abs() <= Self::REL_TOL * self.step) {
            Clock {
                k: self.k + 1,
                ..*self
            }
        } else {
            Clock {
                base: now,
                step: h,
                k: 1,
            }
        }
    }
}

/// One variable of one base type, as the hot path reads it: the accessors and the states
/// it may be set in, in a dense array indexed by value reference.
pub struct SlotOf<G, S> {
    pub get: G,
    pub set: Option<S>,
    /// States (bits) in which the variable may be set.
    pub settable_in: u16,
    /// Row in the variable table (for names in messages).
    pub row: u32,
}

impl<G, S> SlotOf<G, S> {
    /// `at`: the states it may be set in and its row.
    fn new(get: G, set: Option<S>, (settable_in, row): (u16, u32)) -> Self {
        SlotOf {
            get,
            set,
            settable_in,
            row,
        }
    }
}

/// A Real, Integer or Boolean variable.
pub type Slot<M, T> = SlotOf<fn(&M) -> T, fn(&mut M, T) -> SetOutcome>;

/// String variables (their getters return owned strings, their setters borrow).
pub type StringSlot<M> = SlotOf<fn(&M) -> String, fn(&mut M, &str) -> SetOutcome>;

/// The variable table per base type, value reference -> slot.
pub struct Slots<M> {
    pub real: Vec<Slot<M, f64>>,
    pub integer: Vec<Slot<M, i32>>,
    pub boolean: Vec<Slot<M, bool>>,
    pub string: Vec<StringSlot<M>>,
}

impl<M> Slots<M> {
    pub fn new(vars: &[Variable<M>]) -> Self {
        let mut s = Slots {
            real: vec![],
            integer: vec![],
            boolean: vec![],
            string: vec![],
        };
        for (i, v) in vars.iter().enumerate() {
            let at = (settable_states(v), i as u32);
            match v.access {
                Access::Real { get, set } => s.real.push(SlotOf::new(get, set, at)),
                Access::Integer { get, set } => s.integer.push(SlotOf::new(get, set, at)),
                Access::Boolean { get, set } => s.boolean.push(SlotOf::new(get, set, at)),
                Access::String { get, set } => s.string.push(SlotOf::new(get, set, at)),
            }
        }
        s
    }
}

/// Value references are positions among the variables of one base type, in table order.
pub fn value_references<M>(vars: &[Variable<M>]) -> Vec<u32> {
    let mut next = [0u32; 4];
    vars.iter()
        .map(|v| {
            let i = v.access.base_type() as usize;
            next[i] += 1;
            next[i] - 1
        })
        .collect()
}

/// A numeric FMI type: how its values cross the C ABI and where its slots are. One
/// generic get/set path serves every type (as Reference-FMUs' `GET_VARIABLES(T)`).
pub trait Scalar: Copy + std::fmt::Display + 'static {
    /// The C type of a value (`fmi2Boolean` is an int).
    type Ffi: Copy;
    const TYPE: BaseType;
    const GET: &'static str;
    const SET: &'static str;
    fn to_ffi(self) -> Self::Ffi;
    fn from_ffi(x: Self::Ffi) -> Self;
    fn slots<M>(s: &Slots<M>) -> &[Slot<M, Self>];
    /// Whether the layer accepts the value at all (a Real must be finite).
    #[inline(always)]
    fn is_acceptable(self) -> bool {
        true
    }
}

/// `Scalar` for a Rust type, its C type and conversions, its slots and its functions.
macro_rules! scalar {
    ($t:ty, $ffi:ty, $base:ident, $slots:ident, $get:literal, $set:literal,
     |$x:ident| $to:expr, |$y:ident| $from:expr $(, acceptable |$z:ident| $ok:expr)?) => {
        impl Scalar for $t {
            type Ffi = $ffi;
            const TYPE: BaseType = BaseType::$base;
            const GET: &'static str = $get;
            const SET: &'static str = $set;
            #[inline(always)]
            fn to_ffi(self) -> $ffi {
                let $x = self;
                $to
            }
            #[inline(always)]
            fn from_ffi($y: $ffi) -> $t {
                $from
            }
            #[inline(always)]
            fn slots<M>(s: &Slots<M>) -> &[Slot<M, $t>] {
                &s.$slots
            }
            $(
                #[inline(always)]
                fn is_acceptable(self) -> bool {
                    let $z = self;
                    $ok
                }
            )?
        }
    };
}

scalar!(
    f64,
    fmi2Real,
    Real,
    real,
    "fmi2GetReal",
    "fmi2SetReal",
    |x| x,
    |y| y,
    acceptable | z | z.is_finite()
);
scalar!(
    i32,
    fmi2Integer,
    Integer,
    integer,
    "fmi2GetInteger",
    "fmi2SetInteger",
    |x| x,
    |y| y
);
scalar!(
    bool,
    fmi2Boolean,
    Boolean,
    boolean,
    "fmi2GetBoolean",
    "fmi2SetBoolean",
    |x| x as fmi2Boolean,
    |y| y != FMI2_FALSE
);

/// The layer's state that travels with an FMU state snapshot.
#[derive(Clone)]
pub struct Snapshot<M> {
    pub model: M,
    pub state: State,
    pub clock: Clock,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub last_successful_time: f64,
    pub terminated: bool,
}

/// One FMU instance. The fields the per-step calls read come first.
pub struct Instance<M: Model> {
    pub state: State,
    pub terminated: bool,
    pub log: HostLogger,
    pub clock: Clock,
    pub stop_time: Option<f64>,
    pub last_successful_time: f64,
    pub slots: Slots<M>,
    pub model: M,
    pub start_time: f64,
    pub vars: Vec<Variable<M>>,
    pub resources: Option<PathBuf>,
    /// Strings handed out by `fmi2GetString` live here until the next call.
    pub string_buffer: Vec<CString>,
    /// Counts this instance for the panic hook.
    _alive: crate::panic::Alive,
}

/// The states in which a variable may be set (standard 4.2.4, footnotes 1-3 of the
/// co-simulation table): before and during initialization parameters, inputs and
/// exact/approx variables; after it only inputs and tunable parameters.
pub fn settable_states<M>(v: &Variable<M>) -> u16 {
    if !v.access.is_settable() || v.variability == Variability::Constant {
        return 0;
    }
    let mut bits = 0;
    if matches!(v.causality, Causality::Parameter | Causality::Input)
        || matches!(v.initial, Some(Initial::Exact) | Some(Initial::Approx))
    {
        bits |= State::Instantiated as u16 | State::InitializationMode as u16;
    }
    if v.causality == Causality::Input
        || (v.causality == Causality::Parameter && v.variability == Variability::Tunable)
    {
        bits |= State::StepComplete as u16;
    }
    bits
}

impl<M: Model> Instance<M> {
    pub fn new(
        log: HostLogger,
        resources: Option<PathBuf>,
        alive: crate::panic::Alive,
    ) -> Result<Self, ModelError> {
        let mut model = M::new_default();
        model.load_resources(resources.as_deref(), &mut ModelLog { host: &log })?;
        let vars = M::variables();
        let slots = Slots::new(&vars);
        Ok(Instance {
            state: State::Instantiated,
            terminated: false,
            log,
            clock: Clock::new(0.0),
            stop_time: None,
            last_successful_time: 0.0,
            slots,
            model,
            start_time: 0.0,
            vars,
            resources,
            string_buffer: Vec::new(),
            _alive: alive,
        })
    }

    /// `fmi2Reset`: exactly like a fresh instance (the model is rebuilt from its defaults
    /// and its resources read again), keeping the host's logger settings.
    pub fn reset(&mut self) -> Result<(), ModelError> {
        let mut model = M::new_default();
        model.load_resources(self.resources.as_deref(), &mut ModelLog { host: &self.log })?;
        self.model = model;
        self.state = State::Instantiated;
        self.clock = Clock::new(0.0);
        self.start_time = 0.0;
        self.stop_time = None;
        self.last_successful_time = 0.0;
        self.terminated = false;
        self.string_buffer.clear();
        Ok(())
    }

    pub fn snapshot(&self) -> Snapshot<M> {
        Snapshot {
            model: self.model.clone(),
            state: self.state,
            clock: self.clock,
            start_time: self.start_time,
            stop_time: self.stop_time,
            last_successful_time: self.last_successful_time,
            terminated: self.terminated,
        }
    }

    pub fn restore(&mut self, s: &Snapshot<M>) {
        self.model = s.model.clone();
        self.state = s.state;
        self.clock = s.clock;
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.last_successful_time = s.last_successful_time;
        self.terminated = s.terminated;
    }

    pub fn error(&self, message: &str) {
        self.log.log(FMI2_ERROR, LOG_STATUS_ERROR, message);
    }
    pub fn warning(&self, message: &str) {
        self.log.log(FMI2_WARNING, LOG_STATUS_WARNING, message);
    }

    /// Why the variable in `row` may not be set now.
    #[cold]
    pub fn not_settable_message(&self, function: &str, row: usize) -> String {
        let v = &self.vars[row];
        format!(
            "{function}: variable '{}' ({:?} {:?}) may not be set in state {}",
            v.name,
            v.causality,
            v.variability,
            self.state.name()
        )
    }

    /// Reads a C string into an owned `String`.
    ///
    /// # Safety
    /// `s` is NULL or points to a NUL-terminated string.
    pub unsafe fn c_str(s: fmi2String) -> Option<String> {
        if s.is_null() {
            return None;
        }
        // SAFETY: the caller passes a NUL-terminated string per the FMI standard.
        Some(unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned())
    }
}
