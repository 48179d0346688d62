//! `ScriptStrategy`: a behaviour written in Lua 5.4, run in a sandbox (docs/user-code.md).
//!
//! Lua rather than Rhai: measured in docs/user-code.md (it builds in 17 s instead of 43 s, ticks
//! twelve robots faster, and caps memory at the allocator rather than per container).
//!
//! Each activation gets its own Lua state, so a hot reload is [`build`] again: a broken edit
//! fails there, with its line, and the running instance is never touched.
//!
//! The sandbox is by construction: only the `math`, `string`, `table` and `utf8` libraries
//! are opened (no `io`, `os`, `package`/`require`, `debug`, `coroutine`), and the base
//! library's ways to reach files or bytecode (`dofile`, `loadfile`, `load`) are removed. An
//! instruction hook enforces the per-tick `budget` and the Lua allocator the `memory` cap; the
//! library functions that work inside one long C call, where the hook cannot reach (pattern
//! matching above all), are metered or guarded (`metered.rs`), so that no call escapes them.

mod metered;
mod pattern;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use easyrobots_core::behaviour::{BehaviourError, BehaviourLogic, Commands, Interrupter, Tick};
use easyrobots_core::geometry::Twist;
use easyrobots_core::model::{Application, Behaviour, BehaviourKind, EntityHandle};
use easyrobots_core::text::{did_you_mean, list, plural};
use mlua::{ChunkMode, Function, HookTriggers, Lua, LuaOptions, StdLib, Table, Value, VmState};

/// Lua VM instructions one tick may run when `budget` is not given: a few
/// milliseconds of work, far more than a field-following behaviour for 12 robots needs.
pub const DEFAULT_BUDGET: u64 = 1_000_000;

/// The memory cap when `memory` is not given: 16 MB.
pub const DEFAULT_MEMORY_BYTES: u64 = 16 << 20;

/// The budget is counted in steps of this many instructions: one hook call per step keeps
/// the cost of counting small.
const STEP: u32 = 1_000;

const PRELUDE: &str = include_str!("prelude.lua");

/// Rethrows the sandbox's own stops through `pcall`/`xpcall`, so that a script cannot catch
/// its budget running out and loop on.
const GUARDS: &str = r#"
local raw_pcall, raw_xpcall, halted, error, type = pcall, xpcall, __halted, error, type
__halted = nil
local function pass(ok, ...)
  if not ok and halted() then error((...), 0) end
  return ok, ...
end
function pcall(f, ...) return pass(raw_pcall(f, ...)) end
-- A stop raised by the instruction hook reaches the message handler while Lua still has the
-- hook switched off: the user's handler is not run then (a loop there would be counted by
-- nothing), the stop passes on.
function xpcall(f, h, ...)
  if type(h) ~= "function" then return pass(raw_xpcall(f, h, ...)) end
  return pass(raw_xpcall(f, function(...)
    if halted() then return ... end
    return h(...)
  end, ...))
end
dofile, loadfile, load, collectgarbage, warn = nil, nil, nil, nil, nil
"#;

/// Why a script could not be built. Each message says what a user needs to fix it.
#[derive(Debug, thiserror::Error)]
pub enum ScriptError {
    /// The file could not be read.
    #[error("cannot read the script `{}`: {source}", file.display())]
    Read {
        /// The script.
        file: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The script does not parse.
    #[error("{}:{line}: syntax error: {message}", file.display())]
    Syntax {
        /// The script.
        file: PathBuf,
        /// 1-based line of the error.
        line: usize,
        /// Lua's description ("'=' expected near 'x'").
        message: String,
    },
    /// The script's top-level code failed while loading (`line` when Lua gave one).
    #[error("{}{}: {message}", file.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
    Load {
        /// The script.
        file: PathBuf,
        /// 1-based line of the error, if known.
        line: Option<usize>,
        /// What went wrong.
        message: String,
    },
    /// The script defines no `speeds` function.
    #[error("{}: the script defines no function `speeds(positions, speeds)`; add one that returns {{[id] = {{vx, vy, omega}}}}", file.display())]
    NoSpeeds {
        /// The script.
        file: PathBuf,
    },
    /// The behaviour given to [`build`] is not a `ScriptStrategy`.
    #[error("behaviour {id:?} is not a ScriptStrategy")]
    NotAScript {
        /// The behaviour's id.
        id: String,
    },
}

/// A sandbox stop, raised from the instruction hook. What stopped it is read from the
/// script's flags, not from this value: a script's error handler can replace the error.
#[derive(Debug, thiserror::Error)]
#[error("stopped by the sandbox")]
pub(crate) struct Halt;

/// Entities a script names, each with its id, in declared order.
pub type Ids = Vec<(EntityHandle, String)>;

/// The per-tick limits of one script.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Most Lua VM instructions per tick (counted in steps of 1 000).
    pub budget: u64,
    /// Most bytes the Lua state may hold.
    pub memory_bytes: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            budget: DEFAULT_BUDGET,
            memory_bytes: DEFAULT_MEMORY_BYTES,
        }
    }
}

/// The running logic of a `ScriptStrategy` for one activation: reads its file and builds it.
pub fn build(spec: &Behaviour, app: &Application) -> Result<Box<dyn BehaviourLogic>, ScriptError> {
    let BehaviourKind::Script {
        file,
        budget,
        memory_bytes,
    } = &spec.kind
    else {
        return Err(ScriptError::NotAScript {
            id: spec.id.clone(),
        });
    };
    let source = std::fs::read(file).map_err(|source| ScriptError::Read {
        file: file.clone(),
        source,
    })?;
    let limits = Limits {
        budget: budget.unwrap_or(DEFAULT_BUDGET),
        memory_bytes: memory_bytes.unwrap_or(DEFAULT_MEMORY_BYTES),
    };
    let ids = |hs: &[EntityHandle]| -> Ids {
        hs.iter()
            .map(|&h| (h, app.entities.get(h).id.clone()))
            .collect()
    };
    Ok(Box::new(Script::new(
        file,
        &source,
        ids(&spec.controlled),
        ids(&spec.referenced),
        limits,
    )?))
}

/// A loaded script: its own Lua state and the `speeds` function it defined.
pub struct Script {
    lua: Lua,
    speeds: Function,
    file: PathBuf,
    /// The chunk name Lua puts before line numbers: the file's name.
    chunk: String,
    /// Where `speeds` is defined, for errors about what it returned.
    speeds_line: Option<usize>,
    controlled: Ids,
    referenced: Ids,
    limits: Limits,
    guard: Arc<metered::Guard>,
    interrupted: Arc<AtomicBool>,
    printed: Arc<Mutex<Option<String>>>,
    waiting: Option<String>,
}

impl std::fmt::Debug for Script {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Script").field("file", &self.file).finish()
    }
}

impl Script {
    /// A script from its source text (`file` names it in messages): the pure twin of
    /// [`build`]. Runs its top-level code, under the same limits as a tick.
    pub fn new(
        file: &Path,
        source: &[u8],
        controlled: Ids,
        referenced: Ids,
        limits: Limits,
    ) -> Result<Script, ScriptError> {
        let file = file.to_path_buf();
        // Lua shortens chunk names past 59 bytes, and then its "name:line:" would not match.
        let chunk = file
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .filter(|n| n.len() <= 50)
            .unwrap_or_else(|| "script".into());
        let engine = |e: mlua::Error| ScriptError::Load {
            file: file.clone(),
            line: None,
            message: format!("the script engine failed to start: {e}"),
        };
        let lua = Lua::new_with(
            StdLib::MATH | StdLib::STRING | StdLib::TABLE | StdLib::UTF8,
            LuaOptions::default(),
        )
        .map_err(engine)?;
        // Built by an offloader's worker, the top-level code stops when the start is no longer
        // wanted, as a tick stops on an interrupt.
        let interrupted = crate::offload::build_stop().unwrap_or_default();
        let printed = Arc::new(Mutex::new(None));
        let guard = Arc::new(metered::Guard {
            ops: AtomicU64::new(0),
            halted: AtomicBool::new(false),
            halt_line: AtomicU64::new(0),
            interrupted: interrupted.clone(),
            budget: limits.budget,
            memory_bytes: limits.memory_bytes,
            chunk: chunk.clone(),
        });
        let globals = lua.globals();
        let g = guard.clone();
        let f = lua
            .create_function(move |_, ()| Ok(g.halted.load(Ordering::Relaxed)))
            .map_err(engine)?;
        globals.set("__halted", f).map_err(engine)?;
        // `print` goes to the behaviour's status line, not to our terminal.
        let p = printed.clone();
        let f = lua
            .create_function(move |_, args: mlua::Variadic<Value>| {
                let words: Vec<String> = args
                    .iter()
                    .map(|v| v.to_string().unwrap_or_else(|_| v.type_name().into()))
                    .collect();
                *p.lock().unwrap_or_else(|e| e.into_inner()) = Some(words.join("\t"));
                Ok(())
            })
            .map_err(engine)?;
        globals.set("print", f).map_err(engine)?;
        metered::install(&lua, &guard).map_err(engine)?;
        lua.load(PRELUDE)
            .set_name("=(helpers)")
            .exec()
            .map_err(engine)?;
        lua.load(GUARDS)
            .set_name("=(sandbox)")
            .exec()
            .map_err(engine)?;
        let seq = |items: &[(EntityHandle, String)]| {
            lua.create_sequence_from(items.iter().map(|(_, id)| id.as_str()))
        };
        globals
            .set("controlled", seq(&controlled).map_err(engine)?)
            .map_err(engine)?;
        globals
            .set("referenced", seq(&referenced).map_err(engine)?)
            .map_err(engine)?;
        // The memory cap counts from here: the helpers are ours, not the script's.
        lua.set_memory_limit(usize::try_from(limits.memory_bytes).unwrap_or(usize::MAX))
            .map_err(engine)?;
        let g = guard.clone();
        lua.set_hook(
            HookTriggers::new().every_nth_instruction(STEP),
            move |_, debug| {
                if g.spend(u64::from(STEP)) {
                    return Ok(VmState::Continue);
                }
                // The first stop's line: where the loop was, in the user's file (0 if not).
                let ours = debug.source().short_src.as_deref() == Some(g.chunk.as_str());
                Err(g.halt(ours, debug.current_line()))
            },
        )
        .map_err(engine)?;

        let mut script = Script {
            speeds: lua.create_function(|_, ()| Ok(())).map_err(engine)?,
            lua,
            file,
            chunk,
            speeds_line: None,
            controlled,
            referenced,
            limits,
            guard,
            interrupted,
            printed,
            waiting: None,
        };
        let loaded = script
            .lua
            .load(source)
            .set_name(format!("={}", script.chunk))
            .set_mode(ChunkMode::Text)
            .into_function();
        let main = match loaded {
            Ok(f) => f,
            Err(mlua::Error::SyntaxError { message, .. }) => {
                let (line, message) = script.locate(&message);
                return Err(ScriptError::Syntax {
                    file: script.file,
                    line: line.unwrap_or(1),
                    message,
                });
            }
            Err(e) => {
                let (line, message) = script.describe(&e);
                return Err(ScriptError::Load {
                    file: script.file,
                    line,
                    message,
                });
            }
        };
        script.begin();
        if let Err(e) = main.call::<()>(()) {
            let (line, message) = script.describe(&e);
            return Err(ScriptError::Load {
                file: script.file,
                line,
                message,
            });
        }
        match script.lua.globals().get::<Value>("speeds") {
            Ok(Value::Function(f)) => {
                script.speeds_line = f.info().line_defined;
                script.speeds = f;
                Ok(script)
            }
            _ => Err(ScriptError::NoSpeeds { file: script.file }),
        }
    }

    /// Resets the per-tick counters.
    fn begin(&self) {
        self.guard.ops.store(0, Ordering::Relaxed);
        self.guard.halted.store(false, Ordering::Relaxed);
    }

    /// Splits Lua's "chunk:line: message" into the line and the message.
    fn locate(&self, message: &str) -> (Option<usize>, String) {
        // Only the first line: Lua may append a stack traceback.
        let first = message.lines().next().unwrap_or("").trim();
        let first = first.strip_prefix("runtime error: ").unwrap_or(first);
        if let Some(rest) = first.strip_prefix(&format!("{}:", self.chunk)) {
            if let Some((n, msg)) = rest.split_once(':') {
                if let Ok(n) = n.parse() {
                    return (Some(n), msg.trim().to_owned());
                }
            }
        }
        (None, first.to_owned())
    }

    /// The line and the user's words for an error out of the engine.
    fn describe(&self, e: &mlua::Error) -> (Option<usize>, String) {
        if self.interrupted.load(Ordering::Relaxed) {
            return (None, "the script was interrupted".into());
        }
        if self.guard.halted.load(Ordering::Relaxed) {
            let line = self.guard.halt_line.load(Ordering::Relaxed);
            return (
                usize::try_from(line).ok().filter(|&l| l > 0),
                format!(
                    "the script ran past its budget of {} instructions in one tick (an endless loop?); raise `budget` if it needs more",
                    self.limits.budget
                ),
            );
        }
        match root(e) {
            mlua::Error::MemoryError(_) => (
                None,
                format!(
                    "the script went over its memory cap of {} (`memory`)",
                    megabytes(self.limits.memory_bytes)
                ),
            ),
            mlua::Error::RuntimeError(m) | mlua::Error::SyntaxError { message: m, .. } => {
                self.locate(m)
            }
            other => self.locate(&other.to_string()),
        }
    }

    /// A tick failure as "file:line: message".
    fn fail(&self, line: Option<usize>, message: impl std::fmt::Display) -> BehaviourError {
        let at = match line {
            Some(l) => format!("{}:{l}", self.file.display()),
            None => self.file.display().to_string(),
        };
        BehaviourError::Failed(format!("{at}: {message}"))
    }

    fn vec3(&self, v: [f64; 3]) -> mlua::Result<Table> {
        self.lua.create_sequence_from(v)
    }

    /// The script's answer for one robot, checked: 2 or 3 finite numbers.
    fn twist(&self, id: &str, v: Value) -> Result<Twist, BehaviourError> {
        let bad = |what: String| {
            self.fail(
                self.speeds_line,
                format!("`speeds` returned {what} for robot `{id}`; expected {{vx, vy, omega}} (numbers, m/s and rad/s)"),
            )
        };
        let Value::Table(t) = v else {
            return Err(bad(a(v.type_name())));
        };
        let n = t.raw_len();
        if !(2..=3).contains(&n) {
            return Err(bad(format!("a table of {}", plural(n, "number"))));
        }
        let mut out = [0.0; 3];
        for (i, slot) in out.iter_mut().enumerate().take(n) {
            match t.raw_get::<Value>(i + 1) {
                Ok(Value::Number(x)) if x.is_finite() => *slot = x,
                Ok(Value::Integer(x)) => *slot = x as f64,
                Ok(Value::Number(x)) => return Err(bad(format!("{x} at position {}", i + 1))),
                Ok(other) => {
                    return Err(bad(format!(
                        "a {} at position {}",
                        other.type_name(),
                        i + 1
                    )))
                }
                Err(e) => return Err(bad(e.to_string())),
            }
        }
        Ok(Twist::new(out[0], out[1], out[2]))
    }

    fn run(&mut self, tick: &Tick<'_>, out: &mut Commands) -> Result<(), BehaviourError> {
        let world = tick.world;
        // The script runs once every entity it names has been seen: until then its robots
        // hold still, and the status says what is missing.
        let missing: Vec<&str> = self
            .controlled
            .iter()
            .chain(&self.referenced)
            .filter(|(h, _)| world.get(*h).is_none())
            .map(|(_, id)| id.as_str())
            .collect();
        if !missing.is_empty() {
            self.waiting = Some(format!("waiting for the pose of {}", list(missing, 4)));
            return Ok(());
        }
        self.waiting = None;
        let n = self.controlled.len() + self.referenced.len();
        let engine = |e: mlua::Error| {
            let (line, m) = self.describe(&e);
            self.fail(line, m)
        };
        self.begin();
        let positions = self.lua.create_table_with_capacity(0, n).map_err(engine)?;
        let speeds = self.lua.create_table_with_capacity(0, n).map_err(engine)?;
        for (h, id) in self.controlled.iter().chain(&self.referenced) {
            let Some(o) = world.get(*h) else { continue };
            let p = self
                .vec3([o.pose.x, o.pose.y, o.pose.theta])
                .map_err(engine)?;
            let v = self
                .vec3([o.twist.vx, o.twist.vy, o.twist.omega])
                .map_err(engine)?;
            positions.raw_set(id.as_str(), p).map_err(engine)?;
            speeds.raw_set(id.as_str(), v).map_err(engine)?;
        }
        let result: Value = self.speeds.call((positions, speeds)).map_err(engine)?;
        let Value::Table(result) = result else {
            return Err(self.fail(
                self.speeds_line,
                format!(
                    "`speeds` returned {}, not a table {{[id] = {{vx, vy, omega}}}}",
                    // Forgetting `return` is the usual way to get nil.
                    match result {
                        Value::Nil => "nil (no `return`?)".into(),
                        _ => a(result.type_name()),
                    }
                ),
            ));
        };
        // Every key must be a controlled robot: a typo would otherwise silently stop a robot.
        for pair in result.pairs::<Value, Value>() {
            let (k, _) = pair.map_err(engine)?;
            let known = match &k {
                Value::String(s) => {
                    let s = s.to_string_lossy();
                    if self.controlled.iter().any(|(_, id)| *id == s) {
                        None
                    } else {
                        Some(format!(
                            "`speeds` returned a twist for `{s}`, which is not a robot this behaviour controls; {}",
                            did_you_mean(&s, self.controlled.iter().map(|(_, id)| id.as_str()), "controlled robot")
                        ))
                    }
                }
                other => Some(format!(
                    "`speeds` returned {} key; keys are robot ids (strings)",
                    a(other.type_name())
                )),
            };
            if let Some(m) = known {
                return Err(self.fail(self.speeds_line, m));
            }
        }
        for &r in tick.controlled {
            let Some((_, id)) = self.controlled.iter().find(|(h, _)| *h == r) else {
                continue;
            };
            match result.raw_get::<Value>(id.as_str()).map_err(engine)? {
                Value::Nil => {}
                v => out.push((r, self.twist(id, v)?)),
            }
        }
        Ok(())
    }
}

impl BehaviourLogic for Script {
    fn tick(&mut self, tick: &Tick<'_>, out: &mut Commands) -> Result<(), BehaviourError> {
        if self.interrupted.load(Ordering::Relaxed) {
            return Err(self.fail(None, "the script was interrupted"));
        }
        let r = self.run(tick, out);
        if r.is_err() {
            out.clear();
        }
        r
    }

    fn status(&self) -> Option<String> {
        if let Some(w) = &self.waiting {
            return Some(w.clone());
        }
        self.printed
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    fn interrupter(&self) -> Option<Interrupter> {
        let i = self.interrupted.clone();
        Some(Arc::new(move || i.store(true, Ordering::Relaxed)))
    }
}

/// The innermost error, under callback and context wrappers.
fn root(e: &mlua::Error) -> &mlua::Error {
    match e {
        mlua::Error::CallbackError { cause, .. } | mlua::Error::WithContext { cause, .. } => {
            root(cause)
        }
        e => e,
    }
}

/// "a number", "an integer".
fn a(noun: &str) -> String {
    if noun.starts_with(['a', 'e', 'i', 'o', 'u']) {
        format!("an {noun}")
    } else {
        format!("a {noun}")
    }
}

/// "16 MB", "0.5 MB".
fn megabytes(bytes: u64) -> String {
    let mb = bytes as f64 / f64::from(1u32 << 20);
    format!("{} MB", easyrobots_core::text::significant(mb, 3))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn megabytes_are_short() {
        assert_eq!(megabytes(16 << 20), "16 MB");
        assert_eq!(megabytes(512 << 10), "0.5 MB");
    }
}
