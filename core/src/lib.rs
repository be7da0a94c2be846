//! # soccerlab-core
//!
//! Every rule and every learning algorithm of soccerlab, as a `#![no_std]` crate that never
//! allocates. The caller owns memory: anything sized at run time (a Q-table, a transition
//! model) is a borrowed slice; anything sized by the rules (players, actions) is an array.
//!
//! The determinism contract of `DESIGN.md` holds here: the same seed, configuration and
//! actions give the same state bytes on every target. Integer rules, one PRNG ([`rng::Rng`]),
//! transcendental functions only through [`math`], reductions in index order.
//!
//! | module | what it holds |
//! |---|---|
//! | [`math`] | the fixed-point scalar and the libm wrappers every float formula goes through |
//! | [`rng`] | the one seeded PRNG, streams derived from (seed, worker, purpose) |
//! | [`env`](mod@env) | the environment trait every system implements |
//! | [`batch`] | batched stepping of any environment with automatic resets |
//! | [`grid`] | Grid Soccer: rules (`gss`, `paper` presets), agents, experiments |
//! | [`pen`] | Pen Football: fixed-point physics (`classic`, `default` presets), the `atul` bot |
//! | [`pitch`] | top-down football on the GRF geometry: calibrated fixed-point physics, GRF-like defence, the 4-v-8 scenario, basic reward, relative positional features |
//! | [`policy`] | policies over caller storage: Q-tables, ReLU MLPs, factored categorical heads |
//! | [`learn`] | update rules: Q-learning, exploration schedules, policy iteration, Adam, GAE, PPO, REINFORCE |
//! | [`systems`] | [`systems::AnyEnv`]: an environment of any system, chosen at run time |
//! | [`trace`] | FNV-1a digests and golden-trajectory fixture records |
//! | [`fixture`] | the named fixture scenarios, their generation and their replay |
#![no_std]
#![forbid(unsafe_code)]

pub mod batch;
pub mod env;
pub mod fixture;
pub mod grid;
pub mod learn;
pub mod math;
pub mod pen;
pub mod pitch;
pub mod play;
pub mod policy;
pub mod rating;
pub mod rng;
pub mod systems;
pub mod trace;
pub mod train;

pub use env::{Env, Status, StepError};
pub use rng::Rng;
