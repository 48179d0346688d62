//! The decoders' promises as checks that panic when one is broken: the bodies of the fuzz
//! targets (`crates/io/fuzz`, run by `cargo fuzz`) and of the property tests
//! (`crates/io/tests/datagrams.rs`, run by `cargo test`), so the test command exercises the
//! very code a fuzzer runs.
//!
//! The promises (docs/protocols.md): a decoder never panics, whatever the bytes; a datagram
//! longer than UDP allows is refused; and whatever it accepts is within the bounds it
//! documents — every number finite, coordinates within ±100 m, angles within a turn either
//! way, confidences in [0, 1], robot ids at most 15, times not negative. For SSL-Vision also:
//! an accepted packet survives [`ssl::encode`] unchanged, and [`ssl::merge`] keeps one
//! sighting per object, the most confident. For a simulator's `RobotControlResponse`
//! ([`grsim::decode_response`]): each entry took at least two bytes, and every error, put in
//! words for the controller's health, is at most [`grsim::MAX_ERROR_CHARS`] characters with no
//! control character. For the NXT bridge's stream ([`nxt`]): the same events whatever the
//! reads' sizes, bounds kept, bounded memory, and every accepted frame re-encodes to the very
//! bytes it came from.

use crate::nxt::proto::{self, Decoder, Event, Frame};
use crate::{doraemon, grsim, ssl};

/// Decodes `data` as an SSL-Vision datagram and checks every promise of [`ssl::decode`],
/// [`ssl::encode`] and [`ssl::merge`]; panics when one is broken.
pub fn ssl(data: &[u8]) {
    let decoded = ssl::decode(data);
    if data.len() > ssl::MAX_DATAGRAM_BYTES {
        assert!(
            matches!(decoded, Err(ssl::SslError::Oversized { .. })),
            "{} bytes accepted",
            data.len()
        );
        return;
    }
    let Ok(packet) = decoded else {
        return;
    };
    assert!(packet.detection.is_some() || packet.geometry.is_some());
    if let Some(d) = &packet.detection {
        detection(d);
    }
    if let Some(g) = &packet.geometry {
        let dims = [
            g.field_length_m,
            g.field_width_m,
            g.goal_width_m,
            g.goal_depth_m,
            g.boundary_width_m,
        ];
        let max = f64::from(ssl::MAX_FIELD_DIMENSION_MM) / 1000.0;
        for v in dims {
            assert!(
                v.is_finite() && (0.0..=max).contains(&v),
                "field dimension {v}"
            );
        }
        assert!(g.field_length_m >= 0.001 && g.field_width_m >= 0.001);
    }
    assert_eq!(
        ssl::decode(&ssl::encode(&packet)).as_ref(),
        Ok(&packet),
        "round trip"
    );
    if let Some(d) = packet.detection {
        // The frame with a second camera's copy of it, less sure of every object: the first
        // camera must win each object.
        let mut other = d.clone();
        other.camera_id = d.camera_id.wrapping_add(1);
        for r in &mut other.robots {
            r.confidence *= 0.5;
        }
        for b in &mut other.balls {
            b.confidence *= 0.5;
        }
        merged(std::slice::from_ref(&d));
        merged(&[other.clone(), d.clone()]);
        merged(&[d, other]);
    }
}

fn coordinate(v: f64, what: &str) {
    assert!(
        v.is_finite() && v.abs() <= ssl::MAX_COORDINATE_M,
        "{what} = {v}"
    );
}

fn detection(d: &ssl::Detection) {
    for t in [d.t_capture_s, d.t_sent_s] {
        assert!(t.is_finite() && t >= 0.0, "time {t}");
    }
    for b in &d.balls {
        assert!((0.0..=1.0).contains(&b.confidence), "ball confidence");
        coordinate(b.x_m, "ball x");
        coordinate(b.y_m, "ball y");
        if let Some(z) = b.z_m {
            coordinate(z, "ball z");
        }
    }
    let mut yellow_done = false;
    for r in &d.robots {
        assert!(r.id <= ssl::MAX_ROBOT_ID, "robot id {}", r.id);
        assert!((0.0..=1.0).contains(&r.confidence), "robot confidence");
        coordinate(r.x_m, "robot x");
        coordinate(r.y_m, "robot y");
        if let Some(o) = r.orientation_rad {
            assert!(
                o.is_finite() && o.abs() <= ssl::MAX_ORIENTATION_RAD,
                "orientation {o}"
            );
        }
        // Yellow first, then blue.
        yellow_done |= r.team == ssl::Team::Blue;
        assert!(!(yellow_done && r.team == ssl::Team::Yellow), "team order");
    }
}

/// [`ssl::merge`]'s promises for these frames.
fn merged(frames: &[ssl::Detection]) {
    let m = ssl::merge(frames);
    let keys: Vec<(ssl::Team, u32)> = m
        .robots
        .iter()
        .map(|s| (s.detection.team, s.detection.id))
        .collect();
    assert!(
        keys.windows(2).all(|w| w[0] < w[1]),
        "sorted, one per robot"
    );
    for s in &m.robots {
        let r = s.detection;
        let frame = frames
            .iter()
            .find(|f| f.camera_id == s.camera_id && f.frame_number == s.frame_number)
            .expect("a sighting comes from one of the frames");
        assert!(frame.robots.contains(&r));
        let best = frames
            .iter()
            .flat_map(|f| &f.robots)
            .filter(|o| (o.team, o.id) == (r.team, r.id))
            .map(|o| o.confidence)
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(r.confidence, best, "the most confident wins");
    }
    let seen_robots: Vec<(ssl::Team, u32)> = frames
        .iter()
        .flat_map(|f| &f.robots)
        .map(|r| (r.team, r.id))
        .collect();
    for k in &seen_robots {
        assert!(keys.contains(k), "every robot seen is kept");
    }
    let best_ball = frames
        .iter()
        .flat_map(|f| &f.balls)
        .map(|b| b.confidence)
        .fold(None, |a: Option<f64>, c| Some(a.map_or(c, |a| a.max(c))));
    assert_eq!(m.ball.map(|b| b.detection.confidence), best_ball);
}

/// Parses `data` as a Doraemon datagram and checks every promise of [`doraemon::parse`];
/// panics when one is broken.
pub fn doraemon(data: &[u8]) {
    let parsed = doraemon::parse(data);
    if data.len() > doraemon::MAX_DATAGRAM_BYTES {
        assert!(
            matches!(parsed, Err(doraemon::DoraemonError::Oversized { .. })),
            "{} bytes accepted",
            data.len()
        );
        return;
    }
    let Ok(frame) = parsed else {
        return;
    };
    let point = |p: &doraemon::Point3| {
        for v in [p.x_m, p.y_m, p.z_m] {
            assert!(
                v.is_finite() && v.abs() <= doraemon::MAX_COORDINATE_M,
                "coordinate {v}"
            );
        }
    };
    point(&frame.camera);
    if let Some(s) = frame.since_last_s {
        assert!(
            s.is_finite() && (0.0..=doraemon::MAX_SINCE_LAST_S).contains(&s),
            "since last {s}"
        );
    }
    let mut names: Vec<&str> = Vec::with_capacity(frame.objects.len());
    for o in &frame.objects {
        assert!(!names.contains(&o.name.as_str()), "name {:?} twice", o.name);
        names.push(&o.name);
        assert!(
            !o.name.is_empty() && o.name.bytes().all(|b| b.is_ascii_graphic()),
            "name {:?}",
            o.name
        );
        let Some(seen) = &o.seen else {
            continue;
        };
        point(&seen.position);
        assert!(
            seen.orientation_rad.is_finite()
                && seen.orientation_rad.abs() <= doraemon::MAX_ORIENTATION_RAD,
            "orientation {}",
            seen.orientation_rad
        );
        if let Some((vx, vy)) = seen.velocity_m_s {
            for v in [vx, vy] {
                assert!(
                    v.is_finite() && v.abs() <= doraemon::MAX_SPEED_M_S,
                    "speed {v}"
                );
            }
        }
    }
}

/// Decodes `data` as a simulator's `RobotControlResponse` and checks every promise of
/// [`grsim::decode_response`] and [`grsim::describe_error`]; panics when one is broken.
pub fn grsim_response(data: &[u8]) {
    let decoded = grsim::decode_response(data);
    if data.len() > grsim::MAX_DATAGRAM_BYTES {
        assert!(
            matches!(decoded, Err(grsim::ResponseError::Oversized { .. })),
            "{} bytes accepted",
            data.len()
        );
        return;
    }
    let Ok(response) = decoded else {
        return;
    };
    // Every entry is a key and a length at least.
    assert!(2 * (response.errors.len() + response.feedback) <= data.len());
    for (code, message) in &response.errors {
        assert!(code.len() + message.len() <= data.len());
        let words = grsim::describe_error(code, message);
        assert!(words.chars().count() <= grsim::MAX_ERROR_CHARS, "{words:?}");
        assert!(!words.chars().any(char::is_control), "{words:?}");
        assert!(!words.is_empty());
    }
}

/// Decodes `data` as an NXT bridge stream (hello, then frames) three ways — whole, cut in
/// two at a point the data picks, and a byte at a time — and checks every promise of
/// [`proto::Decoder`]: the same events and the same error in all three; every speeds frame
/// within [`proto::MAX_ROBOTS`], [`proto::MAX_WHEELS`] and finite; every frame re-encoded by
/// [`Frame::encode`] to the very bytes it was read from; and, while more bytes are awaited,
/// never more held than one incomplete hello or frame. Panics when one is broken.
pub fn nxt(data: &[u8]) {
    let whole = nxt_events(&[data]);
    let cut = data.first().map_or(0, |&b| usize::from(b)) % (data.len() + 1);
    assert_eq!(
        nxt_events(&[&data[..cut], &data[cut..]]),
        whole,
        "cut at {cut}"
    );
    let bytes: Vec<&[u8]> = data.chunks(1).collect();
    assert_eq!(nxt_events(&bytes), whole, "a byte at a time");
}

/// The events the decoder yields for `chunks` pushed one after another, with their bytes,
/// then the error that ended them, if one did, in words (a NaN in it is not equal to itself).
fn nxt_events(chunks: &[&[u8]]) -> (Vec<(Event, Vec<u8>)>, Option<String>) {
    let mut d = Decoder::new();
    let mut events = Vec::new();
    let mut stream: Vec<u8> = Vec::new();
    let mut at = 0;
    for c in chunks {
        d.push(c);
        stream.extend_from_slice(c);
        loop {
            match d.next_event() {
                Ok(Some(e)) => {
                    let end = stream.len() - d.pending();
                    let raw = stream[at..end].to_vec();
                    at = end;
                    nxt_event(&e, &raw);
                    events.push((e, raw));
                }
                Ok(None) => {
                    let limit = if events.is_empty() {
                        proto::HELLO_BYTES
                    } else {
                        proto::HEADER_BYTES + proto::MAX_FRAME_BYTES
                    };
                    assert!(d.pending() < limit, "{} bytes held", d.pending());
                    break;
                }
                Err(e) => return (events, Some(e.to_string())),
            }
        }
    }
    (events, None)
}

fn nxt_event(e: &Event, raw: &[u8]) {
    let frame = match e {
        Event::Hello(v) => {
            assert_eq!(raw.len(), proto::HELLO_BYTES);
            assert_eq!(raw[..4], proto::MAGIC);
            assert_eq!(u16::from_le_bytes([raw[4], raw[5]]), *v);
            return;
        }
        Event::Frame(f) => f,
    };
    match frame {
        Frame::Speeds { robots, .. } => {
            assert!(robots.len() <= proto::MAX_ROBOTS);
            for r in robots {
                assert!(r.wheels.len() <= proto::MAX_WHEELS);
                assert!(r.wheels.iter().all(|w| w.is_finite()), "{r:?}");
            }
        }
        Frame::Error(m) => assert!(m.len() <= proto::MAX_MESSAGE_BYTES),
    }
    let mut again = Vec::new();
    frame.encode(&mut again);
    assert_eq!(again, raw, "re-encoded {frame:?}");
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The checks are not vacuous: a datagram that decodes is checked to the end, and the
    /// documented example passes.
    #[test]
    fn the_documented_doraemon_example_passes() {
        let text = "3 1042 0.0333\n-1500 2000 3100\nrobot1 1 1250.5 -300 0 1.25 120 -40\n\
                    ball found 0 0 21 0\nrobot2 0\n";
        assert!(doraemon::parse(text.as_bytes()).is_ok());
        doraemon(text.as_bytes());
    }

    #[test]
    #[should_panic(expected = "ball confidence")]
    fn a_broken_promise_panics() {
        detection(&ssl::Detection {
            camera_id: 0,
            frame_number: 0,
            t_capture_s: 0.0,
            t_sent_s: 0.0,
            balls: vec![ssl::Ball {
                confidence: 1.5,
                x_m: 0.0,
                y_m: 0.0,
                z_m: None,
            }],
            robots: vec![],
        });
    }
}
