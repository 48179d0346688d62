//! SSL-Vision: `SSL_WrapperPacket` datagrams to checked detections in metres and radians.
//!
//! [`decode`] works on one datagram's bytes. It refuses, with an [`SslError`] and never a
//! panic, bytes that are not a wrapper packet (truncated, garbage) and packets that decode but
//! cannot be true (non-finite or far-off coordinates, impossible robot ids, confidences outside
//! [0, 1]). One bad value refuses the whole datagram: a sender that writes NaN for one robot is
//! not trusted for the others, and the driver counts refused datagrams per sensor.
//!
//! [`merge`] turns the frames several cameras sent for one instant into one sighting per
//! object. The wire structs are in [`wire`]; docs/protocols.md lists what we read and refuse.

pub mod server;
pub mod wire;

use prost::Message as _;
use std::collections::BTreeMap;
use std::f64::consts::TAU;
use thiserror::Error;

/// Longest datagram accepted: the largest UDP payload over IPv4.
pub const MAX_DATAGRAM_BYTES: usize = 65_507;
/// Largest |x| or |y| (and ball |z|) accepted, in metres. The largest SSL field with its
/// boundary is about 13.4 m × 10.4 m; 100 m leaves room for any field while refusing values
/// that only a broken sender produces.
pub const MAX_COORDINATE_M: f64 = 100.0;
/// Largest robot id accepted: ssl-vision's standard pattern set identifies 16 robots per team
/// (0..=15), and grSim and the ER-Force simulator use the same range. The application file's
/// `<track robot>` takes the same range: one constant, the model's.
pub const MAX_ROBOT_ID: u32 = easyrobots_core::model::SslObject::MAX_ROBOT as u32;
/// Largest |orientation| accepted, in radians. Senders report angles in [-π, π]; one full turn
/// either way is tolerated, anything beyond is not an angle a camera measured.
pub const MAX_ORIENTATION_RAD: f64 = TAU;
/// Largest field dimension accepted from the geometry packet, in millimetres (as
/// [`MAX_COORDINATE_M`]).
pub const MAX_FIELD_DIMENSION_MM: i32 = 100_000;

/// Why a datagram was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SslError {
    /// Longer than any UDP datagram.
    #[error("datagram of {len} bytes is longer than the {max}-byte limit")]
    Oversized {
        /// The datagram's length in bytes.
        len: usize,
        /// [`MAX_DATAGRAM_BYTES`].
        max: usize,
    },
    /// Not protobuf, or not an `SSL_WrapperPacket`: truncated, garbage, wrong wire types.
    #[error("not an SSL_WrapperPacket: {reason}")]
    Malformed {
        /// The protobuf decoder's explanation.
        reason: String,
    },
    /// A wrapper with neither a detection frame nor geometry.
    #[error("the packet carries neither a detection frame nor geometry")]
    Empty,
    /// A field the protocol requires is absent.
    #[error("{message}.{field} is required but missing")]
    MissingField {
        /// The message, as the `.proto` names it.
        message: &'static str,
        /// The field, as the `.proto` names it.
        field: &'static str,
    },
    /// A number that is NaN or infinite.
    #[error("{field} is {value}, not a finite number")]
    NotFinite {
        /// `message.field`, as the `.proto` names them.
        field: &'static str,
        /// The value as sent.
        value: f64,
    },
    /// A number outside what the field can be.
    #[error("{field} = {value}{unit} is outside [{min}, {max}]{unit}")]
    OutOfRange {
        /// `message.field`, as the `.proto` names them.
        field: &'static str,
        /// The value as sent, in the wire's unit.
        value: f64,
        /// Smallest accepted value.
        min: f64,
        /// Largest accepted value.
        max: f64,
        /// The wire's unit with a leading space (` mm`, ` rad`, ` s`), or empty.
        unit: &'static str,
    },
    /// A robot detection without an id.
    #[error("a {team} robot has no robot_id")]
    RobotWithoutId {
        /// Its team.
        team: Team,
    },
    /// A robot id above [`MAX_ROBOT_ID`].
    #[error("{team} robot id {id} is above the largest id accepted ({max})")]
    RobotId {
        /// Its team.
        team: Team,
        /// The id as sent.
        id: u32,
        /// [`MAX_ROBOT_ID`].
        max: u32,
    },
}

/// A robot's team colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Team {
    /// `robots_yellow`.
    Yellow,
    /// `robots_blue`.
    Blue,
}

impl std::fmt::Display for Team {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Team::Yellow => "yellow",
            Team::Blue => "blue",
        })
    }
}

/// One decoded datagram.
#[derive(Debug, Clone, PartialEq)]
pub struct Packet {
    /// What one camera saw, if the datagram carries a frame.
    pub detection: Option<Detection>,
    /// The field's size, if the datagram carries geometry.
    pub geometry: Option<FieldSize>,
}

/// One camera's frame: `SSL_DetectionFrame`, checked, in metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Detection {
    /// The camera that took the image.
    pub camera_id: u32,
    /// The camera's frame counter.
    pub frame_number: u32,
    /// When the image was captured, seconds on the sender's clock (not ours).
    pub t_capture_s: f64,
    /// When the datagram was sent, seconds on the sender's clock.
    pub t_sent_s: f64,
    /// Ball candidates, in the order sent.
    pub balls: Vec<Ball>,
    /// Yellow robots first, then blue, each in the order sent.
    pub robots: Vec<Robot>,
}

/// A detected ball.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ball {
    /// In [0, 1].
    pub confidence: f64,
    /// Global frame, metres.
    pub x_m: f64,
    /// Global frame, metres.
    pub y_m: f64,
    /// Height, metres, when the sender gives one (simulators do).
    pub z_m: Option<f64>,
}

/// A detected robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Robot {
    /// Its team.
    pub team: Team,
    /// Its number within the team, at most [`MAX_ROBOT_ID`].
    pub id: u32,
    /// In [0, 1].
    pub confidence: f64,
    /// Global frame, metres.
    pub x_m: f64,
    /// Global frame, metres.
    pub y_m: f64,
    /// Counter-clockwise from +x, radians, as sent (not wrapped), when the sender gives one.
    pub orientation_rad: Option<f64>,
}

/// The field's dimensions from `SSL_GeometryFieldSize`, in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldSize {
    /// Distance between the goal lines.
    pub field_length_m: f64,
    /// Distance between the touch lines.
    pub field_width_m: f64,
    /// Distance between the inner edges of the goal posts.
    pub goal_width_m: f64,
    /// From the goal line to the inner back of the goal.
    pub goal_depth_m: f64,
    /// From the line centres to the boundary walls.
    pub boundary_width_m: f64,
}

/// Decodes and checks one `SSL_WrapperPacket` datagram.
pub fn decode(bytes: &[u8]) -> Result<Packet, SslError> {
    if bytes.len() > MAX_DATAGRAM_BYTES {
        return Err(SslError::Oversized {
            len: bytes.len(),
            max: MAX_DATAGRAM_BYTES,
        });
    }
    let wrapper = wire::WrapperPacket::decode(bytes).map_err(|e| SslError::Malformed {
        reason: e.to_string(),
    })?;
    if wrapper.detection.is_none() && wrapper.geometry.is_none() {
        return Err(SslError::Empty);
    }
    Ok(Packet {
        detection: wrapper.detection.as_ref().map(detection).transpose()?,
        geometry: wrapper.geometry.as_ref().map(geometry).transpose()?,
    })
}

/// Encodes a packet as the sender would (metres back to millimetres, pixels zero). For the
/// simulator as a vision server; `decode(&encode(&p))` gives `p` back for any decoded `p`.
pub fn encode(packet: &Packet) -> Vec<u8> {
    let mm = |m: f64| (m * 1000.0) as f32;
    let robot = |r: &Robot| wire::DetectionRobot {
        confidence: Some(r.confidence as f32),
        robot_id: Some(r.id),
        x: Some(mm(r.x_m)),
        y: Some(mm(r.y_m)),
        orientation: r.orientation_rad.map(|o| o as f32),
        pixel_x: Some(0.0),
        pixel_y: Some(0.0),
        height: None,
    };
    let team =
        |d: &Detection, t: Team| d.robots.iter().filter(|r| r.team == t).map(robot).collect();
    let wrapper = wire::WrapperPacket {
        detection: packet.detection.as_ref().map(|d| wire::DetectionFrame {
            frame_number: Some(d.frame_number),
            t_capture: Some(d.t_capture_s),
            t_sent: Some(d.t_sent_s),
            camera_id: Some(d.camera_id),
            balls: d
                .balls
                .iter()
                .map(|b| wire::DetectionBall {
                    confidence: Some(b.confidence as f32),
                    area: None,
                    x: Some(mm(b.x_m)),
                    y: Some(mm(b.y_m)),
                    z: b.z_m.map(mm),
                    pixel_x: Some(0.0),
                    pixel_y: Some(0.0),
                })
                .collect(),
            robots_yellow: team(d, Team::Yellow),
            robots_blue: team(d, Team::Blue),
        }),
        geometry: packet.geometry.as_ref().map(|g| {
            let mm = |m: f64| Some((m * 1000.0).round() as i32);
            wire::GeometryData {
                field: Some(wire::GeometryFieldSize {
                    field_length: mm(g.field_length_m),
                    field_width: mm(g.field_width_m),
                    goal_width: mm(g.goal_width_m),
                    goal_depth: mm(g.goal_depth_m),
                    boundary_width: mm(g.boundary_width_m),
                }),
            }
        }),
    };
    wrapper.encode_to_vec()
}

fn required<T>(v: Option<T>, message: &'static str, field: &'static str) -> Result<T, SslError> {
    v.ok_or(SslError::MissingField { message, field })
}

/// A finite value within `[min, max]`, as sent.
fn bounded(
    value: f64,
    field: &'static str,
    min: f64,
    max: f64,
    unit: &'static str,
) -> Result<f64, SslError> {
    if !value.is_finite() {
        return Err(SslError::NotFinite { field, value });
    }
    if !(min..=max).contains(&value) {
        return Err(SslError::OutOfRange {
            field,
            value,
            min,
            max,
            unit,
        });
    }
    Ok(value)
}

/// Millimetres as sent to metres, within ±[`MAX_COORDINATE_M`].
fn coordinate(mm: f32, field: &'static str) -> Result<f64, SslError> {
    let max_mm = MAX_COORDINATE_M * 1000.0;
    Ok(bounded(f64::from(mm), field, -max_mm, max_mm, " mm")? / 1000.0)
}

fn confidence(c: f32, field: &'static str) -> Result<f64, SslError> {
    bounded(f64::from(c), field, 0.0, 1.0, "")
}

fn detection(f: &wire::DetectionFrame) -> Result<Detection, SslError> {
    const M: &str = "SSL_DetectionFrame";
    let time = |v: Option<f64>, name: &'static str, field: &'static str| {
        bounded(required(v, M, name)?, field, 0.0, f64::INFINITY, " s")
    };
    // The frame's own fields first, so a frame without them is named for that.
    let frame_number = required(f.frame_number, M, "frame_number")?;
    let t_capture_s = time(f.t_capture, "t_capture", "SSL_DetectionFrame.t_capture")?;
    let t_sent_s = time(f.t_sent, "t_sent", "SSL_DetectionFrame.t_sent")?;
    let camera_id = required(f.camera_id, M, "camera_id")?;
    let balls = f.balls.iter().map(ball).collect::<Result<_, _>>()?;
    let mut robots = Vec::with_capacity(f.robots_yellow.len() + f.robots_blue.len());
    for (team, list) in [
        (Team::Yellow, &f.robots_yellow),
        (Team::Blue, &f.robots_blue),
    ] {
        for r in list {
            robots.push(robot(r, team)?);
        }
    }
    Ok(Detection {
        camera_id,
        frame_number,
        t_capture_s,
        t_sent_s,
        balls,
        robots,
    })
}

fn ball(b: &wire::DetectionBall) -> Result<Ball, SslError> {
    const M: &str = "SSL_DetectionBall";
    Ok(Ball {
        confidence: confidence(
            required(b.confidence, M, "confidence")?,
            "SSL_DetectionBall.confidence",
        )?,
        x_m: coordinate(required(b.x, M, "x")?, "SSL_DetectionBall.x")?,
        y_m: coordinate(required(b.y, M, "y")?, "SSL_DetectionBall.y")?,
        z_m: b
            .z
            .map(|z| coordinate(z, "SSL_DetectionBall.z"))
            .transpose()?,
    })
}

fn robot(r: &wire::DetectionRobot, team: Team) -> Result<Robot, SslError> {
    const M: &str = "SSL_DetectionRobot";
    let id = r.robot_id.ok_or(SslError::RobotWithoutId { team })?;
    if id > MAX_ROBOT_ID {
        return Err(SslError::RobotId {
            team,
            id,
            max: MAX_ROBOT_ID,
        });
    }
    let orientation = |o: f32| {
        let field = "SSL_DetectionRobot.orientation";
        bounded(
            f64::from(o),
            field,
            -MAX_ORIENTATION_RAD,
            MAX_ORIENTATION_RAD,
            " rad",
        )
    };
    Ok(Robot {
        team,
        id,
        confidence: confidence(
            required(r.confidence, M, "confidence")?,
            "SSL_DetectionRobot.confidence",
        )?,
        x_m: coordinate(required(r.x, M, "x")?, "SSL_DetectionRobot.x")?,
        y_m: coordinate(required(r.y, M, "y")?, "SSL_DetectionRobot.y")?,
        orientation_rad: r.orientation.map(orientation).transpose()?,
    })
}

fn geometry(g: &wire::GeometryData) -> Result<FieldSize, SslError> {
    const M: &str = "SSL_GeometryFieldSize";
    let f = required(g.field.as_ref(), "SSL_GeometryData", "field")?;
    let max = f64::from(MAX_FIELD_DIMENSION_MM);
    // The playing area must have a size; the goal and the boundary may be absent (zero).
    let dim = |v: Option<i32>, name: &'static str, field: &'static str, min: f64| {
        Ok::<_, SslError>(
            bounded(f64::from(required(v, M, name)?), field, min, max, " mm")? / 1000.0,
        )
    };
    Ok(FieldSize {
        field_length_m: dim(
            f.field_length,
            "field_length",
            "SSL_GeometryFieldSize.field_length",
            1.0,
        )?,
        field_width_m: dim(
            f.field_width,
            "field_width",
            "SSL_GeometryFieldSize.field_width",
            1.0,
        )?,
        goal_width_m: dim(
            f.goal_width,
            "goal_width",
            "SSL_GeometryFieldSize.goal_width",
            0.0,
        )?,
        goal_depth_m: dim(
            f.goal_depth,
            "goal_depth",
            "SSL_GeometryFieldSize.goal_depth",
            0.0,
        )?,
        boundary_width_m: dim(
            f.boundary_width,
            "boundary_width",
            "SSL_GeometryFieldSize.boundary_width",
            0.0,
        )?,
    })
}

/// What one camera's frame said about one object, with where and when it came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sighting<T> {
    /// The camera whose detection won.
    pub camera_id: u32,
    /// That camera's frame number.
    pub frame_number: u32,
    /// That frame's capture time, seconds on the sender's clock.
    pub t_capture_s: f64,
    /// When that frame was sent, seconds on the sender's clock.
    pub t_sent_s: f64,
    /// The detection itself.
    pub detection: T,
}

/// One instant's frames merged: at most one sighting per object.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Merged {
    /// The most confident ball candidate of all cameras.
    pub ball: Option<Sighting<Ball>>,
    /// One sighting per (team, id), sorted by team (yellow first) then id.
    pub robots: Vec<Sighting<Robot>>,
}

/// Merges the frames several cameras sent for the same instant (the caller groups frames by
/// capture time) into one sighting per object: per robot (team, id), and one ball.
///
/// The most confident detection wins outright; ties go to the lower camera id, then to the
/// earlier frame in `frames`. Not a confidence-weighted average: where cameras overlap, their
/// calibrations disagree by a few millimetres, and an average would move a robot whenever the
/// confidences flicker; worse, a pattern misread elsewhere on the field with the same id would
/// pull the average to where no robot is. Weighing sensors against each other is the fusion's
/// job, on sightings. Several ball candidates (a reflection, a second ball) also keep only the
/// most confident one: there is one ball, and tracking candidates over time comes later.
pub fn merge<'a>(frames: impl IntoIterator<Item = &'a Detection>) -> Merged {
    fn better<T>(new: &Sighting<T>, old: &Sighting<T>, conf: fn(&T) -> f64) -> bool {
        let (n, o) = (conf(&new.detection), conf(&old.detection));
        n > o || (n == o && new.camera_id < old.camera_id)
    }
    fn keep<T>(slot: &mut Option<Sighting<T>>, new: Sighting<T>, conf: fn(&T) -> f64) {
        if slot.as_ref().is_none_or(|old| better(&new, old, conf)) {
            *slot = Some(new);
        }
    }
    fn seen<T>(f: &Detection, detection: T) -> Sighting<T> {
        Sighting {
            camera_id: f.camera_id,
            frame_number: f.frame_number,
            t_capture_s: f.t_capture_s,
            t_sent_s: f.t_sent_s,
            detection,
        }
    }
    // One slot per (team, id) the decoder lets through, yellow first: already in the order
    // `Merged` promises, with no map to build per frame. A hand-made detection with a larger
    // id (the decoder refuses them) goes through the slower map.
    const PER_TEAM: usize = MAX_ROBOT_ID as usize + 1;
    let mut ball = None;
    let mut slots: [Option<Sighting<Robot>>; 2 * PER_TEAM] = [None; 2 * PER_TEAM];
    let mut beyond: BTreeMap<(Team, u32), Option<Sighting<Robot>>> = BTreeMap::new();
    for f in frames {
        for &b in &f.balls {
            keep(&mut ball, seen(f, b), |b| b.confidence);
        }
        for &r in &f.robots {
            let slot = match (r.team, usize::try_from(r.id)) {
                (team, Ok(id)) if id < PER_TEAM => &mut slots[team as usize * PER_TEAM + id],
                _ => beyond.entry((r.team, r.id)).or_default(),
            };
            keep(slot, seen(f, r), |r| r.confidence);
        }
    }
    let mut robots: Vec<Sighting<Robot>> = slots.into_iter().flatten().collect();
    if !beyond.is_empty() {
        robots.extend(beyond.into_values().flatten());
        robots.sort_by_key(|s| (s.detection.team, s.detection.id));
    }
    Merged { ball, robots }
}

#[cfg(test)]
mod tests;
