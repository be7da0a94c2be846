//! Data-parallel jobs for the learners, without threads: the core cuts a batch into
//! independent jobs and hands them to a [`Runner`], which the host implements over its
//! threads (soccerlab-std's `exec::Threads`) and the core implements in order
//! ([`Sequential`]).
//!
//! # The contract that keeps the bits
//!
//! Every job holds its own data — disjoint `&mut` slices of the learner's workspace and its
//! place in the batch — and the job function reads only shared `&` inputs besides it. The
//! learner builds the jobs, calls [`Runner::run`] once, then reads the results back **from
//! the jobs, in job order** (gradients summed chunk 0 + chunk 1 + …, statistics likewise).
//! So a runner may call the function on the jobs in any order, on any thread, several at
//! once: the learner's result depends on how many chunks its configuration asks for,
//! never on the runner or the number of threads (tested with runners that run the jobs in
//! reverse and interleaved orders, and in soccerlab-std with 1, 2 and 3 threads).
//!
//! # The chunk rule
//!
//! [`chunk`]: `rows` rows cut into `chunks` contiguous chunks, in row order, the first
//! `rows % chunks` of them one row longer than the others: chunk `c` has
//! `q + (c < r)` rows and starts at `c·q + min(c, r)`, with `q = rows / chunks`,
//! `r = rows % chunks`. When `rows < chunks` the last `chunks − rows` chunks are empty
//! (they compute nothing and add nothing). Every chunk fits [`capacity`] rows,
//! `⌈rows / chunks⌉`.

use core::ops::Range;

/// Most chunks a learner cuts a batch into (the jobs live in a fixed array on the stack).
pub const MAX_CHUNKS: usize = 64;

/// Runs a learner's jobs.
///
/// `run` calls `f` exactly once on every job before it returns, in any order, on any
/// threads (module docs: the results are in the jobs, so neither changes a bit). A panic
/// in `f` may propagate out of `run`.
pub trait Runner {
    /// Calls `f(job)` once for every job of `jobs`.
    fn run<J: Send, F: Fn(&mut J) + Sync>(&mut self, jobs: &mut [J], f: F);
}

/// Runs the jobs one after the other on the calling thread, in job order.
///
/// ```
/// use soccerlab_core::learn::par::{Runner, Sequential};
/// let mut jobs = [1, 2, 3];
/// Sequential.run(&mut jobs, |j| *j *= 10);
/// assert_eq!(jobs, [10, 20, 30]);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Sequential;

impl Runner for Sequential {
    fn run<J: Send, F: Fn(&mut J) + Sync>(&mut self, jobs: &mut [J], f: F) {
        for job in jobs {
            f(job);
        }
    }
}

impl<R: Runner> Runner for &mut R {
    fn run<J: Send, F: Fn(&mut J) + Sync>(&mut self, jobs: &mut [J], f: F) {
        (**self).run(jobs, f)
    }
}

/// The rows of chunk `c` when `rows` rows are cut into `chunks` chunks (module docs); an
/// empty range past the end or for `chunks` 0.
///
/// ```
/// use soccerlab_core::learn::par::chunk;
/// // 10 rows in 4 chunks: 3, 3, 2, 2.
/// let cuts: Vec<_> = (0..4).map(|c| chunk(10, 4, c)).collect();
/// assert_eq!(cuts, [0..3, 3..6, 6..8, 8..10]);
/// // 2 rows in 4 chunks: 1, 1, 0, 0.
/// assert_eq!(chunk(2, 4, 1), 1..2);
/// assert!(chunk(2, 4, 2).is_empty() && chunk(2, 4, 3).is_empty());
/// ```
pub fn chunk(rows: usize, chunks: usize, c: usize) -> Range<usize> {
    if chunks == 0 || c >= chunks {
        return rows..rows;
    }
    let (q, r) = (rows / chunks, rows % chunks);
    let start = c * q + c.min(r);
    start..start + q + usize::from(c < r)
}

/// Rows of the longest chunk, `⌈rows / chunks⌉` (`rows` for `chunks` 0).
///
/// ```
/// assert_eq!(soccerlab_core::learn::par::capacity(256, 3), 86);
/// ```
pub fn capacity(rows: usize, chunks: usize) -> usize {
    if chunks == 0 {
        rows
    } else {
        rows.div_ceil(chunks)
    }
}

/// `dst[i] += src[i]` for every `i` (the chunk-order sum of gradients).
pub fn add_into(dst: &mut [f32], src: &[f32]) {
    for (d, &s) in dst.iter_mut().zip(src) {
        *d += s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_tile_the_rows_in_order_and_differ_by_at_most_one() {
        for rows in 0..40 {
            for chunks in 1..12 {
                let mut next = 0;
                let (mut lo, mut hi) = (usize::MAX, 0);
                for c in 0..chunks {
                    let r = chunk(rows, chunks, c);
                    assert_eq!(r.start, next);
                    assert!(r.len() <= capacity(rows, chunks));
                    lo = lo.min(r.len());
                    hi = hi.max(r.len());
                    next = r.end;
                }
                assert_eq!(next, rows);
                assert!(hi - lo <= 1);
                assert!(chunk(rows, chunks, chunks).is_empty());
            }
        }
        assert_eq!(chunk(5, 1, 0), 0..5);
    }
}
