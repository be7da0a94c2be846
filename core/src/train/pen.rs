//! Rollouts for policy-gradient training on Pen Football (`reference/pen-football.md` §14),
//! split over a fixed number of **logical workers** so that training is bit-identical
//! whatever number of threads runs them.
//!
//! A worker owns a few copies of the two-player environment ([`Arena`]). In each copy the
//! learner plays one side (red in even copies and blue in odd ones with [`Sides::Both`]:
//! the original always put its learner on red, which biases everything because blue wins
//! kick ties in `classic`), and an opponent ([`Opponent`]: a built-in bot, or a network — a
//! league snapshot, or the learner itself for self-play) the other. [`collect`] steps every
//! copy `horizon` times with the learner's current parameters and writes the samples into
//! the worker's part of the rollout, time-major (`t * copies + c`); [`advantages`] then runs
//! GAE over it. A host gives every worker a disjoint part of one buffer, laid out worker
//! after worker, so the merged rollout a learner update reads is the workers' samples in
//! worker order, and nothing a thread does can change another worker's bits.
//!
//! Seeds follow the one rule of [`crate::rng`]: the copies of all workers form one batch,
//! copy `k = worker * copies + c` rooted at `copy_root(seed, k)`, each episode seeded
//! `episode_seed(root, n)`. At the start of every episode both players take the streams of
//! their seats ([`crate::policy::stream`]), so every training game is a pure function of its
//! seed and the two networks, and can be replayed as a match.
//!
//! Episodes run across rollouts; the opponent is whoever is seated in the rollout in which a
//! step is played (the original also changed opponents between rollouts), and a finished
//! game is credited to the opponent seated when it ended.

use crate::batch::Slot;
use crate::env::Env as _;
use crate::learn::gae;
use crate::pen::{self, env::MatchResult};
use crate::policy::dist::Heads;
use crate::policy::mlp::{self, Shape};
use crate::policy::{self, Policy, pen::Bot};
use crate::rng::{Rng, copy_root};

pub mod feudal;

/// Observation length.
pub const OBS: usize = pen::env::OBS_LEN;
/// Network outputs: three 2-way heads (left, right, jump), then the value.
pub const OUTPUTS: usize = 7;
/// Heads per action.
pub const HEADS: usize = 3;

/// Which side the learner plays.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Sides {
    /// Always red (the original).
    Red,
    /// Always blue.
    Blue,
    /// Red in even copies, blue in odd ones.
    Both,
}

impl Sides {
    /// The learner's agent index (0 red, 1 blue) in copy `c`.
    pub const fn learner(self, c: usize) -> u8 {
        match self {
            Sides::Red => 0,
            Sides::Blue => 1,
            Sides::Both => (c % 2) as u8,
        }
    }
}

/// Who plays the other side in a rollout.
#[derive(Clone, Copy, Debug)]
pub enum Opponent<'a> {
    /// A built-in bot; every copy has its own ([`Arena`]), on its seat's stream.
    Bot,
    /// An MLP of the learner's shape, sampling from its seat's stream: a league
    /// snapshot, or the learner's own parameters for self-play (an MLP learner's only).
    Net(&'a [f32]),
    /// A feudal network of the learner's shape ([`feudal`]: a feudal learner's only),
    /// sampling from its seat's stream with its goal state in the copy's
    /// [`feudal::Memory`].
    Feudal(&'a [f32]),
}

/// One environment copy of a worker and the state of its two players: an arena.
#[derive(Clone, Debug)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Arena {
    /// The environment and its place in the seed rule.
    pub slot: Slot<pen::Env>,
    learner: u8,
    learner_rng: Rng,
    opponent_rng: Rng,
    /// The built-in bot of the opponent's seat (used when the rollout's opponent is
    /// [`Opponent::Bot`]).
    pub bot: Bot,
    episode_return: f32,
}

impl Arena {
    /// A copy of `env` rooted at `root`, the learner on agent `learner` (0 or 1), `bot` the
    /// built-in opponent. `env` is two-player, or a drill or the curriculum: those have one
    /// agent, red, so the learner plays red whatever `learner` says and there is no
    /// opponent (the drill's own rules play the ball).
    pub fn new(env: pen::Env, root: u64, learner: u8, bot: Bot) -> Arena {
        let solo = env.agents() == 1;
        let mut c = Arena {
            slot: Slot::new(env),
            learner: if solo { 0 } else { learner & 1 },
            learner_rng: Rng::from_seed(0),
            opponent_rng: Rng::from_seed(0),
            bot,
            episode_return: 0.0,
        };
        c.slot.start(root);
        c.seat_players();
        c
    }

    /// The learner's agent index.
    pub const fn learner(&self) -> usize {
        self.learner as usize
    }

    /// The opponent's agent index.
    pub const fn opponent(&self) -> usize {
        1 - self.learner as usize
    }

    /// Every random stream of the copy is a valid state (what a loaded checkpoint is
    /// checked for).
    pub fn is_valid(&self) -> bool {
        self.learner_rng.is_valid() && self.opponent_rng.is_valid()
    }

    /// The learner's action from its network outputs (`logits`: the 6 of the three heads),
    /// sampled from its seat's stream: the heads' actions and their log-probability.
    pub fn sample_learner(&mut self, logits: &[f32]) -> Result<([u32; HEADS], f32), RolloutError> {
        let (a, logp) = Heads::PEN
            .sample(logits, &mut self.learner_rng)
            .map_err(|_| RolloutError::NonFinite)?;
        Ok(([a[0], a[1], a[2]], logp))
    }

    /// Whether the copy is a one-agent environment (a drill or the curriculum), with no
    /// opponent.
    pub fn is_solo(&self) -> bool {
        self.slot.env.agents() == 1
    }

    /// The opponent's action: its bot's, or sampled from a network's `logits` (6 values)
    /// from its seat's stream. In a drill there is no opponent: 0, and no draw is made.
    pub fn opponent_action(&mut self, logits: Option<&[f32]>) -> Result<u32, RolloutError> {
        if self.is_solo() {
            return Ok(0);
        }
        match logits {
            None => Ok(self.bot.act(&self.slot.env, self.opponent())),
            Some(l) => {
                let (b, _) = Heads::PEN
                    .sample(l, &mut self.opponent_rng)
                    .map_err(|_| RolloutError::NonFinite)?;
                Ok(b[0] | b[1] << 1 | b[2] << 2)
            }
        }
    }

    /// Plays one step with the learner's heads' actions and the opponent's action. When the
    /// game ends it is counted in `tally`, `final_obs` gets the learner's last observation
    /// (before the reset) and the copy moves to its next episode with both players reseated.
    /// Returns the learner's reward and the step's status.
    pub fn advance(
        &mut self,
        mine: [u32; HEADS],
        theirs: u32,
        tally: &mut Tally,
        final_obs: &mut [f32; OBS],
    ) -> Result<(f32, crate::env::Status), RolloutError> {
        let mut actions = [0u32; 2];
        actions[self.learner()] = mine[0] | mine[1] << 1 | mine[2] << 2;
        let n = self.slot.env.agents();
        if n == 2 {
            actions[self.opponent()] = theirs;
        }
        let mut rewards = [0.0f32; 2];
        let status = self
            .slot
            .env
            .step(&actions[..n], &mut rewards[..n])
            .map_err(RolloutError::Step)?;
        let r = rewards[self.learner()];
        self.episode_return += r;
        if status.done() {
            let _ = self.slot.env.observe(self.learner(), final_obs);
            let side = self.learner();
            let won = match self.slot.env.result() {
                Some(MatchResult::Red) => Some(side == 0),
                Some(MatchResult::Blue) => Some(side == 1),
                _ => None,
            };
            match won {
                Some(true) => tally.wins[side] += 1,
                Some(false) => tally.losses[side] += 1,
                None => tally.draws[side] += 1,
            }
            tally.ticks += u64::from(self.slot.env.ticks());
            tally.returns += f64::from(self.episode_return);
            self.slot.next_episode();
            self.seat_players();
        }
        Ok((r, status))
    }

    fn seat_players(&mut self) {
        let seed = self.slot.env.seed();
        let (me, them) = (self.learner(), self.opponent());
        self.learner_rng = policy::stream(seed, me);
        self.opponent_rng = policy::stream(seed, them);
        Policy::<pen::Env>::reset(&mut self.bot, policy::stream(seed, them));
        self.episode_return = 0.0;
    }
}

/// The copies of worker `worker` (of `copies` each) for a run seeded `seed`: copy `c` is
/// copy `worker * copies + c` of the run's batch (module docs).
pub fn copies_of(
    env: &pen::Env,
    seed: u64,
    worker: u32,
    copies: usize,
    sides: Sides,
    bot: &Bot,
    out: &mut [Arena],
) -> usize {
    let mut n = 0;
    for (c, slot) in out.iter_mut().take(copies).enumerate() {
        let k = worker as u64 * copies as u64 + c as u64;
        *slot = Arena::new(
            env.clone(),
            copy_root(seed, k),
            sides.learner(c),
            bot.clone(),
        );
        n += 1;
    }
    n
}

/// The finished games of a rollout, from the learner's side.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tally {
    /// Games won, as red and as blue.
    pub wins: [u32; 2],
    /// Games drawn (cut by the time limit), as red and as blue.
    pub draws: [u32; 2],
    /// Games lost, as red and as blue.
    pub losses: [u32; 2],
    /// Ticks of the finished games.
    pub ticks: u64,
    /// The learner's return summed over the finished games.
    pub returns: f64,
}

impl Tally {
    /// Games finished.
    pub fn games(&self) -> u32 {
        self.wins[0]
            + self.wins[1]
            + self.draws[0]
            + self.draws[1]
            + self.losses[0]
            + self.losses[1]
    }

    /// Adds another tally (workers' tallies are added in worker order).
    pub fn add(&mut self, o: &Tally) {
        for s in 0..2 {
            self.wins[s] += o.wins[s];
            self.draws[s] += o.draws[s];
            self.losses[s] += o.losses[s];
        }
        self.ticks += o.ticks;
        self.returns += o.returns;
    }

    /// The learner's mean score (win 1, draw ½, loss 0) over the finished games; ½ with
    /// none.
    pub fn score(&self) -> f32 {
        let g = self.games();
        if g == 0 {
            return 0.5;
        }
        let w = self.wins[0] + self.wins[1];
        let d = self.draws[0] + self.draws[1];
        (2 * w + d) as f32 / (2 * g) as f32
    }
}

/// A worker's part of a rollout: `horizon × copies` samples, time-major.
#[derive(Debug)]
pub struct Rollout<'a> {
    /// The learner's observations, `samples × OBS`.
    pub obs: &'a mut [f32],
    /// Its actions, `samples × HEADS` (0 or 1 per head).
    pub actions: &'a mut [u32],
    /// Their log-probabilities.
    pub logp: &'a mut [f32],
    /// The value output at each observation.
    pub values: &'a mut [f32],
    /// The learner's rewards.
    pub rewards: &'a mut [f32],
    /// 1 where the step ended the game in a terminal state.
    pub terminated: &'a mut [u8],
    /// 1 where the step cut the game at the time limit.
    pub truncated: &'a mut [u8],
    /// The value of the final observation at truncated steps (0 elsewhere).
    pub final_values: &'a mut [f32],
    /// The value of each copy's observation after the last step (`copies` values).
    pub last_values: &'a mut [f32],
}

impl Rollout<'_> {
    fn samples(&self) -> usize {
        self.logp.len()
    }
}

/// Why a rollout could not be collected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RolloutError {
    /// A buffer does not hold `horizon × copies` samples (or `copies` last values, or the
    /// scratch [`scratch_len`] values).
    Length,
    /// The network's shape is not Pen Football's (12 inputs, 7 outputs; a feudal one 12
    /// observations), or the opponent is a network of another kind than the learner's.
    Shape,
    /// An observation or a network output is NaN or infinite (diverged parameters).
    NonFinite,
    /// An environment refused a step (a bug: actions are always in range).
    Step(crate::env::StepError),
}

impl core::fmt::Display for RolloutError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            RolloutError::Length => f.write_str("rollout buffers do not fit the rollout's size"),
            RolloutError::Shape => {
                f.write_str("the network is not a Pen Football policy (12 inputs, 7 outputs; 12 observations for a feudal one), or the opponent network is not of the learner's kind")
            }
            RolloutError::NonFinite => {
                f.write_str("a network output or observation is not finite (diverged parameters)")
            }
            RolloutError::Step(e) => write!(f, "an environment refused a step: {e}"),
        }
    }
}

/// Scratch values [`collect`] needs for `copies` copies.
pub fn scratch_len(shape: &Shape, copies: usize) -> usize {
    2 * copies * OBS + 2 * copies * OUTPUTS + shape.workspace_len(copies)
}

/// Steps every copy `rollout.samples() / copies` times (module docs), adding the games
/// that finish to `tally`.
pub fn collect(
    shape: &Shape,
    params: &[f32],
    opponent: Opponent<'_>,
    copies: &mut [Arena],
    rollout: &mut Rollout<'_>,
    scratch: &mut [f32],
    tally: &mut Tally,
) -> Result<(), RolloutError> {
    let e = copies.len();
    if shape.inputs as usize != OBS
        || shape.outputs as usize != OUTPUTS
        || matches!(opponent, Opponent::Feudal(_))
    {
        return Err(RolloutError::Shape);
    }
    let n = rollout.samples();
    if e == 0 || !n.is_multiple_of(e) || scratch.len() < scratch_len(shape, e) {
        return Err(RolloutError::Length);
    }
    let sizes_ok = rollout.obs.len() == n * OBS
        && rollout.actions.len() == n * HEADS
        && [
            rollout.values.len(),
            rollout.rewards.len(),
            rollout.final_values.len(),
        ]
        .iter()
        .all(|&l| l == n)
        && rollout.terminated.len() == n
        && rollout.truncated.len() == n
        && rollout.last_values.len() == e;
    if !sizes_ok {
        return Err(RolloutError::Length);
    }
    let (obs, rest) = scratch.split_at_mut(e * OBS);
    let (opp_obs, rest) = rest.split_at_mut(e * OBS);
    let (out, rest) = rest.split_at_mut(e * OUTPUTS);
    let (opp_out, rest) = rest.split_at_mut(e * OUTPUTS);
    let work = &mut rest[..shape.workspace_len(e)];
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
        mlp::forward(shape, params, obs, e, work, out).map_err(|_| RolloutError::Shape)?;
        if !finite(out) {
            return Err(RolloutError::NonFinite);
        }
        if let Opponent::Net(p) = opponent {
            for (c, copy) in copies.iter().enumerate() {
                let o = &mut opp_obs[c * OBS..(c + 1) * OBS];
                let _ = copy.slot.env.observe(copy.opponent(), o);
            }
            mlp::forward(shape, p, opp_obs, e, work, opp_out).map_err(|_| RolloutError::Shape)?;
            if !finite(opp_out) {
                return Err(RolloutError::NonFinite);
            }
        }
        for (c, copy) in copies.iter_mut().enumerate() {
            let k = t * e + c;
            let row = &out[c * OUTPUTS..(c + 1) * OUTPUTS];
            let (a, logp) = copy.sample_learner(&row[..6])?;
            rollout.obs[k * OBS..(k + 1) * OBS].copy_from_slice(&obs[c * OBS..(c + 1) * OBS]);
            rollout.actions[k * HEADS..(k + 1) * HEADS].copy_from_slice(&a);
            rollout.logp[k] = logp;
            rollout.values[k] = row[6];
            let theirs = match opponent {
                Opponent::Bot => copy.opponent_action(None)?,
                Opponent::Net(_) => {
                    copy.opponent_action(Some(&opp_out[c * OUTPUTS..c * OUTPUTS + 6]))?
                }
                Opponent::Feudal(_) => return Err(RolloutError::Shape),
            };
            let mut fo = [0.0f32; OBS];
            let (r, status) = copy.advance(a, theirs, tally, &mut fo)?;
            rollout.rewards[k] = r;
            rollout.terminated[k] = status.terminated as u8;
            rollout.truncated[k] = status.truncated as u8;
            rollout.final_values[k] = 0.0;
            if status.truncated && !status.terminated {
                let mut fv = [0.0f32; OUTPUTS];
                mlp::forward_one(shape, params, &fo, &mut fv).map_err(|_| RolloutError::Shape)?;
                if !fv[6].is_finite() {
                    return Err(RolloutError::NonFinite);
                }
                rollout.final_values[k] = fv[6];
            }
        }
    }
    for (c, copy) in copies.iter().enumerate() {
        let o = &mut obs[c * OBS..(c + 1) * OBS];
        let _ = copy.slot.env.observe(copy.learner(), o);
    }
    mlp::forward(shape, params, obs, e, work, out).map_err(|_| RolloutError::Shape)?;
    for c in 0..e {
        let v = out[c * OUTPUTS + 6];
        if !v.is_finite() {
            return Err(RolloutError::NonFinite);
        }
        rollout.last_values[c] = v;
    }
    Ok(())
}

/// GAE over a worker's collected rollout: advantages and returns, `samples` values each.
pub fn advantages(
    cfg: &gae::Config,
    rollout: &Rollout<'_>,
    copies: usize,
    advantages: &mut [f32],
    returns: &mut [f32],
) -> Result<(), gae::Error> {
    let r = gae::Rollout {
        n_envs: copies,
        rewards: rollout.rewards,
        values: rollout.values,
        terminated: rollout.terminated,
        truncated: rollout.truncated,
        final_values: rollout.final_values,
        last_values: rollout.last_values,
    };
    gae::compute(cfg, &r, advantages, returns)
}

/// The buffers of one game of [`play_episode`], each for the environment's longest game.
#[derive(Debug)]
pub struct EpisodeBuffers<'a> {
    /// The learner's observations, `T × OBS`.
    pub obs: &'a mut [f32],
    /// Its actions, `T × HEADS`.
    pub actions: &'a mut [u32],
    /// Its rewards.
    pub rewards: &'a mut [f32],
}

/// One whole game of `arena` (from where it stands to its end) with the learner's
/// parameters, for episode-wise learners (REINFORCE): the learner's observations, actions
/// (per head) and rewards are written into the buffers, which must hold the environment's
/// longest episode; returns the game's length. Batch-1 forward passes: the same bits as the
/// batched ones.
pub fn play_episode(
    shape: &Shape,
    params: &[f32],
    opponent: Opponent<'_>,
    arena: &mut Arena,
    buf: EpisodeBuffers<'_>,
    tally: &mut Tally,
) -> Result<usize, RolloutError> {
    let EpisodeBuffers {
        obs,
        actions,
        rewards,
    } = buf;
    if shape.inputs as usize != OBS || shape.outputs as usize != OUTPUTS {
        return Err(RolloutError::Shape);
    }
    let cap = rewards.len();
    if obs.len() != cap * OBS || actions.len() != cap * HEADS {
        return Err(RolloutError::Length);
    }
    let games = tally.games();
    let mut t = 0usize;
    while tally.games() == games {
        if t >= cap {
            return Err(RolloutError::Length);
        }
        let o = &mut obs[t * OBS..(t + 1) * OBS];
        let _ = arena.slot.env.observe(arena.learner(), o);
        if o.iter().any(|v| !v.is_finite()) {
            return Err(RolloutError::NonFinite);
        }
        let mut out = [0.0f32; OUTPUTS];
        mlp::forward_one(shape, params, o, &mut out).map_err(|_| RolloutError::Shape)?;
        if out.iter().any(|v| !v.is_finite()) {
            return Err(RolloutError::NonFinite);
        }
        let (a, _) = arena.sample_learner(&out[..6])?;
        let theirs = match opponent {
            Opponent::Bot => arena.opponent_action(None)?,
            Opponent::Net(p) => {
                let mut oo = [0.0f32; OBS];
                let _ = arena.slot.env.observe(arena.opponent(), &mut oo);
                let mut po = [0.0f32; OUTPUTS];
                mlp::forward_one(shape, p, &oo, &mut po).map_err(|_| RolloutError::Shape)?;
                arena.opponent_action(Some(&po[..6]))?
            }
            Opponent::Feudal(_) => return Err(RolloutError::Shape),
        };
        actions[t * HEADS..(t + 1) * HEADS].copy_from_slice(&a);
        let mut fo = [0.0f32; OBS];
        let (r, _) = arena.advance(a, theirs, tally, &mut fo)?;
        rewards[t] = r;
        t += 1;
    }
    Ok(t)
}

/// Every buffer of one update: `workers × copies × horizon` samples, laid out worker after
/// worker (each worker's part time-major), plus the scratch the workers and the learner use.
/// The caller allocates it once ([`Storage::lens`] gives every length).
#[derive(Debug)]
pub struct Storage<'a> {
    /// The learner's observations.
    pub obs: &'a mut [f32],
    /// Its actions, per head.
    pub actions: &'a mut [u32],
    /// Their log-probabilities.
    pub logp: &'a mut [f32],
    /// The values.
    pub values: &'a mut [f32],
    /// The rewards (scaled by the run's reward scale before GAE).
    pub rewards: &'a mut [f32],
    /// Terminal flags.
    pub terminated: &'a mut [u8],
    /// Truncation flags.
    pub truncated: &'a mut [u8],
    /// Values of final observations at truncated steps.
    pub final_values: &'a mut [f32],
    /// Values after each copy's last step (`workers × copies`).
    pub last_values: &'a mut [f32],
    /// Advantages.
    pub advantages: &'a mut [f32],
    /// Value targets.
    pub returns: &'a mut [f32],
    /// The workers' scratch ([`scratch_len`] each).
    pub scratch: &'a mut [f32],
    /// The learner's minibatch indices (one per sample).
    pub indices: &'a mut [u32],
}

/// The lengths of a [`Storage`]'s slices, in field order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Lens {
    /// Samples per update.
    pub samples: usize,
    /// Copies in all.
    pub copies: usize,
    /// Scratch values in all.
    pub scratch: usize,
}

impl Storage<'_> {
    /// The lengths for `workers` workers of `copies` copies stepping `horizon` times.
    pub fn lens(shape: &Shape, workers: usize, copies: usize, horizon: usize) -> Lens {
        Lens {
            samples: workers * copies * horizon,
            copies: workers * copies,
            scratch: workers * scratch_len(shape, copies),
        }
    }
}

/// The settings of one update.
#[derive(Clone, Copy, Debug)]
pub struct Settings {
    /// The network.
    pub shape: Shape,
    /// PPO.
    pub ppo: crate::learn::ppo::Config,
    /// GAE.
    pub gae: gae::Config,
    /// Rewards are multiplied by this before GAE.
    pub reward_scale: f32,
    /// Copies per worker.
    pub copies: usize,
}

/// Why an update failed. A rollout or GAE failure changes no parameter; a learner failure
/// stops before its minibatch's step, but earlier minibatches' steps stand (a caller that
/// must keep its last good state updates a copy).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum UpdateError {
    /// A worker's rollout failed (worker index, error).
    Rollout(u32, RolloutError),
    /// A worker's GAE failed.
    Gae(u32, gae::Error),
    /// The learner refused or diverged.
    Learner(crate::learn::ppo::Error),
    /// The feudal learner refused or diverged ([`feudal::update`]).
    Feudal(crate::learn::feudal::Error),
    /// The storage does not fit the settings.
    Length,
}

impl core::fmt::Display for UpdateError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            UpdateError::Rollout(w, e) => write!(f, "worker {w}: {e}"),
            UpdateError::Gae(w, e) => write!(f, "worker {w}: advantages: {e}"),
            UpdateError::Learner(e) => e.fmt(f),
            UpdateError::Feudal(e) => e.fmt(f),
            UpdateError::Length => f.write_str("update storage does not fit its settings"),
        }
    }
}

/// One worker's job in [`update`].
struct Job<'a> {
    worker: u32,
    arenas: &'a mut [Arena],
    part: Part<'a>,
    opponent: Opponent<'a>,
    tally: Tally,
    error: Option<UpdateError>,
}

/// The rollout half of an update for **one** logical worker: its copies (`arenas`) step
/// `horizon` times against `opponent` with the learner's frozen `params` ([`collect`]),
/// rewards are scaled by the settings' reward scale, and GAE fills the part's advantages
/// and returns ([`advantages`]). [`update`] runs exactly this for every worker, so a host
/// that runs the workers elsewhere (other processes, other machines) and hands the parts to
/// [`learn`] in worker order gets the same bits as [`update`]. `worker` only names the
/// worker in errors; which copies it owns is in `arenas` (see [`copies_of`]).
pub fn collect_part(
    settings: &Settings,
    worker: u32,
    params: &[f32],
    opponent: Opponent<'_>,
    arenas: &mut [Arena],
    part: &mut Part<'_>,
    tally: &mut Tally,
) -> Result<(), UpdateError> {
    collect(
        &settings.shape,
        params,
        opponent,
        arenas,
        &mut part.rollout,
        part.scratch,
        tally,
    )
    .map_err(|e| UpdateError::Rollout(worker, e))?;
    let scale = settings.reward_scale;
    if scale != 1.0 {
        for x in part.rollout.rewards.iter_mut() {
            *x *= scale;
        }
    }
    advantages(
        &settings.gae,
        &part.rollout,
        arenas.len(),
        part.advantages,
        part.returns,
    )
    .map_err(|e| UpdateError::Gae(worker, e))
}

/// The learner half of an update: one PPO update of `params` over the merged rollout in
/// `storage` (the workers' parts, worker after worker, as [`collect_part`] left them; its
/// rewards, flags and scratch are not read). [`update`] ends with exactly this call.
pub fn learn<R: crate::learn::par::Runner>(
    learner: &mut crate::learn::ppo::Learner<'_>,
    params: &mut [f32],
    shuffle: &mut Rng,
    storage: &mut Storage<'_>,
    progress: f32,
    runner: &mut R,
) -> Result<crate::learn::ppo::Stats, UpdateError> {
    let rollout = crate::learn::ppo::Rollout {
        obs: storage.obs,
        actions: storage.actions,
        logp: storage.logp,
        values: storage.values,
        advantages: storage.advantages,
        returns: storage.returns,
    };
    learner
        .update_with(params, &rollout, storage.indices, shuffle, progress, runner)
        .map_err(UpdateError::Learner)
}

/// One PPO update: every worker (worker `w` against `opponents[w]`, its arenas
/// `arenas[w * copies..]`) collects its rollout and GAE as a job on `runner`, then the
/// learner updates `params` over the merged rollout (its minibatch chunks on `runner` too).
/// The workers' tallies are written into `tallies` in worker order. The result depends on
/// the settings and the worker count, never on the runner.
#[allow(clippy::too_many_arguments)]
pub fn update<R: crate::learn::par::Runner>(
    settings: &Settings,
    learner: &mut crate::learn::ppo::Learner<'_>,
    params: &mut [f32],
    shuffle: &mut Rng,
    arenas: &mut [Arena],
    opponents: &[Opponent<'_>],
    storage: &mut Storage<'_>,
    tallies: &mut [Tally],
    progress: f32,
    runner: &mut R,
) -> Result<crate::learn::ppo::Stats, UpdateError> {
    let workers = opponents.len();
    let per = settings.copies;
    let shape = &settings.shape;
    if workers == 0 || per == 0 || arenas.len() != workers * per || tallies.len() != workers {
        return Err(UpdateError::Length);
    }
    let scr = scratch_len(shape, per);
    check_storage(storage, workers, per, scr)?;
    {
        let p: &[f32] = params;
        // Every buffer cut into the workers' parts: one job per worker, on the stack.
        let mut parts: heapless::Vec<Part<'_>, MAX_JOBS> = heapless::Vec::new();
        split_parts(storage, workers, per, scr, &mut parts)?;
        let mut jobs: heapless::Vec<Job<'_>, MAX_JOBS> = heapless::Vec::new();
        for (w, ((arenas, &opponent), part)) in
            arenas.chunks_mut(per).zip(opponents).zip(parts).enumerate()
        {
            let job = Job {
                worker: w as u32,
                arenas,
                part,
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
                &mut job.part,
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
    learn(learner, params, shuffle, storage, progress, runner)
}

/// One worker's part of a [`Storage`] ([`split_parts`] cuts them), or a worker's own
/// buffers when it runs apart from the learner ([`collect_part`]).
#[derive(Debug)]
pub struct Part<'a> {
    /// Its rollout.
    pub rollout: Rollout<'a>,
    /// Its advantages (one per sample).
    pub advantages: &'a mut [f32],
    /// Its value targets (one per sample).
    pub returns: &'a mut [f32],
    /// Its scratch ([`scratch_len`] values).
    pub scratch: &'a mut [f32],
}

/// Checks that `storage` holds `workers × per × horizon` samples for some horizon and
/// `scr` scratch values per worker; returns the sample count.
pub(crate) fn check_storage(
    storage: &Storage<'_>,
    workers: usize,
    per: usize,
    scr: usize,
) -> Result<usize, UpdateError> {
    let n = storage.logp.len();
    if workers == 0 || per == 0 || !n.is_multiple_of(workers * per) {
        return Err(UpdateError::Length);
    }
    let lens_ok = storage.obs.len() == n * OBS
        && storage.actions.len() == n * HEADS
        && [
            storage.values.len(),
            storage.rewards.len(),
            storage.final_values.len(),
            storage.advantages.len(),
            storage.returns.len(),
            storage.terminated.len(),
            storage.truncated.len(),
            storage.indices.len(),
        ]
        .iter()
        .all(|&l| l == n)
        && storage.last_values.len() == workers * per
        && storage.scratch.len() >= workers * scr;
    if lens_ok {
        Ok(n)
    } else {
        Err(UpdateError::Length)
    }
}

/// Cuts a checked [`Storage`] into the parts of `workers` workers of `per` copies
/// (worker after worker), `scr` scratch values each.
pub(crate) fn split_parts<'a>(
    storage: &'a mut Storage<'_>,
    workers: usize,
    per: usize,
    scr: usize,
    out: &mut heapless::Vec<Part<'a>, MAX_JOBS>,
) -> Result<(), UpdateError> {
    let n = check_storage(storage, workers, per, scr)?;
    let spw = n / workers;
    let mut o = storage.obs.chunks_mut(spw * OBS);
    let mut ac = storage.actions.chunks_mut(spw * HEADS);
    let mut lp = storage.logp.chunks_mut(spw);
    let mut va = storage.values.chunks_mut(spw);
    let mut rw = storage.rewards.chunks_mut(spw);
    let mut te = storage.terminated.chunks_mut(spw);
    let mut tr = storage.truncated.chunks_mut(spw);
    let mut fv = storage.final_values.chunks_mut(spw);
    let mut lv = storage.last_values.chunks_mut(per);
    let mut ad = storage.advantages.chunks_mut(spw);
    let mut re = storage.returns.chunks_mut(spw);
    let mut sc = storage.scratch.chunks_mut(scr);
    for _ in 0..workers {
        let (Some(obs), Some(actions), Some(logp), Some(values)) =
            (o.next(), ac.next(), lp.next(), va.next())
        else {
            return Err(UpdateError::Length);
        };
        let (Some(rewards), Some(terminated), Some(truncated), Some(final_values)) =
            (rw.next(), te.next(), tr.next(), fv.next())
        else {
            return Err(UpdateError::Length);
        };
        let (Some(last_values), Some(advantages), Some(returns), Some(scratch)) =
            (lv.next(), ad.next(), re.next(), sc.next())
        else {
            return Err(UpdateError::Length);
        };
        let part = Part {
            rollout: Rollout {
                obs,
                actions,
                logp,
                values,
                rewards,
                terminated,
                truncated,
                final_values,
                last_values,
            },
            advantages,
            returns,
            scratch,
        };
        if out.push(part).is_err() {
            return Err(UpdateError::Length);
        }
    }
    Ok(())
}

/// The most logical workers of one [`update`] (its jobs live on the stack).
pub const MAX_JOBS: usize = 256;

#[cfg(test)]
mod solo_tests {
    //! Arenas over one-agent environments (drills, the curriculum): what `pen train
    //! --drills` runs on.
    use super::*;
    use crate::pen::Preset;
    use crate::rng::Purpose;

    extern crate std;
    use std::vec;
    use std::vec::Vec;

    /// Collects `rollouts` rollouts of `horizon` steps on 2 curriculum copies (the second
    /// with the learner nominally on blue) and returns the rollout bits and the tally.
    fn run(rollouts: usize, horizon: usize) -> (Vec<u32>, Tally, [usize; 2]) {
        let shape = Shape::new(OBS as u16, &[8], OUTPUTS as u16).unwrap();
        let mut params = vec![0.0f32; shape.param_count()];
        mlp::init(&shape, &mut params, &mut Rng::stream(3, 0, Purpose::INIT)).unwrap();
        let env = pen::Env::new(pen::env::Config::curriculum(Preset::Default)).unwrap();
        let mut copies = vec![Arena::new(env.clone(), 0, 0, Bot::Atul); 2];
        let n = copies_of(&env, 3, 0, 2, Sides::Both, &Bot::Atul, &mut copies);
        assert_eq!(n, 2);
        let learners = [copies[0].learner(), copies[1].learner()];
        let s = horizon * 2;
        let (mut obs, mut actions) = (vec![0.0; s * OBS], vec![0u32; s * HEADS]);
        let (mut logp, mut values, mut rewards) = (vec![0.0; s], vec![0.0; s], vec![0.0; s]);
        let (mut term, mut trunc) = (vec![0u8; s], vec![0u8; s]);
        let (mut finals, mut last) = (vec![0.0; s], vec![0.0; 2]);
        let mut scratch = vec![0.0; scratch_len(&shape, 2)];
        let mut tally = Tally::default();
        let mut bits = Vec::new();
        for _ in 0..rollouts {
            let mut r = Rollout {
                obs: &mut obs,
                actions: &mut actions,
                logp: &mut logp,
                values: &mut values,
                rewards: &mut rewards,
                terminated: &mut term,
                truncated: &mut trunc,
                final_values: &mut finals,
                last_values: &mut last,
            };
            collect(
                &shape,
                &params,
                Opponent::Bot,
                &mut copies,
                &mut r,
                &mut scratch,
                &mut tally,
            )
            .unwrap();
            bits.extend(obs.iter().chain(&rewards).chain(&logp).map(|x| x.to_bits()));
            bits.extend(actions.iter().copied());
        }
        (bits, tally, learners)
    }

    #[test]
    fn drills_put_the_learner_on_red_and_finish_episodes_reproducibly() {
        let (a, tally, learners) = run(8, 64);
        assert_eq!(learners, [0, 0], "a drill has one agent, red");
        // Curriculum episodes last at most a few hundred ticks: 1,024 steps finish some.
        assert!(tally.games() > 0, "{tally:?}");
        assert_eq!(
            tally.games(),
            tally.wins[0] + tally.draws[0] + tally.losses[0]
        );
        let (b, tally_b, _) = run(8, 64);
        assert_eq!(a, b, "same seed, same bits");
        assert_eq!(tally, tally_b);
    }
}
