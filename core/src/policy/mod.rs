//! Policies: what chooses an agent's action, behind one trait.
//!
//! [`Policy`] is the one shape every decision rule of soccerlab takes — a scripted bot
//! (Grid Soccer's hand-coded agent, Pen Football's `atul`, the pitch's heuristic attack), a
//! tabular policy (a greedy Q-table, a dynamic-programming policy) and a network — so any
//! of them can play any seat of an environment, and [`versus::Versus`] can turn a
//! multi-agent environment into one whose other seats are played by a policy.
//!
//! What a policy may see is stated by the type it is implemented for. A policy implemented
//! for every `E: Env` sees only what [`Env::observe`] shows its agent ([`Uniform`], the MLP);
//! one implemented for a concrete environment (`Policy<grid::Env>`) reads that
//! environment's state through its public API, as GSS's agents read the board.
//!
//! A policy owns its random stream: [`Policy::reset`] hands it the stream of its seat for the
//! new episode ([`stream`]: `Rng::stream(episode_seed, seat, Purpose::POLICY)`), so a game
//! between policies depends only on the episode seed — the CLI's matches, the Python
//! versus environments and the fixtures play the same game from the same seed. Nothing here
//! allocates.
//!
//! | module | what it holds |
//! |---|---|
//! | [`versus`] | an environment whose other seats are played by a policy |
//! | [`grid`] | Grid Soccer's bots (hand-coded) and table policies (DP, greedy Q) |
//! | [`pen`] | Pen Football's bots (`dummy`, `random`, `atul`) |
//! | [`pitch`] | the pitch's scripted attack |
//! | [`tabular`] | a Q-table over caller storage |
//! | [`mlp`] | a ReLU MLP over caller parameters: PyTorch's default init, batched and batch-1 forward, backward |
//! | [`dist`] | factored categorical heads over MLP outputs: sampling, greedy, log-probabilities, entropy and their gradient |
//! | [`net`] | a network as a policy (greedy or sampling): a frozen checkpoint sits in any seat |
//! | [`feudal`] | the feudal manager/worker network (§13): forward, backward, goal state, acting, a frozen feudal policy |

pub mod dist;
pub mod feudal;
pub mod grid;
pub mod mlp;
pub mod net;
pub mod pen;
pub mod pitch;
pub mod tabular;
pub mod versus;

pub use tabular::{QTable, TableError};
pub use versus::{Seats, Versus};

use crate::env::{Env, MAX_OBSERVATION};
use crate::rng::{Purpose, Rng};
use crate::trace::Fnv64;

/// A decision rule for a seat (agent) of an environment of type `E` (module docs).
pub trait Policy<E: ?Sized> {
    /// The action (an index in `0..env.action_count(agent)`, in the agent's own frame) of
    /// `agent` in the current state of `env`.
    fn act(&mut self, env: &E, agent: usize) -> u32;

    /// Starts an episode: `rng` is the policy's own stream for it (module docs). Policies
    /// that draw nothing ignore it.
    fn reset(&mut self, rng: Rng) {
        let _ = rng;
    }

    /// The policy's random stream as it stands, if it has one: what an environment holding
    /// the policy hashes into its digest, and what a checkpoint saves (`reset` with it
    /// continues the same draws).
    fn rng(&self) -> Option<&Rng> {
        None
    }
}

/// Feeds a policy's random stream (if any) to a digest.
pub fn digest_policy<E: ?Sized, P: Policy<E> + ?Sized>(policy: &P, h: &mut Fnv64) {
    if let Some(r) = policy.rng() {
        for w in r.state() {
            h.u64(w);
        }
    }
}

/// The stream of the policy in seat `seat` of the episode seeded `episode_seed`.
pub const fn stream(episode_seed: u64, seat: usize) -> Rng {
    Rng::stream(episode_seed, seat as u32, Purpose::POLICY)
}

/// `agent`'s observation of `env`, written into `buf` (the shared helper of observation
/// policies); an empty slice if the environment refuses.
pub fn observation<'b, E: Env + ?Sized>(
    env: &E,
    agent: usize,
    buf: &'b mut [f32; MAX_OBSERVATION],
) -> &'b [f32] {
    let n = env.observation_len().min(MAX_OBSERVATION);
    match env.observe(agent, &mut buf[..n]) {
        Ok(()) => &buf[..n],
        Err(_) => &[],
    }
}

/// Uniformly random actions from the policy's own stream (GSS's `RandomClient`, Pen
/// Football's random bot, random play on the pitch). Sees nothing but the action count.
#[derive(Clone, Debug)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Uniform {
    rng: Rng,
}

impl Uniform {
    /// A uniform policy (its stream is set by [`Policy::reset`]).
    pub const fn new() -> Uniform {
        Uniform {
            rng: Rng::from_seed(0),
        }
    }
}

impl Default for Uniform {
    fn default() -> Self {
        Self::new()
    }
}

impl<E: Env + ?Sized> Policy<E> for Uniform {
    #[inline]
    fn act(&mut self, env: &E, agent: usize) -> u32 {
        self.rng.below(env.action_count(agent))
    }

    fn reset(&mut self, rng: Rng) {
        self.rng = rng;
    }

    fn rng(&self) -> Option<&Rng> {
        Some(&self.rng)
    }
}

/// Always the same action (action 0 is every environment's "do nothing": Grid Soccer's
/// Hold, Pen Football's no key — the original's `DummyPolicy` —, the pitch's idle).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Constant(pub u32);

impl<E: Env + ?Sized> Policy<E> for Constant {
    #[inline]
    fn act(&mut self, _env: &E, _agent: usize) -> u32 {
        self.0
    }
}

impl<E: ?Sized, P: Policy<E> + ?Sized> Policy<E> for &mut P {
    #[inline]
    fn act(&mut self, env: &E, agent: usize) -> u32 {
        (**self).act(env, agent)
    }

    fn reset(&mut self, rng: Rng) {
        (**self).reset(rng)
    }

    fn rng(&self) -> Option<&Rng> {
        (**self).rng()
    }
}

/// The index of the largest value, the first on ties (NaN never wins; 0 for an empty or
/// all-NaN slice).
pub fn greedy(q: &[f32]) -> u32 {
    let mut best = 0usize;
    for (i, &v) in q.iter().enumerate().skip(1) {
        if v > q[best] || q[best].is_nan() {
            best = i;
        }
    }
    best as u32
}
