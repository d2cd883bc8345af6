//! Camera calibration and the glide-plane mapping (`glidelab calibrate`, `glidelab map`).
//!
//! [`calibrate`] reads the calibration images (or frames sampled from a calibration video), finds
//! the board in each ([`detect()`]), runs OpenCV's `calibrateCamera` for the intrinsics and lens
//! distortion (k1 k2 p1 p2 k3), rejects views that fail or do not fit and says why, and from the
//! image of the board standing in the glide plane finds the plane's pose (`solvePnP`), so that
//! every pixel maps to tank coordinates ([`crate::camera::PlaneCamera`]). The result is written as
//! an OpenCV FileStorage YAML file, optionally also as a ROS camera_info file.
//!
//! Principal types: [`CalibOptions`] in; a [`Calibration`] out, with a [`ViewResult`] per view,
//! the glide plane's [`PlaneResult`] and every point's [`PointResidual`].

pub mod board;
pub mod detect;
mod line_grid;
mod plane;

use std::path::{Path, PathBuf};
use std::time::Instant;

use opencv::core::{self as cvcore, Mat, Point2f, Point3f, Size, TermCriteria, Vector};
use opencv::imgcodecs;
use opencv::prelude::*;
use opencv::videoio::{self, VideoCapture, VideoCaptureTrait, VideoCaptureTraitConst};
use serde::Serialize;

use crate::camera::{project_points, write_camera_yaml, Intrinsics, PlaneCamera, PlanePose, YamlExtras};
use crate::error::{Error, Result};

pub use board::{load_board, BoardKind, BoardSpec};
pub use detect::{detect, ChessMethod, Detection};
pub(crate) use plane::pose_covariance;

/// One input view and what became of it.
#[derive(Debug, Clone, Serialize)]
pub struct ViewResult {
    /// The image (or video frame) the view is.
    pub image: String,
    /// Whether the calibration used it.
    pub used: bool,
    /// Why the view was not used.
    pub reason: Option<String>,
    /// RMS reprojection error of the view (px).
    pub error_px: Option<f64>,
    /// Points detected (less those dropped).
    pub points: usize,
    /// Points left out for not fitting the camera (more than 4 times the median residual).
    pub points_dropped: usize,
}

/// The glide plane as found from the board standing in it.
#[derive(Debug, Clone, Serialize)]
pub struct PlaneResult {
    /// The image of the board standing in the glide plane.
    pub image: String,
    /// The glide plane's pose in the camera frame.
    pub pose: PlanePose,
    /// RMS reprojection error of its points (px).
    pub rms_px: f64,
    /// Points detected in it.
    pub points: usize,
    /// The pose's covariance (rvec then tvec: rad, m) from the board's points alone
    /// (`plane::pose_covariance`); none where they do not determine it.
    pub pose_covariance: Option<[[f64; 6]; 6]>,
}

/// Detected minus re-projected position of one point of the final fit (px).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct PointResidual {
    /// Index among the views of the final fit (the used views in order, then the plane view).
    pub view: usize,
    /// Residual along image x (px).
    pub du: f64,
    /// Residual along image y (px).
    pub dv: f64,
}

/// The outcome of a calibration.
#[derive(Debug, Clone, Serialize)]
pub struct Calibration {
    /// The camera's intrinsics and distortion.
    pub intrinsics: Intrinsics,
    /// RMS reprojection error over the views used (px).
    pub rms_px: f64,
    /// Every view, used or rejected (with why).
    pub views: Vec<ViewResult>,
    /// The glide plane, where its image was given.
    pub plane: Option<PlaneResult>,
    /// Every point's residual (for the diagnostics' figure).
    #[serde(skip)]
    pub residuals: Vec<PointResidual>,
    /// Detection time per view (s).
    pub detect_seconds_per_view: f64,
    /// Calibration time (s).
    pub calibrate_seconds: f64,
}

impl Calibration {
    /// How many views were used.
    pub fn views_used(&self) -> usize {
        self.views.iter().filter(|v| v.used).count()
    }
    /// The camera with its glide plane, where the plane was calibrated.
    pub fn plane_camera(&self) -> Option<PlaneCamera> {
        self.plane.as_ref().map(|p| PlaneCamera {
            intrinsics: self.intrinsics,
            pose: p.pose,
        })
    }
}

/// Options of [`calibrate`].
#[derive(Debug, Clone, Copy)]
pub struct CalibOptions {
    /// The chessboard detector.
    pub chess: ChessMethod,
    /// A view whose RMS error exceeds this many times the median (and 0.5 px) is rejected.
    pub outlier_factor: f64,
    /// Frames sampled from each calibration video.
    pub video_frames: usize,
    /// OpenCV's rational distortion model (k1 ... k6, p1, p2) instead of k1 k2 p1 p2 k3.
    pub rational: bool,
}

impl Default for CalibOptions {
    fn default() -> Self {
        CalibOptions {
            chess: ChessMethod::Classic,
            outlier_factor: 3.0,
            video_frames: 40,
            rational: false,
        }
    }
}

const IMAGE_EXTENSIONS: [&str; 7] = ["png", "jpg", "jpeg", "bmp", "tif", "tiff", "pgm"];
const VIDEO_EXTENSIONS: [&str; 5] = ["avi", "mp4", "mkv", "mov", "m4v"];

fn extension(p: &Path) -> String {
    p.extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase()
}

/// Expands folders into their images and videos (sorted by name), leaving out `exclude`.
pub fn collect_inputs(inputs: &[PathBuf], exclude: Option<&Path>) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let skip = exclude.and_then(|p| std::fs::canonicalize(p).ok());
    for p in inputs {
        if p.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| Error::io(p, "cannot list the folder", e))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| {
                    let e = extension(f);
                    IMAGE_EXTENSIONS.contains(&e.as_str()) || VIDEO_EXTENSIONS.contains(&e.as_str())
                })
                .collect();
            found.sort();
            if found.is_empty() {
                return Err(Error::file(
                    p,
                    "the folder holds no images (png, jpg, bmp, tif) or videos",
                ));
            }
            out.extend(found);
        } else if p.exists() {
            out.push(p.clone());
        } else {
            return Err(Error::file(p, "no such file or folder"));
        }
    }
    if let Some(s) = skip {
        out.retain(|p| std::fs::canonicalize(p).map(|c| c != s).unwrap_or(true));
    }
    Ok(out)
}

/// A grey image and the name it is reported under.
struct Frame {
    name: String,
    gray: Mat,
}

fn read_gray(path: &Path) -> Result<Mat> {
    let img = imgcodecs::imread(crate::error::utf8(path)?, imgcodecs::IMREAD_GRAYSCALE)
        .map_err(|e| Error::file(path, format!("cannot read the image: {e}")))?;
    if img.empty() {
        return Err(Error::file(
            path,
            "cannot read the image (missing, truncated or not an image)",
        ));
    }
    Ok(img)
}

/// Evenly spaced frames of a calibration video.
fn sample_video(path: &Path, n: usize) -> Result<Vec<Frame>> {
    let mut cap = VideoCapture::from_file(crate::error::utf8(path)?, videoio::CAP_ANY)
        .map_err(|e| Error::file(path, format!("cannot open the video: {e}")))?;
    if !cap.is_opened().unwrap_or(false) {
        return Err(Error::file(path, "cannot open the video"));
    }
    let count = cap.get(videoio::CAP_PROP_FRAME_COUNT).unwrap_or(0.0).max(1.0) as usize;
    let step = (count / n.max(1)).max(1);
    let mut frames = Vec::new();
    let mut img = Mat::default();
    let mut i = 0;
    while cap.read(&mut img).unwrap_or(false) && !img.empty() {
        if i % step == 0 {
            let mut g = Mat::default();
            opencv::imgproc::cvt_color_def(&img, &mut g, opencv::imgproc::COLOR_BGR2GRAY)
                .map_err(|e| Error::file(path, format!("frame {i}: {e}")))?;
            frames.push(Frame {
                name: format!("{}#frame{}", path.display(), i),
                gray: g,
            });
        }
        i += 1;
    }
    if frames.is_empty() {
        return Err(Error::file(path, "the video has no readable frames"));
    }
    Ok(frames)
}

fn object_points(board: &BoardSpec, d: &Detection) -> Vector<Point3f> {
    d.object_points(board)
        .into_iter()
        .map(|(x, z)| Point3f::new(x as f32, z as f32, 0.0))
        .collect()
}

/// Detected minus re-projected position (du, dv) of each detected point (px).
fn point_offsets(k: &Intrinsics, pose: &PlanePose, board: &BoardSpec, d: &Detection) -> Result<Vec<(f64, f64)>> {
    let obj: Vec<opencv::core::Point3d> = d
        .object_points(board)
        .into_iter()
        .map(|(x, z)| opencv::core::Point3d::new(x, z, 0.0))
        .collect();
    let px = project_points(k, pose, &obj)?;
    Ok(px
        .iter()
        .zip(&d.pixels)
        .map(|(p, q)| (q.x as f64 - p.x, q.y as f64 - p.y))
        .collect())
}

/// Reprojection error (px) of each detected point.
fn point_residuals(k: &Intrinsics, pose: &PlanePose, board: &BoardSpec, d: &Detection) -> Result<Vec<f64>> {
    Ok(point_offsets(k, pose, board, d)?
        .into_iter()
        .map(|(du, dv)| du.hypot(dv))
        .collect())
}

fn view_rms(k: &Intrinsics, pose: &PlanePose, board: &BoardSpec, d: &Detection) -> Result<f64> {
    let r = point_residuals(k, pose, board, d)?;
    Ok((r.iter().map(|e| e * e).sum::<f64>() / r.len() as f64).sqrt())
}

/// Drops the points whose residual exceeds `limit`; returns how many.
fn drop_points(d: &mut Detection, residuals: &[f64], limit: f64) -> usize {
    let keep: Vec<bool> = residuals.iter().map(|&e| e <= limit).collect();
    let before = d.pixels.len();
    let mut k = keep.iter();
    d.pixels.retain(|_| k.next().copied().unwrap_or(true));
    let mut k = keep.iter();
    d.ids.retain(|_| k.next().copied().unwrap_or(true));
    before - d.pixels.len()
}

fn mat3(m: &Mat) -> Result<[f64; 3]> {
    let v: Vec<f64> = m.reshape(1, 3)?.try_clone()?.data_typed::<f64>()?.to_vec();
    Ok([v[0], v[1], v[2]])
}

/// Runs `calibrateCamera` on the views; returns intrinsics, RMS and per-view poses.
fn run_calibration(
    board: &BoardSpec,
    dets: &[&Detection],
    size: Size,
    rational_model: bool,
) -> Result<(Intrinsics, f64, Vec<PlanePose>)> {
    let obj: Vector<Vector<Point3f>> = dets.iter().map(|d| object_points(board, d)).collect();
    let img: Vector<Vector<Point2f>> = dets.iter().map(|d| d.pixels.iter().copied().collect()).collect();
    let mut k = Mat::default();
    let mut dist = Mat::default();
    let mut rvecs = Vector::<Mat>::new();
    let mut tvecs = Vector::<Mat>::new();
    let crit = TermCriteria::new(cvcore::TermCriteria_COUNT + cvcore::TermCriteria_EPS, 100, f64::EPSILON)?;
    let flags = if rational_model {
        opencv::calib3d::CALIB_RATIONAL_MODEL
    } else {
        0
    };
    let rms =
        opencv::calib3d::calibrate_camera(&obj, &img, size, &mut k, &mut dist, &mut rvecs, &mut tvecs, flags, crit)?;
    let kv: Vec<f64> = k.data_typed::<f64>()?.to_vec();
    let dv: Vec<f64> = dist.reshape(1, 1)?.try_clone()?.data_typed::<f64>()?.to_vec();
    // Five coefficients, or eight with CALIB_RATIONAL_MODEL.
    let intr = Intrinsics::from_opencv(size.width as u32, size.height as u32, &kv, &dv);
    let mut poses = Vec::new();
    for (r, t) in rvecs.iter().zip(tvecs.iter()) {
        poses.push(PlanePose {
            rvec: mat3(&r)?,
            tvec: mat3(&t)?,
        });
    }
    Ok((intr, rms, poses))
}

/// The pose of the board in one image with known intrinsics (`solvePnP`), and its RMS error.
pub(crate) fn board_pose(k: &Intrinsics, board: &BoardSpec, d: &Detection) -> Result<(PlanePose, f64)> {
    let obj = object_points(board, d);
    let img: Vector<Point2f> = d.pixels.iter().copied().collect();
    let mut rvec = Mat::default();
    let mut tvec = Mat::default();
    opencv::calib3d::solve_pnp(
        &obj,
        &img,
        &k.camera_matrix(),
        &k.dist_coeffs(),
        &mut rvec,
        &mut tvec,
        false,
        opencv::calib3d::SOLVEPNP_ITERATIVE,
    )?;
    let pose = PlanePose {
        rvec: mat3(&rvec)?,
        tvec: mat3(&tvec)?,
    };
    let rms = view_rms(k, &pose, board, d)?;
    Ok((pose, rms))
}

/// The tank-plane pose from the pose of a board whose top-left intersection is at the board's origin.
pub(crate) fn plane_from_board(board_pose: &PlanePose, board: &BoardSpec) -> PlanePose {
    let t = board_pose.translation()
        - board_pose.rotation() * nalgebra::Vector3::new(board.origin_x_m, board.origin_z_m, 0.0);
    PlanePose {
        rvec: board_pose.rvec,
        tvec: [t.x, t.y, t.z],
    }
}

/// Calibrates from `inputs` (images and videos) and, if given, the glide-plane image `plane`:
/// the views read and detected, then calibrated in rounds (views that do not fit rejected, then
/// single points), and the plane's pose from the last round's camera.
pub fn calibrate(
    board: &BoardSpec,
    inputs: &[PathBuf],
    plane: Option<&Path>,
    opts: &CalibOptions,
) -> Result<Calibration> {
    let (frames, plane_frame) = read_frames(inputs, plane, opts)?;
    let all: Vec<&Frame> = frames.iter().chain(plane_frame.iter()).collect();
    let size = common_size(&all)?;
    let started = Instant::now();
    let found: Vec<Result<Detection>> = {
        use rayon::prelude::*;
        all.par_iter().map(|f| detect(&f.gray, board, opts.chess)).collect()
    };
    let detect_seconds_per_view = started.elapsed().as_secs_f64() / all.len() as f64;
    let started = Instant::now();
    let mut found = found.into_iter();
    let mut state = Rounds::new(&frames, &mut found)?;
    state.plane = plane_detection(plane_frame.as_ref(), found.next(), board)?;
    let (intrinsics, rms_px, final_poses) = state.calibrate(board, size, opts)?;
    // The rounds end right after a fit (or after a round that changed nothing), so the used views
    // and the plane view are exactly those the last fit saw, in its order.
    let final_dets = state.detections.iter().flatten().chain(state.plane.as_ref());
    let mut residuals = Vec::new();
    for (v, (pose, d)) in final_poses.iter().zip(final_dets).enumerate() {
        for (du, dv) in point_offsets(&intrinsics, pose, board, d)? {
            residuals.push(PointResidual { view: v, du, dv });
        }
    }
    let plane = match (&state.plane, &plane_frame) {
        (Some(d), Some(f)) => {
            let (bp, rms) = board_pose(&intrinsics, board, d)?;
            let pose = plane_from_board(&bp, board);
            Some(PlaneResult {
                image: f.name.clone(),
                pose,
                rms_px: rms,
                points: d.pixels.len(),
                pose_covariance: pose_covariance(&intrinsics, &pose, board, d).ok(),
            })
        }
        _ => None,
    };
    Ok(Calibration {
        intrinsics,
        rms_px,
        views: state.views,
        plane,
        residuals,
        detect_seconds_per_view,
        calibrate_seconds: started.elapsed().as_secs_f64(),
    })
}

/// The calibration views (images, and frames sampled from videos) and the glide-plane image.
fn read_frames(inputs: &[PathBuf], plane: Option<&Path>, opts: &CalibOptions) -> Result<(Vec<Frame>, Option<Frame>)> {
    let mut frames = Vec::new();
    for p in inputs {
        if VIDEO_EXTENSIONS.contains(&extension(p).as_str()) {
            frames.extend(sample_video(p, opts.video_frames)?);
        } else {
            frames.push(Frame {
                name: p.display().to_string(),
                gray: read_gray(p)?,
            });
        }
    }
    let plane_frame = match plane {
        Some(p) => Some(Frame {
            name: p.display().to_string(),
            gray: read_gray(p)?,
        }),
        None => None,
    };
    Ok((frames, plane_frame))
}

/// The images' one size; an error naming those of another size, or where there is none.
fn common_size(all: &[&Frame]) -> Result<Size> {
    if all.is_empty() {
        return Err(Error::input("no calibration images given"));
    }
    let size = all[0].gray.size()?;
    let odd: Vec<String> = all
        .iter()
        .filter(|f| f.gray.size().map(|s| s != size).unwrap_or(true))
        .map(|f| format!("{} ({}x{})", f.name, f.gray.cols(), f.gray.rows()))
        .collect();
    if !odd.is_empty() {
        return Err(Error::input(format!(
            "the images are not all of one size: {} is {}x{}, but {}",
            all[0].name,
            size.width,
            size.height,
            odd.join(", ")
        )));
    }
    Ok(size)
}

/// The glide-plane view's detection: it must show the whole board, whose intersections then have
/// absolute indices that fix the tank origin.
fn plane_detection(
    frame: Option<&Frame>,
    found: Option<Result<Detection>>,
    board: &BoardSpec,
) -> Result<Option<Detection>> {
    match (frame, found) {
        (Some(_), Some(Ok(d))) if d.complete => Ok(Some(d)),
        (Some(f), Some(Ok(d))) => Err(Error::input(format!(
            "{}: the board standing in the glide plane must be fully in view to fix the tank origin; \
             found {} of its {} intersections, not spanning the board",
            f.name,
            d.pixels.len(),
            board.corner_grid().0 * board.corner_grid().1
        ))),
        (Some(f), Some(Err(e))) => Err(Error::input(format!(
            "{}: the board in the glide plane was not found: {}",
            f.name,
            e.chain()
        ))),
        _ => Ok(None),
    }
}

/// The calibration's rounds: each view's result, its detection while it is used (None once
/// rejected), and the glide-plane view's detection.
struct Rounds {
    views: Vec<ViewResult>,
    detections: Vec<Option<Detection>>,
    plane: Option<Detection>,
}

/// Rounds of calibrating: the views that do not fit, then the points, rejected between them.
const CALIBRATION_ROUNDS: usize = 3;
/// A point whose residual is over this many times the median of all points (and over
/// POINT_FLOOR_PX) is a detection gone wrong (a line grid's border next to clutter, a reflection
/// on a corner).
const POINT_OUTLIER_FACTOR: f64 = 4.0;
const POINT_FLOOR_PX: f64 = 0.1;
/// A view is rejected only where its error is over this much (px), whatever the median.
const VIEW_FLOOR_PX: f64 = 0.5;

/// A camera, its RMS reprojection error and the poses of the views it was fitted to.
type Fit = (Intrinsics, f64, Vec<PlanePose>);

impl Rounds {
    /// Each of `frames`' views with its detection from `found` (in the same order).
    fn new(frames: &[Frame], found: &mut impl Iterator<Item = Result<Detection>>) -> Result<Self> {
        let mut views = Vec::with_capacity(frames.len());
        let mut detections = Vec::with_capacity(frames.len());
        for f in frames {
            let d = found
                .next()
                .ok_or_else(|| Error::input("calibration: a view went missing in detection"))?;
            views.push(ViewResult {
                image: f.name.clone(),
                used: d.is_ok(),
                reason: d.as_ref().err().map(Error::chain),
                error_px: None,
                points: d.as_ref().map(|d| d.pixels.len()).unwrap_or(0),
                points_dropped: 0,
            });
            detections.push(d.ok());
        }
        Ok(Rounds {
            views,
            detections,
            plane: None,
        })
    }

    /// Calibrates; drops views that do not fit, then single points that do not; calibrates again.
    fn calibrate(&mut self, board: &BoardSpec, size: Size, opts: &CalibOptions) -> Result<Fit> {
        let mut result = None;
        for round in 0..CALIBRATION_ROUNDS {
            let mut dets: Vec<&Detection> = self.detections.iter().flatten().collect();
            if let Some(p) = &self.plane {
                dets.push(p);
            }
            if dets.len() < 3 {
                return Err(self.too_few(dets.len()));
            }
            let (intr, rms, poses) = run_calibration(board, &dets, size, opts.rational)?;
            let used: Vec<usize> = (0..self.detections.len())
                .filter(|&i| self.detections[i].is_some())
                .collect();
            for (j, &i) in used.iter().enumerate() {
                let d = self.detections[i]
                    .as_ref()
                    .ok_or_else(|| Error::input("calibration: a used view lost its detection"))?;
                self.views[i].error_px = Some(view_rms(&intr, &poses[j], board, d)?);
            }
            result = Some((intr, rms, poses));
            if round == CALIBRATION_ROUNDS - 1 {
                break;
            }
            if self.reject_views(&used, opts) {
                continue;
            }
            let (intr, _, poses) = result.as_ref().ok_or_else(|| Error::input("calibration: no fit"))?;
            if self.drop_points(intr, poses, &used, board)? == 0 {
                break;
            }
        }
        result.ok_or_else(|| Error::input("calibration: no round of calibrateCamera ran"))
    }

    /// The error where fewer than three views have the board found.
    fn too_few(&self, usable: usize) -> Error {
        let why: Vec<String> = self
            .views
            .iter()
            .filter(|v| !v.used)
            .map(|v| format!("{}: {}", v.image, v.reason.clone().unwrap_or_default()))
            .collect();
        Error::input(format!(
            "too few views with the board found: {usable} usable, at least 3 are needed{}{}",
            if why.is_empty() { "" } else { "; rejected: " },
            why.join("; ")
        ))
    }

    /// Rejects the used views (`used`) whose error is over `opts.outlier_factor` times the median;
    /// true where any was.
    fn reject_views(&mut self, used: &[usize], opts: &CalibOptions) -> bool {
        let mut errs: Vec<f64> = used.iter().filter_map(|&i| self.views[i].error_px).collect();
        errs.sort_by(f64::total_cmp);
        let median = errs.get(errs.len() / 2).copied().unwrap_or(0.0);
        let limit = (opts.outlier_factor * median).max(VIEW_FLOOR_PX);
        let bad: Vec<usize> = used
            .iter()
            .copied()
            .filter(|&i| self.views[i].error_px.unwrap_or(0.0) > limit)
            .collect();
        for &i in &bad {
            let v = &mut self.views[i];
            v.used = false;
            self.detections[i] = None;
            v.reason = Some(format!(
                "reprojection error {:.2} px, more than {} times the median {:.2} px: \
                 the board was probably found wrongly",
                v.error_px.unwrap_or(0.0),
                opts.outlier_factor,
                median
            ));
        }
        !bad.is_empty()
    }

    /// Drops the points of the used views (`used`, fitted with `poses` in order, the plane view's
    /// last) whose residual is an outlier (see [`POINT_OUTLIER_FACTOR`]); how many were dropped.
    fn drop_points(
        &mut self,
        intr: &Intrinsics,
        poses: &[PlanePose],
        used: &[usize],
        board: &BoardSpec,
    ) -> Result<usize> {
        let mut all: Vec<(Option<usize>, Vec<f64>)> = Vec::new();
        for (j, &i) in used.iter().enumerate() {
            if let Some(d) = &self.detections[i] {
                all.push((Some(i), point_residuals(intr, &poses[j], board, d)?));
            }
        }
        if let Some(p) = &self.plane {
            all.push((None, point_residuals(intr, &poses[used.len()], board, p)?));
        }
        let mut flat: Vec<f64> = all.iter().flat_map(|(_, r)| r.iter().copied()).collect();
        flat.sort_by(f64::total_cmp);
        let limit = (POINT_OUTLIER_FACTOR * flat[flat.len() / 2]).max(POINT_FLOOR_PX);
        let mut dropped = 0;
        for (i, r) in &all {
            let target = match i {
                Some(i) => self.detections[*i].as_mut(),
                None => self.plane.as_mut(),
            };
            let Some(d) = target else { continue };
            let n = drop_points(d, r, limit);
            if let Some(i) = i {
                self.views[*i].points_dropped += n;
                self.views[*i].points -= n;
            }
            dropped += n;
        }
        Ok(dropped)
    }
}

/// Writes the calibration as OpenCV FileStorage YAML (atomically).
pub fn write_calibration(path: &Path, c: &Calibration, board: &BoardSpec) -> Result<()> {
    let used: Vec<&ViewResult> = c.views.iter().filter(|v| v.used).collect();
    let errs: Vec<f64> = used.iter().map(|v| v.error_px.unwrap_or(0.0)).collect();
    let mut extras = YamlExtras::default();
    extras.reals.push(("rms".into(), c.rms_px));
    extras.reals.push(("avg_reprojection_error".into(), c.rms_px));
    extras.reals.push(("nframes".into(), used.len() as f64));
    if !errs.is_empty() {
        extras.mats.push((
            "per_view_reprojection_errors".into(),
            Mat::from_slice(&errs)?.reshape(1, errs.len() as i32)?.try_clone()?,
        ));
    }
    extras.strings.push((
        "views".into(),
        used.iter().map(|v| v.image.as_str()).collect::<Vec<_>>().join(";"),
    ));
    if let Some(p) = &c.plane {
        extras.reals.push(("plane_rms".into(), p.rms_px));
        extras.reals.push(("plane_origin_x_m".into(), board.origin_x_m));
        extras.reals.push(("plane_origin_z_m".into(), board.origin_z_m));
        extras.strings.push(("plane_image".into(), p.image.clone()));
    }
    write_camera_yaml(path, &c.intrinsics, c.plane.as_ref().map(|p| &p.pose), &extras)
}

/// A ROS camera_info YAML file for the intrinsics: distortion model plumb_bob (five
/// coefficients) or rational_polynomial (eight).
pub fn ros_camera_info(k: &Intrinsics, name: &str) -> String {
    let d = k.coefficients();
    let model = if k.is_rational() {
        "rational_polynomial"
    } else {
        "plumb_bob"
    };
    format!(
        "image_width: {w}\nimage_height: {h}\ncamera_name: {name}\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: \
            [{fx}, 0, {cx}, 0, {fy}, {cy}, 0, 0, 1]\n\
         distortion_model: {model}\ndistortion_coefficients:\n  rows: 1\n  cols: {n}\n  data: [{d}]\n\
         rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n\
         projection_matrix:\n  rows: 3\n  cols: 4\n  data: [{fx}, 0, {cx}, 0, 0, {fy}, {cy}, 0, 0, 0, 1, 0]\n",
        model = model,
        n = d.len(),
        d = d.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(", "),
        w = k.width_px,
        h = k.height_px,
        fx = k.fx_px,
        fy = k.fy_px,
        cx = k.cx_px,
        cy = k.cy_px,
    )
}

/// Draws the undistorted glide-plane view with the detected intersections and the board grid
/// re-projected from the calibration (for the report), as PNG.
/// The report's calibration figures in `dir`: reprojection.png/.svg (every point's residual) and,
/// with a plane image, plane_undistorted.png.
pub fn write_diagnostics(dir: &Path, c: &Calibration, board: &BoardSpec, plane: Option<&Path>) -> Result<()> {
    crate::files::create_dir_all(dir)?;
    let pts: Vec<(usize, f64, f64)> = c.residuals.iter().map(|r| (r.view, r.du, r.dv)).collect();
    let title = format!(
        "Reprojection errors, {} views",
        c.views_used() + usize::from(c.plane.is_some())
    );
    crate::plot::residual_scatter(&dir.join("reprojection"), &title, &pts, c.rms_px)?;
    if let Some(p) = plane {
        plane_diagnostic(p, c, board, &dir.join("plane_undistorted.png"))?;
    }
    Ok(())
}

pub(crate) fn plane_diagnostic(plane_image: &Path, c: &Calibration, board: &BoardSpec, out: &Path) -> Result<()> {
    let gray = read_gray(plane_image)?;
    let k = &c.intrinsics;
    let mut und = Mat::default();
    opencv::calib3d::undistort_def(&gray, &mut und, &k.camera_matrix(), &k.dist_coeffs())?;
    let mut color = Mat::default();
    opencv::imgproc::cvt_color_def(&und, &mut color, opencv::imgproc::COLOR_GRAY2BGR)?;
    let det = detect(&gray, board, ChessMethod::Classic).map_err(|e| e.context(plane_image.display().to_string()))?;
    // Detected points, undistorted into the same (pinhole) image.
    let src: Vector<Point2f> = det.pixels.iter().copied().collect();
    let mut dst = Vector::<Point2f>::new();
    opencv::calib3d::undistort_points(
        &src,
        &mut dst,
        &k.camera_matrix(),
        &k.dist_coeffs(),
        &cvcore::no_array(),
        &k.camera_matrix(),
    )?;
    let scale = (k.width_px as f64 / 640.0).max(1.0);
    for p in dst.iter() {
        let c = cvcore::Point::new(p.x.round() as i32, p.y.round() as i32);
        opencv::imgproc::circle(
            &mut color,
            c,
            (3.0 * scale) as i32,
            cvcore::Scalar::new(0.0, 0.0, 255.0, 0.0),
            1,
            opencv::imgproc::LINE_AA,
            0,
        )?;
    }
    let mut buf = Vector::<u8>::new();
    imgcodecs::imencode(".png", &color, &mut buf, &Vector::new())?;
    crate::files::write_atomic(out, buf.as_slice())
}
