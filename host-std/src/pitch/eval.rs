//! The seed paper's evaluation (`reference/pitch-irl.md` §11–12): agents played from the
//! test split's reception frames and compared with the demonstrations of the same split.
//!
//! # What is counted, and the choices the paper leaves open
//!
//! - **States**: every state in which the attackers choose an action — for an agent, each
//!   state before a step of its episode (not the terminal one); for a demonstration, each of
//!   its steps (the reception to the shot, 10 Hz), with the action inferred for it.
//! - **On-ball / off-ball** by role, as the paper's Tables 6–7 name its agents: the on-ball
//!   player is attacker slot 1 (the receiver of the assist pass, who starts with the ball
//!   and shoots in the demonstrations), the off-ball players are slots 0, 2 and 3. "All"
//!   pools the four.
//! - **Position distribution**: the 5 × 8 half-court grid of [`soccerlab_core::pitch::grid`]
//!   plus one more cell for the own half (x < 0), so no position is dropped: 41 cells.
//! - **Action distribution**: the 12 actions.
//! - **Smoothing**: every cell of both distributions gets `alpha` pseudo-counts before
//!   normalising (default 0.5, Jeffreys' prior), so an empty cell of the agents'
//!   distribution gives a finite divergence. The paper's DQAAS action KL of ~10 suggests a
//!   far smaller pseudo-count; KLs are comparable only at the same `alpha`.
//! - **KL direction**: KL(P ‖ Q) = Σ P ln(P / Q), P the demonstrations, Q the agents
//!   (natural log): where real players go and the agents do not costs most.
//! - **Shooting distance** (Table 5): the Euclidean distance in pitch units from the
//!   shooter's position in the state it shot from to the centre of the goal (1, 0), over
//!   the episodes with a shot (an episode's first shot); for a demonstration, the shooter's
//!   position at its last step (the shot).
//! - **Relative distances** (Figure 3): the distance in pitch units from each off-ball
//!   attacker to the on-ball one, per state, in [`REL_BINS`] bins of [`REL_BIN`] (the last
//!   one open-ended).
//!
//! Episodes: each test start `i` is played `repeats` times, repeat `r` seeded
//! `Rng::derive_seed(seed, r · starts + i)` (the environment's draws) with the shooter
//! holding the ball, as training starts its episodes. Random play draws from
//! `Rng::stream(episode seed, 0, Purpose::POLICY)`.

use super::demos::DemoSet;
use super::prep::{Demo, Step};
use anyhow::{Result, anyhow, bail};
use serde::Serialize;
use soccerlab_core::Env as _;
use soccerlab_core::math;
use soccerlab_core::pitch::env::{self, ACTIONS, Outcome};
use soccerlab_core::pitch::grid::{COLS, ROWS, cell};
use soccerlab_core::pitch::{ATTACKERS, Vec2};
use soccerlab_core::policy::Policy as _;
use soccerlab_core::rng::{Purpose, Rng};

/// Cells of the position distribution: the 5 × 8 grid and the own half.
pub const CELLS: usize = ROWS * COLS + 1;
/// Width of a relative-distance bin, pitch units.
pub const REL_BIN: f32 = 0.05;
/// Relative-distance bins (the last holds everything from `(REL_BINS − 1) · REL_BIN` on).
pub const REL_BINS: usize = 21;
/// The centre of the goal attacked, pitch units.
pub const GOAL: Vec2 = [1.0, 0.0];
/// The on-ball attacker slot (the shooter).
pub const ON_BALL: usize = 1;
/// Player groups of every table, in order.
pub const GROUPS: [&str; 3] = ["all", "on-ball", "off-ball"];

/// The cell index of a position: `row · COLS + column`, or the last cell for the own half.
pub fn cell_index(p: Vec2) -> usize {
    cell(p).map_or(CELLS - 1, |(r, c)| r * COLS + c)
}

/// Euclidean distance (libm's correctly rounded square root: the same bits on every target).
fn dist(a: Vec2, b: Vec2) -> f32 {
    let (dx, dy) = (a[0] - b[0], a[1] - b[1]);
    math::sqrt(dx * dx + dy * dy)
}

/// Counts over a set of episodes (agents) or sequences (demonstrations).
#[derive(Clone, Debug, PartialEq)]
pub struct Counts {
    /// Positions per group ([`GROUPS`]) and cell.
    pub positions: [[u64; CELLS]; 3],
    /// Actions per group and action.
    pub actions: [[u64; ACTIONS as usize]; 3],
    /// Off-ball to on-ball distances per bin.
    pub relative: [u64; REL_BINS],
    /// Sum of those distances (pitch units).
    pub relative_sum: f64,
    /// Episodes (or sequences).
    pub episodes: u64,
    /// Goals.
    pub goals: u64,
    /// Episodes with a shot.
    pub shots: u64,
    /// Sum of the shooting distances over those episodes.
    pub shot_distance_sum: f64,
    /// States counted.
    pub states: u64,
    /// Sum over episodes of the on-ball attacker's start distance to the goal.
    pub start_distance_sum: f64,
}

impl Default for Counts {
    fn default() -> Counts {
        Counts {
            positions: [[0; CELLS]; 3],
            actions: [[0; ACTIONS as usize]; 3],
            relative: [0; REL_BINS],
            relative_sum: 0.0,
            episodes: 0,
            goals: 0,
            shots: 0,
            shot_distance_sum: 0.0,
            states: 0,
            start_distance_sum: 0.0,
        }
    }
}

impl Counts {
    /// Counts one state: the attackers' positions and the actions chosen in it.
    pub fn state(&mut self, attackers: &[Vec2; ATTACKERS], actions: &[u32; ATTACKERS]) {
        for k in 0..ATTACKERS {
            let g = if k == ON_BALL { 1 } else { 2 };
            let c = cell_index(attackers[k]);
            let a = (actions[k] as usize).min(ACTIONS as usize - 1);
            for g in [0, g] {
                self.positions[g][c] += 1;
                self.actions[g][a] += 1;
            }
            if k != ON_BALL {
                let d = dist(attackers[k], attackers[ON_BALL]);
                let b = ((d / REL_BIN) as usize).min(REL_BINS - 1);
                self.relative[b] += 1;
                self.relative_sum += d as f64;
            }
        }
        self.states += 1;
    }

    /// Adds another set of counts.
    pub fn add(&mut self, o: &Counts) {
        for g in 0..3 {
            for (a, b) in self.positions[g].iter_mut().zip(&o.positions[g]) {
                *a += b;
            }
            for (a, b) in self.actions[g].iter_mut().zip(&o.actions[g]) {
                *a += b;
            }
        }
        for (a, b) in self.relative.iter_mut().zip(&o.relative) {
            *a += b;
        }
        self.relative_sum += o.relative_sum;
        self.episodes += o.episodes;
        self.goals += o.goals;
        self.shots += o.shots;
        self.shot_distance_sum += o.shot_distance_sum;
        self.states += o.states;
        self.start_distance_sum += o.start_distance_sum;
    }

    /// Goals per episode.
    pub fn goal_rate(&self) -> f64 {
        self.goals as f64 / self.episodes.max(1) as f64
    }

    /// Mean distance from an off-ball attacker to the on-ball one (pitch units).
    pub fn mean_relative(&self) -> f64 {
        self.relative_sum / self.relative.iter().sum::<u64>().max(1) as f64
    }

    /// Mean shooting distance over the episodes with a shot (`None` without one).
    pub fn shot_distance(&self) -> Option<f64> {
        (self.shots > 0).then(|| self.shot_distance_sum / self.shots as f64)
    }
}

/// KL(P ‖ Q) of two count vectors after adding `alpha` to every cell of each (natural log).
/// `alpha` must be positive unless every cell of `q` where `p` has mass is non-empty.
pub fn kl(p: &[u64], q: &[u64], alpha: f64) -> f64 {
    assert_eq!(p.len(), q.len(), "distributions over different supports");
    let n = p.len() as f64;
    let (sp, sq) = (
        p.iter().sum::<u64>() as f64 + alpha * n,
        q.iter().sum::<u64>() as f64 + alpha * n,
    );
    let mut d = 0.0;
    for (&a, &b) in p.iter().zip(q) {
        let pa = (a as f64 + alpha) / sp;
        if pa > 0.0 {
            let qb = (b as f64 + alpha) / sq;
            d += pa * math::ln_f64(pa / qb);
        }
    }
    d
}

/// The demonstrations' counts over their test split.
pub fn demo_counts(set: &DemoSet) -> Result<Counts> {
    let mut c = Counts::default();
    for d in test_sequences(set)? {
        count_demo(&mut c, d);
    }
    Ok(c)
}

fn count_demo(c: &mut Counts, d: &Demo) {
    for s in &d.steps {
        c.state(&s.pos.attackers, &s.actions.map(u32::from));
    }
    c.episodes += 1;
    c.goals += d.goal as u64;
    c.start_distance_sum += dist(d.start.attackers[ON_BALL], GOAL) as f64;
    if let Some(last) = d.steps.last() {
        c.shots += 1;
        c.shot_distance_sum += dist(last.pos.attackers[ON_BALL], GOAL) as f64;
    }
}

/// The test split's sequences (an error when there are none).
pub fn test_sequences(set: &DemoSet) -> Result<Vec<&Demo>> {
    let v: Vec<&Demo> = set.sequences.iter().filter(|d| d.test).collect();
    if v.is_empty() {
        bail!("the demonstration set has no test sequences to evaluate from");
    }
    Ok(v)
}

/// Who plays the attackers.
#[derive(Clone, Debug)]
pub enum Agent {
    /// A trained Q-network, greedy.
    Net(soccerlab_core::policy::pitch::QNet<Vec<f32>>),
    /// The scripted attack of `pitch::heuristic`.
    Heuristic,
    /// Uniformly random actions.
    Random,
    /// The demonstration's own inferred actions, replayed (idle once they run out).
    Replay,
}

impl Agent {
    /// An agent from its command-line name: `heuristic`, `random`, `replay`, `qnet:FILE`,
    /// or a `pitch train` run folder (its `qnet.slq`).
    pub fn parse(spec: &str) -> Result<Agent> {
        Ok(match spec {
            "heuristic" => Agent::Heuristic,
            "random" => Agent::Random,
            "replay" => Agent::Replay,
            _ => {
                let path = spec.strip_prefix("qnet:").unwrap_or(spec);
                let p = std::path::Path::new(path);
                let file = if p.is_dir() {
                    p.join("qnet.slq")
                } else {
                    p.to_path_buf()
                };
                if !file.exists() {
                    bail!(
                        "agent {spec:?}: not heuristic, random, replay, a qnet:FILE or a `pitch train` run folder ({} does not exist)",
                        file.display()
                    );
                }
                Agent::Net(super::qnet::load_policy(&file.display().to_string())?)
            }
        })
    }
}

/// One played episode, for the trajectory figures: the states (with their actions) and the
/// final positions, and how it ended.
#[derive(Clone, Debug)]
pub struct Episode {
    /// The states and actions.
    pub steps: Vec<Step>,
    /// The outcome.
    pub outcome: Option<Outcome>,
}

/// Plays `agent` from every test start `repeats` times; returns the counts and the
/// episodes of repeat 0 for the first `keep` starts.
pub fn play(
    agent: &Agent,
    set: &DemoSet,
    repeats: u32,
    seed: u64,
    keep: usize,
) -> Result<(Counts, Vec<Episode>)> {
    if repeats == 0 {
        bail!("repeats must be at least 1");
    }
    let starts = test_sequences(set)?;
    let mut e = env::Env::new(env::Config::DEFAULT).map_err(|e| anyhow!("{e}"))?;
    let mut counts = Counts::default();
    let mut kept = Vec::new();
    let mut rewards = [0f32; ATTACKERS];
    let mut policy = agent.clone();
    for r in 0..repeats as usize {
        for (i, d) in starts.iter().enumerate() {
            let ep_seed = Rng::derive_seed(seed, (r * starts.len() + i) as u64);
            e.reset_to(ep_seed, &d.start, Some(ON_BALL))
                .map_err(|err| anyhow!("test sequence {i} of {}: {err}", d.game))?;
            let mut rng = Rng::stream(ep_seed, 0, Purpose::POLICY);
            let mut steps = Vec::new();
            let mut shot = None;
            counts.start_distance_sum += dist(d.start.attackers[ON_BALL], GOAL) as f64;
            for t in 0.. {
                let mut actions = [0u32; ATTACKERS];
                for (k, a) in actions.iter_mut().enumerate() {
                    *a = match &mut policy {
                        Agent::Net(q) => q.act(&e, k),
                        Agent::Heuristic => soccerlab_core::policy::pitch::Heuristic.act(&e, k),
                        Agent::Random => rng.below(ACTIONS),
                        Agent::Replay => d.steps.get(t).map_or(0, |s| s.actions[k] as u32),
                    };
                }
                let pos = e.positions();
                counts.state(&pos.attackers, &actions);
                if r == 0 && i < keep {
                    steps.push(Step {
                        frame: t as f32,
                        pos,
                        actions: actions.map(|a| a as u8),
                    });
                }
                let s = e
                    .step(&actions, &mut rewards)
                    .map_err(|err| anyhow!("{err}"))?;
                if shot.is_none()
                    && let Some((k, _)) = e.events().shot
                {
                    shot = Some(dist(pos.attackers[k as usize], GOAL));
                }
                if s.done() {
                    break;
                }
            }
            counts.episodes += 1;
            let outcome = e.outcome();
            counts.goals += (outcome == Some(Outcome::Goal)) as u64;
            if let Some(sd) = shot {
                counts.shots += 1;
                counts.shot_distance_sum += sd as f64;
            }
            if r == 0 && i < keep {
                let pos = e.positions();
                steps.push(Step {
                    frame: steps.len() as f32,
                    pos,
                    actions: [0; ATTACKERS],
                });
                kept.push(Episode { steps, outcome });
            }
        }
    }
    Ok((counts, kept))
}

/// The divergences of one agent's counts from the demonstrations' ([`GROUPS`] order).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Divergences {
    /// Position KL per group.
    pub positions: [f64; 3],
    /// Action KL per group.
    pub actions: [f64; 3],
    /// Relative-distance KL (off-ball to on-ball).
    pub relative: f64,
}

/// KL(demos ‖ agent) of every table at smoothing `alpha`.
pub fn divergences(demos: &Counts, agent: &Counts, alpha: f64) -> Divergences {
    Divergences {
        positions: core::array::from_fn(|g| kl(&demos.positions[g], &agent.positions[g], alpha)),
        actions: core::array::from_fn(|g| kl(&demos.actions[g], &agent.actions[g], alpha)),
        relative: kl(&demos.relative, &agent.relative, alpha),
    }
}

/// Mean and sample standard deviation (0 for one value).
pub fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n.max(1.0);
    if v.len() < 2 {
        return (m, 0.0);
    }
    let var = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (m, math::sqrt_f64(var))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pitch::irl::tests_support::tiny_set;

    #[test]
    fn kl_is_zero_for_equal_distributions_and_positive_otherwise() {
        let p = [5, 3, 0, 2];
        assert!(kl(&p, &p, 0.5).abs() < 1e-12);
        assert!(kl(&p, &[2, 3, 5, 0], 0.5) > 0.1);
        // Scale-free: the same shares at twice the counts, no smoothing.
        assert!(kl(&[1, 2, 3], &[2, 4, 6], 0.0).abs() < 1e-12);
        // By hand: P = (3/4, 1/4), Q = (1/4, 3/4) with alpha 0.
        let want = 0.75 * math::ln_f64(3.0) + 0.25 * math::ln_f64(1.0 / 3.0);
        assert!((kl(&[3, 1], &[1, 3], 0.0) - want).abs() < 1e-12);
        // Smoothing keeps an empty agent cell finite.
        assert!(kl(&[1, 1], &[2, 0], 0.5).is_finite());
    }

    #[test]
    fn cells_cover_the_grid_and_the_own_half() {
        assert_eq!(cell_index([-0.5, 0.0]), CELLS - 1);
        assert_eq!(cell_index([0.0, -0.42]), 0);
        assert_eq!(cell_index([0.99, 0.41]), ROWS * COLS - 1);
    }

    #[test]
    fn counts_split_on_ball_and_off_ball_and_sum_to_all() {
        let mut c = Counts::default();
        let att = [[0.12, 0.0], [0.9, 0.0], [0.5, 0.2], [-0.3, 0.0]];
        c.state(&att, &[0, 11, 5, 1]);
        assert_eq!(c.positions[1].iter().sum::<u64>(), 1);
        assert_eq!(c.positions[2].iter().sum::<u64>(), 3);
        assert_eq!(c.positions[0].iter().sum::<u64>(), 4);
        assert_eq!(c.actions[1][11], 1);
        assert_eq!(c.actions[2][11], 0);
        assert_eq!(c.positions[2][CELLS - 1], 1);
        // Distances 0.78, ~0.447 and 1.2 (open-ended last bin).
        assert_eq!(c.relative[15], 1);
        assert_eq!(c.relative[8], 1);
        assert_eq!(c.relative[REL_BINS - 1], 1);
    }

    #[test]
    fn replayed_demonstrations_count_like_the_demonstrations_and_runs_repeat() {
        let mut set = tiny_set();
        for d in &mut set.sequences {
            d.test = true;
        }
        let demos = demo_counts(&set).unwrap();
        assert_eq!(demos.episodes, set.sequences.len() as u64);
        let (a, kept) = play(&Agent::Random, &set, 2, 9, 1).unwrap();
        let (b, _) = play(&Agent::Random, &set, 2, 9, 0).unwrap();
        assert_eq!(a, b, "the same seed plays the same episodes");
        assert_eq!(a.episodes, 2 * demos.episodes);
        assert_eq!(kept.len(), 1);
        let (c, _) = play(&Agent::Random, &set, 2, 10, 0).unwrap();
        assert_ne!(a, c, "another seed plays other episodes");
        let (h, _) = play(&Agent::Heuristic, &set, 1, 9, 0).unwrap();
        assert!(h.states > 0 && h.episodes == demos.episodes);
        let d = divergences(&demos, &a, 0.5);
        assert!(
            d.positions
                .iter()
                .chain(&d.actions)
                .all(|v| v.is_finite() && *v >= 0.0)
        );
    }

    #[test]
    fn a_set_without_test_sequences_is_refused() {
        let mut set = tiny_set();
        for d in &mut set.sequences {
            d.test = false;
        }
        let e = play(&Agent::Random, &set, 1, 1, 0).unwrap_err().to_string();
        assert!(e.contains("no test sequences"), "{e}");
    }

    #[test]
    fn agent_names_are_parsed_or_refused() {
        assert!(matches!(
            Agent::parse("heuristic").unwrap(),
            Agent::Heuristic
        ));
        assert!(matches!(Agent::parse("random").unwrap(), Agent::Random));
        let e = Agent::parse("qnet:/no/such.slq").unwrap_err().to_string();
        assert!(e.contains("does not exist"), "{e}");
    }
}
