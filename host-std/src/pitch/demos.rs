//! `soccerlab pitch demos`: tracking + events of one or many games → the demonstration set
//! (a checkpoint of kind [`KIND`]), its summary and figures.
//!
//! A data folder holds games, each a folder (or the folder itself) with the three Metrica
//! files `*_RawTrackingData_Home_Team.csv[.gz]`, `*_RawTrackingData_Away_Team.csv[.gz]` and
//! `*_RawEventsData.csv[.gz]`. When the data folder has a `sequences.csv` index (the GRF
//! built-in data set), its rows locate the sequences of the games present and the events rule
//! of [`prep::sequences_from_events`] is checked against it; otherwise the events rule locates
//! them.
//!
//! **Split**: by game, deterministic: the games sorted by name (numbers in names compared as
//! numbers), game `i` (from 0) goes to the test split when `i % 5 == 4`, so 1 game in 5, 20 %.
//! (The paper splits 102/39 goal and 1,179/100 shot sequences without saying how.)

use super::metrica::{self, Tracking};
use super::prep::{self, Demo, Mapping, Prep, SeqSpec, Skip};
use super::shotgrid::{self, ShotGrid};
use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use soccerlab_core::pitch::Action;
use std::collections::{BTreeMap, HashMap, HashSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Checkpoint kind of a demonstration set.
pub const KIND: [u8; 4] = *b"DEMO";

/// The demonstration set as stored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DemoSet {
    /// Where it came from (folder or files).
    pub source: String,
    /// The coordinate mapping used.
    pub mapping: Mapping,
    /// Steps per second of the demonstrations (the environment's: 10).
    pub rate_hz: u32,
    /// The idle-speed threshold used for the actions, m/s.
    pub idle_speed_mps: f32,
    /// The split rule, in words.
    pub split_rule: String,
    /// The sequences, in game order then time order.
    pub sequences: Vec<Demo>,
}

/// The split rule's text.
pub const SPLIT_RULE: &str =
    "by game: games sorted by name (numbers as numbers), game i (from 0) is test when i % 5 == 4";

/// The files of one game.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GameFiles {
    /// Game name (the folder's, or the events file's stem).
    pub name: String,
    /// Home tracking.
    pub home: PathBuf,
    /// Away tracking.
    pub away: PathBuf,
    /// Events.
    pub events: PathBuf,
}

fn natural_key(s: &str) -> (String, u64, String) {
    let start = s.find(|c: char| c.is_ascii_digit());
    match start {
        Some(i) => {
            let digits: String = s[i..].chars().take_while(|c| c.is_ascii_digit()).collect();
            let rest = &s[i + digits.len()..];
            (
                s[..i].to_string(),
                digits.parse().unwrap_or(u64::MAX),
                rest.to_string(),
            )
        }
        None => (s.to_string(), 0, String::new()),
    }
}

fn game_in(dir: &Path) -> Result<Option<GameFiles>> {
    let mut home = None;
    let mut away = None;
    let mut events = None;
    let entries = std::fs::read_dir(dir).with_context(|| format!("listing {}", dir.display()))?;
    for e in entries {
        let p = e
            .with_context(|| format!("listing {}", dir.display()))?
            .path();
        let Some(n) = p.file_name().and_then(|n| n.to_str()) else {
            continue;
        };
        let base = n.strip_suffix(".gz").unwrap_or(n);
        let Some(stem) = base.strip_suffix(".csv") else {
            continue;
        };
        let slot = if stem.ends_with("_RawTrackingData_Home_Team") {
            &mut home
        } else if stem.ends_with("_RawTrackingData_Away_Team") {
            &mut away
        } else if stem.ends_with("_RawEventsData") {
            &mut events
        } else {
            continue;
        };
        if let Some(prev) = slot.replace(p.clone()) {
            bail!(
                "{} holds both {} and {}; keep one",
                dir.display(),
                prev.display(),
                p.display()
            );
        }
    }
    match (home, away, events) {
        (None, None, None) => Ok(None),
        (Some(home), Some(away), Some(events)) => {
            let name = dir
                .file_name()
                .and_then(|n| n.to_str())
                .unwrap_or("game")
                .to_string();
            Ok(Some(GameFiles {
                name,
                home,
                away,
                events,
            }))
        }
        (h, a, e) => {
            let missing: Vec<&str> = [
                (h.is_none(), "*_RawTrackingData_Home_Team.csv[.gz]"),
                (a.is_none(), "*_RawTrackingData_Away_Team.csv[.gz]"),
                (e.is_none(), "*_RawEventsData.csv[.gz]"),
            ]
            .into_iter()
            .filter_map(|(m, n)| m.then_some(n))
            .collect();
            bail!(
                "{} is a game folder without {}",
                dir.display(),
                missing.join(" and ")
            )
        }
    }
}

/// The games of a data folder: the folder itself when it holds a game's files, else each
/// sub-folder that does, sorted by name (numbers as numbers).
pub fn find_games(dir: &Path) -> Result<Vec<GameFiles>> {
    if !dir.is_dir() {
        bail!("{} is not a folder", dir.display());
    }
    if let Some(g) = game_in(dir)? {
        return Ok(vec![g]);
    }
    let mut games = Vec::new();
    let entries = std::fs::read_dir(dir).with_context(|| format!("listing {}", dir.display()))?;
    for e in entries {
        let p = e
            .with_context(|| format!("listing {}", dir.display()))?
            .path();
        if p.is_dir()
            && let Some(g) = game_in(&p)?
        {
            games.push(g);
        }
    }
    if games.is_empty() {
        bail!(
            "{} holds no game (a folder with *_RawTrackingData_Home_Team.csv[.gz], *_RawTrackingData_Away_Team.csv[.gz] and *_RawEventsData.csv[.gz])",
            dir.display()
        );
    }
    games.sort_by_key(|g| natural_key(&g.name));
    Ok(games)
}

/// How to build the set.
#[derive(Clone, Debug)]
pub struct Options {
    /// Preprocessing settings.
    pub prep: Prep,
    /// Relaxed sequence rule (skip CHALLENGE / CARRY rows).
    pub relaxed: bool,
    /// Worker threads (the result does not depend on it).
    pub jobs: usize,
}

/// What one game gave.
#[derive(Debug, Default)]
struct GameOut {
    demos: Vec<Demo>,
    located: usize,
    skipped: BTreeMap<Skip, usize>,
    rate_hz: Option<f64>,
    grid: ShotGrid,
    events_rule: Vec<SeqSpec>,
    keepers: Vec<String>,
}

fn key(s: &SeqSpec) -> (String, String, u32, u32, u32) {
    (
        s.game.clone(),
        s.passer.clone(),
        s.pass_start,
        s.pass_end,
        s.shot_frame,
    )
}

fn one_game(g: &GameFiles, index: Option<&[SeqSpec]>, opts: &Options) -> Result<GameOut> {
    let tr = Tracking::read(&g.home, &g.away)?;
    let ev = metrica::read_events(&g.events)?;
    ev.check_players(&tr)?;
    let sides = prep::sides(&tr)?;
    let events_rule = prep::sequences_from_events(&ev, &g.name, opts.relaxed);
    let specs: Vec<SeqSpec> = match index {
        Some(ix) => ix.iter().filter(|s| s.game == g.name).cloned().collect(),
        None => events_rule.clone(),
    };
    let mut out = GameOut {
        rate_hz: tr.rate_hz,
        located: specs.len(),
        events_rule,
        ..GameOut::default()
    };
    for s in &specs {
        match prep::extract(&tr, &ev, &sides, s, &opts.prep)? {
            Ok(d) => out.demos.push(d),
            Err(k) => *out.skipped.entry(k).or_default() += 1,
        }
    }
    // Directions from the tracking; for periods it does not cover, from the shots.
    let by_shots = shotgrid::directions_from_shots(&ev);
    let dir = |team: &str, period: u8| {
        let side = tr.side_of(team)? as usize;
        sides
            .iter()
            .find(|p| p.period == period)
            .map(|p| p.attacks_right[side])
            .or_else(|| by_shots.get(&(team.to_string(), period)).copied())
    };
    out.grid = shotgrid::grid_of_events(&ev, &opts.prep.mapping, dir)?;
    out.keepers = sides
        .iter()
        .map(|p| {
            format!(
                "period {}: {} {}, {} {}",
                p.period,
                tr.team_name(0),
                tr.teams[0].players[p.keeper[0]],
                tr.team_name(1),
                tr.teams[1].players[p.keeper[1]]
            )
        })
        .collect();
    Ok(out)
}

/// The agreement of the events rule with an index (`sequences.csv`).
#[derive(Clone, Debug, Default, Serialize)]
pub struct IndexCheck {
    /// Rows of the index for the games loaded.
    pub index_rows: usize,
    /// Goals among them.
    pub index_goals: usize,
    /// Sequences the events rule finds.
    pub events_rule: usize,
    /// Found by both (same passer, pass start, reception and shot frames).
    pub matched: usize,
    /// Only in the index.
    pub only_in_index: usize,
    /// Only found by the events rule.
    pub only_in_events: usize,
}

/// Length statistics, in steps (states from the reception to the shot).
#[derive(Clone, Debug, Default, Serialize)]
pub struct Lengths {
    /// Shortest.
    pub min: usize,
    /// Median.
    pub median: usize,
    /// Mean.
    pub mean: f64,
    /// Longest.
    pub max: usize,
}

/// The summary of a set.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Summary {
    /// Games loaded.
    pub games: usize,
    /// Input frame rates seen (Hz).
    pub input_rates_hz: Vec<f64>,
    /// Sequences located.
    pub located: usize,
    /// Sequences kept.
    pub sequences: usize,
    /// Goals among them.
    pub goals: usize,
    /// Non-goals among them.
    pub non_goals: usize,
    /// Train / test sequences.
    pub train: usize,
    /// Test sequences.
    pub test: usize,
    /// Goals in train / test.
    pub train_goals: usize,
    /// Goals in test.
    pub test_goals: usize,
    /// Test games.
    pub test_games: Vec<String>,
    /// Sequences and goals per team.
    pub by_team: BTreeMap<String, (usize, usize)>,
    /// Sequences from a set-piece pass.
    pub set_piece: usize,
    /// Skipped sequences by reason.
    pub skipped: BTreeMap<String, usize>,
    /// Steps per sequence.
    pub lengths: Lengths,
    /// Steps in all.
    pub steps: usize,
    /// Action counts over all attackers and steps, by action name.
    pub actions: BTreeMap<String, usize>,
    /// Action counts per attacker slot (0 assister, 1 shooter, 2, 3).
    pub actions_by_slot: [BTreeMap<String, usize>; 4],
    /// The check against `sequences.csv`, when there is one.
    pub index_check: Option<IndexCheck>,
    /// Keepers found per game and period (first games only, for inspection).
    pub keepers: Vec<String>,
    /// The mapping, in words.
    pub mapping: String,
    /// The split rule.
    pub split_rule: String,
}

/// A built set, its summary and the shot grid of the same games' events.
pub struct Built {
    /// The set.
    pub set: DemoSet,
    /// Its summary.
    pub summary: Summary,
    /// Shot grid from every SHOT event of the games.
    pub grid: ShotGrid,
}

/// Name of an action index.
pub fn action_name(i: u8) -> &'static str {
    match Action::from_index(i as u32) {
        Some(Action::Idle) => "idle",
        Some(Action::Left) => "left",
        Some(Action::TopLeft) => "top_left",
        Some(Action::Top) => "top",
        Some(Action::TopRight) => "top_right",
        Some(Action::Right) => "right",
        Some(Action::BottomRight) => "bottom_right",
        Some(Action::Bottom) => "bottom",
        Some(Action::BottomLeft) => "bottom_left",
        Some(Action::HighPass) => "high_pass",
        Some(Action::ShortPass) => "short_pass",
        Some(Action::Shot) => "shot",
        None => "invalid",
    }
}

/// Builds the set from games (in the given order, which is also the split order).
/// `index` restricts and locates the sequences (rows of other games are ignored).
pub fn build(
    games: &[GameFiles],
    index: Option<&[SeqSpec]>,
    source: &str,
    opts: &Options,
) -> Result<Built> {
    let outs = crate::exec::map_in_order(games, opts.jobs, |g| one_game(g, index, opts));
    let mut sum = Summary {
        games: games.len(),
        mapping: opts.prep.mapping.describe(),
        split_rule: SPLIT_RULE.into(),
        ..Summary::default()
    };
    let mut seqs = Vec::new();
    let mut grid = ShotGrid::default();
    let mut events_rule = Vec::new();
    for (i, out) in outs.into_iter().enumerate() {
        let out = out?;
        let test = i % 5 == 4;
        if test {
            sum.test_games.push(games[i].name.clone());
        }
        sum.located += out.located;
        for (k, n) in out.skipped {
            *sum.skipped.entry(k.name().to_string()).or_default() += n;
        }
        if let Some(r) = out.rate_hz.filter(|r| !sum.input_rates_hz.contains(r)) {
            sum.input_rates_hz.push(r);
        }
        if sum.keepers.len() < 6 {
            for k in out.keepers {
                sum.keepers.push(format!("{}: {k}", games[i].name));
            }
        }
        grid.merge(&out.grid);
        events_rule.extend(out.events_rule);
        for mut d in out.demos {
            d.test = test;
            seqs.push(d);
        }
    }
    if let Some(ix) = index {
        let names: HashSet<&str> = games.iter().map(|g| g.name.as_str()).collect();
        let rows: Vec<&SeqSpec> = ix
            .iter()
            .filter(|s| names.contains(s.game.as_str()))
            .collect();
        let a: HashSet<_> = rows.iter().map(|s| key(s)).collect();
        let b: HashSet<_> = events_rule.iter().map(key).collect();
        sum.index_check = Some(IndexCheck {
            index_rows: rows.len(),
            index_goals: rows.iter().filter(|s| s.goal).count(),
            events_rule: events_rule.len(),
            matched: a.intersection(&b).count(),
            only_in_index: a.difference(&b).count(),
            only_in_events: b.difference(&a).count(),
        });
    }
    sum.sequences = seqs.len();
    sum.goals = seqs.iter().filter(|d| d.goal).count();
    sum.non_goals = sum.sequences - sum.goals;
    sum.test = seqs.iter().filter(|d| d.test).count();
    sum.train = sum.sequences - sum.test;
    sum.test_goals = seqs.iter().filter(|d| d.test && d.goal).count();
    sum.train_goals = sum.goals - sum.test_goals;
    sum.set_piece = seqs.iter().filter(|d| !d.set_piece.is_empty()).count();
    for d in &seqs {
        let e = sum.by_team.entry(d.team.clone()).or_default();
        e.0 += 1;
        e.1 += d.goal as usize;
    }
    let mut lens: Vec<usize> = seqs.iter().map(|d| d.steps.len()).collect();
    lens.sort_unstable();
    if !lens.is_empty() {
        sum.steps = lens.iter().sum();
        sum.lengths = Lengths {
            min: lens[0],
            median: lens[lens.len() / 2],
            mean: sum.steps as f64 / lens.len() as f64,
            max: lens[lens.len() - 1],
        };
    }
    for i in 0..12u8 {
        sum.actions.insert(action_name(i).into(), 0);
        for slot in &mut sum.actions_by_slot {
            slot.insert(action_name(i).into(), 0);
        }
    }
    for d in &seqs {
        for st in &d.steps {
            for (k, &a) in st.actions.iter().enumerate() {
                *sum.actions.entry(action_name(a).into()).or_default() += 1;
                *sum.actions_by_slot[k]
                    .entry(action_name(a).into())
                    .or_default() += 1;
            }
        }
    }
    let set = DemoSet {
        source: source.to_string(),
        mapping: opts.prep.mapping,
        rate_hz: soccerlab_core::pitch::STEPS_PER_SECOND,
        idle_speed_mps: opts.prep.idle_speed_mps,
        split_rule: SPLIT_RULE.into(),
        sequences: seqs,
    };
    Ok(Built {
        set,
        summary: sum,
        grid,
    })
}

/// The summary as text.
pub fn report(s: &Summary, grid: &ShotGrid, prior: f64) -> String {
    let mut r = String::new();
    let _ = writeln!(
        r,
        "demonstrations: {} sequences from {} games ({} located; input {:?} Hz, resampled to 10 Hz)",
        s.sequences, s.games, s.located, s.input_rates_hz
    );
    let _ = writeln!(
        r,
        "goal {} / non-goal {}; train {} ({} goals) / test {} ({} goals); set-piece assists {}",
        s.goals, s.non_goals, s.train, s.train_goals, s.test, s.test_goals, s.set_piece
    );
    for (t, (n, g)) in &s.by_team {
        let _ = writeln!(r, "  {t}: {n} sequences, {g} goals");
    }
    if s.skipped.is_empty() {
        let _ = writeln!(r, "skipped: none");
    }
    for (why, n) in &s.skipped {
        let _ = writeln!(r, "skipped: {n} ({why})");
    }
    let l = &s.lengths;
    let _ = writeln!(
        r,
        "steps per sequence (reception to shot, inclusive): min {} / median {} / mean {:.1} / max {}; {} steps in all",
        l.min, l.median, l.mean, l.max, s.steps
    );
    let total: usize = s.actions.values().sum();
    let _ = writeln!(r, "actions (all attackers, all steps):");
    for i in 0..12u8 {
        let n = s.actions.get(action_name(i)).copied().unwrap_or(0);
        let by: Vec<String> = s
            .actions_by_slot
            .iter()
            .map(|m| m.get(action_name(i)).copied().unwrap_or(0).to_string())
            .collect();
        let _ = writeln!(
            r,
            "  {:<13} {:>7} ({:>5.1} %)  by slot [assister, shooter, 3rd, 4th]: {}",
            action_name(i),
            n,
            100.0 * n as f64 / total.max(1) as f64,
            by.join(", ")
        );
    }
    if let Some(c) = &s.index_check {
        let _ = writeln!(
            r,
            "sequences.csv: {} rows ({} goals) for these games; the events rule finds {}: {} matched, {} only in sequences.csv, {} only by the events rule",
            c.index_rows,
            c.index_goals,
            c.events_rule,
            c.matched,
            c.only_in_index,
            c.only_in_events
        );
    }
    let _ = writeln!(r, "mapping: {}", s.mapping);
    let _ = writeln!(r, "split: {}", s.split_rule);
    r.push_str(&grid.table(prior));
    r
}

/// Reads a demonstration set.
pub fn load(path: &Path) -> Result<DemoSet> {
    crate::checkpoint::load(path, KIND)
}

/// One row per sequence.
pub fn sequences_csv(set: &DemoSet) -> String {
    let mut s = String::from(
        "index,game,team,period,pass_start_frame,recv_frame,shot_frame,steps,goal,shot_subtype,set_piece,split,attackers,defenders\n",
    );
    for (i, d) in set.sequences.iter().enumerate() {
        let _ = writeln!(
            s,
            "{i},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            d.game,
            d.team,
            d.period,
            d.pass_start_frame,
            d.recv_frame,
            d.shot_frame,
            d.steps.len(),
            d.goal as u8,
            d.shot_subtype,
            d.set_piece,
            if d.test { "test" } else { "train" },
            d.attackers.join(" "),
            d.defenders.join(" ")
        );
    }
    s
}

/// Counts per game of an index, for callers comparing with it.
pub fn index_counts(index: &[SeqSpec]) -> HashMap<String, (usize, usize)> {
    let mut m: HashMap<String, (usize, usize)> = HashMap::new();
    for s in index {
        let e = m.entry(s.game.clone()).or_default();
        e.0 += 1;
        e.1 += s.goal as usize;
    }
    m
}
