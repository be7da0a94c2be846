//! `soccerlab bench`: throughput of the core, measured (never asserted in tests).

use crate::grid::config::{OpponentKind, RunConfig};
use crate::grid::train;
use anyhow::{Result, anyhow};
use soccerlab_core::Env;
use soccerlab_core::grid::{Config, Game, Preset};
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

/// Environment steps per second on one core: uniformly random actions drawn ahead of time
/// (so the RNG of the actions is not timed), a reset after every finished game.
pub fn grid_env_steps(cfg: Config, min_time: Duration) -> Result<(f64, u64)> {
    let mut g = Game::new(cfg).map_err(|e| anyhow!("{e}"))?;
    g.reset(1);
    let n = g.agents();
    let count = g.action_count(0);
    let mut rng = Rng::from_seed(7);
    let script: Vec<u32> = (0..(1 << 16) * n).map(|_| rng.below(count)).collect();
    let mut rewards = vec![0f32; n];
    let mut steps = 0u64;
    let mut episode = 0u64;
    let t0 = Instant::now();
    loop {
        for chunk in script.chunks_exact(n) {
            let s = g
                .step(black_box(chunk), &mut rewards)
                .map_err(|e| anyhow!("{e}"))?;
            if s.done() {
                episode += 1;
                g.reset(episode);
            }
        }
        steps += (script.len() / n) as u64;
        if t0.elapsed() >= min_time {
            break;
        }
    }
    black_box(g.digest());
    Ok((steps as f64 / t0.elapsed().as_secs_f64(), steps))
}

/// Runs every benchmark and returns the figures.
pub fn run_all(min_time: Duration, games: u64) -> Result<Vec<Figure>> {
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
        let s = train::train_in_memory(&cfg, &mut train::Silent)?;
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
