#![no_main]
// The campaign spec of `glidelab synth`: parsed and checked (nothing is rendered).
use libfuzzer_sys::fuzz_target;

#[path = "bodies.rs"]
mod bodies;

fuzz_target!(|data: &[u8]| bodies::synth_spec(data));
