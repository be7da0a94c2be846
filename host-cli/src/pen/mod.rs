//! Pen Football commands: matches, watching a game as a GIF (and SVG), replaying a
//! recording. Agents, matches, recordings and drills are `soccerlab_std::pen`; the renderer
//! is [`render`].
//!
//! | command | what | module |
//! |---|---|---|
//! | `soccerlab pen match` | N first-goal episodes, tallied | [`play`] |
//! | `soccerlab pen watch` | one game rendered as a GIF (and SVG), optionally recorded | [`play`], [`render`], [`trajectory`] |
//! | `soccerlab pen replay` | a recorded game re-simulated, verified, rendered | [`trajectory`], [`render`] |
//! | `soccerlab pen web` | the browser page (the core as WebAssembly) written or served | [`web`] |

pub mod demo;
pub mod elo_cmd;
pub mod render;
pub mod train;
pub mod web;

pub use soccerlab_std::pen::{
    agents, drills, parse_preset, play, preset_arg, preset_name, summary, trajectory,
};

use anyhow::{Result, bail};
use std::path::Path;
use trajectory::{Replayed, Trajectory};

/// Re-simulates `t` (checking its digest; `name` is used in errors), keeping a frame every
/// `every` ticks, and writes the GIF and/or SVG animation; returns the replay and the
/// number of frames.
pub fn render_trajectory(
    t: &Trajectory,
    name: &str,
    every: u32,
    gif: Option<&Path>,
    svg: Option<&Path>,
) -> Result<(Replayed, usize)> {
    if every == 0 {
        bail!("--every must be at least 1");
    }
    let mut snapshots = Vec::new();
    let r = trajectory::replay(t, name, every, |g, goal| {
        snapshots.push(render::Snapshot::of(g, goal))
    })?;
    let labels = render::Labels {
        red: t.red.clone(),
        blue: t.blue.clone(),
    };
    if let Some(p) = gif {
        render::write_gif(p, &snapshots, &labels)?;
    }
    if let Some(p) = svg {
        render::write_svg(p, &snapshots, &labels)?;
    }
    Ok((r, snapshots.len()))
}
