//! The validated application model: what an application file declares, as plain data.
//!
//! Everything that others refer to lives in a [`Set`] keyed by a typed handle
//! ([`EntityHandle`], [`SensorHandle`], …). The loader resolves every id string to a handle once;
//! nothing downstream looks ids up again, and a handle of one kind cannot be passed where another
//! is expected. A value of [`Application`] is consistent by construction of the loader: every
//! handle in it points into its own sets, every robot's kinematics is full rank.

use std::collections::HashMap;
use std::marker::PhantomData;
use std::net::{IpAddr, Ipv4Addr};
use std::path::PathBuf;
use std::time::Duration;

use crate::geometry::{Pose, Twist, Vec2};
use crate::kinematics::Drive;

/// A typed index into a [`Set`].
pub struct Handle<T> {
    index: u32,
    _kind: PhantomData<fn() -> T>,
}

impl<T> Handle<T> {
    /// The handle of the `index`-th element of its set.
    pub const fn from_index(index: usize) -> Self {
        Handle {
            index: index as u32,
            _kind: PhantomData,
        }
    }

    /// Position in its set, for dense per-element tables.
    pub const fn index(self) -> usize {
        self.index as usize
    }
}

impl<T> Clone for Handle<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Handle<T> {}
impl<T> PartialEq for Handle<T> {
    fn eq(&self, o: &Self) -> bool {
        self.index == o.index
    }
}
impl<T> Eq for Handle<T> {}
impl<T> std::hash::Hash for Handle<T> {
    fn hash<H: std::hash::Hasher>(&self, h: &mut H) {
        self.index.hash(h)
    }
}
impl<T> PartialOrd for Handle<T> {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl<T> Ord for Handle<T> {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.index.cmp(&o.index)
    }
}
impl<T> std::fmt::Debug for Handle<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "#{}", self.index)
    }
}

/// Something with an id, stored in a [`Set`].
pub trait Named {
    /// The id the application file gave it.
    fn id(&self) -> &str;
}

/// Elements of one kind in declaration order, addressed by handle or looked up by id.
#[derive(Debug, Clone)]
pub struct Set<T> {
    items: Vec<T>,
    by_id: HashMap<String, Handle<T>>,
}

impl<T> Default for Set<T> {
    fn default() -> Self {
        Set {
            items: Vec::new(),
            by_id: HashMap::new(),
        }
    }
}

impl<T: Named> Set<T> {
    /// Adds an element and returns its handle. An id already present keeps pointing at the
    /// first element (the loader reports duplicates before it builds sets).
    pub fn insert(&mut self, item: T) -> Handle<T> {
        let handle = Handle::from_index(self.items.len());
        self.by_id.entry(item.id().to_owned()).or_insert(handle);
        self.items.push(item);
        handle
    }

    /// The handle of the element with this id.
    pub fn find(&self, id: &str) -> Option<Handle<T>> {
        self.by_id.get(id).copied()
    }
}

impl<T> Set<T> {
    /// The element a handle points to.
    ///
    /// # Panics
    /// If the handle belongs to another set; handles of an [`Application`] always fit it.
    pub fn get(&self, handle: Handle<T>) -> &T {
        &self.items[handle.index()]
    }

    /// Mutable access to the element a handle points to.
    pub fn get_mut(&mut self, handle: Handle<T>) -> &mut T {
        &mut self.items[handle.index()]
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// Every element with its handle, in declaration order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = (Handle<T>, &T)> {
        self.items
            .iter()
            .enumerate()
            .map(|(i, t)| (Handle::from_index(i), t))
    }

    /// Every handle, in declaration order.
    pub fn handles(&self) -> impl ExactSizeIterator<Item = Handle<T>> {
        (0..self.items.len()).map(Handle::from_index)
    }
}

impl<T> std::ops::Index<Handle<T>> for Set<T> {
    type Output = T;
    fn index(&self, h: Handle<T>) -> &T {
        self.get(h)
    }
}

/// Handle of an [`Entity`].
pub type EntityHandle = Handle<Entity>;
/// Handle of a [`Sensor`].
pub type SensorHandle = Handle<Sensor>;
/// Handle of a [`Behaviour`].
pub type BehaviourHandle = Handle<Behaviour>;
/// Handle of a [`Controller`].
pub type ControllerHandle = Handle<Controller>;

/// A whole application: what one application file declares, linked.
#[derive(Debug, Clone, Default)]
pub struct Application {
    /// The root element's `name`, if any.
    pub name: Option<String>,
    /// The file it was loaded from, if it came from a file.
    pub origin: Option<PathBuf>,
    /// Tracked objects and robots.
    pub entities: Set<Entity>,
    /// Position systems.
    pub sensors: Set<Sensor>,
    /// Behaviours ("strategies").
    pub behaviours: Set<Behaviour>,
    /// Physical controllers.
    pub controllers: Set<Controller>,
    /// The `<simulation>` element, if the file has one.
    pub simulation: Option<Simulation>,
    /// Safety settings from the root element.
    pub safety: Safety,
}

/// Safety settings (SPEC §7), attributes of the root `<application>` element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Safety {
    /// A robot whose own position is older than this is commanded to zero (`staleAfter`).
    pub stale_after: Duration,
    /// A robot that has had no new command for this long is commanded to zero
    /// (`commandTimeout`).
    pub command_timeout: Duration,
}

impl Default for Safety {
    fn default() -> Self {
        Safety {
            stale_after: Duration::from_millis(250),
            command_timeout: Duration::from_millis(500),
        }
    }
}

/// One measured pose of one entity by one sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// The sensor that measured it.
    pub sensor: SensorHandle,
    /// The entity measured.
    pub entity: EntityHandle,
    /// The measured pose.
    pub pose: Pose,
    /// When it was measured (capture time, not arrival time).
    pub measured_at: Duration,
}

impl Application {
    /// The robots among the entities, with their handles.
    pub fn robots(&self) -> impl Iterator<Item = (EntityHandle, &Entity, &Robot)> {
        self.entities
            .iter()
            .filter_map(|(h, e)| e.robot().map(|r| (h, e, r)))
    }

    /// The entities whose position comes straight from `sensor` (their `positionId`).
    pub fn entities_of(&self, sensor: SensorHandle) -> impl Iterator<Item = EntityHandle> + '_ {
        self.entities
            .iter()
            .filter(move |(_, e)| e.sensor == sensor)
            .map(|(h, _)| h)
    }

    /// The entities a sensor has to measure: those whose `positionId` it is, those a network
    /// client `track`s, the managed entity of every fusion that fuses it, and that of every
    /// predictor that references it. Each once, in entity order. Empty for fusions and
    /// predictors themselves, which measure nothing.
    pub fn measured_by(&self, sensor: SensorHandle) -> Vec<EntityHandle> {
        if !self.sensors[sensor].is_measuring() {
            return Vec::new();
        }
        let mut wanted = vec![false; self.entities.len()];
        for h in self.entities_of(sensor) {
            wanted[h.index()] = true;
        }
        if let SensorKind::Global(g) = &self.sensors[sensor].kind {
            for h in g.tracked() {
                wanted[h.index()] = true;
            }
        }
        for (_, s) in self.sensors.iter() {
            match &s.kind {
                SensorKind::Fusion(f) if f.fused.contains(&sensor) => {
                    wanted[f.managed.index()] = true
                }
                SensorKind::Prediction(p) if p.reference == Some(sensor) => {
                    wanted[p.managed.index()] = true
                }
                _ => {}
            }
        }
        self.entities
            .handles()
            .filter(|h| wanted[h.index()])
            .collect()
    }
}

/// A tracked object: a ball, an obstacle, or a robot.
#[derive(Debug, Clone)]
pub struct Entity {
    /// Unique id.
    pub id: String,
    /// The sensor whose measurements give its position (`positionId`).
    pub sensor: SensorHandle,
    /// What kind of entity, and for robots everything needed to command them.
    pub kind: EntityKind,
}

impl Named for Entity {
    fn id(&self) -> &str {
        &self.id
    }
}

impl Entity {
    /// The robot part, if this entity is a robot.
    pub fn robot(&self) -> Option<&Robot> {
        match &self.kind {
            EntityKind::Robot(r) => Some(r),
            EntityKind::Object { .. } => None,
        }
    }
}

/// What an entity is.
#[derive(Debug, Clone)]
pub enum EntityKind {
    /// `Entity` or `GeneralEntity`: tracked, never commanded.
    Object {
        /// True when declared as `GeneralEntity`.
        general: bool,
    },
    /// Any robot kind: can be commanded.
    Robot(Robot),
}

/// A robot: its drive (kinematics), its limits and how commands reach it.
#[derive(Debug, Clone)]
pub struct Robot {
    /// Wheel geometry, or none for a holonomic robot.
    pub drive: Drive,
    /// Speed limits.
    pub limits: Limits,
    /// The physical robot commands are sent to, if declared.
    pub physical: Option<PhysicalRobot>,
}

/// Speed limits: the kinematics' own type, which applies them ([`Drive::command`]).
pub use crate::kinematics::Limits;

/// A 48-bit Bluetooth MAC address.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct MacAddress(pub [u8; 6]);

impl std::fmt::Display for MacAddress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let b = self.0;
        write!(
            f,
            "{:02X}:{:02X}:{:02X}:{:02X}:{:02X}:{:02X}",
            b[0], b[1], b[2], b[3], b[4], b[5]
        )
    }
}

impl std::str::FromStr for MacAddress {
    type Err = ();
    /// `00:16:53:01:4E:3B` or `00-16-53-01-4E-3B`, any case.
    fn from_str(s: &str) -> Result<Self, ()> {
        let parts: Vec<&str> = s.split([':', '-']).collect();
        if parts.len() != 6 {
            return Err(());
        }
        let mut out = [0u8; 6];
        for (o, p) in out.iter_mut().zip(parts) {
            if p.len() != 2 {
                return Err(());
            }
            *o = u8::from_str_radix(p, 16).map_err(|_| ())?;
        }
        Ok(MacAddress(out))
    }
}

/// The hardware a robot's commands go to.
#[derive(Debug, Clone, PartialEq)]
pub enum PhysicalRobot {
    /// A LEGO NXT brick reached through an [`ControllerKind::Nxt`] communication server.
    Nxt {
        /// The brick's Bluetooth address.
        mac: MacAddress,
        /// The controller that relays to it.
        controller: ControllerHandle,
    },
    /// A robot of an SSL simulator, driven through a [`ControllerKind::GrSim`].
    GrSim {
        /// Its team's colour.
        team: SimTeam,
        /// Its id in that team, 0–15.
        robot: u8,
        /// What is sent: the body twist or its wheel speeds.
        mode: GrSimMode,
        /// The controller that sends its commands.
        controller: ControllerHandle,
    },
}

impl PhysicalRobot {
    /// The controller this robot's commands go through.
    pub fn controller(&self) -> ControllerHandle {
        match self {
            PhysicalRobot::Nxt { controller, .. } | PhysicalRobot::GrSim { controller, .. } => {
                *controller
            }
        }
    }
}

/// A team of an SSL simulator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SimTeam {
    /// The blue team.
    Blue,
    /// The yellow team.
    Yellow,
}

/// What a `GrSimRobot` is sent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GrSimMode {
    /// The body twist (forward, left, counter-clockwise).
    Velocity,
    /// The wheel speeds of the robot's own kinematics (four wheels, rad/s).
    Wheels,
}

/// The wire protocol of a [`ControllerKind::GrSim`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GrSimProtocol {
    /// grSim's own `grSim_Packet`, one port for both teams.
    GrSim,
    /// The common SSL simulation protocol (`RobotControl`), one port per team.
    Simulation,
}

impl GrSimProtocol {
    /// Where a team's commands go when no `port` is given: grSim's 20011 for both teams, the
    /// simulation protocol's 10301 (blue) and 10302 (yellow).
    pub fn default_port(self, team: SimTeam) -> u16 {
        match (self, team) {
            (GrSimProtocol::GrSim, _) => 20011,
            (GrSimProtocol::Simulation, SimTeam::Blue) => 10301,
            (GrSimProtocol::Simulation, SimTeam::Yellow) => 10302,
        }
    }
}

/// A physical controller: how wheel speeds leave this process.
#[derive(Debug, Clone)]
pub struct Controller {
    /// Unique id.
    pub id: String,
    /// Kind and settings.
    pub kind: ControllerKind,
}

impl Named for Controller {
    fn id(&self) -> &str {
        &self.id
    }
}

/// Kinds of physical controller.
#[derive(Debug, Clone, PartialEq)]
pub enum ControllerKind {
    /// The NXT communication server (SPEC §8).
    Nxt {
        /// Host name or IP address of the server (`ipServer`).
        host: String,
        /// TCP/UDP port of the server (`portServer`).
        port: u16,
        /// How often the latest wheel speeds are sent.
        period: Duration,
    },
    /// An SSL simulator: grSim or one speaking the SSL simulation protocol (SPEC §8).
    GrSim {
        /// Host name or IP address of the simulator.
        address: String,
        /// The port given, or `None` for the protocol's default (20011; 10301 blue, 10302
        /// yellow).
        port: Option<u16>,
        /// Which protocol it speaks.
        protocol: GrSimProtocol,
    },
}

/// A position system (SPEC §5).
#[derive(Debug, Clone)]
pub struct Sensor {
    /// Unique id.
    pub id: String,
    /// Trust in its measurements, in [0, 1].
    pub confidence: f64,
    /// How often it produces a measurement.
    pub period: Duration,
    /// Kind and kind-specific settings.
    pub kind: SensorKind,
}

impl Named for Sensor {
    fn id(&self) -> &str {
        &self.id
    }
}

impl Sensor {
    /// True for sensors that measure the world themselves (plain and global ones), as opposed
    /// to fusions and predictors, which compute from other sensors.
    pub fn is_measuring(&self) -> bool {
        matches!(self.kind, SensorKind::Plain | SensorKind::Global(_))
    }
}

/// Kinds of sensor.
#[derive(Debug, Clone, PartialEq)]
pub enum SensorKind {
    /// Positions are pushed to it (API, dashboard, tests, the simulator).
    Plain,
    /// Measures the global poses of many entities at once.
    Global(GlobalSource),
    /// Combines the latest measurements of several sensors of one entity.
    Fusion(Fusion),
    /// Predicts an entity's pose from its last measurement and its twist.
    Prediction(Prediction),
}

/// Where a `GlobalPositionSensor`'s measurements come from.
#[derive(Debug, Clone, PartialEq)]
pub enum GlobalSource {
    /// No concrete source: fed like a plain sensor (and by simulated vision in `sim`).
    Bare,
    /// `SslVisionClient`: RoboCup SSL-Vision `SSL_WrapperPacket`s over UDP (SPEC §11).
    SslVision {
        /// Where its datagrams arrive.
        endpoint: Endpoint,
        /// Which detected robot or ball is which entity.
        tracks: Vec<Track<SslObject>>,
    },
    /// `DoraemonClient`: the Doraemon system's ASCII datagrams over UDP.
    Doraemon {
        /// Where its datagrams arrive.
        endpoint: Endpoint,
        /// Which named object is which entity; names are whitespace-free tokens.
        tracks: Vec<Track<String>>,
    },
}

impl GlobalSource {
    /// The default SSL-Vision endpoint: multicast group 224.5.23.2, port 10006 (SPEC §11).
    pub const SSL_VISION_DEFAULT: Endpoint = Endpoint {
        address: IpAddr::V4(Ipv4Addr::new(224, 5, 23, 2)),
        port: 10006,
        interface: None,
    };

    /// The default Doraemon endpoint. Doraemon has no published standard port, so this is our
    /// choice: every local address (0.0.0.0, unicast or broadcast), port 10100, clear of the
    /// SSL ports (10003 referee, 10006 vision, 10010 tracker, 10020 grSim vision).
    pub const DORAEMON_DEFAULT: Endpoint = Endpoint {
        address: IpAddr::V4(Ipv4Addr::UNSPECIFIED),
        port: 10100,
        interface: None,
    };

    /// The entities its tracks map objects to, in track order (empty for a bare source).
    pub fn tracked(&self) -> Vec<EntityHandle> {
        match self {
            GlobalSource::Bare => Vec::new(),
            GlobalSource::SslVision { tracks, .. } => tracks.iter().map(|t| t.entity).collect(),
            GlobalSource::Doraemon { tracks, .. } => tracks.iter().map(|t| t.entity).collect(),
        }
    }

    /// The network endpoint, for a networked source.
    pub fn endpoint(&self) -> Option<&Endpoint> {
        match self {
            GlobalSource::Bare => None,
            GlobalSource::SslVision { endpoint, .. } | GlobalSource::Doraemon { endpoint, .. } => {
                Some(endpoint)
            }
        }
    }
}

/// Where a network vision client listens.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Endpoint {
    /// A multicast group to join, or a local (unicast, or unspecified) address to bind.
    pub address: IpAddr,
    /// UDP port, never 0.
    pub port: u16,
    /// The local IPv4 address of the network interface a multicast group is joined on; `None`
    /// is the system's default interface. Only given with an IPv4 multicast `address`.
    pub interface: Option<Ipv4Addr>,
}

impl Endpoint {
    /// True when `address` is a multicast group (joined), false when it is bound.
    pub fn is_multicast(&self) -> bool {
        self.address.is_multicast()
    }
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Display::fmt(&std::net::SocketAddr::new(self.address, self.port), f)
    }
}

/// One `<track>`: the object a vision system reports, and the entity it is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Track<O> {
    /// The object as the vision system names it.
    pub object: O,
    /// The entity it is.
    pub entity: EntityHandle,
}

/// An object SSL-Vision detects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SslObject {
    /// A robot of one team, by its pattern's number.
    Robot {
        /// Its team's colour.
        team: Team,
        /// Its number, 0..=[`SslObject::MAX_ROBOT`].
        number: u8,
    },
    /// The ball (the most confident detection when several are seen).
    Ball,
}

impl SslObject {
    /// The largest robot number an SSL pattern set has (16 patterns per team).
    pub const MAX_ROBOT: u8 = 15;
}

impl std::fmt::Display for SslObject {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SslObject::Robot { team, number } => write!(f, "{} robot {number}", team.name()),
            SslObject::Ball => f.write_str("the ball"),
        }
    }
}

/// An SSL team colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Team {
    /// Blue (`robots_blue`).
    Blue,
    /// Yellow (`robots_yellow`).
    Yellow,
}

impl Team {
    /// The name the file uses (`team="blue"`).
    pub fn name(self) -> &'static str {
        match self {
            Team::Blue => "blue",
            Team::Yellow => "yellow",
        }
    }
}

/// How a fusion combines its inputs.
#[derive(Debug, Clone, PartialEq)]
pub enum FusionMethod {
    /// Confidence-weighted mean of the fresh measurements (`SensorFusion`,
    /// `AverageSensorFusion`).
    Average,
    /// The first fused sensor, in declared order, with a measurement younger than the threshold
    /// (the seed's `FashionSensorFusion`).
    FirstFresh {
        /// `checkThreshold`.
        check_threshold: Duration,
    },
    /// A Kalman filter over pose and velocity (`KalmanSensorFusion`, beyond the seed).
    Kalman(Kalman),
}

/// A `KalmanSensorFusion`'s settings (docs/application-file.md has the model and the defaults).
#[derive(Debug, Clone, PartialEq)]
pub struct Kalman {
    /// Process noise: 1σ of the unmodelled acceleration, m/s² (`acceleration`).
    pub acceleration: f64,
    /// Process noise of the heading: 1σ of the unmodelled angular acceleration, rad/s²
    /// (`angularAcceleration`).
    pub angular_acceleration: f64,
    /// Outlier gate: the probability mass of the innovation's χ² distribution kept
    /// (`gate`); 1 keeps everything.
    pub gate: f64,
    /// After this many measurements rejected in a row, the filter starts again from the
    /// last one (`resetAfter`).
    pub reset_after: u32,
    /// Each fused sensor's noise, one per [`Fusion::fused`] entry, in the same order.
    pub noise: Vec<InputNoise>,
}

impl Kalman {
    /// Default `acceleration`: 2 m/s², a robot's ordinary manoeuvring (a small-size-league
    /// robot peaks near 3–4 m/s²; a kick or a collision is left to the gate and the restart).
    pub const DEFAULT_ACCELERATION: f64 = 2.0;
    /// Default `angularAcceleration`: 20 rad/s².
    pub const DEFAULT_ANGULAR_ACCELERATION: f64 = 20.0;
    /// Default `gate`: χ² 99 %.
    pub const DEFAULT_GATE: f64 = 0.99;
    /// Default `resetAfter`.
    pub const DEFAULT_RESET_AFTER: u32 = 5;
    /// Position noise (1σ, m) of a fused sensor of confidence 1 without `noise`; a confidence
    /// c gives the variance `σ² / c`, so simultaneous measurements are weighed as the average
    /// fusion weighs them.
    pub const DEFAULT_NOISE_M: f64 = 0.01;
    /// Heading noise (1σ, rad) of a fused sensor of confidence 1 without `angleNoise`.
    pub const DEFAULT_ANGLE_NOISE_RAD: f64 = 0.03;

    /// The defaults for `inputs` fused sensors, all weighed by confidence.
    pub fn new(inputs: usize) -> Kalman {
        Kalman {
            acceleration: Kalman::DEFAULT_ACCELERATION,
            angular_acceleration: Kalman::DEFAULT_ANGULAR_ACCELERATION,
            gate: Kalman::DEFAULT_GATE,
            reset_after: Kalman::DEFAULT_RESET_AFTER,
            noise: vec![InputNoise::default(); inputs],
        }
    }
}

/// What a Kalman fusion assumes of one fused sensor's measurements of its entity; what is not
/// given comes from the sensor's confidence.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct InputNoise {
    /// Position noise, 1σ per axis, m (`noise`).
    pub position_m: Option<f64>,
    /// Heading noise, 1σ, rad (`angleNoise`).
    pub angle_rad: Option<f64>,
}

/// A fusion's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Fusion {
    /// The entity whose measurements are fused (`managedEntityId`).
    pub managed: EntityHandle,
    /// The fused sensors, in declared order (`fusionedSensorId`).
    pub fused: Vec<SensorHandle>,
    /// How they are combined.
    pub method: FusionMethod,
    /// True when declared as the bare `SensorFusion` type.
    pub bare: bool,
}

/// A predictor's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// The entity whose pose is predicted (`managedEntityId`).
    pub managed: EntityHandle,
    /// The sensor whose last measurement the prediction starts from (`referenceSensorId`);
    /// `None` means the entity's own last pose.
    pub reference: Option<SensorHandle>,
}

/// A behaviour ("strategy", SPEC §6).
#[derive(Debug, Clone)]
pub struct Behaviour {
    /// Unique id.
    pub id: String,
    /// How often it runs (default 16 ms).
    pub period: Duration,
    /// When it runs: on its period only, or also as soon as fresh data arrives.
    pub tick: TickMode,
    /// The robots it commands, in declared order.
    pub controlled: Vec<EntityHandle>,
    /// Other entities whose positions it reads.
    pub referenced: Vec<EntityHandle>,
    /// Kind and settings.
    pub kind: BehaviourKind,
}

/// When a behaviour ticks (`<strategy tick="…">`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum TickMode {
    /// Every `period`, as the seed's runner threads (`tick="period"`, the default). A pose
    /// that arrives waits for the next tick: up to a period of delay.
    #[default]
    Period,
    /// As soon as a new pose of any entity it reads (its robots and referenced entities)
    /// has been taken in, and every `period` when none comes (`tick="onData"`): the least
    /// delay from a camera to the wheels.
    OnData,
}

impl Named for Behaviour {
    fn id(&self) -> &str {
        &self.id
    }
}

impl Behaviour {
    /// The default `period` of a behaviour.
    pub const DEFAULT_PERIOD: Duration = Duration::from_millis(16);

    /// Every entity whose pose a tick needs: controlled robots, referenced entities, and
    /// entities named by field dots or waypoints, each once, in that order.
    pub fn needed_entities(&self) -> Vec<EntityHandle> {
        let mut out: Vec<EntityHandle> = Vec::new();
        let mut push = |h: EntityHandle| {
            if !out.contains(&h) {
                out.push(h)
            }
        };
        self.controlled.iter().copied().for_each(&mut push);
        self.referenced.iter().copied().for_each(&mut push);
        match &self.kind {
            BehaviourKind::Fields(fields) => fields
                .iter()
                .flat_map(Field::dots)
                .filter_map(Dot::entity)
                .for_each(&mut push),
            BehaviourKind::Waypoints(w) => w
                .waypoints
                .iter()
                .filter_map(Dot::entity)
                .for_each(&mut push),
            BehaviourKind::Hold
            | BehaviourKind::Java { .. }
            | BehaviourKind::Native { .. }
            | BehaviourKind::Script { .. } => {}
        }
        out
    }
}

/// Kinds of behaviour.
#[derive(Debug, Clone, PartialEq)]
pub enum BehaviourKind {
    /// The base `Strategy`: holds its robots still.
    Hold,
    /// `PotentialFieldsStrategy`: the sum of the fields at each robot.
    Fields(Vec<Field>),
    /// `WaypointsStrategy`.
    Waypoints(Waypoints),
    /// `JavaStrategy`: user code compiled at run time, run in a child JVM.
    Java {
        /// The source file, resolved relative to the application file.
        file: PathBuf,
    },
    /// `RustStrategy`: a behaviour written in Rust by the user and registered with the runtime
    /// under `name` (`Registry::register_native`).
    Native {
        /// The name it was registered under.
        name: String,
    },
    /// `ScriptStrategy`: a sandboxed script (crates/user), with its per-tick limits.
    Script {
        /// The script, resolved relative to the application file.
        file: PathBuf,
        /// `budget`: the most Lua instructions one tick may run; `None` for the engine's default.
        budget: Option<u64>,
        /// `memory`: the script's memory cap in bytes; `None` for the engine's default.
        memory_bytes: Option<u64>,
    },
}

impl BehaviourKind {
    /// The user's source file of a kind that has one (`JavaStrategy`, `ScriptStrategy`): the file `run` watches
    /// for hot reload.
    pub fn source_file(&self) -> Option<&std::path::Path> {
        match self {
            BehaviourKind::Java { file } | BehaviourKind::Script { file, .. } => Some(file),
            _ => None,
        }
    }

    /// The key the runtime's registry builds this kind by: its `xsi:type`, and for a
    /// `RustStrategy` its registered name (`RustStrategy:name`).
    pub fn key(&self) -> std::borrow::Cow<'static, str> {
        match self {
            BehaviourKind::Hold => "Strategy".into(),
            BehaviourKind::Fields(_) => "PotentialFieldsStrategy".into(),
            BehaviourKind::Waypoints(_) => "WaypointsStrategy".into(),
            BehaviourKind::Java { .. } => "JavaStrategy".into(),
            BehaviourKind::Script { .. } => "ScriptStrategy".into(),
            BehaviourKind::Native { name } => format!("RustStrategy:{name}").into(),
        }
    }
}

/// A point that is either fixed or wherever an entity currently is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Dot {
    /// A fixed point, metres.
    Static(Vec2),
    /// The current position of an entity.
    Entity(EntityHandle),
}

impl Dot {
    /// The entity, for an entity dot.
    pub fn entity(&self) -> Option<EntityHandle> {
        match self {
            Dot::Entity(h) => Some(*h),
            Dot::Static(_) => None,
        }
    }
}

/// Distance window and magnitude ramp shared by circle and half-plane fields.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// Distance where the field starts acting, metres.
    pub min_width: f64,
    /// Distance beyond which it stops acting, metres.
    pub max_width: f64,
    /// Magnitude at `min_width` (negative attracts, positive repels).
    pub pow_start: f64,
    /// Magnitude at `max_width`.
    pub pow_end: f64,
}

/// One potential field.
#[derive(Debug, Clone, PartialEq)]
pub enum Field {
    /// `FieldCircle`: radial field around a dot.
    Circle {
        /// Centre.
        center: Dot,
        /// Window and ramp.
        window: Window,
    },
    /// `FieldUniform`: the same vector everywhere.
    Uniform {
        /// (vX, vY), m/s.
        value: Vec2,
    },
    /// `FieldSemiPlane`: acts on one side of the line P1 → P2.
    SemiPlane {
        /// First point of the line.
        p1: Dot,
        /// Second point of the line.
        p2: Dot,
        /// Direction of the field, radians counter-clockwise from unit(P2 − P1).
        angle: f64,
        /// Window and ramp, over the perpendicular distance to the line.
        window: Window,
    },
}

impl Field {
    /// The dots this field depends on.
    pub fn dots(&self) -> impl Iterator<Item = &Dot> {
        let (a, b) = match self {
            Field::Circle { center, .. } => (Some(center), None),
            Field::Uniform { .. } => (None, None),
            Field::SemiPlane { p1, p2, .. } => (Some(p1), Some(p2)),
        };
        a.into_iter().chain(b)
    }
}

/// `WaypointsStrategy` settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoints {
    /// Distance at which a waypoint counts as reached, metres (> 0).
    pub epsilon: f64,
    /// How many tours to make (ignored when `looping`).
    pub laps: u32,
    /// Tour forever.
    pub looping: bool,
    /// Cruising speed, m/s.
    pub speed: f64,
    /// The tour, in order (at least one).
    pub waypoints: Vec<Dot>,
}

/// The `<simulation>` element (SPEC §12).
#[derive(Debug, Clone, PartialEq)]
pub struct Simulation {
    /// Random seed for noise and drop-outs.
    pub seed: u64,
    /// Field length along X, metres; walls at ±length/2.
    pub field_length: f64,
    /// Field width along Y, metres; walls at ±width/2.
    pub field_width: f64,
    /// Start poses and body sizes.
    pub places: Vec<Place>,
    /// Simulated vision settings per sensor.
    pub vision: Vec<VisionNoise>,
}

impl Default for Simulation {
    fn default() -> Self {
        Simulation {
            seed: 0,
            field_length: 9.0,
            field_width: 6.0,
            places: Vec::new(),
            vision: Vec::new(),
        }
    }
}

/// A `<place>`: how an entity starts in simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Place {
    /// The entity placed.
    pub entity: EntityHandle,
    /// Start pose (θ defaults to 0); `None` starts it at a default spot.
    pub pose: Option<Pose>,
    /// Body radius in metres, if given.
    pub radius_m: Option<f64>,
    /// Its kind of body, if declared (`body="ball"`); see [`BodyKind::default_for`].
    pub body: Option<BodyKind>,
    /// Global-frame velocity at t = 0 (`vx`, `vy`, `omega`): a kicked ball. Zero for robots,
    /// which move only by their wheels.
    pub twist: Twist,
}

impl Place {
    /// A place with a start pose and nothing else declared.
    pub fn at(entity: EntityHandle, pose: Pose) -> Place {
        Place {
            entity,
            pose: Some(pose),
            radius_m: None,
            body: None,
            twist: Twist::ZERO,
        }
    }
}

/// What kind of physical body an entity is in the simulator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BodyKind {
    /// A commandable disc: every robot, and only robots.
    Robot,
    /// A light ball that rolls, bounces and slows down by rolling friction.
    Ball,
    /// A heavy, strongly damped disc.
    Obstacle,
}

impl BodyKind {
    /// The kind of an entity whose `<place>` declares none: a robot is a robot; an object whose
    /// id contains "ball" (in any case) is a ball, as in the seed's `idBall`; any other object
    /// is an obstacle.
    pub fn default_for(entity: &Entity) -> BodyKind {
        match entity.kind {
            EntityKind::Robot(_) => BodyKind::Robot,
            EntityKind::Object { .. } if entity.id.to_ascii_lowercase().contains("ball") => {
                BodyKind::Ball
            }
            EntityKind::Object { .. } => BodyKind::Obstacle,
        }
    }

    /// Body radius without a `<place radius=…>`, metres: a small-size-league robot (0.09), a
    /// golf ball (0.0215), an obstacle (0.1).
    pub const fn default_radius_m(self) -> f64 {
        match self {
            BodyKind::Robot => 0.09,
            BodyKind::Ball => 0.0215,
            BodyKind::Obstacle => 0.1,
        }
    }

    /// The name the file uses (`body="ball"`).
    pub fn name(self) -> &'static str {
        match self {
            BodyKind::Robot => "robot",
            BodyKind::Ball => "ball",
            BodyKind::Obstacle => "obstacle",
        }
    }
}

impl Simulation {
    /// The `<place>` of an entity, if it has one.
    pub fn place(&self, entity: EntityHandle) -> Option<&Place> {
        self.places.iter().find(|p| p.entity == entity)
    }

    /// An entity's kind of body: declared in its `<place>`, or [`BodyKind::default_for`].
    pub fn body_kind(&self, app: &Application, entity: EntityHandle) -> BodyKind {
        self.place(entity)
            .and_then(|p| p.body)
            .unwrap_or_else(|| BodyKind::default_for(&app.entities[entity]))
    }

    /// An entity's body radius: declared in its `<place>`, or its kind's default.
    pub fn radius_m(&self, app: &Application, entity: EntityHandle) -> f64 {
        self.place(entity)
            .and_then(|p| p.radius_m)
            .unwrap_or_else(|| self.body_kind(app, entity).default_radius_m())
    }

    /// Every entity's kind of body and radius, by entity index, as [`Simulation::body_kind`]
    /// and [`Simulation::radius_m`] give them, in one pass (for thousands of bodies). Places
    /// of entities the application does not have are ignored; the first place of an entity
    /// counts.
    pub fn bodies(&self, app: &Application) -> Vec<(BodyKind, f64)> {
        let mut declared: Vec<Option<&Place>> = vec![None; app.entities.len()];
        for p in &self.places {
            if let Some(slot) = declared.get_mut(p.entity.index()) {
                slot.get_or_insert(p);
            }
        }
        app.entities
            .iter()
            .zip(declared)
            .map(|((_, e), place)| {
                let kind = place
                    .and_then(|p| p.body)
                    .unwrap_or_else(|| BodyKind::default_for(e));
                let radius = place
                    .and_then(|p| p.radius_m)
                    .unwrap_or(kind.default_radius_m());
                (kind, radius)
            })
            .collect()
    }
}

/// A `<vision>`: how simulated vision measures for one sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VisionNoise {
    /// The measuring sensor.
    pub sensor: SensorHandle,
    /// Standard deviation of position noise, metres.
    pub noise_m: f64,
    /// Standard deviation of heading noise, radians.
    pub angle_noise_rad: f64,
    /// Delay between the measurement and its delivery.
    pub latency: Duration,
    /// Probability that a measurement is lost, [0, 1].
    pub drop_rate: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn object(id: &str) -> Entity {
        Entity {
            id: id.into(),
            sensor: Handle::from_index(0),
            kind: EntityKind::Object { general: false },
        }
    }

    #[test]
    fn undeclared_bodies_are_balls_when_their_id_says_so() {
        assert_eq!(BodyKind::default_for(&object("idBall")), BodyKind::Ball);
        assert_eq!(BodyKind::default_for(&object("BALL2")), BodyKind::Ball);
        assert_eq!(
            BodyKind::default_for(&object("obstacle1")),
            BodyKind::Obstacle
        );
        let robot = Entity {
            kind: EntityKind::Robot(Robot {
                drive: Drive::Holonomic,
                limits: Limits::default(),
                physical: None,
            }),
            ..object("ballbot")
        };
        assert_eq!(BodyKind::default_for(&robot), BodyKind::Robot);
    }

    #[test]
    fn a_declared_body_and_radius_win_over_the_defaults() {
        let mut app = Application::default();
        let a = app.entities.insert(object("idBall"));
        let b = app.entities.insert(object("crate"));
        let sim = Simulation {
            places: vec![Place {
                body: Some(BodyKind::Ball),
                radius_m: Some(0.05),
                ..Place::at(b, Pose::new(0.0, 0.0, 0.0))
            }],
            ..Simulation::default()
        };
        assert_eq!(sim.body_kind(&app, a), BodyKind::Ball);
        assert_eq!(sim.radius_m(&app, a), 0.0215);
        assert_eq!(sim.body_kind(&app, b), BodyKind::Ball);
        assert_eq!(sim.radius_m(&app, b), 0.05);
        assert_eq!(
            sim.bodies(&app),
            vec![(BodyKind::Ball, 0.0215), (BodyKind::Ball, 0.05)]
        );
    }
}
