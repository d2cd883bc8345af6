//! Rendering through the exact camera model.
//!
//! Every output pixel is supersampled: each subpixel's ray is undistorted once per camera with
//! OpenCV (`undistortPointsIter`) and intersected with the plane of the scene, which gives its plane
//! point. Boards and the glider are textures in their own plane coordinates, looked up with
//! `cv::remap` at those points, and the subpixels are averaged down (`INTER_AREA`). Lens distortion
//! is therefore in the geometry itself, not painted on.
//!
//! Principal types: a [`RayGrid`] (every subpixel's ray), [`PlaneCoords`] (where the rays meet
//! the glide plane), [`Texture`]s of boards and walls, and the glider's [`Sprite`] at a [`Pose2`].

use opencv::core::{self as cvcore, Mat, Point, Point2d, Rect, Scalar, Size, Vector, CV_32F};
use opencv::imgproc;
use opencv::prelude::*;

use crate::camera::{Intrinsics, PlanePose};
use crate::error::{Error, Result};

use super::spec::{BoardKind, BoardSpec};

/// Normalised rays of every subpixel of a camera, supersampled `k` times per axis.
pub struct RayGrid {
    pub k: usize,
    pub w: usize,
    pub h: usize,
    rays: Vec<Point2d>,
}

impl RayGrid {
    pub fn new(intr: &Intrinsics, k: usize) -> Result<Self> {
        let (w, h) = (intr.width_px as usize * k, intr.height_px as usize * k);
        let kf = k as f64;
        let pixels: Vec<Point2d> = (0..h)
            .flat_map(|j| (0..w).map(move |i| Point2d::new((i as f64 + 0.5) / kf - 0.5, (j as f64 + 0.5) / kf - 0.5)))
            .collect();
        // Undistort in chunks to bound the temporary memory of OpenCV.
        let mut rays = Vec::with_capacity(pixels.len());
        for chunk in pixels.chunks(1 << 18) {
            rays.extend(intr.undistort_normalized(chunk)?);
        }
        Ok(RayGrid { k, w, h, rays })
    }

    /// Plane coordinates (X, Z) of every subpixel for a plane pose; NaN where the ray misses it.
    pub(crate) fn plane_coords(&self, pose: &PlanePose) -> PlaneCoords {
        let hits = pose.intersect_normalized(&self.rays);
        let mut x = Vec::with_capacity(hits.len());
        let mut z = Vec::with_capacity(hits.len());
        for h in hits {
            let (a, b) = h.unwrap_or((f64::NAN, f64::NAN));
            x.push(a as f32);
            z.push(b as f32);
        }
        PlaneCoords {
            w: self.w,
            h: self.h,
            k: self.k,
            x,
            z,
        }
    }
}

/// Plane coordinates of each subpixel of an image (row-major).
pub struct PlaneCoords {
    pub w: usize,
    pub h: usize,
    pub k: usize,
    pub x: Vec<f32>,
    pub z: Vec<f32>,
}

/// An image in plane coordinates: pixel (i, j) has its centre at (x0 + i res, z0 + j res).
pub struct Texture {
    pub mat: Mat,
    pub x0: f64,
    pub z0: f64,
    pub res: f64,
}

/// Maps for `cv::remap` of `tex` over a subpixel window `roi` of the plane coordinates, with the
/// plane point of each subpixel first moved by `transform` (None leaves the subpixel empty).
fn remap_window(
    pc: &PlaneCoords,
    roi: Rect,
    tex: &Texture,
    transform: &dyn Fn(f32, f32) -> Option<(f64, f64)>,
) -> Result<Mat> {
    let (rw, rh) = (roi.width as usize, roi.height as usize);
    let mut mx = Mat::new_rows_cols_with_default(rh as i32, rw as i32, CV_32F, Scalar::all(-1.0))?;
    let mut my = Mat::new_rows_cols_with_default(rh as i32, rw as i32, CV_32F, Scalar::all(-1.0))?;
    {
        let dx = mx.data_typed_mut::<f32>()?;
        let dy = my.data_typed_mut::<f32>()?;
        for j in 0..rh {
            let row = (roi.y as usize + j) * pc.w + roi.x as usize;
            for i in 0..rw {
                let (x, z) = (pc.x[row + i], pc.z[row + i]);
                if x.is_nan() {
                    continue;
                }
                if let Some((a, b)) = transform(x, z) {
                    dx[j * rw + i] = ((a - tex.x0) / tex.res) as f32;
                    dy[j * rw + i] = ((b - tex.z0) / tex.res) as f32;
                }
            }
        }
    }
    let mut out = Mat::default();
    imgproc::remap(
        &tex.mat,
        &mut out,
        &mx,
        &my,
        imgproc::INTER_LINEAR,
        cvcore::BORDER_CONSTANT,
        Scalar::all(f64::NAN),
    )?;
    Ok(out)
}

/// Averages a supersampled image down by `k` (pixel areas).
pub(crate) fn downsample(src: &Mat, k: usize) -> Result<Mat> {
    if k == 1 {
        return src.try_clone().map_err(Error::from);
    }
    let mut out = Mat::default();
    let size = Size::new(src.cols() / k as i32, src.rows() / k as i32);
    imgproc::resize(src, &mut out, size, 0.0, 0.0, imgproc::INTER_AREA)?;
    Ok(out)
}

/// Renders a texture lying in a plane with pose `pose` (object points = texture plane coordinates);
/// pixels that see no texture get `background`. Returns a final-resolution f32 image.
pub(crate) fn render_plane(rays: &RayGrid, pose: &PlanePose, tex: &Texture, background: f32) -> Result<Mat> {
    let pc = rays.plane_coords(pose);
    let full = Rect::new(0, 0, pc.w as i32, pc.h as i32);
    let mut img = remap_window(&pc, full, tex, &|x, z| Some((x as f64, z as f64)))?;
    fill_nan(&mut img, background)?;
    // The lens's blur (a Gaussian PSF of STILL_PSF_PX): without it a sharp edge, point-sampled a few
    // times per pixel, moves in steps of a subpixel (chessboard corners off by up to 0.08 px).
    let mut blurred = Mat::default();
    let sigma = STILL_PSF_PX * rays.k as f64;
    imgproc::gaussian_blur(
        &img,
        &mut blurred,
        Size::new(0, 0),
        sigma,
        sigma,
        cvcore::BORDER_REPLICATE,
    )?;
    downsample(&blurred, rays.k)
}

/// Standard deviation (px) of the lens's point spread in calibration stills.
pub(crate) const STILL_PSF_PX: f64 = 0.35;

fn fill_nan(img: &mut Mat, value: f32) -> Result<()> {
    for v in img.data_typed_mut::<f32>()? {
        if v.is_nan() {
            *v = value;
        }
    }
    Ok(())
}

/// Grey levels of the board: white plate and dark ink.
pub(crate) const BOARD_WHITE: f32 = 215.0;
pub(crate) const BOARD_DARK: f32 = 35.0;

/// Fraction of [a, b] covered by stripes [i p - w/2, i p + w/2] for i in 0..=n.
fn stripe_cover(a: f64, b: f64, p: f64, w: f64, n: u32) -> f64 {
    let mut cov = 0.0;
    let i0 = (((a - w) / p).floor().max(0.0)) as u32;
    let i1 = (((b + w) / p).ceil().min(n as f64)) as u32;
    for i in i0..=i1 {
        let (s0, s1) = (i as f64 * p - 0.5 * w, i as f64 * p + 0.5 * w);
        cov += (b.min(s1) - a.max(s0)).max(0.0);
    }
    cov / (b - a)
}

/// Mean over [a, b] of the square wave that is +1 on [(2m) p, (2m+1) p) and -1 elsewhere, for the
/// cells from `lo` to `hi` (0 outside).
fn square_wave_mean(a: f64, b: f64, p: f64, lo: f64, hi: f64) -> f64 {
    // Integral of the square wave from lo to x.
    let integral = |x: f64| -> f64 {
        let x = x.clamp(lo, hi) - lo;
        let n = (x / p).floor();
        let rem = x - n * p;
        let full = if (n as i64) % 2 == 0 { 0.0 } else { p };
        let part = if (n as i64) % 2 == 0 { rem } else { -rem };
        full + part
    };
    (integral(b) - integral(a)) / (b - a)
}

/// Fraction of [a, b] inside [lo, hi].
fn inside(a: f64, b: f64, lo: f64, hi: f64) -> f64 {
    (b.min(hi) - a.max(lo)).max(0.0) / (b - a)
}

/// The board as a texture in board coordinates (origin at the top-left intersection), exactly
/// box-filtered at resolution `res` (m per texel), with a white margin of one cell.
pub(crate) fn board_texture(b: &BoardSpec, res: f64) -> Result<Texture> {
    if b.kind == BoardKind::Charuco {
        return charuco_texture(b, res);
    }
    let p = b.cell_m;
    let (x_lo, x_hi, z_lo, z_hi) = match b.kind {
        BoardKind::LineGrid => (-p, (b.cols + 1) as f64 * p, -p, (b.rows + 1) as f64 * p),
        BoardKind::Chessboard | BoardKind::Charuco => (-2.0 * p, b.cols as f64 * p, -2.0 * p, b.rows as f64 * p),
    };
    let (nw, nh) = (((x_hi - x_lo) / res).ceil() as i32, ((z_hi - z_lo) / res).ceil() as i32);
    let mut mat = Mat::new_rows_cols_with_default(nh, nw, CV_32F, Scalar::all(BOARD_WHITE as f64))?;
    let data = mat.data_typed_mut::<f32>()?;
    let w = b.line_width_m;
    let ext = |n: u32| (-0.5 * w, n as f64 * p + 0.5 * w);
    for j in 0..nh as usize {
        let zc = z_lo + j as f64 * res;
        let (za, zb) = (zc - 0.5 * res, zc + 0.5 * res);
        for i in 0..nw as usize {
            let xc = x_lo + i as f64 * res;
            let (xa, xb) = (xc - 0.5 * res, xc + 0.5 * res);
            let dark = match b.kind {
                BoardKind::LineGrid => {
                    let (ex0, ex1) = ext(b.cols);
                    let (ez0, ez1) = ext(b.rows);
                    let fx = stripe_cover(xa, xb, p, w, b.cols);
                    let hz = stripe_cover(za, zb, p, w, b.rows);
                    fx * inside(za, zb, ez0, ez1) + hz * inside(xa, xb, ex0, ex1) - fx * hz
                }
                BoardKind::Charuco => unreachable!("drawn by charuco_texture"),
                BoardKind::Chessboard => {
                    // Squares from -p to (cols - 1) p; the top-left square is dark.
                    let (lo_x, hi_x) = (-p, (b.cols - 1) as f64 * p);
                    let (lo_z, hi_z) = (-p, (b.rows - 1) as f64 * p);
                    let sx = square_wave_mean(xa, xb, p, lo_x, hi_x);
                    let sz = square_wave_mean(za, zb, p, lo_z, hi_z);
                    let on = inside(xa, xb, lo_x, hi_x) * inside(za, zb, lo_z, hi_z);
                    0.5 * (on + sx * sz)
                }
            };
            data[j * nw as usize + i] = BOARD_WHITE - (BOARD_WHITE - BOARD_DARK) * dark as f32;
        }
    }
    Ok(Texture {
        mat,
        x0: x_lo,
        z0: z_lo,
        res,
    })
}

/// A ChArUco board as OpenCV draws it (`CharucoBoard::draw`), with a white margin of one square,
/// box-filtered to about `res` (m per texel): drawn at 4 times the resolution with a whole number
/// of pixels per square and averaged down.
fn charuco_texture(b: &BoardSpec, res: f64) -> Result<Texture> {
    use opencv::aruco::CharucoBoardTrait;
    const UP: i32 = 4;
    let per_square = ((b.cell_m / res).ceil() as i32).max(8);
    let hi = per_square * UP;
    let size = Size::new((b.cols as i32 + 2) * hi, (b.rows as i32 + 2) * hi);
    let mut cb = crate::calib::detect::charuco_board(b)?;
    let mut drawn = Mat::default();
    cb.draw(size, &mut drawn, hi, 1)?;
    let mut small = Mat::default();
    imgproc::resize(
        &drawn,
        &mut small,
        Size::new(size.width / UP, size.height / UP),
        0.0,
        0.0,
        imgproc::INTER_AREA,
    )?;
    let mut mat = Mat::default();
    // 0 (ink) to 255 (plate) becomes BOARD_DARK to BOARD_WHITE.
    small.convert_to(
        &mut mat,
        CV_32F,
        ((BOARD_WHITE - BOARD_DARK) / 255.0) as f64,
        BOARD_DARK as f64,
    )?;
    let texel = b.cell_m / per_square as f64;
    // Texel (i, j) covers [i, i + 1) texels from the drawing's corner; the top-left inner corner
    // is a margin and a square (2 squares) in.
    let x0 = (0.5 - 2.0 * per_square as f64) * texel;
    Ok(Texture {
        mat,
        x0,
        z0: x0,
        res: texel,
    })
}

/// Multiplies an image by a smooth illumination field: brighter centre, a slope across, vignetting.
pub(crate) fn apply_illumination(img: &mut Mat, strength: f32) -> Result<()> {
    let (w, h) = (img.cols() as usize, img.rows() as usize);
    let data = img.data_typed_mut::<f32>()?;
    for j in 0..h {
        let y = j as f32 / h as f32 - 0.5;
        for i in 0..w {
            let x = i as f32 / w as f32 - 0.5;
            let gain = 1.0 - strength * (0.9 * (x * x + y * y) + 0.35 * x - 0.25 * y);
            data[j * w + i] *= gain;
        }
    }
    Ok(())
}

/// Adds Gaussian sensor noise with a seeded OpenCV generator and converts to 8-bit grey.
pub(crate) fn finish_u8(img: &Mat, sigma: f64, seed: u64) -> Result<Mat> {
    let mut noisy = img.try_clone()?;
    if sigma > 0.0 {
        let mut noise = Mat::new_rows_cols_with_default(img.rows(), img.cols(), CV_32F, Scalar::all(0.0))?;
        let mut rng = cvcore::RNG::new(seed.max(1))?;
        rng.fill(
            &mut noise,
            cvcore::RNG_NORMAL,
            &Scalar::all(0.0),
            &Scalar::all(sigma),
            false,
        )?;
        let mut sum = Mat::default();
        cvcore::add(&noisy, &noise, &mut sum, &cvcore::no_array(), -1)?;
        noisy = sum;
    }
    let mut out = Mat::default();
    noisy.convert_to(&mut out, cvcore::CV_8U, 1.0, 0.0)?;
    Ok(out)
}

/// The glider's side silhouette as a coverage texture in body coordinates (x forward, z down),
/// with its area centroid at the origin (the centre of buoyancy).
pub struct Sprite {
    pub tex: Texture,
    /// Outline points (body coordinates) for visibility tests.
    pub outline: Vec<(f64, f64)>,
}

fn hull_outline(length: f64) -> Vec<Vec<(f64, f64)>> {
    let a = 0.5 * length;
    let thick = 0.075 * length;
    let n = 48;
    let mut hull = Vec::new();
    // Rounded nose, tapering tail: half-thickness t(s) for s in [-1, 1] (tail to nose).
    let half = |s: f64| thick * (1.0 - s * s).max(0.0).powf(0.55) * (0.75 + 0.25 * s);
    for i in 0..=n {
        let s = 1.0 - 2.0 * i as f64 / n as f64;
        hull.push((a * s, -half(s)));
    }
    for i in 1..n {
        let s = -1.0 + 2.0 * i as f64 / n as f64;
        hull.push((a * s, 0.9 * half(s)));
    }
    let l = length;
    // A swept wing seen from the side and slightly below, and a vertical tail fin.
    let wing = vec![
        (0.06 * l, 0.05 * l),
        (-0.05 * l, 0.16 * l),
        (-0.16 * l, 0.16 * l),
        (-0.10 * l, 0.05 * l),
    ];
    let fin = vec![
        (-0.34 * l, -0.04 * l),
        (-0.47 * l, -0.19 * l),
        (-0.50 * l, -0.18 * l),
        (-0.48 * l, -0.01 * l),
    ];
    vec![hull, wing, fin]
}

impl Sprite {
    /// A glider of `length` rendered at `res` m per texel.
    pub fn new(length: f64, res: f64) -> Result<Self> {
        let polys = hull_outline(length);
        let (x0, z0) = (-0.55 * length, -0.25 * length);
        let (nw, nh) = ((1.1 * length / res).ceil() as i32, (0.5 * length / res).ceil() as i32);
        let mut mat = Mat::new_rows_cols_with_default(nh, nw, CV_32F, Scalar::all(0.0))?;
        let shift = 8;
        let scale = (1 << shift) as f64;
        for poly in &polys {
            let pts: Vector<Point> = poly
                .iter()
                .map(|&(x, z)| {
                    Point::new(
                        (((x - x0) / res) * scale).round() as i32,
                        (((z - z0) / res) * scale).round() as i32,
                    )
                })
                .collect();
            let mut v = Vector::<Vector<Point>>::new();
            v.push(pts);
            imgproc::fill_poly(
                &mut mat,
                &v,
                Scalar::all(1.0),
                imgproc::LINE_AA,
                shift,
                Point::new(0, 0),
            )?;
        }
        // Move the texture so that the area centroid sits at the body origin.
        let m = imgproc::moments(&mat, false)?;
        let (cx, cz) = (x0 + m.m10 / m.m00 * res, z0 + m.m01 / m.m00 * res);
        let outline = polys.iter().flatten().map(|&(x, z)| (x - cx, z - cz)).collect();
        Ok(Sprite {
            tex: Texture {
                mat,
                x0: x0 - cx,
                z0: z0 - cz,
                res,
            },
            outline,
        })
    }

    /// Angle of the silhouette's principal axis from the body's x axis (deg, positive towards +z,
    /// that is nose-down): a tracker measuring pitch from second moments sees the body pitch minus
    /// this angle.
    pub(crate) fn principal_axis_deg(&self) -> Result<f64> {
        let m = imgproc::moments(&self.tex.mat, false)?;
        Ok(0.5 * (2.0 * m.mu11).atan2(m.mu20 - m.mu02).to_degrees())
    }
}

/// Where the glider is during one sub-exposure: centre (X, Z) and pitch, and how far it has
/// left the glide plane towards the camera (m; it is then drawn where the camera sees it, larger)
/// with the cosine of its yaw out of the plane (its length foreshortened by it).
#[derive(Debug, Clone, Copy)]
pub struct Pose2 {
    pub x: f64,
    pub z: f64,
    pub theta: f64,
    pub offset_m: f64,
    pub yaw_cos: f64,
}

/// Where a point of the plane `offset_m` closer to the camera than the glide plane, at its
/// own plane coordinates `p`, is seen on the glide plane, for the camera's [`PlanePose::eye`].
pub(crate) fn seen_at(eye: (f64, f64, f64), offset_m: f64, p: (f64, f64)) -> (f64, f64) {
    if offset_m == 0.0 {
        return p;
    }
    let k = eye.2 / (eye.2 - offset_m);
    (eye.0 + (p.0 - eye.0) * k, eye.1 + (p.1 - eye.1) * k)
}

/// Coverage (0..1) of the glider over a final-resolution window `roi`, averaged over the
/// sub-exposures `poses` (motion blur). `mirror` renders the reflection seen in the underside of
/// the surface instead (only where the plane point lies above the water).
pub(crate) fn glider_coverage(
    pc: &PlaneCoords,
    roi: Rect,
    sprite: &Sprite,
    poses: &[Pose2],
    mirror: bool,
    eye: (f64, f64, f64),
) -> Result<Mat> {
    let k = pc.k as i32;
    let sub = Rect::new(roi.x * k, roi.y * k, roi.width * k, roi.height * k);
    let mut acc = Mat::new_rows_cols_with_default(sub.height, sub.width, CV_32F, Scalar::all(0.0))?;
    for p in poses {
        let (s, c) = p.theta.sin_cos();
        // A ray that meets the glide plane at (x, z) meets the glider's own plane nearer the eye.
        let near = (eye.2 - p.offset_m) / eye.2;
        let tf = |x: f32, z: f32| -> Option<(f64, f64)> {
            let (mut x, mut z) = (x as f64, z as f64);
            if p.offset_m != 0.0 {
                x = eye.0 + (x - eye.0) * near;
                z = eye.1 + (z - eye.1) * near;
            }
            if mirror {
                if z >= 0.0 {
                    return None;
                }
                z = -z;
            }
            let (dx, dz) = (x - p.x, z - p.z);
            Some(((dx * c - dz * s) / p.yaw_cos, dx * s + dz * c))
        };
        let mut cov = remap_window(pc, sub, &sprite.tex, &tf)?;
        fill_nan(&mut cov, 0.0)?;
        let mut sum = Mat::default();
        cvcore::add(&acc, &cov, &mut sum, &cvcore::no_array(), -1)?;
        acc = sum;
    }
    let mut mean = Mat::default();
    acc.convert_to(&mut mean, CV_32F, 1.0 / poses.len() as f64, 0.0)?;
    downsample(&mean, pc.k)
}

/// Centroid (u, v) and area (px) of a coverage window placed at `roi` in the image.
pub(crate) fn coverage_centroid(cov: &Mat, roi: Rect) -> Result<Option<(f64, f64, f64)>> {
    let m = imgproc::moments(cov, false)?;
    if m.m00 <= 1e-9 {
        return Ok(None);
    }
    Ok(Some((
        roi.x as f64 + m.m10 / m.m00,
        roi.y as f64 + m.m01 / m.m00,
        m.m00,
    )))
}
