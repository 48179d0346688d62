//! Lua 5.4's patterns (`string.find`, `match`, `gmatch`, `gsub`), matched here rather than by
//! the interpreter's C code, so that matching is metered.
//!
//! Lua's own matcher runs inside one C call, where the instruction hook that enforces a
//! script's `budget` never fires: `("a?"):rep(40)..("a"):rep(40)` against forty `a`s
//! backtracks for longer than the universe has, and nothing could stop it. This is the same
//! algorithm (lstrlib.c's `match`, `max_expand`, `min_expand`, …, with the same rules and
//! error messages), but every step — each call of `match` and each character an expansion or
//! a balance scan looks at — is counted, and every [`STEP`] steps the [`Meter`] is asked
//! whether to go on. A step costs the script one instruction of its budget.
//!
//! Positions are byte offsets into the subject, as in Lua; the functions in `mod.rs` turn them
//! into Lua's 1-based indices.

/// Steps between two looks at the meter.
pub const STEP: u64 = 1_000;

/// Lua's limit on captures in one pattern.
const MAX_CAPTURES: usize = 32;

/// Lua's limit on the recursion of `match` (MAXCCALLS): "pattern too complex" past it.
const MAX_DEPTH: usize = 200;

const ESC: u8 = b'%';
const SPECIALS: &[u8] = b"^$*+?.([%-";

/// Asked every [`STEP`] steps, with the steps done since it was last asked: `false` stops the
/// match.
pub type Meter<'m> = &'m mut dyn FnMut(u64) -> bool;

/// Why a match did not finish.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Error {
    /// The pattern is not one (Lua's words: "malformed pattern (missing ']')").
    Pattern(String),
    /// The meter said stop.
    Stopped,
}

/// A capture: where it starts and how long it is, or a position capture `()`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Capture {
    /// Bytes `start..start + len` of the subject.
    Text {
        /// Its first byte.
        start: usize,
        /// Its length.
        len: usize,
    },
    /// A position capture: the byte offset it stood at.
    Position(usize),
}

#[derive(Debug, Clone, Copy)]
enum Slot {
    Unfinished(usize),
    Closed(Capture),
}

/// One match's state: lstrlib.c's `MatchState`.
pub struct Matcher<'a, 'm> {
    src: &'a [u8],
    pat: &'a [u8],
    depth: usize,
    captures: Vec<Slot>,
    steps: u64,
    meter: Meter<'m>,
}

impl<'a, 'm> Matcher<'a, 'm> {
    /// A matcher of `pat` (without a leading `^`: the caller handles anchors) in `src`.
    pub fn new(src: &'a [u8], pat: &'a [u8], meter: Meter<'m>) -> Self {
        Matcher {
            src,
            pat,
            depth: MAX_DEPTH,
            captures: Vec::new(),
            steps: 0,
            meter,
        }
    }

    /// The pattern's byte at `i`, or 0 past its end (Lua's strings end with a NUL, which its
    /// matcher reads there).
    fn p(&self, i: usize) -> u8 {
        self.pat.get(i).copied().unwrap_or(0)
    }

    fn step(&mut self) -> Result<(), Error> {
        self.steps += 1;
        if self.steps >= STEP {
            let n = std::mem::take(&mut self.steps);
            if !(self.meter)(n) {
                return Err(Error::Stopped);
            }
        }
        Ok(())
    }

    /// Hands the meter the steps not yet counted (a match that ends between two looks).
    pub fn settle(&mut self) -> Result<(), Error> {
        let n = std::mem::take(&mut self.steps);
        if n > 0 && !(self.meter)(n) {
            return Err(Error::Stopped);
        }
        Ok(())
    }

    /// Matches the pattern at `s`: the end of the match, if it matches there. Captures are
    /// those of the last call.
    pub fn at(&mut self, s: usize) -> Result<Option<usize>, Error> {
        self.captures.clear();
        self.depth = MAX_DEPTH;
        self.matches(s, 0)
    }

    /// How many captures the last match made (0: the pattern has none).
    pub fn level(&self) -> usize {
        self.captures.len()
    }

    /// The captures of the last match, `whole` (the match itself) when the pattern has none.
    pub fn captures(&self, whole: (usize, usize)) -> Result<Vec<Capture>, Error> {
        if self.captures.is_empty() {
            return Ok(vec![Capture::Text {
                start: whole.0,
                len: whole.1 - whole.0,
            }]);
        }
        self.captures
            .iter()
            .map(|c| match c {
                Slot::Closed(c) => Ok(*c),
                Slot::Unfinished(_) => Err(malformed("unfinished capture")),
            })
            .collect()
    }

    /// Capture `i` (0-based) of the last match, or the whole match for 0 when there are none.
    pub fn capture(&self, i: usize, whole: (usize, usize)) -> Result<Capture, Error> {
        if i >= self.captures.len() {
            if i != 0 {
                return Err(malformed(&format!("invalid capture index %{}", i + 1)));
            }
            return Ok(Capture::Text {
                start: whole.0,
                len: whole.1 - whole.0,
            });
        }
        match self.captures[i] {
            Slot::Closed(c) => Ok(c),
            Slot::Unfinished(_) => Err(malformed("unfinished capture")),
        }
    }

    fn class_end(&mut self, p: usize) -> Result<usize, Error> {
        let end = self.class_end_of(p)?;
        self.steps += (end - p) as u64 / 8;
        Ok(end)
    }

    fn class_end_of(&self, mut p: usize) -> Result<usize, Error> {
        let c = self.p(p);
        p += 1;
        match c {
            ESC => {
                if p >= self.pat.len() {
                    return Err(malformed("malformed pattern (ends with '%')"));
                }
                Ok(p + 1)
            }
            b'[' => {
                if self.p(p) == b'^' {
                    p += 1;
                }
                // Look for the ']'; the first character of the set is never its end.
                loop {
                    if p >= self.pat.len() {
                        return Err(malformed("malformed pattern (missing ']')"));
                    }
                    let c = self.p(p);
                    p += 1;
                    if c == ESC && p < self.pat.len() {
                        p += 1;
                    }
                    if self.p(p) == b']' {
                        break;
                    }
                }
                Ok(p + 1)
            }
            _ => Ok(p),
        }
    }

    /// Whether `c` is in the set `[...]` that starts at `p` and ends (its `]`) at `ec`.
    fn bracket_class(&self, c: u8, mut p: usize, ec: usize) -> bool {
        let mut sig = true;
        if self.p(p + 1) == b'^' {
            sig = false;
            p += 1;
        }
        loop {
            p += 1;
            if p >= ec {
                break;
            }
            if self.p(p) == ESC {
                p += 1;
                if class(c, self.p(p)) {
                    return sig;
                }
            } else if self.p(p + 1) == b'-' && p + 2 < ec {
                p += 2;
                if self.p(p - 2) <= c && c <= self.p(p) {
                    return sig;
                }
            } else if self.p(p) == c {
                return sig;
            }
        }
        !sig
    }

    /// Whether the subject's byte at `s` matches the single-character class `p..ep`. A set
    /// `[...]` is read anew each time, so its length is charged each time (counted now, the
    /// meter asked at the next step).
    fn single(&mut self, s: usize, p: usize, ep: usize) -> bool {
        let Some(&c) = self.src.get(s) else {
            return false;
        };
        self.steps += (ep - p) as u64 / 8;
        match self.p(p) {
            b'.' => true,
            ESC => class(c, self.p(p + 1)),
            b'[' => self.bracket_class(c, p, ep - 1),
            pc => pc == c,
        }
    }

    fn balance(&mut self, s: usize, p: usize) -> Result<Option<usize>, Error> {
        if p + 1 >= self.pat.len() {
            return Err(malformed("malformed pattern (missing arguments to '%b')"));
        }
        if self.src.get(s) != Some(&self.p(p)) {
            return Ok(None);
        }
        let (open, close) = (self.p(p), self.p(p + 1));
        let mut depth = 1;
        let mut s = s + 1;
        while s < self.src.len() {
            self.step()?;
            let c = self.src[s];
            if c == close {
                depth -= 1;
                if depth == 0 {
                    return Ok(Some(s + 1));
                }
            } else if c == open {
                depth += 1;
            }
            s += 1;
        }
        Ok(None)
    }

    fn max_expand(&mut self, s: usize, p: usize, ep: usize) -> Result<Option<usize>, Error> {
        let mut i = 0;
        while self.single(s + i, p, ep) {
            self.step()?;
            i += 1;
        }
        // Try the longest run first, then shorter ones.
        loop {
            if let Some(e) = self.matches(s + i, ep + 1)? {
                return Ok(Some(e));
            }
            if i == 0 {
                return Ok(None);
            }
            i -= 1;
        }
    }

    fn min_expand(&mut self, mut s: usize, p: usize, ep: usize) -> Result<Option<usize>, Error> {
        loop {
            if let Some(e) = self.matches(s, ep + 1)? {
                return Ok(Some(e));
            }
            if self.single(s, p, ep) {
                s += 1;
            } else {
                return Ok(None);
            }
        }
    }

    fn start_capture(
        &mut self,
        s: usize,
        p: usize,
        position: bool,
    ) -> Result<Option<usize>, Error> {
        if self.captures.len() >= MAX_CAPTURES {
            return Err(malformed("too many captures"));
        }
        self.captures.push(if position {
            Slot::Closed(Capture::Position(s))
        } else {
            Slot::Unfinished(s)
        });
        let r = self.matches(s, p)?;
        if r.is_none() {
            self.captures.pop();
        }
        Ok(r)
    }

    fn end_capture(&mut self, s: usize, p: usize) -> Result<Option<usize>, Error> {
        let Some(l) = self
            .captures
            .iter()
            .rposition(|c| matches!(c, Slot::Unfinished(_)))
        else {
            return Err(malformed("invalid pattern capture"));
        };
        let Slot::Unfinished(start) = self.captures[l] else {
            unreachable!("found as unfinished")
        };
        self.captures[l] = Slot::Closed(Capture::Text {
            start,
            len: s - start,
        });
        let r = self.matches(s, p)?;
        if r.is_none() {
            self.captures[l] = Slot::Unfinished(start);
        }
        Ok(r)
    }

    fn match_capture(&mut self, s: usize, digit: u8) -> Result<Option<usize>, Error> {
        let index = i32::from(digit) - i32::from(b'1');
        let slot = usize::try_from(index)
            .ok()
            .and_then(|l| self.captures.get(l).copied());
        let Some(Slot::Closed(c)) = slot else {
            return Err(malformed(&format!("invalid capture index %{}", index + 1)));
        };
        let (start, len) = match c {
            Capture::Text { start, len } => (start, len),
            // lstrlib.c compares a position capture's length (-2) as a huge size: never equal.
            Capture::Position(_) => return Ok(None),
        };
        for _ in 0..len / 64 {
            self.step()?;
        }
        let same =
            self.src.len() - s >= len && self.src[start..start + len] == self.src[s..s + len];
        Ok(same.then_some(s + len))
    }

    /// lstrlib.c's `match`: the end of a match of `pat[p..]` at `s`.
    fn matches(&mut self, mut s: usize, mut p: usize) -> Result<Option<usize>, Error> {
        if self.depth == 0 {
            return Err(malformed("pattern too complex"));
        }
        self.depth -= 1;
        let r = self.matches_inner(&mut s, &mut p);
        self.depth += 1;
        r
    }

    fn matches_inner(&mut self, s: &mut usize, p: &mut usize) -> Result<Option<usize>, Error> {
        loop {
            self.step()?;
            if *p >= self.pat.len() {
                return Ok(Some(*s));
            }
            match self.p(*p) {
                b'(' => {
                    return if self.p(*p + 1) == b')' {
                        self.start_capture(*s, *p + 2, true)
                    } else {
                        self.start_capture(*s, *p + 1, false)
                    };
                }
                b')' => return self.end_capture(*s, *p + 1),
                b'$' if *p + 1 == self.pat.len() => {
                    return Ok((*s == self.src.len()).then_some(*s));
                }
                ESC if self.p(*p + 1) == b'b' => match self.balance(*s, *p + 2)? {
                    Some(e) => {
                        *s = e;
                        *p += 4;
                        continue;
                    }
                    None => return Ok(None),
                },
                ESC if self.p(*p + 1) == b'f' => {
                    *p += 2;
                    if self.p(*p) != b'[' {
                        return Err(malformed("missing '[' after '%f' in pattern"));
                    }
                    let ep = self.class_end(*p)?;
                    let previous = if *s == 0 { 0 } else { self.src[*s - 1] };
                    let current = self.src.get(*s).copied().unwrap_or(0);
                    if !self.bracket_class(previous, *p, ep - 1)
                        && self.bracket_class(current, *p, ep - 1)
                    {
                        *p = ep;
                        continue;
                    }
                    return Ok(None);
                }
                ESC if self.p(*p + 1).is_ascii_digit() => {
                    match self.match_capture(*s, self.p(*p + 1))? {
                        Some(e) => {
                            *s = e;
                            *p += 2;
                            continue;
                        }
                        None => return Ok(None),
                    }
                }
                _ => {
                    let ep = self.class_end(*p)?;
                    let next = self.p(ep);
                    if !self.single(*s, *p, ep) {
                        if matches!(next, b'*' | b'?' | b'-') {
                            *p = ep + 1;
                            continue;
                        }
                        return Ok(None);
                    }
                    match next {
                        b'?' => match self.matches(*s + 1, ep + 1)? {
                            Some(e) => return Ok(Some(e)),
                            None => {
                                *p = ep + 1;
                                continue;
                            }
                        },
                        b'+' => return self.max_expand(*s + 1, *p, ep),
                        b'*' => return self.max_expand(*s, *p, ep),
                        b'-' => return self.min_expand(*s, *p, ep),
                        _ => {
                            *s += 1;
                            *p = ep;
                            continue;
                        }
                    }
                }
            }
        }
    }
}

fn malformed(message: &str) -> Error {
    Error::Pattern(message.to_owned())
}

/// lstrlib.c's `match_class`: `%a`, `%d`, … (upper case for the complement), else the
/// character itself.
fn class(c: u8, cl: u8) -> bool {
    let res = match cl.to_ascii_lowercase() {
        b'a' => c.is_ascii_alphabetic(),
        b'c' => c.is_ascii_control(),
        b'd' => c.is_ascii_digit(),
        b'g' => c.is_ascii_graphic(),
        b'l' => c.is_ascii_lowercase(),
        b'p' => c.is_ascii_punctuation(),
        b's' => c.is_ascii_whitespace() || c == 0x0b,
        b'u' => c.is_ascii_uppercase(),
        b'w' => c.is_ascii_alphanumeric(),
        b'x' => c.is_ascii_hexdigit(),
        // Deprecated in Lua, still there.
        b'z' => c == 0,
        _ => return cl == c,
    };
    if cl.is_ascii_uppercase() {
        !res
    } else {
        res
    }
}

/// Whether a pattern has none of the characters that make it one (then `find` searches for it
/// as plain text).
pub fn plain(pat: &[u8]) -> bool {
    !pat.iter().any(|c| SPECIALS.contains(c))
}

/// The first occurrence of `needle` in `hay` at or after `from`, metered: a search costs a
/// step for every 16 bytes it looks at, the bytes it skips to a candidate and the bytes it
/// compares there alike (a needle that almost matches everywhere makes the search quadratic,
/// and it is charged so).
pub fn find_plain(
    hay: &[u8],
    needle: &[u8],
    from: usize,
    meter: Meter<'_>,
) -> Result<Option<usize>, Error> {
    if needle.is_empty() {
        return Ok(Some(from));
    }
    let Some(last) = hay.len().checked_sub(needle.len()) else {
        return Ok(None);
    };
    let (first, rest) = (needle[0], &needle[1..]);
    let mut looked = 0u64;
    let mut i = from;
    let found = loop {
        if i > last {
            break None;
        }
        // To the next candidate: its first byte.
        let Some(skip) = hay[i..=last].iter().position(|&b| b == first) else {
            looked += (last + 1 - i) as u64;
            break None;
        };
        looked += skip as u64 + 1;
        i += skip;
        let same = hay[i + 1..]
            .iter()
            .zip(rest)
            .take_while(|(a, b)| a == b)
            .count();
        looked += same as u64;
        if same == rest.len() {
            break Some(i);
        }
        i += 1;
        if looked >= 16 * STEP {
            if !meter(looked / 16) {
                return Err(Error::Stopped);
            }
            looked %= 16;
        }
    };
    if looked >= 16 && !meter(looked / 16) {
        return Err(Error::Stopped);
    }
    Ok(found)
}

/// Lua's `posrelatI`: a 1-based, possibly negative, start index as a 0-based offset (which may
/// be past the end).
pub fn start_offset(init: i64, len: usize) -> usize {
    let len_i = i64::try_from(len).unwrap_or(i64::MAX);
    let one_based = if init > 0 {
        init
    } else if init == 0 || init < -len_i {
        1
    } else {
        len_i + init + 1
    };
    usize::try_from(one_based - 1).unwrap_or(usize::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The end of the first match of `pat` in `src` from 0, and its captures as strings.
    fn find(src: &str, pat: &str) -> Option<(usize, usize, Vec<String>)> {
        let mut go = |_| true;
        let (anchor, pat) = match pat.strip_prefix('^') {
            Some(p) => (true, p),
            None => (false, pat),
        };
        let mut m = Matcher::new(src.as_bytes(), pat.as_bytes(), &mut go);
        for s in 0..=src.len() {
            if let Some(e) = m.at(s).unwrap() {
                let caps = m
                    .captures((s, e))
                    .unwrap()
                    .into_iter()
                    .map(|c| match c {
                        Capture::Text { start, len } => src[start..start + len].to_owned(),
                        Capture::Position(p) => format!("@{}", p + 1),
                    })
                    .collect();
                return Some((s, e, caps));
            }
            if anchor {
                break;
            }
        }
        None
    }

    // Expected values are Lua 5.4's own answers (string.find / string.match), by hand.
    #[test]
    fn matches_as_lua_does() {
        assert_eq!(find("hello world", "o w"), Some((4, 7, vec!["o w".into()])));
        assert_eq!(find("hello", "l+"), Some((2, 4, vec!["ll".into()])));
        assert_eq!(
            find("key = value", "(%w+)%s*=%s*(%w+)"),
            Some((0, 11, vec!["key".into(), "value".into()]))
        );
        assert_eq!(find("  x", "^%s*()"), Some((0, 2, vec!["@3".into()])));
        assert_eq!(
            find("f(a(b)c)d", "%b()"),
            Some((1, 8, vec!["(a(b)c)".into()]))
        );
        assert_eq!(
            find("THE (quick) fox", "%f[%a]%a+"),
            Some((0, 3, vec!["THE".into()]))
        );
        assert_eq!(find("abab", "(ab)%1"), Some((0, 4, vec!["ab".into()])));
        assert_eq!(find("<a><b>", "<(.-)>"), Some((0, 3, vec!["a".into()])));
        assert_eq!(find("x1y22z", "%d+$"), None);
        assert_eq!(find("x1y22", "%d+$"), Some((3, 5, vec!["22".into()])));
        assert_eq!(find("aaa", "^b*"), Some((0, 0, vec!["".into()])));
        assert_eq!(find("[x]", "[]]"), Some((2, 3, vec!["]".into()])));
        assert_eq!(find("a-b", "[%-]"), Some((1, 2, vec!["-".into()])));
        assert_eq!(find("Az", "[^a-z]"), Some((0, 1, vec!["A".into()])));
        assert_eq!(find("abc", "b?c"), Some((1, 3, vec!["bc".into()])));
    }

    #[test]
    fn malformed_patterns_say_so_in_lua_s_words() {
        let mut go = |_| true;
        let mut m = Matcher::new(b"abc", b"[a", &mut go);
        assert_eq!(m.at(0), Err(malformed("malformed pattern (missing ']')")));
        let mut go = |_| true;
        let mut m = Matcher::new(b"abc", b"a%", &mut go);
        assert_eq!(m.at(0), Err(malformed("malformed pattern (ends with '%')")));
        let mut go = |_| true;
        let mut m = Matcher::new(b"abc", b"a)", &mut go);
        assert_eq!(m.at(0), Err(malformed("invalid pattern capture")));
        let mut go = |_| true;
        let mut m = Matcher::new(b"abc", b"(a)%2", &mut go);
        assert_eq!(m.at(0), Err(malformed("invalid capture index %2")));
    }

    /// The pattern: 2^40 ways to back off before giving up. Counted, it is stopped.
    #[test]
    fn an_exponential_backtrack_is_stopped_by_its_meter() {
        let src = "a".repeat(40);
        let pat = format!("{}{}b", "a?".repeat(40), "a".repeat(40));
        let mut counted = 0u64;
        let mut meter = |n| {
            counted += n;
            counted < 1_000_000
        };
        let mut m = Matcher::new(src.as_bytes(), pat.as_bytes(), &mut meter);
        assert_eq!(m.at(0), Err(Error::Stopped));
        assert!(
            (1_000_000..1_000_000 + STEP).contains(&counted),
            "{counted}"
        );
    }

    /// A needle that almost matches at every place: quadratic, and charged so.
    #[test]
    fn a_plain_search_is_charged_for_the_bytes_it_compares() {
        let hay = vec![b'a'; 20_000];
        let needle = [vec![b'a'; 10_000], vec![b'b']].concat();
        let mut counted = 0u64;
        let mut meter = |n| {
            counted += n;
            counted < 100_000
        };
        assert_eq!(
            find_plain(&hay, &needle, 0, &mut meter),
            Err(Error::Stopped)
        );
        // About 100,000 × 16 bytes compared: some 160 candidates of the 10,001.
        assert!((100_000..100_000 + STEP).contains(&counted), "{counted}");
    }

    #[test]
    fn a_long_set_costs_its_length_each_time_it_is_read() {
        let src = vec![b'!'; 1_000];
        let pat = format!("[{}]", "%a".repeat(10_000));
        let mut counted = 0u64;
        let mut meter = |n| {
            counted += n;
            counted < 1_000_000
        };
        let mut m = Matcher::new(&src, pat.as_bytes(), &mut meter);
        let mut stopped = false;
        for s in 0..src.len() {
            match m.at(s) {
                Err(Error::Stopped) => {
                    stopped = true;
                    break;
                }
                r => assert_eq!(r, Ok(None)),
            }
        }
        // 20,000 bytes of set read twice (its end, then the match) per place, an eighth each.
        assert!(stopped, "charged {counted}");
    }

    #[test]
    fn start_offsets_follow_lua_s_rules() {
        assert_eq!(start_offset(1, 5), 0);
        assert_eq!(start_offset(0, 5), 0);
        assert_eq!(start_offset(-2, 5), 3);
        assert_eq!(start_offset(-9, 5), 0);
        assert_eq!(start_offset(7, 5), 6);
        let mut go = |_| true;
        assert_eq!(find_plain(b"a.b.c", b".", 2, &mut go), Ok(Some(3)));
        assert_eq!(find_plain(b"abc", b"", 3, &mut go), Ok(Some(3)));
        assert_eq!(find_plain(b"abc", b"x", 9, &mut go), Ok(None));
        assert_eq!(find_plain(b"abcab", b"ab", 1, &mut go), Ok(Some(3)));
        assert_eq!(find_plain(b"ab", b"abc", 0, &mut go), Ok(None));
    }
}
