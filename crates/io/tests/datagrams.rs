//! Bounded property tests of both decoders, through the same checks the fuzz targets run
//! (`easyrobots_io::check`): arbitrary bytes, and valid datagrams damaged the ways a network
//! and a broken sender damage them — bits flipped, cut short, bytes appended, bytes replaced —
//! never panic, and whatever is accepted keeps the documented bounds. Valid datagrams, written
//! here by hand, decode to the values written and survive `encode`.
//!
//! Bounded by case count (256 per property), so `cargo test` stays quick; `cargo fuzz` runs the
//! same checks without a bound (docs/protocols.md, "Fuzzing").

use easyrobots_io::{check, doraemon, grsim, ssl};
use proptest::prelude::*;

// --- SSL-Vision datagrams assembled by hand: tag = (field << 3) | wire type. ---

fn varint(mut v: u64, out: &mut Vec<u8>) {
    while v >= 0x80 {
        out.push((v as u8 & 0x7f) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

fn key(field: u64, wire: u64, out: &mut Vec<u8>) {
    varint(field << 3 | wire, out);
}

fn uint(field: u64, v: u64, out: &mut Vec<u8>) {
    key(field, 0, out);
    varint(v, out);
}

fn float(field: u64, v: f32, out: &mut Vec<u8>) {
    key(field, 5, out);
    out.extend_from_slice(&v.to_le_bytes());
}

fn double(field: u64, v: f64, out: &mut Vec<u8>) {
    key(field, 1, out);
    out.extend_from_slice(&v.to_le_bytes());
}

fn message(field: u64, inner: &[u8], out: &mut Vec<u8>) {
    key(field, 2, out);
    varint(inner.len() as u64, out);
    out.extend_from_slice(inner);
}

/// A robot: (id, x mm, y mm, orientation rad, confidence).
type Bot = (u32, i32, i32, f32, f32);

fn robot(&(id, x, y, o, c): &Bot) -> Vec<u8> {
    let mut r = Vec::new();
    float(1, c, &mut r);
    uint(2, id.into(), &mut r);
    float(3, x as f32, &mut r);
    float(4, y as f32, &mut r);
    float(5, o, &mut r);
    float(6, 0.0, &mut r);
    float(7, 0.0, &mut r);
    r
}

fn ssl_frame(
    camera: u32,
    t: f64,
    ball: Option<(i32, i32)>,
    yellow: &[Bot],
    blue: &[Bot],
) -> Vec<u8> {
    let mut f = Vec::new();
    uint(1, 7, &mut f);
    double(2, t, &mut f);
    double(3, t + 0.004, &mut f);
    uint(4, camera.into(), &mut f);
    if let Some((x, y)) = ball {
        let mut b = Vec::new();
        float(1, 0.9, &mut b);
        float(3, x as f32, &mut b);
        float(4, y as f32, &mut b);
        float(6, 0.0, &mut b);
        float(7, 0.0, &mut b);
        message(5, &b, &mut f);
    }
    for r in yellow {
        message(6, &robot(r), &mut f);
    }
    for r in blue {
        message(7, &robot(r), &mut f);
    }
    let mut wrapper = Vec::new();
    message(1, &f, &mut wrapper);
    wrapper
}

fn ssl_geometry(length: i32, width: i32) -> Vec<u8> {
    let mut size = Vec::new();
    for (n, v) in [(1, length), (2, width), (3, 1000), (4, 180), (5, 300)] {
        uint(n, v as u64, &mut size);
    }
    let mut data = Vec::new();
    message(1, &size, &mut data);
    let mut wrapper = Vec::new();
    message(2, &data, &mut wrapper);
    wrapper
}

/// A few valid datagrams to damage.
fn ssl_seeds() -> Vec<Vec<u8>> {
    let y = [(3, -1200, 450, 1.5, 0.8), (11, 4000, -2999, -3.1, 1.0)];
    let b = [(0, 0, 0, 0.0, 0.5)];
    vec![
        ssl_frame(0, 1.7e9, Some((100, -200)), &y, &b),
        ssl_frame(3, 12.5, None, &[], &b),
        ssl_geometry(12000, 9000),
    ]
}

const DORAEMON_SEEDS: [&str; 3] = [
    "3 1042 0.0333\n-1500 2000 3100\nrobot1 1 1250.5 -300 0 1.25 120 -40\nball found 0 0 21 0\nrobot2 0\n",
    "1\t7\r\n0 0 2500\r\n  a   yes 1e3 -2e3 0 -3.14159\r\n",
    "0 0\n0 0 0",
];

#[test]
fn the_seeds_are_valid() {
    for s in ssl_seeds() {
        assert!(ssl::decode(&s).is_ok());
    }
    for s in DORAEMON_SEEDS {
        assert!(doraemon::parse(s.as_bytes()).is_ok(), "{s:?}");
    }
}

/// One way a datagram is damaged.
#[derive(Debug, Clone)]
enum Damage {
    FlipBit(usize),
    Truncate(usize),
    Append(Vec<u8>),
    Replace(usize, u8),
    /// A run of bytes repeated: protobuf fields twice, lines twice.
    Repeat(usize, usize),
}

fn damage() -> impl Strategy<Value = Vec<Damage>> {
    let one = prop_oneof![
        any::<usize>().prop_map(Damage::FlipBit),
        any::<usize>().prop_map(Damage::Truncate),
        proptest::collection::vec(any::<u8>(), 1..16).prop_map(Damage::Append),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Damage::Replace(i, b)),
        (any::<usize>(), 1usize..24).prop_map(|(i, n)| Damage::Repeat(i, n)),
    ];
    proptest::collection::vec(one, 1..4)
}

fn apply(mut bytes: Vec<u8>, damage: &[Damage]) -> Vec<u8> {
    for d in damage {
        let len = bytes.len().max(1);
        match d {
            Damage::FlipBit(i) if !bytes.is_empty() => {
                let i = i % (len * 8);
                bytes[i / 8] ^= 1 << (i % 8);
            }
            Damage::Truncate(i) => bytes.truncate(i % len),
            Damage::Append(more) => bytes.extend_from_slice(more),
            Damage::Replace(i, b) if !bytes.is_empty() => bytes[i % len] = *b,
            Damage::Repeat(i, n) if !bytes.is_empty() => {
                let start = i % len;
                let end = (start + n).min(bytes.len());
                let run = bytes[start..end].to_vec();
                bytes.splice(end..end, run);
            }
            _ => {}
        }
    }
    bytes
}

// --- Simulator responses (RobotControlResponse), assembled by hand. ---

fn string(field: u64, v: &str, out: &mut Vec<u8>) {
    message(field, v.as_bytes(), out);
}

/// `RobotControlResponse { errors = 1 { code = 1, message = 2 }…, feedback = 2 { id = 1 { id
/// = 1, team = 2 }, dribbler_ball_contact = 2 }… }`.
fn response(errors: &[(String, String)], feedback: &[(u32, bool)]) -> Vec<u8> {
    let mut out = Vec::new();
    for (code, text) in errors {
        let mut e = Vec::new();
        string(1, code, &mut e);
        string(2, text, &mut e);
        message(1, &e, &mut out);
    }
    for &(id, contact) in feedback {
        let mut rid = Vec::new();
        uint(1, id.into(), &mut rid);
        uint(2, 2, &mut rid);
        let mut f = Vec::new();
        message(1, &rid, &mut f);
        uint(2, contact.into(), &mut f);
        message(2, &f, &mut out);
    }
    out
}

fn response_seed() -> Vec<u8> {
    response(
        &[("E42".into(), "wheel_velocity unsupported".into())],
        &[(5, true), (0, false)],
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn grsim_response_arbitrary_bytes_keep_the_promises(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        check::grsim_response(&bytes);
    }

    #[test]
    fn grsim_response_damaged_datagrams_keep_the_promises(damage in damage()) {
        check::grsim_response(&apply(response_seed(), &damage));
    }

    #[test]
    fn grsim_valid_responses_decode_to_what_was_written(
        errors in proptest::collection::vec((".{0,40}", ".{0,300}"), 0..4),
        feedback in proptest::collection::vec((0u32..16, any::<bool>()), 0..12),
    ) {
        let bytes = response(&errors, &feedback);
        check::grsim_response(&bytes);
        let r = grsim::decode_response(&bytes).unwrap();
        prop_assert_eq!(&r.errors, &errors);
        prop_assert_eq!(r.feedback, feedback.len());
    }

    #[test]
    fn ssl_arbitrary_bytes_keep_the_promises(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        check::ssl(&bytes);
    }

    #[test]
    fn ssl_damaged_datagrams_keep_the_promises(seed in 0usize..3, damage in damage()) {
        check::ssl(&apply(ssl_seeds()[seed].clone(), &damage));
    }

    #[test]
    fn doraemon_arbitrary_bytes_keep_the_promises(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        check::doraemon(&bytes);
    }

    #[test]
    fn doraemon_arbitrary_text_keeps_the_promises(text in "([0-9a-z .+\\-eEinf\t\r]{0,30}\n){0,8}") {
        check::doraemon(text.as_bytes());
    }

    #[test]
    fn doraemon_damaged_datagrams_keep_the_promises(seed in 0usize..3, damage in damage()) {
        check::doraemon(&apply(DORAEMON_SEEDS[seed].as_bytes().to_vec(), &damage));
    }

    /// Valid frames of several robots decode to the values written (mm / 1000), and the checks
    /// (round trip through `encode`, merge) hold for them.
    #[test]
    fn valid_ssl_frames_decode_to_their_values_and_keep_the_promises(
        yellow in proptest::collection::btree_map(0u32..=15, (-100_000i32..=100_000, -100_000i32..=100_000, -6.0f32..6.0, 0.0f32..=1.0), 0..8),
        blue in proptest::collection::btree_map(0u32..=15, (-100_000i32..=100_000, -100_000i32..=100_000, -6.0f32..6.0, 0.0f32..=1.0), 0..8),
        ball in proptest::option::of((-100_000i32..=100_000, -100_000i32..=100_000)),
        camera in any::<u32>(), t in 0.0f64..4e9,
    ) {
        let list = |m: &std::collections::BTreeMap<u32, (i32, i32, f32, f32)>| -> Vec<Bot> {
            m.iter().map(|(&id, &(x, y, o, c))| (id, x, y, o, c)).collect()
        };
        let (y, b) = (list(&yellow), list(&blue));
        let bytes = ssl_frame(camera, t, ball, &y, &b);
        check::ssl(&bytes);
        let d = ssl::decode(&bytes).unwrap().detection.unwrap();
        prop_assert_eq!((d.camera_id, d.t_capture_s), (camera, t));
        prop_assert_eq!(d.robots.len(), y.len() + b.len());
        for (r, (team, &(id, x, yy, o, c))) in d.robots.iter().zip(
            y.iter().map(|r| (ssl::Team::Yellow, r)).chain(b.iter().map(|r| (ssl::Team::Blue, r))),
        ) {
            prop_assert_eq!((r.team, r.id), (team, id));
            // Whole millimetres up to 100 000 are exact in f32; / 1000 is one rounding.
            prop_assert_eq!((r.x_m, r.y_m), (f64::from(x) / 1000.0, f64::from(yy) / 1000.0));
            prop_assert_eq!(r.orientation_rad, Some(f64::from(o)));
            prop_assert_eq!(r.confidence, f64::from(c));
        }
        prop_assert_eq!(d.balls.first().map(|b| (b.x_m, b.y_m)), ball.map(|(x, y)| (f64::from(x) / 1000.0, f64::from(y) / 1000.0)));
    }

    /// Valid Doraemon datagrams keep the promises, and a value past a bound is refused.
    #[test]
    fn doraemon_bounds_are_where_the_docs_put_them(x in -200_000i64..=200_000, o in -8.0f64..8.0) {
        let text = format!("1 5\n0 0 0\nr 1 {x} 0 0 {o}\n");
        check::doraemon(text.as_bytes());
        let accepted = doraemon::parse(text.as_bytes()).is_ok();
        prop_assert_eq!(accepted, x.abs() <= 100_000 && o.abs() <= std::f64::consts::TAU);
    }
}

#[test]
fn oversized_datagrams_are_refused_by_both() {
    let mut big = ssl_seeds()[0].clone();
    big.resize(ssl::MAX_DATAGRAM_BYTES + 1, 0);
    check::ssl(&big);
    assert!(matches!(
        ssl::decode(&big),
        Err(ssl::SslError::Oversized { .. })
    ));
    let mut text = DORAEMON_SEEDS[0].as_bytes().to_vec();
    text.resize(doraemon::MAX_DATAGRAM_BYTES + 1, b' ');
    check::doraemon(&text);
    assert!(matches!(
        doraemon::parse(&text),
        Err(doraemon::DoraemonError::Oversized { .. })
    ));
}

/// Exhaustive where it is cheap: every single-bit flip and every cut of every seed. Some
/// damaged datagrams are still accepted (a flipped mantissa bit is another valid number), so
/// the checks of what is accepted run too, not only the never-panic.
#[test]
fn every_bit_flip_and_every_cut_of_the_seeds_keeps_the_promises() {
    let mut accepted = [0usize; 2];
    let seeds: Vec<(usize, Vec<u8>)> = ssl_seeds()
        .into_iter()
        .map(|s| (0, s))
        .chain(DORAEMON_SEEDS.iter().map(|s| (1, s.as_bytes().to_vec())))
        .collect();
    for (kind, seed) in &seeds {
        let mut variants = Vec::new();
        for bit in 0..seed.len() * 8 {
            let mut v = seed.clone();
            v[bit / 8] ^= 1 << (bit % 8);
            variants.push(v);
        }
        for cut in 0..seed.len() {
            variants.push(seed[..cut].to_vec());
        }
        for v in &variants {
            if *kind == 0 {
                check::ssl(v);
                accepted[0] += usize::from(ssl::decode(v).is_ok());
            } else {
                check::doraemon(v);
                accepted[1] += usize::from(doraemon::parse(v).is_ok());
            }
        }
    }
    assert!(accepted[0] > 50 && accepted[1] > 50, "{accepted:?}");
}

/// The same for a simulator's response: every single-bit flip and cut, and one oversized.
/// A flip inside a string that keeps it valid UTF-8 is still accepted, so the checks of what is
/// accepted run too.
#[test]
fn every_bit_flip_and_cut_of_a_simulator_response_keeps_the_promises() {
    let seed = response_seed();
    let mut accepted = 0;
    for bit in 0..seed.len() * 8 {
        let mut v = seed.clone();
        v[bit / 8] ^= 1 << (bit % 8);
        check::grsim_response(&v);
        accepted += usize::from(grsim::decode_response(&v).is_ok());
    }
    for cut in 0..seed.len() {
        check::grsim_response(&seed[..cut]);
    }
    assert!(accepted > 50, "{accepted}");
    let mut big = seed;
    big.resize(grsim::MAX_DATAGRAM_BYTES + 1, 0);
    check::grsim_response(&big);
    assert!(matches!(
        grsim::decode_response(&big),
        Err(grsim::ResponseError::Oversized { .. })
    ));
}
