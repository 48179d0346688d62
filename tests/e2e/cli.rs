//! The `easyrobots` command: `check`, `wheels`, `sim --plot`, `sim --trace`.

use serde_json::Value;

use crate::util::*;

fn examples() -> Vec<std::path::PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(root().join("examples"))
        .expect("examples/")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "xml"))
        .collect();
    files.sort();
    files
}

#[test]
fn check_accepts_every_example() {
    let files = examples();
    assert!(files.len() >= 5, "examples: {files:?}");
    for f in files {
        let out = easyrobots(["check".as_ref(), f.as_os_str()]);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}: {}",
            f.display(),
            describe(&out)
        );
    }
}

/// An unknown sensor id on line 4: the error names the file, line 4 and the column where the
/// value starts (counted here from the text), with a did-you-mean.
#[test]
fn check_points_at_the_error_in_a_broken_file() {
    let text = r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" period="16ms" />
  <entity xsi:type="Entity" id="ball" positionId="vision" />
  <entity xsi:type="Entity" id="puck" positionId="visoin" />
</application>
"#;
    let line4 = text.lines().nth(3).unwrap();
    let column = line4.find("visoin").unwrap() + 1;
    let file = TempFile::with("broken.xml", text);
    let out = easyrobots(["check".as_ref(), file.path().as_os_str()]);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    let location = format!("{}:4:{column}", file.path().display());
    assert!(
        stderr.contains(&location),
        "no {location} in\n{}",
        describe(&out)
    );
    assert!(stderr.contains("visoin"), "{}", describe(&out));
    assert!(
        stderr.contains("\"vision\""),
        "no did-you-mean: {}",
        describe(&out)
    );
}

#[test]
fn check_on_a_missing_file_is_a_usage_error() {
    let missing = temp_path("does-not-exist.xml");
    let out = easyrobots(["check".as_ref(), missing.as_os_str()]);
    assert_eq!(out.status.code(), Some(2), "{}", describe(&out));
    assert!(!out.stderr.is_empty());
}

#[test]
fn wheels_refuses_a_twist_that_is_not_a_finite_number() {
    let file = example("chase.xml");
    for bad in ["NaN", "inf", "fast"] {
        let out = easyrobots([
            "wheels".as_ref(),
            file.as_os_str(),
            "striker".as_ref(),
            bad.as_ref(),
            "0".as_ref(),
            "0".as_ref(),
        ]);
        assert_eq!(out.status.code(), Some(2), "{bad}: {}", describe(&out));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains(bad) && stderr.contains("number"),
            "{bad}: {stderr}"
        );
        assert!(out.stdout.is_empty());
    }
}

#[test]
fn wheels_on_an_unknown_robot_suggests_the_close_one() {
    let file = example("chase.xml");
    let out = easyrobots([
        "wheels".as_ref(),
        file.as_os_str(),
        "striekr".as_ref(),
        "1".as_ref(),
        "0".as_ref(),
        "0".as_ref(),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", describe(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("\"striekr\"") && stderr.contains("did you mean `striker`?"),
        "{stderr}"
    );
}

/// φ̇ = [vx·cos(β−α) + vy·sin(β−α) + d·ω·sin(β−α−γ)] / (r·sin α) (SPEC §4), with the wheels of
/// examples/mecanum.xml as declared: every β = 1.5707963, α = −0.7853982 (wheels 1 and 3) or
/// +0.7853982 (wheels 2 and 4), r = 0.03, maxwheelrotation 1.5 m/s. The file's 7-decimal
/// values are used on purpose, not π/2 and π/4.
#[allow(clippy::approx_constant)]
fn mecanum_wheel(vx: f64, vy: f64, omega: f64, gamma: f64, alpha: f64) -> f64 {
    let (beta, d, r) = (1.5707963, 0.1414214, 0.03);
    (vx * (beta - alpha).cos()
        + vy * (beta - alpha).sin()
        + d * omega * (beta - alpha - gamma).sin())
        / (r * alpha.sin())
}

/// (γ, α) of each wheel, as declared.
#[allow(clippy::approx_constant)]
const MECANUM: [(f64, f64); 4] = [
    (0.7853982, -0.7853982),
    (-0.7853982, 0.7853982),
    (-2.3561945, -0.7853982),
    (2.3561945, 0.7853982),
];

fn wheels_json(vx: &str, vy: &str, omega: &str) -> Value {
    let file = example("mecanum.xml");
    let out = easyrobots([
        "wheels".as_ref(),
        file.as_os_str(),
        "mecanum".as_ref(),
        vx.as_ref(),
        vy.as_ref(),
        omega.as_ref(),
        "--json".as_ref(),
    ] as [&std::ffi::OsStr; 7]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {}", describe(&out)))
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

fn assert_close(got: &[f64], want: &[f64], tolerance: f64, what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: {got:?} vs {want:?}");
    for (g, w) in got.iter().zip(want) {
        assert!(
            (g - w).abs() < tolerance,
            "{what}: {got:?}, expected {want:?}"
        );
    }
}

/// Forward at 1 m/s: cos(β−α)/sin α = cos(3π/4)/sin(−π/4) = cos(π/4)/sin(π/4) = 1 for every
/// wheel, so each turns at 1/r = 33.33 rad/s; rim speed 1 m/s is within 1.5 m/s: scale 1.
#[test]
fn wheels_json_gives_the_hand_computed_mecanum_speeds() {
    let v = wheels_json("1", "0", "0");
    let keys: Vec<&str> = v
        .as_object()
        .expect("an object")
        .keys()
        .map(String::as_str)
        .collect();
    let mut sorted = keys.clone();
    sorted.sort_unstable();
    assert_eq!(
        sorted,
        ["limited", "robot", "scale", "twist", "wheels"],
        "keys {keys:?}"
    );
    assert_eq!(v["robot"], "mecanum");
    assert_close(&numbers(&v["twist"]), &[1.0, 0.0, 0.0], 1e-12, "twist");
    let want: Vec<f64> = MECANUM
        .iter()
        .map(|&(g, a)| mecanum_wheel(1.0, 0.0, 0.0, g, a))
        .collect();
    assert_close(&want, &[100.0 / 3.0; 4], 1e-4, "hand formula");
    assert_close(&numbers(&v["wheels"]), &want, 1e-6, "wheels");
    assert_close(&numbers(&v["limited"]), &want, 1e-6, "limited");
    assert!((v["scale"].as_f64().unwrap() - 1.0).abs() < 1e-12);
}

/// Sideways at 2 m/s and turning at 1 rad/s: wheel speeds from the formula; the fastest rim
/// speed is over 1.5 m/s, so every wheel is scaled by 1.5 / (max |φ̇|·r).
#[test]
fn wheels_json_scales_every_wheel_by_one_factor_at_the_rim_limit() {
    let v = wheels_json("0", "2", "1");
    let want: Vec<f64> = MECANUM
        .iter()
        .map(|&(g, a)| mecanum_wheel(0.0, 2.0, 1.0, g, a))
        .collect();
    // By hand: ±66.67 from vy (sin(3π/4)/sin(−π/4) = −1 for wheels 1, 3; +1 for 2, 4) and
    // d/(r sin α)·sin(β−α−γ) = ∓6.667 from ω (sin = 1 for wheels 1, 2; −1 for 3, 4).
    assert_close(
        &want,
        &[
            -200.0 / 3.0 - 20.0 / 3.0,
            200.0 / 3.0 + 20.0 / 3.0,
            -200.0 / 3.0 + 20.0 / 3.0,
            200.0 / 3.0 - 20.0 / 3.0,
        ],
        1e-4,
        "hand formula",
    );
    assert_close(&numbers(&v["wheels"]), &want, 1e-6, "wheels");
    let scale = 1.5 / (220.0 / 3.0 * 0.03);
    assert!(
        (v["scale"].as_f64().unwrap() - scale).abs() < 1e-5,
        "scale {}",
        v["scale"]
    );
    let limited: Vec<f64> = want.iter().map(|w| w * scale).collect();
    assert_close(&numbers(&v["limited"]), &limited, 1e-4, "limited");
}

#[test]
fn sim_draws_a_plot() {
    let svg = TempFile::new("chase.svg");
    let chase = example("chase.xml");
    let out = easyrobots([
        "sim".as_ref(),
        chase.as_os_str(),
        "--for".as_ref(),
        "2s".as_ref(),
        "--plot".as_ref(),
        svg.path().as_os_str(),
    ] as [&std::ffi::OsStr; 6]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    let text = std::fs::read_to_string(svg.path()).expect("the plot was written");
    assert!(text.contains("<svg"), "not an SVG: {:.200}", text);
    assert!(text.trim_end().ends_with("</svg>"));
}

/// Every line of the trace is a JSON object with the keys SPEC §12 lists; every entity has a
/// true pose, the robot a command, and the active behaviour is chase.xml's only one.
#[test]
fn sim_trace_lines_are_json_frames() {
    let trace = TempFile::new("chase.jsonl");
    let chase = example("chase.xml");
    let out = easyrobots([
        "sim".as_ref(),
        chase.as_os_str(),
        "--for".as_ref(),
        "1s".as_ref(),
        "--trace".as_ref(),
        trace.path().as_os_str(),
    ] as [&std::ffi::OsStr; 6]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    let text = std::fs::read_to_string(trace.path()).expect("the trace was written");
    let mut last_t = -1.0;
    let mut lines = 0;
    for (i, line) in text.lines().enumerate() {
        let v: Value = serde_json::from_str(line).unwrap_or_else(|e| panic!("line {}: {e}", i + 1));
        for key in ["t", "truth", "believed", "commanded", "wheels", "active"] {
            assert!(
                v.get(key).is_some(),
                "line {} has no {key:?}: {line}",
                i + 1
            );
        }
        let t = v["t"].as_f64().expect("t is a number");
        assert!(t > last_t, "time goes backwards at line {}", i + 1);
        last_t = t;
        for id in ["ball", "striker"] {
            assert_eq!(
                numbers(&v["truth"][id]).len(),
                3,
                "truth of {id} at line {}",
                i + 1
            );
        }
        assert_eq!(v["active"], serde_json::json!(["chaseBall"]));
        lines += 1;
    }
    // One frame per simulation step, and a step is at most MAX_STEP (20 ms): at least 50.
    let at_least = (1.0 / easyrobots_sim::MAX_STEP.as_secs_f64()).floor() as usize;
    assert!(lines >= at_least, "{lines} frames in 1 s");
    assert!((last_t - 1.0).abs() < 1e-9, "ends at {last_t}");
}

/// The first two lines of `sim --trace` for a ball rolling at 1 m/s and a robot pushed along x
/// at 0.5 m/s, seen by a noiseless camera with the given latency.
fn first_two_trace_lines(latency_ms: u32) -> (Value, Value) {
    let file = TempFile::with(
        "placed.xml",
        &format!(
            r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" period="16ms" />
  <entity xsi:type="Entity" id="ball" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="robot" positionId="vision" />
  <strategy xsi:type="PotentialFieldsStrategy" id="go">
    <controlledRobot>robot</controlledRobot>
    <field xsi:type="FieldUniform" vX="0.5" vY="0" />
  </strategy>
  <simulation seed="1">
    <place entity="robot" x="-1.5" y="0.75" theta="0.25" />
    <place entity="ball" x="1.25" y="-0.5" vx="1" />
    <vision sensor="vision" noise="0" angleNoise="0" dropRate="0" latency="{latency_ms}" />
  </simulation>
</application>
"#
        ),
    );
    let trace = TempFile::new("placed.jsonl");
    let out = easyrobots([
        "sim".as_ref(),
        file.path().as_os_str(),
        "--for".as_ref(),
        "0.1s".as_ref(),
        "--trace".as_ref(),
        trace.path().as_os_str(),
    ] as [&std::ffi::OsStr; 6]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    let text = std::fs::read_to_string(trace.path()).expect("the trace was written");
    let mut lines = text
        .lines()
        .map(|l| serde_json::from_str::<Value>(l).unwrap());
    (
        lines.next().expect("a first line"),
        lines.next().expect("a second line"),
    )
}

/// The trace starts at t = 0 with the world as the file's `<place>`s put it (read by hand),
/// before anything moves, and the state once the first tick has run.
#[test]
fn sim_trace_starts_with_the_placed_world_at_t_0() {
    // The simulator keeps poses in f32: these values are exact in it, the angle nearly so.
    let placed = |v: &Value| {
        assert_eq!(v["t"].as_f64(), Some(0.0), "{v}");
        assert_close(
            &numbers(&v["truth"]["robot"]),
            &[-1.5, 0.75, 0.25],
            1e-6,
            "robot",
        );
        assert_close(
            &numbers(&v["truth"]["ball"]),
            &[1.25, -0.5, 0.0],
            1e-6,
            "ball",
        );
        assert_eq!(v["active"], serde_json::json!(["go"]));
    };

    // A 10 ms latency: nothing measured yet, so the first tick stops the robot.
    let (first, second) = first_two_trace_lines(10);
    placed(&first);
    assert_eq!(first["believed"], serde_json::json!({}));
    assert_eq!(first["age"], serde_json::json!({}));
    assert_eq!(
        first["commanded"],
        serde_json::json!({"robot": [0.0, 0.0, 0.0]})
    );
    assert_eq!(first["wheels"], serde_json::json!({"robot": []}));
    // Only the first line is at 0; the next ends the first step, the ball moved on.
    let t = second["t"].as_f64().unwrap();
    assert!(
        t > 0.0 && t <= easyrobots_sim::MAX_STEP.as_secs_f64(),
        "{second}"
    );
    assert!(numbers(&second["truth"]["ball"])[0] > 1.25, "{second}");

    // No latency: the capture at 0 is believed at 0, and the tick at 0 commands the field's
    // 0.5 m/s along x — a command that used to appear in no line.
    let (first, _) = first_two_trace_lines(0);
    placed(&first);
    assert_close(
        &numbers(&first["believed"]["robot"]),
        &[-1.5, 0.75, 0.25],
        1e-6,
        "believed robot",
    );
    assert_eq!(first["age"]["robot"].as_f64(), Some(0.0));
    assert_close(
        &numbers(&first["commanded"]["robot"]),
        &[0.5, 0.0, 0.0],
        1e-9,
        "command",
    );
}

/// A one-robot application that loads and runs quickly, for the command-line tests.
const TINY: &str = r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" period="16ms" />
  <entity xsi:type="Entity" id="ball" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="robot" positionId="vision" />
  <strategy xsi:type="PotentialFieldsStrategy" id="go">
    <controlledRobot>robot</controlledRobot>
    <field xsi:type="FieldCircle" minWidth="0.2" maxWidth="10" powStart="-1" powEnd="-1">
      <dot><id>ball</id></dot>
    </field>
  </strategy>
  <simulation seed="1">
    <place entity="robot" x="-2" y="-1" />
    <place entity="ball" x="1" y="1" />
  </simulation>
</application>
"#;

fn stdout(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Every unit `--for` accepts, each written so that the simulated time (first line of the
/// summary) differs: 250 ms as µs, 0.5 s bare, 0.01 min = 600 ms, 0.0001 h = 360 ms.
#[test]
fn for_takes_us_ms_s_min_and_h_and_a_bare_number_is_seconds() {
    let file = TempFile::with("tiny.xml", TINY);
    for (given, simulated) in [
        ("250000us", "simulated 250 ms in "),
        ("750ms", "simulated 750 ms in "),
        ("0.5", "simulated 500 ms in "),
        ("1.5s", "simulated 1.5 s in "),
        ("0.01min", "simulated 600 ms in "),
        ("0.0001h", "simulated 360 ms in "),
    ] {
        let out = easyrobots([
            "sim".as_ref(),
            file.path().as_os_str(),
            "--for".as_ref(),
            given.as_ref(),
        ] as [&std::ffi::OsStr; 4]);
        assert_eq!(out.status.code(), Some(0), "{given}: {}", describe(&out));
        assert!(
            stdout(&out).starts_with(simulated),
            "{given}: {}",
            describe(&out)
        );
    }
}

/// `10m` used to mean ten minutes in silence; `-5s` used to get clap's `-- -5` tip.
#[test]
fn for_refuses_m_and_negative_durations_with_a_hint() {
    let file = TempFile::with("tiny.xml", TINY);
    let run = |d: &str| {
        easyrobots([
            "sim".as_ref(),
            file.path().as_os_str(),
            "--for".as_ref(),
            d.as_ref(),
        ] as [&std::ffi::OsStr; 4])
    };
    let m = run("10m");
    assert_eq!(m.status.code(), Some(2), "{}", describe(&m));
    let text = stderr(&m);
    assert!(
        text.contains("`m` is ambiguous") && text.contains("`10min`"),
        "{text}"
    );
    assert!(m.stdout.is_empty(), "it ran: {}", describe(&m));
    let negative = run("-5s");
    assert_eq!(negative.status.code(), Some(2), "{}", describe(&negative));
    let text = stderr(&negative);
    assert!(text.contains("a duration cannot be negative"), "{text}");
    assert!(!text.contains("-- -5"), "clap's tip: {text}");
    let unknown = run("5 fortnights");
    assert_eq!(unknown.status.code(), Some(2), "{}", describe(&unknown));
    assert!(
        stderr(&unknown).contains("unknown unit `fortnights`"),
        "{}",
        describe(&unknown)
    );
}

fn json_of(out: &std::process::Output) -> Value {
    serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("stdout is not JSON ({e}): {}", describe(out)))
}

/// A broken file with `--json`: exit 1 and the diagnostics as data, located where the text
/// says (line 4, the column of `visoin`).
#[test]
fn check_json_reports_load_errors_as_json() {
    let text = r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" period="16ms" />
  <entity xsi:type="Entity" id="ball" positionId="vision" />
  <entity xsi:type="Entity" id="puck" positionId="visoin" />
</application>
"#;
    let column = text.lines().nth(3).unwrap().find("visoin").unwrap() + 1;
    let file = TempFile::with("broken.xml", text);
    let out = easyrobots(
        ["check".as_ref(), file.path().as_os_str(), "--json".as_ref()] as [&std::ffi::OsStr; 3],
    );
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out));
    let v = json_of(&out);
    assert_eq!(v["error"]["kind"], "invalid", "{v}");
    let d = &v["error"]["diagnostics"][0];
    assert_eq!(d["line"], 4, "{v}");
    assert_eq!(d["column"], column as u64, "{v}");
    assert_eq!(d["file"], file.path().display().to_string(), "{v}");
    assert!(d["message"].as_str().unwrap().contains("visoin"), "{v}");
}

/// Usage and I/O errors are JSON too, with exit status 2, and nothing but JSON on stdout.
#[test]
fn json_errors_are_json_with_the_usual_exit_codes() {
    let chase = example("chase.xml");
    let missing = temp_path("missing.xml");
    let examples = root().join("examples");
    let cases: Vec<(Vec<&std::ffi::OsStr>, &str, &str)> = vec![
        (
            vec!["check".as_ref(), missing.as_os_str(), "--json".as_ref()],
            "io",
            "cannot read",
        ),
        (
            vec!["check".as_ref(), examples.as_os_str(), "--json".as_ref()],
            "usage",
            "is a directory",
        ),
        (
            vec![
                "wheels".as_ref(),
                chase.as_os_str(),
                "nobody".as_ref(),
                "1".as_ref(),
                "0".as_ref(),
                "0".as_ref(),
                "--json".as_ref(),
            ],
            "usage",
            "there is no robot \"nobody\"",
        ),
        (
            vec![
                "wheels".as_ref(),
                chase.as_os_str(),
                "striker".as_ref(),
                "NaN".as_ref(),
                "0".as_ref(),
                "0".as_ref(),
                "--json".as_ref(),
            ],
            "usage",
            "not a finite number",
        ),
        (
            vec![
                "wheels".as_ref(),
                chase.as_os_str(),
                "striker".as_ref(),
                "--json".as_ref(),
            ],
            "usage",
            "required arguments were not provided",
        ),
    ];
    for (args, kind, message) in cases {
        let out = easyrobots(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", describe(&out));
        let v = json_of(&out);
        assert_eq!(v["error"]["kind"], kind, "{args:?}: {v}");
        let got = v["error"]["message"].as_str().unwrap_or_default();
        assert!(got.contains(message), "{args:?}: {v}");
    }
    let ok = easyrobots(
        ["check".as_ref(), chase.as_os_str(), "--json".as_ref()] as [&std::ffi::OsStr; 3]
    );
    assert_eq!(ok.status.code(), Some(0), "{}", describe(&ok));
    let v = json_of(&ok);
    assert_eq!(v["ok"], true);
    assert!(v.get("error").is_none(), "{v}");
}

/// Nothing close to `zzz`: the error lists every valid id instead.
#[test]
fn unknown_ids_list_the_valid_ones_when_nothing_is_close() {
    let team = example("team.xml");
    let out = easyrobots([
        "sim".as_ref(),
        team.as_os_str(),
        "--activate".as_ref(),
        "zzz".as_ref(),
    ] as [&std::ffi::OsStr; 4]);
    assert_eq!(out.status.code(), Some(2), "{}", describe(&out));
    assert!(
        stderr(&out).contains("known behaviours: `attack`, `patrol`"),
        "{}",
        describe(&out)
    );
    assert!(out.stdout.is_empty(), "it ran: {}", describe(&out));
    let close = easyrobots([
        "sim".as_ref(),
        team.as_os_str(),
        "--activate".as_ref(),
        "atack".as_ref(),
    ] as [&std::ffi::OsStr; 4]);
    assert_eq!(close.status.code(), Some(2), "{}", describe(&close));
    assert!(
        stderr(&close).contains("did you mean `attack`?"),
        "{}",
        describe(&close)
    );
    let chase = example("chase.xml");
    for id in ["zzz", "ball"] {
        let out = easyrobots([
            "wheels".as_ref(),
            chase.as_os_str(),
            id.as_ref(),
            "1".as_ref(),
            "0".as_ref(),
            "0".as_ref(),
        ] as [&std::ffi::OsStr; 6]);
        assert_eq!(out.status.code(), Some(2), "{id}: {}", describe(&out));
        assert!(
            stderr(&out).contains("known robots: `striker`"),
            "{id}: {}",
            describe(&out)
        );
    }
}

#[test]
fn a_directory_given_as_file_says_so() {
    let dir = root().join("examples");
    let out = easyrobots(["check".as_ref(), dir.as_os_str()] as [&std::ffi::OsStr; 2]);
    assert_eq!(out.status.code(), Some(2), "{}", describe(&out));
    assert!(
        stderr(&out).contains("is a directory"),
        "{}",
        describe(&out)
    );
}

/// chase.xml's wheel 1 has β = 0 and α = 1.5707963 (not quite π/2): for 1 m/s forward its
/// speed is cos(−1.5707963)/(0.03·sin α) ≈ 9e-7 rad/s, which used to print as `0.000001`.
/// Wheel 2: cos(2.0943951 − 1.5707963)/0.03 = 28.8675 rad/s. (The file's 7-decimal values, not
/// π/2, on purpose.)
#[test]
#[allow(clippy::approx_constant)]
fn wheel_speeds_print_zero_not_noise() {
    let chase = example("chase.xml");
    let out = easyrobots([
        "wheels".as_ref(),
        chase.as_os_str(),
        "striker".as_ref(),
        "1".as_ref(),
        "0".as_ref(),
        "0".as_ref(),
    ] as [&std::ffi::OsStr; 6]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    let text = stdout(&out);
    let row = |wheel: &str| -> Vec<f64> {
        let line = text
            .lines()
            .find(|l| l.split_whitespace().next() == Some(wheel))
            .unwrap_or_else(|| panic!("no wheel {wheel} in\n{text}"));
        line.split_whitespace()
            .skip(1)
            .map(|x| x.parse().unwrap())
            .collect()
    };
    let wheel1 = text
        .lines()
        .find(|l| l.trim_start().starts_with("1 "))
        .unwrap();
    assert_eq!(
        wheel1.split_whitespace().collect::<Vec<_>>(),
        ["1", "0", "0"],
        "{text}"
    );
    let want = (2.0943951f64 - 1.5707963).cos() / 0.03;
    for got in row("2") {
        assert!((got - want).abs() < 5e-4, "{got} vs {want}\n{text}");
    }
    assert!(!text.contains("0.000001") && !text.contains("e-"), "{text}");
    assert!(text.contains("scale: 1\n"), "{text}");
}

/// Numbers in the summary carry no float noise, and a short run's wall time is not `0.000 s`.
#[test]
fn the_sim_summary_prints_human_numbers() {
    let file = TempFile::with("tiny.xml", TINY);
    let out = easyrobots([
        "sim".as_ref(),
        file.path().as_os_str(),
        "--for".as_ref(),
        "0.1s".as_ref(),
    ] as [&std::ffi::OsStr; 4]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    let text = stdout(&out);
    let first = text.lines().next().unwrap();
    let wall = first
        .strip_prefix("simulated 100 ms in ")
        .and_then(|rest| rest.split(" of wall time").next())
        .unwrap_or_else(|| panic!("{first}"));
    let (number, unit) = wall.split_once(' ').unwrap_or_else(|| panic!("{first}"));
    assert!(["ns", "µs", "ms", "s"].contains(&unit), "{first}");
    assert!(number.parse::<f64>().unwrap() > 0.0, "{first}");
    for token in text.split(|c: char| !(c.is_ascii_digit() || c == '.')) {
        if let Some((_, decimals)) = token.split_once('.') {
            assert!(decimals.len() <= 3, "{token:?} in\n{text}");
        }
    }
}

/// 5000 robots, all fed by one sensor and controlled by one behaviour: the lists are
/// shortened to the first seven, an ellipsis, the last and a count, and the robot section to
/// 50 rows and a line that says how many more there are.
#[test]
fn check_summaries_shorten_long_lists() {
    let mut xml = String::from(
        r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" period="16ms" />
"#,
    );
    for i in 0..5000 {
        xml.push_str(&format!(
            "  <entity xsi:type=\"AbstractRobot\" id=\"r{i}\" positionId=\"vision\" />\n"
        ));
    }
    xml.push_str("  <strategy xsi:type=\"Strategy\" id=\"hold\">\n");
    for i in 0..5000 {
        xml.push_str(&format!("    <controlledRobot>r{i}</controlledRobot>\n"));
    }
    xml.push_str("  </strategy>\n</application>\n");
    let file = TempFile::with("many.xml", &xml);
    let out = easyrobots(["check".as_ref(), file.path().as_os_str()] as [&std::ffi::OsStr; 2]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    let text = stdout(&out);
    let short = "r0, r1, r2, r3, r4, r5, r6, … r4999";
    assert!(
        text.contains(&format!("controls {short} (5000 robots)")),
        "{text:.3000}"
    );
    assert!(
        text.contains(&format!("feeds {short} (5000 entities)")),
        "{text:.3000}"
    );
    assert!(
        text.contains("  … 4950 more (5000 robots in all"),
        "{text:.3000}"
    );
    assert!(text.lines().count() < 80, "{} lines", text.lines().count());
}

/// Clap's "For more information, try '--help'." went into `message` for a bad number and into
/// `help` for a missing argument. The message is clap's error sentence alone, every time; the
/// tip, the usage and the pointer to `--help` are the help.
#[test]
fn json_usage_errors_give_clap_s_sentence_alone_as_the_message() {
    let chase = example("chase.xml");
    let chase = chase.to_str().expect("a UTF-8 path");
    let more = "For more information, try '--help'.";
    let cases: [(&[&str], &str, &[&str]); 3] = [
        (
            &["wheels", chase, "striker", "x", "0", "0", "--json"],
            "invalid value 'x' for '<VX>': \"x\" is not a number",
            &[more],
        ),
        (
            &["wheels", chase, "striker", "--json"],
            "the following required arguments were not provided: <VX> <VY> <OMEGA>",
            &["Usage: easyrobots wheels", more],
        ),
        (
            &["check", "--frobnicate", "--json"],
            "unexpected argument '--frobnicate' found",
            &["tip: ", "Usage: easyrobots check", more],
        ),
    ];
    for (args, message, help) in cases {
        let out = easyrobots(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", describe(&out));
        let v = json_of(&out);
        assert_eq!(v["error"]["message"], message, "{args:?}: {v}");
        let got = v["error"]["help"].as_str().unwrap_or_default();
        for h in help {
            assert!(got.contains(h), "{args:?}: no {h:?} in the help: {v}");
        }
        assert!(got.ends_with(more), "{args:?}: {v}");
    }
}

/// A period under the runtime's 1 ms (crates/runtime's MIN_PERIOD, which fusions and
/// predictors share, and the simulated cameras' own) was summarised as "every 30 µs" with no
/// word that it runs every 1 ms; and `--json` said `0.030000000000000002`.
#[test]
fn check_shows_the_period_that_runs_and_json_periods_carry_no_float_noise() {
    let xml = r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="fastcam" period="30us" />
  <sensor xsi:type="GlobalPositionSensor" id="cam" period="16ms" />
  <sensor xsi:type="PredictionSensor" id="guess" period="250us" managedEntityId="a" referenceSensorId="fastcam" />
  <entity xsi:type="AbstractRobot" id="a" positionId="fastcam" />
  <entity xsi:type="AbstractRobot" id="b" positionId="cam" />
  <strategy xsi:type="Strategy" id="quick" period="30us"><controlledRobot>a</controlledRobot></strategy>
  <strategy xsi:type="Strategy" id="calm" period="16ms"><controlledRobot>b</controlledRobot></strategy>
</application>
"#;
    let file = TempFile::with("periods.xml", xml);
    let out = easyrobots(["check".as_ref(), file.path().as_os_str()] as [&std::ffi::OsStr; 2]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    let text = stdout(&out);
    let line = |id: &str| {
        text.lines()
            .find(|l| l.split_whitespace().next() == Some(id))
            .unwrap_or_else(|| panic!("no {id} in\n{text}"))
            .to_owned()
    };
    for (id, says) in [
        ("fastcam", "every 30 µs → runs every 1 ms"),
        ("guess", "every 250 µs → runs every 1 ms"),
        ("quick", "every 30 µs → runs every 1 ms"),
        ("cam", "every 16 ms,"),
        ("calm", "every 16 ms,"),
    ] {
        assert!(line(id).contains(says), "{id}: {}", line(id));
    }
    assert!(
        !line("cam").contains('→') && !line("calm").contains('→'),
        "{text}"
    );

    let out = easyrobots(
        ["check".as_ref(), file.path().as_os_str(), "--json".as_ref()] as [&std::ffi::OsStr; 3],
    );
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    let raw = stdout(&out);
    // 30 µs is 0.03 ms, printed as such: no binary noise in the document's text.
    assert!(!raw.contains("00000"), "float noise in\n{raw}");
    let v = json_of(&out);
    let summary = &v["summary"];
    let find = |list: &str, id: &str| {
        summary[list]
            .as_array()
            .and_then(|a| a.iter().find(|x| x["id"] == id))
            .unwrap_or_else(|| panic!("no {id} in {list}: {v}"))
            .clone()
    };
    for (list, id, period, effective) in [
        ("sensors", "fastcam", 0.03, 1.0),
        ("sensors", "cam", 16.0, 16.0),
        ("sensors", "guess", 0.25, 1.0),
        ("behaviours", "quick", 0.03, 1.0),
        ("behaviours", "calm", 16.0, 16.0),
    ] {
        let x = find(list, id);
        assert_eq!(x["period_ms"].as_f64(), Some(period), "{id}: {x}");
        assert_eq!(
            x["effective_period_ms"].as_f64(),
            Some(effective),
            "{id}: {x}"
        );
    }
}

/// A 200,000-character robot id made `check` and `sim` print lines of 200 KB. Text output
/// shortens it in the middle (its first 32 characters, an ellipsis, its last 15: 48 in all),
/// JSON keeps it whole, and the other ids are padded to the widest one shown (`vision`), not
/// to a fixed 24 columns.
#[test]
fn long_ids_are_shortened_in_text_output_and_whole_in_json() {
    let long = format!("robot-{}-end-of-id-7", "x".repeat(200_000));
    let chars: Vec<char> = long.chars().collect();
    let shown: String = chars[..32]
        .iter()
        .chain(['…'].iter())
        .chain(chars[chars.len() - 15..].iter())
        .collect();
    assert_eq!(shown.chars().count(), 48);
    let xml = format!(
        r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" period="16ms" />
  <entity xsi:type="Entity" id="ball" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="{long}" positionId="vision" />
  <strategy xsi:type="PotentialFieldsStrategy" id="go">
    <controlledRobot>{long}</controlledRobot>
    <field xsi:type="FieldCircle" minWidth="0.2" maxWidth="10" powStart="-1" powEnd="-1">
      <dot><id>ball</id></dot>
    </field>
  </strategy>
  <simulation seed="1">
    <place entity="{long}" x="-2" y="-1" />
    <place entity="ball" x="1" y="1" />
  </simulation>
</application>
"#
    );
    let file = TempFile::with("long-id.xml", &xml);
    let path = file.path().as_os_str();
    // (An id this long cannot be an argument: Linux takes at most 128 KiB of one.)
    let unknown = easyrobots([
        "wheels".as_ref(),
        path,
        "robot-x".as_ref(),
        "1".as_ref(),
        "0".as_ref(),
        "0".as_ref(),
    ] as [&std::ffi::OsStr; 6]);
    let runs = [
        (
            "check",
            easyrobots(["check".as_ref(), path] as [&std::ffi::OsStr; 2]),
            0,
        ),
        (
            "sim",
            easyrobots(
                ["sim".as_ref(), path, "--for".as_ref(), "0.1s".as_ref()] as [&std::ffi::OsStr; 4]
            ),
            0,
        ),
        ("wheels, unknown robot", unknown, 2),
    ];
    for (what, out, status) in &runs {
        assert_eq!(
            out.status.code(),
            Some(*status),
            "{what}: {:.2000}",
            describe(out)
        );
        for line in stdout(out).lines().chain(stderr(out).lines()) {
            assert!(
                line.chars().count() < 200,
                "{what}: a line of {} chars",
                line.len()
            );
        }
    }
    let check = stdout(&runs[0].1);
    assert!(
        check.contains(&format!("  {shown}  omnidirectional"))
            || check.contains(&format!("  {shown}  holonomic")),
        "{check}"
    );
    assert!(check.contains(&format!("controls {shown}")), "{check}");
    assert!(check.contains(&format!("feeds ball, {shown}")), "{check}");
    // "vision" (6 characters) is the widest id that is padded: ball gets two spaces of it.
    assert!(check.contains("\n  ball    tracked object"), "{check}");
    assert!(
        check.contains("\n  go      PotentialFieldsStrategy"),
        "{check}"
    );
    let sim = stdout(&runs[1].1);
    assert!(sim.contains(&format!("  {shown}  travelled")), "{sim}");
    assert!(
        stderr(&runs[2].1).contains(&format!("`{shown}`")),
        "{}",
        stderr(&runs[2].1)
    );

    let json = easyrobots(["check".as_ref(), path, "--json".as_ref()] as [&std::ffi::OsStr; 3]);
    let v = json_of(&json);
    assert_eq!(v["summary"]["entities"][1]["id"], long.as_str());
    assert_eq!(v["summary"]["behaviours"][0]["controls"][0], long.as_str());
}

/// A script with a syntax error on line 2, run without `--activate`: the run is refused
/// (status 1, naming the behaviour and the script's line), not reported as a success whose
/// robot never moved.
#[test]
fn sim_refuses_a_behaviour_that_cannot_be_built_even_without_activate() {
    let dir = temp_path("broken-script");
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    std::fs::write(
        dir.join("broken.lua"),
        "function speeds(positions, speeds)\n  local x = = 3\nend\n",
    )
    .expect("write the script");
    let xml = r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" period="16ms" />
  <entity xsi:type="OmnidirectionalRobot" id="rover" positionId="vision">
    <wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
  </entity>
  <strategy xsi:type="ScriptStrategy" id="broken" filePath="broken.lua">
    <controlledRobot>rover</controlledRobot>
  </strategy>
</application>
"#;
    let file = dir.join("app.xml");
    std::fs::write(&file, xml).expect("write the application");
    let out = easyrobots([
        "sim".as_ref(),
        file.as_os_str(),
        "--for".as_ref(),
        "1s".as_ref(),
    ] as [&std::ffi::OsStr; 4]);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("cannot activate \"broken\": ") && err.contains("broken.lua:2: syntax error"),
        "{}",
        describe(&out)
    );
}

/// The first line of `--help` says what the program is for: every job it has, the real runs
/// included, not only what the first release did.
#[test]
fn help_says_the_program_also_runs_real_robots() {
    let out = easyrobots(["--help"]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    let first = String::from_utf8_lossy(&out.stdout)
        .lines()
        .next()
        .unwrap_or_default()
        .to_owned();
    assert_eq!(
        first,
        "Control teams of mobile robots from one application file: check it, compute wheel \
         speeds, simulate it, run it on real robots."
    );
}

/// A trace piped to a reader that stops reading (`--trace /dev/stdout | head`) ends the run as
/// stdout would: status 0, no error about a broken pipe.
#[test]
fn a_trace_to_a_reader_that_went_away_is_no_error() {
    use std::io::BufRead;
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_easyrobots"))
        .args([
            "sim",
            "examples/chase.xml",
            "--for",
            "30s",
            "--trace",
            "/dev/stdout",
        ])
        .current_dir(root())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    std::io::BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.starts_with("{\"t\":0.0"), "{first}");
    // The reader is gone now; the rest of the trace meets a closed pipe.
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(!stderr.contains("Broken pipe"), "{stderr}");
}
