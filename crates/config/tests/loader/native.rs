//! `RustStrategy`: a behaviour named by the name a program registered it under.

use easyrobots_core::model::BehaviourKind;

use crate::{app, err, ok};

fn strategy(attrs: &str) -> String {
    app(&format!(
        "  <sensor xsi:type=\"GlobalPositionSensor\" id=\"cam\" />\n  <entity xsi:type=\"AbstractRobot\" id=\"r\" positionId=\"cam\" />\n  <strategy xsi:type=\"RustStrategy\" id=\"s\" {attrs}><controlledRobot>r</controlledRobot></strategy>\n"
    ))
}

#[test]
fn a_rust_strategy_keeps_its_name_for_the_registry() {
    let a = ok(&strategy("name=\" my_crate::orbit-2 \"")).app;
    let b = &a.behaviours[a.behaviours.find("s").unwrap()];
    assert_eq!(
        b.kind,
        BehaviourKind::Native {
            name: "my_crate::orbit-2".into()
        }
    );
    assert_eq!(b.kind.key(), "RustStrategy:my_crate::orbit-2");
}

#[test]
fn a_rust_strategy_without_a_name_or_with_a_bad_one_is_an_error() {
    let e = err(&strategy(""));
    assert!(
        e.errors()[0].message.contains("`name`"),
        "{:?}",
        e.errors()[0].message
    );
    let text = strategy("name=\"two words\"");
    let e = err(&text);
    let d = &e.errors()[0];
    assert_eq!(d.message, "invalid `name`: `two words`");
    assert_eq!(&text[d.span.clone()], "two words");
}
