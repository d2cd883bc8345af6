#![no_main]
// Numbers with unit suffixes, ranges and lists, as the command line takes them.
use libfuzzer_sys::fuzz_target;

#[path = "bodies.rs"]
mod bodies;

fuzz_target!(|data: &[u8]| bodies::units(data));
