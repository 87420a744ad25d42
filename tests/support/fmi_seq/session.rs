//! One sequence run: the instance under test, the state model, the bystander.

use super::ops::{FACTORS, REALS, STRINGS};
use super::runner::{Runner, H_BYSTANDER, MAX_STATES};
use super::watchdog;
use super::{legal, Cp, Finding, Function, InstArgs, RealV, St, StrV, Ty, Var, VarPick};
use crate::{callbacks, Component, LogSink, Status, Vr, DISCARD, ERROR, FATAL, OK, WARNING};
use std::ffi::{c_char, c_int, c_void, CString};
use std::ptr::{null, null_mut};

pub(super) struct Session<'r> {
    pub(super) r: &'r Runner,
    /// The instance under test and its logger sink (boxed: its address is the
    /// componentEnvironment the FMU holds).
    pub(super) a: Option<(Component, Box<LogSink>)>,
    pub(super) st: St,
    /// Communication point the FMU is at (master side) and the declared stop time.
    pub(super) t: f64,
    pub(super) stop: Option<f64>,
    pub(super) states: [Option<(*mut c_void, St, f64)>; MAX_STATES],
    pub(super) bytes: [Option<(Vec<u8>, St, f64)>; MAX_STATES],
    /// The state in this slot came from damaged bytes the FMU accepted: the instance state
    /// it restores is the one inside those bytes, which the model cannot know.
    pub(super) crafted: [bool; MAX_STATES],
    pub(super) bystander: Component,
    pub(super) by_sink: Box<LogSink>,
    pub(super) by_k: usize,
    pub(super) findings: Vec<Finding>,
    pub(super) at: usize,
    pub(super) trace: Vec<u32>,
}

pub(super) fn status_name(s: Status) -> String {
    match s {
        OK => "fmi2OK".into(),
        WARNING => "fmi2Warning".into(),
        DISCARD => "fmi2Discard".into(),
        ERROR => "fmi2Error".into(),
        FATAL => "fmi2Fatal".into(),
        5 => "fmi2Pending".into(),
        x => format!("status {x}"),
    }
}

impl<'r> Session<'r> {
    pub(super) fn new(r: &'r Runner) -> Session<'r> {
        let by_sink = Box::<LogSink>::default();
        let bystander = r.ready("bystander", &by_sink);
        Session {
            r,
            a: None,
            st: St::Instantiated,
            t: 0.0,
            stop: None,
            states: [None; MAX_STATES],
            bytes: Default::default(),
            crafted: [false; MAX_STATES],
            bystander,
            by_sink,
            by_k: 0,
            findings: Vec::new(),
            at: 0,
            trace: Vec::new(),
        }
    }

    pub(super) fn find(&mut self, call: &str, what: String) {
        self.findings.push(Finding {
            at: self.at,
            call: call.to_string(),
            what,
        });
    }

    pub(super) fn fmi(&self) -> &'r crate::Fmi2 {
        &self.r.fmu.fmi
    }

    pub(super) fn c(&self) -> Component {
        self.a.as_ref().map(|a| a.0).unwrap_or(null_mut())
    }

    /// Checks a status against the model and moves the model on. `legal`: the call is
    /// legal here with valid arguments; `next`: the state after fmi2OK/fmi2Warning.
    pub(super) fn judge(&mut self, call: &str, legal: bool, status: Status, next: St) {
        let mut h: u32 = 0x811c_9dc5;
        for b in call
            .bytes()
            .chain([self.st as u8, status as u8, legal as u8])
        {
            h = (h ^ b as u32).wrapping_mul(0x0100_0193);
        }
        self.trace.push(h);
        if self.a.is_none() {
            // NULL instance: any call must refuse.
            if status != ERROR {
                self.find(
                    call,
                    format!("NULL instance answered {}", status_name(status)),
                );
            }
            return;
        }
        if !legal {
            if status != ERROR {
                self.find(
                    call,
                    format!(
                        "illegal call in state {:?} answered {} (must be fmi2Error)",
                        self.st,
                        status_name(status)
                    ),
                );
            }
            if self.st != St::Fatal {
                self.st = St::Error;
            }
            return;
        }
        match status {
            OK | WARNING => self.st = next,
            ERROR => self.st = St::Error,
            DISCARD if call == "fmi2DoStep" => self.st = St::StepFailed,
            FATAL => {
                self.find(
                    call,
                    "fmi2Fatal (a caught panic or broken invariant)".into(),
                );
                self.st = St::Fatal;
            }
            other => {
                self.find(call, format!("unexpected {}", status_name(other)));
                self.st = St::Error;
            }
        }
    }

    pub(super) fn legal_now(&self, f: Function) -> bool {
        legal(f, self.st)
    }

    pub(super) fn instantiate(&mut self, args: InstArgs) {
        self.free_instance();
        let f = &self.r.fmu;
        let sink = Box::<LogSink>::default();
        let mut cb = callbacks(&sink);
        if args == InstArgs::NullLogger {
            cb.logger = null();
        }
        let name = CString::new(if args == InstArgs::EmptyName { "" } else { "a" }).unwrap();
        let guid = CString::new(if args == InstArgs::WrongGuid {
            "{00000000-0000-0000-0000-000000000000}".to_string()
        } else {
            f.guid.clone()
        })
        .unwrap();
        let res = CString::new(if args == InstArgs::BadResourceUri {
            "http://example.com/nothing".to_string()
        } else {
            f.resource_uri()
        })
        .unwrap();
        let c = unsafe {
            (f.fmi.fmi2Instantiate)(
                if args == InstArgs::NullName {
                    null()
                } else {
                    name.as_ptr()
                },
                if args == InstArgs::ModelExchange {
                    0
                } else {
                    crate::CO_SIMULATION
                },
                if args == InstArgs::NullGuid {
                    null()
                } else {
                    guid.as_ptr()
                },
                res.as_ptr(),
                if args == InstArgs::NullCallbacks {
                    null()
                } else {
                    &*cb
                },
                0,
                1,
            )
        };
        drop(cb);
        let expect_ok = matches!(args, InstArgs::Good(_));
        if c.is_null() {
            if expect_ok {
                self.find(
                    "fmi2Instantiate",
                    format!("valid arguments refused: {:?}", sink.take()),
                );
            }
            return;
        }
        if !expect_ok {
            self.find("fmi2Instantiate", format!("{args:?} accepted"));
        }
        if let InstArgs::Good(i) = args {
            if !self.r.profiles.is_empty() {
                let p = &self.r.profiles[i as usize % self.r.profiles.len()];
                let s = self.r.apply_profile(c, p);
                if s != OK {
                    self.find(
                        "profile",
                        format!("{p:?}: {}: {:?}", status_name(s), sink.take()),
                    );
                }
            }
        }
        self.a = Some((c, sink));
        self.st = St::Instantiated;
        self.t = 0.0;
        self.stop = None;
    }

    pub(super) fn free_instance(&mut self) {
        for i in 0..MAX_STATES {
            self.free_state(i);
        }
        if let Some((c, sink)) = self.a.take() {
            unsafe { (self.fmi().fmi2FreeInstance)(c) };
            drop(sink);
        }
        self.st = St::Instantiated;
    }

    pub(super) fn free_state(&mut self, slot: usize) {
        self.crafted[slot] = false;
        if let Some((mut p, _, _)) = self.states[slot].take() {
            let c = self.c();
            if c.is_null() {
                return;
            }
            let s = unsafe { (self.fmi().fmi2FreeFMUstate)(c, &mut p) };
            let l = self.legal_now(Function::FmuState);
            if s == OK && !p.is_null() {
                self.find(
                    "fmi2FreeFMUstate",
                    "did not set the state pointer to NULL".into(),
                );
            }
            self.judge("fmi2FreeFMUstate", l, s, self.st);
        }
    }

    pub(super) fn resolve(
        &self,
        ty: Ty,
        picks: impl Iterator<Item = VarPick>,
    ) -> (Vec<Vr>, Vec<Option<Var>>) {
        picks.map(|p| self.r.pick(ty, p)).unzip()
    }

    /// Legal to set all of these variables now (all known and settable in this state).
    pub(super) fn settable(&self, vars: &[Option<Var>]) -> bool {
        self.legal_now(Function::Set)
            && vars
                .iter()
                .all(|v| v.as_ref().is_some_and(|v| v.settable(self.st)))
    }

    pub(super) fn real_value(&self, v: RealV, var: Option<&Var>) -> f64 {
        match v {
            RealV::Table(i) => REALS[i as usize % REALS.len()],
            RealV::Raw(x) => x,
            RealV::StartTimes(i) => {
                let start = var
                    .and_then(|v| v.start.as_ref())
                    .and_then(|s| s.parse::<f64>().ok())
                    .unwrap_or(1.0);
                start * FACTORS[i as usize % FACTORS.len()]
            }
        }
    }

    pub(super) fn string_value(&self, v: StrV) -> Option<CString> {
        match v {
            StrV::Start(i) => {
                let starts: Vec<&String> = self
                    .r
                    .vars
                    .iter()
                    .filter(|v| v.ty == Ty::String)
                    .filter_map(|v| v.start.as_ref())
                    .collect();
                let s = if starts.is_empty() {
                    "x".to_string()
                } else {
                    starts[i as usize % starts.len()].clone()
                };
                Some(CString::new(s).unwrap())
            }
            StrV::Table(i) => Some(CString::new(STRINGS[i as usize % STRINGS.len()]).unwrap()),
            StrV::Long => Some(CString::new("B".repeat(100_000)).unwrap()),
            StrV::Null => None,
        }
    }

    pub(super) fn get(&mut self, ty: Ty, picks: &[VarPick]) {
        let fmi = self.fmi();
        let c = self.c();
        let (vrs, vars) = self.resolve(ty, picks.iter().copied());
        let n = vrs.len();
        let s = unsafe {
            match ty {
                Ty::Real => {
                    let mut out = vec![0.0f64; n];
                    (fmi.fmi2GetReal)(c, vrs.as_ptr(), n, out.as_mut_ptr())
                }
                Ty::Integer => {
                    let mut out = vec![0 as c_int; n];
                    (fmi.fmi2GetInteger)(c, vrs.as_ptr(), n, out.as_mut_ptr())
                }
                Ty::Boolean => {
                    let mut out = vec![0 as c_int; n];
                    (fmi.fmi2GetBoolean)(c, vrs.as_ptr(), n, out.as_mut_ptr())
                }
                Ty::String => {
                    let mut out = vec![null::<c_char>(); n];
                    let s = (fmi.fmi2GetString)(c, vrs.as_ptr(), n, out.as_mut_ptr());
                    if s == OK {
                        for p in out {
                            if p.is_null() {
                                self.find("fmi2GetString", "fmi2OK with a NULL string".into());
                            } else {
                                // Reading the string is what a host does next.
                                let _ = std::ffi::CStr::from_ptr(p).to_bytes().len();
                            }
                        }
                    }
                    s
                }
            }
        };
        let l = self.legal_now(Function::Get) && vars.iter().all(|v| v.is_some());
        let name = format!("fmi2Get{ty:?}");
        self.judge(&name, l, s, self.st);
    }

    pub(super) fn do_step(&mut self, cp: Cp, h: f64, no_set_prior: bool) {
        let fmi = self.fmi();
        let c = self.c();
        let t = match cp {
            Cp::Now => self.t,
            Cp::NowRounded => self.t * (1.0 + 1e-15) + 1e-16,
            Cp::Zero => 0.0,
            Cp::Ahead => self.t + 1.0,
            Cp::Raw(x) => x,
        };
        // CPU time, not wall time: a campaign at `nice -n 19` on a loaded machine waits
        // seconds for a core (a refused h = inf "took 2.4 s" of wall time that way).
        let started = crate::thread_cpu_time();
        let guard = watchdog::Call::start(self.at, t, h);
        let s = unsafe { (fmi.fmi2DoStep)(c, t, h, (!no_set_prior) as c_int) };
        drop(guard);
        let took = crate::thread_cpu_time().saturating_sub(started);
        // Arguments the FMU must refuse: a step size that is not positive and finite, a
        // communication point far from its time (rounding is tolerated), a step past the
        // declared stop time.
        // The scale includes h: the layer's tolerance is relative to the step size, so
        // with a huge h a far communication point passes (noted in issue 16's report).
        let far = |a: f64, b: f64| {
            let d = (a - b).abs();
            d.is_nan() || d > 1e-6 * a.abs().max(b.abs()).max(h.abs()).max(1.0)
        };
        let past_stop = self
            .stop
            .is_some_and(|stop| self.t + h > stop + 1e-9 * stop.abs().max(1.0));
        let bad_arg = !(h > 0.0 && h.is_finite()) || far(t, self.t) || past_stop;
        let l = self.legal_now(Function::DoStep) && !bad_arg;
        // Only a long ordinary step may take long; a refused one answers at once.
        if took.as_secs_f64() > 1.0 && !(l && h <= 20.0) {
            self.find(
                "fmi2DoStep",
                format!(
                    "t = {t:e}, h = {h:e}: took {:.1} s of CPU (more than 1 s)",
                    took.as_secs_f64()
                ),
            );
        }
        if l && (s == OK || s == WARNING) {
            self.t = t + h;
        }
        self.judge("fmi2DoStep", l, s, St::StepComplete);
    }

    pub(super) fn status(&mut self, ty: u8, kind: c_int) {
        let fmi = self.fmi();
        let c = self.c();
        let mut r = 0.0f64;
        let mut i: c_int = 0;
        let mut p: *const c_char = null();
        let (name, s) = unsafe {
            match ty {
                0 => ("fmi2GetStatus", (fmi.fmi2GetStatus)(c, kind, &mut i)),
                1 => (
                    "fmi2GetRealStatus",
                    (fmi.fmi2GetRealStatus)(c, kind, &mut r),
                ),
                2 => (
                    "fmi2GetIntegerStatus",
                    (fmi.fmi2GetIntegerStatus)(c, kind, &mut i),
                ),
                3 => (
                    "fmi2GetBooleanStatus",
                    (fmi.fmi2GetBooleanStatus)(c, kind, &mut i),
                ),
                _ => (
                    "fmi2GetStringStatus",
                    (fmi.fmi2GetStringStatus)(c, kind, &mut p),
                ),
            }
        };
        // fmi2StatusKind: 0 doStepStatus, 1 pendingStatus, 2 lastSuccessfulTime, 3 terminated;
        // anything else is an invalid argument. Which kind each getter provides is the
        // FMU's choice (unprovided ones answer fmi2Discard or fmi2Error), so only the
        // state and the kind's range are judged.
        let state_ok = self.legal_now(Function::GetStatus);
        if state_ok && s == DISCARD {
            return; // "not provided": no state change
        }
        if state_ok && !(0..=3).contains(&kind) && self.a.is_some() {
            // An invalid kind: fmi2Error (or fmi2Discard above), never a value.
            if s == OK || s == WARNING {
                self.find(
                    name,
                    format!("invalid fmi2StatusKind {kind} answered {}", status_name(s)),
                );
            }
            self.judge(name, true, s, self.st);
            return;
        }
        self.judge(name, state_ok, s, self.st);
    }

    /// Deserializes `b` into state slot `into`; on success sets it as the instance's state.
    pub(super) fn deserialize_into(&mut self, b: &[u8], into: usize, st: St, t: f64) -> Status {
        let fmi = self.fmi();
        let c = self.c();
        self.free_state(into);
        let mut p: *mut c_void = null_mut();
        let s = unsafe {
            (fmi.fmi2DeSerializeFMUstate)(c, b.as_ptr() as *const c_char, b.len(), &mut p)
        };
        let l = self.legal_now(Function::FmuState);
        if s != OK && !p.is_null() {
            self.find(
                "fmi2DeSerializeFMUstate",
                format!("{} but handed out a state", status_name(s)),
            );
        }
        // A damaged buffer may be refused (fmi2Error), which the model follows.
        self.judge("fmi2DeSerializeFMUstate", l, s, self.st);
        if s == OK && !p.is_null() && self.a.is_some() {
            self.states[into] = Some((p, st, t));
        }
        s
    }

    /// After a damaged state was accepted and restored, the instance must be in a state
    /// of the table: fmi2CancelStep (legal only in stepInProgress) refused, fmi2Reset OK.
    pub(super) fn probe_after_crafted_state(&mut self, slot: usize) {
        let Some((p, _, _)) = self.states[slot] else {
            return;
        };
        let fmi = self.fmi();
        let c = self.c();
        let s = unsafe { (fmi.fmi2SetFMUstate)(c, p) };
        if s != OK {
            self.judge("fmi2SetFMUstate (crafted)", true, s, self.st);
            return;
        }
        let s = unsafe { (fmi.fmi2CancelStep)(c) };
        if s != ERROR {
            self.find(
                "fmi2CancelStep after a crafted state",
                format!(
                    "answered {} (no synchronous FMU is ever in stepInProgress)",
                    status_name(s)
                ),
            );
        }
        self.reset_to_known_state("fmi2Reset after a crafted state");
    }

    /// fmi2Reset, which must work from any state a restored state can hold; the model is
    /// then Instantiated at t = 0 (or records that the instance is stuck).
    pub(super) fn reset_to_known_state(&mut self, call: &str) {
        let s = unsafe { (self.fmi().fmi2Reset)(self.c()) };
        if s != OK {
            self.find(
                call,
                format!("answered {}: the instance is stuck", status_name(s)),
            );
            self.st = if s == FATAL { St::Fatal } else { St::Error };
        } else {
            self.st = St::Instantiated;
            self.t = 0.0;
            self.stop = None;
        }
    }

    pub(super) fn step_bystander(&mut self) {
        if self.by_k >= self.r.reference.len() {
            return;
        }
        let f = &self.r.fmu;
        let k = self.by_k;
        let s = f.do_step(self.bystander, k as f64 * H_BYSTANDER, H_BYSTANDER);
        let (sg, v) = f.get_real(self.bystander, &self.r.watch);
        self.by_k += 1;
        if s != OK || sg != OK {
            let lines = self.by_sink.take();
            self.find(
                "bystander",
                format!(
                    "step {k}: {} / {}: {lines:?}",
                    status_name(s),
                    status_name(sg)
                ),
            );
            self.by_k = usize::MAX;
            return;
        }
        let bits: Vec<u64> = v.iter().map(|x| x.to_bits()).collect();
        if bits != self.r.reference[k] {
            self.find(
                "bystander",
                format!("step {k}: outputs differ from a solo run"),
            );
            self.by_k = usize::MAX;
        }
    }

    pub(super) fn check_log(&mut self) {
        let bad = self
            .a
            .as_ref()
            .map(|(_, sink)| sink.take())
            .unwrap_or_default()
            .into_iter()
            .find(|l| !l.format_was_percent_s);
        if let Some(l) = bad {
            self.find("logger", format!("format is not \"%s\": {:?}", l.message));
        }
    }

    pub(super) fn finish(mut self) -> Vec<Finding> {
        self.free_instance();
        let f = &self.r.fmu;
        f.free(self.bystander);
        self.findings
    }
}
