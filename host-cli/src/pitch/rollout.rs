//! `soccerlab pitch rollout`: episodes of the 4-vs-8 environment started from the
//! demonstrations' reception frames (the seed paper's initial states), played by a simple
//! policy, with the outcomes tallied.
//!
//! How each episode ended is the environment's own classification
//! ([`soccerlab_core::pitch::env::End`]: the outcome, and for a lost ball the save, block,
//! tackle or interception).
//!
//! `replay` plays each sequence's inferred demonstration actions step by step (idle once they
//! run out); comparing its goal rate with the demonstrations' own (388 of 1,192 on
//! grf-builtin) shows how far the environment's physics and defence are from the engine that
//! produced the data. `random` plays uniformly random actions.

use super::demos::DemoSet;
use anyhow::{Result, anyhow, bail};
use soccerlab_core::Env as _;
use soccerlab_core::pitch::env::{End, Loss};
use soccerlab_core::pitch::{ATTACKERS, Positions, env};
use soccerlab_core::rng::Rng;
use std::collections::BTreeMap;

/// The policy of a rollout (command-line values: the variant names in lower case, as for
/// every enum below).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Policy {
    /// The demonstration's own inferred actions.
    Replay,
    /// Uniformly random actions.
    Random,
    /// The scripted attack of `pitch::heuristic`.
    Heuristic,
}

/// Where an episode starts in its demonstration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Start {
    /// At the reception of the assist pass (the seed paper's initial state), replaying
    /// the whole sequence.
    Reception,
    /// One step before the shot, replaying the last two steps (the shooter's run-up
    /// direction, then the shot): isolates the shot, keeper and block model from the
    /// approach play, to compare with GRF's own outcomes of the same shots.
    Shot,
}

/// Which sequences to start from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Split {
    /// The training split.
    Train,
    /// The test split.
    Test,
    /// Every sequence.
    All,
}

/// Outcome counts and lengths of a rollout.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tally {
    /// Episodes per outcome name.
    pub outcomes: BTreeMap<&'static str, u32>,
    /// Episodes.
    pub episodes: u32,
    /// Steps over all episodes.
    pub steps: u64,
    /// GRF's own outcome of the same sequences' shots (from the shot subtype).
    pub demo_outcomes: BTreeMap<&'static str, u32>,
    /// Sum over episodes of the probability that the calibrated tackle hazard takes the
    /// ball on the demonstration's own path before its shot (see [`path_tackle_risk`]).
    pub demo_tackle_risk: f64,
    /// Distance (m) from the carrier to the nearest defender, per step with a carrier: in
    /// the environment and on the demonstrations' own paths (the same steps of the same
    /// sequences, before the shot).
    pub pressure_env_m: Vec<f32>,
    pub pressure_demo_m: Vec<f32>,
    /// Goals among the demonstrations the episodes started from.
    pub demo_goals: u32,
    /// How the episodes that ended in `lost` lost the ball, by [`Loss::name`]: `tackle`
    /// (taken from the carrier), `save` (a shot held by the keeper), `block` (a shot
    /// controlled by an outfield defender), `interception of a pass` / `of a shot` (a loose
    /// ball after the episode's last kick, a pass or a deflected shot, controlled by a
    /// defender), `interception` (the same with no kick in the episode).
    pub lost_by: BTreeMap<&'static str, u32>,
    /// Episodes per end of [`versus_grf`] (`goal`, `save`, `block`, `out`, `other`).
    pub ends: BTreeMap<&'static str, u32>,
    /// Episodes in which a shot was taken.
    pub shots: u32,
    /// Episodes that ended (any outcome) before the demonstration's own shot step.
    pub ended_before_demo_shot: u32,
    /// Sum over episodes and over the first [`DRIFT_STEPS`] steps of the mean distance (m)
    /// between the environment's attackers / defenders and the demonstration's, and the
    /// number of (episode, step) pairs summed.
    pub drift_att_m: f64,
    pub drift_def_m: f64,
    pub drift_n: u64,
}

/// The ends compared with GRF's shot subtypes, in report order.
pub const VERSUS_GRF: [&str; 5] = ["goal", "save", "block", "out", "other"];

/// The [`VERSUS_GRF`] name of an episode's end: a goal, a save, a block, the ball out of
/// play, anything else.
pub fn versus_grf(end: End) -> &'static str {
    match end {
        End::Goal | End::Out | End::Lost(Loss::Save | Loss::Block) => end.name(),
        _ => "other",
    }
}

/// The [`VERSUS_GRF`] name that corresponds to a GRF shot subtype.
fn grf_outcome(subtype: &str) -> &'static str {
    match subtype {
        "ON TARGET-GOAL" => "goal",
        "ON TARGET-SAVED" => "save",
        "BLOCKED" => "block",
        s if s.starts_with("OFF TARGET") => "out",
        _ => "other",
    }
}

/// The probability that the environment's tackle hazard ([`env::tackle_hazard`]) takes the
/// ball from the carrier on the demonstration's own positions, from step `first` to the
/// step before the shot: 1 − Π(1 − h(nearest defender)) over the steps where an attacker
/// is within 1.5 m of the ball (the carrier). The demonstrations never lose the ball (they
/// are selected for reaching a shot), so this is how much of a replay's tackle losses the
/// selection alone explains.
pub fn path_tackle_risk(d: &super::prep::Demo, first: usize) -> f64 {
    use soccerlab_core::math::Fx;
    let end = d.steps.len().saturating_sub(1);
    let survive: f64 = d.steps[..end]
        .iter()
        .skip(first)
        .filter_map(|st| pressure(&st.pos))
        .map(|m| 1.0 - env::tackle_hazard(Fx::from_num(m * m)) as f64)
        .product();
    1.0 - survive
}

/// The distance in metres between two points in GRF units.
fn metres(a: [f32; 2], b: [f32; 2]) -> f32 {
    let dx = (a[0] - b[0]) * soccerlab_core::pitch::X_SCALE;
    let dy = (a[1] - b[1]) * soccerlab_core::pitch::Y_SCALE;
    soccerlab_core::math::sqrt(dx * dx + dy * dy)
}

/// The distance from the carrier (the attacker nearest the ball, if within 1.5 m of it) to
/// his nearest defender, m; `None` without a carrier.
fn pressure(p: &Positions) -> Option<f32> {
    let (d, carrier) = p
        .attackers
        .iter()
        .map(|a| (metres(*a, p.ball), *a))
        .min_by(|x, y| x.0.total_cmp(&y.0))?;
    (d <= 1.5).then(|| {
        p.defenders
            .iter()
            .map(|q| metres(*q, carrier))
            .fold(f32::INFINITY, f32::min)
    })
}

/// Steps over which the drift from the demonstration is averaged.
pub const DRIFT_STEPS: usize = 10;

/// Mean distance in metres between two sets of points in GRF units.
fn mean_dist_m(a: &[[f32; 2]], b: &[[f32; 2]]) -> f64 {
    let sum: f64 = a.iter().zip(b).map(|(p, q)| metres(*p, *q) as f64).sum();
    sum / a.len() as f64
}

/// Plays one episode from each selected sequence (the shooter, attacker 1, has the ball)
/// under the environment configuration `cfg`.
pub fn run(
    set: &DemoSet,
    split: Split,
    start: Start,
    policy: Policy,
    seed: u64,
    cfg: env::Config,
) -> Result<Tally> {
    let chosen: Vec<_> = set
        .sequences
        .iter()
        .filter(|d| match split {
            Split::Train => !d.test,
            Split::Test => d.test,
            Split::All => true,
        })
        .collect();
    if chosen.is_empty() {
        bail!("the demonstration set has no sequences in that split");
    }
    let mut e = env::Env::new(cfg).map_err(|e| anyhow!("{e}"))?;
    let mut t = Tally::default();
    let mut rewards = [0f32; ATTACKERS];
    for (k, d) in chosen.iter().enumerate() {
        let ep_seed = Rng::derive_seed(seed, k as u64);
        // The first replayed step, its positions and holder (the shooter's run-up step
        // for shot starts: the attacker nearest the ball).
        let (first, at, holder) = match start {
            Start::Reception => (0, d.start, Some(1)),
            Start::Shot => {
                let first = d.steps.len().saturating_sub(2);
                (first, d.steps[first].pos, None)
            }
        };
        let at: Positions = at;
        e.reset_to(ep_seed, &at, holder)
            .map_err(|err| anyhow!("sequence {} of {}: {err}", k, d.game))?;
        *t.demo_outcomes
            .entry(grf_outcome(&d.shot_subtype))
            .or_default() += 1;
        t.demo_tackle_risk += path_tackle_risk(d, first);
        let mut rng = soccerlab_core::policy::stream(ep_seed, 0);
        let mut step = first;
        let mut shot = false;
        loop {
            let mut actions = [0u32; ATTACKERS];
            match policy {
                Policy::Replay => {
                    for (i, a) in actions.iter_mut().enumerate() {
                        *a = d.steps.get(step).map_or(0, |s| s.actions[i] as u32);
                    }
                }
                Policy::Random => {
                    for (i, a) in actions.iter_mut().enumerate() {
                        *a = rng.below(e.action_count(i));
                    }
                }
                Policy::Heuristic => actions = soccerlab_core::pitch::heuristic::actions(&e),
            }
            let s = e
                .step(&actions, &mut rewards)
                .map_err(|err| anyhow!("{err}"))?;
            let ev = *e.events();
            if step + 1 < d.steps.len()
                && let soccerlab_core::pitch::Owner::Attacker(_) = e.owner()
                && let Some(pe) = pressure(&e.positions())
                && let Some(pd) = pressure(&d.steps[step + 1].pos)
            {
                t.pressure_env_m.push(pe);
                t.pressure_demo_m.push(pd);
            }
            shot |= ev.shot.is_some();
            step += 1;
            if step - first < DRIFT_STEPS && step < d.steps.len() {
                let now = e.positions();
                let demo = &d.steps[step].pos;
                t.drift_att_m += mean_dist_m(&now.attackers, &demo.attackers);
                t.drift_def_m += mean_dist_m(&now.defenders, &demo.defenders);
                t.drift_n += 1;
            }
            if s.done() {
                let end = e
                    .end()
                    .ok_or_else(|| anyhow!("sequence {k} of {}: over without an end", d.game))?;
                *t.outcomes.entry(end.outcome().name()).or_default() += 1;
                if let End::Lost(loss) = end {
                    *t.lost_by.entry(loss.name()).or_default() += 1;
                }
                *t.ends.entry(versus_grf(end)).or_default() += 1;
                if step < d.steps.len() {
                    t.ended_before_demo_shot += 1;
                }
                break;
            }
        }
        t.shots += shot as u32;
        t.episodes += 1;
        t.steps += (step - first) as u64;
        t.demo_goals += d.goal as u32;
    }
    Ok(t)
}

/// The tally as text.
pub fn report(t: &Tally, policy: Policy) -> String {
    let mut s = format!(
        "{} episodes from demonstration starts ({} of those demonstrations scored), policy {:?}, mean length {:.1} steps\n",
        t.episodes,
        t.demo_goals,
        policy,
        t.steps as f64 / t.episodes.max(1) as f64
    );
    let pct = |n: u32| 100.0 * n as f64 / t.episodes.max(1) as f64;
    for (name, &n) in &t.outcomes {
        s.push_str(&format!("  {name:<10} {n:>6} ({:.1} %)\n", pct(n)));
        if name == &"lost" {
            for (how, &m) in &t.lost_by {
                s.push_str(&format!("    by {how:<24} {m:>6} ({:.1} %)\n", pct(m)));
            }
        }
    }
    s.push_str(&format!(
        "  a shot taken in {} episodes ({:.1} %); {} ({:.1} %) ended before the demonstration's shot step\n",
        t.shots,
        pct(t.shots),
        t.ended_before_demo_shot,
        pct(t.ended_before_demo_shot)
    ));
    s.push_str(&format!(
        "  the tackle hazard on the demonstrations' own paths would take the ball before the shot in {:.1} % of them (they never lose it: they are selected for reaching a shot)\n",
        100.0 * t.demo_tackle_risk / t.episodes.max(1) as f64
    ));
    if !t.pressure_env_m.is_empty() {
        let q = |v: &[f32]| -> [f32; 3] {
            let mut v = v.to_vec();
            v.sort_by(f32::total_cmp);
            [0.1, 0.5, 0.9].map(|f| v[((v.len() - 1) as f32 * f) as usize])
        };
        let (a, b) = (q(&t.pressure_env_m), q(&t.pressure_demo_m));
        s.push_str(&format!(
            "  nearest defender to the carrier, p10/p50/p90 m: this env {:.2} / {:.2} / {:.2}, demonstrations (same steps) {:.2} / {:.2} / {:.2} ({} steps)\n",
            a[0], a[1], a[2], b[0], b[1], b[2], t.pressure_env_m.len()
        ));
    }
    // Side by side with GRF's outcomes of the same shots.
    let count = |m: &BTreeMap<&str, u32>, name: &str| m.get(name).copied().unwrap_or(0);
    let ends: Vec<String> = VERSUS_GRF
        .iter()
        .map(|name| {
            let (ours, grf) = (count(&t.ends, name), count(&t.demo_outcomes, name));
            format!("{name} {:.1} / {:.1} %", pct(ours), pct(grf))
        })
        .collect();
    s.push_str(&format!(
        "  ends, this env / GRF on the same sequences: {}\n",
        ends.join(", ")
    ));
    if t.drift_n > 0 {
        s.push_str(&format!(
            "  drift from the demonstration over its first {DRIFT_STEPS} steps: attackers {:.2} m, defenders {:.2} m (mean distance to the demonstrated positions)\n",
            t.drift_att_m / t.drift_n as f64,
            t.drift_def_m / t.drift_n as f64
        ));
    }
    s
}
