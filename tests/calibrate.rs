//! Calibration against OpenCV's own results on real images and against the truth of simulated
//! campaigns (line grid and chessboard).

use std::path::{Path, PathBuf};
use std::process::Command;

use glidelab::calib::{calibrate, collect_inputs, load_board, CalibOptions, Calibration};
use glidelab::camera::{read_camera_yaml, PlaneCamera};
use opencv::core::Point2d;

mod common;
use common::{chess_variant, make, tmp};

const REAL: &str = "tests/data/opencv-chessboard-9x6";

fn real_set(prefix: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(REAL)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_str().unwrap().starts_with(prefix) && p.extension().unwrap() == "jpg")
        .collect();
    v.sort();
    v
}

#[test]
fn opencv_sample_images_match_opencvs_own_test() {
    let board = load_board(Path::new("calib/opencv-chessboard-9x6.toml")).unwrap();
    let c = calibrate(&board, &real_set("left"), None, &CalibOptions::default()).unwrap();
    // OpenCV's modules/python/test/test_calibration.py on these files: RMS 0.196334638034,
    // K = [[532.80992189, 0, 342.4952186], [0, 532.93346422, 233.8879292], [0, 0, 1]].
    assert!(
        ((c.rms_px - 0.196334638034) / 0.196334638034).abs() < 0.01,
        "RMS {}",
        c.rms_px
    );
    let k = c.intrinsics;
    for (got, want) in [
        (k.fx_px, 532.80992189),
        (k.fy_px, 532.93346422),
        (k.cx_px, 342.4952186),
        (k.cy_px, 233.8879292),
    ] {
        assert!((got - want).abs() < 1.0, "{got} vs {want}");
    }
    assert_eq!(c.views_used(), 13);
    // The right camera: Bouguet's toolbox gives fc = [536.98, 536.57], cc = [326.47, 249.33].
    let r = calibrate(&board, &real_set("right"), None, &CalibOptions::default()).unwrap();
    let k = r.intrinsics;
    assert!(r.rms_px < 0.3, "RMS {}", r.rms_px);
    assert!(
        (k.fx_px - 536.98).abs() < 5.0 && (k.fy_px - 536.57).abs() < 5.0,
        "{k:?}"
    );
    assert!(
        (k.cx_px - 326.47).abs() < 5.0 && (k.cy_px - 249.33).abs() < 5.0,
        "{k:?}"
    );
    assert!(k.distortion[0] < -0.2, "strong barrel distortion, as the left camera");
}

/// Bounds of [`check_against_truth`]: undistortion error (px) over the whole image, mapping error
/// (m) over the board and over the whole view.
struct Bounds {
    undistort_px: f64,
    map_board_m: f64,
    map_view_m: f64,
}

/// The targets: 0.1 px, 1 mm over the board, 3 mm over the view.
const TARGETS: Bounds = Bounds {
    undistort_px: 0.1,
    map_board_m: 0.001,
    map_view_m: 0.003,
};
/// What [`measure_against_truth`] finds: the worst undistortion error (px) into each camera's own
/// and into the true pinhole image, and the worst mapping error (m) over the board and the view.
struct TruthErrors {
    own_px: f64,
    map_board_m: f64,
    map_view_m: f64,
}

/// Compares a calibration with the campaign's true camera over the image and the board.
fn check_against_truth(dir: &Path, c: &Calibration, bounds: &Bounds) -> TruthErrors {
    let e = measure_against_truth(dir, c);
    assert!(
        e.own_px < bounds.undistort_px,
        "undistortion differs from the truth by {:.3} px",
        e.own_px
    );
    assert!(
        e.map_view_m < bounds.map_view_m,
        "mapping error {:.2} mm over the view",
        e.map_view_m * 1e3
    );
    assert!(
        e.map_board_m < bounds.map_board_m,
        "mapping error {:.2} mm over the board",
        e.map_board_m * 1e3
    );
    e
}

fn measure_against_truth(dir: &Path, c: &Calibration) -> TruthErrors {
    let (tk, tpose) = read_camera_yaml(&dir.join("truth/camera.yaml")).unwrap();
    let truth = PlaneCamera {
        intrinsics: tk,
        pose: tpose.unwrap(),
    };
    let est = c.plane_camera().expect("a glide plane");
    let k = est.intrinsics;
    assert!(
        ((k.fx_px - tk.fx_px) / tk.fx_px).abs() < 0.003,
        "fx {} vs {}",
        k.fx_px,
        tk.fx_px
    );
    assert!(
        ((k.fy_px - tk.fy_px) / tk.fy_px).abs() < 0.003,
        "fy {} vs {}",
        k.fy_px,
        tk.fy_px
    );
    let (w, h) = (tk.width_px as f64, tk.height_px as f64);
    // A grid over the whole image, its edges and corners included.
    let grid: Vec<Point2d> = (0..=16)
        .flat_map(|i| (0..=9).map(move |j| Point2d::new(w * i as f64 / 16.0, h * j as f64 / 9.0)))
        .collect();
    // Undistortion: each pixel taken to its ideal pinhole pixel, (a) each camera into its own
    // pinhole image (what an undistorted image shows) and (b) both into the true camera's pinhole
    // image (the direction each pixel looks in, in pixels).
    let ideal = |k: &glidelab::camera::Intrinsics, pin: &glidelab::camera::Intrinsics| -> Vec<(f64, f64)> {
        k.undistort_normalized(&grid)
            .unwrap()
            .iter()
            .map(|n| (pin.fx_px * n.x + pin.cx_px, pin.fy_px * n.y + pin.cy_px))
            .collect()
    };
    let worst = |a: &[(f64, f64)], b: &[(f64, f64)]| {
        a.iter()
            .zip(b)
            .map(|(p, q)| (p.0 - q.0).hypot(p.1 - q.1))
            .fold(0.0, f64::max)
    };
    let t = ideal(&tk, &tk);
    let (own, common) = (worst(&t, &ideal(&k, &k)), worst(&t, &ideal(&k, &tk)));
    eprintln!("undistortion error over the whole image: {own:.3} px (own pinhole), {common:.3} px (true pinhole)");
    // Pixel to tank over the whole view.
    let (ta, tb) = (truth.pixel_to_plane(&grid).unwrap(), est.pixel_to_plane(&grid).unwrap());
    let whole = ta
        .iter()
        .zip(&tb)
        .map(|(p, q)| {
            let (p, q) = (p.unwrap(), q.unwrap());
            (p.0 - q.0).hypot(p.1 - q.1)
        })
        .fold(0.0, f64::max);

    // And over the board's area.
    let board = load_board(&dir.join("calib/board.toml")).unwrap();
    let (nx, nz) = board.corner_grid();
    let pts: Vec<(f64, f64)> = (0..=20)
        .flat_map(|i| (0..=20).map(move |j| (i as f64 / 20.0, j as f64 / 20.0)))
        .map(|(f, g)| {
            (
                board.origin_x_m + f * (nx - 1) as f64 * board.cell_m,
                board.origin_z_m + g * (nz - 1) as f64 * board.cell_m,
            )
        })
        .collect();
    let px = truth.project(&pts).unwrap();
    let back = est.pixel_to_plane(&px).unwrap();
    let on_board = pts
        .iter()
        .zip(&back)
        .map(|(p, q)| {
            let q = q.unwrap();
            (p.0 - q.0).hypot(p.1 - q.1)
        })
        .fold(0.0, f64::max);
    eprintln!(
        "mapping error: {:.3} mm over the board, {:.3} mm over the view",
        on_board * 1e3,
        whole * 1e3
    );
    // (b) also carries the principal point's error, which the plane's pose takes up in the mapping
    // (checked too); it is printed for the record, (a) is held to the bound.
    TruthErrors {
        own_px: own,
        map_board_m: on_board,
        map_view_m: whole,
    }
}

fn calibrate_campaign(dir: &Path) -> Calibration {
    let board = load_board(&dir.join("calib/board.toml")).unwrap();
    let plane = dir.join("calib/plane.png");
    let inputs = collect_inputs(&[dir.join("calib")], Some(&plane)).unwrap();
    calibrate(&board, &inputs, Some(&plane), &CalibOptions::default()).unwrap()
}

#[test]
fn line_grid_campaign_recovers_the_true_camera() {
    let dir = tmp().join("calib-tiny");
    make(Path::new(common::TINY), &dir);
    let c = calibrate_campaign(&dir);
    assert_eq!(c.views_used(), 14, "{:?}", c.views);
    assert!(c.rms_px < 0.15, "RMS {}", c.rms_px);
    check_against_truth(&dir, &c, &TARGETS);
}

#[test]
fn chessboard_campaign_recovers_the_true_camera() {
    let dir = tmp().join("calib-chess");
    make(&chess_variant("calib-chess", true), &dir);
    let c = calibrate_campaign(&dir);
    assert!(c.views_used() >= 12, "{:?}", c.views);
    check_against_truth(&dir, &c, &TARGETS);
}

fn glidelab(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_glidelab"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

#[test]
fn command_line_writes_opencv_and_ros_files() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = dir.path().join("left.yaml");
    let ros = dir.path().join("left_ros.yaml");
    let mut args = vec![
        "calibrate",
        "--board",
        "calib/opencv-chessboard-9x6.toml",
        "-o",
        yaml.to_str().unwrap(),
        "--ros",
        ros.to_str().unwrap(),
        "--json",
    ];
    let files: Vec<String> = real_set("left")
        .iter()
        .map(|p| p.to_str().unwrap().to_string())
        .collect();
    args.extend(files.iter().map(|s| s.as_str()));
    let (ok, out, err) = glidelab(&args);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in ["rms_px", "fx_px", "fy_px", "cx_px", "cy_px"] {
        assert!(v[key].is_number(), "{key}");
    }
    assert_eq!(v["distortion"].as_array().unwrap().len(), 5);
    assert_eq!(v["views_used"], 13);
    assert_eq!(v["views_rejected"].as_array().unwrap().len(), 0);
    let (k, pose) = read_camera_yaml(&yaml).unwrap();
    assert!((k.fx_px - v["fx_px"].as_f64().unwrap()).abs() < 1e-9 && pose.is_none());
    let text = std::fs::read_to_string(&yaml).unwrap();
    assert!(text.contains("per_view_reprojection_errors") && text.contains("rms"));
    let ros_text = std::fs::read_to_string(&ros).unwrap();
    assert!(ros_text.contains("distortion_model: plumb_bob") && ros_text.contains("projection_matrix"));
}

#[test]
fn map_command_round_trips_through_the_plane() {
    let dir = tmp().join("calib-map");
    make(
        &common::variant("calib-map", |t| t.replace("views = 14", "views = 5")),
        &dir,
    );
    let cam = dir.join("truth/camera.yaml");
    let (ok, out, err) = glidelab(&[
        "map",
        "--calib",
        cam.to_str().unwrap(),
        "--to-pixel",
        "2.0",
        "1.1",
        "--json",
    ]);
    assert!(ok, "{err}");
    let p: serde_json::Value = serde_json::from_str(&out).unwrap();
    let (u, v) = (
        p["u_px"].as_f64().unwrap().to_string(),
        p["v_px"].as_f64().unwrap().to_string(),
    );
    let (ok, out, _) = glidelab(&["map", "--calib", cam.to_str().unwrap(), &u, &v, "--json"]);
    assert!(ok);
    let q: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!((q["x_m"].as_f64().unwrap() - 2.0).abs() < 1e-9 && (q["z_m"].as_f64().unwrap() - 1.1).abs() < 1e-9);
    // A camera file without a plane is refused with its name.
    let (ok, _, err) = glidelab(&[
        "map",
        "--calib",
        "tests/data/opencv-chessboard-9x6/left_intrinsics_opencv_sample.yml",
        "10",
        "10",
    ]);
    assert!(
        !ok && err.contains("no glide plane") && err.contains("left_intrinsics_opencv_sample.yml"),
        "{err}"
    );
}

#[test]
fn bad_input_names_the_files_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cam.yaml");
    let o = out.to_str().unwrap();
    let left = real_set("left");
    let l: Vec<&str> = left.iter().map(|p| p.to_str().unwrap()).collect();
    // No board found in any image: a line-grid board file on chessboard images.
    let grid = dir.path().join("grid.toml");
    std::fs::write(
        &grid,
        "kind = \"line-grid\"\ncols = 18\nrows = 11\ncell_m = 0.08\nline_width_m = 0.01\n",
    )
    .unwrap();
    let (ok, _, err) = glidelab(&[
        "calibrate",
        "--board",
        grid.to_str().unwrap(),
        l[0],
        l[1],
        l[2],
        l[3],
        "-o",
        o,
    ]);
    assert!(
        !ok && err.contains("too few views") && err.contains("left01.jpg"),
        "{err}"
    );
    // Too few good views.
    let (ok, _, err) = glidelab(&[
        "calibrate",
        "--board",
        "calib/opencv-chessboard-9x6.toml",
        l[0],
        l[1],
        "-o",
        o,
    ]);
    assert!(!ok && err.contains("too few views"), "{err}");
    // Images of different sizes.
    let small = dir.path().join("small.png");
    let img = opencv::imgcodecs::imread(l[0], opencv::imgcodecs::IMREAD_GRAYSCALE).unwrap();
    let mut half = opencv::core::Mat::default();
    opencv::imgproc::resize(
        &img,
        &mut half,
        opencv::core::Size::new(320, 240),
        0.0,
        0.0,
        opencv::imgproc::INTER_AREA,
    )
    .unwrap();
    opencv::imgcodecs::imwrite(small.to_str().unwrap(), &half, &opencv::core::Vector::new()).unwrap();
    let (ok, _, err) = glidelab(&[
        "calibrate",
        "--board",
        "calib/opencv-chessboard-9x6.toml",
        l[0],
        l[1],
        l[2],
        small.to_str().unwrap(),
        "-o",
        o,
    ]);
    assert!(
        !ok && err.contains("not all of one size") && err.contains("small.png (320x240)"),
        "{err}"
    );
    // An unreadable file.
    let junk = dir.path().join("junk.png");
    std::fs::write(&junk, "not an image").unwrap();
    let (ok, _, err) = glidelab(&[
        "calibrate",
        "--board",
        "calib/opencv-chessboard-9x6.toml",
        l[0],
        l[1],
        l[2],
        junk.to_str().unwrap(),
        "-o",
        o,
    ]);
    assert!(!ok && err.contains("junk.png") && err.contains("cannot read"), "{err}");
    // A missing file, and a bad board file.
    let (ok, _, err) = glidelab(&[
        "calibrate",
        "--board",
        "calib/opencv-chessboard-9x6.toml",
        "nowhere.png",
        "-o",
        o,
    ]);
    assert!(!ok && err.contains("nowhere.png"), "{err}");
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "kind = \"chessboard\"\ncols = 10\nrows = 7\n").unwrap();
    let (ok, _, err) = glidelab(&["calibrate", "--board", bad.to_str().unwrap(), l[0], "-o", o]);
    assert!(!ok && err.contains("bad.toml") && err.contains("cell_m"), "{err}");
    assert!(!out.exists(), "no camera file after a failure");
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        4,
        "nothing else left behind"
    );
}

#[test]
fn calibration_video_gives_the_camera() {
    // The views of a campaign, each held for a few frames, as a calibration video.
    let dir = tmp().join("calib-video");
    make(&common::variant("calib-video", |t| t), &dir);
    let video = dir.join("calib.avi");
    let code = opencv::videoio::VideoWriter::fourcc('F', 'F', 'V', '1').unwrap();
    let mut w = opencv::videoio::VideoWriter::new(
        video.to_str().unwrap(),
        code,
        10.0,
        opencv::core::Size::new(640, 360),
        true,
    )
    .unwrap();
    use opencv::videoio::VideoWriterTrait;
    let mut views: Vec<PathBuf> = std::fs::read_dir(dir.join("calib"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_str().unwrap().contains("view_"))
        .collect();
    views.sort();
    for v in &views {
        let img = opencv::imgcodecs::imread(v.to_str().unwrap(), opencv::imgcodecs::IMREAD_COLOR).unwrap();
        for _ in 0..4 {
            w.write(&img).unwrap();
        }
    }
    w.release().unwrap();
    let board = load_board(&dir.join("calib/board.toml")).unwrap();
    let opts = CalibOptions {
        video_frames: 14,
        ..Default::default()
    };
    let c = calibrate(&board, &[video], Some(&dir.join("calib/plane.png")), &opts).unwrap();
    assert!(c.views_used() >= 12, "{:?}", c.views);
    assert!(c.views.iter().all(|v| v.image.contains("calib.avi#frame")));
    check_against_truth(&dir, &c, &TARGETS);
}

/// The board found by glidelab's detector in calibration image `name` of a campaign.
fn detect_view(dir: &Path, board: &glidelab::calib::BoardSpec, name: &str) -> glidelab::calib::Detection {
    let img = opencv::imgcodecs::imread(
        dir.join("calib").join(name).to_str().unwrap(),
        opencv::imgcodecs::IMREAD_GRAYSCALE,
    )
    .unwrap();
    glidelab::calib::detect(&img, board, glidelab::calib::ChessMethod::Classic).unwrap()
}

/// Detected minus true pixel (du, dv) of each point of a detection with absolute indices, against
/// the true corners of its image (row by row, `nx` along).
fn offsets(d: &glidelab::calib::Detection, truth: &[(f64, f64)], nx: u32) -> Vec<(f64, f64)> {
    d.pixels
        .iter()
        .zip(&d.ids)
        .map(|(p, &(i, j))| {
            let t = truth[(j as u32 * nx + i as u32) as usize];
            (p.x as f64 - t.0, p.y as f64 - t.1)
        })
        .collect()
}

#[test]
fn line_grid_intersections_sit_where_projectpoints_puts_them() {
    // The rendered line grid against cv::projectPoints of the true camera, through glidelab's own
    // detector (OpenCV has none for line grids): both the rendering and the detector are checked.
    let dir = tmp().join("calib-grid-truth");
    make(
        &common::variant("calib-grid-truth", |t| t.replace("views = 14", "views = 9")),
        &dir,
    );
    let board = load_board(&dir.join("calib/board.toml")).unwrap();
    let truth = common::truth_corners(&dir);
    let (nx, nz) = board.corner_grid();
    let (mut all, mut inner, mut partial) = (Vec::new(), Vec::new(), 0);
    for i in 1..=9 {
        let name = format!("view_{i:02}.png");
        let d = detect_view(&dir, &board, &name);
        if !d.complete {
            // A strongly foreshortened view can lose a border row of its small far cells; its
            // indices are then relative (checked by `detect_grid` with an offset search).
            partial += 1;
            continue;
        }
        // Strongly foreshortened views lose some of their small far cells.
        assert!(
            d.pixels.len() as u32 >= nx * nz * 70 / 100,
            "{name}: {} of {} intersections",
            d.pixels.len(),
            nx * nz
        );
        for (&(gi, gj), (du, dv)) in d.ids.iter().zip(offsets(&d, &truth[&name], nx)) {
            let e = du.hypot(dv);
            all.push(e);
            if gi > 0 && gj > 0 && (gi as u32) < nx - 1 && (gj as u32) < nz - 1 {
                inner.push(e);
            }
        }
    }
    assert!(partial <= 1, "{partial} of 9 views lost their border");
    let rms = |x: &[f64]| (x.iter().map(|e| e * e).sum::<f64>() / x.len() as f64).sqrt();
    eprintln!(
        "line grid: RMS {:.3} px over {} intersections, {:.3} px inside the border",
        rms(&all),
        all.len(),
        rms(&inner)
    );
    assert!(rms(&inner) < 0.035, "interior intersections: RMS {:.3} px", rms(&inner));
    assert!(rms(&all) < 0.06, "all intersections: RMS {:.3} px", rms(&all));
}

#[test]
fn charuco_campaign_uses_boards_partly_in_view() {
    // A ChArUco board (12 x 8 squares of 12 cm, 4x4 markers) on 1280 x 720 frames: the last corner
    // views put it partly out of the image, where a chessboard could not be found at all.
    let spec = common::charuco_variant("calib-charuco", 12, 8, 0.12, 0.075, |t| {
        t.replace("width_px = 640", "width_px = 1280")
            .replace("height_px = 360", "height_px = 720")
            .replace("fx_px = 360.0", "fx_px = 720.0")
            .replace("fy_px = 360.0", "fy_px = 720.0")
            .replace("cx_px = 321.0", "cx_px = 642.0")
            .replace("cy_px = 178.5", "cy_px = 357.0")
    });
    let dir = tmp().join("calib-charuco");
    make(&spec, &dir);
    let c = calibrate_campaign(&dir);
    assert_eq!(c.views_used(), 14, "{:?}", c.views);
    let full = 11 * 7;
    let partial: Vec<&str> = c
        .views
        .iter()
        .filter(|v| v.points + v.points_dropped < full * 9 / 10)
        .map(|v| v.image.as_str())
        .collect();
    assert!(
        partial.len() >= 3,
        "views with the board partly out of the image: {partial:?}"
    );
    assert!(c.plane.as_ref().unwrap().points == full);
    // ChArUco corners are measured less well than a line grid's intersections here (about 0.06 px
    // RMS against the truth, from a cornerSubPix window kept short of the markers) and are fewer,
    // so the undistortion reaches about 0.15 px at the image corners.
    check_against_truth(
        &dir,
        &c,
        &Bounds {
            undistort_px: 0.35,
            ..TARGETS
        },
    );
}

#[test]
fn charuco_corners_sit_where_projectpoints_puts_them() {
    // OpenCV's ChArUco corners (refined by glidelab) on the rendered board against
    // cv::projectPoints of the true camera, with their absolute indices.
    let dir = tmp().join("calib-charuco-truth");
    let spec = common::charuco_variant("calib-charuco-truth", 8, 5, 0.18, 0.11, |t| {
        t.replace("views = 14", "views = 12")
    });
    make(&spec, &dir);
    let board = load_board(&dir.join("calib/board.toml")).unwrap();
    let truth = common::truth_corners(&dir);
    let (nx, _) = board.corner_grid();
    let (mut errs, mut mean) = (Vec::new(), (0.0, 0.0));
    for i in 1..=12 {
        let name = format!("view_{i:02}.png");
        let d = detect_view(&dir, &board, &name);
        assert!(d.complete && d.pixels.len() >= 12, "{name}: {} corners", d.pixels.len());
        for (du, dv) in offsets(&d, &truth[&name], nx) {
            errs.push(du.hypot(dv));
            mean = (mean.0 + du, mean.1 + dv);
        }
    }
    let n = errs.len() as f64;
    let rms = (errs.iter().map(|e| e * e).sum::<f64>() / n).sqrt();
    eprintln!(
        "ChArUco: RMS {rms:.3} px over {} corners, mean offset ({:.3}, {:.3}) px",
        errs.len(),
        mean.0 / n,
        mean.1 / n
    );
    // interpolateCornersCharuco alone is off by half a pixel in both axes on these images.
    assert!(
        rms < 0.1 && (mean.0 / n).abs() < 0.02 && (mean.1 / n).abs() < 0.02,
        "RMS {rms:.3} px"
    );
}

#[test]
fn charuco_board_files_are_checked() {
    let b = load_board(Path::new("calib/charuco-12x8.toml")).unwrap();
    assert_eq!(b.corner_grid(), (11, 7));
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("board.toml");
    std::fs::write(&f, "kind = \"charuco\"\ncols = 12\nrows = 8\ncell_m = 0.12\n").unwrap();
    let e = load_board(&f).unwrap_err().to_string();
    assert!(e.contains("board.toml") && e.contains("marker_m"), "{e}");
    std::fs::write(
        &f,
        "kind = \"charuco\"\ncols = 14\nrows = 10\ncell_m = 0.12\nmarker_m = 0.08\ndictionary = \"4x4_50\"\n",
    )
    .unwrap();
    let e = load_board(&f).unwrap_err().to_string();
    assert!(e.contains("holds 50 markers") && e.contains("needs 70"), "{e}");
    std::fs::write(
        &f,
        "kind = \"charuco\"\ncols = 12\nrows = 8\ncell_m = 0.12\nmarker_m = 0.08\ndictionary = \"9x9_5\"\n",
    )
    .unwrap();
    let e = load_board(&f).unwrap_err().to_string();
    assert!(e.contains("board.toml") && e.contains("9x9_5"), "{e}");
}

#[test]
fn rational_model_fits_and_round_trips() {
    // A lens of OpenCV's rational model, 15 % barrel at the image corners (radial factor
    // (1 + 0.1 r^2) / (1 + 0.3 r^2)): k1 k2 p1 p2 k3 cannot follow it, the rational fit can.
    let dir = tmp().join("calib-rational");
    make(
        &common::variant("calib-rational", |t| {
            t.replace(
                "distortion = [-0.12, 0.06, 0.0006, -0.0004, -0.01]",
                "distortion = [0.1, 0.0, 0.0006, -0.0004, 0.0, 0.3, 0.0, 0.0]",
            )
        }),
        &dir,
    );
    let board = load_board(&dir.join("calib/board.toml")).unwrap();
    let plane = dir.join("calib/plane.png");
    let inputs = collect_inputs(&[dir.join("calib")], Some(&plane)).unwrap();
    let c = calibrate(
        &board,
        &inputs,
        Some(&plane),
        &CalibOptions {
            rational: true,
            ..Default::default()
        },
    )
    .unwrap();
    let k = c.intrinsics;
    assert!(k.is_rational() && k.coefficients().len() == 8, "{k:?}");
    // Measured: 0.20 px and 2.5 mm with the rational model; 1.0 px and 9.4 mm with five coefficients.
    let rational = check_against_truth(
        &dir,
        &c,
        &Bounds {
            undistort_px: 0.3,
            ..TARGETS
        },
    );
    let plain = calibrate(&board, &inputs, Some(&plane), &CalibOptions::default()).unwrap();
    let five = measure_against_truth(&dir, &plain);
    assert!(
        five.own_px > 3.0 * rational.own_px && five.map_view_m > 2.0 * rational.map_view_m,
        "five coefficients should not follow this lens"
    );
    let out = tempfile::tempdir().unwrap();
    let yaml = out.path().join("cam.yaml");
    glidelab::calib::write_calibration(&yaml, &c, &board).unwrap();
    let (back, pose) = read_camera_yaml(&yaml).unwrap();
    assert_eq!(back, k);
    assert!(pose.is_some());
    let ros = glidelab::calib::ros_camera_info(&k, "tank");
    assert!(
        ros.contains("distortion_model: rational_polynomial") && ros.contains("cols: 8"),
        "{ros}"
    );
    // The plain model stays plain.
    let ros = glidelab::calib::ros_camera_info(&plain.intrinsics, "tank");
    assert!(
        ros.contains("distortion_model: plumb_bob") && ros.contains("cols: 5"),
        "{ros}"
    );
}
