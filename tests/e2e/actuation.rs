//! `easyrobots run` driving robots through a `GrSimController`, watched from the wire: the
//! test is the vision system (hand-assembled SSL-Vision datagrams) and grSim (a UDP socket
//! whose datagrams it decodes by hand). Each watchdog's reaction time is measured against the
//! bound docs/cli.md documents: the rule's own time, plus at most 100 ms for the loop and the
//! link on a loaded machine.

use std::net::UdpSocket;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crate::util::{root, TempFile};

const PATIENCE: Duration = Duration::from_secs(60);
/// What a reaction may take beyond its rule's time: a wake-up of the control loop and one of
/// the controller's thread, on a loaded 2-core machine.
const SLACK: Duration = Duration::from_millis(100);

pub(crate) fn free_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .and_then(|s| s.local_addr())
        .unwrap()
        .port()
}

// --- SSL-Vision out, by hand (wrapper 1 → frame: 1 number, 2 t_capture, 3 t_sent, 4 camera,
// 7 robots_blue → robot: 1 confidence, 2 id, 3 x, 4 y, 5 orientation, 6/7 pixels).

fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push(v as u8 | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

fn key(out: &mut Vec<u8>, field: u64, wire: u64) {
    varint(out, field << 3 | wire);
}

fn f32_field(out: &mut Vec<u8>, field: u64, v: f32) {
    key(out, field, 5);
    out.extend_from_slice(&v.to_le_bytes());
}

fn nested(out: &mut Vec<u8>, field: u64, inner: &[u8]) {
    key(out, field, 2);
    varint(out, inner.len() as u64);
    out.extend_from_slice(inner);
}

/// A frame of blue robots 0 and 1 at (x, 0) and (x, 1) m, heading 0, sender time `t`.
pub(crate) fn frame(n: u64, t: f64, x_mm: f32) -> Vec<u8> {
    let mut f = Vec::new();
    key(&mut f, 1, 0);
    varint(&mut f, n);
    for field in [2, 3] {
        key(&mut f, field, 1);
        f.extend_from_slice(&t.to_le_bytes());
    }
    key(&mut f, 4, 0);
    varint(&mut f, 0);
    for (id, y) in [(0u64, 0.0f32), (1, 1000.0)] {
        let mut r = Vec::new();
        f32_field(&mut r, 1, 0.9);
        key(&mut r, 2, 0);
        varint(&mut r, id);
        f32_field(&mut r, 3, x_mm);
        f32_field(&mut r, 4, y);
        f32_field(&mut r, 5, 0.0);
        f32_field(&mut r, 6, 1.0);
        f32_field(&mut r, 7, 1.0);
        nested(&mut f, 7, &r);
    }
    let mut w = Vec::new();
    nested(&mut w, 1, &f);
    w
}

// --- grSim in, by hand: grSim_Packet{1 commands{1 timestamp, 2 isteamyellow,
// 3 robot_commands{1 id, 4 veltangent, 5 velnormal, 6 velangular, …}}}.

fn read_varint(b: &[u8], at: &mut usize) -> Option<u64> {
    let mut v = 0;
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

/// Every (field, raw value) of a message: varints as numbers, fixed32 as f32 bits, nested
/// messages as bytes.
fn fields(b: &[u8]) -> Option<Vec<(u64, u64, &[u8])>> {
    let mut out = Vec::new();
    let mut at = 0;
    while at < b.len() {
        let k = read_varint(b, &mut at)?;
        let (v, bytes): (u64, &[u8]) = match k & 7 {
            0 => (read_varint(b, &mut at)?, &[]),
            1 => {
                at += 8;
                (0, b.get(at - 8..at)?)
            }
            2 => {
                let n = read_varint(b, &mut at)? as usize;
                at += n;
                (0, b.get(at - n..at)?)
            }
            5 => {
                at += 4;
                let raw = b.get(at - 4..at)?;
                (u64::from(u32::from_le_bytes(raw.try_into().ok()?)), raw)
            }
            _ => return None,
        };
        out.push((k >> 3, v, bytes));
    }
    Some(out)
}

/// Robot id → (veltangent, velnormal, velangular) of one grSim datagram.
fn commands(datagram: &[u8]) -> Vec<(u64, [f32; 3])> {
    let Some(top) = fields(datagram) else {
        return vec![];
    };
    let Some((_, _, cmds)) = top.iter().find(|f| f.0 == 1) else {
        return vec![];
    };
    let mut out = Vec::new();
    for (n, _, robot) in fields(cmds).unwrap_or_default() {
        if n != 3 {
            continue;
        }
        let f = fields(robot).unwrap_or_default();
        let get = |k| {
            f.iter()
                .find(|x| x.0 == k)
                .map(|x| f32::from_bits(x.1 as u32))
        };
        let id = f.iter().find(|x| x.0 == 1).map_or(u64::MAX, |x| x.1);
        out.push((
            id,
            [
                get(4).unwrap_or(f32::NAN),
                get(5).unwrap_or(f32::NAN),
                get(6).unwrap_or(f32::NAN),
            ],
        ));
    }
    out
}

/// Two robots driven at +x by one field, vision from 127.0.0.1:`vision`, commands to grSim at
/// 127.0.0.1:`grsim` in velocity mode.
fn app(vision: u16, grsim: u16, safety: &str, period: &str) -> String {
    app_with(vision, grsim, safety, period, "")
}

/// [`app`] with more declarations (`extra`) before the sensor.
fn app_with(vision: u16, grsim: u16, safety: &str, period: &str, extra: &str) -> String {
    let robot = |n: u32| {
        format!(
            r#"  <entity xsi:type="AbstractRobot" id="r{n}" positionId="ssl">
    <maxspeed>1</maxspeed><maxspeed>1</maxspeed><maxspeed>2</maxspeed>
    <physicalRobot xsi:type="GrSimRobot" physicalControllerId="grsim" team="blue" robot="{n}" mode="velocity" />
  </entity>
"#
        )
    };
    format!(
        r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" {safety}>
  <physicalController xsi:type="GrSimController" id="grsim" address="127.0.0.1" port="{grsim}" />
{extra}  <sensor xsi:type="SslVisionClient" id="ssl" address="127.0.0.1" port="{vision}">
    <track entity="r0" team="blue" robot="0" />
    <track entity="r1" team="blue" robot="1" />
  </sensor>
{}{}  <strategy xsi:type="PotentialFieldsStrategy" id="drive" period="{period}">
    <controlledRobot>r0</controlledRobot>
    <controlledRobot>r1</controlledRobot>
    <field xsi:type="FieldUniform" vX="0.5" vY="0" />
  </strategy>
</application>
"#,
        robot(0),
        robot(1)
    )
}

/// One grSim datagram's commands: robot id → (veltangent, velnormal, velangular).
pub(crate) type Commands = Vec<(u64, [f32; 3])>;
/// What grSim received: each datagram's arrival and its commands.
pub(crate) type Log = Arc<Mutex<Vec<(Instant, Commands)>>>;

/// A grSim on `port`: what it receives, logged by a thread of its own.
pub(crate) fn grsim_log(port: u16) -> Log {
    let grsim = UdpSocket::bind(("127.0.0.1", port)).unwrap();
    grsim
        .set_read_timeout(Some(Duration::from_millis(20)))
        .unwrap();
    let log: Log = Arc::default();
    let to = log.clone();
    std::thread::spawn(move || {
        let mut buf = [0u8; 2048];
        // Ends with the test process; bounded by it.
        loop {
            if let Ok(n) = grsim.recv(&mut buf) {
                let at = Instant::now();
                to.lock().unwrap().push((at, commands(&buf[..n])));
            }
        }
    });
    log
}

struct Rig {
    child: Child,
    log: Log,
    vision: u16,
    out: UdpSocket,
    _file: TempFile,
    frames: u64,
    start: Instant,
}

impl Rig {
    fn start(name: &str, safety: &str, period: &str, extra: &[&str]) -> Rig {
        Rig::start_with(name, safety, period, extra, "")
    }

    fn start_with(name: &str, safety: &str, period: &str, extra: &[&str], xml: &str) -> Rig {
        let (vision, grsim_port) = (free_port(), free_port());
        let log = grsim_log(grsim_port);
        let file = TempFile::with(
            &format!("{name}.xml"),
            &app_with(vision, grsim_port, safety, period, xml),
        );
        let mut child = Command::new(env!("CARGO_BIN_EXE_easyrobots"))
            .args(["run".as_ref(), file.path().as_os_str()])
            .args(extra)
            .current_dir(root())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut err = std::io::BufReader::new(child.stderr.take().unwrap());
        let mut line = String::new();
        while !line.starts_with("listening: ") {
            line.clear();
            let n = std::io::BufRead::read_line(&mut err, &mut line).unwrap();
            assert!(n > 0, "run ended before it listened");
        }
        std::thread::spawn(move || std::io::copy(&mut err, &mut std::io::sink()));
        Rig {
            child,
            log,
            vision,
            out: UdpSocket::bind("127.0.0.1:0").unwrap(),
            _file: file,
            frames: 0,
            start: Instant::now(),
        }
    }

    /// Sends the next frame (sender clock hours ahead, as a vision PC's may be), and returns
    /// when.
    fn see(&mut self) -> Instant {
        self.frames += 1;
        let t = 40_000.0 + self.start.elapsed().as_secs_f64();
        let d = frame(self.frames, t, 100.0);
        let at = Instant::now();
        self.out.send_to(&d, ("127.0.0.1", self.vision)).unwrap();
        at
    }

    /// Sends frames at 60 Hz until grSim has been sent `n` driving datagrams; returns the last
    /// frame's instant.
    fn drive(&mut self, n: usize) -> Instant {
        let deadline = Instant::now() + PATIENCE;
        loop {
            assert!(Instant::now() < deadline, "never driven");
            let at = self.see();
            std::thread::sleep(Duration::from_millis(16));
            if self.log().iter().filter(|(_, c)| moving(c)).count() >= n {
                return at;
            }
        }
    }

    fn log(&self) -> Vec<(Instant, Commands)> {
        self.log.lock().unwrap().clone()
    }

    /// The first datagram after `after` that stops both robots, waiting for it.
    fn stop_after(&self, after: Instant) -> Instant {
        let deadline = Instant::now() + PATIENCE;
        loop {
            assert!(Instant::now() < deadline, "never stopped");
            if let Some((at, _)) = self
                .log()
                .into_iter()
                .find(|(at, c)| *at > after && stopped(c))
            {
                return at;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}

pub(crate) fn moving(c: &[(u64, [f32; 3])]) -> bool {
    c.iter().any(|(_, v)| v[0] != 0.0)
}

pub(crate) fn stopped(c: &[(u64, [f32; 3])]) -> bool {
    c.len() == 2 && c.iter().all(|(_, v)| *v == [0.0; 3])
}

/// Vision stops: the robots' poses go stale after `staleAfter` (200 ms) and they are sent
/// zero then — not before, and within the slack after.
#[test]
fn a_robot_whose_pose_goes_stale_is_sent_zero_after_stale_after() {
    let mut rig = Rig::start(
        "stale",
        r#"staleAfter="200ms" commandTimeout="5s""#,
        "16ms",
        &[],
    );
    // Vision goes dark after the last frame of the drive.
    let last = rig.drive(5);
    let zero = rig.stop_after(last);
    let reaction = zero.duration_since(last);
    let _ = rig.child.kill();
    assert!(
        reaction >= Duration::from_millis(195) && reaction <= Duration::from_millis(200) + SLACK,
        "zero {reaction:?} after the last frame; staleAfter is 200 ms"
    );
    // Driving all along until then.
    let log = rig.log();
    let between: Vec<_> = log
        .iter()
        .filter(|(at, _)| *at > last && *at < zero)
        .collect();
    assert!(between.iter().all(|(_, c)| moving(c)), "{between:?}");
}

/// Fresh poses, but the behaviour ticks only every 2 s: `commandTimeout` (150 ms) after a
/// command the robots are sent zero.
#[test]
fn a_command_older_than_command_timeout_is_replaced_by_zero() {
    let mut rig = Rig::start(
        "timeout",
        r#"staleAfter="1s" commandTimeout="150ms""#,
        "2s",
        &[],
    );
    rig.drive(1);
    let driven = rig
        .log()
        .into_iter()
        .find(|(_, c)| moving(c))
        .map(|(at, _)| at)
        .unwrap();
    // Fresh frames go on meanwhile.
    let deadline = Instant::now() + PATIENCE;
    let zero = loop {
        assert!(Instant::now() < deadline, "never stopped");
        rig.see();
        std::thread::sleep(Duration::from_millis(16));
        if let Some((at, _)) = rig
            .log()
            .into_iter()
            .find(|(at, c)| *at > driven && stopped(c))
        {
            break at;
        }
    };
    let _ = rig.child.kill();
    let reaction = zero.duration_since(driven);
    assert!(
        reaction >= Duration::from_millis(145) && reaction <= Duration::from_millis(150) + SLACK,
        "zero {reaction:?} after the command; commandTimeout is 150 ms"
    );
}

/// Ctrl-C: every robot is sent zero before the process exits, through the controller.
#[test]
fn ctrl_c_sends_every_robot_zero_before_exit() {
    let mut rig = Rig::start("ctrl-c", r#"staleAfter="1s""#, "16ms", &[]);
    rig.drive(3);
    let pid = rig.child.id().to_string();
    assert!(Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .unwrap()
        .success());
    let status = rig.child.wait().unwrap();
    assert!(status.success(), "{status:?}");
    // Loopback delivers at once; give the recorder thread a moment to read what is queued.
    std::thread::sleep(Duration::from_millis(100));
    let log = rig.log();
    let (_, last) = log.last().expect("datagrams");
    assert!(stopped(last), "the last command was {last:?}");
}

/// The end of `--for`: the same, and the summary reports the controller.
#[test]
fn the_end_of_for_sends_every_robot_zero_and_reports_the_controller() {
    let mut rig = Rig::start("for", r#"staleAfter="1s""#, "16ms", &["--for", "1500ms"]);
    let deadline = Instant::now() + PATIENCE;
    while rig.child.try_wait().unwrap().is_none() {
        assert!(Instant::now() < deadline, "never ended");
        rig.see();
        std::thread::sleep(Duration::from_millis(16));
    }
    std::thread::sleep(Duration::from_millis(100));
    let log = rig.log();
    assert!(log.iter().any(|(_, c)| moving(c)), "never driven");
    assert!(stopped(&log.last().unwrap().1), "{:?}", log.last());
    let out = rig.child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("\ncontrollers:\n  grsim"), "{stdout}");
}

/// Stop-all through the driver's inbox (the way the API will send it), in process: a driver
/// on the wall clock whose sink is a router to a real grSim controller thread. Both robots
/// get their zero in one datagram, within the slack of the request, every behaviour is
/// inactive after, and fresh poses drive nobody.
#[test]
fn stop_all_sends_every_robot_zero_at_once_and_deactivates_every_behaviour() {
    use easyrobots_config::{parse_str, Origin};
    use easyrobots_core::model::PhysicalRobot;
    use easyrobots_core::Pose;
    use easyrobots_io::actuate::{Route, Router, Slots};
    use easyrobots_io::{grsim, LocalClock, RealTime};
    use easyrobots_runtime::driver::{Command as Cmd, Driver, Input};
    use easyrobots_runtime::{BehaviourState, Runtime};

    let grsim_port = free_port();
    let socket = UdpSocket::bind(("127.0.0.1", grsim_port)).unwrap();
    socket
        .set_read_timeout(Some(Duration::from_millis(20)))
        .unwrap();
    let log: Log = Arc::default();
    {
        let log = log.clone();
        std::thread::spawn(move || {
            let mut buf = [0u8; 2048];
            loop {
                if let Ok(n) = socket.recv(&mut buf) {
                    log.lock()
                        .unwrap()
                        .push((Instant::now(), commands(&buf[..n])));
                }
            }
        });
    }
    // The same two robots, fed by a bare global sensor the test pushes poses to.
    let xml = app(free_port(), grsim_port, r#"staleAfter="1s""#, "16ms");
    let (start, end) = (
        xml.find("<sensor").unwrap(),
        xml.find("</sensor>").unwrap() + "</sensor>".len(),
    );
    let xml = format!(
        "{}<sensor xsi:type=\"GlobalPositionSensor\" id=\"ssl\" />{}",
        &xml[..start],
        &xml[end..]
    );
    let loaded = parse_str(&xml, &Origin::named("stop-all.xml"))
        .unwrap_or_else(|e| panic!("{}", e.render(false)));
    let runtime = Runtime::new(loaded.app);
    let app = runtime.app().clone();
    let controller = app.controllers.find("grsim").unwrap();
    let robots = grsim::robots_of(&app, controller);
    let mut routes = vec![None; app.entities.len()];
    for (index, (e, _)) in robots.iter().enumerate() {
        assert!(matches!(
            app.entities[*e].robot().unwrap().physical,
            Some(PhysicalRobot::GrSim { .. })
        ));
        routes[e.index()] = Some(Route {
            controller: 0,
            index,
        });
    }
    let slots = Slots::new(robots.len());
    let clock = LocalClock::new();
    let thread = grsim::spawn(
        &app.controllers[controller],
        robots.into_iter().map(|(_, r)| r).collect(),
        slots.clone(),
        clock,
        Box::new(|_| true),
    )
    .unwrap();
    let (inbox, mailbox) = easyrobots::io::realtime::inbox().unwrap();
    let plant = RealTime::new(
        clock,
        inbox.clone(),
        mailbox,
        Router::new(vec![slots], routes),
    );
    let mut driver = Driver::new(runtime, plant);
    driver.runtime_mut().activate("drive").unwrap();
    let control = std::thread::spawn(move || {
        driver.run_until(Duration::MAX, |_| {});
        thread
    });
    let push = |id: &str| {
        let r = inbox.ask(|reply| Cmd::PushPose {
            sensor: "ssl".into(),
            entity: id.into(),
            pose: Pose::new(0.1, 0.0, 0.0),
            reply: Some(reply),
        });
        assert_eq!(r, Some(Ok(())));
    };
    let deadline = Instant::now() + PATIENCE;
    while !log
        .lock()
        .unwrap()
        .iter()
        .any(|(_, c)| moving(c) && c.len() == 2)
    {
        assert!(Instant::now() < deadline, "never driven");
        push("r0");
        push("r1");
        std::thread::sleep(Duration::from_millis(16));
    }
    let asked = Instant::now();
    assert_eq!(
        inbox.ask(|reply| Cmd::StopAll { reply: Some(reply) }),
        Some(())
    );
    let zero = loop {
        assert!(Instant::now() < deadline, "never stopped");
        let found = log
            .lock()
            .unwrap()
            .iter()
            .find(|(at, c)| *at > asked && c.iter().all(|(_, v)| *v == [0.0; 3]))
            .cloned();
        if let Some(z) = found {
            break z;
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    assert!(
        stopped(&zero.1),
        "both robots in the one datagram: {:?}",
        zero.1
    );
    assert!(
        zero.0.duration_since(asked) <= SLACK,
        "{:?}",
        zero.0.duration_since(asked)
    );
    let status = inbox.ask(|reply| Cmd::Status { reply }).unwrap();
    assert!(status
        .behaviours
        .iter()
        .all(|b| b.state == BehaviourState::Inactive));
    // Fresh poses drive nobody any more.
    for _ in 0..10 {
        push("r0");
        push("r1");
        std::thread::sleep(Duration::from_millis(16));
    }
    let later: Vec<_> = log
        .lock()
        .unwrap()
        .iter()
        .filter(|(at, _)| *at > zero.0)
        .cloned()
        .collect();
    assert!(later.iter().all(|(_, c)| !moving(c)), "{later:?}");
    inbox.send(Input::Shutdown);
    drop(control.join().unwrap());
}

/// A controller whose link is stuck — an NXT communication server that accepts the connection
/// and then never answers nor reads — holds only its own thread: the grSim controller's
/// datagrams keep the behaviour's 16 ms pace, never a gap beyond the slack, and the summary
/// says the NXT controller is not connected and why.
#[test]
fn a_stuck_controller_delays_neither_the_ticks_nor_another_controller() {
    let stuck = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = stuck.local_addr().unwrap().port();
    // Accept and hold every connection, silent.
    std::thread::spawn(move || {
        let mut held = Vec::new();
        for c in stuck.incoming().flatten() {
            held.push(c);
        }
    });
    let xml = format!(
        r#"  <physicalController xsi:type="NXTController" id="nxt" ipServer="127.0.0.1" portServer="{port}" period="20ms" />
  <entity xsi:type="AbstractRobot" id="brick" positionId="ssl">
    <physicalRobot xsi:type="NXTRobot" physicalAddress="00:16:53:01:4E:3B" physicalControllerId="nxt" />
  </entity>
"#
    );
    let mut rig = Rig::start_with(
        "stuck",
        r#"staleAfter="1s""#,
        "16ms",
        &["--for", "2s"],
        &xml,
    );
    let deadline = Instant::now() + PATIENCE;
    while rig.child.try_wait().unwrap().is_none() {
        assert!(Instant::now() < deadline, "never ended");
        rig.see();
        std::thread::sleep(Duration::from_millis(16));
    }
    let log = rig.log();
    let driving: Vec<Instant> = log
        .iter()
        .filter(|(_, c)| moving(c))
        .map(|(at, _)| *at)
        .collect();
    assert!(driving.len() > 20, "{} driving datagrams", driving.len());
    let worst = driving.windows(2).map(|w| w[1] - w[0]).max().unwrap();
    assert!(
        worst <= Duration::from_millis(16) + SLACK,
        "a gap of {worst:?} between grSim datagrams"
    );
    let out = rig.child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let nxt = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("nxt "))
        .unwrap_or_else(|| panic!("no nxt line in {stdout}"));
    assert!(nxt.contains("not connected"), "{nxt}");
    assert!(nxt.contains("last error"), "{nxt}");
}

/// `run --ui` and `POST /api/load`: the old file's robots are sent zero through its grSim,
/// the new file's receiver listens on the same port (the old one let it go) and its robots are
/// driven through its own grSim; a file whose sensor cannot listen loads with that problem
/// said in the answer.
#[test]
fn a_run_loads_another_file_through_the_api_and_its_links_follow() {
    use crate::api::http_with;
    let (vision, g1, g2) = (free_port(), free_port(), free_port());
    let (log1, log2) = (grsim_log(g1), grsim_log(g2));
    let a = TempFile::with("load-a.xml", &app(vision, g1, "", "10ms"));
    let b = TempFile::with("load-b.xml", &app(vision, g2, "", "10ms"));
    // A port this test holds: the third file's sensor cannot listen there.
    let taken = UdpSocket::bind("127.0.0.1:0").unwrap();
    let c = TempFile::with(
        "load-c.xml",
        &app(taken.local_addr().unwrap().port(), g2, "", "10ms"),
    );
    let name = |f: &TempFile| f.path().file_name().unwrap().to_str().unwrap().to_owned();
    let mut child = Command::new(env!("CARGO_BIN_EXE_easyrobots"))
        .args(["run".as_ref(), a.path().as_os_str()])
        .args(["--activate", "drive", "--ui", "--listen", "127.0.0.1:0"])
        .current_dir(root())
        .env("NO_COLOR", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = std::io::BufReader::new(child.stderr.take().unwrap());
    let mut addr = None;
    for _ in 0..50 {
        let mut line = String::new();
        if std::io::BufRead::read_line(&mut err, &mut line).unwrap() == 0 {
            break;
        }
        if let Some(x) = line.trim().strip_prefix("API on http://") {
            addr = Some(x.to_owned());
            break;
        }
    }
    let Some(addr) = addr else {
        let _ = child.kill();
        panic!("no API address printed");
    };
    let stderr = std::thread::spawn(move || {
        let mut rest = String::new();
        let _ = std::io::Read::read_to_string(&mut err, &mut rest);
        rest
    });
    let out = UdpSocket::bind("127.0.0.1:0").unwrap();
    let start = Instant::now();
    let mut n = 0;
    // Frames at 60 Hz until `log` has a driving datagram after `after`.
    let mut drive_until = |log: &Log, after: Instant| {
        let deadline = Instant::now() + PATIENCE;
        loop {
            assert!(Instant::now() < deadline, "never driven");
            n += 1;
            let t = 40_000.0 + start.elapsed().as_secs_f64();
            out.send_to(&frame(n, t, 100.0), ("127.0.0.1", vision))
                .unwrap();
            std::thread::sleep(Duration::from_millis(16));
            let l = log.lock().unwrap();
            if l.iter().any(|(at, c)| *at > after && moving(c)) {
                return;
            }
        }
    };
    drive_until(&log1, start);

    let (status, body) = http_with(
        &addr,
        "POST",
        "/api/load",
        &format!(r#"{{"path": "{}"}}"#, name(&b)),
    );
    assert_eq!(status, 200, "{body}");
    let answer: serde_json::Value = serde_json::from_str(&body).unwrap();
    assert_eq!(answer["problems"], serde_json::json!([]), "{body}");
    let loaded = Instant::now();
    // The old robots were sent zero before their controller went (which sends its latest,
    // the zeros, once more on a thread of its own, maybe just after the answer): whatever
    // grSim 1 heard after the load's answer stops both robots.
    let stops_only_after = |at: Instant| {
        let l = log1.lock().unwrap();
        assert!(stopped(&l.last().unwrap().1), "{:?}", l.last());
        let late: Vec<_> = l.iter().filter(|(t, _)| *t > at).collect();
        assert!(late.iter().all(|(_, c)| stopped(c)), "{late:?}");
    };
    stops_only_after(loaded);
    // Every behaviour stopped at the load; started again, the new file's robots are driven
    // through grSim 2 from the same vision port.
    let (status, body) = http_with(&addr, "POST", "/api/strategies/drive/activate", "");
    assert_eq!(status, 200, "{body}");
    drive_until(&log2, loaded);
    stops_only_after(loaded);

    let (status, body) = http_with(
        &addr,
        "POST",
        "/api/load",
        &format!(r#"{{"path": "{}"}}"#, name(&c)),
    );
    assert_eq!(status, 200, "{body}");
    let answer: serde_json::Value = serde_json::from_str(&body).unwrap();
    let problems = answer["problems"].as_array().unwrap();
    assert_eq!(problems.len(), 1, "{body}");
    let p = problems[0].as_str().unwrap();
    assert!(p.starts_with("sensor \"ssl\" cannot listen: "), "{p}");
    assert!(p.contains("in use"), "{p}");
    let port = taken.local_addr().unwrap().port();
    assert!(p.contains(&format!("127.0.0.1:{port}")), "{p}");

    assert!(std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap()
        .success());
    let status = child.wait().unwrap();
    let stderr = stderr.join().unwrap();
    assert!(status.success(), "{status:?}\n{stderr}");
    assert!(
        stderr.contains("error: sensor \"ssl\" cannot listen"),
        "{stderr}"
    );
    drop(taken);
}
