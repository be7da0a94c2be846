//! `soccerlab pitch features`: the demonstrations' discounted feature expectations per
//! attacker slot, the projection method's μ_E (`reference/pitch-irl.md` §8):
//!
//! ```text
//! μ_E[k] = (1/m) Σ_i Σ_t γ^t φ_k(s_t^(i))
//! ```
//!
//! over the m sequences of a subset, t from 0 (the reception) to the shot, φ_k the relative
//! positional features of attacker k ([`soccerlab_core::pitch::features`]). §8 leaves γ to the
//! RL settings; the seed paper's DDQN uses **γ = 0.99** (§9), the default here. Sums run in f64
//! in sequence and step order, so the result is the same on every platform.
//!
//! Subsets: `all`, `goal`, `non_goal`, `train`, `test`, `train_goal` (the paper runs IRL on the
//! goal sequences of its training split).

use super::demos::DemoSet;
use super::prep::Demo;
use serde::Serialize;
use soccerlab_core::pitch::features::{self, FEATURES};
use soccerlab_core::pitch::{ATTACKERS, Positions};
use std::fmt::Write as _;

/// The seed paper's discount (§9).
pub const GAMMA: f64 = 0.99;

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
    pub mu: Vec<Vec<f64>>,
}

/// μ_E over the sequences `keep` selects.
pub fn expectation(
    set: &DemoSet,
    subset: &str,
    gamma: f64,
    keep: impl Fn(&Demo) -> bool,
) -> Expectation {
    let mut sum = [[0f64; FEATURES]; ATTACKERS];
    let mut m = 0usize;
    let mut phi = [[0f32; FEATURES]; ATTACKERS];
    for d in set.sequences.iter().filter(|d| keep(d)) {
        m += 1;
        let mut g = 1f64;
        for s in &d.steps {
            let p: Positions = s.pos;
            features::extract_all(&p, &mut phi);
            for k in 0..ATTACKERS {
                for (j, v) in phi[k].iter().enumerate() {
                    sum[k][j] += g * *v as f64;
                }
            }
            g *= gamma;
        }
    }
    let mu = sum
        .iter()
        .map(|row| {
            row.iter()
                .map(|v| if m == 0 { 0.0 } else { v / m as f64 })
                .collect()
        })
        .collect();
    Expectation {
        subset: subset.to_string(),
        sequences: m,
        mu,
    }
}

/// Every subset of the module doc.
pub fn all_subsets(set: &DemoSet, gamma: f64) -> Vec<Expectation> {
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
