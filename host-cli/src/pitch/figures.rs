//! Figures of a demonstration set: position heatmaps on the 5 × 8 half-court grid (PNG, drawn
//! pixel by pixel with the 5 × 7 bitmap font of [`crate::pen::font`] and encoded by
//! [`crate::plot::encode_png`]; the same counts as CSV), and sequence trajectories in the
//! style of the seed paper's Figure 2 (SVG): each player's start as a dot and his path as a
//! line (attackers red, outfield defenders blue, the keeper green, the ball a dashed black
//! line), passes as a hollow square at the passer, the shot as a cross at the shooter with a
//! dotted line to the goal centre.
//!
//! Heatmap layout: the attacking half with the halfway line on the left and the attacked goal
//! on the right, the top touchline (y = −0.42) at the top; each cell shows the percentage of
//! the positions counted that fall in it. Positions in the own half (x < 0) are counted apart
//! and named in the title.

use super::demos::DemoSet;
use super::prep::Demo;
use super::shotgrid::{X_CELLS, Y_CELLS, cell};
use crate::pen::font;
use anyhow::Result;
use soccerlab_core::pitch::{Action, GOAL_HALF_WIDTH, HALF_WIDTH, Vec2};
use std::fmt::Write as _;
use std::path::Path;

/// Position counts over the half-court grid.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Heat {
    /// Counts per cell, `[x][y]`.
    pub counts: [[u64; Y_CELLS]; X_CELLS],
    /// Positions in the own half.
    pub own_half: u64,
}

impl Heat {
    /// Counts a position.
    pub fn add(&mut self, p: Vec2) {
        match cell(p) {
            Some((x, y)) => self.counts[x][y] += 1,
            None => self.own_half += 1,
        }
    }

    /// Positions in the grid.
    pub fn total(&self) -> u64 {
        self.counts.iter().flatten().sum()
    }

    /// CSV: one row per cell with its count and share.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("x_cell,y_cell,count,share\n");
        let n = self.total().max(1) as f64;
        for x in 0..X_CELLS {
            for y in 0..Y_CELLS {
                let _ = writeln!(
                    s,
                    "{x},{y},{},{:.5}",
                    self.counts[x][y],
                    self.counts[x][y] as f64 / n
                );
            }
        }
        s
    }
}

struct Canvas {
    w: usize,
    h: usize,
    rgb: Vec<u8>,
}

impl Canvas {
    fn new(w: usize, h: usize) -> Canvas {
        Canvas {
            w,
            h,
            rgb: vec![255; w * h * 3],
        }
    }
    fn put(&mut self, x: usize, y: usize, c: [u8; 3]) {
        if x < self.w && y < self.h {
            let i = (y * self.w + x) * 3;
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }
    fn rect(&mut self, x0: usize, y0: usize, w: usize, h: usize, c: [u8; 3]) {
        for y in y0..y0 + h {
            for x in x0..x0 + w {
                self.put(x, y, c);
            }
        }
    }
    fn frame(&mut self, x0: usize, y0: usize, w: usize, h: usize, c: [u8; 3]) {
        self.rect(x0, y0, w, 1, c);
        self.rect(x0, y0 + h - 1, w, 1, c);
        self.rect(x0, y0, 1, h, c);
        self.rect(x0 + w - 1, y0, 1, h, c);
    }
    fn text(&mut self, s: &str, x: usize, y: usize, scale: usize, c: [u8; 3]) {
        let mut px = Vec::new();
        font::draw(s, x, y, scale, |x, y| px.push((x, y)));
        for (x, y) in px {
            self.put(x, y, c);
        }
    }
}

/// White → dark blue by `t` in [0, 1].
fn shade(t: f64) -> [u8; 3] {
    let t = t.clamp(0.0, 1.0);
    let mix = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    [mix(255.0, 8.0), mix(255.0, 48.0), mix(255.0, 107.0)]
}

/// Renders a heatmap as PNG bytes.
pub fn heatmap_png(h: &Heat, title: &str) -> Vec<u8> {
    const CW: usize = 110;
    const CH: usize = 64;
    const LEFT: usize = 40;
    const TOP: usize = 56;
    let (w, hgt) = (LEFT + CW * X_CELLS + 40, TOP + CH * Y_CELLS + 40);
    let mut c = Canvas::new(w, hgt);
    let ink = [20, 20, 20];
    c.text(title, 10, 10, 2, ink);
    c.text(
        &format!(
            "PERCENT OF {} POSITIONS IN THE ATTACKING HALF. {} MORE IN THE OWN HALF",
            h.total(),
            h.own_half
        ),
        10,
        34,
        1,
        ink,
    );
    let n = h.total().max(1) as f64;
    let max = h.counts.iter().flatten().copied().max().unwrap_or(0).max(1) as f64;
    for x in 0..X_CELLS {
        for y in 0..Y_CELLS {
            let v = h.counts[x][y] as f64;
            let (px, py) = (LEFT + x * CW, TOP + y * CH);
            c.rect(px, py, CW, CH, shade(v / max));
            let label = format!("{:.1}", 100.0 * v / n);
            let fg = if v / max > 0.5 { [255, 255, 255] } else { ink };
            let tw = font::width(&label, 2);
            c.text(
                &label,
                px + (CW - tw) / 2,
                py + (CH - font::H * 2) / 2,
                2,
                fg,
            );
            c.frame(px, py, CW, CH, [160, 160, 160]);
        }
    }
    c.frame(LEFT - 1, TOP - 1, CW * X_CELLS + 2, CH * Y_CELLS + 2, ink);
    // The goal mouth on the right edge.
    let gy = |y: f32| TOP as f32 + (y + HALF_WIDTH) / (2.0 * HALF_WIDTH) * (CH * Y_CELLS) as f32;
    let (g0, g1) = (gy(-GOAL_HALF_WIDTH) as usize, gy(GOAL_HALF_WIDTH) as usize);
    c.rect(LEFT + CW * X_CELLS, g0, 6, g1 - g0, [200, 30, 30]);
    c.text("HALFWAY", LEFT, TOP + CH * Y_CELLS + 8, 1, ink);
    c.text(
        "GOAL",
        LEFT + CW * X_CELLS - font::width("GOAL", 1),
        TOP + CH * Y_CELLS + 8,
        1,
        ink,
    );
    c.text(
        "X: 0 TO 1 IN 5 CELLS   Y: -0.42 TO 0.42 IN 8 CELLS",
        LEFT,
        TOP + CH * Y_CELLS + 22,
        1,
        ink,
    );
    crate::plot::encode_png((w as u32, hgt as u32), &c.rgb)
}

/// The heatmaps of a set: on-ball (the shooter, slot 1), off-ball attackers (slots 0, 2, 3),
/// defenders and the ball, over every step.
pub fn heats(set: &DemoSet) -> [(&'static str, &'static str, Heat); 4] {
    let mut on = Heat::default();
    let mut off = Heat::default();
    let mut def = Heat::default();
    let mut ball = Heat::default();
    for d in &set.sequences {
        for s in &d.steps {
            on.add(s.pos.attackers[1]);
            for k in [0, 2, 3] {
                off.add(s.pos.attackers[k]);
            }
            for q in s.pos.defenders {
                def.add(q);
            }
            ball.add(s.pos.ball);
        }
    }
    [
        ("onball", "ON-BALL ATTACKER - THE SHOOTER", on),
        ("offball", "OFF-BALL ATTACKERS", off),
        ("defenders", "DEFENDERS", def),
        ("ball", "BALL", ball),
    ]
}

/// One sequence as an SVG in the style of the paper's Figure 2. `aspect` is metres per unit
/// along y over metres per unit along x, so the pitch is drawn to scale.
pub fn trajectory_svg(d: &Demo, aspect: f32) -> String {
    let sx = 520.0f32;
    let sy = sx * aspect;
    let all = d.steps.iter().flat_map(|s| {
        s.pos
            .attackers
            .iter()
            .chain(&s.pos.defenders)
            .chain([&s.pos.ball])
    });
    let xmin = all.fold(0.0f32, |m, p| if p[0] < m { p[0] } else { m }) - 0.05;
    let (x0, x1) = (xmin, 1.08f32);
    let (y0, y1) = (-HALF_WIDTH - 0.03, HALF_WIDTH + 0.03);
    let top = 58.0;
    let (w, h) = (((x1 - x0) * sx).max(660.0), (y1 - y0) * sy + top);
    let px = |p: Vec2| ((p[0] - x0) * sx, top + (p[1] - y0) * sy);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{h:.0}" viewBox="0 0 {w:.0} {h:.0}" font-family="sans-serif">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="8" y="18" font-size="14">{} {} frames {}-{} ({} steps): {}</text>"#,
        d.game,
        d.team,
        d.recv_frame,
        d.shot_frame,
        d.steps.len(),
        if d.goal { "goal" } else { "no goal" }
    );
    let _ = writeln!(
        s,
        r##"<text x="8" y="34" font-size="11" fill="#555">{} ({}); attackers red (0 assister, 1 shooter), defenders blue, keeper green, ball dashed</text>"##,
        d.shot_subtype,
        if d.set_piece.is_empty() {
            "open play"
        } else {
            d.set_piece.as_str()
        }
    );
    let _ = writeln!(
        s,
        r##"<text x="8" y="50" font-size="11" fill="#555">dot: start; X: shot; square: pass; grey arrow: the assist pass, drawn from the assister at the reception</text>"##
    );
    // Pitch lines: touchlines, halfway, the penalty box (16.5 m) and goal area (5.5 m) of a
    // 105 x 68 m pitch scaled to the frame, the goal mouth.
    let line = |s: &mut String, a: Vec2, b: Vec2, st: &str| {
        let (p, q) = (px(a), px(b));
        let _ = writeln!(
            s,
            r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" {st}/>"#,
            p.0, p.1, q.0, q.1
        );
    };
    let pitch = r##"stroke="#999" stroke-width="1.5""##;
    let (hw, bx, by, gx, gy) = (
        HALF_WIDTH,
        1.0 - 16.5 / 52.5,
        20.16 / 34.0 * HALF_WIDTH,
        1.0 - 5.5 / 52.5,
        9.16 / 34.0 * HALF_WIDTH,
    );
    for (a, b) in [
        ([x0, -hw], [1.0, -hw]),
        ([x0, hw], [1.0, hw]),
        ([1.0, -hw], [1.0, hw]),
        ([bx, -by], [1.0, -by]),
        ([bx, by], [1.0, by]),
        ([bx, -by], [bx, by]),
        ([gx, -gy], [1.0, -gy]),
        ([gx, gy], [1.0, gy]),
        ([gx, -gy], [gx, gy]),
    ] {
        line(&mut s, a, b, pitch);
    }
    if x0 < 0.0 {
        line(&mut s, [0.0, -hw], [0.0, hw], pitch);
    }
    line(
        &mut s,
        [1.0, -GOAL_HALF_WIDTH],
        [1.0, GOAL_HALF_WIDTH],
        r##"stroke="#222" stroke-width="5""##,
    );
    let path = |s: &mut String, pts: &[Vec2], st: &str| {
        let mut d = String::new();
        for (i, p) in pts.iter().enumerate() {
            let (x, y) = px(*p);
            let _ = write!(d, "{}{x:.1},{y:.1} ", if i == 0 { "M" } else { "L" });
        }
        let _ = writeln!(s, r#"<path d="{d}" fill="none" {st}/>"#);
    };
    let dot = |s: &mut String, p: Vec2, r: f32, fill: &str| {
        let (x, y) = px(p);
        let _ = writeln!(
            s,
            r#"<circle cx="{x:.1}" cy="{y:.1}" r="{r}" fill="{fill}"/>"#
        );
    };
    for k in 0..8 {
        let pts: Vec<Vec2> = d.steps.iter().map(|st| st.pos.defenders[k]).collect();
        let c = if k == 7 { "#2a9d3a" } else { "#1f5fb4" };
        path(&mut s, &pts, &format!(r#"stroke="{c}" stroke-width="1.5""#));
        dot(&mut s, pts[0], 4.5, c);
    }
    let ball: Vec<Vec2> = d.steps.iter().map(|st| st.pos.ball).collect();
    path(
        &mut s,
        &ball,
        r#"stroke="black" stroke-width="1.2" stroke-dasharray="4 3""#,
    );
    dot(&mut s, ball[0], 3.0, "black");
    let _ = writeln!(
        s,
        r##"<defs><marker id="head" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="6" markerHeight="6" orient="auto"><path d="M0,0 L10,5 L0,10 z" fill="#888"/></marker></defs>"##
    );
    let (a, b) = (
        px(d.steps[0].pos.attackers[0]),
        px(d.steps[0].pos.attackers[1]),
    );
    let _ = writeln!(
        s,
        r##"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#888" stroke-width="1.5" marker-end="url(#head)"/>"##,
        a.0, a.1, b.0, b.1
    );
    for k in 0..4 {
        let pts: Vec<Vec2> = d.steps.iter().map(|st| st.pos.attackers[k]).collect();
        path(&mut s, &pts, r##"stroke="#d62728" stroke-width="2""##);
        dot(&mut s, pts[0], 5.5, "#d62728");
        let (x, y) = px(pts[0]);
        let _ = writeln!(
            s,
            r##"<text x="{:.1}" y="{:.1}" font-size="11" fill="#d62728">{k}</text>"##,
            x + 6.0,
            y - 6.0
        );
        for st in &d.steps {
            let a = st.actions[k];
            let (x, y) = px(st.pos.attackers[k]);
            if a == Action::Shot as u8 {
                let (gx, gy) = px([1.0, 0.0]);
                let _ = writeln!(
                    s,
                    r##"<line x1="{x:.1}" y1="{y:.1}" x2="{gx:.1}" y2="{gy:.1}" stroke="#d62728" stroke-dasharray="2 3"/>"##
                );
                let _ = writeln!(
                    s,
                    r#"<path d="M{:.1},{:.1} L{:.1},{:.1} M{:.1},{:.1} L{:.1},{:.1}" stroke="black" stroke-width="2.5"/>"#,
                    x - 7.0,
                    y - 7.0,
                    x + 7.0,
                    y + 7.0,
                    x - 7.0,
                    y + 7.0,
                    x + 7.0,
                    y - 7.0
                );
            } else if a == Action::ShortPass as u8 || a == Action::HighPass as u8 {
                let _ = writeln!(
                    s,
                    r#"<rect x="{:.1}" y="{:.1}" width="10" height="10" fill="none" stroke="black" stroke-width="2"/>"#,
                    x - 5.0,
                    y - 5.0
                );
            }
        }
    }
    s.push_str("</svg>\n");
    s
}

/// Writes the heatmaps (PNG + CSV) and `trajectories` sequences' SVGs into `out`: sequences of
/// at least 20 steps first (goals, then the others), then the shorter ones, each in set order.
pub fn write_all(set: &DemoSet, out: &Path, trajectories: usize) -> Result<()> {
    for (name, title, h) in heats(set) {
        crate::fsutil::write_atomic(
            &out.join(format!("heatmap_{name}.png")),
            &heatmap_png(&h, title),
        )?;
        crate::fsutil::write_text(&out.join(format!("heatmap_{name}.csv")), &h.to_csv())?;
    }
    if trajectories > 0 && !set.sequences.is_empty() {
        let dir = out.join("trajectories");
        // A forced re-run must not leave another selection's figures behind.
        if dir.is_dir() {
            for e in std::fs::read_dir(&dir)
                .map_err(|e| anyhow::anyhow!("listing {}: {e}", dir.display()))?
                .flatten()
            {
                let p = e.path();
                if p.extension().is_some_and(|x| x == "svg") {
                    std::fs::remove_file(&p)
                        .map_err(|e| anyhow::anyhow!("removing {}: {e}", p.display()))?;
                }
            }
        }
        std::fs::create_dir_all(&dir)
            .map_err(|e| anyhow::anyhow!("creating {}: {e}", dir.display()))?;
        let m = set.mapping.metres_per_unit();
        let aspect = m[1] / m[0];
        // Sequences of at least 2 s first (goals, then the others), then the short ones.
        let long = |d: &Demo| d.steps.len() >= 20;
        let pick = |goal: bool, l: bool| {
            set.sequences
                .iter()
                .enumerate()
                .filter(move |(_, d)| d.goal == goal && long(d) == l)
        };
        let order = pick(true, true)
            .chain(pick(false, true))
            .chain(pick(true, false))
            .chain(pick(false, false));
        for (i, d) in order.take(trajectories) {
            let name = format!(
                "seq{i:04}_{}_{}.svg",
                d.game,
                if d.goal { "goal" } else { "shot" }
            );
            crate::fsutil::write_text(&dir.join(name), &trajectory_svg(d, aspect))?;
        }
    }
    Ok(())
}
