//! What every kind shares for linking: the table of ids, what a reference must name, and the
//! linker's `resolve`, which turns an id into a handle or reports why it cannot.

use std::collections::{HashMap, HashSet};
use std::ops::Range;

use easyrobots_core::text::closest;

use super::Kind;
use crate::raw::{Element, Spanned, XsiProblemKind, XSI, XSI_ACCEPTED};
use crate::reader::Cx;

/// The kinds of thing an id can name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Class {
    Controller,
    Entity,
    Sensor,
    Behaviour,
}

impl Class {
    /// The word a user reads: the file format's, so a behaviour is a "strategy".
    pub fn noun(self) -> &'static str {
        match self {
            Class::Controller => "physical controller",
            Class::Entity => "entity",
            Class::Sensor => "sensor",
            Class::Behaviour => "strategy",
        }
    }
}

/// An id in the table.
pub(super) struct Symbol {
    pub class: Class,
    /// The `xsi:type` it was declared with (or a description for untyped kinds).
    pub type_name: &'static str,
    pub robot: bool,
    pub measuring: bool,
    /// The span of its `id` value.
    pub span: Range<usize>,
    /// Its handle index, if its element loaded.
    pub index: Option<usize>,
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

/// Enters an id in the table, reporting a duplicate at the second definition.
pub(super) fn declare(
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

/// Resolves references, reporting those that name nothing or the wrong kind of thing.
pub(super) struct Linker<'c, 's> {
    pub cx: &'c mut Cx<'s>,
    pub symbols: &'c HashMap<String, Symbol>,
    /// Starts of the reference spans already resolved, so each is reported at most once.
    pub seen: HashSet<usize>,
}

impl Linker<'_, '_> {
    /// The handle index `r` names, if it names something of the wanted kind that loaded.
    pub fn resolve(&mut self, r: &Spanned, want: Want, role: &str) -> Option<usize> {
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
            let help = match closest(&r.value, known.iter().copied()) {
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
            if let Some(s) = closest(&r.value, known.iter().copied()) {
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
}
/// Finds the registered entry for `name` among `(name, value)` pairs, or reports the unknown
/// `xsi:type` with the known ones. Shared by the top-level kinds and nested typed elements
/// (fields, physical robots). On `None` the caller leaves the element unchecked: its
/// attributes and children cannot be checked against a kind that is not known.
pub(crate) fn lookup_type<'t, T>(
    cx: &mut Cx,
    el: &Element,
    table: &'t [(&'static str, T)],
) -> Option<&'t T> {
    if el.type_broken {
        return None; // reported by `report_xsi_problems`
    }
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

pub(super) fn unknown_type<'a>(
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
    let help = match closest(ty.value.trim(), known) {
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

/// Reports, everywhere in the tree, the attributes that are misspelt or misplaced XSI ones: an
/// unknown `xsi:` name, a second `xsi:type`, a `type` outside the XSI namespace.
pub(super) fn report_xsi_problems(cx: &mut Cx, el: &Element) {
    for p in &el.xsi_problems {
        let prefix = p.prefix.as_deref().unwrap_or("xsi");
        let unknown = format!("unknown attribute `{}` on <{}>", p.qname, el.name);
        match &p.kind {
            XsiProblemKind::Unknown => {
                let help = if p.local.eq_ignore_ascii_case("nil") {
                    format!(
                        "no element of an application file can be nil: remove `{}`",
                        p.qname
                    )
                } else {
                    match closest(&p.local, XSI_ACCEPTED.iter().copied()) {
                        Some(s) => format!("did you mean `{prefix}:{s}`?"),
                        None => format!(
                            "the XSI attributes read here are `{prefix}:type`, and `{prefix}:schemaLocation` and `{prefix}:noNamespaceSchemaLocation`, which are ignored"
                        ),
                    }
                };
                cx.error(p.span.clone(), unknown, "unknown attribute").help = Some(help);
            }
            XsiProblemKind::Twice(first) => {
                cx.error(
                    p.span.clone(),
                    format!("attribute `{}` is given twice on <{}>", p.qname, el.name),
                    "second definition",
                )
                .related
                .push((first.clone(), "first given here".into()));
            }
            XsiProblemKind::ForeignType(None) => {
                cx.error(p.span.clone(), unknown, "unknown attribute").help = Some(format!(
                    "an element's kind is its `xsi:type`, with xmlns:xsi=\"{XSI}\" declared on <application>"
                ));
            }
            XsiProblemKind::ForeignType(Some(uri)) => {
                cx.error(
                    p.span.clone(),
                    format!("{unknown}: `{prefix}` is not bound to the XSI namespace"),
                    "not the XSI type attribute",
                )
                .help = Some(format!(
                    "`{prefix}` is bound to \"{uri}\"; an element's kind is read from `type` in the namespace \"{XSI}\": declare xmlns:{prefix}=\"{XSI}\""
                ));
            }
        }
    }
    for c in &el.children {
        report_xsi_problems(cx, c);
    }
}

pub(super) fn handle<T>(index: usize) -> easyrobots_core::model::Handle<T> {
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
pub(super) fn article(noun: &str) -> &'static str {
    if noun.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    }
}

fn list(ids: &[&str]) -> String {
    easyrobots_core::text::list(ids.iter().map(|i| format!("`{i}`")), 8)
}
