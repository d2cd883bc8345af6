//! The camera: OpenCV's pinhole model with lens distortion (k1 k2 p1 p2 k3), the pose of the glide
//! plane in front of it, and the mapping between pixels and tank coordinates. Principal types:
//! [`Intrinsics`], [`PlanePose`], and [`PlaneCamera`] (both, read from a camera file).
//!
//! Tank points of the glide plane are OpenCV object points (X, Z, 0): X horizontal, Z depth. A
//! [`PlanePose`] is their rotation and translation into the camera frame, so a tank point projects
//! with `cv::projectPoints` and a pixel maps back by undistorting it (`cv::undistortPoints`) and
//! intersecting its ray with the plane. Camera files use OpenCV's FileStorage YAML layout.

use std::path::Path;

use nalgebra::{Matrix3, Rotation3, Vector3};
use opencv::core::{self as cvcore, Mat, Point2d, Point3d, TermCriteria};
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Intrinsics and lens distortion, in OpenCV's meaning.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Intrinsics {
    /// Image width (px).
    pub width_px: u32,
    /// Image height (px).
    pub height_px: u32,
    /// Focal length along x (px).
    pub fx_px: f64,
    /// Focal length along y (px).
    pub fy_px: f64,
    /// Principal point's x (px).
    pub cx_px: f64,
    /// Principal point's y (px).
    pub cy_px: f64,
    /// k1, k2, p1, p2, k3.
    pub distortion: [f64; 5],
    /// k4, k5, k6 of OpenCV's rational model (all zero: the plain five-coefficient model).
    #[serde(default, skip_serializing_if = "is_plain")]
    pub rational: [f64; 3],
}

fn is_plain(r: &[f64; 3]) -> bool {
    r.iter().all(|&v| v == 0.0)
}

/// Names of `n` distortion coefficients in OpenCV's order (5, or 8 for the rational model).
pub fn coefficient_names(n: usize) -> &'static str {
    if n > 5 {
        "k1 k2 p1 p2 k3 k4 k5 k6"
    } else {
        "k1 k2 p1 p2 k3"
    }
}

/// The pose of the glide plane (object points (X, Z, 0)) in the camera frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanePose {
    /// Rodrigues rotation vector.
    pub rvec: [f64; 3],
    /// Translation (m).
    pub tvec: [f64; 3],
}

impl Intrinsics {
    /// From OpenCV's camera matrix (3 x 3, row by row) and distortion coefficients (5 or 8).
    pub(crate) fn from_opencv(width_px: u32, height_px: u32, k: &[f64], d: &[f64]) -> Self {
        let mut intr = Intrinsics {
            width_px,
            height_px,
            fx_px: k[0],
            fy_px: k[4],
            cx_px: k[2],
            cy_px: k[5],
            distortion: [0.0; 5],
            rational: [0.0; 3],
        };
        intr.set_coefficients(d);
        intr
    }
    pub(crate) fn camera_matrix(&self) -> Mat {
        Mat::from_slice_2d(&[
            [self.fx_px, 0.0, self.cx_px],
            [0.0, self.fy_px, self.cy_px],
            [0.0, 0.0, 1.0],
        ])
        .expect("a 3x3 matrix")
    }
    /// Whether the rational model's k4 k5 k6 are in use.
    pub fn is_rational(&self) -> bool {
        !is_plain(&self.rational)
    }
    /// The distortion coefficients in OpenCV's order: k1 k2 p1 p2 k3, then k4 k5 k6 for the
    /// rational model.
    pub fn coefficients(&self) -> Vec<f64> {
        let mut c = self.distortion.to_vec();
        if self.is_rational() {
            c.extend(self.rational);
        }
        c
    }
    /// Names of [`Self::coefficients`].
    pub fn coefficient_names(&self) -> &'static str {
        coefficient_names(self.coefficients().len())
    }
    /// Takes distortion coefficients in OpenCV's order (up to eight: k1 k2 p1 p2 k3 k4 k5 k6);
    /// missing ones are zero.
    pub(crate) fn set_coefficients(&mut self, d: &[f64]) {
        let at = |i: usize| d.get(i).copied().unwrap_or(0.0);
        self.distortion = [at(0), at(1), at(2), at(3), at(4)];
        self.rational = [at(5), at(6), at(7)];
    }
    pub(crate) fn dist_coeffs(&self) -> Mat {
        Mat::from_slice(&self.coefficients())
            .expect("distortion coefficients")
            .try_clone()
            .expect("clone")
    }

    /// Normalised, undistorted image coordinates (x/z, y/z) of pixels, to an accuracy of 1e-9 px.
    pub fn undistort_normalized(&self, pixels: &[Point2d]) -> Result<Vec<Point2d>> {
        if pixels.is_empty() {
            return Ok(vec![]);
        }
        let src = Mat::from_slice(pixels)?;
        let mut dst = Mat::default();
        let crit = TermCriteria::new(cvcore::TermCriteria_COUNT + cvcore::TermCriteria_EPS, 200, 1e-9)?;
        opencv::calib3d::undistort_points_iter(
            &src,
            &mut dst,
            &self.camera_matrix(),
            &self.dist_coeffs(),
            &cvcore::no_array(),
            &cvcore::no_array(),
            crit,
        )?;
        Ok(dst.data_typed::<Point2d>()?.to_vec())
    }
}

impl PlanePose {
    /// The pose described by the synth spec's `[plane]`: the camera's optical axis meets the plane at
    /// tank point (center_x, center_z) at `distance`; with zero angles the image x runs along +X and
    /// image y along +Z. Yaw turns about the image's vertical axis, pitch about its horizontal axis,
    /// roll about the optical axis (radians).
    pub(crate) fn from_view(distance: f64, yaw: f64, pitch: f64, roll: f64, center_x: f64, center_z: f64) -> Self {
        let r = Rotation3::from_axis_angle(&Vector3::z_axis(), roll)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), pitch)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), yaw);
        let t = Vector3::new(0.0, 0.0, distance) - r * Vector3::new(center_x, center_z, 0.0);
        let rv = r.scaled_axis();
        PlanePose {
            rvec: [rv.x, rv.y, rv.z],
            tvec: [t.x, t.y, t.z],
        }
    }

    /// The rotation from tank-plane to camera coordinates.
    pub fn rotation(&self) -> Matrix3<f64> {
        Rotation3::new(Vector3::new(self.rvec[0], self.rvec[1], self.rvec[2])).into_inner()
    }
    /// The tank-plane origin in camera coordinates (m).
    pub fn translation(&self) -> Vector3<f64> {
        Vector3::new(self.tvec[0], self.tvec[1], self.tvec[2])
    }

    /// The camera seen from the plane: the foot of its centre on the plane (X, Z) and its
    /// distance from it (m). A point `y` closer to the camera than the plane is seen where the
    /// ray through it meets the plane: `foot + (p - foot) D / (D - y)` for its own plane
    /// coordinates p.
    pub fn eye(&self) -> (f64, f64, f64) {
        let c = -(self.rotation().transpose() * self.translation());
        (c.x, c.y, c.z.abs())
    }

    /// Plane points (X, Z) hit by rays with normalised image coordinates; None where a ray misses
    /// the plane (parallel, or the plane behind the camera).
    pub(crate) fn intersect_normalized(&self, rays: &[Point2d]) -> Vec<Option<(f64, f64)>> {
        let r = self.rotation();
        let t = self.translation();
        let n = r.column(2).into_owned();
        let nt = n.dot(&t);
        let rt = r.transpose();
        rays.iter()
            .map(|p| {
                let ray = Vector3::new(p.x, p.y, 1.0);
                let den = n.dot(&ray);
                let s = nt / den;
                if !s.is_finite() || s <= 0.0 {
                    return None;
                }
                let q = rt * (ray * s - t);
                Some((q.x, q.y))
            })
            .collect()
    }
}

/// A calibrated view of the glide plane: intrinsics plus the plane's pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlaneCamera {
    /// The lens: pinhole and distortion.
    pub intrinsics: Intrinsics,
    /// The glide plane's pose in the camera frame.
    pub pose: PlanePose,
}

impl PlaneCamera {
    /// Pixels of tank points (X, Z) in the glide plane, through the full lens model.
    pub fn project(&self, points: &[(f64, f64)]) -> Result<Vec<Point2d>> {
        project_points(
            &self.intrinsics,
            &self.pose,
            &points.iter().map(|&(x, z)| Point3d::new(x, z, 0.0)).collect::<Vec<_>>(),
        )
    }

    /// Tank points (X, Z) of pixels; None for a pixel whose ray misses the plane.
    pub fn pixel_to_plane(&self, pixels: &[Point2d]) -> Result<Vec<Option<(f64, f64)>>> {
        Ok(self
            .pose
            .intersect_normalized(&self.intrinsics.undistort_normalized(pixels)?))
    }
}

impl PlaneCamera {
    /// Reads a camera file that holds the glide plane (from `calibrate --plane`).
    pub fn read(path: &Path) -> Result<Self> {
        let (intrinsics, pose) = read_camera_yaml(path)?;
        let pose = pose.ok_or_else(|| {
            Error::file(
                path,
                "no glide plane in this camera file: calibrate it with an image of \
                the board standing in the glide plane",
            )
        })?;
        Ok(PlaneCamera { intrinsics, pose })
    }
}

/// `cv::projectPoints` of object points for a pose.
pub(crate) fn project_points(k: &Intrinsics, pose: &PlanePose, points: &[Point3d]) -> Result<Vec<Point2d>> {
    if points.is_empty() {
        return Ok(vec![]);
    }
    let obj = Mat::from_slice(points)?;
    let rvec = Mat::from_slice(&pose.rvec)?;
    let tvec = Mat::from_slice(&pose.tvec)?;
    let mut out = Mat::default();
    opencv::calib3d::project_points_def(&obj, &rvec, &tvec, &k.camera_matrix(), &k.dist_coeffs(), &mut out)?;
    Ok(out.data_typed::<Point2d>()?.to_vec())
}

/// Extra scalar and matrix entries written beside the camera in a FileStorage YAML file.
#[derive(Default)]
pub(crate) struct YamlExtras {
    pub reals: Vec<(String, f64)>,
    pub mats: Vec<(String, Mat)>,
    pub strings: Vec<(String, String)>,
}

/// Writes a camera (and optionally the glide-plane pose) in OpenCV's FileStorage YAML layout,
/// atomically; cv2.FileStorage reads it.
pub(crate) fn write_camera_yaml(
    path: &Path,
    k: &Intrinsics,
    pose: Option<&PlanePose>,
    extras: &YamlExtras,
) -> Result<()> {
    let text = (|| -> opencv::Result<String> {
        let mut fs = cvcore::FileStorage::new(".yaml", cvcore::FileStorage_WRITE | cvcore::FileStorage_MEMORY, "")?;
        fs.write_i32("image_width", k.width_px as i32)?;
        fs.write_i32("image_height", k.height_px as i32)?;
        fs.write_mat("camera_matrix", &k.camera_matrix())?;
        let d = k.coefficients();
        fs.write_mat(
            "distortion_coefficients",
            &Mat::from_slice(&d)?.reshape(1, d.len() as i32)?.try_clone()?,
        )?;
        if let Some(p) = pose {
            fs.write_mat("plane_rvec", &Mat::from_slice(&p.rvec)?.reshape(1, 3)?.try_clone()?)?;
            fs.write_mat("plane_tvec", &Mat::from_slice(&p.tvec)?.reshape(1, 3)?.try_clone()?)?;
        }
        for (name, v) in &extras.reals {
            fs.write_f64(name, *v)?;
        }
        for (name, m) in &extras.mats {
            fs.write_mat(name, m)?;
        }
        for (name, s) in &extras.strings {
            fs.write_str(name, s)?;
        }
        fs.release_and_get_string()
    })()
    .map_err(|e| Error::file(path, format!("cannot encode the camera file: {e}")))?;
    crate::files::write_atomic(path, text.as_bytes())
}

/// The top-level entries of an OpenCV FileStorage YAML file, in the layout OpenCV and glidelab
/// write camera files in: scalars (`key: value`) and matrices (`key: !!opencv-matrix` with `rows`,
/// `cols`, `dt` and `data: [ ... ]`, the data possibly over several lines). Read here rather than
/// by OpenCV's FileStorage, whose YAML parser (OpenCV 4.6) never returns on some damaged files
/// (found by fuzzing). Anything else in the file (nested maps, sequences) is passed over.
#[derive(Debug, Default)]
struct YamlEntries {
    scalars: std::collections::HashMap<String, String>,
    matrices: std::collections::HashMap<String, Vec<f64>>,
}

fn parse_opencv_yaml(text: &str, path: &Path) -> Result<YamlEntries> {
    let mut lines = text.lines().enumerate().peekable();
    match lines.peek() {
        Some((_, l)) if l.starts_with("%YAML") => {}
        _ => {
            return Err(Error::file(
                path,
                "not an OpenCV FileStorage YAML file (it does not start with %YAML)",
            ))
        }
    }
    let mut out = YamlEntries::default();
    while let Some((i, line)) = lines.next() {
        let t = line.trim_end();
        if i == 0
            || t.is_empty()
            || t.starts_with('#')
            || t == "---"
            || t == "..."
            || t.starts_with(char::is_whitespace)
        {
            continue;
        }
        let Some((key, rest)) = t.split_once(':') else {
            return Err(Error::line(path, i + 1, format!("expected `key: value`, found {t:?}")));
        };
        let key = key.trim().to_string();
        if rest.trim() != "!!opencv-matrix" {
            out.scalars.insert(key, rest.trim().trim_matches('"').to_string());
            continue;
        }
        // The matrix's indented fields.
        let (mut rows, mut cols, mut data): (Option<usize>, Option<usize>, Option<String>) = (None, None, None);
        while let Some((j, l)) = lines.next_if(|(_, l)| l.starts_with(char::is_whitespace)) {
            let Some((field, value)) = l.trim().split_once(':') else {
                continue;
            };
            let number = |v: &str| {
                v.trim().parse::<usize>().map_err(|_| {
                    Error::line(
                        path,
                        j + 1,
                        format!("{key}.{field}: {:?} is not a whole number", v.trim()),
                    )
                })
            };
            match field.trim() {
                "rows" => rows = Some(number(value)?),
                "cols" => cols = Some(number(value)?),
                "data" => {
                    let mut d = value.trim().to_string();
                    while !d.contains(']') {
                        match lines.next_if(|(_, l)| l.starts_with(char::is_whitespace)) {
                            Some((_, more)) => d.push_str(more),
                            None => return Err(Error::line(path, j + 1, format!("{key}.data: no closing ]"))),
                        }
                    }
                    data = Some(d);
                }
                _ => {}
            }
        }
        let (Some(r), Some(c), Some(d)) = (rows, cols, data) else {
            return Err(Error::line(
                path,
                i + 1,
                format!("{key}: a matrix needs rows, cols and data"),
            ));
        };
        let inner = d.trim().trim_start_matches('[').split(']').next().unwrap_or("");
        let values: Vec<f64> = inner
            .split(',')
            .map(str::trim)
            .filter(|v| !v.is_empty())
            .map(|v| {
                v.parse::<f64>()
                    .map_err(|_| Error::line(path, i + 1, format!("{key}.data: {v:?} is not a number")))
            })
            .collect::<Result<_>>()?;
        if r.checked_mul(c) != Some(values.len()) {
            return Err(Error::line(
                path,
                i + 1,
                format!("{key}: {r} x {c} matrix with {} values", values.len()),
            ));
        }
        out.matrices.insert(key, values);
    }
    Ok(out)
}

fn read_vec(entries: &YamlEntries, name: &str, n: usize, path: &Path) -> Result<Vec<f64>> {
    let v = entries
        .matrices
        .get(name)
        .ok_or_else(|| Error::file(path, format!("missing entry '{name}'")))?;
    if v.len() < n {
        return Err(Error::file(
            path,
            format!("'{name}' has {} values, expected {n}", v.len()),
        ));
    }
    Ok(v.clone())
}

/// Reads a camera YAML (OpenCV FileStorage layout); the plane pose if it has one.
pub fn read_camera_yaml(path: &Path) -> Result<(Intrinsics, Option<PlanePose>)> {
    if !path.exists() {
        return Err(Error::file(path, "no such camera file"));
    }
    let text =
        String::from_utf8_lossy(&std::fs::read(path).map_err(|e| Error::io(path, "cannot read", e))?).into_owned();
    let entries = parse_opencv_yaml(&text, path)?;
    let int = |name: &str| -> Result<u32> {
        let v = entries
            .scalars
            .get(name)
            .ok_or_else(|| Error::file(path, format!("missing entry '{name}'")))?;
        v.parse::<u32>()
            .map_err(|_| Error::file(path, format!("{name}: {v:?} is not a whole number")))
    };
    let k = read_vec(&entries, "camera_matrix", 9, path)?;
    let d = read_vec(&entries, "distortion_coefficients", 4, path)?;
    if ![4, 5, 8].contains(&d.len()) {
        return Err(Error::file(
            path,
            format!(
                "distortion_coefficients has {} values; glidelab reads 4, 5 (k1 k2 p1 p2 k3) or 8 (the rational model)",
                d.len()
            ),
        ));
    }
    let intr = Intrinsics::from_opencv(int("image_width")?, int("image_height")?, &k, &d);
    let pose = if entries.matrices.contains_key("plane_rvec") {
        let r = read_vec(&entries, "plane_rvec", 3, path)?;
        let t = read_vec(&entries, "plane_tvec", 3, path)?;
        Some(PlanePose {
            rvec: [r[0], r[1], r[2]],
            tvec: [t[0], t[1], t[2]],
        })
    } else {
        None
    };
    Ok((intr, pose))
}

/// Point helper for callers that hold (u, v) pairs.
pub fn points(uv: &[(f64, f64)]) -> Vec<Point2d> {
    uv.iter().map(|&(u, v)| Point2d::new(u, v)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam() -> PlaneCamera {
        PlaneCamera {
            intrinsics: Intrinsics {
                width_px: 1280,
                height_px: 720,
                fx_px: 1000.0,
                fy_px: 1002.0,
                cx_px: 641.0,
                cy_px: 358.0,
                distortion: [-0.12, 0.05, 0.0005, -0.0003, 0.0],
                rational: [0.0; 3],
            },
            pose: PlanePose::from_view(2.0, 0.03, -0.02, 0.01, 1.5, 0.75),
        }
    }

    #[test]
    fn zero_angles_look_straight_at_the_centre() {
        let p = PlanePose::from_view(2.0, 0.0, 0.0, 0.0, 1.5, 0.75);
        let mut c = cam();
        c.pose = p;
        c.intrinsics.distortion = [0.0; 5];
        let px = c.project(&[(1.5, 0.75), (1.7, 0.75), (1.5, 0.95)]).unwrap();
        assert!((px[0].x - 641.0).abs() < 1e-9 && (px[0].y - 358.0).abs() < 1e-9);
        assert!((px[1].x - (641.0 + 100.0)).abs() < 1e-9, "image x runs along +X");
        assert!((px[2].y - (358.0 + 100.2)).abs() < 1e-9, "image y runs along +Z");
    }

    #[test]
    fn pixel_to_plane_inverts_projection() {
        let c = cam();
        let pts: Vec<(f64, f64)> = (0..50)
            .map(|i| (0.4 + 0.045 * i as f64, 0.05 + 0.027 * i as f64))
            .collect();
        let px = c.project(&pts).unwrap();
        let back = c.pixel_to_plane(&px).unwrap();
        for (p, b) in pts.iter().zip(back) {
            let b = b.unwrap();
            assert!((p.0 - b.0).abs() < 1e-9 && (p.1 - b.1).abs() < 1e-9, "{p:?} {b:?}");
        }
    }

    #[test]
    fn yaml_round_trip_in_opencv_layout() {
        let c = cam();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("camera.yaml");
        write_camera_yaml(
            &p,
            &c.intrinsics,
            Some(&c.pose),
            &YamlExtras {
                reals: vec![("rms".into(), 0.25)],
                ..Default::default()
            },
        )
        .unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.starts_with("%YAML:1.0"), "{text}");
        assert!(text.contains("camera_matrix: !!opencv-matrix") && text.contains("distortion_coefficients"));
        let (k, pose) = read_camera_yaml(&p).unwrap();
        assert_eq!(k, c.intrinsics);
        assert_eq!(pose.unwrap(), c.pose);
        // OpenCV's own sample camera file (vendored test data) reads too.
        let sample = Path::new("tests/data/opencv-chessboard-9x6/left_intrinsics_opencv_sample.yml");
        let (k, pose) = read_camera_yaml(sample).unwrap();
        assert!((k.fx_px - 535.9157).abs() < 1e-3 && k.width_px == 640 && pose.is_none());
    }
}
