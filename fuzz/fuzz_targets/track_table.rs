#![no_main]
// A track (CSV, or Parquet when the input starts with Parquet's magic), as `segment` and a
use libfuzzer_sys::fuzz_target;

#[path = "bodies.rs"]
mod bodies;

fuzz_target!(|data: &[u8]| bodies::track_table(data));
