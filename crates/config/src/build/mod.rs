//! Stage two: from the raw tree to a linked [`Application`], in the seed's order.
//!
//! First every element is created by the sub-loader its (element, `xsi:type`) pair selects in
//! [`KINDS`], giving declarations whose references are still id strings with spans; every id is
//! entered in one table (ids are unique across all kinds). Then the declarations are linked:
//! each reference is resolved to a typed handle, or reported with what it should have been.
//! Errors never stop a stage, so one run reports everything it can; an element that failed to
//! load still claims its id, so that references to it do not draw a second, confusing error.

mod behaviour;
mod entity;
mod sensor;
mod simulation;

use std::collections::HashMap;
use std::ops::Range;
use std::time::Duration;

use easyrobots_core::model::{
    Application, Behaviour, BehaviourKind, Controller, ControllerKind, Dot, Entity, EntityKind,
    Field, Fusion, PhysicalRobot, Prediction, Robot, Safety, Sensor, SensorKind, Simulation,
    Waypoints,
};

use crate::raw::{Element, Spanned};
use crate::reader::{did_you_mean, Cx, Reader};
use crate::values::{is_host, Bound};

pub(crate) use behaviour::{BehaviourDecl, BehaviourDeclKind, DotDecl, FieldDecl};
pub(crate) use entity::{EntityDecl, EntityDeclKind};
pub(crate) use sensor::{SensorDecl, SensorDeclKind};
pub(crate) use simulation::SimulationDecl;

/// The kinds of thing an id can name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Class {
    Controller,
    Entity,
    Sensor,
    Behaviour,
}

impl Class {
    fn noun(self) -> &'static str {
        match self {
            Class::Controller => "physical controller",
            Class::Entity => "entity",
            Class::Sensor => "sensor",
            Class::Behaviour => "strategy",
        }
    }
}

/// What a created element turned into, before linking.
pub(crate) enum Decl {
    Controller(ControllerKind),
    Entity(EntityDecl),
    Sensor(SensorDecl),
    Behaviour(BehaviourDecl),
    Simulation(SimulationDecl),
}

/// A sub-loader: reads one element of a known kind.
type LoadFn = fn(&mut Reader, &mut Cx) -> Option<Decl>;

/// One (element, `xsi:type`) pair the loader knows, and how to load it.
pub(crate) struct Kind {
    /// Element name.
    pub element: &'static str,
    /// `xsi:type`, or `None` for the element without one.
    pub type_name: Option<&'static str>,
    /// What its id names (`None`: the element has no id).
    pub class: Option<Class>,
    /// Whether it is a robot (an entity that can be commanded).
    pub robot: bool,
    /// Whether it is a measuring sensor (plain or global).
    pub measuring: bool,
    /// The sub-loader.
    pub load: LoadFn,
}

const fn kind(
    element: &'static str,
    type_name: Option<&'static str>,
    class: Option<Class>,
    load: LoadFn,
) -> Kind {
    Kind {
        element,
        type_name,
        class,
        robot: false,
        measuring: false,
        load,
    }
}

const fn robot(type_name: &'static str, load: LoadFn) -> Kind {
    Kind {
        robot: true,
        ..kind("entity", Some(type_name), Some(Class::Entity), load)
    }
}

const fn measuring(type_name: Option<&'static str>, load: LoadFn) -> Kind {
    Kind {
        measuring: true,
        ..kind("sensor", type_name, Some(Class::Sensor), load)
    }
}

/// Every top-level kind. A new kind is one line here plus its sub-loader.
pub(crate) static KINDS: &[Kind] = &[
    kind(
        "physicalController",
        Some("NXTController"),
        Some(Class::Controller),
        nxt_controller,
    ),
    kind(
        "entity",
        Some("Entity"),
        Some(Class::Entity),
        entity::object,
    ),
    kind(
        "entity",
        Some("GeneralEntity"),
        Some(Class::Entity),
        entity::general,
    ),
    robot("AbstractRobot", entity::abstract_robot),
    robot("OmnidirectionalRobot", entity::omnidirectional_robot),
    robot("BiWheeledRobot", entity::bi_wheeled_robot),
    measuring(None, sensor::plain),
    measuring(Some("AbstractSensor"), sensor::plain),
    measuring(Some("GlobalPositionSensor"), sensor::global),
    kind(
        "sensor",
        Some("SensorFusion"),
        Some(Class::Sensor),
        sensor::bare_fusion,
    ),
    kind(
        "sensor",
        Some("AverageSensorFusion"),
        Some(Class::Sensor),
        sensor::average_fusion,
    ),
    kind(
        "sensor",
        Some("FashionSensorFusion"),
        Some(Class::Sensor),
        sensor::fashion_fusion,
    ),
    kind(
        "sensor",
        Some("PredictionSensor"),
        Some(Class::Sensor),
        sensor::prediction,
    ),
    kind("strategy", None, Some(Class::Behaviour), behaviour::hold),
    kind(
        "strategy",
        Some("Strategy"),
        Some(Class::Behaviour),
        behaviour::hold,
    ),
    kind(
        "strategy",
        Some("PotentialFieldsStrategy"),
        Some(Class::Behaviour),
        behaviour::fields,
    ),
    kind(
        "strategy",
        Some("WaypointsStrategy"),
        Some(Class::Behaviour),
        behaviour::waypoints,
    ),
    kind(
        "strategy",
        Some("JavaStrategy"),
        Some(Class::Behaviour),
        behaviour::java,
    ),
    kind("simulation", None, None, simulation::simulation),
];

/// Finds the registered entry for `name` among `(name, value)` pairs, or reports the unknown
/// `xsi:type` with the known ones. Shared by the top-level kinds and nested typed elements
/// (fields, physical robots).
pub(crate) fn lookup_type<'t, T>(
    cx: &mut Cx,
    el: &Element,
    table: &'t [(&'static str, T)],
) -> Option<&'t T> {
    let known = table.iter().map(|(n, _)| *n);
    let Some(ty) = &el.xsi_type else {
        cx.error(
            el.name_span.clone(),
            format!("<{}> needs an `xsi:type`", el.name),
            "no xsi:type",
        )
        .help = Some(format!(
            "known types for <{}>: {}",
            el.name,
            known
                .map(|k| format!("`{k}`"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        return None;
    };
    if let Some((_, v)) = table.iter().find(|(n, _)| *n == ty.value.trim()) {
        return Some(v);
    }
    unknown_type(cx, el, ty, known);
    None
}

fn unknown_type<'a>(
    cx: &mut Cx,
    el: &Element,
    ty: &Spanned,
    known: impl Iterator<Item = &'a str> + Clone,
) {
    let list = known
        .clone()
        .map(|k| format!("`{k}`"))
        .collect::<Vec<_>>()
        .join(", ");
    let help = match crate::values::suggest(ty.value.trim(), known) {
        Some(s) => format!("did you mean `{s}`? known types for <{}>: {list}", el.name),
        None => format!("known types for <{}>: {list}", el.name),
    };
    cx.error(
        ty.span.clone(),
        format!("unknown type `{}` for <{}>", ty.value.trim(), el.name),
        "unknown xsi:type",
    )
    .help = Some(help);
}

/// An id in the table.
struct Symbol {
    class: Class,
    /// The `xsi:type` it was declared with (or a description for untyped kinds).
    type_name: &'static str,
    robot: bool,
    measuring: bool,
    /// The span of its `id` value.
    span: Range<usize>,
    /// Its handle index, if its element loaded.
    index: Option<usize>,
}

/// What a reference must name.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Want {
    Entity,
    Robot,
    Sensor,
    MeasuringSensor,
    Controller,
}

impl Want {
    fn class(self) -> Class {
        match self {
            Want::Entity | Want::Robot => Class::Entity,
            Want::Sensor | Want::MeasuringSensor => Class::Sensor,
            Want::Controller => Class::Controller,
        }
    }

    fn noun(self) -> &'static str {
        match self {
            Want::Robot => "robot",
            Want::MeasuringSensor => "measuring sensor",
            w => w.class().noun(),
        }
    }

    fn accepts(self, s: &Symbol) -> bool {
        s.class == self.class()
            && match self {
                Want::Robot => s.robot,
                Want::MeasuringSensor => s.measuring,
                _ => true,
            }
    }
}

/// Every top-level declaration, by class, in declaration order (the order of their handles).
#[derive(Default)]
struct Decls {
    controllers: Vec<(Spanned, ControllerKind)>,
    entities: Vec<(Spanned, EntityDecl)>,
    sensors: Vec<(Spanned, SensorDecl)>,
    behaviours: Vec<(Spanned, BehaviourDecl)>,
    simulation: Option<SimulationDecl>,
}

/// Builds the application from the raw root element, or leaves errors in `cx`.
pub(crate) fn build(cx: &mut Cx, root: &Element) -> Option<Application> {
    if root.name != "application" {
        cx.error(
            root.name_span.clone(),
            format!(
                "the root element must be <application>, not <{}>",
                root.name
            ),
            "expected <application>",
        );
        return None;
    }
    let mut r = Reader::new(root, cx);
    let name = r.text_opt("name").map(|n| n.value.clone());
    let defaults = Safety::default();
    let stale_after = r.duration_or(cx, "staleAfter", defaults.stale_after, true);
    let command_timeout = r.duration_or(cx, "commandTimeout", defaults.command_timeout, true);
    // Children are dispatched through KINDS below, not through the reader.
    let unknown: Vec<&Element> = root
        .children
        .iter()
        .filter(|c| {
            !KINDS
                .iter()
                .any(|k| k.element.eq_ignore_ascii_case(&c.name))
        })
        .collect();
    for c in unknown {
        let mut names: Vec<&str> = KINDS.iter().map(|k| k.element).collect();
        names.dedup();
        cx.error(
            c.name_span.clone(),
            format!("unknown element <{}>", c.name),
            "not an application element",
        )
        .help = Some(did_you_mean(&c.name, names, "element"));
    }
    r.finish_attributes_only(cx);

    let mut symbols: HashMap<String, Symbol> = HashMap::new();
    let mut decls = Decls::default();
    let mut simulation_span: Option<Range<usize>> = None;
    for el in &root.children {
        let Some(k) = select_kind(cx, el) else {
            // A known element of an unknown type still claims its id, so that references to
            // it are not reported a second time.
            let class = KINDS
                .iter()
                .find(|k| k.element.eq_ignore_ascii_case(&el.name))
                .and_then(|k| k.class);
            let id = el.attrs.iter().find(|a| a.name.eq_ignore_ascii_case("id"));
            if let (Some(class), Some(id)) = (class, id) {
                let id = Spanned {
                    value: id.value.value.trim().to_owned(),
                    span: id.value.span.clone(),
                };
                declare(cx, &mut symbols, &id, class, &UNKNOWN);
            }
            continue;
        };
        let mut r = Reader::new(el, cx);
        let id = match k.class {
            Some(class) => {
                let id = r.id(cx, "id");
                if let Some(id) = &id {
                    declare(cx, &mut symbols, id, class, k);
                }
                id
            }
            None => None,
        };
        if k.class.is_none() {
            // The simulation: at most one, whether or not the first one loads.
            if let Some(first) = &simulation_span {
                cx.error(
                    el.name_span.clone(),
                    "only one <simulation> is allowed",
                    "second <simulation>",
                )
                .related
                .push((first.clone(), "first <simulation> here".into()));
            } else {
                simulation_span = Some(el.name_span.clone());
            }
        }
        let decl = (k.load)(&mut r, cx);
        r.finish(cx);
        let Some(decl) = decl else { continue };
        if let Decl::Simulation(s) = decl {
            if decls.simulation.is_none() && simulation_span.as_ref() == Some(&el.name_span) {
                decls.simulation = Some(s);
            }
            continue;
        }
        let Some(id) = id else { continue };
        // Only the first element with an id owns it; a duplicate was reported by `declare`.
        let sym = symbols.get_mut(&id.value).expect("declared above");
        if sym.span != id.span {
            continue;
        }
        sym.index = Some(match decl {
            Decl::Controller(c) => push(&mut decls.controllers, id, c),
            Decl::Entity(e) => push(&mut decls.entities, id, e),
            Decl::Sensor(s) => push(&mut decls.sensors, id, s),
            Decl::Behaviour(b) => push(&mut decls.behaviours, id, b),
            Decl::Simulation(_) => unreachable!("handled above"),
        });
    }

    let refs = std::mem::take(&mut cx.refs);
    let mut linker = Linker {
        cx,
        symbols: &symbols,
        seen: Default::default(),
    };
    let app = linker.link(decls);
    // References inside elements that failed to load are still worth reporting.
    for (r, want, role) in &refs {
        if !linker.seen.contains(&r.span.start) {
            linker.resolve(r, *want, role);
        }
    }
    if linker.cx.has_errors() {
        return None;
    }
    Some(Application {
        name,
        safety: Safety {
            stale_after: stale_after?,
            command_timeout: command_timeout?,
        },
        ..app
    })
}

fn push<T>(list: &mut Vec<(Spanned, T)>, id: Spanned, item: T) -> usize {
    list.push((id, item));
    list.len() - 1
}

/// The registered kind of a top-level element, or an error saying why there is none.
fn select_kind(cx: &mut Cx, el: &Element) -> Option<&'static Kind> {
    let candidates: Vec<&'static Kind> = KINDS
        .iter()
        .filter(|k| k.element.eq_ignore_ascii_case(&el.name))
        .collect();
    if candidates.is_empty() {
        return None; // reported with the root's children
    }
    let ty = el.xsi_type.as_ref().map(|t| t.value.trim());
    if let Some(k) = candidates.iter().find(|k| k.type_name == ty) {
        return Some(k);
    }
    let known = candidates.iter().filter_map(|k| k.type_name);
    match &el.xsi_type {
        None => {
            let list = known
                .map(|k| format!("`{k}`"))
                .collect::<Vec<_>>()
                .join(", ");
            cx.error(
                el.name_span.clone(),
                format!("<{}> needs an `xsi:type`", el.name),
                "no xsi:type",
            )
            .help = Some(format!("known types for <{}>: {list}", el.name));
        }
        Some(t) => unknown_type(cx, el, t, known),
    }
    None
}

/// Stands for an element whose type is unknown: it is whatever a reference wants.
static UNKNOWN: Kind = Kind {
    robot: true,
    measuring: true,
    ..kind("", Some("unknown type"), None, |_, _| None)
};

/// Enters an id in the table, reporting a duplicate at the second definition.
fn declare(
    cx: &mut Cx,
    symbols: &mut HashMap<String, Symbol>,
    id: &Spanned,
    class: Class,
    k: &Kind,
) {
    if let Some(first) = symbols.get(&id.value) {
        cx.error(
            id.span.clone(),
            format!("duplicate id `{}`", id.value),
            format!(
                "{} {} with this id is already defined",
                article(first.class.noun()),
                first.class.noun()
            ),
        )
        .related
        .push((first.span.clone(), "first defined here".into()));
        cx.diagnostics.last_mut().expect("just pushed").help =
            Some("ids are unique across all entities, sensors, strategies and controllers".into());
        return;
    }
    let type_name = k.type_name.unwrap_or(match class {
        Class::Sensor => "plain sensor",
        _ => "Strategy",
    });
    symbols.insert(
        id.value.clone(),
        Symbol {
            class,
            type_name,
            robot: k.robot,
            measuring: k.measuring,
            span: id.span.clone(),
            index: None,
        },
    );
}

fn nxt_controller(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let host = r.text(cx, "ipServer");
    if let Some(h) = host {
        if !is_host(h.value.trim()) {
            cx.error(
                h.span.clone(),
                format!("invalid `ipServer`: `{}`", h.value),
                "not an IP address or host name",
            )
            .help = Some(
                "write an address such as `127.0.0.1` or a host name such as `comm-server.local`"
                    .into(),
            );
        }
    }
    let port = r.number(cx, "portServer", Bound::Finite);
    let port = port.and_then(|p| {
        if p.fract() == 0.0 && (1.0..=65535.0).contains(&p) {
            Some(p as u16)
        } else {
            let v = r.text_opt("portServer").expect("just read");
            cx.error(
                v.span.clone(),
                format!("invalid `portServer`: `{}`", v.value.trim()),
                "not a port number",
            )
            .help = Some("a port is a whole number from 1 to 65535".into());
            None
        }
    });
    let period = r.duration_or(cx, "period", NXT_DEFAULT_PERIOD, true);
    let host = host.filter(|h| is_host(h.value.trim()))?;
    Some(Decl::Controller(ControllerKind::Nxt {
        host: host.value.trim().to_owned(),
        port: port?,
        period: period?,
    }))
}

/// How often an `NXTController` sends wheel speeds when its `period` is not given: 20 Hz,
/// about what a Bluetooth link to a few bricks sustains.
pub(crate) const NXT_DEFAULT_PERIOD: Duration = Duration::from_millis(50);

/// Resolves references, reporting those that name nothing or the wrong kind of thing.
struct Linker<'c, 's> {
    cx: &'c mut Cx<'s>,
    symbols: &'c HashMap<String, Symbol>,
    /// Starts of the reference spans already resolved, so each is reported at most once.
    seen: std::collections::HashSet<usize>,
}

impl Linker<'_, '_> {
    /// The handle index `r` names, if it names something of the wanted kind that loaded.
    fn resolve(&mut self, r: &Spanned, want: Want, role: &str) -> Option<usize> {
        self.seen.insert(r.span.start);
        let role = describe_role(role);
        let fitting = || {
            self.symbols
                .iter()
                .filter(|(_, s)| want.accepts(s))
                .map(|(id, _)| id.as_str())
        };
        let Some(sym) = self.symbols.get(&r.value) else {
            let mut known: Vec<&str> = fitting().collect();
            known.sort_unstable();
            let help = match crate::values::suggest(&r.value, known.iter().copied()) {
                Some(s) => format!("did you mean `{s}`?"),
                None if known.is_empty() => format!("this file defines no {}s", want.noun()),
                None => format!("defined {}s: {}", want.noun(), list(&known)),
            };
            self.cx
                .error(
                    r.span.clone(),
                    format!("{role} names `{}`, which is not defined", r.value),
                    format!("no {} has this id", want.noun()),
                )
                .help = Some(help);
            return None;
        };
        if !want.accepts(sym) {
            let what = format!(
                "{} {} of type `{}`",
                article(sym.class.noun()),
                sym.class.noun(),
                sym.type_name
            );
            let mut known: Vec<&str> = fitting().collect();
            known.sort_unstable();
            let reason = match want {
                Want::Robot => "a robot (AbstractRobot, OmnidirectionalRobot or BiWheeledRobot)".to_owned(),
                Want::MeasuringSensor => {
                    "a measuring sensor (a plain sensor or a GlobalPositionSensor); fusions and predictors compute from other sensors".to_owned()
                }
                w => format!("{} {}", article(w.noun()), w.noun()),
            };
            let mut help = format!("{role} must name {reason}");
            if let Some(s) = crate::values::suggest(&r.value, known.iter().copied()) {
                help.push_str(&format!("; did you mean `{s}`?"));
            }
            let d = self.cx.error(
                r.span.clone(),
                format!(
                    "`{}` is {what}, not {} {}",
                    r.value,
                    article(want.noun()),
                    want.noun()
                ),
                format!("expected {} {}", article(want.noun()), want.noun()),
            );
            d.help = Some(help);
            d.related
                .push((sym.span.clone(), format!("`{}` is defined here", r.value)));
            return None;
        }
        sym.index
    }

    /// Links every declaration. Whatever fails to resolve is left out and reported; the caller
    /// discards the result when anything was reported.
    fn link(&mut self, decls: Decls) -> Application {
        let mut app = Application::default();
        for (id, kind) in decls.controllers {
            app.controllers.insert(Controller { id: id.value, kind });
        }
        for (id, e) in decls.entities {
            if let Some(e) = self.entity(id, e) {
                app.entities.insert(e);
            }
        }
        let mut sensor_refs: Vec<Vec<(usize, Range<usize>)>> = Vec::new();
        for (id, s) in decls.sensors {
            let edges = s.sensor_refs().filter_map(|r| {
                let sym = self.symbols.get(&r.value)?;
                let index = sym.index.filter(|_| sym.class == Class::Sensor)?;
                Some((index, r.span.clone()))
            });
            sensor_refs.push(edges.collect());
            if let Some(s) = self.sensor(id, s) {
                app.sensors.insert(s);
            }
        }
        self.cycles(&sensor_refs);
        for (id, b) in decls.behaviours {
            if let Some(b) = self.behaviour(id, b) {
                app.behaviours.insert(b);
            }
        }
        app.simulation = decls.simulation.and_then(|s| self.simulation(s));
        app
    }

    fn entity(&mut self, id: Spanned, e: EntityDecl) -> Option<Entity> {
        let sensor = self.resolve(&e.position, Want::Sensor, "positionId");
        let kind = match e.kind {
            EntityDeclKind::Object { general } => Some(EntityKind::Object { general }),
            EntityDeclKind::Robot {
                drive,
                limits,
                physical,
            } => {
                let physical = match physical {
                    None => Some(None),
                    Some((mac, controller)) => self
                        .resolve(&controller, Want::Controller, "physicalControllerId")
                        .map(|c| {
                            Some(PhysicalRobot::Nxt {
                                mac,
                                controller: handle(c),
                            })
                        }),
                };
                physical.map(|physical| {
                    EntityKind::Robot(Robot {
                        drive,
                        limits,
                        physical,
                    })
                })
            }
        };
        Some(Entity {
            id: id.value,
            sensor: handle(sensor?),
            kind: kind?,
        })
    }

    fn sensor(&mut self, id: Spanned, s: SensorDecl) -> Option<Sensor> {
        let kind = match s.kind {
            SensorDeclKind::Plain => Some(SensorKind::Plain),
            SensorDeclKind::Global(g) => Some(SensorKind::Global(g)),
            SensorDeclKind::Fusion {
                managed,
                fused,
                method,
                bare,
            } => {
                let managed = self.resolve(&managed, Want::Entity, "managedEntityId");
                let mut handles = Vec::new();
                let mut all = true;
                for f in &fused {
                    if f.value == id.value {
                        let d = self.cx.error(
                            f.span.clone(),
                            format!("sensor fusion `{}` fuses itself", id.value),
                            "this is the fusion's own id",
                        );
                        d.help = Some("a fusion combines other sensors; remove this entry".into());
                        d.related
                            .push((id.span.clone(), "the fusion is defined here".into()));
                        all = false;
                        continue;
                    }
                    match self.resolve(f, Want::Sensor, "fusionedSensorId") {
                        Some(h) => handles.push(handle(h)),
                        None => all = false,
                    }
                }
                match (managed, all) {
                    (Some(m), true) => Some(SensorKind::Fusion(Fusion {
                        managed: handle(m),
                        fused: handles,
                        method,
                        bare,
                    })),
                    _ => None,
                }
            }
            SensorDeclKind::Prediction { managed, reference } => {
                let managed = self.resolve(&managed, Want::Entity, "managedEntityId");
                let reference = match &reference {
                    None => Some(None),
                    Some(r) if r.value == id.value => {
                        self.cx
                            .error(
                                r.span.clone(),
                                format!("predictor `{}` references itself", id.value),
                                "this is the predictor's own id",
                            )
                            .help = Some("`referenceSensorId` names the sensor whose measurements the prediction starts from; name another sensor or leave it out".into());
                        None
                    }
                    Some(r) => self
                        .resolve(r, Want::Sensor, "referenceSensorId")
                        .map(|h| Some(handle(h))),
                };
                Some(SensorKind::Prediction(Prediction {
                    managed: handle(managed?),
                    reference: reference?,
                }))
            }
        };
        Some(Sensor {
            id: id.value,
            confidence: s.confidence,
            period: s.period,
            kind: kind?,
        })
    }

    /// Reports every cycle among sensors (fusion → fused, predictor → reference), once each,
    /// at the reference that closes it.
    fn cycles(&mut self, edges: &[Vec<(usize, Range<usize>)>]) {
        #[derive(Clone, Copy, PartialEq)]
        enum Mark {
            New,
            Open,
            Done,
        }
        let n = edges.len();
        let mut mark = vec![Mark::New; n];
        let names: Vec<&str> = {
            let mut v = vec![""; n];
            for (id, s) in self.symbols {
                if s.class == Class::Sensor {
                    if let Some(i) = s.index.filter(|&i| i < n) {
                        v[i] = id.as_str();
                    }
                }
            }
            v
        };
        for start in 0..n {
            if mark[start] != Mark::New {
                continue;
            }
            // Iterative depth-first search: (node, next edge to look at), plus the path.
            let mut stack: Vec<(usize, usize)> = vec![(start, 0)];
            mark[start] = Mark::Open;
            while let Some(&mut (node, ref mut next)) = stack.last_mut() {
                let Some((to, span)) = edges[node].get(*next) else {
                    mark[node] = Mark::Done;
                    stack.pop();
                    continue;
                };
                *next += 1;
                let to = *to;
                if to >= n || to == node {
                    continue; // self-references are reported by the sensor itself
                }
                match mark[to] {
                    Mark::New => {
                        mark[to] = Mark::Open;
                        stack.push((to, 0));
                    }
                    Mark::Open => {
                        let from = stack.iter().position(|(s, _)| *s == to).unwrap_or(0);
                        let mut path: Vec<&str> =
                            stack[from..].iter().map(|(s, _)| names[*s]).collect();
                        path.push(names[to]);
                        let chain = path
                            .iter()
                            .map(|p| format!("`{p}`"))
                            .collect::<Vec<_>>()
                            .join(" -> ");
                        self.cx
                            .error(
                                span.clone(),
                                format!("sensor cycle: {chain}"),
                                format!("`{}` leads back to `{}`", names[node], names[to]),
                            )
                            .help = Some("a fusion or predictor cannot depend, directly or through others, on itself; break the cycle by removing one of these references".into());
                    }
                    Mark::Done => {}
                }
            }
        }
    }

    fn dot(&mut self, d: DotDecl, role: &str) -> Option<Dot> {
        match d {
            DotDecl::Static(v) => Some(Dot::Static(v)),
            DotDecl::Entity(r) => self
                .resolve(&r, Want::Entity, role)
                .map(|h| Dot::Entity(handle(h))),
        }
    }

    fn behaviour(&mut self, id: Spanned, b: BehaviourDecl) -> Option<Behaviour> {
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

    fn simulation(&mut self, s: SimulationDecl) -> Option<Simulation> {
        let mut ok = true;
        let mut places = Vec::new();
        let mut placed: HashMap<usize, Range<usize>> = HashMap::new();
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
            places.push(easyrobots_core::model::Place {
                entity: handle(h),
                pose: p.pose,
                radius_m: p.radius_m,
            });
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
            vision.push(easyrobots_core::model::VisionNoise {
                sensor: handle(h),
                noise_m: v.noise_m,
                angle_noise_rad: v.angle_noise_rad,
                latency: v.latency,
                drop_rate: v.drop_rate,
            });
        }
        ok.then_some(Simulation {
            seed: s.seed,
            field_length: s.field_length,
            field_width: s.field_width,
            places,
            vision,
        })
    }
}

fn handle<T>(index: usize) -> easyrobots_core::model::Handle<T> {
    easyrobots_core::model::Handle::from_index(index)
}

/// How the place a reference was written reads in a message: an attribute in backticks, a
/// child element in angle brackets.
fn describe_role(role: &str) -> String {
    match role {
        "controlledRobot" | "referencedEntity" | "fusionedSensorId" | "fusedSensorId" => {
            format!("<{role}>")
        }
        "dot id" => "the <id> of a <dot>".into(),
        "waypoint id" => "the <id> of a <waypoint>".into(),
        _ => format!("`{role}`"),
    }
}

/// "a" or "an" for a noun.
fn article(noun: &str) -> &'static str {
    if noun.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    }
}

fn list(ids: &[&str]) -> String {
    const MAX: usize = 8;
    let mut s = ids
        .iter()
        .take(MAX)
        .map(|i| format!("`{i}`"))
        .collect::<Vec<_>>()
        .join(", ");
    if ids.len() > MAX {
        s.push_str(&format!(" and {} more", ids.len() - MAX));
    }
    s
}
