//! Helpers shared by the command-line behaviour tests: run the built `soccerlab`, check that
//! it succeeds, or that it fails cleanly with a message naming the problem.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the `soccerlab` binary of this build.
pub fn soccerlab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_soccerlab"))
        .args(args)
        .output()
        .expect("runs")
}

/// Runs it, asserts success, returns standard output.
pub fn succeeds(args: &[&str]) -> String {
    let out = soccerlab(args);
    assert!(
        out.status.success(),
        "{args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Runs it and asserts a clean refusal: exit code 1 (refused input) or 2 (usage error, clap),
/// every needle in the message, no panic.
pub fn fails_with(args: &[&str], needles: &[&str]) {
    let out = soccerlab(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} should fail");
    assert!(matches!(out.status.code(), Some(1 | 2)), "{args:?}: {err}");
    for needle in needles {
        assert!(
            err.contains(needle),
            "{args:?}: expected {needle:?} in:\n{err}"
        );
    }
    assert!(!err.contains("panicked"), "{args:?} panicked:\n{err}");
}

/// A fresh scratch folder for one test.
pub fn scratch(prefix: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("soccerlab-{prefix}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A path as `&str` (test paths are UTF-8).
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}
