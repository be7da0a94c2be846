//! Pen Football on the host: agents by name, matches and recorded games, trajectory files
//! (`.slpt`) that replay bit for bit through the physics, drill runs.
//!
//! Seeds follow the one rule of `soccerlab_core::rng` (`soccerlab_core::play`): game `g` of
//! a match with seed `s` is seeded `episode_seed(s, g)` (`s` itself for game 0), and each
//! agent draws from the stream of its seat (red 0, blue 1). A recorded game with seed `s`
//! is exactly game 0 of a match with seed `s` (and goes on past the first goal unless it
//! is recorded in first-goal mode).

pub mod agents;
pub mod drills;
pub mod elo;
pub mod league;
pub mod play;
pub mod policy;
pub mod remote;
pub mod train;
pub mod trajectory;

use anyhow::{Result, bail};
use soccerlab_core::pen::{Preset, Side};
use std::fmt::Write as _;
use trajectory::{Replayed, Trajectory};

/// A preset by name: `classic` (every quirk of the original) or `default`.
pub fn parse_preset(s: &str) -> Result<Preset> {
    match Preset::from_name(s) {
        Some(p) => Ok(p),
        None => bail!(
            "unknown pen preset {:?} (known: {})",
            crate::clip(s),
            Preset::NAMES.join(", ")
        ),
    }
}

/// The name of a preset, as [`parse_preset`] reads it.
pub const fn preset_name(p: Preset) -> &'static str {
    p.name()
}

/// [`parse_preset`] for clap's `value_parser`.
pub fn preset_arg(s: &str) -> Result<Preset, String> {
    parse_preset(s).map_err(|e| e.to_string())
}

/// One paragraph on a replayed game: sides, score, ticks, goals.
pub fn summary(t: &Trajectory, r: &Replayed) -> String {
    let mut s = format!(
        "{} (red) {} - {} {} (blue), {} preset, seed {}, {} mode, {} ticks",
        t.red,
        r.game.score_red,
        r.game.score_blue,
        t.blue,
        t.preset,
        t.seed,
        t.mode.name(),
        t.keys.len()
    );
    if !r.goals.is_empty() {
        s.push_str("\ngoals:");
        for (side, tick) in &r.goals {
            let who = match side {
                Side::Red => "red",
                Side::Blue => "blue",
            };
            let _ = write!(s, " {who}@{tick}");
        }
    }
    let _ = write!(s, "\ndigest {:016x}", t.digest);
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use soccerlab_core::pen::{Game, Keys};

    #[test]
    fn presets_parse_and_unknown_ones_are_listed() {
        assert_eq!(parse_preset("classic").unwrap(), Preset::Classic);
        assert_eq!(
            parse_preset(preset_name(Preset::Default)).unwrap(),
            Preset::Default
        );
        let e = parse_preset("fixed").unwrap_err().to_string();
        assert!(
            e.contains("unknown pen preset") && e.contains("classic, default"),
            "{e}"
        );
    }

    #[test]
    fn digest_sees_every_tick_and_the_preset() {
        let mut a = Game::new(Preset::Classic);
        let d0 = a.digest();
        assert_ne!(d0, Game::new(Preset::Default).digest());
        a.step(Keys::NONE, Keys::NONE);
        assert_ne!(d0, a.digest());
        let mut b = Game::new(Preset::Classic);
        b.step(Keys::NONE, Keys::NONE);
        assert_eq!(a.digest(), b.digest());
    }
}
