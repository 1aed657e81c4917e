//! Saved FMU states and their byte serialization: the framework's part (GUID, state machine,
//! times) and the model's bytes ([`hyperlpv::fmu::FmuModel::state_to_bytes`]).
//!
//! Layout (little endian): magic `HLPVSTAT` (8), format version u32, total length u64,
//! GUID length u32 + GUID bytes, state code u8, time f64, start time f64, stop time flag u8 +
//! f64, the model's bytes (to the checksum), SHA-256 of everything before it (32).
//! Deserialization checks all of the framework's part here; the instance then checks the
//! GUID and lets the model check its bytes.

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
    /// The model's part, as the model wrote it.
    pub model: Vec<u8>,
}

impl Snapshot {
    /// Serialize.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut b = Vec::with_capacity(64 + self.guid.len() + self.model.len());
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
        b.extend_from_slice(&self.model);
        let total = (b.len() + 32) as u64;
        b[12..20].copy_from_slice(&total.to_le_bytes());
        let digest = Sha256::digest(&b);
        b.extend_from_slice(&digest);
        b
    }

    /// Parse and validate the framework's part (magic, version, length, checksum, layout).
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
        let r = &mut Reader { b: body, at: r.at };
        let glen = r.u32()? as usize;
        let guid = String::from_utf8(r.take(glen)?.to_vec())
            .map_err(|_| "GUID is not UTF-8".to_string())?;
        let state = State::from_code(r.u8()?).ok_or("invalid state code")?;
        let time = r.f64()?;
        let start_time = r.f64()?;
        let has_stop = r.u8()?;
        let stop = r.f64()?;
        if !(time.is_finite() && start_time.is_finite()) {
            return Err("non-finite value in serialized state".into());
        }
        Ok(Snapshot {
            guid,
            state,
            time,
            start_time,
            stop_time: (has_stop != 0).then_some(stop),
            model: body[r.at..].to_vec(),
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
            .get(self.at..self.at.saturating_add(n))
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
            model: vec![1, 2, 3, 4, 5],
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
