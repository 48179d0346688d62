//! JavaStrategy through the binary, with the real JDK: a child JVM that crashes is one
//! behaviour stopped while the others run on; Ctrl-C leaves no JVM behind.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::util::{describe, easyrobots, root, temp_path};

/// A directory with `app.xml` and the Java file `class`.java holding `body` as getSpeeds.
fn project(name: &str, class: &str, body: &str, app: &str) -> std::path::PathBuf {
    let dir = temp_path(name);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join(format!("{class}.java")),
        format!(
            "import java.util.*;\npublic class {class} extends com.easyRobots.engine.strategy.AbstractStrategy {{\n  int calls = 0;\n  @Override\n  public Map<String, double[]> getSpeeds(Map<String, double[]> positions, Map<String, double[]> speeds) {{\n    calls++;\n{body}\n  }}\n}}\n"
        ),
    )
    .unwrap();
    std::fs::write(dir.join("app.xml"), app).unwrap();
    dir
}

fn two_robots(class: &str, sensor: &str) -> String {
    let robot = |id: &str| {
        format!(
            "  <entity xsi:type=\"AbstractRobot\" id=\"{id}\" positionId=\"vision\"><maxspeed>1</maxspeed><maxspeed>1</maxspeed><maxspeed>1</maxspeed></entity>\n"
        )
    };
    format!(
        r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" staleAfter="1s">
{sensor}
{}{}  <strategy xsi:type="JavaStrategy" id="java" filePath="{class}.java">
    <controlledRobot>j</controlledRobot>
  </strategy>
  <strategy xsi:type="PotentialFieldsStrategy" id="fields">
    <controlledRobot>f</controlledRobot>
    <field xsi:type="FieldUniform" vX="0.5" vY="0" />
  </strategy>
  <simulation seed="1">
    <place entity="j" x="-1" y="-1" />
    <place entity="f" x="-1" y="1" />
  </simulation>
</application>
"#,
        robot("j"),
        robot("f")
    )
}

#[test]
fn a_java_behaviour_whose_jvm_dies_is_stopped_and_reported_while_the_other_runs_on() {
    let dir = project(
        "java-crash",
        "Dies",
        "    if (calls == 20) { System.exit(3); }\n    Map<String, double[]> out = new HashMap<>();\n    out.put(\"j\", new double[] {0.5, 0, 0});\n    return out;",
        &two_robots(
            "Dies",
            r#"  <sensor xsi:type="GlobalPositionSensor" id="vision" period="16ms" />"#,
        ),
    );
    let out = easyrobots([
        "sim".as_ref(),
        dir.join("app.xml").as_os_str(),
        "--for".as_ref(),
        "3s".as_ref(),
    ]);
    let _ = std::fs::remove_dir_all(&dir);
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    // Exit 1: a behaviour failed; it says which, and why, in the summary.
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out));
    assert!(stderr.contains("1 behaviour failed: \"java\""), "{stderr}");
    let java = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("java "))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(java.contains("failed") && java.contains('3'), "{java}");
    // The JVM drove its robot for 19 ticks at 0.5 m/s before it died: about 0.3 m; the other
    // drove all 3 s at 0.5 m/s.
    let travelled = |id: &str| -> f64 {
        let line = stdout
            .lines()
            .find(|l| l.trim_start().starts_with(&format!("{id} ")))
            .unwrap();
        line.split("travelled ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    assert!(
        (0.1..0.5).contains(&travelled("j")),
        "j travelled {}",
        travelled("j")
    );
    assert!(
        (travelled("f") - 1.5).abs() < 0.1,
        "f travelled {}",
        travelled("f")
    );
}

/// No JVM outlives `run`: after Ctrl-C, no process runs the behaviour's class.
#[test]
fn ctrl_c_in_run_leaves_no_jvm_behind() {
    let class = format!("Lingers{}", std::process::id());
    let port = std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let dir = project(
        "java-ctrl-c",
        &class,
        "    return new HashMap<>();",
        &two_robots(
            &class,
            &format!(
                r#"  <sensor xsi:type="SslVisionClient" id="vision" address="127.0.0.1" port="{port}"><track entity="j" team="blue" robot="0" /><track entity="f" team="blue" robot="1" /></sensor>"#
            ),
        ),
    );
    let jvms = || -> usize {
        std::fs::read_dir("/proc")
            .unwrap()
            .flatten()
            .filter(|e| {
                std::fs::read(e.path().join("cmdline"))
                    .is_ok_and(|c| String::from_utf8_lossy(&c).contains(&class))
            })
            .count()
    };
    let mut child = Command::new(env!("CARGO_BIN_EXE_easyrobots"))
        .args(["run".as_ref(), dir.join("app.xml").as_os_str()])
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Activation starts the JVM before the loop runs: wait until it is there.
    let deadline = Instant::now() + Duration::from_secs(60);
    while jvms() == 0 {
        assert!(Instant::now() < deadline, "the JVM never started");
        assert!(child.try_wait().unwrap().is_none(), "run ended");
        std::thread::sleep(Duration::from_millis(50));
    }
    let pid = child.id().to_string();
    assert!(Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .unwrap()
        .success());
    let out = child.wait_with_output().unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(out.status.success(), "{}", describe(&out));
    // The JVM is killed with its logic; reaped, it is gone from /proc (at most a moment after).
    let deadline = Instant::now() + Duration::from_secs(10);
    while jvms() > 0 {
        assert!(Instant::now() < deadline, "a JVM outlived run");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A JVM that hangs in getSpeeds misses its deadline (1 s of wall clock a tick in `sim`) three
/// times in a row: that behaviour is stopped and reported, the hung JVM is killed, and the
/// other behaviour runs on to the end.
#[test]
fn a_java_behaviour_that_hangs_is_stopped_after_three_missed_deadlines() {
    let dir = project(
        "java-hang",
        "Hangs",
        "    if (calls >= 5) { while (true) { } }\n    Map<String, double[]> out = new HashMap<>();\n    out.put(\"j\", new double[] {0.5, 0, 0});\n    return out;",
        &two_robots(
            "Hangs",
            r#"  <sensor xsi:type="GlobalPositionSensor" id="vision" period="16ms" />"#,
        ),
    );
    let out = easyrobots([
        "sim".as_ref(),
        dir.join("app.xml").as_os_str(),
        "--for".as_ref(),
        "2s".as_ref(),
    ]);
    let _ = std::fs::remove_dir_all(&dir);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{}", describe(&out));
    let java = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("java "))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(
        java.contains("failed (")
            && java.contains(" failure): missed its 1 s deadline 3 times in a row"),
        "{java}"
    );
    let fields = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("fields "))
        .unwrap();
    assert!(fields.contains("active"), "{fields}");
}
