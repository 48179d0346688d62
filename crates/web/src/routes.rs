//! The routes: each turns a request into a driver [`Command`] and its answer into JSON.

use std::path::{Path as FsPath, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::Arc;

use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::ws::{close_code, CloseFrame, Message, WebSocket, WebSocketUpgrade};
use axum::extract::{DefaultBodyLimit, Path, Request, State};
use axum::http::{header, HeaderMap, Method, StatusCode, Uri};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::Router;
use easyrobots_core::Pose;
use easyrobots_runtime::driver::{Command, Inbox};
use easyrobots_runtime::RuntimeError;
use serde_json::{json, Map, Value};

mod sim;

use crate::conn::Slot;
use crate::fanout::{Hub, Subscription};
use crate::{ask, guard, json as j};

/// What every handler shares.
pub(crate) struct Shared {
    pub(crate) inbox: Inbox,
    pub(crate) token: Option<String>,
    pub(crate) apps: Option<PathBuf>,
    /// The address the listener is bound to.
    pub(crate) listen: std::net::SocketAddr,
    /// Host names requests may be addressed to besides loopback names and our addresses.
    pub(crate) hosts: Vec<String>,
    pub(crate) body_timeout: std::time::Duration,
    /// How long a client may read nothing before it is dropped ([`crate::Config::write_timeout`]).
    pub(crate) write_timeout: std::time::Duration,
    pub(crate) hub: Arc<Hub>,
    /// Held by every handler and WebSocket writer: the server's thread waits, at the end, until
    /// the writers have said goodbye (all dropped it), at most a second.
    pub(crate) _alive: tokio::sync::mpsc::Sender<()>,
}

type S = State<Arc<Shared>>;

/// Every route, as (method, path); the OpenAPI document is checked against it.
pub const ROUTES: &[(&str, &str)] = &[
    ("get", "/api/health"),
    ("get", "/api/state"),
    ("post", "/api/load"),
    ("post", "/api/strategies/{id}/activate"),
    ("post", "/api/strategies/{id}/deactivate"),
    ("post", "/api/stop"),
    ("post", "/api/sensors/{id}/pose"),
    ("get", "/api/events"),
    ("get", "/api/openapi.json"),
    ("post", "/api/sim/clock"),
    ("post", "/api/sim/step"),
    ("post", "/api/sim/entities/{id}/pose"),
    ("post", "/api/sim/scene"),
    ("get", "/api/strategies/{id}/field"),
];

/// The dashboard's routes: pages, not API, so not in the OpenAPI document nor behind the token.
pub const PAGES: &[(&str, &str)] = &[("get", "/"), ("get", "/assets/{name}")];

/// The hand-written OpenAPI 3 document (docs/api.md is its prose).
pub const OPENAPI: &str = include_str!("openapi.json");

pub(crate) fn router(shared: Arc<Shared>) -> Router {
    Router::new()
        .route("/api/health", get(health))
        .route("/api/state", get(state))
        .route("/api/load", post(load))
        .route("/api/strategies/{id}/activate", post(activate))
        .route("/api/strategies/{id}/deactivate", post(deactivate))
        .route("/api/stop", post(stop))
        .route("/api/sensors/{id}/pose", post(push_pose))
        .route("/api/events", get(events))
        .route("/api/openapi.json", get(openapi))
        .route("/api/sim/clock", post(sim::clock))
        .route("/api/sim/step", post(sim::step))
        .route("/api/sim/entities/{id}/pose", post(sim::teleport))
        .route("/api/sim/scene", post(sim::scene))
        .route("/api/strategies/{id}/field", get(sim::field))
        .route("/", get(dashboard))
        .route("/assets/{name}", get(asset))
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(DefaultBodyLimit::max(crate::BODY_LIMIT))
        // Outermost last: the headers every answer carries, Host and Origin, then the token,
        // then the body.
        .layer(middleware::from_fn_with_state(shared.clone(), guard::body))
        .layer(middleware::from_fn_with_state(shared.clone(), auth))
        .layer(middleware::from_fn_with_state(
            shared.clone(),
            guard::origin,
        ))
        .layer(middleware::from_fn(guard::harden))
        .with_state(shared)
}

/// An error response: `{"error": {"kind", "message", "help"}}` with `status`.
pub(crate) fn error(status: StatusCode, kind: &str, message: &str, help: Option<&str>) -> Response {
    (status, axum::Json(j::error(kind, message, help))).into_response()
}

fn ok(v: Value) -> Response {
    (StatusCode::OK, axum::Json(v)).into_response()
}

fn unavailable() -> Response {
    error(
        StatusCode::SERVICE_UNAVAILABLE,
        "unavailable",
        "the control loop did not answer: the run has ended or is busy",
        None,
    )
}

/// A runtime error with the status that fits it.
fn runtime_error(e: &RuntimeError) -> Response {
    let message = e.to_string();
    match e {
        RuntimeError::Unknown { help, .. } => {
            error(StatusCode::NOT_FOUND, "not_found", &message, Some(help))
        }
        RuntimeError::Conflict { holder, .. } => error(
            StatusCode::CONFLICT,
            "conflict",
            &message,
            Some(&format!("deactivate {holder:?} first")),
        ),
        RuntimeError::OtherApplication { .. } | RuntimeError::NotPushable(_) => {
            error(StatusCode::CONFLICT, "conflict", &message, None)
        }
        RuntimeError::Unsupported(_) => {
            error(StatusCode::NOT_IMPLEMENTED, "unsupported", &message, None)
        }
    }
}

/// Asks the driver from the blocking pool, so the HTTP thread keeps serving meanwhile.
async fn ask_blocking<T: Send + 'static>(
    s: &Shared,
    command: impl FnOnce(std::sync::mpsc::Sender<T>) -> Command + Send + 'static,
) -> Option<T> {
    let inbox = s.inbox.clone();
    tokio::task::spawn_blocking(move || ask(&inbox, command))
        .await
        .ok()
        .flatten()
}

/// Equal without an early exit, so the time taken does not tell how much of a guess was right.
fn same(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    std::hint::black_box(a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y))) == 0
}

/// The bearer token, from `Authorization: Bearer T`, or for the WebSocket (which browsers
/// cannot give headers) from `?token=T`.
fn presented<'a>(headers: &'a HeaderMap, uri: &'a Uri) -> Option<&'a str> {
    if let Some(h) = headers.get(header::AUTHORIZATION) {
        return h.to_str().ok()?.strip_prefix("Bearer ").map(str::trim);
    }
    if uri.path() == "/api/events" {
        return uri
            .query()?
            .split('&')
            .find_map(|kv| kv.strip_prefix("token="));
    }
    None
}

async fn auth(State(s): S, req: Request, next: Next) -> Response {
    // The dashboard's page and assets hold no data: served to anyone, so that the page can
    // ask for the token it then sends on every API request.
    let public = !req.uri().path().starts_with("/api/");
    if let (Some(token), false) = (&s.token, public) {
        let given = presented(req.headers(), req.uri());
        if !given.is_some_and(|g| same(g.as_bytes(), token.as_bytes())) {
            let message = if given.is_some() {
                "the bearer token is wrong"
            } else {
                "this API needs a bearer token"
            };
            let mut r = error(
                StatusCode::UNAUTHORIZED,
                "unauthorized",
                message,
                Some("send `Authorization: Bearer TOKEN` with the token printed at start-up or given with --token"),
            );
            r.headers_mut()
                .insert(header::WWW_AUTHENTICATE, "Bearer".parse().expect("static"));
            return r;
        }
    }
    next.run(req).await
}

async fn not_found(method: Method, uri: Uri) -> Response {
    error(
        StatusCode::NOT_FOUND,
        "not_found",
        &format!("there is no route {method} {}", uri.path()),
        Some("the routes are listed in GET /api/openapi.json"),
    )
}

async fn method_not_allowed(method: Method, uri: Uri) -> Response {
    let path = uri.path();
    let allowed: Vec<String> = ROUTES
        .iter()
        .chain(PAGES)
        .filter(|(_, p)| matches(p, path))
        .map(|(m, _)| m.to_uppercase())
        .collect();
    error(
        StatusCode::METHOD_NOT_ALLOWED,
        "method_not_allowed",
        &format!("{path} does not take {method}"),
        Some(&format!("use {}", allowed.join(" or "))),
    )
}

/// Whether a request path fits a route pattern with `{…}` segments.
fn matches(pattern: &str, path: &str) -> bool {
    let (p, q): (Vec<_>, Vec<_>) = (pattern.split('/').collect(), path.split('/').collect());
    p.len() == q.len()
        && p.iter()
            .zip(&q)
            .all(|(a, b)| a == b || (a.starts_with('{') && !b.is_empty()))
}

async fn health(State(s): S) -> Response {
    match ask_blocking(&s, |reply| Command::Status { reply }).await {
        Some(status) => ok(json!({
            "status": "ok",
            "t": status.now.as_secs_f64(),
            "clients": s.hub.clients(),
            "lagged": s.hub.lagged.load(Ordering::Relaxed),
        })),
        None => unavailable(),
    }
}

async fn state(State(s): S) -> Response {
    match ask_blocking(&s, |reply| Command::Status { reply }).await {
        Some(status) => ok(j::state(&status)),
        None => unavailable(),
    }
}

async fn activate(State(s): S, Path(id): Path<String>) -> Response {
    let want = id.clone();
    let r = ask_blocking(&s, move |reply| Command::Activate {
        id: want,
        reply: Some(reply),
    })
    .await;
    match r {
        Some(Ok(())) => ok(json!({"behaviour": id, "state": "active"})),
        Some(Err(e)) => runtime_error(&e),
        None => unavailable(),
    }
}

async fn deactivate(State(s): S, Path(id): Path<String>) -> Response {
    let want = id.clone();
    let r = ask_blocking(&s, move |reply| Command::Deactivate {
        id: want,
        reply: Some(reply),
    })
    .await;
    match r {
        Some(Ok(())) => ok(json!({"behaviour": id, "state": "inactive"})),
        Some(Err(e)) => runtime_error(&e),
        None => unavailable(),
    }
}

async fn stop(State(s): S) -> Response {
    match ask_blocking(&s, |reply| Command::StopAll { reply: Some(reply) }).await {
        Some(()) => ok(json!({"stopped": true})),
        None => unavailable(),
    }
}

/// A JSON object body, or the response that says what is wrong with it.
fn object(
    body: Result<Bytes, BytesRejection>,
    fields: &[&str],
) -> Result<Map<String, Value>, Response> {
    let body = body.map_err(|e| {
        let status = e.status();
        if status == StatusCode::PAYLOAD_TOO_LARGE {
            guard::too_large()
        } else {
            error(
                status,
                "bad_request",
                &format!("cannot read the request body: {e}"),
                None,
            )
        }
    })?;
    let expected = fields
        .iter()
        .map(|f| format!("`{f}`"))
        .collect::<Vec<_>>()
        .join(" and ");
    let v: Value = serde_json::from_slice(&body).map_err(|e| {
        error(
            StatusCode::BAD_REQUEST,
            "bad_json",
            &format!("the request body is not valid JSON: {e}"),
            Some(&format!("send an object with {expected}")),
        )
    })?;
    let Value::Object(map) = v else {
        return Err(error(
            StatusCode::BAD_REQUEST,
            "bad_json",
            &format!("the request body must be a JSON object, not {}", kind(&v)),
            Some(&format!("send an object with {expected}")),
        ));
    };
    if let Some(extra) = map.keys().find(|k| !fields.contains(&k.as_str())) {
        return Err(error(
            StatusCode::BAD_REQUEST,
            "bad_json",
            &format!("unknown field `{extra}`"),
            Some(&format!("the fields are {expected}")),
        ));
    }
    Ok(map)
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

fn bad(message: &str) -> Response {
    error(StatusCode::BAD_REQUEST, "bad_json", message, None)
}

fn string_field(map: &Map<String, Value>, name: &str, what: &str) -> Result<String, Response> {
    match map.get(name) {
        Some(Value::String(s)) => Ok(s.clone()),
        Some(v) => Err(bad(&format!(
            "`{name}` must be a string ({what}), not {}",
            kind(v)
        ))),
        None => Err(bad(&format!("missing field `{name}` ({what})"))),
    }
}

/// The body's `pose`: `[x, y, θ]`.
fn pose_field(map: &Map<String, Value>) -> Result<Pose, Response> {
    let shape = "`pose` must be an array of three numbers [x, y, θ] (metres, radians)";
    match map.get("pose") {
        None => Err(bad(&format!("missing field `pose`: {shape}"))),
        Some(Value::Array(a)) if a.len() == 3 => {
            let n: Vec<f64> = a.iter().filter_map(Value::as_f64).collect();
            if n.len() != 3 {
                return Err(bad(shape));
            }
            // JSON has no infinity, but 1e308 is a number: nothing on a field is that far,
            // and squaring it in a filter would be.
            if !n
                .iter()
                .all(|v| v.is_finite() && v.abs() <= crate::POSE_LIMIT)
            {
                let shown: Vec<String> =
                    n.iter().map(|v| easyrobots_core::text::short(*v)).collect();
                return Err(error(
                    StatusCode::UNPROCESSABLE_ENTITY,
                    "invalid",
                    &format!(
                        "the pose [{}] is out of range: x, y and θ must each be within ±{} (metres, radians)",
                        shown.join(", "),
                        easyrobots_core::text::short(crate::POSE_LIMIT)
                    ),
                    None,
                ));
            }
            Ok(Pose {
                x: n[0],
                y: n[1],
                theta: n[2],
            })
        }
        Some(_) => Err(bad(shape)),
    }
}

async fn push_pose(
    State(s): S,
    Path(sensor): Path<String>,
    body: Result<Bytes, BytesRejection>,
) -> Response {
    let map = match object(body, &["entity", "pose"]) {
        Ok(m) => m,
        Err(r) => return r,
    };
    let entity = match string_field(&map, "entity", "the entity's id") {
        Ok(e) => e,
        Err(r) => return r,
    };
    let pose = match pose_field(&map) {
        Ok(p) => p,
        Err(r) => return r,
    };
    let (want_sensor, want_entity) = (sensor.clone(), entity.clone());
    let r = ask_blocking(&s, move |reply| Command::PushPose {
        sensor: want_sensor,
        entity: want_entity,
        pose,
        reply: Some(reply),
    })
    .await;
    match r {
        Some(Ok(())) => {
            ok(json!({"sensor": sensor, "entity": entity, "pose": [pose.x, pose.y, pose.theta]}))
        }
        Some(Err(e)) => runtime_error(&e),
        None => unavailable(),
    }
}

/// Where a file that is not there would be: the nearest directory on its way that exists,
/// with links followed, and whether it is the file's own directory. `None`: none exists.
fn nearest_dir(wanted: &FsPath) -> Option<(PathBuf, bool)> {
    let parent = wanted.parent()?;
    if let Ok(dir) = parent.canonicalize() {
        return Some((dir, true));
    }
    parent
        .ancestors()
        .skip(1)
        .find_map(|a| a.canonicalize().ok())
        .map(|dir| (dir, false))
}

/// For a file that is not there: a did-you-mean among the application files in `dir`, or the
/// ones there are.
fn similar_file(dir: &FsPath, wanted: &FsPath) -> Option<String> {
    let name = wanted.file_name()?.to_str()?;
    let known = easyrobots_config::application_files_in(dir);
    Some(easyrobots_core::text::did_you_mean(
        name,
        known.iter().map(String::as_str),
        "application file",
    ))
}

/// Whether a text opens the way an application file does: `<application` after a byte-order
/// mark, an XML declaration, comments, a doctype and blanks. Only such a file's text is quoted
/// in an answer; any other file in the directory may hold anything (a key, a password).
fn opens_as_application(text: &str) -> bool {
    let mut rest = text.trim_start_matches('\u{FEFF}');
    loop {
        rest = rest.trim_start();
        let skip = [("<?", "?>"), ("<!--", "-->"), ("<!DOCTYPE", ">")]
            .iter()
            .find(|(open, _)| rest.starts_with(open))
            .and_then(|(_, close)| rest.find(close).map(|i| i + close.len()));
        match skip {
            Some(n) => rest = &rest[n..],
            None => break,
        }
    }
    rest.strip_prefix("<application")
        .and_then(|r| r.chars().next())
        .is_some_and(|c| c.is_whitespace() || c == '>' || c == '/')
}

/// A file that did not load: its diagnostics as `easyrobots check` prints them when it is an
/// application file, else only where the first problem is.
fn not_loaded(path: &str, e: &easyrobots_config::LoadError) -> Response {
    let r = match e.source_text() {
        Some(text) if !opens_as_application(text) => {
            let at = e
                .errors()
                .first()
                .map(|d| {
                    format!(
                        " (the first problem is at line {}, column {})",
                        d.line, d.column
                    )
                })
                .unwrap_or_default();
            let message = format!(
                "{path:?} is not an application file: it does not open with <application …>{at}; \
                 its content is not shown"
            );
            let mut r = j::error(
                "invalid",
                &message,
                Some("give an EasyRobots application file (XML whose root is <application>)"),
            );
            r["error"]["diagnostics"] = json!(format!("error: {message}\n"));
            r
        }
        _ => {
            let mut r = j::error("invalid", &e.to_string(), None);
            r["error"]["diagnostics"] = json!(e.render(false));
            r
        }
    };
    (StatusCode::UNPROCESSABLE_ENTITY, axum::Json(r)).into_response()
}

async fn load(State(s): S, body: Result<Bytes, BytesRejection>) -> Response {
    let map = match object(body, &["path"]) {
        Ok(m) => m,
        Err(r) => return r,
    };
    let path = match string_field(&map, "path", "the application file to load") {
        Ok(p) => p,
        Err(r) => return r,
    };
    let forbidden = |why: &str| error(StatusCode::FORBIDDEN, "forbidden", why, None);
    let Some(apps) = &s.apps else {
        return forbidden("loading is off: the API was started without an applications directory");
    };
    let Ok(apps) = apps.canonicalize() else {
        return forbidden("the applications directory cannot be read");
    };
    let wanted = apps.join(&path);
    let outside = format!(
        "{path:?} is outside the applications directory {}; only files under it can be loaded",
        apps.display()
    );
    let resolved = match wanted.canonicalize() {
        // Symbolic links are followed before the check, so none leads out.
        Ok(p) => p,
        Err(e) => {
            // Not there: judged by the directory it would be in, links followed, so that
            // nothing outside is named, listed, or told apart as there or not.
            let (dir, own) = match nearest_dir(&wanted) {
                Some((dir, own)) if dir.starts_with(&apps) => (dir, own),
                _ => return forbidden(&outside),
            };
            let help = own.then(|| similar_file(&dir, &wanted)).flatten();
            return error(
                StatusCode::NOT_FOUND,
                "not_found",
                &format!("cannot read {path:?}: {e}"),
                help.as_deref(),
            );
        }
    };
    if !resolved.starts_with(&apps) {
        return forbidden(&outside);
    }
    // Reading and checking the file is I/O: done here, off the control thread.
    let file = resolved.clone();
    let loaded = tokio::task::spawn_blocking(move || easyrobots_config::load(&file)).await;
    let app = match loaded {
        Ok(Ok(loaded)) => loaded.app,
        Ok(Err(e)) => return not_loaded(&path, &e),
        Err(_) => return unavailable(),
    };
    let name = app.name.clone();
    let r = ask_blocking(&s, move |reply| Command::Load {
        app: Box::new(app),
        reply: Some(reply),
    })
    .await;
    match r {
        Some(Ok(problems)) => ok(json!({
            "loaded": resolved.display().to_string(),
            "name": name,
            "problems": problems,
        })),
        Some(Err(e)) => runtime_error(&e),
        None => unavailable(),
    }
}

/// The dashboard's files, compiled in: (name, content type, text).
pub const ASSETS: &[(&str, &str, &str)] = &[
    (
        "app.js",
        "text/javascript; charset=utf-8",
        include_str!("../assets/app.js"),
    ),
    (
        "style.css",
        "text/css; charset=utf-8",
        include_str!("../assets/style.css"),
    ),
];

const INDEX: &str = include_str!("../assets/index.html");

async fn dashboard() -> Response {
    (
        [
            (header::CONTENT_TYPE, "text/html; charset=utf-8"),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        INDEX,
    )
        .into_response()
}

async fn asset(Path(name): Path<String>) -> Response {
    match ASSETS.iter().find(|(n, _, _)| *n == name) {
        Some((_, mime, text)) => (
            [
                (header::CONTENT_TYPE, *mime),
                (header::CACHE_CONTROL, "no-cache"),
            ],
            *text,
        )
            .into_response(),
        None => {
            let names: Vec<&str> = ASSETS.iter().map(|(n, _, _)| *n).collect();
            let help = easyrobots_core::text::did_you_mean(&name, names.iter().copied(), "asset");
            error(
                StatusCode::NOT_FOUND,
                "not_found",
                &format!("there is no asset {name:?}"),
                Some(&help),
            )
        }
    }
}

async fn openapi() -> Response {
    ([(header::CONTENT_TYPE, "application/json")], OPENAPI).into_response()
}

async fn events(
    State(s): S,
    slot: Option<axum::Extension<Arc<Slot>>>,
    ws: Result<WebSocketUpgrade, axum::extract::ws::rejection::WebSocketUpgradeRejection>,
) -> Response {
    match ws {
        // Clients only ping and close: anything bigger than that needs is refused before it
        // is buffered (tungstenite's default would take 64 MiB per connection).
        Ok(ws) => ws
            .max_message_size(crate::WS_MESSAGE_LIMIT)
            .max_frame_size(crate::WS_MESSAGE_LIMIT)
            .read_buffer_size(crate::WS_MESSAGE_LIMIT)
            .on_upgrade(move |socket| {
                // The connection's place under the cap goes with the WebSocket.
                let slot = slot.map(|axum::Extension(slot)| slot);
                client(socket, s, slot)
            }),
        Err(e) => error(
            e.status(),
            "bad_request",
            &format!("GET /api/events is a WebSocket: {e}"),
            Some("connect with a WebSocket client"),
        ),
    }
}

/// The reason of the closing handshake when the run ends (code 1001, "going away").
pub const RUN_ENDED: &str = "the run ended";

/// One WebSocket client's writer: its queue out, in order; after a lag, a notice and a fresh
/// state in place of the backlog.
async fn client(mut socket: WebSocket, s: Arc<Shared>, _slot: Option<Arc<Slot>>) {
    let Subscription { mut rx, missed } = s.hub.subscribe();
    loop {
        tokio::select! {
            m = rx.recv() => {
                let Some(mut m) = m else {
                    // The hub closed: the run is ending. Said in the closing handshake, so
                    // that a page tells the end of a run from a lost connection.
                    let bye = CloseFrame {
                        code: close_code::AWAY,
                        reason: RUN_ENDED.into(),
                    };
                    let _ = send(&mut socket, Message::Close(Some(bye)), s.write_timeout).await;
                    break;
                };
                let n = missed.swap(0, Ordering::Relaxed);
                if n > 0 {
                    // What is still queued is older than the state that follows: dropped too.
                    let mut dropped = 1;
                    while rx.try_recv().is_ok() {
                        dropped += 1;
                    }
                    let lag = j::lagged_message(n + dropped);
                    if send(&mut socket, Message::Text(lag.into()), s.write_timeout).await.is_err() {
                        break;
                    }
                    m = match ask_blocking(&s, |reply| Command::Status { reply }).await {
                        Some(status) => j::state_message(&j::state(&status)).into(),
                        None => s.hub.latest().unwrap_or(m),
                    };
                }
                if send(&mut socket, Message::Text(m.as_ref().into()), s.write_timeout).await.is_err() {
                    break;
                }
            }
            incoming = socket.recv() => match incoming {
                None | Some(Err(_)) | Some(Ok(Message::Close(_))) => break,
                // Pings are answered by the WebSocket layer; anything else is ignored.
                Some(Ok(_)) => {}
            },
        }
    }
}

/// One WebSocket send, given up (and the client dropped) when the client has read nothing for
/// `limit`: a client that stops reading must not keep its place under the connection cap.
async fn send(socket: &mut WebSocket, m: Message, limit: std::time::Duration) -> Result<(), ()> {
    match tokio::time::timeout(limit, socket.send(m)).await {
        Ok(Ok(())) => Ok(()),
        _ => Err(()),
    }
}
