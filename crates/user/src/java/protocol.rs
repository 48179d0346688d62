//! The JavaStrategy line protocol (docs/protocols.md): pure encoding and decoding, no I/O.
//!
//! One line per message, tokens separated by single spaces. Numbers are Rust's shortest
//! round-trip form one way and Java's `Double.toString` the other, both of which the other side
//! parses exactly; ids are percent-escaped so that one is always one token.

use std::fmt::Write as _;

use easyrobots_core::geometry::{Pose, Twist};

/// The protocol version the host announces in its hello line (`H 1`).
pub const VERSION: u32 = 1;

/// The longest line either side may send, bytes: far above 12 robots' replies (about 1 KiB) and
/// a stack trace, and a bound on what a child writing without newlines can make us buffer.
pub const MAX_LINE: usize = 1 << 20;

/// Appends `id` with the bytes that would split or end a token escaped as `%XX`: controls,
/// space, `%` and DEL. Every other byte (UTF-8 included) is kept, so XML ids stay readable.
pub fn escape(id: &str, out: &mut String) {
    for c in id.chars() {
        if c <= ' ' || c == '%' || c == '\x7f' {
            let _ = write!(out, "%{:02X}", c as u32);
        } else {
            out.push(c);
        }
    }
}

/// `id` escaped, as a new string.
pub fn escaped(id: &str) -> String {
    let mut s = String::with_capacity(id.len());
    escape(id, &mut s);
    s
}

/// The text of an escaped token, or `None` when an escape is malformed.
pub fn unescape(token: &str) -> Option<String> {
    if !token.contains('%') {
        return Some(token.to_owned());
    }
    let bytes = token.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = token.get(i + 1..i + 3)?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// Appends a number so that Java's `Double.parseDouble` reads back exactly the same value:
/// Rust's shortest round-trip digits, and Java's spelling of the non-finite values.
pub fn number(x: f64, out: &mut String) {
    if x.is_finite() {
        let _ = write!(out, "{x:?}");
    } else if x.is_nan() {
        out.push_str("NaN");
    } else if x > 0.0 {
        out.push_str("Infinity");
    } else {
        out.push_str("-Infinity");
    }
}

/// Writes the `T` line of one tick (with its newline) into `out`, which is cleared first:
/// `T <seq> <n>` then, per entity, `<id> <x> <y> <θ> <vx> <vy> <ω>`. Ids are given escaped.
pub fn tick_line<'a>(
    seq: u64,
    entities: impl ExactSizeIterator<Item = (&'a str, Pose, Twist)>,
    out: &mut String,
) {
    out.clear();
    let _ = write!(out, "T {seq} {}", entities.len());
    for (id, p, t) in entities {
        out.push(' ');
        out.push_str(id);
        for x in [p.x, p.y, p.theta, t.vx, t.vy, t.omega] {
            out.push(' ');
            number(x, out);
        }
    }
    out.push('\n');
}

/// Checks the host's first line. `Ok` for `H 1`; otherwise what went wrong, in words.
pub fn hello(line: &str) -> Result<(), HelloError> {
    let mut t = line.split(' ');
    match (t.next(), t.next(), t.next()) {
        (Some("H"), Some(v), None) => match v.parse::<u32>() {
            Ok(VERSION) => Ok(()),
            Ok(other) => Err(HelloError::Version(other)),
            Err(_) => Err(HelloError::Garbage(excerpt(line))),
        },
        (Some("E"), Some(_), Some(_)) => {
            let message = line.splitn(3, ' ').nth(2).unwrap_or_default();
            Err(HelloError::Failed(
                unescape(message).unwrap_or_else(|| message.to_owned()),
            ))
        }
        _ => Err(HelloError::Garbage(excerpt(line))),
    }
}

/// What the first line said instead of a hello.
#[derive(Debug, Clone, PartialEq)]
pub enum HelloError {
    /// `E 0 <text>`: the host could not load or construct the class.
    Failed(String),
    /// A hello with another protocol version.
    Version(u32),
    /// Not a protocol line (the excerpt).
    Garbage(String),
}

/// What a reply line said instead of this tick's speeds.
#[derive(Debug, Clone, PartialEq)]
pub enum ReplyError {
    /// `E <seq> <text>`: getSpeeds threw, or returned something that is not speeds.
    Threw(String),
    /// A speed for an id that is not one of the controlled robots (the id).
    NotControlled(String),
    /// A speed that is NaN or infinite: the id and the three numbers as written.
    NotFinite(String, [String; 3]),
    /// Not the reply to this tick: why, and an excerpt of the line.
    Garbage(&'static str, String),
}

/// Reads the reply to tick `seq` into `speeds`, one slot per controlled robot, the robots given
/// by their escaped ids in `controlled`. Slots of robots the reply leaves out stay `None`.
pub fn reply(
    line: &str,
    seq: u64,
    controlled: &[String],
    speeds: &mut [Option<Twist>],
) -> Result<(), ReplyError> {
    let garbage = |why| ReplyError::Garbage(why, excerpt(line));
    speeds.iter_mut().for_each(|s| *s = None);
    let mut t = line.split(' ');
    let kind = t.next();
    let line_seq = t.next().and_then(|s| s.parse::<u64>().ok());
    if line_seq != Some(seq) {
        return Err(match kind {
            Some("S" | "E") => garbage("it is not the reply to this tick (wrong sequence number)"),
            _ => garbage("it is not a reply (`S` or `E`)"),
        });
    }
    match kind {
        Some("E") => {
            let message = t.next().unwrap_or_default();
            return Err(ReplyError::Threw(
                unescape(message).unwrap_or_else(|| message.to_owned()),
            ));
        }
        Some("S") => {}
        _ => return Err(garbage("it is not a reply (`S` or `E`)")),
    }
    let n: usize = t
        .next()
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| garbage("the number of speeds is missing"))?;
    for _ in 0..n {
        let id = t
            .next()
            .ok_or_else(|| garbage("it has fewer speeds than it says"))?;
        let mut v = [0.0f64; 3];
        let mut text: [&str; 3] = [""; 3];
        for (x, s) in v.iter_mut().zip(&mut text) {
            *s = t
                .next()
                .ok_or_else(|| garbage("a speed has fewer than 3 numbers"))?;
            *x = s.parse().map_err(|_| garbage("a speed is not a number"))?;
        }
        let Some(slot) = controlled.iter().position(|c| c == id) else {
            return Err(ReplyError::NotControlled(
                unescape(id).unwrap_or_else(|| id.to_owned()),
            ));
        };
        if v.iter().any(|x| !x.is_finite()) {
            return Err(ReplyError::NotFinite(
                unescape(id).unwrap_or_else(|| id.to_owned()),
                text.map(str::to_owned),
            ));
        }
        if speeds[slot].is_some() {
            return Err(garbage("it gives one robot two speeds"));
        }
        speeds[slot] = Some(Twist::new(v[0], v[1], v[2]));
    }
    if t.next().is_some() {
        return Err(garbage("it has more speeds than it says"));
    }
    Ok(())
}

/// The start of a line, for an error message: at most 80 characters, controls shown escaped.
pub fn excerpt(line: &str) -> String {
    let mut s: String = line.chars().take(80).flat_map(char::escape_debug).collect();
    if line.chars().nth(80).is_some() {
        s.push('…');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_round_trip_through_escapes() {
        for id in ["robot1", "a b", "50%", "tab\there", "ñandú", "", "%41"] {
            assert_eq!(unescape(&escaped(id)).as_deref(), Some(id), "{id:?}");
            assert!(!escaped(id).contains([' ', '\n', '\t']));
        }
        assert_eq!(escaped("a b%"), "a%20b%25");
        assert_eq!(unescape("%4"), None);
        assert_eq!(unescape("%zz"), None);
        assert_eq!(unescape("%FF"), None, "not UTF-8");
    }

    #[test]
    fn numbers_use_the_spelling_java_reads_back() {
        let mut s = String::new();
        for x in [
            0.1,
            -0.0,
            1e-300,
            1e21,
            f64::NAN,
            f64::INFINITY,
            -f64::INFINITY,
        ] {
            number(x, &mut s);
            s.push(' ');
        }
        assert_eq!(s, "0.1 -0.0 1e-300 1e21 NaN Infinity -Infinity ");
        // Java's Double.toString spellings parse back in Rust.
        assert_eq!("1.0E-5".parse::<f64>(), Ok(1e-5));
        assert!("Infinity".parse::<f64>().unwrap().is_infinite());
    }

    #[test]
    fn a_tick_line_lists_each_entity_once() {
        let mut s = String::from("left over");
        let e = [
            (
                "r%201",
                Pose::new(1.0, 2.0, 0.5),
                Twist::new(0.25, 0.0, -1.0),
            ),
            ("ball", Pose::new(-3.0, 0.0, 0.0), Twist::ZERO),
        ];
        tick_line(7, e.into_iter(), &mut s);
        assert_eq!(
            s,
            "T 7 2 r%201 1.0 2.0 0.5 0.25 0.0 -1.0 ball -3.0 0.0 0.0 0.0 0.0 0.0\n"
        );
    }

    #[test]
    fn replies_fill_the_slots_of_the_robots_they_name() {
        let ids = ["a".to_owned(), "b%20c".to_owned()];
        let mut v = [None; 2];
        reply("S 3 1 b%20c 0.5 -1.0E-5 0.0", 3, &ids, &mut v).unwrap();
        assert_eq!(v, [None, Some(Twist::new(0.5, -1e-5, 0.0))]);
        reply("S 4 0", 4, &ids, &mut v).unwrap();
        assert_eq!(v, [None, None]);
    }

    #[test]
    fn bad_replies_say_what_is_wrong() {
        let ids = ["a".to_owned()];
        let mut v = [None; 1];
        let mut r = |line| reply(line, 5, &ids, &mut v);
        assert_eq!(
            r("E 5 java.lang.ArithmeticException:%20/%20by%20zero"),
            Err(ReplyError::Threw(
                "java.lang.ArithmeticException: / by zero".into()
            ))
        );
        assert_eq!(
            r("S 5 1 z 0.0 0.0 0.0"),
            Err(ReplyError::NotControlled("z".into()))
        );
        assert_eq!(
            r("S 5 1 a NaN 0.0 Infinity"),
            Err(ReplyError::NotFinite(
                "a".into(),
                ["NaN".into(), "0.0".into(), "Infinity".into()]
            ))
        );
        let why = |line| match reply(line, 5, &["a".to_owned()], &mut [None]) {
            Err(ReplyError::Garbage(why, _)) => why,
            other => panic!("{line:?}: {other:?}"),
        };
        assert_eq!(why("hello"), "it is not a reply (`S` or `E`)");
        assert_eq!(
            why("S 4 0"),
            "it is not the reply to this tick (wrong sequence number)"
        );
        assert_eq!(why("S 5"), "the number of speeds is missing");
        assert_eq!(
            why("S 5 2 a 0.0 0.0 0.0"),
            "it has fewer speeds than it says"
        );
        assert_eq!(why("S 5 1 a 0.0 0.0"), "a speed has fewer than 3 numbers");
        assert_eq!(why("S 5 1 a 0.0 x 0.0"), "a speed is not a number");
        assert_eq!(why("S 5 0 a"), "it has more speeds than it says");
        assert_eq!(
            why("S 5 2 a 0.0 0.0 0.0 a 1.0 0.0 0.0"),
            "it gives one robot two speeds"
        );
    }

    #[test]
    fn hellos() {
        assert_eq!(hello("H 1"), Ok(()));
        assert_eq!(hello("H 2"), Err(HelloError::Version(2)));
        assert_eq!(
            hello("E 0 no%20class"),
            Err(HelloError::Failed("no class".into()))
        );
        assert_eq!(hello("Hi"), Err(HelloError::Garbage("Hi".into())));
        let long = "x".repeat(100);
        assert_eq!(excerpt(&long).chars().count(), 81);
    }
}
