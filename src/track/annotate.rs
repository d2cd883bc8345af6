//! The annotated video of `glidelab track --annotate OUT.mp4`: every frame with the silhouette's
//! outline, the centroid, the heading (the pitch's direction, nose forward) and the frame's quality
//! flag, which is what a user opens first when a track looks wrong. Principal type: [`Annotator`],
//! fed frame by frame by the tracking pass; written under a hidden name and moved into place when
//! the pass ends, so a crash never leaves a half-written video under the asked name.

use std::path::{Path, PathBuf};

use opencv::core::{Mat, Point, Scalar, Size, Vector};
use opencv::imgproc;
use opencv::prelude::*;
use opencv::videoio::{VideoWriter, VideoWriterTrait};

use crate::artifact::Quality;
use crate::camera::PlaneCamera;
use crate::error::{Error, Result};
use crate::files::TEMP_PREFIX;

/// What one frame shows: the outline (pixels), the centroid (pixels, tank m) and the pitch.
pub(super) struct Overlay<'a> {
    pub(super) outline: &'a Vector<Point>,
    pub(super) centroid_px: (f64, f64),
    pub(super) centroid_m: (f64, f64),
    pub(super) pitch_deg: Option<f64>,
    /// Half the silhouette's size (pixels): how long the heading is drawn.
    pub(super) half_size_px: f64,
}

pub(super) struct Annotator {
    writer: VideoWriter,
    tmp: PathBuf,
    path: PathBuf,
    canvas: Mat,
}

/// FFmpeg's codec for a container: MPEG-4 part 2 in .mp4, Motion JPEG in .avi and .mkv.
fn codec_for(path: &Path) -> Result<i32> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let c = match ext.as_deref() {
        Some("mp4") | Some("m4v") => ['m', 'p', '4', 'v'],
        Some("avi") | Some("mkv") => ['M', 'J', 'P', 'G'],
        _ => return Err(Error::file(path, "the annotated video must be .mp4, .avi or .mkv")),
    };
    Ok(VideoWriter::fourcc(c[0], c[1], c[2], c[3])?)
}

fn colour(q: Quality) -> Scalar {
    // BGR.
    match q {
        Quality::Ok => Scalar::new(60.0, 200.0, 60.0, 0.0),
        Quality::Partial => Scalar::new(0.0, 210.0, 230.0, 0.0),
        Quality::Occluded => Scalar::new(0.0, 140.0, 255.0, 0.0),
        Quality::Predicted => Scalar::new(200.0, 120.0, 40.0, 0.0),
        Quality::Lost => Scalar::new(40.0, 40.0, 230.0, 0.0),
        Quality::OutOfView => Scalar::new(160.0, 160.0, 160.0, 0.0),
    }
}

fn point(p: (f64, f64)) -> Point {
    Point::new(p.0.round() as i32, p.1.round() as i32)
}

impl Annotator {
    pub(super) fn new(path: &Path, fps: f64, width: i32, height: i32) -> Result<Self> {
        let fourcc = codec_for(path)?;
        let dir = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        crate::files::create_dir_all(dir)?;
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().into_owned())
            .unwrap_or_default();
        // The container comes from the extension, so the temporary name keeps it.
        let tmp = dir.join(format!("{TEMP_PREFIX}{name}.part.{ext}"));
        let writer = VideoWriter::new(crate::error::utf8(&tmp)?, fourcc, fps, Size::new(width, height), true)?;
        if !writer.is_opened()? {
            return Err(Error::file(path, "cannot open a video writer for the annotated video"));
        }
        Ok(Annotator {
            writer,
            tmp,
            path: path.to_path_buf(),
            canvas: Mat::default(),
        })
    }

    /// Draws frame `n` (as decoded) with what the tracker made of it and appends it.
    pub(super) fn frame(
        &mut self,
        frame: &Mat,
        n: usize,
        quality: Quality,
        overlay: Option<Overlay>,
        cam: &PlaneCamera,
    ) -> Result<()> {
        if frame.channels() == 1 {
            imgproc::cvt_color_def(frame, &mut self.canvas, imgproc::COLOR_GRAY2BGR)?;
        } else {
            frame.copy_to(&mut self.canvas)?;
        }
        let c = colour(quality);
        if let Some(o) = overlay {
            let mut outlines = Vector::<Vector<Point>>::new();
            outlines.push(o.outline.clone());
            imgproc::polylines(&mut self.canvas, &outlines, true, c, 1, imgproc::LINE_AA, 0)?;
            let at = point(o.centroid_px);
            imgproc::circle(&mut self.canvas, at, 3, c, -1, imgproc::LINE_AA, 0)?;
            if let Some(p) = o.pitch_deg {
                // The nose direction in the tank, (cos th, -sin th) in (X, Z), as a pixel direction.
                let (x, z) = o.centroid_m;
                let step = 1e-3;
                let th = p.to_radians();
                let q = cam.project(&[(x, z), (x + step * th.cos(), z - step * th.sin())])?;
                let (du, dv) = (q[1].x - q[0].x, q[1].y - q[0].y);
                let len = du.hypot(dv);
                if len > 0.0 {
                    let tip = (
                        o.centroid_px.0 + du / len * o.half_size_px * 1.5,
                        o.centroid_px.1 + dv / len * o.half_size_px * 1.5,
                    );
                    imgproc::arrowed_line(&mut self.canvas, at, point(tip), c, 1, imgproc::LINE_AA, 0, 0.2)?;
                }
            }
        }
        let label = format!("{n} {}", quality.name());
        imgproc::put_text(
            &mut self.canvas,
            &label,
            Point::new(8, 20),
            imgproc::FONT_HERSHEY_SIMPLEX,
            0.55,
            c,
            1,
            imgproc::LINE_AA,
            false,
        )?;
        self.writer.write(&self.canvas)?;
        Ok(())
    }

    /// Closes the video and moves it to its name.
    pub(super) fn finish(mut self) -> Result<()> {
        self.writer.release()?;
        crate::files::rename(&self.tmp, &self.path)
    }
}

impl Drop for Annotator {
    /// A pass that failed leaves no temporary behind (after `finish` there is none to remove).
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.tmp);
    }
}
