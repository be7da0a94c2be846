//! Trajectory files (`.slpt`): one Pen Football game as the keys both sides held each
//! tick, enough to replay it bit for bit through the physics (`soccerlab_core::pen::Game`).
//!
//! Framing: [`crate::checkpoint`] with kind tag [`KIND`] (`PENT`): magic, format version,
//! length, postcard payload ([`Trajectory`]), FNV-1a checksum. The payload records the
//! preset, the seed the agents were seeded from, the [`Mode`] (when the game stops), the
//! agent names (for display), the keys per tick (`Keys::bits`, game key space: blue's are
//! not mirrored) and the physics digest ([`Game::digest`]) of the state after the last tick,
//! which a replay must reproduce. A file is checked before it is replayed: a known preset,
//! agent names of at most [`MAX_NAME`] bytes, at most [`super::play::MAX_RECORD_TICKS`]
//! ticks, every key below 8.

use super::parse_preset;
use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};
use soccerlab_core::pen::{Game, Keys, Side};
use std::path::Path;

/// Kind tag of trajectory files.
pub const KIND: [u8; 4] = *b"PENT";

/// When a recorded game stops.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Mode {
    /// The human two-player game (reference §7): rounds reset after each goal; stops when a
    /// side has 10 goals or at the tick limit.
    Rounds,
    /// The training episode: stops at the first goal or at the tick limit.
    FirstGoal,
}

impl Mode {
    /// Short name for messages.
    pub const fn name(self) -> &'static str {
        match self {
            Mode::Rounds => "rounds",
            Mode::FirstGoal => "first-goal",
        }
    }
}

/// A recorded game.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Preset name (`classic` or `default`).
    pub preset: String,
    /// The seed the agents' random streams came from.
    pub seed: u64,
    /// When the game stopped.
    pub mode: Mode,
    /// Red's agent name.
    pub red: String,
    /// Blue's agent name.
    pub blue: String,
    /// Per tick, the game keys of red and blue (`Keys::bits`: 1 left, 2 right, 4 jump).
    pub keys: Vec<[u8; 2]>,
    /// [`Game::digest`] after the last tick.
    pub digest: u64,
}

/// The longest agent name a trajectory may carry, in bytes.
pub const MAX_NAME: usize = 64;

impl Trajectory {
    /// Checks everything a replay relies on (module docs); `name` (the file) is used in
    /// errors.
    pub fn validate(&self, name: &str) -> Result<()> {
        parse_preset(&self.preset).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
        for (side, n) in [("red", &self.red), ("blue", &self.blue)] {
            if n.len() > MAX_NAME {
                bail!(
                    "{name} is corrupt: the {side} agent's name has {} bytes (at most {MAX_NAME})",
                    n.len()
                );
            }
        }
        let max = super::play::MAX_RECORD_TICKS as usize;
        if self.keys.len() > max {
            bail!(
                "{name} is corrupt: {} ticks (a recording holds at most {max})",
                self.keys.len()
            );
        }
        if let Some((i, [r, b])) = self
            .keys
            .iter()
            .enumerate()
            .find(|(_, [r, b])| *r > 7 || *b > 7)
        {
            bail!("{name} is corrupt: key bits {r}, {b} at tick {i} (each must be below 8)");
        }
        Ok(())
    }
}

/// A trajectory re-simulated.
#[derive(Clone, Debug)]
pub struct Replayed {
    /// The final state.
    pub game: Game,
    /// Every goal: who scored, after which tick.
    pub goals: Vec<(Side, u32)>,
}

/// Replays `t` through the physics, handing `frame` the state at tick 0, every `every`
/// ticks (`every >= 1`) and after the last tick, with the last goal so far, and checks the
/// final digest. `name` (the file) is used in errors.
pub fn replay(
    t: &Trajectory,
    name: &str,
    every: u32,
    mut frame: impl FnMut(&Game, Option<(Side, u32)>),
) -> Result<Replayed> {
    t.validate(name)?;
    let preset = parse_preset(&t.preset).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    let every = every.max(1);
    let mut game = Game::new(preset);
    let mut last_goal = None;
    let mut goals = Vec::new();
    frame(&game, None);
    let n = t.keys.len();
    for (i, &[r, b]) in t.keys.iter().enumerate() {
        let ev = game.step(Keys::from_bits(r), Keys::from_bits(b));
        if let Some(side) = ev.scored {
            last_goal = Some((side, ev.time_steps));
            goals.push((side, ev.time_steps));
        }
        if ev.time_steps.is_multiple_of(every) || i + 1 == n {
            frame(&game, last_goal);
        }
    }
    let got = game.digest();
    if got != t.digest {
        bail!(
            "{name}: trajectory does not replay: digest {got:016x} expected {:016x} after {n} ticks",
            t.digest
        );
    }
    Ok(Replayed { game, goals })
}

/// Writes `t` atomically.
pub fn save(path: &Path, t: &Trajectory) -> Result<()> {
    crate::checkpoint::save(path, KIND, t)
}

/// Reads a trajectory (framing checked; replay with [`replay`]).
pub fn load(path: &Path) -> Result<Trajectory> {
    crate::checkpoint::load(path, KIND)
}

#[cfg(test)]
mod tests {
    use super::*;
    use soccerlab_core::pen::Preset;

    fn recorded(keys: Vec<[u8; 2]>) -> Trajectory {
        let mut g = Game::new(Preset::Classic);
        for &[r, b] in &keys {
            g.step(Keys::from_bits(r), Keys::from_bits(b));
        }
        Trajectory {
            preset: "classic".into(),
            seed: 1,
            mode: Mode::Rounds,
            red: "random".into(),
            blue: "random".into(),
            keys,
            digest: g.digest(),
        }
    }

    #[test]
    fn replays_and_snapshots_every_k_ticks_plus_the_last() {
        let t = recorded((0..10u8).map(|i| [i % 8, (i * 3) % 8]).collect());
        let mut ticks = Vec::new();
        let r = replay(&t, "t", 4, |g, _| ticks.push(g.time_steps)).unwrap();
        assert_eq!(ticks, vec![0, 4, 8, 10]);
        let mut frames = 0;
        replay(&t, "t", 1, |_, _| frames += 1).unwrap();
        assert_eq!(frames, 11);
        assert_eq!(r.game.time_steps, 10);
    }

    #[test]
    fn a_changed_key_or_digest_is_refused() {
        let mut t = recorded(vec![[2, 1]; 40]);
        t.keys[3] = [0, 1];
        let e = replay(&t, "x.slpt", 1, |_, _| {}).unwrap_err().to_string();
        assert!(
            e.contains("x.slpt: trajectory does not replay: digest"),
            "{e}"
        );
        assert!(e.contains("expected"), "{e}");
        let mut bad = recorded(vec![[2, 1]; 3]);
        bad.keys[1] = [9, 0];
        let e = replay(&bad, "y", 1, |_, _| {}).unwrap_err().to_string();
        assert!(e.contains("y is corrupt: key bits 9"), "{e}");
        let mut p = recorded(vec![]);
        p.preset = "fancy".into();
        assert!(
            replay(&p, "z", 1, |_, _| {})
                .unwrap_err()
                .to_string()
                .contains("unknown pen preset")
        );
    }

    #[test]
    fn huge_names_and_recordings_are_refused_before_replay() {
        let mut t = recorded(vec![[0, 0]; 2]);
        t.red = "x".repeat(10_000_000);
        let e = replay(&t, "n.slpt", 1, |_, _| {}).unwrap_err().to_string();
        assert!(e.contains("red agent's name has 10000000 bytes"), "{e}");
        let mut t = recorded(vec![]);
        t.keys = vec![[0, 0]; super::super::play::MAX_RECORD_TICKS as usize + 1];
        let e = replay(&t, "k.slpt", 1, |_, _| {}).unwrap_err().to_string();
        assert!(e.contains("ticks (a recording holds at most"), "{e}");
    }

    #[test]
    fn round_trips_through_the_checkpoint_framing() {
        let t = recorded(vec![[4, 0], [0, 4]]);
        let bytes = crate::checkpoint::encode(KIND, &t).unwrap();
        let back: Trajectory = crate::checkpoint::decode(&bytes, KIND, "f").unwrap();
        assert_eq!(back, t);
    }
}
