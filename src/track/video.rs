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

/// The frames' times (s from the first frame) from the container's timestamps (ms), when they do
/// not fall on the nominal rate `fps` within a quarter of a frame: a variable frame rate, dropped or
/// repeated frames. None when every frame is where the nominal rate puts it (the times are then
/// frame / fps), or when the timestamps cannot be trusted (missing, all zero, or going backwards).
/// The note says what was found.
pub fn timestamp_times(fps: f64, stamps_ms: &[Option<f64>]) -> Option<(Vec<f64>, String)> {
    let s: Vec<f64> = stamps_ms.iter().copied().collect::<Option<Vec<f64>>>()?;
    if s.len() < 2 {
        return None;
    }
    let t: Vec<f64> = s.iter().map(|v| (v - s[0]) / 1000.0).collect();
    if t.windows(2).any(|w| w[1] < w[0]) || t.last().is_some_and(|&l| l <= 0.0) {
        return None;
    }
    let worst = t.iter().enumerate().map(|(i, ti)| (ti - i as f64 / fps).abs()).fold(0.0, f64::max);
    if worst <= 0.25 / fps {
        return None;
    }
    let repeated = t.windows(2).filter(|w| w[1] - w[0] < 0.5 / fps).count();
    let gaps = t.windows(2).filter(|w| w[1] - w[0] > 1.5 / fps).count();
    let note = format!(
        "the frames' timestamps are not evenly spaced at {fps} fps ({gaps} gaps longer than a frame and {repeated} repeated or crowded frames, \
         up to {:.1} ms off the nominal rate: a variable frame rate, or dropped or repeated frames); each row's time is its timestamp",
        worst * 1e3
    );
    Some((t, note))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamps_are_used_only_off_the_nominal_rate() {
        let even: Vec<Option<f64>> = (0..50).map(|i| Some(1000.0 + i as f64 * 40.0 + 3.0 * (i % 2) as f64)).collect();
        assert!(timestamp_times(25.0, &even).is_none(), "within a quarter frame of 25 fps");
        // Frames 10 to 12 dropped: the rows after them keep their true times.
        let dropped: Vec<Option<f64>> = (0..50).filter(|i| !(10..13).contains(i)).map(|i| Some(i as f64 * 40.0)).collect();
        let (t, note) = timestamp_times(25.0, &dropped).unwrap();
        assert_eq!(t.len(), 47);
        assert!((t[10] - 0.52).abs() < 1e-12 && note.contains("1 gaps"), "{note}");
        // A frame repeated.
        let mut rep: Vec<Option<f64>> = (0..50).map(|i| Some(i as f64 * 40.0)).collect();
        rep.insert(20, Some(19.0 * 40.0));
        let (_, note) = timestamp_times(25.0, &rep).unwrap();
        assert!(note.contains("1 repeated"), "{note}");
        // Untrustworthy timestamps are ignored.
        assert!(timestamp_times(25.0, &[Some(0.0), Some(0.0), Some(0.0)]).is_none());
        assert!(timestamp_times(25.0, &[Some(0.0), Some(80.0), Some(40.0)]).is_none());
        assert!(timestamp_times(25.0, &[Some(0.0), None, Some(80.0)]).is_none());
    }
}
