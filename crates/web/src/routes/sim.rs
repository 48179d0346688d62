//! The simulation's routes: the clock, moving bodies, saving the scene, a behaviour's field.

use std::io::{Seek, Write};
use std::path::{Path as FsPath, PathBuf};

use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{Path, State};
use axum::http::{StatusCode, Uri};
use axum::response::Response;
use easyrobots_runtime::control::{SimError, FIELD_STEP_RANGE};
use easyrobots_runtime::driver::Command;
use serde_json::{json, Map, Value};

use super::{
    ask_blocking, bad, error, kind, object, ok, pose_field, runtime_error, unavailable, S,
};

/// A simulation error with the status that fits it.
fn sim_error(e: &SimError) -> Response {
    let message = e.to_string();
    match e {
        SimError::NotSimulated(_) | SimError::Conflict(_) => {
            error(StatusCode::CONFLICT, "conflict", &message, None)
        }
        SimError::Invalid(_) => error(StatusCode::UNPROCESSABLE_ENTITY, "invalid", &message, None),
        SimError::Runtime(e) => runtime_error(e),
    }
}

/// A body whose fields are all optional: an empty one is `{}`.
fn optional_object(
    body: Result<Bytes, BytesRejection>,
    fields: &[&str],
) -> Result<Map<String, Value>, Response> {
    if let Ok(b) = &body {
        if b.iter().all(u8::is_ascii_whitespace) {
            return Ok(Map::new());
        }
    }
    object(body, fields)
}

pub(super) async fn clock(State(s): S, body: Result<Bytes, BytesRejection>) -> Response {
    let map = match optional_object(body, &["paused", "speed"]) {
        Ok(m) => m,
        Err(r) => return r,
    };
    let paused = match map.get("paused") {
        None => None,
        Some(Value::Bool(b)) => Some(*b),
        Some(v) => return bad(&format!("`paused` must be true or false, not {}", kind(v))),
    };
    let speed = match map.get("speed") {
        None => None,
        Some(Value::Null) => Some(None),
        Some(Value::Number(n)) => Some(n.as_f64()),
        Some(v) => {
            return bad(&format!(
                "`speed` must be a number (times real time) or null (as fast as possible), not {}",
                kind(v)
            ))
        }
    };
    let r = ask_blocking(&s, move |reply| Command::Clock {
        paused,
        speed,
        reply: Some(reply),
    })
    .await;
    match r {
        Some(Ok(c)) => ok(json!({"paused": c.paused, "speed": c.speed})),
        Some(Err(e)) => sim_error(&e),
        None => unavailable(),
    }
}

pub(super) async fn step(State(s): S, body: Result<Bytes, BytesRejection>) -> Response {
    let map = match optional_object(body, &["seconds"]) {
        Ok(m) => m,
        Err(r) => return r,
    };
    let seconds = match map.get("seconds") {
        None | Some(Value::Null) => None,
        Some(Value::Number(n)) => n.as_f64(),
        Some(v) => {
            return bad(&format!(
                "`seconds` must be a number of simulated seconds, not {}",
                kind(v)
            ))
        }
    };
    let r = ask_blocking(&s, move |reply| Command::Step {
        seconds,
        reply: Some(reply),
    })
    .await;
    match r {
        Some(Ok(t)) => ok(json!({"t": t.as_secs_f64()})),
        Some(Err(e)) => sim_error(&e),
        None => unavailable(),
    }
}

pub(super) async fn teleport(
    State(s): S,
    Path(entity): Path<String>,
    body: Result<Bytes, BytesRejection>,
) -> Response {
    let map = match object(body, &["pose"]) {
        Ok(m) => m,
        Err(r) => return r,
    };
    let pose = match pose_field(&map) {
        Ok(p) => p,
        Err(r) => return r,
    };
    let id = entity.clone();
    let r = ask_blocking(&s, move |reply| Command::Teleport {
        entity: id,
        pose,
        reply: Some(reply),
    })
    .await;
    match r {
        Some(Ok(())) => ok(json!({"entity": entity, "pose": [pose.x, pose.y, pose.theta]})),
        Some(Err(e)) => sim_error(&e),
        None => unavailable(),
    }
}

pub(super) async fn field(State(s): S, Path(id): Path<String>, uri: Uri) -> Response {
    let mut step = 0.25;
    for kv in uri
        .query()
        .unwrap_or("")
        .split('&')
        .filter(|kv| !kv.is_empty())
    {
        match kv.split_once('=') {
            Some(("step", v)) => match v.parse::<f64>() {
                Ok(v) => step = v,
                Err(_) => return bad(&format!("`step` must be a number of metres, not {v:?}")),
            },
            _ => {
                return bad(&format!(
                    "unknown query parameter {kv:?}: the only one is `step` ({} to {} m)",
                    FIELD_STEP_RANGE.0, FIELD_STEP_RANGE.1
                ))
            }
        }
    }
    let r = ask_blocking(&s, move |reply| Command::Field { id, step, reply }).await;
    match r {
        Some(Ok(f)) => ok(json!({"robot": f.robot, "step": f.step, "points": f.points})),
        Some(Err(e)) => sim_error(&e),
        None => unavailable(),
    }
}

fn io_error(message: String) -> Response {
    error(StatusCode::INTERNAL_SERVER_ERROR, "io", &message, None)
}

/// Writes the poses into the file: `FILE.bak` first, then the file in place (same inode, same
/// permissions), and only once the edited text is known to load.
fn save(file: &FsPath, poses: &[(String, easyrobots_core::Pose)]) -> Result<PathBuf, Response> {
    let shown = file.display();
    let bytes = std::fs::read(file).map_err(|e| io_error(format!("cannot read {shown}: {e}")))?;
    let (bom, rest) = match bytes.strip_prefix(b"\xEF\xBB\xBF") {
        Some(rest) => (&bytes[..3], rest),
        None => (&bytes[..0], &bytes[..]),
    };
    let text = std::str::from_utf8(rest).map_err(|_| {
        error(
            StatusCode::CONFLICT,
            "conflict",
            &format!("{shown} is not UTF-8; the scene is saved only into UTF-8 files"),
            None,
        )
    })?;
    let edited = easyrobots_config::edit::place_entities(text, poses).map_err(|e| {
        error(
            StatusCode::CONFLICT,
            "conflict",
            &format!("cannot edit {shown}: {e}"),
            None,
        )
    })?;
    // What is written must load: a file the next run refuses would be worse than none.
    if let Err(e) = easyrobots_config::parse_str(&edited, &easyrobots_config::Origin::file(file)) {
        return Err(io_error(format!(
            "the edited {shown} would not load ({e}); nothing was written"
        )));
    }
    // Opened for writing before the copy, so a file that cannot be written leaves no backup.
    let mut out = std::fs::OpenOptions::new()
        .write(true)
        .open(file)
        .map_err(|e| io_error(format!("cannot write {shown}: {e}")))?;
    let mut bak = file.as_os_str().to_owned();
    bak.push(".bak");
    let bak = PathBuf::from(bak);
    std::fs::copy(file, &bak)
        .map_err(|e| io_error(format!("cannot copy {shown} to {}: {e}", bak.display())))?;
    let written = out
        .set_len(0)
        .and_then(|()| out.rewind())
        .and_then(|()| out.write_all(bom))
        .and_then(|()| out.write_all(edited.as_bytes()))
        .and_then(|()| out.sync_all());
    written.map_err(|e| {
        io_error(format!(
            "writing {shown} failed ({e}); the file before is in {}",
            bak.display()
        ))
    })?;
    Ok(file.to_path_buf())
}

pub(super) async fn scene(State(s): S) -> Response {
    let scene = match ask_blocking(&s, |reply| Command::Scene { reply }).await {
        Some(Ok(scene)) => scene,
        Some(Err(e)) => return sim_error(&e),
        None => return unavailable(),
    };
    let Some(file) = scene.file.clone() else {
        return error(
            StatusCode::CONFLICT,
            "conflict",
            "this application did not come from a file: there is nowhere to save the scene",
            None,
        );
    };
    let placed = scene.poses.len();
    // File I/O, off the control thread and off the HTTP thread.
    let saved = tokio::task::spawn_blocking(move || save(&file, &scene.poses)).await;
    match saved {
        Ok(Ok(path)) => ok(json!({"path": path.display().to_string(), "placed": placed})),
        Ok(Err(r)) => r,
        Err(_) => unavailable(),
    }
}
