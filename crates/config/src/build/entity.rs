//! `<entity>`: tracked objects and the robot kinds, with their wheels, limits and physical
//! robot, read and linked. Wheel sets are checked here, at load, by building their kinematics.

use easyrobots_core::kinematics::{Differential, Drive, KinematicsError, Omni, Wheel};
use std::collections::HashMap;
use std::ops::Range;

use easyrobots_core::model::{
    ControllerKind, Entity, EntityKind, GrSimMode, GrSimProtocol, Limits, MacAddress,
    PhysicalRobot, Robot, SimTeam,
};
use easyrobots_core::text::plural;
use easyrobots_core::Twist;

use super::controller::keyword;
use super::link::{handle, Class, Linker};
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
        physical: Option<PhysicalDecl>,
    },
}

/// A `<physicalRobot>` before linking.
pub(crate) enum PhysicalDecl {
    /// MAC and `physicalControllerId` of an `NXTRobot`.
    Nxt(MacAddress, Spanned),
    /// A `GrSimRobot`.
    GrSim {
        team: SimTeam,
        robot: u8,
        mode: GrSimMode,
        controller: Spanned,
        /// The element's name, to point at.
        span: Range<usize>,
    },
}

impl PhysicalDecl {
    fn controller(&self) -> &Spanned {
        match self {
            PhysicalDecl::Nxt(_, c) | PhysicalDecl::GrSim { controller: c, .. } => c,
        }
    }

    /// The controller type it must be linked to.
    fn controller_type(&self) -> &'static str {
        match self {
            PhysicalDecl::Nxt(..) => "NXTController",
            PhysicalDecl::GrSim { .. } => "GrSimController",
        }
    }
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
type PhysicalFn = fn(&mut Reader, &mut Cx) -> Option<PhysicalDecl>;
static PHYSICAL_ROBOTS: &[(&str, PhysicalFn)] =
    &[("NXTRobot", nxt_robot), ("GrSimRobot", grsim_robot)];

/// The optional `<physicalRobot>`: `Some(None)` when absent, `None` when invalid.
fn physical(r: &mut Reader, cx: &mut Cx) -> Option<Option<PhysicalDecl>> {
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

fn nxt_robot(r: &mut Reader, cx: &mut Cx) -> Option<PhysicalDecl> {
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
    Some(PhysicalDecl::Nxt(mac?, controller?))
}

fn grsim_robot(r: &mut Reader, cx: &mut Cx) -> Option<PhysicalDecl> {
    let team = keyword(
        r,
        cx,
        "team",
        &[("blue", SimTeam::Blue), ("yellow", SimTeam::Yellow)],
        None,
    );
    let robot = r.text(cx, "robot").and_then(|v| {
        match v.value.trim().parse::<u64>() {
            Ok(id @ 0..=15) => Some(id as u8),
            _ => {
                cx.error(
                    v.span.clone(),
                    format!("invalid `robot`: `{}`", v.value.trim()),
                    "not a robot id from 0 to 15",
                )
                .help = Some("`robot` is the robot's id in its team, a whole number from 0 to 15 (SSL vision patterns identify 16 robots per team)".into());
                None
            }
        }
    });
    let mode = keyword(
        r,
        cx,
        "mode",
        &[
            ("velocity", GrSimMode::Velocity),
            ("wheels", GrSimMode::Wheels),
        ],
        Some(GrSimMode::Velocity),
    );
    let controller = r.reference(cx, "physicalControllerId", Want::Controller);
    Some(PhysicalDecl::GrSim {
        team: team?,
        robot: robot?,
        mode: mode?,
        controller: controller?,
        span: r.here(),
    })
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
                    Some(p) => self.physical(&id.value, &drive, p).map(Some),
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

    /// Links a robot's `<physicalRobot>`: its controller must be of the matching type, and a
    /// `GrSimRobot` in `wheels` mode must have grSim's four wheels.
    fn physical(&mut self, robot: &str, drive: &Drive, p: PhysicalDecl) -> Option<PhysicalRobot> {
        let c = p.controller();
        let index = self.resolve(c, Want::Controller, "physicalControllerId");
        let wanted = p.controller_type();
        let sym = self.symbols.get(&c.value);
        if let Some(sym) = sym.filter(|s| s.type_name != wanted && s.type_name != "unknown type") {
            let d = self.cx.error(
                c.span.clone(),
                format!("`{}` is a {}, not a {wanted}", c.value, sym.type_name),
                format!("expected a {wanted}"),
            );
            d.help = Some(match &p {
                PhysicalDecl::Nxt(..) => "an NXTRobot is driven through an NXTController".into(),
                PhysicalDecl::GrSim { .. } => {
                    "a GrSimRobot is driven through a GrSimController".into()
                }
            });
            d.related
                .push((sym.span.clone(), format!("`{}` is defined here", c.value)));
            return None;
        }
        let controller = handle(index?);
        match p {
            PhysicalDecl::Nxt(mac, _) => Some(PhysicalRobot::Nxt { mac, controller }),
            PhysicalDecl::GrSim {
                team,
                robot: id,
                mode,
                span,
                ..
            } => {
                let wheels = drive.wheel_count();
                if mode == GrSimMode::Wheels && wheels != GRSIM_WHEELS {
                    self.cx
                        .error(
                            span,
                            format!(
                                "robot `{robot}` has {}, but mode=\"wheels\" sends grSim's four",
                                plural(wheels, "wheel")
                            ),
                            "mode=\"wheels\" needs 4 wheels",
                        )
                        .help = Some("declare the simulator's four wheels (grSim's default robot: gamma = 60°, 135°, 225°, 300°, d = 0.09, radius = 0.027, beta = gamma + π, alpha = π/2), or use mode=\"velocity\" to send the body twist".into());
                    return None;
                }
                Some(PhysicalRobot::GrSim {
                    team,
                    robot: id,
                    mode,
                    controller,
                })
            }
        }
    }

    /// Reports two robots with the same (team, robot) on one `GrSimController`, and a
    /// simulation-protocol controller with a `port` given that drives both teams (that protocol
    /// tells the teams apart by port).
    pub(super) fn grsim_conflicts(
        &mut self,
        entities: &[(Spanned, EntityDecl)],
        controllers: &[(Spanned, ControllerKind)],
    ) {
        let mut seen: HashMap<(usize, SimTeam, u8), (&str, Range<usize>)> = HashMap::new();
        let mut teams: HashMap<usize, (SimTeam, &str, Range<usize>)> = HashMap::new();
        for (id, e) in entities {
            let EntityDeclKind::Robot {
                physical:
                    Some(PhysicalDecl::GrSim {
                        team,
                        robot,
                        controller,
                        span,
                        ..
                    }),
                ..
            } = &e.kind
            else {
                continue;
            };
            let Some(c) = self
                .symbols
                .get(&controller.value)
                .filter(|s| s.class == Class::Controller)
                .and_then(|s| s.index)
            else {
                continue;
            };
            if let Some((first, first_span)) = seen.get(&(c, *team, *robot)) {
                let team_name = team_word(*team);
                let d = self.cx.error(
                    span.clone(),
                    format!(
                        "robots `{first}` and `{}` are both {team_name} robot {robot} of `{}`",
                        id.value, controller.value
                    ),
                    "same team and robot id",
                );
                d.help = Some("each simulated robot is one (team, robot) pair; give one of them another `robot` id or team".into());
                d.related
                    .push((first_span.clone(), format!("`{first}` is declared here")));
                continue;
            }
            seen.insert((c, *team, *robot), (&id.value, span.clone()));
            let fixed_port = matches!(
                controllers.get(c),
                Some((
                    _,
                    ControllerKind::GrSim {
                        port: Some(_),
                        protocol: GrSimProtocol::Simulation,
                        ..
                    }
                ))
            );
            if !fixed_port {
                continue;
            }
            match teams.get(&c) {
                None => {
                    teams.insert(c, (*team, &id.value, span.clone()));
                }
                Some((t, first, first_span)) if t != team => {
                    let d = self.cx.error(
                        span.clone(),
                        format!(
                            "`{}` speaks the simulation protocol on one `port`, but drives {} robot `{first}` and {} robot `{}`",
                            controller.value, team_word(*t), team_word(*team), id.value
                        ),
                        "the other team",
                    );
                    d.help = Some("the simulation protocol tells the teams apart by port (10301 blue, 10302 yellow): leave `port` out, or declare one GrSimController per team".into());
                    d.related
                        .push((first_span.clone(), format!("`{first}` is declared here")));
                }
                Some(_) => {}
            }
        }
    }
}

fn team_word(t: SimTeam) -> &'static str {
    match t {
        SimTeam::Blue => "blue",
        SimTeam::Yellow => "yellow",
    }
}

/// grSim's robots have four wheels.
const GRSIM_WHEELS: usize = 4;
