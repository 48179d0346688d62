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

/// An I/O error in words: "connection refused", not "Connection refused (os error 111)".
pub(crate) fn words(e: &std::io::Error) -> String {
    let text = e.to_string();
    let text = match text.find(" (os error") {
        Some(i) => &text[..i],
        None => &text,
    };
    let mut chars = text.chars();
    match chars.next() {
        Some(first) => first.to_lowercase().chain(chars).collect(),
        None => String::new(),
    }
}
