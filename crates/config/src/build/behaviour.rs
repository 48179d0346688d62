//! `<strategy>` (a behaviour) and the typed `<field>`s of potential fields: reading and linking.

use std::path::PathBuf;
use std::time::Duration;

use easyrobots_core::model::{Behaviour, BehaviourKind, Dot, Field, TickMode, Waypoints, Window};
use easyrobots_core::text::{did_you_mean, plural};
use easyrobots_core::Vec2;

use super::link::{handle, Linker};
use super::{lookup_type, Decl, Want};
use crate::raw::{Element, Spanned};
use crate::reader::{parse_number, Cx, Reader};
use crate::values::{self, Bound};

/// A behaviour (`<strategy>`) before linking.
pub(crate) struct BehaviourDecl {
    pub period: Duration,
    pub tick: TickMode,
    pub controlled: Vec<Spanned>,
    pub referenced: Vec<Spanned>,
    pub kind: BehaviourDeclKind,
}

pub(crate) enum BehaviourDeclKind {
    Hold,
    Fields(Vec<FieldDecl>),
    Waypoints {
        epsilon: f64,
        laps: u32,
        looping: bool,
        speed: f64,
        waypoints: Vec<DotDecl>,
    },
    Java {
        file: PathBuf,
    },
    Native {
        name: String,
    },
    Script {
        file: PathBuf,
        budget: Option<u64>,
        memory_bytes: Option<u64>,
    },
}

/// A field before linking.
pub(crate) enum FieldDecl {
    Circle {
        center: DotDecl,
        window: Window,
    },
    Uniform {
        value: Vec2,
    },
    SemiPlane {
        p1: DotDecl,
        p2: DotDecl,
        angle: f64,
        window: Window,
    },
}

/// A dot or waypoint before linking.
pub(crate) enum DotDecl {
    Static(Vec2),
    Entity(Spanned),
}

/// What every behaviour has: `period`, `controlledRobot`s and `referencedEntity`s.
fn common(r: &mut Reader, cx: &mut Cx, kind: Option<BehaviourDeclKind>) -> Option<Decl> {
    let period = r.duration_or(cx, "period", Behaviour::DEFAULT_PERIOD, true);
    let tick = tick_mode(r, cx);
    let controlled = r.reference_children(cx, "controlledRobot", Want::Robot);
    let referenced = r.reference_children(cx, "referencedEntity", Want::Entity);
    let controlled: Option<Vec<Spanned>> = controlled.into_iter().map(|s| s.cloned()).collect();
    let referenced: Option<Vec<Spanned>> = referenced.into_iter().map(|s| s.cloned()).collect();
    Some(Decl::Behaviour(BehaviourDecl {
        period: period?,
        tick: tick?,
        controlled: controlled?,
        referenced: referenced?,
        kind: kind?,
    }))
}

/// `tick`: `period` (the default) or `onData`, any case.
fn tick_mode(r: &mut Reader, cx: &mut Cx) -> Option<TickMode> {
    const MODES: [(&str, TickMode); 2] =
        [("period", TickMode::Period), ("onData", TickMode::OnData)];
    let Some(v) = r.text_opt("tick") else {
        return Some(TickMode::Period);
    };
    let name = v.value.trim();
    match MODES.iter().find(|(m, _)| m.eq_ignore_ascii_case(name)) {
        Some(&(_, mode)) => Some(mode),
        None => {
            cx.error(
                v.span.clone(),
                format!("unknown tick mode `{name}`"),
                "not `period` or `onData`",
            )
            .help = Some(did_you_mean(name, MODES.map(|m| m.0), "tick mode"));
            None
        }
    }
}

pub(super) fn hold(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    common(r, cx, Some(BehaviourDeclKind::Hold))
}

type FieldFn = fn(&mut Reader, &mut Cx) -> Option<FieldDecl>;

/// The kinds of `<field>`.
static FIELDS: &[(&str, FieldFn)] = &[
    ("FieldCircle", circle),
    ("FieldUniform", uniform),
    ("FieldSemiPlane", semi_plane),
];

pub(super) fn fields(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let elements = r.children("field");
    if elements.is_empty() {
        cx.warning(
            r.here(),
            "this potential-fields strategy has no <field>",
            "no fields",
        )
        .help = Some("without fields its robots are commanded to stand still".into());
    }
    let mut fields = Vec::new();
    let mut all = true;
    for el in elements {
        let mut fr = Reader::new(el, cx);
        // A field of unknown kind is left unchecked (see `lookup_type`).
        let Some(load) = lookup_type(cx, el, FIELDS) else {
            all = false;
            continue;
        };
        match load(&mut fr, cx) {
            Some(f) => fields.push(f),
            None => all = false,
        }
        fr.finish(cx);
    }
    common(r, cx, all.then_some(BehaviourDeclKind::Fields(fields)))
}

fn window(r: &mut Reader, cx: &mut Cx) -> Option<Window> {
    let min = r.number_or(cx, "minWidth", Bound::DISTANCE, 0.0);
    let max = r.number(cx, "maxWidth", Bound::DISTANCE);
    let pow_start = r.number(cx, "powStart", Bound::VELOCITY);
    let pow_end = r.number(cx, "powEnd", Bound::VELOCITY);
    let (min, max) = (min?, max?);
    if min > max {
        let min_span = r
            .text_opt("minWidth")
            .map(|v| v.span.clone())
            .unwrap_or(r.here());
        let max_span = r
            .text_opt("maxWidth")
            .map(|v| v.span.clone())
            .unwrap_or(r.here());
        let d = cx.error(
            min_span,
            format!("`minWidth` ({min}) is greater than `maxWidth` ({max})"),
            "minWidth > maxWidth",
        );
        d.help = Some("the field acts between minWidth and maxWidth metres from its dot; minWidth must not exceed maxWidth".into());
        d.related.push((max_span, "maxWidth is set here".into()));
        return None;
    }
    Some(Window {
        min_width: min,
        max_width: max,
        pow_start: pow_start?,
        pow_end: pow_end?,
    })
}

/// The `<dot>`s of a field, each parsed; `None` when any is invalid.
fn dots<'e>(r: &mut Reader<'e>, cx: &mut Cx) -> (Vec<&'e Element>, Option<Vec<DotDecl>>) {
    let elements = r.children("dot");
    let dots: Option<Vec<DotDecl>> = elements
        .iter()
        .map(|d| dot(d, cx))
        .collect::<Vec<_>>()
        .into_iter()
        .collect();
    (elements, dots)
}

fn circle(r: &mut Reader, cx: &mut Cx) -> Option<FieldDecl> {
    let window = window(r, cx);
    let (elements, dots) = dots(r, cx);
    if elements.is_empty() {
        cx.error(
            r.here(),
            "a FieldCircle needs a <dot> for its centre",
            "no <dot>",
        )
        .help = Some(
            "add a <dot> with an <id> (an entity's position) or two <position>s (x, y)".into(),
        );
        return None;
    }
    extra_dots(cx, &elements, 1, "FieldCircle");
    let center = dots?.into_iter().next()?;
    Some(FieldDecl::Circle {
        center,
        window: window?,
    })
}

fn uniform(r: &mut Reader, cx: &mut Cx) -> Option<FieldDecl> {
    let vx = r.number(cx, "vX", Bound::VELOCITY);
    let vy = r.number(cx, "vY", Bound::VELOCITY);
    Some(FieldDecl::Uniform {
        value: Vec2::new(vx?, vy?),
    })
}

fn semi_plane(r: &mut Reader, cx: &mut Cx) -> Option<FieldDecl> {
    let angle = r.number(cx, "angle", Bound::ANGLE);
    let window = window(r, cx);
    let (elements, dots) = dots(r, cx);
    if elements.len() < 2 {
        let n = elements.len();
        cx.error(
            elements.first().map_or(r.here(), |e| e.name_span.clone()),
            format!("a FieldSemiPlane needs two <dot>s for its line, this one has {n}"),
            plural(n, "<dot>"),
        )
        .help = Some("the field acts on one side of the line through the first two dots".into());
        return None;
    }
    extra_dots(cx, &elements, 2, "FieldSemiPlane");
    let mut dots = dots?.into_iter();
    let (p1, p2) = (dots.next()?, dots.next()?);
    if let (DotDecl::Static(a), DotDecl::Static(b)) = (&p1, &p2) {
        if a.distance(*b) < 1e-9 {
            let d = cx.error(
                elements[1].span.clone(),
                format!(
                    "the two dots of this FieldSemiPlane are the same point ({}, {})",
                    b.x, b.y
                ),
                "same point as the first dot",
            );
            d.help = Some("two distinct points are needed to define the line".into());
            d.related
                .push((elements[0].span.clone(), "first dot".into()));
            return None;
        }
    }
    Some(FieldDecl::SemiPlane {
        p1,
        p2,
        angle: angle?,
        window: window?,
    })
}

fn extra_dots(cx: &mut Cx, elements: &[&Element], used: usize, kind: &str) {
    if let Some(extra) = elements.get(used) {
        cx.warning(
            extra.name_span.clone(),
            format!(
                "a {kind} uses only its first {}; the rest are ignored",
                plural(used, "<dot>")
            ),
            "ignored",
        );
    }
}

/// A `<dot>` or `<waypoint>`: two `<position>`s or one `<id>`.
fn dot(el: &Element, cx: &mut Cx) -> Option<DotDecl> {
    let mut r = Reader::new(el, cx);
    let positions = r.text_children(cx, "position");
    let role = if el.name.eq_ignore_ascii_case("waypoint") {
        "waypoint id"
    } else {
        "dot id"
    };
    let ids = r.text_children(cx, "id");
    for id in ids.iter().flatten() {
        cx.refs.push(((*id).clone(), Want::Entity, role));
    }
    r.finish(cx);
    let help = format!(
        "write <{0}><position>x</position><position>y</position></{0}> for a fixed point, or <{0}><id>entityId</id></{0}> for an entity's position",
        el.name
    );
    match (positions.len(), ids.len()) {
        (2, 0) => {
            let xy: Vec<Option<f64>> = positions
                .iter()
                .map(|p| p.and_then(|p| parse_number(cx, p, "position", Bound::COORDINATE)))
                .collect();
            Some(DotDecl::Static(Vec2::new(xy[0]?, xy[1]?)))
        }
        (0, 1) => ids[0].map(|id| DotDecl::Entity(id.clone())),
        (p, i) => {
            let (message, label) = match (p, i) {
                (0, 0) => (
                    format!("<{}> is empty", el.name),
                    "no position or id".to_owned(),
                ),
                (_, 0) => (
                    format!(
                        "<{}> has {}; a point needs exactly 2 (x, y)",
                        el.name,
                        plural(p, "<position>")
                    ),
                    plural(p, "<position>"),
                ),
                (0, _) => (
                    format!("<{}> has {i} <id>s; expected one", el.name),
                    format!("{i} ids"),
                ),
                _ => (
                    format!("<{}> mixes <position> and <id>", el.name),
                    "either positions or an id".to_owned(),
                ),
            };
            cx.error(el.name_span.clone(), message, label).help = Some(help);
            None
        }
    }
}

pub(super) fn waypoints(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let epsilon = r.number(cx, "epsilon", Bound::POSITIVE_DISTANCE);
    let laps = match r.text_opt("laps") {
        None => Some(1),
        Some(v) => match values::count(&v.value) {
            Ok(n) => Some(n),
            Err(bad) => {
                cx.error(
                    v.span.clone(),
                    format!("invalid `laps`: `{}`", v.value.trim()),
                    bad.label,
                )
                .help = bad.help;
                None
            }
        },
    };
    let looping = match r.text_opt("loop") {
        None => Some(false),
        Some(v) => match values::boolean(&v.value) {
            Ok(b) => Some(b),
            Err(bad) => {
                cx.error(
                    v.span.clone(),
                    format!("invalid `loop`: `{}`", v.value.trim()),
                    bad.label,
                )
                .help = bad.help;
                None
            }
        },
    };
    let speed = r.number(cx, "speed", Bound::POSITIVE_SPEED);
    let elements = r.children("waypoint");
    if elements.is_empty() {
        cx.error(r.here(), "a WaypointsStrategy needs at least one <waypoint>", "no <waypoint>")
            .help = Some("add the tour in order: <waypoint><position>x</position><position>y</position></waypoint> or <waypoint><id>entityId</id></waypoint>".into());
    }
    let waypoints: Vec<Option<DotDecl>> = elements.iter().map(|w| dot(w, cx)).collect();
    let waypoints: Option<Vec<DotDecl>> = waypoints.into_iter().collect();
    let kind = (|| {
        Some(BehaviourDeclKind::Waypoints {
            epsilon: epsilon?,
            laps: laps?,
            looping: looping?,
            speed: speed?,
            waypoints: waypoints.filter(|w| !w.is_empty())?,
        })
    })();
    common(r, cx, kind)
}

pub(super) fn java(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let kind = source_file(r, cx);
    common(r, cx, kind.map(|file| BehaviourDeclKind::Java { file }))
}

/// Most Lua instructions a `ScriptStrategy`'s `budget` may allow per tick.
const MAX_BUDGET: u64 = 1_000_000_000;
/// Most megabytes a `ScriptStrategy`'s `memory` may allow.
const MAX_MEMORY_MB: u64 = 4096;

pub(super) fn script(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let file = source_file(r, cx);
    let budget = whole(
        r,
        cx,
        "budget",
        MAX_BUDGET,
        "Lua instructions per tick, such as `1000000`",
    );
    let memory = whole(r, cx, "memory", MAX_MEMORY_MB, "megabytes, such as `16`");
    let kind = (|| {
        Some(BehaviourDeclKind::Script {
            file: file?,
            budget: budget?,
            memory_bytes: memory?.map(|mb| mb << 20),
        })
    })();
    common(r, cx, kind)
}

/// An optional whole number in 1..=`max`: `Some(None)` when absent, `None` when invalid.
fn whole(
    r: &mut Reader,
    cx: &mut Cx,
    name: &'static str,
    max: u64,
    example: &str,
) -> Option<Option<u64>> {
    let Some(v) = r.text_opt(name) else {
        return Some(None);
    };
    match v.value.trim().parse::<u64>() {
        Ok(n) if (1..=max).contains(&n) => Some(Some(n)),
        parsed => {
            let label = match parsed {
                Ok(0) => "must be at least 1".to_owned(),
                Ok(_) => format!("must be at most {max}"),
                Err(_) => "not a whole number".to_owned(),
            };
            cx.error(
                v.span.clone(),
                format!("invalid `{name}`: `{}`", v.value.trim()),
                label,
            )
            .help = Some(format!("`{name}` is a whole number of {example}"));
            None
        }
    }
}

/// `filePath`, resolved against the application file's directory when it is known.
fn source_file(r: &mut Reader, cx: &mut Cx) -> Option<PathBuf> {
    r.text(cx, "filePath").and_then(|v| {
        let given = PathBuf::from(v.value.trim());
        let Some(base) = cx.base_dir else {
            return Some(given);
        };
        // Through components(): `./` + `./Chase.java` reads `./Chase.java`, not `././Chase.java`.
        let file: PathBuf = base.join(&given).components().collect();
        if file.is_file() {
            Some(file)
        } else if file.is_dir() {
            cx.error(
                v.span.clone(),
                format!(
                    "the strategy's source file `{}` is a directory",
                    file.display()
                ),
                "a directory, not a file",
            )
            .help =
                Some("`filePath` names the source file itself (`chase.lua`, `Chase.java`)".into());
            None
        } else {
            cx.error(
                v.span.clone(),
                format!(
                    "the strategy's source file `{}` does not exist",
                    file.display()
                ),
                "file not found",
            )
            .help = Some(
                "`filePath` is resolved relative to the directory of the application file".into(),
            );
            None
        }
    })
}

/// `RustStrategy`: `name`, the name a Rust behaviour was registered under (one token of
/// letters, digits, `_`, `-`, `.`, `:`). Whether a behaviour is registered under it is known
/// only to the program that runs the file, so an unknown name is refused at activation.
pub(super) fn native(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let kind = r.text(cx, "name").and_then(|v| {
        let name = v.value.trim();
        let ok = !name.is_empty()
            && name
                .chars()
                .all(|c| c.is_alphanumeric() || matches!(c, '_' | '-' | '.' | ':'));
        if ok {
            Some(name.to_owned())
        } else {
            cx.error(
                v.span.clone(),
                format!("invalid `name`: `{name}`"),
                "not a registered behaviour's name",
            )
            .help = Some(
                "a Rust behaviour's name is one word: letters, digits, `_`, `-`, `.` or `:`".into(),
            );
            None
        }
    });
    common(r, cx, kind.map(|name| BehaviourDeclKind::Native { name }))
}

impl Linker<'_, '_> {
    pub(super) fn dot(&mut self, d: DotDecl, role: &str) -> Option<Dot> {
        match d {
            DotDecl::Static(v) => Some(Dot::Static(v)),
            DotDecl::Entity(r) => self
                .resolve(&r, Want::Entity, role)
                .map(|h| Dot::Entity(handle(h))),
        }
    }

    pub(super) fn behaviour(&mut self, id: Spanned, b: BehaviourDecl) -> Option<Behaviour> {
        let controlled: Vec<Option<usize>> = b
            .controlled
            .iter()
            .map(|r| self.resolve(r, Want::Robot, "controlledRobot"))
            .collect();
        let referenced: Vec<Option<usize>> = b
            .referenced
            .iter()
            .map(|r| self.resolve(r, Want::Entity, "referencedEntity"))
            .collect();
        let kind = match b.kind {
            BehaviourDeclKind::Hold => Some(BehaviourKind::Hold),
            BehaviourDeclKind::Java { file } => Some(BehaviourKind::Java { file }),
            BehaviourDeclKind::Native { name } => Some(BehaviourKind::Native { name }),
            BehaviourDeclKind::Script {
                file,
                budget,
                memory_bytes,
            } => Some(BehaviourKind::Script {
                file,
                budget,
                memory_bytes,
            }),
            BehaviourDeclKind::Fields(fields) => {
                let mut out = Vec::new();
                let mut all = true;
                for f in fields {
                    let f = match f {
                        FieldDecl::Uniform { value } => Some(Field::Uniform { value }),
                        FieldDecl::Circle { center, window } => self
                            .dot(center, "dot id")
                            .map(|center| Field::Circle { center, window }),
                        FieldDecl::SemiPlane {
                            p1,
                            p2,
                            angle,
                            window,
                        } => {
                            let p1 = self.dot(p1, "dot id");
                            let p2 = self.dot(p2, "dot id");
                            match (p1, p2) {
                                (Some(p1), Some(p2)) => Some(Field::SemiPlane {
                                    p1,
                                    p2,
                                    angle,
                                    window,
                                }),
                                _ => None,
                            }
                        }
                    };
                    match f {
                        Some(f) => out.push(f),
                        None => all = false,
                    }
                }
                all.then_some(BehaviourKind::Fields(out))
            }
            BehaviourDeclKind::Waypoints {
                epsilon,
                laps,
                looping,
                speed,
                waypoints,
            } => {
                let dots: Vec<Option<Dot>> = waypoints
                    .into_iter()
                    .map(|w| self.dot(w, "waypoint id"))
                    .collect();
                dots.into_iter()
                    .collect::<Option<Vec<Dot>>>()
                    .map(|waypoints| {
                        BehaviourKind::Waypoints(Waypoints {
                            epsilon,
                            laps,
                            looping,
                            speed,
                            waypoints,
                        })
                    })
            }
        };
        Some(Behaviour {
            id: id.value,
            period: b.period,
            tick: b.tick,
            controlled: controlled
                .into_iter()
                .map(|h| h.map(handle))
                .collect::<Option<_>>()?,
            referenced: referenced
                .into_iter()
                .map(|h| h.map(handle))
                .collect::<Option<_>>()?,
            kind: kind?,
        })
    }
}
