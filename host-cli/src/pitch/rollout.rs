//! `soccerlab pitch rollout`: episodes of the 4-vs-8 environment started from the
//! demonstrations' reception frames (the seed paper's initial states), played by a simple
//! policy, with the outcomes tallied.
//!
//! `replay` plays each sequence's inferred demonstration actions step by step (idle once they
//! run out); comparing its goal rate with the demonstrations' own (388 of 1,192 on
//! grf-builtin) shows how far the environment's physics and defence are from the engine that
//! produced the data. `random` plays uniformly random actions.

use super::demos::DemoSet;
use anyhow::{Result, anyhow, bail};
use soccerlab_core::Env as _;
use soccerlab_core::pitch::{ATTACKERS, Positions, env};
use soccerlab_core::rng::{Purpose, Rng};
use std::collections::BTreeMap;

/// The policy of a rollout.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Policy {
    /// The demonstration's own inferred actions.
    Replay,
    /// Uniformly random actions.
    Random,
}

impl std::str::FromStr for Policy {
    type Err = String;
    fn from_str(s: &str) -> Result<Policy, String> {
        match s {
            "replay" => Ok(Policy::Replay),
            "random" => Ok(Policy::Random),
            _ => Err(format!(
                "unknown rollout policy {s:?} (known: replay, random)"
            )),
        }
    }
}

/// Which sequences to start from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Split {
    /// The training split.
    Train,
    /// The test split.
    Test,
    /// Every sequence.
    All,
}

impl std::str::FromStr for Split {
    type Err = String;
    fn from_str(s: &str) -> Result<Split, String> {
        match s {
            "train" => Ok(Split::Train),
            "test" => Ok(Split::Test),
            "all" => Ok(Split::All),
            _ => Err(format!("unknown split {s:?} (known: train, test, all)")),
        }
    }
}

/// Outcome counts and lengths of a rollout.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tally {
    /// Episodes per outcome name.
    pub outcomes: BTreeMap<&'static str, u32>,
    /// Episodes.
    pub episodes: u32,
    /// Steps over all episodes.
    pub steps: u64,
    /// Goals among the demonstrations the episodes started from.
    pub demo_goals: u32,
}

/// Plays one episode from each selected sequence (the shooter, attacker 1, has the ball)
/// under the environment configuration `cfg`.
pub fn run(
    set: &DemoSet,
    split: Split,
    policy: Policy,
    seed: u64,
    cfg: env::Config,
) -> Result<Tally> {
    let chosen: Vec<_> = set
        .sequences
        .iter()
        .filter(|d| match split {
            Split::Train => !d.test,
            Split::Test => d.test,
            Split::All => true,
        })
        .collect();
    if chosen.is_empty() {
        bail!("the demonstration set has no sequences in that split");
    }
    let mut e = env::Env::new(cfg).map_err(|e| anyhow!("{e}"))?;
    let mut t = Tally::default();
    let mut rewards = [0f32; ATTACKERS];
    for (k, d) in chosen.iter().enumerate() {
        let ep_seed = Rng::derive_seed(seed, k as u64);
        let start: Positions = d.start.into();
        e.reset_to(ep_seed, &start, Some(1))
            .map_err(|err| anyhow!("sequence {} of {}: {err}", k, d.game))?;
        let mut rng = Rng::stream(ep_seed, 0, Purpose::OPPONENT);
        let mut step = 0usize;
        loop {
            let mut actions = [0u32; ATTACKERS];
            for (i, a) in actions.iter_mut().enumerate() {
                *a = match policy {
                    Policy::Replay => d.steps.get(step).map_or(0, |s| s.actions[i] as u32),
                    Policy::Random => rng.below(e.action_count(i)),
                };
            }
            let s = e
                .step(&actions, &mut rewards)
                .map_err(|err| anyhow!("{err}"))?;
            step += 1;
            if s.done() {
                let name = e.outcome().map_or("unknown", |o| o.name());
                *t.outcomes.entry(name).or_default() += 1;
                break;
            }
        }
        t.episodes += 1;
        t.steps += step as u64;
        t.demo_goals += d.goal as u32;
    }
    Ok(t)
}

/// The tally as text.
pub fn report(t: &Tally, policy: Policy) -> String {
    let mut s = format!(
        "{} episodes from demonstration starts ({} of those demonstrations scored), policy {:?}, mean length {:.1} steps\n",
        t.episodes,
        t.demo_goals,
        policy,
        t.steps as f64 / t.episodes.max(1) as f64
    );
    for (name, n) in &t.outcomes {
        s.push_str(&format!(
            "  {name:<10} {n:>6} ({:.1} %)\n",
            100.0 * *n as f64 / t.episodes.max(1) as f64
        ));
    }
    s
}
