//! Bounded property tests of the bridge's stream decoder through the check the fuzz target
//! runs (`easyrobots_io::check::nxt`): arbitrary bytes, arbitrary bytes after a valid hello,
//! and valid streams damaged by flipped bits, cuts, appended and replaced bytes never panic,
//! decode the same whatever the cuts, and keep the bounds. Valid frames, written here by hand,
//! decode to the values written. 256 cases per property; `cargo fuzz run nxt` runs the same
//! check without a bound (docs/protocols.md, "Fuzzing").

use super::{hello, speeds};
use easyrobots_core::model::MacAddress;
use easyrobots_io::check;
use easyrobots_io::nxt::proto::{Decoder, Event, Frame, RobotSpeeds};
use proptest::prelude::*;

type Robots = Vec<([u8; 6], Vec<f32>)>;

fn robots_of(speed: impl Strategy<Value = f32> + Clone) -> impl Strategy<Value = Robots> {
    proptest::collection::vec(
        (any::<[u8; 6]>(), proptest::collection::vec(speed, 0..=4)),
        0..=16,
    )
}

/// Valid robots: finite speeds.
fn robots() -> impl Strategy<Value = Robots> {
    robots_of(-1e6f32..1e6)
}

/// Any f32 now and then, NaN and infinities included: what a broken client writes.
fn any_robots() -> impl Strategy<Value = Robots> {
    robots_of(prop_oneof![4 => -1e6f32..1e6, 1 => any::<f32>()])
}

fn stream(frames: &[(u32, u64, Robots)]) -> Vec<u8> {
    let mut s = hello(1);
    for (seq, t, r) in frames {
        let r: Vec<([u8; 6], &[f32])> = r.iter().map(|(m, w)| (*m, w.as_slice())).collect();
        s.extend(speeds(*seq, *t, &r));
    }
    s
}

#[derive(Debug, Clone)]
enum Damage {
    FlipBit(usize),
    Truncate(usize),
    Append(Vec<u8>),
    Replace(usize, u8),
}

fn damage() -> impl Strategy<Value = Vec<Damage>> {
    let one = prop_oneof![
        any::<usize>().prop_map(Damage::FlipBit),
        any::<usize>().prop_map(Damage::Truncate),
        proptest::collection::vec(any::<u8>(), 1..16).prop_map(Damage::Append),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Damage::Replace(i, b)),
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
            _ => {}
        }
    }
    bytes
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_keep_the_promises(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        check::nxt(&bytes);
    }

    #[test]
    fn arbitrary_bytes_after_a_hello_keep_the_promises(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let mut s = hello(1);
        s.extend(bytes);
        check::nxt(&s);
    }

    #[test]
    fn damaged_streams_keep_the_promises(
        frames in proptest::collection::vec((any::<u32>(), any::<u64>(), any_robots()), 1..4),
        damage in damage(),
    ) {
        check::nxt(&apply(stream(&frames), &damage));
    }

    #[test]
    fn valid_streams_decode_to_the_values_written(
        frames in proptest::collection::vec((any::<u32>(), any::<u64>(), robots()), 0..4),
    ) {
        let s = stream(&frames);
        check::nxt(&s);
        let mut d = Decoder::new();
        d.push(&s);
        prop_assert_eq!(d.next_event(), Ok(Some(Event::Hello(1))));
        for (seq, time_us, r) in &frames {
            let want = Frame::Speeds {
                seq: *seq,
                time_us: *time_us,
                robots: r.iter().map(|(m, w)| RobotSpeeds { mac: MacAddress(*m), wheels: w.clone() }).collect(),
            };
            prop_assert_eq!(d.next_event(), Ok(Some(Event::Frame(want))));
        }
        prop_assert_eq!(d.next_event(), Ok(None));
        prop_assert_eq!(d.pending(), 0);
    }
}

#[test]
fn the_seeds_keep_the_promises() {
    for entry in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/fuzz/seeds/nxt")).unwrap()
    {
        let bytes = std::fs::read(entry.unwrap().path()).unwrap();
        check::nxt(&bytes);
        let mut d = Decoder::new();
        d.push(&bytes);
        let mut n = 0;
        while d.next_event().expect("a seed is a valid stream").is_some() {
            n += 1;
        }
        assert!(n >= 2, "a hello and a frame at least");
    }
}

/// Found by `cargo fuzz run nxt` (its input is `nan.bin`): a NaN speed is refused the same
/// way however the bytes are cut, and the check compares errors in words (a NaN is not equal
/// to itself, so comparing the error values failed).
#[test]
fn regression_a_nan_speed_is_the_same_error_at_every_cut() {
    let mut s = hello(1);
    s.extend(speeds(
        0,
        1000,
        &[([0, 0x16, 0x53, 1, 0x4e, 0x3b], &[f32::NAN, 1.0])],
    ));
    for cut in 0..=s.len() {
        let mut d = Decoder::new();
        let mut error = None;
        for part in [&s[..cut], &s[cut..]] {
            d.push(part);
            loop {
                match d.next_event() {
                    Ok(Some(_)) => {}
                    Ok(None) => break,
                    Err(e) => {
                        error = Some(e.to_string());
                        break;
                    }
                }
            }
            if error.is_some() {
                break;
            }
        }
        assert_eq!(
            error.as_deref(),
            Some("wheel 1 of 00:16:53:01:4E:3B has speed NaN"),
            "cut at {cut}"
        );
    }
    check::nxt(&s);
    check::nxt(include_bytes!("nan.bin"));
}
