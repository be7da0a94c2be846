//! Games and matches between policies: what `soccerlab pen match` tallies, `pen watch`
//! records, and the Elo ratings (`crate::rating`) are computed from.
//!
//! A Pen Football game is one episode of the two-player environment ([`pen::Env`]) with red
//! and blue each played by a [`Policy`] on its own observation. Game `g` of a match seeded
//! `s` is seeded `episode_seed(s, g)` (the one rule of [`crate::rng`]), and each policy
//! starts it with the stream of its seat ([`crate::policy::stream`]: red 0, blue 1), so a
//! game depends only on its seed and the two policies — the CLI, the Python versus
//! environments and the rating matches play the same game from the same seed.

use crate::env::Env as _;
use crate::pen::{self, env::MatchResult};
use crate::policy::{self, Policy};
use crate::rng::episode_seed;

/// How one game ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Game {
    /// The winner, or a draw (the episode was cut by a time limit or a rating cap).
    pub result: MatchResult,
    /// Ticks played.
    pub ticks: u32,
    /// The environment's digest at the end (what a recording is checked against).
    pub digest: u64,
}

/// Plays one game of `env` (a two-player Pen Football environment, reset here with `seed`)
/// between `red` and `blue`; `on_step` sees every step's actions (own frames) before it is
/// played.
pub fn pen_game<R: Policy<pen::Env> + ?Sized, B: Policy<pen::Env> + ?Sized>(
    env: &mut pen::Env,
    red: &mut R,
    blue: &mut B,
    seed: u64,
    mut on_step: impl FnMut(&pen::Env, [u32; 2]),
) -> Result<Game, GameError> {
    if env.agents() != 2 {
        return Err(GameError::NotTwoPlayer);
    }
    env.reset(seed);
    red.reset(policy::stream(seed, 0));
    blue.reset(policy::stream(seed, 1));
    let mut rewards = [0.0f32; 2];
    loop {
        let actions = [red.act(env, 0), blue.act(env, 1)];
        on_step(env, actions);
        let status = env.step(&actions, &mut rewards).map_err(GameError::Step)?;
        if status.done() {
            break;
        }
    }
    Ok(Game {
        result: env.result().unwrap_or(MatchResult::Draw),
        ticks: env.ticks(),
        digest: env.digest(),
    })
}

/// Why a game could not be played.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GameError {
    /// The environment is not two-player Pen Football (a drill, the curriculum).
    NotTwoPlayer,
    /// A policy chose an action the environment refused.
    Step(crate::env::StepError),
}

impl core::fmt::Display for GameError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            GameError::NotTwoPlayer => {
                f.write_str("a game needs the two-player Pen Football environment")
            }
            GameError::Step(e) => write!(f, "a policy's action was refused: {e}"),
        }
    }
}

/// The tallies of a match.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Tally {
    /// Games red won.
    pub red: u64,
    /// Games blue won.
    pub blue: u64,
    /// Games nobody won.
    pub draws: u64,
    /// Ticks over all games.
    pub ticks: u64,
    /// The shortest game (`u32::MAX` before any).
    pub min_len: u32,
    /// The longest game.
    pub max_len: u32,
}

impl Tally {
    /// No games yet.
    pub const EMPTY: Tally = Tally {
        red: 0,
        blue: 0,
        draws: 0,
        ticks: 0,
        min_len: u32::MAX,
        max_len: 0,
    };

    /// Counts one game.
    pub fn add(&mut self, g: &Game) {
        match g.result {
            MatchResult::Red => self.red += 1,
            MatchResult::Blue => self.blue += 1,
            MatchResult::Draw => self.draws += 1,
        }
        self.ticks += u64::from(g.ticks);
        self.min_len = self.min_len.min(g.ticks);
        self.max_len = self.max_len.max(g.ticks);
    }

    /// Games tallied.
    pub const fn games(&self) -> u64 {
        self.red + self.blue + self.draws
    }
}

/// Plays games `0..games` of a match seeded `seed` between `red` and `blue` (module docs),
/// calling `on_game` after each.
pub fn pen_match<R: Policy<pen::Env> + ?Sized, B: Policy<pen::Env> + ?Sized>(
    env: &mut pen::Env,
    red: &mut R,
    blue: &mut B,
    seed: u64,
    games: u64,
    mut on_game: impl FnMut(u64, &Game),
) -> Result<Tally, GameError> {
    let mut t = Tally::EMPTY;
    for g in 0..games {
        let game = pen_game(env, red, blue, episode_seed(seed, g), |_, _| {})?;
        t.add(&game);
        on_game(g, &game);
    }
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pen::{Preset, env::Config};
    use crate::policy::pen::{Atul, Bot};
    use crate::policy::{Seats, Versus};

    fn env(preset: Preset) -> pen::Env {
        pen::Env::new(Config::two_player(preset)).unwrap()
    }

    #[test]
    fn atul_against_itself_in_classic_is_blue_at_tick_76() {
        let mut e = env(Preset::Classic);
        let t = pen_match(&mut e, &mut Atul, &mut Atul, 3, 5, |_, _| {}).unwrap();
        assert_eq!((t.red, t.blue, t.draws), (0, 5, 0));
        assert_eq!((t.min_len, t.max_len), (76, 76));
    }

    #[test]
    fn a_match_game_is_the_versus_environment_played_by_hand() {
        // The same game through `Versus` (blue the bot, red's actions given from outside)
        // and through `pen_game`: the same digests, step for step.
        for seed in [1u64, 2, 9] {
            let mut red = Bot::from_name("random").unwrap();
            let mut e = env(Preset::Default);
            let mut digests = heapless::Vec::<u64, 2048>::new();
            let mut acts = heapless::Vec::<u32, 2048>::new();
            let g = pen_game(&mut e, &mut red, &mut Atul, seed, |env, a| {
                let _ = digests.push(env.digest());
                let _ = acts.push(a[0]);
            })
            .unwrap();
            let mut v = Versus::new(env(Preset::Default), Atul, Seats::one(1)).unwrap();
            v.reset(seed);
            let mut r = [0.0];
            for (k, &a) in acts.iter().enumerate() {
                assert_eq!(v.inner().digest(), digests[k], "seed {seed} step {k}");
                v.step(&[a], &mut r).unwrap();
            }
            assert!(v.is_over());
            assert_eq!(v.inner().digest(), g.digest);
        }
    }

    #[test]
    fn matches_are_reproducible_and_drills_are_refused() {
        let mut e = env(Preset::Default);
        let (mut a, mut b) = (Bot::from_name("random").unwrap(), Bot::Atul);
        let t1 = pen_match(&mut e, &mut a, &mut b, 7, 10, |_, _| {}).unwrap();
        let t2 = pen_match(&mut e, &mut a, &mut b, 7, 10, |_, _| {}).unwrap();
        assert_eq!(t1, t2);
        assert_eq!(t1.games(), 10);
        let mut d = pen::Env::new(Config::drill(
            Preset::Default,
            pen::drill::Drill::Volley,
            0.0,
        ))
        .unwrap();
        assert_eq!(
            pen_game(&mut d, &mut Atul, &mut Atul, 1, |_, _| {}),
            Err(GameError::NotTwoPlayer)
        );
    }
}
