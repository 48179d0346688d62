use super::*;
use crate::ssl::decode;
use easyrobots_config::{parse_str, Origin};
use easyrobots_core::model::Measurement;
use easyrobots_core::Pose;
use proptest::prelude::*;

fn app(xml: &str) -> Application {
    match parse_str(xml, &Origin::named("test.xml")) {
        Ok(l) => l.app,
        Err(e) => panic!("{}", e.render(false)),
    }
}

fn robots_xml(n: usize) -> String {
    let mut xml = String::from(
        r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor id="cam" period="20ms" confidence="0.7" />
  <sensor id="cam2" period="20ms" confidence="0.9" />
  <entity xsi:type="Entity" id="ball" positionId="cam" />
"#,
    );
    for i in 0..n {
        xml += &format!("<entity xsi:type=\"AbstractRobot\" id=\"r{i}\" positionId=\"cam\" />\n");
    }
    xml + "</application>"
}

fn at(s: &Application, sensor: &str, entity: &str, x: f64, y: f64, theta: f64) -> Measurement {
    Measurement {
        sensor: s.sensors.find(sensor).unwrap(),
        entity: s.entities.find(entity).unwrap(),
        pose: Pose::new(x, y, theta),
        measured_at: Duration::from_millis(20),
    }
}

#[test]
fn default_numbering_is_blue_then_yellow_in_declaration_order() {
    let a = app(&robots_xml(34));
    let ball = a.entities.find("ball");
    let o = Objects::new(&a, ball);
    assert!(!o.from_tracks());
    let robot = |i: usize| o.object(a.entities.find(&format!("r{i}")).unwrap());
    assert_eq!(
        robot(0),
        Some(SslObject::Robot {
            team: ModelTeam::Blue,
            number: 0
        })
    );
    assert_eq!(
        robot(15),
        Some(SslObject::Robot {
            team: ModelTeam::Blue,
            number: 15
        })
    );
    assert_eq!(
        robot(16),
        Some(SslObject::Robot {
            team: ModelTeam::Yellow,
            number: 0
        })
    );
    assert_eq!(
        robot(31),
        Some(SslObject::Robot {
            team: ModelTeam::Yellow,
            number: 15
        })
    );
    assert_eq!(robot(32), None);
    assert_eq!(o.object(ball.unwrap()), Some(SslObject::Ball));
    let unsent: Vec<&str> = o
        .unsent()
        .iter()
        .map(|&h| a.entities[h].id.as_str())
        .collect();
    assert_eq!(unsent, ["r32", "r33"]);
    assert!(o.is_source(a.sensors.find("cam").unwrap()));
    assert!(o.is_source(a.sensors.find("cam2").unwrap()));
    // Without a ball body, nothing is the ball; a robot is never the ball.
    assert_eq!(Objects::new(&a, None).object(ball.unwrap()), None);
    let r0 = a.entities.find("r0").unwrap();
    assert_eq!(
        Objects::new(&a, Some(r0)).object(r0),
        robot(0),
        "still blue 0"
    );
}

const TRACKS: &str = r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="SslVisionClient" id="a">
    <track entity="r0" team="yellow" robot="7" />
    <track entity="ball" ball="true" />
  </sensor>
  <sensor xsi:type="SslVisionClient" id="b" port="10020">
    <track entity="r1" team="yellow" robot="7" />
    <track entity="r0" team="blue" robot="2" />
    <track entity="r2" team="blue" robot="3" />
  </sensor>
  <sensor id="cam" period="20ms" />
  <entity xsi:type="Entity" id="ball" positionId="a" />
  <entity xsi:type="AbstractRobot" id="r0" positionId="a" />
  <entity xsi:type="AbstractRobot" id="r1" positionId="b" />
  <entity xsi:type="AbstractRobot" id="r2" positionId="b" />
  <entity xsi:type="AbstractRobot" id="r3" positionId="cam" />
</application>"#;

#[test]
fn client_tracks_decide_and_the_first_claim_wins() {
    let a = app(TRACKS);
    let o = Objects::new(&a, None);
    assert!(o.from_tracks());
    let e = |id: &str| a.entities.find(id).unwrap();
    assert_eq!(
        o.object(e("r0")),
        Some(SslObject::Robot {
            team: ModelTeam::Yellow,
            number: 7
        })
    );
    assert_eq!(o.object(e("ball")), Some(SslObject::Ball));
    // Yellow 7 is r0's already; r1 has no other track.
    assert_eq!(o.object(e("r1")), None);
    assert_eq!(
        o.object(e("r2")),
        Some(SslObject::Robot {
            team: ModelTeam::Blue,
            number: 3
        })
    );
    let unsent: Vec<EntityHandle> = o.unsent().to_vec();
    assert_eq!(unsent, [e("r1"), e("r3")]);
    let s = |id: &str| a.sensors.find(id).unwrap();
    assert!(o.is_source(s("a")) && o.is_source(s("b")) && !o.is_source(s("cam")));
}

#[test]
fn a_frame_keeps_the_most_confident_measurement_of_each_object() {
    let a = app(&robots_xml(2));
    let o = Objects::new(&a, a.entities.find("ball"));
    let mut f = Framer::new(3, 1000.0);
    let framed = f.frame(
        &o,
        Duration::from_millis(20),
        Duration::from_millis(25),
        [
            (at(&a, "cam", "r1", 1.0, 2.0, 0.5), 0.7),
            (at(&a, "cam2", "r1", 1.1, 2.1, 0.6), 0.9),
            (at(&a, "cam", "r0", -1.0, 0.0, -3.0), 0.7),
            // A tie keeps the first.
            (at(&a, "cam2", "r0", -9.0, 9.0, 0.0), 0.7),
            (at(&a, "cam", "ball", 0.25, -0.5, 0.0), 2.0),
        ],
    );
    assert!(framed.out_of_range.is_empty());
    let d = framed.packet.detection.as_ref().unwrap();
    assert_eq!((d.camera_id, d.frame_number), (3, 0));
    assert_eq!(
        (d.t_capture_s, d.t_sent_s),
        (1000.0 + 0.020, 1000.0 + 0.025)
    );
    let r: Vec<(u32, f64, f64, Option<f64>, f64)> = d
        .robots
        .iter()
        .map(|r| (r.id, r.x_m, r.y_m, r.orientation_rad, r.confidence))
        .collect();
    assert_eq!(
        r,
        [
            (0, -1.0, 0.0, Some(-3.0), 0.7),
            (1, 1.1, 2.1, Some(0.6), 0.9)
        ]
    );
    assert!(d.robots.iter().all(|r| r.team == Team::Blue));
    assert_eq!(
        d.balls,
        [Ball {
            confidence: 1.0,
            x_m: 0.25,
            y_m: -0.5,
            z_m: None
        }],
        "confidence clamped to 1"
    );
    // Through the wire: f32 millimetres.
    let back = decode(&encode(&framed.packet)).unwrap();
    let b = back.detection.unwrap();
    assert_eq!(b.robots[1].x_m, f64::from(1100.0f32) / 1000.0);
    assert_eq!(f.next_frame(), 1);
}

#[test]
fn out_of_range_and_non_finite_positions_are_left_out_and_named() {
    let a = app(&robots_xml(3));
    let o = Objects::new(&a, None);
    let mut f = Framer::new(0, 0.0);
    let framed = f.frame(
        &o,
        Duration::ZERO,
        Duration::ZERO,
        [
            (at(&a, "cam", "r0", 100.0, -100.0, 0.0), 1.0),
            (at(&a, "cam", "r1", 100.001, 0.0, 0.0), 1.0),
            (at(&a, "cam", "r2", f64::NAN, 0.0, 0.0), 1.0),
            (at(&a, "cam", "r2", 0.0, 0.0, f64::NAN), f64::NAN),
            // Not a source of any object: the ball without a ball body.
            (at(&a, "cam", "ball", 1.0, 1.0, 0.0), 1.0),
        ],
    );
    let e = |id: &str| a.entities.find(id).unwrap();
    assert_eq!(framed.out_of_range, [e("r1"), e("r2")]);
    let d = framed.packet.detection.as_ref().unwrap();
    let r: Vec<(u32, f64, Option<f64>, f64)> = d
        .robots
        .iter()
        .map(|r| (r.id, r.x_m, r.orientation_rad, r.confidence))
        .collect();
    // 100 m exactly is accepted by decode; a NaN heading is left out, a NaN confidence is 0.
    assert_eq!(r, [(0, 100.0, Some(0.0), 1.0), (2, 0.0, None, 0.0)]);
    assert!(d.balls.is_empty());
    assert!(decode(&encode(&framed.packet)).is_ok());
}

#[test]
fn frame_numbers_count_up_and_wrap_and_a_bad_epoch_is_zero() {
    let a = app(&robots_xml(1));
    let o = Objects::new(&a, None);
    let mut f = Framer::new(0, f64::NAN);
    f.next_frame = u32::MAX;
    let n = |f: &mut Framer| {
        let d = f
            .frame(&o, Duration::from_secs(2), Duration::from_secs(1), [])
            .packet
            .detection
            .unwrap();
        (d.frame_number, d.t_capture_s, d.t_sent_s)
    };
    // Sent "before" capture is stamped at capture: t_sent is never earlier.
    assert_eq!(n(&mut f), (u32::MAX, 2.0, 2.0));
    assert_eq!(n(&mut f), (0, 2.0, 2.0));
    assert_eq!(Framer::new(0, -5.0).epoch_s, 0.0);
}

#[test]
fn geometry_is_the_field_size_within_what_ssl_vision_carries() {
    let g = geometry(9.0, 6.0).unwrap();
    let back = decode(&encode(&g)).unwrap();
    let f = back.geometry.unwrap();
    assert_eq!(
        (f.field_length_m, f.field_width_m, f.goal_width_m),
        (9.0, 6.0, 0.0)
    );
    assert!(back.detection.is_none());
    assert!(geometry(100.0, 0.001).is_some());
    assert!(geometry(100.001, 6.0).is_none());
    assert!(geometry(9.0, 0.0004).is_none());
    assert!(geometry(f64::INFINITY, 6.0).is_none());
    assert!(geometry(f64::NAN, 6.0).is_none());
}

#[test]
fn a_sender_refuses_what_is_no_destination() {
    let unspecified: SocketAddr = "0.0.0.0:10006".parse().unwrap();
    assert!(matches!(
        Sender::new(unspecified, None),
        Err(SenderError::NotADestination(_))
    ));
    let port0: SocketAddr = "127.0.0.1:0".parse().unwrap();
    assert!(matches!(
        Sender::new(port0, None),
        Err(SenderError::NotADestination(_))
    ));
    let unicast: SocketAddr = "127.0.0.1:10020".parse().unwrap();
    let e = Sender::new(unicast, Some(Ipv4Addr::LOCALHOST)).unwrap_err();
    assert_eq!(
        e.to_string(),
        "an interface is only for an IPv4 multicast group, and 127.0.0.1:10020 is not one"
    );
    // TEST-NET-3 is no local address: the socket option fails; nothing is sent.
    let group: SocketAddr = "224.5.23.2:10006".parse().unwrap();
    let e = Sender::new(group, Some(Ipv4Addr::new(203, 0, 113, 7))).unwrap_err();
    assert!(
        matches!(e, SenderError::Socket { to, .. } if to == group),
        "{e}"
    );
}

#[test]
fn a_sender_delivers_packets_on_loopback_and_counts_them() {
    let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
    rx.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let mut tx = Sender::new(rx.local_addr().unwrap(), None).unwrap();
    let g = geometry(9.0, 6.0).unwrap();
    tx.send(&g).unwrap();
    tx.send_bytes(b"raw").unwrap();
    let mut buf = [0u8; 2048];
    let n = rx.recv(&mut buf).unwrap();
    assert_eq!(decode(&buf[..n]), Ok(g));
    let n = rx.recv(&mut buf).unwrap();
    assert_eq!(&buf[..n], b"raw");
    assert_eq!(
        (tx.sent(), tx.failed(), tx.to()),
        (2, 0, rx.local_addr().unwrap())
    );
    // Too long for UDP: the system refuses it, and it is counted.
    assert!(tx.send_bytes(&vec![0u8; 70_000]).is_err());
    assert_eq!((tx.sent(), tx.failed()), (2, 1));
}

#[test]
fn a_sender_speaks_ipv6_too() {
    let rx = UdpSocket::bind("[::1]:0").expect("IPv6 loopback");
    rx.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let to = rx.local_addr().unwrap();
    let mut tx = Sender::new(to, None).unwrap();
    let g = geometry(9.0, 6.0).unwrap();
    tx.send(&g).unwrap();
    let mut buf = [0u8; 2048];
    let n = rx.recv(&mut buf).unwrap();
    assert_eq!(decode(&buf[..n]), Ok(g));
    let group: SocketAddr = "[ff02::1]:10006".parse().unwrap();
    assert!(matches!(
        Sender::new(group, Some(Ipv4Addr::LOCALHOST)),
        Err(SenderError::InterfaceWithoutGroup(_))
    ));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    /// Whatever the measurements, the frame is one that `decode` accepts, with one detection
    /// per object measured within range.
    #[test]
    fn every_frame_decodes(
        seen in proptest::collection::vec(
            (0usize..3, 0usize..2, -150_000i32..150_000, -150_000i32..150_000, -10.0f64..10.0, -1.0f64..2.0, any::<bool>()),
            0..20),
        captured_ms in 0u64..10_000_000_000, epoch in 0.0f64..2e9,
    ) {
        let a = app(&robots_xml(2));
        let o = Objects::new(&a, a.entities.find("ball"));
        let ids = ["ball", "r0", "r1"];
        let sensors = ["cam", "cam2"];
        let measurements: Vec<(Measurement, f64)> = seen
            .iter()
            .map(|&(e, s, x_mm, y_mm, th, c, nan)| {
                // Whole millimetres: in range exactly when |mm| <= 100 000.
                let x = if nan { f64::NAN } else { f64::from(x_mm) / 1000.0 };
                let y = f64::from(y_mm) / 1000.0;
                (at(&a, sensors[s], ids[e], x, y, th), c)
            })
            .collect();
        let t = Duration::from_millis(captured_ms);
        let framed = Framer::new(0, epoch).frame(&o, t, t, measurements.clone());
        let p = decode(&encode(&framed.packet));
        prop_assert!(p.is_ok(), "{:?}: {:?}", framed.packet, p);
        let d = p.unwrap().detection.unwrap();
        let in_range = |e: usize| measurements.iter().any(|(m, _)| {
            m.entity == a.entities.find(ids[e]).unwrap() && m.pose.x.abs() <= 100.0 && m.pose.y.abs() <= 100.0
        });
        prop_assert_eq!(d.balls.len(), usize::from(in_range(0)));
        prop_assert_eq!(d.robots.len(), usize::from(in_range(1)) + usize::from(in_range(2)));
    }
}
