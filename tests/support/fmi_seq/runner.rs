//! The runner: a packaged FMU prepared for sequences, and the oracle's findings.

use super::session::Session;
use super::watchdog;
use super::{variables, Op, Ty, Var, VarPick};
use crate::{Component, Fmu, LogSink, Status, Vr, OK};
use std::ffi::{c_int, CString};

/// One violation of the oracle.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    /// Index of the call in the sequence.
    pub at: usize,
    pub call: String,
    pub what: String,
}

/// A packaged FMU prepared for sequences: its library, variables, and the bystander's
/// reference trajectory.
pub struct Runner {
    pub fmu: Fmu,
    pub vars: Vec<Var>,
    /// Variables excluded from fuzzed setters (a test FMU's deliberate panic switch).
    pub excluded: Vec<String>,
    /// Outputs (Real) the bystander compares.
    pub watch: Vec<Vr>,
    /// Start values set right after a valid fmi2Instantiate (the bystander uses the
    /// first): keeps sequences cheap where a model's defaults are expensive to initialize.
    pub profiles: Vec<Vec<(String, String)>>,
    pub(super) reference: Vec<Vec<u64>>,
}

pub(super) const MAX_STATES: usize = 4;
pub(super) const H_BYSTANDER: f64 = 1e-3;

impl Runner {
    /// Opens `target/fmu/<id>.fmu`; `excluded` names variables the sequences never set;
    /// `profiles` start values by variable name (see the field).
    pub fn new(id: &str, excluded: &[&str], profiles: &[&[(&str, &str)]]) -> Runner {
        Runner::with_fmu(Fmu::open(id), excluded, profiles)
    }

    /// As `new`, on an opened FMU (e.g. one whose model is linked in process).
    pub fn with_fmu(fmu: Fmu, excluded: &[&str], profiles: &[&[(&str, &str)]]) -> Runner {
        let vars = variables(&fmu.xml);
        let watch: Vec<Vr> = vars
            .iter()
            .filter(|v| v.ty == Ty::Real && v.causality == "output")
            .map(|v| v.vr)
            .collect();
        let mut r = Runner {
            fmu,
            vars,
            excluded: excluded.iter().map(|s| s.to_string()).collect(),
            watch,
            profiles: profiles
                .iter()
                .map(|p| {
                    p.iter()
                        .map(|(k, v)| (k.to_string(), v.to_string()))
                        .collect()
                })
                .collect(),
            reference: Vec::new(),
        };
        r.reference = r.solo_run(MAX_BYSTANDER_STEPS);
        r
    }

    /// An initialized instance with profile 0, ready to step.
    pub fn ready(&self, name: &str, sink: &LogSink) -> Component {
        let c = self.fmu.instantiate(name, sink);
        assert!(
            !c.is_null(),
            "{}: instantiate: {:?}",
            self.fmu.id,
            sink.take()
        );
        if let Some(p) = self.profiles.first() {
            assert_eq!(
                self.apply_profile(c, p),
                OK,
                "{}: profile: {:?}",
                self.fmu.id,
                sink.take()
            );
        }
        assert_eq!(
            self.fmu.initialize(c, None),
            OK,
            "{}: {:?}",
            self.fmu.id,
            sink.take()
        );
        c
    }

    /// Sets the start values of a profile; the first status that is not fmi2OK, or OK.
    pub fn apply_profile(&self, c: Component, p: &[(String, String)]) -> Status {
        for (name, value) in p {
            let var = self
                .vars
                .iter()
                .find(|v| &v.name == name)
                .unwrap_or_else(|| panic!("{}: no variable {name}", self.fmu.id));
            let f = &self.fmu.fmi;
            let s = unsafe {
                match var.ty {
                    Ty::Real => (f.fmi2SetReal)(c, &var.vr, 1, &value.parse::<f64>().unwrap()),
                    Ty::Integer => {
                        (f.fmi2SetInteger)(c, &var.vr, 1, &value.parse::<c_int>().unwrap())
                    }
                    Ty::Boolean => (f.fmi2SetBoolean)(c, &var.vr, 1, &((value == "true") as c_int)),
                    Ty::String => {
                        let v = CString::new(value.as_str()).unwrap();
                        (f.fmi2SetString)(c, &var.vr, 1, &v.as_ptr())
                    }
                }
            };
            if s != OK {
                return s;
            }
        }
        OK
    }

    pub(super) fn solo_run(&self, n: usize) -> Vec<Vec<u64>> {
        let sink = LogSink::default();
        let c = self.ready("solo", &sink);
        let out = (0..n)
            .map(|k| {
                assert_eq!(
                    self.fmu.do_step(c, k as f64 * H_BYSTANDER, H_BYSTANDER),
                    OK,
                    "{}: solo step {k}: {:?}",
                    self.fmu.id,
                    sink.take()
                );
                let (s, v) = self.fmu.get_real(c, &self.watch);
                assert_eq!(s, OK);
                v.iter().map(|x| x.to_bits()).collect()
            })
            .collect();
        self.fmu.free(c);
        out
    }

    pub(super) fn of_type(&self, ty: Ty) -> Vec<&Var> {
        self.vars
            .iter()
            .filter(|v| v.ty == ty && !self.excluded.contains(&v.name))
            .collect()
    }

    /// The variable a pick names, or None with an unknown value reference.
    pub(super) fn pick(&self, ty: Ty, p: VarPick) -> (Vr, Option<Var>) {
        let list = self.of_type(ty);
        if (p.0 as usize) < 240 && !list.is_empty() {
            let v = list[p.0 as usize % list.len()];
            (v.vr, Some(v.clone()))
        } else {
            // Value references the FMU does not have (beyond every declared one).
            let max = self.vars.iter().map(|v| v.vr).max().unwrap_or(0);
            let vr = if p.0 & 1 == 0 {
                Vr::MAX
            } else {
                max + 1 + p.0 as Vr
            };
            (vr, None)
        }
    }

    /// Runs `ops`; returns every finding (empty: the FMU passed).
    pub fn run(&self, ops: &[Op]) -> Vec<Finding> {
        self.run_traced(ops, &mut Vec::new())
    }

    /// As `run`, and appends one code per judged call to `trace` (a hash of the function,
    /// the state before and the status): a fuzzer's feedback on which transitions a
    /// sequence reached, since the FMU library itself is not instrumented.
    pub fn run_traced(&self, ops: &[Op], trace: &mut Vec<u32>) -> Vec<Finding> {
        watchdog::arm_sequence(&self.fmu.id, ops);
        let mut s = Session::new(self);
        s.trace = std::mem::take(trace);
        for (i, op) in ops.iter().enumerate() {
            s.at = i;
            s.apply(op);
            s.step_bystander();
            if s.findings.len() > 20 {
                break;
            }
        }
        *trace = std::mem::take(&mut s.trace);
        s.finish()
    }
}

/// Start profiles of the plant: its default road (class B, 200 harmonics, 5 mm knots)
/// takes about 0.3 s to initialize, so sequences use a flat road or a coarse class-B
/// road; every road parameter can still be set to anything by the sequence itself.
pub const PLANT_PROFILES: &[&[(&str, &str)]] = &[
    &[("road_class", "flat")],
    &[("N_road", "4"), ("road_knot_spacing", "0.05")],
    &[("road_class", "flat"), ("v", "100")],
];

/// Bystander steps per sequence at most (one per call).
pub const MAX_BYSTANDER_STEPS: usize = 256;
