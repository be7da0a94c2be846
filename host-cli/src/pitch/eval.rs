//! `soccerlab pitch eval`: the seed paper's evaluation (`reference/pitch-irl.md` §11–12) of
//! trained agents against the demonstrations' test split, with the paper's numbers beside
//! ours: Tables 3–4 (KL divergence of the position and action distributions), Table 5
//! (shooting distance), goals per episode, Tables 6–7 (the IRL weights), Figure 2
//! (trajectories from the same test starts) and Figure 3 (off-ball to on-ball distances).
//!
//! Agents are grouped by name: `--agent DDQN=runs/ddqn-s1 --agent DDQN=runs/ddqn-s2` is one
//! method with two seeds, reported as the mean ± sample standard deviation of the per-seed
//! values. Every agent plays the same episodes (the same environment seeds from the same
//! starts), so differences are the agents'. The counting rules, the grid, the smoothing and
//! the KL direction are `soccerlab_std::pitch::eval`'s and are printed with every table.

use crate::fsutil;
use crate::plot::{Chart, Series};
use anyhow::{Context, Result, bail};
use serde::Serialize;
use soccerlab_core::pitch::Action;
use soccerlab_std::pitch::demos::DemoSet;
use soccerlab_std::pitch::eval::{
    self, Agent, CELLS, Counts, Divergences, Episode, GROUPS, REL_BIN, REL_BINS,
};
use soccerlab_std::pitch::irl::WeightsFile;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Settings of `pitch eval`.
#[derive(Clone, Debug)]
pub struct EvalArgs {
    /// The demonstration set.
    pub demos: PathBuf,
    /// `(method, spec)` per agent, in order.
    pub agents: Vec<(String, String)>,
    /// `weights.json` files (or `pitch irl` run folders) for Tables 6–7.
    pub irl: Vec<PathBuf>,
    /// Output folder.
    pub out: PathBuf,
    /// Episodes per test start.
    pub repeats: u32,
    /// Seed of the episodes.
    pub seed: u64,
    /// Pseudo-counts per cell.
    pub smoothing: f64,
    /// Test starts drawn per method (Figure 2).
    pub trajectories: usize,
    /// Play the baselines (heuristic, random, replay) too.
    pub baselines: bool,
    /// Worker threads.
    pub jobs: usize,
    /// Replace an existing output.
    pub force: bool,
}

/// One of the paper's Tables 3–5 rows: method, position KL, action KL (all, on, off),
/// shooting distance.
type PaperRow = (&'static str, [f64; 3], [f64; 3], f64);

/// The paper's Tables 3–5.
const PAPER: [PaperRow; 3] = [
    (
        "DQAAS",
        [0.095, 0.273, 0.174],
        [9.950, 10.20, 10.800],
        0.289,
    ),
    ("DDQN", [0.158, 0.444, 0.167], [0.406, 5.10, 0.440], 0.255),
    (
        "DDQN_IRL",
        [0.060, 0.205, 0.081],
        [0.262, 2.64, 0.344],
        0.221,
    ),
];
/// The paper's real players' shooting distance (Table 5).
const PAPER_REAL_SHOT: f64 = 0.245;

/// Tables 6 and 7: (paper name, our feature name, the paper's weights for agents 0–3).
const TABLE6: [(&str, &str, [f64; 4]); 8] = [
    ("D_keeper", "d_keeper", [0.041, 0.061, 0.020, 0.039]),
    ("D_goal", "d_goal", [-0.010, -0.058, -0.022, -0.043]),
    ("P_0.1^def", "p_def_r0.1", [0.024, -0.019, 0.016, 0.007]),
    ("P_0.2^def", "p_def_r0.2", [0.022, -0.015, -0.002, -0.010]),
    ("P_0.3^def", "p_def_r0.3", [-0.008, -0.005, -0.000, -0.062]),
    ("P_0.4^def", "p_def_r0.4", [-0.009, -0.066, -0.007, -0.056]),
    (
        "P_goal_line^def",
        "p_def_goal_line",
        [-0.009, -0.066, -0.007, -0.056],
    ),
    ("P_goal^def", "p_def_goal", [-0.017, -0.023, -0.023, -0.002]),
];
const TABLE7: [(&str, &str, [f64; 4]); 6] = [
    ("D_1^off", "d_off1", [-0.004, -0.025, -0.007, -0.005]),
    ("D_2^off", "d_off2", [0.004, 0.015, 0.002, 0.002]),
    ("D_3^off", "d_off3", [0.019, 0.005, 0.002, 0.001]),
    ("D_ball", "d_ball", [-0.004, 0.011, -0.029, -0.013]),
    ("D_goal", "d_goal", [-0.010, -0.058, -0.022, -0.043]),
    ("P_ball^def", "p_def_ball", [0.007, 0.020, -0.022, 0.010]),
];

/// The paper's row of a method name (`ddqn-irl`, `DDQN_IRL`, … match), if any.
fn paper_row(method: &str) -> Option<&'static PaperRow> {
    let key = method.to_ascii_uppercase().replace('-', "_");
    PAPER.iter().find(|r| r.0 == key)
}

/// One method's result: its seeds' counts and divergences.
struct Method {
    name: String,
    specs: Vec<String>,
    counts: Vec<Counts>,
    divergences: Vec<Divergences>,
    episodes: Vec<Episode>,
}

impl Method {
    fn pooled(&self) -> Counts {
        let mut c = Counts::default();
        for s in &self.counts {
            c.add(s);
        }
        c
    }

    fn stat(&self, f: impl Fn(&Counts, &Divergences) -> Option<f64>) -> Option<(f64, f64, usize)> {
        let v: Vec<f64> = self
            .counts
            .iter()
            .zip(&self.divergences)
            .filter_map(|(c, d)| f(c, d))
            .collect();
        if v.is_empty() {
            return None;
        }
        let (m, sd) = eval::mean_sd(&v);
        Some((m, sd, v.len()))
    }
}

fn pm(s: Option<(f64, f64, usize)>, digits: usize) -> String {
    match s {
        None => "—".into(),
        Some((m, _, 1)) => format!("{m:.digits$}"),
        Some((m, sd, _)) => format!("{m:.digits$} ± {sd:.digits$}"),
    }
}

#[derive(Serialize)]
struct MethodJson<'a> {
    method: &'a str,
    agents: &'a [String],
    position_kl: Vec<[f64; 3]>,
    action_kl: Vec<[f64; 3]>,
    relative_distance_kl: Vec<f64>,
    goals_per_episode: Vec<f64>,
    shot_share: Vec<f64>,
    shooting_distance: Vec<Option<f64>>,
    episodes: Vec<u64>,
}

#[derive(Serialize)]
struct EvalJson<'a> {
    demos: String,
    test_sequences: u64,
    repeats: u32,
    seed: u64,
    smoothing: f64,
    kl_direction: &'static str,
    grid: &'static str,
    groups: &'static str,
    demos_goals_per_episode: f64,
    demos_shooting_distance: Option<f64>,
    start_distance: f64,
    methods: Vec<MethodJson<'a>>,
}

/// Resolves `--irl` to a `weights.json` path (a `pitch irl` run folder or the file).
fn weights_path(p: &Path) -> PathBuf {
    if p.is_dir() {
        p.join("weights.json")
    } else {
        p.to_path_buf()
    }
}

fn load_weights(p: &Path) -> Result<WeightsFile> {
    let path = weights_path(p);
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("reading the IRL weights {}", path.display()))?;
    let w: WeightsFile = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a weights.json of `pitch irl`", path.display()))?;
    let names = soccerlab_core::pitch::features::names();
    if w.features.len() != names.len()
        || w.features.iter().zip(names).any(|(a, b)| a != b)
        || w.weights.len() != 4
        || w.weights.iter().any(|r| r.len() != names.len())
    {
        bail!(
            "{}: its features or shape ({} features, {} attackers) are not this environment's ({} features, 4 attackers)",
            path.display(),
            w.features.len(),
            w.weights.len(),
            names.len()
        );
    }
    Ok(w)
}

/// Runs `pitch eval`; returns the report (also written to `OUT/report.md`).
pub fn run(a: &EvalArgs) -> Result<String> {
    if a.repeats == 0 {
        bail!("--repeats must be at least 1");
    }
    if !(a.smoothing.is_finite() && a.smoothing > 0.0) {
        bail!(
            "--smoothing must be a positive number of pseudo-counts, got {}",
            a.smoothing
        );
    }
    let mut outputs = fsutil::Outputs::new(a.force);
    outputs.input(&a.demos);
    for (_, spec) in &a.agents {
        let p = Path::new(spec.strip_prefix("qnet:").unwrap_or(spec));
        if p.exists() {
            outputs.input(p);
        }
    }
    for p in &a.irl {
        outputs.input(&weights_path(p));
    }
    let set = soccerlab_std::pitch::demos::load(&a.demos)?;
    let weights: Vec<WeightsFile> = a
        .irl
        .iter()
        .map(|p| load_weights(p))
        .collect::<Result<_>>()?;
    // Methods in order of first appearance, then the baselines.
    let mut plan: Vec<(String, Vec<String>)> = Vec::new();
    for (name, spec) in &a.agents {
        match plan.iter_mut().find(|(n, _)| n == name) {
            Some((_, v)) => v.push(spec.clone()),
            None => plan.push((name.clone(), vec![spec.clone()])),
        }
    }
    if a.baselines {
        for b in ["heuristic", "random", "replay"] {
            if !plan.iter().any(|(n, _)| n == b) {
                plan.push((b.to_string(), vec![b.to_string()]));
            }
        }
    }
    if plan.is_empty() {
        bail!("nothing to evaluate: give --agent NAME=SPEC or leave the baselines on");
    }
    // Load every agent before playing any (a bad file fails fast).
    let jobs: Vec<(usize, Agent)> = plan
        .iter()
        .enumerate()
        .flat_map(|(m, (_, specs))| specs.iter().map(move |s| (m, s)))
        .map(|(m, s)| Agent::parse(s).map(|ag| (m, ag)))
        .collect::<Result<_>>()?;
    // Written beside --out and renamed into place when complete (an evaluation cannot
    // resume): a failure or a kill leaves the previous output as it was.
    let staged = outputs.staged_dir("--out", &a.out)?;
    let demos = eval::demo_counts(&set)?;
    let t0 = std::time::Instant::now();
    let results = play_all(&jobs, &set, a)?;
    let mut methods: Vec<Method> = plan
        .iter()
        .map(|(n, specs)| Method {
            name: n.clone(),
            specs: specs.clone(),
            counts: Vec::new(),
            divergences: Vec::new(),
            episodes: Vec::new(),
        })
        .collect();
    for ((m, _), (c, eps)) in jobs.iter().zip(results) {
        let me = &mut methods[*m];
        me.divergences
            .push(eval::divergences(&demos, &c, a.smoothing));
        me.counts.push(c);
        if me.episodes.is_empty() {
            me.episodes = eps;
        }
    }
    let played = t0.elapsed().as_secs_f64();
    let report = report(a, &set, &demos, &methods, &weights, played);
    let dir = staged.path();
    write_outputs(a, dir, &set, &demos, &methods)?;
    fsutil::write_text(&dir.join("report.md"), &report)?;
    staged.commit()?;
    Ok(report)
}

/// What one agent's episodes give: the counts and the kept episodes (Figure 2).
type Played = (Counts, Vec<Episode>);

/// Plays every job, `a.jobs` at a time; results in job order (independent of threads).
fn play_all(jobs: &[(usize, Agent)], set: &DemoSet, a: &EvalArgs) -> Result<Vec<Played>> {
    soccerlab_std::exec::map_in_order(jobs, a.jobs, |(_, agent)| {
        eval::play(agent, set, a.repeats, a.seed, a.trajectories)
    })
    .into_iter()
    .collect()
}

fn report(
    a: &EvalArgs,
    set: &DemoSet,
    demos: &Counts,
    methods: &[Method],
    weights: &[WeightsFile],
    played: f64,
) -> String {
    let mut s = String::new();
    let n_test = demos.episodes;
    let _ = writeln!(s, "# Pitch evaluation against the demonstrations\n");
    let _ = writeln!(
        s,
        "{} test starts of {} ({} sequences in the set), {} episode(s) per start and agent, seed {}; played in {:.1} s.\n",
        n_test,
        a.demos.display(),
        set.sequences.len(),
        a.repeats,
        a.seed,
        played
    );
    let _ = writeln!(
        s,
        "KL(P ‖ Q), P the demonstrations' test split, Q the agents, natural log; {} pseudo-count(s) added to every cell of both before normalising. Positions: the 5 × 8 half-court grid (0.2 × 0.105 pitch units) plus one cell for the own half ({CELLS} cells). On-ball: attacker 1 (the receiver of the assist, who starts with the ball); off-ball: attackers 0, 2, 3; all: the four. Each method's value is the mean ± sample s.d. over its agents (seeds); `n` is their number.\n",
        a.smoothing
    );
    let paper =
        |m: &Method, f: &dyn Fn(&PaperRow) -> String| paper_row(&m.name).map_or(String::new(), f);
    for (title, ours, theirs) in [
        (
            "## Table 3: KL of the position distributions",
            (|d: &Divergences| d.positions) as fn(&Divergences) -> [f64; 3],
            (|r: &PaperRow| r.1) as fn(&PaperRow) -> [f64; 3],
        ),
        (
            "\n## Table 4: KL of the action distributions (12 actions)",
            |d: &Divergences| d.actions,
            |r: &PaperRow| r.2,
        ),
    ] {
        let _ = writeln!(
            s,
            "{title}\n\n| method | n | all | on-ball | off-ball | paper (all / on / off) |\n|---|---|---|---|---|---|"
        );
        for m in methods {
            let cols: Vec<String> = (0..3)
                .map(|g| pm(m.stat(|_, d| Some(ours(d)[g])), 3))
                .collect();
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} |",
                m.name,
                m.counts.len(),
                cols[0],
                cols[1],
                cols[2],
                paper(m, &|r| {
                    let p = theirs(r);
                    format!("{:.3} / {:.3} / {:.3}", p[0], p[1], p[2])
                })
            );
        }
    }
    let _ = writeln!(
        s,
        "\n## Table 5: distance from the shooting position to the goal centre (pitch units; episodes with a shot), and goals\n\n| method | n | shooting distance | episodes with a shot | goals per episode | paper distance |\n|---|---|---|---|---|---|"
    );
    let _ = writeln!(
        s,
        "| demonstrations (test split) | — | {:.3} | {:.1} % | {:.3} | {PAPER_REAL_SHOT} (real players) |",
        demos.shot_distance().unwrap_or(f64::NAN),
        100.0 * demos.shots as f64 / n_test.max(1) as f64,
        demos.goal_rate()
    );
    for m in methods {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} |",
            m.name,
            m.counts.len(),
            pm(m.stat(|c, _| c.shot_distance()), 3),
            pm(
                m.stat(|c, _| Some(100.0 * c.shots as f64 / c.episodes.max(1) as f64)),
                1
            ) + " %",
            pm(m.stat(|c, _| Some(c.goal_rate())), 3),
            paper(m, &|r| format!("{:.3}", r.3))
        );
    }
    let _ = writeln!(
        s,
        "\nThe on-ball attacker starts {:.3} pitch units from the goal centre on average (the paper: 0.270).",
        demos.start_distance_sum / n_test.max(1) as f64
    );
    let _ = writeln!(
        s,
        "\n## Figure 3: off-ball to on-ball distances\n\nKL of the distribution of the distance from each off-ball attacker to the on-ball one ({REL_BINS} bins of {REL_BIN} pitch units, the last open-ended), same smoothing and direction. `relative_distances.svg` draws the shares.\n\n| method | n | KL | mean distance, demonstrations / agents |\n|---|---|---|---|"
    );
    for m in methods {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.3} / {} |",
            m.name,
            m.counts.len(),
            pm(m.stat(|_, d| Some(d.relative)), 3),
            demos.mean_relative(),
            pm(m.stat(|c, _| Some(c.mean_relative())), 3)
        );
    }
    if !weights.is_empty() {
        let _ = writeln!(
            s,
            "\n## Tables 6 and 7: learned reward weights per agent\n\nw*/‖w*‖₂ of {} `pitch irl` run(s) (mean ± s.d. over runs), beside the paper's (agent 1 the on-ball agent). Ours have unit norm over all 26 features; the paper's scale is not published, so compare signs and ranks, not sizes.\n",
            weights.len()
        );
        for (title, table) in [
            ("Table 6 (on-ball-relevant features)", &TABLE6[..]),
            ("Table 7 (off-ball-relevant features)", &TABLE7[..]),
        ] {
            let _ = writeln!(
                s,
                "{title}\n\n| feature | agent 0 | agent 1 | agent 2 | agent 3 | paper (0 / 1 / 2 / 3) |\n|---|---|---|---|---|---|"
            );
            let names = soccerlab_core::pitch::features::names();
            for (paper_name, ours, p) in table {
                let j = names
                    .iter()
                    .position(|n| n == ours)
                    .expect("a known feature");
                let cols: Vec<String> = (0..4)
                    .map(|k| {
                        let v: Vec<f64> = weights.iter().map(|w| w.weights[k][j] as f64).collect();
                        let (m, sd) = eval::mean_sd(&v);
                        if v.len() > 1 {
                            format!("{m:.3} ± {sd:.3}")
                        } else {
                            format!("{m:.3}")
                        }
                    })
                    .collect();
                let _ = writeln!(
                    s,
                    "| {paper_name} (`{ours}`) | {} | {} | {} | {} | {:.3} / {:.3} / {:.3} / {:.3} |",
                    cols[0], cols[1], cols[2], cols[3], p[0], p[1], p[2], p[3]
                );
            }
            s.push('\n');
        }
        let t: Vec<String> = weights
            .iter()
            .map(|w| {
                format!(
                    "{} iterations, t = [{}], {}",
                    w.iterations,
                    w.t.iter()
                        .map(|t| format!("{t:.3}"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    w.status.join(", ")
                )
            })
            .collect();
        let _ = writeln!(s, "IRL runs: {}", t.join("; "));
    }
    let _ = writeln!(s, "\n## Agents\n");
    for m in methods {
        let _ = writeln!(s, "- {}: {}", m.name, m.specs.join(", "));
    }
    s
}

fn shares(h: &[u64]) -> Vec<f64> {
    let n = h.iter().sum::<u64>().max(1) as f64;
    h.iter().map(|&c| c as f64 / n).collect()
}

fn write_outputs(
    a: &EvalArgs,
    out: &Path,
    set: &DemoSet,
    demos: &Counts,
    methods: &[Method],
) -> Result<()> {
    // Every distribution as counts and shares.
    let mut csv = String::from("method,kind,group,bin,count,share\n");
    let mut rows = |name: &str, c: &Counts| {
        for (g, group) in GROUPS.iter().enumerate() {
            for (kind, h) in [
                ("position", &c.positions[g][..]),
                ("action", &c.actions[g][..]),
            ] {
                for (i, (n, sh)) in h.iter().zip(shares(h)).enumerate() {
                    let _ = writeln!(csv, "{name},{kind},{group},{i},{n},{sh:.6}");
                }
            }
        }
        for (i, (n, sh)) in c.relative.iter().zip(shares(&c.relative)).enumerate() {
            let _ = writeln!(csv, "{name},relative_distance,off-ball,{i},{n},{sh:.6}");
        }
    };
    rows("demonstrations", demos);
    for m in methods {
        rows(&m.name, &m.pooled());
    }
    fsutil::write_text(&out.join("distributions.csv"), &csv)?;
    // The numbers as JSON.
    let json = EvalJson {
        demos: a.demos.display().to_string(),
        test_sequences: demos.episodes,
        repeats: a.repeats,
        seed: a.seed,
        smoothing: a.smoothing,
        kl_direction: "KL(P || Q), P the demonstrations, Q the agents, natural log",
        grid: "5 x 8 half-court cells plus the own half",
        groups: "all, on-ball (attacker 1), off-ball (attackers 0, 2, 3)",
        demos_goals_per_episode: demos.goal_rate(),
        demos_shooting_distance: demos.shot_distance(),
        start_distance: demos.start_distance_sum / demos.episodes.max(1) as f64,
        methods: methods
            .iter()
            .map(|m| MethodJson {
                method: &m.name,
                agents: &m.specs,
                position_kl: m.divergences.iter().map(|d| d.positions).collect(),
                action_kl: m.divergences.iter().map(|d| d.actions).collect(),
                relative_distance_kl: m.divergences.iter().map(|d| d.relative).collect(),
                goals_per_episode: m.counts.iter().map(Counts::goal_rate).collect(),
                shot_share: m
                    .counts
                    .iter()
                    .map(|c| c.shots as f64 / c.episodes.max(1) as f64)
                    .collect(),
                shooting_distance: m.counts.iter().map(Counts::shot_distance).collect(),
                episodes: m.counts.iter().map(|c| c.episodes).collect(),
            })
            .collect(),
    };
    fsutil::write_text(
        &out.join("eval.json"),
        &(serde_json::to_string_pretty(&json)? + "\n"),
    )?;
    // Figure 3 and the action shares.
    let series = |f: &dyn Fn(&Counts) -> Vec<f64>, x: &dyn Fn(usize) -> f64| {
        std::iter::once(("demonstrations".to_string(), f(demos)))
            .chain(methods.iter().map(|m| (m.name.clone(), f(&m.pooled()))))
            .map(|(label, v)| Series {
                label,
                points: v.iter().enumerate().map(|(i, y)| (x(i), *y)).collect(),
            })
            .collect::<Vec<_>>()
    };
    let rel = Chart {
        title: "Distance from each off-ball attacker to the on-ball attacker".into(),
        x_label: "distance (pitch units, bin centre)".into(),
        y_label: "share of states".into(),
        series: series(&|c| shares(&c.relative), &|i| {
            (i as f64 + 0.5) * REL_BIN as f64
        }),
        y_range: None,
    };
    crate::plot::write_svg(&rel, &out.join("relative_distances.svg"))?;
    let act = Chart {
        title: format!(
            "Action shares, all attackers (0 idle, 1-8 directions, {} high pass, {} short pass, {} shot)",
            Action::HighPass.index(),
            Action::ShortPass.index(),
            Action::Shot.index()
        ),
        x_label: "action".into(),
        y_label: "share of states".into(),
        series: series(&|c| shares(&c.actions[0]), &|i| i as f64),
        y_range: None,
    };
    crate::plot::write_svg(&act, &out.join("actions.svg"))?;
    // Figure 2: the same test starts played by each method, and the demonstrations.
    if a.trajectories > 0 {
        let dir = out.join("trajectories");
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let starts = eval::test_sequences(set)?;
        let mpu = set.mapping.metres_per_unit();
        let aspect = mpu[1] / mpu[0];
        for (i, d) in starts.iter().take(a.trajectories).enumerate() {
            let svg = super::figures::trajectory_svg(d, aspect)?;
            fsutil::write_text(&dir.join(format!("start{i:02}-demonstration.svg")), &svg)?;
            for m in methods {
                let Some(ep) = m.episodes.get(i) else {
                    continue;
                };
                let mut shown = (*d).clone();
                shown.game = format!("{} from {}", m.name, d.game);
                shown.team = String::new();
                shown.goal = ep.outcome == Some(soccerlab_core::pitch::env::Outcome::Goal);
                shown.shot_subtype = ep.outcome.map_or("no outcome".into(), |o| {
                    format!("episode ended: {}", o.name())
                });
                shown.set_piece = String::new();
                shown.shot_frame = shown.recv_frame + ep.steps.len().saturating_sub(1) as u32;
                shown.steps = ep.steps.clone();
                let svg = super::figures::trajectory_svg(&shown, aspect)?;
                let file = format!("start{i:02}-{}.svg", sanitize(&m.name));
                fsutil::write_text(&dir.join(file), &svg)?;
            }
        }
    }
    Ok(())
}

/// A method name as a file-name part.
fn sanitize(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}
