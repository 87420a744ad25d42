//! Byte layout of a serialized FMU state: a header the layer owns, then the model (bincode
//! of the model's serde form). Little-endian; f64 as raw bits so a round trip is
//! bit-identical. A restored state is checked field by field before it is accepted: a
//! host may hand over any bytes.

use crate::instance::{mask, Clock, Snapshot, State};
use crate::model::{Model, ModelError};
use bincode::Options;

const MAGIC: &[u8; 8] = b"FMI2RSv2";
/// Longest GUID or version tag accepted (both are short strings of the model's INFO).
const MAX_TAG: usize = 256;

/// Why a serialized state was refused. Each names the field and the value found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StateError {
    #[error("serialized state truncated at byte {at} reading {field} ({len} bytes in all)")]
    Truncated {
        at: usize,
        field: &'static str,
        len: usize,
    },
    #[error("not a serialized state of this FMU (magic = {0:?})")]
    Magic(String),
    #[error("{field} = '{found}', this FMU has '{expected}'")]
    Tag {
        field: &'static str,
        found: String,
        expected: &'static str,
    },
    #[error("{field} = {value}: {reason}")]
    Field {
        field: &'static str,
        value: String,
        reason: &'static str,
    },
    #[error("{0} trailing bytes after the state")]
    Trailing(usize),
    #[error("model state: {0}")]
    Model(String),
    #[error("model state refused: {0}")]
    ModelCheck(#[from] ModelError),
}

fn field(field: &'static str, value: impl std::fmt::Display, reason: &'static str) -> StateError {
    StateError::Field {
        field,
        value: value.to_string(),
        reason,
    }
}

/// The model's part of a serialized state (bincode of its serde form).
pub fn encode_model<M: Model>(model: &M) -> Result<Vec<u8>, StateError> {
    bincode::serialize(model).map_err(|e| StateError::Model(e.to_string()))
}

/// Decodes the model's part of a serialized state, then runs the model's own check.
pub fn decode_model<M: Model>(bytes: &[u8]) -> Result<M, StateError> {
    // The same encoding as `bincode::serialize`, but bounded by the bytes at hand, so a
    // crafted length cannot make the decoder allocate beyond them.
    let model: M = bincode::DefaultOptions::new()
        .with_fixint_encoding()
        .with_limit(bytes.len() as u64)
        .reject_trailing_bytes()
        .deserialize(bytes)
        .map_err(|e| StateError::Model(e.to_string()))?;
    model.check_restored()?;
    Ok(model)
}

pub fn serialize<M: Model>(s: &Snapshot<M>) -> Result<Vec<u8>, StateError> {
    let guid = M::INFO.guid.as_bytes();
    let version = M::INFO.version.as_bytes();
    let model = encode_model(&s.model)?;
    let mut out = Vec::with_capacity(80 + guid.len() + version.len() + model.len());
    out.extend_from_slice(MAGIC);
    for tag in [guid, version] {
        out.extend_from_slice(&(tag.len() as u32).to_le_bytes());
        out.extend_from_slice(tag);
    }
    out.extend_from_slice(&(s.state as u16).to_le_bytes());
    for x in [s.clock.base, s.clock.step] {
        out.extend_from_slice(&x.to_bits().to_le_bytes());
    }
    out.extend_from_slice(&s.clock.k.to_le_bytes());
    out.extend_from_slice(&s.start_time.to_bits().to_le_bytes());
    out.push(s.stop_time.is_some() as u8);
    out.extend_from_slice(&s.stop_time.unwrap_or(0.0).to_bits().to_le_bytes());
    out.extend_from_slice(&s.last_successful_time.to_bits().to_le_bytes());
    out.push(s.terminated as u8);
    out.extend_from_slice(&(model.len() as u64).to_le_bytes());
    out.extend_from_slice(&model);
    Ok(out)
}

struct Reader<'a> {
    data: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, field: &'static str) -> Result<&'a [u8], StateError> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.data.len());
        let Some(end) = end else {
            return Err(StateError::Truncated {
                at: self.at,
                field,
                len: self.data.len(),
            });
        };
        let s = &self.data[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn array<const N: usize>(&mut self, field: &'static str) -> Result<[u8; N], StateError> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N, field)?);
        Ok(a)
    }
    fn u64(&mut self, field: &'static str) -> Result<u64, StateError> {
        Ok(u64::from_le_bytes(self.array(field)?))
    }
    fn f64(&mut self, field: &'static str) -> Result<f64, StateError> {
        Ok(f64::from_bits(self.u64(field)?))
    }
    fn flag(&mut self, field: &'static str) -> Result<bool, StateError> {
        match self.array::<1>(field)?[0] {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(self::field(field, b, "must be 0 or 1")),
        }
    }
    fn tag(&mut self, field: &'static str, expected: &'static str) -> Result<(), StateError> {
        let n = u32::from_le_bytes(self.array(field)?) as usize;
        if n > MAX_TAG {
            return Err(self::field(field, format!("{n} bytes long"), "too long"));
        }
        let found = self.take(n, field)?;
        if found != expected.as_bytes() {
            return Err(StateError::Tag {
                field,
                found: String::from_utf8_lossy(found).into_owned(),
                expected,
            });
        }
        Ok(())
    }
}

fn finite(name: &'static str, x: f64) -> Result<f64, StateError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(field(name, x, "must be finite"))
    }
}

/// The states a snapshot can be taken in by this layer: `fmi2GetFMUstate`'s legal states
/// minus stepCanceled (steps are synchronous, so it never occurs).
const RESTORABLE: u16 = mask::FMU_STATE & !(State::StepCanceled as u16);

pub fn deserialize<M: Model>(data: &[u8]) -> Result<Snapshot<M>, StateError> {
    let mut r = Reader { data, at: 0 };
    let magic = r.take(MAGIC.len(), "magic")?;
    if magic != MAGIC {
        return Err(StateError::Magic(
            String::from_utf8_lossy(magic).into_owned(),
        ));
    }
    r.tag("guid", M::INFO.guid)?;
    r.tag("version", M::INFO.version)?;
    let bits = u16::from_le_bytes(r.array("status")?);
    let state = State::ALL
        .into_iter()
        .find(|s| *s as u16 == bits)
        .ok_or_else(|| field("status", bits, "is no instance state"))?;
    if state as u16 & RESTORABLE == 0 {
        return Err(field(
            "status",
            state.name(),
            "is not a state an FMU state can be taken in",
        ));
    }
    let clock = Clock {
        base: finite("clock base time", r.f64("clock base time")?)?,
        step: finite("clock step size", r.f64("clock step size")?)?,
        k: r.u64("clock step count")?,
    };
    let start_time = finite("start time", r.f64("start time")?)?;
    let has_stop = r.flag("stop time defined")?;
    let stop = r.f64("stop time")?;
    let last_successful_time = finite("last successful time", r.f64("last successful time")?)?;
    let terminated = r.flag("terminated")?;
    let len = r.u64("model state length")?;
    let len = usize::try_from(len).map_err(|_| field("model state length", len, "too long"))?;
    let model_bytes = r.take(len, "model state")?;
    if r.at != data.len() {
        return Err(StateError::Trailing(data.len() - r.at));
    }
    // The step counter and the times must be a history this layer could have produced.
    if (clock.k == 0) != (clock.step == 0.0) || clock.step < 0.0 {
        return Err(field(
            "clock step size",
            format!("{} with {} steps", clock.step, clock.k),
            "must be 0 before the first step and positive after it",
        ));
    }
    if clock.k >= Clock::MAX_STEPS {
        return Err(field(
            "clock step count",
            clock.k,
            "is beyond the exact range of step counts (2^53)",
        ));
    }
    if clock.k > 0 && matches!(state, State::Instantiated | State::InitializationMode) {
        return Err(field(
            "clock step count",
            clock.k,
            "must be 0 before initialization is done",
        ));
    }
    let now = clock.now();
    if !now.is_finite() || clock.base < start_time {
        return Err(field(
            "clock base time",
            clock.base,
            "must be finite and not before the start time",
        ));
    }
    let stop_time = if has_stop {
        let stop = finite("stop time", stop)?;
        if stop < start_time || now > stop + Clock::REL_TOL * clock.step {
            return Err(field(
                "stop time",
                stop,
                "must not be before the start time or the current time",
            ));
        }
        Some(stop)
    } else {
        None
    };
    if terminated {
        if !matches!(state, State::StepFailed | State::Terminated | State::Error)
            || last_successful_time < now
        {
            return Err(field(
                "terminated",
                format!(
                    "true in state {} at t = {last_successful_time}",
                    state.name()
                ),
                "only after a discarded step, at or after the current time",
            ));
        }
    } else if last_successful_time.to_bits() != now.to_bits() {
        return Err(field(
            "last successful time",
            last_successful_time,
            "must equal the current time unless a step was discarded",
        ));
    }
    let model = decode_model::<M>(model_bytes)?;
    Ok(Snapshot {
        model,
        state,
        clock,
        start_time,
        stop_time,
        last_successful_time,
        terminated,
    })
}
