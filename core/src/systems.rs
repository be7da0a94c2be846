//! One environment of any system, chosen at run time: [`AnyEnv`] wraps the Grid Soccer game,
//! the Pen Football environment and the pitch environment behind the shared [`Env`] trait
//! without allocating (an enum, not a box), so that a host can hold "an environment" whose
//! kind comes from its user (the Python host's `Env`, a fixture scenario's environment).

use crate::env::{Env, ObserveError, Status, StepError};
use crate::{grid, pen, pitch};

/// An environment of any of the three systems.
// The pitch environment carries its start frame and reward grid inline; boxing it would need
// an allocator, so the size difference between the variants is accepted.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum AnyEnv {
    /// Grid Soccer ([`grid::Game`]).
    Grid(grid::Game),
    /// Grid Soccer's left team against a built-in right team ([`grid::versus::Versus`]).
    GridVersus(grid::versus::Versus),
    /// Pen Football ([`pen::env::Env`]).
    Pen(pen::env::Env),
    /// The pitch ([`pitch::env::Env`]).
    Pitch(pitch::env::Env),
}

impl AnyEnv {
    /// The system's name: `grid`, `pen` or `pitch`.
    pub fn system(&self) -> &'static str {
        match self {
            AnyEnv::Grid(_) | AnyEnv::GridVersus(_) => "grid",
            AnyEnv::Pen(_) => "pen",
            AnyEnv::Pitch(_) => "pitch",
        }
    }
}

macro_rules! each {
    ($self:expr, $e:ident => $body:expr) => {
        match $self {
            AnyEnv::Grid($e) => $body,
            AnyEnv::GridVersus($e) => $body,
            AnyEnv::Pen($e) => $body,
            AnyEnv::Pitch($e) => $body,
        }
    };
}

impl Env for AnyEnv {
    fn agents(&self) -> usize {
        each!(self, e => e.agents())
    }
    fn action_count(&self, agent: usize) -> u32 {
        each!(self, e => e.action_count(agent))
    }
    fn observation_len(&self) -> usize {
        each!(self, e => e.observation_len())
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
    fn digest(&self) -> u64 {
        each!(self, e => e.digest())
    }
    fn render(&self, out: &mut dyn core::fmt::Write) -> core::fmt::Result {
        each!(self, e => e.render(out))
    }
    fn is_over(&self) -> bool {
        each!(self, e => crate::env::Env::is_over(e))
    }
}

impl From<grid::Game> for AnyEnv {
    fn from(g: grid::Game) -> Self {
        AnyEnv::Grid(g)
    }
}

impl From<grid::versus::Versus> for AnyEnv {
    fn from(v: grid::versus::Versus) -> Self {
        AnyEnv::GridVersus(v)
    }
}

impl From<pen::env::Env> for AnyEnv {
    fn from(e: pen::env::Env) -> Self {
        AnyEnv::Pen(e)
    }
}

impl From<pitch::env::Env> for AnyEnv {
    fn from(e: pitch::env::Env) -> Self {
        AnyEnv::Pitch(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixture::SCENARIOS;

    /// Every scenario but the training one is an environment of its own system, and the
    /// enum dispatches to it (the same digest as the environment built directly). That it
    /// starts where its fixture does is checked by the conformance crate, which holds the
    /// fixture files.
    #[test]
    fn scenario_environments_dispatch_to_their_system() {
        let mut n = 0;
        for s in SCENARIOS {
            let Some(mut env) = s.env() else {
                continue;
            };
            assert!(s.name.starts_with(env.system()), "{}", s.name);
            env.reset(s.seed);
            let mut twin = env.clone();
            let a = [0u32; crate::trace::MAX_AGENTS];
            let mut r = [0.0f32; crate::trace::MAX_AGENTS];
            let k = env.agents();
            env.step(&a[..k], &mut r[..k]).unwrap();
            let d = env.digest();
            match &mut twin {
                AnyEnv::Grid(g) => g.step(&a[..k], &mut r[..k]).unwrap(),
                AnyEnv::GridVersus(g) => g.step(&a[..k], &mut r[..k]).unwrap(),
                AnyEnv::Pen(p) => p.step(&a[..k], &mut r[..k]).unwrap(),
                AnyEnv::Pitch(p) => p.step(&a[..k], &mut r[..k]).unwrap(),
            };
            assert_eq!(twin.digest(), d, "{}", s.name);
            n += 1;
        }
        assert_eq!(n, SCENARIOS.len() - 1, "all but the training scenario");
    }
}
