//! Reading tank video through OpenCV's FFmpeg backend: opening ([`open_video`]), decoding alone
//! (the speed limit of tracking, [`decode_only`]) and grey conversion.

use std::path::Path;

use opencv::core::Mat;
use opencv::prelude::*;
use opencv::{imgproc, videoio};

use crate::error::{Error, Result};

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
    let cap = videoio::VideoCapture::from_file(crate::error::utf8(&path)?, videoio::CAP_FFMPEG)?;
    if !cap.is_opened()? {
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

pub(super) fn to_grey(frame: &Mat) -> Result<Mat> {
    if frame.channels() == 1 {
        return frame.try_clone().map_err(Error::from);
    }
    let mut g = Mat::default();
    imgproc::cvt_color_def(frame, &mut g, imgproc::COLOR_BGR2GRAY)?;
    Ok(g)
}
