//! The API's JSON: the state snapshot, events and errors. Plain functions over the driver's
//! values, so their shapes are tested without a socket (docs/api.md shows them).

use std::time::Duration;

use easyrobots_core::model::{Application, Handle, Named, Set};
use easyrobots_core::{Pose, Twist};
use easyrobots_runtime::driver::Status;
use easyrobots_runtime::events::{BehaviourState, Event, EventKind};
use serde_json::{json, Value};

fn secs(d: Duration) -> f64 {
    d.as_secs_f64()
}

fn pose(p: Pose) -> Value {
    json!([p.x, p.y, p.theta])
}

fn twist(t: Twist) -> Value {
    json!([t.vx, t.vy, t.omega])
}

/// A behaviour's state word and its error, apart: `("failed", Some(why))`.
fn state_word(s: &BehaviourState) -> (&'static str, Option<&str>) {
    match s {
        BehaviourState::Inactive => ("inactive", None),
        BehaviourState::Active => ("active", None),
        BehaviourState::Finished => ("finished", None),
        BehaviourState::Failed(why) => ("failed", Some(why)),
    }
}

/// `GET /api/state`: everything a dashboard shows. Times are seconds of driver time.
pub fn state(s: &Status) -> Value {
    let entities: Vec<Value> = s
        .entities
        .iter()
        .map(|e| {
            let o = e.observation.as_ref();
            json!({
                "id": e.id,
                "robot": e.robot,
                "pose": o.map(|o| pose(o.pose)),
                "twist": o.map(|o| twist(o.twist)),
                "measured_at": o.map(|o| secs(o.measured_at)),
                "age": e.age.map(secs),
                "kind": e.kind,
                "radius": e.radius,
            })
        })
        .collect();
    let robots: Vec<Value> = s
        .robots
        .iter()
        .map(|r| {
            let c = r.command.as_ref();
            json!({
                "id": r.id,
                "owner": r.owner,
                "twist": twist(r.twist),
                "body": c.map(|c| twist(c.body)),
                "wheels": c.map(|c| c.wheels.to_vec()),
                "limited": c.map(|c| c.limited.to_vec()),
                "scale": c.map(|c| c.scale),
                // Saturated: the limits scaled this command down.
                "saturated": c.is_some_and(|c| c.scale < 1.0),
                "commanded_at": r.commanded_at.map(secs),
                "stale": r.stale,
            })
        })
        .collect();
    let sensors: Vec<Value> = s
        .sensors
        .iter()
        .map(|x| {
            json!({
                "id": x.id,
                "healthy": x.healthy,
                "age": x.age.map(secs),
                "delivered": x.stats.delivered,
                "out_of_order": x.stats.out_of_order,
                "future_stamped": x.stats.future_stamped,
                "non_finite": x.stats.non_finite,
                "datagrams": x.source.map(|c| c.datagrams),
                "dropped": x.source.map(|c| c.dropped()),
                "detections": x.detections.iter().map(|d| json!({
                    "entity": d.entity,
                    "pose": pose(d.pose),
                    "at": secs(d.at),
                })).collect::<Vec<_>>(),
            })
        })
        .collect();
    let behaviours: Vec<Value> = s
        .behaviours
        .iter()
        .zip(&s.behaviour_info)
        .map(|(b, info)| {
            let (word, error) = state_word(&b.state);
            json!({
                "id": b.id,
                "state": word,
                "error": error,
                "ticks": b.ticks,
                "failures": b.failures,
                "status": b.status,
                "kind": info.kind,
                "field": info.field,
                "controlled": info.controlled,
            })
        })
        .collect();
    let controllers: Vec<Value> = s
        .controllers
        .iter()
        .map(|c| {
            let h = c.health.as_ref();
            json!({
                "id": c.id,
                "reported": h.is_some(),
                "connected": h.is_some_and(|h| h.connected),
                "last_error": h.and_then(|h| h.last_error.clone()),
                "sent": h.map_or(0, |h| h.sent),
                "dropped": h.map_or(0, |h| h.dropped),
                "connects": h.map_or(0, |h| h.connects),
                "last_sent": h.and_then(|h| h.last_sent).map(secs),
            })
        })
        .collect();
    json!({
        "t": secs(s.now),
        "mode": if s.sim.is_some() { "sim" } else { "run" },
        "field": s.field.map(|(length, width)| json!({"length": length, "width": width})),
        "sim": s.sim.map(|x| json!({
            "paused": x.clock.paused,
            "speed": x.clock.speed,
            "steps": x.steps,
        })),
        "entities": entities,
        "robots": robots,
        "sensors": sensors,
        "behaviours": behaviours,
        "controllers": controllers,
    })
}

/// The WebSocket's state message: `{"type": "state", "state": …}`.
pub fn state_message(state: &Value) -> String {
    json!({"type": "state", "state": state}).to_string()
}

/// The WebSocket's lag notice: `missed` messages were not sent to this client.
pub fn lagged_message(missed: u64) -> String {
    json!({"type": "lagged", "missed": missed}).to_string()
}

/// Whether an event goes out on the WebSocket as it comes. Poses and commands do not: they
/// arrive at the vision and tick rates, and the 30 Hz state carries them. The binary passes
/// this to `Runtime::subscribe_filtered`, so the control loop does not even queue them.
pub fn streamed(kind: &EventKind) -> bool {
    !matches!(kind, EventKind::Pose { .. } | EventKind::Command { .. })
}

/// An event as `{"type": "event", "t", "event": KIND, …}`, ids resolved in `app`; `None` for
/// the events that are not streamed ([`streamed`]) and for handles `app` does not have.
pub fn event(app: &Application, e: &Event) -> Option<Value> {
    // Events follow their Application event, so handles fit `app`; checked all the same,
    // because `Set::get` panics on a handle of another set.
    let entity = |h: Handle<_>| id_of(&app.entities, h);
    let sensor = |h: Handle<_>| id_of(&app.sensors, h);
    let body = match &e.kind {
        EventKind::Application(running) => json!({
            "event": "application",
            "name": running.app.name,
            "file": running.app.origin.as_ref().map(|p| p.display().to_string()),
        }),
        EventKind::Behaviour { behaviour, state } => {
            let (word, error) = state_word(state);
            json!({
                "event": "behaviour",
                "behaviour": id_of(&app.behaviours, *behaviour)?,
                "state": word,
                "error": error,
            })
        }
        EventKind::Stale { robot, stale } => {
            json!({"event": "stale", "robot": entity(*robot)?, "stale": stale})
        }
        EventKind::SensorHealth { sensor: s, healthy } => {
            json!({"event": "sensor_health", "sensor": sensor(*s)?, "healthy": healthy})
        }
        EventKind::FutureStamp {
            sensor: s,
            entity: x,
            ahead,
        } => json!({
            "event": "future_stamp",
            "sensor": sensor(*s)?,
            "entity": entity(*x)?,
            "ahead": secs(*ahead),
        }),
        EventKind::SensorReport {
            sensor: s,
            healthy,
            rate_hz,
            age,
            delivered,
            dropped,
            malformed,
        } => json!({
            "event": "sensor_report",
            "sensor": sensor(*s)?,
            "healthy": healthy,
            "rate_hz": rate_hz,
            "age": age.map(secs),
            "delivered": delivered,
            "dropped": dropped,
            "malformed": malformed,
        }),
        EventKind::Controller {
            controller,
            connected,
            last_error,
            sent,
            dropped,
        } => json!({
            "event": "controller",
            "controller": id_of(&app.controllers, *controller)?,
            "connected": connected,
            "last_error": last_error,
            "sent": sent,
            "dropped": dropped,
        }),
        EventKind::Pose { .. } | EventKind::Command { .. } | EventKind::Lagged { .. } => {
            return None
        }
    };
    let mut v = body;
    v["type"] = json!("event");
    v["t"] = json!(secs(e.t));
    Some(v)
}

fn id_of<T: Named>(set: &Set<T>, h: Handle<T>) -> Option<&str> {
    (h.index() < set.len()).then(|| set.get(h).id())
}

/// An error body, the shape of the command line's `--json` errors:
/// `{"error": {"kind", "message", "help"}}`.
pub fn error(kind: &str, message: &str, help: Option<&str>) -> Value {
    json!({"error": {"kind": kind, "message": message, "help": help}})
}

#[cfg(test)]
mod tests {
    use super::*;
    use easyrobots_core::model::{BehaviourHandle, EntityHandle, SensorHandle};

    const XML: &str = r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
      <sensor id="cam" />
      <entity xsi:type="Entity" id="ball" positionId="cam" />
      <entity xsi:type="OmnidirectionalRobot" id="bot" positionId="cam" maxwheelrotation="2.0">
        <wheel gamma="0.0" beta="0.0" alpha="1.5707963" d="0.08" radius="0.03" />
        <wheel gamma="2.0943951" beta="2.0943951" alpha="1.5707963" d="0.08" radius="0.03" />
        <wheel gamma="4.1887902" beta="4.1887902" alpha="1.5707963" d="0.08" radius="0.03" />
      </entity>
      <strategy xsi:type="WaypointsStrategy" id="tour" epsilon="0.05" laps="1" speed="1.0" period="16ms">
        <controlledRobot>bot</controlledRobot>
        <waypoint><position>1</position><position>0</position></waypoint>
      </strategy>
    </application>"#;

    fn app() -> Application {
        easyrobots_config::parse_str(XML, &easyrobots_config::Origin::named("t.xml"))
            .expect("loads")
            .app
    }

    fn at(kind: EventKind) -> Event {
        Event {
            t: Duration::from_millis(1500),
            kind,
        }
    }

    #[test]
    fn a_failed_behaviour_carries_its_error_apart_from_its_state() {
        let app = app();
        let e = at(EventKind::Behaviour {
            behaviour: BehaviourHandle::from_index(0),
            state: BehaviourState::Failed("tick: boom".into()),
        });
        assert_eq!(
            event(&app, &e).unwrap(),
            json!({"type": "event", "t": 1.5, "event": "behaviour", "behaviour": "tour",
                   "state": "failed", "error": "tick: boom"})
        );
    }

    #[test]
    fn ids_are_resolved_and_a_handle_the_application_lacks_gives_nothing() {
        let app = app();
        let ok = at(EventKind::Stale {
            robot: EntityHandle::from_index(1),
            stale: true,
        });
        assert_eq!(event(&app, &ok).unwrap()["robot"], "bot");
        let health = at(EventKind::SensorHealth {
            sensor: SensorHandle::from_index(0),
            healthy: false,
        });
        assert_eq!(event(&app, &health).unwrap()["sensor"], "cam");
        let beyond = at(EventKind::Stale {
            robot: EntityHandle::from_index(7),
            stale: true,
        });
        assert_eq!(event(&app, &beyond), None);
    }

    #[test]
    fn poses_and_commands_are_not_streamed() {
        let pose = EventKind::Pose {
            entity: EntityHandle::from_index(0),
            pose: Pose::default(),
            measured_at: Duration::ZERO,
        };
        assert!(!streamed(&pose));
        assert_eq!(event(&app(), &at(pose)), None);
        assert!(streamed(&EventKind::Stale {
            robot: EntityHandle::from_index(1),
            stale: false
        }));
    }
}
