//! The output rule (`soccerlab_std::fsutil::Outputs`) from the outside, command by command:
//! an existing output file or a folder that holds files is refused with exit code 1 and a
//! message naming the path and `--force`; `--force` replaces it; an output that is an input
//! is refused even with `--force` and the input is left as it was; `--resume --force` is
//! refused; a failed run leaves no folder behind; a dead writer's temporary file goes with
//! the next write of the same file.

mod common;

use common::{s, soccerlab, succeeds};
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    common::scratch("outputs", name)
}

/// Asserts `args` exits 1 without a panic, with every needle in standard error; returns it.
fn refused(args: &[&str], needles: &[&str]) -> String {
    let out = soccerlab(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "{args:?}:\n{err}");
    assert!(!err.contains("panicked"), "{args:?} panicked:\n{err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: expected {n:?} in\n{err}");
    }
    err
}

/// Asserts that an existing `file` is refused by `args` (and left unchanged), then that the
/// same command with `--force` replaces it.
fn file_needs_force(args: &[&str], file: &Path) {
    std::fs::write(file, "precious").unwrap();
    refused(args, &[s(file), "already exists", "--force"]);
    assert_eq!(
        std::fs::read_to_string(file).unwrap(),
        "precious",
        "{args:?}"
    );
    let mut forced = args.to_vec();
    forced.push("--force");
    succeeds(&forced);
    assert_ne!(std::fs::read(file).unwrap(), b"precious", "{forced:?}");
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn existing_output_files_are_replaced_only_with_force() {
    let d = scratch("files");
    let dp = d.join("dp.slq");
    file_needs_force(
        &["grid", "solve", "--eval-games", "0", "--out", s(&dp)],
        &dp,
    );

    let gif = d.join("m.gif");
    let svg = d.join("m.svg");
    let slpt = d.join("m.slpt");
    let watch = |extra: &[&str]| -> Vec<String> {
        let mut a: Vec<String> = ["pen", "watch", "--ticks", "20", "--out", s(&gif)]
            .iter()
            .map(|x| x.to_string())
            .collect();
        a.extend(extra.iter().map(|x| x.to_string()));
        a
    };
    let v = watch(&[]);
    file_needs_force(&v.iter().map(String::as_str).collect::<Vec<_>>(), &gif);
    for (flag, f) in [("--svg", &svg), ("--trajectory", &slpt)] {
        let _ = std::fs::remove_file(&gif);
        let v = watch(&[flag, s(f)]);
        file_needs_force(&v.iter().map(String::as_str).collect::<Vec<_>>(), f);
    }
    // Two outputs on one path, even with --force.
    let v = watch(&["--svg", s(&gif), "--force"]);
    refused(
        &v.iter().map(String::as_str).collect::<Vec<_>>(),
        &["--out already writes", s(&gif)],
    );

    let replay = d.join("r.gif");
    file_needs_force(&["pen", "replay", s(&slpt), "--out", s(&replay)], &replay);

    let json = d.join("bench.json");
    file_needs_force(
        &[
            "bench",
            "--only",
            "grid",
            "--seconds",
            "0.01",
            "--games",
            "10",
            "--json",
            s(&json),
        ],
        &json,
    );

    let events = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/data/grf-builtin/Game_2/Game_2_RawEventsData.csv");
    if events.exists() {
        let csv = d.join("grid.csv");
        file_needs_force(
            &[
                "pitch",
                "shot-grid",
                "--events",
                s(&events),
                "--out",
                s(&csv),
            ],
            &csv,
        );
    }
}

#[test]
fn an_output_that_is_an_input_is_refused_even_with_force() {
    let d = scratch("inputs");
    let slpt = d.join("m.slpt");
    succeeds(&[
        "pen",
        "watch",
        "--ticks",
        "20",
        "--out",
        s(&d.join("m.gif")),
        "--trajectory",
        s(&slpt),
    ]);
    let before = std::fs::read(&slpt).unwrap();
    // The same file, spelled another way.
    let other = d.join(".").join("m.slpt");
    for args in [
        &["pen", "replay", s(&slpt), "--out", s(&slpt), "--force"][..],
        &[
            "pen",
            "replay",
            s(&slpt),
            "--out",
            s(&d.join("r.gif")),
            "--svg",
            s(&other),
            "--force",
        ],
    ] {
        refused(args, &["is also an input", "even with --force"]);
        assert_eq!(std::fs::read(&slpt).unwrap(), before, "{args:?}");
    }

    // A run folder that holds the run's own configuration file.
    let run = d.join("run");
    std::fs::create_dir_all(&run).unwrap();
    let cfg = run.join("my.json");
    std::fs::write(&cfg, "{\"games\": 100}").unwrap();
    refused(
        &[
            "grid",
            "train",
            "--quiet",
            "--config",
            s(&cfg),
            "--out",
            s(&run),
            "--force",
        ],
        &["holds an input", "my.json"],
    );
    assert_eq!(files_in(&run), ["my.json"]);

    let events = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/data/grf-builtin/Game_2/Game_2_RawEventsData.csv");
    if events.exists() {
        let copy = d.join("events.csv");
        std::fs::copy(&events, &copy).unwrap();
        let before = std::fs::read(&copy).unwrap();
        refused(
            &[
                "pitch",
                "shot-grid",
                "--events",
                s(&copy),
                "--out",
                s(&copy),
                "--force",
            ],
            &["is also an input"],
        );
        assert_eq!(std::fs::read(&copy).unwrap(), before);
    }
}

#[test]
fn run_folders_that_hold_files_are_refused_without_force() {
    let d = scratch("folders");
    // A paper set has no config.json at its top: it is still refused.
    let set = d.join("gp");
    succeeds(&[
        "grid",
        "paper",
        "--games",
        "100",
        "--jobs",
        "1",
        "--out",
        s(&set),
    ]);
    let report = std::fs::read(set.join("report.md")).unwrap();
    // Each run of the set keeps its table, which plays (the README's example).
    let q = set.join("vs-hc-tackle08").join("qtable.slq");
    succeeds(&[
        "grid",
        "play",
        "--left",
        &format!("q:{}", s(&q)),
        "--right",
        "hc",
        "--games",
        "3",
        "--quiet",
    ]);
    let err = refused(
        &[
            "grid",
            "paper",
            "--games",
            "200",
            "--seed",
            "5",
            "--out",
            s(&set),
        ],
        &[s(&set), "already holds files", "--force"],
    );
    assert!(
        !err.contains("--resume"),
        "grid paper has no --resume:\n{err}"
    );
    assert_eq!(std::fs::read(set.join("report.md")).unwrap(), report);

    // grid train into a folder without config.json (here: the paper set's top).
    let top_files = files_in(&set);
    refused(
        &[
            "grid",
            "train",
            "--quiet",
            "--games",
            "100",
            "--out",
            s(&set),
        ],
        &["already holds files", "--resume", "--force"],
    );
    assert_eq!(files_in(&set), top_files);

    // pitch features into a grid run's folder.
    let run = set.join("vs-hc");
    let run_files = files_in(&run);
    refused(
        &[
            "pitch",
            "features",
            "--demos",
            s(&d.join("none.sldm")),
            "--out",
            s(&run),
        ],
        &["none.sldm"],
    );
    assert_eq!(files_in(&run), run_files);

    // --resume with --force: refused (clap: conflicting flags, exit 2), nothing touched.
    let t = d.join("t");
    succeeds(&["grid", "train", "--quiet", "--games", "100", "--out", s(&t)]);
    let before = std::fs::read(t.join("qtable.slq")).unwrap();
    for cmd in [&["grid", "train"][..], &["pen", "train"]] {
        let mut args = cmd.to_vec();
        args.extend(["--resume", "--force", "--out", s(&t)]);
        let out = soccerlab(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("--resume") && err.contains("--force"), "{err}");
    }
    assert_eq!(std::fs::read(t.join("qtable.slq")).unwrap(), before);

    // An empty folder is not a run: it is used.
    let empty = d.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    succeeds(&[
        "grid",
        "train",
        "--quiet",
        "--games",
        "100",
        "--out",
        s(&empty),
    ]);
    assert!(empty.join("qtable.slq").exists());
}

#[test]
fn a_failed_run_leaves_no_folder_and_a_killed_run_is_resumable() {
    let d = scratch("failed");
    // A game whose files have the right names and the wrong contents: pitch demos fails
    // after preparing its folder.
    let data = d.join("data");
    let game = data.join("Game_1");
    std::fs::create_dir_all(&game).unwrap();
    for f in [
        "Game_1_RawTrackingData_Home_Team.csv",
        "Game_1_RawTrackingData_Away_Team.csv",
        "Game_1_RawEventsData.csv",
    ] {
        std::fs::write(game.join(f), "not,a\nmetrica,file\n").unwrap();
    }
    let out = d.join("nested").join("demos");
    refused(
        &["pitch", "demos", "--data", s(&data), "--out", s(&out)],
        &[],
    );
    assert!(
        !d.join("nested").exists(),
        "the folders it created are removed"
    );
    // An empty folder it found stays, and empty.
    std::fs::create_dir_all(&out).unwrap();
    refused(
        &["pitch", "demos", "--data", s(&data), "--out", s(&out)],
        &[],
    );
    assert!(out.is_dir());
    assert!(files_in(&out).is_empty(), "{:?}", files_in(&out));

    // A grid run killed before its first checkpoint: the game-0 checkpoint is written before
    // config.json, so once the folder shows a run, --resume continues it, bit for bit.
    let (a, b) = (d.join("a"), d.join("b"));
    let train = |dir: &Path, games: &str, every: &str, extra: &[&str]| {
        let mut args = vec![
            "grid",
            "train",
            "--quiet",
            "--games",
            games,
            "--checkpoint-every",
            every,
            "--out",
            s(dir),
        ];
        args.extend_from_slice(extra);
        args.iter().map(|x| x.to_string()).collect::<Vec<_>>()
    };
    succeeds(
        &train(&a, "300", "100", &[])
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_soccerlab"))
        .args(train(&b, "100000000", "100000000", &[]))
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while !b.join("config.json").exists() {
        assert!(t0.elapsed().as_secs() < 60, "the run never started");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    succeeds(
        &train(&b, "300", "100", &["--resume"])
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    assert_eq!(
        std::fs::read(b.join("qtable.slq")).unwrap(),
        std::fs::read(a.join("qtable.slq")).unwrap()
    );
}

#[test]
fn a_dead_writers_temporary_file_goes_with_the_next_write() {
    let d = scratch("stale");
    let gif = d.join("m.gif");
    let mut child = std::process::Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    let stale = d.join(format!("m.gif.{dead}-3.tmp"));
    std::fs::write(&stale, "half a gif").unwrap();
    succeeds(&["pen", "watch", "--ticks", "20", "--out", s(&gif)]);
    assert!(!stale.exists(), "{:?}", files_in(&d));
    assert_eq!(files_in(&d), ["m.gif"]);
}

#[test]
fn pitch_demos_on_an_existing_folder_names_force_not_resume() {
    let d = scratch("demos");
    let out = d.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("summary.txt"), "old").unwrap();
    let err = refused(&["pitch", "demos", "--data", s(&d), "--out", s(&out)], &[]);
    // The data folder holds no game: that is refused first; with a game, the folder is.
    assert!(!err.contains("--resume"), "{err}");
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/grf-builtin");
    if data.exists() {
        let err = refused(
            &[
                "pitch",
                "demos",
                "--data",
                s(&data.join("Game_2")),
                "--out",
                s(&out),
            ],
            &["already holds files", "summary.txt", "--force"],
        );
        assert!(
            !err.contains("--resume"),
            "pitch demos has no --resume:\n{err}"
        );
        assert_eq!(
            std::fs::read_to_string(out.join("summary.txt")).unwrap(),
            "old"
        );
    }
}

/// Names in `dir` that a staged writer leaves while it runs (`.NAME.PID-N.staging`, or
/// `.replaced` during a commit).
fn staging_leftovers(dir: &Path) -> Vec<String> {
    files_in(dir)
        .into_iter()
        .filter(|n| n.ends_with(".staging") || n.ends_with(".replaced"))
        .collect()
}

#[test]
fn outputs_that_cannot_resume_appear_whole_or_not_at_all() {
    let d = scratch("staged");
    let set = d.join("gp");
    let paper = |games: &str, extra: &[&str]| {
        let mut a = vec![
            "grid",
            "paper",
            "--jobs",
            "1",
            "--games",
            games,
            "--out",
            s(&set),
        ];
        a.extend_from_slice(extra);
        a.iter().map(|x| x.to_string()).collect::<Vec<_>>()
    };
    let run = |v: Vec<String>| succeeds(&v.iter().map(String::as_str).collect::<Vec<_>>());
    run(paper("100", &[]));
    // A file of the old set the new one does not write, in the top folder and in a run's.
    std::fs::write(set.join("stale.txt"), "old").unwrap();
    std::fs::write(set.join("vs-hc").join("stale.png"), "old").unwrap();
    let report = std::fs::read(set.join("report.md")).unwrap();

    // A forced run that is killed: the old set is as it was, no half-written one anywhere.
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_soccerlab"))
        .args(paper("100000000", &["--force"]))
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while staging_leftovers(&d).is_empty() {
        assert!(t0.elapsed().as_secs() < 60, "the run never started");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    std::thread::sleep(std::time::Duration::from_millis(200));
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(std::fs::read(set.join("report.md")).unwrap(), report);
    assert!(set.join("stale.txt").exists() && set.join("vs-hc/stale.png").exists());
    assert!(
        !staging_leftovers(&d).is_empty(),
        "the killed run's staging folder"
    );

    // A complete forced run: the new set whole, no stale file of the old one, and the
    // killed run's staging folder is gone.
    run(paper("200", &["--force"]));
    assert!(!set.join("stale.txt").exists(), "{:?}", files_in(&set));
    assert!(!set.join("vs-hc/stale.png").exists());
    assert_ne!(std::fs::read(set.join("report.md")).unwrap(), report);
    assert!(set.join("vs-hc-tackle08/qtable.slq").exists());
    assert_eq!(files_in(&d), ["gp"], "no staging folder left");

    // pitch demos failing on bad data with --force: the old folder is left as it was.
    let data = d.join("data");
    let game = data.join("Game_1");
    std::fs::create_dir_all(&game).unwrap();
    for f in [
        "Game_1_RawTrackingData_Home_Team.csv",
        "Game_1_RawTrackingData_Away_Team.csv",
        "Game_1_RawEventsData.csv",
    ] {
        std::fs::write(game.join(f), "not,a\nmetrica,file\n").unwrap();
    }
    let demos = d.join("demos");
    std::fs::create_dir_all(&demos).unwrap();
    std::fs::write(demos.join("demos.sldm"), "the last good set").unwrap();
    refused(
        &[
            "pitch",
            "demos",
            "--data",
            s(&data),
            "--out",
            s(&demos),
            "--force",
        ],
        &[],
    );
    assert_eq!(files_in(&demos), ["demos.sldm"]);
    assert_eq!(
        std::fs::read_to_string(demos.join("demos.sldm")).unwrap(),
        "the last good set"
    );
    assert!(staging_leftovers(&d).is_empty(), "{:?}", files_in(&d));
}

#[test]
fn a_training_run_started_over_with_force_keeps_no_file_of_the_old_run() {
    let d = scratch("start-over");
    let run = d.join("run");
    let train = |games: &str, force: bool| {
        let mut a = vec![
            "grid",
            "train",
            "--quiet",
            "--games",
            games,
            "--out",
            s(&run),
        ];
        if force {
            a.push("--force");
        }
        succeeds(&a);
    };
    train("300", false);
    std::fs::write(run.join("stale.png"), "old").unwrap();
    train("100", true);
    assert!(!run.join("stale.png").exists(), "{:?}", files_in(&run));
    assert!(run.join("qtable.slq").exists() && run.join("config.json").exists());
}
