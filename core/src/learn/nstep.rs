//! n-step returns for replay (Sutton and Barto, *Reinforcement Learning*, 2018, §7.1; as
//! used with DQN by Hessel et al., "Rainbow", 2018, and the seed paper with n = 16,
//! `reference/pitch-irl.md` §9): a ring per stream over caller storage that turns single
//! steps into n-step transitions.
//!
//! A stream is one agent in one environment (the pitch's 4 attackers in each of several
//! environments are 4 streams each). For the step `t` that leaves the ring, the transition
//! is
//!
//! ```text
//! (s_t, a_t,  R = Σ_{k=0}^{m−1} γ^k r_{t+k},  s_{t+m},  done,  discount = γ^m)
//! ```
//!
//! with `m = n` while the episode runs. When the episode ends, every pending step leaves
//! at once (oldest first) with the shorter horizon `m` to the end:
//!
//! - **terminated** (the MDP's terminal state): `done = true`, no bootstrap (the learner's
//!   target is `R`);
//! - **truncated** (a time limit, or anything that cuts a non-terminal episode): `done =
//!   false`, the tail bootstraps from the last next-state (the final observation before the
//!   reset) with `γ^m` (Pardo et al., "Time Limits in Reinforcement Learning", 2018).
//!
//! Arithmetic (`f32`, fixed order): `R` starts at 0 and adds `w·r_{t+k}` for `k = 0, 1, …`
//! with `w` a running product starting at 1 (`w ← w·γ` after each reward, never `powf`);
//! `discount` is that `w` after the last reward, `γ^m`. So with `n = 1` the transition is
//! the step itself (`R = r_t` exactly, discount `γ`).
//!
//! # Storage (per stream `s`, `n` steps)
//!
//! | slice | values | content |
//! |---|---|---|
//! | `obs` | `streams × n × obs_dim` | the pending observations, stream `s` at `s·n·obs_dim`, ring slot `j` at `+ j·obs_dim` |
//! | `actions` | `streams × n` | the pending actions, `s·n + j` |
//! | `rewards` | `streams × n` | the pending rewards, `s·n + j` |
//! | `cursors` | `2 × streams` | `[2s]` ring slot of the oldest pending step, `[2s + 1]` pending steps |

use core::fmt;

/// How a step ended its episode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// The episode goes on.
    Running,
    /// A terminal state was reached: no bootstrap.
    Terminated,
    /// The episode was cut in a non-terminal state: bootstrap from the last next state.
    Truncated,
}

/// One n-step transition, borrowed from the ring and the step that completed it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition<'t> {
    /// The stream.
    pub stream: u32,
    /// `s_t`.
    pub obs: &'t [f32],
    /// `a_t`.
    pub action: u32,
    /// `Σ_{k<m} γ^k r_{t+k}`.
    pub reward: f32,
    /// `s_{t+m}` (for a terminated transition, the terminal observation: not used).
    pub next_obs: &'t [f32],
    /// Terminated: the target does not bootstrap.
    pub done: bool,
    /// `γ^m`.
    pub discount: f32,
    /// `m`, the rewards summed (1..=n).
    pub steps: u32,
}

/// Which slice was wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Buffer {
    /// The ring observations.
    Obs,
    /// The ring actions.
    Actions,
    /// The ring rewards.
    Rewards,
    /// The cursors.
    Cursors,
    /// A step's observation.
    StepObs,
    /// A step's next observation.
    StepNextObs,
}

/// Why a call was refused (nothing was stored).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Error {
    /// `n` is 0, there are no streams or no observation values, or γ is not in `[0, 1]`.
    Config,
    /// A slice has the wrong length.
    Length {
        /// The slice.
        buffer: Buffer,
        /// Values needed.
        needed: u64,
        /// Values given.
        got: u64,
    },
    /// A stream number past the last.
    BadStream {
        /// The stream.
        stream: u32,
    },
    /// A resumed stream's cursors do not fit `n` (its oldest slot at or past `n`, or `n`
    /// or more pending steps: a ring never keeps `n` between calls).
    Cursors {
        /// The stream.
        stream: u32,
    },
    /// A reward or observation value is NaN or infinite.
    NonFinite {
        /// The slice (`Rewards` for the reward).
        buffer: Buffer,
        /// The first bad position.
        index: u32,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::Config => write!(
                f,
                "n-step needs n >= 1, streams >= 1, obs_dim >= 1 and gamma in [0, 1]"
            ),
            Error::Length {
                buffer,
                needed,
                got,
            } => write!(f, "{buffer:?} slice holds {got} values, {needed} needed"),
            Error::BadStream { stream } => write!(f, "no stream {stream}"),
            Error::Cursors { stream } => write!(f, "stream {stream}: cursors do not fit n"),
            Error::NonFinite { buffer, index } => {
                write!(f, "{buffer:?}[{index}] is NaN or infinite")
            }
        }
    }
}

/// The sizes of the storage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// Steps summed (`n`).
    pub n: u32,
    /// Discount γ.
    pub gamma: f32,
    /// Values per observation.
    pub obs_dim: u32,
    /// Streams (one ring each).
    pub streams: u32,
}

impl Config {
    /// Checks the values (see [`Error::Config`]).
    pub fn validate(&self) -> Result<(), Error> {
        if self.n == 0
            || self.streams == 0
            || self.obs_dim == 0
            || !(0.0..=1.0).contains(&self.gamma)
        {
            return Err(Error::Config);
        }
        Ok(())
    }

    /// Values of `obs`: `streams × n × obs_dim`.
    pub fn obs_len(&self) -> usize {
        self.streams as usize * self.n as usize * self.obs_dim as usize
    }

    /// Values of `actions` and of `rewards`: `streams × n`.
    pub fn steps_len(&self) -> usize {
        self.streams as usize * self.n as usize
    }

    /// Values of `cursors`: `2 × streams`.
    pub fn cursors_len(&self) -> usize {
        2 * self.streams as usize
    }
}

/// The caller's storage (layout in the module docs).
#[derive(Debug)]
pub struct Storage<'a> {
    /// Pending observations.
    pub obs: &'a mut [f32],
    /// Pending actions.
    pub actions: &'a mut [u32],
    /// Pending rewards.
    pub rewards: &'a mut [f32],
    /// Ring cursors.
    pub cursors: &'a mut [u32],
}

/// The n-step rings.
///
/// ```
/// use soccerlab_core::learn::nstep::{Config, End, NStep, Storage};
/// let cfg = Config { n: 2, gamma: 0.5, obs_dim: 1, streams: 1 };
/// let (mut o, mut a, mut r, mut c) = (vec![0.0; 2], vec![0; 2], vec![0.0; 2], vec![0; 2]);
/// let mut ns = NStep::new(cfg, Storage { obs: &mut o, actions: &mut a, rewards: &mut r, cursors: &mut c }).unwrap();
/// let mut out = vec![];
/// for (t, end) in [End::Running, End::Running, End::Terminated].into_iter().enumerate() {
///     let s = [t as f32];
///     ns.push(0, &s, t as u32, 1.0, &[t as f32 + 1.0], end, |tr| {
///         out.push((tr.obs[0], tr.reward, tr.next_obs[0], tr.done, tr.discount))
///     }).unwrap();
/// }
/// assert_eq!(out, [
///     (0.0, 1.5, 2.0, false, 0.25), // r0 + γ r1, bootstrap from s2 with γ²
///     (1.0, 1.5, 3.0, true, 0.25),  // episode over: r1 + γ r2, terminal
///     (2.0, 1.0, 3.0, true, 0.5),   // r2
/// ]);
/// ```
#[derive(Debug)]
pub struct NStep<'a> {
    config: Config,
    s: Storage<'a>,
}

impl<'a> NStep<'a> {
    /// Empty rings (the cursors are zeroed) over `storage`.
    pub fn new(config: Config, storage: Storage<'a>) -> Result<Self, Error> {
        let r = NStep::resume(config, storage)?;
        r.s.cursors.fill(0);
        Ok(r)
    }

    /// Rings continuing with the pending steps already in `storage` (a checkpoint).
    pub fn resume(config: Config, storage: Storage<'a>) -> Result<Self, Error> {
        config.validate()?;
        for (buffer, needed, got) in [
            (Buffer::Obs, config.obs_len(), storage.obs.len()),
            (Buffer::Actions, config.steps_len(), storage.actions.len()),
            (Buffer::Rewards, config.steps_len(), storage.rewards.len()),
            (Buffer::Cursors, config.cursors_len(), storage.cursors.len()),
        ] {
            if needed != got {
                return Err(Error::Length {
                    buffer,
                    needed: needed as u64,
                    got: got as u64,
                });
            }
        }
        let n = config.n;
        if let Some(stream) = storage
            .cursors
            .chunks_exact(2)
            .position(|c| c[0] >= n || c[1] >= n)
        {
            return Err(Error::Cursors {
                stream: stream as u32,
            });
        }
        Ok(NStep { config, s: storage })
    }

    /// The configuration.
    pub fn config(&self) -> Config {
        self.config
    }

    /// Steps waiting in `stream`'s ring (0 for a stream past the last).
    pub fn pending(&self, stream: u32) -> usize {
        if stream >= self.config.streams {
            return 0;
        }
        self.s.cursors[2 * stream as usize + 1] as usize
    }

    /// Drops `stream`'s pending steps without emitting them (e.g. an environment reset
    /// from outside).
    pub fn discard(&mut self, stream: u32) -> Result<(), Error> {
        if stream >= self.config.streams {
            return Err(Error::BadStream { stream });
        }
        let s = stream as usize;
        self.s.cursors[2 * s] = 0;
        self.s.cursors[2 * s + 1] = 0;
        Ok(())
    }

    /// Records step `(obs, action, reward, next_obs)` of `stream` that ended as `end`, and
    /// calls `emit` for each transition that completes (module docs): at most one while
    /// the episode runs, every pending one (oldest first) when it ends. Returns how many
    /// were emitted. Everything is checked before anything is stored.
    // The step's fields and the callback; a struct for them would only move the names.
    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        stream: u32,
        obs: &[f32],
        action: u32,
        reward: f32,
        next_obs: &[f32],
        end: End,
        mut emit: impl FnMut(Transition<'_>),
    ) -> Result<u32, Error> {
        let cfg = self.config;
        if stream >= cfg.streams {
            return Err(Error::BadStream { stream });
        }
        let dim = cfg.obs_dim as usize;
        for (buffer, v) in [(Buffer::StepObs, obs), (Buffer::StepNextObs, next_obs)] {
            if v.len() != dim {
                return Err(Error::Length {
                    buffer,
                    needed: dim as u64,
                    got: v.len() as u64,
                });
            }
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(Error::NonFinite {
                    buffer,
                    index: i as u32,
                });
            }
        }
        if !reward.is_finite() {
            return Err(Error::NonFinite {
                buffer: Buffer::Rewards,
                index: 0,
            });
        }
        let (n, s) = (cfg.n as usize, stream as usize);
        let (head, len) = (
            self.s.cursors[2 * s] as usize,
            self.s.cursors[2 * s + 1] as usize,
        );
        // Store the step (the ring has room: it never holds n steps between calls).
        let slot = (head + len) % n;
        let base = s * n;
        let at = (base + slot) * dim;
        self.s.obs[at..at + dim].copy_from_slice(obs);
        self.s.actions[base + slot] = action;
        self.s.rewards[base + slot] = reward;
        let mut len = len + 1;
        let mut head = head;
        let mut emitted = 0u32;
        let done = end == End::Terminated;
        while (end == End::Running && len == n) || (end != End::Running && len > 0) {
            let (mut ret, mut w) = (0.0f32, 1.0f32);
            for k in 0..len {
                ret += w * self.s.rewards[base + (head + k) % n];
                w *= cfg.gamma;
            }
            let at = (base + head) * dim;
            emit(Transition {
                stream,
                obs: &self.s.obs[at..at + dim],
                action: self.s.actions[base + head],
                reward: ret,
                next_obs,
                done,
                discount: w,
                steps: len as u32,
            });
            emitted += 1;
            head = (head + 1) % n;
            len -= 1;
        }
        if len == 0 {
            head = 0;
        }
        self.s.cursors[2 * s] = head as u32;
        self.s.cursors[2 * s + 1] = len as u32;
        Ok(emitted)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    extern crate std;
    use std::vec;
    use std::vec::Vec;

    struct Owned {
        obs: Vec<f32>,
        actions: Vec<u32>,
        rewards: Vec<f32>,
        cursors: Vec<u32>,
    }

    impl Owned {
        fn new(c: &Config) -> Owned {
            Owned {
                obs: vec![0.0; c.obs_len()],
                actions: vec![0; c.steps_len()],
                rewards: vec![0.0; c.steps_len()],
                cursors: vec![0; c.cursors_len()],
            }
        }
        fn storage(&mut self) -> Storage<'_> {
            Storage {
                obs: &mut self.obs,
                actions: &mut self.actions,
                rewards: &mut self.rewards,
                cursors: &mut self.cursors,
            }
        }
    }

    /// (stream, obs[0], action, reward, next_obs[0], done, discount, steps)
    type Row = (u32, f32, u32, f32, f32, bool, f32, u32);

    fn row(t: &Transition<'_>) -> Row {
        (
            t.stream,
            t.obs[0],
            t.action,
            t.reward,
            t.next_obs[0],
            t.done,
            t.discount,
            t.steps,
        )
    }

    #[test]
    fn hand_computed_returns_with_termination_and_truncation_mid_stream() {
        // n = 3, γ = 0.5, rewards 1, 2, 4, 8, … (r_t = 2^t); observation s_t = t.
        let cfg = Config {
            n: 3,
            gamma: 0.5,
            obs_dim: 2,
            streams: 1,
        };
        let mut o = Owned::new(&cfg);
        let mut ns = NStep::new(cfg, o.storage()).unwrap();
        let mut out: Vec<Row> = vec![];
        // Episode A: 5 steps, terminated at t = 4. Episode B: 2 steps, truncated.
        // Episode C: 4 steps, still running.
        let ends = [
            End::Running,
            End::Running,
            End::Running,
            End::Running,
            End::Terminated,
            End::Running,
            End::Truncated,
            End::Running,
            End::Running,
            End::Running,
            End::Running,
        ];
        for (t, &end) in ends.iter().enumerate() {
            let r = (1u32 << t) as f32;
            let s = [t as f32, -1.0];
            let s1 = [t as f32 + 1.0, -1.0];
            ns.push(0, &s, 10 + t as u32, r, &s1, end, |tr| out.push(row(&tr)))
                .unwrap();
        }
        let expect: Vec<Row> = vec![
            // Episode A (t = 0..=4): full windows of 3 while running…
            (
                0,
                0.0,
                10,
                1.0 + 0.5 * 2.0 + 0.25 * 4.0,
                3.0,
                false,
                0.125,
                3,
            ), // 3
            (
                0,
                1.0,
                11,
                2.0 + 0.5 * 4.0 + 0.25 * 8.0,
                4.0,
                false,
                0.125,
                3,
            ), // 6
            // …then the end at t = 4: the last 3 pending, terminal, shorter horizons.
            (
                0,
                2.0,
                12,
                4.0 + 0.5 * 8.0 + 0.25 * 16.0,
                5.0,
                true,
                0.125,
                3,
            ), // 12
            (0, 3.0, 13, 8.0 + 0.5 * 16.0, 5.0, true, 0.25, 2), // 16
            (0, 4.0, 14, 16.0, 5.0, true, 0.5, 1),
            // Episode B (t = 5, 6) truncated at t = 6: bootstrap from s_7 with γ^m.
            (0, 5.0, 15, 32.0 + 0.5 * 64.0, 7.0, false, 0.25, 2),
            (0, 6.0, 16, 64.0, 7.0, false, 0.5, 1),
            // Episode C (t = 7..): windows of 3.
            (
                0,
                7.0,
                17,
                128.0 + 0.5 * 256.0 + 0.25 * 512.0,
                10.0,
                false,
                0.125,
                3,
            ),
            (
                0,
                8.0,
                18,
                256.0 + 0.5 * 512.0 + 0.25 * 1024.0,
                11.0,
                false,
                0.125,
                3,
            ),
        ];
        assert_eq!(out, expect);
        assert_eq!(ns.pending(0), 2);
        // The emitted observation is the whole stored vector.
        let mut seen = vec![];
        ns.push(
            0,
            &[11.0, 7.5],
            0,
            0.0,
            &[12.0, 7.5],
            End::Terminated,
            |tr| seen.push([tr.obs[0], tr.obs[1]]),
        )
        .unwrap();
        assert_eq!(seen, [[9.0, -1.0], [10.0, -1.0], [11.0, 7.5]]);
        assert_eq!(ns.pending(0), 0);
    }

    #[test]
    fn one_step_is_the_step_itself_and_streams_are_independent() {
        let cfg = Config {
            n: 1,
            gamma: 0.9,
            obs_dim: 1,
            streams: 1,
        };
        let mut o = Owned::new(&cfg);
        let mut ns = NStep::new(cfg, o.storage()).unwrap();
        let mut out = vec![];
        ns.push(0, &[1.0], 3, 0.7, &[2.0], End::Running, |t| {
            out.push(row(&t))
        })
        .unwrap();
        assert_eq!(out, [(0, 1.0, 3, 0.7, 2.0, false, 0.9, 1)]);

        let cfg = Config {
            n: 4,
            gamma: 0.5,
            obs_dim: 1,
            streams: 3,
        };
        let mut o = Owned::new(&cfg);
        let mut ns = NStep::new(cfg, o.storage()).unwrap();
        let mut out = vec![];
        // Interleave three streams; stream 1 ends early, stream 2 never fills.
        for t in 0..5u32 {
            for s in 0..3u32 {
                if s == 2 && t > 1 {
                    continue;
                }
                let end = if s == 1 && t == 2 {
                    End::Terminated
                } else {
                    End::Running
                };
                if s == 1 && t > 2 {
                    continue;
                }
                let x = (s * 100 + t) as f32;
                ns.push(s, &[x], t, 1.0, &[x + 1.0], end, |tr| out.push(row(&tr)))
                    .unwrap();
            }
        }
        assert_eq!(
            out,
            [
                (1, 100.0, 0, 1.75, 103.0, true, 0.125, 3),
                (1, 101.0, 1, 1.5, 103.0, true, 0.25, 2),
                (1, 102.0, 2, 1.0, 103.0, true, 0.5, 1),
                (0, 0.0, 0, 1.875, 4.0, false, 0.0625, 4),
                (0, 1.0, 1, 1.875, 5.0, false, 0.0625, 4),
            ]
        );
        assert_eq!((ns.pending(0), ns.pending(1), ns.pending(2)), (3, 0, 2));
        ns.discard(2).unwrap();
        assert_eq!(ns.pending(2), 0);
    }

    #[test]
    fn bad_steps_store_nothing() {
        let cfg = Config {
            n: 2,
            gamma: 0.5,
            obs_dim: 2,
            streams: 2,
        };
        let mut o = Owned::new(&cfg);
        let mut ns = NStep::new(cfg, o.storage()).unwrap();
        let none = |_: Transition<'_>| panic!("nothing should be emitted");
        assert_eq!(
            ns.push(2, &[0.0; 2], 0, 0.0, &[0.0; 2], End::Running, none),
            Err(Error::BadStream { stream: 2 })
        );
        assert_eq!(
            ns.push(0, &[0.0, f32::NAN], 0, 0.0, &[0.0; 2], End::Running, none),
            Err(Error::NonFinite {
                buffer: Buffer::StepObs,
                index: 1
            })
        );
        assert_eq!(
            ns.push(
                0,
                &[0.0; 2],
                0,
                f32::INFINITY,
                &[0.0; 2],
                End::Running,
                none
            ),
            Err(Error::NonFinite {
                buffer: Buffer::Rewards,
                index: 0
            })
        );
        assert!(matches!(
            ns.push(0, &[0.0; 3], 0, 0.0, &[0.0; 2], End::Running, none),
            Err(Error::Length {
                buffer: Buffer::StepObs,
                ..
            })
        ));
        assert_eq!(ns.pending(0), 0);
        // A checkpoint whose cursors cannot come from a ring of n = 2.
        let mut o3 = Owned::new(&cfg);
        o3.cursors[3] = 2;
        assert_eq!(
            NStep::resume(cfg, o3.storage()).err(),
            Some(Error::Cursors { stream: 1 })
        );
        let bad = Config { gamma: 1.5, ..cfg };
        let mut o2 = Owned::new(&cfg);
        assert_eq!(NStep::new(bad, o2.storage()).err(), Some(Error::Config));
    }
}
