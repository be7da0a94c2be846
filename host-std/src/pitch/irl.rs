//! The projection-method IRL loop (Abbeel and Ng 2004; `reference/pitch-irl.md` §8) per
//! attacker, over DDQN runs ([`super::train`]):
//!
//! ```text
//! μ_E[k]  = the demonstrations' feature expectations (subset `train_goal` by default)
//! μ(0)[k] = uniformly random play from the same subset's reception frames
//! w(1)[k] = μ_E[k] − μ(0)[k]                                  (learn::irl::Projection::start)
//! iteration i = 1, 2, …:
//!     train DDQN on R_basic + w(i)[k]·φ_k for every attacker k (one network, seed derive(seed, i))
//!     μ(i)[k] = greedy roll-outs of that network, one per reception frame of the subset
//!     for every attacker still running: project, w(i+1)[k], t(i+1)[k]   (Projection::step)
//! stop when every attacker has t ≤ ε (0.1), stalled (uᵀu = 0) or reached the cap (30)
//! ```
//!
//! μ(i) uses the same γ and the same horizon rule as μ_E (the states in which the
//! attackers act, from the reception frame: [`soccerlab_core::pitch::features::Discounted`]).
//! An attacker whose iteration is over keeps its last `w` while the others go on (one
//! network trains on all four rewards). Every iteration's `w`, `t`, `μ` and `μ̄` is kept.
//! The learned weights `w*[k]` are each attacker's last `w`; DDQN_IRL is
//! `pitch train --algo ddqn-irl` on them. The reward of every DDQN run uses each attacker's
//! `w` scaled to unit L2 norm ([`tp::unit_weights`], §8's `‖w‖₂ ≤ 1`): the raw
//! `w = μ_E − μ̄` has the scale of the discounted sums (tens) and would swamp `R_basic`.
//! `iterations.csv` keeps the raw `w`; `weights.json` has both.
//!
//! The state ([`IrlState`], kind `PIRL`) holds the finished iterations and the DDQN run in
//! progress, so a killed loop resumes bit for bit; the projections are recomputed from
//! the stored μ's (the arithmetic is deterministic).

use super::demos::DemoSet;
use super::train::{self, Algo, Observer, Prepared, RunConfig, RunState};
use crate::checkpoint;
use anyhow::{Context, Result, anyhow, bail};
use serde::{Deserialize, Serialize};
use soccerlab_core::learn::irl::{self, History, Projection, Status};
use soccerlab_core::pitch::env;
use soccerlab_core::pitch::features::FEATURES;
use soccerlab_core::pitch::{ATTACKERS, Positions};
use soccerlab_core::rng::Rng;
use soccerlab_core::train::pitch as tp;

/// Checkpoint kind of an IRL loop's state.
pub const KIND: [u8; 4] = *b"PIRL";

/// The loop's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IrlConfig {
    /// Stop at `t ≤ epsilon` (§8: 0.1).
    pub epsilon: f32,
    /// Most values of `w` per attacker (30).
    pub iterations: u32,
    /// Demonstration subset of μ_E and of the roll-out starts (`train_goal` or `train`).
    pub subset: String,
    /// The DDQN run of each iteration (its `algo` is `ddqn-irl`, its `weights` set by the
    /// loop, its seed derived per iteration from this one).
    pub train: RunConfig,
}

impl IrlConfig {
    /// §8's stopping rule with §9's DDQN of `steps` steps per iteration.
    pub fn paper(steps: u64, seed: u64) -> IrlConfig {
        IrlConfig {
            epsilon: irl::Config::PAPER.epsilon,
            iterations: irl::Config::PAPER.max_iters,
            subset: "train_goal".into(),
            train: RunConfig::paper(Algo::DdqnIrl, steps, seed),
        }
    }
}

/// One finished iteration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Iteration {
    /// `i` (from 1).
    pub i: u32,
    /// The weights trained on, per attacker.
    pub w: Vec<Vec<f32>>,
    /// μ of the trained policy, per attacker.
    pub mu: Vec<Vec<f32>>,
    /// `t(i + 1)` per attacker after the projection (unchanged for attackers already done).
    pub t: Vec<f32>,
    /// The projection status per attacker after this iteration.
    pub status: Vec<String>,
    /// Goals of the roll-outs that estimated μ.
    pub goals: u32,
    /// Roll-outs.
    pub episodes: u32,
    /// Steps the DDQN trained.
    pub steps: u64,
}

/// The loop's state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IrlState {
    /// Settings.
    pub config: IrlConfig,
    /// μ_E per attacker.
    pub mu_e: Vec<Vec<f32>>,
    /// μ(0) per attacker (random play).
    pub mu_0: Vec<Vec<f32>>,
    /// Goals of the random roll-outs.
    pub goals_0: u32,
    /// Demonstrations in the subset.
    pub sequences: u32,
    /// Finished iterations.
    pub iterations: Vec<Iteration>,
    /// The DDQN run of the iteration in progress.
    pub run: Option<RunState>,
}

/// The current projection of every attacker.
#[derive(Clone, Debug, PartialEq)]
pub struct Current {
    /// `w(i)` per attacker.
    pub w: tp::Weights,
    /// `t(i)` per attacker.
    pub t: [f32; ATTACKERS],
    /// The status per attacker.
    pub status: [Status; ATTACKERS],
}

impl Current {
    /// Whether every attacker is done.
    pub fn done(&self) -> bool {
        self.status.iter().all(|s| s.is_done())
    }
}

fn rows(x: &[[f32; FEATURES]; ATTACKERS]) -> Vec<Vec<f32>> {
    x.iter().map(|r| r.to_vec()).collect()
}

/// The subset's reception frames and whether a sequence is in it.
fn in_subset(subset: &str, d: &super::prep::Demo) -> Result<bool> {
    Ok(match subset {
        "train_goal" => !d.test && d.goal,
        "train" => !d.test,
        _ => bail!(
            "unknown IRL subset {:?} (known: train_goal, train)",
            crate::clip(subset)
        ),
    })
}

/// The roll-out starts of the subset.
pub fn subset_starts(set: &DemoSet, subset: &str) -> Result<Vec<Positions>> {
    let mut out = Vec::new();
    for d in &set.sequences {
        if in_subset(subset, d)? {
            out.push(d.start);
        }
    }
    if out.is_empty() {
        bail!("the demonstration set has no sequences in subset {subset}");
    }
    Ok(out)
}

impl IrlState {
    /// A fresh loop: μ_E of the subset, μ(0) of random play.
    pub fn new(config: &IrlConfig, set: &DemoSet) -> Result<IrlState> {
        train::check_demos(set)?;
        if !(config.epsilon.is_finite() && config.epsilon >= 0.0) || config.iterations == 0 {
            bail!("IRL needs epsilon >= 0 and at least one iteration");
        }
        let starts = subset_starts(set, &config.subset)?;
        let gamma = config.train.gamma;
        let e = super::features::expectation(set, &config.subset, gamma, |d| {
            in_subset(&config.subset, d).unwrap_or(false)
        });
        let mut envr = env::Env::new(env::Config::DEFAULT).map_err(|e| anyhow!("{e}"))?;
        let shape = config.train.settings(0)?.shape;
        let (mu0, goals_0) = tp::feature_expectations(
            &mut envr,
            &shape,
            None,
            &starts,
            Some(1),
            Rng::derive_seed(config.train.seed, u64::MAX),
            gamma,
        )
        .map_err(|e| anyhow!("{e}"))?;
        Ok(IrlState {
            config: config.clone(),
            mu_e: e.mu,
            mu_0: rows(&mu0.mean()),
            goals_0,
            sequences: starts.len() as u32,
            iterations: Vec::new(),
            run: None,
        })
    }

    /// Replays the projections from the stored μ's.
    pub fn current(&self) -> Result<Current> {
        let cfg = irl::Config {
            epsilon: self.config.epsilon,
            max_iters: self.config.iterations,
        };
        let n = cfg.max_iters as usize;
        let mut cur = Current {
            w: tp::NO_WEIGHTS,
            t: [0.0; ATTACKERS],
            status: [Status::Running; ATTACKERS],
        };
        for k in 0..ATTACKERS {
            let (mut mu, mut bar, mut w, mut t) = (
                vec![0.0; n * FEATURES],
                vec![0.0; n * FEATURES],
                vec![0.0; n * FEATURES],
                vec![0.0; n],
            );
            let h = History {
                mu: &mut mu,
                mu_bar: &mut bar,
                w: &mut w,
                t: &mut t,
            };
            let mut p = Projection::start(cfg, &self.mu_e[k], &self.mu_0[k], h)
                .map_err(|e| anyhow!("attacker {k}: {e}"))?;
            for it in &self.iterations {
                if p.status().is_done() {
                    break;
                }
                p.step(&it.mu[k])
                    .map_err(|e| anyhow!("attacker {k}: {e}"))?;
            }
            cur.w[k].copy_from_slice(p.w());
            cur.t[k] = p.t();
            cur.status[k] = p.status();
        }
        Ok(cur)
    }

    /// Whether the loop is over.
    pub fn done(&self) -> Result<bool> {
        Ok(self.current()?.done())
    }

    /// Saves atomically.
    pub fn save(&self, path: &std::path::Path) -> Result<()> {
        checkpoint::save(path, KIND, self)
    }

    /// Loads.
    pub fn load(path: &std::path::Path) -> Result<IrlState> {
        let s: IrlState = checkpoint::load(path, KIND)?;
        s.current()
            .with_context(|| format!("{} is not a usable IRL state", path.display()))?;
        Ok(s)
    }
}

/// Hooks of the loop.
pub trait IrlObserver {
    /// The DDQN run of the iteration in progress, after every episode.
    fn episode(&mut self, _irl: &IrlState, _run: &RunState) {}
    /// A checkpoint of the whole loop is due (inside an iteration's run, and after each
    /// iteration).
    fn checkpoint(&mut self, _irl: &IrlState) -> Result<()> {
        Ok(())
    }
    /// An iteration finished.
    fn iteration(&mut self, _irl: &IrlState) {}
}

/// Ignores everything.
pub struct Quiet;
impl IrlObserver for Quiet {}

struct Inner<'a> {
    irl: &'a mut IrlState,
    obs: &'a mut dyn IrlObserver,
}

impl Observer for Inner<'_> {
    fn episode(&mut self, run: &RunState) {
        self.obs.episode(self.irl, run);
    }
    fn checkpoint(&mut self, run: &RunState) -> Result<()> {
        self.irl.run = Some(run.clone());
        self.obs.checkpoint(self.irl)
    }
}

/// Runs the loop until every attacker is done, or until `max_iterations` more iterations
/// finish.
pub fn drive(
    state: &mut IrlState,
    set: &DemoSet,
    max_iterations: Option<u32>,
    obs: &mut dyn IrlObserver,
) -> Result<()> {
    let starts = subset_starts(set, &state.config.subset)?;
    let mut prepared: Option<Prepared> = None;
    let mut done_here = 0u32;
    loop {
        let cur = state.current()?;
        if cur.done() || max_iterations.is_some_and(|m| done_here >= m) {
            return Ok(());
        }
        let i = state.iterations.len() as u32 + 1;
        let mut run = match state.run.take() {
            Some(r) => r,
            None => {
                let mut cfg = state.config.train.clone();
                cfg.algo = Algo::DdqnIrl;
                cfg.seed = Rng::derive_seed(state.config.train.seed, i as u64);
                cfg.weights = Some(rows(&tp::unit_weights(&cur.w)));
                let p = prepared.get_or_insert(train::prepare(set, &cfg)?);
                RunState::new(&cfg, p)?
            }
        };
        let p = match &prepared {
            Some(p) => p.clone(),
            None => train::prepare(set, &run.config)?,
        };
        prepared = Some(p.clone());
        {
            let mut inner = Inner {
                irl: state,
                obs: &mut *obs,
            };
            train::drive(&mut run, &p, None, &mut inner)
                .with_context(|| format!("IRL iteration {i}"))?;
        }
        let shape = run.validate()?.shape;
        let mut envr = env::Env::new(env::Config::DEFAULT).map_err(|e| anyhow!("{e}"))?;
        let (mu, goals) = tp::feature_expectations(
            &mut envr,
            &shape,
            Some(&run.params),
            &starts,
            Some(1),
            Rng::derive_seed(state.config.train.seed, u64::MAX - i as u64),
            state.config.train.gamma,
        )
        .map_err(|e| anyhow!("IRL iteration {i}: {e}"))?;
        let mu = mu.mean();
        if mu.iter().flatten().any(|v| !v.is_finite()) {
            bail!("IRL iteration {i}: the policy's feature expectations are not finite");
        }
        state.iterations.push(Iteration {
            i,
            w: rows(&cur.w),
            mu: rows(&mu),
            t: Vec::new(),
            status: Vec::new(),
            goals,
            episodes: starts.len() as u32,
            steps: run.progress.steps,
        });
        let after = state.current()?;
        if let Some(last) = state.iterations.last_mut() {
            last.t = after.t.to_vec();
            last.status = after.status.iter().map(|s| format!("{s:?}")).collect();
        }
        state.run = None;
        done_here += 1;
        obs.iteration(state);
        obs.checkpoint(state)?;
    }
}

/// The learned weights as `pitch train --weights` reads them (`weights.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WeightsFile {
    /// The feature names.
    pub features: Vec<String>,
    /// `w* / ‖w*‖₂` per attacker slot (assister, shooter, attacker3, attacker4): the reward
    /// weights DDQN_IRL trains on.
    pub weights: Vec<Vec<f32>>,
    /// `w*` as the projection left it (`t = ‖w*‖₂`).
    pub raw: Vec<Vec<f32>>,
    /// `t` per attacker.
    pub t: Vec<f32>,
    /// The status per attacker.
    pub status: Vec<String>,
    /// Iterations run.
    pub iterations: u32,
}

impl IrlState {
    /// `weights.json`.
    pub fn weights_file(&self) -> Result<WeightsFile> {
        let c = self.current()?;
        Ok(WeightsFile {
            features: soccerlab_core::pitch::features::names()
                .iter()
                .map(|s| s.to_string())
                .collect(),
            weights: rows(&tp::unit_weights(&c.w)),
            raw: rows(&c.w),
            t: c.t.to_vec(),
            status: c.status.iter().map(|s| format!("{s:?}")).collect(),
            iterations: self.iterations.len() as u32,
        })
    }

    /// `iterations.csv`: one row per (iteration, attacker): t, goals, w and μ.
    pub fn iterations_csv(&self) -> String {
        let names = soccerlab_core::pitch::features::names();
        let mut s = String::from("iteration,attacker,t,status,goals,episodes");
        for n in names {
            s.push_str(&format!(",w_{n}"));
        }
        for n in names {
            s.push_str(&format!(",mu_{n}"));
        }
        s.push('\n');
        for it in &self.iterations {
            for k in 0..ATTACKERS {
                s.push_str(&format!(
                    "{},{},{},{},{},{}",
                    it.i,
                    super::features::SLOTS[k],
                    it.t.get(k).copied().unwrap_or(f32::NAN),
                    it.status.get(k).map_or("", |s| s.as_str()),
                    it.goals,
                    it.episodes
                ));
                for v in &it.w[k] {
                    s.push_str(&format!(",{v}"));
                }
                for v in &it.mu[k] {
                    s.push_str(&format!(",{v}"));
                }
                s.push('\n');
            }
        }
        s
    }
}

#[cfg(test)]
pub(crate) mod tests_support {
    use super::*;
    use crate::pitch::prep::{Demo, Mapping, Step};
    use soccerlab_core::pitch::env::DEFAULT_START;

    /// A demonstration set of a few copies of the default start, idling to a shot.
    pub(crate) fn tiny_set() -> DemoSet {
        let mk = |i: usize, test: bool| {
            let mut p = DEFAULT_START;
            p.attackers[1][0] -= 0.01 * i as f32;
            let steps = (0..5)
                .map(|t| Step {
                    frame: t as f32,
                    pos: p,
                    actions: if t == 4 { [5, 11, 5, 5] } else { [5; 4] },
                })
                .collect();
            Demo {
                game: format!("g{i}"),
                team: "Home".into(),
                period: 1,
                attackers: Default::default(),
                defenders: Default::default(),
                pass_start_frame: 0,
                recv_frame: 0,
                shot_frame: 4,
                goal: true,
                shot_subtype: "ON TARGET-GOAL".into(),
                set_piece: String::new(),
                test,
                start: p,
                steps,
            }
        };
        DemoSet {
            source: "test".into(),
            mapping: Mapping::Grf,
            rate_hz: 10,
            idle_speed_mps: 0.5,
            split_rule: String::new(),
            sequences: (0..6).map(|i| mk(i, i == 5)).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::tests_support::*;
    use super::*;

    fn tiny(steps: u64) -> IrlConfig {
        let mut c = IrlConfig::paper(steps, 5);
        c.iterations = 3;
        c.train = RunConfig {
            hidden: vec![16],
            batch: 16,
            warmup: 32,
            epsilon_steps: 100,
            target_every: 50,
            update_every: 2,
            capacity: 1_000,
            n_step: 4,
            lr: 1e-3,
            checkpoint_every: 100,
            ..c.train
        };
        c
    }

    #[test]
    fn the_loop_keeps_every_iteration_and_resumes_bit_for_bit() {
        let set = tiny_set();
        let cfg = tiny(150);
        let mut whole = IrlState::new(&cfg, &set).unwrap();
        assert_eq!(whole.sequences, 5);
        let w1 = whole.current().unwrap().w;
        // w(1) = μ_E − μ(0).
        for (k, row) in w1.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                assert_eq!(v, whole.mu_e[k][j] - whole.mu_0[k][j]);
            }
        }
        drive(&mut whole, &set, None, &mut Quiet).unwrap();
        assert!(whole.done().unwrap());
        assert!(!whole.iterations.is_empty() && whole.iterations.len() <= 3);
        assert_eq!(whole.iterations[0].w, rows(&w1));
        // Stopped inside the first iteration's run, then resumed.
        struct StopAt(u32);
        impl IrlObserver for StopAt {
            fn checkpoint(&mut self, _: &IrlState) -> Result<()> {
                self.0 -= 1;
                if self.0 == 0 { bail!("killed") } else { Ok(()) }
            }
        }
        let mut part = IrlState::new(&cfg, &set).unwrap();
        assert!(drive(&mut part, &set, None, &mut StopAt(1)).is_err());
        let saved = checkpoint::encode(KIND, &part).unwrap();
        assert!(part.run.is_some() && part.iterations.is_empty());
        let mut resumed: IrlState = checkpoint::decode(&saved, KIND, "part").unwrap();
        drive(&mut resumed, &set, None, &mut Quiet).unwrap();
        assert_eq!(
            checkpoint::encode(KIND, &resumed).unwrap(),
            checkpoint::encode(KIND, &whole).unwrap()
        );
        let wf = whole.weights_file().unwrap();
        assert_eq!(wf.weights.len(), 4);
        assert!(whole.iterations_csv().lines().count() == 1 + 4 * whole.iterations.len());
    }
}
