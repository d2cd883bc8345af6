#![no_main]
// A camera file (OpenCV FileStorage YAML), as `track`, `map` and a batch's reuse read it.
use libfuzzer_sys::fuzz_target;

#[path = "bodies.rs"]
mod bodies;

fuzz_target!(|data: &[u8]| bodies::camera_yaml(data));
