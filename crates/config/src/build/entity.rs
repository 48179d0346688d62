//! `<entity>`: tracked objects and the robot kinds, with their wheels, limits and physical
//! robot, read and linked. Wheel sets are checked here, at load, by building their kinematics.

use easyrobots_core::kinematics::{Differential, Drive, KinematicsError, Omni, Wheel};
use easyrobots_core::model::{Entity, EntityKind, Limits, MacAddress, PhysicalRobot, Robot};
use easyrobots_core::text::plural;
use easyrobots_core::Twist;

use super::link::{handle, Linker};
use super::{lookup_type, Decl, Want};
use crate::raw::{Element, Spanned};
use crate::reader::{parse_number, Cx, Reader};
use crate::values::Bound;

/// An entity before linking.
pub(crate) struct EntityDecl {
    /// `positionId`.
    pub position: Spanned,
    pub kind: EntityDeclKind,
}

// A robot's drive is much larger than an object's flag; declarations are few and short-lived.
#[allow(clippy::large_enum_variant)]
pub(crate) enum EntityDeclKind {
    Object {
        general: bool,
    },
    Robot {
        drive: Drive,
        limits: Limits,
        /// MAC and `physicalControllerId` of an `NXTRobot`.
        physical: Option<(MacAddress, Spanned)>,
    },
}

pub(super) fn object(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    simple(r, cx, false)
}

pub(super) fn general(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    simple(r, cx, true)
}

fn simple(r: &mut Reader, cx: &mut Cx, general: bool) -> Option<Decl> {
    let position = r.reference(cx, "positionId", Want::Sensor)?;
    Some(Decl::Entity(EntityDecl {
        position,
        kind: EntityDeclKind::Object { general },
    }))
}

/// Whether a robot kind may have no wheels (then it is holonomic).
#[derive(Clone, Copy, PartialEq)]
enum Wheels {
    Optional,
    Required,
}

pub(super) fn abstract_robot(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    wheeled(r, cx, Wheels::Optional)
}

pub(super) fn omnidirectional_robot(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    wheeled(r, cx, Wheels::Required)
}

fn wheeled(r: &mut Reader, cx: &mut Cx, need: Wheels) -> Option<Decl> {
    let position = r.reference(cx, "positionId", Want::Sensor);
    let limits = limits(r, cx);
    let physical = physical(r, cx);
    let wheel_elements = r.children("wheel");
    let wheels: Vec<Option<Wheel>> = wheel_elements.iter().map(|w| wheel(w, cx)).collect();
    let wheels: Option<Vec<Wheel>> = wheels.into_iter().collect();
    let drive = wheels.and_then(|wheels| {
        if wheels.is_empty() && need == Wheels::Optional {
            return Some(Drive::Holonomic);
        }
        drive(r, cx, &wheel_elements, wheels)
    });
    Some(Decl::Entity(EntityDecl {
        position: position?,
        kind: EntityDeclKind::Robot {
            drive: drive?,
            limits: limits?,
            physical: physical?,
        },
    }))
}

/// Builds the omnidirectional kinematics, reporting a wheel set that cannot drive the robot.
fn drive(r: &Reader, cx: &mut Cx, elements: &[&Element], wheels: Vec<Wheel>) -> Option<Drive> {
    let name = robot_name(r);
    // Reject geometry whose matrix would overflow before the rank check sees it.
    // (Rollers along the axle are left to `Omni::new`, which names them.)
    for (i, (w, el)) in wheels.iter().zip(elements).enumerate() {
        let k = 1.0 / (w.radius_m * w.alpha.sin());
        let tame = |x: f64| x.is_finite() && x.abs() < 1e12;
        if !(tame(k) && tame(k * w.d_m))
            && w.alpha.sin().abs() >= easyrobots_core::kinematics::MIN_SIN_ALPHA
        {
            cx.error(
                el.name_span.clone(),
                format!("wheel {} of robot `{name}` is out of range", i + 1),
                "radius too small or d too large",
            )
            .help =
                Some("wheel radius and d are in metres, e.g. radius=\"0.032\" d=\"0.05\"".into());
            return None;
        }
    }
    match Omni::new(wheels) {
        Ok(o) => Some(Drive::Omni(o)),
        Err(KinematicsError::TooFewWheels(n)) => {
            let span = elements.first().map_or(r.here(), |w| w.name_span.clone());
            let d = cx.error(
                span,
                format!(
                    "robot `{name}` has {}; an omnidirectional robot needs at least 3",
                    plural(n, "wheel")
                ),
                format!("only {} declared", plural(n, "wheel")),
            );
            d.help = Some(
                if r.el
                    .xsi_type
                    .as_ref()
                    .is_some_and(|t| t.value.trim() == "AbstractRobot")
                {
                    "declare 3 or more <wheel>s, none (a holonomic robot), or use BiWheeledRobot for differential drive".into()
                } else {
                    "declare 3 or more <wheel>s, or use BiWheeledRobot for differential drive"
                        .into()
                },
            );
            None
        }
        Err(KinematicsError::RollersAlongAxle { index, sin_alpha }) => {
            let el = elements[index];
            let span = el
                .attrs
                .iter()
                .find(|a| a.name.eq_ignore_ascii_case("alpha"))
                .map_or(el.name_span.clone(), |a| a.value.span.clone());
            cx.error(
                span,
                format!(
                    "wheel {} of robot `{name}` cannot drive: its rollers are parallel to its axle",
                    index + 1
                ),
                format!("sin(alpha) = {sin_alpha:.3}"),
            )
            .help = Some("alpha is the angle between the rollers' axis and the axle, in radians: 1.5708 (pi/2) for omni wheels, +-0.7854 (pi/4) for mecanum wheels".into());
            None
        }
        Err(KinematicsError::RankDeficient { rank }) => {
            let span =
                r.el.attrs
                    .iter()
                    .find(|a| a.name.eq_ignore_ascii_case("id"))
                    .map_or(r.here(), |a| a.value.span.clone());
            let d = cx.error(
                span,
                format!("robot `{name}` cannot move in every direction: its wheel Jacobian has rank {rank} < 3"),
                "these wheels cannot produce every (vx, vy, omega)",
            );
            d.help = Some("check each wheel's beta, gamma and alpha; mecanum wheels must alternate the sign of alpha (+0.7854, -0.7854, ...)".into());
            if let Some(first) = elements.first() {
                d.related
                    .push((first.name_span.clone(), "wheels declared from here".into()));
            }
            None
        }
    }
}

pub(super) fn bi_wheeled_robot(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let position = r.reference(cx, "positionId", Want::Sensor);
    let track = r.number(cx, "robotRadius", Bound::BODY);
    let wheel = r.number(cx, "robotWheelRadius", Bound::BODY);
    let limits = limits(r, cx);
    let physical = physical(r, cx);
    Some(Decl::Entity(EntityDecl {
        position: position?,
        kind: EntityDeclKind::Robot {
            drive: Drive::Differential(Differential {
                track_radius_m: track?,
                wheel_radius_m: wheel?,
            }),
            limits: limits?,
            physical: physical?,
        },
    }))
}

fn robot_name(r: &Reader) -> String {
    r.el.attrs
        .iter()
        .find(|a| a.name.eq_ignore_ascii_case("id"))
        .map_or_else(|| "?".to_owned(), |a| a.value.value.trim().to_owned())
}

/// `maxwheelrotation` and the `<maxspeed>` triple.
fn limits(r: &mut Reader, cx: &mut Cx) -> Option<Limits> {
    let rim = r.number_or(cx, "maxwheelrotation", Bound::SPEED, 0.0);
    let texts = r.text_children(cx, "maxspeed");
    // vx and vy are speeds; the third is omega.
    let values: Vec<Option<f64>> = texts
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let bound = if i == 2 {
                Bound::ANGULAR_SPEED
            } else {
                Bound::SPEED
            };
            t.and_then(|t| parse_number(cx, t, "maxspeed", bound))
        })
        .collect();
    let max_speed = match values.len() {
        0 => Some(None),
        3 => match values[..] {
            [Some(vx), Some(vy), Some(omega)] => Some(Some(Twist::new(vx, vy, omega))),
            _ => None,
        },
        n => {
            let spans: Vec<_> =
                r.el.children
                    .iter()
                    .filter(|c| c.name.eq_ignore_ascii_case("maxspeed"))
                    .collect();
            let d = cx.error(
                spans[0].span.start..spans[n - 1].span.end,
                format!("{n} <maxspeed> values given; expected exactly 3 (vx, vy, omega) or none"),
                plural(n, "value"),
            );
            d.help = Some("write <maxspeed>vx</maxspeed><maxspeed>vy</maxspeed><maxspeed>omega</maxspeed> (m/s, m/s, rad/s), or leave them out for no limit".into());
            None
        }
    };
    Some(Limits {
        max_speed: max_speed?,
        max_wheel_rim_m_s: Some(rim?).filter(|&v| v > 0.0),
    })
}

/// The kinds of `<physicalRobot>`.
type PhysicalFn = fn(&mut Reader, &mut Cx) -> Option<(MacAddress, Spanned)>;
static PHYSICAL_ROBOTS: &[(&str, PhysicalFn)] = &[("NXTRobot", nxt_robot)];

/// The optional `<physicalRobot>`: `Some(None)` when absent, `None` when invalid.
fn physical(r: &mut Reader, cx: &mut Cx) -> Option<Option<(MacAddress, Spanned)>> {
    let elements = r.children("physicalRobot");
    for extra in elements.iter().skip(1) {
        cx.error(
            extra.name_span.clone(),
            "a robot has at most one <physicalRobot>",
            "second <physicalRobot>",
        )
        .related
        .push((elements[0].name_span.clone(), "first one here".into()));
    }
    let Some(el) = elements.first() else {
        return Some(None);
    };
    let mut pr = Reader::new(el, cx);
    // One of unknown kind is left unchecked (see `lookup_type`).
    let out = lookup_type(cx, el, PHYSICAL_ROBOTS).and_then(|load| {
        let out = load(&mut pr, cx);
        pr.finish(cx);
        out
    });
    if elements.len() > 1 {
        return None;
    }
    out.map(Some)
}

fn nxt_robot(r: &mut Reader, cx: &mut Cx) -> Option<(MacAddress, Spanned)> {
    let mac = r.text(cx, "physicalAddress").and_then(|v| {
        match v.value.trim().parse::<MacAddress>() {
            Ok(m) => Some(m),
            Err(()) => {
                cx.error(
                    v.span.clone(),
                    format!("invalid `physicalAddress`: `{}`", v.value.trim()),
                    "not a MAC address",
                )
                .help = Some("write the brick's Bluetooth address as six hex pairs, e.g. `00:16:53:01:4E:3B`".into());
                None
            }
        }
    });
    let controller = r.reference(cx, "physicalControllerId", Want::Controller);
    Some((mac?, controller?))
}

fn wheel(el: &Element, cx: &mut Cx) -> Option<Wheel> {
    let mut r = Reader::new(el, cx);
    let alpha = r.number(cx, "alpha", Bound::ANGLE);
    let beta = r.number(cx, "beta", Bound::ANGLE);
    let gamma = r.number(cx, "gamma", Bound::ANGLE);
    let d = r.number(cx, "d", Bound::BODY_OR_ZERO);
    let radius = r.number(cx, "radius", Bound::BODY);
    r.finish(cx);
    Some(Wheel {
        gamma: gamma?,
        beta: beta?,
        alpha: alpha?,
        d_m: d?,
        radius_m: radius?,
    })
}

impl Linker<'_, '_> {
    pub(super) fn entity(&mut self, id: Spanned, e: EntityDecl) -> Option<Entity> {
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
}
