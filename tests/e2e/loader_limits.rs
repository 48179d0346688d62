//! Issue 17: what `easyrobots check` does with files no application is — a FIFO, a device, a
//! file over the size cap — and with a file of thousands of errors. Each run is bounded: a
//! `check` that would block is killed after a generous wait, so a regression fails instead of
//! hanging the suite.

use std::io::Read;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::util::{describe, easyrobots, root, temp_path, TempFile};

/// Only a `check` that hangs waits this long.
const PATIENCE: Duration = Duration::from_secs(20);

/// `easyrobots check PATH`, killed if it has not ended within [`PATIENCE`] (then `None`).
fn check_bounded(path: &std::path::Path) -> Option<Output> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_easyrobots"))
        .arg("check")
        .arg(path)
        .current_dir(root())
        .env("NO_COLOR", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run the easyrobots binary");
    // Read both pipes as the child writes them: a full pipe would block it as surely as a FIFO.
    let drain = |mut pipe: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            let _ = pipe.read_to_end(&mut bytes);
            bytes
        })
    };
    let stdout = drain(Box::new(child.stdout.take().unwrap()));
    let stderr = drain(Box::new(child.stderr.take().unwrap()));
    let deadline = Instant::now() + PATIENCE;
    while child.try_wait().expect("wait for check").is_none() {
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = Output {
        status: child.wait().expect("its status"),
        stdout: stdout.join().unwrap(),
        stderr: stderr.join().unwrap(),
    };
    Some(out)
}

/// A FIFO named like an application file: opening it for reading would wait for a writer that
/// never comes. `check` refuses it at once, naming it, as a usage error (status 2).
#[test]
fn issue_17_check_refuses_a_fifo_at_once() {
    let fifo = TempFile::new("pipe.xml");
    let made = Command::new("mkfifo").arg(fifo.path()).status().unwrap();
    assert!(made.success(), "mkfifo failed");
    let out = check_bounded(fifo.path()).expect("check on a FIFO did not end: it blocked");
    assert_eq!(out.status.code(), Some(2), "{}", describe(&out));
    let want = format!(
        "error: {} is a FIFO (named pipe), not an application file: give the path of a regular file\n",
        fifo.path().display()
    );
    assert_eq!(String::from_utf8_lossy(&out.stderr), want);
}

/// `/dev/zero` under an `.xml` name used to be read (2 GB and more) before failing.
#[test]
fn issue_17_check_refuses_a_device_without_reading_it() {
    let link = temp_path("zero.xml");
    std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
    let out = check_bounded(&link);
    let _ = std::fs::remove_file(&link);
    let out = out.expect("check on /dev/zero did not end");
    assert_eq!(out.status.code(), Some(2), "{}", describe(&out));
    let want = format!(
        "error: {} is a character device, not an application file: give the path of a regular file\n",
        link.display()
    );
    assert_eq!(String::from_utf8_lossy(&out.stderr), want);
}

/// The cap is 16 MiB, 16,777,216 bytes: one byte more is refused before it is read (a sparse
/// file, so the test writes nothing); exactly the cap is read and parsed (zeros are not XML).
#[test]
fn issue_17_check_refuses_a_file_over_16_mib() {
    let big = TempFile::new("big.xml");
    let f = std::fs::File::create(big.path()).unwrap();
    f.set_len(16 * 1024 * 1024 + 1).unwrap();
    let out = check_bounded(big.path()).expect("check on a big file did not end");
    assert_eq!(out.status.code(), Some(2), "{}", describe(&out));
    let want = format!(
        "error: {} is larger than 16 MiB, the most an application file may be: is it the right file?\n",
        big.path().display()
    );
    assert_eq!(String::from_utf8_lossy(&out.stderr), want);

    f.set_len(16 * 1024 * 1024).unwrap();
    let out = check_bounded(big.path()).expect("check on a 16 MiB file did not end");
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("malformed XML"), "{}", describe(&out));
    assert!(!stderr.contains("larger than"), "{}", describe(&out));
}

/// An application with `n` entities, each with one unknown attribute `colour` on its own line:
/// `n` errors, the k-th on line k + 2.
fn with_errors(n: usize) -> String {
    let mut x = String::from(
        "<application xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">\n  <sensor xsi:type=\"GlobalPositionSensor\" id=\"vision\" period=\"16ms\" />\n",
    );
    for i in 0..n {
        x.push_str(&format!(
            "  <entity xsi:type=\"Entity\" id=\"e{i}\" positionId=\"vision\" colour=\"red\" />\n"
        ));
    }
    x.push_str("</application>\n");
    x
}

/// 250 errors: the first 100 in file order are shown (lines 3 to 102), then a line saying 150
/// more were left out, then the total. `--json` carries the same 100 and the count.
#[test]
fn issue_17_check_shows_the_first_100_errors_and_counts_the_rest() {
    let file = TempFile::with("many.xml", &with_errors(250));
    let out = check_bounded(file.path()).expect("check did not end");
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    let shown = stderr
        .matches("error: unknown attribute `colour` on <entity>")
        .count();
    assert_eq!(shown, 100, "{stderr}");
    let name = file.path().display().to_string();
    let column = "  <entity xsi:type=\"Entity\" id=\"e0\" positionId=\"vision\" ".len() + 1;
    assert!(stderr.contains(&format!("[{name}:3:{column}]")), "{stderr}");
    let column_99 = column + 1; // "e99" is one digit longer than "e0"
    assert!(
        stderr.contains(&format!("[{name}:102:{column_99}]")),
        "{stderr}"
    );
    assert!(!stderr.contains(&format!("[{name}:103:")), "{stderr}");
    assert!(
        stderr.ends_with(
            "… and 150 more errors not shown: only the first 100 of each kind are, in file \
             order; fix those and check again\n250 errors\n"
        ),
        "{stderr}"
    );

    let out = easyrobots(
        ["check".as_ref(), file.path().as_os_str(), "--json".as_ref()] as [&std::ffi::OsStr; 3],
    );
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        v["error"]["message"],
        format!("{name}: 250 errors loading the application")
    );
    assert_eq!(
        v["error"]["diagnostics"].as_array().unwrap().len(),
        100,
        "{v}"
    );
    assert_eq!(v["error"]["diagnostics"][99]["line"], 102, "{v}");
    assert_eq!(v["error"]["more_errors"], 150, "{v}");
    assert_eq!(v["more_warnings"], 0, "{v}");
}
