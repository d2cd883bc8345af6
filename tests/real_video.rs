//! The tracker on real footage: Tracktor's mouse video (tests/data/tracktor-mouse, see its
//! REFERENCE.md), against the tracks of two established trackers made with other code, Tracktor
//! and idtracker.ai. Their own disagreement on this video (median 2.88 px, 95th percentile
//! 6.02 px) is the scale of "as good as the peers".

use std::collections::HashMap;
use std::path::Path;

use glidelab::artifact::Quality;
use glidelab::camera::PlaneCamera;
use glidelab::track::{track_video, TrackOptions};
use opencv::core::{Mat, Vector};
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

/// Writes frames `0..n` of the mouse video to an MJPG file, each as `edit` makes it.
fn rewrite(n: usize, out: &Path, edit: impl Fn(&mut Mat)) {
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
    let mut f = Mat::default();
    for _ in 0..n {
        assert!(cap.read(&mut f).unwrap());
        edit(&mut f);
        w.write(&f).unwrap();
    }
}

fn inverted(f: &mut Mat) {
    let mut g = Mat::default();
    opencv::core::bitwise_not_def(&*f, &mut g).unwrap();
    *f = g;
}

/// The polarity comes from the data: the same footage with every pixel inverted (a light mouse on
/// a dark arena) is tracked as lighter than its background, to the same positions.
#[test]
fn a_light_object_on_a_dark_scene_is_tracked_the_same() {
    let cam = PlaneCamera::read(&Path::new(DIR).join("camera.yaml")).unwrap();
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let (plain, light) = (tmp.join("mouse-plain.avi"), tmp.join("mouse-inverted.avi"));
    rewrite(450, &plain, |_| {});
    rewrite(450, &light, inverted);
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
    rewrite(150, &video, |_| {});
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

/// Lines of a wall grid painted on the real footage (4 + 4 lines 8 px wide, grey 60: as dark as
/// the mouse, which is below 90 on an arena above 120, and wider than a third of its width, soft
/// at the edges as a camera sees them): where the mouse crosses them the tracker must still place
/// it. The reference, Tracktor's track of the footage without the lines, stays the truth.
#[test]
fn real_footage_across_lines_as_dark_as_the_mouse() {
    let cam = PlaneCamera::read(&Path::new(DIR).join("camera.yaml")).unwrap();
    let video = Path::new(env!("CARGO_TARGET_TMPDIR")).join("mouse-grid.avi");
    let alpha = grid_alpha();
    rewrite(FRAMES_ON_GRID, &video, |f| {
        for (px, a) in f.data_bytes_mut().unwrap().chunks_mut(3).zip(&alpha) {
            for c in px {
                *c = (*c as f32 * (1.0 - a) + GRID_GREY * a).round() as u8;
            }
        }
    });
    // Dark as given: the first frame's light differences (the cloth at the edge moved since the
    // background's samples), cut by the lines into pieces inside the view, outweigh the mouse cut
    // by a line there, and `auto` would take the scene for a light one.
    let dark = TrackOptions {
        polarity: glidelab::track::Polarity::Dark,
        ..Default::default()
    };
    let (rows, summary) = track_video(&video, &cam, &dark).unwrap();
    let reference = tracktor();
    let on_line = |(x, y): (f64, f64)| {
        (0..GRID_LINES).any(|k| {
            let at = (GRID_FIRST_PX + k as i32 * GRID_SPACING_PX) as f64;
            let near = |c: f64, a: f64| c > a - MOUSE_REACH_PX && c < a + GRID_WIDTH_PX as f64 + MOUSE_REACH_PX;
            near(x, at) || near(y, at - 80.0)
        })
    };
    let (mut crossing, mut clear) = (Vec::new(), Vec::new());
    let mut missing = 0;
    for r in &rows {
        let t = reference[&r.frame];
        match (r.u_px, r.v_px) {
            (Some(u), Some(v)) => {
                let d = (u - t.0).hypot(v - t.1);
                if on_line(t) {
                    crossing.push(d)
                } else {
                    clear.push(d)
                }
            }
            _ => missing += 1,
        }
    }
    let q = |d: &mut Vec<f64>, p: f64| {
        if d.is_empty() {
            return f64::NAN;
        }
        d.sort_by(f64::total_cmp);
        d[((d.len() - 1) as f64 * p).round() as usize]
    };
    eprintln!(
        "grid: {} frames, {missing} without a position; ok {}, occluded {}, predicted {}, lost {}; \
         on a line {} frames: median {:.2} px, 95th percentile {:.2} px; clear {}: median {:.2}, 95th {:.2}",
        rows.len(),
        summary.ok,
        summary.occluded,
        summary.predicted,
        summary.lost,
        crossing.len(),
        q(&mut crossing, 0.5),
        q(&mut crossing, 0.95),
        clear.len(),
        q(&mut clear, 0.5),
        q(&mut clear, 0.95)
    );
    // Issue 35's bar: at most 2 % of the frames without a position; and where the mouse crosses
    // a line, as close to Tracktor's track as the plain video must be (issue 15's bar, the scale
    // of two established trackers' disagreement, median 2.88 px, 95th percentile 6.02 px).
    // Measured: none missing (734 ok, 766 occluded); on a line median 2.07 px, 95th percentile
    // 4.51 px; clear of them 0.87 and 3.27 px. (Before the glider's template was matched where a
    // line hides part of it: 1.77 and 3.79 px, clear 0.69 and 2.73: the mouse is not rigid, and
    // its last ok frame's shape is a worse guess than its cut silhouette; docs/validation.md.)
    assert!(
        missing * 50 <= rows.len(),
        "{missing} of {} frames without a position",
        rows.len()
    );
    for (what, d) in [("on a line", &mut crossing), ("clear of the lines", &mut clear)] {
        assert!(d.len() >= 100, "only {} frames {what}", d.len());
        let (median, p95) = (q(d, 0.5), q(d, 0.95));
        assert!(
            median <= 3.0 && p95 <= 8.0,
            "{what}: median {median:.2} px, 95th percentile {p95:.2} px"
        );
    }
}

/// How much of each pixel the grid's lines cover (0 to 1, row-major over 640 x 480): sharp lines
/// blurred by a Gaussian of GRID_BLUR_PX, as a camera sees a painted line.
fn grid_alpha() -> Vec<f32> {
    let mut m =
        Mat::new_rows_cols_with_default(480, 640, opencv::core::CV_32F, opencv::core::Scalar::all(0.0)).unwrap();
    for k in 0..GRID_LINES {
        let at = GRID_FIRST_PX + k as i32 * GRID_SPACING_PX;
        let one = opencv::core::Scalar::all(1.0);
        for r in [
            opencv::core::Rect::new(at, 0, GRID_WIDTH_PX, 480),
            opencv::core::Rect::new(0, at - 80, 640, GRID_WIDTH_PX),
        ] {
            opencv::imgproc::rectangle(&mut m, r, one, -1, opencv::imgproc::LINE_8, 0).unwrap();
        }
    }
    let mut b = Mat::default();
    opencv::imgproc::gaussian_blur_def(&m, &mut b, opencv::core::Size::new(0, 0), GRID_BLUR_PX).unwrap();
    b.data_typed::<f32>().unwrap().to_vec()
}

const FRAMES_ON_GRID: usize = 1500;
const GRID_BLUR_PX: f64 = 1.0;
const GRID_LINES: usize = 4;
const GRID_FIRST_PX: i32 = 150;
const GRID_SPACING_PX: i32 = 110;
const GRID_WIDTH_PX: i32 = 8;
const GRID_GREY: f32 = 35.0;
/// A frame is on a line where Tracktor's centroid is within this of one (about half the mouse's
/// length).
const MOUSE_REACH_PX: f64 = 15.0;

/// Frames `0..n` of `video` as OpenCV's `VideoCapture` gives them, turned grey by OpenCV.
fn opencv_grey(video: &Path, n: usize) -> (Vec<Mat>, f64, f64) {
    use opencv::videoio::{VideoCapture, VideoCaptureTraitConst, CAP_FFMPEG, CAP_PROP_FPS, CAP_PROP_FRAME_COUNT};
    let mut cap = VideoCapture::from_file(video.to_str().unwrap(), CAP_FFMPEG).unwrap();
    let (fps, count) = (cap.get(CAP_PROP_FPS).unwrap(), cap.get(CAP_PROP_FRAME_COUNT).unwrap());
    let mut out = Vec::new();
    let mut f = Mat::default();
    while out.len() < n && cap.read(&mut f).unwrap() {
        let mut g = Mat::default();
        opencv::imgproc::cvt_color_def(&f, &mut g, opencv::imgproc::COLOR_BGR2GRAY).unwrap();
        out.push(g);
    }
    (out, fps, count)
}

/// glidelab's own reader (FFmpeg's luma plane) gives the grey frames OpenCV's reader and grey
/// conversion give, and the same rate and frame count: on real H.264 (limited range), on MJPG
/// (full range) and on FFV1 from BGR frames (no luma plane: swscale, OpenCV's own path). On
/// limited-range video OpenCV's grey is darker by a level and a half throughout (swscale's
/// fixed-point BGR, 1.1641 Y - 20.09 against the standard 1.1644 Y - 18.63): the test allows that
/// offset (at most 2 levels, the same for every pixel) and at most one level about it.
#[test]
fn the_grey_reader_gives_opencvs_grey_frames() {
    use glidelab::track::{Output, VideoReader};
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let (mjpg, ffv1) = (tmp.join("reader-mjpg.avi"), tmp.join("reader-ffv1.avi"));
    rewrite(40, &mjpg, |_| {});
    {
        use opencv::videoio::{VideoCapture, VideoWriter, CAP_ANY};
        let mut cap = VideoCapture::from_file(mjpg.to_str().unwrap(), CAP_ANY).unwrap();
        let fourcc = VideoWriter::fourcc('F', 'F', 'V', '1').unwrap();
        let size = opencv::core::Size::new(640, 480);
        let mut w = VideoWriter::new(ffv1.to_str().unwrap(), fourcc, 30.0, size, true).unwrap();
        let mut f = Mat::default();
        while cap.read(&mut f).unwrap() {
            w.write(&f).unwrap();
        }
    }
    for video in [Path::new(DIR).join("mouse_video.mp4"), mjpg, ffv1] {
        let (reference, fps, count) = opencv_grey(&video, 40);
        let mut reader = VideoReader::open(&video, Output::Grey).unwrap();
        let info = reader.info();
        assert_eq!(info.fps, Some(fps), "{}", video.display());
        assert_eq!(info.frames, Some(count as usize), "{}", video.display());
        let mut diffs: Vec<i16> = Vec::new();
        let mut g = Mat::default();
        for r in &reference {
            assert!(reader.read(&mut g).unwrap().is_some());
            assert_eq!((g.rows(), g.cols(), g.channels()), (480, 640, 1));
            let ours = g.data_bytes().unwrap();
            diffs.extend(
                ours.iter()
                    .zip(r.data_bytes().unwrap())
                    .map(|(a, b)| *b as i16 - *a as i16),
            );
        }
        let offset = diffs.iter().map(|&d| d as f64).sum::<f64>() / diffs.len() as f64;
        let about = diffs.iter().map(|&d| (d as f64 - offset).abs()).fold(0.0, f64::max);
        eprintln!(
            "{}: OpenCV's grey levels are ours {offset:+.3} on average, within {about:.2} of that",
            video.display()
        );
        assert!(offset.abs() <= 2.0 && about <= 1.0, "{}", video.display());
    }
}

/// Sampling by seeking ([`VideoReader::frame_near`], the background's samples): on the mouse video
/// (a keyframe every 250 frames, ffprobe says) a sample far apart from the next takes the keyframe the seek lands
/// on, within half the spacing before the frame asked for; samples close together are decoded to
/// the frame itself. Either way the frame given is the one a plain read from the start gives there.
#[test]
fn sampled_frames_are_the_frames_a_plain_read_gives() {
    use glidelab::track::{Output, VideoReader};
    let video = Path::new(DIR).join("mouse_video.mp4");
    let mut seq = VideoReader::open(&video, Output::Grey).unwrap();
    let mut frames: Vec<Vec<u8>> = Vec::new();
    let mut g = Mat::default();
    while frames.len() < 1300 && seq.read(&mut g).unwrap().is_some() {
        frames.push(g.data_bytes().unwrap().to_vec());
    }
    let mut reader = VideoReader::open(&video, Output::Grey).unwrap();
    // Far apart: each lands on a keyframe no more than 50 frames before (spacing 100).
    for (asked, spacing) in [(260, 100.0), (540, 100.0), (1290, 100.0), (700, 600.0)] {
        let got = reader.frame_near(asked, 30.0, spacing, &mut g).unwrap().unwrap();
        eprintln!("asked for frame {asked} (spacing {spacing}): got {got}");
        assert!(
            got <= asked && got as f64 >= asked as f64 - spacing / 2.0,
            "{asked}: {got}"
        );
        assert!(
            g.data_bytes().unwrap() == &frames[got][..],
            "frame {got} is not the plain read's"
        );
        if spacing == 600.0 {
            assert_eq!(
                got, 500,
                "the keyframe before frame 700 (ffprobe: timestamp 256000 of 1/15360 s)"
            );
        }
    }
    // Close together: the frame itself, whatever the keyframes.
    for asked in [3, 248, 777] {
        let got = reader.frame_near(asked, 30.0, 4.0, &mut g).unwrap().unwrap();
        assert_eq!(got, asked);
        assert!(g.data_bytes().unwrap() == &frames[asked][..], "frame {asked}");
    }
}
