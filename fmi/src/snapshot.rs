//! Saved FMU states and their byte serialization.
//!
//! Layout (little endian): magic `HLPVSTAT` (8), format version u32, total length u64,
//! GUID length u32 + GUID bytes, state code u8, time f64, start time f64, stop time flag u8 +
//! f64, value count u32 + values f64, state count u32 + states f64, SHA-256 of everything
//! before it (32). Deserialization checks all of it (and the GUID against the instance).

use sha2::{Digest, Sha256};

use crate::fsm::State;

/// Magic of serialized states.
pub const MAGIC: &[u8; 8] = b"HLPVSTAT";
/// Version of the serialized layout.
pub const VERSION: u32 = 1;

/// Everything that defines where an instance is (not the caches, which are derived).
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    pub guid: String,
    pub state: State,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    /// Values of the settable variables (inputs and parameters), in table order.
    pub values: Vec<f64>,
    /// The continuous state.
    pub x: Vec<f64>,
}

impl Snapshot {
    /// Serialize.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut b = Vec::new();
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&VERSION.to_le_bytes());
        b.extend_from_slice(&0u64.to_le_bytes()); // length, patched below
        b.extend_from_slice(&(self.guid.len() as u32).to_le_bytes());
        b.extend_from_slice(self.guid.as_bytes());
        b.push(self.state.code());
        b.extend_from_slice(&self.time.to_le_bytes());
        b.extend_from_slice(&self.start_time.to_le_bytes());
        b.push(u8::from(self.stop_time.is_some()));
        b.extend_from_slice(&self.stop_time.unwrap_or(0.0).to_le_bytes());
        for v in [&self.values, &self.x] {
            b.extend_from_slice(&(v.len() as u32).to_le_bytes());
            for x in v.iter() {
                b.extend_from_slice(&x.to_le_bytes());
            }
        }
        let total = (b.len() + 32) as u64;
        b[12..20].copy_from_slice(&total.to_le_bytes());
        let digest = Sha256::digest(&b);
        b.extend_from_slice(&digest);
        b
    }

    /// Parse and validate (magic, version, length, checksum, layout).
    pub fn from_bytes(bytes: &[u8]) -> Result<Snapshot, String> {
        if bytes.len() < 20 + 32 || &bytes[..8] != MAGIC {
            return Err("not a serialized state of this FMU (bad magic or too short)".into());
        }
        let mut r = Reader { b: bytes, at: 8 };
        let version = r.u32()?;
        if version != VERSION {
            return Err(format!(
                "serialized state version {version}, this FMU reads {VERSION}"
            ));
        }
        let total = r.u64()?;
        if total != bytes.len() as u64 {
            return Err(format!(
                "length field {total} but {} bytes given",
                bytes.len()
            ));
        }
        let body = &bytes[..bytes.len() - 32];
        if Sha256::digest(body).as_slice() != &bytes[bytes.len() - 32..] {
            return Err("checksum mismatch (corrupted serialized state)".into());
        }
        let glen = r.u32()? as usize;
        let guid = String::from_utf8(r.take(glen)?.to_vec())
            .map_err(|_| "GUID is not UTF-8".to_string())?;
        let state = State::from_code(r.u8()?).ok_or("invalid state code")?;
        let time = r.f64()?;
        let start_time = r.f64()?;
        let has_stop = r.u8()?;
        let stop = r.f64()?;
        let mut vecs = Vec::new();
        for _ in 0..2 {
            let n = r.u32()? as usize;
            if n > 1 << 20 {
                return Err("implausible vector length".into());
            }
            let mut v = Vec::with_capacity(n);
            for _ in 0..n {
                v.push(r.f64()?);
            }
            vecs.push(v);
        }
        if r.at != body.len() {
            return Err("trailing bytes before the checksum".into());
        }
        let x = vecs.pop().expect("two vectors");
        let values = vecs.pop().expect("two vectors");
        if !(time.is_finite() && start_time.is_finite())
            || x.iter().chain(&values).any(|v| !v.is_finite())
        {
            return Err("non-finite value in serialized state".into());
        }
        Ok(Snapshot {
            guid,
            state,
            time,
            start_time,
            stop_time: (has_stop != 0).then_some(stop),
            values,
            x,
        })
    }
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let s = self
            .b
            .get(self.at..self.at + n)
            .ok_or_else(|| "serialized state truncated".to_string())?;
        self.at += n;
        Ok(s)
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }
    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_corruption() {
        let s = Snapshot {
            guid: "{abc}".into(),
            state: State::StepComplete,
            time: 1.25,
            start_time: 0.0,
            stop_time: Some(10.0),
            values: vec![1.0, -0.5],
            x: vec![0.1, 0.2, 0.3],
        };
        let b = s.to_bytes();
        assert_eq!(Snapshot::from_bytes(&b).unwrap(), s);
        let mut bad = b.clone();
        bad[30] ^= 1;
        assert!(Snapshot::from_bytes(&bad).unwrap_err().contains("checksum"));
        assert!(Snapshot::from_bytes(&b[..b.len() - 1]).is_err());
        let mut m = b.clone();
        m[0] = b'X';
        assert!(Snapshot::from_bytes(&m).unwrap_err().contains("magic"));
    }
}
