//! User code that hangs, through the binary (issue 17, items 1–3): a behaviour whose start
//! hangs, a hot reload of code that would hang, and scripts that would escape their budget.
//! None of them may stop the control loop, keep Ctrl-C from ending the run, or leave a thread
//! behind. `easyrobots run` is watched from the wire as in `actuation.rs`: the test sends the
//! SSL-Vision frames and decodes what reaches grSim.

use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use crate::actuation::{frame, free_port, grsim_log, moving, stopped, Log};
use crate::api::http_with;
use crate::util::{root, temp_path};

const PATIENCE: Duration = Duration::from_secs(30);

/// Blue robots 0 (`r0`, driven by the potential field `drive`) and 1 (`r1`, for the user code
/// in `strategy`), on grSim, seen by SSL-Vision; staleAfter 250 ms.
fn app(vision: u16, grsim: u16, strategy: &str) -> String {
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
        r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" staleAfter="250ms" commandTimeout="1s">
  <physicalController xsi:type="GrSimController" id="grsim" address="127.0.0.1" port="{grsim}" />
  <sensor xsi:type="SslVisionClient" id="ssl" address="127.0.0.1" port="{vision}">
    <track entity="r0" team="blue" robot="0" />
    <track entity="r1" team="blue" robot="1" />
  </sensor>
{}{}  <strategy xsi:type="PotentialFieldsStrategy" id="drive" period="16ms">
    <controlledRobot>r0</controlledRobot>
    <field xsi:type="FieldUniform" vX="0.5" vY="0" />
  </strategy>
{strategy}
</application>
"#,
        robot(0),
        robot(1)
    )
}

/// A run of `dir/app.xml` with `args`, its API's address (with `--ui`), its stderr lines as
/// they come, and what grSim received.
struct Run {
    child: Child,
    api: Option<String>,
    err: mpsc::Receiver<String>,
    log: Log,
    vision: u16,
    out: std::net::UdpSocket,
    frames: u64,
    start: Instant,
    dir: PathBuf,
}

impl Run {
    /// `files`: (name, contents) written beside app.xml; `strategy` is the user code's
    /// `<strategy>`.
    fn start(name: &str, files: &[(&str, &str)], strategy: &str, args: &[&str]) -> Run {
        let (vision, grsim) = (free_port(), free_port());
        let log = grsim_log(grsim);
        let dir = temp_path(name);
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        for (file, text) in files {
            std::fs::write(dir.join(file), text).unwrap();
        }
        std::fs::write(dir.join("app.xml"), app(vision, grsim, strategy)).unwrap();
        let mut child = Command::new(env!("CARGO_BIN_EXE_easyrobots"))
            .arg("run")
            .arg(dir.join("app.xml"))
            .args(args)
            .current_dir(root())
            .env("NO_COLOR", "1")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let (tx, err) = mpsc::channel();
        let stderr = BufReader::new(child.stderr.take().unwrap());
        std::thread::spawn(move || {
            // Ends when the child's stderr closes.
            for line in stderr.lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let mut run = Run {
            child,
            api: None,
            err,
            log,
            vision,
            out: std::net::UdpSocket::bind("127.0.0.1:0").unwrap(),
            frames: 0,
            start: Instant::now(),
            dir,
        };
        let ui = args.contains(&"--ui");
        let mut listening = false;
        while !listening || (ui && run.api.is_none()) {
            let line = run.line();
            listening |= line.starts_with("listening: ");
            if let Some(a) = line.trim().strip_prefix("API on http://") {
                run.api = Some(a.to_owned());
            }
        }
        run
    }

    /// The next stderr line, waiting for it.
    fn line(&self) -> String {
        self.err
            .recv_timeout(PATIENCE)
            .unwrap_or_else(|e| panic!("no line from the run ({e})"))
    }

    /// Waits for a stderr line that contains `what`; returns it.
    fn wait_for(&self, what: &str) -> String {
        let deadline = Instant::now() + PATIENCE;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.err.recv_timeout(left) {
                Ok(line) if line.contains(what) => return line,
                Ok(_) => {}
                Err(e) => panic!("no line with {what:?} ({e})"),
            }
        }
    }

    fn see(&mut self) {
        self.frames += 1;
        let t = 1_000.0 + self.start.elapsed().as_secs_f64();
        let d = frame(self.frames, t, 100.0);
        self.out.send_to(&d, ("127.0.0.1", self.vision)).unwrap();
    }

    /// Datagrams to grSim that drive a robot, so far.
    fn driving(&self) -> usize {
        self.log
            .lock()
            .unwrap()
            .iter()
            .filter(|(_, c)| moving(c))
            .count()
    }

    /// Sends frames at 60 Hz until grSim has been sent `n` more driving datagrams.
    fn drive(&mut self, n: usize) {
        let (before, deadline) = (self.driving(), Instant::now() + PATIENCE);
        while self.driving() < before + n {
            assert!(Instant::now() < deadline, "never driven");
            self.see();
            std::thread::sleep(Duration::from_millis(16));
        }
    }

    fn api(&self, method: &str, path: &str) -> (u16, String) {
        http_with(self.api.as_deref().expect("--ui"), method, path, "")
    }

    /// The status line the API shows for behaviour `id`.
    fn status_of(&self, id: &str) -> serde_json::Value {
        let (code, body) = self.api("GET", "/api/state");
        assert_eq!(code, 200, "{body}");
        let state: serde_json::Value = serde_json::from_str(&body).unwrap();
        state["behaviours"]
            .as_array()
            .unwrap()
            .iter()
            .find(|b| b["id"] == id)
            .unwrap_or_else(|| panic!("no behaviour {id} in {body}"))
            .clone()
    }

    /// SIGINT; waits for the exit (failing the test if it does not come), returns the status
    /// and the summary.
    fn interrupt(&mut self) -> (std::process::ExitStatus, String) {
        let pid = nix::unistd::Pid::from_raw(self.child.id() as i32);
        nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGINT).unwrap();
        let deadline = Instant::now() + PATIENCE;
        let status = loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                break s;
            }
            if Instant::now() > deadline {
                let _ = self.child.kill();
                panic!("Ctrl-C did not end the run");
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let mut out = String::new();
        self.child
            .stdout
            .take()
            .unwrap()
            .read_to_string(&mut out)
            .unwrap();
        (status, out)
    }

    /// Threads of the run named after behaviour `id` (`behaviour ID`, as the kernel keeps it).
    fn workers(&self, id: &str) -> usize {
        let name: String = format!("behaviour {id}").chars().take(15).collect();
        let tasks = format!("/proc/{}/task", self.child.id());
        std::fs::read_dir(tasks)
            .map(|d| {
                d.filter_map(Result::ok)
                    .filter(|t| {
                        std::fs::read_to_string(t.path().join("comm"))
                            .is_ok_and(|c| c.trim_end() == name)
                    })
                    .count()
            })
            .unwrap_or(0)
    }
}

impl Drop for Run {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// A JavaStrategy whose constructor never returns: its JVM's start hangs until its 30 s start
/// timeout. Activating it from the API used to build it on the control thread: the request
/// answered 503 after 5 s, vision stopped, no robot got a zero, Ctrl-C did nothing.
#[test]
fn a_behaviour_whose_start_hangs_holds_neither_the_loop_nor_ctrl_c() {
    let java = "import java.util.*;\npublic class Hang extends com.easyRobots.engine.strategy.AbstractStrategy {\n  public Hang() {\n    while (true) {\n      try { Thread.sleep(1000); } catch (InterruptedException e) {}\n    }\n  }\n  @Override\n  public Map<String, double[]> getSpeeds(Map<String, double[]> positions, Map<String, double[]> speeds) {\n    return new HashMap<>();\n  }\n}\n";
    let strategy = r#"  <strategy xsi:type="JavaStrategy" id="hang" filePath="Hang.java">
    <controlledRobot>r1</controlledRobot>
  </strategy>"#;
    let mut run = Run::start(
        "hang-start",
        &[("Hang.java", java)],
        strategy,
        &["--ui", "--listen", "127.0.0.1:0", "--activate", "drive"],
    );
    run.drive(3);
    // Answered by the loop at once: the start runs elsewhere.
    let (code, body) = run.api("POST", "/api/strategies/hang/activate");
    assert_eq!(code, 200, "{body}");
    let (code, body) = run.api("GET", "/api/health");
    assert_eq!(code, 200, "{body}");
    // The loop goes on: vision is read, `drive` ticks, grSim is sent its commands…
    run.drive(10);
    // …while the JVM is still constructing (its constructor never returns).
    let hang = run.status_of("hang");
    assert_eq!(hang["state"], "active", "{hang}");
    assert_eq!(hang["status"], "starting", "{hang}");
    // The watchdog is awake: with vision gone, r0 is sent zero.
    let silent = Instant::now();
    let deadline = silent + PATIENCE;
    loop {
        assert!(Instant::now() < deadline, "r0 was never stopped");
        let log = run.log.lock().unwrap().clone();
        if log.iter().any(|(at, c)| *at > silent && stopped(c)) {
            break;
        }
        drop(log);
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(run.status_of("hang")["status"], "starting");
    let (status, summary) = run.interrupt();
    assert!(status.success(), "{status:?}\n{summary}");
    assert!(summary.contains("hang"), "{summary}");
    std::thread::sleep(Duration::from_millis(100));
    let log = run.log.lock().unwrap().clone();
    assert!(stopped(&log.last().unwrap().1), "{:?}", log.last());
}

/// Lua whose top-level code backtracks for ever inside one C call (`string.find`), which no
/// instruction hook could stop.
const BACKTRACKS: &str = "local s = ('a'):rep(40)\nlocal p = ('a?'):rep(40) .. ('a'):rep(40) .. 'b'\nlocal found = string.find(s, p)\nfunction speeds(positions, speeds) return {} end\n";

const GOOD: &str = "function speeds(positions, speeds)\n  return {r1 = {0.25, 0, 0}}\nend\n";

fn script(file: &str) -> String {
    format!(
        r#"  <strategy xsi:type="ScriptStrategy" id="lua" filePath="{file}" period="16ms">
    <controlledRobot>r1</controlledRobot>
  </strategy>"#
    )
}

/// A good edit reloads; an edit whose top-level code backtracks used to wedge the watcher
/// (100 % CPU, later edits never loaded, Ctrl-C and SIGTERM ignored). Now it is refused at its
/// budget, the running version goes on, the next good edit loads and Ctrl-C ends the run.
#[test]
fn a_hot_reload_of_code_that_would_hang_is_refused_and_the_next_edit_loads() {
    let mut run = Run::start("hang-reload", &[("lua.lua", GOOD)], &script("lua.lua"), &[]);
    run.drive(3);
    let file = run.dir.join("lua.lua");
    let edit = |text: &str| std::fs::write(&file, text).unwrap();
    edit(&GOOD.replace("0.25", "0.5"));
    run.wait_for("reloaded \"lua\"");
    edit(BACKTRACKS);
    let refused = run.wait_for("changed but cannot be used");
    assert!(refused.contains("lua.lua"), "{refused}");
    let why = run.line();
    assert!(
        why.contains("lua.lua:3: the script ran past its budget of 1000000 instructions"),
        "{why}"
    );
    edit(&GOOD.replace("0.25", "0.75"));
    run.wait_for("reloaded \"lua\"");
    // The new version drives r1 (robot 1) at 0.75 m/s.
    let deadline = Instant::now() + PATIENCE;
    loop {
        assert!(Instant::now() < deadline, "r1 never drove at 0.75 m/s");
        run.see();
        std::thread::sleep(Duration::from_millis(16));
        let log = run.log.lock().unwrap();
        let fast = log.last().is_some_and(|(_, c)| {
            c.iter()
                .any(|(id, v)| *id == 1 && (v[0] - 0.75).abs() < 1e-6)
        });
        if fast {
            break;
        }
    }
    let (status, summary) = run.interrupt();
    assert!(status.success(), "{status:?}\n{summary}");
    assert!(summary.contains("lua"), "{summary}");
}

/// Each failed activation of a backtracking script used to leave its worker thread spinning
/// (threads 6 → 12, CPU 1 % → 199 %). Now each fails at its budget and its thread ends.
#[test]
fn failed_activations_of_a_backtracking_script_leave_no_thread_behind() {
    let run = Run::start(
        "hang-threads",
        &[("lua.lua", BACKTRACKS)],
        &script("lua.lua"),
        &["--ui", "--listen", "127.0.0.1:0", "--activate", "drive"],
    );
    for _ in 0..3 {
        let (code, body) = run.api("POST", "/api/strategies/lua/activate");
        assert_eq!(code, 200, "{body}");
        let deadline = Instant::now() + PATIENCE;
        let failed = loop {
            assert!(Instant::now() < deadline, "never failed");
            let b = run.status_of("lua");
            if b["state"] == "failed" {
                break b;
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let why = failed.to_string();
        assert!(why.contains("ran past its budget"), "{why}");
    }
    let deadline = Instant::now() + PATIENCE;
    while run.workers("lua") > 0 {
        assert!(
            Instant::now() < deadline,
            "{} worker threads left",
            run.workers("lua")
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// `sim` of a file whose script backtracks at its top level used to hang before the first
/// step until Ctrl-C; now it ends at once with the script's line.
#[test]
fn sim_of_a_script_that_would_hang_at_start_ends_with_its_line() {
    let dir = temp_path("hang-sim");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("lua.lua"), BACKTRACKS).unwrap();
    let xml = format!(
        r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" confidence="1" period="16ms" />
  <entity xsi:type="AbstractRobot" id="r1" positionId="vision"><maxspeed>1</maxspeed><maxspeed>1</maxspeed><maxspeed>1</maxspeed></entity>
{}
  <simulation seed="1"><place entity="r1" x="0" y="0" /></simulation>
</application>
"#,
        script("lua.lua")
    );
    std::fs::write(dir.join("app.xml"), xml).unwrap();
    let (status, stderr) = bounded(&dir.join("app.xml"), &["sim", "--for", "1s"]);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("cannot activate \"lua\"")
            && stderr.contains("lua.lua:3: the script ran past its budget"),
        "{stderr}"
    );
}

/// The binary with `args` and `file`, killed (failing the test) if it has not ended within
/// [`PATIENCE`]; its status and stderr.
fn bounded(file: &Path, args: &[&str]) -> (std::process::ExitStatus, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_easyrobots"))
        .arg(args[0])
        .arg(file)
        .args(&args[1..])
        .env("NO_COLOR", "1")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = stderr.read_to_string(&mut s);
        s
    });
    let deadline = Instant::now() + PATIENCE;
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("still running after {PATIENCE:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    (status, reader.join().unwrap())
}

/// In `sim --ui`, an activation from the API used to build the behaviour on the loop, and the
/// simulated tick then waited for its start: the page froze for a JVM's start. Now the driver
/// holds simulated time while user code starts — the run still replays — and serves its inbox
/// meanwhile.
#[test]
fn a_simulation_holds_its_clock_while_user_code_starts_and_serves_requests_meanwhile() {
    use easyrobots_runtime::driver::Command;
    use easyrobots_runtime::registry::Registry;
    use easyrobots_user::offload::{offloader, Timing};
    use std::sync::{Arc, Mutex};

    let xml = r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" confidence="1" period="10ms" />
  <entity xsi:type="AbstractRobot" id="r1" positionId="vision"><maxspeed>1</maxspeed><maxspeed>1</maxspeed><maxspeed>1</maxspeed></entity>
  <strategy xsi:type="RustStrategy" name="gated" id="user" period="10ms">
    <controlledRobot>r1</controlledRobot>
  </strategy>
  <simulation seed="1"><place entity="r1" x="0" y="0" /></simulation>
</application>
"#;
    let (release, gate) = mpsc::channel::<()>();
    let gate = Arc::new(Mutex::new(gate));
    let mut registry = Registry::builtin();
    registry.register_native("gated", move |_, _| {
        // Bounded: a test that never releases fails below first.
        let _ = gate.lock().unwrap().recv_timeout(Duration::from_secs(30));
        Ok(Box::new(Forward) as Box<dyn easyrobots_core::behaviour::BehaviourLogic>)
    });
    registry.set_offloader(offloader(Timing::SIMULATED));
    let mut session = crate::util::session(xml);
    session.runtime_mut().set_registry(Arc::new(registry));
    session.run_until(Duration::from_millis(50), |_| {});
    let held = session.now();
    session.activate("user").unwrap();
    // A request from another thread (the API's) is answered while the build waits.
    let inbox = session.inbox();
    let asker = std::thread::spawn(move || inbox.ask(|reply| Command::Status { reply }));
    let deadline = Instant::now() + PATIENCE;
    while !asker.is_finished() {
        assert!(
            Instant::now() < deadline,
            "the status request was never answered"
        );
        session.step(Duration::from_secs(1));
        assert_eq!(
            session.now(),
            held,
            "simulated time moved while user code started"
        );
    }
    let status = asker.join().unwrap().expect("answered");
    let user = status.behaviours.iter().find(|b| b.id == "user").unwrap();
    assert_eq!(user.status.as_deref(), Some("starting"));
    release.send(()).unwrap();
    while session.now() == held {
        assert!(Instant::now() < deadline, "time never moved on");
        session.step(Duration::from_secs(1));
    }
    // Started, it drives.
    let r1 = session.runtime().app().entities.find("r1").unwrap();
    let robot = session.runtime().robot(r1).unwrap();
    assert_eq!(robot.twist.vx, 0.5);
}

/// Drives every robot it controls at 0.5 m/s along x.
struct Forward;

impl easyrobots_core::behaviour::BehaviourLogic for Forward {
    fn tick(
        &mut self,
        tick: &easyrobots_core::behaviour::Tick<'_>,
        out: &mut easyrobots_core::behaviour::Commands,
    ) -> Result<(), easyrobots_core::behaviour::BehaviourError> {
        out.extend(
            tick.controlled
                .iter()
                .map(|&r| (r, easyrobots_core::Twist::new(0.5, 0.0, 0.0))),
        );
        Ok(())
    }
}
