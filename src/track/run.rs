//! The pass over a video ([`track_video`]): the background built while the first frames are decoded,
//! then every frame decoded on its own thread ([`Decoder`](super::video::Decoder)) and handed to
//! the [`Tracker`](super::tracker::Tracker), a row per frame, the superimposed snapshots, and the
//! [`TrackSummary`].

use std::collections::VecDeque;
use std::path::Path;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use opencv::core::{self as cvcore, Mat, Vector};
use opencv::prelude::*;
use opencv::{imgcodecs, videoio};

use super::annotate::{Annotator, Overlay};
use super::background::{frame_gain, median_background, Background};
use super::polarity::{invert, polarity_of, Polarity};
use super::tracker::Tracker;
use super::video::{grey_into, open_video, peak_rss_mb, timestamp_times, to_grey, Decoded, Decoder};
use super::{PlaneMap, TrackOptions, TrackSummary};
use crate::artifact::{Quality, TrackRow};
use crate::camera::PlaneCamera;
use crate::error::{Error, Result};

/// How many colour frames decoding may run ahead of the tracking.
const DECODE_AHEAD: usize = 4;
/// At most this many bytes of grey frames are held while the background is built (about 120
/// frames at 720p, where building it takes as long as decoding some 120 frames).
const HOLD_BYTES: usize = 112 << 20;

/// Tracks the glider through a video. Returns the per-frame rows and a summary; fails when the video
/// cannot be read at all or holds no glider.
pub fn track_video(path: &Path, cam: &PlaneCamera, opts: &TrackOptions) -> Result<(Vec<TrackRow>, TrackSummary)> {
    let started = Instant::now();
    let cap = open_video(path)?;
    let fps = match opts.fps {
        Some(f) if f.is_finite() && f > 0.0 => f,
        Some(f) => return Err(Error::input(format!("--fps {f}: the frame rate must be positive"))),
        None => {
            let f = cap.get(videoio::CAP_PROP_FPS)?;
            if !f.is_finite() || f <= 0.0 || f > 1000.0 {
                return Err(Error::file(
                    path,
                    format!("the container's frame rate ({f}) is not usable; give the real one with --fps"),
                ));
            }
            f
        }
    };
    let count = cap.get(videoio::CAP_PROP_FRAME_COUNT)?;
    let count = (count.is_finite() && count >= 1.0).then_some(count as usize);
    // Decoding starts at once, while the background is built on another thread from a second
    // reader of the same file: its seeks (each decodes some 17 frames) would otherwise all come
    // before the first frame, a tenth of a short trial's time. The frames decoded meanwhile are
    // kept in grey, a third of their colour size and HOLD_BYTES at most, so that decoding does not
    // wait (with an annotated video, whose frames are drawn in colour, it does).
    let decoder = Decoder::start(cap, DECODE_AHEAD);
    let background = {
        let path = path.to_path_buf();
        std::thread::spawn(move || median_background(&mut open_video(&path)?, count, &path))
    };
    let mut held: VecDeque<Option<Decoded>> = VecDeque::new();
    if opts.annotate.is_none() {
        let mut bytes = 0usize;
        while !background.is_finished() && bytes < HOLD_BYTES {
            match decoder.next() {
                Some(Ok((frame, ms))) => {
                    let g = to_grey(&frame)?;
                    decoder.recycle(frame);
                    bytes += g.total();
                    held.push_back(Some(Ok((g, ms))));
                }
                end => {
                    held.push_back(end);
                    break;
                }
            }
        }
    }
    let Background {
        median: bg,
        stays,
        samples: nbg,
    } = background
        .join()
        .map_err(|_| Error::file(path, "the background could not be built (its thread failed)"))??;

    let (w, h) = (cam.intrinsics.width_px as i32, cam.intrinsics.height_px as i32);
    if bg.cols() != w || bg.rows() != h {
        return Err(Error::file(
            path,
            format!(
                "frames are {}x{} but the calibration is for {}x{}",
                bg.cols(),
                bg.rows(),
                w,
                h
            ),
        ));
    }
    let map = PlaneMap::new(cam)?;
    let bgd = bg.data_bytes()?.to_vec();
    let bg_level = {
        let mut v: Vec<u8> = bgd.iter().step_by(97).copied().collect();
        crate::stats::upper_median(&mut v, Ord::cmp).unwrap_or_default() as f64
    };
    let mut tracker = Tracker::new(&map, cam, opts, &stays)?;
    // Polarity: as given, else from the first frame that shows an object. A light object is
    // tracked as a dark one on the inverted frame and background.
    let mut polarity = opts.polarity;
    let mut polarity_note = match polarity {
        Polarity::Auto => "not decided: no frame showed an object".to_string(),
        p => format!("{} (as given)", polarity_words(p)),
    };
    // The inverted background and frame buffer, made only for a light object.
    let mut bg_inv: Option<Vec<u8>> = None;
    let mut inv: Vec<u8> = Vec::new();
    let mut annotator = opts
        .annotate
        .as_ref()
        .map(|p| Annotator::new(p, fps, w, h))
        .transpose()?;
    let bar = if opts.progress {
        ProgressBar::new(count.unwrap_or(0) as u64)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} frames, {per_sec}, eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_prefix(
        path.file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
    );
    let snap_every = ((opts.snapshot_interval_s * fps).round() as usize).max(1);
    let mut snap: Option<Mat> = opts.snapshots.as_ref().map(|_| bg.try_clone()).transpose()?;
    let mut rows = Vec::with_capacity(count.unwrap_or(1024));
    let mut gains = Vec::new();
    let mut truncated = None;
    let mut stamps: Vec<Option<f64>> = Vec::with_capacity(count.unwrap_or(1024));
    let mut n = 0usize;
    let mut grey = Mat::default();
    // Decoding runs on its own thread ahead of the tracking (see above), so that on a machine with
    // two cores the tracking hides behind the decoding.
    loop {
        // The held grey frames first, then the decoder's colour frames.
        let (item, held_grey) = match held.pop_front() {
            Some(h) => (h, true),
            None => (decoder.next(), false),
        };
        let Some(item) = item else { break };
        let (frame, ms) = match item {
            Ok(f) => f,
            Err(e) => {
                truncated = Some(format!(
                    "frame {n} could not be decoded ({e}); tracked frames 0 to {}",
                    n.saturating_sub(1)
                ));
                break;
            }
        };
        stamps.push(ms);
        let colour = if held_grey {
            grey = frame;
            None
        } else {
            grey_into(&frame, &mut grey)?;
            Some(frame)
        };
        if grey.cols() != w || grey.rows() != h {
            if let Some(f) = colour {
                decoder.recycle(f);
            }
            truncated = Some(format!(
                "frame {n} has a different size ({}x{}); stopped there",
                grey.cols(),
                grey.rows()
            ));
            break;
        }
        if polarity == Polarity::Auto {
            if let Some(p) = polarity_of(&grey, &bg, opts.min_area_px)? {
                polarity = p;
                polarity_note = format!("{} (from the data, frame {n})", polarity_words(p));
            }
        }
        let g = grey.data_bytes()?;
        let (g, b, level) = if polarity == Polarity::Light {
            invert(g, &mut inv);
            let b = bg_inv.get_or_insert_with(|| bgd.iter().map(|v| 255 - v).collect());
            (&inv[..], &b[..], 255.0 - bg_level)
        } else {
            (g, &bgd[..], bg_level)
        };
        let gain = frame_gain(g, b, w as usize, &mut gains);
        let (m, quality, pitch) = tracker.step(g, b, gain, level)?;
        if let (Some(a), Some(frame)) = (annotator.as_mut(), colour.as_ref()) {
            let overlay = m.as_ref().and_then(|m| {
                Some(Overlay {
                    outline: m.outline.as_ref()?,
                    centroid_px: (m.u, m.v),
                    centroid_m: (m.x, m.z),
                    pitch_deg: pitch,
                    half_size_px: 0.5 * m.bbox.width.max(m.bbox.height) as f64,
                })
            });
            a.frame(frame, n, quality, overlay, cam)?;
        }
        if let Some(f) = colour {
            decoder.recycle(f);
        }
        if let (Some(s), Some(_)) = (snap.as_mut(), m.as_ref()) {
            // Every measured frame counts (not only ok ones): the image shows the object
            // wherever the track has a position.
            if n.is_multiple_of(snap_every) {
                let mut out = Mat::default();
                if polarity == Polarity::Light {
                    cvcore::max(&*s, &grey, &mut out)?;
                } else {
                    cvcore::min(&*s, &grey, &mut out)?;
                }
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
            area_m2: m.as_ref().map(|m| m.area_m2),
            length_m: m.as_ref().and_then(|m| m.length_m),
            quality,
            offset_m: None,
        });
        n += 1;
        bar.inc(1);
    }
    drop(decoder);
    bar.finish_and_clear();
    if n == 0 {
        return Err(Error::file(path, "no frame of this video can be decoded"));
    }
    // Variable frame rate, dropped or repeated frames: the container's timestamps say when each
    // frame was taken, where they do not fall on the nominal rate.
    // (Unless the user gave the frame rate: then the container is not to be trusted.)
    let trusted = if opts.fps.is_none() {
        &stamps[..rows.len().min(stamps.len())]
    } else {
        &[][..]
    };
    let timing = timestamp_times(fps, trusted).map(|(times, note)| {
        for (r, t) in rows.iter_mut().zip(times) {
            r.t_s = t;
        }
        note
    });
    // A container's frame count is its duration times the nominal rate: with uneven timestamps it
    // says nothing about the file's end.
    if truncated.is_none() && timing.is_none() {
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
    let drift = if opts.correct_drift {
        super::drift::correct_track(&mut rows, cam, opts.glider_length_m)
    } else {
        None
    };
    let tally = |q: Quality| rows.iter().filter(|r| r.quality == q).count();
    let measured = rows.iter().filter(|r| r.quality.measured()).count();
    if measured == 0 {
        return Err(Error::file(
            path,
            format!(
                "no glider found in any of its {n} frames (nothing {} by the detection threshold and at least {} px)",
                polarity_words(polarity),
                opts.min_area_px
            ),
        ));
    }
    if let Some(a) = annotator {
        a.finish()?;
    }
    if let (Some(s), Some(p)) = (snap, opts.snapshots.as_ref()) {
        let mut buf = Vector::<u8>::new();
        imgcodecs::imencode_def(".png", &s, &mut buf)?;
        crate::files::write_atomic(p, buf.as_slice())?;
    }
    let secs = started.elapsed().as_secs_f64();
    let summary = TrackSummary {
        video: path.to_path_buf(),
        width_px: w as u32,
        height_px: h as u32,
        fps,
        frames_in_container: count,
        frames_read: n,
        timing,
        ok: tally(Quality::Ok),
        partial: tally(Quality::Partial),
        occluded: tally(Quality::Occluded),
        lost: tally(Quality::Lost),
        out_of_view: tally(Quality::OutOfView),
        truncated,
        background: format!("per-pixel median of {nbg} sampled frames"),
        polarity: polarity_note,
        drift,
        seconds: secs,
        frames_per_second: n as f64 / secs,
        peak_rss_mb: peak_rss_mb(),
    };
    Ok((rows, summary))
}

fn polarity_words(p: Polarity) -> &'static str {
    match p {
        Polarity::Light => "lighter than the background",
        _ => "darker than the background",
    }
}
