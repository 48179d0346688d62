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
    let g = guard.clone();
    ours.push(lua.create_function(move |lua, args: MultiValue| {
        let int = |i: usize| match args.get(i) {
            Some(v) => lua.coerce_integer(v.clone()).ok().flatten(),
            None => None,
        };
        if let (Some(f), Some(e)) = (int(0), int(1)) {
            let n = u64::try_from(i128::from(e) - i128::from(f) + 1).unwrap_or(0);
            if n > 0 && !g.spend(n) {
                return Err(g.halt_in(lua));
            }
        }
        Ok(())
    })?);
    lua.load(WRAPPERS)
        .set_name("=(sandbox)")
        .call::<()>(MultiValue::from_iter(ours.into_iter().map(Value::Function)))
}

/// The public functions over ours (see [`install`]). A tail call into Lua's own function keeps
/// its errors placed at the script's line.
const WRAPPERS: &str = r#"
local find, match, gsub, gmatch, rep_of_nothing, charge_move = ...
local raw_rep, raw_move, raw_setmetatable = string.rep, table.move, setmetatable
local error, rawget, type = error, rawget, type
local function check(ok, ...)
  if ok then return ... end
  error((...), 0)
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
  return raw_rep(s, n, sep)
end
function table.move(a1, f, e, t, a2)
  charge_move(f, e)
  if a2 == nil then return raw_move(a1, f, e, t) end
  return raw_move(a1, f, e, t, a2)
end
function setmetatable(t, mt)
  if type(mt) == "table" and rawget(mt, "__gc") ~= nil then
    error("setmetatable: a script's metatables cannot have __gc: Lua runs finalizers outside the instruction budget", 2)
  end
  return raw_setmetatable(t, mt)
end
"#;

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

/// Argument `i` (0-based) as bytes: a string, or a number as Lua writes it.
fn bytes(lua: &Lua, args: &MultiValue, i: usize, name: &str) -> mlua::Result<Vec<u8>> {
    let v = args.get(i).cloned().unwrap_or(Value::Nil);
    let type_name = v.type_name();
    match v {
        Value::String(s) => Ok(s.as_bytes().to_vec()),
        v @ (Value::Integer(_) | Value::Number(_)) => match lua.coerce_string(v)? {
            Some(s) => Ok(s.as_bytes().to_vec()),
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
                None if matches!(v, Value::Number(_)) => {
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
    let src = bytes(lua, &args, 0, name)?;
    let pat = bytes(lua, &args, 1, name)?;
    let init = pattern::start_offset(integer(lua, &args, 2, name, 1)?, src.len());
    if init > src.len() {
        return Ok(MultiValue::from_iter([Value::Nil]));
    }
    let plain = args
        .get(3)
        .is_some_and(|v| !matches!(v, Value::Nil | Value::Boolean(false)));
    if find && (plain || pattern::plain(&pat)) {
        // A plain search is linear: one step for each byte it may look at.
        if !guard.spend((src.len() - init) as u64 / 16) {
            return Err(guard.halt_in(lua));
        }
        return Ok(match pattern::find_plain(&src, &pat, init) {
            Some(at) => MultiValue::from_iter([int(at + 1), int(at + pat.len())]),
            None => MultiValue::from_iter([Value::Nil]),
        });
    }
    let (anchor, p) = pattern_and_anchor(&pat);
    let mut meter = |n| guard.spend(n);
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
    let caps = caps.map_err(|e| guard.pattern_error(lua, e))?;
    if find {
        let mut out = MultiValue::from_iter([int(s + 1), int(e)]);
        // `find` returns the pattern's own captures after the positions, never the match.
        if own_captures {
            out.extend(captures(lua, &src, caps)?);
        }
        return Ok(out);
    }
    captures(lua, &src, caps)
}

fn find(lua: &Lua, guard: &Guard, args: MultiValue) -> mlua::Result<MultiValue> {
    find_aux(lua, guard, args, true)
}

fn matching(lua: &Lua, guard: &Guard, args: MultiValue) -> mlua::Result<MultiValue> {
    find_aux(lua, guard, args, false)
}

/// `string.gmatch(s, pattern [, init])`: an iterator over the matches (a leading `^` is a
/// plain character here, as in Lua 5.4).
fn gmatch(lua: &Lua, guard: &Arc<Guard>, args: MultiValue) -> mlua::Result<Function> {
    let src = bytes(lua, &args, 0, "gmatch")?;
    let pat = bytes(lua, &args, 1, "gmatch")?;
    let init = pattern::start_offset(integer(lua, &args, 2, "gmatch", 1)?, src.len());
    let mut pos = init.min(src.len() + 1);
    let mut last: Option<usize> = None;
    let guard = guard.clone();
    lua.create_function_mut(move |lua, ()| {
        let mut next = || -> mlua::Result<MultiValue> {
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

/// `string.gsub(s, pattern, repl [, n])`.
fn gsub(lua: &Lua, guard: &Guard, args: MultiValue) -> mlua::Result<MultiValue> {
    let src = bytes(lua, &args, 0, "gsub")?;
    let pat = bytes(lua, &args, 1, "gsub")?;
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
    let repl_text = match &repl {
        Value::Table(_) | Value::Function(_) => None,
        v => lua.coerce_string(v.clone())?.map(|s| s.as_bytes().to_vec()),
    };
    let max = integer(
        lua,
        &args,
        3,
        "gsub",
        i64::try_from(src.len()).unwrap_or(i64::MAX) + 1,
    )?;
    let (anchor, p) = pattern_and_anchor(&pat);
    let cap = usize::try_from(guard.memory_bytes).unwrap_or(usize::MAX);
    let too_big = || located(lua, "not enough memory (the script's `memory` cap)");

    let mut out: Vec<u8> = Vec::new();
    let (mut s, mut n, mut last) = (0usize, 0i64, None::<usize>);
    let mut changed = false;
    while n < max {
        let mut meter = |k| guard.spend(k);
        let mut m = Matcher::new(&src, p, &mut meter);
        let r = m.at(s);
        let settled = m.settle();
        let caps = match r {
            Ok(Some(e)) if Some(e) != last => Some((e, m.captures((s, e)))),
            _ => None,
        };
        let whole_or_first = caps.as_ref().map(|(e, _)| m.capture(0, (s, *e)));
        drop(m);
        let r = r.map_err(|e| guard.pattern_error(lua, e))?;
        settled.map_err(|e| guard.pattern_error(lua, e))?;
        match (r, caps) {
            (Some(e), Some((_, caps))) => {
                n += 1;
                let caps = caps.map_err(|e| guard.pattern_error(lua, e))?;
                let value = match (&repl, &repl_text) {
                    (_, Some(text)) => {
                        changed = true;
                        add_text(&mut out, text, &src, (s, e), &caps)
                            .map_err(|m| located(lua, m))?;
                        None
                    }
                    (Value::Function(f), None) => {
                        Some(f.call::<Value>(captures(lua, &src, caps)?)?)
                    }
                    (Value::Table(t), None) => {
                        let first = whole_or_first
                            .expect("a match")
                            .map_err(|e| guard.pattern_error(lua, e))?;
                        Some(t.get::<Value>(capture_value(lua, &src, first)?)?)
                    }
                    _ => unreachable!("checked above"),
                };
                match value {
                    None => {}
                    Some(Value::Nil | Value::Boolean(false)) => out.extend_from_slice(&src[s..e]),
                    Some(v @ (Value::String(_) | Value::Integer(_) | Value::Number(_))) => {
                        changed = true;
                        if let Some(t) = lua.coerce_string(v)? {
                            out.extend_from_slice(&t.as_bytes());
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
            }
            _ if s < src.len() => {
                out.push(src[s]);
                s += 1;
            }
            _ => break,
        }
        if out.len() > cap {
            return Err(too_big());
        }
        if anchor {
            break;
        }
    }
    let result = if changed {
        out.extend_from_slice(&src[s..]);
        if out.len() > cap {
            return Err(too_big());
        }
        lua.create_string(&out)?
    } else {
        match args.front() {
            Some(Value::String(original)) => original.clone(),
            _ => lua.create_string(&src)?,
        }
    };
    Ok(MultiValue::from_iter([
        Value::String(result),
        Value::Integer(n),
    ]))
}

/// lstrlib.c's `add_s`: a replacement string with `%0`–`%9` and `%%`.
fn add_text(
    out: &mut Vec<u8>,
    text: &[u8],
    src: &[u8],
    whole: (usize, usize),
    caps: &[Capture],
) -> Result<(), String> {
    let mut i = 0;
    while i < text.len() {
        let c = text[i];
        i += 1;
        if c != b'%' {
            out.push(c);
            continue;
        }
        let d = text.get(i).copied().unwrap_or(0);
        i += 1;
        match d {
            b'%' => out.push(b'%'),
            b'0' => out.extend_from_slice(&src[whole.0..whole.1]),
            b'1'..=b'9' => {
                let k = usize::from(d - b'1');
                // With no captures of its own, `%1` is the whole match (`caps` holds it).
                let cap = *caps
                    .get(k)
                    .ok_or_else(|| format!("invalid capture index %{}", k + 1))?;
                match cap {
                    Capture::Text { start, len } => out.extend_from_slice(&src[start..start + len]),
                    Capture::Position(p) => out.extend_from_slice((p + 1).to_string().as_bytes()),
                }
            }
            _ => return Err("invalid use of '%' in replacement string".into()),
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
             gsub = string.gsub, rep = string.rep}",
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
      for _, max in ipairs({nil, 1}) do
        same(pack(pcall(string.gsub, s, p, r, max)), pack(pcall(raw.gsub, s, p, r, max)),
          "gsub " .. string.format("%q %q %s", s, p, tostring(r)))
        n = n + 1
      end
    end
  end
end
same(pack(pcall(string.find, 12345, 3)), pack(pcall(raw.find, 12345, 3)), "numbers")
same(pack(pcall(string.find)), pack(pcall(raw.find)), "no arguments")
same(pack(pcall(string.find, "x", "x", 1.5)), pack(pcall(raw.find, "x", "x", 1.5)), "float init")
same(pack(pcall(string.gsub, "x", "x")), pack(pcall(raw.gsub, "x", "x")), "no repl")
same(pack(pcall(string.gsub, "abc", "%w", "%1%1", 2.0)), pack(pcall(raw.gsub, "abc", "%w", "%1%1", 2.0)), "max")
same(pack(pcall(string.rep, "ab", 3, ",")), pack(pcall(raw.rep, "ab", 3, ",")), "rep")
same(pack(pcall(string.rep, "", 2^40)), pack(pcall(raw.rep, "", 0)), "rep of nothing")
same(pack(pcall(string.rep, "", "x")), pack(pcall(raw.rep, "", "x")), "rep's bad count")
return n
"##;
        let n: i64 = lua.load(compare).set_name("=t.lua").eval().unwrap();
        assert!(n > 7_000, "{n}");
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
