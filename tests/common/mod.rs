//! Helpers shared by the integration tests: simulated campaigns made from the tiny spec.
#![allow(dead_code)]

pub mod simulated;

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
        .replace(
            "../../datasets/gliders/reference-miniature.toml",
            glider.to_str().unwrap(),
        )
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
        if noise {
            t
        } else {
            t.replace("pixel_sigma = 2.0", "pixel_sigma = 0.0")
        }
    })
}

/// The tiny spec with a ChArUco board of `cols` x `rows` squares of `cell_m`, markers of `marker_m`
/// (OpenCV's 4x4_50 dictionary), and `edit` applied on top.
pub fn charuco_variant(
    name: &str,
    cols: u32,
    rows: u32,
    cell_m: f64,
    marker_m: f64,
    edit: impl Fn(String) -> String,
) -> PathBuf {
    variant(name, |t| {
        edit(
            t.replace("kind = \"line-grid\"", "kind = \"charuco\"")
                .replace("cols = 18", &format!("cols = {cols}"))
                .replace("rows = 11", &format!("rows = {rows}"))
                .replace("cell_m = 0.08", &format!("cell_m = {cell_m}"))
                .replace(
                    "line_width_m = 0.01",
                    &format!("marker_m = {marker_m}\ndictionary = \"4x4_50\""),
                ),
        )
    })
}

/// The true pixel of every board corner of a campaign's calibration images
/// (truth/calib_corners.csv), by image name, in the board's corner order (row by row).
pub fn truth_corners(dir: &Path) -> std::collections::HashMap<String, Vec<(f64, f64)>> {
    let truth = glidelab::table::read_frame(&dir.join("truth/calib_corners.csv")).unwrap();
    let names = glidelab::table::column_str(&truth, "image").unwrap();
    let (u, v) = (
        glidelab::table::column_f64(&truth, "u_px").unwrap(),
        glidelab::table::column_f64(&truth, "v_px").unwrap(),
    );
    let mut by = std::collections::HashMap::<String, Vec<(f64, f64)>>::new();
    for i in 0..names.len() {
        by.entry(names[i].clone().unwrap())
            .or_default()
            .push((u[i].unwrap(), v[i].unwrap()));
    }
    by
}

/// Copies a folder tree.
pub fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(e.file_name()));
        } else {
            std::fs::copy(&p, to.join(e.file_name())).unwrap();
        }
    }
}
