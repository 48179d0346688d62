//! Files as they arrive: encodings, directories, text cut short.

use std::path::PathBuf;

use easyrobots_config::{load, parse_bytes, parse_str, ErrorKind, LoadError, Origin};

const APP: &str = "<?xml version=\"1.0\" encoding=\"UTF-16\"?>\n<application name=\"café ☕\" xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">\n  <sensor xsi:type=\"GlobalPositionSensor\" id=\"vision\" />\n  <entity xsi:type=\"Entity\" id=\"ball\" positionId=\"vision\" />\n</application>\n";

/// A fresh directory under the system's temporary one, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        let dir = std::env::temp_dir().join(format!("easyrobots-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.0).ok();
    }
}

fn utf16(text: &str, little: bool, bom: bool) -> Vec<u8> {
    let mut out = Vec::new();
    let units = bom.then_some(0xFEFF).into_iter().chain(text.encode_utf16());
    for u in units {
        out.extend_from_slice(&if little {
            u.to_le_bytes()
        } else {
            u.to_be_bytes()
        });
    }
    out
}

#[test]
fn utf16_with_a_byte_order_mark_loads_from_disk() {
    let dir = TempDir::new("utf16");
    for (name, little) in [("le.xml", true), ("be.xml", false)] {
        let bytes = utf16(APP, little, true);
        // Really UTF-16: the BOM, then `<` followed (LE) or preceded (BE) by a zero byte.
        assert_eq!(
            &bytes[..2],
            if little { [0xFF, 0xFE] } else { [0xFE, 0xFF] }
        );
        let path = dir.0.join(name);
        std::fs::write(&path, &bytes).unwrap();
        let l = match load(&path) {
            Ok(l) => l,
            Err(e) => panic!("{name}: {}", e.render(false)),
        };
        assert_eq!(l.app.name.as_deref(), Some("café ☕"), "{name}");
        assert!(l.app.entities.find("ball").is_some());
    }
}

#[test]
fn utf16_errors_are_located_in_characters() {
    let text = APP.replace("positionId=\"vision\"", "positionId=\"visoin\"");
    let e = parse_bytes(&utf16(&text, false, true), &Origin::named("be.xml")).unwrap_err();
    let d = &e.errors()[0];
    // Line 4, after `  <entity xsi:type="Entity" id="ball" positionId="`.
    let column = "  <entity xsi:type=\"Entity\" id=\"ball\" positionId=\"".len() + 1;
    assert_eq!((d.line, d.column), (4, column));
    assert!(e.render(false).contains(&format!("be.xml:4:{column}")));
}

#[test]
fn utf8_with_a_byte_order_mark_and_utf16_without_one_load() {
    let plain = APP.replace("encoding=\"UTF-16\"", "encoding=\"UTF-8\"");
    let mut bom = vec![0xEF, 0xBB, 0xBF];
    bom.extend_from_slice(plain.as_bytes());
    let l = parse_bytes(&bom, &Origin::named("bom.xml")).unwrap();
    assert_eq!(l.app.name.as_deref(), Some("café ☕"));
    let l = parse_bytes(&utf16(APP, true, false), &Origin::named("le.xml")).unwrap();
    assert_eq!(l.app.name.as_deref(), Some("café ☕"));
}

#[test]
fn broken_utf16_is_located_at_the_unpaired_surrogate() {
    let mut bytes = utf16("<application>\n  x", true, true);
    bytes.extend_from_slice(&0xD800u16.to_le_bytes());
    bytes.extend_from_slice(&utf16("</application>", true, false));
    let e = parse_bytes(&bytes, &Origin::named("bad16.xml")).unwrap_err();
    let d = &e.errors()[0];
    assert_eq!((d.line, d.column), (2, 4));
    assert!(d.message.contains("0xD800"), "{}", d.message);
    assert_eq!(e.kind(), ErrorKind::Invalid);
    let _ = e.render(true);
}

#[test]
fn a_latin1_file_that_says_so_is_told_to_save_as_utf8() {
    let bytes =
        b"<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>\n<application name=\"caf\xe9\"/>\n";
    let e = parse_bytes(bytes, &Origin::named("l1.xml")).unwrap_err();
    let d = &e.errors()[0];
    assert_eq!((d.line, d.column), (2, 23));
    assert!(
        d.help
            .as_deref()
            .unwrap()
            .contains("encoding=\"ISO-8859-1\""),
        "{:?}",
        d.help
    );
}

#[test]
fn a_directory_is_an_input_error_that_says_so() {
    let dir = TempDir::new("dir");
    std::fs::write(dir.0.join("team.xml"), APP).unwrap();
    std::fs::write(dir.0.join("notes.txt"), "x").unwrap();
    let e = load(&dir.0).unwrap_err();
    assert!(matches!(e, LoadError::IsDirectory { .. }), "{e:?}");
    assert_eq!(e.kind(), ErrorKind::Input);
    let text = e.render(false);
    assert_eq!(
        text,
        format!(
            "error: {} is a directory, not an application file; it holds `team.xml`\n",
            dir.0.display()
        )
    );
    // Even one named like an application file.
    let named = dir.0.join("looks.xml");
    std::fs::create_dir(&named).unwrap();
    assert!(matches!(
        load(&named).unwrap_err(),
        LoadError::IsDirectory { .. }
    ));
}

#[test]
fn a_missing_file_and_an_unknown_extension_are_input_errors() {
    assert_eq!(
        load(std::path::Path::new("/no/such/app.xml"))
            .unwrap_err()
            .kind(),
        ErrorKind::Input
    );
    assert_eq!(
        load(std::path::Path::new("/no/such/app.toml"))
            .unwrap_err()
            .kind(),
        ErrorKind::Input
    );
}

#[test]
fn a_truncated_file_points_at_the_element_left_open() {
    let text = "<application xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">\n  <sensor id=\"a\" />\n  <!-- <entity> -->\n  <strategy id=\"s\" period=\"a>b\">\n    <controlledRobot>r</controlledRobot>\n";
    let e = parse_str(text, &Origin::named("cut.xml")).unwrap_err();
    assert_eq!(e.errors().len(), 1);
    let d = &e.errors()[0];
    assert_eq!(d.message, "`<strategy>` opened at 4:3 is never closed");
    assert_eq!((d.line, d.column), (4, 3));
    assert_eq!(&text[d.span.clone()], "<strategy");
    assert_eq!(d.related[0].1, "the file ends here");
    assert!(d.help.as_deref().unwrap().contains("</strategy>"));
    let out = e.render(false);
    assert!(out.contains("cut.xml:4:3"), "{out}");

    // Cut inside a start tag: that element is the one left open.
    let e = parse_str(
        &text[..text.find("period").unwrap()],
        &Origin::named("cut.xml"),
    )
    .unwrap_err();
    assert_eq!(
        e.errors()[0].message,
        "`<strategy>` opened at 4:3 is never closed"
    );
    // Only the root left open.
    let e = parse_str(
        "<application>\n  <sensor id=\"a\"/>\n",
        &Origin::named("cut.xml"),
    )
    .unwrap_err();
    assert_eq!(
        e.errors()[0].message,
        "`<application>` opened at 1:1 is never closed"
    );
}

#[test]
fn warnings_of_a_utf16_file_render_from_its_decoded_text() {
    let text = APP.replace("id=\"vision\"", "id=\"vision\" period=\"0.03\"");
    let l = parse_bytes(&utf16(&text, true, true), &Origin::named("le.xml")).unwrap();
    assert_eq!(l.warnings.len(), 1);
    let out = l.render_warnings(false);
    assert!(out.contains("le.xml:3:"), "{out}");
    assert!(out.contains("period=\"0.03\""), "{out}");
    assert_eq!(l.source_text, text.replace("\u{FEFF}", ""));
}

#[test]
fn utf16_cut_by_one_byte_says_the_file_ends_mid_character() {
    const CUT: &str = "the file ends in the middle of a UTF-16 character (odd number of bytes)";
    for little in [true, false] {
        let mut bytes = utf16(APP, little, true);
        bytes.pop();
        assert_eq!(bytes.len() % 2, 1);
        let e = parse_bytes(&bytes, &Origin::named("cut16.xml")).unwrap_err();
        let messages: Vec<&str> = e.errors().iter().map(|d| d.message.as_str()).collect();
        assert_eq!(messages, [CUT], "little endian: {little}");
        // At the last character left: the `>` of `</application>` (the newline lost a byte).
        let d = &e.errors()[0];
        assert_eq!((d.line, d.column), (5, "</application".len() + 1));
        assert!(e.render(false).contains("the file ends here"));
    }
    // Cut inside a surrogate pair: the same single error, not an unpaired surrogate as well.
    let mut bytes = utf16("<application name=\"🤖", true, true);
    bytes.pop();
    let e = parse_bytes(&bytes, &Origin::named("cut16.xml")).unwrap_err();
    let messages: Vec<&str> = e.errors().iter().map(|d| d.message.as_str()).collect();
    assert_eq!(messages, [CUT]);
}

#[test]
fn an_empty_or_blank_file_says_it_is_empty() {
    const EMPTY: &str = "the file is empty: an application file starts with <application …>";
    for text in ["", "   ", "\n\n\t \r\n"] {
        let e = parse_str(text, &Origin::named("empty.xml")).unwrap_err();
        assert_eq!(e.errors().len(), 1, "{text:?}");
        assert_eq!(e.errors()[0].message, EMPTY, "{text:?}");
        let out = e.render(false);
        assert!(out.contains("empty.xml:1:1"), "{out}");
        assert!(out.contains("help: write <application xmlns:xsi="), "{out}");
    }
    // Only byte-order marks.
    for bom in [&[0xEF, 0xBB, 0xBF][..], &[0xFF, 0xFE], &[0xFE, 0xFF]] {
        let e = parse_bytes(bom, &Origin::named("empty.xml")).unwrap_err();
        assert_eq!(e.errors()[0].message, EMPTY, "{bom:?}");
    }
    // A prolog and a comment, but no element.
    let e = parse_str(
        "<?xml version=\"1.0\"?>\n<!-- to do -->\n",
        &Origin::named("empty.xml"),
    )
    .unwrap_err();
    assert_eq!(
        e.errors()[0].message,
        "the file holds no element: an application file starts with <application …>"
    );
}

/// The rendered source line starting with `gutter` and the column (in characters) where the
/// label's underline starts under it.
fn line_and_underline<'a>(out: &'a str, gutter: &str) -> (&'a str, usize) {
    let lines: Vec<&str> = out.lines().collect();
    let at = lines.iter().position(|l| l.starts_with(gutter)).unwrap();
    let under = lines[at + 1];
    let col = under[..under.find(['─', '┬', '▲']).unwrap()]
        .chars()
        .count();
    (lines[at], col)
}

#[test]
fn control_characters_are_shown_as_symbols_and_labels_stay_under_their_text() {
    // Binary garbage after a start tag: a terminal escape and other C0 characters.
    let text = "<application>\u{1}\u{1b}[31mred\u{7}\u{0}</application>\n";
    let e = parse_str(text, &Origin::named("bin.xml")).unwrap_err();
    let d = &e.errors()[0];
    assert_eq!(&text[d.span.clone()], "\u{1}", "{}", d.message);
    let out = e.render(false);
    assert!(out.chars().all(|c| c == '\n' || !c.is_control()), "{out:?}");
    let (line, col) = line_and_underline(&out, " 1 │ ");
    assert!(
        line.contains("<application>␁␛[31mred␇␀</application>"),
        "{out}"
    );
    // The underline starts under the `␁`.
    assert_eq!(
        col,
        line[..line.find('␁').unwrap()].chars().count(),
        "{out}"
    );
    let coloured = e.render(true);
    assert!(
        !coloured.contains('\u{1}') && !coloured.contains('\u{7}'),
        "{coloured:?}"
    );

    // A C1 character (allowed in XML 1.0) in a value: escaped in the message and the excerpt,
    // and the label after it on the line still sits under its own text.
    let text = "<application xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">\n  <sensor id=\"v\u{9b}\" period=\"x\u{9b}1\" />\n</application>\n";
    let e = parse_str(text, &Origin::named("c1.xml")).unwrap_err();
    let d = &e.errors()[0];
    assert_eq!(d.message, "invalid `period`: `x\u{9b}1`");
    let out = e.render(false);
    assert!(
        out.contains("error: invalid `period`: `x\\u{9b}1`"),
        "{out}"
    );
    assert!(!out.contains('\u{9b}'), "{out:?}");
    let (line, col) = line_and_underline(&out, " 2 │ ");
    assert!(
        line.contains("id=\"v\\u{9b}\" period=\"x\\u{9b}1\""),
        "{out}"
    );
    assert_eq!(
        col,
        line[..line.find("x\\u{9b}1").unwrap()].chars().count(),
        "{out}"
    );
}
