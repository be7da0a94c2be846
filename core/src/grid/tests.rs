//! Behaviour tests of the Grid Soccer rules, named for the behaviour. Transition
//! probabilities are checked exactly, by enumerating every branch of chance
//! ([`super::dp::Enumerator`]) against the tables of `reference/grid-soccer.md` §4-§7.

use super::dp::Enumerator;
use super::*;
use crate::env::{Env as _, StepError};

type Outcomes = heapless::Vec<(Board, Option<Side>, f32), 64>;

fn board(cfg: &Config, cells: &[(i8, i8)], owner: usize) -> Board {
    let mut g = Env::new(*cfg).unwrap();
    let pos: heapless::Vec<Cell, 22> = cells.iter().map(|&(r, c)| Cell::new(r, c)).collect();
    g.set_board(&pos, owner).unwrap();
    *g.board()
}

/// Every outcome of one cycle with its exact probability (equal outcomes merged).
fn outcomes(cfg: &Config, b: &Board, actions: &[Action]) -> Outcomes {
    let rules = Rules::new(*cfg);
    let mut out = Outcomes::new();
    let mut e = Enumerator::new();
    loop {
        e.rewind();
        let res = rules.resolve(b, actions, &mut e);
        let p = e.probability();
        if p > 0.0 {
            match out
                .iter_mut()
                .find(|(bb, g, _)| *bb == res.board && *g == res.goal_against)
            {
                Some(o) => o.2 += p,
                None => out.push((res.board, res.goal_against, p)).unwrap(),
            }
        }
        if !e.advance() {
            break;
        }
    }
    out
}

fn prob_owner(o: &Outcomes, owner: u8) -> f32 {
    o.iter()
        .filter(|(b, _, _)| b.owner == owner)
        .map(|x| x.2)
        .sum()
}

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() < 1e-6
}

const E: Action = Action::Move(Dir::E);
const W: Action = Action::Move(Dir::W);
const S: Action = Action::Move(Dir::S);
const N: Action = Action::Move(Dir::N);
const H: Action = Action::Hold;

fn gss() -> Config {
    Config::preset(Preset::Gss)
}

#[test]
fn holding_owner_keeps_the_ball_four_times_in_five_against_one_challenger() {
    // Left owner at (3, 4) holds; the right player at (3, 5) steps west into it.
    let b = board(&gss(), &[(3, 4), (3, 5)], 0);
    let o = outcomes(&gss(), &b, &[H, W]);
    assert!(close(prob_owner(&o, 0), 0.8), "{o:?}");
    assert!(close(prob_owner(&o, 1), 0.2));
    // The challenger is bounced either way.
    assert!(o.iter().all(|(b, _, _)| b.pos[1] == Cell::new(3, 5)));
}

#[test]
fn two_challengers_each_steal_one_time_in_six() {
    let mut cfg = gss();
    cfg.team_size = 2;
    // Left: owner (3, 4) and a teammate far away; right: two challengers N and S of it.
    let b = board(&cfg, &[(3, 4), (1, 1), (2, 4), (4, 4)], 0);
    let o = outcomes(&cfg, &b, &[H, H, S, N]);
    assert!(close(prob_owner(&o, 0), 4.0 / 6.0), "{o:?}");
    assert!(close(prob_owner(&o, 2), 1.0 / 6.0));
    assert!(close(prob_owner(&o, 3), 1.0 / 6.0));
}

#[test]
fn owner_and_opponent_racing_for_one_cell_split_half_four_tenths_one_tenth() {
    // Owner (3, 3) steps east into (3, 4); the opponent at (3, 5) steps west into it.
    let b = board(&gss(), &[(3, 3), (3, 5)], 0);
    let o = outcomes(&gss(), &b, &[E, W]);
    let owner_moved_keeps: f32 = o
        .iter()
        .filter(|(b, _, _)| b.pos[0] == Cell::new(3, 4) && b.owner == 0)
        .map(|x| x.2)
        .sum();
    let opp_moved_owner_keeps: f32 = o
        .iter()
        .filter(|(b, _, _)| b.pos[1] == Cell::new(3, 4) && b.owner == 0)
        .map(|x| x.2)
        .sum();
    let opp_moved_steals: f32 = o
        .iter()
        .filter(|(b, _, _)| b.pos[1] == Cell::new(3, 4) && b.owner == 1)
        .map(|x| x.2)
        .sum();
    assert!(close(owner_moved_keeps, 0.5), "{o:?}");
    assert!(close(opp_moved_owner_keeps, 0.4));
    assert!(close(opp_moved_steals, 0.1));
}

#[test]
fn owner_bumping_into_a_staying_player_hands_it_the_ball() {
    let b = board(&gss(), &[(3, 3), (3, 4)], 0);
    let o = outcomes(&gss(), &b, &[E, H]);
    assert_eq!(o.len(), 1);
    assert_eq!(o[0].0.owner, 1);
    assert_eq!(o[0].0.pos[0], Cell::new(3, 3));
}

#[test]
fn adjacent_players_moving_into_each_other_swap_cells() {
    let b = board(&gss(), &[(3, 3), (3, 4)], 0);
    let o = outcomes(&gss(), &b, &[E, W]);
    assert_eq!(o.len(), 1);
    assert_eq!(
        (o[0].0.pos[0], o[0].0.pos[1], o[0].0.owner),
        (Cell::new(3, 4), Cell::new(3, 3), 0)
    );
}

#[test]
fn gss_owner_pushing_against_the_touch_line_cannot_be_tackled() {
    // Owner on row 1 pushes north (clamped to its own cell); the opponent steps at it.
    let b = board(&gss(), &[(1, 4), (2, 4)], 0);
    let o = outcomes(&gss(), &b, &[N, N]);
    assert_eq!(o.len(), 1);
    assert_eq!(o[0].0.owner, 0);
}

#[test]
fn paper_owner_pushing_against_the_touch_line_is_tackled_with_p_steal() {
    let mut cfg = Config::preset(Preset::Paper);
    cfg.ownership = Ownership::Tackle { p_steal: 0.8 };
    let b = board(&cfg, &[(1, 4), (2, 4)], 0);
    let o = outcomes(&cfg, &b, &[N, N]);
    assert!(close(prob_owner(&o, 1), 0.8), "{o:?}");
}

#[test]
fn paper_tackle_changes_possession_with_p_steal_in_every_contest() {
    for p in [0.5f32, 0.8] {
        let mut cfg = Config::preset(Preset::Paper);
        cfg.ownership = Ownership::Tackle { p_steal: p };
        // Holding owner, challenger steps in.
        let o = outcomes(&cfg, &board(&cfg, &[(3, 4), (3, 5)], 0), &[H, W]);
        assert!(close(prob_owner(&o, 1), p));
        // Bump into a stayer.
        let o = outcomes(&cfg, &board(&cfg, &[(3, 3), (3, 4)], 0), &[E, H]);
        assert!(close(prob_owner(&o, 1), p));
        // Both step into one empty cell: the owner loses the coin half the time, then p.
        let o = outcomes(&cfg, &board(&cfg, &[(3, 3), (3, 5)], 0), &[E, W]);
        assert!(close(prob_owner(&o, 1), 0.5 * p), "{p}: {o:?}");
    }
}

#[test]
fn owner_stepping_over_the_goal_line_inside_the_mouth_scores_at_once() {
    let cfg = gss();
    // Right goal: rows 3-4, column 8 -> 9.
    let o = outcomes(&cfg, &board(&cfg, &[(3, 8), (3, 7)], 0), &[E, E]);
    assert_eq!(o.len(), 1);
    assert_eq!(o[0].1, Some(Side::Right));
    // Outside the mouth the move is clamped: no goal.
    let o = outcomes(&cfg, &board(&cfg, &[(2, 8), (5, 5)], 0), &[E, H]);
    assert_eq!(o[0].1, None);
    assert_eq!(o[0].0.pos[0], Cell::new(2, 8));
    // Own goal: the left owner walks into its own goal.
    let o = outcomes(&cfg, &board(&cfg, &[(4, 1), (5, 5)], 0), &[W, H]);
    assert_eq!(o[0].1, Some(Side::Left));
}

#[test]
fn diagonal_shot_counts_only_when_both_rows_are_in_the_mouth() {
    let mut cfg = gss();
    cfg.moves = MoveSet::Kings;
    let ne = Action::Move(Dir::NE);
    let o = outcomes(&cfg, &board(&cfg, &[(4, 8), (1, 1)], 0), &[ne, H]);
    assert_eq!(o[0].1, Some(Side::Right));
    let o = outcomes(&cfg, &board(&cfg, &[(3, 8), (6, 1)], 0), &[ne, H]);
    assert_eq!(o[0].1, None);
}

#[test]
fn pass_along_a_line_goes_to_the_nearest_player_on_the_segment() {
    let mut cfg = gss();
    cfg.team_size = 2;
    cfg.rows = 10;
    cfg.cols = 18;
    // Owner (5, 2) passes east to its teammate at (5, 7); right players at (5, 5) and (5, 4).
    let b = board(&cfg, &[(5, 2), (5, 7), (5, 5), (5, 4)], 0);
    let o = outcomes(&cfg, &b, &[Action::Pass(0), H, H, H]);
    assert_eq!(o.len(), 1);
    assert_eq!(o[0].0.owner, 3);
    // With the line clear, the teammate receives.
    let b = board(&cfg, &[(5, 2), (5, 7), (1, 1), (9, 9)], 0);
    let o = outcomes(&cfg, &b, &[Action::Pass(0), H, H, H]);
    assert_eq!(o[0].0.owner, 1);
}

#[test]
fn pass_off_the_main_directions_is_a_four_to_one_lottery_near_the_line() {
    let mut cfg = gss();
    cfg.team_size = 2;
    cfg.rows = 10;
    cfg.cols = 18;
    // Owner (2, 2) to teammate (4, 7): not on a main direction. Opponent (3, 4) lies within
    // 1.5 cells of the line (distance ~0.19): weight 1 against the receiver's 4.
    let b = board(&cfg, &[(2, 2), (4, 7), (3, 4), (9, 17)], 0);
    let o = outcomes(&cfg, &b, &[Action::Pass(0), H, H, H]);
    assert!(close(prob_owner(&o, 1), 0.8), "{o:?}");
    assert!(close(prob_owner(&o, 2), 0.2));
}

#[test]
fn pass_beyond_the_pass_distance_is_a_hold() {
    let mut cfg = gss();
    cfg.team_size = 2;
    cfg.rows = 10;
    cfg.cols = 18;
    let b = board(&cfg, &[(5, 2), (5, 12), (1, 1), (9, 9)], 0);
    let o = outcomes(&cfg, &b, &[Action::Pass(0), H, H, H]);
    assert_eq!(o[0].0.owner, 0);
}

#[test]
fn after_a_goal_everyone_goes_home_and_the_conceding_side_kicks_off() {
    let mut g = Env::new(gss()).unwrap();
    g.reset(3);
    g.set_board(&[Cell::new(3, 8), Cell::new(1, 1)], 0).unwrap();
    let mut r = [0.0; 2];
    let status = g.step(&[1, 0], &mut r).unwrap();
    assert!(status.terminated);
    assert_eq!(r, [1.0, -1.0]);
    assert_eq!(g.score(), [1, 0]);
    assert_eq!(g.kickoff(), Side::Right);
    g.next_game();
    assert_eq!(g.board().owner, 1);
    assert_eq!(g.board().pos[..2], *g.homes());
}

#[test]
fn first_kickoff_belongs_to_the_left_team() {
    let mut g = Env::new(gss()).unwrap();
    g.reset(99);
    assert_eq!(g.board().owner, 0);
    // GSS's default home of uniform number 1 is (1, 1); the right team's is rotated.
    assert_eq!(g.homes(), &[Cell::new(1, 1), Cell::new(6, 8)]);
}

#[test]
fn home_cells_follow_each_client_and_gss_protocol() {
    let homes = |h: Homes, n: u8, rows: u8, cols: u8| {
        let mut out = [Cell::default(); 11];
        let refused = h.resolve(n, rows, cols, &mut out);
        (out, refused)
    };
    // GSS's defaults go down the first column, with the row-0 fix for unum = rows.
    let (d, _) = homes(Homes::Gss, 7, 6, 8);
    assert_eq!(
        d[..7],
        [(1, 1), (2, 1), (3, 1), (4, 1), (5, 1), (6, 1), (1, 2)].map(|(r, c)| Cell::new(r, c))
    );
    let (h, refused) = homes(Homes::HandCoded, 3, 6, 8);
    assert_eq!(refused, 0);
    assert_eq!(h[..3], [Cell::new(2, 2), Cell::new(5, 2), Cell::new(4, 4)]);
    let (r, _) = homes(Homes::RandomClient, 3, 6, 8);
    assert_eq!(r[..3], [Cell::new(2, 2), Cell::new(4, 2), Cell::new(3, 3)]);
    // A request for another player's default cell swaps the two.
    let mut cells = [Cell::default(); 11];
    cells[0] = Cell::new(2, 1);
    let (x, refused) = homes(Homes::Cells(cells), 2, 6, 8);
    assert_eq!(refused, 1, "player 2 asked for (0, 0), off the field");
    assert_eq!(x[..2], [Cell::new(2, 1), Cell::new(1, 1)]);
    // A request off the field or for a cell someone already asked for is refused.
    let (t, refused) = homes(Homes::HandCoded, 3, 3, 8);
    assert_eq!(refused, 1, "(rows - 1, 2) = (2, 2) is player 1's home");
    assert_eq!(t[..3], [Cell::new(2, 2), Cell::new(2, 1), Cell::new(2, 4)]);
    // Explicit cells are validated by the configuration.
    let mut c = gss();
    c.team_size = 2;
    let mut cells = [Cell::new(1, 1); 11];
    c.homes[1] = Homes::Cells(cells);
    assert_eq!(c.validate(), Err(ConfigError::Homes));
    cells[1] = Cell::new(3, 3);
    c.homes[1] = Homes::Cells(cells);
    assert!(c.validate().is_ok());
    let g = Env::new(c).unwrap();
    // The right team's own-frame cells, rotated into the absolute frame.
    assert_eq!(&g.homes()[2..], &[Cell::new(6, 8), Cell::new(4, 6)]);
}

#[test]
fn the_kickoff_rule_decides_who_starts_each_episode() {
    // Conceding: the side that conceded the last goal kicks off the next episode.
    let mut c = gss();
    c.kickoff = Kickoff::Conceding;
    let mut g = Env::new(c).unwrap();
    g.reset(3);
    assert_eq!(g.kickoff(), Side::Left);
    g.set_board(&[Cell::new(3, 8), Cell::new(1, 1)], 0).unwrap();
    let mut r = [0.0; 2];
    assert!(g.step(&[1, 0], &mut r).unwrap().terminated);
    g.reset(4);
    assert_eq!(g.kickoff(), Side::Right);
    assert_eq!(g.board().owner, 1);
    // Left: always the left team.
    c.kickoff = Kickoff::Left;
    let mut g = Env::new(c).unwrap();
    g.set_board(&[Cell::new(3, 8), Cell::new(1, 1)], 0).unwrap();
    assert!(g.step(&[1, 0], &mut r).unwrap().terminated);
    g.reset(4);
    assert_eq!(g.board().owner, 0);
    // Random: both sides, from the seed alone.
    c.kickoff = Kickoff::Random;
    let mut g = Env::new(c).unwrap();
    let mut sides = [0u32; 2];
    for seed in 0..200 {
        g.reset(seed);
        let first = g.kickoff();
        g.reset(seed);
        assert_eq!(g.kickoff(), first);
        sides[first.index()] += 1;
    }
    assert!(sides[0] > 70 && sides[1] > 70, "{sides:?}");
}

#[test]
fn right_team_actions_are_mirrored() {
    let mut g = Env::new(gss()).unwrap();
    g.reset(1);
    let before = g.board().pos[1];
    let mut r = [0.0; 2];
    g.step(&[0, 1], &mut r).unwrap(); // right player "east" in its own frame
    assert_eq!(g.board().pos[1], Cell::new(before.row, before.col - 1));
}

#[test]
fn out_of_range_actions_are_refused_and_leave_the_state_alone() {
    let mut g = Env::new(Config::preset(Preset::Paper)).unwrap();
    g.reset(1);
    let d = g.digest();
    let mut r = [0.0; 2];
    assert_eq!(
        g.step(&[5, 0], &mut r),
        Err(StepError::ActionOutOfRange {
            agent: 0,
            action: 5,
            count: 5
        })
    );
    assert_eq!(
        g.step(&[0], &mut r),
        Err(StepError::WrongActionCount {
            expected: 2,
            got: 1
        })
    );
    assert_eq!(
        g.step(&[0, 0], &mut r[..1]),
        Err(StepError::RewardBufferTooSmall { needed: 2, got: 1 })
    );
    assert_eq!(g.digest(), d);
}

#[test]
fn impossible_fields_are_rejected() {
    let mut c = gss();
    c.goal_width = 7;
    assert_eq!(
        c.validate(),
        Err(ConfigError::GoalWidth {
            goal_width: 7,
            rows: 6
        })
    );
    let mut c = gss();
    c.team_size = 0;
    assert_eq!(c.validate(), Err(ConfigError::TeamSize { team_size: 0 }));
    let mut c = gss();
    c.rows = 1;
    assert!(matches!(c.validate(), Err(ConfigError::FieldSize { .. })));
    let mut c = Config::preset(Preset::Paper);
    c.ownership = Ownership::Tackle { p_steal: 1.5 };
    assert_eq!(c.validate(), Err(ConfigError::Probability));
    assert_eq!(
        Config::from_preset_name("littman"),
        Err(ConfigError::UnknownPreset)
    );
}

#[test]
fn a_game_that_reaches_the_step_cap_is_truncated() {
    let mut c = gss();
    c.step_cap = 5;
    let mut g = Env::new(c).unwrap();
    g.reset(1);
    let mut r = [0.0; 2];
    for _ in 0..4 {
        assert!(!g.step(&[0, 0], &mut r).unwrap().done());
    }
    let s = g.step(&[0, 0], &mut r).unwrap();
    assert!(s.truncated && !s.terminated);
    assert_eq!(g.step(&[0, 0], &mut r), Err(StepError::EpisodeOver));
}

#[test]
fn random_rollouts_keep_one_player_per_cell_and_finite_observations() {
    use crate::rng::Rng;
    for team in [1u8, 2, 3, 5] {
        let mut c = gss();
        c.team_size = team;
        c.rows = 10;
        c.cols = 18;
        c.moves = MoveSet::Kings;
        let mut g = Env::new(c).unwrap();
        g.reset(team as u64);
        let mut rng = Rng::from_seed(42);
        let n = g.agents();
        let mut acts = [0u32; 22];
        let mut r = [0.0f32; 22];
        let mut obs = [0.0f32; 64];
        for _ in 0..5_000 {
            for a in acts[..n].iter_mut() {
                *a = rng.below(g.action_count(0));
            }
            let s = g.step(&acts[..n], &mut r[..n]).unwrap();
            let b = g.board();
            for i in 0..n {
                assert!(!b.pos[..i].contains(&b.pos[i]), "two players on one cell");
                g.observe(i, &mut obs).unwrap();
                assert!(
                    obs[..g.observation_len()]
                        .iter()
                        .all(|x| x.is_finite() && (0.0..=1.0).contains(x))
                );
            }
            if s.done() {
                g.reset(rng.next_u64());
            }
        }
    }
}

#[test]
fn dp_model_probabilities_sum_to_one_with_the_terminal_mass() {
    let cfg = Config::preset(Preset::Gss);
    let rules = Rules::new(cfg);
    // From a state next to the goal, E scores with certainty for the owner: all branches
    // are terminal. From mid-field, probabilities over next states sum to one.
    let b = board(&cfg, &[(3, 4), (3, 5)], 0);
    for a in [H, E, S, W, N] {
        for opp in [H, E, S, W, N] {
            let o = outcomes(&cfg, &b, &[a, opp.mirrored()]);
            let total: f32 = o.iter().map(|x| x.2).sum();
            assert!(close(total, 1.0), "{a:?} {opp:?}: {total}");
        }
    }
    let _ = rules;
}

#[test]
fn hand_coded_agent_dribbles_to_goal_and_scores_against_a_holder() {
    let mut g = Env::new(gss()).unwrap();
    g.reset(1);
    let mut r = [0.0; 2];
    g.set_board(&[Cell::new(2, 2), Cell::new(6, 1)], 0).unwrap();
    let mut steps = 0;
    loop {
        let a = agents::hand_coded(&g, 0).index(g.config());
        let s = g.step(&[a, 0], &mut r).unwrap();
        steps += 1;
        if s.done() {
            assert!(s.terminated);
            assert_eq!(g.score(), [1, 0]);
            break;
        }
        assert!(steps < 20);
    }
    // (2,2) -> (3,2) vertical first, then 6 steps east to column 8, then the shot: 8 steps.
    assert_eq!(steps, 8);
}

#[test]
fn duel_path_equals_general_path() {
    // Every board of two players on 6 x 8, every owner, every action pair (kings moves), every
    // branch of chance, for a lottery and a tackle rule set: the unrolled two-player cycle
    // must give exactly what the general loop gives, with the same draws.
    let mut lottery = gss();
    lottery.moves = MoveSet::Kings;
    let mut tackle = Config::preset(Preset::Paper);
    tackle.moves = MoveSet::Kings;
    tackle.ownership = Ownership::Tackle { p_steal: 0.8 };
    let all = [
        H,
        E,
        S,
        W,
        N,
        Action::Move(Dir::NE),
        Action::Move(Dir::SE),
        Action::Move(Dir::SW),
        Action::Move(Dir::NW),
    ];
    for cfg in [lottery, tackle] {
        let rules = Rules::new(cfg);
        let mut checked = 0u32;
        for a in 0..48i8 {
            for b in 0..48i8 {
                if a == b {
                    continue;
                }
                for owner in 0..2u8 {
                    let mut pos = [Cell::default(); 22];
                    pos[0] = Cell::new(a / 8 + 1, a % 8 + 1);
                    pos[1] = Cell::new(b / 8 + 1, b % 8 + 1);
                    let board = Board {
                        pos,
                        owner,
                        team_size: 1,
                    };
                    for x in all {
                        for y in all {
                            let mut e1 = Enumerator::new();
                            let mut e2 = Enumerator::new();
                            loop {
                                e1.rewind();
                                e2.rewind();
                                let fast = rules.resolve_duel(&board, x, y, &mut e1);
                                let slow = rules.resolve_general(&board, &[x, y], &mut e2);
                                assert_eq!(fast, slow, "{board:?} {x:?} {y:?}");
                                assert_eq!(e1.probability(), e2.probability());
                                checked += 1;
                                let (m1, m2) = (e1.advance(), e2.advance());
                                assert_eq!(m1, m2);
                                if !m1 {
                                    break;
                                }
                            }
                        }
                    }
                }
            }
        }
        assert!(checked > 2 * 48 * 47 * 81);
    }
}

#[test]
fn state_encodings_stay_inside_their_tables_on_every_board() {
    for enc in [
        Encoding::Absolute,
        Encoding::RELATIVE,
        Encoding::Relative { window: 1 },
    ] {
        let cfg = Config::preset(Preset::Paper);
        let mut g = Env::new(cfg).unwrap();
        let states = enc.states(cfg.rows, cfg.cols);
        let mut seen = heapless::Vec::<u32, 8>::new();
        for a in 0..48i8 {
            for b in 0..48i8 {
                if a == b {
                    continue;
                }
                for owner in 0..2 {
                    g.set_board(
                        &[
                            Cell::new(a / 8 + 1, a % 8 + 1),
                            Cell::new(b / 8 + 1, b % 8 + 1),
                        ],
                        owner,
                    )
                    .unwrap();
                    for agent in 0..2 {
                        let s = enc.encode(&g, agent);
                        assert!(s < states, "{enc:?}: state {s} of {states}");
                        if seen.len() < 8 && !seen.contains(&s) {
                            let _ = seen.push(s);
                        }
                    }
                }
            }
        }
        assert_eq!(seen.len(), 8, "the encoding tells boards apart");
    }
}

#[test]
fn reward_strategy_three_pays_the_papers_terms() {
    let cfg = Config::preset(Preset::Paper); // strategy 3
    let mut g = Env::new(cfg).unwrap();
    let mut r = [0.0f32; 2];
    let mut step = |g: &mut Env, cells: [(i8, i8); 2], owner: usize, a: [Action; 2]| {
        g.reset(1);
        g.set_board(
            &[
                Cell::new(cells[0].0, cells[0].1),
                Cell::new(cells[1].0, cells[1].1),
            ],
            owner,
        )
        .unwrap();
        g.step_actions(&a, &mut r).unwrap();
        r
    };
    // Owner tries to leave the field: -1; the chaser moving closer: +0.1. The right player
    // acts in its own rotated frame: its "S" is north on the board, toward the owner.
    let got = step(&mut g, [(1, 4), (3, 4)], 0, [N, S]);
    assert_eq!(got[0], -1.0, "owner pushing out of the field");
    assert_eq!(got[1], 0.1, "chaser got closer (distance 2 -> 1)");
    // Owner moves inside the field: 0; chaser moving away: -1.
    let got = step(&mut g, [(3, 3), (3, 6)], 0, [S, W]); // right "W" = absolute east, away
    assert_eq!(got, [0.0, -1.0]);
    // A goal: +100 to the scorer, nothing (strategy 3 has no term) to the other side.
    let got = step(&mut g, [(3, 8), (1, 1)], 0, [E, E]);
    assert_eq!(got, [100.0, 0.0]);
}

#[test]
fn a_steal_from_behind_is_told_apart_from_one_in_front() {
    let mut cfg = Config::preset(Preset::Paper);
    cfg.ownership = Ownership::Tackle { p_steal: 1.0 };
    cfg.rewards = Rewards::STRATEGY_1;
    let mut g = Env::new(cfg).unwrap();
    let mut r = [0.0f32; 2];
    // Left owner at (3, 4) holds... the learner has no Hold in the paper, but the rules do.
    // Right player behind it (west, col 3) steps east into it: a tackle from behind.
    g.reset(1);
    g.set_board(&[Cell::new(3, 4), Cell::new(3, 3)], 0).unwrap();
    g.step_actions(&[H, W], &mut r).unwrap(); // right's own-frame W = absolute east
    assert_eq!(g.board().owner, 1);
    // Strategy 1: not owning -1; bounced, so the distance did not shrink (strategy 1 has no
    // "away" term); steal +0.2; tackle from behind -1.
    assert_eq!(r[1], -1.0 + 0.2 + -1.0, "{r:?}");
    assert_eq!(r[0], 0.0 + -2.0, "the owner loses the ball: -2");
    // From the front (east of the owner).
    g.reset(1);
    g.set_board(&[Cell::new(3, 4), Cell::new(3, 5)], 0).unwrap();
    g.step_actions(&[H, E], &mut r).unwrap(); // own-frame E = absolute west
    assert_eq!(g.board().owner, 1);
    assert_eq!(r[1], -1.0 + 0.2 + 0.2, "{r:?}");
}
