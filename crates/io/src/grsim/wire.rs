//! grSim's and the SSL simulation protocol's messages as they are on the wire, one struct per
//! message of `proto/grSim_*.proto` and `proto/ssl_simulation_robot_*.proto`, written by hand
//! with `prost`'s derive (no `protoc`, no build script), like [`crate::ssl::wire`].
//!
//! What we send sets every `required` field (proto2 receivers refuse a message without one),
//! so those are plain values here; what we read is all `Option`, since prost does not enforce
//! `required` and a missing field must not read as a silent zero.

/// `grSim_Packet`: one command datagram to grSim.
#[derive(Clone, PartialEq, prost::Message)]
pub struct GrSimPacket {
    /// `commands = 1`.
    #[prost(message, optional, tag = "1")]
    pub commands: Option<GrSimCommands>,
}

/// `grSim_Commands`: one team's robot commands.
#[derive(Clone, PartialEq, prost::Message)]
pub struct GrSimCommands {
    /// `timestamp = 1`, required; seconds on the sender's clock.
    #[prost(double, required, tag = "1")]
    pub timestamp: f64,
    /// `isteamyellow = 2`, required.
    #[prost(bool, required, tag = "2")]
    pub isteamyellow: bool,
    /// `robot_commands = 3`.
    #[prost(message, repeated, tag = "3")]
    pub robot_commands: Vec<GrSimRobotCommand>,
}

/// `grSim_Robot_Command`: one robot's command.
#[derive(Clone, PartialEq, prost::Message)]
pub struct GrSimRobotCommand {
    /// `id = 1`, required.
    #[prost(uint32, required, tag = "1")]
    pub id: u32,
    /// `kickspeedx = 2`, required, m/s.
    #[prost(float, required, tag = "2")]
    pub kickspeedx: f32,
    /// `kickspeedz = 3`, required, m/s.
    #[prost(float, required, tag = "3")]
    pub kickspeedz: f32,
    /// `veltangent = 4`, required, m/s forward.
    #[prost(float, required, tag = "4")]
    pub veltangent: f32,
    /// `velnormal = 5`, required, m/s to the left.
    #[prost(float, required, tag = "5")]
    pub velnormal: f32,
    /// `velangular = 6`, required, rad/s counter-clockwise.
    #[prost(float, required, tag = "6")]
    pub velangular: f32,
    /// `spinner = 7`, required.
    #[prost(bool, required, tag = "7")]
    pub spinner: bool,
    /// `wheelsspeed = 8`, required: the wheel speeds below instead of the velocities.
    #[prost(bool, required, tag = "8")]
    pub wheelsspeed: bool,
    /// `wheel1 = 9`, rad/s.
    #[prost(float, optional, tag = "9")]
    pub wheel1: Option<f32>,
    /// `wheel2 = 10`, rad/s.
    #[prost(float, optional, tag = "10")]
    pub wheel2: Option<f32>,
    /// `wheel3 = 11`, rad/s.
    #[prost(float, optional, tag = "11")]
    pub wheel3: Option<f32>,
    /// `wheel4 = 12`, rad/s.
    #[prost(float, optional, tag = "12")]
    pub wheel4: Option<f32>,
}

/// `RobotControl`: one team's robot commands to a simulator.
#[derive(Clone, PartialEq, prost::Message)]
pub struct RobotControl {
    /// `robot_commands = 1`.
    #[prost(message, repeated, tag = "1")]
    pub robot_commands: Vec<RobotCommand>,
}

/// `RobotCommand`: one robot's command.
#[derive(Clone, PartialEq, prost::Message)]
pub struct RobotCommand {
    /// `id = 1`, required.
    #[prost(uint32, required, tag = "1")]
    pub id: u32,
    /// `move_command = 2`.
    #[prost(message, optional, tag = "2")]
    pub move_command: Option<RobotMoveCommand>,
}

/// `RobotMoveCommand`: the protocol's `oneof command`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct RobotMoveCommand {
    /// The one move set.
    #[prost(oneof = "MoveCommand", tags = "1, 2")]
    pub command: Option<MoveCommand>,
}

/// The kinds of move we send.
#[derive(Clone, PartialEq, prost::Oneof)]
pub enum MoveCommand {
    /// `wheel_velocity = 1`.
    #[prost(message, tag = "1")]
    WheelVelocity(MoveWheelVelocity),
    /// `local_velocity = 2`.
    #[prost(message, tag = "2")]
    LocalVelocity(MoveLocalVelocity),
}

/// `MoveWheelVelocity`: wheel rim speeds, m/s.
#[derive(Clone, PartialEq, prost::Message)]
pub struct MoveWheelVelocity {
    /// `front_right = 1`, required.
    #[prost(float, required, tag = "1")]
    pub front_right: f32,
    /// `back_right = 2`, required.
    #[prost(float, required, tag = "2")]
    pub back_right: f32,
    /// `back_left = 3`, required.
    #[prost(float, required, tag = "3")]
    pub back_left: f32,
    /// `front_left = 4`, required.
    #[prost(float, required, tag = "4")]
    pub front_left: f32,
}

/// `MoveLocalVelocity`: the body twist.
#[derive(Clone, PartialEq, prost::Message)]
pub struct MoveLocalVelocity {
    /// `forward = 1`, required, m/s.
    #[prost(float, required, tag = "1")]
    pub forward: f32,
    /// `left = 2`, required, m/s.
    #[prost(float, required, tag = "2")]
    pub left: f32,
    /// `angular = 3`, required, rad/s counter-clockwise.
    #[prost(float, required, tag = "3")]
    pub angular: f32,
}

/// `RobotControlResponse`: the simulator's answer to a [`RobotControl`].
#[derive(Clone, PartialEq, prost::Message)]
pub struct RobotControlResponse {
    /// `errors = 1`.
    #[prost(message, repeated, tag = "1")]
    pub errors: Vec<SimulatorError>,
    /// `feedback = 2`.
    #[prost(message, repeated, tag = "2")]
    pub feedback: Vec<RobotFeedback>,
}

/// `SimulatorError`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct SimulatorError {
    /// `code = 1`: unique per simulator.
    #[prost(string, optional, tag = "1")]
    pub code: Option<String>,
    /// `message = 2`: human readable.
    #[prost(string, optional, tag = "2")]
    pub message: Option<String>,
}

/// `RobotFeedback`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct RobotFeedback {
    /// `id = 1`, required.
    #[prost(message, optional, tag = "1")]
    pub id: Option<RobotId>,
    /// `dribbler_ball_contact = 2`.
    #[prost(bool, optional, tag = "2")]
    pub dribbler_ball_contact: Option<bool>,
}

/// `RobotId` (ssl_gc_common).
#[derive(Clone, PartialEq, prost::Message)]
pub struct RobotId {
    /// `id = 1`.
    #[prost(uint32, optional, tag = "1")]
    pub id: Option<u32>,
    /// `team = 2`: UNKNOWN 0, YELLOW 1, BLUE 2.
    #[prost(int32, optional, tag = "2")]
    pub team: Option<i32>,
}
