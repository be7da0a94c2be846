//! Portability test: the determinism contract of DESIGN.md, checked on every target.
//!
//! Contract: the same seed, configuration and actions give the same state bytes, bit for
//! bit, on x86_64, i686, aarch64, wasm32 and thumbv7em; the same seed and configuration give
//! the same trained Q-table. Each fixture was written once by `soccerlab fixtures bless`;
//! here every scenario is played again from its seed and every record (actions, reward
//! bits, status, FNV-1a digest of the full state including the RNG) must match.
//!
//! What it is there to catch: float maths that resolves differently per target (std vs
//! libm, fused multiply-add), `usize` in hashed state, iteration-order accidents, RNG
//! drift, and any unintended rule change. A deliberate rule change regenerates the
//! fixtures in the same commit (`soccerlab fixtures bless`) and says why.

use soccerlab_conformance::FIXTURES;
use soccerlab_core::fixture::{self, SCENARIOS};

fn table() -> Vec<f32> {
    vec![0.0; fixture::MAX_TABLE]
}

#[test]
fn every_scenario_has_a_stored_fixture() {
    for s in SCENARIOS {
        assert!(
            FIXTURES.iter().any(|(name, _)| *name == s.name),
            "scenario {} has no fixture in fixtures/{}/; run `soccerlab fixtures bless`",
            s.name,
            s.env
        );
    }
}

#[test]
fn every_stored_fixture_belongs_to_a_scenario() {
    for (name, _) in FIXTURES {
        assert!(
            fixture::find(name).is_some(),
            "fixture {name} names no scenario (stale file?)"
        );
    }
}

#[test]
fn every_fixture_replays_bit_for_bit() {
    let mut scratch = table();
    let mut failures = Vec::new();
    for (name, bytes) in FIXTURES {
        let Some(s) = fixture::find(name) else {
            continue;
        };
        if let Err(e) = s.check(bytes, &mut scratch) {
            failures.push(format!("{name}: {e}"));
        }
    }
    assert!(
        failures.is_empty(),
        "fixtures differ on this target:\n  {}\n(if the rules changed on purpose, run `soccerlab fixtures bless` and commit the files with the reason)",
        failures.join("\n  ")
    );
}

#[test]
fn a_corrupted_fixture_is_detected() {
    let (name, bytes) = FIXTURES.first().expect("at least one fixture");
    let s = fixture::find(name).unwrap();
    let mut scratch = table();
    // Flip one bit near the end (inside the last record's digest or seed).
    let mut bad = bytes.to_vec();
    let i = bad.len() - 3;
    bad[i] ^= 0x10;
    assert!(s.check(&bad, &mut scratch).is_err());
    // Truncation is a decode error, not a panic.
    assert!(s.check(&bytes[..bytes.len() / 2], &mut scratch).is_err());
}

#[test]
fn scenario_environments_start_where_their_fixtures_do() {
    // What the Python host's fixture replay relies on: `Scenario::env`, reset with the
    // scenario's seed, has the fixture's initial digest.
    use soccerlab_core::Env as _;
    for (name, bytes) in FIXTURES {
        let s = fixture::find(name).unwrap();
        let Some(mut env) = s.env() else {
            continue;
        };
        let (header, _) = soccerlab_core::trace::read_header(bytes).unwrap();
        env.reset(s.seed);
        assert_eq!(env.digest(), header.initial_digest, "{name}");
    }
}

/// A runner on two OS threads (the host crates' `exec::Threads` does the same; the
/// conformance crate depends on the core alone).
#[cfg(not(target_os = "wasi"))]
struct TwoThreads;

#[cfg(not(target_os = "wasi"))]
impl soccerlab_core::learn::par::Runner for TwoThreads {
    fn run<J: Send, F: Fn(&mut J) + Sync>(&mut self, jobs: &mut [J], f: F) {
        let mid = jobs.len() / 2;
        let (a, b) = jobs.split_at_mut(mid);
        let f = &f;
        std::thread::scope(|s| {
            // The second half first, on the spawned thread: the order of work never matters.
            s.spawn(move || b.iter_mut().rev().for_each(f));
            a.iter_mut().for_each(f);
        });
    }
}

/// The training fixtures replay bit for bit with their data-parallel jobs (rollout
/// workers, gradient chunks) on two threads, in another order: the contract that a run's
/// result never depends on the threads. (wasm32-wasip1 has no threads; the other targets
/// run it.)
#[cfg(not(target_os = "wasi"))]
#[test]
fn training_fixtures_replay_with_two_threads() {
    let mut scratch = table();
    let mut checked = 0;
    for (name, bytes) in FIXTURES {
        let s = fixture::find(name).unwrap();
        // The pitch DDQN scenario has no data-parallel jobs (one learner, sequential
        // episodes): checked here too, so that a runner it ever takes keeps the bits.
        if !(name.contains("-train-ppo")
            || name.contains("-train-feudal")
            || name.contains("-train-ddqn"))
        {
            continue;
        }
        s.check_with(bytes, &mut scratch, &mut TwoThreads)
            .unwrap_or_else(|e| panic!("{name} with two threads: {e}"));
        checked += 1;
    }
    assert!(checked >= 1, "no training fixture with parallel jobs");
}
