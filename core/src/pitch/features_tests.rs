//! Tests of the relative positional features (hand-built positions, invariances, golden vector).
//!
//! Expected values of the hand-built cases were computed in f64 (Python `math`) from the
//! formulas of the module doc; they are compared with a tolerance of 1e-6 because the f32
//! coordinates (0.1, 0.3, ...) are not exact. The golden vector is compared bit for bit.

use super::*;
use crate::rng::{Purpose, Rng};

const TOL: f32 = 1e-6;

fn close(got: f32, want: f64, what: &str) {
    let err = got as f64 - want;
    assert!(
        -(TOL as f64) <= err && err <= TOL as f64,
        "{what}: got {got} ({:#010x}), want {want}",
        got.to_bits()
    );
}

/// Everybody far away (> 0.4 from the agent at (0.5, 0), behind it, off every line).
fn empty_scene() -> Positions {
    Positions {
        attackers: [[0.5, 0.0], [-0.5, 0.4], [-0.6, 0.4], [-0.7, 0.4]],
        defenders: [
            [-0.5, -0.4],
            [-0.6, -0.4],
            [-0.7, -0.4],
            [-0.8, -0.4],
            [-0.5, 0.3],
            [-0.6, 0.3],
            [-0.7, 0.3],
            [-0.9, 0.0],
        ],
        ball: [-0.95, 0.0],
    }
}

fn features(p: &Positions, agent: usize) -> [f32; FEATURES] {
    let mut out = [f32::NAN; FEATURES];
    extract(p, agent, &mut out).unwrap();
    out
}

fn random_positions(rng: &mut Rng) -> Positions {
    let pt = |rng: &mut Rng| -> Vec2 {
        [
            rng.unit_f32() * 2.0 - 1.0,
            (rng.unit_f32() * 2.0 - 1.0) * 0.42,
        ]
    };
    let mut p = Positions::default();
    for a in p.attackers.iter_mut() {
        *a = pt(rng);
    }
    for d in p.defenders.iter_mut() {
        *d = pt(rng);
    }
    p.ball = pt(rng);
    p
}

#[test]
fn layout_has_26_features_with_unique_names() {
    assert_eq!(FEATURES, 26);
    let n = names();
    assert_eq!(n[OFFENCE], "d_off1");
    assert_eq!(n[DEFENCE], "d_def1");
    assert_eq!(n[KEEPER_DIST], "d_keeper");
    assert_eq!(n[BALL_DIST], "d_ball");
    assert_eq!(n[GOAL_DIST], "d_goal");
    assert_eq!(n[DENSITY_OFF], "p_off_r0.1");
    assert_eq!(n[DENSITY_DEF + 3], "p_def_r0.4");
    assert_eq!(n[GOAL_LINE], "p_def_goal_line");
    assert_eq!(n[GOAL_TRIANGLE], "p_def_goal");
    assert_eq!(n[BALL_LANE], "p_def_ball");
    assert_eq!(n[ANGLE], "angle_goal");
    for i in 0..FEATURES {
        for j in 0..i {
            assert_ne!(n[i], n[j]);
        }
    }
}

#[test]
fn gaussian_is_exp_of_minus_the_square_of_3x_minus_d() {
    assert_eq!(gaussian(0.0, 0.0), 1.0);
    assert_eq!(gaussian(0.5, 1.5), 1.0);
    assert_eq!(
        gaussian(0.5, 0.5).to_bits(),
        crate::math::exp(-1.0).to_bits()
    );
    // As printed in §6, not exp(-(3(x - d))^2): g(0.16; 0.16) = exp(-0.32^2).
    close(
        gaussian(0.16, 0.16),
        0.9026684120809421,
        "bracket: exp(-0.1024)",
    );
}

#[test]
fn nth_closest_other_attacker_uses_its_own_d() {
    // Agent 0 at (0.5, 0); the others at 0.3, 0.1, 0.2 in index order.
    let mut p = empty_scene();
    p.attackers = [[0.5, 0.0], [0.5, 0.3], [0.6, 0.0], [0.5, -0.2]];
    let f = features(&p, 0);
    close(f[OFFENCE], 0.9805908312024284, "1st: exp(-(0.3-0.16)^2)");
    close(
        f[OFFENCE + 1],
        0.8847059049434834,
        "2nd: exp(-(0.6-0.25)^2)",
    );
    close(
        f[OFFENCE + 2],
        0.7470673031371957,
        "3rd: exp(-(0.9-0.36)^2)",
    );
    // The agent itself is not among the others: agent 2 at (0.6, 0) sees agent 0 at 0.1.
    let f2 = features(&p, 2);
    close(f2[OFFENCE], 0.9805908312024284, "agent 2, 1st");
}

#[test]
fn nth_closest_defender_includes_the_keeper_and_keeper_has_its_own_feature() {
    // Agent at (0.5, 0); defenders at 0.35, 0.05, 0.25, 0.15, 0.1, 0.2, 0.3 and keeper 0.4.
    let mut p = empty_scene();
    p.defenders = [
        [0.5, 0.35],
        [0.55, 0.0],
        [0.5, -0.25],
        [0.35, 0.0],
        [0.5, 0.1],
        [0.3, 0.0],
        [0.5, -0.3],
        [0.9, 0.0],
    ];
    let f = features(&p, 0);
    let want = [
        0.9951119854158298, // exp(-(0.15 - 0.08)^2)
        0.9715136109702956, // exp(-(0.30 - 0.13)^2)
        0.9193393175665182, // exp(-(0.45 - 0.16)^2)
        0.8589023862078475, // exp(-(0.60 - 0.21)^2)
        0.7709744845001153, // exp(-(0.75 - 0.24)^2)
        0.6808590290919248, // exp(-(0.90 - 0.28)^2)
        0.5954725422392698, // exp(-(1.05 - 0.33)^2)
        0.5612437364432348, // exp(-(1.20 - 0.44)^2)
    ];
    for n in 0..DEFENDERS {
        close(f[DEFENCE + n], want[n], "n-th closest defender");
    }
    close(
        f[KEEPER_DIST],
        0.4855368951540793,
        "keeper: exp(-(1.2 - 0.35)^2)",
    );
}

#[test]
fn ball_and_goal_distances_use_d_zero() {
    let mut p = empty_scene();
    p.ball = [0.5, 0.1];
    let f = features(&p, 0);
    close(f[BALL_DIST], 0.9139311852712282, "ball at 0.1: exp(-0.09)");
    close(f[GOAL_DIST], 0.10539922456186433, "goal at 0.5: exp(-2.25)");
    // On the ball, at the goal centre: 1.
    p.ball = [1.0, 0.0];
    p.attackers[0] = [1.0, 0.0];
    let f = features(&p, 0);
    assert_eq!(f[BALL_DIST], 1.0);
    assert_eq!(f[GOAL_DIST], 1.0);
}

#[test]
fn density_counts_players_inside_each_radius() {
    let mut p = empty_scene();
    p.attackers = [[0.0, 0.0], [0.05, 0.0], [0.0, -0.25], [0.3, 0.4]]; // 0.05, 0.25, 0.5
    p.defenders = [
        [0.0, 0.05],   // 0.05
        [-0.15, 0.0],  // 0.15
        [0.09, 0.12],  // 0.15
        [0.35, 0.0],   // 0.35
        [0.0, -0.35],  // 0.35
        [-0.21, 0.28], // 0.35
        [0.6, 0.0],    // 0.6
        [0.9, 0.0],    // 0.9 (keeper)
    ];
    let f = features(&p, 0);
    let off = [1.0 / 3.0, 1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0];
    let def = [1.0 / 8.0, 3.0 / 8.0, 3.0 / 8.0, 6.0 / 8.0];
    for r in 0..4 {
        close(f[DENSITY_OFF + r], off[r], "attackers within r");
        assert_eq!(f[DENSITY_DEF + r], def[r] as f32, "defenders within r");
    }
    // Everybody far away: all zero.
    let f = features(&empty_scene(), 0);
    for r in 0..4 {
        assert_eq!(f[DENSITY_OFF + r], 0.0);
        assert_eq!(f[DENSITY_DEF + r], 0.0);
    }
}

#[test]
fn goal_line_counts_defenders_strictly_nearer_the_goal_line() {
    let mut p = empty_scene();
    p.defenders[0] = [0.6, 0.4]; // ahead, far out wide: counts
    p.defenders[1] = [0.51, -0.3]; // ahead: counts
    p.defenders[2] = [0.5, 0.1]; // level with the agent: does not count
    p.defenders[7] = [0.98, 0.0]; // keeper ahead: counts
    let f = features(&p, 0);
    assert_eq!(f[GOAL_LINE], 3.0 / 8.0);
    assert_eq!(features(&empty_scene(), 0)[GOAL_LINE], 0.0);
}

#[test]
fn goal_counts_defenders_inside_the_triangle_agent_posts() {
    // Agent at (0.5, 0): the triangle's half height at x is 0.044 (x - 0.5) / 0.5.
    let mut p = empty_scene();
    p.defenders = [
        [0.9, 0.0],    // inside
        [0.75, 0.02],  // inside (bound 0.022)
        [0.75, 0.03],  // outside
        [1.0, 0.044],  // on the bottom post (a vertex): inside
        [0.4, 0.0],    // behind the agent: outside
        [0.9, -0.05],  // outside (bound 0.0352)
        [0.0, 0.0],    // far behind: outside
        [0.99, -0.03], // keeper, inside (bound 0.04312)
    ];
    let f = features(&p, 0);
    assert_eq!(f[GOAL_TRIANGLE], 4.0 / 8.0);

    // Off to the side: agent at (0.8, 0.3); at x = 0.9 the triangle spans y in [0.128, 0.172].
    p.attackers[0] = [0.8, 0.3];
    p.defenders = empty_scene().defenders;
    p.defenders[3] = [0.9, 0.15]; // inside
    p.defenders[4] = [0.9, 0.0]; // outside (y < 0.128)
    p.defenders[5] = [0.9, 0.2]; // outside (y > 0.172)
    assert_eq!(features(&p, 0)[GOAL_TRIANGLE], 1.0 / 8.0);

    // Degenerate triangle (agent on the goal line): 0.
    p.attackers[0] = [1.0, 0.3];
    p.defenders[3] = [1.0, 0.0];
    assert_eq!(features(&p, 0)[GOAL_TRIANGLE], 0.0);
}

#[test]
fn ball_lane_counts_defenders_within_tolerance_of_the_segment() {
    // Agent (0, 0), ball (0.3, 0.3): a diagonal lane.
    let mut p = empty_scene();
    p.attackers[0] = [0.0, 0.0];
    p.ball = [0.3, 0.3];
    p.defenders[0] = [0.15, 0.15]; // exactly on the line: counts
    p.defenders[1] = [0.16, 0.14]; // 0.0141 off the line: counts
    p.defenders[2] = [0.17, 0.13]; // 0.0283 off the line: does not count
    p.defenders[3] = [0.4, 0.4]; // on the line but beyond the ball: does not count
    p.defenders[4] = [-0.05, -0.05]; // on the line but behind the agent: does not count
    let f = features(&p, 0);
    assert_eq!(f[BALL_LANE], 2.0 / 8.0);

    // Agent (0.5, 0), ball (0.7, 0): the capsule's round ends.
    let mut p = empty_scene();
    p.ball = [0.7, 0.0];
    p.defenders[0] = [0.6, 0.0]; // on the line
    p.defenders[1] = [0.6, 0.015]; // inside the tolerance
    p.defenders[2] = [0.6, 0.03]; // outside
    p.defenders[3] = [0.71, 0.0]; // 0.01 beyond the ball: inside the capsule
    p.defenders[4] = [0.8, 0.0]; // 0.1 beyond the ball: outside
    p.defenders[5] = [0.4, 0.0]; // behind the agent: outside
    assert_eq!(features(&p, 0)[BALL_LANE], 3.0 / 8.0);

    // The agent on the ball: a disc of radius 0.02 around it.
    p.ball = [0.5, 0.0];
    p.defenders[0] = [0.51, 0.01];
    p.defenders[1] = [0.5, 0.03];
    p.defenders[3] = [0.8, 0.0];
    assert_eq!(features(&p, 0)[BALL_LANE], 1.0 / 8.0);
}

#[test]
fn angle_to_goal_is_zero_in_front_and_grows_to_the_side() {
    let mut p = empty_scene();
    assert_eq!(features(&p, 0)[ANGLE], 0.0); // (0.5, 0): straight in front
    p.attackers[0] = [-0.9, 0.0];
    assert_eq!(features(&p, 0)[ANGLE], 0.0);
    p.attackers[0] = [0.8, 0.2]; // 45 degrees below
    close(features(&p, 0)[ANGLE], 0.25, "45 degrees");
    p.attackers[0] = [0.8, -0.2]; // 45 degrees above: same
    close(features(&p, 0)[ANGLE], 0.25, "45 degrees, other side");
    p.attackers[0] = [0.5, 0.3]; // atan(0.3 / 0.5) / pi
    close(
        features(&p, 0)[ANGLE],
        0.1720208696226307,
        "off to the side: atan(0.6) / pi",
    );
    p.attackers[0] = [1.0, 0.3]; // level with the goal line
    close(features(&p, 0)[ANGLE], 0.5, "level");
}

#[test]
fn features_do_not_depend_on_the_order_of_the_other_players() {
    let mut rng = Rng::stream(20250208, 0, Purpose::ENV);
    for _ in 0..500 {
        let p = random_positions(&mut rng);
        // A random permutation of the attackers and of the outfield defenders (keeper stays 7).
        let mut pa = [0usize, 1, 2, 3];
        for i in (1..ATTACKERS).rev() {
            pa.swap(i, rng.below(i as u32 + 1) as usize);
        }
        let mut pd = [0usize, 1, 2, 3, 4, 5, 6];
        for i in (1..KEEPER).rev() {
            pd.swap(i, rng.below(i as u32 + 1) as usize);
        }
        let mut q = p;
        for (dst, &src) in q.attackers.iter_mut().zip(pa.iter()) {
            *dst = p.attackers[src];
        }
        for (dst, &src) in q.defenders.iter_mut().zip(pd.iter()) {
            *dst = p.defenders[src];
        }
        for (i, &src) in pa.iter().enumerate() {
            let a = features(&p, src);
            let b = features(&q, i);
            for k in 0..FEATURES {
                assert_eq!(
                    a[k].to_bits(),
                    b[k].to_bits(),
                    "feature {k} changed under permutation"
                );
            }
        }
    }
}

#[test]
fn features_are_finite_and_in_range_for_random_positions() {
    let mut rng = Rng::stream(7, 0, Purpose::ENV);
    let mut all = [[0.0f32; FEATURES]; ATTACKERS];
    for _ in 0..2000 {
        let p = random_positions(&mut rng);
        extract_all(&p, &mut all);
        for (agent, f) in all.iter().enumerate() {
            assert_eq!(*f, features(&p, agent), "extract_all agrees with extract");
            for (k, &x) in f.iter().enumerate() {
                assert!(
                    x.is_finite() && (0.0..=1.0).contains(&x),
                    "feature {k} = {x}"
                );
            }
            for r in 0..4 {
                let n_off = f[DENSITY_OFF + r] * 3.0;
                let n_def = f[DENSITY_DEF + r] * 8.0;
                assert!(n_off == (n_off as u32) as f32 && n_def == (n_def as u32) as f32);
                if r > 0 {
                    assert!(f[DENSITY_OFF + r] >= f[DENSITY_OFF + r - 1]);
                    assert!(f[DENSITY_DEF + r] >= f[DENSITY_DEF + r - 1]);
                }
            }
            // Between the agent and the goal implies between the agent and the goal line
            // (for an agent in front of the goal line).
            if p.attackers[agent][0] < 1.0 {
                assert!(f[GOAL_TRIANGLE] <= f[GOAL_LINE] + 1.0 / 8.0);
            }
        }
    }
}

/// Scenes on a coarse lattice, so that distances tie, defenders sit exactly on radii,
/// lane ends and triangle edges, agents stand on the goal line (degenerate triangle), on
/// the ball and on each other: the four-lane [`extract_all`] must still give the one-agent
/// [`extract`]'s bits.
#[test]
fn extract_all_equals_extract_on_tie_heavy_lattice_scenes() {
    let mut rng = Rng::stream(19, 0, Purpose::ENV);
    let lattice = |rng: &mut Rng| -> Vec2 {
        [
            1.0 - rng.below(9) as f32 * 0.1,
            (rng.below(9) as f32 - 4.0) * 0.011,
        ]
    };
    let mut all = [[0.0f32; FEATURES]; ATTACKERS];
    for _ in 0..20_000 {
        let mut p = Positions::default();
        for a in p.attackers.iter_mut() {
            *a = lattice(&mut rng);
        }
        for d in p.defenders.iter_mut() {
            *d = lattice(&mut rng);
        }
        p.ball = lattice(&mut rng);
        extract_all(&p, &mut all);
        for (agent, f) in all.iter().enumerate() {
            assert_eq!(
                f.map(f32::to_bits),
                features(&p, agent).map(f32::to_bits),
                "agent {agent} in {p:?}"
            );
        }
    }
}

#[test]
fn extract_refuses_an_agent_index_out_of_range_and_leaves_the_output_alone() {
    let mut out = [7.0f32; FEATURES];
    assert_eq!(
        extract(&empty_scene(), ATTACKERS, &mut out),
        Err(NoSuchAttacker {
            agent: ATTACKERS as u32
        })
    );
    assert!(out.iter().all(|&x| x == 7.0));
}

/// A fixed attacking scene: attacker 1 on the ball at (0.71, 0.05), attacker 0 (the agent)
/// at (0.62, -0.11), defender 0 in the passing lane, the keeper in the goal triangle.
const GOLDEN_SCENE: Positions = Positions {
    attackers: [[0.62, -0.11], [0.71, 0.05], [0.48, 0.21], [0.80, -0.02]],
    defenders: [
        [0.655, -0.07],
        [0.75, 0.02],
        [0.70, 0.15],
        [0.58, -0.20],
        [0.85, -0.10],
        [0.88, 0.07],
        [0.55, 0.05],
        [0.97, 0.01],
    ],
    ball: [0.71, 0.05],
};

/// The feature vector of attacker 0 in [`GOLDEN_SCENE`], as f32 bits. Produced by this
/// implementation on x86_64; every entry agrees with an independent f64 evaluation of the
/// formulas to within 1e-6 (checked below), and the bits must be the same on every target.
///
/// Regenerated once, deliberately: when the Gaussian moved from libm's `expf` to
/// `math::exp_neg` (for speed), d_off1 moved by one ulp (0x3f5b_c119 -> 0x3f5b_c118); the
/// other 25 entries kept their bits.
const GOLDEN_BITS: [u32; FEATURES] = [
    0x3f5b_c118, // d_off1 = 0.8584151269996185
    0x3f61_e3c1, // d_off2 = 0.8823814988136292
    0x3f1f_7f8f, // d_off3 = 0.6230401396751404
    0x3f7e_6399, // d_def1 = 0.9937072396278381
    0x3f79_1609, // d_def2 = 0.972992479801178
    0x3f60_3e70, // d_def3 = 0.8759527206420898
    0x3f63_d029, // d_def4 = 0.8898950219154358
    0x3f50_f2f3, // d_def5 = 0.8162071108818054
    0x3f40_0e54, // d_def6 = 0.7502186298370361
    0x3f2e_959e, // d_def7 = 0.681970477104187
    0x3f23_6995, // d_def8 = 0.638329803943634
    0x3f0f_adaa, // d_keeper = 0.5612436532974243
    0x3f3d_0650, // d_ball = 0.738377571105957
    0x3e7a_60c6, // d_goal = 0.24450978636741638
    0x0000_0000, // p_off_r0.1 = 0.0
    0x3eaa_aaab, // p_off_r0.2 = 0.3333333432674408
    0x3f2a_aaab, // p_off_r0.3 = 0.6666666865348816
    0x3f80_0000, // p_off_r0.4 = 1.0
    0x3e80_0000, // p_def_r0.1 = 0.25
    0x3f00_0000, // p_def_r0.2 = 0.5
    0x3f40_0000, // p_def_r0.3 = 0.75
    0x3f80_0000, // p_def_r0.4 = 1.0
    0x3f40_0000, // p_def_goal_line = 0.75
    0x3e00_0000, // p_def_goal = 0.125
    0x3e00_0000, // p_def_ball = 0.125
    0x3db7_afcb, // angle_goal = 0.08969076722860336
];

/// The same vector from the f64 reference evaluation (Python `math`).
const GOLDEN_F64: [f64; FEATURES] = [
    0.8584151605699613,
    0.8823814592106809,
    0.623040076067117,
    0.9937072328659246,
    0.9729924959125249,
    0.8759526800496888,
    0.8898949842138415,
    0.8162071431583551,
    0.750218643022624,
    0.6819704003774218,
    0.6383299284950751,
    0.561243736443235,
    0.7383775498752073,
    0.2445097728767429,
    0.0,
    1.0 / 3.0,
    2.0 / 3.0,
    1.0,
    0.25,
    0.5,
    0.75,
    1.0,
    0.75,
    0.125,
    0.125,
    0.0896907710015749,
];

#[test]
fn golden_vector_of_attacker_0_is_bit_exact() {
    let f = features(&GOLDEN_SCENE, 0);
    for k in 0..FEATURES {
        close(f[k], GOLDEN_F64[k], names()[k]);
    }
    let bits = f.map(f32::to_bits);
    assert_eq!(bits, GOLDEN_BITS, "golden bits: {bits:#010x?}");
}

#[test]
fn sorting_networks_sort_every_input() {
    // 0-1 principle: a comparator network sorts every input iff it sorts every 0/1 input.
    for m in 0u32..(1 << 8) {
        let mut v = [0.0f32; 8];
        for (i, x) in v.iter_mut().enumerate() {
            *x = ((m >> i) & 1) as f32;
        }
        sort(&mut v, &NET8);
        assert!(
            v.windows(2).all(|w| w[0] <= w[1]),
            "NET8 fails on {m:#010b}"
        );
        if m < 8 {
            let mut w = [0.0f32; 3];
            for (i, x) in w.iter_mut().enumerate() {
                *x = ((m >> i) & 1) as f32;
            }
            sort(&mut w, &NET3);
            assert!(w[0] <= w[1] && w[1] <= w[2], "NET3 fails on {m:#05b}");
        }
    }
    // Random values with ties against a plain insertion sort.
    let mut rng = Rng::stream(3, 0, Purpose::ENV);
    for _ in 0..1000 {
        let mut v = [0.0f32; 8];
        for x in v.iter_mut() {
            *x = rng.below(6) as f32 * 0.1;
        }
        let mut want = v;
        for i in 1..8 {
            let mut j = i;
            while j > 0 && want[j] < want[j - 1] {
                want.swap(j, j - 1);
                j -= 1;
            }
        }
        sort(&mut v, &NET8);
        assert_eq!(v.map(f32::to_bits), want.map(f32::to_bits));
    }
}

// ---- feature expectations ------------------------------------------------------------------

fn all_features(p: &Positions) -> [[f32; FEATURES]; ATTACKERS] {
    let mut out = [[0.0; FEATURES]; ATTACKERS];
    extract_all(p, &mut out);
    out
}

#[test]
fn discounted_sums_weight_state_t_by_a_running_product_of_gamma() {
    let mut rng = Rng::stream(11, 0, Purpose::SCRIPT);
    let states: [Positions; 3] = core::array::from_fn(|_| random_positions(&mut rng));
    let g = 0.9f32;
    let mut d = Discounted::new(g);
    for p in &states {
        d.push(p);
    }
    assert_eq!(d.steps(), 3);
    let phi = states.map(|p| all_features(&p));
    let w = [1.0, g, g * g];
    for (k, row) in d.sum.iter().enumerate() {
        for (j, got) in row.iter().enumerate() {
            // The same operations in the same order: 0 + 1·φ0, + γ·φ1, + (γ·γ)·φ2.
            let want = ((0.0 + w[0] * phi[0][k][j]) + w[1] * phi[1][k][j]) + w[2] * phi[2][k][j];
            assert_eq!(got.to_bits(), want.to_bits(), "attacker {k}, feature {j}");
        }
    }
    // push_features and push are the same summation.
    let mut e = Discounted::new(g);
    for f in &phi {
        e.push_features(f);
    }
    assert_eq!(d, e);
}

#[test]
fn expectations_are_the_mean_of_the_trajectories_discounted_sums() {
    let mut rng = Rng::stream(12, 0, Purpose::SCRIPT);
    let states: [Positions; 5] = core::array::from_fn(|_| random_positions(&mut rng));
    let trajectories: [&[Positions]; 3] = [&states[..2], &states[2..5], &states[4..]];
    let (mu, m) = expectations(trajectories, GAMMA);
    assert_eq!(m, 3);
    let mut sums = [[[0.0f32; FEATURES]; ATTACKERS]; 3];
    for (s, t) in sums.iter_mut().zip(trajectories) {
        let mut d = Discounted::new(GAMMA);
        for p in t {
            d.push(p);
        }
        *s = d.sum;
    }
    for (k, row) in mu.iter().enumerate() {
        for (j, got) in row.iter().enumerate() {
            let want = ((sums[0][k][j] + sums[1][k][j]) + sums[2][k][j]) / 3.0;
            assert_eq!(got.to_bits(), want.to_bits(), "attacker {k}, feature {j}");
        }
    }
    // γ = 1: plain sums. One state: its features. No trajectory: zeros.
    let (one, n) = expectations([&states[..1]], 1.0);
    assert_eq!((one, n), (all_features(&states[0]), 1));
    let (none, n) = expectations(core::iter::empty(), GAMMA);
    assert_eq!((none, n), ([[0.0; FEATURES]; ATTACKERS], 0));
    assert_eq!(Expectations::default().mean(), none);
}
