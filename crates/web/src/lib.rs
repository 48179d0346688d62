//! The control API (SPEC §10): JSON over HTTP and events over a WebSocket, for the dashboard
//! and for scripts.
//!
//! The API owns nothing of the run. Every request becomes a driver [`Command`] on the driver's
//! [`Inbox`] and waits for its answer, the same way the command line asks; the control loop
//! takes it between ticks. Events come from the runtime's bounded event queue ([`Events`]),
//! which a fan-out thread of ours reads and copies to each WebSocket client's own bounded
//! queue with `try_send`: a client that stops reading fills only its queue, is told it lagged
//! and gets a fresh state when it reads again, and the control loop never waits for anyone.
//!
//! HTTP runs on a current-thread tokio runtime on a thread of its own; the blocking inbox
//! round trip runs on tokio's blocking pool so that one slow answer does not stall the other
//! connections.

#![deny(missing_docs)]

mod conn;
mod fanout;
mod guard;
pub mod json;
mod routes;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use easyrobots_runtime::driver::{Command, Inbox};
use easyrobots_runtime::events::Events;

pub use json::streamed;
pub use routes::{ASSETS, OPENAPI, PAGES, ROUTES};

/// The largest request body accepted; bigger ones get 413.
pub const BODY_LIMIT: usize = 64 * 1024;

/// How often a state snapshot goes out on the WebSocket (30 Hz).
pub const STATE_PERIOD: Duration = Duration::from_micros(33_333);

/// The kernel send buffer of each connection.
pub const SEND_BUFFER: usize = 64 * 1024;

/// How long a request waits for the control loop's answer before a 503.
pub const ANSWER_TIMEOUT: Duration = Duration::from_secs(5);

/// The largest coordinate a pose given to the API may have, in metres for x and y and radians
/// for θ: far beyond any field, short of where arithmetic on it overflows.
pub const POSE_LIMIT: f64 = 1e6;

/// The largest WebSocket message (and frame) a client may send: clients send nothing but
/// pings and the closing handshake (125 bytes at most each), and what they send is ignored.
/// A bigger one ends the connection.
pub const WS_MESSAGE_LIMIT: usize = 4 * 1024;

/// How the API is served.
#[derive(Debug, Clone)]
pub struct Config {
    /// Where to listen; port 0 picks a free one ([`Server::addr`] tells which).
    pub listen: SocketAddr,
    /// The bearer token every request must carry. `None` on a loopback address: no token; on
    /// any other address a token is generated ([`Server::token`]).
    pub token: Option<String>,
    /// The directory `POST /api/load` may load from (the first application's, or `--apps`);
    /// `None`: loading is refused.
    pub apps: Option<PathBuf>,
    /// Messages queued per WebSocket client before it counts as lagging.
    pub client_queue: usize,
    /// How long a request's head may take to arrive, and how long a kept-alive connection may
    /// sit idle before its next request; then the connection is closed.
    pub header_timeout: Duration,
    /// How long a request's body may take to arrive once its head has (then 408).
    pub body_timeout: Duration,
    /// How long a client may read nothing while the server has something to write to it (an
    /// answer, the WebSocket's stream); then the connection is closed and its place freed.
    pub write_timeout: Duration,
    /// Connections open at once, WebSocket clients included; one more is answered 503 and
    /// closed.
    pub max_connections: usize,
    /// Host names, besides loopback names and the address the API listens on, that requests
    /// may be addressed to (`Host:`), e.g. the name a reverse proxy forwards; any port.
    pub hosts: Vec<String>,
}

impl Config {
    /// `listen`, no token, no loading, a queue of 64 messages per client (two seconds of
    /// state), 10 s for a request's head (and for idling between requests), 10 s for its body,
    /// 10 s for a client that reads nothing, 64 connections, no other host names.
    pub fn new(listen: SocketAddr) -> Config {
        Config {
            listen,
            token: None,
            apps: None,
            client_queue: 64,
            header_timeout: Duration::from_secs(10),
            body_timeout: Duration::from_secs(10),
            write_timeout: Duration::from_secs(10),
            max_connections: 64,
            hosts: Vec::new(),
        }
    }
}

impl Default for Config {
    fn default() -> Self {
        Config::new(SocketAddr::from(([127, 0, 0, 1], 8080)))
    }
}

/// Why the API could not start.
#[derive(Debug, thiserror::Error)]
pub enum WebError {
    /// The address could not be bound.
    #[error("cannot listen on {addr}: {source}")]
    Bind {
        /// The address.
        addr: SocketAddr,
        /// Why.
        source: std::io::Error,
    },
    /// The HTTP runtime could not start.
    #[error("cannot start the API's runtime: {0}")]
    Runtime(std::io::Error),
    /// `--token` was given empty.
    #[error("the API token is empty; give a non-empty --token or none to have one generated")]
    EmptyToken,
}

/// A running API: stops when dropped or [`shutdown`](Server::shutdown).
#[derive(Debug)]
pub struct Server {
    addr: SocketAddr,
    token: Option<String>,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    http: Option<JoinHandle<()>>,
    fanout: Option<JoinHandle<()>>,
    hub: Arc<fanout::Hub>,
}

impl Server {
    /// The address it listens on.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The bearer token requests need, if any.
    pub fn token(&self) -> Option<&str> {
        self.token.as_deref()
    }

    /// Stops serving and waits for the API's threads.
    pub fn shutdown(mut self) {
        self.stop_threads();
    }

    fn stop_threads(&mut self) {
        // The hub first: each WebSocket writer sees its queue end and closes its connection
        // saying the run ended, while the server still runs.
        self.hub.close();
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        if let Some(h) = self.http.take() {
            let _ = h.join();
        }
        if let Some(h) = self.fanout.take() {
            let _ = h.join();
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.stop_threads();
    }
}

/// A token of 128 random bits, as 32 hex digits.
fn generate_token() -> String {
    use rand::Rng;
    let bits: u128 = rand::rng().random();
    format!("{bits:032x}")
}

/// How long the end of a run waits for the WebSocket clients to be told it ended: with
/// [`conn::DRAIN`], the API is gone within a second of the end.
const GOODBYE: Duration = Duration::from_millis(400);

/// Starts the API: binds now (so a bad address is an error here), then serves on a thread of
/// its own, with a fan-out thread reading `events` (subscribe it with [`streamed`] as the
/// filter). Requests go to `inbox`.
pub fn serve(config: Config, inbox: Inbox, events: Events) -> Result<Server, WebError> {
    let token = match config.token.clone() {
        Some(t) if t.is_empty() => return Err(WebError::EmptyToken),
        Some(t) => Some(t),
        None if config.listen.ip().is_loopback() => None,
        None => Some(generate_token()),
    };
    let bind = |source| WebError::Bind {
        addr: config.listen,
        source,
    };
    let listener = std::net::TcpListener::bind(config.listen).map_err(bind)?;
    listener.set_nonblocking(true).map_err(bind)?;
    let addr = listener.local_addr().map_err(bind)?;
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(WebError::Runtime)?;

    let hub = Arc::new(fanout::Hub::new(config.client_queue));
    let fanout = {
        let hub = hub.clone();
        let inbox = inbox.clone();
        std::thread::Builder::new()
            .name("api-events".into())
            .spawn(move || fanout::run(&hub, &inbox, &events))
            .map_err(WebError::Runtime)?
    };
    let (alive, mut gone) = tokio::sync::mpsc::channel::<()>(1);
    let shared = Arc::new(routes::Shared {
        inbox,
        token: token.clone(),
        apps: config.apps.clone(),
        listen: addr,
        hosts: config.hosts.clone(),
        body_timeout: config.body_timeout,
        write_timeout: config.write_timeout,
        hub: hub.clone(),
        _alive: alive,
    });
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let http = std::thread::Builder::new()
        .name("api-http".into())
        .spawn(move || {
            rt.block_on(async move {
                let Ok(listener) = tokio::net::TcpListener::from_std(listener) else {
                    return;
                };
                let app = routes::router(shared);
                let limits = conn::Limits {
                    header_timeout: config.header_timeout,
                    write_timeout: config.write_timeout,
                    max_connections: config.max_connections,
                };
                conn::run(listener, app, limits, async move {
                    let _ = stopped.await;
                })
                .await;
                // The WebSocket writers are sending their goodbyes: a moment at most, so a
                // client that does not read cannot hold the end of the run.
                let _ = tokio::time::timeout(GOODBYE, gone.recv()).await;
            });
            // A request still waiting on the blocking pool for a control loop that has stopped
            // (up to ANSWER_TIMEOUT) is not waited for.
            rt.shutdown_timeout(Duration::from_millis(100));
        })
        .map_err(WebError::Runtime)?;
    Ok(Server {
        addr,
        token,
        stop: Some(stop),
        http: Some(http),
        fanout: Some(fanout),
        hub,
    })
}

/// Asks the driver and waits at most [`ANSWER_TIMEOUT`]; `None` when the driver is gone or did
/// not answer in time. Blocking: call it off the async threads.
pub(crate) fn ask<T>(
    inbox: &Inbox,
    command: impl FnOnce(std::sync::mpsc::Sender<T>) -> Command,
) -> Option<T> {
    let (tx, rx) = std::sync::mpsc::channel();
    if !inbox.send(easyrobots_runtime::driver::Input::Command(command(tx))) {
        return None;
    }
    rx.recv_timeout(ANSWER_TIMEOUT).ok()
}
