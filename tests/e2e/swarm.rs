//! The simulator at swarm scale, as a user meets it: batches of seeds as CSV, ideal vision,
//! aggregated summaries, byte-identical traces of thousands of robots, and the swarm example.

use std::collections::HashMap;
use std::fmt::Write as _;

use serde_json::Value;

use crate::util::*;

/// `side × side` holonomic robots `pitch` metres apart, centred, all under one uniform field
/// of `vx` m/s along +X; vision every 20 ms, behaviour every 20 ms; a field with 3 m to spare.
fn grid_file(side: usize, pitch: f64, vx: f64) -> String {
    let n = side * side;
    let half = (side - 1) as f64 * pitch / 2.0;
    let mut x = String::from(
        r#"<application name="grid" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" period="20ms" />
"#,
    );
    for i in 0..n {
        let _ = writeln!(
            x,
            r#"  <entity xsi:type="AbstractRobot" id="r{i}" positionId="vision" />"#
        );
    }
    x.push_str(r#"  <strategy xsi:type="PotentialFieldsStrategy" id="go" period="20ms">"#);
    for i in 0..n {
        let _ = write!(x, "<controlledRobot>r{i}</controlledRobot>");
    }
    let _ = writeln!(
        x,
        r#"<field xsi:type="FieldUniform" vX="{vx}" vY="0" /></strategy>"#
    );
    let size = 2.0 * half + 6.0;
    let _ = writeln!(
        x,
        r#"  <simulation seed="4" fieldLength="{size}" fieldWidth="{size}">"#
    );
    for i in 0..n {
        let (r, c) = (i / side, i % side);
        let _ = writeln!(
            x,
            r#"    <place entity="r{i}" x="{}" y="{}" />"#,
            c as f64 * pitch - half,
            r as f64 * pitch - half
        );
    }
    x.push_str("  </simulation>\n</application>\n");
    x
}

/// A CSV's header and rows, split on commas (these files have no quoted fields).
fn csv(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut lines = text.lines();
    let header = lines
        .next()
        .expect("a header")
        .split(',')
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

fn cell(header: &[String], row: &[String], name: &str) -> f64 {
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    row[i]
        .parse()
        .unwrap_or_else(|_| panic!("{name} = {:?}", row[i]))
}

fn stdout(args: &[&str]) -> String {
    let out = easyrobots(args);
    assert!(out.status.success(), "{}", describe(&out));
    String::from_utf8(out.stdout).expect("UTF-8")
}

#[test]
fn a_batch_writes_a_row_per_run_with_the_distance_a_known_speed_gives() {
    // One robot at the origin under 0.5 m/s along +X for 2 s, ideal vision: 1 m, ending at
    // (1, 0), heading 0; the behaviour ticks at 0, 20, …, 2000 ms: 101 times.
    let file = TempFile::with("one.xml", &grid_file(1, 1.0, 0.5));
    let path = file.path().to_str().unwrap();
    let text = stdout(&[
        "sim", path, "--for", "2s", "--ideal", "--runs", "3", "--seed", "7",
    ]);
    let (header, rows) = csv(&text);
    assert_eq!(
        header,
        [
            "run",
            "seed",
            "simulated_s",
            "steps",
            "r0.distance_m",
            "r0.x_m",
            "r0.y_m",
            "r0.theta_rad",
            "go.ticks",
            "go.failures",
            "wall_s"
        ]
    );
    assert_eq!(rows.len(), 3);
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), header.len());
        let c = |name| cell(&header, row, name);
        assert_eq!((c("run"), c("seed")), (k as f64, 7.0 + k as f64));
        assert_eq!((c("simulated_s"), c("steps")), (2.0, 100.0));
        // rapier keeps f32: a micrometre per step at most.
        assert!((c("r0.distance_m") - 1.0).abs() < 1e-4, "{row:?}");
        assert!(
            (c("r0.x_m") - 1.0).abs() < 1e-4 && c("r0.y_m").abs() < 1e-6,
            "{row:?}"
        );
        assert_eq!((c("go.ticks"), c("go.failures")), (101.0, 0.0));
        assert!(c("wall_s") > 0.0);
    }
    // The same rows to a file with --csv.
    let out = TempFile::new("runs.csv");
    let quiet = stdout(&[
        "sim",
        path,
        "--for",
        "2s",
        "--ideal",
        "--runs",
        "3",
        "--seed",
        "7",
        "--csv",
        out.path().to_str().unwrap(),
    ]);
    assert_eq!(quiet, "");
    let written = std::fs::read_to_string(out.path()).unwrap();
    let without_wall = |t: &str| -> Vec<String> {
        t.lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_owned())
            .collect()
    };
    assert_eq!(without_wall(&written), without_wall(&text));
}

#[test]
fn batch_rows_are_the_same_one_at_a_time_and_in_parallel() {
    let run = |jobs: &str| {
        let text = stdout(&[
            "sim",
            "examples/swarm.xml",
            "--for",
            "1s",
            "--runs",
            "4",
            "--jobs",
            jobs,
        ]);
        let rows: Vec<String> = text
            .lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_owned())
            .collect();
        rows
    };
    let (one, two) = (run("1"), run("2"));
    assert_eq!(one.len(), 5);
    assert_eq!(one, two);
    // And the seeds differ: vision noise moves the robots differently.
    let poses = |row: &str| row.split(',').skip(4).collect::<Vec<_>>().join(",");
    assert_ne!(poses(&one[1]), poses(&one[2]));
}

#[test]
fn a_batch_refuses_what_it_cannot_honour() {
    for (args, says) in [
        (vec!["--runs", "0"], "--runs must be at least 1"),
        (
            vec!["--runs", "2", "--jobs", "0"],
            "--jobs must be at least 1",
        ),
        (
            vec!["--runs", "2", "--trace", "t.jsonl"],
            "--trace cannot be used with --runs",
        ),
        (
            vec!["--runs", "2", "--plot", "p.svg"],
            "--plot cannot be used with --runs",
        ),
        (vec!["--jobs", "2"], "--runs <N>"),
        (vec!["--runs", "many"], "invalid value 'many'"),
    ] {
        let mut all = vec!["sim", "examples/team.xml"];
        all.extend(&args);
        let out = easyrobots(&all);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", describe(&out));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}: nothing on stdout");
    }
    // A missing file is the same I/O error as for one run.
    let out = easyrobots(["sim", "no/such.xml", "--runs", "2"]);
    assert_eq!(out.status.code(), Some(2), "{}", describe(&out));
}

#[test]
fn the_same_seed_gives_the_same_trace_bytes_at_2000_robots() {
    // 45 × 45 = 2,025 robots with the default vision noise, 0.3 s.
    let file = TempFile::with("grid.xml", &grid_file(45, 0.5, 0.3));
    let trace = |name| {
        let t = TempFile::new(name);
        stdout(&[
            "sim",
            file.path().to_str().unwrap(),
            "--for",
            "0.3s",
            "--trace",
            t.path().to_str().unwrap(),
        ]);
        std::fs::read(t.path()).unwrap()
    };
    let (a, b) = (trace("a.jsonl"), trace("b.jsonl"));
    assert!(a == b, "two runs of the same file and seed differ");
    let last: Value = serde_json::from_slice(a.split(|&c| c == b'\n').nth(15).unwrap()).unwrap();
    assert_eq!(last["truth"].as_object().unwrap().len(), 2025);
    assert_eq!(last["commanded"].as_object().unwrap().len(), 2025);
    // The parallel path: run 0 of a two-job batch is the lone run of the same seed.
    let batch = |runs: &str, jobs: &str| {
        let text = stdout(&[
            "sim",
            file.path().to_str().unwrap(),
            "--for",
            "0.3s",
            "--runs",
            runs,
            "--jobs",
            jobs,
        ]);
        let row0 = text.lines().nth(1).unwrap();
        row0.rsplit_once(',').unwrap().0.to_owned()
    };
    assert_eq!(batch("2", "2"), batch("1", "1"));
}

#[test]
fn in_ideal_mode_the_trace_believes_the_truth() {
    let file = TempFile::with("g.xml", &grid_file(3, 1.0, 0.4));
    let mismatches = |ideal: bool| {
        let t = TempFile::new("ideal.jsonl");
        let p = t.path().to_str().unwrap().to_owned();
        let mut args = vec![
            "sim",
            file.path().to_str().unwrap(),
            "--for",
            "1s",
            "--trace",
            &p,
        ];
        if ideal {
            args.push("--ideal");
        }
        stdout(&args);
        let text = std::fs::read_to_string(t.path()).unwrap();
        let (mut same, mut differ) = (0, 0);
        for line in text.lines() {
            let v: Value = serde_json::from_str(line).unwrap();
            for (id, age) in v["age"].as_object().unwrap() {
                // A measurement taken at this very frame: the belief is that measurement.
                if age.as_f64() == Some(0.0) {
                    if v["believed"][id] == v["truth"][id] {
                        same += 1;
                    } else {
                        differ += 1;
                    }
                }
            }
        }
        (same, differ)
    };
    // Frames every 20 ms, vision every 20 ms: 51 fresh frames of 9 robots.
    assert_eq!(mismatches(true), (51 * 9, 0));
    // The file's realism (default noise 2 mm): no belief is exactly the truth.
    assert_eq!(mismatches(false), (0, 51 * 9));
}

#[test]
fn a_swarm_summary_gives_aggregates_not_a_line_per_robot() {
    // 8 × 8 robots 0.5 m apart around the origin, 0.5 m/s along +X for 1 s, ideal vision: every
    // robot travels 0.5 m; together 32 m; the centroid moves from (0, 0) to (0.5, 0); the
    // mean distance from it is the grid's mean distance from its centre.
    let file = TempFile::with("sum.xml", &grid_file(8, 0.5, 0.5));
    let text = stdout(&[
        "sim",
        file.path().to_str().unwrap(),
        "--for",
        "1s",
        "--ideal",
    ]);
    let spread: f64 = (0..64)
        .map(|i| {
            let (x, y) = ((i % 8) as f64 * 0.5 - 1.75, (i / 8) as f64 * 0.5 - 1.75);
            x.hypot(y)
        })
        .sum::<f64>()
        / 64.0;
    assert!(text.contains("robots (64 robots, aggregated):"), "{text}");
    assert!(
        text.contains("travelled      min 0.5 m, median 0.5 m, mean 0.5 m, max 0.5 m; 32 m in all"),
        "{text}"
    );
    let places = format!(
        "final places   x -1.25 … 2.25 m, y -1.75 … 1.75 m; centroid (0.5, 0), mean distance from it {} m",
        easyrobots_core::text::fixed(spread, 3)
    );
    assert!(text.contains(&places), "{places}\n{text}");
    assert!(text.contains("never moved    0 robots"), "{text}");
    assert!(!text.contains("  r0 "), "no line per robot: {text}");
    assert!(text.lines().count() < 15, "{text}");
}

#[test]
fn the_swarm_example_aggregates_around_its_beacon() {
    // Start places from the file; final ones from a one-run batch's CSV.
    let xml = std::fs::read_to_string(example("swarm.xml")).unwrap();
    let app = app(&xml);
    let starts: HashMap<String, (f64, f64)> = app
        .simulation
        .as_ref()
        .unwrap()
        .places
        .iter()
        .map(|p| {
            let pose = p.pose.unwrap();
            (app.entities[p.entity].id.clone(), (pose.x, pose.y))
        })
        .collect();
    assert_eq!(starts.len(), 300);
    let text = stdout(&["sim", "examples/swarm.xml", "--for", "20s", "--runs", "1"]);
    let (header, rows) = csv(&text);
    let ends: Vec<(f64, f64)> = (0..300)
        .map(|i| {
            let id = format!("bot{i:03}");
            (
                cell(&header, &rows[0], &format!("{id}.x_m")),
                cell(&header, &rows[0], &format!("{id}.y_m")),
            )
        })
        .collect();
    let mean = |pts: &mut dyn Iterator<Item = (f64, f64)>| {
        let v: Vec<f64> = pts.map(|p| p.0.hypot(p.1)).collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let before = mean(&mut starts.values().copied());
    let after = mean(&mut ends.iter().copied());
    // From about 5 m out to a packed disc: 300 discs of 0.09 m fill a 1.7 m radius at the
    // densest packing (√(300 × 0.09² / 0.9069) m), whose mean radius is 2/3 of it.
    assert!(before > 4.0, "{before}");
    assert!(after < 1.6, "{after}");
    // Nobody is left behind. Discs 0.18 m across touch at 0.18 m; the crowd's push (ideal
    // motors, two solver iterations) presses them up to about a centimetre into each other,
    // never more than 2 cm.
    assert!(ends.iter().all(|p| p.0.hypot(p.1) < 2.6), "{ends:?}");
    for (i, a) in ends.iter().enumerate() {
        for b in &ends[i + 1..] {
            assert!((a.0 - b.0).hypot(a.1 - b.1) > 0.16, "{a:?} {b:?}");
        }
    }
    assert_eq!(cell(&header, &rows[0], "aggregate.failures"), 0.0);
}

#[test]
fn a_behaviour_failing_in_a_batch_fails_it_after_every_row() {
    let dir = temp_path("batch-fail");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("boom.lua"),
        "function speeds(positions, speeds)\n  error(\"boom\")\nend\n",
    )
    .unwrap();
    let xml = r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" period="16ms" />
  <entity xsi:type="AbstractRobot" id="a" positionId="vision" />
  <entity xsi:type="AbstractRobot" id="b" positionId="vision" />
  <strategy xsi:type="ScriptStrategy" id="boom" filePath="boom.lua">
    <controlledRobot>a</controlledRobot>
  </strategy>
  <strategy xsi:type="PotentialFieldsStrategy" id="go">
    <controlledRobot>b</controlledRobot>
    <field xsi:type="FieldUniform" vX="0.2" vY="0" />
  </strategy>
</application>
"#;
    let file = dir.join("app.xml");
    std::fs::write(&file, xml).unwrap();
    let out = easyrobots(["sim", file.to_str().unwrap(), "--for", "1s", "--runs", "2"]);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    let (header, rows) = csv(&text);
    assert_eq!(rows.len(), 2, "every row is written: {text}");
    for row in &rows {
        assert_eq!(cell(&header, row, "boom.failures"), 1.0);
        assert_eq!(cell(&header, row, "go.failures"), 0.0);
        // The other behaviour ran on: 0.2 m/s for 1 s.
        assert!(
            (cell(&header, row, "b.distance_m") - 0.2).abs() < 0.01,
            "{row:?}"
        );
    }
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.starts_with(r#"error: 2 behaviours failed: "boom" in run 0 ("#)
            && err.contains(r#"boom.lua:2: boom), "boom" in run 1 ("#),
        "{err}"
    );
}

#[test]
fn a_csv_that_cannot_be_written_is_an_io_error() {
    for (to, says) in [
        ("/dev/full", "writing the CSV: No space left on device"),
        (
            "/proc/easyrobots/runs.csv",
            "cannot create the directory /proc/easyrobots",
        ),
    ] {
        let out = easyrobots([
            "sim",
            "examples/team.xml",
            "--for",
            "0.5s",
            "--runs",
            "2",
            "--csv",
            to,
        ]);
        assert_eq!(out.status.code(), Some(2), "{to}: {}", describe(&out));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says), "{to}: {err}");
    }
}

#[test]
fn a_trace_that_cannot_be_written_is_an_io_error() {
    // The trace is written by a thread of its own; its error still ends the command.
    let out = easyrobots([
        "sim",
        "examples/swarm.xml",
        "--for",
        "1s",
        "--trace",
        "/dev/full",
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", describe(&out));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("writing the trace: No space left on device"),
        "{err}"
    );
}
