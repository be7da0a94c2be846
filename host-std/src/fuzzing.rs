//! The bodies of the fuzz targets under `fuzz/` (cargo-fuzz on nightly) and of the stable
//! test that replays their kept corpus: each takes arbitrary bytes and must return, without
//! a panic, an abort or a long loop, whatever the bytes. Errors are the expected outcome for
//! almost every input; only a panic is a finding.
//!
//! | target | what it feeds |
//! |---|---|
//! | [`checkpoint_frame`] | the raw bytes to the checkpoint reader of every kind (magic, version, kind, length, checksum) |
//! | [`checkpoint_payload`] | the bytes after a selector byte as the payload of a checkpoint of the selected kind, framed with a valid checksum so that the decoder and the semantic checks are reached, then used: Q-table runs validated and played for a game, DP policies checked against their rules, `.slpt` trajectories replayed, pen policies built, pen run states validated, demonstration sets turned into feature expectations |
//! | [`config_json`] | the bytes as a grid and a pen run configuration (JSON), validated |
//! | [`metrica_csv`] | the bytes as Metrica tracking and event CSV |

use crate::checkpoint;
use crate::grid::run::{self, QRun};
use crate::grid::solve::{self, DpFile};
use crate::pen::{policy::PolicyFile, train::RunState, trajectory};
use crate::pitch::demos::DemoSet;

/// Every checkpoint kind a file may hold, by the selector byte of [`checkpoint_payload`]
/// (the byte modulo their number).
pub const KINDS: [[u8; 4]; 6] = [
    run::KIND,
    solve::KIND,
    trajectory::KIND,
    crate::pen::policy::KIND,
    crate::pen::train::KIND,
    crate::pitch::demos::KIND,
];

/// Decodes `data` as a checkpoint of every kind.
pub fn checkpoint_frame(data: &[u8]) {
    let _ = checkpoint::decode::<QRun>(data, run::KIND, "fuzz");
    let _ = checkpoint::decode::<DpFile>(data, solve::KIND, "fuzz");
    let _ = checkpoint::decode::<trajectory::Trajectory>(data, trajectory::KIND, "fuzz");
    let _ = checkpoint::decode::<PolicyFile>(data, crate::pen::policy::KIND, "fuzz");
    let _ = checkpoint::decode::<RunState>(data, crate::pen::train::KIND, "fuzz");
    let _ = checkpoint::decode::<DemoSet>(data, crate::pitch::demos::KIND, "fuzz");
}

/// The longest game a fuzzed Q-table run is played for, in steps (its step cap otherwise).
const PLAY_STEPS: u32 = 2_000;

/// `data[0]` picks a kind ([`KINDS`]), `data[1..]` is its payload: decoded, checked and used
/// as the commands use it.
pub fn checkpoint_payload(data: &[u8]) {
    let Some((&sel, payload)) = data.split_first() else {
        return;
    };
    let kind = KINDS[sel as usize % KINDS.len()];
    let bytes = checkpoint::frame(kind, payload);
    match kind {
        run::KIND => {
            if let Ok(mut r) = checkpoint::decode::<QRun>(&bytes, kind, "fuzz")
                && r.validate().is_ok()
                && r.config.opponent != crate::grid::config::OpponentKind::Dp
                && r.config.step_cap.unwrap_or(1_000) <= PLAY_STEPS
            {
                // One more game from the stored state, as `grid train --resume` plays it.
                r.config.games = r.snapshot.games.saturating_add(1);
                let _ = run::drive(r, &mut run::Silent);
            }
        }
        solve::KIND => {
            if let Ok(f) = checkpoint::decode::<DpFile>(&bytes, kind, "fuzz") {
                let ov = crate::grid::config::Overrides {
                    rows: Some(f.field.0),
                    cols: Some(f.field.1),
                    goal_width: Some(f.field.2),
                    tackle_p: f.tackle_p,
                    ..Default::default()
                };
                if let Ok(cfg) = ov.apply(&f.preset) {
                    let _ = f.check(&cfg);
                }
            }
        }
        trajectory::KIND => {
            if let Ok(t) = checkpoint::decode::<trajectory::Trajectory>(&bytes, kind, "fuzz") {
                let _ = trajectory::replay(&t, "fuzz", 1, |_, _| {});
            }
        }
        crate::pen::policy::KIND => {
            if let Ok(p) = checkpoint::decode::<PolicyFile>(&bytes, kind, "fuzz") {
                let _ = p.net("fuzz", soccerlab_core::policy::net::Mode::Greedy);
            }
        }
        crate::pen::train::KIND => {
            if let Ok(s) = checkpoint::decode::<RunState>(&bytes, kind, "fuzz") {
                let _ = s.validate();
            }
        }
        _ => {
            if let Ok(set) = checkpoint::decode::<DemoSet>(&bytes, kind, "fuzz") {
                let _ = crate::pitch::features::all_subsets(&set, crate::pitch::features::GAMMA);
            }
        }
    }
}

/// `data` as a grid and a pen run configuration.
pub fn config_json(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(c) =
        crate::limits::json_object_text::<crate::grid::config::RunConfig>(text, "fuzz", "grid")
    {
        let _ = c.validate();
    }
    if let Ok(c) =
        crate::limits::json_object_text::<crate::pen::train::RunConfig>(text, "fuzz", "pen")
    {
        let _ = c.resolve();
    }
}

/// `data` as Metrica tracking and event CSV.
pub fn metrica_csv(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let p = std::path::Path::new("fuzz.csv");
    let _ = crate::pitch::metrica::parse_team_tracking(text, p);
    let _ = crate::pitch::metrica::parse_events(text, p);
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// Every kept input of every target (`fuzz/corpus/TARGET/`: the seeds, what the fuzzer
    /// kept, and every input that ever failed) runs through its target on stable Rust.
    #[test]
    fn the_kept_fuzz_corpus_replays_without_a_panic() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/corpus");
        type Target = fn(&[u8]);
        let targets: [(&str, Target); 4] = [
            ("checkpoint_frame", checkpoint_frame),
            ("checkpoint_payload", checkpoint_payload),
            ("config_json", config_json),
            ("metrica_csv", metrica_csv),
        ];
        for (name, target) in targets {
            let dir = root.join(name);
            let mut n = 0;
            for e in std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
                let p = e.unwrap().path();
                let bytes = std::fs::read(&p).unwrap();
                let r = std::panic::catch_unwind(|| target(&bytes));
                assert!(r.is_ok(), "{name}: {} panics", p.display());
                n += 1;
            }
            assert!(n > 0, "{name}: no corpus in {}", dir.display());
        }
    }
}
