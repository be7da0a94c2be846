//! Grid Soccer against a built-in team: the left team's players are the agents and the
//! right team is played by GSS's agents ([`Agent::Random`] or [`Agent::HandCoded`]), so a
//! learner sees a one-sided environment (in 1 v 1, a single-agent one). Desai (2015)'s
//! experiments against the hand-coded agent are this setting; the Python host offers it as
//! a Gymnasium environment.
//!
//! The opponent draws from its own RNG stream (`Purpose::OPPONENT` of the episode seed), so
//! an episode depends only on the seed and the agents' actions.

use super::{Agent, Game};
use crate::env::{self, Env, ObserveError, Status, StepError};
use crate::rng::{Purpose, Rng};
use crate::trace::{Fnv64, MAX_AGENTS};

/// The built-in team (agents that need no storage).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Opponent {
    /// Uniformly random actions.
    Random,
    /// GSS's hand-coded agent.
    HandCoded,
}

impl Opponent {
    /// Every opponent.
    pub const ALL: [Opponent; 2] = [Opponent::Random, Opponent::HandCoded];

    /// Its name: `random`, `hc`.
    pub const fn name(self) -> &'static str {
        match self {
            Opponent::Random => "random",
            Opponent::HandCoded => "hc",
        }
    }

    /// The opponent of a name (`random`, `hc`).
    pub fn from_name(name: &str) -> Option<Opponent> {
        Opponent::ALL.into_iter().find(|o| o.name() == name)
    }

    fn agent(self) -> Agent<'static> {
        match self {
            Opponent::Random => Agent::Random,
            Opponent::HandCoded => Agent::HandCoded,
        }
    }
}

/// A game whose right team is played by an [`Opponent`].
#[derive(Clone, Debug)]
pub struct Versus {
    game: Game,
    opponent: Opponent,
    rng: Rng,
}

impl Versus {
    /// The left team's agents against `opponent` on `game`'s rules (reset with seed 0).
    pub fn new(game: Game, opponent: Opponent) -> Versus {
        let mut v = Versus {
            game,
            opponent,
            rng: Rng::stream(0, 0, Purpose::OPPONENT),
        };
        v.reset(0);
        v
    }

    /// The game (both teams).
    pub fn game(&self) -> &Game {
        &self.game
    }

    /// The built-in team.
    pub fn opponent(&self) -> Opponent {
        self.opponent
    }

    fn team(&self) -> usize {
        self.game.agents() / 2
    }
}

impl Env for Versus {
    fn agents(&self) -> usize {
        self.team()
    }

    fn action_count(&self, agent: usize) -> u32 {
        self.game.action_count(agent)
    }

    fn observation_len(&self) -> usize {
        self.game.observation_len()
    }

    fn reset(&mut self, seed: u64) {
        self.game.reset(seed);
        self.rng = Rng::stream(seed, 0, Purpose::OPPONENT);
    }

    fn step(&mut self, actions: &[u32], rewards: &mut [f32]) -> Result<Status, StepError> {
        env::check_actions(self, actions)?;
        let team = self.team();
        env::check_step(false, team, rewards)?;
        let n = self.game.agents();
        let mut all = [0u32; MAX_AGENTS];
        all[..team].copy_from_slice(actions);
        let opponent = self.opponent.agent();
        for (i, a) in all[team..n].iter_mut().enumerate() {
            *a = opponent.act(&self.game, team + i, &mut self.rng);
        }
        let mut r = [0.0f32; MAX_AGENTS];
        let status = self.game.step(&all[..n], &mut r[..n])?;
        rewards[..team].copy_from_slice(&r[..team]);
        Ok(status)
    }

    fn observe(&self, agent: usize, out: &mut [f32]) -> Result<(), ObserveError> {
        if agent >= self.team() {
            return Err(ObserveError::NoSuchAgent {
                agent: agent as u32,
                agents: self.team() as u32,
            });
        }
        self.game.observe(agent, out)
    }

    /// The game's digest, then the opponent's RNG state (FNV-1a, little-endian words).
    fn digest(&self) -> u64 {
        let mut h = Fnv64::new();
        h.u64(self.game.digest());
        for w in self.rng.state() {
            h.u64(w);
        }
        h.finish()
    }

    fn render(&self, out: &mut dyn core::fmt::Write) -> core::fmt::Result {
        self.game.render(out)
    }

    fn is_over(&self) -> bool {
        self.game.is_over()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{Config, Preset};

    fn versus(opponent: Opponent, team: u8) -> Versus {
        let mut cfg = Config::preset(Preset::Gss);
        cfg.team_size = team;
        Versus::new(Game::new(cfg).unwrap(), opponent)
    }

    #[test]
    fn the_opponent_plays_the_right_team_as_the_game_would_with_its_agent() {
        // The same episode by hand: the game stepped with the left actions and the
        // hand-coded agent's choices from the same RNG stream.
        let mut v = versus(Opponent::HandCoded, 2);
        v.reset(7);
        let mut g = v.game().clone();
        let mut rng = Rng::stream(7, 0, Purpose::OPPONENT);
        let mut script = Rng::stream(7, 1, Purpose::SCRIPT);
        for _ in 0..500 {
            let left = [
                script.below(v.action_count(0)),
                script.below(v.action_count(1)),
            ];
            let right = [
                Agent::HandCoded.act(&g, 2, &mut rng),
                Agent::HandCoded.act(&g, 3, &mut rng),
            ];
            let mut r2 = [0.0; 2];
            let mut r4 = [0.0; 4];
            let s = v.step(&left, &mut r2).unwrap();
            let t = g
                .step(&[left[0], left[1], right[0], right[1]], &mut r4)
                .unwrap();
            assert_eq!(s, t);
            assert_eq!(r2, [r4[0], r4[1]]);
            assert_eq!(v.game().digest(), g.digest());
            if s.done() {
                v.reset(9);
                g.reset(9);
                rng = Rng::stream(9, 0, Purpose::OPPONENT);
            }
        }
    }

    #[test]
    fn bad_calls_are_refused() {
        let mut v = versus(Opponent::Random, 1);
        let before = v.digest();
        let mut r = [0.0; 1];
        assert!(v.step(&[0, 0], &mut r).is_err());
        assert!(v.step(&[99], &mut r).is_err());
        assert!(v.step(&[0], &mut []).is_err());
        assert_eq!(v.digest(), before);
        assert!(v.observe(1, &mut [0.0; 64]).is_err());
        assert_eq!(Opponent::from_name("hc"), Some(Opponent::HandCoded));
        assert_eq!(Opponent::from_name("dp"), None);
    }
}
