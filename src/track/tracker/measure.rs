//! The sub-pixel measurement of one frame's silhouette ([`Measurement`]): the components chosen
//! as the glider, closed over small gaps and with its holes filled, every pixel given a coverage
//! from its darkness, and the coverage- and area-weighted moments of the pixels' tank points
//! (centroid, principal axis, area, length), and the coverage itself, from which an ok frame makes
//! the glider's [`Template`](super::template::Template).

use opencv::core::{self as cvcore, Mat, Point, Rect, Scalar, Size, Vector};
use opencv::imgproc;
use opencv::prelude::*;

use super::candidates::Candidate;
use super::{Frame, Tracker, CONTRAST_FLOOR};
use crate::error::{Error, Result};
use crate::track::background::bg_level_of;

/// What one frame's measurement found.
pub(in crate::track) struct Measurement {
    pub(in crate::track) u: f64,
    pub(in crate::track) v: f64,
    pub(in crate::track) x: f64,
    pub(in crate::track) z: f64,
    pub(in crate::track) axis_deg: f64,
    pub(in crate::track) area_px: f64,
    /// The silhouette's area on the glide plane (m^2): how large the camera sees it.
    pub(in crate::track) area_m2: f64,
    /// The silhouette's length on the glide plane along its principal axis (m).
    pub(in crate::track) length_m: Option<f64>,
    pub(in crate::track) occluded_px: f64,
    /// Bright pixels at the silhouette's edge (a bubble over its outline).
    pub(in crate::track) notch_px: f64,
    pub(in crate::track) bbox: Rect,
    pub(in crate::track) glider_grey: f64,
    pub(in crate::track) touches_border: bool,
    /// The silhouette's outline in pixels, kept only for the annotated video.
    pub(in crate::track) outline: Option<Vector<Point>>,
    /// Every pixel's coverage and contrast (its background's grey minus the glider's, at the
    /// background's exposure) over the work window `work` (row-major): an ok frame's become the
    /// glider's [`Template`].
    pub(in crate::track) coverage: Vec<f32>,
    pub(in crate::track) contrast: Vec<f32>,
    pub(in crate::track) work: Rect,
}

/// Pixels the work window reaches beyond the chosen components' box.
const WORK_MARGIN_PX: i32 = 3;
/// The components' mask is dilated by this ellipse (px) to reach the silhouette's edge pixels...
const GROW_KERNEL_PX: i32 = 5;
/// ... and closed by this one to fill its holes (a bubble in front of the glider).
const CLOSE_KERNEL_PX: i32 = 7;
/// The glider's grey at first sight: the median of its pixels at least this fraction of its
/// deepest contrast.
const FIRST_GREY_DEPTH: f32 = 0.75;
/// A pixel inside the filled silhouette brighter than the background by this fraction of the
/// threshold (and at least BRIGHT_MIN grey levels) is a bubble in front: it counts as covered.
const BRIGHT_FRACTION: f64 = 0.3;
const BRIGHT_MIN: f64 = 10.0;
/// A pixel at the silhouette's edge brighter than the background by this fraction of the glider's
/// contrast (and at least BRIGHT_EDGE_MIN) is a bubble's rim, not the glitter of the surface.
const BRIGHT_EDGE_FRACTION: f64 = 0.2;
const BRIGHT_EDGE_MIN: f64 = 25.0;
/// The glider's grey is re-measured on the pixels covering at least this fraction of its contrast
/// (when more than DEEP_MIN_PIXELS do).
const DEEP_FRACTION: f64 = 0.85;
const DEEP_MIN_PIXELS: f64 = 10.0;
/// Pixels covered at least this much count towards the silhouette's length.
const HALF_COVERED: f64 = 0.5;

/// The silhouette's masks over the work window: the chosen components, the components grown to
/// their edge pixels, and the closed, filled outline; and the outline for the annotated video.
struct Masks {
    components: Mat,
    grown: Mat,
    filled: Mat,
    outline: Option<Vector<Point>>,
}

/// The coverage- and area-weighted sums over the silhouette's pixels' tank points.
#[derive(Default)]
struct Moments {
    s0: f64,
    sx: f64,
    sz: f64,
    sxx: f64,
    szz: f64,
    sxz: f64,
    /// The summed coverage (the silhouette's area in pixels).
    covered_px: f64,
    /// Bright pixels inside the filled silhouette (a bubble in front) and at its edge.
    occluded_px: f64,
    notch_px: f64,
    /// The grey of the deeply covered pixels, for the running glider grey.
    deep_sum: f64,
    deep_n: f64,
    touches_border: bool,
    /// The points of the plane that the pixels covered more than half see, for the length.
    half_covered: Vec<(f64, f64)>,
    /// Every pixel's coverage and contrast over the work window.
    coverage: Vec<f32>,
    contrast: Vec<f32>,
}

impl Tracker<'_> {
    /// Sub-pixel measurement of the components `parts` (labels in `labels`, over the frame's
    /// search window), segmented at threshold `thresh`.
    pub(super) fn measure(&self, frame: Frame, labels: &Mat, parts: &[Candidate], thresh: f32) -> Result<Measurement> {
        let bbox = parts.iter().skip(1).fold(parts[0].bbox, |a, c| a | c.bbox);
        let win = frame.win;
        let x0 = (bbox.x - WORK_MARGIN_PX).max(win.x);
        let y0 = (bbox.y - WORK_MARGIN_PX).max(win.y);
        let x1 = (bbox.x + bbox.width + WORK_MARGIN_PX).min(win.x + win.width);
        let y1 = (bbox.y + bbox.height + WORK_MARGIN_PX).min(win.y + win.height);
        let work = Rect::new(x0, y0, x1 - x0, y1 - y0);
        let wanted: Vec<i32> = parts.iter().map(|c| c.label).collect();
        let masks = self.masks(labels, win, work, &wanted)?;
        let grey_level = self.grey_level(frame, &masks.components, work)?;
        let m = self.moments(frame, &masks, work, grey_level, thresh)?;
        if m.s0 <= 0.0 {
            return Err(Error::input("empty silhouette"));
        }
        let (x, z) = (m.sx / m.s0, m.sz / m.s0);
        let (mxx, mzz, mxz) = (m.sxx / m.s0 - x * x, m.szz / m.s0 - z * z, m.sxz / m.s0 - x * z);
        let phi = 0.5 * (2.0 * mxz).atan2(mxx - mzz);
        // The silhouette's length on the plane: the extent of the pixels covered more than half
        // along its principal axis, plus half a pixel (at a rounded nose and a tapering tail the
        // last such pixels' centres lie about a quarter of a pixel inside the ends; measured on
        // synth's glider, the length then reads 0.36 to 0.50 % long).
        let (sin, cos) = phi.sin_cos();
        let (lo, hi) = m
            .half_covered
            .iter()
            .map(|p| (p.0 - x) * cos + (p.1 - z) * sin)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| (lo.min(s), hi.max(s)));
        let length_m = (hi > lo).then(|| hi - lo + 0.5 * (m.s0 / m.covered_px).sqrt());
        let uv = self.cam.project(&[(x, z)])?[0];
        Ok(Measurement {
            u: uv.x,
            v: uv.y,
            x,
            z,
            // The axis direction (cos phi, sin phi) in (X, Z) with Z down is a pitch of -phi.
            axis_deg: -phi.to_degrees(),
            area_px: m.covered_px,
            area_m2: m.s0,
            length_m,
            occluded_px: m.occluded_px,
            notch_px: m.notch_px,
            bbox,
            glider_grey: if m.deep_n > DEEP_MIN_PIXELS {
                m.deep_sum / m.deep_n
            } else {
                grey_level
            },
            touches_border: m.touches_border,
            outline: masks.outline,
            coverage: m.coverage,
            contrast: m.contrast,
            work,
        })
    }

    /// The masks of the components `wanted` over the work window `work` (inside the search
    /// window `win` of the label image `labels`). The silhouette closed over small gaps and with
    /// its holes filled: bright pixels there are a bubble in front of the glider and count as
    /// covered. Bright pixels next to the silhouette but outside that region (a bubble over its
    /// edge) cannot be told from a bubble beside it, so they only mark the frame as occluded.
    fn masks(&self, labels: &Mat, win: Rect, work: Rect, wanted: &[i32]) -> Result<Masks> {
        let (ww, wh) = (work.width as usize, work.height as usize);
        let mut components =
            Mat::new_rows_cols_with_default(work.height, work.width, cvcore::CV_8UC1, Scalar::all(0.0))?;
        {
            let m = components.data_bytes_mut()?;
            let lab = labels.data_typed::<i32>()?;
            let lw = win.width as usize;
            for j in 0..wh {
                let row = (work.y - win.y) as usize + j;
                for i in 0..ww {
                    let l = lab[row * lw + (work.x - win.x) as usize + i];
                    m[j * ww + i] = if wanted.contains(&l) { 255 } else { 0 };
                }
            }
        }
        let ellipse = |px| imgproc::get_structuring_element_def(imgproc::MORPH_ELLIPSE, Size::new(px, px));
        let mut grown = Mat::default();
        imgproc::dilate_def(&components, &mut grown, &ellipse(GROW_KERNEL_PX)?)?;
        let mut closed = Mat::default();
        imgproc::morphology_ex_def(
            &components,
            &mut closed,
            imgproc::MORPH_CLOSE,
            &ellipse(CLOSE_KERNEL_PX)?,
        )?;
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
                    .map(|p| Point::new(p.x + work.x, p.y + work.y))
                    .collect::<Vector<Point>>()
            }),
            None => None,
        };
        let mut filled = Mat::new_rows_cols_with_default(work.height, work.width, cvcore::CV_8UC1, Scalar::all(0.0))?;
        imgproc::draw_contours(
            &mut filled,
            &contours,
            -1,
            Scalar::all(255.0),
            imgproc::FILLED,
            imgproc::LINE_8,
            &cvcore::no_array(),
            i32::MAX,
            Point::new(0, 0),
        )?;
        Ok(Masks {
            components,
            grown,
            filled,
            outline,
        })
    }

    /// The glider's grey in this frame: the running one at this frame's gain, or at first sight
    /// the median of the component's pixels darker than [`FIRST_GREY_DEPTH`] of its deepest contrast.
    fn grey_level(&self, frame: Frame, components: &Mat, work: Rect) -> Result<f64> {
        let Frame { grey, bg, gain, .. } = frame;
        if let Some(g) = self.glider_grey {
            return Ok(g * gain as f64);
        }
        let (w, ww) = (self.width as usize, work.width as usize);
        let mm = components.data_bytes()?;
        let mut vals: Vec<(f32, u8)> = Vec::new();
        for j in 0..work.height as usize {
            for i in 0..ww {
                if mm[j * ww + i] != 0 {
                    let p = (work.y as usize + j) * w + work.x as usize + i;
                    vals.push((gain * bg[p] as f32 - grey[p] as f32, grey[p]));
                }
            }
        }
        let dmax = vals.iter().map(|v| v.0).fold(0.0, f32::max);
        let mut deep: Vec<u8> = vals
            .iter()
            .filter(|v| v.0 >= FIRST_GREY_DEPTH * dmax)
            .map(|v| v.1)
            .collect();
        Ok(crate::stats::upper_median(&mut deep, Ord::cmp).unwrap_or_default() as f64)
    }

    /// The weighted moments of the silhouette's pixels: each pixel of the grown or filled masks
    /// covered by its darkness against the glider's grey `grey_level`, a bright one inside the
    /// filled silhouette as fully covered (and counted as occluded), one at its edge counted as a
    /// notch; each weighted by its area on the glide plane.
    fn moments(&self, frame: Frame, masks: &Masks, work: Rect, grey_level: f64, thresh: f32) -> Result<Moments> {
        let Frame { grey, bg, gain, .. } = frame;
        let (w, ww) = (self.width as usize, work.width as usize);
        let (gm, hm, mm) = (
            masks.grown.data_bytes()?,
            masks.filled.data_bytes()?,
            masks.components.data_bytes()?,
        );
        let bright = -(BRIGHT_FRACTION * thresh as f64).max(BRIGHT_MIN);
        // Clearly brighter than the tank (a bubble's rim), not the glitter of the surface.
        let bright_edge = -(BRIGHT_EDGE_FRACTION * (bg_level_of(bg, gain) - grey_level)).max(BRIGHT_EDGE_MIN);
        let mut m = Moments {
            coverage: vec![0.0; ww * work.height as usize],
            contrast: vec![0.0; ww * work.height as usize],
            ..Default::default()
        };
        for j in 0..work.height as usize {
            for i in 0..ww {
                let k = j * ww + i;
                if gm[k] == 0 && hm[k] == 0 {
                    continue;
                }
                let (u, v) = (work.x + i as i32, work.y + j as i32);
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
                    m.occluded_px += 1.0;
                } else if gm[k] != 0 && hm[k] == 0 && d < bright_edge {
                    m.notch_px += 1.0;
                }
                if cov <= 0.0 {
                    continue;
                }
                m.coverage[k] = cov as f32;
                // At the background's exposure, as the running glider grey is kept.
                m.contrast[k] = ((b - grey_level) / gain as f64) as f32;
                if mm[k] != 0 && d >= DEEP_FRACTION * (b - grey_level) {
                    m.deep_sum += grey[p] as f64;
                    m.deep_n += 1.0;
                }
                if mm[k] != 0 && (u == 0 || v == 0 || u == self.width - 1 || v == self.height - 1) {
                    m.touches_border = true;
                }
                let (x, z, area) = self.map.at_with_area(u as f64, v as f64);
                if cov >= HALF_COVERED {
                    m.half_covered.push((x, z));
                }
                let a = area * cov;
                m.s0 += a;
                m.sx += a * x;
                m.sz += a * z;
                m.sxx += a * x * x;
                m.szz += a * z * z;
                m.sxz += a * x * z;
                m.covered_px += cov;
            }
        }
        Ok(m)
    }
}
