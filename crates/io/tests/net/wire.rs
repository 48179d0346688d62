//! SSL-Vision datagrams assembled by hand, byte by byte: a minimal protobuf writer (varint
//! keys, fixed32 floats, fixed64 doubles, length-delimited messages) that shares no code with
//! the crate's decoder or encoder.

/// One protobuf message being written.
#[derive(Clone, Default)]
pub struct Msg(Vec<u8>);

const VARINT: u64 = 0;
const FIXED64: u64 = 1;
const LEN: u64 = 2;
const FIXED32: u64 = 5;

fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8 & 0x7f) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

impl Msg {
    fn key(mut self, field: u64, wire_type: u64) -> Self {
        varint(&mut self.0, field << 3 | wire_type);
        self
    }
    pub fn uint(self, field: u64, v: u64) -> Self {
        let mut m = self.key(field, VARINT);
        varint(&mut m.0, v);
        m
    }
    pub fn float(self, field: u64, v: f32) -> Self {
        let mut m = self.key(field, FIXED32);
        m.0.extend_from_slice(&v.to_le_bytes());
        m
    }
    pub fn double(self, field: u64, v: f64) -> Self {
        let mut m = self.key(field, FIXED64);
        m.0.extend_from_slice(&v.to_le_bytes());
        m
    }
    pub fn msg(self, field: u64, inner: Msg) -> Self {
        let mut m = self.key(field, LEN);
        varint(&mut m.0, inner.0.len() as u64);
        m.0.extend_from_slice(&inner.0);
        m
    }
    pub fn bytes(self) -> Vec<u8> {
        self.0
    }
}

/// `SSL_DetectionRobot`: confidence 1, robot_id 2, x 3, y 4 (mm), orientation 5, pixel_x 6,
/// pixel_y 7.
pub fn robot(confidence: f32, id: u64, x_mm: f32, y_mm: f32, orientation: Option<f32>) -> Msg {
    let m = Msg::default()
        .float(1, confidence)
        .uint(2, id)
        .float(3, x_mm)
        .float(4, y_mm);
    let m = match orientation {
        Some(o) => m.float(5, o),
        None => m,
    };
    m.float(6, 320.0).float(7, 240.0)
}

/// `SSL_DetectionBall`: confidence 1, x 3, y 4 (mm), pixel_x 6, pixel_y 7.
pub fn ball(confidence: f32, x_mm: f32, y_mm: f32) -> Msg {
    Msg::default()
        .float(1, confidence)
        .float(3, x_mm)
        .float(4, y_mm)
        .float(6, 10.0)
        .float(7, 20.0)
}

/// A camera's frame.
pub struct Frame {
    pub camera: u64,
    pub number: u64,
    pub t_capture: f64,
    pub t_sent: f64,
    pub balls: Vec<Msg>,
    pub yellow: Vec<Msg>,
    pub blue: Vec<Msg>,
}

impl Frame {
    pub fn new(camera: u64, t_capture: f64, t_sent: f64) -> Self {
        Frame {
            camera,
            number: 1,
            t_capture,
            t_sent,
            balls: vec![],
            yellow: vec![],
            blue: vec![],
        }
    }

    /// `SSL_WrapperPacket { detection = 1: SSL_DetectionFrame { frame_number 1, t_capture 2,
    /// t_sent 3, camera_id 4, balls 5, robots_yellow 6, robots_blue 7 } }`.
    pub fn datagram(self) -> Vec<u8> {
        let mut f = Msg::default()
            .uint(1, self.number)
            .double(2, self.t_capture)
            .double(3, self.t_sent)
            .uint(4, self.camera);
        for b in self.balls {
            f = f.msg(5, b);
        }
        for r in self.yellow {
            f = f.msg(6, r);
        }
        for r in self.blue {
            f = f.msg(7, r);
        }
        Msg::default().msg(1, f).bytes()
    }
}

/// `SSL_WrapperPacket { geometry = 2: SSL_GeometryData { field = 1: SSL_GeometryFieldSize {
/// field_length 1, field_width 2, goal_width 3, goal_depth 4, boundary_width 5 } } }`, mm.
pub fn geometry(dims_mm: [u64; 5]) -> Vec<u8> {
    let mut size = Msg::default();
    for (i, d) in dims_mm.into_iter().enumerate() {
        size = size.uint(i as u64 + 1, d);
    }
    Msg::default().msg(2, Msg::default().msg(1, size)).bytes()
}
