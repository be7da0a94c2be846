//! `soccerlab pen` from the outside: the reference's deterministic atul-vs-atul result,
//! reproducible matches, GIFs that replay bit for bit from trajectory files, and every kind
//! of bad input refused with a message naming it (no panic, exit 1 or 2).

use soccerlab_cli::pen::trajectory::{self, Trajectory};
mod common;

use common::{fails_with, s, succeeds};
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    common::scratch("pen", name)
}

#[test]
fn atul_mirror_match_is_won_by_blue_at_tick_76_every_time() {
    // Reference §12: 20 of 20 to blue, every episode ends at tick 76 (classic tie rule).
    let out = succeeds(&[
        "pen", "match", "--red", "atul", "--blue", "atul", "--games", "20", "--preset", "classic",
    ]);
    assert!(out.contains("red wins 0, blue wins 20, draws 0"), "{out}");
    assert!(
        out.contains("mean episode length 76.0 ticks (min 76, max 76)"),
        "{out}"
    );
}

#[test]
fn matches_are_reproducible_per_seed() {
    let args = |seed: &'static str| {
        [
            "pen", "match", "--red", "atul", "--blue", "random", "--games", "40", "--seed", seed,
        ]
    };
    let a = succeeds(&args("5"));
    assert_eq!(a, succeeds(&args("5")));
    assert_ne!(a, succeeds(&args("6")), "another seed, other random play");
    // atul beats random most of the time (reference: 87 / 6 / 7 of 100).
    let wins: u32 = a
        .split("red wins ")
        .nth(1)
        .and_then(|r| r.split(',').next())
        .and_then(|n| n.parse().ok())
        .unwrap();
    assert!(wins >= 28, "{a}");
}

#[test]
fn watched_games_replay_bit_for_bit() {
    let d = scratch("watch");
    let gif = d.join("m.gif");
    let traj = d.join("m.slpt");
    let out = succeeds(&[
        "pen",
        "watch",
        "--red",
        "random",
        "--blue",
        "atul",
        "--seed",
        "3",
        "--ticks",
        "240",
        "--every",
        "2",
        "--out",
        s(&gif),
        "--trajectory",
        s(&traj),
        "--svg",
        s(&d.join("m.svg")),
    ]);
    assert!(out.contains("240 ticks"), "{out}");
    assert!(out.contains("(121 frames)"), "{out}");
    let bytes = std::fs::read(&gif).unwrap();
    assert_eq!(&bytes[..6], b"GIF89a");
    assert!(
        std::fs::read_to_string(d.join("m.svg"))
            .unwrap()
            .starts_with("<svg")
    );
    let t = trajectory::load(&traj).unwrap();
    assert_eq!(t.keys.len(), 240);
    assert_eq!(
        (t.red.as_str(), t.blue.as_str(), t.seed),
        ("random", "atul", 3)
    );

    let again = d.join("r.gif");
    let out = succeeds(&[
        "pen",
        "replay",
        s(&traj),
        "--out",
        s(&again),
        "--every",
        "2",
    ]);
    assert!(out.contains("replays bit for bit"), "{out}");
    assert_eq!(std::fs::read(&again).unwrap(), bytes, "same game, same GIF");

    // --first-goal stops at the goal: atul against atul ends at tick 76.
    let first = d.join("f.slpt");
    let out = succeeds(&[
        "pen",
        "watch",
        "--red",
        "atul",
        "--blue",
        "atul",
        "--first-goal",
        "--out",
        s(&d.join("f.gif")),
        "--trajectory",
        s(&first),
    ]);
    assert!(
        out.contains("(red) 0 - 1 atul (blue)") && out.contains("76 ticks"),
        "{out}"
    );
    assert!(out.contains("goals: blue@76"), "{out}");
}

#[test]
fn damaged_trajectories_are_refused_by_name() {
    let d = scratch("damaged");
    let good = d.join("good.slpt");
    succeeds(&[
        "pen",
        "watch",
        "--ticks",
        "50",
        "--out",
        s(&d.join("g.gif")),
        "--trajectory",
        s(&good),
    ]);
    let bytes = std::fs::read(&good).unwrap();
    let out_gif = d.join("never.gif");
    let replay = |p: &Path, needles: &[&str]| {
        fails_with(&["pen", "replay", s(p), "--out", s(&out_gif)], needles);
        assert!(!out_gif.exists(), "no GIF for a refused file");
    };

    let truncated = d.join("truncated.slpt");
    std::fs::write(&truncated, &bytes[..bytes.len() - 20]).unwrap();
    replay(&truncated, &[s(&truncated), "truncated"]);

    let header_only = d.join("head.slpt");
    std::fs::write(&header_only, &bytes[..8]).unwrap();
    replay(&header_only, &[s(&header_only), "truncated"]);

    let other_kind = d.join("other.slpt");
    soccerlab_cli::checkpoint::save(&other_kind, *b"QTAB", &vec![1.0f32, 2.0]).unwrap();
    replay(&other_kind, &[s(&other_kind), "QTAB", "expected PENT"]);

    let other_version = d.join("version.slpt");
    let mut v = bytes.clone();
    v[4] = 7;
    std::fs::write(&other_version, &v).unwrap();
    replay(&other_version, &[s(&other_version), "version 7"]);

    let not_ours = d.join("not.slpt");
    std::fs::write(&not_ours, b"GIF89a....").unwrap();
    replay(&not_ours, &[s(&not_ours), "not a soccerlab checkpoint"]);

    let mut t: Trajectory = trajectory::load(&good).unwrap();
    t.digest ^= 1;
    let wrong_digest = d.join("digest.slpt");
    trajectory::save(&wrong_digest, &t).unwrap();
    replay(
        &wrong_digest,
        &[
            s(&wrong_digest),
            "trajectory does not replay: digest",
            "expected",
        ],
    );

    let mut t: Trajectory = trajectory::load(&good).unwrap();
    t.keys[10][0] ^= 2;
    let wrong_keys = d.join("keys.slpt");
    trajectory::save(&wrong_keys, &t).unwrap();
    replay(&wrong_keys, &[s(&wrong_keys), "trajectory does not replay"]);

    replay(&d.join("missing.slpt"), &["missing.slpt"]);
}

#[test]
fn bad_arguments_are_named() {
    fails_with(
        &["pen", "match", "--red", "alphago", "--blue", "atul"],
        &["unknown pen agent \"alphago\"", "dummy, random, atul"],
    );
    fails_with(&["pen", "watch", "--blue", "Atul"], &["unknown pen agent"]);
    fails_with(
        &["pen", "match", "--preset", "fixed"],
        &["unknown pen preset \"fixed\"", "classic, default"],
    );
    fails_with(
        &["pen", "match", "--games", "0"],
        &["--games must be at least 1"],
    );
    fails_with(
        &["pen", "match", "--max-ticks", "0"],
        &["max_ticks must be at least 1"],
    );
    fails_with(
        &["pen", "match", "--cap", "0"],
        &["match_cap must be at least 1"],
    );
    let d = scratch("args");
    let gif = d.join("x.gif");
    fails_with(
        &["pen", "watch", "--every", "0", "--out", s(&gif)],
        &["--every must be at least 1"],
    );
    fails_with(
        &["pen", "watch", "--ticks", "0", "--out", s(&gif)],
        &["--ticks must be at least 1"],
    );
    assert!(!gif.exists());
    fails_with(
        &[
            "pen",
            "watch",
            "--ticks",
            "5",
            "--out",
            s(&d.join("no-such-dir").join("x.gif")),
        ],
        &["no-such-dir"],
    );
}

#[test]
fn drills_run_and_bad_drill_names_or_parameters_are_named() {
    let out = succeeds(&[
        "pen",
        "drill",
        "--drill",
        "shoot_left",
        "--par",
        "-0.5",
        "--episodes",
        "20",
    ]);
    assert!(out.contains("20 episodes"), "{out}");
    let again = succeeds(&[
        "pen",
        "drill",
        "--drill",
        "shoot_left",
        "--par",
        "-0.5",
        "--episodes",
        "20",
    ]);
    assert_eq!(out, again, "drill runs are reproducible");
    succeeds(&[
        "pen",
        "drill",
        "--drill",
        "curriculum",
        "--episodes",
        "5",
        "--agent",
        "random",
    ]);
    fails_with(
        &["pen", "drill", "--drill", "shoot_up"],
        &["unknown drill", "shoot_up"],
    );
    fails_with(
        &["pen", "drill", "--drill", "volley", "--par", "3"],
        &["par of drill volley", "[-1, 1]"],
    );
    fails_with(
        &["pen", "drill", "--drill", "block", "--par", "0.5"],
        &["par of drill block"],
    );
    fails_with(
        &["pen", "drill", "--drill", "prepare", "--episodes", "0"],
        &["--episodes"],
    );
    fails_with(
        &["pen", "drill", "--drill", "prepare", "--agent", "wizard"],
        &["wizard"],
    );
}

#[test]
fn training_on_drills_plays_red_alone_and_refuses_what_does_not_apply() {
    let dir = scratch("drills");
    let run = dir.join("run");
    let small = [
        "--steps",
        "4096",
        "--hidden",
        "8",
        "--workers",
        "2",
        "--copies",
        "4",
        "--horizon",
        "64",
        "--eval-every",
        "0",
        "--eval-games",
        "2",
        "--quiet",
    ];
    let mut args = vec!["pen", "train", "--drills", "curriculum", "--out", s(&run)];
    args.extend(small);
    succeeds(&args);
    let report = std::fs::read_to_string(run.join("report.md")).unwrap();
    assert!(report.contains("trained on drills: curriculum"), "{report}");
    let cfg = std::fs::read_to_string(run.join("config.json")).unwrap();
    assert!(cfg.contains("\"drills\": \"curriculum\""), "{cfg}");
    // 4,096 steps of curriculum episodes (each a few hundred ticks at most) finish games,
    // all of them as red.
    let metrics = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    let header: Vec<&str> = metrics.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (games, blue) = metrics.lines().skip(1).fold((0u64, 0u64), |(g, b), line| {
        let v: Vec<&str> = line.split(',').collect();
        let n = |name: &str| v[col(name)].parse::<u64>().unwrap();
        (
            g + n("games"),
            b + n("wins_blue") + n("draws_blue") + n("losses_blue"),
        )
    });
    assert!(games > 0 && blue == 0, "games {games}, blue {blue}");

    let other = dir.join("other");
    for (extra, needle) in [
        (
            &["--drills", "curriculum", "--league", "pfsp"][..],
            "a league does not apply",
        ),
        (&["--drills", "alien"][..], "unknown drill"),
    ] {
        let mut a = vec!["pen", "train", "--out", s(&other)];
        a.extend(extra);
        a.extend(small);
        fails_with(&a, &[needle]);
    }
}

#[test]
fn a_diverging_run_stops_with_a_message_and_keeps_its_last_checkpoint() {
    let dir = scratch("diverge");
    let run = dir.join("run");
    // A learning rate of 1e30 makes the first update's loss infinite.
    fails_with(
        &[
            "pen",
            "train",
            "--lr",
            "1e30",
            "--steps",
            "8192",
            "--hidden",
            "8",
            "--workers",
            "2",
            "--copies",
            "4",
            "--horizon",
            "64",
            "--eval-every",
            "0",
            "--quiet",
            "--out",
            s(&run),
        ],
        &[
            "training diverged at update 1",
            "not finite",
            "the last checkpoint was kept",
        ],
    );
    let state = std::fs::read(run.join("state.slrun")).expect("the checkpoint is kept");
    // Resuming it replays the same update and refuses again, leaving the checkpoint as it was.
    fails_with(
        &["pen", "train", "--resume", "--quiet", "--out", s(&run)],
        &["training diverged at update 1"],
    );
    assert_eq!(std::fs::read(run.join("state.slrun")).unwrap(), state);
}

#[test]
fn a_killed_training_run_resumes_to_the_same_bits() {
    let dir = scratch("kill");
    let cfg = dir.join("small.json");
    std::fs::write(
        &cfg,
        r#"{"steps": 32768, "hidden": [8], "workers": 2, "copies": 4, "horizon": 64,
            "epochs": 2, "minibatch": 256, "eval_every": 0, "checkpoint_every": 1}"#,
    )
    .unwrap();
    let (whole, killed) = (dir.join("whole"), dir.join("killed"));
    succeeds(&[
        "pen",
        "train",
        "--config",
        s(&cfg),
        "--quiet",
        "--out",
        s(&whole),
    ]);

    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_soccerlab"))
        .args([
            "pen",
            "train",
            "--config",
            s(&cfg),
            "--quiet",
            "--out",
            s(&killed),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // SIGKILL once a few updates are checkpointed (wherever it lands, the resumed run must
    // match; if the run finished first, the comparison below still holds).
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while std::time::Instant::now() < deadline {
        let rows =
            std::fs::read_to_string(killed.join("metrics.csv")).map_or(0, |m| m.lines().count());
        if rows > 4 && killed.join("state.slrun").exists() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    let _ = child.wait();
    eprintln!(
        "killed after {} metrics rows",
        std::fs::read_to_string(killed.join("metrics.csv")).map_or(0, |m| m.lines().count())
    );
    succeeds(&["pen", "train", "--resume", "--quiet", "--out", s(&killed)]);
    for f in ["policy.slpol", "state.slrun", "metrics.csv"] {
        assert!(
            std::fs::read(whole.join(f)).unwrap() == std::fs::read(killed.join(f)).unwrap(),
            "{f} differs after the resume"
        );
    }
}
