use super::*;
use proptest::prelude::*;

/// Protobuf wire format written out by hand, independent of prost: tag = (field << 3) | wire
/// type; 0 varint, 1 fixed64, 2 length-delimited, 5 fixed32.
#[derive(Default, Clone)]
struct Msg(Vec<u8>);

fn varint(mut v: u64, out: &mut Vec<u8>) {
    while v >= 0x80 {
        out.push((v as u8 & 0x7f) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

impl Msg {
    fn tag(mut self, field: u64, wire_type: u64) -> Self {
        varint((field << 3) | wire_type, &mut self.0);
        self
    }
    fn uint(self, field: u64, v: u64) -> Self {
        let mut m = self.tag(field, 0);
        varint(v, &mut m.0);
        m
    }
    /// int32 goes on the wire sign-extended to 64 bits (ten bytes when negative).
    fn int32(self, field: u64, v: i32) -> Self {
        self.uint(field, i64::from(v) as u64)
    }
    fn float(self, field: u64, v: f32) -> Self {
        let mut m = self.tag(field, 5);
        m.0.extend_from_slice(&v.to_le_bytes());
        m
    }
    fn double(self, field: u64, v: f64) -> Self {
        let mut m = self.tag(field, 1);
        m.0.extend_from_slice(&v.to_le_bytes());
        m
    }
    fn msg(self, field: u64, inner: Msg) -> Self {
        let mut m = self.tag(field, 2);
        varint(inner.0.len() as u64, &mut m.0);
        m.0.extend_from_slice(&inner.0);
        m
    }
    fn bytes(self, field: u64, b: &[u8]) -> Self {
        let mut m = self.tag(field, 2);
        varint(b.len() as u64, &mut m.0);
        m.0.extend_from_slice(b);
        m
    }
}

fn robot(conf: f32, id: u32, x: f32, y: f32, o: f32) -> Msg {
    Msg::default()
        .float(1, conf)
        .uint(2, id.into())
        .float(3, x)
        .float(4, y)
        .float(5, o)
        .float(6, 10.0)
        .float(7, 20.0)
}

fn frame(camera: u32) -> Msg {
    Msg::default()
        .uint(1, 7)
        .double(2, 1.5)
        .double(3, 2.0)
        .uint(4, camera.into())
}

fn wrap(frame: Msg) -> Vec<u8> {
    Msg::default().msg(1, frame).0
}

fn field_size(l: i32, w: i32, gw: i32, gd: i32, b: i32) -> Msg {
    Msg::default()
        .int32(1, l)
        .int32(2, w)
        .int32(3, gw)
        .int32(4, gd)
        .int32(5, b)
}

/// One blue robot, every byte written out: the values below are read off this by hand.
const LITERAL: [u8; 58] = [
    0x0A, 0x38, // wrapper.detection, 56 bytes
    0x08, 0x07, // frame_number = 7
    0x11, 0, 0, 0, 0, 0, 0, 0xF8, 0x3F, // t_capture = 1.5 (0x3FF8000000000000)
    0x19, 0, 0, 0, 0, 0, 0, 0, 0x40, // t_sent = 2.0
    0x20, 0x03, // camera_id = 3
    0x3A, 0x20, // robots_blue, 32 bytes
    0x0D, 0, 0, 0, 0x3F, // confidence = 0.5
    0x10, 0x04, // robot_id = 4
    0x1D, 0, 0x80, 0xBB, 0x44, // x = 1500.0 mm (0x44BB8000)
    0x25, 0, 0, 0x7A, 0xC3, // y = -250.0 mm (0xC37A0000)
    0x2D, 0, 0, 0x80, 0x3F, // orientation = 1.0 rad
    0x35, 0, 0, 0, 0, // pixel_x = 0
    0x3D, 0, 0, 0, 0, // pixel_y = 0
];

#[test]
fn literal_packet_decodes_to_hand_computed_values() {
    let p = decode(&LITERAL).unwrap();
    assert_eq!(p.geometry, None);
    let d = p.detection.unwrap();
    assert_eq!((d.camera_id, d.frame_number), (3, 7));
    assert_eq!((d.t_capture_s, d.t_sent_s), (1.5, 2.0));
    assert!(d.balls.is_empty());
    assert_eq!(
        d.robots,
        vec![Robot {
            team: Team::Blue,
            id: 4,
            confidence: 0.5,
            x_m: 1.5,
            y_m: -0.25,
            orientation_rad: Some(1.0),
        }]
    );
}

#[test]
fn builder_agrees_with_the_literal_packet() {
    let r = Msg::default()
        .float(1, 0.5)
        .uint(2, 4)
        .float(3, 1500.0)
        .float(4, -250.0)
        .float(5, 1.0)
        .float(6, 0.0)
        .float(7, 0.0);
    assert_eq!(wrap(frame(3).msg(7, r)), LITERAL);
}

#[test]
fn balls_teams_and_heights_in_metres() {
    let ball = Msg::default()
        .float(1, 0.9)
        .uint(2, 30)
        .float(3, -4500.0)
        .float(4, 3000.0)
        .float(5, 21.5)
        .float(6, 1.0)
        .float(7, 2.0);
    let no_z = Msg::default()
        .float(1, 0.25)
        .float(3, 1.0)
        .float(4, 2.0)
        .float(6, 1.0)
        .float(7, 2.0);
    let bytes = wrap(
        frame(0)
            .msg(5, ball)
            .msg(5, no_z)
            .msg(7, robot(1.0, 0, 0.0, 0.0, -3.0))
            .msg(6, robot(0.75, 15, 6000.0, -4500.0, 3.0)),
    );
    let d = decode(&bytes).unwrap().detection.unwrap();
    assert_eq!(
        d.balls,
        vec![
            Ball {
                confidence: 0.9f32 as f64,
                x_m: -4.5,
                y_m: 3.0,
                z_m: Some(0.0215)
            },
            Ball {
                confidence: 0.25,
                x_m: 0.001,
                y_m: 0.002,
                z_m: None
            },
        ]
    );
    // Yellow first whatever the order on the wire.
    assert_eq!(
        d.robots.iter().map(|r| (r.team, r.id)).collect::<Vec<_>>(),
        [(Team::Yellow, 15), (Team::Blue, 0)]
    );
    assert_eq!((d.robots[0].x_m, d.robots[0].y_m), (6.0, -4.5));
    assert_eq!(d.robots[0].orientation_rad, Some(3.0));
}

#[test]
fn a_robot_without_orientation_keeps_none() {
    let r = Msg::default()
        .float(1, 0.5)
        .uint(2, 1)
        .float(3, 10.0)
        .float(4, 20.0);
    let d = decode(&wrap(frame(0).msg(6, r)))
        .unwrap()
        .detection
        .unwrap();
    assert_eq!(d.robots[0].orientation_rad, None);
    assert_eq!((d.robots[0].x_m, d.robots[0].y_m), (0.01, 0.02));
}

#[test]
fn geometry_field_size_in_metres_and_unread_fields_skipped() {
    let line = Msg::default()
        .bytes(1, b"TopTouchLine")
        .msg(2, Msg::default().float(1, -6000.0).float(2, 4500.0));
    let size = field_size(12000, 9000, 1800, 180, 300)
        .msg(6, line)
        .int32(8, 1800)
        .float(14, 21.5);
    let calib = Msg::default().uint(1, 0).float(2, 500.0);
    let bytes = Msg::default()
        .msg(2, Msg::default().msg(1, size).msg(2, calib))
        .uint(3, 2)
        .0;
    let p = decode(&bytes).unwrap();
    assert_eq!(p.detection, None);
    assert_eq!(
        p.geometry,
        Some(FieldSize {
            field_length_m: 12.0,
            field_width_m: 9.0,
            goal_width_m: 1.8,
            goal_depth_m: 0.18,
            boundary_width_m: 0.3,
        })
    );
}

#[test]
fn unknown_fields_of_a_frame_are_skipped() {
    // t_capture_camera = 8 (double) and a field 99 we have never heard of.
    let bytes = wrap(frame(2).double(8, 123.0).uint(99, 5));
    let d = decode(&bytes).unwrap().detection.unwrap();
    assert_eq!(d.camera_id, 2);
}

#[test]
fn every_truncation_is_refused_as_malformed() {
    assert_eq!(decode(&[]), Err(SslError::Empty));
    for n in 1..LITERAL.len() {
        assert!(
            matches!(decode(&LITERAL[..n]), Err(SslError::Malformed { .. })),
            "cut at {n}"
        );
    }
}

#[test]
fn garbage_and_wrong_wire_types_are_malformed() {
    for bytes in [
        &[0xFF; 12][..],               // a varint that never ends
        &[0x0F, 0x01][..],             // wire type 7 does not exist
        &[0x08, 0x01][..],             // detection sent as a varint
        &[0x0A, 0x02, 0x11, 0x00][..], // t_capture's eight bytes cut short
        &[0x00, 0x00][..],             // field number 0
    ] {
        let e = decode(bytes).unwrap_err();
        assert!(
            matches!(e, SslError::Malformed { .. }),
            "{bytes:02x?}: {e:?}"
        );
        assert!(e.to_string().starts_with("not an SSL_WrapperPacket: "));
    }
}

#[test]
fn oversized_and_empty_packets() {
    let big = vec![0u8; MAX_DATAGRAM_BYTES + 1];
    assert_eq!(
        decode(&big),
        Err(SslError::Oversized {
            len: 65_508,
            max: 65_507
        })
    );
    // Only `source` = 3: nothing for us.
    assert_eq!(decode(&[0x18, 0x02]), Err(SslError::Empty));
}

#[test]
fn missing_required_fields_are_named() {
    let missing = |bytes: Vec<u8>| decode(&bytes).unwrap_err();
    let no_camera = Msg::default().uint(1, 7).double(2, 1.5).double(3, 2.0);
    assert_eq!(
        missing(wrap(no_camera)),
        SslError::MissingField {
            message: "SSL_DetectionFrame",
            field: "camera_id"
        }
    );
    let no_t_sent = Msg::default().uint(1, 7).double(2, 1.5).uint(4, 0);
    assert_eq!(
        missing(wrap(no_t_sent)),
        SslError::MissingField {
            message: "SSL_DetectionFrame",
            field: "t_sent"
        }
    );
    let no_x = Msg::default().float(1, 0.5).uint(2, 1).float(4, 1.0);
    assert_eq!(
        missing(wrap(frame(0).msg(6, no_x))),
        SslError::MissingField {
            message: "SSL_DetectionRobot",
            field: "x"
        }
    );
    let no_conf = Msg::default().float(3, 1.0).float(4, 1.0);
    assert_eq!(
        missing(wrap(frame(0).msg(5, no_conf))),
        SslError::MissingField {
            message: "SSL_DetectionBall",
            field: "confidence"
        }
    );
    let no_id = Msg::default().float(1, 0.5).float(3, 1.0).float(4, 1.0);
    assert_eq!(
        missing(wrap(frame(0).msg(7, no_id))),
        SslError::RobotWithoutId { team: Team::Blue }
    );
    let geometry_without_field = Msg::default().msg(2, Msg::default()).0;
    assert_eq!(
        missing(geometry_without_field),
        SslError::MissingField {
            message: "SSL_GeometryData",
            field: "field"
        }
    );
    let no_boundary = Msg::default()
        .int32(1, 1)
        .int32(2, 1)
        .int32(3, 1)
        .int32(4, 1);
    let e = missing(Msg::default().msg(2, Msg::default().msg(1, no_boundary)).0);
    assert_eq!(
        e,
        SslError::MissingField {
            message: "SSL_GeometryFieldSize",
            field: "boundary_width"
        }
    );
    assert_eq!(
        e.to_string(),
        "SSL_GeometryFieldSize.boundary_width is required but missing"
    );
}

#[test]
fn non_finite_numbers_are_refused() {
    let e = decode(&wrap(frame(0).msg(6, robot(0.5, 1, f32::NAN, 0.0, 0.0)))).unwrap_err();
    assert!(
        matches!(e, SslError::NotFinite { field: "SSL_DetectionRobot.x", value } if value.is_nan())
    );
    let e = decode(&wrap(
        frame(0).msg(7, robot(0.5, 1, 0.0, f32::INFINITY, 0.0)),
    ))
    .unwrap_err();
    assert_eq!(
        e,
        SslError::NotFinite {
            field: "SSL_DetectionRobot.y",
            value: f64::INFINITY
        }
    );
    assert_eq!(
        e.to_string(),
        "SSL_DetectionRobot.y is inf, not a finite number"
    );
    let e = decode(&wrap(
        frame(0).msg(7, robot(0.5, 1, 0.0, 0.0, f32::NEG_INFINITY)),
    ))
    .unwrap_err();
    assert_eq!(
        e,
        SslError::NotFinite {
            field: "SSL_DetectionRobot.orientation",
            value: f64::NEG_INFINITY
        }
    );
    let nan_time = Msg::default()
        .uint(1, 7)
        .double(2, f64::NAN)
        .double(3, 2.0)
        .uint(4, 0);
    assert!(matches!(
        decode(&wrap(nan_time)),
        Err(SslError::NotFinite {
            field: "SSL_DetectionFrame.t_capture",
            ..
        })
    ));
    let ball = Msg::default()
        .float(1, f32::NAN)
        .float(3, 0.0)
        .float(4, 0.0);
    assert!(matches!(
        decode(&wrap(frame(0).msg(5, ball))),
        Err(SslError::NotFinite {
            field: "SSL_DetectionBall.confidence",
            ..
        })
    ));
}

#[test]
fn absurd_values_are_out_of_range() {
    let out = |bytes: Vec<u8>| match decode(&bytes) {
        Err(SslError::OutOfRange {
            field,
            value,
            min,
            max,
            ..
        }) => (field, value, min, max),
        other => panic!("{other:?}"),
    };
    // The bound itself is accepted, one millimetre beyond is not.
    assert!(decode(&wrap(
        frame(0).msg(6, robot(0.5, 1, 100_000.0, -100_000.0, 0.0))
    ))
    .is_ok());
    assert_eq!(
        out(wrap(frame(0).msg(6, robot(0.5, 1, 100_001.0, 0.0, 0.0)))),
        ("SSL_DetectionRobot.x", 100_001.0, -100_000.0, 100_000.0)
    );
    let far_ball = Msg::default()
        .float(1, 0.5)
        .float(3, 0.0)
        .float(4, 0.0)
        .float(5, -1e9);
    assert_eq!(
        out(wrap(frame(0).msg(5, far_ball))),
        ("SSL_DetectionBall.z", -1e9, -100_000.0, 100_000.0)
    );
    assert_eq!(
        out(wrap(frame(0).msg(6, robot(1.5, 1, 0.0, 0.0, 0.0)))),
        ("SSL_DetectionRobot.confidence", 1.5, 0.0, 1.0)
    );
    let e = decode(&wrap(frame(0).msg(6, robot(-0.25, 1, 0.0, 0.0, 0.0)))).unwrap_err();
    assert_eq!(
        e.to_string(),
        "SSL_DetectionRobot.confidence = -0.25 is outside [0, 1]"
    );
    let (field, value, ..) = out(wrap(frame(0).msg(6, robot(0.5, 1, 0.0, 0.0, 7.0))));
    assert_eq!((field, value), ("SSL_DetectionRobot.orientation", 7.0));
    let e = decode(&wrap(frame(0).msg(6, robot(0.5, 1, 0.0, -2e5, 0.0)))).unwrap_err();
    assert_eq!(
        e.to_string(),
        "SSL_DetectionRobot.y = -200000 mm is outside [-100000, 100000] mm"
    );
    let past = Msg::default()
        .uint(1, 7)
        .double(2, -1.0)
        .double(3, 2.0)
        .uint(4, 0);
    assert_eq!(out(wrap(past)).0, "SSL_DetectionFrame.t_capture");
    let past = Msg::default()
        .uint(1, 7)
        .double(2, 1.0)
        .double(3, -2.0)
        .uint(4, 0);
    let e = decode(&wrap(past)).unwrap_err();
    assert_eq!(
        e.to_string(),
        "SSL_DetectionFrame.t_sent = -2 s is outside [0, inf] s"
    );
    let geometry = |m: Msg| Msg::default().msg(2, Msg::default().msg(1, m)).0;
    assert_eq!(
        out(geometry(field_size(0, 9000, 1800, 180, 300))),
        ("SSL_GeometryFieldSize.field_length", 0.0, 1.0, 100_000.0)
    );
    assert_eq!(
        out(geometry(field_size(12000, 9000, -1, 180, 300))).0,
        "SSL_GeometryFieldSize.goal_width"
    );
    assert_eq!(
        out(geometry(field_size(12000, 200_000, 1800, 180, 300))).0,
        "SSL_GeometryFieldSize.field_width"
    );
}

#[test]
fn robot_ids_above_the_maximum_are_refused() {
    assert!(decode(&wrap(frame(0).msg(6, robot(0.5, 15, 0.0, 0.0, 0.0)))).is_ok());
    let e = decode(&wrap(frame(0).msg(6, robot(0.5, 16, 0.0, 0.0, 0.0)))).unwrap_err();
    assert_eq!(
        e,
        SslError::RobotId {
            team: Team::Yellow,
            id: 16,
            max: 15
        }
    );
    assert_eq!(
        e.to_string(),
        "yellow robot id 16 is above the largest id accepted (15)"
    );
}

#[test]
fn a_frame_without_its_fields_is_named_before_its_robots() {
    let bad = Msg::default()
        .double(2, 1.0)
        .double(3, 1.0)
        .uint(4, 0)
        .msg(6, robot(0.5, 1, f32::NAN, 0.0, 0.0));
    assert_eq!(
        decode(&wrap(bad)),
        Err(SslError::MissingField {
            message: "SSL_DetectionFrame",
            field: "frame_number"
        })
    );
}

#[test]
fn one_bad_robot_refuses_the_whole_datagram() {
    let bytes = wrap(
        frame(0)
            .msg(6, robot(0.5, 1, 0.0, 0.0, 0.0))
            .msg(7, robot(0.5, 2, f32::NAN, 0.0, 0.0)),
    );
    assert!(decode(&bytes).is_err());
}

fn detection(camera_id: u32, balls: Vec<Ball>, robots: Vec<Robot>) -> Detection {
    Detection {
        camera_id,
        frame_number: 100 + camera_id,
        t_capture_s: 10.0 + f64::from(camera_id),
        t_sent_s: 10.5 + f64::from(camera_id),
        balls,
        robots,
    }
}

fn bot(team: Team, id: u32, confidence: f64, x_m: f64) -> Robot {
    Robot {
        team,
        id,
        confidence,
        x_m,
        y_m: 0.0,
        orientation_rad: None,
    }
}

fn ball_at(confidence: f64, x_m: f64) -> Ball {
    Ball {
        confidence,
        x_m,
        y_m: 0.0,
        z_m: None,
    }
}

#[test]
fn merge_keeps_the_most_confident_detection_of_each_object() {
    let frames = [
        detection(
            0,
            vec![ball_at(0.6, 1.0)],
            vec![
                bot(Team::Blue, 3, 0.8, 1.0),
                bot(Team::Yellow, 1, 0.9, -2.0),
            ],
        ),
        detection(
            1,
            vec![ball_at(0.7, 1.01), ball_at(0.2, 5.0)],
            vec![bot(Team::Blue, 3, 0.9, 1.02)],
        ),
    ];
    let m = merge(&frames);
    let ball = m.ball.unwrap();
    assert_eq!(
        (
            ball.camera_id,
            ball.frame_number,
            ball.t_capture_s,
            ball.detection.x_m
        ),
        (1, 101, 11.0, 1.01)
    );
    // Sorted yellow first, then by id; blue 3 from camera 1 (0.9 beats 0.8).
    let got: Vec<_> = m
        .robots
        .iter()
        .map(|s| {
            (
                s.detection.team,
                s.detection.id,
                s.camera_id,
                s.detection.x_m,
            )
        })
        .collect();
    assert_eq!(got, [(Team::Yellow, 1, 0, -2.0), (Team::Blue, 3, 1, 1.02)]);
}

#[test]
fn merge_ties_go_to_the_lower_camera_whatever_the_order() {
    let a = detection(4, vec![], vec![bot(Team::Blue, 0, 0.5, 4.0)]);
    let b = detection(2, vec![], vec![bot(Team::Blue, 0, 0.5, 2.0)]);
    for frames in [[a.clone(), b.clone()], [b, a]] {
        assert_eq!(merge(&frames).robots[0].camera_id, 2);
    }
}

#[test]
fn merge_of_one_camera_with_a_duplicate_id_and_of_nothing() {
    let f = detection(
        0,
        vec![],
        vec![
            bot(Team::Yellow, 7, 0.3, 9.0),
            bot(Team::Yellow, 7, 0.6, 1.0),
            bot(Team::Yellow, 2, 0.1, 0.0),
        ],
    );
    let m = merge(&[f]);
    assert_eq!(
        m.robots
            .iter()
            .map(|s| (s.detection.id, s.detection.x_m))
            .collect::<Vec<_>>(),
        [(2, 0.0), (7, 1.0)]
    );
    assert_eq!(m.ball, None);
    assert_eq!(merge(&[]), Merged::default());
}

/// The `.proto` files, read as text: (message, field name, number, type) for every field.
fn proto_fields() -> Vec<(String, String, u64, String)> {
    crate::proto_text::fields(&[
        include_str!("../../proto/ssl_vision_detection.proto"),
        include_str!("../../proto/ssl_vision_geometry.proto"),
        include_str!("../../proto/ssl_vision_wrapper.proto"),
    ])
}

/// Decodes one message from `bytes` with the struct for `message` and encodes it again.
fn reencode(message: &str, bytes: &[u8]) -> Vec<u8> {
    use prost::Message;
    fn again<M: Message + Default>(b: &[u8]) -> Vec<u8> {
        M::decode(b).unwrap().encode_to_vec()
    }
    match message {
        "SSL_WrapperPacket" => again::<wire::WrapperPacket>(bytes),
        "SSL_DetectionFrame" => again::<wire::DetectionFrame>(bytes),
        "SSL_DetectionBall" => again::<wire::DetectionBall>(bytes),
        "SSL_DetectionRobot" => again::<wire::DetectionRobot>(bytes),
        "SSL_GeometryData" => again::<wire::GeometryData>(bytes),
        "SSL_GeometryFieldSize" => again::<wire::GeometryFieldSize>(bytes),
        other => panic!("no struct for message {other}"),
    }
}

#[test]
fn wire_structs_match_the_proto_files() {
    let fields = proto_fields();
    assert_eq!(
        fields.len(),
        7 + 8 + 7 + 5 + 1 + 2,
        "fields read from the .proto files"
    );
    for (message, name, number, ty) in &fields {
        // One field set to 1 (or an empty submessage): a struct that knows the field under
        // that number and wire type gives the same bytes back; one that does not drops them
        // as unknown, and a wrong wire type fails to decode.
        let one = match ty.as_str() {
            "uint32" | "int32" => Msg::default().uint(*number, 1),
            "float" => Msg::default().float(*number, 1.0),
            "double" => Msg::default().double(*number, 1.0),
            _ => Msg::default().msg(*number, Msg::default()),
        };
        assert_eq!(
            reencode(message, &one.0),
            one.0,
            "{message}.{name} = {number} ({ty})"
        );
    }
}

#[test]
fn protocols_doc_names_every_proto_field() {
    let doc = include_str!("../../../../docs/protocols.md");
    for (message, name, number, _) in proto_fields() {
        assert!(
            doc.contains(&message),
            "docs/protocols.md does not mention {message}"
        );
        assert!(
            doc.contains(&format!("`{name}` = {number}")),
            "docs/protocols.md does not list `{name}` = {number} of {message}"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        let _ = decode(&bytes);
    }

    #[test]
    fn a_damaged_valid_packet_never_panics(cut in 0..LITERAL.len(), at in 0..LITERAL.len(), byte in any::<u8>()) {
        let mut bytes = LITERAL.to_vec();
        bytes[at] = byte;
        bytes.truncate(cut.max(at + 1));
        let _ = decode(&bytes);
    }

    #[test]
    fn valid_packets_decode_in_metres_and_round_trip(
        robots in proptest::collection::vec((0u32..=15, -100_000i32..=100_000, -100_000i32..=100_000, -31_415i32..=31_415, 0u32..=1000, any::<bool>()), 0..12),
        ball in proptest::option::of((-9000i32..=9000, -6000i32..=6000)),
        camera in 0u32..8, t_capture in 0.0f64..2e9,
    ) {
        let mut f = Msg::default().uint(1, 1).double(2, t_capture).double(3, t_capture + 0.01).uint(4, camera.into());
        if let Some((x, y)) = ball {
            f = f.msg(5, Msg::default().float(1, 1.0).float(3, x as f32).float(4, y as f32).float(6, 0.0).float(7, 0.0));
        }
        // Yellow on the wire first, so the decoded order is the generated order.
        let mut sorted = robots.clone();
        sorted.sort_by_key(|r| !r.5);
        for &(id, x, y, o, c, yellow) in &sorted {
            let r = robot(c as f32 / 1000.0, id, x as f32, y as f32, o as f32 / 10_000.0);
            f = f.msg(if yellow { 6 } else { 7 }, r);
        }
        let p = decode(&wrap(f)).unwrap();
        let d = p.detection.as_ref().unwrap();
        prop_assert_eq!(d.robots.len(), sorted.len());
        for (r, &(id, x, y, o, c, yellow)) in d.robots.iter().zip(&sorted) {
            prop_assert_eq!(r.team, if yellow { Team::Yellow } else { Team::Blue });
            prop_assert_eq!(r.id, id);
            // Integers of at most 100 000 are exact in f32; the division by 1000 is one rounding.
            prop_assert_eq!(r.x_m, f64::from(x) / 1000.0);
            prop_assert_eq!(r.y_m, f64::from(y) / 1000.0);
            prop_assert_eq!(r.orientation_rad, Some(f64::from(o as f32 / 10_000.0)));
            prop_assert_eq!(r.confidence, f64::from(c as f32 / 1000.0));
        }
        prop_assert_eq!(d.balls.first().map(|b| (b.x_m, b.y_m)), ball.map(|(x, y)| (f64::from(x) / 1000.0, f64::from(y) / 1000.0)));
        prop_assert_eq!(decode(&encode(&p)), Ok(p));
    }
}

#[test]
fn geometry_round_trips_through_encode() {
    let bytes = Msg::default()
        .msg(
            2,
            Msg::default().msg(1, field_size(10400, 7400, 1000, 180, 250)),
        )
        .0;
    let p = decode(&bytes).unwrap();
    assert_eq!(p.geometry.unwrap().field_length_m, 10.4);
    assert_eq!(decode(&encode(&p)), Ok(p));
}
