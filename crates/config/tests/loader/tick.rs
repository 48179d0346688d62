//! `<strategy tick="…">`: when a behaviour runs.

use easyrobots_core::model::TickMode;

use crate::{app, err, ok};

fn strategy(attrs: &str) -> String {
    app(&format!(
        "  <sensor xsi:type=\"GlobalPositionSensor\" id=\"cam\" />\n  <entity xsi:type=\"AbstractRobot\" id=\"r\" positionId=\"cam\" />\n  <strategy xsi:type=\"Strategy\" id=\"s\" {attrs}><controlledRobot>r</controlledRobot></strategy>\n"
    ))
}

fn tick(attrs: &str) -> TickMode {
    let a = ok(&strategy(attrs)).app;
    a.behaviours[a.behaviours.find("s").unwrap()].tick
}

#[test]
fn a_behaviour_ticks_on_its_period_unless_told_on_data_in_any_case() {
    assert_eq!(tick(""), TickMode::Period);
    assert_eq!(tick("tick=\"period\""), TickMode::Period);
    assert_eq!(tick("tick=\"onData\""), TickMode::OnData);
    assert_eq!(tick("tick=\" ONDATA \""), TickMode::OnData);
}

#[test]
fn an_unknown_tick_mode_is_an_error_at_its_value_with_a_suggestion() {
    let text = strategy("tick=\"onDta\"");
    let e = err(&text);
    let d = &e.errors()[0];
    assert_eq!(d.message, "unknown tick mode `onDta`");
    assert_eq!(&text[d.span.clone()], "onDta");
    assert!(
        d.help.as_deref().unwrap_or("").contains("`onData`"),
        "{:?}",
        d.help
    );
}
