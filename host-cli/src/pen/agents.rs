//! Pen Football agents named on the command line: `dummy`, `random`, `atul`.
//!
//! Every agent acts on its own observation (§8: itself first, attacking toward +x) and
//! returns an action in its own frame, `0..8`: bit 0 left, bit 1 right, bit 2 jump — the
//! action space of `soccerlab_core::pen::env` and the bit layout of
//! [`Keys::from_bits`](soccerlab_core::pen::Keys::from_bits). [`game_keys`] turns it into
//! the keys a side holds in the game (blue's are mirrored, §9).
//!
//! Extension point: learned policies (checkpoint files) arrive with the learning work as a
//! new [`Spec`] variant parsed from a `KIND:FILE` name (as `grid`'s `q:FILE`), loaded into
//! [`Agent`] once, before play; nothing here accepts such a name yet.

use soccerlab_core::pen::{Keys, Side, atul};
use soccerlab_core::rng::{Purpose, Rng};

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
            _ => Err(format!("unknown pen agent {s:?}; known: {NAMES}")),
        }
    }
}

/// An agent ready to act, with its own random stream.
#[derive(Clone, Debug)]
pub struct Agent {
    spec: Spec,
    rng: Rng,
}

impl Agent {
    /// The agent `spec` playing `side` in the episode seeded `episode_seed` (its stream is
    /// `Rng::stream(episode_seed, side, Purpose::OPPONENT)`, red 0, blue 1).
    pub fn new(spec: Spec, side: Side, episode_seed: u64) -> Agent {
        let worker = match side {
            Side::Red => 0,
            Side::Blue => 1,
        };
        Agent {
            spec,
            rng: Rng::stream(episode_seed, worker, Purpose::OPPONENT),
        }
    }

    /// The action (own frame, `0..8`) for the agent's own observation.
    pub fn act(&mut self, obs: &[f32; 12]) -> u32 {
        match self.spec {
            Spec::Dummy => 0,
            Spec::Random => self.rng.below(8),
            Spec::Atul => atul(obs).bits() as u32,
        }
    }
}

/// The game keys `side` holds for its own-frame `action` (blue's left and right swap).
pub fn game_keys(side: Side, action: u32) -> Keys {
    let k = Keys::from_bits(action as u8);
    match side {
        Side::Red => k,
        Side::Blue => k.mirrored(),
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
        let e = "ppo".parse::<Spec>().unwrap_err();
        assert!(e.contains("\"ppo\"") && e.contains(NAMES), "{e}");
    }

    #[test]
    fn blue_keys_are_mirrored() {
        assert_eq!(game_keys(Side::Red, 2), Keys::from_bits(2));
        assert_eq!(game_keys(Side::Blue, 2), Keys::from_bits(1));
        assert_eq!(game_keys(Side::Blue, 4), Keys::from_bits(4));
    }

    #[test]
    fn random_agents_are_reproducible_and_use_every_action() {
        let obs = [0.0; 12];
        let mut a = Agent::new(Spec::Random, Side::Red, 5);
        let mut b = Agent::new(Spec::Random, Side::Red, 5);
        let xs: Vec<u32> = (0..200).map(|_| a.act(&obs)).collect();
        let ys: Vec<u32> = (0..200).map(|_| b.act(&obs)).collect();
        assert_eq!(xs, ys);
        assert!((0..8).all(|k| xs.contains(&k)));
        assert!(xs.iter().all(|&k| k < 8));
        let mut blue = Agent::new(Spec::Random, Side::Blue, 5);
        let zs: Vec<u32> = (0..200).map(|_| blue.act(&obs)).collect();
        assert_ne!(xs, zs, "red and blue draw from different streams");
    }
}
