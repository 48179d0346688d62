//! Potential fields (SPEC §6, seed §4.3.6).
//!
//! Two ways to evaluate the same math. [`Field::value_at`] is the plain one, for one field at
//! one point. [`FieldBatch`] is the one a behaviour tick uses: the fields, with their dots
//! resolved to points for this tick, laid out as one array per parameter (structure of arrays),
//! evaluated for many robot positions at once with branch-free inner loops over the robots, which
//! the compiler turns into SIMD. A thousand robots in a hundred fields then cost a fraction of a
//! millisecond (see docs/PERFORMANCE.md); tests check that both ways agree.

use crate::geometry::Vec2;
use crate::model::{Dot, EntityHandle, Field, Window};

impl Window {
    /// Magnitude at distance `r`, or `None` outside [min_width, max_width].
    pub fn magnitude(&self, r: f64) -> Option<f64> {
        if r < self.min_width || r > self.max_width {
            return None;
        }
        Some(self.pow_start + self.slope() * (r - self.min_width))
    }

    /// Change of magnitude per metre (0 when the widths are equal).
    fn slope(&self) -> f64 {
        let span = self.max_width - self.min_width;
        if span > 0.0 {
            (self.pow_end - self.pow_start) / span
        } else {
            0.0
        }
    }
}

impl Field {
    /// The field's vector at point `p`, with each dot resolved by `dot_at`. A field whose
    /// entity dot has no position yet contributes nothing.
    pub fn value_at(&self, p: Vec2, dot_at: impl Fn(&Dot) -> Option<Vec2>) -> Vec2 {
        match self {
            Field::Uniform { value } => *value,
            Field::Circle { center, window } => {
                let Some(c) = dot_at(center) else {
                    return Vec2::ZERO;
                };
                circle(c, window, p)
            }
            Field::SemiPlane {
                p1,
                p2,
                angle,
                window,
            } => {
                let (Some(a), Some(b)) = (dot_at(p1), dot_at(p2)) else {
                    return Vec2::ZERO;
                };
                semi_plane(a, b, *angle, window, p)
            }
        }
    }
}

fn circle(c: Vec2, window: &Window, p: Vec2) -> Vec2 {
    let d = p - c;
    let r = d.norm();
    match window.magnitude(r) {
        Some(m) if r > 0.0 => d * (m / r),
        _ => Vec2::ZERO,
    }
}

fn semi_plane(p1: Vec2, p2: Vec2, angle: f64, window: &Window, p: Vec2) -> Vec2 {
    let line = p2 - p1;
    let len = line.norm();
    if len == 0.0 {
        return Vec2::ZERO;
    }
    let cross = line.cross(p - p1);
    if cross <= 0.0 {
        return Vec2::ZERO;
    }
    match window.magnitude(cross / len) {
        Some(m) => line.normalized().rotated(angle) * m,
        None => Vec2::ZERO,
    }
}

/// Fields with resolved dots, laid out for evaluation at many points at once.
///
/// Each field has a fixed slot, so a behaviour builds the batch once and, every tick,
/// [`refresh`](FieldBatch::refresh)es only the slots of fields whose dots are entities. A field
/// whose entity has no position yet keeps its slot but does not act.
#[derive(Debug, Clone, Default)]
pub struct FieldBatch {
    uniform: Vec2,
    /// Slot of each field, in field order.
    slots: Vec<Slot>,
    circles: Ramps,
    /// Circle centres.
    cx: Vec<f64>,
    cy: Vec<f64>,
    semis: Ramps,
    /// A point of each half-plane's line.
    px: Vec<f64>,
    py: Vec<f64>,
    /// Unit normal pointing into the acting side.
    nx: Vec<f64>,
    ny: Vec<f64>,
    /// Unit direction of the field.
    ux: Vec<f64>,
    uy: Vec<f64>,
}

#[derive(Debug, Clone, Copy)]
enum Slot {
    Uniform,
    Circle(usize),
    Semi(usize),
}

/// Window parameters, one entry per field.
#[derive(Debug, Clone, Default)]
struct Ramps {
    min: Vec<f64>,
    max: Vec<f64>,
    start: Vec<f64>,
    slope: Vec<f64>,
}

impl Ramps {
    fn push(&mut self) -> usize {
        self.min.push(f64::INFINITY);
        self.max.push(f64::NEG_INFINITY);
        self.start.push(0.0);
        self.slope.push(0.0);
        self.min.len() - 1
    }

    fn set(&mut self, k: usize, w: &Window) {
        self.min[k] = w.min_width;
        self.max[k] = w.max_width;
        self.start[k] = w.pow_start;
        self.slope[k] = w.slope();
    }

    /// An empty window: no distance satisfies min ≤ d ≤ max.
    fn disable(&mut self, k: usize) {
        self.min[k] = f64::INFINITY;
        self.max[k] = f64::NEG_INFINITY;
    }
}

impl FieldBatch {
    /// Builds a batch from fields whose dots resolve with `dot_at`.
    pub fn new(fields: &[Field], dot_at: impl Fn(&Dot) -> Option<Vec2>) -> Self {
        let mut b = FieldBatch::default();
        for field in fields {
            let slot = match field {
                Field::Uniform { value } => {
                    b.uniform += *value;
                    Slot::Uniform
                }
                Field::Circle { .. } => {
                    b.cx.push(0.0);
                    b.cy.push(0.0);
                    Slot::Circle(b.circles.push())
                }
                Field::SemiPlane { .. } => {
                    for v in [
                        &mut b.px, &mut b.py, &mut b.nx, &mut b.ny, &mut b.ux, &mut b.uy,
                    ] {
                        v.push(0.0);
                    }
                    Slot::Semi(b.semis.push())
                }
            };
            b.slots.push(slot);
        }
        for (i, field) in fields.iter().enumerate() {
            b.set(i, field, &dot_at);
        }
        b
    }

    /// Re-resolves the dots of the fields at `indices` (those with entity dots). `fields` must
    /// be the fields the batch was built from.
    pub fn refresh(
        &mut self,
        fields: &[Field],
        indices: &[usize],
        dot_at: impl Fn(&Dot) -> Option<Vec2>,
    ) {
        for &i in indices {
            self.set(i, &fields[i], &dot_at);
        }
    }

    fn set(&mut self, i: usize, field: &Field, dot_at: &impl Fn(&Dot) -> Option<Vec2>) {
        match (self.slots[i], field) {
            (Slot::Circle(k), Field::Circle { center, window }) => match dot_at(center) {
                Some(c) => {
                    self.cx[k] = c.x;
                    self.cy[k] = c.y;
                    self.circles.set(k, window);
                }
                None => self.circles.disable(k),
            },
            (
                Slot::Semi(k),
                Field::SemiPlane {
                    p1,
                    p2,
                    angle,
                    window,
                },
            ) => {
                let line = match (dot_at(p1), dot_at(p2)) {
                    (Some(a), Some(b)) if b != a => Some((a, (b - a).normalized())),
                    _ => None,
                };
                let Some((a, t)) = line else {
                    return self.semis.disable(k);
                };
                let u = t.rotated(*angle);
                self.px[k] = a.x;
                self.py[k] = a.y;
                self.nx[k] = -t.y;
                self.ny[k] = t.x;
                self.ux[k] = u.x;
                self.uy[k] = u.y;
                self.semis.set(k, window);
            }
            _ => {}
        }
    }

    /// The sum of all fields at each point (`xs[i]`, `ys[i]`), written to `out_x`, `out_y`.
    ///
    /// # Panics
    /// If the four slices differ in length.
    pub fn eval(&self, xs: &[f64], ys: &[f64], out_x: &mut [f64], out_y: &mut [f64]) {
        let n = xs.len();
        assert!(
            ys.len() == n && out_x.len() == n && out_y.len() == n,
            "slices of equal length"
        );
        out_x.fill(self.uniform.x);
        out_y.fill(self.uniform.y);
        let c = &self.circles;
        for k in 0..self.cx.len() {
            let (cx, cy, min, max, start, slope) = (
                self.cx[k], self.cy[k], c.min[k], c.max[k], c.start[k], c.slope[k],
            );
            for i in 0..n {
                let dx = xs[i] - cx;
                let dy = ys[i] - cy;
                let r = (dx * dx + dy * dy).sqrt();
                let m = start + slope * (r - min);
                let acting = r >= min && r <= max && r > 0.0;
                let k = if acting { m / r } else { 0.0 };
                out_x[i] += k * dx;
                out_y[i] += k * dy;
            }
        }
        let s = &self.semis;
        for k in 0..self.px.len() {
            let (px, py, nx, ny, ux, uy) = (
                self.px[k], self.py[k], self.nx[k], self.ny[k], self.ux[k], self.uy[k],
            );
            let (min, max, start, slope) = (s.min[k], s.max[k], s.start[k], s.slope[k]);
            for i in 0..n {
                let dist = (xs[i] - px) * nx + (ys[i] - py) * ny;
                let acting = dist > 0.0 && dist >= min && dist <= max;
                let m = if acting {
                    start + slope * (dist - min)
                } else {
                    0.0
                };
                out_x[i] += m * ux;
                out_y[i] += m * uy;
            }
        }
    }

    /// The sum of all fields at one point.
    pub fn eval_one(&self, p: Vec2) -> Vec2 {
        let (mut x, mut y) = ([0.0], [0.0]);
        self.eval(&[p.x], &[p.y], &mut x, &mut y);
        Vec2::new(x[0], y[0])
    }
}

/// Resolves dots against a table of entity positions indexed by handle.
pub fn dot_resolver(
    positions: impl Fn(EntityHandle) -> Option<Vec2>,
) -> impl Fn(&Dot) -> Option<Vec2> {
    move |d: &Dot| match d {
        Dot::Static(p) => Some(*p),
        Dot::Entity(h) => positions(*h),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn w(min: f64, max: f64, start: f64, end: f64) -> Window {
        Window {
            min_width: min,
            max_width: max,
            pow_start: start,
            pow_end: end,
        }
    }

    fn statics(d: &Dot) -> Option<Vec2> {
        match d {
            Dot::Static(p) => Some(*p),
            Dot::Entity(_) => None,
        }
    }

    fn near(a: Vec2, b: Vec2) -> bool {
        (a.x - b.x).abs() < 1e-12 && (a.y - b.y).abs() < 1e-12
    }

    #[test]
    fn circle_ramp_and_window_edges() {
        let f = Field::Circle {
            center: Dot::Static(Vec2::new(1.0, 1.0)),
            window: w(0.5, 2.5, -1.0, -3.0),
        };
        // r = 1.5 along +X from the centre: m = −1 + (−2)(1.0)/2 = −2, attracting towards −X.
        assert!(near(
            f.value_at(Vec2::new(2.5, 1.0), statics),
            Vec2::new(-2.0, 0.0)
        ));
        // Exactly at min and max: acting, with the end magnitudes.
        assert!(near(
            f.value_at(Vec2::new(1.0, 1.5), statics),
            Vec2::new(0.0, -1.0)
        ));
        assert!(near(
            f.value_at(Vec2::new(1.0, 3.5), statics),
            Vec2::new(0.0, -3.0)
        ));
        // Outside the window: nothing.
        assert_eq!(f.value_at(Vec2::new(1.0, 1.4), statics), Vec2::ZERO);
        assert_eq!(f.value_at(Vec2::new(1.0, 3.6), statics), Vec2::ZERO);
    }

    #[test]
    fn circle_with_equal_widths_uses_pow_start() {
        let f = Field::Circle {
            center: Dot::Static(Vec2::ZERO),
            window: w(1.0, 1.0, 0.7, 9.0),
        };
        assert!(near(
            f.value_at(Vec2::new(0.0, 1.0), statics),
            Vec2::new(0.0, 0.7)
        ));
    }

    #[test]
    fn uniform_everywhere() {
        let f = Field::Uniform {
            value: Vec2::new(0.3, -0.2),
        };
        assert_eq!(
            f.value_at(Vec2::new(100.0, -4.0), statics),
            Vec2::new(0.3, -0.2)
        );
    }

    #[test]
    fn semi_plane_side_distance_and_angle() {
        // Line along +X through the origin; acting side is y > 0 (left of P1 → P2).
        let f = Field::SemiPlane {
            p1: Dot::Static(Vec2::new(0.0, 0.0)),
            p2: Dot::Static(Vec2::new(2.0, 0.0)),
            angle: FRAC_PI_2,
            window: w(0.0, 1.0, 1.0, 0.0),
        };
        // Distance 0.25: m = 1 − 0.25 = 0.75, direction +X rotated by π/2 = +Y: pushes away.
        let v = f.value_at(Vec2::new(5.0, 0.25), statics);
        assert!(near(v, Vec2::new(0.0, 0.75)), "{v:?}");
        // The other side and the line itself: nothing.
        assert_eq!(f.value_at(Vec2::new(1.0, -0.25), statics), Vec2::ZERO);
        assert_eq!(f.value_at(Vec2::new(1.0, 0.0), statics), Vec2::ZERO);
        // Beyond maxWidth: nothing.
        assert_eq!(f.value_at(Vec2::new(1.0, 1.5), statics), Vec2::ZERO);
        // angle = π reverses the line's direction.
        let g = Field::SemiPlane {
            p1: Dot::Static(Vec2::new(0.0, 0.0)),
            p2: Dot::Static(Vec2::new(2.0, 0.0)),
            angle: PI,
            window: w(0.0, 1.0, 1.0, 0.0),
        };
        let v = g.value_at(Vec2::new(0.0, 0.5), statics);
        assert!((v.x + 0.5).abs() < 1e-12 && v.y.abs() < 1e-12);
    }

    #[test]
    fn entity_dots_follow_the_entity() {
        let ball = EntityHandle::from_index(3);
        let f = Field::Circle {
            center: Dot::Entity(ball),
            window: w(0.0, 10.0, -1.0, -1.0),
        };
        let at = |x: f64| dot_resolver(move |h| (h == ball).then_some(Vec2::new(x, 0.0)));
        assert!(near(f.value_at(Vec2::ZERO, at(2.0)), Vec2::new(1.0, 0.0)));
        assert!(near(f.value_at(Vec2::ZERO, at(-2.0)), Vec2::new(-1.0, 0.0)));
        // Unknown position: the field does not act.
        assert_eq!(f.value_at(Vec2::ZERO, dot_resolver(|_| None)), Vec2::ZERO);
    }

    #[test]
    fn batch_agrees_with_value_at() {
        let fields = vec![
            Field::Circle {
                center: Dot::Static(Vec2::new(0.5, -0.5)),
                window: w(0.1, 3.0, -2.0, -0.5),
            },
            Field::Circle {
                center: Dot::Static(Vec2::new(-1.0, 1.0)),
                window: w(0.0, 1.0, 1.0, 1.0),
            },
            Field::Uniform {
                value: Vec2::new(0.1, 0.2),
            },
            Field::SemiPlane {
                p1: Dot::Static(Vec2::new(-2.0, -2.0)),
                p2: Dot::Static(Vec2::new(2.0, -1.0)),
                angle: 1.0,
                window: w(0.2, 2.0, 0.5, 0.1),
            },
        ];
        let batch = FieldBatch::new(&fields, statics);
        for i in 0..40 {
            for j in 0..40 {
                let p = Vec2::new(-2.0 + 0.1 * i as f64, -2.0 + 0.1 * j as f64);
                let mut expected = Vec2::ZERO;
                for f in &fields {
                    expected += f.value_at(p, statics);
                }
                let got = batch.eval_one(p);
                assert!((got.x - expected.x).abs() < 1e-12 && (got.y - expected.y).abs() < 1e-12);
            }
        }
    }
}
