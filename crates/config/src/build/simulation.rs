//! `<simulation>` (SPEC §12): field size, how each body starts, and simulated vision — read,
//! linked, and checked against the field: every placed disc inside the walls, and room on the
//! field for all the bodies.

use std::collections::HashMap;
use std::f64::consts::PI;
use std::ops::Range;
use std::time::Duration;

use easyrobots_core::model::{Application, BodyKind, Place, Simulation, VisionNoise};
use easyrobots_core::text::{did_you_mean, plural, significant};
use easyrobots_core::{Pose, Twist};

use super::link::{handle, Linker};
use super::{Decl, Want};
use crate::raw::{Element, Spanned};
use crate::reader::{Cx, Reader};
use crate::values::Bound;

/// The `<simulation>` element before linking.
pub(crate) struct SimulationDecl {
    pub seed: u64,
    pub field_length: f64,
    pub field_width: f64,
    /// Where the field size is written (the attribute's value, or the element's name).
    pub field_span: Range<usize>,
    pub places: Vec<PlaceDecl>,
    pub vision: Vec<VisionDecl>,
}

/// A `<place>` before linking.
pub(crate) struct PlaceDecl {
    pub entity: Spanned,
    /// The pose, with the spans of `x` and `y`.
    pub pose: Option<(Pose, Range<usize>, Range<usize>)>,
    pub radius: Option<(f64, Range<usize>)>,
    pub body: Option<(BodyKind, Range<usize>)>,
    pub twist: Twist,
    /// The spans of the non-zero `vx`/`vy` and of a non-zero `omega`.
    pub linear_span: Option<Range<usize>>,
    pub omega_span: Option<Range<usize>>,
}

/// A `<vision>` before linking.
pub(crate) struct VisionDecl {
    pub sensor: Spanned,
    pub noise_m: f64,
    pub angle_noise_rad: f64,
    pub latency: Duration,
    pub drop_rate: f64,
}

pub(super) fn simulation(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let defaults = Simulation::default();
    let seed = match r.text_opt("seed") {
        None => Some(defaults.seed),
        Some(v) => match v.value.trim().parse::<u64>() {
            Ok(s) => Some(s),
            Err(_) => {
                cx.error(
                    v.span.clone(),
                    format!("invalid `seed`: `{}`", v.value.trim()),
                    "not a whole number",
                )
                .help = Some("the seed is a whole number from 0 to 18446744073709551615".into());
                None
            }
        },
    };
    let length = r.number_or(cx, "fieldLength", Bound::FIELD, defaults.field_length);
    let width = r.number_or(cx, "fieldWidth", Bound::FIELD, defaults.field_width);
    let field_span = r
        .text_opt("fieldLength")
        .or(r.text_opt("fieldWidth"))
        .map_or(r.here(), |v| v.span.clone());
    let places: Vec<Option<PlaceDecl>> = r
        .children("place")
        .into_iter()
        .map(|p| place(p, cx))
        .collect();
    let vision: Vec<Option<VisionDecl>> = r
        .children("vision")
        .into_iter()
        .map(|v| vision(v, cx))
        .collect();
    Some(Decl::Simulation(SimulationDecl {
        seed: seed?,
        field_length: length?,
        field_width: width?,
        field_span,
        places: places.into_iter().collect::<Option<_>>()?,
        vision: vision.into_iter().collect::<Option<_>>()?,
    }))
}

/// The values of `body`.
const BODIES: [BodyKind; 3] = [BodyKind::Robot, BodyKind::Ball, BodyKind::Obstacle];

fn place(el: &Element, cx: &mut Cx) -> Option<PlaceDecl> {
    let mut r = Reader::new(el, cx);
    let entity = r.reference(cx, "entity", Want::Entity);
    // A start pose is `x` and `y` together; without them the body starts at a default spot.
    let pose = match (r.text_opt("x"), r.text_opt("y")) {
        (None, None) => {
            if let Some(t) = r.text_opt("theta") {
                cx.error(
                    t.span.clone(),
                    "`theta` without `x` and `y`",
                    "a heading needs a position",
                )
                .help = Some("give `x` and `y` too, or leave `theta` out (an unplaced body starts at a default spot, heading 0)".into());
                None
            } else {
                Some(None)
            }
        }
        (Some(_), None) | (None, Some(_)) => {
            let (given, missing) = if r.text_opt("x").is_some() {
                ("x", "y")
            } else {
                ("y", "x")
            };
            let span = r.text_opt(given).map_or(r.here(), |v| v.span.clone());
            cx.error(
                span,
                format!("`{given}` without `{missing}`"),
                format!("needs `{missing}` too"),
            )
            .help = Some(
                "a start position is both `x` and `y` (m); leave both out for a default spot"
                    .into(),
            );
            None
        }
        (Some(xv), Some(yv)) => {
            let (xs, ys) = (xv.span.clone(), yv.span.clone());
            let x = r.number(cx, "x", Bound::COORDINATE);
            let y = r.number(cx, "y", Bound::COORDINATE);
            let theta = r.number_or(cx, "theta", Bound::ANGLE, 0.0);
            match (x, y, theta) {
                (Some(x), Some(y), Some(t)) => Some(Some((Pose::new(x, y, t), xs, ys))),
                _ => None,
            }
        }
    };
    let radius = match r.text_opt("radius") {
        None => Some(None),
        Some(v) => {
            let span = v.span.clone();
            r.number(cx, "radius", Bound::POSITIVE_DISTANCE)
                .map(|x| Some((x, span)))
        }
    };
    let body = match r.text_opt("body") {
        None => Some(None),
        Some(v) => {
            let t = v.value.trim();
            match BODIES.iter().find(|b| b.name().eq_ignore_ascii_case(t)) {
                Some(b) => Some(Some((*b, v.span.clone()))),
                None => {
                    cx.error(
                        v.span.clone(),
                        format!("unknown body `{t}`"),
                        "not a kind of body",
                    )
                    .help = Some(did_you_mean(t, BODIES.map(BodyKind::name), "body"));
                    None
                }
            }
        }
    };
    let vx = r.number_or(cx, "vx", Bound::VELOCITY, 0.0);
    let vy = r.number_or(cx, "vy", Bound::VELOCITY, 0.0);
    let omega = r.number_or(cx, "omega", Bound::ANGULAR_VELOCITY, 0.0);
    let span_if = |r: &mut Reader, name: &'static str, v: Option<f64>| {
        (v.is_some_and(|v| v != 0.0))
            .then(|| r.text_opt(name).map(|a| a.span.clone()))
            .flatten()
    };
    let linear_span = span_if(&mut r, "vx", vx).or_else(|| span_if(&mut r, "vy", vy));
    let omega_span = span_if(&mut r, "omega", omega);
    r.finish(cx);
    Some(PlaceDecl {
        entity: entity?,
        pose: pose?,
        radius: radius?,
        body: body?,
        twist: Twist::new(vx?, vy?, omega?),
        linear_span,
        omega_span,
    })
}

fn vision(el: &Element, cx: &mut Cx) -> Option<VisionDecl> {
    let mut r = Reader::new(el, cx);
    let sensor = r.reference(cx, "sensor", Want::MeasuringSensor);
    let noise = r.number_or(cx, "noise", Bound::DISTANCE, 0.0);
    let angle = r.number_or(cx, "angleNoise", Bound::ANGLE_SPREAD, 0.0);
    let latency = r.duration_or(cx, "latency", Duration::ZERO, false);
    let drop = r.number_or(cx, "dropRate", Bound::UNIT, 0.0);
    r.finish(cx);
    Some(VisionDecl {
        sensor: sensor?,
        noise_m: noise?,
        angle_noise_rad: angle?,
        latency: latency?,
        drop_rate: drop?,
    })
}

/// `x` in a message: at most four significant digits.
fn n(x: f64) -> String {
    significant(x, 4)
}

/// When the discs of every entity, at their declared or default radii, cover more than the
/// field: their number and total area.
pub(super) fn crowded(app: &Application, sim: &Simulation) -> Option<(usize, f64)> {
    let area: f64 = sim.bodies(app).iter().map(|(_, r)| PI * r * r).sum();
    (area > sim.field_length * sim.field_width).then_some((app.entities.len(), area))
}

impl Linker<'_, '_> {
    /// Links a `<simulation>` and checks its bodies against its field. `app` has its entities,
    /// or is `None` when some failed to link (the file has errors already; the checks that need
    /// them are skipped).
    pub(super) fn simulation(
        &mut self,
        s: SimulationDecl,
        app: Option<&Application>,
    ) -> Option<Simulation> {
        let mut ok = true;
        let mut places = Vec::new();
        let mut placed: HashMap<usize, Range<usize>> = HashMap::new();
        let mut checks = Vec::new();
        for p in s.places {
            let Some(h) = self.resolve(&p.entity, Want::Entity, "entity") else {
                ok = false;
                continue;
            };
            if let Some(first) = placed.get(&h) {
                self.cx
                    .error(
                        p.entity.span.clone(),
                        format!("entity `{}` is placed twice", p.entity.value),
                        "second <place>",
                    )
                    .related
                    .push((first.clone(), "first placed here".into()));
                ok = false;
                continue;
            }
            placed.insert(h, p.entity.span.clone());
            let Some(app) = app else {
                continue;
            };
            let entity = &app.entities[handle(h)];
            let id = &p.entity.value;
            let robot = entity.robot().is_some();
            if let Some((body, span)) = &p.body {
                let fits = (*body == BodyKind::Robot) == robot;
                if !fits {
                    let d = self.cx.error(
                        span.clone(),
                        format!(
                            "`{id}` is {}, so its body cannot be a {}",
                            if robot { "a robot" } else { "not a robot" },
                            body.name()
                        ),
                        "wrong kind of body",
                    );
                    d.help = Some(if robot {
                        "a robot's body is always `robot`; leave `body` out".into()
                    } else {
                        "an object's body is `ball` or `obstacle`".into()
                    });
                    ok = false;
                }
            }
            if robot {
                if let Some(span) = p.linear_span.clone().or(p.omega_span.clone()) {
                    self.cx
                        .error(
                            span,
                            format!("robot `{id}` cannot start moving"),
                            "a robot moves only by its wheels",
                        )
                        .help = Some("a robot starts still and moves as its behaviours command it; `vx`, `vy` and `omega` are for objects (a kicked ball)".into());
                    ok = false;
                }
            }
            let body = p
                .body
                .as_ref()
                .map_or_else(|| BodyKind::default_for(entity), |b| b.0);
            if body == BodyKind::Ball {
                if let Some(span) = p.omega_span.clone() {
                    self.cx
                        .error(
                            span,
                            format!("ball `{id}` cannot spin"),
                            "its rotation is locked",
                        )
                        .help = Some(
                        "the simulator's ball rolls without a heading; give it `vx` and `vy` only"
                            .into(),
                    );
                    ok = false;
                }
            }
            let radius = p.radius.as_ref().map_or(body.default_radius_m(), |r| r.0);
            checks.push((id.clone(), p.pose.clone(), radius, p.radius.clone()));
            places.push(Place {
                entity: handle(h),
                pose: p.pose.map(|(pose, ..)| pose),
                radius_m: p.radius.map(|r| r.0),
                body: p.body.map(|b| b.0),
                twist: p.twist,
            });
        }
        let (length, width) = (s.field_length, s.field_width);
        for (id, pose, radius, radius_given) in checks {
            // The disc fits on the field at all, wherever it starts.
            if 2.0 * radius > length.min(width) {
                let span = radius_given.map_or(s.field_span.clone(), |r| r.1);
                self.cx
                    .error(
                        span,
                        format!(
                            "`{id}` (radius {} m) does not fit on the {} × {} m field",
                            n(radius),
                            n(length),
                            n(width)
                        ),
                        "too big for the field",
                    )
                    .help = Some("make the field larger (`fieldLength`, `fieldWidth`) or the body smaller (`radius`)".into());
                ok = false;
                continue;
            }
            let Some((pose, xs, ys)) = pose else { continue };
            let out_x = pose.x.abs() + radius > length / 2.0;
            let out_y = pose.y.abs() + radius > width / 2.0;
            if out_x || out_y {
                let d = self.cx.error(
                    if out_x { xs } else { ys },
                    format!(
                        "`{id}` at ({}, {}) is outside the walls",
                        n(pose.x),
                        n(pose.y)
                    ),
                    format!("its disc of radius {} m crosses a wall", n(radius)),
                );
                d.help = Some(format!(
                    "the walls are at x = ±{} and y = ±{} m; a body's centre must be at least its radius inside them",
                    n(length / 2.0),
                    n(width / 2.0)
                ));
                d.related.push((
                    s.field_span.clone(),
                    format!("the field is {} × {} m", n(length), n(width)),
                ));
                ok = false;
            }
        }
        let mut vision = Vec::new();
        let mut seen: HashMap<usize, Range<usize>> = HashMap::new();
        for v in s.vision {
            let Some(h) = self.resolve(&v.sensor, Want::MeasuringSensor, "sensor") else {
                ok = false;
                continue;
            };
            if let Some(first) = seen.get(&h) {
                self.cx
                    .error(
                        v.sensor.span.clone(),
                        format!("sensor `{}` has two <vision> settings", v.sensor.value),
                        "second <vision>",
                    )
                    .related
                    .push((first.clone(), "first given here".into()));
                ok = false;
                continue;
            }
            seen.insert(h, v.sensor.span.clone());
            vision.push(VisionNoise {
                sensor: handle(h),
                noise_m: v.noise_m,
                angle_noise_rad: v.angle_noise_rad,
                latency: v.latency,
                drop_rate: v.drop_rate,
            });
        }
        let sim = Simulation {
            seed: s.seed,
            field_length: length,
            field_width: width,
            places,
            vision,
        };
        if let Some((count, area)) = app.filter(|_| ok).and_then(|app| crowded(app, &sim)) {
            {
                self.cx
                    .error(
                        s.field_span.clone(),
                        format!(
                            "the {} × {} m field is too small for its {}",
                            n(length),
                            n(width),
                            plural(count, "body")
                        ),
                        format!(
                            "{} m² of field for {} m² of bodies",
                            n(length * width),
                            n(area)
                        ),
                    )
                    .help = Some("make the field larger (`fieldLength`, `fieldWidth`) or the bodies smaller (`<place radius=…>`)".into());
                ok = false;
            }
        }
        ok.then_some(sim)
    }
}
