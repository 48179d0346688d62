//! Loading never panics, and neither does rendering what it reports: not on arbitrary bytes,
//! not on mutated seed files, not on generated files with very long lines, very long names and
//! extreme numbers. Every diagnostic is rendered with and without colour, and shows its true
//! `file:line:column`.

use easyrobots_config::{parse_bytes, parse_str, Diagnostic, LoadError, Loaded, Origin};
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

/// Renders everything a load produced, coloured and plain, checking that each diagnostic
/// points into the text and shows its own location.
fn render_all(text: &str, result: &Result<Loaded, LoadError>) -> Result<(), TestCaseError> {
    let (diagnostics, source): (Vec<&Diagnostic>, &str) = match result {
        Ok(l) => (l.warnings.iter().collect(), text),
        Err(e) => (
            e.errors().iter().chain(e.warnings()).collect(),
            e.source_text().unwrap_or(text),
        ),
    };
    for d in diagnostics {
        prop_assert!(d.span.end <= source.len());
        prop_assert!(d.line >= 1 && d.column >= 1);
        for color in [false, true] {
            let out = d.render(source, color);
            prop_assert!(
                out.contains(&d.location()),
                "{} not in:\n{}",
                d.location(),
                out
            );
        }
    }
    if let Err(e) = result {
        let _ = e.render(false);
        let _ = e.render(true);
    }
    Ok(())
}

/// Numbers at and beyond every edge.
fn extreme_number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("1e308".to_owned()),
        Just("-1e308".to_owned()),
        Just("1e309".to_owned()),
        Just("4.9e-324".to_owned()),
        Just("-0".to_owned()),
        Just("0".to_owned()),
        Just("NaN".to_owned()),
        Just("-inf".to_owned()),
        Just("1e300".to_owned()),
        Just("999999999999999999999999999999".to_owned()),
        Just("0x10".to_owned()),
        Just("".to_owned()),
        Just("1e300s".to_owned()),
        Just("18446744073709551616".to_owned()),
        any::<f64>().prop_map(|x| x.to_string()),
        (-1e4f64..1e4).prop_map(|x| x.to_string()),
    ]
}

/// A name: short, very long, or with characters of several widths.
fn name() -> impl Strategy<Value = String> {
    prop_oneof![
        "[a-z]{1,8}",
        "[a-zA-Z0-9]{1000,3000}",
        "[é☕漢a-z]{1,200}",
        Just("ball".to_owned()),
    ]
}

/// A generated application: a sensor, robots with extreme values, a simulation; on one line
/// or many.
fn application() -> impl Strategy<Value = String> {
    (
        proptest::collection::vec((name(), extreme_number(), extreme_number()), 0..40),
        extreme_number(),
        extreme_number(),
        any::<bool>(),
    )
        .prop_map(|(robots, length, period, one_line)| {
            let sep = if one_line { "" } else { "\n  " };
            let mut s = format!(
                "<application xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">{sep}<sensor xsi:type=\"GlobalPositionSensor\" id=\"vision\" period=\"{period}\"/>"
            );
            let mut places = String::new();
            for (id, rim, x) in &robots {
                s.push_str(&format!(
                    "{sep}<entity xsi:type=\"AbstractRobot\" id=\"{id}\" positionId=\"vision\" maxwheelrotation=\"{rim}\"/>"
                ));
                places.push_str(&format!(
                    "<place entity=\"{id}\" x=\"{x}\" y=\"0\" radius=\"{rim}\"/>"
                ));
            }
            s.push_str(&format!(
                "{sep}<simulation fieldLength=\"{length}\">{places}</simulation>{sep}</application>"
            ));
            s
        })
}

proptest! {
    // 256 cases by default (a second or two); PROPTEST_CASES=N runs a longer hunt.
    #![proptest_config(ProptestConfig { cases: cases(), ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(
        bom in prop_oneof![Just(vec![]), Just(vec![0xEF, 0xBB, 0xBF]), Just(vec![0xFF, 0xFE]), Just(vec![0xFE, 0xFF])],
        bytes in proptest::collection::vec(any::<u8>(), 0..512),
    ) {
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let result = parse_str(&text, &Origin::named("fuzz.xml"));
        render_all(&text, &result)?;
        let mut raw = bom;
        raw.extend_from_slice(&bytes);
        let result = parse_bytes(&raw, &Origin::named("fuzz.xml"));
        render_all("", &result)?;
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
        let text = String::from_utf8_lossy(&text).into_owned();
        let result = parse_str(&text, &Origin::named("fuzz.xml"));
        render_all(&text, &result)?;
    }
}

proptest! {
    // Generated files are large; a quarter of the cases keeps the suite quick.
    #![proptest_config(ProptestConfig { cases: cases().div_ceil(4), ..ProptestConfig::default() })]

    #[test]
    fn long_lines_long_names_and_extreme_numbers_never_panic(text in application()) {
        let result = parse_str(&text, &Origin::named("generated.xml"));
        render_all(&text, &result)?;
    }
}
