//! The decoder against streams written by hand: every split point, another version, a
//! stranger, and each kind of bad frame.

use super::{hello, speeds, MAC_A, MAC_B};
use easyrobots_core::model::MacAddress;
use easyrobots_io::nxt::proto::{Decoder, Event, Frame, ProtoError, RobotSpeeds};

fn stream() -> Vec<u8> {
    let mut s = hello(1);
    s.extend(speeds(0, 1_000, &[(MAC_A, &[1.5, -2.0, 0.25])]));
    s.extend(speeds(1, 51_000, &[]));
    s.extend(speeds(
        2,
        101_000,
        &[(MAC_B, &[3.0]), (MAC_A, &[0.0, 0.0, -7.5])],
    ));
    // An error frame: length 6, kind 2, "bye!!".
    s.extend([6, 0, 2, b'b', b'y', b'e', b'!', b'!']);
    s
}

fn expected() -> Vec<Event> {
    let r = |mac, w: &[f32]| RobotSpeeds {
        mac: MacAddress(mac),
        wheels: w.to_vec(),
    };
    vec![
        Event::Hello(1),
        Event::Frame(Frame::Speeds {
            seq: 0,
            time_us: 1_000,
            robots: vec![r(MAC_A, &[1.5, -2.0, 0.25])],
        }),
        Event::Frame(Frame::Speeds {
            seq: 1,
            time_us: 51_000,
            robots: vec![],
        }),
        Event::Frame(Frame::Speeds {
            seq: 2,
            time_us: 101_000,
            robots: vec![r(MAC_B, &[3.0]), r(MAC_A, &[0.0, 0.0, -7.5])],
        }),
        Event::Frame(Frame::Error("bye!!".into())),
    ]
}

fn drain(d: &mut Decoder, out: &mut Vec<Event>) {
    while let Some(e) = d.next_event().expect("a valid stream") {
        out.push(e);
    }
}

#[test]
fn a_stream_cut_at_every_point_decodes_to_the_same_events() {
    let s = stream();
    for cut in 0..=s.len() {
        let mut d = Decoder::new();
        let mut got = Vec::new();
        d.push(&s[..cut]);
        drain(&mut d, &mut got);
        d.push(&s[cut..]);
        drain(&mut d, &mut got);
        assert_eq!(got, expected(), "cut at {cut}");
        assert_eq!(d.pending(), 0);
    }
}

#[test]
fn a_stream_fed_one_byte_at_a_time_decodes_to_the_same_events() {
    let mut d = Decoder::new();
    let mut got = Vec::new();
    for b in stream() {
        d.push(&[b]);
        drain(&mut d, &mut got);
    }
    assert_eq!(got, expected());
}

#[test]
fn what_encode_writes_is_the_hand_written_stream() {
    let mut out = hello(1);
    for e in expected().into_iter().skip(1) {
        let Event::Frame(f) = e else { unreachable!() };
        f.encode(&mut out);
    }
    assert_eq!(out, stream());
}

#[test]
fn a_peer_of_another_version_is_reported_with_its_version() {
    let mut d = Decoder::new();
    d.push(&hello(2));
    assert_eq!(d.next_event(), Ok(Some(Event::Hello(2))));
}

#[test]
fn a_stranger_is_refused_at_its_first_bytes() {
    let mut d = Decoder::new();
    d.push(b"GE");
    let e = d.next_event().unwrap_err();
    assert_eq!(e, ProtoError::NotOurs(b"G".to_vec()));
    assert_eq!(e.to_string(), "not an NXT bridge peer (it began with 47)");
    // Refused at the first wrong byte, with what came up to it.
    let mut d = Decoder::new();
    d.push(b"ERN");
    assert_eq!(d.next_event(), Ok(None));
    d.push(b"Y\x01\x00\x00\x00");
    let e = d.next_event().unwrap_err();
    assert_eq!(
        e.to_string(),
        "not an NXT bridge peer (it began with 45 52 4e 59)"
    );
}

fn after_hello(frame: &[u8]) -> Result<Option<Event>, ProtoError> {
    let mut d = Decoder::new();
    d.push(&hello(1));
    d.push(frame);
    assert_eq!(d.next_event(), Ok(Some(Event::Hello(1))));
    d.next_event()
}

#[test]
fn each_kind_of_bad_frame_is_an_error_that_says_what_is_wrong() {
    let mac = MacAddress(MAC_A);
    let nan = speeds(0, 0, &[(MAC_A, &[1.0, f32::NAN])]);
    let mut count = speeds(0, 0, &[(MAC_A, &[1.0])]);
    count[15] = 2; // two robots declared, one present
    let mut five = speeds(0, 0, &[(MAC_A, &[1.0])]);
    five[22] = 5; // five wheels declared
    let mut trailing = speeds(0, 0, &[]);
    trailing[0] += 1;
    trailing.push(0);
    let mut many = speeds(0, 0, &[]);
    many[15] = 17;
    let cases: Vec<(Vec<u8>, ProtoError, &str)> = vec![
        (
            vec![0, 0],
            ProtoError::Length(0),
            "a frame of 0 bytes (1 to 1024 allowed)",
        ),
        (
            vec![0x01, 0x04],
            ProtoError::Length(1025),
            "a frame of 1025 bytes (1 to 1024 allowed)",
        ),
        (vec![1, 0, 9], ProtoError::Kind(9), "unknown frame kind 9"),
        (
            count,
            ProtoError::Size {
                kind: "speeds",
                len: 25,
            },
            "a speeds frame of 25 bytes does not hold what it declares",
        ),
        (
            trailing,
            ProtoError::Size {
                kind: "speeds",
                len: 15,
            },
            "a speeds frame of 15 bytes does not hold what it declares",
        ),
        (
            many,
            ProtoError::Robots(17),
            "17 robots in one frame (at most 16)",
        ),
        (
            five,
            ProtoError::Wheels { mac, wheels: 5 },
            "5 wheel speeds for 00:16:53:01:4E:3B (at most 4)",
        ),
        (
            vec![3, 0, 2, 0xff, 0xfe],
            ProtoError::Utf8,
            "an error frame whose message is not UTF-8",
        ),
    ];
    for (bytes, error, text) in cases {
        let got = after_hello(&bytes).unwrap_err();
        assert_eq!(got, error, "{bytes:02x?}");
        assert_eq!(got.to_string(), text);
    }
    match after_hello(&nan).unwrap_err() {
        ProtoError::NotFinite {
            mac: m,
            wheel,
            value,
        } => {
            assert_eq!((m, wheel), (mac, 2));
            assert!(value.is_nan());
        }
        e => panic!("{e:?}"),
    }
}

#[test]
fn a_frame_longer_than_the_limit_is_refused_from_its_header_alone() {
    // Only the two length bytes arrived: the decoder need not wait for 60 000 more.
    assert_eq!(after_hello(&[0x60, 0xea]), Err(ProtoError::Length(60_000)));
}
