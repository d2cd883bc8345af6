//! A campaign folder as `glidelab batch` and `glidelab run` read it: campaign.toml (what is where,
//! [`CampaignFile`]), the glider file, trials.csv (one [`TrialsRow`] per trial, written by `synth`
//! and by people), the calibration images, videos and logs. [`Campaign`] is the loaded, checked
//! configuration, with a [`TrialEntry`] per trial.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::onboard::LogMapping;
use crate::table;

/// The calibration's inputs (`[calibration]` of campaign.toml).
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

/// How the glider is tracked (`[track]` of campaign.toml).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackSection {
    /// Body pitch minus the pitch of the silhouette's principal axis (deg).
    #[serde(default)]
    pub pitch_offset_deg: f64,
    /// Smallest silhouette that counts as the glider (pixels).
    pub min_area_px: Option<f64>,
    /// "dark" (the glider darker than the scene behind it), "light", or "auto" (from the data).
    #[serde(default)]
    pub polarity: crate::track::Polarity,
}

/// The tank, for keeping steady segments away from its walls, floor and surface.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TankSection {
    /// Length (m).
    pub length_m: f64,
    /// Depth (m).
    pub depth_m: f64,
    /// Distance from walls, floor and surface within which no glide counts as steady (m).
    #[serde(default = "margin")]
    pub wall_margin_m: f64,
}

fn margin() -> f64 {
    0.25
}

/// campaign.toml: what `glidelab batch` and `run` read of a campaign folder.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignFile {
    /// The campaign's name (the output folder is `reports/<name>` by default).
    pub name: String,
    /// The glider file (relative to the folder).
    pub glider: PathBuf,
    /// The wing sets the trials use.
    pub wings: Vec<String>,
    /// trials.csv (relative to the folder).
    pub trials: PathBuf,
    /// Frame rate of the videos, when their containers are not to be trusted.
    pub fps: Option<f64>,
    /// The calibration images.
    pub calibration: CalibrationInputs,
    /// The tracker's settings.
    #[serde(default)]
    pub track: TrackSection,
    /// The tank, where steady segments must keep off its walls, floor and surface.
    pub tank: Option<TankSection>,
    /// The onboard logs' columns and units.
    pub log: Option<LogMapping>,
}

/// One row of trials.csv as a file holds it (paths relative to the campaign folder).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TrialsRow {
    /// The trial's identifier.
    pub trial_id: String,
    /// Its wing set.
    pub wing: String,
    /// Its descent's net buoyancy m0 (kg).
    pub m0_kg: f64,
    /// Its descent's movable-mass position r_p1 (m).
    pub rp1_m: f64,
    /// Which repeat of the setting (1 where not given).
    #[serde(default = "first")]
    pub repeat: i64,
    /// Its video (relative to the folder).
    pub video: String,
    /// Its onboard log (relative to the folder), if any.
    #[serde(default)]
    pub log: Option<String>,
}

fn first() -> i64 {
    1
}

/// One trial of a loaded campaign, with its files' paths.
#[derive(Debug, Clone, Serialize)]
pub struct TrialEntry {
    /// The trial's identifier.
    pub trial_id: String,
    /// Its wing set.
    pub wing: String,
    /// Its descent's net buoyancy m0 (kg).
    pub m0_kg: f64,
    /// Its descent's movable-mass position r_p1 (m).
    pub rp1_m: f64,
    /// Which repeat of the setting.
    pub repeat: i64,
    /// Its video.
    pub video: PathBuf,
    /// Its onboard log, if any.
    pub log: Option<PathBuf>,
}

/// A loaded campaign: its folder, campaign.toml and the checked trials. Pure configuration: the
/// stages that use it are in [`crate::pipeline`].
#[derive(Debug, Clone)]
pub struct Campaign {
    /// The campaign folder.
    pub dir: PathBuf,
    /// Its campaign.toml.
    pub file: CampaignFile,
    /// Its trials, with their paths resolved.
    pub trials: Vec<TrialEntry>,
}

impl Campaign {
    /// The batch output folder: `given`, or by default `reports/<campaign name>`.
    pub fn output_dir(&self, given: Option<&Path>) -> PathBuf {
        given
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("reports").join(&self.file.name))
    }

    /// Fails, naming the campaign's wing sets, unless `wing` is one of them.
    pub(crate) fn check_wing(&self, wing: &str) -> Result<()> {
        if self.file.wings.iter().any(|w| w == wing) {
            Ok(())
        } else {
            Err(Error::input(format!(
                "wing {wing:?} is not one of the campaign's wing sets {:?}",
                self.file.wings
            )))
        }
    }

    /// Loads a campaign from its folder (or its campaign.toml), checking every trial row.
    pub fn load(path: &Path) -> Result<Self> {
        let toml_path = if path.is_dir() {
            path.join("campaign.toml")
        } else {
            path.to_path_buf()
        };
        let dir = toml_path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        let text = crate::files::read_text(&toml_path)?;
        let file: CampaignFile = toml::from_str(&text).map_err(|e| Error::toml(&toml_path, e))?;
        if file.wings.is_empty() {
            return Err(Error::file(&toml_path, "wings: at least one wing set is needed"));
        }
        let trials_path = dir.join(&file.trials);
        let rows: Vec<TrialsRow> = table::read_rows(&trials_path)?;
        let mut trials: Vec<TrialEntry> = Vec::with_capacity(rows.len());
        for (i, r) in rows.into_iter().enumerate() {
            let line = i + 2;
            if !file.wings.contains(&r.wing) {
                return Err(Error::line(
                    &trials_path,
                    line,
                    format!("wing {:?} is not one of campaign.toml's wings {:?}", r.wing, file.wings),
                ));
            }
            if trials.iter().any(|t| t.trial_id == r.trial_id) {
                return Err(Error::line(
                    &trials_path,
                    line,
                    format!("trial_id {:?} appears twice", r.trial_id),
                ));
            }
            for (name, v) in [("m0_kg", r.m0_kg), ("rp1_m", r.rp1_m)] {
                if !v.is_finite() {
                    return Err(Error::line(
                        &trials_path,
                        line,
                        format!("{name} is not a finite number"),
                    ));
                }
            }
            if r.trial_id.is_empty() || r.video.is_empty() {
                return Err(Error::line(&trials_path, line, "trial_id and video must be given"));
            }
            trials.push(TrialEntry {
                trial_id: r.trial_id,
                wing: r.wing,
                m0_kg: r.m0_kg,
                rp1_m: r.rp1_m,
                repeat: r.repeat,
                video: dir.join(r.video),
                log: r.log.filter(|s| !s.is_empty()).map(|s| dir.join(s)),
            });
        }
        if trials.is_empty() {
            return Err(Error::file(&trials_path, "no trials"));
        }
        Ok(Campaign { dir, file, trials })
    }

    /// A path of campaign.toml, relative to the folder.
    pub fn path(&self, p: &Path) -> PathBuf {
        self.dir.join(p)
    }
    /// The glider file's path.
    pub fn glider_path(&self) -> PathBuf {
        self.path(&self.file.glider)
    }
    /// The board file's path.
    pub(crate) fn board_path(&self) -> PathBuf {
        self.path(&self.file.calibration.board)
    }
    /// The image of the board standing in the glide plane.
    pub(crate) fn plane_image(&self) -> PathBuf {
        self.path(&self.file.calibration.plane_image)
    }
    /// The calibration images (a folder, an image or a video).
    pub(crate) fn calibration_images(&self) -> PathBuf {
        self.path(&self.file.calibration.images)
    }
    /// The truth beside a synthetic campaign (truth/glider.toml), where there is one.
    pub(crate) fn truth_glider(&self) -> Option<PathBuf> {
        Some(self.dir.join("truth/glider.toml")).filter(|p| p.is_file())
    }

    /// The onboard logs' column mapping (campaign.toml `[log]`, else the one `synth` writes).
    pub fn log_mapping(&self) -> LogMapping {
        self.file.log.clone().unwrap_or_else(LogMapping::standard)
    }
}
