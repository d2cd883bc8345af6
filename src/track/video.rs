//! Reading tank video (FFmpeg's decoding through [`VideoReader`](super::reader::VideoReader)):
//! decoding on a thread of its own ahead of the consumer ([`Decoder`]), decoding alone (the
//! speed limits of tracking, [`decode_only`] through OpenCV and [`decode_grey_only`] through
//! glidelab's reader) and grey conversion, of a whole frame or of the region a frame's search
//! reads.

use std::path::Path;
use std::sync::mpsc;

use opencv::core::{Mat, Rect, Scalar, CV_8UC1};
use opencv::prelude::*;
use opencv::{imgproc, videoio};

use super::reader::{Levels, Output, VideoInfo, VideoReader};
use crate::error::{Error, Result};

/// Peak resident memory of this process (Linux), MB.
pub fn peak_rss_mb() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// A decoded frame with the container's timestamp (ms), where the container has one, and its
/// levels (one-channel frames).
pub(super) type Decoded = Result<(Mat, Option<f64>, Levels)>;

/// Frames decoded on a thread of their own, up to `depth` ahead of the consumer. Frames go round
/// between the two threads through a fixed set of buffers ([`Decoder::recycle`]), allocated as
/// they are first filled, so memory is bounded by the depth whatever the video's length. Dropping
/// the decoder stops its thread wherever it waits and joins it.
pub(super) struct Decoder {
    frames: Option<mpsc::Receiver<Decoded>>,
    free: Option<mpsc::Sender<Mat>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Decoder {
    /// Opens the video on the decoding thread (FFmpeg's state stays on the thread that uses it)
    /// and starts decoding; returns what the container says of the video.
    pub(super) fn start(path: &Path, output: Output, depth: usize) -> Result<(Decoder, VideoInfo)> {
        let depth = depth.max(1);
        let (full_tx, full_rx) = mpsc::sync_channel::<Decoded>(depth);
        let (free_tx, free_rx) = mpsc::channel::<Mat>();
        let (info_tx, info_rx) = mpsc::channel::<Result<VideoInfo>>();
        for _ in 0..depth + 2 {
            let _ = free_tx.send(Mat::default());
        }
        let opened = path.to_path_buf();
        let thread = std::thread::spawn(move || {
            let mut reader = match VideoReader::open(&opened, output) {
                Ok(r) => r,
                Err(e) => {
                    let _ = info_tx.send(Err(e));
                    return;
                }
            };
            let _ = info_tx.send(Ok(reader.info()));
            while let Ok(mut m) = free_rx.recv() {
                let item = match reader.read(&mut m) {
                    Ok(Some(ms)) => Ok((m, ms, reader.levels())),
                    Ok(None) => break,
                    Err(e) => Err(e),
                };
                let failed = item.is_err();
                if full_tx.send(item).is_err() || failed {
                    break;
                }
            }
        });
        let decoder = Decoder {
            frames: Some(full_rx),
            free: Some(free_tx),
            thread: Some(thread),
        };
        match info_rx.recv() {
            Ok(info) => Ok((decoder, info?)),
            Err(_) => Err(Error::file(path, "the decoding thread ended before opening the video")),
        }
    }

    /// The next frame; None at the end of the video.
    pub(super) fn next(&self) -> Option<Decoded> {
        self.frames.as_ref()?.recv().ok()
    }

    /// Hands a frame's buffer back for decoding into.
    pub(super) fn recycle(&self, m: Mat) {
        if let Some(f) = &self.free {
            let _ = f.send(m);
        }
    }
}

impl Drop for Decoder {
    fn drop(&mut self) {
        // Dropping both ends wakes the thread whether it waits for a buffer or for room.
        self.frames = None;
        self.free = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Decodes every frame through OpenCV's `VideoCapture` (BGR, as OpenCV-based trackers read video)
/// and does nothing else: the floor of the speed goal. Returns the frame count.
pub fn decode_only(path: &Path) -> Result<usize> {
    if !path.is_file() {
        return Err(Error::file(path, "no such video file"));
    }
    let mut cap = videoio::VideoCapture::from_file(crate::error::utf8(path)?, videoio::CAP_FFMPEG)?;
    if !cap.is_opened()? {
        return Err(Error::file(
            path,
            "OpenCV's FFmpeg backend cannot open this file as a video",
        ));
    }
    let mut frame = Mat::default();
    let mut n = 0;
    while cap.read(&mut frame).unwrap_or(false) && !frame.empty() {
        n += 1;
    }
    Ok(n)
}

/// Decodes every frame to grey through glidelab's own reader, as `glidelab track` does, and does
/// nothing else: the floor under tracking itself. Returns the frame count.
pub fn decode_grey_only(path: &Path) -> Result<usize> {
    let mut reader = VideoReader::open(path, Output::Grey)?;
    let mut frame = Mat::default();
    let mut n = 0;
    while reader.read(&mut frame)?.is_some() {
        n += 1;
    }
    Ok(n)
}

/// The frame, of `levels` where it has one channel, in grey.
pub(super) fn to_grey(frame: &Mat, levels: Levels) -> Result<Mat> {
    let mut g = Mat::default();
    grey_into(frame, levels, &mut g)?;
    Ok(g)
}

/// The frame (of `levels` where it has one channel) in grey, into `grey` (whose buffer is reused
/// when it has the frame's size: the per-frame path allocates nothing).
pub(super) fn grey_into(frame: &Mat, levels: Levels, grey: &mut Mat) -> Result<()> {
    if frame.channels() == 1 {
        levels.grey_into(frame, grey)?;
    } else {
        imgproc::cvt_color_def(frame, grey, imgproc::COLOR_BGR2GRAY)?;
    }
    Ok(())
}

/// Only the region `r` of the frame in grey, into `grey` (allocated at the frame's size where it
/// is not; its pixels outside `r` keep whatever they held): the same grey levels as
/// [`grey_into`] gives there, for a fraction of the work when the region is small.
pub(super) fn grey_region_into(frame: &Mat, levels: Levels, r: Rect, grey: &mut Mat) -> Result<()> {
    if grey.size()? != frame.size()? || grey.typ() != CV_8UC1 {
        *grey = Mat::new_size_with_default(frame.size()?, CV_8UC1, Scalar::all(0.0))?;
    }
    let src = Mat::roi(frame, r)?;
    let mut dst = Mat::roi_mut(grey, r)?;
    if frame.channels() == 1 {
        levels.grey_into(&src, &mut dst)?;
    } else {
        imgproc::cvt_color_def(&src, &mut dst, imgproc::COLOR_BGR2GRAY)?;
    }
    Ok(())
}

/// The grey levels of the frame's pixels `points` (row-major indices), into `out`: what
/// [`grey_into`] gives there, without turning the rest of the frame grey. `scratch` holds the
/// gathered colour pixels between calls.
pub(super) fn grey_at(
    frame: &Mat,
    levels: Levels,
    points: &[usize],
    out: &mut Vec<u8>,
    scratch: &mut Vec<u8>,
) -> Result<()> {
    let data = frame.data_bytes()?;
    let cn = frame.channels() as usize;
    out.clear();
    if cn == 1 {
        out.extend(points.iter().map(|&p| levels.grey(data[p])));
        return Ok(());
    }
    scratch.clear();
    for &p in points {
        scratch.extend_from_slice(&data[p * cn..p * cn + 3]);
    }
    let colour = Mat::from_slice(scratch)?.reshape(3, 1)?.try_clone()?;
    let mut g = Mat::default();
    grey_into(&colour, Levels::Full, &mut g)?;
    out.extend_from_slice(g.data_bytes()?);
    Ok(())
}

/// The frames' times (s from the first frame) from the container's timestamps (ms), when they do
/// not fall on the nominal rate `fps` within a quarter of a frame: a variable frame rate, dropped or
/// repeated frames. None when every frame is where the nominal rate puts it (the times are then
/// frame / fps), or when the timestamps cannot be trusted (missing, all zero, or going backwards).
/// The note says what was found.
pub(crate) fn timestamp_times(fps: f64, stamps_ms: &[Option<f64>]) -> Option<(Vec<f64>, String)> {
    let s: Vec<f64> = stamps_ms.iter().copied().collect::<Option<Vec<f64>>>()?;
    if s.len() < 2 {
        return None;
    }
    let t: Vec<f64> = s.iter().map(|v| (v - s[0]) / 1000.0).collect();
    if t.windows(2).any(|w| w[1] < w[0]) || t.last().is_some_and(|&l| l <= 0.0) {
        return None;
    }
    let worst = t
        .iter()
        .enumerate()
        .map(|(i, ti)| (ti - i as f64 / fps).abs())
        .fold(0.0, f64::max);
    if worst <= 0.25 / fps {
        return None;
    }
    let repeated = t.windows(2).filter(|w| w[1] - w[0] < 0.5 / fps).count();
    let gaps = t.windows(2).filter(|w| w[1] - w[0] > 1.5 / fps).count();
    let note = format!(
        "the frames' timestamps are not evenly spaced at {fps} fps ({gaps} gaps longer than a frame and {repeated} \
         repeated or crowded frames, up to {:.1} ms off the nominal rate: a variable frame rate, or dropped or \
         repeated frames); each row's time is its timestamp",
        worst * 1e3
    );
    Some((t, note))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_region_and_single_pixels_turn_grey_as_the_whole_frame_does() {
        // Frames of every kind of pixel (a pseudo-random sequence, odd size): colour, and one
        // channel of full and of limited levels.
        let (w, h) = (157, 93);
        let bytes: Vec<u8> = (0..w * h * 3)
            .map(|i| ((i * 7919 + i / 3 * 104729) % 251) as u8)
            .collect();
        let frame = |cn: i32| {
            Mat::from_slice(&bytes[..w * h * cn as usize])
                .unwrap()
                .reshape(cn, h as i32)
                .unwrap()
                .try_clone()
                .unwrap()
        };
        for (frame, levels) in [
            (frame(3), Levels::Full),
            (frame(1), Levels::Full),
            (frame(1), Levels::Limited),
        ] {
            let mut whole = Mat::default();
            grey_into(&frame, levels, &mut whole).unwrap();
            let whole = whole.data_bytes().unwrap().to_vec();
            if levels == Levels::Limited {
                // The standard stretch, computed here.
                let stretch = |y: u8| ((y as f64 - 16.0) * 255.0 / 219.0).round().clamp(0.0, 255.0) as u8;
                assert_eq!(whole, bytes[..w * h].iter().map(|&y| stretch(y)).collect::<Vec<u8>>());
            }
            let r = Rect::new(31, 17, 64, 41);
            let mut part = Mat::default();
            grey_region_into(&frame, levels, r, &mut part).unwrap();
            let part = part.data_bytes().unwrap();
            for y in 0..h {
                for x in 0..w {
                    let p = y * w + x;
                    let inside = r.contains(opencv::core::Point::new(x as i32, y as i32));
                    assert_eq!(
                        part[p],
                        if inside { whole[p] } else { 0 },
                        "pixel ({x}, {y}), {levels:?}"
                    );
                }
            }
            let points: Vec<usize> = (0..w * h).step_by(37).collect();
            let (mut grey, mut scratch) = (Vec::new(), Vec::new());
            grey_at(&frame, levels, &points, &mut grey, &mut scratch).unwrap();
            assert_eq!(
                grey,
                points.iter().map(|&p| whole[p]).collect::<Vec<u8>>(),
                "{levels:?}"
            );
        }
    }

    #[test]
    fn timestamps_are_used_only_off_the_nominal_rate() {
        let even: Vec<Option<f64>> = (0..50)
            .map(|i| Some(1000.0 + i as f64 * 40.0 + 3.0 * (i % 2) as f64))
            .collect();
        assert!(
            timestamp_times(25.0, &even).is_none(),
            "within a quarter frame of 25 fps"
        );
        // Frames 10 to 12 dropped: the rows after them keep their true times.
        let dropped: Vec<Option<f64>> = (0..50)
            .filter(|i| !(10..13).contains(i))
            .map(|i| Some(i as f64 * 40.0))
            .collect();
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
