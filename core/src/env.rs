//! The environment trait every soccerlab system implements.
//!
//! One shape for Grid Soccer, Pen Football and the pitch, so hosts, fixtures and the Python
//! package wrap all of them the same way (the OpenSpiel habit of generic conformance checks):
//!
//! - [`Env::reset`] starts a new episode from a seed;
//! - [`Env::step`] takes one action index per controlled agent, simultaneously, and writes
//!   one reward per agent into a caller slice;
//! - [`Env::observe`] writes an agent's observation into a caller slice;
//! - [`Env::digest`] hashes the whole state (including the RNG) for fixtures;
//! - [`Env::render`] draws it as text.
//!
//! Actions are plain indices (`u32`): every environment's action space is discrete. Each
//! environment also has a typed API (`grid::Action`, ...) that this trait decodes into.
//! Errors are small `Copy` values; nothing here panics on caller input.

use core::fmt;

/// How an episode stands after a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Status {
    /// The episode reached a terminal state of the rules (a goal, for instance).
    pub terminated: bool,
    /// The episode was cut by a time limit (not a terminal state of the rules).
    pub truncated: bool,
}

impl Status {
    /// True when the episode is over for either reason.
    pub const fn done(self) -> bool {
        self.terminated || self.truncated
    }
}

/// Why a step was refused. The state is unchanged when a step returns an error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepError {
    /// The action slice does not hold one action per agent.
    WrongActionCount {
        /// Actions the environment expects.
        expected: u32,
        /// Actions given.
        got: u32,
    },
    /// An action index is outside the agent's action space.
    ActionOutOfRange {
        /// The agent.
        agent: u32,
        /// The action given.
        action: u32,
        /// The number of actions the agent has.
        count: u32,
    },
    /// The reward slice is shorter than the number of agents.
    RewardBufferTooSmall {
        /// Rewards the environment writes.
        needed: u32,
        /// Length of the slice given.
        got: u32,
    },
    /// The episode is over; call `reset` first.
    EpisodeOver,
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            StepError::WrongActionCount { expected, got } => {
                write!(f, "expected {expected} actions (one per agent), got {got}")
            }
            StepError::ActionOutOfRange {
                agent,
                action,
                count,
            } => write!(
                f,
                "action {action} of agent {agent} is out of range (the agent has {count} actions: 0..{count})"
            ),
            StepError::RewardBufferTooSmall { needed, got } => {
                write!(f, "reward buffer holds {got} values, {needed} needed")
            }
            StepError::EpisodeOver => write!(f, "the episode is over: reset before stepping"),
        }
    }
}

/// Why an observation could not be written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObserveError {
    /// No such agent.
    NoSuchAgent {
        /// The agent asked for.
        agent: u32,
        /// The number of agents.
        agents: u32,
    },
    /// The output slice is too short.
    BufferTooSmall {
        /// Values the observation needs.
        needed: u32,
        /// Length of the slice given.
        got: u32,
    },
}

impl fmt::Display for ObserveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ObserveError::NoSuchAgent { agent, agents } => {
                write!(f, "no agent {agent}: the environment has {agents} agents")
            }
            ObserveError::BufferTooSmall { needed, got } => {
                write!(f, "observation buffer holds {got} values, {needed} needed")
            }
        }
    }
}

/// The largest number of agents any environment has (Grid Soccer, 11 v 11).
pub const MAX_AGENTS: usize = 22;

/// The longest observation any environment writes (the pitch's 61 values; Grid Soccer's
/// 11 v 11 is 47), so a caller can hold one on the stack.
pub const MAX_OBSERVATION: usize = 64;

/// The proven range of one observation component: every reachable state's observation lies
/// in `[low, high]` (the environments' tests check it over random play). Unbounded
/// components say so with infinities.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// Lowest value.
    pub low: f32,
    /// Highest value.
    pub high: f32,
}

impl Bounds {
    /// `[low, high]`.
    pub const fn new(low: f32, high: f32) -> Bounds {
        Bounds { low, high }
    }

    /// `[-b, b]`.
    pub const fn symmetric(b: f32) -> Bounds {
        Bounds { low: -b, high: b }
    }

    /// Whether `v` lies within the bounds (NaN never does).
    pub fn contains(self, v: f32) -> bool {
        self.low <= v && v <= self.high
    }
}

/// A multi-agent environment with simultaneous discrete actions.
///
/// Besides stepping, every environment describes itself (its *spec*): agent names, action
/// counts and names, observation length and proven bounds, and the longest episode. Hosts
/// build their spaces from it (the Python package's Gymnasium and PettingZoo spaces), and
/// the generic conformance test checks every environment against it.
pub trait Env {
    /// Number of controlled agents (the length of every action slice).
    fn agents(&self) -> usize;

    /// The name of `agent` (`left_0`, `red`, `attacker_2`): what hosts key per-agent data
    /// by. Out-of-range agents are named `""`.
    fn agent_name(&self, agent: usize) -> &'static str;

    /// Number of actions of `agent` (valid indices are `0..count`).
    fn action_count(&self, agent: usize) -> u32;

    /// The name of action `action` of `agent` (`E`, `pass_1`, `right+jump`, `shot`);
    /// `""` when out of range.
    fn action_name(&self, agent: usize, action: u32) -> &'static str;

    /// Length of every agent's observation vector (at most [`MAX_OBSERVATION`]).
    fn observation_len(&self) -> usize;

    /// The proven bounds of observation component `index` (the same for every agent).
    fn observation_bounds(&self, index: usize) -> Bounds;

    /// The most steps an episode can last: every episode is terminated or truncated by
    /// then.
    fn max_episode_steps(&self) -> u32;

    /// Starts a new episode; all randomness of the episode derives from `seed`.
    fn reset(&mut self, seed: u64);

    /// Applies one action per agent simultaneously and writes each agent's reward.
    fn step(&mut self, actions: &[u32], rewards: &mut [f32]) -> Result<Status, StepError>;

    /// Writes `agent`'s observation (in its own frame) into `out[..observation_len()]`.
    fn observe(&self, agent: usize, out: &mut [f32]) -> Result<(), ObserveError>;

    /// Whether the episode has ended: the environment then refuses steps until reset
    /// ([`StepError::EpisodeOver`]), and [`crate::batch`] checks it before moving anything.
    fn is_over(&self) -> bool;

    /// FNV-1a digest of the complete state, RNG included (see [`crate::trace`]).
    fn digest(&self) -> u64;

    /// A text picture of the state (its legend is in the environment's module docs); the
    /// fixtures' readable form shows one every so often.
    fn render(&self, out: &mut dyn core::fmt::Write) -> core::fmt::Result;
}

/// Checks an action slice against an environment's action spaces.
pub fn check_actions<E: Env + ?Sized>(env: &E, actions: &[u32]) -> Result<(), StepError> {
    let agents = env.agents();
    if actions.len() != agents {
        return Err(StepError::WrongActionCount {
            expected: agents as u32,
            got: actions.len() as u32,
        });
    }
    for (agent, &action) in actions.iter().enumerate() {
        let count = env.action_count(agent);
        if action >= count {
            return Err(StepError::ActionOutOfRange {
                agent: agent as u32,
                action,
                count,
            });
        }
    }
    Ok(())
}

/// The checks every step makes before it changes anything: the episode is not over and the
/// reward slice holds one value per agent.
pub fn check_step(over: bool, agents: usize, rewards: &[f32]) -> Result<(), StepError> {
    if over {
        return Err(StepError::EpisodeOver);
    }
    if rewards.len() < agents {
        return Err(StepError::RewardBufferTooSmall {
            needed: agents as u32,
            got: rewards.len() as u32,
        });
    }
    Ok(())
}

/// The checks every `observe` makes: `agent` exists and `out` holds `len` values; returns the
/// part of `out` to fill.
pub fn observation_slot(
    out: &mut [f32],
    agent: usize,
    agents: usize,
    len: usize,
) -> Result<&mut [f32], ObserveError> {
    if agent >= agents {
        return Err(ObserveError::NoSuchAgent {
            agent: agent as u32,
            agents: agents as u32,
        });
    }
    let got = out.len() as u32;
    out.get_mut(..len).ok_or(ObserveError::BufferTooSmall {
        needed: len as u32,
        got,
    })
}

/// Writes a character picture, one row per line between `|` borders (the renders of the
/// continuous environments).
pub fn write_rows<const C: usize>(w: &mut dyn fmt::Write, rows: &[[u8; C]]) -> fmt::Result {
    for row in rows {
        w.write_char('|')?;
        for &b in row {
            w.write_char(b as char)?;
        }
        w.write_str("|\n")?;
    }
    Ok(())
}
