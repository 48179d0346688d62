//! The run trace: one JSON object at t = 0 and after every simulation step (JSON Lines), format
//! in docs/trace.md.
//!
//! The writer is an observer of the runtime like any other: it takes the application it
//! describes from the runtime's [`EventKind::Application`] events (the first one when it
//! subscribes, another after every replacement) rather than keeping a copy of its own, so its
//! ids and the runtime's handles can never belong to different applications.
//!
//! Maps keep the application's declaration order, and numbers are printed by `serde_json`'s
//! shortest round-trip formatting, so the same run gives the same bytes.

use std::io::{self, Write};
use std::sync::Arc;

use serde::ser::{SerializeMap, Serializer};
use serde::Serialize;

use easyrobots_core::model::{Application, EntityHandle};
use easyrobots_runtime::{EventKind, Events, Generation, Runtime};

/// A map serialised in the order given.
struct Ordered<'a, V>(Vec<(&'a str, V)>);

impl<V: Serialize> Serialize for Ordered<'_, V> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

#[derive(Serialize)]
struct Frame<'a> {
    t: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    truth: Option<Ordered<'a, [f64; 3]>>,
    believed: Ordered<'a, [f64; 3]>,
    age: Ordered<'a, f64>,
    commanded: Ordered<'a, [f64; 3]>,
    wheels: Ordered<'a, Vec<f64>>,
    active: Vec<&'a str>,
}

/// Writes trace lines for one runtime.
pub struct Writer<W: Write> {
    out: W,
    events: Events,
    app: Arc<Application>,
    generation: Generation,
}

impl<W: Write> Writer<W> {
    /// A writer to `out` for `runtime`'s run, from now on.
    pub fn new(out: W, runtime: &mut Runtime) -> Writer<W> {
        // Only application events: the frame reads everything else from the runtime. A queue
        // of 16 holds more replacements than can happen between two frames.
        let events = runtime.subscribe_filtered(16, |k| matches!(k, EventKind::Application(_)));
        let running = runtime.running();
        let mut w = Writer {
            out,
            events,
            app: running.app,
            generation: running.generation,
        };
        w.follow(runtime);
        w
    }

    /// Takes in the replacements since the last frame.
    fn follow(&mut self, runtime: &Runtime) {
        while let Some(e) = self.events.try_next() {
            if let EventKind::Application(running) = e.kind {
                self.app = running.app;
                self.generation = running.generation;
            }
        }
        if self.generation != runtime.generation() {
            // Only if the queue overflowed and lost the event: catch up from the runtime.
            let running = runtime.running();
            self.app = running.app;
            self.generation = running.generation;
        }
    }

    /// Writes one line for the runtime's state at its current time; `truth` gives the true
    /// pose of every entity in simulation (`None` on hardware).
    pub fn frame(
        &mut self,
        runtime: &Runtime,
        truth: Option<&dyn Fn(EntityHandle) -> [f64; 3]>,
    ) -> io::Result<()> {
        self.follow(runtime);
        let app = &*self.app;
        let now = runtime.now();
        let entities = || app.entities.iter();
        // A robot's command keys appear from its first command on, as `believed` appears from
        // an entity's first measurement.
        let sent = |h| {
            runtime
                .robot(h)
                .and_then(|r| r.command.as_ref().map(|c| (r, c)))
        };
        let frame = Frame {
            t: now.as_secs_f64(),
            truth: truth.map(|f| Ordered(entities().map(|(h, e)| (e.id.as_str(), f(h))).collect())),
            believed: Ordered(
                entities()
                    .filter_map(|(h, e)| {
                        Some((e.id.as_str(), runtime.observation(h)?.pose.to_array()))
                    })
                    .collect(),
            ),
            age: Ordered(
                entities()
                    .filter_map(|(h, e)| {
                        let o = runtime.observation(h)?;
                        Some((
                            e.id.as_str(),
                            now.saturating_sub(o.measured_at).as_secs_f64(),
                        ))
                    })
                    .collect(),
            ),
            commanded: Ordered(
                app.robots()
                    .filter_map(|(h, e, _)| Some((e.id.as_str(), sent(h)?.0.twist.to_array())))
                    .collect(),
            ),
            wheels: Ordered(
                app.robots()
                    .filter_map(|(h, e, _)| Some((e.id.as_str(), sent(h)?.1.limited.to_vec())))
                    .collect(),
            ),
            active: runtime
                .active()
                .map(|b| app.behaviours[b].id.as_str())
                .collect(),
        };
        serde_json::to_writer(&mut self.out, &frame)?;
        self.out.write_all(b"\n")
    }

    /// Flushes the output.
    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use easyrobots_config::{parse_str, Origin};
    use easyrobots_core::Pose;
    use easyrobots_runtime::NoSink;
    use serde_json::Value;
    use std::time::Duration;

    fn app(robots: &[&str]) -> Application {
        let entities: String = robots
            .iter()
            .map(|id| format!(r#"<entity xsi:type="AbstractRobot" id="{id}" positionId="cam"/>"#))
            .collect();
        let xml = format!(
            r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
                 <sensor id="cam" confidence="1" period="10ms"/>{entities}
                 <strategy xsi:type="PotentialFieldsStrategy" id="go">
                   <controlledRobot>{}</controlledRobot>
                   <field xsi:type="FieldUniform" vX="0.5" vY="0"/>
                 </strategy>
               </application>"#,
            robots[0]
        );
        let loaded = parse_str(&xml, &Origin::named("t.xml"))
            .unwrap_or_else(|e| panic!("{}", e.render(false)));
        assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
        loaded.app
    }

    fn line(w: &mut Writer<Vec<u8>>, rt: &Runtime) -> Value {
        w.out.clear();
        w.frame(rt, None).unwrap();
        serde_json::from_slice(&w.out).unwrap()
    }

    fn keys(v: &Value) -> Vec<&str> {
        v.as_object().unwrap().keys().map(String::as_str).collect()
    }

    #[test]
    fn commanded_and_wheels_list_robots_from_their_first_command() {
        let mut rt = Runtime::new(app(&["a", "b"]));
        let mut w = Writer::new(Vec::new(), &mut rt);
        let v = line(&mut w, &rt);
        assert!(keys(&v["commanded"]).is_empty() && keys(&v["wheels"]).is_empty());
        rt.push_pose("cam", "a", Pose::new(0.0, 0.0, 0.0), Duration::ZERO)
            .unwrap();
        rt.activate("go").unwrap();
        rt.advance(Duration::ZERO, &mut NoSink);
        let v = line(&mut w, &rt);
        // Only "a" has been commanded; "b" is left out of both.
        assert_eq!(v["commanded"]["a"], serde_json::json!([0.5, 0.0, 0.0]));
        assert_eq!(keys(&v["commanded"]), ["a"]);
        assert_eq!(keys(&v["wheels"]), ["a"]);
    }

    #[test]
    fn the_writer_follows_the_application_the_runtime_is_running() {
        let mut rt = Runtime::new(app(&["a", "b"]));
        let mut w = Writer::new(Vec::new(), &mut rt);
        rt.push_pose("cam", "b", Pose::new(1.0, 0.0, 0.0), Duration::ZERO)
            .unwrap();
        assert_eq!(keys(&line(&mut w, &rt)["believed"]), ["b"]);
        // Replaced without telling the writer anything but through the runtime's events.
        rt.replace_application(app(&["x", "y", "z"]), &mut NoSink);
        rt.push_pose("cam", "z", Pose::new(2.0, 0.0, 0.0), Duration::ZERO)
            .unwrap();
        let v = line(&mut w, &rt);
        assert_eq!(keys(&v["believed"]), ["z"]);
        assert_eq!(v["believed"]["z"], serde_json::json!([2.0, 0.0, 0.0]));
        // More replacements than its queue holds between two frames: it still catches up.
        for i in 0..40 {
            rt.replace_application(app(&[&format!("r{i}")]), &mut NoSink);
        }
        rt.push_pose("cam", "r39", Pose::new(3.0, 0.0, 0.0), Duration::ZERO)
            .unwrap();
        assert_eq!(keys(&line(&mut w, &rt)["believed"]), ["r39"]);
    }
}
