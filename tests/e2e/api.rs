//! `sim --ui`: the control API served by the binary steers the run it prints the summary of.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Command, Stdio};
use std::time::Duration;

use crate::util::{describe, easyrobots, root};

/// One request on its own connection; the status and the body.
fn http(addr: &str, method: &str, path: &str) -> (u16, String) {
    http_with(addr, method, path, "")
}

/// One request with a body on its own connection; the status and the body.
pub(crate) fn http_with(addr: &str, method: &str, path: &str, body: &str) -> (u16, String) {
    let mut s = TcpStream::connect(addr).expect("connects");
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    write!(
        s,
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
    .unwrap();
    let mut raw = String::new();
    s.read_to_string(&mut raw).unwrap();
    let status = raw.split(' ').nth(1).unwrap().parse().unwrap();
    let body = raw
        .split_once("\r\n\r\n")
        .map(|(_, b)| b.to_owned())
        .unwrap_or_default();
    (status, body)
}

#[test]
fn sim_ui_serves_the_api_a_stop_and_a_load_through_it_show_in_the_summary() {
    let (mut child, addr, _stderr) = sim_ui(&[]);
    let (status, body) = http(&addr, "GET", "/api/state");
    assert_eq!(status, 200, "{body}");
    let state: serde_json::Value = serde_json::from_str(&body).unwrap();
    assert_eq!(state["behaviours"][0]["id"], "chaseBall");
    assert_eq!(state["behaviours"][0]["state"], "active");
    let (status, body) = http(&addr, "POST", "/api/stop");
    assert_eq!((status, body.as_str()), (200, r#"{"stopped":true}"#));
    // Another example from the same directory replaces it; the summary is of that one.
    let (status, body) = http_with(&addr, "POST", "/api/load", r#"{"path": "square-tour.xml"}"#);
    assert_eq!(status, 200, "{body}");
    let (status, body) = http(&addr, "POST", "/api/strategies/square/activate");
    assert_eq!(status, 200, "{body}");
    let stdout = signal_and_summary(&mut child, nix::sys::signal::Signal::SIGTERM);
    assert!(!stdout.contains("chaseBall"), "{stdout}");
    let row = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("square"))
        .unwrap_or_else(|| panic!("no behaviour row in\n{stdout}"));
    assert!(row.contains("active") && !row.contains("inactive"), "{row}");
    assert!(stdout.contains("rover"), "{stdout}");
}

/// One GET with exactly this `Host`: the status.
fn status_for_host(addr: &str, host: &str) -> u16 {
    let mut s = TcpStream::connect(addr).expect("connects");
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    write!(
        s,
        "GET /api/health HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut raw = String::new();
    s.read_to_string(&mut raw).unwrap();
    raw.split(' ').nth(1).unwrap().parse().unwrap()
}

#[test]
fn allow_host_adds_a_name_the_api_answers_to_and_others_stay_refused() {
    let (mut child, addr, _stderr) = sim_ui(&["--allow-host", "robots.lab"]);
    let port = addr.rsplit(':').next().unwrap();
    assert_eq!(status_for_host(&addr, &format!("robots.lab:{port}")), 200);
    assert_eq!(status_for_host(&addr, &format!("localhost:{port}")), 200);
    assert_eq!(status_for_host(&addr, &format!("evil.example:{port}")), 403);
    signal_and_summary(&mut child, nix::sys::signal::Signal::SIGTERM);
    // A name that could never match a Host is a usage error, not a silent no-op.
    for bad in ["robots.lab:8080", "robots.lab.", "http://robots.lab"] {
        let out = easyrobots(["sim", "examples/chase.xml", "--ui", "--allow-host", bad]);
        assert_eq!(out.status.code(), Some(2), "{bad}: {}", describe(&out));
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("is not a host name"),
            "{}",
            describe(&out)
        );
    }
}

#[test]
fn api_options_without_ui_are_usage_errors() {
    for args in [
        ["--listen", "127.0.0.1:9"],
        ["--token", "t"],
        ["--apps", "examples"],
        ["--allow-host", "robots.lab"],
    ] {
        let out = easyrobots(["sim", "examples/chase.xml", args[0], args[1]]);
        assert_eq!(out.status.code(), Some(2), "{}", describe(&out));
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("--ui"),
            "{}",
            describe(&out)
        );
    }
}

#[test]
fn listen_takes_localhost_and_says_what_an_address_is_and_apps_must_be_a_directory() {
    // `localhost:PORT` is the loopback address: no token.
    let out = easyrobots([
        "sim",
        "examples/chase.xml",
        "--ui",
        "--listen",
        "localhost:0",
        "--for",
        "100ms",
        "--realtime=false",
    ]);
    assert!(out.status.success(), "{}", describe(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("API on http://127.0.0.1:"), "{stderr}");
    assert!(!stderr.contains("Bearer"), "{stderr}");
    // A port alone, or a name: a usage error that shows the form.
    for bad in ["9000", "robots.lab:9000"] {
        let out = easyrobots(["sim", "examples/chase.xml", "--ui", "--listen", bad]);
        assert_eq!(out.status.code(), Some(2), "{}", describe(&out));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains(&format!("`{bad}` is not an address and port"))
                && stderr.contains("e.g. 127.0.0.1:8080"),
            "{stderr}"
        );
    }
    // An applications directory that is not one: refused before the run, not at a load.
    let out = easyrobots([
        "sim",
        "examples/chase.xml",
        "--ui",
        "--apps",
        "examples/chase.xml",
        "--for",
        "100ms",
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", describe(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("--apps examples/chase.xml: not a directory"),
        "{stderr}"
    );
    assert!(!stderr.contains("API on"), "{stderr}");
}

/// Sends `signal` to the child and returns what it printed on stdout (its summary), after
/// checking that it ended with status 0.
fn signal_and_summary(child: &mut std::process::Child, signal: nix::sys::signal::Signal) -> String {
    let pid = nix::unistd::Pid::from_raw(child.id() as i32);
    nix::sys::signal::kill(pid, signal).unwrap();
    let mut stdout = String::new();
    child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut stdout)
        .unwrap();
    let status = child.wait().unwrap();
    assert!(status.success(), "{status:?}\n{stdout}");
    stdout
}

/// The rest of a child's stderr, kept open so that it can go on writing.
type Stderr = BufReader<std::process::ChildStderr>;

/// `sim examples/chase.xml --ui` with `extra` arguments; the child, the API's address and the
/// child's stderr after that line.
fn sim_ui(extra: &[&str]) -> (std::process::Child, String, Stderr) {
    sim_ui_with(extra, Some("60s"))
}

/// [`sim_ui`] with `--for` given or not.
fn sim_ui_with(extra: &[&str], for_: Option<&str>) -> (std::process::Child, String, Stderr) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_easyrobots"))
        .args([
            "sim",
            "examples/chase.xml",
            "--ui",
            "--listen",
            "127.0.0.1:0",
        ])
        .args(for_.map(|f| ["--for", f]).into_iter().flatten())
        .args(extra)
        .current_dir(root())
        .env("NO_COLOR", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starts");
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    for _ in 0..100 {
        let mut line = String::new();
        if stderr.read_line(&mut line).unwrap() == 0 {
            break;
        }
        if let Some(a) = line.trim().strip_prefix("API on http://") {
            return (child, a.to_owned(), stderr);
        }
    }
    let _ = child.kill();
    let status = child.wait();
    panic!("no address printed ({status:?})");
}

fn json(body: &str) -> serde_json::Value {
    serde_json::from_str(body).unwrap_or_else(|e| panic!("{e}: {body}"))
}

#[test]
fn sim_ui_pauses_steps_and_ends_paused_at_ctrl_c_where_it_stood() {
    let (child, addr, mut stderr) = sim_ui(&[]);
    let state = json(&http(&addr, "GET", "/api/state").1);
    // `--ui` runs at real time.
    assert_eq!(state["sim"]["speed"], 1.0);
    let (status, body) = http_with(&addr, "POST", "/api/sim/clock", r#"{"paused": true}"#);
    assert_eq!(
        (status, json(&body)),
        (200, serde_json::json!({"paused": true, "speed": 1.0}))
    );
    let (status, body) = http_with(&addr, "POST", "/api/sim/step", r#"{"seconds": 0.25}"#);
    assert_eq!(status, 200, "{body}");
    let t = json(&body)["t"].as_f64().unwrap();
    assert_eq!(
        json(&http(&addr, "GET", "/api/state").1)["t"].as_f64(),
        Some(t)
    );
    // Paused with 60 s to go: Ctrl-C ends it at once, at the instant it stood.
    let pid = nix::unistd::Pid::from_raw(child.id() as i32);
    nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGINT).unwrap();
    let out = child.wait_with_output().unwrap();
    let mut said = String::new();
    stderr.read_to_string(&mut said).unwrap();
    assert!(out.status.success(), "{out:?} {said}");
    let shown = easyrobots_core::text::human_duration(Duration::from_secs_f64(t));
    assert!(
        said.contains(&format!("stopped by Ctrl-C at {shown}")),
        "{said}"
    );
}

#[test]
fn sim_ui_with_vision_out_refuses_to_pause_or_change_pace() {
    let receiver = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let to = receiver.local_addr().unwrap().to_string();
    let (mut child, addr, _stderr) = sim_ui(&["--vision-out", &to]);
    for body in [r#"{"paused": true}"#, r#"{"speed": 4}"#] {
        let (status, reply) = http_with(&addr, "POST", "/api/sim/clock", body);
        assert_eq!(status, 409, "{body}: {reply}");
        assert!(
            reply.contains("--vision-out sends this simulation's vision at real time"),
            "{reply}"
        );
    }
    assert_eq!(
        json(&http(&addr, "GET", "/api/state").1)["sim"]["paused"],
        false
    );
    let pid = nix::unistd::Pid::from_raw(child.id() as i32);
    nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGINT).unwrap();
    assert!(child.wait().unwrap().success());
}

/// `sim --ui` without `--for` runs until it is told to stop, not for `sim`'s usual 10 s: here
/// as fast as it goes, past 10 simulated seconds, still answering, until SIGINT.
#[test]
fn sim_ui_without_for_runs_until_ctrl_c() {
    let (mut child, addr, _stderr) = sim_ui_with(&["--realtime=false"], None);
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    loop {
        let (status, body) = http(&addr, "GET", "/api/state");
        assert_eq!(status, 200, "{body}");
        if json(&body)["t"].as_f64().unwrap() > 15.0 {
            break;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "never past 15 s: {body}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let stdout = signal_and_summary(&mut child, nix::sys::signal::Signal::SIGINT);
    let simulated: f64 = stdout
        .split_once("simulated ")
        .and_then(|(_, rest)| rest.split_once(" s"))
        .and_then(|(n, _)| n.parse().ok())
        .unwrap_or_else(|| panic!("no simulated time in\n{stdout}"));
    assert!(simulated > 15.0, "{stdout}");
}

/// Behind a token, start-up also prints the dashboard's address with the token in it, the one
/// way a browser page can be given it.
#[test]
fn behind_a_token_the_dashboard_address_with_its_token_is_printed() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_easyrobots"))
        .args(["sim", "examples/chase.xml", "--ui", "--for", "60s"])
        .args(["--listen", "0.0.0.0:0", "--token", "s3cret"])
        .current_dir(root())
        .env("NO_COLOR", "1")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starts");
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut lines = Vec::new();
    while lines.len() < 50 && !lines.iter().any(|l: &String| l.starts_with("dashboard: ")) {
        let mut line = String::new();
        if stderr.read_line(&mut line).unwrap() == 0 {
            break;
        }
        lines.push(line.trim().to_owned());
    }
    let _ = child.kill();
    let _ = child.wait();
    let api = lines
        .iter()
        .find_map(|l| l.strip_prefix("API on http://"))
        .unwrap_or_else(|| panic!("no API line in {lines:?}"));
    let (host, rest) = api.split_once(' ').unwrap();
    assert_eq!(rest, "(Authorization: Bearer s3cret)");
    assert!(host.starts_with("0.0.0.0:"), "{host}");
    assert!(
        lines.contains(&format!("dashboard: http://{host}/?token=s3cret")),
        "{lines:?}"
    );
}
