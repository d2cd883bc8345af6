//! Tracking speed against decoding alone, on 720p and 1080p synthetic videos, measured in the same
//! run; and peak memory of `glidelab track` on a video and on one twice as long.
//!
//! `cargo bench --bench track` (about 6 minutes on 2 cores, most of it synthesising the videos,
//! which are kept in target/bench-track/ for later runs).

use std::path::{Path, PathBuf};
use std::process::Command;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use glidelab::camera::PlaneCamera;
use glidelab::synth::{spec::load_campaign, synthesize};
use glidelab::track::{decode_only, track_video, TrackOptions};
use opencv::prelude::*;
use opencv::videoio;

fn video(width: u32, height: u32) -> (PathBuf, PlaneCamera, f64) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let dir = root.join(format!("target/bench-track/{height}p"));
    let glider = root.join("datasets/gliders/reference-miniature.toml");
    let f = width as f64 * 0.5625;
    if !dir.join("trials.csv").exists() {
        let text = std::fs::read_to_string(root.join("tests/specs/tiny.toml"))
            .unwrap()
            .replace(
                "../../datasets/gliders/reference-miniature.toml",
                glider.to_str().unwrap(),
            )
            .replace("width_px = 640", &format!("width_px = {width}"))
            .replace("height_px = 360", &format!("height_px = {height}"))
            .replace("fps = 15", "fps = 30")
            .replace("fx_px = 360.0", &format!("fx_px = {f}"))
            .replace("fy_px = 360.0", &format!("fy_px = {f}"))
            .replace("cx_px = 321.0", &format!("cx_px = {}", width as f64 / 2.0 + 1.0))
            .replace("cy_px = 178.5", &format!("cy_px = {}", height as f64 / 2.0 - 1.5))
            .replace("views = 14", "views = 4");
        // One trial only.
        let text = text[..text.rfind("[[trials]]").unwrap()].to_string();
        std::fs::create_dir_all(&dir).unwrap();
        let spec = dir.with_extension("toml");
        std::fs::write(&spec, text).unwrap();
        synthesize(&load_campaign(&spec).unwrap(), &dir, true).unwrap();
    }
    let cam = PlaneCamera::read(&dir.join("truth/camera.yaml")).unwrap();
    let offset = std::fs::read_to_string(dir.join("campaign.toml"))
        .unwrap()
        .lines()
        .find_map(|l| l.strip_prefix("pitch_offset_deg = ").map(|v| v.trim().parse().unwrap()))
        .unwrap();
    (dir.join("trials/large_20g_7mm_r1/video.avi"), cam, offset)
}

/// The same video twice over, for the memory comparison.
fn doubled(src: &Path) -> PathBuf {
    let out = src.with_file_name("video_x2.avi");
    if out.exists() {
        return out;
    }
    let mut cap = videoio::VideoCapture::from_file(src.to_str().unwrap(), videoio::CAP_FFMPEG).unwrap();
    let size = opencv::core::Size::new(
        cap.get(videoio::CAP_PROP_FRAME_WIDTH).unwrap() as i32,
        cap.get(videoio::CAP_PROP_FRAME_HEIGHT).unwrap() as i32,
    );
    let fourcc = videoio::VideoWriter::fourcc('M', 'J', 'P', 'G').unwrap();
    let mut w = videoio::VideoWriter::new(out.to_str().unwrap(), fourcc, 30.0, size, true).unwrap();
    for _ in 0..2 {
        cap.set(videoio::CAP_PROP_POS_FRAMES, 0.0).unwrap();
        let mut f = opencv::core::Mat::default();
        while cap.read(&mut f).unwrap() {
            w.write(&f).unwrap();
        }
    }
    w.release().unwrap();
    out
}

fn peak_rss(video: &Path, dir: &Path) -> (f64, usize) {
    let out = Command::new(env!("CARGO_BIN_EXE_glidelab"))
        .args(["--json", "track"])
        .arg(video)
        .arg("--calib")
        .arg(dir.join("truth/camera.yaml"))
        .arg("-o")
        .arg(dir.join("bench_track.csv"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    (
        v["peak_rss_mb"].as_f64().unwrap(),
        v["frames_read"].as_u64().unwrap() as usize,
    )
}

fn bench(c: &mut Criterion) {
    for (w, h) in [(1280, 720), (1920, 1080)] {
        let (path, cam, offset) = video(w, h);
        let frames = decode_only(&path).unwrap();
        let mut g = c.benchmark_group(format!("video_{h}p"));
        g.sample_size(10);
        g.throughput(Throughput::Elements(frames as u64));
        g.bench_function("decode_only", |b| b.iter(|| decode_only(&path).unwrap()));
        let opts = TrackOptions {
            pitch_offset_deg: offset,
            ..Default::default()
        };
        g.bench_function("track", |b| b.iter(|| track_video(&path, &cam, &opts).unwrap()));
        g.finish();
        let dir = path.parent().unwrap().parent().unwrap().parent().unwrap();
        let long = doubled(&path);
        let (m1, n1) = peak_rss(&path, dir);
        let (m2, n2) = peak_rss(&long, dir);
        println!("{h}p peak memory of glidelab track: {m1:.0} MB for {n1} frames, {m2:.0} MB for {n2} frames");
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
