//! Stage two: from the raw tree to a linked [`Application`], in the seed's order.
//!
//! First every element is created by the sub-loader its (element, `xsi:type`) pair selects in
//! [`KINDS`], giving declarations whose references are still id strings with spans; every id is
//! entered in one table (ids are unique across all kinds). Then the declarations are linked:
//! each reference is resolved to a typed handle, or reported with what it should have been.
//! Errors never stop a stage, so one run reports everything it can; an element that failed to
//! load still claims its id, so that references to it do not draw a second, confusing error.
//!
//! One module per element kind holds both its reading and its linking (`entity`, `sensor`,
//! `behaviour`, `controller`, `simulation`, and `application` for the root); `link` holds what
//! they share: the id table and reference resolution.

mod application;
mod behaviour;
mod controller;
mod entity;
mod link;
mod sensor;
mod simulation;

use std::collections::HashMap;
use std::ops::Range;

use easyrobots_core::model::{Application, Controller, ControllerKind};

use crate::raw::{Element, Spanned};
use crate::reader::{Cx, Reader};

pub(crate) use behaviour::BehaviourDecl;
pub(crate) use entity::EntityDecl;
use link::{declare, report_xsi_problems, unknown_type, Linker, Symbol};
pub(crate) use link::{lookup_type, Class, Want};
pub(crate) use sensor::SensorDecl;
pub(crate) use simulation::SimulationDecl;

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
        controller::nxt_controller,
    ),
    kind(
        "physicalController",
        Some("GrSimController"),
        Some(Class::Controller),
        controller::grsim_controller,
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
    measuring(Some("SslVisionClient"), sensor::ssl_vision),
    measuring(Some("DoraemonClient"), sensor::doraemon),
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
        sensor::first_fresh_fusion,
    ),
    kind(
        "sensor",
        Some("KalmanSensorFusion"),
        Some(Class::Sensor),
        sensor::kalman_fusion,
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
    kind(
        "strategy",
        Some("RustStrategy"),
        Some(Class::Behaviour),
        behaviour::native,
    ),
    kind(
        "strategy",
        Some("ScriptStrategy"),
        Some(Class::Behaviour),
        behaviour::script,
    ),
    kind("simulation", None, None, simulation::simulation),
];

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
    report_xsi_problems(cx, root);
    let root_decl = application::root(cx, root);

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
    linker.untracked(&app);
    if simulation_span.is_none() {
        // Without a <simulation>, `sim` uses the default field; say so if it is too small.
        let field = easyrobots_core::model::Simulation::default();
        if let Some((count, area)) = simulation::crowded(&app, &field) {
            linker
                .cx
                .warning(
                    root.name_span.clone(),
                    format!(
                        "in simulation, the default {} × {} m field is too small for {}",
                        field.field_length,
                        field.field_width,
                        easyrobots_core::text::plural(count, "body")
                    ),
                    format!(
                        "{} m² of bodies",
                        easyrobots_core::text::significant(area, 4)
                    ),
                )
                .help = Some(
                "add <simulation fieldLength=\"…\" fieldWidth=\"…\"> with room for every body"
                    .into(),
            );
        }
    }
    Some(Application {
        name: root_decl.name,
        safety: root_decl.safety?,
        ..app
    })
}

fn push<T>(list: &mut Vec<(Spanned, T)>, id: Spanned, item: T) -> usize {
    list.push((id, item));
    list.len() - 1
}

/// The registered kind of a top-level element, or an error saying why there is none. An element
/// without one is left unchecked: a kind that is not known says nothing of its attributes and
/// children, and guessing would bury the one real error under false ones.
fn select_kind(cx: &mut Cx, el: &Element) -> Option<&'static Kind> {
    let candidates: Vec<&'static Kind> = KINDS
        .iter()
        .filter(|k| k.element.eq_ignore_ascii_case(&el.name))
        .collect();
    if candidates.is_empty() {
        return None; // reported with the root's children
    }
    if el.type_broken {
        return None; // reported by `report_xsi_problems`; the element cannot be checked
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

impl Linker<'_, '_> {
    /// Links every declaration. Whatever fails to resolve is left out and reported; the caller
    /// discards the result when anything was reported.
    fn link(&mut self, decls: Decls) -> Application {
        let mut app = Application::default();
        self.grsim_conflicts(&decls.entities, &decls.controllers);
        for (id, kind) in decls.controllers {
            app.controllers.insert(Controller { id: id.value, kind });
        }
        let declared = decls.entities.len();
        for (id, e) in decls.entities {
            if let Some(e) = self.entity(id, e) {
                app.entities.insert(e);
            }
        }
        // Handles are positions in declaration order, so they hold only if every entity linked.
        let entities_linked = app.entities.len() == declared;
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
        app.simulation = decls
            .simulation
            .and_then(|s| self.simulation(s, entities_linked.then_some(&app)));
        app
    }
}
