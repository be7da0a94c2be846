//! Threads for the core's data-parallel jobs: [`Threads`] implements
//! [`soccerlab_core::learn::par::Runner`] over `std::thread::scope`.
//!
//! The core's learners cut a batch into a number of chunks fixed by their configuration,
//! one job each, and read the results back from the jobs in chunk order (see
//! `soccerlab_core::learn::par`), so the result is the same for any number of threads
//! (tested here with 1, 2 and 3 threads against the core's sequential runner).
//!
//! # How the jobs are dealt
//!
//! With `t` threads and `n` jobs, `w = min(t, n)` workers each take one contiguous block
//! of jobs, cut by the core's chunk rule (`par::chunk(n, w, i)`: in job order, sizes
//! differing by at most one, the longer blocks first), block 0 run by the calling thread
//! and blocks 1, 2, … by one scoped thread each, spawned for this call and joined before
//! [`Runner::run`] returns. With one worker (one thread, or one job) nothing
//! is spawned. A panic in a job propagates out of `run` once every worker has stopped.
//!
//! # Why no persistent pool
//!
//! A pool of threads kept across calls would save the spawn (measured on the 2-core
//! development VM: 50–80 µs for one spawn and join in the quietest windows, 200–500 µs when
//! the machine is busy, against 10–15 µs for a round trip to a parked thread through a
//! channel). But the jobs borrow the learner's workspace and the caller's parameters for
//! one call only, and handing such borrows to threads that outlive the call is exactly what
//! safe Rust cannot express (scoped pools do it with `unsafe`); the core is
//! `#![forbid(unsafe_code)]` and so is this crate's way of working. The scoped spawn is
//! what the benchmark (`soccerlab bench --only mlp`) measures, spawn included.

use soccerlab_core::learn::par::{self, Runner};

/// A runner over a fixed number of threads, the calling thread included (module docs).
///
/// ```
/// use soccerlab_core::learn::par::{self, Runner};
/// use soccerlab_std::exec::Threads;
/// let mut jobs = [1u64, 2, 3, 4, 5];
/// Threads::new(2).run(&mut jobs, |j| *j *= 10);
/// assert_eq!(jobs, [10, 20, 30, 40, 50]);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Threads {
    threads: usize,
}

impl Threads {
    /// `threads` threads (0 counts as 1): the calling thread and `threads − 1` spawned ones.
    pub fn new(threads: usize) -> Threads {
        Threads {
            threads: threads.max(1),
        }
    }

    /// The number of threads.
    pub fn threads(&self) -> usize {
        self.threads
    }
}

impl Runner for Threads {
    fn run<J: Send, F: Fn(&mut J) + Sync>(&mut self, jobs: &mut [J], f: F) {
        let workers = self.threads.min(jobs.len());
        if workers <= 1 {
            jobs.iter_mut().for_each(&f);
            return;
        }
        let n = jobs.len();
        let f = &f;
        std::thread::scope(|s| {
            let (mine, mut rest) = jobs.split_at_mut(par::chunk(n, workers, 0).len());
            for w in 1..workers {
                let (theirs, tail) =
                    core::mem::take(&mut rest).split_at_mut(par::chunk(n, workers, w).len());
                rest = tail;
                s.spawn(move || theirs.iter_mut().for_each(f));
            }
            mine.iter_mut().for_each(f);
        });
    }
}

/// `f` of every item on up to `threads` threads (0 counts as 1), for jobs of uneven cost
/// (whole games, whole agents' evaluations): the items are handed out one at a time as
/// threads free up, and the results come back in item order, whatever the threads. A panic
/// in `f` propagates once every thread has stopped.
pub fn map_in_order<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    f: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    let threads = threads.clamp(1, items.len().max(1));
    if threads == 1 {
        return items.iter().map(f).collect();
    }
    let next = std::sync::atomic::AtomicUsize::new(0);
    let slots: Vec<std::sync::Mutex<Option<R>>> =
        items.iter().map(|_| Default::default()).collect();
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(item) = items.get(i) else { break };
                    let r = f(item);
                    *slots[i].lock().expect("another job panicked") = Some(r);
                }
            });
        }
    });
    slots
        .into_iter()
        .map(|m| {
            m.into_inner()
                .expect("another job panicked")
                .expect("every item ran")
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use soccerlab_core::learn::adam::{self, Adam};
    use soccerlab_core::learn::par::Sequential;
    use soccerlab_core::learn::{ppo, reinforce};
    use soccerlab_core::policy::{dist::Heads, mlp};
    use soccerlab_core::rng::{Purpose, Rng};
    use soccerlab_core::trace::Fnv64;

    #[test]
    fn map_in_order_returns_every_result_in_item_order_whatever_the_threads() {
        let items: Vec<u64> = (0..23).collect();
        let want: Vec<u64> = items.iter().map(|i| i * i + 1).collect();
        for threads in 0..5 {
            // Uneven costs, so later items can finish first.
            let got = map_in_order(&items, threads, |&i| {
                std::thread::sleep(std::time::Duration::from_micros((23 - i) * 50));
                i * i + 1
            });
            assert_eq!(got, want, "{threads} threads");
        }
        assert!(map_in_order(&[] as &[u64], 3, |&i| i).is_empty());
    }

    #[test]
    fn every_job_runs_once_whatever_the_threads() {
        for threads in 0..6 {
            for n in 0..9 {
                let mut jobs: Vec<(usize, u32, Option<std::thread::ThreadId>)> =
                    (0..n).map(|i| (i, 0, None)).collect();
                Threads::new(threads).run(&mut jobs, |j| {
                    j.1 += 1;
                    j.2 = Some(std::thread::current().id());
                });
                assert!(jobs.iter().enumerate().all(|(i, j)| j.0 == i && j.1 == 1));
                // Block 0 runs on the calling thread.
                if n > 0 {
                    assert_eq!(jobs[0].2, Some(std::thread::current().id()));
                }
                let mut ids: Vec<_> = jobs.iter().filter_map(|j| j.2).collect();
                ids.dedup();
                assert_eq!(ids.len(), threads.max(1).min(n));
            }
        }
    }

    /// A PPO run on Pen's network shape (smaller layers) with every option on: the digest
    /// of every update's statistics, the parameters and the moments.
    fn ppo_digest(chunks: u32, runner: &mut impl Runner) -> u64 {
        let shape = mlp::Shape::new(12, &[32, 32], 7).unwrap();
        let heads = Heads::PEN;
        let cfg = ppo::Config {
            epochs: 2,
            minibatch: 64,
            normalize_advantages: true,
            clip_value: Some(0.2),
            max_grad_norm: Some(0.5),
            chunks,
            ..ppo::Config::PEN
        };
        let count = shape.param_count();
        let mut params = vec![0f32; count];
        mlp::init(&shape, &mut params, &mut Rng::stream(7, 0, Purpose::INIT)).unwrap();
        // 261 samples: minibatches of 64 × 4 and 5 (in 6 chunks: 1, 1, 1, 1, 1, 0).
        let n = 261;
        let mut rng = Rng::from_seed(3);
        let obs: Vec<f32> = (0..n * 12).map(|_| rng.unit_f32() * 2.0 - 1.0).collect();
        let (mut actions, mut logp, mut values) = (Vec::new(), Vec::new(), Vec::new());
        let mut y = [0f32; 7];
        for row in obs.chunks_exact(12) {
            mlp::forward_one(&shape, &params, row, &mut y).unwrap();
            let (a, lp) = heads.sample(&y[..6], &mut rng).unwrap();
            actions.extend_from_slice(&a[..3]);
            logp.push(lp);
            values.push(y[6]);
        }
        let advantages: Vec<f32> = (0..n).map(|_| rng.unit_f32() * 2.0 - 1.0).collect();
        let returns: Vec<f32> = values.iter().zip(&advantages).map(|(v, a)| v + a).collect();
        let rollout = ppo::Rollout {
            obs: &obs,
            actions: &actions,
            logp: &logp,
            values: &values,
            advantages: &advantages,
            returns: &returns,
        };
        let (mut m, mut v) = (vec![0f32; count], vec![0f32; count]);
        let mut work = vec![0f32; ppo::workspace_len(&shape, 64, chunks as usize)];
        let opt = Adam::new(adam::Config::TORCH, &mut m, &mut v).unwrap();
        let mut learner = ppo::Learner::new(cfg, shape, heads, opt, &mut work).unwrap();
        let mut indices = vec![0u32; n];
        let mut h = Fnv64::new();
        for update in 0..2 {
            let s = learner
                .update_with(
                    &mut params,
                    &rollout,
                    &mut indices,
                    &mut rng,
                    update as f32 / 2.0,
                    runner,
                )
                .unwrap();
            for x in [
                s.policy_loss,
                s.value_loss,
                s.entropy,
                s.approx_kl,
                s.grad_norm,
            ] {
                h.f32(x);
            }
        }
        h.f32s(&params);
        h.f32s(learner.adam().m());
        h.f32s(learner.adam().v());
        h.finish()
    }

    #[test]
    fn ppo_on_threads_has_the_sequential_bits() {
        for chunks in [1u32, 2, 3, 6] {
            let want = ppo_digest(chunks, &mut Sequential);
            for threads in [1, 2, 3] {
                assert_eq!(
                    ppo_digest(chunks, &mut Threads::new(threads)),
                    want,
                    "{chunks} chunks on {threads} threads"
                );
            }
        }
        assert_ne!(
            ppo_digest(1, &mut Sequential),
            ppo_digest(2, &mut Sequential)
        );
    }

    fn reinforce_digest(chunks: u32, runner: &mut impl Runner) -> u64 {
        let shape = mlp::Shape::new(12, &[32, 32], 6).unwrap();
        let heads = Heads::new(&[2, 2, 2], false).unwrap();
        let count = shape.param_count();
        let mut params = vec![0f32; count];
        mlp::init(&shape, &mut params, &mut Rng::stream(8, 0, Purpose::INIT)).unwrap();
        let cfg = reinforce::Config {
            chunk: 16,
            chunks,
            max_grad_norm: Some(1.0),
            lr: 1e-3,
            ..reinforce::Config::PEN
        };
        let t = 150;
        let mut rng = Rng::from_seed(4);
        let (mut m, mut v) = (vec![0f32; count], vec![0f32; count]);
        let mut work = vec![0f32; reinforce::workspace_len(&shape, 16, t, chunks as usize)];
        let opt = Adam::new(adam::Config::TORCH, &mut m, &mut v).unwrap();
        let mut learner = reinforce::Learner::new(cfg, shape, heads, opt, &mut work).unwrap();
        let mut h = Fnv64::new();
        for _ in 0..3 {
            let obs: Vec<f32> = (0..t * 12).map(|_| rng.unit_f32() * 2.0 - 1.0).collect();
            let actions: Vec<u32> = (0..t * 3).map(|_| rng.below(2)).collect();
            let rewards: Vec<f32> = (0..t).map(|_| rng.unit_f32() - 0.4).collect();
            let ep = reinforce::Episode {
                obs: &obs,
                actions: &actions,
                rewards: &rewards,
            };
            let s = learner.update_with(&mut params, &ep, runner).unwrap();
            h.f32(s.loss);
            h.f32(s.grad_norm);
        }
        h.f32s(&params);
        h.f32s(learner.adam().m());
        h.finish()
    }

    #[test]
    fn reinforce_on_threads_has_the_sequential_bits() {
        for chunks in [1u32, 2, 3] {
            let want = reinforce_digest(chunks, &mut Sequential);
            for threads in [1, 2, 3] {
                assert_eq!(
                    reinforce_digest(chunks, &mut Threads::new(threads)),
                    want,
                    "{chunks} chunks on {threads} threads"
                );
            }
        }
    }
}
