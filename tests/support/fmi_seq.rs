//! Random FMI 2.0 co-simulation call sequences run through the C ABI of a packaged FMU,
//! checked against the standard's state table (section 4.2.4). Shared by the proptest
//! state-machine test (`tests/fmi_sequences.rs`) and the cargo-fuzz targets (`fuzz/`).
//!
//! The oracle, per call, with the state the standard says the instance is in:
//! - an illegal call (wrong state, unknown value reference, a variable that may not be
//!   set now, a NULL argument) answers fmi2Error, never fmi2OK or fmi2Warning;
//! - no call answers fmi2Fatal (a caught panic), fmi2Pending, or a status outside 0..=4;
//!   fmi2Discard only from fmi2DoStep; a logger call is always `"%s", message`;
//! - fmi2Reset outside the fatal state answers fmi2OK (an instance is never stuck);
//! - fmi2Instantiate with valid arguments returns an instance, with invalid ones NULL;
//! - a bystander instance stepped after every call is bit-identical to a solo run.
//!
//! The model tracks the state from the statuses the FMU answers: fmi2Error moves to the
//! error state, fmi2Discard from a step to stepFailed, a restored FMU state brings back
//! the state it was taken in.

use crate::{callbacks, Component, Fmu, LogSink, Status, Vr, DISCARD, ERROR, FATAL, OK, WARNING};
use std::ffi::{c_char, c_int, c_void, CString};
use std::ptr::{null, null_mut};

/// Co-simulation states of the standard's table (stepInProgress and stepCanceled are
/// never entered by a synchronous FMU, so no legal sequence reaches them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum St {
    Instantiated,
    Init,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
    Fatal,
}

/// The FMI 2.0 functions whose legality depends on the state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Function {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    Get,
    Set,
    FmuState,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
}

/// Legality per the co-simulation state table of FMI 2.0 (section 4.2.4), written from
/// the standard independently of the export layer's masks.
pub fn legal(f: Function, s: St) -> bool {
    use Function::*;
    use St::*;
    match f {
        SetDebugLogging | Reset | FmuState => s != Fatal,
        SetupExperiment | EnterInitializationMode => s == Instantiated,
        ExitInitializationMode => s == Init,
        Terminate => matches!(s, StepComplete | StepFailed),
        Get | GetDirectionalDerivative => {
            matches!(s, Init | StepComplete | StepFailed | Terminated | Error)
        }
        Set | SetRealInputDerivatives => matches!(s, Instantiated | Init | StepComplete),
        GetRealOutputDerivatives => matches!(s, StepComplete | StepFailed | Terminated | Error),
        DoStep => s == StepComplete,
        CancelStep => false,
        GetStatus => matches!(s, StepComplete | StepFailed | Terminated),
    }
}

// ------------------------------------------------------------------ model description

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ty {
    Real,
    Integer,
    Boolean,
    String,
}

#[derive(Debug, Clone)]
pub struct Var {
    pub name: String,
    pub vr: Vr,
    pub ty: Ty,
    pub causality: String,
    pub variability: String,
    pub start: Option<String>,
}

impl Var {
    /// May `fmi2Set*` write this variable in state `s` (the table's footnotes)?
    pub fn settable(&self, s: St) -> bool {
        let param = self.causality == "parameter";
        let input = self.causality == "input";
        match s {
            St::Instantiated | St::Init => param || input,
            St::StepComplete => input || (param && self.variability == "tunable"),
            _ => false,
        }
    }
}

/// The scalar variables of a model description, in document order.
pub fn variables(xml: &str) -> Vec<Var> {
    let mut out = Vec::new();
    let mut rest = xml;
    while let Some(at) = rest.find("<ScalarVariable") {
        rest = &rest[at..];
        let end = rest.find("</ScalarVariable>").unwrap_or(rest.len());
        let el = &rest[..end];
        let head_end = el.find('>').unwrap_or(el.len());
        let head = &el[..head_end];
        let body = &el[head_end..];
        let ty = [
            ("<Real", Ty::Real),
            ("<Integer", Ty::Integer),
            ("<Enumeration", Ty::Integer),
            ("<Boolean", Ty::Boolean),
            ("<String", Ty::String),
        ]
        .into_iter()
        .find(|(tag, _)| body.contains(tag))
        .map(|(_, t)| t)
        .expect("a ScalarVariable without a type element");
        out.push(Var {
            name: crate::attr(head, "name").expect("name"),
            vr: crate::attr(head, "valueReference")
                .expect("valueReference")
                .parse()
                .expect("numeric valueReference"),
            ty,
            causality: crate::attr(head, "causality").unwrap_or_else(|| "local".into()),
            variability: crate::attr(head, "variability").unwrap_or_else(|| "continuous".into()),
            start: crate::attr(body, "start"),
        });
        rest = &rest[end.min(rest.len())..];
        if end == rest.len() {
            break;
        }
    }
    out
}

// ------------------------------------------------------------------ operations

/// Which variable: an index into the FMU's variables of the call's type, or (beyond
/// them) a value reference the FMU does not have.
#[derive(Debug, Clone, Copy)]
pub struct VarPick(pub u16);

/// A Real value: one of the interesting values, relative to the variable's start, or raw.
#[derive(Debug, Clone, Copy)]
pub enum RealV {
    Table(u8),
    StartTimes(u8),
    Raw(f64),
}

const REALS: [f64; 22] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    1e-3,
    0.5,
    1e300,
    -1e300,
    1e-300,
    5e-324,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    1e6,
    1e8,
    2147483647.0,
    -30.0,
    400.0,
    1e-9,
    f64::MAX,
    f64::MIN_POSITIVE,
    100.0,
];
const FACTORS: [f64; 8] = [1.0, 0.5, 2.0, 0.9, 1.1, 10.0, 0.1, -1.0];
const INTS: [i32; 10] = [
    0,
    1,
    -1,
    2,
    5,
    100,
    100_000_000,
    i32::MAX,
    i32::MIN,
    1_000_000,
];
const STRINGS: [&str; 12] = [
    "",
    "Z",
    "foo",
    "%s%n%x",
    "A",
    "é\u{1}",
    "adaptive ",
    "x",
    "flat",
    "H",
    "pi",
    "hmpc",
];
/// Step sizes: ordinary ones and the attack values (zero, negative, non-finite, huge,
/// subnormal).
const STEPS: [f64; 16] = [
    1e-3,
    1e-3,
    2e-3,
    1e-4,
    1e-2,
    0.1,
    1.0,
    0.0,
    -1e-3,
    f64::NAN,
    f64::INFINITY,
    1e300,
    1e6,
    1e-300,
    5e-324,
    20.0,
];

#[derive(Debug, Clone, Copy)]
pub enum StrV {
    /// The start value of the n-th String variable (a valid choice).
    Start(u8),
    Table(u8),
    /// A 100 kB string.
    Long,
    Null,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InstArgs {
    /// Valid arguments, then the runner's start profile of this index.
    Good(u8),
    WrongGuid,
    NullGuid,
    EmptyName,
    NullName,
    NullCallbacks,
    NullLogger,
    ModelExchange,
    BadResourceUri,
}

/// Communication point of a step: the model's time (right), a rounded one (right
/// within tolerance) or a wrong one.
#[derive(Debug, Clone, Copy)]
pub enum Cp {
    Now,
    NowRounded,
    Zero,
    Ahead,
    Raw(f64),
}

#[derive(Debug, Clone)]
pub enum Op {
    Instantiate(InstArgs),
    Free,
    SetupExperiment {
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    },
    EnterInit,
    ExitInit,
    /// Setup (start 0, no stop), enter and exit initialization.
    Ready,
    Terminate,
    Reset,
    SetReal(Vec<(VarPick, RealV)>),
    SetInteger(Vec<(VarPick, i32)>),
    SetBoolean(Vec<(VarPick, c_int)>),
    SetString(Vec<(VarPick, StrV)>),
    Get(Ty, Vec<VarPick>),
    /// A getter or setter with a NULL array and `n > 0`.
    NullArray(Ty, bool),
    DoStep {
        cp: Cp,
        h: f64,
        no_set_prior: bool,
    },
    /// `n` ordinary steps of 1 ms.
    Steps(u8),
    CancelStep,
    Status {
        ty: u8,
        kind: c_int,
    },
    GetState(u8),
    SetState(u8),
    FreeState(u8),
    Serialize(u8),
    Deserialize {
        bytes: u8,
        into: u8,
        edit: Option<(u16, u8)>,
        truncate: Option<u16>,
    },
    /// Hands a pointer that is not an FMU state to fmi2SetFMUstate (NULL) .
    SetNullState,
    DebugLogging {
        on: bool,
        categories: Vec<u8>,
    },
    DirectionalDerivative,
    SetInputDerivatives,
    GetOutputDerivatives,
}

/// Decodes a call sequence from fuzzer bytes: one tag byte per call, then its arguments;
/// missing bytes read as zero. At most `max_ops` calls.
/// The sequence starts with a valid fmi2Instantiate.
pub fn decode(bytes: &[u8], max_ops: usize) -> Vec<Op> {
    let mut r = Reader { b: bytes, i: 0 };
    let mut ops = vec![Op::Instantiate(InstArgs::Good(0))];
    while r.i < bytes.len() && ops.len() < max_ops {
        ops.push(r.op());
    }
    ops
}

struct Reader<'a> {
    b: &'a [u8],
    i: usize,
}

impl Reader<'_> {
    fn u8(&mut self) -> u8 {
        let v = self.b.get(self.i).copied().unwrap_or(0);
        self.i += 1;
        v
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }
    fn f64(&mut self) -> f64 {
        let mut a = [0u8; 8];
        for x in &mut a {
            *x = self.u8();
        }
        f64::from_le_bytes(a)
    }
    fn var(&mut self) -> VarPick {
        // Mostly a known variable, sometimes an unknown value reference.
        let v = self.u8();
        VarPick(if v < 240 { v as u16 } else { 1000 + v as u16 })
    }
    fn real(&mut self) -> RealV {
        match self.u8() % 8 {
            0..=2 => RealV::StartTimes(self.u8()),
            3..=5 => RealV::Table(self.u8()),
            _ => RealV::Raw(self.f64()),
        }
    }
    fn count(&mut self) -> usize {
        1 + (self.u8() % 4) as usize
    }
    fn op(&mut self) -> Op {
        match self.u8() % 32 {
            0 => Op::Instantiate(match self.u8() % 16 {
                0 => InstArgs::WrongGuid,
                1 => InstArgs::NullGuid,
                2 => InstArgs::EmptyName,
                3 => InstArgs::NullName,
                4 => InstArgs::NullCallbacks,
                5 => InstArgs::NullLogger,
                6 => InstArgs::ModelExchange,
                7 => InstArgs::BadResourceUri,
                x => InstArgs::Good(x),
            }),
            1 => Op::Free,
            2 => {
                let flags = self.u8();
                Op::SetupExperiment {
                    tolerance: (flags & 1 != 0).then(|| self.f64()),
                    start: if flags & 2 != 0 { self.f64() } else { 0.0 },
                    stop: (flags & 4 != 0).then(|| {
                        if flags & 8 != 0 {
                            self.f64()
                        } else {
                            [0.01, 0.1, 1.0, 0.0, -1.0][(self.u8() % 5) as usize]
                        }
                    }),
                }
            }
            3 => Op::EnterInit,
            4 => Op::ExitInit,
            5..=7 => Op::Ready,
            8 => Op::Terminate,
            9 => Op::Reset,
            10 | 11 => {
                let n = self.count();
                Op::SetReal((0..n).map(|_| (self.var(), self.real())).collect())
            }
            12 => {
                let n = self.count();
                Op::SetInteger(
                    (0..n)
                        .map(|_| {
                            let v = self.var();
                            let x = self.u8();
                            let i = if x < 200 {
                                INTS[x as usize % INTS.len()]
                            } else {
                                self.u16() as i16 as i32
                            };
                            (v, i)
                        })
                        .collect(),
                )
            }
            13 => {
                let n = self.count();
                Op::SetBoolean(
                    (0..n)
                        .map(|_| (self.var(), [0, 1, 2, -1][(self.u8() % 4) as usize]))
                        .collect(),
                )
            }
            14 => {
                let n = self.count();
                Op::SetString(
                    (0..n)
                        .map(|_| {
                            let v = self.var();
                            let s = match self.u8() % 8 {
                                0..=3 => StrV::Start(self.u8()),
                                4 | 5 => StrV::Table(self.u8()),
                                6 => StrV::Long,
                                _ => StrV::Null,
                            };
                            (v, s)
                        })
                        .collect(),
                )
            }
            15 | 16 => {
                let ty = [Ty::Real, Ty::Integer, Ty::Boolean, Ty::String][(self.u8() % 4) as usize];
                let n = self.count();
                Op::Get(ty, (0..n).map(|_| self.var()).collect())
            }
            17 => {
                let t = self.u8();
                Op::NullArray(
                    [Ty::Real, Ty::Integer, Ty::Boolean, Ty::String][(t % 4) as usize],
                    t & 4 != 0,
                )
            }
            18..=20 => {
                let c = self.u8();
                let cp = match c % 8 {
                    0..=3 => Cp::Now,
                    4 => Cp::NowRounded,
                    5 => Cp::Zero,
                    6 => Cp::Ahead,
                    _ => Cp::Raw(self.f64()),
                };
                let hb = self.u8();
                let h = if hb < 250 {
                    STEPS[hb as usize % STEPS.len()]
                } else {
                    self.f64()
                };
                Op::DoStep {
                    cp,
                    h,
                    no_set_prior: c & 8 != 0,
                }
            }
            21 => Op::Steps(self.u8() % 32),
            22 => Op::CancelStep,
            23 => Op::Status {
                ty: self.u8() % 5,
                kind: (self.u8() % 6) as c_int - 1,
            },
            24 => Op::GetState(self.u8() % 4),
            25 => Op::SetState(self.u8() % 4),
            26 => Op::FreeState(self.u8() % 4),
            27 => Op::Serialize(self.u8() % 4),
            28 => {
                let bytes = self.u8() % 4;
                let into = self.u8() % 4;
                let f = self.u8();
                Op::Deserialize {
                    bytes,
                    into,
                    edit: (f & 1 != 0).then(|| (self.u16(), self.u8())),
                    truncate: (f & 2 != 0).then(|| self.u16()),
                }
            }
            29 => {
                let on = self.u8();
                let n = (on >> 1) % 4;
                Op::DebugLogging {
                    on: on & 1 != 0,
                    categories: (0..n).map(|_| self.u8()).collect(),
                }
            }
            30 => Op::SetNullState,
            _ => match self.u8() % 3 {
                0 => Op::DirectionalDerivative,
                1 => Op::SetInputDerivatives,
                _ => Op::GetOutputDerivatives,
            },
        }
    }
}

// ------------------------------------------------------------------ the runner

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
    reference: Vec<Vec<u64>>,
}

const MAX_STATES: usize = 4;
const H_BYSTANDER: f64 = 1e-3;

impl Runner {
    /// Opens `target/fmu/<id>.fmu`; `excluded` names variables the sequences never set;
    /// `profiles` start values by variable name (see the field).
    pub fn new(id: &str, excluded: &[&str], profiles: &[&[(&str, &str)]]) -> Runner {
        let fmu = Fmu::open(id);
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

    fn solo_run(&self, n: usize) -> Vec<Vec<u64>> {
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

    fn of_type(&self, ty: Ty) -> Vec<&Var> {
        self.vars
            .iter()
            .filter(|v| v.ty == ty && !self.excluded.contains(&v.name))
            .collect()
    }

    /// The variable a pick names, or None with an unknown value reference.
    fn pick(&self, ty: Ty, p: VarPick) -> (Vr, Option<Var>) {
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

struct Session<'r> {
    r: &'r Runner,
    /// The instance under test and its logger sink (boxed: its address is the
    /// componentEnvironment the FMU holds).
    a: Option<(Component, Box<LogSink>)>,
    st: St,
    /// Communication point the FMU is at (master side) and the declared stop time.
    t: f64,
    stop: Option<f64>,
    states: [Option<(*mut c_void, St, f64)>; MAX_STATES],
    bytes: [Option<(Vec<u8>, St, f64)>; MAX_STATES],
    bystander: Component,
    by_sink: Box<LogSink>,
    by_k: usize,
    findings: Vec<Finding>,
    at: usize,
    trace: Vec<u32>,
}

fn status_name(s: Status) -> String {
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
    fn new(r: &'r Runner) -> Session<'r> {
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
            bystander,
            by_sink,
            by_k: 0,
            findings: Vec::new(),
            at: 0,
            trace: Vec::new(),
        }
    }

    fn find(&mut self, call: &str, what: String) {
        self.findings.push(Finding {
            at: self.at,
            call: call.to_string(),
            what,
        });
    }

    fn fmi(&self) -> &'r crate::Fmi2 {
        &self.r.fmu.fmi
    }

    fn c(&self) -> Component {
        self.a.as_ref().map(|a| a.0).unwrap_or(null_mut())
    }

    /// Checks a status against the model and moves the model on. `legal`: the call is
    /// legal here with valid arguments; `next`: the state after fmi2OK/fmi2Warning.
    fn judge(&mut self, call: &str, legal: bool, status: Status, next: St) {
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

    fn legal_now(&self, f: Function) -> bool {
        legal(f, self.st)
    }

    fn apply(&mut self, op: &Op) {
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
            Op::EnterInit => {
                let s = unsafe { (fmi.fmi2EnterInitializationMode)(c) };
                let l = self.legal_now(Function::EnterInitializationMode);
                self.judge("fmi2EnterInitializationMode", l, s, St::Init);
            }
            Op::ExitInit => {
                let s = unsafe { (fmi.fmi2ExitInitializationMode)(c) };
                let l = self.legal_now(Function::ExitInitializationMode);
                self.judge("fmi2ExitInitializationMode", l, s, St::StepComplete);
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
            Op::Terminate => {
                let s = unsafe { (fmi.fmi2Terminate)(c) };
                let l = self.legal_now(Function::Terminate);
                self.judge("fmi2Terminate", l, s, St::Terminated);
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
            Op::SetInteger(list) => {
                let (vrs, ok_vars) = self.resolve(Ty::Integer, list.iter().map(|x| x.0));
                let values: Vec<c_int> = list.iter().map(|x| x.1).collect();
                let s =
                    unsafe { (fmi.fmi2SetInteger)(c, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
                let l = self.settable(&ok_vars);
                self.judge("fmi2SetInteger", l, s, self.st);
            }
            Op::SetBoolean(list) => {
                let (vrs, ok_vars) = self.resolve(Ty::Boolean, list.iter().map(|x| x.0));
                let values: Vec<c_int> = list.iter().map(|x| x.1).collect();
                let s =
                    unsafe { (fmi.fmi2SetBoolean)(c, vrs.as_ptr(), vrs.len(), values.as_ptr()) };
                let l = self.settable(&ok_vars);
                self.judge("fmi2SetBoolean", l, s, self.st);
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

    fn instantiate(&mut self, args: InstArgs) {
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

    fn free_instance(&mut self) {
        for i in 0..MAX_STATES {
            self.free_state(i);
        }
        if let Some((c, sink)) = self.a.take() {
            unsafe { (self.fmi().fmi2FreeInstance)(c) };
            drop(sink);
        }
        self.st = St::Instantiated;
    }

    fn free_state(&mut self, slot: usize) {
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

    fn resolve(&self, ty: Ty, picks: impl Iterator<Item = VarPick>) -> (Vec<Vr>, Vec<Option<Var>>) {
        picks.map(|p| self.r.pick(ty, p)).unzip()
    }

    /// Legal to set all of these variables now (all known and settable in this state).
    fn settable(&self, vars: &[Option<Var>]) -> bool {
        self.legal_now(Function::Set)
            && vars
                .iter()
                .all(|v| v.as_ref().is_some_and(|v| v.settable(self.st)))
    }

    fn real_value(&self, v: RealV, var: Option<&Var>) -> f64 {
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

    fn string_value(&self, v: StrV) -> Option<CString> {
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

    fn get(&mut self, ty: Ty, picks: &[VarPick]) {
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

    fn do_step(&mut self, cp: Cp, h: f64, no_set_prior: bool) {
        let fmi = self.fmi();
        let c = self.c();
        let t = match cp {
            Cp::Now => self.t,
            Cp::NowRounded => self.t * (1.0 + 1e-15) + 1e-16,
            Cp::Zero => 0.0,
            Cp::Ahead => self.t + 1.0,
            Cp::Raw(x) => x,
        };
        let started = std::time::Instant::now();
        let guard = watchdog::Call::start(self.at, t, h);
        let s = unsafe { (fmi.fmi2DoStep)(c, t, h, (!no_set_prior) as c_int) };
        drop(guard);
        let took = started.elapsed();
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
                    "t = {t:e}, h = {h:e}: took {:.1} s (more than 1 s)",
                    took.as_secs_f64()
                ),
            );
        }
        if l && (s == OK || s == WARNING) {
            self.t = t + h;
        }
        self.judge("fmi2DoStep", l, s, St::StepComplete);
    }

    fn status(&mut self, ty: u8, kind: c_int) {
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
    fn deserialize_into(&mut self, b: &[u8], into: usize, st: St, t: f64) -> Status {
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
    fn probe_after_crafted_state(&mut self, slot: usize) {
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
        let s = unsafe { (fmi.fmi2Reset)(c) };
        if s != OK {
            self.find(
                "fmi2Reset after a crafted state",
                format!("answered {}: the instance is stuck", status_name(s)),
            );
            self.st = if s == FATAL { St::Fatal } else { St::Error };
        } else {
            self.st = St::Instantiated;
            self.t = 0.0;
            self.stop = None;
        }
    }

    fn step_bystander(&mut self) {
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

    fn check_log(&mut self) {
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

    fn finish(mut self) -> Vec<Finding> {
        self.free_instance();
        let f = &self.r.fmu;
        f.free(self.bystander);
        self.findings
    }
}

// ------------------------------------------------------------------ crafted FMU states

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

/// A hung fmi2DoStep cannot be caught in process: a watchdog thread prints the sequence
/// and the call, then aborts, so a test run reports the hang instead of never ending.
/// (libFuzzer's `-timeout` does the same for the fuzz targets.)
pub mod watchdog {
    use std::sync::atomic::{AtomicU64, Ordering};
    use std::sync::{Mutex, Once};
    use std::time::{Duration, Instant};

    /// Seconds a single call may take before the process is aborted.
    pub const LIMIT_S: u64 = 20;
    static SEQUENCE: Mutex<String> = Mutex::new(String::new());
    static OPS: Mutex<Option<(String, Vec<super::Op>)>> = Mutex::new(None);
    static CALL: Mutex<String> = Mutex::new(String::new());
    /// Milliseconds since `EPOCH` when the running call started, 0 when none runs.
    static STARTED_MS: AtomicU64 = AtomicU64::new(0);
    static EPOCH: Mutex<Option<Instant>> = Mutex::new(None);
    static SPAWN: Once = Once::new();

    fn now_ms() -> u64 {
        let mut e = EPOCH.lock().unwrap();
        e.get_or_insert_with(Instant::now).elapsed().as_millis() as u64 + 1
    }

    /// Names the sequence that runs now (formatted only if it hangs).
    pub fn arm_sequence(id: &str, ops: &[super::Op]) {
        if std::env::var_os("FMI_SEQ_NO_WATCHDOG").is_some() {
            return;
        }
        *OPS.lock().unwrap() = Some((id.to_string(), ops.to_vec()));
        arm(String::new());
    }

    /// Starts the watchdog (once) and names what runs now.
    pub fn arm(what: String) {
        if std::env::var_os("FMI_SEQ_NO_WATCHDOG").is_some() {
            return;
        }
        if !what.is_empty() {
            *OPS.lock().unwrap() = None;
        }
        *SEQUENCE.lock().unwrap() = what;
        SPAWN.call_once(|| {
            std::thread::spawn(|| loop {
                std::thread::sleep(Duration::from_millis(200));
                let t0 = STARTED_MS.load(Ordering::SeqCst);
                if t0 != 0 && now_ms().saturating_sub(t0) > LIMIT_S * 1000 {
                    let mut what = SEQUENCE.lock().unwrap().clone();
                    if let Some((id, ops)) = OPS.lock().unwrap().as_ref() {
                        what = format!("{id}: {ops:?}");
                    }
                    eprintln!(
                        "HANG: {} did not return within {LIMIT_S} s\nin: {what}",
                        CALL.lock().unwrap()
                    );
                    std::process::abort();
                }
            });
        });
    }

    /// Marks a call as running until dropped.
    pub struct Call;
    impl Call {
        pub fn start(at: usize, t: f64, h: f64) -> Call {
            Call::named(format!("call {at}: fmi2DoStep(t = {t:e}, h = {h:e})"))
        }
        /// Any call; `what` is printed if it hangs.
        pub fn named(what: String) -> Call {
            *CALL.lock().unwrap() = what;
            STARTED_MS.store(now_ms(), Ordering::SeqCst);
            Call
        }
    }
    impl Drop for Call {
        fn drop(&mut self) {
            STARTED_MS.store(0, Ordering::SeqCst);
        }
    }
}
