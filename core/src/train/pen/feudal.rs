//! Rollouts and updates of the feudal manager/worker policy ([`crate::policy::feudal`],
//! reference/pen-football.md §13) on Pen Football: the MLP path of the parent module with
//! the feudal network in the learner's seat (and, for league snapshots or self-play, in the
//! opponent's).
//!
//! Everything the parent module says holds: the same [`Arena`]s (the same seed rule,
//! seats, streams and tallies), logical workers writing disjoint parts of one buffer laid
//! out worker after worker, jobs on a [`Runner`] whose thread count never changes a bit.
//! What the feudal policy adds is state: per copy a [`Memory`] with the learner's and the
//! feudal opponent's goal windows ([`Goals`]), reset whenever the copy starts an episode,
//! carried across rollouts (a checkpoint saves it with the arenas). A new opponent seated
//! mid-game inherits the seat's window, as an MLP opponent inherits the game.
//!
//! Per step, following [`crate::learn::feudal`]'s "Wiring a rollout": one batched
//! [`feudal::forward`] of the copies' observations; unless the copy's episode just started
//! (its window is empty) or the step is a rollout's first, the previous step's intrinsic
//! reward is `goals.intrinsic(s_t)`; [`feudal::act`] draws the slice and the actions from
//! the learner's seat stream; after the environment step, a game that ended gives its last
//! step's intrinsic reward (and both values of the final observation at a truncation) from
//! one [`feudal::forward_one`] of the final observation. After the last step the next
//! observations' forward gives the last intrinsic rewards and both last values.
//!
//! GAE runs twice per worker with the same flags: the manager's on the scaled extrinsic
//! reward `scale · r` with `V_M`, then the worker's on `scale · r + scale · r_I` with `V_W`
//! (the run's reward scale multiplies the worker's whole reward, so the reference's ratio of
//! extrinsic to intrinsic reward stands). [`update`] then takes one
//! [`learn::feudal::Learner::update`] over the merged rollout.
//!
//! As in the parent module, an update is two halves a host may run apart: [`collect_part`]
//! (one logical worker: its arenas, its memories, its part of the buffers) and [`learn`]
//! (the learner over the merged buffers); [`update`] runs exactly those.

use super::{
    Arena, HEADS, MAX_JOBS, OBS, Opponent, RolloutError, Storage, Tally, UpdateError, advantages,
    split_parts,
};
use crate::env::Env as _;
use crate::learn::feudal as lf;
use crate::learn::gae;
use crate::learn::par::Runner;
use crate::policy::feudal::{self, Goals, One, Outputs, Shape};
use crate::policy::net::Mode;

/// The goal state of one arena's two seats.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Memory {
    /// The learner's window.
    pub learner: Goals,
    /// A feudal opponent's window (unused against other opponents).
    pub opponent: Goals,
}

impl Memory {
    /// Empty windows for `shape` (an episode start).
    pub fn new(shape: &Shape) -> Memory {
        Memory {
            learner: Goals::new(shape),
            opponent: Goals::new(shape),
        }
    }

    /// Whether a loaded memory is consistent and of `shape`'s sizes.
    pub fn fits(&self, shape: &Shape) -> bool {
        [&self.learner, &self.opponent].iter().all(|g| {
            g.is_valid() && g.dim() == shape.goal as usize && g.horizon() == shape.horizon as usize
        })
    }

    fn reset(&mut self) {
        self.learner.reset();
        self.opponent.reset();
    }
}

/// What a feudal rollout stores besides the MLP rollout's samples (`n` samples, `G` the
/// goal dimension, `copies` copies).
#[derive(Debug)]
pub struct Extra<'a> {
    /// The goal the worker acted on, `n × G`.
    pub goals: &'a mut [f32],
    /// The manager's raw slices, `n × G`.
    pub slices: &'a mut [f32],
    /// Their log-densities.
    pub slice_logp: &'a mut [f32],
    /// The manager's value at each observation.
    pub manager_values: &'a mut [f32],
    /// The manager's value of the final observation at truncated steps (0 elsewhere).
    pub manager_final_values: &'a mut [f32],
    /// The manager's value after each copy's last step (`copies` values).
    pub manager_last_values: &'a mut [f32],
    /// The worker's intrinsic reward of each step (unscaled).
    pub intrinsic: &'a mut [f32],
    /// The manager's advantages.
    pub manager_advantages: &'a mut [f32],
    /// The manager's return targets.
    pub manager_returns: &'a mut [f32],
}

/// Scratch values [`collect`] needs for `copies` copies.
pub fn scratch_len(shape: &Shape, copies: usize) -> usize {
    2 * copies * OBS + 2 * shape.outputs_len(copies) + shape.workspace_len(copies)
}

fn net_err(e: feudal::Error) -> RolloutError {
    match e {
        feudal::Error::NonFinite => RolloutError::NonFinite,
        _ => RolloutError::Shape,
    }
}

/// Steps every copy `rollout.samples() / copies` times with the feudal learner `params`
/// (module docs), adding the games that finish to `tally`. `memory` holds one [`Memory`]
/// per copy; `rollout` and `extra` one worker's part.
#[allow(clippy::too_many_arguments)]
pub fn collect(
    shape: &Shape,
    params: &[f32],
    opponent: Opponent<'_>,
    copies: &mut [Arena],
    memory: &mut [Memory],
    rollout: &mut super::Rollout<'_>,
    extra: &mut Extra<'_>,
    scratch: &mut [f32],
    tally: &mut Tally,
) -> Result<(), RolloutError> {
    let e = copies.len();
    if shape.validate().is_err()
        || shape.obs as usize != OBS
        || params.len() != shape.param_count()
        || matches!(opponent, Opponent::Net(_))
    {
        return Err(RolloutError::Shape);
    }
    if let Opponent::Feudal(p) = opponent
        && p.len() != shape.param_count()
    {
        return Err(RolloutError::Shape);
    }
    let n = rollout.samples();
    let g = shape.goal as usize;
    if e == 0 || !n.is_multiple_of(e) || scratch.len() < scratch_len(shape, e) {
        return Err(RolloutError::Length);
    }
    let sizes_ok = rollout.obs.len() == n * OBS
        && rollout.actions.len() == n * HEADS
        && [
            rollout.values.len(),
            rollout.rewards.len(),
            rollout.final_values.len(),
            rollout.terminated.len(),
            rollout.truncated.len(),
            extra.slice_logp.len(),
            extra.manager_values.len(),
            extra.manager_final_values.len(),
            extra.intrinsic.len(),
            extra.manager_advantages.len(),
            extra.manager_returns.len(),
        ]
        .iter()
        .all(|&l| l == n)
        && extra.goals.len() == n * g
        && extra.slices.len() == n * g
        && rollout.last_values.len() == e
        && extra.manager_last_values.len() == e
        && memory.len() == e
        && memory.iter().all(|m| m.fits(shape));
    if !sizes_ok {
        return Err(RolloutError::Length);
    }
    let (obs, rest) = scratch.split_at_mut(e * OBS);
    let (opp_obs, rest) = rest.split_at_mut(e * OBS);
    let (out, rest) = rest.split_at_mut(shape.outputs_len(e));
    let (opp_out, rest) = rest.split_at_mut(shape.outputs_len(e));
    let work = &mut rest[..shape.workspace_len(e)];
    let log_std = feudal::log_std(shape, params).map_err(net_err)?;
    let opp_log_std = match opponent {
        Opponent::Feudal(p) => Some(feudal::log_std(shape, p).map_err(net_err)?),
        _ => None,
    };
    let horizon = n / e;
    let finite = |v: &[f32]| v.iter().all(|x| x.is_finite());
    for t in 0..horizon {
        for (c, copy) in copies.iter().enumerate() {
            let o = &mut obs[c * OBS..(c + 1) * OBS];
            // The agent index is 0 or 1 and the slice holds OBS values: cannot fail.
            let _ = copy.slot.env.observe(copy.learner(), o);
        }
        if !finite(obs) {
            return Err(RolloutError::NonFinite);
        }
        feudal::forward(shape, params, obs, e, work, out).map_err(net_err)?;
        if let Opponent::Feudal(p) = opponent {
            for (c, copy) in copies.iter().enumerate() {
                let o = &mut opp_obs[c * OBS..(c + 1) * OBS];
                let _ = copy.slot.env.observe(copy.opponent(), o);
            }
            if !finite(opp_obs) {
                return Err(RolloutError::NonFinite);
            }
            feudal::forward(shape, p, opp_obs, e, work, opp_out).map_err(net_err)?;
        }
        let view = Outputs::new(shape, e, out).map_err(net_err)?;
        let opp_view = Outputs::new(shape, e, opp_out).map_err(net_err)?;
        for (c, (copy, mem)) in copies.iter_mut().zip(memory.iter_mut()).enumerate() {
            let k = t * e + c;
            let row = view.row(c);
            if t > 0 && !mem.learner.is_empty() {
                extra.intrinsic[k - e] = mem.learner.intrinsic(row.s()).map_err(net_err)?;
            }
            let choice = feudal::act(
                log_std,
                row,
                &mut mem.learner,
                Mode::Sample,
                &mut copy.learner_rng,
            )
            .map_err(net_err)?;
            rollout.obs[k * OBS..(k + 1) * OBS].copy_from_slice(&obs[c * OBS..(c + 1) * OBS]);
            rollout.actions[k * HEADS..(k + 1) * HEADS].copy_from_slice(&choice.actions);
            rollout.logp[k] = choice.logp;
            rollout.values[k] = row.worker_value();
            extra.goals[k * g..(k + 1) * g].copy_from_slice(choice.goal());
            extra.slices[k * g..(k + 1) * g].copy_from_slice(choice.slice());
            extra.slice_logp[k] = choice.slice_logp;
            extra.manager_values[k] = row.manager_value();
            extra.intrinsic[k] = 0.0;
            let theirs = match (opponent, opp_log_std) {
                (Opponent::Feudal(_), Some(ls)) => feudal::act(
                    ls,
                    opp_view.row(c),
                    &mut mem.opponent,
                    Mode::Sample,
                    &mut copy.opponent_rng,
                )
                .map_err(net_err)?
                .action(),
                (Opponent::Bot, _) => copy.opponent_action(None)?,
                _ => return Err(RolloutError::Shape),
            };
            let mut fo = [0.0f32; OBS];
            let (r, status) = copy.advance(choice.actions, theirs, tally, &mut fo)?;
            rollout.rewards[k] = r;
            rollout.terminated[k] = status.terminated as u8;
            rollout.truncated[k] = status.truncated as u8;
            rollout.final_values[k] = 0.0;
            extra.manager_final_values[k] = 0.0;
            if status.done() {
                if !finite(&fo) {
                    return Err(RolloutError::NonFinite);
                }
                let mut one = One::new(shape);
                feudal::forward_one(shape, params, &fo, &mut one).map_err(net_err)?;
                let last = one.row();
                let values_ok = last.worker_value().is_finite() && last.manager_value().is_finite();
                if !(finite(last.s()) && values_ok) {
                    return Err(RolloutError::NonFinite);
                }
                extra.intrinsic[k] = mem.learner.intrinsic(last.s()).map_err(net_err)?;
                if status.truncated && !status.terminated {
                    rollout.final_values[k] = last.worker_value();
                    extra.manager_final_values[k] = last.manager_value();
                }
                mem.reset();
            }
        }
    }
    for (c, copy) in copies.iter().enumerate() {
        let o = &mut obs[c * OBS..(c + 1) * OBS];
        let _ = copy.slot.env.observe(copy.learner(), o);
    }
    if !finite(obs) {
        return Err(RolloutError::NonFinite);
    }
    feudal::forward(shape, params, obs, e, work, out).map_err(net_err)?;
    let view = Outputs::new(shape, e, out).map_err(net_err)?;
    for (c, mem) in memory.iter().enumerate() {
        let row = view.row(c);
        if !(finite(row.s()) && row.worker_value().is_finite() && row.manager_value().is_finite()) {
            return Err(RolloutError::NonFinite);
        }
        if !mem.learner.is_empty() {
            extra.intrinsic[n - e + c] = mem.learner.intrinsic(row.s()).map_err(net_err)?;
        }
        rollout.last_values[c] = row.worker_value();
        extra.manager_last_values[c] = row.manager_value();
    }
    Ok(())
}

/// Both GAE passes of a worker's collected rollout (module docs): scales the rewards in
/// place by `scale` (they then hold the worker's whole reward, `scale · (r + r_I)`), writes
/// the manager's advantages and returns into `extra` and the worker's into `advantages`
/// and `returns`.
pub fn advantages_both(
    cfg: &gae::Config,
    rollout: &mut super::Rollout<'_>,
    extra: &mut Extra<'_>,
    copies: usize,
    scale: f32,
    advantages_out: &mut [f32],
    returns_out: &mut [f32],
) -> Result<(), gae::Error> {
    if scale != 1.0 {
        for x in rollout.rewards.iter_mut() {
            *x *= scale;
        }
    }
    let m = gae::Rollout {
        n_envs: copies,
        rewards: rollout.rewards,
        values: extra.manager_values,
        terminated: rollout.terminated,
        truncated: rollout.truncated,
        final_values: extra.manager_final_values,
        last_values: extra.manager_last_values,
    };
    gae::compute(cfg, &m, extra.manager_advantages, extra.manager_returns)?;
    for (r, &i) in rollout.rewards.iter_mut().zip(extra.intrinsic.iter()) {
        *r += scale * i;
    }
    advantages(cfg, rollout, copies, advantages_out, returns_out)
}

/// The feudal buffers of one update, beside the MLP path's [`Storage`] (whose scratch must
/// hold [`scratch_len`] per worker): every slice of [`Extra`] for all the workers, laid out
/// worker after worker.
#[derive(Debug)]
pub struct ExtraStorage<'a> {
    /// The goals, `n × G`.
    pub goals: &'a mut [f32],
    /// The slices, `n × G`.
    pub slices: &'a mut [f32],
    /// Their log-densities.
    pub slice_logp: &'a mut [f32],
    /// The manager's values.
    pub manager_values: &'a mut [f32],
    /// The manager's values of final observations at truncated steps.
    pub manager_final_values: &'a mut [f32],
    /// The manager's values after each copy's last step (`workers × copies`).
    pub manager_last_values: &'a mut [f32],
    /// The intrinsic rewards.
    pub intrinsic: &'a mut [f32],
    /// The manager's advantages.
    pub manager_advantages: &'a mut [f32],
    /// The manager's return targets.
    pub manager_returns: &'a mut [f32],
}

/// The settings of one feudal update.
#[derive(Clone, Copy, Debug)]
pub struct Settings {
    /// The network.
    pub shape: Shape,
    /// Feudal PPO.
    pub ppo: lf::Config,
    /// GAE (both levels).
    pub gae: gae::Config,
    /// Rewards are multiplied by this before GAE (the worker's intrinsic part too).
    pub reward_scale: f32,
    /// Copies per worker.
    pub copies: usize,
}

/// What a feudal update did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// The learner's statistics.
    pub learner: lf::Stats,
    /// Mean intrinsic reward (unscaled) over the rollout's samples, summed in sample order.
    pub intrinsic: f32,
}

/// One worker's job in [`update`].
struct Job<'a> {
    worker: u32,
    arenas: &'a mut [Arena],
    memory: &'a mut [Memory],
    part: super::Part<'a>,
    extra: Extra<'a>,
    opponent: Opponent<'a>,
    tally: Tally,
    error: Option<UpdateError>,
}

/// The rollout half of a feudal update for **one** logical worker: its copies (`arenas`,
/// with their goal windows `memory`) step `horizon` times against `opponent` with the
/// learner's frozen `params` ([`collect`]), then both GAE passes fill the part's and
/// `extra`'s advantages and returns ([`advantages_both`]). [`update`] runs exactly this for
/// every worker, so a host that runs the workers elsewhere and hands their parts to
/// [`learn`] in worker order gets the same bits as [`update`]. `worker` only names the
/// worker in errors. The part's scratch must hold [`scratch_len`] values.
#[allow(clippy::too_many_arguments)]
pub fn collect_part(
    settings: &Settings,
    worker: u32,
    params: &[f32],
    opponent: Opponent<'_>,
    arenas: &mut [Arena],
    memory: &mut [Memory],
    part: &mut super::Part<'_>,
    extra: &mut Extra<'_>,
    tally: &mut Tally,
) -> Result<(), UpdateError> {
    collect(
        &settings.shape,
        params,
        opponent,
        arenas,
        memory,
        &mut part.rollout,
        extra,
        part.scratch,
        tally,
    )
    .map_err(|e| UpdateError::Rollout(worker, e))?;
    advantages_both(
        &settings.gae,
        &mut part.rollout,
        extra,
        arenas.len(),
        settings.reward_scale,
        part.advantages,
        part.returns,
    )
    .map_err(|e| UpdateError::Gae(worker, e))
}

/// Whether `extra` holds the feudal buffers of `n` samples of goal dimension `g` (its
/// manager's last values not counted: the learner does not read them).
fn extra_fits(extra: &ExtraStorage<'_>, n: usize, g: usize) -> bool {
    extra.goals.len() == n * g
        && extra.slices.len() == n * g
        && [
            extra.slice_logp.len(),
            extra.manager_values.len(),
            extra.manager_final_values.len(),
            extra.intrinsic.len(),
            extra.manager_advantages.len(),
            extra.manager_returns.len(),
        ]
        .iter()
        .all(|&l| l == n)
}

/// The learner half of a feudal update: one [`lf::Learner::update`] of `params` over the
/// merged rollout in `storage` and `extra` (the workers' parts, worker after worker, as
/// [`collect_part`] left them; rewards, flags, final and last values and scratch are not
/// read), and the mean intrinsic reward summed in sample order. [`update`] ends with exactly
/// this call.
pub fn learn(
    learner: &mut lf::Learner<'_>,
    params: &mut [f32],
    shuffle: &mut crate::rng::Rng,
    storage: &mut Storage<'_>,
    extra: &mut ExtraStorage<'_>,
    progress: f32,
) -> Result<Stats, UpdateError> {
    let n = storage.logp.len();
    if !extra_fits(extra, n, learner.shape().goal as usize) {
        return Err(UpdateError::Length);
    }
    let mut sum = 0.0f32;
    for &x in extra.intrinsic.iter() {
        sum += x;
    }
    let rollout = lf::Rollout {
        obs: storage.obs,
        actions: storage.actions,
        logp: storage.logp,
        values: storage.values,
        advantages: storage.advantages,
        returns: storage.returns,
        goals: extra.goals,
        slices: extra.slices,
        slice_logp: extra.slice_logp,
        manager_values: extra.manager_values,
        manager_advantages: extra.manager_advantages,
        manager_returns: extra.manager_returns,
    };
    let learner = learner
        .update(params, &rollout, storage.indices, shuffle, progress)
        .map_err(UpdateError::Feudal)?;
    Ok(Stats {
        learner,
        intrinsic: sum / n as f32,
    })
}

/// One feudal PPO update: [`super::update`] with the feudal network. Every worker (worker
/// `w` against `opponents[w]`, its arenas and memories `[w * copies..]`) collects its
/// rollout and both GAE passes as a job on `runner` ([`collect_part`]), then the learner
/// updates `params` over the merged rollout ([`learn`]). The learner's failure is reported
/// as [`UpdateError::Feudal`].
#[allow(clippy::too_many_arguments)]
pub fn update<R: Runner>(
    settings: &Settings,
    learner: &mut lf::Learner<'_>,
    params: &mut [f32],
    shuffle: &mut crate::rng::Rng,
    arenas: &mut [Arena],
    memory: &mut [Memory],
    opponents: &[Opponent<'_>],
    storage: &mut Storage<'_>,
    extra: &mut ExtraStorage<'_>,
    tallies: &mut [Tally],
    progress: f32,
    runner: &mut R,
) -> Result<Stats, UpdateError> {
    let workers = opponents.len();
    let per = settings.copies;
    let shape = &settings.shape;
    if workers == 0
        || per == 0
        || arenas.len() != workers * per
        || memory.len() != workers * per
        || tallies.len() != workers
    {
        return Err(UpdateError::Length);
    }
    let scr = scratch_len(shape, per);
    let n = super::check_storage(storage, workers, per, scr)?;
    let g = shape.goal as usize;
    if !extra_fits(extra, n, g) || extra.manager_last_values.len() != workers * per {
        return Err(UpdateError::Length);
    }
    let spw = n / workers;
    {
        let p: &[f32] = params;
        let mut parts: heapless::Vec<super::Part<'_>, MAX_JOBS> = heapless::Vec::new();
        split_parts(storage, workers, per, scr, &mut parts)?;
        let mut jobs: heapless::Vec<Job<'_>, MAX_JOBS> = heapless::Vec::new();
        let mut go = extra.goals.chunks_mut(spw * g);
        let mut sl = extra.slices.chunks_mut(spw * g);
        let mut sp = extra.slice_logp.chunks_mut(spw);
        let mut mv = extra.manager_values.chunks_mut(spw);
        let mut mf = extra.manager_final_values.chunks_mut(spw);
        let mut ml = extra.manager_last_values.chunks_mut(per);
        let mut ir = extra.intrinsic.chunks_mut(spw);
        let mut ma = extra.manager_advantages.chunks_mut(spw);
        let mut mr = extra.manager_returns.chunks_mut(spw);
        let mut mem = memory.chunks_mut(per);
        for (w, ((arenas, &opponent), part)) in
            arenas.chunks_mut(per).zip(opponents).zip(parts).enumerate()
        {
            let (Some(goals), Some(slices), Some(slice_logp), Some(manager_values)) =
                (go.next(), sl.next(), sp.next(), mv.next())
            else {
                return Err(UpdateError::Length);
            };
            let (Some(manager_final_values), Some(manager_last_values), Some(intrinsic)) =
                (mf.next(), ml.next(), ir.next())
            else {
                return Err(UpdateError::Length);
            };
            let (Some(manager_advantages), Some(manager_returns), Some(memory)) =
                (ma.next(), mr.next(), mem.next())
            else {
                return Err(UpdateError::Length);
            };
            let job = Job {
                worker: w as u32,
                arenas,
                memory,
                part,
                extra: Extra {
                    goals,
                    slices,
                    slice_logp,
                    manager_values,
                    manager_final_values,
                    manager_last_values,
                    intrinsic,
                    manager_advantages,
                    manager_returns,
                },
                opponent,
                tally: Tally::default(),
                error: None,
            };
            if jobs.push(job).is_err() {
                return Err(UpdateError::Length);
            }
        }
        runner.run(&mut jobs, |job: &mut Job<'_>| {
            if let Err(e) = collect_part(
                settings,
                job.worker,
                p,
                job.opponent,
                job.arenas,
                job.memory,
                &mut job.part,
                &mut job.extra,
                &mut job.tally,
            ) {
                job.error = Some(e);
            }
        });
        for (job, t) in jobs.iter().zip(tallies.iter_mut()) {
            match job.error {
                Some(e) => return Err(e),
                None => *t = job.tally,
            }
        }
    }
    learn(learner, params, shuffle, storage, extra, progress)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::adam::{self, Adam};
    use crate::learn::par::Sequential;
    use crate::pen;
    use crate::policy::pen::Bot;
    use crate::rng::{Purpose, Rng, copy_root};
    use crate::train::pen::{Sides, copies_of};
    extern crate std;
    use std::vec;
    use std::vec::Vec;

    /// Runs the jobs last to first: the order of work must not matter.
    struct Reversed;
    impl Runner for Reversed {
        fn run<J: Send, F: Fn(&mut J) + Sync>(&mut self, jobs: &mut [J], f: F) {
            jobs.iter_mut().rev().for_each(f);
        }
    }

    const W: usize = 2;
    const C: usize = 2;
    const H: usize = 24;

    struct Bufs {
        f: Vec<Vec<f32>>,
        u: Vec<Vec<u8>>,
        actions: Vec<u32>,
        indices: Vec<u32>,
        ex: Vec<Vec<f32>>,
    }

    fn bufs(shape: &Shape) -> Bufs {
        let n = W * C * H;
        let g = shape.goal as usize;
        Bufs {
            // obs, logp, values, rewards, final, last, adv, ret, scratch
            f: vec![
                vec![0.0; n * OBS],
                vec![0.0; n],
                vec![0.0; n],
                vec![0.0; n],
                vec![0.0; n],
                vec![0.0; W * C],
                vec![0.0; n],
                vec![0.0; n],
                vec![0.0; W * scratch_len(shape, C)],
            ],
            u: vec![vec![0; n], vec![0; n]],
            actions: vec![0; n * HEADS],
            indices: vec![0; n],
            // goals, slices, slice_logp, m_values, m_final, m_last, intrinsic, m_adv, m_ret
            ex: vec![
                vec![0.0; n * g],
                vec![0.0; n * g],
                vec![0.0; n],
                vec![0.0; n],
                vec![0.0; n],
                vec![0.0; W * C],
                vec![0.0; n],
                vec![0.0; n],
                vec![0.0; n],
            ],
        }
    }

    impl Bufs {
        /// The buffers as one update's storage and feudal storage.
        fn views(&mut self) -> (Storage<'_>, ExtraStorage<'_>) {
            let [obs, logp, values, rewards, fv, lv, adv, ret, scratch] = &mut self.f[..] else {
                unreachable!()
            };
            let [te, tr] = &mut self.u[..] else {
                unreachable!()
            };
            let [go, sl, sp, mv, mf, ml, ir, ma, mr] = &mut self.ex[..] else {
                unreachable!()
            };
            let storage = Storage {
                obs,
                actions: &mut self.actions,
                logp,
                values,
                rewards,
                terminated: te,
                truncated: tr,
                final_values: fv,
                last_values: lv,
                advantages: adv,
                returns: ret,
                scratch,
                indices: &mut self.indices,
            };
            let extra = ExtraStorage {
                goals: go,
                slices: sl,
                slice_logp: sp,
                manager_values: mv,
                manager_final_values: mf,
                manager_last_values: ml,
                intrinsic: ir,
                manager_advantages: ma,
                manager_returns: mr,
            };
            (storage, extra)
        }
    }

    /// What every test run starts from: the network, the arenas rooted by the seed rule,
    /// empty goal windows, the learner's settings and its moments' storage.
    struct Setup {
        shape: Shape,
        params: Vec<f32>,
        arenas: Vec<Arena>,
        memory: Vec<Memory>,
        m: Vec<f32>,
        v: Vec<f32>,
        work: Vec<f32>,
        lcfg: lf::Config,
        settings: Settings,
        shuffle: Rng,
    }

    fn setup() -> Setup {
        let shape = Shape::new(12, 4, 16, 5).unwrap();
        let mut params = vec![0.0f32; shape.param_count()];
        feudal::init(&shape, &mut params, &mut Rng::stream(3, 0, Purpose::INIT)).unwrap();
        let mut cfg = pen::env::Config::two_player(pen::Preset::Default);
        cfg.start_jitter = 1.0;
        cfg.max_ticks = 40;
        let env = pen::Env::new(cfg).unwrap();
        let mut arenas: Vec<Arena> = (0..W * C)
            .map(|k| Arena::new(env.clone(), copy_root(3, k as u64), 0, Bot::Atul))
            .collect();
        for w in 0..W {
            copies_of(
                &env,
                3,
                w as u32,
                C,
                Sides::Both,
                &Bot::Atul,
                &mut arenas[w * C..],
            );
        }
        let memory = vec![Memory::new(&shape); W * C];
        let n = shape.param_count();
        let (m, v) = (vec![0.0; n], vec![0.0; n]);
        let ppo = crate::learn::ppo::Config {
            epochs: 2,
            minibatch: 32,
            normalize_advantages: true,
            ..crate::learn::ppo::Config::PEN
        };
        let lcfg = lf::Config {
            ppo,
            ..lf::Config::PEN
        };
        let work = vec![0.0; lf::workspace_len(&shape, 32)];
        let settings = Settings {
            shape,
            ppo: lcfg,
            gae: gae::Config::PEN,
            reward_scale: 0.01,
            copies: C,
        };
        let shuffle = Rng::stream(3, 0, Purpose::EXPLORE);
        Setup {
            shape,
            params,
            arenas,
            memory,
            m,
            v,
            work,
            lcfg,
            settings,
            shuffle,
        }
    }

    struct Run {
        params: Vec<f32>,
        arenas: Vec<Arena>,
        memory: Vec<Memory>,
        bufs: Bufs,
        stats: Vec<Stats>,
    }

    fn run<R: Runner>(updates: usize, opp: Option<&[f32]>, runner: &mut R) -> Run {
        let Setup {
            shape,
            mut params,
            mut arenas,
            mut memory,
            mut m,
            mut v,
            mut work,
            lcfg,
            settings,
            mut shuffle,
        } = setup();
        let adam = Adam::new(adam::Config::TORCH, &mut m, &mut v).unwrap();
        let mut learner = lf::Learner::new(lcfg, shape, adam, &mut work).unwrap();
        let mut b = bufs(&shape);
        let mut stats = Vec::new();
        for u in 0..updates {
            let (mut storage, mut extra) = b.views();
            let frozen = opp.map(|p| p.to_vec());
            let opponents: Vec<Opponent<'_>> = (0..W)
                .map(|w| match &frozen {
                    Some(p) if w == 1 => Opponent::Feudal(p),
                    _ => Opponent::Bot,
                })
                .collect();
            let mut tallies = [Tally::default(); W];
            let s = update(
                &settings,
                &mut learner,
                &mut params,
                &mut shuffle,
                &mut arenas,
                &mut memory,
                &opponents,
                &mut storage,
                &mut extra,
                &mut tallies,
                u as f32 / updates as f32,
                runner,
            )
            .unwrap();
            stats.push(s);
        }
        Run {
            params,
            arenas,
            memory,
            bufs: b,
            stats,
        }
    }

    fn bits(v: &[f32]) -> Vec<u32> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// [`run`]'s updates with the two halves apart: every worker collects into buffers of
    /// its own ([`collect_part`]), the parts are copied worker after worker into one
    /// storage, and [`learn`] runs over it (what a host with remote workers does).
    fn run_apart(updates: usize) -> Run {
        let Setup {
            shape,
            mut params,
            mut arenas,
            mut memory,
            mut m,
            mut v,
            mut work,
            lcfg,
            settings,
            mut shuffle,
        } = setup();
        let adam = Adam::new(adam::Config::TORCH, &mut m, &mut v).unwrap();
        let mut learner = lf::Learner::new(lcfg, shape, adam, &mut work).unwrap();
        let mut b = bufs(&shape);
        let mut stats = Vec::new();
        let g = shape.goal as usize;
        let spw = C * H;
        for u in 0..updates {
            for w in 0..W {
                // The worker's own buffers, as a remote worker allocates them.
                let mut f: Vec<Vec<f32>> = [spw * OBS, spw, spw, spw, spw, C, spw, spw]
                    .iter()
                    .map(|&l| vec![0.0; l])
                    .collect();
                let mut scratch = vec![0.0; scratch_len(&shape, C)];
                let (mut te, mut tr) = (vec![0u8; spw], vec![0u8; spw]);
                let mut actions = vec![0u32; spw * HEADS];
                let mut ex: Vec<Vec<f32>> = [spw * g, spw * g, spw, spw, spw, C, spw, spw, spw]
                    .iter()
                    .map(|&l| vec![0.0; l])
                    .collect();
                let [obs, logp, values, rewards, fv, lv, adv, ret] = &mut f[..] else {
                    unreachable!()
                };
                let [go, sl, sp, mv, mf, ml, ir, ma, mr] = &mut ex[..] else {
                    unreachable!()
                };
                let mut part = super::super::Part {
                    rollout: super::super::Rollout {
                        obs,
                        actions: &mut actions,
                        logp,
                        values,
                        rewards,
                        terminated: &mut te,
                        truncated: &mut tr,
                        final_values: fv,
                        last_values: lv,
                    },
                    advantages: adv,
                    returns: ret,
                    scratch: &mut scratch,
                };
                let mut extra = Extra {
                    goals: go,
                    slices: sl,
                    slice_logp: sp,
                    manager_values: mv,
                    manager_final_values: mf,
                    manager_last_values: ml,
                    intrinsic: ir,
                    manager_advantages: ma,
                    manager_returns: mr,
                };
                let mut tally = Tally::default();
                collect_part(
                    &settings,
                    w as u32,
                    &params,
                    Opponent::Bot,
                    &mut arenas[w * C..(w + 1) * C],
                    &mut memory[w * C..(w + 1) * C],
                    &mut part,
                    &mut extra,
                    &mut tally,
                )
                .unwrap();
                // Merged in worker order: worker `w`'s share of every buffer.
                let widths = [OBS, 1, 1, 1, 1, 0, 1, 1];
                for (k, width) in widths.iter().enumerate() {
                    let l = if *width == 0 { C } else { spw * width };
                    b.f[k][w * l..(w + 1) * l].copy_from_slice(&f[k]);
                }
                b.u[0][w * spw..(w + 1) * spw].copy_from_slice(&te);
                b.u[1][w * spw..(w + 1) * spw].copy_from_slice(&tr);
                b.actions[w * spw * HEADS..(w + 1) * spw * HEADS].copy_from_slice(&actions);
                for (k, e) in ex.iter().enumerate() {
                    let l = e.len();
                    b.ex[k][w * l..(w + 1) * l].copy_from_slice(e);
                }
            }
            let (mut storage, mut extra) = b.views();
            let progress = u as f32 / updates as f32;
            let s = learn(
                &mut learner,
                &mut params,
                &mut shuffle,
                &mut storage,
                &mut extra,
                progress,
            )
            .unwrap();
            stats.push(s);
        }
        Run {
            params,
            arenas,
            memory,
            bufs: b,
            stats,
        }
    }

    #[test]
    fn workers_collecting_apart_and_one_learner_give_update_s_bits() {
        let whole = run(3, None, &mut Sequential);
        let apart = run_apart(3);
        assert_eq!(bits(&apart.params), bits(&whole.params));
        assert_eq!(apart.stats, whole.stats);
        assert_eq!(apart.memory, whole.memory);
        // The last update's buffers, every one but the scratch.
        for k in 0..8 {
            assert_eq!(bits(&apart.bufs.f[k]), bits(&whole.bufs.f[k]), "buffer {k}");
        }
        for k in 0..9 {
            assert_eq!(
                bits(&apart.bufs.ex[k]),
                bits(&whole.bufs.ex[k]),
                "extra {k}"
            );
        }
        assert_eq!(apart.bufs.u, whole.bufs.u);
        assert_eq!(apart.bufs.actions, whole.bufs.actions);
    }

    #[test]
    fn the_order_of_the_workers_jobs_changes_no_bit() {
        let a = run(3, None, &mut Sequential);
        let b = run(3, None, &mut Reversed);
        assert_eq!(bits(&a.params), bits(&b.params));
        assert_eq!(a.stats, b.stats);
        assert_eq!(a.memory, b.memory);
        assert!(a.stats.iter().all(|s| s.learner.minibatches == 2 * 3));
        let init = {
            let shape = Shape::new(12, 4, 16, 5).unwrap();
            let mut p = vec![0.0f32; shape.param_count()];
            feudal::init(&shape, &mut p, &mut Rng::stream(3, 0, Purpose::INIT)).unwrap();
            p
        };
        assert_ne!(bits(&a.params), bits(&init), "the updates moved nothing");
        // A feudal opponent in worker 1 changes that worker's games, and they are still
        // independent of the order of work.
        let c = run(2, Some(&init), &mut Sequential);
        let d = run(2, Some(&init), &mut Reversed);
        assert_eq!(bits(&c.params), bits(&d.params));
        assert_ne!(bits(&c.params), bits(&run(2, None, &mut Sequential).params));
        // Its window lives in the copies of worker 1 only.
        assert!(c.memory[..C].iter().all(|m| m.opponent.is_empty()));
        assert!(
            c.memory[C..]
                .iter()
                .all(|m| !m.opponent.is_empty() || m.learner.is_empty())
        );
        assert!(c.arenas.iter().all(|a| a.is_valid()));
    }

    #[test]
    fn goals_restart_with_every_game_and_intrinsic_rewards_stay_bounded() {
        let r = run(2, None, &mut Sequential);
        let b = &r.bufs;
        let shape = Shape::new(12, 4, 16, 5).unwrap();
        let g = shape.goal as usize;
        let n = W * C * H;
        let spw = n / W;
        let (te, tr) = (&b.u[0], &b.u[1]);
        let (goals, slices, intrinsic) = (&b.ex[0], &b.ex[1], &b.ex[6]);
        let mut restarts = 0;
        let mut carried = 0;
        for w in 0..W {
            for t in 1..H {
                for c in 0..C {
                    let k = w * spw + t * C + c;
                    let prev = k - C;
                    let mut unit = [0.0f32; 4];
                    feudal::normalize(&slices[k * g..(k + 1) * g], &mut unit);
                    let first = goals[k * g..(k + 1) * g] == unit[..];
                    if te[prev] == 1 || tr[prev] == 1 {
                        // Games of 40 ticks at most: some end inside the rollout.
                        assert!(first, "sample {k}: the window did not restart");
                        restarts += 1;
                    } else if !first {
                        carried += 1;
                    }
                }
            }
        }
        assert!(restarts >= 2, "{restarts} restarts");
        assert!(carried > 10, "{carried}");
        assert!(intrinsic.iter().all(|x| x.abs() <= 0.1 + 1e-6));
        assert!(intrinsic.iter().filter(|x| **x != 0.0).count() > n / 2);
        assert!(r.stats.iter().all(|s| s.intrinsic.is_finite()));
    }

    #[test]
    fn an_opponent_of_another_kind_is_refused() {
        let shape = Shape::new(12, 4, 16, 5).unwrap();
        let params = vec![0.0f32; shape.param_count()];
        let env = pen::Env::new(pen::env::Config::two_player(pen::Preset::Default)).unwrap();
        let mut arenas = vec![Arena::new(env, 1, 0, Bot::Atul)];
        let mut memory = vec![Memory::new(&shape)];
        let mut b = bufs(&shape);
        let [obs, logp, values, rewards, fv, lv, _, _, scratch] = &mut b.f[..] else {
            unreachable!()
        };
        let [te, tr] = &mut b.u[..] else {
            unreachable!()
        };
        let [go, sl, sp, mv, mf, ml, ir, ma, mr] = &mut b.ex[..] else {
            unreachable!()
        };
        let n = 4;
        let g = shape.goal as usize;
        let mut rollout = super::super::Rollout {
            obs: &mut obs[..n * OBS],
            actions: &mut b.actions[..n * HEADS],
            logp: &mut logp[..n],
            values: &mut values[..n],
            rewards: &mut rewards[..n],
            terminated: &mut te[..n],
            truncated: &mut tr[..n],
            final_values: &mut fv[..n],
            last_values: &mut lv[..1],
        };
        let mut extra = Extra {
            goals: &mut go[..n * g],
            slices: &mut sl[..n * g],
            slice_logp: &mut sp[..n],
            manager_values: &mut mv[..n],
            manager_final_values: &mut mf[..n],
            manager_last_values: &mut ml[..1],
            intrinsic: &mut ir[..n],
            manager_advantages: &mut ma[..n],
            manager_returns: &mut mr[..n],
        };
        let mlp = [0.0f32; 8];
        let mut tally = Tally::default();
        let e = collect(
            &shape,
            &params,
            Opponent::Net(&mlp),
            &mut arenas,
            &mut memory,
            &mut rollout,
            &mut extra,
            scratch,
            &mut tally,
        );
        assert_eq!(e, Err(RolloutError::Shape));
        // A NaN parameter is a non-finite error, not a panic.
        let mut bad = params.clone();
        bad[0] = f32::NAN;
        let e = collect(
            &shape,
            &bad,
            Opponent::Bot,
            &mut arenas,
            &mut memory,
            &mut rollout,
            &mut extra,
            scratch,
            &mut tally,
        );
        assert_eq!(e, Err(RolloutError::NonFinite));
        // The MLP path refuses a feudal opponent.
        let ms = crate::policy::mlp::Shape::new(12, &[8], 7).unwrap();
        let mp = vec![0.0f32; ms.param_count()];
        let mut s2 = vec![0.0f32; super::super::scratch_len(&ms, 1)];
        let e = super::super::collect(
            &ms,
            &mp,
            Opponent::Feudal(&params),
            &mut arenas,
            &mut rollout,
            &mut s2,
            &mut tally,
        );
        assert_eq!(e, Err(RolloutError::Shape));
    }
}
