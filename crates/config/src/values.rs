//! Parsing of attribute and text values: numbers with ranges, durations, booleans, host names.
//!
//! These are small pure functions returning a message on failure; the element reader attaches
//! the location. Every number has an upper bound as well as a lower one, so that an absurd
//! value (`fieldLength="1e300"`) is refused where it is written instead of overflowing the
//! simulator or the kinematics later; the bounds are listed in `docs/application-file.md`.

use std::time::Duration;

use easyrobots_core::text::{parse_duration, DefaultUnit};

/// The largest field side, m: a warehouse floor or a sports ground, with room to spare. The
/// simulator lays its default start spots on a grid over the whole field, so the field's area
/// bounds its memory and start-up time (500 × 500 m: under a million spots).
pub(crate) const MAX_FIELD_M: f64 = 500.0;
/// The largest coordinate or distance (dots, waypoints, start poses, field windows), m.
pub(crate) const MAX_DISTANCE_M: f64 = 10_000.0;
/// The largest robot dimension (wheel radius and distance, a differential robot's sizes), m.
pub(crate) const MAX_BODY_M: f64 = 10.0;
/// The largest linear speed (limits, field magnitudes, cruising and start speeds), m/s.
pub(crate) const MAX_SPEED_M_S: f64 = 100.0;
/// The largest angular speed, rad/s.
pub(crate) const MAX_ANGULAR_SPEED_RAD_S: f64 = 1_000.0;
/// The largest angle, rad (about 160 turns; larger values only lose precision).
pub(crate) const MAX_ANGLE_RAD: f64 = 1_000.0;
/// Largest acceleration (a Kalman fusion's process noise): a kicked ball reaches 10 m/s in a
/// few milliseconds, some 10⁴ m/s².
pub(crate) const MAX_ACCELERATION_M_S2: f64 = 10_000.0;
/// Largest angular acceleration.
pub(crate) const MAX_ANGULAR_ACCELERATION_RAD_S2: f64 = 100_000.0;
/// The longest duration (periods, thresholds, latencies, timeouts): a day.
pub(crate) const MAX_DURATION: Duration = Duration::from_secs(24 * 3600);

/// Where a range starts.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Low {
    /// At −max.
    Symmetric,
    /// At 0, included.
    Zero,
    /// Above 0.
    AboveZero,
}

/// The range a number must fall in, with the words that describe it to a user.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Bound {
    low: Low,
    max: f64,
    unit: &'static str,
}

impl Bound {
    const fn new(low: Low, max: f64, unit: &'static str) -> Bound {
        Bound { low, max, unit }
    }

    /// Any finite number (for values checked further by the caller).
    pub const FINITE: Bound = Bound::new(Low::Symmetric, f64::MAX, "");
    /// A probability or a confidence, in [0, 1].
    pub const UNIT: Bound = Bound::new(Low::Zero, 1.0, "");
    /// A field side, in (0, [`MAX_FIELD_M`]].
    pub const FIELD: Bound = Bound::new(Low::AboveZero, MAX_FIELD_M, "m");
    /// A coordinate, in ±[`MAX_DISTANCE_M`].
    pub const COORDINATE: Bound = Bound::new(Low::Symmetric, MAX_DISTANCE_M, "m");
    /// A distance, in [0, [`MAX_DISTANCE_M`]].
    pub const DISTANCE: Bound = Bound::new(Low::Zero, MAX_DISTANCE_M, "m");
    /// A positive distance, in (0, [`MAX_DISTANCE_M`]].
    pub const POSITIVE_DISTANCE: Bound = Bound::new(Low::AboveZero, MAX_DISTANCE_M, "m");
    /// A robot dimension, in (0, [`MAX_BODY_M`]].
    pub const BODY: Bound = Bound::new(Low::AboveZero, MAX_BODY_M, "m");
    /// A robot dimension that may be zero, in [0, [`MAX_BODY_M`]].
    pub const BODY_OR_ZERO: Bound = Bound::new(Low::Zero, MAX_BODY_M, "m");
    /// A velocity component, in ±[`MAX_SPEED_M_S`].
    pub const VELOCITY: Bound = Bound::new(Low::Symmetric, MAX_SPEED_M_S, "m/s");
    /// A speed limit, in [0, [`MAX_SPEED_M_S`]].
    pub const SPEED: Bound = Bound::new(Low::Zero, MAX_SPEED_M_S, "m/s");
    /// A speed that must move, in (0, [`MAX_SPEED_M_S`]].
    pub const POSITIVE_SPEED: Bound = Bound::new(Low::AboveZero, MAX_SPEED_M_S, "m/s");
    /// An angular velocity, in ±[`MAX_ANGULAR_SPEED_RAD_S`].
    pub const ANGULAR_VELOCITY: Bound =
        Bound::new(Low::Symmetric, MAX_ANGULAR_SPEED_RAD_S, "rad/s");
    /// An angular speed limit, in [0, [`MAX_ANGULAR_SPEED_RAD_S`]].
    pub const ANGULAR_SPEED: Bound = Bound::new(Low::Zero, MAX_ANGULAR_SPEED_RAD_S, "rad/s");
    /// An angle, in ±[`MAX_ANGLE_RAD`].
    pub const ANGLE: Bound = Bound::new(Low::Symmetric, MAX_ANGLE_RAD, "rad");
    /// An angle that is a spread (a standard deviation), in [0, [`MAX_ANGLE_RAD`]].
    pub const ANGLE_SPREAD: Bound = Bound::new(Low::Zero, MAX_ANGLE_RAD, "rad");
    /// A spread that must be positive (a filter's noise), in (0, [`MAX_ANGLE_RAD`]].
    pub const POSITIVE_ANGLE_SPREAD: Bound = Bound::new(Low::AboveZero, MAX_ANGLE_RAD, "rad");
    /// A probability that keeps something, in (0, 1].
    pub const POSITIVE_UNIT: Bound = Bound::new(Low::AboveZero, 1.0, "");
    /// An acceleration, in (0, [`MAX_ACCELERATION_M_S2`]].
    pub const ACCELERATION: Bound = Bound::new(Low::AboveZero, MAX_ACCELERATION_M_S2, "m/s²");
    /// An angular acceleration, in (0, [`MAX_ANGULAR_ACCELERATION_RAD_S2`]].
    pub const ANGULAR_ACCELERATION: Bound =
        Bound::new(Low::AboveZero, MAX_ANGULAR_ACCELERATION_RAD_S2, "rad/s²");

    fn above_low(self, v: f64) -> bool {
        match self.low {
            Low::Symmetric => v >= -self.max,
            Low::Zero => v >= 0.0,
            Low::AboveZero => v > 0.0,
        }
    }

    /// How the expected range reads in a message.
    pub fn describe(self) -> String {
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        if self.max == f64::MAX {
            return "a finite number".to_owned();
        }
        let max = self.max;
        match self.low {
            Low::Symmetric => format!("a number from -{max} to {max}{unit}"),
            Low::Zero => format!("a number from 0 to {max}{unit}"),
            Low::AboveZero => format!("a number > 0, at most {max}{unit}"),
        }
    }
}

/// A value that failed to parse: the label under it and a help line.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Bad {
    pub label: String,
    pub help: Option<String>,
}

impl Bad {
    fn new(label: impl Into<String>, help: Option<String>) -> Bad {
        Bad {
            label: label.into(),
            help,
        }
    }
}

/// Parses a finite number in `bound`.
pub(crate) fn number(text: &str, bound: Bound) -> Result<f64, Bad> {
    let t = text.trim();
    let expected = || Some(format!("expected {}", bound.describe()));
    let v: f64 = t.parse().map_err(|_| {
        Bad::new(
            "not a number",
            Some(format!("expected {}, e.g. `0.5`", bound.describe())),
        )
    })?;
    if v.is_nan() {
        return Err(Bad::new("NaN is not allowed", expected()));
    }
    if v.is_infinite() {
        let what = if t.to_ascii_lowercase().contains("inf") {
            "infinity is not allowed"
        } else {
            "too large: overflows to infinity"
        };
        return Err(Bad::new(what, expected()));
    }
    // A symmetric range is about magnitude: -1e300 is too large too.
    if !bound.above_low(v) && bound.low != Low::Symmetric {
        return Err(Bad::new(format!("{t} is out of range"), expected()));
    }
    if v.abs() > bound.max {
        let unit = if bound.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", bound.unit)
        };
        return Err(Bad::new(
            format!("too large: at most {}{unit}", bound.max),
            expected(),
        ));
    }
    Ok(v)
}

/// A duration as the file writes it: a bare number is milliseconds (SPEC §2), and no
/// duration is longer than [`MAX_DURATION`]. `bare` says whether it had no unit.
pub(crate) fn duration(text: &str) -> Result<(Duration, bool), Bad> {
    let p =
        parse_duration(text, DefaultUnit::Millis).map_err(|e| Bad::new(e.label, Some(e.help)))?;
    if p.duration > MAX_DURATION {
        return Err(Bad::new(
            "too long: at most 24 h",
            Some("periods, thresholds, latencies and timeouts are at most a day (`86400s`)".into()),
        ));
    }
    Ok((p.duration, p.bare))
}

/// `true` / `false` (any case), also `1` / `0`.
pub(crate) fn boolean(text: &str) -> Result<bool, Bad> {
    match text.trim().to_ascii_lowercase().as_str() {
        "true" | "1" => Ok(true),
        "false" | "0" => Ok(false),
        _ => Err(Bad::new(
            "not a boolean",
            Some("write `true` or `false`".into()),
        )),
    }
}

/// A non-negative integer that fits in `u32`.
pub(crate) fn count(text: &str) -> Result<u32, Bad> {
    text.trim().parse().map_err(|_| {
        Bad::new(
            "not a non-negative whole number",
            Some("expected a whole number such as `1` or `3`".into()),
        )
    })
}

/// True for an IP address or a syntactically valid host name (RFC 1123 labels).
pub(crate) fn is_host(text: &str) -> bool {
    if text.parse::<std::net::IpAddr>().is_ok() {
        return true;
    }
    let name = text.strip_suffix('.').unwrap_or(text);
    !name.is_empty()
        && name.len() <= 253
        && name.split('.').all(|label| {
            !label.is_empty()
                && label.len() <= 63
                && !label.starts_with('-')
                && !label.ends_with('-')
                && label.chars().all(|c| c.is_ascii_alphanumeric() || c == '-')
        })
        // An all-numeric dotted name is a mistyped IPv4 address, not a host name.
        && !name.split('.').all(|l| l.chars().all(|c| c.is_ascii_digit()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_respect_their_bounds() {
        assert_eq!(number(" 0.5 ", Bound::UNIT), Ok(0.5));
        assert!(number("1.5", Bound::UNIT).is_err());
        assert!(number("NaN", Bound::FINITE).is_err());
        assert!(number("inf", Bound::FINITE).is_err());
        assert!(number("1e400", Bound::FINITE).is_err());
        assert!(number("0", Bound::FIELD).is_err());
        assert_eq!(number("0", Bound::DISTANCE), Ok(0.0));
        assert!(number("-0.1", Bound::DISTANCE).is_err());
        assert!(number("abc", Bound::FINITE).is_err());
    }

    #[test]
    fn absurd_numbers_are_refused_with_the_limit() {
        let bad = number("1e300", Bound::FIELD).unwrap_err();
        assert_eq!(bad.label, "too large: at most 500 m");
        assert_eq!(
            bad.help.as_deref(),
            Some("expected a number > 0, at most 500 m")
        );
        assert_eq!(number("500", Bound::FIELD), Ok(500.0));
        assert!(number("500.1", Bound::FIELD).is_err());
        assert_eq!(
            number("-100.5", Bound::VELOCITY).unwrap_err().label,
            "too large: at most 100 m/s"
        );
        assert_eq!(number("-100", Bound::VELOCITY), Ok(-100.0));
        assert_eq!(number("1e300", Bound::FINITE), Ok(1e300));
        assert_eq!(
            number("-1", Bound::SPEED).unwrap_err().label,
            "-1 is out of range"
        );
    }

    #[test]
    fn durations_take_milliseconds_or_a_unit_up_to_a_day() {
        assert_eq!(duration("33"), Ok((Duration::from_millis(33), true)));
        assert_eq!(duration("0.03s"), Ok((Duration::from_millis(30), false)));
        assert_eq!(duration("24h"), Ok((MAX_DURATION, false)));
        assert_eq!(duration("25h").unwrap_err().label, "too long: at most 24 h");
        assert_eq!(
            duration("-1").unwrap_err().label,
            "a duration cannot be negative"
        );
        assert_eq!(duration("10m").unwrap_err().label, "`m` is ambiguous");
    }

    #[test]
    fn hosts_are_addresses_or_names() {
        assert!(is_host("127.0.0.1"));
        assert!(is_host("::1"));
        assert!(is_host("comm-server.local"));
        assert!(!is_host("bad_host"));
        assert!(!is_host("300.1.1.1"));
        assert!(!is_host(""));
        assert!(!is_host("-a.b"));
    }
}
