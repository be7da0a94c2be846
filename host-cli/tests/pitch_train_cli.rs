//! `soccerlab pitch train` and `soccerlab pitch irl` from the outside, on the demonstrations of
//! one GRF built-in game and a tiny network: the run folders are written, a finished run
//! refuses --resume, flags that disagree with a run are refused, the IRL weights feed
//! DDQN_IRL, `pitch eval` writes the paper's tables for them, and bad input gets a message.

mod common;

use common::{fails_with, s, succeeds};
use std::path::{Path, PathBuf};

fn demos(dir: &Path) -> PathBuf {
    demos_of(dir, &["Game_2"])
}

/// The demonstrations of `games` (the fifth game in name order is the test split's).
fn demos_of(dir: &Path, games: &[&str]) -> PathBuf {
    for game in games {
        let from = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../shared/data/grf-builtin")
            .join(game);
        let to = dir.join("data").join(game);
        std::fs::create_dir_all(&to).unwrap();
        for e in std::fs::read_dir(&from).unwrap() {
            let p = e.unwrap().path();
            std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
        }
    }
    let out = dir.join("demos");
    succeeds(&[
        "pitch",
        "demos",
        "--data",
        s(&dir.join("data")),
        "--out",
        s(&out),
        "--mapping",
        "grf",
        "--trajectories",
        "0",
    ]);
    out.join("demos.sldm")
}

const TINY: &str = r#"{"algo":"ddqn","steps":400,"seed":1,"hidden":[16],"batch":16,"lr":0.001,
"gamma":0.99,"n_step":4,"warmup":50,"epsilon_start":1.0,"epsilon_end":0.1,"epsilon_steps":200,
"target_every":100,"update_every":2,"capacity":2000,"alpha":0.6,"beta0":0.4,"lambda1":0.04,
"lambda2":1.0,"checkpoint_every":100,"weights":null}"#;

#[test]
fn train_and_irl_write_run_folders_and_refuse_bad_input() {
    let dir = common::scratch("pitch-train", "all");
    let d = demos(&dir);
    let cfg = dir.join("tiny.json");
    std::fs::write(&cfg, TINY).unwrap();
    let run = dir.join("ddqn");
    let out = succeeds(&[
        "pitch",
        "train",
        "--algo",
        "ddqn",
        "--demos",
        s(&d),
        "--out",
        s(&run),
        "--steps",
        "400",
        "--config",
        s(&cfg),
    ]);
    assert!(out.contains("ddqn: 4"), "{out}");
    for f in [
        "config.json",
        "state.slrun",
        "qnet.slq",
        "metrics.csv",
        "progress.json",
        "training.png",
    ] {
        assert!(run.join(f).is_file(), "{f}");
    }
    let metrics = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    assert!(metrics.starts_with("steps,episodes,updates") && metrics.lines().count() >= 2);
    // Not overwritten, not resumed when complete, not resumed with other flags.
    fails_with(
        &[
            "pitch",
            "train",
            "--algo",
            "ddqn",
            "--demos",
            s(&d),
            "--out",
            s(&run),
        ],
        &["already holds a run"],
    );
    fails_with(
        &[
            "pitch",
            "train",
            "--algo",
            "ddqn",
            "--demos",
            s(&d),
            "--out",
            s(&run),
            "--resume",
        ],
        &["already complete"],
    );
    fails_with(
        &[
            "pitch",
            "train",
            "--algo",
            "ddqn",
            "--demos",
            s(&d),
            "--out",
            s(&run),
            "--resume",
            "--steps",
            "999",
        ],
        &["--resume continues it as it is"],
    );
    // DQAAS needs demonstrations; DDQN_IRL needs weights.
    fails_with(
        &[
            "pitch",
            "train",
            "--algo",
            "dqaas",
            "--out",
            s(&dir.join("x")),
        ],
        &["needs --demos"],
    );
    fails_with(
        &[
            "pitch",
            "train",
            "--algo",
            "ddqn-irl",
            "--demos",
            s(&d),
            "--out",
            s(&dir.join("y")),
        ],
        &["needs --weights"],
    );
    fails_with(
        &[
            "pitch",
            "train",
            "--algo",
            "ddqn",
            "--demos",
            s(&cfg),
            "--out",
            s(&dir.join("z")),
        ],
        &["tiny.json"],
    );
    let dq = dir.join("dqaas");
    succeeds(&[
        "pitch",
        "train",
        "--algo",
        "dqaas",
        "--demos",
        s(&d),
        "--out",
        s(&dq),
        "--steps",
        "300",
        "--config",
        s(&cfg),
    ]);
    // IRL: two values of w, then DDQN_IRL on w*.
    let irl = dir.join("irl");
    let out = succeeds(&[
        "pitch",
        "irl",
        "--demos",
        s(&d),
        "--out",
        s(&irl),
        "--iterations",
        "2",
        "--steps",
        "200",
        "--config",
        s(&cfg),
        "--subset",
        "train",
    ]);
    assert!(out.contains("1 iterations"), "{out}");
    let csv = std::fs::read_to_string(irl.join("iterations.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 4);
    let w: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(irl.join("weights.json")).unwrap()).unwrap();
    assert_eq!(w["weights"].as_array().unwrap().len(), 4);
    succeeds(&[
        "pitch",
        "train",
        "--algo",
        "ddqn-irl",
        "--demos",
        s(&d),
        "--out",
        s(&dir.join("irl-run")),
        "--steps",
        "200",
        "--config",
        s(&cfg),
        "--weights",
        s(&irl.join("weights.json")),
    ]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn eval_writes_the_tables_for_trained_agents_and_refuses_bad_input() {
    let dir = common::scratch("pitch-eval", "all");
    let d = demos_of(&dir, &["Game_1", "Game_2", "Game_3", "Game_4", "Game_5"]);
    let cfg = dir.join("tiny.json");
    std::fs::write(&cfg, TINY).unwrap();
    let train = |name: &str, seed: &str| {
        let run = dir.join(name);
        succeeds(&[
            "pitch",
            "train",
            "--algo",
            "ddqn",
            "--demos",
            s(&d),
            "--out",
            s(&run),
            "--steps",
            "300",
            "--seed",
            seed,
            "--config",
            s(&cfg),
        ]);
        run
    };
    let (a, b) = (train("ddqn-s1", "1"), train("ddqn-s2", "2"));
    let irl = dir.join("irl");
    succeeds(&[
        "pitch",
        "irl",
        "--demos",
        s(&d),
        "--out",
        s(&irl),
        "--iterations",
        "1",
        "--steps",
        "200",
        "--config",
        s(&cfg),
        "--subset",
        "train",
    ]);
    let out = dir.join("eval");
    let args = [
        "pitch",
        "eval",
        "--demos",
        s(&d),
        "--agent",
        &format!("DDQN={}", s(&a)),
        "--agent",
        &format!("DDQN={}", s(&b)),
        "--irl",
        s(&irl),
        "--repeats",
        "2",
        "--trajectories",
        "1",
        "--out",
        s(&out),
    ];
    let report = succeeds(&args);
    for want in [
        "Table 3",
        "Table 4",
        "Table 5",
        "Table 6",
        "Table 7",
        "| DDQN | 2 |",
        "0.158 / 0.444 / 0.167",
        "| heuristic | 1 |",
        "| random | 1 |",
        "demonstrations (test split)",
        "KL(P ‖ Q), P the demonstrations",
    ] {
        assert!(report.contains(want), "{want} missing:\n{report}");
    }
    for f in [
        "report.md",
        "eval.json",
        "distributions.csv",
        "relative_distances.svg",
        "actions.svg",
        "trajectories/start00-DDQN.svg",
        "trajectories/start00-demonstration.svg",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("eval.json")).unwrap()).unwrap();
    let ddqn = &j["methods"][0];
    assert_eq!(ddqn["method"], "DDQN");
    assert_eq!(ddqn["position_kl"].as_array().unwrap().len(), 2);
    for kl in ddqn["position_kl"].as_array().unwrap() {
        for v in kl.as_array().unwrap() {
            assert!(v.as_f64().unwrap() >= 0.0);
        }
    }
    // The same episodes every time: a second evaluation gives the same numbers.
    let again = dir.join("eval2");
    let mut args2 = args.to_vec();
    *args2.last_mut().unwrap() = s(&again);
    succeeds(&args2);
    let strip = |p: &Path| {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
        v["methods"].clone()
    };
    assert_eq!(
        strip(&out.join("eval.json")),
        strip(&again.join("eval.json"))
    );
    // Not overwritten; bad agents, weights and settings refused with a message.
    fails_with(&args, &["--force"]);
    fails_with(
        &[
            "pitch",
            "eval",
            "--demos",
            s(&d),
            "--agent",
            "X=/no/such/run",
            "--out",
            s(&dir.join("e3")),
        ],
        &["does not exist"],
    );
    fails_with(
        &[
            "pitch",
            "eval",
            "--demos",
            s(&d),
            "--irl",
            s(&cfg),
            "--out",
            s(&dir.join("e4")),
        ],
        &["not a weights.json"],
    );
    fails_with(
        &[
            "pitch",
            "eval",
            "--demos",
            s(&d),
            "--smoothing",
            "0",
            "--out",
            s(&dir.join("e5")),
        ],
        &["--smoothing"],
    );
    fails_with(
        &[
            "pitch",
            "eval",
            "--demos",
            s(&demos(&dir.join("one"))),
            "--out",
            s(&dir.join("e6")),
        ],
        &["no test sequences"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}
