//! FMU states: a plain-data copy of an instance (values, time, state of the
//! state machine), serialized with serde behind a versioned header that
//! carries the GUID. Nothing in it is a pointer, so a state serialized in
//! one process restores in another — unlike a raw memory copy of the
//! instance, which is what the C Reference FMUs do.

use serde::{Deserialize, Serialize};

use crate::error::{ErrorKind, FmiError};
use crate::state_machine::ModelState;

/// The first bytes of every serialized state.
const MAGIC: &[u8; 8] = b"IMPACTFS";
/// Bumped whenever the layout of [`Snapshot`] changes.
const FORMAT_VERSION: u32 = 1;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    pub guid: String,
    pub state: ModelState,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub terminated_by_model: bool,
    pub outputs_stale: bool,
    /// Values in value-reference order, one vector per base type.
    pub reals: Vec<f64>,
    pub integers: Vec<i32>,
    pub booleans: Vec<bool>,
    pub strings: Vec<String>,
}

impl Snapshot {
    pub fn new(guid: &str, state: ModelState, time: f64) -> Self {
        Snapshot {
            guid: guid.to_string(),
            state,
            time,
            start_time: 0.0,
            stop_time: None,
            terminated_by_model: false,
            outputs_stale: false,
            reals: Vec::new(),
            integers: Vec::new(),
            booleans: Vec::new(),
            strings: Vec::new(),
        }
    }

    /// Header (magic, format version) followed by the bincode body.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut bytes = Vec::with_capacity(64 + 8 * self.reals.len());
        bytes.extend_from_slice(MAGIC);
        bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        bincode::serialize_into(&mut bytes, self).expect("a Snapshot always serializes");
        bytes
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<Self, FmiError> {
        let bad = |reason: String| FmiError::from(ErrorKind::BadState { reason });
        if bytes.len() < 12 || &bytes[..8] != MAGIC {
            return Err(bad("the bytes are not a serialized IMPACT-FMU state".into()));
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if version != FORMAT_VERSION {
            return Err(bad(format!("state format version {version}, this FMU reads version {FORMAT_VERSION}")));
        }
        bincode::deserialize(&bytes[12..]).map_err(|e| bad(format!("corrupt state: {e}")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_bit_exact() {
        let mut s = Snapshot::new("{abc}", ModelState::StepComplete, 0.1 + 0.2);
        s.reals = vec![std::f64::consts::PI, -0.0, 1e-300, f64::MAX];
        s.integers = vec![-3, 7];
        s.booleans = vec![true, false];
        s.strings = vec!["engine.json".into()];
        s.stop_time = Some(10.0);
        let back = Snapshot::from_bytes(&s.to_bytes()).unwrap();
        assert_eq!(back, s);
        assert_eq!(back.time.to_bits(), s.time.to_bits());
        assert_eq!(back.reals[1].to_bits(), (-0.0f64).to_bits());
    }

    #[test]
    fn foreign_and_truncated_bytes_are_refused() {
        assert!(Snapshot::from_bytes(b"hello world!!").is_err());
        let bytes = Snapshot::new("{x}", ModelState::StepComplete, 1.0).to_bytes();
        assert!(Snapshot::from_bytes(&bytes[..bytes.len() - 3]).is_err());
        let mut wrong_version = bytes.clone();
        wrong_version[8] = 99;
        let e = Snapshot::from_bytes(&wrong_version).unwrap_err().to_string();
        assert!(e.contains("version 99"), "{e}");
    }
}
