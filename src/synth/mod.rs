//! Simulated tank campaigns with known truth (`glidelab synth`).
//!
//! A [`spec::CampaignSpec`] says what camera, tank, board, noise and trials to make. [`synthesize`]
//! checks it all, then renders the calibration images (`render`), simulates every trial with the
//! model's dynamics and random currents ([`trial`]), renders each trial's video through the exact
//! camera model with bubbles, flicker, surface reflections, motion blur and sensor noise, writes the
//! glider's onboard log in its own clock, and puts the truth beside it all. The folder it writes
//! looks like a real campaign:
//!
//! ```text
//! campaign.toml  trials.csv  glider.toml
//! calib/board.toml  calib/view_01.png ...  calib/plane.png
//! trials/<id>/video.avi  trials/<id>/log.csv
//! truth/camera.yaml  truth/plane.toml  truth/calib_views.csv  truth/calib_corners.csv
//! truth/glider.toml (the true coefficients; glider.toml holds a prior guess)
//! truth/steady.csv  truth/trials/<id>/frames.csv
//! ```

pub mod records;
pub(crate) mod render;
mod scene;
pub mod spec;
pub mod trial;
mod video;

use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressStyle};
use nalgebra::{Rotation3, Vector3};
use opencv::core::{self as cvcore, Mat, Point2d, Point3d, Scalar, Size, Vector};
use opencv::prelude::*;
use opencv::videoio::{VideoWriter, VideoWriterTrait};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::Distribution;
use rayon::prelude::*;
use serde::Serialize;
use spec::BoardKind;

use crate::camera::{project_points, write_camera_yaml, Intrinsics, PlaneCamera, PlanePose, YamlExtras};
use crate::campaign::TrialsRow;
use crate::error::{Error, Result};
use crate::files::write_atomic;
use crate::table::Table;

use render::{RayGrid, Sprite};
use spec::{BoardSpec, Campaign, CampaignSpec, TrialPlan};
use trial::{Phase, SteadyTruth, TrialRun};
use video::{render_video, wall_background, VideoContext};

/// What `synth` made.
#[derive(Debug, Clone, Serialize)]
pub struct SynthSummary {
    /// The campaign's name.
    pub campaign: String,
    /// Its folder.
    pub output: PathBuf,
    /// Trials.
    pub trials: usize,
    /// Frames rendered.
    pub frames: u64,
    /// Calibration views rendered.
    pub calibration_views: usize,
    /// Seconds taken.
    pub seconds: f64,
    /// Frames rendered per second.
    pub frames_per_second: f64,
    /// Trials whose descent reached the steady glide.
    pub reached_steady: usize,
}

/// Subpixels per pixel and axis: calibration stills and video frames.
const STILL_SUPERSAMPLING: usize = 3;
const VIDEO_SUPERSAMPLING: usize = 2;
/// Grey level of the glider's hull.
const GLIDER_GREY: f32 = 38.0;

fn seed_for(seed: u64, stream: u64) -> u64 {
    seed.wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(stream.wrapping_mul(0xD1B5_4A32_D192_ED03))
        ^ 0x5DEE_CE66
}

/// The four-character code for OpenCV, after checking that this machine can write it.
fn check_codec(spec: &CampaignSpec, dir: &Path) -> Result<i32> {
    let f = spec::fourcc(&spec.camera.codec)?;
    let code = VideoWriter::fourcc(f[0], f[1], f[2], f[3])?;
    // A unique probe file: several syntheses may share the folder.
    let probe = tempfile::Builder::new()
        .prefix(".codec-probe-")
        .suffix(&format!(".{}", spec::video_extension(&spec.camera.codec)))
        .tempfile_in(dir)
        .map_err(|e| Error::io(dir, "cannot write a test video", e))?
        .into_temp_path();
    let size = Size::new(64, 64);
    let ok = (|| -> Result<bool> {
        let mut w = VideoWriter::new(crate::error::utf8(&probe)?, code, 10.0, size, false)?;
        if !w.is_opened()? {
            return Ok(false);
        }
        w.write(&Mat::new_size_with_default(size, cvcore::CV_8UC1, Scalar::all(128.0))?)?;
        w.release()?;
        Ok(std::fs::metadata(&probe).map(|m| m.len() > 0).unwrap_or(false))
    })()
    .unwrap_or(false);
    if !ok {
        return Err(Error::input(format!(
            "camera.codec = '{}': this machine's OpenCV cannot write it (try MJPG)",
            spec.camera.codec
        )));
    }
    Ok(code)
}

/// Makes the campaign of `campaign` in `out` (replaced atomically when everything is written):
/// the calibration images, every trial simulated, then rendered with its log, the campaign's
/// files and the truth, in a working folder swapped into place at the end.
pub fn synthesize(campaign: &Campaign, out: &Path, quiet: bool) -> Result<SynthSummary> {
    let started = std::time::Instant::now();
    let spec = &campaign.spec;
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    crate::files::create_dir_all(parent)?;
    let fourcc = check_codec(spec, parent)?;
    let work = tempfile::Builder::new()
        .prefix(&format!(".{}-partial-", spec.name))
        .tempdir_in(parent)
        .map_err(|e| Error::io(parent, "cannot create a working folder", e))?;
    let dir = work.path();
    for sub in ["calib", "trials", "truth/trials"] {
        crate::files::create_dir_all(&dir.join(sub))?;
    }
    let intr = spec.intrinsics();
    let plane = spec.plane_pose();
    render_calibration(spec, &intr, &plane, dir)?;
    let plans = spec.plan();
    let sims = simulate_trials(campaign, &plans)?;
    let total_frames: u64 = sims.iter().map(|s| s.1).sum();
    let (truths, principal_axis_deg) = render_trials(campaign, &plans, &sims, fourcc, dir, total_frames, quiet)?;
    write_campaign_files(campaign, &plans, &truths, &sims, principal_axis_deg, dir)?;
    write_camera_yaml(
        &dir.join("truth/camera.yaml"),
        &intr,
        Some(&plane),
        &YamlExtras::default(),
    )?;
    let plane_toml = toml::to_string(&serde_json::json!({ "pose": plane, "view": spec.plane }))
        .map_err(|e| Error::input(e.to_string()))?;
    write_atomic(&dir.join("truth/plane.toml"), plane_toml.as_bytes())?;
    swap_into_place(work, parent, out, &spec.name)?;
    let seconds = started.elapsed().as_secs_f64();
    Ok(SynthSummary {
        campaign: spec.name.clone(),
        output: out.to_path_buf(),
        trials: plans.len(),
        frames: total_frames,
        calibration_views: spec.calibration.views as usize,
        seconds,
        frames_per_second: total_frames as f64 / seconds,
        reached_steady: truths
            .iter()
            .filter(|t| t.first().map(|d| d.reached).unwrap_or(false))
            .count(),
    })
}

/// Every trial of `plans` simulated (in parallel, each from its own seed), with its frame count.
fn simulate_trials(campaign: &Campaign, plans: &[TrialPlan]) -> Result<Vec<(TrialRun, u64)>> {
    let spec = &campaign.spec;
    let fps = spec.camera.fps;
    plans
        .par_iter()
        .map(|p| -> Result<(TrialRun, u64)> {
            let g = campaign.glider.glider(&p.wing)?;
            let mut rng = ChaCha8Rng::seed_from_u64(seed_for(spec.seed, 1000 + p.index as u64));
            let run = trial::simulate_trial(
                &g,
                crate::model::Controls {
                    m0_kg: p.m0_kg,
                    rp1_m: p.rp1_m,
                },
                &spec.tank,
                &spec.noise.flow(),
                &mut rng,
            );
            let frames = (run.duration() * fps).floor() as u64 + 1;
            Ok((run, frames))
        })
        .collect()
}

/// Every trial's video (with its per-frame truth) and log rendered into `dir` (in parallel), with
/// a progress bar over `total_frames`; returns each trial's steady truth and the sprite's
/// principal axis (deg).
fn render_trials(
    campaign: &Campaign,
    plans: &[TrialPlan],
    sims: &[(TrialRun, u64)],
    fourcc: i32,
    dir: &Path,
    total_frames: u64,
    quiet: bool,
) -> Result<(Vec<Vec<SteadyTruth>>, f64)> {
    let spec = &campaign.spec;
    let intr = spec.intrinsics();
    let plane = spec.plane_pose();
    let cam = PlaneCamera {
        intrinsics: intr,
        pose: plane,
    };
    // The glide-plane geometry shared by every trial.
    let pc1 = RayGrid::new(&intr, 1)?.plane_coords(&plane);
    let pc2 = RayGrid::new(&intr, VIDEO_SUPERSAMPLING)?.plane_coords(&plane);
    let background = wall_background(&pc2)?;
    // Sprite texels about the size of a subpixel (see render_calibration).
    let px_per_m = intr.fx_px / spec.plane.distance_m;
    let sprite = Sprite::new(
        campaign.glider.body.length_m,
        (1.0 / px_per_m / VIDEO_SUPERSAMPLING as f64).max(1e-4),
    )?;
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(total_frames)
    };
    bar.set_style(
        ProgressStyle::with_template("synth {bar:40} {pos}/{len} frames, {per_sec}, eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let ctx = VideoContext {
        spec,
        cam: &cam,
        pc1: &pc1,
        pc2: &pc2,
        background: &background,
        sprite: &sprite,
        fourcc,
        bar: &bar,
    };
    let truths: Vec<Result<Vec<SteadyTruth>>> = plans
        .par_iter()
        .zip(sims.par_iter())
        .map(|(p, (run, _))| {
            let g = campaign.glider.glider(&p.wing)?;
            let tdir = dir.join("trials").join(&p.trial_id);
            crate::files::create_dir_all(&tdir)?;
            render_video(&ctx, p, run, &tdir, &dir.join("truth/trials").join(&p.trial_id))
                .map_err(|e| Error::input(format!("trial {}: {e}", p.trial_id)))?;
            write_log(spec, &g, p, run, &tdir.join("log.csv"))?;
            Ok([Phase::Descent, Phase::Ascent]
                .iter()
                .filter_map(|&ph| trial::steady_truth(&g, run, ph))
                .collect())
        })
        .collect();
    bar.finish_and_clear();
    let truths = truths.into_iter().collect::<Result<_>>()?;
    Ok((truths, sprite.principal_axis_deg()?))
}

/// The finished working folder `work` swapped into place at `out` (an older campaign there
/// moved aside first and removed after).
fn swap_into_place(work: tempfile::TempDir, parent: &Path, out: &Path, name: &str) -> Result<()> {
    let done = work.keep();
    crate::files::set_readable(&done, 0o755);
    if out.exists() {
        let old = parent.join(format!(".{name}-old-{}", std::process::id()));
        crate::files::rename(out, &old)?;
        crate::files::rename(&done, out)?;
        let _ = std::fs::remove_dir_all(&old);
    } else {
        crate::files::rename(&done, out)?;
    }
    Ok(())
}

fn encode_png(img: &Mat, path: &Path) -> Result<()> {
    let mut buf = Vector::<u8>::new();
    opencv::imgcodecs::imencode(".png", img, &mut buf, &Vector::new())?;
    write_atomic(path, buf.as_slice())
}

/// The pose of a board whose top-left intersection is at tank point (ox, oz) of the glide plane.
pub(crate) fn board_in_plane(plane: &PlanePose, board: &BoardSpec) -> PlanePose {
    let t = plane.translation() + plane.rotation() * Vector3::new(board.origin_x_m, board.origin_z_m, 0.0);
    PlanePose {
        rvec: plane.rvec,
        tvec: [t.x, t.y, t.z],
    }
}

/// Where the calibration views put the board, cycling: the centre, the four corners, the four
/// edges, then the centre and the corners twice more (the corners matter most for the distortion).
const VIEW_ANCHORS: [(f64, f64); 18] = [
    (0.5, 0.5),
    (0.0, 0.0),
    (1.0, 0.0),
    (0.0, 1.0),
    (1.0, 1.0),
    (0.5, 0.0),
    (0.5, 1.0),
    (0.0, 0.5),
    (1.0, 0.5),
    (0.5, 0.5),
    (1.0, 1.0),
    (0.0, 1.0),
    (1.0, 0.0),
    (0.0, 0.0),
    (0.0, 0.0),
    (1.0, 1.0),
    (1.0, 0.0),
    (0.0, 1.0),
];

/// Views from this index of [`VIEW_ANCHORS`] on (the second round of corners) put a line grid or
/// ChArUco board partly out of the image, over its corner, by [`OVERHANG`] of the board's size.
const OVERHANG_FROM: usize = 10;
const OVERHANG: f64 = 0.3;

/// A board pose for calibration view `i`: random tilt and size, pushed towards the view's anchor
/// (a corner or edge of the image, or its centre) as far as every intersection stays `margin`
/// inside, so that the views together cover the image up to its corners.
fn calibration_board_pose<R: Rng>(rng: &mut R, k: &Intrinsics, board: &BoardSpec, i: usize) -> Result<PlanePose> {
    let (nx, nz) = board.corner_grid();
    let (bw, bh) = ((nx - 1) as f64 * board.cell_m, (nz - 1) as f64 * board.cell_m);
    let corners: Vec<Point3d> = board
        .corner_points()
        .iter()
        .map(|&(x, z)| Point3d::new(x, z, 0.0))
        .collect();
    let (w, h) = (k.width_px as f64, k.height_px as f64);
    let margin = 0.015 * w;
    let anchor = VIEW_ANCHORS[i % VIEW_ANCHORS.len()];
    let pose_at = |r: &Rotation3<f64>, d: f64, uc: f64, vc: f64| {
        let ray = Vector3::new((uc - k.cx_px) / k.fx_px, (vc - k.cy_px) / k.fy_px, 1.0);
        let t = ray * d - r * Vector3::new(0.5 * bw, 0.5 * bh, 0.0);
        let rv = r.scaled_axis();
        PlanePose {
            rvec: [rv.x, rv.y, rv.z],
            tvec: [t.x, t.y, t.z],
        }
    };
    // A line grid's whole plate (one cell of margin around the grid) must be in view, for the
    // cells along its border to be seen; a chessboard's outer squares suffice.
    let c = board.cell_m;
    let (x0, z0, x1, z1) = (-c, -c, bw + c, bh + c);
    let plate: Vec<Point3d> = (0..=20)
        .flat_map(|i| {
            let f = i as f64 / 20.0;
            [
                Point3d::new(x0 + f * (x1 - x0), z0, 0.0),
                Point3d::new(x0 + f * (x1 - x0), z1, 0.0),
                Point3d::new(x0, z0 + f * (z1 - z0), 0.0),
                Point3d::new(x1, z0 + f * (z1 - z0), 0.0),
            ]
        })
        .collect();
    let inside = |pose: &PlanePose| -> Result<bool> {
        Ok(project_points(k, pose, &plate)?
            .iter()
            .all(|p| p.x > margin && p.y > margin && p.x < w - margin && p.y < h - margin))
    };
    for _ in 0..500 {
        let r = Rotation3::from_axis_angle(&Vector3::z_axis(), rng.gen_range(-0.35..0.35))
            * Rotation3::from_axis_angle(&Vector3::x_axis(), rng.gen_range(-0.6..0.6))
            * Rotation3::from_axis_angle(&Vector3::y_axis(), rng.gen_range(-0.6..0.6));
        // A chessboard must be whole in view to be found: in the last corner views it is made small
        // instead, for its corners to come near the image's.
        let small = board.kind == BoardKind::Chessboard
            && i % VIEW_ANCHORS.len() >= OVERHANG_FROM
            && anchor.0 != 0.5
            && anchor.1 != 0.5;
        let fill = if anchor == (0.5, 0.5) {
            rng.gen_range(0.55..0.8)
        } else if small {
            rng.gen_range(0.3..0.38)
        } else {
            rng.gen_range(0.45..0.65)
        };
        let d = k.fx_px * bw / (fill * w);
        // The board must stay big enough in the image for its cells to be measured (a third of the
        // width), and fit in it.
        let centred = pose_at(&r, d, 0.5 * w, 0.5 * h);
        let px = project_points(k, &centred, &corners)?;
        let span = px.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max)
            - px.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
        if span < w * if small { 0.25 } else { 1.0 / 3.0 } || !inside(&centred)? {
            continue;
        }
        // Push from the centre towards the anchor, first across then down, while the board stays
        // in view.
        let (mut uc, mut vc) = (0.5 * w, 0.5 * h);
        for axis in 0..2 {
            let target = if axis == 0 { anchor.0 } else { anchor.1 };
            if target == 0.5 {
                continue;
            }
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..20 {
                let mid = 0.5 * (lo + hi);
                let (u, v) = if axis == 0 {
                    (w * (0.5 + mid * (target - 0.5)), vc)
                } else {
                    (uc, h * (0.5 + mid * (target - 0.5)))
                };
                if inside(&pose_at(&r, d, u, v))? {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            if axis == 0 {
                uc = w * (0.5 + lo * (target - 0.5));
            } else {
                vc = h * (0.5 + lo * (target - 0.5));
            }
        }
        // Boards whose detector takes a partly visible board (not the chessboard) overhang the
        // image corner in the last corner views: only there do intersections reach the corners,
        // where the distortion is strongest and otherwise extrapolated.
        if board.kind != BoardKind::Chessboard
            && i % VIEW_ANCHORS.len() >= OVERHANG_FROM
            && anchor.0 != 0.5
            && anchor.1 != 0.5
        {
            let span_v = px.iter().map(|p| p.y).fold(f64::NEG_INFINITY, f64::max)
                - px.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
            let f = if i % VIEW_ANCHORS.len() >= OVERHANG_FROM + 4 {
                1.5 * OVERHANG
            } else {
                OVERHANG
            };
            uc += (anchor.0 - 0.5) * 2.0 * f * span;
            vc += (anchor.1 - 0.5) * 2.0 * f * span_v;
        }
        return Ok(pose_at(&r, d, uc, vc));
    }
    Err(Error::input(
        "cannot place the board in the calibration views: make the board smaller or the camera wider",
    ))
}

/// Renders calib/view_NN.png and calib/plane.png, writes calib/board.toml and the truth of the views.
fn render_calibration(spec: &CampaignSpec, k: &Intrinsics, plane: &PlanePose, dir: &Path) -> Result<()> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed_for(spec.seed, 1));
    let mut poses = Vec::new();
    for i in 0..spec.calibration.views as usize {
        poses.push(calibration_board_pose(&mut rng, k, &spec.board, i)?);
    }
    let in_plane = board_in_plane(plane, &spec.board);
    let rays = RayGrid::new(k, STILL_SUPERSAMPLING)?;
    let corners: Vec<Point3d> = spec
        .board
        .corner_points()
        .iter()
        .map(|&(x, z)| Point3d::new(x, z, 0.0))
        .collect();
    let mut views_table: Vec<(String, PlanePose)> = Vec::new();
    let mut corner_rows: Vec<(String, usize, Point2d)> = Vec::new();
    let named: Vec<(String, PlanePose)> = poses
        .iter()
        .enumerate()
        .map(|(i, p)| (format!("view_{:02}", i + 1), *p))
        .chain([("plane".to_string(), in_plane)])
        .collect();
    let images: Vec<Result<Mat>> = named
        .par_iter()
        .enumerate()
        .map(|(i, (_, pose))| {
            // A texel the size of a subpixel where the board is farthest: nowhere does remap's
            // bilinear lookup then skip texels (which would alias edges); nearer parts are only
            // slightly, and symmetrically, blurred.
            let r = pose.rotation();
            let t = pose.translation();
            let farthest = corners
                .iter()
                .map(|c| (r * Vector3::new(c.x, c.y, 0.0) + t).z)
                .fold(0.0, f64::max);
            let res = (farthest / k.fx_px.max(k.fy_px) / STILL_SUPERSAMPLING as f64).max(5e-5);
            let tex = render::board_texture(&spec.board, res)?;
            let mut img = render::render_plane(&rays, pose, &tex, 120.0)?;
            render::apply_illumination(&mut img, 0.35)?;
            render::finish_u8(&img, spec.noise.pixel_sigma, seed_for(spec.seed, 100 + i as u64))
        })
        .collect();
    for ((name, pose), img) in named.iter().zip(images) {
        encode_png(&img?, &dir.join("calib").join(format!("{name}.png")))?;
        for (j, p) in project_points(k, pose, &corners)?.into_iter().enumerate() {
            corner_rows.push((name.clone(), j, p));
        }
        views_table.push((name.clone(), *pose));
    }
    let board_toml = toml::to_string(&spec.board).map_err(|e| Error::input(e.to_string()))?;
    write_atomic(&dir.join("calib/board.toml"), board_toml.as_bytes())?;
    Table::new()
        .str(
            "image",
            views_table.iter().map(|v| Some(format!("{}.png", v.0))).collect(),
        )
        .f64("rvec_0", views_table.iter().map(|v| Some(v.1.rvec[0])).collect())
        .f64("rvec_1", views_table.iter().map(|v| Some(v.1.rvec[1])).collect())
        .f64("rvec_2", views_table.iter().map(|v| Some(v.1.rvec[2])).collect())
        .f64("tvec_0", views_table.iter().map(|v| Some(v.1.tvec[0])).collect())
        .f64("tvec_1", views_table.iter().map(|v| Some(v.1.tvec[1])).collect())
        .f64("tvec_2", views_table.iter().map(|v| Some(v.1.tvec[2])).collect())
        .write(&dir.join("truth/calib_views.csv"))?;
    Table::new()
        .str(
            "image",
            corner_rows.iter().map(|r| Some(format!("{}.png", r.0))).collect(),
        )
        .i64("corner", corner_rows.iter().map(|r| Some(r.1 as i64)).collect())
        .f64("u_px", corner_rows.iter().map(|r| Some(r.2.x)).collect())
        .f64("v_px", corner_rows.iter().map(|r| Some(r.2.y)).collect())
        .write(&dir.join("truth/calib_corners.csv"))
}

/// The onboard log in the glider's clock: time_s, pressure_pa (gauge), actuator_mm, pump_state, pitch_deg.
fn write_log(
    spec: &CampaignSpec,
    g: &crate::model::Glider,
    plan: &TrialPlan,
    run: &TrialRun,
    path: &Path,
) -> Result<()> {
    let n = &spec.noise;
    let mut rng = ChaCha8Rng::seed_from_u64(seed_for(spec.seed, 9000 + plan.index as u64));
    let scale = 1.0 + n.log_clock_drift_ppm * 1e-6;
    let rho_g = g.env.rho_g();
    let normal = rand_distr::Normal::new(0.0, 1.0).expect("unit normal");
    let mut text = String::from("time_s,pressure_pa,actuator_mm,pump_state,pitch_deg\n");
    let k0 = (n.log_clock_offset_s * n.log_rate_hz).ceil() as i64;
    for k in k0.. {
        let tg = k as f64 / n.log_rate_hz;
        let tv = (tg - n.log_clock_offset_s) / scale;
        if tv > run.duration() {
            break;
        }
        if tv < 0.0 {
            continue;
        }
        let s = run.state_at(tv);
        let c = run.logged_controls_at(tv);
        let pump = u8::from(run.phase_at(tv) == Phase::Turn && c.m0_kg != -plan.m0_kg);
        let p = rho_g * s.z_m + rho_g * n.log_depth_sigma_m * normal.sample(&mut rng);
        let pitch = s.theta.to_degrees() + n.log_pitch_sigma_deg * normal.sample(&mut rng);
        text.push_str(&format!("{tg:.4},{p:.2},{:.3},{pump},{pitch:.3}\n", c.rp1_m * 1e3));
    }
    write_atomic(path, text.as_bytes())
}

/// The glider with every wing set's coefficients moved off the truth by fixed amounts (drag +25 %
/// and -20 %, lift slope +15 %, moment slope -15 %, small offsets for cl0 and cm0).
pub(crate) fn prior_guess(g: &crate::model::GliderFile) -> crate::model::GliderFile {
    let mut p = g.clone();
    for w in p.wings.values_mut() {
        w.cd0 *= 1.25;
        w.cd_alpha2 *= 0.8;
        w.cl0 += 0.02;
        w.cl_alpha *= 1.15;
        w.cm0 += 0.005;
        w.cm_alpha *= 0.85;
    }
    p
}

/// campaign.toml, trials.csv, glider.toml and truth/steady.csv.
fn write_campaign_files(
    campaign: &Campaign,
    plans: &[TrialPlan],
    truths: &[Vec<SteadyTruth>],
    sims: &[(TrialRun, u64)],
    axis_deg: f64,
    dir: &Path,
) -> Result<()> {
    // The lab's glider file holds a prior guess of the coefficients (as from a design study), not
    // the truth, which goes to truth/glider.toml: identification must get there from the data.
    write_atomic(
        &dir.join("glider.toml"),
        prior_guess(&campaign.glider).to_toml().as_bytes(),
    )?;
    write_atomic(
        &dir.join("truth").join("glider.toml"),
        campaign.glider.to_toml().as_bytes(),
    )?;
    write_atomic(
        &dir.join("campaign.toml"),
        campaign_toml(&campaign.spec, plans, axis_deg).as_bytes(),
    )?;
    write_trials_csv(&campaign.spec, plans, dir)?;
    write_steady_truth(&campaign.spec, plans, truths, sims, dir)
}

/// campaign.toml: what `glidelab run` reads, with the sprite's principal axis `axis_deg` as the
/// tracker's pitch offset.
fn campaign_toml(spec: &CampaignSpec, plans: &[TrialPlan], axis_deg: f64) -> String {
    let wings: Vec<String> = {
        let mut w: Vec<String> = plans.iter().map(|p| p.wing.clone()).collect();
        w.dedup();
        w.sort();
        w.dedup();
        w
    };
    format!(
        "# A glide campaign: what `glidelab run` reads. Paths are relative to this file.\n\
         name = \"{name}\"\n\
         glider = \"glider.toml\"\n\
         wings = [{wings}]\n\
         trials = \"trials.csv\"\n\
         fps = {fps}\n\n\
         [calibration]\n\
         board = \"calib/board.toml\"\n\
         images = \"calib\"\n\
         plane_image = \"calib/plane.png\"\n\n\
         # Body pitch minus the pitch of the silhouette's principal axis, as seen by the tracker\n\
         # (measured once per glider, from a side photo at a known pitch).\n\
         [track]\n\
         pitch_offset_deg = {axis:.4}\n\n\
         [tank]\n\
         length_m = {tank_l}\n\
         depth_m = {tank_d}\n\n\
         # Which column of the onboard logs holds what, and in which unit.\n\
         [log]\n\
         time = \"time_s\"\n\
         time_unit = \"s\"\n\
         pressure = \"pressure_pa\"\n\
         pressure_unit = \"Pa\"\n\
         pressure_is_gauge = true\n\
         actuator = \"actuator_mm\"\n\
         actuator_unit = \"mm\"\n\
         pump = \"pump_state\"\n\
         pitch = \"pitch_deg\"\n\
         pitch_unit = \"deg\"\n",
        name = spec.name,
        wings = wings.iter().map(|w| format!("\"{w}\"")).collect::<Vec<_>>().join(", "),
        fps = spec.camera.fps,
        axis = axis_deg,
        tank_l = spec.tank.length_m,
        tank_d = spec.tank.depth_m,
    )
}

/// trials.csv: one row per trial, with its video and log.
fn write_trials_csv(spec: &CampaignSpec, plans: &[TrialPlan], dir: &Path) -> Result<()> {
    let ext = spec::video_extension(&spec.camera.codec);
    let trials: Vec<TrialsRow> = plans
        .iter()
        .map(|p| TrialsRow {
            trial_id: p.trial_id.clone(),
            wing: p.wing.clone(),
            m0_kg: p.m0_kg,
            rp1_m: p.rp1_m,
            repeat: p.repeat as i64,
            video: format!("trials/{}/video.{ext}", p.trial_id),
            log: Some(format!("trials/{}/log.csv", p.trial_id)),
        })
        .collect();
    crate::table::write_rows(&trials, &dir.join("trials.csv"))?;
    Ok(())
}

/// truth/steady.csv: per trial and phase, the model's steady solution and whether (and where) the
/// glide reached it.
fn write_steady_truth(
    spec: &CampaignSpec,
    plans: &[TrialPlan],
    truths: &[Vec<SteadyTruth>],
    sims: &[(TrialRun, u64)],
    dir: &Path,
) -> Result<()> {
    let mut rows: Vec<(&TrialPlan, &SteadyTruth, &TrialRun)> = Vec::new();
    for ((p, ts), (run, _)) in plans.iter().zip(truths).zip(sims) {
        for t in ts {
            rows.push((p, t, run));
        }
    }
    Table::new()
        .str("trial_id", rows.iter().map(|r| Some(r.0.trial_id.clone())).collect())
        .str("wing", rows.iter().map(|r| Some(r.0.wing.clone())).collect())
        .str("phase", rows.iter().map(|r| Some(r.1.phase.to_string())).collect())
        .f64("m0_kg", rows.iter().map(|r| Some(r.1.m0_kg)).collect())
        .f64("rp1_m", rows.iter().map(|r| Some(r.1.rp1_m)).collect())
        .f64("speed_m_s", rows.iter().map(|r| Some(r.1.speed_m_s)).collect())
        .f64(
            "glide_angle_deg",
            rows.iter().map(|r| Some(r.1.glide_angle_deg)).collect(),
        )
        .f64("pitch_deg", rows.iter().map(|r| Some(r.1.pitch_deg)).collect())
        .f64("alpha_deg", rows.iter().map(|r| Some(r.1.alpha_deg)).collect())
        .bool("reached", rows.iter().map(|r| Some(r.1.reached)).collect())
        .f64(
            "steady_duration_s",
            rows.iter().map(|r| Some(r.1.steady_duration_s)).collect(),
        )
        .f64("settled_from_s", rows.iter().map(|r| r.1.settled_from_s).collect())
        .f64(
            "steady_depth_from_m",
            rows.iter().map(|r| r.1.steady_depth_from_m).collect(),
        )
        .f64(
            "steady_depth_to_m",
            rows.iter().map(|r| r.1.steady_depth_to_m).collect(),
        )
        .str(
            "end_reason",
            rows.iter().map(|r| Some(r.2.end_reason.to_string())).collect(),
        )
        .f64(
            "log_clock_offset_s",
            rows.iter().map(|_| Some(spec.noise.log_clock_offset_s)).collect(),
        )
        .f64(
            "log_clock_drift_ppm",
            rows.iter().map(|_| Some(spec.noise.log_clock_drift_ppm)).collect(),
        )
        .write(&dir.join("truth/steady.csv"))
}
