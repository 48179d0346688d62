//! How behaviours are made: a registry of kinds.
//!
//! Every `<strategy>` is built through a [`Registry`] by its kind's key
//! ([`BehaviourKind::key`](easyrobots_core::model::BehaviourKind::key)):
//! `PotentialFieldsStrategy`, `JavaStrategy`, `RustStrategy:spiral`, … The built-in kinds are
//! registered by [`Registry::builtin`]; a program adds the kinds it can run (the binary adds
//! Java and scripts; a user's own program adds its Rust behaviours with
//! [`Registry::register_native`]). A kind registered as [`Placement::Offloaded`] — all
//! user code — is handed to the registry's [`Offloader`], which builds it and runs it off the
//! control thread, with a start deadline and a per-tick deadline (`easyrobots_user::offload`),
//! so that a slow, hung or crashing user behaviour can never stall the control loop: not while
//! it ticks, and not while it starts (a script's top-level code, javac and a JVM's start). The
//! runtime itself starts no thread and reads no clock: the offloader is the program's.

use std::collections::BTreeMap;
use std::sync::Arc;

use easyrobots_core::behaviour::{self, BehaviourLogic};
use easyrobots_core::model::{Application, Behaviour};
use easyrobots_core::text;

/// Builds one activation's logic of a kind, or says why it cannot (in the user's terms: the
/// file and line of a compile error, the tool to install).
pub type Factory =
    Arc<dyn Fn(&Behaviour, &Application) -> Result<Box<dyn BehaviourLogic>, String> + Send + Sync>;

/// Where a kind's ticks run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Placement {
    /// On the control thread: the built-in kinds, whose ticks take microseconds.
    Inline,
    /// Off the control thread with a per-tick deadline, by the registry's [`Offloader`]: user
    /// code.
    Offloaded,
}

#[derive(Clone)]
struct Kind {
    placement: Placement,
    factory: Factory,
}

/// One activation's build of user code, to be run on the thread that will tick it: its kind's
/// factory with the behaviour and the application it belongs to.
pub type Build = Box<dyn FnOnce() -> Result<Box<dyn BehaviourLogic>, String> + Send>;

/// Runs user code off the control thread: given the behaviour and its [`Build`], returns at
/// once the logic the runtime ticks, which builds and runs it elsewhere
/// (`easyrobots_user::offload`). Until the build is done that logic commands nothing, and
/// [`BehaviourLogic::wait_started`] says how the start went.
pub type Offloader = Arc<dyn Fn(&Behaviour, Build) -> Box<dyn BehaviourLogic> + Send + Sync>;

/// The kinds of behaviour a runtime can build, by key, and how user code runs.
#[derive(Clone, Default)]
pub struct Registry {
    kinds: BTreeMap<String, Kind>,
    offloader: Option<Offloader>,
}

impl std::fmt::Debug for Registry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.kinds.keys()).finish()
    }
}

impl Registry {
    /// The built-in kinds: `Strategy`, `PotentialFieldsStrategy`, `WaypointsStrategy`.
    pub fn builtin() -> Registry {
        let mut r = Registry::default();
        let built_in: Factory =
            Arc::new(|spec, _| behaviour::build(spec).map_err(|e| e.to_string()));
        for key in ["Strategy", "PotentialFieldsStrategy", "WaypointsStrategy"] {
            r.register(key, Placement::Inline, built_in.clone());
        }
        r
    }

    /// Sets how offloaded kinds run (the program's choice: in simulation, each tick waits for
    /// its result; in real time, never).
    pub fn set_offloader(&mut self, offloader: Offloader) {
        self.offloader = Some(offloader);
    }

    /// Registers (or replaces) the kind with `key`: an `xsi:type` (`JavaStrategy`), or
    /// `RustStrategy:name` (see [`register_native`](Registry::register_native)).
    pub fn register(&mut self, key: impl Into<String>, placement: Placement, factory: Factory) {
        self.kinds.insert(key.into(), Kind { placement, factory });
    }

    /// Registers a Rust behaviour under `name`, so that `<strategy xsi:type="RustStrategy"
    /// name="…">` builds it. It runs off the control thread like all user code.
    pub fn register_native<F>(&mut self, name: &str, factory: F)
    where
        F: Fn(&Behaviour, &Application) -> Result<Box<dyn BehaviourLogic>, String>
            + Send
            + Sync
            + 'static,
    {
        self.register(
            format!("RustStrategy:{name}"),
            Placement::Offloaded,
            Arc::new(factory),
        );
    }

    /// Builds a behaviour's logic, offloaded if its kind says so. An offloaded kind without an
    /// offloader is refused: user code never runs on the control thread. An offloaded kind's
    /// factory is not called here but on the offloader's thread, so this returns at once; a
    /// failure to build (a syntax error, a compile error) comes from the returned logic's
    /// [`wait_started`](BehaviourLogic::wait_started) and, on the control loop, its first
    /// ticks, which then fail the behaviour with that reason.
    pub fn build(
        &self,
        spec: &Behaviour,
        app: &Arc<Application>,
    ) -> Result<Box<dyn BehaviourLogic>, String> {
        let key = spec.kind.key();
        let Some(kind) = self.kinds.get(key.as_ref()) else {
            return Err(self.unknown(spec, &key));
        };
        match (kind.placement, &self.offloader) {
            (Placement::Inline, _) => (kind.factory)(spec, app),
            (Placement::Offloaded, Some(offload)) => {
                let (factory, owned, app) = (kind.factory.clone(), spec.clone(), app.clone());
                Ok(offload(spec, Box::new(move || factory(&owned, &app))))
            }
            (Placement::Offloaded, None) => Err(format!(
                "behaviour {:?} is user code ({key}), and this program has set no way to run user code off the control thread",
                spec.id
            )),
        }
    }

    /// Why a kind cannot be built here.
    fn unknown(&self, spec: &Behaviour, key: &str) -> String {
        match key.strip_prefix("RustStrategy:") {
            Some(name) => {
                let names: Vec<&str> = self
                    .kinds
                    .keys()
                    .filter_map(|k| k.strip_prefix("RustStrategy:"))
                    .collect();
                if names.is_empty() {
                    return format!(
                        "behaviour {:?} names the Rust behaviour {name:?}, but this program registers no Rust behaviours: run the file with the program that registers it (docs/user-code.md)",
                        spec.id
                    );
                }
                format!(
                    "behaviour {:?} names the Rust behaviour {name:?}, which is not registered ({})",
                    spec.id,
                    text::did_you_mean(name, names.iter().copied(), "Rust behaviour")
                )
            }
            None => format!(
                "behaviour {:?} is a {key}, which this program cannot run",
                spec.id
            ),
        }
    }
}
