//! Tracking the glider in tank video: `glidelab track`.
//!
//! One pass over the video, in constant memory:
//! 1. **Background**: the per-pixel median of [`BACKGROUND_SAMPLES`] frames spread evenly over the
//!    video (read by seeking, so the whole video is not decoded twice). The tank background is
//!    static, the glider crosses it, and bubbles are brief, so the median is the empty tank as long
//!    as the glider covers a pixel in fewer than half the samples. A
//!    median is preferred to MOG2 because MOG2 learns a glider that hangs still before release (or
//!    glides slowly) into its background and then loses it, and its per-pixel mixture update costs
//!    more than the decoding; a glide across the view never stays on a pixel for half the video.
//! 2. **Light**: each frame's overall gain against the background (the lamps flicker) is the median
//!    ratio over a sparse grid of pixels.
//! 3. **Detection**: the glider is darker than the tank, bubbles are brighter, and the reflection in
//!    the surface is a faint copy; pixels darker than the background by a threshold (40 % of the
//!    glider's contrast once it is known) form connected components.
//! 4. **Gating**: an OpenCV Kalman filter (constant velocity, pixels) predicts where the glider is;
//!    only components near the prediction and of a plausible size are taken, inside a window
//!    around it. With no track, the largest dark component in the whole frame starts one.
//! 5. **Measurement** in tank coordinates: every pixel of the silhouette gets a coverage between 0
//!    and 1 from its darkness (so edge pixels count in part), bright pixels enclosed by it (a bubble
//!    in front) count as covered, and the position is the coverage- and area-weighted
//!    centroid of the pixels' tank points. That is the glider's area centroid, exact through the
//!    lens distortion (the pixel-space centroid is not). Pitch is the principal axis of the same
//!    second moments, the nose told from the tail by the direction of motion, plus the offset
//!    between the silhouette's axis and the body axis (`pitch_offset_deg`).
//!
//! Every frame gets a quality: `ok`, `partial` (touching the image border), `occluded` (a bubble
//! covers a noticeable part), `lost` (expected in view but not found) or `out_of_view`.

pub mod planemap;

use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use opencv::core::{self as cvcore, Mat, Point, Rect, Scalar, Size, Vector, CV_64F};
use opencv::prelude::*;
use opencv::{imgcodecs, imgproc, video, videoio};
use serde::{Deserialize, Serialize};

use crate::camera::PlaneCamera;
use crate::error::{Error, Result};
use crate::table::{self, Table};
pub use planemap::PlaneMap;

/// Frames sampled for the median background. OpenCV's FFmpeg backend decodes about 17 frames per
/// seek, so this is a compromise between a robust median and the cost of seeking in short videos.
pub const BACKGROUND_SAMPLES: usize = 7;

fn cv(e: opencv::Error) -> Error {
    Error::input(format!("OpenCV: {e}"))
}

/// Per-frame quality of the track.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quality {
    Ok,
    Partial,
    Occluded,
    Lost,
    OutOfView,
}

impl Quality {
    pub fn as_str(self) -> &'static str {
        match self {
            Quality::Ok => "ok",
            Quality::Partial => "partial",
            Quality::Occluded => "occluded",
            Quality::Lost => "lost",
            Quality::OutOfView => "out_of_view",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "ok" => Quality::Ok,
            "partial" => Quality::Partial,
            "occluded" => Quality::Occluded,
            "lost" => Quality::Lost,
            "out_of_view" => Quality::OutOfView,
            _ => return None,
        })
    }
    /// A position was measured (possibly biased, for partial and occluded frames).
    pub fn measured(self) -> bool {
        matches!(self, Quality::Ok | Quality::Partial | Quality::Occluded)
    }
}

/// One frame of a track.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackRow {
    pub frame: usize,
    pub t_s: f64,
    pub u_px: Option<f64>,
    pub v_px: Option<f64>,
    pub x_m: Option<f64>,
    pub z_m: Option<f64>,
    pub pitch_deg: Option<f64>,
    pub area_px: Option<f64>,
    pub quality: Quality,
}

#[derive(Debug, Clone)]
pub struct TrackOptions {
    /// Frame rate to use instead of the container's.
    pub fps: Option<f64>,
    /// Body pitch minus the pitch of the silhouette's principal axis (deg).
    pub pitch_offset_deg: f64,
    /// Smallest silhouette that counts as the glider (pixels).
    pub min_area_px: f64,
    /// Write a superimposed-snapshots image here (PNG).
    pub snapshots: Option<PathBuf>,
    /// Seconds between snapshots.
    pub snapshot_interval_s: f64,
    pub progress: bool,
}

impl Default for TrackOptions {
    fn default() -> Self {
        TrackOptions {
            fps: None,
            pitch_offset_deg: 0.0,
            min_area_px: 40.0,
            snapshots: None,
            snapshot_interval_s: 1.0,
            progress: false,
        }
    }
}

/// What a tracking run did.
#[derive(Debug, Clone, Serialize)]
pub struct TrackSummary {
    pub video: PathBuf,
    pub width_px: u32,
    pub height_px: u32,
    pub fps: f64,
    pub frames_in_container: Option<usize>,
    pub frames_read: usize,
    pub ok: usize,
    pub partial: usize,
    pub occluded: usize,
    pub lost: usize,
    pub out_of_view: usize,
    /// Set when the video ended before the container said it would, or a frame failed to decode.
    pub truncated: Option<String>,
    pub background: String,
    pub seconds: f64,
    pub frames_per_second: f64,
    pub peak_rss_mb: Option<f64>,
}

/// Peak resident memory of this process (Linux), MB.
pub fn peak_rss_mb() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Opens a video with OpenCV's FFmpeg backend.
pub fn open_video(path: &Path) -> Result<videoio::VideoCapture> {
    if !path.is_file() {
        return Err(Error::file(path, "no such video file"));
    }
    let cap = videoio::VideoCapture::from_file(path.to_str().unwrap_or_default(), videoio::CAP_FFMPEG).map_err(cv)?;
    if !cap.is_opened().map_err(cv)? {
        return Err(Error::file(path, "OpenCV's FFmpeg backend cannot open this file as a video"));
    }
    Ok(cap)
}

/// Decodes every frame and does nothing else: the speed limit of tracking. Returns the frame count.
pub fn decode_only(path: &Path) -> Result<usize> {
    let mut cap = open_video(path)?;
    let mut frame = Mat::default();
    let mut n = 0;
    while cap.read(&mut frame).unwrap_or(false) && !frame.empty() {
        n += 1;
    }
    Ok(n)
}

/// Median grey level of the background, scaled by the frame's gain.
fn bg_level_of(bg: &[u8], gain: f32) -> f64 {
    let mut v: Vec<u8> = bg.iter().step_by(997).copied().collect();
    if v.is_empty() {
        return 0.0;
    }
    let mid = v.len() / 2;
    *v.select_nth_unstable(mid).1 as f64 * gain as f64
}

fn to_grey(frame: &Mat) -> Result<Mat> {
    if frame.channels() == 1 {
        return frame.try_clone().map_err(cv);
    }
    let mut g = Mat::default();
    imgproc::cvt_color_def(frame, &mut g, imgproc::COLOR_BGR2GRAY).map_err(cv)?;
    Ok(g)
}

/// Median of sampled frames. Returns the background and how many frames went into it.
fn median_background(cap: &mut videoio::VideoCapture, count: Option<usize>, path: &Path) -> Result<(Mat, usize)> {
    let mut samples: Vec<Mat> = Vec::new();
    let mut frame = Mat::default();
    if let Some(n) = count.filter(|&n| n >= 2) {
        let k = BACKGROUND_SAMPLES.min(n);
        for s in 0..k {
            let idx = ((s as f64 + 0.5) * n as f64 / k as f64) as usize;
            if !cap.set(videoio::CAP_PROP_POS_FRAMES, idx as f64).map_err(cv)? {
                break;
            }
            if cap.read(&mut frame).unwrap_or(false) && !frame.empty() {
                samples.push(to_grey(&frame)?);
            }
        }
    }
    if samples.len() < 5 {
        // No usable frame count or seeking fails: one sequential pass, keeping every stride-th frame
        // and halving the kept set whenever it fills, so memory stays bounded.
        samples.clear();
        cap.set(videoio::CAP_PROP_POS_FRAMES, 0.0).map_err(cv)?;
        let mut stride = 1usize;
        let mut i = 0usize;
        while cap.read(&mut frame).unwrap_or(false) && !frame.empty() {
            if i % stride == 0 {
                samples.push(to_grey(&frame)?);
                if samples.len() >= 2 * BACKGROUND_SAMPLES {
                    samples = samples.into_iter().step_by(2).collect();
                    stride *= 2;
                }
            }
            i += 1;
        }
    }
    cap.set(videoio::CAP_PROP_POS_FRAMES, 0.0).map_err(cv)?;
    if samples.is_empty() {
        return Err(Error::file(path, "no frame of this video can be decoded"));
    }
    let (rows, cols) = (samples[0].rows(), samples[0].cols());
    let data: Vec<&[u8]> = samples.iter().map(|m| m.data_bytes()).collect::<std::result::Result<_, _>>().map_err(cv)?;
    let mut out = Mat::new_rows_cols_with_default(rows, cols, cvcore::CV_8UC1, Scalar::all(0.0)).map_err(cv)?;
    {
        let o = out.data_bytes_mut().map_err(cv)?;
        let mut buf = vec![0u8; data.len()];
        let mid = data.len() / 2;
        for (p, op) in o.iter_mut().enumerate() {
            for (b, d) in buf.iter_mut().zip(&data) {
                *b = d[p];
            }
            *op = *buf.select_nth_unstable(mid).1;
        }
    }
    Ok((out, samples.len()))
}

/// The frame's brightness relative to the background (lamp flicker): median ratio over a grid.
fn frame_gain(grey: &[u8], bg: &[u8], width: usize, buf: &mut Vec<f32>) -> f32 {
    buf.clear();
    let step = 13usize;
    let mut p = width / 2 % step;
    while p < grey.len() {
        if bg[p] > 20 {
            buf.push(grey[p] as f32 / bg[p] as f32);
        }
        p += step * 37 + 1;
    }
    if buf.is_empty() {
        return 1.0;
    }
    let mid = buf.len() / 2;
    *buf.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1
}

/// A dark connected component in a search window.
struct Candidate {
    label: i32,
    bbox: Rect,
    area: f64,
    centroid: (f64, f64),
}

/// What one frame's measurement found.
struct Measurement {
    u: f64,
    v: f64,
    x: f64,
    z: f64,
    axis_deg: f64,
    area_px: f64,
    occluded_px: f64,
    /// Bright pixels at the silhouette's edge (a bubble over its outline).
    notch_px: f64,
    bbox: Rect,
    glider_grey: f64,
    touches_border: bool,
}

struct Tracker<'a> {
    map: &'a PlaneMap,
    cam: &'a PlaneCamera,
    width: i32,
    height: i32,
    kf: video::KalmanFilter,
    tracking: bool,
    misses: usize,
    /// Glider grey level (running).
    glider_grey: Option<f64>,
    /// Reference silhouette area (running median of recent ok frames).
    areas: Vec<f64>,
    last_bbox: Rect,
    last_pitch: Option<f64>,
    last_touched_border: bool,
    opts: &'a TrackOptions,
}

fn mat_at(m: &Mat, r: i32, c: i32) -> f64 {
    *m.at_2d::<f64>(r, c).unwrap_or(&0.0)
}

impl<'a> Tracker<'a> {
    fn new(map: &'a PlaneMap, cam: &'a PlaneCamera, opts: &'a TrackOptions) -> Result<Self> {
        let mut kf = video::KalmanFilter::new(4, 2, 0, CV_64F).map_err(cv)?;
        let f = Mat::from_slice_2d(&[[1.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0, 1.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
            .map_err(cv)?;
        kf.set_transition_matrix(f);
        kf.set_measurement_matrix(Mat::from_slice_2d(&[[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]]).map_err(cv)?);
        // White acceleration of 0.3 px/frame^2 and 0.5 px of measurement noise.
        let q = 0.3f64.powi(2);
        kf.set_process_noise_cov(
            Mat::from_slice_2d(&[
                [q / 4.0, 0.0, q / 2.0, 0.0],
                [0.0, q / 4.0, 0.0, q / 2.0],
                [q / 2.0, 0.0, q, 0.0],
                [0.0, q / 2.0, 0.0, q],
            ])
            .map_err(cv)?,
        );
        kf.set_measurement_noise_cov(Mat::from_slice_2d(&[[0.25, 0.0], [0.0, 0.25]]).map_err(cv)?);
        Ok(Tracker {
            map,
            cam,
            width: cam.intrinsics.width_px as i32,
            height: cam.intrinsics.height_px as i32,
            kf,
            tracking: false,
            misses: 0,
            glider_grey: None,
            areas: Vec::new(),
            last_bbox: Rect::default(),
            last_pitch: None,
            last_touched_border: false,
            opts,
        })
    }

    fn ref_area(&self) -> Option<f64> {
        if self.areas.len() < 3 {
            return None;
        }
        let mut a = self.areas.clone();
        let mid = a.len() / 2;
        Some(*a.select_nth_unstable_by(mid, |x, y| x.total_cmp(y)).1)
    }

    fn start(&mut self, u: f64, v: f64) -> Result<()> {
        let state = Mat::from_slice(&[u, v, 0.0, 0.0]).map_err(cv)?.t().map_err(cv)?.to_mat().map_err(cv)?;
        self.kf.set_state_post(state);
        self.kf.set_error_cov_post(
            Mat::from_slice_2d(&[[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 4.0, 0.0], [0.0, 0.0, 0.0, 4.0]])
                .map_err(cv)?,
        );
        self.tracking = true;
        self.misses = 0;
        Ok(())
    }

    /// Dark components in `win` (pixels darker than gain x background by `thresh`).
    fn candidates(&self, grey: &[u8], bg: &[u8], gain: f32, win: Rect, thresh: f32) -> Result<(Vec<Candidate>, Mat)> {
        let w = self.width as usize;
        let glider = self.glider_grey.map(|g| g as f32);
        let mut mask = Mat::new_rows_cols_with_default(win.height, win.width, cvcore::CV_8UC1, Scalar::all(0.0)).map_err(cv)?;
        {
            let m = mask.data_bytes_mut().map_err(cv)?;
            for j in 0..win.height as usize {
                let row = (win.y as usize + j) * w + win.x as usize;
                let g = &grey[row..row + win.width as usize];
                let b = &bg[row..row + win.width as usize];
                let out = &mut m[j * win.width as usize..(j + 1) * win.width as usize];
                match glider {
                    // Coverage above one half: the faint reflection in the surface stays out.
                    Some(gl) => {
                        for i in 0..win.width as usize {
                            let bb = gain * b[i] as f32;
                            out[i] = if bb - g[i] as f32 > (0.5 * (bb - gl)).max(thresh) { 255 } else { 0 };
                        }
                    }
                    None => {
                        for i in 0..win.width as usize {
                            out[i] = if gain * b[i] as f32 - g[i] as f32 > thresh { 255 } else { 0 };
                        }
                    }
                }
            }
        }
        let (mut labels, mut stats, mut cents) = (Mat::default(), Mat::default(), Mat::default());
        let n = imgproc::connected_components_with_stats(&mask, &mut labels, &mut stats, &mut cents, 8, cvcore::CV_32S)
            .map_err(cv)?;
        let mut out = Vec::new();
        for k in 1..n {
            let area = *stats.at_2d::<i32>(k, imgproc::CC_STAT_AREA).map_err(cv)? as f64;
            if area < self.opts.min_area_px {
                continue;
            }
            let s = |c| stats.at_2d::<i32>(k, c).map(|v| *v).unwrap_or(0);
            let bbox = Rect::new(
                win.x + s(imgproc::CC_STAT_LEFT),
                win.y + s(imgproc::CC_STAT_TOP),
                s(imgproc::CC_STAT_WIDTH),
                s(imgproc::CC_STAT_HEIGHT),
            );
            let centroid = (win.x as f64 + mat_at(&cents, k, 0), win.y as f64 + mat_at(&cents, k, 1));
            out.push(Candidate { label: k, bbox, area, centroid });
        }
        Ok((out, labels))
    }

    /// Sub-pixel measurement of one component.
    fn measure(&self, grey: &[u8], bg: &[u8], gain: f32, win: Rect, labels: &Mat, parts: &[Candidate], thresh: f32) -> Result<Measurement> {
        let w = self.width as usize;
        let bbox = parts.iter().skip(1).fold(parts[0].bbox, |a, c| a | c.bbox);
        let wanted: Vec<i32> = parts.iter().map(|c| c.label).collect();
        // Work window: the component's box grown by 3 px, inside the search window.
        let x0 = (bbox.x - 3).max(win.x);
        let y0 = (bbox.y - 3).max(win.y);
        let x1 = (bbox.x + bbox.width + 3).min(win.x + win.width);
        let y1 = (bbox.y + bbox.height + 3).min(win.y + win.height);
        let (ww, wh) = ((x1 - x0) as usize, (y1 - y0) as usize);
        let mut mask = Mat::new_rows_cols_with_default(wh as i32, ww as i32, cvcore::CV_8UC1, Scalar::all(0.0)).map_err(cv)?;
        {
            let m = mask.data_bytes_mut().map_err(cv)?;
            let lab = labels.data_typed::<i32>().map_err(cv)?;
            let lw = win.width as usize;
            for j in 0..wh {
                let row = (y0 - win.y) as usize + j;
                for i in 0..ww {
                    let l = lab[row * lw + (x0 - win.x) as usize + i];
                    m[j * ww + i] = if wanted.contains(&l) { 255 } else { 0 };
                }
            }
        }
        let kernel = imgproc::get_structuring_element_def(imgproc::MORPH_ELLIPSE, Size::new(5, 5)).map_err(cv)?;
        let mut grown = Mat::default();
        imgproc::dilate_def(&mask, &mut grown, &kernel).map_err(cv)?;
        // The silhouette closed over small gaps and with its holes filled: bright pixels there are a
        // bubble in front of the glider and count as covered. Bright pixels next to the silhouette
        // but outside that region (a bubble over its edge) cannot be told from a bubble beside it,
        // so they only mark the frame as occluded.
        let mut closed = Mat::default();
        let k7 = imgproc::get_structuring_element_def(imgproc::MORPH_ELLIPSE, Size::new(7, 7)).map_err(cv)?;
        imgproc::morphology_ex_def(&mask, &mut closed, imgproc::MORPH_CLOSE, &k7).map_err(cv)?;
        let mut contours: Vector<Vector<Point>> = Vector::new();
        imgproc::find_contours_def(&closed, &mut contours, imgproc::RETR_EXTERNAL, imgproc::CHAIN_APPROX_SIMPLE).map_err(cv)?;
        let mut hull_mask = Mat::new_rows_cols_with_default(wh as i32, ww as i32, cvcore::CV_8UC1, Scalar::all(0.0)).map_err(cv)?;
        imgproc::draw_contours(&mut hull_mask, &contours, -1, Scalar::all(255.0), imgproc::FILLED, imgproc::LINE_8, &cvcore::no_array(), i32::MAX, Point::new(0, 0))
            .map_err(cv)?;
        let gm = grown.data_bytes().map_err(cv)?;
        let hm = hull_mask.data_bytes().map_err(cv)?;
        let mm = mask.data_bytes().map_err(cv)?;
        // Glider grey: median of the component's pixels darker than 75 % of its deepest contrast.
        let grey_level = match self.glider_grey {
            Some(g) => g,
            None => {
                let mut vals: Vec<(f32, u8)> = Vec::new();
                for j in 0..wh {
                    for i in 0..ww {
                        if mm[j * ww + i] != 0 {
                            let p = (y0 as usize + j) * w + x0 as usize + i;
                            vals.push((gain * bg[p] as f32 - grey[p] as f32, grey[p]));
                        }
                    }
                }
                let dmax = vals.iter().map(|v| v.0).fold(0.0, f32::max);
                let mut deep: Vec<u8> = vals.iter().filter(|v| v.0 >= 0.75 * dmax).map(|v| v.1).collect();
                let mid = deep.len() / 2;
                *deep.select_nth_unstable(mid).1 as f64
            }
        };
        let bright = -(0.3 * thresh as f64).max(10.0);
        // Clearly brighter than the tank (a bubble's rim), not the glitter of the surface.
        let bright_edge = -(0.2 * (bg_level_of(bg, gain) - grey_level)).max(25.0);
        let (mut s0, mut sx, mut sz, mut sxx, mut szz, mut sxz, mut cov_px, mut occ) = (0.0f64, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let mut notch = 0.0;
        let mut deep_sum = 0.0;
        let mut deep_n = 0.0;
        let mut touches = false;
        for j in 0..wh {
            for i in 0..ww {
                let k = j * ww + i;
                if gm[k] == 0 && hm[k] == 0 {
                    continue;
                }
                let (u, v) = (x0 + i as i32, y0 + j as i32);
                let p = v as usize * w + u as usize;
                let b = gain as f64 * bg[p] as f64;
                let d = b - grey[p] as f64;
                let mut cov = if gm[k] != 0 { (d / (b - grey_level).max(thresh as f64)).clamp(0.0, 1.0) } else { 0.0 };
                if hm[k] != 0 && d < bright {
                    cov = 1.0;
                    occ += 1.0;
                } else if gm[k] != 0 && hm[k] == 0 && d < bright_edge {
                    notch += 1.0;
                }
                if cov <= 0.0 {
                    continue;
                }
                if mm[k] != 0 && d >= 0.85 * (b - grey_level) {
                    deep_sum += grey[p] as f64;
                    deep_n += 1.0;
                }
                if mm[k] != 0 && (u == 0 || v == 0 || u == self.width - 1 || v == self.height - 1) {
                    touches = true;
                }
                let (x, z, area) = self.map.at_with_area(u as f64, v as f64);
                let a = area * cov;
                s0 += a;
                sx += a * x;
                sz += a * z;
                sxx += a * x * x;
                szz += a * z * z;
                sxz += a * x * z;
                cov_px += cov;
            }
        }
        if s0 <= 0.0 {
            return Err(Error::input("empty silhouette"));
        }
        let (x, z) = (sx / s0, sz / s0);
        let (mxx, mzz, mxz) = (sxx / s0 - x * x, szz / s0 - z * z, sxz / s0 - x * z);
        let phi = 0.5 * (2.0 * mxz).atan2(mxx - mzz);
        let uv = self.cam.project(&[(x, z)])?[0];
        Ok(Measurement {
            u: uv.x,
            v: uv.y,
            x,
            z,
            // The axis direction (cos phi, sin phi) in (X, Z) with Z down is a pitch of -phi.
            axis_deg: -phi.to_degrees(),
            area_px: cov_px,
            occluded_px: occ,
            notch_px: notch,
            bbox,
            glider_grey: if deep_n > 10.0 { deep_sum / deep_n } else { grey_level },
            touches_border: touches,
        })
    }

    fn threshold(&self, bg_level: f64) -> f32 {
        match self.glider_grey {
            Some(g) => (0.25 * (bg_level - g)).clamp(12.0, 120.0) as f32,
            None => 30.0,
        }
    }

    /// Body pitch from the silhouette axis and the direction of motion in the tank.
    fn pitch(&mut self, axis_deg: f64, vel: (f64, f64), moving: bool) -> f64 {
        let base = axis_deg + self.opts.pitch_offset_deg;
        let cands = [base, base + 180.0, base - 180.0];
        let wrap = |a: f64| (a + 180.0).rem_euclid(360.0) - 180.0;
        let pick = if moving {
            // The nose points along the motion: body forward is (cos th, -sin th) in (X, Z).
            cands
                .iter()
                .copied()
                .max_by(|a, b| {
                    let da = a.to_radians().cos() * vel.0 - a.to_radians().sin() * vel.1;
                    let db = b.to_radians().cos() * vel.0 - b.to_radians().sin() * vel.1;
                    da.total_cmp(&db)
                })
                .unwrap_or(base)
        } else if let Some(prev) = self.last_pitch {
            cands.iter().copied().min_by(|a, b| wrap(a - prev).abs().total_cmp(&wrap(b - prev).abs())).unwrap_or(base)
        } else {
            cands.iter().copied().find(|a| a.to_radians().cos() >= 0.0).unwrap_or(base)
        };
        let p = wrap(pick);
        self.last_pitch = Some(p);
        p
    }

    fn step(&mut self, grey: &[u8], bg: &[u8], gain: f32, bg_level: f64) -> Result<(Option<Measurement>, Quality, Option<f64>)> {
        let full = Rect::new(0, 0, self.width, self.height);
        let thresh = self.threshold(bg_level);
        let (win, predicted) = if self.tracking {
            let p = self.kf.predict_def().map_err(cv)?;
            let (pu, pv) = (mat_at(&p, 0, 0), mat_at(&p, 1, 0));
            let pc = self.kf.error_cov_pre();
            let sigma = (mat_at(&pc, 0, 0) + mat_at(&pc, 1, 1)).max(0.0).sqrt();
            let size = self.last_bbox.width.max(self.last_bbox.height) as f64;
            let mx = 0.5 * self.last_bbox.width as f64 + 0.4 * size + 3.0 * sigma + 6.0;
            let my = 0.5 * self.last_bbox.height as f64 + 0.4 * size + 3.0 * sigma + 6.0;
            let r = Rect::new((pu - mx).floor() as i32, (pv - my).floor() as i32, (2.0 * mx).ceil() as i32, (2.0 * my).ceil() as i32);
            (r & full, Some((pu, pv, sigma, size)))
        } else {
            (full, None)
        };
        let mut chosen: Option<(Vec<Candidate>, Mat)> = None;
        if win.width > 2 && win.height > 2 {
            let (cands, labels) = self.candidates(grey, bg, gain, win, thresh)?;
            let ref_area = self.ref_area();
            let parts: Vec<Candidate> = match predicted {
                Some((pu, pv, sigma, size)) => {
                    // Every dark part near the prediction: a bubble in front can cut the silhouette in two.
                    let gate = 0.5 * size + 3.0 * sigma + 5.0;
                    let mut near: Vec<Candidate> =
                        cands.into_iter().filter(|c| (c.centroid.0 - pu).hypot(c.centroid.1 - pv) < gate).collect();
                    let total: f64 = near.iter().map(|c| c.area).sum();
                    let at_border = |c: &Candidate| {
                        c.bbox.x <= 0 || c.bbox.y <= 0 || c.bbox.x + c.bbox.width >= self.width || c.bbox.y + c.bbox.height >= self.height
                    };
                    // A glider entering or leaving the view may be any size; otherwise it must be
                    // of about the size it had.
                    let plausible = ref_area.is_none_or(|a| total > 0.25 * a && total < 4.0 * a) || near.iter().any(at_border);
                    if !plausible {
                        near.clear();
                    }
                    near.sort_by(|a, b| b.area.total_cmp(&a.area));
                    near
                }
                None => cands.into_iter().max_by(|a, b| a.area.total_cmp(&b.area)).into_iter().collect(),
            };
            if !parts.is_empty() {
                chosen = Some((parts, labels));
            }
        }
        let Some((parts, labels)) = chosen else {
            let quality = match predicted {
                Some((pu, pv, _, _))
                    if !self.last_touched_border && pu >= 0.0 && pv >= 0.0 && pu < self.width as f64 && pv < self.height as f64 =>
                {
                    Quality::Lost
                }
                _ => Quality::OutOfView,
            };
            if self.tracking {
                self.misses += 1;
                if self.misses > 15 || quality == Quality::OutOfView {
                    self.tracking = false;
                }
            }
            return Ok((None, quality, None));
        };
        let mut m = self.measure(grey, bg, gain, win, &labels, &parts, thresh)?;
        if self.glider_grey.is_none() {
            // First sight: measure again with the threshold that the glider's own contrast sets, which
            // keeps the faint reflection in the surface out of the silhouette.
            self.glider_grey = Some(m.glider_grey);
            let t2 = self.threshold(bg_level);
            let (cands, labels) = self.candidates(grey, bg, gain, win, t2)?;
            if let Some(c) = cands.into_iter().max_by(|a, b| a.area.total_cmp(&b.area)) {
                m = self.measure(grey, bg, gain, win, &labels, &[c], t2)?;
            }
        }
        self.last_touched_border = m.touches_border;
        if !self.tracking {
            self.start(m.u, m.v)?;
        } else {
            let z = Mat::from_slice(&[m.u, m.v]).map_err(cv)?.t().map_err(cv)?.to_mat().map_err(cv)?;
            self.kf.correct(&z).map_err(cv)?;
            self.misses = 0;
        }
        self.last_bbox = m.bbox;
        let st = self.kf.state_post();
        let (du, dv) = (mat_at(&st, 2, 0), mat_at(&st, 3, 0));
        let (xa, za) = self.map.at(m.u, m.v);
        let (xb, zb) = self.map.at(m.u + du, m.v + dv);
        // The nose is told by the motion once the glider moves clearly (half a pixel per frame); before
        // that (hanging still before release) the pitch keeps its last orientation.
        let pitch = self.pitch(m.axis_deg, (xb - xa, zb - za), du.hypot(dv) > 0.5);
        let quality = if m.touches_border {
            Quality::Partial
        } else if m.occluded_px > 0.1 * m.area_px || m.notch_px > 0.02 * m.area_px || self.ref_area().is_some_and(|a| m.area_px < 0.85 * a || m.area_px > 1.15 * a) {
            Quality::Occluded
        } else {
            Quality::Ok
        };
        if quality == Quality::Ok {
            self.areas.push(m.area_px);
            if self.areas.len() > 31 {
                self.areas.remove(0);
            }
            self.glider_grey = Some(match self.glider_grey {
                Some(g) => 0.9 * g + 0.1 * m.glider_grey,
                None => m.glider_grey,
            });
        }
        Ok((Some(m), quality, Some(pitch)))
    }
}

/// Tracks the glider through a video. Returns the per-frame rows and a summary; fails when the video
/// cannot be read at all or holds no glider.
pub fn track_video(path: &Path, cam: &PlaneCamera, opts: &TrackOptions) -> Result<(Vec<TrackRow>, TrackSummary)> {
    let started = Instant::now();
    let mut cap = open_video(path)?;
    let fps = match opts.fps {
        Some(f) if f.is_finite() && f > 0.0 => f,
        Some(f) => return Err(Error::input(format!("--fps {f}: the frame rate must be positive"))),
        None => {
            let f = cap.get(videoio::CAP_PROP_FPS).map_err(cv)?;
            if !f.is_finite() || f <= 0.0 || f > 1000.0 {
                return Err(Error::file(path, format!("the container's frame rate ({f}) is not usable; give the real one with --fps")));
            }
            f
        }
    };
    let count = cap.get(videoio::CAP_PROP_FRAME_COUNT).map_err(cv)?;
    let count = (count.is_finite() && count >= 1.0).then_some(count as usize);
    let (bg, nbg) = median_background(&mut cap, count, path)?;

    let (w, h) = (cam.intrinsics.width_px as i32, cam.intrinsics.height_px as i32);
    if bg.cols() != w || bg.rows() != h {
        return Err(Error::file(
            path,
            format!("frames are {}x{} but the calibration is for {}x{}", bg.cols(), bg.rows(), w, h),
        ));
    }
    let map = PlaneMap::new(cam)?;
    let bgd = bg.data_bytes().map_err(cv)?.to_vec();
    let bg_level = {
        let mut v: Vec<u8> = bgd.iter().step_by(97).copied().collect();
        let mid = v.len() / 2;
        *v.select_nth_unstable(mid).1 as f64
    };
    let mut tracker = Tracker::new(&map, cam, opts)?;
    let bar = if opts.progress { ProgressBar::new(count.unwrap_or(0) as u64) } else { ProgressBar::hidden() };
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} frames, {per_sec}, eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_prefix(path.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default());
    let snap_every = ((opts.snapshot_interval_s * fps).round() as usize).max(1);
    let mut snap: Option<Mat> = opts.snapshots.as_ref().map(|_| bg.try_clone()).transpose().map_err(cv)?;
    let mut rows = Vec::with_capacity(count.unwrap_or(1024));
    let mut gains = Vec::new();
    let mut truncated = None;
    let mut n = 0usize;
    // Decoding runs on its own thread, a few frames ahead of the tracking, so that on a machine with
    // two cores the tracking hides behind the decoding. Frames go round between the two threads
    // through a fixed set of buffers, so memory stays constant.
    let (full_tx, full_rx) = std::sync::mpsc::sync_channel::<std::result::Result<Mat, String>>(3);
    let (free_tx, free_rx) = std::sync::mpsc::channel::<Mat>();
    for _ in 0..5 {
        let _ = free_tx.send(Mat::default());
    }
    std::thread::scope(|scope| -> Result<()> {
        scope.spawn(move || {
            while let Ok(mut m) = free_rx.recv() {
                match cap.read(&mut m) {
                    Ok(true) if !m.empty() => {
                        if full_tx.send(Ok(m)).is_err() {
                            break;
                        }
                    }
                    Ok(_) => break,
                    Err(e) => {
                        let _ = full_tx.send(Err(e.to_string()));
                        break;
                    }
                }
            }
        });
        let (full_rx, free_tx) = (full_rx, free_tx);
        for item in full_rx.iter() {
            let frame = match item {
                Ok(f) => f,
                Err(e) => {
                    truncated = Some(format!("frame {n} could not be decoded ({e}); tracked frames 0 to {}", n.saturating_sub(1)));
                    break;
                }
            };
            let grey = to_grey(&frame)?;
            let _ = free_tx.send(frame);
            if grey.cols() != w || grey.rows() != h {
                truncated = Some(format!("frame {n} has a different size ({}x{}); stopped there", grey.cols(), grey.rows()));
                break;
            }
            let g = grey.data_bytes().map_err(cv)?;
            let gain = frame_gain(g, &bgd, w as usize, &mut gains);
            let (m, quality, pitch) = tracker.step(g, &bgd, gain, bg_level)?;
            if let (Some(s), Some(_)) = (snap.as_mut(), m.as_ref()) {
                if n % snap_every == 0 && quality == Quality::Ok {
                    let mut out = Mat::default();
                    cvcore::min(&*s, &grey, &mut out).map_err(cv)?;
                    *s = out;
                }
            }
            rows.push(TrackRow {
                frame: n,
                t_s: n as f64 / fps,
                u_px: m.as_ref().map(|m| m.u),
                v_px: m.as_ref().map(|m| m.v),
                x_m: m.as_ref().map(|m| m.x),
                z_m: m.as_ref().map(|m| m.z),
                pitch_deg: pitch,
                area_px: m.as_ref().map(|m| m.area_px),
                quality,
            });
            n += 1;
            bar.inc(1);
        }
        // Dropping both ends stops the decoder wherever it waits.
        drop(full_rx);
        drop(free_tx);
        Ok(())
    })?;
    bar.finish_and_clear();
    if n == 0 {
        return Err(Error::file(path, "no frame of this video can be decoded"));
    }
    if truncated.is_none() {
        if let Some(c) = count {
            // Containers often miscount by a frame; more than that means the file ends early.
            if n + 1 < c {
                truncated = Some(format!(
                    "the container announces {c} frames but decoding stopped after frame {}; the file is truncated or damaged there",
                    n - 1
                ));
            }
        }
    }
    let tally = |q: Quality| rows.iter().filter(|r| r.quality == q).count();
    let measured = rows.iter().filter(|r| r.quality.measured()).count();
    if measured == 0 {
        return Err(Error::file(
            path,
            format!("no glider found in any of its {n} frames (nothing darker than the background by the detection threshold and at least {} px)", opts.min_area_px),
        ));
    }
    if let (Some(s), Some(p)) = (snap, opts.snapshots.as_ref()) {
        let mut buf = Vector::<u8>::new();
        imgcodecs::imencode_def(".png", &s, &mut buf).map_err(cv)?;
        table::write_atomic(p, buf.as_slice())?;
    }
    let secs = started.elapsed().as_secs_f64();
    let summary = TrackSummary {
        video: path.to_path_buf(),
        width_px: w as u32,
        height_px: h as u32,
        fps,
        frames_in_container: count,
        frames_read: n,
        ok: tally(Quality::Ok),
        partial: tally(Quality::Partial),
        occluded: tally(Quality::Occluded),
        lost: tally(Quality::Lost),
        out_of_view: tally(Quality::OutOfView),
        truncated,
        background: format!("per-pixel median of {nbg} sampled frames"),
        seconds: secs,
        frames_per_second: n as f64 / secs,
        peak_rss_mb: peak_rss_mb(),
    };
    Ok((rows, summary))
}

/// Writes a track as CSV (or Parquet, by extension), and the other format beside it.
pub fn write_track(rows: &[TrackRow], path: &Path) -> Result<()> {
    let make = || {
        Table::new()
            .i64("frame", rows.iter().map(|r| Some(r.frame as i64)).collect())
            .f64("t_s", rows.iter().map(|r| Some(r.t_s)).collect())
            .f64("u_px", rows.iter().map(|r| r.u_px).collect())
            .f64("v_px", rows.iter().map(|r| r.v_px).collect())
            .f64("x_m", rows.iter().map(|r| r.x_m).collect())
            .f64("z_m", rows.iter().map(|r| r.z_m).collect())
            .f64("pitch_deg", rows.iter().map(|r| r.pitch_deg).collect())
            .f64("area_px", rows.iter().map(|r| r.area_px).collect())
            .str("quality", rows.iter().map(|r| Some(r.quality.as_str().to_string())).collect())
    };
    make().write(path)?;
    let other = match table::Format::of(path)? {
        table::Format::Csv => path.with_extension("parquet"),
        table::Format::Parquet => path.with_extension("csv"),
    };
    make().write(&other)
}

/// Reads a track written by [`write_track`] (CSV or Parquet).
pub fn read_track(path: &Path) -> Result<Vec<TrackRow>> {
    let df = table::read_frame(path)?;
    let frame = table::column_i64(&df, "frame").map_err(|e| Error::file(path, e.to_string()))?;
    let col = |n: &str| table::column_f64(&df, n).map_err(|e| Error::file(path, e.to_string()));
    let (t, u, v, x, z, p, a) = (col("t_s")?, col("u_px")?, col("v_px")?, col("x_m")?, col("z_m")?, col("pitch_deg")?, col("area_px")?);
    let q = table::column_str(&df, "quality").map_err(|e| Error::file(path, e.to_string()))?;
    let mut rows = Vec::with_capacity(frame.len());
    for i in 0..frame.len() {
        let line = i + 2;
        let quality = q[i]
            .as_deref()
            .and_then(Quality::parse)
            .ok_or_else(|| Error::file(path, format!("line {line}: quality must be ok, partial, occluded, lost or out_of_view")))?;
        let (Some(f), Some(ts)) = (frame[i], t[i]) else {
            return Err(Error::file(path, format!("line {line}: frame and t_s must be given")));
        };
        rows.push(TrackRow {
            frame: f as usize,
            t_s: ts,
            u_px: u[i],
            v_px: v[i],
            x_m: x[i],
            z_m: z[i],
            pitch_deg: p[i],
            area_px: a[i],
            quality,
        });
    }
    Ok(rows)
}
