//! JavaStrategy against a real JDK: the seed's form driving a robot to the ball, the compile
//! cache, and every failure path a user can meet (no JDK, a compile error, a class that cannot
//! start, getSpeeds that throws, exits, hangs or writes garbage), and that no JVM outlives its
//! logic or its parent process.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Duration;

use easyrobots_core::behaviour::{BehaviourLogic, Commands, Observation, Snapshot, Tick};
use easyrobots_core::geometry::{Pose, Twist};
use easyrobots_core::model::{Application, Behaviour, BehaviourKind, EntityHandle};
use easyrobots_user::java::{self, compile_with, start, start_within, JavaError, Jdk};

/// A fresh, empty directory for one test, removed when the test ends.
struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn scratch(name: &str) -> Scratch {
    static N: AtomicU32 = AtomicU32::new(0);
    let dir = std::env::temp_dir().join(format!(
        "easyrobots-java-test-{}-{}-{name}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    Scratch(dir)
}

/// An application like the seed's java-strategy.xml, with `robots` robots `r1`… and a ball,
/// whose JavaStrategy `s` runs `class` (written to `<class>.java`) in `dir`.
fn application(dir: &Path, class: &str, java: &str, robots: usize) -> Application {
    std::fs::write(dir.join(format!("{class}.java")), java).unwrap();
    let controlled: String = (1..=robots)
        .map(|i| format!("<controlledRobot>r{i}</controlledRobot>"))
        .collect();
    let entities: String = (1..=robots)
        .map(|i| format!(r#"<entity xsi:type="AbstractRobot" id="r{i}" positionId="vision" />"#))
        .collect();
    let xml = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<application name="java-test" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <strategy xsi:type="JavaStrategy" id="s" filePath="./{class}.java">
    {controlled}
    <referencedEntity>idBall</referencedEntity>
  </strategy>
  <entity xsi:type="Entity" id="idBall" positionId="vision" />
  {entities}
  <sensor xsi:type="GlobalPositionSensor" confidence="0.7" id="vision" period="0.03" />
</application>
"#
    );
    let path = dir.join("app.xml");
    std::fs::write(&path, xml).unwrap();
    easyrobots_config::load(&path)
        .unwrap_or_else(|e| panic!("{}", e.render(false)))
        .app
}

fn behaviour(app: &Application) -> &Behaviour {
    &app.behaviours[app.behaviours.find("s").unwrap()]
}

fn handle(app: &Application, id: &str) -> EntityHandle {
    app.entities.find(id).unwrap()
}

fn at(x: f64, y: f64) -> Observation {
    Observation {
        pose: Pose::new(x, y, 0.0),
        twist: Twist::ZERO,
        measured_at: Duration::ZERO,
    }
}

/// A snapshot with the given entities' positions.
fn world(app: &Application, entries: &[(&str, f64, f64)]) -> Snapshot {
    let mut s = Snapshot::new(Duration::ZERO, app.entities.len());
    for &(id, x, y) in entries {
        s.set(handle(app, id), Some(at(x, y)));
    }
    s
}

fn tick(
    logic: &mut dyn BehaviourLogic,
    app: &Application,
    world: &Snapshot,
) -> Result<Commands, String> {
    let b = behaviour(app);
    let mut out = Commands::new();
    logic
        .tick(
            &Tick {
                world,
                period: b.period,
                controlled: &b.controlled,
            },
            &mut out,
        )
        .map_err(|e| e.to_string())?;
    Ok(out)
}

/// Compiles into a cache of the test's own and starts the behaviour.
fn started(dir: &Path, app: &Application) -> java::JavaStrategy {
    let BehaviourKind::Java { file } = &behaviour(app).kind else {
        panic!("not a JavaStrategy")
    };
    let compiled = compile_with(&Jdk::find().unwrap(), file, &dir.join("cache"))
        .unwrap_or_else(|e| panic!("{e}"));
    start(&compiled, behaviour(app), app).unwrap_or_else(|e| panic!("{e}"))
}

/// True while a process with this pid exists and is not a zombie.
fn alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        // The state is the field after the parenthesised command name.
        Ok(stat) => stat
            .rsplit_once(')')
            .is_some_and(|(_, rest)| !rest.trim_start().starts_with(['Z', 'X'])),
        Err(_) => false,
    }
}

/// The seed's Clase.java idea in our words: straight at the ball at 0.5 m/s, zero within 0.1 m.
const CHASE: &str = r#"import java.util.HashMap;
import java.util.Map;

public class Chase extends com.easyRobots.engine.strategy.AbstractStrategy {
  @Override
  public Map<String, double[]> getSpeeds(Map<String, double[]> positions, Map<String, double[]> speeds) {
    Map<String, double[]> out = new HashMap<>();
    double[] ball = positions.get("idBall");
    for (String robot : getControlledRobots()) {
      double[] p = positions.get(robot);
      double dx = ball[0] - p[0], dy = ball[1] - p[1];
      double d = Math.hypot(dx, dy);
      out.put(robot, d < 0.1 ? new double[] {0, 0, 0} : new double[] {0.5 * dx / d, 0.5 * dy / d, 0});
    }
    return out;
  }
}
"#;

#[test]
fn the_seed_form_drives_a_robot_to_the_ball() {
    let dir = scratch("seed");
    let app = application(&dir, "Chase", CHASE, 1);
    // `build` as the runtime calls it: the user's cache, compiled if needed.
    let mut logic = java::build(behaviour(&app), &app).unwrap_or_else(|e| panic!("{e}"));
    let r1 = handle(&app, "r1");

    // 3-4-5: 0.5 m/s along (3, 4)/5.
    let out = tick(
        &mut *logic,
        &app,
        &world(&app, &[("r1", 0.0, 0.0), ("idBall", 3.0, 4.0)]),
    );
    assert_eq!(out, Ok(vec![(r1, Twist::new(0.3, 0.4, 0.0))]));
    // 0.05 m away: stopped.
    let out = tick(
        &mut *logic,
        &app,
        &world(&app, &[("r1", 1.0, 1.0), ("idBall", 1.05, 1.0)]),
    );
    assert_eq!(out, Ok(vec![(r1, Twist::ZERO)]));

    // Driven by its own commands, 0.1 s a tick, from 2.02 m away: 0.05 m a step, so it is
    // 0.07 m away after 39 steps, and stays there.
    let (mut x, mut y) = (-1.212, 1.616);
    let ball = (0.0, 0.0);
    let mut stopped_at = None;
    for step in 0..60 {
        let out = tick(
            &mut *logic,
            &app,
            &world(&app, &[("r1", x, y), ("idBall", ball.0, ball.1)]),
        )
        .unwrap();
        let [(h, v)] = out[..] else { panic!("{out:?}") };
        assert_eq!(h, r1);
        let d = f64::hypot(x - ball.0, y - ball.1);
        if d < 0.1 {
            assert_eq!(v, Twist::ZERO, "step {step}");
            stopped_at.get_or_insert(step);
        } else {
            assert!((v.vx.hypot(v.vy) - 0.5).abs() < 1e-12, "step {step}: {v:?}");
            // Towards the ball.
            assert!((v.vx * (ball.0 - x) + v.vy * (ball.1 - y)) / d > 0.5 - 1e-12);
        }
        x += v.vx * 0.1;
        y += v.vy * 0.1;
    }
    assert_eq!(stopped_at, Some(39));
    assert!(f64::hypot(x, y) < 0.1);
}

#[test]
fn robots_hold_still_until_every_entity_is_seen() {
    let dir = scratch("waiting");
    let app = application(&dir, "Chase", CHASE, 2);
    let mut logic = started(&dir, &app);
    let (r1, r2) = (handle(&app, "r1"), handle(&app, "r2"));
    let out = tick(&mut logic, &app, &world(&app, &[("r1", 0.0, 0.0)]));
    assert_eq!(out, Ok(vec![(r1, Twist::ZERO), (r2, Twist::ZERO)]));
    assert_eq!(
        logic.status().as_deref(),
        Some("waiting for a pose of `r2`, `idBall`")
    );
    let out = tick(
        &mut logic,
        &app,
        &world(
            &app,
            &[("r1", 0.0, 0.0), ("r2", 4.0, 3.0), ("idBall", 0.0, 3.0)],
        ),
    );
    assert_eq!(
        out,
        Ok(vec![
            (r1, Twist::new(0.0, 0.5, 0.0)),
            (r2, Twist::new(-0.5, 0.0, 0.0))
        ])
    );
    assert_eq!(logic.status(), None);
}

#[test]
fn ids_and_numbers_reach_java_exactly() {
    // The user's code sees the ids of the file, the lists of the seed, and the same doubles.
    let dir = scratch("echo");
    let java = r#"import java.util.*;
public class Echo extends com.easyRobots.engine.strategy.AbstractStrategy {
  private final int robots = getControlledRobots().size();
  public Map<String, double[]> getSpeeds(Map<String, double[]> positions, Map<String, double[]> speeds) {
    if (!getReferencedEntities().equals(Arrays.asList("idBall")) || robots != 1) {
      throw new IllegalStateException("ids: " + getControlledRobots() + " " + getReferencedEntities());
    }
    double[] p = positions.get("r1"), s = speeds.get("idBall");
    Map<String, double[]> out = new HashMap<>();
    out.put("r1", new double[] {p[0], p[1] * 3, s[2]});
    return out;
  }
}
"#;
    let app = application(&dir, "Echo", java, 1);
    let mut logic = started(&dir, &app);
    let mut w = world(&app, &[("r1", 0.1, 1e-300)]);
    let spin = Observation {
        twist: Twist::new(0.0, 0.0, -123.456e7),
        ..at(0.0, 0.0)
    };
    w.set(handle(&app, "idBall"), Some(spin));
    let out = tick(&mut logic, &app, &w).unwrap();
    assert_eq!(
        out,
        vec![(
            handle(&app, "r1"),
            Twist::new(0.1, 1e-300 * 3.0, -123.456e7)
        )]
    );
}

#[test]
fn the_compile_cache_is_reused_until_the_file_changes() {
    let dir = scratch("cache");
    let file = dir.join("Chase.java");
    std::fs::write(&file, CHASE).unwrap();
    let jdk = Jdk::find().unwrap();
    let cache = dir.join("cache");
    let first = compile_with(&jdk, &file, &cache).unwrap();
    assert!(first.compiled_now);
    assert_eq!(first.class, "Chase");
    assert!(first.classes.join("Chase.class").is_file());
    assert!(first
        .classes
        .join("com/easyRobots/engine/strategy/AbstractStrategy.class")
        .is_file());
    let again = compile_with(&jdk, &file, &cache).unwrap();
    assert!(!again.compiled_now);
    assert_eq!(again.classes, first.classes);

    std::fs::write(&file, CHASE.replace("0.5 *", "0.25 *")).unwrap();
    let changed = compile_with(&jdk, &file, &cache).unwrap();
    assert!(changed.compiled_now);
    assert_ne!(changed.classes, first.classes);
    // Nothing half-made is left beside the two results.
    let entries = std::fs::read_dir(&cache).unwrap().count();
    assert_eq!(entries, 2);
}

#[test]
fn a_class_in_a_package_is_found() {
    let dir = scratch("package");
    let java = format!(
        "// mine\npackage my.team;\n{}",
        CHASE.replace("public class Chase", "public class Packaged")
    );
    let app = application(&dir, "Packaged", &java, 1);
    let mut logic = started(&dir, &app);
    assert_eq!(logic.class(), "my.team.Packaged");
    let out = tick(
        &mut logic,
        &app,
        &world(&app, &[("r1", 0.0, 0.0), ("idBall", 0.0, -3.0)]),
    );
    assert_eq!(
        out,
        Ok(vec![(handle(&app, "r1"), Twist::new(0.0, -0.5, 0.0))])
    );
}

#[test]
fn a_compile_error_gives_javacs_message_with_file_and_line() {
    let dir = scratch("compile-error");
    let file = dir.join("Broken.java");
    let java = "public class Broken extends com.easyRobots.engine.strategy.AbstractStrategy {\n\
                \x20 public java.util.Map<String, double[]> getSpeeds(java.util.Map<String, double[]> p, java.util.Map<String, double[]> s) {\n\
                \x20   int x = 1\n\
                \x20   return null;\n\
                \x20 }\n}\n";
    std::fs::write(&file, java).unwrap();
    let e = compile_with(&Jdk::find().unwrap(), &file, &dir.join("cache")).unwrap_err();
    let JavaError::Compile { errors, .. } = &e else {
        panic!("{e}")
    };
    assert_eq!(errors.len(), 1, "{e}");
    assert_eq!(errors[0].file, file);
    assert_eq!(errors[0].line, 3);
    assert_eq!(errors[0].message, "';' expected");
    let shown = e.to_string();
    assert!(
        shown.starts_with(&format!(
            "javac cannot compile the JavaStrategy's file {}:",
            file.display()
        )),
        "{shown}"
    );
    assert!(
        shown.contains(&format!("{}:3: error: ';' expected", file.display())),
        "{shown}"
    );
    assert!(shown.contains("int x = 1"), "javac shows the line: {shown}");
    // Nothing is cached for a file that did not compile.
    assert_eq!(std::fs::read_dir(dir.join("cache")).unwrap().count(), 0);
}

#[test]
fn a_class_that_does_not_implement_the_seed_contract_is_refused() {
    let dir = scratch("not-a-strategy");
    let file = dir.join("Plain.java");
    std::fs::write(&file, "public class Plain {}\n").unwrap();
    let e = compile_with(&Jdk::find().unwrap(), &file, &dir.join("cache"));
    // It compiles; it cannot start.
    let compiled = e.unwrap();
    let app = application(&dir, "Plain", "public class Plain {}\n", 1);
    let err = start(&compiled, behaviour(&app), &app).err().unwrap();
    assert_eq!(
        err.to_string(),
        "behaviour \"s\": the JVM could not start class Plain: java.lang.IllegalArgumentException: \
         Plain does not extend com.easyRobots.engine.strategy.AbstractStrategy"
    );

    let bad = ["my-strategy.java", "Chase.txt"];
    for name in bad {
        let f = dir.join(name);
        std::fs::write(&f, CHASE).unwrap();
        let e = compile_with(&Jdk::find().unwrap(), &f, &dir.join("cache")).unwrap_err();
        assert!(matches!(e, JavaError::BadName { .. }), "{e}");
    }
    let e = compile_with(
        &Jdk::find().unwrap(),
        &dir.join("Missing.java"),
        &dir.join("cache"),
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("cannot read the JavaStrategy's file"),
        "{e}"
    );
}

#[test]
fn a_constructor_that_throws_or_hangs_fails_the_start() {
    let dir = scratch("constructor");
    let throws = CHASE.replace(
        "public class Chase extends com.easyRobots.engine.strategy.AbstractStrategy {",
        "public class Chase extends com.easyRobots.engine.strategy.AbstractStrategy {\n  public Chase() { throw new IllegalStateException(\"no field file\"); }",
    );
    let app = application(&dir, "Chase", &throws, 1);
    let file = dir.join("Chase.java");
    let jdk = Jdk::find().unwrap();
    let compiled = compile_with(&jdk, &file, &dir.join("cache")).unwrap();
    let e = start(&compiled, behaviour(&app), &app)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.starts_with(
            "behaviour \"s\": the JVM could not start class Chase: \
             java.lang.IllegalStateException: no field file\n\tat Chase.<init>(Chase.java:5)"
        ),
        "{e}"
    );

    let hangs = CHASE.replace(
        "public class Chase extends com.easyRobots.engine.strategy.AbstractStrategy {",
        "public class Chase extends com.easyRobots.engine.strategy.AbstractStrategy {\n  public Chase() { while (true) { Thread.onSpinWait(); } }",
    );
    std::fs::write(&file, hangs).unwrap();
    let compiled = compile_with(&jdk, &file, &dir.join("cache")).unwrap();
    let e = start_within(&compiled, behaviour(&app), &app, Duration::from_secs(2))
        .err()
        .unwrap()
        .to_string();
    assert_eq!(
        e,
        "behaviour \"s\": the JVM could not start class Chase: it did not load and construct \
         the class within 2 s: does its constructor return?"
    );
}

/// Runs `body` in place of Chase's getSpeeds and returns what the first tick said.
fn first_tick_with(name: &str, body: &str) -> (Result<Commands, String>, u32) {
    let dir = scratch(name);
    let java = format!(
        "import java.util.*;\npublic class Odd extends com.easyRobots.engine.strategy.AbstractStrategy {{\n\
         \x20 public Map<String, double[]> getSpeeds(Map<String, double[]> positions, Map<String, double[]> speeds) {{\n\
         {body}\n  }}\n}}\n"
    );
    let app = application(&dir, "Odd", &java, 1);
    let mut logic = started(&dir, &app);
    let pid = logic.pid();
    let out = tick(
        &mut logic,
        &app,
        &world(&app, &[("r1", 0.0, 0.0), ("idBall", 1.0, 0.0)]),
    );
    // A failed logic stays failed, and its JVM is gone already.
    if out.is_err() {
        assert!(!alive(pid), "{name}: the JVM is still running");
        let again = tick(
            &mut logic,
            &app,
            &world(&app, &[("r1", 0.0, 0.0), ("idBall", 1.0, 0.0)]),
        );
        assert_eq!(again, out, "{name}");
    }
    (out, pid)
}

#[test]
fn get_speeds_that_throws_fails_the_tick_with_the_exception() {
    let (out, _) = first_tick_with(
        "throws",
        "    int zero = positions.size() - 2;\n    System.out.println(\"dividing\");\n    int x = 1 / zero;\n    return null;",
    );
    let e = out.unwrap_err();
    assert!(
        e.starts_with(
            "behaviour \"s\" (Odd): getSpeeds threw java.lang.ArithmeticException: / by zero\n\
             \tat Odd.getSpeeds(Odd.java:6)"
        ),
        "{e}"
    );
}

#[test]
fn system_exit_in_get_speeds_fails_the_tick_with_the_status_and_output() {
    let (out, _) = first_tick_with(
        "exit",
        "    System.err.println(\"giving up\");\n    System.exit(3);\n    return null;",
    );
    assert_eq!(
        out,
        Err(
            "behaviour \"s\" (Odd): the JVM exited during getSpeeds (tick 1) (exit status: 3); \
             its last output:\n  giving up"
                .into()
        )
    );
}

#[test]
fn results_that_are_not_speeds_fail_the_tick() {
    let cases = [
        ("null", "    return null;", "getSpeeds returned null"),
        (
            "short",
            "    Map<String, double[]> m = new HashMap<>();\n    m.put(\"r1\", new double[] {1, 2});\n    return m;",
            "getSpeeds returned 2 numbers as the speed of r1; a speed is {vx, vy, omega}",
        ),
        (
            "nan",
            "    Map<String, double[]> m = new HashMap<>();\n    m.put(\"r1\", new double[] {0.0 / 0.0, 1, 1.0 / 0.0});\n    return m;",
            "getSpeeds returned a speed for `r1` that is not a finite number: {NaN, 1.0, Infinity}",
        ),
        (
            "stranger",
            "    Map<String, double[]> m = new HashMap<>();\n    m.put(\"R1\", new double[] {1, 0, 0});\n    return m;",
            "getSpeeds returned a speed for `R1`, which this behaviour does not control (it controls `r1`); did you mean `r1`?",
        ),
        (
            "ball",
            "    Map<String, double[]> m = new HashMap<>();\n    m.put(\"idBall\", new double[] {1, 0, 0});\n    return m;",
            "getSpeeds returned a speed for `idBall`, which this behaviour does not control (it controls `r1`)",
        ),
    ];
    for (name, body, said) in cases {
        let (out, _) = first_tick_with(name, body);
        assert_eq!(out, Err(format!("behaviour \"s\" (Odd): {said}")), "{name}");
    }
}

#[test]
fn a_child_that_writes_garbage_fails_the_tick() {
    // Straight to the protocol's stdout, past the host's redirection of System.out.
    let (out, _) = first_tick_with(
        "garbage",
        "    java.io.PrintStream raw = new java.io.PrintStream(new java.io.FileOutputStream(java.io.FileDescriptor.out), true);\n\
         \x20   raw.println(\"hello there\");\n    return new HashMap<>();",
    );
    assert_eq!(
        out,
        Err(
            "behaviour \"s\" (Odd): the JVM wrote a line that is not the protocol's (it is not a \
             reply (`S` or `E`)): `hello there`"
                .into()
        )
    );
}

#[test]
fn a_robot_left_out_of_the_result_is_commanded_zero() {
    let (out, _) = first_tick_with("empty", "    return new HashMap<>();");
    let dir_app_r1 = out.unwrap();
    assert_eq!(dir_app_r1.len(), 1);
    assert_eq!(dir_app_r1[0].1, Twist::ZERO);
}

/// Chase with a getSpeeds that never returns.
fn hanging() -> String {
    CHASE.replace(
        "Map<String, double[]> out = new HashMap<>();",
        "Map<String, double[]> out = new HashMap<>();\n    while (positions.size() > 0) { Thread.onSpinWait(); }",
    )
}

#[test]
fn a_hung_get_speeds_is_stopped_by_the_interrupter() {
    let dir = scratch("hang");
    let app = application(&dir, "Chase", &hanging(), 1);
    let mut logic = started(&dir, &app);
    let pid = logic.pid();
    let stop = logic.interrupter().expect("a JVM can hang");
    assert!(alive(pid));
    let w = world(&app, &[("r1", 0.0, 0.0), ("idBall", 1.0, 0.0)]);
    let b = behaviour(&app).clone();
    let ticking = std::thread::spawn(move || {
        let mut out = Commands::new();
        let r = logic.tick(
            &Tick {
                world: &w,
                period: b.period,
                controlled: &b.controlled,
            },
            &mut out,
        );
        (r.map_err(|e| e.to_string()), logic)
    });
    // Whether this comes before or after the tick blocks, the tick ends in the same error.
    std::thread::sleep(Duration::from_millis(300));
    stop();
    assert!(!alive(pid), "the interrupter reaps the JVM");
    let (r, mut logic) = ticking.join().unwrap();
    assert_eq!(
        r,
        Err(
            "behaviour \"s\" (Chase): the JVM was stopped during getSpeeds (tick 1): its \
             getSpeeds did not return in time"
                .into()
        )
    );
    let again = tick(
        &mut logic,
        &app,
        &world(&app, &[("r1", 0.0, 0.0), ("idBall", 1.0, 0.0)]),
    );
    assert_eq!(again.unwrap_err(), r.unwrap_err());
}

#[test]
fn the_jvm_ends_with_its_logic_also_on_a_panic() {
    let dir = scratch("drop");
    let app = application(&dir, "Chase", CHASE, 1);
    let logic = started(&dir, &app);
    let pid = logic.pid();
    assert!(alive(pid));
    drop(logic);
    assert!(!alive(pid));

    let logic = started(&dir, &app);
    let pid = logic.pid();
    let unwound = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || {
        let _held = logic;
        panic!("a bug elsewhere");
    }));
    assert!(unwound.is_err());
    assert!(!alive(pid));
}

/// Issue 17, item 8: a constructor that starts a child process (`sleep`) left it running after
/// the behaviour ended, adopted by init. The JVM runs in a process group of its own, and the
/// whole group is ended with it: on a drop, and when the JVM has exited on its own first.
#[test]
fn a_process_the_jvm_started_ends_with_the_behaviour() {
    for exits_first in [false, true] {
        let dir = scratch("grandchild");
        let pid_file = dir.join("child.pid");
        let java = format!(
            r#"import java.util.*;
public class Spawner extends com.easyRobots.engine.strategy.AbstractStrategy {{
  public Spawner() throws Exception {{
    Process p = new ProcessBuilder("sleep", "1000").start();
    java.nio.file.Files.writeString(java.nio.file.Path.of("{}"), Long.toString(p.pid()));
  }}
  @Override
  public Map<String, double[]> getSpeeds(Map<String, double[]> positions, Map<String, double[]> speeds) {{
    {}
    return new HashMap<>();
  }}
}}
"#,
            pid_file.display(),
            if exits_first { "System.exit(3);" } else { "" }
        );
        let app = application(&dir, "Spawner", &java, 1);
        let mut logic = started(&dir, &app);
        let child: u32 = std::fs::read_to_string(&pid_file)
            .unwrap()
            .trim()
            .parse()
            .unwrap();
        assert!(alive(child), "the sleep never ran");
        if exits_first {
            // The JVM exits in its first getSpeeds; the tick fails, the group goes with it.
            let r = tick(
                &mut logic,
                &app,
                &world(&app, &[("r1", 0.0, 0.0), ("idBall", 1.0, 0.0)]),
            );
            assert!(r.unwrap_err().contains("exited"));
        }
        drop(logic);
        // SIGKILL is delivered at once, but the kernel may take a moment to tear it down.
        let deadline = std::time::Instant::now() + Duration::from_secs(10);
        while alive(child) {
            assert!(
                std::time::Instant::now() < deadline,
                "the JVM's child {child} outlived it (exits first: {exits_first})"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

/// Helper process for the tests below: does what `EASYROBOTS_JAVA_TEST_CHILD` says.
#[test]
fn child_process_helper() {
    let Ok(what) = std::env::var("EASYROBOTS_JAVA_TEST_CHILD") else {
        return;
    };
    let dir = PathBuf::from(std::env::var("EASYROBOTS_JAVA_TEST_DIR").unwrap());
    match what.as_str() {
        "no-jdk" => {
            let app = application(&dir, "Chase", CHASE, 1);
            let e = java::build(behaviour(&app), &app)
                .err()
                .expect("no JDK here");
            println!("error: {e}");
        }
        "abort" => {
            // A JVM busy in getSpeeds, which would not notice its stdin closing.
            let app = application(&dir, "Chase", &hanging(), 1);
            let mut logic = started(&dir, &app);
            println!("pid {}", logic.pid());
            let w = world(&app, &[("r1", 0.0, 0.0), ("idBall", 1.0, 0.0)]);
            let b = behaviour(&app).clone();
            std::thread::spawn(move || {
                let tick = Tick {
                    world: &w,
                    period: b.period,
                    controlled: &b.controlled,
                };
                let _ = logic.tick(&tick, &mut Commands::new());
            });
            // The tick line is in the pipe either way: the JVM reads it and loops.
            std::thread::sleep(Duration::from_millis(200));
            // As a SIGKILL, or Ctrl-C without a handler, would: no destructor runs.
            std::process::abort();
        }
        other => panic!("unknown helper {other}"),
    }
}

fn helper(what: &str, dir: &Path, path_var: Option<&str>) -> std::process::Output {
    let mut cmd = Command::new(std::env::current_exe().unwrap());
    cmd.args([
        "--exact",
        "child_process_helper",
        "--nocapture",
        "--test-threads=1",
    ])
    .env("EASYROBOTS_JAVA_TEST_CHILD", what)
    .env("EASYROBOTS_JAVA_TEST_DIR", dir);
    if let Some(p) = path_var {
        cmd.env("PATH", p).env_remove("JAVA_HOME");
    }
    cmd.output().unwrap()
}

#[test]
fn without_a_jdk_the_error_names_what_to_install() {
    let dir = scratch("no-jdk");
    let empty = dir.join("empty-bin");
    std::fs::create_dir_all(&empty).unwrap();
    let out = helper("no-jdk", &dir, Some(empty.to_str().unwrap()));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    assert!(
        stdout.contains(
            "error: a JavaStrategy needs a JDK, and `javac` was found neither in $JAVA_HOME/bin \
             nor on PATH; install a JDK (on Debian or Ubuntu: `sudo apt-get install \
             default-jdk-headless`) or set JAVA_HOME to one"
        ),
        "{stdout}"
    );
}

#[test]
fn the_jvm_dies_with_its_parent_process() {
    let dir = scratch("orphan");
    let out = helper("abort", &dir, None);
    assert!(!out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    let pid: u32 = stdout
        .lines()
        .find_map(|l| l.split("pid ").nth(1))
        .unwrap_or_else(|| panic!("no pid in {stdout}"))
        .parse()
        .unwrap();
    // The kernel sends SIGKILL as the parent goes; the orphan's reaping by init is
    // asynchronous, hence a bounded wait for it, not a timing assertion.
    let gone = (0..1000).any(|_| {
        std::thread::sleep(Duration::from_millis(10));
        !alive(pid)
    });
    assert!(gone, "JVM {pid} outlived its parent");
}

#[test]
fn the_example_drives_at_the_ball_and_turns_to_face_it() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/java/striker.xml");
    let app = easyrobots_config::load(&path)
        .unwrap_or_else(|e| panic!("{}", e.render(false)))
        .app;
    let spec = &app.behaviours[app.behaviours.find("strike").unwrap()];
    let mut logic = java::build(spec, &app).unwrap_or_else(|e| panic!("{e}"));
    let (striker, ball) = (handle(&app, "striker"), handle(&app, "ball"));
    let mut w = Snapshot::new(Duration::ZERO, app.entities.len());
    let mut twist_at = |pose: Pose, b: (f64, f64)| {
        w.set(
            striker,
            Some(Observation {
                pose,
                ..at(0.0, 0.0)
            }),
        );
        w.set(ball, Some(at(b.0, b.1)));
        let mut out = Commands::new();
        let t = Tick {
            world: &w,
            period: spec.period,
            controlled: &spec.controlled,
        };
        logic.tick(&t, &mut out).unwrap();
        assert_eq!(out.len(), 1);
        out[0].1
    };
    let close = |a: Twist, b: Twist| {
        (a.vx - b.vx).abs() < 1e-12
            && (a.vy - b.vy).abs() < 1e-12
            && (a.omega - b.omega).abs() < 1e-12
    };
    // 5 m away along (3, 4): top speed 1.2 m/s, turning 2 × atan2(4, 3) = 2 × 0.9273 rad/s.
    let v = twist_at(Pose::new(-3.0, -2.0, 0.0), (0.0, 2.0));
    assert!(
        close(v, Twist::new(0.72, 0.96, 2.0 * 0.927_295_218_001_612_2)),
        "{v:?}"
    );
    // 0.5 m away, straight up, facing −X: 1.5 × 0.5 = 0.75 m/s, turning −π/2 × 2.
    let v = twist_at(Pose::new(0.0, 1.5, std::f64::consts::PI), (0.0, 2.0));
    assert!(
        close(v, Twist::new(0.0, 0.75, -std::f64::consts::PI)),
        "{v:?}"
    );
    // Within 0.15 m: stopped.
    let v = twist_at(Pose::new(0.0, 1.9, 0.0), (0.0, 2.0));
    assert_eq!(v, Twist::ZERO);
}

#[test]
fn a_line_too_long_or_not_utf8_fails_the_tick() {
    let raw = "    java.io.FileOutputStream raw = new java.io.FileOutputStream(java.io.FileDescriptor.out);\n\
               \x20   try {{ {write} }} catch (java.io.IOException e) {{ throw new RuntimeException(e); }}\n\
               \x20   return new HashMap<>();";
    // 2 MiB without a newline, then one.
    let long = raw.replace(
        "{write}",
        "byte[] b = new byte[2 << 20]; java.util.Arrays.fill(b, (byte) 'x'); raw.write(b); raw.write('\\n');",
    );
    let (out, _) = first_tick_with("long", &long.replace("{{", "{").replace("}}", "}"));
    assert_eq!(
        out,
        Err(
            "behaviour \"s\" (Odd): the JVM wrote a line longer than 1048576 bytes during \
             getSpeeds (tick 1)"
                .into()
        )
    );
    let bad = raw.replace(
        "{write}",
        "raw.write(new byte[] {(byte) 0xff, (byte) '\\n'});",
    );
    let (out, _) = first_tick_with("utf8", &bad.replace("{{", "{").replace("}}", "}"));
    assert_eq!(
        out,
        Err(
            "behaviour \"s\" (Odd): the JVM wrote a line that is not UTF-8 during getSpeeds \
             (tick 1)"
                .into()
        )
    );
}

#[test]
fn a_missing_java_launcher_or_an_unwritable_cache_is_an_error() {
    let dir = scratch("io");
    let app = application(&dir, "Chase", CHASE, 1);
    let jdk = Jdk::find().unwrap();
    let file = dir.join("Chase.java");
    let mut compiled = compile_with(&jdk, &file, &dir.join("cache")).unwrap();
    compiled.jdk.java = dir.join("no-such-java");
    let e = start(&compiled, behaviour(&app), &app)
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.starts_with(&format!(
            "behaviour \"s\": cannot start the JVM {}: ",
            dir.join("no-such-java").display()
        )),
        "{e}"
    );

    // A cache "directory" under a plain file.
    let blocker = dir.join("blocker");
    std::fs::write(&blocker, "").unwrap();
    let e = compile_with(&jdk, &file, &blocker.join("cache")).unwrap_err();
    assert!(
        e.to_string().starts_with(&format!(
            "cannot create the cache directory {}: ",
            blocker.join("cache").display()
        )),
        "{e}"
    );
}
