//! The rules of one Grid Soccer cycle, as a pure function of the board, the actions and a
//! source of chance.
//!
//! This follows `SoccerSimulator.cs` of sinairv/GridSoccerSimulator (`UpdateActionForPlayer`,
//! `PerformPendingUpdates`, `MathUtils.cs`) step for step, in integer arithmetic:
//!
//! 1. each desired cell is the current cell plus the move; an owner crossing the goal line
//!    inside the goal rows scores at once and every other action is void; other off-field
//!    cells are clamped per coordinate;
//! 2. same-cell conflicts are resolved in index order until none remain (two movers: a fair
//!    coin sends one back; a mover and a stayer: the mover goes back; swaps pass through);
//! 3. ownership is decided (the lottery, the bump, passes and interceptions).
//!
//! Distances that GSS computes with `Math.Sqrt` in `double` are compared here as exact
//! squared integers, which decides every comparison the same way (equal rationals divide to
//! equal doubles, and `d < 1.5` is `4 cross^2 < 9 len^2`).
//!
//! Chance enters only through [`Chance`], so the same code drives the live environment (a
//! seeded [`Rng`]) and the exact enumeration of outcomes behind the
//! dynamic-programming agent's model ([`crate::grid::dp`]).

use super::config::{Config, Ownership};
use crate::rng::Rng;

/// Most players on the field (11 v 11).
pub const MAX_PLAYERS: usize = crate::env::MAX_AGENTS;

/// A cell: 1-based row (1 = north) and column (1 = next to the left goal line).
///
/// Coordinates are `i8`: fields are at most 100 x 100 ([`super::config::MAX_SIDE`]), so a
/// cell and the step past a border (101, or 0) always fit, and a whole board of 22 players
/// is 44 bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Cell {
    /// Row, 1 at the top.
    pub row: i8,
    /// Column, 1 next to the left goal.
    pub col: i8,
}

impl Cell {
    /// A cell.
    pub const fn new(row: i8, col: i8) -> Cell {
        Cell { row, col }
    }

    /// Squared Euclidean distance.
    pub const fn dist2(self, o: Cell) -> i32 {
        let dr = (self.row - o.row) as i32;
        let dc = (self.col - o.col) as i32;
        dr * dr + dc * dc
    }

    /// Manhattan distance.
    pub const fn manhattan(self, o: Cell) -> i32 {
        ((self.row - o.row) as i32).abs() + ((self.col - o.col) as i32).abs()
    }

    /// Chebyshev distance (GSS visibility and pass distance).
    pub const fn chebyshev(self, o: Cell) -> i32 {
        let dr = ((self.row - o.row) as i32).abs();
        let dc = ((self.col - o.col) as i32).abs();
        if dr > dc { dr } else { dc }
    }
}

/// The two teams. The left team attacks east and kicks off first.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// Attacks the right goal (east).
    Left,
    /// Attacks the left goal (west); sees the field rotated by 180 degrees.
    Right,
}

impl Side {
    /// The other side.
    pub const fn other(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }

    /// 0 for left, 1 for right.
    pub const fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
        }
    }
}

/// A move direction, in GSS's enum order (Hold is index 0 of the action space).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dir {
    /// East, column + 1.
    E,
    /// South, row + 1.
    S,
    /// West.
    W,
    /// North.
    N,
    /// North-east.
    NE,
    /// South-east.
    SE,
    /// South-west.
    SW,
    /// North-west.
    NW,
}

impl Dir {
    /// All directions in action-index order (action `1 + i`).
    pub const ALL: [Dir; 8] = [
        Dir::E,
        Dir::S,
        Dir::W,
        Dir::N,
        Dir::NE,
        Dir::SE,
        Dir::SW,
        Dir::NW,
    ];

    /// (row, col) offset.
    #[inline(always)]
    pub const fn delta(self) -> (i8, i8) {
        // A table lookup: this sits on the hottest path of every step.
        const DELTAS: [(i8, i8); 8] = [
            (0, 1),
            (1, 0),
            (0, -1),
            (-1, 0),
            (-1, 1),
            (1, 1),
            (1, -1),
            (-1, -1),
        ];
        DELTAS[self as usize]
    }

    /// The direction seen from the other side (rotated by 180 degrees).
    pub const fn mirrored(self) -> Dir {
        match self {
            Dir::E => Dir::W,
            Dir::S => Dir::N,
            Dir::W => Dir::E,
            Dir::N => Dir::S,
            Dir::NE => Dir::SW,
            Dir::SE => Dir::NW,
            Dir::SW => Dir::NE,
            Dir::NW => Dir::SE,
        }
    }
}

/// One player's action.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    /// Stay (also what a player that sends nothing does).
    Hold,
    /// Step one cell.
    Move(Dir),
    /// Pass to the `k`-th teammate (teammates in team order, skipping oneself).
    Pass(u8),
}

impl Action {
    /// Decodes an action index of a rule set: moves first (Hold, E, S, W, N[, NE, SE, SW, NW]),
    /// then one pass per teammate. `None` when out of range.
    pub const fn from_index(index: u32, cfg: &Config) -> Option<Action> {
        let moves = cfg.moves.count();
        if index == 0 {
            Some(Action::Hold)
        } else if index < moves {
            Some(Action::Move(Dir::ALL[index as usize - 1]))
        } else if index < moves + cfg.pass_count() {
            Some(Action::Pass((index - moves) as u8))
        } else {
            None
        }
    }

    /// The action's index in a rule set's action space.
    pub const fn index(self, cfg: &Config) -> u32 {
        match self {
            Action::Hold => 0,
            Action::Move(d) => d as u32 + 1,
            Action::Pass(k) => cfg.moves.count() + k as u32,
        }
    }

    /// The same action seen from the other side.
    pub const fn mirrored(self) -> Action {
        match self {
            Action::Move(d) => Action::Move(d.mirrored()),
            other => other,
        }
    }

    /// The (row, col) offset the action asks for.
    pub const fn delta(self) -> (i8, i8) {
        match self {
            Action::Move(d) => d.delta(),
            _ => (0, 0),
        }
    }
}

/// The source of every random decision of a cycle.
pub trait Chance {
    /// A fair coin (`NextDouble() < 0.5` in GSS); true sends the first player of a pair back.
    fn coin(&mut self) -> bool;
    /// An index drawn with probability proportional to `weights`.
    fn pick(&mut self, weights: &[u32]) -> usize;
    /// True with probability `p`.
    fn bernoulli(&mut self, p: f32) -> bool;
}

impl Chance for Rng {
    #[inline]
    fn coin(&mut self) -> bool {
        Rng::coin(self)
    }
    #[inline]
    fn pick(&mut self, weights: &[u32]) -> usize {
        self.weighted(weights)
    }
    #[inline]
    fn bernoulli(&mut self, p: f32) -> bool {
        self.chance(p)
    }
}

/// Positions and ball owner. Players `0..n` are the left team, `n..2n` the right team,
/// each in uniform-number order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Board {
    /// Cells of the players, absolute frame.
    pub pos: [Cell; MAX_PLAYERS],
    /// Index of the player who has the ball (the ball is always on a player).
    pub owner: u8,
    /// Players per team.
    pub team_size: u8,
}

impl Board {
    /// Number of players on the field.
    #[inline]
    pub const fn players(&self) -> usize {
        2 * self.team_size as usize
    }

    /// The side of player `i`.
    #[inline]
    pub const fn side(&self, i: usize) -> Side {
        if i < self.team_size as usize {
            Side::Left
        } else {
            Side::Right
        }
    }
}

/// What one cycle did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Resolution {
    /// Positions and owner after the cycle (before any kick-off reset).
    pub board: Board,
    /// The side whose goal the ball crossed, if any (own goals included).
    pub goal_against: Option<Side>,
    /// Bit `i` set: player `i`'s move was clamped by the touch-line.
    pub clamped: u32,
}

/// Precomputed geometry of a rule set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rules {
    /// The configuration.
    pub cfg: Config,
    /// First goal row.
    pub goal_lo: i8,
    /// Last goal row.
    pub goal_hi: i8,
    /// Effective Chebyshev pass distance (0 in the config means the whole field).
    pub pass_distance: i32,
}

impl Rules {
    /// Geometry for a (validated) configuration.
    pub const fn new(cfg: Config) -> Rules {
        let (goal_lo, goal_hi) = cfg.goal_rows();
        let pass_distance = if cfg.pass_distance == 0 {
            if cfg.rows > cfg.cols {
                cfg.rows as i32
            } else {
                cfg.cols as i32
            }
        } else {
            cfg.pass_distance as i32
        };
        Rules {
            cfg,
            goal_lo,
            goal_hi,
            pass_distance,
        }
    }

    /// Is row `r` a goal row?
    #[inline]
    pub const fn in_goal_rows(&self, r: i8) -> bool {
        self.goal_lo <= r && r <= self.goal_hi
    }

    /// `IsBallBehindGoal`: the side whose goal a ball carried from `from` to `to` enters.
    #[inline]
    pub const fn goal_entered(&self, from: Cell, to: Cell) -> Option<Side> {
        if self.in_goal_rows(from.row) && self.in_goal_rows(to.row) {
            if to.col < 1 {
                return Some(Side::Left);
            } else if to.col > self.cfg.cols as i8 {
                return Some(Side::Right);
            }
        }
        None
    }

    /// Rotates a cell by 180 degrees (the right team's frame, both ways).
    #[inline]
    pub const fn rotate(&self, c: Cell) -> Cell {
        Cell {
            row: self.cfg.rows as i8 - c.row + 1,
            col: self.cfg.cols as i8 - c.col + 1,
        }
    }

    /// Plays one cycle. `actions` are in the absolute frame, one per player.
    #[inline]
    pub fn resolve<C: Chance>(
        &self,
        board: &Board,
        actions: &[Action],
        chance: &mut C,
    ) -> Resolution {
        if board.players() == 2 {
            self.resolve_duel(board, actions[0], actions[1], chance)
        } else {
            self.resolve_general(board, actions, chance)
        }
    }

    /// Step 1 for one player: its desired cell, or the goal it scores.
    #[inline(always)]
    fn arrive(&self, from: Cell, action: Action, owns: bool) -> Result<(Cell, bool), Side> {
        let (dr, dc) = action.delta();
        let want = Cell::new(from.row + dr, from.col + dc);
        if owns && let Some(side) = self.goal_entered(from, want) {
            return Err(side);
        }
        let fixed = Cell::new(
            want.row.clamp(1, self.cfg.rows as i8),
            want.col.clamp(1, self.cfg.cols as i8),
        );
        Ok((fixed, fixed != want))
    }

    /// The general cycle, for any number of players.
    pub fn resolve_general<C: Chance>(
        &self,
        board: &Board,
        actions: &[Action],
        chance: &mut C,
    ) -> Resolution {
        let n = board.players();
        let owner = board.owner as usize;
        let old = &board.pos;

        // 1. Refinement on arrival.
        let mut desired = *old;
        let mut clamped = 0u32;
        for i in 0..n {
            match self.arrive(old[i], actions[i], i == owner) {
                Err(side) => {
                    return Resolution {
                        board: *board,
                        goal_against: Some(side),
                        clamped: 0,
                    };
                }
                Ok((cell, c)) => {
                    desired[i] = cell;
                    clamped |= (c as u32) << i;
                }
            }
        }

        // 2. Positioning conflicts, scanned in index order until none remain. Each fix turns
        // a mover into a stayer, so at most n passes are needed; the bound guards the loop
        // against boards that break the one-player-per-cell invariant.
        let mut new = desired;
        let mut passes = 0;
        loop {
            let mut found = false;
            for i in 0..n {
                let Some(j) = (0..n).find(|&j| j != i && new[j] == new[i]) else {
                    continue;
                };
                let i_moved = new[i] != old[i];
                let j_moved = new[j] != old[j];
                if i_moved && j_moved {
                    found = true;
                    if chance.coin() {
                        new[i] = old[i];
                    } else {
                        new[j] = old[j];
                    }
                } else if j_moved {
                    found = true;
                    new[j] = old[j];
                } else if i_moved {
                    found = true;
                    new[i] = old[i];
                }
            }
            passes += 1;
            if !found || passes > n + 1 {
                break;
            }
        }

        // 3. Ball ownership.
        let next_owner = self.next_owner(board, actions, &desired[..n], &new[..n], clamped, chance);
        let mut out = *board;
        out.pos = new;
        out.owner = next_owner as u8;
        Resolution {
            board: out,
            goal_against: None,
            clamped,
        }
    }

    /// The same cycle for exactly two players, with the conflict loop unrolled: one pair,
    /// resolved in one fix (a bounced mover returns to its own cell, which the other player
    /// cannot occupy), with the same coin draw in the same order as the general loop. The
    /// exhaustive test `duel_path_equals_general_path` checks every board, action pair and
    /// branch of chance of the 6 x 8 field against [`Rules::resolve_general`].
    #[inline]
    pub fn resolve_duel<C: Chance>(
        &self,
        board: &Board,
        a0: Action,
        a1: Action,
        chance: &mut C,
    ) -> Resolution {
        let owner = board.owner as usize;
        let old = [board.pos[0], board.pos[1]];
        let (d0, c0) = match self.arrive(old[0], a0, owner == 0) {
            Ok(x) => x,
            Err(side) => {
                return Resolution {
                    board: *board,
                    goal_against: Some(side),
                    clamped: 0,
                };
            }
        };
        let (d1, c1) = match self.arrive(old[1], a1, owner == 1) {
            Ok(x) => x,
            Err(side) => {
                return Resolution {
                    board: *board,
                    goal_against: Some(side),
                    clamped: 0,
                };
            }
        };
        let clamped = c0 as u32 | (c1 as u32) << 1;
        let desired = [d0, d1];
        let mut new = desired;
        if new[0] == new[1] {
            let m0 = new[0] != old[0];
            let m1 = new[1] != old[1];
            if m0 && m1 {
                if chance.coin() {
                    new[0] = old[0];
                } else {
                    new[1] = old[1];
                }
            } else if m1 {
                new[1] = old[1];
            } else if m0 {
                new[0] = old[0];
            }
        }
        let next_owner = self.next_owner(board, &[a0, a1], &desired, &new, clamped, chance);
        let mut out = *board;
        out.pos[0] = new[0];
        out.pos[1] = new[1];
        out.owner = next_owner as u8;
        Resolution {
            board: out,
            goal_against: None,
            clamped,
        }
    }

    #[inline]
    fn next_owner<C: Chance>(
        &self,
        board: &Board,
        actions: &[Action],
        desired: &[Cell],
        new: &[Cell],
        clamped: u32,
        chance: &mut C,
    ) -> usize {
        let n = board.players();
        let owner = board.owner as usize;
        let old = &board.pos;
        let ball = old[owner];

        // The owner's effective action: invalid passes are holds; a move clamped to the
        // owner's own cell is a hold where the rule set says so.
        let mut act = actions[owner];
        if let Action::Pass(k) = act {
            match self.teammate(board, owner, k) {
                Some(t) if new[owner].chebyshev(new[t]) <= self.pass_distance => {}
                _ => act = Action::Hold,
            }
        }
        let wall_push_is_hold = match self.cfg.ownership {
            Ownership::Lottery {
                wall_push_is_hold, ..
            } => wall_push_is_hold,
            Ownership::Tackle { .. } => true,
        };
        if wall_push_is_hold && clamped & (1 << owner) != 0 && desired[owner] == old[owner] {
            act = Action::Hold;
        }

        match act {
            Action::Hold => {
                // Every other player who wanted the ball's cell challenges.
                let (challengers, k) = claimants(n, owner, actions, desired, ball);
                self.contest(owner, &challengers[..k], chance)
            }
            Action::Pass(k) => {
                // Validated above.
                let passee = self.teammate(board, owner, k).unwrap_or(owner);
                self.pass_receiver(n, owner, passee, new, chance)
            }
            Action::Move(_) => {
                if new[owner] == desired[owner] {
                    return owner;
                }
                // Bounced. A player standing on the desired cell who stayed gets the ball
                // ("bumping into a staying player gives him the ball").
                let at_desired = (0..n).find(|&j| old[j] == desired[owner]);
                if let Some(j) = at_desired
                    && j != owner
                    && new[j] == old[j]
                {
                    return match self.cfg.ownership {
                        Ownership::Lottery { .. } => j,
                        Ownership::Tackle { p_steal } => {
                            if chance.bernoulli(p_steal) {
                                j
                            } else {
                                owner
                            }
                        }
                    };
                }
                // Lost the coin for a cell: everyone else who wanted that cell challenges.
                let (challengers, k) = claimants(n, owner, actions, desired, desired[owner]);
                self.contest(owner, &challengers[..k], chance)
            }
        }
    }

    /// The owner against its challengers: GSS's weighted lottery, or the paper's tackle.
    fn contest<C: Chance>(&self, owner: usize, challengers: &[u8], chance: &mut C) -> usize {
        if challengers.is_empty() {
            return owner;
        }
        match self.cfg.ownership {
            Ownership::Lottery {
                owner_weight,
                challenger_weight,
                ..
            } => {
                let mut weights = [0u32; MAX_PLAYERS];
                weights[0] = owner_weight as u32;
                for w in weights[1..=challengers.len()].iter_mut() {
                    *w = challenger_weight as u32;
                }
                match chance.pick(&weights[..=challengers.len()]) {
                    0 => owner,
                    w => challengers[w - 1] as usize,
                }
            }
            Ownership::Tackle { p_steal } => {
                if !chance.bernoulli(p_steal) {
                    owner
                } else if challengers.len() == 1 {
                    challengers[0] as usize
                } else {
                    let ones = [1u32; MAX_PLAYERS];
                    challengers[chance.pick(&ones[..challengers.len()])] as usize
                }
            }
        }
    }

    /// The player index of `owner`'s `k`-th teammate (skipping `owner`), if it exists.
    pub fn teammate(&self, board: &Board, owner: usize, k: u8) -> Option<usize> {
        let size = board.team_size as usize;
        let base = if owner < size { 0 } else { size };
        let slot = k as usize + usize::from(k as usize >= owner - base);
        (slot < size).then_some(base + slot)
    }

    /// Who ends up with a pass (`SoccerSimulator.cs`, the `Pass` branch).
    fn pass_receiver<C: Chance>(
        &self,
        n: usize,
        owner: usize,
        passee: usize,
        new: &[Cell],
        chance: &mut C,
    ) -> usize {
        let from = new[owner];
        let to = new[passee];
        let dr = (to.row - from.row) as i32;
        let dc = (to.col - from.col) as i32;
        let mut next = passee;
        if dr == 0 || dc == 0 || dr.abs() == dc.abs() {
            // On one of the eight main directions: the nearest player on the segment takes it.
            let mut best = to.dist2(from);
            for (i, &cell) in new.iter().enumerate().take(n) {
                if i != owner && i != passee && between(from, to, cell) {
                    let d = cell.dist2(from);
                    if d < best {
                        best = d;
                        next = i;
                    }
                }
            }
            next
        } else {
            let len2 = dr * dr + dc * dc;
            let (owner_w, challenger_w) = match self.cfg.ownership {
                Ownership::Lottery {
                    owner_weight,
                    challenger_weight,
                    ..
                } => (owner_weight as u32, challenger_weight as u32),
                Ownership::Tackle { .. } => (4, 1),
            };
            let mut weights = [0u32; MAX_PLAYERS];
            let mut who = [0u8; MAX_PLAYERS];
            weights[0] = owner_w;
            who[0] = passee as u8;
            let mut k = 1;
            for i in 0..n {
                let p = new[i];
                if i == owner || i == passee || !in_rect(from, to, p) {
                    continue;
                }
                // Cross product of (to - from) and (from - p), GSS's line distance numerator.
                let cross = dc * (from.row - p.row) as i32 - (from.col - p.col) as i32 * dr;
                if cross != 0 && 4 * cross * cross < 9 * len2 {
                    weights[k] = challenger_w;
                    who[k] = i as u8;
                    k += 1;
                } else if cross == 0 && p.dist2(from) < new[next].dist2(from) {
                    next = i;
                }
            }
            if next == passee {
                who[chance.pick(&weights[..k])] as usize
            } else {
                next
            }
        }
    }
}

/// The players other than `owner` who asked for `cell` (holders ask for nothing), in index
/// order, and how many there are.
fn claimants(
    n: usize,
    owner: usize,
    actions: &[Action],
    desired: &[Cell],
    cell: Cell,
) -> ([u8; MAX_PLAYERS], usize) {
    let mut who = [0u8; MAX_PLAYERS];
    let mut k = 0;
    for i in 0..n {
        if i != owner && !matches!(actions[i], Action::Hold) && desired[i] == cell {
            who[k] = i as u8;
            k += 1;
        }
    }
    (who, k)
}

/// `IsPointInRectangle`: is `p` inside the box spanned by `a` and `b` (borders included)?
const fn in_rect(a: Cell, b: Cell, p: Cell) -> bool {
    let (r1, r2) = if a.row <= b.row {
        (a.row, b.row)
    } else {
        (b.row, a.row)
    };
    let (c1, c2) = if a.col <= b.col {
        (a.col, b.col)
    } else {
        (b.col, a.col)
    };
    r1 <= p.row && p.row <= r2 && c1 <= p.col && p.col <= c2
}

/// `IsPointBetweenTwoPoints`, with GSS's slope comparison done by exact cross-multiplication.
const fn between(a: Cell, b: Cell, p: Cell) -> bool {
    if !in_rect(a, b, p) {
        return false;
    }
    if p.col == a.col && a.col == b.col {
        return true;
    }
    if p.col == a.col || b.col == p.col {
        return false;
    }
    (p.row - a.row) as i32 * (b.col - p.col) as i32
        == (b.row - p.row) as i32 * (p.col - a.col) as i32
}
