//! The dark connected components of a frame's search window ([`Candidate`]): the pixels darker
//! than the background by the threshold (or, once the glider's grey is known, covered by it more
//! than half), and where a track starts, which of them are static differences of the scene.

use opencv::core::{self as cvcore, Mat, Rect, Scalar};
use opencv::imgproc;
use opencv::prelude::*;

use super::{mat_at, Frame, Tracker, CONTRAST_FLOOR, DARK_FEATURE_COVERAGE};
use crate::error::Result;

/// A dark connected component in a search window.
pub(super) struct Candidate {
    pub(super) label: i32,
    pub(super) bbox: Rect,
    pub(super) area: f64,
    pub(super) centroid: (f64, f64),
    /// Most of its pixels are where the background's samples differ for long
    /// ([`crate::track::background::Background::stays`]): a static difference, not a moving glider
    /// (worked out only where a track starts).
    pub(super) stays_put: bool,
}

/// Pixel connectivity of a silhouette's components.
const CONNECTIVITY: i32 = 8;

impl Tracker<'_> {
    /// Dark components in the frame's window: pixels darker than gain x background by `thresh`,
    /// and once the glider's grey is known, covered by it more than half. `relaxed`: also where
    /// the background is nearly as dark as the glider (see [`DARK_FEATURE_COVERAGE`]). Returns
    /// them with the window's label image.
    pub(super) fn candidates(&self, frame: Frame, thresh: f32, relaxed: bool) -> Result<(Vec<Candidate>, Mat)> {
        let mask = self.dark_mask(frame, thresh, relaxed)?;
        let win = frame.win;
        let (mut labels, mut stats, mut cents) = (Mat::default(), Mat::default(), Mat::default());
        let n = imgproc::connected_components_with_stats(
            &mask,
            &mut labels,
            &mut stats,
            &mut cents,
            CONNECTIVITY,
            cvcore::CV_32S,
        )?;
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
        if !self.tracking && !out.is_empty() {
            self.mark_static(&mut out, &labels, n as usize, win)?;
        }
        Ok((out, labels))
    }

    /// The window's pixels that count as the glider's (255) or not (0).
    fn dark_mask(&self, frame: Frame, thresh: f32, relaxed: bool) -> Result<Mat> {
        let Frame { grey, bg, gain, win } = frame;
        let w = self.width as usize;
        let glider = self.glider_grey.map(|g| g as f32 * gain);
        let mut mask = Mat::new_rows_cols_with_default(win.height, win.width, cvcore::CV_8UC1, Scalar::all(0.0))?;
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
        Ok(mask)
    }

    /// Where a track starts: which candidates are mostly where the background's samples differ
    /// for long (`labels` the window's label image of `n` labels).
    fn mark_static(&self, cands: &mut [Candidate], labels: &Mat, n: usize, win: Rect) -> Result<()> {
        let w = self.width as usize;
        let mut tally = vec![(0usize, 0usize); n];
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
        for c in cands {
            let (all, differ) = tally[c.label as usize];
            c.stays_put = 2 * differ > all;
        }
        Ok(())
    }
}
