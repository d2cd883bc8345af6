#![no_main]
// segments.csv or summary.csv as `identify` reads them (the header says which).
use libfuzzer_sys::fuzz_target;

#[path = "bodies.rs"]
mod bodies;

fuzz_target!(|data: &[u8]| bodies::measurements(data));
