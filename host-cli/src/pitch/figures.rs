//! Figures of a demonstration set: position heatmaps on the 5 × 8 half-court grid (PNG, drawn
//! with plotters and the embedded DejaVu font of [`crate::plot`], written through
//! [`crate::plot::write_rgb_png`]; the same counts as CSV), and sequence trajectories in the
//! style of the seed paper's Figure 2 (SVG): each player's start as a dot and his path as a
//! line (attackers red, outfield defenders blue, the keeper green, the ball a dashed black
//! line), passes as a hollow square at the passer, the shot as a cross at the shooter with a
//! dotted line to the goal centre.
//!
//! Heatmap layout: the attacking half with the halfway line on the left and the attacked goal
//! on the right, the top touchline (y = −0.42) at the top, both axes labelled; each cell shows
//! the percentage of the positions counted that fall in it, and a colour scale beside the
//! court reads the shades. Positions in the own half (x < 0) are counted apart and named in
//! the subtitle.

use super::demos::DemoSet;
use super::prep::Demo;
use super::shotgrid::{X_CELLS, Y_CELLS};
use anyhow::Result;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use soccerlab_core::pitch::grid::cell;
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

/// Width and height of a heatmap PNG, in pixels.
pub const HEATMAP_SIZE: (u32, u32) = (760, 600);

/// White → dark blue by `t` in [0, 1].
fn shade(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let mix = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    RGBColor(mix(255.0, 8.0), mix(255.0, 48.0), mix(255.0, 107.0))
}

/// Draws a heatmap with plotters: the half court as a chart (x from the halfway line to the
/// goal line, y with the top touchline at the top), one shaded cell per grid cell with its
/// percentage, the goal mouth in red beside the goal line, and a colour scale on the right.
fn draw_heatmap<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    h: &Heat,
    title: &str,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let font = crate::plot::FONT;
    let ink = RGBColor(20, 20, 20);
    root.fill(&WHITE).map_err(e)?;
    root.draw(&Text::new(
        title,
        (16, 10),
        (font, 22).into_font().color(&ink),
    ))
    .map_err(e)?;
    let subtitle = format!(
        "Share of the {} positions counted in the attacking half ({} more in the own half)",
        h.total(),
        h.own_half
    );
    root.draw(&Text::new(
        subtitle,
        (16, 40),
        (font, 14).into_font().color(&RGBColor(85, 85, 85)),
    ))
    .map_err(e)?;
    let body = root.margin(62, 0, 0, 0);
    let (w, _) = body.dim_in_pixel();
    let (court, scale) = body.split_horizontally(w.saturating_sub(120));

    let hw = f64::from(HALF_WIDTH);
    // plotters' y axis points up; the figure wants y = -0.42 (the top touchline) at the top,
    // so the chart's y is minus the pitch's and the tick labels undo the sign.
    let mut ctx = ChartBuilder::on(&court)
        .margin(10)
        .margin_right(22)
        .x_label_area_size(48)
        .y_label_area_size(62)
        .build_cartesian_2d(0.0..1.0, -hw..hw)
        .map_err(e)?;
    let fmt = |v: &f64| format!("{:.2}", if v.abs() < 1e-9 { 0.0 } else { *v });
    let fmt_y = |v: &f64| fmt(&-v);
    ctx.configure_mesh()
        .disable_mesh()
        .x_desc("x: 0 = halfway line, 1 = goal line (goal mouth in red)")
        .y_desc("y (top touchline at the top)")
        .label_style((font, 14))
        .axis_desc_style((font, 15))
        .x_labels(X_CELLS + 1)
        .y_labels(Y_CELLS + 1)
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt_y)
        .axis_style(ink)
        .draw()
        .map_err(e)?;

    let n = h.total().max(1) as f64;
    let max = h.counts.iter().flatten().copied().max().unwrap_or(0).max(1) as f64;
    let (cw, ch) = (1.0 / X_CELLS as f64, 2.0 * hw / Y_CELLS as f64);
    // Pitch cell (x, y) counts pitch y from -hw (top): chart y from +hw down.
    let bounds = |x: usize, y: usize| {
        let (x0, y0) = (x as f64 * cw, hw - y as f64 * ch);
        ((x0, y0), (x0 + cw, y0 - ch))
    };
    let cells = || (0..X_CELLS).flat_map(|x| (0..Y_CELLS).map(move |y| (x, y)));
    ctx.draw_series(cells().map(|(x, y)| {
        let (a, b) = bounds(x, y);
        Rectangle::new([a, b], shade(h.counts[x][y] as f64 / max).filled())
    }))
    .map_err(e)?;
    ctx.draw_series(cells().map(|(x, y)| {
        let (a, b) = bounds(x, y);
        Rectangle::new([a, b], RGBColor(160, 160, 160).stroke_width(1))
    }))
    .map_err(e)?;
    let centred = Pos::new(HPos::Center, VPos::Center);
    ctx.draw_series(cells().map(|(x, y)| {
        let v = h.counts[x][y] as f64;
        let ((x0, y0), (x1, y1)) = bounds(x, y);
        let fg = if v / max > 0.5 { WHITE } else { ink };
        Text::new(
            format!("{:.1} %", 100.0 * v / n),
            ((x0 + x1) / 2.0, (y0 + y1) / 2.0),
            (font, 16).into_font().color(&fg).pos(centred),
        )
    }))
    .map_err(e)?;
    // The goal mouth, just outside the plotting area beside the goal line.
    let g = f64::from(GOAL_HALF_WIDTH);
    let (gx, gy0) = ctx.backend_coord(&(1.0, g));
    let (_, gy1) = ctx.backend_coord(&(1.0, -g));
    root.draw(&Rectangle::new(
        [(gx + 1, gy0), (gx + 8, gy1)],
        RGBColor(200, 30, 30).filled(),
    ))
    .map_err(e)?;

    // The colour scale: the share of the fullest cell at the top.
    let top = 100.0 * max / n;
    let mut bar = ChartBuilder::on(&scale)
        .margin(10)
        .margin_left(4)
        .x_label_area_size(48)
        .right_y_label_area_size(58)
        .build_cartesian_2d(0.0..1.0, 0.0..top)
        .map_err(e)?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc("% of positions")
        .label_style((font, 13))
        .axis_desc_style((font, 14))
        .y_labels(6)
        .y_label_formatter(&|v: &f64| format!("{v:.1}"))
        .axis_style(ink)
        .draw()
        .map_err(e)?;
    const STEPS: usize = 64;
    bar.draw_series((0..STEPS).map(|i| {
        let (a, b) = (i as f64 / STEPS as f64, (i + 1) as f64 / STEPS as f64);
        Rectangle::new(
            [(0.0, a * top), (1.0, b * top)],
            shade((a + b) / 2.0).filled(),
        )
    }))
    .map_err(e)?;
    bar.draw_series(std::iter::once(Rectangle::new(
        [(0.0, 0.0), (1.0, top)],
        ink.stroke_width(1),
    )))
    .map_err(e)?;
    Ok(())
}

/// Renders a heatmap as 8-bit RGB pixels of [`HEATMAP_SIZE`].
pub fn heatmap_rgb(h: &Heat, title: &str) -> Result<Vec<u8>> {
    crate::plot::ensure_font().map_err(anyhow::Error::msg)?;
    let (w, hgt) = HEATMAP_SIZE;
    let mut rgb = vec![255u8; (w * hgt * 3) as usize];
    crate::plot::guarded(|| {
        let root = BitMapBackend::with_buffer(&mut rgb, HEATMAP_SIZE).into_drawing_area();
        draw_heatmap(&root, h, title)?;
        root.present().map_err(|e| e.to_string())
    })
    .map_err(|e| anyhow::anyhow!("drawing the heatmap {title:?}: {e}"))?;
    Ok(rgb)
}

/// Renders a heatmap as PNG bytes.
pub fn heatmap_png(h: &Heat, title: &str) -> Result<Vec<u8>> {
    crate::plot::encode_png(HEATMAP_SIZE, &heatmap_rgb(h, title)?)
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
        ("onball", "On-ball attacker (the shooter)", on),
        ("offball", "Off-ball attackers", off),
        ("defenders", "Defenders", def),
        ("ball", "Ball", ball),
    ]
}

const ATTACKER: RGBColor = RGBColor(0xd6, 0x27, 0x28);
const DEFENDER: RGBColor = RGBColor(0x1f, 0x5f, 0xb4);
const KEEPER: RGBColor = RGBColor(0x2a, 0x9d, 0x3a);
const PITCH_LINE: RGBColor = RGBColor(0x99, 0x99, 0x99);
const ASSIST: RGBColor = RGBColor(0x88, 0x88, 0x88);

/// Space above the chart for the three lines of title, and beside it for the legend.
const TRAJ_TOP: u32 = 70;
const TRAJ_LEGEND: u32 = 200;
/// Pixels per pitch unit along x.
const TRAJ_SX: f64 = 520.0;

/// Draws one sequence: the chart (pitch units on both axes, y with the top touchline at the
/// top), the pitch lines, the paths and markers, and a legend beside the chart.
fn draw_trajectory<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    d: &Demo,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let font = crate::plot::FONT;
    let grey = RGBColor(0x55, 0x55, 0x55);
    root.fill(&WHITE).map_err(e)?;
    let lines = [
        (
            format!(
                "{} {}, frames {}-{} ({} steps): {}",
                d.game,
                d.team,
                d.recv_frame,
                d.shot_frame,
                d.steps.len(),
                if d.goal { "goal" } else { "no goal" }
            ),
            20,
            BLACK,
        ),
        (
            format!(
                "{} ({})",
                d.shot_subtype,
                if d.set_piece.is_empty() {
                    "open play"
                } else {
                    d.set_piece.as_str()
                }
            ),
            14,
            grey,
        ),
        (
            "Attackers 0 (assister) to 3, 1 the shooter; the assist pass drawn from the assister at the reception"
                .to_string(),
            14,
            grey,
        ),
    ];
    for (i, (text, size, c)) in lines.iter().enumerate() {
        let y = [8, 36, 54][i];
        root.draw(&Text::new(
            text.as_str(),
            (10, y),
            (font, *size).into_font().color(c),
        ))
        .map_err(e)?;
    }
    let (w, _) = root.dim_in_pixel();
    let body = root.margin(TRAJ_TOP, 0, 0, TRAJ_LEGEND.min(w / 2));
    // The chart's y is minus the pitch's, so that the top touchline (y < 0) is at the top.
    let mut ctx = ChartBuilder::on(&body)
        .margin(10)
        .x_label_area_size(48)
        .y_label_area_size(62)
        .build_cartesian_2d(x0..x1, -y1..-y0)
        .map_err(e)?;
    let fmt = |v: &f64| format!("{:.1}", if v.abs() < 1e-9 { 0.0 } else { *v });
    let fmt_y = |v: &f64| fmt(&-v);
    ctx.configure_mesh()
        .disable_mesh()
        .x_desc("x (pitch units: 0 halfway line, 1 goal line)")
        .y_desc("y (pitch units, top touchline at the top)")
        .label_style((font, 13))
        .axis_desc_style((font, 14))
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt_y)
        .axis_style(grey)
        .draw()
        .map_err(e)?;
    let at = |p: Vec2| (f64::from(p[0]), -f64::from(p[1]));

    // Pitch lines: touchlines, halfway, the penalty box (16.5 m) and goal area (5.5 m) of a
    // 105 x 68 m pitch scaled to the frame, the goal mouth.
    let hw = f64::from(HALF_WIDTH);
    let (bx, by, gx, gy) = (
        1.0 - 16.5 / 52.5,
        20.16 / 34.0 * hw,
        1.0 - 5.5 / 52.5,
        9.16 / 34.0 * hw,
    );
    let mut pitch = vec![
        ((x0, -hw), (1.0, -hw)),
        ((x0, hw), (1.0, hw)),
        ((1.0, -hw), (1.0, hw)),
        ((bx, -by), (1.0, -by)),
        ((bx, by), (1.0, by)),
        ((bx, -by), (bx, by)),
        ((gx, -gy), (1.0, -gy)),
        ((gx, gy), (1.0, gy)),
        ((gx, -gy), (gx, gy)),
    ];
    if x0 < 0.0 {
        pitch.push(((0.0, -hw), (0.0, hw)));
    }
    ctx.draw_series(
        pitch
            .into_iter()
            .map(|(a, b)| PathElement::new(vec![a, b], PITCH_LINE.stroke_width(1))),
    )
    .map_err(e)?;
    let g = f64::from(GOAL_HALF_WIDTH);
    ctx.draw_series(std::iter::once(PathElement::new(
        vec![(1.0, -g), (1.0, g)],
        RGBColor(0x22, 0x22, 0x22).stroke_width(5),
    )))
    .map_err(e)?;

    // Defenders (the keeper green), then the ball, dashed.
    for k in 0..8 {
        let pts: Vec<(f64, f64)> = d.steps.iter().map(|s| at(s.pos.defenders[k])).collect();
        let c = if k == 7 { KEEPER } else { DEFENDER };
        ctx.draw_series(std::iter::once(PathElement::new(
            pts.clone(),
            c.stroke_width(1),
        )))
        .map_err(e)?;
        ctx.draw_series(pts.first().map(|&p| Circle::new(p, 4, c.filled())))
            .map_err(e)?;
    }
    let ball: Vec<(f64, f64)> = d.steps.iter().map(|s| at(s.pos.ball)).collect();
    ctx.draw_series(std::iter::once(DashedPathElement::new(
        ball.clone(),
        4,
        3,
        BLACK.stroke_width(1),
    )))
    .map_err(e)?;
    ctx.draw_series(ball.first().map(|&p| Circle::new(p, 3, BLACK.filled())))
        .map_err(e)?;

    // The assist pass: an arrow from the assister to the shooter at the reception.
    let px = |p: (f64, f64)| ctx.backend_coord(&p);
    let (a, b) = (
        px(at(d.steps[0].pos.attackers[0])),
        px(at(d.steps[0].pos.attackers[1])),
    );
    root.draw(&PathElement::new(vec![a, b], ASSIST.stroke_width(2)))
        .map_err(e)?;
    let (dx, dy) = (f64::from(b.0 - a.0), f64::from(b.1 - a.1));
    let len = soccerlab_core::math::sqrt_f64(dx * dx + dy * dy);
    if len > 1.0 {
        let (ux, uy) = (dx / len, dy / len);
        let tip = (f64::from(b.0), f64::from(b.1));
        let base = (tip.0 - 10.0 * ux, tip.1 - 10.0 * uy);
        let pt = |x: f64, y: f64| (x.round() as i32, y.round() as i32);
        root.draw(&Polygon::new(
            vec![
                pt(tip.0, tip.1),
                pt(base.0 - 4.5 * uy, base.1 + 4.5 * ux),
                pt(base.0 + 4.5 * uy, base.1 - 4.5 * ux),
            ],
            ASSIST.filled(),
        ))
        .map_err(e)?;
    }

    // Attackers: path, start dot and number; a hollow square where one passes, a cross and
    // a dotted line to the goal centre where one shoots.
    for k in 0..4 {
        let pts: Vec<(f64, f64)> = d.steps.iter().map(|s| at(s.pos.attackers[k])).collect();
        ctx.draw_series(std::iter::once(PathElement::new(
            pts.clone(),
            ATTACKER.stroke_width(2),
        )))
        .map_err(e)?;
        ctx.draw_series(pts.first().map(|&p| {
            EmptyElement::at(p)
                + Circle::new((0, 0), 5, ATTACKER.filled())
                + Text::new(
                    k.to_string(),
                    (7, -18),
                    (font, 13).into_font().color(&ATTACKER),
                )
        }))
        .map_err(e)?;
        for s in &d.steps {
            let a = s.actions[k];
            let p = at(s.pos.attackers[k]);
            if a == Action::Shot as u8 {
                ctx.draw_series(std::iter::once(DashedPathElement::new(
                    vec![p, (1.0, 0.0)],
                    2,
                    3,
                    ATTACKER.stroke_width(1),
                )))
                .map_err(e)?;
                ctx.draw_series(std::iter::once(Cross::new(p, 7, BLACK.stroke_width(3))))
                    .map_err(e)?;
            } else if a == Action::ShortPass as u8 || a == Action::HighPass as u8 {
                ctx.draw_series(std::iter::once(
                    EmptyElement::at(p) + Rectangle::new([(-5, -5), (5, 5)], BLACK.stroke_width(2)),
                ))
                .map_err(e)?;
            }
        }
    }

    // The legend, beside the chart.
    let (lx, mut ly) = (
        (w.saturating_sub(TRAJ_LEGEND) + 16) as i32,
        TRAJ_TOP as i32 + 16,
    );
    let label = (font, 13).into_font().color(&BLACK);
    enum Key {
        Line(RGBColor, u32, bool),
        Start,
        Pass,
        Shot,
    }
    let keys = [
        ("attackers", Key::Line(ATTACKER, 2, false)),
        ("defenders", Key::Line(DEFENDER, 1, false)),
        ("keeper", Key::Line(KEEPER, 1, false)),
        ("ball", Key::Line(BLACK, 1, true)),
        ("assist pass", Key::Line(ASSIST, 2, false)),
        ("start", Key::Start),
        ("pass", Key::Pass),
        ("shot (to the goal centre)", Key::Shot),
    ];
    for (text, key) in keys {
        let (x, y) = (lx, ly);
        let seg = vec![(x, y), (x + 26, y)];
        match key {
            Key::Line(c, width, true) => {
                root.draw(&DashedPathElement::new(seg, 4, 3, c.stroke_width(width)))
            }
            Key::Line(c, width, false) => root.draw(&PathElement::new(seg, c.stroke_width(width))),
            Key::Start => root.draw(&Circle::new((x + 13, y), 5, ATTACKER.filled())),
            Key::Pass => root.draw(&Rectangle::new(
                [(x + 8, y - 5), (x + 18, y + 5)],
                BLACK.stroke_width(2),
            )),
            Key::Shot => root.draw(&Cross::new((x + 13, y), 7, BLACK.stroke_width(3))),
        }
        .map_err(e)?;
        root.draw(&Text::new(
            text,
            (lx + 36, ly),
            label.clone().pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(e)?;
        ly += 24;
    }
    Ok(())
}

/// One sequence as an SVG in the style of the paper's Figure 2, drawn with plotters. `aspect`
/// is metres per unit along y over metres per unit along x, so the pitch is drawn to scale.
pub fn trajectory_svg(d: &Demo, aspect: f32) -> Result<String> {
    anyhow::ensure!(!d.steps.is_empty(), "a sequence without steps");
    let all: Vec<Vec2> = d
        .steps
        .iter()
        .flat_map(|s| {
            s.pos
                .attackers
                .iter()
                .chain(&s.pos.defenders)
                .chain([&s.pos.ball])
                .copied()
        })
        .collect();
    let lo = |i: usize| all.iter().map(|p| f64::from(p[i])).fold(f64::MAX, f64::min);
    let hi = |i: usize| all.iter().map(|p| f64::from(p[i])).fold(f64::MIN, f64::max);
    let hw = f64::from(HALF_WIDTH);
    // The ranges hold every position (plotters would pin one outside to the border).
    let xr = (lo(0).min(0.0) - 0.05, hi(0).max(1.0) + 0.08);
    let yr = (lo(1).min(-hw) - 0.03, hi(1).max(hw) + 0.03);
    let sy = TRAJ_SX * f64::from(aspect);
    // Plotting area plus label areas (62 left, 48 below) and margins (10 around).
    let pw = ((xr.1 - xr.0) * TRAJ_SX).round() as u32;
    let ph = ((yr.1 - yr.0) * sy).round() as u32;
    let size = (pw + 62 + 20 + TRAJ_LEGEND, ph + 48 + 20 + TRAJ_TOP);
    crate::plot::ensure_font().map_err(anyhow::Error::msg)?;
    let mut svg = String::new();
    crate::plot::guarded(|| {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        draw_trajectory(&root, d, xr, yr)?;
        root.present().map_err(|e| e.to_string())
    })
    .map_err(|e| anyhow::anyhow!("drawing the trajectory of {}: {e}", d.game))?;
    Ok(svg)
}

/// Writes the heatmaps (PNG + CSV) and `trajectories` sequences' SVGs into `out`: sequences of
/// at least 20 steps first (goals, then the others), then the shorter ones, each in set order.
pub fn write_all(set: &DemoSet, out: &Path, trajectories: usize) -> Result<()> {
    for (name, title, h) in heats(set) {
        crate::plot::write_rgb_png(
            &out.join(format!("heatmap_{name}.png")),
            HEATMAP_SIZE,
            &heatmap_rgb(&h, title)?,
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
            crate::fsutil::write_text(&dir.join(name), &trajectory_svg(d, aspect)?)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn heat() -> Heat {
        let mut h = Heat::default();
        for i in 0..400 {
            let t = i as f32 / 400.0;
            h.add([0.3 + 0.4 * t, 0.3 * (((i * 37) % 100) as f32 / 50.0 - 1.0)]);
        }
        h.add([-0.3, 0.0]);
        h
    }

    #[test]
    fn heatmap_png_decodes_to_its_size_and_is_not_blank() {
        let png = heatmap_png(&heat(), "Test heat").unwrap();
        let mut reader = png::Decoder::new(std::io::Cursor::new(&png[..]))
            .read_info()
            .unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), HEATMAP_SIZE);
        assert_eq!(info.color_type, png::ColorType::Rgb);
        let rgb = &buf[..info.buffer_size()];
        assert_eq!(rgb, heatmap_rgb(&heat(), "Test heat").unwrap());
        let px: Vec<&[u8]> = rgb.chunks_exact(3).collect();
        let white = px.iter().filter(|p| **p == [255, 255, 255]).count();
        assert!(
            white < px.len() * 3 / 4,
            "mostly white: {white} of {}",
            px.len()
        );
        // The fullest cell and the top of the colour scale are the darkest shade.
        let dark: [u8; 3] = [8, 48, 107];
        assert!(px.iter().filter(|p| **p == dark).count() > 1_000);
        // Text is rasterised: the title changes pixels.
        assert_ne!(rgb, heatmap_rgb(&heat(), "Another title").unwrap());
    }

    #[test]
    fn empty_heatmap_still_renders() {
        let rgb = heatmap_rgb(&Heat::default(), "Nothing").unwrap();
        assert_eq!(
            rgb.len(),
            (HEATMAP_SIZE.0 * HEATMAP_SIZE.1 * 3) as usize,
            "RGB of the stated size"
        );
        assert!(rgb.iter().any(|&b| b < 100), "axes and text are drawn");
    }

    fn demo() -> Demo {
        use super::super::prep::Step;
        use soccerlab_core::pitch::Positions;
        let step = |t: f32, actions: [u8; 4]| Step {
            frame: t,
            pos: Positions {
                attackers: [[0.5, -0.1], [0.6 + 0.01 * t, 0.05], [0.4, 0.2], [0.5, -0.3]],
                defenders: std::array::from_fn(|k| [0.3 + 0.08 * k as f32, 0.1 - 0.02 * t]),
                // A ball beyond the touchline and the goal line still fits the chart.
                ball: [0.6 + 0.05 * t, 0.05 + 0.05 * t],
            },
            actions,
        };
        let mut steps: Vec<Step> = (0..12).map(|t| step(t as f32, [0; 4])).collect();
        steps[3].actions[0] = Action::ShortPass as u8;
        steps[11].actions[1] = Action::Shot as u8;
        Demo {
            game: "Game_9".into(),
            team: "Home".into(),
            period: 1,
            attackers: Default::default(),
            defenders: Default::default(),
            pass_start_frame: 0,
            recv_frame: 100,
            shot_frame: 111,
            goal: true,
            shot_subtype: "ON TARGET-GOAL".into(),
            set_piece: String::new(),
            test: false,
            start: steps[0].pos,
            steps,
        }
    }

    #[test]
    fn trajectory_svg_has_its_title_legend_and_paths() {
        let svg = trajectory_svg(&demo(), 1.5).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..80]);
        assert!(svg.trim_end().ends_with("</svg>"));
        for text in [
            "Game_9 Home, frames 100-111 (12 steps): goal",
            "ON TARGET-GOAL (open play)",
            "attackers",
            "keeper",
            "shot (to the goal centre)",
        ] {
            assert!(svg.contains(&format!("\n{text}\n")), "no text {text:?}");
        }
        // Twelve paths at least: 4 attackers, 8 defenders, plus the pitch lines.
        assert!(svg.matches("<polyline").count() >= 12);
        // Drawn to scale: a taller aspect makes a taller figure.
        let height = |svg: &str| -> u32 {
            let h = svg.split("height=\"").nth(1).unwrap();
            h[..h.find('"').unwrap()].parse().unwrap()
        };
        assert!(height(&trajectory_svg(&demo(), 2.0).unwrap()) > height(&svg));
        let mut empty = demo();
        empty.steps.clear();
        assert!(trajectory_svg(&empty, 1.5).is_err());
    }

    #[test]
    fn heat_counts_cells_and_the_own_half() {
        let h = heat();
        assert_eq!(h.total(), 400);
        assert_eq!(h.own_half, 1);
        assert_eq!(h.to_csv().lines().count(), 1 + X_CELLS * Y_CELLS);
    }
}
