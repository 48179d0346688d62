//! `ScriptStrategy` as a user meets it: the shipped example against hand-computed twists, the
//! sandbox and its limits, errors with the script's line, and a hot reload through a broken
//! edit.

use std::path::{Path, PathBuf};
use std::time::Duration;

use easyrobots_config::{parse_str, Origin};
use easyrobots_core::behaviour::{BehaviourLogic, Commands, Observation, Snapshot, Tick};
use easyrobots_core::geometry::{Pose, Twist};
use easyrobots_core::model::{Application, Behaviour, EntityHandle};
use easyrobots_user::script::{build, Ids, Limits, Script, ScriptError};

const R1: usize = 0;
const R2: usize = 1;
const BALL: usize = 2;
const CONE1: usize = 3;
const CONE2: usize = 4;

fn h(i: usize) -> EntityHandle {
    EntityHandle::from_index(i)
}

/// Two robots, the ball and two cones, as a loaded application would name them.
fn ids() -> (Ids, Ids) {
    let c = vec![(h(R1), "r1".to_owned()), (h(R2), "r2".to_owned())];
    let r = vec![
        (h(BALL), "ball".to_owned()),
        (h(CONE1), "cone1".to_owned()),
        (h(CONE2), "cone2".to_owned()),
    ];
    (c, r)
}

fn script_with(source: &str, limits: Limits) -> Result<Script, ScriptError> {
    let (c, r) = ids();
    Script::new(Path::new("/apps/test.lua"), source.as_bytes(), c, r, limits)
}

fn script(source: &str) -> Script {
    match script_with(source, Limits::default()) {
        Ok(s) => s,
        Err(e) => panic!("expected the script to load: {e}"),
    }
}

fn world(poses: &[(usize, [f64; 3])]) -> Snapshot {
    let mut s = Snapshot::new(Duration::ZERO, 5);
    for &(i, [x, y, t]) in poses {
        s.set(
            h(i),
            Some(Observation {
                pose: Pose::new(x, y, t),
                twist: Twist::new(0.1 * i as f64, 0.0, 0.0),
                measured_at: Duration::ZERO,
            }),
        );
    }
    s
}

/// Everyone seen: r1 at the origin, r2 at (3, 0), the ball at (3, 4), cones near r1.
fn full_world() -> Snapshot {
    world(&[
        (R1, [0.0, 0.0, 0.0]),
        (R2, [3.0, 0.0, 0.0]),
        (BALL, [3.0, 4.0, 0.0]),
        (CONE1, [0.3, 0.0, 0.0]),
        (CONE2, [0.0, -0.4, 0.0]),
    ])
}

fn tick(s: &mut dyn BehaviourLogic, w: &Snapshot) -> Result<Commands, String> {
    let mut out = Commands::new();
    let t = Tick {
        world: w,
        period: Duration::from_millis(16),
        controlled: &[h(R1), h(R2)],
    };
    s.tick(&t, &mut out).map_err(|e| e.to_string())?;
    Ok(out)
}

fn tick_err(s: &mut dyn BehaviourLogic) -> String {
    match tick(s, &full_world()) {
        Ok(out) => panic!("expected the tick to fail, got {out:?}"),
        Err(e) => e,
    }
}

fn close(a: Twist, b: Twist) -> bool {
    (a.vx - b.vx).abs() < 1e-12 && (a.vy - b.vy).abs() < 1e-12 && (a.omega - b.omega).abs() < 1e-12
}

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/script")
        .join(name)
}

#[test]
fn the_example_follows_its_fields_as_computed_by_hand() {
    let path = example("chase.lua");
    let source = std::fs::read(&path).unwrap();
    let (c, r) = ids();
    let mut s = Script::new(&path, &source, c, r, Limits::default()).unwrap();
    let out = tick(&mut s, &full_world()).unwrap();
    // r1: 5 m from the ball along (0.6, 0.8), far past SLOW: 1.2 m/s → (0.72, 0.96).
    // cone1 0.3 m to its right pushes it along −x by 4·(0.5 − 0.3) = 0.8;
    // cone2 0.4 m below pushes it along +y by 4·(0.5 − 0.4) = 0.4.
    // r2: 4 m below the ball, 3 m from cone1 and √(9 + 0.16) from cone2: (0, 1.2).
    let want = [
        (h(R1), Twist::new(0.72 - 0.8, 0.96 + 0.4, 0.0)),
        (h(R2), Twist::new(0.0, 1.2, 0.0)),
    ];
    assert_eq!(out.len(), 2, "{out:?}");
    for ((got_h, got), (want_h, want)) in out.iter().zip(want) {
        assert_eq!(*got_h, want_h);
        assert!(close(*got, want), "{got:?} != {want:?}");
    }
    // Near the ball it slows down: 0.15 + 0.25 m away → half speed, 0.6 m/s along −y.
    let near = world(&[
        (R1, [0.0, 0.0, 0.0]),
        (R2, [3.0, 4.4, 0.0]),
        (BALL, [3.0, 4.0, 0.0]),
        (CONE1, [-5.0, 0.0, 0.0]),
        (CONE2, [-5.0, 1.0, 0.0]),
    ]);
    let out = tick(&mut s, &near).unwrap();
    assert!(close(out[1].1, Twist::new(0.0, -0.6, 0.0)), "{out:?}");
}

#[test]
fn the_example_application_reaches_the_ball_around_the_cones_in_an_ideal_world() {
    let loaded = easyrobots_config::load(&example("chase.xml")).unwrap();
    let app = &loaded.app;
    let spec = app
        .behaviours
        .get(app.behaviours.find("chaseBall").unwrap());
    let mut logic = build(spec, app).unwrap();
    let sim = app.simulation.as_ref().unwrap();
    let start = |id: &str| {
        let e = app.entities.find(id).unwrap();
        let p = sim.places.iter().find(|p| p.entity == e).unwrap();
        (e, p.pose.unwrap())
    };
    let (robot, mut pose) = start("striker");
    let fixed = [start("ball"), start("cone1"), start("cone2")];
    let (dt, mut closest_cone) = (0.016, f64::INFINITY);
    // 10 s of ticks, the robot moving exactly as commanded.
    for _ in 0..625 {
        let mut w = Snapshot::new(Duration::ZERO, app.entities.len());
        for (e, p) in fixed.iter().chain([&(robot, pose)]) {
            let o = Observation {
                pose: *p,
                twist: Twist::ZERO,
                measured_at: Duration::ZERO,
            };
            w.set(*e, Some(o));
        }
        let mut out = Commands::new();
        let t = Tick {
            world: &w,
            period: Duration::from_millis(16),
            controlled: &spec.controlled,
        };
        logic.tick(&t, &mut out).unwrap();
        let v = out[0].1;
        pose = Pose::new(pose.x + v.vx * dt, pose.y + v.vy * dt, pose.theta);
        for (_, c) in &fixed[1..] {
            closest_cone = closest_cone.min((pose.x - c.x).hypot(pose.y - c.y));
        }
    }
    let ball = fixed[0].1;
    let gap = (pose.x - ball.x).hypot(pose.y - ball.y);
    // Stopped 0.15 m from the ball's centre (within a step), never touching a cone: a robot
    // (0.09 m) and a cone (0.1 m) touch at 0.19 m.
    assert!((gap - 0.15).abs() < 0.01, "ended {gap} m from the ball");
    assert!(
        closest_cone > 0.19,
        "came within {closest_cone} m of a cone"
    );
}

#[test]
fn the_helpers_compute_what_their_names_say() {
    let mut s = script(
        r#"
        function speeds(positions, speeds)
          local a, b = {3, 4}, {1, 2}
          local r = rotate({1, 0}, math.pi / 2)
          return {
            r1 = {norm(a), distance(a, b), norm(normalize(a))},
            r2 = {add(a, b)[1] + sub(a, b)[2], scale(a, 0.5)[2] + normalize({0, 0})[1], r[2] - r[1]},
          }
        end
        "#,
    );
    let out = tick(&mut s, &full_world()).unwrap();
    let want_r1 = Twist::new(5.0, 8f64.sqrt(), 1.0);
    // add → (4, 6), sub → (2, 2): 4 + 2; scale → (1.5, 2): 2 + 0; rotate → (0, 1) to rounding.
    let want_r2 = Twist::new(6.0, 2.0, 1.0);
    assert!(
        (out[0].1.vy - want_r1.vy).abs() < 1e-12 && out[0].1.vx == 5.0,
        "{out:?}"
    );
    assert!((out[0].1.omega - want_r1.omega).abs() < 1e-12);
    assert!((out[1].1.vx - want_r2.vx).abs() < 1e-12, "{out:?}");
    assert!((out[1].1.vy - want_r2.vy).abs() < 1e-12);
    assert!((out[1].1.omega - want_r2.omega).abs() < 1e-12);
}

#[test]
fn poses_speeds_and_ids_reach_the_script_in_its_frame() {
    // Echoes r2's pose as its twist, and r1 gets ball's speed plus the id counts.
    let mut s = script(
        r#"
        function speeds(positions, speeds)
          local p = positions.r2
          return { r2 = {p[1], p[2], p[3]},
                   r1 = {speeds[referenced[1]][1], #controlled, #referenced} }
        end
        "#,
    );
    let w = world(&[
        (R1, [0.0, 0.0, 0.0]),
        (R2, [1.5, -2.0, 0.25]),
        (BALL, [3.0, 4.0, 0.0]),
        (CONE1, [0.3, 0.0, 0.0]),
        (CONE2, [0.0, -0.4, 0.0]),
    ]);
    let out = tick(&mut s, &w).unwrap();
    // The ball's twist is 0.1 · its index (2) along x, as `world` sets it.
    assert_eq!(
        out,
        vec![
            (h(R1), Twist::new(0.2, 2.0, 3.0)),
            (h(R2), Twist::new(1.5, -2.0, 0.25))
        ]
    );
}

#[test]
fn a_robot_left_out_gets_no_command_and_two_numbers_mean_no_turn() {
    let mut s = script("function speeds() return { r2 = {1, 2} } end");
    assert_eq!(
        tick(&mut s, &full_world()).unwrap(),
        vec![(h(R2), Twist::new(1.0, 2.0, 0.0))]
    );
}

#[test]
fn until_every_named_entity_is_seen_the_script_waits() {
    let mut s = script("function speeds() return { r1 = {1, 0, 0} } end");
    let w = world(&[(R1, [0.0, 0.0, 0.0]), (R2, [1.0, 0.0, 0.0])]);
    assert_eq!(tick(&mut s, &w).unwrap(), vec![]);
    assert_eq!(
        s.status().as_deref(),
        Some("waiting for the pose of ball, cone1, cone2")
    );
    assert_eq!(
        tick(&mut s, &full_world()).unwrap(),
        vec![(h(R1), Twist::new(1.0, 0.0, 0.0))]
    );
    assert_eq!(s.status(), None);
}

#[test]
fn print_goes_to_the_status_line() {
    let mut s = script("function speeds() print('lap', 2) return {} end");
    tick(&mut s, &full_world()).unwrap();
    assert_eq!(s.status().as_deref(), Some("lap\t2"));
}

#[test]
fn a_syntax_error_names_the_file_and_line() {
    let e = script_with(
        "function speeds(positions, speeds)\n  local x = 1\n  x = = 2\nend\n",
        Limits::default(),
    )
    .unwrap_err();
    let ScriptError::Syntax { line, .. } = &e else {
        panic!("not a syntax error: {e:?}")
    };
    assert_eq!(*line, 3);
    assert_eq!(
        e.to_string(),
        "/apps/test.lua:3: syntax error: unexpected symbol near '='"
    );
    // Cut short: Lua reports the end of the file (line 3, after the last newline).
    let e = script_with("function speeds()\n  return {}\n", Limits::default()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "/apps/test.lua:3: syntax error: 'end' expected (to close 'function' at line 1) near <eof>"
    );
}

#[test]
fn a_long_file_name_still_gets_its_line() {
    let name = format!("/apps/{}.lua", "a_very_long_behaviour_name".repeat(3));
    let (c, r) = ids();
    let e = Script::new(Path::new(&name), b"x = = 1\n", c, r, Limits::default()).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!("{name}:1: syntax error: unexpected symbol near '='")
    );
}

#[test]
fn top_level_code_errors_and_a_missing_speeds_are_reported_at_build() {
    let e = script_with("local t = nil\nlocal x = t.field\n", Limits::default()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "/apps/test.lua:2: attempt to index a nil value (local 't')"
    );
    let e = script_with("function speed() return {} end\n", Limits::default()).unwrap_err();
    assert!(matches!(e, ScriptError::NoSpeeds { .. }), "{e:?}");
    assert!(
        e.to_string().starts_with(
            "/apps/test.lua: the script defines no function `speeds(positions, speeds)`"
        ),
        "{e}"
    );
}

#[test]
fn runtime_errors_in_a_tick_name_the_file_and_line() {
    let mut s = script(
        "function speeds(positions)\n  local p = positions.nobody\n  return { r1 = {p[1], 0, 0} }\nend\n",
    );
    assert_eq!(
        tick_err(&mut s),
        "/apps/test.lua:3: attempt to index a nil value (local 'p')"
    );
    // A helper given a wrong argument blames the caller's line, not the helper's.
    let mut s = script(
        "function speeds(positions)\n\n  local v = add(positions.r1, nil)\n  return {}\nend\n",
    );
    assert_eq!(
        tick_err(&mut s),
        "/apps/test.lua:3: add: argument 2 is not a vector {x, y} but nil"
    );
    let mut s = script("function speeds()\n  error('no ball in sight')\nend\n");
    assert_eq!(tick_err(&mut s), "/apps/test.lua:2: no ball in sight");
    // Endless recursion: Lua's stack grows until it fills the memory cap.
    let mut s =
        script("local function f() return 1 + f() end\nfunction speeds()\n  return f()\nend\n");
    assert_eq!(
        tick_err(&mut s),
        "/apps/test.lua: the script went over its memory cap of 16 MB (`memory`)"
    );
}

#[test]
fn a_wrong_result_names_the_line_of_speeds() {
    let cases = [
        ("return 3", "`speeds` returned an integer, not a table {[id] = {vx, vy, omega}}"),
        (
            "local out = {}",
            "`speeds` returned nil (no `return`?), not a table {[id] = {vx, vy, omega}}",
        ),
        (
            "return { r1 = 1 }",
            "`speeds` returned an integer for robot `r1`; expected {vx, vy, omega} (numbers, m/s and rad/s)",
        ),
        (
            "return { r1 = {1} }",
            "`speeds` returned a table of 1 number for robot `r1`; expected {vx, vy, omega} (numbers, m/s and rad/s)",
        ),
        (
            "return { r1 = {0/0, 0, 0} }",
            "`speeds` returned NaN at position 1 for robot `r1`; expected {vx, vy, omega} (numbers, m/s and rad/s)",
        ),
        (
            "return { r1 = {0, 1/0, 0} }",
            "`speeds` returned inf at position 2 for robot `r1`; expected {vx, vy, omega} (numbers, m/s and rad/s)",
        ),
        (
            "return { r1 = {0, 'fast', 0} }",
            "`speeds` returned a string at position 2 for robot `r1`; expected {vx, vy, omega} (numbers, m/s and rad/s)",
        ),
        (
            "return { R1 = {0, 0, 0} }",
            "`speeds` returned a twist for `R1`, which is not a robot this behaviour controls; did you mean `r1`?",
        ),
        (
            "return { ball = {0, 0, 0} }",
            "`speeds` returned a twist for `ball`, which is not a robot this behaviour controls; known controlled robots: `r1`, `r2`",
        ),
        ("return { {0, 0, 0} }", "`speeds` returned an integer key; keys are robot ids (strings)"),
    ];
    for (body, message) in cases {
        // `speeds` starts on line 2.
        let mut s = script(&format!("\nfunction speeds()\n  {body}\nend\n"));
        assert_eq!(
            tick_err(&mut s),
            format!("/apps/test.lua:2: {message}"),
            "{body}"
        );
    }
}

#[test]
fn files_network_processes_and_bytecode_are_out_of_reach() {
    let calls = [
        ("io.open('/etc/passwd')", "global 'io'"),
        ("os.execute('true')", "global 'os'"),
        ("require('socket')", "global 'require'"),
        ("dofile('/etc/passwd')", "global 'dofile'"),
        ("loadfile('/etc/passwd')", "global 'loadfile'"),
        ("load('return 1')", "global 'load'"),
        ("package.loadlib('x', 'y')", "global 'package'"),
        ("debug.sethook()", "global 'debug'"),
        ("coroutine.create(print)", "global 'coroutine'"),
        ("collectgarbage('stop')", "global 'collectgarbage'"),
    ];
    for (call, what) in calls {
        let mut s = script(&format!(
            "function speeds()\n  {call}\n  return {{}}\nend\n"
        ));
        let e = tick_err(&mut s);
        assert!(
            e.starts_with("/apps/test.lua:2: attempt to "),
            "{call}: {e}"
        );
        assert!(e.contains(what), "{call}: {e}");
    }
    // A precompiled chunk could break the VM's safety: only text is loaded.
    let e = script_with("\x1bLua\x54\x00", Limits::default()).unwrap_err();
    assert!(e.to_string().contains("binary chunk"), "{e}");
}

fn small(budget: u64) -> Limits {
    Limits {
        budget,
        ..Limits::default()
    }
}

#[test]
fn an_endless_loop_runs_out_of_budget() {
    let budget_msg = "the script ran past its budget of 10000 instructions in one tick (an endless loop?); raise `budget` if it needs more";
    let mut s = script_with(
        "function speeds()\n  while true do end\nend\n",
        small(10_000),
    )
    .unwrap();
    assert_eq!(tick_err(&mut s), format!("/apps/test.lua:2: {budget_msg}"));
    // Catching the stop with pcall does not help.
    let mut s = script_with(
        "function speeds()\n  while true do pcall(function() while true do end end) end\nend\n",
        small(10_000),
    )
    .unwrap();
    let e = tick_err(&mut s);
    assert!(e.ends_with(budget_msg), "{e}");
    let mut s = script_with(
        "function speeds()\n  while true do xpcall(function() while true do end end, print) end\nend\n",
        small(10_000),
    )
    .unwrap();
    let e = tick_err(&mut s);
    assert!(e.ends_with(budget_msg), "{e}");
    // A message handler that loops: Lua calls it with the hook still off when the stop came
    // from the hook, so it would loop for ever. It is not run for a stop (found in review).
    let mut s = script_with(
        "function speeds()\n  xpcall(function() while true do end end, function() while true do end end)\nend\n",
        small(10_000),
    )
    .unwrap();
    let (done, finished) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = done.send(tick_err(&mut s));
    });
    let e = finished
        .recv_timeout(std::time::Duration::from_secs(30))
        .expect("the tick never ended");
    assert!(e.ends_with(budget_msg), "{e}");
    // A handler still handles the script's own errors.
    let mut s = script(
        "function speeds()\n  local ok, m = xpcall(function() error('boom', 0) end, function(m) return 'handled ' .. m end)\n  print(m)\n  return {}\nend\n",
    );
    tick(&mut s, &full_world()).unwrap();
    assert_eq!(s.status().as_deref(), Some("handled boom"));
    // At load too: the build returns instead of hanging.
    let e = script_with("while true do end\n", small(10_000)).unwrap_err();
    assert_eq!(e.to_string(), format!("/apps/test.lua:1: {budget_msg}"));
}

#[test]
fn the_budget_is_per_tick() {
    // About 4 instructions per iteration: 1 000 iterations fit a 10 000 budget, every tick.
    let mut s = script_with(
        "function speeds()\n  local x = 0\n  for i = 1, 1000 do x = x + i end\n  return { r1 = {x, 0, 0} }\nend\n",
        small(10_000),
    )
    .unwrap();
    for _ in 0..20 {
        assert_eq!(
            tick(&mut s, &full_world()).unwrap(),
            vec![(h(R1), Twist::new(500_500.0, 0.0, 0.0))]
        );
    }
}

#[test]
fn a_runaway_allocation_hits_the_memory_cap() {
    let limits = Limits {
        budget: 1_000_000_000,
        memory_bytes: 1 << 20,
    };
    let cap = "the script went over its memory cap of 1 MB (`memory`)";
    let mut s = script_with(
        "function speeds()\n  local t = {}\n  for i = 1, 1e9 do t[i] = {i} end\nend\n",
        limits,
    )
    .unwrap();
    assert_eq!(tick_err(&mut s), format!("/apps/test.lua: {cap}"));
    let mut s = script_with(
        "function speeds()\n  local s = string.rep('x', 1e8)\nend\n",
        limits,
    )
    .unwrap();
    assert_eq!(tick_err(&mut s), format!("/apps/test.lua: {cap}"));
    // And at load.
    let e = script_with("big = string.rep('x', 1e8)\n", limits).unwrap_err();
    assert_eq!(e.to_string(), format!("/apps/test.lua: {cap}"));
}

#[test]
fn the_interrupter_stops_a_long_tick() {
    // A budget so large that only the interrupter ends this tick in reasonable time.
    let mut s = script_with(
        "function speeds()\n  while true do end\nend\n",
        small(1 << 40),
    )
    .unwrap();
    let stop = s.interrupter().expect("scripts can be interrupted");
    let t = std::thread::spawn(move || tick_err(&mut s));
    std::thread::sleep(Duration::from_millis(20));
    stop();
    assert_eq!(
        t.join().unwrap(),
        "/apps/test.lua: the script was interrupted"
    );
}

/// A directory with an application whose ScriptStrategy runs `behaviour.lua`.
struct App {
    dir: PathBuf,
    app: Application,
}

impl App {
    fn new(tag: &str, script: &str) -> App {
        let dir =
            std::env::temp_dir().join(format!("easyrobots-script-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("behaviour.lua"), script).unwrap();
        let text = "<application xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">\n  <sensor xsi:type=\"GlobalPositionSensor\" id=\"vision\" />\n  <entity xsi:type=\"AbstractRobot\" id=\"r1\" positionId=\"vision\" />\n  <entity xsi:type=\"AbstractRobot\" id=\"r2\" positionId=\"vision\" />\n  <entity xsi:type=\"Entity\" id=\"ball\" positionId=\"vision\" />\n  <entity xsi:type=\"Entity\" id=\"cone1\" positionId=\"vision\" />\n  <entity xsi:type=\"Entity\" id=\"cone2\" positionId=\"vision\" />\n  <strategy xsi:type=\"ScriptStrategy\" id=\"s\" filePath=\"behaviour.lua\" budget=\"20000\">\n    <controlledRobot>r1</controlledRobot><controlledRobot>r2</controlledRobot>\n    <referencedEntity>ball</referencedEntity><referencedEntity>cone1</referencedEntity><referencedEntity>cone2</referencedEntity>\n  </strategy>\n</application>\n";
        let origin = Origin {
            name: "app.xml".into(),
            base_dir: Some(dir.clone()),
        };
        let app = parse_str(text, &origin).unwrap().app;
        App { dir, app }
    }

    fn spec(&self) -> &Behaviour {
        self.app
            .behaviours
            .get(self.app.behaviours.find("s").unwrap())
    }

    fn file(&self) -> PathBuf {
        self.dir.join("behaviour.lua")
    }
}

impl Drop for App {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.dir).ok();
    }
}

#[test]
fn build_reads_the_file_and_the_limits_of_the_application() {
    let a = App::new("build", "function speeds()\n  while true do end\nend\n");
    let mut s = build(a.spec(), &a.app).unwrap();
    // budget="20000" from the file.
    assert!(tick_err(s.as_mut()).contains("budget of 20000 instructions"));
    std::fs::remove_file(a.file()).unwrap();
    let e = build(a.spec(), &a.app).err().expect("the file is gone");
    assert!(
        e.to_string().starts_with(&format!(
            "cannot read the script `{}`: ",
            a.file().display()
        )),
        "{e}"
    );
    let mut hold = a.spec().clone();
    hold.kind = easyrobots_core::model::BehaviourKind::Hold;
    let e = build(&hold, &a.app).err().unwrap();
    assert_eq!(e.to_string(), "behaviour \"s\" is not a ScriptStrategy");
}

#[test]
fn hot_reload_a_broken_edit_keeps_the_old_version_and_a_fixed_one_swaps_in() {
    let a = App::new(
        "reload",
        "function speeds()\n  return { r1 = {1, 0, 0} }\nend\n",
    );
    let mut running = build(a.spec(), &a.app).unwrap();
    let v1 = vec![(h(R1), Twist::new(1.0, 0.0, 0.0))];
    assert_eq!(tick(running.as_mut(), &full_world()).unwrap(), v1);

    std::fs::write(
        a.file(),
        "function speeds()\n  return { r1 = {2, 0, 0} \nend\n",
    )
    .unwrap();
    let e = build(a.spec(), &a.app)
        .err()
        .expect("a broken edit does not build");
    assert_eq!(
        e.to_string(),
        format!(
            "{}:3: syntax error: '}}' expected (to close '{{' at line 2) near 'end'",
            a.file().display()
        )
    );
    // The running version is untouched.
    assert_eq!(tick(running.as_mut(), &full_world()).unwrap(), v1);

    std::fs::write(
        a.file(),
        "function speeds()\n  return { r2 = {0, 2, 0} }\nend\n",
    )
    .unwrap();
    running = build(a.spec(), &a.app).unwrap();
    assert_eq!(
        tick(running.as_mut(), &full_world()).unwrap(),
        vec![(h(R2), Twist::new(0.0, 2.0, 0.0))]
    );
}

#[test]
fn the_guide_shows_the_example_as_it_is() {
    let guide = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/user-code.md"),
    )
    .unwrap();
    let shown = guide
        .split("```lua\n")
        .nth(1)
        .and_then(|rest| rest.split("```").next())
        .expect("a Lua block in docs/user-code.md");
    let file = std::fs::read_to_string(example("chase.lua")).unwrap();
    // The guide leaves out the file's opening comment.
    let code = &file[file.find("local SPEED").unwrap()..];
    assert_eq!(shown, code);
}
