//! The dashboard in a real headless browser: Debian's `chromium`, driven over WebDriver by
//! `chromedriver` (chromium-driver) with the small client below, against the real binary's
//! `sim --ui`. What is checked is what a user sees: the page's own state and its DOM.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use serde_json::{json, Value};

use crate::util::{root, TempFile};

/// Twelve robots on a 9 m × 6 m field: `tour` drives r1 round a square, `swarm` takes r2…r6
/// to the ball, `guard` walks r7…r12 along a line.
fn twelve() -> String {
    let wheels = r#"<wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />"#;
    let mut robots = String::new();
    let mut places = String::new();
    for i in 1..=12 {
        robots.push_str(&format!(
            r#"<entity xsi:type="OmnidirectionalRobot" id="r{i}" positionId="vision" maxwheelrotation="2.0">{wheels}</entity>
"#
        ));
        let (x, y) = if i <= 6 {
            (-3.5 + 0.6 * i as f64, -2.0)
        } else {
            (-3.5 + 0.6 * (i - 6) as f64, 2.0)
        };
        places.push_str(&format!(r#"<place entity="r{i}" x="{x}" y="{y}" />"#));
    }
    let ids = |r: std::ops::RangeInclusive<i32>| {
        r.map(|i| format!("<controlledRobot>r{i}</controlledRobot>"))
            .collect::<String>()
    };
    format!(
        r#"<application name="twelve" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" confidence="0.9" period="16ms" />
  <entity xsi:type="Entity" id="ball" positionId="vision" />
  {robots}
  <strategy xsi:type="WaypointsStrategy" id="tour" epsilon="0.1" loop="true" speed="0.8">
    {r1}
    <waypoint><position>-2</position><position>-1</position></waypoint>
    <waypoint><position>-2</position><position>1</position></waypoint>
    <waypoint><position>-4</position><position>1</position></waypoint>
    <waypoint><position>-4</position><position>-1</position></waypoint>
  </strategy>
  <strategy xsi:type="PotentialFieldsStrategy" id="swarm">
    {swarm}
    <field xsi:type="FieldCircle" minWidth="0.3" maxWidth="20" powStart="-1.0" powEnd="-1.0">
      <dot><id>ball</id></dot>
    </field>
  </strategy>
  <strategy xsi:type="WaypointsStrategy" id="guard" epsilon="0.1" loop="true" speed="0.5">
    {guard}
    <waypoint><position>1</position><position>2</position></waypoint>
    <waypoint><position>3.5</position><position>2</position></waypoint>
  </strategy>
  <simulation seed="3" fieldLength="9" fieldWidth="6">
    <place entity="ball" x="2.5" y="-0.5" vx="0.4" vy="0.3" />
    {places}
    <vision sensor="vision" noise="0.002" angleNoise="0.005" latency="10" dropRate="0.01" />
  </simulation>
</application>
"#,
        r1 = ids(1..=1),
        swarm = ids(2..=6),
        guard = ids(7..=12),
    )
}

// ------------------------------------------------------------------ processes

/// A child process killed (and reaped) when dropped, so a failing test leaves none behind.
struct Reaped(Child);

impl Drop for Reaped {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `easyrobots sim FILE --ui` on a free loopback port: the process and its address.
fn serve(file: &Path) -> (Reaped, String) {
    serve_on(file, "127.0.0.1:0")
}

/// `easyrobots sim FILE --ui --listen LISTEN`: the process and the address it prints.
fn serve_on(file: &Path, listen: &str) -> (Reaped, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_easyrobots"))
        .arg("sim")
        .arg(file)
        // Long enough that "as fast as possible" (hundreds of times real time here) cannot
        // reach the end while a test runs, yet bounded should the guard never kill it.
        .args(["--ui", "--listen", listen, "--for", "1000h"])
        .current_dir(root())
        .env("NO_COLOR", "1")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start easyrobots");
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut addr = None;
    let mut seen = String::new();
    for _ in 0..100 {
        let mut line = String::new();
        if stderr.read_line(&mut line).unwrap_or(0) == 0 {
            break;
        }
        seen.push_str(&line);
        if let Some(a) = line.trim().strip_prefix("API on http://") {
            addr = Some(a.to_owned());
            break;
        }
    }
    let addr = addr.unwrap_or_else(|| panic!("no `API on` line; stderr:\n{seen}"));
    // Keep reading stderr so the child never blocks on a full pipe.
    std::thread::spawn(move || {
        let mut sink = String::new();
        let _ = stderr.read_to_string(&mut sink);
    });
    (Reaped(child), addr)
}

/// A program on the PATH (or in /usr/bin), or a failure that says how to get it.
fn program(name: &str) -> PathBuf {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .chain([PathBuf::from("/usr/bin")])
        .map(|d| d.join(name))
        .find(|p| p.is_file())
        .unwrap_or_else(|| {
            panic!(
                "`{name}` is not installed: the dashboard test needs Debian's chromium and \
                 chromium-driver. Run scripts/test, which installs them \
                 (apt-get install chromium chromium-driver)"
            )
        })
}

// ------------------------------------------------------------------ HTTP and WebDriver

/// One HTTP/1.1 request with a JSON body on its own connection: the status and the body.
fn http(addr: &str, method: &str, path: &str, body: Option<&Value>) -> (u16, String) {
    let mut s = TcpStream::connect(addr).unwrap_or_else(|e| panic!("connect {addr}: {e}"));
    s.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    let body = body.map(Value::to_string).unwrap_or_default();
    write!(
        s,
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\n\
         Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
    .unwrap();
    // chromedriver keeps the connection open whatever we ask: read exactly Content-Length.
    let mut reader = BufReader::new(s);
    let mut status_line = String::new();
    reader.read_line(&mut status_line).unwrap();
    let status = status_line
        .split(' ')
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let mut length = None;
    for _ in 0..100 {
        let mut line = String::new();
        if reader.read_line(&mut line).unwrap() == 0 || line.trim().is_empty() {
            break;
        }
        if let Some((k, v)) = line.split_once(':') {
            if k.eq_ignore_ascii_case("content-length") {
                length = v.trim().parse::<usize>().ok();
            }
        }
    }
    let mut raw = Vec::new();
    match length {
        Some(n) => {
            raw.resize(n, 0);
            reader.read_exact(&mut raw).unwrap();
        }
        None => {
            reader.read_to_end(&mut raw).unwrap();
        }
    }
    (status, String::from_utf8_lossy(&raw).into_owned())
}

/// The status and `Content-Type` of a GET, read from the raw response head.
fn content_type(addr: &str, path: &str) -> (u16, String) {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut raw = String::new();
    s.read_to_string(&mut raw).unwrap();
    let status = raw
        .split(' ')
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let kind = raw
        .lines()
        .take_while(|l| !l.is_empty())
        .find_map(|l| l.strip_prefix("content-type: "))
        .unwrap_or_default()
        .to_owned();
    (status, kind)
}

/// A WebDriver session on a headless chromium of its own.
struct Browser {
    driver: String,
    session: String,
    _chromedriver: Reaped,
}

const ELEMENT: &str = "element-6066-11e4-a52e-4f735466cecf";

impl Browser {
    /// A browser on the dashboard at `addr`, once the page has taken in a few states.
    fn dashboard(addr: &str) -> Browser {
        let b = Browser::start();
        b.open(&format!("http://{addr}/"));
        b.wait(
            "the page got states",
            200,
            "return !!window.dash && dash.states > 3",
        );
        b
    }

    fn start() -> Browser {
        let chromedriver = program("chromedriver");
        let chromium = program("chromium");
        let port = TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .expect("a free port")
            .port();
        let child = Command::new(chromedriver)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start chromedriver");
        let child = Reaped(child);
        let driver = format!("127.0.0.1:{port}");
        let mut ready = false;
        for _ in 0..200 {
            if TcpStream::connect(&driver).is_ok() {
                ready = http(&driver, "GET", "/status", None)
                    .1
                    .contains("\"ready\":true");
                if ready {
                    break;
                }
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        assert!(ready, "chromedriver did not become ready on {driver}");
        let caps = json!({"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {
                "binary": chromium,
                "args": ["--headless=new", "--no-sandbox", "--disable-gpu",
                         "--disable-dev-shm-usage", "--window-size=1600,1000",
                         "--hide-scrollbars", "--force-device-scale-factor=1"]
            }
        }}});
        let (status, body) = http(&driver, "POST", "/session", Some(&caps));
        assert_eq!(status, 200, "new session: {body}");
        let v: Value = serde_json::from_str(&body).unwrap();
        let session = v["value"]["sessionId"].as_str().unwrap().to_owned();
        Browser {
            driver,
            session,
            _chromedriver: child,
        }
    }

    /// A WebDriver command; its `value`, or a failure with WebDriver's message.
    fn call(&self, method: &str, path: &str, body: Option<Value>) -> Value {
        let path = format!("/session/{}{path}", self.session);
        let (status, text) = http(&self.driver, method, &path, body.as_ref());
        let v: Value =
            serde_json::from_str(&text).unwrap_or_else(|e| panic!("{method} {path}: {e}: {text}"));
        assert_eq!(status, 200, "{method} {path}: {}", v["value"]);
        v["value"].clone()
    }

    fn open(&self, url: &str) {
        self.call("POST", "/url", Some(json!({ "url": url })));
    }

    /// Runs `script` (a function body) in the page and gives its return value.
    fn js(&self, script: &str) -> Value {
        self.call(
            "POST",
            "/execute/sync",
            Some(json!({"script": script, "args": []})),
        )
    }

    /// The element `css` selects, waited for (panels are built a moment after the states).
    fn element(&self, css: &str) -> String {
        let query = format!("return !!document.querySelector({})", json!(css));
        self.wait(&format!("an element {css}"), 50, &query);
        let v = self.call(
            "POST",
            "/element",
            Some(json!({"using": "css selector", "value": css})),
        );
        v[ELEMENT]
            .as_str()
            .unwrap_or_else(|| panic!("no element {css}: {v}"))
            .to_owned()
    }

    fn click(&self, css: &str) {
        let e = self.element(css);
        self.call("POST", &format!("/element/{e}/click"), Some(json!({})));
    }

    /// Presses and releases one key (a WebDriver key code such as `\u{E00C}`, Escape).
    fn key(&self, key: &str) {
        self.call(
            "POST",
            "/actions",
            Some(
                json!({"actions": [{"type": "key", "id": "keyboard", "actions": [
                {"type": "keyDown", "value": key}, {"type": "keyUp", "value": key}]}]}),
            ),
        );
    }

    /// Drags with the mouse from one point to another, in pixels from `css`'s top left.
    fn drag(&self, css: &str, from: (f64, f64), to: (f64, f64)) {
        let e = self.element(css);
        let rect = self.call("GET", &format!("/element/{e}/rect"), None);
        let (w, h) = (
            rect["width"].as_f64().unwrap(),
            rect["height"].as_f64().unwrap(),
        );
        // Pointer offsets are from the element's centre.
        let at = |(x, y): (f64, f64)| ((x - w / 2.0).round() as i64, (y - h / 2.0).round() as i64);
        let (a, b) = (at(from), at(to));
        let origin = json!({ ELEMENT: e });
        let mut steps = vec![
            json!({"type": "pointerMove", "origin": origin, "x": a.0, "y": a.1}),
            json!({"type": "pointerDown", "button": 0}),
        ];
        for k in 1..=10 {
            let x = a.0 + (b.0 - a.0) * k / 10;
            let y = a.1 + (b.1 - a.1) * k / 10;
            steps.push(
                json!({"type": "pointerMove", "duration": 30, "origin": origin, "x": x, "y": y}),
            );
        }
        steps.push(json!({"type": "pointerUp", "button": 0}));
        self.call(
            "POST",
            "/actions",
            Some(json!({"actions": [{"type": "pointer", "id": "mouse",
                "parameters": {"pointerType": "mouse"}, "actions": steps}]})),
        );
    }

    /// A PNG of the window, saved under target/dashboard/.
    fn screenshot(&self, name: &str) -> PathBuf {
        let b64 = self.call("GET", "/screenshot", None);
        let png = base64(b64.as_str().unwrap());
        assert_eq!(&png[1..4], b"PNG", "a PNG");
        let dir = root().join("target").join("dashboard");
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        std::fs::write(&path, png).unwrap();
        path
    }

    /// Polls `script` (returning a boolean) until it is true; fails with `what` after `tries`.
    /// A script error (say, on an element not built yet) counts as "not yet".
    fn wait(&self, what: &str, tries: u32, script: &str) {
        let path = format!("/session/{}/execute/sync", self.session);
        let body = json!({"script": script, "args": []});
        let mut last = Value::Null;
        for _ in 0..tries {
            let (_, text) = http(&self.driver, "POST", &path, Some(&body));
            last = serde_json::from_str::<Value>(&text).unwrap_or_default()["value"].clone();
            if last == json!(true) {
                return;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        panic!(
            "{what}: still not so after {tries} tries (last: {last}); the page's notifications: {}; its state: {}",
            self.js("return [...document.querySelectorAll('.toast')].map(t => t.textContent)"),
            self.js("return window.dash && dash.state")
        );
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = http(
            &self.driver,
            "DELETE",
            &format!("/session/{}", self.session),
            None,
        );
    }
}

/// Standard base64 (the screenshots WebDriver sends).
fn base64(text: &str) -> Vec<u8> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    };
    let bytes: Vec<u8> = text
        .bytes()
        .filter(|c| !c.is_ascii_whitespace() && *c != b'=')
        .collect();
    let mut out = Vec::with_capacity(bytes.len() * 3 / 4);
    for chunk in bytes.chunks(4) {
        let mut n = 0u32;
        for (i, c) in chunk.iter().enumerate() {
            n |= u32::from(value(*c)) << (18 - 6 * i);
        }
        let full = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&full[..chunk.len() - 1]);
    }
    out
}

#[test]
fn base64_decodes_what_the_rfc_says() {
    // RFC 4648 §10.
    assert_eq!(base64("Zm9vYmFy"), b"foobar");
    assert_eq!(base64("Zm9vYg=="), b"foob");
    assert_eq!(base64("Zm9vYmE="), b"fooba");
}

// ------------------------------------------------------------------ the tests

/// The page's latest state of robot `id`: x, y, whether its wheels are all at zero, and t.
fn robot(b: &Browser, id: &str) -> (f64, f64, bool, f64) {
    let v = b.js(&format!(
        "const s = dash.state; const e = s.entities.find(e => e.id === '{id}');
         const r = s.robots.find(r => r.id === '{id}');
         return [e.pose[0], e.pose[1], (r.limited || []).every(w => w === 0), s.t];"
    ));
    let n = |i: usize| v[i].as_f64().unwrap();
    (n(0), n(1), v[2].as_bool().unwrap(), n(3))
}

/// Driver time in the page's latest state.
fn page_t(b: &Browser) -> f64 {
    b.js("return dash.state.t").as_f64().unwrap()
}

/// Waits until the page's driver time is `dt` past `t0` (bounded).
fn wait_sim(b: &Browser, t0: f64, dt: f64) {
    b.wait(
        &format!("simulated time past {}", t0 + dt),
        300,
        &format!("return dash.state.t >= {}", t0 + dt),
    );
}

#[test]
fn the_dashboard_toggles_a_behaviour_moves_the_robot_and_stop_all_stops_everything() {
    let file = TempFile::with("twelve.xml", &twelve());
    let (mut sim, addr) = serve(file.path());
    let b = Browser::dashboard(&addr);

    // Smoothness: rAF frames counted over a few seconds of twelve robots moving. Recorded
    // (docs/PERFORMANCE.md), not asserted against a threshold: a busy machine is slower.
    let counters = "return [dash.frames, performance.now(), dash.states, dash.drawMs]";
    let before = b.js(counters);
    std::thread::sleep(Duration::from_secs(4));
    let after = b.js(counters);
    let frames = after[0].as_f64().unwrap() - before[0].as_f64().unwrap();
    let seconds = (after[1].as_f64().unwrap() - before[1].as_f64().unwrap()) / 1000.0;
    let states = after[2].as_f64().unwrap() - before[2].as_f64().unwrap();
    let fps = frames / seconds;
    assert!(frames > 0.0, "the page drew no frame in {seconds} s");
    let per_frame = (after[3].as_f64().unwrap() - before[3].as_f64().unwrap()) / frames;
    let figure = format!(
        "dashboard, 12 robots: {fps:.1} frames/s drawn, {per_frame:.2} ms of script per frame, \
         {:.1} states/s received, over {seconds:.1} s\n",
        states / seconds
    );
    eprint!("{figure}");
    std::fs::create_dir_all(root().join("target/dashboard")).unwrap();
    std::fs::write(root().join("target/dashboard/fps.txt"), &figure).unwrap();
    let n = b.js("return document.querySelectorAll('#robots [data-robot]').length");
    assert_eq!(n, json!(12), "a row per robot");
    // The header names the application, though the page opened after its start.
    b.wait(
        "the application's name in the header",
        20,
        "return document.getElementById('app-name').textContent === 'twelve'",
    );
    // Named there, not in a notification: nothing was replaced.
    let toasts = b.js("return document.getElementById('toasts').textContent");
    assert!(
        !toasts
            .as_str()
            .unwrap()
            .contains("application twelve running"),
        "{toasts}"
    );
    b.screenshot("twelve.png");

    // The walls are the file's 9 m × 6 m field: the canvas is laid out on them.
    assert_eq!(
        b.js("return [bounds.x0, bounds.x1, bounds.y0, bounds.y1, bounds.walls]"),
        json!([-4.5, 4.5, -3, 3, true])
    );
    // Field vectors and raw detections on: the page asks for swarm's field and draws it.
    b.click("label:has([data-layer=vectors])");
    b.click("label:has([data-layer=detections])");
    b.wait(
        "swarm's field vectors fetched",
        100,
        "const f = fieldVectors.get('swarm'); return !!f && f.robot === 'r2' && f.points.length === 37 * 25",
    );
    b.screenshot("layers.png");
    b.click("label:has([data-layer=vectors])");
    b.click("label:has([data-layer=detections])");

    // The toggle: tour is active at start; off, r1 is sent zero and the page says inactive.
    let state = "document.querySelector('[data-behaviour=tour] .state').textContent";
    b.wait(
        "tour active at start",
        50,
        &format!("return {state} === 'active'"),
    );
    b.click("[data-behaviour=tour] .switch");
    b.wait(
        "tour shown inactive",
        100,
        &format!("return {state} === 'inactive'"),
    );
    b.wait(
        "r1's wheels at zero",
        100,
        "const r = dash.state.robots.find(r => r.id === 'r1'); return r.owner === null && r.limited.every(w => w === 0)",
    );
    // Moved 2 m from the tour's first waypoint (-2, -1), whatever it reached while the page
    // opened: on again, it must come nearer (a robot already at that waypoint would go on to
    // the next one, away from it).
    let (status, body) = http(
        &addr,
        "POST",
        "/api/sim/entities/r1/pose",
        Some(&json!({"pose": [0.0, -1.0, 0.0]})),
    );
    assert_eq!(status, 200, "{body}");
    b.wait(
        "r1 seen where it was put",
        100,
        "const p = dash.state.entities.find(e => e.id === 'r1').pose; return !!p && Math.hypot(p[0], p[1] + 1) < 0.05",
    );
    let t0 = page_t(&b);
    let (x0, y0, _, _) = robot(&b, "r1");
    wait_sim(&b, t0, 0.5);
    let (x1, y1, _, t1) = robot(&b, "r1");
    assert!(
        (x1 - x0).hypot(y1 - y0) < 0.02,
        "r1 moved while its behaviour was off: ({x0}, {y0}) → ({x1}, {y1})"
    );

    // On again: r1 drives towards its first waypoint (-2, -1) at 0.8 m/s.
    b.click("[data-behaviour=tour] .switch");
    b.wait(
        "tour shown active",
        100,
        &format!("return {state} === 'active'"),
    );
    let t0 = page_t(&b);
    wait_sim(&b, t0, 1.0);
    let (x2, y2, still, t2) = robot(&b, "r1");
    let moved = (x2 - x1).hypot(y2 - y1);
    assert!(!still, "r1's wheels turn");
    // At rest since t1, then at most 0.8 m/s: well over 0.2 m in the second after activation,
    // and no more than 0.8 m/s × (t2 − t1) plus the vision noise.
    assert!(
        moved > 0.2 && moved < 0.8 * (t2 - t1) + 0.02,
        "r1 moved {moved} m from t = {t1} to {t2}"
    );
    let before_d = (x1 + 2.0).hypot(y1 + 1.0);
    let after_d = (x2 + 2.0).hypot(y2 + 1.0);
    assert!(
        after_d < before_d,
        "r1 went towards (-2, -1): {before_d} → {after_d}"
    );
    b.screenshot("moving.png");

    // A state older than the newest (overtaken on the stream, as the fresh state after a lag
    // can overtake a queued one) is dropped: the history neither goes back nor starts again.
    let kept = b.js(
        "const n = frames.length, t = dash.state.t, first = frames[0].t;
         onState(Object.assign({}, dash.state, {t: t - 0.5}));
         return [frames.length === n, dash.state.t === t, frames[0].t === first]",
    );
    assert_eq!(
        kept,
        json!([true, true, true]),
        "an older state was taken in"
    );

    // The timeline: a click on it replays the past on the field (r1 drawn where it was, well
    // away from where it is now); "live" returns. The instant clicked is the one at least
    // 1.5 s back where r1 was farthest from where it is now: r1 tours a loop, so a fixed spot
    // on the timeline could find it, on a slow machine, back near where it is.
    let x = b
        .js(
            "const i = epoch.index.get('r1'); const now = dash.state.entities[i].pose;
         const { t0, t1 } = tlRange();
         let far = 0, at = t0;
         for (const f of frames) {
           if (f.t > t1 - 1.5) break;
           const d = Math.hypot(f.poses[3 * i] - now[0], f.poses[3 * i + 1] - now[1]);
           if (d > far) { far = d; at = f.t; }
         }
         const w = tl.getBoundingClientRect().width;
         return TL_LABEL + ((at - t0) / Math.max(t1 - t0, 1e-6)) * (w - TL_LABEL);",
        )
        .as_f64()
        .unwrap();
    b.drag("#timeline", (x, 20.0), (x + 1.0, 20.0));
    b.wait("replaying", 20, "return dash.replaying");
    let label = b.js("return document.getElementById('replay-label').textContent");
    assert!(
        label.as_str().unwrap().starts_with("replay: t ="),
        "{label}"
    );
    let replay = b.js(
        "const i = epoch.index.get('r1'); const f = frames[frameAt(dash.drawnT)];
         const now = dash.state.entities[i].pose;
         return [dash.drawnT, dash.state.t, Math.hypot(f.poses[3 * i] - now[0], f.poses[3 * i + 1] - now[1])]",
    );
    let (drawn, live, apart) = (
        replay[0].as_f64().unwrap(),
        replay[1].as_f64().unwrap(),
        replay[2].as_f64().unwrap(),
    );
    assert!(drawn < live - 1.0, "replaying t = {drawn} at t = {live}");
    assert!(
        apart > 0.2,
        "the replayed r1 is {apart} m from the live one"
    );
    b.screenshot("replay.png");
    b.click("#live");
    b.wait(
        "live again",
        20,
        "return !dash.replaying && dash.drawnT === dash.state.t",
    );

    // The big button: every behaviour inactive, every robot's wheels at zero, nothing moves.
    b.click("#stop-all");
    b.wait(
        "every behaviour shown inactive",
        100,
        "return [...document.querySelectorAll('#behaviours .state')].every(e => e.textContent === 'inactive')",
    );
    b.wait(
        "every robot's wheels at zero",
        100,
        "return dash.state.robots.every(r => r.owner === null && (r.limited || []).every(w => w === 0))",
    );
    let toast = b.js("return document.getElementById('toasts').textContent");
    assert!(toast.as_str().unwrap().contains("stopped"), "{toast}");
    let t0 = page_t(&b);
    let (x3, y3, _, _) = robot(&b, "r1");
    wait_sim(&b, t0, 0.5);
    let (x4, y4, _, _) = robot(&b, "r1");
    assert!(
        (x4 - x3).hypot(y4 - y3) < 0.02,
        "r1 still moves after stop-all"
    );
    b.screenshot("stopped.png");

    // The shortcut: Esc on the page stops as the button does.
    b.click("[data-behaviour=guard] .switch");
    b.wait(
        "guard active",
        100,
        "return dash.state.behaviours.find(b => b.id === 'guard').state === 'active'",
    );
    b.key("\u{E00C}");
    b.wait(
        "Esc stopped guard",
        100,
        "return dash.state.behaviours.every(b => b.state === 'inactive')",
    );
    // Its switch, which kept the focus from the click, shows it off too.
    b.wait(
        "guard's switch off",
        20,
        "return document.querySelector('[data-toggle=guard]').checked === false",
    );

    // Layers persist: ids off, reload, still off (and the canvas says so by drawing none).
    let ids = "document.querySelector('[data-layer=ids]').checked";
    assert_eq!(
        b.js(&format!("return {ids}")),
        json!(true),
        "ids on by default"
    );
    b.click("label:has([data-layer=ids])");
    assert_eq!(b.js(&format!("return {ids}")), json!(false));
    b.open(&format!("http://{addr}/"));
    b.wait(
        "the page got states again",
        200,
        "return !!window.dash && dash.states > 3",
    );
    assert_eq!(
        b.js(&format!("return {ids}")),
        json!(false),
        "the layer stays off after a reload"
    );
    b.click("label:has([data-layer=ids])");

    // A small window (1024 × 700): the header wraps, and the page still fits, STOP ALL and
    // the timeline's bottom in sight, nothing to scroll to.
    b.call(
        "POST",
        "/window/rect",
        Some(json!({"width": 1024, "height": 700})),
    );
    let fits = "const r = (id) => document.getElementById(id).getBoundingClientRect();
        return document.documentElement.scrollHeight <= innerHeight
            && r('stop-all').bottom <= innerHeight && r('stop-all').right <= innerWidth
            && r('timeline').bottom <= innerHeight && innerWidth <= 1024";
    b.wait("the page fits in 1024 × 700", 20, fits);
    b.screenshot("small.png");

    // The run ends: the page says the connection is lost and keeps trying.
    let _ = sim.0.kill();
    let _ = sim.0.wait();
    b.wait(
        "a lost-connection banner",
        100,
        "const b = document.getElementById('banner'); return !b.hidden && b.textContent.includes('connection to the run lost')",
    );
    b.wait("the page with its banner fits", 20, fits);
    b.screenshot("disconnected.png");

    // The run comes back on the same address: the page reconnects by itself.
    let (_again, again) = serve_on(file.path(), &addr);
    assert_eq!(again, addr);
    b.wait(
        "the banner gone and a notification of the reconnection",
        200,
        "return document.getElementById('banner').hidden && document.getElementById('toasts').textContent.includes('reconnected')",
    );
    // Its time began again: the page's history is the new run's alone, in order (the
    // timeline, trails and plots would otherwise draw the old run's end into the new one).
    b.wait(
        "the history starts afresh",
        100,
        "return frames.length > 5 && frames[frames.length - 1].t === dash.state.t
            && frames.every((f, i) => i === 0 || f.t > frames[i - 1].t)",
    );
}

#[test]
fn in_sim_a_controller_is_shown_unused_not_waiting() {
    // examples/grsim.xml has a GrSimController; `sim` drives its robot itself.
    let (_sim, addr) = serve(Path::new("examples/grsim.xml"));
    let b = Browser::start();
    b.open(&format!("http://{addr}/"));
    let row = "document.querySelector('#controllers .row')";
    b.wait(
        "the controller's row",
        100,
        &format!("return !!{row} && {row}.textContent.includes('grsim')"),
    );
    b.wait(
        "shown not used, with a grey dot",
        20,
        &format!(
            "return {row}.querySelector('.health').textContent === 'not used in sim'
                && {row}.querySelector('.dot').className === 'dot'"
        ),
    );
}

#[test]
fn a_slow_camera_between_two_frames_is_shown_healthy_not_late() {
    // A 5 Hz camera: its last measurement is up to 200 ms old between frames, which is normal
    // for it; "late" is three of its periods.
    let dir = TempDir::new("slow");
    let file = dir.file(
        "slow.xml",
        &one_robot("slow", "").replace(r#"period="16ms""#, r#"period="200ms""#),
    );
    let (_sim, addr) = serve(&file);
    let b = Browser::dashboard(&addr);
    let dot = "document.querySelector('[data-sensor=vision] .dot').className";
    b.wait(
        "the camera's rate reported (once a second)",
        100,
        "return rates.get('vision') > 0",
    );
    let mut seen_old = 0;
    for _ in 0..30 {
        // The panel redrawn now, from the newest state, whatever the phase of its 5 Hz refresh
        // (in step with a 5 Hz camera, it could keep seeing one age).
        let v = b.js(&format!(
            "updatePanels(); return [{dot}, latest.sensors.find(s => s.id === 'vision').age]"
        ));
        assert_eq!(v[0], json!("dot ok"), "{v}");
        if v[1].as_f64().unwrap() > 0.1 {
            seen_old += 1;
        }
        std::thread::sleep(std::time::Duration::from_millis(40));
    }
    // Shown green at ages over 100 ms, where a fixed 100 ms rule would say late.
    assert!(seen_old > 0, "never saw the camera's age over 100 ms");
}

/// A directory of its own in the temporary directory, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> TempDir {
        let d = crate::util::temp_path(name);
        std::fs::create_dir_all(&d).unwrap();
        TempDir(d)
    }

    fn file(&self, name: &str, text: &str) -> PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// One robot and `behaviours` (XML), for the smaller tests.
fn one_robot(name: &str, behaviours: &str) -> String {
    format!(
        r#"<application name="{name}" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" confidence="0.9" period="16ms" />
  <entity xsi:type="Entity" id="ball" positionId="vision" />
  <entity xsi:type="OmnidirectionalRobot" id="rover" positionId="vision" maxwheelrotation="2.0">
    <wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
  </entity>
  {behaviours}
  <simulation seed="1" fieldLength="6" fieldWidth="4">
    <place entity="rover" x="-1" y="0" />
    <place entity="ball" x="1" y="0.5" />
    <vision sensor="vision" />
  </simulation>
</application>
"#
    )
}

#[test]
fn the_dashboard_shows_a_failed_behaviour_and_loads_another_application_or_says_why_not() {
    let dir = TempDir::new("apps");
    dir.file(
        "boom.lua",
        "function speeds(positions, speeds) error('boom: the script gave up') end\n",
    );
    let main = dir.file(
        "main.xml",
        &one_robot(
            "main",
            r#"<strategy xsi:type="ScriptStrategy" id="boom" filePath="boom.lua" period="16ms">
    <controlledRobot>rover</controlledRobot></strategy>"#,
        ),
    );
    // Two behaviours for one robot: the first starts, the second waits (it would conflict).
    dir.file(
        "other.xml",
        &one_robot(
            "other",
            r#"<strategy xsi:type="WaypointsStrategy" id="square" epsilon="0.1" loop="true" speed="0.5">
    <controlledRobot>rover</controlledRobot>
    <waypoint><position>0</position><position>0</position></waypoint></strategy>
  <strategy xsi:type="WaypointsStrategy" id="second" epsilon="0.1" loop="true" speed="0.5">
    <controlledRobot>rover</controlledRobot>
    <waypoint><position>1</position><position>0</position></waypoint></strategy>"#,
        ),
    );
    dir.file(
        "broken.xml",
        &one_robot(
            "broken",
            r#"<strategy xsi:type="WaypointsStrategy" id="square" speed="0.5">
    <controlledRobot>rovr</controlledRobot>
    <waypoint><position>0</position><position>0</position></waypoint></strategy>"#,
        ),
    );
    let (_sim, addr) = serve(&main);
    let b = Browser::dashboard(&addr);

    // The script fails at its first tick: its row says failed, and why.
    let row = "document.querySelector('[data-behaviour=boom]')";
    b.wait(
        "boom shown failed with its error",
        100,
        &format!("const r = {row}; return r.querySelector('.state').textContent === 'failed' && r.querySelector('.err').textContent.includes('boom: the script gave up')"),
    );
    // It failed before the page opened: the page tells so all the same.
    b.wait(
        "a notification of the failure from before the page opened",
        50,
        "return [...document.querySelectorAll('.toast.bad')].some(t => t.textContent.startsWith('behaviour boom failed') && t.textContent.includes('boom: the script gave up'))",
    );
    b.js("for (const t of [...document.querySelectorAll('.toast')]) t.remove(); recentNotes.clear(); return true");
    // Switched on again it fails again, and this time the page was there to be told.
    b.click("[data-behaviour=boom] .switch");
    b.wait(
        "a notification that boom failed",
        100,
        "return [...document.querySelectorAll('.toast.bad')].some(t => t.textContent.startsWith('behaviour boom failed') && t.textContent.includes('boom: the script gave up'))",
    );
    b.screenshot("failed.png");

    // Loading: a file that is not there, one that does not load, then one that does.
    let load = |path: &str| {
        b.js(&format!(
            "document.getElementById('load-path').value = {}; return true",
            json!(path)
        ));
        b.click("#load-form button");
    };
    load("missing.xml");
    b.wait(
        "a notification that missing.xml is not there",
        50,
        "return document.getElementById('toasts').textContent.includes('cannot load missing.xml')",
    );
    load("../../etc/passwd");
    b.wait(
        "a notification that the path is outside",
        50,
        "return document.getElementById('toasts').textContent.includes('outside the applications directory')",
    );
    load("broken.xml");
    b.wait(
        "the diagnostics of broken.xml, with the did-you-mean",
        50,
        "return [...document.querySelectorAll('.toast pre')].some(p => p.textContent.includes('did you mean `rover`?'))",
    );
    b.screenshot("load-error.png");
    assert_eq!(
        b.js("return dash.state.behaviours.map(b => b.id)"),
        json!(["boom"]),
        "a file that does not load leaves the run alone"
    );
    load("other.xml");
    b.wait(
        "other's behaviour in the panel",
        100,
        "return [...document.querySelectorAll('#behaviours [data-behaviour]')].map(r => r.dataset.behaviour).join() === 'square,second'",
    );
    b.wait(
        "the answer to the page's load notified",
        50,
        "return document.getElementById('toasts').textContent.includes('loaded other')",
    );
    // Said once: the `application` event of the page's own load adds no second notification
    // (given the event time to come).
    std::thread::sleep(std::time::Duration::from_millis(500));
    let toasts = b.js("return document.getElementById('toasts').textContent");
    assert!(
        !toasts
            .as_str()
            .unwrap()
            .contains("application other running"),
        "{toasts}"
    );
    // A replacement asked by someone else (another page, a script) is notified from its event.
    let load_by_api = |path: &str| {
        let (status, body) = http(&addr, "POST", "/api/load", Some(&json!({ "path": path })));
        assert_eq!(status, 200, "{body}");
    };
    load_by_api("main.xml");
    b.wait(
        "a notification that main runs again",
        50,
        "return document.getElementById('toasts').textContent.includes('application main running')",
    );
    load_by_api("other.xml");
    b.wait(
        "other's behaviour in the panel again",
        100,
        "return [...document.querySelectorAll('#behaviours [data-behaviour]')].map(r => r.dataset.behaviour).join() === 'square,second'",
    );

    // A refused switch flips back and says why: square on (a loaded file starts with every
    // behaviour off), then second, which wants square's robot.
    b.click("[data-behaviour=square] .switch");
    b.wait(
        "square active, second not",
        50,
        "return dash.state.behaviours.map(b => b.state).join() === 'active,inactive'",
    );
    b.click("[data-behaviour=second] .switch");
    b.wait(
        "a notification of the conflict, with what to do",
        50,
        "return [...document.querySelectorAll('.toast.bad')].some(t => t.textContent.startsWith('cannot activate second') && t.textContent.includes('deactivate \"square\" first'))",
    );
    assert_eq!(
        b.js("return document.querySelector('[data-toggle=second]').checked"),
        json!(false),
        "the switch is back off"
    );
    assert_eq!(
        b.js("return dash.state.behaviours.map(b => b.state)"),
        json!(["active", "inactive"])
    );
}

#[test]
fn behind_a_token_the_pages_are_served_without_it_and_the_page_uses_the_one_in_its_url() {
    let dir = TempDir::new("token");
    let main = dir.file(
        "main.xml",
        &one_robot(
            "main",
            r#"<strategy xsi:type="WaypointsStrategy" id="square" epsilon="0.1" loop="true" speed="0.5">
    <controlledRobot>rover</controlledRobot>
    <waypoint><position>0</position><position>0</position></waypoint></strategy>"#,
        ),
    );
    let mut child = Command::new(env!("CARGO_BIN_EXE_easyrobots"))
        .arg("sim")
        .arg(&main)
        .args([
            "--ui",
            "--listen",
            "0.0.0.0:0",
            "--token",
            "s3cret",
            "--for",
            "10min",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start easyrobots");
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let _sim = Reaped(child);
    let mut line = String::new();
    for _ in 0..100 {
        line.clear();
        if stderr.read_line(&mut line).unwrap_or(0) == 0 || line.starts_with("API on") {
            break;
        }
    }
    let port = line
        .split_whitespace()
        .nth(2)
        .and_then(|a| a.rsplit(':').next())
        .unwrap_or_else(|| panic!("no address in {line:?}"))
        .to_owned();
    let addr = format!("127.0.0.1:{port}");

    // The page and its assets hold no data: no token needed. The API does need it.
    let (status, page) = http(&addr, "GET", "/", None);
    assert_eq!(status, 200);
    assert!(page.contains(r#"<canvas id="field""#), "{page}");
    for (path, expected) in [
        ("/", "text/html; charset=utf-8"),
        ("/assets/app.js", "text/javascript; charset=utf-8"),
        ("/assets/style.css", "text/css; charset=utf-8"),
    ] {
        assert_eq!(
            content_type(&addr, path),
            (200, expected.to_owned()),
            "{path}"
        );
    }
    let (status, body) = http(&addr, "POST", "/", None);
    assert_eq!(status, 405, "{body}");
    assert!(body.contains("use GET"), "{body}");
    let (status, body) = http(&addr, "GET", "/assets/app.jss", None);
    assert_eq!(status, 404);
    assert!(body.contains("did you mean `app.js`?"), "{body}");
    assert_eq!(http(&addr, "GET", "/api/state", None).0, 401);

    let b = Browser::start();
    b.open(&format!("http://{addr}/"));
    b.wait(
        "a banner that asks for the token",
        100,
        "const b = document.getElementById('banner'); return !b.hidden && b.textContent.includes('?token=')",
    );
    // Said once: what was refused, then what to do.
    let text = b.js("return document.getElementById('banner').textContent");
    let text = text.as_str().unwrap();
    assert!(
        text.starts_with("this API needs a bearer token — open the page as /?token=TOKEN"),
        "{text}"
    );
    assert_eq!(text.matches("given with --token").count(), 1, "{text}");
    b.open(&format!("http://{addr}/?token=s3cret"));
    b.wait(
        "states with the token",
        200,
        "return !!window.dash && dash.states > 3",
    );
    // Kept for the tab: the bare URL works now, and a toggle (a POST) carries the token too.
    b.open(&format!("http://{addr}/"));
    b.wait(
        "states after a reload",
        200,
        "return !!window.dash && dash.states > 3",
    );
    b.click("[data-behaviour=square] .switch");
    b.wait(
        "square deactivated through the token",
        100,
        "return dash.state.behaviours[0].state === 'inactive'",
    );
}

#[test]
fn the_simulation_controls_pause_step_drag_and_save_the_scene() {
    let dir = TempDir::new("sim");
    let main = dir.file("main.xml", &one_robot("main", ""));
    let (_sim, addr) = serve(&main);
    let b = Browser::dashboard(&addr);
    assert_eq!(
        b.js("return document.getElementById('sim-controls').hidden"),
        json!(false),
        "sim controls are shown in sim"
    );

    // Pause: simulated time stands still while states keep coming. The controls do not move
    // when the badge says "paused" (a user's next click lands where they aimed).
    let step_x = "return document.getElementById('step').getBoundingClientRect().left";
    let x_running = b.js(step_x);
    b.click("#pause");
    b.wait("paused", 50, "return dash.state.sim.paused === true");
    assert_eq!(
        b.js(step_x),
        x_running,
        "the Step button moved at the pause"
    );
    let t0 = page_t(&b);
    let n = b.js("return dash.states").as_u64().unwrap();
    b.wait(
        "ten more states",
        100,
        &format!("return dash.states >= {}", n + 10),
    );
    assert_eq!(page_t(&b), t0, "time moved while paused");
    let badge = b.js("return document.getElementById('mode').textContent");
    assert_eq!(badge, json!("sim · paused"));

    // Step: a little time passes, then none again.
    b.click("#step");
    b.wait("a step", 50, &format!("return dash.state.t > {t0}"));
    let t1 = page_t(&b);
    assert!(t1 - t0 < 0.1, "a step took {} s", t1 - t0);
    let n = b.js("return dash.states").as_u64().unwrap();
    b.wait(
        "ten more states",
        100,
        &format!("return dash.states >= {}", n + 10),
    );
    assert_eq!(
        (page_t(&b), b.js("return dash.state.sim.paused")),
        (t1, json!(true)),
        "time moved after the step"
    );

    // Space resumes (and the button says Pause again), even with the Step button focused,
    // which would otherwise take the key as a click of its own.
    b.js("document.getElementById('step').focus(); return true");
    b.key(" ");
    b.wait("running", 50, "return dash.state.sim.paused === false");
    assert_eq!(
        b.js("return document.getElementById('pause').textContent"),
        json!("Pause")
    );

    // Speed: the select sets the clock's speed.
    b.click("#speed option[value='4']");
    b.wait("speed 4", 50, "return dash.state.sim.speed === 4");
    b.click("#speed option[value='max']");
    b.wait(
        "as fast as possible",
        50,
        "return dash.state.sim.speed === null",
    );
    b.click("#speed option[value='1']");
    b.wait("speed 1", 50, "return dash.state.sim.speed === 1");
    // Set by a script meanwhile: the select, chosen from a moment ago, follows the clock.
    let (status, body) = http(&addr, "POST", "/api/sim/clock", Some(&json!({"speed": 2})));
    assert_eq!(status, 200, "{body}");
    b.wait(
        "the select shows 2×",
        50,
        "return dash.state.sim.speed === 2 && document.getElementById('speed').value === '2'",
    );
    b.click("#speed option[value='1']");
    b.wait("speed 1 again", 50, "return dash.state.sim.speed === 1");

    // Drag the ball from where it lies, (1, 0.5), to (0, -1): the vision then sees it there.
    let from = b.js("const e = dash.state.entities.find(e => e.id === 'ball'); return [px(e.pose[0]), py(e.pose[1])]");
    let to = b.js("return [px(0), py(-1)]");
    let xy = |v: &Value| (v[0].as_f64().unwrap(), v[1].as_f64().unwrap());
    b.drag("#field", xy(&from), xy(&to));
    b.wait(
        "the ball seen at (0, -1)",
        100,
        "const p = dash.state.entities.find(e => e.id === 'ball').pose; return Math.hypot(p[0], p[1] + 1) < 0.03",
    );
    b.screenshot("dragged.png");

    // Save the scene: the file now starts the ball there, and still loads.
    b.click("#save-scene");
    b.wait(
        "a notification that the scene was saved",
        50,
        "return document.getElementById('toasts').textContent.includes('scene saved: 2 poses')",
    );
    let text = std::fs::read_to_string(&main).unwrap();
    let place = text
        .lines()
        .find(|l| l.contains(r#"<place entity="ball""#))
        .unwrap_or_else(|| panic!("no ball place in\n{text}"));
    let attr = |name: &str| -> f64 {
        let (_, rest) = place
            .split_once(&format!(" {name}=\""))
            .unwrap_or_else(|| panic!("{name} in {place}"));
        rest.split('"').next().unwrap().parse().unwrap()
    };
    assert!(
        attr("x").abs() < 0.03 && (attr("y") + 1.0).abs() < 0.03,
        "{place}"
    );
    assert!(dir.0.join("main.xml.bak").is_file(), "a .bak copy");
    let out = crate::util::easyrobots([std::ffi::OsStr::new("check"), main.as_os_str()]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        crate::util::describe(&out)
    );
}

#[test]
fn in_run_mode_the_sim_controls_are_hidden_and_a_sensor_going_stale_is_notified() {
    let dir = TempDir::new("run");
    let file = dir.file(
        "plain.xml",
        r#"<application name="plain" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" staleAfter="200ms">
  <sensor id="manual" />
  <entity xsi:type="Entity" id="ball" positionId="manual" />
</application>
"#,
    );
    let (run, addr) = serve_run(&file);
    let b = Browser::dashboard(&addr);
    assert_eq!(
        b.js("return document.getElementById('mode').textContent"),
        json!("run")
    );
    assert_eq!(
        b.js("return document.getElementById('sim-controls').hidden"),
        json!(true),
        "no sim controls in run"
    );
    // No field size in a run without geometry: the view says so rather than inventing walls.
    assert_eq!(b.js("return bounds.walls"), json!(false));

    // A measurement pushed through the API: the sensor is healthy for a moment, the ball drawn…
    let (status, body) = http(
        &addr,
        "POST",
        "/api/sensors/manual/pose",
        Some(&json!({"entity": "ball", "pose": [0.5, 0.2, 0.0]})),
    );
    assert_eq!(status, 200, "{body}");
    b.wait(
        "the ball where the measurement put it",
        100,
        "const p = dash.state.entities[0].pose; return !!p && p[0] === 0.5 && p[1] === 0.2",
    );
    // …and 200 ms without another, it is stale: red, and a notification says so.
    b.wait(
        "a notification that manual went stale",
        100,
        "return document.getElementById('toasts').textContent.includes('sensor manual went stale')",
    );
    b.wait(
        "manual's dot red",
        50,
        "return document.querySelector('[data-sensor=manual] .dot').className === 'dot bad'",
    );
    // Not measured since: the ball is drawn faded, its orange (255, 140, 26) at 40 % over the
    // green (31, 107, 58), so red about 0.4 × 255 + 0.6 × 31 ≈ 121 at its centre.
    b.wait(
        "the ball drawn faded",
        50,
        "const d = g.getImageData(Math.round(px(0.5)), Math.round(py(0.2)), 1, 1).data;
         return d[0] > 90 && d[0] < 160",
    );
    b.screenshot("run-stale.png");

    // Ctrl-C ends the run cleanly: the page says it ended, not that a cable was cut (a killed
    // process says that, in the first test), and keeps trying for the next run.
    let status = Command::new("kill")
        .args(["-INT", &run.0.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    b.wait(
        "a banner that says the run ended",
        100,
        "const b = document.getElementById('banner');
         return !b.hidden && b.textContent.startsWith('the run ended — reconnecting in')",
    );
}

/// `easyrobots run FILE --ui` on a free loopback port: the process and its address.
fn serve_run(file: &Path) -> (Reaped, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_easyrobots"))
        .arg("run")
        .arg(file)
        .args(["--ui", "--listen", "127.0.0.1:0"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start easyrobots run");
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let run = Reaped(child);
    let mut addr = None;
    for _ in 0..20 {
        let mut line = String::new();
        if stderr.read_line(&mut line).unwrap_or(0) == 0 {
            break;
        }
        if let Some(a) = line.trim().strip_prefix("API on http://") {
            addr = Some(a.to_owned());
            break;
        }
    }
    let addr = addr.expect("the address is printed");
    std::thread::spawn(move || {
        let mut sink = String::new();
        let _ = stderr.read_to_string(&mut sink);
    });
    (run, addr)
}

#[test]
fn a_controller_link_coming_up_and_going_down_shows_in_its_panel_and_is_notified() {
    // A port with nothing on it yet: the NXT link is refused until the test listens there. The
    // socket holds the port meanwhile (bound, not listening, so connections are refused): a
    // port let go and bound again later could be taken in between by another test's
    // connection (it was, once in the full suite).
    let held = socket2::Socket::new(socket2::Domain::IPV4, socket2::Type::STREAM, None).unwrap();
    held.bind(&std::net::SocketAddr::from(([127, 0, 0, 1], 0)).into())
        .unwrap();
    let port = held.local_addr().unwrap().as_socket().unwrap().port();
    let dir = TempDir::new("nxt");
    let file = dir.file(
        "nxt.xml",
        &format!(
            r#"<application name="nxt" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor id="manual" />
  <physicalController xsi:type="NXTController" id="nxt" ipServer="127.0.0.1" portServer="{port}" period="20ms" />
  <entity xsi:type="AbstractRobot" id="brick" positionId="manual">
    <physicalRobot xsi:type="NXTRobot" physicalAddress="00:16:53:01:4E:3B" physicalControllerId="nxt" />
  </entity>
</application>
"#
        ),
    );
    let (_run, addr) = serve_run(&file);
    let b = Browser::dashboard(&addr);
    let health = "document.querySelector('#controllers .row .health').textContent";
    b.wait(
        "nxt shown disconnected, with the refusal",
        100,
        &format!("return {health} === 'disconnected' && document.querySelector('#controllers .err').textContent.length > 0"),
    );

    // The server comes up: the link connects and the page says so.
    held.listen(8).expect("listens on the port it held");
    let server: TcpListener = held.into();
    // A stand-in for the bridge: it answers the client's hello with its own (the protocol's
    // first bytes both ways) and then holds the connection until dropped.
    let accepted = std::thread::spawn(move || {
        let (mut s, _) = server.accept()?;
        let mut theirs = [0u8; easyrobots_io::nxt::proto::HELLO_BYTES];
        s.read_exact(&mut theirs)?;
        s.write_all(&easyrobots_io::nxt::proto::hello())?;
        Ok::<_, std::io::Error>(s)
    });
    b.wait(
        "nxt shown connected",
        100,
        &format!("return {health} === 'connected'"),
    );
    b.wait(
        "a notification that nxt connected",
        50,
        "return document.getElementById('toasts').textContent.includes('controller nxt connected')",
    );
    b.screenshot("controller.png");

    // It goes away: the link breaks, the row turns red and a notification says so.
    drop(accepted.join().unwrap().expect("the link connected"));
    b.wait(
        "nxt shown disconnected again",
        100,
        &format!("return {health} === 'disconnected'"),
    );
    b.wait(
        "a notification that nxt disconnected",
        50,
        "return [...document.querySelectorAll('.toast.bad')].some(t => t.textContent.startsWith('controller nxt disconnected'))",
    );
}

#[test]
#[should_panic(expected = "Run scripts/test, which installs them")]
fn a_missing_browser_fails_the_test_and_says_how_to_install_it() {
    program("chromium-that-is-not-installed");
}
