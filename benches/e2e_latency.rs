//! End to end, across processes: from an SSL-Vision datagram leaving to the grSim command it
//! causes arriving, through a real `easyrobots run` (figures in docs/PERFORMANCE.md).
//!
//! The harness is the vision system and grSim at once. It writes an application of 12 robots
//! (blue 0–5 seen by camera 0 with the ball, yellow 0–5 by camera 1), all driven by one
//! potential field through a `GrSimController` in velocity mode, starts `easyrobots run` on it
//! and sends it SSL-Vision frames on loopback, one camera after the other. Frame k gives every
//! robot the heading θ_k, a value unique among the last 5,000 frames; a uniform field (+x at
//! 1 m/s) makes the body-frame command (cos θ, −sin θ), so each grSim datagram says which frame
//! it answers. Latency is from just before `send_to` of frame k to the arrival of the first
//! command datagram of that camera's team that shows θ_k.
//!
//! The floor is measured in the same run: every frame is also sent to a relay thread that
//! answers each datagram at once to a second receiver. Both paths share the machine's load.
//!
//! Four runs: the behaviour on its 16 ms period and with `tick="onData"`, each at 60 Hz per
//! camera and at full speed: a closed loop in which each frame leaves as soon as both paths
//! answered the one before (or after 5 ms), so the loop runs as fast as it can answer. A plain
//! harness for the percentiles; `cargo bench --bench e2e_latency`.

use std::net::UdpSocket;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use easyrobots::io::ssl::{self, Ball, Detection, Packet, Robot, Team};

/// Distinct headings: a command is matched to the newest frame of its residue.
const HEADINGS: u32 = 5_000;
const PER_TEAM: u32 = 6;

fn free_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .and_then(|s| s.local_addr())
        .expect("a free port")
        .port()
}

fn heading(k: u32) -> f64 {
    -0.5 + f64::from(k % HEADINGS) * (1.0 / f64::from(HEADINGS))
}

fn xml(vision: u16, grsim: u16, tick: &str) -> String {
    let mut s = format!(
        r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" staleAfter="1s" commandTimeout="1s">
  <physicalController xsi:type="GrSimController" id="grsim" address="127.0.0.1" port="{grsim}" protocol="grsim" />
  <sensor xsi:type="SslVisionClient" id="ssl" address="127.0.0.1" port="{vision}">
    <track entity="ball" ball="true" />
"#
    );
    for team in ["blue", "yellow"] {
        for n in 0..PER_TEAM {
            s += &format!("    <track entity=\"{team}{n}\" team=\"{team}\" robot=\"{n}\" />\n");
        }
    }
    s += "  </sensor>\n  <entity xsi:type=\"Entity\" id=\"ball\" positionId=\"ssl\" />\n";
    for team in ["blue", "yellow"] {
        for n in 0..PER_TEAM {
            s += &format!(
                "  <entity xsi:type=\"AbstractRobot\" id=\"{team}{n}\" positionId=\"ssl\">\n    <maxspeed>2</maxspeed><maxspeed>2</maxspeed><maxspeed>6</maxspeed>\n    <physicalRobot xsi:type=\"GrSimRobot\" physicalControllerId=\"grsim\" team=\"{team}\" robot=\"{n}\" mode=\"velocity\" />\n  </entity>\n"
            );
        }
    }
    s += &format!("  <strategy xsi:type=\"PotentialFieldsStrategy\" id=\"drive\" period=\"16ms\" tick=\"{tick}\">\n");
    for team in ["blue", "yellow"] {
        for n in 0..PER_TEAM {
            s += &format!("    <controlledRobot>{team}{n}</controlledRobot>\n");
        }
    }
    s += "    <field xsi:type=\"FieldUniform\" vX=\"1\" vY=\"0\" />\n  </strategy>\n</application>\n";
    s
}

/// Camera `k % 2`'s frame k: its team's six robots at heading θ_k (and the ball for camera 0).
fn frame(k: u32) -> Vec<u8> {
    let camera = k % 2;
    let team = if camera == 0 {
        Team::Blue
    } else {
        Team::Yellow
    };
    let t = 1.7e9 + f64::from(k) / 120.0;
    let robots = (0..PER_TEAM)
        .map(|n| Robot {
            team,
            id: n,
            confidence: 0.9,
            x_m: -2.0 + f64::from(n) * 0.6,
            y_m: if camera == 0 { -1.5 } else { 1.5 },
            orientation_rad: Some(heading(k)),
        })
        .collect();
    let balls = if camera == 0 {
        vec![Ball {
            confidence: 0.9,
            x_m: 0.0,
            y_m: 0.0,
            z_m: None,
        }]
    } else {
        vec![]
    };
    ssl::encode(&Packet {
        detection: Some(Detection {
            camera_id: camera,
            frame_number: k,
            t_capture_s: t,
            t_sent_s: t,
            balls,
            robots,
        }),
        geometry: None,
    })
}

/// Reads a protobuf varint at `*at`.
fn varint(b: &[u8], at: &mut usize) -> Option<u64> {
    let mut v = 0u64;
    for shift in (0..64).step_by(7) {
        let byte = *b.get(*at)?;
        *at += 1;
        v |= u64::from(byte & 0x7f) << shift;
        if byte < 0x80 {
            return Some(v);
        }
    }
    None
}

/// The (field, bytes or value) of each field of one message, by hand (no prost, no our code).
fn fields(b: &[u8]) -> Option<Vec<(u64, Field<'_>)>> {
    let mut out = Vec::new();
    let mut at = 0;
    while at < b.len() {
        let key = varint(b, &mut at)?;
        let field = match key & 7 {
            0 => Field::Int(varint(b, &mut at)?),
            1 => {
                b.get(at..at + 8)?;
                at += 8;
                Field::Fixed64
            }
            2 => {
                let n = varint(b, &mut at)? as usize;
                let v = b.get(at..at + n)?;
                at += n;
                Field::Bytes(v)
            }
            5 => {
                let v = f32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?);
                at += 4;
                Field::F32(v)
            }
            _ => return None,
        };
        out.push((key >> 3, field));
    }
    Some(out)
}

#[derive(Clone, Copy)]
enum Field<'a> {
    Int(u64),
    Fixed64,
    F32(f32),
    Bytes(&'a [u8]),
}

/// The heading a grSim_Packet's first robot command shows, and whether it is yellow's.
fn answered(datagram: &[u8]) -> Option<(bool, f64)> {
    // grSim_Packet{1 commands: grSim_Commands{1 timestamp, 2 isteamyellow, 3 robot_commands}}
    let commands = fields(datagram)?
        .into_iter()
        .find_map(|(n, f)| match (n, f) {
            (1, Field::Bytes(b)) => Some(b),
            _ => None,
        })?;
    let mut yellow = false;
    let mut first = None;
    for (n, f) in fields(commands)? {
        match (n, f) {
            (2, Field::Int(v)) => yellow = v != 0,
            (3, Field::Bytes(b)) if first.is_none() => first = Some(b),
            _ => {}
        }
    }
    // grSim_Robot_Command{4 veltangent, 5 velnormal}
    let (mut vt, mut vn) = (None, None);
    for (n, f) in fields(first?)? {
        match (n, f) {
            (4, Field::F32(v)) => vt = Some(f64::from(v)),
            (5, Field::F32(v)) => vn = Some(f64::from(v)),
            _ => {}
        }
    }
    let (vt, vn) = (vt?, vn?);
    (vt != 0.0 || vn != 0.0).then(|| (yellow, (-vn).atan2(vt)))
}

/// The frame k (newest with that residue, not after `sent_so_far`) a heading answers.
fn frame_of(theta: f64, sent_so_far: u32) -> Option<u32> {
    let r = ((theta + 0.5) * f64::from(HEADINGS)).round();
    if !(0.0..f64::from(HEADINGS)).contains(&r) {
        return None;
    }
    let r = r as u32;
    let last = sent_so_far.checked_sub(1)?;
    let k = last - (last + HEADINGS - r) % HEADINGS;
    (k <= last).then_some(k)
}

struct Result {
    run: Vec<Duration>,
    relay: Vec<Duration>,
    sent: u32,
}

fn measure(frames: u32, gap: Option<Duration>, tick: &str) -> Result {
    let (vision, grsim) = (free_port(), free_port());
    let dir = std::env::temp_dir().join(format!("easyrobots-e2e-latency-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("latency-{tick}.xml"));
    std::fs::write(&file, xml(vision, grsim, tick)).unwrap();
    let commands = UdpSocket::bind(("127.0.0.1", grsim)).expect("the grSim port");
    commands
        .set_read_timeout(Some(Duration::from_millis(50)))
        .unwrap();
    let mut child: Child = Command::new(env!("CARGO_BIN_EXE_easyrobots"))
        .args(["run".as_ref(), file.as_os_str()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start easyrobots run");
    // Ready once it listens.
    let mut err = std::io::BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    while !line.starts_with("listening: ") {
        line.clear();
        let n = std::io::BufRead::read_line(&mut err, &mut line).unwrap();
        assert!(n > 0, "easyrobots run ended before it listened");
    }
    std::thread::spawn(move || std::io::copy(&mut err, &mut std::io::sink()));

    // The relay: each datagram answered at once to a receiver of its own.
    let relay_in = UdpSocket::bind("127.0.0.1:0").unwrap();
    let relay_out = UdpSocket::bind("127.0.0.1:0").unwrap();
    relay_out
        .set_read_timeout(Some(Duration::from_millis(50)))
        .unwrap();
    let (relay_addr, relay_back) = (
        relay_in.local_addr().unwrap(),
        relay_out.local_addr().unwrap(),
    );
    relay_in
        .set_read_timeout(Some(Duration::from_millis(50)))
        .unwrap();
    let done = Arc::new(AtomicBool::new(false));
    let relay = {
        let done = done.clone();
        std::thread::spawn(move || {
            let mut buf = [0u8; 2048];
            while !done.load(Ordering::Relaxed) {
                if let Ok(n) = relay_in.recv(&mut buf) {
                    let _ = relay_in.send_to(&buf[..n], relay_back);
                }
            }
        })
    };
    // How many frames each path has answered (the newest answered + 1), for the closed loop.
    let answered_run = Arc::new(AtomicU32::new(0));
    let answered_relay = Arc::new(AtomicU32::new(0));
    let sent_at: Arc<Mutex<Vec<Instant>>> =
        Arc::new(Mutex::new(Vec::with_capacity(frames as usize)));
    let receive_run = {
        let (done, sent_at) = (done.clone(), sent_at.clone());
        let answered_run = answered_run.clone();
        std::thread::spawn(move || {
            let mut seen = vec![None; frames as usize];
            let mut buf = [0u8; 4096];
            while !done.load(Ordering::Relaxed) {
                let Ok(n) = commands.recv(&mut buf) else {
                    continue;
                };
                let at = Instant::now();
                let Some((yellow, theta)) = answered(&buf[..n]) else {
                    continue;
                };
                let sent = sent_at.lock().unwrap().len() as u32;
                if let Some(k) = frame_of(theta, sent) {
                    // Only a datagram of the team that frame showed answers it.
                    if (k % 2 == 1) == yellow && seen[k as usize].is_none() {
                        seen[k as usize] = Some(at);
                        answered_run.fetch_max(k + 1, Ordering::Relaxed);
                    }
                }
            }
            seen
        })
    };
    let receive_relay = {
        let done = done.clone();
        let answered_relay = answered_relay.clone();
        std::thread::spawn(move || {
            let mut seen = vec![None; frames as usize];
            let mut buf = [0u8; 4096];
            while !done.load(Ordering::Relaxed) {
                let Ok(n) = relay_out.recv(&mut buf) else {
                    continue;
                };
                let at = Instant::now();
                // The relay echoes the frame: its frame number is in the detection.
                if let Ok(p) = ssl::decode(&buf[..n]) {
                    if let Some(d) = p.detection {
                        if let Some(s) = seen.get_mut(d.frame_number as usize) {
                            s.get_or_insert(at);
                            answered_relay.fetch_max(d.frame_number + 1, Ordering::Relaxed);
                        }
                    }
                }
            }
            seen
        })
    };
    let out = UdpSocket::bind("127.0.0.1:0").unwrap();
    let datagrams: Vec<Vec<u8>> = (0..frames).map(frame).collect();
    let start = Instant::now();
    for (k, d) in datagrams.iter().enumerate() {
        match gap {
            Some(gap) => {
                // Paced against the start, so a late wake-up does not slow the whole run.
                let due = start + gap * k as u32;
                while Instant::now() < due {
                    std::thread::sleep(due.saturating_duration_since(Instant::now()));
                }
            }
            None if k > 0 => {
                // Full speed, closed loop: the next frame as soon as both paths answered
                // this one's predecessor (or 5 ms without an answer: a frame taken in with
                // the one before it is answered by that one's command).
                let k = k as u32;
                let wait = Instant::now() + Duration::from_millis(5);
                while (answered_run.load(Ordering::Relaxed) < k
                    || answered_relay.load(Ordering::Relaxed) < k)
                    && Instant::now() < wait
                {
                    std::hint::spin_loop();
                }
            }
            None => {}
        }
        let now = Instant::now();
        sent_at.lock().unwrap().push(now);
        let _ = out.send_to(d, ("127.0.0.1", vision));
        let _ = out.send_to(d, relay_addr);
    }
    std::thread::sleep(Duration::from_millis(200));
    let _ = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    let _ = child.wait();
    done.store(true, Ordering::Relaxed);
    let _ = relay.join();
    let sent_at = sent_at.lock().unwrap().clone();
    let lat = |seen: Vec<Option<Instant>>| {
        let mut l: Vec<Duration> = seen
            .iter()
            .zip(&sent_at)
            .filter_map(|(r, s)| r.map(|r| r.saturating_duration_since(*s)))
            .collect();
        l.sort();
        l
    };
    let _ = std::fs::remove_dir_all(&dir);
    Result {
        run: lat(receive_run.join().unwrap()),
        relay: lat(receive_relay.join().unwrap()),
        sent: frames,
    }
}

fn pct(l: &[Duration], q: f64) -> Duration {
    l[((l.len() - 1) as f64 * q).round() as usize]
}

fn us(d: Duration) -> String {
    format!("{:.1} µs", d.as_secs_f64() * 1e6)
}

fn main() {
    let bench = std::env::args().any(|a| a == "--bench");
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    if !args.is_empty() && !args.iter().any(|a| "e2e_latency".contains(a.as_str())) {
        return;
    }
    // 10,000 frames per run for the figures (`E2E_FRAMES` to change); a short smoke run in the
    // test command.
    let frames = match std::env::var("E2E_FRAMES")
        .ok()
        .and_then(|f| f.parse().ok())
    {
        Some(n) => n,
        None if bench => 10_000,
        None => 60,
    };
    let sixty_hz = Duration::from_secs(1) / 120; // two cameras at 60 Hz each
    for (tick, gap, name) in [
        ("onData", Some(sixty_hz), "tick=onData, 2 cameras at 60 Hz"),
        (
            "period",
            Some(sixty_hz),
            "tick=period (16 ms), 2 cameras at 60 Hz",
        ),
        ("onData", None, "tick=onData, full speed"),
        ("period", None, "tick=period (16 ms), full speed"),
    ] {
        // `E2E_ONLY=full` (any part of a mode's name) runs only the modes that match.
        if let Ok(only) = std::env::var("E2E_ONLY") {
            if !name.contains(only.as_str()) {
                continue;
            }
        }
        let r = measure(frames, gap, tick);
        if !bench {
            assert!(!r.relay.is_empty(), "{name}: the relay answered nothing");
            assert!(!r.run.is_empty(), "{name}: easyrobots run answered nothing");
            continue;
        }
        let line = |l: &[Duration]| {
            format!(
                "{} of {} answered: p50 {}, p99 {}, max {}",
                l.len(),
                r.sent,
                us(pct(l, 0.5)),
                us(pct(l, 0.99)),
                us(*l.last().unwrap())
            )
        };
        println!(
            "{name}\n  run:   {}\n  relay: {}",
            line(&r.run),
            line(&r.relay)
        );
        println!(
            "  ratios: p50 {:.2}× (target ≤ 1.5×), p99 {:.2}× (target ≤ 2×)",
            pct(&r.run, 0.5).as_secs_f64() / pct(&r.relay, 0.5).as_secs_f64(),
            pct(&r.run, 0.99).as_secs_f64() / pct(&r.relay, 0.99).as_secs_f64()
        );
    }
}
