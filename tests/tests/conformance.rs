//! Generic conformance: every environment and preset of the core against the contract of
//! the [`Env`] trait, on every target (the OpenSpiel habit of one checker for all games).
//!
//! The environments: Grid Soccer (`paper`, `gss` 1 v 1, `gss` 2 v 2 and 3 v 3 with passes
//! on 10 x 18 with `Kings` moves, every `Kickoff` rule, every `Homes` kind, a short step
//! cap), Pen Football (two players on `classic` and `default`, every drill, the
//! curriculum), the versus wrappers of both (built-in bots in either seat) and the pitch
//! (default, and sprinting attackers without offside). Each plays uniformly random actions
//! from a seeded [`Rng`], resetting with `episode_seed(seed, k)` after every episode, and
//! must:
//!
//! - give the same digest sequence from the same seed and another from another seed;
//! - leave the digest unchanged when it refuses a step (wrong action count, out-of-range
//!   action, short reward slice, a step after the episode ended) or an observation (no such
//!   agent, short buffer), with the documented error;
//! - keep every observation component finite and within `observation_bounds`;
//! - end every episode (terminated or truncated) within `max_episode_steps`, report
//!   `is_over` exactly from a done step to the next reset;
//! - describe itself consistently (agent and action names, observation length, agents).
//!
//! Failures are collected over all environments and reported together (on wasm32 a panic
//! aborts the whole harness, so one assertion at the end says everything at once).

use soccerlab_core::env::{Env, MAX_AGENTS, MAX_OBSERVATION, ObserveError, StepError};
use soccerlab_core::grid::{self, Cell, Homes, Kickoff, MoveSet, Preset};
use soccerlab_core::pen::{self, drill::Drill};
use soccerlab_core::pitch;
use soccerlab_core::policy::{self, Seats, Versus};
use soccerlab_core::rng::{Purpose, Rng, episode_seed};
use soccerlab_core::systems::{AnyEnv, GridVersus, PenVersus};

/// Random steps per environment in the long runs (bounds, episode lengths; refusals take
/// half), unless the case says otherwise: every run stays a few thousand steps, because the
/// tests also run in debug builds under qemu and Node.
const STEPS: u32 = 1_500;
/// Steps for the environments whose steps cost the most (the pitch's defence, the block
/// drills' generated shots); their episodes are short, so this is still many episodes.
const SHORT: u32 = 600;
/// Steps for Pen Football's matches, whose steps are cheap: past the 1800-tick truncation,
/// so that random play reaches it.
const LONG: u32 = 2_000;
/// Steps of each determinism run.
const DETERMINISM_STEPS: u32 = 300;
/// How often (in steps) a run also tries the refused calls.
const PROBE_EVERY: u32 = 61;

struct Case {
    name: String,
    env: AnyEnv,
    /// Random steps of the long runs.
    steps: u32,
}

fn case(name: &str, env: impl Into<AnyEnv>) -> Case {
    Case {
        name: name.to_string(),
        env: env.into(),
        steps: STEPS,
    }
}

fn short(mut c: Case) -> Case {
    c.steps = SHORT;
    c
}

fn long(mut c: Case) -> Case {
    c.steps = LONG;
    c
}

fn grid_env(cfg: grid::Config) -> grid::Env {
    grid::Env::new(cfg).expect("valid grid configuration")
}

fn pen_env(cfg: pen::env::Config) -> pen::Env {
    pen::Env::new(cfg).expect("valid pen configuration")
}

fn pitch_env(cfg: pitch::env::Config) -> pitch::Env {
    pitch::Env::new(cfg).expect("valid pitch configuration")
}

/// `gss` with `n` players a side on 10 x 18, diagonals and passes.
fn gss_kings(n: u8) -> grid::Config {
    let mut c = grid::Config::preset(Preset::Gss);
    c.team_size = n;
    c.rows = 10;
    c.cols = 18;
    c.moves = MoveSet::Kings;
    c.passes = true;
    c
}

fn gss_team(n: u8) -> grid::Config {
    let mut c = grid::Config::preset(Preset::Gss);
    c.team_size = n;
    c
}

/// Grid Soccer against a built-in team: `bot` plays the left team if `bot_left`, else the
/// right one, from the homes its GSS client sends.
fn grid_versus(
    mut cfg: grid::Config,
    bot: policy::grid::Bot<'static>,
    bot_left: bool,
) -> GridVersus {
    let n = cfg.team_size as usize;
    let side = if bot_left { 0 } else { 1 };
    if let Some(h) = bot.homes() {
        cfg.homes[side] = h;
    }
    let seats = if bot_left {
        Seats::range(0, n)
    } else {
        Seats::range(n, 2 * n)
    };
    Versus::new(grid_env(cfg), bot, seats).expect("valid seats")
}

fn pen_versus(cfg: pen::env::Config, bot: &str, seat: usize) -> PenVersus {
    let bot = policy::pen::Bot::from_name(bot).expect("a built-in bot");
    Versus::new(pen_env(cfg), bot, Seats::one(seat)).expect("valid seats")
}

/// Every environment and preset under test.
fn cases() -> Vec<Case> {
    // Grid Soccer.
    let mut v = vec![
        case("grid/paper", grid_env(grid::Config::preset(Preset::Paper))),
        case("grid/gss-1v1", grid_env(grid::Config::preset(Preset::Gss))),
        case("grid/gss-2v2", grid_env(gss_team(2))),
        case("grid/gss-2v2-kings-10x18", grid_env(gss_kings(2))),
        case("grid/gss-3v3-kings-10x18", grid_env(gss_kings(3))),
    ];
    for k in [Kickoff::Left, Kickoff::Conceding, Kickoff::Random] {
        let mut c = gss_team(2);
        c.kickoff = k;
        c.step_cap = 120;
        v.push(case(
            &format!("grid/gss-2v2-cap120-kickoff-{}", k.name()),
            grid_env(c),
        ));
    }
    let mut cells = [Cell::new(1, 1); grid::config::MAX_TEAM as usize];
    cells[0] = Cell::new(1, 2);
    cells[1] = Cell::new(3, 3);
    cells[2] = Cell::new(6, 4);
    let homes = [
        ("gss", Homes::Gss),
        ("hand_coded", Homes::HandCoded),
        ("random_client", Homes::RandomClient),
        ("cells", Homes::Cells(cells)),
    ];
    // Every kind on each side: each team's homes against the next kind's.
    for (k, &(name, h)) in homes.iter().enumerate() {
        let (other, o) = homes[(k + 1) % homes.len()];
        let mut c = gss_team(3);
        c.homes = [h, o];
        c.kickoff = Kickoff::Conceding;
        c.step_cap = 150;
        v.push(case(
            &format!("grid/gss-3v3-cap150-homes-{name}-vs-{other}"),
            grid_env(c),
        ));
    }
    let mut c = grid::Config::preset(Preset::Paper);
    c.step_cap = 25;
    v.push(case("grid/paper-cap25", grid_env(c)));

    // Grid Soccer against built-in teams, on either side.
    v.push(case(
        "grid-versus/paper-hand_coded-right",
        grid_versus(
            grid::Config::preset(Preset::Paper),
            policy::grid::Bot::HandCoded,
            false,
        ),
    ));
    v.push(case(
        "grid-versus/gss-1v1-hand_coded-left",
        grid_versus(
            grid::Config::preset(Preset::Gss),
            policy::grid::Bot::HandCoded,
            true,
        ),
    ));
    v.push(case(
        "grid-versus/gss-2v2-kings-10x18-random-right",
        grid_versus(gss_kings(2), policy::grid::Bot::random(), false),
    ));
    v.push(case(
        "grid-versus/gss-3v3-kings-10x18-hand_coded-left",
        grid_versus(gss_kings(3), policy::grid::Bot::HandCoded, true),
    ));

    // Pen Football.
    for p in [pen::Preset::Classic, pen::Preset::Default] {
        v.push(long(case(
            &format!("pen/{}-2p", p.name()),
            pen_env(pen::env::Config::two_player(p)),
        )));
    }
    let mut c = pen::env::Config::two_player(pen::Preset::Default);
    c.end_on_goal = false;
    c.max_ticks = 400;
    v.push(case("pen/default-2p-ten-goals-400", pen_env(c)));
    for d in Drill::ALL {
        // Both ends of the accepted range (the block drills accept only 0).
        let (lo, hi) = d.par_range();
        let c = case(
            &format!("pen/default-drill-{}-par{lo}", d.name()),
            pen_env(pen::env::Config::drill(pen::Preset::Default, d, lo)),
        );
        // the block drills generate a shot per reset (up to 1000 candidates)
        v.push(if d.uses_par() { c } else { short(c) });
        if hi != lo {
            v.push(case(
                &format!("pen/classic-drill-{}-par{hi}", d.name()),
                pen_env(pen::env::Config::drill(pen::Preset::Classic, d, hi)),
            ));
        }
    }
    v.push(case(
        "pen/default-curriculum",
        pen_env(pen::env::Config::curriculum(pen::Preset::Default)),
    ));

    // Pen Football against built-in bots, in either seat.
    let two = pen::env::Config::two_player(pen::Preset::Default);
    let classic = pen::env::Config::two_player(pen::Preset::Classic);
    let versus = [
        ("default-atul-blue", two, "atul", 1),
        ("default-atul-red", two, "atul", 0),
        ("default-random-blue", two, "random", 1),
        ("classic-dummy-red", classic, "dummy", 0),
    ];
    for (name, cfg, bot, seat) in versus {
        let env = pen_versus(cfg, bot, seat);
        v.push(long(case(&format!("pen-versus/{name}"), env)));
    }

    // The pitch (the rule-based defence makes its steps the dearest).
    v.push(short(case(
        "pitch/default",
        pitch_env(pitch::env::Config::DEFAULT),
    )));
    let mut c = pitch::env::Config::DEFAULT;
    c.attacker_speed = 8.0;
    c.offside = false;
    v.push(short(case("pitch/speed8-nooffside", pitch_env(c))));
    let mut c = pitch::env::Config::DEFAULT;
    c.difficulty = 1.0;
    c.max_steps = 40;
    v.push(short(case("pitch/difficulty1-max40", pitch_env(c))));

    v
}

/// One uniformly random action per agent, from `rng`.
fn random_actions(env: &AnyEnv, rng: &mut Rng, out: &mut Vec<u32>) {
    out.clear();
    for i in 0..env.agents() {
        out.push(rng.below(env.action_count(i)));
    }
}

/// The digests of a random run: after the first reset, after every step and after every
/// reset that follows a done step. A refused step ends the run with an error.
fn digests(mut env: AnyEnv, seed: u64, steps: u32) -> Result<Vec<u64>, String> {
    let mut rng = Rng::stream(seed, 0, Purpose::SCRIPT);
    let mut actions = Vec::new();
    let mut rewards = vec![0.0f32; MAX_AGENTS];
    let mut episode = 0;
    env.reset(seed);
    let mut out = vec![env.digest()];
    for t in 0..steps {
        random_actions(&env, &mut rng, &mut actions);
        let status = env
            .step(&actions, &mut rewards)
            .map_err(|e| format!("step {t} refused: {e}"))?;
        out.push(env.digest());
        if status.done() {
            episode += 1;
            env.reset(episode_seed(seed, episode));
            out.push(env.digest());
        }
    }
    Ok(out)
}

/// Reports the collected failures (if any) in one panic.
fn report(what: &str, failures: &[String]) {
    assert!(
        failures.is_empty(),
        "{what}: {} failure(s):\n  {}",
        failures.len(),
        failures.join("\n  ")
    );
}

#[test]
fn the_environment_list_covers_every_system() {
    let cases = cases();
    let mut names: Vec<&str> = cases.iter().map(|c| c.name.as_str()).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), cases.len(), "case names must be unique");
    for system in ["grid/", "grid-versus/", "pen/", "pen-versus/", "pitch/"] {
        assert!(names.iter().any(|n| n.starts_with(system)), "{system}");
    }
    for d in Drill::ALL {
        assert!(
            names
                .iter()
                .any(|n| n.contains(&format!("drill-{}-", d.name()))),
            "{}",
            d.name()
        );
    }
}

#[test]
fn the_same_seed_gives_the_same_digests_and_another_seed_others() {
    let mut failures = Vec::new();
    for c in cases() {
        let run = |seed| digests(c.env.clone(), seed, DETERMINISM_STEPS);
        match (run(7), run(7), run(8)) {
            (Ok(a), Ok(b), Ok(other)) => {
                if a != b {
                    let t = a.iter().zip(&b).position(|(x, y)| x != y);
                    failures.push(format!(
                        "{}: seed 7 played twice differs (first at digest {t:?}, lengths {} and {})",
                        c.name,
                        a.len(),
                        b.len()
                    ));
                }
                if a == other {
                    failures.push(format!("{}: seeds 7 and 8 give the same digests", c.name));
                }
            }
            (a, b, o) => {
                for e in [a.err(), b.err(), o.err()].into_iter().flatten() {
                    failures.push(format!("{}: {e}", c.name));
                }
            }
        }
    }
    report("determinism", &failures);
}

/// Tries every refused call on `env` in its current state; each must return its error and
/// leave the digest (and `is_over`) unchanged. While the episode runs, the step is refused
/// for its arguments (each wrong on its own); once it has ended, a valid step is refused.
fn probe_refusals(name: &str, at: &str, env: &mut AnyEnv, failures: &mut Vec<String>) {
    let n = env.agents();
    let before = env.digest();
    let over = env.is_over();
    let mut rewards = [0.0f32; MAX_AGENTS + 1];
    let mut check = |what: &str, env: &mut AnyEnv, got: Result<_, StepError>, want: StepError| {
        match got {
            Err(e) if e == want => {}
            Err(e) => failures.push(format!(
                "{name} {at}: {what}: error {e:?}, expected {want:?}"
            )),
            Ok(s) => failures.push(format!(
                "{name} {at}: {what}: accepted ({s:?}), expected {want:?}"
            )),
        }
        if env.digest() != before {
            failures.push(format!(
                "{name} {at}: {what}: a refused step changed the digest"
            ));
        }
    };
    let valid = vec![0u32; n];
    if over {
        let got = env.step(&valid, &mut rewards[..n]);
        check(
            "step after the episode ended",
            env,
            got,
            StepError::EpisodeOver,
        );
    } else {
        for len in [n.saturating_sub(1), n + 1] {
            if len == n {
                continue;
            }
            let actions = vec![0u32; len];
            let got = env.step(&actions, &mut rewards[..n]);
            let want = StepError::WrongActionCount {
                expected: n as u32,
                got: len as u32,
            };
            check(&format!("{len} actions"), env, got, want);
        }
        for agent in 0..n {
            let count = env.action_count(agent);
            for bad in [count, u32::MAX] {
                let mut actions = valid.clone();
                actions[agent] = bad;
                let got = env.step(&actions, &mut rewards[..n]);
                let want = StepError::ActionOutOfRange {
                    agent: agent as u32,
                    action: bad,
                    count,
                };
                check(&format!("action {bad} for agent {agent}"), env, got, want);
            }
        }
        let got = env.step(&valid, &mut rewards[..n - 1]);
        let want = StepError::RewardBufferTooSmall {
            needed: n as u32,
            got: n as u32 - 1,
        };
        check("a short reward slice", env, got, want);
    }
    let len = env.observation_len();
    let mut buf = [0.0f32; MAX_OBSERVATION + 1];
    let want = ObserveError::NoSuchAgent {
        agent: n as u32,
        agents: n as u32,
    };
    match env.observe(n, &mut buf) {
        Err(e) if e == want => {}
        other => failures.push(format!(
            "{name} {at}: observe agent {n}: {other:?}, expected {want:?}"
        )),
    }
    if len > 0 {
        let want = ObserveError::BufferTooSmall {
            needed: len as u32,
            got: len as u32 - 1,
        };
        match env.observe(0, &mut buf[..len - 1]) {
            Err(e) if e == want => {}
            other => failures.push(format!(
                "{name} {at}: observe into {} values: {other:?}, expected {want:?}",
                len - 1
            )),
        }
    }
    if env.digest() != before {
        failures.push(format!(
            "{name} {at}: a refused observation changed the digest"
        ));
    }
    if env.is_over() != over {
        failures.push(format!("{name} {at}: a refused call changed is_over"));
    }
}

#[test]
fn refused_steps_and_observations_change_nothing() {
    let mut failures = Vec::new();
    for mut c in cases() {
        let seed = 11;
        let mut rng = Rng::stream(seed, 0, Purpose::SCRIPT);
        let mut actions = Vec::new();
        let mut rewards = vec![0.0f32; MAX_AGENTS];
        let mut episode = 0;
        let mut probed_done = 0;
        c.env.reset(seed);
        probe_refusals(&c.name, "after reset", &mut c.env, &mut failures);
        for t in 0..c.steps / 2 {
            random_actions(&c.env, &mut rng, &mut actions);
            let Ok(status) = c.env.step(&actions, &mut rewards) else {
                failures.push(format!("{}: step {t} refused", c.name));
                break;
            };
            if t % PROBE_EVERY == 0 || (status.done() && probed_done < 5) {
                let at = format!("after step {t} ({status:?})");
                probe_refusals(&c.name, &at, &mut c.env, &mut failures);
                probed_done += status.done() as u32;
            }
            if status.done() {
                episode += 1;
                c.env.reset(episode_seed(seed, episode));
            }
        }
    }
    report("refusals", &failures);
}

/// The worst violation seen of one observation component.
struct Violation {
    value: f32,
    agent: usize,
    step: u32,
    count: u32,
}

#[test]
fn observations_stay_within_their_bounds() {
    let mut failures = Vec::new();
    let mut summary = Vec::new();
    for mut c in cases() {
        let seed = 21;
        let len = c.env.observation_len();
        let bounds: Vec<_> = (0..len).map(|k| c.env.observation_bounds(k)).collect();
        // component -> (lowest value seen, highest value seen, worst violation)
        let mut seen: Vec<(f32, f32, Option<Violation>)> = (0..len)
            .map(|_| (f32::INFINITY, f32::NEG_INFINITY, None))
            .collect();
        let mut rng = Rng::stream(seed, 0, Purpose::SCRIPT);
        let mut actions = Vec::new();
        let mut rewards = vec![0.0f32; MAX_AGENTS];
        let mut obs = vec![0.0f32; len];
        let mut episode = 0;
        c.env.reset(seed);
        for t in 0..=c.steps {
            for agent in 0..c.env.agents() {
                if let Err(e) = c.env.observe(agent, &mut obs) {
                    failures.push(format!(
                        "{}: observe agent {agent} at step {t}: {e}",
                        c.name
                    ));
                    continue;
                }
                for (k, &x) in obs.iter().enumerate() {
                    let s = &mut seen[k];
                    if x < s.0 {
                        s.0 = x;
                    }
                    if x > s.1 {
                        s.1 = x;
                    }
                    if !(x.is_finite() && bounds[k].contains(x)) {
                        let b = bounds[k];
                        // the farther outside, the worse; NaN is always the worst
                        let worse = |old: f32| {
                            x.is_nan() || (x < b.low && x < old) || (x > b.high && x > old)
                        };
                        match &mut s.2 {
                            Some(v) => {
                                v.count += 1;
                                if !v.value.is_nan() && worse(v.value) {
                                    (v.value, v.agent, v.step) = (x, agent, t);
                                }
                            }
                            None => {
                                s.2 = Some(Violation {
                                    value: x,
                                    agent,
                                    step: t,
                                    count: 1,
                                })
                            }
                        }
                    }
                }
            }
            if t == c.steps {
                break;
            }
            random_actions(&c.env, &mut rng, &mut actions);
            let Ok(status) = c.env.step(&actions, &mut rewards) else {
                failures.push(format!("{}: step {t} refused", c.name));
                break;
            };
            if status.done() {
                episode += 1;
                c.env.reset(episode_seed(seed, episode));
            }
        }
        for (k, (lo, hi, v)) in seen.iter().enumerate() {
            let b = bounds[k];
            if b.low.is_nan() || b.high.is_nan() || b.low > b.high {
                failures.push(format!("{}: component {k}: bounds {b:?} are empty", c.name));
            }
            if let Some(v) = v {
                failures.push(format!(
                    "{}: component {k} = {:?} (bits {:#010x}) outside [{:?}, {:?}] (agent {}, step {} of seed {seed}; {} observations outside, range seen [{lo:?}, {hi:?}])",
                    c.name,
                    v.value,
                    v.value.to_bits(),
                    b.low,
                    b.high,
                    v.agent,
                    v.step,
                    v.count,
                ));
            }
        }
        summary.push(format!(
            "{}: {episode} episodes in {} steps",
            c.name, c.steps
        ));
    }
    println!("{}", summary.join("\n"));
    report("observation bounds", &failures);
}

#[test]
fn every_episode_ends_within_max_episode_steps_and_is_over_tracks_it() {
    let mut failures = Vec::new();
    let mut summary = Vec::new();
    for mut c in cases() {
        let seed = 31;
        let max = c.env.max_episode_steps();
        if max == 0 {
            failures.push(format!("{}: max_episode_steps is 0", c.name));
            continue;
        }
        let mut rng = Rng::stream(seed, 0, Purpose::SCRIPT);
        let mut actions = Vec::new();
        let mut rewards = vec![0.0f32; MAX_AGENTS];
        let mut episode = 0;
        let mut length = 0u32;
        let mut longest = 0u32;
        c.env.reset(seed);
        if c.env.is_over() {
            failures.push(format!("{}: is_over right after reset", c.name));
        }
        for t in 0..c.steps {
            random_actions(&c.env, &mut rng, &mut actions);
            let status = match c.env.step(&actions, &mut rewards) {
                Ok(s) => s,
                Err(e) => {
                    failures.push(format!("{}: step {t} refused: {e}", c.name));
                    break;
                }
            };
            length += 1;
            if status.done() != c.env.is_over() {
                failures.push(format!(
                    "{}: step {t} (episode {episode}, length {length}) returned {status:?} but is_over is {}",
                    c.name,
                    c.env.is_over()
                ));
                break;
            }
            if !status.done() && length >= max {
                failures.push(format!(
                    "{}: episode {episode} still running after {length} steps (max_episode_steps {max})",
                    c.name
                ));
                break;
            }
            if status.done() {
                longest = longest.max(length);
                episode += 1;
                length = 0;
                c.env.reset(episode_seed(seed, episode));
                if c.env.is_over() {
                    failures.push(format!("{}: is_over right after reset {episode}", c.name));
                    break;
                }
            }
        }
        if episode == 0 && c.steps >= max {
            failures.push(format!("{}: no episode ended in {} steps", c.name, c.steps));
        }
        summary.push(format!(
            "{}: {episode} episodes in {} steps, longest {longest} (max_episode_steps {max})",
            c.name, c.steps
        ));
    }
    println!("{}", summary.join("\n"));
    report("episode lengths", &failures);
}

#[test]
fn every_spec_is_consistent() {
    let mut failures = Vec::new();
    for mut c in cases() {
        let e = &mut c.env;
        e.reset(1);
        let mut fail = |m: String| failures.push(format!("{}: {m}", c.name));
        let n = e.agents();
        if n == 0 || n > MAX_AGENTS {
            fail(format!("agents() = {n}, not in 1..={MAX_AGENTS}"));
        }
        let len = e.observation_len();
        if len == 0 || len > MAX_OBSERVATION {
            fail(format!(
                "observation_len() = {len}, not in 1..={MAX_OBSERVATION}"
            ));
        }
        let mut names: Vec<&str> = (0..n).map(|i| e.agent_name(i)).collect();
        if let Some(i) = names.iter().position(|s| s.is_empty()) {
            fail(format!("agent {i} has an empty name"));
        }
        for past in [n, n + 1, MAX_AGENTS, usize::MAX] {
            if !e.agent_name(past).is_empty() {
                fail(format!(
                    "agent_name({past}) past the end is {:?}",
                    e.agent_name(past)
                ));
            }
            if !e.action_name(past, 0).is_empty() {
                fail(format!(
                    "action_name({past}, 0) past the last agent is {:?}",
                    e.action_name(past, 0)
                ));
            }
        }
        names.sort_unstable();
        let unique = names.len();
        names.dedup();
        if names.len() != unique {
            fail(format!("agent names are not unique: {names:?}"));
        }
        for a in 0..n {
            let count = e.action_count(a);
            if count == 0 {
                fail(format!("agent {a} has no actions"));
            }
            let mut actions: Vec<&str> = (0..count).map(|k| e.action_name(a, k)).collect();
            if let Some(k) = actions.iter().position(|s| s.is_empty()) {
                fail(format!("action {k} of agent {a} has an empty name"));
            }
            for past in [count, count + 1, u32::MAX] {
                if !e.action_name(a, past).is_empty() {
                    fail(format!(
                        "action_name({a}, {past}) past the end is {:?}",
                        e.action_name(a, past)
                    ));
                }
            }
            actions.sort_unstable();
            actions.dedup();
            if actions.len() != count as usize {
                fail(format!("action names of agent {a} are not unique"));
            }
        }
        if e.max_episode_steps() == 0 {
            fail("max_episode_steps() is 0".to_string());
        }
    }
    report("specs", &failures);
}
