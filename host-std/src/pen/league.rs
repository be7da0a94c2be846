//! A Pen Football run's training league as a value of its own: the opponent pool (the
//! core's [`soccerlab_core::rating::league`] entries and the snapshots' parameters) and
//! the league's random stream, with the three things a run does with them — draw every
//! worker's opponent, record the games played against snapshots, add a snapshot when one is
//! due (`reference/pen-football.md` §14).
//!
//! The single-process driver ([`super::train::drive`]) runs these on the league inside its
//! [`RunState`] ([`LeagueMut::of_run`]). A distributed driver may hand the league out to a
//! process of its own (`soccerlab.ray`'s league actor): [`LeagueState::take`] moves it out
//! of the run, [`LeagueState::put`] back in (checked against the run's configuration).
//! Because the same functions run on the same values in the same order, a run whose league
//! lives elsewhere ends with the same checkpoint bytes.
//!
//! The order per update is fixed: opponents drawn in worker order before the rollouts;
//! after the learner's update, every worker's finished games against its snapshot (wins,
//! then draws, then losses of each worker, in worker order), then the snapshot when the
//! update's steps crossed a multiple of `snapshot_every`.

use super::train::{Pool, Resolved, RunConfig, RunState};
use crate::checkpoint;
use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};
use soccerlab_core::rating::Score;
use soccerlab_core::rating::league::{Choice, Entry, League};
use soccerlab_core::rng::{Purpose, Rng};
use soccerlab_core::train::pen::Tally;

/// Kind tag of a league's frame ([`LeagueState::encode`]): a transport frame between a
/// run and the process holding its league, not a file of its own (a run's checkpoint
/// holds its league).
pub const KIND: [u8; 4] = *b"PNLG";

/// A run's league, apart from the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LeagueState {
    /// The pool.
    pub pool: Pool,
    /// The league's stream (a run's `league_rng`).
    pub rng: Rng,
}

/// The league in place: a run's fields or a [`LeagueState`]'s.
pub struct LeagueMut<'a> {
    /// The pool.
    pub pool: &'a mut Pool,
    /// The league's stream.
    pub rng: &'a mut Rng,
}

/// The pool's capacity under a configuration: `pool` with a league, else 0.
fn capacity(config: &RunConfig, r: &Resolved) -> usize {
    if r.sampling.is_some() {
        config.pool as usize
    } else {
        0
    }
}

/// An empty pool of the configuration's capacity.
pub(crate) fn empty_pool(config: &RunConfig, r: &Resolved) -> Pool {
    Pool {
        entries: vec![Entry::default(); capacity(config, r)],
        len: 0,
        head: 0,
        snapshots: Vec::new(),
    }
}

/// Whether `pool` can belong to a run of `config` whose networks hold `params` values.
pub(crate) fn pool_fits(pool: &Pool, config: &RunConfig, r: &Resolved, params: usize) -> bool {
    let cap = capacity(config, r);
    pool.entries.len() == cap
        && pool.len <= cap
        && pool.snapshots.len() == pool.len
        && pool.snapshots.iter().all(|s| s.len() == params)
        && (cap == 0 || pool.head < cap)
        && (pool.len == cap || pool.head == pool.len)
}

impl LeagueState {
    /// The league of a fresh run of `config` (what [`RunState::new`] starts with).
    pub fn fresh(config: &RunConfig) -> Result<LeagueState> {
        let r = config.resolve()?;
        Ok(LeagueState {
            pool: empty_pool(config, &r),
            rng: Rng::stream(config.seed, 1, Purpose::EXPLORE),
        })
    }

    /// Moves the league out of `state`, which keeps an empty pool of the same capacity
    /// (and its stream as it stood: both are replaced by [`LeagueState::put`]).
    pub fn take(state: &mut RunState) -> Result<LeagueState> {
        let r = state.validate()?;
        let pool = std::mem::replace(&mut state.pool, empty_pool(&state.config, &r));
        Ok(LeagueState {
            pool,
            rng: state.league_rng.clone(),
        })
    }

    /// Puts the league back into `state`, checked against its configuration.
    pub fn put(self, state: &mut RunState) -> Result<()> {
        self.check(&state.config)?;
        state.pool = self.pool;
        state.league_rng = self.rng;
        Ok(())
    }

    /// Checks the league against a run configuration (capacity, held slots, network size,
    /// stream).
    pub fn check(&self, config: &RunConfig) -> Result<Resolved> {
        let r = config.resolve()?;
        if !self.rng.is_valid() {
            bail!("the league holds an impossible (all-zero) random stream");
        }
        if !pool_fits(&self.pool, config, &r, r.param_count()) {
            bail!(
                "the league's pool does not fit the run's configuration (capacity {}, networks of {} values)",
                capacity(config, &r),
                r.param_count()
            );
        }
        Ok(r)
    }

    /// The league in place, for the operations of [`LeagueMut`].
    pub fn as_mut(&mut self) -> LeagueMut<'_> {
        LeagueMut {
            pool: &mut self.pool,
            rng: &mut self.rng,
        }
    }

    /// The checksummed frame a host moves between processes.
    pub fn encode(&self) -> Result<Vec<u8>> {
        checkpoint::encode(KIND, self)
    }

    /// Reads a frame written by [`LeagueState::encode`] (check it with
    /// [`LeagueState::check`]).
    pub fn decode(bytes: &[u8]) -> Result<LeagueState> {
        checkpoint::decode(bytes, KIND, "the league")
    }

    /// The parameters of the snapshot a choice names: `None` for the baseline bot, the
    /// learner's `params` for self-play.
    pub fn opponent<'a>(&'a self, choice: Choice, params: &'a [f32]) -> Option<&'a [f32]> {
        match choice {
            Choice::Empty => None,
            Choice::SelfPlay => Some(params),
            Choice::Slot(k) => self.pool.snapshots.get(k).map(Vec::as_slice),
        }
    }
}

impl<'a> LeagueMut<'a> {
    /// A run's league in place.
    pub fn of_run(state: &'a mut RunState) -> LeagueMut<'a> {
        LeagueMut {
            pool: &mut state.pool,
            rng: &mut state.league_rng,
        }
    }

    /// Runs `f` on the core's view of the pool (`None` without a league).
    fn with_core<T>(
        &mut self,
        config: &RunConfig,
        r: &Resolved,
        f: impl FnOnce(&mut League<'_>, &mut Rng) -> T,
    ) -> Option<T> {
        let s = r.sampling?;
        let mut entries = std::mem::take(&mut self.pool.entries);
        let out = League::restore(
            &mut entries,
            self.pool.len,
            self.pool.head,
            config.window,
            s,
        )
        .map(|mut l| {
            let out = f(&mut l, self.rng);
            (out, l.len(), l.head())
        });
        self.pool.entries = entries;
        out.map(|(out, len, head)| {
            self.pool.len = len;
            self.pool.head = head;
            out
        })
    }

    /// Draws the opponent of the next rollout or game (the baseline bot, [`Choice::Empty`],
    /// without a league).
    pub fn draw(&mut self, config: &RunConfig, r: &Resolved) -> Choice {
        self.with_core(config, r, |l, rng| l.sample(rng))
            .unwrap_or(Choice::Empty)
    }

    /// Every worker's opponent of the next update, drawn in worker order.
    pub fn plan(&mut self, config: &RunConfig, r: &Resolved) -> Vec<Choice> {
        (0..config.workers).map(|_| self.draw(config, r)).collect()
    }

    /// Records the finished games of `t`, played against the snapshot in `slot`: wins,
    /// then draws, then losses.
    pub fn record(&mut self, config: &RunConfig, r: &Resolved, slot: usize, t: &Tally) {
        self.with_core(config, r, |l, _| {
            for (n, score) in [
                (t.wins[0] + t.wins[1], Score::Win),
                (t.draws[0] + t.draws[1], Score::Draw),
                (t.losses[0] + t.losses[1], Score::Loss),
            ] {
                for _ in 0..n {
                    l.record(slot, score);
                }
            }
        });
    }

    /// Adds `params` (the learner at `steps`) as a snapshot when the steps from `before`
    /// to `steps` crossed a multiple of `snapshot_every`; returns the slot it took.
    pub fn maybe_snapshot(
        &mut self,
        config: &RunConfig,
        r: &Resolved,
        before: u64,
        steps: u64,
        params: &[f32],
    ) -> Option<usize> {
        let every = config.snapshot_every;
        if every == 0 || steps / every <= before / every {
            return None;
        }
        let (slot, _) = self.with_core(config, r, |l, _| l.push(steps))??;
        let snapshots = &mut self.pool.snapshots;
        if slot < snapshots.len() {
            snapshots[slot] = params.to_vec();
        } else {
            snapshots.push(params.to_vec());
        }
        Some(slot)
    }

    /// The league's part of the end of a PPO update: every worker's games against its
    /// snapshot recorded in worker order (`choices` and `tallies` one per worker), then the
    /// snapshot of the new `params` when one is due (`steps` the run's steps after the
    /// update). Returns the snapshot's slot.
    pub fn finish_update(
        &mut self,
        config: &RunConfig,
        r: &Resolved,
        choices: &[Choice],
        tallies: &[Tally],
        steps: u64,
        params: &[f32],
    ) -> Result<Option<usize>> {
        let workers = config.workers as usize;
        if choices.len() != workers || tallies.len() != workers {
            bail!(
                "{} opponents and {} tallies for a run of {workers} workers",
                choices.len(),
                tallies.len()
            );
        }
        if params.len() != r.param_count() {
            bail!(
                "the parameters hold {} values, the run's network {}",
                params.len(),
                r.param_count()
            );
        }
        if let Some(k) = choices.iter().find_map(|c| match *c {
            Choice::Slot(k) if k >= self.pool.len => Some(k),
            _ => None,
        }) {
            bail!(
                "an opponent in slot {k}, but the pool holds {}",
                self.pool.len
            );
        }
        let samples = config.samples();
        if steps < samples {
            bail!("{steps} steps after an update of {samples} samples");
        }
        for (choice, t) in choices.iter().zip(tallies) {
            if let Choice::Slot(k) = *choice {
                self.record(config, r, k, t);
            }
        }
        Ok(self.maybe_snapshot(config, r, steps - samples, steps, params))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pen::train::{self, LeagueKind, Silent};

    fn tiny() -> RunConfig {
        RunConfig {
            hidden: vec![8],
            workers: 3,
            copies: 2,
            horizon: 16,
            epochs: 1,
            minibatch: 48,
            steps: 6 * 96,
            league: LeagueKind::Pfsp,
            pool: 2,
            snapshot_every: 96,
            max_ticks: 30,
            eval_games: 0,
            seed: 3,
            ..RunConfig::default()
        }
    }

    #[test]
    fn a_league_taken_out_and_put_back_is_the_same_league() {
        let config = tiny();
        let mut state = RunState::new(&config).unwrap();
        train::drive(&mut state, 1, Some(3), &mut Silent).unwrap();
        let before = (state.pool.clone(), state.league_rng.clone());
        assert!(state.pool.len > 0, "snapshots were taken");
        let league = LeagueState::take(&mut state).unwrap();
        assert_eq!(state.pool.len, 0, "the run keeps an empty pool");
        state.validate().unwrap();
        let bytes = league.encode().unwrap();
        LeagueState::decode(&bytes)
            .unwrap()
            .put(&mut state)
            .unwrap();
        assert_eq!((state.pool.clone(), state.league_rng.clone()), before);
    }

    #[test]
    fn a_league_of_another_configuration_is_refused_by_name() {
        let mut league = LeagueState::fresh(&tiny()).unwrap();
        let other = RunConfig { pool: 5, ..tiny() };
        let e = league.check(&other).unwrap_err().to_string();
        assert!(e.contains("does not fit"), "{e}");
        let r = tiny().resolve().unwrap();
        let e = league
            .as_mut()
            .finish_update(
                &tiny(),
                &r,
                &[Choice::Slot(1), Choice::Empty, Choice::Empty],
                &[Tally::default(); 3],
                96,
                &vec![0.0; r.param_count()],
            )
            .unwrap_err()
            .to_string();
        assert!(e.contains("slot 1"), "{e}");
        assert!(LeagueState::decode(b"not a frame").is_err());
    }
}
