#![no_main]
// An onboard log through the standard column mapping (and one that reads depth in cm), as a batch
use libfuzzer_sys::fuzz_target;

#[path = "bodies.rs"]
mod bodies;

fuzz_target!(|data: &[u8]| bodies::onboard_log(data));
