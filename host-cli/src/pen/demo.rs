//! `soccerlab pen demo`: train a Pen Football agent from scratch on the embedded defaults,
//! then show it against the baseline bot: matches from varied kick-offs on both sides,
//! greedy and sampling, and a GIF of a game on each side.
//!
//! ```text
//! OUT/run/            the training run (pen train's folder: best.slpol, metrics, plots, report)
//! OUT/red.gif         the trained agent (red) against atul (blue)
//! OUT/blue.gif        atul (red) against the trained agent (blue)
//! OUT/report.md       the training summary and the match table
//! ```

use anyhow::{Result, bail};
use soccerlab_std::fsutil;
use soccerlab_std::pen::agents::Spec;
use soccerlab_std::pen::play::{self, MatchSpec};
use soccerlab_std::pen::train::{LeagueKind, RunConfig};
use soccerlab_std::pen::trajectory::Mode;
use std::fmt::Write as _;
use std::path::Path;

/// The demo's training configuration: the tuned recipe ([`RunConfig::tuned`]) against atul
/// on both sides.
pub fn config(steps: u64) -> RunConfig {
    RunConfig {
        steps,
        league: LeagueKind::None,
        eval_every: 20,
        eval_games: 32,
        ..RunConfig::tuned()
    }
}

/// Games per side and mode in the demo's final matches.
pub const MATCH_GAMES: u64 = 100;

/// Runs the demo into `out`; returns the report.
pub fn run(out: &Path, steps: u64, threads: usize, force: bool, progress: bool) -> Result<String> {
    if steps == 0 {
        bail!("--steps must be at least 1");
    }
    // Written beside `out` and renamed into place when complete (the demo cannot resume).
    let staged = fsutil::Outputs::new(force).staged_dir("--out", out)?;
    let shown = out;
    let out = staged.path();
    let cfg = config(steps);
    let run_dir = out.join("run");
    let folder = super::train::Folder::new(&run_dir, 0);
    let t0 = std::time::Instant::now();
    let state = super::train::train_to_folder(
        &cfg,
        &folder,
        false,
        &mut fsutil::Outputs::new(true),
        threads,
        progress,
    )?;
    let wall = t0.elapsed();
    let best = run_dir.join("best.slpol");
    let best = if best.exists() {
        best
    } else {
        run_dir.join("policy.slpol")
    };
    let mut report = format!(
        "# Pen Football demo\n\nPPO from scratch against atul (both sides), {} steps in {:.0} s on {threads} thread(s); the agent below is `{}` (the best evaluation during training).\n\n",
        state.steps,
        wall.as_secs_f64(),
        shown
            .join("run")
            .join(best.file_name().unwrap_or_default())
            .display()
    );
    let _ = writeln!(
        report,
        "{MATCH_GAMES} games per row against atul, kick-offs jittered (`pen match --jitter 1`), default preset, first goal wins, cut at 1,800 ticks:\n\n| agent | as | won | lost | drawn |\n|---|---|---|---|---|"
    );
    for (mode, name) in [(false, "greedy"), (true, "sampling")] {
        let me = Spec::Net {
            path: best.clone(),
            sample: mode,
        };
        for red in [true, false] {
            let (r, b) = if red {
                (me.clone(), Spec::Atul)
            } else {
                (Spec::Atul, me.clone())
            };
            let m = MatchSpec {
                preset: soccerlab_core::pen::Preset::Default,
                red: r,
                blue: b,
                games: MATCH_GAMES,
                seed: 7,
                max_ticks: 1800,
                cap: None,
                jitter: 1.0,
            };
            let t = play::play_match(&m, |_| {})?;
            let (won, lost) = if red {
                (t.red, t.blue)
            } else {
                (t.blue, t.red)
            };
            let side = if red { "red" } else { "blue" };
            let _ = writeln!(report, "| {name} | {side} | {won} | {lost} | {} |", t.draws);
        }
    }
    let me = Spec::Net {
        path: best.clone(),
        sample: false,
    };
    for (red, file) in [(true, "red.gif"), (false, "blue.gif")] {
        let (r, b) = if red {
            (me.clone(), Spec::Atul)
        } else {
            (Spec::Atul, me.clone())
        };
        let mut t = play::record(
            soccerlab_core::pen::Preset::Default,
            3,
            &r,
            &b,
            Mode::FirstGoal,
            1800,
        )?;
        // The label names the policy where it will be, not in the staging folder.
        let label = if red { &mut t.red } else { &mut t.blue };
        *label = shown_label(shown, &best);
        super::render_trajectory(&t, "the demo game", 1, Some(&out.join(file)), None)?;
    }
    let _ = writeln!(
        report,
        "\nGames to watch: `red.gif` (the agent on red) and `blue.gif` (on blue). The training run's own report: `run/report.md`."
    );
    fsutil::write_text(&out.join("report.md"), &report)?;
    staged.commit()?;
    Ok(report)
}

/// `net:OUT/run/FILE`, the trained agent as the finished demo folder holds it, for a GIF's
/// label (at most a recording's 64 bytes: a long path keeps its end).
fn shown_label(out: &Path, best: &Path) -> String {
    let n = Spec::Net {
        path: out.join("run").join(best.file_name().unwrap_or_default()),
        sample: false,
    }
    .name();
    let max = soccerlab_std::pen::trajectory::MAX_NAME;
    if n.len() <= max {
        return n;
    }
    let mut cut = n.len() - (max - 3);
    while !n.is_char_boundary(cut) {
        cut += 1;
    }
    format!("...{}", &n[cut..])
}
