#![no_main]
// A board file (calib/*.toml), as `calibrate` reads it.
use libfuzzer_sys::fuzz_target;

#[path = "bodies.rs"]
mod bodies;

fuzz_target!(|data: &[u8]| bodies::board_toml(data));
