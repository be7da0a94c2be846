//! The pitch's scripted attack ([`pitch::heuristic`]) as a policy for any attacker seat; it
//! reads the whole scene (positions, the carrier), as GRF's scripted players do.

use super::Policy;
use crate::pitch;

/// The scripted attack of [`pitch::heuristic`]: shoot when central within 20 m, cut inside,
/// pass when pressed, support ahead of the ball.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Heuristic;

impl Policy<pitch::Env> for Heuristic {
    #[inline]
    fn act(&mut self, env: &pitch::Env, agent: usize) -> u32 {
        pitch::heuristic::act(env, agent).index()
    }
}

/// A Q-network acting greedily for any attacker (the trained DDQN / DDQN_IRL / DQAAS
/// agents of [`crate::train::pitch`]): the largest of its 12 outputs on the attacker's
/// observation, the first on ties. Idle (action 0) if the observation is refused.
#[derive(Clone, Debug)]
pub struct QNet<P> {
    shape: crate::policy::mlp::Shape,
    params: P,
}

/// Why a Q-network policy could not be made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QNetError {
    /// The shape is not 61 inputs → … → 12 outputs (or invalid).
    Shape,
    /// The parameters do not fit the shape.
    Params {
        /// Values the shape needs.
        needed: u64,
        /// Values given.
        got: u64,
    },
    /// A parameter is NaN or infinite.
    NonFinite,
}

impl core::fmt::Display for QNetError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            QNetError::Shape => f.write_str(
                "a pitch Q-network has 61 inputs (the observation) and 12 outputs (the actions)",
            ),
            QNetError::Params { needed, got } => write!(
                f,
                "the Q-network has {got} parameters, its shape needs {needed}"
            ),
            QNetError::NonFinite => f.write_str("a Q-network parameter is NaN or infinite"),
        }
    }
}

impl<P: AsRef<[f32]>> QNet<P> {
    /// A policy over `params`, checked against `shape` (61 → … → 12), every value finite.
    pub fn new(shape: crate::policy::mlp::Shape, params: P) -> Result<QNet<P>, QNetError> {
        if shape.validate().is_err()
            || shape.inputs as usize != pitch::env::OBS_LEN
            || shape.outputs as u32 != pitch::env::ACTIONS
        {
            return Err(QNetError::Shape);
        }
        let p = params.as_ref();
        if p.len() != shape.param_count() {
            return Err(QNetError::Params {
                needed: shape.param_count() as u64,
                got: p.len() as u64,
            });
        }
        if p.iter().any(|v| !v.is_finite()) {
            return Err(QNetError::NonFinite);
        }
        Ok(QNet { shape, params })
    }

    /// The shape.
    pub fn shape(&self) -> crate::policy::mlp::Shape {
        self.shape
    }

    /// The parameters.
    pub fn params(&self) -> &[f32] {
        self.params.as_ref()
    }

    /// The 12 action values of one observation into `q`; `None` if the observation does
    /// not fit or is not finite.
    pub fn q_values(&self, obs: &[f32], q: &mut [f32; 12]) -> Option<()> {
        if obs.len() != self.shape.inputs as usize || obs.iter().any(|v| !v.is_finite()) {
            return None;
        }
        crate::policy::mlp::forward_one(&self.shape, self.params.as_ref(), obs, q).ok()
    }

    /// The greedy action of one observation (first index on ties); `None` as
    /// [`QNet::q_values`].
    pub fn act_on(&self, obs: &[f32]) -> Option<u32> {
        let mut q = [0.0f32; 12];
        self.q_values(obs, &mut q)?;
        Some(super::greedy(&q))
    }
}

impl<P: AsRef<[f32]>> Policy<pitch::Env> for QNet<P> {
    fn act(&mut self, env: &pitch::Env, agent: usize) -> u32 {
        let mut buf = [0.0f32; crate::env::MAX_OBSERVATION];
        let obs = super::observation(env, agent, &mut buf);
        self.act_on(obs).unwrap_or(0)
    }
}
