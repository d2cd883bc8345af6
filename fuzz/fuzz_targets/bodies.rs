//! The fuzz targets' bodies, one function per parser of user input. The fuzz targets (cargo
//! fuzz, beside this file) call them on libFuzzer's inputs; tests/fuzz_corpus.rs calls them on the
//! seed corpora and every regression input, so that CI replays both in seconds. A body may fail
//! with an error (that is the point); it must never panic, hang or allocate without bound.

#![allow(dead_code)] // each fuzz target uses one body; the corpus replay uses them all

use std::path::PathBuf;
use std::sync::OnceLock;

use glidelab::units::{parse_list, parse_quantity, parse_range, Dim};

/// A scratch folder per process (the parsers under test read files, as glidelab does).
fn scratch() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("glidelab-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    })
}

/// Writes `data` to `name` in the scratch folder and returns its path.
fn file(name: &str, data: &[u8]) -> PathBuf {
    let p = scratch().join(name);
    std::fs::write(&p, data).unwrap();
    p
}

/// A fuzz target: its name and the body that reads one input.
pub type Target = (&'static str, fn(&[u8]));

/// Every target by name, for the corpus replay.
pub const TARGETS: [Target; 9] = [
    ("glider_toml", glider_toml),
    ("campaign_toml", campaign_toml),
    ("synth_spec", synth_spec),
    ("board_toml", board_toml),
    ("onboard_log", onboard_log),
    ("camera_yaml", camera_yaml),
    ("track_table", track_table),
    ("measurements", measurements),
    ("units", units),
];

/// A glider file as `solve`, `identify` and every campaign read it.
pub fn glider_toml(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(f) = glidelab::model::GliderFile::parse(text) {
            for w in f.wings.keys() {
                let _ = f.glider(w);
            }
            let _ = glidelab::model::GliderFile::parse(&f.to_toml());
        }
    }
}

/// campaign.toml (with a fixed trials.csv beside it), as `batch` and `run` load a campaign.
pub fn campaign_toml(data: &[u8]) {
    file(
        "trials.csv",
        b"trial_id,wing,m0_kg,rp1_m,repeat,video,log\nt1,large,0.02,0.006,1,t1.avi,t1.csv\n",
    );
    let p = file("campaign.toml", data);
    if let Ok(c) = glidelab::campaign::Campaign::load(&p) {
        let _ = c.log_mapping();
        let _ = glidelab::pipeline::segment_options(&c);
        let glider = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../datasets/gliders/reference-miniature.toml"
        );
        if let Ok(g) = glidelab::model::GliderFile::load(std::path::Path::new(glider)) {
            let _ = glidelab::pipeline::track_options(&c, &g);
        }
    }
}

/// The campaign spec of `glidelab synth`: parsed and checked (nothing is rendered).
pub fn synth_spec(data: &[u8]) {
    let glider = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../datasets/gliders/reference-miniature.toml"
    );
    let text = String::from_utf8_lossy(data).replace("@GLIDER@", glider);
    let p = file("spec.toml", text.as_bytes());
    if let Ok(c) = glidelab::synth::spec::load_campaign(&p) {
        let _ = c.spec.plan();
    }
}

/// A board file (calib/*.toml), as `calibrate` reads it.
pub fn board_toml(data: &[u8]) {
    let p = file("board.toml", data);
    if let Ok(b) = glidelab::calib::load_board(&p) {
        let _ = b.corner_points();
    }
}

/// An onboard log through the standard column mapping (and one that reads depth in cm), as a batch
/// reads every trial's log.
pub fn onboard_log(data: &[u8]) {
    let p = file("log.csv", data);
    let standard = glidelab::onboard::LogMapping::standard();
    let _ = glidelab::onboard::read_log(&p, &standard, 9810.0);
    let depth = glidelab::onboard::LogMapping {
        pressure: None,
        depth: Some("depth".into()),
        depth_unit: "cm".into(),
        ..standard
    };
    let _ = glidelab::onboard::read_log(&p, &depth, 9810.0);
}

/// A camera file (OpenCV FileStorage YAML), as `track`, `map` and a batch's reuse read it.
pub fn camera_yaml(data: &[u8]) {
    let p = file("camera.yaml", data);
    if let Ok(cam) = glidelab::camera::PlaneCamera::read(&p) {
        let _ = cam.project(&[(1.0, 0.5)]);
    }
}

/// A track (CSV, or Parquet when the input starts with Parquet's magic), as `segment` and a
/// batch's reuse read it; then segmented.
pub fn track_table(data: &[u8]) {
    // Under libFuzzer a panic aborts before glidelab can catch it, and polars' Parquet reader
    // panics on damaged files (read_frame turns that into an error, which the corpus replay
    // checks): fuzz the CSV path there.
    if cfg!(fuzzing) && data.starts_with(b"PAR1") {
        return;
    }
    let name = if data.starts_with(b"PAR1") {
        "track.parquet"
    } else {
        "track.csv"
    };
    let p = file(name, data);
    if let Ok(rows) = glidelab::artifact::read_track(&p) {
        let _ = glidelab::segment::segment(&rows, None, &glidelab::segment::SegmentOptions::default());
    }
}

/// segments.csv or summary.csv as `identify` reads them (the header says which).
pub fn measurements(data: &[u8]) {
    let p = file("segments.csv", data);
    for wing in ["large", "small"] {
        let _ = glidelab::identify::load_measurements(&p, wing, glidelab::identify::PitchSource::Any);
    }
}

/// Numbers with unit suffixes, ranges and lists, as the command line takes them.
pub fn units(data: &[u8]) {
    if let Ok(s) = std::str::from_utf8(data) {
        for dim in [
            Dim::Mass,
            Dim::Length,
            Dim::Angle,
            Dim::Speed,
            Dim::Time,
            Dim::Dimensionless,
        ] {
            let _ = parse_quantity(s, dim);
            if let Ok(r) = parse_range(s, dim) {
                assert!(!r.is_empty());
            }
            let _ = parse_list(s, dim);
        }
    }
}
