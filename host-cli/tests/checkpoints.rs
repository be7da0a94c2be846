//! Checkpoints that pass the checksum but are wrong inside are refused by name, without a
//! panic or a hang: a Q-table without actions or of the wrong shape, a trainer state that
//! cannot be (a kick-off side of 9, 2^64 - 1 steps), counts that do not add up, a DP policy
//! solved for other rules, bytes after the payload's value.

mod common;

use common::{fails_with, s, succeeds};
use soccerlab_std::checkpoint;
use soccerlab_std::grid::run::{KIND, QRun};
use soccerlab_std::grid::solve::{DpFile, KIND as DP_KIND};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn scratch(name: &str) -> PathBuf {
    common::scratch("ckpt", name)
}

fn train(dir: &Path, games: &str, extra: &[&str]) {
    let mut args = vec![
        "grid",
        "train",
        "--quiet",
        "--games",
        games,
        "--checkpoint-every",
        "100",
        "--out",
        s(dir),
    ];
    args.extend_from_slice(extra);
    succeeds(&args);
}

/// Writes `run` changed by `damage` (with a valid checksum) to `to`.
fn damaged(run: &QRun, to: &Path, damage: impl FnOnce(&mut QRun)) {
    let mut r = run.clone();
    damage(&mut r);
    checkpoint::save(to, KIND, &r).unwrap();
}

#[test]
fn q_tables_wrong_inside_are_refused_by_play_and_resume() {
    let d = scratch("qtab");
    let run_dir = d.join("run");
    train(&run_dir, "200", &[]);
    let good: QRun = checkpoint::load(&run_dir.join("qtable.slq"), KIND).unwrap();
    let q = d.join("bad.slq");
    let play = |needle: &str| {
        fails_with(
            &["grid", "play", "--left", &format!("q:{}", s(&q)), "--quiet"],
            &["bad.slq is corrupt", needle],
        );
    };
    damaged(&good, &q, |r| r.actions.clear());
    play("no actions");
    damaged(&good, &q, |r| r.actions = vec![1, 2]);
    play("are not its configuration's");
    damaged(&good, &q, |r| {
        r.values.pop();
    });
    play("values, its encoding needs");
    damaged(&good, &q, |r| r.values[7] = f32::NAN);
    play("Q-value 7 is not finite");
    damaged(&good, &q, |r| r.snapshot.kickoff = 9);
    play("kick off is 9");
    damaged(&good, &q, |r| r.blocks[0].wins += 1);
    play("do not add up");
    damaged(&good, &q, |r| r.config.alpha = -1.0);
    play("configuration is not valid");

    // Resuming a state of 2^64 - 1 steps is refused at once (it neither hangs replaying the
    // schedule nor runs).
    let ckpt = run_dir.join("qtable.slq");
    damaged(&good, &ckpt, |r| r.snapshot.steps = u64::MAX);
    let before = std::fs::read(&ckpt).unwrap();
    let t0 = Instant::now();
    fails_with(
        &[
            "grid",
            "train",
            "--quiet",
            "--games",
            "400",
            "--checkpoint-every",
            "100",
            "--resume",
            "--out",
            s(&run_dir),
        ],
        &[
            "qtable.slq is corrupt",
            "18446744073709551615 steps in 200 games",
        ],
    );
    assert!(t0.elapsed() < Duration::from_secs(20));
    assert_eq!(std::fs::read(&ckpt).unwrap(), before, "left as it was");
}

#[test]
fn dp_policies_are_refused_for_other_rules_or_when_wrong_inside() {
    let d = scratch("dp");
    let f = d.join("dp05.slq");
    succeeds(&[
        "grid",
        "solve",
        "--tackle-p",
        "0.5",
        "--eval-games",
        "0",
        "--out",
        s(&f),
    ]);
    let agent = format!("dp:{}", s(&f));
    succeeds(&[
        "grid",
        "play",
        "--left",
        &agent,
        "--tackle-p",
        "0.5",
        "--games",
        "3",
        "--quiet",
    ]);
    fails_with(
        &[
            "grid",
            "play",
            "--left",
            &agent,
            "--tackle-p",
            "0.8",
            "--quiet",
        ],
        &[
            "dp05.slq",
            "solved for tackle_p 0.5",
            "these rules have tackle_p 0.8",
        ],
    );
    fails_with(
        &[
            "grid", "play", "--left", &agent, "--preset", "gss", "--quiet",
        ],
        &["dp05.slq", "these rules have"],
    );
    let good: DpFile = checkpoint::load(&f, DP_KIND).unwrap();
    let bad = d.join("bad.slq");
    type Damage = fn(&mut DpFile);
    let cases: [(Damage, &str); 3] = [
        (|f| f.policy[3] = 7, "action 7 in state 3"),
        (
            |f| {
                f.values.pop();
            },
            "actions and",
        ),
        (|f| f.values[0] = f32::INFINITY, "not finite"),
    ];
    for (damage, needle) in cases {
        let mut x = good.clone();
        damage(&mut x);
        checkpoint::save(&bad, DP_KIND, &x).unwrap();
        fails_with(
            &[
                "grid",
                "play",
                "--left",
                &format!("dp:{}", s(&bad)),
                "--quiet",
            ],
            &["bad.slq", needle],
        );
    }
}

#[test]
fn bytes_after_the_payloads_value_are_refused_even_under_a_valid_checksum() {
    let d = scratch("trailing");
    let run_dir = d.join("run");
    train(&run_dir, "100", &[]);
    let q = run_dir.join("qtable.slq");
    let good = std::fs::read(&q).unwrap();
    // Rebuild the frame around the payload and four more bytes, with a fresh checksum.
    let head = 4 + 2 + 4 + 8;
    let mut payload = good[head..good.len() - 8].to_vec();
    payload.extend_from_slice(b"more");
    let mut bytes = good[..10].to_vec();
    bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&payload);
    let mut h = soccerlab_core::trace::Fnv64::new();
    h.write(&payload);
    bytes.extend_from_slice(&h.finish().to_le_bytes());
    let bad = d.join("bad.slq");
    std::fs::write(&bad, &bytes).unwrap();
    fails_with(
        &[
            "grid",
            "play",
            "--left",
            &format!("q:{}", s(&bad)),
            "--quiet",
        ],
        &[
            "bad.slq is corrupt",
            "4 bytes inside the payload after its value",
        ],
    );
}
