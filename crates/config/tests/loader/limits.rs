//! Issue 17: a file with thousands of mistakes reports the first [`MAX_REPORTED`] errors and
//! warnings in file order, and counts the rest.

use super::*;
use easyrobots_config::MAX_REPORTED;

/// `n` entities, each with an unknown `positionId` (found when references are linked, after
/// the whole file is read) and then an unknown attribute (found while reading the entity); and
/// `w` sensors with a period of 0.5 (a warning: bare numbers are milliseconds).
fn mistakes(n: usize, w: usize) -> String {
    let mut body = String::new();
    for i in 0..n {
        body.push_str(&format!(
            "  <entity xsi:type=\"Entity\" id=\"e{i}\" positionId=\"nowhere\" colour=\"red\" />\n"
        ));
    }
    for i in 0..w {
        body.push_str(&format!(
            "  <sensor xsi:type=\"GlobalPositionSensor\" id=\"s{i}\" period=\"0.5\" />\n"
        ));
    }
    app(&body)
}

#[test]
fn issue_17_the_first_100_errors_in_file_order_are_kept_and_the_rest_counted() {
    let e = err(&mistakes(1_000, 150));
    assert_eq!(e.errors().len(), MAX_REPORTED);
    assert_eq!(e.more_errors(), 2_000 - MAX_REPORTED);
    assert_eq!(e.warnings().len(), MAX_REPORTED);
    assert_eq!(e.more_warnings(), 50);
    assert_eq!(
        e.to_string(),
        "test.xml: 2000 errors loading the application"
    );
    // Entity k is on line k + 2; its two errors come in the order they stand on the line,
    // though the reference was found last.
    for (k, pair) in e.errors().chunks(2).enumerate() {
        assert_eq!((pair[0].line, pair[1].line), (k + 2, k + 2));
        assert!(pair[0].message.contains("nowhere"), "{}", pair[0].message);
        assert!(pair[1].message.contains("colour"), "{}", pair[1].message);
        assert!(pair[0].column < pair[1].column);
    }
    // The warnings are the first 100 sensors', on lines 1,002 to 1,101.
    assert_eq!(e.warnings()[0].line, 1_002);
    assert_eq!(e.warnings()[99].line, 1_101);
    let text = e.render(false);
    assert!(
        text.ends_with(
            "… and 1900 more errors and 50 more warnings not shown: only the first 100 of each \
             kind are, in file order; fix those and check again\n2000 errors, 150 warnings\n"
        ),
        "{}",
        &text[text.len().saturating_sub(400)..]
    );
}

#[test]
fn issue_17_warnings_of_a_file_that_loads_are_capped_too() {
    let mut body = String::from(
        "  <sensor xsi:type=\"GlobalPositionSensor\" id=\"vision\" period=\"16ms\" />\n",
    );
    for i in 0..120 {
        body.push_str(&format!(
            "  <sensor xsi:type=\"GlobalPositionSensor\" id=\"s{i}\" period=\"0.5\" />\n"
        ));
    }
    body.push_str("  <entity xsi:type=\"Entity\" id=\"ball\" positionId=\"vision\" />\n");
    let l = ok(&app(&body));
    assert_eq!(l.warnings.len(), MAX_REPORTED);
    assert_eq!(l.more_warnings, 20);
    assert!(l.render_warnings(false).ends_with(
        "… and 20 more warnings not shown: only the first 100 of each kind are, in file order; \
         fix those and check again\n"
    ));
}
