//! The run trace: one JSON object per simulation step (JSON Lines), format in docs/trace.md.
//!
//! Maps keep the application's declaration order, and numbers are printed by `serde_json`'s
//! shortest round-trip formatting, so the same run gives the same bytes.

use std::io::{self, Write};

use serde::ser::{SerializeMap, Serializer};
use serde::Serialize;

use easyrobots_core::model::Application;
use easyrobots_runtime::Runtime;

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

/// Writes one trace line for the runtime's state at its current time; `truth` gives the true
/// pose of every entity in simulation (`None` on hardware).
pub fn write_frame(
    out: &mut impl Write,
    app: &Application,
    runtime: &Runtime,
    truth: Option<&dyn Fn(easyrobots_core::model::EntityHandle) -> [f64; 3]>,
) -> io::Result<()> {
    let now = runtime.now();
    let entities = || app.entities.iter();
    let frame = Frame {
        t: now.as_secs_f64(),
        truth: truth.map(|f| Ordered(entities().map(|(h, e)| (e.id.as_str(), f(h))).collect())),
        believed: Ordered(
            entities()
                .filter_map(|(h, e)| Some((e.id.as_str(), runtime.observation(h)?.pose.to_array())))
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
                .filter_map(|(h, e, _)| Some((e.id.as_str(), runtime.robot(h)?.twist.to_array())))
                .collect(),
        ),
        wheels: Ordered(
            app.robots()
                .filter_map(|(h, e, _)| {
                    let c = runtime.robot(h)?.command.as_ref()?;
                    Some((e.id.as_str(), c.limited.to_vec()))
                })
                .collect(),
        ),
        active: runtime
            .active()
            .map(|b| app.behaviours[b].id.as_str())
            .collect(),
    };
    serde_json::to_writer(&mut *out, &frame)?;
    out.write_all(b"\n")
}
