//! The SSL-Vision messages as they are on the wire, one struct per message of
//! `proto/ssl_vision_*.proto`, written by hand with `prost`'s derive (no `protoc`, no build
//! script). Every scalar is an `Option` even where the `.proto` says `required`: prost does not
//! enforce `required`, so a missing field would otherwise read as a silent zero. The decoder in
//! [`super`] turns a missing required field into [`super::SslError::MissingField`].
//!
//! These structs are public so that an encoder (the simulator as a vision server) can reuse
//! them; they carry raw millimetres and no checks. Use [`super::decode`] to read datagrams.

/// `SSL_WrapperPacket`: one datagram.
#[derive(Clone, PartialEq, prost::Message)]
pub struct WrapperPacket {
    /// `detection = 1`.
    #[prost(message, optional, tag = "1")]
    pub detection: Option<DetectionFrame>,
    /// `geometry = 2`.
    #[prost(message, optional, tag = "2")]
    pub geometry: Option<GeometryData>,
}

/// `SSL_DetectionFrame`: what one camera saw in one image.
#[derive(Clone, PartialEq, prost::Message)]
pub struct DetectionFrame {
    /// `frame_number = 1`, required.
    #[prost(uint32, optional, tag = "1")]
    pub frame_number: Option<u32>,
    /// `t_capture = 2`, required; seconds on the sender's clock.
    #[prost(double, optional, tag = "2")]
    pub t_capture: Option<f64>,
    /// `t_sent = 3`, required; seconds on the sender's clock.
    #[prost(double, optional, tag = "3")]
    pub t_sent: Option<f64>,
    /// `camera_id = 4`, required.
    #[prost(uint32, optional, tag = "4")]
    pub camera_id: Option<u32>,
    /// `balls = 5`.
    #[prost(message, repeated, tag = "5")]
    pub balls: Vec<DetectionBall>,
    /// `robots_yellow = 6`.
    #[prost(message, repeated, tag = "6")]
    pub robots_yellow: Vec<DetectionRobot>,
    /// `robots_blue = 7`.
    #[prost(message, repeated, tag = "7")]
    pub robots_blue: Vec<DetectionRobot>,
}

/// `SSL_DetectionBall`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct DetectionBall {
    /// `confidence = 1`, required, in [0, 1].
    #[prost(float, optional, tag = "1")]
    pub confidence: Option<f32>,
    /// `area = 2`, pixels.
    #[prost(uint32, optional, tag = "2")]
    pub area: Option<u32>,
    /// `x = 3`, required, mm.
    #[prost(float, optional, tag = "3")]
    pub x: Option<f32>,
    /// `y = 4`, required, mm.
    #[prost(float, optional, tag = "4")]
    pub y: Option<f32>,
    /// `z = 5`, mm (simulators only).
    #[prost(float, optional, tag = "5")]
    pub z: Option<f32>,
    /// `pixel_x = 6`, required by the sender's contract, unused here.
    #[prost(float, optional, tag = "6")]
    pub pixel_x: Option<f32>,
    /// `pixel_y = 7`, required by the sender's contract, unused here.
    #[prost(float, optional, tag = "7")]
    pub pixel_y: Option<f32>,
}

/// `SSL_DetectionRobot`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct DetectionRobot {
    /// `confidence = 1`, required, in [0, 1].
    #[prost(float, optional, tag = "1")]
    pub confidence: Option<f32>,
    /// `robot_id = 2`.
    #[prost(uint32, optional, tag = "2")]
    pub robot_id: Option<u32>,
    /// `x = 3`, required, mm.
    #[prost(float, optional, tag = "3")]
    pub x: Option<f32>,
    /// `y = 4`, required, mm.
    #[prost(float, optional, tag = "4")]
    pub y: Option<f32>,
    /// `orientation = 5`, radians.
    #[prost(float, optional, tag = "5")]
    pub orientation: Option<f32>,
    /// `pixel_x = 6`, unused here.
    #[prost(float, optional, tag = "6")]
    pub pixel_x: Option<f32>,
    /// `pixel_y = 7`, unused here.
    #[prost(float, optional, tag = "7")]
    pub pixel_y: Option<f32>,
    /// `height = 8`, mm, unused here.
    #[prost(float, optional, tag = "8")]
    pub height: Option<f32>,
}

/// `SSL_GeometryData`: the subset we read.
#[derive(Clone, PartialEq, prost::Message)]
pub struct GeometryData {
    /// `field = 1`, required.
    #[prost(message, optional, tag = "1")]
    pub field: Option<GeometryFieldSize>,
}

/// `SSL_GeometryFieldSize`: its scalar dimensions 1..5, all required, mm.
#[derive(Clone, PartialEq, prost::Message)]
pub struct GeometryFieldSize {
    /// `field_length = 1`.
    #[prost(int32, optional, tag = "1")]
    pub field_length: Option<i32>,
    /// `field_width = 2`.
    #[prost(int32, optional, tag = "2")]
    pub field_width: Option<i32>,
    /// `goal_width = 3`.
    #[prost(int32, optional, tag = "3")]
    pub goal_width: Option<i32>,
    /// `goal_depth = 4`.
    #[prost(int32, optional, tag = "4")]
    pub goal_depth: Option<i32>,
    /// `boundary_width = 5`.
    #[prost(int32, optional, tag = "5")]
    pub boundary_width: Option<i32>,
}
