//! Each file in `examples/` does what the README's table says it does, run as a user runs it:
//! `easyrobots sim FILE --for … --trace …` with no `--activate` (every behaviour on), judged
//! from the trace's ground truth.

use std::collections::BTreeMap;

use serde_json::Value;

use crate::util::*;

/// One trace frame: time and the true poses.
struct Frame {
    t: f64,
    truth: BTreeMap<String, [f64; 3]>,
    active: Vec<String>,
}

/// Runs an example through the binary for `seconds` and returns its trace.
fn run_example(name: &str, seconds: u32) -> Vec<Frame> {
    run_file(&format!("examples/{name}"), seconds)
}

/// Runs an application file (relative to the repository root, or absolute) through the binary.
fn run_file(file: &str, seconds: u32) -> Vec<Frame> {
    let trace = TempFile::new("trace.jsonl");
    let out = easyrobots([
        "sim".to_owned(),
        file.to_owned(),
        "--for".to_owned(),
        format!("{seconds}s"),
        "--trace".to_owned(),
        trace.path().display().to_string(),
    ]);
    assert!(out.status.success(), "{}", describe(&out));
    let text = std::fs::read_to_string(trace.path()).expect("the trace was written");
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Value = serde_json::from_str(l).expect("each trace line is JSON");
            let truth = v["truth"]
                .as_object()
                .expect("truth")
                .iter()
                .map(|(id, p)| {
                    let p: Vec<f64> = p
                        .as_array()
                        .expect("a pose")
                        .iter()
                        .map(|x| x.as_f64().expect("a number"))
                        .collect();
                    (id.clone(), [p[0], p[1], p[2]])
                })
                .collect();
            let active = v["active"]
                .as_array()
                .map(|a| {
                    a.iter()
                        .filter_map(|s| s.as_str().map(str::to_owned))
                        .collect()
                })
                .unwrap_or_default();
            Frame {
                t: v["t"].as_f64().expect("t"),
                truth,
                active,
            }
        })
        .collect()
}

fn at(frames: &[Frame], id: &str, i: usize) -> [f64; 3] {
    frames[i].truth[id]
}

fn d2(a: [f64; 3], (x, y): (f64, f64)) -> f64 {
    (a[0] - x).hypot(a[1] - y)
}

/// The indices (in order, repeats collapsed) of the points that `id` came within `eps` of.
fn visits(frames: &[Frame], id: &str, points: &[(f64, f64)], eps: f64) -> Vec<usize> {
    let mut seq: Vec<usize> = Vec::new();
    for f in frames {
        let p = f.truth[id];
        if let Some(k) = points.iter().position(|&q| d2(p, q) < eps) {
            if seq.last() != Some(&k) {
                seq.push(k);
            }
        }
    }
    seq
}

/// Path length of an entity over the whole run.
fn travelled(frames: &[Frame], id: &str) -> f64 {
    frames
        .windows(2)
        .map(|w| d2(w[1].truth[id], (w[0].truth[id][0], w[0].truth[id][1])))
        .sum()
}

/// Distance from a point to the nearest wall of the 9 m × 6 m field.
fn to_wall(p: [f64; 3]) -> f64 {
    (4.5 - p[0].abs()).min(3.0 - p[1].abs())
}

#[test]
fn chase_the_kicked_ball_bounces_off_the_walls_and_the_walls_hold_the_striker_back() {
    let frames = run_example("chase.xml", 20);
    let last = frames.len() - 1;
    // The ball moves: kicked at (1.5, 1.2) m/s it rolls metres, touching walls on the way
    // (ball radius 0.0215 m), and comes to rest.
    assert!(travelled(&frames, "ball") > 2.0, "the ball hardly moved");
    let ball_wall = frames
        .iter()
        .map(|f| to_wall(f.truth["ball"]))
        .fold(f64::INFINITY, f64::min);
    assert!(
        ball_wall < 0.03,
        "the ball never reached a wall: {ball_wall} m"
    );
    let ball_end = at(&frames, "ball", last);
    let one_before = frames
        .iter()
        .position(|f| f.t >= frames[last].t - 1.0)
        .unwrap();
    let settled = d2(ball_end, {
        let p = at(&frames, "ball", one_before);
        (p[0], p[1])
    });
    assert!(
        settled < 0.01,
        "the ball still rolls: {settled} m in the last second"
    );
    // The striker follows it there and never touches a wall (robot radius 0.09 m) …
    let striker_end = at(&frames, "striker", last);
    let held = d2(striker_end, (ball_end[0], ball_end[1]));
    assert!(held < 0.4, "the striker did not reach the ball: {held} m");
    let striker_wall = frames
        .iter()
        .map(|f| to_wall(f.truth["striker"]))
        .fold(f64::INFINITY, f64::min);
    assert!(
        striker_wall > 0.09,
        "the striker hit a wall: {striker_wall} m"
    );

    // … because the walls' fields push it back: the same file without them lets it go right
    // up to the ball (the attraction stops 0.15 m from its centre) and closer to the wall.
    let xml = std::fs::read_to_string(example("chase.xml")).expect("read chase.xml");
    let mut without = String::new();
    let mut skipping = false;
    for line in xml.lines() {
        if line.contains("FieldSemiPlane") {
            skipping = true;
        }
        if !skipping {
            without.push_str(line);
            without.push('\n');
        }
        if skipping && line.contains("</field>") {
            skipping = false;
        }
    }
    assert!(!without.contains("FieldSemiPlane") && without.contains("FieldCircle"));
    let file = TempFile::with("chase-without-walls.xml", &without);
    let free = run_file(&file.path().display().to_string(), 20);
    let free_last = free.len() - 1;
    let free_ball = at(&free, "ball", free_last);
    let free_held = d2(
        at(&free, "striker", free_last),
        (free_ball[0], free_ball[1]),
    );
    assert!(
        free_held < 0.17,
        "without walls it reaches the ball: {free_held} m"
    );
    assert!(
        held > free_held + 0.05,
        "the walls held it back: {held} m with them, {free_held} m without"
    );
    let free_wall = free
        .iter()
        .map(|f| to_wall(f.truth["striker"]))
        .fold(f64::INFINITY, f64::min);
    assert!(
        free_wall < striker_wall - 0.05,
        "without the walls' fields it goes closer to the wall: {free_wall} vs {striker_wall} m"
    );
}

#[test]
fn team_attackers_go_for_the_ball_while_the_defenders_patrol_their_half() {
    let frames = run_example("team.xml", 40);
    let last = frames.len() - 1;
    assert!(
        frames[last].active.iter().any(|a| a == "attack")
            && frames[last].active.iter().any(|a| a == "patrol"),
        "both behaviours run by default: {:?}",
        frames[last].active
    );
    // Attackers: each ends closer to the ball than it started, and at least one reaches it.
    let ball = |i| {
        let b = at(&frames, "ball", i);
        (b[0], b[1])
    };
    let mut closest = f64::INFINITY;
    for a in ["attacker1", "attacker2", "attacker3"] {
        let start = d2(at(&frames, a, 0), ball(0));
        let end = d2(at(&frames, a, last), ball(last));
        assert!(
            end < start,
            "{a} got no closer to the ball: {start} -> {end}"
        );
        closest = closest.min(end);
    }
    assert!(closest < 0.35, "no attacker reached the ball: {closest} m");
    // Defenders: the patrol loop's corners (examples/team.xml); every defender goes round it,
    // visiting each corner, and stays in its own half (x < 0).
    let corners = [(-3.5, -1.5), (-1.5, -1.5), (-1.5, 1.5), (-3.5, 1.5)];
    for d in ["defender1", "defender2", "defender3"] {
        let seq = visits(&frames, d, &corners, 0.15);
        let mut seen = seq.clone();
        seen.sort();
        seen.dedup();
        assert_eq!(seen.len(), 4, "{d} visited corners {seq:?}");
        assert!(travelled(&frames, d) > 8.0, "{d} hardly moved");
        let max_x = frames
            .iter()
            .map(|f| f.truth[d][0])
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(max_x < 0.0, "{d} left its half: x = {max_x}");
    }
}

#[test]
fn square_tour_goes_round_the_square_twice_and_stops_on_the_last_corner() {
    let frames = run_example("square-tour.xml", 30);
    let corners = [(1.0, -1.0), (1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0)];
    let seq = visits(&frames, "rover", &corners, 0.08);
    // It starts on the last corner (index 3), then tours 0 1 2 3 twice.
    assert_eq!(seq, vec![3, 0, 1, 2, 3, 0, 1, 2, 3], "corners in order");
    let last = frames.len() - 1;
    let end = at(&frames, "rover", last);
    assert!(d2(end, (-1.0, -1.0)) < 0.08, "ends at {end:?}");
    // Stopped: it has not moved over the last five seconds.
    let five_before = frames
        .iter()
        .position(|f| f.t >= frames[last].t - 5.0)
        .unwrap();
    let moved = d2(end, {
        let p = at(&frames, "rover", five_before);
        (p[0], p[1])
    });
    assert!(moved < 0.01, "still moving: {moved} m in the last 5 s");
}

#[test]
fn differential_robot_facing_away_turns_round_and_reaches_both_waypoints() {
    let frames = run_example("differential.xml", 30);
    let start = at(&frames, "tank", 0);
    // Facing -x at the start: the first waypoint (2, 1) is behind it.
    assert!(
        start[2].cos() < -0.99,
        "starts facing away: θ = {}",
        start[2]
    );
    let seq = visits(&frames, "tank", &[(2.0, 1.0), (2.0, -1.5)], 0.08);
    assert_eq!(seq, vec![0, 1], "waypoints in order");
    // A differential robot never moves sideways: between frames its displacement is along its
    // heading (within the noise of a curved arc).
    for w in frames.windows(2) {
        let (a, b) = (w[0].truth["tank"], w[1].truth["tank"]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let sideways = -dx * a[2].sin() + dy * a[2].cos();
        assert!(sideways.abs() < 2e-3, "slid sideways by {sideways} m");
    }
}

#[test]
fn mecanum_robot_slides_round_its_square_without_turning() {
    let frames = run_example("mecanum.xml", 20);
    let corners = [(1.5, 0.0), (1.5, 1.5), (0.0, 1.5), (0.0, 0.0)];
    let seq = visits(&frames, "mecanum", &corners, 0.08);
    assert_eq!(seq, vec![3, 0, 1, 2, 3], "corners in order");
    let worst_turn = frames
        .iter()
        .map(|f| f.truth["mecanum"][2].abs())
        .fold(0.0, f64::max);
    assert!(
        worst_turn < 0.05,
        "a slide keeps the heading: turned {worst_turn} rad"
    );
}

#[test]
fn grsim_robot_drives_to_its_point_and_stops_there() {
    // In `sim` the GrSimController is replaced by the built-in simulator; the robot, with
    // grSim's wheel geometry, must still reach (1, 0.5) from (-2, -1) and stay.
    let frames = run_example("grsim.xml", 10);
    let last = frames.len() - 1;
    let end = at(&frames, "blue0", last);
    assert!(
        d2(end, (1.0, 0.5)) < 0.05,
        "ends at {end:?}, not by (1, 0.5)"
    );
    assert!(d2(at(&frames, "blue0", 0), (1.0, 0.5)) > 3.0);
    // Stopped: the last second moves it less than a centimetre.
    let second_before = frames
        .iter()
        .position(|f| f.t >= frames[last].t - 1.0)
        .unwrap();
    let moved = d2(at(&frames, "blue0", second_before), (end[0], end[1]));
    assert!(moved < 0.01, "still moving: {moved} m in the last second");
    assert_eq!(frames[last].active, ["toPoint"]);
}

#[test]
fn java_striker_drives_at_the_ball_and_turns_to_face_it() {
    // JavaStrategy (examples/java/Striker.java) in a child JVM, in the simulator.
    let frames = run_example("java/striker.xml", 10);
    let last = frames.len() - 1;
    let (s, b) = (at(&frames, "striker", last), at(&frames, "ball", last));
    let d = d2(s, (b[0], b[1]));
    assert!(d < 0.2, "ends {d} m from the ball");
    let facing = (b[1] - s[1]).atan2(b[0] - s[0]);
    assert!((s[2] - facing).abs() < 0.1, "heading {} vs {facing}", s[2]);
    assert!(d2(at(&frames, "striker", 0), (b[0], b[1])) > 1.0);
    assert_eq!(frames[last].active, ["strike"]);
}

#[test]
fn script_chase_reaches_the_ball_round_the_cones() {
    // ScriptStrategy (examples/script/chase.lua): stop 0.15 m from the ball's centre, and
    // never touch a cone (0.1 m obstacles; the robot's disc is 0.09 m).
    let frames = run_example("script/chase.xml", 10);
    let last = frames.len() - 1;
    let b = at(&frames, "ball", last);
    let d = d2(at(&frames, "striker", last), (b[0], b[1]));
    assert!((d - 0.15).abs() < 0.03, "ends {d} m from the ball");
    for cone in ["cone1", "cone2"] {
        let closest = frames
            .iter()
            .enumerate()
            .map(|(i, _)| {
                let c = at(&frames, cone, i);
                d2(at(&frames, "striker", i), (c[0], c[1]))
            })
            .fold(f64::MAX, f64::min);
        assert!(closest > 0.19, "came within {closest} m of {cone}");
    }
}
