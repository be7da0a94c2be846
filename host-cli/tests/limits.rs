//! Sizes that drive memory or time are checked against a named limit before anything is
//! allocated (exit code 1, the limit named, no abort, no folder left), and input of the wrong
//! shape is refused: a configuration that is not a JSON object, a 50 MB value in one, a
//! parameter a drill does not take. The metrics a run writes have as many columns as their
//! header.

mod common;

use common::{s, soccerlab, succeeds};
use std::path::PathBuf;

fn scratch(name: &str) -> PathBuf {
    common::scratch("limits", name)
}

/// Asserts `args` exits 1, in under 60 s, without a panic or an abort, with every needle in
/// standard error.
fn refused(args: &[&str], needles: &[&str]) -> String {
    let t0 = std::time::Instant::now();
    let out = soccerlab(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "{args:?}:\n{err}");
    assert!(!err.contains("panicked"), "{args:?} panicked:\n{err}");
    assert!(
        t0.elapsed().as_secs() < 60,
        "{args:?} took {:?}",
        t0.elapsed()
    );
    for n in needles {
        assert!(err.contains(n), "{args:?}: expected {n:?} in\n{err}");
    }
    err
}

#[test]
fn sizes_above_a_limit_are_refused_by_name_before_allocating() {
    let d = scratch("sizes");
    for args in [
        &[
            "grid", "play", "--left", "dp", "--rows", "100", "--cols", "100", "--quiet",
        ][..],
        &[
            "grid", "play", "--right", "dp", "--rows", "17", "--cols", "16", "--quiet",
        ],
        &["grid", "solve", "--rows", "100", "--cols", "100"],
    ] {
        refused(args, &["MAX_DP_STATES", "states"]);
    }
    let run = d.join("run");
    let cfg = d.join("big.json");
    std::fs::write(
        &cfg,
        r#"{"rows": 100, "cols": 100, "encoding": "absolute", "games": 10}"#,
    )
    .unwrap();
    refused(
        &[
            "grid",
            "train",
            "--quiet",
            "--config",
            s(&cfg),
            "--out",
            s(&run),
        ],
        &["MAX_Q_VALUES", "200000000 states x 4 actions"],
    );
    refused(
        &[
            "grid",
            "train",
            "--quiet",
            "--opponent",
            "dp",
            "--config",
            s(&cfg),
            "--encoding",
            "relative",
            "--out",
            s(&run),
        ],
        &["MAX_DP_STATES"],
    );
    assert!(!run.exists(), "nothing written");
    refused(
        &["bench", "--seconds", "1e30"],
        &["--seconds", "MAX_BENCH_SECONDS"],
    );
    refused(
        &[
            "pen",
            "watch",
            "--ticks",
            "4294967295",
            "--out",
            s(&d.join("m.gif")),
        ],
        &["--ticks 4294967295 is above the limit"],
    );
    assert!(!d.join("m.gif").exists());
    for args in [
        &[
            "grid",
            "paper",
            "--jobs",
            "100000",
            "--games",
            "10",
            "--out",
            s(&run),
        ][..],
        &[
            "pen",
            "train",
            "--threads",
            "100000",
            "--steps",
            "10",
            "--out",
            s(&run),
        ],
    ] {
        refused(
            args,
            &["100000 is above the limit of 256 threads (MAX_THREADS)"],
        );
    }
    assert!(!run.exists(), "nothing written");
}

#[test]
fn configurations_that_are_not_json_objects_are_refused() {
    let d = scratch("config");
    let run = d.join("run");
    let cfg = d.join("c.json");
    for (text, kind) in [
        ("[]", "an array"),
        (r#"["gss", 10, 12]"#, "an array"),
        ("12", "a number"),
    ] {
        std::fs::write(&cfg, text).unwrap();
        for cmd in [&["grid", "train"][..], &["pen", "train"]] {
            let mut args = cmd.to_vec();
            args.extend(["--quiet", "--config", s(&cfg), "--out", s(&run)]);
            refused(&args, &["c.json", kind, "JSON object"]);
        }
    }
    // A 50 MB value in a configuration is echoed clipped.
    let big = format!(
        r#"{{"games": 10, "opponent": "{}"}}"#,
        "p".repeat(50_000_000)
    );
    std::fs::write(&cfg, big).unwrap();
    let err = refused(
        &[
            "grid",
            "train",
            "--quiet",
            "--config",
            s(&cfg),
            "--out",
            s(&run),
        ],
        &["c.json", "(50000000 bytes)"],
    );
    assert!(err.len() < 600, "{} bytes of message", err.len());
    assert!(!run.exists());
}

#[test]
fn a_drill_parameter_the_curriculum_does_not_take_is_refused() {
    refused(
        &[
            "pen",
            "drill",
            "--drill",
            "curriculum",
            "--par",
            "5",
            "--episodes",
            "2",
        ],
        &["--par 5 does not apply"],
    );
}

#[test]
fn grid_metrics_rows_have_the_headers_columns() {
    let d = scratch("metrics");
    let run = d.join("run");
    succeeds(&[
        "grid",
        "train",
        "--quiet",
        "--games",
        "300",
        "--out",
        s(&run),
    ]);
    let text = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert!(header.contains(&"kickoff_wins"), "{header:?}");
    let mut rows = 0;
    for l in lines {
        assert_eq!(l.split(',').count(), header.len(), "{l}");
        rows += 1;
    }
    assert_eq!(rows, 3);
}
