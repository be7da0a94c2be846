//! Playing Pen Football: `pen match` (many first-goal episodes, tallied) and the recorded
//! game of `pen watch`.

use super::agents::Spec;
use super::preset_name;
use super::trajectory::{Mode, Trajectory};
use anyhow::{Result, anyhow, bail};
use soccerlab_core::pen::{self, Keys, Preset, env::Config};
pub use soccerlab_core::play::Tally;

/// The most ticks one recorded game may last: an hour of play at 30 ticks per second
/// (what a GIF can reasonably hold; `--ticks` is checked against it before anything is
/// allocated).
pub const MAX_RECORD_TICKS: u32 = 108_000;

/// The game keys `side` holds for its own-frame `action` (blue's left and right swap).
pub fn game_keys(side: pen::Side, action: u32) -> Keys {
    let k = Keys::from_bits(action as u8);
    match side {
        pen::Side::Red => k,
        pen::Side::Blue => k.mirrored(),
    }
}

/// Plays one game from kickoff and records it: with [`Mode::FirstGoal`] until the first
/// goal, with [`Mode::Rounds`] until a side has 10 goals; in both at most `ticks` ticks. It
/// is game 0 of a match with the same `seed` ([`soccerlab_core::play`]).
pub fn record(
    preset: Preset,
    seed: u64,
    red: &Spec,
    blue: &Spec,
    mode: Mode,
    ticks: u32,
) -> Result<Trajectory> {
    if ticks == 0 {
        bail!("--ticks must be at least 1");
    }
    if ticks > MAX_RECORD_TICKS {
        bail!("--ticks {ticks} is above the limit of {MAX_RECORD_TICKS} (an hour of play)");
    }
    let mut cfg = Config::two_player(preset);
    cfg.max_ticks = ticks;
    cfg.end_on_goal = mode == Mode::FirstGoal;
    let mut env = pen::Env::new(cfg).map_err(|e| anyhow!("{e}"))?;
    let mut keys = Vec::new();
    let (mut r, mut b) = (red.load()?, blue.load()?);
    soccerlab_core::play::pen_game(&mut env, &mut r, &mut b, seed, |_, a| {
        let k = [
            game_keys(pen::Side::Red, a[0]),
            game_keys(pen::Side::Blue, a[1]),
        ];
        keys.push([k[0].bits(), k[1].bits()]);
    })
    .map_err(|e| anyhow!("{e}"))?;
    Ok(Trajectory {
        preset: preset_name(preset).into(),
        seed,
        mode,
        red: short_name(red),
        blue: short_name(blue),
        keys,
        digest: env.game().digest(),
    })
}

/// An agent's name as a recording stores it (at most
/// [`super::trajectory::MAX_NAME`] bytes: a long file path keeps its end).
fn short_name(s: &Spec) -> String {
    let n = s.name();
    let max = super::trajectory::MAX_NAME;
    if n.len() <= max {
        return n;
    }
    let mut cut = n.len() - (max - 3);
    while !n.is_char_boundary(cut) {
        cut += 1;
    }
    format!("...{}", &n[cut..])
}

/// A match's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct MatchSpec {
    /// Physics preset.
    pub preset: Preset,
    /// Red's agent.
    pub red: Spec,
    /// Blue's agent.
    pub blue: Spec,
    /// Episodes.
    pub games: u64,
    /// Base seed (game `g` is seeded `episode_seed(seed, g)`).
    pub seed: u64,
    /// Truncation (`time_steps >= max_ticks`; the original's 1800).
    pub max_ticks: u32,
    /// Rating-game cap (the original's Elo scripts: 500); unfinished = draw.
    pub cap: Option<u32>,
    /// Kick-off jitter in [0, 1] (0: the original's fixed kick-off; against a deterministic
    /// bot a greedy agent then plays one game over and over).
    pub jitter: f32,
}

/// Plays the match: `games` two-player games of `soccerlab_core::pen::env` (first goal
/// ends one, §7) between the two agents ([`soccerlab_core::play::pen_match`]). `tick` is
/// called after each game (progress).
pub fn play_match(m: &MatchSpec, mut tick: impl FnMut(u64)) -> Result<Tally> {
    if m.games == 0 {
        bail!("--games must be at least 1");
    }
    let mut cfg = Config::two_player(m.preset);
    cfg.max_ticks = m.max_ticks;
    cfg.match_cap = m.cap;
    cfg.start_jitter = m.jitter;
    let mut env = pen::Env::new(cfg).map_err(|e| anyhow!("pen match: {e}"))?;
    let (mut r, mut b) = (m.red.load()?, m.blue.load()?);
    soccerlab_core::play::pen_match(&mut env, &mut r, &mut b, m.seed, m.games, |g, _| {
        tick(g + 1)
    })
    .map_err(|e| anyhow!("pen match: {e}"))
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
        t.ticks as f64 / t.games().max(1) as f64,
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
            jitter: 0.0,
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
            let t = play_match(&spec(red.clone(), blue.clone(), 1, seed), |_| {}).unwrap();
            let traj = record(Preset::Classic, seed, &red, &blue, Mode::FirstGoal, 1800).unwrap();
            assert_eq!(traj.keys.len() as u64, t.ticks, "{red} vs {blue}");
            let r = super::super::trajectory::replay(&traj, "t", 1, |_, _| {}).unwrap();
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
