//! Pen Football agents named on the command line (and in Python): the bots `dummy`,
//! `random`, `atul`, and trained policies `net:FILE` (greedy: the most likely action of
//! every head; for a feudal policy also the manager's mean goal) and `sample:FILE`
//! (sampling from the policy) for a `.slpol` file ([`super::policy`]: an MLP or a feudal
//! network) or a run folder (its `policy.slpol`).
//!
//! Every agent acts on its own observation (§8: itself first, attacking toward +x) and
//! returns an action in its own frame, `0..8`: bit 0 left, bit 1 right, bit 2 jump — the
//! action space of `soccerlab_core::pen::env`. A name parses into a [`Spec`];
//! [`Spec::load`] makes the [`Agent`] that plays it (loading and checking a policy file
//! once), a core [`Policy`] on the stream of its seat (`soccerlab_core::play`).

use super::policy::PolicyFile;
use crate::clip;
use anyhow::Result;
use soccerlab_core::env::Env;
use soccerlab_core::policy::Policy;
use soccerlab_core::policy::feudal::Feudal;
use soccerlab_core::policy::net::{Mode, Net};
use soccerlab_core::policy::pen::Bot;
use soccerlab_core::rng::Rng;
use std::path::{Path, PathBuf};

/// An agent name, parsed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Spec {
    /// Always no-op (`DummyPolicy`, §12).
    Dummy,
    /// Each tick one of the 8 actions, uniformly.
    Random,
    /// `atulPolicy` (§12): right while the ball is ahead and its |vy| < 4, else nothing.
    Atul,
    /// A trained policy (a `.slpol` file or a run folder), greedy or sampling.
    Net {
        /// The file or folder.
        path: PathBuf,
        /// Greedy (`net:`) or sampling (`sample:`).
        sample: bool,
    },
}

/// Help text listing the agent names.
pub const NAMES: &str = "dummy, random, atul, net:FILE (a trained policy, greedy), sample:FILE (sampling); FILE a .slpol or a run folder";

impl Spec {
    /// The name [`Spec::from_str`](std::str::FromStr::from_str) reads.
    pub fn name(&self) -> String {
        match self {
            Spec::Dummy => "dummy".into(),
            Spec::Random => "random".into(),
            Spec::Atul => "atul".into(),
            Spec::Net { path, sample } => {
                let kind = if *sample { "sample" } else { "net" };
                format!("{kind}:{}", path.display())
            }
        }
    }

    /// The agent that plays this name (a policy file is read and checked here).
    pub fn load(&self) -> Result<Agent> {
        Ok(match self {
            Spec::Dummy => Agent::Bot(Bot::Dummy),
            Spec::Random => Agent::Bot(Bot::from_name("random").unwrap_or(Bot::Dummy)),
            Spec::Atul => Agent::Bot(Bot::Atul),
            Spec::Net { path, sample } => {
                let file = policy_path(path);
                let p = PolicyFile::load(&file)?;
                let mode = if *sample { Mode::Sample } else { Mode::Greedy };
                p.agent(&file.display().to_string(), mode)?
            }
        })
    }
}

/// A policy file, or a run folder's `policy.slpol`.
pub fn policy_path(p: &Path) -> PathBuf {
    if p.is_dir() {
        p.join("policy.slpol")
    } else {
        p.to_path_buf()
    }
}

impl std::fmt::Display for Spec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

impl std::str::FromStr for Spec {
    type Err = String;
    fn from_str(s: &str) -> Result<Spec, String> {
        match s {
            "dummy" => Ok(Spec::Dummy),
            "random" => Ok(Spec::Random),
            "atul" => Ok(Spec::Atul),
            _ => {
                let net = |path: &str, sample| {
                    if path.is_empty() {
                        Err(format!("{s:?} names no file; {NAMES}"))
                    } else {
                        Ok(Spec::Net {
                            path: path.into(),
                            sample,
                        })
                    }
                };
                if let Some(p) = s.strip_prefix("net:") {
                    net(p, false)
                } else if let Some(p) = s.strip_prefix("sample:") {
                    net(p, true)
                } else {
                    Err(format!("unknown pen agent {:?}; known: {NAMES}", clip(s)))
                }
            }
        }
    }
}

/// A loaded agent: a bot or a trained network, ready to act.
#[derive(Clone, Debug)]
pub enum Agent {
    /// A built-in bot.
    Bot(Bot),
    /// A trained MLP.
    Net(Box<Net<Vec<f32>>>),
    /// A trained feudal manager/worker network (its goal window restarts every game).
    Feudal(Box<Feudal<Vec<f32>>>),
}

impl<E: Env + ?Sized> Policy<E> for Agent {
    fn act(&mut self, env: &E, agent: usize) -> u32 {
        match self {
            Agent::Bot(b) => b.act(env, agent),
            Agent::Net(n) => n.act(env, agent),
            Agent::Feudal(n) => n.act(env, agent),
        }
    }

    fn reset(&mut self, rng: Rng) {
        match self {
            Agent::Bot(b) => Policy::<E>::reset(b, rng),
            Agent::Net(n) => Policy::<E>::reset(n.as_mut(), rng),
            Agent::Feudal(n) => Policy::<E>::reset(n.as_mut(), rng),
        }
    }

    fn rng(&self) -> Option<&Rng> {
        match self {
            Agent::Bot(b) => Policy::<E>::rng(b),
            Agent::Net(n) => Policy::<E>::rng(n.as_ref()),
            Agent::Feudal(n) => Policy::<E>::rng(n.as_ref()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_ones_list_the_known() {
        for s in [Spec::Dummy, Spec::Random, Spec::Atul] {
            assert_eq!(s.name().parse::<Spec>().unwrap(), s);
        }
        let n: Spec = "net:runs/x/policy.slpol".parse().unwrap();
        assert_eq!(
            n,
            Spec::Net {
                path: "runs/x/policy.slpol".into(),
                sample: false
            }
        );
        assert_eq!(n.name(), "net:runs/x/policy.slpol");
        assert!("sample:".parse::<Spec>().is_err());
        let e = "ppo".parse::<Spec>().unwrap_err();
        assert!(e.contains("\"ppo\"") && e.contains(NAMES), "{e}");
        let long = "x".repeat(1_000_000);
        let e = long.parse::<Spec>().unwrap_err();
        assert!(e.len() < 400 && e.contains("1000000 bytes"), "{}", e.len());
        let missing: Spec = "net:/nonexistent/p.slpol".parse().unwrap();
        let e = missing.load().unwrap_err().to_string();
        assert!(e.contains("/nonexistent/p.slpol"), "{e}");
    }
}
