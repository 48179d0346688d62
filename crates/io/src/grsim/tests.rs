//! The wire structs against our `.proto` files, field by field, and the pure pieces.

use super::*;
use prost::Message;

fn varint(mut v: u64, out: &mut Vec<u8>) {
    while v >= 0x80 {
        out.push((v as u8 & 0x7f) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// One field set: a varint 1, a float/double 1.0, an empty string or submessage.
fn one_field(number: u64, ty: &str) -> Vec<u8> {
    let mut out = Vec::new();
    let wire = match ty {
        "uint32" | "int32" | "bool" => 0,
        "double" => 1,
        "float" => 5,
        _ => 2,
    };
    varint(number << 3 | wire, &mut out);
    match wire {
        0 => out.push(1),
        1 => out.extend_from_slice(&1.0f64.to_le_bytes()),
        5 => out.extend_from_slice(&1.0f32.to_le_bytes()),
        _ => out.push(0),
    }
    out
}

/// The `.proto` files, read as text: (message, field name, number, type) for every field.
fn proto_fields() -> Vec<(String, String, u64, String)> {
    crate::proto_text::fields(&[
        include_str!("../../proto/grSim_Commands.proto"),
        include_str!("../../proto/grSim_Packet.proto"),
        include_str!("../../proto/ssl_simulation_robot_control.proto"),
        include_str!("../../proto/ssl_simulation_robot_feedback.proto"),
    ])
}

/// Decodes one message from `bytes` with the struct for `message` and encodes it again. A
/// struct's required fields are always encoded, so only the field under test is compared.
fn reencode(message: &str, bytes: &[u8]) -> Vec<u8> {
    fn again<M: Message + Default>(b: &[u8]) -> Vec<u8> {
        M::decode(b).unwrap().encode_to_vec()
    }
    match message {
        "grSim_Packet" => again::<wire::GrSimPacket>(bytes),
        "grSim_Commands" => again::<wire::GrSimCommands>(bytes),
        "grSim_Robot_Command" => again::<wire::GrSimRobotCommand>(bytes),
        "RobotControl" => again::<wire::RobotControl>(bytes),
        "RobotCommand" => again::<wire::RobotCommand>(bytes),
        "RobotMoveCommand" => again::<wire::RobotMoveCommand>(bytes),
        "MoveWheelVelocity" => again::<wire::MoveWheelVelocity>(bytes),
        "MoveLocalVelocity" => again::<wire::MoveLocalVelocity>(bytes),
        "RobotControlResponse" => again::<wire::RobotControlResponse>(bytes),
        "SimulatorError" => again::<wire::SimulatorError>(bytes),
        "RobotFeedback" => again::<wire::RobotFeedback>(bytes),
        "RobotId" => again::<wire::RobotId>(bytes),
        other => panic!("no struct for message {other}"),
    }
}

/// Splits an encoding into its top-level fields' bytes (key included).
fn fields(mut b: &[u8]) -> Vec<Vec<u8>> {
    let mut out = Vec::new();
    while !b.is_empty() {
        let start = b;
        let mut read = || {
            let (mut v, mut shift) = (0u64, 0);
            loop {
                let byte = b[0];
                b = &b[1..];
                v |= u64::from(byte & 0x7f) << shift;
                shift += 7;
                if byte < 0x80 {
                    return v;
                }
            }
        };
        let key = read();
        match key & 7 {
            0 => {
                read();
            }
            1 => b = &b[8..],
            5 => b = &b[4..],
            2 => {
                let n = read() as usize;
                b = &b[n..];
            }
            w => panic!("wire type {w}"),
        }
        out.push(start[..start.len() - b.len()].to_vec());
    }
    out
}

#[test]
fn wire_structs_match_the_proto_files() {
    let fields_read = proto_fields();
    assert_eq!(
        fields_read.len(),
        12 + 3 + 1 + 2 + 2 + 4 + 3 + 1 + 2 + 2 + 2 + 2,
        "fields read from the .proto files"
    );
    for (message, name, number, ty) in &fields_read {
        // One field set: a struct that knows it under that number and wire type gives the
        // same bytes back among its fields; one that does not drops it, and a wrong wire type
        // fails to decode.
        // (A submessage comes back with its required fields filled in: compare its key.)
        let one = one_field(*number, ty);
        let back = fields(&reencode(message, &one));
        let scalar =
            ["uint32", "int32", "bool", "float", "double", "string"].contains(&ty.as_str());
        let found = if !scalar {
            back.iter()
                .any(|f| f[..one.len() - 1] == one[..one.len() - 1])
        } else {
            back.contains(&one)
        };
        assert!(found, "{message}.{name} = {number} ({ty}): {back:?}");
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

fn wheel(gamma_deg: f64, radius_m: f64) -> Wheel {
    let g = gamma_deg.to_radians();
    Wheel {
        gamma: g,
        beta: g + std::f64::consts::PI,
        alpha: std::f64::consts::FRAC_PI_2,
        d_m: 0.09,
        radius_m,
    }
}

#[test]
fn simulation_wheel_places_follow_the_wheel_angles() {
    // grSim's order (60°, 135°, 225°, 300°) is front left, back left, back right, front right.
    let w = [
        wheel(60.0, 0.1),
        wheel(135.0, 0.2),
        wheel(225.0, 0.3),
        wheel(300.0, 0.4),
    ];
    assert_eq!(places(&w), Ok([(3, 0.4), (2, 0.3), (1, 0.2), (0, 0.1)]));
    let on_axis = [
        wheel(0.0, 0.1),
        wheel(135.0, 0.2),
        wheel(225.0, 0.3),
        wheel(300.0, 0.4),
    ];
    assert!(places(&on_axis)
        .unwrap_err()
        .contains("wheel 1 is on an axis"));
    let crowded = [
        wheel(10.0, 0.1),
        wheel(20.0, 0.2),
        wheel(225.0, 0.3),
        wheel(300.0, 0.4),
    ];
    assert_eq!(
        places(&crowded).unwrap_err(),
        "has two wheels in one quadrant"
    );
    assert_eq!(places(&w[..3]).unwrap_err(), "has 3 wheels, not 4");
}

#[test]
fn simulator_errors_in_words_are_clean_and_bounded() {
    assert_eq!(
        describe_error("E1", "no wheels"),
        "simulator error E1: no wheels"
    );
    assert_eq!(describe_error("", "x"), "simulator error: x");
    assert_eq!(describe_error("E2", ""), "simulator error E2");
    assert_eq!(
        describe_error("", ""),
        "simulator error (no code, no message)"
    );
    assert_eq!(describe_error("a\nb", "c\u{7}"), "simulator error a b: c ");
    let long = describe_error("", &"é".repeat(500));
    assert_eq!(long.chars().count(), MAX_ERROR_CHARS);
    assert!(long.ends_with('…'));
    // Exactly at the limit: kept whole.
    let exact = describe_error("", &"x".repeat(MAX_ERROR_CHARS - "simulator error: ".len()));
    assert_eq!(exact.chars().count(), MAX_ERROR_CHARS);
    assert!(!exact.ends_with('…'));
}

#[test]
fn responses_decode_and_bad_ones_are_refused() {
    // errors { code "C" message "M" } feedback { id { id 3 } }, assembled by hand.
    let bytes = [
        0x0a, 0x06, 0x0a, 0x01, b'C', 0x12, 0x01, b'M', 0x12, 0x04, 0x0a, 0x02, 0x08, 0x03,
    ];
    assert_eq!(
        decode_response(&bytes),
        Ok(SimulatorResponse {
            errors: vec![("C".into(), "M".into())],
            feedback: 1
        })
    );
    assert_eq!(decode_response(&[]), Ok(SimulatorResponse::default()));
    assert!(matches!(
        decode_response(&bytes[..5]),
        Err(ResponseError::Malformed { .. })
    ));
    assert_eq!(
        decode_response(&vec![0; MAX_DATAGRAM_BYTES + 1]),
        Err(ResponseError::Oversized {
            len: MAX_DATAGRAM_BYTES + 1,
            max: MAX_DATAGRAM_BYTES
        })
    );
}

/// A link that never came up has no "since the link came up"; UDP's "connection refused"
/// says what it means.
#[test]
fn error_tallies_and_refusals_read_as_what_happened() {
    assert_eq!(tally(64, 0), "64 since the start");
    assert_eq!(tally(2, 1), "2 since the link came up");
    let refused = io::Error::from(io::ErrorKind::ConnectionRefused);
    assert_eq!(
        send_error(&refused),
        format!("{refused}: nothing listens there (is the simulator running, on this port?)")
    );
    let other = io::Error::from(io::ErrorKind::PermissionDenied);
    assert_eq!(send_error(&other), other.to_string());
}

#[test]
fn a_batch_s_datagrams_leave_whole_in_order_and_each_failure_is_its_own() {
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    rx.set_read_timeout(Some(std::time::Duration::from_secs(5)))
        .unwrap();
    let tx = UdpSocket::bind("127.0.0.1:0").unwrap();
    tx.connect(rx.local_addr().unwrap()).unwrap();
    let got = |n: usize| -> Vec<Vec<u8>> {
        (0..n)
            .map(|_| {
                let mut b = vec![0; 70_000];
                let k = rx.recv(&mut b).unwrap();
                b.truncate(k);
                b
            })
            .collect()
    };
    let ok = |r: &[std::io::Result<()>]| r.iter().map(|r| r.is_ok()).collect::<Vec<_>>();
    // Two datagrams, two arrivals, in order, each whole.
    let (a, b) = (vec![1u8; 10], vec![2u8; 300]);
    let r = send_all(&tx, [a.as_slice(), b.as_slice()].into_iter());
    assert_eq!(ok(&r), [true, true]);
    assert_eq!(got(2), [a.clone(), b.clone()]);
    // Longer than any UDP datagram: that one fails alone, first or second.
    let huge = vec![0u8; 70_000];
    let r = send_all(&tx, [huge.as_slice(), b.as_slice()].into_iter());
    assert_eq!(ok(&r), [false, true]);
    assert_eq!(got(1), std::slice::from_ref(&b));
    let r = send_all(&tx, [a.as_slice(), huge.as_slice()].into_iter());
    assert_eq!(ok(&r), [true, false]);
    assert_eq!(got(1), [a]);
}
