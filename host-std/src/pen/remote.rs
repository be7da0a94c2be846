//! Pen Football PPO with its logical workers run apart from the learner: in other
//! processes or on other machines (the Python host's Ray driver, `soccerlab.ray`, runs them
//! as Ray actors), with the same bits as `soccerlab pen train --workers W` on one machine.
//!
//! [`super::train::drive`] runs an update as one call of the core
//! ([`soccerlab_core::train::pen::update`]); that call is two halves, and this module hands
//! them out separately:
//!
//! - the **worker** half ([`Worker::collect`]): one logical worker's copies step `horizon`
//!   times with a frozen copy of the learner's parameters against its opponent, then GAE
//!   ([`soccerlab_core::train::pen::collect_part`], the very function `update` runs per
//!   worker; for the feudal policy [`soccerlab_core::train::pen::feudal::collect_part`],
//!   both GAE passes, and the copies' goal windows). A worker keeps its copies (and their
//!   goal windows) between updates (games run across rollouts), and
//!   hands back with every rollout its copies as they stand ([`WorkerState`]): the learner
//!   keeps them in the run state, so a checkpoint is the same file as the CLI's, and a
//!   worker lost mid-run is rebuilt from the learner's copy and redoes its rollout with the
//!   same bits.
//! - the **learner** half ([`begin_update`], [`finish_update`]): the opponents are drawn in
//!   worker order from the league's stream (or elsewhere, by the league taken out of the
//!   run, [`super::league`]: [`begin_update_with`]), the workers' rollouts are merged in worker order
//!   into one buffer and the core's learner runs over it
//!   ([`soccerlab_core::train::pen::learn`], or the feudal learner
//!   [`soccerlab_core::train::pen::feudal::learn`] over the merged [`Extra`] buffers too);
//!   metrics, league records, snapshots and evaluations follow as in
//!   [`super::train::drive`] (the same function ends both).
//!
//! Both policies are split: the MLP and the feudal manager/worker network. What stays out:
//! REINFORCE (it plays one game and then updates, so every game needs the previous update's
//! weights: there is no batch of parallel rollouts to hand out; the CLI runs it), and
//! transport: a [`Rollout`] is plain vectors and a [`WorkerState`] is a checksummed
//! checkpoint frame (kind [`WORKER_KIND`]), for the host to move as it likes.

use super::train::{self, Algo, Learned, Observer, Resolved, Row, RunConfig, RunState};
use crate::checkpoint;
use crate::exec::Threads;
use anyhow::{Result, anyhow, bail};
use serde::{Deserialize, Serialize};
use soccerlab_core::learn::adam::{self, Adam};
use soccerlab_core::learn::feudal as lf;
use soccerlab_core::learn::ppo;
use soccerlab_core::policy::dist::Heads;
use soccerlab_core::rating::league::Choice;
use soccerlab_core::train::pen::feudal as tpf;
use soccerlab_core::train::pen::{self as tp, Arena, Opponent, Part, Tally};

/// Kind tag of a worker's state frame ([`WorkerState::encode`]).
pub const WORKER_KIND: [u8; 4] = *b"PNWK";

/// One logical worker's copies between two updates.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct WorkerState {
    /// The worker's index (its copies are `worker * copies ..` of the run's batch).
    pub worker: u32,
    /// The update the copies are ready to play (updates done so far).
    pub update: u64,
    /// The copies, in copy order.
    pub arenas: Vec<Arena>,
    /// A feudal learner's goal windows of the copies, in copy order (empty for an MLP run).
    pub memory: Vec<tpf::Memory>,
}

impl WorkerState {
    /// The checksummed frame a host moves between processes.
    pub fn encode(&self) -> Result<Vec<u8>> {
        checkpoint::encode(WORKER_KIND, self)
    }

    /// Reads a frame written by [`WorkerState::encode`].
    pub fn decode(bytes: &[u8]) -> Result<WorkerState> {
        checkpoint::decode(bytes, WORKER_KIND, "the worker state")
    }

    /// Worker `worker`'s copies as they stand in a run's state.
    pub fn of_run(state: &RunState, worker: u32) -> Result<WorkerState> {
        let per = state.config.copies as usize;
        if worker >= state.config.workers {
            bail!(
                "worker {worker} does not exist: the run has {} workers (0 to {})",
                state.config.workers,
                state.config.workers - 1
            );
        }
        let w = worker as usize;
        let memory = if state.memory.is_empty() {
            Vec::new()
        } else {
            state.memory[w * per..(w + 1) * per].to_vec()
        };
        Ok(WorkerState {
            worker,
            update: state.updates,
            arenas: state.copies[w * per..(w + 1) * per].to_vec(),
            memory,
        })
    }
}

/// What the split driver supports: PPO, with the MLP or the feudal policy.
fn check_supported(config: &RunConfig) -> Result<Resolved> {
    let r = config.resolve()?;
    if config.algo != Algo::Ppo {
        bail!(
            "the distributed driver runs PPO only (this run's algorithm is {}: it plays one game and then updates, so every game needs the previous update's weights and there is no batch of parallel rollouts to distribute; run it with `soccerlab pen train`)",
            config.algo.name()
        );
    }
    Ok(r)
}

fn settings(config: &RunConfig, r: &Resolved) -> tp::Settings {
    tp::Settings {
        shape: r.shape,
        ppo: r.ppo,
        gae: r.gae,
        reward_scale: config.reward_scale,
        copies: config.copies as usize,
    }
}

/// A feudal run's settings, as [`train::drive`] builds them (`None` for an MLP run).
fn feudal_settings(config: &RunConfig, r: &Resolved) -> Option<tpf::Settings> {
    r.feudal.map(|(shape, ppo)| tpf::Settings {
        shape,
        ppo,
        gae: r.gae,
        reward_scale: config.reward_scale,
        copies: config.copies as usize,
    })
}

/// Whether `memory` holds the goal windows of `copies` copies of `r`'s network (none for
/// an MLP run).
fn memory_fits(r: &Resolved, memory: &[tpf::Memory], copies: usize) -> bool {
    match &r.feudal {
        None => memory.is_empty(),
        Some((fs, _)) => memory.len() == copies && memory.iter().all(|m| m.fits(fs)),
    }
}

/// A feudal worker's buffers besides the MLP rollout's ([`tpf::Extra`] as vectors, the
/// same names); every one is empty for an MLP run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Extra {
    /// The goal the worker acted on, `samples × G` (`G` the goal dimension).
    pub goals: Vec<f32>,
    /// The manager's raw slices, `samples × G`.
    pub slices: Vec<f32>,
    /// Their log-densities.
    pub slice_logp: Vec<f32>,
    /// The manager's value at each observation.
    pub manager_values: Vec<f32>,
    /// The manager's value of the final observation at truncated steps (0 elsewhere).
    pub manager_final_values: Vec<f32>,
    /// The manager's value after each copy's last step (`copies` values).
    pub manager_last_values: Vec<f32>,
    /// The worker's intrinsic reward of each step (unscaled).
    pub intrinsic: Vec<f32>,
    /// The manager's advantages.
    pub manager_advantages: Vec<f32>,
    /// The manager's return targets.
    pub manager_returns: Vec<f32>,
}

impl Extra {
    fn zeros(samples: usize, goal: usize, copies: usize) -> Extra {
        let n = || vec![0.0f32; samples];
        Extra {
            goals: vec![0.0; samples * goal],
            slices: vec![0.0; samples * goal],
            slice_logp: n(),
            manager_values: n(),
            manager_final_values: n(),
            manager_last_values: vec![0.0; copies],
            intrinsic: n(),
            manager_advantages: n(),
            manager_returns: n(),
        }
    }

    fn all(&self) -> [&Vec<f32>; 9] {
        [
            &self.goals,
            &self.slices,
            &self.slice_logp,
            &self.manager_values,
            &self.manager_final_values,
            &self.manager_last_values,
            &self.intrinsic,
            &self.manager_advantages,
            &self.manager_returns,
        ]
    }

    /// Whether it holds `samples` samples of goal dimension `goal` from `copies` copies, or
    /// (`goal` = `None`, an MLP run) nothing.
    fn fits(&self, samples: usize, goal: Option<usize>, copies: usize) -> bool {
        let Some(g) = goal else {
            return self.all().iter().all(|v| v.is_empty());
        };
        self.goals.len() == samples * g
            && self.slices.len() == samples * g
            && self.manager_last_values.len() == copies
            && [
                &self.slice_logp,
                &self.manager_values,
                &self.manager_final_values,
                &self.intrinsic,
                &self.manager_advantages,
                &self.manager_returns,
            ]
            .iter()
            .all(|v| v.len() == samples)
    }

    /// The workers' buffers one after the other, in worker order (the layout of one
    /// update's [`tpf::ExtraStorage`]).
    fn merge(parts: &[&Extra]) -> Extra {
        let cat = |f: fn(&Extra) -> &Vec<f32>| -> Vec<f32> {
            parts.iter().flat_map(|e| f(e).iter().copied()).collect()
        };
        Extra {
            goals: cat(|e| &e.goals),
            slices: cat(|e| &e.slices),
            slice_logp: cat(|e| &e.slice_logp),
            manager_values: cat(|e| &e.manager_values),
            manager_final_values: cat(|e| &e.manager_final_values),
            manager_last_values: cat(|e| &e.manager_last_values),
            intrinsic: cat(|e| &e.intrinsic),
            manager_advantages: cat(|e| &e.manager_advantages),
            manager_returns: cat(|e| &e.manager_returns),
        }
    }

    fn part(&mut self) -> tpf::Extra<'_> {
        tpf::Extra {
            goals: &mut self.goals,
            slices: &mut self.slices,
            slice_logp: &mut self.slice_logp,
            manager_values: &mut self.manager_values,
            manager_final_values: &mut self.manager_final_values,
            manager_last_values: &mut self.manager_last_values,
            intrinsic: &mut self.intrinsic,
            manager_advantages: &mut self.manager_advantages,
            manager_returns: &mut self.manager_returns,
        }
    }

    fn storage(&mut self) -> tpf::ExtraStorage<'_> {
        tpf::ExtraStorage {
            goals: &mut self.goals,
            slices: &mut self.slices,
            slice_logp: &mut self.slice_logp,
            manager_values: &mut self.manager_values,
            manager_final_values: &mut self.manager_final_values,
            manager_last_values: &mut self.manager_last_values,
            intrinsic: &mut self.intrinsic,
            manager_advantages: &mut self.manager_advantages,
            manager_returns: &mut self.manager_returns,
        }
    }
}

/// One logical worker's rollout of one update, as the learner merges it.
#[derive(Clone, Debug)]
pub struct Rollout {
    /// The worker.
    pub worker: u32,
    /// The update it was collected for.
    pub update: u64,
    /// The learner's observations, `samples × OBS`, time-major (`t * copies + c`).
    pub obs: Vec<f32>,
    /// Its actions, `samples × HEADS` (0 or 1 per head).
    pub actions: Vec<u32>,
    /// Their log-probabilities.
    pub logp: Vec<f32>,
    /// The value output at each observation.
    pub values: Vec<f32>,
    /// The learner's rewards, scaled by the run's reward scale.
    pub rewards: Vec<f32>,
    /// 1 where the step ended the game in a terminal state.
    pub terminated: Vec<u8>,
    /// 1 where the step cut the game at the time limit.
    pub truncated: Vec<u8>,
    /// The value of the final observation at truncated steps (0 elsewhere).
    pub final_values: Vec<f32>,
    /// The value after each copy's last step (`copies` values).
    pub last_values: Vec<f32>,
    /// GAE advantages.
    pub advantages: Vec<f32>,
    /// Value targets.
    pub returns: Vec<f32>,
    /// The feudal policy's buffers (all empty for an MLP run).
    pub feudal: Extra,
    /// The games that finished, from the learner's side.
    pub tally: Tally,
    /// The worker's copies after the rollout (ready for the next update).
    pub next: WorkerState,
}

/// One logical worker of a run, apart from its learner.
#[derive(Debug)]
pub struct Worker {
    settings: tp::Settings,
    /// A feudal run's settings (the learner's network is then the feudal one).
    feudal: Option<tpf::Settings>,
    params: usize,
    horizon: usize,
    state: WorkerState,
    scratch: Vec<f32>,
}

impl Worker {
    /// Worker `worker` of a fresh run of `config`: its copies exactly as
    /// [`RunState::new`] roots them.
    pub fn new(config: &RunConfig, worker: u32) -> Result<Worker> {
        let r = check_supported(config)?;
        if worker >= config.workers {
            bail!(
                "worker {worker} does not exist: the run has {} workers (0 to {})",
                config.workers,
                config.workers - 1
            );
        }
        let arenas = train::worker_arenas(config, &r, worker)?;
        // Empty goal windows, as `RunState::new` starts every copy's.
        let memory = match &r.feudal {
            None => Vec::new(),
            Some((fs, _)) => vec![tpf::Memory::new(fs); config.copies as usize],
        };
        Worker::build(
            config,
            &r,
            WorkerState {
                worker,
                update: 0,
                arenas,
                memory,
            },
        )
    }

    /// A worker continuing from `state` (a lost worker rebuilt from the learner's copy,
    /// [`WorkerState::of_run`]), checked against the run's configuration.
    pub fn resume(config: &RunConfig, state: WorkerState) -> Result<Worker> {
        let r = check_supported(config)?;
        if state.worker >= config.workers {
            bail!(
                "the worker state is worker {}'s, but the run has {} workers",
                state.worker,
                config.workers
            );
        }
        if state.arenas.len() != config.copies as usize {
            bail!(
                "the worker state holds {} copies, the run's workers {}",
                state.arenas.len(),
                config.copies
            );
        }
        if state.arenas.iter().any(|a| !a.is_valid()) {
            bail!("the worker state holds an impossible (all-zero) random stream");
        }
        if !memory_fits(&r, &state.memory, config.copies as usize) {
            bail!(
                "the worker state's goal windows do not fit the run's network ({}) and {} copies",
                r.network_name(),
                config.copies
            );
        }
        Worker::build(config, &r, state)
    }

    fn build(config: &RunConfig, r: &Resolved, state: WorkerState) -> Result<Worker> {
        let per = config.copies as usize;
        let scratch = match &r.feudal {
            None => tp::scratch_len(&r.shape, per),
            Some((fs, _)) => tpf::scratch_len(fs, per),
        };
        Ok(Worker {
            settings: settings(config, r),
            feudal: feudal_settings(config, r),
            params: r.param_count(),
            horizon: config.horizon as usize,
            scratch: vec![0.0; scratch],
            state,
        })
    }

    /// The worker's copies as they stand.
    pub fn state(&self) -> &WorkerState {
        &self.state
    }

    /// Collects the rollout of update `update` (the learner's count of updates done, which
    /// must be the worker's: a worker cannot skip or repeat an update) with the learner's
    /// frozen `params` against `opponent` (`None`: the run's baseline bot; else a network of
    /// the learner's shape: a league snapshot or, for self-play, `params` again). On error
    /// the worker's copies are as they were before the call.
    pub fn collect(
        &mut self,
        update: u64,
        params: &[f32],
        opponent: Option<&[f32]>,
    ) -> Result<Rollout> {
        if update != self.state.update {
            bail!(
                "worker {} is ready for update {}, not update {update}",
                self.state.worker,
                self.state.update
            );
        }
        for (what, p) in [
            ("the learner's", Some(params)),
            ("the opponent's", opponent),
        ] {
            if let Some(p) = p
                && p.len() != self.params
            {
                bail!(
                    "{what} parameters hold {} values, the run's network {}",
                    p.len(),
                    self.params
                );
            }
        }
        let per = self.settings.copies;
        let n = per * self.horizon;
        let mut arenas = self.state.arenas.clone();
        let mut memory = self.state.memory.clone();
        let mut feudal = match &self.feudal {
            None => Extra::default(),
            Some(fs) => Extra::zeros(n, fs.shape.goal as usize, per),
        };
        let mut obs = vec![0.0f32; n * tp::OBS];
        let mut actions = vec![0u32; n * tp::HEADS];
        let (mut logp, mut values, mut rewards) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut terminated, mut truncated) = (vec![0u8; n], vec![0u8; n]);
        let (mut final_values, mut last_values) = (vec![0.0; n], vec![0.0; per]);
        let (mut advantages, mut returns) = (vec![0.0; n], vec![0.0; n]);
        let mut tally = Tally::default();
        {
            let mut part = Part {
                rollout: tp::Rollout {
                    obs: &mut obs,
                    actions: &mut actions,
                    logp: &mut logp,
                    values: &mut values,
                    rewards: &mut rewards,
                    terminated: &mut terminated,
                    truncated: &mut truncated,
                    final_values: &mut final_values,
                    last_values: &mut last_values,
                },
                advantages: &mut advantages,
                returns: &mut returns,
                scratch: &mut self.scratch,
            };
            // A network opponent is of the learner's kind (league snapshots, self-play).
            match &self.feudal {
                None => tp::collect_part(
                    &self.settings,
                    self.state.worker,
                    params,
                    opponent.map_or(Opponent::Bot, Opponent::Net),
                    &mut arenas,
                    &mut part,
                    &mut tally,
                ),
                Some(fs) => tpf::collect_part(
                    fs,
                    self.state.worker,
                    params,
                    opponent.map_or(Opponent::Bot, Opponent::Feudal),
                    &mut arenas,
                    &mut memory,
                    &mut part,
                    &mut feudal.part(),
                    &mut tally,
                ),
            }
            .map_err(|e| anyhow!("{e}"))?;
        }
        self.state.arenas = arenas;
        self.state.memory = memory;
        self.state.update += 1;
        Ok(Rollout {
            worker: self.state.worker,
            update,
            obs,
            actions,
            logp,
            values,
            rewards,
            terminated,
            truncated,
            final_values,
            last_values,
            advantages,
            returns,
            feudal,
            tally,
            next: self.state.clone(),
        })
    }
}

/// The opponents of one update, drawn by [`begin_update`]: what each worker plays.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The update (the run's updates done when it was drawn).
    pub update: u64,
    /// Each worker's opponent, in worker order.
    pub choices: Vec<Choice>,
    /// Whether the league is the run's own ([`begin_update`]): `finish_update` then records
    /// the games and takes the snapshot. A plan of [`begin_update_with`] leaves both to
    /// the process holding the league ([`super::league`]).
    pub league_here: bool,
}

impl Plan {
    /// Worker `worker`'s opponent network: `None` for the baseline bot, a league snapshot,
    /// or the learner's own parameters (self-play).
    pub fn opponent<'a>(&self, state: &'a RunState, worker: u32) -> Option<&'a [f32]> {
        match self.choices.get(worker as usize)? {
            Choice::Empty => None,
            Choice::SelfPlay => Some(&state.params),
            Choice::Slot(k) => state.pool.snapshots.get(*k).map(|s| s.as_slice()),
        }
    }
}

/// Starts the next update of `state`: draws every worker's opponent in worker order from
/// the league's stream, exactly as [`train::drive`] does. Refused when the run is complete
/// or is not one this driver runs (PPO with the MLP or the feudal policy).
pub fn begin_update(state: &mut RunState) -> Result<Plan> {
    let r = state.validate()?;
    check_supported(&state.config)?;
    if state.done() {
        bail!(
            "the run is complete ({} of {} steps); nothing to update",
            state.steps,
            state.config.steps
        );
    }
    Ok(Plan {
        update: state.updates,
        choices: train::plan_opponents(state, &r),
        league_here: true,
    })
}

/// Starts the next update of `state` with opponents drawn elsewhere: by the league taken
/// out of the run ([`super::league::LeagueState::take`]), which also records the games
/// and takes the snapshots after [`finish_update`] (`LeagueMut::finish_update`). Refused
/// when the run is complete, is not one this driver runs, or `choices` is not one
/// opponent per worker within the pool's capacity.
pub fn begin_update_with(state: &RunState, choices: Vec<Choice>) -> Result<Plan> {
    state.validate()?;
    check_supported(&state.config)?;
    if state.done() {
        bail!(
            "the run is complete ({} of {} steps); nothing to update",
            state.steps,
            state.config.steps
        );
    }
    if choices.len() != state.config.workers as usize {
        bail!(
            "{} opponents for a run of {} workers (one per worker, in worker order)",
            choices.len(),
            state.config.workers
        );
    }
    if let Some(k) = choices.iter().find_map(|c| match *c {
        Choice::Slot(k) if k >= state.config.pool as usize => Some(k),
        _ => None,
    }) {
        bail!(
            "an opponent in slot {k}, but the run's pool holds at most {}",
            state.config.pool
        );
    }
    Ok(Plan {
        update: state.updates,
        choices,
        league_here: false,
    })
}

/// Ends the update `plan` began: merges the workers' `rollouts` (one per worker, in worker
/// order, each collected for this update) into one buffer, runs the learner on `threads`
/// threads (the result does not depend on them), and moves the run on as
/// [`train::drive`] does (metrics row, league records and snapshots, the evaluation when
/// due; `obs` sees the update and the checkpoints). Every check happens before the state
/// changes; a learner that diverges leaves the parameters as they were.
pub fn finish_update(
    state: &mut RunState,
    plan: &Plan,
    rollouts: &[Rollout],
    threads: usize,
    obs: &mut dyn Observer,
) -> Result<()> {
    let r = state.validate()?;
    check_supported(&state.config)?;
    let cfg = state.config.clone();
    if plan.update != state.updates || plan.choices.len() != cfg.workers as usize {
        bail!(
            "the plan is for update {} with {} workers; the run is at update {} with {}",
            plan.update,
            plan.choices.len(),
            state.updates,
            cfg.workers
        );
    }
    if rollouts.len() != cfg.workers as usize {
        bail!(
            "expected {} rollouts (one per worker, in worker order), got {}",
            cfg.workers,
            rollouts.len()
        );
    }
    let per = cfg.copies as usize;
    let spw = per * cfg.horizon as usize;
    let goal = r.feudal.as_ref().map(|(fs, _)| fs.goal as usize);
    for (w, ro) in rollouts.iter().enumerate() {
        if ro.worker as usize != w {
            bail!(
                "rollout {w} is worker {}'s: rollouts are merged in worker order",
                ro.worker
            );
        }
        if ro.update != state.updates || ro.next.update != state.updates + 1 {
            bail!(
                "worker {w}'s rollout is for update {}, the run is at update {}",
                ro.update,
                state.updates
            );
        }
        let fits = ro.obs.len() == spw * tp::OBS
            && ro.actions.len() == spw * tp::HEADS
            && [
                ro.logp.len(),
                ro.values.len(),
                ro.rewards.len(),
                ro.terminated.len(),
                ro.truncated.len(),
                ro.final_values.len(),
                ro.advantages.len(),
                ro.returns.len(),
            ]
            .iter()
            .all(|&l| l == spw)
            && ro.last_values.len() == per
            && ro.next.worker as usize == w
            && ro.next.arenas.len() == per
            && ro.feudal.fits(spw, goal, per);
        if !fits {
            bail!(
                "worker {w}'s rollout does not fit the run ({per} copies × {} steps = {spw} samples)",
                cfg.horizon
            );
        }
        if ro.next.arenas.iter().any(|a| !a.is_valid()) {
            bail!("worker {w}'s copies hold an impossible (all-zero) random stream");
        }
        if !memory_fits(&r, &ro.next.memory, per) {
            bail!("worker {w}'s goal windows do not fit the run's network and copies");
        }
    }
    // The merged rollout: worker after worker, as `tp::split_parts` lays out one buffer.
    let concat_f32 = |f: fn(&Rollout) -> &Vec<f32>| -> Vec<f32> {
        rollouts
            .iter()
            .flat_map(|ro| f(ro).iter().copied())
            .collect()
    };
    let mut m_obs = concat_f32(|r| &r.obs);
    let mut m_actions: Vec<u32> = rollouts
        .iter()
        .flat_map(|r| r.actions.iter().copied())
        .collect();
    let mut m_logp = concat_f32(|r| &r.logp);
    let mut m_values = concat_f32(|r| &r.values);
    let mut m_rewards = concat_f32(|r| &r.rewards);
    let mut m_final = concat_f32(|r| &r.final_values);
    let mut m_last = concat_f32(|r| &r.last_values);
    let mut m_adv = concat_f32(|r| &r.advantages);
    let mut m_ret = concat_f32(|r| &r.returns);
    let mut m_term: Vec<u8> = rollouts
        .iter()
        .flat_map(|r| r.terminated.iter().copied())
        .collect();
    let mut m_trunc: Vec<u8> = rollouts
        .iter()
        .flat_map(|r| r.truncated.iter().copied())
        .collect();
    let parts: Vec<&Extra> = rollouts.iter().map(|r| &r.feudal).collect();
    let mut m_feudal = Extra::merge(&parts);
    let n = m_logp.len();
    let mut indices = vec![0u32; n];
    let mut no_scratch: Vec<f32> = Vec::new();
    let mut storage = tp::Storage {
        obs: &mut m_obs,
        actions: &mut m_actions,
        logp: &mut m_logp,
        values: &mut m_values,
        rewards: &mut m_rewards,
        terminated: &mut m_term,
        truncated: &mut m_trunc,
        final_values: &mut m_final,
        last_values: &mut m_last,
        advantages: &mut m_adv,
        returns: &mut m_ret,
        scratch: &mut no_scratch,
        indices: &mut indices,
    };
    // The learner works on copies, so that a diverged update leaves the state as it was.
    let mut params = state.params.clone();
    let mut shuffle = state.shuffle.clone();
    let (mut m, mut v) = (state.adam_m.clone(), state.adam_v.clone());
    let mut work = train::learner_workspace(&cfg, &r);
    let progress = (state.steps as f64 / cfg.steps as f64) as f32;
    let (row, adam_state) = {
        let adam = Adam::resume(adam::Config::TORCH, state.adam, &mut m, &mut v)
            .map_err(|e| anyhow!("{e}"))?;
        match &r.feudal {
            None => {
                let mut learner = ppo::Learner::new(r.ppo, r.shape, Heads::PEN, adam, &mut work)
                    .map_err(|e| anyhow!("{e}"))?;
                let mut runner = Threads::new(threads);
                let s = tp::learn(
                    &mut learner,
                    &mut params,
                    &mut shuffle,
                    &mut storage,
                    progress,
                    &mut runner,
                )
                .map_err(|e| train::Diverged {
                    update: state.updates + 1,
                    reason: e.to_string(),
                })?;
                let row = Row::of_ppo(&s);
                (row, learner.adam().state())
            }
            Some((fs, fcfg)) => {
                let mut learner =
                    lf::Learner::new(*fcfg, *fs, adam, &mut work).map_err(|e| anyhow!("{e}"))?;
                let s = tpf::learn(
                    &mut learner,
                    &mut params,
                    &mut shuffle,
                    &mut storage,
                    &mut m_feudal.storage(),
                    progress,
                )
                .map_err(|e| train::Diverged {
                    update: state.updates + 1,
                    reason: e.to_string(),
                })?;
                let row = Row::of_feudal(&s);
                (row, learner.adam().state())
            }
        }
    };
    let tallies: Vec<Tally> = rollouts.iter().map(|r| r.tally).collect();
    let learned = Learned {
        params,
        shuffle,
        adam_m: m,
        adam_v: v,
        adam: adam_state,
        row,
    };
    // The copies move on only with an update that stands.
    let copies_before = std::mem::take(&mut state.copies);
    state.copies = rollouts
        .iter()
        .flat_map(|r| r.next.arenas.iter().cloned())
        .collect();
    let memory_before = std::mem::take(&mut state.memory);
    state.memory = rollouts
        .iter()
        .flat_map(|r| r.next.memory.iter().copied())
        .collect();
    let result = train::finish_update(
        state,
        &r,
        &plan.choices,
        learned,
        &tallies,
        threads,
        plan.league_here,
        obs,
    );
    if result.is_err() && state.updates == plan.update {
        state.copies = copies_before;
        state.memory = memory_before;
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pen::train::{FeudalConfig, LeagueKind, PolicyKind, Silent};

    fn tiny(league: LeagueKind) -> RunConfig {
        RunConfig {
            hidden: vec![16, 16],
            workers: 3,
            copies: 2,
            horizon: 24,
            epochs: 2,
            minibatch: 48,
            steps: 4 * 144,
            league,
            pool: 3,
            snapshot_every: 144,
            max_ticks: 40,
            eval_games: 2,
            eval_every: 2,
            reward_scale: 0.01,
            seed: 5,
            ..RunConfig::default()
        }
    }

    /// [`tiny`] with the feudal network (small: goals of 4, hidden 16, horizon 5).
    fn tiny_feudal(league: LeagueKind) -> RunConfig {
        RunConfig {
            policy: PolicyKind::Feudal,
            feudal: FeudalConfig {
                hidden: 16,
                goal: 4,
                horizon: 5,
                ..FeudalConfig::default()
            },
            hidden: RunConfig::default().hidden,
            train_jitter: 1.0,
            max_ticks: 60,
            ..tiny(league)
        }
    }

    /// The split driver, with every worker rebuilt from its encoded state before every
    /// update (what a restarted remote worker does).
    fn split(config: &RunConfig, restart_every_update: bool) -> RunState {
        let mut state = RunState::new(config).unwrap();
        let mut workers: Vec<Worker> = (0..config.workers)
            .map(|w| Worker::new(config, w).unwrap())
            .collect();
        while !state.done() {
            let plan = begin_update(&mut state).unwrap();
            let mut rollouts = Vec::new();
            for (w, worker) in workers.iter_mut().enumerate() {
                if restart_every_update {
                    let bytes = WorkerState::of_run(&state, w as u32)
                        .unwrap()
                        .encode()
                        .unwrap();
                    *worker = Worker::resume(config, WorkerState::decode(&bytes).unwrap()).unwrap();
                }
                let opp = plan.opponent(&state, w as u32);
                rollouts.push(worker.collect(state.updates, &state.params, opp).unwrap());
            }
            finish_update(&mut state, &plan, &rollouts, 1, &mut Silent).unwrap();
        }
        state
    }

    fn bits(s: &RunState) -> Vec<u32> {
        s.params
            .iter()
            .chain(&s.adam_m)
            .chain(&s.adam_v)
            .map(|x| x.to_bits())
            .collect()
    }

    #[test]
    fn split_workers_give_the_single_process_run_bit_for_bit() {
        let mlp = [LeagueKind::None, LeagueKind::Recent, LeagueKind::Pfsp].map(tiny);
        let feudal = [LeagueKind::None, LeagueKind::Recent].map(tiny_feudal);
        for config in mlp.into_iter().chain(feudal) {
            let league = (config.policy, config.league);
            let mut whole = RunState::new(&config).unwrap();
            train::drive(&mut whole, 2, None, &mut Silent).unwrap();
            if config.policy == PolicyKind::Feudal {
                // The feudal learner ran (its manager's columns are filled)...
                assert!(whole.rows.iter().all(|r| r.manager_entropy != 0.0));
                assert!(whole.rows.iter().any(|r| r.intrinsic != 0.0));
            }
            if config.league != LeagueKind::None {
                // ...and the league was played, by feudal snapshots for a feudal learner.
                let vs: u32 = whole
                    .rows
                    .iter()
                    .map(|r| r.opponents[0] + r.opponents[1])
                    .sum();
                assert!(vs > 0, "{league:?}: {:?}", whole.rows);
            }
            for restart in [false, true] {
                let parts = split(&config, restart);
                assert_eq!(parts.updates, 4);
                assert_eq!(bits(&parts), bits(&whole), "{league:?}, restarts {restart}");
                assert_eq!(parts.rows, whole.rows, "{league:?}");
                assert_eq!(parts.evals.len(), whole.evals.len());
                assert_eq!(parts.pool, whole.pool, "{league:?}");
                assert_eq!(parts.memory, whole.memory, "{league:?}");
                assert_eq!(
                    checkpoint::encode(train::KIND, &parts).unwrap(),
                    checkpoint::encode(train::KIND, &whole).unwrap(),
                    "the whole run state, checkpoint bytes"
                );
            }
        }
    }

    /// The split driver with the league out of the run, as a league actor holds it:
    /// opponents drawn, games recorded and snapshots taken by the league, apart.
    fn split_with_league_apart(config: &RunConfig) -> RunState {
        use crate::pen::league::LeagueState;
        let mut state = RunState::new(config).unwrap();
        let mut league =
            LeagueState::decode(&LeagueState::take(&mut state).unwrap().encode().unwrap()).unwrap();
        let r = league.check(config).unwrap();
        let mut workers: Vec<Worker> = (0..config.workers)
            .map(|w| Worker::new(config, w).unwrap())
            .collect();
        while !state.done() {
            let choices = league.as_mut().plan(config, &r);
            let plan = begin_update_with(&state, choices.clone()).unwrap();
            let rollouts: Vec<Rollout> = workers
                .iter_mut()
                .zip(&choices)
                .map(|(w, &c)| {
                    let opp = league.opponent(c, &state.params);
                    w.collect(state.updates, &state.params, opp).unwrap()
                })
                .collect();
            finish_update(&mut state, &plan, &rollouts, 1, &mut Silent).unwrap();
            let tallies: Vec<Tally> = rollouts.iter().map(|r| r.tally).collect();
            league
                .as_mut()
                .finish_update(config, &r, &choices, &tallies, state.steps, &state.params)
                .unwrap();
        }
        league.put(&mut state).unwrap();
        state
    }

    #[test]
    fn a_league_held_apart_gives_the_single_process_run_bit_for_bit() {
        for league in [LeagueKind::Recent, LeagueKind::Pfsp] {
            let config = tiny(league);
            let mut whole = RunState::new(&config).unwrap();
            train::drive(&mut whole, 1, None, &mut Silent).unwrap();
            let apart = split_with_league_apart(&config);
            assert!(apart.pool.len > 0, "{league:?}: snapshots were taken");
            assert_eq!(
                checkpoint::encode(train::KIND, &apart).unwrap(),
                checkpoint::encode(train::KIND, &whole).unwrap(),
                "{league:?}: the whole run state, checkpoint bytes"
            );
        }
        let state = RunState::new(&tiny(LeagueKind::Recent)).unwrap();
        let e = begin_update_with(&state, vec![Choice::Empty; 2]).unwrap_err();
        assert!(e.to_string().contains("2 opponents"), "{e}");
        let e = begin_update_with(&state, vec![Choice::Slot(3); 3]).unwrap_err();
        assert!(e.to_string().contains("slot 3"), "{e}");
    }

    #[test]
    fn out_of_order_or_stale_rollouts_are_refused_and_change_nothing() {
        let config = tiny(LeagueKind::None);
        let mut state = RunState::new(&config).unwrap();
        let plan = begin_update(&mut state).unwrap();
        let mut w0 = Worker::new(&config, 0).unwrap();
        let mut w1 = Worker::new(&config, 1).unwrap();
        let mut w2 = Worker::new(&config, 2).unwrap();
        let r0 = w0.collect(0, &state.params, None).unwrap();
        let r1 = w1.collect(0, &state.params, None).unwrap();
        let r2 = w2.collect(0, &state.params, None).unwrap();
        let before = bits(&state);
        let e = finish_update(
            &mut state,
            &plan,
            &[r1.clone(), r0.clone(), r2.clone()],
            1,
            &mut Silent,
        )
        .unwrap_err();
        assert!(e.to_string().contains("worker order"), "{e}");
        let e = finish_update(&mut state, &plan, &[r0.clone(), r1.clone()], 1, &mut Silent)
            .unwrap_err();
        assert!(e.to_string().contains("expected 3 rollouts"), "{e}");
        assert_eq!(bits(&state), before);
        assert_eq!(state.updates, 0);
        let e = w0.collect(0, &state.params, None).unwrap_err();
        assert!(e.to_string().contains("ready for update 1"), "{e}");
        let e = w0.collect(1, &state.params[1..], None).unwrap_err();
        assert!(e.to_string().contains("parameters hold"), "{e}");
        assert!(
            Worker::new(&config, 3)
                .unwrap_err()
                .to_string()
                .contains("does not exist")
        );
        finish_update(&mut state, &plan, &[r0, r1, r2], 1, &mut Silent).unwrap();
        assert_eq!(state.updates, 1);
        let reinforce = RunConfig {
            algo: Algo::Reinforce,
            ..tiny(LeagueKind::None)
        };
        let e = Worker::new(&reinforce, 0).unwrap_err().to_string();
        assert!(
            e.contains("PPO only") && e.contains("previous update's weights"),
            "{e}"
        );
    }

    #[test]
    fn feudal_rollouts_carry_their_buffers_and_goal_windows_and_bad_ones_are_refused() {
        let config = tiny_feudal(LeagueKind::None);
        let mut state = RunState::new(&config).unwrap();
        let plan = begin_update(&mut state).unwrap();
        let mut workers: Vec<Worker> = (0..3).map(|w| Worker::new(&config, w).unwrap()).collect();
        let rs: Vec<Rollout> = workers
            .iter_mut()
            .map(|w| w.collect(0, &state.params, None).unwrap())
            .collect();
        let n = 2 * 24;
        let f = &rs[1].feudal;
        assert_eq!((f.goals.len(), f.slices.len()), (n * 4, n * 4));
        assert_eq!(f.manager_last_values.len(), 2);
        assert!(f.intrinsic.iter().any(|x| *x != 0.0));
        assert_eq!(rs[1].next.memory.len(), 2);
        assert!(rs[1].next.memory.iter().any(|m| !m.learner.is_empty()));
        // The state round-trips through its frame with the goal windows.
        let back = WorkerState::decode(&rs[1].next.encode().unwrap()).unwrap();
        assert_eq!(back.memory, rs[1].next.memory);
        // An MLP run's worker states carry no goal windows, and a feudal run refuses them.
        let mlp = Worker::new(&tiny(LeagueKind::None), 0).unwrap();
        assert!(mlp.state().memory.is_empty());
        let e = Worker::resume(&config, mlp.state().clone())
            .unwrap_err()
            .to_string();
        assert!(e.contains("goal windows"), "{e}");
        let before = bits(&state);
        let mut short = rs[2].clone();
        short.feudal.slice_logp.pop();
        let e = finish_update(
            &mut state,
            &plan,
            &[rs[0].clone(), rs[1].clone(), short],
            1,
            &mut Silent,
        )
        .unwrap_err();
        assert!(e.to_string().contains("does not fit"), "{e}");
        let mut forgetful = rs[2].clone();
        forgetful.next.memory.clear();
        let e = finish_update(
            &mut state,
            &plan,
            &[rs[0].clone(), rs[1].clone(), forgetful],
            1,
            &mut Silent,
        )
        .unwrap_err();
        assert!(e.to_string().contains("goal windows"), "{e}");
        assert_eq!(bits(&state), before);
        finish_update(&mut state, &plan, &rs, 1, &mut Silent).unwrap();
        assert_eq!(state.updates, 1);
        assert!(state.rows[0].manager_entropy != 0.0);
        let memory: Vec<tpf::Memory> = rs.iter().flat_map(|r| r.next.memory.clone()).collect();
        assert_eq!(state.memory, memory);
    }
}
