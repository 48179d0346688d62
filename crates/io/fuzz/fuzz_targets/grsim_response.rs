//! `grsim::decode_response` (a simulator's `RobotControlResponse`) on arbitrary bytes: never a
//! panic, and the errors it yields are clean, bounded words (`easyrobots_io::check::grsim_response`).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| easyrobots_io::check::grsim_response(data));
