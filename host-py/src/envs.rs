//! The environments the Python host holds: any core environment ([`AnyEnv`]) or one the
//! core cannot own because its opponent is a trained network loaded from a file
//! ([`PenNet`]: Pen Football against a `.slpol` policy, the storage a `Vec`).
//!
//! [`each`] is the one dispatch: code generic over `E: Env` runs on the concrete type.

use soccerlab_core::env::{Bounds, Env, ObserveError, Status, StepError};
use soccerlab_core::pen;
use soccerlab_core::policy::Versus;
use soccerlab_core::systems::AnyEnv;
use soccerlab_std::pen::agents::Agent;

/// Pen Football against a loaded agent (a trained network or a bot).
pub type PenNet = Versus<pen::Env, Agent>;

/// An environment of the Python host.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)]
pub enum Envs {
    /// Any core environment.
    Any(AnyEnv),
    /// Pen Football against a loaded agent.
    PenNet(PenNet),
}

/// `$body` with `$e` bound to the concrete environment.
macro_rules! each {
    ($self:expr, $e:ident => $body:expr) => {
        match $self {
            $crate::envs::Envs::Any(a) => soccerlab_core::each_env!(a, $e => $body),
            $crate::envs::Envs::PenNet($e) => $body,
        }
    };
}
pub(crate) use each;

impl Envs {
    /// `grid`, `pen` or `pitch`.
    pub fn system(&self) -> &'static str {
        match self {
            Envs::Any(a) => a.system(),
            Envs::PenNet(_) => "pen",
        }
    }
}

impl Env for Envs {
    fn agents(&self) -> usize {
        each!(self, e => e.agents())
    }
    fn agent_name(&self, agent: usize) -> &'static str {
        each!(self, e => e.agent_name(agent))
    }
    fn action_count(&self, agent: usize) -> u32 {
        each!(self, e => e.action_count(agent))
    }
    fn action_name(&self, agent: usize, action: u32) -> &'static str {
        each!(self, e => e.action_name(agent, action))
    }
    fn observation_len(&self) -> usize {
        each!(self, e => e.observation_len())
    }
    fn observation_bounds(&self, index: usize) -> Bounds {
        each!(self, e => e.observation_bounds(index))
    }
    fn max_episode_steps(&self) -> u32 {
        each!(self, e => e.max_episode_steps())
    }
    fn reset(&mut self, seed: u64) {
        each!(self, e => e.reset(seed))
    }
    fn step(&mut self, actions: &[u32], rewards: &mut [f32]) -> Result<Status, StepError> {
        each!(self, e => e.step(actions, rewards))
    }
    fn observe(&self, agent: usize, out: &mut [f32]) -> Result<(), ObserveError> {
        each!(self, e => e.observe(agent, out))
    }
    fn is_over(&self) -> bool {
        each!(self, e => e.is_over())
    }
    fn digest(&self) -> u64 {
        each!(self, e => e.digest())
    }
    fn render(&self, out: &mut dyn core::fmt::Write) -> core::fmt::Result {
        each!(self, e => e.render(out))
    }
}

impl From<AnyEnv> for Envs {
    fn from(a: AnyEnv) -> Self {
        Envs::Any(a)
    }
}
