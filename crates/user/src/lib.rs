//! User-code behaviours: each kind is a [`BehaviourLogic`](easyrobots_core::behaviour::BehaviourLogic)
//! that the runtime's registry builds from a `<strategy>` and runs off the control thread with
//! a per-tick deadline.
//!
//! - [`java`]: the seed's `JavaStrategy`, compiled with the JDK's `javac` and run in a child JVM
//!   that speaks a line protocol (docs/protocols.md).
//! - `script`: `ScriptStrategy`, an embedded, sandboxed scripting language.
#![deny(missing_docs)]

pub mod java;
pub mod offload;
pub mod script;
