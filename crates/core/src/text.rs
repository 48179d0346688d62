//! Words for people: the one did-you-mean, pluralizer, list shortener, duration parser and
//! human number formats that the loader, the runtime and the command line all use.
//!
//! Kept in one place so that a typo gets the same suggestion whether it was made in a file, on
//! the command line or through the API, and so that `10m` cannot mean one thing in one place
//! and another elsewhere.

use std::time::Duration;

/// The candidate closest to `word`, if one is close enough to be a likely typo.
///
/// Case-insensitive Jaro–Winkler similarity of at least 0.8; `word` itself is never suggested.
pub fn closest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let w = word.to_lowercase();
    candidates
        .into_iter()
        .filter(|c| *c != word)
        .map(|c| (c, strsim::jaro_winkler(&w, &c.to_lowercase())))
        .filter(|(_, score)| *score >= 0.8)
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(c, _)| c)
}

/// A help line: "did you mean `x`?" for a close candidate, otherwise the known ones
/// ("known robots: `a`, `b`, `c`", shortened when long), or "there are no robots".
///
/// `noun` is singular ("robot"); it is pluralized here.
pub fn did_you_mean<'a>(
    word: &str,
    known: impl IntoIterator<Item = &'a str> + Clone,
    noun: &str,
) -> String {
    match closest(word, known.clone()) {
        Some(s) => format!("did you mean `{s}`?"),
        None => {
            let all: Vec<&str> = known.into_iter().collect();
            if all.is_empty() {
                format!("there are no {}", plural_noun(noun))
            } else {
                format!(
                    "known {}: {}",
                    plural_noun(noun),
                    list(all.iter().map(|k| format!("`{k}`")), 8)
                )
            }
        }
    }
}

/// "1 robot", "3 robots", "0 robots".
pub fn plural(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {}", plural_noun(noun))
    }
}

/// The plural of one of our nouns ("robot" → "robots", "entity" → "entities").
pub fn plural_noun(noun: &str) -> String {
    if let Some(stem) = noun.strip_suffix('y') {
        if !stem.ends_with(['a', 'e', 'o', 'u']) {
            return format!("{stem}ies");
        }
    }
    if noun.ends_with('s') || noun.ends_with("sh") || noun.ends_with("ch") || noun.ends_with('x') {
        return format!("{noun}es");
    }
    format!("{noun}s")
}

/// Items joined with ", "; more than `max` of them are shortened to the first `max - 1`, an
/// ellipsis and the last one: `r0, r1, r2, … r4999`.
pub fn list<I>(items: I, max: usize) -> String
where
    I: IntoIterator,
    I::Item: std::fmt::Display,
{
    let max = max.max(2);
    let mut shown: Vec<String> = Vec::new();
    let mut last = None;
    let mut n = 0usize;
    for item in items {
        n += 1;
        if shown.len() < max - 1 {
            shown.push(item.to_string());
        } else {
            last = Some(item.to_string());
        }
    }
    if let Some(last) = last {
        if n == max {
            shown.push(last);
        } else {
            return format!("{}, … {last}", shown.join(", "));
        }
    }
    shown.join(", ")
}

/// The unit a bare number means where a duration is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DefaultUnit {
    /// Milliseconds: the application file's `period`, `checkThreshold`, `latency` (SPEC §2).
    Millis,
    /// Seconds: the command line's `--for`.
    Seconds,
}

/// Why a duration did not parse: a short label and a help line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DurationError {
    /// What is wrong, in a few words ("a duration cannot be negative").
    pub label: String,
    /// How to write it instead.
    pub help: String,
}

/// A parsed duration, and whether it was written as a bare number (no unit).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParsedDuration {
    /// The duration.
    pub duration: Duration,
    /// True when no unit was written, so `default` decided what it means.
    pub bare: bool,
}

/// Parses a duration: a non-negative number, optionally in exponent form, then optionally a
/// unit — `us` (or `µs`), `ms`, `s`, `min` or `h`. A bare number is in `default` units.
///
/// `m` is refused rather than guessed: it reads as minutes to some and metres or milliseconds
/// to others. Negative, non-finite and unrepresentable durations are refused.
pub fn parse_duration(text: &str, default: DefaultUnit) -> Result<ParsedDuration, DurationError> {
    let t = text.trim();
    let help = || match default {
        DefaultUnit::Millis => "a duration is a number of milliseconds, optionally with a unit \
                                (us, ms, s, min, h): `33`, `33ms`, `0.033s`, `33000us`"
            .to_owned(),
        DefaultUnit::Seconds => "a duration is a number of seconds, optionally with a unit \
                                 (us, ms, s, min, h): `20`, `20s`, `1500ms`, `10min`"
            .to_owned(),
    };
    let bad = |label: &str| DurationError {
        label: label.to_owned(),
        help: help(),
    };
    // The unit is the alphabetic tail; an exponent's `e` is part of the number (`1.5e3ms`).
    let split = t
        .char_indices()
        .rev()
        .take_while(|(_, c)| c.is_alphabetic())
        .last()
        .map(|(i, _)| i)
        .unwrap_or(t.len());
    let (number, unit) = t.split_at(split);
    if number.trim().is_empty() {
        let label = match t.parse::<f64>() {
            Ok(v) if !v.is_finite() => "not a finite duration",
            _ => "not a duration",
        };
        return Err(bad(label));
    }
    let number = number.trim_end();
    let scale = match unit {
        "" => match default {
            DefaultUnit::Millis => 1e-3,
            DefaultUnit::Seconds => 1.0,
        },
        "us" | "µs" => 1e-6,
        "ms" => 1e-3,
        "s" => 1.0,
        "min" => 60.0,
        "h" => 3600.0,
        "m" => {
            return Err(DurationError {
                label: "`m` is ambiguous".to_owned(),
                help: format!(
                    "write `{number}min` for minutes, `{number}ms` for milliseconds or `{number}s` for seconds"
                ),
            })
        }
        _ => return Err(bad(&format!("unknown unit `{unit}`"))),
    };
    if number.starts_with('-') {
        return Err(bad("a duration cannot be negative"));
    }
    let v: f64 = number.parse().map_err(|_| bad("not a duration"))?;
    if !v.is_finite() {
        return Err(bad("not a finite duration"));
    }
    if v < 0.0 {
        return Err(bad("a duration cannot be negative"));
    }
    let duration = Duration::try_from_secs_f64(v * scale).map_err(|_| bad("duration too large"))?;
    Ok(ParsedDuration {
        duration,
        bare: unit.is_empty(),
    })
}

/// A duration the way a person writes it: `16 ms`, `1.5 s`, `250 µs`, `12 min 30 s`, with at
/// most four significant digits and no binary noise (`0.03 ms`, never `0.030000000000000002 ms`).
pub fn human_duration(d: Duration) -> String {
    let s = d.as_secs_f64();
    if d.is_zero() {
        "0 s".to_owned()
    } else if s < 1e-6 {
        format!("{} ns", d.as_nanos())
    } else if s < 1e-3 {
        format!("{} µs", significant(s * 1e6, 4))
    } else if s < 1.0 {
        format!("{} ms", significant(s * 1e3, 4))
    } else if s < 120.0 {
        format!("{} s", significant(s, 4))
    } else if s < 7200.0 {
        let m = (s / 60.0).floor();
        let rest = (s - m * 60.0).round();
        if rest == 0.0 {
            format!("{m} min")
        } else {
            format!("{m} min {rest} s")
        }
    } else {
        format!("{} h", significant(s / 3600.0, 4))
    }
}

/// `x` rounded to `digits` significant digits and printed without trailing zeros; values that
/// round to zero print as `0` (never `-0` or `0.000001`).
pub fn significant(x: f64, digits: u32) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".to_owned();
    }
    let magnitude = x.abs().log10().floor() as i32;
    let decimals = (digits as i32 - 1 - magnitude).max(0) as usize;
    without_noise(format!("{x:.decimals$}"))
}

/// `x` for a message about a value someone gave: six significant digits, and in exponent form
/// outside 0.0001 to 1,000,000, so that `1e308` prints as `1e308`, not as 309 digits.
pub fn short(x: f64) -> String {
    let a = x.abs();
    if !x.is_finite() || x == 0.0 || (1e-4..1e6).contains(&a) {
        return significant(x, 6);
    }
    let s = format!("{x:.5e}");
    match s.split_once('e') {
        Some((mantissa, exponent)) => format!("{}e{exponent}", without_noise(mantissa.into())),
        None => s,
    }
}

/// `text` in at most `max` characters: when longer, its start and its end around an ellipsis,
/// the end a third of what is kept, because ids often differ only there (`robot-12`,
/// `robot-13`). The one shortener of the binary's terminal output and its plots' labels.
pub fn shorten(text: &str, max: usize) -> std::borrow::Cow<'_, str> {
    let n = text.chars().count();
    if n <= max {
        return std::borrow::Cow::Borrowed(text);
    }
    let keep = max.max(1) - 1;
    let tail = keep / 3;
    let head_end = text.char_indices().nth(keep - tail).map_or(0, |(i, _)| i);
    let tail_start = text
        .char_indices()
        .nth(n - tail)
        .map_or(text.len(), |(i, _)| i);
    std::borrow::Cow::Owned(format!("{}…{}", &text[..head_end], &text[tail_start..]))
}

/// `x` with at most `decimals` decimals, trailing zeros dropped, and anything that rounds to
/// zero printed as `0`: for wheel speeds and poses, where `0.000001` is noise.
pub fn fixed(x: f64, decimals: usize) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    without_noise(format!("{x:.decimals$}"))
}

/// A formatted decimal without trailing zeros, and `0` for a negative zero.
fn without_noise(s: String) -> String {
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    };
    if s == "-0" {
        "0".to_owned()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggestions_find_typos_only() {
        let ids = ["idRobot1", "idBall", "vision"];
        assert_eq!(closest("idRobot3", ids), Some("idRobot1"));
        assert_eq!(closest("visoin", ids), Some("vision"));
        assert_eq!(closest("zzz", ids), None);
        assert_eq!(closest("vision", ids), None);
    }

    #[test]
    fn did_you_mean_lists_the_known_ones_when_nothing_is_close() {
        assert_eq!(
            did_you_mean("strikr", ["striker", "keeper"], "robot"),
            "did you mean `striker`?"
        );
        assert_eq!(
            did_you_mean("zzz", ["striker", "keeper"], "robot"),
            "known robots: `striker`, `keeper`"
        );
        assert_eq!(did_you_mean("zzz", [], "entity"), "there are no entities");
        let many: Vec<String> = (0..5000).map(|i| format!("r{i}")).collect();
        let text = did_you_mean("zzz", many.iter().map(String::as_str), "robot");
        assert_eq!(
            text,
            "known robots: `r0`, `r1`, `r2`, `r3`, `r4`, `r5`, `r6`, … `r4999`"
        );
    }

    #[test]
    fn plurals() {
        assert_eq!(plural(1, "robot"), "1 robot");
        assert_eq!(plural(0, "robot"), "0 robots");
        assert_eq!(plural(3, "entity"), "3 entities");
        assert_eq!(plural(2, "key"), "2 keys");
        assert_eq!(plural(2, "class"), "2 classes");
    }

    #[test]
    fn lists_shorten() {
        assert_eq!(list(["a", "b", "c"], 3), "a, b, c");
        assert_eq!(list(["a", "b", "c", "d"], 3), "a, b, … d");
        assert_eq!(list(Vec::<&str>::new(), 3), "");
    }

    fn ms(text: &str) -> Result<(Duration, bool), DurationError> {
        parse_duration(text, DefaultUnit::Millis).map(|p| (p.duration, p.bare))
    }

    fn secs(text: &str) -> Result<Duration, DurationError> {
        parse_duration(text, DefaultUnit::Seconds).map(|p| p.duration)
    }

    #[test]
    fn durations_in_the_file_default_to_milliseconds() {
        assert_eq!(ms("33"), Ok((Duration::from_millis(33), true)));
        assert_eq!(ms("33ms"), Ok((Duration::from_millis(33), false)));
        assert_eq!(ms("0.03s"), Ok((Duration::from_millis(30), false)));
        assert_eq!(ms("30000us"), Ok((Duration::from_millis(30), false)));
        assert_eq!(ms("30000µs"), Ok((Duration::from_millis(30), false)));
        assert_eq!(ms("0.03"), Ok((Duration::from_micros(30), true)));
        assert_eq!(ms(" 16 ms "), Ok((Duration::from_millis(16), false)));
        assert!(ms("-1").is_err());
        assert!(ms("NaN").is_err());
        assert!(ms("inf").is_err());
        assert!(ms("1e300s").is_err());
        assert!(ms("fast").is_err());
        assert!(ms("").is_err());
    }

    #[test]
    fn durations_on_the_command_line_default_to_seconds() {
        assert_eq!(secs("20"), Ok(Duration::from_secs(20)));
        assert_eq!(secs("20s"), Ok(Duration::from_secs(20)));
        assert_eq!(secs("1500ms"), Ok(Duration::from_millis(1500)));
        assert_eq!(secs("250us"), Ok(Duration::from_micros(250)));
        assert_eq!(secs("10min"), Ok(Duration::from_secs(600)));
        assert_eq!(secs("2h"), Ok(Duration::from_secs(7200)));
        assert_eq!(secs("1.5e3ms"), Ok(Duration::from_millis(1500)));
        assert_eq!(secs("1e2"), Ok(Duration::from_secs(100)));
        assert_eq!(secs("2E1s"), Ok(Duration::from_secs(20)));
    }

    #[test]
    fn ambiguous_negative_and_unknown_durations_are_refused() {
        let m = secs("10m").unwrap_err();
        assert!(m.help.contains("10min"), "{m:?}");
        assert!(m.help.contains("10ms"), "{m:?}");
        let neg = secs("-5s").unwrap_err();
        assert_eq!(neg.label, "a duration cannot be negative");
        let unknown = secs("5 fortnights").unwrap_err();
        assert_eq!(unknown.label, "unknown unit `fortnights`");
        assert!(secs("s").is_err());
    }

    #[test]
    fn durations_read_like_a_person_wrote_them() {
        assert_eq!(human_duration(Duration::from_nanos(30_000)), "30 µs");
        assert_eq!(
            human_duration(Duration::from_secs_f64(0.000_030_000_000_000_002)),
            "30 µs"
        );
        assert_eq!(human_duration(Duration::from_millis(16)), "16 ms");
        assert_eq!(human_duration(Duration::from_micros(1500)), "1.5 ms");
        assert_eq!(human_duration(Duration::from_millis(20_000)), "20 s");
        assert_eq!(human_duration(Duration::from_millis(1234)), "1.234 s");
        assert_eq!(human_duration(Duration::from_secs(600)), "10 min");
        assert_eq!(human_duration(Duration::from_secs(750)), "12 min 30 s");
        assert_eq!(human_duration(Duration::from_secs(10_800)), "3 h");
        assert_eq!(human_duration(Duration::ZERO), "0 s");
        assert_eq!(human_duration(Duration::from_nanos(5)), "5 ns");
    }

    #[test]
    fn numbers_drop_noise() {
        assert_eq!(significant(0.030000000000000002, 4), "0.03");
        assert_eq!(significant(28.867513, 4), "28.87");
        assert_eq!(significant(-1.0e-12, 4), "-0.000000000001");
        assert_eq!(fixed(0.000001, 2), "0");
        assert_eq!(fixed(-0.000001, 2), "0");
        assert_eq!(fixed(28.867513, 2), "28.87");
        assert_eq!(fixed(-28.8, 2), "-28.8");
        assert_eq!(fixed(3.0, 2), "3");
    }

    #[test]
    fn given_values_print_short_however_large() {
        assert_eq!(short(1e308), "1e308");
        assert_eq!(short(-1.5e7), "-1.5e7");
        assert_eq!(short(f64::MAX), "1.79769e308");
        assert_eq!(short(2.5e-7), "2.5e-7");
        assert_eq!(short(3.98), "3.98");
        assert_eq!(short(-123456.7), "-123457");
        assert_eq!(short(0.0), "0");
        assert_eq!(short(f64::INFINITY), "inf");
    }
}
