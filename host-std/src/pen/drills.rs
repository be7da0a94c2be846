//! `soccerlab pen drill`: an agent (red) on one of the drills of `reference/pen-football.md`
//! §11, or on the curriculum mix, episode after episode.

use super::agents::Spec;
use anyhow::{Result, anyhow, bail};
use soccerlab_core::Env as _;
use soccerlab_core::pen::{Preset, env};
use soccerlab_core::policy::{self, Policy};
use soccerlab_core::rng::episode_seed;

/// What a drill run measured.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DrillTally {
    /// Episodes played.
    pub episodes: u32,
    /// Episodes that ended by the drill's termination rule (a goal, a wall hit).
    pub terminated: u32,
    /// Sum over episodes of the episode return.
    pub total_return: f64,
    /// Steps over all episodes.
    pub steps: u64,
}

/// The drill (or `curriculum`) named `name` with parameter `par` (the middle of the drill's
/// range when `None`), checked. The curriculum draws its own parameters: giving one is an
/// error.
pub fn config(preset: Preset, name: &str, par: Option<f32>) -> Result<env::Config> {
    if name == "curriculum" {
        if let Some(p) = par {
            bail!("the curriculum draws each episode's drill and par; --par {p} does not apply");
        }
        return Ok(env::Config::curriculum(preset));
    }
    let drill = soccerlab_core::pen::drill::Drill::from_name(name)
        .map_err(|e| anyhow!("drill {:?}: {e}", crate::clip(name)))?;
    let (lo, hi) = drill.par_range();
    let par = par.unwrap_or(0.5 * (lo + hi));
    env::Config::drill_named(preset, name, par).map_err(|e| anyhow!("drill {name:?}: {e}"))
}

/// Plays `episodes` episodes of a drill with `agent` as red (episode `k` seeded
/// `episode_seed(seed, k)`, the agent on the stream of seat 0).
pub fn run(cfg: env::Config, agent: &Spec, episodes: u32, seed: u64) -> Result<DrillTally> {
    if episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    let mut e = env::Env::new(cfg).map_err(|e| anyhow!("{e}"))?;
    let mut t = DrillTally::default();
    let mut r = [0f32; 1];
    let mut a = agent.load()?;
    for ep in 0..episodes {
        let ep_seed = episode_seed(seed, ep as u64);
        e.reset(ep_seed);
        Policy::<env::Env>::reset(&mut a, policy::stream(ep_seed, 0));
        let mut ret = 0f64;
        loop {
            let s = e
                .step(&[a.act(&e, 0)], &mut r)
                .map_err(|e| anyhow!("{e}"))?;
            ret += r[0] as f64;
            t.steps += 1;
            if s.done() {
                t.terminated += s.terminated as u32;
                break;
            }
        }
        t.episodes += 1;
        t.total_return += ret;
    }
    Ok(t)
}
