//! Policy iteration on a sparse finite MDP held in caller storage (Howard 1960; Sutton and
//! Barto 2018, section 4.3), as the Grid Soccer Simulator's DP client does.
//!
//! Evaluation sweeps states in index order, updating in place (Gauss-Seidel), until the
//! largest change is below `theta`. Improvement keeps the current action unless another is
//! strictly better, which rules out cycling between equally good policies.

/// A finite MDP: for each (state, action) a list of (next state, probability) and an
/// expected immediate reward. Transitions into terminal outcomes are left out (value 0).
#[derive(Clone, Copy, Debug)]
pub struct Model<'a> {
    /// Number of states.
    pub states: u32,
    /// Number of actions.
    pub actions: u32,
    /// `offsets[s * actions + a] .. offsets[s * actions + a + 1]` index `next` and `prob`.
    pub offsets: &'a [u32],
    /// Next states.
    pub next: &'a [u32],
    /// Probabilities of the next states.
    pub prob: &'a [f32],
    /// Expected immediate reward per (state, action).
    pub reward: &'a [f32],
}

/// Solver settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Discount (GSS DP client: 0.9).
    pub gamma: f32,
    /// Evaluation tolerance (GSS DP client: 1e-4).
    pub theta: f32,
    /// Upper bound on improvement rounds.
    pub max_rounds: u32,
    /// Upper bound on sweeps per evaluation.
    pub max_sweeps: u32,
}

impl Settings {
    /// The GSS DP client's settings.
    pub const GSS: Settings = Settings {
        gamma: 0.9,
        theta: 1e-4,
        max_rounds: 100,
        max_sweeps: 10_000,
    };
}

/// What a solve did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Report {
    /// Improvement rounds until the policy was stable.
    pub rounds: u32,
    /// Evaluation sweeps in total.
    pub sweeps: u32,
    /// Whether the policy became stable within `max_rounds`.
    pub converged: bool,
}

/// Why a model was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelError {
    /// Slices of inconsistent lengths.
    Shape,
}

impl core::fmt::Display for ModelError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("inconsistent model: offsets, transitions, rewards, values and policy disagree in length")
    }
}

impl Model<'_> {
    #[inline]
    fn q(&self, values: &[f32], s: u32, a: u32, gamma: f32) -> f32 {
        let sa = (s * self.actions + a) as usize;
        let (lo, hi) = (self.offsets[sa] as usize, self.offsets[sa + 1] as usize);
        let mut expect = 0.0f32;
        for k in lo..hi {
            expect += self.prob[k] * values[self.next[k] as usize];
        }
        self.reward[sa] + gamma * expect
    }
}

/// Solves `model`: on return `policy[s]` is a greedy action of the optimal policy found and
/// `values[s]` its value. Both slices are read as the starting point.
pub fn solve(
    model: &Model<'_>,
    settings: Settings,
    values: &mut [f32],
    policy: &mut [u8],
) -> Result<Report, ModelError> {
    let sa = (model.states * model.actions) as usize;
    if model.offsets.len() != sa + 1
        || model.reward.len() != sa
        || model.next.len() != model.prob.len()
        || values.len() != model.states as usize
        || policy.len() != model.states as usize
        || model.offsets[sa] as usize > model.next.len()
        || policy.iter().any(|&a| a as u32 >= model.actions)
    {
        return Err(ModelError::Shape);
    }
    let mut report = Report::default();
    for _ in 0..settings.max_rounds {
        report.rounds += 1;
        // Evaluation.
        for _ in 0..settings.max_sweeps {
            report.sweeps += 1;
            let mut delta = 0.0f32;
            for s in 0..model.states {
                let v = model.q(values, s, policy[s as usize] as u32, settings.gamma);
                let d = crate::math::abs(v - values[s as usize]);
                if d > delta {
                    delta = d;
                }
                values[s as usize] = v;
            }
            if delta < settings.theta {
                break;
            }
        }
        // Improvement.
        let mut stable = true;
        for s in 0..model.states {
            let current = policy[s as usize] as u32;
            let mut best = current;
            let mut best_q = model.q(values, s, current, settings.gamma);
            for a in 0..model.actions {
                let q = model.q(values, s, a, settings.gamma);
                if q > best_q {
                    best_q = q;
                    best = a;
                }
            }
            if best != current {
                policy[s as usize] = best as u8;
                stable = false;
            }
        }
        if stable {
            report.converged = true;
            break;
        }
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    // Two states; in state 0 action 1 moves to state 1 (reward 0), action 0 stays (reward 0);
    // in state 1 either action stays with reward 1. The optimal policy takes action 1 in 0.
    #[test]
    fn finds_the_optimal_policy_of_a_chain() {
        let offsets = [0, 1, 2, 3, 4];
        let next = [0, 1, 1, 1];
        let prob = [1.0; 4];
        let reward = [0.0, 0.0, 1.0, 1.0];
        let m = Model {
            states: 2,
            actions: 2,
            offsets: &offsets,
            next: &next,
            prob: &prob,
            reward: &reward,
        };
        let mut v = [0.0; 2];
        let mut p = [0u8; 2];
        let r = solve(&m, Settings::GSS, &mut v, &mut p).unwrap();
        assert!(r.converged);
        assert_eq!(p[0], 1);
        assert!((v[1] - 10.0).abs() < 1e-2, "{v:?}");
        assert!((v[0] - 9.0).abs() < 1e-2, "{v:?}");
    }
}
