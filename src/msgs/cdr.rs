//! CDR payloads as ROS 2 puts them on the wire and in rosbag2: a 4-byte encapsulation header
//! (`00 01 00 00` little-endian, `00 00 00 00` big-endian; the last two bytes are options) and
//! the plain-CDR body, aligned from the first byte after the header.

use byteorder::{BigEndian, LittleEndian};
use serde::{de::DeserializeOwned, Serialize};

/// Why a CDR payload could not be encoded or decoded.
#[derive(Debug, thiserror::Error)]
pub enum CdrError {
    /// Fewer than the 4 bytes of the encapsulation header.
    #[error("CDR payload of {len} bytes is shorter than the 4-byte encapsulation header")]
    TooShort {
        /// Payload length, bytes.
        len: usize,
    },
    /// An encapsulation kind other than plain CDR (`00 00` big-endian, `00 01` little-endian).
    #[error("unsupported CDR encapsulation kind {0:02x} {1:02x} (only plain CDR 00 00 / 00 01)")]
    UnsupportedEncapsulation(u8, u8),
    /// The body does not match the message layout (truncated, bad bool, bad UTF-8, ...).
    #[error("malformed CDR body: {0}")]
    Body(#[from] cdr_encoding::Error),
}

/// Serializes `msg` as little-endian CDR with the `00 01 00 00` header (what rosbag2 and every
/// ROS 2 RMW on x86/ARM write).
pub fn encode_cdr<T: Serialize>(msg: &T) -> Vec<u8> {
    let mut out = vec![0x00, 0x01, 0x00, 0x00];
    // Writing into a Vec cannot fail, and our message types only use CDR-representable serde
    // shapes (no maps, no unsized sequences), so the serializer has no error path left.
    cdr_encoding::to_writer::<T, LittleEndian, _>(&mut out, msg)
        .expect("CDR serialization of a message type into a Vec cannot fail");
    out
}

/// Serializes `msg` as big-endian CDR with the `00 00 00 00` header (for tests of readers).
pub fn encode_cdr_be<T: Serialize>(msg: &T) -> Vec<u8> {
    let mut out = vec![0x00, 0x00, 0x00, 0x00];
    cdr_encoding::to_writer::<T, BigEndian, _>(&mut out, msg)
        .expect("CDR serialization of a message type into a Vec cannot fail");
    out
}

/// Decodes a CDR payload (with its encapsulation header, either byte order). Trailing bytes
/// after the message (alignment padding some writers add) are ignored.
pub fn decode_cdr<T: DeserializeOwned>(payload: &[u8]) -> Result<T, CdrError> {
    if payload.len() < 4 {
        return Err(CdrError::TooShort { len: payload.len() });
    }
    let body = &payload[4..];
    match (payload[0], payload[1]) {
        (0x00, 0x01) => Ok(cdr_encoding::from_bytes::<T, LittleEndian>(body)?.0),
        (0x00, 0x00) => Ok(cdr_encoding::from_bytes::<T, BigEndian>(body)?.0),
        (a, b) => Err(CdrError::UnsupportedEncapsulation(a, b)),
    }
}

/// Serde helpers for fixed-size `[f64; N]` arrays (serde derives only up to 32 elements). CDR
/// writes a fixed array as its elements without a length prefix, i.e. as a tuple.
pub mod fixed_array {
    use serde::de::{Deserializer, Error, SeqAccess, Visitor};
    use serde::ser::{SerializeTuple, Serializer};

    /// Serializes `[f64; N]` as an N-tuple.
    pub fn serialize<S: Serializer, const N: usize>(v: &[f64; N], s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(N)?;
        for x in v {
            t.serialize_element(x)?;
        }
        t.end()
    }

    /// Deserializes `[f64; N]` from an N-tuple.
    pub fn deserialize<'de, D: Deserializer<'de>, const N: usize>(
        d: D,
    ) -> Result<[f64; N], D::Error> {
        struct V<const N: usize>;
        impl<'de, const N: usize> Visitor<'de> for V<N> {
            type Value = [f64; N];
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(f, "an array of {N} float64")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[f64; N], A::Error> {
                let mut out = [0.0; N];
                for (i, slot) in out.iter_mut().enumerate() {
                    *slot = seq
                        .next_element()?
                        .ok_or_else(|| A::Error::invalid_length(i, &self))?;
                }
                Ok(out)
            }
        }
        d.deserialize_tuple(N, V::<N>)
    }
}
