//! One frame's detection, gating and measurement: the [`Tracker`] keeps an OpenCV Kalman filter
//! (constant velocity, pixels), finds the dark candidates near its prediction ([`Candidate`]),
//! and measures the silhouette's centroid and axis in tank coordinates ([`Measurement`]).

use opencv::core::{self as cvcore, Mat, Point, Rect, Scalar, Size, Vector, CV_64F};
use opencv::prelude::*;
use opencv::{imgproc, video};

use super::background::bg_level_of;
use super::{PlaneMap, TrackOptions};
use crate::artifact::Quality;
use crate::camera::PlaneCamera;
use crate::error::{Error, Result};

/// What one frame's search looks at: the frame's grey levels and the background's (row-major, the
/// tracker's width), the exposure gain between them, and the search window.
#[derive(Clone, Copy)]
struct Frame<'a> {
    grey: &'a [u8],
    bg: &'a [u8],
    gain: f32,
    win: Rect,
}

/// A dark connected component in a search window.
struct Candidate {
    label: i32,
    bbox: Rect,
    area: f64,
    centroid: (f64, f64),
    /// Most of its pixels are where the background's samples differ for long
    /// ([`super::background::Background::stays`]): a static difference, not a moving glider
    /// (worked out only where a track starts).
    stays_put: bool,
}

/// A silhouette's area outside these fractions of the glider's (the running median of recent ok
/// frames) is not the glider's whole and alone: the frame is occluded.
const OFF_AREA: (f64, f64) = (0.85, 1.15);

/// Where the glider crosses a feature of the background nearly as dark as itself (a dark line of
/// the wall), too little contrast is left for the noise guard and it is cut. When a frame's
/// silhouette comes out smaller than the glider's, the frame is segmented again with a pixel
/// taken as the glider's where it covers more than this fraction of the contrast left there, by
/// at least CONTRAST_FLOOR grey levels (above the noise); that silhouette is kept when its area is
/// nearer the glider's. (Not in every frame: in Tracktor's mouse video the mouse's dark
/// reflection in the arena's dark glossy wall would then join it.)
const DARK_FEATURE_COVERAGE: f32 = 0.75;
const CONTRAST_FLOOR: f32 = 6.0;

/// At a track's start, a candidate cut by the image border is taken over the largest one wholly in
/// view when it is this many times larger.
const SPECK_RATIO: f64 = 4.0;

/// Frames in a row whose area alone is off the reference, all alike, after which their area
/// becomes the reference (half a second at 30 frames/s).
const STALE_AREA_FRAMES: usize = 15;

/// What one frame's measurement found.
pub(super) struct Measurement {
    pub(super) u: f64,
    pub(super) v: f64,
    pub(super) x: f64,
    pub(super) z: f64,
    pub(super) axis_deg: f64,
    pub(super) area_px: f64,
    /// The silhouette's area on the glide plane (m^2): how large the camera sees it.
    pub(super) area_m2: f64,
    /// The silhouette's length on the glide plane along its principal axis (m).
    pub(super) length_m: Option<f64>,
    pub(super) occluded_px: f64,
    /// Bright pixels at the silhouette's edge (a bubble over its outline).
    pub(super) notch_px: f64,
    pub(super) bbox: Rect,
    pub(super) glider_grey: f64,
    pub(super) touches_border: bool,
    /// The silhouette's outline in pixels, kept only for the annotated video.
    pub(super) outline: Option<Vector<Point>>,
}

pub(super) struct Tracker<'a> {
    map: &'a PlaneMap,
    cam: &'a PlaneCamera,
    width: i32,
    height: i32,
    kf: video::KalmanFilter,
    tracking: bool,
    misses: usize,
    /// The glider's grey level (running), at the background's exposure (the frame's gain taken out).
    glider_grey: Option<f64>,
    /// Reference silhouette area (running median of recent ok frames).
    areas: Vec<f64>,
    /// Areas of the latest run of frames flagged for their area alone (see [`STALE_AREA_FRAMES`]).
    off_areas: Vec<f64>,
    last_bbox: Rect,
    last_pitch: Option<f64>,
    last_touched_border: bool,
    opts: &'a TrackOptions,
    /// The background model's [`super::background::Background::stays`].
    stays: &'a [bool],
}

fn mat_at(m: &Mat, r: i32, c: i32) -> f64 {
    *m.at_2d::<f64>(r, c).unwrap_or(&0.0)
}

impl<'a> Tracker<'a> {
    pub(super) fn new(
        map: &'a PlaneMap,
        cam: &'a PlaneCamera,
        opts: &'a TrackOptions,
        stays: &'a [bool],
    ) -> Result<Self> {
        let mut kf = video::KalmanFilter::new(4, 2, 0, CV_64F)?;
        let f = Mat::from_slice_2d(&[
            [1.0, 0.0, 1.0, 0.0],
            [0.0, 1.0, 0.0, 1.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ])?;
        kf.set_transition_matrix(f);
        kf.set_measurement_matrix(Mat::from_slice_2d(&[[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])?);
        // White acceleration of 0.3 px/frame^2 and 0.5 px of measurement noise.
        let q = 0.3f64.powi(2);
        kf.set_process_noise_cov(Mat::from_slice_2d(&[
            [q / 4.0, 0.0, q / 2.0, 0.0],
            [0.0, q / 4.0, 0.0, q / 2.0],
            [q / 2.0, 0.0, q, 0.0],
            [0.0, q / 2.0, 0.0, q],
        ])?);
        kf.set_measurement_noise_cov(Mat::from_slice_2d(&[[0.25, 0.0], [0.0, 0.25]])?);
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
            off_areas: Vec::new(),
            last_bbox: Rect::default(),
            last_pitch: None,
            last_touched_border: false,
            opts,
            stays,
        })
    }

    fn ref_area(&self) -> Option<f64> {
        if self.areas.len() < 3 {
            return None;
        }
        let mut a = self.areas.clone();
        crate::stats::upper_median(&mut a, |x, y| x.total_cmp(y))
    }

    fn start(&mut self, u: f64, v: f64) -> Result<()> {
        let state = Mat::from_slice(&[u, v, 0.0, 0.0])?.t()?.to_mat()?;
        self.kf.set_state_post(state);
        self.kf.set_error_cov_post(Mat::from_slice_2d(&[
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 4.0, 0.0],
            [0.0, 0.0, 0.0, 4.0],
        ])?);
        self.tracking = true;
        self.misses = 0;
        Ok(())
    }

    /// Dark components in the frame's window: pixels darker than gain x background by `thresh`,
    /// and once the glider's grey is known, covered by it more than half. `relaxed`: also where
    /// the background is nearly as dark as the glider (see [`DARK_FEATURE_COVERAGE`]).
    fn candidates(&self, frame: Frame, thresh: f32, relaxed: bool) -> Result<(Vec<Candidate>, Mat)> {
        let Frame { grey, bg, gain, win } = frame;
        let w = self.width as usize;
        let glider = self.glider_grey.map(|g| g as f32 * gain);
        let mut mask = Mat::new_rows_cols_with_default(win.height, win.width, cvcore::CV_8UC1, Scalar::all(0.0))?;
        {
            let m = mask.data_bytes_mut()?;
            for j in 0..win.height as usize {
                let row = (win.y as usize + j) * w + win.x as usize;
                let g = &grey[row..row + win.width as usize];
                let b = &bg[row..row + win.width as usize];
                let out = &mut m[j * win.width as usize..(j + 1) * win.width as usize];
                match glider {
                    // Coverage above one half: the faint reflection in the surface stays out.
                    Some(gl) if !relaxed => {
                        for i in 0..win.width as usize {
                            let bb = gain * b[i] as f32;
                            out[i] = if bb - g[i] as f32 > (0.5 * (bb - gl)).max(thresh) {
                                255
                            } else {
                                0
                            };
                        }
                    }
                    // In front of a feature nearly as dark as the glider, where half its contrast
                    // is below the noise guard: coverage above DARK_FEATURE_COVERAGE of the
                    // contrast left there (the background is known per pixel), by CONTRAST_FLOOR
                    // grey levels at least.
                    Some(gl) => {
                        for i in 0..win.width as usize {
                            let bb = gain * b[i] as f32;
                            let left = bb - gl;
                            let need = (0.5 * left).max(thresh.min((DARK_FEATURE_COVERAGE * left).max(CONTRAST_FLOOR)));
                            out[i] = if bb - g[i] as f32 > need { 255 } else { 0 };
                        }
                    }
                    None => {
                        for i in 0..win.width as usize {
                            out[i] = if gain * b[i] as f32 - g[i] as f32 > thresh {
                                255
                            } else {
                                0
                            };
                        }
                    }
                }
            }
        }
        let (mut labels, mut stats, mut cents) = (Mat::default(), Mat::default(), Mat::default());
        let n =
            imgproc::connected_components_with_stats(&mask, &mut labels, &mut stats, &mut cents, 8, cvcore::CV_32S)?;
        let mut out = Vec::new();
        for k in 1..n {
            let area = *stats.at_2d::<i32>(k, imgproc::CC_STAT_AREA)? as f64;
            if area < self.opts.min_area_px {
                continue;
            }
            let s = |c| stats.at_2d::<i32>(k, c).copied().unwrap_or(0);
            let bbox = Rect::new(
                win.x + s(imgproc::CC_STAT_LEFT),
                win.y + s(imgproc::CC_STAT_TOP),
                s(imgproc::CC_STAT_WIDTH),
                s(imgproc::CC_STAT_HEIGHT),
            );
            let centroid = (win.x as f64 + mat_at(&cents, k, 0), win.y as f64 + mat_at(&cents, k, 1));
            out.push(Candidate {
                label: k,
                bbox,
                area,
                centroid,
                stays_put: false,
            });
        }
        // Where a track starts: which candidates are mostly where the background's samples differ
        // for long.
        if !self.tracking && !out.is_empty() {
            let mut tally = vec![(0usize, 0usize); n as usize];
            let lab = labels.data_typed::<i32>()?;
            let lw = win.width as usize;
            for (j, row) in lab.chunks(lw).enumerate() {
                let base = (win.y as usize + j) * w + win.x as usize;
                for (i, &l) in row.iter().enumerate() {
                    if l > 0 {
                        let t = &mut tally[l as usize];
                        t.0 += 1;
                        t.1 += self.stays[base + i] as usize;
                    }
                }
            }
            for c in &mut out {
                let (all, differ) = tally[c.label as usize];
                c.stays_put = 2 * differ > all;
            }
        }
        Ok((out, labels))
    }

    /// Sub-pixel measurement of one component.
    fn measure(&self, frame: Frame, labels: &Mat, parts: &[Candidate], thresh: f32) -> Result<Measurement> {
        let Frame { grey, bg, gain, win } = frame;
        let w = self.width as usize;
        let bbox = parts.iter().skip(1).fold(parts[0].bbox, |a, c| a | c.bbox);
        let wanted: Vec<i32> = parts.iter().map(|c| c.label).collect();
        // Work window: the component's box grown by 3 px, inside the search window.
        let x0 = (bbox.x - 3).max(win.x);
        let y0 = (bbox.y - 3).max(win.y);
        let x1 = (bbox.x + bbox.width + 3).min(win.x + win.width);
        let y1 = (bbox.y + bbox.height + 3).min(win.y + win.height);
        let (ww, wh) = ((x1 - x0) as usize, (y1 - y0) as usize);
        let mut mask = Mat::new_rows_cols_with_default(wh as i32, ww as i32, cvcore::CV_8UC1, Scalar::all(0.0))?;
        {
            let m = mask.data_bytes_mut()?;
            let lab = labels.data_typed::<i32>()?;
            let lw = win.width as usize;
            for j in 0..wh {
                let row = (y0 - win.y) as usize + j;
                for i in 0..ww {
                    let l = lab[row * lw + (x0 - win.x) as usize + i];
                    m[j * ww + i] = if wanted.contains(&l) { 255 } else { 0 };
                }
            }
        }
        let kernel = imgproc::get_structuring_element_def(imgproc::MORPH_ELLIPSE, Size::new(5, 5))?;
        let mut grown = Mat::default();
        imgproc::dilate_def(&mask, &mut grown, &kernel)?;
        // The silhouette closed over small gaps and with its holes filled: bright pixels there are a
        // bubble in front of the glider and count as covered. Bright pixels next to the silhouette
        // but outside that region (a bubble over its edge) cannot be told from a bubble beside it,
        // so they only mark the frame as occluded.
        let mut closed = Mat::default();
        let k7 = imgproc::get_structuring_element_def(imgproc::MORPH_ELLIPSE, Size::new(7, 7))?;
        imgproc::morphology_ex_def(&mask, &mut closed, imgproc::MORPH_CLOSE, &k7)?;
        let mut contours: Vector<Vector<Point>> = Vector::new();
        imgproc::find_contours_def(
            &closed,
            &mut contours,
            imgproc::RETR_EXTERNAL,
            imgproc::CHAIN_APPROX_SIMPLE,
        )?;
        let outline = match self.opts.annotate {
            Some(_) => contours.iter().max_by(|a, b| a.len().cmp(&b.len())).map(|c| {
                c.iter()
                    .map(|p| Point::new(p.x + x0, p.y + y0))
                    .collect::<Vector<Point>>()
            }),
            None => None,
        };
        let mut hull_mask = Mat::new_rows_cols_with_default(wh as i32, ww as i32, cvcore::CV_8UC1, Scalar::all(0.0))?;
        imgproc::draw_contours(
            &mut hull_mask,
            &contours,
            -1,
            Scalar::all(255.0),
            imgproc::FILLED,
            imgproc::LINE_8,
            &cvcore::no_array(),
            i32::MAX,
            Point::new(0, 0),
        )?;
        let gm = grown.data_bytes()?;
        let hm = hull_mask.data_bytes()?;
        let mm = mask.data_bytes()?;
        // Glider grey: median of the component's pixels darker than 75 % of its deepest contrast.
        let grey_level = match self.glider_grey {
            Some(g) => g * gain as f64,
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
                crate::stats::upper_median(&mut deep, Ord::cmp).unwrap_or_default() as f64
            }
        };
        let bright = -(0.3 * thresh as f64).max(10.0);
        // Clearly brighter than the tank (a bubble's rim), not the glitter of the surface.
        let bright_edge = -(0.2 * (bg_level_of(bg, gain) - grey_level)).max(25.0);
        let (mut s0, mut sx, mut sz, mut sxx, mut szz, mut sxz, mut cov_px, mut occ) =
            (0.0f64, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let mut notch = 0.0;
        let mut deep_sum = 0.0;
        let mut deep_n = 0.0;
        let mut touches = false;
        // The points of the plane that the pixels covered more than half see, for the length.
        let mut half_covered: Vec<(f64, f64)> = Vec::new();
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
                let mut cov = if gm[k] != 0 {
                    (d / (b - grey_level).max(2.0 * CONTRAST_FLOOR as f64)).clamp(0.0, 1.0)
                } else {
                    0.0
                };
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
                if cov >= 0.5 {
                    half_covered.push((x, z));
                }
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
        // The silhouette's length on the plane: the extent of the pixels covered more than half
        // along its principal axis, plus half a pixel (at a rounded nose and a tapering tail the
        // last such pixels' centres lie about a quarter of a pixel inside the ends; measured on
        // synth's glider, the length then reads 0.36 to 0.50 % long).
        let (sin, cos) = phi.sin_cos();
        let (lo, hi) = half_covered
            .iter()
            .map(|p| (p.0 - x) * cos + (p.1 - z) * sin)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| (lo.min(s), hi.max(s)));
        let length_m = (hi > lo).then(|| hi - lo + 0.5 * (s0 / cov_px).sqrt());
        let uv = self.cam.project(&[(x, z)])?[0];
        Ok(Measurement {
            u: uv.x,
            v: uv.y,
            x,
            z,
            // The axis direction (cos phi, sin phi) in (X, Z) with Z down is a pitch of -phi.
            axis_deg: -phi.to_degrees(),
            area_px: cov_px,
            area_m2: s0,
            length_m,
            occluded_px: occ,
            notch_px: notch,
            bbox,
            glider_grey: if deep_n > 10.0 { deep_sum / deep_n } else { grey_level },
            touches_border: touches,
            outline,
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
            cands
                .iter()
                .copied()
                .min_by(|a, b| wrap(a - prev).abs().total_cmp(&wrap(b - prev).abs()))
                .unwrap_or(base)
        } else {
            cands
                .iter()
                .copied()
                .find(|a| a.to_radians().cos() >= 0.0)
                .unwrap_or(base)
        };
        let p = wrap(pick);
        self.last_pitch = Some(p);
        p
    }

    /// The parts of `cands` that make the glider: every dark part near the prediction when
    /// tracking, else the candidate a new track starts on.
    /// `ref_area` is [`Self::ref_area`].
    fn choose(
        &self,
        cands: Vec<Candidate>,
        predicted: Option<(f64, f64, f64, f64)>,
        ref_area: Option<f64>,
    ) -> Vec<Candidate> {
        match predicted {
            Some((pu, pv, sigma, size)) => {
                // Every dark part near the prediction: a bubble in front can cut the silhouette in two.
                let gate = 0.5 * size + 3.0 * sigma + 5.0;
                let mut near: Vec<Candidate> = cands
                    .into_iter()
                    .filter(|c| (c.centroid.0 - pu).hypot(c.centroid.1 - pv) < gate)
                    .collect();
                let at_border = |c: &Candidate| {
                    c.bbox.x <= 0
                        || c.bbox.y <= 0
                        || c.bbox.x + c.bbox.width >= self.width
                        || c.bbox.y + c.bbox.height >= self.height
                };
                // What reaches the image border from nearby is not the glider when the parts
                // wholly in view make a glider of the size it had: it is a pole or a cable held
                // from outside the view.
                let inner: f64 = near.iter().filter(|c| !at_border(c)).map(|c| c.area).sum();
                if ref_area.is_some_and(|a| inner > 0.6 * a && inner < 1.6 * a) {
                    near.retain(|c| !at_border(c));
                }
                let total: f64 = near.iter().map(|c| c.area).sum();
                // A glider entering or leaving the view may be any size; otherwise it must be
                // of about the size it had.
                let plausible =
                    ref_area.is_none_or(|a| total > 0.25 * a && total < 4.0 * a) || near.iter().any(at_border);
                if !plausible {
                    near.clear();
                }
                near.sort_by(|a, b| b.area.total_cmp(&a.area));
                near
            }
            // A new track starts on the largest candidate wholly inside the view that is not a
            // static difference (where the background's samples differ too: an object in view for
            // part of the video). Else on the largest wholly inside:
            // one cut by the image border is more often a fixed feature at the edge of the scene
            // than the object, unless the whole ones are specks beside it (the glitter of the
            // surface beside a glider held on a pole from above the view).
            None => {
                let inside = |c: &Candidate| {
                    c.bbox.x > 0
                        && c.bbox.y > 0
                        && c.bbox.x + c.bbox.width < self.width
                        && c.bbox.y + c.bbox.height < self.height
                };
                let best = |v: Vec<Candidate>| v.into_iter().max_by(|a, b| a.area.total_cmp(&b.area));
                let (whole, cut): (Vec<Candidate>, Vec<Candidate>) = cands.into_iter().partition(inside);
                let (moving, still): (Vec<Candidate>, Vec<Candidate>) = whole.into_iter().partition(|c| !c.stays_put);
                if let Some(m) = best(moving) {
                    return vec![m];
                }
                match (best(still), best(cut)) {
                    (Some(w), Some(c)) if c.area > SPECK_RATIO * w.area => vec![c],
                    (w, c) => w.or(c).into_iter().collect(),
                }
            }
        }
    }

    pub(super) fn step(
        &mut self,
        grey: &[u8],
        bg: &[u8],
        gain: f32,
        bg_level: f64,
    ) -> Result<(Option<Measurement>, Quality, Option<f64>)> {
        let full = Rect::new(0, 0, self.width, self.height);
        let thresh = self.threshold(bg_level);
        // (Learnt from earlier frames: it changes only at the end of this one.)
        let ref_area = self.ref_area();
        let (win, predicted) = if self.tracking {
            let p = self.kf.predict_def()?;
            let (pu, pv) = (mat_at(&p, 0, 0), mat_at(&p, 1, 0));
            let pc = self.kf.error_cov_pre();
            let sigma = (mat_at(&pc, 0, 0) + mat_at(&pc, 1, 1)).max(0.0).sqrt();
            let size = self.last_bbox.width.max(self.last_bbox.height) as f64;
            let mx = 0.5 * self.last_bbox.width as f64 + 0.4 * size + 3.0 * sigma + 6.0;
            let my = 0.5 * self.last_bbox.height as f64 + 0.4 * size + 3.0 * sigma + 6.0;
            let r = Rect::new(
                (pu - mx).floor() as i32,
                (pv - my).floor() as i32,
                (2.0 * mx).ceil() as i32,
                (2.0 * my).ceil() as i32,
            );
            (r & full, Some((pu, pv, sigma, size)))
        } else {
            (full, None)
        };
        let frame = Frame { grey, bg, gain, win };
        let mut chosen: Option<(Vec<Candidate>, Mat)> = None;
        if win.width > 2 && win.height > 2 {
            let (cands, labels) = self.candidates(frame, thresh, false)?;
            let parts = self.choose(cands, predicted, ref_area);
            if !parts.is_empty() {
                chosen = Some((parts, labels));
            }
        }
        let Some((parts, labels)) = chosen else {
            let quality = match predicted {
                Some((pu, pv, _, _))
                    if !self.last_touched_border
                        && pu >= 0.0
                        && pv >= 0.0
                        && pu < self.width as f64
                        && pv < self.height as f64 =>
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
        let mut m = self.measure(frame, &labels, &parts, thresh)?;
        if self.glider_grey.is_none() {
            // First sight: measure again with the threshold that the glider's own contrast sets, which
            // keeps the faint reflection in the surface out of the silhouette.
            self.glider_grey = Some(m.glider_grey / gain as f64);
            let t2 = self.threshold(bg_level);
            let (cands, labels) = self.candidates(frame, t2, false)?;
            // The same object again: the candidate nearest the first measurement.
            let gap = |c: &Candidate| (c.centroid.0 - m.u).hypot(c.centroid.1 - m.v);
            if let Some(c) = cands.into_iter().min_by(|a, b| gap(a).total_cmp(&gap(b))) {
                m = self.measure(frame, &labels, &[c], t2)?;
            }
        }
        // Smaller than the glider (cut by a dark feature of the background?): segmented again with
        // the contrast left there, kept if nearer the glider's size.
        if let (Some(a), Some(_)) = (ref_area, self.glider_grey) {
            if m.area_px < a && !m.touches_border {
                let (cands, labels) = self.candidates(frame, thresh, true)?;
                let parts = self.choose(cands, predicted, ref_area);
                if !parts.is_empty() {
                    let r = self.measure(frame, &labels, &parts, thresh)?;
                    if (r.area_px - a).abs() < (m.area_px - a).abs() {
                        m = r;
                    }
                }
            }
        }
        self.last_touched_border = m.touches_border;
        if !self.tracking {
            self.start(m.u, m.v)?;
        } else {
            let z = Mat::from_slice(&[m.u, m.v])?.t()?.to_mat()?;
            self.kf.correct(&z)?;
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
        let covered = m.occluded_px > 0.1 * m.area_px || m.notch_px > 0.02 * m.area_px;
        let off_area = ref_area.is_some_and(|a| m.area_px < OFF_AREA.0 * a || m.area_px > OFF_AREA.1 * a);
        let quality = if m.touches_border {
            Quality::Partial
        } else if covered || off_area {
            Quality::Occluded
        } else {
            Quality::Ok
        };
        // A reference area learnt from a wrong silhouette (the pole that held the glider merged with
        // it) would flag every later frame: a long, steady run of frames off it for their area
        // alone replaces it.
        if !m.touches_border && !covered && off_area {
            self.off_areas.push(m.area_px);
            if self.off_areas.len() >= STALE_AREA_FRAMES {
                let mut v = self.off_areas.clone();
                let mid = crate::stats::upper_median(&mut v, |x, y| x.total_cmp(y)).unwrap_or(m.area_px);
                if self.off_areas.iter().all(|a| (a / mid - 1.0).abs() < 0.15) {
                    self.areas = std::mem::take(&mut self.off_areas);
                } else {
                    self.off_areas.remove(0);
                }
            }
        } else {
            self.off_areas.clear();
        }
        if quality == Quality::Ok {
            self.areas.push(m.area_px);
            if self.areas.len() > 31 {
                self.areas.remove(0);
            }
            // Kept at the background's exposure, so that it follows the camera's gain.
            let g_now = m.glider_grey / gain as f64;
            self.glider_grey = Some(match self.glider_grey {
                Some(g) => 0.9 * g + 0.1 * g_now,
                None => g_now,
            });
        }
        Ok((Some(m), quality, Some(pitch)))
    }
}
