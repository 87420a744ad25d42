//! `MockSlave`: a pure-Rust slave so the master's algorithm is tested without any FMU
//! (after libcosim's `mock_slave`). It also checks the master's call sequence and records
//! every rule it breaks.
//!
//! Variables (value reference, name, type, causality):
//!
//! | vr | name | type | causality | meaning |
//! |---|---|---|---|---|
//! | 0 | `u` | Real | input | the signal in |
//! | 1 | `y` | Real | output | see [`MockModel`] |
//! | 2 | `k` | Real | parameter (fixed) | gain, start 1 |
//! | 3 | `x` | Real | local (initial approx) | integrator state, start 0 |
//! | 4 | `count` | Integer | output | steps done |
//! | 5 | `offset` | Integer | input | added to `y` |
//! | 6 | `enable` | Boolean | input | integrator runs when true, start true |
//! | 7 | `positive` | Boolean | output | `y > 0` |
//! | 8 | `label` | String | parameter (fixed) | start "mock" |
//! | 9 | `label_out` | String | output | copy of `label` |
//! | 10 | `u2` | Real | input | second input, added to `u` |
//!
//! Any Real set at or below [`REFUSED_AT_OR_BELOW`] is refused with fmi2Error; one at or
//! above [`CLAMPED_AT_OR_ABOVE`] is clamped to it with a warning ([`Slave::warnings`]).

use crate::slave::{
    Causality, FailStatus, Initial, Slave, SlaveError, SlaveResult, VarType, Variability,
    VariableInfo,
};
use std::sync::{Arc, Mutex};

/// One mock per FMU of a test scenario, chosen by its `path` ("gain", "integrator", "gain-fail@<t>", "gain-discard@<t>"), with
/// a probe on each.
pub fn scenario_mocks(sc: &crate::LoadedScenario) -> (Vec<Box<dyn Slave>>, Vec<MockProbe>) {
    let mut slaves: Vec<Box<dyn Slave>> = Vec::new();
    let mut probes = Vec::new();
    for f in &sc.scenario.fmus {
        let (kind, fail) = match f.path.split_once('@') {
            Some((k, t)) => (k, Some(t.parse::<f64>().unwrap())),
            None => (f.path.as_str(), None),
        };
        let (model, status) = match kind {
            "gain" => (MockModel::Gain, None),
            "integrator" => (MockModel::Integrator, None),
            "gain-fail" => (MockModel::Gain, Some(FailStatus::Error)),
            "gain-discard" => (MockModel::Gain, Some(FailStatus::Discard)),
            k => panic!("unknown mock {k}"),
        };
        let mut m = MockSlave::new(&f.name, model);
        if let (Some(t), Some(s)) = (fail, status) {
            m = m.fail_at(t, s);
        }
        probes.push(m.probe());
        slaves.push(Box::new(m));
    }
    (slaves, probes)
}

/// What `y` is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MockModel {
    /// Direct feedthrough: `y = k*(u + u2) + offset`, evaluated whenever the inputs change
    /// in initialization mode and at the end of each step (with the inputs held over it).
    Gain,
    /// `x' = k*(u + u2)` (explicit Euler, when `enable`), `y = x + offset`: no feedthrough.
    Integrator,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Instantiated,
    Setup,
    Initialization,
    StepComplete,
    Terminated,
}

/// What the mock saw; shared with the test that built it.
#[derive(Debug, Default)]
pub struct MockRecord {
    /// Every call-sequence rule the master broke, as sentences.
    pub violations: Vec<String>,
    /// `(t, h)` of every `do_step`.
    pub steps: Vec<(f64, f64)>,
    /// Number of getter and setter calls in step mode.
    pub gets: usize,
    pub sets: usize,
    pub terminated: bool,
}

pub type MockProbe = Arc<Mutex<MockRecord>>;

pub struct MockSlave {
    name: String,
    model: MockModel,
    variables: Vec<VariableInfo>,
    u: f64,
    u2: f64,
    k: f64,
    x: f64,
    y: f64,
    count: i32,
    offset: i32,
    enable: bool,
    label: String,
    phase: Phase,
    start_time: f64,
    steps_done: u64,
    h_first: Option<f64>,
    set_since_step: bool,
    fail_at: Option<(f64, FailStatus)>,
    warnings: u64,
    record: MockProbe,
    /// Record calls in `record` (off for benchmarks: the lock costs more than the master).
    recording: bool,
}

/// Every Real at or below this is refused with fmi2Error, as an FMU's range check would.
pub const REFUSED_AT_OR_BELOW: f64 = -1000.0;
/// Every Real at or above this is clamped to it and counted as an fmi2Warning.
pub const CLAMPED_AT_OR_ABOVE: f64 = 1000.0;

const VR_U: u32 = 0;
const VR_Y: u32 = 1;
const VR_K: u32 = 2;
const VR_X: u32 = 3;
const VR_COUNT: u32 = 4;
const VR_OFFSET: u32 = 5;
const VR_ENABLE: u32 = 6;
const VR_POSITIVE: u32 = 7;
const VR_LABEL: u32 = 8;
const VR_LABEL_OUT: u32 = 9;
const VR_U2: u32 = 10;

/// What `set_each` stores of a value the mock takes as it is.
fn as_given<T: Clone>(_: &mut MockSlave, v: &T) -> SlaveResult<T> {
    Ok(v.clone())
}

/// A variable with the FMI 2.0 default `initial` of its causality and variability.
fn var(name: &str, vr: u32, t: VarType, c: Causality, v: Variability) -> VariableInfo {
    VariableInfo {
        name: name.into(),
        value_reference: vr,
        var_type: t,
        causality: c,
        variability: v,
        initial: VariableInfo::default_initial(c, v),
    }
}

impl MockSlave {
    pub fn new(name: &str, model: MockModel) -> Self {
        use Causality as C;
        use VarType as T;
        use Variability as V;
        let variables = vec![
            var("u", VR_U, T::Real, C::Input, V::Continuous),
            var("y", VR_Y, T::Real, C::Output, V::Continuous),
            var("k", VR_K, T::Real, C::Parameter, V::Fixed),
            VariableInfo {
                initial: Some(Initial::Approx),
                ..var("x", VR_X, T::Real, C::Local, V::Continuous)
            },
            var("count", VR_COUNT, T::Integer, C::Output, V::Discrete),
            var("offset", VR_OFFSET, T::Integer, C::Input, V::Discrete),
            var("enable", VR_ENABLE, T::Boolean, C::Input, V::Discrete),
            var("positive", VR_POSITIVE, T::Boolean, C::Output, V::Discrete),
            var("label", VR_LABEL, T::String, C::Parameter, V::Fixed),
            var("label_out", VR_LABEL_OUT, T::String, C::Output, V::Discrete),
            var("u2", VR_U2, T::Real, C::Input, V::Continuous),
        ];
        MockSlave {
            name: name.into(),
            model,
            variables,
            u: 0.0,
            u2: 0.0,
            k: 1.0,
            x: 0.0,
            y: 0.0,
            count: 0,
            offset: 0,
            enable: true,
            label: "mock".into(),
            phase: Phase::Instantiated,
            start_time: 0.0,
            steps_done: 0,
            h_first: None,
            set_since_step: false,
            fail_at: None,
            warnings: 0,
            record: Arc::default(),
            recording: true,
        }
    }

    pub fn gain(name: &str, k: f64) -> Self {
        let mut m = Self::new(name, MockModel::Gain);
        m.k = k;
        m.refresh();
        m
    }

    pub fn integrator(name: &str, k: f64) -> Self {
        let mut m = Self::new(name, MockModel::Integrator);
        m.k = k;
        m
    }

    /// Make `do_step` return `status` from the first step starting at or after `t`.
    pub fn fail_at(mut self, t: f64, status: FailStatus) -> Self {
        self.fail_at = Some((t, status));
        self
    }

    /// Stop recording steps and call counts (rule violations are still recorded).
    pub fn without_record(mut self) -> Self {
        self.recording = false;
        self
    }

    /// A handle on what this mock records; keep it before boxing the mock.
    pub fn probe(&self) -> MockProbe {
        self.record.clone()
    }

    fn violation(&self, msg: String) {
        self.record
            .lock()
            .unwrap()
            .violations
            .push(format!("{}: {msg}", self.name));
    }

    fn refresh(&mut self) {
        self.y = match self.model {
            MockModel::Gain => self.k * (self.u + self.u2) + f64::from(self.offset),
            MockModel::Integrator => self.x + f64::from(self.offset),
        };
    }

    fn info(&self, vr: u32, call: &'static str) -> SlaveResult<&VariableInfo> {
        self.variables
            .iter()
            .find(|v| v.value_reference == vr)
            .ok_or_else(|| {
                self.violation(format!("{call} with unknown value reference {vr}"));
                SlaveError::new(call, FailStatus::Error)
            })
    }

    fn before_get(&mut self, call: &'static str) {
        if self.phase == Phase::StepComplete {
            if self.set_since_step {
                self.violation(format!(
                    "{call} after a setter without fmi2DoStep in between"
                ));
            }
            self.record.lock().unwrap().gets += 1;
        }
    }

    /// `call`, legal in phase `from` only (a violation otherwise), leads to phase `to`;
    /// the output follows the inputs there.
    fn advance(&mut self, call: &str, from: Phase, to: Phase) {
        if self.phase != from {
            self.violation(format!("{call} in {:?}", self.phase));
        }
        self.phase = to;
        self.refresh();
    }

    /// A getter's loop: each value from `value`; an unknown value reference is fmi2Error.
    fn get_each<T>(
        &mut self,
        call: &'static str,
        vrs: &[u32],
        out: &mut [T],
        value: impl Fn(&Self, u32) -> Option<T>,
    ) -> SlaveResult {
        self.before_get(call);
        for (vr, o) in vrs.iter().zip(out) {
            *o = value(self, *vr).ok_or_else(|| SlaveError::new(call, FailStatus::Error))?;
        }
        Ok(())
    }

    /// A setter's loop: each value checked by the calling rules, then by `accept` (which
    /// may refuse or change it), stored in `slot`; an unknown value reference is
    /// fmi2Error. In initialization mode the output follows at once.
    fn set_each<T>(
        &mut self,
        call: &'static str,
        vrs: &[u32],
        values: &[T],
        accept: impl Fn(&mut Self, &T) -> SlaveResult<T>,
        slot: impl Fn(&mut Self, u32) -> Option<&mut T>,
    ) -> SlaveResult {
        for (vr, v) in vrs.iter().zip(values) {
            self.before_set(*vr, call)?;
            let v = accept(self, v)?;
            *slot(self, *vr).ok_or_else(|| SlaveError::new(call, FailStatus::Error))? = v;
        }
        if self.phase == Phase::Initialization {
            self.refresh();
        }
        Ok(())
    }

    fn before_set(&mut self, vr: u32, call: &'static str) -> SlaveResult {
        let phase = self.phase;
        let v = self.info(vr, call)?;
        let (causality, variability, initial) = (v.causality, v.variability, v.initial);
        let settable_before_init = v.settable_before_init();
        let ok = match phase {
            Phase::Instantiated | Phase::Setup => {
                settable_before_init || causality == Causality::Input
            }
            Phase::Initialization => {
                causality == Causality::Input
                    || (variability != Variability::Constant && initial == Some(Initial::Exact))
            }
            Phase::StepComplete => {
                causality == Causality::Input
                    || (causality == Causality::Parameter && variability == Variability::Tunable)
            }
            Phase::Terminated => false,
        };
        if !ok {
            let name = v.name.clone();
            self.violation(format!(
                "{call} of '{name}' ({causality}) not allowed in {phase:?}"
            ));
            return Err(SlaveError::new(call, FailStatus::Error));
        }
        if phase == Phase::StepComplete {
            self.set_since_step = true;
            if self.recording {
                self.record.lock().unwrap().sets += 1;
            }
        }
        Ok(())
    }
}

impl Slave for MockSlave {
    fn instance_name(&self) -> &str {
        &self.name
    }

    fn model_name(&self) -> &str {
        match self.model {
            MockModel::Gain => "mock_gain",
            MockModel::Integrator => "mock_integrator",
        }
    }

    fn variables(&self) -> &[VariableInfo] {
        &self.variables
    }

    fn warnings(&self) -> u64 {
        self.warnings
    }

    fn setup_experiment(&mut self, start_time: f64, _stop_time: Option<f64>) -> SlaveResult {
        if self.phase != Phase::Instantiated {
            self.violation("fmi2SetupExperiment twice or late".into());
        }
        self.start_time = start_time;
        self.phase = Phase::Setup;
        Ok(())
    }

    fn enter_initialization_mode(&mut self) -> SlaveResult {
        self.advance(
            "fmi2EnterInitializationMode",
            Phase::Setup,
            Phase::Initialization,
        );
        Ok(())
    }

    fn exit_initialization_mode(&mut self) -> SlaveResult {
        self.advance(
            "fmi2ExitInitializationMode",
            Phase::Initialization,
            Phase::StepComplete,
        );
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> SlaveResult {
        if self.phase != Phase::StepComplete {
            self.violation(format!("fmi2DoStep in {:?}", self.phase));
            return Err(SlaveError::new("fmi2DoStep", FailStatus::Error));
        }
        let h0 = *self.h_first.get_or_insert(h);
        let expected = self.start_time + self.steps_done as f64 * h0;
        if (t - expected).abs() > 1e-9 * expected.abs().max(1.0) {
            self.violation(format!("fmi2DoStep at t = {t}, expected {expected}"));
        }
        if self.recording {
            self.record.lock().unwrap().steps.push((t, h));
        }
        if let Some((tf, st)) = self.fail_at {
            if t >= tf - 1e-12 {
                return Err(SlaveError {
                    call: "fmi2DoStep",
                    status: st,
                    detail: format!("mock told to fail at t = {tf}"),
                });
            }
        }
        if self.model == MockModel::Integrator && self.enable {
            self.x += h * self.k * (self.u + self.u2);
        }
        self.steps_done += 1;
        self.count += 1;
        self.set_since_step = false;
        self.refresh();
        Ok(())
    }

    fn terminate(&mut self) -> SlaveResult {
        if !matches!(self.phase, Phase::StepComplete) {
            self.violation(format!("fmi2Terminate in {:?}", self.phase));
            return Err(SlaveError::new("fmi2Terminate", FailStatus::Error));
        }
        self.phase = Phase::Terminated;
        self.record.lock().unwrap().terminated = true;
        Ok(())
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> SlaveResult {
        self.get_each("fmi2GetReal", vrs, values, |m, vr| match vr {
            VR_U => Some(m.u),
            VR_Y => Some(m.y),
            VR_K => Some(m.k),
            VR_X => Some(m.x),
            VR_U2 => Some(m.u2),
            _ => None,
        })
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> SlaveResult {
        let accept = |m: &mut Self, v: &f64| {
            if *v <= REFUSED_AT_OR_BELOW {
                return Err(SlaveError {
                    call: "fmi2SetReal",
                    status: FailStatus::Error,
                    detail: format!("mock refuses {v} (<= {REFUSED_AT_OR_BELOW})"),
                });
            }
            Ok(if *v >= CLAMPED_AT_OR_ABOVE {
                // Stored changed: fmi2Warning, which the master takes as success.
                m.warnings += 1;
                CLAMPED_AT_OR_ABOVE
            } else {
                *v
            })
        };
        self.set_each("fmi2SetReal", vrs, values, accept, |m, vr| match vr {
            VR_U => Some(&mut m.u),
            VR_U2 => Some(&mut m.u2),
            VR_K => Some(&mut m.k),
            VR_X => Some(&mut m.x),
            _ => None,
        })
    }

    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> SlaveResult {
        self.get_each("fmi2GetInteger", vrs, values, |m, vr| match vr {
            VR_COUNT => Some(m.count),
            VR_OFFSET => Some(m.offset),
            _ => None,
        })
    }

    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> SlaveResult {
        self.set_each("fmi2SetInteger", vrs, values, as_given, |m, vr| {
            (vr == VR_OFFSET).then_some(&mut m.offset)
        })
    }

    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> SlaveResult {
        self.get_each("fmi2GetBoolean", vrs, values, |m, vr| match vr {
            VR_ENABLE => Some(m.enable),
            VR_POSITIVE => Some(m.y > 0.0),
            _ => None,
        })
    }

    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> SlaveResult {
        self.set_each("fmi2SetBoolean", vrs, values, as_given, |m, vr| {
            (vr == VR_ENABLE).then_some(&mut m.enable)
        })
    }

    fn get_string(&mut self, vrs: &[u32]) -> SlaveResult<Vec<String>> {
        let mut values = vec![String::new(); vrs.len()];
        self.get_each("fmi2GetString", vrs, &mut values, |m, vr| match vr {
            VR_LABEL | VR_LABEL_OUT => Some(m.label.clone()),
            _ => None,
        })?;
        Ok(values)
    }

    fn set_string(&mut self, vrs: &[u32], values: &[String]) -> SlaveResult {
        self.set_each("fmi2SetString", vrs, values, as_given, |m, vr| {
            (vr == VR_LABEL).then_some(&mut m.label)
        })
    }
}
