//! Versioned, checksummed checkpoint files (postcard payloads).
//!
//! Layout, all integers little-endian:
//!
//! | bytes | content |
//! |---|---|
//! | 4 | magic `SLCK` |
//! | 2 | format version ([`VERSION`]) |
//! | 4 | kind tag, e.g. `QTAB` (Q-table run), `DPPO` (DP policy) |
//! | 8 | payload length |
//! | n | payload (postcard) |
//! | 8 | FNV-1a 64 of the payload |
//!
//! Every way a file can be wrong gets its own message naming the file: not a checkpoint,
//! another kind, another version, truncated, corrupt, undecodable.

use anyhow::{Context, Result, bail};
use serde::{Serialize, de::DeserializeOwned};
use soccerlab_core::trace::Fnv64;
use std::path::Path;

/// Magic number of every checkpoint.
pub const MAGIC: [u8; 4] = *b"SLCK";
/// Format version this build writes and reads.
pub const VERSION: u16 = 1;
const HEAD: usize = 4 + 2 + 4 + 8;

/// Kinds whose payload layout changed: (the old tag, the tag that replaced it, what
/// changed). Payloads are postcard, which is not self-describing, so a layout change gets a
/// new tag and a file of the old one is refused by name instead of being misread.
pub const RETIRED: &[([u8; 4], [u8; 4], &str)] = &[
    (
        *b"PENR",
        *b"PNR3",
        "a Pen Football run state written before training on drills and feudal policies",
    ),
    (
        *b"PNR2",
        *b"PNR3",
        "a Pen Football run state written before feudal policies (the configuration gained `policy` and `feudal`, the state the goal windows)",
    ),
];

fn checksum(bytes: &[u8]) -> u64 {
    let mut h = Fnv64::new();
    h.write(bytes);
    h.finish()
}

/// Encodes a checkpoint in memory.
pub fn encode<T: Serialize>(kind: [u8; 4], value: &T) -> Result<Vec<u8>> {
    let payload = postcard::to_allocvec(value).context("encoding checkpoint")?;
    Ok(frame(kind, &payload))
}

/// Frames an encoded `payload` as a checkpoint of `kind` (header, payload, checksum).
pub fn frame(kind: [u8; 4], payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEAD + payload.len() + 8);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&kind);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    out.extend_from_slice(&checksum(payload).to_le_bytes());
    out
}

/// Decodes a checkpoint from memory; `name` is used in errors.
pub fn decode<T: DeserializeOwned>(bytes: &[u8], kind: [u8; 4], name: &str) -> Result<T> {
    if bytes.len() < 4 || bytes[..4] != MAGIC {
        bail!("{name} is not a soccerlab checkpoint (bad magic number)");
    }
    if bytes.len() < HEAD {
        bail!("{name} is truncated (header incomplete)");
    }
    let version = u16::from_le_bytes([bytes[4], bytes[5]]);
    if version != VERSION {
        bail!("{name} has checkpoint format version {version}; this build reads version {VERSION}");
    }
    let found: [u8; 4] = bytes[6..10].try_into().unwrap();
    if found != kind {
        if let Some((_, _, what)) = RETIRED
            .iter()
            .find(|(old, new, _)| *old == found && *new == kind)
        {
            bail!(
                "{name} is {what} (kind {}); this build reads kind {} and cannot load it: start it again",
                String::from_utf8_lossy(&found),
                String::from_utf8_lossy(&kind)
            );
        }
        bail!(
            "{name} holds a {} checkpoint, expected {}",
            String::from_utf8_lossy(&found),
            String::from_utf8_lossy(&kind)
        );
    }
    let len = u64::from_le_bytes(bytes[10..18].try_into().unwrap());
    let have = (bytes.len() - HEAD).saturating_sub(8) as u64;
    if bytes.len() < HEAD + 8 || have < len {
        bail!("{name} is truncated (payload of {len} bytes announced, {have} present)");
    }
    if have > len {
        bail!(
            "{name} is corrupt ({} unexpected bytes after the payload)",
            have - len
        );
    }
    let payload = &bytes[HEAD..HEAD + len as usize];
    let sum = u64::from_le_bytes(bytes[HEAD + len as usize..].try_into().unwrap());
    if sum != checksum(payload) {
        bail!("{name} is corrupt (checksum mismatch)");
    }
    let (value, rest) = postcard::take_from_bytes(payload)
        .with_context(|| format!("{name}: payload does not decode"))?;
    if !rest.is_empty() {
        bail!(
            "{name} is corrupt ({} bytes inside the payload after its value)",
            rest.len()
        );
    }
    Ok(value)
}

/// Writes a checkpoint atomically.
pub fn save<T: Serialize>(path: &Path, kind: [u8; 4], value: &T) -> Result<()> {
    let bytes = encode(kind, value)?;
    crate::fsutil::write_atomic(path, &bytes)
}

/// Reads a checkpoint.
pub fn load<T: DeserializeOwned>(path: &Path, kind: [u8; 4]) -> Result<T> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    decode(&bytes, kind, &path.display().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_and_names_every_kind_of_damage() {
        let v: Vec<f32> = vec![1.0, 2.5, -3.0];
        let bytes = encode(*b"TEST", &v).unwrap();
        assert_eq!(decode::<Vec<f32>>(&bytes, *b"TEST", "f").unwrap(), v);
        let err = |b: &[u8], k: [u8; 4]| decode::<Vec<f32>>(b, k, "f").unwrap_err().to_string();
        assert!(err(b"\x89PNG\r\n\x1a\n", *b"TEST").contains("not a soccerlab checkpoint"));
        assert!(err(&bytes, *b"QTAB").contains("holds a TEST checkpoint, expected QTAB"));
        assert!(err(&bytes[..bytes.len() - 5], *b"TEST").contains("truncated"));
        let mut v2 = bytes.clone();
        v2[4] = 9;
        assert!(err(&v2, *b"TEST").contains("version 9"));
        let mut c = bytes.clone();
        c[HEAD + 1] ^= 1;
        assert!(err(&c, *b"TEST").contains("checksum"));
        // A payload with bytes after its value, under a valid checksum.
        let mut payload = postcard::to_allocvec(&v).unwrap();
        payload.extend_from_slice(b"junk");
        let mut t = bytes[..10].to_vec();
        t.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        t.extend_from_slice(&payload);
        t.extend_from_slice(&checksum(&payload).to_le_bytes());
        assert!(err(&t, *b"TEST").contains("4 bytes inside the payload after its value"));
    }

    #[test]
    fn a_retired_kind_is_refused_by_name() {
        for (old, new, what) in RETIRED {
            let bytes = encode(*old, &vec![1.0f32]).unwrap();
            let e = decode::<Vec<f32>>(&bytes, *new, "f")
                .unwrap_err()
                .to_string();
            assert!(e.contains(what) && e.contains("start it again"), "{e}");
        }
    }
}
