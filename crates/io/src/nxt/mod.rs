//! LEGO NXT robots through the communication server (SPEC §8): the wire protocol between an
//! `NXTController` and the server ([`proto`], docs/protocols.md "NXT communication server"),
//! the controller's thread ([`client`]), and the server itself ([`bridge`], `easyrobots
//! nxt-bridge`), which turns frames into SETOUTPUTSTATE telegrams ([`motor`]) on each brick's
//! serial device ([`serial`]).

pub mod bridge;
pub mod client;
pub mod motor;
pub mod proto;
pub mod serial;

pub use bridge::{Bridge, BridgeConfig};
pub use client::spawn;
pub use motor::{BridgeRobot, MotorModel};
