//! Issue 17, items 4, 5 and 8: which web pages and host names the API obeys, how long and how
//! much a client may hold, and what pushed poses and loads may reach. Raw bytes on loopback
//! sockets wherever the test must control them (Host, Origin, a stalled head or body).

use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;

use serde_json::{json, Value};

use super::{behaviour, parse_reply, Reply, Run, Sim, TempDir, Ws, SIM, XML};

/// How long a test waits for the server before it calls the server hung: far beyond every
/// timeout the tests configure (1 s), so only "never" fails.
const PATIENCE: Duration = Duration::from_secs(15);

fn connect(addr: SocketAddr) -> TcpStream {
    let s = TcpStream::connect(addr).expect("connects");
    s.set_read_timeout(Some(PATIENCE)).unwrap();
    s
}

/// Reads one reply: its head, then the body its `content-length` declares; an error when the
/// server says nothing within [`PATIENCE`] or closes first.
fn read_reply(s: &mut TcpStream) -> Result<Reply, String> {
    let mut raw = Vec::new();
    let mut buf = [0u8; 4096];
    loop {
        if let Some(end) = raw.windows(4).position(|w| w == b"\r\n\r\n") {
            let head = String::from_utf8_lossy(&raw[..end]).to_ascii_lowercase();
            let length = head
                .lines()
                .find_map(|l| l.strip_prefix("content-length:"))
                .map_or(0, |v| v.trim().parse::<usize>().unwrap());
            if raw.len() >= end + 4 + length {
                raw.truncate(end + 4 + length);
                return Ok(parse_reply(&raw));
            }
        }
        match s.read(&mut buf) {
            Ok(0) => return Err(format!("closed after {:?}", String::from_utf8_lossy(&raw))),
            Ok(n) => raw.extend_from_slice(&buf[..n]),
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                return Err(format!("no reply within {PATIENCE:?}"))
            }
            Err(e) => return Err(format!("{e} after {:?}", String::from_utf8_lossy(&raw))),
        }
    }
}

/// `bytes` on a fresh connection, and the reply.
fn exchange(addr: SocketAddr, bytes: &str) -> Reply {
    let mut s = connect(addr);
    s.write_all(bytes.as_bytes()).unwrap();
    read_reply(&mut s).unwrap_or_else(|e| panic!("{bytes:?}: {e}"))
}

/// A request with exactly these header lines (each ending in CRLF) and no body.
fn with_headers(addr: SocketAddr, method: &str, path: &str, headers: &str) -> Reply {
    let len = if method == "POST" {
        "Content-Length: 0\r\n"
    } else {
        ""
    };
    exchange(
        addr,
        &format!("{method} {path} HTTP/1.1\r\n{headers}{len}Connection: close\r\n\r\n"),
    )
}

/// Whether the server closes the connection (EOF or reset) before [`PATIENCE`] runs out;
/// whatever it sent before is discarded.
fn closed_by_server(s: &mut TcpStream) -> bool {
    let mut buf = [0u8; 4096];
    loop {
        match s.read(&mut buf) {
            Ok(0) => return true,
            Ok(_) => {}
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                return false
            }
            Err(_) => return true,
        }
    }
}

fn assert_forbidden(r: &Reply, what: &str, says: &str) {
    assert_eq!(r.status, 403, "{what}: {}", r.text());
    let (kind, message) = r.error();
    assert_eq!(kind, "forbidden", "{what}");
    assert!(message.contains(says), "{what}: {message}");
}

#[test]
fn requests_from_a_foreign_web_page_are_refused_and_change_nothing() {
    let apps = TempDir::new("origin");
    std::fs::write(apps.0.join("other.xml"), XML).unwrap();
    let run = Run::start(XML, |c| c.apps = Some(apps.0.clone()));
    let addr = run.addr();
    let host = format!("Host: {addr}\r\n");
    assert_eq!(run.post("/api/strategies/sweep/activate", None).status, 200);

    // A page elsewhere posts a "simple" request, the kind a browser sends without asking.
    let other_port = format!("http://localhost:{}", addr.port());
    for origin in ["http://evil.example", "null", other_port.as_str()] {
        let headers = format!("{host}Origin: {origin}\r\nContent-Type: text/plain\r\n");
        let r = with_headers(addr, "POST", "/api/stop", &headers);
        assert_forbidden(&r, origin, "requests from other web pages are refused");
        assert!(r.error().1.contains(&format!("{origin:?}")), "{}", r.text());
        let r = with_headers(addr, "POST", "/api/strategies/chaseBall/activate", &headers);
        assert_forbidden(&r, origin, "Origin");
        let r = with_headers(addr, "GET", "/api/state", &headers);
        assert_forbidden(&r, origin, "Origin");
        let body = r#"{"path": "other.xml"}"#;
        let r = exchange(
            addr,
            &format!(
                "POST /api/load HTTP/1.1\r\n{headers}Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
                body.len()
            ),
        );
        assert_forbidden(&r, origin, "Origin");
    }
    // None of it reached the control loop: sweep still runs, chaseBall never started.
    let s = run.state();
    assert_eq!(behaviour(&s, "sweep")["state"], "active");
    assert_eq!(behaviour(&s, "chaseBall")["state"], "inactive");

    // A WebSocket from that page is refused before the upgrade; one from our page is not.
    let evil = "Origin: http://evil.example\r\n";
    assert_eq!(Ws::handshake_with(addr, "/api/events", None, evil).0, 403);
    let own = format!("Origin: http://{addr}\r\n");
    let (status, ws) = Ws::handshake_with(addr, "/api/events", None, &own);
    assert_eq!(status, 101);
    ws.unwrap().until("state", 10, |_| true);

    // Our own page (its Origin is the Host it was reached by) and clients without an Origin
    // are obeyed.
    let r = with_headers(addr, "POST", "/api/stop", &format!("{host}{own}"));
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(behaviour(&run.state(), "sweep")["state"], "inactive");
    let local = format!("localhost:{}", addr.port());
    let r = with_headers(
        addr,
        "POST",
        "/api/strategies/sweep/activate",
        &format!("Host: {local}\r\nOrigin: http://{local}\r\n"),
    );
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(run.post("/api/stop", None).status, 200);
    // The dashboard's page holds no data: other pages may still link to it.
    let r = with_headers(addr, "GET", "/", &format!("{host}{evil}"));
    assert_eq!(r.status, 200, "{}", r.text());
}

#[test]
fn a_host_that_is_not_this_server_is_refused_whatever_it_asks() {
    let run = Run::start(XML, |c| c.hosts = vec!["robots.lab".into()]);
    let addr = run.addr();
    let port = addr.port();
    // A name rebound to 127.0.0.1 by a page's author: the browser sends that name.
    for (method, path) in [("GET", "/api/state"), ("POST", "/api/stop"), ("GET", "/")] {
        let r = with_headers(
            addr,
            method,
            path,
            &format!("Host: evil.example:{port}\r\n"),
        );
        assert_forbidden(
            &r,
            path,
            "is neither this server's address nor a loopback name",
        );
        assert_eq!(
            r.json()["error"]["help"],
            format!("reach the API as http://{addr}/ or http://localhost:{port}/")
        );
    }
    let r = with_headers(
        addr,
        "POST",
        "/api/strategies/sweep/activate",
        &format!("Host: evil.example:{port}\r\n"),
    );
    assert_eq!(r.status, 403);
    assert_eq!(behaviour(&run.state(), "sweep")["state"], "inactive");
    // Loopback names with any port, our address, and the names given in the configuration.
    for host in [
        format!("localhost:{port}"),
        "LOCALHOST".into(),
        format!("127.0.0.2:{port}"),
        format!("[::1]:{port}"),
        addr.to_string(),
        format!("robots.lab:{port}"),
    ] {
        let r = with_headers(addr, "GET", "/api/health", &format!("Host: {host}\r\n"));
        assert_eq!(r.status, 200, "{host}: {}", r.text());
    }
    // HTTP/1.1 requires a Host.
    let r = exchange(
        addr,
        "GET /api/health HTTP/1.1\r\nConnection: close\r\n\r\n",
    );
    assert_eq!(r.status, 400, "{}", r.text());
    assert_eq!(
        r.error(),
        (
            "bad_request".into(),
            "the request has no Host header".into()
        )
    );
}

#[test]
fn a_head_that_never_ends_and_an_idle_connection_are_closed_after_the_header_timeout() {
    let run = Run::start(XML, |c| c.header_timeout = Duration::from_secs(1));
    let addr = run.addr();
    // Slowloris: a head begun and never finished.
    let mut slow = connect(addr);
    write!(slow, "GET /api/health HTTP/1.1\r\nHost: {addr}\r\nX-A: ").unwrap();
    // A connection that never says anything.
    let mut silent = connect(addr);
    // A kept-alive connection after its answer.
    let mut kept = connect(addr);
    write!(kept, "GET /api/health HTTP/1.1\r\nHost: {addr}\r\n\r\n").unwrap();
    let r = read_reply(&mut kept).unwrap();
    assert_eq!(r.status, 200, "{}", r.text());
    assert!(
        closed_by_server(&mut slow),
        "the unfinished head is still open"
    );
    assert!(
        closed_by_server(&mut silent),
        "the silent connection is still open"
    );
    assert!(
        closed_by_server(&mut kept),
        "the idle kept-alive connection is still open"
    );
    // And the server serves on.
    assert_eq!(run.get("/api/health").status, 200);
}

#[test]
fn a_body_that_stalls_is_408_after_the_body_timeout() {
    let run = Run::start(XML, |c| c.body_timeout = Duration::from_secs(1));
    let addr = run.addr();
    let mut s = connect(addr);
    write!(
        s,
        "POST /api/sensors/cam/pose HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\n\
         Content-Length: 40\r\n\r\n{{\"entity\""
    )
    .unwrap();
    let r = read_reply(&mut s).unwrap();
    assert_eq!(r.status, 408, "{}", r.text());
    assert_eq!(
        r.error(),
        (
            "timeout".into(),
            "the request body did not arrive within 1 s".into()
        )
    );
    assert!(closed_by_server(&mut s));
}

#[test]
fn a_declared_body_over_the_limit_is_413_before_a_byte_of_it_is_sent() {
    let run = Run::start(XML, |_| {});
    let addr = run.addr();
    let mut s = connect(addr);
    write!(
        s,
        "POST /api/sensors/cam/pose HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\n\
         Content-Length: 99999999999\r\n\r\n"
    )
    .unwrap();
    let r = read_reply(&mut s).unwrap();
    assert_eq!(r.status, 413, "{}", r.text());
    assert_eq!(
        r.error(),
        (
            "too_large".into(),
            "the request body is larger than 65536 bytes".into()
        )
    );
}

#[test]
fn connections_past_the_cap_are_answered_503_and_closed_until_one_ends() {
    let run = Run::start(XML, |c| c.max_connections = 3);
    let addr = run.addr();
    let mut held: Vec<TcpStream> = (0..2).map(|_| connect(addr)).collect();
    // The WebSocket client holds its place too.
    let mut ws = Ws::connect(addr);
    ws.until("state", 10, |_| true);
    // Refused as it is accepted, before it sends a byte (so the answer is not lost to a
    // reset for unread bytes).
    let mut extra = connect(addr);
    let r = read_reply(&mut extra).unwrap();
    assert_eq!(r.status, 503, "{}", r.text());
    let (kind, message) = r.error();
    assert_eq!(kind, "unavailable");
    assert_eq!(message, "the API already has 3 connections open, its limit");
    assert!(closed_by_server(&mut extra));
    // One ends: its place is free again once the server has seen it go.
    drop(held.pop());
    let mut served = false;
    for _ in 0..200 {
        let mut s = connect(addr);
        let asked = write!(
            s,
            "GET /api/health HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
        );
        if asked.is_ok() && read_reply(&mut s).is_ok_and(|r| r.status == 200) {
            served = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(25));
    }
    assert!(served, "a place never came free");
}

impl Ws {
    /// Sends one masked client frame (mask 0, so the payload goes as it is).
    fn send_frame(&mut self, fin: bool, opcode: u8, payload: &[u8], declared: Option<u64>) {
        let len = declared.unwrap_or(payload.len() as u64);
        let mut f = vec![if fin { 0x80 } else { 0 } | opcode];
        match len {
            0..=125 => f.push(0x80 | len as u8),
            126..=65535 => {
                f.push(0x80 | 126);
                f.extend_from_slice(&(len as u16).to_be_bytes());
            }
            _ => {
                f.push(0x80 | 127);
                f.extend_from_slice(&len.to_be_bytes());
            }
        }
        f.extend_from_slice(&[0; 4]);
        f.extend_from_slice(payload);
        let _ = self.reader.get_mut().write_all(&f);
    }

    /// Whether the server ends the connection (a close frame, EOF or a reset) within 1000
    /// frames (about 30 s of states), reading whatever comes before.
    fn ended_by_server(&mut self) -> bool {
        for _ in 0..1000 {
            let mut h = [0u8; 2];
            if self.reader.read_exact(&mut h).is_err() {
                return true;
            }
            let len = match h[1] & 0x7f {
                126 => {
                    let mut b = [0u8; 2];
                    if self.reader.read_exact(&mut b).is_err() {
                        return true;
                    }
                    u16::from_be_bytes(b) as usize
                }
                127 => {
                    let mut b = [0u8; 8];
                    if self.reader.read_exact(&mut b).is_err() {
                        return true;
                    }
                    u64::from_be_bytes(b) as usize
                }
                n => n as usize,
            };
            let mut payload = vec![0u8; len];
            if self.reader.read_exact(&mut payload).is_err() || h[0] & 0x0f == 8 {
                return true;
            }
        }
        false
    }
}

#[test]
fn a_websocket_message_bigger_than_the_protocol_needs_ends_the_connection() {
    let run = Run::start(XML, |_| {});
    let addr = run.addr();
    // A ping and a small message are fine (and ignored).
    let mut ws = Ws::connect(addr);
    ws.send_frame(true, 9, b"are you there", None);
    ws.send_frame(true, 1, &[b'a'; 1000], None);
    ws.until("state", 100, |_| true);
    // One frame that claims a megabyte: refused at its header, not buffered.
    ws.send_frame(true, 1, b"", Some(1 << 20));
    assert!(ws.ended_by_server(), "a 1 MiB frame was waited for");
    // Small frames that add up to a message past the limit.
    let mut ws = Ws::connect(addr);
    ws.until("state", 10, |_| true);
    let part = [b'a'; 3000];
    ws.send_frame(false, 1, &part, None);
    ws.send_frame(false, 0, &part, None);
    assert!(ws.ended_by_server(), "a 6 kB message was buffered");
    assert_eq!(easyrobots_web::WS_MESSAGE_LIMIT, 4096);
    // The server goes on, and counts the clients gone.
    let mut gone = false;
    for _ in 0..200 {
        if run.get("/api/health").json()["clients"] == 0 {
            gone = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(25));
    }
    assert!(gone, "the closed clients are still counted");
}

/// [`XML`] with two sensors that receive from the network (no socket is opened: the test's
/// plant has no receivers).
fn with_network_sensors() -> String {
    XML.replace(
        r#"  <sensor id="cam" />"#,
        r#"  <sensor id="cam" />
  <sensor xsi:type="SslVisionClient" id="ssl" address="127.0.0.1" port="1" />
  <sensor xsi:type="DoraemonClient" id="dor" address="127.0.0.1" port="2" />
  <sensor xsi:type="GlobalPositionSensor" id="bare" />"#,
    )
}

#[test]
fn poses_are_pushed_only_to_sensors_without_a_source_and_only_within_bounds() {
    let run = Run::start(&with_network_sensors(), |_| {});
    let body = json!({"entity": "ball", "pose": [1.0, 2.0, 0.0]}).to_string();
    for sensor in ["ssl", "dor"] {
        let r = run.post(&format!("/api/sensors/{sensor}/pose"), Some(&body));
        assert_eq!(r.status, 409, "{sensor}: {}", r.text());
        let (kind, message) = r.error();
        assert_eq!(kind, "conflict");
        assert!(message.contains("has a source of its own"), "{message}");
    }
    assert_eq!(super::entity(&run.state(), "ball")["pose"], Value::Null);
    for sensor in ["cam", "bare"] {
        let r = run.post(&format!("/api/sensors/{sensor}/pose"), Some(&body));
        assert_eq!(r.status, 200, "{sensor}: {}", r.text());
    }
    // Absurd coordinates: refused, and said in a few characters.
    for (pose, shown) in [
        ("[1e308, 0, 0]", "[1e308, 0, 0]"),
        ("[0, -1.5e7, 0]", "[0, -1.5e7, 0]"),
        ("[0, 0, 1e300]", "[0, 0, 1e300]"),
    ] {
        let r = run.post(
            "/api/sensors/cam/pose",
            Some(&format!(r#"{{"entity": "ball", "pose": {pose}}}"#)),
        );
        assert_eq!(r.status, 422, "{pose}: {}", r.text());
        let (kind, message) = r.error();
        assert_eq!(kind, "invalid");
        assert_eq!(
            message,
            format!(
                "the pose {shown} is out of range: x, y and θ must each be within ±1e6 (metres, radians)"
            )
        );
    }
    assert_eq!(
        super::entity(&run.state(), "ball")["pose"],
        json!([1.0, 2.0, 0.0])
    );
}

#[test]
fn a_teleport_far_off_the_field_is_refused_in_a_few_characters() {
    let sim = Sim::of(SIM);
    let r = sim.post("/api/sim/entities/ball/pose", r#"{"pose": [1e308, 0, 0]}"#);
    assert_eq!(r.status, 422, "{}", r.text());
    let (kind, message) = r.error();
    assert_eq!(kind, "invalid");
    assert!(
        message.starts_with("the pose [1e308, 0, 0] is out of range"),
        "{message}"
    );
    // Inside the bound but outside the walls: the walls' message, numbers short too.
    let r = sim.post(
        "/api/sim/entities/ball/pose",
        r#"{"pose": [12345.6, 0, 0]}"#,
    );
    assert_eq!(r.status, 422, "{}", r.text());
    let message = r.error().1;
    assert!(
        message.starts_with("(12345.6, 0) is outside the walls"),
        "{message}"
    );
    sim.finish();
}

#[test]
fn a_load_never_names_lists_or_quotes_what_lies_outside_the_directory() {
    let root = TempDir::new("load-outside");
    let apps = root.0.join("apps");
    let outside = root.0.join("private");
    std::fs::create_dir_all(&apps).unwrap();
    std::fs::create_dir_all(&outside).unwrap();
    std::fs::write(outside.join("secret-plans.xml"), XML).unwrap();
    std::os::unix::fs::symlink(&outside, apps.join("out")).unwrap();
    std::fs::write(apps.join("notes.xml"), "password=hunter2\nmore\n").unwrap();
    std::fs::write(
        apps.join("config.xml"),
        "<?xml version=\"1.0\"?>\n<config><password>hunter2</password></config>\n",
    )
    .unwrap();
    std::fs::write(
        apps.join("typo.xml"),
        XML.replace("<controlledRobot>striker", "<controlledRobot>strikr"),
    )
    .unwrap();
    let run = Run::start(XML, |c| c.apps = Some(apps.clone()));
    let load = |path: &str| run.post("/api/load", Some(&json!({"path": path}).to_string()));

    // Through the link: a typo of the file out there, a missing one, a missing directory
    // and the file itself are all the same 403, which names nothing out there.
    for path in [
        "out/secret-plan.xml",
        "out/missing.xml",
        "out/nodir/missing.xml",
        "out/secret-plans.xml",
        "out/../private/missing.xml",
    ] {
        let r = load(path);
        assert_forbidden(&r, path, "outside the applications directory");
        // The path given is said back; nothing else of what is out there.
        let said = r.text().replace(path, "PATH");
        assert!(
            !said.contains("secret-plans") && !said.contains("private"),
            "{path}: {said}"
        );
        assert_eq!(r.json()["error"]["help"], Value::Null, "{path}");
    }
    // A missing directory inside is a plain 404.
    let r = load("nodir/missing.xml");
    assert_eq!(r.status, 404, "{}", r.text());
    assert_eq!(r.json()["error"]["help"], Value::Null);

    // A file that is not an application: where the problem is, nothing of what it holds.
    for (path, line) in [("notes.xml", 1), ("config.xml", 2)] {
        let r = load(path);
        assert_eq!(r.status, 422, "{path}: {}", r.text());
        assert!(!r.text().contains("hunter2"), "{path}: {}", r.text());
        let (kind, message) = r.error();
        assert_eq!(kind, "invalid");
        assert!(
            message.starts_with(&format!("\"{path}\" is not an application file"))
                && message.contains(&format!("line {line}, column ")),
            "{message}"
        );
    }
    // An application file's own mistakes are still shown, as `easyrobots check` shows them.
    let r = load("typo.xml");
    assert_eq!(r.status, 422, "{}", r.text());
    let shown = r.json()["error"]["diagnostics"]
        .as_str()
        .unwrap()
        .to_owned();
    assert!(
        shown.contains("<controlledRobot>strikr</controlledRobot>"),
        "{shown}"
    );
}

/// A connection with a small receive buffer, that the test never reads from.
fn deaf(addr: SocketAddr) -> TcpStream {
    let socket = socket2::Socket::new(socket2::Domain::IPV4, socket2::Type::STREAM, None).unwrap();
    socket.set_recv_buffer_size(2048).unwrap();
    socket.connect(&addr.into()).unwrap();
    socket.into()
}

/// Whether a fresh connection is served within `patience`.
fn served_again(addr: SocketAddr, patience: Duration) -> bool {
    let deadline = std::time::Instant::now() + patience;
    while std::time::Instant::now() < deadline {
        let mut s = connect(addr);
        let asked = write!(
            s,
            "GET /api/health HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n"
        );
        if asked.is_ok() && read_reply(&mut s).is_ok_and(|r| r.status == 200) {
            return true;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    false
}

/// Found in review: once a request's head was read no timeout applied, so a client that asks
/// for answers and never reads them held its place for ever, and 64 such clients locked the
/// dashboard out, token or not. Now a client that reads nothing for the write timeout is closed.
#[test]
fn a_client_that_reads_no_answer_is_closed_after_the_write_timeout_and_frees_its_place() {
    let run = Run::start(XML, |c| {
        c.max_connections = 1;
        c.write_timeout = Duration::from_secs(1);
    });
    let addr = run.addr();
    let mut greedy = deaf(addr);
    // Thirty pipelined copies of the page's script: far more than the two buffers hold.
    let ask = format!("GET /assets/app.js HTTP/1.1\r\nHost: {addr}\r\n\r\n").repeat(30);
    greedy.write_all(ask.as_bytes()).unwrap();
    assert!(
        served_again(addr, PATIENCE),
        "the deaf client kept the only place"
    );
    drop(greedy);
}

/// The same for a WebSocket client that stops reading the state stream.
#[test]
fn a_websocket_client_that_reads_nothing_is_dropped_after_the_write_timeout() {
    let run = Run::start(XML, |c| {
        c.max_connections = 1;
        c.write_timeout = Duration::from_secs(1);
    });
    let addr = run.addr();
    let mut greedy = deaf(addr);
    write!(
        greedy,
        "GET /api/events HTTP/1.1\r\nHost: {addr}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
         Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n"
    )
    .unwrap();
    // The stream fills the buffers at its own pace (a state is about a kilobyte, 30 a second,
    // against some 130 kB of buffers): seconds, so the patience is a minute.
    assert!(
        served_again(addr, Duration::from_secs(60)),
        "the deaf WebSocket client kept the only place"
    );
    drop(greedy);
}

/// Found in review: a foreign page could frame the dashboard and click for the user, with our
/// own Origin. Every answer forbids framing.
#[test]
fn no_answer_may_be_framed_by_another_page() {
    let run = Run::start(XML, |_| {});
    for path in ["/", "/assets/app.js", "/api/health", "/nowhere"] {
        let r = run.get(path);
        let header = |name: &str| {
            r.headers
                .iter()
                .find(|(n, _)| n.eq_ignore_ascii_case(name))
                .map(|(_, v)| v.clone())
        };
        assert_eq!(header("x-frame-options").as_deref(), Some("DENY"), "{path}");
        assert_eq!(
            header("content-security-policy").as_deref(),
            Some("frame-ancestors 'none'"),
            "{path}"
        );
    }
}

/// A refused request closes its connection (asking again on it would keep its place), two Host
/// headers are refused, and a request line naming another host is refused like its Host.
#[test]
fn refusals_close_the_connection_and_no_second_or_absolute_host_gets_in() {
    let run = Run::start(XML, |_| {});
    let addr = run.addr();
    let mut s = connect(addr);
    write!(
        s,
        "GET /api/state HTTP/1.1\r\nHost: evil.example:{}\r\n\r\n",
        addr.port()
    )
    .unwrap();
    let r = read_reply(&mut s).unwrap();
    assert_eq!(r.status, 403, "{}", r.text());
    assert!(closed_by_server(&mut s), "a refused connection stayed open");
    let r = with_headers(
        addr,
        "GET",
        "/api/state",
        &format!("Host: {addr}\r\nHost: evil.example\r\n"),
    );
    assert_eq!(r.status, 400, "{}", r.text());
    let r = with_headers(
        addr,
        "GET",
        "http://evil.example/api/state",
        &format!("Host: {addr}\r\n"),
    );
    assert_eq!(r.status, 403, "{}", r.text());
    let r = with_headers(
        addr,
        "GET",
        &format!("http://{addr}/api/health"),
        &format!("Host: {addr}\r\n"),
    );
    assert_eq!(r.status, 200, "{}", r.text());
    // An <img> of a foreign page sends no Origin, but says it is cross-site.
    let r = with_headers(
        addr,
        "GET",
        "/api/health",
        &format!("Host: {addr}\r\nSec-Fetch-Site: cross-site\r\n"),
    );
    assert_eq!(r.status, 403, "{}", r.text());
    let r = with_headers(
        addr,
        "GET",
        "/api/health",
        &format!("Host: {addr}\r\nSec-Fetch-Site: same-origin\r\n"),
    );
    assert_eq!(r.status, 200, "{}", r.text());
}

/// Found in review: the end of the API waited for connections still answering up to 6 s and
/// then 1 s for the WebSocket goodbyes, so a run with a half-sent request open took 7 s to end
/// on Ctrl-C. It ends in well under a second now; 3 s is the bound checked, so only the old
/// wait fails it.
#[test]
fn the_api_ends_at_once_even_with_a_half_sent_request_open() {
    let mut run = Run::start(XML, |_| {});
    let addr = run.addr();
    let mut half = connect(addr);
    write!(half, "GET /api/health HTTP/1.1\r\nHost: {addr}\r\nX-A").unwrap();
    let mut body = connect(addr);
    write!(
        body,
        "POST /api/stop HTTP/1.1\r\nHost: {addr}\r\nContent-Length: 5\r\n\r\n"
    )
    .unwrap();
    let ws = Ws::connect(addr);
    std::thread::sleep(Duration::from_millis(200));
    let started = std::time::Instant::now();
    drop(run.server.take());
    let took = started.elapsed();
    assert!(
        took < Duration::from_secs(3),
        "the API took {took:?} to end"
    );
    drop((half, body, ws));
}
