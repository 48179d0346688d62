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
//! window); a jump is noticed as a sample that disagrees with the estimate by more than
//! [`JUMP`] and restarts the estimate. docs/protocols.md describes the same in prose.

use std::collections::VecDeque;
use std::time::Duration;
use thiserror::Error;

/// How much local time the offset estimate looks back over.
pub const WINDOW: Duration = Duration::from_secs(1);
/// A sample this far from the estimate means the sender's clock was set: restart.
pub const JUMP: f64 = 0.5;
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
    /// `(arrived, arrived − t_sent)`, offsets increasing from front to back: the front is the
    /// window's minimum (a monotonic queue, so each sample costs O(1) amortised).
    samples: VecDeque<(Duration, f64)>,
    /// A sample far above the estimate, kept until the next one says whether the sender's
    /// clock went back (both high) or that one datagram was merely late.
    suspect: Option<f64>,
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
    /// mapped with the current estimate, and the estimate restarts only when the next sample
    /// agrees with it (the sender's clock went back).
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
            Some(est) if sample < est - JUMP => self.restart(arrived, &[sample]),
            Some(est) if sample > est + JUMP => match self.suspect.take() {
                Some(s) if (sample - s).abs() <= JUMP => self.restart(arrived, &[s, sample]),
                _ => self.suspect = Some(sample),
            },
            _ => {
                self.suspect = None;
                self.push(arrived, sample);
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

    fn restart(&mut self, arrived: Duration, samples: &[f64]) {
        self.samples.clear();
        self.suspect = None;
        self.resets += 1;
        for &s in samples {
            self.push(arrived, s);
        }
    }

    fn push(&mut self, arrived: Duration, sample: f64) {
        while self.samples.back().is_some_and(|&(_, o)| o >= sample) {
            self.samples.pop_back();
        }
        self.samples.push_back((arrived, sample));
        let oldest = arrived.saturating_sub(WINDOW);
        while self.samples.len() > MAX_SAMPLES
            || self.samples.front().is_some_and(|&(at, _)| at < oldest)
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

    /// The sender's clock is set 1 h back: the first far-high sample is taken for a late
    /// datagram and mapped with the old estimate (so it is stale and refused); the second
    /// confirms the jump and restarts the estimate.
    #[test]
    fn a_backward_jump_needs_a_second_sample() {
        let mut c = ClockMap::new();
        c.map(3599.99, 3600.0, ms(1000)).unwrap(); // offset −3599 s
        let first = c.map(0.01, 0.02, ms(1016));
        // Old offset: capture = 0.01 − 3599 s, 3600.006 s before the arrival.
        let Err(ClockError::Stale { age }) = first else {
            panic!("{first:?}")
        };
        assert!(
            close(age, Duration::from_secs_f64(3600.006), 1.0),
            "{age:?}"
        );
        assert_eq!(c.resets(), 0);
        let second = c.map(0.026, 0.036, ms(1032)).unwrap();
        // New offset: min(1.016 − 0.02, 1.032 − 0.036) = 0.996 s; capture 0.026 + 0.996.
        assert!(close(second, ms(1022), 1.0), "{second:?}");
        assert_eq!(c.resets(), 1);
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
        c.map(11.2, 11.2, ms(2210)).unwrap(); // 1.209 s after the first: it left the window
        assert!((c.offset_s().unwrap() + 8.99).abs() < 1e-9);
    }
}
