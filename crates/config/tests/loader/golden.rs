//! Golden tests of rendered diagnostics: each `tests/golden/NAME.xml` is a broken application
//! and `NAME.txt` is exactly what a user sees (no colour). Regenerate with
//! `UPDATE_GOLDEN=1 cargo test -p easyrobots-config --test loader golden`, then read every
//! changed `.txt` before committing it.

use std::fs;

use easyrobots_config::{parse_str, Origin};

use crate::data;

#[test]
fn rendered_diagnostics_match_the_golden_files() {
    let dir = data("golden");
    let update = std::env::var_os("UPDATE_GOLDEN").is_some();
    let mut names: Vec<String> = fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| {
            let name = e.unwrap().file_name().into_string().unwrap();
            name.strip_suffix(".xml").map(str::to_owned)
        })
        .collect();
    names.sort();
    assert!(names.len() >= 16, "golden inputs missing: {names:?}");
    let mut failures = Vec::new();
    for name in &names {
        let text = fs::read_to_string(dir.join(format!("{name}.xml"))).unwrap();
        let origin = Origin::named(format!("{name}.xml"));
        let rendered = match parse_str(&text, &origin) {
            Ok(_) => "unexpectedly loaded\n".to_owned(),
            Err(e) => e.render(false),
        };
        let expected_path = dir.join(format!("{name}.txt"));
        if update {
            fs::write(&expected_path, &rendered).unwrap();
            continue;
        }
        let expected = fs::read_to_string(&expected_path).unwrap_or_default();
        if rendered != expected {
            failures.push(format!(
                "--- {name}.txt expected\n{expected}\n--- got\n{rendered}"
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
