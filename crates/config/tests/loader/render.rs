//! Rendering diagnostics: any line length, true line and column, with and without colour.

use easyrobots_config::{parse_str, Origin};

/// A machine-written application on one line: a camera, `n` robots, one robot whose
/// `positionId` is misspelt, then `m` more robots.
fn one_line(n: usize, m: usize) -> String {
    let mut s = String::from("<application xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\"><sensor xsi:type=\"GlobalPositionSensor\" id=\"vision\"/>");
    for i in 0..n {
        s.push_str(&format!(
            "<entity xsi:type=\"AbstractRobot\" id=\"r{i}\" positionId=\"vision\"/>"
        ));
    }
    s.push_str("<entity xsi:type=\"AbstractRobot\" id=\"bad\" positionId=\"visoin\"/>");
    for i in 0..m {
        s.push_str(&format!(
            "<entity xsi:type=\"AbstractRobot\" id=\"q{i}\" positionId=\"vision\"/>"
        ));
    }
    s.push_str("</application>");
    s
}

#[test]
fn a_one_line_file_of_thousands_of_robots_renders_its_error_at_the_true_column() {
    let text = one_line(5000, 100);
    assert!(text.len() > 300_000, "{}", text.len());
    assert!(!text.contains('\n'));
    let e = parse_str(&text, &Origin::named("big.xml")).unwrap_err();
    assert_eq!(e.errors().len(), 1);
    // The file is ASCII, so the column is the byte offset of `visoin` plus one.
    let column = text.find("\"visoin\"").unwrap() + 2;
    assert_eq!((e.errors()[0].line, e.errors()[0].column), (1, column));
    for color in [false, true] {
        let out = e.render(color);
        assert!(out.contains(&format!("big.xml:1:{column}")), "{out}");
        assert!(out.contains("positionId=\"visoin\""), "{out}");
        assert!(out.contains("no sensor has this id"), "{out}");
        assert!(out.contains("did you mean `vision`?"), "{out}");
        // Cut around the label: no rendered line is anywhere near the source line's length.
        let longest = out.lines().map(|l| l.chars().count()).max().unwrap();
        assert!(longest < 200, "a {longest}-character line in:\n{out}");
    }
    let plain = e.render(false);
    let source_line = plain.lines().find(|l| l.starts_with(" 1 │ ")).unwrap();
    assert!(source_line.starts_with(" 1 │ …"), "{source_line}");
    assert!(source_line.ends_with('…'), "{source_line}");
}

#[test]
fn the_label_still_sits_under_the_value_on_a_cut_line() {
    let text = one_line(3000, 3000);
    let e = parse_str(&text, &Origin::named("big.xml")).unwrap_err();
    let plain = e.render(false);
    let lines: Vec<&str> = plain.lines().collect();
    let at = lines.iter().position(|l| l.starts_with(" 1 │ ")).unwrap();
    let value = lines[at].find("visoin").unwrap();
    let underline = lines[at + 1].find('─').unwrap();
    // Both lines share the gutter, so the underline starts where the value does.
    assert_eq!(
        lines[at][..value].chars().count(),
        lines[at + 1][..underline].chars().count(),
        "{plain}"
    );
}

#[test]
fn labels_far_apart_on_one_line_are_both_shown() {
    // A duplicate id: the second definition is 200 KB after the first, on the same line.
    let mut text = String::from(
        "<application xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\"><sensor id=\"dup\"/>",
    );
    for i in 0..4000 {
        text.push_str(&format!("<sensor id=\"s{i}\"/>"));
    }
    text.push_str("<sensor id=\"dup\"/></application>");
    let e = parse_str(&text, &Origin::named("dup.xml")).unwrap_err();
    let d = &e.errors()[0];
    assert_eq!(d.message, "duplicate id `dup`");
    assert_eq!(d.column, text.rfind("dup").unwrap() + 1);
    for color in [false, true] {
        let out = e.render(color);
        assert!(out.contains("first defined here"), "{out}");
        assert!(out.contains("already defined"), "{out}");
        assert!(out.contains(&format!("dup.xml:1:{}", d.column)), "{out}");
        assert!(out.lines().all(|l| l.chars().count() < 300), "{out}");
    }
}
