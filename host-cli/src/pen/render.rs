//! Pictures of Pen Football: indexed-colour frames of the 480 × 360 Scratch stage, encoded
//! as an animated GIF, and an SVG animation of the same snapshots.
//!
//! Drawing (reference §1, §6): stage coordinates (origin at the centre, y up) map to pixels
//! by `px = x + 240`, `py = 180 − y`. The ground is the band y ∈ [−180, −160] (the original's
//! 20-px line at −170). Each goal, in its defender's colour (left red, right blue), is a
//! post rectangle `x_post ± 10` from y −50 down to −170 with `x_post = ±230`, a 10 × 20 block
//! at y −60…−40 on the outer side (x 230…240) and a radius-10 circle at (±230, −50). Players
//! and the ball are radius-10 black circles filled to radius 8. Text (score, agent names,
//! clock, "GOAL") is DejaVu Sans (the `dejavu` crate, the font of every figure of the CLI)
//! rasterised by `ab_glyph`; its anti-aliased edges use blend entries of the palette (see
//! [`TEXT_BLENDS`]). Glyph bitmaps are cached, so text costs a few copies per frame.
//!
//! Timing: one frame per `every` ticks, the GIF delay of each frame covering its ticks at
//! 30 ticks/s (delays in centiseconds, rounded on the cumulative time so the average is
//! exact); the last frame is held for one second before the animation loops.

use ab_glyph::{Font, FontRef, GlyphId, PxScale, ScaleFont};
use anyhow::{Context, Result};
use soccerlab_core::pen::{Game, Side};
use std::borrow::Cow;
use std::cell::RefCell;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

/// Frame width in pixels.
pub const WIDTH: usize = 480;
/// Frame height in pixels.
pub const HEIGHT: usize = 360;
/// Ticks per second of the game (reference §1).
pub const TICKS_PER_SECOND: u32 = 30;
/// How long the last frame is held, in centiseconds.
pub const FINAL_HOLD_CS: u16 = 100;
/// Ticks a "GOAL" banner stays up.
pub const GOAL_BANNER_TICKS: u32 = 45;

/// Palette indices.
pub mod colour {
    /// Sky.
    pub const BACKGROUND: u8 = 0;
    /// Outlines and the score.
    pub const BLACK: u8 = 1;
    /// Red player.
    pub const RED: u8 = 2;
    /// Blue player.
    pub const BLUE: u8 = 3;
    /// The ball's fill.
    pub const BALL: u8 = 4;
    /// The ground band.
    pub const GROUND: u8 = 5;
    /// Red's goal post rectangle.
    pub const RED_LIGHT: u8 = 6;
    /// Blue's goal post rectangle.
    pub const BLUE_LIGHT: u8 = 7;
    /// Text on the ground.
    pub const WHITE: u8 = 8;
}

/// The (text colour, background) pairs whose anti-aliased edges get blend entries in the
/// palette: the score and names on the sky, the clock on the ground. Text over anything else
/// is drawn without anti-aliasing (a pixel at least half covered takes the text colour).
pub const TEXT_BLENDS: [(u8, u8); 4] = [
    (colour::RED, colour::BACKGROUND),
    (colour::BLUE, colour::BACKGROUND),
    (colour::BLACK, colour::BACKGROUND),
    (colour::WHITE, colour::GROUND),
];
/// Coverage levels between background and text colour: one, half of each. (Three levels
/// would need a 32-entry palette, which made the GIF larger and slower to encode for no
/// visible gain at these sizes.)
const BLEND_LEVELS: usize = 1;
/// The first blend entry of the palette; pair `k` at level `l` (1 …= `BLEND_LEVELS`) is
/// `FIRST_BLEND + k * BLEND_LEVELS + l - 1`.
const FIRST_BLEND: usize = 9;

/// RGB of each palette index (16 entries, a power of two as GIF wants): the 9 colours of
/// [`colour`], then the text blends of [`TEXT_BLENDS`].
pub const PALETTE: [[u8; 3]; 16] = {
    let mut p = [[0u8; 3]; 16];
    p[colour::BACKGROUND as usize] = [244, 246, 240];
    p[colour::BLACK as usize] = [0, 0, 0];
    p[colour::RED as usize] = [214, 39, 40];
    p[colour::BLUE as usize] = [31, 90, 200];
    p[colour::BALL as usize] = [250, 196, 0];
    p[colour::GROUND as usize] = [56, 104, 48];
    p[colour::RED_LIGHT as usize] = [240, 184, 184];
    p[colour::BLUE_LIGHT as usize] = [182, 202, 240];
    p[colour::WHITE as usize] = [255, 255, 255];
    let mut k = 0;
    while k < TEXT_BLENDS.len() {
        let (fg, bg) = (p[TEXT_BLENDS[k].0 as usize], p[TEXT_BLENDS[k].1 as usize]);
        let mut l = 1;
        while l <= BLEND_LEVELS {
            let mut c = 0;
            while c < 3 {
                let (f, b) = (fg[c] as u32, bg[c] as u32);
                let den = BLEND_LEVELS as u32 + 1;
                p[FIRST_BLEND + k * BLEND_LEVELS + l - 1][c] =
                    ((f * l as u32 + b * (den - l as u32) + den / 2) / den) as u8;
                c += 1;
            }
            l += 1;
        }
        k += 1;
    }
    p
};

/// A glyph's coverage, quantised to 0 …= `BLEND_LEVELS + 1`, with its offset from the pen
/// position on the baseline.
struct GlyphBitmap {
    left: i32,
    top: i32,
    width: usize,
    cover: Vec<u8>,
}

/// DejaVu Sans and the glyphs rasterised so far, per thread.
struct Typeface {
    font: FontRef<'static>,
    glyphs: HashMap<(GlyphId, u32), Option<GlyphBitmap>>,
}

thread_local! {
    static TYPEFACE: RefCell<Typeface> = RefCell::new(Typeface {
        font: FontRef::try_from_slice(dejavu::sans::regular())
            .expect("the embedded DejaVu Sans parses"),
        glyphs: HashMap::new(),
    });
}

impl Typeface {
    /// The glyphs of `text` at `size` px with their pen positions (kerned), and the advance.
    fn layout(&self, text: &str, size: f32) -> (Vec<(GlyphId, f32)>, f32) {
        let f = self.font.as_scaled(PxScale::from(size));
        let mut x = 0.0f32;
        let mut prev: Option<GlyphId> = None;
        let mut out = Vec::with_capacity(text.len());
        for ch in text.chars() {
            let id = f.glyph_id(ch);
            if let Some(p) = prev {
                x += f.kern(p, id);
            }
            out.push((id, x));
            x += f.h_advance(id);
            prev = Some(id);
        }
        (out, x)
    }

    fn bitmap(&mut self, id: GlyphId, size: f32) -> Option<&GlyphBitmap> {
        let font = &self.font;
        self.glyphs
            .entry((id, size.to_bits()))
            .or_insert_with(|| {
                let g = id.with_scale_and_position(PxScale::from(size), ab_glyph::point(0.0, 0.0));
                let outlined = font.outline_glyph(g)?;
                let b = outlined.px_bounds();
                let (w, h) = (b.width() as usize, b.height() as usize);
                let mut cover = vec![0u8; w * h];
                outlined.draw(|x, y, c| {
                    let (x, y) = (x as usize, y as usize);
                    if x < w && y < h {
                        cover[y * w + x] = (c * (BLEND_LEVELS + 1) as f32)
                            .round()
                            .clamp(0.0, (BLEND_LEVELS + 1) as f32)
                            as u8;
                    }
                });
                Some(GlyphBitmap {
                    left: b.min.x as i32,
                    top: b.min.y as i32,
                    width: w,
                    cover,
                })
            })
            .as_ref()
    }
}

/// The width in pixels of `text` at `size` px.
pub fn text_width(text: &str, size: f32) -> usize {
    TYPEFACE.with(|t| t.borrow().layout(text, size).1.ceil() as usize)
}

/// The palette index of a pixel showing `fg` at `level` (1 …= `BLEND_LEVELS + 1`, the last
/// full coverage) over the index `under`.
fn blend(fg: u8, under: u8, level: u8) -> u8 {
    let full = BLEND_LEVELS as u8 + 1;
    if level >= full {
        return fg;
    }
    for (k, &(f, bg)) in TEXT_BLENDS.iter().enumerate() {
        if f != fg {
            continue;
        }
        let first = (FIRST_BLEND + k * BLEND_LEVELS) as u8;
        // Over the pair's background, or over an edge of the same text already drawn
        // (glyphs may overlap by a pixel): the stronger of the two.
        let had = if under == bg {
            Some(0)
        } else if (first..first + BLEND_LEVELS as u8).contains(&under) {
            Some(under - first + 1)
        } else {
            None
        };
        if let Some(had) = had {
            let l = level.max(had);
            return if l == 0 { under } else { first + l - 1 };
        }
    }
    if 2 * level >= full { fg } else { under }
}

/// Everything a frame shows, in stage coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Snapshot {
    /// Red's centre.
    pub red: (f32, f32),
    /// Blue's centre.
    pub blue: (f32, f32),
    /// The ball's centre.
    pub ball: (f32, f32),
    /// Goals (red, blue).
    pub score: (u32, u32),
    /// Ticks played.
    pub tick: u32,
    /// The latest goal: who scored and after which tick.
    pub last_goal: Option<(Side, u32)>,
}

impl Snapshot {
    /// The state of `game` (its tick counter is `time_steps`).
    pub fn of(game: &Game, last_goal: Option<(Side, u32)>) -> Snapshot {
        let p = |x: soccerlab_core::math::Fx, y: soccerlab_core::math::Fx| {
            (x.to_num::<f32>(), y.to_num::<f32>())
        };
        Snapshot {
            red: p(game.red.x, game.red.y),
            blue: p(game.blue.x, game.blue.y),
            ball: p(game.ball.x, game.ball.y),
            score: (game.score_red, game.score_blue),
            tick: game.time_steps,
            last_goal,
        }
    }
}

/// Names shown above each side.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Labels {
    /// Red's agent.
    pub red: String,
    /// Blue's agent.
    pub blue: String,
}

/// The pixel column and row of stage point `(x, y)` (continuous; pixel `i` spans `[i, i+1)`).
pub fn to_pixel(x: f32, y: f32) -> (f32, f32) {
    (x + (WIDTH / 2) as f32, (HEIGHT / 2) as f32 - y)
}

/// One indexed-colour frame.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Canvas {
    /// Palette indices, row-major, `WIDTH * HEIGHT`.
    pub pixels: Vec<u8>,
}

impl Default for Canvas {
    fn default() -> Self {
        Canvas {
            pixels: vec![colour::BACKGROUND; WIDTH * HEIGHT],
        }
    }
}

impl Canvas {
    /// The palette index at pixel `(px, py)`.
    pub fn at(&self, px: usize, py: usize) -> u8 {
        self.pixels[py * WIDTH + px]
    }

    fn put(&mut self, px: usize, py: usize, c: u8) {
        if px < WIDTH && py < HEIGHT {
            self.pixels[py * WIDTH + px] = c;
        }
    }

    /// Fills the stage rectangle `[x0, x1] × [y0, y1]`: the pixels whose centres lie inside.
    fn rect(&mut self, x0: f32, x1: f32, y0: f32, y1: f32, c: u8) {
        let (l, t) = to_pixel(x0, y1);
        let (r, b) = to_pixel(x1, y0);
        let cols = (l.round().max(0.0) as usize)..(r.round().clamp(0.0, WIDTH as f32) as usize);
        let rows = (t.round().max(0.0) as usize)..(b.round().clamp(0.0, HEIGHT as f32) as usize);
        for py in rows {
            for px in cols.clone() {
                self.put(px, py, c);
            }
        }
    }

    /// Fills the disc of radius `r` around stage point `(x, y)`: pixels whose centres lie
    /// within `r`.
    fn disc(&mut self, x: f32, y: f32, r: f32, c: u8) {
        let (cx, cy) = to_pixel(x, y);
        let x0 = (cx - r).floor().max(0.0) as usize;
        let y0 = (cy - r).floor().max(0.0) as usize;
        let x1 = ((cx + r).ceil().max(0.0) as usize).min(WIDTH);
        let y1 = ((cy + r).ceil().max(0.0) as usize).min(HEIGHT);
        for py in y0..y1 {
            for px in x0..x1 {
                let dx = px as f32 + 0.5 - cx;
                let dy = py as f32 + 0.5 - cy;
                if dx * dx + dy * dy <= r * r {
                    self.put(px, py, c);
                }
            }
        }
    }

    /// Draws `text` at `size` px in colour `c`, starting at column `x` on the baseline row
    /// `baseline`.
    fn text(&mut self, text: &str, x: usize, baseline: usize, size: f32, c: u8) {
        TYPEFACE.with(|t| {
            let mut t = t.borrow_mut();
            let (glyphs, _) = t.layout(text, size);
            for (id, gx) in glyphs {
                let Some(g) = t.bitmap(id, size) else {
                    continue; // a space
                };
                let ox = x as i32 + gx.round() as i32 + g.left;
                let oy = baseline as i32 + g.top;
                for (row, cover) in g.cover.chunks_exact(g.width.max(1)).enumerate() {
                    let py = oy + row as i32;
                    if !(0..HEIGHT as i32).contains(&py) {
                        continue;
                    }
                    for (col, &level) in cover.iter().enumerate() {
                        let px = ox + col as i32;
                        if level == 0 || !(0..WIDTH as i32).contains(&px) {
                            continue;
                        }
                        let i = py as usize * WIDTH + px as usize;
                        self.pixels[i] = blend(c, self.pixels[i], level);
                    }
                }
            }
        });
    }

    fn text_centred(&mut self, s: &str, cx: usize, baseline: usize, size: f32, c: u8) {
        let w = text_width(s, size);
        self.text(s, cx.saturating_sub(w / 2), baseline, size, c);
    }

    /// Draws the whole frame for `s`.
    pub fn draw(&mut self, s: &Snapshot, labels: &Labels) {
        self.pixels.fill(colour::BACKGROUND);
        for (sign, solid, light) in [
            (-1.0f32, colour::RED, colour::RED_LIGHT),
            (1.0, colour::BLUE, colour::BLUE_LIGHT),
        ] {
            let post = 230.0 * sign;
            self.rect(post - 10.0, post + 10.0, -170.0, -50.0, light);
            let (bx0, bx1) = if sign > 0.0 {
                (230.0, 240.0)
            } else {
                (-240.0, -230.0)
            };
            self.rect(bx0, bx1, -60.0, -40.0, solid);
            self.disc(post, -50.0, 10.0, solid);
        }
        self.rect(-240.0, 240.0, -180.0, -160.0, colour::GROUND);
        for (p, fill) in [
            (s.red, colour::RED),
            (s.blue, colour::BLUE),
            (s.ball, colour::BALL),
        ] {
            self.disc(p.0, p.1, 10.0, colour::BLACK);
            self.disc(p.0, p.1, 8.0, fill);
        }

        // Score: "R – B" at the top centre, each number in its side's colour.
        let (r, b) = (s.score.0.to_string(), s.score.1.to_string());
        const SCORE: f32 = 30.0;
        const NAME: f32 = 17.0;
        let dash = " – ";
        let total = text_width(&format!("{r}{dash}{b}"), SCORE);
        let mut x = (WIDTH / 2).saturating_sub(total / 2);
        self.text(&r, x, 34, SCORE, colour::RED);
        x += text_width(&r, SCORE);
        self.text(dash, x, 34, SCORE, colour::BLACK);
        x += text_width(dash, SCORE);
        self.text(&b, x, 34, SCORE, colour::BLUE);
        self.text(&labels.red, 8, 28, NAME, colour::RED);
        let bw = text_width(&labels.blue, NAME);
        self.text(
            &labels.blue,
            WIDTH.saturating_sub(8 + bw),
            28,
            NAME,
            colour::BLUE,
        );

        if let Some((side, t)) = s.last_goal
            && s.tick.saturating_sub(t) < GOAL_BANNER_TICKS
        {
            let (msg, c) = match side {
                Side::Red => ("GOAL RED!", colour::RED),
                Side::Blue => ("GOAL BLUE!", colour::BLUE),
            };
            self.text_centred(msg, WIDTH / 2, 92, 40.0, c);
        }
        let clock = format!(
            "tick {}   {}.{} s",
            s.tick,
            s.tick / TICKS_PER_SECOND,
            (s.tick % TICKS_PER_SECOND) * 10 / TICKS_PER_SECOND
        );
        self.text(&clock, 8, HEIGHT - 5, 15.0, colour::WHITE);
    }
}

/// Centiseconds from the start at which tick `t` is shown (30 ticks/s, rounded).
fn centis(t: u32) -> u64 {
    (u64::from(t) * 100 * 2 + u64::from(TICKS_PER_SECOND)) / (2 * u64::from(TICKS_PER_SECOND))
}

/// The GIF delay (centiseconds) of each snapshot, given the ticks they show.
pub fn delays(ticks: &[u32]) -> Vec<u16> {
    let mut d: Vec<u16> = ticks
        .windows(2)
        .map(|w| (centis(w[1]).saturating_sub(centis(w[0]))).clamp(1, u64::from(u16::MAX)) as u16)
        .collect();
    if !ticks.is_empty() {
        d.push(FINAL_HOLD_CS);
    }
    d
}

/// Encodes `snapshots` as an animated, looping GIF in memory. Frames after the first only
/// carry the rectangle that changed.
pub fn gif_bytes(snapshots: &[Snapshot], labels: &Labels) -> Result<Vec<u8>> {
    let palette: Vec<u8> = PALETTE.iter().flatten().copied().collect();
    let mut out = Vec::new();
    {
        let mut enc = gif::Encoder::new(&mut out, WIDTH as u16, HEIGHT as u16, &palette)
            .context("starting the GIF")?;
        enc.set_repeat(gif::Repeat::Infinite)
            .context("writing the GIF loop extension")?;
        let ticks: Vec<u32> = snapshots.iter().map(|s| s.tick).collect();
        let delays = delays(&ticks);
        let mut prev: Option<Canvas> = None;
        let mut canvas = Canvas::default();
        for (s, &delay) in snapshots.iter().zip(&delays) {
            canvas.draw(s, labels);
            let (left, top, w, h) = match &prev {
                None => (0, 0, WIDTH, HEIGHT),
                Some(p) => changed_rect(p, &canvas).unwrap_or((0, 0, 1, 1)),
            };
            let mut buf = Vec::with_capacity(w * h);
            for row in top..top + h {
                buf.extend_from_slice(&canvas.pixels[row * WIDTH + left..row * WIDTH + left + w]);
            }
            let frame = gif::Frame {
                delay,
                dispose: gif::DisposalMethod::Keep,
                left: left as u16,
                top: top as u16,
                width: w as u16,
                height: h as u16,
                buffer: Cow::Owned(buf),
                ..gif::Frame::default()
            };
            enc.write_frame(&frame).context("writing a GIF frame")?;
            match &mut prev {
                Some(p) => p.pixels.copy_from_slice(&canvas.pixels),
                None => prev = Some(canvas.clone()),
            }
        }
    }
    Ok(out)
}

/// The bounding box `(left, top, width, height)` of the pixels that differ.
fn changed_rect(a: &Canvas, b: &Canvas) -> Option<(usize, usize, usize, usize)> {
    let (mut x0, mut y0, mut x1, mut y1) = (WIDTH, HEIGHT, 0, 0);
    for py in 0..HEIGHT {
        let ra = &a.pixels[py * WIDTH..(py + 1) * WIDTH];
        let rb = &b.pixels[py * WIDTH..(py + 1) * WIDTH];
        if ra == rb {
            continue;
        }
        let first = ra.iter().zip(rb).position(|(p, q)| p != q).unwrap_or(0);
        let last = WIDTH
            - 1
            - ra.iter()
                .zip(rb)
                .rev()
                .position(|(p, q)| p != q)
                .unwrap_or(0);
        x0 = x0.min(first);
        x1 = x1.max(last);
        y0 = y0.min(py);
        y1 = y1.max(py);
    }
    (x0 <= x1).then(|| (x0, y0, x1 - x0 + 1, y1 - y0 + 1))
}

/// Writes the GIF of `snapshots` to `path` atomically.
pub fn write_gif(path: &Path, snapshots: &[Snapshot], labels: &Labels) -> Result<()> {
    let bytes =
        gif_bytes(snapshots, labels).with_context(|| format!("rendering {}", path.display()))?;
    crate::fsutil::write_atomic(path, &bytes)
}

fn hex(c: u8) -> String {
    let [r, g, b] = PALETTE[c as usize];
    format!("#{r:02x}{g:02x}{b:02x}")
}

/// An SVG animation (SMIL, discrete steps, looping) of the same snapshots: the static
/// pitch, the three circles moving, the score and a clock in whole seconds.
pub fn svg_string(snapshots: &[Snapshot], labels: &Labels) -> String {
    let n = snapshots.len().max(1);
    let ticks: Vec<u32> = snapshots.iter().map(|s| s.tick).collect();
    let total_cs: u64 = delays(&ticks)
        .iter()
        .map(|&d| u64::from(d))
        .sum::<u64>()
        .max(1);
    let dur = format!("{:.2}s", total_cs as f64 / 100.0);
    // Key times: the start of each frame as a fraction of the whole.
    let mut key_times = Vec::with_capacity(n);
    let mut acc = 0u64;
    for d in delays(&ticks) {
        key_times.push(format!("{:.5}", acc as f64 / total_cs as f64));
        acc += u64::from(d);
    }
    let key_times = key_times.join(";");
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{HEIGHT}" viewBox="0 0 {WIDTH} {HEIGHT}" font-family="DejaVu Sans, sans-serif">"#
    );
    let _ = writeln!(
        s,
        r#"<rect width="{WIDTH}" height="{HEIGHT}" fill="{}"/>"#,
        hex(colour::BACKGROUND)
    );
    for (sign, solid, light) in [
        (-1.0f32, colour::RED, colour::RED_LIGHT),
        (1.0, colour::BLUE, colour::BLUE_LIGHT),
    ] {
        let post = 230.0 * sign;
        let (px, py) = to_pixel(post - 10.0, -50.0);
        let _ = writeln!(
            s,
            r#"<rect x="{px}" y="{py}" width="20" height="120" fill="{}"/>"#,
            hex(light)
        );
        let bx = if sign > 0.0 { 230.0 } else { -240.0 };
        let (bpx, bpy) = to_pixel(bx, -40.0);
        let _ = writeln!(
            s,
            r#"<rect x="{bpx}" y="{bpy}" width="10" height="20" fill="{}"/>"#,
            hex(solid)
        );
        let (cx, cy) = to_pixel(post, -50.0);
        let _ = writeln!(
            s,
            r#"<circle cx="{cx}" cy="{cy}" r="10" fill="{}"/>"#,
            hex(solid)
        );
    }
    let _ = writeln!(
        s,
        r#"<rect x="0" y="340" width="{WIDTH}" height="20" fill="{}"/>"#,
        hex(colour::GROUND)
    );
    type Pick = fn(&Snapshot) -> (f32, f32);
    let objects: [(Pick, u8); 3] = [
        (|s| s.red, colour::RED),
        (|s| s.blue, colour::BLUE),
        (|s| s.ball, colour::BALL),
    ];
    for (pick, fill) in objects {
        let first = snapshots.first().map(pick).unwrap_or((0.0, 0.0));
        let (cx, cy) = to_pixel(first.0, first.1);
        let xs: Vec<String> = snapshots
            .iter()
            .map(|q| format!("{:.2}", to_pixel(pick(q).0, 0.0).0))
            .collect();
        let ys: Vec<String> = snapshots
            .iter()
            .map(|q| format!("{:.2}", to_pixel(0.0, pick(q).1).1))
            .collect();
        let _ = writeln!(
            s,
            r#"<circle cx="{cx:.2}" cy="{cy:.2}" r="9" fill="{}" stroke="black" stroke-width="2">"#,
            hex(fill)
        );
        for (attr, vals) in [("cx", xs), ("cy", ys)] {
            let _ = writeln!(
                s,
                r#"<animate attributeName="{attr}" values="{}" keyTimes="{key_times}" dur="{dur}" calcMode="discrete" repeatCount="indefinite"/>"#,
                vals.join(";")
            );
        }
        let _ = writeln!(s, "</circle>");
    }
    let _ = writeln!(
        s,
        r#"<text x="8" y="26" font-size="16" fill="{}">{}</text>"#,
        hex(colour::RED),
        xml(&labels.red)
    );
    let _ = writeln!(
        s,
        r#"<text x="{}" y="26" font-size="16" text-anchor="end" fill="{}">{}</text>"#,
        WIDTH - 8,
        hex(colour::BLUE),
        xml(&labels.blue)
    );
    // Texts that change: one element per run of equal text, visible only during its run
    // (the first run is visible without animation, for static renderers).
    let segments = |label: &dyn Fn(&Snapshot) -> String| {
        let mut runs: Vec<(usize, usize, String)> = Vec::new();
        for (i, q) in snapshots.iter().enumerate() {
            let t = label(q);
            match runs.last_mut() {
                Some((_, end, prev)) if *prev == t => *end = i + 1,
                _ => runs.push((i, i + 1, t)),
            }
        }
        runs
    };
    let starts: Vec<f64> = {
        let mut v = Vec::with_capacity(n + 1);
        let mut acc = 0u64;
        for d in delays(&ticks) {
            v.push(acc as f64 / total_cs as f64);
            acc += u64::from(d);
        }
        v.push(1.0);
        v
    };
    let mut changing = |label: &dyn Fn(&Snapshot) -> String, attrs: &str| {
        for (a, b, text) in segments(label) {
            let (ta, tb) = (starts[a], starts[b]);
            let (values, times) = if a == 0 && b == n {
                ("visible".to_string(), "0".to_string())
            } else if a == 0 {
                ("visible;hidden".into(), format!("0;{tb:.5}"))
            } else if b == n {
                ("hidden;visible".into(), format!("0;{ta:.5}"))
            } else {
                ("hidden;visible;hidden".into(), format!("0;{ta:.5};{tb:.5}"))
            };
            let _ = writeln!(
                s,
                r#"<text {attrs} visibility="{}">{}<animate attributeName="visibility" values="{values}" keyTimes="{times}" dur="{dur}" calcMode="discrete" repeatCount="indefinite"/></text>"#,
                if a == 0 { "visible" } else { "hidden" },
                xml(&text)
            );
        }
    };
    changing(
        &|q| format!("{} - {}", q.score.0, q.score.1),
        &format!(
            r#"x="{}" y="32" font-size="24" text-anchor="middle" fill="black""#,
            WIDTH / 2
        ),
    );
    changing(
        &|q| format!("{} s", q.tick / TICKS_PER_SECOND),
        &format!(
            r#"x="8" y="355" font-size="14" fill="{}""#,
            hex(colour::WHITE)
        ),
    );
    let _ = writeln!(s, "</svg>");
    s
}

fn xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Writes the SVG animation of `snapshots` to `path` atomically.
pub fn write_svg(path: &Path, snapshots: &[Snapshot], labels: &Labels) -> Result<()> {
    crate::fsutil::write_text(path, &svg_string(snapshots, labels))
}

#[cfg(test)]
mod tests {
    use super::*;
    use soccerlab_core::pen::{Keys, Preset};

    fn snap() -> Snapshot {
        Snapshot {
            red: (-200.0, -151.0),
            blue: (200.0, -151.0),
            ball: (0.0, 0.0),
            score: (3, 7),
            tick: 76,
            last_goal: None,
        }
    }

    fn labels() -> Labels {
        Labels {
            red: "atul".into(),
            blue: "random".into(),
        }
    }

    #[test]
    fn frame_is_the_stage_with_objects_where_the_physics_puts_them() {
        let mut c = Canvas::default();
        assert_eq!(c.pixels.len(), WIDTH * HEIGHT);
        c.draw(&snap(), &labels());
        // The ball at the centre: fill at (240, 180), outline ring between radius 8 and 10.
        assert_eq!(c.at(240, 180), colour::BALL);
        assert_eq!(c.at(240, 180 - 9), colour::BLACK);
        assert_eq!(c.at(240, 180 - 12), colour::BACKGROUND);
        // Red at (−200, −151) → pixel (40, 331).
        assert_eq!(c.at(40, 331), colour::RED);
        assert_eq!(c.at(440, 331), colour::BLUE);
        assert_eq!(c.at(40 + 9, 331), colour::BLACK);
        // Ground band: rows 340..360, outside the clock text.
        assert_eq!(c.at(300, 341), colour::GROUND);
        assert_eq!(c.at(300, 339), colour::BACKGROUND);
        // Goals: right post light blue at x 225 (col 465), block solid at (235, −45).
        assert_eq!(c.at(465, 300), colour::BLUE_LIGHT);
        assert_eq!(c.at(14, 300), colour::RED_LIGHT);
        let (bx, by) = to_pixel(235.0, -45.0);
        assert_eq!(c.at(bx as usize, by as usize), colour::BLUE);
        let (cx, cy) = to_pixel(-230.0, -50.0);
        assert_eq!(c.at(cx as usize, cy as usize), colour::RED);
        // The score is drawn in the team colours near the top centre.
        let top: Vec<u8> = (8..30)
            .flat_map(|y| (180..300).map(move |x| (x, y)))
            .map(|(x, y)| c.at(x, y))
            .collect();
        assert!(top.contains(&colour::RED) && top.contains(&colour::BLUE));
        assert!(
            (340..360).any(|y| (0..200).any(|x| c.at(x, y) == colour::WHITE)),
            "clock text"
        );
    }

    #[test]
    fn the_ball_follows_the_game() {
        let mut g = Game::new(Preset::Classic);
        for _ in 0..10 {
            g.step(Keys::NONE, Keys::NONE);
        }
        let s = Snapshot::of(&g, None);
        assert_eq!(s.tick, 10);
        let (bx, by) = to_pixel(s.ball.0, s.ball.1);
        assert!(by > 180.0, "the ball has fallen");
        let mut c = Canvas::default();
        c.draw(&s, &labels());
        assert_eq!(c.at(bx as usize, by as usize), colour::BALL);
    }

    #[test]
    fn banner_after_a_goal_only() {
        let mut c = Canvas::default();
        let mut s = snap();
        c.draw(&s, &labels());
        let without = c.clone();
        s.last_goal = Some((Side::Blue, 70));
        c.draw(&s, &labels());
        assert_ne!(c, without);
        s.tick = 70 + GOAL_BANNER_TICKS;
        let mut later = Canvas::default();
        later.draw(&s, &Labels::default());
        let mut none = Canvas::default();
        s.last_goal = None;
        none.draw(&s, &Labels::default());
        assert_eq!(later, none);
    }

    #[test]
    fn text_is_anti_aliased_dejavu_in_the_palette() {
        // Every blend entry lies between its text colour and background.
        for (k, &(fg, bg)) in TEXT_BLENDS.iter().enumerate() {
            let (f, b) = (PALETTE[fg as usize], PALETTE[bg as usize]);
            for l in 0..BLEND_LEVELS {
                let m = PALETTE[FIRST_BLEND + k * BLEND_LEVELS + l];
                for c in 0..3 {
                    assert!(m[c] >= f[c].min(b[c]) && m[c] <= f[c].max(b[c]), "{k} {l}");
                }
            }
        }
        let full = BLEND_LEVELS as u8 + 1;
        assert_eq!(blend(colour::RED, colour::BACKGROUND, full), colour::RED);
        assert_eq!(blend(colour::RED, colour::BACKGROUND, 1), FIRST_BLEND as u8);
        // Over a colour without blends: at least half covered takes the text colour.
        assert_eq!(blend(colour::RED, colour::BALL, full), colour::RED);
        assert_eq!(blend(colour::RED, colour::BALL, 0), colour::BALL);
        // An edge drawn twice (overlapping glyphs) stays an edge, and full coverage wins.
        let edge = blend(colour::BLUE, colour::BACKGROUND, 1);
        assert_ne!(edge, colour::BLUE);
        assert_eq!(blend(colour::BLUE, edge, 1), edge);
        assert_eq!(blend(colour::BLUE, edge, full), colour::BLUE);

        let mut c = Canvas::default();
        c.draw(&snap(), &labels());
        let used: std::collections::BTreeSet<u8> = c.pixels.iter().copied().collect();
        assert!(
            used.iter().any(|&i| usize::from(i) >= FIRST_BLEND),
            "edges use the blend entries: {used:?}"
        );
        assert!(used.iter().all(|&i| usize::from(i) < PALETTE.len()));
        // Text widths follow the font: proportional, not a fixed advance.
        assert!(text_width("iiii", 20.0) < text_width("MMMM", 20.0));
        assert!(text_width("random", 17.0) > 40 && text_width("random", 17.0) < 70);
    }

    #[test]
    fn delays_average_thirty_ticks_per_second() {
        let ticks: Vec<u32> = (0..=30).collect();
        let d = delays(&ticks);
        assert_eq!(d.len(), 31);
        assert_eq!(d[..30].iter().map(|&x| u32::from(x)).sum::<u32>(), 100);
        assert!(d[..30].iter().all(|&x| x == 3 || x == 4));
        assert_eq!(*d.last().unwrap(), FINAL_HOLD_CS);
        assert_eq!(delays(&[0, 3, 6]), vec![10, 10, FINAL_HOLD_CS]);
    }

    #[test]
    fn gif_has_the_header_size_and_frame_count() {
        let mut shots = Vec::new();
        let mut g = Game::new(Preset::Classic);
        shots.push(Snapshot::of(&g, None));
        for _ in 0..4 {
            g.step(Keys::from_bits(2), Keys::NONE);
            shots.push(Snapshot::of(&g, None));
        }
        shots.push(*shots.last().unwrap()); // an unchanged frame still counts
        let bytes = gif_bytes(&shots, &labels()).unwrap();
        assert_eq!(&bytes[..6], b"GIF89a");
        let mut opts = gif::DecodeOptions::new();
        opts.set_color_output(gif::ColorOutput::Indexed);
        let mut dec = opts.read_info(bytes.as_slice()).unwrap();
        assert_eq!(
            (dec.width() as usize, dec.height() as usize),
            (WIDTH, HEIGHT)
        );
        let mut frames = 0;
        let mut first = Vec::new();
        while let Some(f) = dec.read_next_frame().unwrap() {
            if frames == 0 {
                assert_eq!((f.width as usize, f.height as usize), (WIDTH, HEIGHT));
                first = f.buffer.to_vec();
            }
            frames += 1;
        }
        assert_eq!(frames, shots.len());
        // The first frame decodes to exactly the drawn canvas.
        let mut c = Canvas::default();
        c.draw(&shots[0], &labels());
        assert_eq!(first, c.pixels);
    }

    #[test]
    fn svg_animates_every_snapshot() {
        let shots = vec![
            snap(),
            Snapshot {
                tick: 77,
                score: (3, 8),
                ..snap()
            },
        ];
        let svg = svg_string(&shots, &labels());
        assert!(svg.starts_with("<svg"));
        assert!(svg.trim_end().ends_with("</svg>"));
        assert_eq!(svg.matches("<animate attributeName=\"cx\"").count(), 3);
        assert!(svg.contains("3 - 7") && svg.contains("3 - 8"));
        assert!(svg.contains("keyTimes=\"0.00000;"));
    }
}
