//! The seed paper's preprocessing of tracking and events into demonstrations
//! (`reference/pitch-irl.md` §4, §15): locate the assist-pass → shot sequences, keep those with
//! all 22 players and the ball on the pitch, resample to the environment's 10 Hz, pick the
//! 4 attackers and 8 defenders, map to the pitch frame and infer each attacker's action per
//! step.
//!
//! | rule | what soccerlab does |
//! |---|---|
//! | pitch frame | [`Mapping`]: `linear` is §15's `x = 2·x_m − 1`, `y = 0.84·(y_m − 0.5)`; `grf` inverts the GRF built-in data's own conversion exactly (`x = (110·x_m − 55)/54.4`, `y = (72·y_m − 36)/83.6`) |
//! | aspect ratio | kept as GRF keeps it: the GRF frame is anisotropic (a unit is 54.4 m along x, 83.6 m along y), and `linear` maps a 105 × 68 m pitch's lines onto GRF's lines (52.5 m and 81.0 m per unit), so shapes agree with GRF's to 0.4 %; distances stay in pitch units as the paper's features use them; speeds and headings use metres |
//! | direction of play | per period, from the keepers: see [`sides`] (each team's most-often rearmost and most-often foremost player are the candidates; the reading of the two ends whose keepers are extreme in more frames wins); a team whose keeper is rearmost attacks +x. Positions of a team attacking −x are turned by 180° (`x → −x`, `y → −y`), as GRF mirrors the right team |
//! | sequence | from the reception of the assist pass (`End Frame` of the PASS) to the shot (`Start Frame` of the SHOT); step `t` is at frame `reception + t·rate/10`, interpolated linearly between frames when the rate is not a multiple of 10 Hz (25 Hz: every 2.5 frames) |
//! | 22 players | every step needs exactly 11 tracked players per team and a tracked ball, or the sequence is skipped (and counted by reason). The passer and shooter must be tracked: a `NaN` there is an error |
//! | attackers | fixed at the first step: 0 the assister, 1 the shooter (on the ball), 2 and 3 the other two attackers nearest the attacked goal (1, 0) |
//! | defenders | 0..7 the 7 outfield defenders nearest the goal they defend (1, 0), nearest first; 7 the keeper (as above) |
//! | actions | the shooter's last step is `Shot`; a `PASS` by an attacker starting inside the sequence is `HighPass` when its subtype says `CROSS`, `HIGH`, `DEEP BALL` or `CLEARANCE`, else `ShortPass`, at the step nearest its start frame; every other step is the displacement to the next step (the last step: from the step after the shot, or the previous one): `Idle` below [`IDLE_SPEED_MPS`], else the nearest of the 8 directions, measured in metres |

use super::metrica::{Events, Tracking};
use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use soccerlab_core::math;
use soccerlab_core::pitch::features::GOAL_CENTRE;
use soccerlab_core::pitch::{
    Action, Positions, STEPS_PER_SECOND, Vec2, X_SCALE, X_SCALE_F64, Y_SCALE, Y_SCALE_F64,
};
use std::path::Path;

/// Below this speed (m/s) a player's step is `Idle`. GRF's data README counts a player as idle
/// below 0.5 m/s, and the engine's standing peak is 0–0.1 m/s (`pitch-calibration.md` §1.2).
pub const IDLE_SPEED_MPS: f32 = 0.5;

/// The longest pass → shot time of a sequence, seconds (§15).
pub const MAX_PASS_TO_SHOT_S: f64 = 10.0;

/// How Metrica's [0, 1]² coordinates become pitch units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Mapping {
    /// Exact inverse of the GRF built-in data's conversion (a 110 × 72 m engine pitch).
    Grf,
    /// §15's linear map onto [-1, 1] × [-0.42, 0.42] of a `length_m` × `width_m` pitch.
    Linear {
        /// Pitch length, metres (Metrica: 105).
        length_m: f32,
        /// Pitch width, metres (Metrica: 68).
        width_m: f32,
    },
}

impl Mapping {
    /// Metrica's pitch (105 × 68 m) under §15's linear map.
    pub const METRICA: Mapping = Mapping::Linear {
        length_m: 105.0,
        width_m: 68.0,
    };

    /// A point in the pitch frame (before orienting by the direction of play).
    pub fn to_pitch(&self, p: [f64; 2]) -> Vec2 {
        match self {
            Mapping::Grf => [
                ((p[0] * 110.0 - 55.0) / X_SCALE_F64) as f32,
                ((p[1] * 72.0 - 36.0) / Y_SCALE_F64) as f32,
            ],
            Mapping::Linear { .. } => [(2.0 * p[0] - 1.0) as f32, (0.84 * (p[1] - 0.5)) as f32],
        }
    }

    /// Metres per pitch unit along x and y.
    pub fn metres_per_unit(&self) -> [f32; 2] {
        match self {
            Mapping::Grf => [X_SCALE, Y_SCALE],
            Mapping::Linear { length_m, width_m } => [length_m / 2.0, width_m / 0.84],
        }
    }

    /// A one-line description for reports and files.
    pub fn describe(&self) -> String {
        match self {
            Mapping::Grf => format!(
                "grf: x = (110 x_m - 55) / {X_SCALE_F64}, y = (72 y_m - 36) / {Y_SCALE_F64} (GRF engine pitch 110 x 72 m)"
            ),
            Mapping::Linear { length_m, width_m } => format!(
                "linear (pitch-irl.md §15): x = 2 x_m - 1, y = 0.84 (y_m - 0.5); speeds on a {length_m} x {width_m} m pitch"
            ),
        }
    }
}

/// Turns a point into the frame of a team: unchanged when it attacks +x, else by 180°.
pub fn orient(p: Vec2, attacks_right: bool) -> Vec2 {
    if attacks_right { p } else { [-p[0], -p[1]] }
}

/// Directions of play and keepers in one period.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PeriodSides {
    /// The period.
    pub period: u8,
    /// Per side (Home file, Away file): attacks towards Metrica x = 1.
    pub attacks_right: [bool; 2],
    /// Per side: the keeper's column.
    pub keeper: [usize; 2],
}

/// Finds each period's directions of play and keepers from the tracking. For each team, two
/// candidates: the player most often its rearmost in x and the one most often its foremost.
/// Either "Home keeps the left end (its rearmost candidate is the keeper) and Away the right
/// (its foremost)" or the reverse: the reading whose two keepers are extreme in more frames
/// wins; on a tie, the one whose keepers stand nearer their end lines on average. A team
/// attacks away from the end its keeper keeps.
pub fn sides(tr: &Tracking) -> Result<Vec<PeriodSides>> {
    struct Cand {
        col: usize,
        count: u32,
        gap: f64,
    }
    let mut out = Vec::new();
    let rows0 = &tr.teams[0].rows;
    let mut start = 0;
    while start < rows0.len() {
        let period = rows0[start].period;
        let end = start
            + rows0[start..]
                .iter()
                .take_while(|r| r.period == period)
                .count();
        // cands[side] = (rearmost candidate, foremost candidate)
        let mut cands = Vec::new();
        for t in &tr.teams {
            let n = t.players.len();
            let (mut lo, mut hi) = (vec![0u32; n], vec![0u32; n]);
            let (mut sum, mut cnt) = (vec![0f64; n], vec![0u32; n]);
            for r in &t.rows[start..end] {
                let present = || r.players.iter().enumerate().filter(|(_, p)| !p[0].is_nan());
                if let Some((k, _)) = present().min_by(|a, b| a.1[0].total_cmp(&b.1[0])) {
                    lo[k] += 1;
                }
                if let Some((k, _)) = present().max_by(|a, b| a.1[0].total_cmp(&b.1[0])) {
                    hi[k] += 1;
                }
                for (k, p) in present() {
                    sum[k] += p[0];
                    cnt[k] += 1;
                }
            }
            let best = |c: &[u32]| {
                c.iter()
                    .enumerate()
                    .max_by_key(|&(k, c)| (*c, std::cmp::Reverse(k)))
                    .map(|(k, c)| (k, *c))
                    .unwrap()
            };
            let ((kl, cl), (kh, ch)) = (best(&lo), best(&hi));
            if cl == 0 {
                bail!(
                    "{}: no tracked player in period {period}, so the direction of play is unknown",
                    t.path.display()
                );
            }
            let mean = |k: usize| sum[k] / cnt[k].max(1) as f64;
            cands.push((
                Cand {
                    col: kl,
                    count: cl,
                    gap: mean(kl),
                },
                Cand {
                    col: kh,
                    count: ch,
                    gap: 1.0 - mean(kh),
                },
            ));
        }
        // Reading A: Home keeps the left end (attacks right), Away the right end.
        let a = (&cands[0].0, &cands[1].1);
        let b = (&cands[0].1, &cands[1].0);
        let score = |(h, w): (&Cand, &Cand)| (h.count + w.count, -(h.gap + w.gap));
        let home_right =
            score(a).0 > score(b).0 || (score(a).0 == score(b).0 && score(a).1 >= score(b).1);
        let (kh, ka) = if home_right {
            (a.0.col, a.1.col)
        } else {
            (b.0.col, b.1.col)
        };
        out.push(PeriodSides {
            period,
            attacks_right: [home_right, !home_right],
            keeper: [kh, ka],
        });
        start = end;
    }
    Ok(out)
}

/// One pass → shot sequence, located in the events (or in an index such as the GRF data's
/// `sequences.csv`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeqSpec {
    /// Game name.
    pub game: String,
    /// The attacking team.
    pub team: String,
    /// Period.
    pub period: u8,
    /// The assister.
    pub passer: String,
    /// The shooter (the pass recipient).
    pub shooter: String,
    /// The pass's start frame.
    pub pass_start: u32,
    /// The pass's end frame: the reception, where the sequence starts.
    pub pass_end: u32,
    /// The shot's start frame, where the sequence ends.
    pub shot_frame: u32,
    /// The shot's end frame.
    pub shot_end: u32,
    /// The shot is a goal.
    pub goal: bool,
    /// The shot's subtype.
    pub shot_subtype: String,
    /// The set piece the pass was taken from, or empty.
    pub set_piece: String,
    /// Where it was found: `file line N`.
    pub origin: String,
}

/// Locates the pass → shot sequences of §15: a `PASS` by team T from A to B whose next
/// on-ball event is a `SHOT` by B for T in the same period, at most 10 s after the pass
/// started. *Strict*: the very next row. *Relaxed*: `CHALLENGE` rows (either team) and
/// `CARRY` rows of T in between are skipped.
pub fn sequences_from_events(ev: &Events, game: &str, relaxed: bool) -> Vec<SeqSpec> {
    let rows = &ev.rows;
    let mut out = Vec::new();
    for (i, p) in rows.iter().enumerate() {
        if p.kind != "PASS" || p.to.is_empty() {
            continue;
        }
        let mut j = i + 1;
        if relaxed {
            while j < rows.len()
                && (rows[j].kind == "CHALLENGE"
                    || (rows[j].kind == "CARRY" && rows[j].team == p.team))
            {
                j += 1;
            }
        }
        let Some(s) = rows.get(j) else { continue };
        if s.kind == "SHOT"
            && s.team == p.team
            && s.from == p.to
            && s.period == p.period
            && s.start_time - p.start_time <= MAX_PASS_TO_SHOT_S + 1e-9
        {
            let set_piece = match i.checked_sub(1).map(|k| &rows[k]) {
                // The SET PIECE row comes just before its pass, at the same frame.
                Some(q)
                    if q.kind == "SET PIECE"
                        && q.from == p.from
                        && q.team == p.team
                        && q.start_frame == p.start_frame =>
                {
                    q.subtype.clone()
                }
                _ => String::new(),
            };
            out.push(SeqSpec {
                game: game.to_string(),
                team: p.team.clone(),
                period: p.period,
                passer: p.from.clone(),
                shooter: p.to.clone(),
                pass_start: p.start_frame,
                pass_end: p.end_frame,
                shot_frame: s.start_frame,
                shot_end: s.end_frame,
                goal: s.is_goal(),
                shot_subtype: s.subtype.clone(),
                set_piece,
                origin: format!("{} line {}", ev.path.display(), s.line),
            });
        }
    }
    out
}

/// Reads an index of sequences in the GRF built-in data's `sequences.csv` layout
/// (`game,team,passer,shooter,pass_start_frame,pass_end_frame,shot_frame,shot_end_frame,…,goal,shot_subtype,set_piece_pass,…`).
/// Game `n` is named `Game_n`. Rows are returned in file order.
pub fn read_sequence_index(path: &Path) -> Result<Vec<SeqSpec>> {
    let name = path.display();
    let text = super::metrica::read_text(path)?;
    let want = [
        "game",
        "team",
        "passer",
        "shooter",
        "pass_start_frame",
        "pass_end_frame",
        "shot_frame",
        "shot_end_frame",
        "goal",
        "shot_subtype",
        "set_piece_pass",
    ];
    let (col, table) = super::metrica::csv_table(&name.to_string(), &text, &want)?;
    let mut out = Vec::new();
    for row in table {
        let (line, f) = row?;
        let get = |k: usize| f[col[k]].trim();
        let int = |k: usize| {
            get(k).parse::<u32>().map_err(|_| {
                anyhow::anyhow!(
                    "{name} line {line}: {}: {:?} is not a non-negative integer",
                    want[k],
                    get(k)
                )
            })
        };
        let goal = match get(8) {
            "1" => true,
            "0" => false,
            g => bail!("{name} line {line}: goal: {g:?} is neither 0 nor 1"),
        };
        out.push(SeqSpec {
            game: format!("Game_{}", int(0)?),
            team: get(1).to_string(),
            period: 1,
            passer: get(2).to_string(),
            shooter: get(3).to_string(),
            pass_start: int(4)?,
            pass_end: int(5)?,
            shot_frame: int(6)?,
            shot_end: int(7)?,
            goal,
            shot_subtype: get(9).to_string(),
            set_piece: get(10).to_string(),
            origin: format!("{name} line {line}"),
        });
    }
    Ok(out)
}

/// One step of a demonstration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Step {
    /// The source frame (fractional when resampled between frames).
    pub frame: f32,
    /// Where everyone is.
    pub pos: Positions,
    /// Each attacker's inferred action (an [`Action`] index).
    pub actions: [u8; 4],
}

/// One demonstration: an assist-pass reception → shot sequence in the pitch frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Demo {
    /// Game name.
    pub game: String,
    /// The attacking team.
    pub team: String,
    /// Period.
    pub period: u8,
    /// Player labels of the 4 attackers (0 assister, 1 shooter).
    pub attackers: [String; 4],
    /// Player labels of the 8 defenders (7 the keeper).
    pub defenders: [String; 8],
    /// The assist pass's start frame.
    pub pass_start_frame: u32,
    /// The reception (the first step).
    pub recv_frame: u32,
    /// The shot (the last step).
    pub shot_frame: u32,
    /// The shot is a goal.
    pub goal: bool,
    /// The shot's subtype.
    pub shot_subtype: String,
    /// The set piece of the assist pass, or empty.
    pub set_piece: String,
    /// In the test split.
    pub test: bool,
    /// Positions at the reception (the environment's initial state).
    pub start: Positions,
    /// Steps from the reception to the shot, at 10 Hz.
    pub steps: Vec<Step>,
}

/// Why a located sequence was not used.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub enum Skip {
    /// A team had fewer than 11 tracked players at some step.
    PlayersMissing,
    /// A team had more than 11 tracked players at some step.
    ExtraPlayers,
    /// The ball was not tracked at some step.
    BallMissing,
}

impl Skip {
    /// A short name for reports.
    pub fn name(self) -> &'static str {
        match self {
            Skip::PlayersMissing => "fewer than 11 players of a team tracked",
            Skip::ExtraPlayers => "more than 11 players of a team tracked",
            Skip::BallMissing => "ball not tracked",
        }
    }
}

/// Settings of the preprocessing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prep {
    /// Coordinates → pitch units.
    pub mapping: Mapping,
    /// Below this speed a step is `Idle` (m/s).
    pub idle_speed_mps: f32,
}

/// The positions of every player (per side, per column) and the ball at fractional frame
/// `f`, or `None` when the tracking lacks a frame it needs. Absent players are `NaN`.
struct Sample {
    frame: f64,
    line: u32,
    players: [Vec<[f64; 2]>; 2],
    ball: [f64; 2],
}

fn sample(tr: &Tracking, f: f64) -> Option<Sample> {
    let lo = f.floor() as u32;
    let w = f - lo as f64;
    let i = tr.row_of(lo)?;
    let j = if w > 0.0 {
        let j = i + 1;
        let r = tr.teams[0].rows.get(j)?;
        if r.frame != lo + 1 || r.period != tr.teams[0].rows[i].period {
            return None;
        }
        j
    } else {
        i
    };
    let lerp = |a: [f64; 2], b: [f64; 2]| [a[0] + (b[0] - a[0]) * w, a[1] + (b[1] - a[1]) * w];
    let players = [0, 1].map(|s| {
        let (a, b) = (&tr.teams[s].rows[i], &tr.teams[s].rows[j]);
        a.players
            .iter()
            .zip(&b.players)
            .map(|(&p, &q)| lerp(p, q))
            .collect()
    });
    let (a, b) = (&tr.teams[0].rows[i], &tr.teams[0].rows[j]);
    Some(Sample {
        frame: f,
        line: a.line,
        players,
        ball: lerp(a.ball, b.ball),
    })
}

/// The action of a displacement `d` (pitch units per 0.1 s step).
pub fn motion_action(d: Vec2, mapping: &Mapping, idle_speed_mps: f32) -> Action {
    let m = mapping.metres_per_unit();
    let (dx, dy) = (d[0] * m[0], d[1] * m[1]);
    let speed = math::sqrt(dx * dx + dy * dy) * STEPS_PER_SECOND as f32;
    if speed.is_nan() || speed < idle_speed_mps {
        return Action::Idle;
    }
    // 0 at +x, growing towards +y (downwards): Right, BottomRight, Bottom, …
    let a = math::atan2(dy, dx);
    let k = (a / core::f32::consts::FRAC_PI_4).round() as i32;
    const BY_SECTOR: [Action; 8] = [
        Action::Right,
        Action::BottomRight,
        Action::Bottom,
        Action::BottomLeft,
        Action::Left,
        Action::TopLeft,
        Action::Top,
        Action::TopRight,
    ];
    BY_SECTOR[k.rem_euclid(8) as usize]
}

fn is_high_pass(subtype: &str) -> bool {
    ["CROSS", "HIGH", "DEEP BALL", "CLEARANCE"]
        .iter()
        .any(|k| subtype.contains(k))
}

fn dist2(a: Vec2, b: Vec2) -> f32 {
    let (dx, dy) = (a[0] - b[0], a[1] - b[1]);
    dx * dx + dy * dy
}

/// A sequence located in the tracking: its team's side, the period's directions and keepers,
/// and the actors' columns.
struct Located<'a> {
    /// The attacking team's side (0 Home file, 1 Away file).
    side: usize,
    /// The defending team's side.
    other: usize,
    /// The period's directions of play and keepers.
    period: &'a PeriodSides,
    /// The assister's column.
    passer: usize,
    /// The shooter's column.
    shooter: usize,
}

impl Located<'_> {
    /// Whether the attacking team attacks towards Metrica x = 1 in this period.
    fn attacks_right(&self) -> bool {
        self.period.attacks_right[self.side]
    }
}

/// Step 1: finds the sequence's team, period and actors in the tracking, and checks that
/// the shot does not come before the reception.
fn locate<'a>(tr: &Tracking, sides: &'a [PeriodSides], spec: &SeqSpec) -> Result<Located<'a>> {
    let o = &spec.origin;
    let side = tr.side_of(&spec.team).with_context(|| {
        format!(
            "{o}: team {:?} is not one of the tracking's ({:?}, {:?})",
            spec.team,
            tr.team_name(0),
            tr.team_name(1)
        )
    })? as usize;
    let period = sides
        .iter()
        .find(|p| p.period == spec.period)
        .with_context(|| format!("{o}: period {} is not in the tracking", spec.period))?;
    let col_of = |label: &str, what: &str| -> Result<usize> {
        match tr.player(label) {
            Some(r) if r.side as usize == side => Ok(r.col),
            Some(_) => bail!("{o}: the {what} {label} does not play for {}", spec.team),
            None => bail!("{o}: the {what} {label} is not in the tracking files"),
        }
    };
    let passer = col_of(&spec.passer, "passer")?;
    let shooter = col_of(&spec.shooter, "shooter")?;
    if spec.shot_frame < spec.pass_end {
        bail!(
            "{o}: the shot (frame {}) comes before the reception (frame {})",
            spec.shot_frame,
            spec.pass_end
        );
    }
    Ok(Located {
        side,
        other: 1 - side,
        period,
        passer,
        shooter,
    })
}

/// The sequence at the environment's 10 Hz.
struct Resampled {
    /// Tracking frames per environment step (2.5 at 25 Hz).
    frames_per_step: f64,
    /// The shot's step: steps 0..=last are the sequence.
    last: usize,
    /// The samples of steps 0..=last, then the step after the shot when the tracking holds
    /// it (for the last step's displacement).
    samples: Vec<Sample>,
}

/// Step 2: samples the tracking at step `t`'s frame `reception + t · rate / 10` from the
/// reception to the shot (interpolated between frames), and one step past the shot if the
/// tracking holds it.
fn resample(tr: &Tracking, spec: &SeqSpec) -> Result<Resampled> {
    let o = &spec.origin;
    let Some(rate) = tr.rate_hz else {
        bail!(
            "{o}: the tracking files ({}, {}) hold no frames",
            tr.teams[0].path.display(),
            tr.teams[1].path.display()
        );
    };
    let step = rate / STEPS_PER_SECOND as f64;
    let f0 = spec.pass_end as f64;
    let last = ((spec.shot_frame - spec.pass_end) as f64 / step).round() as usize;
    let mut samples = Vec::with_capacity(last + 2);
    for t in 0..=last + 1 {
        let f = f0 + t as f64 * step;
        match sample(tr, f) {
            Some(s) => samples.push(s),
            None if t == last + 1 => {}
            None => bail!(
                "{o}: the sequence needs frame {f} (step {t} of {last}), which {} does not hold",
                tr.teams[0].path.display()
            ),
        }
    }
    Ok(Resampled {
        frames_per_step: step,
        last,
        samples,
    })
}

/// Step 3: broken data first — the passer and the shooter act, so they must be tracked at
/// every step (an error); then the paper's filter — all 22 players and the ball on the
/// pitch at every step (`Some(skip)` when not).
fn check_tracked(
    tr: &Tracking,
    spec: &SeqSpec,
    loc: &Located,
    steps: &[Sample],
) -> Result<Option<Skip>> {
    for s in steps {
        for (what, c, label) in [
            ("passer", loc.passer, &spec.passer),
            ("shooter", loc.shooter, &spec.shooter),
        ] {
            if s.players[loc.side][c][0].is_nan() {
                bail!(
                    "{} line {}: the {what} {label} is NaN at frame {}, inside the sequence at {}, where he must be on the pitch",
                    tr.teams[loc.side].path.display(),
                    s.line,
                    s.frame,
                    spec.origin
                );
            }
        }
    }
    for s in steps {
        if s.ball[0].is_nan() {
            return Ok(Some(Skip::BallMissing));
        }
        for team in &s.players {
            let n = team.iter().filter(|p| !p[0].is_nan()).count();
            if n < 11 {
                return Ok(Some(Skip::PlayersMissing));
            }
            if n > 11 {
                return Ok(Some(Skip::ExtraPlayers));
            }
        }
    }
    Ok(None)
}

/// A player's position in the attacking team's frame: the mapping, then turned by 180° when
/// the team attacks −x.
fn to_frame(mapping: &Mapping, p: [f64; 2], attacks_right: bool) -> Vec2 {
    orient(mapping.to_pitch(p), attacks_right)
}

/// The columns of the demonstration's players.
struct Roles {
    /// 0 the assister, 1 the shooter, 2 and 3 the other attackers nearest the goal.
    attackers: [usize; 4],
    /// 0..7 the outfield defenders nearest the goal, nearest first; 7 the keeper.
    defenders: [usize; 8],
}

/// Step 4: picks the 4 attackers and 8 defenders at the first step (module table).
fn select_players(
    tr: &Tracking,
    spec: &SeqSpec,
    loc: &Located,
    s0: &Sample,
    mapping: &Mapping,
) -> Result<Roles> {
    let right = loc.attacks_right();
    let nearest = |sd: usize, exclude: &[usize], n: usize| -> Vec<usize> {
        let mut c: Vec<(f32, usize)> = (0..tr.teams[sd].players.len())
            .filter(|k| !exclude.contains(k) && !s0.players[sd][*k][0].is_nan())
            .map(|k| {
                (
                    dist2(to_frame(mapping, s0.players[sd][k], right), GOAL_CENTRE),
                    k,
                )
            })
            .collect();
        c.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        c.into_iter().take(n).map(|(_, k)| k).collect()
    };
    let others = nearest(loc.side, &[loc.passer, loc.shooter], 2);
    let attackers = [loc.passer, loc.shooter, others[0], others[1]];
    let keeper = loc.period.keeper[loc.other];
    if s0.players[loc.other][keeper][0].is_nan() {
        bail!(
            "{} line {}: the keeper {} is NaN at the reception of the sequence at {}",
            tr.teams[loc.other].path.display(),
            s0.line,
            tr.teams[loc.other].players[keeper],
            spec.origin
        );
    }
    let outfield = nearest(loc.other, &[keeper], 7);
    let mut defenders = [keeper; 8];
    defenders[..7].copy_from_slice(&outfield);
    Ok(Roles {
        attackers,
        defenders,
    })
}

/// Step 5: everyone's position at every sample, in the attacking team's frame.
fn map_positions(
    samples: &[Sample],
    loc: &Located,
    roles: &Roles,
    mapping: &Mapping,
) -> Vec<Positions> {
    let right = loc.attacks_right();
    let at = |s: &Sample, sd: usize, c: usize| to_frame(mapping, s.players[sd][c], right);
    samples
        .iter()
        .map(|s| Positions {
            attackers: roles.attackers.map(|c| at(s, loc.side, c)),
            defenders: roles.defenders.map(|c| at(s, loc.other, c)),
            ball: to_frame(mapping, s.ball, right),
        })
        .collect()
}

/// Step 6: each attacker's movement action at steps 0..=last, from his displacement to the
/// next step (the last step: from the step after the shot, or the previous one).
fn motion_actions(pos: &[Positions], last: usize, prep: &Prep) -> Vec<[u8; 4]> {
    (0..=last)
        .map(|t| {
            let mut actions = [0u8; 4];
            for (k, a) in actions.iter_mut().enumerate() {
                let p = |u: usize| {
                    pos.get(u)
                        .map(|q| q.attackers[k])
                        .filter(|v| !v[0].is_nan())
                };
                let d = match (p(t), p(t + 1)) {
                    (Some(a), Some(b)) => Some([b[0] - a[0], b[1] - a[1]]),
                    (Some(b), None) if t > 0 => p(t - 1).map(|a| [b[0] - a[0], b[1] - a[1]]),
                    _ => None,
                };
                *a = d.map_or(Action::Idle, |d| {
                    motion_action(d, &prep.mapping, prep.idle_speed_mps)
                }) as u8;
            }
            actions
        })
        .collect()
}

/// Step 7: the kicks over the movements — every `PASS` by one of the attackers starting
/// inside the sequence at the step nearest its start frame, then the shooter's `Shot` at
/// the last step.
fn kick_actions(
    tr: &Tracking,
    ev: &Events,
    spec: &SeqSpec,
    loc: &Located,
    roles: &Roles,
    r: &Resampled,
    actions: &mut [[u8; 4]],
) {
    for e in &ev.rows {
        if e.kind == "PASS"
            && e.team == spec.team
            && e.period == spec.period
            && e.start_frame >= spec.pass_end
            && e.start_frame < spec.shot_frame
        {
            let k = roles
                .attackers
                .iter()
                .position(|&c| tr.teams[loc.side].players[c] == e.from);
            if let Some(k) = k {
                let t = (((e.start_frame - spec.pass_end) as f64 / r.frames_per_step).round()
                    as usize)
                    .min(r.last);
                let a = if is_high_pass(&e.subtype) {
                    Action::HighPass
                } else {
                    Action::ShortPass
                };
                actions[t][k] = a as u8;
            }
        }
    }
    actions[r.last][1] = Action::Shot as u8;
}

/// Builds the demonstration of one located sequence (`Err` for broken data, `Ok(Err(skip))`
/// for a sequence the paper's filter drops). `test` is left false; the caller splits.
///
/// The steps, in order (the module table gives the rules): `locate` the team, period and
/// actors; `resample` to 10 Hz; `check_tracked` (actors tracked, then the paper's
/// 22-players filter); `select_players` at the reception; `map_positions` to the
/// attacking team's frame; `motion_actions`, then `kick_actions` over them.
pub fn extract(
    tr: &Tracking,
    ev: &Events,
    sides: &[PeriodSides],
    spec: &SeqSpec,
    prep: &Prep,
) -> Result<Result<Demo, Skip>> {
    let loc = locate(tr, sides, spec)?;
    let r = resample(tr, spec)?;
    if let Some(skip) = check_tracked(tr, spec, &loc, &r.samples[..=r.last])? {
        return Ok(Err(skip));
    }
    let roles = select_players(tr, spec, &loc, &r.samples[0], &prep.mapping)?;
    let pos = map_positions(&r.samples, &loc, &roles, &prep.mapping);
    let mut actions = motion_actions(&pos, r.last, prep);
    kick_actions(tr, ev, spec, &loc, &roles, &r, &mut actions);
    let steps = actions
        .into_iter()
        .enumerate()
        .map(|(t, actions)| Step {
            frame: r.samples[t].frame as f32,
            pos: pos[t],
            actions,
        })
        .collect();
    let label = |sd: usize, c: usize| tr.teams[sd].players[c].clone();
    Ok(Ok(Demo {
        game: spec.game.clone(),
        team: spec.team.clone(),
        period: spec.period,
        attackers: roles.attackers.map(|c| label(loc.side, c)),
        defenders: roles.defenders.map(|c| label(loc.other, c)),
        pass_start_frame: spec.pass_start,
        recv_frame: spec.pass_end,
        shot_frame: spec.shot_frame,
        goal: spec.goal,
        shot_subtype: spec.shot_subtype.clone(),
        set_piece: spec.set_piece.clone(),
        test: false,
        start: pos[0],
        steps,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pitch::metrica::{parse_events, parse_team_tracking};

    /// A synthetic game: Home attacks +x (or, mirrored, −x with every coordinate turned by
    /// 180°), 11 v 11, linear motions; `rate` frames per second from 9.5 s to 11.1 s.
    /// `hole(side, k, frame)` makes a player NaN.
    fn synthetic(
        rate: u32,
        mirror: bool,
        hole: impl Fn(usize, usize, u32) -> bool,
    ) -> (Tracking, Events) {
        let pos = |side: usize, k: usize, t: f64| -> [f64; 2] {
            let dt = t - 10.0;
            let p = match (side, k) {
                (0, 0) => [0.05, 0.5],
                (0, 1) => [0.70, 0.30],
                (0, 2) => [0.75 + 0.04 * dt, 0.50],
                (0, 9) => [0.88, 0.65],
                (0, 10) => [0.84, 0.20 - 0.05 * dt],
                (0, k) => [0.30 + 0.03 * k as f64, 0.2 + 0.05 * k as f64],
                (_, 0) => [0.97, 0.5],
                (_, k) => [0.60 + 0.03 * k as f64, 0.1 + 0.08 * k as f64],
            };
            if mirror { [1.0 - p[0], 1.0 - p[1]] } else { p }
        };
        let (f0, f1) = ((9.5 * rate as f64) as u32, (11.1 * rate as f64) as u32);
        let text = |side: usize| {
            let (team, first) = if side == 0 { ("Home", 1) } else { ("Away", 12) };
            let mut s = String::from(",,,");
            (0..11).for_each(|_| s.push_str(&format!("{team},,")));
            s.push_str(",\n,,,");
            (0..11).for_each(|k| s.push_str(&format!("{},,", first + k)));
            s.push_str(",\nPeriod,Frame,Time [s],");
            (0..11).for_each(|k| s.push_str(&format!("Player{},,", first + k)));
            s.push_str("Ball,\n");
            for f in f0..=f1 {
                let t = f as f64 / rate as f64;
                s.push_str(&format!("1,{f},{t}"));
                for k in 0..11 {
                    let p = pos(side, k, t);
                    if hole(side, k, f) {
                        s.push_str(",NaN,NaN");
                    } else {
                        s.push_str(&format!(",{},{}", p[0], p[1]));
                    }
                }
                let b = pos(0, 2, t);
                if hole(2, 0, f) {
                    s.push_str(",NaN,NaN\n");
                } else {
                    s.push_str(&format!(",{},{}\n", b[0], b[1]));
                }
            }
            s
        };
        let h = parse_team_tracking(&text(0), Path::new("home.csv")).unwrap();
        let a = parse_team_tracking(&text(1), Path::new("away.csv")).unwrap();
        let tr = Tracking::join(h, a).unwrap();
        let fr = |t: f64| (t * rate as f64).round() as u32;
        let ev = format!(
            "Team,Type,Subtype,Period,Start Frame,Start Time [s],End Frame,End Time [s],From,To,Start X,Start Y,End X,End Y\n\
             Home,PASS,,1,{},10.0,{},10.2,Player2,Player3,0.7,0.3,0.758,0.5\n\
             Home,SHOT,ON TARGET-GOAL,1,{},10.6,{},10.8,Player3,,0.774,0.5,1.0,0.5\n",
            fr(10.0),
            fr(10.2),
            fr(10.6),
            fr(10.8)
        );
        let ev = parse_events(&ev, Path::new("events.csv")).unwrap();
        ev.check_players(&tr).unwrap();
        (tr, ev)
    }

    const PREP: Prep = Prep {
        mapping: Mapping::METRICA,
        idle_speed_mps: IDLE_SPEED_MPS,
    };

    fn demo(rate: u32, mirror: bool) -> Demo {
        let (tr, ev) = synthetic(rate, mirror, |_, _, _| false);
        let sides = sides(&tr).unwrap();
        let specs = sequences_from_events(&ev, "synthetic", false);
        assert_eq!(specs.len(), 1);
        extract(&tr, &ev, &sides, &specs[0], &PREP)
            .unwrap()
            .unwrap()
    }

    #[test]
    fn actions_follow_known_displacements() {
        let g = Mapping::Grf;
        let m = |d: Vec2| motion_action(d, &g, IDLE_SPEED_MPS);
        assert_eq!(m([0.01, 0.0]), Action::Right);
        assert_eq!(m([-0.01, 0.0001]), Action::Left);
        assert_eq!(m([0.0, -0.01]), Action::Top);
        assert_eq!(m([0.0, 0.01]), Action::Bottom);
        // 45 degrees in metres is not 45 degrees in GRF units (83.6 m vs 54.4 m per unit).
        assert_eq!(m([0.01, 0.01 * X_SCALE / Y_SCALE]), Action::BottomRight);
        assert_eq!(m([-0.01, -0.01 * X_SCALE / Y_SCALE]), Action::TopLeft);
        assert_eq!(m([0.01, -0.01 * X_SCALE / Y_SCALE]), Action::TopRight);
        assert_eq!(m([-0.01, 0.01 * X_SCALE / Y_SCALE]), Action::BottomLeft);
        assert_eq!(m([0.01, 0.01 * 0.2]), Action::Right);
        assert_eq!(
            g.describe(),
            "grf: x = (110 x_m - 55) / 54.4, y = (72 y_m - 36) / 83.6 (GRF engine pitch 110 x 72 m)"
        );
        // 0.0008 u along x per 0.1 s is 0.435 m/s: idle; 0.001 u is 0.544 m/s: moving.
        assert_eq!(m([0.0008, 0.0]), Action::Idle);
        assert_eq!(m([0.001, 0.0]), Action::Right);
        assert_eq!(m([f32::NAN, 0.0]), Action::Idle);
    }

    #[test]
    fn keepers_and_directions_are_found_in_both_orientations() {
        for mirror in [false, true] {
            let (tr, _) = synthetic(10, mirror, |_, _, _| false);
            let s = sides(&tr).unwrap();
            assert_eq!(s.len(), 1);
            assert_eq!(s[0].attacks_right, [!mirror, mirror]);
            assert_eq!(s[0].keeper, [0, 0], "Player1 and Player12");
        }
    }

    #[test]
    fn selection_and_actions_of_a_synthetic_sequence() {
        let d = demo(10, false);
        assert_eq!(
            d.attackers,
            ["Player2", "Player3", "Player10", "Player11"].map(String::from)
        );
        assert_eq!(d.defenders[7], "Player12");
        // The 7 outfield defenders nearest (1, 0): Away k = 1..10 sit at x_m = 0.60 + 0.03 k,
        // y_m = 0.1 + 0.08 k; the 3 farthest in pitch units are dropped.
        let mut want: Vec<(f32, usize)> = (1..11)
            .map(|k| {
                let p = Mapping::METRICA.to_pitch([0.60 + 0.03 * k as f64, 0.1 + 0.08 * k as f64]);
                (dist2(p, [1.0, 0.0]), k)
            })
            .collect();
        want.sort_by(|a, b| a.0.total_cmp(&b.0));
        let want: Vec<String> = want[..7]
            .iter()
            .map(|(_, k)| format!("Player{}", 12 + k))
            .collect();
        assert_eq!(&d.defenders[..7], &want[..]);
        assert!(d.goal);
        assert_eq!((d.recv_frame, d.shot_frame), (102, 106));
        assert_eq!(d.steps.len(), 5);
        let a = |i: usize, k: usize| Action::from_index(d.steps[i].actions[k] as u32).unwrap();
        for t in 0..4 {
            assert_eq!(a(t, 0), Action::Idle, "the assister stands");
            assert_eq!(
                a(t, 1),
                Action::Right,
                "the shooter runs at 4.2 m/s towards goal"
            );
            assert_eq!(a(t, 2), Action::Idle);
            assert_eq!(a(t, 3), Action::Top, "3.6 m/s up the pitch");
        }
        assert_eq!(a(4, 1), Action::Shot);
        assert_eq!(
            a(4, 3),
            Action::Top,
            "the last step uses the frame after the shot"
        );
        assert_eq!(d.start, d.steps[0].pos);
        let p = d.start.attackers[1];
        assert!(
            (p[0] - (2.0 * 0.758 - 1.0)).abs() < 1e-5 && p[1].abs() < 1e-6,
            "{p:?}"
        );
    }

    #[test]
    fn a_mirrored_game_gives_the_same_demonstration() {
        let (a, b) = (demo(10, false), demo(10, true));
        for (s, t) in a.steps.iter().zip(&b.steps) {
            assert_eq!(s.actions, t.actions);
            for (p, q) in s
                .pos
                .attackers
                .iter()
                .chain(&s.pos.defenders)
                .zip(t.pos.attackers.iter().chain(&t.pos.defenders))
            {
                assert!(
                    (p[0] - q[0]).abs() < 1e-5 && (p[1] - q[1]).abs() < 1e-5,
                    "{p:?} vs {q:?}"
                );
            }
        }
        assert_eq!(a.attackers, b.attackers);
        assert_eq!(a.defenders, b.defenders);
    }

    #[test]
    fn twenty_five_hz_is_resampled_to_the_same_ten_hz_steps() {
        let (a, b) = (demo(10, false), demo(25, false));
        assert_eq!(b.steps.len(), 5);
        assert_eq!(b.steps[1].frame, 257.5);
        for (s, t) in a.steps.iter().zip(&b.steps) {
            assert_eq!(s.actions, t.actions);
            for (p, q) in s.pos.attackers.iter().zip(&t.pos.attackers) {
                assert!(
                    (p[0] - q[0]).abs() < 1e-5 && (p[1] - q[1]).abs() < 1e-5,
                    "{p:?} vs {q:?}"
                );
            }
        }
    }

    #[test]
    fn missing_players_skip_and_missing_actors_fail() {
        let run = |hole: &dyn Fn(usize, usize, u32) -> bool| {
            let (tr, ev) = synthetic(10, false, hole);
            let sides = sides(&tr).unwrap();
            let specs = sequences_from_events(&ev, "synthetic", false);
            extract(&tr, &ev, &sides, &specs[0], &PREP).map(|r| r.err())
        };
        assert_eq!(
            run(&|s, k, f| s == 1 && k == 5 && f == 104).unwrap(),
            Some(Skip::PlayersMissing)
        );
        assert_eq!(
            run(&|s, _, f| s == 2 && f == 103).unwrap(),
            Some(Skip::BallMissing)
        );
        // Outside the sequence (before the reception) a gap does not matter.
        assert_eq!(run(&|s, k, f| s == 1 && k == 5 && f == 100).unwrap(), None);
        let e = format!(
            "{:#}",
            run(&|s, k, f| s == 0 && k == 2 && f == 105).unwrap_err()
        );
        assert!(
            e.contains("home.csv line 14") && e.contains("shooter Player3 is NaN at frame 105"),
            "{e}"
        );
    }

    #[test]
    fn frames_the_sequence_needs_must_be_tracked() {
        let (tr, ev) = synthetic(10, false, |_, _, _| false);
        let sides = sides(&tr).unwrap();
        let mut spec = sequences_from_events(&ev, "synthetic", false).remove(0);
        spec.shot_frame = 130;
        let e = format!("{:#}", extract(&tr, &ev, &sides, &spec, &PREP).unwrap_err());
        assert!(
            e.contains("events.csv line 3")
                && e.contains("needs frame 112")
                && e.contains("home.csv"),
            "{e}"
        );
        spec.passer = "Player99".into();
        let e = format!("{:#}", extract(&tr, &ev, &sides, &spec, &PREP).unwrap_err());
        assert!(e.contains("passer Player99 is not in the tracking"), "{e}");
    }

    #[test]
    fn metrica_sample_events_give_the_reference_counts() {
        // reference/pitch-irl.md §15, "loader test expectations".
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/metrica-events");
        for (g, events, passes, shots, goals, strict, relaxed) in [
            (1, 1745, 799, 24, 3, (16, 2), (19, 2)),
            (2, 1935, 964, 24, 5, (14, 3), (17, 4)),
        ] {
            let ev = crate::pitch::metrica::read_events(
                &dir.join(format!("Sample_Game_{g}_RawEventsData.csv")),
            )
            .unwrap();
            assert_eq!(ev.rows.len(), events);
            assert_eq!(ev.rows.iter().filter(|e| e.kind == "PASS").count(), passes);
            assert_eq!(ev.rows.iter().filter(|e| e.kind == "SHOT").count(), shots);
            assert_eq!(ev.rows.iter().filter(|e| e.is_goal()).count(), goals);
            for (relax, want) in [(false, strict), (true, relaxed)] {
                let s = sequences_from_events(&ev, "g", relax);
                assert_eq!(
                    (s.len(), s.iter().filter(|s| s.goal).count()),
                    want,
                    "game {g}, relaxed {relax}"
                );
            }
        }
    }
}
