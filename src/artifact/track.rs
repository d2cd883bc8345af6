//! A trial's track (`trials/<id>/track.csv` and `.parquet`): one [`TrackRow`] per video frame,
//! with its [`Quality`].

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::table::{self, read_rows, write_rows};

/// Per-frame quality of the track.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quality {
    /// Measured whole and alone.
    Ok,
    /// Measured, but touching the image border: the position is biased.
    Partial,
    /// Measured, but a bubble covers part of it, its area is off, or a dark feature of the scene
    /// (a wall's line, a board, a seam) hides part of it and the position comes from matching the
    /// glider's own template to what is left: the position may be biased.
    Occluded,
    /// Not measured (hidden whole, or too little of it left to match), but where the motion model
    /// predicts it confidently: the position is the prediction, `sigma_m` its uncertainty. Never a
    /// measurement: no later stage uses it.
    Predicted,
    /// Expected in view but not found (also a row's value before it is measured).
    #[default]
    Lost,
    /// Not in the image.
    OutOfView,
}

impl Quality {
    /// The flag as track files write it.
    pub fn name(self) -> &'static str {
        match self {
            Quality::Ok => "ok",
            Quality::Partial => "partial",
            Quality::Occluded => "occluded",
            Quality::Predicted => "predicted",
            Quality::Lost => "lost",
            Quality::OutOfView => "out_of_view",
        }
    }
    /// A position was measured (possibly biased, for partial and occluded frames).
    pub fn measured(self) -> bool {
        matches!(self, Quality::Ok | Quality::Partial | Quality::Occluded)
    }
    /// The row has a position: measured, or predicted.
    pub fn positioned(self) -> bool {
        self.measured() || self == Quality::Predicted
    }
}

/// One frame of a track.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrackRow {
    /// The frame's index in the video.
    pub frame: usize,
    /// Its time (s, video clock: the frame rate, or the container's timestamps).
    pub t_s: f64,
    /// The silhouette's centroid, image x (px).
    pub u_px: Option<f64>,
    /// Its image y (px).
    pub v_px: Option<f64>,
    /// Its position along the tank (m).
    pub x_m: Option<f64>,
    /// Its depth (m).
    pub z_m: Option<f64>,
    /// The body's pitch from the silhouette's axis (deg, nose up positive).
    pub pitch_deg: Option<f64>,
    /// The silhouette's area (px, each pixel counted by its coverage).
    pub area_px: Option<f64>,
    /// The silhouette's area on the glide plane (m^2; older tracks have none).
    #[serde(default)]
    pub area_m2: Option<f64>,
    /// The silhouette's length on the glide plane along its principal axis (m; older tracks have
    /// none).
    #[serde(default)]
    pub length_m: Option<f64>,
    /// How well the frame measures the glider.
    pub quality: Quality,
    /// How far the glider was estimated to have left the calibrated plane towards the camera (m),
    /// from its apparent size (and its release's distance from its apparent length); x_m and z_m are
    /// corrected for it where the track's drift exceeds
    /// `track::drift::TOLERANCE` of the camera's distance.
    #[serde(default)]
    pub offset_m: Option<f64>,
    /// The standard deviation of a predicted position along each axis of the glide plane (m);
    /// none for a measured one (older tracks have none).
    #[serde(default)]
    pub sigma_m: Option<f64>,
}

/// Writes a track as CSV (or Parquet, by extension), and the other format beside it. The other
/// format is written first: the file at `path`, which a rerun checks before it reuses the track,
/// is there only when both are complete.
pub fn write_track(rows: &[TrackRow], path: &Path) -> Result<()> {
    let other = match table::Format::of(path)? {
        table::Format::Csv => path.with_extension("parquet"),
        table::Format::Parquet => path.with_extension("csv"),
    };
    write_rows(rows, &other)?;
    write_rows(rows, path)
}

/// Reads a track written by [`write_track`] (CSV or Parquet); errors name the file and line.
pub fn read_track(path: &Path) -> Result<Vec<TrackRow>> {
    read_rows(path)
}
