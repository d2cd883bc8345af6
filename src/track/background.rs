//! The empty tank: [`Background`], the per-pixel median of sampled frames and where they differ
//! from it for long; its grey level; and each frame's gain against it (lamp flicker).

use std::path::Path;

use opencv::core::{self as cvcore, Mat, Scalar};
use opencv::prelude::*;

use super::reader::VideoReader;
use crate::error::{Error, Result};

/// Frames sampled for the median background: a compromise between a robust median and the cost of
/// seeking (a seek decodes from the keyframe before, up to a group of pictures, unless that
/// keyframe itself is near enough to take: [`VideoReader::frame_near`]).
pub const BACKGROUND_SAMPLES: usize = 7;

/// Median grey level of the background, scaled by the frame's gain.
pub(super) fn bg_level_of(bg: &[u8], gain: f32) -> f64 {
    let mut v: Vec<u8> = bg.iter().step_by(997).copied().collect();
    if v.is_empty() {
        return 0.0;
    }
    crate::stats::upper_median(&mut v, Ord::cmp).unwrap_or_default() as f64 * gain as f64
}

/// A sampled frame's pixel differs from the median by more than this (grey levels, either way)
/// for [`Background::stays`].
const DIFFERS_BY: f32 = 25.0;

/// The background model.
pub(super) struct Background {
    /// Per-pixel median of the sampled frames (grey).
    pub median: Mat,
    /// Per pixel, whether more than a third of the sampled frames differ from the median there by
    /// more than [`DIFFERS_BY`] (each frame's gain taken out): something that stays there for a
    /// good part of the video without being the background (a cloth or an object in view for part
    /// of it). A moving glider is at one place in one sample, two where it hangs before release.
    pub stays: Vec<bool>,
    /// How many frames went into it.
    pub samples: usize,
}

/// Median of sampled frames (a grey reader's), and where the samples differ from it.
pub(super) fn median_background(
    reader: &mut VideoReader,
    fps: f64,
    count: Option<usize>,
    path: &Path,
) -> Result<Background> {
    let mut samples: Vec<Mat> = Vec::new();
    if let Some(n) = count.filter(|&n| n >= 2) {
        let k = BACKGROUND_SAMPLES.min(n);
        let spacing = n as f64 / k as f64;
        for s in 0..k {
            let idx = ((s as f64 + 0.5) * spacing) as usize;
            let mut frame = Mat::default();
            if !matches!(reader.frame_near(idx, fps, spacing, &mut frame), Ok(Some(_))) {
                break;
            }
            samples.push(frame);
        }
    }
    if samples.len() < 5 {
        // No usable frame count or seeking fails: one sequential pass, keeping every stride-th frame
        // and halving the kept set whenever it fills, so memory stays bounded.
        samples.clear();
        reader.rewind()?;
        let mut stride = 1usize;
        let mut i = 0usize;
        let mut frame = Mat::default();
        while let Ok(Some(_)) = reader.read(&mut frame) {
            if i.is_multiple_of(stride) {
                samples.push(frame.try_clone()?);
                if samples.len() >= 2 * BACKGROUND_SAMPLES {
                    samples = samples.into_iter().step_by(2).collect();
                    stride *= 2;
                }
            }
            i += 1;
        }
    }
    if samples.is_empty() {
        return Err(Error::file(path, "no frame of this video can be decoded"));
    }
    let (rows, cols) = (samples[0].rows(), samples[0].cols());
    let data: Vec<&[u8]> = samples
        .iter()
        .map(|m| m.data_bytes())
        .collect::<std::result::Result<_, _>>()?;
    let mut out = Mat::new_rows_cols_with_default(rows, cols, cvcore::CV_8UC1, Scalar::all(0.0))?;
    {
        let o = out.data_bytes_mut()?;
        let mut buf = vec![0u8; data.len()];
        for (p, op) in o.iter_mut().enumerate() {
            for (b, d) in buf.iter_mut().zip(&data) {
                *b = d[p];
            }
            *op = crate::stats::upper_median(&mut buf, Ord::cmp).unwrap_or_default();
        }
    }
    let median = out.data_bytes()?;
    let mut scratch = Vec::new();
    let gains: Vec<f32> = data
        .iter()
        .map(|d| frame_gain(d, median, cols as usize, &mut scratch))
        .collect();
    let stays = (0..median.len())
        .map(|p| {
            3 * data
                .iter()
                .zip(&gains)
                .filter(|(d, g)| (d[p] as f32 - *g * median[p] as f32).abs() > DIFFERS_BY)
                .count()
                > data.len()
        })
        .collect();
    Ok(Background {
        median: out,
        stays,
        samples: samples.len(),
    })
}

/// The frame's brightness relative to the background (lamp flicker): median ratio over a grid
/// ([`gain_points`]).
pub(super) fn frame_gain(grey: &[u8], bg: &[u8], width: usize, buf: &mut Vec<f32>) -> f32 {
    gain_of(gain_points(width, grey.len()).map(|p| (grey[p], bg[p])), buf)
}

/// The pixels (row-major indices into a frame `width` wide of `len` pixels) whose ratio to the
/// background gives the frame's gain: a sparse grid, one pixel in 482 or so.
pub(super) fn gain_points(width: usize, len: usize) -> impl Iterator<Item = usize> {
    const STEP: usize = 13;
    (width / 2 % STEP..len).step_by(STEP * 37 + 1)
}

/// The median ratio of the pairs (frame's grey, background's grey) where the background is lit.
pub(super) fn gain_of(pairs: impl Iterator<Item = (u8, u8)>, buf: &mut Vec<f32>) -> f32 {
    buf.clear();
    buf.extend(pairs.filter(|&(_, b)| b > 20).map(|(g, b)| g as f32 / b as f32));
    if buf.is_empty() {
        return 1.0;
    }
    crate::stats::upper_median(buf, |a, b| a.total_cmp(b)).unwrap_or_default()
}
