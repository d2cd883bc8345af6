//! Tracking against the synthetic truth: positions, pitch, quality flags, and bad videos.

mod common;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use glidelab::calib::{write_calibration, CalibOptions};
use glidelab::campaign::Campaign;
use glidelab::camera::PlaneCamera;
use glidelab::table::{column_f64, column_str, read_frame};
use glidelab::artifact::{read_track, write_track, Quality, TrackRow};
use glidelab::track::{track_video, TrackOptions};
use opencv::core::{Mat, Point, Scalar, Size, CV_8UC3};
use opencv::prelude::*;
use opencv::{imgproc, videoio};

/// A campaign synthesised once per test binary, calibrated with glidelab's own calibration.
fn campaign(name: &'static str, edit: fn(String) -> String, cell: &'static OnceLock<(PathBuf, PlaneCamera)>) -> &'static (PathBuf, PlaneCamera) {
    cell.get_or_init(|| {
        let spec = common::variant(name, edit);
        let dir = common::tmp().join(name);
        common::make(&spec, &dir);
        let c = Campaign::load(&dir).unwrap();
        let cal = glidelab::pipeline::calibrate(&c, &CalibOptions::default()).unwrap();
        let cam_path = dir.join("camera.yaml");
        write_calibration(&cam_path, &cal, &glidelab::pipeline::board(&c).unwrap()).unwrap();
        (dir, PlaneCamera::read(&cam_path).unwrap())
    })
}

static TINY: OnceLock<(PathBuf, PlaneCamera)> = OnceLock::new();
static NARROW: OnceLock<(PathBuf, PlaneCamera)> = OnceLock::new();

fn tiny() -> &'static (PathBuf, PlaneCamera) {
    campaign("track-tiny", |t| t, &TINY)
}

/// The camera close to the plane (a 2.7 m wide view of a 5 m tank), so the glider enters and
/// leaves the view; and three times the bubbles.
fn narrow() -> &'static (PathBuf, PlaneCamera) {
    campaign("track-narrow", |t| t.replace("distance_m = 2.6", "distance_m = 1.5").replace("bubbles = 3.0", "bubbles = 10.0"), &NARROW)
}

struct Truth {
    u: Vec<f64>,
    v: Vec<f64>,
    x: Vec<f64>,
    z: Vec<f64>,
    pitch: Vec<f64>,
    visibility: Vec<String>,
}

fn truth(dir: &Path, trial: &str) -> Truth {
    let df = read_frame(&dir.join(format!("truth/trials/{trial}/frames.csv"))).unwrap();
    let f = |n: &str| column_f64(&df, n).unwrap().into_iter().map(|v| v.unwrap_or(f64::NAN)).collect::<Vec<_>>();
    Truth {
        u: f("u_px"),
        v: f("v_px"),
        x: f("x_m"),
        z: f("z_m"),
        pitch: f("pitch_deg"),
        visibility: column_str(&df, "visibility").unwrap().into_iter().map(|s| s.unwrap()).collect(),
    }
}

#[derive(Debug, Default)]
struct Score {
    in_view: usize,
    ok_in_view: usize,
    measured_while_out: usize,
    sq_px: f64,
    sq_m: f64,
    sq_deg: f64,
    n: usize,
}

impl Score {
    fn add(&mut self, rows: &[TrackRow], t: &Truth) {
        assert_eq!(rows.len(), t.u.len(), "one track row per video frame");
        for (r, i) in rows.iter().zip(0..) {
            let full = t.visibility[i] == "full";
            if full {
                self.in_view += 1;
            }
            if t.visibility[i] == "out" && r.quality.measured() {
                self.measured_while_out += 1;
            }
            if r.quality != Quality::Ok || !full {
                continue;
            }
            self.ok_in_view += 1;
            self.sq_px += (r.u_px.unwrap() - t.u[i]).powi(2) + (r.v_px.unwrap() - t.v[i]).powi(2);
            self.sq_m += (r.x_m.unwrap() - t.x[i]).powi(2) + (r.z_m.unwrap() - t.z[i]).powi(2);
            let d = (r.pitch_deg.unwrap() - t.pitch[i] + 180.0).rem_euclid(360.0) - 180.0;
            self.sq_deg += d * d;
            self.n += 1;
        }
    }
    fn check(&self, what: &str) {
        let rms = |s: f64| (s / self.n as f64).sqrt();
        let ok = self.ok_in_view as f64 / self.in_view as f64;
        eprintln!(
            "{what}: centroid {:.3} px, tank {:.2} mm, pitch {:.2} deg RMS over {} frames; {:.2} % of in-view frames ok",
            rms(self.sq_px),
            1e3 * rms(self.sq_m),
            rms(self.sq_deg),
            self.n,
            100.0 * ok
        );
        assert!(rms(self.sq_px) <= 0.3, "{what}: centroid error {:.3} px RMS", rms(self.sq_px));
        assert!(rms(self.sq_m) <= 0.002, "{what}: tank position error {:.2} mm RMS", 1e3 * rms(self.sq_m));
        assert!(rms(self.sq_deg) <= 1.0, "{what}: pitch error {:.2} deg RMS", rms(self.sq_deg));
        assert!(ok >= 0.99, "{what}: only {:.2} % of in-view frames ok", 100.0 * ok);
        assert_eq!(self.measured_while_out, 0, "{what}: a track where the truth has no glider (bubbles?)");
    }
}

fn track_campaign(dir: &Path, cam: &PlaneCamera) -> Score {
    let c = Campaign::load(dir).unwrap();
    let opts = glidelab::pipeline::track_options(&c);
    let mut score = Score::default();
    for t in &c.trials {
        let (rows, summary) = track_video(&t.video, cam, &opts).unwrap();
        assert!(summary.truncated.is_none(), "{}: {:?}", t.trial_id, summary.truncated);
        score.add(&rows, &truth(dir, &t.trial_id));
    }
    score
}

#[test]
fn tracks_the_tiny_campaign_to_a_fraction_of_a_pixel() {
    let (dir, cam) = tiny();
    track_campaign(dir, cam).check("tiny campaign");
}

#[test]
fn follows_the_glider_in_and_out_of_a_narrow_view_among_bubbles() {
    let (dir, cam) = narrow();
    let c = Campaign::load(dir).unwrap();
    let score = track_campaign(dir, cam);
    score.check("narrow view");
    // The glider starts outside this view: the first frames are out of view, and a stretch of
    // frames at the end too (it glides out at the far side).
    let (rows, _) = track_video(&c.trials[0].video, cam, &glidelab::pipeline::track_options(&c)).unwrap();
    assert_eq!(rows[0].quality, Quality::OutOfView);
    assert_eq!(rows.last().unwrap().quality, Quality::OutOfView);
    assert!(rows.iter().any(|r| r.quality == Quality::Partial), "entering the view is partial");
}

#[test]
fn track_files_round_trip_in_csv_and_parquet() {
    let (dir, cam) = tiny();
    let c = Campaign::load(dir).unwrap();
    let (rows, _) = track_video(&c.trials[0].video, cam, &glidelab::pipeline::track_options(&c)).unwrap();
    let out = common::tmp().join("track-roundtrip/track.csv");
    std::fs::create_dir_all(out.parent().unwrap()).unwrap();
    write_track(&rows, &out).unwrap();
    let back = read_track(&out).unwrap();
    let pq = read_track(&out.with_extension("parquet")).unwrap();
    assert_eq!(back.len(), rows.len());
    assert_eq!(pq, rows);
    for (a, b) in back.iter().zip(&rows) {
        assert_eq!(a.quality, b.quality);
        assert!((a.x_m.unwrap() - b.x_m.unwrap()).abs() < 1e-9);
    }
}

/// Writes a video of `frames` frames drawn by `draw`.
fn write_video(path: &Path, fps: f64, frames: usize, draw: impl Fn(usize, &mut Mat)) {
    let fourcc = videoio::VideoWriter::fourcc('M', 'J', 'P', 'G').unwrap();
    let mut w = videoio::VideoWriter::new(path.to_str().unwrap(), fourcc, fps, Size::new(640, 360), true).unwrap();
    for i in 0..frames {
        let mut m = Mat::new_rows_cols_with_default(360, 640, CV_8UC3, Scalar::all(150.0)).unwrap();
        draw(i, &mut m);
        w.write(&m).unwrap();
    }
    w.release().unwrap();
}

#[test]
fn a_video_of_bubbles_and_no_glider_is_an_error_not_an_empty_track() {
    let (_, cam) = tiny();
    let p = common::tmp().join("no-glider.avi");
    write_video(&p, 15.0, 60, |i, m| {
        for k in 0..6 {
            let c = Point::new(60 + 100 * k, 340 - 5 * i as i32 + 13 * k);
            imgproc::circle(m, c, 5, Scalar::all(200.0), -1, imgproc::LINE_AA, 0).unwrap();
        }
    });
    let e = track_video(&p, cam, &TrackOptions::default()).unwrap_err().to_string();
    assert!(e.contains("no-glider.avi") && e.contains("no glider found"), "{e}");
}

#[test]
fn unreadable_and_mismatched_videos_are_named() {
    let (dir, cam) = tiny();
    let bad = common::tmp().join("not-a-video.avi");
    std::fs::write(&bad, "this is text").unwrap();
    let e = track_video(&bad, cam, &TrackOptions::default()).unwrap_err().to_string();
    assert!(e.contains("not-a-video.avi"), "{e}");
    let e = track_video(&common::tmp().join("missing.avi"), cam, &TrackOptions::default()).unwrap_err().to_string();
    assert!(e.contains("missing.avi") && e.contains("no such"), "{e}");
    // A camera file for another frame size.
    let mut other = *cam;
    other.intrinsics.width_px = 1280;
    other.intrinsics.height_px = 720;
    let video = Campaign::load(dir).unwrap().trials[0].video.clone();
    let e = track_video(&video, &other, &TrackOptions::default()).unwrap_err().to_string();
    assert!(e.contains("640x360") && e.contains("1280x720"), "{e}");
}

#[test]
fn a_truncated_video_is_tracked_up_to_where_it_breaks_and_says_so() {
    let (dir, cam) = tiny();
    let c = Campaign::load(dir).unwrap();
    let video = &c.trials[0].video;
    let bytes = std::fs::read(video).unwrap();
    let cut = common::tmp().join("truncated.avi");
    std::fs::write(&cut, &bytes[..bytes.len() * 6 / 10]).unwrap();
    let (full, _) = track_video(video, cam, &glidelab::pipeline::track_options(&c)).unwrap();
    let (rows, summary) = track_video(&cut, cam, &glidelab::pipeline::track_options(&c)).unwrap();
    let msg = summary.truncated.expect("the summary reports the truncation");
    eprintln!("{msg}");
    assert!(rows.len() > full.len() / 2 && rows.len() < full.len(), "{} of {} frames", rows.len(), full.len());
    assert!(msg.contains(&format!("{}", rows.len() - 1)), "the message names the last frame read: {msg}");
    // What was read is tracked as well as in the whole video.
    let same = rows.iter().zip(&full).filter(|(a, b)| a.quality == b.quality && (a.x_m.unwrap_or(0.0) - b.x_m.unwrap_or(0.0)).abs() < 1e-3).count();
    assert!(same as f64 > 0.98 * rows.len() as f64, "{same} of {} frames agree with the whole video's track", rows.len());
}

#[test]
fn the_fps_flag_overrides_the_container() {
    let (dir, cam) = tiny();
    let c = Campaign::load(dir).unwrap();
    let video = &c.trials[0].video;
    let opts = TrackOptions { fps: Some(30.0), ..glidelab::pipeline::track_options(&c) };
    let (rows, summary) = track_video(video, cam, &opts).unwrap();
    assert_eq!(summary.fps, 30.0);
    assert!((rows[45].t_s - 1.5).abs() < 1e-12);
    let opts = TrackOptions { fps: None, ..glidelab::pipeline::track_options(&c) };
    let (rows, summary) = track_video(video, cam, &opts).unwrap();
    assert_eq!(summary.fps, 15.0, "the tiny campaign's container says 15 fps");
    assert!((rows[45].t_s - 3.0).abs() < 1e-12);
    let e = track_video(video, cam, &TrackOptions { fps: Some(-1.0), ..Default::default() }).unwrap_err().to_string();
    assert!(e.contains("--fps"), "{e}");
}

/// Dropped and repeated frames (tests/data/dropped-frames/README.md): every row's time is its
/// frame's true time from the container's timestamps, and the summary says what it found.
#[test]
fn dropped_and_repeated_frames_keep_their_true_times() {
    let dir = Path::new("tests/data/dropped-frames");
    let cam = glidelab::camera::PlaneCamera::read(&dir.join("camera.yaml")).unwrap();
    let (rows, summary) = track_video(&dir.join("video.mkv"), &cam, &TrackOptions::default()).unwrap();
    assert_eq!(summary.fps, 15.0);
    let mut kept: Vec<usize> = (0..220).filter(|i| !(150..160).contains(i)).collect();
    kept.insert(kept.iter().position(|&i| i == 200).unwrap(), 200);
    assert_eq!(rows.len(), kept.len());
    let worst = rows.iter().zip(&kept).map(|(r, &i)| (r.t_s - i as f64 / 15.0).abs()).fold(0.0, f64::max);
    assert!(worst < 1.5e-3, "times off by up to {worst} s");
    let note = summary.timing.expect("the uneven timestamps are reported");
    assert!(note.contains("1 gaps") && note.contains("1 repeated"), "{note}");
    assert!(summary.truncated.is_none(), "{:?}", summary.truncated);
    assert!(rows.iter().filter(|r| r.quality == Quality::Ok).count() > 180);
}
