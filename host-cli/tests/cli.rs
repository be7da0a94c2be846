//! Behaviour of the `soccerlab` command from the outside: bad input is refused with a
//! message that names the problem, nothing is overwritten, runs resume bit for bit, and
//! results do not depend on the number of worker threads.

mod common;

use common::{s, soccerlab};
use std::path::{Path, PathBuf};
use std::process::Output;

fn fails_with(args: &[&str], needle: &str) {
    common::fails_with(args, &[needle]);
}

fn scratch(name: &str) -> PathBuf {
    common::scratch("cli", name)
}

/// Runs `soccerlab args`, asserts it exits with `code` and did not panic, returns standard
/// error.
fn refused(args: &[&str], code: i32) -> String {
    let out = soccerlab(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    let shown: Vec<String> = args.iter().map(|a| soccerlab_std::clip(a)).collect();
    assert_eq!(out.status.code(), Some(code), "{shown:?}:\n{err}");
    assert!(!err.contains("panicked"), "{shown:?} panicked:\n{err}");
    err
}

#[test]
fn exit_status_is_0_for_help_2_for_usage_errors_1_for_failed_work() {
    // 0: help and version, on standard output.
    for args in [
        &["--help"][..],
        &["-h"],
        &["grid", "train", "--help"],
        &["help", "pen"],
    ] {
        let out = soccerlab(args);
        assert_eq!(out.status.code(), Some(0), "{args:?}");
        assert!(String::from_utf8_lossy(&out.stdout).contains("Usage: soccerlab"));
    }
    let top = String::from_utf8(soccerlab(&["--help"]).stdout).unwrap();
    assert!(
        top.contains("Exit status:") && top.contains("2  usage error"),
        "{top}"
    );
    let out = soccerlab(&["--version"]);
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("soccerlab "));

    // 2: the command line is refused by the parser (clap's message).
    let d = scratch("exit-status");
    let run = d.join("run");
    for (args, needle) in [
        (
            &["grid", "train", "--bogus", "--out", s(&run)][..],
            "unexpected argument '--bogus' found",
        ),
        (
            &["grid", "train", "--out"],
            "a value is required for '--out <OUT>'",
        ),
        (
            &["grid", "train", "--games", "many", "--out", s(&run)],
            "invalid value 'many' for '--games <GAMES>'",
        ),
        (
            &["grid", "play", "--left", "wizard", "--quiet"],
            "unknown agent \"wizard\"",
        ),
        (&["grid", "train"], "the following required arguments"),
        (&["chess"], "unrecognized subcommand 'chess'"),
        (&[], "Usage: soccerlab <COMMAND>"),
    ] {
        let err = refused(args, 2);
        assert!(
            err.contains(needle),
            "{args:?}: expected {needle:?} in\n{err}"
        );
        assert!(
            err.contains("--help"),
            "{args:?}: clap points to --help\n{err}"
        );
    }

    // 1: the command line parsed, the work failed (one `error:` line naming the problem).
    let missing = d.join("missing.json");
    let slpt = d.join("missing.slpt");
    let sldm = d.join("missing.sldm");
    for (args, needle) in [
        (
            &["grid", "train", "--config", s(&missing), "--out", s(&run)][..],
            "missing.json",
        ),
        (&["pen", "replay", s(&slpt)], "missing.slpt"),
        (
            &["pitch", "features", "--demos", s(&sldm), "--out", s(&d)],
            "missing.sldm",
        ),
        (
            &["grid", "play", "--preset", "nope", "--quiet"],
            "unknown grid preset",
        ),
        (
            &["pen", "watch", "--every", "0"],
            "--every must be at least 1",
        ),
    ] {
        let err = refused(args, 1);
        assert!(err.starts_with("error: "), "{args:?}:\n{err}");
        assert!(
            err.contains(needle),
            "{args:?}: expected {needle:?} in\n{err}"
        );
        assert!(!err.contains("Usage:"), "{args:?}:\n{err}");
    }
    assert!(!run.exists(), "no run folder for a refused command");
}

#[test]
fn a_closed_standard_output_stops_the_command_quietly_with_1() {
    use std::io::Read;
    // Enough frames to fill the pipe: the command is still printing when the reader goes.
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_soccerlab"))
        .args(["grid", "play", "--games", "2000", "--delay-ms", "0"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 16];
    child.stdout.take().unwrap().read_exact(&mut first).unwrap();
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.is_empty(), "no panic, no message:\n{err}");
}

#[test]
fn echoed_user_strings_are_clipped_to_64_characters_and_a_byte_count() {
    // One argument is at most 128 KiB on Linux (MAX_ARG_STRLEN), so the command line carries
    // 100,000 bytes; the 50 MB name arrives through a configuration file below.
    let long = "x".repeat(100_000);
    let flag = format!("--{long}");
    let (long, flag) = (long.as_str(), flag.as_str());
    let d = scratch("clip");
    let run = d.join("run");
    let events = d.join("events.csv");
    for (args, code, needle, bytes) in [
        (
            &["grid", "train", "--preset", long, "--out", s(&run)][..],
            1,
            "unknown grid preset",
            100_000,
        ),
        (
            &["grid", "solve", "--preset", long],
            1,
            "unknown grid preset",
            100_000,
        ),
        (
            &["grid", "play", "--left", long, "--quiet"],
            2,
            "unknown agent",
            100_000,
        ),
        (
            &["grid", "train", "--opponent", long, "--out", s(&run)],
            2,
            "unknown opponent",
            100_000,
        ),
        (
            &["pen", "match", "--red", long],
            2,
            "unknown pen agent",
            100_000,
        ),
        (
            &["pen", "match", "--preset", long],
            2,
            "unknown pen preset",
            100_000,
        ),
        (
            &["pen", "drill", "--drill", long],
            1,
            "unknown drill",
            100_000,
        ),
        (
            &[
                "pitch",
                "shot-grid",
                "--events",
                s(&events),
                "--mapping",
                long,
            ],
            2,
            "unknown mapping",
            100_000,
        ),
        (&["bench", "--only", long], 2, "possible values", 100_000),
        (
            &["grid", "train", "--out", s(&run), flag],
            2,
            "unexpected argument",
            100_002,
        ),
        (&["pen", "replay", "a.slpt", flag], 2, "as a value", 100_002),
        (&[long], 2, "unrecognized subcommand", 100_000),
    ] {
        let err = refused(args, code);
        let shown: Vec<String> = args.iter().map(|a| soccerlab_std::clip(a)).collect();
        assert!(err.len() < 600, "{shown:?}: {} bytes of message", err.len());
        assert!(
            err.contains(needle),
            "{shown:?}: expected {needle:?} in\n{err}"
        );
        assert!(
            err.contains(&format!("... ({bytes} bytes)")),
            "{shown:?}: the byte count\n{err}"
        );
        let echoed = args.iter().find(|a| a.len() > 64).unwrap();
        assert!(
            err.contains(&soccerlab_std::clip(echoed)),
            "{shown:?}: its first 64 characters\n{err}"
        );
    }

    // 50 MB of preset name, from the run configuration.
    let big = "p".repeat(50 << 20);
    let cfg = d.join("big.json");
    std::fs::write(&cfg, format!("{{\"preset\": \"{big}\"}}")).unwrap();
    drop(big);
    let err = refused(&["grid", "train", "--config", s(&cfg), "--out", s(&run)], 1);
    assert!(err.len() < 600, "{} bytes of message", err.len());
    assert!(
        err.contains("unknown grid preset") && err.contains("... (52428800 bytes)"),
        "{err}"
    );
    assert!(!run.exists(), "no run folder for a refused configuration");
}

#[test]
fn unknown_preset_is_named() {
    let d = scratch("preset");
    fails_with(
        &[
            "grid",
            "train",
            "--preset",
            "littman",
            "--out",
            s(&d.join("r")),
        ],
        "unknown grid preset",
    );
    fails_with(
        &["grid", "play", "--preset", "nope", "--quiet"],
        "unknown grid preset",
    );
    assert!(
        !d.join("r").exists(),
        "no run folder for a refused configuration"
    );
}

#[test]
fn impossible_fields_are_named() {
    fails_with(
        &["grid", "play", "--goal-width", "9", "--quiet"],
        "impossible goal",
    );
    fails_with(
        &[
            "grid",
            "play",
            "--preset",
            "gss",
            "--team-size",
            "0",
            "--quiet",
        ],
        "impossible team",
    );
    fails_with(
        &["grid", "play", "--rows", "1", "--quiet"],
        "impossible field",
    );
    let d = scratch("field");
    let cfg = d.join("bad.json");
    std::fs::write(&cfg, r#"{"goal_width": 7}"#).unwrap();
    fails_with(
        &[
            "grid",
            "train",
            "--config",
            s(&cfg),
            "--out",
            s(&d.join("r")),
        ],
        "impossible goal",
    );
    std::fs::write(&cfg, r#"{"gama": 0.3}"#).unwrap();
    fails_with(
        &[
            "grid",
            "train",
            "--config",
            s(&cfg),
            "--out",
            s(&d.join("r")),
        ],
        "gama",
    );
    std::fs::write(&cfg, "{ not json").unwrap();
    fails_with(
        &[
            "grid",
            "train",
            "--config",
            s(&cfg),
            "--out",
            s(&d.join("r")),
        ],
        "bad.json",
    );
}

#[test]
fn bad_values_and_agents_are_named() {
    let d = scratch("values");
    let r = d.join("r");
    fails_with(
        &["grid", "train", "--reward-strategy", "4", "--out", s(&r)],
        "reward strategy 4",
    );
    fails_with(
        &["grid", "train", "--tackle-p", "1.5", "--out", s(&r)],
        "tackle probability",
    );
    fails_with(
        &["grid", "train", "--opponent", "alien", "--out", s(&r)],
        "unknown opponent",
    );
    fails_with(
        &["grid", "train", "--games", "0", "--out", s(&r)],
        "--games",
    );
    fails_with(
        &["grid", "play", "--left", "wizard", "--quiet"],
        "unknown agent",
    );
    fails_with(
        &[
            "grid",
            "play",
            "--preset",
            "gss",
            "--team-size",
            "2",
            "--left",
            "dp",
            "--quiet",
        ],
        "1 v 1",
    );
}

fn train(dir: &Path, games: &str, extra: &[&str]) -> Output {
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
    soccerlab(&args)
}

#[test]
fn damaged_or_foreign_q_tables_are_refused_and_left_alone() {
    let d = scratch("qtable");
    let run = d.join("run");
    assert!(train(&run, "200", &[]).status.success());
    let q = run.join("qtable.slq");
    let good = std::fs::read(&q).unwrap();

    std::fs::write(&q, &good[..good.len() / 2]).unwrap();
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
            s(&run),
        ],
        "truncated",
    );
    assert_eq!(
        std::fs::read(&q).unwrap(),
        &good[..good.len() / 2],
        "the damaged file is not overwritten"
    );
    fails_with(
        &["grid", "play", "--left", &format!("q:{}", s(&q)), "--quiet"],
        "truncated",
    );

    std::fs::write(&q, b"\x89PNG\r\n\x1a\n0000000000000000000000").unwrap();
    fails_with(
        &["grid", "play", "--left", &format!("q:{}", s(&q)), "--quiet"],
        "not a soccerlab checkpoint",
    );

    let mut flipped = good.clone();
    let i = flipped.len() / 2;
    flipped[i] ^= 0x55;
    std::fs::write(&q, &flipped).unwrap();
    fails_with(
        &["grid", "play", "--left", &format!("q:{}", s(&q)), "--quiet"],
        "corrupt",
    );

    let dpf = d.join("policy.dp");
    assert!(
        soccerlab(&["grid", "solve", "--eval-games", "0", "--out", s(&dpf)])
            .status
            .success()
    );
    std::fs::write(&q, &good).unwrap();
    fails_with(
        &[
            "grid",
            "play",
            "--left",
            &format!("q:{}", s(&dpf)),
            "--quiet",
        ],
        "holds a DPPO checkpoint, expected QTAB",
    );
    // The intact table plays.
    assert!(
        soccerlab(&[
            "grid",
            "play",
            "--left",
            &format!("q:{}", s(&q)),
            "--games",
            "5",
            "--quiet"
        ])
        .status
        .success()
    );
}

#[test]
fn an_existing_run_is_not_overwritten_without_resume_or_force() {
    let d = scratch("exists");
    let run = d.join("run");
    assert!(train(&run, "100", &[]).status.success());
    let before = std::fs::read(run.join("metrics.csv")).unwrap();
    fails_with(
        &[
            "grid",
            "train",
            "--quiet",
            "--games",
            "100",
            "--seed",
            "9",
            "--out",
            s(&run),
        ],
        "already holds a run",
    );
    assert_eq!(std::fs::read(run.join("metrics.csv")).unwrap(), before);
    // A refused overwrite is a failure of the work, not a usage error.
    let err = refused(
        &[
            "grid",
            "train",
            "--quiet",
            "--games",
            "100",
            "--out",
            s(&run),
        ],
        1,
    );
    assert!(err.contains("already holds a run"), "{err}");
    // --resume with another configuration is refused too.
    fails_with(
        &[
            "grid",
            "train",
            "--quiet",
            "--games",
            "300",
            "--checkpoint-every",
            "100",
            "--alpha",
            "0.2",
            "--resume",
            "--out",
            s(&run),
        ],
        "configuration differs",
    );
    assert_eq!(std::fs::read(run.join("metrics.csv")).unwrap(), before);
}

#[test]
fn a_resumed_run_equals_an_uninterrupted_one_bit_for_bit() {
    let d = scratch("resume");
    let (a, b) = (d.join("a"), d.join("b"));
    assert!(train(&a, "600", &["--opponent", "dp"]).status.success());
    assert!(train(&b, "300", &["--opponent", "dp"]).status.success());
    let out = train(&b, "600", &["--opponent", "dp", "--resume"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        std::fs::read(a.join("qtable.slq")).unwrap(),
        std::fs::read(b.join("qtable.slq")).unwrap()
    );
    assert_eq!(
        std::fs::read(a.join("metrics.csv")).unwrap(),
        std::fs::read(b.join("metrics.csv")).unwrap()
    );
}

#[test]
fn the_paper_set_does_not_depend_on_the_number_of_threads() {
    let d = scratch("threads");
    for jobs in ["1", "2"] {
        let out = soccerlab(&[
            "grid",
            "paper",
            "--games",
            "300",
            "--jobs",
            jobs,
            "--out",
            s(&d.join(jobs)),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    for run in [
        "vs-self",
        "vs-hc",
        "vs-dp",
        "vs-hc-absolute",
        "vs-dp-tackle08",
    ] {
        let m1 = std::fs::read(d.join("1").join(run).join("metrics.csv")).unwrap();
        let m2 = std::fs::read(d.join("2").join(run).join("metrics.csv")).unwrap();
        assert_eq!(m1, m2, "{run}");
    }
    for png in [
        "win_prob_by_opponent.png",
        "relative_vs_absolute.png",
        "tackle_05_vs_08.png",
    ] {
        assert!(d.join("1").join(png).metadata().unwrap().len() > 1_000);
    }
}

#[test]
fn a_training_run_writes_every_promised_file() {
    let d = scratch("files");
    let run = d.join("run");
    let out = train(&run, "1000", &[]);
    assert!(out.status.success());
    for f in [
        "config.json",
        "metrics.csv",
        "table2.csv",
        "qtable.slq",
        "cumulative.png",
        "steps.png",
        "win_prob.png",
        "report.md",
    ] {
        assert!(run.join(f).exists(), "missing {f}");
    }
    let metrics = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    assert_eq!(
        metrics.lines().count(),
        11,
        "a header and one row per 100 games"
    );
    let table2 = std::fs::read_to_string(run.join("table2.csv")).unwrap();
    assert!(
        table2.lines().nth(1).unwrap().starts_with("1000,"),
        "{table2}"
    );
    let cfg: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("config.json")).unwrap()).unwrap();
    assert_eq!(cfg["alpha"].as_f64(), Some(0.05));
    assert_eq!(cfg["opponent"], "hc");
}

#[test]
fn bench_only_measures_the_named_system_and_writes_json() {
    let dir = scratch("bench-only");
    let json = dir.join("figures.json");
    let out = soccerlab(&[
        "bench",
        "--only",
        "pitch",
        "--seconds",
        "0.01",
        "--json",
        s(&json),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(
        lines.len(),
        3,
        "env, features, the features' baseline:\n{text}"
    );
    assert!(lines.iter().all(|l| l.starts_with("pitch ")), "{text}");
    let figures: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(figures.as_array().map(|a| a.len()), Some(3));
    fails_with(&["bench", "--only", "chess"], "chess");
}
