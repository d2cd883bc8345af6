#![no_main]
// A glider file as `solve`, `identify` and every campaign read it.
use libfuzzer_sys::fuzz_target;

#[path = "bodies.rs"]
mod bodies;

fuzz_target!(|data: &[u8]| bodies::glider_toml(data));
