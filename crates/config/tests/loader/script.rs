//! `ScriptStrategy`: `filePath` resolved like `JavaStrategy`'s, and its `budget` and `memory`.

use easyrobots_config::{parse_str, Origin};
use easyrobots_core::model::BehaviourKind;

use crate::{app, err, ok};

fn script(attrs: &str) -> String {
    app(&format!(
        "  <sensor xsi:type=\"GlobalPositionSensor\" id=\"vision\" />\n  <entity xsi:type=\"AbstractRobot\" id=\"r\" positionId=\"vision\" />\n  <strategy xsi:type=\"ScriptStrategy\" id=\"s\" {attrs}><controlledRobot>r</controlledRobot></strategy>\n"
    ))
}

fn kind(text: &str) -> BehaviourKind {
    let l = ok(text);
    let b = l.app.behaviours.get(l.app.behaviours.find("s").unwrap());
    b.kind.clone()
}

#[test]
fn script_strategy_reads_its_file_budget_and_memory() {
    assert_eq!(
        kind(&script("filePath=\"chase.lua\"")),
        BehaviourKind::Script {
            file: "chase.lua".into(),
            budget: None,
            memory_bytes: None,
        }
    );
    assert_eq!(
        kind(&script(
            "filePath=\"chase.lua\" budget=\"5000\" memory=\"2\""
        )),
        BehaviourKind::Script {
            file: "chase.lua".into(),
            budget: Some(5000),
            memory_bytes: Some(2 * 1024 * 1024),
        }
    );
}

#[test]
fn script_strategy_file_is_resolved_against_the_application_directory() {
    let dir = std::env::temp_dir().join(format!("easyrobots-script-cfg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("chase.lua"), "function speeds() return {} end\n").unwrap();
    let origin = Origin {
        name: "app.xml".into(),
        base_dir: Some(dir.clone()),
    };
    let l = parse_str(&script("filePath=\"chase.lua\""), &origin).unwrap();
    let b = l.app.behaviours.get(l.app.behaviours.find("s").unwrap());
    let BehaviourKind::Script { file, .. } = &b.kind else {
        panic!("not a script: {:?}", b.kind)
    };
    assert_eq!(file, &dir.join("chase.lua"));
    let e = parse_str(&script("filePath=\"missing.lua\""), &origin).unwrap_err();
    std::fs::remove_dir_all(&dir).ok();
    let d = &e.errors()[0];
    assert_eq!(d.label, "file not found");
    assert_eq!(d.line, 4);
    assert!(d.message.contains("missing.lua"), "{}", d.message);
}

#[test]
fn script_strategy_refuses_bad_limits_and_a_missing_file_path() {
    let e = err(&script("filePath=\"a.lua\" budget=\"0\" memory=\"lots\""));
    let got: Vec<(&str, &str, Option<&str>)> = e
        .errors()
        .iter()
        .map(|d| (d.message.as_str(), d.label.as_str(), d.help.as_deref()))
        .collect();
    assert_eq!(
        got,
        vec![
            (
                "invalid `budget`: `0`",
                "must be at least 1",
                Some("`budget` is a whole number of Lua instructions per tick, such as `1000000`")
            ),
            (
                "invalid `memory`: `lots`",
                "not a whole number",
                Some("`memory` is a whole number of megabytes, such as `16`")
            ),
        ]
    );
    let e = err(&script("filePath=\"a.lua\" memory=\"5000\""));
    assert_eq!(e.errors()[0].label, "must be at most 4096");
    let e = err(&script(""));
    assert_eq!(
        e.errors()[0].message,
        "<strategy> is missing the required attribute `filePath`"
    );
}

#[test]
fn a_misspelt_script_attribute_is_reported() {
    let e = err(&script("filePath=\"a.lua\" budgett=\"10\""));
    assert_eq!(
        e.errors()[0].help.as_deref(),
        Some("did you mean `budget`?")
    );
}

/// An application in the current directory (`./app.xml`) naming `./chase.lua`: the path every
/// message shows is `./chase.lua`-like, with no `././`.
#[test]
fn script_strategy_file_path_has_no_doubled_dot_segments() {
    let dir = std::env::temp_dir().join(format!("easyrobots-script-dots-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("chase.lua"), "function speeds() return {} end\n").unwrap();
    let origin = Origin {
        name: "app.xml".into(),
        base_dir: Some(dir.join(".")),
    };
    let l = parse_str(&script("filePath=\"./chase.lua\""), &origin).unwrap();
    let b = l.app.behaviours.get(l.app.behaviours.find("s").unwrap());
    let BehaviourKind::Script { file, .. } = &b.kind else {
        panic!("not a script: {:?}", b.kind)
    };
    assert_eq!(file.to_str(), dir.join("chase.lua").to_str());
    let e = parse_str(&script("filePath=\"./missing.lua\""), &origin).unwrap_err();
    std::fs::remove_dir_all(&dir).ok();
    let shown = dir.join("missing.lua");
    assert_eq!(
        e.errors()[0].message,
        format!(
            "the strategy's source file `{}` does not exist",
            shown.display()
        )
    );
}

/// A `filePath` that names a directory says so, rather than "does not exist".
#[test]
fn script_strategy_file_path_naming_a_directory_says_so() {
    let dir = std::env::temp_dir().join(format!("easyrobots-script-dir-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("chase.lua")).unwrap();
    let origin = Origin {
        name: "app.xml".into(),
        base_dir: Some(dir.clone()),
    };
    let e = parse_str(&script("filePath=\"chase.lua\""), &origin).unwrap_err();
    std::fs::remove_dir_all(&dir).ok();
    let d = &e.errors()[0];
    assert_eq!(
        d.message,
        format!(
            "the strategy's source file `{}` is a directory",
            dir.join("chase.lua").display()
        )
    );
    assert_eq!(d.label, "a directory, not a file");
}
