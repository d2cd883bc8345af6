//! A campaign folder as `glidelab batch` and `glidelab run` read it: campaign.toml (what is where),
//! the glider file, trials.csv (one row per trial), the calibration images, videos and logs.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::calib::{self, load_board, BoardSpec, CalibOptions, Calibration};
use crate::error::{Error, Result};
use crate::table;

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationInputs {
    /// Board file (TOML).
    pub board: PathBuf,
    /// Folder (or single image or video) of calibration views.
    pub images: PathBuf,
    /// The view of the board standing in the glide plane.
    pub plane_image: PathBuf,
    /// Fit OpenCV's rational distortion model (eight coefficients).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub rational: bool,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackSection {
    /// Body pitch minus the pitch of the silhouette's principal axis (deg).
    #[serde(default)]
    pub pitch_offset_deg: f64,
    /// Smallest silhouette that counts as the glider (pixels).
    pub min_area_px: Option<f64>,
}

/// The tank, for keeping steady segments away from its walls, floor and surface.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TankSection {
    pub length_m: f64,
    pub depth_m: f64,
    /// Distance from walls, floor and surface within which no glide counts as steady (m).
    #[serde(default = "margin")]
    pub wall_margin_m: f64,
}

fn margin() -> f64 {
    0.25
}

/// Which column of an onboard log holds what, and in which unit.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogMapping {
    pub time: String,
    /// s or ms.
    #[serde(default = "unit_s")]
    pub time_unit: String,
    /// Pressure column (or give `depth`).
    pub pressure: Option<String>,
    /// Pa, kPa, mbar, bar or dbar.
    #[serde(default = "unit_pa")]
    pub pressure_unit: String,
    /// Gauge pressure (zero at the surface); otherwise absolute, and one standard atmosphere is taken off.
    #[serde(default = "yes")]
    pub pressure_is_gauge: bool,
    /// Depth column, when the log holds depth rather than pressure.
    pub depth: Option<String>,
    /// m, cm or mm.
    #[serde(default = "unit_m")]
    pub depth_unit: String,
    pub actuator: Option<String>,
    /// mm, cm or m.
    #[serde(default = "unit_mm")]
    pub actuator_unit: String,
    pub pump: Option<String>,
    pub pitch: Option<String>,
    /// deg or rad.
    #[serde(default = "unit_deg")]
    pub pitch_unit: String,
}

fn unit_s() -> String {
    "s".into()
}
fn unit_pa() -> String {
    "Pa".into()
}
fn unit_m() -> String {
    "m".into()
}
fn unit_mm() -> String {
    "mm".into()
}
fn unit_deg() -> String {
    "deg".into()
}
fn yes() -> bool {
    true
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignFile {
    pub name: String,
    pub glider: PathBuf,
    pub wings: Vec<String>,
    pub trials: PathBuf,
    /// Frame rate of the videos, when their containers are not to be trusted.
    pub fps: Option<f64>,
    pub calibration: CalibrationInputs,
    #[serde(default)]
    pub track: TrackSection,
    pub tank: Option<TankSection>,
    pub log: Option<LogMapping>,
}

/// One row of trials.csv.
#[derive(Debug, Clone, Serialize)]
pub struct TrialEntry {
    pub trial_id: String,
    pub wing: String,
    pub m0_kg: f64,
    pub rp1_m: f64,
    pub repeat: i64,
    pub video: PathBuf,
    pub log: Option<PathBuf>,
}

#[derive(Debug, Clone)]
pub struct Campaign {
    pub dir: PathBuf,
    pub file: CampaignFile,
    pub trials: Vec<TrialEntry>,
}

impl Campaign {
    /// Loads a campaign from its folder (or its campaign.toml), checking every trial row.
    pub fn load(path: &Path) -> Result<Self> {
        let toml_path = if path.is_dir() { path.join("campaign.toml") } else { path.to_path_buf() };
        let dir = toml_path.parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."));
        let text = std::fs::read_to_string(&toml_path).map_err(|e| Error::io(&toml_path, format!("cannot read: {e}")))?;
        let file: CampaignFile = toml::from_str(&text).map_err(|e| Error::file(&toml_path, e.to_string()))?;
        if file.wings.is_empty() {
            return Err(Error::file(&toml_path, "wings: at least one wing set is needed"));
        }
        let trials_path = dir.join(&file.trials);
        let df = table::read_frame(&trials_path)?;
        let err = |e: Error| Error::file(&trials_path, e.to_string());
        let ids = table::column_str(&df, "trial_id").map_err(err)?;
        let wings = table::column_str(&df, "wing").map_err(err)?;
        let m0 = table::column_f64(&df, "m0_kg").map_err(err)?;
        let rp1 = table::column_f64(&df, "rp1_m").map_err(err)?;
        let rep = table::column_i64(&df, "repeat").map_err(err)?;
        let video = table::column_str(&df, "video").map_err(err)?;
        let log = if df.column("log").is_ok() { table::column_str(&df, "log").map_err(err)? } else { vec![None; ids.len()] };
        let mut trials = Vec::with_capacity(ids.len());
        for i in 0..ids.len() {
            let line = i + 2;
            let need = |what: &str| Error::file(&trials_path, format!("line {line}: {what} is missing or not a value"));
            let trial_id = ids[i].clone().ok_or_else(|| need("trial_id"))?;
            let wing = wings[i].clone().ok_or_else(|| need("wing"))?;
            if !file.wings.contains(&wing) {
                return Err(Error::file(&trials_path, format!("line {line}: wing {wing:?} is not one of campaign.toml's wings {:?}", file.wings)));
            }
            if trials.iter().any(|t: &TrialEntry| t.trial_id == trial_id) {
                return Err(Error::file(&trials_path, format!("line {line}: trial_id {trial_id:?} appears twice")));
            }
            trials.push(TrialEntry {
                trial_id,
                wing,
                m0_kg: m0[i].filter(|v| v.is_finite()).ok_or_else(|| need("m0_kg"))?,
                rp1_m: rp1[i].filter(|v| v.is_finite()).ok_or_else(|| need("rp1_m"))?,
                repeat: rep[i].unwrap_or(1),
                video: dir.join(video[i].clone().ok_or_else(|| need("video"))?),
                log: log[i].clone().filter(|s| !s.is_empty()).map(|s| dir.join(s)),
            });
        }
        if trials.is_empty() {
            return Err(Error::file(&trials_path, "no trials"));
        }
        Ok(Campaign { dir, file, trials })
    }

    pub fn path(&self, p: &Path) -> PathBuf {
        self.dir.join(p)
    }
    pub fn glider_path(&self) -> PathBuf {
        self.path(&self.file.glider)
    }
    pub fn board(&self) -> Result<BoardSpec> {
        load_board(&self.path(&self.file.calibration.board))
    }

    /// Calibrates the camera and the glide plane from the campaign's calibration inputs.
    pub fn calibrate(&self, opts: &CalibOptions) -> Result<Calibration> {
        let board = self.board()?;
        let plane = self.path(&self.file.calibration.plane_image);
        let inputs = calib::collect_inputs(&[self.path(&self.file.calibration.images)], Some(&plane))?;
        let opts = CalibOptions { rational: opts.rational || self.file.calibration.rational, ..*opts };
        calib::calibrate(&board, &inputs, Some(&plane), &opts)
    }

    /// The onboard logs' column mapping (campaign.toml `[log]`, else the one `synth` writes).
    pub fn log_mapping(&self) -> LogMapping {
        self.file.log.clone().unwrap_or_else(LogMapping::standard)
    }

    /// The steady-segment options campaign.toml's `[tank]` sets.
    pub fn segment_options(&self) -> crate::segment::SegmentOptions {
        let mut o = crate::segment::SegmentOptions::default();
        if let Some(k) = self.file.tank {
            o.tank = Some((k.length_m, k.depth_m));
            o.wall_margin_m = k.wall_margin_m;
        }
        o
    }

    /// The tracking options campaign.toml sets.
    pub fn track_options(&self) -> crate::track::TrackOptions {
        let mut o = crate::track::TrackOptions { fps: self.file.fps, pitch_offset_deg: self.file.track.pitch_offset_deg, ..Default::default() };
        if let Some(a) = self.file.track.min_area_px {
            o.min_area_px = a;
        }
        o
    }
}
