//! Tracking the glider in tank video: `glidelab track`.
//!
//! One pass over the video, in constant memory:
//! 1. **Background**: the per-pixel median of [`BACKGROUND_SAMPLES`] frames spread evenly over the
//!    video (read by seeking on a second reader, so the whole video is not decoded twice, while
//!    decoding for the pass has already begun and its frames wait in grey). The tank background is
//!    static, the glider crosses it, and bubbles are brief, so the median is the empty tank as long
//!    as the glider covers a pixel in fewer than half the samples. A
//!    median is preferred to MOG2 because MOG2 learns a glider that hangs still before release (or
//!    glides slowly) into its background and then loses it, and its per-pixel mixture update costs
//!    more than the decoding; a glide across the view never stays on a pixel for half the video.
//! 2. **Light**: each frame's overall gain against the background (the lamps flicker) is the median
//!    ratio over a sparse grid of pixels.
//! 3. **Detection**: the glider is darker than the tank, bubbles are brighter, and the reflection in
//!    the surface is a faint copy; pixels darker than the background by more than a threshold form
//!    connected components. Before the glider's grey is known the threshold is 30 grey levels; then
//!    a pixel must cover more than half the glider's contrast there, and at least a quarter of it
//!    (12 to 120 grey levels) above the noise.
//! 4. **Gating**: an OpenCV Kalman filter (constant velocity, pixels) predicts where the glider is;
//!    only components near the prediction and of a plausible size are taken, inside a window
//!    around it. With no track, the largest dark component wholly inside the frame starts one.
//! 5. **Measurement** in tank coordinates: every pixel of the silhouette gets a coverage between 0
//!    and 1 from its darkness (so edge pixels count in part), bright pixels enclosed by it (a bubble
//!    in front) count as covered, and the position is the coverage- and area-weighted
//!    centroid of the pixels' tank points. That is the glider's area centroid, exact through the
//!    lens distortion (the pixel-space centroid is not). Pitch is the principal axis of the same
//!    second moments, the nose told from the tail by the direction of motion, plus the offset
//!    between the silhouette's axis and the body axis (`pitch_offset_deg`).
//!
//! 6. **Crossings**: where a feature of the scene as dark as the glider (a wall's line, a board, a
//!    seam) hides part of it, the glider's own coverage template from its last ok frame is matched
//!    to what is left through the per-pixel contrast model; hidden whole, the frame gets the
//!    filter's prediction with its uncertainty while that is confident (`tracker::template`).
//!
//! Every frame gets a quality: `ok`, `partial` (touching the image border), `occluded` (a bubble
//! covers a noticeable part, or the template placed it), `predicted` (the motion model's position,
//! with `sigma_m`), `lost` (expected in view but not found) or `out_of_view`.
//!
//! Polarity: the glider may be darker or lighter than the scene ([`Polarity`], `polarity`); a
//! light one is tracked on the inverted frames. A new track starts on the largest candidate wholly
//! inside the view. `annotate` writes the annotated video.
//!
//! Principal types: [`TrackOptions`] in; per frame a [`TrackRow`](crate::artifact::TrackRow)
//! with its [`Quality`](crate::artifact::Quality) (the artifact `track.csv`), and a
//! [`TrackSummary`], from [`track_video`]. The steps live in `reader` (FFmpeg's decoding straight to
//! grey, [`VideoReader`]), `video` (decoding ahead on a thread of its own), `background`
//! (the median background and the frame's gain), `tracker` (detection, gating and measurement of
//! one frame), `polarity`, `annotate` (the annotated video) and `run` (the pass over the video);
//! [`PlaneMap`] maps pixels to the glide plane.

mod annotate;
mod background;
pub mod drift;
pub(crate) mod planemap;
pub(crate) mod polarity;
mod reader;
mod run;
mod tracker;
mod video;

use std::path::PathBuf;

use serde::Serialize;

pub use background::BACKGROUND_SAMPLES;
pub use planemap::PlaneMap;
pub use polarity::Polarity;
pub use reader::{Levels, Output, VideoInfo, VideoReader};
pub use run::track_video;
pub use video::{decode_grey_only, decode_only, peak_rss_mb};

/// Options of the tracker.
#[derive(Debug, Clone)]
pub struct TrackOptions {
    /// Frame rate to use instead of the container's (and instead of its timestamps).
    pub fps: Option<f64>,
    /// Body pitch minus the pitch of the silhouette's principal axis (deg).
    pub pitch_offset_deg: f64,
    /// Smallest silhouette that counts as the glider (pixels).
    pub min_area_px: f64,
    /// Write a superimposed-snapshots image here (PNG).
    pub snapshots: Option<PathBuf>,
    /// Seconds between snapshots.
    pub snapshot_interval_s: f64,
    /// Show a progress bar.
    pub progress: bool,
    /// Darker or lighter than the scene, or chosen from the data.
    pub polarity: Polarity,
    /// Write the annotated video here (.mp4, .avi or .mkv): outline, centroid, heading and flag.
    pub annotate: Option<PathBuf>,
    /// Estimate how far the glider drifts out of the calibrated plane from its apparent size and
    /// correct the positions for it ([`drift`]).
    pub correct_drift: bool,
    /// The glider's length (m, glider.toml's body.length_m): its apparent length then tells how
    /// far from the calibrated plane it was released ([`drift::release_offset`]).
    pub glider_length_m: Option<f64>,
}

impl Default for TrackOptions {
    fn default() -> Self {
        TrackOptions {
            fps: None,
            pitch_offset_deg: 0.0,
            min_area_px: 40.0,
            snapshots: None,
            snapshot_interval_s: 1.0,
            progress: false,
            polarity: Polarity::Auto,
            annotate: None,
            correct_drift: true,
            glider_length_m: None,
        }
    }
}

/// What a tracking run did.
#[derive(Debug, Clone, Serialize)]
pub struct TrackSummary {
    /// The video.
    pub video: PathBuf,
    /// Its width (px).
    pub width_px: u32,
    /// Its height (px).
    pub height_px: u32,
    /// The frame rate used.
    pub fps: f64,
    /// Frames the container announces.
    pub frames_in_container: Option<usize>,
    /// Frames decoded.
    pub frames_read: usize,
    /// Frames measured ok.
    pub ok: usize,
    /// Frames touching the image border.
    pub partial: usize,
    /// Frames occluded.
    pub occluded: usize,
    /// Frames given the motion model's prediction.
    pub predicted: usize,
    /// Frames where the glider was expected but not found.
    pub lost: usize,
    /// Frames where it is not in view.
    pub out_of_view: usize,
    /// Set when the video ended before the container said it would, or a frame failed to decode.
    pub truncated: Option<String>,
    /// Set when the frames' timestamps do not fall on the nominal rate (variable frame rate,
    /// dropped or repeated frames) and the rows' times were taken from the timestamps.
    pub timing: Option<String>,
    /// How the background was made.
    pub background: String,
    /// Whether the object was tracked as darker or lighter than the background, and why.
    pub polarity: String,
    /// The out-of-plane drift found and corrected for (None: not estimated, or too few frames).
    pub drift: Option<drift::Drift>,
    /// Seconds taken.
    pub seconds: f64,
    /// Frames tracked per second.
    pub frames_per_second: f64,
    /// Peak resident memory (MB), where the system tells.
    pub peak_rss_mb: Option<f64>,
}
