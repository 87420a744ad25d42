//! One call of a sequence, judged against the state model.

use super::session::{status_name, Session};
use super::{Cp, Function, Op, St, Ty, VarPick};
use crate::{OK, WARNING};
use std::ffi::{c_char, c_int, c_void, CString};
use std::ptr::{null, null_mut};

impl Session<'_> {
    pub(super) fn apply(&mut self, op: &Op) {
        let fmi = self.fmi();
        let c = self.c();
        match op {
            Op::Instantiate(args) => self.instantiate(*args),
            Op::Free => {
                self.free_instance();
            }
            Op::SetupExperiment {
                tolerance,
                start,
                stop,
            } => {
                let s = unsafe {
                    (fmi.fmi2SetupExperiment)(
                        c,
                        tolerance.is_some() as c_int,
                        tolerance.unwrap_or(0.0),
                        *start,
                        stop.is_some() as c_int,
                        stop.unwrap_or(0.0),
                    )
                };
                let legal = self.legal_now(Function::SetupExperiment);
                if legal && (s == OK || s == WARNING) {
                    self.t = *start;
                    self.stop = *stop;
                }
                self.judge("fmi2SetupExperiment", legal, s, St::Instantiated);
            }
            // The calls of the instance alone: the call, its function, the state it leads to.
            Op::EnterInit | Op::ExitInit | Op::Terminate => {
                let (call, f, name, next) = match op {
                    Op::EnterInit => (
                        fmi.fmi2EnterInitializationMode,
                        Function::EnterInitializationMode,
                        "fmi2EnterInitializationMode",
                        St::Init,
                    ),
                    Op::ExitInit => (
                        fmi.fmi2ExitInitializationMode,
                        Function::ExitInitializationMode,
                        "fmi2ExitInitializationMode",
                        St::StepComplete,
                    ),
                    _ => (
                        fmi.fmi2Terminate,
                        Function::Terminate,
                        "fmi2Terminate",
                        St::Terminated,
                    ),
                };
                let s = unsafe { call(c) };
                let l = self.legal_now(f);
                self.judge(name, l, s, next);
            }
            Op::Ready => {
                self.apply(&Op::SetupExperiment {
                    tolerance: None,
                    start: 0.0,
                    stop: None,
                });
                self.apply(&Op::EnterInit);
                self.apply(&Op::ExitInit);
            }
            Op::Reset => {
                let s = unsafe { (fmi.fmi2Reset)(c) };
                let l = self.legal_now(Function::Reset);
                if self.a.is_some() && l && s != OK {
                    self.find(
                        "fmi2Reset",
                        format!("refused in state {:?}: {}", self.st, status_name(s)),
                    );
                }
                if l && s == OK {
                    self.t = 0.0;
                    self.stop = None;
                }
                self.judge("fmi2Reset", l, s, St::Instantiated);
            }
            Op::SetReal(list) => {
                let (vrs, ok_vars) = self.resolve(Ty::Real, list.iter().map(|x| x.0));
                let values: Vec<f64> = list
                    .iter()
                    .zip(&ok_vars)
                    .map(|((_, v), var)| self.real_value(*v, var.as_ref()))
                    .collect();
                let s = unsafe { (fmi.fmi2SetReal)(c, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
                let l = self.settable(&ok_vars);
                self.judge("fmi2SetReal", l, s, self.st);
            }
            Op::SetInteger(list) | Op::SetBoolean(list) => {
                let (ty, call, set) = match op {
                    Op::SetInteger(_) => (Ty::Integer, "fmi2SetInteger", fmi.fmi2SetInteger),
                    _ => (Ty::Boolean, "fmi2SetBoolean", fmi.fmi2SetBoolean),
                };
                let (vrs, ok_vars) = self.resolve(ty, list.iter().map(|x| x.0));
                let values: Vec<c_int> = list.iter().map(|x| x.1).collect();
                let s = unsafe { set(c, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
                let l = self.settable(&ok_vars);
                self.judge(call, l, s, self.st);
            }
            Op::SetString(list) => {
                let (vrs, ok_vars) = self.resolve(Ty::String, list.iter().map(|x| x.0));
                let owned: Vec<Option<CString>> =
                    list.iter().map(|(_, v)| self.string_value(*v)).collect();
                let ptrs: Vec<*const c_char> = owned
                    .iter()
                    .map(|o| o.as_ref().map(|s| s.as_ptr()).unwrap_or(null()))
                    .collect();
                let s = unsafe { (fmi.fmi2SetString)(c, vrs.as_ptr(), vrs.len(), ptrs.as_ptr()) };
                // A NULL string is not a value: the call must be refused.
                let l = self.settable(&ok_vars) && owned.iter().all(|o| o.is_some());
                self.judge("fmi2SetString", l, s, self.st);
            }
            Op::Get(ty, picks) => self.get(*ty, picks),
            Op::NullArray(ty, setter) => {
                let (vrs, vars) = self.resolve(*ty, [VarPick(0)].into_iter());
                let s = unsafe {
                    match (ty, setter) {
                        (Ty::Real, false) => (fmi.fmi2GetReal)(c, vrs.as_ptr(), 1, null_mut()),
                        (Ty::Real, true) => (fmi.fmi2SetReal)(c, vrs.as_ptr(), 1, null()),
                        (Ty::Integer, false) => {
                            (fmi.fmi2GetInteger)(c, vrs.as_ptr(), 1, null_mut())
                        }
                        (Ty::Integer, true) => (fmi.fmi2SetInteger)(c, vrs.as_ptr(), 1, null()),
                        (Ty::Boolean, false) => {
                            (fmi.fmi2GetBoolean)(c, vrs.as_ptr(), 1, null_mut())
                        }
                        (Ty::Boolean, true) => (fmi.fmi2SetBoolean)(c, vrs.as_ptr(), 1, null()),
                        (Ty::String, false) => (fmi.fmi2GetString)(c, vrs.as_ptr(), 1, null_mut()),
                        (Ty::String, true) => (fmi.fmi2SetString)(c, vrs.as_ptr(), 1, null()),
                    }
                };
                let name = if *setter {
                    "fmi2Set* (NULL values)"
                } else {
                    "fmi2Get* (NULL values)"
                };
                let _ = vars;
                // Valid state or not, a NULL array with n = 1 is refused.
                self.judge(name, false, s, self.st);
            }
            Op::DoStep {
                cp,
                h,
                no_set_prior,
            } => self.do_step(*cp, *h, *no_set_prior),
            Op::Steps(n) => {
                for _ in 0..*n {
                    if self.st != St::StepComplete {
                        break;
                    }
                    self.do_step(Cp::Now, 1e-3, false);
                }
            }
            Op::CancelStep => {
                let s = unsafe { (fmi.fmi2CancelStep)(c) };
                self.judge("fmi2CancelStep", false, s, self.st);
            }
            Op::Status { ty, kind } => self.status(*ty, *kind),
            Op::GetState(slot) => {
                let slot = *slot as usize;
                self.free_state(slot);
                let mut p: *mut c_void = null_mut();
                let s = unsafe { (fmi.fmi2GetFMUstate)(c, &mut p) };
                let l = self.legal_now(Function::FmuState);
                let st_before = self.st;
                self.judge("fmi2GetFMUstate", l, s, self.st);
                if !p.is_null() {
                    if s == OK || s == WARNING {
                        self.states[slot] = Some((p, st_before, self.t));
                    } else {
                        self.find(
                            "fmi2GetFMUstate",
                            format!("{} but handed out a state", status_name(s)),
                        );
                    }
                }
            }
            Op::SetState(slot) => {
                let Some((p, st, t)) = self.states[*slot as usize] else {
                    return;
                };
                let s = unsafe { (fmi.fmi2SetFMUstate)(c, p) };
                let l = self.legal_now(Function::FmuState);
                self.judge("fmi2SetFMUstate", l, s, st);
                if l && (s == OK || s == WARNING) {
                    self.t = t;
                    self.stop = None; // unknown after a restore: not judged
                    if self.crafted[*slot as usize] {
                        // The instance is now in whatever state the damaged bytes held
                        // (a fuzzed finding: the model had assumed the state it was in
                        // when they were read); fmi2Reset must bring it back to a known one.
                        self.reset_to_known_state("fmi2Reset after restoring a crafted state");
                    }
                }
            }
            Op::SetNullState => {
                let s = unsafe { (fmi.fmi2SetFMUstate)(c, null_mut()) };
                self.judge("fmi2SetFMUstate (NULL)", false, s, self.st);
            }
            Op::FreeState(slot) => {
                if self.states[*slot as usize].is_some() {
                    self.free_state(*slot as usize);
                } else {
                    // Freeing a NULL state is a no-op (fmi2OK) in every legal state.
                    let mut p: *mut c_void = null_mut();
                    let s = unsafe { (fmi.fmi2FreeFMUstate)(c, &mut p) };
                    let l = self.legal_now(Function::FmuState);
                    self.judge("fmi2FreeFMUstate (NULL)", l, s, self.st);
                }
            }
            Op::Serialize(slot) => {
                let Some((p, st, t)) = self.states[*slot as usize] else {
                    return;
                };
                let mut n = 0usize;
                let s = unsafe { (fmi.fmi2SerializedFMUstateSize)(c, p, &mut n) };
                let l = self.legal_now(Function::FmuState);
                self.judge("fmi2SerializedFMUstateSize", l, s, self.st);
                if !(l && (s == OK || s == WARNING)) || self.a.is_none() {
                    return;
                }
                if n > 1 << 28 {
                    self.find("fmi2SerializedFMUstateSize", format!("{n} bytes"));
                    return;
                }
                let mut buf = vec![0u8; n];
                let s = unsafe {
                    (fmi.fmi2SerializeFMUstate)(c, p, buf.as_mut_ptr() as *mut c_char, n)
                };
                let l = self.legal_now(Function::FmuState);
                self.judge("fmi2SerializeFMUstate", l, s, self.st);
                if s == OK {
                    self.bytes[*slot as usize] = Some((buf, st, t));
                }
                // Too small a buffer must be refused, not overrun.
                if n > 0 {
                    let mut small = vec![0u8; n - 1];
                    let s = unsafe {
                        (fmi.fmi2SerializeFMUstate)(c, p, small.as_mut_ptr() as *mut c_char, n - 1)
                    };
                    self.judge(
                        "fmi2SerializeFMUstate (buffer too small)",
                        false,
                        s,
                        self.st,
                    );
                }
            }
            Op::Deserialize {
                bytes,
                into,
                edit,
                truncate,
            } => {
                let Some((mut b, st, t)) = self.bytes[*bytes as usize].clone() else {
                    return;
                };
                let pristine = edit.is_none() && truncate.is_none();
                if let Some((at, x)) = edit {
                    if !b.is_empty() {
                        let i = *at as usize % b.len();
                        b[i] ^= x | 1;
                    }
                }
                if let Some(n) = truncate {
                    b.truncate(*n as usize % (b.len() + 1));
                }
                let st_now = self.st;
                let s = self.deserialize_into(
                    &b,
                    *into as usize,
                    if pristine { st } else { st_now },
                    t,
                );
                let _ = s;
                if !pristine && s == OK {
                    self.crafted[*into as usize] = true;
                    // A damaged state was accepted: it must still leave the instance in a
                    // state of the table, which the next calls check. Here: it can be
                    // set, and afterwards fmi2CancelStep is refused and fmi2Reset works.
                    self.probe_after_crafted_state(*into as usize);
                }
            }
            Op::DebugLogging { on, categories } => {
                const CATS: [&str; 7] = [
                    "logEvents",
                    "logStatusWarning",
                    "logStatusDiscard",
                    "logStatusError",
                    "logCalls",
                    "logAll",
                    "noSuchCategory",
                ];
                let owned: Vec<CString> = categories
                    .iter()
                    .map(|i| CString::new(CATS[*i as usize % CATS.len()]).unwrap())
                    .collect();
                let ptrs: Vec<*const c_char> = owned.iter().map(|s| s.as_ptr()).collect();
                let s = unsafe {
                    (fmi.fmi2SetDebugLogging)(c, *on as c_int, ptrs.len(), ptrs.as_ptr())
                };
                let l = self.legal_now(Function::SetDebugLogging);
                // An undeclared category is an argument error.
                let bad = categories
                    .iter()
                    .any(|i| CATS[*i as usize % CATS.len()] == "noSuchCategory");
                if l && !bad {
                    self.judge("fmi2SetDebugLogging", true, s, self.st);
                } else if l && bad {
                    // fmi2Error or (lenient) fmi2Warning/OK: the standard is silent.
                    self.judge("fmi2SetDebugLogging", true, s, self.st);
                } else {
                    self.judge("fmi2SetDebugLogging", false, s, self.st);
                }
            }
            Op::DirectionalDerivative => {
                let s = unsafe {
                    (fmi.fmi2GetDirectionalDerivative)(c, null(), 0, null(), 0, null(), null_mut())
                };
                let l = self.legal_now(Function::GetDirectionalDerivative);
                self.judge("fmi2GetDirectionalDerivative", l, s, self.st);
            }
            Op::SetInputDerivatives => {
                let s = unsafe { (fmi.fmi2SetRealInputDerivatives)(c, null(), 0, null(), null()) };
                let l = self.legal_now(Function::SetRealInputDerivatives);
                self.judge("fmi2SetRealInputDerivatives", l, s, self.st);
            }
            Op::GetOutputDerivatives => {
                let s =
                    unsafe { (fmi.fmi2GetRealOutputDerivatives)(c, null(), 0, null(), null_mut()) };
                let l = self.legal_now(Function::GetRealOutputDerivatives);
                self.judge("fmi2GetRealOutputDerivatives", l, s, self.st);
            }
        }
        self.check_log();
    }
}
