//! The real-time plant reading its intakes on the thread that waits: a datagram wakes the wait
//! and is decoded in it, an input from another thread wakes it too (no wake-up lost between
//! its last look at the channel and its sleep), refused datagrams are told when their counters
//! fall due, and a flood is read a bounded number at a time.

use crate::wire::{robot, Frame};
use crate::*;
use easyrobots_io::net::{Intake, COUNTERS_EVERY};
use easyrobots_io::realtime::{self, READS_PER_WAIT};
use easyrobots_io::{Listener, RealTime};
use easyrobots_runtime::driver::{Input, Plant, SourceCounts};
use easyrobots_runtime::{Generation, NoSink, Runtime};

/// A generation, as an application's runtime has one.
fn generation() -> Generation {
    Runtime::new(Default::default()).generation()
}

/// A plant that reads one SSL-Vision intake on `ip`, and where to send to it.
fn plant(ip: &str) -> (RealTime<NoSink>, SocketAddr, LocalClock) {
    let clock = LocalClock::new();
    let (inbox, mailbox) = realtime::inbox().unwrap();
    let mut plant = RealTime::new(clock, inbox, mailbox, NoSink);
    let intake = Intake::open(SENSOR, &ssl_source(endpoint(ip, free_port(ip)))).unwrap();
    let to = intake.local_addr();
    plant.listen(Listener::new(intake, generation()).unwrap());
    (plant, to, clock)
}

/// Blue 0 at `x_mm`, on a sender clock 1000 s ahead of ours.
fn frame(clock: &LocalClock, x_mm: f32) -> Vec<u8> {
    let t = 1000.0 + clock.now().as_secs_f64();
    let mut f = Frame::new(0, t - 0.001, t);
    f.blue.push(robot(0.9, 0, x_mm, 0.0, Some(0.0)));
    f.datagram()
}

/// Blue 0's x in each `Measurements` input, metres.
fn xs(inputs: &[Input]) -> Vec<f64> {
    inputs
        .iter()
        .filter_map(|i| match i {
            Input::Measurements { measurements, .. } => Some(measurements),
            _ => None,
        })
        .flatten()
        .filter(|m| m.entity == BLUE0)
        .map(|m| m.pose.x)
        .collect()
}

fn counts(inputs: &[Input]) -> Vec<SourceCounts> {
    inputs
        .iter()
        .filter_map(|i| match i {
            Input::Source { counts, .. } => Some(*counts),
            _ => None,
        })
        .collect()
}

#[test]
fn a_datagram_ends_the_wait_that_reads_and_decodes_it() {
    let (mut plant, to, clock) = plant("127.0.0.1");
    std::thread::sleep(Duration::from_millis(20));
    let s = sender(to);
    s.send_to(&frame(&clock, 250.0), to).unwrap();
    let deadline = plant.now() + WAIT;
    let mut inputs = Vec::new();
    // This thread is the only one: the wait itself read the datagram.
    plant.wait(deadline, &mut inputs);
    assert!(plant.now() < deadline, "the datagram did not end the wait");
    let xs = xs(&inputs);
    assert_eq!(xs.len(), 1, "{inputs:?}");
    close(xs[0], 0.25, 1e-9);
    // The counters follow the measurements.
    assert_eq!(counts(&inputs).last().unwrap().datagrams, 1);
    assert!(matches!(inputs[0], Input::Measurements { .. }));
}

/// The control thread busy for 80 ms when a frame comes: read late, it is still dated when it
/// arrived (the kernel's receive time), not when it was read.
#[cfg(target_os = "linux")]
#[test]
fn a_datagram_read_late_keeps_the_instant_it_arrived() {
    let (mut plant, to, clock) = plant("127.0.0.1");
    std::thread::sleep(Duration::from_millis(20));
    let s = sender(to);
    let sent = clock.now();
    s.send_to(&frame(&clock, 250.0), to).unwrap();
    std::thread::sleep(Duration::from_millis(80));
    let read = clock.now();
    let mut inputs = Vec::new();
    plant.wait(plant.now(), &mut inputs);
    let arrived = inputs
        .iter()
        .find_map(|i| match i {
            Input::Measurements { arrived, .. } => Some(*arrived),
            _ => None,
        })
        .expect("the frame");
    assert!(
        arrived >= sent && arrived < sent + Duration::from_millis(20),
        "sent at {sent:?}, read at {read:?}, dated {arrived:?}"
    );
}

#[test]
fn an_input_from_another_thread_ends_a_wait_on_silent_sockets() {
    let clock = LocalClock::new();
    let (inbox, mailbox) = realtime::inbox().unwrap();
    let mut plant = RealTime::new(clock, inbox.clone(), mailbox, NoSink);
    let intake = Intake::open(
        SENSOR,
        &ssl_source(endpoint("127.0.0.1", free_port("127.0.0.1"))),
    )
    .unwrap();
    plant.listen(Listener::new(intake, generation()).unwrap());
    let poke = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(30));
        inbox.send(Input::Shutdown);
    });
    let deadline = plant.now() + WAIT;
    let mut inputs = Vec::new();
    while inputs.is_empty() && plant.now() < deadline {
        plant.wait(deadline, &mut inputs);
    }
    assert!(
        matches!(inputs[..], [Input::Shutdown]),
        "no input, or others: {inputs:?}"
    );
    assert!(plant.now() < deadline);
    poke.join().unwrap();
}

/// One input at a time from another thread, each after the plant took the one before, a few
/// microseconds into the plant's turn between two waits (it takes 20 µs, as a driver's turn
/// does), so that some land between its last look at the channel and its sleep. No other input
/// follows to wake it: a wait that sleeps to its deadline with the input there was a lost
/// wake-up.
#[test]
fn no_wake_up_is_lost_between_the_last_look_at_the_channel_and_the_sleep() {
    use std::sync::atomic::{AtomicU64, Ordering};
    use std::sync::Arc;
    const INPUTS: u64 = 3_000;
    let clock = LocalClock::new();
    let (inbox, mailbox) = realtime::inbox().unwrap();
    let mut plant = RealTime::new(clock, inbox.clone(), mailbox, NoSink);
    let generation = generation();
    let taken = Arc::new(AtomicU64::new(0));
    let sender = {
        let taken = taken.clone();
        std::thread::spawn(move || {
            for k in 0..INPUTS {
                while taken.load(Ordering::Acquire) < k {
                    std::hint::spin_loop();
                }
                // 0 to 30 µs into the plant's turn.
                let at = std::time::Instant::now() + Duration::from_micros(k * 7 % 31);
                while std::time::Instant::now() < at {
                    std::hint::spin_loop();
                }
                inbox.send(Input::Source {
                    generation,
                    sensor: SENSOR,
                    counts: SourceCounts {
                        datagrams: k,
                        ..SourceCounts::default()
                    },
                });
            }
        })
    };
    let mut next = 0;
    while next < INPUTS {
        let deadline = plant.now() + Duration::from_secs(2);
        let mut inputs = Vec::new();
        plant.wait(deadline, &mut inputs);
        // Input `next` comes within microseconds: only a lost wake-up keeps the wait to its
        // deadline.
        assert!(
            plant.now() < deadline,
            "the wait slept to its deadline with input {next} in the channel: a lost wake-up"
        );
        for c in counts(&inputs) {
            assert_eq!(c.datagrams, next);
            next += 1;
        }
        taken.store(next, Ordering::Release);
        // The driver's turn.
        let turn = std::time::Instant::now();
        while turn.elapsed() < Duration::from_micros(20) {
            std::hint::spin_loop();
        }
    }
    sender.join().unwrap();
}

#[test]
fn refused_datagrams_alone_are_told_when_their_counters_fall_due() {
    let (mut plant, to, _clock) = plant("::1");
    let s = sender(to);
    for _ in 0..3 {
        s.send_to(b"\x08", to).unwrap();
    }
    let start = plant.now();
    let deadline = start + WAIT;
    let mut told = Vec::new();
    while plant.now() < deadline {
        let mut inputs = Vec::new();
        plant.wait(deadline, &mut inputs);
        assert!(xs(&inputs).is_empty());
        told.extend(counts(&inputs).into_iter().map(|c| (plant.now(), c)));
        if told.last().is_some_and(|(_, c)| c.malformed == 3) {
            break;
        }
    }
    // The first refusal is told at once; the other two, read in the same wait, once
    // `COUNTERS_EVERY` has passed, though nothing else comes.
    let (at, last) = *told.last().expect("no counters told");
    assert_eq!((last.datagrams, last.malformed), (3, 3), "{told:?}");
    assert!(at < deadline, "the counters were never told");
    assert!(at >= start + COUNTERS_EVERY, "told after {:?}", at - start);
    assert_eq!(told[0].1.malformed, 1);
}

#[test]
fn a_flood_is_read_a_bounded_number_a_wait_in_order_and_whole() {
    let (mut plant, to, clock) = plant("127.0.0.1");
    let s = sender(to);
    let n = 2 * READS_PER_WAIT + 22;
    for k in 0..n {
        s.send_to(&frame(&clock, k as f32), to).unwrap();
    }
    let mut per_wait = Vec::new();
    let mut all = Vec::new();
    while all.len() < n {
        let mut inputs = Vec::new();
        // Due now: no sleep, only what is there.
        plant.wait(plant.now(), &mut inputs);
        let xs = xs(&inputs);
        assert!(
            !xs.is_empty(),
            "a datagram went missing after {}",
            all.len()
        );
        per_wait.push(xs.len());
        all.extend(xs);
    }
    assert_eq!(per_wait, [READS_PER_WAIT, READS_PER_WAIT, 22]);
    for (k, x) in all.iter().enumerate() {
        close(*x, k as f64 / 1000.0, 1e-9);
    }
}

/// `Duration::MAX` is what a driver with nothing due waits for.
#[test]
fn a_wait_for_ever_still_ends_with_a_datagram() {
    let (mut plant, to, clock) = plant("127.0.0.1");
    let s = sender(to);
    let start = plant.now();
    let send = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(30));
        s.send_to(&frame(&clock, 1.0), to).unwrap();
    });
    let mut inputs = Vec::new();
    while xs(&inputs).is_empty() && plant.now() < start + WAIT {
        plant.wait(Duration::MAX, &mut inputs);
    }
    assert_eq!(xs(&inputs).len(), 1, "{inputs:?}");
    send.join().unwrap();
}

#[test]
fn with_nothing_arriving_a_wait_lasts_until_its_deadline() {
    let (mut plant, _to, _clock) = plant("127.0.0.1");
    let deadline = plant.now() + Duration::from_millis(30);
    let mut inputs = Vec::new();
    while plant.now() < deadline {
        plant.wait(deadline, &mut inputs);
        assert!(inputs.is_empty(), "{inputs:?}");
    }
}
