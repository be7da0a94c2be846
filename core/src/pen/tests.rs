//! Golden values of `reference/pen-football.md` §3, §5, §12 and §17.

use super::*;

fn f(x: Fx) -> f64 {
    x.to_num::<f64>()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    let d = a - b;
    d <= tol && -d <= tol
}

const RIGHT: Keys = Keys {
    left: false,
    right: true,
    jump: false,
};
const JUMP: Keys = Keys {
    left: false,
    right: false,
    jump: true,
};

#[test]
fn keys_from_bits_follow_the_golden_encoding() {
    assert_eq!(Keys::from_bits(0), Keys::NONE);
    assert_eq!(
        Keys::from_bits(1),
        Keys {
            left: true,
            right: false,
            jump: false
        }
    );
    assert_eq!(Keys::from_bits(2), RIGHT);
    assert_eq!(Keys::from_bits(4), JUMP);
    assert_eq!(
        Keys::from_bits(7),
        Keys {
            left: true,
            right: true,
            jump: true
        }
    );
    for b in 0..8u8 {
        assert_eq!(Keys::from_bits(b).bits(), b);
    }
    assert_eq!(Keys::from_bits(1).mirrored(), Keys::from_bits(2));
}

#[test]
fn holding_right_from_kickoff_gives_the_measured_x_and_vx() {
    let mut g = Game::new(Preset::Classic);
    let want = [(1, -199.0, 0.9), (2, -197.1, 1.71), (3, -194.39, 2.439)];
    for t in 1..=40 {
        g.step(RIGHT, Keys::NONE);
        for &(wt, x, vx) in &want {
            if t == wt {
                assert!(close(f(g.red.x), x, 1e-6), "t={t} x={}", f(g.red.x));
                assert!(close(f(g.red.vx), vx, 1e-6), "t={t} vx={}", f(g.red.vx));
            }
        }
    }
    // Tick 40: x = 111.33, vx = 8.867 (as rounded in the reference).
    assert!(close(f(g.red.x), 111.33, 0.005), "x={}", f(g.red.x));
    assert!(close(f(g.red.vx), 8.867, 0.0005), "vx={}", f(g.red.vx));
}

#[test]
fn top_speed_is_nine_stored_and_ten_per_tick() {
    // The walls clamp x, so iterate the horizontal update alone: x += vx + 1; vx = 0.9 (vx + 1).
    let mut vx = Fx::ZERO;
    let mut dx = Fx::ZERO;
    for _ in 0..300 {
        dx = vx + ONE;
        vx = scale(vx + ONE, PLAYER_DAMPING);
    }
    assert!(close(f(vx), 9.0, 1e-6), "vx={}", f(vx));
    assert!(close(f(dx), 10.0, 1e-6), "dx={}", f(dx));
    // And the same through the player update, away from the walls for 20 ticks.
    let mut p = Player {
        x: Fx::from_num(-200),
        y: GROUND_Y,
        vx,
        ..Player::spawn(0)
    };
    for _ in 0..20 {
        let x0 = p.x;
        update_player(&mut p, RIGHT, Fx::ZERO);
        assert!(close(f(p.x - x0), 10.0, 1e-6));
    }
}

#[test]
fn crossing_the_pitch_from_rest_takes_about_55_ticks() {
    let mut p = Player {
        x: -WALL_X,
        y: GROUND_Y,
        ..Player::spawn(0)
    };
    let mut t = 0;
    while p.x < WALL_X {
        update_player(&mut p, RIGHT, Fx::ZERO);
        t += 1;
    }
    assert!((54..=56).contains(&t), "t={t}");
}

#[test]
fn spawn_at_minus_130_lands_after_6_ticks() {
    let mut g = Game::new(Preset::Classic);
    for t in 1..=6 {
        g.step(Keys::NONE, Keys::NONE);
        if t < 6 {
            assert!(g.red.y > GROUND_Y, "t={t}");
        }
    }
    assert_eq!(g.red.y, GROUND_Y);
    assert_eq!(g.blue.y, GROUND_Y);
    g.step(Keys::NONE, Keys::NONE);
    assert_eq!((g.red.y, g.red.vy), (GROUND_Y, Fx::ZERO));
}

#[test]
fn jump_during_spawn_fall_fails() {
    let mut g = Game::new(Preset::Classic);
    let ev = g.step(JUMP, Keys::NONE);
    assert!(ev.red.jump_failed);
    assert!(!ev.blue.jump_failed);
}

fn grounded_player() -> Player {
    Player {
        y: GROUND_Y,
        ..Player::spawn(0)
    }
}

#[test]
fn single_jump_rises_66_to_apex_minus_85_and_is_airborne_23_ticks() {
    let mut p = grounded_player();
    let mut apex = p.y;
    let mut ticks = 0;
    loop {
        let keys = if ticks == 0 { JUMP } else { Keys::NONE };
        let ev = update_player(&mut p, keys, Fx::ZERO);
        assert!(!ev.jump_failed);
        ticks += 1;
        apex = apex.max(p.y);
        if p.y <= GROUND_Y {
            break;
        }
    }
    assert_eq!(apex, Fx::from_num(-85));
    assert_eq!(apex - GROUND_Y, Fx::from_num(66));
    assert_eq!(ticks, 23);
}

#[test]
fn holding_jump_after_takeoff_fails_every_airborne_tick() {
    let mut p = grounded_player();
    let mut fails = 0;
    for t in 0..23 {
        let ev = update_player(&mut p, JUMP, Fx::ZERO);
        if t > 0 {
            assert!(ev.jump_failed, "t={t}");
            fails += 1;
        }
    }
    assert_eq!(fails, 22);
}

#[test]
fn double_jump_at_the_apex_rises_132_to_minus_19() {
    let mut p = grounded_player();
    update_player(&mut p, JUMP, Fx::ZERO);
    while p.vy != Fx::ZERO {
        update_player(&mut p, Keys::NONE, Fx::ZERO);
    }
    assert!(p.can_double_jump);
    assert_eq!(p.y, Fx::from_num(-85));
    let mut apex = p.y;
    let ev = update_player(&mut p, JUMP, Fx::ZERO);
    assert!(!ev.jump_failed);
    assert!(!p.can_double_jump && !p.latch);
    apex = apex.max(p.y);
    while p.y > GROUND_Y {
        update_player(&mut p, Keys::NONE, Fx::ZERO);
        apex = apex.max(p.y);
    }
    assert_eq!(apex, Fx::from_num(-19));
    assert_eq!(apex - GROUND_Y, Fx::from_num(132));
    // A third jump in the same airtime is impossible.
    let mut q = grounded_player();
    update_player(&mut q, JUMP, Fx::ZERO);
    update_player(&mut q, Keys::NONE, Fx::ZERO);
    for _ in 0..8 {
        update_player(&mut q, Keys::NONE, Fx::ZERO);
    }
    assert!(!update_player(&mut q, JUMP, Fx::ZERO).jump_failed);
    update_player(&mut q, Keys::NONE, Fx::ZERO);
    assert!(update_player(&mut q, JUMP, Fx::ZERO).jump_failed);
}

#[test]
fn kickoff_ball_first_touches_ground_at_tick_17_with_measured_bounce_apexes() {
    let mut g = Game::new(Preset::Classic);
    let mut first_touch = None;
    let mut apexes: [f64; 5] = [0.0; 5];
    let mut n = 0;
    let mut seg_max: Option<Fx> = None;
    for t in 1..=400u32 {
        g.step(Keys::NONE, Keys::NONE);
        if g.ball.y == GROUND_Y {
            if first_touch.is_none() {
                first_touch = Some(t);
            }
            if let Some(m) = seg_max.take()
                && n < 5
            {
                apexes[n] = f(m);
                n += 1;
            }
        } else if first_touch.is_some() {
            seg_max = Some(seg_max.map_or(g.ball.y, |m| m.max(g.ball.y)));
        } else {
            assert!(g.ball.y > GROUND_Y);
        }
    }
    assert_eq!(first_touch, Some(17));
    assert_eq!(n, 5);
    let want = [-86.10, -124.61, -140.69, -146.63, -150.22];
    for i in 0..5 {
        assert!(close(apexes[i], want[i], 0.01), "apex {i}: {}", apexes[i]);
    }
}

#[test]
fn resting_ball_settles_at_vy_0_41176_observed_0_02059() {
    let mut g = Game::new(Preset::Classic);
    for _ in 0..400 {
        g.step(Keys::NONE, Keys::NONE);
    }
    assert_eq!(g.ball.y, GROUND_Y);
    assert!(close(f(g.ball.vy), 0.7 / 1.7, 1e-6), "vy={}", f(g.ball.vy));
    assert!(close(f(g.ball.vy), 0.41176, 5e-6));
    let mut o = [0.0; 12];
    g.observation(&mut o);
    assert!(close(o[11] as f64, 0.02059, 5e-6), "obs={}", o[11]);
}

fn atul_match(preset: Preset, max_ticks: u32) -> (Option<Side>, u32, Game) {
    let mut g = Game::new(preset);
    let mut ro = [0.0; 12];
    let mut bo = [0.0; 12];
    for _ in 0..max_ticks {
        g.observation_for(Side::Red, &mut ro);
        g.observation_for(Side::Blue, &mut bo);
        let ev = g.step(atul(&ro), atul(&bo).mirrored());
        if ev.scored.is_some() {
            return (ev.scored, ev.time_steps, g);
        }
    }
    (None, g.time_steps, g)
}

#[test]
fn atul_vs_atul_classic_blue_scores_at_tick_76() {
    let (scored, t, g) = atul_match(Preset::Classic, 1800);
    assert_eq!(scored, Some(Side::Blue));
    assert_eq!(t, 76);
    assert_eq!((g.score_red, g.score_blue), (0, 1));
    // Round reset after the goal; time_steps kept (quirk 8).
    assert_eq!(g.ball, Ball::KICKOFF);
    assert_eq!(g.red, Player::spawn(-200));
    assert_eq!(g.time_steps, 76);
}

#[test]
fn atul_vs_atul_default_stays_mirror_symmetric() {
    let mut g = Game::new(Preset::Default);
    let mut ro = [0.0; 12];
    let mut bo = [0.0; 12];
    let mut both = false;
    for _ in 0..600 {
        g.observation_for(Side::Red, &mut ro);
        g.observation_for(Side::Blue, &mut bo);
        let ev = g.step(atul(&ro), atul(&bo).mirrored());
        both |= ev.red.kicked && ev.blue.kicked;
        assert_eq!(ev.red.kicked, ev.blue.kicked);
        assert_eq!(g.red.x, -g.blue.x);
        assert_eq!(g.red.vx, -g.blue.vx);
        assert_eq!((g.red.y, g.red.vy), (g.blue.y, g.blue.vy));
        assert_eq!((g.ball.x, g.ball.vx), (Fx::ZERO, Fx::ZERO));
        assert_eq!(ev.scored, None);
    }
    assert!(both, "the symmetric tie rule was never exercised");
}

fn touch_state(preset: Preset, red_dx: i32, blue_dx: i32) -> Game {
    // Both players on the ground, ball resting on the ground just beside each.
    let mut g = Game::new(preset);
    g.ball = Ball {
        x: Fx::ZERO,
        y: GROUND_Y,
        vx: Fx::ZERO,
        vy: Fx::ZERO,
    };
    g.red = Player {
        x: Fx::from_num(red_dx),
        y: GROUND_Y,
        ..Player::spawn(0)
    };
    g.blue = Player {
        x: Fx::from_num(blue_dx),
        y: GROUND_Y,
        ..Player::spawn(0)
    };
    g
}

#[test]
fn classic_simultaneous_touch_blue_kick_overwrites_red() {
    let mut g = touch_state(Preset::Classic, -5, 10);
    let ev = g.step(Keys::NONE, Keys::NONE);
    assert!(ev.red.kicked && ev.blue.kicked);
    // Blue's kick: dx = 0 − 10 = −10 → vx = 0 + (−2), vy = 0 − 1 + 10 = 9 (player vy after
    // its own update is 0 on the ground); then drag and gravity.
    assert_eq!(g.ball.vx, scale(Fx::from_num(-2), BALL_DRAG));
}

#[test]
fn default_simultaneous_touch_nearer_player_kicks_and_exact_ties_average() {
    let mut g = touch_state(Preset::Default, -5, 10);
    let ev = g.step(Keys::NONE, Keys::NONE);
    assert!(ev.red.kicked && !ev.blue.kicked);
    assert_eq!(g.ball.vx, scale(Fx::from_num(1), BALL_DRAG));

    let mut g = touch_state(Preset::Default, -8, 8);
    let ev = g.step(Keys::NONE, Keys::NONE);
    assert!(ev.red.kicked && ev.blue.kicked);
    assert_eq!(g.ball.vx, Fx::ZERO);
    assert_eq!(g.ball.vy, Fx::from_num(9));
}

#[test]
fn blue_observation_is_mirrored_and_self_first() {
    let mut g = Game::new(Preset::Classic);
    for t in 1..=30u32 {
        g.step(
            Keys::from_bits((t % 8) as u8),
            Keys::from_bits((3 * t % 8) as u8),
        );
    }
    let mut o = [0.0; 12];
    let mut b = [0.0; 12];
    g.observation(&mut o);
    g.observation_for(Side::Blue, &mut b);
    let f4 = [-1.0f32, 1.0, -1.0, 1.0];
    for k in 0..4 {
        assert_eq!(b[k], f4[k] * o[4 + k]);
        assert_eq!(b[4 + k], f4[k] * o[k]);
        assert_eq!(b[8 + k], f4[k] * o[8 + k]);
    }
    g.observation_for(Side::Red, &mut b);
    assert_eq!(b, o);
}

/// Scripted schedule A of §17: both sides' keys in game key space after tick `t`.
pub(super) fn schedule_a(t: u32) -> (Keys, Keys) {
    let red = if (t / 15).is_multiple_of(2) {
        (7 * t + 3) % 8
    } else {
        2
    };
    let blue = if (t / 20).is_multiple_of(2) {
        (5 * t + 1) % 8
    } else {
        1
    };
    (Keys::from_bits(red as u8), Keys::from_bits(blue as u8))
}

/// §17: the internal observation after ticks 1, 2, 10, 50 and 100 of schedule A (5 decimals).
pub(super) const SCHEDULE_A_GOLDEN: [(u32, [f32; 12]); 5] = [
    (
        1,
        [
            -0.86522, -0.87333, 0.045, -0.05, 0.87391, -0.87333, 0.045, -0.05, 0.0, -0.00667, 0.0,
            -0.05,
        ],
    ),
    (
        2,
        [
            -0.86565, -0.88667, -0.0045, -0.1, 0.87783, -0.88667, 0.0405, -0.1, 0.0, -0.02, 0.0,
            -0.1,
        ],
    ),
    (
        10,
        [
            -0.8614, -0.75333, -0.00939, 0.4, 0.89205, -0.75333, 0.02414, 0.4, 0.0, -0.36667, 0.0,
            -0.5,
        ],
    ),
    (
        50,
        [
            -0.20887, -0.17333, 0.2402, -0.05, 0.14349, -0.63333, -0.11501, 0.25, 0.0, -0.85533,
            0.0, -0.1115,
        ],
    ),
    (
        100,
        [
            0.91771, -0.53333, 0.09463, 0.55, -0.79966, -0.16667, -0.08039, 0.0, 0.0, -1.00667,
            0.0, 0.02059,
        ],
    ),
];

#[test]
fn schedule_a_matches_golden_observations() {
    let golden = SCHEDULE_A_GOLDEN;
    let mut g = Game::new(Preset::Classic);
    let mut o = [0.0; 12];
    let mut next = 0;
    for t in 1..=100 {
        let (r, b) = schedule_a(t);
        g.step(r, b);
        if golden[next].0 == t {
            g.observation(&mut o);
            for (i, (&got, &want)) in o.iter().zip(golden[next].1.iter()).enumerate() {
                let d = crate::math::abs(got - want);
                assert!(d <= 1e-4, "t={t} i={i}: {got} vs {want}");
            }
            next += 1;
        }
    }
    assert_eq!(next, 5);
}

#[test]
fn schedule_a_has_no_kicks_and_no_goals_in_1800_ticks() {
    for preset in [Preset::Classic, Preset::Default] {
        let mut g = Game::new(preset);
        for t in 1..=1800u32 {
            let (r, b) = schedule_a(t);
            let ev = g.step(r, b);
            assert!(!ev.red.kicked && !ev.blue.kicked, "kick at {t}");
            assert_eq!(ev.scored, None, "goal at {t}");
            assert_eq!(ev.time_steps, t);
            assert_eq!(ev.truncated, t >= 1800);
            assert!(!ev.terminated);
        }
    }
}

#[test]
fn recorded_positions_are_taken_before_the_goal_reset() {
    let mut g = Game::new(Preset::Classic);
    g.ball = Ball {
        x: Fx::from_num(215),
        y: Fx::from_num(-100),
        vx: Fx::ZERO,
        vy: Fx::ZERO,
    };
    let ev = g.step(Keys::NONE, Keys::NONE);
    assert_eq!(ev.scored, Some(Side::Red));
    assert!(close(ev.ball_pos[0] as f64, 215.0 / 230.0, 1e-6));
    assert!(close(ev.ball_pos[1] as f64, -101.0 / 150.0, 1e-6));
    assert!(close(ev.red_pos[0] as f64, -200.0 / 230.0, 1e-6));
    assert_eq!(g.ball, Ball::KICKOFF);
    assert_eq!(g.score_red, 1);
}

#[test]
fn ball_bounces_off_walls_with_flags_and_crossbar_catches_falling_ball() {
    let mut g = Game::new(Preset::Classic);
    g.ball = Ball {
        x: Fx::from_num(225),
        y: Fx::from_num(100),
        vx: Fx::from_num(10),
        vy: Fx::ZERO,
    };
    let ev = g.step(Keys::NONE, Keys::NONE);
    assert!(ev.ball_hit_right_wall && !ev.ball_hit_left_wall);
    assert_eq!(g.ball.x, WALL_X);
    assert_eq!(
        g.ball.vx,
        -scale(scale(Fx::from_num(10), BALL_DRAG), BOUNCE)
    );

    let mut g = Game::new(Preset::Classic);
    g.ball = Ball {
        x: Fx::from_num(-220),
        y: Fx::from_num(-35),
        vx: Fx::ZERO,
        vy: Fx::from_num(-2),
    };
    let ev = g.step(Keys::NONE, Keys::NONE);
    // vy = −3, y = −38 > −40, y + vy = −41 <= −40: caught by the bar.
    assert_eq!(ev.scored, None);
    assert_eq!(
        (g.ball.y, g.ball.vy, g.ball.vx),
        (CROSSBAR_Y, CROSSBAR_VY, Fx::from_num(5))
    );
}

#[test]
fn default_bounds_hold_under_random_play() {
    let mut g = Game::new(Preset::Default);
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut o = [0.0; 12];
    let bound = g.rules.obs_bound();
    for _ in 0..50_000 {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let bits = (s >> 33) as u8;
        g.step(Keys::from_bits(bits & 7), Keys::from_bits((bits >> 3) & 7));
        g.observation(&mut o);
        for i in 0..12 {
            assert!(crate::math::abs(o[i]) <= bound[i], "i={i}: {}", o[i]);
        }
        if g.time_steps >= MAX_TIME_STEPS {
            g.reset();
        }
    }
}

#[test]
fn fast_fixed_point_helpers_give_the_bits_of_the_fixed_crate() {
    // `div_int` and `to_f32` replace `fixed`'s 128-bit division and software float
    // conversion on the hot path; they must agree bit for bit.
    let mut rng = crate::rng::Rng::from_seed(17);
    for _ in 0..200_000 {
        let bits = (rng.next_u64() as i64) >> (rng.below(40) + 1);
        let a = super::Fx::from_bits(bits);
        for n in [2, 5, 20, 150, 230] {
            let slow = if a < super::Fx::ZERO {
                -((-a) / super::Fx::from_num(n))
            } else {
                a / super::Fx::from_num(n)
            };
            assert_eq!(super::div_int(a, n), slow, "{a} / {n}");
        }
        assert_eq!(
            super::to_f32(a).to_bits(),
            a.to_num::<f32>().to_bits(),
            "{a}"
        );
    }
}
