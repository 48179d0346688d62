//! `<sensor>`: plain and global sensors, the fusions and the predictor, read and linked, and
//! the check for sensor cycles.

use std::ops::Range;
use std::time::Duration;

use std::net::IpAddr;

use easyrobots_core::model::{
    Application, Endpoint, Fusion, FusionMethod, GlobalSource, InputNoise, Kalman, Prediction,
    Sensor, SensorKind, SslObject, Team, Track,
};
use easyrobots_core::text::did_you_mean;

use super::link::{handle, Class, Linker};
use super::{Decl, Want};
use crate::raw::{Element, Spanned};
use crate::reader::{parse_number, Cx, Reader};
use crate::values::{self, Bound};

/// The period of a sensor that does not give one: 33 ms, a 30 Hz camera.
pub(crate) const DEFAULT_PERIOD: Duration = Duration::from_millis(33);

/// The confidence of a sensor that does not give one: full trust.
pub(crate) const DEFAULT_CONFIDENCE: f64 = 1.0;

/// A sensor before linking.
pub(crate) struct SensorDecl {
    pub confidence: f64,
    pub period: Duration,
    pub kind: SensorDeclKind,
}

pub(crate) enum SensorDeclKind {
    Plain,
    Global(GlobalSource),
    SslVision {
        endpoint: Endpoint,
        tracks: Vec<TrackDecl<SslObject>>,
    },
    Doraemon {
        endpoint: Endpoint,
        tracks: Vec<TrackDecl<String>>,
    },
    Fusion {
        managed: Spanned,
        fused: Vec<Spanned>,
        method: FusionMethod,
        bare: bool,
    },
    Prediction {
        managed: Spanned,
        reference: Option<Spanned>,
    },
}

/// A `<track>` before linking.
pub(crate) struct TrackDecl<O> {
    pub entity: Spanned,
    pub object: O,
    /// Where the object is written (`robot`, `ball` or `object`).
    pub object_span: Range<usize>,
}

impl SensorDecl {
    /// The sensors this one reads from, for the cycle check.
    pub fn sensor_refs(&self) -> impl Iterator<Item = &Spanned> {
        let (fused, reference): (&[Spanned], Option<&Spanned>) = match &self.kind {
            SensorDeclKind::Fusion { fused, .. } => (fused, None),
            SensorDeclKind::Prediction { reference, .. } => (&[], reference.as_ref()),
            _ => (&[], None),
        };
        fused.iter().chain(reference)
    }
}

/// What every sensor has: `confidence` and `period`.
fn common(r: &mut Reader, cx: &mut Cx, kind: Option<SensorDeclKind>) -> Option<Decl> {
    let confidence = r.number_or(cx, "confidence", Bound::UNIT, DEFAULT_CONFIDENCE);
    let period = r.duration_or(cx, "period", DEFAULT_PERIOD, true);
    Some(Decl::Sensor(SensorDecl {
        confidence: confidence?,
        period: period?,
        kind: kind?,
    }))
}

pub(super) fn plain(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    common(r, cx, Some(SensorDeclKind::Plain))
}

pub(super) fn global(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    common(r, cx, Some(SensorDeclKind::Global(GlobalSource::Bare)))
}

pub(super) fn ssl_vision(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let endpoint = endpoint(r, cx, GlobalSource::SSL_VISION_DEFAULT);
    let tracks: Vec<_> = r
        .children("track")
        .into_iter()
        .map(|t| ssl_track(t, cx))
        .collect();
    let kind = match (endpoint, tracks.into_iter().collect::<Option<Vec<_>>>()) {
        (Some(endpoint), Some(tracks)) => Some(SensorDeclKind::SslVision { endpoint, tracks }),
        _ => None,
    };
    common(r, cx, kind)
}

pub(super) fn doraemon(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let endpoint = endpoint(r, cx, GlobalSource::DORAEMON_DEFAULT);
    let tracks: Vec<_> = r
        .children("track")
        .into_iter()
        .map(|t| doraemon_track(t, cx))
        .collect();
    let kind = match (endpoint, tracks.into_iter().collect::<Option<Vec<_>>>()) {
        (Some(endpoint), Some(tracks)) => Some(SensorDeclKind::Doraemon { endpoint, tracks }),
        _ => None,
    };
    common(r, cx, kind)
}

/// `address`, `port` and `interface` of a network vision client. Host names are not accepted:
/// a receiver joins or binds an address, and a name that resolves differently on the field's
/// network would be a silent change.
fn endpoint(r: &mut Reader, cx: &mut Cx, default: Endpoint) -> Option<Endpoint> {
    let address = match r.text_opt("address") {
        None => Some(default.address),
        Some(v) => match v.value.trim().parse::<IpAddr>() {
            Ok(a) => Some(a),
            Err(_) => {
                cx.error(
                    v.span.clone(),
                    format!("invalid `address`: `{}`", v.value.trim()),
                    "not an IP address",
                )
                .help = Some(format!(
                    "write an IP address: a multicast group to join, such as `224.5.23.2`, or a local address to bind, such as `0.0.0.0` (every interface); the default is {}",
                    default.address
                ));
                None
            }
        },
    };
    let port = match r.text_opt("port") {
        None => Some(default.port),
        Some(v) => match v.value.trim().parse::<u64>() {
            Ok(p @ 1..=65535) => Some(p as u16),
            Ok(0) => {
                cx.error(v.span.clone(), "invalid `port`: `0`", "port 0 cannot be listened on")
                    .help = Some(format!(
                    "write the UDP port the vision system sends to, from 1 to 65535; the default is {}",
                    default.port
                ));
                None
            }
            _ => {
                cx.error(
                    v.span.clone(),
                    format!("invalid `port`: `{}`", v.value.trim()),
                    "not a port number",
                )
                .help = Some("a port is a whole number from 1 to 65535".into());
                None
            }
        },
    };
    let interface = match r.text_opt("interface") {
        None => Some(None),
        Some(v) => {
            let bad = |cx: &mut Cx, label: &str| {
                cx.error(
                    v.span.clone(),
                    format!("invalid `interface`: `{}`", v.value.trim()),
                    label.to_owned(),
                )
                .help = Some("`interface` is the local IPv4 address of the network card to join the multicast group on, such as `192.168.1.20`; leave it out for the system's default".into());
                None
            };
            match v.value.trim().parse::<IpAddr>() {
                Ok(IpAddr::V4(i)) if !i.is_multicast() => Some(Some((i, v.span.clone()))),
                Ok(IpAddr::V4(_)) => bad(cx, "a multicast group, not a card's address"),
                Ok(IpAddr::V6(_)) => bad(
                    cx,
                    "an IPv6 address; an IPv6 group is joined on the default interface",
                ),
                Err(_) => bad(cx, "not an IP address"),
            }
        }
    };
    let (address, port, interface) = (address?, port?, interface?);
    if let Some((_, span)) = &interface {
        if !(address.is_ipv4() && address.is_multicast()) {
            cx.error(
                span.clone(),
                format!("`interface` is given, but `address` {address} is not an IPv4 multicast group"),
                "only used to join a multicast group",
            )
            .help = Some("a unicast `address` is bound as it is: to receive on one card, make `address` that card's address and leave `interface` out".into());
            return None;
        }
    }
    Some(Endpoint {
        address,
        port,
        interface: interface.map(|(i, _)| i),
    })
}

const TEAMS: [Team; 2] = [Team::Blue, Team::Yellow];

const SSL_TRACK_HELP: &str = "a <track> names one object: `team` and `robot` for a robot (team=\"blue\" robot=\"0\"), or ball=\"true\" for the ball";

fn ssl_track(el: &Element, cx: &mut Cx) -> Option<TrackDecl<SslObject>> {
    let mut r = Reader::new(el, cx);
    let entity = r.reference(cx, "entity", Want::Entity);
    let team = r.text_opt("team");
    let robot = r.text_opt("robot");
    let ball = match r.text_opt("ball") {
        None => Some(None),
        Some(v) => match values::boolean(&v.value) {
            Ok(b) => Some(Some((b, v))),
            Err(bad) => {
                cx.error(
                    v.span.clone(),
                    format!("invalid `ball`: `{}`", v.value.trim()),
                    bad.label,
                )
                .help = bad.help;
                None
            }
        },
    };
    let is_ball = ball.map(|b| b.filter(|(b, _)| *b));
    let object = match (team, robot, is_ball) {
        (_, _, None) => None,
        (None, None, Some(Some((_, v)))) => Some((SslObject::Ball, v.span.clone())),
        (None, None, Some(None)) => {
            cx.error(
                r.here(),
                "<track> names no object",
                "needs `team` and `robot`, or `ball`",
            )
            .help = Some(SSL_TRACK_HELP.into());
            None
        }
        (t, n, Some(Some((_, v)))) => {
            let d = cx.error(
                v.span.clone(),
                "<track> names both a robot and the ball",
                "the ball",
            );
            d.help = Some(SSL_TRACK_HELP.into());
            let robot_span = t.or(n).expect("one is given").span.clone();
            d.related.push((robot_span, "a robot".into()));
            None
        }
        (Some(t), None, _) | (None, Some(t), _) => {
            let (given, missing) = if team.is_some() {
                ("team", "robot")
            } else {
                ("robot", "team")
            };
            cx.error(
                t.span.clone(),
                format!("`{given}` without `{missing}`"),
                format!("needs `{missing}` too"),
            )
            .help = Some(SSL_TRACK_HELP.into());
            None
        }
        (Some(t), Some(n), Some(None)) => {
            let name = t.value.trim();
            let team = TEAMS.iter().find(|k| k.name().eq_ignore_ascii_case(name));
            if team.is_none() {
                cx.error(
                    t.span.clone(),
                    format!("unknown team `{name}`"),
                    "not an SSL team colour",
                )
                .help = Some(did_you_mean(name, TEAMS.map(Team::name), "team"));
            }
            let number = match n.value.trim().parse::<i64>() {
                Ok(k) if (0..=i64::from(SslObject::MAX_ROBOT)).contains(&k) => Some(k as u8),
                Ok(_) => {
                    cx.error(
                        n.span.clone(),
                        format!("invalid `robot`: `{}`", n.value.trim()),
                        "out of range",
                    )
                    .help = Some(format!(
                        "SSL-Vision numbers each team's robots from 0 to {}",
                        SslObject::MAX_ROBOT
                    ));
                    None
                }
                Err(_) => {
                    cx.error(
                        n.span.clone(),
                        format!("invalid `robot`: `{}`", n.value.trim()),
                        "not a whole number",
                    )
                    .help = Some(format!(
                        "write the robot's number, from 0 to {}",
                        SslObject::MAX_ROBOT
                    ));
                    None
                }
            };
            match (team, number) {
                (Some(&team), Some(number)) => {
                    Some((SslObject::Robot { team, number }, n.span.clone()))
                }
                _ => None,
            }
        }
    };
    r.finish(cx);
    let (object, object_span) = object?;
    Some(TrackDecl {
        entity: entity?,
        object,
        object_span,
    })
}

fn doraemon_track(el: &Element, cx: &mut Cx) -> Option<TrackDecl<String>> {
    let mut r = Reader::new(el, cx);
    let entity = r.reference(cx, "entity", Want::Entity);
    let object = r.id(cx, "object");
    r.finish(cx);
    let object = object?;
    // A Doraemon name is one token of printable ASCII (docs/protocols.md): any other name
    // could never match.
    let label = if object.value.chars().any(char::is_whitespace) {
        Some("contains whitespace")
    } else if !object.value.chars().all(|c| c.is_ascii_graphic()) {
        Some("not printable ASCII")
    } else {
        None
    };
    if let Some(label) = label {
        cx.error(
            object.span.clone(),
            format!("invalid `object`: `{}`", object.value),
            label,
        )
        .help = Some(
            "a Doraemon object name is one word of printable ASCII, as the system sends it (`robot1`)"
                .into(),
        );
        return None;
    }
    Some(TrackDecl {
        entity: entity?,
        object_span: object.span.clone(),
        object: object.value,
    })
}

pub(super) fn bare_fusion(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let kind = fusion(r, cx, Some(FusionMethod::Average), true);
    common(r, cx, kind)
}

pub(super) fn average_fusion(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let kind = fusion(r, cx, Some(FusionMethod::Average), false);
    common(r, cx, kind)
}

pub(super) fn first_fresh_fusion(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let method = r
        .duration(cx, "checkThreshold", true)
        .map(|check_threshold| FusionMethod::FirstFresh { check_threshold });
    let kind = fusion(r, cx, method, false);
    common(r, cx, kind)
}

/// The largest `resetAfter`.
const MAX_RESET_AFTER: u32 = 1000;

pub(super) fn kalman_fusion(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let acceleration = r.number_or(
        cx,
        "acceleration",
        Bound::ACCELERATION,
        Kalman::DEFAULT_ACCELERATION,
    );
    let angular_acceleration = r.number_or(
        cx,
        "angularAcceleration",
        Bound::ANGULAR_ACCELERATION,
        Kalman::DEFAULT_ANGULAR_ACCELERATION,
    );
    let gate = r.number_or(cx, "gate", Bound::POSITIVE_UNIT, Kalman::DEFAULT_GATE);
    let reset_after = match r.text_opt("resetAfter") {
        None => Some(Kalman::DEFAULT_RESET_AFTER),
        Some(v) => match values::count(&v.value) {
            Ok(n @ 1..=MAX_RESET_AFTER) => Some(n),
            Ok(_) => {
                cx.error(
                    v.span.clone(),
                    format!("invalid `resetAfter`: `{}`", v.value.trim()),
                    "out of range",
                )
                .help = Some(format!(
                    "`resetAfter` counts measurements rejected in a row before the filter starts again from the last one: a whole number from 1 to {MAX_RESET_AFTER}"
                ));
                None
            }
            Err(bad) => {
                cx.error(
                    v.span.clone(),
                    format!("invalid `resetAfter`: `{}`", v.value.trim()),
                    bad.label,
                )
                .help = bad.help;
                None
            }
        },
    };
    // The fused sensors may carry the noise the filter assumes of them.
    let mut inputs: Vec<Option<(Spanned, InputNoise)>> = Vec::new();
    for name in ["fusionedSensorId", "fusedSensorId"] {
        for c in r.children(name) {
            inputs.push(kalman_input(c, cx, name));
        }
    }
    let mut noise: Vec<(usize, InputNoise)> = inputs
        .iter()
        .flatten()
        .map(|(s, n)| (s.span.start, *n))
        .collect();
    noise.sort_by_key(|(start, _)| *start);
    let method = match (acceleration, angular_acceleration, gate, reset_after) {
        (Some(acceleration), Some(angular_acceleration), Some(gate), Some(reset_after)) => {
            Some(FusionMethod::Kalman(Kalman {
                acceleration,
                angular_acceleration,
                gate,
                reset_after,
                noise: noise.into_iter().map(|(_, n)| n).collect(),
            }))
        }
        _ => None,
    };
    let fused = inputs.into_iter().map(|i| i.map(|(s, _)| s)).collect();
    let kind = fusion_of(r, cx, fused, method, false);
    common(r, cx, kind)
}

/// One `<fusionedSensorId>` of a Kalman fusion: the sensor's id, and `noise` and
/// `angleNoise` if given.
fn kalman_input(el: &Element, cx: &mut Cx, name: &'static str) -> Option<(Spanned, InputNoise)> {
    let mut r = Reader::new(el, cx);
    let mut read = |r: &mut Reader, attr: &'static str, bound: Bound| match r.text_opt(attr) {
        None => Some(None),
        Some(v) => parse_number(cx, v, attr, bound).map(Some),
    };
    let position_m = read(&mut r, "noise", Bound::POSITIVE_DISTANCE);
    let angle_rad = read(&mut r, "angleNoise", Bound::POSITIVE_ANGLE_SPREAD);
    r.finish_value(cx);
    let Some(id) = &el.text else {
        cx.error(
            el.span.clone(),
            format!("<{}> is empty", el.name),
            "expected a value between the tags",
        );
        return None;
    };
    cx.refs.push((id.clone(), Want::Sensor, name));
    Some((
        id.clone(),
        InputNoise {
            position_m: position_m?,
            angle_rad: angle_rad?,
        },
    ))
}

fn fusion(
    r: &mut Reader,
    cx: &mut Cx,
    method: Option<FusionMethod>,
    bare: bool,
) -> Option<SensorDeclKind> {
    let mut fused: Vec<Option<Spanned>> = r
        .reference_children(cx, "fusionedSensorId", Want::Sensor)
        .into_iter()
        .map(|s| s.cloned())
        .collect();
    fused.extend(
        r.reference_children(cx, "fusedSensorId", Want::Sensor)
            .into_iter()
            .map(|s| s.cloned()),
    );
    fusion_of(r, cx, fused, method, bare)
}

/// A fusion's `managedEntityId` and its fused sensors (read by the caller, `None` where one
/// failed), in declared order.
fn fusion_of(
    r: &mut Reader,
    cx: &mut Cx,
    fused: Vec<Option<Spanned>>,
    method: Option<FusionMethod>,
    bare: bool,
) -> Option<SensorDeclKind> {
    let managed = r.reference(cx, "managedEntityId", Want::Entity);
    if fused.is_empty() {
        cx.error(
            r.here(),
            "a sensor fusion needs at least one fused sensor",
            "no <fusionedSensorId>",
        )
        .help = Some(
            "list the fused sensors in order: <fusionedSensorId>sensorId</fusionedSensorId>".into(),
        );
        return None;
    }
    // Both spellings may be mixed; declared order is what counts.
    let mut fused: Vec<Spanned> = fused.into_iter().collect::<Option<Vec<_>>>()?;
    fused.sort_by_key(|s| s.span.start);
    Some(SensorDeclKind::Fusion {
        managed: managed?,
        fused,
        method: method?,
        bare,
    })
}

pub(super) fn prediction(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let managed = r.reference(cx, "managedEntityId", Want::Entity);
    let reference = match r.text_opt("referenceSensorId") {
        None => Some(None),
        Some(_) => r.reference(cx, "referenceSensorId", Want::Sensor).map(Some),
    };
    let kind = match (managed, reference) {
        (Some(managed), Some(reference)) => Some(SensorDeclKind::Prediction { managed, reference }),
        _ => None,
    };
    common(r, cx, kind)
}

impl Linker<'_, '_> {
    pub(super) fn sensor(&mut self, id: Spanned, s: SensorDecl) -> Option<Sensor> {
        let kind = match s.kind {
            SensorDeclKind::Plain => Some(SensorKind::Plain),
            SensorDeclKind::Global(g) => Some(SensorKind::Global(g)),
            SensorDeclKind::SslVision { endpoint, tracks } => self
                .tracks(&id, tracks, |o| o.to_string())
                .map(|tracks| SensorKind::Global(GlobalSource::SslVision { endpoint, tracks })),
            SensorDeclKind::Doraemon { endpoint, tracks } => self
                .tracks(&id, tracks, |o| format!("object `{o}`"))
                .map(|tracks| SensorKind::Global(GlobalSource::Doraemon { endpoint, tracks })),
            SensorDeclKind::Fusion {
                managed,
                fused,
                method,
                bare,
            } => {
                let managed = self.resolve(&managed, Want::Entity, "managedEntityId");
                let mut handles = Vec::new();
                let mut all = true;
                for (i, f) in fused.iter().enumerate() {
                    // Averaging a sensor twice would silently double its weight.
                    if let Some(first) = fused[..i].iter().find(|g| g.value == f.value) {
                        let d = self.cx.error(
                            f.span.clone(),
                            format!("sensor fusion `{}` lists `{}` twice", id.value, f.value),
                            "listed again here",
                        );
                        d.help = Some("each fused sensor is listed once; remove this entry".into());
                        d.related
                            .push((first.span.clone(), "listed first here".into()));
                        all = false;
                        continue;
                    }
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

    /// Warns of every entity a network vision client has to measure (`positionId`, or a
    /// fusion or predictor reading the client) but that none of its tracks maps: `sim` measures
    /// it, a real vision system never would.
    pub(super) fn untracked(&mut self, app: &Application) {
        for (h, s) in app.sensors.iter() {
            let SensorKind::Global(g) = &s.kind else {
                continue;
            };
            if g.endpoint().is_none() {
                continue;
            }
            let tracked = g.tracked();
            let Some(sym) = self.symbols.get(&s.id) else {
                continue;
            };
            for e in app.measured_by(h) {
                if tracked.contains(&e) {
                    continue;
                }
                let id = &app.entities[e].id;
                self.cx
                    .warning(
                        sym.span.clone(),
                        format!("`{}` tracks no object as `{id}`", s.id),
                        format!("no <track entity=\"{id}\">"),
                    )
                    .help = Some(format!(
                    "`{id}` needs measurements from `{}` (its `positionId`, or a fusion or predictor reading it): the simulator provides them, a real vision system never would; add a <track entity=\"{id}\" …/>",
                    s.id
                ));
            }
        }
    }

    /// Links the `<track>`s of sensor `id`: each object and each entity tracked once.
    fn tracks<O: PartialEq + Clone>(
        &mut self,
        id: &Spanned,
        tracks: Vec<TrackDecl<O>>,
        describe: impl Fn(&O) -> String,
    ) -> Option<Vec<Track<O>>> {
        let mut out = Vec::new();
        let mut entities: Vec<(usize, Range<usize>)> = Vec::new();
        let mut ok = true;
        for (i, t) in tracks.iter().enumerate() {
            let resolved = self.resolve(&t.entity, Want::Entity, "entity");
            if let Some(first) = tracks[..i].iter().find(|u| u.object == t.object) {
                let d = self.cx.error(
                    t.object_span.clone(),
                    format!("sensor `{}` tracks {} twice", id.value, describe(&t.object)),
                    "tracked again here",
                );
                d.help = Some("an object is one entity; remove one of these <track>s".into());
                d.related
                    .push((first.object_span.clone(), "tracked first here".into()));
                ok = false;
                continue;
            }
            let Some(h) = resolved else {
                ok = false;
                continue;
            };
            if let Some((_, first)) = entities.iter().find(|(g, _)| *g == h) {
                let d = self.cx.error(
                    t.entity.span.clone(),
                    format!(
                        "sensor `{}` tracks entity `{}` twice",
                        id.value, t.entity.value
                    ),
                    "tracked again here",
                );
                d.help = Some(
                    "one entity is one object of the vision system; remove one of these <track>s"
                        .into(),
                );
                d.related.push((first.clone(), "tracked first here".into()));
                ok = false;
                continue;
            }
            entities.push((h, t.entity.span.clone()));
            out.push(Track {
                object: t.object.clone(),
                entity: handle(h),
            });
        }
        ok.then_some(out)
    }

    /// Reports every cycle among sensors (fusion → fused, predictor → reference), once each,
    /// at the reference that closes it.
    pub(super) fn cycles(&mut self, edges: &[Vec<(usize, Range<usize>)>]) {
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
}
