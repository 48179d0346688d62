//! Doraemon receivers, fed datagrams written by hand.

use crate::*;

fn doraemon_source(endpoint: Endpoint) -> GlobalSource {
    GlobalSource::Doraemon {
        endpoint,
        tracks: vec![
            Track {
                object: "robot1".to_owned(),
                entity: BLUE0,
            },
            Track {
                object: "ball".to_owned(),
                entity: BALL,
            },
        ],
    }
}

/// CRLF line ends, runs of spaces and tabs, a blank line, no `since-last` in the header, a
/// robot without velocity, an untracked object, trailing tokens: every tracked found object
/// is measured, dated by its datagram's arrival (Doraemon sends no timestamp).
#[test]
fn hand_written_datagrams_are_measured_at_their_arrival() {
    for ip in ["127.0.0.1", "::1"] {
        let l = listen(&doraemon_source(endpoint(ip, free_port(ip))));
        let s = sender(l.target());
        let text = "3   17\r\n\t-1500 2000\t3100 \r\n\r\nrobot1  1 1250.5 -300 0  1.25\r\nball found 0 0 21 0 5 5 extra\r\nrobot2 1 9 9 9 0\r\n";
        s.send_to(text.as_bytes(), l.target()).unwrap();
        let d = l.measured();
        let got: Vec<_> = d.measurements.iter().map(|m| (m.entity, m.pose)).collect();
        assert_eq!(got.len(), 2, "{got:?}");
        assert_eq!(got[0].0, BLUE0);
        close(got[0].1.x, 1.2505, 1e-12);
        close(got[0].1.y, -0.3, 1e-12);
        close(got[0].1.theta, 1.25, 0.0);
        assert_eq!(got[1].0, BALL);
        close(got[1].1.x, 0.0, 0.0);
        close(got[1].1.y, 0.0, 0.0);
        for m in &d.measurements {
            assert_eq!(m.measured_at, d.arrived);
            assert_eq!(m.sensor, SENSOR);
        }
        assert_eq!(d.stats.untracked, 1);
        assert_eq!(d.field, None);

        // LF only, a lost robot1 with stale coordinates, the ball moved: one measurement.
        s.send_to(
            b"2 18 0.0333\n0 0 3000\nrobot1 lost 5 5 5 5\nball 1 -100 250 20 0\n",
            l.target(),
        )
        .unwrap();
        let d = l.measured();
        assert_eq!(d.measurements.len(), 1);
        assert_eq!(d.measurements[0].entity, BALL);
        close(d.measurements[0].pose.x, -0.1, 1e-12);
        close(d.measurements[0].pose.y, 0.25, 1e-12);
        assert_eq!(d.stats.datagrams, 2);
        assert_eq!((d.stats.malformed, d.stats.absurd), (0, 0));
    }
}
