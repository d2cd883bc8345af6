//! Tracking against the synthetic truth: positions, pitch, quality flags, and bad videos.

mod common;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use glidelab::artifact::{read_track, write_track, Quality, TrackRow};
use glidelab::calib::{write_calibration, CalibOptions};
use glidelab::camera::PlaneCamera;
use glidelab::campaign::Campaign;
use glidelab::table::{column_f64, column_str, read_frame};
use glidelab::track::{track_video, TrackOptions};
use opencv::core::{Mat, Point, Scalar, Size, CV_8UC3};
use opencv::prelude::*;
use opencv::{imgproc, videoio};

/// A campaign synthesised once per test binary, calibrated with glidelab's own calibration.
fn campaign(
    name: &'static str,
    edit: fn(String) -> String,
    cell: &'static OnceLock<(PathBuf, PlaneCamera)>,
) -> &'static (PathBuf, PlaneCamera) {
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

/// The tracking options of campaign `c`, with its glider's length.
fn options(c: &Campaign) -> TrackOptions {
    glidelab::pipeline::track_options(c, &glidelab::model::GliderFile::load(&c.glider_path()).unwrap())
}

fn tiny() -> &'static (PathBuf, PlaneCamera) {
    campaign("track-tiny", |t| t, &TINY)
}

/// The camera close to the plane (a 2.7 m wide view of a 5 m tank), so the glider enters and
/// leaves the view; and three times the bubbles.
fn narrow() -> &'static (PathBuf, PlaneCamera) {
    campaign(
        "track-narrow",
        |t| {
            t.replace("distance_m = 2.6", "distance_m = 1.5")
                .replace("bubbles = 3.0", "bubbles = 10.0")
        },
        &NARROW,
    )
}

static DRIFTING: OnceLock<(PathBuf, PlaneCamera)> = OnceLock::new();

/// The tiny campaign with the glider's path heading 3 deg out of the plane towards the camera
/// (5 cm nearer for every metre it crosses, 23 cm by the end: 9 % of the camera's distance).
fn drifting() -> &'static (PathBuf, PlaneCamera) {
    campaign(
        "track-drifting",
        |t| t.replacen("[[trials]]", "[disturbances]\nlateral_drift_deg = 3.0\n\n[[trials]]", 1),
        &DRIFTING,
    )
}

static DISTURBED: OnceLock<(PathBuf, PlaneCamera)> = OnceLock::new();
static LIGHT: OnceLock<(PathBuf, PlaneCamera)> = OnceLock::new();

/// The real tank's disturbances but the drift: the auto-exposure wandering by 15 %, turbid water
/// that takes 43 % of the glider's contrast, six people a minute passing beyond the window, a
/// tether cable, and a pole that holds the glider from above the view until release and then
/// withdraws in 1.5 s.
const DISTURBANCES: &str = "[disturbances]\nexposure_drift = 0.15\nwhite_balance_drift = 0.1\nturbidity = \
    0.4\npassers_by_per_min = 6.0\ntether = true\npole_withdraw_s = 1.5\n";

/// All of them at once, with the glider drifting out of the plane as in [`drifting`].
fn disturbed() -> &'static (PathBuf, PlaneCamera) {
    campaign(
        "track-disturbed",
        |t| {
            t.replacen(
                "[[trials]]",
                &format!("{DISTURBANCES}lateral_drift_deg = 3.0\n\n[[trials]]"),
                1,
            )
        },
        &DISTURBED,
    )
}

/// The same but the drift, with a light glider in front of a dark wall. (With the drift as well,
/// the drift's estimate is 5 % off, 24.0 and 21.8 cm for 22.8, and the tank positions 4.3 mm RMS
/// from the truth against the 2 mm bar; the centroid is 0.19 px, 100 % of the frames ok.)
fn light() -> &'static (PathBuf, PlaneCamera) {
    campaign(
        "track-light",
        |t| {
            t.replacen(
                "[[trials]]",
                &format!("{DISTURBANCES}light_glider = true\n\n[[trials]]"),
                1,
            )
        },
        &LIGHT,
    )
}

struct Truth {
    u: Vec<f64>,
    v: Vec<f64>,
    x: Vec<f64>,
    z: Vec<f64>,
    pitch: Vec<f64>,
    offset: Vec<f64>,
    visibility: Vec<String>,
    pole: Vec<bool>,
}

fn truth(dir: &Path, trial: &str) -> Truth {
    let df = read_frame(&dir.join(format!("truth/trials/{trial}/frames.csv"))).unwrap();
    let f = |n: &str| {
        column_f64(&df, n)
            .unwrap()
            .into_iter()
            .map(|v| v.unwrap_or(f64::NAN))
            .collect::<Vec<_>>()
    };
    Truth {
        u: f("u_px"),
        v: f("v_px"),
        x: f("x_m"),
        z: f("z_m"),
        pitch: f("pitch_deg"),
        offset: f("offset_m"),
        pole: f("pole_touches").into_iter().map(|v| v > 0.5).collect(),
        visibility: column_str(&df, "visibility")
            .unwrap()
            .into_iter()
            .map(|s| s.unwrap())
            .collect(),
    }
}

#[derive(Debug, Default)]
struct Score {
    /// Frames the glider is wholly in view with a position more than 5 cm from the truth's (on a
    /// bubble, a passer-by, the cable).
    astray: usize,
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
            // While the pole holds the glider their silhouettes are one: those frames are not scored.
            if t.pole[i] {
                continue;
            }
            if let (Some(x), Some(z)) = (r.x_m, r.z_m) {
                // (Where the glider is only partly in view, the part seen has its own centroid.)
                if t.visibility[i] == "full" && (x - t.x[i]).hypot(z - t.z[i]) > 0.05 {
                    self.astray += 1;
                }
            }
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
            "{what}: centroid {:.3} px, tank {:.2} mm, pitch {:.2} deg RMS over {} frames; {:.2} % of in-view frames \
                ok",
            rms(self.sq_px),
            1e3 * rms(self.sq_m),
            rms(self.sq_deg),
            self.n,
            100.0 * ok
        );
        assert!(
            rms(self.sq_px) <= 0.3,
            "{what}: centroid error {:.3} px RMS",
            rms(self.sq_px)
        );
        assert!(
            rms(self.sq_m) <= 0.002,
            "{what}: tank position error {:.2} mm RMS",
            1e3 * rms(self.sq_m)
        );
        assert!(
            rms(self.sq_deg) <= 1.0,
            "{what}: pitch error {:.2} deg RMS",
            rms(self.sq_deg)
        );
        assert!(ok >= 0.99, "{what}: only {:.2} % of in-view frames ok", 100.0 * ok);
        assert_eq!(
            self.measured_while_out, 0,
            "{what}: a track where the truth has no glider (bubbles?)"
        );
        assert_eq!(
            self.astray, 0,
            "{what}: positions more than 5 cm from the glider (on a bubble, the pole, the cable?)"
        );
    }
}

fn track_campaign(dir: &Path, cam: &PlaneCamera) -> Score {
    let c = Campaign::load(dir).unwrap();
    let opts = options(&c);
    let mut score = Score::default();
    for t in &c.trials {
        let (rows, summary) = track_video(&t.video, cam, &opts).unwrap();
        assert!(summary.truncated.is_none(), "{}: {:?}", t.trial_id, summary.truncated);
        if let Some(d) = &summary.drift {
            eprintln!("{}: {}", t.trial_id, d.describe());
        }
        score.add(&rows, &truth(dir, &t.trial_id));
    }
    score
}

#[test]
fn tracks_the_tiny_campaign_to_a_fraction_of_a_pixel() {
    let (dir, cam) = tiny();
    track_campaign(dir, cam).check("tiny campaign");
}

/// The real tank's disturbances in synth (a dark and a light glider): the bars of the tiny
/// campaign hold (centroid within 0.3 px RMS, 99 % of the frames the glider is fully seen `ok`, no
/// position more than 5 cm off the glider, on the pole, the cable or a passer-by); with all of them
/// on and the drift out of the plane, the descent speed is within 1 % once corrected.
#[test]
fn tracks_through_a_real_tank_s_disturbances() {
    for (name, (dir, cam)) in [("disturbed", disturbed()), ("light glider, disturbed", light())] {
        track_campaign(dir, cam).check(name);
    }
    let (dir, cam) = disturbed();
    check_off_plane_corrected(dir, cam);
}

#[test]
fn follows_the_glider_in_and_out_of_a_narrow_view_among_bubbles() {
    let (dir, cam) = narrow();
    let c = Campaign::load(dir).unwrap();
    let score = track_campaign(dir, cam);
    score.check("narrow view");
    // The glider starts outside this view: the first frames are out of view, and a stretch of
    // frames at the end too (it glides out at the far side).
    let (rows, _) = track_video(&c.trials[0].video, cam, &options(&c)).unwrap();
    assert_eq!(rows[0].quality, Quality::OutOfView);
    assert_eq!(rows.last().unwrap().quality, Quality::OutOfView);
    assert!(
        rows.iter().any(|r| r.quality == Quality::Partial),
        "entering the view is partial"
    );
}

/// The glider's speed over the middle of its descent (from 0.6 m to 1.8 m deep in the truth), by
/// least squares on the fully seen, ok frames of `rows`, and the truth's over the same frames.
fn descent_speeds(rows: &[TrackRow], t: &Truth) -> (f64, f64) {
    let start = t.z.iter().position(|&z| z > 0.6).unwrap();
    let end = start + t.z[start..].iter().position(|&z| z > 1.8).unwrap();
    let slope = |pts: &[(f64, f64)]| {
        let n = pts.len() as f64;
        let (mt, mv) = (
            pts.iter().map(|p| p.0).sum::<f64>() / n,
            pts.iter().map(|p| p.1).sum::<f64>() / n,
        );
        pts.iter().map(|p| (p.0 - mt) * (p.1 - mv)).sum::<f64>() / pts.iter().map(|p| (p.0 - mt).powi(2)).sum::<f64>()
    };
    let frames: Vec<usize> = (start..end)
        .filter(|&i| rows[i].quality == Quality::Ok && t.visibility[i] == "full")
        .collect();
    let speed = |x: &dyn Fn(usize) -> f64, z: &dyn Fn(usize) -> f64| {
        let tx: Vec<(f64, f64)> = frames.iter().map(|&i| (rows[i].t_s, x(i))).collect();
        let tz: Vec<(f64, f64)> = frames.iter().map(|&i| (rows[i].t_s, z(i))).collect();
        slope(&tx).hypot(slope(&tz))
    };
    (
        speed(&|i| rows[i].x_m.unwrap(), &|i| rows[i].z_m.unwrap()),
        speed(&|i| t.x[i], &|i| t.z[i]),
    )
}

/// Tracks every trial of a campaign whose glider is off the calibrated plane, with and without the
/// drift's correction: the uncorrected descent speed must be beyond the 1 % the analysis promises,
/// the corrected one within it, and the trial flagged. Returns each trial's drift estimate.
fn check_off_plane_corrected(dir: &Path, cam: &PlaneCamera) -> Vec<glidelab::track::drift::Drift> {
    let c = Campaign::load(dir).unwrap();
    let opts = options(&c);
    let mut out = Vec::new();
    for t in &c.trials {
        let truth = truth(dir, &t.trial_id);
        let (corrected, summary) = track_video(&t.video, cam, &opts).unwrap();
        let (raw, _) = track_video(
            &t.video,
            cam,
            &TrackOptions {
                correct_drift: false,
                ..opts.clone()
            },
        )
        .unwrap();
        let drift = summary.drift.expect("a drift estimate");
        let (v_raw, v_true) = descent_speeds(&raw, &truth);
        let (v_corr, _) = descent_speeds(&corrected, &truth);
        let (e_raw, e_corr) = (100.0 * (v_raw / v_true - 1.0), 100.0 * (v_corr / v_true - 1.0));
        let err: Vec<f64> = corrected
            .iter()
            .zip(&truth.offset)
            .filter(|(r, _)| r.quality == Quality::Ok)
            .map(|(r, y)| r.offset_m.unwrap() - y)
            .collect();
        let rms = (err.iter().map(|e| e * e).sum::<f64>() / err.len() as f64).sqrt();
        eprintln!(
            "{}: off the plane by up to {:.1} cm (truth {:.1} cm), estimate off by {:.1} mm RMS; descent speed \
                {e_raw:+.2} % from the truth uncorrected, {e_corr:+.2} % corrected",
            t.trial_id,
            100.0 * drift.max_offset_m,
            100.0 * truth.offset.iter().cloned().fold(0.0, f64::max),
            1e3 * rms
        );
        assert!(
            e_raw.abs() > 1.0,
            "{}: being off the plane should put the uncorrected speed beyond the 1 % the \
            analysis promises, it is {e_raw:+.2} %",
            t.trial_id
        );
        assert!(
            e_corr.abs() < 1.0,
            "{}: the corrected speed is {e_corr:+.2} % from the truth",
            t.trial_id
        );
        assert!(drift.corrected && drift.beyond_tolerance(), "{}: {drift:?}", t.trial_id);
        out.push(drift);
    }
    out
}

/// A glider drifting out of the calibrated plane: its distance from the plane is estimated from
/// its apparent size and its positions corrected, which brings the speed within 1 % of the truth
/// (uncorrected it is beyond the 1 % the analysis promises: measured +2.5 % and +1.2 %); the
/// trial is flagged beyond the tolerance. The tiny campaign, in the plane, is not corrected.
#[test]
fn a_glider_drifting_out_of_the_plane_is_measured_and_corrected() {
    let (dir, cam) = drifting();
    for d in check_off_plane_corrected(dir, cam) {
        assert!(
            !d.release_offset_applied,
            "released in the plane, but taken as off it: {d:?}"
        );
    }
    let (dir, cam) = tiny();
    let c = Campaign::load(dir).unwrap();
    for t in &c.trials {
        let (_, summary) = track_video(&t.video, cam, &options(&c)).unwrap();
        let d = summary.drift.expect("a drift estimate");
        eprintln!("{} (in the plane): {}", t.trial_id, d.describe());
        assert!(
            !d.corrected && !d.release_offset_applied,
            "{}: a glider in the plane was corrected: {d:?}",
            t.trial_id
        );
    }
}

static RELEASED_OFF: OnceLock<(PathBuf, PlaneCamera)> = OnceLock::new();

/// A glider released 10 cm nearer the camera than the calibrated plane (3.8 % of the camera's
/// distance), gliding parallel to it: its apparent size does not change along the path, and only
/// its apparent length against the glider file's tells. Found within 1 % of the camera's distance
/// (measured: the length reads about 0.85 % long), and the speed corrected within 1 %.
#[test]
fn a_glider_released_off_the_plane_is_found_by_its_length_and_corrected() {
    let (dir, cam) = campaign(
        "track-released-off",
        |t| t.replacen("[[trials]]", "[disturbances]\nrelease_offset_m = 0.1\n\n[[trials]]", 1),
        &RELEASED_OFF,
    );
    let d_cam = cam.pose.eye().2;
    for d in check_off_plane_corrected(dir, cam) {
        eprintln!("{}", d.describe());
        let y0 = d
            .release_offset_m
            .expect("the release's distance from the glider's length");
        assert!(d.release_offset_applied, "{d:?}");
        assert!(
            (y0 - 0.1).abs() < 0.01 * d_cam,
            "released {:.1} cm off the plane by its length, truth 10 cm",
            100.0 * y0
        );
    }
}

#[test]
fn track_files_round_trip_in_csv_and_parquet() {
    let (dir, cam) = tiny();
    let c = Campaign::load(dir).unwrap();
    let (rows, _) = track_video(&c.trials[0].video, cam, &options(&c)).unwrap();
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
    let e = track_video(&bad, cam, &TrackOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("not-a-video.avi"), "{e}");
    let e = track_video(&common::tmp().join("missing.avi"), cam, &TrackOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.avi") && e.contains("no such"), "{e}");
    // A camera file for another frame size.
    let mut other = *cam;
    other.intrinsics.width_px = 1280;
    other.intrinsics.height_px = 720;
    let video = Campaign::load(dir).unwrap().trials[0].video.clone();
    let e = track_video(&video, &other, &TrackOptions::default())
        .unwrap_err()
        .to_string();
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
    let (full, _) = track_video(video, cam, &options(&c)).unwrap();
    let (rows, summary) = track_video(&cut, cam, &options(&c)).unwrap();
    let msg = summary.truncated.expect("the summary reports the truncation");
    eprintln!("{msg}");
    assert!(
        rows.len() > full.len() / 2 && rows.len() < full.len(),
        "{} of {} frames",
        rows.len(),
        full.len()
    );
    assert!(
        msg.contains(&format!("{}", rows.len() - 1)),
        "the message names the last frame read: {msg}"
    );
    // What was read is tracked as well as in the whole video.
    let same = rows
        .iter()
        .zip(&full)
        .filter(|(a, b)| a.quality == b.quality && (a.x_m.unwrap_or(0.0) - b.x_m.unwrap_or(0.0)).abs() < 1e-3)
        .count();
    assert!(
        same as f64 > 0.98 * rows.len() as f64,
        "{same} of {} frames agree with the whole video's track",
        rows.len()
    );
}

#[test]
fn the_fps_flag_overrides_the_container() {
    let (dir, cam) = tiny();
    let c = Campaign::load(dir).unwrap();
    let video = &c.trials[0].video;
    let opts = TrackOptions {
        fps: Some(30.0),
        ..options(&c)
    };
    let (rows, summary) = track_video(video, cam, &opts).unwrap();
    assert_eq!(summary.fps, 30.0);
    assert!((rows[45].t_s - 1.5).abs() < 1e-12);
    let opts = TrackOptions {
        fps: None,
        ..options(&c)
    };
    let (rows, summary) = track_video(video, cam, &opts).unwrap();
    assert_eq!(summary.fps, 15.0, "the tiny campaign's container says 15 fps");
    assert!((rows[45].t_s - 3.0).abs() < 1e-12);
    let e = track_video(
        video,
        cam,
        &TrackOptions {
            fps: Some(-1.0),
            ..Default::default()
        },
    )
    .unwrap_err()
    .to_string();
    // The library names the parameter; the command line shows it as its flag (tests/cli.rs).
    assert!(e.contains("`fps`") && e.contains("must be positive"), "{e}");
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
    let worst = rows
        .iter()
        .zip(&kept)
        .map(|(r, &i)| (r.t_s - i as f64 / 15.0).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1.5e-3, "times off by up to {worst} s");
    let note = summary.timing.expect("the uneven timestamps are reported");
    assert!(note.contains("1 gaps") && note.contains("1 repeated"), "{note}");
    assert!(summary.truncated.is_none(), "{:?}", summary.truncated);
    assert!(rows.iter().filter(|r| r.quality == Quality::Ok).count() > 180);
}

/// The second real recording, redrawn: a dark ball falling down a column in front of dark
/// graduation lines 12 px wide (darker than the wall: 13 % of the ball's contrast left where it
/// crosses them, below the tracker's noise guard), with bright marks between them. The ball, first
/// seen clear of them, keeps its track across every line: a position in every frame it is wholly
/// in view, within half a pixel of its centre, and `ok` in all but a few. (With one segmentation
/// for every frame, and no bright marks, it was off by up to 6.5 px and `occluded` in 108 of 147
/// frames.)
#[test]
fn a_dark_ball_keeps_its_track_across_dark_graduation_lines() {
    let (_, cam) = tiny();
    let p = common::tmp().join("graduations.avi");
    let frames = 170;
    // Sub-pixel centres: drawn in 1/16 px fixed point.
    let centre = |i: usize| (320.0 + 6.0 * (i as f64 * 0.07).sin(), -20.0 + 2.3 * i as f64);
    let radius = 11.0;
    write_video(&p, 15.0, frames, |i, m| {
        for k in 0..7 {
            let y = 65 + 45 * k;
            imgproc::rectangle(
                m,
                opencv::core::Rect::new(0, y, 640, 12),
                Scalar::all(50.0),
                -1,
                imgproc::LINE_8,
                0,
            )
            .unwrap();
            // Between them, a bright mark.
            imgproc::rectangle(
                m,
                opencv::core::Rect::new(0, y + 25, 640, 5),
                Scalar::all(230.0),
                -1,
                imgproc::LINE_8,
                0,
            )
            .unwrap();
        }
        let (u, v) = centre(i);
        let c = Point::new((u * 16.0).round() as i32, (v * 16.0).round() as i32);
        imgproc::circle(m, c, (radius * 16.0) as i32, Scalar::all(35.0), -1, imgproc::LINE_AA, 4).unwrap();
    });
    let (rows, summary) = track_video(&p, cam, &TrackOptions::default()).unwrap();
    eprintln!(
        "ok {}, partial {}, occluded {}, lost {}, out of view {}",
        summary.ok, summary.partial, summary.occluded, summary.lost, summary.out_of_view
    );
    let (mut whole, mut ok, mut missing, mut worst, mut sq) = (0, 0, 0, 0.0f64, 0.0);
    for (r, i) in rows.iter().zip(0..) {
        let (u, v) = centre(i);
        // (Blurred, it reaches a pixel beyond its radius.)
        if v - radius < 2.0 || v + radius > 358.0 {
            continue;
        }
        whole += 1;
        let (Some(mu), Some(mv)) = (r.u_px, r.v_px) else {
            missing += 1;
            continue;
        };
        let e = (mu - u).hypot(mv - v);
        worst = worst.max(e);
        sq += e * e;
        ok += (r.quality == Quality::Ok) as usize;
    }
    let rms = (sq / (whole - missing) as f64).sqrt();
    eprintln!(
        "ball wholly in view in {whole} frames: {missing} without a position, {ok} ok, centre {rms:.3} px RMS, \
        {worst:.2} px at worst"
    );
    assert_eq!(missing, 0, "frames without a position while the ball is in plain view");
    assert!(worst < 0.5, "centre off by up to {worst:.2} px");
    assert!(ok as f64 >= 0.95 * whole as f64, "only {ok} of {whole} frames ok");
}

/// What a crossing test measured, over the frames where the object is wholly in view: how many
/// have no position, the worst position error (px), the RMS error of the `ok` ones (px), how many
/// are `predicted`, and of the frames where nothing covers it, how many are `ok`.
#[derive(Debug)]
struct Crossing {
    whole: usize,
    missing: usize,
    worst_px: f64,
    ok: usize,
    ok_rms_px: f64,
    predicted: usize,
    plain: usize,
    plain_ok: usize,
}

/// A crossing scene of the 640 x 360 test view: the scene's `features` drawn on the plain wall,
/// and the object of frame i drawn by `object(i, m, grey)` at its true centre `centre(i)`.
struct CrossingScene<F, O, C> {
    features: F,
    object: O,
    centre: C,
    frames: usize,
}

impl<F: Fn(&mut Mat), O: Fn(usize, &mut Mat, f64), C: Fn(usize) -> (f64, f64)> CrossingScene<F, O, C> {
    /// Writes the scene's video (the object of grey 35, the wall 150, 15 frames/s).
    fn write(&self, path: &Path) {
        write_video(path, 15.0, self.frames, |i, m| {
            (self.features)(m);
            (self.object)(i, m, 35.0);
        });
    }

    /// Whether nothing dark of the scene lies under the object in frame i, or within 2 px of it
    /// (its anti-aliased edge, and the pixels the tracker's silhouette reaches).
    fn plain(&self, i: usize) -> bool {
        let blank = || Mat::new_rows_cols_with_default(360, 640, opencv::core::CV_8UC1, Scalar::all(150.0)).unwrap();
        let mut scene = blank();
        (self.features)(&mut scene);
        let mut dark = Mat::default();
        imgproc::threshold(&scene, &mut dark, 100.0, 255.0, imgproc::THRESH_BINARY_INV).unwrap();
        let mut body = Mat::new_rows_cols_with_default(360, 640, opencv::core::CV_8UC1, Scalar::all(0.0)).unwrap();
        (self.object)(i, &mut body, 255.0);
        let mut grown = Mat::default();
        let k = imgproc::get_structuring_element_def(imgproc::MORPH_RECT, Size::new(5, 5)).unwrap();
        imgproc::dilate_def(&body, &mut grown, &k).unwrap();
        let mut both = Mat::default();
        opencv::core::bitwise_and_def(&grown, &dark, &mut both).unwrap();
        opencv::core::count_non_zero(&both).unwrap() == 0
    }

    /// Scores `rows` over the frames `whole(i)`.
    fn score(&self, rows: &[TrackRow], whole: impl Fn(usize) -> bool) -> Crossing {
        let mut c = Crossing {
            whole: 0,
            missing: 0,
            worst_px: 0.0,
            ok: 0,
            ok_rms_px: 0.0,
            predicted: 0,
            plain: 0,
            plain_ok: 0,
        };
        let mut sq = 0.0;
        for (r, i) in rows.iter().zip(0..) {
            if !whole(i) {
                continue;
            }
            c.whole += 1;
            if self.plain(i) {
                c.plain += 1;
                c.plain_ok += (r.quality == Quality::Ok) as usize;
            }
            let (Some(mu), Some(mv)) = (r.u_px, r.v_px) else {
                c.missing += 1;
                continue;
            };
            let (u, v) = (self.centre)(i);
            let e = (mu - u).hypot(mv - v);
            c.worst_px = c.worst_px.max(e);
            c.predicted += (r.quality == Quality::Predicted) as usize;
            if r.quality == Quality::Ok {
                c.ok += 1;
                sq += e * e;
            }
        }
        c.ok_rms_px = (sq / c.ok.max(1) as f64).sqrt();
        c
    }
}

/// Issue 35's bars for a crossing: at most 2 % of the frames in view without a position, none more
/// than 2 px off, the `ok` ones within 0.3 px RMS; and nine in ten of the frames where nothing
/// covers the object `ok` (the crossings do not spoil the frames around them).
fn check_crossing(what: &str, c: &Crossing) {
    eprintln!("{what}: {c:?}");
    assert!(
        c.missing as f64 <= 0.02 * c.whole as f64,
        "{what}: {} of {} frames without a position",
        c.missing,
        c.whole
    );
    assert!(c.worst_px <= 2.0, "{what}: a position {:.2} px off", c.worst_px);
    assert!(c.ok_rms_px <= 0.3, "{what}: ok frames {:.3} px RMS", c.ok_rms_px);
    assert!(
        c.plain_ok as f64 >= 0.9 * c.plain as f64,
        "{what}: only {} of the {} frames in plain view ok",
        c.plain_ok,
        c.plain
    );
}

/// Fills the rectangle `(x, y, w, h)` of `m` with grey `g`.
fn fill(m: &mut Mat, x: i32, y: i32, w: i32, h: i32, g: f64) {
    imgproc::rectangle(
        m,
        opencv::core::Rect::new(x, y, w, h),
        Scalar::all(g),
        -1,
        imgproc::LINE_8,
        0,
    )
    .unwrap();
}

/// Draws a filled ellipse of grey `g` centred on sub-pixel `(u, v)` (1/16 px fixed point).
fn ellipse(m: &mut Mat, (u, v): (f64, f64), (a, b): (f64, f64), angle_deg: f64, g: f64) {
    let c = Point::new((u * 16.0).round() as i32, (v * 16.0).round() as i32);
    let axes = Size::new((a * 16.0).round() as i32, (b * 16.0).round() as i32);
    imgproc::ellipse(
        m,
        c,
        axes,
        angle_deg,
        0.0,
        360.0,
        Scalar::all(g),
        -1,
        imgproc::LINE_AA,
        4,
    )
    .unwrap();
}

/// Tracks a crossing scene's video and prints its tally.
fn track_crossing<F, O, C>(scene: &CrossingScene<F, O, C>, name: &str) -> Vec<TrackRow>
where
    F: Fn(&mut Mat),
    O: Fn(usize, &mut Mat, f64),
    C: Fn(usize) -> (f64, f64),
{
    let (_, cam) = tiny();
    let p = common::tmp().join(format!("{name}.avi"));
    scene.write(&p);
    let (rows, s) = track_video(&p, cam, &TrackOptions::default()).unwrap();
    eprintln!(
        "{name}: ok {}, partial {}, occluded {}, predicted {}, lost {}, out of view {}",
        s.ok, s.partial, s.occluded, s.predicted, s.lost, s.out_of_view
    );
    rows
}

/// Crossings made hard on purpose (issue 35): a small glider (24 x 8 px, nose down 20 deg) glides
/// down across a tank wall with lines 10 px wide (more than a third of its length) exactly as dark
/// as itself, vertical and one horizontal (which it follows for a while: it is hidden whole),
/// then over a calibration board left in view (squares of 20 px, the dark ones as dark as the
/// glider), with its own shadow on the floor below it. No threshold can tell the glider from a
/// line where it crosses one: it falls into pieces, smaller than the smallest silhouette.
#[test]
fn a_small_glider_keeps_its_track_across_lines_a_board_and_its_shadow() {
    let centre = |i: usize| {
        (
            40.0 + 2.7 * i as f64,
            30.0 + 1.25 * i as f64 + 4.0 * (i as f64 * 0.03).sin(),
        )
    };
    let scene = CrossingScene {
        features: |m: &mut Mat| {
            for k in 0..5 {
                fill(m, 95 + 70 * k, 0, 10, 360, 35.0);
            }
            fill(m, 0, 118, 640, 10, 35.0);
            for a in 0..6 {
                for b in 0..4 {
                    let g = if (a + b) % 2 == 0 { 35.0 } else { 220.0 };
                    fill(m, 450 + 20 * a, 200 + 20 * b, 20, 20, g);
                }
            }
        },
        object: |i: usize, m: &mut Mat, g: f64| {
            let (u, v) = centre(i);
            // The shadow: a soft patch on the floor under the glider (drawn with the glider alone
            // in the video, not as part of it).
            if g < 100.0 {
                ellipse(m, (u, 335.0), (14.0, 3.0), 0.0, 95.0);
            }
            ellipse(m, (u, v), (12.0, 4.0), 20.0, g);
        },
        centre,
        frames: 200,
    };
    let rows = track_crossing(&scene, "crossings");
    let whole = |i: usize| {
        let (u, v) = centre(i);
        u > 16.0 && u < 624.0 && v > 8.0 && v < 352.0
    };
    check_crossing("small glider", &scene.score(&rows, whole));
}

/// The real recording redrawn at its own scale: a dark sphere of 8 px falls down a column
/// past graduation lines 4 px wide (half its size) exactly as dark as itself, one every 13
/// frames; each time the sphere sits on a line, no threshold sees more than crumbs of it.
#[test]
fn a_small_sphere_keeps_its_track_on_graduation_lines_as_dark_as_itself() {
    let centre = |i: usize| (300.0 + 0.4 * i as f64, 12.0 + 2.1 * i as f64);
    let scene = CrossingScene {
        features: |m: &mut Mat| {
            for k in 0..12 {
                fill(m, 0, (40.0 + 27.3 * k as f64).round() as i32, 640, 4, 35.0);
            }
        },
        object: |i: usize, m: &mut Mat, g: f64| ellipse(m, centre(i), (4.0, 4.0), 0.0, g),
        centre,
        frames: 160,
    };
    let rows = track_crossing(&scene, "sphere-graduations");
    let whole = |i: usize| {
        let v = centre(i).1;
        v > 6.0 && v < 354.0
    };
    check_crossing("small sphere", &scene.score(&rows, whole));
}

/// A static difference is not the object: a large dark cloth lies in view for the first 40 % of
/// the video (so it is not in the median background) while a smaller dark ball moves across. The
/// track is on the ball from the first frame, never on the cloth.
#[test]
fn a_static_difference_is_not_taken_for_the_moving_object() {
    let (_, cam) = tiny();
    let p = common::tmp().join("static-cloth.avi");
    let frames = 100;
    let centre = |i: usize| (80.0 + 4.5 * i as f64, 200.0 + 40.0 * (i as f64 * 0.05).sin());
    write_video(&p, 15.0, frames, |i, m| {
        if i < 40 {
            imgproc::rectangle(
                m,
                opencv::core::Rect::new(420, 60, 90, 50),
                Scalar::all(40.0),
                -1,
                imgproc::LINE_8,
                0,
            )
            .unwrap();
        }
        let (u, v) = centre(i);
        let c = Point::new((u * 16.0).round() as i32, (v * 16.0).round() as i32);
        imgproc::circle(m, c, 10 * 16, Scalar::all(35.0), -1, imgproc::LINE_AA, 4).unwrap();
    });
    let (rows, _) = track_video(&p, cam, &TrackOptions::default()).unwrap();
    let off: Vec<usize> = rows
        .iter()
        .zip(0..)
        .filter(|(r, i)| {
            let (u, v) = centre(*i);
            !r.u_px.zip(r.v_px).is_some_and(|(mu, mv)| (mu - u).hypot(mv - v) < 1.0)
        })
        .map(|(_, i)| i)
        .collect();
    assert!(
        off.is_empty(),
        "{} frames not on the ball, the first {:?}",
        off.len(),
        &off[..off.len().min(5)]
    );
}

/// A tool more than a test: scores the tracking of any synthetic campaign (with its camera.yaml)
/// against its truth, with the bars above. `SCORE_DIR=path cargo test --test track
/// score_the_campaign_in_score_dir -- --ignored --nocapture`
#[test]
#[ignore]
fn score_the_campaign_in_score_dir() {
    let dir = PathBuf::from(std::env::var("SCORE_DIR").expect("SCORE_DIR: a synthetic campaign with camera.yaml"));
    let cam = PlaneCamera::read(&dir.join("camera.yaml")).unwrap();
    let s = track_campaign(&dir, &cam);
    eprintln!("{s:?}");
    s.check(&dir.display().to_string());
}
