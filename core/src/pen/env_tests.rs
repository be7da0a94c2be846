//! Behaviour tests of the Pen Football environment, drills, rewards and batching.

use super::drill::{self, BlockReject, Drill, DrillError, History};
use super::env::{Config, ConfigError, Env, MatchResult, Mode};
use super::reward::{Reward, RewardError};
use super::*;
use crate::batch::{self, BatchError, Buffer, Buffers, Slot};
use crate::env::{Env as _, StepError};
use crate::rng::{Purpose, Rng};

fn events() -> TickEvents {
    TickEvents {
        red: PlayerEvents::default(),
        blue: PlayerEvents::default(),
        scored: None,
        ball_hit_left_wall: false,
        ball_hit_right_wall: false,
        ball_pos: [0.0, 0.0],
        red_pos: [0.0, 0.0],
        terminated: false,
        truncated: false,
        time_steps: 1,
    }
}

fn all_configs() -> [Config; 14] {
    let mut v = [Config::two_player(Preset::Default); 14];
    v[1] = Config::two_player(Preset::Classic);
    v[2].reward = Reward::PAPER;
    v[3] = Config::two_player(Preset::Classic);
    v[3].end_on_goal = false;
    v[4].match_cap = Some(500);
    v[5] = Config::curriculum(Preset::Default);
    for (i, d) in Drill::ALL.iter().enumerate() {
        v[6 + i] = Config::drill(Preset::Default, *d, if d.uses_par() { -0.5 } else { 0.0 });
    }
    v
}

// ---------------------------------------------------------------- start distributions

#[test]
fn every_drill_start_respects_its_ranges() {
    let rules = Rules::of(Preset::Default);
    for d in Drill::ALL {
        let mut rng = Rng::stream(3, 0, Purpose::ENV);
        let n = if d.uses_par() { 4000 } else { 300 };
        let mut floor = 0u32;
        let mut sum_vx = 0.0f64;
        let mut sum_vx2 = 0.0f64;
        for _ in 0..n {
            let s = d.sample_start(rules, &mut rng);
            let [rx, ry, _rvx, _rvy, b0, b1, b2, b3, bx, by, bvx, _bvy] = s;
            assert_eq!([b0, b1, b2, b3], drill::BLUE_START, "{}", d.name());
            assert!(
                (-1.0..=by).contains(&ry),
                "{}: red y {ry} ball y {by}",
                d.name()
            );
            match d {
                Drill::Block | Drill::BlockNoBounce => {
                    assert!((-0.5..=0.9).contains(&bx));
                    assert!((-1.0..=1.0).contains(&by));
                    assert!((-1.8..=-0.2).contains(&bvx));
                    assert!((-1.0..=bx).contains(&rx));
                }
                _ => {
                    assert!((-0.9..=0.9).contains(&bx));
                    assert!((-1.0..=1.0).contains(&by));
                    floor += (by == -1.0) as u32;
                    sum_vx += bvx as f64;
                    sum_vx2 += (bvx as f64) * (bvx as f64);
                    let (lo, hi) = match d {
                        Drill::ShootLeft => (-1.0, bx),
                        Drill::ShootRight => (bx, 1.0),
                        _ => (-1.0, 1.0),
                    };
                    assert!((lo..=hi).contains(&rx), "{}: red x {rx}", d.name());
                }
            }
        }
        if d.uses_par() {
            // clip(U(-1.1, 1), -1, 1): 0.1 / 2.1 = 4.8 % on the floor.
            let p = floor as f64 / n as f64;
            assert!((0.03..0.07).contains(&p), "{}: floor share {p}", d.name());
            // N(0, 3/20).
            let mean = sum_vx / n as f64;
            let sd = crate::math::sqrt_f64(sum_vx2 / n as f64 - mean * mean);
            assert!(mean.abs() < 0.015, "{}: mean {mean}", d.name());
            assert!((sd - 0.15).abs() < 0.01, "{}: sd {sd}", d.name());
        }
    }
}

#[test]
fn drill_reset_puts_the_sampled_state_on_the_board() {
    for d in Drill::ALL {
        let cfg = Config::drill(Preset::Default, d, 0.0);
        let mut env = Env::new(cfg).unwrap();
        env.reset(9);
        let mut rng = Rng::stream(9, 0, Purpose::ENV);
        let start = d.sample_start(env.game().rules, &mut rng);
        let mut want = Game::new(Preset::Default);
        want.preset(&start);
        assert_eq!(env.game(), &want, "{}", d.name());
        assert_eq!(env.ticks(), 0);
        assert_eq!(env.game().blue.x, WALL_X);
        assert_eq!(env.game().blue.y, Fx::from_num(-150));
        assert_eq!(env.drill(), Some((d, 0.0)));
    }
}

#[test]
fn curriculum_draws_drills_with_the_published_weights() {
    let mut rng = Rng::stream(5, 0, Purpose::ENV);
    let mut counts = [0u32; 8];
    let n = 20_000;
    for _ in 0..n {
        let (d, par) = drill::sample_curriculum(&mut rng);
        counts[(d.index() - 1) as usize] += 1;
        let (lo, hi) = d.curriculum_par();
        assert!(par >= lo && par <= hi, "{} par {par}", d.name());
        assert!(d.check_par(par).is_ok());
    }
    for d in Drill::ALL {
        let p = counts[(d.index() - 1) as usize] as f64 / n as f64;
        let want = d.curriculum_weight() as f64 / 100.0;
        assert!((p - want).abs() < 0.015, "{}: {p} vs {want}", d.name());
    }
    assert_eq!(
        Drill::ALL
            .iter()
            .map(|d| d.curriculum_weight())
            .sum::<u32>(),
        100
    );
}

// ---------------------------------------------------------------- blocking starts

#[test]
fn blocking_starts_score_when_untouched_and_are_reachable() {
    for preset in [Preset::Default, Preset::Classic] {
        for d in [Drill::Block, Drill::BlockNoBounce] {
            let no_bounce = d == Drill::BlockNoBounce;
            for seed in 0..30u64 {
                let rules = Rules::of(preset);
                let mut rng = Rng::stream(seed, 0, Purpose::ENV);
                let s = d.sample_start(rules, &mut rng);
                let goal = drill::check_block_start(rules, &s, no_bounce).unwrap();
                assert!(goal <= 90);
                // Simulate the drill itself with an idle red: blue scores untouched.
                let mut env = Env::new(Config::drill(preset, d, 0.0)).unwrap();
                env.reset(seed);
                let mut r = [0.0];
                let mut ground = false;
                loop {
                    let st = env.step(&[0], &mut r).unwrap();
                    assert!(!env.last_tick().red.kicked && !env.last_tick().blue.kicked);
                    ground |= env.last_tick().ball_pos[1] <= -151.0 / 150.0 + 1e-6;
                    if st.done() {
                        assert!(st.terminated, "{} seed {seed}: not scored", d.name());
                        assert_eq!(env.result(), Some(MatchResult::Blue));
                        assert_eq!(env.ticks(), goal);
                        assert!(r[0] <= -10.0 + 10.0 * (goal == 90) as u8 as f32);
                        break;
                    }
                }
                if no_bounce {
                    assert!(!ground, "seed {seed}: bounced");
                }
            }
        }
    }
}

#[test]
fn blocking_fallbacks_pass_every_rule() {
    for preset in [Preset::Default, Preset::Classic] {
        let rules = Rules::of(preset);
        assert!(drill::check_block_start(rules, &drill::BLOCK_FALLBACK, false).is_ok());
        assert!(drill::check_block_start(rules, &drill::BLOCK_NOBOUNCE_FALLBACK, true).is_ok());
    }
}

#[test]
fn block_rule_rejects_slow_balls_touched_balls_and_unreachable_shots() {
    let rules = Rules::of(Preset::Default);
    // A ball at rest in mid-field never scores.
    let rest = [
        -0.9, -1.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0,
    ];
    assert_eq!(
        drill::check_block_start(rules, &rest, false),
        Err(BlockReject::NoGoal)
    );
    // Red idle right in the shot's path touches it.
    let mut touched = drill::BLOCK_FALLBACK;
    touched[0] = touched[8] - 0.02;
    touched[1] = touched[9];
    assert_eq!(
        drill::check_block_start(rules, &touched, false),
        Err(BlockReject::Touched)
    );
    // A high fast shot into the goal from close with red far away on the right.
    let mut far = drill::BLOCK_FALLBACK;
    far[0] = 1.0;
    far[1] = -1.0;
    match drill::check_block_start(rules, &far, false) {
        Err(BlockReject::Unreachable) | Err(BlockReject::Touched) | Ok(_) => {}
        e => panic!("{e:?}"),
    }
}

// ---------------------------------------------------------------- drill rewards

#[test]
fn block_reward_and_limits() {
    let d = Drill::Block;
    let h = History::START;
    let mut ev = events();
    assert_eq!(d.reward(Preset::Default, 0.0, &ev, 5, &h, 50.0), 0.0);
    assert_eq!(d.reward(Preset::Default, 0.0, &ev, 90, &h, 50.0), 10.0);
    ev.scored = Some(Side::Blue);
    assert_eq!(d.reward(Preset::Default, 0.0, &ev, 5, &h, 50.0), -10.0);
    assert!(d.terminated(&ev));
    ev.scored = Some(Side::Red);
    assert_eq!(d.reward(Preset::Default, 0.0, &ev, 5, &h, 50.0), 0.0);
    assert!(d.terminated(&ev));
    assert!(!d.truncated(89) && d.truncated(90));
    assert_eq!(Drill::BlockNoBounce.limit(), 90);
}

#[test]
fn shoot_left_reward_follows_the_formula() {
    let d = Drill::ShootLeft;
    let par = -0.6f32;
    let mut ev = events();
    ev.ball_pos = [0.5, -0.5];
    // No kick yet, no goal: distance shaping and the time penalty.
    let h = History::START;
    let r = d.reward(Preset::Default, par, &ev, 3, &h, 100.0);
    let want = 0.0f32 + 0.0 + 1.0 * (100.0f32 - 20.0) / 400.0 * -0.1 + 1.0 * -0.1;
    assert_eq!(r, want);
    // min_dist is the minimum so far, this tick included.
    let h2 = History {
        red_kicked: false,
        min_red_ball_dist: 40.0,
    };
    let r = d.reward(Preset::Default, par, &ev, 3, &h2, 100.0);
    assert_eq!(r, (40.0f32 - 20.0) / 400.0 * -0.1 + -0.1);
    // First kick: +10, the distance term still counts (no earlier kick).
    ev.red.kicked = true;
    let r = d.reward(Preset::Default, par, &ev, 3, &h2, 15.0);
    assert_eq!(r, 10.0 + (15.0f32 - 20.0) / 400.0 * -0.1 + -0.1);
    // After a kick: no bonus, no distance term.
    let kicked = History {
        red_kicked: true,
        min_red_ball_dist: 15.0,
    };
    assert_eq!(d.reward(Preset::Default, par, &ev, 3, &kicked, 15.0), -0.1);
    // Goal at height -0.5 with par -0.6: 40 (2 - 0.1).
    ev.red.kicked = false;
    ev.scored = Some(Side::Red);
    let r = d.reward(Preset::Default, par, &ev, 3, &kicked, 15.0);
    assert_eq!(r, 40.0 * (2.0 - crate::math::abs(-0.5f32 - par)));
    assert!(d.terminated(&ev));
    // The dead t == 180 term: classic keeps it, default drops it (quirk 10).
    ev.scored = None;
    let c = d.reward(Preset::Classic, par, &ev, 180, &kicked, 15.0);
    let f = d.reward(Preset::Default, par, &ev, 180, &kicked, 15.0);
    assert_eq!(c, f - 10.0);
    assert_eq!(
        d.reward(Preset::Classic, par, &ev, 120, &kicked, 15.0),
        d.reward(Preset::Default, par, &ev, 120, &kicked, 15.0)
    );
    assert!(!d.truncated(119) && d.truncated(120));
}

#[test]
fn shoot_right_and_wall_rewards_follow_the_formulas() {
    let h = History::START;
    let mut ev = events();
    ev.ball_pos = [0.99, 0.25];
    for d in [Drill::ShootRight, Drill::HitLeftWall, Drill::HitRightWall] {
        assert_eq!(
            d.reward(Preset::Default, 0.5, &ev, 4, &h, 9.0),
            0.0,
            "{}",
            d.name()
        );
        assert!(!d.terminated(&ev));
        assert_eq!(d.limit(), 120);
    }
    ev.scored = Some(Side::Red);
    assert_eq!(
        Drill::ShootRight.reward(Preset::Default, 0.5, &ev, 4, &h, 9.0),
        40.0 * 1.75
    );
    assert!(Drill::ShootRight.terminated(&ev));
    assert!(!Drill::HitLeftWall.terminated(&ev));
    ev.scored = Some(Side::Blue);
    assert_eq!(
        Drill::ShootRight.reward(Preset::Default, 0.5, &ev, 4, &h, 9.0),
        0.0
    );
    assert!(Drill::ShootRight.terminated(&ev));
    let mut ev = events();
    ev.ball_pos = [-1.0, 0.0];
    ev.ball_hit_left_wall = true;
    assert_eq!(
        Drill::HitLeftWall.reward(Preset::Default, 0.5, &ev, 4, &h, 9.0),
        60.0
    );
    assert!(Drill::HitLeftWall.terminated(&ev));
    assert!(!Drill::HitRightWall.terminated(&ev));
    assert_eq!(
        Drill::HitRightWall.reward(Preset::Default, 0.5, &ev, 4, &h, 9.0),
        0.0
    );
    ev.ball_hit_left_wall = false;
    ev.ball_hit_right_wall = true;
    assert_eq!(
        Drill::HitRightWall.reward(Preset::Default, 0.5, &ev, 4, &h, 9.0),
        60.0
    );
    assert!(Drill::HitRightWall.terminated(&ev));
}

#[test]
fn volley_and_prepare_rewards_follow_the_formulas() {
    let h = History::START;
    let mut ev = events();
    ev.ball_pos = [0.0, -0.2];
    assert_eq!(
        Drill::Volley.reward(Preset::Default, -0.3, &ev, 4, &h, 9.0),
        0.0
    );
    ev.red.kicked = true;
    let r = Drill::Volley.reward(Preset::Default, -0.3, &ev, 4, &h, 9.0);
    assert_eq!(r, 5.0 * (10.0 - 10.0 * crate::math::abs(-0.2f32 - -0.3)));
    ev.scored = Some(Side::Red);
    assert!(!Drill::Volley.terminated(&ev) && !Drill::Prepare.terminated(&ev));
    assert!(!Drill::Volley.truncated(89) && Drill::Volley.truncated(90));
    ev.red_pos = [0.25, -1.0];
    let r = Drill::Prepare.reward(Preset::Default, 0.5, &ev, 4, &h, 9.0);
    assert_eq!(r, -0.25 - 2.0 + 0.01);
    assert!(!Drill::Prepare.truncated(59) && Drill::Prepare.truncated(60));
}

#[test]
fn drills_end_at_their_limits_in_the_environment() {
    for d in Drill::ALL {
        let mut env = Env::new(Config::drill(Preset::Default, d, 0.0)).unwrap();
        for seed in 0..20 {
            env.reset(seed);
            let mut r = [0.0];
            let mut rng = Rng::stream(seed, 7, Purpose::SCRIPT);
            let st = loop {
                let st = env.step(&[rng.below(8)], &mut r).unwrap();
                if st.done() {
                    break st;
                }
            };
            assert!(env.ticks() <= d.limit(), "{}", d.name());
            if !st.terminated {
                assert_eq!(env.ticks(), d.limit());
            } else {
                assert!(d.terminated(env.last_tick()));
            }
            assert_eq!(st.truncated, env.ticks() >= d.limit());
        }
    }
}

#[test]
fn drill_history_tracks_first_kick_and_min_distance() {
    let mut env = Env::new(Config::drill(Preset::Default, Drill::ShootLeft, -0.6)).unwrap();
    let mut r = [0.0];
    let mut rng = Rng::stream(4, 0, Purpose::SCRIPT);
    let mut kicked_seen = false;
    for seed in 0..40 {
        env.reset(seed);
        let mut min = f32::INFINITY;
        let mut any_kick = false;
        loop {
            let st = env.step(&[rng.below(8)], &mut r).unwrap();
            let ev = *env.last_tick();
            any_kick |= ev.red.kicked;
            min = if env.history().min_red_ball_dist < min {
                env.history().min_red_ball_dist
            } else {
                min
            };
            assert_eq!(env.history().red_kicked, any_kick);
            if ev.red.kicked {
                assert!(env.history().min_red_ball_dist < 20.0);
            }
            if st.done() {
                break;
            }
        }
        kicked_seen |= any_kick;
        assert!(min.is_finite());
    }
    assert!(kicked_seen, "random play never kicked in 40 episodes");
}

// ---------------------------------------------------------------- rewards of play

#[test]
fn play_rewards_weight_goal_kick_move_and_failed_jump() {
    let mut ev = events();
    ev.red.kicked = true;
    ev.red.move_towards_ball = true;
    ev.red.jump_failed = true;
    ev.blue.jump_failed = true;
    ev.scored = Some(Side::Blue);
    assert_eq!(Reward::V1.of(&ev, Side::Red), -100.0 + 50.0 - 20.0);
    assert_eq!(Reward::V1.of(&ev, Side::Blue), 100.0 - 20.0);
    assert_eq!(
        Reward::Misc.of(&ev, Side::Red),
        -100.0f32 + 10.0 + 0.1 - 1.0
    );
    assert_eq!(Reward::Score.of(&ev, Side::Red), -100.0);
    assert_eq!(Reward::Score.of(&ev, Side::Blue), 100.0);
    assert_eq!(
        Reward::PAPER.of(&ev, Side::Red),
        Reward::Misc.of(&ev, Side::Red)
    );
    assert_eq!(Reward::PAPER.weights(), [100.0, 10.0, 0.1, 1.0]);
    ev.scored = None;
    assert_eq!(Reward::Score.of(&ev, Side::Red), 0.0);
    let bad = Reward::Shaped {
        w_s: 1.0,
        w_k: f32::NAN,
        w_m: 0.0,
        w_j: 0.0,
    };
    assert_eq!(bad.validate(), Err(RewardError::NonFiniteWeight));
}

// ---------------------------------------------------------------- mirroring

#[test]
fn blue_actions_and_observations_are_mirrored() {
    // Default preset: the physics is exactly mirror-symmetric, so the same own-frame actions
    // for both agents from the symmetric kickoff give identical own-frame observations.
    let mut env = Env::new(Config::two_player(Preset::Default)).unwrap();
    env.reset(1);
    let mut rng = Rng::stream(1, 0, Purpose::SCRIPT);
    let (mut a, mut b) = ([0.0f32; 12], [0.0f32; 12]);
    let mut r = [0.0f32; 2];
    let mut kicks = 0;
    for _ in 0..1500 {
        let act = rng.below(8);
        let st = env.step(&[act, act], &mut r).unwrap();
        env.observe(0, &mut a).unwrap();
        env.observe(1, &mut b).unwrap();
        assert_eq!(a, b);
        assert_eq!(r[0], r[1]);
        kicks += env.last_tick().red.kicked as u32;
        assert_eq!(env.last_tick().red, env.last_tick().blue);
        if st.done() {
            assert!(!st.terminated);
            break;
        }
    }
    assert!(kicks > 0);
    // Bits: blue's own "right" (2) presses the game's left key.
    let mut env = Env::new(Config::two_player(Preset::Classic)).unwrap();
    env.reset(0);
    env.step(&[0, 2], &mut r).unwrap();
    assert!(env.game().blue.vx < Fx::ZERO);
    assert!(env.last_tick().blue.move_towards_ball);
    env.step(&[2, 1], &mut r).unwrap();
    assert!(env.game().red.vx > Fx::ZERO);
}

#[test]
fn schedule_a_through_the_environment_matches_the_golden_observations() {
    // §17 gives keys in game key space; blue's own-frame action is the mirrored bits.
    let mut env = Env::new(Config::two_player(Preset::Classic)).unwrap();
    env.reset(0);
    let mut r = [0.0; 2];
    let mut checked = 0;
    for t in 1..=100u32 {
        let (red, blue) = super::tests::schedule_a(t);
        let blue_own = blue.mirrored().bits() as u32;
        env.step(&[red.bits() as u32, blue_own], &mut r).unwrap();
        if let Some((_, want)) = super::tests::SCHEDULE_A_GOLDEN
            .iter()
            .find(|(gt, _)| *gt == t)
        {
            let mut o = [0.0f32; 12];
            env.game().observation(&mut o);
            for i in 0..12 {
                assert!(
                    crate::math::abs(o[i] - want[i]) <= 1e-4,
                    "t {t} [{i}] {} vs {}",
                    o[i],
                    want[i]
                );
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 5, "every golden tick was reached");
}

#[test]
fn atul_against_atul_classic_ends_at_tick_76_with_blue() {
    // The versus wrapper plays the same game: `policy::versus`'s tests.
    let mut two = Env::new(Config::two_player(Preset::Classic)).unwrap();
    two.reset(3);
    let mut r = [0.0f32; 2];
    let mut o = [0.0f32; 12];
    loop {
        two.observe(0, &mut o).unwrap();
        let ra = atul(&o).bits() as u32;
        two.observe(1, &mut o).unwrap();
        let ba = atul(&o).bits() as u32;
        if two.step(&[ra, ba], &mut r).unwrap().done() {
            break;
        }
    }
    assert_eq!(two.ticks(), 76);
    assert_eq!(two.result(), Some(MatchResult::Blue));
    assert_eq!(two.last_rewards(), [-100.0, 100.0]);
}

// ---------------------------------------------------------------- errors

#[test]
fn bad_actions_and_counts_are_refused_without_changing_state() {
    for cfg in all_configs() {
        let mut env = Env::new(cfg).unwrap();
        env.reset(2);
        let n = cfg.agents();
        let d = env.digest();
        let mut r = [0.0f32; 2];
        let mut acts = [0u32; 3];
        acts[n - 1] = 8;
        assert!(matches!(
            env.step(&acts[..n], &mut r),
            Err(StepError::ActionOutOfRange {
                action: 8,
                count: 8,
                ..
            })
        ));
        assert!(matches!(
            env.step(&acts[..n + 1], &mut r),
            Err(StepError::WrongActionCount { .. })
        ));
        assert!(matches!(
            env.step(&[], &mut r),
            Err(StepError::WrongActionCount { .. })
        ));
        assert!(matches!(
            env.step(&[0; 2][..n], &mut r[..n - 1]),
            Err(StepError::RewardBufferTooSmall { .. })
        ));
        let mut small = [0.0f32; 11];
        assert!(env.observe(0, &mut small).is_err());
        assert!(env.observe(n, &mut [0.0; 12]).is_err());
        assert_eq!(env.digest(), d);
        // After the end: refused, unchanged.
        let mut rng = Rng::stream(2, 0, Purpose::SCRIPT);
        loop {
            let a = [rng.below(8), rng.below(8)];
            if env.step(&a[..n], &mut r).unwrap().done() {
                break;
            }
        }
        let d = env.digest();
        assert_eq!(env.step(&[0; 2][..n], &mut r), Err(StepError::EpisodeOver));
        assert_eq!(env.digest(), d);
        assert!(env.result().is_some());
    }
}

#[test]
fn bad_configurations_are_refused() {
    assert_eq!(Drill::from_name("dribble"), Err(DrillError::UnknownName));
    for d in Drill::ALL {
        assert_eq!(Drill::from_name(d.name()), Ok(d));
    }
    assert_eq!(
        Config::drill_named(Preset::Default, "nope", 0.0),
        Err(ConfigError::Drill(DrillError::UnknownName))
    );
    for (d, par) in [
        (Drill::ShootLeft, 1.5),
        (Drill::Volley, f32::NAN),
        (Drill::Prepare, -1.01),
        (Drill::Block, 0.5),
    ] {
        assert_eq!(
            Env::new(Config::drill(Preset::Default, d, par)).err(),
            Some(ConfigError::Drill(DrillError::ParOutOfRange { drill: d }))
        );
    }
    let mut c = Config::two_player(Preset::Default);
    c.max_ticks = 0;
    assert_eq!(Env::new(c).err(), Some(ConfigError::ZeroMaxTicks));
    c.max_ticks = 10;
    c.match_cap = Some(0);
    assert_eq!(Env::new(c).err(), Some(ConfigError::ZeroMatchCap));
    c.match_cap = None;
    c.reward = Reward::Shaped {
        w_s: f32::INFINITY,
        w_k: 0.0,
        w_m: 0.0,
        w_j: 0.0,
    };
    assert_eq!(
        Env::new(c).err(),
        Some(ConfigError::Reward(RewardError::NonFiniteWeight))
    );
    let mut s = heapless::String::<128>::new();
    use core::fmt::Write;
    write!(
        s,
        "{}",
        ConfigError::Drill(DrillError::ParOutOfRange {
            drill: Drill::Volley
        })
    )
    .unwrap();
    assert!(s.contains("volley"));
}

#[test]
fn caps_truncate_and_unfinished_games_are_draws() {
    let mut c = Config::two_player(Preset::Default);
    c.match_cap = Some(500);
    let mut env = Env::new(c).unwrap();
    env.reset(0);
    let mut r = [0.0; 2];
    let mut n = 0;
    loop {
        n += 1;
        if env.step(&[0, 0], &mut r).unwrap().done() {
            break;
        }
    }
    assert_eq!(n, 500);
    assert_eq!(env.result(), Some(MatchResult::Draw));
    c.match_cap = None;
    c.max_ticks = 37;
    let mut env = Env::new(c).unwrap();
    let mut n = 0;
    loop {
        n += 1;
        let st = env.step(&[0, 0], &mut r).unwrap();
        if st.done() {
            assert!(st.truncated && !st.terminated);
            break;
        }
    }
    assert_eq!(n, 37);
}

#[test]
fn without_end_on_goal_play_continues_after_a_goal() {
    let mut c = Config::two_player(Preset::Classic);
    c.end_on_goal = false;
    let mut env = Env::new(c).unwrap();
    env.reset(0);
    let mut r = [0.0f32; 2];
    let mut o = [0.0f32; 12];
    loop {
        env.observe(0, &mut o).unwrap();
        let ra = atul(&o).bits() as u32;
        env.observe(1, &mut o).unwrap();
        let ba = atul(&o).bits() as u32;
        let st = env.step(&[ra, ba], &mut r).unwrap();
        if st.done() {
            assert!(st.terminated);
            break;
        }
    }
    assert_eq!(env.game().score_blue, 10);
    assert_eq!(env.result(), Some(MatchResult::Blue));
}

// ---------------------------------------------------------------- batch

#[test]
fn batched_stepping_equals_stepping_each_env_alone() {
    // Every setting in one batch; the seed rule of `crate::rng` for the solo copies.
    let cfgs = all_configs();
    let mut slots: [Slot<Env>; 14] =
        core::array::from_fn(|i| Slot::new(Env::new(cfgs[i]).unwrap()));
    let agents: usize = cfgs.iter().map(|c| c.agents()).sum();
    let mut obs = [0.0f32; 32 * 12];
    batch::reset(&mut slots, 100, &mut obs[..agents * 12]).unwrap();
    let mut solo: [Env; 14] = core::array::from_fn(|i| {
        let mut e = Env::new(cfgs[i]).unwrap();
        e.reset(100 + i as u64);
        e
    });
    let mut episodes = [0u64; 14];
    let mut actions = [0u32; 32];
    let mut rewards = [0.0f32; 32];
    let mut term = [0u8; 14];
    let mut trunc = [0u8; 14];
    let mut fin = [0.0f32; 32 * 12];
    let mut rng = Rng::stream(8, 0, Purpose::SCRIPT);
    let mut resets = 0;
    for step in 0..700 {
        for a in actions[..agents].iter_mut() {
            *a = rng.below(8);
        }
        let fo = if step % 2 == 0 {
            Some(&mut fin[..agents * 12])
        } else {
            None
        };
        batch::step(
            &mut slots,
            Buffers {
                actions: &actions[..agents],
                rewards: &mut rewards[..agents],
                terminated: &mut term,
                truncated: &mut trunc,
                obs: &mut obs[..agents * 12],
                final_obs: fo,
            },
        )
        .unwrap();
        let mut k = 0;
        for (i, e) in solo.iter_mut().enumerate() {
            let n = e.agents();
            let mut r = [0.0f32; 2];
            let st = e.step(&actions[k..k + n], &mut r[..n]).unwrap();
            assert_eq!(&r[..n], &rewards[k..k + n]);
            assert_eq!(st.terminated as u8, term[i]);
            assert_eq!(st.truncated as u8, trunc[i]);
            let mut o = [0.0f32; 12];
            if step % 2 == 0 {
                for j in 0..n {
                    e.observe(j, &mut o).unwrap();
                    assert_eq!(&o[..], &fin[(k + j) * 12..(k + j + 1) * 12]);
                }
            }
            if st.done() {
                resets += 1;
                episodes[i] += 1;
                e.reset(crate::rng::episode_seed(100 + i as u64, episodes[i]));
            }
            for j in 0..n {
                e.observe(j, &mut o).unwrap();
                assert_eq!(&o[..], &obs[(k + j) * 12..(k + j + 1) * 12]);
            }
            assert_eq!(e.digest(), slots[i].env.digest());
            assert_eq!(slots[i].episode(), episodes[i]);
            k += n;
        }
    }
    assert!(resets > 20);
}

#[test]
fn batch_errors_leave_every_env_unchanged() {
    let mut slots = [
        Slot::new(Env::new(Config::two_player(Preset::Default)).unwrap()),
        Slot::new(Env::new(Config::drill(Preset::Default, Drill::Volley, 0.0)).unwrap()),
    ];
    let digests = [slots[0].env.digest(), slots[1].env.digest()];
    let mut rewards = [0.0f32; 3];
    let (mut te, mut tr) = ([0u8; 2], [0u8; 2]);
    let mut obs = [0.0f32; 36];
    let mut step = |slots: &mut [Slot<Env>], actions: &[u32], te_len: usize, obs_len: usize| {
        batch::step(
            slots,
            Buffers {
                actions,
                rewards: &mut rewards,
                terminated: &mut te[..te_len],
                truncated: &mut tr,
                obs: &mut obs[..obs_len],
                final_obs: None,
            },
        )
    };
    assert_eq!(
        step(&mut slots, &[0, 0], 2, 36),
        Err(BatchError::Length {
            buffer: Buffer::Actions,
            expected: 3,
            got: 2
        })
    );
    assert!(matches!(
        step(&mut slots, &[0, 0, 0], 2, 30),
        Err(BatchError::Length {
            buffer: Buffer::Observations,
            ..
        })
    ));
    assert!(matches!(
        step(&mut slots, &[0, 0, 0], 1, 36),
        Err(BatchError::Length {
            buffer: Buffer::Terminated,
            ..
        })
    ));
    assert_eq!(
        step(&mut slots, &[1, 2, 9], 2, 36),
        Err(BatchError::Step {
            copy: 1,
            error: StepError::ActionOutOfRange {
                agent: 0,
                action: 9,
                count: 8
            }
        })
    );
    assert_eq!([slots[0].env.digest(), slots[1].env.digest()], digests);
    step(&mut slots, &[1, 2, 7], 2, 36).unwrap();
    assert_ne!(slots[0].env.digest(), digests[0]);
}

// ---------------------------------------------------------------- conformance

// The spec's bounds over random play, for every setting and preset: the conformance
// crate's `tests/conformance.rs` (run on every target).

#[test]
fn random_rollouts_are_finite_reset_after_the_end_and_reproducible() {
    for cfg in all_configs() {
        let n = cfg.agents();
        let run = |seed: u64| {
            let mut env = Env::new(cfg).unwrap();
            env.reset(seed);
            let mut rng = Rng::stream(seed, 1, Purpose::SCRIPT);
            let mut h = crate::trace::Fnv64::new();
            let mut r = [0.0f32; 2];
            let mut o = [0.0f32; 12];
            let mut episodes = 0;
            for _ in 0..2000 {
                let a = [rng.below(8), rng.below(8)];
                let st = env.step(&a[..n], &mut r).unwrap();
                assert!(r[..n].iter().all(|x| x.is_finite()));
                for agent in 0..n {
                    env.observe(agent, &mut o).unwrap();
                    assert!(o.iter().all(|x| x.is_finite()));
                }
                h.u64(env.digest());
                if st.done() {
                    assert!(env.is_over() && env.result().is_some());
                    assert_eq!(env.step(&a[..n], &mut r), Err(StepError::EpisodeOver));
                    episodes += 1;
                    env.reset(Rng::derive_seed(seed, episodes));
                    assert!(!env.is_over() && env.result().is_none());
                    assert_eq!(env.ticks(), 0);
                }
            }
            (h.finish(), episodes)
        };
        let (a, episodes) = run(5);
        assert_eq!(run(5).0, a);
        assert_ne!(run(6).0, a);
        if !matches!(cfg.mode, Mode::TwoPlayer) {
            assert!(episodes >= 10, "{:?}: {episodes}", cfg.mode);
        }
    }
}

#[test]
fn render_draws_players_ball_and_goals() {
    let mut env = Env::new(Config::drill(Preset::Default, Drill::ShootLeft, -0.5)).unwrap();
    env.reset(1);
    let mut s = heapless::String::<2048>::new();
    crate::env::Env::render(&env, &mut s).unwrap();
    let lines: heapless::Vec<&str, 32> = s.lines().collect();
    assert_eq!(lines.len(), 17);
    assert!(lines[0].contains("drill shoot_left par -0.500"));
    assert!(lines[1..].iter().all(|l| l.chars().count() == 50));
    assert!(s.contains('o') && s.contains('B') && s.contains('+'));
    assert!(s.contains('R') || s.contains('*'));
    assert!(s.contains("[") && s.contains("]") && s.contains('='));
}
