//! Byte layout of a serialized FMU state: a header the layer owns, then the model's bytes.
//! Little-endian; f64 as raw bits so a round trip is bit-identical.

use crate::instance::{Clock, Snapshot, State};
use crate::model::Model;

const MAGIC: &[u8; 8] = b"FMI2RSv1";

pub fn serialize<M: Model>(s: &Snapshot<M>) -> Vec<u8> {
    let guid = M::info().guid.as_bytes();
    let model = s.model.serialize_state();
    let mut out = Vec::with_capacity(64 + guid.len() + model.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&(guid.len() as u32).to_le_bytes());
    out.extend_from_slice(guid);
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
    out
}

struct Reader<'a> {
    data: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.data.len());
        let Some(end) = end else {
            return Err(format!(
                "serialized state truncated at byte {} reading {what} ({} bytes in all)",
                self.at,
                self.data.len()
            ));
        };
        let s = &self.data[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u64(&mut self, what: &str) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8, what)?.try_into().unwrap()))
    }
    fn f64(&mut self, what: &str) -> Result<f64, String> {
        Ok(f64::from_bits(self.u64(what)?))
    }
    fn u8(&mut self, what: &str) -> Result<u8, String> {
        Ok(self.take(1, what)?[0])
    }
}

pub fn deserialize<M: Model>(data: &[u8]) -> Result<Snapshot<M>, String> {
    let mut r = Reader { data, at: 0 };
    if r.take(8, "magic")? != MAGIC {
        return Err("not a serialized state of this FMU (bad magic)".into());
    }
    let n = u32::from_le_bytes(r.take(4, "guid length")?.try_into().unwrap()) as usize;
    let guid = r.take(n, "guid")?;
    if guid != M::info().guid.as_bytes() {
        return Err(format!(
            "state belongs to guid '{}', this FMU is '{}'",
            String::from_utf8_lossy(guid),
            M::info().guid
        ));
    }
    let bits = u16::from_le_bytes(r.take(2, "state")?.try_into().unwrap());
    let state = State::ALL
        .into_iter()
        .find(|s| *s as u16 == bits)
        .ok_or_else(|| format!("unknown instance state {bits}"))?;
    let clock = Clock {
        base: r.f64("clock")?,
        step: r.f64("clock")?,
        k: r.u64("clock")?,
    };
    let start_time = r.f64("start time")?;
    let has_stop = r.u8("stop time")? != 0;
    let stop = r.f64("stop time")?;
    let last_successful_time = r.f64("last successful time")?;
    let terminated = r.u8("terminated")? != 0;
    let len = r.u64("model length")? as usize;
    let model_bytes = r.take(len, "model state")?;
    if r.at != data.len() {
        return Err(format!(
            "{} trailing bytes after the state",
            data.len() - r.at
        ));
    }
    Ok(Snapshot {
        model: M::deserialize_state(model_bytes)?,
        state,
        clock,
        start_time,
        stop_time: has_stop.then_some(stop),
        last_successful_time,
        terminated,
    })
}
