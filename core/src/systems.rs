//! One environment of any system, chosen at run time: [`AnyEnv`] wraps the Grid Soccer game,
//! the Pen Football environment and the pitch environment behind the shared [`Env`] trait
//! without allocating (an enum, not a box), so that a host can hold "an environment" whose
//! kind comes from its user (the Python host's `Env`, a fixture scenario's environment).

use crate::env::{Bounds, Env, ObserveError, Status, StepError};
use crate::policy::{self, Versus};
use crate::{grid, pen, pitch};

/// Grid Soccer's left team against a built-in right team.
pub type GridVersus = Versus<grid::Env, policy::grid::Bot<'static>>;
/// Pen Football's red or blue against a built-in bot.
pub type PenVersus = Versus<pen::Env, policy::pen::Bot>;

/// An environment of any of the three systems.
// The pitch environment carries its start frame and reward grid inline; boxing it would need
// an allocator, so the size difference between the variants is accepted. Batches never hold
// this enum (they are generic over one concrete type, `crate::batch`).
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum AnyEnv {
    /// Grid Soccer ([`grid::Env`]).
    Grid(grid::Env),
    /// Grid Soccer against a built-in team.
    GridVersus(GridVersus),
    /// Pen Football ([`pen::Env`]).
    Pen(pen::Env),
    /// Pen Football against a built-in bot.
    PenVersus(PenVersus),
    /// The pitch ([`pitch::Env`]).
    Pitch(pitch::Env),
}

impl AnyEnv {
    /// The system's name: `grid`, `pen` or `pitch`.
    pub fn system(&self) -> &'static str {
        match self {
            AnyEnv::Grid(_) | AnyEnv::GridVersus(_) => "grid",
            AnyEnv::Pen(_) | AnyEnv::PenVersus(_) => "pen",
            AnyEnv::Pitch(_) => "pitch",
        }
    }
}

/// `$body` with `$e` bound to the environment inside any variant of [`AnyEnv`]: the one
/// dispatch over the systems (hosts use it too, to run generic code on the concrete type).
#[macro_export]
macro_rules! each_env {
    ($self:expr, $e:ident => $body:expr) => {
        match $self {
            $crate::systems::AnyEnv::Grid($e) => $body,
            $crate::systems::AnyEnv::GridVersus($e) => $body,
            $crate::systems::AnyEnv::Pen($e) => $body,
            $crate::systems::AnyEnv::PenVersus($e) => $body,
            $crate::systems::AnyEnv::Pitch($e) => $body,
        }
    };
}

use crate::each_env as each;

impl Env for AnyEnv {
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

impl From<grid::Env> for AnyEnv {
    fn from(g: grid::Env) -> Self {
        AnyEnv::Grid(g)
    }
}

impl From<GridVersus> for AnyEnv {
    fn from(v: GridVersus) -> Self {
        AnyEnv::GridVersus(v)
    }
}

impl From<pen::Env> for AnyEnv {
    fn from(e: pen::Env) -> Self {
        AnyEnv::Pen(e)
    }
}

impl From<PenVersus> for AnyEnv {
    fn from(e: PenVersus) -> Self {
        AnyEnv::PenVersus(e)
    }
}

impl From<pitch::Env> for AnyEnv {
    fn from(e: pitch::Env) -> Self {
        AnyEnv::Pitch(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixture::SCENARIOS;

    /// Every scenario but the training ones (`*-train-*`) is an environment of its own system, and the
    /// enum dispatches to it (the same digest as the environment built directly). That it
    /// starts where its fixture does is checked by the conformance crate, which holds the
    /// fixture files.
    #[test]
    fn scenario_environments_dispatch_to_their_system() {
        let mut n = 0;
        let mut training = 0;
        for s in SCENARIOS {
            let Some(mut env) = s.env() else {
                assert!(s.name.contains("-train-"), "{} has no environment", s.name);
                training += 1;
                continue;
            };
            assert!(s.name.starts_with(env.system()), "{}", s.name);
            env.reset(s.seed);
            let mut twin = env.clone();
            let a = [0u32; crate::env::MAX_AGENTS];
            let mut r = [0.0f32; crate::env::MAX_AGENTS];
            let k = env.agents();
            env.step(&a[..k], &mut r[..k]).unwrap();
            let d = env.digest();
            each!(&mut twin, e => e.step(&a[..k], &mut r[..k]).unwrap());
            assert_eq!(twin.digest(), d, "{}", s.name);
            n += 1;
        }
        assert!(training >= 1 && n >= 1);
        assert_eq!(n + training, SCENARIOS.len());
    }
}
