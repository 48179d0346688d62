//! `easyrobots nxt-bridge`: the communication server, from the command line. The work is in
//! `easyrobots_io::nxt::bridge`; this reads the robots, binds, logs to stderr and stops every
//! brick on Ctrl-C or SIGTERM.

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::sync::Arc;
use std::time::Duration;

use easyrobots_core::text::{self, DefaultUnit};
use easyrobots_io::nxt::{Bridge, BridgeConfig, BridgeRobot};

use crate::Failure;

/// `nxt-bridge`'s arguments.
#[derive(clap::Args)]
pub struct Args {
    /// Where NXTController clients connect: ADDR:PORT (port 0: any free one, printed).
    #[arg(long, value_name = "ADDR:PORT")]
    listen: String,
    /// A brick: `MAC=DEVICE`, then options separated by commas: `ports=ABC` (the output each
    /// wheel drives), `signs=+-+` (one per wheel), `fullSpeed=17.8` (rad/s at full power),
    /// `deadBand=0` (powers below it are sent as 0). Repeatable.
    #[arg(long = "robot", value_name = "MAC=DEVICE[,OPTION=VALUE]...",
          value_parser = parse_robot)]
    robots: Vec<BridgeRobot>,
    /// A file of bricks, one per line as for `--robot` (options may also be separated by
    /// spaces); `#` starts a comment.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Stop a brick whose frames stop for this long: `300ms`, `1s`; a bare number is ms.
    #[arg(long, value_name = "DURATION", default_value = "300ms", value_parser = parse_timeout)]
    timeout: Duration,
    /// Close a client that sends no frame for this long (a controller sends one every period):
    /// `2s`, `500ms`; a bare number is ms.
    #[arg(long, value_name = "DURATION", default_value = "2s", value_parser = parse_timeout)]
    idle: Duration,
}

fn parse_robot(s: &str) -> Result<BridgeRobot, String> {
    s.parse()
        .map_err(|e: easyrobots_io::nxt::motor::SpecError| e.0)
}

fn parse_timeout(s: &str) -> Result<Duration, String> {
    match text::parse_duration(s, DefaultUnit::Millis) {
        Ok(p) if p.duration.is_zero() => Err("the timeout must be more than 0".into()),
        Ok(p) => Ok(p.duration),
        Err(e) => Err(format!("{}\n  help: {}", e.label, e.help)),
    }
}

/// The robots of a `--config` file.
fn read_config(path: &Path) -> Result<Vec<BridgeRobot>, Failure> {
    let content = std::fs::read_to_string(path)
        .map_err(|e| Failure::io(format!("cannot read {}: {e}", path.display())))?;
    let mut robots = Vec::new();
    for (n, line) in content.lines().enumerate() {
        let line = line.split('#').next().unwrap_or_default().trim();
        if line.is_empty() {
            continue;
        }
        let robot = line
            .parse::<BridgeRobot>()
            .map_err(|e| Failure::usage(format!("{}:{}: {}", path.display(), n + 1, e.0), None))?;
        robots.push(robot);
    }
    Ok(robots)
}

fn describe(r: &BridgeRobot) -> String {
    let wheels: Vec<String> = r
        .motor
        .ports
        .iter()
        .zip(&r.motor.signs)
        .enumerate()
        .map(|(i, (&p, &s))| {
            let sign = if s < 0 { "−" } else { "" };
            format!("{}→{sign}{}", i + 1, char::from(b'A' + p))
        })
        .collect();
    format!(
        "robot {} on {}: wheels {}, full power at {} rad/s, dead band {}",
        r.mac,
        r.device.display(),
        wheels.join(" "),
        text::significant(r.motor.full_speed_rad_s, 3),
        r.motor.dead_band
    )
}

/// Runs the bridge until Ctrl-C or SIGTERM; every brick is stopped before it returns.
pub fn run(args: Args) -> Result<(), Failure> {
    let mut robots = args.robots;
    if let Some(path) = &args.config {
        robots.extend(read_config(path)?);
    }
    if robots.is_empty() {
        return Err(Failure::usage(
            "no robots to drive",
            Some("give --robot MAC=DEVICE (repeatable) or --config FILE".into()),
        ));
    }
    for (i, r) in robots.iter().enumerate() {
        if let Some(o) = robots[..i].iter().find(|o| o.mac == r.mac) {
            return Err(Failure::usage(
                format!(
                    "robot {} is given twice ({} and {})",
                    r.mac,
                    o.device.display(),
                    r.device.display()
                ),
                None,
            ));
        }
        if let Some(o) = robots[..i].iter().find(|o| o.device == r.device) {
            return Err(Failure::usage(
                format!(
                    "{} and {} share the device {}",
                    o.mac,
                    r.mac,
                    r.device.display()
                ),
                Some("each brick has its own serial port (/dev/rfcommN)".into()),
            ));
        }
    }
    let listener = TcpListener::bind(&args.listen).map_err(|e| {
        // As `run` says it for a vision socket: what the refusal usually means.
        let why = match e.kind() {
            std::io::ErrorKind::AddrInUse => " (another program listens on it)",
            std::io::ErrorKind::AddrNotAvailable => " (no local interface has this address)",
            std::io::ErrorKind::PermissionDenied => " (ports below 1024 need privileges)",
            // `127.0.0.1` without a port, or a name that does not resolve.
            std::io::ErrorKind::InvalidInput => " (expected ADDR:PORT, e.g. 0.0.0.0:7070)",
            _ => "",
        };
        Failure::io(format!(
            "cannot listen on {}: {}{why}",
            args.listen,
            e.kind().to_string().to_lowercase()
        ))
    })?;
    let (tx, rx) = mpsc::channel();
    ctrlc::set_handler(move || {
        let _ = tx.send(());
    })
    .map_err(|e| Failure::io(format!("cannot catch Ctrl-C: {e}")))?;
    for r in &robots {
        eprintln!("{}", describe(r));
    }
    let config = BridgeConfig {
        robots,
        timeout: args.timeout,
        idle: args.idle,
    };
    let log = Arc::new(|line: String| eprintln!("{line}"));
    let bridge = Bridge::start(listener, config, log)
        .map_err(|e| Failure::io(format!("cannot start the bridge: {e}")))?;
    eprintln!("listening on {}", bridge.local_addr());
    let _ = rx.recv();
    eprintln!("stopping every robot");
    bridge.shutdown();
    Ok(())
}
