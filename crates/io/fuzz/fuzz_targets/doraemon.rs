//! `doraemon::parse` on arbitrary bytes: never a panic, and what is accepted keeps the
//! documented bounds (`easyrobots_io::check::doraemon`).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| easyrobots_io::check::doraemon(data));
