use super::*;
use proptest::prelude::*;

fn p(text: &str) -> Result<Frame, DoraemonError> {
    parse(text.as_bytes())
}

fn seen(
    x_m: f64,
    y_m: f64,
    z_m: f64,
    orientation_rad: f64,
    velocity_m_s: Option<(f64, f64)>,
) -> Option<Seen> {
    Some(Seen {
        position: Point3 { x_m, y_m, z_m },
        orientation_rad,
        velocity_m_s,
    })
}

#[test]
fn the_documented_example_parses_to_metres() {
    // The example of docs/protocols.md, as the page shows it.
    let doc = include_str!("../../../../docs/protocols.md");
    let start = doc.find("### Example\n\n```text\n").unwrap() + "### Example\n\n```text\n".len();
    let text = &doc[start..start + doc[start..].find("```").unwrap()];
    assert!(text.starts_with("3 1042 0.0333\n"), "{text}");
    let f = p(text).unwrap();
    assert_eq!(f.frame_number, 1042);
    assert_eq!(f.since_last_s, Some(0.0333));
    assert_eq!(
        f.camera,
        Point3 {
            x_m: -1.5,
            y_m: 2.0,
            z_m: 3.1
        }
    );
    assert_eq!(
        f.objects,
        vec![
            Object {
                name: "robot1".into(),
                seen: seen(1.2505, -0.3, 0.0, 1.25, Some((0.12, -0.04)))
            },
            Object {
                name: "ball".into(),
                seen: seen(0.0, 0.0, 0.021, 0.0, None)
            },
            Object {
                name: "robot2".into(),
                seen: None
            },
        ]
    );
}

#[test]
fn whitespace_crlf_blank_lines_and_trailing_tokens_are_accepted() {
    let text = "\r\n\n  2\t7   \r\n\t0 0 2500 0.1 extra\r\n\r\n r1  TRUE 10 20 30 -0.5 1 2 3 4\r\n  \n r2 Lost 999 999\r\n\r\n";
    let f = p(text).unwrap();
    assert_eq!((f.frame_number, f.since_last_s), (7, None));
    assert_eq!(f.camera.z_m, 2.5);
    assert_eq!(
        f.objects[0].seen,
        seen(0.01, 0.02, 0.03, -0.5, Some((0.001, 0.002)))
    );
    assert_eq!(
        f.objects[1],
        Object {
            name: "r2".into(),
            seen: None
        }
    );
}

#[test]
fn an_empty_frame_and_spellings_of_the_flag() {
    assert_eq!(p("0 1 0.02\n0 0 0").unwrap().objects, vec![]);
    for (flag, found) in [
        ("1", true),
        ("found", true),
        ("Yes", true),
        ("0", false),
        ("NOTFOUND", false),
        ("no", false),
        ("false", false),
    ] {
        let f = p(&format!("1 1\n0 0 0\nb {flag} 1 2 3 0\n")).unwrap();
        assert_eq!(f.objects[0].seen.is_some(), found, "{flag}");
    }
}

#[test]
fn malformed_datagrams_have_typed_errors() {
    assert_eq!(p(""), Err(DoraemonError::Empty));
    assert_eq!(p(" \r\n\n\t\n"), Err(DoraemonError::Empty));
    assert_eq!(
        p("1 1 0.1\n"),
        Err(DoraemonError::MissingLine { what: "camera" })
    );
    assert_eq!(
        p("1\n"),
        Err(DoraemonError::MissingField {
            line: 1,
            what: "frame number"
        })
    );
    assert_eq!(
        p("1 5\n0 0\n"),
        Err(DoraemonError::MissingField {
            line: 2,
            what: "camera z"
        })
    );
    assert_eq!(
        p("x 5\n0 0 0\n"),
        Err(DoraemonError::BadNumber {
            line: 1,
            what: "object count",
            token: "x".into()
        })
    );
    assert_eq!(
        p("1 -5\n0 0 0\n"),
        Err(DoraemonError::BadNumber {
            line: 1,
            what: "frame number",
            token: "-5".into()
        })
    );
    let e = p("1 5\n0 0 0\n\nr1 1 10 2O 0 0\n").unwrap_err();
    assert_eq!(
        e,
        DoraemonError::BadNumber {
            line: 4,
            what: "y",
            token: "2O".into()
        }
    );
    assert_eq!(e.to_string(), "line 4: y `2O` is not a number");
    assert_eq!(
        p("1 5\n0 0 0\nr1 1 10 20 0\n"),
        Err(DoraemonError::MissingField {
            line: 3,
            what: "orientation"
        })
    );
    assert_eq!(
        p("1 5\n0 0 0\nr1 1 10 20 0 0 5\n"),
        Err(DoraemonError::MissingField {
            line: 3,
            what: "vy"
        })
    );
    assert_eq!(
        p("1 5\n0 0 0\nr1\n"),
        Err(DoraemonError::MissingField {
            line: 3,
            what: "found flag"
        })
    );
    let e = p("1 5\n0 0 0\nr1 maybe 1 2 3 0\n").unwrap_err();
    assert_eq!(
        e,
        DoraemonError::BadFlag {
            line: 3,
            token: "maybe".into()
        }
    );
    assert_eq!(
        e.to_string(),
        "line 3: found flag `maybe` is not one of 1, 0, found, lost, true, false, yes, no"
    );
}

#[test]
fn a_count_that_disagrees_with_the_lines_is_refused() {
    // A datagram cut after its second object line.
    let e = p("3 9 0.03\n0 0 3000\na 1 0 0 0 0\nb 1 0 0 0 0\n").unwrap_err();
    assert_eq!(
        e,
        DoraemonError::CountMismatch {
            declared: 3,
            found: 2
        }
    );
    assert_eq!(
        e.to_string(),
        "the header announces 3 object(s) but 2 object line(s) follow"
    );
    assert_eq!(
        p("0 9\n0 0 0\na 0\n"),
        Err(DoraemonError::CountMismatch {
            declared: 0,
            found: 1
        })
    );
}

#[test]
fn duplicate_names_are_refused() {
    let e = p("2 1\n0 0 0\nr1 1 0 0 0 0\nr1 0\n").unwrap_err();
    assert_eq!(
        e,
        DoraemonError::DuplicateName {
            line: 4,
            name: "r1".into(),
            first: 3
        }
    );
}

#[test]
fn absurd_numbers_are_out_of_range() {
    let out = |t: &str| match p(t) {
        Err(DoraemonError::OutOfRange {
            line,
            what,
            value,
            min,
            max,
            ..
        }) => (line, what, value, min, max),
        other => panic!("{other:?}"),
    };
    assert!(p("1 1\n0 0 0\nr 1 100000 -100000 0 0\n").is_ok());
    assert_eq!(
        out("1 1\n0 0 0\nr 1 100001 0 0 0\n"),
        (3, "x", 100_001.0, -100_000.0, 100_000.0)
    );
    assert_eq!(out("1 1\n0 0 inf\n").1, "camera z");
    let (line, what, value, ..) = out("1 1\n0 0 0\nr 1 0 NaN 0 0\n");
    assert_eq!((line, what), (3, "y"));
    assert!(value.is_nan());
    assert_eq!(
        out("1 1\n0 0 0\nr 1 0 0 0 7\n"),
        (
            3,
            "orientation",
            7.0,
            -std::f64::consts::TAU,
            std::f64::consts::TAU
        )
    );
    assert_eq!(out("1 1\n0 0 0\nr 1 0 0 0 0 1e9 0\n").1, "vx");
    assert_eq!(
        out("1 1 -0.5\n0 0 0\n"),
        (1, "time since last frame", -0.5, 0.0, 3600.0)
    );
    assert_eq!(out("1 1 1e6\n0 0 0\n").1, "time since last frame");
    let e = p("0 1 -0.5\n0 0 0\n").unwrap_err();
    assert_eq!(
        e.to_string(),
        "line 1: time since last frame = -0.5 s is outside [0, 3600] s"
    );
    let e = p("0 1\n0 0 -1e9\n").unwrap_err();
    assert_eq!(
        e.to_string(),
        "line 2: camera z = -1000000000 mm is outside [-100000, 100000] mm"
    );
}

#[test]
fn non_ascii_and_control_bytes_are_refused() {
    assert_eq!(
        parse(b"0 1\n0 0 0\n\xc3\xa9 1 0 0 0 0"),
        Err(DoraemonError::InvalidByte {
            line: 3,
            byte: 0xc3
        })
    );
    assert_eq!(
        parse(b"0 1\0\n0 0 0"),
        Err(DoraemonError::InvalidByte { line: 1, byte: 0 })
    );
    let big = vec![b' '; MAX_DATAGRAM_BYTES + 1];
    assert_eq!(
        parse(&big),
        Err(DoraemonError::Oversized {
            len: 65_508,
            max: 65_507
        })
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        let _ = parse(&bytes);
    }

    #[test]
    fn arbitrary_ascii_lines_never_panic(text in "([0-9a-z .\\-e\t\r]{0,24}\n){0,6}") {
        let _ = parse(text.as_bytes());
    }

    /// Datagrams written with random whitespace and line ends parse to the values written,
    /// millimetres divided by 1000.
    #[test]
    fn written_datagrams_parse_to_their_values(
        objects in proptest::collection::vec((any::<bool>(), -100_000i32..=100_000, -100_000i32..=100_000, 0i32..=3000, -31_415i32..=31_415, proptest::option::of((-5000i32..=5000, -5000i32..=5000))), 0..10),
        frame in any::<u32>(),
        gap in "[ \t]{1,3}", eol in "(\n|\r\n)",
    ) {
        let mut text = format!("{}{gap}{frame}{gap}0.033{eol}-1000{gap}2000{gap}3000{eol}", objects.len());
        for (i, &(found, x, y, z, o, v)) in objects.iter().enumerate() {
            if found {
                text += &format!("o{i}{gap}1{gap}{x}{gap}{y}{gap}{z}{gap}{}", f64::from(o) / 10_000.0);
                if let Some((vx, vy)) = v {
                    text += &format!("{gap}{vx}{gap}{vy}");
                }
            } else {
                text += &format!("o{i}{gap}0");
            }
            text += &eol;
        }
        let f = parse(text.as_bytes()).unwrap();
        prop_assert_eq!(f.frame_number, u64::from(frame));
        prop_assert_eq!(f.objects.len(), objects.len());
        for (got, &(found, x, y, z, o, v)) in f.objects.iter().zip(&objects) {
            let want = found.then(|| Seen {
                position: Point3 { x_m: f64::from(x) / 1000.0, y_m: f64::from(y) / 1000.0, z_m: f64::from(z) / 1000.0 },
                orientation_rad: f64::from(o) / 10_000.0,
                velocity_m_s: v.map(|(vx, vy)| (f64::from(vx) / 1000.0, f64::from(vy) / 1000.0)),
            });
            prop_assert_eq!(got.seen, want);
        }
    }
}
