//! Helpers shared by the integration tests: simulated campaigns made from the tiny spec.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use glidelab::synth::spec::load_campaign;
use glidelab::synth::{synthesize, SynthSummary};

pub const TINY: &str = "tests/specs/tiny.toml";

/// Cargo's scratch folder for integration tests.
pub fn tmp() -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
}

/// Writes a variant of the tiny spec (absolute glider path, its own name) with `edit` applied.
pub fn variant(name: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let glider = std::fs::canonicalize("datasets/gliders/reference-miniature.toml").unwrap();
    let text = std::fs::read_to_string(TINY)
        .unwrap()
        .replace("../../datasets/gliders/reference-miniature.toml", glider.to_str().unwrap())
        .replace("name = \"tiny\"", &format!("name = \"{name}\""));
    let p = tmp().join(format!("{name}.toml"));
    std::fs::write(&p, edit(text)).unwrap();
    p
}

/// Synthesises the campaign of `spec` into `out`.
pub fn make(spec: &Path, out: &Path) -> SynthSummary {
    let c = load_campaign(spec).unwrap();
    synthesize(&c, out, true).unwrap()
}

/// The tiny spec as a chessboard campaign (10 x 7 squares of 15 cm).
pub fn chess_variant(name: &str, noise: bool) -> PathBuf {
    variant(name, |t| {
        let t = t
            .replace("kind = \"line-grid\"", "kind = \"chessboard\"")
            .replace("cols = 18", "cols = 10")
            .replace("rows = 11", "rows = 7")
            .replace("cell_m = 0.08", "cell_m = 0.15");
        if noise { t } else { t.replace("pixel_sigma = 2.0", "pixel_sigma = 0.0") }
    })
}

