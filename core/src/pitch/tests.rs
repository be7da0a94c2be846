//! Behaviour and calibration tests of the pitch environment.

use super::env::{ACTIONS, Config, End, Env, Kick, Loss, OBS_LEN, Outcome, ResetError};
use super::physics::{self, Ball, Body, V2};
use super::{
    Action, HALF_WIDTH, Owner, Positions, X_SCALE, X_SCALE_F64, X_SCALE_FX, Y_SCALE, Y_SCALE_F64,
    Y_SCALE_FX, defence,
};
use crate::env::{Env as _, ObserveError, StepError};
use crate::math::{Fx, abs};
use crate::rng::{Purpose, Rng};

fn f(x: f32) -> Fx {
    Fx::from_num(x)
}

fn fl(x: Fx) -> f32 {
    x.to_num::<f32>()
}

fn speed(v: V2) -> f32 {
    crate::math::sqrt(fl(v[0]) * fl(v[0]) + fl(v[1]) * fl(v[1]))
}

/// Everyone far away in the own half; attackers in a row at x = −0.6.
fn quiet() -> Positions {
    Positions {
        attackers: [[-0.6, 0.0], [-0.6, 0.15], [-0.6, -0.15], [-0.7, 0.3]],
        defenders: [
            [0.5, 0.3],
            [0.5, 0.2],
            [0.5, 0.1],
            [0.5, 0.0],
            [0.5, -0.1],
            [0.5, -0.2],
            [0.5, -0.3],
            [0.99, 0.0],
        ],
        ball: [-0.6, 0.0],
    }
}

#[test]
fn metres_per_unit_agree_in_f64_f32_and_fixed_point() {
    // The values themselves (GRF's X_FIELD_SCALE, |Y_FIELD_SCALE|).
    assert_eq!((X_SCALE_F64, Y_SCALE_F64), (54.4, 83.6));
    assert_eq!((X_SCALE, Y_SCALE), (54.4f32, 83.6f32));
    // The fixed-point constants are the f64 values rounded to the nearest 2^-32 ...
    assert_eq!(Fx::from_num(X_SCALE_F64), X_SCALE_FX);
    assert_eq!(Fx::from_num(Y_SCALE_F64), Y_SCALE_FX);
    // ... and round to the f32 constants.
    assert_eq!(physics::to_f32(X_SCALE_FX), X_SCALE);
    assert_eq!(physics::to_f32(Y_SCALE_FX), Y_SCALE);
    // The goal line (55 m) and the touchline clamp in GRF units.
    assert!(abs(fl(physics::GOAL_LINE_X) / X_SCALE - 1.011) < 1e-3);
    assert!(fl(physics::PLAYER_MAX[1]) / Y_SCALE > HALF_WIDTH);
}

fn env_with(cfg: Config, start: &Positions, holder: Option<usize>, seed: u64) -> Env {
    let mut e = Env::new(cfg).unwrap();
    e.reset_to(seed, start, holder).unwrap();
    e
}

fn act(e: &mut Env, a: [Action; 4]) -> crate::env::Status {
    let mut r = [0.0; 4];
    e.step_typed(&a, &mut r).unwrap()
}

fn run_until_done(e: &mut Env, a: [Action; 4], max: u32) -> Option<Outcome> {
    for _ in 0..max {
        if act(e, a).done() {
            return e.outcome();
        }
    }
    None
}

const IDLE: [Action; 4] = [Action::Idle; 4];

// ---- refusals ---------------------------------------------------------------------------

#[test]
fn wrong_action_count_is_refused_with_state_unchanged() {
    let mut e = Env::new(Config::DEFAULT).unwrap();
    e.reset(3);
    let d = e.digest();
    let mut r = [0.0; 4];
    assert_eq!(
        e.step(&[0, 0, 0], &mut r),
        Err(StepError::WrongActionCount {
            expected: 4,
            got: 3
        })
    );
    assert!(e.step(&[0, 0, 0, 0, 0], &mut r).is_err());
    assert_eq!(e.digest(), d);
}

#[test]
fn out_of_range_action_is_refused_with_state_unchanged() {
    let mut e = Env::new(Config::DEFAULT).unwrap();
    e.reset(3);
    let d = e.digest();
    let mut r = [7.0; 4];
    assert_eq!(
        e.step(&[0, 12, 0, 0], &mut r),
        Err(StepError::ActionOutOfRange {
            agent: 1,
            action: 12,
            count: ACTIONS
        })
    );
    assert_eq!(r, [7.0; 4]);
    assert_eq!(e.digest(), d);
}

#[test]
fn short_reward_buffer_is_refused_with_state_unchanged() {
    let mut e = Env::new(Config::DEFAULT).unwrap();
    let d = e.digest();
    let mut r = [0.0; 3];
    assert_eq!(
        e.step(&[0; 4], &mut r),
        Err(StepError::RewardBufferTooSmall { needed: 4, got: 3 })
    );
    assert_eq!(e.digest(), d);
}

#[test]
fn stepping_after_the_end_is_refused_until_reset() {
    let mut cfg = Config::DEFAULT;
    cfg.max_steps = 2;
    let mut e = Env::new(cfg).unwrap();
    let mut r = [0.0; 4];
    assert!(!e.step(&[0; 4], &mut r).unwrap().done());
    assert!(e.step(&[0; 4], &mut r).unwrap().truncated);
    let d = e.digest();
    assert_eq!(e.step(&[0; 4], &mut r), Err(StepError::EpisodeOver));
    assert_eq!(e.digest(), d);
    e.reset(1);
    assert!(e.step(&[0; 4], &mut r).is_ok());
}

#[test]
fn bad_frames_are_refused_with_state_unchanged() {
    let mut e = Env::new(Config::DEFAULT).unwrap();
    e.reset(9);
    let d = e.digest();
    let mut p = quiet();
    p.attackers[2][0] = f32::NAN;
    assert_eq!(e.reset_to(1, &p, None), Err(ResetError::NonFinite));
    let mut p = quiet();
    p.ball[1] = 0.6;
    assert_eq!(e.reset_to(1, &p, None), Err(ResetError::OutOfBounds));
    assert_eq!(
        e.reset_to(1, &quiet(), Some(4)),
        Err(ResetError::NoSuchHolder(4))
    );
    assert_eq!(e.digest(), d);
}

#[test]
fn bad_configurations_are_refused() {
    let mut c = Config::DEFAULT;
    c.max_steps = 0;
    assert!(Env::new(c).is_err());
    let mut c = Config::DEFAULT;
    c.difficulty = f32::NAN;
    assert!(Env::new(c).is_err());
    let mut c = Config::DEFAULT;
    c.reward.grid[2][3] = f32::INFINITY;
    assert!(Env::new(c).is_err());
    let mut c = Config::DEFAULT;
    c.attacker_speed = -1.0;
    assert!(Env::new(c).is_err());
}

#[test]
fn observe_refuses_unknown_agents_and_short_buffers() {
    let e = Env::new(Config::DEFAULT).unwrap();
    let mut o = [0.0; OBS_LEN];
    assert_eq!(
        e.observe(4, &mut o),
        Err(ObserveError::NoSuchAgent {
            agent: 4,
            agents: 4
        })
    );
    let mut short = [0.0; 60];
    assert!(matches!(
        e.observe(0, &mut short),
        Err(ObserveError::BufferTooSmall {
            needed: 61,
            got: 60
        })
    ));
}

// ---- starts -----------------------------------------------------------------------------

#[test]
fn holder_defaults_to_the_attacker_nearest_the_ball() {
    let mut p = quiet();
    p.ball = [-0.6, 0.14];
    let e = env_with(Config::DEFAULT, &p, None, 1);
    assert_eq!(e.owner(), Owner::Attacker(1));
    let e = env_with(Config::DEFAULT, &p, Some(3), 1);
    assert_eq!(e.owner(), Owner::Attacker(3));
    // The ball sits at the holder's feet, 0.37 m ahead (facing +x at rest).
    let b = e.ball().xy();
    let h = e.attackers()[3].pos;
    assert!(abs(fl(b[0] - h[0]) - 0.37) < 1e-6);
}

#[test]
fn default_reset_starts_from_the_configured_scenario() {
    let e = Env::new(Config::DEFAULT).unwrap();
    let p = e.positions();
    assert_eq!(e.owner(), Owner::Attacker(0));
    for (a, b) in p
        .defenders
        .iter()
        .zip(super::env::DEFAULT_START.defenders.iter())
    {
        assert!(abs(a[0] - b[0]) < 1e-6 && abs(a[1] - b[1]) < 1e-6);
    }
}

#[test]
fn reset_equals_reset_to_the_configured_start() {
    let mut a = Env::new(Config::DEFAULT).unwrap();
    let mut b = Env::new(Config::DEFAULT).unwrap();
    let mut r = [0.0; 4];
    a.step(&[5, 11, 3, 10], &mut r).unwrap();
    a.reset(77);
    b.reset_to(77, &super::env::DEFAULT_START, None).unwrap();
    assert_eq!(a.digest(), b.digest());
}

// ---- episode ends -----------------------------------------------------------------------

#[test]
fn episode_truncates_after_max_steps() {
    let mut cfg = Config::DEFAULT;
    cfg.tackle_scale = 0.0;
    let mut e = env_with(cfg, &quiet(), None, 5);
    let mut r = [0.0; 4];
    for t in 1..=100 {
        let s = e.step(&[0; 4], &mut r).unwrap();
        assert_eq!(s.truncated, t == 100, "step {t}");
        assert!(!s.terminated);
    }
    assert_eq!(e.outcome(), Some(Outcome::Truncated));
}

/// A lone attacker 6 m out in front of an open goal (keeper off his line).
fn open_goal() -> Positions {
    let mut p = quiet();
    p.attackers[0] = [0.89, 0.0];
    p.ball = [0.89, 0.0];
    p.defenders[7] = [0.6, 0.4];
    p
}

#[test]
fn episode_ends_on_a_goal() {
    // From 6 m, centre aim with the ±4.5 m spread of GRF's shots: most go in, the rest
    // wide (out); every goal is flagged.
    let mut goals = 0;
    for seed in 0..40 {
        let mut e = env_with(Config::DEFAULT, &open_goal(), Some(0), seed);
        let mut r = [0.0; 4];
        let s = e.step(&[11, 0, 0, 0], &mut r).unwrap();
        assert!(e.events().shot.is_some());
        assert_eq!(r, [1.0; 4], "shot reward, uniform grid");
        let o = if s.done() {
            e.outcome()
        } else {
            run_until_done(&mut e, IDLE, 10)
        };
        match o {
            Some(Outcome::Goal) => {
                assert!(e.events().goal);
                goals += 1;
            }
            Some(Outcome::Out) => assert!(e.events().out),
            other => panic!("seed {seed}: {other:?}"),
        }
    }
    assert!((26..=38).contains(&goals), "{goals} of 40 from 6 m");
}

#[test]
fn shot_reward_is_weighted_by_the_grid_cell() {
    let mut cfg = Config::DEFAULT;
    cfg.reward.grid[4][4] = 0.25;
    let mut e = env_with(cfg, &open_goal(), Some(0), 1);
    let mut r = [0.0; 4];
    e.step(&[11, 0, 0, 0], &mut r).unwrap();
    assert_eq!(r, [0.25; 4]);
}

#[test]
fn episode_ends_when_a_defender_wins_the_ball() {
    let mut cfg = Config::DEFAULT;
    cfg.tackle_scale = 20.0;
    let mut p = quiet();
    p.defenders[3] = [-0.59, 0.0];
    let mut e = env_with(cfg, &p, Some(0), 2);
    assert_eq!(run_until_done(&mut e, IDLE, 30), Some(Outcome::Lost));
    assert!(matches!(e.owner(), Owner::Defender(_)));
    assert_eq!(e.events().lost, Some(0));
    assert_eq!(e.end(), Some(End::Lost(Loss::Tackle)));
    assert_eq!(e.last_kick(), None);
}

#[test]
fn episode_ends_when_the_ball_goes_out() {
    let mut p = quiet();
    p.attackers[0] = [-0.6, 0.40];
    p.ball = [-0.6, 0.40];
    let mut e = env_with(Config::DEFAULT, &p, Some(0), 2);
    let a = [Action::Bottom, Action::Idle, Action::Idle, Action::Idle];
    assert_eq!(run_until_done(&mut e, a, 40), Some(Outcome::Out));
    assert!(e.events().out);
}

#[test]
fn episode_ends_on_offside() {
    let mut p = quiet();
    p.attackers[0] = [0.3, 0.0];
    p.attackers[1] = [0.62, 0.0];
    p.ball = [0.3, 0.0];
    for (i, d) in p.defenders.iter_mut().take(7).enumerate() {
        *d = [-0.5, if i % 2 == 0 { 0.4 } else { -0.4 }];
    }
    let mut e = env_with(Config::DEFAULT, &p, Some(0), 4);
    let a = [Action::ShortPass, Action::Idle, Action::Idle, Action::Idle];
    act(&mut e, a);
    assert_eq!(e.offside_flags(), 1 << 1);
    assert_eq!(run_until_done(&mut e, IDLE, 40), Some(Outcome::Offside));
    assert_eq!(e.events().offside, Some(1));
    // Without the rule the same pass is received.
    let mut cfg = Config::DEFAULT;
    cfg.offside = false;
    let mut e = env_with(cfg, &p, Some(0), 4);
    act(&mut e, a);
    for _ in 0..40 {
        act(&mut e, IDLE);
        if e.owner() == Owner::Attacker(1) {
            break;
        }
    }
    assert_eq!(e.owner(), Owner::Attacker(1));
}

#[test]
fn episode_ends_on_an_own_goal_as_conceded() {
    let mut p = quiet();
    p.attackers[0] = [-0.9, 0.0];
    p.attackers[1] = [-1.06, 0.0];
    p.ball = [-0.9, 0.0];
    let mut e = env_with(Config::DEFAULT, &p, Some(0), 4);
    let a = [Action::Left, Action::Idle, Action::Idle, Action::Idle];
    act(&mut e, a);
    let a = [Action::ShortPass, Action::Idle, Action::Idle, Action::Idle];
    act(&mut e, a);
    assert_eq!(run_until_done(&mut e, IDLE, 30), Some(Outcome::Conceded));
    assert!(e.events().conceded);
}

#[test]
fn a_pass_to_a_free_teammate_is_received() {
    let mut p = quiet();
    p.attackers[0] = [0.0, 0.0];
    p.attackers[1] = [0.0, 0.15];
    p.ball = [0.0, 0.0];
    let mut e = env_with(Config::DEFAULT, &p, Some(0), 4);
    let a = [Action::Bottom, Action::Idle, Action::Idle, Action::Idle];
    act(&mut e, a);
    let a = [Action::ShortPass, Action::Idle, Action::Idle, Action::Idle];
    act(&mut e, a);
    let mut r = [0.0; 4];
    for _ in 0..30 {
        e.step_typed(&IDLE, &mut r).unwrap();
        if e.events().receive.is_some() {
            break;
        }
    }
    assert_eq!(e.events().receive, Some(1));
    assert_eq!(e.owner(), Owner::Attacker(1));
    assert_eq!(r, [0.1; 4]);
}

#[test]
fn a_shot_into_a_defender_is_blocked() {
    // A defender 1.6 m in front of the shooter, on the line to goal: his body (0.5 m)
    // stops most shots; whatever gets past him does not count as a block.
    let mut p = open_goal();
    p.attackers[0] = [0.8, 0.0];
    p.ball = [0.8, 0.0];
    p.defenders[0] = [0.83, 0.0];
    let mut blocks = 0;
    for seed in 0..20 {
        let mut e = env_with(Config::DEFAULT, &p, Some(0), seed);
        let a = [Action::Shot, Action::Idle, Action::Idle, Action::Idle];
        act(&mut e, a);
        let mut blocked = e.events().block;
        for _ in 0..3 {
            if blocked || e.is_over() {
                break;
            }
            act(&mut e, IDLE);
            blocked = e.events().block;
        }
        blocks += blocked as u32;
    }
    assert!(blocks >= 12, "{blocks} of 20 blocked");
}

// ---- observation ------------------------------------------------------------------------

#[test]
fn observation_layout_has_one_hots_and_minus_one_padding() {
    let e = Env::new(Config::DEFAULT).unwrap();
    let p = e.positions();
    for agent in 0..4 {
        let mut o = [0.0; OBS_LEN];
        e.observe(agent, &mut o).unwrap();
        for i in 0..4 {
            assert_eq!(o[2 * i], p.attackers[i][0]);
            assert_eq!(o[2 * i + 1], p.attackers[i][1]);
        }
        assert!(o[8..22].iter().all(|&v| v == -1.0));
        for i in 0..8 {
            assert_eq!(o[22 + 2 * i], p.defenders[i][0]);
            assert_eq!(o[23 + 2 * i], p.defenders[i][1]);
        }
        assert!(o[38..44].iter().all(|&v| v == -1.0));
        assert_eq!([o[44], o[45]], p.ball);
        assert!(abs(o[46] - 0.11) < 1e-6);
        assert_eq!(&o[47..50], &[1.0, 0.0, 0.0], "attackers hold the ball");
        for k in 0..11 {
            assert_eq!(o[50 + k], if k == agent { 1.0 } else { 0.0 });
        }
    }
}

#[test]
fn observation_holder_one_hot_follows_the_ball() {
    let mut e = env_with(Config::DEFAULT, &open_goal(), Some(0), 1);
    act(
        &mut e,
        [Action::Shot, Action::Idle, Action::Idle, Action::Idle],
    );
    let mut o = [0.0; OBS_LEN];
    if e.owner() == Owner::Free {
        e.observe(2, &mut o).unwrap();
        assert_eq!(&o[47..50], &[0.0, 0.0, 1.0]);
    }
    let mut cfg = Config::DEFAULT;
    cfg.tackle_scale = 20.0;
    let mut p = quiet();
    p.defenders[3] = [-0.59, 0.0];
    let mut e = env_with(cfg, &p, Some(0), 2);
    run_until_done(&mut e, IDLE, 30);
    e.observe(0, &mut o).unwrap();
    assert_eq!(&o[47..50], &[0.0, 1.0, 0.0]);
}

// ---- determinism and conformance --------------------------------------------------------

fn rollout_digests(seed: u64, steps: u32, out: &mut [u64]) {
    let mut e = Env::new(Config::DEFAULT).unwrap();
    e.reset(seed);
    let mut rng = Rng::stream(seed, 0, Purpose::SCRIPT);
    let mut r = [0.0; 4];
    let mut episode = 0;
    for d in out.iter_mut().take(steps as usize) {
        let a = [rng.below(12), rng.below(12), rng.below(12), rng.below(12)];
        let s = e.step(&a, &mut r).unwrap();
        *d = e.digest();
        if s.done() {
            episode += 1;
            e.reset(Rng::derive_seed(seed, episode));
        }
    }
}

#[test]
fn same_seed_gives_the_same_digests() {
    let mut a = [0u64; 500];
    let mut b = [0u64; 500];
    rollout_digests(17, 500, &mut a);
    rollout_digests(17, 500, &mut b);
    assert_eq!(a, b);
    rollout_digests(18, 500, &mut b);
    assert_ne!(a, b);
}

#[test]
fn random_rollouts_stay_finite_and_reset_after_the_end() {
    let mut e = Env::new(Config::DEFAULT).unwrap();
    let mut rng = Rng::stream(5, 0, Purpose::SCRIPT);
    let mut r = [0.0; 4];
    let mut o = [0.0; OBS_LEN];
    let mut counts = [0u32; 7];
    let mut losses = [0u32; 6];
    let mut episode = 0;
    // An observer's account of the episode, as `soccerlab pitch rollout` kept it before the
    // environment classified its ends: the carrier's last kick, and whether the carrier
    // kept the ball at his feet in the last step.
    let mut last_kick = None;
    for _ in 0..30_000 {
        let a = [rng.below(12), rng.below(12), rng.below(12), rng.below(12)];
        let dribbling = match e.owner() {
            Owner::Attacker(c) => {
                let kick = match Action::from_index(a[c as usize]) {
                    Some(Action::Shot) => Some(Kick::Shot),
                    Some(Action::HighPass | Action::ShortPass) => Some(Kick::Pass),
                    _ => None,
                };
                last_kick = kick.or(last_kick);
                kick.is_none()
            }
            _ => false,
        };
        let s = e.step(&a, &mut r).unwrap();
        assert_eq!(e.last_kick(), last_kick);
        assert!(r.iter().all(|x| x.is_finite()));
        for agent in 0..4 {
            e.observe(agent, &mut o).unwrap();
            assert!(o.iter().all(|x| x.is_finite() && abs(*x) <= 25.0));
            assert!(o[..44].iter().all(|x| abs(*x) <= 1.07));
        }
        if s.done() {
            let end = e.end().unwrap();
            assert_eq!(Some(end.outcome()), e.outcome());
            if let End::Lost(l) = end {
                let ev = e.events();
                let keeper = Owner::Defender(super::KEEPER as u8);
                let want = if ev.block && e.owner() == keeper {
                    Loss::Save
                } else if ev.block {
                    Loss::Block
                } else if dribbling {
                    Loss::Tackle
                } else {
                    match last_kick {
                        Some(Kick::Pass) => Loss::PassIntercepted,
                        Some(Kick::Shot) => Loss::ShotIntercepted,
                        None => Loss::Intercepted,
                    }
                };
                assert_eq!(l, want, "episode {episode}");
                losses[l as usize] += 1;
            }
            last_kick = None;
            let code = match e.outcome().unwrap() {
                Outcome::Goal => 0,
                Outcome::Conceded => 1,
                Outcome::Lost => 2,
                Outcome::Offside => 3,
                Outcome::Out => 4,
                Outcome::Truncated => 5,
            };
            counts[code] += 1;
            episode += 1;
            e.reset(episode);
            assert!(!e.is_over());
            assert_eq!(e.steps(), 0);
        }
    }
    // Random play loses the ball, goes out, is offside and sometimes scores or runs out
    // of time; every episode ends. It loses the ball to tackles and to interceptions of
    // passes and shots.
    assert!(counts[2] > 0 && counts[4] > 0, "{counts:?}");
    assert!(
        losses[2] > 0 && losses[3] > 0 && losses[4] > 0,
        "{losses:?}"
    );
}

#[test]
fn render_draws_every_player_and_the_ball() {
    let e = Env::new(Config::DEFAULT).unwrap();
    let mut s: heapless::String<4096> = heapless::String::new();
    e.render(&mut s).unwrap();
    assert!(s.starts_with("t 0 owner attacker 0"));
    for g in [
        '1', '2', '3', 'a', 'b', 'c', 'd', 'e', 'f', 'g', 'K', 'o', '[', ']',
    ] {
        assert!(s.contains(g), "{g} missing:\n{s}");
    }
    assert_eq!(s.lines().count(), 22);
}

// ---- calibration (reference/pitch-calibration.md) ----------------------------------------

/// Speeds of a player accelerating from rest towards `target` m/s along x.
fn run_up(target: f32, steps: usize, out: &mut [f32]) {
    let mut b = Body::default();
    for v in out.iter_mut().take(steps) {
        physics::move_body(&mut b, [f(target), Fx::ZERO]);
        *v = speed(b.vel);
    }
}

#[test]
fn calibration_run_up_from_rest_lies_between_grf_p90_and_p99() {
    // §1.4: k = 1, 2, 3, 5, 8, 10, 15, 20, 25 steps; tolerance p90 − 0.4 ≤ v ≤ p99 + 0.2.
    let ks = [1, 2, 3, 5, 8, 10, 15, 20, 25];
    let p90 = [1.67, 2.60, 3.25, 4.02, 4.87, 5.00, 5.21, 5.61, 5.84];
    let p99 = [2.05, 2.95, 3.63, 4.95, 6.05, 6.70, 7.44, 7.67, 7.74];
    let mut v = [0.0; 25];
    run_up(8.0, 25, &mut v);
    for i in 0..ks.len() {
        let s = v[ks[i] - 1];
        assert!(s >= p90[i] - 0.4 && s <= p99[i] + 0.2, "k {}: {s}", ks[i]);
    }
    assert!(v.iter().all(|&s| s <= 8.0 + 1e-4), "sprint cap 8.0");
    // The run plateau (5.0 m/s) and the jog (3.5) are reached and held.
    let mut w = [0.0; 40];
    run_up(5.0, 40, &mut w);
    assert!(abs(w[39] - 5.0) < 0.01 && w.iter().all(|&s| s <= 5.0 + 1e-4));
    run_up(3.5, 40, &mut w);
    assert!(abs(w[39] - 3.5) < 0.01);
}

#[test]
fn calibration_stop_from_a_sprint_lies_between_grf_p1_and_p10() {
    let p1 = [5.95, 3.79, 1.69, 0.84, 0.23];
    let p10 = [7.33, 6.03, 4.92, 3.64, 3.27];
    let mut b = Body {
        pos: [Fx::ZERO; 2],
        vel: [f(8.0), Fx::ZERO],
    };
    for k in 0..5 {
        physics::move_body(&mut b, [Fx::ZERO; 2]);
        let s = speed(b.vel);
        assert!(s >= p1[k] - 0.05 && s <= p10[k] + 0.05, "k {}: {s}", k + 1);
    }
}

#[test]
fn calibration_turn_rate_stays_under_the_grf_p99() {
    // §1.5 p99: 12.2° per step at 7.5–8 m/s, 20.6° at 6–7.5, 33.1° at 4–6.
    for (s0, cap_deg) in [(7.75f32, 12.2f32), (6.5, 20.6), (5.0, 33.1)] {
        for (tx, ty) in [(0.0f32, 8.0f32), (-8.0, 0.0), (-5.66, 5.66), (0.0, 5.0)] {
            let mut b = Body {
                pos: [Fx::ZERO; 2],
                vel: [f(s0), Fx::ZERO],
            };
            let v0 = b.vel;
            physics::move_body(&mut b, [f(tx), f(ty)]);
            let v1 = b.vel;
            let (a, c) = ([fl(v0[0]), fl(v0[1])], [fl(v1[0]), fl(v1[1])]);
            let cross = a[0] * c[1] - a[1] * c[0];
            let dot = a[0] * c[0] + a[1] * c[1];
            let deg = libm::atan2f(abs(cross), dot) * 57.29578;
            assert!(deg <= cap_deg, "{s0} m/s to ({tx}, {ty}): {deg}°");
        }
    }
}

#[test]
fn calibration_rolling_deceleration_matches_grf_within_15_percent() {
    // §2.4 binned medians of Δv per step at the bin centres.
    let bins = [
        (3.0f32, -0.21f32),
        (5.0, -0.29),
        (7.0, -0.39),
        (9.0, -0.55),
        (11.5, -0.83),
        (14.5, -1.15),
        (18.0, -1.75),
    ];
    for (v0, want) in bins {
        let mut b = Ball {
            pos: [Fx::ZERO, Fx::ZERO, physics::BALL_RADIUS],
            vel: [f(v0), Fx::ZERO, Fx::ZERO],
        };
        physics::step_ball(&mut b);
        let dv = fl(b.vel[0]) - v0;
        assert!(
            abs(dv - want) <= 0.15 * abs(want),
            "{v0} m/s: {dv} vs {want}"
        );
    }
    // Engine model: stops after 5.6 / 13.5 / 24.2 m from 5 / 10 / 20 m/s.
    for (v0, want) in [(5.0f32, 5.6f32), (10.0, 13.5), (20.0, 24.2)] {
        let mut b = Ball {
            pos: [Fx::ZERO, Fx::ZERO, physics::BALL_RADIUS],
            vel: [f(v0), Fx::ZERO, Fx::ZERO],
        };
        let mut steps = 0;
        while b.vel[0] > Fx::ZERO && steps < 200 {
            physics::step_ball(&mut b);
            steps += 1;
        }
        let d = fl(b.pos[0]);
        assert!(
            abs(d - want) <= 0.15 * want,
            "{v0} m/s: stops after {d} m vs {want}"
        );
    }
}

#[test]
fn calibration_flight_drag_and_bounce_match_grf() {
    // §2.6: per-step horizontal ratio in the air 0.977 at 10–20 m/s (±0.01).
    let mut b = Ball {
        pos: [Fx::ZERO, Fx::ZERO, f(3.0)],
        vel: [f(15.0), Fx::ZERO, Fx::ZERO],
    };
    physics::step_ball(&mut b);
    let ratio = fl(b.vel[0]) / 15.0;
    assert!(abs(ratio - 0.977) < 0.01, "{ratio}");
    // §2.7: vz ← 0.62·|vz| − 0.06 and horizontal × 0.8 at a bounce.
    let mut b = Ball {
        pos: [Fx::ZERO, Fx::ZERO, f(0.2)],
        vel: [f(5.0), Fx::ZERO, f(-4.0)],
    };
    assert!(physics::step_ball(&mut b));
    let vz_in = 4.0 * (1.0 - 0.0015 * crate::math::sqrt(41.0)) + 0.981;
    assert!(abs(fl(b.vel[2]) - (0.62 * vz_in - 0.06)) < 0.01);
}

/// Ball heights and speeds of a kick by attacker 0 from `p` with direction `dir`.
fn kick_trace(p: &Positions, dir: Action, kick: Action, seed: u64, z: &mut [f32], v: &mut [f32]) {
    let mut cfg = Config::DEFAULT;
    cfg.tackle_scale = 0.0;
    let mut e = env_with(cfg, p, Some(0), seed);
    act(&mut e, [dir, Action::Idle, Action::Idle, Action::Idle]);
    act(&mut e, [kick, Action::Idle, Action::Idle, Action::Idle]);
    let mut prev = e.ball().pos;
    for i in 0..z.len() {
        z[i] = fl(e.ball().pos[2]);
        v[i] = 0.0;
        if e.is_over() || e.owner() != Owner::Free {
            continue;
        }
        act(&mut e, IDLE);
        let b = e.ball().pos;
        v[i] = 10.0 * speed([b[0] - prev[0], b[1] - prev[1]]);
        prev = b;
    }
}

#[test]
fn calibration_shot_release_speed_and_height_match_grf() {
    // §2.3: horizontal release 33.0 m/s median (p10 23.1, p90 36.6), 87 % under 2.5 m at
    // the line. Here the launch is 33 m/s and the first step's displacement a little less
    // (air drag), within [30, 36.6]; from 16 m, ≥ 80 % of the balls cross under the bar.
    let mut p = quiet();
    p.attackers[0] = [0.71, 0.0];
    p.ball = [0.71, 0.0];
    p.defenders[7] = [0.6, 0.4];
    let mut under = 0;
    for seed in 0..50 {
        let mut z = [0.0; 8];
        let mut v = [0.0; 8];
        kick_trace(&p, Action::Right, Action::Shot, seed, &mut z, &mut v);
        assert!(v[0] >= 30.0 && v[0] <= 36.6, "seed {seed}: {}", v[0]);
        let mut e = env_with(Config::DEFAULT, &p, Some(0), seed);
        act(
            &mut e,
            [Action::Right, Action::Idle, Action::Idle, Action::Idle],
        );
        act(
            &mut e,
            [Action::Shot, Action::Idle, Action::Idle, Action::Idle],
        );
        if run_until_done(&mut e, IDLE, 20) == Some(Outcome::Goal) {
            under += 1;
        }
    }
    assert!(
        under >= 40,
        "{under} of 50 shots from 16 m scored (under the bar, inside the posts)"
    );
}

#[test]
fn calibration_passes_follow_the_grf_release_fits() {
    // §2.1–2.2: ground v₀ = 7.5 + 0.68 d (hop apex ≈ 0.3 m); high v₀,h = 8.2 + 0.42 d at
    // 23°, apex within the high-pass p10–p90 (1.0 to 3.18 m) for d = 15 m.
    let mut p = quiet();
    p.attackers[0] = [0.0, 0.0];
    p.attackers[1] = [15.0 / X_SCALE, 0.0];
    p.ball = [0.0, 0.0];
    let mut z = [0.0; 30];
    let mut v = [0.0; 30];
    kick_trace(&p, Action::Right, Action::ShortPass, 1, &mut z, &mut v);
    let want = 7.5 + 0.68 * (15.0 - 0.37 - 0.44);
    assert!(abs(v[0] - want) < 1.0, "ground release {} vs {want}", v[0]);
    let apex = z.iter().fold(0.0f32, |a, &b| crate::math::max(a, b));
    assert!(apex > 0.2 && apex < 0.45, "ground-pass hop apex {apex}");
    kick_trace(&p, Action::Right, Action::HighPass, 1, &mut z, &mut v);
    let apex = z.iter().fold(0.0f32, |a, &b| crate::math::max(a, b));
    assert!((1.0..=3.18).contains(&apex), "high-pass apex {apex}");
}

#[test]
fn calibration_control_radius_is_one_metre() {
    // §3 / §7: a slow ball passing 0.9 m from a player is controlled, 1.1 m is not.
    for (offset, controlled) in [(0.9f32, true), (1.1, false)] {
        let mut e = env_with(Config::DEFAULT, &quiet(), Some(0), 1);
        let a = e.attackers()[2].pos;
        e.set_free_ball(Ball {
            pos: [a[0] - f(3.0), a[1] + f(offset), physics::BALL_RADIUS],
            vel: [f(8.0), Fx::ZERO, Fx::ZERO],
        });
        for _ in 0..10 {
            act(&mut e, IDLE);
        }
        assert_eq!(
            e.owner() == Owner::Attacker(2),
            controlled,
            "offset {offset}"
        );
    }
}

#[test]
fn calibration_keeper_positions_follow_grf() {
    // §4: ball within 35 m at 15–30° from the goal centre: |y| 0.85 m, depth 0.84 m; ball
    // beyond 58 m: 9.4 m out at y = 0.
    let ang = 22.5f32 * (core::f32::consts::PI / 180.0);
    let (s, c) = (libm::sinf(ang), libm::cosf(ang));
    let ball = [f(55.0 - 30.0 * c), f(30.0 * s)];
    let k = defence::keeper_spot(ball);
    assert!(
        abs(fl(k[1]) - 0.85) < 0.1 && abs(55.0 - fl(k[0]) - 0.84) < 0.1,
        "{k:?}"
    );
    let k = defence::keeper_spot([f(-10.0), f(5.0)]);
    assert!(abs(fl(k[0]) - 45.6) < 1e-3 && k[1] == Fx::ZERO);
    // Defensive line: 0.585·ball_x + 0.271 u at ball x = −0.5 u.
    let l = fl(defence::line_x(f(-0.5 * X_SCALE))) / X_SCALE;
    assert!(abs(l - (0.585 * -0.5 + 0.271)) < 0.001);
}

#[test]
fn calibration_dribble_distance_grows_with_speed() {
    // §2.8: median ball–carrier distance 0.37 m standing, 0.70 at 4–6 m/s (±0.1).
    let mut cfg = Config::DEFAULT;
    cfg.tackle_scale = 0.0;
    let mut e = env_with(cfg, &quiet(), Some(0), 1);
    let gap = |e: &Env| {
        let (b, a) = (e.ball().xy(), e.attackers()[0].pos);
        speed([b[0] - a[0], b[1] - a[1]])
    };
    assert!(abs(gap(&e) - 0.37) < 0.01);
    for _ in 0..30 {
        act(
            &mut e,
            [Action::Right, Action::Idle, Action::Idle, Action::Idle],
        );
    }
    assert!(abs(gap(&e) - 0.70) < 0.1, "{}", gap(&e));
}
