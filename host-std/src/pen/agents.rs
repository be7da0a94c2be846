//! Pen Football agents named on the command line: `dummy`, `random`, `atul`.
//!
//! Every agent acts on its own observation (§8: itself first, attacking toward +x) and
//! returns an action in its own frame, `0..8`: bit 0 left, bit 1 right, bit 2 jump — the
//! action space of `soccerlab_core::pen::env`. A name parses into a [`Spec`]; [`Spec::policy`]
//! makes the core policy ([`soccerlab_core::policy::pen::Bot`]) that plays it, on the stream
//! of its seat (`soccerlab_core::play`).
//!
//! Extension point: learned policies (checkpoint files) arrive with the learning work as a
//! new [`Spec`] variant parsed from a `KIND:FILE` name (as `grid`'s `q:FILE`).

use crate::clip;
use soccerlab_core::policy::pen::Bot;

/// An agent name, parsed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Spec {
    /// Always no-op (`DummyPolicy`, §12).
    Dummy,
    /// Each tick one of the 8 actions, uniformly.
    Random,
    /// `atulPolicy` (§12): right while the ball is ahead and its |vy| < 4, else nothing.
    Atul,
}

/// Help text listing the agent names.
pub const NAMES: &str = "dummy, random, atul";

impl Spec {
    /// The name [`Spec::from_str`](std::str::FromStr::from_str) reads.
    pub const fn name(self) -> &'static str {
        match self {
            Spec::Dummy => "dummy",
            Spec::Random => "random",
            Spec::Atul => "atul",
        }
    }

    /// The core policy that plays this agent.
    pub fn policy(self) -> Bot {
        Bot::from_name(self.name()).unwrap_or(Bot::Dummy)
    }
}

impl std::fmt::Display for Spec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Spec {
    type Err = String;
    fn from_str(s: &str) -> Result<Spec, String> {
        match s {
            "dummy" => Ok(Spec::Dummy),
            "random" => Ok(Spec::Random),
            "atul" => Ok(Spec::Atul),
            _ => Err(format!("unknown pen agent {:?}; known: {NAMES}", clip(s))),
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
            assert_eq!(s.policy().name(), s.name());
        }
        let e = "ppo".parse::<Spec>().unwrap_err();
        assert!(e.contains("\"ppo\"") && e.contains(NAMES), "{e}");
        let long = "x".repeat(1_000_000);
        let e = long.parse::<Spec>().unwrap_err();
        assert!(e.len() < 200 && e.contains("1000000 bytes"), "{}", e.len());
    }
}
