//! soccerlab's conformance crate: replays every golden fixture against the core
//! (`tests/replay.rs`) and checks every environment against its own spec (`tests/conformance.rs`:
//! same seed same digests, refused calls change nothing, observations within their proven
//! bounds, episodes within their stated maximum).
//!
//! It depends on the core alone, so it builds for every CI target (x86_64, i686, aarch64
//! under qemu-user, wasm32-wasip1 under Node's WASI).

/// Every stored fixture: (scenario name, file bytes), embedded at build time.
pub const FIXTURES: &[(&str, &[u8])] = include!(concat!(env!("OUT_DIR"), "/fixtures.rs"));
