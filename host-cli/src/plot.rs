//! Line charts for training-run figures (cumulative wins/losses vs games,
//! steps per game, win probability per 100 games, two runs compared, …), and
//! the two things every figure of the CLI shares: the embedded font and the
//! PNG writer.
//!
//! Charts are drawn with `plotters` (no default features: no `image`, no
//! `font-kit`, no system fonts) using DejaVu Sans embedded in the binary
//! through the `dejavu` crate, so PNG text renders on a bare machine
//! ([`ensure_font`], [`FONT`]). PNGs are encoded with the pure-Rust `png`
//! crate ([`encode_png`]) and written with [`crate::fsutil::write_atomic`]
//! ([`write_rgb_png`] does both), so a reader never sees a half-written figure.
//!
//! Non-finite points (NaN, ±inf) are skipped: the line joins the finite
//! neighbours. An empty chart still renders its axes, title and legend; a
//! series with a single point is drawn as a dot.

use std::fmt;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

/// Width and height of written figures, in pixels (SVG user units alike).
pub const SIZE: (u32, u32) = (800, 500);

/// One named line.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// A line chart: title, axis labels, lines and an optional fixed y range
/// (`None` = fit the data with a small margin).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub y_range: Option<(f64, f64)>,
}

/// Why a figure could not be written; the message names the path.
#[derive(Debug)]
pub struct PlotError(pub String);

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for PlotError {}

/// Renders `chart` as an 800x500 RGB PNG at `path` (atomically).
pub fn write_png(chart: &Chart, path: &Path) -> Result<(), PlotError> {
    let rgb = render_rgb(chart).map_err(|e| fail(path, "cannot render PNG", e))?;
    write_rgb_png(path, SIZE, &rgb).map_err(|e| PlotError(format!("{e:#}")))
}

/// Renders `chart` as an 800x500 SVG at `path` (atomically).
pub fn write_svg(chart: &Chart, path: &Path) -> Result<(), PlotError> {
    let svg = render_svg(chart).map_err(|e| fail(path, "cannot render SVG", e))?;
    crate::fsutil::write_text(path, &svg).map_err(|e| PlotError(format!("{e:#}")))
}

fn fail(path: &Path, what: &str, detail: impl fmt::Display) -> PlotError {
    PlotError(format!("{}: {what}: {detail}", path.display()))
}

// ---------------------------------------------------------------------------
// PNG output: every PNG the CLI writes goes through these two.

/// Encodes a tightly packed 8-bit RGB buffer of `w` x `h` pixels as a PNG.
pub fn encode_png((w, h): (u32, u32), rgb: &[u8]) -> anyhow::Result<Vec<u8>> {
    anyhow::ensure!(
        rgb.len() == w as usize * h as usize * 3,
        "RGB buffer of {} bytes for {w} x {h} pixels",
        rgb.len()
    );
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(out)
}

/// Encodes an 8-bit RGB buffer (see [`encode_png`]) and writes it to `path` atomically.
pub fn write_rgb_png(path: &Path, size: (u32, u32), rgb: &[u8]) -> anyhow::Result<()> {
    let bytes =
        encode_png(size, rgb).map_err(|e| e.context(format!("encoding {}", path.display())))?;
    crate::fsutil::write_atomic(path, &bytes)
}

// ---------------------------------------------------------------------------
// Rendering

/// The family name under which [`ensure_font`] registers DejaVu Sans with plotters.
pub const FONT: &str = "sans-serif";

/// Registers the embedded font with plotters once per process; every figure
/// that draws text with plotters calls this first.
///
/// (plotters 0.3.7 with `ab_glyph` does not compile for wasm32 targets at
/// all; this module is for native hosts.)
pub fn ensure_font() -> Result<(), String> {
    static REGISTERED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err("embedded DejaVu Sans font could not be parsed".into())
    }
}

/// Runs a rendering closure, turning a panic inside plotters into an error so
/// that a bad figure never takes the calling program down.
pub fn guarded<T>(f: impl FnOnce() -> Result<T, String>) -> Result<T, String> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(format!("plotting library panicked: {msg}"))
        }
    }
}

/// Renders to a raw 8-bit RGB buffer of `SIZE`.
fn render_rgb(chart: &Chart) -> Result<Vec<u8>, String> {
    ensure_font()?;
    let (w, h) = SIZE;
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    guarded(|| {
        let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
        draw(&root, chart, true)?;
        root.present().map_err(|e| e.to_string())
    })?;
    Ok(rgb)
}

fn render_svg(chart: &Chart) -> Result<String, String> {
    ensure_font()?;
    let mut svg = String::new();
    guarded(|| {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        draw(&root, chart, false)?;
        root.present().map_err(|e| e.to_string())
    })?;
    Ok(svg)
}

// ---------------------------------------------------------------------------

/// Tableau 10: distinct, colour-blind-friendlier than pure RGB.
const PALETTE: [RGBColor; 10] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0x8c, 0x56, 0x4b),
    RGBColor(0xe3, 0x77, 0xc2),
    RGBColor(0x7f, 0x7f, 0x7f),
    RGBColor(0xbc, 0xbd, 0x22),
    RGBColor(0x17, 0xbe, 0xcf),
];

fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Only finite points are drawn. Coordinates beyond ±1e300 are skipped too, so
/// the axis span itself stays finite.
fn usable(&(x, y): &(f64, f64)) -> bool {
    const LIMIT: f64 = 1e300;
    x.is_finite() && y.is_finite() && x.abs() <= LIMIT && y.abs() <= LIMIT
}

fn data_bounds(chart: &Chart) -> Option<((f64, f64), (f64, f64))> {
    let mut it = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| usable(p));
    let &(x0, y0) = it.next()?;
    let mut b = ((x0, x0), (y0, y0));
    for &(x, y) in it {
        b.0 = (b.0.0.min(x), b.0.1.max(x));
        b.1 = (b.1.0.min(y), b.1.1.max(y));
    }
    Some(b)
}

/// Widens a degenerate range (single value) so the axis has a span.
fn widen((lo, hi): (f64, f64)) -> (f64, f64) {
    if hi > lo {
        return (lo, hi);
    }
    let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
    (lo - d, hi + d)
}

/// Axis ranges: x fits the data exactly; y fits it with a 5 % margin unless
/// the chart fixes it. No data: (0, 1) on both axes.
fn axis_ranges(chart: &Chart) -> ((f64, f64), (f64, f64)) {
    let (xr, yr) = match data_bounds(chart) {
        Some((xr, yr)) => {
            let xr = widen(xr);
            let (lo, hi) = widen(yr);
            let pad = (hi - lo) * 0.05;
            (xr, (lo - pad, hi + pad))
        }
        None => ((0.0, 1.0), (0.0, 1.0)),
    };
    let yr = match chart.y_range {
        Some((lo, hi)) if lo.is_finite() && hi.is_finite() && lo != hi => (lo.min(hi), lo.max(hi)),
        _ => yr,
    };
    (xr, yr)
}

type Rect = ((f64, f64), (f64, f64));

fn in_rect((x, y): (f64, f64), ((x0, x1), (y0, y1)): Rect) -> bool {
    (x0..=x1).contains(&x) && (y0..=y1).contains(&y)
}

/// Clips segment `a`-`b` to `rect` (Liang–Barsky); `None` if it lies outside.
fn clip_segment(a: (f64, f64), b: (f64, f64), rect: Rect) -> Option<((f64, f64), (f64, f64))> {
    let ((x0, x1), (y0, y1)) = rect;
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x0),
        (dx, x1 - a.0),
        (-dy, a.1 - y0),
        (dy, y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| (a.0 + dx * t, a.1 + dy * t);
    Some((
        if t0 > 0.0 { at(t0) } else { a },
        if t1 < 1.0 { at(t1) } else { b },
    ))
}

/// Splits a polyline into the runs that lie inside `rect`.
///
/// Kept although plotters "clips": plotters 0.3.7 does not cut a path at the
/// plotting area, it maps every out-of-range vertex onto the area's border
/// (`BackendCoordOnly` → `Rect::truncate`), so a line that leaves a fixed y
/// range (win probability is fixed to 0..1) would be bent and drawn along the
/// border. The test `lines_leaving_the_range_are_cut_at_the_border_not_bent_along_it`
/// fails without this function.
fn clip_polyline(pts: &[(f64, f64)], rect: Rect) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for w in pts.windows(2) {
        match clip_segment(w[0], w[1], rect) {
            Some((a, b)) => {
                if current.last() != Some(&a) {
                    if current.len() > 1 {
                        runs.push(std::mem::take(&mut current));
                    }
                    current.clear();
                    current.push(a);
                }
                if current.last() != Some(&b) {
                    current.push(b);
                }
            }
            None => {
                if current.len() > 1 {
                    runs.push(std::mem::take(&mut current));
                }
                current.clear();
            }
        }
    }
    if current.len() > 1 {
        runs.push(current);
    }
    runs
}

/// Thins a long line whose x never decreases to what the figure can show:
/// the x range is cut into `buckets` columns and each column keeps its first,
/// lowest, highest and last point, in order (the "M4" reduction), so the drawn
/// envelope is unchanged. Other lines are returned as they are.
///
/// Not clipping but a size and speed measure: a run of a million games has
/// 10,000 points per series (one per 100 games), and the PNG path draws each segment as its own
/// element (see [`draw`]) while the SVG writes each point as text; at most four
/// points per pixel column look the same and keep both small and fast.
fn decimate(pts: Vec<(f64, f64)>, (x0, x1): (f64, f64), buckets: usize) -> Vec<(f64, f64)> {
    let buckets = buckets.max(1);
    if pts.len() <= 4 * buckets || x1 <= x0 || pts.windows(2).any(|w| w[1].0 < w[0].0) {
        return pts;
    }
    let column = |x: f64| {
        let f = (x - x0) / (x1 - x0) * buckets as f64;
        (f.max(0.0) as usize).min(buckets - 1)
    };
    let mut out = Vec::with_capacity(4 * buckets);
    let mut start = 0;
    while start < pts.len() {
        let col = column(pts[start].0);
        let mut end = start + 1;
        while end < pts.len() && column(pts[end].0) == col {
            end += 1;
        }
        let group = &pts[start..end];
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in group.iter().enumerate() {
            if p.1 < group[lo].1 {
                lo = i;
            }
            if p.1 > group[hi].1 {
                hi = i;
            }
        }
        let mut keep = [0, lo.min(hi), lo.max(hi), group.len() - 1];
        keep.sort_unstable();
        let mut last = None;
        for k in keep {
            if last != Some(k) {
                out.push(group[k]);
                last = Some(k);
            }
        }
        start = end;
    }
    out
}

/// Tick labels: short decimals, scientific notation for very large or small
/// magnitudes, no float noise such as `0.30000000000000004`.
fn fmt_tick(v: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    let a = v.abs();
    if a < 1e-12 {
        return "0".into();
    }
    fn trim(s: &str) -> &str {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.')
        } else {
            s
        }
    }
    if !(1e-3..1e6).contains(&a) {
        let s = format!("{v:.3e}");
        let (mantissa, exp) = s.split_once('e').unwrap_or((&s, "0"));
        format!("{}e{exp}", trim(mantissa))
    } else {
        let s = trim(&format!("{v:.6}")).to_string();
        if s == "-0" { "0".into() } else { s }
    }
}

/// Picks the plot corner the data crosses least for the legend box.
fn legend_corner(
    chart: &Chart,
    (xr, yr): ((f64, f64), (f64, f64)),
    box_frac: (f64, f64),
) -> SeriesLabelPosition {
    // Corners in order of preference on ties: (x at right?, y at top?).
    let corners = [(true, true), (false, true), (true, false), (false, false)];
    let (fw, fh) = (box_frac.0.clamp(0.05, 1.0), box_frac.1.clamp(0.05, 1.0));
    let mut hits = [0usize; 4];
    let mut count = |x: f64, y: f64| {
        let fx = (x - xr.0) / (xr.1 - xr.0);
        let fy = (y - yr.0) / (yr.1 - yr.0);
        for (k, &(right, top)) in corners.iter().enumerate() {
            let in_x = if right { fx >= 1.0 - fw } else { fx <= fw };
            let in_y = if top { fy >= 1.0 - fh } else { fy <= fh };
            if in_x && in_y {
                hits[k] += 1;
            }
        }
    };
    for s in &chart.series {
        let pts: Vec<_> = s.points.iter().copied().filter(usable).collect();
        if let [p] = pts[..] {
            count(p.0, p.1);
        }
        for w in pts.windows(2) {
            // Sample along each segment so sparse lines still count.
            for i in 0..=8 {
                let t = f64::from(i) / 8.0;
                count(
                    w[0].0 + (w[1].0 - w[0].0) * t,
                    w[0].1 + (w[1].1 - w[0].1) * t,
                );
            }
        }
    }
    let best = (0..4).min_by_key(|&k| hits[k]).unwrap_or(0);
    match corners[best] {
        (true, true) => SeriesLabelPosition::UpperRight,
        (false, true) => SeriesLabelPosition::UpperLeft,
        (true, false) => SeriesLabelPosition::LowerRight,
        (false, false) => SeriesLabelPosition::LowerLeft,
    }
}

/// Draws `chart` on `root`. With `per_segment`, each line segment is its own
/// path: plotters' bitmap backend turns a wide polyline into one polygon with
/// mitred joins, which throws long spikes across the figure at the sharp
/// zig-zags of noisy data (e.g. steps per game). Separate 2-point paths are
/// plain rectangles; at 2 px width the missing joins are invisible. The SVG
/// backend strokes polylines natively, so it keeps one path per run.
fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &Chart,
    per_segment: bool,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;

    let (xr, yr) = axis_ranges(chart);
    let title_style = (FONT, 22).into_font();
    let mut builder = ChartBuilder::on(root);
    builder
        .margin(15)
        .margin_right(25)
        .x_label_area_size(50)
        .y_label_area_size(80);
    if !chart.title.is_empty() {
        builder.caption(&chart.title, title_style);
    }
    let mut ctx = builder
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(e)?;

    let fmt = |v: &f64| fmt_tick(*v);
    ctx.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt)
        .x_labels(8)
        .y_labels(8)
        .bold_line_style(RGBColor(225, 225, 225))
        .light_line_style(TRANSPARENT)
        .axis_style(BLACK)
        .draw()
        .map_err(e)?;

    let plot_w = ctx.plotting_area().dim_in_pixel().0.max(1);
    let legend_style = (FONT, 14).into_font();
    let mut max_label_w = 0u32;
    for (i, s) in chart.series.iter().enumerate() {
        let c = colour(i);
        let style = c.stroke_width(2);
        let pts: Vec<(f64, f64)> = s.points.iter().copied().filter(usable).collect();
        let pts = decimate(pts, xr, 2 * plot_w as usize);
        let anno = if pts.len() == 1 {
            let inside = pts.iter().copied().filter(|p| in_rect(*p, (xr, yr)));
            ctx.draw_series(inside.map(|p| Circle::new(p, 4, c.filled())))
                .map_err(e)?
        } else {
            let runs = clip_polyline(&pts, (xr, yr));
            if per_segment {
                // Round joins: a dot the width of the line at each inner vertex.
                let joins = runs.iter().flat_map(|run| &run[1..run.len() - 1]);
                ctx.draw_series(joins.map(|&p| Circle::new(p, 1, c.filled())))
                    .map_err(e)?;
                let segments = runs.iter().flat_map(|run| run.windows(2));
                ctx.draw_series(segments.map(|seg| PathElement::new(seg.to_vec(), style)))
                    .map_err(e)?
            } else {
                ctx.draw_series(runs.into_iter().map(|run| PathElement::new(run, style)))
                    .map_err(e)?
            }
        };
        if !s.label.is_empty() {
            let text_style = legend_style.clone().into_text_style(root);
            let w = root
                .estimate_text_size(&s.label, &text_style)
                .map_or(0, |d| d.0);
            max_label_w = max_label_w.max(w);
            anno.label(s.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], style));
        }
    }

    let labelled = chart.series.iter().filter(|s| !s.label.is_empty()).count();
    if labelled > 0 {
        let (pw, ph) = ctx.plotting_area().dim_in_pixel();
        let box_w = f64::from(max_label_w + 50);
        let box_h = labelled as f64 * 20.0 + 14.0;
        let pos = legend_corner(
            chart,
            (xr, yr),
            (box_w / f64::from(pw.max(1)), box_h / f64::from(ph.max(1))),
        );
        ctx.configure_series_labels()
            .position(pos)
            .margin(10)
            .label_font(legend_style)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .draw()
            .map_err(e)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;
    use std::sync::atomic::{AtomicUsize, Ordering};

    fn scratch_dir() -> PathBuf {
        static N: AtomicUsize = AtomicUsize::new(0);
        let dir = std::env::temp_dir().join(format!(
            "soccerlab-plot-test-{}-{}-{}",
            std::process::id(),
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos()),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn sample() -> Chart {
        let wins: Vec<(f64, f64)> = (0..=200).map(|g| (g as f64, g as f64 * 0.62)).collect();
        let losses: Vec<(f64, f64)> = (0..=200).map(|g| (g as f64, g as f64 * 0.31)).collect();
        Chart {
            title: "Cumulative results".into(),
            x_label: "games".into(),
            y_label: "count".into(),
            series: vec![
                Series {
                    label: "wins".into(),
                    points: wins,
                },
                Series {
                    label: "losses".into(),
                    points: losses,
                },
            ],
            y_range: None,
        }
    }

    /// Decodes a PNG with the `png` crate: its size and its 8-bit RGB pixels.
    pub(crate) fn decode_png(bytes: &[u8]) -> ((u32, u32), Vec<u8>) {
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
            .read_info()
            .unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(
            (info.color_type, info.bit_depth),
            (png::ColorType::Rgb, png::BitDepth::Eight)
        );
        buf.truncate(info.buffer_size());
        ((info.width, info.height), buf)
    }

    fn no_temporary_files(dir: &Path) {
        let left: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
            .collect();
        assert!(left.is_empty(), "temporary files left behind: {left:?}");
    }

    #[test]
    fn writes_png() {
        let dir = scratch_dir();
        let path = dir.join("cumulative.png");
        write_png(&sample(), &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert!(bytes.len() > 5_000, "PNG only {} bytes", bytes.len());
        let (size, rgb) = decode_png(&bytes);
        assert_eq!(size, SIZE);
        assert_eq!(rgb, render_rgb(&sample()).unwrap(), "the pixels drawn");
        no_temporary_files(&dir);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn png_has_text_pixels() {
        // The same chart with and without a title must differ: proves glyphs
        // are actually rasterised (not silently dropped for a missing font).
        let with = render_rgb(&sample()).unwrap();
        let without = render_rgb(&Chart {
            title: String::new(),
            ..sample()
        })
        .unwrap();
        assert_ne!(with, without);
    }

    #[test]
    fn png_encoding_round_trips() {
        let (w, h) = (3u32, 2u32);
        let rgb: Vec<u8> = (0..w * h * 3).map(|i| (i * 13) as u8).collect();
        let png = encode_png((w, h), &rgb).unwrap();
        assert_eq!(png[..8], *b"\x89PNG\r\n\x1a\n");
        assert_eq!(decode_png(&png), ((w, h), rgb.clone()));
        assert!(
            encode_png((w, h + 1), &rgb).is_err(),
            "buffer of the wrong size"
        );
    }

    #[test]
    fn lines_leaving_the_range_are_cut_at_the_border_not_bent_along_it() {
        // plotters maps an out-of-range vertex onto the border of the plotting area
        // (`Rect::truncate`), so a line that leaves the fixed y range would run along the
        // top edge; clip_polyline cuts it where it crosses instead. Up from 0 through the
        // top at x = 0.2, far above, back in at x = 2.8.
        let chart = Chart {
            series: vec![Series {
                label: String::new(),
                points: vec![(0.0, 0.0), (1.0, 5.0), (2.0, 5.0), (3.0, 0.0)],
            }],
            y_range: Some((0.0, 1.0)),
            ..Chart::default()
        };
        let rgb = render_rgb(&chart).unwrap();
        let w = SIZE.0 as usize;
        let line = colour(0);
        let is_line = |x: usize, y: usize| rgb[(y * w + x) * 3..][..3] == [line.0, line.1, line.2];
        let ink: Vec<(usize, usize)> = (0..SIZE.1 as usize)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .filter(|&(x, y)| is_line(x, y))
            .collect();
        assert!(!ink.is_empty(), "the line is drawn");
        let top = ink.iter().map(|p| p.1).min().unwrap();
        let (x0, x1) = (
            ink.iter().map(|p| p.0).min().unwrap(),
            ink.iter().map(|p| p.0).max().unwrap(),
        );
        // Along the top edge, only the two short stubs near the crossings carry ink.
        let along_top = ink.iter().filter(|p| p.1 <= top + 2).count();
        assert!(
            along_top < (x1 - x0) / 10,
            "{along_top} px of line along the top edge"
        );
    }

    #[test]
    fn noisy_lines_stay_inside_the_plot() {
        // Regression: plotters' wide-polyline polygoniser spiked across the
        // whole figure on zig-zag data; the figure's outer margin must stay white.
        let zigzag: Vec<(f64, f64)> = (0..1000)
            .map(|g| (g as f64, if g % 2 == 0 { 200.0 } else { 500.0 }))
            .collect();
        let chart = Chart {
            title: String::new(),
            series: vec![Series {
                label: String::new(),
                points: zigzag,
            }],
            ..Chart::default()
        };
        let rgb = render_rgb(&chart).unwrap();
        let (w, h) = (SIZE.0 as usize, SIZE.1 as usize);
        let white = |x: usize, y: usize| rgb[(y * w + x) * 3..][..3] == [255, 255, 255];
        for x in 0..w {
            for y in (0..12).chain(h - 12..h) {
                assert!(white(x, y), "ink at ({x}, {y}) in the margin");
            }
        }
        for y in 0..h {
            for x in w - 20..w {
                assert!(white(x, y), "ink at ({x}, {y}) in the margin");
            }
        }
    }

    #[test]
    fn writes_svg_with_legend() {
        let dir = scratch_dir();
        let path = dir.join("cumulative.svg");
        write_svg(&sample(), &path).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..svg.len().min(80)]);
        for text in ["wins", "losses", "Cumulative results", "games", "count"] {
            assert!(
                svg.contains(&format!(">{text}<")) || svg.contains(&format!(">\n{text}\n<")),
                "SVG lacks text {text:?}"
            );
        }
        assert!(svg.trim_end().ends_with("</svg>"));
        no_temporary_files(&dir);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn overwrites_existing_file() {
        let dir = scratch_dir();
        let path = dir.join("fig.svg");
        std::fs::write(&path, "old").unwrap();
        write_svg(&sample(), &path).unwrap();
        assert!(std::fs::read_to_string(&path).unwrap().contains("wins"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn missing_directory_is_an_error_naming_the_path() {
        let dir = scratch_dir();
        let path = dir.join("no-such-dir").join("fig.png");
        let err = write_png(&sample(), &path).unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains(&path.display().to_string()), "{msg}");
        let err = write_svg(&sample(), &path).unwrap_err();
        assert!(err.to_string().contains(&path.display().to_string()));
        let dyn_err: Box<dyn std::error::Error> = Box::new(err);
        assert!(!dyn_err.to_string().is_empty());
        assert!(!dir.join("no-such-dir").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn edge_cases_do_not_panic() {
        let dir = scratch_dir();
        let charts = [
            Chart::default(),
            Chart {
                title: "empty series".into(),
                series: vec![Series {
                    label: "nothing".into(),
                    points: vec![],
                }],
                ..Chart::default()
            },
            Chart {
                series: vec![Series {
                    label: "one".into(),
                    points: vec![(3.0, 7.0)],
                }],
                ..Chart::default()
            },
            Chart {
                series: vec![Series {
                    label: "zero".into(),
                    points: vec![(0.0, 0.0), (0.0, 0.0)],
                }],
                ..Chart::default()
            },
            Chart {
                series: vec![Series {
                    label: "non-finite".into(),
                    points: vec![
                        (f64::NAN, 1.0),
                        (0.0, 1.0),
                        (1.0, f64::INFINITY),
                        (2.0, f64::NEG_INFINITY),
                        (f64::INFINITY, 2.0),
                        (3.0, 2.0),
                        (4.0, f64::NAN),
                    ],
                }],
                ..Chart::default()
            },
            Chart {
                series: vec![Series {
                    label: "only NaN".into(),
                    points: vec![(f64::NAN, f64::NAN)],
                }],
                ..Chart::default()
            },
            Chart {
                series: vec![Series {
                    label: "huge".into(),
                    points: vec![(-f64::MAX, -f64::MAX), (1e300, 1e300), (-1e300, 5.0)],
                }],
                ..Chart::default()
            },
            Chart {
                series: vec![Series {
                    label: "tiny".into(),
                    points: vec![(1e-12, 1e-15), (2e-12, 3e-15)],
                }],
                ..Chart::default()
            },
            Chart {
                series: vec![Series {
                    label: "clipped".into(),
                    points: vec![(0.0, -5.0), (1.0, 5.0)],
                }],
                y_range: Some((1.0, 0.0)),
                ..Chart::default()
            },
            Chart {
                series: vec![Series {
                    label: "bad range".into(),
                    points: vec![(0.0, 1.0), (1.0, 2.0)],
                }],
                y_range: Some((f64::NAN, 1.0)),
                ..Chart::default()
            },
            Chart {
                title: "many series".into(),
                series: (0..14)
                    .map(|i| Series {
                        label: format!("run {i}"),
                        points: (0..10).map(|x| (x as f64, (x * i) as f64)).collect(),
                    })
                    .collect(),
                ..Chart::default()
            },
        ];
        for (i, chart) in charts.iter().enumerate() {
            let png = dir.join(format!("edge{i}.png"));
            let svg = dir.join(format!("edge{i}.svg"));
            write_png(chart, &png).unwrap_or_else(|e| panic!("chart {i}: {e}"));
            write_svg(chart, &svg).unwrap_or_else(|e| panic!("chart {i}: {e}"));
            assert_eq!(decode_png(&std::fs::read(&png).unwrap()).0, SIZE);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn palette_is_distinct() {
        for i in 0..PALETTE.len() {
            for j in 0..i {
                assert_ne!(colour(i), colour(j));
            }
        }
    }

    #[test]
    fn tick_format() {
        assert_eq!(fmt_tick(0.0), "0");
        assert_eq!(fmt_tick(-0.0), "0");
        assert_eq!(fmt_tick(0.1 + 0.2), "0.3");
        assert_eq!(fmt_tick(100.0), "100");
        assert_eq!(fmt_tick(-2.5), "-2.5");
        assert_eq!(fmt_tick(250_000.0), "250000");
        assert_eq!(fmt_tick(2.0e7), "2e7");
        assert_eq!(fmt_tick(1.25e-5), "1.25e-5");
    }

    #[test]
    fn clipping_keeps_slopes() {
        let rect = ((0.0, 2.0), (0.0, 1.0));
        // Up through the top edge, back down inside, then below the bottom edge.
        let runs = clip_polyline(&[(0.0, 0.0), (1.0, 2.0), (2.0, 0.0), (3.0, -1.0)], rect);
        assert_eq!(
            runs,
            vec![vec![(0.0, 0.0), (0.5, 1.0)], vec![(1.5, 1.0), (2.0, 0.0)]]
        );
        // Fully inside: one run, unchanged.
        let pts = vec![(0.0, 0.5), (1.0, 0.7), (2.0, 0.1)];
        assert_eq!(clip_polyline(&pts, rect), vec![pts]);
        // Fully outside: nothing.
        assert!(clip_polyline(&[(0.0, 5.0), (2.0, 6.0)], rect).is_empty());
        assert_eq!(
            clip_segment((1.0, -1.0), (1.0, 3.0), rect),
            Some(((1.0, 0.0), (1.0, 1.0)))
        );
    }

    #[test]
    fn decimation_keeps_the_envelope() {
        let pts: Vec<(f64, f64)> = (0..10_000)
            .map(|i| (f64::from(i), f64::from((i * 37) % 101)))
            .collect();
        let thin = decimate(pts.clone(), (0.0, 9_999.0), 100);
        assert!(thin.len() <= 400, "{}", thin.len());
        assert_eq!(thin.first(), pts.first());
        assert_eq!(thin.last(), pts.last());
        assert!(thin.windows(2).all(|w| w[0].0 <= w[1].0), "order kept");
        let max = |v: &[(f64, f64)]| v.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = |v: &[(f64, f64)]| v.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert_eq!((min(&thin), max(&thin)), (0.0, 100.0));
        // Short lines, and lines whose x goes back, are left alone.
        let short = pts[..300].to_vec();
        assert_eq!(decimate(short.clone(), (0.0, 299.0), 100), short);
        let mut back = pts.clone();
        back.swap(10, 20);
        assert_eq!(decimate(back.clone(), (0.0, 9_999.0), 100), back);
    }

    #[test]
    fn ranges() {
        let mut c = sample();
        let ((x0, x1), (y0, y1)) = axis_ranges(&c);
        assert_eq!((x0, x1), (0.0, 200.0));
        assert!(y0 < 0.0 && y1 > 124.0);
        c.y_range = Some((0.0, 1.0));
        assert_eq!(axis_ranges(&c).1, (0.0, 1.0));
        assert_eq!(axis_ranges(&Chart::default()), ((0.0, 1.0), (0.0, 1.0)));
    }
}
