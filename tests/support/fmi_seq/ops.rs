//! The calls of a sequence and their decoding from fuzzer bytes.

use super::Ty;
use std::ffi::c_int;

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

pub(super) const REALS: [f64; 22] = [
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
pub(super) const FACTORS: [f64; 8] = [1.0, 0.5, 2.0, 0.9, 1.1, 10.0, 0.1, -1.0];
pub(super) const INTS: [i32; 10] = [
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
pub(super) const STRINGS: [&str; 12] = [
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
pub(super) const STEPS: [f64; 16] = [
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
    /// One to four items (a [`Self::count`]), each made by `item` in turn.
    fn list<T>(&mut self, mut item: impl FnMut(&mut Self) -> T) -> Vec<T> {
        let n = self.count();
        (0..n).map(|_| item(self)).collect()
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
            10 | 11 => Op::SetReal(self.list(|g| (g.var(), g.real()))),
            12 => Op::SetInteger(self.list(|g| {
                let v = g.var();
                let x = g.u8();
                let i = if x < 200 {
                    INTS[x as usize % INTS.len()]
                } else {
                    g.u16() as i16 as i32
                };
                (v, i)
            })),
            13 => Op::SetBoolean(self.list(|g| (g.var(), [0, 1, 2, -1][(g.u8() % 4) as usize]))),
            14 => Op::SetString(self.list(|g| {
                let v = g.var();
                let s = match g.u8() % 8 {
                    0..=3 => StrV::Start(g.u8()),
                    4 | 5 => StrV::Table(g.u8()),
                    6 => StrV::Long,
                    _ => StrV::Null,
                };
                (v, s)
            })),
            15 | 16 => {
                let ty = [Ty::Real, Ty::Integer, Ty::Boolean, Ty::String][(self.u8() % 4) as usize];
                Op::Get(ty, self.list(Self::var))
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
