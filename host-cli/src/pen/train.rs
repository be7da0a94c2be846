//! `soccerlab pen train`: one training run, written to a run folder.
//!
//! ```text
//! RUN/config.json        the resolved configuration
//! RUN/state.slrun        the whole run state (checkpoint kind PNR3), written atomically
//! RUN/policy.slpol       the latest policy alone (kind PENP): an agent for `pen match`
//! RUN/best.slpol         the policy of the best evaluation so far (the higher of its two
//!                        sides' lower greedy win rate; sampling breaks ties), saved when
//!                        it happens
//! RUN/policies/          a policy every `save_every` steps (step-000000409600.slpol), for `pen elo`
//! RUN/metrics.csv        one row per update
//! RUN/evals.csv          evaluations against the baseline bot
//! RUN/*.png              win rates against the baseline bot, returns, losses
//! RUN/report.md          a short report
//! ```
//!
//! The run (format and driver) is [`soccerlab_std::pen::train`]; `--resume` continues from
//! `state.slrun` and gives bit-for-bit the same result as an uninterrupted run.

use crate::plot::{Chart, Series};
use anyhow::{Context, Result, bail};
use soccerlab_std::pen::policy::PolicyFile;
use soccerlab_std::pen::train::{self, KIND, Observer, RunConfig, RunState};
use soccerlab_std::{checkpoint, fsutil};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where a run writes.
pub struct Folder {
    dir: PathBuf,
    /// Steps between saved policies (0: none).
    pub save_every: u64,
}

impl Folder {
    /// The run folder `dir`.
    pub fn new(dir: &Path, save_every: u64) -> Folder {
        Folder {
            dir: dir.to_path_buf(),
            save_every,
        }
    }

    fn state_path(&self) -> PathBuf {
        self.dir.join("state.slrun")
    }
}

struct FolderObserver<'a> {
    folder: &'a Folder,
    bar: Option<indicatif::ProgressBar>,
    t0: Instant,
    steps0: u64,
}

/// An evaluation's rank for `best.slpol`: the lower greedy win rate of the two sides, then
/// the lower sampling one.
fn rank(e: &train::Eval) -> (u32, u32) {
    (e.greedy[0].min(e.greedy[1]), e.sampled[0].min(e.sampled[1]))
}

impl Observer for FolderObserver<'_> {
    fn update(&mut self, s: &RunState) {
        // A new best evaluation of this update's parameters: saved at once (atomically), so
        // a resumed run's best is the file on disk and the evaluations before it.
        if let Some((last, before)) = s.evals.split_last()
            && last.update == s.updates
            && before.iter().all(|e| rank(e) < rank(last))
        {
            let _ = PolicyFile::of_run(s).save(&self.folder.dir.join("best.slpol"));
        }
        if let Some(b) = &self.bar {
            b.set_position(s.steps.min(s.config.steps));
            let rate = (s.steps - self.steps0) as f64 / self.t0.elapsed().as_secs_f64().max(1e-9);
            let eval = s.evals.last().map_or(String::from("-"), |e| {
                let g = e.greedy_rate();
                format!("{:.0}%/{:.0}%", 100.0 * g[0], 100.0 * g[1])
            });
            b.set_message(format!(
                "{:.0} steps/s, vs {} greedy red/blue {eval}",
                rate, s.config.opponent
            ));
        }
        let f = self.folder;
        let before = s.steps - s.config.samples();
        if let (Some(now), Some(then)) = (
            s.steps.checked_div(f.save_every),
            before.checked_div(f.save_every),
        ) && now > then
        {
            let p = f
                .dir
                .join("policies")
                .join(format!("step-{:012}.slpol", s.steps));
            // A failed policy save is reported by the next checkpoint's write.
            let _ = PolicyFile::of_run(s).save(&p);
        }
    }

    fn checkpoint(&mut self, s: &RunState) -> Result<()> {
        let f = self.folder;
        checkpoint::save(&f.state_path(), KIND, s)?;
        PolicyFile::of_run(s).save(&f.dir.join("policy.slpol"))?;
        train::write_tables(&f.dir, s)
    }
}

/// Trains into `dir` (fresh, or `resume` from its state), on `threads` threads.
pub fn train_to_folder(
    config: &RunConfig,
    folder: &Folder,
    resume: bool,
    outputs: &mut fsutil::Outputs,
    threads: usize,
    progress: bool,
) -> Result<RunState> {
    fsutil::refuse_resume_with_force(resume, outputs.force())?;
    let dir = &folder.dir;
    let mut state = if resume {
        let ckpt = folder.state_path();
        let s: RunState = checkpoint::load(&ckpt, KIND)?;
        s.validate()
            .with_context(|| format!("{} cannot be resumed", ckpt.display()))?;
        if s.done() {
            bail!(
                "{} is already complete ({} steps); nothing to resume",
                dir.display(),
                s.steps
            );
        }
        s
    } else {
        config.resolve()?;
        RunState::new(config)?
    };
    let mut run_dir = outputs.run_dir("--out", dir, Some(resume))?;
    std::fs::create_dir_all(dir.join("policies"))
        .with_context(|| format!("creating {}", dir.join("policies").display()))?;
    let json = serde_json::to_string_pretty(&state.config)?;
    fsutil::write_text(&dir.join("config.json"), &(json + "\n"))?;
    if !resume {
        // A checkpoint at update 0, so that a run killed before its first checkpoint is
        // resumable rather than a folder that refuses both a rerun and --resume.
        checkpoint::save(&folder.state_path(), KIND, &state)?;
    }
    run_dir.keep();
    let bar = progress.then(|| {
        let b = crate::progress::bar(state.config.steps, "pen train", "steps");
        b.set_position(state.steps);
        b
    });
    let mut obs = FolderObserver {
        folder,
        bar,
        t0: Instant::now(),
        steps0: state.steps,
    };
    let steps0 = state.steps;
    let wall = train::drive(&mut state, threads, None, &mut obs)?;
    if let Some(b) = &obs.bar {
        b.finish_and_clear();
    }
    write_outputs(dir, &state, wall, state.steps - steps0)?;
    Ok(state)
}

/// Tables, plots and the report of a finished (or stopped) run.
pub fn write_outputs(
    dir: &Path,
    s: &RunState,
    wall: std::time::Duration,
    steps_here: u64,
) -> Result<()> {
    train::write_tables(dir, s)?;
    let pts = |f: &dyn Fn(&train::Eval) -> f64| -> Vec<(f64, f64)> {
        s.evals.iter().map(|e| (e.steps as f64, f(e))).collect()
    };
    let chart = Chart {
        title: format!(
            "Win rate against {} (jittered kick-offs)",
            s.config.opponent
        ),
        x_label: "environment steps".into(),
        y_label: "games won".into(),
        series: vec![
            Series {
                label: "greedy, red".into(),
                points: pts(&|e| e.greedy_rate()[0] as f64),
            },
            Series {
                label: "greedy, blue".into(),
                points: pts(&|e| e.greedy_rate()[1] as f64),
            },
            Series {
                label: "sampling, red".into(),
                points: pts(&|e| e.sampled_rate()[0] as f64),
            },
            Series {
                label: "sampling, blue".into(),
                points: pts(&|e| e.sampled_rate()[1] as f64),
            },
        ],
        y_range: Some((0.0, 1.0)),
    };
    crate::plot::write_png(&chart, &dir.join("eval.png"))?;
    let rows = |f: &dyn Fn(&train::Row) -> f64| -> Vec<(f64, f64)> {
        s.rows
            .iter()
            .filter(|r| r.games > 0)
            .map(|r| (r.steps as f64, f(r)))
            .collect()
    };
    let score = |r: &train::Row| {
        let w = (r.wins[0] + r.wins[1]) as f64;
        let d = (r.draws[0] + r.draws[1]) as f64;
        (w + 0.5 * d) / r.games.max(1) as f64
    };
    crate::plot::write_png(
        &Chart {
            title: "Training games: score and length".into(),
            x_label: "environment steps".into(),
            y_label: "mean score (win 1, draw 0.5)".into(),
            series: vec![Series {
                label: "score".into(),
                points: rows(&score),
            }],
            y_range: Some((0.0, 1.0)),
        },
        &dir.join("training.png"),
    )?;
    crate::plot::write_png(
        &Chart {
            title: "PPO losses".into(),
            x_label: "environment steps".into(),
            y_label: "value".into(),
            series: vec![
                Series {
                    label: "entropy (sum over heads)".into(),
                    points: s
                        .rows
                        .iter()
                        .map(|r| (r.steps as f64, r.entropy as f64))
                        .collect(),
                },
                Series {
                    label: "approx KL x 100".into(),
                    points: s
                        .rows
                        .iter()
                        .map(|r| (r.steps as f64, 100.0 * r.approx_kl as f64))
                        .collect(),
                },
            ],
            y_range: None,
        },
        &dir.join("losses.png"),
    )?;
    fsutil::write_text(&dir.join("report.md"), &report(s, wall, steps_here))
}

/// The report.
pub fn report(s: &RunState, wall: std::time::Duration, steps_here: u64) -> String {
    let c = &s.config;
    let net = match c.policy {
        train::PolicyKind::Mlp => format!(
            "12-{}-7",
            c.hidden
                .iter()
                .map(|h| h.to_string())
                .collect::<Vec<_>>()
                .join("-")
        ),
        train::PolicyKind::Feudal => format!(
            "feudal (goal {}, hidden {}, window {}{})",
            c.feudal.goal,
            c.feudal.hidden,
            c.feudal.horizon,
            if c.feudal.window_mean {
                ", zero-filled mean"
            } else {
                ""
            }
        ),
    };
    let batch = match c.algo {
        train::Algo::Ppo => format!(
            "{} workers x {} copies x {} steps = {} samples per update",
            c.workers,
            c.copies,
            c.horizon,
            c.samples()
        ),
        train::Algo::Reinforce => format!(
            "one update per game, the {} environment copies playing in turn",
            c.workers * c.copies
        ),
    };
    let mut r = format!(
        "# Pen Football training run\n\n{} on the {} preset, {}, network {net}, league {} (opponent {}), learner on {} sides; {batch}; {} updates, {} steps, seed {}.\n\n",
        c.algo.name(),
        c.preset,
        if c.drills == "none" {
            format!("{} reward", c.reward)
        } else {
            format!("trained on drills: {} (their rewards)", c.drills)
        },
        c.league.name(),
        c.opponent,
        if c.drills == "none" {
            c.sides.as_str()
        } else {
            "the red (drills)"
        },
        s.updates,
        s.steps,
        c.seed
    );
    let secs = wall.as_secs_f64();
    if steps_here > 0 && secs > 0.0 {
        let _ = writeln!(
            r,
            "This process: {steps_here} steps in {secs:.1} s ({:.0} steps/s, rollouts and updates).\n",
            steps_here as f64 / secs
        );
    }
    if let Some(e) = s.evals.last() {
        let g = e.greedy_rate();
        let p = e.sampled_rate();
        let _ = writeln!(
            r,
            "Last evaluation ({} steps), {} games per side against {} from kick-offs jittered by {}, cut at {} ticks:\n\n| acting | as red | as blue |\n|---|---|---|\n| greedy | {:.1} % | {:.1} % |\n| sampling | {:.1} % | {:.1} % |\n",
            e.steps,
            e.per_side,
            c.opponent,
            c.eval_jitter,
            c.eval_cap,
            100.0 * g[0],
            100.0 * g[1],
            100.0 * p[0],
            100.0 * p[1]
        );
        if let Some(first) = s
            .evals
            .iter()
            .find(|e| e.greedy_rate()[0] >= 0.9 && e.greedy_rate()[1] >= 0.9)
        {
            let _ = writeln!(
                r,
                "Greedy play first won at least 90 % on both sides at {} steps (update {}).\n",
                first.steps, first.update
            );
        }
    }
    r
}
