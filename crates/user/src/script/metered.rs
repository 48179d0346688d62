//! The library functions a script could otherwise escape its budget through, replaced or
//! guarded: every call a script makes must end within a bounded time, so that the budget, an
//! interrupt or a deadline always stops it (docs/user-code.md, "Limits").
//!
//! - `string.find`, `match`, `gmatch`, `gsub`: Lua's patterns backtrack inside one C call,
//!   exponentially for patterns such as `("a?"):rep(40)..("a"):rep(40)`. They are matched by
//!   [`pattern`](super::pattern), a metered port of Lua's matcher: each step costs one
//!   instruction of the budget.
//! - `string.rep` of an empty string (with an empty separator) loops `n` times in C without
//!   allocating, so the memory cap never stops it: it is answered `""` at once.
//! - `table.move` loops over its whole range in C, nils included: each element moved costs one
//!   instruction, charged before it starts.
//! - `setmetatable` refuses a metatable with a `__gc` field: Lua runs finalizers with the
//!   instruction hook switched off, so a finalizer's loop would be counted by nothing.
//!
//! Every other function of the opened libraries does work bounded by its arguments' sizes,
//! which the memory cap bounds, or calls back into Lua code, which the hook counts.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;

use mlua::{Function, Lua, MultiValue, Value};

use super::pattern::{self, Capture, Matcher};
use super::Halt;

/// What a script may spend, shared by the instruction hook and the metered functions.
pub(super) struct Guard {
    /// Instructions (and metered steps) spent in this tick.
    pub ops: AtomicU64,
    /// Set when the budget ran out or an interrupt stopped the script.
    pub halted: AtomicBool,
    /// The line where the first stop happened (0 if not in the user's file).
    pub halt_line: AtomicU64,
    /// Set from another thread to stop the script.
    pub interrupted: Arc<AtomicBool>,
    /// The per-tick budget.
    pub budget: u64,
    /// The memory cap, which a result built outside Lua's allocator must respect too.
    pub memory_bytes: u64,
    /// The chunk name of the user's file, to tell its lines from ours.
    pub chunk: String,
}

impl Guard {
    /// Spends `n` instructions: false when the budget is gone or the script was interrupted.
    pub fn spend(&self, n: u64) -> bool {
        let spent = self.ops.fetch_add(n, Ordering::Relaxed).saturating_add(n);
        !self.interrupted.load(Ordering::Relaxed) && spent <= self.budget
    }

    /// Records the first stop's line (`line` if it is in the user's file) and makes the error
    /// that unwinds the script.
    pub fn halt(&self, ours: bool, line: Option<usize>) -> mlua::Error {
        if !self.halted.swap(true, Ordering::Relaxed) {
            let line = line.filter(|_| ours).unwrap_or(0);
            self.halt_line.store(line as u64, Ordering::Relaxed);
        }
        mlua::Error::external(Halt)
    }

    /// [`halt`](Guard::halt) from inside one of our functions: the line is that of the script
    /// that called its wrapper.
    fn halt_in(&self, lua: &Lua) -> mlua::Error {
        let at = lua.inspect_stack(CALLER, |d| {
            let ours = d.source().short_src.as_deref() == Some(self.chunk.as_str());
            (ours, d.current_line())
        });
        let (ours, line) = at.unwrap_or((false, None));
        self.halt(ours, line)
    }

    /// A pattern error in the script's terms.
    fn pattern_error(&self, lua: &Lua, e: pattern::Error) -> mlua::Error {
        match e {
            pattern::Error::Stopped => self.halt_in(lua),
            pattern::Error::Pattern(m) => located(lua, m),
        }
    }
}

/// Installs the metered and guarded functions in `lua`'s `string` and `table` libraries and
/// its `setmetatable`.
///
/// The public functions are thin Lua wrappers over ours, so that a script's errors are Lua's
/// own kind (strings, raised with `error`, which a `pcall` gives back as a string): ours answer
/// `true, results…` or `false, message`, and a sandbox stop unwinds as every stop does.
pub(super) fn install(lua: &Lua, guard: &Arc<Guard>) -> mlua::Result<()> {
    let mut ours = Vec::new();
    for f in [find as Finder, matching, gsub] {
        let g = guard.clone();
        ours.push(
            lua.create_function(move |lua, args: MultiValue| checked(lua, f(lua, &g, args)))?,
        );
    }
    let g = guard.clone();
    ours.push(lua.create_function(move |lua, args: MultiValue| {
        checked(
            lua,
            gmatch(lua, &g, args).map(|it| MultiValue::from_iter([Value::Function(it)])),
        )
    })?);
    ours.push(lua.create_function(|lua, args: MultiValue| Ok(rep_of_nothing(lua, &args)))?);
    // charge(last, first): the elements first..=last a library loop will visit, paid for
    // before it starts; nothing when they are not integers (the library function refuses them).
    let g = guard.clone();
    ours.push(
        lua.create_function(move |lua, (last, first): (Value, Value)| {
            let int = |v: Value| lua.coerce_integer(v).ok().flatten();
            if let (Some(last), Some(first)) = (int(last), int(first)) {
                let n = u64::try_from(i128::from(last) - i128::from(first) + 1).unwrap_or(0);
                if n > 0 && !g.spend(n) {
                    return Err(g.halt_in(lua));
                }
            }
            Ok(())
        })?,
    );
    // charge_sort(n): n·log2(n) comparisons.
    let g = guard.clone();
    ours.push(lua.create_function(move |lua, n: Value| {
        if let Some(n) = lua.coerce_integer(n).ok().flatten().filter(|&n| n > 1) {
            let n = n as u64;
            let cost = n.saturating_mul(u64::from(64 - n.leading_zeros()));
            if !g.spend(cost) {
                return Err(g.halt_in(lua));
            }
        }
        Ok(())
    })?);
    // charge_bytes(s [, n [, sep]]): one instruction per 16 bytes a string function writes.
    let g = guard.clone();
    ours.push(lua.create_function(move |lua, args: MultiValue| {
        let len = |v: Option<&Value>| match v {
            Some(Value::String(s)) => s.as_bytes().len() as u64,
            _ => 0,
        };
        let times = match args.get(1) {
            Some(v) => lua
                .coerce_integer(v.clone())
                .ok()
                .flatten()
                .map_or(1, |n| n.max(0) as u64),
            None => 1,
        };
        let bytes = (len(args.front()) + len(args.get(2))).saturating_mul(times);
        if !g.spend(bytes / 16) {
            return Err(g.halt_in(lua));
        }
        Ok(())
    })?);
    lua.load(WRAPPERS)
        .set_name("=(sandbox)")
        .call::<()>(MultiValue::from_iter(ours.into_iter().map(Value::Function)))
}

/// The public functions over ours (see [`install`]). A tail call into Lua's own function keeps
/// its errors placed at the script's line.
const WRAPPERS: &str = r##"
local find, match, gsub, gmatch, rep_of_nothing, charge, charge_sort, charge_bytes = ...
local raw_rep, raw_upper, raw_lower, raw_reverse = string.rep, string.upper, string.lower, string.reverse
local raw_move, raw_insert, raw_remove, raw_concat, raw_unpack, raw_sort =
  table.move, table.insert, table.remove, table.concat, table.unpack, table.sort
local raw_setmetatable, error, rawget, type, select = setmetatable, error, rawget, type, select
local function check(ok, ...)
  if ok then return ... end
  error((...), 0)
end
-- A table's length as the library functions see it (its __len, which the hook counts).
local function len(t)
  if type(t) == "table" then return #t end
end
function string.find(...) return check(find(...)) end
function string.match(...) return check(match(...)) end
function string.gsub(...) return check(gsub(...)) end
function string.gmatch(...)
  local next_match = check(gmatch(...))
  return function() return check(next_match()) end
end
function string.rep(s, n, sep)
  if rep_of_nothing(s, n, sep) then return "" end
  charge_bytes(s, n, sep)
  return raw_rep(s, n, sep)
end
function string.upper(s) charge_bytes(s) return raw_upper(s) end
function string.lower(s) charge_bytes(s) return raw_lower(s) end
function string.reverse(s) charge_bytes(s) return raw_reverse(s) end
function table.move(a1, f, e, t, a2)
  charge(e, f)
  if a2 == nil then return raw_move(a1, f, e, t) end
  return raw_move(a1, f, e, t, a2)
end
function table.insert(t, ...)
  if select("#", ...) >= 2 then charge(len(t), (...)) end
  return raw_insert(t, ...)
end
function table.remove(t, ...)
  if select("#", ...) >= 1 then charge(len(t), (...)) end
  return raw_remove(t, ...)
end
function table.concat(t, sep, i, j)
  charge(j or len(t), i or 1)
  return raw_concat(t, sep, i, j)
end
function table.unpack(t, i, j)
  charge(j or len(t), i or 1)
  return raw_unpack(t, i, j)
end
function table.sort(t, f)
  charge_sort(len(t))
  return raw_sort(t, f)
end
function setmetatable(t, mt)
  if type(mt) == "table" and rawget(mt, "__gc") ~= nil then
    error("setmetatable: a script's metatables cannot have __gc: Lua runs finalizers outside the instruction budget", 2)
  end
  return raw_setmetatable(t, mt)
end
"##;

/// Lua's own errors (a bad argument, a malformed pattern: `RuntimeError`s) as `false, message`
/// for the wrapper to raise; results after `true`; anything else (a sandbox stop, the memory
/// cap) unwinds as it is.
fn checked(lua: &Lua, r: mlua::Result<MultiValue>) -> mlua::Result<MultiValue> {
    match r {
        Ok(mut values) => {
            values.push_front(Value::Boolean(true));
            Ok(values)
        }
        Err(mlua::Error::RuntimeError(m)) => Ok(MultiValue::from_iter([
            Value::Boolean(false),
            Value::String(lua.create_string(m)?),
        ])),
        Err(e) => Err(e),
    }
}

/// `string.rep(s, n [, sep])` of an empty `s` and `sep` with a count: `""` whatever the count,
/// which Lua's own would loop over.
fn rep_of_nothing(lua: &Lua, args: &MultiValue) -> bool {
    let empty = |v: Option<&Value>| match v {
        None | Some(Value::Nil) => true,
        Some(Value::String(s)) => s.as_bytes().is_empty(),
        _ => false,
    };
    let counted = args
        .get(1)
        .is_some_and(|n| lua.coerce_integer(n.clone()).ok().flatten().is_some());
    matches!(args.front(), Some(Value::String(s)) if s.as_bytes().is_empty())
        && empty(args.get(2))
        && counted
}

type Finder = fn(&Lua, &Guard, MultiValue) -> mlua::Result<MultiValue>;

/// Argument `i` (0-based) as a Lua string: a string, or a number as Lua writes it. The bytes
/// are borrowed from Lua where they are needed, never copied: a copy would be memory outside
/// the script's cap.
fn string_arg(lua: &Lua, args: &MultiValue, i: usize, name: &str) -> mlua::Result<mlua::String> {
    let v = args.get(i).cloned().unwrap_or(Value::Nil);
    let type_name = v.type_name();
    match v {
        Value::String(s) => Ok(s),
        v @ (Value::Integer(_) | Value::Number(_)) => match lua.coerce_string(v)? {
            Some(s) => Ok(s),
            None => Err(bad(
                lua,
                i,
                name,
                &format!("string expected, got {type_name}"),
            )),
        },
        _ => Err(bad(
            lua,
            i,
            name,
            &format!("string expected, got {}", no_value(type_name, args, i)),
        )),
    }
}

/// Optional integer argument `i` (0-based).
fn integer(lua: &Lua, args: &MultiValue, i: usize, name: &str, default: i64) -> mlua::Result<i64> {
    match args.get(i) {
        None | Some(Value::Nil) => Ok(default),
        Some(v) => {
            let type_name = v.type_name();
            match lua.coerce_integer(v.clone())? {
                Some(n) => Ok(n),
                None if matches!(v, Value::Number(_))
                    || lua.coerce_number(v.clone()).ok().flatten().is_some() =>
                {
                    Err(bad(lua, i, name, "number has no integer representation"))
                }
                None => Err(bad(
                    lua,
                    i,
                    name,
                    &format!("number expected, got {type_name}"),
                )),
            }
        }
    }
}

fn no_value<'a>(type_name: &'a str, args: &MultiValue, i: usize) -> &'a str {
    if i >= args.len() {
        "no value"
    } else {
        type_name
    }
}

/// Lua's "bad argument #2 to 'find' (…)".
fn bad(lua: &Lua, i: usize, name: &str, why: &str) -> mlua::Error {
    located(lua, format!("bad argument #{} to '{name}' ({why})", i + 1))
}

/// The stack level of the script's code seen from one of our functions: 0 is ours, 1 its Lua
/// wrapper ([`WRAPPERS`]), 2 the code that called the wrapper.
const CALLER: usize = 2;

/// An error raised by one of our functions, placed as Lua places its own (`luaL_error`): at
/// the line of the script that called it.
fn located(lua: &Lua, message: impl std::fmt::Display) -> mlua::Error {
    let at = lua
        .inspect_stack(CALLER, |d| {
            let src = d.source().short_src.map(|s| s.into_owned());
            Some((src?, d.current_line()?))
        })
        .flatten();
    match at {
        Some((src, line)) => mlua::Error::runtime(format!("{src}:{line}: {message}")),
        None => mlua::Error::runtime(message.to_string()),
    }
}

fn int(lua_index: usize) -> Value {
    Value::Integer(i64::try_from(lua_index).unwrap_or(i64::MAX))
}

/// A capture as Lua pushes it: the text, or a position as a 1-based index.
fn capture_value(lua: &Lua, src: &[u8], c: Capture) -> mlua::Result<Value> {
    Ok(match c {
        Capture::Text { start, len } => Value::String(lua.create_string(&src[start..start + len])?),
        Capture::Position(p) => int(p + 1),
    })
}

fn captures(lua: &Lua, src: &[u8], caps: Vec<Capture>) -> mlua::Result<MultiValue> {
    caps.into_iter()
        .map(|c| capture_value(lua, src, c))
        .collect()
}

fn pattern_and_anchor(pat: &[u8]) -> (bool, &[u8]) {
    match pat.strip_prefix(b"^") {
        Some(rest) => (true, rest),
        None => (false, pat),
    }
}

/// `string.find` and `string.match`: lstrlib.c's `str_find_aux`.
fn find_aux(lua: &Lua, guard: &Guard, args: MultiValue, find: bool) -> mlua::Result<MultiValue> {
    let name = if find { "find" } else { "match" };
    let src = string_arg(lua, &args, 0, name)?;
    let pat = string_arg(lua, &args, 1, name)?;
    let (src, pat) = (src.as_bytes(), pat.as_bytes());
    let init = pattern::start_offset(integer(lua, &args, 2, name, 1)?, src.len());
    if init > src.len() {
        return Ok(MultiValue::from_iter([Value::Nil]));
    }
    let plain = args
        .get(3)
        .is_some_and(|v| !matches!(v, Value::Nil | Value::Boolean(false)));
    let mut meter = |n| guard.spend(n);
    if find && (plain || pattern::plain(&pat)) {
        let found = pattern::find_plain(&src, &pat, init, &mut meter)
            .map_err(|e| guard.pattern_error(lua, e))?;
        return Ok(match found {
            Some(at) => MultiValue::from_iter([int(at + 1), int(at + pat.len())]),
            None => MultiValue::from_iter([Value::Nil]),
        });
    }
    let (anchor, p) = pattern_and_anchor(&pat);
    let mut m = Matcher::new(&src, p, &mut meter);
    let mut s = init;
    let found = loop {
        match m.at(s) {
            Err(e) => return Err(guard.pattern_error(lua, e)),
            Ok(Some(e)) => break Some((s, e)),
            Ok(None) => {}
        }
        s += 1;
        if anchor || s > src.len() {
            break None;
        }
    };
    let settled = m.settle();
    let Some((s, e)) = found else {
        settled.map_err(|e| guard.pattern_error(lua, e))?;
        return Ok(MultiValue::from_iter([Value::Nil]));
    };
    let caps = m.captures((s, e));
    let own_captures = m.level() > 0;
    drop(m);
    settled.map_err(|e| guard.pattern_error(lua, e))?;
    if find {
        let mut out = MultiValue::from_iter([int(s + 1), int(e)]);
        // `find` returns the pattern's own captures after the positions, never the match.
        if own_captures {
            let caps = caps.map_err(|e| guard.pattern_error(lua, e))?;
            out.extend(captures(lua, &src, caps)?);
        }
        return Ok(out);
    }
    let caps = caps.map_err(|e| guard.pattern_error(lua, e))?;
    captures(lua, &src, caps)
}

fn find(lua: &Lua, guard: &Guard, args: MultiValue) -> mlua::Result<MultiValue> {
    find_aux(lua, guard, args, true)
}

fn matching(lua: &Lua, guard: &Guard, args: MultiValue) -> mlua::Result<MultiValue> {
    find_aux(lua, guard, args, false)
}

/// `string.gmatch(s, pattern [, init])`: an iterator over the matches (a leading `^` is a
/// plain character here, as in Lua 5.4). The iterator holds the subject and the pattern as
/// Lua strings (counted by the memory cap), not copies.
fn gmatch(lua: &Lua, guard: &Arc<Guard>, args: MultiValue) -> mlua::Result<Function> {
    let src = string_arg(lua, &args, 0, "gmatch")?;
    let pat = string_arg(lua, &args, 1, "gmatch")?;
    let len = src.as_bytes().len();
    let init = pattern::start_offset(integer(lua, &args, 2, "gmatch", 1)?, len);
    let mut pos = init.min(len + 1);
    let mut last: Option<usize> = None;
    let guard = guard.clone();
    lua.create_function_mut(move |lua, ()| {
        let mut next = || -> mlua::Result<MultiValue> {
            let (src, pat) = (src.as_bytes(), pat.as_bytes());
            let mut meter = |n| guard.spend(n);
            let mut m = Matcher::new(&src, &pat, &mut meter);
            let mut found = None;
            while pos <= src.len() {
                match m.at(pos) {
                    Err(e) => {
                        drop(m);
                        return Err(guard.pattern_error(lua, e));
                    }
                    Ok(Some(e)) if Some(e) != last => {
                        found = Some((pos, e));
                        break;
                    }
                    Ok(_) => pos += 1,
                }
            }
            let settled = m.settle();
            let caps = found.map(|w| m.captures(w));
            drop(m);
            settled.map_err(|e| guard.pattern_error(lua, e))?;
            let Some((_, end)) = found else {
                return Ok(MultiValue::new());
            };
            let caps = caps
                .expect("found")
                .map_err(|e| guard.pattern_error(lua, e))?;
            pos = end;
            last = Some(end);
            captures(lua, &src, caps)
        };
        let r = next();
        checked(lua, r)
    })
}

/// `string.gsub(s, pattern, repl [, n])`. The result is built outside Lua's allocator, so it
/// is held to the memory cap as it grows, and what it copies is charged (an instruction per 16
/// bytes).
fn gsub(lua: &Lua, guard: &Guard, args: MultiValue) -> mlua::Result<MultiValue> {
    let original = string_arg(lua, &args, 0, "gsub")?;
    let pat = string_arg(lua, &args, 1, "gsub")?;
    let (src, pat) = (original.as_bytes(), pat.as_bytes());
    // Lua reads the count before it looks at the replacement.
    let max = integer(
        lua,
        &args,
        3,
        "gsub",
        i64::try_from(src.len())
            .unwrap_or(i64::MAX)
            .saturating_add(1),
    )?;
    let repl = args.get(2).cloned().unwrap_or(Value::Nil);
    if !matches!(
        repl,
        Value::String(_)
            | Value::Integer(_)
            | Value::Number(_)
            | Value::Table(_)
            | Value::Function(_)
    ) {
        return Err(bad(
            lua,
            2,
            "gsub",
            &format!(
                "string/function/table expected, got {}",
                no_value(repl.type_name(), &args, 2)
            ),
        ));
    }
    let text = match &repl {
        Value::Table(_) | Value::Function(_) => None,
        v => lua.coerce_string(v.clone())?,
    };
    let text = text.as_ref().map(|t| t.as_bytes());
    let (anchor, p) = pattern_and_anchor(&pat);
    let mut out = Output {
        bytes: Vec::new(),
        cap: usize::try_from(guard.memory_bytes).unwrap_or(usize::MAX),
        charged: 0,
    };
    let (mut s, mut n, mut last) = (0usize, 0i64, None::<usize>);
    let mut changed = false;
    while n < max {
        let mut meter = |k| guard.spend(k);
        let mut m = Matcher::new(&src, p, &mut meter);
        let r = m.at(s);
        let settled = m.settle();
        let e = match r {
            Err(e) => {
                drop(m);
                return Err(guard.pattern_error(lua, e));
            }
            Ok(Some(e)) if Some(e) != last => e,
            Ok(_) => {
                drop(m);
                settled.map_err(|e| guard.pattern_error(lua, e))?;
                if s >= src.len() {
                    break;
                }
                out.push(&src[s..=s])?;
                s += 1;
                if anchor {
                    break;
                }
                continue;
            }
        };
        n += 1;
        // Only the captures the replacement reads are looked at, as in Lua (an unfinished
        // capture is an error only if it is read).
        let value = match (&repl, &text) {
            (_, Some(text)) => {
                changed = true;
                add_text(lua, &mut out, text, &src, (s, e), &m)?;
                None
            }
            (Value::Function(f), None) => {
                let caps = m
                    .captures((s, e))
                    .map_err(|e| guard.pattern_error(lua, e))?;
                Some(f.call::<Value>(captures(lua, &src, caps)?)?)
            }
            (Value::Table(t), None) => {
                let first = m
                    .capture(0, (s, e))
                    .map_err(|e| guard.pattern_error(lua, e))?;
                Some(t.get::<Value>(capture_value(lua, &src, first)?)?)
            }
            _ => unreachable!("checked above"),
        };
        drop(m);
        settled.map_err(|e| guard.pattern_error(lua, e))?;
        match value {
            None => {}
            Some(Value::Nil | Value::Boolean(false)) => out.push(&src[s..e])?,
            Some(v @ (Value::String(_) | Value::Integer(_) | Value::Number(_))) => {
                changed = true;
                if let Some(t) = lua.coerce_string(v)? {
                    out.push(&t.as_bytes())?;
                }
            }
            Some(v) => {
                return Err(located(
                    lua,
                    format!("invalid replacement value (a {})", v.type_name()),
                ))
            }
        }
        s = e;
        last = Some(e);
        if !guard.spend(out.uncharged()) {
            return Err(guard.halt_in(lua));
        }
        if anchor {
            break;
        }
    }
    let result = if changed {
        out.push(&src[s..])?;
        lua.create_string(&out.bytes)?
    } else {
        original.clone()
    };
    Ok(MultiValue::from_iter([
        Value::String(result),
        Value::Integer(n),
    ]))
}

/// `gsub`'s result as it grows, held to the script's memory cap.
struct Output {
    bytes: Vec<u8>,
    cap: usize,
    /// Bytes already charged to the budget.
    charged: usize,
}

impl Output {
    fn push(&mut self, more: &[u8]) -> mlua::Result<()> {
        if self.bytes.len().saturating_add(more.len()) > self.cap {
            return Err(mlua::Error::MemoryError(
                "not enough memory (gsub's result would pass the script's `memory` cap)".into(),
            ));
        }
        self.bytes.extend_from_slice(more);
        Ok(())
    }

    /// Instructions owed for what was written since the last charge: one per 16 bytes.
    fn uncharged(&mut self) -> u64 {
        let owed = (self.bytes.len() - self.charged) / 16;
        self.charged += owed * 16;
        owed as u64
    }
}

/// lstrlib.c's `add_s`: a replacement string with `%0`–`%9` and `%%`; each capture is read
/// from the matcher only when named.
fn add_text(
    lua: &Lua,
    out: &mut Output,
    text: &[u8],
    src: &[u8],
    whole: (usize, usize),
    m: &Matcher<'_, '_>,
) -> mlua::Result<()> {
    let mut i = 0;
    while i < text.len() {
        // The run up to the next `%`, in one piece.
        let run = text[i..]
            .iter()
            .position(|&c| c == b'%')
            .unwrap_or(text.len() - i);
        out.push(&text[i..i + run])?;
        i += run;
        if i >= text.len() {
            break;
        }
        let d = text.get(i + 1).copied().unwrap_or(0);
        i += 2;
        match d {
            b'%' => out.push(b"%")?,
            b'0' => out.push(&src[whole.0..whole.1])?,
            b'1'..=b'9' => match m.capture(usize::from(d - b'1'), whole) {
                Ok(Capture::Text { start, len }) => out.push(&src[start..start + len])?,
                Ok(Capture::Position(p)) => out.push((p + 1).to_string().as_bytes())?,
                Err(pattern::Error::Pattern(msg)) => return Err(located(lua, msg)),
                Err(pattern::Error::Stopped) => unreachable!("reading a capture runs no match"),
            },
            _ => return Err(located(lua, "invalid use of '%' in replacement string")),
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn guarded(budget: u64) -> (Lua, Arc<Guard>) {
        let lua = Lua::new();
        let guard = Arc::new(Guard {
            ops: AtomicU64::new(0),
            halted: AtomicBool::new(false),
            halt_line: AtomicU64::new(0),
            interrupted: Arc::default(),
            budget,
            memory_bytes: 16 << 20,
            chunk: "t.lua".into(),
        });
        // Lua's own C functions, kept under other names before ours replace them.
        lua.load(
            "raw = {find = string.find, match = string.match, gmatch = string.gmatch, \
             gsub = string.gsub, rep = string.rep, insert = table.insert, remove = table.remove, \
             concat = table.concat, unpack = table.unpack, sort = table.sort}",
        )
        .exec()
        .unwrap();
        install(&lua, &guard).unwrap();
        (lua, guard)
    }

    /// Ours against Lua's own matcher, call by call: every result, and every error message
    /// (without its position), must be the same.
    #[test]
    fn the_metered_functions_answer_as_lua_s_own() {
        let (lua, _) = guarded(u64::MAX);
        let compare = r##"
local subjects = {"", "hello world", "key = value; k2=v2", "  x  ", "f(a(b)c)d", "THE (quick) fox",
  "abab", "<a><b>", "x1y22", "aaa", "[x]", "a-b", "Az", "a.b.c", "\0a\0", "12 34 56", "%d"}
local patterns = {"", "o", "l+", "(%w+)%s*=%s*(%w+)", "^%s*()", "%b()", "%f[%a]%a+", "(ab)%1",
  "<(.-)>", "%d+$", "^b*", "[]]", "[%-]", "[^a-z]", "b?c", ".", "%.", "()a()", "a*", "a-",
  "[a-", "%", "(", ")", "%1", "%g+", "[%w_]+", "^(%d+)", "%s", "%S+", "x?y?z?", "%z",
  "[%]]", "%f[%w]", "(a)(b)?"}
local repls = {"<%0>", "%1", "%%", "x", 7, {a = "A", hello = false}, function(c) return c == "a" and "!" end, "%2", "%q"}
local function pack(ok, ...) return {ok = ok, n = select("#", ...), ...} end
-- Positions, and the function's name (Lua's own says '?' when pcall calls it directly).
local function strip(v)
  if type(v) ~= "string" then return v end
  return (v:gsub("^[^:]*:%d+: ", ""):gsub("to '[^']*'", "to '?'"))
end
local function same(a, b, what)
  if a.ok ~= b.ok or a.n ~= b.n then
    error(what .. ": " .. tostring(a.ok) .. "/" .. a.n .. " vs " .. tostring(b.ok) .. "/" .. b.n
      .. " (" .. tostring(a[1]) .. " vs " .. tostring(b[1]) .. ")")
  end
  for i = 1, a.n do
    if strip(a[i]) ~= strip(b[i]) then
      error(what .. ": value " .. i .. ": " .. tostring(a[i]) .. " vs " .. tostring(b[i]))
    end
  end
end
local n = 0
for _, s in ipairs(subjects) do
  for _, p in ipairs(patterns) do
    for _, init in ipairs({1, 3, -2, 100}) do
      local what = string.format("%q %q %d", s, p, init)
      same(pack(pcall(string.find, s, p, init)), pack(pcall(raw.find, s, p, init)), "find " .. what)
      same(pack(pcall(string.find, s, p, init, true)), pack(pcall(raw.find, s, p, init, true)), "plain " .. what)
      same(pack(pcall(string.match, s, p, init)), pack(pcall(raw.match, s, p, init)), "match " .. what)
      n = n + 3
    end
    local ok1, it1 = pcall(string.gmatch, s, p)
    local ok2, it2 = pcall(raw.gmatch, s, p)
    assert(ok1 == ok2)
    if ok1 then
      for k = 1, 20 do
        local a, b = pack(pcall(it1)), pack(pcall(it2))
        same(a, b, "gmatch " .. string.format("%q %q #%d", s, p, k))
        n = n + 1
        if not a.ok or a[1] == nil then break end
      end
    end
    for _, r in ipairs(repls) do
      same(pack(pcall(string.gsub, s, p, r)), pack(pcall(raw.gsub, s, p, r)),
        "gsub " .. string.format("%q %q %s", s, p, tostring(r)))
      same(pack(pcall(string.gsub, s, p, r, 1)), pack(pcall(raw.gsub, s, p, r, 1)),
        "gsub once " .. string.format("%q %q %s", s, p, tostring(r)))
      n = n + 2
    end
  end
end
same(pack(pcall(string.find, 12345, 3)), pack(pcall(raw.find, 12345, 3)), "numbers")
same(pack(pcall(string.find)), pack(pcall(raw.find)), "no arguments")
same(pack(pcall(string.find, "x", "x", 1.5)), pack(pcall(raw.find, "x", "x", 1.5)), "float init")
same(pack(pcall(string.find, "x", "x", "1.5")), pack(pcall(raw.find, "x", "x", "1.5")), "string float init")
same(pack(pcall(string.find, "x", "x", "1")), pack(pcall(raw.find, "x", "x", "1")), "string init")
same(pack(pcall(string.gsub, "x", "x")), pack(pcall(raw.gsub, "x", "x")), "no repl")
same(pack(pcall(string.gsub, "abc", "%w", "%1%1", 2.0)), pack(pcall(raw.gsub, "abc", "%w", "%1%1", 2.0)), "max")
same(pack(pcall(string.rep, "ab", 3, ",")), pack(pcall(raw.rep, "ab", 3, ",")), "rep")
same(pack(pcall(string.rep, "", 2^40)), pack(pcall(raw.rep, "", 0)), "rep of nothing")
same(pack(pcall(string.rep, "", "x")), pack(pcall(raw.rep, "", "x")), "rep's bad count")
same(pack(pcall(string.gsub, "", "(", "<%0>")), pack(pcall(raw.gsub, "", "(", "<%0>")), "an unfinished capture not read")
same(pack(pcall(string.gsub, "abc", "(b)", "[%1]", 1)), pack(pcall(raw.gsub, "abc", "(b)", "[%1]", 1)), "count")
same(pack(pcall(string.gsub, "abc", "b", {}, "x")), pack(pcall(raw.gsub, "abc", "b", {}, "x")), "count before repl")
for _, f in ipairs({"insert", "remove", "concat", "unpack", "sort"}) do
  local t1, t2 = {3, 1, 2}, {3, 1, 2}
  local a = pack(pcall(table[f], t1, 2, f == "insert" and 9 or nil))
  local b = pack(pcall(raw[f], t2, 2, f == "insert" and 9 or nil))
  same(a, b, f)
  same(pack(table.concat(t1, ",")), pack(table.concat(t2, ",")), f .. " leaves the same table")
end
return n
"##;
        let n: i64 = lua.load(compare).set_name("=t.lua").eval().unwrap();
        assert!(n > 9_000, "{n}");
    }

    #[test]
    fn a_backtracking_pattern_stops_at_the_budget_with_the_caller_s_line() {
        let (lua, guard) = guarded(100_000);
        let code = "local s = ('a'):rep(40)\nlocal p = ('a?'):rep(40) .. ('a'):rep(40) .. 'b'\n\
                    local found = s:find(p)\nreturn found";
        let e = lua.load(code).set_name("=t.lua").exec().unwrap_err();
        assert!(e.to_string().contains("stopped by the sandbox"), "{e}");
        assert!(guard.halted.load(Ordering::Relaxed));
        assert_eq!(guard.halt_line.load(Ordering::Relaxed), 3);
        let spent = guard.ops.load(Ordering::Relaxed);
        assert!(
            (100_000..100_000 + 2 * pattern::STEP).contains(&spent),
            "{spent}"
        );
    }

    #[test]
    fn table_move_pays_for_its_range_before_it_starts() {
        let (lua, guard) = guarded(1_000_000);
        let e = lua
            .load("table.move({}, 1, 2^40, 1, {})")
            .set_name("=t.lua")
            .exec()
            .unwrap_err();
        assert!(e.to_string().contains("stopped by the sandbox"), "{e}");
        assert!(guard.halted.load(Ordering::Relaxed));
        let (lua, _) = guarded(1_000_000);
        let moved: String = lua
            .load("local t = table.move({'a', 'b', 'c'}, 1, 3, 2) return table.concat(t)")
            .eval()
            .unwrap();
        assert_eq!(moved, "aabc");
    }

    /// Each of these ran for hours, or for ever, inside one library call, or grew memory outside
    /// the cap (found in review). Each is now stopped by the budget, or by the cap.
    #[test]
    fn no_library_call_escapes_the_budget_or_the_memory_cap() {
        let stopped = [
            // Shifts 2^62 nils: no memory grows, no instruction runs.
            "table.insert(setmetatable({}, {__len = function() return 1 << 62 end}), 1, 0)",
            "table.remove(setmetatable({}, {__len = function() return 1 << 62 end}), 1)",
            // Each element is "" from a C function: nothing grows.
            "table.concat(setmetatable({}, {__index = table.concat}), '', 1, math.maxinteger)",
            "table.unpack({}, 1, 1 << 40)",
            "table.sort(setmetatable({}, {__len = function() return (1 << 31) - 2 end}))",
            // Quadratic plain search: 4e6 compares at each of 4e6 places.
            "local s = ('a'):rep(8e6) return s:find(('a'):rep(4e6) .. 'b', 1, true)",
            // A set of 2e6 classes read at every place.
            "return ('!'):rep(1e5):find('[' .. ('%a'):rep(2e6) .. ']')",
            // Work in proportion to the bytes written.
            "return ('ab'):rep(5e8)",
            "local s = ('a'):rep(8e6) for i = 1, 10 do s:upper() end",
        ];
        for code in stopped {
            let (lua, guard) = guarded(1_000_000);
            let e = lua.load(code).set_name("=t.lua").exec().unwrap_err();
            assert!(
                e.to_string().contains("stopped by the sandbox")
                    && guard.halted.load(Ordering::Relaxed),
                "{code}: {e}"
            );
        }
        // 4 MB written 2 million times: refused at the cap, not built.
        let (lua, _) = guarded(u64::MAX);
        let e = lua
            .load("local s = ('a'):rep(4e6) return s:gsub('.+', ('%0'):rep(2e6))")
            .set_name("=t.lua")
            .exec()
            .unwrap_err();
        assert!(e.to_string().contains("memory` cap"), "{e}");
        // Legitimate code runs as it did, paying for what it does (here about 1.5 M).
        let (lua, guard) = guarded(10_000_000);
        let n: i64 = lua
            .load(
                "local t = {} for i = 1, 10000 do table.insert(t, i) end \
                 for i = 1, 10 do table.insert(t, 1, i) table.remove(t, 1) end \
                 table.sort(t, function(a, b) return a > b end) \
                 return #table.concat(t, ',') + select('#', table.unpack(t))",
            )
            .eval()
            .unwrap();
        // Digits of 1..=10000 (9 + 180 + 2,700 + 36,000 + 5), 9,999 commas, 10,000 values.
        assert_eq!(n, 38_894 + 9_999 + 10_000);
        assert!(!guard.halted.load(Ordering::Relaxed));
    }

    #[test]
    fn a_finalizer_cannot_be_set() {
        let (lua, _) = guarded(1_000_000);
        let e = lua
            .load("setmetatable({}, {__gc = function() while true do end end})")
            .set_name("=t.lua")
            .exec()
            .unwrap_err();
        assert!(
            e.to_string()
                .contains("t.lua:1: setmetatable: a script's metatables cannot have __gc"),
            "{e}"
        );
        let ok: bool = lua
            .load("local t = setmetatable({}, {__index = function() return 1 end}) return t.x == 1")
            .eval()
            .unwrap();
        assert!(ok);
    }
}
