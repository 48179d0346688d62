//! A sender's clock mapped onto ours.
//!
//! SSL-Vision stamps each frame with `t_capture` and `t_sent`, seconds on the vision machine's
//! clock: another machine, which may be hours away from ours, drift by a hundred parts per
//! million, or be set while we run. [`ClockMap`] is fed, per frame, those two times and the
//! local time the datagram arrived, and says when the frame was captured on our clock. It is a
//! pure value with time passed in, so tests replay hours of drift without sleeping.
//!
//! The method. A datagram arrives after it was sent, so each frame gives a sample
//! `arrived − t_sent = offset + delay` with `delay ≥ 0`; the smallest sample of a sliding
//! window is the offset plus the smallest delay of the window (on a LAN, tens of microseconds).
//! The capture time is then `t_capture + offset`, never later than the arrival. The window
//! slides, so a drifting clock is followed (100 ppm moves the offset by 0.1 ms within one
//! window). It spans [`WINDOW`] of the *sender's* time: when our receiver stalls and then reads
//! a backlog of datagrams at once, the backlog spans the sender's time it took to build up, and
//! the samples from before the stall still bound the offset. A jump is noticed as a sample that
//! disagrees with the estimate by more than [`JUMP`] and restarts the estimate.
//! docs/protocols.md describes the same in prose.

use std::collections::VecDeque;
use std::time::Duration;
use thiserror::Error;

/// How much of the sender's time the offset estimate looks back over.
pub const WINDOW: Duration = Duration::from_secs(1);
/// A sample this far from the estimate means the sender's clock was set: restart.
pub const JUMP: f64 = 0.5;
/// How long (local time) samples must stay far above the estimate before they are believed:
/// a backlog read at once after a stall looks late too, but all of it arrives within
/// microseconds, while a sender's clock set back stays behind.
pub const CONFIRM: Duration = Duration::from_millis(100);
/// A frame captured this long before it arrived (after mapping) is refused as stale.
pub const MAX_AGE: Duration = Duration::from_secs(1);
/// A frame whose `t_capture` is more than this many seconds after its `t_sent` is refused.
pub const MAX_CAPTURE_AFTER_SENT: f64 = 1.0;
/// Most samples kept: a bound on memory under a flood (60 Hz × 8 cameras needs 480).
const MAX_SAMPLES: usize = 4096;

/// Why a frame's times were refused.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum ClockError {
    /// `t_capture` after `t_sent`: the sender claims to send what it has not seen yet.
    #[error("captured {ahead_s} s after it was sent")]
    CapturedAfterSent {
        /// `t_capture − t_sent`, seconds.
        ahead_s: f64,
    },
    /// Captured, on our clock, longer than [`MAX_AGE`] before it arrived.
    #[error("captured {age:?} before it arrived")]
    Stale {
        /// Arrival minus the mapped capture time.
        age: Duration,
    },
}

/// The offset between one sender's clock and ours, estimated from the frames it sends.
#[derive(Debug, Clone, Default)]
pub struct ClockMap {
    /// `(t_sent, arrived − t_sent)`, offsets increasing from front to back: the front is the
    /// window's minimum (a monotonic queue, so each sample costs O(1) amortised).
    samples: VecDeque<(f64, f64)>,
    /// The latest `t_sent` seen since the last restart: the window ends there.
    newest_sent: f64,
    /// Samples far above the estimate: since when (local) they keep coming, and the smallest.
    suspect: Option<(Duration, f64)>,
    resets: u64,
}

impl ClockMap {
    /// An estimator that has seen nothing.
    pub fn new() -> Self {
        Self::default()
    }

    /// The current offset, seconds: local time = sender time + offset.
    pub fn offset_s(&self) -> Option<f64> {
        self.samples.front().map(|&(_, o)| o)
    }

    /// How often the estimate restarted because the sender's clock jumped.
    pub fn resets(&self) -> u64 {
        self.resets
    }

    /// Takes one frame's times (seconds on the sender's clock) and the local time its datagram
    /// arrived, and returns its capture time on the local clock.
    ///
    /// A sample below the estimate by more than [`JUMP`] (the sender's clock went forward, or
    /// ours back) restarts the estimate at once: a datagram cannot arrive before it was sent.
    /// One above it by more than [`JUMP`] may be a datagram that was merely late, so it is
    /// mapped with the current estimate, and the estimate restarts only when such samples keep
    /// coming, and no ordinary one, for [`CONFIRM`] (the sender's clock went back).
    pub fn map(
        &mut self,
        t_capture_s: f64,
        t_sent_s: f64,
        arrived: Duration,
    ) -> Result<Duration, ClockError> {
        if t_capture_s > t_sent_s + MAX_CAPTURE_AFTER_SENT {
            return Err(ClockError::CapturedAfterSent {
                ahead_s: t_capture_s - t_sent_s,
            });
        }
        let sample = arrived.as_secs_f64() - t_sent_s;
        match self.offset_s() {
            Some(est) if sample < est - JUMP => self.restart(t_sent_s, sample),
            Some(est) if sample > est + JUMP => {
                let (since, low) = *self.suspect.get_or_insert((arrived, sample));
                let low = low.min(sample);
                if arrived.saturating_sub(since) >= CONFIRM {
                    self.restart(t_sent_s, low);
                } else {
                    self.suspect = Some((since, low));
                }
            }
            _ => {
                self.suspect = None;
                self.push(t_sent_s, sample);
            }
        }
        let local_s = t_capture_s + self.offset_s().unwrap_or(sample);
        let age_s = arrived.as_secs_f64() - local_s;
        if age_s > MAX_AGE.as_secs_f64() {
            return Err(ClockError::Stale {
                age: Duration::try_from_secs_f64(age_s).unwrap_or(Duration::MAX),
            });
        }
        // Later than the arrival is clamped to it; before our clock started (a frame captured
        // just before the driver did) reads as 0.
        Ok(Duration::try_from_secs_f64(local_s.max(0.0))
            .unwrap_or(arrived)
            .min(arrived))
    }

    fn restart(&mut self, t_sent_s: f64, sample: f64) {
        self.samples.clear();
        self.suspect = None;
        self.newest_sent = t_sent_s;
        self.resets += 1;
        self.push(t_sent_s, sample);
    }

    fn push(&mut self, t_sent_s: f64, sample: f64) {
        if self.samples.is_empty() || t_sent_s > self.newest_sent {
            self.newest_sent = t_sent_s;
        }
        while self.samples.back().is_some_and(|&(_, o)| o >= sample) {
            self.samples.pop_back();
        }
        self.samples.push_back((t_sent_s, sample));
        let oldest = self.newest_sent - WINDOW.as_secs_f64();
        // The sample just pushed is never dropped: the window is never empty.
        while self.samples.len() > 1
            && (self.samples.len() > MAX_SAMPLES
                || self.samples.front().is_some_and(|&(t, _)| t < oldest))
        {
            self.samples.pop_front();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(v: u64) -> Duration {
        Duration::from_millis(v)
    }

    fn close(a: Duration, b: Duration, tol_us: f64) -> bool {
        (a.as_secs_f64() - b.as_secs_f64()).abs() * 1e6 <= tol_us
    }

    /// A sender 3 h ahead; frames captured 5 ms before sending, arriving after delays of
    /// 0.3, 2, 0.2 and 7 ms: the estimate is offset + the smallest delay so far.
    #[test]
    fn sender_three_hours_ahead_maps_onto_arrival_minus_latency() {
        let ahead = 3.0 * 3600.0;
        let mut c = ClockMap::new();
        let delays_us = [300u64, 2000, 200, 7000];
        let mut min_delay = f64::INFINITY;
        for (i, &d) in delays_us.iter().enumerate() {
            let sent_local = 10.0 + i as f64 * 0.016;
            let arrived = Duration::from_secs_f64(sent_local) + Duration::from_micros(d);
            min_delay = min_delay.min(d as f64 * 1e-6);
            let t_sent = sent_local + ahead;
            let got = c.map(t_sent - 0.005, t_sent, arrived).unwrap();
            // By hand: capture local = sent_local − 5 ms + the smallest delay seen.
            let want = Duration::from_secs_f64(sent_local - 0.005 + min_delay);
            assert!(close(got, want, 1.0), "frame {i}: {got:?} vs {want:?}");
        }
        assert_eq!(c.resets(), 0);
    }

    /// A sender's clock running 100 ppm fast, 3 h ahead, for 10 minutes at 60 Hz, with
    /// delays cycling 0.1–1.0 ms: the mapped capture stays within the smallest delay (0.1 ms)
    /// plus the drift within one window (100 ppm × 1 s = 0.1 ms) of the truth, and it never
    /// resets.
    #[test]
    fn a_100_ppm_drift_over_ten_minutes_is_followed() {
        let mut c = ClockMap::new();
        let frames = 10 * 60 * 60;
        let mut worst = 0.0f64;
        for i in 0..frames {
            let captured_local = 1.0 + i as f64 / 60.0;
            let sender = |local: f64| 10_800.0 + local * (1.0 + 100e-6);
            let sent_local = captured_local + 0.004;
            let delay = 0.0001 * (1 + i % 10) as f64;
            let arrived = Duration::from_secs_f64(sent_local + delay);
            let got = c
                .map(sender(captured_local), sender(sent_local), arrived)
                .unwrap();
            let err = got.as_secs_f64() - captured_local;
            worst = worst.max(err.abs());
        }
        // Without following the drift the error would reach 100 ppm × 600 s = 60 ms.
        assert!(worst < 0.000_25, "worst error {worst} s");
        assert_eq!(c.resets(), 0);
    }

    /// The sender's clock is set 2 h forward: the next sample is far below the estimate, so
    /// the estimate restarts at once and the frame maps correctly.
    #[test]
    fn a_forward_jump_restarts_at_once() {
        let mut c = ClockMap::new();
        assert_eq!(c.map(99.99, 100.0, ms(1000)).unwrap(), ms(990));
        // Offset was 1 − 100 = −99 s; now the sender reads 7300 s at local 1.016 s.
        let got = c.map(7299.99, 7300.0, ms(1016)).unwrap();
        assert!(close(got, ms(1006), 1.0), "{got:?}");
        assert_eq!(c.resets(), 1);
    }

    /// The sender's clock is set 1 h back: samples far above the estimate are taken for late
    /// datagrams and mapped with the old estimate (so they are stale and refused) until they
    /// have kept coming for 100 ms; then the estimate restarts.
    #[test]
    fn a_backward_jump_is_believed_after_100_ms() {
        let mut c = ClockMap::new();
        c.map(3599.99, 3600.0, ms(1000)).unwrap(); // offset −3599 s
                                                   // From local 1.016 s on, the sender reads local − 1.0 s (offset +1 s), every 16 ms.
        for i in 0..7u64 {
            let local = 1016 + 16 * i;
            let t = local as f64 / 1000.0 - 1.0;
            let got = c.map(t - 0.01, t, ms(local));
            // Old offset: capture = t − 0.01 − 3599 s, an hour before the arrival.
            let Err(ClockError::Stale { age }) = got else {
                panic!("frame {i}: {got:?}")
            };
            assert!(close(age, Duration::from_secs_f64(3600.01), 1.0), "{age:?}");
            assert_eq!(c.resets(), 0);
        }
        // 1.128 s: 112 ms after the first far-high sample.
        let got = c.map(0.118, 0.128, ms(1128)).unwrap();
        assert!(close(got, ms(1118), 1.0), "{got:?}");
        assert_eq!(c.resets(), 1);
    }

    /// Our receiver stalls for 0.7 s, then reads the 42 frames sent meanwhile at once: each is
    /// dated by its true capture (plus the 1 ms the estimate cannot tell from offset), the
    /// earliest (far above the estimate) included, and nothing restarts.
    #[test]
    fn a_backlog_read_at_once_keeps_its_capture_times() {
        let mut c = ClockMap::new();
        // Sender = local + 500 s; 1 ms of delay; 60 Hz until local 2.0 s.
        let sender = |local: f64| local + 500.0;
        for i in 0..=60u64 {
            let local = 1.0 + i as f64 / 60.0;
            let got = c
                .map(
                    sender(local),
                    sender(local),
                    Duration::from_secs_f64(local + 0.001),
                )
                .unwrap();
            // The 1 ms of delay is all the estimate can see: it reads as offset.
            assert!(close(got, Duration::from_secs_f64(local + 0.001), 1.0));
        }
        for k in 1..=42u64 {
            let local = 2.0 + k as f64 / 60.0;
            let arrived = Duration::from_secs_f64(2.701) + Duration::from_micros(k);
            let got = c.map(sender(local), sender(local), arrived).unwrap();
            let want = Duration::from_secs_f64(local + 0.001);
            assert!(close(got, want, 1.0), "frame {k}: {got:?} vs {want:?}");
        }
        assert_eq!(c.resets(), 0);
    }

    /// One datagram delayed 0.7 s is mapped with the estimate the others made, keeping its true
    /// capture time, and the estimate does not move.
    #[test]
    fn one_late_datagram_keeps_the_estimate() {
        let mut c = ClockMap::new();
        c.map(50.0, 50.0, ms(2000)).unwrap(); // offset −48 s
        let late = c.map(50.1, 50.1, ms(2800)).unwrap();
        assert!(close(late, ms(2100), 1.0), "{late:?}");
        let next = c.map(50.82, 50.82, ms(2820)).unwrap();
        assert!(close(next, ms(2820), 1.0), "{next:?}");
        assert_eq!(c.resets(), 0);
        assert!((c.offset_s().unwrap() + 48.0).abs() < 1e-9);
    }

    #[test]
    fn a_capture_after_sending_is_refused() {
        let mut c = ClockMap::new();
        assert_eq!(
            c.map(101.5, 100.0, ms(10)),
            Err(ClockError::CapturedAfterSent { ahead_s: 1.5 })
        );
        // Within the tolerance it is clamped to the arrival instead.
        assert_eq!(c.map(100.5, 100.0, ms(10)).unwrap(), ms(10));
    }

    #[test]
    fn a_capture_long_before_sending_is_stale() {
        let mut c = ClockMap::new();
        assert_eq!(
            c.map(98.0, 100.0, ms(5000)),
            Err(ClockError::Stale { age: ms(2000) })
        );
        assert_eq!(c.map(99.0, 100.0, ms(5000)).unwrap(), ms(4000));
    }

    /// The minimum is over the last second only: an old small delay stops counting.
    #[test]
    fn the_window_slides() {
        let mut c = ClockMap::new();
        c.map(10.0, 10.0, ms(1001)).unwrap(); // delay 1 ms if the offset is −9 s
        c.map(10.5, 10.5, ms(1510)).unwrap(); // delay 10 ms
        assert!((c.offset_s().unwrap() + 8.999).abs() < 1e-9);
        c.map(11.2, 11.2, ms(2210)).unwrap(); // sent 1.2 s after the first: it left the window
        assert!((c.offset_s().unwrap() + 8.99).abs() < 1e-9);
    }
}
