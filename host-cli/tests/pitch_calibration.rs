//! The pitch environment against GRF's own play, on the whole demonstration set
//! (`../shared/data/grf-builtin`, 260 games, 1,192 assist → shot sequences).
//!
//! `soccerlab pitch rollout` replays the demonstrations' inferred actions in the environment
//! and prints, next to each of its figures, GRF's figure for the same sequences. Two
//! checks, with the tolerances stated here:
//!
//! - **Shots** (`--start shot`: one step before each demonstration's shot, so that approach
//!   play does not matter): the shares of goals, saves and shots off target each within
//!   6 / 6 / 9 percentage points of GRF's on the same 1,192 shots (GRF: 32.6 / 24.4 /
//!   40.4 %; a binomial share of 1,192 has a standard error of at most 1.5 points, the rest
//!   of the tolerance is model error we accept), and blocks plus anything else at most 6 %.
//! - **Pressure** (`--start reception`, the whole sequence): the distance from the carrier
//!   to his nearest defender, p10 within 25 % and median within 30 % of GRF's on the same
//!   steps (GRF 1.36 / 3.12 m; here 1.53 / 2.34 m: a fixed pressing gap gives a narrower
//!   distribution than GRF's, whose pressers engage and hold off), and the share of
//!   sequences lost to tackles between half and twice what the calibrated hazard applied
//!   to the demonstrations' own paths predicts (6.0 %; here 6.6 %). The demonstrations
//!   never lose the ball, being selected for reaching a shot, so that prediction is the
//!   fair comparison.
//!
//! The goal rate of whole-sequence replays (26 %, GRF 32.6 %) is reported by the command,
//! not asserted: open-loop replay of inferred actions drifts from the demonstration.

mod common;

use common::{s, succeeds};
use std::path::{Path, PathBuf};

fn shared() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/grf-builtin")
}

/// `name a / b %` pairs of the "ends" line: (this env, GRF) per outcome.
fn ends(text: &str) -> Vec<(String, f64, f64)> {
    let line = text
        .lines()
        .find_map(|l| l.split_once("ends, this env / GRF on the same sequences: "))
        .unwrap_or_else(|| panic!("no ends line in:\n{text}"))
        .1;
    line.split(", ")
        .map(|part| {
            let w: Vec<&str> = part.split_whitespace().collect();
            assert_eq!(w.len(), 5, "{part}");
            (
                w[0].to_string(),
                w[1].parse().unwrap(),
                w[3].parse().unwrap(),
            )
        })
        .collect()
}

/// The number after `key` in the line that contains `key`.
fn number_after(text: &str, line_has: &str, key: &str) -> f64 {
    let line = text.lines().find(|l| l.contains(line_has)).unwrap();
    let rest = &line[line.find(key).unwrap() + key.len()..];
    rest.split_whitespace().next().unwrap().parse().unwrap()
}

#[test]
fn replayed_demonstrations_end_like_grf() {
    let dir = common::scratch("pitch", "calibration");
    succeeds(&[
        "pitch",
        "demos",
        "--data",
        s(&shared()),
        "--out",
        s(&dir),
        "--trajectories",
        "0",
    ]);
    let set = dir.join("demos.sldm");

    let shots = succeeds(&["pitch", "rollout", "--demos", s(&set), "--start", "shot"]);
    let e = ends(&shots);
    let get = |name: &str| e.iter().find(|x| x.0 == name).unwrap().clone();
    for (name, tol) in [("goal", 6.0), ("save", 6.0), ("out", 9.0)] {
        let (_, ours, grf) = get(name);
        assert!(
            (ours - grf).abs() <= tol,
            "{name}: {ours} % here, {grf} % in GRF (tolerance {tol}):\n{shots}"
        );
    }
    let rest = get("block").1 + get("other").1;
    assert!(rest <= 6.0, "blocks and other ends {rest} %:\n{shots}");

    let whole = succeeds(&["pitch", "rollout", "--demos", s(&set)]);
    let line = whole
        .lines()
        .find(|l| l.contains("nearest defender to the carrier"))
        .unwrap();
    let quantiles = |after: &str| -> Vec<f64> {
        line.split(after)
            .nth(1)
            .unwrap()
            .split(" / ")
            .take(3)
            .map(|v| {
                v.split_whitespace()
                    .next()
                    .unwrap()
                    .trim_end_matches(',')
                    .parse()
                    .unwrap()
            })
            .collect()
    };
    let (here, grf) = (quantiles("this env "), quantiles("(same steps) "));
    for (k, what, tol) in [(0, "p10", 0.25), (1, "median", 0.30)] {
        assert!(
            (here[k] - grf[k]).abs() <= tol * grf[k],
            "carrier's nearest defender, {what} {} m here, {} m in GRF:\n{whole}",
            here[k],
            grf[k]
        );
    }
    let tackles = number_after(&whole, "by tackle", "by tackle");
    let n = number_after(&whole, "episodes from demonstration starts", "");
    let predicted = number_after(&whole, "the tackle hazard on the", "before the shot in") / 100.0;
    assert!(
        (0.5 * predicted * n..=2.0 * predicted * n).contains(&tackles),
        "{tackles} of {n} sequences lost to tackles, {predicted} predicted:\n{whole}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
