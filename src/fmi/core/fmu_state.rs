//! FMU state (FMI 2.0.4, section 2.1.8): what a saved state holds, and its serialized form.
//!
//! A [`Snapshot`] is everything that determines the instance's future: its time, its own
//! [`Clock`], stop time, state-machine state, the status of the last step, and the whole model
//! (parameters, inputs and their time derivatives, continuous states, integrator memory:
//! step-size history, Jacobian and its age, the step in flight). Outputs are not saved: they
//! are a pure function of the model
//! ([`FmuModel::calculate`]) and are recomputed lazily after a restore, so the lazy-output flag
//! is simply set. Logging settings are the
//! host's configuration, not the simulation's state, and are left as they are.
//!
//! # Serialized form (format version 9, [`FORMAT_VERSION`])
//!
//! Pointer-free, little-endian, the same on every platform:
//!
//! | offset | size | content                                                        |
//! |--------|------|----------------------------------------------------------------|
//! | 0      | 8    | magic `RSFMI2ST`                                               |
//! | 8      | 4    | format version, u32                                            |
//! | 12     | 8    | total length in bytes (header included), u64                   |
//! | 20     | 8    | FNV-1a 64 checksum of the bytes from offset 28 to the end, u64 |
//! | 28     | ...  | postcard: GUID, model identifier, instance fields, the model   |
//!
//! The GUID must be the model's: it changes whenever the interface does, so a state of another
//! FMU or of another version of it (whose model may have other fields) is refused rather than
//! misread; it is read first, so the refusal says whose state it is. The checksum catches truncation and accidental corruption (a flipped bit in a float
//! would otherwise decode into a valid but different state); it is not a defence against a
//! crafted blob, which [`FmuModel::check_restored`] and the instance checks bound instead. A
//! buffer longer than the blob is accepted if the bytes after it are zero (what
//! `fmi2SerializeFMUstate` writes into an oversized buffer).

use super::calling_sequence::{State, States};
use super::logging::Status;
use crate::fmi::model::FmuModel;
use serde::{Deserialize, Serialize};

pub const MAGIC: [u8; 8] = *b"RSFMI2ST";
pub const FORMAT_VERSION: u32 = 9;
pub const HEADER_LEN: usize = 28;

/// The FMU's own time: the start time plus every step size it was given, summed exactly
/// (Knuth's two-sum keeps the rounding error in `lo`), so that after `n` steps of `h` it is
/// `start + n h` rounded once, without drift. A step runs from [`Clock::now`], not from the
/// host's currentCommunicationPoint, which fmi2DoStep only checks against `time` within a
/// tolerance: hosts name the same point by floats an ulp apart (`t += h`, `i * h`, a clock
/// restarted at a restored state's time), and the model's future must not depend on which.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Clock {
    hi: f64,
    lo: f64,
}

impl Clock {
    pub fn at(t: f64) -> Self {
        Clock { hi: t, lo: 0.0 }
    }

    /// The time, rounded to `f64`.
    pub fn now(self) -> f64 {
        self.hi
    }

    pub fn advance(&mut self, h: f64) {
        let s = self.hi + h;
        let b = s - self.hi;
        let err = (self.hi - (s - b)) + (h - b);
        let lo = self.lo + err;
        self.hi = s + lo;
        self.lo = lo - (self.hi - s);
    }

    fn is_finite(self) -> bool {
        self.hi.is_finite() && self.lo.is_finite()
    }
}

/// The part of an instance of `M` that an FMU state saves, kept as one value: the instance
/// holds its live one, an FMU-state handle points to a copy (type-erased). Saving is `clone`,
/// overwriting a saved state and restoring are `clone_from`, so a new field is saved, restored
/// and serialized (`BodyOut`/`BodyIn`) without a fourth copy of the field list.
#[derive(Debug)]
pub struct Snapshot<M> {
    /// The communication point the host is at (what fmi2DoStep checks and reports).
    pub time: f64,
    /// The time the model steps from.
    pub clock: Clock,
    pub stop_time: Option<f64>,
    pub state: State,
    pub last_step_status: Status,
    pub model: M,
}

impl<M: Clone> Clone for Snapshot<M> {
    fn clone(&self) -> Self {
        Snapshot {
            model: self.model.clone(),
            ..*self
        }
    }

    /// Reuses what the model's old copy allocated (the hot path of a master that saves a
    /// state every step into the same handle).
    fn clone_from(&mut self, source: &Self) {
        let Snapshot {
            time,
            clock,
            stop_time,
            state,
            last_step_status,
            model,
        } = source;
        (self.time, self.clock, self.stop_time) = (*time, *clock, *stop_time);
        (self.state, self.last_step_status) = (*state, *last_step_status);
        self.model.clone_from(model);
    }
}

impl<M> Snapshot<M> {
    /// A freshly instantiated (or reset) instance's values.
    pub fn start(model: M) -> Self {
        Snapshot {
            time: 0.0,
            clock: Clock::at(0.0),
            stop_time: None,
            state: State::Instantiated,
            last_step_status: Status::Ok,
            model,
        }
    }
}

/// The postcard body, written from references (no clone of the model).
#[derive(Serialize)]
struct BodyOut<'a, M> {
    guid: &'a str,
    model_identifier: &'a str,
    time: f64,
    clock: Clock,
    stop_time: Option<f64>,
    state: u16,
    last_step_discarded: bool,
    model: &'a M,
}

/// The body's first fields, read before the rest: a state of another model would not decode
/// as this one's.
#[derive(Deserialize)]
struct Head {
    guid: String,
    model_identifier: String,
}

/// The rest of the body, read once the head says it is this model's (field order is the wire
/// order).
#[derive(Deserialize)]
struct BodyIn<M> {
    time: f64,
    clock: Clock,
    stop_time: Option<f64>,
    state: u16,
    last_step_discarded: bool,
    model: M,
}

/// FNV-1a, 64 bit: the checksum at offset 20.
pub fn checksum(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The state of `bits` if it is one of `savable` (those in which the standard allows getting
/// an FMU state).
fn state_from_bits(bits: u16, savable: States) -> Option<State> {
    State::ALL
        .into_iter()
        .find(|s| *s as u16 == bits && savable.contains(*s))
}

impl<M: FmuModel> Snapshot<M> {
    /// The serialized form, carrying the model's `guid`.
    pub fn encode(&self, guid: &str) -> Result<Vec<u8>, String> {
        let body = BodyOut {
            guid,
            model_identifier: M::MODEL_IDENTIFIER,
            time: self.time,
            clock: self.clock,
            stop_time: self.stop_time,
            state: self.state as u16,
            last_step_discarded: self.last_step_status == Status::Discard,
            model: &self.model,
        };
        let mut out = vec![0u8; HEADER_LEN];
        out = postcard::to_extend(&body, out).map_err(|e| format!("cannot encode: {e}"))?;
        let len = out.len() as u64;
        let sum = checksum(&out[HEADER_LEN..]);
        out[0..8].copy_from_slice(&MAGIC);
        out[8..12].copy_from_slice(&FORMAT_VERSION.to_le_bytes());
        out[12..20].copy_from_slice(&len.to_le_bytes());
        out[20..28].copy_from_slice(&sum.to_le_bytes());
        Ok(out)
    }

    /// Reads a serialized state of the model of `guid`, saved in one of the `savable` states;
    /// every way the bytes can be wrong is an `Err` saying which.
    pub fn decode(bytes: &[u8], guid: &str, savable: States) -> Result<Self, String> {
        if bytes.len() < HEADER_LEN {
            return Err(format!(
                "{} bytes is too short for a serialized FMU state (its header alone is {HEADER_LEN})",
                bytes.len()
            ));
        }
        if bytes[0..8] != MAGIC {
            return Err(format!(
                "not a serialized FMU state of this FMU: it starts with {:02x?}, not the magic \"RSFMI2ST\"",
                &bytes[0..8]
            ));
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if version != FORMAT_VERSION {
            return Err(format!(
                "serialized FMU state format version {version}; this build reads version {FORMAT_VERSION}"
            ));
        }
        let len = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
        if len < HEADER_LEN as u64 || len > bytes.len() as u64 {
            return Err(format!(
                "serialized FMU state is truncated or its length field corrupt: {} bytes given, the header says {len}",
                bytes.len()
            ));
        }
        let len = len as usize;
        if bytes[len..].iter().any(|&b| b != 0) {
            return Err(format!(
                "serialized FMU state of {len} bytes is followed by {} bytes that are not zero",
                bytes.len() - len
            ));
        }
        let want = u64::from_le_bytes(bytes[20..28].try_into().expect("8 bytes"));
        let got = checksum(&bytes[HEADER_LEN..len]);
        if want != got {
            return Err(format!(
                "serialized FMU state is corrupt: checksum {got:016x}, the header says {want:016x}"
            ));
        }
        let body = &bytes[HEADER_LEN..len];
        let undecodable =
            |e: postcard::Error| format!("serialized FMU state cannot be decoded: {e}");
        let (head, body): (Head, &[u8]) = postcard::take_from_bytes(body).map_err(undecodable)?;
        if head.guid != guid {
            return Err(format!(
                "serialized FMU state is a state of FMU {} (GUID {}), not of this one ({}, GUID {guid}): another FMU, or another version of it",
                head.model_identifier,
                head.guid,
                M::MODEL_IDENTIFIER
            ));
        }
        let (body, rest): (BodyIn<M>, &[u8]) =
            postcard::take_from_bytes(body).map_err(undecodable)?;
        if !rest.is_empty() {
            return Err(format!(
                "serialized FMU state has {} undecoded bytes at its end",
                rest.len()
            ));
        }
        let Some(state) = state_from_bits(body.state, savable) else {
            return Err(format!(
                "serialized FMU state holds an invalid state-machine state ({:#x})",
                body.state
            ));
        };
        if !(body.time.is_finite() && body.clock.is_finite())
            || body.stop_time.is_some_and(|s| !s.is_finite())
        {
            return Err("serialized FMU state holds a non-finite time or stop time".to_string());
        }
        body.model
            .check_restored()
            .map_err(|e| format!("serialized FMU state is inconsistent: {e}"))?;
        Ok(Snapshot {
            time: body.time,
            clock: body.clock,
            stop_time: body.stop_time,
            state,
            last_step_status: if body.last_step_discarded {
                Status::Discard
            } else {
                Status::Ok
            },
            model: body.model,
        })
    }
}
