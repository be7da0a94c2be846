// The references here are f64 computed with std's methods: an independent check of the
// f32 code within stated tolerances, never part of a result (see learn::ppo).
#![allow(clippy::disallowed_methods)]

use super::*;
use crate::learn::dqaas::{self, Supervision};
use crate::learn::nstep::{self, End, NStep};
use crate::learn::replay::{self, Prioritized};
use crate::policy::mlp::tests::forward_f64;
use crate::rng::Purpose;
use crate::trace::Fnv64;
extern crate std;
use std::vec;
use std::vec::Vec;

/// Owned replay rows.
#[derive(Clone)]
struct Rows {
    dim: usize,
    obs: Vec<f32>,
    actions: Vec<u32>,
    rewards: Vec<f32>,
    next_obs: Vec<f32>,
    done: Vec<u8>,
    discounts: Vec<f32>,
    expert: Vec<u32>,
}

impl Rows {
    fn new(dim: usize, n: usize) -> Rows {
        Rows {
            dim,
            obs: vec![0.0; n * dim],
            actions: vec![0; n],
            rewards: vec![0.0; n],
            next_obs: vec![0.0; n * dim],
            done: vec![0; n],
            discounts: vec![0.0; n],
            expert: vec![NO_EXPERT; n],
        }
    }

    fn store(&mut self) -> Store<'_> {
        Store {
            obs_dim: self.dim,
            obs: &mut self.obs,
            actions: &mut self.actions,
            rewards: &mut self.rewards,
            next_obs: &mut self.next_obs,
            done: &mut self.done,
            discounts: &mut self.discounts,
            expert: &mut self.expert,
        }
    }

    fn batch(&self) -> Batch<'_> {
        Batch {
            obs: &self.obs,
            actions: &self.actions,
            rewards: &self.rewards,
            next_obs: &self.next_obs,
            done: &self.done,
            discounts: &self.discounts,
        }
    }

    /// Random rows: observations in [−1, 1), rewards in [−s, s), every 3rd row done,
    /// discounts γ^k, actions below `actions`.
    fn random(dim: usize, n: usize, actions: u32, scale: f32, rng: &mut Rng) -> Rows {
        let mut r = Rows::new(dim, n);
        for v in r.obs.iter_mut().chain(r.next_obs.iter_mut()) {
            *v = rng.unit_f32() * 2.0 - 1.0;
        }
        for i in 0..n {
            r.actions[i] = rng.below(actions);
            r.rewards[i] = (rng.unit_f32() * 2.0 - 1.0) * scale;
            r.done[i] = (i % 3 == 2) as u8;
            r.discounts[i] = [0.9f32, 0.81, 0.729][i % 3];
        }
        r
    }
}

/// Caller storage of a learner.
struct Net {
    params: Vec<f32>,
    target: Vec<f32>,
    m: Vec<f32>,
    v: Vec<f32>,
    work: Vec<f32>,
}

impl Net {
    fn new(shape: &Shape, batch: usize, seed: u64) -> Net {
        let n = shape.param_count();
        let mut params = vec![0.0; n];
        mlp::init(shape, &mut params, &mut Rng::stream(seed, 0, Purpose::INIT)).unwrap();
        // A target network that differs from the online one.
        let mut target = vec![0.0; n];
        mlp::init(shape, &mut target, &mut Rng::stream(seed, 1, Purpose::INIT)).unwrap();
        Net {
            params,
            target,
            m: vec![0.0; n],
            v: vec![0.0; n],
            work: vec![0.0; workspace_len(shape, batch)],
        }
    }
}

fn to64(x: &[f32]) -> Vec<f64> {
    x.iter().map(|&v| v as f64).collect()
}

/// The whole loss in f64 for online parameters `p` with the targets `y` held fixed.
#[allow(clippy::too_many_arguments)]
fn loss_f64(
    shape: &Shape,
    cfg: &Config,
    p: &[f64],
    rows: &Rows,
    y: &[f32],
    weights: &[f32],
    expert: Option<(&[u32], f64)>,
) -> f64 {
    let b = rows.actions.len();
    let a_n = shape.outputs as usize;
    let acts = forward_f64(shape, p, &to64(&rows.obs));
    let q = acts.last().unwrap();
    let mut td = 0.0;
    for i in 0..b {
        let d = q[i * a_n + rows.actions[i] as usize] - y[i] as f64;
        let l = match cfg.loss {
            Loss::Huber if d.abs() < 1.0 => 0.5 * d * d,
            Loss::Huber => d.abs() - 0.5,
            Loss::Mse => d * d,
        };
        td += weights[i] as f64 * l;
    }
    let mut total = td / b as f64;
    if let Some((expert, lambda)) = expert {
        let mut ce = 0.0;
        for i in 0..b {
            if expert[i] == NO_EXPERT {
                continue;
            }
            let row = &q[i * a_n..(i + 1) * a_n];
            let lse = libm::log(row.iter().map(|&v| libm::exp(v)).sum::<f64>());
            ce += lse - row[expert[i] as usize];
        }
        total += lambda * ce / b as f64;
    }
    if cfg.l2.lambda > 0.0 {
        let mut sq = 0.0;
        let mut count = 0usize;
        for l in 0..shape.layers() {
            let layer = shape.layer(l).unwrap();
            let end = if cfg.l2.biases {
                layer.bias + layer.outputs
            } else {
                layer.bias
            };
            for &t in &p[layer.weights..end] {
                sq += t * t;
                count += 1;
            }
        }
        let c = match cfg.l2.scale {
            L2Scale::Sum => 1.0,
            L2Scale::Mean => 1.0 / count as f64,
        };
        total += cfg.l2.lambda as f64 * c * sq;
    }
    total
}

/// Central differences of `loss` against `grads` (relative and absolute tolerance).
fn check_gradient(p: &[f32], grads: &[f32], loss: impl Fn(&[f64]) -> f64, what: &str) {
    let p64 = to64(p);
    let h = 1e-6;
    for k in 0..p.len() {
        let (mut up, mut down) = (p64.clone(), p64.clone());
        up[k] += h;
        down[k] -= h;
        let fd = (loss(&up) - loss(&down)) / (2.0 * h);
        let err = (grads[k] as f64 - fd).abs();
        assert!(
            err < 1e-5 + 1e-3 * fd.abs(),
            "{what}: param {k}: {} vs {fd}",
            grads[k]
        );
    }
}

#[test]
fn the_weighted_td_loss_matches_finite_differences() {
    let shape = Shape::new(5, &[7, 6], 4).unwrap();
    let b = 9;
    let mut rng = Rng::from_seed(21);
    let rows = Rows::random(5, b, 4, 2.5, &mut rng);
    let weights: Vec<f32> = (0..b).map(|_| 0.2 + 0.8 * rng.unit_f32()).collect();
    for (loss, double) in [
        (Loss::Huber, true),
        (Loss::Mse, true),
        (Loss::Huber, false),
        (Loss::Mse, false),
    ] {
        let cfg = Config {
            double,
            loss,
            batch: 16,
            ..Config::PAPER
        };
        let mut net = Net::new(&shape, 16, 4);
        let adam = Adam::new(adam::Config::TORCH, &mut net.m, &mut net.v).unwrap();
        let mut learner = Learner::new(cfg, shape, adam, &mut net.work).unwrap();
        let mut y = vec![0.0; b];
        learner
            .targets(&net.params, &net.target, &rows.batch(), &mut y)
            .unwrap();
        let (stats, grads) = learner
            .gradient(
                &net.params,
                &net.target,
                &rows.batch(),
                &weights,
                &mut NoExtra,
            )
            .unwrap();
        let grads = grads.to_vec();
        // Both branches of the Huber loss occur, none within 1e-3 of the kink.
        let q = forward_f64(&shape, &to64(&net.params), &to64(&rows.obs));
        let q = q.last().unwrap();
        let deltas: Vec<f64> = (0..b)
            .map(|i| q[i * 4 + rows.actions[i] as usize] - y[i] as f64)
            .collect();
        assert!(deltas.iter().any(|d| d.abs() < 1.0) && deltas.iter().any(|d| d.abs() > 1.0));
        assert!(deltas.iter().all(|d| (d.abs() - 1.0).abs() > 1e-3));
        let f = |p: &[f64]| loss_f64(&shape, &cfg, p, &rows, &y, &weights, None);
        let l64 = f(&to64(&net.params));
        assert!(
            (stats.loss as f64 - l64).abs() < 1e-5 * (1.0 + l64),
            "{loss:?}"
        );
        assert_eq!(stats.loss, stats.td_loss);
        check_gradient(&net.params, &grads, f, "td");
    }
}

#[test]
fn the_dqaas_terms_match_finite_differences() {
    let shape = Shape::new(5, &[7, 6], 4).unwrap();
    let b = 8;
    let mut rng = Rng::from_seed(5);
    let rows = Rows::random(5, b, 4, 2.5, &mut rng);
    let weights: Vec<f32> = (0..b).map(|_| 0.2 + 0.8 * rng.unit_f32()).collect();
    let expert = [1, NO_EXPERT, 0, 3, NO_EXPERT, 2, 2, NO_EXPERT];
    for (l2, lambda1) in [
        (dqaas::Config::PAPER.l2(), 0.04f32),
        (
            L2 {
                lambda: 0.3,
                scale: L2Scale::Mean,
                biases: false,
            },
            0.7,
        ),
        (
            L2 {
                lambda: 0.05,
                scale: L2Scale::Sum,
                biases: false,
            },
            0.0,
        ),
    ] {
        let cfg = Config {
            l2,
            batch: b as u32,
            ..Config::PAPER
        };
        let mut net = Net::new(&shape, b, 8);
        let adam = Adam::new(adam::Config::TORCH, &mut net.m, &mut net.v).unwrap();
        let mut learner = Learner::new(cfg, shape, adam, &mut net.work).unwrap();
        let mut y = vec![0.0; b];
        learner
            .targets(&net.params, &net.target, &rows.batch(), &mut y)
            .unwrap();
        let mut sup = Supervision::new(lambda1, 4, &expert).unwrap();
        assert_eq!(sup.supervised(), 5);
        let (stats, grads) = learner
            .gradient(&net.params, &net.target, &rows.batch(), &weights, &mut sup)
            .unwrap();
        let grads = grads.to_vec();
        let f = |p: &[f64]| {
            loss_f64(
                &shape,
                &cfg,
                p,
                &rows,
                &y,
                &weights,
                Some((&expert, lambda1 as f64)),
            )
        };
        let l64 = f(&to64(&net.params));
        assert!(
            (stats.loss as f64 - l64).abs() < 1e-5 * (1.0 + l64),
            "{} vs {l64}",
            stats.loss
        );
        assert!(stats.l2_loss > 0.0 && (stats.extra_loss > 0.0) == (lambda1 > 0.0));
        check_gradient(&net.params, &grads, f, "dqaas");
    }
    // The cross-entropy on its own, against the definition.
    let q = [0.3f32, -1.2, 2.0, 0.5];
    let ce = dqaas::cross_entropy(&q, 1) as f64;
    let lse = libm::log(q.iter().map(|&v| libm::exp(v as f64)).sum::<f64>());
    assert!((ce - (lse + 1.2)).abs() < 1e-6);
    assert_eq!(
        Supervision::new(0.1, 4, &[4]).err(),
        Some(dqaas::Error::BadAction { row: 0, action: 4 })
    );
}

#[test]
fn extra_terms_compose_and_dtw_supplies_the_expert_actions() {
    // An agent's 5 states against a 4-state demonstration (1-D): DTW picks the expert
    // action of each agent step; those are the batch's supervised actions.
    let agent = [0.0f32, 0.1, 0.9, 1.1, 3.0];
    let demo = [0.0f32, 1.0, 2.0, 3.0];
    let (mut scratch, mut expert) = ([0.0f32; 8], [0u32; 5]);
    let d = dqaas::aligned_actions(
        &agent,
        &demo,
        &[0, 1, 2, 3],
        1,
        crate::learn::dtw::Cost::Euclidean,
        &mut scratch,
        &mut expert,
    )
    .unwrap();
    assert_eq!(expert, [0, 0, 1, 1, 3]);
    assert!(d > 0.0);
    assert_eq!(
        dqaas::aligned_actions(
            &agent,
            &demo,
            &[0, 1],
            1,
            crate::learn::dtw::Cost::Euclidean,
            &mut scratch,
            &mut expert
        ),
        Err(dqaas::AlignError::Length)
    );
    // (A, B) adds both terms' gradients and values; a closure is a term too.
    let q: Vec<f32> = (0..20).map(|i| libm::sinf(i as f32 * 0.37)).collect();
    let mut alone = vec![0.0f32; 20];
    let la = Supervision::new(0.5, 4, &expert)
        .unwrap()
        .add(&q, 4, &mut alone)
        .unwrap();
    let mut both = vec![0.0f32; 20];
    let mut pair = (
        Supervision::new(0.5, 4, &expert).unwrap(),
        |_: &[f32], _: usize, d: &mut [f32]| -> Option<f32> {
            d[0] += 1.0;
            Some(2.0)
        },
    );
    let lb = pair.add(&q, 4, &mut both).unwrap();
    assert_eq!(lb, la + 2.0);
    assert_eq!(both[0], alone[0] + 1.0);
    assert_eq!(both[1..], alone[1..]);
    // A batch of another size is refused.
    assert_eq!(pair.add(&q[..16], 4, &mut both[..16]), None);
}

#[test]
fn double_and_plain_dqn_targets_on_a_hand_example() {
    // A linear 2 → 2 network: Q(x) = Wᵀx + b, weights input-major w[i·2 + o].
    // Online on s′ = (1, 0): Q = (1, 2) → a* = 1. Target on s′: Q = (5, 3).
    let shape = Shape::new(2, &[], 2).unwrap();
    let online = [1.0f32, 2.0, 0.0, 0.0, 0.0, 0.0];
    let target = [5.0f32, 3.0, 0.0, 0.0, 0.0, 0.0];
    let rows = Rows {
        dim: 2,
        obs: vec![0.0, 1.0, 0.0, 1.0, 0.0, 1.0],
        actions: vec![0, 1, 0],
        rewards: vec![1.0, 1.0, -2.0],
        next_obs: vec![1.0, 0.0, 1.0, 0.0, 1.0, 0.0],
        done: vec![0, 0, 1],
        discounts: vec![0.5, 0.25, 0.5],
        expert: vec![NO_EXPERT; 3],
    };
    for (double, expect) in [(true, [2.5f32, 1.75, -2.0]), (false, [3.5, 2.25, -2.0])] {
        let cfg = Config {
            double,
            batch: 3,
            ..Config::PAPER
        };
        let n = shape.param_count();
        let (mut m, mut v, mut work) = (vec![0.0; n], vec![0.0; n], vec![0.0; 100]);
        let adam = Adam::new(adam::Config::TORCH, &mut m, &mut v).unwrap();
        let mut learner = Learner::new(cfg, shape, adam, &mut work).unwrap();
        let mut y = [0.0f32; 3];
        learner
            .targets(&online, &target, &rows.batch(), &mut y)
            .unwrap();
        // DDQN: 1 + 0.5 · Q_t(s′, 1) = 2.5; DQN: 1 + 0.5 · max Q_t(s′) = 3.5; done: R.
        assert_eq!(y, expect, "double {double}");
        // Q(s, ·) = (0, 0) (obs (0, 1) meets zero weights): δ = −y, priorities |y|.
        let mut td = [0.0f32; 3];
        let mut params = online;
        let stats = learner
            .update(
                &mut params,
                &target,
                &rows.batch(),
                &[1.0; 3],
                &mut td,
                &mut NoExtra,
            )
            .unwrap();
        assert_eq!(td, expect.map(|v: f32| v.abs()));
        // Huber: every |δ| ≥ 1, so ℓ = |δ| − ½.
        let mean: f32 = expect.iter().map(|v| v.abs() - 0.5).sum::<f32>() / 3.0;
        assert!((stats.td_loss - mean).abs() < 1e-6);
    }
}

/// The chain 0 … 4: action 0 moves left, 1 right; left at 0 ends the episode with 0.1,
/// right at 4 with 1. Optimal: always right (Q*(s, right) = γ^(4−s) ≥ 0.656 > any left).
fn chain(s: usize, a: u32) -> (usize, f32, bool) {
    match (s, a) {
        (0, 0) => (0, 0.1, true),
        (4, 1) => (4, 1.0, true),
        (s, 0) => (s - 1, 0.0, false),
        (s, _) => (s + 1, 0.0, false),
    }
}

fn one_hot(s: usize) -> [f32; 5] {
    let mut x = [0.0; 5];
    x[s] = 1.0;
    x
}

#[test]
fn ddqn_with_per_and_n_step_returns_solves_a_chain() {
    let shape = Shape::new(5, &[32], 2).unwrap();
    let gamma = 0.9f32;
    let batch = 32usize;
    let cfg = Config {
        lr: 1e-3,
        batch: batch as u32,
        ..Config::PAPER
    };
    let mut net = Net::new(&shape, batch, 3);
    net.target.copy_from_slice(&net.params);
    let adam = Adam::new(adam::Config::TORCH, &mut net.m, &mut net.v).unwrap();
    let mut learner = Learner::new(cfg, shape, adam, &mut net.work).unwrap();
    let cap = 2_000;
    let (mut sum, mut min) = (
        vec![0.0; replay::tree_len(cap)],
        vec![0.0; replay::tree_len(cap)],
    );
    let mut per = Prioritized::new(replay::Config::SCHAUL, cap, 0, &mut sum, &mut min).unwrap();
    let mut rows = Rows::new(5, cap);
    let mut picked = Rows::new(5, batch);
    let ncfg = nstep::Config {
        n: 3,
        gamma,
        obs_dim: 5,
        streams: 1,
    };
    let (mut o, mut a, mut r, mut c) = (vec![0.0; 15], vec![0; 3], vec![0.0; 3], vec![0; 2]);
    let mut ns = NStep::new(
        ncfg,
        nstep::Storage {
            obs: &mut o,
            actions: &mut a,
            rewards: &mut r,
            cursors: &mut c,
        },
    )
    .unwrap();
    let eps = Linear {
        start: 1.0,
        end: 0.05,
        steps: 1_500,
    };
    let beta = Linear {
        start: 0.4,
        end: 1.0,
        steps: 3_000,
    };
    let mut rng = Rng::stream(1, 0, Purpose::EXPLORE);
    let mut sampler = Rng::stream(1, 0, Purpose(100));
    let (mut idx, mut w, mut td) = (vec![0u32; batch], vec![0.0f32; batch], vec![0.0f32; batch]);
    let mut s = rng.below(5) as usize;
    let mut t_ep = 0;
    let mut q = [0.0f32; 2];
    for step in 0..3_000u64 {
        mlp::forward_one(&shape, &net.params, &one_hot(s), &mut q).unwrap();
        let act = epsilon_greedy(&q, eps.at(step), &mut rng);
        let (s2, rew, term) = chain(s, act);
        t_ep += 1;
        let end = if term {
            End::Terminated
        } else if t_ep == 20 {
            End::Truncated
        } else {
            End::Running
        };
        let mut store = rows.store();
        ns.push(0, &one_hot(s), act, rew, &one_hot(s2), end, |tr| {
            let slot = per.push();
            store.write(slot, &tr, NO_EXPERT).unwrap();
        })
        .unwrap();
        s = s2;
        if end != End::Running {
            s = rng.below(5) as usize;
            t_ep = 0;
        }
        if step >= 100 {
            per.sample(&mut sampler, beta.at(step), &mut idx, &mut w)
                .unwrap();
            rows.store().gather(&idx, &mut picked.store()).unwrap();
            learner
                .update(
                    &mut net.params,
                    &net.target,
                    &picked.batch(),
                    &w,
                    &mut td,
                    &mut NoExtra,
                )
                .unwrap();
            per.update(&idx, &td).unwrap();
            if learner.updates().is_multiple_of(50) {
                sync_target(&net.params, &mut net.target).unwrap();
            }
        }
    }
    for s in 0..5 {
        mlp::forward_one(&shape, &net.params, &one_hot(s), &mut q).unwrap();
        let best = libm::powf(gamma, (4 - s) as f32);
        assert_eq!(greedy(&q), 1, "state {s}: Q = {q:?}");
        assert!(
            (q[1] - best).abs() < 0.15,
            "state {s}: Q = {q:?}, Q* = {best}"
        );
    }
}

#[test]
fn non_finite_inputs_are_refused_before_any_step() {
    let shape = Shape::new(4, &[8], 3).unwrap();
    let b = 6;
    let mut rng = Rng::from_seed(2);
    let rows = Rows::random(4, b, 3, 1.0, &mut rng);
    let cfg = Config {
        batch: 8,
        ..Config::PAPER
    };
    let mut net = Net::new(&shape, 8, 1);
    let before = net.params.clone();
    let adam = Adam::new(adam::Config::TORCH, &mut net.m, &mut net.v).unwrap();
    let mut learner = Learner::new(cfg, shape, adam, &mut net.work).unwrap();
    let w = [1.0f32; 6];
    let mut td = [-1.0f32; 6];
    let mut run = |rows: &Rows, w: &[f32], target: &[f32], params: &mut [f32]| {
        learner.update(params, target, &rows.batch(), w, &mut td, &mut NoExtra)
    };
    let mut bad = rows.clone();
    bad.obs[7] = f32::NAN;
    assert_eq!(
        run(&bad, &w, &net.target, &mut net.params),
        Err(Error::NonFiniteInput {
            buffer: Buffer::Obs,
            index: 7
        })
    );
    let mut bad = rows.clone();
    bad.next_obs[0] = f32::INFINITY;
    assert!(matches!(
        run(&bad, &w, &net.target, &mut net.params),
        Err(Error::NonFiniteInput {
            buffer: Buffer::NextObs,
            ..
        })
    ));
    let mut bad = rows.clone();
    bad.rewards[5] = f32::NAN;
    assert!(matches!(
        run(&bad, &w, &net.target, &mut net.params),
        Err(Error::NonFiniteInput {
            buffer: Buffer::Rewards,
            index: 5
        })
    ));
    assert!(matches!(
        run(
            &rows,
            &[1.0, 1.0, f32::NAN, 1.0, 1.0, 1.0],
            &net.target,
            &mut net.params
        ),
        Err(Error::NonFiniteInput {
            buffer: Buffer::Weights,
            index: 2
        })
    ));
    assert!(matches!(
        run(
            &rows,
            &[1.0, -1.0, 1.0, 1.0, 1.0, 1.0],
            &net.target,
            &mut net.params
        ),
        Err(Error::NonFiniteInput {
            buffer: Buffer::Weights,
            index: 1
        })
    ));
    let mut bad = rows.clone();
    bad.actions[3] = 3;
    assert_eq!(
        run(&bad, &w, &net.target, &mut net.params),
        Err(Error::BadAction {
            sample: 3,
            action: 3
        })
    );
    // A NaN target network: its Q values are caught before the step.
    let mut nan_target = net.target.clone();
    nan_target[0] = f32::NAN;
    assert_eq!(
        run(&rows, &w, &nan_target, &mut net.params),
        Err(Error::NonFinite)
    );
    // Finite inputs whose loss overflows: two Huber terms of about 3e38 add up to ∞.
    let mut huge = rows.clone();
    huge.rewards[0] = 3e38;
    huge.rewards[1] = 3e38;
    assert_eq!(
        run(&huge, &w, &net.target, &mut net.params),
        Err(Error::NonFinite)
    );
    assert_eq!(&net.params, &before);
    assert_eq!(td, [-1.0; 6]);
    assert_eq!(learner.adam().state(), adam::State::START);
    assert_eq!(learner.updates(), 0);
    // An extra term that refuses the batch.
    let mut refuse = |_: &[f32], _: usize, _: &mut [f32]| -> Option<f32> { None };
    assert_eq!(
        learner.update(
            &mut net.params,
            &net.target,
            &rows.batch(),
            &w,
            &mut td,
            &mut refuse
        ),
        Err(Error::Extra)
    );
    // And a good batch steps.
    learner
        .update(
            &mut net.params,
            &net.target,
            &rows.batch(),
            &w,
            &mut td,
            &mut NoExtra,
        )
        .unwrap();
    assert_ne!(&net.params, &before);
    assert!(td.iter().all(|&d| d >= 0.0));
    assert_eq!(learner.updates(), 1);
}

#[test]
fn schedules_action_selection_and_target_updates() {
    let e = Linear::PAPER_EPSILON;
    assert_eq!(e.at(2_500), 0.755);
    assert_eq!(PAPER.epsilon, e);
    assert_eq!((PAPER.batch, PAPER.hidden, PAPER.n_step), (500, 256, 16));
    assert_eq!(greedy(&[0.5, 2.0, 2.0, -1.0]), 1);
    assert_eq!(greedy(&[f32::NAN, 1.0, 0.5]), 1);
    let mut rng = Rng::from_seed(4);
    let mut counts = [0u32; 3];
    for _ in 0..3_000 {
        counts[epsilon_greedy(&[0.0, 0.0, 1.0], 0.3, &mut rng) as usize] += 1;
    }
    // ε = 0.3: action 2 about 0.7 + 0.1 of the time, the others about 0.1 each.
    assert!(
        counts[2] > 2_250 && counts[0] > 200 && counts[1] > 200,
        "{counts:?}"
    );
    assert_eq!(epsilon_greedy(&[0.0, 3.0], 0.0, &mut rng), 1);
    let p = [1.0f32, 2.0, 3.0];
    let mut t = [0.0f32; 3];
    sync_target(&p, &mut t).unwrap();
    assert_eq!(t, p);
    let mut t = [0.0f32; 3];
    polyak(&p, &mut t, 0.5).unwrap();
    assert_eq!(t, [0.5, 1.0, 1.5]);
    assert!(sync_target(&p, &mut [0.0; 2]).is_err());
}

#[test]
fn the_store_writes_n_step_transitions_and_gathers_rows() {
    let mut rows = Rows::new(2, 4);
    let mut st = rows.store();
    let t = nstep::Transition {
        stream: 0,
        obs: &[1.0, 2.0],
        action: 3,
        reward: 0.5,
        next_obs: &[3.0, 4.0],
        done: true,
        discount: 0.25,
        steps: 2,
    };
    st.write(2, &t, 1).unwrap();
    assert_eq!(st.write(4, &t, 1), Err(Error::BadSlot { slot: 4 }));
    let mut out = Rows::new(2, 3);
    st.gather(&[2, 0, 2], &mut out.store()).unwrap();
    assert_eq!(out.obs, [1.0, 2.0, 0.0, 0.0, 1.0, 2.0]);
    assert_eq!(out.next_obs[..2], [3.0, 4.0]);
    assert_eq!(
        (
            out.actions[0],
            out.rewards[0],
            out.done[0],
            out.discounts[0],
            out.expert[0]
        ),
        (3, 0.5, 1, 0.25, 1)
    );
    assert_eq!(out.expert[1], NO_EXPERT);
    assert_eq!(out.store().batch(2).actions.len(), 2);
}

/// Every target must compute these same bits: PER (with kept demonstration slots) fed by
/// n-step rings of two streams, six Double DQN updates with the DQAAS supervised term, L2
/// and clipping, priorities written back, a target sync; digested (FNV-1a over
/// little-endian bits) with the optimiser's moments, the trees and the statistics.
#[test]
fn pinned_digest_of_ddqn_updates_with_per() {
    let shape = Shape::new(6, &[16, 16], 4).unwrap();
    let batch = 16usize;
    let cfg = Config {
        batch: batch as u32,
        lr: 1e-3,
        max_grad_norm: Some(1.0),
        l2: L2 {
            lambda: 1e-3,
            scale: L2Scale::Sum,
            biases: true,
        },
        ..Config::PAPER
    };
    let mut net = Net::new(&shape, batch, 42);
    let mut h = Fnv64::new();
    h.f32s(&net.params);
    let init_digest = h.finish();
    let adam = Adam::new(adam::Config::TORCH, &mut net.m, &mut net.v).unwrap();
    let mut learner = Learner::new(cfg, shape, adam, &mut net.work).unwrap();
    let cap = 48;
    let keep = 4;
    let (mut sum, mut min) = (
        vec![0.0; replay::tree_len(cap)],
        vec![0.0; replay::tree_len(cap)],
    );
    let pcfg = replay::Config {
        eps_demo: 0.1,
        ..replay::Config::SCHAUL
    };
    let mut per = Prioritized::new(pcfg, cap, keep, &mut sum, &mut min).unwrap();
    let mut rows = Rows::new(6, cap);
    let mut picked = Rows::new(6, batch);
    // Four demonstration transitions first (kept), marked by their expert action.
    let mut env = Rng::stream(42, 0, Purpose::ENV);
    for d in 0..keep as u32 {
        let obs: Vec<f32> = (0..6).map(|_| env.unit_f32() * 2.0 - 1.0).collect();
        let next: Vec<f32> = (0..6).map(|_| env.unit_f32() * 2.0 - 1.0).collect();
        let t = nstep::Transition {
            stream: 0,
            obs: &obs,
            action: d % 4,
            reward: 1.0,
            next_obs: &next,
            done: false,
            discount: 0.95,
            steps: 1,
        };
        let slot = per.push();
        rows.store().write(slot, &t, d % 4).unwrap();
    }
    let ncfg = nstep::Config {
        n: 3,
        gamma: 0.95,
        obs_dim: 6,
        streams: 2,
    };
    let (mut o, mut a, mut r, mut c) = (
        vec![0.0; ncfg.obs_len()],
        vec![0; ncfg.steps_len()],
        vec![0.0; ncfg.steps_len()],
        vec![0; ncfg.cursors_len()],
    );
    let mut ns = NStep::new(
        ncfg,
        nstep::Storage {
            obs: &mut o,
            actions: &mut a,
            rewards: &mut r,
            cursors: &mut c,
        },
    )
    .unwrap();
    let mut explore = Rng::stream(42, 0, Purpose::EXPLORE);
    let mut sampler = Rng::stream(42, 0, Purpose(100));
    let mut state: [Vec<f32>; 2] =
        core::array::from_fn(|_| (0..6).map(|_| env.unit_f32() * 2.0 - 1.0).collect());
    let (mut idx, mut w, mut td) = (vec![0u32; batch], vec![0.0f32; batch], vec![0.0f32; batch]);
    let mut q = [0.0f32; 4];
    for update in 0..6u64 {
        // 12 environment steps per stream between updates.
        for _ in 0..12 {
            for (s, st) in state.iter_mut().enumerate() {
                mlp::forward_one(&shape, &net.params, st, &mut q).unwrap();
                let act = epsilon_greedy(&q, 0.5, &mut explore);
                let next: Vec<f32> = st
                    .iter()
                    .map(|&x| x * 0.9 + (env.unit_f32() - 0.5) * 0.2)
                    .collect();
                let rew = st[act as usize] - 0.1;
                let roll = env.below(10);
                let end = match roll {
                    0 => End::Terminated,
                    1 => End::Truncated,
                    _ => End::Running,
                };
                let mut store = rows.store();
                ns.push(s as u32, st, act, rew, &next, end, |tr| {
                    let slot = per.push();
                    store.write(slot, &tr, NO_EXPERT).unwrap();
                })
                .unwrap();
                *st = if end == End::Running {
                    next
                } else {
                    (0..6).map(|_| env.unit_f32() * 2.0 - 1.0).collect()
                };
            }
        }
        let beta = Linear {
            start: 0.4,
            end: 1.0,
            steps: 6,
        }
        .at(update);
        per.sample(&mut sampler, beta, &mut idx, &mut w).unwrap();
        rows.store().gather(&idx, &mut picked.store()).unwrap();
        let mut sup = Supervision::new(0.04, 4, &picked.expert).unwrap();
        let stats = learner
            .update(
                &mut net.params,
                &net.target,
                &picked.batch(),
                &w,
                &mut td,
                &mut sup,
            )
            .unwrap();
        per.update(&idx, &td).unwrap();
        if update % 3 == 2 {
            sync_target(&net.params, &mut net.target).unwrap();
        }
        for &i in &idx {
            h.u32(i);
        }
        h.f32s(&w);
        h.f32s(&td);
        for v in [
            stats.loss,
            stats.td_loss,
            stats.extra_loss,
            stats.l2_loss,
            stats.grad_norm,
            stats.mean_q,
            stats.mean_target,
            stats.mean_abs_td,
        ] {
            h.f32(v);
        }
    }
    h.f32s(&net.params);
    h.f32s(&net.target);
    h.f32s(learner.adam().m());
    h.f32s(learner.adam().v());
    for &p in per.sum_tree().iter().chain(per.min_tree()) {
        h.u64(p.to_bits());
    }
    h.f32s(&rows.rewards);
    let got = h.finish();
    std::println!("dqn digest: init {init_digest:#018x}, after updates {got:#018x}");
    assert_eq!(init_digest, 0xead3_edef_9c50_2af3);
    assert_eq!(got, 0xfefe_e6f4_0cc9_bfe8);
}
