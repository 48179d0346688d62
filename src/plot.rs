//! `--plot`: the trajectories of every entity over the field, as SVG or PNG (by extension).
//!
//! A plot explains itself: a title (file, simulated time, seed), axes in metres, a legend that
//! maps each colour to its entity, start and end markers, and labels that never overlap. Its
//! size is in pixels whatever the field's size in metres, so a 20 km field draws as fast as a
//! 9 m one. Text is drawn with a bundled font (DejaVu Sans, `assets/fonts/`), so a PNG has
//! text on a machine with no fonts installed and looks the same everywhere.

use std::collections::HashMap;
use std::path::Path;
use std::sync::OnceLock;

use ab_glyph::{point, Font, FontRef, PxScale, ScaleFont};
use easyrobots_core::text;

use plotters::element::{Drawable, PointCollection};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;
use plotters_backend::{BackendCoord, DrawingErrorKind};

/// What an entity is, for its colour and markers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A robot: drawn with a heading line at the end.
    Robot,
    /// A rolling ball.
    Ball,
    /// Any other tracked object.
    Object,
}

/// One entity's track.
#[derive(Debug, Clone)]
pub struct Track {
    /// The entity's id, for the legend and the label.
    pub id: String,
    /// What it is.
    pub kind: Kind,
    /// Body radius, metres.
    pub radius: f64,
    /// Positions over time, first to last; a NaN point breaks the track (a hand move).
    pub points: Vec<(f64, f64)>,
    /// Final heading, radians.
    pub heading: f64,
}

/// Everything a plot shows.
#[derive(Debug, Clone)]
pub struct Scene<'a> {
    /// The title line, e.g. "chase.xml — 20 s simulated, seed 7".
    pub title: String,
    /// Field length (X) and width (Y), metres, centred on the origin.
    pub field: (f64, f64),
    /// One track per entity.
    pub tracks: &'a [Track],
}

/// The file formats the plotter writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Scalable vector graphics (`.svg`).
    Svg,
    /// A bitmap (`.png`).
    Png,
}

impl Format {
    /// The format a path's extension names (case-insensitive), or why there is none: the
    /// message a usage error shows.
    pub fn of(path: &Path) -> Result<Format, String> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        match ext.to_ascii_lowercase().as_str() {
            "svg" => Ok(Format::Svg),
            "png" => Ok(Format::Png),
            "" => Err(format!(
                "cannot tell the plot's format: {} has no extension (use .svg or .png)",
                path.display()
            )),
            other => Err(format!(
                "cannot write a plot as .{other}: {} (use .svg or .png)",
                path.display()
            )),
        }
    }
}

/// Draws the scene into `path`, in the format its extension names.
pub fn draw(path: &Path, scene: &Scene) -> Result<(), String> {
    let bytes = match Format::of(path)? {
        Format::Svg => render_svg(scene)?.into_bytes(),
        Format::Png => render_png(scene)?,
    };
    std::fs::write(path, bytes).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// The scene as an SVG document.
pub fn render_svg(scene: &Scene) -> Result<String, String> {
    font()?;
    let layout = Layout::of(scene);
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, layout.canvas).into_drawing_area();
        paint(&root, scene, &layout, true).map_err(|e| format!("cannot draw the plot: {e}"))?;
    }
    Ok(out)
}

/// The scene as PNG bytes.
pub fn render_png(scene: &Scene) -> Result<Vec<u8>, String> {
    font()?;
    let layout = Layout::of(scene);
    let (w, h) = layout.canvas;
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, layout.canvas).into_drawing_area();
        paint(&root, scene, &layout, false).map_err(|e| format!("cannot draw the plot: {e}"))?;
    }
    let mut png_bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut png_bytes, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder
        .write_header()
        .and_then(|mut writer| writer.write_image_data(&rgb))
        .map_err(|e| format!("cannot encode the PNG: {e}"))?;
    Ok(png_bytes)
}

// Pixel sizes of the parts of a plot. The plotting area is at most MAX_PLOT, at least
// MIN_PLOT on each side; the rest is fixed, so the canvas never depends on metres.
const MAX_PLOT: (u32, u32) = (900, 640);
const MIN_PLOT: u32 = 280;
const TITLE_H: u32 = 44;
const LEGEND_W: u32 = 220;
const MARGIN: u32 = 12;
const X_LABELS_H: u32 = 44;
const Y_LABELS_W: u32 = 64;
const FONT: &str = "sans-serif";
const TITLE_EM: f32 = 16.0;
const AXIS_EM: f32 = 13.0;
const TICK_EM: f32 = 12.0;
const LABEL_EM: f32 = 12.0;
/// Above this many robots the plot draws their trails as a density map and their ends as dots:
/// hundreds of coloured lines and labels would be a tangle, and their colours would repeat.
pub const DENSE_ABOVE: usize = 200;
/// Side of a density cell, pixels.
const DENSITY_BIN_PX: f64 = 3.0;
/// Labels are tried for this many entities at most; with more, the legend names them.
const MAX_LABELS: usize = 40;
const LABEL_MAX_W: u32 = 160;

/// The canvas and the metres it shows, with one scale on both axes.
struct Layout {
    canvas: (u32, u32),
    x: (f64, f64),
    y: (f64, f64),
    /// Metres per pixel.
    m_per_px: f64,
}

impl Layout {
    fn of(scene: &Scene) -> Layout {
        let (fx, fy) = (finite_half(scene.field.0), finite_half(scene.field.1));
        let (mut x0, mut x1, mut y0, mut y1) = (-fx, fx, -fy, fy);
        for t in scene.tracks {
            let r = finite_half(2.0 * t.radius);
            for &(x, y) in t
                .points
                .iter()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
            {
                x0 = x0.min(x - r);
                x1 = x1.max(x + r);
                y0 = y0.min(y - r);
                y1 = y1.max(y + r);
            }
        }
        // A field of zero size (or no field at all) still gets a metre to show.
        let span = (x1 - x0).max(y1 - y0).max(1.0);
        let pad = span * 0.03;
        let (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
        let (dx, dy) = ((x1 - x0).max(1e-9), (y1 - y0).max(1e-9));
        let aspect = dx / dy;
        let (max_w, max_h) = (MAX_PLOT.0 as f64, MAX_PLOT.1 as f64);
        let (pw, ph) = if aspect >= max_w / max_h {
            (max_w, (max_w / aspect).clamp(MIN_PLOT as f64, max_h))
        } else {
            ((max_h * aspect).clamp(MIN_PLOT as f64, max_w), max_h)
        };
        let (pw, ph) = (pw.round(), ph.round());
        // One scale for both axes: widen the short direction about its centre.
        let m_per_px = (dx / pw).max(dy / ph);
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        let (hx, hy) = (m_per_px * pw / 2.0, m_per_px * ph / 2.0);
        Layout {
            canvas: (
                pw as u32 + Y_LABELS_W + 2 * MARGIN + LEGEND_W,
                ph as u32 + X_LABELS_H + 2 * MARGIN + TITLE_H,
            ),
            x: (cx - hx, cx + hx),
            y: (cy - hy, cy + hy),
            m_per_px,
        }
    }
}

/// Half of a size, or 0 when it is not a usable number.
fn finite_half(v: f64) -> f64 {
    if v.is_finite() && v > 0.0 {
        v / 2.0
    } else {
        0.0
    }
}

// Robots' colours: the tab10 palette without its orange (the ball's) and grey (other
// objects'), then twelve more of other hues or darkness, all clear of the pale field. With more
// robots than colours, the legend names only the first PALETTE.len() of them.
const PALETTE: [RGBColor; 20] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(0, 0, 117),
    RGBColor(128, 0, 0),
    RGBColor(0, 128, 128),
    RGBColor(240, 50, 230),
    RGBColor(255, 215, 0),
    RGBColor(0, 0, 0),
    RGBColor(130, 200, 20),
    RGBColor(96, 40, 160),
    RGBColor(110, 170, 255),
    RGBColor(255, 90, 120),
    RGBColor(90, 50, 20),
    RGBColor(0, 190, 130),
];
const BALL: RGBColor = RGBColor(255, 127, 14);
const OBJECT: RGBColor = RGBColor(90, 90, 90);
const FIELD: RGBColor = RGBColor(226, 240, 224);
const WALL: RGBColor = RGBColor(46, 110, 60);
const INK: RGBColor = RGBColor(30, 30, 30);

/// Each track's colour: robots take the palette in turn, balls are orange, objects grey.
fn colours(tracks: &[Track]) -> Vec<RGBColor> {
    let mut robots = 0;
    tracks
        .iter()
        .map(|t| match t.kind {
            Kind::Robot => {
                robots += 1;
                PALETTE[(robots - 1) % PALETTE.len()]
            }
            Kind::Ball => BALL,
            Kind::Object => OBJECT,
        })
        .collect()
}

/// The tracks the legend can name, by index: balls, objects and the first `PALETTE.len()`
/// robots.
fn listed(tracks: &[Track]) -> Vec<usize> {
    let mut robots = 0;
    (0..tracks.len())
        .filter(|&i| {
            if tracks[i].kind != Kind::Robot {
                return true;
            }
            robots += 1;
            robots <= PALETTE.len()
        })
        .collect()
}

static FONT_BYTES: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// The bundled font, parsed once.
fn font() -> Result<&'static FontRef<'static>, String> {
    static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(FONT_BYTES).ok())
        .as_ref()
        .ok_or_else(|| "the bundled font does not load".to_owned())
}

/// Text laid out with the bundled font: its box and, for bitmaps, its pixels' coverage.
struct Line {
    width: i32,
    height: i32,
    /// (x, y, coverage) relative to the box's top-left corner.
    pixels: Vec<(i32, i32, f32)>,
}

/// Lays out one line of text `em` pixels high. Done here rather than by plotters' own
/// `ab_glyph` text, which drops each glyph's side bearing and so spaces letters unevenly.
fn lay_out(text: &str, em: f32, with_pixels: bool) -> Line {
    let Ok(font) = font() else {
        return Line {
            width: 0,
            height: 0,
            pixels: Vec::new(),
        };
    };
    let scaled = font.as_scaled(PxScale::from(em));
    let ascent = scaled.ascent();
    let mut caret = 0.0f32;
    let mut prev = None;
    let mut pixels = Vec::new();
    for ch in text.chars() {
        let id = scaled.glyph_id(ch);
        if let Some(p) = prev {
            caret += scaled.kern(p, id);
        }
        if with_pixels {
            let glyph = id.with_scale_and_position(em, point(caret, ascent));
            if let Some(outline) = font.outline_glyph(glyph) {
                let b = outline.px_bounds();
                outline.draw(|x, y, c| {
                    pixels.push((b.min.x as i32 + x as i32, b.min.y as i32 + y as i32, c))
                });
            }
        }
        caret += scaled.h_advance(id);
        prev = Some(id);
    }
    Line {
        width: caret.ceil() as i32,
        height: (ascent - scaled.descent()).ceil() as i32,
        pixels,
    }
}

/// Width and height of a line of text, pixels.
fn measure(text: &str, em: f32) -> (i32, i32) {
    let l = lay_out(text, em, false);
    (l.width, l.height)
}

/// A line of text as a plotters element. SVG gets a `<text>` (the viewer draws it); a bitmap
/// gets the glyphs rasterised here.
struct Words {
    text: String,
    at: (i32, i32),
    anchor: (HPos, VPos),
    em: f32,
    colour: RGBColor,
    /// Reads bottom to top (the y axis' title).
    upright: bool,
    vector: bool,
}

impl<'a> PointCollection<'a, (i32, i32)> for &'a Words {
    type Point = &'a (i32, i32);
    type IntoIter = std::iter::Once<&'a (i32, i32)>;
    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.at)
    }
}

impl<DB: DrawingBackend> Drawable<DB> for Words {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        mut points: I,
        backend: &mut DB,
        _: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        let Some((x, y)) = points.next() else {
            return Ok(());
        };
        if self.vector {
            // plotters writes font-size = size / 1.24.
            let mut style = TextStyle::from((FONT, self.em as f64 * 1.24).into_font())
                .color(&self.colour)
                .pos(Pos::new(self.anchor.0, self.anchor.1));
            if self.upright {
                style = style.transform(FontTransform::Rotate270);
            }
            return backend.draw_text(&self.text, &style, (x, y));
        }
        let l = lay_out(&self.text, self.em, true);
        let (w, h) = if self.upright {
            (l.height, l.width)
        } else {
            (l.width, l.height)
        };
        let dx = match self.anchor.0 {
            HPos::Left => 0,
            HPos::Center => -w / 2,
            HPos::Right => -w,
        };
        let dy = match self.anchor.1 {
            VPos::Top => 0,
            VPos::Center => -h / 2,
            VPos::Bottom => -h,
        };
        for &(px, py, c) in &l.pixels {
            let (px, py) = if self.upright {
                (py, l.width - px)
            } else {
                (px, py)
            };
            let colour = self.colour.mix(c.clamp(0.0, 1.0) as f64).to_backend_color();
            backend.draw_pixel((x + dx + px, y + dy + py), colour)?;
        }
        Ok(())
    }
}

/// A track as a bitmap draws it: a line `2 × half_width` pixels wide with round ends and
/// joins, antialiased, rasterised here. plotters turns a wide path into one polygon, which a
/// track that wiggles by a pixel folds onto itself: the fill cancels out and a nearly straight
/// track breaks into dots.
struct Stroke {
    /// Continuous pixel coordinates: pixel (i, j) covers [i, i + 1) × [j, j + 1).
    points: Vec<(f64, f64)>,
    half_width: f64,
    colour: RGBColor,
    /// Nothing is drawn outside this box.
    clip: Rect,
}

impl<'a> PointCollection<'a, (i32, i32)> for &'a Stroke {
    type Point = &'a (i32, i32);
    type IntoIter = std::iter::Once<&'a (i32, i32)>;
    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&(0, 0))
    }
}

impl<DB: DrawingBackend> Drawable<DB> for Stroke {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        _: I,
        backend: &mut DB,
        _: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        for ((x, y), c) in stroke_coverage(&self.points, self.half_width, self.clip) {
            let colour = self.colour.mix(c.clamp(0.0, 1.0) as f64).to_backend_color();
            backend.draw_pixel((x, y), colour)?;
        }
        Ok(())
    }
}

/// How much of each pixel a polyline `2 × half_width` wide covers (0 to 1), inside `clip`.
/// A pixel takes the most any segment gives it, so joins are not painted twice.
fn stroke_coverage(points: &[(f64, f64)], half_width: f64, clip: Rect) -> HashMap<(i32, i32), f32> {
    let mut cover = HashMap::new();
    for pair in points.windows(2) {
        cover_segment(pair[0], pair[1], half_width, clip, &mut cover);
    }
    cover
}

/// Adds one segment to `cover`. Walks the segment's major axis and, at each step, only the few
/// pixels across it that its width can reach: the work is its length, not its bounding box.
fn cover_segment(
    a: (f64, f64),
    b: (f64, f64),
    half_width: f64,
    clip: Rect,
    cover: &mut HashMap<(i32, i32), f32>,
) {
    // (u, v): u along the major axis, v across it.
    let steep = (b.1 - a.1).abs() > (b.0 - a.0).abs();
    let uv = |p: (f64, f64)| if steep { (p.1, p.0) } else { p };
    let (mut lo, mut hi) = (uv(a), uv(b));
    if lo.0 > hi.0 {
        std::mem::swap(&mut lo, &mut hi);
    }
    let (u_clip, v_clip) = if steep {
        ((clip.y0, clip.y1), (clip.x0, clip.x1))
    } else {
        ((clip.x0, clip.x1), (clip.y0, clip.y1))
    };
    let slope = if hi.0 > lo.0 {
        (hi.1 - lo.1) / (hi.0 - lo.0)
    } else {
        0.0
    };
    // A pixel whose centre is within `reach` of the segment's axis is partly covered.
    let reach = half_width + 0.5;
    let span = |lo: f64, hi: f64, (c0, c1): (i32, i32)| {
        let first = ((lo - reach).floor().max(c0 as f64)) as i32;
        let last = ((hi + reach).ceil().min(c1 as f64 - 1.0)) as i32;
        first..=last
    };
    for u in span(lo.0, hi.0, u_clip) {
        let cu = u as f64 + 0.5;
        // The segment's v over the stretch of u this column can reach.
        let (s0, s1) = (
            (cu - reach).clamp(lo.0, hi.0),
            (cu + reach).clamp(lo.0, hi.0),
        );
        let (va, vb) = (lo.1 + slope * (s0 - lo.0), lo.1 + slope * (s1 - lo.0));
        for v in span(va.min(vb), va.max(vb), v_clip) {
            let d = distance_to_segment((cu, v as f64 + 0.5), lo, hi);
            let c = (reach - d).min(1.0) as f32;
            if c > 0.0 {
                let pixel = if steep { (v, u) } else { (u, v) };
                let e = cover.entry(pixel).or_insert(0.0);
                *e = e.max(c);
            }
        }
    }
}

/// Distance from `p` to the segment from `a` to `b`.
fn distance_to_segment(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p.0 - a.0 - t * dx).hypot(p.1 - a.1 - t * dy)
}

type DrawResult<E> = Result<(), DrawingAreaErrorKind<E>>;

/// Ticks for an axis from `lo` to `hi`: multiples of 1, 2 or 5 × 10ⁿ, at most `max` of them,
/// with their labels (as many decimals as the step needs, so never `0.30000000000000004`).
fn ticks(lo: f64, hi: f64, max: usize) -> Vec<(f64, String)> {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) || max == 0 {
        return Vec::new();
    }
    let raw = span / max as f64;
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * magnitude);
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last)
        .take(max + 1)
        .map(|k| {
            let v = k as f64 * step;
            (v, text::fixed(v, decimals))
        })
        .collect()
}

fn paint<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    scene: &Scene,
    layout: &Layout,
    vector: bool,
) -> DrawResult<DB::ErrorType> {
    let words = |text: String, at: (i32, i32), anchor: (HPos, VPos), em: f32| Words {
        text,
        at,
        anchor,
        em,
        colour: INK,
        upright: false,
        vector,
    };
    root.fill(&WHITE)?;
    let (_, rest) = root.split_vertically(TITLE_H);
    let (chart_area, _) = rest.split_horizontally(layout.canvas.0 - LEGEND_W);

    let title = fit(
        &scene.title,
        (layout.canvas.0 - 2 * MARGIN) as i32,
        TITLE_EM,
    );
    root.draw(&words(
        title,
        (MARGIN as i32, (TITLE_H / 2) as i32),
        (HPos::Left, VPos::Center),
        TITLE_EM,
    ))?;

    let chart = ChartBuilder::on(&chart_area)
        .margin(MARGIN)
        .x_label_area_size(X_LABELS_H)
        .y_label_area_size(Y_LABELS_W)
        .build_cartesian_2d(layout.x.0..layout.x.1, layout.y.0..layout.y.1)?;
    let plot = chart.plotting_area();
    let (px, py) = plot.get_pixel_range();
    let (fx, fy) = (finite_half(scene.field.0), finite_half(scene.field.1));
    plot.draw(&Rectangle::new([(-fx, -fy), (fx, fy)], FIELD.filled()))?;

    // Grid, ticks and their labels in metres.
    let grid = RGBColor(200, 205, 200);
    let x_ticks = ticks(
        layout.x.0,
        layout.x.1,
        ((px.end - px.start) / 90).max(2) as usize,
    );
    let y_ticks = ticks(
        layout.y.0,
        layout.y.1,
        ((py.end - py.start) / 70).max(2) as usize,
    );
    for (v, label) in &x_ticks {
        let (x, _) = chart.backend_coord(&(*v, layout.y.0));
        root.draw(&PathElement::new(vec![(x, py.start), (x, py.end)], grid))?;
        root.draw(&PathElement::new(vec![(x, py.end), (x, py.end + 5)], INK))?;
        root.draw(&words(
            label.clone(),
            (x, py.end + 8),
            (HPos::Center, VPos::Top),
            TICK_EM,
        ))?;
    }
    for (v, label) in &y_ticks {
        let (_, y) = chart.backend_coord(&(layout.x.0, *v));
        root.draw(&PathElement::new(vec![(px.start, y), (px.end, y)], grid))?;
        root.draw(&PathElement::new(
            vec![(px.start - 5, y), (px.start, y)],
            INK,
        ))?;
        root.draw(&words(
            label.clone(),
            (px.start - 8, y),
            (HPos::Right, VPos::Center),
            TICK_EM,
        ))?;
    }
    root.draw(&PathElement::new(
        vec![(px.start, py.start), (px.start, py.end), (px.end, py.end)],
        INK,
    ))?;
    root.draw(&words(
        "x (m)".to_owned(),
        ((px.start + px.end) / 2, py.end + X_LABELS_H as i32 - 4),
        (HPos::Center, VPos::Bottom),
        AXIS_EM,
    ))?;
    root.draw(&Words {
        upright: true,
        ..words(
            "y (m)".to_owned(),
            (MARGIN as i32 + 8, (py.start + py.end) / 2),
            (HPos::Center, VPos::Center),
            AXIS_EM,
        )
    })?;

    plot.draw(&PathElement::new(
        vec![(-fx, -fy), (fx, -fy), (fx, fy), (-fx, fy), (-fx, -fy)],
        WALL.stroke_width(2),
    ))?;
    plot.draw(&PathElement::new(
        vec![(0.0, -fy), (0.0, fy)],
        WALL.mix(0.5).stroke_width(1),
    ))?;

    // The plot's pixels, and metres to (continuous) pixels as plotters maps them: x from
    // px.start to px.end - 1, y upwards from py.end - 1 to py.start.
    let bounds = Rect {
        x0: px.start,
        y0: py.start,
        x1: px.end,
        y1: py.end,
    };
    let to_px = |(x, y): (f64, f64)| {
        let fx = (x - layout.x.0) / (layout.x.1 - layout.x.0);
        let fy = (y - layout.y.0) / (layout.y.1 - layout.y.0);
        (
            px.start as f64 + fx * (px.end - 1 - px.start) as f64,
            (py.end - 1) as f64 - fy * (py.end - 1 - py.start) as f64,
        )
    };
    let colours = colours(scene.tracks);
    let body_px = |t: &Track| {
        let r = t.radius / layout.m_per_px;
        if r.is_finite() {
            r.clamp(4.0, 40.0) as i32
        } else {
            4
        }
    };
    let dense = dense(scene.tracks);
    if dense {
        draw_density(root, scene.tracks, bounds, &to_px)?;
    }
    let mut ends: Vec<Option<(i32, i32, i32)>> = Vec::with_capacity(scene.tracks.len());
    for (t, &colour) in scene.tracks.iter().zip(&colours) {
        if dense && t.kind == Kind::Robot {
            ends.push(None);
            continue;
        }
        // A non-finite point breaks the track (a body moved by hand): no stroke across it.
        let pieces: Vec<Vec<(f64, f64)>> = t
            .points
            .split(|p| p.0.is_nan())
            .map(|piece| thin(piece, layout.m_per_px))
            .filter(|piece| !piece.is_empty())
            .collect();
        let (Some(&first), Some(&last)) = (
            pieces.first().and_then(|p| p.first()),
            pieces.last().and_then(|p| p.last()),
        ) else {
            ends.push(None);
            continue;
        };
        let r = body_px(t);
        for points in &pieces {
            if vector {
                plot.draw(&PathElement::new(points.clone(), colour.stroke_width(2)))?;
            } else {
                root.draw(&Stroke {
                    points: points.iter().map(|&p| to_px(p)).collect(),
                    half_width: 1.0,
                    colour,
                    clip: bounds,
                })?;
            }
        }
        plot.draw(&Circle::new(first, r, colour.stroke_width(2)))?;
        plot.draw(&Circle::new(last, r, colour.filled()))?;
        let end = chart.backend_coord(&last);
        // A robot's heading line reaches past its disc: labels keep clear of it too.
        let mut reach = r;
        if t.kind == Kind::Robot && t.heading.is_finite() {
            let tip_px = 1.6 * r as f64;
            reach = tip_px.ceil() as i32;
            let tip = (
                end.0 + (tip_px * t.heading.cos()).round() as i32,
                end.1 - (tip_px * t.heading.sin()).round() as i32,
            );
            root.draw(&PathElement::new(vec![end, tip], INK.stroke_width(2)))?;
        }
        ends.push(Some((end.0, end.1, reach)));
    }

    // Labels at the end markers, where they fit.
    let mut items = Vec::new();
    let mut names = Vec::new();
    for (t, end) in scene.tracks.iter().zip(&ends).take(MAX_LABELS) {
        let Some((x, y, r)) = *end else { continue };
        let name = fit(&t.id, LABEL_MAX_W as i32, LABEL_EM);
        let (w, h) = measure(&name, LABEL_EM);
        items.push(LabelItem {
            anchor: (x, y),
            reach: r + 2,
            size: (w + 6, h + 2),
        });
        names.push(name);
    }
    let markers: Vec<Rect> = ends
        .iter()
        .flatten()
        .map(|&(x, y, r)| Rect::around((x, y), r))
        .collect();
    if dense {
        // Every robot's end as a dot, over the density and under the labels of the others.
        for t in scene.tracks.iter().filter(|t| t.kind == Kind::Robot) {
            if let Some(&end) = t
                .points
                .iter()
                .rev()
                .find(|p| p.0.is_finite() && p.1.is_finite())
            {
                // The body's own size, so that a packed crowd looks packed.
                let r = (t.radius / layout.m_per_px).clamp(1.0, 4.0);
                let r = if r.is_finite() { r.round() as i32 } else { 1 };
                plot.draw(&Circle::new(end, r, INK.filled()))?;
            }
        }
    }
    let placed = place_labels(&items, &markers, bounds);
    for ((item, name), place) in items.iter().zip(&names).zip(&placed) {
        let Some(b) = place else { continue };
        if b.distance_to(item.anchor) > item.reach + 2 {
            root.draw(&PathElement::new(
                vec![item.anchor, b.nearest(item.anchor)],
                INK.mix(0.6).stroke_width(1),
            ))?;
        }
        root.draw(&Rectangle::new(
            [(b.x0, b.y0), (b.x1, b.y1)],
            WHITE.mix(0.8).filled(),
        ))?;
        root.draw(&words(
            name.clone(),
            ((b.x0 + b.x1) / 2, (b.y0 + b.y1) / 2),
            (HPos::Center, VPos::Center),
            LABEL_EM,
        ))?;
    }

    legend(root, layout, scene, &colours, &words)?;
    root.present()
}

/// The legend, right of the plot: one row per entity (colour, marker, id), then what the
/// markers mean.
fn legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    layout: &Layout,
    scene: &Scene,
    colours: &[RGBColor],
    words: &dyn Fn(String, (i32, i32), (HPos, VPos), f32) -> Words,
) -> DrawResult<DB::ErrorType> {
    let row = 20;
    let x = (layout.canvas.0 - LEGEND_W) as i32 + 10;
    let text_x = x + 34;
    let text_w = LEGEND_W as i32 - 34 - 18;
    let key_rows = 5;
    let mut y = (TITLE_H + MARGIN) as i32 + row / 2;
    let left = (HPos::Left, VPos::Center);
    let rows = ((layout.canvas.1 as i32 - y) / row - key_rows - 1).max(1) as usize;
    // Every ball and object (their colour is their kind's), and the robots that have a colour
    // of their own: a robot past the palette shares its colour, so naming it would mislead.
    let dense = dense(scene.tracks);
    let robots = scene
        .tracks
        .iter()
        .filter(|t| t.kind == Kind::Robot)
        .count();
    let mut listed = listed(scene.tracks);
    if dense {
        listed.retain(|&i| scene.tracks[i].kind != Kind::Robot);
    }
    // In a density plot the robots have rows of their own below, not one each.
    let n = scene.tracks.len() - if dense { robots } else { 0 };
    // One row is kept for "… and K more" when anything is left out.
    let shown = if listed.len() < n || listed.len() > rows {
        listed.len().min(rows - 1)
    } else {
        listed.len()
    };
    for &i in &listed[..shown] {
        let (t, c) = (&scene.tracks[i], colours[i]);
        root.draw(&PathElement::new(
            vec![(x, y), (x + 24, y)],
            c.stroke_width(2),
        ))?;
        root.draw(&Circle::new((x + 24, y), 4, c.filled()))?;
        root.draw(&words(
            fit(&t.id, text_w, LABEL_EM),
            (text_x, y),
            left,
            LABEL_EM,
        ))?;
        y += row;
    }
    if shown < n {
        let repeat = n > listed.len();
        let more = format!(
            "… and {} more{}",
            n - shown,
            if repeat { " (colours repeat)" } else { "" }
        );
        root.draw(&words(more, (text_x, y), left, LABEL_EM))?;
        y += row;
    }
    y += row / 2;
    let key = |y: i32, what: &str| root.draw(&words(what.to_owned(), (text_x, y), left, LABEL_EM));
    if dense {
        for k in 0..5 {
            let c = density_colour(k as f64 / 4.0);
            root.draw(&Rectangle::new(
                [(x + 5 * k, y - 6), (x + 5 * k + 5, y + 6)],
                c.filled(),
            ))?;
        }
        key(y, &format!("trails of {}", text::plural(robots, "robot")))?;
        y += row;
        key(y, "darker: more robots passed")?;
        y += row;
        root.draw(&Circle::new((x + 12, y), 2, INK.filled()))?;
        key(y, "a robot's end")?;
        y += row;
    }
    // Start, end and heading markers belong to tracks drawn as lines.
    if !dense || scene.tracks.iter().any(|t| t.kind != Kind::Robot) {
        root.draw(&Circle::new((x + 12, y), 6, INK.stroke_width(2)))?;
        key(y, "start")?;
        y += row;
        root.draw(&Circle::new((x + 12, y), 6, INK.filled()))?;
        key(y, "end")?;
        y += row;
        root.draw(&PathElement::new(
            vec![(x + 4, y), (x + 22, y)],
            INK.stroke_width(2),
        ))?;
        key(y, "robot heading at the end")?;
        y += row;
    }
    root.draw(&PathElement::new(
        vec![(x + 4, y), (x + 22, y)],
        WALL.stroke_width(2),
    ))?;
    let (l, wd) = scene.field;
    key(
        y,
        &format!(
            "walls, {} × {} m",
            text::significant(l, 4),
            text::significant(wd, 4)
        ),
    )?;
    Ok(())
}

/// `text`, shortened with an ellipsis in the middle to fit `max_px` at `em`: ids often differ
/// only at the end (`robot-12`, `robot-13`), so the end is kept too.
fn fit(text: &str, max_px: i32, em: f32) -> String {
    if measure(text, em).0 <= max_px {
        return text.to_owned();
    }
    // Binary search on the number of characters kept: ids may be megabytes long.
    let (mut lo, mut hi) = (1usize, text.chars().count() - 1);
    while lo < hi {
        let mid = (lo + hi).div_ceil(2);
        if measure(&easyrobots_core::text::shorten(text, mid), em).0 <= max_px {
            lo = mid;
        } else {
            hi = mid - 1;
        }
    }
    easyrobots_core::text::shorten(text, lo).into_owned()
}

/// Whether the plot shows its robots as a density map.
fn dense(tracks: &[Track]) -> bool {
    tracks.iter().filter(|t| t.kind == Kind::Robot).count() > DENSE_ABOVE
}

/// From the palest (`f` = 0) to the darkest (`f` = 1) blue of the density map.
fn density_colour(f: f64) -> RGBColor {
    let f = f.clamp(0.0, 1.0);
    let mix = |lo: f64, hi: f64| (lo + (hi - lo) * f).round() as u8;
    RGBColor(mix(190.0, 8.0), mix(215.0, 48.0), mix(240.0, 107.0))
}

/// For every cell of [`DENSITY_BIN_PX`] pixels, how many robots' trails pass through it (each
/// robot counts once per cell), drawn on a log scale: a crowd's common paths stand out, and
/// one robot's detour still shows.
fn draw_density<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    tracks: &[Track],
    bounds: Rect,
    to_px: &dyn Fn((f64, f64)) -> (f64, f64),
) -> DrawResult<DB::ErrorType> {
    let cols = ((bounds.x1 - bounds.x0) as f64 / DENSITY_BIN_PX)
        .ceil()
        .max(1.0) as usize;
    let rows = ((bounds.y1 - bounds.y0) as f64 / DENSITY_BIN_PX)
        .ceil()
        .max(1.0) as usize;
    let mut count = vec![0u32; cols * rows];
    // The robot that last marked a cell, so that a robot passing twice counts once.
    let mut marked = vec![usize::MAX; cols * rows];
    let cell = |(x, y): (f64, f64)| -> Option<usize> {
        let c = (x - bounds.x0 as f64) / DENSITY_BIN_PX;
        let r = (y - bounds.y0 as f64) / DENSITY_BIN_PX;
        (c >= 0.0 && r >= 0.0 && (c as usize) < cols && (r as usize) < rows)
            .then(|| r as usize * cols + c as usize)
    };
    for (k, t) in tracks
        .iter()
        .enumerate()
        .filter(|(_, t)| t.kind == Kind::Robot)
    {
        // A non-finite point breaks the track (a body moved by hand): no cells across it.
        for piece in t.points.split(|p| !(p.0.is_finite() && p.1.is_finite())) {
            let pts: Vec<(f64, f64)> = piece.iter().map(|&p| to_px(p)).collect();
            let mut mark = |p: (f64, f64)| {
                if let Some(i) = cell(p) {
                    if marked[i] != k {
                        marked[i] = k;
                        count[i] += 1;
                    }
                }
            };
            if let Some(&p) = pts.first() {
                mark(p);
            }
            for w in pts.windows(2) {
                let (a, b) = (w[0], w[1]);
                let len = (b.0 - a.0).hypot(b.1 - a.1);
                // Half a cell per sample: no cell along the segment is skipped. A segment off
                // the canvas (a body flung far away) is capped so the loop stays bounded.
                let n =
                    ((len / (DENSITY_BIN_PX / 2.0)).ceil() as usize).clamp(1, 4 * (cols + rows));
                for j in 1..=n {
                    let f = j as f64 / n as f64;
                    mark((a.0 + (b.0 - a.0) * f, a.1 + (b.1 - a.1) * f));
                }
            }
        }
    }
    let top = count.iter().copied().max().unwrap_or(0);
    if top == 0 {
        return Ok(());
    }
    let scale = (top as f64).ln_1p();
    // Sixteen shades, and a run of equal shades along a row is one rectangle: an SVG of a
    // crowd stays a few hundred kilobytes.
    let shade = |c: u32| (c > 0).then(|| ((c as f64).ln_1p() / scale * 15.0).round() as u8);
    let edge = |i: usize, lo: i32, hi: i32| (lo + (i as f64 * DENSITY_BIN_PX) as i32).min(hi);
    for r in 0..rows {
        let row = &count[r * cols..(r + 1) * cols];
        let mut col = 0;
        while col < cols {
            let Some(level) = shade(row[col]) else {
                col += 1;
                continue;
            };
            let start = col;
            while col < cols && shade(row[col]) == Some(level) {
                col += 1;
            }
            let (x0, x1) = (
                edge(start, bounds.x0, bounds.x1),
                edge(col, bounds.x0, bounds.x1),
            );
            let (y0, y1) = (
                edge(r, bounds.y0, bounds.y1),
                edge(r + 1, bounds.y0, bounds.y1),
            );
            let colour = density_colour(level as f64 / 15.0);
            root.draw(&Rectangle::new([(x0, y0), (x1, y1)], colour.filled()))?;
        }
    }
    Ok(())
}

/// Points closer than a pixel to the last kept one are dropped; non-finite ones always.
fn thin(points: &[(f64, f64)], m_per_px: f64) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let finite: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    for (i, &p) in finite.iter().enumerate() {
        let keep = match out.last() {
            None => true,
            Some(&q) => i + 1 == finite.len() || (p.0 - q.0).hypot(p.1 - q.1) >= m_per_px,
        };
        if keep {
            out.push(p);
        }
    }
    out
}

/// A box in pixels, `x0 < x1`, `y0 < y1`, edges exclusive.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    /// Left edge.
    pub x0: i32,
    /// Top edge.
    pub y0: i32,
    /// Right edge.
    pub x1: i32,
    /// Bottom edge.
    pub y1: i32,
}

impl Rect {
    fn around((x, y): (i32, i32), r: i32) -> Rect {
        Rect {
            x0: x - r,
            y0: y - r,
            x1: x + r,
            y1: y + r,
        }
    }

    /// True when the two boxes share any area.
    pub fn intersects(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }

    fn contains(&self, o: &Rect) -> bool {
        self.x0 <= o.x0 && o.x1 <= self.x1 && self.y0 <= o.y0 && o.y1 <= self.y1
    }

    fn nearest(&self, p: (i32, i32)) -> (i32, i32) {
        (p.0.clamp(self.x0, self.x1), p.1.clamp(self.y0, self.y1))
    }

    fn distance_to(&self, p: (i32, i32)) -> i32 {
        let q = self.nearest(p);
        (((q.0 - p.0).pow(2) + (q.1 - p.1).pow(2)) as f64).sqrt() as i32
    }
}

/// A label to place: the point it belongs to, how far from it the label must stay (the
/// marker's radius), and its size.
#[derive(Debug, Clone, Copy)]
pub struct LabelItem {
    /// The marker's centre, pixels.
    pub anchor: (i32, i32),
    /// Clearance from the anchor, pixels.
    pub reach: i32,
    /// Width and height, pixels.
    pub size: (i32, i32),
}

/// Places labels, in order, so that no two overlap, none covers a marker and all lie inside
/// `bounds`. Each label tries eight spots around its marker, then the same at two and three
/// times the distance (drawn with a leader line); a label with no free spot is left out (the
/// legend still names it).
pub fn place_labels(items: &[LabelItem], markers: &[Rect], bounds: Rect) -> Vec<Option<Rect>> {
    let mut placed: Vec<Rect> = Vec::new();
    items
        .iter()
        .map(|item| {
            let spot = candidates(item).find(|b| {
                bounds.contains(b)
                    && !placed.iter().any(|p| p.intersects(b))
                    && !markers.iter().any(|m| m.intersects(b))
            });
            if let Some(b) = spot {
                placed.push(b);
            }
            spot
        })
        .collect()
}

fn candidates(item: &LabelItem) -> impl Iterator<Item = Rect> + '_ {
    let (w, h) = (item.size.0.max(1), item.size.1.max(1));
    let (ax, ay) = item.anchor;
    (1..=3).flat_map(move |ring| {
        let d = item.reach.max(1) * ring + 2 * (ring - 1) * h;
        // Right, above-right, above, above-left, left, below-left, below, below-right.
        [
            (ax + d, ay - h / 2),
            (ax + d, ay - d - h),
            (ax - w / 2, ay - d - h),
            (ax - d - w, ay - d - h),
            (ax - d - w, ay - h / 2),
            (ax - d - w, ay + d),
            (ax - w / 2, ay + d),
            (ax + d, ay + d),
        ]
        .into_iter()
        .map(move |(x, y)| Rect {
            x0: x,
            y0: y,
            x1: x + w,
            y1: y + h,
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const BOUNDS: Rect = Rect {
        x0: 0,
        y0: 0,
        x1: 900,
        y1: 600,
    };

    fn item(x: i32, y: i32) -> LabelItem {
        LabelItem {
            anchor: (x, y),
            reach: 6,
            size: (60, 16),
        }
    }

    fn markers(items: &[LabelItem]) -> Vec<Rect> {
        items
            .iter()
            .map(|i| Rect::around(i.anchor, i.reach))
            .collect()
    }

    fn assert_disjoint(placed: &[Option<Rect>], markers: &[Rect]) {
        let boxes: Vec<&Rect> = placed.iter().flatten().collect();
        for (i, a) in boxes.iter().enumerate() {
            assert!(BOUNDS.contains(a), "{a:?} leaves the plot");
            for b in &boxes[i + 1..] {
                assert!(!a.intersects(b), "{a:?} overlaps {b:?}");
            }
            for m in markers {
                assert!(!a.intersects(m), "{a:?} covers the marker {m:?}");
            }
        }
    }

    #[test]
    fn labels_of_robots_on_top_of_each_other_never_overlap() {
        // Ten robots within a few pixels of one spot: the worst case of a robot pile-up.
        let items: Vec<LabelItem> = (0..10).map(|i| item(400 + i % 3, 300 + i / 3)).collect();
        let placed = place_labels(&items, &markers(&items), BOUNDS);
        assert_disjoint(&placed, &markers(&items));
        // 8 spots in each of 3 rings around the pile: every one of the ten finds room.
        assert_eq!(placed.iter().flatten().count(), 10, "{placed:?}");
    }

    #[test]
    fn labels_in_a_crowded_grid_never_overlap_and_the_overflow_is_left_out() {
        // 400 robots 20 px apart: far too many labels 60 px wide for the space.
        let items: Vec<LabelItem> = (0..400)
            .map(|i| item(100 + 20 * (i % 20), 100 + 20 * (i / 20)))
            .collect();
        let placed = place_labels(&items, &markers(&items), BOUNDS);
        assert_disjoint(&placed, &markers(&items));
        let n = placed.iter().flatten().count();
        assert!(n > 0 && n < 400, "{n} placed");
    }

    #[test]
    fn labels_stay_inside_the_plot_at_its_corners() {
        let items = [item(1, 1), item(899, 1), item(1, 599), item(899, 599)];
        let placed = place_labels(&items, &[], BOUNDS);
        assert_disjoint(&placed, &[]);
        assert!(placed.iter().all(Option::is_some), "{placed:?}");
    }

    #[test]
    fn a_lone_label_sits_right_of_its_marker() {
        let placed = place_labels(&[item(100, 100)], &[], BOUNDS);
        assert_eq!(
            placed,
            [Some(Rect {
                x0: 106,
                y0: 92,
                x1: 166,
                y1: 108
            })]
        );
    }

    fn labels(t: Vec<(f64, String)>) -> Vec<String> {
        t.into_iter().map(|(_, l)| l).collect()
    }

    #[test]
    fn ticks_are_round_numbers_of_metres() {
        assert_eq!(
            labels(ticks(-4.77, 4.77, 10)),
            ["-4", "-3", "-2", "-1", "0", "1", "2", "3", "4"]
        );
        // Steps of 0.1 are printed with one decimal: never 0.30000000000000004.
        assert_eq!(
            labels(ticks(0.05, 0.75, 7)),
            ["0.1", "0.2", "0.3", "0.4", "0.5", "0.6", "0.7"]
        );
        assert_eq!(
            labels(ticks(-10_000.0, 10_000.0, 10)),
            [
                "-10000", "-8000", "-6000", "-4000", "-2000", "0", "2000", "4000", "6000", "8000",
                "10000"
            ]
        );
        assert!(ticks(0.0, 0.0, 5).is_empty());
        assert!(ticks(f64::NAN, 1.0, 5).is_empty());
        assert!(ticks(-f64::MAX, f64::MAX, 5).is_empty());
    }

    #[test]
    fn long_text_is_shortened_to_fit() {
        let long = format!("{}-end", "r".repeat(100_000));
        let short = fit(&long, 160, LABEL_EM);
        assert!(short.contains('…') && short.ends_with("-end"), "{short}");
        assert!(short.starts_with("rrrr"), "{short}");
        assert!(measure(&short, LABEL_EM).0 <= 160);
        assert_eq!(fit("ball", 160, LABEL_EM), "ball");
    }

    #[test]
    fn only_svg_and_png_are_formats() {
        assert_eq!(Format::of(Path::new("a/b.svg")), Ok(Format::Svg));
        assert_eq!(Format::of(Path::new("b.PNG")), Ok(Format::Png));
        let pdf = Format::of(Path::new("b.pdf")).unwrap_err();
        assert!(
            pdf.contains(".pdf") && pdf.contains(".svg or .png"),
            "{pdf}"
        );
        let none = Format::of(Path::new("plot")).unwrap_err();
        assert!(none.contains("no extension"), "{none}");
    }

    fn scene_tracks() -> Vec<Track> {
        vec![
            Track {
                id: "striker".into(),
                kind: Kind::Robot,
                radius: 0.09,
                points: vec![(-2.0, -1.0), (0.0, 0.0), (1.0, 0.5)],
                heading: 0.5,
            },
            Track {
                id: "ball".into(),
                kind: Kind::Ball,
                radius: 0.0215,
                points: vec![(1.2, 0.6)],
                heading: 0.0,
            },
        ]
    }

    /// 100 px per metre was the old scale: a 20 km field made a 2-million-pixel-wide bitmap.
    #[test]
    fn the_canvas_is_bounded_whatever_the_field_size() {
        let tracks = scene_tracks();
        for field in [
            (9.0, 6.0),
            (20_000.0, 6.0),
            (6.0, 20_000.0),
            (1e-6, 1e-6),
            (0.0, 0.0),
        ] {
            let scene = Scene {
                title: "t".into(),
                field,
                tracks: &tracks,
            };
            let l = Layout::of(&scene);
            let max_w = MAX_PLOT.0 + Y_LABELS_W + 2 * MARGIN + LEGEND_W;
            let max_h = MAX_PLOT.1 + X_LABELS_H + 2 * MARGIN + TITLE_H;
            assert!(
                l.canvas.0 <= max_w && l.canvas.1 <= max_h,
                "{field:?}: {:?}",
                l.canvas
            );
            // Equal scale on both axes: the metres shown per plot pixel agree.
            let pw = (l.canvas.0 - Y_LABELS_W - 2 * MARGIN - LEGEND_W) as f64;
            let ph = (l.canvas.1 - X_LABELS_H - 2 * MARGIN - TITLE_H) as f64;
            let (sx, sy) = ((l.x.1 - l.x.0) / pw, (l.y.1 - l.y.0) / ph);
            assert!((sx - sy).abs() <= 1e-9 * sx, "{field:?}: {sx} vs {sy}");
            // The field and every point are inside the range shown.
            assert!(
                l.x.0 <= -field.0 / 2.0 && l.x.1 >= field.0 / 2.0,
                "{field:?}"
            );
            assert!(l.x.0 <= -2.0 && l.x.1 >= 1.2, "{field:?}: {:?}", l.x);
            assert!(l.y.0 <= -1.0 && l.y.1 >= 0.6, "{field:?}: {:?}", l.y);
        }
    }

    /// The RGB pixels of a PNG, by row.
    fn decode(png: Vec<u8>) -> (usize, usize, Vec<u8>) {
        let mut reader = png::Decoder::new(std::io::Cursor::new(png))
            .read_info()
            .expect("a PNG that decodes");
        let mut rgb = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut rgb).expect("one frame");
        (info.width as usize, info.height as usize, rgb)
    }

    /// A robot's track through `corners`, sampled every 5 mm as `Tracks` records it.
    fn through(corners: &[(f64, f64)]) -> Track {
        let mut points = vec![corners[0]];
        for w in corners.windows(2) {
            let (a, b) = (w[0], w[1]);
            let n = ((b.0 - a.0).hypot(b.1 - a.1) / 0.005).ceil() as usize;
            points.extend((1..=n).map(|i| {
                let t = i as f64 / n as f64;
                (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
            }));
        }
        Track {
            id: "r".into(),
            kind: Kind::Robot,
            radius: 0.09,
            points,
            heading: 0.0,
        }
    }

    /// Which lines of a PNG (columns, or rows when `rows`) have a pixel of `colour` among the
    /// pixels `(x, y)` with `x < x_end` and `y < y_end`, from the first such line to the last.
    fn lines_with(png: Vec<u8>, colour: RGBColor, rows: bool, end: (f64, f64)) -> Vec<bool> {
        let (w, h, rgb) = decode(png);
        let (x_end, y_end) = ((w as f64 * end.0) as usize, (h as f64 * end.1) as usize);
        let ours = |x: usize, y: usize| {
            rgb[3 * (y * w + x)..3 * (y * w + x) + 3] == [colour.0, colour.1, colour.2]
        };
        let hit: Vec<bool> = if rows {
            (0..y_end).map(|y| (0..x_end).any(|x| ours(x, y))).collect()
        } else {
            (0..x_end).map(|x| (0..y_end).any(|y| ours(x, y))).collect()
        };
        let first = hit.iter().position(|&b| b).expect("the track is drawn");
        let last = hit.iter().rposition(|&b| b).unwrap();
        hit[first..=last].to_vec()
    }

    fn png_of(track: Track) -> Vec<u8> {
        let tracks = [track];
        let scene = Scene {
            title: String::new(),
            field: (9.0, 6.0),
            tracks: &tracks,
        };
        render_png(&scene).expect("a PNG")
    }

    /// plotters drew a 2-pixel path as one polygon and filled it even-odd: where a closed
    /// patrol passed again, the passes cancelled out, so the defenders' edge along y = 1.5 in
    /// team.png was a few dots; and a steep line came out broken. Every pixel column along a
    /// flat edge (row along a steep one) must have a pixel of the track's own colour.
    #[test]
    fn png_tracks_are_unbroken_where_they_pass_twice_and_at_every_angle() {
        let colour = PALETTE[0];
        let legend = |w: f64| 1.0 - LEGEND_W as f64 / w;
        let mut broken = Vec::new();
        let mut check = |what: &str, hit: Vec<bool>, metres: f64| {
            let gaps = hit.iter().filter(|&&h| !h).count();
            if gaps > 0 || (hit.len() as f64) < 90.0 * metres {
                broken.push(format!("{what}: {gaps} of {} lines empty", hit.len()));
            }
        };
        // Twice around team.xml's patrol (its top edge broke), and a wider one (its left edge
        // did), then off the corner, so that the end marker's label covers no edge. The top
        // half of the picture shows the top edge, the left half the left edge; about 94
        // pixels a metre.
        for x1 in [-1.5, 3.5] {
            let patrol = [
                (-3.5, 1.5),
                (-3.5, -1.5),
                (x1, -1.5),
                (x1, 1.5),
                (-3.5, 1.5),
            ];
            let mut corners = [patrol, patrol].concat();
            corners.push((-3.8, 1.8));
            let png = png_of(through(&corners));
            let w = decode(png.clone()).0 as f64;
            let top = lines_with(png.clone(), colour, false, (legend(w), 0.5));
            check(&format!("patrol to x = {x1}, top edge"), top, x1 + 3.5);
            let left = lines_with(png, colour, true, (legend(w) / 2.0, 1.0));
            check(&format!("patrol to x = {x1}, left edge"), left, 3.0);
        }
        // There and back, then aside: diagonal, steep.
        for (to, rows, aside) in [
            ((2.5, 2.5), false, (0.3, -0.3)),
            ((0.5, 2.8), true, (0.3, 0.0)),
        ] {
            let from = (-to.0, -to.1);
            let off = (from.0 + aside.0, from.1 + aside.1);
            let png = png_of(through(&[from, to, from, off]));
            let w = decode(png.clone()).0 as f64;
            let hit = lines_with(png, colour, rows, (legend(w), 1.0));
            let metres = if rows { 2.0 * to.1 } else { 2.0 * to.0 };
            check(&format!("{from:?} → {to:?} and back"), hit, metres);
        }
        assert!(broken.is_empty(), "{}", broken.join("\n"));
    }

    /// A body moved by hand (a NaN point in its track) jumped: no stroke across the jump.
    #[test]
    fn a_track_broken_by_a_hand_move_has_no_stroke_across_the_jump() {
        let mut track = through(&[(-3.0, -2.0), (-1.0, -2.0)]);
        let after = through(&[(1.0, -2.0), (3.0, -2.0)]);
        track.points.push((f64::NAN, f64::NAN));
        track.points.extend(after.points);
        let png = png_of(track);
        let w = decode(png.clone()).0 as f64;
        let hit = lines_with(png, PALETTE[0], false, (1.0 - LEGEND_W as f64 / w, 1.0));
        // About 94 pixels a metre: the 2 m jump is one run of empty columns, all else drawn.
        let empty: Vec<usize> = (0..hit.len()).filter(|&i| !hit[i]).collect();
        assert!((170..=200).contains(&empty.len()), "{} empty", empty.len());
        assert_eq!(empty.last().unwrap() - empty[0] + 1, empty.len(), "one run");
    }

    /// (x, text) of every `<text>` of an SVG.
    /// `n` robots on horizontal tracks from x = −4 to 4 m, at y spread over ±2.5 m, and
    /// one ball.
    fn swarm(n: usize) -> Vec<Track> {
        let mut t: Vec<Track> = (0..n)
            .map(|i| Track {
                id: format!("bot{i}"),
                kind: Kind::Robot,
                radius: 0.05,
                points: vec![
                    (-4.0, -2.5 + 5.0 * i as f64 / n as f64),
                    (4.0, -2.5 + 5.0 * i as f64 / n as f64),
                ],
                heading: 0.0,
            })
            .collect();
        t.push(Track {
            id: "ball".into(),
            kind: Kind::Ball,
            radius: 0.0215,
            points: vec![(0.0, 2.8)],
            heading: 0.0,
        });
        t
    }

    #[test]
    fn a_swarm_is_drawn_as_a_density_map_named_once_in_the_legend() {
        let tracks = swarm(1000);
        let scene = Scene {
            title: "swarm".into(),
            field: (9.0, 6.0),
            tracks: &tracks,
        };
        let svg = render_svg(&scene).unwrap();
        let texts: Vec<String> = svg_texts(&svg).into_iter().map(|t| t.1).collect();
        assert!(
            texts.contains(&"trails of 1000 robots".to_owned()),
            "{texts:?}"
        );
        // No robot is named, in the legend or by a label; the ball still is.
        assert!(!texts.iter().any(|t| t.starts_with("bot")), "{texts:?}");
        assert!(texts.contains(&"ball".to_owned()));
        // A thousand lines would be a thousand paths; the map is runs of cells per row.
        assert!(
            svg.matches("<polyline").count() < 50,
            "{}",
            svg.matches("<polyline").count()
        );
        assert!(svg.len() < 1_000_000, "{} bytes", svg.len());
        // In the PNG, a point of the field the tracks cross (x = 2 m: past every end dot) is
        // the density's dark blue (all shades have blue > red); one above them, field green.
        let (w, _, rgb) = decode(render_png(&scene).unwrap());
        let layout = Layout::of(&scene);
        let at = |x: f64, y: f64| {
            // The plot's pixels, as paint maps metres (its margins and label areas first).
            let px0 = (MARGIN + Y_LABELS_W) as f64;
            let py1 = (layout.canvas.1 - MARGIN - X_LABELS_H) as f64;
            let col = px0 + (x - layout.x.0) / layout.m_per_px;
            let row = py1 - (y - layout.y.0) / layout.m_per_px;
            let i = (row as usize * w + col as usize) * 3;
            (rgb[i], rgb[i + 1], rgb[i + 2])
        };
        let (r, _, b) = at(2.0, 0.0);
        assert!(b > 100 && r < 100, "density at (2, 0): {:?}", at(2.0, 0.0));
        assert_eq!(at(2.0, 2.75), (FIELD.0, FIELD.1, FIELD.2));
    }

    #[test]
    fn a_team_is_still_drawn_as_lines() {
        let tracks = swarm(DENSE_ABOVE);
        let scene = Scene {
            title: "team".into(),
            field: (9.0, 6.0),
            tracks: &tracks,
        };
        let svg = render_svg(&scene).unwrap();
        assert!(svg.matches("<polyline").count() >= DENSE_ABOVE);
        assert!(!svg.contains("trails of"));
    }

    fn svg_texts(svg: &str) -> Vec<(i32, String)> {
        svg.split("<text")
            .skip(1)
            .filter_map(|t| {
                let x = t.split("x=\"").nth(1)?.split('"').next()?.parse().ok()?;
                let text = t.split_once('>')?.1.split("</text>").next()?;
                Some((x, text.trim().to_owned()))
            })
            .collect()
    }

    /// Ten colours made a legend of fifteen robots ambiguous. Now twenty robots have colours of
    /// their own, and the legend names no robot past them: it counts the rest.
    #[test]
    fn twenty_robots_have_colours_of_their_own_and_the_legend_names_no_more() {
        let d = |a: &RGBColor, b: &RGBColor| {
            let sq = |x: u8, y: u8| (x as f64 - y as f64).powi(2);
            (sq(a.0, b.0) + sq(a.1, b.1) + sq(a.2, b.2)).sqrt()
        };
        for (i, a) in PALETTE.iter().enumerate() {
            for b in &PALETTE[i + 1..] {
                assert!(d(a, b) >= 60.0, "{a:?} and {b:?} look alike");
            }
            for k in [BALL, OBJECT, FIELD] {
                assert!(d(a, &k) >= 50.0, "{a:?} looks like {k:?}");
            }
        }
        let mut tracks: Vec<Track> = (0..25)
            .map(|i| Track {
                id: format!("r{i}"),
                kind: Kind::Robot,
                radius: 0.09,
                points: vec![(-4.0 + 0.3 * i as f64, -2.0), (-4.0 + 0.3 * i as f64, 2.0)],
                heading: 0.0,
            })
            .collect();
        tracks.insert(3, scene_tracks().remove(1));
        let robot_colours: Vec<RGBColor> = colours(&tracks)
            .into_iter()
            .zip(&tracks)
            .filter(|(_, t)| t.kind == Kind::Robot)
            .map(|(c, _)| c)
            .collect();
        for i in 0..20 {
            assert!(!robot_colours[..i].contains(&robot_colours[i]), "r{i}");
        }
        assert_eq!(robot_colours[20], robot_colours[0]);
        let scene = Scene {
            title: "t".into(),
            field: (9.0, 6.0),
            tracks: &tracks,
        };
        let legend_x = (Layout::of(&scene).canvas.0 - LEGEND_W) as i32;
        let legend: Vec<String> = svg_texts(&render_svg(&scene).expect("an SVG"))
            .into_iter()
            .filter(|(x, _)| *x >= legend_x)
            .map(|(_, t)| t)
            .collect();
        let mut want: Vec<String> = (0..20).map(|i| format!("r{i}")).collect();
        want.insert(3, "ball".into());
        want.push("… and 5 more (colours repeat)".into());
        assert_eq!(legend[..want.len()], want[..], "{legend:?}");
        assert_eq!(legend[want.len()], "start", "{legend:?}");
    }

    #[test]
    fn both_formats_render_with_text() {
        let tracks = scene_tracks();
        let scene = Scene {
            title: "chase.xml — 2 s simulated, seed 7".into(),
            field: (9.0, 6.0),
            tracks: &tracks,
        };
        let svg = render_svg(&scene).expect("an SVG");
        for text in [
            "chase.xml",
            "x (m)",
            "y (m)",
            "striker",
            "ball",
            "start",
            "end",
        ] {
            assert!(svg.contains(text), "no {text:?} in the SVG");
        }
        let png = render_png(&scene).expect("a PNG");
        let mut reader = png::Decoder::new(std::io::Cursor::new(png))
            .read_info()
            .expect("a PNG that decodes");
        let mut rgb = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut rgb).expect("one frame");
        assert_eq!((info.width, info.height), Layout::of(&scene).canvas);
        // The title strip is white but for the title's text: without a font it stays blank.
        let row = info.width as usize * 3;
        let dark = rgb[..TITLE_H as usize * row]
            .chunks(3)
            .filter(|p| p.iter().all(|&c| c < 100))
            .count();
        assert!(dark > 100, "{dark} dark pixels in the title strip");
    }
}
