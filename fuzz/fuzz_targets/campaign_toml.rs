#![no_main]
// campaign.toml (with a fixed trials.csv beside it), as `batch` and `run` load a campaign.
use libfuzzer_sys::fuzz_target;

#[path = "bodies.rs"]
mod bodies;

fuzz_target!(|data: &[u8]| bodies::campaign_toml(data));
