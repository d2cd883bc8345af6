//! The tracker on real footage: Tracktor's mouse video (tests/data/tracktor-mouse, see its
//! REFERENCE.md), against the tracks of two established trackers made with other code, Tracktor
//! and idtracker.ai. Their own disagreement on this video (median 2.88 px, 95th percentile
//! 6.02 px) is the scale of "as good as the peers".

use std::collections::HashMap;
use std::path::Path;

use glidelab::artifact::Quality;
use glidelab::camera::PlaneCamera;
use glidelab::track::{track_video, TrackOptions};
use opencv::core::Vector;
use opencv::imgcodecs;
use opencv::prelude::*;

const DIR: &str = "tests/data/tracktor-mouse";

/// Tracktor's track: `,frame,pos_x,pos_y` with `frame` 1-based (row f is decoded frame f - 1).
fn tracktor() -> HashMap<usize, (f64, f64)> {
    let text = std::fs::read_to_string(Path::new(DIR).join("mouse_video_tracked.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            (f[1] as usize - 1, (f[2], f[3]))
        })
        .collect()
}

/// idtracker.ai's track: tab-separated `X1 Y1 ProbId1`, data row i is decoded frame i, NaN where
/// it did not track.
fn idtracker() -> HashMap<usize, (f64, f64)> {
    let text = std::fs::read_to_string(Path::new(DIR).join("mouse_video_idtracked.txt")).unwrap();
    text.lines()
        .skip(1)
        .enumerate()
        .filter_map(|(i, l)| {
            let mut f = l.split('\t').map(|v| v.trim().parse::<f64>().unwrap_or(f64::NAN));
            let (x, y) = (f.next()?, f.next()?);
            (x.is_finite() && y.is_finite()).then_some((i, (x, y)))
        })
        .collect()
}

/// Median and 95th percentile of the distances from `ours` to `reference` over the frames both have.
fn distances(ours: &HashMap<usize, (f64, f64)>, reference: &HashMap<usize, (f64, f64)>) -> (usize, f64, f64) {
    let mut d: Vec<f64> = reference
        .iter()
        .filter_map(|(f, r)| ours.get(f).map(|o| (o.0 - r.0).hypot(o.1 - r.1)))
        .collect();
    d.sort_by(f64::total_cmp);
    let q = |p: f64| d[((d.len() - 1) as f64 * p).round() as usize];
    (d.len(), q(0.5), q(0.95))
}

/// Issue 15's bar: a position in every frame from the first, within 3.0 px (median) and 8 px (95th
/// percentile) of each reference, at least 90 % of the frames `ok`, and the superimposed
/// snapshots showing the mouse (dark where the track says it was, on the light arena).
#[test]
fn real_video_tracks_like_two_established_trackers() {
    let cam = PlaneCamera::read(&Path::new(DIR).join("camera.yaml")).unwrap();
    let snapshots = Path::new(env!("CARGO_TARGET_TMPDIR")).join("mouse-snapshots.png");
    let opts = TrackOptions {
        snapshots: Some(snapshots.clone()),
        ..Default::default()
    };
    let (rows, summary) = track_video(&Path::new(DIR).join("mouse_video.mp4"), &cam, &opts).unwrap();
    assert_eq!(rows.len(), 10_000);
    let missing: Vec<usize> = rows.iter().filter(|r| r.u_px.is_none()).map(|r| r.frame).collect();
    assert!(
        missing.is_empty(),
        "no position in {} frames, the first {:?}",
        missing.len(),
        missing.first()
    );
    let ours: HashMap<usize, (f64, f64)> = rows
        .iter()
        .filter_map(|r| Some((r.frame, (r.u_px?, r.v_px?))))
        .collect();
    for (name, reference) in [("Tracktor", tracktor()), ("idtracker.ai", idtracker())] {
        let (n, median, p95) = distances(&ours, &reference);
        eprintln!("to {name}: {n} frames, median {median:.2} px, 95th percentile {p95:.2} px");
        assert!(n >= 9_990, "{name}: only {n} frames in common");
        assert!(
            median <= 3.0 && p95 <= 8.0,
            "{name}: median {median:.2} px, 95th percentile {p95:.2} px"
        );
    }
    let ok = rows.iter().filter(|r| r.quality == Quality::Ok).count();
    eprintln!(
        "ok {ok}, occluded {}, partial {}, lost {}",
        summary.occluded, summary.partial, summary.lost
    );
    assert!(ok * 10 >= rows.len() * 9, "only {ok} of {} frames ok", rows.len());
    // The snapshots: one per second; where the track puts the mouse, the image must be dark (the
    // arena is above 120 grey levels there, the mouse below 90).
    let bytes = std::fs::read(&snapshots).unwrap();
    let img = imgcodecs::imdecode(&Vector::<u8>::from_slice(&bytes), imgcodecs::IMREAD_GRAYSCALE).unwrap();
    let shown: Vec<bool> = rows
        .iter()
        .step_by(30)
        .map(|r| {
            *img.at_2d::<u8>(r.v_px.unwrap().round() as i32, r.u_px.unwrap().round() as i32)
                .unwrap()
                < 90
        })
        .collect();
    let dark = shown.iter().filter(|s| **s).count();
    // And not dark everywhere: the arena still shows between the snapshots (about a third of the
    // pixels within 150 px of its centre, against 99 % in a frame).
    let (mut light, mut all) = (0, 0);
    for v in 85..385 {
        for u in 160..460 {
            if (u as f64 - 310.0).hypot(v as f64 - 235.0) < 150.0 {
                all += 1;
                light += usize::from(*img.at_2d::<u8>(v, u).unwrap() > 120);
            }
        }
    }
    assert!(
        light * 5 >= all,
        "only {light} of {all} pixels of the arena are light in the snapshots"
    );
    assert!(
        dark * 100 >= shown.len() * 95,
        "the snapshots show the mouse at {dark} of {} of its positions",
        shown.len()
    );
}

/// Writes frames `0..n` of the mouse video to an MJPG file, inverted (a light object on a dark
/// scene) or as they are.
fn rewrite(n: usize, invert: bool, out: &Path) {
    use opencv::videoio::{VideoCapture, VideoWriter, CAP_ANY};
    let mut cap = VideoCapture::from_file(Path::new(DIR).join("mouse_video.mp4").to_str().unwrap(), CAP_ANY).unwrap();
    let fourcc = VideoWriter::fourcc('M', 'J', 'P', 'G').unwrap();
    let mut w = VideoWriter::new(
        out.to_str().unwrap(),
        fourcc,
        30.0,
        opencv::core::Size::new(640, 480),
        true,
    )
    .unwrap();
    let mut f = opencv::core::Mat::default();
    for _ in 0..n {
        assert!(cap.read(&mut f).unwrap());
        if invert {
            let mut g = opencv::core::Mat::default();
            opencv::core::bitwise_not_def(&f, &mut g).unwrap();
            w.write(&g).unwrap();
        } else {
            w.write(&f).unwrap();
        }
    }
}

/// The polarity comes from the data: the same footage with every pixel inverted (a light mouse on
/// a dark arena) is tracked as lighter than its background, to the same positions.
#[test]
fn a_light_object_on_a_dark_scene_is_tracked_the_same() {
    let cam = PlaneCamera::read(&Path::new(DIR).join("camera.yaml")).unwrap();
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let (plain, light) = (tmp.join("mouse-plain.avi"), tmp.join("mouse-inverted.avi"));
    rewrite(450, false, &plain);
    rewrite(450, true, &light);
    let (a, sa) = track_video(&plain, &cam, &TrackOptions::default()).unwrap();
    let (b, sb) = track_video(&light, &cam, &TrackOptions::default()).unwrap();
    assert!(
        sa.polarity.starts_with("darker") && sb.polarity.starts_with("lighter"),
        "{} / {}",
        sa.polarity,
        sb.polarity
    );
    let mut d: Vec<f64> = a
        .iter()
        .zip(&b)
        .map(|(p, q)| (p.u_px.unwrap() - q.u_px.unwrap()).hypot(p.v_px.unwrap() - q.v_px.unwrap()))
        .collect();
    d.sort_by(f64::total_cmp);
    // Not bit for bit: the frame's gain is a ratio to the background, which inverting changes.
    let (median, p99, max) = (d[d.len() / 2], d[d.len() * 99 / 100], d[d.len() - 1]);
    eprintln!(
        "inverted against plain: median {median:.3} px, 99th percentile {p99:.3} px, max {max:.3} px; ok {} and {}",
        sa.ok, sb.ok
    );
    assert!(
        median < 0.2 && p99 < 1.0 && max < 3.0,
        "median {median:.3} px, 99th percentile {p99:.3} px, max {max:.3} px"
    );
    assert!(sb.ok * 10 >= b.len() * 9, "{} of {} frames ok", sb.ok, b.len());
    // Forcing the wrong polarity finds no mouse: the choice matters.
    let dark = TrackOptions {
        polarity: glidelab::track::Polarity::Dark,
        ..Default::default()
    };
    match track_video(&light, &cam, &dark) {
        Err(_) => {}
        Ok((rows, _)) => {
            let near = rows
                .iter()
                .zip(&a)
                .filter(|(r, p)| {
                    r.u_px
                        .is_some_and(|u| (u - p.u_px.unwrap()).hypot(r.v_px.unwrap() - p.v_px.unwrap()) < 5.0)
                })
                .count();
            assert!(
                near * 10 < rows.len(),
                "tracked as dark, {near} of {} frames still on the mouse",
                rows.len()
            );
        }
    }
}

/// `--annotate`: a video with a frame per tracked frame, the centroid drawn in the flag's colour
/// (green for ok) where the track puts it, and no temporary left beside it; a container it cannot
/// write is refused by name before any tracking.
#[test]
fn the_annotated_video_shows_the_track() {
    let cam = PlaneCamera::read(&Path::new(DIR).join("camera.yaml")).unwrap();
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR")).join("annotate");
    std::fs::create_dir_all(&tmp).unwrap();
    let video = tmp.join("mouse-150.avi");
    rewrite(150, false, &video);
    let out = tmp.join("annotated.avi");
    let opts = TrackOptions {
        annotate: Some(out.clone()),
        ..Default::default()
    };
    let (rows, _) = track_video(&video, &cam, &opts).unwrap();
    let left: Vec<_> = std::fs::read_dir(&tmp)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .filter(|n| n.to_string_lossy().starts_with('.'))
        .collect();
    assert!(left.is_empty(), "temporaries left: {left:?}");
    let mut cap = opencv::videoio::VideoCapture::from_file(out.to_str().unwrap(), opencv::videoio::CAP_ANY).unwrap();
    let mut f = opencv::core::Mat::default();
    let mut green = 0;
    for r in &rows {
        assert!(
            cap.read(&mut f).unwrap(),
            "the annotated video ends before frame {}",
            r.frame
        );
        let p = *f
            .at_2d::<opencv::core::Vec3b>(r.v_px.unwrap().round() as i32, r.u_px.unwrap().round() as i32)
            .unwrap();
        // BGR: the ok colour is (60, 200, 60); the mouse itself is near black.
        if r.quality == Quality::Ok && p[1] > 150 && p[0] < 120 && p[2] < 120 {
            green += 1;
        }
    }
    let ok = rows.iter().filter(|r| r.quality == Quality::Ok).count();
    assert!(
        green * 10 >= ok * 9,
        "the centroid is drawn green in {green} of {ok} ok frames"
    );
    let bad = TrackOptions {
        annotate: Some(tmp.join("annotated.gif")),
        ..Default::default()
    };
    let e = track_video(&video, &cam, &bad).unwrap_err().to_string();
    assert!(e.contains("annotated.gif") && e.contains(".mp4"), "{e}");
}
