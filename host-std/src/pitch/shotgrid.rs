//! The shot-rate grid of the seed paper's basic reward (`reference/pitch-irl.md` §7): the
//! attacking half cut into **5 cells along x** (x ∈ [0, 1] in steps of 0.2; cell 0 at the
//! halfway line, cell 4 at the goal line) and **8 along y** (y ∈ [−0.42, 0.42] in steps of
//! 0.105; cell 0 at the top touchline), in the shooting team's frame (it attacks +x). The
//! cells and their edge rule are the core's, [`soccerlab_core::pitch::grid`], which the
//! environment's shot reward uses too.
//!
//! Each cell counts the shots taken from it (a SHOT event's start position) and their goals.
//! Two weights are written:
//!
//! - `rate`: shot success, goals / shots, smoothed towards the pooled success rate p̄ of all
//!   the shots in the grid with a Beta prior of strength `k` pseudo-shots (default 2):
//!   `rate = (goals + k·p̄) / (shots + k)`. An empty cell gets p̄; a cell with many shots
//!   keeps its own rate. (A plain Laplace prior, k = 2 centred on ½, would give empty cells a
//!   success rate of 50 %, far above any real one.)
//! - `share`: the paper's "share of real shots taken from that cell", Laplace-smoothed:
//!   `(shots + 1) / (N + 40)`.
//!
//! A shot exactly on a line counts in the cell above it (the higher index); positions beyond
//! the lines (x > 1, |y| > 0.42) count in the edge cells; shots from the team's own half
//! (x < 0) and shots without a position are counted apart and left out
//! ([`grid::cell`]).

use super::metrica::Events;
use super::prep::{Mapping, orient};
use anyhow::{Context, Result, bail};
use serde::Serialize;
use soccerlab_core::pitch::Vec2;
use soccerlab_core::pitch::grid::{self, COL_EDGES, ROW_EDGES};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Cells along x (the length of the attacking half): the core grid's rows.
pub const X_CELLS: usize = grid::ROWS;
/// Cells along y (the width): the core grid's columns.
pub const Y_CELLS: usize = grid::COLS;
/// Default prior strength (pseudo-shots at the pooled rate).
pub const PRIOR_SHOTS: f64 = 2.0;

/// Shot and goal counts per cell.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ShotGrid {
    /// Shots per cell, `[x][y]`.
    pub shots: [[u32; Y_CELLS]; X_CELLS],
    /// Goals per cell.
    pub goals: [[u32; Y_CELLS]; X_CELLS],
    /// Shots from the own half (left out).
    pub own_half: u32,
    /// Shots without a position (left out).
    pub no_position: u32,
}

impl ShotGrid {
    /// Counts one shot.
    pub fn add(&mut self, p: Vec2, goal: bool) {
        if p[0].is_nan() || p[1].is_nan() {
            self.no_position += 1;
            return;
        }
        match grid::cell(p) {
            Some((x, y)) => {
                self.shots[x][y] += 1;
                self.goals[x][y] += goal as u32;
            }
            None => self.own_half += 1,
        }
    }

    /// Adds another grid's counts.
    pub fn merge(&mut self, o: &ShotGrid) {
        for x in 0..X_CELLS {
            for y in 0..Y_CELLS {
                self.shots[x][y] += o.shots[x][y];
                self.goals[x][y] += o.goals[x][y];
            }
        }
        self.own_half += o.own_half;
        self.no_position += o.no_position;
    }

    /// Shots and goals inside the grid.
    pub fn totals(&self) -> (u32, u32) {
        let s = self.shots.iter().flatten().sum();
        let g = self.goals.iter().flatten().sum();
        (s, g)
    }

    /// The pooled success rate of the shots in the grid (0 when there are none).
    pub fn pooled_rate(&self) -> f64 {
        let (s, g) = self.totals();
        if s == 0 { 0.0 } else { g as f64 / s as f64 }
    }

    /// The smoothed success rate of a cell (module doc).
    pub fn rate(&self, x: usize, y: usize, prior: f64) -> f64 {
        let (n, g) = (self.shots[x][y] as f64, self.goals[x][y] as f64);
        if n + prior == 0.0 {
            return self.pooled_rate();
        }
        (g + prior * self.pooled_rate()) / (n + prior)
    }

    /// The Laplace-smoothed share of shots of a cell.
    pub fn share(&self, x: usize, y: usize) -> f64 {
        let (n, _) = self.totals();
        (self.shots[x][y] as f64 + 1.0) / (n as f64 + (X_CELLS * Y_CELLS) as f64)
    }

    /// The grid as CSV, one row per cell (x cell, then y cell).
    pub fn to_csv(&self, prior: f64) -> String {
        let mut s = String::from("x_cell,y_cell,x_lo,x_hi,y_lo,y_hi,shots,goals,rate,share\n");
        for x in 0..X_CELLS {
            for y in 0..Y_CELLS {
                let _ = writeln!(
                    s,
                    "{x},{y},{:.1},{:.1},{:.3},{:.3},{},{},{:.4},{:.4}",
                    ROW_EDGES[x],
                    ROW_EDGES[x + 1],
                    COL_EDGES[y],
                    COL_EDGES[y + 1],
                    self.shots[x][y],
                    self.goals[x][y],
                    self.rate(x, y, prior),
                    self.share(x, y)
                );
            }
        }
        s
    }

    /// Reads the counts back from [`ShotGrid::to_csv`]'s layout (`name` is used in errors).
    pub fn from_csv(text: &str, name: &str) -> Result<ShotGrid> {
        let mut g = ShotGrid::default();
        let mut lines = text.lines();
        let head = lines
            .next()
            .with_context(|| format!("{name} line 1: empty file"))?;
        if !head.starts_with("x_cell,y_cell,x_lo,x_hi,y_lo,y_hi,shots,goals") {
            bail!("{name} line 1: not a shot-grid header: {head:?}");
        }
        let mut seen = 0;
        for (i, l) in lines.enumerate() {
            let f: Vec<&str> = l.split(',').collect();
            let n = |k: usize| -> Result<u32> {
                f.get(k)
                    .and_then(|v| v.trim().parse().ok())
                    .with_context(|| {
                        format!("{name} line {}: column {} is not a count", i + 2, k + 1)
                    })
            };
            let (x, y) = (n(0)? as usize, n(1)? as usize);
            if x >= X_CELLS || y >= Y_CELLS {
                bail!(
                    "{name} line {}: cell ({x}, {y}) is outside the 5 x 8 grid",
                    i + 2
                );
            }
            g.shots[x][y] = n(6)?;
            g.goals[x][y] = n(7)?;
            seen += 1;
        }
        if seen != X_CELLS * Y_CELLS {
            bail!("{name}: {seen} cells, expected {}", X_CELLS * Y_CELLS);
        }
        Ok(g)
    }

    /// A readable table: per cell `goals/shots` and the smoothed rate, the goal on the right.
    pub fn table(&self, prior: f64) -> String {
        let mut s = String::new();
        let (n, g) = self.totals();
        let _ = writeln!(
            s,
            "shot-rate grid: {n} shots, {g} goals in the attacking half (pooled rate {:.3}); {} from the own half and {} without a position left out",
            self.pooled_rate(),
            self.own_half,
            self.no_position
        );
        let _ = writeln!(
            s,
            "rows: y cells (top touchline first); columns: x cells (halfway line first, goal line last)"
        );
        let _ = writeln!(
            s,
            "each entry: goals/shots -> smoothed rate (prior {prior} pseudo-shots at the pooled rate)"
        );
        for y in 0..Y_CELLS {
            let mut row = format!("y{y} ");
            for x in 0..X_CELLS {
                let _ = write!(
                    row,
                    " {:>9} {:.2}",
                    format!("{}/{}", self.goals[x][y], self.shots[x][y]),
                    self.rate(x, y, prior)
                );
            }
            let _ = writeln!(s, "{row}");
        }
        s
    }
}

/// Which way each (team, period) attacks: +x when most of its shots start at Metrica x > 0.5.
/// For event files without tracking.
pub fn directions_from_shots(ev: &Events) -> BTreeMap<(String, u8), bool> {
    let mut votes: BTreeMap<(String, u8), (u32, u32)> = BTreeMap::new();
    for e in ev
        .rows
        .iter()
        .filter(|e| e.kind == "SHOT" && !e.start[0].is_nan())
    {
        let v = votes.entry((e.team.clone(), e.period)).or_default();
        if e.start[0] > 0.5 { v.0 += 1 } else { v.1 += 1 }
    }
    votes.into_iter().map(|(k, (r, l))| (k, r >= l)).collect()
}

/// The grid of one events file's SHOT events. `attacks_right(team, period)` gives the
/// direction of play (from the tracking, or [`directions_from_shots`]).
pub fn grid_of_events(
    ev: &Events,
    mapping: &Mapping,
    attacks_right: impl Fn(&str, u8) -> Option<bool>,
) -> Result<ShotGrid> {
    let mut g = ShotGrid::default();
    for e in ev.rows.iter().filter(|e| e.kind == "SHOT") {
        if e.start[0].is_nan() || e.start[1].is_nan() {
            g.no_position += 1;
            continue;
        }
        let right = attacks_right(&e.team, e.period).with_context(|| {
            format!(
                "{} line {}: no direction of play known for {} in period {}",
                ev.path.display(),
                e.line,
                e.team,
                e.period
            )
        })?;
        g.add(orient(mapping.to_pitch(e.start), right), e.is_goal());
    }
    Ok(g)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shots_are_counted_in_the_core_grid_cells() {
        let mut g = ShotGrid::default();
        g.add([0.2, -0.315], true); // on two lines: the cell above both
        g.add([1.02, 0.5], false); // beyond the corner: the edge cell
        g.add([-0.1, 0.0], false);
        assert_eq!((g.shots[1][1], g.goals[1][1]), (1, 1));
        assert_eq!(g.shots[4][7], 1);
        assert_eq!((g.totals(), g.own_half), ((2, 1), 1));
        let csv = g.to_csv(PRIOR_SHOTS);
        assert!(csv.contains("\n1,1,0.2,0.4,-0.315,-0.210,1,1,"), "{csv}");
        assert!(csv.contains("\n4,7,0.8,1.0,0.315,0.420,1,0,"), "{csv}");
    }

    #[test]
    fn smoothing_pulls_sparse_cells_to_the_pooled_rate_and_round_trips() {
        let mut g = ShotGrid::default();
        for i in 0..10 {
            g.add([0.9, 0.0], i < 5);
        }
        g.add([0.5, 0.3], true);
        g.add([-0.5, 0.0], false);
        g.add([f32::NAN, 0.0], false);
        let p = g.pooled_rate();
        assert!((p - 6.0 / 11.0).abs() < 1e-12);
        assert!((g.rate(0, 0, 2.0) - p).abs() < 1e-12);
        assert!((g.rate(4, 4, 2.0) - (5.0 + 2.0 * p) / 12.0).abs() < 1e-12);
        assert_eq!((g.own_half, g.no_position), (1, 1));
        let back = ShotGrid::from_csv(&g.to_csv(2.0), "g.csv").unwrap();
        assert_eq!(back.shots, g.shots);
        assert_eq!(back.goals, g.goals);
        let share_sum: f64 = (0..5)
            .flat_map(|x| (0..8).map(move |y| (x, y)))
            .map(|(x, y)| g.share(x, y))
            .sum();
        assert!((share_sum - 1.0).abs() < 1e-9);
    }
}
