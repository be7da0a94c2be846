//! Pen Football on the host: agents named on the command line, matches, GIF/SVG rendering
//! and trajectory files (`.slpt`) that replay bit for bit through the physics.
//!
//! | command | what | module |
//! |---|---|---|
//! | `soccerlab pen match` | N first-goal episodes, tallied | [`play`] |
//! | `soccerlab pen watch` | one game rendered as a GIF (and SVG), optionally recorded | [`play`], [`render`], [`trajectory`] |
//! | `soccerlab pen replay` | a recorded game re-simulated, verified, rendered | [`trajectory`], [`render`] |
//!
//! Seeds follow the one rule of `soccerlab_core::rng` (`soccerlab_core::play`): game `g` of
//! a match with seed `s` is seeded `episode_seed(s, g)` (`s` itself for game 0), and each
//! agent draws from the stream of its seat (red 0, blue 1). `watch` with seed `s` plays
//! exactly game 0 of `match` with seed `s` (and goes on past the first goal unless
//! `--first-goal`).

pub mod agents;
pub mod drills;
pub mod play;
pub mod render;
pub mod trajectory;

use anyhow::{Result, bail};
use soccerlab_core::pen::{Game, Preset, Side};
use soccerlab_core::trace::Fnv64;
use std::fmt::Write as _;
use std::path::Path;
use trajectory::{Replayed, Trajectory};

/// A preset by name: `classic` (every quirk of the original) or `default`.
pub fn parse_preset(s: &str) -> Result<Preset> {
    match Preset::from_name(s) {
        Some(p) => Ok(p),
        None => bail!(
            "unknown pen preset {:?} (known: {})",
            agents::clip(s),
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

/// Re-simulates `t` (checking its digest; `name` is used in errors), keeping a frame every
/// `every` ticks, and writes the GIF and/or SVG animation.
pub fn render_trajectory(
    t: &Trajectory,
    name: &str,
    every: u32,
    gif: Option<&Path>,
    svg: Option<&Path>,
) -> Result<Replayed> {
    if every == 0 {
        bail!("--every must be at least 1");
    }
    let r = trajectory::replay(t, name, every)?;
    let labels = render::Labels {
        red: t.red.clone(),
        blue: t.blue.clone(),
    };
    if let Some(p) = gif {
        render::write_gif(p, &r.snapshots, &labels)?;
    }
    if let Some(p) = svg {
        render::write_svg(p, &r.snapshots, &labels)?;
    }
    Ok(r)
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

/// FNV-1a digest of the physics state of a game: preset, then red, blue (x, y, vx, vy as
/// the raw I32F32 bits, little-endian i64; the two jump flags as bytes), the ball (x, y,
/// vx, vy), the scores and `time_steps` (u32). This is what trajectory files store.
pub fn game_digest(g: &Game) -> u64 {
    let mut h = Fnv64::new();
    h.u8(match g.rules.preset {
        Preset::Classic => 0,
        Preset::Default => 1,
    });
    for p in [&g.red, &g.blue] {
        for v in [p.x, p.y, p.vx, p.vy] {
            h.u64(v.to_bits() as u64);
        }
        h.u8(p.can_double_jump as u8);
        h.u8(p.latch as u8);
    }
    for v in [g.ball.x, g.ball.y, g.ball.vx, g.ball.vy] {
        h.u64(v.to_bits() as u64);
    }
    h.u32(g.score_red);
    h.u32(g.score_blue);
    h.u32(g.time_steps);
    h.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use soccerlab_core::pen::Keys;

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
        let d0 = game_digest(&a);
        assert_ne!(d0, game_digest(&Game::new(Preset::Default)));
        a.step(Keys::NONE, Keys::NONE);
        assert_ne!(d0, game_digest(&a));
        let mut b = Game::new(Preset::Classic);
        b.step(Keys::NONE, Keys::NONE);
        assert_eq!(game_digest(&a), game_digest(&b));
    }
}
