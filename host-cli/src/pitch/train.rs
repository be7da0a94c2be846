//! `soccerlab pitch train` and `soccerlab pitch irl`: run folders.
//!
//! ```text
//! RUN/config.json      the run configuration (pitch train) or the IRL configuration (pitch irl)
//! RUN/state.slrun      the whole state (kind PQRN, or PIRL for irl), written atomically at
//!                      every checkpoint: --resume continues it bit for bit
//! RUN/qnet.slq         the latest Q-network (kind PQNT): `qnet:RUN/qnet.slq` as a policy
//! RUN/metrics.csv      one row per 1,000 steps (train; irl: of the iteration in progress, iter-NN.csv after)
//! RUN/progress.json    steps, episodes, updates, wall time and steps/s of this process
//! RUN/training.png     goal rate and mean basic return of the training episodes
//! RUN/iterations.csv   (irl) every iteration's t, w and mu per attacker
//! RUN/weights.json     (irl) w* per attacker: `pitch train --algo ddqn-irl --weights RUN/weights.json`
//! ```

use crate::plot::{Chart, Series};
use anyhow::{Context, Result, bail};
use serde::Serialize;
use soccerlab_std::fsutil;
use soccerlab_std::pitch::demos::DemoSet;
use soccerlab_std::pitch::irl::{self, IrlConfig, IrlObserver, IrlState};
use soccerlab_std::pitch::train::{self, Observer, RunConfig, RunState};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// `progress.json`.
#[derive(Serialize)]
struct ProgressFile {
    steps: u64,
    target_steps: u64,
    episodes: u64,
    updates: u64,
    wall_seconds: f64,
    steps_this_process: u64,
    steps_per_second: f64,
    iteration: Option<u32>,
}

struct Folder {
    dir: PathBuf,
    bar: Option<indicatif::ProgressBar>,
    t0: Instant,
    steps0: u64,
    last_print: Instant,
}

impl Folder {
    fn new(dir: &Path, progress: bool, total: u64, steps0: u64, label: &str) -> Folder {
        let bar = progress.then(|| {
            let b = crate::progress::bar(total, label, "steps");
            b.set_position(steps0);
            b
        });
        Folder {
            dir: dir.to_path_buf(),
            bar,
            t0: Instant::now(),
            steps0,
            last_print: Instant::now(),
        }
    }

    fn rate(&self, steps: u64) -> f64 {
        steps.saturating_sub(self.steps0) as f64 / self.t0.elapsed().as_secs_f64().max(1e-9)
    }

    fn tick(&mut self, s: &RunState, what: &str) {
        let rate = self.rate(s.progress.steps);
        let goals = s
            .rows
            .last()
            .map_or(String::from("-"), |r| format!("{}/{}", r.goals, r.window));
        let msg = format!(
            "{rate:.0} steps/s, eps {:.3}, {} updates, goals (last 1k steps) {goals}",
            s.config.epsilon_end.max(
                soccerlab_core::learn::dqn::Linear {
                    start: s.config.epsilon_start,
                    end: s.config.epsilon_end,
                    steps: s.config.epsilon_steps
                }
                .at(s.progress.steps)
            ),
            s.progress.updates
        );
        match &self.bar {
            Some(b) => {
                b.set_position(s.progress.steps.min(s.config.steps));
                b.set_message(msg);
            }
            None if self.last_print.elapsed().as_secs() >= 10 => {
                self.last_print = Instant::now();
                eprintln!(
                    "{what}: step {}/{}: {msg}",
                    s.progress.steps, s.config.steps
                );
            }
            None => {}
        }
    }

    fn write_run(&self, s: &RunState, iteration: Option<u32>) -> Result<()> {
        s.save(&self.dir.join("state.slrun"))?;
        s.qnet().save(&self.dir.join("qnet.slq"))?;
        self.write_tables(s, iteration)
    }

    fn write_tables(&self, s: &RunState, iteration: Option<u32>) -> Result<()> {
        fsutil::write_text(&self.dir.join("metrics.csv"), &train::metrics_csv(&s.rows))?;
        let p = ProgressFile {
            steps: s.progress.steps,
            target_steps: s.config.steps,
            episodes: s.progress.episodes,
            updates: s.progress.updates,
            wall_seconds: self.t0.elapsed().as_secs_f64(),
            steps_this_process: s.progress.steps.saturating_sub(self.steps0),
            steps_per_second: self.rate(s.progress.steps),
            iteration,
        };
        fsutil::write_text(
            &self.dir.join("progress.json"),
            &(serde_json::to_string_pretty(&p)? + "\n"),
        )
    }
}

struct TrainObserver<'a>(&'a mut Folder);

impl Observer for TrainObserver<'_> {
    fn episode(&mut self, s: &RunState) {
        self.0.tick(s, "pitch train");
    }
    fn checkpoint(&mut self, s: &RunState) -> Result<()> {
        self.0.write_run(s, None)
    }
}

fn plot(dir: &Path, s: &RunState) -> Result<()> {
    let pts = |f: &dyn Fn(&train::Row) -> f64| -> Vec<(f64, f64)> {
        s.rows
            .iter()
            .filter(|r| r.window > 0)
            .map(|r| (r.steps as f64, f(r)))
            .collect()
    };
    crate::plot::write_png(
        &Chart {
            title: format!("pitch {}: training episodes", s.config.algo.name()),
            x_label: "environment steps".into(),
            y_label: "per episode".into(),
            series: vec![
                Series {
                    label: "goal rate".into(),
                    points: pts(&|r| r.goals as f64 / r.window as f64),
                },
                Series {
                    label: "mean basic return / 10".into(),
                    points: pts(&|r| r.basic_return as f64 / 10.0),
                },
            ],
            y_range: None,
        },
        &dir.join("training.png"),
    )?;
    Ok(())
}

/// Loads a demonstration set with a message naming the file.
pub fn load_demos(path: &Path) -> Result<DemoSet> {
    soccerlab_std::pitch::demos::load(path)
        .with_context(|| format!("reading the demonstrations {}", path.display()))
}

fn prepare(set: Option<&DemoSet>, config: &RunConfig) -> Result<train::Prepared> {
    match set {
        Some(s) => train::prepare(s, config),
        None => Ok(train::Prepared::default()),
    }
}

/// `pitch train`: trains into `dir` (fresh, or `resume`), returns the state and the wall
/// time of this process.
pub fn train_to_folder(
    config: &RunConfig,
    set: Option<&DemoSet>,
    dir: &Path,
    resume: bool,
    mut outputs: fsutil::Outputs,
    progress: bool,
) -> Result<(RunState, f64)> {
    let ckpt = dir.join("state.slrun");
    let (mut state, prepared) = if resume {
        let s =
            RunState::load(&ckpt).with_context(|| format!("cannot resume {}", dir.display()))?;
        if s.done() {
            bail!(
                "{} is already complete ({} steps); nothing to resume",
                dir.display(),
                s.progress.steps
            );
        }
        let p = prepare(set, &s.config)?;
        (s, p)
    } else {
        config.settings(0)?;
        config.reward_weights()?;
        let p = prepare(set, config)?;
        (RunState::new(config, &p)?, p)
    };
    let mut run_dir = outputs.run_dir("--out", dir, Some(resume))?;
    let json = serde_json::to_string_pretty(&state.config)?;
    fsutil::write_text(&dir.join("config.json"), &(json + "\n"))?;
    let mut folder = Folder::new(
        dir,
        progress,
        state.config.steps,
        state.progress.steps,
        "pitch train",
    );
    if !resume {
        // A checkpoint at step 0, so that a run killed before its first checkpoint resumes.
        folder.write_run(&state, None)?;
    }
    // Resumable from here on: a later failure leaves the folder.
    run_dir.keep();
    let result = train::drive(&mut state, &prepared, None, &mut TrainObserver(&mut folder));
    if let Some(b) = &folder.bar {
        b.finish_and_clear();
    }
    result?;
    folder.write_run(&state, None)?;
    plot(dir, &state)?;
    Ok((state, folder.t0.elapsed().as_secs_f64()))
}

struct IrlFolder {
    f: Folder,
}

impl IrlFolder {
    fn write(&self, s: &IrlState) -> Result<()> {
        s.save(&self.f.dir.join("state.slrun"))?;
        fsutil::write_text(&self.f.dir.join("iterations.csv"), &s.iterations_csv())?;
        if !s.iterations.is_empty() {
            // t per attacker against the iteration: the projection's distance to mu_E.
            let chart = crate::plot::Chart {
                title: "Projection IRL: t = |mu_E - mu_bar| per attacker".into(),
                x_label: "iteration".into(),
                y_label: "t".into(),
                series: soccerlab_std::pitch::features::SLOTS
                    .iter()
                    .enumerate()
                    .map(|(k, name)| crate::plot::Series {
                        label: name.to_string(),
                        points: s
                            .iterations
                            .iter()
                            .filter_map(|it| it.t.get(k).map(|t| (it.i as f64, *t as f64)))
                            .collect(),
                    })
                    .collect(),
                y_range: None,
            };
            crate::plot::write_png(&chart, &self.f.dir.join("irl.png"))?;
        }
        fsutil::write_text(
            &self.f.dir.join("weights.json"),
            &(serde_json::to_string_pretty(&s.weights_file()?)? + "\n"),
        )?;
        if let Some(run) = &s.run {
            run.qnet().save(&self.f.dir.join("qnet.slq"))?;
            self.f
                .write_tables(run, Some(s.iterations.len() as u32 + 1))?;
        }
        Ok(())
    }
}

impl IrlObserver for IrlFolder {
    fn episode(&mut self, irl: &IrlState, run: &RunState) {
        let what = format!("pitch irl, iteration {}", irl.iterations.len() + 1);
        self.f.tick(run, &what);
    }
    fn checkpoint(&mut self, s: &IrlState) -> Result<()> {
        self.write(s)
    }
    fn iteration(&mut self, s: &IrlState) {
        if let Some(it) = s.iterations.last() {
            let line = format!(
                "iteration {}: t = [{}], roll-out goals {}/{}",
                it.i,
                it.t.iter()
                    .map(|t| format!("{t:.4}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                it.goals,
                it.episodes
            );
            match &self.f.bar {
                Some(b) => b.println(line),
                None => eprintln!("{line}"),
            }
            let _ = fsutil::write_text(
                &self.f.dir.join(format!("iter-{:02}.csv", it.i)),
                &std::fs::read_to_string(self.f.dir.join("metrics.csv")).unwrap_or_default(),
            );
            // The next iteration's run starts from step 0.
            self.f.steps0 = 0;
            self.f.t0 = Instant::now();
            if let Some(b) = &self.f.bar {
                b.set_position(0);
            }
        }
    }
}

/// `pitch irl`: the projection loop into `dir`.
pub fn irl_to_folder(
    config: &IrlConfig,
    set: &DemoSet,
    dir: &Path,
    resume: bool,
    mut outputs: fsutil::Outputs,
    progress: bool,
) -> Result<IrlState> {
    let ckpt = dir.join("state.slrun");
    let mut state = if resume {
        let s =
            IrlState::load(&ckpt).with_context(|| format!("cannot resume {}", dir.display()))?;
        if s.done()? {
            bail!("{} is already complete; nothing to resume", dir.display());
        }
        s
    } else {
        config.train.settings(0)?;
        IrlState::new(config, set)?
    };
    let mut run_dir = outputs.run_dir("--out", dir, Some(resume))?;
    let json = serde_json::to_string_pretty(&state.config)?;
    fsutil::write_text(&dir.join("config.json"), &(json + "\n"))?;
    let steps0 = state.run.as_ref().map_or(0, |r| r.progress.steps);
    let mut folder = IrlFolder {
        f: Folder::new(dir, progress, state.config.train.steps, steps0, "pitch irl"),
    };
    if !resume {
        folder.write(&state)?;
    }
    // Resumable from here on: a later failure leaves the folder.
    run_dir.keep();
    let result = irl::drive(&mut state, set, None, &mut folder);
    if let Some(b) = &folder.f.bar {
        b.finish_and_clear();
    }
    result?;
    folder.write(&state)?;
    Ok(state)
}
