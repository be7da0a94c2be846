//! An environment whose other seats are played by a policy: the one way, for every system,
//! to play against something — Grid Soccer's left team against GSS's hand-coded team
//! (Desai 2015's experiments), Pen Football's red against the `atul` bot or against a frozen
//! checkpoint (league play), some of the pitch's attackers scripted while others learn.
//!
//! [`Versus`] wraps any [`Env`] and a [`Policy`] for it. The policy plays the seats of a
//! [`Seats`] set; the remaining seats, in index order, are the wrapper's agents. Each step
//! the policy chooses every one of its seats' actions from the state **before** the step
//! (the moves are simultaneous), then the inner environment steps with all actions. An
//! action of the policy's that the environment refuses is a bug of the policy: the step
//! returns the environment's error (the policy's stream has moved on). On
//! reset the policy receives the stream of its first seat ([`super::stream`]), so a game
//! depends only on the episode seed and the agents' actions.
//!
//! The digest is the inner environment's, the seat mask, then the policy's stream
//! ([`Policy::rng`]); the
//! render is the inner environment's.

use super::Policy;
use crate::env::{self, Bounds, Env, MAX_AGENTS, ObserveError, Status, StepError};
use crate::trace::Fnv64;

/// A set of seats (agent indices `0..32`) as a bit mask.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Seats(pub u32);

impl Seats {
    /// The one seat `k`.
    pub const fn one(k: usize) -> Seats {
        Seats(1 << k)
    }

    /// Seats `start..end`.
    pub const fn range(start: usize, end: usize) -> Seats {
        let mut m = 0u32;
        let mut k = start;
        while k < end {
            m |= 1 << k;
            k += 1;
        }
        Seats(m)
    }

    /// Whether seat `k` is in the set.
    pub const fn contains(self, k: usize) -> bool {
        k < 32 && self.0 & (1 << k) != 0
    }

    /// The lowest seat in the set.
    pub const fn first(self) -> Option<usize> {
        if self.0 == 0 {
            None
        } else {
            Some(self.0.trailing_zeros() as usize)
        }
    }
}

/// Why a [`Versus`] could not be made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VersusError {
    /// The policy's seats include none of the environment's agents, or all of them.
    Seats {
        /// The seat mask given.
        mask: u32,
        /// The environment's agents.
        agents: u32,
    },
}

impl core::fmt::Display for VersusError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            VersusError::Seats { mask, agents } => write!(
                f,
                "seat mask {mask:#b} must name at least one and not all of the environment's {agents} agents"
            ),
        }
    }
}

/// `env` with the seats of `seats` played by `policy` (module docs).
///
/// ```
/// use soccerlab_core::grid::{Config, Env as Grid, Preset};
/// use soccerlab_core::policy::{Seats, Versus, grid::HandCoded};
/// use soccerlab_core::Env;
/// // Desai (2015): the learner (left) against GSS's hand-coded agent (right).
/// let mut v = Versus::new(Grid::new(Config::preset(Preset::Paper)).unwrap(), HandCoded, Seats::one(1)).unwrap();
/// v.reset(1);
/// assert_eq!(v.agents(), 1);
/// let mut r = [0.0];
/// assert!(!v.step(&[1], &mut r).unwrap().done());
/// ```
#[derive(Clone, Debug)]
pub struct Versus<E, P> {
    env: E,
    policy: P,
    seats: Seats,
    /// The inner seat of each of the wrapper's agents.
    agents: [u8; MAX_AGENTS],
    count: u8,
}

impl<E: Env, P: Policy<E>> Versus<E, P> {
    /// `env` (reset with seed 0) with `seats` played by `policy`.
    pub fn new(env: E, policy: P, seats: Seats) -> Result<Versus<E, P>, VersusError> {
        let n = env.agents().min(MAX_AGENTS);
        let mut agents = [0u8; MAX_AGENTS];
        let mut count = 0usize;
        let mut taken = 0usize;
        for k in 0..n {
            if seats.contains(k) {
                taken += 1;
            } else {
                agents[count] = k as u8;
                count += 1;
            }
        }
        let all_known = seats.0 >> n.min(31) == 0 || n >= 32;
        if taken == 0 || count == 0 || !all_known {
            return Err(VersusError::Seats {
                mask: seats.0,
                agents: n as u32,
            });
        }
        let mut v = Versus {
            env,
            policy,
            seats,
            agents,
            count: count as u8,
        };
        v.reset(0);
        Ok(v)
    }

    /// The inner environment (all seats).
    pub fn inner(&self) -> &E {
        &self.env
    }

    /// The policy.
    pub fn policy(&self) -> &P {
        &self.policy
    }

    /// The seats the policy plays.
    pub fn seats(&self) -> Seats {
        self.seats
    }

    /// The inner seat of the wrapper's agent `agent`.
    pub fn seat_of(&self, agent: usize) -> usize {
        self.agents[agent] as usize
    }

    fn check_agent(&self, agent: usize) -> Result<usize, ObserveError> {
        if agent < self.count as usize {
            Ok(self.agents[agent] as usize)
        } else {
            Err(ObserveError::NoSuchAgent {
                agent: agent as u32,
                agents: self.count as u32,
            })
        }
    }
}

impl<E: Env, P: Policy<E>> Env for Versus<E, P> {
    fn agents(&self) -> usize {
        self.count as usize
    }

    fn agent_name(&self, agent: usize) -> &'static str {
        match self.check_agent(agent) {
            Ok(k) => self.env.agent_name(k),
            Err(_) => "",
        }
    }

    fn action_count(&self, agent: usize) -> u32 {
        match self.check_agent(agent) {
            Ok(k) => self.env.action_count(k),
            Err(_) => 0,
        }
    }

    fn action_name(&self, agent: usize, action: u32) -> &'static str {
        match self.check_agent(agent) {
            Ok(k) => self.env.action_name(k, action),
            Err(_) => "",
        }
    }

    fn observation_len(&self) -> usize {
        self.env.observation_len()
    }

    fn observation_bounds(&self, index: usize) -> Bounds {
        self.env.observation_bounds(index)
    }

    fn max_episode_steps(&self) -> u32 {
        self.env.max_episode_steps()
    }

    fn reset(&mut self, seed: u64) {
        self.env.reset(seed);
        let first = self.seats.first().unwrap_or(0);
        self.policy.reset(super::stream(seed, first));
    }

    fn step(&mut self, actions: &[u32], rewards: &mut [f32]) -> Result<Status, StepError> {
        env::check_actions(self, actions)?;
        let own = self.count as usize;
        env::check_step(self.env.is_over(), own, rewards)?;
        let n = self.env.agents().min(MAX_AGENTS);
        let mut all = [0u32; MAX_AGENTS];
        for (i, &a) in actions.iter().enumerate() {
            all[self.agents[i] as usize] = a;
        }
        for (k, slot) in all[..n].iter_mut().enumerate() {
            if self.seats.contains(k) {
                *slot = self.policy.act(&self.env, k);
            }
        }
        let mut r = [0.0f32; MAX_AGENTS];
        let status = self.env.step(&all[..n], &mut r[..n])?;
        for (i, out) in rewards[..own].iter_mut().enumerate() {
            *out = r[self.agents[i] as usize];
        }
        Ok(status)
    }

    fn observe(&self, agent: usize, out: &mut [f32]) -> Result<(), ObserveError> {
        let k = self.check_agent(agent)?;
        self.env.observe(k, out)
    }

    fn is_over(&self) -> bool {
        self.env.is_over()
    }

    fn digest(&self) -> u64 {
        let mut h = Fnv64::new();
        h.u64(self.env.digest());
        h.u32(self.seats.0);
        super::digest_policy(&self.policy, &mut h);
        h.finish()
    }

    fn render(&self, out: &mut dyn core::fmt::Write) -> core::fmt::Result {
        self.env.render(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pen::{self, Preset, env::Config};
    use crate::policy::pen::{Atul, Bot};

    #[test]
    fn a_seated_bot_plays_as_if_its_actions_were_given_by_hand() {
        // Classic atul against atul: blue scores at tick 76 (the tie-break bias), whether
        // blue's atul is seated in the wrapper or its actions are given to the two-player
        // environment directly.
        let mut two = pen::Env::new(Config::two_player(Preset::Classic)).unwrap();
        let inner = pen::Env::new(Config::two_player(Preset::Classic)).unwrap();
        let mut vs = Versus::new(inner, Bot::Atul, Seats::one(1)).unwrap();
        two.reset(3);
        vs.reset(3);
        let mut r = [0.0f32; 2];
        loop {
            let (ra, ba) = (Atul.act(&two, 0), Atul.act(&two, 1));
            let st = two.step(&[ra, ba], &mut r).unwrap();
            let st2 = vs.step(&[ra], &mut r[..1]).unwrap();
            assert_eq!(st, st2);
            assert_eq!(two.digest(), vs.inner().digest());
            if st.done() {
                break;
            }
        }
        assert_eq!(two.ticks(), 76);
        assert_eq!(vs.agent_name(0), "red");
    }

    #[test]
    fn seats_must_leave_at_least_one_agent_and_take_at_least_one() {
        let env = || pen::Env::new(Config::two_player(Preset::Default)).unwrap();
        assert!(Versus::new(env(), Atul, Seats(0)).is_err());
        assert!(Versus::new(env(), Atul, Seats::range(0, 2)).is_err());
        assert!(Versus::new(env(), Atul, Seats::one(5)).is_err());
        let v = Versus::new(env(), Atul, Seats::one(0)).unwrap();
        assert_eq!((v.agents(), v.seat_of(0), v.agent_name(0)), (1, 1, "blue"));
    }
}
