//! Every `easyrobots` command in the README works as written, from a directory laid out like
//! the repository (its `examples/`), and writes its outputs where the README says.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::util::*;

fn readme() -> String {
    std::fs::read_to_string(root().join("README.md")).expect("README.md")
}

const PREFIX: &str = "cargo run --release -- ";

/// The README's commands: lines of its `sh` blocks (continuations joined) and inline code
/// spans that start with `cargo run --release --`.
fn commands(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_sh = false;
    let mut pending = String::new();
    for line in text.lines() {
        let trimmed = line.trim();
        if trimmed.starts_with("```") {
            in_sh = trimmed == "```sh";
            continue;
        }
        if in_sh {
            // A trailing comment is the reader's, not the shell's business here.
            let trimmed = trimmed.split(" #").next().unwrap_or_default().trim_end();
            if let Some(rest) = pending.strip_suffix('\\') {
                pending = format!("{rest} {trimmed}");
            } else if trimmed.starts_with(PREFIX) {
                pending = trimmed.to_owned();
            } else {
                continue;
            }
            if !pending.ends_with('\\') {
                out.push(std::mem::take(&mut pending));
            }
        } else {
            for span in line.split('`').skip(1).step_by(2) {
                if span.starts_with(PREFIX) {
                    out.push(span.to_owned());
                }
            }
        }
    }
    out
}

/// The XML block after "Save this as `NAME`", and NAME.
fn first_application(text: &str) -> (String, String) {
    let (_, after) = text.split_once("Save this as `").expect("a file to save");
    let (name, rest) = after.split_once('`').expect("its name");
    let (_, block) = rest.split_once("```xml\n").expect("its XML");
    let (xml, _) = block.split_once("```").expect("the end of the XML");
    (name.to_owned(), xml.to_owned())
}

/// A scratch copy of what the README's commands read: `examples/` and the first application.
struct Checkout(PathBuf);

/// Copies a directory's files and subdirectories (the examples: applications, their Java and
/// script files, the Rust example crate).
fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("a scratch directory");
    for entry in std::fs::read_dir(from).expect("a directory") {
        let path = entry.expect("an entry").path();
        let target = to.join(path.file_name().unwrap());
        if path.is_dir() {
            copy_dir(&path, &target);
        } else {
            std::fs::copy(&path, &target).expect("copy an example");
        }
    }
}

impl Checkout {
    fn new() -> Checkout {
        let dir = temp_path("readme");
        std::fs::create_dir_all(dir.join("examples")).expect("a scratch directory");
        copy_dir(&root().join("examples"), &dir.join("examples"));
        let (name, xml) = first_application(&readme());
        std::fs::write(dir.join(name), xml).expect("write the first application");
        Checkout(dir)
    }

    fn run(&self, args: &[&str]) -> std::process::Output {
        Command::new(env!("CARGO_BIN_EXE_easyrobots"))
            .args(args)
            .current_dir(&self.0)
            .env("NO_COLOR", "1")
            .output()
            .expect("run the easyrobots binary")
    }

    /// Starts a command in the background, its stderr piped.
    fn spawn(&self, args: &[&str]) -> std::process::Child {
        Command::new(env!("CARGO_BIN_EXE_easyrobots"))
            .args(args)
            .current_dir(&self.0)
            .env("NO_COLOR", "1")
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("start the easyrobots binary")
    }

    fn path(&self, p: &str) -> PathBuf {
        self.0.join(p)
    }
}

impl Drop for Checkout {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// `--realtime` runs are shortened to 1 s of wall time; everything else runs as written. A
/// `run` that watches the `sim --vision-out` before it is started first, as in its second
/// terminal, and stopped with Ctrl-C (SIGINT) once the simulation has ended.
#[test]
fn every_readme_command_works_as_written() {
    let text = readme();
    let commands = commands(&text);
    assert!(commands.len() >= 10, "found only {commands:?}");
    let checkout = Checkout::new();
    let mut watched = None;
    for (i, command) in commands.iter().enumerate() {
        if watched == Some(i) {
            continue;
        }
        let mut args: Vec<&str> = command[PREFIX.len()..].split_whitespace().collect();
        let realtime = args.contains(&"--realtime") || args.contains(&"--vision-out");
        if realtime {
            let at = args
                .iter()
                .position(|a| *a == "--for")
                .expect("a realtime run has --for");
            args[at + 1] = "1s";
        }
        // The `run` of the next line, listening before the simulation sends.
        let watcher = match commands.get(i + 1) {
            Some(next)
                if args.contains(&"--vision-out") && next.starts_with(&format!("{PREFIX}run ")) =>
            {
                watched = Some(i + 1);
                let run_args: Vec<&str> = next[PREFIX.len()..].split_whitespace().collect();
                let mut child = checkout.spawn(&run_args);
                let mut err = std::io::BufReader::new(child.stderr.take().unwrap());
                let mut line = String::new();
                while !line.starts_with("listening: ") {
                    line.clear();
                    let n = std::io::BufRead::read_line(&mut err, &mut line).unwrap();
                    assert!(n > 0, "{next}: ended before it listened");
                }
                Some((next, run_args, child))
            }
            _ => None,
        };
        let out = checkout.run(&args);
        assert_eq!(out.status.code(), Some(0), "{command}: {}", describe(&out));
        check_outputs(&checkout, command, &args);
        if let Some((next, run_args, child)) = watcher {
            let pid = child.id().to_string();
            let sent = Command::new("kill").args(["-INT", &pid]).status();
            assert!(sent.is_ok_and(|s| s.success()), "kill -INT {pid}");
            let out = child.wait_with_output().expect("wait for run");
            assert_eq!(out.status.code(), Some(0), "{next}: {}", describe(&out));
            let stdout = String::from_utf8_lossy(&out.stdout);
            assert!(stdout.contains("stopped by Ctrl-C"), "{next}: {stdout}");
            assert!(
                !stdout.contains(" 0 datagrams") && stdout.contains(" datagrams"),
                "{next} heard nothing of the simulation: {stdout}"
            );
            check_outputs(&checkout, next, &run_args);
        }
    }
}

/// What `--plot`, `--trace` and `--csv` name exists, under `out/`.
fn check_outputs(checkout: &Checkout, command: &str, args: &[&str]) {
    for flag in ["--plot", "--trace", "--csv"] {
        if let Some(at) = args.iter().position(|a| *a == flag) {
            let written = checkout.path(args[at + 1]);
            assert!(written.is_file(), "{command}: no {}", written.display());
            assert!(
                Path::new(args[at + 1]).starts_with("out"),
                "{command}: outputs belong in out/"
            );
        }
    }
}

/// Step 2 of "Your first application": 1 m/s forward turns the wheels at
/// [0, sin(120°)/0.03, −sin(120°)/0.03] = [0, 28.8675, −28.8675] rad/s.
#[test]
fn the_first_application_gives_the_wheel_speeds_the_readme_states() {
    let checkout = Checkout::new();
    let out = checkout.run(&["wheels", "first.xml", "robot", "1", "0", "0"]);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let speed = (120f64.to_radians()).sin() / 0.03;
    let mut rows = stdout
        .lines()
        .filter(|l| l.trim_start().starts_with(|c: char| c.is_ascii_digit()))
        .map(|l| l.split_whitespace().nth(1).unwrap().parse::<f64>().unwrap());
    for want in [0.0, speed, -speed] {
        let got = rows
            .next()
            .unwrap_or_else(|| panic!("too few wheels in\n{stdout}"));
        assert!((got - want).abs() < 1e-3, "{got} vs {want}\n{stdout}");
    }
    assert!(readme().contains("`[0, 28.87, −28.87]` rad/s"));
}

/// Step 1: misspell `ball` in the `<dot>` and the error points at its line and column.
#[test]
fn the_first_application_misspelt_points_at_the_typo() {
    let checkout = Checkout::new();
    let original = std::fs::read_to_string(checkout.path("first.xml")).unwrap();
    let broken = original.replace("<dot><id>ball</id></dot>", "<dot><id>bal</id></dot>");
    assert_ne!(
        broken, original,
        "the README's application has no `<dot><id>ball</id></dot>`"
    );
    std::fs::write(checkout.path("first.xml"), &broken).unwrap();
    let (line, text) = broken
        .lines()
        .enumerate()
        .find(|(_, l)| l.contains("<id>bal</id>"))
        .unwrap();
    let column = text.find("bal<").unwrap() + 1;
    let out = checkout.run(&["check", "first.xml"]);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    let at = format!("first.xml:{}:{column}", line + 1);
    assert!(stderr.contains(&at), "no {at} in {stderr}");
    assert!(stderr.contains("ball"), "no did-you-mean in {stderr}");
}

/// Scripts are Lua (Rhai was measured and not chosen): the user guide's examples of what `run`
/// prints name `.lua` files, never a `.rhai` one a reader would then try to write.
#[test]
fn the_user_guide_names_no_rhai_script() {
    let guide = std::fs::read_to_string(root().join("docs/user-code.md")).expect("user-code.md");
    let rhai: Vec<&str> = guide.lines().filter(|l| l.contains(".rhai")).collect();
    assert!(rhai.is_empty(), "{rhai:?}");
}
