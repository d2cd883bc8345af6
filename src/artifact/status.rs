//! What a batch did: `status.json` holds one [`TrialStatus`] per trial ([`Status`]: ok or
//! failed, with the error), and `calibration.json` the [`CalibrationReport`].

use serde::{Deserialize, Serialize};

/// Whether a trial went through the whole per-trial sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Tracked and segmented.
    Ok,
    /// Failed; `error` says why.
    Failed,
}

/// What happened to one trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialStatus {
    /// The trial's identifier.
    pub trial_id: String,
    /// Whether it succeeded.
    pub status: Status,
    /// The error and its causes, when the trial failed.
    pub error: Option<String>,
    /// What went wrong without stopping it (named lines of the log, a truncated video).
    pub warnings: Vec<String>,
    /// The track was reused from an earlier run.
    pub track_reused: bool,
    /// Whether its descent has a steady segment.
    pub descent_steady: bool,
    /// Whether its ascent has a steady segment.
    pub ascent_steady: bool,
    /// Frames tracked.
    pub frames: Option<usize>,
    /// Seconds the tracking took.
    pub track_seconds: Option<f64>,
    /// The largest distance the glider drifted out of the calibrated plane, towards the camera
    /// positive (m, from its apparent size; `track::drift`); None where it could not be estimated.
    #[serde(default)]
    pub lateral_drift_m: Option<f64>,
}

impl TrialStatus {
    /// A trial that has not failed (yet), nothing known of it.
    pub fn new(trial_id: &str) -> Self {
        TrialStatus {
            trial_id: trial_id.to_string(),
            status: Status::Ok,
            error: None,
            warnings: vec![],
            track_reused: false,
            descent_steady: false,
            ascent_steady: false,
            frames: None,
            track_seconds: None,
            lateral_drift_m: None,
        }
    }
    /// Whether the trial succeeded.
    pub fn ok(&self) -> bool {
        self.status == Status::Ok
    }
}

/// The camera calibration a batch used, in brief.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationReport {
    /// RMS reprojection error (px).
    pub rms_px: f64,
    /// Focal length along x (px).
    pub fx_px: f64,
    /// Focal length along y (px).
    pub fy_px: f64,
    /// Principal point's x (px).
    pub cx_px: f64,
    /// Principal point's y (px).
    pub cy_px: f64,
    /// k1 k2 p1 p2 k3 (and k4 k5 k6 with the rational model).
    pub distortion: Vec<f64>,
    /// Calibration views used.
    pub views_used: usize,
    /// Views rejected, with why.
    pub views_rejected: Vec<(String, String)>,
    /// RMS reprojection error of the glide-plane view (px).
    pub plane_rms_px: Option<f64>,
    /// The glide plane's pose covariance (rvec then tvec: rad, m), from the board's points; none
    /// from a calibration before it was kept.
    #[serde(default)]
    pub plane_pose_covariance: Option<[[f64; 6]; 6]>,
    /// Whether an earlier batch's calibration was reused.
    pub reused: bool,
}
