//! Pen Football's built-in agents (`reference/pen-football.md` §12) as policies: each acts
//! on its agent's own observation (itself first, attacking toward +x) and answers with an
//! own-frame action `0..8` (bit 0 left, bit 1 right, bit 2 jump), so any of them can play
//! red or blue.

use super::{Constant, Policy, Uniform};
use crate::env::Env;
use crate::pen;
use crate::rng::Rng;

/// `atulPolicy` ("waits and shoots", [`pen::atul`]) on its agent's observation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Atul;

impl<E: Env + ?Sized> Policy<E> for Atul {
    #[inline]
    fn act(&mut self, env: &E, agent: usize) -> u32 {
        let mut o = [0.0f32; pen::env::OBS_LEN];
        match env.observe(agent, &mut o) {
            Ok(()) => pen::atul(&o).bits() as u32,
            Err(_) => 0,
        }
    }
}

/// A built-in Pen Football agent chosen by name (`dummy`, `random`, `atul`).
#[derive(Clone, Debug)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Bot {
    /// `DummyPolicy`: no key.
    Dummy,
    /// Three uniform bits per tick from the bot's own stream.
    Random(Uniform),
    /// `atulPolicy`.
    Atul,
}

impl Bot {
    /// Every bot's name.
    pub const NAMES: [&'static str; 3] = ["dummy", "random", "atul"];

    /// `dummy`, `random`, `atul`.
    pub const fn name(&self) -> &'static str {
        match self {
            Bot::Dummy => "dummy",
            Bot::Random(_) => "random",
            Bot::Atul => "atul",
        }
    }

    /// The bot of a name ([`Bot::name`]).
    pub fn from_name(name: &str) -> Option<Bot> {
        match name {
            "dummy" => Some(Bot::Dummy),
            "random" => Some(Bot::Random(Uniform::new())),
            "atul" => Some(Bot::Atul),
            _ => None,
        }
    }
}

impl<E: Env + ?Sized> Policy<E> for Bot {
    #[inline]
    fn act(&mut self, env: &E, agent: usize) -> u32 {
        match self {
            Bot::Dummy => Constant(0).act(env, agent),
            Bot::Random(p) => p.act(env, agent),
            Bot::Atul => Atul.act(env, agent),
        }
    }

    fn reset(&mut self, rng: Rng) {
        if let Bot::Random(p) = self {
            Policy::<E>::reset(p, rng);
        }
    }

    fn rng(&self) -> Option<&Rng> {
        match self {
            Bot::Random(p) => Policy::<E>::rng(p),
            _ => None,
        }
    }
}
