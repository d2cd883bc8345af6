//! Simulated campaigns: rendered geometry against OpenCV, truth against the model, determinism and
//! bad specs.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use glidelab::model::{solve_steady, Controls, GliderFile};
use glidelab::synth::spec::load_campaign;
use glidelab::table::{column_bool, column_f64, column_i64, column_str, read_frame};
use opencv::core::{Mat, Point2f, Size, TermCriteria, Vector};
use opencv::prelude::*;
use opencv::videoio::{VideoCapture, CAP_PROP_FPS, CAP_PROP_FRAME_COUNT};
use opencv::{calib3d, imgcodecs, imgproc};

mod common;
use common::{make, tmp, variant, TINY};

/// The tiny campaign, made once for all tests of this file.
fn tiny() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let out = tmp().join("synth-tiny");
        make(Path::new(TINY), &out);
        out
    })
}

fn col_f64(df: &polars::prelude::DataFrame, name: &str) -> Vec<Option<f64>> {
    column_f64(df, name).unwrap()
}
fn col_str(df: &polars::prelude::DataFrame, name: &str) -> Vec<String> {
    column_str(df, name).unwrap().into_iter().map(|s| s.unwrap()).collect()
}

#[test]
fn chessboard_corners_sit_where_projectpoints_puts_them() {
    // Without sensor noise the detector's error is the rendering's own.
    let spec = common::chess_variant("chess", false);
    let out = tmp().join("synth-chess");
    make(&spec, &out);
    let truth = read_frame(&out.join("truth/calib_corners.csv")).unwrap();
    let images: Vec<String> = col_str(&truth, "image");
    let (u, v) = (col_f64(&truth, "u_px"), col_f64(&truth, "v_px"));
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    let mut names = images.clone();
    names.dedup();
    for name in names {
        let img = imgcodecs::imread(
            out.join("calib").join(&name).to_str().unwrap(),
            imgcodecs::IMREAD_GRAYSCALE,
        )
        .unwrap();
        let mut corners = Vector::<Point2f>::new();
        let found = calib3d::find_chessboard_corners(
            &img,
            Size::new(9, 6),
            &mut corners,
            calib3d::CALIB_CB_ADAPTIVE_THRESH | calib3d::CALIB_CB_NORMALIZE_IMAGE,
        )
        .unwrap();
        if !found {
            assert_ne!(name, "plane.png", "OpenCV must find the board in the glide-plane view");
            continue;
        }
        let crit = TermCriteria::new(
            opencv::core::TermCriteria_COUNT + opencv::core::TermCriteria_EPS,
            100,
            1e-4,
        )
        .unwrap();
        imgproc::corner_sub_pix(&img, &mut corners, Size::new(5, 5), Size::new(-1, -1), crit).unwrap();
        let rows: Vec<usize> = (0..images.len()).filter(|&i| images[i] == name).collect();
        assert_eq!(rows.len(), corners.len());
        // OpenCV may list the corners from either end; match the order by the first corner.
        let first = corners.get(0).unwrap();
        let d0 = (first.x as f64 - u[rows[0]].unwrap()).hypot(first.y as f64 - v[rows[0]].unwrap());
        let dn = (first.x as f64 - u[*rows.last().unwrap()].unwrap())
            .hypot(first.y as f64 - v[*rows.last().unwrap()].unwrap());
        let order: Vec<usize> = if d0 < dn {
            rows.clone()
        } else {
            rows.iter().rev().copied().collect()
        };
        let mut sq = 0.0;
        for (c, &r) in corners.iter().zip(&order) {
            let e = (c.x as f64 - u[r].unwrap()).hypot(c.y as f64 - v[r].unwrap());
            worst = worst.max(e);
            sq += e * e;
        }
        let rms = (sq / corners.len() as f64).sqrt();
        assert!(rms < 0.1, "{name}: corner RMS {rms:.3} px against cv::projectPoints");
        let bias = corners.iter().zip(&order).fold((0.0, 0.0), |b, (c, &r)| {
            (b.0 + c.x as f64 - u[r].unwrap(), b.1 + c.y as f64 - v[r].unwrap())
        });
        let n = corners.len() as f64;
        assert!(
            (bias.0 / n).hypot(bias.1 / n) < 0.03,
            "{name}: mean corner offset ({:.3}, {:.3}) px",
            bias.0 / n,
            bias.1 / n
        );
        checked += 1;
    }
    assert!(checked >= 6, "OpenCV found the board in only {checked} images");
    assert!(worst < 0.3, "worst corner {worst:.3} px");
}

/// RMS and largest distance (px) between the projected centre of buoyancy and the centroid of the
/// rendered silhouette, over the frames with the glider fully in view, per trial.
fn centroid_offsets(dir: &Path) -> Vec<(f64, f64, usize)> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir.join("truth/trials")).unwrap() {
        let f = read_frame(&entry.unwrap().path().join("frames.csv")).unwrap();
        let vis = col_str(&f, "visibility");
        let (u, v, su, sv) = (
            col_f64(&f, "u_px"),
            col_f64(&f, "v_px"),
            col_f64(&f, "silhouette_u_px"),
            col_f64(&f, "silhouette_v_px"),
        );
        let d: Vec<f64> = (0..vis.len())
            .filter(|&i| vis[i] == "full")
            .map(|i| (u[i].unwrap() - su[i].unwrap()).hypot(v[i].unwrap() - sv[i].unwrap()))
            .collect();
        let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
        out.push((rms, d.iter().cloned().fold(0.0, f64::max), d.len()));
    }
    out
}

#[test]
fn truth_centroid_matches_the_rendered_silhouette() {
    // Without lens distortion or tilt the projection is a similarity, which maps centroids onto
    // centroids: the rendered silhouette must then sit exactly on the projected centre.
    let spec = variant("straight", |t| {
        t.replace(
            "distortion = [-0.12, 0.06, 0.0006, -0.0004, -0.01]",
            "distortion = [0.0, 0.0, 0.0, 0.0, 0.0]",
        )
        .replace("yaw_deg = 1.5", "yaw_deg = 0.0")
        .replace("pitch_deg = -1.0", "pitch_deg = 0.0")
        .replace("roll_deg = 0.5", "roll_deg = 0.0")
        .replace("views = 14", "views = 4")
    });
    let out = tmp().join("synth-straight");
    make(&spec, &out);
    for (rms, max, n) in centroid_offsets(&out) {
        assert!(n > 100, "only {n} frames with the glider fully in view");
        assert!(
            rms < 0.05 && max < 0.15,
            "undistorted view: centroid offset RMS {rms:.3} px, max {max:.3} px"
        );
    }
    // Through the distorting lens the silhouette's image centroid moves off the projected centre
    // by a small second-order amount (distortion is not affine); frames.csv records both.
    for (rms, max, n) in centroid_offsets(tiny()) {
        assert!(n > 100);
        assert!(
            rms > 0.05 && max < 0.8,
            "distorted view: centroid offset RMS {rms:.3} px, max {max:.3} px"
        );
    }
}

/// Dark-pixel centroid of the glider in a decoded frame, measured against the first frame's
/// background away from the glider: an independent check of the pixels in the video.
#[test]
fn video_shows_the_glider_where_the_truth_says() {
    let dir = tiny();
    let trials = read_frame(&dir.join("trials.csv")).unwrap();
    let video = col_str(&trials, "video")[0].clone();
    let id = col_str(&trials, "trial_id")[0].clone();
    let truth = read_frame(&dir.join("truth/trials").join(&id).join("frames.csv")).unwrap();
    let (su, sv) = (col_f64(&truth, "silhouette_u_px"), col_f64(&truth, "silhouette_v_px"));
    let fronts: Vec<i64> = column_i64(&truth, "front_bubbles")
        .unwrap()
        .into_iter()
        .map(|x| x.unwrap())
        .collect();
    let mut cap = VideoCapture::from_file(dir.join(&video).to_str().unwrap(), opencv::videoio::CAP_ANY).unwrap();
    let count = cap.get(CAP_PROP_FRAME_COUNT).unwrap();
    assert_eq!(count as usize, truth.height(), "frame count");
    assert_eq!(cap.get(CAP_PROP_FPS).unwrap(), 15.0);
    let mut frame = Mat::default();
    let mut errors = Vec::new();
    let mut i = 0;
    while cap.read(&mut frame).unwrap() && !frame.empty() {
        if i % 10 == 0 && fronts[i] == 0 {
            if let (Some(u0), Some(v0)) = (su[i], sv[i]) {
                let mut grey = Mat::default();
                imgproc::cvt_color_def(&frame, &mut grey, imgproc::COLOR_BGR2GRAY).unwrap();
                let (w, h) = (grey.cols() as usize, grey.rows() as usize);
                let data = grey.data_typed::<u8>().unwrap();
                let (mut m, mut mu, mut mv) = (0.0, 0.0, 0.0);
                for y in (v0 as usize).saturating_sub(40)..((v0 as usize) + 40).min(h) {
                    for x in (u0 as usize).saturating_sub(50)..((u0 as usize) + 50).min(w) {
                        let p = data[y * w + x] as f64;
                        let dark = ((120.0 - p) / (120.0 - 38.0)).clamp(0.0, 1.0);
                        m += dark;
                        mu += dark * x as f64;
                        mv += dark * y as f64;
                    }
                }
                if m > 50.0 {
                    errors.push((mu / m - u0).hypot(mv / m - v0));
                }
            }
        }
        i += 1;
    }
    assert!(errors.len() > 20, "only {} frames measured", errors.len());
    let mut sorted = errors.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    assert!(
        median < 0.5,
        "median centroid offset {median:.3} px in the decoded video"
    );
}

#[test]
fn truth_steady_solution_equals_solve() {
    let dir = tiny();
    let g = GliderFile::load(&dir.join("truth/glider.toml")).unwrap();
    let s = read_frame(&dir.join("truth/steady.csv")).unwrap();
    let wings: Vec<String> = col_str(&s, "wing");
    let (m0, rp1, v, ga) = (
        col_f64(&s, "m0_kg"),
        col_f64(&s, "rp1_m"),
        col_f64(&s, "speed_m_s"),
        col_f64(&s, "glide_angle_deg"),
    );
    assert!(s.height() >= 3);
    for i in 0..s.height() {
        let sol = solve_steady(
            &g.glider(&wings[i]).unwrap(),
            Controls {
                m0_kg: m0[i].unwrap(),
                rp1_m: rp1[i].unwrap(),
            },
        );
        let p = sol.preferred().unwrap();
        assert_eq!(p.speed_m_s, v[i].unwrap());
        assert_eq!(p.glide_angle_rad.to_degrees(), ga[i].unwrap());
    }
    let reached = column_bool(&s, "reached").unwrap();
    let phases = col_str(&s, "phase");
    assert!(
        (0..s.height()).any(|i| phases[i] == "descent" && reached[i] == Some(true)),
        "some descent reaches steady state"
    );
}

#[test]
fn logs_parse_in_the_glider_clock() {
    let dir = tiny();
    let spec = load_campaign(Path::new(TINY)).unwrap().spec;
    let trials = read_frame(&dir.join("trials.csv")).unwrap();
    for i in 0..trials.height() {
        let log = col_str(&trials, "log")[i].clone();
        let mut rdr = csv::Reader::from_path(dir.join(&log)).unwrap();
        let headers = rdr.headers().unwrap().clone();
        assert_eq!(
            headers.iter().collect::<Vec<_>>(),
            ["time_s", "pressure_pa", "actuator_mm", "pump_state", "pitch_deg"]
        );
        let rows: Vec<Vec<f64>> = rdr
            .records()
            .map(|r| r.unwrap().iter().map(|x| x.parse().unwrap()).collect())
            .collect();
        assert!(rows.len() > 100);
        assert!(
            (rows[0][0] - spec.noise.log_clock_offset_s).abs() < 1e-9,
            "the log starts at the glider clock's offset"
        );
        assert!(rows.windows(2).all(|w| (w[1][0] - w[0][0] - 0.1).abs() < 1e-6), "10 Hz");
        let max_p = rows.iter().map(|r| r[1]).fold(0.0, f64::max);
        assert!(
            max_p > 1000.0 * 9.81 * 1.9,
            "the log sees the dive to the programmed depth ({max_p} Pa)"
        );
        assert!(rows.iter().any(|r| r[3] == 1.0), "the pump runs at the turn");
        assert!(rows.iter().any(|r| r[2] < 0.0), "the mass moves aft for the glide up");
    }
}

#[test]
fn same_seed_same_files_other_seed_other_noise() {
    let spec = variant("det", |t| {
        t.replace("views = 14", "views = 4").replace(
            "repeats = 1\n\n[[trials]]\nwing = \"small\"\nm0_kg = 0.025\nrp1_m = 0.007\nrepeats = 1",
            "repeats = 1",
        )
    });
    let other = variant("det2", |t| {
        t.replace("views = 14", "views = 4")
            .replace("seed = 20141", "seed = 7")
            .replace(
                "repeats = 1\n\n[[trials]]\nwing = \"small\"\nm0_kg = 0.025\nrp1_m = 0.007\nrepeats = 1",
                "repeats = 1",
            )
    });
    let (a, b, c) = (tmp().join("det-a"), tmp().join("det-b"), tmp().join("det-c"));
    make(&spec, &a);
    make(&spec, &b);
    make(&other, &c);
    let files = |d: &Path| -> Vec<PathBuf> {
        let mut v = Vec::new();
        let mut stack = vec![d.to_path_buf()];
        while let Some(p) = stack.pop() {
            for e in std::fs::read_dir(&p).unwrap() {
                let e = e.unwrap().path();
                if e.is_dir() {
                    stack.push(e)
                } else {
                    v.push(e.strip_prefix(d).unwrap().to_path_buf())
                }
            }
        }
        v.sort();
        v
    };
    assert_eq!(files(&a), files(&b));
    for f in files(&a) {
        assert!(
            std::fs::read(a.join(&f)).unwrap() == std::fs::read(b.join(&f)).unwrap(),
            "{} differs between two runs",
            f.display()
        );
    }
    let id = "large_20g_7mm_r1";
    let video = format!("trials/{id}/video.avi");
    assert_ne!(
        std::fs::read(a.join(&video)).unwrap(),
        std::fs::read(c.join(&video)).unwrap()
    );
    // The physics of the plan is the same; the noise and currents are not.
    let (sa, sc) = (
        read_frame(&a.join("truth/steady.csv")).unwrap(),
        read_frame(&c.join("truth/steady.csv")).unwrap(),
    );
    assert_eq!(col_f64(&sa, "speed_m_s"), col_f64(&sc, "speed_m_s"));
    let (fa, fc) = (
        read_frame(&a.join(format!("truth/trials/{id}/frames.csv"))).unwrap(),
        read_frame(&c.join(format!("truth/trials/{id}/frames.csv"))).unwrap(),
    );
    let (za, zc) = (col_f64(&fa, "z_m"), col_f64(&fc, "z_m"));
    let n = za.len().min(zc.len());
    let diff = (0..n)
        .map(|i| (za[i].unwrap() - zc[i].unwrap()).abs())
        .fold(0.0, f64::max);
    assert!(diff > 1e-5 && diff < 0.1, "currents move the glider a little: {diff} m");
}

#[test]
fn bad_specs_fail_before_rendering() {
    // Each case: its name, the edit that breaks the spec and what the error must say.
    type Edit = fn(String) -> String;
    let cases: [(&str, Edit, &str); 7] = [
        (
            "bad-flow-time",
            |t: String| t.replace("flow_sigma_m_s = 0.0005", "flow_sigma_m_s = 0.0005\nflow_time_s = -2.0"),
            "noise.flow_time_s = -2: must be positive",
        ),
        (
            "bad-flow-mean",
            |t: String| {
                t.replace(
                    "flow_sigma_m_s = 0.0005",
                    "flow_sigma_m_s = 0.0005\nflow_mean_m_s = [0.2, 0.0]",
                )
            },
            "noise.flow_mean_m_s = [0.2, 0.0]",
        ),
        (
            "bad-wing",
            |t: String| t.replacen("wing = \"small\"", "wing = \"medium\"", 1),
            "unknown wing set 'medium'",
        ),
        (
            "bad-release",
            |t: String| t.replace("release_x_m = 0.4", "release_x_m = 7.0"),
            "tank.release_x_m = 7 is outside the tank",
        ),
        (
            "bad-missing",
            |t: String| t.replace("fps = 15\n", ""),
            "missing field `fps`",
        ),
        (
            "bad-codec",
            |t: String| t.replace("codec = \"MJPG\"", "codec = \"H265\""),
            "camera.codec = 'H265'",
        ),
        (
            "bad-far",
            |t: String| t.replace("length_m = 5.0", "length_m = 2.5"),
            "far wall",
        ),
    ];
    for (name, edit, want) in cases {
        let spec = variant(name, edit);
        let err = load_campaign(&spec).map(|_| ()).unwrap_err().to_string();
        assert!(
            err.contains(want) && err.contains(&format!("{name}.toml")),
            "{name}: {err}"
        );
    }
}

/// The spec's water: a mean current of 2 mm/s along the tank carries the gliding glider 2 mm
/// further every second than still water does (the forces depend on its speed through the
/// water); another correlation time draws other currents; a spec without the new keys has the
/// water it had before they existed (the demo's campaigns stay the same).
#[test]
fn the_water_moves_as_the_spec_says() {
    use glidelab::synth::trial::{simulate_trial, Flow, FLOW_TIME_S};
    use rand::SeedableRng;
    let spec = load_campaign(Path::new(TINY)).unwrap().spec;
    assert_eq!(spec.noise.flow_time_s, FLOW_TIME_S);
    assert_eq!(spec.noise.flow(), Flow::wandering(spec.noise.flow_sigma_m_s));
    let g = GliderFile::load(Path::new("datasets/gliders/reference-miniature.toml"))
        .unwrap()
        .glider("large")
        .unwrap();
    let c = Controls {
        m0_kg: 0.02,
        rp1_m: 0.007,
    };
    let tank = common::simulated::demo_tank();
    let run = |flow: Flow| simulate_trial(&g, c, &tank, &flow, &mut rand_chacha::ChaCha8Rng::seed_from_u64(5));
    let still = run(Flow::still());
    let moving = run(Flow {
        mean_m_s: [0.002, 0.0],
        ..Flow::still()
    });
    // Between 15 and 25 s after the release, the start's lag behind the water (held still, then
    // let go into it) has decayed; the descent turns after about 28 s.
    let dx = |t: f64| moving.state_at(1.0 + t).x_m - still.state_at(1.0 + t).x_m;
    let rate = (dx(25.0) - dx(15.0)) / 10.0;
    assert!(
        (rate / 0.002 - 1.0).abs() < 0.05,
        "the current carried the glider at {rate:.5} m/s"
    );
    let slow = run(Flow {
        time_s: 20.0,
        ..Flow::wandering(0.001)
    });
    let fast = run(Flow::wandering(0.001));
    assert_ne!(slow.flow[1000], fast.flow[1000]);
}
