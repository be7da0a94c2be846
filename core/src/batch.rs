//! Batched stepping of many copies of one environment type over caller slices, with
//! automatic resets: what the Python host's `VecEnv` and the training drivers' rollouts
//! stand on.
//!
//! [`step`] steps every copy once with one flat action slice and fills flat reward, flag
//! and observation slices ([`Buffers`]), in copy order then agent order:
//!
//! | slice | length | layout |
//! |---|---|---|
//! | `actions`, `rewards` | copies × agents | copy 0's agents, then copy 1's, ... |
//! | `terminated`, `truncated` | copies | 0 or 1 per copy |
//! | `obs`, `final_obs` | copies × agents × observation length | each agent's observation (its own frame) |
//!
//! Autoreset follows Gymnasium's vector API in its **same-step** mode
//! (`AutoresetMode.SAME_STEP`): a copy whose episode ends in a step is reset within that
//! step, `obs` then holds the **first observation of its next episode**, the flags say the
//! old one ended, and `final_obs` (when given) holds every observation **before** any reset
//! — the last observation of an ended episode, needed to bootstrap values on truncation
//! (Gymnasium's `infos["final_obs"]`; for copies that did not end it equals `obs`).
//!
//! Seeds follow the one rule of [`crate::rng`]: [`reset`] with seed `s` roots copy `c` at
//! `s + c`, and the `k`-th episode of a copy is seeded `episode_seed(root, k)`, so copy 0 of a
//! batch plays what a single environment reset with `s` plays, episode after episode.
//!
//! Every length and every action is checked before any copy moves: on error no state
//! changes. The copies are a slice of one concrete type (no dispatch per copy), and nothing
//! here allocates.

use crate::env::{Env, StepError};
use crate::rng::{copy_root, episode_seed};

/// One copy of an environment in a batch, with its place in the seed rule.
#[derive(Clone, Debug)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Slot<E> {
    /// The environment.
    pub env: E,
    root: u64,
    episode: u64,
}

impl<E: Env> Slot<E> {
    /// A copy of `env`, rooted at seed 0 (call [`reset`] to seed the batch).
    pub const fn new(env: E) -> Slot<E> {
        Slot {
            env,
            root: 0,
            episode: 0,
        }
    }

    /// The root seed of this copy's episodes.
    pub const fn root(&self) -> u64 {
        self.root
    }

    /// The index of the episode being played (0 after [`reset`]).
    pub const fn episode(&self) -> u64 {
        self.episode
    }

    /// Starts the copy's sequence at `root`: its episode 0 is seeded `root`.
    pub fn start(&mut self, root: u64) {
        self.root = root;
        self.episode = 0;
        self.env.reset(root);
    }

    /// Resets the copy for its next episode.
    pub fn next_episode(&mut self) {
        self.episode = self.episode.wrapping_add(1);
        self.env.reset(episode_seed(self.root, self.episode));
    }
}

/// The flat slices of one batch step (layout in the module docs).
#[derive(Debug)]
pub struct Buffers<'a> {
    /// One action per agent of every copy.
    pub actions: &'a [u32],
    /// One reward per agent of every copy.
    pub rewards: &'a mut [f32],
    /// 1 where the copy's episode reached a terminal state.
    pub terminated: &'a mut [u8],
    /// 1 where the copy's episode was cut by a time limit.
    pub truncated: &'a mut [u8],
    /// Every agent's observation after the step (after any reset).
    pub obs: &'a mut [f32],
    /// Every agent's observation after the step, before any reset (optional).
    pub final_obs: Option<&'a mut [f32]>,
}

/// Which slice of a batch call was wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Buffer {
    /// The actions.
    Actions,
    /// The rewards.
    Rewards,
    /// The terminated flags.
    Terminated,
    /// The truncated flags.
    Truncated,
    /// The observations.
    Observations,
    /// The final observations.
    FinalObservations,
}

/// Why a batch call was refused (nothing moved).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BatchError {
    /// A slice has the wrong length.
    Length {
        /// The slice.
        buffer: Buffer,
        /// Length needed.
        expected: u64,
        /// Length given.
        got: u64,
    },
    /// A copy refused its actions.
    Step {
        /// Index of the copy.
        copy: u32,
        /// Its error.
        error: StepError,
    },
}

impl core::fmt::Display for BatchError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            BatchError::Length {
                buffer,
                expected,
                got,
            } => write!(f, "{buffer:?} slice holds {got} values, {expected} needed"),
            BatchError::Step { copy, error } => write!(f, "environment {copy}: {error}"),
        }
    }
}

fn check_len(buffer: Buffer, expected: usize, got: usize) -> Result<(), BatchError> {
    if expected == got {
        Ok(())
    } else {
        Err(BatchError::Length {
            buffer,
            expected: expected as u64,
            got: got as u64,
        })
    }
}

/// The number of agents and observation values of a batch.
fn sizes<E: Env>(slots: &[Slot<E>]) -> (usize, usize) {
    let agents: usize = slots.iter().map(|s| s.env.agents()).sum();
    let values: usize = slots
        .iter()
        .map(|s| s.env.agents() * s.env.observation_len())
        .sum();
    (agents, values)
}

/// Roots copy `c` at `copy_root(seed, c)`, resets it for its episode 0 and writes every
/// agent's first observation into `obs`.
pub fn reset<E: Env>(slots: &mut [Slot<E>], seed: u64, obs: &mut [f32]) -> Result<(), BatchError> {
    let (_, values) = sizes(slots);
    check_len(Buffer::Observations, values, obs.len())?;
    let mut o = 0usize;
    for (c, s) in slots.iter_mut().enumerate() {
        s.start(copy_root(seed, c as u64));
        let len = s.env.agents() * s.env.observation_len();
        observe_rows(&s.env, &mut obs[o..o + len]);
        o += len;
    }
    Ok(())
}

/// Steps every copy once, resetting those whose episode ends (module docs).
pub fn step<E: Env>(slots: &mut [Slot<E>], buf: Buffers<'_>) -> Result<(), BatchError> {
    let (agents, values) = sizes(slots);
    check_len(Buffer::Actions, agents, buf.actions.len())?;
    check_len(Buffer::Rewards, agents, buf.rewards.len())?;
    check_len(Buffer::Terminated, slots.len(), buf.terminated.len())?;
    check_len(Buffer::Truncated, slots.len(), buf.truncated.len())?;
    check_len(Buffer::Observations, values, buf.obs.len())?;
    let mut final_obs = buf.final_obs;
    if let Some(f) = final_obs.as_deref() {
        check_len(Buffer::FinalObservations, values, f.len())?;
    }
    let mut a = 0usize;
    for (c, s) in slots.iter().enumerate() {
        let n = s.env.agents();
        let refuse = |error| BatchError::Step {
            copy: c as u32,
            error,
        };
        if s.env.is_over() {
            return Err(refuse(StepError::EpisodeOver));
        }
        crate::env::check_actions(&s.env, &buf.actions[a..a + n]).map_err(refuse)?;
        a += n;
    }
    let (mut a, mut o) = (0usize, 0usize);
    for (c, s) in slots.iter_mut().enumerate() {
        let (n, len) = (s.env.agents(), s.env.observation_len());
        let status = s
            .env
            .step(&buf.actions[a..a + n], &mut buf.rewards[a..a + n])
            .map_err(|error| BatchError::Step {
                copy: c as u32,
                error,
            })?;
        buf.terminated[c] = status.terminated as u8;
        buf.truncated[c] = status.truncated as u8;
        if let Some(f) = final_obs.as_deref_mut() {
            observe_rows(&s.env, &mut f[o..o + n * len]);
        }
        if status.done() {
            s.next_episode();
        }
        observe_rows(&s.env, &mut buf.obs[o..o + n * len]);
        a += n;
        o += n * len;
    }
    Ok(())
}

/// Every agent's observation of `env`, one row of `observation_len()` per agent, into `out`
/// (whose length the caller checked): the one implementation the hosts use too.
pub fn observe_rows<E: Env + ?Sized>(env: &E, out: &mut [f32]) {
    let len = env.observation_len().max(1);
    for (k, row) in out.chunks_mut(len).take(env.agents()).enumerate() {
        // Lengths are checked by the callers, and `k` is an agent: observe cannot fail.
        let _ = env.observe(k, row);
    }
}
