//! Per-tick cost of a `ScriptStrategy` (figures in docs/PERFORMANCE.md and docs/user-code.md):
//! examples/script/chase.lua (attract to the ball, repel from two cones) for 1 and 12 robots,
//! against the built-in `PotentialFieldsStrategy` with the same three fields.
//!
//! A tick includes everything the runtime pays: building the script's `positions` and
//! `speeds` tables, the call under the instruction hook, and reading back the twists.
//!
//! `patterns`: what the sandbox's metered string matching (`script/pattern.rs`) costs against
//! Lua's own C matcher, on the same work (a `gmatch`, a `gsub` and a `find` over 220 bytes).

use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use easyrobots_core::behaviour::{
    BehaviourLogic, Commands, Observation, PotentialFields, Snapshot, Tick,
};
use easyrobots_core::model::{Dot, EntityHandle, Field, Window};
use easyrobots_core::{Pose, Twist};
use easyrobots_user::script::{Limits, Script};

/// Handles: the ball 0, cones 1 and 2, robots from 3.
fn world(robots: usize) -> Snapshot {
    let mut w = Snapshot::new(Duration::ZERO, robots + 3);
    let mut put = |i: usize, x: f64, y: f64| {
        let o = Observation {
            pose: Pose::new(x, y, 0.0),
            twist: Twist::ZERO,
            measured_at: Duration::ZERO,
        };
        w.set(EntityHandle::from_index(i), Some(o));
    };
    put(0, 2.5, 0.0);
    put(1, -1.2, -0.25);
    put(2, 0.6, 0.1);
    for r in 0..robots {
        // A column of robots, some within a cone's range.
        put(3 + r, -1.5 + 0.25 * r as f64, -0.5 + 0.05 * r as f64);
    }
    w
}

fn script(robots: usize) -> Script {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/script/chase.lua");
    let source = std::fs::read(&path).expect("the example script");
    let h = EntityHandle::from_index;
    let controlled = (0..robots).map(|r| (h(3 + r), format!("r{r}"))).collect();
    let referenced = ["ball", "cone1", "cone2"]
        .iter()
        .enumerate()
        .map(|(i, id)| (h(i), id.to_string()))
        .collect();
    Script::new(&path, &source, controlled, referenced, Limits::default()).expect("it loads")
}

/// The same three fields, built in: attract to the ball, repel within 0.5 m of each cone.
fn fields() -> PotentialFields {
    let h = EntityHandle::from_index;
    let circle = |i, min_width, max_width, pow_start, pow_end| Field::Circle {
        center: Dot::Entity(h(i)),
        window: Window {
            min_width,
            max_width,
            pow_start,
            pow_end,
        },
    };
    PotentialFields::new(vec![
        circle(0, 0.65, 20.0, -1.2, -1.2),
        circle(1, 0.0, 0.5, 2.0, 0.0),
        circle(2, 0.0, 0.5, 2.0, 0.0),
    ])
}

fn bench(c: &mut Criterion) {
    for robots in [1, 12] {
        let w = world(robots);
        let controlled: Vec<EntityHandle> = (0..robots)
            .map(|r| EntityHandle::from_index(3 + r))
            .collect();
        let tick = Tick {
            world: &w,
            period: Duration::from_millis(16),
            controlled: &controlled,
        };
        let mut out = Commands::new();
        let mut logics: [(&str, Box<dyn BehaviourLogic>); 2] = [
            ("lua", Box::new(script(robots))),
            ("built-in fields", Box::new(fields())),
        ];
        for (name, logic) in &mut logics {
            c.bench_function(&format!("tick {name}, {robots} robots"), |b| {
                b.iter(|| {
                    out.clear();
                    logic.tick(black_box(&tick), &mut out).unwrap();
                    black_box(&out);
                })
            });
        }
    }
    c.bench_function("build the example script", |b| {
        b.iter(|| black_box(script(1)))
    });
}

/// 20 `key=value; ` pairs: each pair's key and value by `gmatch`, the spaces by `gsub`, the end by
/// `find`; returns a number that depends on all three.
const PATTERN_WORK: &str = "local s = ('key=value; '):rep(20) local n = 0 \
    for k, v in s:gmatch('(%w+)=(%w+)') do n = n + #k + #v end \
    local t = s:gsub('%s', '_') \
    return n + #t + (s:find('value;%s*$') or 0)";

fn patterns(c: &mut Criterion) {
    let lua = mlua::Lua::new();
    let raw: mlua::Function = lua
        .load(format!("return function() {PATTERN_WORK} end"))
        .eval()
        .expect("it loads");
    // 20 × (3 + 5) matched, 220 bytes after gsub, the last `value` at byte 214.
    assert_eq!(raw.call::<i64>(()).expect("it runs"), 160 + 220 + 214);
    c.bench_function("patterns, Lua's own C matcher", |b| {
        b.iter(|| black_box(raw.call::<i64>(()).unwrap()))
    });
    // The same work inside a script's `speeds`, metered; a tick's own cost is in `tick lua`.
    let path = Path::new("patterns.lua");
    let source = format!("function speeds()\n  local n = (function() {PATTERN_WORK} end)()\n  print(n)\n  return {{}}\nend\n");
    let h = EntityHandle::from_index;
    let mut script = Script::new(
        path,
        source.as_bytes(),
        vec![(h(3), "r0".into())],
        vec![],
        Limits::default(),
    )
    .expect("it loads");
    let w = world(1);
    let controlled = [h(3)];
    let tick = Tick {
        world: &w,
        period: Duration::from_millis(16),
        controlled: &controlled,
    };
    let mut out = Commands::new();
    script.tick(&tick, &mut out).unwrap();
    assert_eq!(script.status().as_deref(), Some("594"));
    c.bench_function("patterns, metered in a script tick", |b| {
        b.iter(|| {
            out.clear();
            script.tick(black_box(&tick), &mut out).unwrap();
        })
    });
}

criterion_group!(benches, bench, patterns);
criterion_main!(benches);
