//! Elo ratings of Pen Football agents, the original's procedure (`reference/pen-football.md`
//! §15), with its side bias removed:
//!
//! 1. **Baseline tournament** (`run_baseline_tournament`): a round robin among the pool's
//!    players, `games` games per pair, K = 16, every player starting at 1,500 and every
//!    rating shifted after **each** game so that the pinned player (the `atul` bot) stays
//!    at 1,500.
//! 2. **Incremental rating** (`run_incremental_elo_tournament`): a run's saved policies in
//!    the order of their training steps; the first starts at 1,500, each later one at the
//!    previous one's rating; each plays `games` games against pool players drawn uniformly,
//!    K = 16, the pool's ratings updated too and re-pinned after every game.
//!
//! Differences from the original, on purpose: the round robin is played round by round
//! (every pair's game g before any pair's game g + 1; the original's order is not stated,
//! and pair after pair rated random and dummy above atul in a pool with strong networks),
//! sides alternate (game `g` puts the rated
//! player on red when `g` is even; the original always put it on red, and with blue
//! winning kick ties in `classic` that biased every rating), and winners are match results
//! (a goal, or the winner when a game is cut at `cap` ticks: the original's 500; unfinished
//! games are draws, as in the original).
//!
//! Games are seeded from (seed, player, game) and the opponents drawn from their own stream,
//! so a rating is reproducible; the games themselves do not depend on ratings, so they run
//! on threads and their results are applied in game order.

use super::agents::{Agent, Spec};
use anyhow::{Result, anyhow, bail};
use soccerlab_core::pen::{self, env::MatchResult};
use soccerlab_core::play;
use soccerlab_core::rating::{Elo, Score};
use soccerlab_core::rng::{Purpose, Rng, episode_seed};

/// The original's K in the baseline and incremental tournaments.
pub const K: f32 = 16.0;

/// Settings of a rating.
#[derive(Clone, Debug)]
pub struct Settings {
    /// Physics preset.
    pub preset: pen::Preset,
    /// Games per pair in the baseline tournament.
    pub pool_games: u32,
    /// Games per rated policy.
    pub games: u32,
    /// Games are cut here (the original: 500 ticks); unfinished = draw.
    pub cap: u32,
    /// Seed.
    pub seed: u64,
    /// Threads for the games (results do not depend on it).
    pub threads: usize,
}

/// A named player.
#[derive(Clone, Debug)]
pub struct Player {
    /// What the tables call it.
    pub name: String,
    /// Its agent.
    pub spec: Spec,
}

/// The pool after its round robin.
#[derive(Clone, Debug)]
pub struct Pool {
    /// The players, the pinned one first.
    pub players: Vec<Player>,
    /// Their ratings.
    pub ratings: Vec<f32>,
}

/// One rated policy of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Rated {
    /// The policy's training steps.
    pub steps: u64,
    /// Its rating after its games.
    pub rating: f32,
    /// Its score (win 1, draw ½) over its games.
    pub score: f32,
}

/// The score of `a` (red when `a_red`) against `b` in one game seeded `seed`.
fn game(
    cfg: pen::env::Config,
    a: &mut Agent,
    b: &mut Agent,
    a_red: bool,
    seed: u64,
) -> Result<Score> {
    let mut env = pen::Env::new(cfg).map_err(|e| anyhow!("{e}"))?;
    let g = if a_red {
        play::pen_game(&mut env, a, b, seed, |_, _| {})
    } else {
        play::pen_game(&mut env, b, a, seed, |_, _| {})
    }
    .map_err(|e| anyhow!("{e}"))?;
    Ok(match (g.result, a_red) {
        (MatchResult::Red, true) | (MatchResult::Blue, false) => Score::Win,
        (MatchResult::Draw, _) => Score::Draw,
        _ => Score::Loss,
    })
}

fn env_config(s: &Settings) -> pen::env::Config {
    let mut c = pen::env::Config::two_player(s.preset);
    c.match_cap = Some(s.cap);
    c
}

/// Plays `jobs` (a, b, a on red, seed) on `threads` threads; results in job order.
fn play_all(
    cfg: pen::env::Config,
    agents: &[Agent],
    jobs: &[Job],
    threads: usize,
) -> Result<Vec<Score>> {
    let mut out = vec![Score::Draw; jobs.len()];
    let threads = threads.clamp(1, jobs.len().max(1));
    let chunk = jobs.len().div_ceil(threads).max(1);
    let results: Vec<Result<()>> = std::thread::scope(|s| {
        let handles: Vec<_> = out
            .chunks_mut(chunk)
            .zip(jobs.chunks(chunk))
            .map(|(part, js)| {
                s.spawn(move || -> Result<()> {
                    for (o, &(a, b, a_red, seed)) in part.iter_mut().zip(js) {
                        let (mut x, mut y) = (agents[a].clone(), agents[b].clone());
                        *o = game(cfg, &mut x, &mut y, a_red, seed)?;
                    }
                    Ok(())
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(anyhow!("a game thread panicked")))
            })
            .collect()
    });
    for r in results {
        r?;
    }
    Ok(out)
}

/// One game of a tournament: players `a` and `b` (indices into the pool), `a` on red when
/// the flag is set, and the game's seed.
pub type Job = (usize, usize, bool, u64);

/// The baseline tournament's games for `players` players, in the order their results are
/// applied (module docs): round by round, every pair's game `g` before any pair's `g + 1`,
/// sides alternating.
pub fn baseline_jobs(players: usize, s: &Settings) -> Vec<Job> {
    let root = Rng::derive_seed(s.seed, 0x7001);
    let mut jobs = Vec::new();
    // Round by round: every pair plays its game g before any pair plays g + 1. With
    // sequential updates the order matters, and pair after pair (all of atul's games
    // first) let the first pairs' results be read against ratings that had not moved yet:
    // players who never meet the strong ones inherit their wins over the pinned bot
    // through the re-pinning shifts (random and dummy were rated above atul that way).
    for g in 0..s.pool_games {
        for a in 0..players {
            for b in a + 1..players {
                let k = jobs.len() as u64;
                jobs.push((a, b, g % 2 == 0, episode_seed(root, k)));
            }
        }
    }
    jobs
}

/// Plays `jobs` between the agents of `specs` under `s`'s preset and cap, on `s.threads`
/// threads; the scores (of each job's `a`) in job order. Any subset of a tournament's jobs
/// can be played anywhere (a game depends only on its job), which is what lets distributed
/// drivers play them as tasks.
pub fn play_jobs(specs: &[Spec], jobs: &[Job], s: &Settings) -> Result<Vec<Score>> {
    let agents: Vec<Agent> = specs.iter().map(Spec::load).collect::<Result<_>>()?;
    play_agent_jobs(&agents, jobs, s)
}

/// [`play_jobs`] between loaded agents (index = player).
pub fn play_agent_jobs(agents: &[Agent], jobs: &[Job], s: &Settings) -> Result<Vec<Score>> {
    if let Some(&(a, b, _, _)) = jobs
        .iter()
        .find(|j| j.0.max(j.1) >= agents.len() || j.0 == j.1)
    {
        bail!(
            "a game between players {a} and {b} of a pool of {}",
            agents.len()
        );
    }
    play_all(env_config(s), agents, jobs, s.threads)
}

/// The ratings of `players` players (all from 1,500, K = [`K`], player 0 pinned at
/// 1,500) after the results `scores` of `jobs`, applied in job order.
pub fn apply(players: usize, jobs: &[Job], scores: &[Score]) -> Result<Vec<f32>> {
    if jobs.len() != scores.len() {
        bail!("{} games and {} results", jobs.len(), scores.len());
    }
    let mut ratings = vec![soccerlab_core::rating::elo::BASE; players];
    let mut elo = Elo::new(&mut ratings, K, Some(0));
    for (&(a, b, _, _), &score) in jobs.iter().zip(scores) {
        elo.game(a, b, score).map_err(|e| anyhow!("{e}"))?;
    }
    Ok(ratings)
}

/// The baseline tournament (module docs): every pair plays `pool_games` games, sides
/// alternating; player 0 is pinned at 1,500. [`baseline_jobs`], [`play_jobs`], [`apply`].
pub fn baseline(players: Vec<Player>, s: &Settings) -> Result<Pool> {
    if players.len() < 2 {
        bail!("a pool needs at least two players");
    }
    let specs: Vec<Spec> = players.iter().map(|p| p.spec.clone()).collect();
    let jobs = baseline_jobs(players.len(), s);
    let scores = play_jobs(&specs, &jobs, s)?;
    let ratings = apply(players.len(), &jobs, &scores)?;
    Ok(Pool { players, ratings })
}

/// The incremental rating (module docs) one policy at a time, for drivers that rate
/// policies as they appear (a league's snapshots, on Ray): [`Incremental::jobs`] gives a
/// policy's games, which depend only on the seed, the run's tag and the policy's place in
/// the order, so they can be played anywhere and before the previous policy is rated;
/// [`Incremental::apply`] rates the policies in order from their games' results.
/// [`incremental`] is exactly these two, policy after policy.
#[derive(Clone, Debug)]
pub struct Incremental {
    root: u64,
    pick: Rng,
    games: u32,
    /// Policies whose games were drawn.
    drawn: u64,
    /// Policies rated.
    rated: u64,
    /// The last rated policy's rating (where the next one starts).
    prev: f32,
    /// The pool's ratings, moving with every applied game.
    pub pool: Vec<f32>,
}

impl Incremental {
    /// Starts rating a run's policies (`tag` names the run in the seed) against a pool
    /// rated `pool`, `s.games` games per policy.
    pub fn new(pool: Vec<f32>, s: &Settings, tag: u64) -> Result<Incremental> {
        if pool.is_empty() {
            bail!("an incremental rating needs a pool of at least one player");
        }
        let root = Rng::derive_seed(s.seed, tag);
        Ok(Incremental {
            root,
            pick: Rng::stream(root, 0, Purpose::EPISODE),
            games: s.games,
            drawn: 0,
            rated: 0,
            prev: soccerlab_core::rating::elo::BASE,
            pool,
        })
    }

    /// The next policy's games: player `pool.len()` (the policy) against pool players
    /// drawn uniformly, sides alternating.
    pub fn jobs(&mut self) -> Vec<Job> {
        let n_pool = self.pool.len();
        let i = self.drawn;
        self.drawn += 1;
        (0..self.games)
            .map(|g| {
                let opp = self.pick.below(n_pool as u32) as usize;
                let seed = episode_seed(Rng::derive_seed(self.root, i + 1), g as u64);
                (n_pool, opp, g % 2 == 0, seed)
            })
            .collect()
    }

    /// Rates the next policy in order (trained for `steps`) from the results `scores` of
    /// the `jobs` [`Incremental::jobs`] gave it; the pool's ratings move too.
    pub fn apply(&mut self, steps: u64, jobs: &[Job], scores: &[Score]) -> Result<Rated> {
        let me = self.pool.len();
        if self.rated >= self.drawn {
            bail!("a policy rated before its games were drawn");
        }
        if jobs.len() != scores.len() || jobs.len() != self.games as usize {
            bail!(
                "{} games and {} results for a policy that plays {}",
                jobs.len(),
                scores.len(),
                self.games
            );
        }
        if jobs.iter().any(|j| j.0 != me || j.1 >= me) {
            bail!("the games are not a policy's against a pool of {me}");
        }
        let mut ratings = self.pool.clone();
        ratings.push(self.prev);
        let mut elo = Elo::new(&mut ratings, K, Some(0));
        let mut points = 0.0f32;
        for (&(a, b, _, _), &score) in jobs.iter().zip(scores) {
            elo.game(a, b, score).map_err(|e| anyhow!("{e}"))?;
            points += score.value();
        }
        self.prev = ratings[me];
        self.pool.copy_from_slice(&ratings[..me]);
        self.rated += 1;
        Ok(Rated {
            steps,
            rating: self.prev,
            score: points / self.games.max(1) as f32,
        })
    }
}

/// Rates `policies` (a run's, in training order: (steps, agent)) incrementally against the
/// pool (module docs); the pool's ratings move too. `tag` names the run in the seed, so two
/// runs rated against the same pool play different games.
pub fn incremental(
    pool: &mut Pool,
    policies: &[(u64, Spec)],
    s: &Settings,
    tag: u64,
) -> Result<Vec<Rated>> {
    let mut agents: Vec<Agent> = pool
        .players
        .iter()
        .map(|p| p.spec.load())
        .collect::<Result<_>>()?;
    let n_pool = agents.len();
    let mut rating = Incremental::new(pool.ratings.clone(), s, tag)?;
    let mut out = Vec::with_capacity(policies.len());
    for (steps, spec) in policies {
        agents.truncate(n_pool);
        agents.push(spec.load()?);
        let jobs = rating.jobs();
        let scores = play_all(env_config(s), &agents, &jobs, s.threads)?;
        out.push(rating.apply(*steps, &jobs, &scores)?);
    }
    pool.ratings.copy_from_slice(&rating.pool);
    Ok(out)
}

/// A run folder's saved policies (`policies/step-N.slpol`) in training order.
pub fn run_policies(dir: &std::path::Path) -> Result<Vec<(u64, Spec)>> {
    let pdir = dir.join("policies");
    let rd = std::fs::read_dir(&pdir).map_err(|e| {
        anyhow!(
            "reading {}: {e} (is {} a pen train run folder?)",
            pdir.display(),
            dir.display()
        )
    })?;
    let mut out = Vec::new();
    for entry in rd {
        let p = entry
            .map_err(|e| anyhow!("reading {}: {e}", pdir.display()))?
            .path();
        let Some(stem) = p.file_name().and_then(|n| n.to_str()) else {
            continue;
        };
        let Some(n) = stem
            .strip_prefix("step-")
            .and_then(|r| r.strip_suffix(".slpol"))
            .and_then(|n| n.parse::<u64>().ok())
        else {
            continue;
        };
        out.push((
            n,
            Spec::Net {
                path: p,
                sample: true,
            },
        ));
    }
    if out.is_empty() {
        bail!("{} holds no saved policies (step-N.slpol)", pdir.display());
    }
    out.sort_by_key(|(n, _)| *n);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// atul beats dummy and random (it wins every game against dummy and most against
    /// random), so a pool of the three rates it highest, pinned at 1,500.
    #[test]
    fn the_baseline_pool_rates_atul_above_the_bots_it_beats() {
        let players = ["atul", "random", "dummy"]
            .iter()
            .map(|n| Player {
                name: n.to_string(),
                spec: n.parse().unwrap(),
            })
            .collect();
        let s = Settings {
            preset: pen::Preset::Default,
            pool_games: 40,
            games: 0,
            cap: 500,
            seed: 1,
            threads: 2,
        };
        let pool = baseline(players, &s).unwrap();
        assert_eq!(pool.ratings[0], 1500.0);
        assert!(
            pool.ratings[1] < 1500.0 && pool.ratings[2] < 1500.0,
            "{:?}",
            pool.ratings
        );
        let again = baseline(pool.players.clone(), &Settings { threads: 1, ..s }).unwrap();
        assert_eq!(again.ratings, pool.ratings, "threads change nothing");
    }
}
