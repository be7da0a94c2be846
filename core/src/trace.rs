//! Digests and golden-trajectory records.
//!
//! Digests are 64-bit FNV-1a (Fowler, Noll and Vo; the published offset basis
//! `0xcbf29ce484222325` and prime `0x100000001b3`) over little-endian bytes in index order,
//! so the same state hashes the same on every target (DESIGN.md, contract 5). Floats are
//! hashed by their bit patterns. No `usize` ever enters a digest.
//!
//! A fixture file is a [`Header`] followed by [`StepRecord`]s, each encoded with postcard
//! one after the other, decoded one at a time with `postcard::take_from_bytes` so replay
//! needs no allocation. The readable text form is written by the CLI host from the same
//! records.

use serde::{Deserialize, Serialize};

/// 64-bit FNV-1a.
///
/// ```
/// use soccerlab_core::trace::Fnv64;
/// let mut h = Fnv64::new();
/// h.write(b"a");
/// assert_eq!(h.finish(), 0xaf63dc4c8601ec8c); // published FNV-1a test vector
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Fnv64(u64);

impl Default for Fnv64 {
    fn default() -> Self {
        Self::new()
    }
}

impl Fnv64 {
    /// The FNV-1a 64-bit offset basis.
    pub const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    /// The FNV-1a 64-bit prime.
    pub const PRIME: u64 = 0x0000_0100_0000_01b3;

    /// A hasher at the offset basis.
    pub const fn new() -> Self {
        Fnv64(Self::OFFSET)
    }

    /// Feeds bytes.
    #[inline]
    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(Self::PRIME);
        }
    }

    /// Feeds one byte.
    #[inline]
    pub fn u8(&mut self, v: u8) {
        self.write(&[v]);
    }

    /// Feeds a `u16`, little-endian.
    #[inline]
    pub fn u16(&mut self, v: u16) {
        self.write(&v.to_le_bytes());
    }

    /// Feeds a `u32`, little-endian.
    #[inline]
    pub fn u32(&mut self, v: u32) {
        self.write(&v.to_le_bytes());
    }

    /// Feeds an `i32`, little-endian.
    #[inline]
    pub fn i32(&mut self, v: i32) {
        self.write(&v.to_le_bytes());
    }

    /// Feeds a `u64`, little-endian.
    #[inline]
    pub fn u64(&mut self, v: u64) {
        self.write(&v.to_le_bytes());
    }

    /// Feeds an `f32` by its bit pattern.
    #[inline]
    pub fn f32(&mut self, v: f32) {
        self.u32(v.to_bits());
    }

    /// Feeds a slice of `f32` in index order.
    pub fn f32s(&mut self, v: &[f32]) {
        for &x in v {
            self.f32(x);
        }
    }

    /// The digest.
    pub const fn finish(&self) -> u64 {
        self.0
    }
}

/// Digest of a slice of `f32` (a Q-table, a parameter vector).
pub fn digest_f32s(values: &[f32]) -> u64 {
    let mut h = Fnv64::new();
    h.f32s(values);
    h.finish()
}

/// Magic number at the start of every fixture file: "SLFX".
pub const FIXTURE_MAGIC: [u8; 4] = *b"SLFX";
/// Version of the fixture format; bump it when [`Header`] or [`StepRecord`] change.
pub const FIXTURE_VERSION: u16 = 1;
use crate::env::MAX_AGENTS;

/// The first record of a fixture file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Always [`FIXTURE_MAGIC`].
    pub magic: [u8; 4],
    /// Always [`FIXTURE_VERSION`] for files this build writes.
    pub version: u16,
    /// The scenario name (see [`crate::fixture`]).
    pub scenario: heapless::String<48>,
    /// The scenario's seed.
    pub seed: u64,
    /// Number of step records that follow.
    pub steps: u32,
    /// Digest of the state after the first reset.
    pub initial_digest: u64,
}

/// One step of a golden trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    /// Step index within the file (0-based, counts across episodes).
    pub t: u32,
    /// The action of every agent.
    pub actions: heapless::Vec<u16, MAX_AGENTS>,
    /// The reward of every agent, as `f32` bit patterns (exact comparison).
    pub rewards: heapless::Vec<u32, MAX_AGENTS>,
    /// `Status` bits: 1 = terminated, 2 = truncated.
    pub status: u8,
    /// Digest of the state after the step.
    pub digest: u64,
    /// When the episode ended: the seed of the next episode's reset (0 otherwise).
    pub reset_seed: u64,
}

/// Why a fixture file could not be read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DecodeError {
    /// The file does not start with "SLFX".
    BadMagic,
    /// The file is of another format version.
    Version {
        /// Version in the file.
        found: u16,
        /// Version this build reads.
        expected: u16,
    },
    /// The bytes end inside a record or do not decode.
    Truncated {
        /// Index of the record that failed (0 = header).
        record: u32,
    },
    /// Bytes remain after the last record the header announced.
    TrailingBytes,
}

impl core::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            DecodeError::BadMagic => write!(f, "not a soccerlab fixture (bad magic number)"),
            DecodeError::Version { found, expected } => {
                write!(
                    f,
                    "fixture format version {found}, this build reads version {expected}"
                )
            }
            DecodeError::Truncated { record } => {
                write!(f, "fixture truncated or corrupt at record {record}")
            }
            DecodeError::TrailingBytes => write!(f, "fixture has bytes after its last record"),
        }
    }
}

/// Decodes the header and returns it with the bytes of the step records.
pub fn read_header(bytes: &[u8]) -> Result<(Header, &[u8]), DecodeError> {
    if bytes.len() < 4 || bytes[..4] != FIXTURE_MAGIC {
        return Err(DecodeError::BadMagic);
    }
    let (header, rest): (Header, &[u8]) =
        postcard::take_from_bytes(bytes).map_err(|_| DecodeError::Truncated { record: 0 })?;
    if header.version != FIXTURE_VERSION {
        return Err(DecodeError::Version {
            found: header.version,
            expected: FIXTURE_VERSION,
        });
    }
    Ok((header, rest))
}

/// Decodes the next step record; `index` is used in the error.
pub fn read_step(bytes: &[u8], index: u32) -> Result<(StepRecord, &[u8]), DecodeError> {
    postcard::take_from_bytes(bytes).map_err(|_| DecodeError::Truncated { record: index + 1 })
}

/// Encodes a record into `buf`, returning the bytes written.
pub fn write_record<'b, T: Serialize>(
    record: &T,
    buf: &'b mut [u8],
) -> Result<&'b mut [u8], postcard::Error> {
    postcard::to_slice(record, buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv_matches_published_vectors() {
        assert_eq!(Fnv64::new().finish(), 0xcbf2_9ce4_8422_2325);
        let mut h = Fnv64::new();
        h.write(b"foobar");
        assert_eq!(h.finish(), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn header_round_trips_and_rejects_foreign_bytes() {
        let h = Header {
            magic: FIXTURE_MAGIC,
            version: FIXTURE_VERSION,
            scenario: heapless::String::try_from("x").unwrap(),
            seed: 3,
            steps: 0,
            initial_digest: 9,
        };
        let mut buf = [0u8; 128];
        let n = write_record(&h, &mut buf).unwrap().len();
        let (back, rest) = read_header(&buf[..n]).unwrap();
        assert_eq!(back, h);
        assert!(rest.is_empty());
        assert_eq!(read_header(b"PNG.....").unwrap_err(), DecodeError::BadMagic);
        assert_eq!(
            read_header(&buf[..n - 1]).unwrap_err(),
            DecodeError::Truncated { record: 0 }
        );
    }
}
