//! A video's frames decoded by FFmpeg (libavformat and libavcodec, through the ffmpeg-next crate)
//! straight into OpenCV matrices: [`VideoReader`], opened in [`Output::Grey`] or
//! [`Output::Colour`], with what the container says of the video ([`VideoInfo`]).
//!
//! Why not OpenCV's `VideoCapture`: it converts every frame to BGR (swscale) and copies it, and
//! the tracker then turns it grey again; a planar YUV frame already holds the grey image, its
//! luma plane. Taking that plane decodes 1080p H.264 to grey 1.5 to 1.6 times as fast as OpenCV
//! decodes it to BGR (docs/performance.md). Limited-range luma (16 to 235) is stretched to 0 to 255 as a
//! BGR frame's grey is; full-range luma (JPEG, MJPG) is taken as it is. OpenCV's grey levels come
//! out 1 to 1.6 levels darker than these, the same for every pixel (its fixed-point BGR), which
//! `tests/real_video.rs` measures. Pixel formats without a luma plane go through swscale to BGR
//! and OpenCV's grey conversion, OpenCV's own path.

use std::path::{Path, PathBuf};
use std::sync::Once;

use ffmpeg::format::Pixel;
use ffmpeg::software::scaling;
use ffmpeg::util::color::Range;
use ffmpeg::util::frame::video::Video;
use ffmpeg_next as ffmpeg;
use opencv::core::{Mat, Rect, Scalar, CV_8U, CV_8UC3};
use opencv::imgproc;
use opencv::prelude::*;

use crate::error::{Error, Result};

/// What a reader makes of each frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Output {
    /// One channel, the frame's grey levels.
    Grey,
    /// One channel, the luma plane as it is, limited-range or full ([`VideoReader::levels`]):
    /// for a consumer that turns only part of each frame grey ([`Levels::grey_into`]).
    Luma,
    /// Three channels, BGR as OpenCV gives (for the annotated video, drawn in colour).
    Colour,
}

/// What a one-channel frame's levels are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Levels {
    /// Grey levels, 0 to 255.
    Full,
    /// Limited-range luma, 16 to 235: grey after [`Levels::grey_into`].
    Limited,
}

impl Levels {
    /// `src` (one channel, of these levels) in grey levels into `dst`: copied where they are
    /// full, stretched where limited ((Y - 16) * 255 / 219, rounded and clipped: OpenCV's
    /// vectorised `convertTo`).
    pub fn grey_into(self, src: &impl MatTraitConst, dst: &mut impl opencv::core::ToOutputArray) -> Result<()> {
        match self {
            Levels::Full => src.copy_to(dst)?,
            Levels::Limited => src.convert_to(dst, CV_8U, STRETCH, -16.0 * STRETCH)?,
        }
        Ok(())
    }

    /// The grey level of one value of these levels (what [`Levels::grey_into`] makes of it).
    pub fn grey(self, v: u8) -> u8 {
        static TABLE: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
        match self {
            Levels::Full => v,
            Levels::Limited => TABLE.get_or_init(|| {
                let all: Vec<u8> = (0..=255).collect();
                let mut out = Mat::default();
                Mat::from_slice(&all)
                    .and_then(|m| m.convert_to(&mut out, CV_8U, STRETCH, -16.0 * STRETCH))
                    .and_then(|_| out.data_bytes().map(<[u8]>::to_vec))
                    .unwrap_or_else(|_| all.clone())
            })[v as usize],
        }
    }
}

/// Limited-range luma's scale to grey levels.
const STRETCH: f64 = 255.0 / 219.0;

/// What the container says of the video stream.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VideoInfo {
    /// Frames per second: the stream's average rate, else its base rate; None where neither is set.
    pub fps: Option<f64>,
    /// The frame count: the container's, else its duration times the rate; None where unknown.
    pub frames: Option<usize>,
    /// The frame size, pixels.
    pub width: u32,
    /// The frame size, pixels.
    pub height: u32,
}

/// A sought frame is taken where the seek lands (a keyframe, decoded alone) when that is at most
/// this fraction of the samples' spacing before the frame asked for; else decoding goes on to it.
/// Half the spacing keeps the samples of [`VideoReader::frame_near`] apart and in order.
const KEYFRAME_SLACK: f64 = 0.5;
/// Frames of fewer pixels than this (720p) are decoded on one thread, larger ones on every core:
/// on 640 x 480 H.264 frame threads cost more than they give (Tracktor's mouse video decoded in
/// 5.5 s on two threads against 4.6 s on one, tracked in 6.2 to 6.8 s against 4.9 to 5.3 s); at
/// 720p it is even (tracked in 4.7 to 5.5 s against 5.0); at 1080p two threads decode 1.6 times
/// as fast (6.1 s against 10.0) and track in 9.7 to 12.0 s against 11.1 to 12.4.
const FRAME_THREADS_FROM_PIXELS: usize = 1280 * 720;
/// Packets in a row that the decoder refuses before the file is taken as broken there (a damaged
/// packet or two is skipped, as OpenCV does).
const MAX_BAD_PACKETS: usize = 16;

/// One video stream being decoded, frame after frame, with seeking for sampled frames.
pub struct VideoReader {
    path: PathBuf,
    input: ffmpeg::format::context::Input,
    decoder: ffmpeg::decoder::Video,
    stream: usize,
    /// Seconds per timestamp unit, and the stream's first timestamp.
    time_base: f64,
    start: i64,
    info: VideoInfo,
    output: Output,
    frame: Video,
    /// The decoder has been told the stream ended.
    drained: bool,
    /// The levels of the last frame given.
    levels: Levels,
    /// For pixel formats without a luma plane, and for colour: swscale to BGR.
    to_bgr: Option<(Pixel, u32, u32, scaling::Context)>,
    bgr: Video,
}

/// Silences FFmpeg's own log (every failure comes back as an error naming the file) once.
fn init() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = ffmpeg::init();
        ffmpeg::util::log::set_level(ffmpeg::util::log::Level::Fatal);
    });
}

impl VideoReader {
    /// Opens the file's best video stream, its decoder on every core (frame threads) for frames of
    /// 720p and more, else on one.
    pub fn open(path: &Path, output: Output) -> Result<VideoReader> {
        if !path.is_file() {
            return Err(Error::file(path, "no such video file"));
        }
        init();
        let cannot = |what: &str, e: ffmpeg::Error| Error::file(path, format!("{what}: {e}"));
        let input = ffmpeg::format::input(&path).map_err(|e| cannot("FFmpeg cannot open this file as a video", e))?;
        let s = input
            .streams()
            .best(ffmpeg::media::Type::Video)
            .ok_or_else(|| Error::file(path, "the file holds no video stream"))?;
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let mut decoder = open_decoder(&s, cores).map_err(|e| cannot("FFmpeg cannot decode this video's codec", e))?;
        if (decoder.width() as usize) * (decoder.height() as usize) < FRAME_THREADS_FROM_PIXELS {
            decoder = open_decoder(&s, 1).map_err(|e| cannot("FFmpeg cannot decode this video's codec", e))?;
        }
        let info = stream_info(&s, &input, &decoder);
        let (time_base, start, stream) = (f64::from(s.time_base()), s.start_time(), s.index());
        Ok(VideoReader {
            path: path.to_path_buf(),
            start: if start == ffmpeg::ffi::AV_NOPTS_VALUE { 0 } else { start },
            input,
            decoder,
            stream,
            time_base,
            info,
            output,
            frame: Video::empty(),
            drained: false,
            levels: Levels::Full,
            to_bgr: None,
            bgr: Video::empty(),
        })
    }

    /// What the container says of the video.
    pub fn info(&self) -> VideoInfo {
        self.info
    }

    /// The levels of the last frame given: [`Levels::Full`] but for [`Output::Luma`]'s
    /// limited-range frames.
    pub fn levels(&self) -> Levels {
        self.levels
    }

    /// The next frame into `out` (reallocated only where its size or type changes) and its
    /// timestamp (ms from the stream's start, where the container has one). None at the end.
    pub fn read(&mut self, out: &mut Mat) -> Result<Option<Option<f64>>> {
        if !self.decode_next()? {
            return Ok(None);
        }
        self.convert(out)?;
        Ok(Some(self.frame_ms()))
    }

    /// A frame near frame `index` (at the nominal rate `fps`) into `out`, for sampling: the
    /// keyframe a seek lands on where it is at most half of `spacing` frames before
    /// `index` (one frame decoded), else the first frame at or after `index` (as exact as
    /// OpenCV's seek). Returns the frame's index (from its timestamp; `index` where it has none),
    /// None where seeking fails or nothing is decoded after it. Reading on goes from there.
    pub fn frame_near(&mut self, index: usize, fps: f64, spacing: f64, out: &mut Mat) -> Result<Option<usize>> {
        let secs = index as f64 / fps;
        let ts = ((self.start as f64 * self.time_base + secs) * f64::from(ffmpeg::ffi::AV_TIME_BASE)) as i64;
        if self.input.seek(ts, ..ts).is_err() {
            return Ok(None);
        }
        self.decoder.flush();
        self.drained = false;
        let earliest = index as f64 - KEYFRAME_SLACK * spacing;
        let mut landing = true;
        let found = loop {
            if !self.decode_next()? {
                return Ok(None);
            }
            match self.frame_ms().map(|ms| (ms / 1000.0 * fps).round()) {
                Some(f) if f < index as f64 && !(landing && f >= earliest) => landing = false,
                Some(f) => break f.max(0.0) as usize,
                None => break index,
            }
        };
        self.convert(out)?;
        Ok(Some(found))
    }

    /// Back to the first frame.
    pub fn rewind(&mut self) -> Result<()> {
        self.input
            .seek(i64::MIN, ..)
            .or_else(|_| self.input.seek(0, ..0))
            .map_err(|e| Error::file(&self.path, format!("cannot seek back to the start: {e}")))?;
        self.decoder.flush();
        self.drained = false;
        Ok(())
    }

    /// The current frame's timestamp, ms from the stream's start.
    fn frame_ms(&self) -> Option<f64> {
        self.frame
            .timestamp()
            .map(|t| (t - self.start) as f64 * self.time_base * 1000.0)
    }

    /// Decodes the next frame into `self.frame`, feeding packets as the decoder asks. False at the
    /// end of the stream.
    fn decode_next(&mut self) -> Result<bool> {
        let mut refused = 0;
        loop {
            match self.decoder.receive_frame(&mut self.frame) {
                Ok(()) => return Ok(true),
                Err(ffmpeg::Error::Eof) => return Ok(false),
                Err(ffmpeg::Error::Other { errno }) if errno == ffmpeg::util::error::EAGAIN => {}
                Err(e) => return Err(self.failed("decoding", e)),
            }
            if self.drained {
                return Ok(false);
            }
            // A packet of its own each time: `av_read_frame` does not release what the packet held,
            // so reusing one leaked every frame's compressed data (2 KB a frame at 1080p); dropped,
            // it is released.
            let mut packet = ffmpeg::Packet::empty();
            match packet.read(&mut self.input) {
                Ok(()) if packet.stream() != self.stream => {}
                Ok(()) => match self.decoder.send_packet(&packet) {
                    Ok(()) => refused = 0,
                    Err(ffmpeg::Error::InvalidData) if refused < MAX_BAD_PACKETS => refused += 1,
                    Err(e) => return Err(self.failed("decoding", e)),
                },
                Err(ffmpeg::Error::Eof) => {
                    self.drained = true;
                    self.decoder
                        .send_eof()
                        .map_err(|e| self.failed("ending the stream", e))?;
                }
                // A damaged container past some point: what was decoded stands (as with OpenCV).
                Err(_) => {
                    self.drained = true;
                    let _ = self.decoder.send_eof();
                }
            }
        }
    }

    fn failed(&self, what: &str, e: ffmpeg::Error) -> Error {
        Error::file(&self.path, format!("FFmpeg: {what}: {e}"))
    }

    /// `self.frame` into `out` as the reader's [`Output`].
    fn convert(&mut self, out: &mut Mat) -> Result<()> {
        let (w, h) = (self.frame.width() as i32, self.frame.height() as i32);
        let range = luma_range(self.frame.format(), self.frame.color_range());
        self.levels = Levels::Full;
        match (self.output, range) {
            (Output::Grey | Output::Luma, Some(levels)) => {
                let stride = self.frame.stride(0);
                let data = &self.frame.data(0)[..h as usize * stride];
                let plane = Mat::new_rows_cols_with_data(h, stride as i32, data)?;
                let luma = Mat::roi(&plane, Rect::new(0, 0, w, h))?;
                if self.output == Output::Luma {
                    self.levels = levels;
                    luma.copy_to(out)?;
                } else {
                    levels.grey_into(&luma, out)?;
                }
                Ok(())
            }
            (output, _) => {
                self.scale_to_bgr()?;
                if output == Output::Colour {
                    bgr_into(&self.bgr, out)?;
                } else {
                    let mut bgr = Mat::default();
                    bgr_into(&self.bgr, &mut bgr)?;
                    imgproc::cvt_color_def(&bgr, out, imgproc::COLOR_BGR2GRAY)?;
                }
                Ok(())
            }
        }
    }

    /// `self.frame` into `self.bgr` through swscale (bicubic, as OpenCV's reader).
    fn scale_to_bgr(&mut self) -> Result<()> {
        let (f, w, h) = (self.frame.format(), self.frame.width(), self.frame.height());
        if !matches!(&self.to_bgr, Some((pf, pw, ph, _)) if *pf == f && *pw == w && *ph == h) {
            let ctx = scaling::Context::get(f, w, h, Pixel::BGR24, w, h, scaling::Flags::BICUBIC)
                .map_err(|e| self.failed("converting to BGR", e))?;
            self.to_bgr = Some((f, w, h, ctx));
        }
        let Some((_, _, _, ctx)) = self.to_bgr.as_mut() else {
            unreachable!("made above")
        };
        ctx.run(&self.frame, &mut self.bgr)
            .map_err(|e| Error::file(&self.path, format!("FFmpeg: converting to BGR: {e}")))
    }
}

/// The stream's decoder on `threads` frame threads.
fn open_decoder(
    s: &ffmpeg::format::stream::Stream,
    threads: usize,
) -> std::result::Result<ffmpeg::decoder::Video, ffmpeg::Error> {
    let mut ctx = ffmpeg::codec::context::Context::from_parameters(s.parameters())?;
    ctx.set_threading(ffmpeg::codec::threading::Config {
        kind: ffmpeg::codec::threading::Type::Frame,
        count: threads,
        ..Default::default()
    });
    ctx.decoder().video()
}

/// The container's rate and frame count, as OpenCV's FFmpeg reader reads them.
fn stream_info(
    s: &ffmpeg::format::stream::Stream,
    input: &ffmpeg::format::context::Input,
    d: &ffmpeg::decoder::Video,
) -> VideoInfo {
    let rate = |r: ffmpeg::Rational| (r.denominator() != 0 && r.numerator() > 0).then(|| f64::from(r));
    let fps = rate(s.avg_frame_rate()).or_else(|| rate(s.rate()));
    let secs = if s.duration() > 0 {
        s.duration() as f64 * f64::from(s.time_base())
    } else {
        input.duration() as f64 / f64::from(ffmpeg::ffi::AV_TIME_BASE)
    };
    let frames = if s.frames() > 0 {
        Some(s.frames() as usize)
    } else {
        fps.filter(|_| secs > 0.0).map(|f| (secs * f).round() as usize)
    };
    VideoInfo {
        fps,
        frames: frames.filter(|&n| n > 0),
        width: d.width(),
        height: d.height(),
    }
}

/// Whether a pixel format's first plane is its 8-bit luma, and if so its levels: limited range
/// (16 to 235, stretched as swscale does for BGR) or full (JPEG formats, or tagged so).
fn luma_range(f: Pixel, r: Range) -> Option<Levels> {
    use Pixel as P;
    match f {
        P::YUVJ420P | P::YUVJ422P | P::YUVJ444P | P::YUVJ440P | P::YUVJ411P | P::GRAY8 => Some(Levels::Full),
        P::YUV420P | P::YUV422P | P::YUV444P | P::YUV440P | P::YUV411P | P::YUV410P | P::NV12 | P::NV21 => {
            Some(if r == Range::JPEG {
                Levels::Full
            } else {
                Levels::Limited
            })
        }
        _ => None,
    }
}

/// A BGR24 frame into `out` (rows packed; `out` reallocated only where its size or type differs).
fn bgr_into(bgr: &Video, out: &mut Mat) -> Result<()> {
    let (w, h, stride) = (bgr.width() as i32, bgr.height() as i32, bgr.stride(0));
    if out.cols() != w || out.rows() != h || out.typ() != CV_8UC3 || !out.is_continuous() {
        *out = Mat::new_rows_cols_with_default(h, w, CV_8UC3, Scalar::all(0.0))?;
    }
    let (src, row) = (bgr.data(0), 3 * w as usize);
    for (y, dst) in out.data_bytes_mut()?.chunks_exact_mut(row).enumerate() {
        dst.copy_from_slice(&src[y * stride..y * stride + row]);
    }
    Ok(())
}
