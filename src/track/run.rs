//! The pass over a video ([`track_video`]): the background built while the first frames are decoded,
//! then every frame decoded on its own thread ([`Decoder`](super::video::Decoder)) and handed to
//! the [`Tracker`](super::tracker::Tracker), a row per frame, the superimposed snapshots, and the
//! [`TrackSummary`]. The pass's state is a [`Pass`]: one method per step of a frame and of the end.

use std::collections::VecDeque;
use std::path::Path;
use std::thread::JoinHandle;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use opencv::core::{self as cvcore, Mat, Rect, Vector};
use opencv::imgcodecs;
use opencv::prelude::*;

use super::annotate::{Annotator, Overlay};
use super::background::{frame_gain, gain_of, gain_points, median_background, Background};
use super::polarity::{invert, polarity_of, Polarity};
use super::reader::{Levels, Output, VideoInfo, VideoReader};
use super::tracker::{Step, Tracker};
use super::video::{grey_at, grey_into, grey_region_into, peak_rss_mb, timestamp_times, to_grey, Decoded, Decoder};
use super::{PlaneMap, TrackOptions, TrackSummary};
use crate::artifact::{Quality, TrackRow};
use crate::camera::PlaneCamera;
use crate::error::{Error, Result};

/// How many frames decoding may run ahead of the tracking.
const DECODE_AHEAD: usize = 4;
/// At most this many bytes of grey frames are held while the background is built (about 120
/// frames at 720p, where building it takes as long as decoding some 120 frames) ...
const HOLD_BYTES: usize = 112 << 20;
/// ... and only for frames of at most this many pixels (720p). Larger frames are held not at all:
/// two decoders of the same file run meanwhile, whose buffers alone take some 240 MB at 1080p
/// H.264, and there, with the decoder on both cores, holding gained nothing (docs/performance.md).
const HOLD_MAX_PIXELS: usize = 1280 * 720;
/// A container frame rate above this is not a camera's: it is a broken header.
const MAX_CONTAINER_FPS: f64 = 1000.0;
/// Every this many pixels of the background is sampled for its typical grey level.
const BG_LEVEL_STRIDE: usize = 97;
/// Rows reserved for a video whose container gives no frame count.
const ROWS_WITHOUT_COUNT: usize = 1024;

/// Tracks the glider through a video. Returns the per-frame rows and a summary; fails when the video
/// cannot be read at all or holds no glider.
pub fn track_video(path: &Path, cam: &PlaneCamera, opts: &TrackOptions) -> Result<(Vec<TrackRow>, TrackSummary)> {
    let started = Instant::now();
    let output = if opts.annotate.is_some() {
        Output::Colour
    } else {
        Output::Luma
    };
    let (decoder, info) = Decoder::start(path, output, DECODE_AHEAD)?;
    let fps = frame_rate(&info, opts, path)?;
    let count = info.frames;
    let background = {
        let path = path.to_path_buf();
        std::thread::spawn(move || median_background(&mut VideoReader::open(&path, Output::Grey)?, fps, count, &path))
    };
    let pixels = (cam.intrinsics.width_px * cam.intrinsics.height_px) as usize;
    let held = hold_while_building(&decoder, &background, opts, pixels)?;
    let background = background
        .join()
        .map_err(|_| Error::file(path, "the background could not be built (its thread failed)"))??;
    let scene = Scene::new(path, cam, background)?;
    let map = PlaneMap::new(cam)?;
    let mut pass = Pass::new(path, cam, opts, &map, &scene, fps, count)?;
    pass.run(&decoder, held)?;
    drop(decoder);
    pass.finish(started)
}

/// The frame rate: the one given, else the container's where it is usable.
fn frame_rate(info: &VideoInfo, opts: &TrackOptions, path: &Path) -> Result<f64> {
    match opts.fps {
        Some(f) if f.is_finite() && f > 0.0 => Ok(f),
        Some(f) => Err(Error::parameter("fps", format!("{f}: the frame rate must be positive"))),
        None => match info.fps {
            Some(f) if f.is_finite() && f <= MAX_CONTAINER_FPS => Ok(f),
            f => Err(Error::file(
                path,
                format!(
                    "the container's frame rate ({}) is not usable; give the real one (`fps`)",
                    f.unwrap_or(0.0)
                ),
            )),
        },
    }
}

/// The frames decoded while the background is built. Decoding starts at once, while the
/// background is built on another thread from a second reader of the same file: its seeks and
/// median would otherwise all come before the first frame. The frames decoded meanwhile are kept
/// (grey), [`HOLD_BYTES`] at most, so that decoding does not wait (with an annotated video, whose frames
/// are drawn in colour, it does; and for frames larger than [`HOLD_MAX_PIXELS`], to bound memory).
fn hold_while_building(
    decoder: &Decoder,
    background: &JoinHandle<Result<Background>>,
    opts: &TrackOptions,
    pixels: usize,
) -> Result<VecDeque<Option<Decoded>>> {
    let mut held = VecDeque::new();
    if opts.annotate.is_some() || pixels > HOLD_MAX_PIXELS {
        return Ok(held);
    }
    let mut bytes = 0usize;
    while !background.is_finished() && bytes < HOLD_BYTES {
        match decoder.next() {
            Some(Ok((frame, ms, levels))) => {
                let g = to_grey(&frame, levels)?;
                decoder.recycle(frame);
                bytes += g.total();
                held.push_back(Some(Ok((g, ms, Levels::Full))));
            }
            end => {
                held.push_back(end);
                break;
            }
        }
    }
    Ok(held)
}

/// The empty tank the glider is found against: the median background (as a Mat and as bytes),
/// its typical grey level, where its samples differ for long, and how many frames it is made of.
struct Scene {
    bg: Mat,
    bytes: Vec<u8>,
    level: f64,
    stays: Vec<bool>,
    samples: usize,
    width: i32,
    height: i32,
}

impl Scene {
    /// The scene of `background`, which must be of the calibration's size.
    fn new(path: &Path, cam: &PlaneCamera, background: Background) -> Result<Self> {
        let Background {
            median: bg,
            stays,
            samples,
        } = background;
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
        let bytes = bg.data_bytes()?.to_vec();
        let level = {
            let mut v: Vec<u8> = bytes.iter().step_by(BG_LEVEL_STRIDE).copied().collect();
            crate::stats::upper_median(&mut v, Ord::cmp).unwrap_or_default() as f64
        };
        Ok(Scene {
            bg,
            bytes,
            level,
            stays,
            samples,
            width: w,
            height: h,
        })
    }
}

/// The state of one pass over a video: the tracker, the polarity decided so far, the outputs
/// being built (rows, snapshots, annotated video) and what the frames' timestamps said.
struct Pass<'a> {
    path: &'a Path,
    cam: &'a PlaneCamera,
    opts: &'a TrackOptions,
    scene: &'a Scene,
    fps: f64,
    count: Option<usize>,
    tracker: Tracker<'a>,
    /// As given, else from the first frame that shows an object; a light object is tracked as a
    /// dark one on the inverted frame and background.
    polarity: Polarity,
    polarity_note: String,
    /// The inverted background and frame buffer, made only for a light object.
    bg_inv: Option<Vec<u8>>,
    inv: Vec<u8>,
    annotator: Option<Annotator>,
    bar: ProgressBar,
    snap_every: usize,
    snap: Option<Mat>,
    rows: Vec<TrackRow>,
    gains: Vec<f32>,
    truncated: Option<String>,
    stamps: Vec<Option<f64>>,
    /// The frame in grey: wholly, or where the tracker reads it ([`Pass::turn_grey`]).
    grey: Mat,
    /// The pixels whose ratio to the background gives a frame's gain, their grey levels in the
    /// frame at hand where it was not wholly turned grey, and the colour pixels gathered for them.
    gain_points: Vec<usize>,
    gain_grey: Vec<u8>,
    gain_scratch: Vec<u8>,
}

impl<'a> Pass<'a> {
    fn new(
        path: &'a Path,
        cam: &'a PlaneCamera,
        opts: &'a TrackOptions,
        map: &'a PlaneMap,
        scene: &'a Scene,
        fps: f64,
        count: Option<usize>,
    ) -> Result<Self> {
        let polarity_note = match opts.polarity {
            Polarity::Auto => "not decided: no frame showed an object".to_string(),
            p => format!("{} (as given)", polarity_words(p)),
        };
        let annotator = opts
            .annotate
            .as_ref()
            .map(|p| Annotator::new(p, fps, scene.width, scene.height))
            .transpose()?;
        let reserve = count.unwrap_or(ROWS_WITHOUT_COUNT);
        Ok(Pass {
            path,
            cam,
            opts,
            scene,
            fps,
            count,
            tracker: Tracker::new(map, cam, opts, &scene.stays)?,
            polarity: opts.polarity,
            polarity_note,
            bg_inv: None,
            inv: Vec::new(),
            annotator,
            bar: progress_bar(path, opts, count),
            snap_every: ((opts.snapshot_interval_s * fps).round() as usize).max(1),
            snap: opts.snapshots.as_ref().map(|_| scene.bg.try_clone()).transpose()?,
            rows: Vec::with_capacity(reserve),
            gains: Vec::new(),
            truncated: None,
            stamps: Vec::with_capacity(reserve),
            grey: Mat::default(),
            gain_points: gain_points(scene.width as usize, scene.bytes.len()).collect(),
            gain_grey: Vec::new(),
            gain_scratch: Vec::new(),
        })
    }

    /// Every frame: the held grey frames first, then the decoder's colour frames. Decoding runs on
    /// its own thread ahead of the tracking, so that on a machine with two cores the tracking
    /// hides behind the decoding. Stops at the video's end or at a frame that cannot be tracked
    /// (`truncated` says which).
    fn run(&mut self, decoder: &Decoder, mut held: VecDeque<Option<Decoded>>) -> Result<()> {
        loop {
            let (item, held_grey) = match held.pop_front() {
                Some(h) => (h, true),
                None => (decoder.next(), false),
            };
            let Some(item) = item else { return Ok(()) };
            let n = self.rows.len();
            let (frame, ms, levels) = match item {
                Ok(f) => f,
                Err(e) => {
                    self.truncated = Some(format!(
                        "frame {n} could not be decoded ({e}); tracked frames 0 to {}",
                        n.saturating_sub(1)
                    ));
                    return Ok(());
                }
            };
            self.stamps.push(ms);
            let tracked = if held_grey {
                self.grey = frame;
                self.frame(None)
            } else {
                let tracked = self.frame(Some((&frame, levels)));
                decoder.recycle(frame);
                tracked
            };
            if !tracked? {
                return Ok(());
            }
            self.bar.inc(1);
        }
    }

    /// Tracks a frame: the one the decoder gave (`decoded`, in colour or luma of its levels), else
    /// the grey one held in `self.grey`. Where the tracker will look ([`Tracker::search`]), the frame in grey there
    /// ([`Self::turn_grey`]), the polarity where it is not decided yet, the frame's gain, the
    /// tracker's step, the annotated frame, the snapshot and the row. False where the frame has
    /// another size, which ends the pass.
    fn frame(&mut self, decoded: Option<(&Mat, Levels)>) -> Result<bool> {
        let n = self.rows.len();
        let colour = decoded.map(|d| d.0);
        let (w, h) = (self.scene.width, self.scene.height);
        let size = colour.unwrap_or(&self.grey).size()?;
        if size.width != w || size.height != h {
            self.truncated = Some(format!(
                "frame {n} has a different size ({}x{}); stopped there",
                size.width, size.height
            ));
            return Ok(false);
        }
        let search = self.tracker.search()?;
        let whole = match decoded {
            Some((c, levels)) => self.turn_grey(c, levels, search.reads, n)?,
            None => true,
        };
        if self.polarity == Polarity::Auto {
            if let Some(p) = polarity_of(&self.grey, &self.scene.bg, self.opts.min_area_px)? {
                self.polarity = p;
                self.polarity_note = format!("{} (from the data, frame {n})", polarity_words(p));
            }
        }
        let g = self.grey.data_bytes()?;
        let (g, b, level) = if self.polarity == Polarity::Light {
            invert(g, &mut self.inv);
            let bytes = &self.scene.bytes;
            let b = self
                .bg_inv
                .get_or_insert_with(|| bytes.iter().map(|v| 255 - v).collect());
            (&self.inv[..], &b[..], 255.0 - self.scene.level)
        } else {
            (g, &self.scene.bytes[..], self.scene.level)
        };
        let gain = if whole {
            frame_gain(g, b, w as usize, &mut self.gains)
        } else {
            let light = self.polarity == Polarity::Light;
            let samples = self.gain_grey.iter().map(|&v| if light { 255 - v } else { v });
            gain_of(samples.zip(self.gain_points.iter().map(|&p| b[p])), &mut self.gains)
        };
        let step = self.tracker.step(search, g, b, gain, level)?;
        if let (Some(a), Some(frame)) = (self.annotator.as_mut(), colour) {
            a.frame(frame, n, step.quality, overlay(&step), self.cam)?;
        }
        if step.quality.measured() {
            self.snapshot(n)?;
        }
        self.rows.push(row(n, self.fps, &step));
        Ok(true)
    }

    /// The decoded frame `n` (colour, or luma of `levels`) in grey, into `self.grey`: wholly where
    /// anything but the tracker's step reads it (the polarity is still to be decided, a snapshot
    /// is due) or the step reads it all; else only the region `reads` and the pixels of the
    /// frame's gain (into `self.gain_grey`), which is most of the per-frame work saved on a large
    /// frame. True where the whole frame was turned grey.
    fn turn_grey(&mut self, colour: &Mat, levels: Levels, reads: Rect, n: usize) -> Result<bool> {
        let full = Rect::new(0, 0, self.scene.width, self.scene.height);
        if self.polarity == Polarity::Auto || self.snapshot_due(n) || reads == full {
            grey_into(colour, levels, &mut self.grey)?;
            return Ok(true);
        }
        grey_region_into(colour, levels, reads, &mut self.grey)?;
        grey_at(
            colour,
            levels,
            &self.gain_points,
            &mut self.gain_grey,
            &mut self.gain_scratch,
        )?;
        Ok(false)
    }

    /// Whether frame `n` goes into the superimposed snapshots (if it is measured): every
    /// `snap_every` frames, where snapshots are asked for. [`Self::turn_grey`] turns such a frame
    /// grey whole.
    fn snapshot_due(&self, n: usize) -> bool {
        self.snap.is_some() && n.is_multiple_of(self.snap_every)
    }

    /// Frame `n` into the superimposed snapshots, every `snap_every` frames. Every measured frame
    /// counts (not only ok ones): the image shows the object wherever the track has a position.
    fn snapshot(&mut self, n: usize) -> Result<()> {
        if !self.snapshot_due(n) {
            return Ok(());
        }
        if let Some(s) = self.snap.as_mut() {
            let mut out = Mat::default();
            if self.polarity == Polarity::Light {
                cvcore::max(&*s, &self.grey, &mut out)?;
            } else {
                cvcore::min(&*s, &self.grey, &mut out)?;
            }
            *s = out;
        }
        Ok(())
    }

    /// The end of the pass: the rows' times from the container's timestamps where they are uneven,
    /// whether the file ended early, the out-of-plane drift, the files (annotated video,
    /// snapshots) and the summary.
    fn finish(mut self, started: Instant) -> Result<(Vec<TrackRow>, TrackSummary)> {
        self.bar.finish_and_clear();
        let n = self.rows.len();
        if n == 0 {
            return Err(Error::file(self.path, "no frame of this video can be decoded"));
        }
        let timing = self.retime();
        self.check_length(timing.is_some());
        let drift = if self.opts.correct_drift {
            super::drift::correct_track(&mut self.rows, self.cam, self.opts.glider_length_m)
        } else {
            None
        };
        if !self.rows.iter().any(|r| r.quality.measured()) {
            return Err(Error::file(
                self.path,
                format!(
                    "no glider found in any of its {n} frames (nothing {} by the detection threshold and at least {} \
                        px)",
                    polarity_words(self.polarity),
                    self.opts.min_area_px
                ),
            ));
        }
        if let Some(a) = self.annotator.take() {
            a.finish()?;
        }
        if let (Some(s), Some(p)) = (&self.snap, self.opts.snapshots.as_ref()) {
            let mut buf = Vector::<u8>::new();
            imgcodecs::imencode_def(".png", s, &mut buf)?;
            crate::files::write_atomic(p, buf.as_slice())?;
        }
        let summary = self.summary(started, timing, drift);
        Ok((self.rows, summary))
    }

    /// Variable frame rate, dropped or repeated frames: the container's timestamps say when each
    /// frame was taken, where they do not fall on the nominal rate (unless the user gave the frame
    /// rate: then the container is not to be trusted). The rows' times are set from them and the
    /// note returned.
    fn retime(&mut self) -> Option<String> {
        let n = self.rows.len();
        let trusted = if self.opts.fps.is_none() {
            &self.stamps[..n.min(self.stamps.len())]
        } else {
            &[][..]
        };
        timestamp_times(self.fps, trusted).map(|(times, note)| {
            for (r, t) in self.rows.iter_mut().zip(times) {
                r.t_s = t;
            }
            note
        })
    }

    /// Whether the file ends before the container said. A container's frame count is its
    /// duration times the nominal rate: with uneven timestamps (`retimed`) it says nothing about
    /// the file's end; containers often miscount by a frame, more than that means it ends early.
    fn check_length(&mut self, retimed: bool) {
        let n = self.rows.len();
        if self.truncated.is_some() || retimed {
            return;
        }
        if let Some(c) = self.count.filter(|c| n + 1 < *c) {
            self.truncated = Some(format!(
                "the container announces {c} frames but decoding stopped after frame {}; \
                 the file is truncated or damaged there",
                n - 1
            ));
        }
    }

    fn summary(
        &mut self,
        started: Instant,
        timing: Option<String>,
        drift: Option<super::drift::Drift>,
    ) -> TrackSummary {
        let tally = |q: Quality| self.rows.iter().filter(|r| r.quality == q).count();
        let n = self.rows.len();
        let secs = started.elapsed().as_secs_f64();
        TrackSummary {
            video: self.path.to_path_buf(),
            width_px: self.scene.width as u32,
            height_px: self.scene.height as u32,
            fps: self.fps,
            frames_in_container: self.count,
            frames_read: n,
            timing,
            ok: tally(Quality::Ok),
            partial: tally(Quality::Partial),
            occluded: tally(Quality::Occluded),
            predicted: tally(Quality::Predicted),
            lost: tally(Quality::Lost),
            out_of_view: tally(Quality::OutOfView),
            truncated: self.truncated.take(),
            background: format!("per-pixel median of {} sampled frames", self.scene.samples),
            polarity: std::mem::take(&mut self.polarity_note),
            drift,
            seconds: secs,
            frames_per_second: n as f64 / secs,
            peak_rss_mb: peak_rss_mb(),
        }
    }
}

/// The progress bar over the video's frames (hidden unless asked for).
fn progress_bar(path: &Path, opts: &TrackOptions, count: Option<usize>) -> ProgressBar {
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
    bar
}

/// What the annotated video draws of a frame: the silhouette's outline, the position and the
/// heading.
fn overlay(step: &Step) -> Option<Overlay<'_>> {
    let (m, p) = (step.m.as_ref()?, step.position?);
    Some(Overlay {
        outline: m.outline.as_ref()?,
        centroid_px: (p.u, p.v),
        centroid_m: (p.x, p.z),
        pitch_deg: step.pitch,
        half_size_px: 0.5 * m.bbox.width.max(m.bbox.height) as f64,
    })
}

/// Frame `n`'s row of the track: the step's position, the silhouette's size where one was
/// measured.
fn row(n: usize, fps: f64, step: &Step) -> TrackRow {
    let (m, p) = (step.m.as_ref(), step.position);
    TrackRow {
        frame: n,
        t_s: n as f64 / fps,
        u_px: p.map(|p| p.u),
        v_px: p.map(|p| p.v),
        x_m: p.map(|p| p.x),
        z_m: p.map(|p| p.z),
        pitch_deg: step.pitch,
        area_px: m.map(|m| m.area_px),
        area_m2: m.map(|m| m.area_m2),
        length_m: m.and_then(|m| m.length_m),
        quality: step.quality,
        offset_m: None,
        sigma_m: p.and_then(|p| p.sigma_m),
    }
}

fn polarity_words(p: Polarity) -> &'static str {
    match p {
        Polarity::Light => "lighter than the background",
        _ => "darker than the background",
    }
}
