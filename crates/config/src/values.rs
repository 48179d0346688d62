//! Parsing of attribute and text values: numbers with ranges, durations, booleans, host names,
//! and the did-you-mean that every "unknown name" error uses.
//!
//! These are small pure functions returning a message on failure; the element reader attaches
//! the location.

use std::time::Duration;

/// The range a number must fall in, with the words that describe it to a user.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Bound {
    /// Any finite number.
    Finite,
    /// ≥ 0.
    NonNegative,
    /// > 0.
    Positive,
    /// In [0, 1].
    Unit,
}

impl Bound {
    fn accepts(self, v: f64) -> bool {
        match self {
            Bound::Finite => true,
            Bound::NonNegative => v >= 0.0,
            Bound::Positive => v > 0.0,
            Bound::Unit => (0.0..=1.0).contains(&v),
        }
    }

    /// How the expected range reads in a message.
    pub fn describe(self) -> &'static str {
        match self {
            Bound::Finite => "a finite number",
            Bound::NonNegative => "a number >= 0",
            Bound::Positive => "a number > 0",
            Bound::Unit => "a number in [0, 1]",
        }
    }
}

/// A number that failed to parse: the label under it and a help line.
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
    let v: f64 = t.parse().map_err(|_| {
        Bad::new(
            "not a number",
            Some(format!("expected {}, e.g. `0.5`", bound.describe())),
        )
    })?;
    if v.is_nan() {
        return Err(Bad::new(
            "NaN is not allowed",
            Some(format!("expected {}", bound.describe())),
        ));
    }
    if v.is_infinite() {
        let what = if t.to_ascii_lowercase().contains("inf") {
            "infinity is not allowed"
        } else {
            "too large: overflows to infinity"
        };
        return Err(Bad::new(
            what,
            Some(format!("expected {}", bound.describe())),
        ));
    }
    if !bound.accepts(v) {
        return Err(Bad::new(
            format!("{v} is out of range"),
            Some(format!("expected {}", bound.describe())),
        ));
    }
    Ok(v)
}

/// A parsed duration and whether it was a bare number (milliseconds by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ParsedDuration {
    pub duration: Duration,
    pub bare: bool,
}

/// Parses `33`, `33ms`, `0.033s` or `33000us` (a bare number is milliseconds).
pub(crate) fn duration(text: &str) -> Result<ParsedDuration, Bad> {
    let t = text.trim();
    let (num, scale, bare) = if let Some(n) = t.strip_suffix("ms") {
        (n, 1e-3, false)
    } else if let Some(n) = t.strip_suffix("us").or_else(|| t.strip_suffix("µs")) {
        (n, 1e-6, false)
    } else if let Some(n) = t.strip_suffix('s') {
        (n, 1.0, false)
    } else {
        (t, 1e-3, true)
    };
    let help = || {
        Some("a duration is a number of milliseconds, optionally with a unit: `33`, `33ms`, `0.033s`, `33000us`".to_owned())
    };
    let v: f64 = num
        .trim_end()
        .parse()
        .map_err(|_| Bad::new("not a duration", help()))?;
    if !v.is_finite() {
        return Err(Bad::new("not a finite duration", help()));
    }
    if v < 0.0 {
        return Err(Bad::new("a duration cannot be negative", help()));
    }
    let duration = Duration::try_from_secs_f64(v * scale)
        .map_err(|_| Bad::new("duration too large", help()))?;
    Ok(ParsedDuration { duration, bare })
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

/// The candidate closest to `word`, if one is close enough to be a likely typo.
pub(crate) fn suggest<'a>(
    word: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let w = word.to_lowercase();
    candidates
        .into_iter()
        .filter(|c| *c != word)
        .map(|c| (c, strsim::jaro_winkler(&w, &c.to_lowercase())))
        .filter(|(_, score)| *score >= 0.8)
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(c, _)| c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_respect_their_bounds() {
        assert_eq!(number(" 0.5 ", Bound::Unit), Ok(0.5));
        assert!(number("1.5", Bound::Unit).is_err());
        assert!(number("NaN", Bound::Finite).is_err());
        assert!(number("inf", Bound::Finite).is_err());
        assert!(number("1e400", Bound::Finite).is_err());
        assert!(number("0", Bound::Positive).is_err());
        assert_eq!(number("0", Bound::NonNegative), Ok(0.0));
        assert!(number("-0.1", Bound::NonNegative).is_err());
        assert!(number("abc", Bound::Finite).is_err());
    }

    #[test]
    fn durations_take_milliseconds_or_a_unit() {
        let d = |s| duration(s).map(|p| (p.duration, p.bare));
        assert_eq!(d("33"), Ok((Duration::from_millis(33), true)));
        assert_eq!(d("33ms"), Ok((Duration::from_millis(33), false)));
        assert_eq!(d("0.03s"), Ok((Duration::from_millis(30), false)));
        assert_eq!(d("30000us"), Ok((Duration::from_millis(30), false)));
        assert_eq!(d("0.03"), Ok((Duration::from_micros(30), true)));
        assert!(duration("-1").is_err());
        assert!(duration("NaN").is_err());
        assert!(duration("inf").is_err());
        assert!(duration("1e300s").is_err());
        assert!(duration("fast").is_err());
        assert!(duration("").is_err());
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

    #[test]
    fn suggestions_find_typos_only() {
        let ids = ["idRobot1", "idBall", "vision"];
        assert_eq!(suggest("idRobot3", ids), Some("idRobot1"));
        assert_eq!(suggest("visoin", ids), Some("vision"));
        assert_eq!(suggest("zzz", ids), None);
    }
}
