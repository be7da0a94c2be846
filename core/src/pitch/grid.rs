//! The 5 × 8 half-court grid of the seed paper (`reference/pitch-irl.md` §7): the attacking
//! half (x ∈ [0, 1]) cut into [`ROWS`] rows along x, 0.2 units each (row 0 at the halfway
//! line, row 4 at the goal line), and [`COLS`] columns along y, 0.105 units each (column 0 at
//! the top touchline y = −0.42), in the attacking team's frame (it attacks +x). One cell
//! function, [`cell`], for everything counted or weighted on this grid: the shot-rate weight
//! of the basic reward ([`super::reward`]), the host's shot-rate grid of event files and its
//! position heatmaps.
//!
//! # Edge rule
//!
//! - **Lines**: the inner lines are the f32 values of [`ROW_EDGES`] and [`COL_EDGES`], each the
//!   f32 nearest to its decimal value (0.2, 0.4, …; −0.315, −0.21, …), the columns' exact
//!   negatives of each other about y = 0 (tested).
//! - **On a line**: cells are closed at their low edge and open at their high edge, so a
//!   point exactly on an inner line is in the cell on its + side (the higher index):
//!   x = 0.2 is row 1, y = 0 is column 4, y = −0.315 is column 1. The test is a comparison
//!   with the line (`x >= edge`), not a division, so no rounding moves a point across it.
//! - **Off the grid**: x < 0 (the own half) has no cell (`None`); −0.0 counts as 0 (row 0).
//!   The edge cells are open-ended: row 4 is x ≥ 0.8, so the goal line (x = 1) and beyond
//!   (to +∞) are in it; column 0 is y < −0.315, column 7 is y ≥ 0.315, so the touchlines
//!   (y = ±0.42) and beyond (to ±∞) are in the edge columns.
//! - **NaN** in either coordinate: no cell.

use super::{HALF_LENGTH, HALF_WIDTH, Vec2};

/// Rows of the grid (along x).
pub const ROWS: usize = 5;
/// Columns of the grid (along y).
pub const COLS: usize = 8;

/// Height of a row along x, GRF units: [`HALF_LENGTH`] / [`ROWS`] = 0.2.
pub const ROW_WIDTH: f32 = HALF_LENGTH / ROWS as f32;
/// Width of a column along y, GRF units: 2 · [`HALF_WIDTH`] / [`COLS`] = 0.105.
pub const COL_WIDTH: f32 = 2.0 * HALF_WIDTH / COLS as f32;

/// The lines between rows, GRF units: `ROW_EDGES[i]` is row i's low edge, `ROW_EDGES[ROWS]`
/// the goal line (1.0). `i · 0.2` in f32.
pub const ROW_EDGES: [f32; ROWS + 1] = {
    let mut e = [0.0; ROWS + 1];
    let mut i = 0;
    while i <= ROWS {
        e[i] = i as f32 * ROW_WIDTH;
        i += 1;
    }
    e
};

/// The lines between columns, GRF units: `COL_EDGES[j]` is column j's low edge,
/// `COL_EDGES[0]` and `COL_EDGES[COLS]` the touchlines (∓0.42). Counted from the centre line,
/// `(j − 4) · 0.105` in f32, which makes every line the f32 nearest its decimal value and the
/// grid symmetric (counting from the top touchline, `−0.42 + j · 0.105`, misses 4 of them by
/// an ulp).
pub const COL_EDGES: [f32; COLS + 1] = {
    let mut e = [0.0; COLS + 1];
    let mut j = 0;
    while j <= COLS {
        e[j] = (j as f32 - (COLS / 2) as f32) * COL_WIDTH;
        j += 1;
    }
    e
};

/// The cell `(row, column)` of a point in GRF units (the module's edge rule): `None` in the
/// own half (x < 0) or for NaN; points beyond the goal line or the touchlines are in the
/// edge cells.
pub fn cell(p: Vec2) -> Option<(usize, usize)> {
    let [x, y] = p;
    // −0.0 < 0.0 is false: −0.0 is on the halfway line.
    if x.is_nan() || x < 0.0 || y.is_nan() {
        return None;
    }
    let mut r = 0;
    for e in &ROW_EDGES[1..ROWS] {
        r += (x >= *e) as usize;
    }
    let mut c = 0;
    for e in &COL_EDGES[1..COLS] {
        c += (y >= *e) as usize;
    }
    Some((r, c))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_are_the_nearest_f32_of_their_decimal_values_and_symmetric() {
        assert_eq!(ROW_WIDTH, 0.2);
        assert_eq!(COL_WIDTH, 0.105);
        for (i, e) in ROW_EDGES.iter().enumerate() {
            assert_eq!(*e, (0.2f64 * i as f64) as f32, "row edge {i}");
        }
        for (j, e) in COL_EDGES.iter().enumerate() {
            assert_eq!(*e, (-0.42f64 + 0.105 * j as f64) as f32, "column edge {j}");
            assert_eq!(
                *e,
                -COL_EDGES[COLS - j],
                "column edge {j} mirrors {}",
                COLS - j
            );
        }
        assert_eq!(ROW_EDGES[ROWS], HALF_LENGTH);
        assert_eq!((COL_EDGES[0], COL_EDGES[COLS]), (-HALF_WIDTH, HALF_WIDTH));
    }

    #[test]
    fn a_point_on_a_line_is_in_the_cell_above_it_and_the_f32_below_is_not() {
        for (i, &e) in ROW_EDGES.iter().enumerate().take(ROWS).skip(1) {
            assert_eq!(cell([e, 0.0]), Some((i, 4)), "on row line {i}");
            assert_eq!(
                cell([e.next_down(), 0.0]),
                Some((i - 1, 4)),
                "below row line {i}"
            );
        }
        for (j, &e) in COL_EDGES.iter().enumerate().take(COLS).skip(1) {
            assert_eq!(cell([0.5, e]), Some((2, j)), "on column line {j}");
            assert_eq!(
                cell([0.5, e.next_down()]),
                Some((2, j - 1)),
                "below column line {j}"
            );
        }
        // The written-out decimals land where the rule says.
        assert_eq!(cell([0.2, -0.315]), Some((1, 1)));
        assert_eq!(cell([0.6, 0.105]), Some((3, 5)));
        assert_eq!(cell([0.5, 0.0]), Some((2, 4)));
        assert_eq!(cell([0.5, -0.001]), Some((2, 3)));
        assert_eq!(
            cell([0.5, -1e-9]),
            Some((2, 3)),
            "just above the centre line"
        );
    }

    #[test]
    fn off_the_grid_points_go_to_the_edge_cells_or_nowhere() {
        assert_eq!(cell([0.0, -0.42]), Some((0, 0)));
        assert_eq!(
            cell([-0.0, 0.0]),
            Some((0, 4)),
            "-0.0 is on the halfway line"
        );
        assert_eq!(cell([0.99, 0.419]), Some((4, 7)));
        assert_eq!(
            cell([1.0, 0.42]),
            Some((4, 7)),
            "the goal line and the touchline"
        );
        assert_eq!(cell([1.02, 0.5]), Some((4, 7)));
        assert_eq!(cell([1.01, 0.0]), Some((4, 4)));
        assert_eq!(cell([0.3, -0.5]), Some((1, 0)));
        assert_eq!(cell([f32::INFINITY, f32::NEG_INFINITY]), Some((4, 0)));
        assert_eq!(cell([0.1, f32::INFINITY]), Some((0, 7)));
        assert_eq!(cell([-1e-30, 0.0]), None, "the own half");
        assert_eq!(cell([-0.1, 0.0]), None);
        assert_eq!(cell([f32::NEG_INFINITY, 0.0]), None);
        assert_eq!(cell([f32::NAN, 0.0]), None);
        assert_eq!(cell([0.5, f32::NAN]), None);
    }
}
