//! `soccerlab pitch features`: the demonstrations' discounted feature expectations per
//! attacker slot, the projection method's μ_E (`reference/pitch-irl.md` §8):
//!
//! ```text
//! μ_E[k] = (1/m) Σ_i Σ_t γ^t φ_k(s_t^(i))
//! ```
//!
//! over the m sequences of a subset, t from 0 (the reception) to the shot, φ_k the relative
//! positional features of attacker k ([`soccerlab_core::pitch::features`]). The summation is
//! the core's ([`features::Discounted`] per sequence, [`features::Expectations`] over them:
//! f32, sequences and steps in order), the one the IRL loop uses for the policies' μ(π), so
//! the two are comparable bit for bit; the horizon rule is in [`features::Discounted`]. §8
//! leaves γ to the RL settings; the seed paper's DDQN uses **γ = 0.99** (§9), the default
//! here ([`GAMMA`]).
//!
//! Subsets: `all`, `goal`, `non_goal`, `train`, `test`, `train_goal` (the paper runs IRL on the
//! goal sequences of its training split).

use super::demos::DemoSet;
use super::prep::Demo;
use serde::Serialize;
use soccerlab_core::pitch::ATTACKERS;
use soccerlab_core::pitch::features::{self, Discounted, Expectations};
use std::fmt::Write as _;

/// The seed paper's discount (§9): the core's.
pub use soccerlab_core::pitch::features::GAMMA;

/// Names of the attacker slots.
pub const SLOTS: [&str; ATTACKERS] = ["assister", "shooter", "attacker3", "attacker4"];

/// μ_E of one subset.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Expectation {
    /// Subset name.
    pub subset: String,
    /// Sequences in it.
    pub sequences: usize,
    /// Per attacker slot, the feature expectation.
    pub mu: Vec<Vec<f32>>,
}

/// One demonstration's discounted feature sums, `Σ_t γ^t φ(s_t)` over its steps.
pub fn discounted(d: &Demo, gamma: f32) -> Discounted {
    let mut sum = Discounted::new(gamma);
    for s in &d.steps {
        sum.push(&s.pos);
    }
    sum
}

/// μ_E over the sequences `keep` selects.
pub fn expectation(
    set: &DemoSet,
    subset: &str,
    gamma: f32,
    keep: impl Fn(&Demo) -> bool,
) -> Expectation {
    let mut e = Expectations::new();
    for d in set.sequences.iter().filter(|d| keep(d)) {
        e.add(&discounted(d, gamma));
    }
    Expectation {
        subset: subset.to_string(),
        sequences: e.trajectories() as usize,
        mu: e.mean().iter().map(|row| row.to_vec()).collect(),
    }
}

/// Every subset of the module doc.
pub fn all_subsets(set: &DemoSet, gamma: f32) -> Vec<Expectation> {
    vec![
        expectation(set, "all", gamma, |_| true),
        expectation(set, "goal", gamma, |d| d.goal),
        expectation(set, "non_goal", gamma, |d| !d.goal),
        expectation(set, "train", gamma, |d| !d.test),
        expectation(set, "test", gamma, |d| d.test),
        expectation(set, "train_goal", gamma, |d| !d.test && d.goal),
    ]
}

/// CSV: one row per (subset, slot), one column per feature.
pub fn to_csv(es: &[Expectation]) -> String {
    let mut s = String::from("subset,sequences,slot,role");
    for n in features::names() {
        let _ = write!(s, ",{n}");
    }
    s.push('\n');
    for e in es {
        for (k, row) in e.mu.iter().enumerate() {
            let _ = write!(s, "{},{},{k},{}", e.subset, e.sequences, SLOTS[k]);
            for v in row {
                let _ = write!(s, ",{v:.6}");
            }
            s.push('\n');
        }
    }
    s
}
