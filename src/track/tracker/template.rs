//! The glider assembled from what a dark feature of the scene leaves of it ([`Template`],
//! [`Matched`]): where a wall's line, a board's square or a seam is about as dark as the glider,
//! no threshold can tell the glider from it there, and the silhouette falls into pieces (or below
//! the smallest area). The glider's own coverage, learnt from its last `ok` frame, is matched to
//! the frame through the contrast model every pixel obeys,
//!
//!   background - grey = coverage x (background - glider grey) + noise,
//!
//! by least squares over the shifts near the prediction. A pixel whose background is as dark as
//! the glider weighs nothing (its contrast is zero), one darker than the glider weighs as much as
//! one lighter (the glider shows light on it), so the visible pieces, and the rims of the feature,
//! place the whole. The sums are OpenCV's `match_template` (plain cross-correlation).

use opencv::core::{Mat, Rect};
use opencv::imgproc;
use opencv::prelude::*;

use super::{Frame, Predicted, Tracker, CONTRAST_FLOOR};
use crate::error::Result;

/// The template is matched where less than this share of the glider is left to see (its pixels
/// weighted by their coverage squared, each seen in the share of its contrast in the template's
/// frame that its background leaves it, over [`SEEN_WHOLE`], at most whole): more than that, and
/// the silhouette measures the frame.
/// In plain view the share reads within 0.001 of 1; a nose 2 px into a line of a 24 px glider's
/// way (which moves its silhouette's centroid by 1 px) reads 0.92.
pub(super) const PLAIN_VIEW: f64 = 0.97;
/// A pixel whose background leaves it this share of the contrast it had in the template's frame
/// (at the background's exposure) counts as wholly seen: the glider's running grey and the
/// background's light vary by a few per cent from frame to frame, a line as dark as the glider
/// leaves nothing.
const SEEN_WHOLE: f64 = 0.8;
/// ... as does one left this many grey levels of contrast (twice the dark-feature segmentation's
/// floor, `CONTRAST_FLOOR`): the silhouette segmented again with the contrast left there
/// measures it (a line 13 % as dark as the glider's contrast, in tests/track.rs, to 0.5 px).
const SEEN_CONTRAST: f64 = 2.0 * CONTRAST_FLOOR as f64;
/// Less than this share of the glider left to see (wholly over a feature as dark as itself)
/// places nothing: the frame gets the motion model's prediction, if any.
const MIN_OBSERVABLE: f64 = 0.2;
/// A match whose residual energy exceeds this share of the matched contrast energy is not the
/// glider (something else dark is there, or its shape has changed since the template).
const MAX_RESIDUAL: f64 = 0.35;
/// The shifts searched reach this many standard deviations of the prediction beyond it, plus
/// SEARCH_PAD_PX.
const SEARCH_SIGMAS: f64 = 3.0;
const SEARCH_PAD_PX: f64 = 3.0;

/// The glider's coverage (0 to 1) and contrast (its background's grey minus its own) per pixel
/// over `rect`, from its last ok frame; where it was in pixels (`u`, `v`), and the sum of its
/// coverage squared.
pub(super) struct Template {
    pub(super) cov: Vec<f32>,
    pub(super) contrast: Vec<f32>,
    pub(super) rect: Rect,
    pub(super) u: f64,
    pub(super) v: f64,
    pub(super) weight: f64,
}

impl Template {
    /// The template of an ok frame's coverage `cov` and contrast `contrast` over `rect`, centred
    /// on (`u`, `v`); None for an empty one.
    pub(super) fn new(cov: Vec<f32>, contrast: Vec<f32>, rect: Rect, (u, v): (f64, f64)) -> Option<Self> {
        let weight: f64 = cov.iter().map(|&c| (c as f64).powi(2)).sum();
        (weight > 0.0).then_some(Template {
            cov,
            contrast,
            rect,
            u,
            v,
            weight,
        })
    }
}

impl Template {
    /// The region of the frame the template is matched over near the prediction `p`: its
    /// rectangle placed there, reaching [`SEARCH_SIGMAS`] standard deviations and
    /// [`SEARCH_PAD_PX`] beyond.
    pub(super) fn search_region(&self, p: Predicted) -> Rect {
        let reach = (SEARCH_SIGMAS * p.sigma + SEARCH_PAD_PX).ceil() as i32;
        let at = shifted(self.rect, (p.u - self.u).round() as i32, (p.v - self.v).round() as i32);
        Rect::new(at.x - reach, at.y - reach, at.width + 2 * reach, at.height + 2 * reach)
    }
}

/// Where the template fits a frame: the glider's centroid in pixels.
#[derive(Debug, Clone, Copy)]
pub(super) struct Matched {
    pub(super) u: f64,
    pub(super) v: f64,
}

/// The contrast images over `r` that the fit sums: observed contrast times the glider's
/// contrast, the glider's contrast squared, and the observed contrast squared.
struct Contrast {
    dc: Mat,
    cc: Mat,
    dd: Mat,
}

impl Tracker<'_> {
    /// The share of the glider the frame shows where the prediction puts it (see [`PLAIN_VIEW`]):
    /// None when it would not lie wholly in view.
    pub(super) fn observable_at(&self, frame: Frame, t: &Template, p: Predicted) -> Option<f64> {
        let r = shifted(t.rect, (p.u - t.u).round() as i32, (p.v - t.v).round() as i32);
        self.in_view(r).then(|| self.seen_share(frame, t, r))?
    }

    /// The share of the glider the frame shows with the template placed on `r` (see
    /// [`PLAIN_VIEW`]). None before the glider's grey is known.
    fn seen_share(&self, frame: Frame, t: &Template, r: Rect) -> Option<f64> {
        let gl = self.glider_grey?;
        let w = self.width as usize;
        let mut seen = 0.0;
        for j in 0..r.height as usize {
            for i in 0..r.width as usize {
                let k = j * r.width as usize + i;
                let c = t.cov[k] as f64;
                if c > 0.0 {
                    let q = (r.y as usize + j) * w + r.x as usize + i;
                    let now = frame.bg[q] as f64 - gl;
                    let whole = (SEEN_WHOLE * t.contrast[k] as f64).min(SEEN_CONTRAST);
                    seen += c * c * (now / whole).powi(2).min(1.0);
                }
            }
        }
        Some(seen / t.weight)
    }

    /// The template's best fit near the prediction `p`, sub-pixel, or None where too little of the
    /// glider is left to see, the best shift is at the search's edge, or the fit leaves too much
    /// unexplained.
    pub(super) fn match_template(&self, frame: Frame, t: &Template, p: Predicted) -> Result<Option<Matched>> {
        let Some(g) = self.glider_grey else { return Ok(None) };
        let gl = g * frame.gain as f64;
        let region = t.search_region(p);
        if !self.in_view(region) {
            return Ok(None);
        }
        let c = self.contrast(frame, region, gl)?;
        let (th, tw) = (t.rect.height, t.rect.width);
        let tmpl = float_mat(th, tw, &t.cov)?;
        let sq: Vec<f32> = t.cov.iter().map(|c| c * c).collect();
        let support: Vec<f32> = t.cov.iter().map(|&c| if c > 0.0 { 1.0 } else { 0.0 }).collect();
        let corr = |img: &Mat, tm: &Mat| -> Result<Mat> {
            let mut out = Mat::default();
            imgproc::match_template_def(img, tm, &mut out, imgproc::TM_CCORR)?;
            Ok(out)
        };
        let a = corr(&c.dc, &tmpl)?;
        let b = corr(&c.cc, &float_mat(th, tw, &sq)?)?;
        let s = corr(&c.dd, &float_mat(th, tw, &support)?)?;
        // The residual's energy, the part that varies with the shift: sum (TC)^2 - 2 sum D T C.
        let (rows, cols) = (a.rows(), a.cols());
        let cost = |i: i32, j: i32| -> f64 {
            (*b.at_2d::<f32>(j, i).unwrap_or(&0.0) - 2.0 * *a.at_2d::<f32>(j, i).unwrap_or(&0.0)) as f64
        };
        let mut best = (0, 0, f64::INFINITY);
        for j in 0..rows {
            for i in 0..cols {
                let e = cost(i, j);
                if e < best.2 {
                    best = (i, j, e);
                }
            }
        }
        let (bi, bj, _) = best;
        if bi == 0 || bj == 0 || bi == cols - 1 || bj == rows - 1 {
            return Ok(None);
        }
        let energy = *b.at_2d::<f32>(bj, bi)? as f64;
        let placed = Rect::new(region.x + bi, region.y + bj, t.rect.width, t.rect.height);
        let observable = self.seen_share(frame, t, placed).unwrap_or(0.0);
        let residual = *s.at_2d::<f32>(bj, bi)? as f64 + cost(bi, bj);
        if observable < MIN_OBSERVABLE || residual > MAX_RESIDUAL * energy {
            return Ok(None);
        }
        let vertex = |lo: f64, mid: f64, hi: f64| {
            let curv = lo - 2.0 * mid + hi;
            if curv > 0.0 {
                (0.5 * (lo - hi) / curv).clamp(-0.5, 0.5)
            } else {
                0.0
            }
        };
        let fu = vertex(cost(bi - 1, bj), cost(bi, bj), cost(bi + 1, bj));
        let fv = vertex(cost(bi, bj - 1), cost(bi, bj), cost(bi, bj + 1));
        Ok(Some(Matched {
            u: t.u + (region.x + bi - t.rect.x) as f64 + fu,
            v: t.v + (region.y + bj - t.rect.y) as f64 + fv,
        }))
    }

    /// The contrast images over the frame's rectangle `r`, the glider's grey at this exposure `gl`.
    fn contrast(&self, frame: Frame, r: Rect, gl: f64) -> Result<Contrast> {
        let w = self.width as usize;
        let n = (r.width * r.height) as usize;
        let (mut dc, mut cc, mut dd) = (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
        for j in 0..r.height as usize {
            let row = (r.y as usize + j) * w + r.x as usize;
            for q in row..row + r.width as usize {
                let b = frame.gain as f64 * frame.bg[q] as f64;
                let d = (b - frame.grey[q] as f64) as f32;
                let c = (b - gl) as f32;
                dc.push(d * c);
                cc.push(c * c);
                dd.push(d * d);
            }
        }
        Ok(Contrast {
            dc: float_mat(r.height, r.width, &dc)?,
            cc: float_mat(r.height, r.width, &cc)?,
            dd: float_mat(r.height, r.width, &dd)?,
        })
    }

    /// Whether the rectangle lies wholly inside the frame, off its border pixels.
    fn in_view(&self, r: Rect) -> bool {
        r.x > 0 && r.y > 0 && r.x + r.width < self.width && r.y + r.height < self.height
    }
}

/// An owned single-channel float image of `rows` x `cols` from row-major values.
fn float_mat(rows: i32, cols: i32, values: &[f32]) -> Result<Mat> {
    Ok(Mat::new_rows_cols_with_data(rows, cols, values)?.try_clone()?)
}

/// `r` moved by (`du`, `dv`) pixels.
fn shifted(r: Rect, du: i32, dv: i32) -> Rect {
    Rect::new(r.x + du, r.y + dv, r.width, r.height)
}
