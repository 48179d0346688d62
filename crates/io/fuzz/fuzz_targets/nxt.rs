//! The NXT bridge's stream decoder on arbitrary bytes, whole, cut and a byte at a time: never
//! a panic, the same events each way, bounds kept, frames re-encoded to their own bytes
//! (`easyrobots_io::check::nxt`).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| easyrobots_io::check::nxt(data));
