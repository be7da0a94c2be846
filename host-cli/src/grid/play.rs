//! `soccerlab grid play`: two agents on one field, rendered in the terminal.

use super::agents::{Loaded, Spec};
use anyhow::{Result, anyhow};
use soccerlab_core::Env;
use soccerlab_core::grid::{self, Config, Homes, Side};
use soccerlab_core::policy::{self, Policy};

/// Match tallies.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Tally {
    /// Games won by the left agent.
    pub left: u32,
    /// Games won by the right agent.
    pub right: u32,
    /// Draws (step cap).
    pub draws: u32,
    /// Steps over all games.
    pub steps: u64,
}

/// Plays a match of `games` games (the conceding side kicks off the next one, the field's
/// random stream runs on); with `show`, renders every step and sleeps `delay_ms`. Each
/// team stands on `homes[team]` when given, else on the home cells its agent's GSS client
/// sends (else the rules'), and its agent draws from its own stream
/// (`policy::stream(seed, 0)` left, `(seed, 1)` right).
#[allow(clippy::too_many_arguments)]
pub fn play(
    cfg: Config,
    homes: [Option<Homes>; 2],
    left: &Spec,
    right: &Spec,
    games: u32,
    seed: u64,
    show: bool,
    delay_ms: u64,
) -> Result<Tally> {
    let l = Loaded::new(left, &cfg)?;
    let r = Loaded::new(right, &cfg)?;
    let (mut lp, mut rp) = (l.agent(), r.agent());
    let mut cfg = cfg;
    for (team, p) in [(0, &lp), (1, &rp)] {
        if let Some(h) = homes[team].or(p.homes()) {
            cfg.homes[team] = h;
        }
    }
    let mut game = grid::Env::new(cfg).map_err(|e| anyhow!("{e}"))?;
    game.reset(seed);
    lp.reset(policy::stream(seed, 0));
    rp.reset(policy::stream(seed, 1));
    let n = game.agents();
    let half = n / 2;
    let mut actions = vec![0u32; n];
    let mut rewards = vec![0f32; n];
    let mut t = Tally::default();
    let mut frame = String::new();
    for g in 0..games {
        game.next_game();
        loop {
            if show {
                frame.clear();
                game.render(&mut frame).ok();
                println!(
                    "\x1b[2J\x1b[H{frame}game {}/{games}  left {} {} - {} {} right",
                    g + 1,
                    left_name(left),
                    t.left,
                    t.right,
                    left_name(right)
                );
                std::thread::sleep(std::time::Duration::from_millis(delay_ms));
            }
            for (i, a) in actions.iter_mut().enumerate() {
                *a = if i < half {
                    lp.act(&game, i)
                } else {
                    rp.act(&game, i)
                };
            }
            let s = game
                .step(&actions, &mut rewards)
                .map_err(|e| anyhow!("{e}"))?;
            t.steps += 1;
            if s.done() {
                if s.truncated {
                    t.draws += 1;
                } else if game.kickoff() == Side::Right {
                    t.left += 1;
                } else {
                    t.right += 1;
                }
                break;
            }
        }
    }
    Ok(t)
}

fn left_name(s: &Spec) -> String {
    match s {
        Spec::Random => "random".into(),
        Spec::HandCoded => "hc".into(),
        Spec::Dp => "dp".into(),
        Spec::DpFile(p) => format!("dp:{}", p.display()),
        Spec::Q(p) => format!("q:{}", p.display()),
    }
}
