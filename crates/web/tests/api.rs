//! The API over real HTTP on loopback, in front of a real driver on the wall clock
//! (`easyrobots_io::RealTime`), with a hand-written HTTP/1.1 and WebSocket client.

use std::collections::HashMap;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use easyrobots_config::{parse_str, Origin};
use easyrobots_core::kinematics::WheelCommand;
use easyrobots_core::model::EntityHandle;
use easyrobots_io::realtime::RealTime;
use easyrobots_runtime::driver::{Driver, Inbox, Input};
use easyrobots_runtime::{Runtime, WheelSink};
use easyrobots_web::{serve, Config, Server};
use serde_json::{json, Value};

#[path = "api/issue_17.rs"]
mod issue_17;

/// A chaser and its ball on one plain sensor, a second behaviour on the same robot, and a
/// bare global sensor. Nothing goes stale or times out during a test: poses come only from
/// the API.
const XML: &str = r#"<application name="api" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
             staleAfter="1h" commandTimeout="1h">
  <sensor id="cam" />
  <entity xsi:type="Entity" id="ball" positionId="cam" />
  <entity xsi:type="OmnidirectionalRobot" id="striker" positionId="cam" maxwheelrotation="2.0">
    <wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
  </entity>
  <strategy xsi:type="PotentialFieldsStrategy" id="chaseBall" period="16ms">
    <controlledRobot>striker</controlledRobot>
    <referencedEntity>ball</referencedEntity>
    <field xsi:type="FieldCircle" minWidth="0.0" maxWidth="20" powStart="-1.2" powEnd="-1.2">
      <dot><id>ball</id></dot>
    </field>
  </strategy>
  <strategy xsi:type="WaypointsStrategy" id="sweep" epsilon="0.05" laps="1" speed="1.0" period="16ms">
    <controlledRobot>striker</controlledRobot>
    <waypoint><position>3</position><position>0</position></waypoint>
  </strategy>
</application>
"#;

/// What the driver's sink received last, per robot index.
type Sent = Arc<Mutex<HashMap<usize, WheelCommand>>>;

struct Recorder(Sent);

impl WheelSink for Recorder {
    fn send(&mut self, robot: EntityHandle, command: &WheelCommand, _now: Duration) {
        self.0
            .lock()
            .unwrap()
            .insert(robot.index(), command.clone());
    }
}

/// A real-time driver in a thread with the API in front of it.
struct Run {
    server: Option<Server>,
    inbox: Inbox,
    driver: Option<JoinHandle<()>>,
    sent: Sent,
    generation: easyrobots_runtime::Generation,
}

impl Run {
    fn start(xml: &str, configure: impl FnOnce(&mut Config)) -> Run {
        let app = parse_str(xml, &Origin::named("api.xml"))
            .expect("loads")
            .app;
        let mut runtime = Runtime::new(app);
        let generation = runtime.generation();
        let events = runtime.subscribe_filtered(1024, easyrobots_web::streamed);
        let (inbox, mailbox) = easyrobots_io::realtime::inbox().expect("an inbox");
        let sent = Sent::default();
        let plant = RealTime::new(
            easyrobots_io::LocalClock::new(),
            inbox.clone(),
            mailbox,
            Recorder(sent.clone()),
        );
        let mut driver = Driver::new(runtime, plant);
        let thread = std::thread::spawn(move || {
            driver.run_until(Duration::from_secs(3600), |_| {});
        });
        let mut config = Config::new("127.0.0.1:0".parse().unwrap());
        configure(&mut config);
        let server = serve(config, inbox.clone(), events).expect("serves");
        Run {
            server: Some(server),
            inbox,
            driver: Some(thread),
            sent,
            generation,
        }
    }

    fn addr(&self) -> SocketAddr {
        self.server.as_ref().unwrap().addr()
    }

    fn get(&self, path: &str) -> Reply {
        request(self.addr(), "GET", path, &[], None)
    }

    fn post(&self, path: &str, body: Option<&str>) -> Reply {
        request(self.addr(), "POST", path, &[], body.map(str::as_bytes))
    }

    fn state(&self) -> Value {
        let r = self.get("/api/state");
        assert_eq!(r.status, 200, "{}", r.text());
        r.json()
    }

    /// Polls the state until `done` holds, for at most 10 s of wall time.
    fn until(&self, what: &str, done: impl Fn(&Value) -> bool) -> Value {
        for _ in 0..1000 {
            let s = self.state();
            if done(&s) {
                return s;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        panic!("never: {what}; last state {}", self.state());
    }
}

impl Drop for Run {
    fn drop(&mut self) {
        drop(self.server.take());
        self.inbox.send(Input::Shutdown);
        if let Some(t) = self.driver.take() {
            let _ = t.join();
        }
    }
}

struct Reply {
    status: u16,
    headers: Vec<(String, String)>,
    body: Vec<u8>,
}

impl Reply {
    fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }

    fn json(&self) -> Value {
        serde_json::from_slice(&self.body)
            .unwrap_or_else(|e| panic!("not JSON ({e}): {}", self.text()))
    }

    fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(k, _)| k.eq_ignore_ascii_case(name))
            .map(|(_, v)| v.as_str())
    }

    /// The error body's `kind` and `message`, checking the shape on the way.
    fn error(&self) -> (String, String) {
        let v = self.json();
        let e = &v["error"];
        assert!(e.is_object(), "not an error body: {v}");
        assert_eq!(self.header("content-type"), Some("application/json"), "{v}");
        (
            e["kind"].as_str().unwrap().to_owned(),
            e["message"].as_str().unwrap().to_owned(),
        )
    }
}

/// One HTTP/1.1 request on a fresh connection (`Connection: close`), read to the end.
fn request(
    addr: SocketAddr,
    method: &str,
    path: &str,
    headers: &[(&str, &str)],
    body: Option<&[u8]>,
) -> Reply {
    let mut s = TcpStream::connect(addr).expect("connects");
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let mut head = format!("{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n");
    for (k, v) in headers {
        head.push_str(&format!("{k}: {v}\r\n"));
    }
    if let Some(b) = body {
        head.push_str(&format!(
            "Content-Type: application/json\r\nContent-Length: {}\r\n",
            b.len()
        ));
    }
    head.push_str("\r\n");
    s.write_all(head.as_bytes()).unwrap();
    if let Some(b) = body {
        // A server that refuses a body early may close before taking it all: not our error.
        let _ = s.write_all(b);
    }
    let mut raw = Vec::new();
    // A reset after a refused body still leaves the answer read so far.
    let _ = s.read_to_end(&mut raw);
    parse_reply(&raw)
}

fn parse_reply(raw: &[u8]) -> Reply {
    let end = raw
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .unwrap_or_else(|| panic!("no header end in {:?}", String::from_utf8_lossy(raw)));
    let head = std::str::from_utf8(&raw[..end]).unwrap();
    let mut lines = head.split("\r\n");
    let status = lines
        .next()
        .unwrap()
        .split(' ')
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    let headers: Vec<(String, String)> = lines
        .filter_map(|l| l.split_once(':'))
        .map(|(k, v)| (k.trim().to_owned(), v.trim().to_owned()))
        .collect();
    let mut body = raw[end + 4..].to_vec();
    let chunked = headers
        .iter()
        .any(|(k, v)| k.eq_ignore_ascii_case("transfer-encoding") && v.contains("chunked"));
    if chunked {
        body = dechunk(&body);
    }
    Reply {
        status,
        headers,
        body,
    }
}

fn dechunk(mut b: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    for _ in 0..10_000 {
        let Some(eol) = b.windows(2).position(|w| w == b"\r\n") else {
            break;
        };
        let size =
            usize::from_str_radix(std::str::from_utf8(&b[..eol]).unwrap().trim(), 16).unwrap();
        if size == 0 {
            break;
        }
        out.extend_from_slice(&b[eol + 2..eol + 2 + size]);
        b = &b[eol + 2 + size + 2..];
    }
    out
}

/// The member of the state's list `list` ("entities", "robots", …) whose id is `id`.
fn by_id<'a>(state: &'a Value, list: &str, id: &str) -> &'a Value {
    state[list]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["id"] == id)
        .unwrap_or_else(|| panic!("no {id} in the {list} of {state}"))
}

fn entity<'a>(state: &'a Value, id: &str) -> &'a Value {
    by_id(state, "entities", id)
}

fn robot<'a>(state: &'a Value, id: &str) -> &'a Value {
    by_id(state, "robots", id)
}

fn behaviour<'a>(state: &'a Value, id: &str) -> &'a Value {
    by_id(state, "behaviours", id)
}

fn push(run: &Run, entity: &str, pose: [f64; 3]) {
    let body = json!({"entity": entity, "pose": pose}).to_string();
    let r = run.post("/api/sensors/cam/pose", Some(&body));
    assert_eq!(r.status, 200, "{}", r.text());
}

#[test]
fn health_and_the_state_name_everything_in_declaration_order() {
    let run = Run::start(XML, |_| {});
    let h = run.get("/api/health");
    assert_eq!(h.status, 200);
    assert_eq!(h.json()["status"], "ok");
    let s = run.state();
    let ids = |k: &str| -> Vec<String> {
        s[k].as_array()
            .unwrap()
            .iter()
            .map(|x| x["id"].as_str().unwrap().to_owned())
            .collect()
    };
    assert_eq!(ids("entities"), ["ball", "striker"]);
    assert_eq!(ids("robots"), ["striker"]);
    assert_eq!(ids("sensors"), ["cam"]);
    assert_eq!(ids("behaviours"), ["chaseBall", "sweep"]);
    assert!(s["controllers"].as_array().unwrap().is_empty());
    // Nothing measured yet: no pose, no age; nothing commanded.
    assert_eq!(entity(&s, "ball")["pose"], Value::Null);
    assert_eq!(entity(&s, "ball")["age"], Value::Null);
    assert_eq!(robot(&s, "striker")["owner"], Value::Null);
    assert_eq!(behaviour(&s, "chaseBall")["state"], "inactive");
}

#[test]
fn a_pushed_pose_is_in_the_following_state_with_its_age() {
    let run = Run::start(XML, |_| {});
    let before = run.state()["t"].as_f64().unwrap();
    let r = run.post(
        "/api/sensors/cam/pose",
        Some(r#"{"entity": "ball", "pose": [1.25, -0.5, 0.3]}"#),
    );
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(r.json()["pose"], json!([1.25, -0.5, 0.3]));
    let s = run.state();
    let ball = entity(&s, "ball");
    assert_eq!(ball["pose"], json!([1.25, -0.5, 0.3]));
    let measured = ball["measured_at"].as_f64().unwrap();
    let t = s["t"].as_f64().unwrap();
    assert!(
        before <= measured && measured <= t,
        "{before} {measured} {t}"
    );
    let age = ball["age"].as_f64().unwrap();
    assert!(
        (age - (t - measured)).abs() < 1e-9,
        "age {age} at {t} of {measured}"
    );
    assert_eq!(entity(&s, "striker")["pose"], Value::Null);
}

#[test]
fn activate_deactivate_and_stop_show_in_the_following_state() {
    let run = Run::start(XML, |_| {});
    push(&run, "striker", [0.0, 0.0, 0.0]);
    push(&run, "ball", [2.0, 0.0, 0.0]);

    let r = run.post("/api/strategies/chaseBall/activate", None);
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(
        r.json(),
        json!({"behaviour": "chaseBall", "state": "active"})
    );
    let s = run.until("the striker is commanded", |s| {
        robot(s, "striker")["commanded_at"].is_number()
            && behaviour(s, "chaseBall")["ticks"].as_u64() > Some(0)
    });
    assert_eq!(behaviour(&s, "chaseBall")["state"], "active");
    let striker = robot(&s, "striker");
    assert_eq!(striker["owner"], "chaseBall");
    // The ball is straight ahead along +x: the field pulls that way only.
    let twist: Vec<f64> = serde_json::from_value(striker["twist"].clone()).unwrap();
    assert!(twist[0] > 0.1, "{twist:?}");
    assert!(twist[1].abs() < 1e-9 && twist[2].abs() < 1e-9, "{twist:?}");
    // What the state says went to the wheels is what the sink got (the striker is entity 1).
    let sent = run.sent.lock().unwrap().get(&1).cloned().expect("sent");
    let limited: Vec<f64> = serde_json::from_value(striker["limited"].clone()).unwrap();
    // JSON carries the shortest decimal that reads back as the same double; serde_json's
    // default reader may land one unit in the last place off.
    assert_eq!(limited.len(), sent.limited.len());
    for (got, want) in limited.iter().zip(&sent.limited) {
        assert!(
            (got - want).abs() <= 1e-12 * want.abs().max(1.0),
            "{limited:?} {sent:?}"
        );
    }
    assert!((striker["scale"].as_f64().unwrap() - sent.scale).abs() < 1e-12);
    assert_eq!(striker["saturated"], sent.scale < 1.0);
    // A 3-wheel omni robot has three wheel speeds.
    assert_eq!(limited.len(), 3);

    let r = run.post("/api/strategies/chaseBall/deactivate", None);
    assert_eq!(r.status, 200, "{}", r.text());
    let s = run.state();
    assert_eq!(behaviour(&s, "chaseBall")["state"], "inactive");
    assert_eq!(robot(&s, "striker")["owner"], Value::Null);
    assert_eq!(robot(&s, "striker")["twist"], json!([0.0, 0.0, 0.0]));

    assert_eq!(run.post("/api/strategies/sweep/activate", None).status, 200);
    let r = run.post("/api/stop", None);
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(r.json(), json!({"stopped": true}));
    let s = run.state();
    for b in s["behaviours"].as_array().unwrap() {
        assert_eq!(b["state"], "inactive", "{s}");
    }
    assert_eq!(robot(&s, "striker")["twist"], json!([0.0, 0.0, 0.0]));
    let sent = run.sent.lock().unwrap().get(&1).cloned().expect("sent");
    assert!(sent.limited.iter().all(|w| *w == 0.0), "{sent:?}");
}

#[test]
fn unknown_ids_are_404_with_did_you_mean() {
    let run = Run::start(XML, |_| {});
    let r = run.post("/api/strategies/chaseBal/activate", None);
    assert_eq!(r.status, 404);
    let (kind, message) = r.error();
    assert_eq!(kind, "not_found");
    assert!(
        message.contains("\"chaseBal\"") && message.contains("chaseBall"),
        "{message}"
    );
    assert!(r.json()["error"]["help"]
        .as_str()
        .unwrap()
        .contains("chaseBall"));

    let r = run.post("/api/strategies/swep/deactivate", None);
    assert_eq!(r.status, 404);
    assert!(r.error().1.contains("sweep"), "{}", r.text());

    let body = r#"{"entity": "ball", "pose": [0, 0, 0]}"#;
    let r = run.post("/api/sensors/cma/pose", Some(body));
    assert_eq!(r.status, 404);
    assert!(r.error().1.contains("cam"), "{}", r.text());

    let r = run.post(
        "/api/sensors/cam/pose",
        Some(r#"{"entity": "bal", "pose": [0, 0, 0]}"#),
    );
    assert_eq!(r.status, 404);
    assert!(r.error().1.contains("ball"), "{}", r.text());

    let r = run.get("/api/nothing");
    assert_eq!(r.status, 404);
    assert_eq!(r.error().1, "there is no route GET /api/nothing");
}

#[test]
fn a_second_behaviour_on_the_same_robot_is_409_naming_both() {
    let run = Run::start(XML, |_| {});
    assert_eq!(
        run.post("/api/strategies/chaseBall/activate", None).status,
        200
    );
    let r = run.post("/api/strategies/sweep/activate", None);
    assert_eq!(r.status, 409);
    let (kind, message) = r.error();
    assert_eq!(kind, "conflict");
    assert!(
        message.contains("sweep") && message.contains("striker") && message.contains("chaseBall"),
        "{message}"
    );
    assert_eq!(behaviour(&run.state(), "sweep")["state"], "inactive");
}

#[test]
fn bad_json_is_400_naming_what_is_wrong() {
    let run = Run::start(XML, |_| {});
    let cases = [
        (
            "{\"entity\": ",
            "not valid JSON: EOF while parsing a value at line 1 column 11",
        ),
        ("[1, 2]", "must be a JSON object, not an array"),
        (r#"{"pose": [0, 0, 0]}"#, "missing field `entity`"),
        (
            r#"{"entity": 7, "pose": [0, 0, 0]}"#,
            "`entity` must be a string (the entity's id), not a number",
        ),
        (r#"{"entity": "ball"}"#, "missing field `pose`"),
        (
            r#"{"entity": "ball", "pose": [0, 0]}"#,
            "`pose` must be an array of three numbers",
        ),
        (
            r#"{"entity": "ball", "pose": [0, "a", 0]}"#,
            "`pose` must be an array of three numbers",
        ),
        (
            r#"{"entity": "ball", "pose": [0, 0, 0], "speed": 1}"#,
            "unknown field `speed`",
        ),
    ];
    for (body, wanted) in cases {
        let r = run.post("/api/sensors/cam/pose", Some(body));
        assert_eq!(r.status, 400, "{body}: {}", r.text());
        let (kind, message) = r.error();
        assert_eq!(kind, "bad_json");
        assert!(message.contains(wanted), "{body}: {message}");
    }
    // Nothing of it reached the runtime.
    assert_eq!(entity(&run.state(), "ball")["pose"], Value::Null);
}

#[test]
fn a_body_over_the_limit_is_413() {
    let run = Run::start(XML, |_| {});
    let pad = "x".repeat(easyrobots_web::BODY_LIMIT + 1);
    let body = format!(r#"{{"entity": "ball", "pose": [0, 0, 0], "pad": "{pad}"}}"#);
    let r = run.post("/api/sensors/cam/pose", Some(&body));
    assert_eq!(r.status, 413, "{}", r.text());
    let (kind, message) = r.error();
    assert_eq!(kind, "too_large");
    assert!(message.contains("65536 bytes"), "{message}");
    // Just under the limit is read (and refused for its extra field, not its size).
    let pad = "x".repeat(easyrobots_web::BODY_LIMIT - 100);
    let body = format!(r#"{{"entity": "ball", "pose": [0, 0, 0], "pad": "{pad}"}}"#);
    let r = run.post("/api/sensors/cam/pose", Some(&body));
    assert_eq!(r.status, 400, "{}", r.text());
}

#[test]
fn a_wrong_method_is_405_saying_which_one() {
    let run = Run::start(XML, |_| {});
    let r = run.get("/api/stop");
    assert_eq!(r.status, 405);
    let (kind, message) = r.error();
    assert_eq!(kind, "method_not_allowed");
    assert_eq!(message, "/api/stop does not take GET");
    assert_eq!(r.json()["error"]["help"], "use POST");
    let r = run.post("/api/state", None);
    assert_eq!(r.status, 405);
    assert_eq!(r.json()["error"]["help"], "use GET");
    // Nothing was stopped or changed by it.
    assert_eq!(run.post("/api/strategies/sweep/activate", None).status, 200);
    assert_eq!(run.get("/api/strategies/sweep/deactivate").status, 405);
    assert_eq!(behaviour(&run.state(), "sweep")["state"], "active");
}

#[test]
fn with_a_token_every_request_needs_it() {
    let run = Run::start(XML, |c| c.token = Some("s3cret-token".into()));
    let addr = run.addr();
    for (method, path) in [
        ("GET", "/api/health"),
        ("GET", "/api/state"),
        ("POST", "/api/stop"),
        ("GET", "/api/openapi.json"),
    ] {
        let r = request(addr, method, path, &[], None);
        assert_eq!(r.status, 401, "{path}");
        assert_eq!(
            r.error(),
            (
                "unauthorized".into(),
                "this API needs a bearer token".into()
            )
        );
        assert_eq!(r.header("www-authenticate"), Some("Bearer"));
        let r = request(
            addr,
            method,
            path,
            &[("Authorization", "Bearer s3cret-tokeN")],
            None,
        );
        assert_eq!(r.status, 401, "{path}");
        assert_eq!(r.error().1, "the bearer token is wrong");
        let r = request(
            addr,
            method,
            path,
            &[("Authorization", "Bearer s3cret-token")],
            None,
        );
        assert_eq!(r.status, 200, "{path}: {}", r.text());
    }
    // An unauthorised activation did nothing.
    let r = request(addr, "POST", "/api/strategies/sweep/activate", &[], None);
    assert_eq!(r.status, 401);
    let r = request(
        addr,
        "GET",
        "/api/state",
        &[("Authorization", "Bearer s3cret-token")],
        None,
    );
    assert_eq!(behaviour(&r.json(), "sweep")["state"], "inactive");
    // The WebSocket takes it as a query parameter too (browsers cannot set headers on it).
    assert_eq!(Ws::handshake(addr, "/api/events").0, 401);
    assert_eq!(Ws::handshake(addr, "/api/events?token=wrong").0, 401);
    assert_eq!(Ws::handshake(addr, "/api/events?token=s3cret-token").0, 101);
}

#[test]
fn any_address_but_loopback_gets_a_generated_token() {
    let run = Run::start(XML, |c| c.listen = "0.0.0.0:0".parse().unwrap());
    let token = run
        .server
        .as_ref()
        .unwrap()
        .token()
        .expect("generated")
        .to_owned();
    assert_eq!(token.len(), 32);
    assert!(token.chars().all(|c| c.is_ascii_hexdigit()), "{token}");
    let addr = SocketAddr::from(([127, 0, 0, 1], run.addr().port()));
    assert_eq!(request(addr, "GET", "/api/health", &[], None).status, 401);
    let bearer = format!("Bearer {token}");
    let r = request(
        addr,
        "GET",
        "/api/health",
        &[("Authorization", &bearer)],
        None,
    );
    assert_eq!(r.status, 200);
    // Two servers do not share a token.
    let other = Run::start(XML, |c| c.listen = "0.0.0.0:0".parse().unwrap());
    assert_ne!(other.server.as_ref().unwrap().token(), Some(token.as_str()));
}

#[test]
fn an_empty_token_is_refused_at_start() {
    let app = parse_str(XML, &Origin::named("api.xml")).unwrap().app;
    let mut runtime = Runtime::new(app);
    let events = runtime.subscribe(4);
    let (inbox, _rx) = Inbox::new();
    let mut config = Config::new("127.0.0.1:0".parse().unwrap());
    config.token = Some(String::new());
    let e = serve(config, inbox, events).unwrap_err();
    assert!(e.to_string().contains("token is empty"), "{e}");
}

/// A directory of its own under the system's temporary one, removed at the end.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> TempDir {
        let p = std::env::temp_dir().join(format!("easyrobots-web-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[test]
fn load_only_takes_files_under_the_applications_directory() {
    let root = TempDir::new("load");
    let apps = root.0.join("apps");
    std::fs::create_dir_all(apps.join("sub")).unwrap();
    std::fs::write(apps.join("sub/other.xml"), XML).unwrap();
    std::fs::write(root.0.join("outside.xml"), XML).unwrap();
    std::os::unix::fs::symlink(root.0.join("outside.xml"), apps.join("link.xml")).unwrap();
    let run = Run::start(XML, |c| c.apps = Some(apps.clone()));
    let load = |path: &str| run.post("/api/load", Some(&json!({"path": path}).to_string()));

    let outside = root.0.join("outside.xml").display().to_string();
    for path in [
        "../outside.xml",
        "sub/../../outside.xml",
        outside.as_str(),
        "link.xml",
        "/etc/passwd",
        "../missing.xml",
    ] {
        let r = load(path);
        assert_eq!(r.status, 403, "{path}: {}", r.text());
        let (kind, message) = r.error();
        assert_eq!(kind, "forbidden");
        assert!(
            message.contains("outside the applications directory"),
            "{message}"
        );
    }
    let r = load("sub/missing.xml");
    assert_eq!(r.status, 404, "{}", r.text());
    // Nothing close in sub/: the help lists what is there.
    assert_eq!(
        r.json()["error"]["help"],
        "known application files: `other.xml`"
    );
    // A typo of a file that is there: the 404 says which one was meant.
    let r = load("sub/ohter.xml");
    assert_eq!(r.status, 404, "{}", r.text());
    assert_eq!(r.error().0, "not_found");
    assert_eq!(r.json()["error"]["help"], "did you mean `other.xml`?");
    // Inside: allowed, but a real-time plant without a loader cannot take another
    // application (`run` gives it one; tests/e2e/actuation.rs).
    let r = load("sub/other.xml");
    assert_eq!(r.status, 501, "{}", r.text());
    let (kind, message) = r.error();
    assert_eq!(kind, "unsupported");
    assert!(
        message.contains("cannot take another application"),
        "{message}"
    );
    assert_eq!(behaviour(&run.state(), "chaseBall")["state"], "inactive");
    let r = run.post("/api/load", Some(r#"{"file": "sub/other.xml"}"#));
    assert_eq!(r.status, 400);
    assert_eq!(r.error().1, "unknown field `file`");

    // Without an applications directory nothing loads.
    let closed = Run::start(XML, |_| {});
    let r = closed.post("/api/load", Some(r#"{"path": "sub/other.xml"}"#));
    assert_eq!(r.status, 403);
    assert!(r.error().1.contains("loading is off"), "{}", r.text());
}

#[test]
fn the_openapi_document_lists_every_route_and_every_route_answers() {
    let run = Run::start(XML, |_| {});
    let r = run.get("/api/openapi.json");
    assert_eq!(r.status, 200);
    let doc = r.json();
    assert!(doc["openapi"].as_str().unwrap().starts_with("3."));
    let paths = doc["paths"].as_object().unwrap();
    let mut documented = Vec::new();
    for (path, ops) in paths {
        for method in ops.as_object().unwrap().keys() {
            documented.push((method.clone(), path.clone()));
        }
    }
    let mut served: Vec<(String, String)> = easyrobots_web::ROUTES
        .iter()
        .map(|(m, p)| (m.to_string(), p.to_string()))
        .collect();
    documented.sort();
    served.sort();
    assert_eq!(documented, served);
    // ROUTES is what the router serves: none of them is an unknown route.
    for (method, path) in easyrobots_web::ROUTES {
        let path = path.replace("{id}", "x");
        let body = (*method == "post").then_some("{}".as_bytes());
        let r = request(run.addr(), &method.to_uppercase(), &path, &[], body);
        assert_ne!(r.status, 405, "{method} {path}");
        if r.status == 404 {
            assert!(
                !r.error().1.starts_with("there is no route"),
                "{method} {path}"
            );
        }
    }
    // Every error status a route answers is documented with the error schema.
    let activate = &paths["/api/strategies/{id}/activate"]["post"]["responses"];
    for code in ["404", "409"] {
        assert_eq!(activate[code]["$ref"], "#/components/responses/Error");
    }
}

/// A WebSocket client by hand (RFC 6455): handshake, then unmasked server frames.
struct Ws {
    reader: BufReader<TcpStream>,
}

impl Ws {
    /// The handshake's status and, on 101, the client.
    fn handshake(addr: SocketAddr, path: &str) -> (u16, Option<Ws>) {
        Ws::handshake_with(addr, path, None, "")
    }

    /// With a receive buffer of its own size, and `extra` header lines (each ending in CRLF).
    fn handshake_with(
        addr: SocketAddr,
        path: &str,
        recv_buffer: Option<usize>,
        extra: &str,
    ) -> (u16, Option<Ws>) {
        let socket =
            socket2::Socket::new(socket2::Domain::IPV4, socket2::Type::STREAM, None).unwrap();
        if let Some(n) = recv_buffer {
            socket.set_recv_buffer_size(n).unwrap();
        }
        socket.connect(&addr.into()).unwrap();
        let mut s: TcpStream = socket.into();
        s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
        // The key and accept value are RFC 6455's own example (§1.3).
        write!(
            s,
            "GET {path} HTTP/1.1\r\nHost: {addr}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
             Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n{extra}\r\n"
        )
        .unwrap();
        let mut reader = BufReader::new(s);
        let mut status_line = String::new();
        reader.read_line(&mut status_line).unwrap();
        let status: u16 = status_line.split(' ').nth(1).unwrap().parse().unwrap();
        let mut accept = None;
        for _ in 0..100 {
            let mut line = String::new();
            reader.read_line(&mut line).unwrap();
            if line == "\r\n" || line.is_empty() {
                break;
            }
            if let Some((k, v)) = line.split_once(':') {
                if k.eq_ignore_ascii_case("sec-websocket-accept") {
                    accept = Some(v.trim().to_owned());
                }
            }
        }
        if status != 101 {
            return (status, None);
        }
        assert_eq!(accept.as_deref(), Some("s3pPLMBiTxaQ9kYGzzhZRbK+xOo="));
        (status, Some(Ws { reader }))
    }

    fn connect(addr: SocketAddr) -> Ws {
        Ws::handshake(addr, "/api/events").1.expect("upgraded")
    }

    /// The next text message as JSON (pings are skipped; the server sends no fragments).
    fn next(&mut self) -> Value {
        for _ in 0..1000 {
            let mut h = [0u8; 2];
            self.reader.read_exact(&mut h).unwrap();
            let opcode = h[0] & 0x0f;
            assert_eq!(h[1] & 0x80, 0, "server frames are not masked");
            let len = match h[1] & 0x7f {
                126 => {
                    let mut b = [0u8; 2];
                    self.reader.read_exact(&mut b).unwrap();
                    u16::from_be_bytes(b) as usize
                }
                127 => {
                    let mut b = [0u8; 8];
                    self.reader.read_exact(&mut b).unwrap();
                    u64::from_be_bytes(b) as usize
                }
                n => n as usize,
            };
            let mut payload = vec![0u8; len];
            self.reader.read_exact(&mut payload).unwrap();
            match opcode {
                1 => {
                    assert_eq!(h[0] & 0x80, 0x80, "unfragmented");
                    return serde_json::from_slice(&payload).unwrap();
                }
                8 => panic!("closed by the server"),
                _ => continue,
            }
        }
        panic!("no text message in 1000 frames");
    }

    /// Reads until a message of `type`, at most `limit` messages.
    fn until(&mut self, ty: &str, limit: usize, also: impl Fn(&Value) -> bool) -> Value {
        for _ in 0..limit {
            let m = self.next();
            if m["type"] == ty && also(&m) {
                return m;
            }
        }
        panic!("no {ty} message in {limit}");
    }
}

#[test]
fn the_event_stream_sends_states_and_behaviour_events() {
    let run = Run::start(XML, |_| {});
    let mut ws = Ws::connect(run.addr());
    let first = ws.until("state", 10, |_| true);
    let t0 = first["state"]["t"].as_f64().unwrap();
    assert_eq!(first["state"]["entities"][1]["id"], "striker");
    // States keep coming, each later than the one before.
    let mut last = t0;
    for _ in 0..5 {
        let m = ws.until("state", 100, |_| true);
        let t = m["state"]["t"].as_f64().unwrap();
        assert!(t > last, "{t} after {last}");
        last = t;
    }
    assert_eq!(run.post("/api/strategies/sweep/activate", None).status, 200);
    let e = ws.until("event", 200, |m| m["event"] == "behaviour");
    assert_eq!(e["behaviour"], "sweep");
    assert_eq!(e["state"], "active");
    assert_eq!(e["error"], Value::Null);
    // And a state after it shows it active.
    let m = ws.until("state", 100, |m| {
        behaviour(&m["state"], "sweep")["state"] == "active"
    });
    assert!(m["state"]["t"].as_f64().unwrap() >= e["t"].as_f64().unwrap());
    assert_eq!(run.get("/api/health").json()["clients"], 1);
    // Not a WebSocket request: a JSON 400.
    let r = run.get("/api/events");
    assert_eq!(r.status, 400, "{}", r.text());
    assert_eq!(r.error().0, "bad_request");
}

#[test]
fn a_client_that_connects_later_is_told_first_which_application_runs() {
    let run = Run::start(XML, |_| {});
    // One client reads states, so the start's `application` event is long broadcast.
    let mut early = Ws::connect(run.addr());
    early.until("state", 10, |_| true);
    early.until("state", 100, |_| true);
    // A page opened now learns the name before any state.
    let mut late = Ws::connect(run.addr());
    let first = late.next();
    assert_eq!(first["type"], "event", "{first}");
    assert_eq!(first["event"], "application");
    assert_eq!(first["name"], "api");
    assert_eq!(late.next()["type"], "state");
}

/// Many entities, so that a state message is a few kilobytes and a stalled client's buffers
/// fill in a second or two.
fn crowded() -> String {
    let balls: String = (0..40)
        .map(|i| format!("  <entity xsi:type=\"Entity\" id=\"ball{i}\" positionId=\"cam\" />\n"))
        .collect();
    XML.replace(
        "  <entity xsi:type=\"Entity\" id=\"ball\"",
        &format!("{balls}  <entity xsi:type=\"Entity\" id=\"ball\""),
    )
}

#[test]
fn a_client_that_stops_reading_lags_without_slowing_the_control_loop() {
    let run = Run::start(&crowded(), |c| c.client_queue = 4);
    for i in 0..40 {
        push(&run, &format!("ball{i}"), [i as f64 * 0.1, 1.0, 0.0]);
    }
    push(&run, "striker", [0.0, 0.0, 0.0]);
    push(&run, "ball", [2.0, 0.0, 0.0]);
    assert_eq!(
        run.post("/api/strategies/chaseBall/activate", None).status,
        200
    );
    let ticks = |s: &Value| behaviour(s, "chaseBall")["ticks"].as_u64().unwrap();

    let (_, ws) = Ws::handshake_with(run.addr(), "/api/events", Some(4096), "");
    let mut ws = ws.expect("upgraded");
    ws.until("state", 10, |_| true);
    // Stop reading. The server's buffers and the client's queue fill; the driver goes on.
    let before = run.state();
    let mut lagged = false;
    for _ in 0..3000 {
        if run.get("/api/health").json()["lagged"].as_u64() > Some(0) {
            lagged = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(lagged, "the stalled client never lagged");
    let during = run.state();
    assert!(during["t"].as_f64() > before["t"].as_f64());
    assert!(
        ticks(&during) > ticks(&before),
        "ticks stopped while the client stalled"
    );

    // Reading again: old frames, then the notice, then a state taken after the stall.
    let m = ws.until("lagged", 100_000, |_| true);
    assert!(m["missed"].as_u64().unwrap() >= 1, "{m}");
    let fresh = ws.next();
    assert_eq!(fresh["type"], "state", "{fresh}");
    assert!(fresh["state"]["t"].as_f64().unwrap() >= during["t"].as_f64().unwrap());
    assert!(ticks(&fresh["state"]) >= ticks(&during));
    // And the stream goes on.
    ws.until("state", 100, |_| true);
}

#[test]
fn a_driver_that_has_ended_gives_503_not_a_hang() {
    let app = parse_str(XML, &Origin::named("api.xml")).unwrap().app;
    let mut runtime = Runtime::new(app);
    let events = runtime.subscribe(4);
    let (inbox, rx) = Inbox::new();
    drop(rx);
    drop(runtime);
    let server = serve(Config::new("127.0.0.1:0".parse().unwrap()), inbox, events).unwrap();
    for (method, path) in [
        ("GET", "/api/health"),
        ("GET", "/api/state"),
        ("POST", "/api/stop"),
    ] {
        let r = request(server.addr(), method, path, &[], None);
        assert_eq!(r.status, 503, "{path}");
        assert_eq!(r.error().0, "unavailable");
    }
    // The document needs no driver.
    assert_eq!(
        request(server.addr(), "GET", "/api/openapi.json", &[], None).status,
        200
    );
    server.shutdown();
}

/// A second application: another robot, another behaviour, a ball placed by the simulator.
const OTHER: &str = r#"<application name="other" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" confidence="0.9" period="16ms" />
  <entity xsi:type="OmnidirectionalRobot" id="rover" positionId="vision" maxwheelrotation="2.5">
    <wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
  </entity>
  <strategy xsi:type="WaypointsStrategy" id="sweepLeft" epsilon="0.05" laps="1" speed="1.0" period="16ms">
    <controlledRobot>rover</controlledRobot>
    <waypoint><position>-3</position><position>0</position></waypoint>
  </strategy>
  <simulation seed="2">
    <place entity="rover" x="1.5" y="0.5" />
  </simulation>
</application>
"#;

#[test]
fn a_simulation_loads_another_application_through_the_api() {
    let root = TempDir::new("sim-load");
    std::fs::write(root.0.join("other.xml"), OTHER).unwrap();
    std::fs::write(
        root.0.join("broken.xml"),
        OTHER.replace("<controlledRobot>rover", "<controlledRobot>rovr"),
    )
    .unwrap();
    let app = parse_str(XML, &Origin::named("api.xml")).unwrap().app;
    let mut session = easyrobots_sim::Session::new(app, None);
    session.set_loadable(true);
    let events = session
        .runtime_mut()
        .subscribe_filtered(1024, easyrobots_web::streamed);
    let inbox = session.inbox();
    // Paced against the wall clock, as `sim --ui` runs.
    let driver = std::thread::spawn(move || {
        let start = Instant::now();
        session.run_until(Duration::from_secs(3600), |s| {
            std::thread::sleep(s.now().saturating_sub(start.elapsed()));
        });
    });
    let mut config = Config::new("127.0.0.1:0".parse().unwrap());
    config.apps = Some(root.0.clone());
    let server = serve(config, inbox.clone(), events).unwrap();
    let addr = server.addr();
    let post = |path: &str, body: &str| request(addr, "POST", path, &[], Some(body.as_bytes()));
    let state = || request(addr, "GET", "/api/state", &[], None).json();
    let mut ws = Ws::connect(addr);
    assert_eq!(
        ws.until("state", 10, |_| true)["state"]["entities"][0]["id"],
        "ball"
    );

    let r = post("/api/load", r#"{"path": "broken.xml"}"#);
    assert_eq!(r.status, 422, "{}", r.text());
    assert_eq!(r.error().0, "invalid");
    let shown = r.json()["error"]["diagnostics"]
        .as_str()
        .unwrap()
        .to_owned();
    assert!(
        shown.contains("broken.xml:9:22") && shown.contains("did you mean `rover`?"),
        "{shown}"
    );
    assert_eq!(behaviour(&state(), "chaseBall")["state"], "inactive");

    let r = post("/api/load", r#"{"path": "other.xml"}"#);
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(r.json()["name"], "other");
    let s = state();
    let ids: Vec<&str> = s["entities"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["id"].as_str().unwrap())
        .collect();
    assert_eq!(ids, ["rover"]);
    assert_eq!(s["behaviours"][0]["id"], "sweepLeft");
    // The new application's camera sees the rover where its file places it.
    let mut seen = None;
    for _ in 0..1000 {
        let s = state();
        if let Some(p) = entity(&s, "rover")["pose"].as_array() {
            seen = Some((p[0].as_f64().unwrap(), p[1].as_f64().unwrap()));
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let (x, y) = seen.expect("the rover is seen");
    assert!(
        (x - 1.5).abs() < 0.05 && (y - 0.5).abs() < 0.05,
        "({x}, {y})"
    );
    // The stream says so, with the new ids. (The connection's first message named the old
    // application; a loaded machine may not have read it yet.)
    let e = ws.until("event", 1000, |m| {
        m["event"] == "application" && m["name"] != "api"
    });
    assert_eq!(e["name"], "other");
    let r = post("/api/strategies/sweepLeft/activate", "");
    assert_eq!(r.status, 200, "{}", r.text());
    let e = ws.until("event", 1000, |m| m["event"] == "behaviour");
    assert_eq!(
        (e["behaviour"].as_str(), e["state"].as_str()),
        (Some("sweepLeft"), Some("active"))
    );
    // The old ids are gone.
    assert_eq!(post("/api/strategies/chaseBall/activate", "").status, 404);

    drop(ws);
    server.shutdown();
    inbox.send(Input::Shutdown);
    driver.join().unwrap();
}

/// A simulation for the dashboard's routes: a robot chasing a ball with one potential field,
/// an obstacle, a tour on the same robot, noiseless vision, an 8 × 6 m field.
const SIM: &str = r#"<application name="simapi" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" confidence="0.9" period="16ms" />
  <entity xsi:type="Entity" id="ball" positionId="vision" />
  <entity xsi:type="Entity" id="crate" positionId="vision" />
  <entity xsi:type="OmnidirectionalRobot" id="rover" positionId="vision" maxwheelrotation="2.5">
    <wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
    <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
  </entity>
  <strategy xsi:type="PotentialFieldsStrategy" id="chase" period="16ms">
    <controlledRobot>rover</controlledRobot>
    <referencedEntity>ball</referencedEntity>
    <field xsi:type="FieldCircle" minWidth="0.0" maxWidth="20" powStart="-1.2" powEnd="-1.2">
      <dot><id>ball</id></dot>
    </field>
  </strategy>
  <strategy xsi:type="WaypointsStrategy" id="sweep" epsilon="0.05" laps="1" speed="1.0" period="16ms">
    <controlledRobot>rover</controlledRobot>
    <waypoint><position>-3</position><position>0</position></waypoint>
  </strategy>
  <!-- where things start -->
  <simulation seed="3"   fieldLength="8" fieldWidth="6">
    <place entity="rover" x="-1" y="0" />
    <place entity="ball"  x="1" y="0.5" radius="0.03" />
    <place entity="crate" body="obstacle" x="0" y="-1" radius="0.2"/>
    <vision sensor="vision" noise="0" angleNoise="0" />
  </simulation>
</application>
"#;

/// A simulation in a thread, as fast as it goes, with the API in front of it; dropping it (or
/// [`Sim::finish`]) shuts it down.
struct Sim {
    server: Option<Server>,
    inbox: Inbox,
    driver: Option<JoinHandle<easyrobots_sim::Session>>,
}

impl Sim {
    fn start(
        app: easyrobots_core::model::Application,
        set_up: impl FnOnce(&mut easyrobots_sim::Session),
    ) -> Sim {
        let mut session = easyrobots_sim::Session::new(app, None);
        set_up(&mut session);
        let events = session
            .runtime_mut()
            .subscribe_filtered(1024, easyrobots_web::streamed);
        let inbox = session.inbox();
        let driver = std::thread::spawn(move || {
            session.run_until(Duration::from_secs(3600), |_| {});
            session
        });
        let server = serve(
            Config::new("127.0.0.1:0".parse().unwrap()),
            inbox.clone(),
            events,
        )
        .expect("serves");
        Sim {
            server: Some(server),
            inbox,
            driver: Some(driver),
        }
    }

    fn of(xml: &str) -> Sim {
        Sim::start(
            parse_str(xml, &Origin::named("sim.xml")).unwrap().app,
            |_| {},
        )
    }

    fn addr(&self) -> SocketAddr {
        self.server.as_ref().unwrap().addr()
    }

    fn get(&self, path: &str) -> Reply {
        request(self.addr(), "GET", path, &[], None)
    }

    fn post(&self, path: &str, body: &str) -> Reply {
        request(self.addr(), "POST", path, &[], Some(body.as_bytes()))
    }

    fn state(&self) -> Value {
        let r = self.get("/api/state");
        assert_eq!(r.status, 200, "{}", r.text());
        r.json()
    }

    fn t(&self) -> f64 {
        self.state()["t"].as_f64().unwrap()
    }

    /// Polls the state until `done` holds, at most 1000 times.
    fn until(&self, what: &str, done: impl Fn(&Value) -> bool) -> Value {
        for _ in 0..1000 {
            let s = self.state();
            if done(&s) {
                return s;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        panic!("never: {what}; last state {}", self.state());
    }

    /// Shuts the simulation down and hands its session back.
    fn finish(mut self) -> easyrobots_sim::Session {
        drop(self.server.take());
        self.inbox.send(Input::Shutdown);
        self.driver.take().unwrap().join().unwrap()
    }
}

impl Drop for Sim {
    fn drop(&mut self) {
        drop(self.server.take());
        self.inbox.send(Input::Shutdown);
        if let Some(t) = self.driver.take() {
            let _ = t.join();
        }
    }
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn a_simulation_state_has_its_mode_field_clock_kinds_and_detections() {
    let sim = Sim::of(SIM);
    let s = sim.until("the camera saw all three", |s| {
        s["sensors"][0]["detections"].as_array().unwrap().len() == 3
    });
    assert_eq!(s["mode"], "sim");
    assert_eq!(s["field"], json!({"length": 8.0, "width": 6.0}));
    assert_eq!(s["sim"]["paused"], false);
    assert_eq!(s["sim"]["speed"], Value::Null);
    // Steps count up as the world moves (the camera saw everything at t = 0, before any).
    assert!(s["sim"]["steps"].is_u64(), "{}", s["sim"]);
    sim.until("a physics step", |s| s["sim"]["steps"].as_u64() > Some(0));
    let kinds: Vec<(&str, f64)> = ["ball", "crate", "rover"]
        .iter()
        .map(|id| {
            let e = entity(&s, id);
            (e["kind"].as_str().unwrap(), f(&e["radius"]))
        })
        .collect();
    assert_eq!(kinds, [("ball", 0.03), ("obstacle", 0.2), ("robot", 0.09)]);
    let chase = behaviour(&s, "chase");
    assert_eq!(chase["kind"], "PotentialFieldsStrategy");
    assert_eq!(chase["controlled"], json!(["rover"]));
    // Not active: no field to show yet.
    assert_eq!(chase["field"], false);
    assert_eq!(behaviour(&s, "sweep")["kind"], "WaypointsStrategy");
    // Noiseless vision: each detection is the body where the file placed it (f32 physics).
    let d = &s["sensors"][0]["detections"];
    let ball = d
        .as_array()
        .unwrap()
        .iter()
        .find(|d| d["entity"] == "ball")
        .unwrap();
    let p = ball["pose"].as_array().unwrap();
    assert!(
        (f(&p[0]) - 1.0).abs() < 1e-6 && (f(&p[1]) - 0.5).abs() < 1e-6,
        "{ball}"
    );
    assert!(f(&ball["at"]) <= f(&s["t"]));
    assert_eq!(sim.post("/api/strategies/chase/activate", "").status, 200);
    let s = sim.until("chase active", |s| {
        behaviour(s, "chase")["state"] == "active"
    });
    assert_eq!(behaviour(&s, "chase")["field"], true);
    assert_eq!(behaviour(&s, "sweep")["field"], false);
}

#[test]
fn a_real_run_state_says_run_with_default_sizes_and_raw_detections() {
    let run = Run::start(XML, |_| {});
    let s = run.state();
    assert_eq!(s["mode"], "run");
    assert_eq!(s["field"], Value::Null);
    assert_eq!(s["sim"], Value::Null);
    assert_eq!(entity(&s, "ball")["kind"], "ball");
    assert_eq!(entity(&s, "ball")["radius"], 0.0215);
    assert_eq!(entity(&s, "striker")["kind"], "robot");
    assert_eq!(entity(&s, "striker")["radius"], 0.09);
    assert_eq!(s["sensors"][0]["detections"], json!([]));
    push(&run, "ball", [0.5, -0.25, 1.0]);
    let s = run.until("detected", |s| {
        !s["sensors"][0]["detections"].as_array().unwrap().is_empty()
    });
    let d = &s["sensors"][0]["detections"][0];
    assert_eq!(d["entity"], "ball");
    assert_eq!(d["pose"], json!([0.5, -0.25, 1.0]));
    assert_eq!(d["at"], entity(&s, "ball")["measured_at"]);
    // An object whose id says nothing is an object of unknown size.
    let crowd = crowded();
    let run = Run::start(&crowd.replace("id=\"ball0\"", "id=\"crate\""), |_| {});
    let s = run.state();
    assert_eq!(entity(&s, "crate")["kind"], "object");
    assert_eq!(entity(&s, "crate")["radius"], Value::Null);
}

#[test]
fn a_paused_simulation_stands_still_answers_everything_and_steps_exactly() {
    let sim = Sim::of(SIM);
    let r = sim.post("/api/sim/clock", r#"{"paused": true}"#);
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(r.json(), json!({"paused": true, "speed": null}));
    let before = sim.state();
    assert_eq!(before["sim"]["paused"], true);
    // Commands are answered while paused; time does not move for them.
    assert_eq!(sim.post("/api/strategies/chase/activate", "").status, 200);
    let after = sim.state();
    assert_eq!(behaviour(&after, "chase")["state"], "active");
    assert_eq!(after["t"], before["t"]);
    assert_eq!(after["sim"]["steps"], before["sim"]["steps"]);

    // Half a second, exactly, then paused again.
    let t0 = f(&after["t"]);
    let r = sim.post("/api/sim/step", r#"{"seconds": 0.5}"#);
    assert_eq!(r.status, 200, "{}", r.text());
    let t1 = f(&r.json()["t"]);
    assert!((t1 - (t0 + 0.5)).abs() < 1e-9, "{t0} + 0.5 gave {t1}");
    let s = sim.state();
    assert_eq!(f(&s["t"]), t1);
    assert_eq!(s["sim"]["paused"], true);
    assert!(
        behaviour(&s, "chase")["ticks"].as_u64().unwrap() >= 31,
        "0.5 s at 16 ms"
    );
    // No body: one physics step, at most 20 ms.
    let steps = s["sim"]["steps"].as_u64().unwrap();
    let r = sim.post("/api/sim/step", "");
    assert_eq!(r.status, 200, "{}", r.text());
    let t2 = f(&r.json()["t"]);
    assert!(t2 > t1 && t2 - t1 <= 0.020 + 1e-9, "{t1} → {t2}");
    assert_eq!(sim.state()["sim"]["steps"].as_u64().unwrap(), steps + 1);

    for (body, status, words) in [
        (r#"{"seconds": 10.5}"#, 422, "out of range"),
        (r#"{"seconds": 0}"#, 422, "out of range"),
        (r#"{"seconds": -1}"#, 422, "out of range"),
        (r#"{"seconds": "1s"}"#, 400, "must be a number"),
        (r#"{"second": 1}"#, 400, "unknown field `second`"),
    ] {
        let r = sim.post("/api/sim/step", body);
        assert_eq!(r.status, status, "{body}: {}", r.text());
        assert!(r.error().1.contains(words), "{body}: {}", r.text());
    }
    assert_eq!(f(&sim.state()["t"]), t2, "a refused step moved nothing");

    // Pace: reported, checked.
    let r = sim.post("/api/sim/clock", r#"{"speed": 2}"#);
    assert_eq!(r.json(), json!({"paused": true, "speed": 2.0}));
    assert_eq!(sim.state()["sim"]["speed"], 2.0);
    for (body, status) in [
        (r#"{"speed": 0.2}"#, 422),
        (r#"{"speed": 65}"#, 422),
        (r#"{"speed": "fast"}"#, 400),
        (r#"{"paused": "yes"}"#, 400),
        ("[1]", 400),
    ] {
        let r = sim.post("/api/sim/clock", body);
        assert_eq!(r.status, status, "{body}: {}", r.text());
    }
    let r = sim.post("/api/sim/clock", r#"{"speed": null}"#);
    assert_eq!(r.json(), json!({"paused": true, "speed": null}));
    // An empty body changes nothing and tells the clock.
    assert_eq!(
        sim.post("/api/sim/clock", "").json(),
        json!({"paused": true, "speed": null})
    );

    // Resumed: time goes on, and stepping is refused.
    let r = sim.post("/api/sim/clock", r#"{"paused": false}"#);
    assert_eq!(r.json()["paused"], false);
    sim.until("time moves again", |s| f(&s["t"]) > t2);
    let r = sim.post("/api/sim/step", "");
    assert_eq!(r.status, 409, "{}", r.text());
    assert!(r.error().1.contains("pause it first"), "{}", r.text());
}

#[test]
fn ctrl_c_ends_a_paused_simulation_at_once() {
    let sim = Sim::of(SIM);
    assert_eq!(
        sim.post("/api/sim/clock", r#"{"paused": true}"#).status,
        200
    );
    let t = sim.t();
    // The driver is blocked on its inbox; the shutdown wakes it and it ends where it stood.
    let session = sim.finish();
    // Exactly: the state's time is printed and parsed back without loss (serde_json's
    // `float_roundtrip`).
    assert_eq!(session.now().as_secs_f64(), t);
    assert!(session.driver().is_shut_down());
}

#[test]
fn a_real_run_has_no_clock_and_no_bodies_to_move() {
    let run = Run::start(XML, |_| {});
    for (path, body, words) in [
        (
            "/api/sim/clock",
            r#"{"paused": true}"#,
            "only a simulation has a clock to pause",
        ),
        (
            "/api/sim/step",
            "",
            "only a simulation has a clock to pause",
        ),
        (
            "/api/sim/entities/ball/pose",
            r#"{"pose": [0, 0, 0]}"#,
            "only a simulation has bodies to move",
        ),
        ("/api/sim/scene", "", "only a simulation has bodies to move"),
    ] {
        let r = run.post(path, Some(body));
        assert_eq!(r.status, 409, "{path}: {}", r.text());
        let (kind, message) = r.error();
        assert_eq!(kind, "conflict");
        assert!(message.contains(words), "{path}: {message}");
    }
    // The run goes on.
    let t = f(&run.state()["t"]);
    run.until("time moves", |s| f(&s["t"]) > t);
}

#[test]
fn a_simulation_whose_clock_is_held_refuses_pause_and_pace_but_says_the_clock() {
    let app = parse_str(SIM, &Origin::named("sim.xml")).unwrap().app;
    let sim = Sim::start(app, |s| {
        s.driver_mut().set_speed(Some(1.0));
        s.driver_mut().hold_clock("--vision-out sends at real time");
    });
    for body in [
        r#"{"paused": true}"#,
        r#"{"speed": 2}"#,
        r#"{"speed": null}"#,
    ] {
        let r = sim.post("/api/sim/clock", body);
        assert_eq!(r.status, 409, "{body}: {}", r.text());
        assert_eq!(r.error().1, "--vision-out sends at real time");
    }
    let r = sim.post("/api/sim/clock", r#"{"paused": false, "speed": 1}"#);
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(r.json(), json!({"paused": false, "speed": 1.0}));
    assert_eq!(sim.state()["sim"]["paused"], false);
}

#[test]
fn a_body_moved_by_hand_is_seen_there_and_bad_moves_are_refused() {
    let sim = Sim::of(SIM);
    let r = sim.post(
        "/api/sim/entities/ball/pose",
        r#"{"pose": [-2.5, 1.25, 0.5]}"#,
    );
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(
        r.json(),
        json!({"entity": "ball", "pose": [-2.5, 1.25, 0.5]})
    );
    // Vision measures the new truth, as it measures any motion.
    let s = sim.until("the ball is seen where it was put", |s| {
        let p = &entity(s, "ball")["pose"];
        p.is_array() && (f(&p[0]) + 2.5).abs() < 1e-6 && (f(&p[1]) - 1.25).abs() < 1e-6
    });
    let d = s["sensors"][0]["detections"].as_array().unwrap();
    let seen = d.iter().find(|d| d["entity"] == "ball").unwrap();
    assert!((f(&seen["pose"][0]) + 2.5).abs() < 1e-6, "{seen}");

    let r = sim.post("/api/sim/entities/bal/pose", r#"{"pose": [0, 0, 0]}"#);
    assert_eq!(r.status, 404, "{}", r.text());
    assert!(
        r.json()["error"]["message"]
            .as_str()
            .unwrap()
            .contains("did you mean `ball`?"),
        "{}",
        r.text()
    );
    // The field is 8 × 6 m: a ball of radius 0.03 fits within x ±3.97, y ±2.97.
    for pose in ["[3.98, 0, 0]", "[0, -2.98, 0]", "[100, 0, 0]"] {
        let r = sim.post(
            "/api/sim/entities/ball/pose",
            &format!(r#"{{"pose": {pose}}}"#),
        );
        assert_eq!(r.status, 422, "{pose}: {}", r.text());
        let (kind, message) = r.error();
        assert_eq!(kind, "invalid");
        assert!(
            message.contains("outside the walls") && message.contains("x ±3.9700"),
            "{message}"
        );
    }
    assert_eq!(
        sim.post("/api/sim/entities/ball/pose", r#"{"pose": [3.96, 0, 0]}"#)
            .status,
        200
    );
    for body in [
        r#"{"pose": [1, 2]}"#,
        r#"{"pose": "here"}"#,
        "{}",
        r#"{"pose": [0,0,0], "x": 1}"#,
    ] {
        let r = sim.post("/api/sim/entities/ball/pose", body);
        assert_eq!(r.status, 400, "{body}: {}", r.text());
    }
    let session = sim.finish();
    // The truth is where the last good move put it, at rest, and the move was counted.
    let ball = session.runtime().app().entities.find("ball").unwrap();
    let p = session.world().pose(ball);
    assert!((p.x - 3.96).abs() < 1e-6 && p.y.abs() < 1e-6, "{p:?}");
    assert_eq!(session.world().twist(ball).vx, 0.0);
    assert_eq!(session.world().teleports(ball), 2);
}

#[test]
fn a_field_sampled_on_a_grid_points_at_the_ball_with_the_declared_strength() {
    let sim = Sim::of(SIM);
    assert_eq!(
        sim.post("/api/sim/clock", r#"{"paused": true}"#).status,
        200
    );
    // Not active yet: nothing to sample.
    let r = sim.get("/api/strategies/chase/field");
    assert_eq!(r.status, 409, "{}", r.text());
    assert!(r.error().1.contains("not active"), "{}", r.text());
    assert_eq!(sim.post("/api/strategies/chase/activate", "").status, 200);
    // The camera saw the ball at its place (1, 0.5) at t = 0, before the pause.
    sim.until("the ball is seen", |s| entity(s, "ball")["pose"].is_array());
    let ball = {
        let s = sim.state();
        let p = &entity(&s, "ball")["pose"];
        (f(&p[0]), f(&p[1]))
    };
    let r = sim.get("/api/strategies/chase/field?step=0.5");
    assert_eq!(r.status, 200, "{}", r.text());
    let v = r.json();
    assert_eq!(v["robot"], "rover");
    assert_eq!(v["step"], 0.5);
    let points = v["points"].as_array().unwrap();
    // 8 × 6 m at 0.5 m: x from -4 to 4 (17), y from -3 to 3 (13).
    assert_eq!(points.len(), 17 * 13);
    assert_eq!(points[0], json!([-4.0, -3.0, points[0][2], points[0][3]]));
    assert_eq!((f(&points[16][0]), f(&points[16][1])), (4.0, -3.0));
    assert_eq!((f(&points[17][0]), f(&points[17][1])), (-4.0, -2.5));
    // One circle, powStart = powEnd = -1.2 out to 20 m: 1.2 m/s straight at the ball, from
    // everywhere but the ball itself.
    for p in points {
        let (x, y, vx, vy) = (f(&p[0]), f(&p[1]), f(&p[2]), f(&p[3]));
        let (dx, dy) = (ball.0 - x, ball.1 - y);
        let r = dx.hypot(dy);
        if r == 0.0 {
            assert_eq!((vx, vy), (0.0, 0.0));
            continue;
        }
        assert!(
            (vx - 1.2 * dx / r).abs() < 1e-9 && (vy - 1.2 * dy / r).abs() < 1e-9,
            "{p}"
        );
    }
    // The default step is 0.25 m: 33 × 25 points.
    let r = sim.get("/api/strategies/chase/field");
    assert_eq!(r.json()["points"].as_array().unwrap().len(), 33 * 25);

    for (path, status, words) in [
        ("/api/strategies/chase/field?step=0.05", 422, "19481 points"),
        ("/api/strategies/chase/field?step=0.01", 422, "out of range"),
        ("/api/strategies/chase/field?step=3", 422, "out of range"),
        (
            "/api/strategies/chase/field?step=big",
            400,
            "must be a number",
        ),
        (
            "/api/strategies/chase/field?stp=1",
            400,
            "unknown query parameter",
        ),
        (
            "/api/strategies/sweep/field",
            409,
            "not a PotentialFieldsStrategy",
        ),
        ("/api/strategies/chace/field", 404, "did you mean `chase`?"),
    ] {
        let r = sim.get(path);
        assert_eq!(r.status, status, "{path}: {}", r.text());
        assert!(
            r.json()["error"]["message"]
                .as_str()
                .unwrap()
                .contains(words),
            "{path}: {}",
            r.text()
        );
    }
    // A real run knows no field size.
    let run = Run::start(XML, |_| {});
    assert_eq!(
        run.post("/api/strategies/chaseBall/activate", None).status,
        200
    );
    let r = run.get("/api/strategies/chaseBall/field");
    assert_eq!(r.status, 409, "{}", r.text());
    assert!(r.error().1.contains("not known"), "{}", r.text());
}

#[test]
fn the_scene_is_saved_into_the_file_keeping_every_other_byte() {
    let root = TempDir::new("scene");
    let file = root.0.join("scene.xml");
    std::fs::write(&file, SIM).unwrap();
    let loaded = easyrobots_config::load(&file).unwrap();
    let sim = Sim::start(loaded.app, |_| {});
    assert_eq!(
        sim.post("/api/sim/clock", r#"{"paused": true}"#).status,
        200
    );
    let r = sim.post(
        "/api/sim/entities/ball/pose",
        r#"{"pose": [0.5, -0.75, 0.25]}"#,
    );
    assert_eq!(r.status, 200, "{}", r.text());
    let r = sim.post("/api/sim/scene", "");
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(
        r.json(),
        json!({"path": file.display().to_string(), "placed": 3})
    );
    // The file before, byte for byte, in FILE.bak.
    assert_eq!(
        std::fs::read_to_string(root.0.join("scene.xml.bak")).unwrap(),
        SIM
    );
    // Only the places' x, y and theta changed (theta added where it was missing); the
    // comment, the spacing, the quoting and the order are as they were.
    let expected = SIM
        .replace(
            r#"<place entity="rover" x="-1" y="0" />"#,
            r#"<place entity="rover" x="-1" y="0" theta="0" />"#,
        )
        .replace(
            r#"<place entity="ball"  x="1" y="0.5" radius="0.03" />"#,
            r#"<place entity="ball"  x="0.5" y="-0.75" radius="0.03" theta="0.25" />"#,
        )
        .replace(
            r#"<place entity="crate" body="obstacle" x="0" y="-1" radius="0.2"/>"#,
            r#"<place entity="crate" body="obstacle" x="0" y="-1" radius="0.2" theta="0"/>"#,
        );
    assert_ne!(expected, SIM);
    assert_eq!(std::fs::read_to_string(&file).unwrap(), expected);
    // It loads, and a new simulation of it starts where the scene was.
    let again = easyrobots_config::load(&file)
        .expect("the saved file loads")
        .app;
    let session = easyrobots_sim::Session::new(again, None);
    let app = session.runtime().app().clone();
    for (id, x, y, theta) in [
        ("rover", -1.0, 0.0, 0.0),
        ("ball", 0.5, -0.75, 0.25),
        ("crate", 0.0, -1.0, 0.0),
    ] {
        let p = session.world().pose(app.entities.find(id).unwrap());
        assert!(
            (p.x - x).abs() < 1e-6 && (p.y - y).abs() < 1e-6 && (p.theta - theta).abs() < 1e-6,
            "{id}: {p:?}"
        );
    }

    // A file that cannot be read or written any more is a JSON error, and the run goes on.
    std::fs::remove_file(&file).unwrap();
    let r = sim.post("/api/sim/scene", "");
    assert_eq!(r.status, 500, "{}", r.text());
    let (kind, message) = r.error();
    assert_eq!(kind, "io");
    assert!(
        message.starts_with(&format!("cannot read {}", file.display())),
        "{message}"
    );
    std::fs::create_dir(&file).unwrap();
    let r = sim.post("/api/sim/scene", "");
    assert_eq!(r.status, 500, "{}", r.text());
    assert_eq!(r.error().0, "io");
    assert_eq!(sim.state()["sim"]["paused"], true);
    // A file that is not XML any more is not overwritten.
    std::fs::remove_dir(&file).unwrap();
    std::fs::write(&file, "<application>").unwrap();
    let r = sim.post("/api/sim/scene", "");
    assert_eq!(r.status, 409, "{}", r.text());
    assert!(r.error().1.contains("not well-formed"), "{}", r.text());
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "<application>");
}

#[test]
fn an_application_that_came_from_no_file_has_no_scene_to_save() {
    let sim = Sim::of(SIM);
    let r = sim.post("/api/sim/scene", "");
    assert_eq!(r.status, 409, "{}", r.text());
    assert!(
        r.error().1.contains("did not come from a file"),
        "{}",
        r.text()
    );
}

#[test]
fn the_websocket_takes_the_token_from_the_query_and_nothing_else_does() {
    let run = Run::start(XML, |c| c.token = Some("t0ken".into()));
    assert_eq!(Ws::handshake(run.addr(), "/api/events?token=t0ken").0, 101);
    assert_eq!(
        Ws::handshake(run.addr(), "/api/events?x=1&token=t0ken").0,
        101
    );
    assert_eq!(Ws::handshake(run.addr(), "/api/events?token=t0ke").0, 401);
    // Other routes take only the header: a token in a URL ends up in logs and histories.
    let r = request(run.addr(), "GET", "/api/state?token=t0ken", &[], None);
    assert_eq!(r.status, 401, "{}", r.text());
    let r = request(
        run.addr(),
        "GET",
        "/api/state",
        &[("Authorization", "Bearer t0ken")],
        None,
    );
    assert_eq!(r.status, 200);
}

/// Makes a file unwritable: read-only permissions, and for a user they do not bind (root),
/// the immutable attribute (`chattr +i`). Undone when dropped.
struct Unwritable(PathBuf);

impl Unwritable {
    fn new(file: &std::path::Path) -> Unwritable {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(file, std::fs::Permissions::from_mode(0o444)).unwrap();
        if std::fs::OpenOptions::new().write(true).open(file).is_ok() {
            let done = std::process::Command::new("chattr")
                .arg("+i")
                .arg(file)
                .status();
            assert!(
                done.is_ok_and(|s| s.success()),
                "cannot make {} unwritable for this user (root without chattr)",
                file.display()
            );
        }
        Unwritable(file.to_owned())
    }
}

impl Drop for Unwritable {
    fn drop(&mut self) {
        use std::os::unix::fs::PermissionsExt;
        let _ = std::process::Command::new("chattr")
            .arg("-i")
            .arg(&self.0)
            .status();
        let _ = std::fs::set_permissions(&self.0, std::fs::Permissions::from_mode(0o644));
    }
}

#[test]
fn a_read_only_application_file_is_a_json_error_and_stays_as_it_was() {
    let root = TempDir::new("scene-ro");
    let file = root.0.join("ro.xml");
    std::fs::write(&file, SIM).unwrap();
    let sim = Sim::start(easyrobots_config::load(&file).unwrap().app, |_| {});
    let guard = Unwritable::new(&file);
    let r = sim.post("/api/sim/scene", "");
    assert_eq!(r.status, 500, "{}", r.text());
    let (kind, message) = r.error();
    assert_eq!(kind, "io");
    assert!(
        message.starts_with(&format!("cannot write {}", file.display())),
        "{message}"
    );
    drop(guard);
    assert_eq!(std::fs::read_to_string(&file).unwrap(), SIM);
    // Nothing was backed up for a write that could not happen.
    assert!(!root.0.join("ro.xml.bak").exists());
    // The run goes on.
    let t = sim.t();
    sim.until("time moves", |s| f(&s["t"]) > t);
}

#[test]
fn a_real_run_shows_the_field_a_source_reported_and_samples_over_it() {
    let run = Run::start(XML, |_| {});
    let field = |size| Input::Field {
        generation: run.generation,
        size,
    };
    // Nonsense is not taken.
    run.inbox.send(field((f64::NAN, 2.0)));
    run.inbox.send(field((0.0, 2.0)));
    run.inbox.send(field((4.0, 2.0)));
    let s = run.until("the field is known", |s| !s["field"].is_null());
    assert_eq!(s["field"], json!({"length": 4.0, "width": 2.0}));
    push(&run, "ball", [1.0, 0.0, 0.0]);
    push(&run, "striker", [-1.0, 0.0, 0.0]);
    assert_eq!(
        run.post("/api/strategies/chaseBall/activate", None).status,
        200
    );
    let s = run.until("active", |s| behaviour(s, "chaseBall")["field"] == true);
    assert_eq!(s["mode"], "run");
    let r = run.get("/api/strategies/chaseBall/field?step=1");
    assert_eq!(r.status, 200, "{}", r.text());
    let points = r.json()["points"].as_array().unwrap().clone();
    // 4 × 2 m at 1 m: x −2 … 2, y −1 … 1.
    assert_eq!(points.len(), 5 * 3);
    // At (−1, −1): 1.2 m/s towards the ball at (1, 0), along (2, 1)/√5.
    let at = points
        .iter()
        .find(|p| p[0] == -1.0 && p[1] == -1.0)
        .unwrap();
    let n = 5f64.sqrt();
    assert!(
        (f(&at[2]) - 2.4 / n).abs() < 1e-9 && (f(&at[3]) - 1.2 / n).abs() < 1e-9,
        "{at:?}"
    );
    // Another application's report is not this one's.
    let other = Run::start(XML, |_| {});
    other.inbox.send(Input::Field {
        generation: run.generation,
        size: (9.0, 6.0),
    });
    assert_eq!(other.state()["field"], Value::Null);
}

#[test]
fn a_step_past_the_end_of_the_run_is_answered_where_the_run_ended() {
    let app = parse_str(SIM, &Origin::named("sim.xml")).unwrap().app;
    let mut session = easyrobots_sim::Session::new(app, None);
    let events = session.runtime_mut().subscribe(16);
    let inbox = session.inbox();
    // Paused before anything moves: the first turn takes this in before the world steps.
    inbox.send(Input::Command(easyrobots_runtime::driver::Command::Clock {
        paused: Some(true),
        speed: None,
        reply: None,
    }));
    let driver = std::thread::spawn(move || {
        session.run_until(Duration::from_secs(1), |_| {});
        session.halt();
        session
    });
    let server = serve(
        Config::new("127.0.0.1:0".parse().unwrap()),
        inbox.clone(),
        events,
    )
    .unwrap();
    let addr = server.addr();
    let state = request(addr, "GET", "/api/state", &[], None).json();
    assert_eq!(
        (state["t"].as_f64(), state["sim"]["paused"].as_bool()),
        (Some(0.0), Some(true))
    );
    // `--for 1s` ends the run half way through a 2 s step: the step says where.
    let r = request(
        addr,
        "POST",
        "/api/sim/step",
        &[],
        Some(br#"{"seconds": 2}"#),
    );
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(r.json()["t"], 1.0);
    let session = driver.join().unwrap();
    assert_eq!(session.now(), Duration::from_secs(1));
    server.shutdown();
}

#[test]
fn a_file_without_a_simulation_gets_one_with_every_entity_placed() {
    let root = TempDir::new("scene-new");
    let file = root.0.join("bare.xml");
    std::fs::write(&file, XML).unwrap();
    let sim = Sim::start(easyrobots_config::load(&file).unwrap().app, |_| {});
    assert_eq!(
        sim.post("/api/sim/clock", r#"{"paused": true}"#).status,
        200
    );
    let r = sim.post(
        "/api/sim/entities/striker/pose",
        r#"{"pose": [1.25, -0.5, 3]}"#,
    );
    assert_eq!(r.status, 200, "{}", r.text());
    let r = sim.post("/api/sim/scene", "");
    assert_eq!(r.json()["placed"], 2);
    let saved = std::fs::read_to_string(&file).unwrap();
    // Everything before the new element is the file as it was; it ends the application.
    let (head, tail) = saved.split_at(XML.rfind("</application>").unwrap());
    assert!(XML.starts_with(head), "{saved}");
    assert!(
        tail.starts_with("  <simulation>\n    <place entity=\"ball\" x=\""),
        "{tail}"
    );
    assert!(
        tail.contains("<place entity=\"striker\" x=\"1.25\" y=\"-0.5\" theta=\"3\" />"),
        "{tail}"
    );
    assert!(
        tail.ends_with("  </simulation>\n</application>\n"),
        "{tail}"
    );
    let again = easyrobots_config::load(&file).expect("loads").app;
    let session = easyrobots_sim::Session::new(again, None);
    let striker = session.runtime().app().entities.find("striker").unwrap();
    let p = session.world().pose(striker);
    assert!(
        (p.x - 1.25).abs() < 1e-6 && (p.y + 0.5).abs() < 1e-6 && (p.theta - 3.0).abs() < 1e-6,
        "{p:?}"
    );
}

#[test]
fn a_field_around_the_robot_itself_moves_with_it() {
    // The striker's own circle: wherever it stands it is at the centre, where a circle is zero.
    let own = XML.replace("<dot><id>ball</id></dot>", "<dot><id>striker</id></dot>");
    let run = Run::start(&own, |_| {});
    run.inbox.send(Input::Field {
        generation: run.generation,
        size: (2.0, 2.0),
    });
    push(&run, "striker", [0.3, 0.3, 0.0]);
    assert_eq!(
        run.post("/api/strategies/chaseBall/activate", None).status,
        200
    );
    run.until("sampleable", |s| behaviour(s, "chaseBall")["field"] == true);
    let r = run.get("/api/strategies/chaseBall/field?step=0.5");
    let points = r.json()["points"].as_array().unwrap().clone();
    assert_eq!(points.len(), 25);
    assert!(
        points.iter().all(|p| p[2] == 0.0 && p[3] == 0.0),
        "{points:?}"
    );
}

/// Every time the API prints parses back to the same number: serde_json's default float
/// parsing misses the last place for about 1 printed time in 1,500 (found by the sweep below;
/// `1.0630393439999999` is one), which its `float_roundtrip` feature corrects.
#[test]
fn printed_times_parse_back_exactly() {
    let mut off = Vec::new();
    for k in 0..200_000u64 {
        let t = Duration::from_nanos(k * 1_000_037 + 13).as_secs_f64();
        let text = serde_json::to_string(&json!({ "t": t })).unwrap();
        let back: Value = serde_json::from_str(&text).unwrap();
        if back["t"].as_f64() != Some(t) {
            off.push(text);
        }
    }
    assert!(
        off.is_empty(),
        "{} parsed back off, e.g. {}",
        off.len(),
        off[0]
    );
}
