//! `soccerlab pitch` from the outside, on one real game of the GRF built-in data set
//! (`../shared/data/grf-builtin` beside the workspace): the demonstration set has exactly the
//! game's rows of `sequences.csv`, whether the sequences come from the events rule, from the
//! index or from three explicit files; the set, the summary, the figures, the shot grid and
//! the feature expectations are written; bad input is refused with a message naming it.

mod common;

use common::{fails_with, s, succeeds};
use soccerlab_cli::pitch::demos;
use std::path::{Path, PathBuf};

const GAME: u32 = 2;

fn shared() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/grf-builtin")
}

fn scratch(name: &str) -> PathBuf {
    common::scratch("pitch", name)
}

/// Copies the game's folder into `dir/Game_N`; with `index`, also its rows of sequences.csv
/// (and games.csv, which marks the GRF data set).
fn copy_game(dir: &Path, index: bool) -> PathBuf {
    let name = format!("Game_{GAME}");
    let to = dir.join(&name);
    std::fs::create_dir_all(&to).unwrap();
    for e in std::fs::read_dir(shared().join(&name)).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
    }
    if index {
        let text = std::fs::read_to_string(shared().join("sequences.csv")).unwrap();
        let mut lines = text.lines();
        let mut out = format!("{}\n", lines.next().unwrap());
        for l in lines.filter(|l| l.starts_with(&format!("{GAME},"))) {
            out.push_str(l);
            out.push('\n');
        }
        std::fs::write(dir.join("sequences.csv"), out).unwrap();
        std::fs::copy(shared().join("games.csv"), dir.join("games.csv")).unwrap();
    }
    to
}

/// (sequences, goals) of the game in the shared sequences.csv.
fn expected() -> (usize, usize) {
    let text = std::fs::read_to_string(shared().join("sequences.csv")).unwrap();
    let rows: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with(&format!("{GAME},")))
        .collect();
    let goals = rows
        .iter()
        .filter(|l| l.split(',').nth(9) == Some("1"))
        .count();
    (rows.len(), goals)
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn one_real_game_gives_its_sequences_from_events_index_and_explicit_files() {
    let (n, goals) = expected();
    assert!(n >= 3, "game {GAME} should have a few sequences");
    let dir = scratch("one-game");

    // 1. The events rule (no index in the folder).
    let data = dir.join("events-rule");
    let game = copy_game(&data, false);
    let out = dir.join("out-events");
    let text = succeeds(&[
        "pitch",
        "demos",
        "--data",
        s(&data),
        "--out",
        s(&out),
        "--mapping",
        "grf",
        "--trajectories",
        "2",
    ]);
    assert!(
        text.contains(&format!("demonstrations: {n} sequences from 1 games")),
        "{text}"
    );
    let sm = summary(&out);
    assert_eq!(sm["sequences"], n);
    assert_eq!(sm["goals"], goals);
    let set = demos::load(&out.join("demos.sldm")).unwrap();
    assert_eq!(set.sequences.len(), n);
    assert_eq!(set.rate_hz, 10);
    for d in &set.sequences {
        assert_eq!(
            d.steps.len(),
            ((d.shot_frame - d.recv_frame) + 1) as usize,
            "10 Hz: one step per frame"
        );
        assert_eq!(
            d.steps.last().unwrap().actions[1],
            11,
            "the shooter shoots last"
        );
        assert_eq!(d.start, d.steps[0].pos);
        // Keepers are Player1 / Player12 in the GRF data set.
        assert!(
            d.defenders[7] == "Player1" || d.defenders[7] == "Player12",
            "{:?}",
            d.defenders
        );
        assert!(
            d.steps
                .iter()
                .flat_map(|s| s.pos.attackers.iter().chain(&s.pos.defenders))
                .all(|p| p[0].abs() <= 1.1 && p[1].abs() <= 0.5)
        );
        assert!(!d.test, "one game is game 0 of the split: train");
    }
    for f in [
        "config.json",
        "summary.txt",
        "sequences.csv",
        "shot_grid.csv",
        "heatmap_onball.png",
        "heatmap_defenders.csv",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let png = std::fs::read(out.join("heatmap_offball.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(
        std::fs::read_dir(out.join("trajectories")).unwrap().count(),
        2.min(n)
    );
    // The folder is not overwritten without --force.
    fails_with(
        &["pitch", "demos", "--data", s(&data), "--out", s(&out)],
        &["already holds a run"],
    );

    // 2. The index (sequences.csv rows of this game), checked against the events rule.
    let data2 = dir.join("index");
    copy_game(&data2, true);
    let out2 = dir.join("out-index");
    succeeds(&[
        "pitch",
        "demos",
        "--data",
        s(&data2),
        "--out",
        s(&out2),
        "--trajectories",
        "0",
    ]);
    let sm2 = summary(&out2);
    assert_eq!(sm2["sequences"], n);
    assert_eq!(sm2["index_check"]["matched"], n);
    assert_eq!(sm2["index_check"]["only_in_events"], 0);
    assert!(
        sm2["mapping"].as_str().unwrap().starts_with("grf"),
        "auto picks grf for the GRF data"
    );
    let mut set2 = demos::load(&out2.join("demos.sldm")).unwrap();
    // The same demonstrations, except that sequences.csv's set-piece flag also marks passes
    // later in a possession that began with the set piece.
    let mut set1 = set.clone();
    for d in set1.sequences.iter_mut().chain(set2.sequences.iter_mut()) {
        d.set_piece.clear();
    }
    assert!(
        set2.sequences == set1.sequences,
        "index and events rule give the same set"
    );

    // 3. Explicit files (a user's own game), linear mapping by default.
    let f = |suffix: &str| game.join(format!("Game_{GAME}_{suffix}.csv.gz"));
    let out3 = dir.join("out-files");
    succeeds(&[
        "pitch",
        "demos",
        "--tracking-home",
        s(&f("RawTrackingData_Home_Team")),
        "--tracking-away",
        s(&f("RawTrackingData_Away_Team")),
        "--events",
        s(&f("RawEventsData")),
        "--out",
        s(&out3),
        "--trajectories",
        "0",
    ]);
    let sm3 = summary(&out3);
    assert_eq!(sm3["sequences"], n);
    assert!(sm3["mapping"].as_str().unwrap().starts_with("linear"));

    // Feature expectations of the set.
    let fe = dir.join("features");
    let text = succeeds(&[
        "pitch",
        "features",
        "--demos",
        s(&out.join("demos.sldm")),
        "--out",
        s(&fe),
    ]);
    assert!(text.contains(&format!("all: {n} sequences")), "{text}");
    let csv = std::fs::read_to_string(fe.join("features.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 6 * 4);
    for line in csv.lines().skip(1) {
        for v in line.split(',').skip(4) {
            let v: f64 = v.parse().unwrap();
            assert!((0.0..=100.0).contains(&v), "{line}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn shot_grid_of_the_metrica_sample_events() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/metrica-events");
    let out = scratch("grid").join("grid.csv");
    let text = succeeds(&[
        "pitch",
        "shot-grid",
        "--events",
        s(&dir.join("Sample_Game_1_RawEventsData.csv")),
        s(&dir.join("Sample_Game_2_RawEventsData.csv")),
        "--out",
        s(&out),
    ]);
    assert!(
        text.contains("48 shots, 8 goals in the attacking half"),
        "{text}"
    );
    let g = soccerlab_cli::pitch::shotgrid::ShotGrid::from_csv(
        &std::fs::read_to_string(&out).unwrap(),
        "grid.csv",
    )
    .unwrap();
    assert_eq!(g.totals(), (48, 8));
    let _ = std::fs::remove_dir_all(out.parent().unwrap());
}

#[test]
fn bad_input_is_named() {
    let dir = scratch("bad");
    fails_with(
        &[
            "pitch",
            "demos",
            "--data",
            s(&dir.join("nope")),
            "--out",
            s(&dir.join("o")),
        ],
        &["nope", "is not a folder"],
    );
    fails_with(
        &[
            "pitch",
            "demos",
            "--data",
            s(&dir),
            "--out",
            s(&dir.join("o")),
        ],
        &["holds no game"],
    );
    // A game folder without its events file.
    let g = dir.join("Game_9");
    std::fs::create_dir_all(&g).unwrap();
    std::fs::write(g.join("Game_9_RawTrackingData_Home_Team.csv"), "").unwrap();
    std::fs::write(g.join("Game_9_RawTrackingData_Away_Team.csv"), "").unwrap();
    fails_with(
        &[
            "pitch",
            "demos",
            "--data",
            s(&dir),
            "--out",
            s(&dir.join("o")),
        ],
        &["Game_9", "without *_RawEventsData"],
    );
    // An empty tracking file.
    std::fs::write(g.join("Game_9_RawEventsData.csv"), "").unwrap();
    fails_with(
        &[
            "pitch",
            "demos",
            "--data",
            s(&dir),
            "--out",
            s(&dir.join("o")),
        ],
        &[
            "Game_9_RawTrackingData_Home_Team.csv line 1",
            "missing header row",
        ],
    );
    // Half the explicit files.
    fails_with(
        &["pitch", "demos", "--tracking-home", "a.csv"],
        &["--tracking-away"],
    );
    fails_with(
        &[
            "pitch",
            "features",
            "--demos",
            s(&g.join("Game_9_RawEventsData.csv")),
            "--out",
            s(&dir.join("f")),
        ],
        &["Game_9_RawEventsData.csv", "not a soccerlab checkpoint"],
    );
    fails_with(
        &["pitch", "shot-grid", "--events", s(&dir.join("none.csv"))],
        &["none.csv"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn rollouts_start_from_every_demonstration_and_are_reproducible() {
    let (n, _) = expected();
    let dir = scratch("rollout");
    let data = dir.join("data");
    copy_game(&data, false);
    let out = dir.join("out");
    succeeds(&[
        "pitch",
        "demos",
        "--data",
        s(&data),
        "--out",
        s(&out),
        "--mapping",
        "grf",
        "--trajectories",
        "0",
    ]);
    let set = out.join("demos.sldm");
    let text = succeeds(&["pitch", "rollout", "--demos", s(&set), "--policy", "replay"]);
    assert!(
        text.starts_with(&format!("{n} episodes from demonstration starts")),
        "{text}"
    );
    let counted: u32 = text
        .lines()
        .skip(1)
        .filter_map(|l| l.split_whitespace().nth(1)?.parse::<u32>().ok())
        .sum();
    assert_eq!(
        counted as usize, n,
        "every episode has one outcome:\n{text}"
    );
    assert_eq!(
        text,
        succeeds(&["pitch", "rollout", "--demos", s(&set), "--policy", "replay"])
    );
    fails_with(
        &["pitch", "rollout", "--demos", s(&set), "--policy", "wizard"],
        &["wizard", "replay, random, heuristic"],
    );
    let scripted = succeeds(&[
        "pitch",
        "rollout",
        "--demos",
        s(&set),
        "--policy",
        "heuristic",
    ]);
    assert!(
        scripted.starts_with(&format!("{n} episodes from demonstration starts"))
            && scripted.contains("policy Heuristic"),
        "{scripted}"
    );
    fails_with(
        &["pitch", "rollout", "--demos", s(&set), "--start", "kickoff"],
        &["kickoff", "reception, shot"],
    );
    // From one step before each shot, (nearly) every episode takes its shot: on all of
    // grf-builtin 1,189 of 1,192 do (the others lose the ball in that one step).
    let shots = succeeds(&["pitch", "rollout", "--demos", s(&set), "--start", "shot"]);
    let taken: usize = shots
        .split("a shot taken in ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{shots}"));
    assert!(10 * taken >= 9 * n, "{taken} of {n} shots taken:\n{shots}");
    fails_with(
        &["pitch", "rollout", "--demos", s(&dir.join("missing.sldm"))],
        &["missing.sldm"],
    );
}
