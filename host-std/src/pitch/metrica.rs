//! Loaders for the Metrica Sports sample-data CSV layout (github.com/metrica-sports/sample-data),
//! the de facto open format for tracking and event data (`reference/pitch-irl.md` §15).
//!
//! - **Tracking**: one file per team, three header rows (team names in the players' x columns,
//!   jersey numbers, then `Period,Frame,Time [s],PlayerN,,…,Ball,`), then one row per frame of
//!   `period, frame, time, x1, y1, …, ball_x, ball_y` in Metrica's normalised coordinates
//!   ([0, 1]², (0, 0) top left, y down). `NaN` marks an absent player or ball. The Home and Away
//!   files of a game must hold the same frames in the same order.
//! - **Events**: one header row
//!   `Team,Type,Subtype,Period,Start Frame,Start Time [s],End Frame,End Time [s],From,To,Start X,Start Y,End X,End Y`.
//!
//! Files may be plain `.csv` or gzip-compressed `.csv.gz`. Every problem is an error that names
//! the file, the line (counted in the decompressed text, from 1) and what is wrong: a missing
//! column, a row with the wrong number of fields, a value that is not a number, a player with
//! only one of x and y, frames out of order, Home and Away files that disagree, events naming
//! a player the tracking does not know. Nothing is skipped or repaired silently.
//!
//! The frame rate is read from the data (`Frame / Time [s]`): 25 Hz for Metrica's games, 10 Hz
//! for the GRF built-in data set.

use anyhow::{Context, Result, bail};
use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Reads a whole text file, gunzipping it when its name ends in `.gz` (or it starts with the
/// gzip magic number).
pub fn read_text(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let gz = bytes.starts_with(&[0x1f, 0x8b]);
    if gz {
        let mut s = String::new();
        flate2::read::MultiGzDecoder::new(&bytes[..])
            .read_to_string(&mut s)
            .with_context(|| format!("{}: not valid gzip-compressed UTF-8 text", path.display()))?;
        Ok(s)
    } else if path.extension().is_some_and(|e| e == "gz") {
        bail!("{}: named .gz but is not gzip-compressed", path.display())
    } else {
        String::from_utf8(bytes).with_context(|| format!("{}: not UTF-8 text", path.display()))
    }
}

/// Splits one CSV line (double quotes allowed around a field; `""` is a quote inside one).
pub fn split_csv(line: &str) -> Vec<String> {
    let line = line.strip_suffix('\r').unwrap_or(line);
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut cur)),
            c => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// A position value: a finite number, or `NaN` (absent). Anything else is an error message.
fn coord(s: &str) -> Result<f64, String> {
    let t = s.trim();
    if t.eq_ignore_ascii_case("nan") {
        return Ok(f64::NAN);
    }
    if t.is_empty() {
        return Err("empty value (absent positions are written NaN)".into());
    }
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("{t:?} is not a number")),
    }
}

fn integer(s: &str) -> Result<u32, String> {
    let t = s.trim();
    t.parse::<u32>()
        .map_err(|_| format!("{t:?} is not a non-negative integer"))
}

fn number(s: &str) -> Result<f64, String> {
    let t = s.trim();
    match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("{t:?} is not a finite number")),
    }
}

/// One team's tracking file.
#[derive(Clone, Debug)]
pub struct TeamTracking {
    /// The file it was read from.
    pub path: PathBuf,
    /// Team name from the first header row (`Home`, `Away`).
    pub team: String,
    /// Player labels (`PlayerN`) in column order.
    pub players: Vec<String>,
    /// Jersey numbers (second header row), as written.
    pub jerseys: Vec<String>,
    /// The frames, in file order (strictly increasing frame numbers).
    pub rows: Vec<TrackRow>,
}

/// One tracking row.
#[derive(Clone, Debug)]
pub struct TrackRow {
    /// The line of the file (from 1).
    pub line: u32,
    /// Period (half).
    pub period: u8,
    /// Frame number.
    pub frame: u32,
    /// Time in seconds.
    pub time: f64,
    /// Player positions in Metrica's [0, 1] frame, `NaN` when absent, in column order.
    pub players: Vec<[f64; 2]>,
    /// The ball, `NaN` when absent.
    pub ball: [f64; 2],
}

/// Reads one team's tracking file.
pub fn read_team_tracking(path: &Path) -> Result<TeamTracking> {
    let text = read_text(path)?;
    parse_team_tracking(&text, path)
}

/// Parses one team's tracking file from text (`path` names it in errors).
pub fn parse_team_tracking(text: &str, path: &Path) -> Result<TeamTracking> {
    let name = path.display();
    let mut lines = text.lines();
    let mut header = |n: u32| {
        lines.next().map(split_csv).with_context(|| {
            format!("{name} line {n}: missing header row {n} of 3 (the file ends early)")
        })
    };
    let h1 = header(1)?;
    let h2 = header(2)?;
    let h3 = header(3)?;
    for (i, want) in ["Period", "Frame", "Time [s]"].iter().enumerate() {
        match h3.get(i) {
            Some(got) if got.trim() == *want => {}
            Some(got) => bail!(
                "{name} line 3: column {} should be {want:?}, found {got:?}",
                i + 1
            ),
            None => bail!("{name} line 3: missing column {want:?}"),
        }
    }
    // Drop a trailing empty cell (the y column of the ball has an empty header, and so does
    // any trailing comma); pairs (label, empty) follow.
    let mut cols: Vec<&str> = h3[3..].iter().map(|s| s.trim()).collect();
    while cols.last() == Some(&"") {
        cols.pop();
    }
    let mut players = Vec::new();
    let mut have_ball = false;
    let mut i = 0;
    while i < cols.len() {
        let label = cols[i];
        if label.is_empty() {
            bail!(
                "{name} line 3: column {} has an empty label where a player or Ball x column was expected",
                i + 4
            );
        }
        if cols.get(i + 1).is_some_and(|s| !s.is_empty()) {
            bail!(
                "{name} line 3: column {label:?} has no y column (expected an empty header after it)"
            );
        }
        if label == "Ball" {
            have_ball = true;
            if i + 2 < cols.len() {
                bail!("{name} line 3: columns after Ball ({:?})", cols[i + 2]);
            }
            break;
        }
        if players.contains(&label.to_string()) {
            bail!("{name} line 3: player {label:?} appears twice");
        }
        players.push(label.to_string());
        i += 2;
    }
    if !have_ball {
        bail!("{name} line 3: missing column \"Ball\"");
    }
    if players.is_empty() {
        bail!("{name} line 3: no player columns");
    }
    let width = 3 + 2 * players.len() + 2;
    let team_of = |k: usize| {
        h1.get(3 + 2 * k)
            .map(|s| s.trim().to_string())
            .unwrap_or_default()
    };
    let team = team_of(0);
    if team.is_empty() {
        bail!("{name} line 1: no team name above {}", players[0]);
    }
    for (k, p) in players.iter().enumerate() {
        if team_of(k) != team {
            bail!(
                "{name} line 1: team of {p} is {:?}, but the file's first player belongs to {team:?}",
                team_of(k)
            );
        }
    }
    let jerseys = (0..players.len())
        .map(|k| {
            h2.get(3 + 2 * k)
                .map(|s| s.trim().to_string())
                .unwrap_or_default()
        })
        .collect();

    let mut rows: Vec<TrackRow> = Vec::new();
    for (idx, raw) in lines.enumerate() {
        let line = idx as u32 + 4;
        if raw.trim().is_empty() {
            continue;
        }
        let f = split_csv(raw);
        // A trailing comma gives one more (empty) field; accept exactly that.
        let n = if f.len() == width + 1 && f[width].trim().is_empty() {
            width
        } else {
            f.len()
        };
        if n != width {
            bail!(
                "{name} line {line}: {} fields, expected {width} (Period, Frame, Time, x and y of {} players and of the ball)",
                f.len(),
                players.len()
            );
        }
        let at = |col: usize, what: &str, r: Result<f64, String>| {
            r.map_err(|e| anyhow::anyhow!("{name} line {line}: {what} (column {}): {e}", col + 1))
        };
        let period =
            integer(&f[0]).map_err(|e| anyhow::anyhow!("{name} line {line}: Period: {e}"))?;
        let frame =
            integer(&f[1]).map_err(|e| anyhow::anyhow!("{name} line {line}: Frame: {e}"))?;
        let time = at(2, "Time [s]", number(&f[2]))?;
        let mut pos = Vec::with_capacity(players.len());
        for (k, p) in players.iter().enumerate() {
            let c = 3 + 2 * k;
            let x = at(c, &format!("{p} x"), coord(&f[c]))?;
            let y = at(c + 1, &format!("{p} y"), coord(&f[c + 1]))?;
            if x.is_nan() != y.is_nan() {
                bail!("{name} line {line}: {p} has only one of x and y (the other is NaN)");
            }
            pos.push([x, y]);
        }
        let c = 3 + 2 * players.len();
        let bx = at(c, "Ball x", coord(&f[c]))?;
        let by = at(c + 1, "Ball y", coord(&f[c + 1]))?;
        if bx.is_nan() != by.is_nan() {
            bail!("{name} line {line}: the ball has only one of x and y (the other is NaN)");
        }
        let period = u8::try_from(period)
            .map_err(|_| anyhow::anyhow!("{name} line {line}: Period {period} is too large"))?;
        if let Some(prev) = rows.last() {
            if frame <= prev.frame {
                bail!(
                    "{name} line {line}: frame {frame} comes after frame {} (line {}): frames out of order",
                    prev.frame,
                    prev.line
                );
            }
            if period < prev.period {
                bail!(
                    "{name} line {line}: period {period} comes after period {}: periods out of order",
                    prev.period
                );
            }
        }
        rows.push(TrackRow {
            line,
            period,
            frame,
            time,
            players: pos,
            ball: [bx, by],
        });
    }
    Ok(TeamTracking {
        path: path.to_path_buf(),
        team,
        players,
        jerseys,
        rows,
    })
}

/// Where a player's columns are.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlayerRef {
    /// 0 for the Home file's team, 1 for the Away file's.
    pub side: u8,
    /// Column index within that file.
    pub col: usize,
}

/// Both tracking files of a game, joined frame by frame.
#[derive(Clone, Debug)]
pub struct Tracking {
    /// Home and Away.
    pub teams: [TeamTracking; 2],
    /// Frames per second, from `Frame / Time [s]` (`None` when the files hold no frames: a
    /// game whose tracking was kept only around sequences and that has none).
    pub rate_hz: Option<f64>,
    index: HashMap<String, PlayerRef>,
}

impl Tracking {
    /// Reads and joins a game's Home and Away tracking files.
    pub fn read(home: &Path, away: &Path) -> Result<Tracking> {
        let h = read_team_tracking(home)?;
        let a = read_team_tracking(away)?;
        Tracking::join(h, a)
    }

    /// Joins two team files: same frames, same periods and times, same ball, distinct
    /// player labels and team names.
    pub fn join(home: TeamTracking, away: TeamTracking) -> Result<Tracking> {
        let (hn, an) = (
            home.path.display().to_string(),
            away.path.display().to_string(),
        );
        if home.team == away.team {
            bail!(
                "{hn} and {an} are both tracking files of team {:?}",
                home.team
            );
        }
        if home.rows.len() != away.rows.len() {
            bail!(
                "{hn} has {} frames but {an} has {}; the two files must hold the same frames",
                home.rows.len(),
                away.rows.len()
            );
        }
        for (h, a) in home.rows.iter().zip(&away.rows) {
            if h.frame != a.frame || h.period != a.period {
                bail!(
                    "{hn} line {} holds frame {} (period {}) but {an} line {} holds frame {} (period {}); the two files must hold the same frames",
                    h.line,
                    h.frame,
                    h.period,
                    a.line,
                    a.frame,
                    a.period
                );
            }
            let same = |u: f64, v: f64| (u.is_nan() && v.is_nan()) || (u - v).abs() <= 1e-6;
            if !same(h.ball[0], a.ball[0]) || !same(h.ball[1], a.ball[1]) {
                bail!(
                    "{hn} line {} and {an} line {}: the ball differs in frame {} ({:?} vs {:?})",
                    h.line,
                    a.line,
                    h.frame,
                    h.ball,
                    a.ball
                );
            }
        }
        let mut index = HashMap::new();
        for (side, t) in [&home, &away].into_iter().enumerate() {
            for (col, p) in t.players.iter().enumerate() {
                if index
                    .insert(
                        p.clone(),
                        PlayerRef {
                            side: side as u8,
                            col,
                        },
                    )
                    .is_some()
                {
                    bail!("player {p} appears in both {hn} and {an}");
                }
            }
        }
        let rate_hz = if home.rows.is_empty() {
            None
        } else {
            Some(frame_rate(&home)?)
        };
        Ok(Tracking {
            teams: [home, away],
            rate_hz,
            index,
        })
    }

    /// The columns of a player label, if known.
    pub fn player(&self, label: &str) -> Option<&PlayerRef> {
        self.index.get(label)
    }

    /// The team name a side index stands for.
    pub fn team_name(&self, side: u8) -> &str {
        &self.teams[side as usize].team
    }

    /// The side of a team name (`Home` → 0 when the Home file's team is called `Home`).
    pub fn side_of(&self, team: &str) -> Option<u8> {
        self.teams
            .iter()
            .position(|t| t.team == team)
            .map(|s| s as u8)
    }

    /// The row index of a frame number, if tracked.
    pub fn row_of(&self, frame: u32) -> Option<usize> {
        self.teams[0]
            .rows
            .binary_search_by_key(&frame, |r| r.frame)
            .ok()
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.teams[0].rows.len()
    }

    /// True when there are no frames (never, after a successful read).
    pub fn is_empty(&self) -> bool {
        self.teams[0].rows.is_empty()
    }
}

/// The frame rate: `Frame / Time [s]` of the rows, which must agree to within half a frame.
fn frame_rate(t: &TeamTracking) -> Result<f64> {
    let name = t.path.display();
    let Some(r) = t.rows.iter().find(|r| r.time > 0.0) else {
        bail!("{name}: no row with a positive time, so the frame rate is unknown");
    };
    let raw = r.frame as f64 / r.time;
    // Rates are whole numbers of frames per second in practice (25, 10); round when close.
    let rate = if (raw - raw.round()).abs() < 0.01 {
        raw.round()
    } else {
        raw
    };
    for r in &t.rows {
        if (r.time * rate - r.frame as f64).abs() > 0.5 {
            bail!(
                "{name} line {}: time {} s does not match frame {} at {rate} frames per second (read from line {})",
                r.line,
                r.time,
                r.frame,
                t.rows.iter().find(|r| r.time > 0.0).map_or(0, |r| r.line)
            );
        }
    }
    Ok(rate)
}

/// One event row.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// The line of the file (from 1).
    pub line: u32,
    /// `Home` / `Away`.
    pub team: String,
    /// `PASS`, `SHOT`, `SET PIECE`, …
    pub kind: String,
    /// Subtype (may be empty).
    pub subtype: String,
    /// Period.
    pub period: u8,
    /// Start frame.
    pub start_frame: u32,
    /// Start time, seconds.
    pub start_time: f64,
    /// End frame (0 when not applicable).
    pub end_frame: u32,
    /// End time, seconds.
    pub end_time: f64,
    /// The acting player (may be empty).
    pub from: String,
    /// The recipient of a pass (empty otherwise).
    pub to: String,
    /// Start position, Metrica [0, 1] (NaN when not applicable).
    pub start: [f64; 2],
    /// End position.
    pub end: [f64; 2],
}

impl Event {
    /// A `SHOT` whose subtype names a goal (§15: "a goal is a SHOT whose subtype contains GOAL").
    pub fn is_goal(&self) -> bool {
        self.kind == "SHOT" && self.subtype.contains("GOAL")
    }
}

/// The columns of the events layout, in Metrica's order.
pub const EVENT_COLUMNS: [&str; 14] = [
    "Team",
    "Type",
    "Subtype",
    "Period",
    "Start Frame",
    "Start Time [s]",
    "End Frame",
    "End Time [s]",
    "From",
    "To",
    "Start X",
    "Start Y",
    "End X",
    "End Y",
];

/// A game's events.
#[derive(Clone, Debug)]
pub struct Events {
    /// The file it was read from.
    pub path: PathBuf,
    /// The rows, in file order (non-decreasing start frames).
    pub rows: Vec<Event>,
}

/// One data row of a CSV text: its line number (from 1) and its fields.
pub type CsvRow = Result<(usize, Vec<String>)>;

/// A CSV text with a header row: where the `want`ed columns are, and every non-empty data row
/// with its line number (from 1, the header being line 1). A missing header or column, and a
/// row shorter than the header, are errors naming the file and the line.
pub fn csv_table<'t>(
    name: &str,
    text: &'t str,
    want: &[&str],
) -> Result<(Vec<usize>, impl Iterator<Item = CsvRow> + 't)> {
    let mut lines = text.lines();
    let header = split_csv(
        lines
            .next()
            .with_context(|| format!("{name} line 1: empty file (no header row)"))?,
    );
    let col = want
        .iter()
        .map(|w| {
            header
                .iter()
                .position(|h| h.trim() == *w)
                .with_context(|| format!("{name} line 1: missing column {w:?}"))
        })
        .collect::<Result<Vec<usize>>>()?;
    let width = header.len();
    let name = name.to_string();
    let rows = lines
        .enumerate()
        .filter(|(_, raw)| !raw.trim().is_empty())
        .map(move |(idx, raw)| {
            let line = idx + 2;
            let f = split_csv(raw);
            if f.len() < width {
                bail!("{name} line {line}: {} fields, expected {width}", f.len());
            }
            Ok((line, f))
        });
    Ok((col, rows))
}

/// Reads an events file.
pub fn read_events(path: &Path) -> Result<Events> {
    let text = read_text(path)?;
    parse_events(&text, path)
}

/// Parses an events file from text (`path` names it in errors).
pub fn parse_events(text: &str, path: &Path) -> Result<Events> {
    let name = path.display();
    let (col, table) = csv_table(&name.to_string(), text, &EVENT_COLUMNS)?;
    let mut rows: Vec<Event> = Vec::new();
    for row in table {
        let (line, f) = row?;
        let line = line as u32;
        let get = |k: usize| f[col[k]].trim();
        let err =
            |k: usize, e: String| anyhow::anyhow!("{name} line {line}: {}: {e}", EVENT_COLUMNS[k]);
        let int = |k: usize| integer(get(k)).map_err(|e| err(k, e));
        let num = |k: usize| number(get(k)).map_err(|e| err(k, e));
        let pos = |k: usize| coord(get(k)).map_err(|e| err(k, e));
        let team = get(0).to_string();
        if team.is_empty() {
            bail!("{name} line {line}: Team is empty");
        }
        let kind = get(1).to_string();
        if kind.is_empty() {
            bail!("{name} line {line}: Type is empty");
        }
        let period = int(3)?;
        let period = u8::try_from(period).map_err(|_| err(3, format!("{period} is too large")))?;
        let e = Event {
            line,
            team,
            kind,
            subtype: get(2).to_string(),
            period,
            start_frame: int(4)?,
            start_time: num(5)?,
            end_frame: int(6)?,
            end_time: num(7)?,
            from: get(8).to_string(),
            to: get(9).to_string(),
            start: [pos(10)?, pos(11)?],
            end: [pos(12)?, pos(13)?],
        };
        if let Some(prev) = rows.last()
            && (e.period, e.start_frame) < (prev.period, prev.start_frame)
        {
            bail!(
                "{name} line {line}: start frame {} (period {}) comes after start frame {} (period {}, line {}): events out of order",
                e.start_frame,
                e.period,
                prev.start_frame,
                prev.period,
                prev.line
            );
        }
        rows.push(e);
    }
    Ok(Events {
        path: path.to_path_buf(),
        rows,
    })
}

impl Events {
    /// Checks that every `From` / `To` names a player of the tracking, of the event's team
    /// (`To` of a pass: a teammate), and that every team is one of the tracking's.
    pub fn check_players(&self, tr: &Tracking) -> Result<()> {
        let name = self.path.display();
        for e in &self.rows {
            let Some(side) = tr.side_of(&e.team) else {
                bail!(
                    "{name} line {}: team {:?} is neither {:?} nor {:?} of the tracking",
                    e.line,
                    e.team,
                    tr.team_name(0),
                    tr.team_name(1)
                );
            };
            for (what, p) in [("From", &e.from), ("To", &e.to)] {
                if p.is_empty() {
                    continue;
                }
                let Some(r) = tr.player(p) else {
                    bail!(
                        "{name} line {}: {what} names player {p:?}, who is not in the tracking files ({} and {})",
                        e.line,
                        tr.teams[0].path.display(),
                        tr.teams[1].path.display()
                    );
                };
                // Only the actor and a pass recipient must be of the event's team.
                if (what == "From" || e.kind == "PASS") && r.side != side {
                    bail!(
                        "{name} line {}: {what} {p} plays for {} but the event is {}'s",
                        e.line,
                        tr.team_name(r.side),
                        e.team
                    );
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn tracking_text(team: &str, first: u32, n: usize, frames: &[(u32, f64)]) -> String {
        let mut s = String::from(",,,");
        for _ in 0..n {
            s.push_str(&format!("{team},,"));
        }
        s.push_str(",\n,,,");
        for k in 0..n {
            s.push_str(&format!("{},,", first + k as u32));
        }
        s.push_str(",\nPeriod,Frame,Time [s],");
        for k in 0..n {
            s.push_str(&format!("Player{},,", first + k as u32));
        }
        s.push_str("Ball,\n");
        for &(f, t) in frames {
            s.push_str(&format!("1,{f},{t}"));
            for k in 0..n {
                s.push_str(&format!(",0.{}1,0.5", k % 10));
            }
            s.push_str(",0.5,0.5\n");
        }
        s
    }

    fn err_of<T: std::fmt::Debug>(r: Result<T>) -> String {
        format!("{:#}", r.unwrap_err())
    }

    #[test]
    fn a_good_tracking_file_round_trips() {
        let text = tracking_text("Home", 1, 3, &[(1, 0.04), (2, 0.08), (4, 0.16)]);
        let t = parse_team_tracking(&text, Path::new("h.csv")).unwrap();
        assert_eq!(t.team, "Home");
        assert_eq!(t.players, ["Player1", "Player2", "Player3"]);
        assert_eq!(t.jerseys, ["1", "2", "3"]);
        assert_eq!(t.rows.len(), 3);
        assert_eq!(t.rows[2].frame, 4);
        assert_eq!(t.rows[2].line, 6);
        assert_eq!(t.rows[0].players[1], [0.11, 0.5]);
        assert_eq!(frame_rate(&t).unwrap(), 25.0);
    }

    #[test]
    fn gzip_and_plain_read_the_same() {
        use std::io::Write;
        let dir = std::env::temp_dir().join(format!("soccerlab-metrica-gz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let text = tracking_text("Away", 12, 2, &[(10, 1.0), (11, 1.1)]);
        let plain = dir.join("a.csv");
        std::fs::write(&plain, &text).unwrap();
        let gz = dir.join("a.csv.gz");
        let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
        enc.write_all(text.as_bytes()).unwrap();
        std::fs::write(&gz, enc.finish().unwrap()).unwrap();
        let a = read_team_tracking(&plain).unwrap();
        let b = read_team_tracking(&gz).unwrap();
        assert_eq!(a.rows.len(), b.rows.len());
        assert_eq!(a.rows[1].players, b.rows[1].players);
        assert_eq!(frame_rate(&b).unwrap(), 10.0);
        let bad = dir.join("b.csv.gz");
        std::fs::write(&bad, &text).unwrap();
        assert!(err_of(read_team_tracking(&bad)).contains("not gzip"));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn malformed_tracking_is_named_by_file_line_and_problem() {
        let p = Path::new("t.csv");
        let good = tracking_text("Home", 1, 2, &[(1, 0.1), (2, 0.2), (3, 0.3)]);
        // Missing column: no Ball.
        let no_ball = good.replace("Ball,", "");
        let e = err_of(parse_team_tracking(&no_ball, p));
        assert!(e.contains("t.csv line 3") && e.contains("\"Ball\""), "{e}");
        // Missing Frame column.
        let e = err_of(parse_team_tracking(&good.replace("Frame,", "Frames,"), p));
        assert!(e.contains("line 3") && e.contains("\"Frame\""), "{e}");
        // Non-numeric value on line 5.
        let mut lines: Vec<String> = good.lines().map(String::from).collect();
        lines[4] = lines[4].replacen("0.01", "abc", 1);
        let e = err_of(parse_team_tracking(&lines.join("\n"), p));
        assert!(
            e.contains("t.csv line 5") && e.contains("Player1 x") && e.contains("not a number"),
            "{e}"
        );
        // Half-NaN player.
        let mut lines: Vec<String> = good.lines().map(String::from).collect();
        lines[3] = lines[3].replacen("0.01", "NaN", 1);
        let e = err_of(parse_team_tracking(&lines.join("\n"), p));
        assert!(
            e.contains("line 4") && e.contains("only one of x and y"),
            "{e}"
        );
        // Frames out of order.
        let bad = tracking_text("Home", 1, 2, &[(1, 0.1), (3, 0.3), (2, 0.2)]);
        let e = err_of(parse_team_tracking(&bad, p));
        assert!(
            e.contains("t.csv line 6") && e.contains("out of order"),
            "{e}"
        );
        // Wrong field count.
        let mut lines: Vec<String> = good.lines().map(String::from).collect();
        lines[5].push_str(",0.3,0.3");
        let e = err_of(parse_team_tracking(&lines.join("\n"), p));
        assert!(e.contains("line 6") && e.contains("fields"), "{e}");
        // Empty value.
        let mut lines: Vec<String> = good.lines().map(String::from).collect();
        lines[3] = lines[3].replacen(",0.5,", ",,", 1);
        let e = err_of(parse_team_tracking(&lines.join("\n"), p));
        assert!(e.contains("line 4") && e.contains("empty value"), "{e}");
        // Truncated header.
        let e = err_of(parse_team_tracking(",,,Home,,\n", p));
        assert!(e.contains("line 2") && e.contains("header"), "{e}");
        // Time inconsistent with the rate.
        let bad = tracking_text("Home", 1, 2, &[(1, 0.1), (2, 0.2), (3, 0.9)]);
        let e = err_of(frame_rate(&parse_team_tracking(&bad, p).unwrap()));
        assert!(
            e.contains("t.csv line 6") && e.contains("does not match frame"),
            "{e}"
        );
    }

    #[test]
    fn home_and_away_must_agree() {
        let h = parse_team_tracking(
            &tracking_text("Home", 1, 2, &[(1, 0.1), (2, 0.2)]),
            Path::new("h.csv"),
        )
        .unwrap();
        let a = parse_team_tracking(
            &tracking_text("Away", 3, 2, &[(1, 0.1), (3, 0.3)]),
            Path::new("a.csv"),
        )
        .unwrap();
        let e = err_of(Tracking::join(h.clone(), a));
        assert!(
            e.contains("h.csv line 5") && e.contains("a.csv line 5") && e.contains("same frames"),
            "{e}"
        );
        let a = parse_team_tracking(
            &tracking_text("Away", 2, 2, &[(1, 0.1), (2, 0.2)]),
            Path::new("a.csv"),
        )
        .unwrap();
        let e = err_of(Tracking::join(h.clone(), a));
        assert!(e.contains("Player2") && e.contains("both"), "{e}");
        let a = parse_team_tracking(
            &tracking_text("Away", 3, 2, &[(1, 0.1), (2, 0.2)]),
            Path::new("a.csv"),
        )
        .unwrap();
        let t = Tracking::join(h, a).unwrap();
        assert_eq!(t.rate_hz, Some(10.0));
        assert_eq!(t.player("Player4"), Some(&PlayerRef { side: 1, col: 1 }));
        assert_eq!(t.row_of(2), Some(1));
    }

    const EVENTS: &str = "Team,Type,Subtype,Period,Start Frame,Start Time [s],End Frame,End Time [s],From,To,Start X,Start Y,End X,End Y\n\
Home,PASS,,1,1,0.1,2,0.2,Player1,Player2,0.5,0.5,0.6,0.5\n\
Home,SHOT,ON TARGET-GOAL,1,2,0.2,3,0.3,Player2,,0.6,0.5,1.0,0.5\n\
Away,SET PIECE,KICK OFF,1,4,0.4,0,0,Player3,,NaN,NaN,NaN,NaN\n";

    #[test]
    fn a_good_events_file_round_trips() {
        let ev = parse_events(EVENTS, Path::new("e.csv")).unwrap();
        assert_eq!(ev.rows.len(), 3);
        assert_eq!(ev.rows[0].to, "Player2");
        assert!(ev.rows[1].is_goal());
        assert_eq!(ev.rows[1].line, 3);
        assert!(ev.rows[2].start[0].is_nan());
        assert_eq!(ev.rows[2].end_frame, 0);
    }

    #[test]
    fn malformed_events_are_named_by_file_line_and_problem() {
        let p = Path::new("e.csv");
        let e = err_of(parse_events(&EVENTS.replacen("Subtype,", "Sub,", 1), p));
        assert!(
            e.contains("e.csv line 1") && e.contains("missing column \"Subtype\""),
            "{e}"
        );
        let e = err_of(parse_events(
            &EVENTS.replacen(",0.6,0.5,1.0", ",x,0.5,1.0", 1),
            p,
        ));
        assert!(
            e.contains("e.csv line 3") && e.contains("Start X") && e.contains("not a number"),
            "{e}"
        );
        let e = err_of(parse_events(&EVENTS.replacen("1,4,0.4", "1,0,0.4", 1), p));
        assert!(
            e.contains("e.csv line 4") && e.contains("out of order"),
            "{e}"
        );
        let e = err_of(parse_events(
            &EVENTS.replacen(
                "Home,SHOT,ON TARGET-GOAL,1,2",
                "Home,SHOT,ON TARGET-GOAL,1,two",
                1,
            ),
            p,
        ));
        assert!(e.contains("line 3") && e.contains("Start Frame"), "{e}");
        // Unknown players and wrong teams, against a tracking of Player1..4.
        let h = parse_team_tracking(
            &tracking_text("Home", 1, 2, &[(1, 0.1), (2, 0.2)]),
            Path::new("h.csv"),
        )
        .unwrap();
        let a = parse_team_tracking(
            &tracking_text("Away", 3, 2, &[(1, 0.1), (2, 0.2)]),
            Path::new("a.csv"),
        )
        .unwrap();
        let tr = Tracking::join(h, a).unwrap();
        parse_events(EVENTS, p).unwrap().check_players(&tr).unwrap();
        let ev = parse_events(&EVENTS.replacen("Player2,,", "Player9,,", 1), p).unwrap();
        let e = err_of(ev.check_players(&tr));
        assert!(
            e.contains("e.csv line 3")
                && e.contains("Player9")
                && e.contains("not in the tracking"),
            "{e}"
        );
        let ev =
            parse_events(&EVENTS.replacen("Player1,Player2", "Player1,Player3", 1), p).unwrap();
        let e = err_of(ev.check_players(&tr));
        assert!(
            e.contains("e.csv line 2") && e.contains("plays for Away"),
            "{e}"
        );
        let ev = parse_events(&EVENTS.replacen("Away,SET", "Visitors,SET", 1), p).unwrap();
        let e = err_of(ev.check_players(&tr));
        assert!(e.contains("e.csv line 4") && e.contains("Visitors"), "{e}");
    }
}
