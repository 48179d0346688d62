//! `--plot`: the trajectories of every entity over the field, as SVG or PNG (by extension).

use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// One entity's track.
pub struct Track {
    /// The entity's id, for the legend.
    pub id: String,
    /// True for robots (drawn with a heading arrow at the end).
    pub robot: bool,
    /// Body radius, metres.
    pub radius: f64,
    /// Positions over time, with the final heading last.
    pub points: Vec<(f64, f64)>,
    /// Final heading, radians.
    pub heading: f64,
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];

/// Draws the field (length × width metres, centred on the origin) and the tracks into `path`.
pub fn draw(path: &Path, length: f64, width: f64, tracks: &[Track]) -> Result<(), String> {
    let scale = 100.0; // pixels per metre
    let margin = 0.3;
    let size = (
        ((length + 2.0 * margin) * scale) as u32,
        ((width + 2.0 * margin) * scale) as u32,
    );
    let png = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    let fail = |e: &dyn std::fmt::Display| format!("cannot draw {}: {e}", path.display());
    if png {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        paint(&root, length, width, margin, tracks, false).map_err(|e| fail(&e))
    } else {
        let root = SVGBackend::new(path, size).into_drawing_area();
        paint(&root, length, width, margin, tracks, true).map_err(|e| fail(&e))
    }
}

fn paint<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    length: f64,
    width: f64,
    margin: f64,
    tracks: &[Track],
    text: bool,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&RGBColor(34, 110, 52))?;
    let (hx, hy) = (length / 2.0 + margin, width / 2.0 + margin);
    let area: DrawingArea<DB, Cartesian2d<RangedCoordf64, RangedCoordf64>> =
        root.apply_coord_spec(Cartesian2d::new(-hx..hx, hy..-hy, root.get_pixel_range()));
    let (fx, fy) = (length / 2.0, width / 2.0);
    let white = WHITE.stroke_width(2);
    area.draw(&PathElement::new(
        vec![(-fx, -fy), (fx, -fy), (fx, fy), (-fx, fy), (-fx, -fy)],
        white,
    ))?;
    area.draw(&PathElement::new(
        vec![(0.0, -fy), (0.0, fy)],
        WHITE.stroke_width(1),
    ))?;
    for (i, t) in tracks.iter().enumerate() {
        let color = if t.robot {
            PALETTE[i % PALETTE.len()]
        } else {
            RGBColor(255, 255, 255)
        };
        let color = if t.id.to_lowercase().contains("ball") {
            RGBColor(255, 140, 0)
        } else {
            color
        };
        if t.points.is_empty() {
            continue;
        }
        area.draw(&PathElement::new(t.points.clone(), color.stroke_width(2)))?;
        let (x0, y0) = t.points[0];
        let (x1, y1) = *t.points.last().expect("not empty");
        let px = |r: f64| ((r * 100.0) as i32).max(3);
        area.draw(&Circle::new((x0, y0), px(t.radius), color.stroke_width(1)))?;
        area.draw(&Circle::new((x1, y1), px(t.radius), color.filled()))?;
        if t.robot {
            let tip = (
                x1 + 1.6 * t.radius * t.heading.cos(),
                y1 + 1.6 * t.radius * t.heading.sin(),
            );
            area.draw(&PathElement::new(
                vec![(x1, y1), tip],
                BLACK.stroke_width(2),
            ))?;
        }
        if text {
            let style = ("sans-serif", 14).into_font().color(&WHITE);
            area.draw(&Text::new(
                t.id.clone(),
                (x1 + t.radius + 0.03, y1 + t.radius + 0.03),
                style,
            ))?;
        }
    }
    root.present()
}
