//! Every `soccerlab …` command in README.md's code blocks runs as written: the test reads
//! the README, takes each command line of its fenced blocks (the quick start's
//! `cargo run --release -p soccerlab-cli -- CMD` is `soccerlab CMD`; a shell `for` loop is
//! expanded), and runs it against this build's binary, in README order, in a scratch
//! checkout whose `../shared` is the real one (the README's commands assume both).
//!
//! Sizes are the only change (and flags that only make a command quicker or quieter:
//! `--quiet`, `--delay-ms 0`, `--threads 1`, `--split test`; the README's seed loop runs for
//! one seed): each command is listed in [`COMMANDS`] with the flags that make it quick (a
//! flag the command already has gets the new value, another is appended), or as run exactly
//! as written, or as not runnable here with the reason. A
//! command the README gains and the list lacks fails the test (add it), and so does an entry
//! the README no longer shows (remove it), so the two cannot drift apart.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// How the test runs one README command.
enum Run {
    /// Exactly as written.
    AsWritten,
    /// With these flags set (`--flag value`, or a bare `--flag`): a flag already on the
    /// command line gets the new value, another is appended.
    Smaller(&'static [&'static str]),
    /// Once with each set of flags (set as for `Smaller`), and what is left out and why.
    Parts(&'static [&'static [&'static str]], &'static str),
    /// Not runnable in a test, for the reason given.
    Not(&'static str),
}

use Run::{AsWritten, Not, Parts, Smaller};

/// Tiny PPO runs: one update of 2 copies x 64 steps on a narrow network (one hidden layer:
/// the feudal network takes one width).
const PEN_TRAIN: &[&str] = &[
    "--steps",
    "128",
    "--copies",
    "2",
    "--horizon",
    "64",
    "--hidden",
    "16",
    "--eval-games",
    "2",
    "--threads",
    "1",
];

/// The same, saving the policy at its one update (`pen elo` rates saved policies).
const PEN_TRAIN_SAVED: &[&str] = &[
    "--steps",
    "128",
    "--copies",
    "2",
    "--horizon",
    "64",
    "--hidden",
    "16",
    "--eval-games",
    "2",
    "--threads",
    "1",
    "--save-every",
    "128",
];

/// Every `soccerlab` command of the README's code blocks (comments stripped, spaces
/// collapsed; loop variables unexpanded), and how the test runs it.
const COMMANDS: &[(&str, Run)] = &[
    (
        "soccerlab demo",
        Smaller(&["--games", "100", "--jobs", "1"]),
    ),
    (
        "soccerlab grid train --opponent dp --games 100000 --out runs/vs-dp",
        Smaller(&["--games", "300", "--quiet"]),
    ),
    (
        "soccerlab grid train --config my.json --tackle-p 0.8 --out runs/x",
        Smaller(&["--quiet"]),
    ),
    (
        "soccerlab grid paper --out runs/paper --jobs 2",
        Smaller(&["--games", "100"]),
    ),
    (
        "soccerlab grid solve --preset paper --out dp.slq",
        Smaller(&["--eval-games", "20"]),
    ),
    (
        "soccerlab grid play --left q:runs/vs-dp/qtable.slq --right hc",
        Smaller(&["--delay-ms", "0"]),
    ),
    (
        "soccerlab grid play --preset gss --team-size 2 --left hc --right random --games 1000 --quiet",
        Smaller(&["--games", "100"]),
    ),
    (
        "soccerlab pen match --red atul --blue random --games 100",
        Smaller(&["--games", "4"]),
    ),
    (
        "soccerlab pen demo",
        Smaller(&["--steps", "1", "--threads", "1"]),
    ),
    (
        "soccerlab pen train --recipe tuned --out runs/pen",
        Smaller(PEN_TRAIN_SAVED),
    ),
    (
        "soccerlab pen train --recipe tuned --policy feudal --out runs/feudal",
        Smaller(PEN_TRAIN),
    ),
    (
        "soccerlab pen elo runs/pen --out runs/pen-elo",
        Smaller(&[
            "--games",
            "2",
            "--pool-games",
            "2",
            "--cap",
            "100",
            "--threads",
            "1",
        ]),
    ),
    (
        "soccerlab pen web --serve",
        Not("serves the page until stopped; tests/web.rs serves it on a free port and fetches it"),
    ),
    (
        "soccerlab pitch demos --out runs/pitch-demos",
        Smaller(&["--jobs", "1"]),
    ),
    (
        "soccerlab pitch rollout --demos runs/pitch-demos/demos.sldm",
        Smaller(&["--split", "test"]),
    ),
    (
        "soccerlab pitch demo",
        Not(
            "trains three 61-256-256-12 Q-networks at batch 500, minutes in a debug build; .ci/test runs it in release on a tiny budget",
        ),
    ),
    (
        "soccerlab pitch eval --demos runs/pitch-demos/demos.sldm --agent DDQN=runs/pitch-demo/ddqn",
        Not(
            "needs the Q-network of `pitch demo` (not run here); tests/pitch_train_cli.rs runs pitch eval on trained agents",
        ),
    ),
    ("soccerlab fixtures check", AsWritten),
    (
        "soccerlab bench",
        Parts(
            &[
                &["--only", "grid", "--seconds", "0.01", "--games", "100"],
                &["--only", "pen", "--seconds", "0.01"],
                &["--only", "pitch", "--seconds", "0.01"],
            ],
            "--only mlp and --only dqn time at least 120 whole PPO and DQN updates, 80 to 100 s each in a debug build",
        ),
    ),
    (
        "soccerlab pen watch --red atul --blue random --out match.gif --trajectory match.slpt",
        Smaller(&["--ticks", "60", "--every", "4"]),
    ),
    (
        "soccerlab pen replay match.slpt --out replay.gif",
        Smaller(&["--every", "4"]),
    ),
    (
        "soccerlab pen drill --drill shoot_left --par -0.5 --agent atul --episodes 200",
        Smaller(&["--episodes", "5"]),
    ),
    (
        "soccerlab pen train --recipe tuned --reward score --policy $p --steps 204800 --seed $s --save-every 0 --out cmp/$p-$s",
        Smaller(PEN_TRAIN),
    ),
    (
        "soccerlab pen match --red net:cmp/$p-$s --blue atul --games 100 --preset default --jitter 1 --seed 7",
        Smaller(&["--games", "2"]),
    ),
    ("soccerlab pen web --out site", AsWritten),
    (
        "soccerlab pen web --agent runs/pen --serve",
        Not("serves the page until stopped (the agent is loaded the same way by `pen web --out`)"),
    ),
    (
        "soccerlab pen web --verify game.json",
        Not("needs a game saved from the browser page; tests/web.rs verifies such records"),
    ),
];

/// Commands the README's prose quotes in full (inline code, without the `soccerlab`
/// prefix where the prose drops it), run after the code blocks, in the blocks' scratch
/// checkout: `runs/demo` is the quick start's.
const PROSE: &[(&str, Run)] = &[
    (
        "grid play --left q:runs/demo/vs-hc-tackle08/qtable.slq --right hc",
        Smaller(&["--delay-ms", "0"]),
    ),
    (
        "grid train --opponent hc --games 10000 --eps-linear-every 10 --eps-decay-every 100 --out runs/n1-10",
        Smaller(&["--games", "300", "--quiet"]),
    ),
];

/// Loop variables the test gives a shell `for` loop, where the README's values would only
/// repeat the same code path: the seed loop runs once.
const LOOP_VALUES: &[(&str, &[&str])] = &[("s", &["1"])];

/// A `soccerlab` command line of the README, with the loop variables in scope where it
/// stands.
struct Shown {
    text: String,
    vars: Vec<(String, Vec<String>)>,
}

/// The `soccerlab` commands of README.md's fenced code blocks, in order.
fn readme_commands(readme: &str) -> Vec<Shown> {
    let mut out = Vec::new();
    let mut in_block = false;
    let mut vars: Vec<(String, Vec<String>)> = Vec::new();
    for line in readme.lines() {
        if line.trim_start().starts_with("```") {
            in_block = !in_block;
            vars.clear();
            continue;
        }
        if !in_block {
            continue;
        }
        // Comments start at ` #` (no README command has a `#` of its own).
        let code = match line.find(" #") {
            Some(i) => &line[..i],
            None => line,
        };
        let code = code.trim();
        // `for V in A B C; do` (several on a line), `done`.
        let mut rest = code;
        while let Some(r) = rest.strip_prefix("for ") {
            let (head, tail) = r.split_once("; do").expect("a `for` loop on one line");
            let mut words = head.split_whitespace();
            let var = words.next().unwrap().to_string();
            assert_eq!(words.next(), Some("in"), "{line}");
            vars.push((var, words.map(str::to_string).collect()));
            rest = tail.trim();
        }
        if rest.starts_with("done") {
            vars.clear();
            continue;
        }
        let cmd = if let Some(c) = rest.strip_prefix("cargo run --release -p soccerlab-cli -- ") {
            c
        } else if let Some(c) = rest.strip_prefix("soccerlab ") {
            c
        } else {
            continue;
        };
        let text = format!(
            "soccerlab {}",
            cmd.split_whitespace().collect::<Vec<_>>().join(" ")
        );
        out.push(Shown {
            text,
            vars: vars.clone(),
        });
    }
    out
}

/// `words` with `flags` set: a flag already given gets the new value, another is appended.
fn with_flags(mut words: Vec<String>, flags: &[&str]) -> Vec<String> {
    let mut i = 0;
    while i < flags.len() {
        let flag = flags[i];
        let value = flags.get(i + 1).filter(|v| !v.starts_with("--"));
        i += 1 + usize::from(value.is_some());
        match words.iter().position(|w| w == flag) {
            Some(at) => {
                if let Some(v) = value {
                    words[at + 1] = v.to_string();
                }
            }
            None => {
                words.push(flag.to_string());
                if let Some(v) = value {
                    words.push(v.to_string());
                }
            }
        }
    }
    words
}

/// Every assignment of the loop variables (the test's values where [`LOOP_VALUES`] has
/// them), as substitution lists.
fn assignments(vars: &[(String, Vec<String>)]) -> Vec<Vec<(String, String)>> {
    let mut all = vec![Vec::new()];
    for (var, values) in vars {
        let values: Vec<String> = match LOOP_VALUES.iter().find(|(v, _)| v == var) {
            Some((_, vs)) => vs.iter().map(|v| v.to_string()).collect(),
            None => values.clone(),
        };
        all = all
            .into_iter()
            .flat_map(|a: Vec<(String, String)>| {
                values.iter().map(move |v| {
                    let mut a = a.clone();
                    a.push((var.clone(), v.clone()));
                    a
                })
            })
            .collect();
    }
    all
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[test]
fn every_command_in_the_readme_runs() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let shown = readme_commands(&readme);
    assert!(shown.len() > 20, "{} commands found", shown.len());
    for s in &shown {
        assert!(
            COMMANDS.iter().any(|(c, _)| *c == s.text),
            "README.md shows `{}`, which this test does not know: add it to COMMANDS",
            s.text
        );
    }
    for (c, _) in COMMANDS {
        assert!(
            shown.iter().any(|s| s.text == *c),
            "COMMANDS lists `{c}`, which README.md no longer shows: remove it"
        );
    }

    // A scratch checkout: the commands run in `WORK/soccerlab`, whose `../shared` is the
    // real one (demonstrations are read from ../shared/data/grf-builtin).
    let work = common::scratch("readme", "work");
    let checkout = work.join("soccerlab");
    std::fs::create_dir_all(&checkout).unwrap();
    let shared = root().join("../shared");
    let have_data = shared.join("data/grf-builtin").is_dir();
    if shared.is_dir() {
        std::os::unix::fs::symlink(shared.canonicalize().unwrap(), work.join("shared")).unwrap();
    }
    // `--config my.json` is the reader's own configuration; any small one does.
    std::fs::write(
        checkout.join("my.json"),
        "{\"games\": 200, \"opponent\": \"hc\"}\n",
    )
    .unwrap();

    for (text, _) in PROSE {
        assert!(
            readme.contains(text),
            "PROSE lists `{text}`, which README.md no longer shows: remove it"
        );
    }
    let prose = PROSE.iter().map(|(text, _)| Shown {
        text: format!("soccerlab {text}"),
        vars: Vec::new(),
    });
    let shown: Vec<Shown> = shown.into_iter().chain(prose).collect();

    let mut not_run = Vec::new();
    let t_all = Instant::now();
    let mut seen = std::collections::HashSet::new();
    for s in &shown {
        if !seen.insert((s.text.clone(), format!("{:?}", s.vars))) {
            continue; // the same command shown twice runs once
        }
        let run = &COMMANDS
            .iter()
            .map(|(c, r)| (c.to_string(), r))
            .chain(PROSE.iter().map(|(c, r)| (format!("soccerlab {c}"), r)))
            .find(|(c, _)| *c == s.text)
            .unwrap()
            .1;
        let parts: &[&[&str]] = match run {
            Not(why) => {
                not_run.push(format!("{}: {why}", s.text));
                continue;
            }
            AsWritten => &[&[]],
            Smaller(f) => std::slice::from_ref(f),
            Parts(p, left_out) => {
                not_run.push(format!("{}, in part: {left_out}", s.text));
                p
            }
        };
        if s.text.starts_with("soccerlab pitch") && !have_data {
            not_run.push(format!("{}: ../shared/data/grf-builtin is missing", s.text));
            continue;
        }
        for (a, flags) in assignments(&s.vars)
            .into_iter()
            .flat_map(|a| parts.iter().map(move |f| (a.clone(), *f)))
        {
            let mut text = s.text.clone();
            for (var, value) in &a {
                text = text.replace(&format!("${var}"), value);
            }
            let words: Vec<String> = text
                .split_whitespace()
                .skip(1)
                .map(str::to_string)
                .collect();
            let words = with_flags(words, flags);
            let t0 = Instant::now();
            let out = Command::new(env!("CARGO_BIN_EXE_soccerlab"))
                .args(&words)
                .current_dir(&checkout)
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "README command `{text}`, run as `soccerlab {}`, failed ({}):\n{}",
                words.join(" "),
                out.status,
                String::from_utf8_lossy(&out.stderr)
            );
            eprintln!(
                "{:6.2} s  soccerlab {}",
                t0.elapsed().as_secs_f64(),
                words.join(" ")
            );
        }
    }
    eprintln!("all in {:.1} s; not run:", t_all.elapsed().as_secs_f64());
    for n in &not_run {
        eprintln!("  {n}");
    }
    let _ = std::fs::remove_dir_all(&work);
}

#[test]
fn the_readme_parser_sees_loops_comments_and_the_quick_start() {
    let text = "```sh\ncargo run --release -p soccerlab-cli -- demo   # x\nbash .ci/test\n```\n\
                soccerlab prose\n```sh\nfor s in 1 2; do for p in a b; do\n  soccerlab x --p $p --s $s\n\
                done; done\nsoccerlab  y   # z\n```\n";
    let c = readme_commands(text);
    let texts: Vec<&str> = c.iter().map(|s| s.text.as_str()).collect();
    assert_eq!(
        texts,
        ["soccerlab demo", "soccerlab x --p $p --s $s", "soccerlab y"]
    );
    assert_eq!(c[1].vars.len(), 2);
    assert!(c[2].vars.is_empty());
    let a = assignments(&c[1].vars);
    assert_eq!(
        a.len(),
        2,
        "the seed loop runs once, the other over its values"
    );
    let w = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    assert_eq!(
        with_flags(w(&["t", "--games", "100"]), &["--games", "5", "--quiet"]),
        w(&["t", "--games", "5", "--quiet"])
    );
}
