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
use std::sync::mpsc::{sync_channel, SyncSender};
use std::sync::Arc;
use std::thread::JoinHandle;

use serde::ser::{SerializeMap, Serializer};
use serde::Serialize;

use easyrobots_core::model::{Application, BehaviourHandle, EntityHandle};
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

/// One frame's contents, owned: what [`Writer::frame`] reads from the runtime, in the
/// application's order, by index. Turning it into JSON is most of a frame's cost at swarm
/// scale, and it needs nothing but this and the application, so it can be done elsewhere.
struct Owned {
    app: Arc<Application>,
    t: f64,
    /// Every entity's true pose, in entity order.
    truth: Option<Vec<[f64; 3]>>,
    /// (entity, believed pose, age in seconds) of every entity seen so far.
    believed: Vec<(usize, [f64; 3], f64)>,
    /// (robot, commanded twist, its wheel speeds as a range of `wheels`).
    commanded: Vec<(usize, [f64; 3], std::ops::Range<usize>)>,
    wheels: Vec<f64>,
    active: Vec<usize>,
}

impl Owned {
    fn write(&self, out: &mut dyn Write) -> io::Result<()> {
        let app = &*self.app;
        let id = |i: usize| app.entities[EntityHandle::from_index(i)].id.as_str();
        let frame = Frame {
            t: self.t,
            truth: self.truth.as_ref().map(|poses| {
                Ordered(
                    app.entities
                        .iter()
                        .zip(poses)
                        .map(|((_, e), p)| (e.id.as_str(), *p))
                        .collect(),
                )
            }),
            believed: Ordered(self.believed.iter().map(|b| (id(b.0), b.1)).collect()),
            age: Ordered(self.believed.iter().map(|b| (id(b.0), b.2)).collect()),
            commanded: Ordered(self.commanded.iter().map(|c| (id(c.0), c.1)).collect()),
            wheels: Ordered(
                self.commanded
                    .iter()
                    .map(|c| (id(c.0), self.wheels[c.2.clone()].to_vec()))
                    .collect(),
            ),
            active: self
                .active
                .iter()
                .map(|&b| app.behaviours[BehaviourHandle::from_index(b)].id.as_str())
                .collect(),
        };
        serde_json::to_writer(&mut *out, &frame)?;
        out.write_all(b"\n")
    }
}

/// Where the lines go: straight to the output, or to a thread that writes them.
enum Out<W> {
    Here(W),
    /// Frames queue for the writing thread, at most [`QUEUED`] of them; the thread hands the
    /// first write error back when it ends.
    Background {
        frames: Option<SyncSender<Owned>>,
        thread: Option<JoinHandle<io::Result<()>>>,
    },
}

/// Frames a background writer may have queued: enough to smooth the steps, few enough that a
/// 10,000-robot frame (about 1 MB owned) never piles up.
const QUEUED: usize = 4;

/// Writes trace lines for one runtime.
pub struct Writer<W: Write> {
    out: Out<W>,
    events: Events,
    app: Arc<Application>,
    generation: Generation,
}

impl<W: Write> Writer<W> {
    /// A writer to `out` for `runtime`'s run, from now on.
    pub fn new(out: W, runtime: &mut Runtime) -> Writer<W> {
        Writer::with(Out::Here(out), runtime)
    }

    fn with(out: Out<W>, runtime: &mut Runtime) -> Writer<W> {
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
    /// pose of every entity in simulation (`None` on hardware). A background writer's error
    /// comes back from the frame after it failed, or from [`flush`](Writer::flush).
    pub fn frame(
        &mut self,
        runtime: &Runtime,
        truth: Option<&dyn Fn(EntityHandle) -> [f64; 3]>,
    ) -> io::Result<()> {
        self.follow(runtime);
        let owned = self.owned(runtime, truth);
        match &mut self.out {
            Out::Here(w) => owned.write(w),
            Out::Background { frames, thread } => {
                let sent = frames.as_ref().is_some_and(|f| f.send(owned).is_ok());
                if sent {
                    Ok(())
                } else {
                    // The thread has ended: on an error, which it hands back once.
                    frames.take();
                    end(thread)
                }
            }
        }
    }

    fn owned(&self, runtime: &Runtime, truth: Option<&dyn Fn(EntityHandle) -> [f64; 3]>) -> Owned {
        let app = &*self.app;
        let now = runtime.now();
        let mut wheels = Vec::new();
        // A robot's command keys appear from its first command on, as `believed` appears from
        // an entity's first measurement.
        let commanded = app
            .robots()
            .filter_map(|(h, _, _)| {
                let r = runtime.robot(h)?;
                let c = r.command.as_ref()?;
                let from = wheels.len();
                wheels.extend_from_slice(&c.limited);
                Some((h.index(), r.twist.to_array(), from..wheels.len()))
            })
            .collect();
        Owned {
            app: self.app.clone(),
            t: now.as_secs_f64(),
            truth: truth.map(|f| app.entities.handles().map(f).collect()),
            believed: app
                .entities
                .handles()
                .filter_map(|h| {
                    let o = runtime.observation(h)?;
                    let age = now.saturating_sub(o.measured_at).as_secs_f64();
                    Some((h.index(), o.pose.to_array(), age))
                })
                .collect(),
            commanded,
            wheels,
            active: runtime.active().map(|b| b.index()).collect(),
        }
    }

    /// Flushes the output. A background writer writes what is queued, flushes and ends: it
    /// takes no frames after this.
    pub fn flush(&mut self) -> io::Result<()> {
        match &mut self.out {
            Out::Here(w) => w.flush(),
            Out::Background { frames, thread } => {
                frames.take();
                end(thread)
            }
        }
    }
}

impl<W: Write + Send + 'static> Writer<W> {
    /// A writer whose lines are turned into JSON and written by a thread of its own, so that
    /// a swarm's trace costs the run only the copy of each frame (`sim --trace`). The bytes
    /// are the same as [`Writer::new`]'s: one thread writes the frames in the order given.
    pub fn in_background(mut out: W, runtime: &mut Runtime) -> io::Result<Writer<W>> {
        let (frames, queue) = sync_channel::<Owned>(QUEUED);
        let thread = std::thread::Builder::new()
            .name("trace".into())
            .spawn(move || {
                for f in queue {
                    f.write(&mut out)?;
                }
                out.flush()
            })?;
        let out = Out::Background {
            frames: Some(frames),
            thread: Some(thread),
        };
        Ok(Writer::with(out, runtime))
    }
}

/// Joins a background writer's thread once: its error, or `Ok` (also when already joined).
fn end(thread: &mut Option<JoinHandle<io::Result<()>>>) -> io::Result<()> {
    match thread.take().map(JoinHandle::join) {
        None => Ok(()),
        Some(Ok(result)) => result,
        Some(Err(_)) => Err(io::Error::other("the trace writer panicked")),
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
        let Out::Here(out) = &mut w.out else {
            unreachable!("a direct writer")
        };
        out.clear();
        w.frame(rt, None).unwrap();
        let Out::Here(out) = &w.out else {
            unreachable!("a direct writer")
        };
        serde_json::from_slice(out).unwrap()
    }

    /// A buffer that the test keeps a handle to while a thread writes into it.
    #[derive(Clone, Default)]
    struct Shared(Arc<std::sync::Mutex<Vec<u8>>>);

    impl Write for Shared {
        fn write(&mut self, b: &[u8]) -> io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    /// Accepts `room` bytes, then fails every write, as a full disk does.
    struct Full {
        room: usize,
    }

    impl Write for Full {
        fn write(&mut self, b: &[u8]) -> io::Result<usize> {
            if self.room < b.len() {
                return Err(io::Error::from(io::ErrorKind::StorageFull));
            }
            self.room -= b.len();
            Ok(b.len())
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    /// A run of 50 frames: robot "a" driven, "b" seen from frame 10 on, truth made up.
    fn frames<W: Write>(w: &mut Writer<W>, rt: &mut Runtime) -> io::Result<()> {
        rt.push_pose("cam", "a", Pose::new(0.0, 0.0, 0.0), Duration::ZERO)
            .unwrap();
        rt.activate("go").unwrap();
        for k in 0..50u32 {
            let t = Duration::from_millis(10 * k as u64);
            if k >= 10 {
                rt.push_pose("cam", "b", Pose::new(0.1 * k as f64, 1.0, 0.3), t)
                    .unwrap();
            }
            rt.advance(t, &mut NoSink);
            let truth = move |h: EntityHandle| [h.index() as f64, k as f64 / 3.0, -0.5];
            w.frame(rt, Some(&truth))?;
        }
        w.flush()
    }

    #[test]
    fn a_background_writer_writes_the_same_bytes() {
        let mut rt = Runtime::new(app(&["a", "b"]));
        let mut here = Writer::new(Vec::new(), &mut rt);
        frames(&mut here, &mut rt).unwrap();
        let Out::Here(direct) = here.out else {
            unreachable!()
        };
        let mut rt = Runtime::new(app(&["a", "b"]));
        let shared = Shared::default();
        let mut there = Writer::in_background(shared.clone(), &mut rt).unwrap();
        frames(&mut there, &mut rt).unwrap();
        let written = shared.0.lock().unwrap().clone();
        assert_eq!(
            String::from_utf8(written).unwrap(),
            String::from_utf8(direct.clone()).unwrap()
        );
        assert_eq!(direct.iter().filter(|&&c| c == b'\n').count(), 50);
    }

    #[test]
    fn a_background_writer_reports_its_write_error() {
        let mut rt = Runtime::new(app(&["a", "b"]));
        let mut w = Writer::in_background(Full { room: 1000 }, &mut rt).unwrap();
        let e = frames(&mut w, &mut rt).unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::StorageFull);
        // Handed back once; the writer takes nothing more and says nothing more.
        assert!(w.flush().is_ok());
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
