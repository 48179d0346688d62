//! Integration tests of the application file loader, one binary organised by feature.

mod files;
mod golden;
mod grsim;
mod kalman;
mod limits;
mod native;
mod proptests;
mod render;
mod rules;
mod script;
mod seed;
mod simulation;
mod tick;
mod vision;

use std::path::{Path, PathBuf};

use easyrobots_config::{parse_str, LoadError, Loaded, Origin};

/// The crate's test data directory.
pub fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join(rel)
}

/// Loads a text that must load, panicking with the rendered errors otherwise.
pub fn ok(text: &str) -> Loaded {
    match parse_str(text, &Origin::named("test.xml")) {
        Ok(l) => l,
        Err(e) => panic!("expected to load:\n{}", e.render(false)),
    }
}

/// Loads a text that must fail.
pub fn err(text: &str) -> LoadError {
    match parse_str(text, &Origin::named("test.xml")) {
        Ok(_) => panic!("expected errors for:\n{text}"),
        Err(e) => e,
    }
}

/// Wraps elements in an application root with the xsi namespace.
pub fn app(body: &str) -> String {
    format!(
        "<application xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">\n{body}</application>\n"
    )
}
