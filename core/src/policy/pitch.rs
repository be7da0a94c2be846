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
