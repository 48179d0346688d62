//! `--ui` on `sim` and `run`: the control API (crates/web) in front of the driver's inbox.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};

use easyrobots_runtime::driver::Inbox;
use easyrobots_runtime::Runtime;
use easyrobots_web::{Config, Server};

use crate::Failure;

/// The options that serve the API.
#[derive(Debug, Clone, clap::Args)]
#[group(id = "api")]
pub struct Args {
    /// Serve the control API (GET /api/state, POST /api/strategies/ID/activate, …; see
    /// docs/api.md) while the run goes on; `sim` then runs in real time.
    #[arg(long)]
    pub ui: bool,
    /// Where the API listens. Any address but loopback needs a token (one is generated and
    /// printed unless `--token` gives it).
    #[arg(
        long,
        value_name = "ADDR",
        default_value = "127.0.0.1:8080",
        value_parser = parse_listen,
        requires = "ui"
    )]
    pub listen: SocketAddr,
    /// The bearer token every API request must carry.
    #[arg(long, value_name = "TOKEN", requires = "ui")]
    pub token: Option<String>,
    /// The directory `POST /api/load` may load from (default: the application file's).
    #[arg(long, value_name = "DIR", requires = "ui")]
    pub apps: Option<PathBuf>,
    /// A host name the API may be reached by (the `Host` of a request), besides loopback
    /// names and its own address; repeatable. Requests for any other name are refused.
    #[arg(long = "allow-host", value_name = "NAME", requires = "ui", value_parser = parse_host)]
    pub hosts: Vec<String>,
}

/// `--allow-host`: a plain host name, as a browser writes it in `Host` without its port: a
/// port or a trailing dot would never match one, so they are refused here rather than ignored.
fn parse_host(s: &str) -> Result<String, String> {
    let ok = |c: char| c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_');
    if s.is_empty() || s.ends_with('.') || s.starts_with('.') || !s.chars().all(ok) {
        return Err(format!(
            "{s:?} is not a host name: give the name alone, as browsers send it (robots.lab), \
             without a port, scheme or trailing dot; any port is allowed"
        ));
    }
    Ok(s.to_ascii_lowercase())
}

/// `--listen`: an IP address and port; `localhost:PORT` is taken as 127.0.0.1 (no name lookup:
/// which address a name means is not ours to guess).
fn parse_listen(s: &str) -> Result<SocketAddr, String> {
    if let Ok(a) = s.parse() {
        return Ok(a);
    }
    if let Some(port) = s
        .strip_prefix("localhost:")
        .and_then(|p| p.parse::<u16>().ok())
    {
        return Ok(SocketAddr::from(([127, 0, 0, 1], port)));
    }
    Err(format!(
        "`{s}` is not an address and port: give IP:PORT, e.g. 127.0.0.1:8080 (0.0.0.0:8080 for \
         every interface, which then needs a token)"
    ))
}

/// Starts the API when `--ui` asks, subscribing to `runtime`'s events before the run starts.
pub fn start(
    args: &Args,
    file: &Path,
    runtime: &mut Runtime,
    inbox: Inbox,
) -> Result<Option<Server>, Failure> {
    if !args.ui {
        return Ok(None);
    }
    // Said now, not at the first load through the API.
    if let Some(dir) = &args.apps {
        if !dir.is_dir() {
            return Err(Failure::usage(
                format!("--apps {}: not a directory", dir.display()),
                Some("give the directory that POST /api/load may load applications from".into()),
            ));
        }
    }
    let apps = args.apps.clone().or_else(|| {
        let dir = file.parent()?;
        Some(if dir.as_os_str().is_empty() {
            PathBuf::from(".")
        } else {
            dir.to_owned()
        })
    });
    let config = Config {
        listen: args.listen,
        token: args.token.clone(),
        apps,
        hosts: args.hosts.clone(),
        ..Config::new(args.listen)
    };
    // Poses and commands are not streamed (the 30 Hz state carries them): not even queued.
    let events = runtime.subscribe_filtered(4096, easyrobots_web::streamed);
    let server = easyrobots_web::serve(config, inbox, events)
        .map_err(|e| Failure::usage(e.to_string(), None))?;
    match server.token() {
        Some(t) => {
            eprintln!(
                "API on http://{} (Authorization: Bearer {t})",
                server.addr()
            );
            // The page cannot be given a header: it takes the token from its address once.
            eprintln!("dashboard: http://{}/?token={t}", server.addr());
        }
        None => eprintln!("API on http://{}", server.addr()),
    }
    Ok(Some(server))
}
