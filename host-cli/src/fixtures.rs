//! `soccerlab fixtures bless|check`: golden trajectories on disk.
//!
//! For every scenario of `soccerlab_core::fixture` two files live in `fixtures/<env>/`:
//! `<name>.fix`, the postcard records the conformance crate replays on every CI target, and
//! `<name>.txt`, the same trajectory for people: a header with the parameters, then one line
//! per step (actions, rewards, status, digest) and a render every so often. `bless` writes
//! both on purpose; `check` regenerates both in memory and compares, naming the first
//! difference and the command that regenerates the files.

use anyhow::{Context, Result, bail};
use soccerlab_core::fixture::{self, Record, SCENARIOS, Scenario};
use soccerlab_core::trace::{self, StepRecord};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The default fixture folder: `fixtures/` at the workspace root.
pub fn default_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures")
}

fn status_text(s: u8) -> &'static str {
    match s {
        0 => "-",
        1 => "terminated",
        2 => "truncated",
        _ => "terminated+truncated",
    }
}

/// Generates a scenario: (postcard bytes, text form).
pub fn generate(s: &Scenario) -> Result<(Vec<u8>, String)> {
    let mut bytes = Vec::new();
    let mut text = String::new();
    let mut table = vec![0f32; fixture::MAX_TABLE];
    let mut renders: Vec<(u32, String)> = Vec::new();
    let mut records: Vec<StepRecord> = Vec::new();
    let mut header = None;
    let mut err: Option<anyhow::Error> = None;
    s.generate(
        &mut table,
        |rec| {
            let mut buf = [0u8; 1024];
            let r = match &rec {
                Record::Header(h) => trace::write_record(h, &mut buf).map(|b| b.to_vec()),
                Record::Step(st) => trace::write_record(*st, &mut buf).map(|b| b.to_vec()),
            };
            match r {
                Ok(b) => bytes.extend_from_slice(&b),
                Err(e) => err = Some(anyhow::anyhow!("encoding a record of {}: {e}", s.name)),
            }
            match rec {
                Record::Header(h) => header = Some(h),
                Record::Step(st) => records.push(st.clone()),
            }
        },
        |t, game| {
            let mut r = String::new();
            game.render(&mut r).ok();
            renders.push((t, r));
        },
    );
    if let Some(e) = err {
        return Err(e);
    }
    let h = header.with_context(|| format!("scenario {} produced no header", s.name))?;
    writeln!(
        text,
        "# soccerlab fixture {} (format {})",
        s.name,
        trace::FIXTURE_VERSION
    )
    .unwrap();
    writeln!(text, "# {}", s.about).unwrap();
    writeln!(
        text,
        "# seed {}  records {}  initial digest {:016x}",
        h.seed, h.steps, h.initial_digest
    )
    .unwrap();
    writeln!(text, "# regenerate: soccerlab fixtures bless").unwrap();
    let feudal = s.name.contains("-train-feudal");
    let ppo = s.name.contains("-train-ppo") || feudal;
    let ddqn = s.name.contains("-train-ddqn");
    let training = s.name.contains("-train-") && !ppo && !ddqn;
    if training {
        writeln!(text, "# one record per game: result (0 win, 1 loss, 2 draw), steps, epsilon, summed reward, Q-table digest").unwrap();
    }
    if feudal {
        writeln!(text, "# one record per update: games, wins as red, wins as blue, draws, losses; worker policy loss, value loss, entropy, manager policy loss, value loss, entropy, approx KL (both levels), grad norm, mean intrinsic reward; parameters digest").unwrap();
    } else if ppo {
        writeln!(text, "# one record per update: games, wins as red, wins as blue, draws, losses; policy loss, value loss, entropy, approx KL, clip fraction, grad norm; parameters digest").unwrap();
    }
    if ddqn {
        writeln!(text, "# one record per episode: steps, outcome (0 goal .. 5 truncated), updates, shots; mean basic return, learned return, summed losses, summed mean Q, epsilon; parameters digest").unwrap();
        writeln!(text, "# last record: projection status per attacker (0 running, 1 converged, 2 stalled, 3 cap), roll-out goals; t(1) x 4, t(2) x 4; digest of w(2)").unwrap();
    }
    let mut render_iter = renders.into_iter().peekable();
    for r in &records {
        while let Some((t, _)) = render_iter.peek() {
            if *t != r.t {
                break;
            }
            let (_, frame) = render_iter.next().unwrap();
            for line in frame.lines() {
                writeln!(text, "    {line}").unwrap();
            }
        }
        if ddqn {
            let f: Vec<String> = r
                .rewards
                .iter()
                .map(|b| format!("{:?}", f32::from_bits(*b)))
                .collect();
            let a: Vec<String> = r.actions.iter().map(|a| a.to_string()).collect();
            let what = if r.t == h.steps {
                "projection"
            } else {
                "episode"
            };
            writeln!(
                text,
                "{what} {:>3} [{}] [{}] {:016x}",
                r.t,
                a.join(" "),
                f.join(" "),
                r.digest
            )
            .unwrap();
        } else if ppo {
            let f: Vec<String> = r
                .rewards
                .iter()
                .map(|b| format!("{:?}", f32::from_bits(*b)))
                .collect();
            let a: Vec<String> = r.actions.iter().map(|a| a.to_string()).collect();
            writeln!(
                text,
                "update {:>3} games [{}] stats [{}] params {:016x}",
                r.t + 1,
                a.join(" "),
                f.join(" "),
                r.digest
            )
            .unwrap();
        } else if training {
            writeln!(
                text,
                "game {:>4} result {} steps {:>3} epsilon {:?} reward {:?} q {:016x}",
                r.t,
                r.actions[0],
                r.actions[1],
                f32::from_bits(r.rewards[0]),
                f32::from_bits(r.rewards[1]),
                r.digest
            )
            .unwrap();
        } else {
            let rewards: Vec<String> = r
                .rewards
                .iter()
                .map(|b| format!("{:?}", f32::from_bits(*b)))
                .collect();
            let actions: Vec<String> = r.actions.iter().map(|a| a.to_string()).collect();
            write!(
                text,
                "t {:>4} a [{}] r [{}] {} {:016x}",
                r.t,
                actions.join(" "),
                rewards.join(" "),
                status_text(r.status),
                r.digest
            )
            .unwrap();
            if r.reset_seed != 0 {
                write!(text, " reset {:016x}", r.reset_seed).unwrap();
            }
            text.push('\n');
        }
    }
    Ok((bytes, text))
}

fn paths(dir: &Path, s: &Scenario) -> (PathBuf, PathBuf) {
    let d = dir.join(s.env);
    (
        d.join(format!("{}.fix", s.name)),
        d.join(format!("{}.txt", s.name)),
    )
}

/// Writes every scenario's files.
pub fn bless(dir: &Path) -> Result<Vec<String>> {
    let mut written = Vec::new();
    for s in SCENARIOS {
        let (bin, txt) = paths(dir, s);
        std::fs::create_dir_all(bin.parent().unwrap())
            .with_context(|| format!("creating {}", bin.parent().unwrap().display()))?;
        let (bytes, text) = generate(s)?;
        crate::fsutil::write_atomic(&bin, &bytes)?;
        crate::fsutil::write_text(&txt, &text)?;
        written.push(format!(
            "{} ({} bytes, {} lines)",
            s.name,
            bytes.len(),
            text.lines().count()
        ));
    }
    Ok(written)
}

/// Compares every scenario with its files; the error lists every mismatch.
pub fn check(dir: &Path) -> Result<usize> {
    let mut problems = Vec::new();
    let mut table = vec![0f32; fixture::MAX_TABLE];
    for s in SCENARIOS {
        let (bin, txt) = paths(dir, s);
        let Ok(bytes) = std::fs::read(&bin) else {
            problems.push(format!("{}: missing {}", s.name, bin.display()));
            continue;
        };
        if let Err(e) = s.check(&bytes, &mut table) {
            problems.push(format!("{}: {e}", s.name));
            continue;
        }
        let (_, text) = generate(s)?;
        match std::fs::read_to_string(&txt) {
            Err(_) => problems.push(format!("{}: missing {}", s.name, txt.display())),
            Ok(stored) => {
                if stored != text {
                    let line = stored
                        .lines()
                        .zip(text.lines())
                        .position(|(a, b)| a != b)
                        .unwrap_or(stored.lines().count().min(text.lines().count()));
                    problems.push(format!(
                        "{}: text form differs from line {}",
                        s.name,
                        line + 1
                    ));
                }
            }
        }
    }
    if !problems.is_empty() {
        bail!(
            "{} of {} fixtures differ:\n  {}\nIf the rules changed on purpose, run `soccerlab fixtures bless` and commit the files with the reason.",
            problems.len(),
            SCENARIOS.len(),
            problems.join("\n  ")
        );
    }
    Ok(SCENARIOS.len())
}
