//! `soccerlab bench`: throughput of the core, measured (never asserted in tests).

use crate::grid::config::{OpponentKind, RunConfig};
use crate::grid::run;
use anyhow::{Result, anyhow};
use soccerlab_core::Env;
use soccerlab_core::grid::{self, Config, Preset};
use soccerlab_core::rng::Rng;
use std::hint::black_box;
use std::time::{Duration, Instant};

/// One measured figure.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Figure {
    /// What was measured.
    pub name: String,
    /// The value.
    pub value: f64,
    /// Its unit.
    pub unit: &'static str,
    /// How it was measured.
    pub note: String,
}

/// Steps per second of any environment on one core: uniformly random actions drawn ahead
/// of time (so the RNG of the actions is not timed), a reset after every finished episode.
pub fn env_steps<E: Env>(env: &mut E, min_time: Duration) -> Result<(f64, u64)> {
    env.reset(1);
    let n = env.agents();
    let count = env.action_count(0);
    let mut rng = Rng::from_seed(7);
    let script: Vec<u32> = (0..(1 << 16) * n).map(|_| rng.below(count)).collect();
    let mut rewards = vec![0f32; n];
    let mut steps = 0u64;
    let mut episode = 0u64;
    let t0 = Instant::now();
    loop {
        for chunk in script.chunks_exact(n) {
            let s = env
                .step(black_box(chunk), &mut rewards)
                .map_err(|e| anyhow!("{e}"))?;
            if s.done() {
                episode += 1;
                env.reset(episode);
            }
        }
        steps += (script.len() / n) as u64;
        if t0.elapsed() >= min_time {
            break;
        }
    }
    black_box(env.digest());
    Ok((steps as f64 / t0.elapsed().as_secs_f64(), steps))
}

/// Grid Soccer steps per second ([`env_steps`]).
pub fn grid_env_steps(cfg: Config, min_time: Duration) -> Result<(f64, u64)> {
    env_steps(
        &mut grid::Env::new(cfg).map_err(|e| anyhow!("{e}"))?,
        min_time,
    )
}

/// Reference speeds of the original Pen Football (reference/pen-football.md §19, a 2-core VM,
/// one process): game steps, environment steps, drill `shoot_left` steps per second.
pub const PEN_ORIGINAL_GAME: f64 = 90_000.0;
/// See [`PEN_ORIGINAL_GAME`].
pub const PEN_ORIGINAL_ENV: f64 = 44_000.0;
/// See [`PEN_ORIGINAL_GAME`].
pub const PEN_ORIGINAL_DRILL: f64 = 35_000.0;

/// Bare physics ticks per second (`pen::Game::step`, random keys drawn ahead of time).
pub fn pen_game_steps(min_time: Duration) -> (f64, u64) {
    use soccerlab_core::pen::{Game, Keys, Preset};
    let mut rng = Rng::from_seed(3);
    let keys: Vec<(Keys, Keys)> = (0..1 << 16)
        .map(|_| {
            (
                Keys::from_bits(rng.below(8) as u8),
                Keys::from_bits(rng.below(8) as u8),
            )
        })
        .collect();
    let mut g = Game::new(Preset::Default);
    let mut ticks = 0u64;
    let t0 = Instant::now();
    loop {
        for &(r, b) in &keys {
            let ev = g.step(black_box(r), black_box(b));
            if ev.terminated || ev.truncated {
                g.reset();
            }
        }
        ticks += keys.len() as u64;
        if t0.elapsed() >= min_time {
            break;
        }
    }
    black_box(&g);
    (ticks as f64 / t0.elapsed().as_secs_f64(), ticks)
}

/// Pen Football environment steps per second ([`env_steps`]).
pub fn pen_env_steps(
    cfg: soccerlab_core::pen::env::Config,
    min_time: Duration,
) -> Result<(f64, u64)> {
    env_steps(
        &mut soccerlab_core::pen::env::Env::new(cfg).map_err(|e| anyhow!("{e}"))?,
        min_time,
    )
}

/// Batched stepping of `count` two-player environments (observations written every step).
pub fn pen_batch_steps(count: usize, min_time: Duration) -> Result<(f64, u64)> {
    use soccerlab_core::batch::{self, Buffers, Slot};
    use soccerlab_core::pen::{Preset, env};
    let cfg = env::Config::two_player(Preset::Default);
    let mut slots = Vec::with_capacity(count);
    for _ in 0..count {
        slots.push(Slot::new(env::Env::new(cfg).map_err(|e| anyhow!("{e}"))?));
    }
    let agents = 2 * count;
    let mut rng = Rng::from_seed(9);
    let scripts: Vec<Vec<u32>> = (0..64)
        .map(|_| (0..agents).map(|_| rng.below(8)).collect())
        .collect();
    let mut rewards = vec![0f32; agents];
    let mut term = vec![0u8; count];
    let mut trunc = vec![0u8; count];
    let mut obs = vec![0f32; agents * 12];
    batch::reset(&mut slots, 1, &mut obs).map_err(|e| anyhow!("{e}"))?;
    let mut steps = 0u64;
    let t0 = Instant::now();
    loop {
        for a in &scripts {
            batch::step(
                &mut slots,
                Buffers {
                    actions: black_box(a),
                    rewards: &mut rewards,
                    terminated: &mut term,
                    truncated: &mut trunc,
                    obs: &mut obs,
                    final_obs: None,
                },
            )
            .map_err(|e| anyhow!("{e}"))?;
        }
        steps += (scripts.len() * count) as u64;
        if t0.elapsed() >= min_time {
            break;
        }
    }
    black_box(&obs);
    Ok((steps as f64 / t0.elapsed().as_secs_f64(), steps))
}

/// The Pen Football figures, with ratios against the original's measured speed.
pub fn pen_figures(min_time: Duration) -> Result<Vec<Figure>> {
    use soccerlab_core::pen::{Preset, env};
    let mut out = Vec::new();
    let (rate, ticks) = pen_game_steps(min_time);
    out.push(Figure {
        name: "pen game ticks/s (physics only)".into(),
        value: rate,
        unit: "steps/s",
        note: format!(
            "{ticks} ticks; {:.0}x the original's ~90,000",
            rate / PEN_ORIGINAL_GAME
        ),
    });
    let runs = [
        (
            "pen env steps/s (two-player, default preset)",
            env::Config::two_player(Preset::Default),
            PEN_ORIGINAL_ENV,
        ),
        (
            "pen env steps/s (two-player, classic preset)",
            env::Config::two_player(Preset::Classic),
            PEN_ORIGINAL_ENV,
        ),
        (
            "pen env steps/s (drill shoot_left, par -0.6)",
            env::Config::drill_named(Preset::Default, "shoot_left", -0.6)
                .map_err(|e| anyhow!("{e}"))?,
            PEN_ORIGINAL_DRILL,
        ),
    ];
    let versus = {
        use soccerlab_core::policy::{Seats, Versus, pen::Bot};
        let mut c = env::Config::two_player(Preset::Default);
        c.reward = soccerlab_core::pen::reward::Reward::PAPER;
        let inner = env::Env::new(c).map_err(|e| anyhow!("{e}"))?;
        let mut v = Versus::new(inner, Bot::Atul, Seats::one(1)).map_err(|e| anyhow!("{e}"))?;
        env_steps(&mut v, min_time)?
    };
    out.push(Figure {
        name: "pen env steps/s (versus atul, paper reward)".into(),
        value: versus.0,
        unit: "steps/s",
        note: format!(
            "{} steps, random actions; {:.0}x the original's ~{PEN_ORIGINAL_ENV:.0}",
            versus.1,
            versus.0 / PEN_ORIGINAL_ENV
        ),
    });
    for (name, cfg, original) in runs {
        let (rate, steps) = pen_env_steps(cfg, min_time)?;
        out.push(Figure {
            name: name.into(),
            value: rate,
            unit: "steps/s",
            note: format!(
                "{steps} steps, random actions; {:.0}x the original's ~{original:.0}",
                rate / original
            ),
        });
    }
    let (rate, steps) = pen_batch_steps(1024, min_time)?;
    out.push(Figure {
        name: "pen batched env steps/s (1,024 two-player envs)".into(),
        value: rate,
        unit: "steps/s",
        note: format!(
            "{steps} env steps, observations written; {:.0}x the original's ~44,000",
            rate / PEN_ORIGINAL_ENV
        ),
    });
    Ok(out)
}

/// GRF's speed on the 4-vs-8 scenario (reference/pitch-irl.md §14, one process, 2-core VM).
pub const PITCH_GRF: f64 = 240.0;

/// The pitch figures: 4-vs-8 steps per second (defence included) and feature extraction.
pub fn pitch_figures(min_time: Duration) -> Result<Vec<Figure>> {
    use soccerlab_core::pitch::{Positions, env, features};
    let mut out = Vec::new();
    let mut e = env::Env::new(env::Config::default()).map_err(|e| anyhow!("{e}"))?;
    let (rate, steps) = env_steps(&mut e, min_time)?;
    out.push(Figure {
        name: "pitch 4-vs-8 env steps/s (rule-based defence)".into(),
        value: rate,
        unit: "steps/s",
        note: format!(
            "{steps} steps, random actions; {:.0}x GRF's ~240",
            rate / PITCH_GRF
        ),
    });
    let mut rng = Rng::from_seed(11);
    let mut frames = vec![Positions::default(); 1024];
    for p in frames.iter_mut() {
        for a in p
            .attackers
            .iter_mut()
            .chain(p.defenders.iter_mut())
            .chain(core::iter::once(&mut p.ball))
        {
            *a = [
                rng.unit_f32() * 2.0 - 1.0,
                (rng.unit_f32() * 2.0 - 1.0) * 0.42,
            ];
        }
    }
    // The four-lane `extract_all` against its baseline in the same run: four calls of the
    // one-agent `extract` (the readable reference, the same bits).
    let time_per_call = |four_lanes: bool| -> (f64, u64) {
        let mut phi = [[0f32; features::FEATURES]; 4];
        let mut calls = 0u64;
        let t0 = Instant::now();
        loop {
            for p in &frames {
                if four_lanes {
                    features::extract_all(black_box(p), &mut phi);
                } else {
                    for (agent, f) in phi.iter_mut().enumerate() {
                        let _ = features::extract(black_box(p), agent, f);
                    }
                }
                black_box(&phi);
            }
            calls += frames.len() as u64;
            if t0.elapsed() >= min_time {
                break;
            }
        }
        (t0.elapsed().as_secs_f64() * 1e9 / calls as f64, calls)
    };
    let (one_agent, one_calls) = time_per_call(false);
    let (lanes, calls) = time_per_call(true);
    out.push(Figure {
        name: "pitch features, all 4 attackers per call".into(),
        value: lanes,
        unit: "ns/call",
        note: format!(
            "{calls} calls, random positions; {} features per attacker; {:.2}x the one-agent code of the same run",
            features::FEATURES,
            one_agent / lanes
        ),
    });
    out.push(Figure {
        name: "pitch features, 4 one-agent calls (baseline)".into(),
        value: one_agent,
        unit: "ns/call",
        note: format!("{one_calls} calls, the same positions"),
    });
    Ok(out)
}

/// Calls `f` over 40 windows of `min_time / 40` each (at least 3 calls a window) and
/// returns the nanoseconds per call of the fastest window and the number of calls: the
/// machine is shared, and the fastest window is the one least disturbed by other work.
fn time_calls(min_time: Duration, mut f: impl FnMut()) -> (f64, u64) {
    f(); // warm caches and pages
    let window = min_time / 40;
    let mut total = 0u64;
    let mut best = f64::INFINITY;
    for _ in 0..40 {
        let mut calls = 0u64;
        let t0 = Instant::now();
        loop {
            f();
            calls += 1;
            if calls >= 3 && t0.elapsed() >= window {
                break;
            }
        }
        best = best.min(t0.elapsed().as_secs_f64() * 1e9 / calls as f64);
        total += calls;
    }
    (best, total)
}

/// The core clock as seen by one thread: the fastest of 40 runs of a chain of 2²² dependent
/// `f32` additions (each waits for the last, so the chain runs at one addition per FADD
/// latency), in GHz for a latency of `latency` cycles. Short runs, so that one of them
/// runs undisturbed on a shared machine.
fn clock_ghz(latency: f64) -> f64 {
    let n = 1u64 << 22;
    let step = black_box(1.0e-9f32);
    let mut best = f64::INFINITY;
    for _ in 0..40 {
        let mut x = black_box(0.0f32);
        let t0 = Instant::now();
        for _ in 0..n {
            x += step;
        }
        black_box(x);
        best = best.min(t0.elapsed().as_secs_f64());
    }
    latency * n as f64 / best / 1e9
}

/// One core's measured clock (GHz), the f32 lanes of the code the build emits, and the f32
/// peak in GFLOP/s: (2 multiplies + 2 adds) × lanes per cycle.
fn f32_peak() -> (f64, f64, f64) {
    // Zen 3's f32 FADD latency is 3 cycles.
    let ghz = clock_ghz(3.0);
    let lanes = if cfg!(target_feature = "avx") {
        8.0
    } else {
        4.0
    };
    (ghz, lanes, ghz * lanes * 4.0)
}

/// The MLP figures: forward and forward + backward at batch 1 and 256 for Pen Football's
/// actor-critic (12 → 128 → 128 → 7) and the pitch Q-network (61 → 256 → 256 → 12), as time
/// per call and GFLOP/s (2 flops per multiply-add; backward counts the weight gradients of
/// every layer and the activation gradients of every layer but the first), with the share
/// of one core's f32 peak for the code the build emits (4 lanes under the default x86_64
/// target, 8 with AVX; 2 multiplies + 2 adds per cycle on Zen 3). Times are the fastest of
/// 40 windows ([`time_calls`]).
pub fn mlp_figures(min_time: Duration) -> Result<Vec<Figure>> {
    use soccerlab_core::policy::mlp;
    let mut out = Vec::new();
    let (ghz, lanes, peak) = f32_peak();
    out.push(Figure {
        name: "core clock (dependent f32 adds, 3-cycle latency)".into(),
        value: ghz,
        unit: "GHz",
        note: format!(
            "f32 peak of one core {peak:.1} GFLOP/s ({lanes:.0} lanes x (2 mul + 2 add) per cycle)"
        ),
    });
    let shapes = [
        ("pen 12-128-128-7", mlp::Shape::new(12, &[128, 128], 7)),
        (
            "pitch Q 61-256-256-12",
            mlp::Shape::new(61, &[256, 256], 12),
        ),
    ];
    for (label, shape) in shapes {
        let shape = shape.map_err(|e| anyhow!("{e}"))?;
        let mut params = vec![0f32; shape.param_count()];
        mlp::init(&shape, &mut params, &mut Rng::from_seed(1)).map_err(|e| anyhow!("{e}"))?;
        let (n_in, n_out) = (shape.inputs as usize, shape.outputs as usize);
        let macs = shape.macs() as f64;
        let first = (n_in * shape.width(1)) as f64;
        for batch in [1usize, 256] {
            let mut rng = Rng::from_seed(2);
            let x: Vec<f32> = (0..batch * n_in)
                .map(|_| rng.unit_f32() * 2.0 - 1.0)
                .collect();
            let d: Vec<f32> = (0..batch * n_out).map(|_| rng.unit_f32() - 0.5).collect();
            let mut ws = vec![0f32; shape.workspace_len(batch)];
            let mut y = vec![0f32; batch * n_out];
            let mut g = vec![0f32; shape.param_count()];
            let mut scratch = vec![0f32; shape.scratch_len(batch)];
            let (ns, calls) = if batch == 1 {
                time_calls(min_time, || {
                    mlp::forward_one(&shape, &params, black_box(&x), &mut y).unwrap();
                    black_box(&y);
                })
            } else {
                time_calls(min_time, || {
                    mlp::forward(&shape, &params, black_box(&x), batch, &mut ws, &mut y).unwrap();
                    black_box(&y);
                })
            };
            let gflops = 2.0 * macs * batch as f64 / ns;
            out.push(Figure {
                name: format!("mlp {label} forward, batch {batch}"),
                value: ns / 1e3,
                unit: "us/call",
                note: format!(
                    "{calls} calls; {gflops:.2} GFLOP/s, {:.0} % of peak{}",
                    100.0 * gflops / peak,
                    if batch == 1 { " (forward_one)" } else { "" }
                ),
            });
            let (ns, calls) = time_calls(min_time, || {
                mlp::forward(&shape, &params, black_box(&x), batch, &mut ws, &mut y).unwrap();
                mlp::backward(&shape, &params, &x, batch, &ws, &d, &mut g, &mut scratch).unwrap();
                black_box(&g);
            });
            let gflops = 2.0 * (3.0 * macs - first) * batch as f64 / ns;
            out.push(Figure {
                name: format!("mlp {label} forward+backward, batch {batch}"),
                value: ns / 1e3,
                unit: "us/call",
                note: format!(
                    "{calls} calls; {gflops:.2} GFLOP/s, {:.0} % of peak",
                    100.0 * gflops / peak
                ),
            });
        }
    }
    out.extend(ppo_figures(min_time)?);
    Ok(out)
}

/// PPO update throughput: one epoch over a 2,048-sample rollout in minibatches of 256 on
/// Pen Football's actor-critic (Pen's reference configuration otherwise), synthetic data
/// acted by the network itself; with one chunk per minibatch on one thread (the baseline,
/// `Learner::update`), then two chunks run by `soccerlab_std::exec::Threads` on one and
/// on two threads (spawned per minibatch, spawn included), each with its ratio to the
/// baseline. Times are the fastest of 40 windows ([`time_calls`]).
fn ppo_figures(min_time: Duration) -> Result<Vec<Figure>> {
    use soccerlab_core::learn::{adam, ppo};
    use soccerlab_core::policy::{dist::Heads, mlp};
    use soccerlab_std::exec::Threads;
    let err = |e: &dyn std::fmt::Display| anyhow!("{e}");
    let shape = mlp::Shape::new(12, &[128, 128], 7).map_err(|e| err(&e))?;
    let heads = Heads::PEN;
    let n = 2048usize;
    let count = shape.param_count();
    let mut params = vec![0f32; count];
    mlp::init(&shape, &mut params, &mut Rng::from_seed(1)).map_err(|e| err(&e))?;
    let mut rng = Rng::from_seed(2);
    let obs: Vec<f32> = (0..n * 12).map(|_| rng.unit_f32() * 2.0 - 1.0).collect();
    let (mut actions, mut logp, mut values) = (Vec::new(), Vec::new(), Vec::new());
    let mut y = [0f32; 7];
    for row in obs.chunks_exact(12) {
        mlp::forward_one(&shape, &params, row, &mut y).map_err(|e| err(&e))?;
        let (a, lp) = heads.sample(&y[..6], &mut rng).map_err(|e| err(&e))?;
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
    let mut out = Vec::new();
    let mut baseline = f64::NAN;
    // (chunks, threads); threads 0 = `update`, the core's sequential runner.
    for (chunks, threads) in [(1u32, 0usize), (2, 1), (2, 2)] {
        let cfg = ppo::Config {
            epochs: 1,
            chunks,
            ..ppo::Config::PEN
        };
        let mut params = params.clone();
        let (mut m, mut v) = (vec![0f32; count], vec![0f32; count]);
        let mut work = vec![0f32; ppo::workspace_len(&shape, 256, chunks as usize)];
        let opt = adam::Adam::new(adam::Config::TORCH, &mut m, &mut v).map_err(|e| err(&e))?;
        let mut learner =
            ppo::Learner::new(cfg, shape, heads, opt, &mut work).map_err(|e| err(&e))?;
        let mut indices = vec![0u32; n];
        let mut shuffle = Rng::from_seed(3);
        let mut runner = Threads::new(threads);
        let (ns, calls) = time_calls(min_time, || {
            let r = &rollout;
            if threads == 0 {
                learner.update(&mut params, r, &mut indices, &mut shuffle, 0.0)
            } else {
                learner.update_with(&mut params, r, &mut indices, &mut shuffle, 0.0, &mut runner)
            }
            .unwrap();
        });
        if threads == 0 {
            baseline = ns;
        }
        let samples_per_s = n as f64 / (ns * 1e-9);
        out.push(Figure {
            name: format!(
                "ppo update, 1 epoch of 2,048 samples (minibatch 256), {chunks} chunk{} on {} thread{}",
                if chunks == 1 { "" } else { "s" },
                threads.max(1),
                if threads > 1 { "s" } else { "" },
            ),
            value: samples_per_s,
            unit: "samples/s",
            note: if threads == 0 {
                format!(
                    "{calls} updates, {:.2} ms each; pen 12-128-128-7, 8 minibatches of forward, loss, backward and an Adam step (baseline)",
                    ns / 1e6
                )
            } else {
                format!(
                    "{calls} updates, {:.2} ms each; {:.2}x the baseline (exec::Threads, {} spawn{} per minibatch)",
                    ns / 1e6,
                    baseline / ns,
                    threads - 1,
                    if threads == 2 { "" } else { "s" },
                )
            },
        });
    }
    Ok(out)
}

/// The DQN figures: one learner update at the seed paper's batch of 500 on the pitch
/// Q-network 61 → 256 → 256 → 12 (Double DQN and plain DQN, Huber, Adam, synthetic
/// transitions), with GFLOP/s counting 2 flops per multiply-add over the forward of the
/// online network on s, the forward of the online (Double DQN only) and target networks on
/// s′ and the backward (weight gradients of every layer, activation gradients of every
/// layer but the first); and a 100,000-slot prioritized replay (α = 0.6): sampling a
/// stratified batch of 500 with importance weights, and updating 500 priorities. Times
/// are the fastest of 40 windows ([`time_calls`]).
pub fn dqn_figures(min_time: Duration) -> Result<Vec<Figure>> {
    use soccerlab_core::learn::{adam, dqn, replay};
    use soccerlab_core::policy::mlp;
    let err = |e: &dyn std::fmt::Display| anyhow!("{e}");
    let mut out = Vec::new();
    let shape = mlp::Shape::new(61, &[256, 256], 12).map_err(|e| err(&e))?;
    let (_, _, peak) = f32_peak();
    let (n_in, n_out) = (61usize, 12u32);
    let b = dqn::PAPER.batch as usize;
    let count = shape.param_count();
    let mut params = vec![0f32; count];
    mlp::init(&shape, &mut params, &mut Rng::from_seed(1)).map_err(|e| err(&e))?;
    let mut target = vec![0f32; count];
    mlp::init(&shape, &mut target, &mut Rng::from_seed(2)).map_err(|e| err(&e))?;
    let mut rng = Rng::from_seed(3);
    let mut uniform = |n: usize, lo: f32, hi: f32| -> Vec<f32> {
        (0..n).map(|_| lo + (hi - lo) * rng.unit_f32()).collect()
    };
    let obs = uniform(b * n_in, -1.0, 1.0);
    let next_obs = uniform(b * n_in, -1.0, 1.0);
    let rewards = uniform(b, -1.0, 1.0);
    let weights = uniform(b, 0.5, 1.0);
    let mut rng = Rng::from_seed(4);
    let actions: Vec<u32> = (0..b).map(|_| rng.below(n_out)).collect();
    let done: Vec<u8> = (0..b).map(|i| (i % 10 == 9) as u8).collect();
    let discounts = vec![(0..16).fold(1.0f32, |g, _| g * 0.99); b];
    let batch = dqn::Batch {
        obs: &obs,
        actions: &actions,
        rewards: &rewards,
        next_obs: &next_obs,
        done: &done,
        discounts: &discounts,
    };
    let macs = shape.macs() as f64;
    let first = (n_in * shape.width(1)) as f64;
    for (label, double) in [("Double DQN", true), ("DQN", false)] {
        let cfg = dqn::Config {
            double,
            ..dqn::Config::PAPER
        };
        let (mut m, mut v) = (vec![0f32; count], vec![0f32; count]);
        let mut work = vec![0f32; dqn::workspace_len(&shape, b)];
        let opt = adam::Adam::new(adam::Config::TORCH, &mut m, &mut v).map_err(|e| err(&e))?;
        let mut learner = dqn::Learner::new(cfg, shape, opt, &mut work).map_err(|e| err(&e))?;
        let mut p = params.clone();
        let mut td = vec![0f32; b];
        let (ns, calls) = time_calls(min_time, || {
            learner
                .update(
                    &mut p,
                    &target,
                    &batch,
                    &weights,
                    &mut td,
                    &mut dqn::NoExtra,
                )
                .unwrap();
            black_box(&td);
        });
        let forwards = if double { 3.0 } else { 2.0 };
        let gflops = 2.0 * (forwards * macs + 2.0 * macs - first) * b as f64 / ns;
        out.push(Figure {
            name: format!("{label} update, batch {b} (pitch Q 61-256-256-12)"),
            value: 1e9 / ns,
            unit: "updates/s",
            note: format!(
                "{calls} updates, {:.2} ms each; {gflops:.2} GFLOP/s, {:.0} % of the f32 peak ({} forwards + backward, Huber, Adam)",
                ns / 1e6,
                100.0 * gflops / peak,
                forwards as u32
            ),
        });
    }

    out.push(ddqn_training_figure(min_time)?);

    let cap = 100_000usize;
    let (mut sum, mut min) = (
        vec![0f64; replay::tree_len(cap)],
        vec![0f64; replay::tree_len(cap)],
    );
    let mut per = replay::Prioritized::new(replay::Config::SCHAUL, cap, 0, &mut sum, &mut min)
        .map_err(|e| err(&e))?;
    let all: Vec<u32> = (0..cap).map(|_| per.push()).collect();
    let mut rng = Rng::from_seed(5);
    let td: Vec<f32> = (0..cap).map(|_| 2.0 * rng.unit_f32()).collect();
    per.update(&all, &td).map_err(|e| err(&e))?;
    let (mut idx, mut w) = (vec![0u32; b], vec![0f32; b]);
    let (ns, calls) = time_calls(min_time, || {
        per.sample(&mut rng, 0.4, &mut idx, &mut w).unwrap();
        black_box(&w);
    });
    out.push(Figure {
        name: format!("PER sample, batch {b} of {cap}"),
        value: ns / 1e3,
        unit: "us/batch",
        note: format!(
            "{calls} batches; {:.2} M samples/s (stratified, weights with beta 0.4)",
            b as f64 / ns * 1e3
        ),
    });
    let new_td: Vec<f32> = (0..b).map(|_| 2.0 * rng.unit_f32()).collect();
    let (ns, calls) = time_calls(min_time, || {
        per.update(&idx, &new_td).unwrap();
        black_box(per.total());
    });
    out.push(Figure {
        name: format!("PER priority update, {b} of {cap}"),
        value: ns / 1e3,
        unit: "us/batch",
        note: format!(
            "{calls} batches; {:.2} M priorities/s ((|d| + eps)^alpha, 17 levels recomputed)",
            b as f64 / ns * 1e3
        ),
    });
    Ok(out)
}

/// Environment steps per second of a whole DDQN run at the paper's settings (one update at
/// batch 500 every 4 steps, acting on the 61-256-256-12 network, n-step pushes, target
/// syncs), from the environment's default start, after the 2,000 warm-up steps (which have
/// no updates and are not timed): what `pitch train` does per second.
fn ddqn_training_figure(min_time: Duration) -> Result<Figure> {
    use soccerlab_std::pitch::train::{self, Algo, Prepared, RunConfig, RunState};
    let cfg = RunConfig::paper(Algo::Ddqn, u64::MAX / 2, 1);
    let prepared = Prepared::default();
    let mut state = RunState::new(&cfg, &prepared)?;
    train::drive(&mut state, &prepared, Some(cfg.warmup), &mut train::Silent)?;
    let (s0, u0) = (state.progress.steps, state.progress.updates);
    // About 300 steps per second here: enough steps for `min_time`, at least 1,000.
    let steps = (min_time.as_secs_f64() * 300.0).max(1_000.0) as u64;
    let t = Instant::now();
    train::drive(&mut state, &prepared, Some(s0 + steps), &mut train::Silent)?;
    let secs = t.elapsed().as_secs_f64();
    let (ds, du) = (state.progress.steps - s0, state.progress.updates - u0);
    Ok(Figure {
        name: "DDQN training, paper settings (pitch train)".into(),
        value: ds as f64 / secs,
        unit: "env steps/s",
        note: format!(
            "{ds} environment steps and {du} updates after the warm-up in {secs:.2} s, one thread"
        ),
    })
}

/// Which systems a benchmark run measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Systems {
    /// Every figure.
    All,
    /// Grid Soccer (environment, Q-learning runs, the DP solve).
    Grid,
    /// Pen Football.
    Pen,
    /// The pitch (4-vs-8 environment, features).
    Pitch,
    /// The MLP (forward, backward) and the PPO update of the core.
    Mlp,
    /// DQN: learner updates at the paper's batch, prioritized replay sampling and
    /// priority updates.
    Dqn,
}

/// Runs every benchmark and returns the figures.
pub fn run_all(min_time: Duration, games: u64) -> Result<Vec<Figure>> {
    run(Systems::All, min_time, games)
}

/// Runs the benchmarks of `which` and returns the figures.
pub fn run(which: Systems, min_time: Duration, games: u64) -> Result<Vec<Figure>> {
    let mut out = Vec::new();
    if matches!(which, Systems::All | Systems::Grid) {
        out.extend(grid_figures(min_time, games)?);
    }
    if matches!(which, Systems::All | Systems::Pen) {
        out.extend(pen_figures(min_time)?);
    }
    if matches!(which, Systems::All | Systems::Pitch) {
        out.extend(pitch_figures(min_time)?);
    }
    if matches!(which, Systems::All | Systems::Mlp) {
        out.extend(mlp_figures(min_time)?);
    }
    if matches!(which, Systems::All | Systems::Dqn) {
        out.extend(dqn_figures(min_time)?);
    }
    Ok(out)
}

/// The Grid Soccer figures.
fn grid_figures(min_time: Duration, games: u64) -> Result<Vec<Figure>> {
    let mut out = Vec::new();
    for (label, cfg) in [
        ("paper 1v1", Config::preset(Preset::Paper)),
        ("gss 1v1", Config::preset(Preset::Gss)),
    ] {
        let (rate, steps) = grid_env_steps(cfg, min_time)?;
        out.push(Figure {
            name: format!("grid env steps/s ({label})"),
            value: rate,
            unit: "steps/s",
            note: format!("{steps} steps, random actions, one core"),
        });
    }
    let mut three = Config::preset(Preset::Gss);
    three.team_size = 3;
    three.rows = 10;
    three.cols = 18;
    let (rate, steps) = grid_env_steps(three, min_time)?;
    out.push(Figure {
        name: "grid env steps/s (gss 3v3, 10x18)".into(),
        value: rate,
        unit: "steps/s",
        note: format!("{steps} steps"),
    });
    for op in [OpponentKind::Hc, OpponentKind::SelfPlay, OpponentKind::Dp] {
        let cfg = RunConfig {
            opponent: op,
            games,
            ..RunConfig::default()
        };
        let t0 = Instant::now();
        let s = run::train_in_memory(&cfg, &mut run::Silent)?;
        let total = t0.elapsed();
        out.push(Figure {
            name: format!("Q-learning run vs {}: {games} games", op.name()),
            value: total.as_secs_f64(),
            unit: "s",
            note: format!(
                "{:.0} games/s, {:.1} M steps/s learning (games only {:.3} s; rest is setup such as the DP solve)",
                s.games_here as f64 / s.wall.as_secs_f64(),
                s.steps_here as f64 / s.wall.as_secs_f64() / 1e6,
                s.wall.as_secs_f64()
            ),
        });
    }
    let cfg = Config::preset(Preset::Paper);
    let t0 = Instant::now();
    let solved = crate::grid::solve::solve(&cfg)?;
    out.push(Figure {
        name: "DP agent: build model + policy iteration (paper rules)".into(),
        value: t0.elapsed().as_secs_f64(),
        unit: "s",
        note: format!(
            "{} transitions, {} rounds, {} sweeps",
            solved.transitions, solved.report.rounds, solved.report.sweeps
        ),
    });
    Ok(out)
}

/// Prints figures as a table.
pub fn print(figures: &[Figure]) {
    for f in figures {
        let v = if f.unit == "steps/s" {
            format!("{:>10.2} M{}", f.value / 1e6, f.unit)
        } else {
            format!("{:>10.3} {}", f.value, f.unit)
        };
        println!("{:<52} {v}   ({})", f.name, f.note);
    }
}
