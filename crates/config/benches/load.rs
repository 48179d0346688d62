//! How long loading and validating a large application takes: 100 three-wheel omni robots with
//! speed limits, a ball, a vision sensor, ten potential-field behaviours of ten robots each and
//! a waypoint tour (target ≤ 20 ms; figures in docs/PERFORMANCE.md); and a file with an error
//! on each of 5,000, 10,000 and 20,000 lines (issue 17: the time must grow linearly).
//!
//! The text is generated here rather than kept as a fixture, so the size is a parameter and the
//! bench measures `parse_str` alone, without the file read.

use std::fmt::Write;
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use easyrobots_config::{parse_str, Origin};

const WHEEL_ANGLES: [&str; 3] = ["0.0", "2.0943951", "4.1887902"];

/// An application with `robots` omni robots (a multiple of 10).
fn application(robots: usize) -> String {
    let mut x = String::with_capacity(robots * 900);
    x.push_str(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<application name="crowd" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" confidence="0.9" period="16ms" />
  <entity xsi:type="Entity" id="ball" positionId="vision" />
"#,
    );
    for i in 0..robots {
        writeln!(
            x,
            r#"  <entity xsi:type="OmnidirectionalRobot" id="robot{i}" positionId="vision" maxwheelrotation="2.0">"#
        )
        .unwrap();
        for a in WHEEL_ANGLES {
            writeln!(
                x,
                r#"    <wheel gamma="{a}" beta="{a}" alpha="1.5707963" d="0.08" radius="0.03" />"#
            )
            .unwrap();
        }
        x.push_str("    <maxspeed>1.5</maxspeed>\n    <maxspeed>1.5</maxspeed>\n");
        x.push_str("    <maxspeed>3.0</maxspeed>\n  </entity>\n");
    }
    for team in 0..robots / 10 {
        writeln!(
            x,
            r#"  <strategy xsi:type="PotentialFieldsStrategy" id="team{team}" period="16ms">"#
        )
        .unwrap();
        for i in team * 10..team * 10 + 10 {
            writeln!(x, "    <controlledRobot>robot{i}</controlledRobot>").unwrap();
        }
        x.push_str(
            r#"    <field xsi:type="FieldCircle" minWidth="0.1" maxWidth="20" powStart="-1" powEnd="-1">
      <dot><id>ball</id></dot>
    </field>
"#,
        );
        for i in team * 10..team * 10 + 3 {
            writeln!(
                x,
                r#"    <field xsi:type="FieldCircle" minWidth="0.01" maxWidth="0.6" powStart="1.2" powEnd="0">
      <dot><id>robot{i}</id></dot>
    </field>"#
            )
            .unwrap();
        }
        x.push_str(
            r#"    <field xsi:type="FieldSemiPlane" angle="1.5708" minWidth="0" maxWidth="0.3" powStart="1" powEnd="0">
      <dot><position>-4.5</position><position>-3</position></dot>
      <dot><position>4.5</position><position>-3</position></dot>
    </field>
    <field xsi:type="FieldUniform" vX="0.1" vY="0" />
  </strategy>
"#,
        );
    }
    // The tour shares robots with the first team: only one of the two can be active at a time,
    // which the runtime, not the loader, enforces.
    x.push_str(
        r#"  <strategy xsi:type="WaypointsStrategy" id="tour" epsilon="0.1" loop="true" speed="0.7">
"#,
    );
    for i in 0..10 {
        writeln!(x, "    <controlledRobot>robot{i}</controlledRobot>").unwrap();
    }
    x.push_str(
        r#"    <waypoint><position>-3.5</position><position>-1.5</position></waypoint>
    <waypoint><position>-1.5</position><position>-1.5</position></waypoint>
    <waypoint><position>-1.5</position><position>1.5</position></waypoint>
    <waypoint><position>-3.5</position><position>1.5</position></waypoint>
  </strategy>
</application>
"#,
    );
    x
}

fn load_100_robots(c: &mut Criterion) {
    let text = application(100);
    let origin = Origin::named("crowd.xml");
    let loaded = parse_str(&text, &origin).unwrap_or_else(|e| panic!("{}", e.render(false)));
    assert_eq!(loaded.app.robots().count(), 100);
    assert_eq!(loaded.app.behaviours.len(), 11);
    assert!(
        loaded.warnings.is_empty(),
        "{:?}",
        loaded
            .warnings
            .iter()
            .map(|w| &w.message)
            .collect::<Vec<_>>()
    );
    eprintln!(
        "application text: {} bytes, {} lines",
        text.len(),
        text.lines().count()
    );
    let mut g = c.benchmark_group("load");
    g.throughput(Throughput::Bytes(text.len() as u64));
    g.bench_function("parse_str: 100 omni robots, 11 behaviours", |b| {
        b.iter(|| parse_str(black_box(&text), &origin).map(|l| l.app.entities.len()))
    });
    g.finish();
}

/// `n` entities, each with the unknown attribute `colour` on its own line: `n` errors.
fn with_errors(n: usize) -> String {
    let mut x = String::from(
        "<application xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\">\n  <sensor xsi:type=\"GlobalPositionSensor\" id=\"vision\" period=\"16ms\" />\n",
    );
    for i in 0..n {
        writeln!(
            x,
            r#"  <entity xsi:type="Entity" id="e{i}" positionId="vision" colour="red" />"#
        )
        .unwrap();
    }
    x.push_str("</application>\n");
    x
}

fn load_with_errors(c: &mut Criterion) {
    let origin = Origin::named("errors.xml");
    let mut g = c.benchmark_group("errors");
    g.sample_size(10);
    for n in [5_000, 10_000, 20_000] {
        let text = with_errors(n);
        let e = parse_str(&text, &origin).unwrap_err();
        assert_eq!(e.errors().len() + e.more_errors(), n);
        g.throughput(Throughput::Bytes(text.len() as u64));
        g.bench_function(format!("parse_str: {n} unknown attributes"), |b| {
            b.iter(|| parse_str(black_box(&text), &origin).map(|l| l.app.entities.len()))
        });
    }
    g.finish();
}

criterion_group!(benches, load_100_robots, load_with_errors);
criterion_main!(benches);
