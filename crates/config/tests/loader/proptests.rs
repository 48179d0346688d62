//! Loading never panics: not on arbitrary bytes, not on mutated seed files.

use easyrobots_config::{parse_str, Origin};
use proptest::prelude::*;

use crate::data;

fn fixtures() -> Vec<String> {
    [
        "entities.xml",
        "sensors.xml",
        "strategies.xml",
        "java-strategy.xml",
    ]
    .iter()
    .map(|n| std::fs::read_to_string(data("fixtures/seed").join(n)).unwrap())
    .chain(
        [
            "many-errors.xml",
            "mecanum-rank-deficient.xml",
            "sensor-cycle.xml",
        ]
        .iter()
        .map(|n| std::fs::read_to_string(data("golden").join(n)).unwrap()),
    )
    .collect()
}

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(256)
}

/// One edit of a byte string.
#[derive(Debug, Clone)]
enum Edit {
    Delete { at: usize, len: usize },
    Insert { at: usize, bytes: Vec<u8> },
    Replace { at: usize, byte: u8 },
    Duplicate { at: usize, len: usize },
}

fn edit() -> impl Strategy<Value = Edit> {
    // Bytes that matter to XML and to numbers, plus anything.
    let interesting = prop_oneof![
        Just(b'<'),
        Just(b'>'),
        Just(b'"'),
        Just(b'/'),
        Just(b'='),
        Just(b'-'),
        Just(b'.'),
        Just(b'e'),
        Just(b'0'),
        Just(b'&'),
        Just(b':'),
        any::<u8>(),
    ];
    prop_oneof![
        (any::<usize>(), 1usize..40).prop_map(|(at, len)| Edit::Delete { at, len }),
        (
            any::<usize>(),
            proptest::collection::vec(interesting.clone(), 1..8)
        )
            .prop_map(|(at, bytes)| Edit::Insert { at, bytes }),
        (any::<usize>(), interesting).prop_map(|(at, byte)| Edit::Replace { at, byte }),
        (any::<usize>(), 1usize..200).prop_map(|(at, len)| Edit::Duplicate { at, len }),
    ]
}

fn apply(text: &mut Vec<u8>, e: &Edit) {
    let n = text.len().max(1);
    match e {
        Edit::Delete { at, len } => {
            let at = at % n;
            let end = (at + len).min(text.len());
            text.drain(at.min(end)..end);
        }
        Edit::Insert { at, bytes } => {
            let at = at % (text.len() + 1);
            text.splice(at..at, bytes.iter().copied());
        }
        Edit::Replace { at, byte } => {
            if !text.is_empty() {
                text[at % n] = *byte;
            }
        }
        Edit::Duplicate { at, len } => {
            let at = at % n;
            let end = (at + len).min(text.len());
            let copy = text[at.min(end)..end].to_vec();
            text.splice(end..end, copy);
        }
    }
}

proptest! {
    // 256 cases by default (a second or two); PROPTEST_CASES=N runs a longer hunt.
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = parse_str(&text, &Origin::named("fuzz.xml"));
    }

    #[test]
    fn mutated_files_never_panic(
        which in 0usize..7,
        edits in proptest::collection::vec(edit(), 1..6),
    ) {
        let mut text = fixtures()[which].clone().into_bytes();
        for e in &edits {
            apply(&mut text, e);
        }
        let text = String::from_utf8_lossy(&text);
        match parse_str(&text, &Origin::named("fuzz.xml")) {
            Ok(_) => {}
            Err(e) => {
                // Every diagnostic must point into the text and render.
                for d in e.errors() {
                    prop_assert!(d.span.end <= text.len());
                    prop_assert!(d.line >= 1 && d.column >= 1);
                }
                let _ = e.render(false);
            }
        }
    }
}
