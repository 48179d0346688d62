//! Helpers shared by the end-to-end tests: loading XML written in a test, finding entities,
//! running the `easyrobots` binary, temporary files.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use easyrobots_config::{parse_str, Origin};
use easyrobots_core::model::{Application, EntityHandle, SensorHandle};
use easyrobots_core::{Pose, Twist};
use easyrobots_sim::Session;

/// Loads an application from XML text; a load error fails the test with the rendered
/// diagnostics.
pub fn app(xml: &str) -> Application {
    match parse_str(xml, &Origin::named("test.xml")) {
        Ok(loaded) => loaded.app,
        Err(e) => panic!("the test's application does not load:\n{}", e.render(false)),
    }
}

/// A simulated session for XML text, with the file's seed.
pub fn session(xml: &str) -> Session {
    Session::new(app(xml), None)
}

/// The handle of an entity by id.
pub fn entity(s: &Session, id: &str) -> EntityHandle {
    s.runtime()
        .app()
        .entities
        .find(id)
        .unwrap_or_else(|| panic!("no entity {id:?}"))
}

/// The handle of a sensor by id.
pub fn sensor(s: &Session, id: &str) -> SensorHandle {
    s.runtime()
        .app()
        .sensors
        .find(id)
        .unwrap_or_else(|| panic!("no sensor {id:?}"))
}

/// Distance between the positions of two poses.
pub fn dist(a: Pose, b: Pose) -> f64 {
    (a.x - b.x).hypot(a.y - b.y)
}

/// Distance from a pose to a point.
pub fn dist_to(a: Pose, (x, y): (f64, f64)) -> f64 {
    (a.x - x).hypot(a.y - y)
}

/// Linear speed of a twist.
pub fn speed(t: Twist) -> f64 {
    t.vx.hypot(t.vy)
}

/// Seconds as a duration.
pub fn secs(s: f64) -> Duration {
    Duration::from_secs_f64(s)
}

/// The repository root (where `examples/` is).
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// An example file by name.
pub fn example(name: &str) -> PathBuf {
    root().join("examples").join(name)
}

/// A fresh path in the temporary directory, unique to this process and call.
pub fn temp_path(name: &str) -> PathBuf {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    std::env::temp_dir().join(format!("easyrobots-e2e-{}-{n}-{name}", std::process::id()))
}

/// A temporary file that is removed when dropped.
pub struct TempFile(pub PathBuf);

impl TempFile {
    /// A unique path with this name; nothing is written yet.
    pub fn new(name: &str) -> TempFile {
        TempFile(temp_path(name))
    }

    /// A unique file with this name and contents.
    pub fn with(name: &str, contents: &str) -> TempFile {
        let f = TempFile::new(name);
        std::fs::write(&f.0, contents).expect("write a temporary file");
        f
    }

    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// Runs the `easyrobots` binary with arguments, from the repository root, without colour.
pub fn easyrobots<I, S>(args: I) -> Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<std::ffi::OsStr>,
{
    Command::new(env!("CARGO_BIN_EXE_easyrobots"))
        .args(args)
        .current_dir(root())
        .env("NO_COLOR", "1")
        .output()
        .expect("run the easyrobots binary")
}

/// The exit status, stdout and stderr of a run, for assertion messages.
pub fn describe(out: &Output) -> String {
    format!(
        "status {:?}\n--- stdout\n{}\n--- stderr\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}
