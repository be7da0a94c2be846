//! `soccerlab pitch demo`: the seed paper's whole pipeline on the embedded defaults, small
//! enough for a fresh clone to run in a few minutes: demonstrations from
//! `../shared/data/grf-builtin`, the projection-method IRL, DDQN, DDQN_IRL (on the IRL's
//! weights) and DQAAS at the same step budget, then `pitch eval`'s tables.
//!
//! ```text
//! OUT/demos/      pitch demos' folder (demos.sldm, summary, figures)
//! OUT/irl/        pitch irl's run folder (iterations.csv, weights.json)
//! OUT/ddqn/, OUT/ddqn-irl/, OUT/dqaas/   pitch train's run folders
//! OUT/eval/       pitch eval's folder (report.md: Tables 3-7, figures)
//! OUT/report.md   the evaluation report with the runs' wall times
//! ```
//!
//! The IRL chain (IRL, then DDQN_IRL) and the two other methods run on two threads at once;
//! each run is single-threaded and deterministic, so the results do not depend on it.
//! `experiments/pitch/run.sh` is the same pipeline at the README's budget, with seeds.

use super::eval::EvalArgs;
use super::train::{irl_to_folder, train_to_folder};
use anyhow::{Context, Result, bail};
use soccerlab_std::fsutil;
use soccerlab_std::pitch::demos::DemoSet;
use soccerlab_std::pitch::irl::IrlConfig;
use soccerlab_std::pitch::train::{Algo, RunConfig};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

/// The demo's budget.
#[derive(Clone, Copy, Debug)]
pub struct Budget {
    /// Environment steps of each method's run.
    pub steps: u64,
    /// DDQN steps of each IRL iteration.
    pub irl_steps: u64,
    /// Values of w per attacker (the IRL's cap).
    pub irl_iterations: u32,
    /// Seed of every run.
    pub seed: u64,
}

impl Budget {
    /// The embedded defaults: about three minutes on two idle cores.
    pub const DEFAULT: Budget = Budget {
        steps: 12_000,
        irl_steps: 6_000,
        irl_iterations: 2,
        seed: 1,
    };
}

/// Runs the demo into `out`; returns the report.
pub fn run(out: &Path, b: Budget, force: bool) -> Result<String> {
    if b.steps == 0 || b.irl_steps == 0 || b.irl_iterations == 0 {
        bail!("--steps, --irl-steps and --irl-iterations must be at least 1");
    }
    // Everything is written into a staging folder beside --out and renamed into place when
    // complete (the demo cannot resume): a failure or a kill leaves the previous output.
    let mut outputs = fsutil::Outputs::new(force);
    let staged = outputs.staged_dir("--out", out)?;
    let (shown, out) = (out, staged.path().to_path_buf());
    let out = out.as_path();
    let t0 = Instant::now();
    let demos_dir = out.join("demos");
    let demos = super::DemosArgs {
        input: super::Input::Folder(super::default_data_dir()),
        out: demos_dir.clone(),
        mapping: soccerlab_std::pitch::prep::Mapping::Grf,
        idle_speed_mps: soccerlab_std::pitch::prep::IDLE_SPEED_MPS,
        relaxed: false,
        no_index: false,
        trajectories: 3,
        prior: soccerlab_std::pitch::shotgrid::PRIOR_SHOTS,
        jobs: 2,
        force: true,
    };
    super::run_demos(&demos).context("building the demonstrations")?;
    let demos_file = demos_dir.join("demos.sldm");
    let set = super::train::load_demos(&demos_file)?;
    let fresh = || {
        let mut o = fsutil::Outputs::new(true);
        o.input(&demos_file);
        o
    };
    let timed = |f: &dyn Fn() -> Result<()>| -> Result<f64> {
        let t = Instant::now();
        f()?;
        Ok(t.elapsed().as_secs_f64())
    };
    let irl_chain = || -> Result<(f64, f64)> {
        let mut cfg = IrlConfig::paper(b.irl_steps, b.seed);
        cfg.iterations = b.irl_iterations;
        let irl_dir = out.join("irl");
        let irl_secs =
            timed(&|| irl_to_folder(&cfg, &set, &irl_dir, false, fresh(), false).map(drop))?;
        let w = soccerlab_std::pitch::irl::IrlState::load(&irl_dir.join("state.slrun"))?
            .weights_file()?;
        let mut run = RunConfig::paper(Algo::DdqnIrl, b.steps, b.seed);
        run.weights = Some(w.weights);
        let secs = timed(&|| method(&run, &set, &out.join("ddqn-irl"), fresh()))?;
        Ok((irl_secs, secs))
    };
    let others = || -> Result<(f64, f64)> {
        let ddqn = RunConfig::paper(Algo::Ddqn, b.steps, b.seed);
        let d = timed(&|| method(&ddqn, &set, &out.join("ddqn"), fresh()))?;
        // The paper's λ2 = 1 on the summed squares flattens the network (README): the mean.
        let mut dqaas = RunConfig::paper(Algo::Dqaas, b.steps, b.seed);
        dqaas.l2_mean = true;
        let q = timed(&|| method(&dqaas, &set, &out.join("dqaas"), fresh()))?;
        Ok((d, q))
    };
    eprintln!(
        "pitch demo: IRL ({} x {} steps) then DDQN_IRL, beside DDQN then DQAAS ({} steps each), on two threads",
        b.irl_iterations, b.irl_steps, b.steps
    );
    let (chain, rest) = std::thread::scope(|s| {
        let a = s.spawn(irl_chain);
        let r = others();
        (a.join().expect("the IRL thread panicked"), r)
    });
    let ((irl_s, ddqn_irl_s), (ddqn_s, dqaas_s)) = (chain?, rest?);
    let eval_args = EvalArgs {
        demos: demos_file.clone(),
        agents: vec![
            ("DQAAS".into(), out.join("dqaas").display().to_string()),
            ("DDQN".into(), out.join("ddqn").display().to_string()),
            (
                "DDQN_IRL".into(),
                out.join("ddqn-irl").display().to_string(),
            ),
        ],
        irl: vec![out.join("irl")],
        out: out.join("eval"),
        repeats: 4,
        seed: 1,
        smoothing: 0.5,
        trajectories: 3,
        baselines: true,
        jobs: 2,
        force: true,
    };
    let report = super::eval::run(&eval_args)?;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# soccerlab pitch demo\n\nThe seed paper's pipeline on the embedded defaults ({} environment steps per method, IRL {} x {} steps, seed {}), {:.0} s in all: IRL {irl_s:.0} s, DDQN_IRL {ddqn_irl_s:.0} s, DDQN {ddqn_s:.0} s, DQAAS {dqaas_s:.0} s (mean square L2). One seed and a small budget: the tables show the pipeline, not the paper's findings (`experiments/pitch/run.sh` and the README for those).\n",
        b.steps,
        b.irl_iterations,
        b.irl_steps,
        b.seed,
        t0.elapsed().as_secs_f64()
    );
    s.push_str(report.trim_start_matches("# Pitch evaluation against the demonstrations\n"));
    // The reports name the runs by the paths they were read from, inside the staging folder;
    // they are shown under the folder they are renamed to.
    let (from, to) = (out.display().to_string(), shown.display().to_string());
    let s = s.replace(&from, &to);
    fsutil::write_text(&out.join("report.md"), &s)?;
    for f in ["eval/report.md", "eval/eval.json"] {
        let p = out.join(f);
        let text =
            std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
        fsutil::write_text(&p, &text.replace(&from, &to))?;
    }
    staged.commit()?;
    Ok(s)
}

fn method(cfg: &RunConfig, set: &DemoSet, dir: &Path, outputs: fsutil::Outputs) -> Result<()> {
    train_to_folder(cfg, Some(set), dir, false, outputs, false)
        .map(drop)
        .with_context(|| format!("training {}", dir.display()))
}
