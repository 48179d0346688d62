//! `cargo run -p easyrobots-example-orbit [FILE]`: simulates `orbit.xml` (or FILE) for 20 s with
//! the `orbit` Rust behaviour registered, and says where the robot ended.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

fn main() -> ExitCode {
    let file = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("orbit.xml"));
    let app = match easyrobots::config::load(&file) {
        Ok(loaded) => loaded.app,
        Err(e) => {
            eprint!("{}", e.render(false));
            return ExitCode::from(1);
        }
    };
    let session = match easyrobots_example_orbit::simulate(app, Duration::from_secs(20)) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    let app = session.runtime().app();
    let (robot, ball) = (
        app.entities.find("robot").expect("the example's robot"),
        app.entities.find("ball").expect("the example's ball"),
    );
    let (r, b) = (session.world().pose(robot), session.world().pose(ball));
    println!(
        "after 20 s the robot is {:.3} m from the ball, at ({:.3}, {:.3})",
        (r.x - b.x).hypot(r.y - b.y),
        r.x,
        r.y
    );
    ExitCode::SUCCESS
}
