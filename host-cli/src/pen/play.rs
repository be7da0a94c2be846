//! Playing Pen Football: `pen match` (many first-goal episodes, tallied) and the recorded
//! game of `pen watch`.

use super::agents::{Agent, Spec, game_keys};
use super::preset_name;
use super::trajectory::{Mode, Trajectory};
use anyhow::{Result, bail};
use soccerlab_core::pen::{Game, Preset, Side};
use soccerlab_core::rng::Rng;

/// The seed of episode `g` of a match seeded `seed`.
pub const fn episode_seed(seed: u64, g: u64) -> u64 {
    Rng::derive_seed(seed, g)
}

/// The agents of an episode, red and blue.
fn agents(red: Spec, blue: Spec, episode_seed: u64) -> [Agent; 2] {
    [
        Agent::new(red, Side::Red, episode_seed),
        Agent::new(blue, Side::Blue, episode_seed),
    ]
}

/// Plays one game from kickoff on the physics and records it: with [`Mode::FirstGoal`]
/// until the first goal, with [`Mode::Rounds`] until a side has 10 goals; in both at most
/// `ticks` ticks. The agents are seeded as in episode 0 of a match with the same `seed`.
pub fn record(
    preset: Preset,
    seed: u64,
    red: Spec,
    blue: Spec,
    mode: Mode,
    ticks: u32,
) -> Result<Trajectory> {
    if ticks == 0 {
        bail!("--ticks must be at least 1");
    }
    let mut game = Game::new(preset);
    let mut ag = agents(red, blue, episode_seed(seed, 0));
    let mut keys = Vec::with_capacity(ticks as usize);
    let mut obs = [0.0f32; 12];
    for _ in 0..ticks {
        game.observation_for(Side::Red, &mut obs);
        let r = game_keys(Side::Red, ag[0].act(&obs));
        game.observation_for(Side::Blue, &mut obs);
        let b = game_keys(Side::Blue, ag[1].act(&obs));
        keys.push([r.bits(), b.bits()]);
        let ev = game.step(r, b);
        if ev.terminated || (mode == Mode::FirstGoal && ev.scored.is_some()) {
            break;
        }
    }
    Ok(Trajectory {
        preset: preset_name(preset).into(),
        seed,
        mode,
        red: red.name().into(),
        blue: blue.name().into(),
        keys,
        digest: super::game_digest(&game),
    })
}

/// A match's settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MatchSpec {
    /// Physics preset.
    pub preset: Preset,
    /// Red's agent.
    pub red: Spec,
    /// Blue's agent.
    pub blue: Spec,
    /// Episodes.
    pub games: u64,
    /// Base seed (episode `g` uses [`episode_seed`]`(seed, g)`).
    pub seed: u64,
    /// Truncation (`time_steps >= max_ticks`; the original's 1800).
    pub max_ticks: u32,
    /// Rating-game cap (the original's Elo scripts: 500); unfinished = draw.
    pub cap: Option<u32>,
}

/// Match tallies.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Tally {
    /// Episodes red won.
    pub red: u64,
    /// Episodes blue won.
    pub blue: u64,
    /// Episodes nobody won (truncated).
    pub draws: u64,
    /// Ticks over all episodes.
    pub ticks: u64,
    /// Shortest and longest episode.
    pub min_len: u32,
    /// Longest episode.
    pub max_len: u32,
}

impl Tally {
    /// Episodes tallied.
    pub const fn games(&self) -> u64 {
        self.red + self.blue + self.draws
    }

    /// Mean episode length in ticks.
    pub fn mean_len(&self) -> f64 {
        self.ticks as f64 / self.games().max(1) as f64
    }
}

/// Plays the match: `games` two-player episodes of `soccerlab_core::pen::env` (first goal
/// ends one, §7), each agent acting on its own observation. `tick` is called after each
/// episode (progress).
pub fn play_match(m: &MatchSpec, mut tick: impl FnMut(u64)) -> Result<Tally> {
    use soccerlab_core::Env as _;
    use soccerlab_core::pen::env::{Config, Env, MatchResult};
    if m.games == 0 {
        bail!("--games must be at least 1");
    }
    let mut cfg = Config::two_player(m.preset);
    cfg.max_ticks = m.max_ticks;
    cfg.match_cap = m.cap;
    let mut env = Env::new(cfg).map_err(|e| anyhow::anyhow!("pen match: {e}"))?;
    let mut t = Tally {
        min_len: u32::MAX,
        ..Tally::default()
    };
    let mut obs = [0.0f32; 12];
    let mut rewards = [0.0f32; 2];
    for g in 0..m.games {
        let s = episode_seed(m.seed, g);
        env.reset(s);
        let mut ag = agents(m.red, m.blue, s);
        loop {
            let mut actions = [0u32; 2];
            for (i, a) in ag.iter_mut().enumerate() {
                env.observe(i, &mut obs)
                    .map_err(|e| anyhow::anyhow!("observing agent {i}: {e}"))?;
                actions[i] = a.act(&obs);
            }
            let st = env
                .step(&actions, &mut rewards)
                .map_err(|e| anyhow::anyhow!("episode {g}: {e}"))?;
            if st.done() {
                break;
            }
        }
        match env.result() {
            Some(MatchResult::Red) => t.red += 1,
            Some(MatchResult::Blue) => t.blue += 1,
            Some(MatchResult::Draw) | None => t.draws += 1,
        }
        let len = env.ticks();
        t.ticks += u64::from(len);
        t.min_len = t.min_len.min(len);
        t.max_len = t.max_len.max(len);
        tick(g + 1);
    }
    Ok(t)
}

/// The tally as the command prints it.
pub fn report(m: &MatchSpec, t: &Tally) -> String {
    format!(
        "{} (red) vs {} (blue), {} preset, {} games, seed {}\nred wins {}, blue wins {}, draws {}\nmean episode length {:.1} ticks (min {}, max {})\n",
        m.red,
        m.blue,
        preset_name(m.preset),
        t.games(),
        m.seed,
        t.red,
        t.blue,
        t.draws,
        t.mean_len(),
        t.min_len,
        t.max_len
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(red: Spec, blue: Spec, games: u64, seed: u64) -> MatchSpec {
        MatchSpec {
            preset: Preset::Classic,
            red,
            blue,
            games,
            seed,
            max_ticks: 1800,
            cap: None,
        }
    }

    #[test]
    fn atul_mirror_match_is_blue_at_tick_76() {
        let t = play_match(&spec(Spec::Atul, Spec::Atul, 5, 3), |_| {}).unwrap();
        assert_eq!((t.red, t.blue, t.draws), (0, 5, 0));
        assert_eq!((t.min_len, t.max_len), (76, 76));
    }

    #[test]
    fn watch_plays_episode_zero_of_the_match() {
        for (red, blue, seed) in [
            (Spec::Random, Spec::Random, 1),
            (Spec::Atul, Spec::Random, 2),
            (Spec::Random, Spec::Atul, 9),
        ] {
            let t = play_match(&spec(red, blue, 1, seed), |_| {}).unwrap();
            let traj = record(Preset::Classic, seed, red, blue, Mode::FirstGoal, 1800).unwrap();
            assert_eq!(traj.keys.len() as u64, t.ticks, "{red} vs {blue}");
            let r = super::super::trajectory::replay(&traj, "t", 1).unwrap();
            let won = (r.game.score_red, r.game.score_blue);
            assert_eq!(won, (t.red as u32, t.blue as u32), "{red} vs {blue}");
        }
    }

    #[test]
    fn matches_are_deterministic_and_caps_make_draws() {
        let a = play_match(&spec(Spec::Random, Spec::Random, 20, 7), |_| {}).unwrap();
        let b = play_match(&spec(Spec::Random, Spec::Random, 20, 7), |_| {}).unwrap();
        assert_eq!(a, b);
        let mut capped = spec(Spec::Dummy, Spec::Dummy, 3, 1);
        capped.cap = Some(500);
        let t = play_match(&capped, |_| {}).unwrap();
        assert_eq!((t.draws, t.ticks), (3, 1500));
        assert!(play_match(&spec(Spec::Atul, Spec::Atul, 0, 1), |_| {}).is_err());
    }
}
