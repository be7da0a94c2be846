//! A network as a policy: an [`mlp`] whose outputs are the logits of factored categorical
//! [`Heads`] (and optionally a value), acting on its agent's observation — greedily (the
//! largest logit of every head) or by sampling from its own stream. A frozen checkpoint is
//! then an opponent like any bot: it can sit in [`super::Versus`], play matches and Elo
//! games, and be loaded from Python.
//!
//! The parameters are any storage the caller likes (`&[f32]` in the core, a `Vec<f32>` in a
//! host), so the policy allocates nothing; the forward pass is [`mlp::forward_one`], the
//! same bits as the batched pass of training.

use super::dist::Heads;
use super::mlp::{self, Shape};
use super::{Policy, observation};
use crate::env::{Env, MAX_OBSERVATION};
use crate::rng::Rng;

/// How a network chooses among its heads' actions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// The most likely action of every head (ties to the lowest index).
    Greedy,
    /// A draw from every head's distribution, from the policy's own stream.
    Sample,
}

/// Why a network policy could not be made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NetError {
    /// The shape is invalid.
    Shape(mlp::Error),
    /// The parameters do not fit the shape.
    Params {
        /// Values the shape needs.
        needed: u64,
        /// Values given.
        got: u64,
    },
    /// The heads do not read the network's outputs.
    Heads {
        /// Outputs the heads read.
        heads: u32,
        /// Outputs of the network.
        outputs: u32,
    },
    /// A parameter is NaN or infinite.
    NonFinite,
}

impl core::fmt::Display for NetError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            NetError::Shape(e) => e.fmt(f),
            NetError::Params { needed, got } => write!(
                f,
                "the network has {got} parameters, its shape needs {needed}"
            ),
            NetError::Heads { heads, outputs } => write!(
                f,
                "the heads read {heads} outputs, the network has {outputs}"
            ),
            NetError::NonFinite => f.write_str("a network parameter is NaN or infinite"),
        }
    }
}

/// A network playing a seat (module docs).
#[derive(Clone, Debug)]
pub struct Net<P> {
    shape: Shape,
    heads: Heads,
    params: P,
    mode: Mode,
    rng: Rng,
}

impl<P: AsRef<[f32]>> Net<P> {
    /// A policy over `params` (checked against `shape` and `heads`, every value finite).
    pub fn new(shape: Shape, heads: Heads, params: P, mode: Mode) -> Result<Net<P>, NetError> {
        shape.validate().map_err(NetError::Shape)?;
        let p = params.as_ref();
        if p.len() != shape.param_count() {
            return Err(NetError::Params {
                needed: shape.param_count() as u64,
                got: p.len() as u64,
            });
        }
        if heads.outputs() != shape.outputs as usize {
            return Err(NetError::Heads {
                heads: heads.outputs() as u32,
                outputs: shape.outputs as u32,
            });
        }
        if p.iter().any(|v| !v.is_finite()) {
            return Err(NetError::NonFinite);
        }
        Ok(Net {
            shape,
            heads,
            params,
            mode,
            rng: Rng::from_seed(0),
        })
    }

    /// The network's shape.
    pub fn shape(&self) -> Shape {
        self.shape
    }

    /// The heads.
    pub fn heads(&self) -> Heads {
        self.heads
    }

    /// The parameters.
    pub fn params(&self) -> &[f32] {
        self.params.as_ref()
    }

    /// How it acts.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Acts greedily or by sampling from now on.
    pub fn set_mode(&mut self, mode: Mode) {
        self.mode = mode;
    }

    /// The joint action (the heads' actions packed, head 0 least significant) for one
    /// observation; `None` if the observation does not fit the network or holds a NaN.
    pub fn act_on(&mut self, obs: &[f32]) -> Option<u32> {
        if obs.len() != self.shape.inputs as usize || obs.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let mut out = [0.0f32; mlp::MAX_WIDTH];
        let out = &mut out[..self.shape.outputs as usize];
        mlp::forward_one(&self.shape, self.params.as_ref(), obs, out).ok()?;
        let logits = &out[..self.heads.logits()];
        let actions = match self.mode {
            Mode::Greedy => self.heads.greedy(logits).ok()?,
            Mode::Sample => self.heads.sample(logits, &mut self.rng).ok()?.0,
        };
        self.heads.pack(&actions[..self.heads.count()]).ok()
    }
}

impl<P: AsRef<[f32]>, E: Env + ?Sized> Policy<E> for Net<P> {
    /// The action on `agent`'s observation; action 0 (do nothing) if the environment's
    /// observation does not fit the network or is not finite.
    fn act(&mut self, env: &E, agent: usize) -> u32 {
        let mut buf = [0.0f32; MAX_OBSERVATION];
        let obs = observation(env, agent, &mut buf);
        self.act_on(obs).unwrap_or(0)
    }

    fn reset(&mut self, rng: Rng) {
        self.rng = rng;
    }

    fn rng(&self) -> Option<&Rng> {
        match self.mode {
            Mode::Sample => Some(&self.rng),
            Mode::Greedy => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pen::{self, Preset, env::Config};
    use crate::rng::Purpose;

    fn net(mode: Mode) -> Net<[f32; 12 * 8 + 8 + 8 * 7 + 7]> {
        let shape = Shape::new(12, &[8], 7).unwrap();
        let mut p = [0.0f32; 12 * 8 + 8 + 8 * 7 + 7];
        mlp::init(&shape, &mut p, &mut Rng::stream(1, 0, Purpose::INIT)).unwrap();
        Net::new(shape, Heads::PEN, p, mode).unwrap()
    }

    #[test]
    fn greedy_is_the_argmax_of_every_head_and_sampling_follows_the_stream() {
        let mut env = pen::Env::new(Config::two_player(Preset::Default)).unwrap();
        env.reset(4);
        let mut g = net(Mode::Greedy);
        let a = g.act(&env, 0);
        let mut o = [0.0f32; 12];
        env.observe(0, &mut o).unwrap();
        let mut out = [0.0f32; 7];
        mlp::forward_one(&g.shape(), g.params(), &o, &mut out).unwrap();
        let bit = |k: usize| (out[2 * k + 1] > out[2 * k]) as u32;
        assert_eq!(a, bit(0) | bit(1) << 1 | bit(2) << 2);
        let (mut s1, mut s2) = (net(Mode::Sample), net(Mode::Sample));
        Policy::<pen::Env>::reset(&mut s1, Rng::from_seed(9));
        Policy::<pen::Env>::reset(&mut s2, Rng::from_seed(9));
        for _ in 0..50 {
            assert_eq!(s1.act(&env, 1), s2.act(&env, 1));
        }
    }

    #[test]
    fn mismatched_or_broken_networks_are_refused() {
        let shape = Shape::new(12, &[8], 7).unwrap();
        let p = [0.0f32; 10];
        assert!(matches!(
            Net::new(shape, Heads::PEN, &p[..], Mode::Greedy),
            Err(NetError::Params { .. })
        ));
        let mut q = [0.0f32; 12 * 8 + 8 + 8 * 7 + 7];
        let small = Shape::new(12, &[8], 6).unwrap();
        assert!(Net::new(small, Heads::PEN, &q[..small.param_count()], Mode::Greedy).is_err());
        q[3] = f32::NAN;
        assert_eq!(
            Net::new(shape, Heads::PEN, &q[..], Mode::Greedy).err(),
            Some(NetError::NonFinite)
        );
        let mut ok = net(Mode::Greedy);
        assert_eq!(ok.act_on(&[0.0; 11]), None);
        let mut bad = [0.0f32; 12];
        bad[0] = f32::NAN;
        assert_eq!(ok.act_on(&bad), None);
    }
}
