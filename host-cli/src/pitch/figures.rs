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
use super::shotgrid::{X_CELLS, Y_CELLS, cell};
use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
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
            crate::fsutil::write_text(&dir.join(name), &trajectory_svg(d, aspect))?;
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

    #[test]
    fn heat_counts_cells_and_the_own_half() {
        let h = heat();
        assert_eq!(h.total(), 400);
        assert_eq!(h.own_half, 1);
        assert_eq!(h.to_csv().lines().count(), 1 + X_CELLS * Y_CELLS);
    }
}
