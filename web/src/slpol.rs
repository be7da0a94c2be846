//! Reading a policy file (`.slpol`, checkpoint kind `PENP`) without an allocator: the
//! bytes a page fetched, checked as `soccerlab_std::checkpoint` checks them, the
//! parameters written into caller storage.
//!
//! The framing is `soccerlab_std::checkpoint`'s (magic `SLCK`, format version 1, kind
//! `PENP`, payload length, postcard payload, FNV-1a 64 of the payload) and the payload
//! `soccerlab_std::pen::policy::PolicyFile` in postcard's encoding: the network kind
//! (string), its sizes (a sequence of varint `u16`), the parameters (a sequence of
//! little-endian `f32`), the training steps and the run seed (varint `u64`), the preset and
//! the reward (strings). Strings and sequences start with their varint length. The tests
//! read files the std crate wrote, so the two readers cannot drift apart silently.
//!
//! Two network kinds:
//!
//! - `mlp`: the sizes are the hidden widths (12 inputs, 7 outputs), the parameters in
//!   [`soccerlab_core::policy::mlp`]'s layout — what `pen train` writes;
//! - `feudal`: the sizes are `[H, G, horizon, mean]` (hidden width, goal dimension, goal
//!   window, 0 for the mean of the slices held or 1 for the reference's zero-filled window),
//!   the parameters in [`soccerlab_core::policy::feudal`]'s layout (12 observations) — the
//!   convention of the feudal training work, read here ahead of it.

use core::fmt;
use soccerlab_core::policy::feudal::{self, GoalMean};
use soccerlab_core::policy::mlp::{self, MAX_HIDDEN, Shape};
use soccerlab_core::trace::Fnv64;
use soccerlab_core::train::pen as tp;

/// Magic number of every checkpoint.
pub const MAGIC: [u8; 4] = *b"SLCK";
/// The checkpoint format version read here.
pub const VERSION: u16 = 1;
/// Kind tag of policy files.
pub const KIND: [u8; 4] = *b"PENP";
const HEAD: usize = 4 + 2 + 4 + 8;

/// Why a policy file was refused (nothing usable was loaded).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// No `SLCK` magic number.
    NotCheckpoint,
    /// Another checkpoint format version.
    Version(u16),
    /// Another kind of checkpoint (a run state, a Q-table).
    Kind([u8; 4]),
    /// The file ends early.
    Truncated,
    /// Bytes after the payload.
    Trailing,
    /// The payload's checksum does not match.
    Checksum,
    /// The payload does not decode.
    Payload,
    /// A network kind other than `mlp` and `feudal`.
    UnknownKind,
    /// The hidden widths are not an MLP shape the core accepts.
    Shape(mlp::Error),
    /// A feudal file's sizes are not `[H, G, horizon, mean]` with mean 0 or 1.
    FeudalSizes,
    /// The feudal sizes are not a shape the core accepts.
    FeudalShape(feudal::Error),
    /// The parameter count does not fit the shape.
    Params {
        /// Values the shape needs.
        needed: u32,
        /// Values in the file.
        got: u32,
    },
    /// More parameters than the storage holds.
    TooLarge {
        /// Values in the file.
        got: u32,
        /// Capacity of the storage.
        capacity: u32,
    },
    /// A parameter is NaN or infinite.
    NonFinite,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::NotCheckpoint => f.write_str("not a soccerlab checkpoint (bad magic number)"),
            Error::Version(v) => write!(
                f,
                "checkpoint format version {v}; this build reads version {VERSION}"
            ),
            Error::Kind(k) => {
                f.write_str("holds a ")?;
                for &b in &k {
                    let c = if b.is_ascii_graphic() { b as char } else { '?' };
                    write!(f, "{c}")?;
                }
                f.write_str(" checkpoint, expected PENP (a policy file)")
            }
            Error::Truncated => f.write_str("truncated"),
            Error::Trailing => f.write_str("corrupt (unexpected bytes after the payload)"),
            Error::Checksum => f.write_str("corrupt (checksum mismatch)"),
            Error::Payload => f.write_str("corrupt (the payload does not decode)"),
            Error::UnknownKind => f.write_str("holds a network kind other than mlp and feudal"),
            Error::Shape(e) => write!(f, "corrupt: {e}"),
            Error::FeudalSizes => f.write_str(
                "corrupt: a feudal network has 4 sizes [hidden, goal, horizon, mean], mean 0 or 1",
            ),
            Error::FeudalShape(e) => write!(f, "corrupt: {e}"),
            Error::Params { needed, got } => {
                write!(f, "corrupt: {got} parameters, its network needs {needed}")
            }
            Error::TooLarge { got, capacity } => {
                write!(f, "{got} parameters, more than the page's {capacity}")
            }
            Error::NonFinite => f.write_str("corrupt: a parameter is NaN or infinite"),
        }
    }
}

/// A policy file's network.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Network {
    /// An MLP: 12 inputs, the hidden widths, 7 outputs (three 2-way heads, the value).
    Mlp(Shape),
    /// The feudal manager/worker network.
    Feudal(feudal::Shape),
}

impl Network {
    /// Number of parameters.
    pub fn param_count(&self) -> usize {
        match self {
            Network::Mlp(s) => s.param_count(),
            Network::Feudal(s) => s.param_count(),
        }
    }
}

impl fmt::Display for Network {
    /// `12-64-64-7 network`, `feudal network (hidden 128, goal 16, window 10, mean of held)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Network::Mlp(s) => {
                write!(f, "{}", s.inputs)?;
                for w in &s.hidden[..s.depth as usize] {
                    write!(f, "-{w}")?;
                }
                write!(f, "-{} network", s.outputs)
            }
            Network::Feudal(s) => write!(
                f,
                "feudal network (hidden {}, goal {}, window {}, mean of {})",
                s.hidden,
                s.goal,
                s.horizon,
                match s.average {
                    GoalMean::Held => "the slices held",
                    GoalMean::Window => "the zero-filled window",
                }
            ),
        }
    }
}

/// What a policy file says besides its parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Info<'a> {
    /// The network.
    pub network: Network,
    /// Number of parameters written.
    pub params: usize,
    /// Training steps when it was saved.
    pub steps: u64,
    /// The run's seed.
    pub seed: u64,
    /// The run's preset.
    pub preset: &'a str,
    /// The run's reward.
    pub reward: &'a str,
}

/// A cursor over the postcard payload.
struct Reader<'a> {
    bytes: &'a [u8],
}

impl<'a> Reader<'a> {
    fn byte(&mut self) -> Result<u8, Error> {
        let (&b, rest) = self.bytes.split_first().ok_or(Error::Payload)?;
        self.bytes = rest;
        Ok(b)
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], Error> {
        if n > self.bytes.len() {
            return Err(Error::Payload);
        }
        let (head, rest) = self.bytes.split_at(n);
        self.bytes = rest;
        Ok(head)
    }

    /// A postcard varint of at most `max_bytes` bytes (10 for `u64`, 3 for `u16`), canonical
    /// or not, as postcard reads it: the value must fit in 64 bits.
    fn varint(&mut self, max_bytes: u32) -> Result<u64, Error> {
        let mut v = 0u64;
        for k in 0..max_bytes {
            let b = self.byte()?;
            let part = (b & 0x7f) as u64;
            if k == 9 && part > 1 {
                return Err(Error::Payload);
            }
            v |= part << (7 * k);
            if b & 0x80 == 0 {
                return Ok(v);
            }
        }
        Err(Error::Payload)
    }

    fn u16(&mut self) -> Result<u16, Error> {
        u16::try_from(self.varint(3)?).map_err(|_| Error::Payload)
    }

    fn len(&mut self) -> Result<usize, Error> {
        usize::try_from(self.varint(10)?).map_err(|_| Error::Payload)
    }

    fn str(&mut self) -> Result<&'a str, Error> {
        let n = self.len()?;
        core::str::from_utf8(self.take(n)?).map_err(|_| Error::Payload)
    }
}

/// Checks the framing and returns the payload.
fn payload(bytes: &[u8]) -> Result<&[u8], Error> {
    if bytes.len() < 4 || bytes[..4] != MAGIC {
        return Err(Error::NotCheckpoint);
    }
    if bytes.len() < HEAD {
        return Err(Error::Truncated);
    }
    let version = u16::from_le_bytes([bytes[4], bytes[5]]);
    if version != VERSION {
        return Err(Error::Version(version));
    }
    let kind = [bytes[6], bytes[7], bytes[8], bytes[9]];
    if kind != KIND {
        return Err(Error::Kind(kind));
    }
    let mut len = [0u8; 8];
    len.copy_from_slice(&bytes[10..18]);
    let len = u64::from_le_bytes(len);
    let have = (bytes.len() - HEAD).saturating_sub(8) as u64;
    if bytes.len() < HEAD + 8 || have < len {
        return Err(Error::Truncated);
    }
    if have > len {
        return Err(Error::Trailing);
    }
    let end = HEAD + len as usize;
    let body = &bytes[HEAD..end];
    let mut sum = [0u8; 8];
    sum.copy_from_slice(&bytes[end..end + 8]);
    let mut h = Fnv64::new();
    h.write(body);
    if u64::from_le_bytes(sum) != h.finish() {
        return Err(Error::Checksum);
    }
    Ok(body)
}

/// Reads the policy file `bytes`, writing its parameters into `params[..info.params]`.
/// On error the contents of `params` are unspecified (the caller must not use them).
pub fn read<'a>(bytes: &'a [u8], params: &mut [f32]) -> Result<Info<'a>, Error> {
    let mut r = Reader {
        bytes: payload(bytes)?,
    };
    let feudal = match r.str()? {
        "mlp" => false,
        "feudal" => true,
        _ => return Err(Error::UnknownKind),
    };
    let depth = r.len()?;
    if depth > MAX_HIDDEN {
        return Err(if feudal {
            Error::FeudalSizes
        } else {
            Error::Shape(mlp::Error::TooDeep {
                depth: depth.min(255) as u8,
            })
        });
    }
    let mut sizes = [0u16; MAX_HIDDEN];
    for h in &mut sizes[..depth] {
        *h = r.u16()?;
    }
    let network = if feudal {
        let [h, g, horizon, mean] = sizes;
        if depth != 4 || mean > 1 {
            return Err(Error::FeudalSizes);
        }
        let mut s =
            feudal::Shape::new(tp::OBS as u16, g, h, horizon).map_err(Error::FeudalShape)?;
        s.average = if mean == 0 {
            GoalMean::Held
        } else {
            GoalMean::Window
        };
        Network::Feudal(s)
    } else {
        Network::Mlp(
            Shape::new(tp::OBS as u16, &sizes[..depth], tp::OUTPUTS as u16)
                .map_err(Error::Shape)?,
        )
    };
    let n = r.len()?;
    if n != network.param_count() {
        return Err(Error::Params {
            needed: network.param_count() as u32,
            got: n.min(u32::MAX as usize) as u32,
        });
    }
    if n > params.len() {
        return Err(Error::TooLarge {
            got: n as u32,
            capacity: params.len() as u32,
        });
    }
    for p in &mut params[..n] {
        let b = r.take(4)?;
        let v = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        if !v.is_finite() {
            return Err(Error::NonFinite);
        }
        *p = v;
    }
    let steps = r.varint(10)?;
    let seed = r.varint(10)?;
    let preset = r.str()?;
    let reward = r.str()?;
    if !r.bytes.is_empty() {
        return Err(Error::Payload);
    }
    Ok(Info {
        network,
        params: n,
        steps,
        seed,
        preset,
        reward,
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use soccerlab_std::checkpoint;
    use soccerlab_std::pen::policy::PolicyFile;
    use std::string::ToString;
    use std::vec::Vec;

    fn file(hidden: &[u16]) -> PolicyFile {
        let shape = Shape::new(12, hidden, 7).unwrap();
        PolicyFile {
            kind: "mlp".into(),
            hidden: hidden.to_vec(),
            params: (0..shape.param_count())
                .map(|k| k as f32 * 0.37 - (k % 7) as f32 * 1.5)
                .collect(),
            steps: 1 << 40,
            seed: u64::MAX,
            preset: "default".into(),
            reward: "score".into(),
        }
    }

    #[test]
    fn reads_what_the_std_crate_writes_bit_for_bit() {
        for hidden in [&[][..], &[3][..], &[64, 64][..], &[5, 300, 2, 9][..]] {
            let f = file(hidden);
            let bytes = checkpoint::encode(KIND, &f).unwrap();
            let mut params = std::vec![0.0f32; 200_000];
            let info = read(&bytes, &mut params).unwrap();
            assert_eq!(info.network, Network::Mlp(f.shape().unwrap()));
            assert_eq!(info.params, f.params.len());
            let got: Vec<u32> = params[..info.params].iter().map(|v| v.to_bits()).collect();
            let want: Vec<u32> = f.params.iter().map(|v| v.to_bits()).collect();
            assert_eq!(got, want);
            assert_eq!((info.steps, info.seed), (f.steps, f.seed));
            assert_eq!((info.preset, info.reward), ("default", "score"));
        }
    }

    #[test]
    fn the_shipped_agent_reads_as_the_std_crate_reads_it() {
        let bytes = include_bytes!("../agents/pen-64x64.slpol");
        let want: PolicyFile = checkpoint::decode(bytes, KIND, "agent").unwrap();
        want.validate("agent").unwrap();
        let mut params = std::vec![0.0f32; want.params.len()];
        let info = read(bytes, &mut params).unwrap();
        assert_eq!(info.network, Network::Mlp(want.shape().unwrap()));
        assert_eq!(info.network.to_string(), "12-64-64-7 network");
        assert_eq!(params, want.params);
        assert_eq!(info.steps, want.steps);
    }

    /// A feudal policy file in the layout of the feudal training work (kind `feudal`,
    /// sizes `[H, G, horizon, mean]`), here written with the std crate's framing.
    pub(crate) fn feudal_file(h: u16, g: u16, horizon: u16, mean: u16) -> PolicyFile {
        let mut shape = feudal::Shape::new(12, g, h, horizon).unwrap();
        shape.average = if mean == 0 {
            GoalMean::Held
        } else {
            GoalMean::Window
        };
        let mut params = std::vec![0.0f32; shape.param_count()];
        let mut rng = soccerlab_core::Rng::stream(7, 0, soccerlab_core::rng::Purpose::INIT);
        feudal::init(&shape, &mut params, &mut rng).unwrap();
        PolicyFile {
            kind: "feudal".into(),
            hidden: std::vec![h, g, horizon, mean],
            params,
            steps: 99,
            seed: 2,
            preset: "classic".into(),
            reward: "score".into(),
        }
    }

    #[test]
    fn reads_feudal_files() {
        for (h, g, w, m) in [(128, 16, 10, 0), (32, 8, 5, 1)] {
            let f = feudal_file(h, g, w, m);
            let bytes = checkpoint::encode(KIND, &f).unwrap();
            let mut params = std::vec![0.0f32; f.params.len()];
            let info = read(&bytes, &mut params).unwrap();
            let Network::Feudal(s) = info.network else {
                panic!("{:?}", info.network)
            };
            assert_eq!((s.hidden, s.goal, s.horizon), (h, g, w));
            assert_eq!(s.average == GoalMean::Window, m == 1);
            assert_eq!(params, f.params);
        }
        assert_eq!(feudal::Shape::PEN.param_count(), 39_608);
        assert!(feudal::Shape::PEN.param_count() <= crate::MAX_PARAMS);
        let mut p = std::vec![0.0f32; 100_000];
        for sizes in [
            &[128u16, 16, 10][..],
            &[128, 16, 10, 2],
            &[128, 16, 10, 0, 1],
        ] {
            let mut f = feudal_file(32, 8, 5, 0);
            f.hidden = sizes.to_vec();
            let b = checkpoint::encode(KIND, &f).unwrap();
            assert_eq!(
                read(&b, &mut p).unwrap_err(),
                Error::FeudalSizes,
                "{sizes:?}"
            );
        }
        let mut f = feudal_file(32, 8, 5, 0);
        f.hidden = std::vec![32, 0, 5, 0];
        let b = checkpoint::encode(KIND, &f).unwrap();
        assert!(matches!(read(&b, &mut p), Err(Error::FeudalShape(_))));
    }

    #[test]
    fn every_kind_of_damage_is_refused_by_name() {
        let f = file(&[4, 4]);
        let good = checkpoint::encode(KIND, &f).unwrap();
        let mut p = std::vec![0.0f32; 1000];
        let err = |b: &[u8], p: &mut [f32]| read(b, p).unwrap_err();
        assert_eq!(err(b"\x89PNG\r\n", &mut p), Error::NotCheckpoint);
        assert_eq!(err(&good[..10], &mut p), Error::Truncated);
        assert_eq!(err(&good[..good.len() - 1], &mut p), Error::Truncated);
        let mut v = good.clone();
        v[4] = 2;
        assert_eq!(err(&v, &mut p), Error::Version(2));
        let other = checkpoint::encode(*b"SLRN", &f).unwrap();
        assert_eq!(err(&other, &mut p), Error::Kind(*b"SLRN"));
        let mut c = good.clone();
        c[HEAD + 5] ^= 1;
        assert_eq!(err(&c, &mut p), Error::Checksum);
        let mut t = good.clone();
        t.push(0);
        assert_eq!(err(&t, &mut p), Error::Trailing);
        assert_eq!(
            err(&good, &mut p[..10]),
            Error::TooLarge {
                got: f.params.len() as u32,
                capacity: 10
            }
        );
        let mut nan = f.clone();
        nan.params[7] = f32::NAN;
        let b = checkpoint::encode(KIND, &nan).unwrap();
        assert_eq!(err(&b, &mut p), Error::NonFinite);
        let mut short = f.clone();
        short.params.pop();
        let b = checkpoint::encode(KIND, &short).unwrap();
        assert!(matches!(err(&b, &mut p), Error::Params { .. }));
        let mut other = f.clone();
        other.kind = "lstm".into();
        let b = checkpoint::encode(KIND, &other).unwrap();
        assert_eq!(err(&b, &mut p), Error::UnknownKind);
        let mut wide = f.clone();
        wide.hidden = std::vec![0];
        let b = checkpoint::encode(KIND, &wide).unwrap();
        assert!(matches!(err(&b, &mut p), Error::Shape(_)));
        // Every truncation of the payload is refused (with a fixed-up frame, so only the
        // payload reader sees it), never a panic.
        let body = &good[HEAD..good.len() - 8];
        for cut in 0..body.len() {
            let mut h = Fnv64::new();
            h.write(&body[..cut]);
            let mut b = good[..HEAD].to_vec();
            b[10..18].copy_from_slice(&(cut as u64).to_le_bytes());
            b.extend_from_slice(&body[..cut]);
            b.extend_from_slice(&h.finish().to_le_bytes());
            assert!(read(&b, &mut p).is_err(), "cut at {cut}");
        }
    }
}
