//! Crafted FMU states: seeds for the state-deserialization fuzz target and their check.

use super::runner::{Runner, H_BYSTANDER};
use super::session::status_name;
use super::Finding;
use crate::{LogSink, ERROR, OK};
use std::ffi::{c_char, c_void};
use std::ptr::null_mut;

impl Runner {
    /// Serialized FMU states of this FMU taken in several machine states (instantiated,
    /// initialization mode, stepComplete after steps, terminated, error): seeds for the
    /// state-deserialization fuzz target.
    pub fn state_blobs(&self) -> Vec<(String, Vec<u8>)> {
        let f = &self.fmu;
        let mut out = Vec::new();
        for (name, steps, end) in [
            ("instantiated", None, None),
            ("init", Some(0), None),
            ("stepcomplete", Some(25), None),
            ("terminated", Some(5), Some(true)),
            ("error", Some(5), Some(false)),
        ] {
            let sink = LogSink::default();
            let c = f.instantiate("seed", &sink);
            if let Some(p) = self.profiles.first() {
                assert_eq!(self.apply_profile(c, p), OK);
            }
            if let Some(n) = steps {
                unsafe {
                    assert_eq!((f.fmi.fmi2SetupExperiment)(c, 0, 0.0, 0.0, 0, 0.0), OK);
                    assert_eq!((f.fmi.fmi2EnterInitializationMode)(c), OK);
                    if n > 0 {
                        assert_eq!((f.fmi.fmi2ExitInitializationMode)(c), OK);
                        for k in 0..n {
                            assert_eq!(f.do_step(c, k as f64 * 1e-3, 1e-3), OK);
                        }
                    }
                    match end {
                        Some(true) => assert_eq!((f.fmi.fmi2Terminate)(c), OK),
                        Some(false) => assert_eq!((f.fmi.fmi2EnterInitializationMode)(c), ERROR),
                        None => {}
                    }
                }
            }
            let mut st: *mut c_void = null_mut();
            assert_eq!(unsafe { (f.fmi.fmi2GetFMUstate)(c, &mut st) }, OK);
            out.push((name.to_string(), f.serialize_state(c, st)));
            unsafe { (f.fmi.fmi2FreeFMUstate)(c, &mut st) };
            f.free(c);
        }
        out
    }

    /// Feeds `bytes` to fmi2DeSerializeFMUstate of a fresh instance. The oracle: a refusal
    /// is fmi2Error with no state handed out; an accepted state can be set or refused;
    /// once set, the instance is in a state of the table (fmi2CancelStep refused), and
    /// fmi2Reset brings it back to a fresh instance whose run is bit-identical to the
    /// bystander's reference.
    pub fn restore_crafted(&self, bytes: &[u8]) -> Vec<Finding> {
        let f = &self.fmu;
        let fmi = &f.fmi;
        let mut findings = Vec::new();
        let mut find = |call: &str, what: String| {
            findings.push(Finding {
                at: 0,
                call: call.into(),
                what,
            })
        };
        let sink = Box::<LogSink>::default();
        let c = f.instantiate("crafted", &sink);
        assert!(!c.is_null());
        let mut st: *mut c_void = null_mut();
        let s = unsafe {
            (fmi.fmi2DeSerializeFMUstate)(c, bytes.as_ptr() as *const c_char, bytes.len(), &mut st)
        };
        if s != OK {
            if s != ERROR {
                find(
                    "fmi2DeSerializeFMUstate",
                    format!("refused with {}", status_name(s)),
                );
            }
            if !st.is_null() {
                find(
                    "fmi2DeSerializeFMUstate",
                    "refused but handed out a state".into(),
                );
            }
        } else if st.is_null() {
            find("fmi2DeSerializeFMUstate", "fmi2OK with a NULL state".into());
        } else {
            let s = unsafe { (fmi.fmi2SetFMUstate)(c, st) };
            if s == OK {
                let s = unsafe { (fmi.fmi2CancelStep)(c) };
                if s != ERROR {
                    find(
                        "fmi2CancelStep after a crafted state",
                        format!(
                            "answered {} (no synchronous FMU is ever in stepInProgress)",
                            status_name(s)
                        ),
                    );
                }
            } else if s != ERROR {
                find(
                    "fmi2SetFMUstate",
                    format!("crafted state answered {}", status_name(s)),
                );
            }
            let s = unsafe { (fmi.fmi2FreeFMUstate)(c, &mut st) };
            if s != OK && s != ERROR {
                find("fmi2FreeFMUstate", status_name(s));
            }
        }
        let s = unsafe { (fmi.fmi2Reset)(c) };
        if s != OK {
            find(
                "fmi2Reset after a crafted state",
                format!("answered {}: the instance is stuck", status_name(s)),
            );
        } else {
            // After the reset the instance must be indistinguishable from a fresh one.
            let mut ok = self
                .profiles
                .first()
                .map(|p| self.apply_profile(c, p))
                .unwrap_or(OK)
                == OK;
            ok &= f.initialize(c, None) == OK;
            for k in 0..self.reference.len().min(20) {
                if !ok {
                    break;
                }
                ok &= f.do_step(c, k as f64 * H_BYSTANDER, H_BYSTANDER) == OK;
                let (sg, v) = f.get_real(c, &self.watch);
                let bits: Vec<u64> = v.iter().map(|x| x.to_bits()).collect();
                if sg != OK || bits != self.reference[k] {
                    find(
                        "run after fmi2Reset",
                        format!("step {k} differs from a fresh instance"),
                    );
                    break;
                }
            }
            if !ok {
                find("run after fmi2Reset", format!("refused: {:?}", sink.take()));
            }
        }
        f.free(c);
        findings
    }
}
